"""The paper's Table III (generalisation: total return) and its manipulation table (success
rate on seen and unseen objects), shipped with the package so that ``lotus report --paper`` and
``results/sweep-letterworld/compare.py`` read one copy.

Each value is the paper's mean ± std of the total return over its evaluation episodes, copied by
hand from Table III (LetterWorld and ZoneEnv halves). The paper's row names map to our method
names: its "T1TL" row is the T2TL Transformer (``transformer``), "LTL2Action" is R-GCN (``rgcn``);
it has no row for GRU, GAT or TLPG.
"""

from __future__ import annotations

from typing import Final

Cell = tuple[float, float]  # (mean, std) of the total return

# The splits of Table III, in the order of the tuples below.
SPLITS: Final[tuple[str, ...]] = ("iid", "depth", "conjuncts")

# env -> (task type, method) -> one (mean, std) per split of SPLITS.
TABLE_III: Final[dict[str, dict[tuple[str, str], tuple[Cell, Cell, Cell]]]] = {
    "letterworld": {
        ("avoidance", "none"): ((-0.054, 0.228), (-0.054, 0.229), (-0.072, 0.248)),
        ("avoidance", "lstm"): ((0.883, 0.246), (0.464, 0.551), (0.164, 0.406)),
        ("avoidance", "transformer"): ((-0.071, 0.344), (-0.086, 0.278), (-0.223, 0.422)),
        ("avoidance", "rgcn"): ((0.965, 0.233), (0.899, 0.314), (0.536, 0.557)),
        ("avoidance", "hgt"): ((0.963, 0.251), (0.783, 0.424), (0.487, 0.593)),
        ("avoidance", "cdfa"): ((-0.050, 0.363), (-0.141, 0.358), (-0.170, 0.391)),
        ("avoidance", "deepltl"): ((-0.075, 0.392), (-0.089, 0.298), (-0.243, 0.432)),
        ("avoidance", "rgtn"): ((0.991, 0.124), (0.905, 0.172), (0.614, 0.377)),
        ("avoidance", "lotus"): ((0.993, 0.113), (0.915, 0.126), (0.648, 0.448)),
        ("partially_ordered", "none"): ((0.988, 0.063), (0.048, 0.234), (0.265, 0.365)),
        ("partially_ordered", "lstm"): ((0.995, 0.058), (0.299, 0.461), (0.557, 0.401)),
        ("partially_ordered", "transformer"): ((0.782, 0.296), (0.046, 0.221), (0.429, 0.403)),
        ("partially_ordered", "rgcn"): ((1.000, 0.000), (0.608, 0.386), (0.729, 0.331)),
        ("partially_ordered", "hgt"): ((1.000, 0.000), (0.520, 0.396), (0.433, 0.458)),
        ("partially_ordered", "cdfa"): ((0.986, 0.077), (0.309, 0.461), (0.298, 0.436)),
        ("partially_ordered", "deepltl"): ((1.000, 0.000), (0.705, 0.372), (0.893, 0.195)),
        ("partially_ordered", "rgtn"): ((1.000, 0.000), (0.731, 0.350), (0.837, 0.214)),
        ("partially_ordered", "lotus"): ((1.000, 0.000), (0.760, 0.332), (0.934, 0.102)),
    },
    "zones": {
        ("avoidance", "none"): ((-0.229, 0.675), (-0.415, 0.593), (-0.539, 0.540)),
        ("avoidance", "lstm"): ((0.378, 0.605), (0.010, 0.322), (0.429, 0.610)),
        ("avoidance", "transformer"): ((-0.004, 0.450), (-0.025, 0.191), (-0.092, 0.307)),
        ("avoidance", "rgcn"): ((0.910, 0.170), (0.928, 0.194), (0.547, 0.535)),
        ("avoidance", "hgt"): ((0.992, 0.065), (0.960, 0.254), (0.576, 0.609)),
        ("avoidance", "cdfa"): ((0.811, 0.235), (0.629, 0.416), (0.605, 0.652)),
        ("avoidance", "deepltl"): ((0.898, 0.195), (0.908, 0.204), (0.539, 0.557)),
        ("avoidance", "rgtn"): ((0.975, 0.136), (0.968, 0.149), (0.719, 0.497)),
        ("avoidance", "lotus"): ((1.000, 0.000), (1.000, 0.000), (0.743, 0.460)),
        ("partially_ordered", "none"): ((0.738, 0.434), (0.089, 0.270), (0.219, 0.419)),
        ("partially_ordered", "lstm"): ((0.786, 0.385), (0.094, 0.285), (0.234, 0.425)),
        ("partially_ordered", "transformer"): ((0.644, 0.475), (0.031, 0.191), (0.075, 0.280)),
        ("partially_ordered", "rgcn"): ((0.991, 0.063), (0.608, 0.487), (0.739, 0.429)),
        ("partially_ordered", "hgt"): ((1.000, 0.000), (0.614, 0.483), (0.822, 0.385)),
        ("partially_ordered", "cdfa"): ((0.995, 0.050), (0.527, 0.496), (0.864, 0.350)),
        ("partially_ordered", "deepltl"): ((1.000, 0.000), (0.681, 0.432), (0.842, 0.385)),
        ("partially_ordered", "rgtn"): ((1.000, 0.000), (0.683, 0.425), (0.839, 0.392)),
        ("partially_ordered", "lotus"): ((1.000, 0.000), (0.709, 0.405), (0.871, 0.312)),
    },
}


