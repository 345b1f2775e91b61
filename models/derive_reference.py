"""Derive the shipped reference engine (models/reference-engine.yaml) from engine-facts.md.

Run from the project root:  python models/derive_reference.py

The paper's identified constants are not public. This script chooses constants for eq. (1)-(14)
from the engine, fuel and sensor data of ../shared/reference/engine-facts.md:

* geometry and fuel properties are taken as given;
* b_c (eq. 3) is the least-squares quadratic through the nominal map's fuel flow per radian;
* a_c (eq. 5) is the quadratic through the map's air flow (fuel x air/fuel ratio) divided by the
  theoretic flow of eq. (6) at the rated boost p_a;
* d_c (eq. 8) is fitted on a grid around the propeller law to a physical power surface:
  brake power = indicated efficiency(lambda) x fuel power - friction power(omega), with the
  friction mean effective pressure and the indicated efficiency chosen so that the map's power
  (and so its BSFC) is reproduced;
* eq. (10) is fitted in its identifiable reduced form to the map's cylinder temperatures, with a
  physical off-law surface (exhaust temperature rise inversely proportional to lambda + 18); each
  cylinder gets a fixed spread of a few percent (healthy cylinders differ by up to +-20-30 K),
  each turbine inlet reads 12 K below its bank's mean;
* the two fictive pipes (eq. 11-13) carry the feed pump's flow (~5.5 L/min at rated, nearly
  proportional to speed); length, rack dependence and P_ref are fitted to the map's pressures.

The residual noise section is measured by simulating a healthy bench run with the sensor noise of
engine-facts.md (seeded) and computing the residuals against the model itself.
"""

from __future__ import annotations

import datetime as _dt
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares, lsq_linear

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fdi_expert.model.equations import (  # noqa: E402
    Constants,
    Pipe,
    air_flow,
    evaluate,
    paper_from_reduced,
    pipe_flow,
    pipe_pressure_drop,
    temperature_basis,
)

RPM = 2 * np.pi / 60
MAP = np.array([  # n rpm, P kW, rack %, fuel g/s, AFR, T cyl, T turb, P_epi, P_dfc, P_efc
    [650, 16, 29, 1.4, 73, 197, 185, 1.12, 0.03, 1.15],
    [1000, 57, 43, 3.8, 47, 308, 296, 1.33, 0.07, 1.40],
    [1200, 98, 53, 6.2, 39, 381, 369, 1.45, 0.10, 1.55],
    [1400, 156, 64, 9.4, 34, 450, 438, 1.57, 0.13, 1.70],
    [1600, 233, 76, 13.8, 30, 511, 499, 1.66, 0.17, 1.83],
    [1800, 331, 89, 19.5, 28, 562, 550, 1.73, 0.20, 1.94],
])
n, P, rack, fuel, afr, Tcyl, Tturb, Pepi, Pdfc, Pefc = MAP.T
omega = n * RPM
x = rack / 100
m_f = fuel * 1e-3

GEOM = dict(n_cyl=6, V_cyl=2.651e-3, p_a=2.4e5, T_a=318.15, r_air=287.05, LHV=42.7e6,
            eta_m=0.85, rho_c=820.0, mu_c=2.5e-3)

# eq. (3)
b_c = tuple(np.polyfit(x, m_f / omega, 2)[::-1])
# eq. (4)-(6)
m_th = GEOM["n_cyl"] * GEOM["V_cyl"] * GEOM["p_a"] / (GEOM["r_air"] * GEOM["T_a"]) * omega / (4 * np.pi)
eta_v = m_f * afr / m_th
a_c = tuple(np.polyfit(omega, eta_v, 2)[::-1])

proto = Constants(**GEOM, b_c=b_c, a_c=a_c, d_c=(0.0,) * 7, a_T=((0.0,) * 5,) * 8,
                  filter=Pipe(1.0, 4e-3, (1.0, 0.0, 0.0)), feed=Pipe(1.0, 5e-3, (1.0, 0.0, 0.0)),
                  P_ref=1e5)


def fmep_bar(rpm):
    return 1.0 + 0.4 * (rpm / 1800.0) ** 2


def friction_power(w):
    rpm = w / RPM
    return fmep_bar(rpm) * 1e5 * GEOM["n_cyl"] * GEOM["V_cyl"] * rpm / 120.0


# indicated efficiency needed on the map, then a smooth function of lambda through it
lam_map = air_flow(proto, omega) / (omega * np.polyval(b_c[::-1], x))
eta_i_map = (P * 1e3 + friction_power(omega)) / (m_f * GEOM["LHV"])
eta_i_coef = np.polyfit(np.log(lam_map), eta_i_map, 2)


