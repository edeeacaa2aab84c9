"""Environments as TL-MDPs: LetterWorld, the LTL bootcamp, and the task wrappers (single and
batched) that turn any labelled environment into one, and ``make_task_env`` for your own
Gymnasium env. The Gymnasium ids are registered by
``import lotus``, which importing this package runs first (see :mod:`lotus.env_ids`).
"""

from lotus.envs.bootcamp import LTLBootcamp, LTLBootcampVec
from lotus.envs.gym_world import GymnasiumWorld, make_task_env
from lotus.envs.letterworld import LetterWorld
from lotus.envs.letterworld_vec import LetterWorldVec
from lotus.envs.maps import is_valid_map, parse_grid
from lotus.envs.registration import (
    ENV_IDS,
    make_bootcamp,
    make_bootcamp_vec,
    make_letterworld_task,
    make_letterworld_task_vec,
    register_envs,
)
from lotus.envs.serial import SerialWorld
from lotus.envs.task_wrapper import TaskWrapper
from lotus.envs.tasks import UnsupportedTaskError, check_task, task_id_space
from lotus.envs.vec_task import BatchedWorld, DenseRewardWorld, VecTaskEnv
from lotus.envs.zones import make_zone_task, make_zone_task_vec, register_zone_envs

__all__ = [
    "ENV_IDS",
    "BatchedWorld",
    "DenseRewardWorld",
    "GymnasiumWorld",
    "LTLBootcamp",
    "LTLBootcampVec",
    "LetterWorld",
    "LetterWorldVec",
    "SerialWorld",
    "TaskWrapper",
    "UnsupportedTaskError",
    "VecTaskEnv",
    "check_task",
    "is_valid_map",
    "make_bootcamp",
    "make_bootcamp_vec",
    "make_letterworld_task",
    "make_letterworld_task_vec",
    "make_task_env",
    "make_zone_task",
    "make_zone_task_vec",
    "parse_grid",
    "register_envs",
    "register_zone_envs",
    "task_id_space",
]
