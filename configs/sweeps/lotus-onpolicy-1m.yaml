# Issue 17's study at Table III's budget: the new LOTUS default (the best screened arm that still
# uses TLPG and the bisimulation loss) and TLPG (the same without the bisimulation term), both task
# families, 3 seeds, 1M frames; env, base and eval as letterworld-1m.yaml, whose RGTN and No LTL
# runs (and the paper-literal LOTUS runs, now `lotus_paper`) they are compared with.
#   bash scripts/frozen_sweep.sh configs/sweeps/lotus-onpolicy-1m.yaml results/lotus-onpolicy/study-1m
name: lotus-onpolicy-1m
env: letterworld
encoders: [lotus, tlpg]
task_types: [avoidance, partially_ordered]
seeds: [1, 2, 3]
frames: 1000000
base:
  env: {options: {fixed_map: true, agent_centric: true}}
  log: {tensorboard: false}
  checkpoint_every: 10
eval: {episodes: 100, seed: 0, splits: [iid, depth, conjuncts]}
cpus_per_run: 1
