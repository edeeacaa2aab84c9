name: dexart-norm-seed2-trashcan
env: trashcan
encoders:
- none
seeds:
- 2
frames: 400000
base:
  log:
    tensorboard: false
  checkpoint_every: 20
  threads: 1
eval:
  episodes: 100
  seed: 0
  splits:
  - seen
  - unseen
  - unseen_scale
