# Issue 17's screen, second round (after the first showed every arm at the No-LTL level and the
# clipped ratios at e^±100): the dual-clipped surrogate, and two ways out of the scale mismatch
# between the encoder's per-update move of ψ̂ (~1.9 in L2 at PPO's lr) and ϱ = 0.1:
#   clip_lr01  TLPG + bisimulation only, the encoder and ϱ at 0.1x PPO's lr (ψ̂ moves ~0.06/update)
#   aux        the DBC reading (RL gradient + TLPG 0.1 + bisimulation 0.1), as in round one
#   aux_small  the DBC reading with weights 0.01 and ϱ = 0.02 (the gentlest that still uses both)
# Same budget and base as lotus-onpolicy-screen.yaml; arms are picked on training success only.
#   bash scripts/frozen_sweep.sh configs/sweeps/lotus-onpolicy-screen2.yaml results/lotus-onpolicy/screen2
name: lotus-onpolicy-screen2
env: letterworld
encoders: [lotus]
task_types: [avoidance]
seeds: [1, 2]
frames: 300000
base:
  env: {options: {fixed_map: true, agent_centric: true}}
  log: {tensorboard: false}
  checkpoint_every: 10
  representation: {tlpg_update: clipped, tlpg_signal: advantage, tlpg_dual_clip: 3.0}
eval: {episodes: 100, seed: 0, splits: [iid, depth, conjuncts]}
cpus_per_run: 1
variants:
  clip_lr01: {representation: {init_std: 0.1, encoder_lr_scale: 0.1}}
  aux: {representation: {init_std: 0.1, encoder_grad: all, tlpg_weight: 0.1, bisim_weight: 0.1}}
  aux_small: {representation: {init_std: 0.02, encoder_grad: all, tlpg_weight: 0.01,
                               bisim_weight: 0.01}}