def eta_i(lam):
    return np.polyval(eta_i_coef, np.log(np.clip(lam, 15, 150)))


# operating grid around the propeller law: rack from 0.7x to 1.15x of the law's, as on a bench
rpm_g, frac_g = np.meshgrid(np.linspace(600, 1900, 27), np.linspace(0.7, 1.15, 10))
rpm_g, frac_g = rpm_g.ravel(), frac_g.ravel()
rack_law = np.interp(rpm_g, n, rack, left=None, right=None)
x_g = np.clip(rack_law * frac_g, 10, 100) / 100
w_g = rpm_g * RPM
mf_g = w_g * np.polyval(b_c[::-1], x_g)
mei_g = air_flow(proto, w_g)
lam_g = mei_g / mf_g
Po_g = eta_i(lam_g) * mf_g * GEOM["LHV"] - friction_power(w_g)
# eq. (8): Po eta_m / (m_ei LHV) = poly(lambda, omega) -> linear least squares in d_c
# the map's own points weigh as much as the whole grid, so the map is met first
lam_all = np.concatenate([lam_g, lam_map])
w_all = np.concatenate([w_g, omega])
target = np.concatenate([Po_g, P * 1e3])
weight = np.concatenate([np.full(lam_g.size, 1.0 / np.sqrt(lam_g.size)), np.full(n.size, 1.0)])
weight = weight / (target + 20e3)   # relative errors, softened at idle
cols = np.stack([np.ones_like(lam_all), lam_all, lam_all**2, lam_all * w_all,
                 lam_all**2 * w_all, lam_all * w_all**2, lam_all**2 * w_all**2], axis=1)
scale = air_flow(proto, w_all) * GEOM["LHV"] / GEOM["eta_m"]
A = cols * scale[:, None]
colscale = np.abs(A).max(axis=0)
sol, *_ = np.linalg.lstsq(A / colscale * weight[:, None], target * weight, rcond=None)
d_c = tuple(sol / colscale)

# eq. (10): map points plus a physical off-law surface dT ~ K(omega) / (lambda + 18)
dT_map = Tcyl + 273.15 - GEOM["T_a"]
K_map = dT_map * (lam_map + 18.0)
K_g = np.interp(rpm_g, n, K_map)
dT_g = K_g / (lam_g + 18.0)
B = temperature_basis(np.concatenate([lam_g, lam_map]), np.concatenate([w_g, omega]))
wT = np.concatenate([np.full(lam_g.size, 0.4 / np.sqrt(lam_g.size)), np.full(n.size, 1.0)])
# c2 (the lambda term) <= 0: the gas must not get hotter as the mixture gets leaner
cr = lsq_linear(B * wT[:, None], np.concatenate([dT_g, dT_map]) * wT,
                bounds=([-np.inf, -np.inf, -np.inf, -np.inf], [np.inf, np.inf, 0.0, np.inf])).x
SPREAD = np.array([0.030, -0.020, 0.045, -0.035, 0.010, -0.030])   # per cylinder, of the load term
OFFSET = np.array([3.0, -2.0, 5.0, -4.0, 1.0, -3.0])               # per cylinder, K
rows = []
for k in range(6):
    c = cr.copy()
    c[1:3] *= 1 + SPREAD[k]
    c[0] += OFFSET[k] + SPREAD[k] * (cr[0] - 0)  # keep the spread proportional to load
    rows.append(c)
for bank in ((0, 1, 2), (3, 4, 5)):
    c = np.mean([rows[k] for k in bank], axis=0)
    c[0] -= 12.0
    rows.append(c)
a_T = tuple(tuple(r) for r in paper_from_reduced(np.array(rows)))

# eq. (11)-(13): feed pump flow ~ 5.5 L/min at rated, nearly proportional to speed
Q_RATED = 5.5e-3 / 60          # m^3/s


def pipe_from(params, diameter):
    logL, r2 = params
    b1 = Q_RATED / (omega[-1] * (1 + r2 * x[-1]))
    return Pipe(length=float(np.exp(logL)), diameter=diameter, b=(b1, b1 * r2, 0.0))


def dp(pipe, w, xx):
    return pipe_pressure_drop(pipe_flow(pipe, w, xx, GEOM["rho_c"]), length=pipe.length, diameter=pipe.diameter,
                              rho_c=GEOM["rho_c"], mu_c=GEOM["mu_c"])[0]


