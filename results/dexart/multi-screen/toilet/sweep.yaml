name: dexart-multi-screen-toilet
env: toilet_multi
encoders:
- none
- rgcn
- rgtn
- deepltl
- lotus
seeds:
- 1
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
