"""Identification of the model from healthy bench or service data, as the paper does it, plus
the grey-box correction and the honest uncertainty of what remains.

A pipeline of typed stages, each its own module:

1. **The healthy data** (:mod:`.healthy`): the rows with the engine running, and their shape:
   repeated samples at steady points, a logbook of single settled samples, or a historian's
   means. The shape says what the data can tell: with one sample per point, noise and model
   error cannot be told apart.
2. **The physics** (:mod:`.fit`): the constants of eq. (3)-(14) and each thermocouple's time
   constant.
3. **The grey-box correction** (:mod:`.correction`): what the constants leave, as a low-order
   polynomial over the operating point, its degree chosen by cross-validation blocked by
   operating region.
4. **The uncertainty** (:mod:`.uncertainty`): the held-out residuals, split into a fast part
   (sensor noise, with its autocorrelation), the model error left at unseen operating points,
   and the wander of the temperatures.

Stages 2 and 3 run on all the rows for the model, and again, whole, inside every fold of a
cross-validation blocked by operating region: each region's residual comes from constants and a
correction fitted without it, so every model-error figure stored and printed is held out (a
fold starts from the whole data's solution and keeps its thermocouple time constants, a
property of the probes, not of the operating point).

Checks on the data and on what was fitted: a fuel pressure in kPa, psi or Pa (against the prior,
which the overflow valve makes a fair reference), a channel invalid on most of its readings (out
of its plausible range: a charge air in kelvin or kPa, a power in W; a dead thermocouple; one
temperature reading like the others in kelvin or °F: :mod:`fdi_expert.validation`, as the
monitor checks a row) are refused, fewer invalid readings left out with a warning; exhaust
temperatures hotter than any exhaust's (kelvin or °F?) are warned of; and the
fitted model's response at the data's own operating points (more rack, more fuel in a
cylinder: more power, a hotter exhaust there, :mod:`.plausible`) is warned of where backwards.

Identifiability traps (engine facts) and how they are handled:

* eq. (2) misprinted: eq. (8) is fitted;
* eq. (10) has a redundant constant: the reduced form c0 + c1/(1.2 + l/15) + c2 l + c3/omega is
  fitted and stored with a_c8 = 0;
* fuel flow and air flow are not measured: their scales are anchored (:mod:`.fit`);
* the pipes: only L/D^4 (laminar) or L/D^4.75 (turbulent) is seen when one regime holds.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..channels import (
    CHARGE_AIR,
    DERIVED,
    ESTIMATED,
    EXHAUST,
    INPUTS,
    RESIDUAL_CHANNELS,
    TEMPERATURES,
    channel_names,
)
from ..errors import ModelError
from .correction import (
    Correction,
    correction_values,
    fit_correction,
    fold_distance,
    operating_groups,
    refit_correction,
    region_groups,
    support_of,
)
from .engine import EngineModel
from .fit import Physics, boost_map, fit_physics, lag_of
from .healthy import DataShape, HealthyData, healthy_data, operating_range
from .modelfile import ChargeAirFallback, ModelFile, NoiseStats
from .plausible import backwards
from .uncertainty import Uncertainty, measure, shaped, total_correlation

FOLDS = 5
TAU_RANGE_FACTORS = (0.5, 2.5)
"""Where the healthy data cannot show the thermocouples' time constants (rows settled minutes
apart, or means), each probe may lie within these factors of the prior's time constant: a
sheathed exhaust thermocouple answers in a few seconds to a few tens of seconds with its sheath
diameter, its insertion and the gas velocity (10 s, the reference engine's: 5-25 s)."""
MIN_INNER = 0.5          # the share of held-out rows inside their fold's envelope to measure on


@dataclass(frozen=True, slots=True)
class ChannelFit:
    """How well one channel is estimated, edge units. ``rms_fit`` is on the rows fitted (the
    whole data's model); every other figure is held out: each operating region predicted by
    the pipeline fitted without it."""

    channel: str
    rms_fit: float           # the model (physics and correction) on the rows it was fitted on
    r2_fit: float
    rms_held_out: float      # held-out regions, physics and correction
    r2_held_out: float
    bias_held_out: float
    rms_before: float        # held-out regions, the physics alone
    rms_after: float         # held-out regions, with the correction
    degree: int              # of the correction (-1: none)
    fast: float              # short-term part of the residual (sensor noise)
    slow: float              # model error left at unseen operating points
    wander: float = 0.0      # the part that wanders over minutes
    told_apart: str = "noise and model error"   # or what the data could not separate


@dataclass(frozen=True, slots=True)
class IdentifyResult:
    model: ModelFile
    fits: tuple[ChannelFit, ...]
    n_rows: int
    n_fit: int
    n_held_out: int
    n_regions: int
    warnings: tuple[str, ...]
    shape: DataShape | None = None
    folds: int = 0

    def format(self) -> str:
        left = (f" of {self.n_rows} complete ({self.n_rows - self.n_fit} left out: see the "
                "warnings)" if self.n_rows > self.n_fit else "")
        lines = [f"identified on {self.n_fit} rows{left}; every figure but 'RMS fit' held out: "
                 f"{self.n_regions} operating regions in {self.folds} folds, each predicted "
                 "by constants and a correction fitted without it",
                 f"data: {self.shape.describe()}" if self.shape else "",
                 f"inputs: {', '.join(self.model.inputs)}",
                 f"{'channel':28} {'RMS fit':>9} {'held-out':>9} {'physical':>9} "
                 f"{'degree':>6} {'noise':>8} {'model err':>9} {'wander':>7}  told apart"]

        def cell(v: float, width: int) -> str:       # a figure not computed: "-", never nan
            return f"{v:{width}.4g}" if np.isfinite(v) else f"{'-':>{width}}"

        for f in self.fits:
            lines.append(f"{f.channel:28} {cell(f.rms_fit, 9)} {cell(f.rms_held_out, 9)} "
                         f"{cell(f.rms_before, 9)} {f.degree if f.degree >= 0 else '-':>6} "
                         f"{cell(f.fast, 8)} {cell(f.slow, 9)} {cell(f.wander, 7)}  "
                         + ("-" if f.channel in DERIVED else f.told_apart))
        derived = [f.channel for f in self.fits if f.channel in DERIVED]
        if derived:
            lines.append(f"{', '.join(derived)}: derived (inlet minus pump inlet pressure), "
                         "shown for the physical model; no correction or uncertainty of its own "
                         "('-')")
        # why the held-out figure can exceed the parts the model stores, added up
        above = [f.channel for f in self.fits if f.channel not in DERIVED
                 and np.isfinite(f.rms_held_out) and f.rms_held_out ** 2
                 > 1.44 * (f.fast ** 2 + f.slow ** 2 + f.wander ** 2)]
        if above:
            temps = any(ch in TEMPERATURES for ch in above)
            lines.append(f"held-out RMS above noise, model error and wander added up "
                         f"({channel_names(tuple(above))}): "
                         + ("a shift all the temperatures share (the intake air, or an error "
                            "of the model common to every cylinder) is left to the conditions' "
                            "hypothesis (C1), not counted as model error; and " if temps
                            else "")
                         + "the model error stored is the one near the rows fitted, growing "
                         "with the distance from them (its 'growth' in the model file), while "
                         "each held-out region lies farther from them than a point inside the "
                         "data does")
        lines.append(self.model.provenance.get("temperature_tau", ""))
        return "\n".join(x for x in lines if x)


def _r2(y: np.ndarray, r: np.ndarray) -> float:
    ss = np.sum((y - y.mean()) ** 2)
    return float(1.0 - np.sum(r**2) / ss) if ss > 0 and r.size else float("nan")


@dataclass(frozen=True, slots=True)
class _Stage:
    """What one run of the pipeline (stages 2 and 3) gives: the physical estimates of every
    row (the temperatures through the lag), the residuals against them, and the correction."""

    physics: Physics
    physical: ModelFile
    estimates: dict[str, np.ndarray]
    residuals: dict[str, np.ndarray]
    correction: Correction | None


def _physical_file(h: HealthyData, prior: ModelFile, ph: Physics, name: str) -> ModelFile:
    inputs = INPUTS + (CHARGE_AIR if h.with_ca else ())
    fallback = None
    if h.with_ca:
        u = h.usable
        fallback = ChargeAirFallback(boost_map(h.d["engine_speed"][u], h.d["rack_position"][u],
                                                h.d["charge_air_pressure"][u]),
                                     float(np.mean(h.d["charge_air_temp"])))
    ca = {ch: h.d[ch] for ch in CHARGE_AIR} if h.with_ca else None
    rng = operating_range(h.d["engine_speed"], h.d["rack_position"],
                          prior.operating_range.idle_speed, charge_air=ca)
    sensors = prior.sensors
    if ph.taus_fitted:
        sensors = replace(sensors, temperature_tau_s=float(round(np.mean(ph.taus), 2)),
                          thermocouple_tau_s={ch: float(ph.taus[j])
                                              for j, ch in enumerate(TEMPERATURES)},
                          thermocouple_tau_range_s=None)
    elif not prior.sensors.thermocouple_tau_s and prior.sensors.thermocouple_tau_range_s is None \
            and prior.sensors.temperature_tau_s > 0:
        # the prior's one time constant is another engine's probes': these probes may lie
        # anywhere in the range sheathed exhaust thermocouples span (within what a model file
        # holds: 0 < lowest <= highest <= 600 s)
        tau = prior.sensors.temperature_tau_s
        lo = min(max(round(TAU_RANGE_FACTORS[0] * tau, 2), 0.01), 600.0)
        hi = min(max(round(TAU_RANGE_FACTORS[1] * tau, 2), lo), 600.0)
        sensors = replace(sensors, thermocouple_tau_range_s=(lo, hi))
    return ModelFile(
        name=name, constants=ph.constants, noise=prior.noise, correlation_channels=ESTIMATED,
        correlation=prior.correlation, sensors=sensors, operating_range=rng, provenance={},
        rated=prior.rated, inputs=inputs, charge_air=fallback)


def _run(h: HealthyData, prior: ModelFile, *, rows: np.ndarray, name: str, source: str,
         start: Physics | None = None, correction: Correction | None = None,
         groups: np.ndarray | None = None, all_groups: np.ndarray | None = None,
         correct: bool = True) -> _Stage:
    """Stages 2 and 3 on ``rows``: from the prior (the model), or from ``start`` with the
    design of ``correction`` refitted (a fold). ``groups`` the operating region of each
    usable row (the correction's cross-validation), ``all_groups`` of every row (-1: not
    usable; the count of eq. 8's terms)."""
    ph = fit_physics(h, prior, rows=rows, source=source, start=start, groups=all_groups)
    physical = _physical_file(h, prior, ph, name)
    est = dict(EngineModel(physical).predict(h.d).values)
    lag = lag_of(h, ph.taus)
    tau_of = {ch: float(ph.taus[j]) for j, ch in enumerate(TEMPERATURES)}
    for ch in TEMPERATURES:
        est[ch] = lag(est[ch], tau_of[ch])
    ref = _measured(h)
    res = {ch: ref[ch] - est[ch] for ch in RESIDUAL_CHANNELS}
    corr: Correction | None = None
    if correct and start is None:
        assert groups is not None
        corr, _cv = fit_correction(h.features, {ch: res[ch] for ch in ESTIMATED},
                                   rows=rows, groups=groups,
                                   lag=lambda X, ch: lag(X, tau_of[ch]),
                                   lagged=frozenset(TEMPERATURES))
    elif correct and correction is not None:
        corr = refit_correction(correction, h.features, res, rows=rows,
                                lag=lambda X, ch: lag(X, tau_of[ch]),
                                lagged=frozenset(TEMPERATURES))
    return _Stage(ph, physical, est, res, corr)


def _one_sample(physical: ModelFile, d: Mapping[str, np.ndarray], rows: np.ndarray,
                sensors: Any, *, lagged_s: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(std (C,), correlation (C, C)) over ESTIMATED of one sample's fast part: each channel's
    sensor noise (``sensors.noise_std``, the power's relative part at each row's power) and the
    noise of the speed and rack sensors carried through the model (its sensitivity to each at
    every row, by finite differences), averaged over ``rows``. With ``lagged_s`` (a sampling
    period), the temperature estimates pass through each probe's thermocouple lag, which
    averages the inputs' noise (a std ``sqrt(a / (2 - a))`` of it, ``a = 1 - exp(-period /
    tau)``), as the monitor's do."""
    em = EngineModel(physical)
    base = {k: v[rows] for k, v in d.items()}
    e0 = em.predict(base).values
    gain = np.ones(len(ESTIMATED))
    if lagged_s is not None:
        for j, ch in enumerate(ESTIMATED):
            tau = physical.sensors.tau_of(ch) if ch in TEMPERATURES else 0.0
            if tau > 0:
                a = 1.0 - np.exp(-lagged_s / tau)
                gain[j] = np.sqrt(a / (2.0 - a))
    J = []
    for inp in INPUTS:
        s = sensors.noise_std.get(inp, 0.0)
        step = {**base, inp: base[inp] + s}
        e1 = em.predict(step).values
        J.append(np.stack([e1[ch] - e0[ch] for ch in ESTIMATED], axis=1) * gain)   # (n, C)
    own = np.stack([np.full(int(rows.sum()), sensors.noise_std.get(ch, 0.0))
                    + (sensors.power_noise_rel * np.abs(base["engine_power"])
                       if ch == "engine_power" else 0.0) for ch in ESTIMATED], axis=1)
    cov = sum(np.einsum("na,nb->ab", j, j) for j in J) / own.shape[0] \
        + np.diag(np.mean(own ** 2, axis=0))
    sd = np.sqrt(np.diag(cov))
    return sd, cov / np.outer(sd, sd)


