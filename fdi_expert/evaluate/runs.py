"""The data a campaign diagnoses: healthy data to identify on (in three shapes: 1 Hz holds, a
logbook, historian means), labelled snapshots, snapshots logged in wrong units, monitor runs
with faults (on a hold or a slow manoeuvre, the intake air as at identification or moved), long
healthy runs (holds, a voyage with intake-air drift) and the paper's bench test (also with a
gap and a stop), each on a truth engine (:mod:`.engines`), seeded."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..channels import TEMPERATURES
from ..model.faults import FaultSpec, all_variants
from .campaign import (
    HoldsPlan,
    IdentificationPlan,
    SeriesPlan,
    SnapshotPlan,
    UnitsPlan,
    VoyagePlan,
)
from .engines import Truth
from .physics import Conditions

BASE_SEA_C = 20.0
BASE_ROOM_C = 30.0
INTAKE_PER_SEA_K = 0.88          # about what an intercooler passes of a sea-water change


def _sea_for_intake(offset_K: Any) -> Any:
    return BASE_SEA_C + np.asarray(offset_K, dtype=float) / INTAKE_PER_SEA_K


@dataclass(frozen=True, slots=True)
class SensorDrift:
    """A drifting thermocouple: the label of a sensor-fault sample."""

    channel: str
    direction: str
    fault: str = "sensor"

    def detail(self) -> dict[str, Any]:
        return {"channel": self.channel, "direction": self.direction}


@dataclass(frozen=True, slots=True)
class PowerDrop:
    """A power reading low by some percent with nothing else changed: no fault explains it."""

    fault: str = "unexplained"


def holds_profile(truth: Truth, rng: np.random.Generator, *, points: int, hold_s: float,
                  speed: tuple[float, float] = (900.0, 1800.0),
                  load_band: tuple[float, float] = (0.9, 1.1), ramp_s: float = 30.0
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Holds at random points around the propeller law, joined by ramps; (time, speed, rack)."""
    n = rng.uniform(*speed, points)
    x = np.clip(truth.propeller_rack(n) * rng.uniform(*load_band, points), 5.0, 100.0)
    m = max(int(round(hold_s)), 2)
    r = max(int(round(ramp_s)), 1)
    sp, rk = [], []
    for i in range(points):
        if i:
            f = (np.arange(r) + 1) / r
            sp.append(n[i - 1] + (n[i] - n[i - 1]) * f)
            rk.append(x[i - 1] + (x[i] - x[i - 1]) * f)
        sp.append(np.full(m, n[i]))
        rk.append(np.full(m, x[i]))
    s, k = np.concatenate(sp), np.concatenate(rk)
    return np.arange(s.size, dtype=float), s, k


def _identification_points(truth: Truth, points: int, rng: np.random.Generator
                           ) -> tuple[np.ndarray, np.ndarray]:
    """A bench protocol's points: the speed range covered evenly (850-1850 rpm, in a shuffled
    order), at loads of 88, 100 and 112 % of the propeller law in turn."""
    speeds = np.linspace(850.0, 1850.0, points) + rng.uniform(-20.0, 20.0, points)
    order = rng.permutation(points)
    loads = np.array([0.88, 1.0, 1.12])[np.arange(points) % 3]
    n = speeds[order]
    x = np.clip(truth.propeller_rack(n) * loads[rng.permutation(points)], 5.0, 100.0)
    return n, x


def _logged_conditions(t: np.ndarray, spread_K: float) -> Conditions:
    """The intake air while healthy data are logged: one sine of ``spread_K`` over the data."""
    offset = spread_K * np.sin(2 * np.pi * (t - t[0]) / max(float(t[-1] - t[0]), 1.0))
    return Conditions(room_C=BASE_ROOM_C, sea_C=_sea_for_intake(offset))


