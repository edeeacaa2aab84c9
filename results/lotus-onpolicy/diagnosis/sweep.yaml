name: lotus-onpolicy-diagnosis
env: letterworld
encoders:
- lotus
task_types:
- avoidance
seeds:
- 1
frames: 300000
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
variants:
  heads_mean:
    representation:
      heads_input: mean
  tanh:
    representation:
      mean_squash: tanh
