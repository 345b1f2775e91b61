"""Identification of the model from healthy bench or service data, as the paper does it, plus
the grey-box correction and the honest uncertainty of what remains.

1. **Constants** of eq. (3)-(14): least squares where the model is linear in its constants (the
   seven d_c of eq. 8 for a given air/fuel ratio; the reduced eq. 10 of each temperature
   channel), a nonlinear optimiser for the rest: Nelder-Mead over the shapes of the fuel map
   (eq. 3) and of the volumetric efficiency (eq. 5), scipy's least squares for the two fictive
   pipes (eq. 11-13). When the data log the charge-air channels, eq. (6), (9) and (10) use them
   in place of the constants p_a and T_a, and the model file records it (``inputs``), with a
   boost map and the mean charge-air temperature to fall back on when they are not logged.
2. **The thermocouple time constant**, from the rows settling after each change of speed or rack.
3. **The grey-box correction** (:mod:`fdi_expert.model.correction`): what the constants leave,
   as a low-order polynomial over the operating point, its degree chosen by cross-validation
   blocked by operating region.
4. **The uncertainty** (:mod:`fdi_expert.model.uncertainty`): the held-out residuals after the
   cross-validated correction, split into a fast part (sensor noise, with its autocorrelation)
   and a slow part (the model error left at unseen operating points), for snapshots and for the
   monitor's memories.

Identifiability traps (engine-facts.md) and how they are handled:

* eq. (2) misprinted: eq. (8) is fitted.
* eq. (10) has a redundant constant: the reduced form c0 + c1/(1.2 + l/15) + c2 l + c3/omega is
  fitted and stored with a_c8 = 0.
* fuel flow is not measured: the scale of b_c is anchored so that the brake specific fuel
  consumption of the highest-power tenth of the data equals the prior model's at its rated point
  (212 g/kWh for the reference engine). Only the shape of the rack map is fitted.
* air flow is not measured either: the scale of eta_v is held at the prior's value at the rated
  speed; its shape over speed is fitted. eta_m is fixed (its scale is that of d_c).
* the pipes: only L/D^4 (laminar) or L/D^4.75 (turbulent) is seen when one regime holds; the
  feed pump's displacement b1 is kept from the prior and the diameter is tied weakly to the
  prior's, so the fit stays well posed whichever regime the data show.
"""

from __future__ import annotations

import datetime as _dt
import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares, minimize

from ..channels import (
    CHARGE_AIR,
    DERIVED,
    ESTIMATED,
    INPUTS,
    P_AMBIENT_BAR,
    PAPER_SENSORS,
    RESIDUAL_CHANNELS,
    TEMPERATURES,
    to_si,
)
from ..errors import ModelError
from ..filters import transient_rows
from .correction import (
    Polynomial,
    fit_correction,
    fold_distance,
    operating_groups,
    region_groups,
    support_of,
)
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
from .modelfile import ChargeAirFallback, ModelFile, NoiseStats, OperatingRange
from .simulate import propeller_rack
from .uncertainty import Uncertainty, measure, total_correlation

MIN_ROWS = 50
MIN_POINTS = 5
HELD_OUT_CHUNKS = 20   # contiguous chunks; every 4th is held out (for the constants' report)


@dataclass(frozen=True, slots=True)
class ChannelFit:
    """How well one channel is estimated, edge units."""

    channel: str
    rms_fit: float           # physical model, rows it was fitted on
    r2_fit: float
    rms_held_out: float      # physical model, held-out rows
    r2_held_out: float
    bias_held_out: float
    rms_before: float        # held-out regions, physical model alone (blocked cross-validation)
    rms_after: float         # held-out regions, with the correction
    degree: int              # of the correction (-1: none)
    fast: float              # short-term part of the residual (sensor noise)
    slow: float              # model error left at unseen operating points


