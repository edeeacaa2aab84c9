# Screen (issue 32): RGTN and LOTUS on the toilet with the preset's normalisation, seed 1, 400k
# frames, beside No LTL's normalisation screen (dexart-norm-screen-toilet.yaml); evaluated on the
# seen objects, the harder unseen ones and the scale-only unseen ones.
#   WORKERS=1 bash scripts/frozen_sweep.sh configs/sweeps/dexart-norm-methods-toilet.yaml \
#       results/dexart/norm-screen-methods/toilet COMMIT
name: dexart-norm-methods-toilet
env: toilet
encoders: [rgtn, lotus]
seeds: [1]
frames: 400000
base:
  log: {tensorboard: false}
  checkpoint_every: 20
  threads: 1
eval: {episodes: 100, seed: 0, splits: [seen, unseen, unseen_scale]}
