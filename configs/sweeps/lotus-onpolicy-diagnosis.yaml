# Issue 17's diagnosis of the default's deficit: at 1M frames its ‖ψ̂‖ grows ~2x faster than
# RGTN's (15 vs ~8) while ϱ stays at 0.02. Hypothesis: with fixed sampling noise in what the heads
# see, the RL gradient raises ψ̂'s scale to beat the noise. Two arms of the default, seed 1, 300k
# avoidance frames: the heads on the mean (no noise; TLPG then has nothing to act on) and ψ̂
# bounded by tanh (the noise keeps its relative size).
#   bash scripts/frozen_sweep.sh configs/sweeps/lotus-onpolicy-diagnosis.yaml results/lotus-onpolicy/diagnosis
name: lotus-onpolicy-diagnosis
env: letterworld
encoders: [lotus]
task_types: [avoidance]
seeds: [1]
frames: 300000
base:
  env: {options: {fixed_map: true, agent_centric: true}}
  log: {tensorboard: false}
  checkpoint_every: 10
eval: {episodes: 100, seed: 0, splits: [iid, depth, conjuncts]}
cpus_per_run: 1
variants:
  heads_mean: {representation: {heads_input: mean}}
  tanh: {representation: {mean_squash: tanh}}
