"""The physical constants of eq. (3)-(14) and the thermocouples' time constants, fitted on
healthy rows (the first stage of ``identify``; run on all rows for the model and again inside
every cross-validation fold).

* **Combustion** (eq. 3-10): least squares where the model is linear in its constants (the
  seven d_c of eq. 8 for a given air/fuel ratio; the reduced eq. 10 of each temperature channel,
  through the thermocouple lag), Nelder-Mead over the shapes of the fuel map (eq. 3) and of the
  volumetric efficiency (eq. 5). Fuel flow is not measured, so the scale of b_c is anchored:
  the brake specific fuel consumption of the highest-power tenth of the rows equals the prior
  model's at its rated point. Air flow is not measured either: the scale of eta_v is held at
  the prior's at the rated speed. eta_m is fixed (its scale is that of d_c).
* **Hydraulics** (eq. 11-14): scipy's least squares for the two fictive pipes; only L/D^4
  (laminar) or L/D^4.75 (turbulent) is seen when one regime holds, so the feed pump's
  displacement b1 is kept from the prior and the diameter tied weakly to the prior's.
* **Thermocouples**: each probe's time constant, the one that makes its lagged estimate follow
  the measured temperature best (when the data have changes of speed or rack to show it).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares, minimize

from ..channels import P_AMBIENT_BAR, TEMPERATURES, to_si
from ..errors import ModelError
from .correction import Polynomial
from .engine import EngineModel
from .equations import (
    Constants,
    Pipe,
    air_flow,
    evaluate,
    fuel_flow,
    paper_from_reduced,
    pipe_flow,
    pipe_pressure_drop,
    temperature_basis,
)
from .healthy import HealthyData
from .modelfile import ModelFile
from .simulate import propeller_rack

FULL_ITERATIONS = 600
POWER_TERMS = (2, 3, 4, 5, 7)
"""Candidate counts of eq. (8)'s terms (1, lambda, lambda^2, lambda omega, ...): a few operating
points cannot fix all seven."""
FOLD_ITERATIONS = 150         # a fold starts from the whole data's solution


@dataclass(frozen=True, slots=True)
class Physics:
    """The fitted constants, the combustion shapes they came from (Nelder-Mead's start for a
    fold), each probe's time constant (s), and what was fitted."""

    constants: Constants
    theta: np.ndarray
    taus: np.ndarray
    taus_fitted: bool
    tau_note: str
    terms: int = POWER_TERMS[-1]


class _Inputs:
    """The rows in SI units, once."""

    def __init__(self, h: HealthyData, prior: ModelFile):
        d = h.d
        self.w = to_si("engine_speed", d["engine_speed"])
        self.x = to_si("rack_position", d["rack_position"])
        self.Po = to_si("engine_power", d["engine_power"])
        self.T = np.stack([to_si(ch, d[ch]) for ch in TEMPERATURES], axis=1)
        self.P_efc = to_si("fuel_filter_inlet_pressure", d["fuel_filter_inlet_pressure"])
        self.P_epi = to_si("pump_inlet_pressure", d["pump_inlet_pressure"])
        self.pa = (d["charge_air_pressure"] + P_AMBIENT_BAR) * 1e5 if h.with_ca else None
        self.Ta = to_si("charge_air_temp", d["charge_air_temp"]) if h.with_ca else None
        c0 = prior.constants
        if self.pa is not None and self.Ta is not None:
            c0 = replace(c0, p_a=float(np.mean(self.pa)), T_a=float(np.mean(self.Ta)))
        self.c0 = c0


