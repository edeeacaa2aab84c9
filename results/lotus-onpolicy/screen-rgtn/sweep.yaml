name: lotus-onpolicy-screen-rgtn
env: letterworld
encoders:
- rgtn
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
