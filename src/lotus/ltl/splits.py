"""The named task splits of the LOTUS evaluation, as LTL2Action sampler names.

Training uses the ``iid`` split (or ``train`` where a task type has one: :func:`training_tasks`);
``depth`` and ``conjuncts`` test generalisation to deeper or wider tasks; ``long`` (LetterWorld
only) is the longer-task evaluation with 25..35 sub-goals, reported per n with ``Long_{n}`` for n
in :data:`LONG_SUBGOALS`.

LetterWorld has a third task type, ``mixture`` (issue 37): one agent trained on avoidance,
reach-avoid and partially-ordered tasks with a curriculum over depth (``train``:
``MixtureCurriculum_3_6_5_15``); its ``iid`` is the curriculum's last stage, and
``iid_avoidance`` ... ``depth_partially_ordered`` are the single families' own splits. Every
LetterWorld task type has the held-out formula styles (``repeated``, ``disjunctive``,
``until_chain``, ``eventually_until``, ``implication``: ``lotus.ltl.samplers.HELD_OUT_STYLES``),
shapes that no training family of this table draws (for ``repeated``, a partially-ordered
sequence that revisits a letter, that holds of the mixture only, which rejects them: the
``Eventually`` family can draw one).

ZoneEnv has only 4 propositions. LTL2Action's bound for Until tasks (2·max_depth·max_conjuncts
distinct propositions) is exactly 4 for every ZoneEnv avoidance split, so all of them are
constructible without relaxing it; the Eventually samplers need 3.
"""

from __future__ import annotations

from typing import NamedTuple

from lotus.ltl.samplers import HELD_OUT_STYLES, TaskSampler, make_sampler

LETTERWORLD_PROPOSITIONS: tuple[str, ...] = tuple("abcdefghijkl")
ZONES_PROPOSITIONS: tuple[str, ...] = ("black", "red", "white", "yellow")
LONG_SUBGOALS: tuple[int, ...] = tuple(range(25, 36))

# The multi-task DexArt-like envs' propositions, in the order of the Articulated_k sampler
# (approached, grasped, opened, away; lotus.envs.dexart.labels.multi_propositions, written out
# so that this module imports no envs; a test checks they agree). They have no task splits here:
# their one sampler is Articulated_3 and their evaluation splits are object sets
# (lotus.experiments.sweep_spec.INSTANCE_SPLITS); listed for `lotus tasks sample --env`.
MULTI_TASK_PROPOSITIONS: dict[str, tuple[str, ...]] = {
    f"{category}_multi": (f"{part}_approached", f"{part}_grasped", f"{part}_{done}", "hand_away")
    for category, part, done in (("toilet", "lid", "opened"), ("trashcan", "lid", "opened"),
                                 ("faucet", "handle", "turned"),
                                 ("dispenser", "pump", "pressed"))}

ENVIRONMENTS: dict[str, tuple[str, ...]] = {
    "letterworld": LETTERWORLD_PROPOSITIONS,
    "zones": ZONES_PROPOSITIONS,
    **MULTI_TASK_PROPOSITIONS,
}
TASK_TYPES: tuple[str, ...] = ("avoidance", "partially_ordered", "mixture")

_SPLITS: dict[tuple[str, str], dict[str, str]] = {
    ("letterworld", "avoidance"): {
        "iid": "Until_1_3_1_2", "depth": "Until_6_6_1_1", "conjuncts": "Until_2_2_3_3",
        **HELD_OUT_STYLES},
    ("letterworld", "partially_ordered"): {
        "iid": "Eventually_1_5_1_4", "depth": "Eventually_10_15_1_4",
        "conjuncts": "Eventually_5_5_8_12", "long": "Long_25_35", **HELD_OUT_STYLES},
    ("letterworld", "mixture"): {
        "train": "MixtureCurriculum_3_6_5_15", "iid": "MixtureCurriculum_6_6_15_15",
        "iid_avoidance": "Until_1_3_1_2", "iid_partially_ordered": "Eventually_1_5_1_4",
        "iid_reach_avoid": "Until_1_6_1_1", "depth_avoidance": "Until_6_6_1_1",
        "depth_partially_ordered": "Eventually_10_15_1_4", **HELD_OUT_STYLES},
    ("zones", "avoidance"): {
        "iid": "Until_1_2_1_1", "depth": "Until_2_2_1_1", "conjuncts": "Until_1_1_2_2"},
    ("zones", "partially_ordered"): {
        "iid": "Eventually_1_3_1_2", "depth": "Eventually_4_8_1_2",
        "conjuncts": "Eventually_3_3_4_4"},
}

