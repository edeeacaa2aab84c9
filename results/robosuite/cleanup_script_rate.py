"""How often the scripted Cleanup of tests/test_robosuite_primitives.py finishes φ_cleanup over
seeds 0-29 (docs/robosuite.md): up to three pushes of the jello box towards its target, from
8 cm behind its centre at height Z, then grasp the spam can, reach over the bin, open.

    .venv/bin/python results/robosuite/cleanup_script_rate.py 0.80        # 20 of 30 (table top)
    .venv/bin/python results/robosuite/cleanup_script_rate.py 0.815   # 13 of 30 (box height)
    PUSHMAX=100 .venv/bin/python results/robosuite/cleanup_script_rate.py 0.80   # still 20
"""

from __future__ import annotations

import os
import sys

import gymnasium as gym
import numpy as np

import lotus  # noqa: F401  (registers the ids)
from lotus.envs.robosuite import primitives as prim

Z = float(sys.argv[1]) if len(sys.argv) > 1 else 0.80
C = prim.PrimitiveConfig(max_substeps={**prim.MAX_SUBSTEPS,
                                       "push": int(os.environ.get("PUSHMAX", 60))})
env = gym.make("lotus/Cleanup-v0", action_space="primitives", primitive_config=C)
world = env.unwrapped.world
pushed_ok = solved = 0
failed_from = []
for seed in range(30):
    env.reset(seed=seed)
    env.step(prim.encode("atomic", [0, 0, 0, 0, 0, 0, -1]))
    task = world.envs[0]
    start_box = world.object_pose(0, "jello")[:2].copy()
    pushed = False
    for _ in range(3):
        box = world.object_pose(0, "jello")[:3]
        d = task.push_target - box[:2]
        u = d / np.linalg.norm(d)
        start = np.array([*(box[:2] - u * 0.08), Z])
        delta = np.clip(d + u * 0.03, -0.15, 0.15)
        scaled = np.array([*delta, 0.0]) / np.array(C.push_scale)
        _, _, _, _, info = env.step(prim.encode("push", [*C.parameters(start), 0.0, *scaled]))
        if "push_jellobox" in info["label"]:
            pushed = True
            break
    pushed_ok += pushed
    if not pushed:
        failed_from.append(np.round(start_box, 2).tolist())
        continue
    env.step(prim.encode("grasp", [*C.parameters(world.object_pose(0, "spam")[:3]), 0.0]))
    env.step(prim.encode("reach", C.parameters(np.array([*task.bin_pos[:2], 0.9]))))
    _, _, _, _, info = env.step(prim.encode("open"))
    solved += bool(info["success"])
print(f"push ok {pushed_ok} / 30, solved {solved} / 30; failed pushes from x, y = {failed_from}")
