name: dexart-multi-screen-trashcan
env: trashcan_multi
encoders:
- none
- rgtn
seeds:
- 1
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
