name: lotus-sensitivity
env: letterworld
encoders:
- lotus
task_types:
- partially_ordered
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
  ref: {}
  tlpgw003:
    representation:
      tlpg_weight: 0.03
  tlpgw03:
    representation:
      tlpg_weight: 0.3
  bisimw01:
    representation:
      bisim_weight: 0.1
  bisimw2:
    representation:
      bisim_weight: 2.0
  std003:
    representation:
      init_std: 0.03
  std03:
    representation:
      init_std: 0.3
  pairsall:
    representation:
      pairs: all
  dyn64:
    representation:
      dynamics_hidden:
      - 64
  sigret:
    representation:
      tlpg_signal: return
  sigadv:
    representation:
      tlpg_signal: advantage
