name: zones
env: zones
encoders:
- none
- rgcn
- deepltl
- rgtn
- lotus
task_types:
- avoidance
- partially_ordered
seeds:
- 1
- 2
- 3
frames: 22000000
base:
  log:
    tensorboard: false
  checkpoint_every: 2
eval:
  episodes: 100
  seed: 0
  splits:
  - iid
  - depth
  - conjuncts