def fit_physics(h: HealthyData, prior: ModelFile, *, rows: np.ndarray, source: str,
                start: Physics | None = None, groups: np.ndarray | None = None) -> Physics:
    """The constants fitted on ``rows`` (bool (n,)); from ``start`` (a fold: the whole data's
    solution, its time constants and its count of eq. 8's terms kept, fewer iterations), else
    from the prior (the time constants fitted too, and the count of eq. 8's terms the rows can
    fix chosen by leaving each operating region of ``groups`` (n,) out in turn)."""
    si = _Inputs(h, prior)
    c0 = si.c0
    w, x = si.w, si.x
    lag = _Lag(h.lag_t, h.n, prior.sensors.temperature_tau_s)
    # hydraulics, eq. (11)-(14): the filter from P_efc - P_epi, the feed line from P_epi
    filt, _ = _fit_pipe(start.constants.filter if start else c0.filter, w[rows], x[rows],
                        (si.P_efc - si.P_epi)[rows], c0.rho_c, c0.mu_c, None,
                        light=start is not None)
    feed, P_ref = _fit_pipe(start.constants.feed if start else c0.feed, w[rows], x[rows],
                            si.P_epi[rows], c0.rho_c, c0.mu_c,
                            start.constants.P_ref if start else c0.P_ref,
                            light=start is not None)
    assert P_ref is not None
    # combustion, eq. (3)-(10): Nelder-Mead over the shapes, least squares inside
    rated = prior.rated
    w_ref = to_si("engine_speed", rated.engine_speed)
    x_ref = to_si("rack_position",
                  float(propeller_rack(EngineModel(prior), [rated.engine_speed])[0]))
    ref_out = evaluate(prior.constants, np.array([w_ref]), np.array([x_ref]))
    bsfc_ref = float(ref_out.m_f[0] / ref_out.Po_eng[0])

    def shapes(theta0: np.ndarray, taus: np.ndarray, passes: int, maxiter: int,
               terms: int) -> tuple[np.ndarray, Constants]:
        weights = {ch: max(float(np.var(si.Po[rows] if ch == "engine_power"
                                        else si.T[rows, TEMPERATURES.index(ch)])), 1e-12)
                   for ch in ("engine_power",) + TEMPERATURES}
        best: Constants | None = None
        problem = _CombustionFit(c0, w, x, si.Po, si.T, bsfc_ref, w_ref, si.pa, si.Ta, rows,
                                 lag, taus, terms)
        for _pass in range(passes):
            sol = minimize(problem.cost, theta0, args=(weights,), method="Nelder-Mead",
                           options={"maxiter": maxiter, "xatol": 1e-5, "fatol": 1e-9})
            theta0 = sol.x
            r = problem(sol.x, weights)
            if r is None or not np.isfinite(r[0]):
                raise ModelError(f"{source}: the combustion fit did not converge (the data may "
                                 "not be from a running, healthy engine)")
            best = r[1]
            # second pass: weight each channel by its residual variance
            out = evaluate(best, w, x, p_a=si.pa, T_a=si.Ta)
            weights = {"engine_power": max(float(np.var((out.Po_eng - si.Po)[rows])), 1e-12)}
            for j, ch in enumerate(TEMPERATURES):
                Tl = lag(out.T[:, j], taus[j])
                weights[ch] = max(float(np.var((Tl - si.T[:, j])[rows])), 1e-12)
        assert best is not None
        return theta0, best

    if start is not None:
        theta, best = shapes(start.theta, start.taus, 1, FOLD_ITERATIONS, start.terms)
        return Physics(replace(best, filter=filt, feed=feed, P_ref=P_ref), theta, start.taus,
                       start.taus_fitted, start.tau_note, start.terms)
    eta_ref = c0.a_c[0] + c0.a_c[1] * w_ref + c0.a_c[2] * w_ref**2
    theta = np.array([c0.b_c[0] / c0.b_c[1], c0.b_c[2] / c0.b_c[1],
                      (c0.a_c[1] * w_ref + 2 * c0.a_c[2] * w_ref**2) / eta_ref,
                      c0.a_c[2] * w_ref**2 / eta_ref])
    taus = np.array([prior.sensors.tau_of(ch) for ch in TEMPERATURES])
    terms = POWER_TERMS[-1]
    theta, best = shapes(theta, taus, 2, FULL_ITERATIONS, terms)
    if groups is not None:
        terms = _power_terms(best, w, x, si.Po, si.pa, si.Ta, rows, groups)
        if terms != POWER_TERMS[-1]:
            theta, best = shapes(theta, taus, 2, FULL_ITERATIONS, terms)
    # thermocouple time constants: for each probe, the one that makes its lagged estimate
    # follow best (probes differ); the combustion shapes refitted with them
    tau0 = prior.sensors.temperature_tau_s
    note = f"thermocouple time constant {tau0:g} s kept from the prior"
    fitted_any = False
    if h.lag_t is not None:
        fitted = _fit_tau(best, w, x, si.pa, si.Ta, si.T, rows, lag)
        if fitted is None:
            note += " (the data do not show it: no changes of speed or rack)"
        else:
            taus = np.array([fitted.get(ch, taus[j]) for j, ch in enumerate(TEMPERATURES)])
            theta, best = shapes(theta, taus, 2, FULL_ITERATIONS, terms)
            fitted_any = True
            note = (f"thermocouple time constants {np.min(taus):.1f}-{np.max(taus):.1f} s "
                    f"fitted per probe on {int(rows.sum())} rows")
    elif h.t is not None:
        note += " (rows minutes apart: each row has settled, the lag does not show)"
    return Physics(replace(best, filter=filt, feed=feed, P_ref=P_ref), theta, taus, fitted_any,
                   note, terms)