@dataclass(frozen=True, slots=True)
class IdentifyResult:
    model: ModelFile
    fits: tuple[ChannelFit, ...]
    n_rows: int
    n_fit: int
    n_held_out: int
    n_regions: int
    warnings: tuple[str, ...]

    def format(self) -> str:
        lines = [f"identified on {self.n_fit} rows, constants checked on {self.n_held_out} "
                 f"held-out rows; correction cross-validated over {self.n_regions} operating "
                 "regions (each left out in turn)",
                 f"inputs: {', '.join(self.model.inputs)}",
                 f"{'channel':28} {'RMS fit':>9} {'held-out':>9} {'regions:':>9} "
                 f"{'corrected':>9} {'degree':>6} {'noise':>8} {'model err':>9}",
                 f"{'':28} {'':>9} {'':>9} {'physical':>9} {'':>9}"]
        def cell(v: float, width: int) -> str:       # a figure not computed: "-", never nan
            return f"{v:{width}.4g}" if math.isfinite(v) else f"{'-':>{width}}"

        for f in self.fits:
            lines.append(f"{f.channel:28} {cell(f.rms_fit, 9)} {cell(f.rms_held_out, 9)} "
                         f"{cell(f.rms_before, 9)} {cell(f.rms_after, 9)} "
                         f"{f.degree if f.degree >= 0 else '-':>6} {cell(f.fast, 8)} "
                         f"{cell(f.slow, 9)}")
        derived = [f.channel for f in self.fits if f.channel in DERIVED]
        if derived:
            lines.append(f"{', '.join(derived)}: derived (inlet minus pump inlet pressure), "
                         "shown for the physical model; no correction or uncertainty of its own "
                         "('-')")
        lines.append(self.model.provenance.get("temperature_tau", ""))
        return "\n".join(lines)


def _r2(y: np.ndarray, r: np.ndarray) -> float:
    ss = np.sum((y - y.mean()) ** 2)
    return float(1.0 - np.sum(r**2) / ss) if ss > 0 else float("nan")


def check_identifiable(data: Mapping[str, np.ndarray], source: str, idle_speed: float
                       ) -> tuple[np.ndarray, list[str], bool]:
    """Rows usable for identification, warnings, and whether the charge air is used; or a
    ModelError saying why the data cannot identify the model."""
    missing = [ch for ch in PAPER_SENSORS if ch not in data]
    if missing:
        raise ModelError(f"{source}: missing column(s) {', '.join(missing)}; identification needs "
                         f"every channel ({', '.join(PAPER_SENSORS)})")
    for ch in PAPER_SENSORS:
        if not np.any(np.isfinite(data[ch])):
            raise ModelError(f"{source}: column {ch}: no numeric value in any row; "
                             "identification needs measured values")
    warnings = []
    with_ca = all(ch in data for ch in CHARGE_AIR)
    if any(ch in data for ch in CHARGE_AIR) and not with_ca:
        warnings.append("only one of charge_air_pressure and charge_air_temp is logged: the "
                        "model is identified without them")
    need = PAPER_SENSORS + (CHARGE_AIR if with_ca else ())
    ok = np.ones(len(data["engine_speed"]), dtype=bool)
    for ch in need:
        ok &= np.isfinite(data[ch])
    if with_ca and ok.sum() < 0.5 * np.all([np.isfinite(data[c]) for c in PAPER_SENSORS],
                                           axis=0).sum():
        warnings.append("the charge-air channels are missing on most rows: the model is "
                        "identified without them")
        with_ca = False
        ok = np.all([np.isfinite(data[c]) for c in PAPER_SENSORS], axis=0)
    running = data["engine_speed"] >= 0.9 * idle_speed
    if np.any(ok & ~running):
        warnings.append(f"{int(np.sum(ok & ~running))} rows below idle speed ignored")
    ok &= running
    n = int(ok.sum())
    if n < MIN_ROWS:
        raise ModelError(f"{source}: only {n} complete rows with the engine running; "
                         f"identification needs at least {MIN_ROWS}")
    pts = {(round(float(s) / 25.0), round(float(x) / 2.0))
           for s, x in zip(data["engine_speed"][ok], data["rack_position"][ok])}
    spd = np.ptp(data["engine_speed"][ok])
    rk = np.ptp(data["rack_position"][ok])
    if len(pts) < MIN_POINTS or spd < 100.0 or rk < 5.0:
        raise ModelError(f"{source}: the data cover {len(pts)} operating point(s) "
                         f"(speed range {spd:.0f} rpm, rack range {rk:.1f} %); identification "
                         f"needs at least {MIN_POINTS} points spanning >= 100 rpm and >= 5 % rack")
    return ok, warnings, with_ca


