"""Sensor validation before inference: an invalid channel is a sensor problem, never a fault.

Checks, each with a reason code that reports name:

* ``range``: outside the channel's physically plausible range (channels.py); a decoded J1939
  "not available" or "error" code read as a number from a file (1774.97 °C, 8191.875 rpm) is
  far outside it;
* ``j1939_error``: the source said the value is an error, not a measurement: the J1939
  decoder (:mod:`fdi_expert.io.j1939`) knows each value's status from its raw bits and passes
  the rows of an "error" indicator on as a mask (:func:`mark_source_errors`); a "not
  available" value comes as NaN (unobserved). Nothing here knows J1939 codes: the DBC is their
  single source;
* ``dead``: an exhaust or turbine-inlet thermocouple reading below 120 °C on a running engine
  (an open or shorted thermocouple reads ambient), and, where the model's estimate holds (the
  diagnoser's :func:`revisit_dead`), more than :data:`DEAD_MARGIN_K` below it (an engine idling
  declutched reads 70-120 °C);
* ``cross_check``: a turbine inlet that disagrees with the median of its bank's cylinders by
  more than ``cross_check_K`` beyond what the model expects (cylinders 1-3 feed the flywheel
  side, 4-6 the gear side);
* ``implausible``: a power or fuel pressure reading that the operating point makes physically
  impossible, whatever the fault (zero power at 1500 rpm and 70 % rack, zero fuel pressure on a
  running engine): a dead or disconnected transmitter;
* ``units``: readings in another unit (every temperature in kelvin or °F, or shifted further
  than intake air can move them; fuel pressures in kPa, psi or Pa), decided by
  :mod:`fdi_expert.units` on the readings together (the diagnoser marks them);
* series only (:class:`fdi_expert.monitor`): ``frozen`` (the exact same value for ``frozen_s``
  seconds or more, on a channel whose noise never repeats a value) and ``spike`` (a jump from
  the previous sample faster than the channel's ``max_rate``), both decided causally, sample
  by sample, so that a live stream and a whole file give the same verdicts.

Each check works on whole arrays, shape (n,) per channel.

>>> import numpy as np
>>> reason_codes({"exhaust_temp_cyl1": np.array([480.0, 1774.97, 22.0, 950.0])},
...              running=np.ones(4, bool))["exhaust_temp_cyl1"].tolist()
[0, 1, 3, 1]
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .arrays import columns, row_nanmedian
from .channels import BANKS, CHANNEL_INDEX, CHANNELS, TEMPERATURES
from .units import PRESSURE_FACTORS, PRESSURE_MISTAKES

REASONS = ("ok", "range", "j1939_error", "dead", "cross_check", "frozen", "spike",
           "implausible", "units", "channel_unit")
TEXT = {          # each follows "<channel>: value ... is"
    "range": "outside the plausible range",
    "j1939_error": "the J1939 'error' indicator (the sensor or its ECU reports a fault)",
    "dead": "an ambient reading on a running engine (open or shorted thermocouple)",
    "cross_check": "in disagreement with its bank's cylinders",
    "frozen": "frozen (the same value for too long)",
    "spike": "a jump faster than physically possible",
    "implausible": "impossible at this operating point (a dead or disconnected transmitter)",
    "units": "in another unit than the channel's (a units mistake)",
    "channel_unit": "about the other temperatures in kelvin or °F (this channel's unit is "
                    "wrong)",
}
ONE_UNIT_K = 60.0
"""A temperature within this of the others' median + 273.15 (or 1.8 x it + 32, and more than
100 K from it) reads in kelvin (°F) while they read °C: its own units mistake."""
DEAD_MARGIN_K = 40.0
"""A reading below ``dead_below_C`` is dead only where it is also this far below the model's
estimate: an engine idling declutched reads 70-120 °C at its turbine inlets, and so does its
model (the shipped one at 700 rpm and 25 % rack); a dead probe reads ambient."""
CODE = {r: i for i, r in enumerate(REASONS)}
SOURCE_CODES = (CODE["j1939_error"],)   # what the source (a decoder) decided: never overwritten

@dataclass(frozen=True, slots=True)
class ValidationSettings:
    dead_below_C: float = 120.0
    cross_check_K: float = 80.0
    # a reading outside [low x estimate - margin, high x estimate + margin] cannot come from
    # any fault of the knowledge base (the worst of them moves power or pressure by tens of %)
    implausible_low: float = 0.3
    implausible_high: float = 3.0
    implausible_margin: tuple[tuple[str, float], ...] = (
        ("engine_power", 10.0), ("fuel_filter_inlet_pressure", 0.15),
        ("pump_inlet_pressure", 0.15))
    frozen_s: float = 30.0
    max_rate: tuple[tuple[str, float], ...] = (
        ("engine_speed", 400.0), ("engine_power", 400.0),
        ("fuel_filter_inlet_pressure", 3.0), ("pump_inlet_pressure", 3.0),
        *((ch, 60.0) for ch in TEMPERATURES))


_DEFAULT_SETTINGS = ValidationSettings()      # frozen: one instance for the callers without


def _code_table(chans: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Per-channel parameters of the per-row checks, as arrays over ``chans``."""
    lo, hi = zip(*(CHANNELS[ch].valid_range for ch in chans))
    temp = np.array([1.0 if ch in TEMPERATURES else 0.0 for ch in chans])
    return {"lo": np.array(lo), "hi": np.array(hi), "temp": temp,
            "temp_cols": np.flatnonzero(temp)}