def lag_of(h: HealthyData, taus: np.ndarray) -> _Lag:
    """The thermocouple lag over the rows (identity where the rows have settled)."""
    return _Lag(h.lag_t, h.n, float(np.mean(taus)) if taus.size else 0.0)


def _fit_pipe(prior: Pipe, w: np.ndarray, x: np.ndarray, target: np.ndarray, rho: float,
              mu: float, with_ref: float | None, *, light: bool = False
              ) -> tuple[Pipe, float | None]:
    """Least squares over (log L, log D, r2, r3[, P_ref]) of one fictive pipe (``light``: from
    ``prior`` alone, a fold starting from the whole data's solution)."""
    b1 = prior.b[0]
    scale = max(float(np.std(target)), 1e2)

    def make(p: np.ndarray) -> Pipe:
        return Pipe(length=float(np.exp(p[0])), diameter=float(np.exp(p[1])),
                    b=(b1, b1 * p[2], b1 * p[3]))

    def resid(p: np.ndarray) -> np.ndarray:
        pipe = make(p)
        dP, _ = pipe_pressure_drop(pipe_flow(pipe, w, x, rho), length=pipe.length,
                                   diameter=pipe.diameter, rho_c=rho, mu_c=mu)
        pred = dP + (p[4] if with_ref is not None else 0.0)
        return np.concatenate([(pred - target) / scale,
                               [0.1 * (p[1] - np.log(prior.diameter)) * np.sqrt(len(target))]])

    starts = []
    base = [np.log(prior.length), np.log(prior.diameter), prior.b[1] / b1, prior.b[2] / b1]
    for dscale, lscale in (((1.0, 1.0),) if light else
                           ((1.0, 1.0), (2.0, 2.0**4.5), (0.6, 0.6**4.75))):
        p0 = list(base)
        p0[0] += np.log(lscale)
        p0[1] += np.log(dscale)
        if with_ref is not None:
            p0.append(with_ref)
        starts.append(p0)
    best = None
    for p0 in starts:
        sol = least_squares(resid, p0, x_scale="jac", max_nfev=400)
        if best is None or sol.cost < best.cost:
            best = sol
    assert best is not None
    return make(best.x), (float(best.x[4]) if with_ref is not None else None)


ODD_STEP = 0.5
"""A step further than this share from the rows' period is not one sample (rows missing, left
out for an empty reading): the lag steps over it with its own length."""