def _measured(h: HealthyData) -> dict[str, np.ndarray]:
    d = h.d
    return {**{ch: d[ch] for ch in ESTIMATED},
            "fuel_filter_dp": d["fuel_filter_inlet_pressure"] - d["pump_inlet_pressure"]}


def _corrected(st: _Stage, h: HealthyData) -> dict[str, np.ndarray]:
    """The residuals after the stage's correction (through the lag for the temperatures)."""
    out = dict(st.residuals)
    if st.correction is not None:
        lag = lag_of(h, st.physics.taus)
        tau_of = {ch: float(st.physics.taus[j]) for j, ch in enumerate(TEMPERATURES)}
        vals = correction_values(st.correction, h.features,
                                 lag=lambda X, ch: lag(X, tau_of[ch]),
                                 lagged=frozenset(TEMPERATURES))
        for ch, v in vals.items():
            out[ch] = out[ch] - v
        out["fuel_filter_dp"] = out["fuel_filter_inlet_pressure"] - out["pump_inlet_pressure"]
    return out


BACKWARDS_SHARE = 0.5    # a check failing at this share of the data's points: the model is wrong
UNITS_SHARE = 0.5        # the share of rows a units mistake must fit for identify to refuse
EXHAUST_MEDIAN_MAX_C = 600.0
"""Above this median over the rows, exhaust temperatures are likely not in °C. Measured on the
campaign engines' healthy data (five engine kinds, five seeds, holds and logbooks): medians
361-493 °C; the same data in kelvin 634-766, in °F 682-919."""


