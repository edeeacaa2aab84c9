# Does LOTUS lose to RGTN because its heads see a stale ψ̂ in PPO's updates? Under the `lotus`
# default the heads are fed the stored ψ̂_π in every minibatch, so PPO's ratio and clip do not see
# the encoder's move of ψ̂ (on ZoneEnv the policy the next rollout acts with is 10-19x further
# from the rollout's, in approx KL, than the update's ratio says: results/sweep-zones/
# stale_heads.txt). `mean_plus_noise` feeds the current ψ̂ plus the rollout's noise instead.
# Screen as issue 17's (docs/results.md §2): avoidance, 300k frames, seeds 1-2, training success
# only; `default` reruns screen3's arm on this code as the control.
#   bash scripts/frozen_sweep.sh configs/sweeps/lotus-heads-screen.yaml results/lotus-heads/screen COMMIT
name: lotus-heads-screen
env: letterworld
encoders: [lotus]
task_types: [avoidance]
seeds: [1, 2]
frames: 300000
base:
  env: {options: {fixed_map: true, agent_centric: true}}
  log: {tensorboard: false}
  checkpoint_every: 10
eval: {episodes: 100, seed: 0, splits: [iid, depth, conjuncts]}
cpus_per_run: 1
variants:
  default: {}
  mean_plus_noise: {representation: {heads_input: mean_plus_noise}}
