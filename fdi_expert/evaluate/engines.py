"""The engines a campaign measures on, and the model diagnosis uses for each.

A *truth* is an engine that makes data: ``reference`` (the shipped model's own equations),
``unseen`` (the same equations with seeded changes of its constants), ``physics-a`` and
``physics-b`` (engines of other physics, :mod:`.physics`), ``unseen-physics`` (an engine of
other physics drawn per seed), or a model file. Each gives measurements for a profile of speed
and rack, with faults (the paper's variations), operating conditions (engine-room air, sea
water: the intake air) and sensor noise and lag; the engines of other physics also with the
wander of their temperatures (:mod:`.fluctuation`) unless the campaign turns it off.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np

from ..channels import CHARGE_AIR, ESTIMATED, P_AMBIENT_BAR, PAPER_SENSORS, TEMPERATURES
from ..faults import CATALOGUE, FaultSpec, apply
from ..model import EngineModel, load_engine
from ..model.equations import paper_from_reduced, reduced_from_paper
from ..model.faults import faults_variation
from ..model.simulate import add_sensor_noise, first_order_lag, propeller_rack
from .physics import (
    ENGINES,
    Conditions,
    PhysicsEngine,
    at_standstill,
    faults_of,
    still_reads_zero,
    unseen_physics,
    with_wander,
    without_wander,
)

FaultLoad = Sequence[tuple[FaultSpec, Any]]
"""(fault, severity) pairs; a severity is a fraction, a scalar or an array over time. Any kind of
the fault catalogue, several at once; ``P`` is a power-sensor drop by its severity (a symptom
no fault explains)."""


class Truth(Protocol):
    @property
    def name(self) -> str: ...

    def propeller_rack(self, speed: Any) -> np.ndarray: ...

    def measure(self, *, time: np.ndarray, speed: np.ndarray, rack: np.ndarray,
                faults: FaultLoad, conditions: Conditions, rng: np.random.Generator,
                noise: bool = True, lag: bool = True, fleet: bool = False,
                independent: bool = False) -> dict[str, np.ndarray]:
        """Readings for a profile; ``independent``: the rows are snapshots far apart in time
        (stationary draws of anything that wanders), not a series."""


@dataclass(frozen=True, slots=True)
class ModelTruth:
    """An engine that follows a model file's equations (the reference, or one moved from it).

    Its charge air follows the conditions as the physics engines' does, roughly: the
    intercooler passes 88 % of a sea-water change and 17 % of an engine-room one to the
    intake air; its boost is the constant of the model. Its temperatures do not wander (white
    sensor noise only): the figures on these engines are the optimistic ones. At 0 rpm it has
    the values of :func:`~.physics.at_standstill`.
    """

    model: EngineModel
    name: str

    def propeller_rack(self, speed: Any) -> np.ndarray:
        return propeller_rack(self.model, speed)

    def measure(self, *, time: np.ndarray, speed: np.ndarray, rack: np.ndarray,
                faults: FaultLoad, conditions: Conditions, rng: np.random.Generator,
                noise: bool = True, lag: bool = True, fleet: bool = False,
                independent: bool = False) -> dict[str, np.ndarray]:
        c = self.model.constants
        load = list(faults)
        v = faults_variation([f for f in load if CATALOGUE[f[0].fault].variation is not None],
                             speed_coupling=0.0)
        readings = apply("readings", load)
        T_a = c.T_a - 273.15 + 0.88 * (np.asarray(conditions.sea_C, dtype=float) - 20.0) \
            + 0.17 * (np.asarray(conditions.room_C, dtype=float) - 30.0)
        T_a = np.broadcast_to(T_a, speed.shape)
        ca = {"charge_air_pressure": np.full(speed.shape, c.p_a / 1e5 - P_AMBIENT_BAR),
              "charge_air_temp": T_a}
        stopped = np.asarray(speed, dtype=float) <= 0.0
        idle = self.model.file.operating_range.idle_speed
        est = self.model.estimate(engine_speed=np.where(stopped, idle, speed),
                                  rack_position=rack, variation=v, charge_air=ca)
        out = {"engine_speed": speed.copy(), "rack_position": rack.copy(),
               **{ch: np.asarray(est[ch], dtype=float).copy() for ch in ESTIMATED}}
        for ch, m in readings.items():
            out[ch] = out[ch] * np.asarray(m, dtype=float)
        out = at_standstill(out, stopped, room_C=conditions.room_C)
        dt = float(np.median(np.diff(time))) if time.size > 1 else 1.0
        if lag:
            for ch in TEMPERATURES:
                out[ch] = first_order_lag(out[ch], tau_s=self.model.file.sensors.tau_of(ch),
                                          dt_s=dt)
        if noise:
            add_sensor_noise(self.model, out, rng, probe_bias=not fleet)
        stop = at_standstill({"charge_air_pressure": ca["charge_air_pressure"],
                              "charge_air_temp": np.asarray(T_a, dtype=float)}, stopped,
                             room_C=conditions.room_C)
        out["charge_air_pressure"] = stop["charge_air_pressure"] + (
            rng.normal(0.0, 0.01, speed.size) if noise else 0.0)
        out["charge_air_temp"] = stop["charge_air_temp"] + (
            rng.normal(0.0, 0.5, speed.size) if noise else 0.0)
        return still_reads_zero(out, np.asarray(speed, dtype=float))


@dataclass(frozen=True, slots=True)
class PhysicsTruth:
    """An engine of other physics (:mod:`.physics`)."""

    engine: PhysicsEngine

    @property
    def name(self) -> str:
        return self.engine.name

    def propeller_rack(self, speed: Any) -> np.ndarray:
        return self.engine.propeller_rack(speed)

    def measure(self, *, time: np.ndarray, speed: np.ndarray, rack: np.ndarray,
                faults: FaultLoad, conditions: Conditions, rng: np.random.Generator,
                noise: bool = True, lag: bool = True, fleet: bool = False,
                independent: bool = False) -> dict[str, np.ndarray]:
        return self.engine.measure(time=time, speed=speed, rack=rack, conditions=conditions,
                                   faults=faults_of(faults), rng=rng, noise=noise, lag=lag,
                                   independent=independent)


def unseen_engine(model: EngineModel, *, seed: int) -> EngineModel:
    """An engine the team has not seen: the reference's constants moved by seeded amounts."""
    rng = np.random.default_rng(seed)
    c = model.constants
    b1, b2, b3 = c.b_c
    a1, a2, a3 = c.a_c
    red = reduced_from_paper(c.a_T)
    red[:, 0] += rng.uniform(-15, 15, red.shape[0])
    red[:, 1] *= rng.uniform(0.95, 1.05)
    d = np.array(c.d_c) * np.r_[rng.uniform(0.97, 1.03), np.ones(len(c.d_c) - 1)]
    c2 = replace(c, b_c=(b1, b2 * rng.uniform(0.96, 1.04), b3 * rng.uniform(0.96, 1.04)),
                 a_c=(a1 * rng.uniform(0.95, 1.05), a2, a3), d_c=tuple(d),
                 a_T=tuple(map(tuple, paper_from_reduced(red))),
                 filter=replace(c.filter, length=c.filter.length * rng.uniform(0.7, 1.5)),
                 feed=replace(c.feed, length=c.feed.length * rng.uniform(0.7, 1.3)),
                 P_ref=c.P_ref * rng.uniform(0.9, 1.2))
    return EngineModel(replace(model.file, constants=c2, name=f"unseen-{seed}"))


