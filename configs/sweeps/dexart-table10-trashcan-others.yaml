# The ten-row DexArt-like table (issue 32), category trashcan, the paper's other baselines with 2 seeds:
# DFA, LSTM, T2TL (transformer), LTL2Action (R-GCN), HGT, cDFA and DeepLTL; same settings as
# dexart-table10-trashcan-main.yaml.
#   WORKERS=1 bash scripts/frozen_sweep.sh configs/sweeps/dexart-table10-trashcan-others.yaml \
#       results/dexart/table10/trashcan-others COMMIT
name: dexart-table10-trashcan-others
env: trashcan
encoders: [dfa, lstm, transformer, rgcn, hgt, cdfa, deepltl]
seeds: [1, 2]
frames: 400000
base:
  log: {tensorboard: false}
  checkpoint_every: 20
  threads: 1
eval: {episodes: 100, seed: 0, splits: [seen, unseen, unseen_scale]}
