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
``ramp_s`` seconds (default 0: a step).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


from ..channels import ESTIMATED, MEASURED, TEMPERATURES
from ..errors import ScenarioError
from ..faults import F2_MODES, FAULT_NAMES, FaultSpec, check_spec, combine, fault_variation
from ..yamlio import LineDict, line_of, load_yaml, require_number
from .engine import EngineModel

RATED_SPEED = 1800.0
RATED_POWER = 331.0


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


def propeller_rack(model: EngineModel, engine_speed) -> np.ndarray:
    """Rack (%) that puts the model on the propeller law at each speed (bisection, vectorised)."""
    n = np.atleast_1d(np.asarray(engine_speed, dtype=float))
    target = RATED_POWER * (n / RATED_SPEED) ** 3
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


def load_scenario(path: str | Path, model: EngineModel) -> Scenario:
    """Read and validate a scenario file; build its input profile on ``model``."""
    path = str(path)
    d = load_yaml(path, error=ScenarioError)

    def err(container, key, what):
        return ScenarioError(f"{path}:{line_of(container, key)}: {what}")

    if not isinstance(d, LineDict):
        raise ScenarioError(f"{path}:1: expected a mapping (a scenario)")
    for k in d:
        if k not in _TOP_KEYS:
            raise err(d, k, f"{k}: unknown key; expected one of {', '.join(sorted(_TOP_KEYS))}")
    if d.get("kind", "fdi-expert-scenario") != "fdi-expert-scenario":
        raise err(d, "kind", "kind: expected 'fdi-expert-scenario'")

    def num(container, key, where, lo=None, hi=None, default=None):
        if key not in container:
            if default is not None:
                return default
            raise err(container, None, f"{where}.{key}: missing".lstrip("."))
        return require_number(container[key], where=f"{path}:{line_of(container, key)}: "
                              f"{where}.{key}".replace(": .", ": "), error=ScenarioError,
                              lo=lo, hi=hi)

    def flag(key, default):
        v = d.get(key, default)
        if not isinstance(v, bool):
            raise err(d, key, f"{key}: expected true or false, got {v!r}")
        return v

    seed = int(num(d, "seed", "", lo=0, default=0))
    dt = num(d, "dt_s", "", lo=1e-3, hi=3600, default=1.0)
    prof = d.get("profile")
    if not isinstance(prof, list) or not prof:
        raise err(d, "profile", "profile: expected a non-empty list of segments")
    times, speeds, racks = [], [], []
    t0 = 0.0
    cur_n, cur_x = None, None
    for i, seg in enumerate(prof):
        where = f"profile[{i}]"
        if not isinstance(seg, dict):
            raise err(prof, i, f"{where}: expected a mapping")
        for k in seg:
            if k not in _SEG_KEYS:
                raise err(seg, k, f"{where}.{k}: unknown key; expected one of "
                          f"{', '.join(sorted(_SEG_KEYS))}")
        kinds = [k for k in _SEG_KINDS if k in seg]
        if len(kinds) != 1:
            raise err(prof, i, f"{where}: expected exactly one of {', '.join(_SEG_KINDS)} "
                      "(its duration in seconds)")
        kind = kinds[0]
        dur = num(seg, kind, where, lo=dt, hi=1e7)
        m = max(int(round(dur / dt)), 1)
        t = t0 + dt * np.arange(m)
        if kind == "propeller_sweep":
            n0 = num(seg, "from_speed", where, lo=100, hi=2500)
            n1 = num(seg, "to_speed", where, lo=100, hi=2500)
            nn = np.linspace(n0, n1, m)
            xx = propeller_rack(model, nn)
        else:
            n_t = num(seg, "engine_speed", where, lo=0, hi=2500, default=cur_n if cur_n is not None else -1.0)
            if n_t < 0:
                raise err(seg, None, f"{where}.engine_speed: missing (first segment)")
            if seg.get("propeller_law", False) is True:
                x_t = float(propeller_rack(model, [n_t])[0])
            elif "rack_position" in seg:
                x_t = num(seg, "rack_position", where, lo=0, hi=105)
            elif cur_x is not None and "engine_speed" not in seg:
                x_t = cur_x
            else:
                raise err(seg, None, f"{where}: give rack_position or propeller_law: true")
            if kind == "hold" or cur_n is None:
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
    flist = d.get("faults", []) or []
    if not isinstance(flist, list):
        raise err(d, "faults", "faults: expected a list")
    for i, f in enumerate(flist):
        where = f"faults[{i}]"
        if not isinstance(f, dict):
            raise err(flist, i, f"{where}: expected a mapping")
        for k in f:
            if k not in _FAULT_KEYS:
                raise err(f, k, f"{where}.{k}: unknown key; expected one of "
                          f"{', '.join(sorted(_FAULT_KEYS))}")
        cyl = f.get("cylinder")
        spec = FaultSpec(fault=str(f.get("fault")), cylinder=cyl if isinstance(cyl, int) and not isinstance(cyl, bool) else None,
                         direction=f.get("direction"), mode=f.get("mode"))
        why = check_spec(spec)
        if why:
            raise err(f, "fault", f"{where}: {why}")
        onset = num(f, "onset", where, lo=0)
        end = num(f, "end", where, lo=onset) if "end" in f else None
        sev = num(f, "severity", where, lo=0.0, hi=0.9)
        events.append(FaultEvent(spec, onset, end, sev, num(f, "ramp_s", where, lo=0, default=0.0)))

    return Scenario(
        name=str(d.get("name", Path(path).stem)), seed=seed, dt_s=dt,
        time=np.concatenate(times), engine_speed=np.concatenate(speeds),
        rack_position=np.concatenate(racks), faults=tuple(events),
        noise=flag("noise", True), lag=flag("lag", True),
        speed_coupling=num(d, "speed_coupling", "", lo=0, hi=1, default=0.0),
        model_path=str(d["model"]) if "model" in d else None, source=path)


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
    variations = []
    label = np.array(["none"] * t.size, dtype=object)
    for ev in sc.faults:
        s = severity_profile(ev, t)
        variations.append(fault_variation(ev.spec.fault, severity=s, cylinder=ev.spec.cylinder,
                                          direction=ev.spec.direction, mode=ev.spec.mode,
                                          speed_coupling=sc.speed_coupling))
        label[s > 0] = ev.spec.fault
    var = combine(variations) if variations else None
    from .equations import HEALTHY
    v = var if var is not None else HEALTHY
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
            out[ch] = first_order_lag(out[ch], tau_s=spec.temperature_tau_s, dt_s=sc.dt_s)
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
    for ch in MEASURED:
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