def operating_range(speed: np.ndarray, rack: np.ndarray, idle_speed: float, n_bins: int = 8,
                    charge_air: Mapping[str, np.ndarray] | None = None) -> OperatingRange:
    """The range of the data, with its rack envelope over speed bins (edge units).

    Each bin's rack band is that of the rows in it and in its two neighbours: between points
    seen at neighbouring speeds the model interpolates, and the envelope says so.
    """
    edges = np.linspace(speed.min(), speed.max(), n_bins + 1)
    width = edges[1] - edges[0]
    centres, lo, hi = [], [], []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (speed >= a - width) & (speed <= b + width)
        if sel.sum() >= 3:
            centres.append(float(0.5 * (a + b)))
            lo.append(float(rack[sel].min()))
            hi.append(float(rack[sel].max()))
    if len(centres) >= 2:
        centres[0], centres[-1] = float(speed.min()), float(speed.max())
    else:
        centres, lo, hi = [], [], []
    ca = {ch: (float(np.min(v)), float(np.max(v))) for ch, v in (charge_air or {}).items()}
    return OperatingRange(engine_speed=(float(speed.min()), float(speed.max())),
                          rack_position=(float(rack.min()), float(rack.max())),
                          idle_speed=idle_speed, envelope_speed=tuple(centres),
                          envelope_rack_min=tuple(lo), envelope_rack_max=tuple(hi),
                          charge_air=ca)


