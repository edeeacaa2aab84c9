name: letterworld
env: letterworld
encoders:
- rgtn
- lotus
- rgcn
- none
- deepltl
- cdfa
- lstm
- hgt
- transformer
- dfa
task_types:
- avoidance
- partially_ordered
seeds:
- 1
- 2
- 3
frames: 150000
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
