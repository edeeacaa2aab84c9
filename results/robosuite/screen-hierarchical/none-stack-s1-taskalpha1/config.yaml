env:
  name: stack
  tasks: F (cube_grasped & F (cube_lifted & F cube_stacked))
  num_envs: 1
  options:
    action_space: primitives
    primitive_episode_length: 15
encoder:
  name: none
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
  name: sac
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
sac:
  gamma: 0.99
  tau: 0.005
  encoder_tau: 0.005
  actor_lr: 0.0003
  critic_lr: 0.0003
  alpha_lr: 0.0003
  batch_size: 256
  buffer_size: 100000
  learning_starts: 1000
  utd_ratio: 1.0
  alpha: 0.01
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
  steps_per_iteration: 100
  addon_samples: redraw
  policy_head: auto
  task_target_entropy_factor: 0.5
  param_target_entropy_per_dim: -1.0
  task_alpha: 1.0
  reward_scale: 1.0
  normalize_obs: false
log:
  interval: 1
  tensorboard: false
  progress: false
frames: 4000
seed: 1
out: results/robosuite/screen-hierarchical/none-stack-s1-taskalpha1
device: cpu
threads: 1
checkpoint_every: 10
deterministic: false
