name: letterworld
env: letterworld
encoders:
- dfa
- deepltl
- lstm
- transformer
- hgt
task_types:
- partially_ordered
- avoidance
seeds:
- 1
- 2
- 3
frames: 1000000
base:
  env:
    options:
      fixed_map: true
      agent_centric: true
  log:
    tensorboard: false
  checkpoint_every: 10
eval:
  episodes: 100
  seed: 0
  splits:
  - iid
  - depth
  - conjuncts
cpus_per_run: 1
