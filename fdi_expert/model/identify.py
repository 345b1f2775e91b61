"""Identification of the model constants from healthy bench data, as the paper does it.

Least squares where the model is linear in its constants (the seven d_c of eq. 8 for a given
air/fuel ratio; the reduced eq. 10 of each temperature channel), a nonlinear optimiser for the
rest: Nelder–Mead over the shapes of the fuel map (eq. 3) and of the volumetric efficiency
(eq. 5), scipy's least squares for the two fictive pipes (eq. 11-13).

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
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares, minimize

from ..channels import ESTIMATED, MEASURED, RESIDUAL_CHANNELS, TEMPERATURES, to_si
from ..errors import ModelError
from ..filters import transient_rows
from .engine import EngineModel
from .equations import (Constants, Pipe, air_flow, evaluate, fuel_flow, paper_from_reduced,
                        pipe_flow, pipe_pressure_drop, temperature_basis)
from .modelfile import ModelFile, NoiseStats, OperatingRange
from .simulate import propeller_rack

MIN_ROWS = 50
MIN_POINTS = 5
HELD_OUT_CHUNKS = 20   # contiguous chunks; every 4th is held out


@dataclass(frozen=True, slots=True)
class ChannelFit:
    channel: str
    rms_fit: float
    r2_fit: float
    rms_held_out: float
    r2_held_out: float
    bias_held_out: float


@dataclass(frozen=True, slots=True)
class IdentifyResult:
    model: ModelFile
    fits: tuple[ChannelFit, ...]
    n_rows: int
    n_fit: int
    n_held_out: int
    warnings: tuple[str, ...]

    def format(self) -> str:
        lines = [f"identified on {self.n_fit} rows, checked on {self.n_held_out} held-out rows",
                 f"{'channel':30} {'RMS fit':>10} {'R2 fit':>8} {'RMS held-out':>13} "
                 f"{'R2 held-out':>12} {'noise std':>10}"]
        for f in self.fits:
            lines.append(f"{f.channel:30} {f.rms_fit:10.4g} {f.r2_fit:8.4f} "
                         f"{f.rms_held_out:13.4g} {f.r2_held_out:12.4f} "
                         f"{self.model.noise[f.channel].std:10.4g}")
        lines.append(self.model.provenance.get("temperature_tau", ""))
        return "\n".join(lines)


def _r2(y, r):
    ss = np.sum((y - y.mean()) ** 2)
    return float(1.0 - np.sum(r**2) / ss) if ss > 0 else float("nan")


def check_identifiable(data: dict[str, np.ndarray], source: str, idle_speed: float):
    """Rows usable for identification, or a ModelError saying why the data cannot identify."""
    missing = [ch for ch in MEASURED if ch not in data]
    if missing:
        raise ModelError(f"{source}: missing column(s) {', '.join(missing)}; identification needs "
                         f"every channel ({', '.join(MEASURED)})")
    for ch in MEASURED:
        if not np.any(np.isfinite(data[ch])):
            raise ModelError(f"{source}: column {ch}: no numeric value in any row; "
                             "identification needs measured values")
    ok = np.ones(len(data["engine_speed"]), dtype=bool)
    for ch in MEASURED:
        ok &= np.isfinite(data[ch])
    running = data["engine_speed"] >= 0.9 * idle_speed
    warnings = []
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
    return ok, warnings


def operating_range(speed, rack, idle_speed: float, n_bins: int = 8) -> OperatingRange:
    """The range of the data, with its rack envelope over speed bins (edge units)."""
    edges = np.linspace(speed.min(), speed.max(), n_bins + 1)
    centres, lo, hi = [], [], []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (speed >= a) & (speed <= b)
        if sel.sum() >= 3:
            centres.append(float(0.5 * (a + b)))
            lo.append(float(rack[sel].min()))
            hi.append(float(rack[sel].max()))
    if len(centres) >= 2:
        centres[0], centres[-1] = float(speed.min()), float(speed.max())
    else:
        centres, lo, hi = [], [], []
    return OperatingRange(engine_speed=(float(speed.min()), float(speed.max())),
                          rack_position=(float(rack.min()), float(rack.max())),
                          idle_speed=idle_speed, envelope_speed=tuple(centres),
                          envelope_rack_min=tuple(lo), envelope_rack_max=tuple(hi))


def held_out_mask(n: int) -> np.ndarray:
    """Every 4th of 20 contiguous chunks of the rows is held out (25 %)."""
    chunk = np.minimum((np.arange(n) * HELD_OUT_CHUNKS) // max(n, 1), HELD_OUT_CHUNKS - 1)
    return chunk % 4 == 3


def _fit_pipe(prior: Pipe, w, x, target, rho, mu, with_ref: float | None):
    """Least squares over (log L, log D, r2, r3[, P_ref]) of one fictive pipe."""
    b1 = prior.b[0]
    scale = max(np.std(target), 1e2)

    def make(p):
        return Pipe(length=float(np.exp(p[0])), diameter=float(np.exp(p[1])),
                    b=(b1, b1 * p[2], b1 * p[3]))

    def resid(p):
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
    return make(best.x), (float(best.x[4]) if with_ref is not None else None)


def _combustion_fit(prior: Constants, w, x, Po, T, weights, theta, bsfc_ref, w_ref):
    """Inner linear least squares for a given nonlinear shape theta = (t1, t3, s1, s2)."""
    t1, t3, s1, s2 = theta
    q = t1 + x + t3 * x**2
    if np.any(q <= 0):
        return None
    top = Po >= np.quantile(Po, 0.9)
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
    m_ei = air_flow(c, w)
    if np.any(m_ei <= 0):
        return None
    lam = m_ei / m_f
    scale = m_ei * c.LHV / c.eta_m
    cols = np.stack([np.ones_like(lam), lam, lam**2, lam * w, lam**2 * w, lam * w**2,
                     lam**2 * w**2], axis=1) * scale[:, None]
    cs = np.abs(cols).max(axis=0)
    d, *_ = np.linalg.lstsq(cols / cs, Po, rcond=None)
    d = d / cs
    sse = {"engine_power": float(np.sum((cols @ d - Po) ** 2))}
    B = temperature_basis(lam, w)
    red = []
    for j, ch in enumerate(TEMPERATURES):
        coef, *_ = np.linalg.lstsq(B, T[:, j] - c.T_a, rcond=None)
        red.append(coef)
        sse[ch] = float(np.sum((B @ coef + c.T_a - T[:, j]) ** 2))
    cost = sum(sse[ch] / weights[ch] for ch in sse)
    a_T = tuple(tuple(r) for r in paper_from_reduced(np.array(red)))
    return cost, replace(c, d_c=tuple(d), a_T=a_T)


def identify(data: dict[str, np.ndarray], *, prior: ModelFile, source: str, sha256: str,
             name: str = "identified") -> IdentifyResult:
    """Fit the model constants and the residual noise to healthy data (edge units).

    With a ``time`` column the rows within four thermocouple time constants of a change of
    speed or rack are left out of the steady-state fit and used to fit the time constant. When
    the fitted constant is longer than the prior's, the fit is run again with it, so that the
    left-out window matches the engine's thermocouples.
    """
    res = _identify(data, prior=prior, source=source, sha256=sha256, name=name)
    tau0, tau = prior.sensors.temperature_tau_s, res.model.sensors.temperature_tau_s
    if tau > 1.2 * tau0:
        again = replace(prior, sensors=replace(prior.sensors, temperature_tau_s=tau))
        res = _identify(data, prior=again, source=source, sha256=sha256, name=name)
    return res


def _identify(data: dict[str, np.ndarray], *, prior: ModelFile, source: str, sha256: str,
              name: str) -> IdentifyResult:
    ok, warnings = check_identifiable(data, source, prior.operating_range.idle_speed)
    warnings = list(warnings)
    d = {ch: np.asarray(data[ch], dtype=float)[ok] for ch in MEASURED}
    n = len(d["engine_speed"])
    hold = held_out_mask(n)
    t = np.asarray(data["time"], dtype=float)[ok] if "time" in data else None
    # rows within 4 time constants of a change of speed or rack: the thermocouples are still
    # settling there (first-order lag), so the steady-state equations are fitted on the others
    tau0 = prior.sensors.temperature_tau_s
    if t is not None and n > 2 and np.all(np.diff(t) > 0):
        settling = transient_rows(t, d["engine_speed"], d["rack_position"], speed_rate=3.0,
                                  rack_rate=0.3, hold_off_s=4.0 * max(tau0, 1.0))
        if (~settling).sum() < max(0.2 * n, 100):   # too few steady rows: use everything
            warnings.append(f"{source}: fewer than 20 % of the rows are steady (4 thermocouple "
                            "time constants after a change of speed or rack); the fit uses all "
                            "rows and temperatures keep some lag")
            settling[:] = False
    else:
        settling = np.zeros(n, dtype=bool)
    fit = ~hold & ~settling
    w_all = to_si("engine_speed", d["engine_speed"])
    x_all = to_si("rack_position", d["rack_position"])
    Po_all = to_si("engine_power", d["engine_power"])
    T_all = np.stack([to_si(ch, d[ch]) for ch in TEMPERATURES], axis=1)
    P_efc = to_si("fuel_filter_inlet_pressure", d["fuel_filter_inlet_pressure"])
    P_epi = to_si("pump_inlet_pressure", d["pump_inlet_pressure"])
    c0 = prior.constants
    w, x = w_all[fit], x_all[fit]

    # hydraulics, eq. (11)-(14): the filter from P_efc - P_epi, the feed line from P_epi
    filt, _ = _fit_pipe(c0.filter, w, x, (P_efc - P_epi)[fit], c0.rho_c, c0.mu_c, None)
    feed, P_ref = _fit_pipe(c0.feed, w, x, P_epi[fit], c0.rho_c, c0.mu_c, c0.P_ref)

    # combustion, eq. (3)-(10): Nelder-Mead over the shapes, least squares inside
    prior_model = EngineModel(prior)
    w_ref = to_si("engine_speed", 1800.0)
    x_ref = to_si("rack_position", float(propeller_rack(prior_model, [1800.0])[0]))
    ref_out = evaluate(c0, np.array([w_ref]), np.array([x_ref]))
    bsfc_ref = float(ref_out.m_f[0] / ref_out.Po_eng[0])
    eta_ref = c0.a_c[0] + c0.a_c[1] * w_ref + c0.a_c[2] * w_ref**2
    theta0 = np.array([c0.b_c[0] / c0.b_c[1], c0.b_c[2] / c0.b_c[1],
                       (c0.a_c[1] * w_ref + 2 * c0.a_c[2] * w_ref**2) / eta_ref,
                       c0.a_c[2] * w_ref**2 / eta_ref])
    weights = {ch: max(np.var(Po_all if ch == "engine_power" else T_all[:, TEMPERATURES.index(ch)]),
                       1e-12) for ch in ("engine_power",) + TEMPERATURES}
    Po, T = Po_all[fit], T_all[fit]
    best = None
    for _pass in range(2):
        def obj(th):
            r = _combustion_fit(c0, w, x, Po, T, weights, th, bsfc_ref, w_ref)
            return 1e30 if r is None or not np.isfinite(r[0]) else r[0]
        sol = minimize(obj, theta0, method="Nelder-Mead",
                       options={"maxiter": 600, "xatol": 1e-5, "fatol": 1e-9})
        theta0 = sol.x
        r = _combustion_fit(c0, w, x, Po, T, weights, sol.x, bsfc_ref, w_ref)
        if r is None or not np.isfinite(r[0]):
            raise ModelError(f"{source}: the combustion fit did not converge (the data may not "
                             "be from a running, healthy engine)")
        cost, cc = r
        best = cc
        # second pass: weight each channel by its residual variance
        out = evaluate(cc, w, x)
        weights = {"engine_power": max(np.var(out.Po_eng - Po), 1e-12)}
        for j, ch in enumerate(TEMPERATURES):
            weights[ch] = max(np.var(out.T[:, j] - T[:, j]), 1e-12)
    constants = replace(best, filter=filt, feed=feed, P_ref=P_ref)

    # thermocouple time constant, from the settling rows (kept at the prior's without them)
    sensors = prior.sensors
    tau_note = f"thermocouple time constant {tau0:g} s kept from the prior (no transients)"
    if settling.any() and t is not None:
        tau = _fit_tau(constants, d, t, settling, tau0)
        if tau is not None:
            sensors = replace(sensors, temperature_tau_s=tau)
            tau_note = f"thermocouple time constant {tau:.1f} s fitted on {int(settling.sum())} settling rows"

    # residual statistics (steady rows; a snapshot is diagnosed at steady state)
    tmp = replace(prior, constants=constants, sensors=sensors)
    model = EngineModel(tmp)
    res = model.residuals(d)
    ref = {**{ch: d[ch] for ch in ESTIMATED}, "fuel_filter_dp":
           d["fuel_filter_inlet_pressure"] - d["pump_inlet_pressure"]}
    fits = []
    noise = {}
    hold = hold & ~settling                   # held-out figures on steady rows, like the fit
    for ch in RESIDUAL_CHANNELS:
        r = res[ch]
        noise[ch] = NoiseStats(std=float(max(np.std(r[fit]), 1e-9)), bias=float(np.mean(r[fit])))
        fits.append(ChannelFit(ch, float(np.sqrt(np.mean(r[fit] ** 2))), _r2(ref[ch][fit], r[fit]),
                               float(np.sqrt(np.mean(r[hold] ** 2))) if hold.any() else float("nan"),
                               _r2(ref[ch][hold], r[hold]) if hold.any() else float("nan"),
                               float(np.mean(r[hold])) if hold.any() else float("nan")))
    R = np.corrcoef(np.stack([res[ch][fit] for ch in ESTIMATED]))
    rng = operating_range(d["engine_speed"], d["rack_position"], prior.operating_range.idle_speed)
    sources = {k: f"identified from {source}" for k in ("b_c", "a_c", "d_c", "a_T", "filter",
                                                         "feed", "P_ref")}
    sources = {**prior.sources, **sources,
               "b_c": f"shape identified from {source}; scale anchored to BSFC "
                      f"{bsfc_ref * 3.6e9:.1f} g/kWh at the highest-power tenth of the rows",
               "a_c": f"shape identified from {source}; scale held at the prior's eta_v at 1800 rpm"}
    mf = ModelFile(
        name=name, constants=constants, noise=noise, correlation_channels=ESTIMATED,
        correlation=R, sensors=sensors, operating_range=rng,
        provenance={"method": "least squares (eq. 8, reduced eq. 10), Nelder-Mead (eq. 3, 5 "
                              "shapes), scipy least_squares (eq. 11-13)",
                    "data": source, "data_sha256": sha256, "rows_used": n,
                    "rows_fit": int(fit.sum()), "rows_held_out": int(hold.sum()),
                    "temperature_tau": tau_note,
                    "prior": prior.name, "date": _dt.datetime.now(_dt.timezone.utc)
                    .replace(microsecond=0).isoformat()},
        sources=sources)
    return IdentifyResult(mf, tuple(fits), n, int(fit.sum()), int(hold.sum()), tuple(warnings))


def _fit_tau(c, d: dict[str, np.ndarray], t: np.ndarray, settling: np.ndarray,
             tau0: float) -> float | None:
    """Time constant (s) that makes the lagged estimates follow the measured temperatures best
    on the settling rows. Inputs are smoothed over 5 samples first, so that rack noise (which
    a lag also smooths) does not pull the estimate up. None if the fit is not conclusive."""
    from scipy.optimize import minimize_scalar

    from ..filters import moving_average
    from .simulate import first_order_lag
    dt = float(np.median(np.diff(t)))
    w = to_si("engine_speed", moving_average(d["engine_speed"], 5, center=True))
    x = to_si("rack_position", moving_average(d["rack_position"], 5, center=True))
    T_est = evaluate(c, w, x).T                                    # (n, 8) K
    T_meas = np.stack([to_si(ch, d[ch]) for ch in TEMPERATURES], axis=1)

    def cost(tau: float) -> float:
        r = [T_meas[:, j] - first_order_lag(T_est[:, j], tau_s=tau, dt_s=dt)
             for j in range(T_est.shape[1])]
        return float(np.mean([np.mean((rj[settling] - np.median(rj)) ** 2) for rj in r]))

    grid = np.r_[0.0, np.geomspace(0.5, 120.0, 25)]
    costs = [cost(g) for g in grid]
    k = int(np.argmin(costs))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    sol = minimize_scalar(cost, bounds=(lo, hi), method="bounded", options={"xatol": 0.05})
    if not sol.success or not np.isfinite(sol.fun) or sol.x >= 119.0:
        return None
    return float(round(sol.x, 2))
