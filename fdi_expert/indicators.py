"""The indicators a maintenance engineer reads, computed from a fault's severity by the model.

A limit in the knowledge base (``faults[].limit``) is set on one of these indicators:

* ``severity``: the fault's own parameter variation (the paper's: the cylinder's fuel, the
  fuel's property, the filter's flow diameter lost, the delivery lost), a fraction;
* ``filter_dp_rated``: the fuel filter's differential pressure at the rated point (the model
  file's ``rated`` speed on the propeller law), bar: what a filter element is changed by
  (0.8-1.0 bar), read at one reference load so that readings at other loads compare. F3 only;
* ``supply_drop_rated``: how far the fuel supply pressure (the pump inlet pressure the lift
  pump holds) has fallen below its healthy value at the rated point, bar: what a feed pump is
  judged by (its delivery pressure at a reference load), without the delivery itself, which
  no sensor reads. F4 only.

Both are **measured** too (:data:`MEASURED`): the monitor reads them on the rows it sizes
(the results' columns of the same names), from the pressures and the model's healthy
estimates brought to the rated point by the model's law, without the model's sizing of the
fault. ``prognose`` then maps the limit by the measured indicator: the model's sizes of a
fault can be off by a factor on an engine of other physics (the lift pump's, read from every
channel, the temperatures too, scatter by a factor of two), the engine's pressures are its own.

An indicator is a monotonic function of the severity, so a limit on it is a limit on the
severity too (:func:`severity_at_limit`), which is what a trend of the severity is projected to.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .faults import CATALOGUE, FaultSpec


@dataclass(frozen=True, slots=True)
class Indicator:
    id: str
    name: str
    unit: str
    faults: tuple[str, ...] | None          # the faults it applies to (None: every fault)
    of: Callable[[Any, FaultSpec, np.ndarray], np.ndarray]


def _severity(model: Any, spec: FaultSpec, s: np.ndarray) -> np.ndarray:
    return np.asarray(s, dtype=float)


_RATED: dict[int, tuple[Any, tuple[float, float]]] = {}
_RATED_LOCK = threading.Lock()
RATED_CACHED = 32
"""Model files whose rated point is kept (the bisection is 50 model evaluations, about 12 ms;
the monitor's sizes and every diagnosis read it)."""


def rated_point(model: Any) -> tuple[float, float]:
    """(speed, rack) of the rated point on the propeller law (computed once per model file:
    a model file does not change)."""
    from .model.simulate import propeller_rack

    f = model.file
    with _RATED_LOCK:
        hit = _RATED.get(id(f))
    if hit is not None and hit[0] is f:   # the file is held, so its id is not reused
        return hit[1]
    n = float(f.rated.engine_speed)
    out = (n, float(propeller_rack(model, np.array([n]))[0]))
    with _RATED_LOCK:
        _RATED[id(f)] = (f, out)
        while len(_RATED) > RATED_CACHED:
            del _RATED[next(iter(_RATED))]
    return out


def _filter_dp_rated(model: Any, spec: FaultSpec, s: np.ndarray) -> np.ndarray:
    from .model.faults import faults_variation

    s = np.atleast_1d(np.asarray(s, dtype=float))
    n, x = rated_point(model)
    var = faults_variation([(spec, s)], speed_coupling=0.0)
    est = model.estimate(engine_speed=np.full(s.size, n), rack_position=np.full(s.size, x),
                         variation=var)
    return np.asarray(est["fuel_filter_dp"], dtype=float)


SUPPLY_REFERENCE = 0.1
"""The delivery lost (a fraction) at which :func:`supply_drop_ratio` compares the model's
pressure drops between operating points (they are nearly proportional to the loss)."""


def _supply_drop(model: Any, spec: FaultSpec, s: np.ndarray, speed: np.ndarray,
                 rack: np.ndarray) -> np.ndarray:
    """The pump inlet pressure's fall from its healthy value (bar, positive when it falls)
    that ``spec`` at severities ``s`` gives at (speed, rack), by the model."""
    from .signatures import variant_residuals

    g = variant_residuals(model, spec, speed, rack, s, speed_coupling=0.0)
    return -np.asarray(g["pump_inlet_pressure"], dtype=float)


def _supply_drop_rated(model: Any, spec: FaultSpec, s: np.ndarray) -> np.ndarray:
    s = np.atleast_1d(np.asarray(s, dtype=float))
    n, x = rated_point(model)
    return _supply_drop(model, spec, s, np.full(s.size, n), np.full(s.size, x))


def supply_drop_ratio(model: Any, speed: Any, rack: Any) -> np.ndarray:
    """The model's lift-pump pressure drop at the rated point over the one at each (speed,
    rack), at :data:`SUPPLY_REFERENCE` of the delivery lost: what brings a drop measured at a
    point to the rated point (NaN where the model gives no drop there). Only the law's shape
    over the load is the model's: on engines of other physics, with models identified from
    their own 1 Hz holds, a reading from 1000 rpm up brought to the rated point is within
    -4 to +11 % of the engine's own fall there (+17 % at 800 rpm; ``tests/test_prognosis.py``)."""
    n_ = np.atleast_1d(np.asarray(speed, dtype=float))
    x_ = np.atleast_1d(np.asarray(rack, dtype=float))
    spec = FaultSpec("F4")
    here = _supply_drop(model, spec, np.full(n_.size, SUPPLY_REFERENCE), n_, x_)
    rated = float(_supply_drop_rated(model, spec, np.array([SUPPLY_REFERENCE]))[0])
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(here > 1e-6, rated / np.where(here > 1e-6, here, 1.0), np.nan)


MAX_SUPPLY_RATIO = 3.0
"""A reading whose :func:`supply_drop_ratio` is above this (light load: below about 750 rpm on
the shipped model's propeller law, where the ratio is 3-5 and 27 at 300 rpm) is not brought to
the rated point: its noise would be multiplied as much (0.054 bar of spread at 450-700 rpm
against 0.020 bar at 1000-1750 rpm, measured on the shipped model's engine)."""


def measured_supply_drop_rated(model: Any, drop: np.ndarray, speed: Any, rack: Any
                               ) -> np.ndarray:
    """The fuel supply pressure's fall measured at (speed, rack) (``drop``: the healthy
    estimate, corrected and with its healthy bias, less the pump inlet pressure read, bar),
    brought to the rated point by :func:`supply_drop_ratio`; NaN at light load (a ratio
    above :data:`MAX_SUPPLY_RATIO`)."""
    ratio = supply_drop_ratio(model, speed, rack)
    return np.where(ratio <= MAX_SUPPLY_RATIO, np.asarray(drop, dtype=float) * ratio, np.nan)


INDICATORS: dict[str, Indicator] = {
    "severity": Indicator("severity", "severity (the fault's own parameter variation)",
                          "fraction", None, _severity),
    "filter_dp_rated": Indicator("filter_dp_rated",
                                 "filter differential pressure at the rated point", "bar",
                                 ("F3",), _filter_dp_rated),
    "supply_drop_rated": Indicator("supply_drop_rated",
                                   "fuel supply pressure drop at the rated point", "bar",
                                   ("F4",), _supply_drop_rated),
}

MEASURED: tuple[str, ...] = ("filter_dp_rated", "supply_drop_rated")
"""The indicators the monitor measures on the rows it sizes (results columns of these names)."""


def measured_filter_dp_rated(model: Any, dp: np.ndarray, dp_healthy: np.ndarray) -> np.ndarray:
    """The filter differential pressure measured (``dp``: the filter inlet pressure less the
    pump inlet pressure, bar) at operating points where the model's healthy estimate of it is
    ``dp_healthy``, brought to the rated point by the model's healthy flow law: dp times the
    healthy estimate at the rated point over ``dp_healthy``. A clogged element multiplies the
    flow law (eq. 21: the loss is a function of the flow times one of the diameter), so this is
    the element's differential pressure at the rated point whatever the load it was read at,
    without the model's sizing of the clog (NaN where the healthy estimate is not positive)."""
    rated = float(_filter_dp_rated(model, FaultSpec("F3"), np.zeros(1))[0])
    h = np.asarray(dp_healthy, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(h > 0, np.asarray(dp, dtype=float) * rated / np.where(h > 0, h, 1.0),
                        np.nan)


def indicator_name(indicator: str, spec: FaultSpec) -> tuple[str, str]:
    """(name, unit) of an indicator for a fault variant: ``severity`` says what it measures."""
    ind = INDICATORS[indicator]
    if indicator == "severity" and spec.fault in CATALOGUE:
        return CATALOGUE[spec.fault].severity_unit_of(spec), "fraction"
    return ind.name, ind.unit


def indicator_value(model: Any, indicator: str, spec: FaultSpec, severity: Any) -> np.ndarray:
    """The indicator at each severity (NaN stays NaN)."""
    s = np.atleast_1d(np.asarray(severity, dtype=float))
    out = np.full(s.shape, np.nan)
    ok = np.isfinite(s)
    if ok.any():
        out[ok] = INDICATORS[indicator].of(model, spec, s[ok])
    return out


def severity_at_limit(model: Any, indicator: str, spec: FaultSpec, limit: float, *,
                      top: float = 0.9) -> float:
    """The severity at which the indicator reaches ``limit`` (NaN when it does not below
    ``top``), by bisection on the monotonic indicator."""
    lo, hi = 0.0, top
    f_lo, f_hi = (float(indicator_value(model, indicator, spec, v)[0]) for v in (lo, hi))
    rising = f_hi > f_lo
    if not (min(f_lo, f_hi) <= limit <= max(f_lo, f_hi)):
        return float("nan") if (limit > f_hi if rising else limit < f_hi) else 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        f = float(indicator_value(model, indicator, spec, mid)[0])
        if (f < limit) == rising:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


__all__ = ["INDICATORS", "MAX_SUPPLY_RATIO", "MEASURED", "Indicator", "indicator_name", "indicator_value",
           "measured_filter_dp_rated", "measured_supply_drop_rated", "rated_point",
           "severity_at_limit", "supply_drop_ratio"]
