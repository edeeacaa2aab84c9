name: lotus-onpolicy-screen3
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
  representation:
    tlpg_update: clipped
    tlpg_signal: advantage
    tlpg_dual_clip: 3.0
eval:
  episodes: 100
  seed: 0
  splits:
  - iid
  - depth
  - conjuncts
cpus_per_run: 1
variants:
  aux_small_joint:
    representation:
      init_std: 0.02
      encoder_grad: all
      tlpg_weight: 0.01
      bisim_weight: 0.01
      clip_groups: joint
