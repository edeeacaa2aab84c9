# Screen (issue 32 item 3): does the multi-task toilet learn, and does the formula matter? No LTL,
# R-GCN, RGTN, DeepLTL and LOTUS, seeds 1 and 2 (No LTL and RGTN seed 1 ran first, from
# 6dd2cbd), 400k frames, the preset (Articulated_3 tasks, reaching term, progress
# shaping 0.5, normalisation); seen and harder unseen objects.
#   WORKERS=1 bash scripts/frozen_sweep.sh configs/sweeps/dexart-multi-screen-toilet.yaml \
#       results/dexart/multi-screen/toilet COMMIT
name: dexart-multi-screen-toilet
env: toilet_multi
encoders: [none, rgcn, rgtn, deepltl, lotus]
seeds: [1, 2]
frames: 400000
base:
  log: {tensorboard: false}
  checkpoint_every: 20
  threads: 1
eval: {episodes: 100, seed: 0, splits: [seen, unseen]}