class _Lag:
    """The thermocouple lag over the rows of the data, restarting at gaps (each stretch starts
    from its first value, as if steady): applied to columns, it is linear, so a linear fit of
    lagged columns is a fit through the lag.

    Within a stretch the filter steps one period per row. A stretch with a step of another
    length (a row or a few missing) is put on its regular grid, each step rounded on its own to
    a whole number of periods (at least one) and the missing rows holding the next row's value:
    one filter over the grid, the rows read back from it. Over a missing row the lag so decays
    by exp(-dt / tau) instead of taking the step for one period (which biased the time
    constants fitted and the temperatures' fit when rows were missing here and there). A
    stretch without such a step is filtered as before, to the same bits (a jittered clock
    within half a period per step included)."""

    def __init__(self, t: np.ndarray | None, n: int, tau: float):
        self.tau = tau
        if t is None or n < 2:
            self.period, self.starts = 1.0, np.array([0])
            dt = None
        else:
            dt = np.diff(t)
            self.period = float(np.median(dt))
            self.starts = np.flatnonzero(np.r_[True, dt > 5.0 * self.period])
        self.n = n
        ends = self.starts[1:].tolist() + [n]
        self._stretches = list(zip(self.starts.tolist(), ends))
        # per stretch: None (every step one period), or (row of each grid point, grid point of
        # each row)
        self._grid: list[tuple[np.ndarray, np.ndarray] | None] = [None] * len(self._stretches)
        if dt is not None:
            steps = dt / self.period
            odd = np.abs(steps - 1.0) > ODD_STEP
            odd[self.starts[1:] - 1] = False          # a gap: the stretch restarts there
            which = np.searchsorted(self.starts, np.flatnonzero(odd) + 1, side="right") - 1
            for i in np.unique(which).tolist():
                s0, s1 = self._stretches[i]
                k = np.maximum(np.rint(steps[s0:s1 - 1]), 1.0).astype(np.int64)
                pos = np.r_[0, np.cumsum(k)]
                self._grid[i] = (np.searchsorted(pos, np.arange(pos[-1] + 1)), pos)
        self._timed = t is not None
        self.active = t is not None and tau > 0

    def __call__(self, X: np.ndarray, tau: float | None = None) -> np.ndarray:
        tau = self.tau if tau is None else tau
        if not self._timed or tau <= 0:
            return np.asarray(X, dtype=float)
        from scipy.signal import lfilter

        X = np.asarray(X, dtype=float)
        flat = X.reshape(self.n, -1)
        out = np.empty_like(flat)
        a_ = 1.0 - np.exp(-self.period / tau)
        b, a = np.array([a_]), np.array([1.0, a_ - 1.0])
        for (s0, s1), grid in zip(self._stretches, self._grid):
            # y_t = (1 - a) y_(t-1) + a x_t from y_(s0-1) = x_s0 (steady at the stretch's start)
            zi = (1.0 - a_) * flat[s0][None, :]
            if grid is None:
                out[s0:s1], _ = lfilter(b, a, flat[s0:s1], axis=0, zi=zi)
            else:
                src, pos = grid
                out[s0:s1] = lfilter(b, a, flat[s0:s1][src], axis=0, zi=zi)[0][pos]
        return out.reshape(X.shape)


