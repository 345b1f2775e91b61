"""Strict JSON out: a value that is not a finite number is ``null``, never NaN or Infinity.

>>> dumps({"p": float("nan"), "q": [1.0, float("inf")], "n": 3})
'{"p": null, "q": [1.0, null], "n": 3}'
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np


def to_json(obj: Any) -> Any:
    """Plain JSON data: numpy scalars and arrays to Python, non-finite floats to None, tuples
    and sets to lists, keys to strings."""
    if isinstance(obj, dict):
        return {str(k): to_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, set, frozenset)):
        return [to_json(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [to_json(v) for v in obj.tolist()]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if obj is None or isinstance(obj, str):
        return obj
    return str(obj)


def dumps(obj: Any, *, indent: int | None = None) -> str:
    """Strict JSON text of ``obj`` (see :func:`to_json`)."""
    return json.dumps(to_json(obj), indent=indent, ensure_ascii=False, allow_nan=False)
