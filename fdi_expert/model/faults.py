"""The paper's faults as parameter variations of the model (eq. 15-22).

What each fault kind changes is written once, in the catalogue (:mod:`fdi_expert.faults`);
this module turns it into the model's :class:`~fdi_expert.model.equations.Variation`, for one
fault or several at once. Severity is a fraction: 0.01 is the paper's 1 % variation.

>>> v = fault_variation("F3", severity=0.01)
>>> float(v.D_c1)
0.99
>>> v = faults_variation([(FaultSpec("F3"), 0.1), (FaultSpec("F1", cylinder=2,
...                                                           direction="decrease"), 0.05)])
>>> float(v.D_c1), v.m_fi.tolist()
(0.9, [1.0, 0.95, 1.0, 1.0, 1.0, 1.0])
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..faults import CATALOGUE, DIRECTIONS, F2_MODES, Catalogue, FaultSpec, apply
from .equations import Variation

FAULT_NAMES: dict[str, str] = CATALOGUE.names()


def check_spec(spec: FaultSpec, *, catalogue: Catalogue = CATALOGUE) -> str | None:
    """Why a spec is not a valid fault of the catalogue (None when it is)."""
    return catalogue.check(spec)


def faults_variation(load: Sequence[tuple[FaultSpec, Any]], *, speed_coupling: float = 1.0,
                     catalogue: Catalogue = CATALOGUE) -> Variation:
    """The variation of several faults at once, (spec, severity) pairs; a severity may be an
    array over time. Eq. (15)-(22) applied together: their multipliers multiply.

    ``speed_coupling`` scales the accompanying speed change of eq. (17) and (20) (1.0: the
    paper's delta omega = delta m_fi; 0.0: speed held, as a governor would).
    """
    for spec, _ in load:
        why = catalogue.check(spec)
        if why:
            raise ValueError(why)
    return Variation(**apply("variation", list(load), catalogue=catalogue,
                             speed_coupling=speed_coupling))


def fault_variation(fault: str, *, severity: Any = 0.01, cylinder: int | None = None,
                    direction: str | None = None, mode: str | None = None,
                    speed_coupling: float = 1.0) -> Variation:
    """The paper's parameter variation for one fault; ``severity`` may be an array over time."""
    return faults_variation([(FaultSpec(fault, cylinder, direction, mode), severity)],
                            speed_coupling=speed_coupling)


def combine(variations: Sequence[Variation]) -> Variation:
    """Multiply several variations (faults active in different time spans)."""
    out = Variation()
    fields = Variation.__slots__
    for v in variations:
        out = Variation(**{f: np.asarray(getattr(out, f)) * np.asarray(getattr(v, f))
                           for f in fields})
    return out


def all_variants(catalogue: Catalogue = CATALOGUE) -> list[FaultSpec]:
    """Every sub-hypothesis of the catalogue's faults, in a fixed order."""
    return catalogue.variants()


__all__ = ["DIRECTIONS", "F2_MODES", "FAULT_NAMES", "FaultSpec", "all_variants", "check_spec",
           "combine", "fault_variation", "faults_variation"]
