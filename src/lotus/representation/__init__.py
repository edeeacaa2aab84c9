"""LOTUS's task-representation add-on (paper §III-D/E, Alg. 1), for any RL algorithm.

Pure torch: no environment, encoder or algorithm imports (``variant`` alone looks up
``lotus.encoders.available()``, lazily, to validate names). Pieces: ``TaskPolicy`` (TLPG,
π = N(ψ̂, ϱ)), ``LatentDynamics`` (P̂(ψ̂' | ψ̂_π, a)), ``bisimulation_loss`` (eq. 7),
``tlpg_loss``/``tlpg_signal`` (eq. 3), all held by ``TaskRepresentation`` with its
``RepresentationConfig`` (routing ``encoder_grad`` in rl | tlpg | tlpg+bisim | all), and
``variant(name)`` for experiment names (``rgtn``, ``tlpg``, ``lotus``, ``rgcn+lotus``, ...).

Integration with ``lotus.rl.ppo`` (an off-policy algorithm does the same on its replay batch)
------------------------------------------------------------------------------------------------
PPO's hooks: ``Agent.rollout_embedding / update_embedding / eval_embedding``, ``PPO.batch_hooks``,
``PPO.extra_losses``, ``PPO.clip_groups``. With ``rep = agent.representation``:

0. Build BEFORE ``PPO(...)`` (its optimiser takes ``agent.parameters()`` when constructed)::

       enc_name, rcfg = variant(name)        # rcfg None: a plain agent, nothing below applies
       rcfg = rcfg.replace(gamma=ppo_cfg.gamma)
       agent.representation = TaskRepresentation(agent.task_dim, action_dim, discrete, rcfg)

   ``action_dim`` = n for ``Discrete(n)`` (``discrete=True``), ``prod(shape)`` for a ``Box``. As a
   submodule, ϱ and P̂ are in the optimiser, the gradient clipping and ``state_dict``
   (checkpoints). Keep ``agent.task_grad="rl"``: the representation does the detaching, and
   ``"none"`` would also cut the ``rl``/``all`` routes.
1. Agent hooks (rollouts run under ``inference_mode``; ``sample`` needs no grad)::

       rollout_embedding(mean):  psi, logp = rep.sample(mean, rollout_gen)
                                 return psi, {"psi_pi": psi, "psi_logp": logp}
       update_embedding(mean, extras): return rep.embed_for_policy(mean, extras["psi_pi"])
       eval_embedding(mean):           return rep.eval_embedding(mean)

   The heads see the stored ψ̂_π, detached unless the routing has ``rl``. ``psi_logp`` is the
   clipped update's denominator π_old(ψ̂_π); the loss recomputes log π under the current encoder
   and ϱ for the ratio. (Task-level sampling holds one ψ̂_π per formula segment instead and
   stores ``psi_draw``, which marks the rows where it was drawn; see
   ``lotus.experiments.representation_hooks``.)
2. ``batch_hook`` (once per rollout, before the epochs, while ``ppo.cache`` still holds the
   rollout's encodings): the dynamics target ψ̂_{t+1}, rows ``t * N + i`` like the batch::

       ids = np.concatenate([buf.tasks[1:], ppo.obs["task"][None]]).reshape(-1)
       batch["extras"]["next_mean"] = ppo.cache(ids)

   Rows where ``ends = 1`` hold the next episode's task; the losses mask them. (Equivalently,
   store ``psi_mean`` per step and use ``next_step(psi_mean, cache(obs["task"]))``.)
3. ``extra_losses`` hook (every minibatch; ``out.task_embedding`` is ψ̂ with its graph, from the
   current weights)::

       terms = rep.losses(RepresentationBatch(
           out.task_embedding, mb.extras["psi_pi"], mb.actions, mb.rewards,
           mb.extras["next_mean"], mb.ends, returns=mb.returns, advantages=mb.advantages,
           values=mb.values, old_log_prob=mb.extras["psi_logp"]), loss_gen)
       return {f"rep_{k}": v for k, v in rep.weighted(terms).items()}

   Every term a hook returns is added to the loss, so return the weighted, routed terms only
   (``rep.weighted``; their sum is ``rep.total(terms)``) and log ``rep.stats()`` (ϱ) apart.
   One ``backward``, one optimiser step, as now.
4. ``clip_groups``: clip ``[*agent.encoder.parameters(), *rep.policy.parameters()]`` apart
   from the heads (in one global clip a large representation gradient would shrink the heads'
   PPO step), and the dynamics model alone; ``config.clip_groups="joint"`` keeps RGTN's clipping
   of heads and encoder together when the RL loss reaches the encoder.
5. Generators: ``rollout_gen`` and ``loss_gen`` are ``torch.Generator``s (a CPU one is fine for a
   CUDA run); save them with the checkpoint, as ``shuffle_rng`` is.

Without a representation (``rcfg is None``) the heads take ψ̂ and the PPO loss trains the encoder,
exactly as before.
"""

from lotus.representation.bisimulation import (
    PAIRS,
    bisimulation_loss,
    permutation_pairs,
    w2_diag_gaussian,
    w2_l1_diag_gaussian,
)
from lotus.representation.config import ROUTES, RepresentationConfig
from lotus.representation.dynamics import LatentDynamics
from lotus.representation.losses import (
    TLPG_SIGNALS,
    clipped_tlpg_loss,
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
    weighted,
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
    "clipped_tlpg_loss",
    "discounted_returns",
    "next_step",
    "permutation_pairs",
    "tlpg_loss",
    "tlpg_signal",
    "total",
    "variant",
    "variants",
    "w2_diag_gaussian",
    "w2_l1_diag_gaussian",
    "weighted",
]
