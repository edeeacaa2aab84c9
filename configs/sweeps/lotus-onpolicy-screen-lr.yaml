# Issue 17's screen, diagnostic arm: the clipped on-policy TLPG + bisimulation with the encoder
# and ϱ at 0.1x PPO's learning rate, so that one update moves ψ̂ by about ϱ (at 1x it moves it by
# ~19ϱ and the ratios are e^±100: results/lotus-onpolicy/README.md). Same budget and base as
# lotus-onpolicy-screen.yaml; a folder of its own because a sweep folder holds one variants list.
#   bash scripts/frozen_sweep.sh configs/sweeps/lotus-onpolicy-screen-lr.yaml results/lotus-onpolicy/screen-lr
name: lotus-onpolicy-screen-lr
env: letterworld
encoders: [lotus]
task_types: [avoidance]
seeds: [1, 2]
frames: 300000
base:
  env: {options: {fixed_map: true, agent_centric: true}}
  log: {tensorboard: false}
  checkpoint_every: 10
  representation: {tlpg_update: clipped, tlpg_signal: advantage}
eval: {episodes: 100, seed: 0, splits: [iid, depth, conjuncts]}
cpus_per_run: 1
variants:
  clip_lr01: {representation: {init_std: 0.1, encoder_lr_scale: 0.1}}
