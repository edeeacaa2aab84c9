# The ten-row DexArt-like table (issue 32), category trashcan, the three methods with 3 seeds: No LTL,
# RGTN and LOTUS, with the preset's observation/reward normalisation, 400k frames (the budget's
# arithmetic is in docs/results.md §8), evaluated on seen, the harder unseen and the scale-only
# unseen objects. The other seven rows are dexart-table10-trashcan-others.yaml.
#   WORKERS=1 bash scripts/frozen_sweep.sh configs/sweeps/dexart-table10-trashcan-main.yaml \
#       results/dexart/table10/trashcan-main COMMIT
name: dexart-table10-trashcan-main
env: trashcan
encoders: [none, rgtn, lotus]
seeds: [1, 2, 3]
frames: 400000
base:
  log: {tensorboard: false}
  checkpoint_every: 20
  threads: 1
eval: {episodes: 100, seed: 0, splits: [seen, unseen, unseen_scale]}