_TABLES: dict[tuple[str, ...], dict[str, np.ndarray]] = {}


def reason_codes(data: dict[str, np.ndarray], *, running: np.ndarray,
                 settings: ValidationSettings | None = None) -> dict[str, np.ndarray]:
    """Per channel an int8 array of reason codes (0: valid) for the per-row checks: the valid
    range, a dead thermocouple. All channels are checked together, as the columns of one
    array."""
    chans, _, code = reason_matrix(data, running=running, settings=settings)
    return {ch: code[..., j] for j, ch in enumerate(chans)}


def reason_matrix(data: dict[str, np.ndarray], *, running: np.ndarray,
                  settings: ValidationSettings | None = None
                  ) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """:func:`reason_codes` as arrays: (the channels checked, their values (n, C) as float,
    the codes (n, C) int8), column j for ``chans[j]``."""
    s = settings or _DEFAULT_SETTINGS
    chans = tuple(ch for ch in data if ch in CHANNELS)
    if not chans:
        return chans, np.zeros((0, 0)), np.zeros((0, 0), dtype=np.int8)
    tab = _TABLES.get(chans)
    if tab is None:
        tab = _TABLES[chans] = _code_table(chans)
    V = columns([data[ch] for ch in chans], np.shape(data[chans[0]])[0]) \
        if np.ndim(data[chans[0]]) == 1 else \
        np.stack([np.asarray(data[ch], dtype=float) for ch in chans], axis=-1)
    code = np.zeros(V.shape, dtype=np.int8)
    with np.errstate(invalid="ignore"):        # comparisons with NaN are False: no code
        code[(V < tab["lo"]) | (V > tab["hi"])] = CODE["range"]
        dead = (code == 0) & (tab["temp"] > 0) & (V < s.dead_below_C) \
            & np.asarray(running, dtype=bool)[..., None]
        code[dead] = CODE["dead"]
        _one_in_another_unit(V, code, tab["temp_cols"])
    return chans, V, code


def _one_in_another_unit(V: np.ndarray, code: np.ndarray, cols: np.ndarray) -> None:
    """Mark ``channel_unit`` (in place) on a temperature (``cols``: the temperatures' columns)
    that reads like the others (at least four valid ones on the row, their median) in kelvin
    or °F."""
    if cols.size < MIN_OTHERS + 1:
        return
    VT = V[..., cols].reshape(-1, cols.size)
    c0 = code[..., cols].reshape(-1, cols.size)
    ok = np.isfinite(VT) & (c0 == 0)
    enough = ok.sum(axis=1) >= MIN_OTHERS + 1
    if not enough.any():
        return
    M = np.full(VT.shape[0], np.nan)
    M[enough] = row_nanmedian(np.where(ok, VT, np.nan)[enough])
    d = VT - M[:, None]
    # a reading beyond the range that the unit explains is named for its unit (°F at full
    # load reads above any exhaust)
    cand = np.isfinite(VT) & ((c0 == 0) | (c0 == CODE["range"]))
    wrong = cand & enough[:, None] & ((np.abs(d - 273.15) <= ONE_UNIT_K) | (
        (np.abs(VT - (1.8 * M[:, None] + 32.0)) <= ONE_UNIT_K) & (np.abs(d) > 100.0)))
    if wrong.any():
        sub = code[..., cols].reshape(-1, cols.size)
        sub[wrong] = CODE["channel_unit"]
        code[..., cols] = sub.reshape(code[..., cols].shape)


