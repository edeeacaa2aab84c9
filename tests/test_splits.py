"""The named-split registry: DESIGN.md's table, aliases, errors, constructibility."""

from __future__ import annotations

import numpy as np
import pytest

from lotus.ltl import is_cosafe, propositions
from lotus.ltl.splits import (
    LETTERWORLD_PROPOSITIONS,
    LONG_SUBGOALS,
    ZONES_PROPOSITIONS,
    env_propositions,
    list_splits,
    split_sampler,
    splits,
)

TABLE = {
    ("letterworld", "partially_ordered", "iid"): "Eventually_1_5_1_4",
    ("letterworld", "avoidance", "iid"): "Until_1_3_1_2",
    ("zones", "partially_ordered", "iid"): "Eventually_1_3_1_2",
    ("zones", "avoidance", "iid"): "Until_1_2_1_1",
    ("letterworld", "partially_ordered", "depth"): "Eventually_10_15_1_4",
    ("letterworld", "avoidance", "depth"): "Until_6_6_1_1",
    ("zones", "partially_ordered", "depth"): "Eventually_4_8_1_2",
    ("zones", "avoidance", "depth"): "Until_2_2_1_1",
    ("letterworld", "partially_ordered", "conjuncts"): "Eventually_5_5_8_12",
    ("letterworld", "avoidance", "conjuncts"): "Until_2_2_3_3",
    ("zones", "partially_ordered", "conjuncts"): "Eventually_3_3_4_4",
    ("zones", "avoidance", "conjuncts"): "Until_1_1_2_2",
    ("letterworld", "partially_ordered", "long"): "Long_25_35",
    ("letterworld", "mixture", "train"): "MixtureCurriculum_3_6_5_15",
    ("letterworld", "mixture", "iid"): "MixtureCurriculum_6_6_15_15",
    ("letterworld", "mixture", "iid_avoidance"): "Until_1_3_1_2",
    ("letterworld", "mixture", "iid_partially_ordered"): "Eventually_1_5_1_4",
    ("letterworld", "mixture", "iid_reach_avoid"): "Until_1_6_1_1",
    ("letterworld", "mixture", "depth_avoidance"): "Until_6_6_1_1",
    ("letterworld", "mixture", "depth_partially_ordered"): "Eventually_10_15_1_4",
    # The held-out formula styles (issue 37), in every LetterWorld task type.
    **{("letterworld", task_type, style): name
       for task_type in ("avoidance", "partially_ordered", "mixture")
       for style, name in (("repeated", "Repeated_3_5"), ("disjunctive", "Disjunctive_1_3"),
                           ("until_chain", "UntilChain_2_4"),
                           ("eventually_until", "EventuallyUntil_1_3"),
                           ("implication", "Implication_1_3"))},
}


@pytest.mark.parametrize(("key", "name"), TABLE.items())
def test_registry_matches_the_design_table(key, name):
    assert splits(*key) == name


def test_list_splits_is_the_whole_registry_once():
    rows = list_splits()
    assert {(r.env, r.task_type, r.split): r.sampler for r in rows} == TABLE
    assert len(rows) == len(TABLE)


def test_aliases():
    assert splits("LetterWorld", "until", "depth") == "Until_6_6_1_1"
    assert splits("zones", "eventually", "i.i.d.") == "Eventually_1_3_1_2"
    assert splits("ZoneEnv", "partially-ordered", "Conjuncts") == "Eventually_3_3_4_4"


def test_propositions():
    assert tuple("abcdefghijkl") == LETTERWORLD_PROPOSITIONS
    assert ZONES_PROPOSITIONS == ("black", "red", "white", "yellow")
    assert env_propositions("zones") == ZONES_PROPOSITIONS
    assert tuple(range(25, 36)) == LONG_SUBGOALS


@pytest.mark.parametrize(("key", "message"), [
    (("minigrid", "avoidance", "iid"), r"environment 'minigrid'; valid: letterworld, zones"),
    (("zones", "safety", "iid"), r"task type 'safety'; valid: avoidance, partially_ordered"),
    (("zones", "avoidance", "wide"), r"unknown split 'wide'; valid: iid, depth, conjuncts"),
    (("zones", "partially_ordered", "long"), r"zones/partially_ordered: unknown split 'long'"),
])
def test_unknown_keys_list_the_valid_ones(key, message):
    with pytest.raises(ValueError, match=message):
        splits(*key)


@pytest.mark.parametrize("row", list_splits(), ids=lambda r: f"{r.env}-{r.task_type}-{r.split}")
def test_every_split_is_constructible_and_samples_cosafe_tasks(row):
    sampler = split_sampler(row.env, row.task_type, row.split)
    assert sampler.name == row.sampler
    assert sampler.propositions == env_propositions(row.env)
    rng = np.random.default_rng(0)
    for _ in range(30):
        f = sampler.sample(rng)
        assert is_cosafe(f)
        assert propositions(f) <= set(sampler.propositions)
        if row.task_type == "mixture" or row.sampler.split("_")[0] not in ("Until",
                                                                         "Eventually", "Long"):
            continue  # a mix of families, or a held-out style (tests/test_heldout_styles.py)
        root = f.args[0] if f.op == "and" else f
        assert root.op == ("until" if row.sampler.startswith("Until") else "eventually")
