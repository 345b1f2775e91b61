"""The paper's injection-system model, eq. (1)-(14), vectorised, in SI units.

Inputs are engine speed ``omega`` (rad/s) and rack position ``x_rack`` (fraction of travel,
0-1), each an array of shape ``(n,)``. Outputs are the estimates of every sensor the paper
lists, in SI (W, Pa gauge, K). Faults enter as the paper's parameter variations (eq. 15-22),
collected in a :class:`Variation`; every field broadcasts against ``(n,)`` so that a severity
can change over time.

Conventions (engine-facts.md, "Notes on the paper's equations"):

* eq. (2) is misprinted; the usable form is eq. (8), evaluated per cylinder with that
  cylinder's own fuel and air, then summed.
* ``lambda_`` is the mass air/fuel ratio m_ei / m_f.
* eq. (10) is evaluated with each cylinder's own lambda; a turbine inlet uses the sums of fuel
  and air over its bank (cylinders 1-3 flywheel side, 4-6 gear side).
* eq. (11b) is the Fanning friction factor; between Re = 2000 and Re = 3000 the laminar and
  turbulent laws are blended with a smoothstep so the pressure is continuous (and C1) in flow,
  which identification needs. Outside that band each branch is exactly the paper's.
* the flow through the filter and the feed line, D_carb, has its own polynomial per pipe
  (b_c1j, b_c2j, b_c3j of eq. 12-13); the fuel burnt, m_f, has the polynomial of eq. (3).
  The feed (lift) pump is a positive-displacement pump, so the polynomial gives a *volume*
  flow and D_carb = rho_c * omega (b1 + b2 x + b3 x^2) is the mass flow: a denser fuel pushes
  more mass through the same pipes (see docs/table-i.md for why this matters to Table I).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..arrays import const_array
from ..channels import BANKS, TURBINES

RE_LAMINAR = 2000.0
"""Below this Reynolds number the laminar law of eq. (11b) holds exactly."""
RE_TURBULENT = 3000.0
"""Above this Reynolds number the turbulent (Blasius/Fanning) law of eq. (11b) holds exactly."""

TEMP_ORDER: tuple[str, ...] = ("ech1", "ech2", "ech3", "ech4", "ech5", "ech6", "flw", "dis")
"""Subscripts alpha of eq. (10), in the order of :data:`fdi_expert.channels.TEMPERATURES`."""
BANK_CYLINDERS: tuple[tuple[int, ...], ...] = tuple(tuple(k - 1 for k in BANKS[t]) for t in TURBINES)
"""0-based cylinders of the flywheel-side and gear-side banks (from channels.BANKS)."""
# the banks as indices: slices where a bank's cylinders are consecutive (cheaper than a list)
_BANK_INDEX = tuple(slice(b[0], b[-1] + 1) if b == tuple(range(b[0], b[-1] + 1)) else list(b)
                    for b in BANK_CYLINDERS)


@dataclass(frozen=True, slots=True)
class Pipe:
    """A fictive cylindrical pipe (eq. 11) and the polynomial of the flow through it.

    Volume flow omega * (b1 + b2 x + b3 x^2) in m^3/s (b in m^3/rad), mass flow
    D_carb = rho_c times that; ``length`` and ``diameter`` in m.
    """

    length: float
    diameter: float
    b: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class Constants:
    """Every constant of eq. (1)-(14), SI units.

    ``a_T`` holds (a_c4, a_c5, a_c6, a_c7, a_c8) for each subscript of :data:`TEMP_ORDER`,
    shape (8, 5).
    """

    n_cyl: int
    V_cyl: float          # m^3, displacement of one cylinder
    p_a: float            # Pa (absolute), admission manifold pressure, eq. (6)
    T_a: float            # K, admission manifold temperature, eq. (6) and (10)
    r_air: float          # J/(kg K), specific gas constant of air
    LHV: float            # J/kg, fuel lower heating value
    eta_m: float          # mechanical efficiency, eq. (7)
    rho_c: float          # kg/m^3, fuel density
    mu_c: float           # Pa s, fuel dynamic viscosity
    b_c: tuple[float, float, float]            # eq. (3), kg/rad
    a_c: tuple[float, float, float]            # eq. (5)
    d_c: tuple[float, ...]                     # eq. (8), seven constants
    a_T: tuple[tuple[float, ...], ...]         # eq. (10), (8, 5)
    filter: Pipe                               # eq. (11)-(12)
    feed: Pipe                                 # eq. (13)
    P_ref: float          # Pa gauge, overflow valve pressure of eq. (13)


@dataclass(frozen=True, slots=True)
class Variation:
    """Parameter variations of eq. (15)-(22), as multipliers (1.0 = healthy).

    Every field broadcasts against shape ``(n,)``; ``m_fi`` against ``(n, 6)``.

    ``m_fi``: per-cylinder injected fuel, eq. (15); ``m_f`` and ``D_carb``: fuel burnt and
    fuel flow through the low-pressure circuit, eq. (22); ``mu_c``, ``rho_c``, ``LHV``:
    fuel properties, eq. (18)-(20); ``D_c1``: filter diameter, eq. (21); ``omega``: the
    accompanying speed change of eq. (17) and (20), applied to the engine's true speed.
    """

    m_fi: object = 1.0
    m_f: object = 1.0
    D_carb: object = 1.0
    mu_c: object = 1.0
    rho_c: object = 1.0
    LHV: object = 1.0
    D_c1: object = 1.0
    omega: object = 1.0


HEALTHY = Variation()


@dataclass(frozen=True, slots=True)
class Outputs:
    """Model estimates, SI. Every array has shape ``(n,)``; ``T`` has shape ``(n, 8)``."""

    Po_eng: np.ndarray    # W
    P_efc: np.ndarray     # Pa gauge
    P_epi: np.ndarray     # Pa gauge
    P_dfc: np.ndarray     # Pa
    T: np.ndarray         # K, columns in TEMP_ORDER
    m_f: np.ndarray       # kg/s, fuel burnt
    m_ei: np.ndarray      # kg/s, air admitted
    lambda_: np.ndarray   # mass air/fuel ratio of the whole engine
    Re_filter: np.ndarray
    Re_feed: np.ndarray
    internals: dict = field(default_factory=dict)


def fuel_flow(c: Constants, omega, x_rack):
    """eq. (3): m_f = omega (b_c1 + b_c2 x + b_c3 x^2), kg/s."""
    b1, b2, b3 = c.b_c
    return omega * (b1 + b2 * x_rack + b3 * x_rack**2)


def air_flow(c: Constants, omega, p_a=None, T_a=None):
    """eq. (4)-(6): m_ei = eta_v * n_cyl V_cyl p_a / (r T_a) * omega / (4 pi), kg/s.

    ``p_a`` (Pa absolute) and ``T_a`` (K) are the measured charge air when logged (arrays
    broadcasting against ``omega``), the model's constants otherwise.
    """
    a1, a2, a3 = c.a_c
    p = c.p_a if p_a is None else p_a
    T = c.T_a if T_a is None else T_a
    eta_v = a1 + a2 * omega + a3 * omega**2                                 # eq. (5)
    m_th = c.n_cyl * c.V_cyl * p / (c.r_air * T) * omega / (4.0 * np.pi)   # eq. (6)
    return eta_v * m_th                                                     # eq. (4)


def efficiency_poly(c: Constants, lambda_, omega):
    """The bracket of eq. (8): d1 + d2 l + d3 l^2 + d4 l w + d5 l^2 w + d6 l w^2 + d7 l^2 w^2."""
    d1, d2, d3, d4, d5, d6, d7 = c.d_c
    lw = lambda_ * omega
    return (d1 + d2 * lambda_ + d3 * lambda_**2 + d4 * lw + d5 * lambda_ * lw
            + d6 * lw * omega + d7 * lw * lw)


def temperature_basis(lambda_, omega):
    """Reduced, identifiable basis of eq. (10): columns 1, 1/(1.2 + l/15), l, 1/omega.

    eq. (10) equals T_a + c0 + c1/(1.2 + l/15) + c2 l + c3/omega with
    c0 = 15 a5 - 270 a6 + a8, c1 = a4 - 18 a5 + 324 a6, c2 = 15 a6, c3 = a7
    (engine-facts.md, note 3). Shape ``lambda_.shape + (4,)``.
    """
    g = 1.0 / (1.2 + lambda_ / 15.0)
    one = np.ones_like(g)
    return np.stack([one, g, lambda_, one / omega], axis=-1)


def reduced_from_paper(a_T) -> np.ndarray:
    """(a_c4..a_c8) per row -> reduced (c0, c1, c2, c3) per row."""
    a = np.asarray(a_T, dtype=float)
    a4, a5, a6, a7, a8 = a.T
    return np.stack([15 * a5 - 270 * a6 + a8, a4 - 18 * a5 + 324 * a6, 15 * a6, a7], axis=-1)


def paper_from_reduced(cr) -> np.ndarray:
    """Reduced (c0, c1, c2, c3) per row -> (a_c4..a_c8) per row, with a_c8 = 0."""
    cr = np.asarray(cr, dtype=float)
    c0, c1, c2, c3 = cr.T
    a6 = c2 / 15.0
    a5 = (c0 + 270.0 * a6) / 15.0
    a4 = c1 + 18.0 * a5 - 324.0 * a6
    return np.stack([a4, a5, a6, c3, np.zeros_like(c0)], axis=-1)


def exhaust_temperature(c: Constants, lambda_, omega, which: int | slice, T_a=None):
    """eq. (10) for subscript ``TEMP_ORDER[which]``, K (``T_a`` measured, or the constant); a
    slice evaluates several subscripts at once along the last axis."""
    a4, a5, a6, a7, a8 = const_array(c.a_T)[which].T
    return ((c.T_a if T_a is None else T_a)
            + (a4 + a5 * lambda_ + a6 * lambda_**2) / (1.2 + lambda_ / 15.0) + a7 / omega + a8)


def friction_factor(Re):
    """eq. (11b), Fanning, with a smoothstep blend for 2000 < Re < 3000."""
    Re = np.maximum(Re, 1e-9)
    f_lam = 16.0 / Re
    f_turb = 0.079 * Re**-0.25
    s = np.minimum(np.maximum((Re - RE_LAMINAR) / (RE_TURBULENT - RE_LAMINAR), 0.0), 1.0)
    w = s * s * (3.0 - 2.0 * s)
    return (1.0 - w) * f_lam + w * f_turb


def pipe_flow(pipe: Pipe, omega, x_rack, rho_c):
    """D_carb = rho_c omega (b1 + b2 x + b3 x^2), kg/s (the assumption below eq. 11)."""
    b1, b2, b3 = pipe.b
    return rho_c * omega * (b1 + b2 * x_rack + b3 * x_rack**2)


def pipe_pressure_drop(D_carb, *, length, diameter, rho_c, mu_c):
    """eq. (11a)-(11c): pressure drop (Pa) and Reynolds number across a fictive pipe."""
    Re = D_carb / (np.pi / 4.0 * mu_c * diameter)                          # eq. (11c)
    f = friction_factor(Re)                                                # eq. (11b)
    dP = 32.0 * f * length / (np.pi**2 * rho_c * diameter**5) * D_carb**2  # eq. (11a)
    return dP, Re


def evaluate(c: Constants, omega, x_rack, variation: Variation = HEALTHY, *, p_a=None,
             T_a=None) -> Outputs:
    """Evaluate eq. (3)-(14) at arrays of operating points, with optional faults.

    Parameters
    ----------
    c : Constants
    omega : array, shape (n,)
        True engine speed, rad/s (``variation.omega`` is applied on top, eq. 17).
    x_rack : array, shape (n,)
        Rack position, fraction of travel.
    variation : Variation
        Parameter variations of eq. (15)-(22).
    p_a, T_a : array, shape (n,), optional
        Measured charge-air pressure (Pa absolute) and temperature (K); the constants of the
        model when not given.

    Returns
    -------
    Outputs
    """
    v = variation
    omega = np.asarray(omega, dtype=float) * np.asarray(v.omega, dtype=float)
    x = np.asarray(x_rack, dtype=float)
    if omega.shape != x.shape:
        omega, x = np.broadcast_arrays(omega, x)
    n_cyl = c.n_cyl
    LHV = c.LHV * np.asarray(v.LHV, dtype=float)
    rho = c.rho_c * np.asarray(v.rho_c, dtype=float)
    mu = c.mu_c * np.asarray(v.mu_c, dtype=float)

    # combustion: per-cylinder fuel (eq. 3, 15, 22) and air (eq. 4-6)
    m_f_total = fuel_flow(c, omega, x) * np.asarray(v.m_f, dtype=float)
    m_fi = (m_f_total / n_cyl)[..., None] * (np.asarray(v.m_fi, dtype=float)   # eq. (15)
                                             * np.ones(n_cyl))
    if m_fi.shape != omega.shape + (n_cyl,):
        m_fi = np.broadcast_to(m_fi, omega.shape + (n_cyl,))
    m_fi = np.maximum(m_fi, 1e-12)
    if p_a is not None:
        p_a = np.broadcast_to(np.asarray(p_a, dtype=float), omega.shape)
    if T_a is not None:
        T_a = np.broadcast_to(np.asarray(T_a, dtype=float), omega.shape)
    m_ei = air_flow(c, omega, p_a, T_a)
    m_ei_i = (m_ei / n_cyl)[..., None] * np.ones(n_cyl)
    lam_i = m_ei_i / m_fi                                                    # eq. (9)
    P_i = efficiency_poly(c, lam_i, omega[..., None])
    LHV_i = LHV[..., None] if LHV.ndim else LHV
    Po = (m_ei_i * LHV_i * P_i).sum(axis=-1) / c.eta_m                       # eq. (8)

    # eq. (10) is read with the heat-equivalent air/fuel ratio lambda / (LHV / LHV_ref): the
    # same for the reference fuel (identification and healthy estimates are unchanged), while
    # a fuel with less energy per kg heats the air as a leaner mixture would (Table I, LHV row)
    heat = np.asarray(v.LHV, dtype=float)
    # eq. (10) for the cylinders and, with each bank's mixed air/fuel ratio, the turbines: all
    # eight temperatures in one evaluation (subscripts in TEMP_ORDER)
    lam_banks = [m_ei_i[..., b].sum(-1) / m_fi[..., b].sum(-1) for b in _BANK_INDEX]
    lam_all = np.concatenate([lam_i] + [lb[..., None] for lb in lam_banks], axis=-1)
    T = exhaust_temperature(c, lam_all / np.asarray(heat)[..., None] if np.ndim(heat)
                            else lam_all / heat, omega[..., None], slice(None),
                            None if T_a is None else T_a[..., None])

    # low-pressure fuel circuit, eq. (11)-(14)
    D_mult = np.asarray(v.D_carb, dtype=float)
    dP_filter, Re_f = pipe_pressure_drop(
        pipe_flow(c.filter, omega, x, rho) * D_mult, length=c.filter.length,
        diameter=c.filter.diameter * np.asarray(v.D_c1, dtype=float), rho_c=rho, mu_c=mu)
    dP_feed, Re_p = pipe_pressure_drop(
        pipe_flow(c.feed, omega, x, rho) * D_mult, length=c.feed.length,
        diameter=c.feed.diameter, rho_c=rho, mu_c=mu)
    P_epi = c.P_ref + dP_feed                                                # eq. (13)
    P_efc = P_epi + dP_filter                                                # eq. (14)

    m_f = m_fi.sum(axis=-1)
    return Outputs(Po_eng=Po, P_efc=P_efc, P_epi=P_epi, P_dfc=dP_filter, T=T, m_f=m_f,
                   m_ei=m_ei, lambda_=m_ei / m_f, Re_filter=Re_f, Re_feed=Re_p)