def identification_data(truth: Truth, plan: IdentificationPlan, rng: np.random.Generator, *,
                        shape: str | None = None) -> dict[str, np.ndarray]:
    """Healthy data to identify on, ``plan.rows`` rows in one of three shapes (``shape``, else
    ``plan.shape``), the intake air spread by ``intake_spread_K`` over the data:

    * ``holds``: a bench protocol, 1 Hz holds of ``hold_s`` at points covering the speed range
      (:func:`_identification_points`), with lagging thermocouples;
    * ``logbook``: one settled row (no lag transient) every ``logbook_every_s``, each at a new
      random point (speed uniform in 850-1850 rpm, load uniform in 88-112 % of the propeller
      law): a logbook or noon report;
    * ``historian``: 1 Hz holds of ``historian_hold_s`` at the protocol's points, lagging
      thermocouples, each row the mean of ``historian_mean_s`` seconds of them (time: the
      middle of its period).
    """
    shape = shape or plan.shape
    if shape == "logbook":
        n = rng.uniform(850.0, 1850.0, plan.rows)
        x = np.clip(truth.propeller_rack(n) * rng.uniform(0.88, 1.12, plan.rows), 5.0, 100.0)
        t = np.arange(plan.rows, dtype=float) * plan.logbook_every_s
        out = truth.measure(time=t, speed=n, rack=x, faults=(), rng=rng, lag=False,
                            conditions=_logged_conditions(t, plan.intake_spread_K))
        return {"time": t, **out}
    if shape == "historian":
        mean_s = max(int(round(plan.historian_mean_s)), 1)
        per_hold = max(int(round(plan.historian_hold_s)) // mean_s, 1)
        points = max(-(-plan.rows // per_hold), 5)
        n, x = _identification_points(truth, points, rng)
        s_, k_ = np.repeat(n, per_hold * mean_s), np.repeat(x, per_hold * mean_s)
        t1 = np.arange(s_.size, dtype=float)
        out = truth.measure(time=t1, speed=s_, rack=k_, faults=(), rng=rng,
                            conditions=_logged_conditions(t1, plan.intake_spread_K))
        rows = min(plan.rows, s_.size // mean_s)
        means = {ch: v[:rows * mean_s].reshape(rows, mean_s).mean(axis=1)
                 for ch, v in out.items()}
        t = (np.arange(rows, dtype=float) + 0.5) * mean_s
        return {"time": t, **means}
    points = max(int(round(plan.rows / plan.hold_s)), 5)
    n, x = _identification_points(truth, points, rng)
    m = max(int(round(plan.hold_s)), 2)
    s_, k_ = np.repeat(n, m), np.repeat(x, m)
    t = np.arange(s_.size, dtype=float)
    t, s_, k_ = t[:plan.rows], s_[:plan.rows], k_[:plan.rows]
    out = truth.measure(time=t, speed=s_, rack=k_, faults=(), rng=rng,
                        conditions=_logged_conditions(t, plan.intake_spread_K))
    return {"time": t, **out}


def snapshot_data(truth: Truth, plan: SnapshotPlan, rng: np.random.Generator, *,
                  fleet: bool = False, noise: bool = True, faults: bool = True
                  ) -> tuple[dict[str, np.ndarray], list[Any], np.ndarray, np.ndarray]:
    """Independent snapshots (dict of arrays, edge units) and their labels: None (healthy), a
    FaultSpec, a SensorDrift or a PowerDrop; their severities (fraction, or kelvin for
    drifts) and intake-air offsets (K). Faulty snapshots are at the intake air of
    identification, and with ``plan.faulty_offsets`` at every other offset too. ``noise=False``
    gives the true values, ``faults=False`` the same operating points healthy (the same
    generator gives the same points)."""
    specs: list[Any] = []
    sev: list[float] = []
    off: list[float] = []
    for o in plan.intake_offset_K:
        specs += [None] * plan.healthy
        sev += [0.0] * plan.healthy
        off += [o] * plan.healthy
    variants = all_variants()
    fault_offsets = [0.0] + ([o for o in plan.intake_offset_K if o != 0.0]
                             if plan.faulty_offsets else [])
    for o in fault_offsets:
        for spec in variants:
            for s in plan.severities:
                specs += [spec] * plan.per_variant
                sev += [s] * plan.per_variant
                off += [o] * plan.per_variant
    drifts = [SensorDrift(ch, d) for ch in TEMPERATURES for d in ("increase", "decrease")]
    for dr in drifts:
        for k in plan.sensor_drift_K:
            specs += [dr] * plan.per_sensor
            sev += [k] * plan.per_sensor
            off += [0.0] * plan.per_sensor
    if plan.power_drop > 0:
        n_drop = max(plan.per_variant * 3, 20)
        specs += [PowerDrop()] * n_drop
        sev += [plan.power_drop] * n_drop
        off += [0.0] * n_drop
    n = len(specs)
    speed = rng.uniform(*plan.speed, n)
    drop = np.array([isinstance(sp, PowerDrop) for sp in specs])
    # a power drop is a symptom of some size only where there is power to lose: the upper
    # third of the speed range (at 900 rpm, 5 % of the power is within the sensor's noise)
    lo, hi = plan.speed
    speed[drop] = rng.uniform(lo + 2.0 * (hi - lo) / 3.0, hi, int(drop.sum()))
    rack = np.clip(truth.propeller_rack(speed) * rng.uniform(*plan.load_band, n), 5.0, 100.0)
    sev_arr = np.array(sev)
    load = []
    for spec in variants:
        mask = np.array([sp is spec for sp in specs])
        if mask.any():
            load.append((spec, np.where(mask, sev_arr, 0.0)))
    if drop.any():
        load.append((FaultSpec("P"), np.where(drop, sev_arr, 0.0)))
    cond = Conditions(room_C=BASE_ROOM_C, sea_C=_sea_for_intake(np.array(off)))
    out = truth.measure(time=np.arange(n, dtype=float), speed=speed, rack=rack,
                        faults=load if faults else [], conditions=cond, rng=rng, noise=noise,
                        lag=False, fleet=fleet, independent=True)
    for dr in drifts if faults else ():
        mask = np.array([sp is dr for sp in specs])
        out[dr.channel][mask] += (1 if dr.direction == "increase" else -1) * sev_arr[mask]
    return out, specs, sev_arr, np.array(off)


def pair_snapshot_data(truth: Truth, plan: SnapshotPlan, rng: np.random.Generator, *,
                       noise: bool = True
                       ) -> tuple[dict[str, np.ndarray], list[tuple[FaultSpec, FaultSpec]],
                                  np.ndarray]:
    """Snapshots with two faults present together (``plan.pairs``): for each pair of faults,
    ``per_pair`` snapshots, each with a variant of either fault drawn at random (F1: a cylinder
    and direction; F2: a mode) and each fault's severity uniform in ``pairs.severity``, at the
    intake air of identification and the operating points of :func:`snapshot_data`. Their own
    generator: adding them changes no other snapshot. Returns the readings, the (spec, spec)
    labels and the (n, 2) severities."""
    pp = plan.pairs
    assert pp is not None
    by_fault: dict[str, list[FaultSpec]] = {}
    for spec in all_variants():
        by_fault.setdefault(spec.fault, []).append(spec)
    labels: list[tuple[FaultSpec, FaultSpec]] = []
    for fa, fb in pp.faults:
        for _ in range(pp.per_pair):
            a = by_fault[fa][int(rng.integers(len(by_fault[fa])))]
            b = by_fault[fb][int(rng.integers(len(by_fault[fb])))]
            labels.append((a, b))
    n = len(labels)
    sev = rng.uniform(*pp.severity, (n, 2))
    speed = rng.uniform(*plan.speed, n)
    rack = np.clip(truth.propeller_rack(speed) * rng.uniform(*plan.load_band, n), 5.0, 100.0)
    load = []
    for spec in {s for ab in labels for s in ab}:
        per_row = np.array([sev[i, ab.index(spec)] if spec in ab else 0.0
                            for i, ab in enumerate(labels)])
        load.append((spec, per_row))
    load.sort(key=lambda e: all_variants().index(e[0]))     # a fixed order
    cond = Conditions(room_C=BASE_ROOM_C, sea_C=_sea_for_intake(np.zeros(n)))
    out = truth.measure(time=np.arange(n, dtype=float), speed=speed, rack=rack, faults=load,
                        conditions=cond, rng=rng, noise=noise, lag=False, independent=True)
    return out, labels, sev


def service_history(truth: Truth, rng: np.random.Generator, *, days: int,
                    hours_per_day: float = 18.0, dt_s: float = 10.0,
                    faults: tuple[tuple[FaultSpec, float], ...] = (),
                    speed: tuple[float, float] = (1000.0, 1750.0),
                    repaired_at_h: float | None = None,
                    steps: tuple[tuple[FaultSpec, float, float], ...] = ()
                    ) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray]:
    """Weeks of service: each day ``hours_per_day`` of running (rows every ``dt_s``; none
    while stopped, the rest of the day), holds of 1-3 h at random speeds on the propeller law
    (one load for the history, 95-105 %) joined by slow ramps (0.5 rpm/s); each fault of
    ``faults`` (spec, rate per running hour) grows steadily from zero with the running hours,
    and a repair at ``repaired_at_h`` running hours sets every one of them back to zero; each
    of ``steps`` (spec, severity, running hours) comes at that many running hours with that
    severity and stays (a repair does not remove it). Returns the time (s), the readings and
    the true severity of each fault (n, len(faults) + len(steps)), those of ``steps`` last."""
    ts, sp = [], []
    for d in range(days):
        day0, day1 = d * 86400.0, d * 86400.0 + hours_per_day * 3600.0
        t, n_prev = day0, rng.uniform(*speed)
        while t < day1:
            hold = rng.uniform(3600.0, 3 * 3600.0)
            n_new = rng.uniform(*speed)
            m, k = int(abs(n_new - n_prev) / 0.5 // dt_s), int(hold // dt_s)
            seg = np.r_[np.linspace(n_prev, n_new, max(m, 1)), np.full(k, n_new)]
            tt = t + dt_s * np.arange(seg.size)
            keep = tt < day1
            ts.append(tt[keep])
            sp.append(seg[keep])
            t = tt[keep][-1] + dt_s if keep.any() else day1
            n_prev = n_new
    time, spd = np.concatenate(ts), np.concatenate(sp)
    rack = np.clip(truth.propeller_rack(spd) * rng.uniform(0.95, 1.05), 5.0, 100.0)
    step = np.diff(time)
    run_h = np.r_[0.0, np.cumsum(np.where(step <= 5 * dt_s, step, 0.0))] / 3600.0
    grown = run_h if repaired_at_h is None else np.where(run_h < repaired_at_h, run_h,
                                                         run_h - repaired_at_h)
    cols = [rate * grown for _spec, rate in faults]
    cols += [np.where(run_h >= at_h, size, 0.0) for _spec, size, at_h in steps]
    sev = np.column_stack(cols) if cols else np.zeros((time.size, 0))
    specs = [spec for spec, _r in faults] + [spec for spec, _s, _h in steps]
    out = truth.measure(time=time, speed=spd, rack=rack,
                        faults=[(spec, sev[:, j]) for j, spec in enumerate(specs)],
                        conditions=Conditions(room_C=BASE_ROOM_C, sea_C=BASE_SEA_C), rng=rng,
                        lag=True)
    return time, out, sev


Readings = dict[str, np.ndarray]


def _hours_to_rated_limit(truth: Truth, model: Any, fault: str,
                          indicator: Callable[[Readings, Readings], float], limit: float, *,
                          rate: float, severity_now: float) -> float:
    """The true running hours until ``indicator(readings, healthy)`` reaches ``limit``,
    ``fault`` growing by ``rate`` per running hour from ``severity_now``: ``truth``'s noiseless
    readings at the rated point (``model``'s rated speed on the truth's propeller law) with the
    fault at a severity, and without it; bisection on the severity."""
    n = float(model.file.rated.engine_speed)
    x = truth.propeller_rack(np.array([n]))

    def readings(s: float) -> Readings:
        return truth.measure(time=np.arange(1.0), speed=np.array([n]), rack=x,
                             faults=[(FaultSpec(fault), np.array([s]))] if s > 0 else [],
                             conditions=Conditions(room_C=BASE_ROOM_C, sea_C=BASE_SEA_C),
                             rng=np.random.default_rng(0), noise=False, lag=False,
                             independent=True)

    healthy = readings(0.0)
    lo, hi = 0.0, 0.9
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if indicator(readings(mid), healthy) < limit else (lo, mid)
    return (lo - severity_now) / rate


def hours_to_filter_limit(truth: Truth, model: Any, *, rate: float, severity_now: float,
                          limit_bar: float = 0.8) -> float:
    """The true running hours until ``truth``'s filter differential pressure at the rated
    point reaches ``limit_bar``, the clog growing by ``rate`` per running hour from
    ``severity_now``."""
    def dp(o: Readings, _healthy: Readings) -> float:
        return float(o["fuel_filter_inlet_pressure"][0] - o["pump_inlet_pressure"][0])

    return _hours_to_rated_limit(truth, model, "F3", dp, limit_bar, rate=rate,
                                 severity_now=severity_now)


def hours_to_supply_limit(truth: Truth, model: Any, *, rate: float, severity_now: float,
                          limit_bar: float) -> float:
    """The true running hours until ``truth``'s fuel supply (pump inlet) pressure at the rated
    point has fallen ``limit_bar`` below its healthy value, the lift pump losing ``rate`` of
    its delivery per running hour from ``severity_now``."""
    def fall(o: Readings, healthy: Readings) -> float:
        return float(healthy["pump_inlet_pressure"][0] - o["pump_inlet_pressure"][0])

    return _hours_to_rated_limit(truth, model, "F4", fall, limit_bar, rate=rate,
                                 severity_now=severity_now)


def hours_to_limit(truth: Truth, model: Any, limit: Any, *, rate: float,
                   severity_now: float) -> float:
    """The true running hours until a fault growing by ``rate`` per running hour from
    ``severity_now`` reaches the knowledge base's ``limit`` (its indicator on the truth engine:
    the filter differential pressure at the rated point, the fall of the supply pressure
    there, or the severity itself)."""
    if limit.indicator == "filter_dp_rated":
        return hours_to_filter_limit(truth, model, rate=rate, severity_now=severity_now,
                                     limit_bar=limit.value)
    if limit.indicator == "supply_drop_rated":
        return hours_to_supply_limit(truth, model, rate=rate, severity_now=severity_now,
                                     limit_bar=limit.value)
    if limit.indicator == "severity":
        return (limit.value - severity_now) / rate
    raise ValueError(f"no truth for the indicator {limit.indicator!r}")


MANOEUVRE_RPM = 250.0
MANOEUVRE_PERIOD_S = 900.0


def series_profile(truth: Truth, n_op: float, load: float, t: np.ndarray, profile: str
                   ) -> tuple[np.ndarray, np.ndarray]:
    """(speed, rack) of a monitor run: ``hold`` one operating point; ``manoeuvre`` the speed
    eased down by 250 rpm and back over every 900 s (at most 0.9 rpm/s, slower than the
    monitor's transient freeze), the rack on the propeller law times the run's load."""
    if profile == "manoeuvre":
        speed = n_op - MANOEUVRE_RPM * 0.5 * (1.0 - np.cos(2 * np.pi * t / MANOEUVRE_PERIOD_S))
        return speed, np.clip(truth.propeller_rack(speed) * load, 5.0, 100.0)
    x = float(np.clip(truth.propeller_rack([n_op])[0] * load, 5.0, 100.0))
    return np.full(t.size, n_op), np.full(t.size, x)


def series_runs(truth: Truth, plan: SeriesPlan, rng: np.random.Generator,
                speed: tuple[float, float] = (1000.0, 1800.0), *, profile: str = "hold",
                intake_offset_K: float = 0.0
                ) -> Iterator[tuple[FaultSpec | None, float, dict[str, np.ndarray], np.ndarray]]:
    """Monitor runs: (label spec or None, severity, data dict, time) for healthy and faulty
    runs at random points, on a ``profile`` (:func:`series_profile`), the intake air
    ``intake_offset_K`` from identification (the sea water moved)."""
    variants = all_variants()
    by_fault: dict[str, list[FaultSpec]] = {}
    for v in variants:
        by_fault.setdefault(v.fault, []).append(v)
    jobs: list[tuple[FaultSpec | None, float]] = []
    for _ in range(plan.runs_per_fault):
        jobs.append((None, 0.0))
        for vs in by_fault.values():
            for s in plan.severities:
                jobs.append((vs[int(rng.integers(len(vs)))], s))
    n = int(round(plan.duration_s))
    t = np.arange(n, dtype=float)
    cond = Conditions(room_C=BASE_ROOM_C, sea_C=float(_sea_for_intake(intake_offset_K)))
    lo, hi = speed
    if profile == "manoeuvre":          # room for the dip below the point
        lo = min(lo + MANOEUVRE_RPM, hi)
    for spec, sev in jobs:
        n_op = float(rng.uniform(lo, hi))
        sp, rk = series_profile(truth, n_op, float(rng.uniform(0.9, 1.1)), t, profile)
        faults = () if spec is None else ((spec, np.where(t >= plan.onset_s, sev, 0.0)),)
        data = truth.measure(time=t, speed=sp, rack=rk, faults=faults, conditions=cond, rng=rng)
        yield spec, sev, data, t


def holds_run(truth: Truth, plan: HoldsPlan, rng: np.random.Generator
              ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Long healthy holds at many points (the intake air as during identification)."""
    t, s, k = holds_profile(truth, rng, points=plan.points, hold_s=plan.hold_s, ramp_s=60.0)
    data = truth.measure(time=t, speed=s, rack=k, faults=(), conditions=Conditions(), rng=rng)
    return t, data


def voyage_profile(truth: Truth, rng: np.random.Generator, duration_s: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A voyage: leaving harbour, long passages at sea speeds with slow changes of speed and
    load (weather, course), a few manoeuvres, arriving; 1 Hz."""
    n = int(round(duration_s))
    t = np.arange(n, dtype=float)
    # way-points every 15-45 minutes, slow ramps between them
    knots_t, knots_n, knots_load = [0.0], [900.0], [1.0]
    while knots_t[-1] < duration_s:
        knots_t.append(knots_t[-1] + float(rng.uniform(900, 2700)))
        knots_n.append(float(rng.uniform(1250, 1800)))
        knots_load.append(float(rng.uniform(0.92, 1.08)))
    knots_n[1] = 1500.0
    knots_n[-1] = 1000.0
    speed = np.interp(t, knots_t, knots_n)
    load = np.interp(t, knots_t, knots_load)
    # short, slow-ish manoeuvres: a few minutes at lower speed now and then
    for c in rng.uniform(0.1, 0.9, 4) * duration_s:
        dip = np.exp(-0.5 * ((t - c) / 120.0) ** 2)
        speed = speed - 300.0 * dip
    speed = np.convolve(np.r_[np.full(300, speed[0]), speed], np.ones(300) / 300, "valid")[:n]
    rack = np.clip(truth.propeller_rack(speed) * load, 5.0, 100.0)
    return t, speed, rack


def voyage_run(truth: Truth, plan: VoyagePlan, rng: np.random.Generator
               ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The voyage with the intake air drifting by +-intake_drift_K (the sea water changing
    between waters, the engine room warming by day)."""
    t, s, k = voyage_profile(truth, rng, plan.duration_s)
    phase = float(rng.uniform(0, 2 * np.pi))
    drift = plan.intake_drift_K * np.sin(2 * np.pi * t / plan.duration_s + phase)
    room = BASE_ROOM_C + 2.0 * np.sin(2 * np.pi * t / (0.5 * plan.duration_s))
    cond = Conditions(room_C=room, sea_C=_sea_for_intake(drift - 0.17 / INTAKE_PER_SEA_K
                                                         * (room - BASE_ROOM_C)))
    data = truth.measure(time=t, speed=s, rack=k, faults=(), conditions=cond, rng=rng)
    return t, data


BENCH_FAULTS = ((FaultSpec("F3"), 950.0, 1640.0, 0.02), (FaultSpec("F3"), 1640.0, 2200.0, 0.08),
                (FaultSpec("F6"), 2595.0, 3190.0, 0.01), (FaultSpec("F6"), 3190.0, None, 0.05))
"""The paper's bench test (scenarios/paper-bench.yaml): soft and rough clogging, soft and
rough leak."""


GAP = (1700.0, 5.0)
"""The bench run's gap: the rows of 1700-1704 s are missing (a logger dropping 5 s)."""
STOP = (1700.0, 60.0)
"""The bench run's stop: speed and rack 0 from 1700 s for 60 s, during the rough clog."""


def bench_run(truth: Truth, rng: np.random.Generator, *, duration_s: float = 3800.0,
              faults: tuple[tuple[FaultSpec, float, float | None, float], ...] = BENCH_FAULTS,
              stop: tuple[float, float] | None = None
              ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """A run at 1500 rpm on the propeller law with the given faults (onset, end, severity);
    with ``stop`` (start, duration) the engine stands still (speed 0, rack 0) for that time,
    with the values the physics gives at 0 rpm and the thermocouples cooling and reheating
    through their lags. The same generator state gives the same noise draws with and without
    the stop."""
    n = int(round(duration_s))
    t = np.arange(n, dtype=float)
    x = float(truth.propeller_rack([1500.0])[0])
    load = []
    for spec, a, b, sev in faults:
        on = (t >= a) & (t < (b if b is not None else np.inf))
        load.append((spec, np.where(on, sev, 0.0)))
    speed, rack = np.full(n, 1500.0), np.full(n, x)
    if stop is not None:
        still = (t >= stop[0]) & (t < stop[0] + stop[1])
        speed[still] = 0.0
        rack[still] = 0.0
    data = truth.measure(time=t, speed=speed, rack=rack, faults=load,
                         conditions=Conditions(), rng=rng)
    return t, data


def without_rows(t: np.ndarray, data: dict[str, np.ndarray], gap: tuple[float, float]
                 ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The same series without the rows of ``gap`` (start, seconds): a logger's gap."""
    keep = ~((t >= gap[0]) & (t < gap[0] + gap[1]))
    return t[keep], {ch: v[keep] for ch, v in data.items()}


PRESSURES = ("fuel_filter_inlet_pressure", "pump_inlet_pressure", "charge_air_pressure")


def wrong_units(data: dict[str, np.ndarray], mistake: str) -> dict[str, np.ndarray]:
    """The readings as logged with a units mistake: every temperature in kelvin (+273.15), in
    degrees Fahrenheit (1.8 T + 32) or 150 K low (``offset``), or every pressure in kPa (x 100)
    or psi (x 14.5038)."""
    out = dict(data)
    temps = (*TEMPERATURES, "charge_air_temp")
    change = {"kelvin": (temps, lambda v: v + 273.15),
              "fahrenheit": (temps, lambda v: 1.8 * v + 32.0),
              "offset": (temps, lambda v: v - 150.0),
              "kPa": (PRESSURES, lambda v: v * 100.0),
              "psi": (PRESSURES, lambda v: v * 14.5038)}[mistake]
    for ch in change[0]:
        if ch in out:
            out[ch] = change[1](np.asarray(out[ch], dtype=float))
    return out


def units_data(truth: Truth, plan: UnitsPlan, rng: np.random.Generator, *,
               speed: tuple[float, float] = (900.0, 1800.0),
               load_band: tuple[float, float] = (0.9, 1.1)
               ) -> list[tuple[str, dict[str, np.ndarray]]]:
    """Healthy snapshots logged with each units mistake: (mistake, data), ``plan.snapshots``
    each, at independent points (the intake air of identification)."""
    out = []
    for mistake in plan.mistakes:
        n = plan.snapshots
        sp = rng.uniform(*speed, n)
        rk = np.clip(truth.propeller_rack(sp) * rng.uniform(*load_band, n), 5.0, 100.0)
        data = truth.measure(time=np.arange(n, dtype=float), speed=sp, rack=rk, faults=(),
                             conditions=Conditions(), rng=rng, lag=False, independent=True)
        out.append((mistake, wrong_units(data, mistake)))
    return out
