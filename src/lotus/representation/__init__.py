"""LOTUS's task-representation add-on (paper §III-D/E, Alg. 1), for any RL algorithm.

Pure torch: no environment, encoder or algorithm imports (``variant`` alone looks up
``lotus.encoders.available()``, lazily, to validate names). Pieces: ``TaskPolicy`` (TLPG,
π = N(ψ̂, ϱ)), ``LatentDynamics`` (P̂(ψ̂' | ψ̂_π, a)), ``bisimulation_loss`` (eq. 7),
``tlpg_loss``/``tlpg_signal`` (eq. 3), all held by ``TaskRepresentation`` with its
``RepresentationConfig`` (routing ``encoder_grad`` in rl | tlpg | tlpg+bisim | all), and
``variant(name)`` for experiment names (``rgtn``, ``tlpg``, ``lotus``, ``rgcn+lotus``, ...).

Integration (PPO; an off-policy algorithm does the same with its replay batch)
-----------------------------------------------------------------------------
0. Build: ``encoder_name, rcfg = variant(name)``; if ``rcfg`` is not None,
   ``rep = TaskRepresentation(encoder.output_dim, action_dim, discrete, rcfg)`` with
   ``action_dim = n`` for Discrete(n) (``discrete=True``) or ``prod(shape)`` for a Box. Make it a
   submodule of the agent (``agent.representation = rep``) so ``agent.parameters()`` — the
   optimiser, gradient clipping, ``state_dict``/checkpoints — include ϱ and P̂.
   Set ``rcfg.gamma`` to the run's discount.
1. Rollout step t (no grad): ``mean = encoder(φ_t)``; ``psi_pi, psi_logp = rep.sample(mean,
   gen)``; the heads get ``rep.embed_for_policy(mean, psi_pi)`` (== psi_pi). Store per step:
   ``psi_pi [N, d]``, ``psi_logp [N]`` (diagnostic; eq. 3 recomputes log π) and ``psi_mean
   [N, d]`` (= mean), besides the usual obs/task/action/reward/ends.
2. After the rollout: ``next_mean = next_step(psi_mean, encoder(φ_T))`` (the mean after the
   last step as the final row), so ``next_mean[t] = ψ̂_{t+1}``; ``ends`` masks the rows where an
   episode ended (there the next row is a new episode).
3. Every minibatch (with grad): ``mean = encoder(φ_t)`` with the CURRENT weights (the graph the
   representation losses reach the encoder through); the heads get
   ``rep.embed_for_policy(mean, psi_pi_stored)`` — detached unless routing has ``rl``, so under
   ``tlpg``/``tlpg+bisim`` the PPO loss never reaches the encoder; then
   ``terms = rep.losses(RepresentationBatch(mean, psi_pi, actions, rewards, next_mean, ends,
   returns=..., advantages=..., values=...), generator)`` and
   ``loss = ppo_loss + rep.total(terms)``; one ``backward`` and one optimiser step. Log the
   three terms and ``rep.stats()``.
   Gradient clipping: under ``tlpg+bisim`` the encoder's gradient comes only from these terms;
   one global ``clip_grad_norm_`` over all parameters lets a large TLPG gradient shrink the PPO
   step of the heads, so clip the representation side (encoder + rep) and the heads separately.
4. Evaluation: the heads get ``rep.eval_embedding(mean)`` (the mean unless ``sample_at_eval``).

Without a representation (``rcfg is None``) the heads take ``mean`` and the PPO loss trains the
encoder, exactly as today.
"""

from lotus.representation.bisimulation import (
    PAIRS,
    bisimulation_loss,
    permutation_pairs,
    w2_diag_gaussian,
)
from lotus.representation.config import ROUTES, RepresentationConfig
from lotus.representation.dynamics import LatentDynamics
from lotus.representation.losses import (
    TLPG_SIGNALS,
    discounted_returns,
    next_step,
    tlpg_loss,
    tlpg_signal,
)
from lotus.representation.module import (
    LOSS_NAMES,
    RepresentationBatch,
    TaskRepresentation,
    total,
)
from lotus.representation.policy import TaskPolicy
from lotus.representation.variants import ADDONS, variant, variants

__all__ = [
    "ADDONS",
    "LOSS_NAMES",
    "PAIRS",
    "ROUTES",
    "TLPG_SIGNALS",
    "LatentDynamics",
    "RepresentationBatch",
    "RepresentationConfig",
    "TaskPolicy",
    "TaskRepresentation",
    "bisimulation_loss",
    "discounted_returns",
    "next_step",
    "permutation_pairs",
    "tlpg_loss",
    "tlpg_signal",
    "total",
    "variant",
    "variants",
    "w2_diag_gaussian",
]
