"""Outcomes of troubleshooting checks that the truth engine's state decides.

A simulated troubleshooting session that drew every outcome from the knowledge base's
likelihoods would test the recommender against its own assumptions. Here a check whose
outcome the physics settles is read from the truth engine at the snapshot's operating point
(docs/evaluation.md §5, "Troubleshooting sessions"):

* ``filter_dp_reading``: ``high`` when the truth's filter differential pressure (filter inlet
  minus pump inlet, noise-free, with the fault) read on a gauge with an error of
  :data:`GAUGE_SD_BAR` exceeds :data:`FILTER_DP_HIGH_BAR`, or the clean element's value at the
  same point by :data:`FILTER_DP_RISE_BAR`; else ``normal``;
* ``injector_pop_test_cyl<k>``: ``fails`` when cylinder k's injector delivers more than
  :data:`INJECTOR_OFF` off (F1 on that cylinder at that severity), missed with probability
  :data:`POP_MISS`; a good injector fails with probability :data:`POP_FALSE_FAIL` (dribble);
* ``lift_pump_delivery``: ``low`` when the lift pump's delivery is down by more than
  :data:`DELIVERY_LOW` (F4 at that severity), measured with an error of
  :data:`DELIVERY_SD`;
* ``leak_inspection``: ``found`` with probability :data:`LEAK_FOUND` when there is a leak (F6),
  :data:`LEAK_FALSE_FIND` otherwise (weeping fittings).

Every other check (the injection-pump element test, the water separator, the fuel sample, the
thermocouple cross-checks, the charge-air comparison) keeps drawing from the likelihoods: the
campaign's engines do not model what it looks at.
"""

from __future__ import annotations

from collections.abc import Collection
from typing import Any

import numpy as np

from ..faults import FaultSpec

FILTER_DP_HIGH_BAR = 0.8
FILTER_DP_RISE_BAR = 0.3
GAUGE_SD_BAR = 0.02
INJECTOR_OFF = 0.03
POP_MISS = 0.05
POP_FALSE_FAIL = 0.02
DELIVERY_LOW = 0.05
DELIVERY_SD = 0.02
LEAK_FOUND = 0.85
LEAK_FALSE_FIND = 0.02

DECIDED = ("filter_dp_reading", "lift_pump_delivery", "leak_inspection",
           *(f"injector_pop_test_cyl{k}" for k in range(1, 7)))
"""The checks the physics decides (when the knowledge base has them)."""


def decided_outcomes(spec: Any, severity: float, *, filter_dp_bar: float,
                     clean_filter_dp_bar: float, checks: Collection[str],
                     rng: np.random.Generator) -> dict[str, str]:
    """The outcomes of the checks of ``checks`` that the truth decides, for a snapshot with
    label ``spec`` (a FaultSpec, or anything else for a healthy engine) at ``severity``; the
    filter differential pressures (bar) are the truth's at the snapshot's point, with its fault
    and with a clean element. Draws: one of each, in a fixed order, whatever ``checks``."""
    fault = spec.fault if isinstance(spec, FaultSpec) else None
    sev = float(severity) if fault is not None else 0.0
    gauge = filter_dp_bar + GAUGE_SD_BAR * rng.normal()
    u_pop = rng.random(6)
    delivery = (sev if fault == "F4" else 0.0) + DELIVERY_SD * rng.normal()
    u_leak = rng.random()
    out: dict[str, str] = {}
    if "filter_dp_reading" in checks:
        high = gauge > FILTER_DP_HIGH_BAR or gauge > clean_filter_dp_bar + FILTER_DP_RISE_BAR
        out["filter_dp_reading"] = "high" if high else "normal"
    for k in range(1, 7):
        cid = f"injector_pop_test_cyl{k}"
        if cid in checks:
            off = sev if fault == "F1" and getattr(spec, "cylinder", None) == k else 0.0
            p_fail = 1.0 - POP_MISS if off > INJECTOR_OFF else POP_FALSE_FAIL
            out[cid] = "fails" if u_pop[k - 1] < p_fail else "passes"
    if "lift_pump_delivery" in checks:
        out["lift_pump_delivery"] = "low" if delivery > DELIVERY_LOW else "normal"
    if "leak_inspection" in checks:
        p_found = LEAK_FOUND if fault == "F6" and sev > 0 else LEAK_FALSE_FIND
        out["leak_inspection"] = "found" if u_leak < p_found else "not_found"
    return out


__all__ = ["DECIDED", "decided_outcomes"]