def truth_engine(name: str, reference: EngineModel, *, seed: int,
                 fluctuation: bool = True) -> Truth:
    """The truth of a campaign by name (or a model file path) at ``seed``: ``unseen`` and
    ``unseen-physics`` are another engine at each seed; the engines of other physics get the
    wander of their temperatures (its std drawn with the seed) unless ``fluctuation`` is
    False."""
    if name == "reference":
        return ModelTruth(reference, "reference")
    if name == "unseen":
        m = unseen_engine(reference, seed=seed + 1000)
        return ModelTruth(m, m.file.name)
    if name in ENGINES or name == "unseen-physics":
        eng = unseen_physics(seed) if name == "unseen-physics" else ENGINES[name]
        eng = with_wander(eng, seed) if fluctuation else without_wander(eng)
        return PhysicsTruth(eng)
    m = load_engine(name)
    return ModelTruth(m, m.file.name)


def drop_charge_air(data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The same data without the charge-air channels (the paper's sensors only)."""
    return {k: v for k, v in data.items() if k not in CHARGE_AIR}


__all__ = ["CHARGE_AIR", "FaultLoad", "ModelTruth", "PAPER_SENSORS", "PhysicsTruth", "Truth",
           "drop_charge_air", "truth_engine", "unseen_engine"]
