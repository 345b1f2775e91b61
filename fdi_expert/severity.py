"""How bad: the size of a fault's parameter variation that best explains the residuals.

A fault of the paper is a parameter variation of some size (eq. 15-22): the filter's flow
diameter lost (F3), the cylinder's fuel (F1), the fuel's viscosity, density or heating value
(F2), the fuel delivery lost (F4-F6). For one fault variant, the model gives the residual that a
variation of size s leaves on every channel at the snapshot's measured speed and rack, g(s):
the faulty engine's estimate minus the healthy one at the same measured inputs (the speed the
sensors read; a governor holds it, so the variation's own speed change is not applied). The
severity is the s that minimises

    chi2(s) = sum over observed channels of ((r_c - g_c(s)) / sigma_c)^2

with r the residuals (measured - corrected estimate - healthy bias) and sigma the spread of a
single healthy residual (the sensors' noise, the model's measured error at that point and the
wander of the temperatures: the model file's ``uncertainty``). The interval at ``level`` (90 %
by default) is the profile-likelihood one, {s : chi2(s) <= chi2_min + q}, q the ``level``
quantile of chi-square with one degree of freedom. g is evaluated on a grid of severities
(:data:`GRID`, 0-60 %) and the minimum refined by a parabola through its neighbours; the
interval's ends are interpolated where chi2 crosses the level. A severity at the grid's top
(60 %) is reported as it is, and its ``high`` then means "at least".

The residuals' errors are those the diagnosis assumes: the input sensors' noise, shared by
power and the temperatures through one common factor (:mod:`fdi_expert.residuals`), beside
each channel's own part (the rest of the sensors' noise, the model's error and the
temperatures' own wander); chi2 is the generalised least-squares one of that covariance. The
temperatures' wander shared by all eight (weather, load) is not in it: on a ship at sea an
interval of a fault that moves every temperature alike (F4-F6, F2 heating value) is narrower
than it should be (docs/usage.md gives the coverage measured).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from statistics import NormalDist
from typing import Any

import numpy as np

from .faults import CATALOGUE, Catalogue, FaultSpec

GRID = np.linspace(0.0, 0.6, 241)
"""Severities (fractions) at which the model is evaluated: 0-60 % in steps of 0.25 %."""
LEVEL = 0.9
"""The interval's default level."""
MONITOR_GRID = np.linspace(0.0, 0.6, 121)
"""The monitor's grid (0.5 % steps: it sizes a fault once a minute over long histories)."""


@dataclass(frozen=True, slots=True)
class Severity:
    """A fault variant's size: the best estimate, its interval and what it measures."""

    now: float
    low: float
    high: float
    unit: str
    level: float = LEVEL

    @property
    def unbounded(self) -> bool:
        """The interval reaches the top of what is sized (60 %): its ``high`` is "at least"."""
        return self.high >= float(GRID[-1]) - 1e-9

    def to_dict(self) -> dict[str, Any]:
        """``high`` is None where the interval reaches the top of the grid (60 %)."""
        return {"now": round(self.now, 4), "low": round(self.low, 4),
                "high": None if self.unbounded else round(self.high, 4), "unit": self.unit,
                "level": self.level}

    def text(self) -> str:
        """'8.1 % (6.0-10.3 %, 90 %) of the filter's flow diameter lost'."""
        unit = self.unit.removeprefix("fraction of ")
        if self.unbounded:
            return (f"{100 * self.low:.1f} % or more ({100 * self.level:g} %; sized up to "
                    f"{100 * float(GRID[-1]):g} %) of {unit}")
        return (f"{100 * self.now:.1f} % ({100 * self.low:.1f}-{100 * self.high:.1f} %, "
                f"{100 * self.level:g} %) of {unit}")


def _quantile(level: float) -> float:
    z = NormalDist().inv_cdf(0.5 + level / 2.0)
    return z * z


def interval_ratio(level: float, base: float = LEVEL) -> float:
    """How much wider the interval at ``level`` is than at ``base``: its ends move with the
    square root of the chi-square quantile :func:`estimate_severity` cuts at (the normal
    quantile's ratio)."""
    return math.sqrt(_quantile(level) / _quantile(base))


