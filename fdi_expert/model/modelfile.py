"""Model files (YAML): the constants of eq. (1)-(14), residual noise, range and provenance.

A model file is what ``identify`` writes and what every command reads (the shipped reference
engine is the default). Every constant carries its unit and where it came from.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..channels import ESTIMATED, RESIDUAL_CHANNELS
from ..errors import ModelError
from ..yamlio import (LineDict, dump_yaml, line_of, load_yaml, require_number, sha256_file,
                      to_plain)
from .equations import TEMP_ORDER, Constants, Pipe

SCHEMA_VERSION = 1
KIND = "fdi-expert-model"


@dataclass(frozen=True, slots=True)
class NoiseStats:
    """Healthy residual statistics of one channel (edge units)."""

    std: float
    bias: float


@dataclass(frozen=True, slots=True)
class SensorSpec:
    """Sensor noise and dynamics used to simulate measurements (edge units, seconds)."""

    noise_std: dict[str, float]
    power_noise_rel: float
    temperature_tau_s: float
    probe_bias_std: float = 0.0


@dataclass(frozen=True, slots=True)
class OperatingRange:
    """The region the constants were identified on (edge units).

    ``envelope`` is a table over speed (rpm) of the lowest and highest rack (%) seen: outside it
    the polynomials of eq. (5), (8) and (10) extrapolate and estimates are not to be trusted.
    """

    engine_speed: tuple[float, float]
    rack_position: tuple[float, float]
    idle_speed: float
    envelope_speed: tuple[float, ...] = ()
    envelope_rack_min: tuple[float, ...] = ()
    envelope_rack_max: tuple[float, ...] = ()

    def rack_limits(self, engine_speed):
        """(lowest, highest) rack (%) of the envelope at the given speed(s)."""
        if not self.envelope_speed:
            return (np.full(np.shape(engine_speed), self.rack_position[0]),
                    np.full(np.shape(engine_speed), self.rack_position[1]))
        return (np.interp(engine_speed, self.envelope_speed, self.envelope_rack_min),
                np.interp(engine_speed, self.envelope_speed, self.envelope_rack_max))

    def inside(self, engine_speed, rack_position, margin_rpm: float = 50.0,
               margin_rack: float = 5.0):
        """Boolean array: operating points inside the range, with a margin."""
        n = np.asarray(engine_speed, dtype=float)
        x = np.asarray(rack_position, dtype=float)
        lo, hi = self.rack_limits(n)
        return ((n >= self.engine_speed[0] - margin_rpm) & (n <= self.engine_speed[1] + margin_rpm)
                & (x >= lo - margin_rack) & (x <= hi + margin_rack))


@dataclass(frozen=True, slots=True)
class ModelFile:
    """A loaded model file."""

    name: str
    constants: Constants
    noise: dict[str, NoiseStats]
    correlation_channels: tuple[str, ...]
    correlation: np.ndarray
    sensors: SensorSpec
    operating_range: OperatingRange
    provenance: dict[str, Any]
    sources: dict[str, str] = field(default_factory=dict)
    path: str = ""
    sha256: str = ""


_SCALARS: dict[str, str] = {
    "n_cyl": "-", "V_cyl": "m^3", "p_a": "Pa", "T_a": "K", "r_air": "J/(kg K)", "LHV": "J/kg",
    "eta_m": "-", "rho_c": "kg/m^3", "mu_c": "Pa s", "P_ref": "Pa",
}
_VECTORS: dict[str, tuple[int, str]] = {
    "b_c": (3, "kg/rad (x_rack as fraction of travel)"),
    "a_c": (3, "- (omega in rad/s)"),
    "d_c": (7, "- (omega in rad/s)"),
}


def constants_to_dict(c: Constants, sources: dict[str, str]) -> dict[str, Any]:
    """Constants -> the ``constants`` section of a model file."""
    out: dict[str, Any] = {}
    for k, unit in _SCALARS.items():
        out[k] = {"value": getattr(c, k), "unit": unit, "source": sources.get(k, "")}
    for k, (_, unit) in _VECTORS.items():
        out[k] = {"value": list(getattr(c, k)), "unit": unit, "source": sources.get(k, "")}
    out["a_T"] = {"value": {a: list(row) for a, row in zip(TEMP_ORDER, c.a_T)},
                  "unit": "K (a_c4..a_c8 of eq. 10; a_c8 = 0 fixes the redundant constant)",
                  "source": sources.get("a_T", "")}
    for name in ("filter", "feed"):
        pipe: Pipe = getattr(c, name)
        out[name] = {"length": {"value": pipe.length, "unit": "m"},
                     "diameter": {"value": pipe.diameter, "unit": "m"},
                     "b": {"value": list(pipe.b), "unit": "m^3/rad (feed pump volume per radian)"},
                     "source": sources.get(name, "")}
    return out


def model_to_dict(m: ModelFile) -> dict[str, Any]:
    """A ModelFile -> plain data for YAML."""
    return {
        "schema_version": SCHEMA_VERSION,
        "kind": KIND,
        "name": m.name,
        "constants": constants_to_dict(m.constants, m.sources),
        "noise": {ch: {"std": s.std, "bias": s.bias} for ch, s in m.noise.items()},
        "correlation": {"channels": list(m.correlation_channels),
                        "matrix": np.round(m.correlation, 4).tolist()},
        "sensors": {"noise_std": dict(m.sensors.noise_std),
                    "power_noise_rel": m.sensors.power_noise_rel,
                    "temperature_tau_s": m.sensors.temperature_tau_s,
                    "probe_bias_std": m.sensors.probe_bias_std},
        "operating_range": {"engine_speed": list(m.operating_range.engine_speed),
                            "rack_position": list(m.operating_range.rack_position),
                            "idle_speed": m.operating_range.idle_speed,
                            "envelope": {
                                "engine_speed": [round(v, 3) for v in m.operating_range.envelope_speed],
                                "rack_min": [round(v, 3) for v in m.operating_range.envelope_rack_min],
                                "rack_max": [round(v, 3) for v in m.operating_range.envelope_rack_max]}},
        "provenance": m.provenance,
    }


def dump_model(m: ModelFile, header: str = "") -> str:
    text = dump_yaml(model_to_dict(m))
    return (header if header.endswith("\n") or not header else header + "\n") + text


class _Reader:
    """Walks a loaded model YAML and reports ``file:line: key.path: what`` errors."""

    def __init__(self, path: str):
        self.path = path

    def fail(self, container, key, keypath: str, what: str) -> ModelError:
        return ModelError(f"{self.path}:{line_of(container, key)}: {keypath}: {what}")

    def get(self, d, key: str, keypath: str):
        if not isinstance(d, dict):
            raise self.fail(d, None, keypath, f"expected a mapping, got {type(d).__name__}")
        if key not in d:
            raise self.fail(d, None, f"{keypath}.{key}".lstrip("."), "missing")
        return d[key]

    def number(self, d, key: str, keypath: str, lo=None, hi=None) -> float:
        v = self.get(d, key, keypath)
        return require_number(v, where=f"{self.path}:{line_of(d, key)}: {keypath}.{key}".replace(": .", ": "),
                              error=ModelError, lo=lo, hi=hi)

    def vector(self, d, key: str, keypath: str, n: int) -> tuple[float, ...]:
        v = self.get(d, key, keypath)
        if not isinstance(v, list) or len(v) != n:
            raise self.fail(d, key, f"{keypath}.{key}", f"expected a list of {n} numbers")
        return tuple(require_number(x, where=f"{self.path}:{line_of(v, i)}: {keypath}.{key}[{i}]",
                                    error=ModelError) for i, x in enumerate(v))

    def value(self, d, key: str, keypath: str, lo=None, hi=None) -> float:
        entry = self.get(d, key, keypath)
        return self.number(entry, "value", f"{keypath}.{key}", lo, hi)

    def value_vector(self, d, key: str, keypath: str, n: int) -> tuple[float, ...]:
        entry = self.get(d, key, keypath)
        return self.vector(entry, "value", f"{keypath}.{key}", n)


def constants_from_dict(data: dict, r: _Reader, keypath: str = "constants") -> tuple[Constants, dict]:
    sources = {}
    scal = {}
    for k in _SCALARS:
        lo = None if k == "P_ref" else 0.0
        scal[k] = r.value(data, k, keypath, lo=lo)
        if isinstance(data[k], dict):
            sources[k] = str(data[k].get("source", ""))
    vec = {k: r.value_vector(data, k, keypath, n) for k, (n, _) in _VECTORS.items()}
    aT_entry = r.get(data, "a_T", keypath)
    aT_val = r.get(aT_entry, "value", f"{keypath}.a_T")
    rows = []
    for a in TEMP_ORDER:
        rows.append(r.vector(aT_val, a, f"{keypath}.a_T.value", 5))
    pipes = {}
    for name in ("filter", "feed"):
        p = r.get(data, name, keypath)
        pipes[name] = Pipe(length=r.value(p, "length", f"{keypath}.{name}", lo=1e-9),
                           diameter=r.value(p, "diameter", f"{keypath}.{name}", lo=1e-9),
                           b=r.value_vector(p, "b", f"{keypath}.{name}", 3))
        sources[name] = str(p.get("source", ""))
    for k in list(_VECTORS) + ["a_T"]:
        if isinstance(data.get(k), dict):
            sources[k] = str(data[k].get("source", ""))
    n_cyl = scal.pop("n_cyl")
    if n_cyl != 6:
        raise r.fail(data, "n_cyl", f"{keypath}.n_cyl", f"{n_cyl:g} cylinders; this model has 6")
    c = Constants(n_cyl=6, **scal, **vec, a_T=tuple(rows), filter=pipes["filter"],
                  feed=pipes["feed"])
    return c, sources


_TOP_KEYS = {"schema_version", "kind", "name", "description", "constants", "noise",
             "correlation", "sensors", "operating_range", "provenance"}


def load_model(path: str | Path) -> ModelFile:
    """Load and validate a model file.

    Raises
    ------
    ModelError
        With ``file:line: key.path: what was wrong`` for any problem.
    """
    path = str(path)
    data = load_yaml(path, error=ModelError)
    r = _Reader(path)
    if not isinstance(data, LineDict):
        raise ModelError(f"{path}:1: expected a mapping at the top level of a model file")
    unknown = set(data) - _TOP_KEYS
    if unknown:
        k = sorted(unknown)[0]
        raise r.fail(data, k, k, f"unknown key; expected one of {', '.join(sorted(_TOP_KEYS))}")
    if data.get("kind") != KIND:
        raise r.fail(data, "kind", "kind", f"expected '{KIND}' (is this a model file?)")
    ver = r.number(data, "schema_version", "")
    if ver != SCHEMA_VERSION:
        raise r.fail(data, "schema_version", "schema_version",
                     f"version {ver:g} not supported; expected {SCHEMA_VERSION}")
    constants, sources = constants_from_dict(r.get(data, "constants", ""), r)

    noise_d = r.get(data, "noise", "")
    noise = {}
    for ch in ESTIMATED + ("fuel_filter_dp",):
        entry = r.get(noise_d, ch, "noise")
        noise[ch] = NoiseStats(std=r.number(entry, "std", f"noise.{ch}", lo=1e-12),
                               bias=r.number(entry, "bias", f"noise.{ch}"))
    for ch in noise_d:
        if ch not in RESIDUAL_CHANNELS:
            raise r.fail(noise_d, ch, f"noise.{ch}", "unknown channel")

    corr_d = r.get(data, "correlation", "")
    chans = r.get(corr_d, "channels", "correlation")
    if not isinstance(chans, list) or any(c not in ESTIMATED for c in chans) or len(set(chans)) != len(chans):
        raise r.fail(corr_d, "channels", "correlation.channels",
                     "expected a list of distinct estimated channel ids")
    mat = r.get(corr_d, "matrix", "correlation")
    try:
        M = np.asarray(mat, dtype=float)
    except (TypeError, ValueError) as exc:
        raise r.fail(corr_d, "matrix", "correlation.matrix", "expected a matrix of numbers") from exc
    if M.shape != (len(chans), len(chans)) or not np.all(np.isfinite(M)):
        raise r.fail(corr_d, "matrix", "correlation.matrix",
                     f"expected a finite {len(chans)}x{len(chans)} matrix")

    s = r.get(data, "sensors", "")
    ns = r.get(s, "noise_std", "sensors")
    noise_std = {}
    for ch in ns:
        if ch not in ESTIMATED + ("engine_speed", "rack_position"):
            raise r.fail(ns, ch, f"sensors.noise_std.{ch}", "unknown channel")
        noise_std[ch] = r.number(ns, ch, "sensors.noise_std", lo=0.0)
    sensors = SensorSpec(noise_std=noise_std,
                         power_noise_rel=r.number(s, "power_noise_rel", "sensors", lo=0.0),
                         temperature_tau_s=r.number(s, "temperature_tau_s", "sensors", lo=0.0),
                         probe_bias_std=r.number(s, "probe_bias_std", "sensors", lo=0.0)
                         if "probe_bias_std" in s else 0.0)
    o = r.get(data, "operating_range", "")
    env = {"engine_speed": (), "rack_min": (), "rack_max": ()}
    if "envelope" in o:
        e = r.get(o, "envelope", "operating_range")
        k = len(r.get(e, "engine_speed", "operating_range.envelope") or [])
        env = {key: r.vector(e, key, "operating_range.envelope", k)
               for key in ("engine_speed", "rack_min", "rack_max")}
        if k and (k < 2 or np.any(np.diff(env["engine_speed"]) <= 0)):
            raise r.fail(e, "engine_speed", "operating_range.envelope.engine_speed",
                         "expected at least 2 increasing speeds")
    rng = OperatingRange(engine_speed=r.vector(o, "engine_speed", "operating_range", 2),
                         rack_position=r.vector(o, "rack_position", "operating_range", 2),
                         idle_speed=r.number(o, "idle_speed", "operating_range", lo=0.0),
                         envelope_speed=env["engine_speed"], envelope_rack_min=env["rack_min"],
                         envelope_rack_max=env["rack_max"])
    prov = r.get(data, "provenance", "")
    if not isinstance(prov, dict):
        raise r.fail(data, "provenance", "provenance", "expected a mapping")
    name = str(data.get("name", Path(path).stem))
    return ModelFile(name=name, constants=constants, noise=noise, correlation_channels=tuple(chans),
                     correlation=M, sensors=sensors, operating_range=rng,
                     provenance=to_plain(prov), sources=sources, path=path,
                     sha256=sha256_file(path))

