# Issue 17's screen: RGTN itself on the screen's code and budget, the control every arm is read
# against (the 1M-frame RGTN runs of results/sweep-letterworld-1m began on older code).
#   bash scripts/frozen_sweep.sh configs/sweeps/lotus-onpolicy-screen-rgtn.yaml results/lotus-onpolicy/screen-rgtn
name: lotus-onpolicy-screen-rgtn
env: letterworld
encoders: [rgtn]
task_types: [avoidance]
seeds: [1, 2]
frames: 300000
base:
  env: {options: {fixed_map: true, agent_centric: true}}
  log: {tensorboard: false}
  checkpoint_every: 10
eval: {episodes: 100, seed: 0, splits: [iid, depth, conjuncts]}
cpus_per_run: 1