# Keys are compared lower-cased, without dots, with "-" and spaces read as "_" ("i.i.d." is iid).
_ALIASES: dict[str, dict[str, str]] = {
    "environment": {"letterenv": "letterworld", "letter": "letterworld", "zoneenv": "zones",
                    "zone": "zones"},
    "task type": {"until": "avoidance", "eventually": "partially_ordered",
                  "partiallyordered": "partially_ordered", "mix": "mixture"},
    "split": {"conjunct": "conjuncts", "conjunctions": "conjuncts"},
}


class Split(NamedTuple):
    env: str
    task_type: str
    split: str
    sampler: str  # the sampler name, for make_sampler


def _resolve(kind: str, key: str, valid: list[str]) -> str:
    normal = str(key).strip().lower().replace("-", "_").replace(".", "").replace(" ", "_")
    normal = _ALIASES[kind].get(normal, normal)
    if normal not in valid:
        aliases = ", ".join(f"{a} -> {b}" for a, b in _ALIASES[kind].items() if b in valid)
        raise ValueError(f"unknown {kind} {key!r}; valid: {', '.join(valid)} "
                         f"(aliases: {aliases or 'none'})")
    return normal


def env_propositions(env: str) -> tuple[str, ...]:
    """The propositions of ``env`` ("letterworld" or "zones"), in vocabulary order."""
    return ENVIRONMENTS[_resolve("environment", env, list(ENVIRONMENTS))]


def splits(env: str, task_type: str, split: str) -> str:
    """The sampler name of a split, e.g. ``splits("letterworld", "avoidance", "depth")``."""
    env = _resolve("environment", env, list(ENVIRONMENTS))
    if env in MULTI_TASK_PROPOSITIONS:
        raise ValueError(f"{env} has no task splits: its tasks are Articulated_3, and it is "
                         "evaluated on object sets (seen, unseen, unseen_scale)")
    task_type = _resolve("task type", task_type, list(TASK_TYPES))
    if (env, task_type) not in _SPLITS:
        raise ValueError(f"{env} has no {task_type} task type; its task types: "
                         f"{', '.join(env_task_types(env))}")
    table = _SPLITS[env, task_type]
    try:
        return table[_resolve("split", split, list(table))]
    except ValueError as error:
        raise ValueError(f"{env}/{task_type}: {error}") from None


def env_task_types(env: str) -> tuple[str, ...]:
    """The task types ``env`` has splits for, in :data:`TASK_TYPES` order."""
    env = _resolve("environment", env, list(ENVIRONMENTS))
    return tuple(t for t in TASK_TYPES if (env, t) in _SPLITS)


def training_tasks(env: str, task_type: str) -> str:
    """The sampler a task type trains on: its ``train`` split (a curriculum) where it has one,
    else its ``iid`` split. They differ only for ``mixture``, whose ``iid`` is the curriculum's
    last stage: an evaluation builds a fresh sampler, which a curriculum would start at stage 0."""
    try:
        return splits(env, task_type, "train")
    except ValueError:
        return splits(env, task_type, "iid")


def split_sampler(env: str, task_type: str, split: str) -> TaskSampler:
    """The sampler of a split, over the environment's propositions."""
    return make_sampler(splits(env, task_type, split), env_propositions(env))


def list_splits() -> list[Split]:
    """Every registered split, in table order (environment, task type, split)."""
    return [Split(env, task_type, split, name)
            for (env, task_type), table in _SPLITS.items() for split, name in table.items()]
