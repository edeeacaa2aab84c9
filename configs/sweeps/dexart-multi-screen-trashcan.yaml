# Screen (issue 32 item 3): the multi-task trashcan, No LTL and RGTN, seed 1, 400k frames, the
# preset (Articulated_3 tasks, reaching term, progress shaping 0.5, normalisation); seen and
# harder unseen objects.
#   WORKERS=2 bash scripts/frozen_sweep.sh configs/sweeps/dexart-multi-screen-trashcan.yaml \
#       results/dexart/multi-screen/trashcan COMMIT
name: dexart-multi-screen-trashcan
env: trashcan_multi
encoders: [none, rgtn]
seeds: [1]
frames: 400000
base:
  log: {tensorboard: false}
  checkpoint_every: 20
  threads: 1
eval: {episodes: 100, seed: 0, splits: [seen, unseen]}