MIN_OTHERS = 3


def mark_source_errors(codes: np.ndarray, errors: Mapping[str, np.ndarray]) -> None:
    """Mark, in place on ``codes`` (n, every channel of the table in table order), the rows
    where the source reported an error for a channel (``errors``: channel -> bool (n,), the
    J1939 decoder's "error" indicator): reason ``j1939_error``, whatever else the row had.

    >>> codes = np.zeros((2, len(CHANNELS)), dtype=np.int8)
    >>> mark_source_errors(codes, {"rack_position": np.array([False, True])})
    >>> [REASONS[c] for c in codes[:, CHANNEL_INDEX["rack_position"]]]
    ['ok', 'j1939_error']
    """
    for ch, rows in errors.items():
        codes[np.asarray(rows, dtype=bool), CHANNEL_INDEX[ch]] = CODE["j1939_error"]


def cross_check(data: dict[str, np.ndarray], estimates: dict[str, np.ndarray],
                codes: dict[str, np.ndarray], *, settings: ValidationSettings | None = None) -> None:
    """Flag turbine inlets that disagree with their bank (in place on ``codes``). The banks
    are checked together, as the columns of one array."""
    s = settings or _DEFAULT_SETTINGS
    banks = [(turb, _BANK_CYLS[turb]) for turb in BANKS
             if turb in data and all(c in data for c in _BANK_CYLS[turb])]
    if not banks:
        return
    n = np.shape(data[banks[0][0]])[0]
    cyls = [c for _, cs in banks for c in cs]
    turbs = [t for t, _ in banks]
    # each cylinder's departure from the model, invalid ones NaN: (n, banks, 3)
    dev = (np.where(columns([codes[c] for c in cyls], n) == 0, columns([data[c] for c in cyls], n),
                    np.nan) - columns([estimates[c] for c in cyls], n)).reshape(n, len(banks), 3)
    a, b, c3 = dev[..., 0], dev[..., 1], dev[..., 2]
    med = a + b + c3 - np.maximum(np.maximum(a, b), c3) - np.minimum(np.minimum(a, b), c3)
    fin = np.isfinite(dev).sum(axis=-1)
    ok = fin >= 2
    two = fin == 2                                      # one cylinder invalid: mean of two
    if two.any():
        med[two] = np.nanmean(dev[two], axis=-1)
    if not ok.any():
        return
    dev_t = (columns([data[t] for t in turbs], n) - columns([estimates[t] for t in turbs], n)) - med
    with np.errstate(invalid="ignore"):
        bad = ok & np.isfinite(dev_t) & (np.abs(dev_t) > s.cross_check_K) \
            & (columns([codes[t] for t in turbs], n) == 0)
    if bad.any():
        for j in np.flatnonzero(bad.any(axis=0)):
            codes[turbs[j]][bad[:, j]] = CODE["cross_check"]


def revisit_dead(data: dict[str, np.ndarray], estimates: dict[str, np.ndarray],
                 codes: dict[str, np.ndarray], *, rows: np.ndarray) -> None:
    """Clear ``dead`` (in place) on ``rows`` (where the estimates hold) where the reading is
    within :data:`DEAD_MARGIN_K` of the model's estimate: a cold exhaust the engine's operating
    point explains is a reading, not an open thermocouple."""
    for ch in TEMPERATURES:
        if ch not in codes or ch not in estimates:
            continue
        c = codes[ch]
        dead = c == CODE["dead"]
        if not dead.any():                  # the usual case: nothing to revisit
            continue
        with np.errstate(invalid="ignore"):
            fine = dead & rows & (
                np.asarray(estimates[ch], dtype=float) - np.asarray(data[ch], dtype=float)
                < DEAD_MARGIN_K)
        c[fine] = 0


_BANK_CYLS = {turb: tuple(f"exhaust_temp_cyl{k}" for k in bank) for turb, bank in BANKS.items()}


