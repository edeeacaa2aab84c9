# ZoneEnv's Table III for the methods that matter (issue 21): No LTL, R-GCN (LTL2Action), DeepLTL,
# RGTN and LOTUS (the current `lotus` variant), both task types, 3 seeds, 22M frames, ZoneEnv's
# published PPO settings (the `zones` preset, bounded action std). It shares results/sweep-zones
# with zones.yaml (same env, base and eval), so RGTN seed 1 of both families counts as done.
# Runs go seed by seed, each seed avoidance first, and within each in the order of `encoders`
# (LOTUS last).
#   bash scripts/frozen_sweep.sh configs/sweeps/zones-table3.yaml results/sweep-zones COMMIT
name: zones
env: zones
encoders: [none, rgcn, deepltl, rgtn, lotus]
task_types: [avoidance, partially_ordered]
seeds: [1, 2, 3]
frames: 22000000
base:
  log: {tensorboard: false}
  checkpoint_every: 2
eval: {episodes: 100, seed: 0, splits: [iid, depth, conjuncts]}