def _units_mistakes(data: Mapping[str, np.ndarray], prior: ModelFile, source: str
                    ) -> list[str]:
    """A ModelError when the pressures are in another unit than the model's (bar): identified
    as they are, the constants would absorb the unit and every later reading in bar would be a
    fault. The fuel pressures are set by the overflow valve on every engine of the kind (within
    some 15 % of the prior model's), so kPa and psi are the monitor's patterns against the prior
    (:mod:`fdi_expert.units`) on most rows (a channel outside its plausible range on most
    rows, a charge air in kelvin or kPa among them, is refused before, by the healthy data's
    validation, as is one temperature reading like the others in kelvin or °F). The exhaust
    temperatures differ too much between engines for that (the prior extrapolated to another
    engine's rack is no reference): a median above any exhaust's is a warning, returned."""
    from ..units import (
        MISTAKES,
        PRESSURE_FACTORS,
        PRESSURE_MISTAKES,
        PRESSURES,
        channels_of,
        units_mistakes,
    )

    # the rows with the engine running and the inputs read, before any other check (a range
    # check would refuse the pressures without naming the unit)
    if "engine_speed" not in data or "rack_position" not in data:
        return []                     # refused by the healthy data's checks, naming them
    speed = np.asarray(data["engine_speed"], dtype=float)
    rack = np.asarray(data["rack_position"], dtype=float)
    with np.errstate(invalid="ignore"):
        rows = np.isfinite(speed) & np.isfinite(rack) & (
            speed >= 0.9 * prior.operating_range.idle_speed)
    if not rows.any() or any(ch not in data for ch in PRESSURES):
        return []
    d = {ch: np.asarray(data[ch], dtype=float)[rows] for ch in ("engine_speed", "rack_position",
                                                                  *PRESSURES)}
    est = EngineModel(prior).predict(d).values
    code, _shift, temps = units_mistakes({ch: d[ch] for ch in PRESSURES}, est)
    for c, what in enumerate(MISTAKES):
        if what in PRESSURE_MISTAKES and np.mean(code == c) >= UNITS_SHARE:
            raise ModelError(
                f"{source}: likely units mistake ({what}): the fuel pressures "
                f"({', '.join(channels_of(c, temps))}) read about "
                f"{round(dict(PRESSURE_FACTORS)[c], 1):,g} x the prior model's on "
                f"{100 * np.mean(code == c):.0f} % of the rows: they look like {what}, not bar; "
                "identify takes bar (convert them first)")
    if not all(ch in data for ch in EXHAUST):
        return []
    T = np.stack([np.asarray(data[ch], dtype=float)[rows] for ch in EXHAUST])
    T = T[np.isfinite(T)]
    if T.size and (med := float(np.median(T))) > EXHAUST_MEDIAN_MAX_C:
        return [f"the exhaust temperatures read {med:.0f} °C (median over the rows), hotter "
                "than an exhaust runs: if they are in kelvin or °F, convert them first (the "
                "model would take the unit in, and every reading in °C would then be a fault)"]
    return []