def implausible(data: dict[str, np.ndarray], estimates: dict[str, np.ndarray],
                codes: dict[str, np.ndarray], *, running: np.ndarray,
                settings: ValidationSettings | None = None) -> None:
    """Flag power and fuel pressures that the operating point makes impossible (in place).
    The channels are checked together, as the columns of one array."""
    s = settings or _DEFAULT_SETTINGS
    chans = [(ch, m) for ch, m in s.implausible_margin if ch in data and ch in estimates]
    if not chans:
        return
    n = np.shape(data[chans[0][0]])[0]
    v = columns([data[ch] for ch, _ in chans], n)
    e = columns([estimates[ch] for ch, _ in chans], n)
    margin = np.array([m for _, m in chans])
    with np.errstate(invalid="ignore"):
        bad = np.asarray(running, dtype=bool).reshape(n, 1) & np.isfinite(v) & np.isfinite(e) \
            & (e > 2.0 * margin) & (
            (v < s.implausible_low * e - margin) | (v > s.implausible_high * e + margin))
    if bad.any():
        for j in np.flatnonzero(bad.any(axis=0)):
            c = codes[chans[j][0]]
            c[bad[:, j] & (c == 0)] = CODE["implausible"]


class SeriesMemory(NamedTuple):
    """What the series checks remember of one channel between chunks (plain data, so that the
    monitor's state can be saved as JSON): the last finite value and its time, when the current
    run of identical values started and the model's estimate then. A named tuple: made for
    every channel at every sample of a stream, where a dataclass costs more."""

    value: float = float("nan")
    time: float = float("nan")
    run_start: float = float("nan")
    run_estimate: float = float("nan")


_NO_MEMORY = SeriesMemory()


def series_codes(time: np.ndarray, data: dict[str, np.ndarray], codes: dict[str, np.ndarray],
                 memory: dict[str, SeriesMemory], *, estimates: dict[str, np.ndarray],
                 noise: dict[str, float],
                 settings: ValidationSettings | None = None) -> dict[str, SeriesMemory]:
    """Frozen channels and spikes, in place on ``codes``; returns the memory to carry on.

    Causal: a row's verdict depends on that row and the rows before it only (with ``memory``
    holding what the previous chunk left), so a series cut into any chunks gives the same
    verdicts as the whole. A channel is ``frozen`` when it has repeated one value for
    ``frozen_s`` and for twice its last step while the model's estimate of it moved by more than 3
    healthy standard deviations (a quantised sensor on a steady engine repeats values honestly;
    one that does not follow a change of load is stuck). A ``spike`` is a jump from the last finite value
    faster than ``max_rate``. All channels are checked together, column by column of one array.
    """
    s = settings or _DEFAULT_SETTINGS
    rates = dict(s.max_rate)
    chans = [ch for ch in data if ch in codes and ch in CHANNELS
             and CHANNELS[ch].role != "derived"]
    out = dict(memory)
    t = np.asarray(time, dtype=float)
    n = t.size
    if not chans or n == 0:
        return out
    C = len(chans)
    V = np.empty((n, C))
    E = np.full((n, C), np.nan)
    for j, ch in enumerate(chans):
        V[:, j] = data[ch]
        if ch in estimates:
            E[:, j] = estimates[ch]
    m_val, m_time, m_start, m_est = np.array([memory.get(ch, _NO_MEMORY) for ch in chans],
                                             dtype=float).T
    fin = np.isfinite(V)
    if n == 1:
        # one row (a stream): what the general form below gives there, without its indexing:
        # the last finite value is the memory's, and a run starts on this row or before it
        prev_v, prev_t = m_val[None, :], m_time[None, :]
        same = fin & (V == prev_v)
        in_chunk = fin & ~same
        run_start = np.where(in_chunk, t[0], m_start)
        run_est = np.where(in_chunk, E, m_est)
    else:
        rows = np.arange(n)[:, None]
        cols = np.arange(C)[None, :]
        # last finite value before each row (from this chunk or the memory) and its time
        idx = np.where(fin, rows, -1)
        last = np.empty((n, C), dtype=np.int64)
        last[0] = -1
        last[1:] = np.maximum.accumulate(idx[:-1], axis=0)
        has = last >= 0
        li = np.maximum(last, 0)
        prev_v = np.where(has, V[li, cols], m_val)
        prev_t = np.where(has, t[li], m_time)
        same = fin & (V == prev_v)
        # row where the run each row belongs to started (-1: it started in an earlier chunk)
        run_row = np.maximum.accumulate(np.where(fin & ~same, rows, -1), axis=0)
        in_chunk = run_row >= 0
        ri = np.maximum(run_row, 0)
        run_start = np.where(in_chunk, t[ri], m_start)
        run_est = np.where(in_chunk, E[ri, cols], m_est)
    noise_c = np.array([noise.get(ch, np.inf) for ch in chans])
    with np.errstate(invalid="ignore", divide="ignore"):
        moved = np.abs(E - run_est) > 3.0 * noise_c
        # the run lasts frozen_s and at least twice its last step (two readings of one value
        # 10 min apart in a logbook may agree to their last decimal by chance; at 1 Hz the
        # rule is frozen_s, but for a row after a gap longer than half the run)
        lasted = t[:, None] - run_start
        frozen = same & (lasted >= s.frozen_s) & (lasted >= 2.0 * (t[:, None] - prev_t)) \
            & moved
        rate = np.abs(V - prev_v) / (t[:, None] - prev_t)
        limit = np.array([rates.get(ch, np.inf) for ch in chans])
        spike = fin & np.isfinite(rate) & (rate > limit)
    hit = frozen | spike
    if hit.any():                      # rare: only the channels with a verdict are touched
        for col in np.flatnonzero(hit.any(axis=0)):
            code = codes[chans[col]]
            code[frozen[:, col] & (code == 0)] = CODE["frozen"]
            code[spike[:, col] & (code == 0)] = CODE["spike"]
    if n == 1:                         # one row: each channel read there remembers it
        t0 = float(t[0])
        for j, (ok, v, r0, e0) in enumerate(zip(fin[0].tolist(), V[0].tolist(),
                                                 run_start[0].tolist(), run_est[0].tolist())):
            if ok:
                out[chans[j]] = SeriesMemory(v, t0, r0, e0)
        return out
    lastrow = np.max(np.where(fin, rows, -1), axis=0)
    seen = np.flatnonzero(lastrow >= 0)
    if seen.size:
        r = lastrow[seen]
        kept = np.stack([V[r, seen], t[r], run_start[r, seen], run_est[r, seen]], axis=1)
        for j, m in zip(seen.tolist(), kept.tolist()):
            out[chans[j]] = SeriesMemory._make(m)
    return out


