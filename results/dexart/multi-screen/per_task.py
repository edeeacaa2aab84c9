"""Success per task of the multi-task screen's runs (docs/results.md §8), from each run's
evaluation records: the three tasks of `Articulated_3` are told apart by their formula.

    .venv/bin/python results/dexart/multi-screen/per_task.py results/dexart/multi-screen/toilet
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict
from pathlib import Path

# The task by its outermost structure after the first approach (lotus.ltl.samplers'
# Articulated family): what the hand must do once it has reached the handle.
KINDS = (("hand_away U", "open"), ("(!hand_away &", "touch-and-withdraw"),
         ("grasped U (!", "approach-and-withdraw"))


def kind(task: str) -> str:
    for marker, name in KINDS:
        if marker in task:
            return name
    return task


def main(folder: str) -> None:
    print("| run | split | all | open | touch-and-withdraw | approach-and-withdraw |")
    print("|---|---|---|---|---|---|")
    for run in sorted(Path(folder, "runs").iterdir()):
        for split in ("seen", "unseen"):
            path = run / "eval" / f"{split}.json"
            if not path.exists():
                continue
            result = json.loads(path.read_text())
            counts: dict[str, list[int]] = defaultdict(lambda: [0, 0])
            for record in result["records"]:
                counts[kind(record["task"])][0] += bool(record["success"])
                counts[kind(record["task"])][1] += 1
            cells = [f"{counts[k][0]}/{counts[k][1]}" for k in
                     ("open", "touch-and-withdraw", "approach-and-withdraw")]
            print(f"| {run.name} | {split} | {result['success_rate']:.2f} | " + " | ".join(cells)
                  + " |")


if __name__ == "__main__":
    main(sys.argv[1])
