"""JSON as the project writes it: strict JSON, so a non-finite number is ``null``.

Python's ``json`` writes ``NaN`` and ``Infinity`` by default, which are not JSON: ``jq``,
JavaScript's ``JSON.parse`` and most other readers refuse the whole document. A metric that has
no value yet (a mean over zero finished episodes) is NaN inside the code; every JSON file and
line the project writes (the train summary, ``run.json``, the eval files) goes through
:func:`dumps`, which writes it as ``null``, the value the eval files already used for "none".
"""

from __future__ import annotations

import json
import math
import numbers
from typing import Any


def finite_or_none(value: Any) -> Any:
    """``value`` with every non-finite float (NaN, ±inf), at any depth, replaced by None.

    Dicts, lists and tuples are rebuilt (tuples as lists, as JSON would); numpy's scalars
    (``np.float32``, ``np.int64``, which ``json`` cannot write) become Python floats and ints;
    anything else is left as it is.
    """
    if isinstance(value, bool | str | None):
        return value
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite_or_none(v) for v in value]
    return value


def dumps(data: Any, **options: Any) -> str:
    """``json.dumps`` of ``data`` with non-finite numbers as ``null``; ``allow_nan=False``, so
    a non-finite value that :func:`finite_or_none` missed fails here instead of being written."""
    return json.dumps(finite_or_none(data), allow_nan=False, **options)


__all__ = ["dumps", "finite_or_none"]
