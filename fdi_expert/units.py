"""Units mistakes: readings whose pattern says "wrong unit", never "a change of conditions".

A logger set to kelvin or °F, a pressure transmitter scaled in kPa, psi or Pa, a probe channel with
a wrong offset: the readings are plausible numbers, and every temperature moving together looks
like warmer intake air (the knowledge base's condition C1) unless something bounds what the
condition can do. Intake air moves the exhaust temperatures by tens of kelvin at most
(:data:`CONDITION_BOUND_K`); a common shift beyond that, with the power where the model puts
it, is not a condition, and the patterns below name the likely mistake. The channels involved
are excluded from the diagnosis (their values are in another unit) and the row is an
``anomaly`` that says which mistake and where.

Per row, on the raw readings ``M`` and the model's estimates ``E`` (edge units), with at least
:data:`MIN_TEMPERATURES` temperatures read:

* ``kelvin``: the temperatures read ``E + 273.15`` (each within :data:`SPREAD_K` of it, for
  three in four of them);
* ``fahrenheit``: they read ``1.8 E + 32``;
* ``offset``: they share a common shift beyond :data:`CONDITION_BOUND_K` (each within
  ``max(25 K, 30 %)`` of the median shift), the power not following them (a fuel-flow fault
  large enough to move every temperature's rise above the intake air by some share moves the
  power by about as much, the same way);
* ``kPa`` / ``psi`` / ``Pa``: both fuel pressures read 100 (14.5, 100,000) times their
  estimate, within 20 % (a transmitter's raw SI value, pascals, is as common a slip as kPa).

>>> import numpy as np
>>> E = {f"exhaust_temp_cyl{k}": np.array([480.0]) for k in range(1, 7)}
>>> M = {ch: v + 273.15 for ch, v in E.items()}
>>> units_mistakes(M, E)[0].tolist()
[1]
>>> MISTAKES[1]
'kelvin'
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .arrays import columns, row_nanmedian
from .channels import TEMPERATURES

MISTAKES: tuple[str, ...] = ("", "kelvin", "fahrenheit", "offset", "kPa", "psi", "Pa")
"""Code -> the likely mistake (0: none). New ones go at the end: the codes are kept in a
monitor's state."""
CONDITION_BOUND_K = 40.0
"""What a change of intake air can move every temperature by, at most (K)."""
SPREAD_K = 60.0
MIN_TEMPERATURES = 4
PRESSURES: tuple[str, ...] = ("fuel_filter_inlet_pressure", "pump_inlet_pressure")
INTAKE_C = 40.0          # about where the exhaust temperatures rise from
POWER_SHARE = 0.3        # a power moving by this share of the temperatures' move follows them
PRESSURE_MISTAKES: tuple[str, ...] = ("kPa", "psi", "Pa")
"""The mistakes of the fuel pressures (the others are the temperatures')."""
PRESSURE_FACTORS = ((MISTAKES.index("kPa"), 100.0), (MISTAKES.index("psi"), 14.5038),
                    (MISTAKES.index("Pa"), 1e5))
"""Each pressure mistake's code and how many times bar it reads."""

TEXT = {
    "kelvin": "read about 273 K above the model: they look like kelvin, not °C",
    "fahrenheit": "read about 1.8 x the model + 32: they look like °F, not °C",
    "offset": "share a common shift from the model beyond what a change of intake air can "
              f"make (±{CONDITION_BOUND_K:g} K): a units, offset or logger mistake (or a "
              "reading taken during a change of load, the thermocouples lagging)",
    "kPa": "read about 100 x the model: they look like kPa, not bar",
    "psi": "read about 14.5 x the model: they look like psi, not bar",
    "Pa": "read about 100,000 x the model: they look like Pa, not bar",
}


def _share_within(R: np.ndarray, centre: np.ndarray | float, tol: np.ndarray | float,
                  ok: np.ndarray | None = None) -> np.ndarray:
    """Per row, the share of finite columns of R within ``tol`` of ``centre`` (per row, or one
    for every row); ``ok``: ``np.isfinite(R)`` where the caller has it."""
    if ok is None:
        ok = np.isfinite(R)
    c = centre[:, None] if isinstance(centre, np.ndarray) else centre
    t = tol[:, None] if isinstance(tol, np.ndarray) else tol
    near = ok & (np.abs(R - c) <= t)
    return near.sum(axis=1) / np.maximum(ok.sum(axis=1), 1)


def _medians(x: np.ndarray, rows: np.ndarray, every: bool) -> np.ndarray:
    """The row medians of ``x`` on ``rows`` (NaN elsewhere); ``every``: all the rows."""
    if every:
        return row_nanmedian(x)
    out = np.full(x.shape[0], np.nan)
    out[rows] = row_nanmedian(x[rows])
    return out


