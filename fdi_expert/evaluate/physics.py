"""Engines whose physics differ from the paper's model, to measure diagnosis as on board.

Every figure measured on engines built on the model's own equations flatters the model: a real
engine is never the paper's equations, and its air is never at the bench's temperature. These
engines have laws of their own (docs/engines.md gives them with their reasons):

* **fuel**: an injection pump whose delivery per stroke saturates with rack,
  ``q(x) = q_max (1 - exp(-(x - x0) / x_s))``, loses a little at low speed, and differs from
  cylinder to cylinder by a fixed few percent (the paper's eq. 3 is a quadratic in rack);
* **boost and charge air**: a turbocharger whose boost grows with the exhaust energy
  (``p ~ (m_f / m_f_rated)^k (n / n_rated)^j``, waste-gated), a compressor heating the engine-room
  air, an intercooler cooled by sea water: the charge-air temperature follows the sea and the
  room, the pressure follows load (the paper holds p_a and T_a constant);
* **breathing**: a volumetric efficiency with its own curve over speed, the air density from
  the charge air;
* **combustion**: an indicated efficiency that falls at rich mixtures,
  ``eta_i = eta_0 (1 - exp(-(lambda - 1) / lambda_c))``, with a speed term, friction from a
  friction mean effective pressure quadratic in speed, and a fixed auxiliary load (the paper's
  eq. 8 is a polynomial in lambda and omega);
* **exhaust temperatures**: an energy balance, the gas heated by the fuel energy not turned
  into work or lost to the coolant, per cylinder with its own fuel and air, the probes placed
  at slightly different depths (fixed offsets), each turbine inlet the mass-weighted mix of its
  bank less a manifold loss that grows at low flow (the paper's eq. 10 is a rational function
  of lambda);
* **low-pressure fuel circuit**: a gear lift pump with internal slip (viscous, growing with
  pressure), a filter with a laminar and a quadratic (Darcy-Forchheimer) term, an overflow
  valve with a spring and an orifice term (the paper's eq. 11-13 are Fanning pipes);
* **sensors**: thermocouples with a time constant each (not one), a power sensor, charge-air
  sensors with their own noise and lag;
* **the temperatures wander** as real ones do at sea (:mod:`.fluctuation`: coloured, part shared
  by all eight, part each cylinder's own), on every series and snapshot the engine measures;
* **standstill**: at 0 rpm there is no fuel, no air, no power and no fuel pressure, and the gas
  at the probes is at the engine-room temperature (the thermocouples cool through their lags).

``unseen-physics`` is a family of such engines: :func:`unseen_physics` draws every constant
from :data:`UNSEEN_RANGES` (spanning and exceeding physics-a and physics-b) per seed, so each
seed is an engine nobody tuned on.

Faults are the paper's parameter variations (eq. 15-22) applied to these engines' own
quantities, as the fault catalogue (:mod:`fdi_expert.faults`) says for each kind: F1 one
cylinder's fuel; F2 the fuel's viscosity, density or heating value; F3 the filter's flow
diameter; F4-F6 the fuel burnt and the circuit flow (the lift pump's displacement) together.
A power-sensor drop (``P``, a symptom no fault explains) can be added too.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..channels import CHARGE_AIR, ESTIMATED, EXHAUST, P_AMBIENT_BAR, PAPER_SENSORS, TEMPERATURES
from ..faults import CATALOGUE, Catalogue, FaultSpec, apply
from ..model.simulate import first_order_lag
from .fluctuation import Wander, wander_draws, wander_series

R_AIR = 287.05
CP_GAS = 1180.0


@dataclass(frozen=True, slots=True)
class PhysicsParams:
    """The constants of one engine of other physics (SI unless named)."""

    name: str
    V_total: float = 15.9e-3              # m^3
    LHV: float = 42.7e6
    rho: float = 830.0
    mu: float = 2.7e-3
    q_max: float = 0.26e-3                # kg per injection
    x0: float = 8.0                       # % rack at zero delivery
    x_s: float = 45.0                     # % rack
    pump_loss: float = 0.04               # delivery lost at 1000 rpm, ~ (1000/n)^0.5
    spread: tuple[float, ...] = (0.015, -0.01, 0.02, -0.02, 0.005, -0.012)
    boost_rated: float = 1.45             # bar gauge at rated fuel and speed
    boost_k: float = 0.85
    boost_j: float = 0.2
    boost_cap: float = 1.6
    compressor_eff: float = 0.72
    cooler_eff: float = 0.88
    coolant_approach: float = 8.0         # K above sea water
    eta_v: tuple[float, float, float] = (0.93, 0.06, 1300.0)   # eta0 - a ((n - n0)/600)^2
    eta_0: float = 0.47
    lambda_c: float = 6.0
    eta_speed: float = 0.015
    fmep: tuple[float, float, float] = (0.6e5, 0.35e5, 0.08e5)  # Pa: a + b n/1000 + c (n/1000)^2
    aux_kW: float = 4.0
    heat_loss: tuple[float, float] = (0.12, 0.06)   # coolant share: a + b (1 - n/1800)
    probe_offset: tuple[float, ...] = (4.0, -6.0, 8.0, -3.0, 5.0, -7.0, 0.0, 0.0)   # K
    turbine_loss: tuple[float, float] = (8.0, 10.0)  # K: a + b (1 - m / m_rated)
    tau: tuple[float, ...] = (9.0, 11.0, 13.0, 8.0, 12.0, 10.0, 14.0, 12.0)       # s
    pump_disp: float = 6.67e-6            # m^3 per revolution of the lift pump (at n/2)
    slip: float = 7.1e-14                 # m^3/s per (Pa / (Pa s))
    filter_lam: float = 4.44e10           # Pa per (Pa s . m^3/s)
    filter_quad: float = 9.64e8           # Pa per (kg/m^3 . (m^3/s)^2)
    valve_open: float = 0.9e5             # Pa
    valve_k: float = 6.6e8                # Pa per m^3/s
    valve_orifice: float = 6.86e9         # Pa per (kg/m^3 . (m^3/s)^2)
    rated_speed: float = 1800.0
    rated_power: float = 331.0
    noise: dict[str, float] = field(default_factory=lambda: {
        "engine_speed": 2.0, "rack_position": 0.3, "engine_power": 0.3,
        "fuel_filter_inlet_pressure": 0.015, "pump_inlet_pressure": 0.015,
        **{ch: 1.5 for ch in TEMPERATURES},
        "charge_air_pressure": 0.01, "charge_air_temp": 0.5})
    power_noise_rel: float = 0.005
    charge_air_tau: float = 3.0
    wander: Wander | None = None          # the temperatures' wander (None: white noise only)


PHYSICS_A = PhysicsParams(name="physics-a")
"""A trawler main engine: the defaults above."""

PHYSICS_B = PhysicsParams(
    name="physics-b", LHV=42.9e6, rho=845.0, mu=3.1e-3, q_max=0.28e-3, x0=5.0, x_s=38.0,
    pump_loss=0.07, spread=(-0.02, 0.01, 0.0, 0.025, -0.015, 0.005), boost_rated=1.35,
    boost_k=1.0, boost_j=0.35, boost_cap=1.5, compressor_eff=0.75, cooler_eff=0.82,
    coolant_approach=11.0, eta_v=(0.9, 0.09, 1500.0), eta_0=0.455, lambda_c=4.5,
    eta_speed=0.03, fmep=(0.5e5, 0.5e5, 0.05e5), aux_kW=6.0, heat_loss=(0.12, 0.2),
    probe_offset=(-5.0, 3.0, -2.0, 9.0, -8.0, 2.0, 0.0, 0.0), turbine_loss=(11.0, 14.0),
    tau=(14.0, 16.0, 12.0, 18.0, 15.0, 13.0, 20.0, 17.0), slip=1.4e-13, filter_lam=1.5e10,
    filter_quad=2.6e9, valve_open=1.0e5, valve_k=4.0e8, valve_orifice=9.5e9)
"""A ferry auxiliary-driving engine: a turbulent filter, a stiffer boost law, a leaner
efficiency curve, slower thermocouples."""


@dataclass(frozen=True, slots=True)
class Conditions:
    """Engine-room air and sea water (°C), scalars or arrays over time."""

    room_C: Any = 30.0
    sea_C: Any = 20.0


@dataclass(frozen=True, slots=True)
class Faults:
    """Multipliers (1.0 healthy) of this physics' own quantities, each a scalar or an array over
    time; ``m_fi`` (.., 6). ``readings`` multiplies sensor readings themselves (channel ->
    multiplier: a power sensor reading low)."""

    m_fi: Any = 1.0
    m_f: Any = 1.0
    disp: Any = 1.0
    mu: Any = 1.0
    rho: Any = 1.0
    LHV: Any = 1.0
    D_filter: Any = 1.0
    readings: Any = None


def faults_of(specs: Sequence[tuple[FaultSpec, Any]], *,
              catalogue: Catalogue = CATALOGUE) -> Faults:
    """The multipliers of (spec, severity) pairs on these engines, as the fault catalogue
    applies each kind to them (several faults at once multiply)."""
    load = list(specs)
    for spec, _ in load:
        why = catalogue.check(spec, diagnosable=False)
        if why:
            raise ValueError(why)
    return Faults(**apply("physics", load, catalogue=catalogue),
                  readings=apply("readings", load, catalogue=catalogue) or None)


@dataclass(frozen=True, slots=True)
class PhysicsEngine:
    """An engine of other physics (see the module docstring)."""

    p: PhysicsParams

    @property
    def name(self) -> str:
        return self.p.name

    def true_values(self, speed: Any, rack: Any, *, conditions: Conditions = Conditions(),
                    faults: Faults = Faults(), power_only: bool = False
                    ) -> dict[str, np.ndarray]:
        """Noise-free, lag-free values of every channel (edge units), shape (n,);
        ``power_only``: the engine power alone (the same arithmetic, without the temperatures
        and the fuel circuit: what the propeller-law search needs)."""
        p = self.p
        n_in = np.asarray(speed, dtype=float)
        x = np.asarray(rack, dtype=float)
        n_in, x = np.broadcast_arrays(n_in, x)
        n = np.maximum(n_in, 100.0)                # standstill rows are overwritten below
        f = faults
        LHV = p.LHV * np.asarray(f.LHV, dtype=float)
        rho = p.rho * np.asarray(f.rho, dtype=float)
        mu = p.mu * np.asarray(f.mu, dtype=float)
        # fuel per injection and per cylinder, kg/s
        q = p.q_max * np.clip(1.0 - np.exp(-(x - p.x0) / p.x_s), 0.0, None)
        q = q * (1.0 - p.pump_loss * np.sqrt(1000.0 / np.maximum(n, 100.0)))
        spread = 1.0 + np.asarray(p.spread)
        m_fi = (q * n / 120.0)[..., None] * spread * np.asarray(f.m_fi, dtype=float) \
            * np.asarray(f.m_f, dtype=float)[..., None]
        m_fi = np.maximum(np.broadcast_to(m_fi, n.shape + (6,)), 1e-9)
        m_f = m_fi.sum(axis=-1)
        # boost and charge air
        m_rated = self._rated_fuel()
        boost = np.minimum(p.boost_rated * (m_f / m_rated) ** p.boost_k
                           * (n / p.rated_speed) ** p.boost_j, p.boost_cap)
        p_abs = (boost + P_AMBIENT_BAR) * 1e5
        room = np.asarray(conditions.room_C, dtype=float) + 273.15
        sea = np.asarray(conditions.sea_C, dtype=float) + 273.15
        T_c = room * (1.0 + ((p_abs / (P_AMBIENT_BAR * 1e5)) ** 0.2857 - 1.0) / p.compressor_eff)
        T_cool = sea + p.coolant_approach
        T_a = T_c - p.cooler_eff * (T_c - T_cool)
        # breathing
        e0, ea, n0 = p.eta_v
        eta_v = e0 - ea * ((n - n0) / 600.0) ** 2
        m_air = eta_v * p.V_total * p_abs / (R_AIR * T_a) * n / 120.0
        m_ai = (m_air / 6.0)[..., None]
        lam = m_ai / m_fi
        # combustion and power
        eta_i = p.eta_0 * (1.0 - np.exp(-(lam - 1.0) / p.lambda_c)) \
            * (1.0 - p.eta_speed * ((n[..., None] - 1400.0) / 400.0) ** 2)
        P_ind = (eta_i * m_fi).sum(axis=-1) * LHV
        a, b, c = p.fmep
        fmep = a + b * n / 1000.0 + c * (n / 1000.0) ** 2
        P_brake = P_ind - fmep * p.V_total * n / 120.0 - p.aux_kW * 1e3
        if power_only:
            return {"engine_power": np.where(n_in <= 0.0, 0.0, P_brake / 1e3)}
        # exhaust temperatures
        loss = p.heat_loss[0] + p.heat_loss[1] * (1.0 - n / p.rated_speed)
        heat = (1.0 - eta_i - loss[..., None]) * m_fi * LHV[..., None] if np.ndim(LHV) \
            else (1.0 - eta_i - loss[..., None]) * m_fi * LHV
        T_gas = T_a[..., None] + heat / ((m_ai + m_fi) * CP_GAS)
        out: dict[str, np.ndarray] = {}
        for k, ch in enumerate(EXHAUST):
            out[ch] = T_gas[..., k] - 273.15 + p.probe_offset[k]
        la, lb = p.turbine_loss
        for j, (ch, cyls) in enumerate((("turbine_inlet_temp_flywheel", (0, 1, 2)),
                                        ("turbine_inlet_temp_gear", (3, 4, 5)))):
            w = (m_ai + m_fi)[..., list(cyls)]
            mix = (w * T_gas[..., list(cyls)]).sum(-1) / w.sum(-1)
            flow = (m_air + m_f) / (self._rated_air() + m_rated)
            out[ch] = mix - (la + lb * np.clip(1.0 - flow, 0.0, 1.0)) - 273.15 \
                + p.probe_offset[6 + j]
        # low-pressure fuel circuit: slip, filter, overflow valve (fixed point)
        D_f = np.asarray(f.D_filter, dtype=float) ** 4
        Q_disp = p.pump_disp * np.asarray(f.disp, dtype=float) * n / 2.0 / 60.0
        Q_cons = m_f / rho
        Q = Q_disp.copy()
        P_epi = P_efc = np.zeros_like(Q)
        for _ in range(12):
            Q_ret = np.maximum(Q - Q_cons, 0.0)
            P_epi = p.valve_open + p.valve_k * Q_ret + p.valve_orifice * rho * Q_ret ** 2
            P_efc = P_epi + (p.filter_lam * mu * Q + p.filter_quad * rho * Q ** 2) / D_f
            Q = Q_disp - p.slip * P_efc / mu
        out["engine_power"] = P_brake / 1e3
        out["pump_inlet_pressure"] = P_epi / 1e5
        out["fuel_filter_inlet_pressure"] = P_efc / 1e5
        out["charge_air_pressure"] = boost
        out["charge_air_temp"] = T_a - 273.15
        out["engine_speed"] = n_in.astype(float)
        out["rack_position"] = x.astype(float)
        for ch, m in (f.readings or {}).items():
            out[ch] = out[ch] * np.asarray(m, dtype=float)
        out = {k: np.asarray(v, dtype=float) for k, v in out.items()}
        return at_standstill(out, n_in <= 0.0, room_C=conditions.room_C)

    def _rated_fuel(self) -> float:
        p = self.p
        q = p.q_max * (1.0 - np.exp(-(89.0 - p.x0) / p.x_s)) \
            * (1.0 - p.pump_loss * np.sqrt(1000.0 / p.rated_speed))
        return float(q * p.rated_speed / 120.0 * 6.0)

    def _rated_air(self) -> float:
        return 28.0 * self._rated_fuel()

    def propeller_rack(self, speed: Any) -> np.ndarray:
        """Rack (%) that puts this engine on P = rated (n / rated speed)^3 (bisection)."""
        n = np.atleast_1d(np.asarray(speed, dtype=float))
        target = self.p.rated_power * (n / self.p.rated_speed) ** 3
        lo, hi = np.full_like(n, 5.0), np.full_like(n, 105.0)
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            below = self.true_values(n, mid, power_only=True)["engine_power"] < target
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        return 0.5 * (lo + hi)

    def measure(self, *, time: np.ndarray, speed: np.ndarray, rack: np.ndarray,
                conditions: Conditions = Conditions(), faults: Faults = Faults(),
                rng: np.random.Generator, noise: bool = True, lag: bool = True,
                independent: bool = False) -> dict[str, np.ndarray]:
        """What the sensors read (edge units): the true values, the temperatures' wander (when
        the engine has one; a series, or with ``independent`` one stationary draw per row),
        the probes' lags and the sensors' noise. ``noise=False`` leaves out the wander and the
        noise. The thermocouples' offsets are the engine's own (fixed, in the true values), the
        same in every run, as on a real engine."""
        true = self.true_values(speed, rack, conditions=conditions, faults=faults)
        out = {ch: true[ch].copy() for ch in PAPER_SENSORS + CHARGE_AIR}
        if noise and self.p.wander is not None:
            w = (wander_draws(time.size, self.p.wander, rng) if independent
                 else wander_series(time, self.p.wander, rng))
            running = np.asarray(true["engine_speed"]) > 0.0
            for k, ch in enumerate(TEMPERATURES):
                out[ch] = out[ch] + np.where(running, w[:, k], 0.0)
        dt = float(np.median(np.diff(time))) if time.size > 1 else 1.0
        if lag:
            for k, ch in enumerate(TEMPERATURES):
                out[ch] = first_order_lag(out[ch], tau_s=self.p.tau[k], dt_s=dt)
            out["charge_air_temp"] = first_order_lag(out["charge_air_temp"],
                                                     tau_s=self.p.charge_air_tau, dt_s=dt)
        if noise:
            N = time.size
            for ch in PAPER_SENSORS + CHARGE_AIR:
                sd = self.p.noise.get(ch, 0.0)
                if ch == "engine_power":
                    sd = sd + self.p.power_noise_rel * np.abs(out[ch])
                out[ch] = out[ch] + sd * rng.normal(0.0, 1.0, N)
        return still_reads_zero(out, true["engine_speed"])


def still_reads_zero(out: dict[str, np.ndarray], speed: np.ndarray) -> dict[str, np.ndarray]:
    """At standstill the speed pickup and the rack read 0 (no noise: the same draws are taken,
    so the rows around a stop see the noise they would without it)."""
    stop = np.asarray(speed) <= 0.0
    if stop.any():
        for ch in ("engine_speed", "rack_position"):
            out[ch] = np.where(stop, 0.0, out[ch])
    return out


def at_standstill(values: dict[str, np.ndarray], stopped: Any, *, room_C: Any
                  ) -> dict[str, np.ndarray]:
    """The values of an engine at 0 rpm where ``stopped``: no power, no fuel pressure (the lift
    pump is engine-driven), no boost, the gas at the probes and the charge air at the
    engine-room temperature; speed and rack as given."""
    stop = np.asarray(stopped, dtype=bool)
    if not stop.any():
        return values
    room = np.broadcast_to(np.asarray(room_C, dtype=float), stop.shape)
    out = dict(values)
    for ch in ("engine_power", "fuel_filter_inlet_pressure", "pump_inlet_pressure",
               "charge_air_pressure"):
        if ch in out:
            out[ch] = np.where(stop, 0.0, out[ch])
    for ch in (*TEMPERATURES, "charge_air_temp"):
        if ch in out:
            out[ch] = np.where(stop, room, out[ch])
    return out


ENGINES = {"physics-a": PhysicsEngine(PHYSICS_A), "physics-b": PhysicsEngine(PHYSICS_B)}

UNSEEN_RANGES: dict[str, tuple[float, float]] = {
    "LHV": (42.3e6, 43.2e6), "rho": (815.0, 860.0), "mu": (2.2e-3, 3.6e-3),
    "q_max": (0.245e-3, 0.30e-3), "x0": (3.0, 10.0), "x_s": (32.0, 52.0),
    "pump_loss": (0.02, 0.09), "spread": (-0.03, 0.03),
    "boost_rated": (1.25, 1.6), "boost_k": (0.75, 1.1), "boost_j": (0.1, 0.45),
    "boost_cap": (1.45, 1.75), "compressor_eff": (0.68, 0.78), "cooler_eff": (0.78, 0.92),
    "coolant_approach": (6.0, 13.0),
    "eta_v0": (0.87, 0.95), "eta_va": (0.04, 0.11), "eta_vn": (1200.0, 1600.0),
    "eta_0": (0.44, 0.48), "lambda_c": (4.0, 7.0), "eta_speed": (0.01, 0.04),
    "fmep_a": (0.45e5, 0.7e5), "fmep_b": (0.3e5, 0.6e5), "fmep_c": (0.03e5, 0.1e5),
    "aux_kW": (3.0, 8.0), "heat_loss_a": (0.10, 0.15), "heat_loss_b": (0.04, 0.24),
    "probe_offset_cyl": (-10.0, 10.0), "probe_offset_turbine": (-4.0, 4.0),
    "turbine_loss_a": (6.0, 14.0), "turbine_loss_b": (8.0, 17.0), "tau": (7.0, 22.0),
    "pump_disp": (5.8e-6, 7.6e-6), "slip": (5e-14, 1.8e-13), "filter_lam": (1.0e10, 5.5e10),
    "filter_quad": (6e8, 3.2e9), "valve_open": (0.8e5, 1.15e5), "valve_k": (3e8, 8e8),
    "valve_orifice": (5e9, 1.1e10), "charge_air_tau": (2.0, 5.0), "wander_K": (1.6, 1.9)}
"""The ranges (uniform) of the constants of an ``unseen-physics`` engine, each spanning and
exceeding physics-a's and physics-b's (SI, or as named in :class:`PhysicsParams`; ``spread``
and the probe offsets per cylinder, ``tau`` per probe; ``wander_K`` the temperatures' wander,
:class:`~.fluctuation.Wander`). docs/engines.md gives them as a table."""

UNSEEN_LIMITS = {"rated_rack": (70.0, 97.0), "rated_lambda": (22.0, 40.0),
                 "rated_exhaust_C": (420.0, 680.0), "filter_dp_bar": (0.05, 0.35),
                 "pump_inlet_bar": (0.9, 2.2)}
"""What a drawn engine must be to be kept (else the next draw of the same seed): its
propeller-law rack at rated speed (%), its air/fuel ratio and mean exhaust temperature there,
its clean filter differential pressure and pump inlet pressure (bar) at rated: an engine that
could be on a ship."""


def _draw_unseen(rng: np.random.Generator, name: str) -> PhysicsParams:
    R = UNSEEN_RANGES

    def u(key: str, size: int | None = None) -> Any:
        lo, hi = R[key]
        return rng.uniform(lo, hi) if size is None else tuple(rng.uniform(lo, hi, size))

    cap = u("boost_cap")
    rated = u("boost_rated")
    return PhysicsParams(
        name=name, LHV=u("LHV"), rho=u("rho"), mu=u("mu"), q_max=u("q_max"), x0=u("x0"),
        x_s=u("x_s"), pump_loss=u("pump_loss"), spread=u("spread", 6), boost_rated=rated,
        boost_k=u("boost_k"), boost_j=u("boost_j"), boost_cap=max(cap, rated + 0.05),
        compressor_eff=u("compressor_eff"), cooler_eff=u("cooler_eff"),
        coolant_approach=u("coolant_approach"),
        eta_v=(u("eta_v0"), u("eta_va"), u("eta_vn")), eta_0=u("eta_0"),
        lambda_c=u("lambda_c"), eta_speed=u("eta_speed"),
        fmep=(u("fmep_a"), u("fmep_b"), u("fmep_c")), aux_kW=u("aux_kW"),
        heat_loss=(u("heat_loss_a"), u("heat_loss_b")),
        probe_offset=u("probe_offset_cyl", 6) + u("probe_offset_turbine", 2),
        turbine_loss=(u("turbine_loss_a"), u("turbine_loss_b")), tau=u("tau", 8),
        pump_disp=u("pump_disp"), slip=u("slip"), filter_lam=u("filter_lam"),
        filter_quad=u("filter_quad"), valve_open=u("valve_open"), valve_k=u("valve_k"),
        valve_orifice=u("valve_orifice"), charge_air_tau=u("charge_air_tau"),
        wander=Wander(u("wander_K")))


def plausible(engine: PhysicsEngine) -> dict[str, float]:
    """The figures :data:`UNSEEN_LIMITS` bounds, at rated speed on the propeller law."""
    p = engine.p
    x = float(engine.propeller_rack([p.rated_speed])[0])
    v = engine.true_values(np.array([p.rated_speed]), np.array([x]))
    m_f = engine._rated_fuel()
    exhaust = float(np.mean([v[ch][0] for ch in EXHAUST]))
    filt = float(v["fuel_filter_inlet_pressure"][0] - v["pump_inlet_pressure"][0])
    e0, ea, n0 = p.eta_v
    p_abs = (float(v["charge_air_pressure"][0]) + P_AMBIENT_BAR) * 1e5
    T_a = float(v["charge_air_temp"][0]) + 273.15
    m_air = (e0 - ea * ((p.rated_speed - n0) / 600.0) ** 2) * p.V_total * p_abs \
        / (R_AIR * T_a) * p.rated_speed / 120.0
    return {"rated_rack": x, "rated_lambda": m_air / m_f, "rated_exhaust_C": exhaust,
            "filter_dp_bar": filt, "pump_inlet_bar": float(v["pump_inlet_pressure"][0])}


def unseen_physics(seed: int, *, name: str = "unseen-physics") -> PhysicsEngine:
    """An engine of other physics nobody tuned on: every constant drawn from
    :data:`UNSEEN_RANGES` with ``seed``, redrawn (same seed, next draw) until it is plausible
    (:data:`UNSEEN_LIMITS`)."""
    rng = np.random.default_rng([seed, 0x5EED])
    for _ in range(1000):
        eng = PhysicsEngine(_draw_unseen(rng, f"{name}-{seed}"))
        fig = plausible(eng)
        if all(lo <= fig[k] <= hi for k, (lo, hi) in UNSEEN_LIMITS.items()):
            return eng
    raise RuntimeError(f"no plausible unseen-physics engine for seed {seed}")   # pragma: no cover


def with_wander(engine: PhysicsEngine, seed: int) -> PhysicsEngine:
    """physics-a or physics-b with a wander of its temperatures, its std drawn in
    ``UNSEEN_RANGES["wander_K"]`` with ``seed`` (each seed an engine of its own std)."""
    if engine.p.wander is not None:
        return engine
    lo, hi = UNSEEN_RANGES["wander_K"]
    std = float(np.random.default_rng([seed, 0x3A7D]).uniform(lo, hi))
    return PhysicsEngine(replace(engine.p, wander=Wander(std)))


def without_wander(engine: PhysicsEngine) -> PhysicsEngine:
    """The same engine with white sensor noise only."""
    return engine if engine.p.wander is None else PhysicsEngine(replace(engine.p, wander=None))


__all__ = ["ENGINES", "Conditions", "Faults", "PHYSICS_A", "PHYSICS_B", "PhysicsEngine",
           "PhysicsParams", "UNSEEN_LIMITS", "UNSEEN_RANGES", "at_standstill", "faults_of",
           "plausible", "still_reads_zero", "unseen_physics", "with_wander", "without_wander",
           "ESTIMATED"]