def held_out_mask(n: int) -> np.ndarray:
    """Every 4th of 20 contiguous chunks of the rows is held out (25 %)."""
    chunk = np.minimum((np.arange(n) * HELD_OUT_CHUNKS) // max(n, 1), HELD_OUT_CHUNKS - 1)
    return chunk % 4 == 3


def _fit_pipe(prior: Pipe, w: np.ndarray, x: np.ndarray, target: np.ndarray, rho: float,
              mu: float, with_ref: float | None) -> tuple[Pipe, float | None]:
    """Least squares over (log L, log D, r2, r3[, P_ref]) of one fictive pipe."""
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
    for dscale, lscale in ((1.0, 1.0), (2.0, 2.0**4.5), (0.6, 0.6**4.75)):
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


class _Lag:
    """The thermocouple lag over the rows of the data, restarting at gaps (each stretch starts
    from its first value, as if steady): applied to columns, it is linear, so a linear fit of
    lagged columns is a fit through the lag."""

    def __init__(self, t: np.ndarray | None, n: int, tau: float):
        self.tau = tau
        if t is None or n < 2:
            self.period, self.starts = 1.0, np.array([0])
        else:
            self.period = float(np.median(np.diff(t)))
            self.starts = np.flatnonzero(np.r_[True, np.diff(t) > 5.0 * self.period])
        self.n = n
        self._timed = t is not None
        self.active = t is not None and tau > 0

    def __call__(self, X: np.ndarray, tau: float | None = None) -> np.ndarray:
        tau = self.tau if tau is None else tau
        if not self._timed or tau <= 0:
            return np.asarray(X, dtype=float)
        X = np.asarray(X, dtype=float)
        flat = X.reshape(self.n, -1)
        out = np.empty_like(flat)
        a_ = 1.0 - np.exp(-self.period / tau)
        from ..filters import recursion
        for a, b in zip(self.starts, np.r_[self.starts[1:], self.n]):
            out[a] = flat[a]
            if b - a > 1:
                out[a + 1:b] = recursion(flat[a], flat[a + 1:b], a_)
        return out.reshape(X.shape)


def _combustion_fit(prior: Constants, w: np.ndarray, x: np.ndarray, Po: np.ndarray,
                    T: np.ndarray, weights: Mapping[str, float], theta: np.ndarray,
                    bsfc_ref: float, w_ref: float, p_a: np.ndarray | None,
                    T_a: np.ndarray | None, fit: np.ndarray, lag: _Lag, taus: np.ndarray
                    ) -> tuple[float, Constants] | None:
    """Inner linear least squares for a given nonlinear shape theta = (t1, t3, s1, s2).

    Arrays cover every row in time order; ``fit`` selects the rows fitted. Temperatures are
    fitted through the thermocouple lag (the lagged basis of the reduced eq. 10).
    """
    t1, t3, s1, s2 = theta
    q = t1 + x + t3 * x**2
    if np.any(q <= 0):
        return None
    Pf = Po[fit]
    top = fit & (Po >= np.quantile(Pf, 0.9))
    # fuel scale: BSFC of the highest-power tenth = bsfc_ref (kg/J)
    k = bsfc_ref * np.mean(Po[top]) / np.mean(w[top] * q[top])
    b_c = (k * t1, k, k * t3)
    eta_ref = prior.a_c[0] + prior.a_c[1] * w_ref + prior.a_c[2] * w_ref**2
    # eta_v = eta_ref (1 + s1 u + s2 u^2), u = (w - w_ref)/w_ref  ->  a1 + a2 w + a3 w^2
    a3 = eta_ref * s2 / w_ref**2
    a2 = eta_ref * (s1 / w_ref - 2 * s2 / w_ref)
    a1 = eta_ref * (1 - s1 + s2)
    c = replace(prior, b_c=b_c, a_c=(a1, a2, a3))
    m_f = fuel_flow(c, w, x)
    m_ei = air_flow(c, w, p_a, T_a)
    if np.any(m_ei <= 0):
        return None
    lam = m_ei / m_f
    scale = m_ei * c.LHV / c.eta_m
    cols = np.stack([np.ones_like(lam), lam, lam**2, lam * w, lam**2 * w, lam * w**2,
                     lam**2 * w**2], axis=1)[fit] * scale[fit, None]
    cs = np.abs(cols).max(axis=0)
    d, *_ = np.linalg.lstsq(cols / cs, Pf, rcond=None)
    d = d / cs
    sse = {"engine_power": float(np.sum((cols @ d - Pf) ** 2))}
    B0 = np.column_stack([temperature_basis(lam, w), np.full(w.shape, c.T_a) if T_a is None
                          else T_a])
    lagged = {tau: lag(B0, tau)[fit] for tau in np.unique(taus)}
    red = []
    for j, ch in enumerate(TEMPERATURES):
        BT = lagged[taus[j]]
        B, Ta = BT[:, :4], BT[:, 4]
        coef, *_ = np.linalg.lstsq(B, T[fit, j] - Ta, rcond=None)
        red.append(coef)
        sse[ch] = float(np.sum((B @ coef + Ta - T[fit, j]) ** 2))
    cost = sum(sse[ch] / weights[ch] for ch in sse)
    a_T = tuple(tuple(r) for r in paper_from_reduced(np.array(red)))
    return cost, replace(c, d_c=tuple(d), a_T=a_T)


def identify(data: Mapping[str, np.ndarray], *, prior: ModelFile, source: str, sha256: str,
             name: str = "identified", correct: bool = True) -> IdentifyResult:
    """Fit the model, its correction and its uncertainty to healthy data (edge units).

    With a ``time`` column every row is used: temperatures are fitted through the
    thermocouple lag (its time constant fitted too, when the data have changes of speed or
    rack to show it); only the rows of fast transients (speed or rack changing faster than
    3 rpm/s or 0.3 %/s on a 10 s mean, and 5 s after) are left out. ``correct=False`` leaves
    the grey-box correction out (the uncertainty then measures the physical model's error).
    """
    ok, warnings, with_ca = check_identifiable(data, source, prior.operating_range.idle_speed)
    chans = PAPER_SENSORS + (CHARGE_AIR if with_ca else ())
    d = {ch: np.asarray(data[ch], dtype=float)[ok] for ch in chans}
    n = len(d["engine_speed"])
    hold = held_out_mask(n)
    t = np.asarray(data["time"], dtype=float)[ok] if "time" in data else None
    if t is not None and not (n > 2 and np.all(np.diff(t) > 0)):
        warnings.append(f"{source}: time does not increase; the rows are fitted as independent "
                        "samples (no thermocouple lag)")
        t = None
    tau0 = prior.sensors.temperature_tau_s
    if t is not None:
        fast_rows = transient_rows(t, d["engine_speed"], d["rack_position"], speed_rate=3.0,
                                   rack_rate=0.3, hold_off_s=5.0)
    else:
        fast_rows = np.zeros(n, dtype=bool)
    usable = ~fast_rows
    if usable.sum() < MIN_ROWS:
        raise ModelError(f"{source}: only {int(usable.sum())} rows outside fast transients; "
                         f"identification needs at least {MIN_ROWS}")
    fit = usable & ~hold
    w = to_si("engine_speed", d["engine_speed"])
    x = to_si("rack_position", d["rack_position"])
    Po = to_si("engine_power", d["engine_power"])
    T = np.stack([to_si(ch, d[ch]) for ch in TEMPERATURES], axis=1)
    P_efc = to_si("fuel_filter_inlet_pressure", d["fuel_filter_inlet_pressure"])
    P_epi = to_si("pump_inlet_pressure", d["pump_inlet_pressure"])
    pa = (d["charge_air_pressure"] + P_AMBIENT_BAR) * 1e5 if with_ca else None
    Ta = to_si("charge_air_temp", d["charge_air_temp"]) if with_ca else None
    c0 = prior.constants
    if with_ca:
        assert pa is not None and Ta is not None
        c0 = replace(c0, p_a=float(np.mean(pa)), T_a=float(np.mean(Ta)))

    # hydraulics, eq. (11)-(14): the filter from P_efc - P_epi, the feed line from P_epi
    filt, _ = _fit_pipe(c0.filter, w[fit], x[fit], (P_efc - P_epi)[fit], c0.rho_c, c0.mu_c, None)
    feed, P_ref = _fit_pipe(c0.feed, w[fit], x[fit], P_epi[fit], c0.rho_c, c0.mu_c, c0.P_ref)
    assert P_ref is not None

    # combustion, eq. (3)-(10): Nelder-Mead over the shapes, least squares inside
    prior_model = EngineModel(prior)
    rated = prior.rated
    w_ref = to_si("engine_speed", rated.engine_speed)
    x_ref = to_si("rack_position", float(propeller_rack(prior_model, [rated.engine_speed])[0]))
    ref_out = evaluate(prior.constants, np.array([w_ref]), np.array([x_ref]))
    bsfc_ref = float(ref_out.m_f[0] / ref_out.Po_eng[0])
    eta_ref = c0.a_c[0] + c0.a_c[1] * w_ref + c0.a_c[2] * w_ref**2
    theta = np.array([c0.b_c[0] / c0.b_c[1], c0.b_c[2] / c0.b_c[1],
                      (c0.a_c[1] * w_ref + 2 * c0.a_c[2] * w_ref**2) / eta_ref,
                      c0.a_c[2] * w_ref**2 / eta_ref])
    lag = _Lag(t, n, tau0)
    taus = np.array([prior.sensors.tau_of(ch) for ch in TEMPERATURES])

    def shapes(theta0: np.ndarray, taus: np.ndarray) -> tuple[np.ndarray, Constants]:
        weights = {ch: max(float(np.var(Po[fit] if ch == "engine_power"
                                        else T[fit, TEMPERATURES.index(ch)])), 1e-12)
                   for ch in ("engine_power",) + TEMPERATURES}
        best: Constants | None = None
        for _pass in range(2):
            def obj(th: np.ndarray, weights: dict[str, float] = weights) -> float:
                r = _combustion_fit(c0, w, x, Po, T, weights, th, bsfc_ref, w_ref, pa, Ta,
                                    fit, lag, taus)
                return 1e30 if r is None or not np.isfinite(r[0]) else r[0]
            sol = minimize(obj, theta0, method="Nelder-Mead",
                           options={"maxiter": 600, "xatol": 1e-5, "fatol": 1e-9})
            theta0 = sol.x
            r = _combustion_fit(c0, w, x, Po, T, weights, sol.x, bsfc_ref, w_ref, pa, Ta, fit,
                                lag, taus)
            if r is None or not np.isfinite(r[0]):
                raise ModelError(f"{source}: the combustion fit did not converge (the data may "
                                 "not be from a running, healthy engine)")
            best = r[1]
            # second pass: weight each channel by its residual variance
            out = evaluate(best, w, x, p_a=pa, T_a=Ta)
            weights = {"engine_power": max(float(np.var((out.Po_eng - Po)[fit])), 1e-12)}
            for j, ch in enumerate(TEMPERATURES):
                Tl = lag(out.T[:, j], taus[j])
                weights[ch] = max(float(np.var((Tl - T[:, j])[fit])), 1e-12)
        assert best is not None
        return theta0, best

    theta, best = shapes(theta, taus)
    # thermocouple time constants: for each probe, the one that makes its lagged estimate
    # follow best (probes differ); the combustion shapes refitted with them
    sensors = prior.sensors
    tau_note = f"thermocouple time constant {tau0:g} s kept from the prior"
    if t is not None:
        fitted = _fit_tau(best, w, x, pa, Ta, T, fit, lag)
        if fitted is None:
            tau_note += " (the data do not show it: no changes of speed or rack)"
        else:
            taus = np.array([fitted.get(ch, taus[j]) for j, ch in enumerate(TEMPERATURES)])
            theta, best = shapes(theta, taus)
            sensors = replace(sensors, temperature_tau_s=float(round(np.mean(taus), 2)),
                              thermocouple_tau_s={ch: float(taus[j])
                                                  for j, ch in enumerate(TEMPERATURES)})
            tau_note = (f"thermocouple time constants {np.min(taus):.1f}-{np.max(taus):.1f} s "
                        f"fitted per probe on {int(fit.sum())} rows")
    constants = replace(best, filter=filt, feed=feed, P_ref=P_ref)

    # charge air: what to fall back on when a later sample does not log it
    inputs = INPUTS + (CHARGE_AIR if with_ca else ())
    fallback = None
    if with_ca:
        fallback = ChargeAirFallback(_boost_map(d["engine_speed"][usable],
                                                d["rack_position"][usable],
                                                d["charge_air_pressure"][usable]),
                                     float(np.mean(d["charge_air_temp"])))
    ca = {ch: d[ch] for ch in CHARGE_AIR} if with_ca else None
    rng = operating_range(d["engine_speed"], d["rack_position"], prior.operating_range.idle_speed,
                          charge_air=ca)

    physical = ModelFile(
        name=name, constants=constants, noise=prior.noise, correlation_channels=ESTIMATED,
        correlation=prior.correlation, sensors=sensors, operating_range=rng, provenance={},
        rated=prior.rated, inputs=inputs, charge_air=fallback)
    phys = EngineModel(physical).predict(d).values        # no correction yet: physical
    lagged_est = dict(phys)
    tau_of = {ch: float(taus[j]) for j, ch in enumerate(TEMPERATURES)}
    for ch in TEMPERATURES:
        lagged_est[ch] = lag(phys[ch], tau_of[ch])
    ref = {**{ch: d[ch] for ch in ESTIMATED}, "fuel_filter_dp":
           d["fuel_filter_inlet_pressure"] - d["pump_inlet_pressure"]}
    res_snap = {ch: ref[ch] - phys[ch] for ch in RESIDUAL_CHANNELS}        # one sample
    res_mon = {ch: ref[ch] - lagged_est[ch] for ch in RESIDUAL_CHANNELS}   # through the lag

    # the grey-box correction, cross-validated over operating regions
    features = {"engine_speed": d["engine_speed"], "rack_position": d["rack_position"],
                **(ca or {})}
    groups = (operating_groups({k: v[usable] for k, v in features.items()}) if t is not None
              else region_groups({k: v[usable] for k, v in features.items()}))
    n_regions = int(np.unique(groups).size)
    if correct:
        correction, cv = fit_correction(features, {ch: res_mon[ch] for ch in ESTIMATED},
                                        rows=usable, groups=groups,
                                        lag=lambda X, ch: lag(X, tau_of[ch]),
                                        lagged=frozenset(TEMPERATURES))
        # a channel the correction does not improve on held-out regions keeps none
        rms_before = {ch: float(np.sqrt(np.mean(res_mon[ch][usable] ** 2))) for ch in ESTIMATED}
        rms_after = dict(rms_before)
        degree = {ch: -1 for ch in ESTIMATED}
        for ch, c in correction.channels.items():
            rms_before[ch], rms_after[ch], degree[ch] = c.rms_before, c.rms_after, c.poly.degree
    else:
        correction = None
        cv = {ch: res_mon[ch][usable] - np.mean(res_mon[ch][usable]) for ch in ESTIMATED}
        rms_before = {ch: float(np.sqrt(np.mean(res_mon[ch][usable] ** 2))) for ch in ESTIMATED}
        rms_after = rms_before
        degree = {ch: -1 for ch in ESTIMATED}

    # uncertainty: the monitor's memories see the residual through the lag; a snapshot sees
    # one sample, the noise of the speed and rack sensors unsmoothed by it. That noise's part of
    # the estimate is what the estimate at the measured inputs adds to the one at inputs
    # smoothed over 5 samples (a running median keeps steps of load)
    period = lag.period
    feats_u = {k: v[usable] for k, v in features.items()}
    delta = fold_distance(feats_u, groups) if correct else None
    u = measure(cv, groups=groups, time=t[usable] if t is not None else None, period_s=period,
                common=TEMPERATURES, delta=delta)
    cv_snap = dict(cv)
    if t is not None:
        import pandas as pd
        smooth = {k: pd.Series(v).rolling(5, center=True, min_periods=1).median().to_numpy()
                  for k, v in d.items() if k in INPUTS + CHARGE_AIR}
        phys_s = EngineModel(physical).predict({**d, **smooth}).values
        for ch in TEMPERATURES:
            noise_part = phys[ch] - phys_s[ch]
            cv_snap[ch] = cv[ch] - (noise_part - lag(noise_part, tau_of[ch]))[usable]
    snap = measure(cv_snap, groups=groups, time=t[usable] if t is not None else None,
                   period_s=period, common=TEMPERATURES, delta=delta)
    sd, _total = total_correlation(snap, ESTIMATED)
    corr = snap.corr_fast            # the common mode is the fast part's (the input noise)
    noise = {ch: NoiseStats(std=float(max(sd[ESTIMATED.index(ch)], 1e-9)),
                            bias=0.0 if correct else float(np.mean(res_snap[ch][usable])))
             for ch in ESTIMATED}
    dp = cv_snap["fuel_filter_inlet_pressure"] - cv_snap["pump_inlet_pressure"]
    noise["fuel_filter_dp"] = NoiseStats(std=float(max(np.sqrt(np.mean(dp ** 2)), 1e-9)),
                                         bias=0.0)
    chan_u = {ch: replace(u.channels[ch], slow=max(u.channels[ch].slow, snap.channels[ch].slow),
                          growth=max(u.channels[ch].growth, snap.channels[ch].growth))
              for ch in ESTIMATED}
    uncertainty = Uncertainty(u.period_s, chan_u, u.order, u.corr_fast, u.corr_slow)

    fits = []
    for ch in RESIDUAL_CHANNELS:
        r = res_mon[ch]
        hold_u = hold & usable
        fits.append(ChannelFit(
            ch, float(np.sqrt(np.mean(r[fit] ** 2))), _r2(ref[ch][fit], r[fit]),
            float(np.sqrt(np.mean(r[hold_u] ** 2))) if hold_u.any() else float("nan"),
            _r2(ref[ch][hold_u], r[hold_u]) if hold_u.any() else float("nan"),
            float(np.mean(r[hold_u])) if hold_u.any() else float("nan"),
            rms_before.get(ch, float(np.sqrt(np.mean(r[usable] ** 2)))),
            rms_after.get(ch, float("nan")), degree.get(ch, -1),
            uncertainty.channels[ch].fast if ch in uncertainty.channels else float("nan"),
            uncertainty.channels[ch].slow if ch in uncertainty.channels else float("nan")))
    sources = {k: f"identified from {source}" for k in ("b_c", "a_c", "d_c", "a_T", "filter",
                                                         "feed", "P_ref")}
    sources = {**prior.sources, **sources,
               "b_c": f"shape identified from {source}; scale anchored to BSFC "
                      f"{bsfc_ref * 3.6e9:.1f} g/kWh at the highest-power tenth of the rows",
               "a_c": f"shape identified from {source}; scale held at the prior's eta_v at "
                      f"{rated.engine_speed:g} rpm"}
    if with_ca:
        sources["p_a"] = f"mean charge-air pressure of {source} (measured per row when logged)"
        sources["T_a"] = f"mean charge-air temperature of {source} (measured per row when logged)"
    mf = ModelFile(
        name=name, constants=constants, noise=noise, correlation_channels=ESTIMATED,
        correlation=corr, sensors=sensors, operating_range=rng,
        provenance={"method": "least squares (eq. 8, reduced eq. 10 through the thermocouple "
                              "lag), Nelder-Mead (eq. 3, 5 shapes), scipy least_squares "
                              "(eq. 11-13); grey-box correction by ridge polynomials "
                              "cross-validated over operating regions (scikit-learn "
                              "GroupKFold); uncertainty from held-out residuals",
                    "data": source, "data_sha256": sha256, "rows_used": n,
                    "rows_fit": int(fit.sum()), "rows_held_out": int((hold & usable).sum()),
                    "regions": n_regions, "inputs": list(inputs),
                    "temperature_tau": tau_note,
                    "prior": prior.name, "date": _dt.datetime.now(_dt.UTC)
                    .replace(microsecond=0).isoformat()},
        sources=sources, rated=prior.rated, inputs=inputs, charge_air=fallback,
        correction=correction, uncertainty=uncertainty, support=support_of(feats_u))
    return IdentifyResult(mf, tuple(fits), n, int(fit.sum()), int((hold & usable).sum()),
                          n_regions, tuple(warnings))


def _boost_map(speed: np.ndarray, rack: np.ndarray, pressure: np.ndarray) -> Polynomial:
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