def units_mistakes(measured: Mapping[str, np.ndarray], estimates: Mapping[str, np.ndarray]
                   ) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """(code per row (n,) int8 into :data:`MISTAKES`, the common shift of the temperatures per
    row (K; NaN where not formed), the channels each code concerns: the temperatures or the
    pressures read)."""
    temps = [ch for ch in TEMPERATURES if ch in measured and ch in estimates]
    n = len(next(iter(estimates.values()))) if estimates else 0
    code = np.zeros(n, dtype=np.int8)
    shift = np.full(n, np.nan)
    with np.errstate(invalid="ignore"):
        if len(temps) >= MIN_TEMPERATURES:
            M = columns([measured[ch] for ch in temps], n)
            E = columns([estimates[ch] for ch in temps], n)
            R = M - E
            fin = np.isfinite(R)
            enough = fin.sum(axis=1) >= MIN_TEMPERATURES
            if enough.any():
                every = bool(enough.all())
                med = _medians(R, enough, every)
                shift = med
                kelvin = enough & (np.abs(med - 273.15) <= CONDITION_BOUND_K) & \
                    (_share_within(R, 273.15, SPREAD_K, fin) >= 0.75)
                RF = M - (1.8 * E + 32.0)
                medf = _medians(RF, enough, every)
                fahr = enough & (np.abs(medf) <= 1.8 * CONDITION_BOUND_K) & \
                    (_share_within(RF, 0.0, 1.8 * SPREAD_K) >= 0.75)
                # where both fit (about 300 °C, where 1.8 E + 32 = E + 273), the closer wins
                both = kelvin & fahr
                kelvin &= ~both | (np.abs(med - 273.15) <= np.abs(medf) / 1.8)
                fahr &= ~kelvin
                # readings that fit the model in °C better than in °F are in °C (where the
                # model's exhaust is about 40 °C, 1.8 E + 32 is within the °F tolerance of E)
                fahr &= np.abs(medf) < np.abs(med)
                rise = _medians(E, enough, every) - INTAKE_C
                power_ok = _power_not_following(measured, estimates, med / np.maximum(rise, 1.0))
                tol = np.maximum(25.0, 0.3 * np.abs(med))
                offset = enough & ~kelvin & ~fahr & (np.abs(med) > CONDITION_BOUND_K) & \
                    (_share_within(R, med, tol, fin) >= 0.75) & power_ok
                code[kelvin] = 1
                code[fahr] = 2
                code[offset] = 3
        if all(ch in measured and ch in estimates for ch in PRESSURES):
            EP = columns([estimates[ch] for ch in PRESSURES], n)
            ratio = columns([measured[ch] for ch in PRESSURES], n) / EP
            est_ok = np.all(EP > 0.3, axis=1)
            for c, factor in PRESSURE_FACTORS:
                hit = est_ok & np.all(np.abs(ratio / factor - 1.0) <= 0.2, axis=1) & (code == 0)
                code[hit] = c
    return code, shift, tuple(temps)


def _power_not_following(measured: Mapping[str, np.ndarray],
                         estimates: Mapping[str, np.ndarray], rel_t: np.ndarray) -> np.ndarray:
    """Rows whose power did not move with the temperatures: a fuel-flow fault large enough to
    shift every temperature's rise above the intake air by a share ``rel_t`` shifts the power
    by about as much, the same way; a units or offset mistake leaves it where it was."""
    n = rel_t.size
    if "engine_power" not in measured or "engine_power" not in estimates:
        return np.ones(n, dtype=bool)
    m = np.asarray(measured["engine_power"], dtype=float)
    e = np.asarray(estimates["engine_power"], dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        rel_p = (m - e) / np.maximum(np.abs(e), 5.0)
        follows = (np.sign(rel_p) == np.sign(rel_t)) & (np.abs(rel_p) > POWER_SHARE * np.abs(rel_t))
    return ~follows | ~np.isfinite(m)


def charge_air_candidates(temp: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Per row, the mistake (code into :data:`MISTAKES`: kelvin or fahrenheit) that would bring a
    charge-air temperature outside ``[lo, hi]`` (°C, the identified range with its margin) back
    inside it; 0 where none does or the reading is inside. A candidate only: the temperatures
    estimated from the model decide (:func:`units_mistakes`): a logger that writes one
    temperature in kelvin or °F writes the others so too."""
    t = np.asarray(temp, dtype=float)
    code = np.zeros(t.size, dtype=np.int8)
    with np.errstate(invalid="ignore"):
        out = (t < lo) | (t > hi)
        for c, conv in ((1, t - 273.15), (2, (t - 32.0) / 1.8)):
            hit = out & (conv >= lo) & (conv <= hi) & (code == 0)
            code[hit] = c
    return code


def channels_of(code: int, temps: tuple[str, ...]) -> tuple[str, ...]:
    """The channels a mistake concerns."""
    return PRESSURES if MISTAKES[code] in PRESSURE_MISTAKES else temps


def describe(code: int, shift: float, channels: tuple[str, ...]) -> str:
    """One line for the engineer."""
    what = MISTAKES[code]
    kind = "fuel pressures" if what in PRESSURE_MISTAKES else "temperatures"
    size = f" ({shift:+.0f} K)" if what == "offset" else ""
    return (f"likely units mistake ({what}): the {kind} ({', '.join(channels)}) "
            f"{TEXT[what]}{size}; excluded from the diagnosis (check the logger's units and "
            "offsets)")


def mark(measured: Mapping[str, np.ndarray], estimates: Mapping[str, np.ndarray],
         codes: Mapping[str, np.ndarray], *, rows: np.ndarray, unit_code: int,
         keep: tuple[int, ...] = ()) -> tuple[np.ndarray, np.ndarray]:
    """Find the units mistakes of ``rows`` (bool (n,)) and mark those readings ``unit_code`` in
    ``codes`` (channel -> int8 column, in place), except where a code of ``keep`` already says
    more; returns (code per row, the temperatures' common shift)."""
    est = {ch: np.where(rows, np.asarray(e, dtype=float), np.nan) for ch, e in estimates.items()}
    found, shift, temps = units_mistakes(measured, est)
    for c in np.unique(found[found > 0]):
        hit = found == c
        for ch in channels_of(int(c), temps):
            if ch in codes:
                col = codes[ch]
                col[hit & ~np.isin(col, keep)] = unit_code
    return found, shift