class _CombustionFit:
    """Inner linear least squares for a given nonlinear shape theta = (t1, t3, s1, s2): what
    Nelder-Mead minimises.

    Arrays cover every row in time order; ``fit`` selects the rows fitted. Temperatures are
    fitted through the thermocouple lag (the lagged basis of the reduced eq. 10). ``terms``:
    the first so many of eq. (8)'s seven d_c (the others 0). What does not depend on theta
    (the top tenth of the power, the theoretical air flow, the lagged columns of the basis that
    hold no lambda) is computed once; each is computed by the same operations as it would be at
    every call, so the cost has the same bits (the lag filters each column on its own). Eq. (3)
    to (6) and the reduced eq. (10)'s basis are written out here as in :mod:`.equations`
    (a test holds the two to the same bits).
    """

    def __init__(self, prior: Constants, w: np.ndarray, x: np.ndarray, Po: np.ndarray,
                 T: np.ndarray, bsfc_ref: float, w_ref: float, p_a: np.ndarray | None,
                 T_a: np.ndarray | None, fit: np.ndarray, lag: _Lag, taus: np.ndarray,
                 terms: int = POWER_TERMS[-1]):
        self.prior, self.w, self.x, self.fit, self.lag = prior, w, x, fit, lag
        self.bsfc_ref, self.w_ref, self.taus, self.terms = bsfc_ref, w_ref, taus, terms
        self.Pf = Po[fit]
        self.top = fit & (Po >= np.quantile(self.Pf, 0.9))
        self.Po_top = np.mean(Po[self.top])
        self.eta_ref = prior.a_c[0] + prior.a_c[1] * w_ref + prior.a_c[2] * w_ref**2
        self.x2, self.w2 = x**2, w**2
        p = prior.p_a if p_a is None else p_a
        Ta = prior.T_a if T_a is None else T_a
        # eq. (6), as air_flow computes it
        self.m_th = prior.n_cyl * prior.V_cyl * p / (prior.r_air * Ta) * w / (4.0 * np.pi)
        self.Tf = [np.ascontiguousarray(T[fit, j]) for j in range(len(TEMPERATURES))]
        # the basis' columns without lambda (1, 1/omega, T_a), lagged once per time constant
        one = np.ones_like(w)
        fixed = np.column_stack([one, one / w, np.full(w.shape, prior.T_a) if T_a is None
                                 else T_a])
        self.basis: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        for tau in np.unique(taus):
            f = lag(fixed, tau)[fit]
            B = np.empty((f.shape[0], 4))          # (1, g, lambda, 1/omega), g and lambda
            B[:, 0], B[:, 3] = f[:, 0], f[:, 1]     # filled at each call
            self.basis[float(tau)] = (B, np.ascontiguousarray(f[:, 2]))

    def _linear(self, theta: np.ndarray, weights: Mapping[str, float], full: bool
                ) -> tuple[float, Constants | None] | None:
        t1, t3, s1, s2 = theta
        x, w, fit, terms, prior = self.x, self.w, self.fit, self.terms, self.prior
        q = t1 + x + t3 * self.x2
        if np.any(q <= 0):
            return None
        # fuel scale: BSFC of the highest-power tenth = bsfc_ref (kg/J)
        top = self.top
        k = self.bsfc_ref * self.Po_top / np.mean(w[top] * q[top])
        b_c = (k * t1, k, k * t3)
        w_ref, eta_ref = self.w_ref, self.eta_ref
        # eta_v = eta_ref (1 + s1 u + s2 u^2), u = (w - w_ref)/w_ref  ->  a1 + a2 w + a3 w^2
        a3 = eta_ref * s2 / w_ref**2
        a2 = eta_ref * (s1 / w_ref - 2 * s2 / w_ref)
        a1 = eta_ref * (1 - s1 + s2)
        b1, b2, b3 = b_c
        m_f = w * (b1 + b2 * x + b3 * self.x2)                          # eq. (3)
        m_ei = (a1 + a2 * w + a3 * self.w2) * self.m_th                 # eq. (4)-(5)
        if np.any(m_ei <= 0):
            return None
        lam = m_ei / m_f
        scale = m_ei * prior.LHV / prior.eta_m
        cols = _power_columns(lam, w, scale)[fit, :terms]
        cs = np.abs(cols).max(axis=0)
        Pf = self.Pf
        d, *_ = np.linalg.lstsq(cols / cs, Pf, rcond=None)
        d7 = np.zeros(7)
        d7[:terms] = d / cs
        if terms < 7:                             # the seven columns, the others 0
            cols7 = np.zeros((cols.shape[0], 7))
            cols7[:, :terms] = cols
            cols = cols7
        cost = float(np.sum((cols @ d7 - Pf) ** 2)) / weights["engine_power"]
        g = 1.0 / (1.2 + lam / 15.0)                                    # temperature_basis
        moving = np.column_stack([g, lam])
        for tau, (B, _Ta) in self.basis.items():
            B[:, 1:3] = self.lag(moving, tau)[fit]
        red = []
        for j, ch in enumerate(TEMPERATURES):
            B, Ta = self.basis[float(self.taus[j])]
            Tj = self.Tf[j]
            coef, *_ = np.linalg.lstsq(B, Tj - Ta, rcond=None)
            red.append(coef)
            cost += float(np.sum((B @ coef + Ta - Tj) ** 2)) / weights[ch]
        if not full:
            return cost, None
        a_T = tuple(tuple(r) for r in paper_from_reduced(np.array(red)))
        return cost, replace(prior, b_c=b_c, a_c=(a1, a2, a3), d_c=tuple(d7), a_T=a_T)

    def cost(self, theta: np.ndarray, weights: Mapping[str, float]) -> float:
        """The weighted sum of squares at theta (1e30 where the shape is not physical)."""
        r = self._linear(theta, weights, False)
        return 1e30 if r is None or not np.isfinite(r[0]) else r[0]

    def __call__(self, theta: np.ndarray, weights: Mapping[str, float]
                 ) -> tuple[float, Constants] | None:
        """(cost, the constants) at theta, or None where the shape is not physical."""
        r = self._linear(theta, weights, True)
        if r is None or r[1] is None:
            return None
        return r[0], r[1]