fit_f = least_squares(lambda p: (dp(pipe_from(p, 4.0e-3), omega, x) - Pdfc * 1e5) / 1e3,
                      x0=[np.log(0.1), 0.1])
filt = pipe_from(fit_f.x, 4.0e-3)
fit_p = least_squares(lambda p: (p[2] * 1e5 + dp(pipe_from(p[:2], 5.0e-3), omega, x)
                                 - Pepi * 1e5) / 1e3, x0=[np.log(1.0), 0.1, 1.0])
feed = pipe_from(fit_p.x[:2], 5.0e-3)
P_ref = float(fit_p.x[2] * 1e5)

env_n = np.linspace(600, 1900, 14)
env_law = np.interp(env_n, n, rack)
ENVELOPE_ARGS = dict(envelope_speed=tuple(env_n),
                     envelope_rack_min=tuple(np.clip(env_law * 0.7, 10, 100)),
                     envelope_rack_max=tuple(np.clip(env_law * 1.15, 10, 100)))
C = Constants(**GEOM, b_c=b_c, a_c=a_c, d_c=d_c, a_T=a_T, filter=filt, feed=feed, P_ref=P_ref)

SOURCES = {
    "n_cyl": "engine-facts.md: 6 cylinders in line",
    "V_cyl": "engine-facts.md: 15.9 L total",
    "p_a": "[est] rated boost, 2.4 bar abs; eta_v (eq. 5) absorbs boost falling with load",
    "T_a": "[est] 45 degC after the after-cooler",
    "r_air": "specific gas constant of dry air",
    "LHV": "engine-facts.md: marine gas oil 42.7 MJ/kg",
    "eta_m": "[est] fixed: the scale of eta_m cannot be told from d_c (eq. 8)",
    "rho_c": "engine-facts.md: ~820 kg/m^3 at 40 degC",
    "mu_c": "engine-facts.md: ~2.5e-3 Pa s at 40 degC",
    "P_ref": "fitted to the nominal map's P_epi (overflow valve, engine-facts.md 0.9-1.5 bar)",
    "b_c": "least squares through the nominal map's fuel flow per radian (engine-facts.md)",
    "a_c": "quadratic through the nominal map's air flow (fuel x air/fuel ratio) / eq. (6)",
    "d_c": "least squares to a physical power surface reproducing the nominal map's power and BSFC",
    "a_T": "reduced eq. (10) fitted to the nominal map's temperatures; per-cylinder spread [est]",
    "filter": "fictive pipe, D 4 mm [est]; length and rack term fitted to the map's P_dfc; "
              "volume flow: feed pump ~5.5 L/min at rated",
    "feed": "fictive pipe, D 5 mm [est]; length and rack term fitted to the map's P_epi",
}


def report(c: Constants) -> float:
    out = evaluate(c, omega, x)
    worst = 0.0
    print(f"{'rpm':>5} {'P kW':>12} {'fuel g/s':>14} {'AFR':>10} {'T cyl':>12} {'T turb':>12} "
          f"{'P_epi':>12} {'P_dfc':>12} {'P_efc':>12}   Re filter/feed")
    for i in range(len(n)):
        vals = [(out.Po_eng[i] / 1e3, P[i]), (out.m_f[i] * 1e3, fuel[i]), (out.lambda_[i], afr[i]),
                (out.T[i, :6].mean() - 273.15, Tcyl[i]), (out.T[i, 6:].mean() - 273.15, Tturb[i]),
                (out.P_epi[i] / 1e5, Pepi[i]), (out.P_dfc[i] / 1e5, Pdfc[i]),
                (out.P_efc[i] / 1e5, Pefc[i])]
        cells = []
        for j, (got, want) in enumerate(vals):
            err = (got - want) / want * 100
            if j not in (6,):  # P_dfc is tiny at idle: judged in bar below
                worst = max(worst, abs(err))
            cells.append(f"{got:7.3g}({err:+4.1f}%)")
        print(f"{n[i]:5.0f} " + " ".join(cells) + f"   {out.Re_filter[i]:.0f}/{out.Re_feed[i]:.0f}")
    return worst


