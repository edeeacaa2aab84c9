name: dexart-table10-toilet-others
env: toilet
encoders:
- dfa
- lstm
- transformer
- rgcn
- hgt
- cdfa
- deepltl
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
  - unseen_scale