def estimate_severity(model: Any, spec: FaultSpec, speed: Any, rack: Any,
                      residuals: np.ndarray, sigma: np.ndarray, channels: Sequence[str], *,
                      common: np.ndarray | None = None, level: float = LEVEL,
                      grid: np.ndarray = GRID,
                      catalogue: Catalogue = CATALOGUE
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(now, low, high), each shape (n,): the severity of ``spec`` at each of n rows of
    ``residuals`` (n, C) over ``channels`` (NaN: unobserved), ``sigma`` (n, C) the spread of
    their independent parts and ``common`` (n, C) the loadings of one error they share (the
    input sensors' noise moves power and the temperatures together), at measured ``speed`` and
    ``rack`` (n,). NaN where no observed channel moves."""
    from .signatures import variant_residuals  # only when a fault is probable

    n_ = np.atleast_1d(np.asarray(speed, dtype=float))
    x_ = np.atleast_1d(np.asarray(rack, dtype=float))
    R = np.atleast_2d(np.asarray(residuals, dtype=float))
    S = np.atleast_2d(np.asarray(sigma, dtype=float))
    n, G = n_.size, grid.size
    g = variant_residuals(model, spec, np.repeat(n_, G), np.repeat(x_, G), np.tile(grid, n),
                          speed_coupling=0.0, catalogue=catalogue)
    pred = np.stack([np.asarray(g[ch], dtype=float).reshape(n, G) for ch in channels], axis=2)
    ok = np.isfinite(R) & np.isfinite(S) & (S > 0)
    w = np.where(ok, 1.0 / np.where(ok, S, 1.0) ** 2, 0.0)           # (n, C)
    moves = np.abs(pred[:, -1, :] - pred[:, 0, :]) * np.sqrt(w) > 1e-6
    e = np.where(ok, R, 0.0)[:, None, :] - pred                       # (n, G, C)
    chi2 = np.einsum("ngc,nc->ng", e ** 2, w)
    if common is not None:
        # one common factor u (n, C) beside the independent parts (Woodbury's identity):
        # e' (diag(S^2) + u u')^-1 e = sum e^2 / S^2 - (sum e u / S^2)^2 / (1 + sum u^2 / S^2)
        u = np.where(ok, np.atleast_2d(np.asarray(common, dtype=float)), 0.0)
        chi2 -= np.einsum("ngc,nc->ng", e, u * w) ** 2 / (1.0 + np.sum(u * u * w, axis=1))[:, None]
    k = np.argmin(chi2, axis=1)
    rows = np.arange(n)
    best = grid[k].copy()
    inner = (k > 0) & (k < G - 1)
    if inner.any():                        # a parabola through the minimum and its neighbours
        i = rows[inner]
        c0, c1, c2 = chi2[i, k[i] - 1], chi2[i, k[i]], chi2[i, k[i] + 1]
        den = c0 - 2 * c1 + c2
        step = grid[1] - grid[0]
        shift = np.where(den > 0, 0.5 * (c0 - c2) / np.where(den > 0, den, 1.0), 0.0)
        best[i] = grid[k[i]] + np.clip(shift, -0.5, 0.5) * step
    low, high = np.empty(n), np.empty(n)
    q = _quantile(level)
    for r in range(n):
        c, m = chi2[r], chi2[r, k[r]] + q
        lo = k[r]
        while lo > 0 and c[lo - 1] <= m:
            lo -= 1
        hi = k[r]
        while hi < G - 1 and c[hi + 1] <= m:
            hi += 1
        low[r] = grid[lo] if lo == 0 else np.interp(m, [c[lo], c[lo - 1]],
                                                    [grid[lo], grid[lo - 1]])
        high[r] = grid[hi] if hi == G - 1 else np.interp(m, [c[hi], c[hi + 1]],
                                                         [grid[hi], grid[hi + 1]])
    none = ~moves.any(axis=1)
    for a in (best, low, high):
        a[none] = np.nan
    return best, np.minimum(low, best), np.maximum(high, best)


BACKFIT_ROUNDS = 1
"""Rounds of :func:`estimate_together` after the first fault alone (measured: a second round
changes no size by a step of the monitor's grid)."""


def sized_apart(a: str, b: str, catalogue: Catalogue = CATALOGUE) -> bool:
    """Two faults of the catalogue that vary different parameters, so that two sizes of them
    mean something (F4, F5 and F6 all vary the fuel delivery, eq. 22: one size)."""
    ka, kb = catalogue[a], catalogue[b]
    return not (ka.parameter == kb.parameter and ka.variation is kb.variation)


def effect(model: Any, spec: FaultSpec, speed: Any, rack: Any, s: np.ndarray,
           channels: Sequence[str], *, catalogue: Catalogue = CATALOGUE) -> np.ndarray:
    """(n, C): the residuals a fault variant of severity ``s`` (n,) leaves over ``channels``
    at measured ``speed`` and ``rack`` (n,) (nothing where ``s`` is NaN)."""
    from .signatures import variant_residuals
    g = variant_residuals(model, spec, np.atleast_1d(np.asarray(speed, dtype=float)),
                          np.atleast_1d(np.asarray(rack, dtype=float)),
                          np.nan_to_num(np.asarray(s, dtype=float)), speed_coupling=0.0,
                          catalogue=catalogue)
    return np.stack([np.asarray(g[ch], dtype=float) for ch in channels], axis=1)


def estimate_together(model: Any, first: FaultSpec, second: FaultSpec, speed: Any, rack: Any,
                      residuals: np.ndarray, sigma: np.ndarray, channels: Sequence[str], *,
                      common: np.ndarray | None = None, level: float = LEVEL,
                      grid: np.ndarray = GRID, catalogue: Catalogue = CATALOGUE
                      ) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray],
                                 tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The (now, low, high) of two faults present together (as :func:`estimate_severity`,
    each (n,)): ``first`` sized alone, then :data:`BACKFIT_ROUNDS` rounds of each on the
    residuals less the other's effect at its size (backfitting: the pairs' signatures add, the
    largest interaction measured 0.07 sigma at 1 %). Each interval is the one given the
    other's size."""
    R = np.atleast_2d(np.asarray(residuals, dtype=float))

    def size(spec: FaultSpec, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return estimate_severity(model, spec, speed, rack, r, sigma, channels, common=common,
                                 level=level, grid=grid, catalogue=catalogue)

    a = size(first, R)
    b = a
    for _ in range(BACKFIT_ROUNDS):
        b = size(second, R - effect(model, first, speed, rack, a[0], channels,
                                    catalogue=catalogue))
        a = size(first, R - effect(model, second, speed, rack, b[0], channels,
                                   catalogue=catalogue))
    return a, b


def _snapshot_arrays(speed: float, rack: float, residuals: Mapping[str, float],
                     sigma: Mapping[str, float], common: Mapping[str, float] | None
                     ) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray | None] | None:
    """(channels, residuals (1, C), sigma (1, C), common (1, C) or None) of one snapshot's
    mappings by channel, as :func:`estimate_severity` takes them; None when no channel is
    observed or the inputs are not finite."""
    chans = [ch for ch in residuals if ch in sigma]
    if not chans or not (np.isfinite(speed) and np.isfinite(rack)):
        return None
    u = None if common is None else np.array([[common.get(c, 0.0) for c in chans]])
    return (chans, np.array([[residuals[c] for c in chans]]),
            np.array([[sigma[c] for c in chans]]), u)


def _as_severity(spec: FaultSpec, got: tuple[np.ndarray, np.ndarray, np.ndarray], level: float,
                 catalogue: Catalogue) -> Severity | None:
    """The :class:`Severity` of a one-row (now, low, high); None where nothing was sized."""
    now, low, high = got
    if not np.isfinite(now[0]):
        return None
    return Severity(float(now[0]), float(low[0]), float(high[0]),
                    catalogue[spec.fault].severity_unit_of(spec), level)


def severity_of(model: Any, spec: FaultSpec, speed: float, rack: float,
                residuals: Mapping[str, float], sigma: Mapping[str, float],
                common: Mapping[str, float] | None = None, *, level: float = LEVEL,
                catalogue: Catalogue = CATALOGUE) -> Severity | None:
    """The :class:`Severity` of one snapshot (``residuals``, ``sigma`` and ``common`` by
    channel, as :func:`estimate_severity`; a channel absent from the first two is unobserved);
    None when no observed channel moves with the fault."""
    arr = _snapshot_arrays(speed, rack, residuals, sigma, common)
    if arr is None:
        return None
    chans, R, S, u = arr
    return _as_severity(spec, estimate_severity(model, spec, [speed], [rack], R, S, chans,
                                                common=u, level=level, catalogue=catalogue),
                        level, catalogue)


def severities_together(model: Any, first: FaultSpec, second: FaultSpec, speed: float,
                        rack: float, residuals: Mapping[str, float], sigma: Mapping[str, float],
                        common: Mapping[str, float] | None = None, *, level: float = LEVEL,
                        catalogue: Catalogue = CATALOGUE
                        ) -> tuple[Severity | None, Severity | None]:
    """The :class:`Severity` of two faults of one snapshot sized together
    (:func:`estimate_together`; the arguments as :func:`severity_of`)."""
    arr = _snapshot_arrays(speed, rack, residuals, sigma, common)
    if arr is None:
        return None, None
    chans, R, S, u = arr
    a, b = estimate_together(model, first, second, [speed], [rack], R, S, chans, common=u,
                             level=level, catalogue=catalogue)
    return _as_severity(first, a, level, catalogue), _as_severity(second, b, level, catalogue)


__all__ = ["BACKFIT_ROUNDS", "GRID", "LEVEL", "MONITOR_GRID", "Severity", "effect",
           "estimate_severity", "estimate_together", "interval_ratio", "severities_together",
           "severity_of", "sized_apart"]
