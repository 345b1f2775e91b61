"""Model files (YAML): the constants of eq. (1)-(14), the grey-box correction, the residual
uncertainty, the operating range and provenance.

A model file is what ``identify`` writes and what every command reads (the shipped reference
engine is the default). Every constant carries its unit and where it came from. Sections:

* ``rated``: the rated point (speed, power) the propeller law and the fuel anchor refer to;
* ``inputs``: the measured inputs the model was identified with (speed and rack, and the
  charge-air channels when the healthy data had them), and ``charge_air``: what to use when a
  model identified with charge air meets data without it (a boost map over speed and rack and
  the mean charge-air temperature of the healthy data);
* ``constants``: eq. (1)-(14);
* ``correction`` (optional): the grey-box residual correction (:mod:`fdi_expert.model.correction`);
* ``noise`` and ``correlation``: the healthy residual of a single sample per channel (std and
  bias, correction applied) and its correlation, for snapshots;
* ``uncertainty`` (optional): the fast and slow parts of the residual and the autocorrelation
  of the fast part (:mod:`fdi_expert.model.uncertainty`), for the monitor's memories;
* ``sensors``: noise and dynamics for simulation, the thermocouple time constants (or the
  range they may lie in, where the healthy data could not show them);
* ``operating_range``: where the constants were identified (speed, rack envelope, charge air);
* ``provenance``.

Version 1 files (without ``rated``, ``inputs``, ``correction``, ``uncertainty``) still load.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..arrays import const_array, nan0
from ..channels import (
    CHARGE_AIR,
    ESTIMATED,
    INPUTS,
    RESIDUAL_CHANNELS,
    TEMPERATURES,
    from_si,
    to_si,
)
from ..core.files import sha256_file
from ..core.validate import Node
from ..core.yamlio import dump_yaml, load_yaml, to_plain
from ..errors import ModelError
from .correction import FADE_SCALE, ChannelCorrection, Correction, Polynomial, Support
from .equations import TEMP_ORDER, Constants, Pipe, evaluate
from .uncertainty import (
    SHAPES,
    WANDER_SHARED,
    ChannelUncertainty,
    Uncertainty,
    default_wander,
)

SCHEMA_VERSION = 2
READS_VERSIONS = (1, 2)
KIND = "fdi-expert-model"

INSIDE_MARGIN_RPM = 100.0
INSIDE_MARGIN_RACK = 10.0
INSIDE_MARGIN_CHARGE_AIR = 4.0      # fade scales (0.8 bar, 20 K) beyond the identified range


@dataclass(frozen=True, slots=True)
class NoiseStats:
    """Healthy residual statistics of one channel for a single sample (edge units)."""

    std: float
    bias: float


@dataclass(frozen=True, slots=True)
class SensorSpec:
    """Sensor noise and dynamics (edge units, seconds). ``temperature_tau_s`` is the
    thermocouples' time constant; ``thermocouple_tau_s`` the identified one of each probe,
    where known (probes differ); ``thermocouple_tau_range_s`` (lowest, highest), where the
    data a model was identified on could not show the probes' time constants (a logbook, a
    historian's means): each probe may lie anywhere in it, and the monitor reads the
    temperatures against the estimates through both ends (:mod:`fdi_expert.monitor.stages`)."""

    noise_std: dict[str, float]
    power_noise_rel: float
    temperature_tau_s: float
    probe_bias_std: float = 0.0
    thermocouple_tau_s: Mapping[str, float] = field(default_factory=dict)
    thermocouple_tau_range_s: tuple[float, float] | None = None

    def tau_of(self, channel: str) -> float:
        """The time constant of one thermocouple (s)."""
        return float(self.thermocouple_tau_s.get(channel, self.temperature_tau_s))


@dataclass(frozen=True, slots=True)
class RatedPoint:
    """The rated point: the propeller law is P = power (n / speed)^3."""

    engine_speed: float = 1800.0       # rpm
    engine_power: float = 331.0        # kW


@dataclass(frozen=True, slots=True)
class ChargeAirFallback:
    """What a model identified with charge air uses when a sample has none: the boost (bar
    gauge) as a polynomial of speed and rack, and the mean charge-air temperature (°C)."""

    pressure: Polynomial
    temp: float


@dataclass(frozen=True, slots=True)
class OperatingRange:
    """The region the constants were identified on (edge units).

    ``envelope`` is a table over speed (rpm) of the lowest and highest rack (%) seen: outside it
    the polynomials of eq. (5), (8) and (10) extrapolate and estimates are not to be trusted.
    ``charge_air`` holds the (lowest, highest) charge-air pressure and temperature seen, when
    the model was identified with them.
    """

    engine_speed: tuple[float, float]
    rack_position: tuple[float, float]
    idle_speed: float
    envelope_speed: tuple[float, ...] = ()
    envelope_rack_min: tuple[float, ...] = ()
    envelope_rack_max: tuple[float, ...] = ()
    charge_air: Mapping[str, tuple[float, float]] = field(default_factory=dict)

    def rack_limits(self, engine_speed: Any) -> tuple[np.ndarray, np.ndarray]:
        """(lowest, highest) rack (%) of the envelope at the given speed(s)."""
        if not self.envelope_speed:
            return (np.full(np.shape(engine_speed), self.rack_position[0]),
                    np.full(np.shape(engine_speed), self.rack_position[1]))
        xp = const_array(self.envelope_speed)
        return (np.interp(engine_speed, xp, const_array(self.envelope_rack_min)),
                np.interp(engine_speed, xp, const_array(self.envelope_rack_max)))

    def distance(self, inputs: Mapping[str, Any]) -> np.ndarray:
        """How far outside the envelope each point lies, in fade scales (0 inside)."""
        n = np.asarray(inputs["engine_speed"], dtype=float)
        x = np.asarray(inputs["rack_position"], dtype=float)
        lo, hi = self.rack_limits(n)
        d = np.maximum(np.maximum(self.engine_speed[0] - n, n - self.engine_speed[1]), 0.0) \
            / FADE_SCALE["engine_speed"]
        d = np.maximum(d, np.maximum(np.maximum(lo - x, x - hi), 0.0)
                       / FADE_SCALE["rack_position"])
        for ch, (a, b) in self.charge_air.items():
            if ch in inputs and inputs[ch] is not None:
                v = np.asarray(inputs[ch], dtype=float)
                d = np.maximum(d, nan0(np.maximum(np.maximum(a - v, v - b), 0.0))
                               / FADE_SCALE[ch])
        return d

    def clamp(self, inputs: Mapping[str, Any]) -> dict[str, np.ndarray]:
        """The nearest point of the envelope to each point (speed into its range, rack into the
        band at that speed, charge air into its range)."""
        n = np.clip(np.asarray(inputs["engine_speed"], dtype=float), *self.engine_speed)
        lo, hi = self.rack_limits(n)
        out = {"engine_speed": n,
               "rack_position": np.clip(np.asarray(inputs["rack_position"], dtype=float), lo, hi)}
        for ch in inputs:
            if ch in self.charge_air:
                a, b = self.charge_air[ch]
                out[ch] = np.clip(np.asarray(inputs[ch], dtype=float), a, b)
            elif ch not in out:
                out[ch] = np.asarray(inputs[ch], dtype=float)
        return out

    def inside(self, engine_speed: Any, rack_position: Any, margin_rpm: float = INSIDE_MARGIN_RPM,
               margin_rack: float = INSIDE_MARGIN_RACK,
               charge_air: Mapping[str, Any] | None = None) -> np.ndarray:
        """Boolean array: operating points inside the range, with a margin (beyond it no
        residual can be trusted: indeterminate)."""
        n = np.asarray(engine_speed, dtype=float)
        x = np.asarray(rack_position, dtype=float)
        lo, hi = self.rack_limits(n)
        ok = ((n >= self.engine_speed[0] - margin_rpm) & (n <= self.engine_speed[1] + margin_rpm)
              & (x >= lo - margin_rack) & (x <= hi + margin_rack))
        for ch, (a, b) in self.charge_air.items():
            if charge_air and charge_air.get(ch) is not None:
                v = np.asarray(charge_air[ch], dtype=float)
                m = INSIDE_MARGIN_CHARGE_AIR * FADE_SCALE[ch]
                ok = ok & ~((v < a - m) | (v > b + m))          # NaN: not logged, no verdict
        return ok

    def describe(self, engine_speed: float) -> str:
        """The range in words, for messages: '600..1900 rpm, rack 49..80 % at 1500 rpm'."""
        lo, hi = self.rack_limits(np.array([engine_speed]))
        return (f"{self.engine_speed[0]:g}..{self.engine_speed[1]:g} rpm, rack "
                f"{float(lo[0]):.0f}..{float(hi[0]):.0f} % at {engine_speed:g} rpm")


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
    rated: RatedPoint = RatedPoint()
    inputs: tuple[str, ...] = INPUTS
    charge_air: ChargeAirFallback | None = None
    correction: Correction | None = None
    uncertainty: Uncertainty | None = None
    support: Support | None = None

    @property
    def uses_charge_air(self) -> bool:
        return all(ch in self.inputs for ch in CHARGE_AIR)


_SCALARS: dict[str, str] = {
    "n_cyl": "-", "V_cyl": "m^3", "p_a": "Pa", "T_a": "K", "r_air": "J/(kg K)", "LHV": "J/kg",
    "eta_m": "-", "rho_c": "kg/m^3", "mu_c": "Pa s", "P_ref": "Pa",
}
_PLAUSIBLE: dict[str, tuple[float, float]] = {
    # wide enough for any Diesel (a two-stroke's 2 m^3 cylinder, heavy fuel's viscosity) and
    # for what identification fits (the fictive pipes), narrow enough that an edited value
    # mistyped by orders of magnitude (1.0e+300) is refused by name instead of overflowing the
    # equations: (lowest, highest), SI as in _SCALARS; P_ref is gauge and may be below 0
    "V_cyl": (1e-5, 5.0), "p_a": (5e4, 1e7), "T_a": (200.0, 600.0), "r_air": (200.0, 400.0),
    "LHV": (5e6, 1.5e8), "eta_m": (0.05, 1.0), "rho_c": (300.0, 1500.0), "mu_c": (1e-5, 10.0),
    "P_ref": (-1e5, 1e7),
}
_PIPE_PLAUSIBLE: dict[str, tuple[float, float]] = {"length": (1e-6, 1e6), "diameter": (1e-5, 10.0)}
_OUTPUT_LIMIT = 1e6
"""The largest magnitude a model's estimate may have in edge units anywhere in its operating
range (kW, bar, °C): beyond it a constant is absurd, however finite. It bounds, too, what a
model file gives in edge units (noise, bias, the uncertainty's parts, polynomial coefficients):
a std of 1.0e+300 is a typing slip, and its square would overflow in every diagnosis."""

_VECTORS: dict[str, tuple[int, str]] = {
    "b_c": (3, "kg/rad (x_rack as fraction of travel)"),
    "a_c": (3, "- (omega in rad/s)"),
    "d_c": (7, "- (omega in rad/s)"),
}


# -- writing ---------------------------------------------------------------------------------

def constants_to_dict(c: Constants, sources: Mapping[str, str]) -> dict[str, Any]:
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


def _matrix(channels: tuple[str, ...], M: np.ndarray) -> dict[str, Any]:
    return {"channels": list(channels), "matrix": np.round(M, 4).tolist()}


def model_to_dict(m: ModelFile) -> dict[str, Any]:
    """A ModelFile -> plain data for YAML."""
    rng = m.operating_range
    out: dict[str, Any] = {
        "schema_version": SCHEMA_VERSION,
        "kind": KIND,
        "name": m.name,
        "rated": {"engine_speed": m.rated.engine_speed, "engine_power": m.rated.engine_power},
        "inputs": list(m.inputs),
    }
    if m.charge_air is not None:
        out["charge_air"] = {"pressure": {"features": list(m.charge_air.pressure.features),
                                          "center": list(m.charge_air.pressure.center),
                                          "scale": list(m.charge_air.pressure.scale),
                                          **m.charge_air.pressure.to_dict()},
                             "temp": m.charge_air.temp}
    out["constants"] = constants_to_dict(m.constants, m.sources)
    if m.correction is not None:
        cr = m.correction
        out["correction"] = {
            "features": list(cr.features), "center": list(cr.center), "scale": list(cr.scale),
            "channels": {ch: {"degree": c.poly.degree, "alpha": c.alpha,
                              "rms_before": c.rms_before, "rms_after": c.rms_after,
                              **c.poly.to_dict()} for ch, c in cr.channels.items()}}
    out["noise"] = {ch: {"std": s.std, "bias": s.bias} for ch, s in m.noise.items()}
    out["correlation"] = _matrix(m.correlation_channels, m.correlation)
    if m.uncertainty is not None:
        u = m.uncertainty
        out["uncertainty"] = {
            "period_s": u.period_s, "shape": u.shape, "averaging_s": u.averaging_s,
            "wander_shared": u.wander_shared,
            "channels": {ch: {"fast": cu.fast, "slow": cu.slow, "growth": cu.growth,
                              "acf": list(cu.acf), "wander": cu.wander,
                              "wander_measured": cu.wander_measured,
                              "noise_measured": cu.noise_measured}
                         for ch, cu in u.channels.items()},
            "correlation_fast": _matrix(u.order, u.corr_fast),
            "correlation_slow": _matrix(u.order, u.corr_slow)}
    if m.support is not None:
        out["support"] = {"features": list(m.support.features),
                          "unit": "fade scales: 100 rpm, 5 % rack, 0.2 bar, 5 K",
                          "points": np.round(m.support.points, 3).tolist()}
    out["sensors"] = {"noise_std": dict(m.sensors.noise_std),
                      "power_noise_rel": m.sensors.power_noise_rel,
                      "temperature_tau_s": m.sensors.temperature_tau_s,
                      "probe_bias_std": m.sensors.probe_bias_std,
                      **({"thermocouple_tau_s": dict(m.sensors.thermocouple_tau_s)}
                         if m.sensors.thermocouple_tau_s else {}),
                      **({"thermocouple_tau_range_s": list(m.sensors.thermocouple_tau_range_s)}
                         if m.sensors.thermocouple_tau_range_s is not None else {})}
    out["operating_range"] = {
        "engine_speed": list(rng.engine_speed), "rack_position": list(rng.rack_position),
        "idle_speed": rng.idle_speed,
        "envelope": {"engine_speed": [round(v, 3) for v in rng.envelope_speed],
                     "rack_min": [round(v, 3) for v in rng.envelope_rack_min],
                     "rack_max": [round(v, 3) for v in rng.envelope_rack_max]},
        **{ch: list(v) for ch, v in rng.charge_air.items()}}
    out["provenance"] = m.provenance
    return out


def dump_model(m: ModelFile, header: str = "") -> str:
    text = dump_yaml(model_to_dict(m))
    return (header if header.endswith("\n") or not header else header + "\n") + text


# -- reading ---------------------------------------------------------------------------------

def _value(node: Node, key: str, **bounds: Any) -> float:
    return node.child(key).mapping({"value", "unit", "source"}).number("value", **bounds)


def _value_vector(node: Node, key: str, n: int) -> tuple[float, ...]:
    return node.child(key).mapping({"value", "unit", "source"}).numbers("value", n=n)


def _source(node: Node, key: str) -> str:
    v = node.child(key).get("source", "")
    return str(v) if v is not None else ""


def _constants(node: Node) -> tuple[Constants, dict[str, str]]:
    node.mapping(set(_SCALARS) | set(_VECTORS) | {"a_T", "filter", "feed"},
                 required=set(_SCALARS) | set(_VECTORS) | {"a_T", "filter", "feed"})
    sources: dict[str, str] = {}
    scal: dict[str, float] = {}
    for k in _SCALARS:
        lo, hi = _PLAUSIBLE.get(k, (None, None))         # n_cyl: checked below
        scal[k] = (_value(node, k, lo=lo, hi=hi) if k == "P_ref"
                   else _value(node, k, positive=True, lo=lo, hi=hi))
        sources[k] = _source(node, k)
    vec = {k: _value_vector(node, k, n) for k, (n, _) in _VECTORS.items()}
    for k in list(_VECTORS) + ["a_T"]:
        sources[k] = _source(node, k)
    a_t = node.child("a_T").mapping({"value", "unit", "source"}).child("value") \
        .mapping(set(TEMP_ORDER), required=TEMP_ORDER)
    rows = tuple(a_t.numbers(a, n=5) for a in TEMP_ORDER)
    pipes = {}
    for name in ("filter", "feed"):
        p = node.child(name).mapping({"length", "diameter", "b", "source"},
                                      required=("length", "diameter", "b"))
        pipes[name] = Pipe(length=_value(p, "length", positive=True,
                                         lo=_PIPE_PLAUSIBLE["length"][0],
                                         hi=_PIPE_PLAUSIBLE["length"][1]),
                           diameter=_value(p, "diameter", positive=True,
                                           lo=_PIPE_PLAUSIBLE["diameter"][0],
                                           hi=_PIPE_PLAUSIBLE["diameter"][1]),
                           b=_value_vector(p, "b", 3))       # type: ignore[arg-type]
        sources[name] = _source(node, name)
    n_cyl = scal.pop("n_cyl")
    if n_cyl != 6:
        raise node.child("n_cyl").fail(f"{n_cyl:g} cylinders; this model has 6")
    c = Constants(n_cyl=6, **scal, **vec, a_T=rows, filter=pipes["filter"],   # type: ignore[arg-type]
                  feed=pipes["feed"])
    return c, sources


def _estimates_at(c: Constants, speed: np.ndarray, rack: np.ndarray) -> dict[str, np.ndarray]:
    """The equations' power, fuel pressures and temperatures (edge units) at the points given;
    an overflow is NaN (no warning: the caller judges what it got)."""
    with np.errstate(all="ignore"):
        try:
            out = evaluate(c, to_si("engine_speed", speed), to_si("rack_position", rack))
        except (OverflowError, ZeroDivisionError, ValueError):
            return {"engine_power": np.full(speed.shape, np.nan)}
        T = from_si(TEMPERATURES[0], out.T)            # columns in TEMP_ORDER
        return {"engine_power": from_si("engine_power", out.Po_eng),
                "fuel_filter_inlet_pressure": from_si("fuel_filter_inlet_pressure", out.P_efc),
                "pump_inlet_pressure": from_si("pump_inlet_pressure", out.P_epi),
                **{ch: T[:, k] for k, ch in enumerate(TEMPERATURES)}}


def _absurd(est: Mapping[str, np.ndarray]) -> tuple[str, int] | None:
    """(channel, point) of the first estimate that is not finite or beyond _OUTPUT_LIMIT."""
    for ch, v in est.items():
        bad = ~(np.abs(v) <= _OUTPUT_LIMIT)
        if bad.any():
            return ch, int(np.argmax(bad))
    return None


def _check_estimates(node: Node, c: Constants, rng: OperatingRange) -> None:
    """Refuse constants that make the equations absurd inside the operating range.

    Each constant is checked against a plausible range where it is read; polynomial
    coefficients (b_c, a_c, d_c, a_T, the pipes' b) have none of their own, and a finite value
    of each may still overflow the equations (an edited 1.0e+300). The equations are evaluated
    on a grid of the operating range (speed, and the envelope's rack at each speed): an
    estimate not finite or beyond any engine's (|value| > 1e6 kW, bar, °C) is refused with one
    line naming the constant, found by putting back the shipped reference engine's value of
    each constant in turn (the one that mends it), instead of overflow warnings and a traceback
    at the first diagnosis."""
    speed = np.repeat(np.linspace(rng.engine_speed[0], rng.engine_speed[1], 9), 9)
    lo, hi = rng.rack_limits(speed)
    share = np.tile(np.linspace(0.0, 1.0, 9), 9)
    rack = lo + share * (hi - lo)
    bad = _absurd(_estimates_at(c, speed, rack))
    if bad is None:
        return
    ch, i = bad
    where = (f"a non-finite or absurd {ch} at {speed[i]:g} rpm, rack {rack[i]:.0f} % (inside "
             "the operating range)")
    from ..resources import shipped
    ref = load_model(shipped("models/reference-engine.yaml")).constants
    for f in ("V_cyl", "p_a", "T_a", "r_air", "LHV", "eta_m", "rho_c", "mu_c", "P_ref", "b_c",
              "a_c", "d_c", "a_T", "filter", "feed"):
        if _absurd(_estimates_at(replace(c, **{f: getattr(ref, f)}), speed, rack)) is None:
            raise node.child(f).fail(f"this constant gives {where}; expected a physically "
                                     "plausible value (check its unit and exponent)")
    raise node.fail(f"the constants give {where}; expected physically plausible constants "
                    "(check their units and exponents)")


def _tau_range(s: Node) -> tuple[float, float] | None:
    """The sensors' ``thermocouple_tau_range_s``: [lowest, highest] s, 0 < lowest <= highest."""
    if not s.has("thermocouple_tau_range_s"):
        return None
    lo, hi = s.numbers("thermocouple_tau_range_s", n=2, lo=0.0, hi=600.0)
    if not 0.0 < lo <= hi:
        raise s.child("thermocouple_tau_range_s").fail(
            "expected [lowest, highest] time constants (s) with 0 < lowest <= highest")
    return (lo, hi)


def _channel_matrix(node: Node, allowed: tuple[str, ...]) -> tuple[tuple[str, ...], np.ndarray]:
    node.mapping({"channels", "matrix"}, required=("channels", "matrix"))
    chans = node.child("channels")
    names = chans.value
    if not isinstance(names, list) or any(c not in allowed for c in names) \
            or len(set(names)) != len(names):
        raise chans.fail("expected a list of distinct estimated channel ids")
    rows = node.list("matrix")
    if len(rows) != len(names):
        raise node.child("matrix").fail(f"expected {len(names)} rows, got {len(rows)}")
    M = np.array([r.numbers(n=len(names), lo=-1.0, hi=1.0) for r in rows])
    return tuple(names), M


def _polynomial(node: Node, features: tuple[str, ...], center: tuple[float, ...],
                scale: tuple[float, ...]) -> Polynomial:
    powers = tuple(tuple(int(v) for v in p.numbers(n=len(features), lo=0, hi=6, min_items=0))
                   for p in node.list("powers", min_items=1))
    coef = node.numbers("coef", n=len(powers), lo=-_OUTPUT_LIMIT, hi=_OUTPUT_LIMIT)
    return Polynomial(features, center, scale, powers, coef)


def _features(node: Node) -> tuple[tuple[str, ...], tuple[float, ...], tuple[float, ...]]:
    f = node.child("features")
    names = f.value
    if not isinstance(names, list) or not names or any(not isinstance(n, str)
                                                      or n not in FADE_SCALE for n in names):
        raise f.fail(f"expected a list of inputs among {', '.join(FADE_SCALE)}")
    center = node.numbers("center", n=len(names))
    scale = node.numbers("scale", n=len(names), positive=True)
    return tuple(names), center, scale


def _correction(node: Node) -> Correction:
    node.mapping({"features", "center", "scale", "channels"},
                 required=("features", "center", "scale", "channels"))
    feats, center, scale = _features(node)
    chans: dict[str, ChannelCorrection] = {}
    for ch, cn in node.child("channels").items():
        if ch not in ESTIMATED:
            raise cn.fail("unknown channel; expected an estimated channel id")
        cn.mapping({"degree", "alpha", "rms_before", "rms_after", "powers", "coef"},
                   required=("powers", "coef"))
        chans[ch] = ChannelCorrection(ch, _polynomial(cn, feats, center, scale),
                                      cn.number("alpha", lo=0.0, default=0.0),
                                      cn.number("rms_before", lo=0.0, default=float("nan")),
                                      cn.number("rms_after", lo=0.0, default=float("nan")))
    return Correction(feats, center, scale, chans)


def _uncertainty(node: Node) -> Uncertainty:
    node.mapping({"period_s", "channels", "correlation_fast", "correlation_slow", "shape",
                  "averaging_s", "wander_shared"},
                 required=("period_s", "channels", "correlation_fast", "correlation_slow"))
    chans: dict[str, ChannelUncertainty] = {}
    for ch, cn in node.child("channels").items():
        if ch not in ESTIMATED:
            raise cn.fail("unknown channel; expected an estimated channel id")
        cn.mapping({"fast", "slow", "growth", "acf", "wander", "wander_measured",
                    "noise_measured"}, required=("fast", "slow"))
        # a file written before the wander was measured: the conservative default
        measured = cn.flag("wander_measured", default=False)
        chans[ch] = ChannelUncertainty(
            cn.number("fast", positive=True, hi=_OUTPUT_LIMIT),
            cn.number("slow", lo=0.0, hi=_OUTPUT_LIMIT),
            cn.numbers("acf", lo=-1.0, hi=1.0, min_items=0, default=()),
            cn.number("growth", lo=0.0, hi=_OUTPUT_LIMIT, default=0.0),
            cn.number("wander", lo=0.0, hi=_OUTPUT_LIMIT, default=default_wander(ch)), measured,
            cn.flag("noise_measured", default=True))
    order_f, Rf = _channel_matrix(node.child("correlation_fast"), ESTIMATED)
    order_s, Rs = _channel_matrix(node.child("correlation_slow"), ESTIMATED)
    if order_f != order_s or set(order_f) != set(chans):
        raise node.child("correlation_slow").fail("expected the channels of 'channels', in the "
                                                  "order of correlation_fast")
    return Uncertainty(node.number("period_s", lo=1e-3, hi=3600), chans, order_f, Rf, Rs,
                       node.choice("shape", SHAPES, default="samples"),
                       node.number("averaging_s", lo=0.0, hi=86400.0, default=0.0),
                       node.number("wander_shared", lo=0.0, hi=0.95, default=WANDER_SHARED))


_TOP = {"schema_version", "kind", "name", "description", "rated", "inputs", "charge_air",
        "constants", "correction", "noise", "correlation", "uncertainty", "support", "sensors",
        "operating_range", "provenance"}


def _support(node: Node) -> Support:
    node.mapping({"features", "unit", "points"}, required=("features", "points"))
    f = node.child("features")
    names = f.value
    if not isinstance(names, list) or not names or any(not isinstance(n, str)
                                                      or n not in FADE_SCALE for n in names):
        raise f.fail(f"expected a list of inputs among {', '.join(FADE_SCALE)}")
    pts = [p.numbers(n=len(names), lo=-_OUTPUT_LIMIT, hi=_OUTPUT_LIMIT)
           for p in node.list("points", min_items=1)]
    return Support(tuple(names), np.array(pts, dtype=float))


def load_model(path: str | Path) -> ModelFile:
    """Load and validate a model file.

    Raises
    ------
    ModelError
        With ``file:line: key.path: what was wrong`` for any problem.
    """
    path = str(path)
    root = Node.root(load_yaml(path, error=ModelError), source=path, error=ModelError)
    root.mapping(_TOP, required=("schema_version", "kind", "constants", "noise", "correlation",
                                 "sensors", "operating_range", "provenance"))
    root.kind(KIND, what="a model file")
    version = root.integer("schema_version")
    if version not in READS_VERSIONS:
        raise root.child("schema_version").fail(
            f"version {version} is not supported; expected one of "
            f"{', '.join(map(str, READS_VERSIONS))}")
    constants, sources = _constants(root.child("constants"))

    rated = RatedPoint()
    if root.has("rated"):
        r = root.child("rated").mapping({"engine_speed", "engine_power"},
                                        required=("engine_speed", "engine_power"))
        rated = RatedPoint(r.number("engine_speed", lo=100.0, hi=5000.0),
                           r.number("engine_power", lo=1.0, hi=1e5))
    inputs = INPUTS
    if root.has("inputs"):
        inp = root.child("inputs")
        given = inp.value
        if not isinstance(given, list) or given[:2] != list(INPUTS) or \
                any(ch not in INPUTS + CHARGE_AIR for ch in given) or len(set(given)) != len(given) \
                or (len(given) > 2 and sorted(given[2:]) != sorted(CHARGE_AIR)):
            raise inp.fail("expected [engine_speed, rack_position] or [engine_speed, "
                           "rack_position, charge_air_pressure, charge_air_temp]")
        inputs = tuple(given)
    charge_air = None
    if root.has("charge_air"):
        ca = root.child("charge_air").mapping({"pressure", "temp"}, required=("pressure", "temp"))
        pn = ca.child("pressure").mapping({"features", "center", "scale", "powers", "coef"},
                                          required=("features", "center", "scale", "powers",
                                                    "coef"))
        feats, center, scale = _features(pn)
        charge_air = ChargeAirFallback(_polynomial(pn, feats, center, scale),
                                       ca.number("temp", lo=-40.0, hi=120.0))
    if len(inputs) > 2 and charge_air is None:
        raise root.fail("a model identified with the charge-air channels needs a 'charge_air' "
                        "section (what to use when they are not logged)", "inputs")
    correction = _correction(root.child("correction")) if root.has("correction") else None

    noise_n = root.child("noise").mapping(set(RESIDUAL_CHANNELS), required=RESIDUAL_CHANNELS)
    noise = {ch: NoiseStats(std=noise_n.child(ch).mapping({"std", "bias"}, required=("std", "bias"))
                            .number("std", positive=True, hi=_OUTPUT_LIMIT),
                            bias=noise_n.child(ch).number("bias", lo=-_OUTPUT_LIMIT,
                                                          hi=_OUTPUT_LIMIT))
             for ch in RESIDUAL_CHANNELS}
    chans, M = _channel_matrix(root.child("correlation"), ESTIMATED)
    uncertainty = _uncertainty(root.child("uncertainty")) if root.has("uncertainty") else None
    support = _support(root.child("support")) if root.has("support") else None

    s = root.child("sensors").mapping({"noise_std", "power_noise_rel", "temperature_tau_s",
                                       "probe_bias_std", "thermocouple_tau_s",
                                       "thermocouple_tau_range_s"},
                                      required=("noise_std", "power_noise_rel",
                                                "temperature_tau_s"))
    ns = s.child("noise_std").mapping(set(ESTIMATED + INPUTS + CHARGE_AIR))
    sensors = SensorSpec(noise_std={ch: n.number(lo=0.0, hi=_OUTPUT_LIMIT)
                                    for ch, n in ns.items()},
                         power_noise_rel=s.number("power_noise_rel", lo=0.0, hi=1.0),
                         temperature_tau_s=s.number("temperature_tau_s", lo=0.0, hi=600.0),
                         probe_bias_std=s.number("probe_bias_std", lo=0.0, hi=_OUTPUT_LIMIT,
                                                 default=0.0),
                         thermocouple_tau_s={
                             ch: n.number(lo=0.0, hi=600.0) for ch, n in
                             s.child("thermocouple_tau_s", default={})
                             .mapping(set(TEMPERATURES)).items()},
                         thermocouple_tau_range_s=_tau_range(s))
    o = root.child("operating_range").mapping(
        {"engine_speed", "rack_position", "idle_speed", "envelope", *CHARGE_AIR},
        required=("engine_speed", "rack_position", "idle_speed"))
    env: dict[str, tuple[float, ...]] = {"engine_speed": (), "rack_min": (), "rack_max": ()}
    if o.has("envelope"):
        e = o.child("envelope").mapping(set(env), required=tuple(env))
        k = len(e.numbers("engine_speed", min_items=0))     # a list first: its length rules
        env = {key: e.numbers(key, n=k, min_items=0) for key in env}
        if k and (k < 2 or np.any(np.diff(env["engine_speed"]) <= 0)):
            raise e.child("engine_speed").fail("expected at least 2 increasing speeds")
    ca_seen = {ch: o.numbers(ch, n=2) for ch in CHARGE_AIR if o.has(ch)}
    ca_rng = {ch: (v[0], v[1]) for ch, v in ca_seen.items()}     # exactly two, checked
    for ch, (a, b) in ca_rng.items():
        if b < a:
            raise o.child(ch).fail("expected [lowest, highest]")
    speed = o.numbers("engine_speed", n=2, lo=0.0, hi=5000.0)
    rack = o.numbers("rack_position", n=2, lo=0.0, hi=105.0)
    for key, (a, b) in (("engine_speed", speed), ("rack_position", rack)):
        if b <= a:
            raise o.child(key).fail("expected [lowest, highest] with lowest < highest")
    rng = OperatingRange(engine_speed=(speed[0], speed[1]), rack_position=(rack[0], rack[1]),
                         idle_speed=o.number("idle_speed", lo=0.0, hi=5000.0),
                         envelope_speed=env["engine_speed"], envelope_rack_min=env["rack_min"],
                         envelope_rack_max=env["rack_max"], charge_air=ca_rng)
    _check_estimates(root.child("constants"), constants, rng)
    prov = root.child("provenance").mapping()
    name = root.text("name", default=Path(path).stem)
    return ModelFile(name=name, constants=constants, noise=noise, correlation_channels=chans,
                     correlation=M, sensors=sensors, operating_range=rng,
                     provenance=to_plain(prov.value), sources=sources, path=path,
                     sha256=sha256_file(path), rated=rated, inputs=inputs,
                     charge_air=charge_air, correction=correction, uncertainty=uncertainty,
                     support=support)
