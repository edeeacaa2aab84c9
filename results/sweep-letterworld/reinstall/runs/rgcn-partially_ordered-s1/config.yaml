env:
  name: letterworld
  tasks: Eventually_1_5_1_4
  num_envs: 16
  options:
    fixed_map: true
    agent_centric: true
encoder:
  name: rgcn
  options: {}
agent:
  obs_net: auto
  actor_hidden:
  - 64
  - 64
  - 64
  critic_hidden:
  - 64
  - 64
  task_grad: rl
representation:
  encoder_grad: null
  tlpg_weight: null
  bisim_weight: null
  dynamics_weight: null
  tlpg_signal: null
  init_std: null
  min_std: null
  max_std: null
  gamma: null
  dynamics_hidden: null
  pairs: null
  bisim_latent: null
  bisim_scale: null
  bisim_transition: null
  sample_at_eval: null
ppo:
  num_steps: 128
  gamma: 0.94
  gae_lambda: 0.95
  lr: 0.0003
  adam_eps: 1.0e-08
  epochs: 4
  batch_size: 256
  clip: 0.2
  clip_vloss: true
  ent_coef: 0.01
  vf_coef: 0.5
  max_grad_norm: 0.5
  norm_adv: false
  timeout_as_terminal: true
log:
  interval: 1
  tensorboard: false
  progress: false
frames: 150000
seed: 1
out: /tmp/t38/rerun-lw/runs/rgcn-partially_ordered-s1
device: cpu
threads: 1
checkpoint_every: 10
deterministic: false