_OTHER_UNITS = {"kW": (("W", (1e-3,)),),
                "bar": tuple((m, (1.0 / f,)) for m, (_c, f) in zip(PRESSURE_MISTAKES,
                                                                  PRESSURE_FACTORS))}
"""Smaller units a reading of a channel in this unit is often logged in, and their factors to
it (a reading above the range that one of them brings into it)."""


def unit_hint(ch: str, value: float | None) -> str:
    """'; in W? this channel is in kW' where a reading above the plausible range is inside it
    once read in a smaller unit the channel's is often confused with; else ''."""
    if value is None or not np.isfinite(value):
        return ""
    lo, hi = CHANNELS[ch].valid_range
    unit = CHANNELS[ch].unit
    if value <= hi:
        return ""
    fits = [other for other, factors in _OTHER_UNITS.get(unit, ())
            if any(lo < value * f <= hi for f in factors)]
    # only the units that bring the reading in: 176200 bar is Pa, 176 bar kPa or psi
    return f"; in {' or '.join(fits)}? this channel is in {unit}" if fits else ""


def describe(ch: str, code: int, value: float | None = None,
             expected: float | None = None) -> str:
    """One line for a report: what is wrong with this channel.

    >>> print(describe("pump_inlet_pressure", CODE["implausible"], 0.0, 1.62))  # doctest: +ELLIPSIS
    pump_inlet_pressure: value 0 bar is impossible at this operating point (a dead or ...
    """
    r = REASONS[code]
    unit = CHANNELS[ch].unit
    val = f"value {value:g} {unit} " if value is not None and np.isfinite(value) else ""
    text = TEXT[r]
    if r == "range":
        lo, hi = CHANNELS[ch].valid_range
        text += f" (valid {lo:g}..{hi:g} {unit}{unit_hint(ch, value)})"
    elif expected is not None and np.isfinite(expected) and r in ("implausible", "dead"):
        text = text[:-1] + f"; about {expected:.3g} {unit} expected)"
    return f"{ch}: {val}is {text}: sensor problem, channel excluded"
