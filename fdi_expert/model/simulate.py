"""Time series from the model: operating profile, faults with onset and end, noise and lag.

A scenario (YAML)::

    schema_version: 1
    kind: fdi-expert-scenario
    name: example
    seed: 7
    dt_s: 1.0
    profile:                       # segments, one after the other
      - {hold: 300, engine_speed: 1500, rack_position: 70}
      - {ramp: 60, engine_speed: 1700, propeller_law: true}
      - {propeller_sweep: 600, from_speed: 900, to_speed: 1800}
    faults:
      - {fault: F3, onset: 950, end: 1640, severity: 0.05}
      - {fault: F1, cylinder: 2, direction: decrease, onset: 100, severity: 0.03}
    noise: true                    # sensor noise of the model file (default true)
    lag: true                      # thermocouple first-order lag (default true)
    speed_coupling: 0.0            # delta omega = coupling x delta m_fi (eq. 17); default 0

``hold`` and ``ramp`` take a duration in seconds and a target; a target's rack is either
``rack_position`` or ``propeller_law: true`` (the rack that puts the engine on
P = 331 kW (n / 1800)^3, scaled to the model's rated power). A fault ramps in over
``ramp_s`` seconds (default 0: a step). A scenario has at most :data:`MAX_SAMPLES` samples.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..channels import ESTIMATED, PAPER_SENSORS, TEMPERATURES
from ..core.validate import Node
from ..core.yamlio import load_yaml
from ..errors import ScenarioError
from .engine import EngineModel
from .faults import F2_MODES, FAULT_NAMES, FaultSpec, check_spec, faults_variation


@dataclass(frozen=True, slots=True)
class FaultEvent:
    spec: FaultSpec
    onset: float
    end: float | None
    severity: float
    ramp_s: float = 0.0


@dataclass(frozen=True, slots=True)
class Scenario:
    name: str
    seed: int
    dt_s: float
    time: np.ndarray
    engine_speed: np.ndarray      # true speed before fault coupling, rpm
    rack_position: np.ndarray     # %
    faults: tuple[FaultEvent, ...]
    noise: bool = True
    lag: bool = True
    speed_coupling: float = 0.0
    model_path: str | None = None
    source: str = ""
    warnings: tuple[str, ...] = field(default_factory=tuple)


def propeller_rack(model: EngineModel, engine_speed: Any) -> np.ndarray:
    """Rack (%) that puts the model on the propeller law of its rated point at each speed
    (bisection, vectorised)."""
    n = np.atleast_1d(np.asarray(engine_speed, dtype=float))
    rated = model.file.rated
    target = rated.engine_power * (n / rated.engine_speed) ** 3
    lo = np.full_like(n, 1.0)
    hi = np.full_like(n, 105.0)
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        p = model.estimate(engine_speed=n, rack_position=mid)["engine_power"]
        below = p < target
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    return 0.5 * (lo + hi)


_SEG_KINDS = ("hold", "ramp", "propeller_sweep")
_SEG_KEYS = {"hold", "ramp", "propeller_sweep", "engine_speed", "rack_position", "propeller_law",
             "from_speed", "to_speed"}
_FAULT_KEYS = {"fault", "cylinder", "direction", "mode", "onset", "end", "severity", "ramp_s"}
_TOP_KEYS = {"schema_version", "kind", "name", "description", "seed", "dt_s", "profile",
             "faults", "noise", "lag", "speed_coupling", "model"}
SCHEMA_VERSION = 1
KIND = "fdi-expert-scenario"
MAX_SAMPLES = 10_000_000
"""Samples a scenario may have (about 116 days at 1 Hz), so that its arrays fit in memory."""


def load_scenario(path: str | Path, model: EngineModel) -> Scenario:
    """Read and validate a scenario file; build its input profile on ``model``."""
    path = str(path)
    root = Node.root(load_yaml(path, error=ScenarioError), source=path, error=ScenarioError)
    root.mapping(_TOP_KEYS, required=("profile",))
    root.kind(KIND, what="a scenario", default=KIND)
    if root.has("schema_version"):
        root.version(SCHEMA_VERSION)
    seed = root.integer("seed", lo=0, hi=2**32 - 1, default=0)
    dt = root.number("dt_s", lo=1e-3, hi=3600, default=1.0)
    times, speeds, racks = [], [], []
    t0 = 0.0
    total = 0
    cur_n: float | None = None
    cur_x: float | None = None
    for seg in root.list("profile", min_items=1):
        seg.mapping(_SEG_KEYS)
        kinds = [k for k in _SEG_KINDS if seg.has(k)]
        if len(kinds) != 1:
            raise seg.fail(f"expected exactly one of {', '.join(_SEG_KINDS)} (its duration in "
                           "seconds)")
        kind = kinds[0]
        dur = seg.number(kind, lo=dt, hi=1e7)
        m = max(int(round(dur / dt)), 1)
        total += m
        if total > MAX_SAMPLES:
            raise seg.fail(f"the profile reaches {total:,} samples here (dt_s {dt:g} s); a "
                           f"scenario has at most {MAX_SAMPLES:,}: shorten it or raise dt_s",
                           kind)
        t = t0 + dt * np.arange(m)
        if kind == "propeller_sweep":
            nn = np.linspace(seg.number("from_speed", lo=100, hi=2500),
                             seg.number("to_speed", lo=100, hi=2500), m)
            xx = propeller_rack(model, nn)
        else:
            if not seg.has("engine_speed") and cur_n is None:
                raise seg.missing("engine_speed", "the first segment needs a speed")
            n_t = seg.number("engine_speed", lo=0, hi=2500, default=cur_n)
            if seg.has("propeller_law") and seg.flag("propeller_law"):
                x_t = float(propeller_rack(model, [n_t])[0])
            elif seg.has("rack_position"):
                x_t = seg.number("rack_position", lo=0, hi=105)
            elif cur_x is not None and not seg.has("engine_speed"):
                x_t = cur_x
            else:
                raise seg.fail("give rack_position or propeller_law: true")
            if kind == "hold" or cur_n is None or cur_x is None:
                nn, xx = np.full(m, n_t), np.full(m, x_t)
            else:
                frac = (np.arange(m) + 1) / m
                nn = cur_n + (n_t - cur_n) * frac
                xx = cur_x + (x_t - cur_x) * frac
        times.append(t)
        speeds.append(nn)
        racks.append(xx)
        cur_n, cur_x = float(nn[-1]), float(xx[-1])
        t0 = t0 + dt * m

    events = []
    for f in root.list("faults", default=[]):
        f.mapping(_FAULT_KEYS, required=("fault", "onset", "severity"))
        cyl = f.integer("cylinder", lo=1, hi=6) if f.has("cylinder") else None
        spec = FaultSpec(fault=f.text("fault"), cylinder=cyl,
                         direction=f.text("direction") if f.has("direction") else None,
                         mode=f.text("mode") if f.has("mode") else None)
        why = check_spec(spec)
        if why:
            raise f.fail(why, "fault")
        onset = f.number("onset", lo=0)
        end = f.number("end", lo=onset) if f.has("end") else None
        sev = f.number("severity", lo=0.0, hi=0.9)
        events.append(FaultEvent(spec, onset, end, sev, f.number("ramp_s", lo=0, default=0.0)))

    return Scenario(
        name=root.text("name", default=Path(path).stem), seed=seed, dt_s=dt,
        time=np.concatenate(times), engine_speed=np.concatenate(speeds),
        rack_position=np.concatenate(racks), faults=tuple(events),
        noise=root.flag("noise", default=True), lag=root.flag("lag", default=True),
        speed_coupling=root.number("speed_coupling", lo=0, hi=1, default=0.0),
        model_path=root.text("model") if root.has("model") else None, source=path)


def severity_profile(ev: FaultEvent, time: np.ndarray) -> np.ndarray:
    """Severity of one fault event over time (0 outside [onset, end))."""
    s = np.zeros_like(time, dtype=float)
    active = time >= ev.onset
    if ev.end is not None:
        active &= time < ev.end
    ramp = np.ones_like(s) if ev.ramp_s <= 0 else np.clip((time - ev.onset) / ev.ramp_s, 0, 1)
    s[active] = ev.severity * ramp[active]
    return s


def first_order_lag(u: np.ndarray, *, tau_s: float, dt_s: float,
                    initial: float | None = None) -> np.ndarray:
    """Thermocouple lag: exact discretisation of dy/dt = (u - y)/tau, starting at steady state
    (at ``initial``, default ``u[0]``)."""
    if tau_s <= 0 or u.size == 0:
        return u
    from ..filters import smooth

    a = 1.0 - np.exp(-dt_s / tau_s)
    return smooth(u, alpha=a, initial=float(u[0] if initial is None else initial))


def simulate(model: EngineModel, sc: Scenario) -> dict[str, np.ndarray]:
    """Run a scenario: {'time': ..., channel: measured values (edge units)} and 'true_fault'."""
    t = sc.time
    label = np.array(["none"] * t.size, dtype=object)
    load = []
    for ev in sc.faults:
        s = severity_profile(ev, t)
        load.append((ev.spec, s))
        label[s > 0] = ev.spec.fault
    v = faults_variation(load, speed_coupling=sc.speed_coupling)      # eq. (15)-(22) together
    true_speed = sc.engine_speed * np.asarray(v.omega, dtype=float)
    est = model.estimate(engine_speed=sc.engine_speed, rack_position=sc.rack_position,
                         variation=v)
    out: dict[str, np.ndarray] = {"time": t, "engine_speed": true_speed,
                                  "rack_position": sc.rack_position.copy()}
    for ch in ESTIMATED:
        out[ch] = np.asarray(est[ch], dtype=float).copy()
    spec = model.file.sensors
    if sc.lag:
        for ch in TEMPERATURES:
            out[ch] = first_order_lag(out[ch], tau_s=spec.tau_of(ch), dt_s=sc.dt_s)
    if sc.noise:
        add_sensor_noise(model, out, np.random.default_rng(sc.seed))
    out["true_fault"] = label
    return out


def add_sensor_noise(model: EngineModel, out: dict[str, np.ndarray], rng: np.random.Generator, *,
                     probe_bias: bool = True) -> None:
    """Add the model file's sensor noise to true values in place (inputs included).

    ``probe_bias``: one offset per thermocouple for the whole array (a run on one engine); a
    campaign of independent snapshots from many engines draws it per sample instead (False
    there means: per-sample offsets).
    """
    spec = model.file.sensors
    n = len(out["engine_speed"])
    for ch in PAPER_SENSORS:
        sd = spec.noise_std.get(ch, 0.0)
        noise = rng.normal(0.0, 1.0, n)
        if ch == "engine_power":
            sd = sd + spec.power_noise_rel * np.abs(out[ch])
        out[ch] = out[ch] + sd * noise
        if ch in TEMPERATURES and spec.probe_bias_std > 0:
            out[ch] = out[ch] + rng.normal(0.0, spec.probe_bias_std, 1 if probe_bias else n)


__all__ = ["FAULT_NAMES", "F2_MODES", "FaultEvent", "Scenario", "first_order_lag",
           "add_sensor_noise", "load_scenario", "propeller_rack", "severity_profile", "simulate"]


def bench_scenario(model: EngineModel, *, n_points: int = 40, hold_s: float = 60.0,
                   seed: int = 0, load_band: tuple[float, float] = (0.8, 1.1),
                   speed_range: tuple[float, float] = (700.0, 1800.0),
                   lag: bool = False, name: str = "bench") -> Scenario:
    """A healthy bench run: holds at random points around the propeller law (seeded).

    Each point has a speed uniform in ``speed_range`` and a rack equal to the propeller law's
    rack times a factor uniform in ``load_band``.
    """
    rng = np.random.default_rng(seed)
    n = rng.uniform(*speed_range, n_points)
    x = np.clip(propeller_rack(model, n) * rng.uniform(*load_band, n_points), 5.0, 100.0)
    m = max(int(round(hold_s)), 1)
    return Scenario(name=name, seed=seed, dt_s=1.0, time=np.arange(n_points * m, dtype=float),
                    engine_speed=np.repeat(n, m), rack_position=np.repeat(x, m), faults=(),
                    noise=True, lag=lag)
