"""lotus.envs.options: the options an env factory takes, read along its chain of signatures."""

from __future__ import annotations

from typing import Any

import pytest

from lotus.envs.options import accepted_options, unknown_options
from lotus.experiments.config import Config, ConfigError
from lotus.experiments.preflight import check_env_options


def factory(num_envs: int, task: Any = None, *, render_mode: str | None = None,
            task_reward: float = 1.0, **world: Any) -> None:
    """Names two of its own (``render_mode`` is filled in by lotus, not the user)."""


class World:
    def __init__(self, num_envs: int, render_mode: str | None = None, **options: Any) -> None:
        """Forwards everything."""


class Settings:  # a stand-in for a dataclass config, the chain's last link
    def __init__(self, size: int = 3, colours: str = "rgb") -> None:
        pass


class Closed:
    def __init__(self, num_envs: int, *, timeout: int = 5) -> None:
        pass


def test_options_are_the_keywords_up_to_the_first_closed_link() -> None:
    assert accepted_options((factory, World, Settings)) == {"task_reward", "size", "colours"}
    # The chain stops at the first link without **kwargs: Settings is never reached.
    assert accepted_options((factory, Closed, Settings)) == {"task_reward", "timeout"}
    assert accepted_options((factory, World)) is None  # open-ended: anything goes


def test_unknown_options_are_named_and_sorted() -> None:
    unknown, accepted = unknown_options((factory, Closed), {"timeout": 3, "zz": 1, "aa": 2})
    assert unknown == ["aa", "zz"]
    assert accepted == ["task_reward", "timeout"]
    assert unknown_options((factory, World), {"anything": 1}) == ([], [])


def _config(env: str, **options: Any) -> Config:
    return Config.from_dict({"env": {"name": env, "options": options}})


@pytest.mark.parametrize("env, good, bad", [
    ("letterworld", {"fixed_map": True, "timeout": 75}, "fixedmap"),
    ("zones", {"episode_length": 100}, "colour"),
    ("toilet", {"dense_reward": 0.5, "objects": "unseen", "success_bonus": False}, "bonus"),
    ("toilet_multi", {"progress_shaping": 0.5, "episode_length": 100}, "shaping"),
    ("adroit_door", {"episode_length": 100}, "objects"),
])
def test_the_real_envs_accept_their_options_and_name_a_wrong_one(env: str, good: dict[str, Any],
                                                                  bad: str) -> None:
    check_env_options(_config(env, **good))
    with pytest.raises(ConfigError, match=rf"env '{env}' takes no option '{bad}' \(its options"):
        check_env_options(_config(env, **good, **{bad: 1}))


def test_what_a_named_factory_binds_is_not_an_option() -> None:
    """``toilet`` binds its category (``make_toilet_task_vec``): naming it again is refused
    before the build, not listed among the options."""
    with pytest.raises(ConfigError, match=r"takes no option 'category' \(its options: dense") as e:
        check_env_options(_config("toilet", category="trashcan"))
    assert "category" not in str(e.value).split("(its options:")[1]
