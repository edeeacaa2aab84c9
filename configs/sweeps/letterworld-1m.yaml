# Issue 8's budget check and issue 5's longer study: RGTN, LOTUS and No LTL from the 151,552-frame
# LetterWorld sweep continued to 1M frames (same env, base and eval as letterworld.yaml). The run
# folders (with their local checkpoints) were copied from results/sweep-letterworld/runs first.
#   lotus sweep configs/sweeps/letterworld-1m.yaml --out results/sweep-letterworld-1m
name: letterworld
env: letterworld
encoders: [rgtn, lotus, none]
task_types: [avoidance, partially_ordered]
seeds: [1, 2, 3]
frames: 1000000
base:
  env: {options: {fixed_map: true, agent_centric: true}}
  log: {tensorboard: false}
  checkpoint_every: 10
eval: {episodes: 100, seed: 0, splits: [iid, depth, conjuncts]}
cpus_per_run: 1
