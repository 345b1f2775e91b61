"""Every figure of a configuration over the seeds it ran at.

The summary has the shape of one seed's record (the same keys, nested alike), with each
figure replaced by what it was over the seeds:

* a number (or a yes/no, counted as 1/0) by ``{"mean", "min", "max", "seeds"}``, ``seeds`` the
  seeds that gave it; ``missing`` lists the seeds where it was absent or null (a fault not
  found, say), and the mean and range are over the others (all ``null`` when none gave it);
* a text by ``{"counts": {text: seeds}, "seeds"}``.

A list of records (the faults of the bench replay) is summarised item by item; the lists of
:data:`PER_SEED_ONLY` (the episodes of a long run, the identified model's inputs) and lists of
plain values are left out: they stay in each seed's record.

>>> s = summarise({"3": {"rate": 0.1, "found_s": 20.0, "status": "anomaly"},
...                "11": {"rate": 0.3, "found_s": None, "status": "fault"}})
>>> s["rate"]["mean"], s["rate"]["min"], s["rate"]["max"], s["rate"]["seeds"]
(0.2, 0.1, 0.3, [3, 11])
>>> s["found_s"]["mean"], s["found_s"]["missing"]
(20.0, [11])
>>> s["status"]["counts"]
{'anomaly': 1, 'fault': 1}
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

IDENTITY = frozenset({"truth", "engine", "seed", "charge_air", "identified", "model", "kb",
                      "shape"})
"""Keys of a configuration record that say what it is, not how it did: not summarised."""
PER_SEED_ONLY = frozenset({"episodes", "inputs"})
"""Lists that differ from seed to seed in what they hold: in the seeds' records only."""


def _leaf(items: list[tuple[int, Any]]) -> dict[str, Any]:
    nums = [(s, float(v)) for s, v in items if isinstance(v, (int, float))
            and (isinstance(v, bool) or math.isfinite(float(v)))]
    texts = [(s, v) for s, v in items if isinstance(v, str)]
    if texts and not nums:
        counts: dict[str, int] = {}
        for _s, v in texts:
            counts[v] = counts.get(v, 0) + 1
        return {"counts": counts, "seeds": [s for s, _v in texts]}
    vals = [v for _s, v in nums]
    given = {s for s, _v in nums}
    out: dict[str, Any] = {"mean": sum(vals) / len(vals) if vals else None,
                           "min": min(vals) if vals else None,
                           "max": max(vals) if vals else None,
                           "seeds": [s for s, _v in nums]}
    missing = [s for s, _v in items if s not in given]
    if missing:
        out["missing"] = missing
    return out


def _merge(items: list[tuple[int, Any]], *, top: bool = False) -> Any:
    lists = [(s, v) for s, v in items if isinstance(v, list)]
    if lists and all(isinstance(x, Mapping) for _s, v in lists for x in v):
        n = max(len(v) for _s, v in lists)
        return [_merge([(s, v[j] if j < len(v) else None) for s, v in lists])
                for j in range(n)]
    present = [(s, v) for s, v in items if not isinstance(v, list)]
    if not present:
        return None
    if any(isinstance(v, Mapping) for _s, v in present):
        keys: list[str] = []
        for _s, v in present:
            if isinstance(v, Mapping):
                keys += [k for k in v if k not in keys]
        out: dict[str, Any] = {}
        for k in keys:
            if (top and k in IDENTITY) or k in PER_SEED_ONLY:
                continue
            sub = _merge([(s, v.get(k) if isinstance(v, Mapping) else None)
                          for s, v in present])
            if sub is not None:
                out[k] = sub
        return out
    return _leaf(present)


def summarise(per_seed: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """The summary over seeds of one configuration's records (seed as text -> record)."""
    items = [(int(s), rec) for s, rec in per_seed.items()]
    out = _merge(items, top=True)
    return out if isinstance(out, dict) else {}


def mean_of(leaf: Any) -> Any:
    """A summary leaf's mean (or a plain value as it is)."""
    return leaf.get("mean") if isinstance(leaf, Mapping) and "mean" in leaf else leaf


__all__ = ["IDENTITY", "PER_SEED_ONLY", "mean_of", "summarise"]