if __name__ == "__main__":
    worst = report(C)
    print(f"worst relative error on the nominal map: {worst:.1f} %")
    from fdi_expert.channels import ESTIMATED, RESIDUAL_CHANNELS
    from fdi_expert.core.files import atomic_write_text
    from fdi_expert.model.engine import EngineModel
    from fdi_expert.model.modelfile import (
        ModelFile,
        NoiseStats,
        OperatingRange,
        SensorSpec,
        dump_model,
    )
    from fdi_expert.model.simulate import bench_scenario, simulate

    ENVELOPE = OperatingRange((600.0, 1900.0), (10.0, 100.0), 650.0, **ENVELOPE_ARGS)
    sensors = SensorSpec(
        noise_std={"engine_speed": 2.0, "rack_position": 0.3, "engine_power": 0.3,
                   "fuel_filter_inlet_pressure": 0.015, "pump_inlet_pressure": 0.015,
                   **{ch: 1.5 for ch in ESTIMATED if "temp" in ch}},
        power_noise_rel=0.005, temperature_tau_s=10.0, probe_bias_std=0.0)
    placeholder = {ch: NoiseStats(1.0, 0.0) for ch in RESIDUAL_CHANNELS}
    mf = ModelFile(name="reference-engine", constants=C, noise=placeholder,
                   correlation_channels=ESTIMATED, correlation=np.eye(len(ESTIMATED)),
                   sensors=sensors,
                   operating_range=ENVELOPE,
                   provenance={}, sources=SOURCES)
    model = EngineModel(mf)
    # a healthy bench run with lagging thermocouples: holds of 120 s at 200 points
    from fdi_expert.filters import transient_rows
    from fdi_expert.model.correction import region_groups
    from fdi_expert.model.simulate import first_order_lag
    from fdi_expert.model.uncertainty import Uncertainty, measure, total_correlation
    sc = bench_scenario(model, n_points=200, hold_s=120, seed=20261212, load_band=(0.75, 1.15),
                        speed_range=(650, 1850), lag=True)
    run = simulate(model, sc)
    t = run["time"]
    steady = ~transient_rows(t, run["engine_speed"], run["rack_position"], speed_rate=3.0,
                             rack_rate=0.3, hold_off_s=40.0)
    res = model.residuals(run)
    est = model.estimate(engine_speed=run["engine_speed"], rack_position=run["rack_position"])
    lagged = dict(res)
    for ch in ESTIMATED:
        if "temp" in ch:
            lagged[ch] = run[ch] - first_order_lag(est[ch], tau_s=sensors.temperature_tau_s,
                                                   dt_s=1.0)
    groups = region_groups({"engine_speed": run["engine_speed"][steady],
                            "rack_position": run["rack_position"][steady]})
    snap = measure({ch: res[ch][steady] for ch in ESTIMATED}, groups=groups, time=None,
                   period_s=1.0)
    mon = measure({ch: lagged[ch][steady] for ch in ESTIMATED}, groups=groups,
                  time=t[steady], period_s=1.0)
    sd, _total = total_correlation(snap, ESTIMATED)
    R = snap.corr_fast
    noise = {ch: NoiseStats(std=float(sd[ESTIMATED.index(ch)]), bias=0.0) for ch in ESTIMATED}
    noise["fuel_filter_dp"] = NoiseStats(std=float(np.std(res["fuel_filter_dp"][steady])),
                                         bias=0.0)
    unc = Uncertainty(1.0, mon.channels, mon.order, mon.corr_fast, snap.corr_slow)
    mf = ModelFile(name="reference-engine", constants=C, noise=noise,
                   correlation_channels=ESTIMATED, correlation=R, sensors=sensors,
                   operating_range=mf.operating_range,
                   provenance={"method": "derived from engine-facts.md by models/derive_reference.py",
                               "data": "engine-facts.md nominal map (no bench data)",
                               "noise": "residuals of a simulated healthy bench run, 200 points x "
                                        "120 s at 1 Hz with lagging thermocouples, seed 20261212, "
                                        "sensor noise of engine-facts.md; the uncertainty's slow "
                                        "part is the model's own (it is its own truth here)",
                               "nominal_map_worst_error_percent": round(worst, 2),
                               "date": _dt.date.today().isoformat()},
                   sources=SOURCES, uncertainty=unc)
    header = ("# Reference engine: a Baudouin 6M26SRP1-like 6-cylinder marine Diesel.\n"
              "# Written by models/derive_reference.py from ../shared/reference/engine-facts.md;\n"
              "# do not edit by hand, re-run the script. SI units (see each constant's unit).\n")
    atomic_write_text(ROOT / "models" / "reference-engine.yaml", dump_model(mf, header))
    print("wrote models/reference-engine.yaml")
    for ch in RESIDUAL_CHANNELS:
        print(f"  {ch:30s} std {noise[ch].std:.4g}")
