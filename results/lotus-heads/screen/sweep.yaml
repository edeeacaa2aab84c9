name: lotus-heads-screen
env: letterworld
encoders:
- lotus
task_types:
- avoidance
seeds:
- 1
- 2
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
  default: {}
  mean_plus_noise:
    representation:
      heads_input: mean_plus_noise