def paper_cell(env: str, task_type: str, method: str, split: str) -> Cell | None:
    """The paper's (mean, std) for a row of our generalisation table, or None where it has none.

    ``method`` is a report method name (``encoder`` or ``encoder-variant``): a variant gets its
    encoder's number, the paper's result for that method in its published setting. A combined
    encoder (``rgcn+lotus``) and the splits outside Table III (``long``) have none.
    """
    if split not in SPLITS:
        return None
    encoder = method.partition("-")[0]
    row = TABLE_III.get(env, {}).get((task_type, encoder))
    return None if row is None else row[SPLITS.index(split)]


# The paper's "Comparison of success rate on four manipulation scenarios" (DexArt): category ->
# method -> (seen, unseen), each (mean, std) of the success rate, copied by hand. It has no No-LTL
# row; "T2TL" is ``transformer``, "LTL2Action" is ``rgcn``.
INSTANCE_SPLITS: Final[tuple[str, ...]] = ("seen", "unseen")
DEXART_SUCCESS: Final[dict[str, dict[str, tuple[Cell, Cell]]]] = {
    "toilet": {"dfa": ((0.815, 0.062), (0.584, 0.069)), "lstm": ((0.811, 0.033), (0.566, 0.056)),
               "transformer": ((0.844, 0.028), (0.695, 0.116)),
               "rgcn": ((0.786, 0.074), (0.603, 0.067)), "hgt": ((0.831, 0.030), (0.651, 0.038)),
               "cdfa": ((0.840, 0.060), (0.644, 0.051)),
               "deepltl": ((0.789, 0.064), (0.609, 0.012)),
               "rgtn": ((0.880, 0.020), (0.590, 0.007)),
               "lotus": ((0.888, 0.004), (0.728, 0.093))},
    "trashcan": {"dfa": ((0.643, 0.065), (0.494, 0.008)),
                 "lstm": ((0.733, 0.061), (0.566, 0.147)),
                 "transformer": ((0.570, 0.135), (0.444, 0.034)),
                 "rgcn": ((0.513, 0.120), (0.477, 0.156)),
                 "hgt": ((0.646, 0.057), (0.555, 0.150)),
                 "cdfa": ((0.509, 0.064), (0.405, 0.122)),
                 "deepltl": ((0.736, 0.020), (0.627, 0.047)),
                 "rgtn": ((0.477, 0.181), (0.505, 0.020)),
                 "lotus": ((0.756, 0.023), (0.644, 0.008))},
    "faucet": {"dfa": ((0.687, 0.101), (0.509, 0.112)), "lstm": ((0.799, 0.066), (0.609, 0.097)),
               "transformer": ((0.842, 0.062), (0.657, 0.104)),
               "rgcn": ((0.763, 0.064), (0.595, 0.007)), "hgt": ((0.775, 0.075), (0.585, 0.102)),
               "cdfa": ((0.866, 0.018), (0.709, 0.076)),
               "deepltl": ((0.590, 0.114), (0.547, 0.007)),
               "rgtn": ((0.880, 0.012), (0.747, 0.029)),
               "lotus": ((0.920, 0.022), (0.794, 0.013))},
    "dispenser": {"dfa": ((0.746, 0.057), (0.220, 0.031)),
                  "lstm": ((0.656, 0.052), (0.258, 0.025)),
                  "transformer": ((0.733, 0.037), (0.249, 0.071)),
                  "rgcn": ((0.647, 0.105), (0.171, 0.052)),
                  "hgt": ((0.746, 0.024), (0.271, 0.033)),
                  "cdfa": ((0.696, 0.055), (0.233, 0.031)),
                  "deepltl": ((0.710, 0.100), (0.254, 0.071)),
                  "rgtn": ((0.736, 0.032), (0.241, 0.032)),
                  "lotus": ((0.806, 0.041), (0.337, 0.035))},
}


def paper_success(category: str, method: str, split: str) -> Cell | None:
    """The paper's (mean, std) success rate of ``method`` on ``category``'s ``split`` (``seen``
    or ``unseen``), or None where it has none (No LTL, a variant's own setting)."""
    if split not in INSTANCE_SPLITS:
        return None
    row = DEXART_SUCCESS.get(category, {}).get(method.partition("-")[0])
    return None if row is None else row[INSTANCE_SPLITS.index(split)]
