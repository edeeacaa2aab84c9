# Issue 8, the 1M-frame budget continued (after letterworld-1m.yaml): R-GCN (LTL2Action) and
# cDFA from the 151,552-frame LetterWorld sweep continued to 1M frames; with RGTN and LOTUS at
# 1M they are the four methods of the paper's long-task table (XIII). Same env, base and eval as
# letterworld.yaml. The run folders (with their local checkpoints) were copied from
# results/sweep-letterworld/runs first.
#   lotus sweep configs/sweeps/letterworld-1m-b.yaml --out results/sweep-letterworld-1m-b
name: letterworld
env: letterworld
encoders: [rgcn, cdfa]
task_types: [partially_ordered, avoidance]
seeds: [1, 2, 3]
frames: 1000000
base:
  env: {options: {fixed_map: true, agent_centric: true}}
  log: {tensorboard: false}
  checkpoint_every: 10
eval: {episodes: 100, seed: 0, splits: [iid, depth, conjuncts]}
cpus_per_run: 1
