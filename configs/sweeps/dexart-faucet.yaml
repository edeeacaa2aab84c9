# The DexArt-like table (issue 20; the paper's "success rate on four manipulation scenarios"),
# category faucet: No LTL, RGTN and LOTUS, 3 seeds, PPO with DexArt's settings (the env preset),
# trained on the seen instances and evaluated on the seen and the unseen ones. The budget,
# 400k frames, comes from the screen (results/dexart/screen, docs/results.md §8).
#   bash scripts/dexart_table.sh COMMIT
name: dexart-faucet
env: faucet
encoders: [none, rgtn, lotus]
seeds: [1, 2, 3]
frames: 400000
base:
  log: {tensorboard: false}
  checkpoint_every: 20
eval: {episodes: 100, seed: 0, splits: [seen, unseen]}
