# Issue 8, the 1M-frame budget continued (after letterworld-1m.yaml and letterworld-1m-b.yaml):
# the remaining baselines (DFA, DeepLTL, LSTM, Transformer, HGT) from the 151,552-frame
# LetterWorld sweep continued to 1M frames, so every encoder of Table III has the same budget.
# Same env, base and eval as letterworld.yaml. The run folders (with their local checkpoints) were copied from
# results/sweep-letterworld/runs first.
#   lotus sweep configs/sweeps/letterworld-1m-c.yaml --out results/sweep-letterworld-1m-c
name: letterworld
env: letterworld
encoders: [dfa, deepltl, lstm, transformer, hgt]
task_types: [partially_ordered, avoidance]
seeds: [1, 2, 3]
frames: 1000000
base:
  env: {options: {fixed_map: true, agent_centric: true}}
  log: {tensorboard: false}
  checkpoint_every: 10
eval: {episodes: 100, seed: 0, splits: [iid, depth, conjuncts]}
cpus_per_run: 1
