# Screen (issue 32): No LTL on the trashcan with the preset's normalisation, seed 2 (seed 1 is
# dexart-norm-screen-trashcan.yaml), 400k frames; seen, harder unseen and scale-only unseen objects.
#   WORKERS=1 bash scripts/frozen_sweep.sh configs/sweeps/dexart-norm-seed2-trashcan.yaml \
#       results/dexart/norm-screen-seed2/trashcan COMMIT
name: dexart-norm-seed2-trashcan
env: trashcan
encoders: [none]
seeds: [2]
frames: 400000
base:
  log: {tensorboard: false}
  checkpoint_every: 20
  threads: 1
eval: {episodes: 100, seed: 0, splits: [seen, unseen, unseen_scale]}
