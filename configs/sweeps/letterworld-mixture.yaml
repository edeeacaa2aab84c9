# Issue 37: one LetterWorld agent for any task. RGTN, DeepLTL, R-GCN and LOTUS trained on the
# mixture curriculum (task type `mixture`: avoidance + reach-avoid + partially ordered, one family
# per episode, deepening to the Depth↑ splits' depth as success reaches 0.9; held-out styles never
# drawn; lotus.ltl.samplers.MixtureCurriculum), 2 seeds, a 150-step limit (the issue's target),
# evaluated on the held-out formula styles and on each family's own i.i.d. and Depth↑ splits.
#   lotus sweep configs/sweeps/letterworld-mixture.yaml --out results/sweep-letterworld-mixture
#
# Budget, from a measured speed: a 20,480-frame RGTN run on this curriculum (timeout 150, one
# torch thread, OMP_NUM_THREADS=1, nice 5) on the 2-core development machine, CONTENDED by two
# niced training sweeps (load average 6.7): 366 frames/s of wall time (progress.csv's fps,
# 313-409 per update), the process getting a third of a core (20.0 s of user CPU in 74.6 s of
# wall, start-up included), so >= 1,020 frames per CPU-second of its own.
#   RGTN at 3M frames:  3,000,000 / 1,020 = 2,940 CPU-s = 0.82 core-h (uncontended core).
#   The others, by `lotus cost`'s LetterWorld partially-ordered epochs (docs/benchmarks.md) as a
#   multiple of RGTN's (10.68 s): R-GCN 5.39 (0.50x) 0.41 core-h, DeepLTL 7.54 (0.71x) 0.58,
#   LOTUS 12.19 (1.14x) 0.93. One seed: 0.82 + 0.41 + 0.58 + 0.93 = 2.74 core-h.
#   Evaluation: 11 splits x 100 episodes x <= 150 steps = <= 165,000 acting steps a run, at
#   most 0.05 core-h; 8 runs 0.4 core-h.
#   Total: 2 x 2.74 + 0.4 = 5.9 core-h: ~3 h on both cores of an idle 2-core machine, or
#   3M / 366 = 8,200 s = 2.3 h per RGTN run at the contended speed measured. `frames` can grow
#   later: a second `lotus sweep` continues every run from its checkpoint.
# DeepLTL cannot take depth_partially_ordered (up to 4 sequences of 15 steps: automata past its
# 10,000-state bound): the sweep records it as not evaluated. The single-family agents to
# compare with are the letterworld sweeps' (evaluate them on the style splits with
# `lotus eval <run> --tasks Repeated_3_5 --env-option timeout=150`, one per style).
name: letterworld-mixture
env: letterworld
encoders: [rgtn, deepltl, rgcn, lotus]
task_types: [mixture]
seeds: [1, 2]
frames: 3000000
base:
  env: {options: {fixed_map: true, agent_centric: true, timeout: 150}}
  log: {tensorboard: false}
  checkpoint_every: 10
eval:
  episodes: 100
  seed: 0
  splits: [iid, iid_avoidance, iid_partially_ordered, iid_reach_avoid, depth_avoidance,
           depth_partially_ordered, repeated, disjunctive, until_chain, eventually_until,
           implication]
cpus_per_run: 1
