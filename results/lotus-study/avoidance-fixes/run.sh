#!/usr/bin/env bash
# Issue 5: two candidate fixes for LOTUS on avoidance, seed 1, 300k frames, the sweep's settings
# (LetterWorld preset). Compare with results/sweep-letterworld-1m/runs/{lotus,rgtn}-avoidance-s1.
#   PYTHONPATH=<frozen src> bash results/lotus-study/avoidance-fixes/run.sh
set -euo pipefail
out=results/lotus-study/avoidance-fixes
for fix in mean_squash=tanh tlpg_signal=advantage; do
  name=${fix/=/-}
  .venv/bin/lotus train --env letterworld --encoder lotus --tasks Until_1_3_1_2 --frames 3e5 \
    --seed 1 --out $out/$name --threads 1 --no-progress log.tensorboard=false \
    checkpoint_every=10 representation.$fix
done
# Control: RGTN frozen at its random initialisation (no loss reaches the encoder), so the heads
# learn from random task features. Is a trained LOTUS encoder better or worse than none at all?
.venv/bin/lotus train --env letterworld --encoder rgtn --tasks Until_1_3_1_2 --frames 3e5 \
  --seed 1 --out $out/rgtn-frozen --threads 1 --no-progress log.tensorboard=false \
  checkpoint_every=10 agent.task_grad=none
# The RL gradient put back and the mean bounded together (launched separately, same settings).
.venv/bin/lotus train --env letterworld --encoder lotus --tasks Until_1_3_1_2 --frames 3e5 \
  --seed 1 --out $out/all-tanh --threads 1 --no-progress log.tensorboard=false \
  checkpoint_every=10 representation.encoder_grad=all representation.mean_squash=tanh
# RGTN trained by RL whose heads see LOTUS's sampled ψ̂_π (noise ϱ = 0.1, no TLPG, no bisim):
# is the rollout noise alone what hurts?
.venv/bin/lotus train --env letterworld --encoder lotus --tasks Until_1_3_1_2 --frames 3e5 \
  --seed 1 --out $out/noise-only --threads 1 --no-progress log.tensorboard=false \
  checkpoint_every=10 representation.encoder_grad=all representation.tlpg_weight=0 \
  representation.bisim_weight=0