def identify(data: Mapping[str, np.ndarray], *, prior: ModelFile, source: str, sha256: str,
             name: str = "identified", correct: bool = True, shape: str | None = None,
             averaging_s: float | None = None, folds: int = FOLDS) -> IdentifyResult:
    """Fit the model, its correction and its uncertainty to healthy data (edge units).

    With a ``time`` column every row is used: temperatures are fitted through the
    thermocouple lag (its time constants fitted too, when the data have changes of speed or
    rack to show it); only the rows of fast transients (speed or rack changing faster than
    3 rpm/s or 0.3 %/s on a 10 s mean, and 5 s after) are left out. ``correct=False`` leaves
    the grey-box correction out. ``shape`` (samples, logbook, means) and ``averaging_s`` say
    what the rows are when they cannot tell (:func:`~fdi_expert.model.healthy.detect_shape`).
    """
    units = _units_mistakes(data, prior, source)
    h = healthy_data(data, idle_speed=prior.operating_range.idle_speed, source=source,
                     shape=shape, averaging_s=averaging_s, unit_doubt=bool(units))
    warnings = units + list(h.warnings)           # the unit first: it explains what follows
    usable = h.usable
    feats_u = {k: v[usable] for k, v in h.features.items()}
    groups_u = (operating_groups(feats_u) if h.shape.kind == "samples" and h.t is not None
                else region_groups(feats_u))
    groups = np.full(h.n, -1)
    groups[usable] = groups_u
    n_regions = int(np.unique(groups_u).size)
    model = _run(h, prior, rows=usable, name=name, source=source, groups=groups_u,
                 all_groups=groups, correct=correct)

    # the whole pipeline again inside each fold: each region's residual held out
    cv_phys = {ch: np.full(h.n, np.nan) for ch in RESIDUAL_CHANNELS}
    cv = {ch: np.full(h.n, np.nan) for ch in RESIDUAL_CHANNELS}
    # a held-out row outside the envelope of its fold's rows is an extrapolation: in service
    # the envelope distance grows the uncertainty there; the model error is measured inside
    interpolated = np.zeros(h.n, dtype=bool)
    k = min(folds, n_regions)
    ids = np.unique(groups_u)
    # regions in order of their operating point (speed, then rack), dealt to the folds in turn:
    # each fold leaves out regions spread over the range, their neighbours fitted, as a new
    # operating point in service lies between identified ones
    centre = np.array([[np.mean(feats_u["engine_speed"][groups_u == g]),
                        np.mean(feats_u["rack_position"][groups_u == g])] for g in ids])
    order = np.lexsort((centre[:, 1], centre[:, 0]))
    fold_of = {int(ids[j]): i % k for i, j in enumerate(order)} if k else {}
    fold = np.array([fold_of.get(int(g), -1) for g in groups])
    for f in range(k if k >= 2 else 0):
        test = usable & (fold == f)
        st = _run(h, prior, rows=usable & ~test, name=name, source=source,
                  start=model.physics, correction=model.correction, correct=correct)
        corrected = _corrected(st, h)
        for ch in RESIDUAL_CHANNELS:
            cv_phys[ch][test] = st.residuals[ch][test]
            cv[ch][test] = corrected[ch][test]
        train = usable & ~test
        env = operating_range(h.d["engine_speed"][train], h.d["rack_position"][train],
                              prior.operating_range.idle_speed,
                              charge_air={c: h.d[c][train] for c in CHARGE_AIR}
                              if h.with_ca else None)
        interpolated[test] = env.distance({kk: v[test] for kk, v in h.features.items()}) <= 0.05
    if k < 2:
        warnings.append(f"only {n_regions} operating region(s): the model error cannot be "
                        "held out; it is measured on the rows fitted (optimistic)")
        full = _corrected(model, h)
        for ch in RESIDUAL_CHANNELS:
            cv_phys[ch][usable] = model.residuals[ch][usable]
            cv[ch][usable] = full[ch][usable]
        interpolated = usable.copy()
    fitted = _corrected(model, h)

    # stage 4: the uncertainty of the held-out residuals inside their fold's envelope, as the
    # data's shape lets it be told (all of them when too few lie inside)
    inner = interpolated[usable]
    if inner.sum() < max(MIN_INNER * usable.sum(), 50):
        inner = np.ones(int(usable.sum()), dtype=bool)
    cv_u = {ch: cv[ch][usable][inner] for ch in ESTIMATED}
    groups_i = groups_u[inner]
    feats_i = {kk: v[inner] for kk, v in feats_u.items()}
    delta = fold_distance(feats_i, groups_i) if correct else None
    t_u = h.t[usable][inner] if h.t is not None else None
    period = float(np.median(np.diff(h.t))) if h.t is not None and h.n > 1 else 1.0
    u = measure(cv_u, groups=groups_i, time=t_u if h.shape.kind != "logbook" else None,
                period_s=period, common=TEMPERATURES, delta=delta)
    cv_snap = dict(cv_u)
    if h.lag_t is not None:
        # a snapshot sees the noise of the speed and rack sensors unsmoothed by the lag: what
        # the estimate at the measured inputs adds to the one at inputs smoothed over 5 samples
        import pandas as pd
        smooth = {kk: pd.Series(v).rolling(5, center=True, min_periods=1).median().to_numpy()
                  for kk, v in h.d.items() if kk in INPUTS + CHARGE_AIR}
        phys = EngineModel(model.physical).predict(h.d).values
        phys_s = EngineModel(model.physical).predict({**h.d, **smooth}).values
        lag = lag_of(h, model.physics.taus)
        for j, ch in enumerate(TEMPERATURES):
            noise_part = phys[ch] - phys_s[ch]
            cv_snap[ch] = cv_u[ch] - (noise_part - lag(noise_part, float(
                model.physics.taus[j])))[usable][inner]
    snap = measure(cv_snap, groups=groups_i, time=t_u if h.shape.kind != "logbook" else None,
                   period_s=period, common=TEMPERATURES, delta=delta)
    chan_u = {ch: replace(u.channels[ch], slow=max(u.channels[ch].slow, snap.channels[ch].slow),
                          growth=max(u.channels[ch].growth, snap.channels[ch].growth))
              for ch in ESTIMATED}
    # the wander is read on stretches at one operating point in time order: the regions of
    # the cross-validation are cells, and a hold of means whose point lies on a cell's edge
    # (1000 rpm) alternated between two of them, cut into stretches of a few minutes, and
    # the wander of 40-min holds was never measured (helper-32's trial)
    at_point = (operating_groups(feats_i) if t_u is not None and h.shape.kind == "means"
                else groups_i)
    uncertainty, told = shaped(Uncertainty(u.period_s, chan_u, u.order, u.corr_fast,
                                           u.corr_slow), h.shape, prior=prior.sensors,
                               residuals=cv_u, time=t_u, groups=at_point)
    if h.shape.kind != "samples":
        # the monitor reads one sample at a time: the common mode of its fast part is the
        # speed and rack sensors' noise carried through the model (and the temperatures'
        # lag), at 1 Hz. Means and single settled rows cannot show it; what correlates their
        # temperatures from row to row is the wander they share and the model's error, which
        # the common mode's removal would take off every temperature (a fuel-flow fault's
        # drop with it) and whose small unique part would scale up what is left (x2-3)
        _sd, corr_lagged = _one_sample(model.physical, h.d, usable, prior.sensors,
                                       lagged_s=1.0)
        assert tuple(uncertainty.order) == tuple(ESTIMATED)
        uncertainty = replace(uncertainty, corr_fast=corr_lagged)
    if h.shape.kind == "means":
        fast, corr_one = _one_sample(model.physical, h.d, usable, prior.sensors)
        # a snapshot is one sample, not a mean: its fast part is the sensors' own noise and the
        # speed and rack sensors' noise carried through the model, which the means averaged away
        snap = replace(snap, channels={ch: replace(c, fast=float(np.hypot(c.fast, fast[j])))
                                       for j, (ch, c) in enumerate(snap.channels.items())},
                       corr_fast=corr_one)
    sd, _total = total_correlation(replace(snap, channels={
        ch: replace(snap.channels[ch], slow=uncertainty.channels[ch].slow,
                    fast=min(snap.channels[ch].fast, uncertainty.channels[ch].fast)
                    if h.shape.kind == "logbook" else snap.channels[ch].fast)
        for ch in ESTIMATED}), ESTIMATED)
    corr = snap.corr_fast            # the common mode is the fast part's (the input noise)
    noise = {ch: NoiseStats(std=float(max(sd[ESTIMATED.index(ch)], 1e-9)),
                            bias=0.0 if correct else float(np.nanmean(
                                model.residuals[ch][usable])))
             for ch in ESTIMATED}
    dp = cv_snap["fuel_filter_inlet_pressure"] - cv_snap["pump_inlet_pressure"]
    noise["fuel_filter_dp"] = NoiseStats(std=float(max(np.sqrt(np.nanmean(dp ** 2)), 1e-9)),
                                         bias=0.0)
    if h.shape.kind != "samples":
        warnings.append(f"the data are {h.shape.describe()}: "
                        + ("the noise and the model's error are stored together as model error"
                           if h.shape.kind == "logbook" else "the noise of these means is not "
                           "that of 1 Hz samples") + "; the monitor measures the live noise "
                        "of each channel and uses it")
    band = model.physical.sensors.thermocouple_tau_range_s
    if band is not None and not model.physics.taus_fitted:
        warnings.append(f"the thermocouples' time constants do not show in these data: the "
                        f"model keeps {model.physical.sensors.temperature_tau_s:g} s and "
                        f"allows {band[0]:g}-{band[1]:g} s, and after a start with cooled "
                        "probes or a change of load the monitor reads each temperature "
                        "against the estimates through both (identify 1 Hz rows with "
                        "changes of speed or rack to fit them)")
    if not any(uncertainty.channels[ch].wander_measured for ch in TEMPERATURES):
        warnings.append("no steady stretch of 10 min or more: the temperatures' slow wander "
                        "is the conservative default (2.4 K; identify a longer healthy run "
                        "to measure it)")

    wrong = backwards(model.physical, h.d["engine_speed"][usable], h.d["rack_position"][usable])
    if wrong:
        text = "; ".join(t for t, _share in wrong)
        if max(share for _t, share in wrong) >= BACKWARDS_SHARE:
            warnings.append("the model gets the physics backwards: " + text + " (these data "
                            "do not pin its constants, and its signature table and the "
                            "diagnoses read from it are wrong; hold more points at other loads "
                            "for a speed)")
        else:
            warnings.append("the model's response is backwards in places: " + text + " (the "
                            "fault signatures there are unreliable; more points near them would "
                            "pin it)")

    fits = []
    for ch in RESIDUAL_CHANNELS:
        r_fit, r_cv, r_ph = fitted[ch][usable], cv[ch][usable], cv_phys[ch][usable]
        ref = _measured(h)[ch][usable]
        cu = uncertainty.channels.get(ch)
        degree = (model.correction.channels[ch].poly.degree
                  if model.correction is not None and ch in model.correction.channels else -1)
        fits.append(ChannelFit(
            ch, float(np.sqrt(np.nanmean(r_fit ** 2))), _r2(ref, r_fit),
            float(np.sqrt(np.nanmean(r_cv ** 2))), _r2(ref, r_cv), float(np.nanmean(r_cv)),
            float(np.sqrt(np.nanmean(r_ph ** 2))), float(np.sqrt(np.nanmean(r_cv ** 2))),
            degree, cu.fast if cu else float("nan"), cu.slow if cu else float("nan"),
            cu.wander if cu else float("nan"), told.get(ch, "-")))
    physical = model.physical
    sources = {kk: f"identified from {source}" for kk in ("b_c", "a_c", "d_c", "a_T", "filter",
                                                           "feed", "P_ref")}
    sources = {**prior.sources, **sources,
               "b_c": f"shape identified from {source}; scale anchored to the prior's BSFC at "
                      "the highest-power tenth of the rows",
               "a_c": f"shape identified from {source}; scale held at the prior's eta_v at "
                      f"{prior.rated.engine_speed:g} rpm"}
    if h.with_ca:
        sources["p_a"] = f"mean charge-air pressure of {source} (measured per row when logged)"
        sources["T_a"] = f"mean charge-air temperature of {source} (measured per row when logged)"
    mf = replace(
        physical, noise=noise, correlation=corr,
        provenance={"method": "least squares (eq. 8, reduced eq. 10 through the thermocouple "
                              "lag), Nelder-Mead (eq. 3, 5 shapes), scipy least_squares "
                              "(eq. 11-13); grey-box correction by ridge polynomials "
                              "cross-validated over operating regions (scikit-learn); the whole "
                              f"pipeline refitted in each of {k} folds blocked by operating "
                              "region, uncertainty from the held-out residuals",
                    "data": source, "data_sha256": sha256, "rows_used": h.n,
                    "rows_fit": int(usable.sum()), "rows_held_out": int(usable.sum()),
                    "regions": n_regions, "folds": k, "inputs": list(physical.inputs),
                    "shape": h.shape.describe(),
                    "temperature_tau": model.physics.tau_note,
                    "prior": prior.name, "date": _dt.datetime.now(_dt.UTC)
                    .replace(microsecond=0).isoformat()},
        sources=sources, correction=model.correction, uncertainty=uncertainty,
        support=support_of(feats_u))
    return IdentifyResult(mf, tuple(fits), h.n, int(usable.sum()), int(usable.sum()),
                          n_regions, tuple(warnings), h.shape, k)