def _power_columns(lam: np.ndarray, w: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Eq. (8)'s seven terms at every row, times m_ei LHV / eta_m: shape (n, 7)."""
    return np.stack([np.ones_like(lam), lam, lam**2, lam * w, lam**2 * w, lam * w**2,
                     lam**2 * w**2], axis=1) * scale[:, None]


def _power_terms(c: Constants, w: np.ndarray, x: np.ndarray, Po: np.ndarray,
                 p_a: np.ndarray | None, T_a: np.ndarray | None, rows: np.ndarray,
                 groups: np.ndarray) -> int:
    """How many of eq. (8)'s terms the rows can fix: the count whose fit, each operating
    region predicted by the others (leave one region out, at the combustion shapes found),
    has the smallest held-out error, the fewest within 2 % of it."""
    lam = air_flow(c, w, p_a, T_a) / fuel_flow(c, w, x)
    cols = _power_columns(lam, w, air_flow(c, w, p_a, T_a) * c.LHV / c.eta_m)
    ids = np.unique(groups[rows])
    if ids.size < 4:
        return POWER_TERMS[-1]
    score = {}
    for k in POWER_TERMS:
        if k >= ids.size:
            continue
        err = []
        for g in ids:
            tr, te = rows & (groups != g), rows & (groups == g)
            A = cols[tr, :k]
            cs = np.abs(A).max(axis=0)
            d, *_ = np.linalg.lstsq(A / cs, Po[tr], rcond=None)
            err.append(Po[te] - cols[te, :k] @ (d / cs))
        score[k] = float(np.sqrt(np.mean(np.concatenate(err) ** 2)))
    if not score:
        return POWER_TERMS[0]
    best = min(score.values())
    return min(k for k, s in score.items() if s <= 1.02 * best)


def boost_map(speed: np.ndarray, rack: np.ndarray, pressure: np.ndarray) -> Polynomial:
    """The charge-air pressure (bar gauge) as a quadratic in speed and rack."""
    feats = ("engine_speed", "rack_position")
    X = np.stack([speed, rack], axis=1)
    center = X.mean(axis=0)
    scale = np.maximum(X.std(axis=0), 1e-6)
    U = (X - center) / scale
    powers = ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2))
    D = np.stack([U[:, 0] ** a * U[:, 1] ** b for a, b in powers], axis=1)
    coef, *_ = np.linalg.lstsq(D, pressure, rcond=None)
    return Polynomial(feats, tuple(map(float, center)), tuple(map(float, scale)), powers,
                      tuple(float(c) for c in coef))


def _fit_tau(c: Constants, w: np.ndarray, x: np.ndarray, pa: np.ndarray | None,
             Ta: np.ndarray | None, T: np.ndarray, fit: np.ndarray, lag: _Lag
             ) -> dict[str, float] | None:
    """Each thermocouple's time constant (s): the one that makes its lagged estimate follow the
    measured temperature best, the linear part of eq. (10) refitted at each trial. None when
    the data cannot tell (no change of speed or rack: every time constant fits as well)."""
    from scipy.optimize import minimize_scalar

    out = evaluate(c, w, x, p_a=pa, T_a=Ta)
    lam = out.m_ei / out.m_f
    B0 = np.column_stack([temperature_basis(lam, w),
                          np.full(w.shape, c.T_a) if Ta is None else Ta])

    def cost(tau: float, j: int) -> float:
        BT = lag(B0, max(tau, 0.0))[fit]
        B, Tl = BT[:, :4], BT[:, 4]
        coef, *_ = np.linalg.lstsq(B, T[fit, j] - Tl, rcond=None)
        return float(np.sum((B @ coef + Tl - T[fit, j]) ** 2))

    grid = np.r_[0.0, np.geomspace(0.5, 120.0, 25)]
    lagged_grid = [lag(B0, g)[fit] for g in grid]
    out_tau: dict[str, float] = {}
    for j, ch in enumerate(TEMPERATURES):
        costs = []
        for BT in lagged_grid:
            B, Tl = BT[:, :4], BT[:, 4]
            coef, *_ = np.linalg.lstsq(B, T[fit, j] - Tl, rcond=None)
            costs.append(float(np.sum((B @ coef + Tl - T[fit, j]) ** 2)))
        arr = np.array(costs)
        if (arr.max() - arr.min()) < 0.01 * arr.min():
            return None
        k = int(np.argmin(arr))
        lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
        sol = minimize_scalar(cost, args=(j,), bounds=(lo, hi), method="bounded",
                              options={"xatol": 0.05})
        if not sol.success or not np.isfinite(sol.fun) or sol.x >= 119.0:
            return None
        out_tau[ch] = float(round(sol.x, 2))
    return out_tau
