env:
  name: toilet
  tasks: F (lid_approached & F (lid_grasped & F lid_opened))
  num_envs: 16
  options: {}
encoder:
  name: lstm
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
  tlpg_update: null
  tlpg_clip: null
  tlpg_dual_clip: null
  sample_every: null
  heads_input: null
  clip_groups: null
  encoder_lr_scale: null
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
  mean_squash: null
algo:
  name: ppo
ppo:
  num_steps: 250
  gamma: 0.99
  gae_lambda: 0.95
  lr: 0.0003
  adam_eps: 1.0e-08
  epochs: 10
  batch_size: 500
  clip: 0.2
  clip_vloss: false
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  norm_adv: true
  timeout_as_terminal: true
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  clip_reward: 10.0
sac:
  gamma: 0.99
  tau: 0.005
  encoder_tau: 0.005
  actor_lr: 0.0003
  critic_lr: 0.0003
  alpha_lr: 0.0003
  batch_size: 256
  buffer_size: 1000000
  learning_starts: 5000
  utd_ratio: 1.0
  alpha: 1.0
  entropy_backup: true
  autotune: true
  target_entropy: null
  actor_hidden:
  - 256
  - 256
  critic_hidden:
  - 256
  - 256
  max_grad_norm: null
  steps_per_iteration: 64
  addon_samples: redraw
  policy_head: auto
  task_target_entropy_factor: 0.5
  param_target_entropy_per_dim: -1.0
  task_alpha: null
  reward_scale: 1.0
  normalize_obs: false
log:
  interval: 1
  tensorboard: false
  progress: false
frames: 400000
seed: 1
out: results/dexart/table10/toilet-others/runs/lstm-toilet-s1
device: cpu
threads: 1
checkpoint_every: 20
deterministic: false
