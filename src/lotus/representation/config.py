"""``RepresentationConfig``: every knob of the LOTUS add-on, validated on construction.

The field defaults are the on-policy reading of LOTUS as published (TLPG and bisimulation alone
train the encoder: the ``lotus_onpolicy`` variant); the ``lotus`` variant overrides a few of them
with the measured default (``lotus.representation.variants.LOTUS_DEFAULT``). The weights, pairing,
dynamics size and signal were checked by a one-seed screen on partially-ordered LetterWorld tasks
(docs/results.md §2, results/lotus-study/sensitivity), the update form and sampling by issue 17's
study (results/lotus-onpolicy):

- ``encoder_grad="tlpg+bisim"``: LOTUS as published; the RL loss does not reach the encoder.
- ``tlpg_update="clipped"``, ``tlpg_clip=0.2``, ``tlpg_dual_clip=3.0``: PPO's surrogate on the
  task policy against the log-probability stored at sampling (``reinforce``: eq. 3 unclipped,
  which ran away on negative rewards); the dual clip caps the negative-signal rows at 3|A|.
- ``tlpg_signal="advantage"``: the critic's GAE advantage (``reward`` is eq. 3's r̃).
- ``sample_every="step"``: a fresh ψ̂_π per env step; ``segment`` holds one per task segment.
- ``heads_input="sample"``: the heads act on ψ̂_π (TLPG needs its samples to be acted on); in an
  update they see the stored ψ̂_π itself, so PPO's ratio does not see the encoder's move of ψ̂.
  ``"mean_plus_noise"``: the same in rollouts, and in updates ψ̂ under the current weights plus
  the row's rollout noise (ψ̂_π − ψ̂ then), as RGTN's heads see the current ψ̂. ``"mean"``: ψ̂.
- ``clip_groups="apart"``: heads clipped apart from the encoder and ϱ; ``joint`` is RGTN's.
- ``encoder_lr_scale=1.0``: the encoder's and ϱ's learning rate relative to the RL algorithm's.
- ``tlpg_weight=0.1``: the TLPG gradient on the mean is r̃·ε/ϱ per dimension, i.e. ~10× r̃ at
  ϱ = 0.1, so it is scaled down to the size of a PPO policy-loss gradient.
- ``bisim_weight=0.5``: DBC's ``bisim_coef``.
- ``dynamics_weight=1.0``: the dynamics model only feeds the bisimulation target, and its
  parameters are its own, so its weight only sets its learning rate.
- ``init_std=0.1, min_std=0.01, max_std=1.0``: encoder outputs (RGTN's LayerNorm → Linear) are
  O(1) per dimension, so 0.1 is noise that explores without drowning the task.
- ``gamma=0.99``: DBC's discount for the bisimulation target (must be < 1 for the metric to
  exist); set it to the RL discount of the run (LetterWorld 0.94, ZoneEnv 0.998).
- ``dynamics_hidden=[256]``: one hidden layer, DBC's transition model shape at half the width.
- ``pairs="permutation"``: DBC's pairing; ``"all"`` uses every pair of the batch (B² work).
- ``bisim_latent="sample"``: eq. (7) puts the distance on sampled ψ̂_π (reparameterised, so
  ϱ is shaped too); ``"mean"`` puts it on ψ̂ as DBC does.
- ``bisim_scale="batch"``: the "comparable scale" the paper enforces in the latent space before
  eq. (7): both the latent distances and the targets are divided by their batch means, so the
  loss shapes how task distances compare and cannot shrink the whole latent space.
  ``"absolute"`` is eq. (7) in raw units; under LetterWorld's sparse reward (|r_i − r_j| = 0 for
  ~99% of pairs) its fixed point is the all-equal latent and it collapses the task embeddings
  within a few updates (mean pairwise L1 6.5 → 0.07 in 20 updates; results/lotus-vs-rgtn/
  collapse-fix.md), which ``bisim_latent=mean``, ``bisim_transition=w2_l1`` and
  ``encoder_grad=all`` do not prevent.
- ``bisim_transition="w2"``: eq. (7)'s W₂ of P̂'s Gaussians (Euclidean); ``"w2_l1"`` sums the
  per-coordinate W₂ instead, the transition distance in the latent's own L1 ground metric.
- ``sample_at_eval=False``: evaluate on the mean ψ̂ (the policy's mode).
- ``mean_squash="none"``: ψ̂ is the encoder output. ``"tanh"`` bounds it to (-1, 1) per
  dimension. Nothing else bounds ψ̂ under TLPG: its gradient on the mean is r̃·ε/ϱ, a random walk
  wherever r̃ ≠ 0 is frequent (avoidance tasks: every violation is −1), and the batch-scaled
  bisimulation loss is blind to scale. Measured on LetterWorld avoidance: mean |ψ̂|₁ 21 (RGTN)
  vs 135-187 (LOTUS) at 151k frames and 2,637 at 1M (docs/results.md §2). Under the ``lotus``
  default ψ̂ grows as well with TLPG off, from the RL gradient through heads fed the stored ψ̂_π,
  and shrinks under ``heads_input=mean_plus_noise`` or ``mean`` (ZoneEnv, docs/results.md §4,
  "What makes ‖ψ̂‖ grow").
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

# The choices of the string settings. Here, not beside the losses that use them
# (``bisimulation``, ``losses`` import them from here), so this module imports no torch and the run
# config can be checked before torch is loaded.
PAIRS = ("permutation", "all")
SCALES = ("absolute", "batch")
TRANSITIONS = ("w2", "w2_l1")
TLPG_SIGNALS = ("reward", "return", "advantage")

# Which loss terms may change the encoder, per routing choice.
ROUTES: dict[str, frozenset[str]] = {
    "rl": frozenset({"rl"}),
    "tlpg": frozenset({"tlpg"}),
    "tlpg+bisim": frozenset({"tlpg", "bisim"}),
    "all": frozenset({"rl", "tlpg", "bisim"}),
}
BISIM_LATENTS = ("sample", "mean")
MEAN_SQUASHES = ("none", "tanh")
TLPG_UPDATES = ("clipped", "reinforce")
SAMPLE_EVERY = ("step", "segment")
HEADS_INPUTS = ("sample", "mean_plus_noise", "mean")
CLIP_GROUPINGS = ("apart", "joint")


@dataclass(kw_only=True)
class RepresentationConfig:
    encoder_grad: str = "tlpg+bisim"  # rl | tlpg | tlpg+bisim | all
    tlpg_weight: float = 0.1
    bisim_weight: float = 0.5
    dynamics_weight: float = 1.0
    tlpg_signal: str = "advantage"  # advantage | reward | return
    tlpg_update: str = "clipped"  # clipped | reinforce
    tlpg_clip: float = 0.2
    tlpg_dual_clip: float = 3.0  # 0: off
    sample_every: str = "step"  # step | segment
    heads_input: str = "sample"  # sample | mean_plus_noise | mean
    clip_groups: str = "apart"  # apart | joint
    encoder_lr_scale: float = 1.0
    init_std: float = 0.1
    min_std: float = 0.01
    max_std: float = 1.0
    gamma: float = 0.99
    dynamics_hidden: list[int] = field(default_factory=lambda: [256])
    pairs: str = "permutation"  # permutation | all
    bisim_latent: str = "sample"  # sample | mean
    bisim_scale: str = "batch"  # batch | absolute
    bisim_transition: str = "w2"  # w2 | w2_l1
    sample_at_eval: bool = False
    mean_squash: str = "none"  # none | tanh

    def __post_init__(self) -> None:
        _choice("encoder_grad", self.encoder_grad, list(ROUTES))
        _choice("tlpg_signal", self.tlpg_signal, TLPG_SIGNALS)
        _choice("pairs", self.pairs, PAIRS)
        _choice("bisim_latent", self.bisim_latent, BISIM_LATENTS)
        _choice("bisim_scale", self.bisim_scale, SCALES)
        _choice("bisim_transition", self.bisim_transition, TRANSITIONS)
        _choice("mean_squash", self.mean_squash, MEAN_SQUASHES)
        _choice("tlpg_update", self.tlpg_update, TLPG_UPDATES)
        _choice("sample_every", self.sample_every, SAMPLE_EVERY)
        _choice("heads_input", self.heads_input, HEADS_INPUTS)
        _choice("clip_groups", self.clip_groups, CLIP_GROUPINGS)
        if not self.encoder_lr_scale > 0.0:
            raise ValueError("representation.encoder_lr_scale: must be > 0, got "
                             f"{self.encoder_lr_scale}")
        if self.tlpg_dual_clip != 0.0 and not self.tlpg_dual_clip > 1.0:
            raise ValueError("representation.tlpg_dual_clip: 0 (off) or > 1, got "
                             f"{self.tlpg_dual_clip}")
        if not 0.0 < self.tlpg_clip < 1.0:
            raise ValueError(f"representation.tlpg_clip: must be in (0, 1), got {self.tlpg_clip}")
        for name in ("tlpg_weight", "bisim_weight", "dynamics_weight"):
            if getattr(self, name) < 0:
                raise ValueError(f"representation.{name}: must be >= 0, got {getattr(self, name)}")
        if not 0.0 < self.min_std < self.init_std < self.max_std:
            raise ValueError("representation: need 0 < min_std < init_std < max_std, got "
                             f"{self.min_std}, {self.init_std}, {self.max_std}")
        if not 0.0 <= self.gamma < 1.0:
            raise ValueError(f"representation.gamma: must be in [0, 1), got {self.gamma}")
        self.dynamics_hidden = [int(h) for h in self.dynamics_hidden]
        if any(h <= 0 for h in self.dynamics_hidden):
            raise ValueError(f"representation.dynamics_hidden: positive widths, got "
                             f"{self.dynamics_hidden}")

    @property
    def routes(self) -> frozenset[str]:
        """The loss terms that reach the encoder: a subset of {rl, tlpg, bisim}."""
        return ROUTES[self.encoder_grad]

    def replace(self, **changes: Any) -> RepresentationConfig:
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _choice(name: str, value: Any, choices: Any) -> None:
    if value not in choices:
        raise ValueError(f"representation.{name}: expected one of {list(choices)}, got {value!r}")
