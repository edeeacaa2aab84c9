# Screen (issue 32): No LTL on the toilet with the preset's running observation normalisation and
# reward scaling (ppo.norm_obs / ppo.norm_reward), one seed, 400k frames: the budget at which
# Stable-Baselines3's PPO with VecNormalize was measured (issue 32), beside the table's 400k runs
# without normalisation (results/dexart/toilet/).
#   WORKERS=1 bash scripts/frozen_sweep.sh configs/sweeps/dexart-norm-screen-toilet.yaml \
#       results/dexart/norm-screen/toilet COMMIT
name: dexart-norm-screen-toilet
env: toilet
encoders: [none]
seeds: [1]
frames: 400000
base:
  log: {tensorboard: false}
  checkpoint_every: 20
  threads: 1
eval: {episodes: 100, seed: 0, splits: [seen, unseen]}
