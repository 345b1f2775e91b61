"""Sensor validation before inference: an invalid channel is a sensor problem, never a fault.

Checks, each with a reason code that reports name:

* ``range``: outside the channel's physically plausible range (channels.py);
* ``j1939_not_available`` / ``j1939_error``: the decoded value of a J1939 "not available"
  (raw 0xFF.., e.g. 1774.97 °C, 8191.875 rpm) or "error" (raw 0xFE..) code;
* ``dead``: an exhaust or turbine-inlet thermocouple reading below 120 °C on a running engine
  (an open or shorted thermocouple reads ambient);
* ``cross_check``: a turbine inlet that disagrees with the median of its bank's cylinders by
  more than ``cross_check_K`` beyond what the model expects (cylinders 1-3 feed the flywheel
  side, 4-6 the gear side);
* series only: ``frozen`` (the exact same value for ``frozen_s`` seconds or more, on a channel
  whose noise never repeats a value) and ``spike`` (a jump in and straight back out faster than
  the channel's ``max_rate``).

Each check works on whole arrays, shape (n,) per channel.

>>> import numpy as np
>>> reason_codes({"exhaust_temp_cyl1": np.array([480.0, 1774.97, 1760.5, 950.0])},
...              running=np.ones(4, bool))["exhaust_temp_cyl1"].tolist()
[0, 2, 3, 1]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .channels import CHANNELS, EXHAUST, TEMPERATURES, TURBINES

REASONS = ("ok", "range", "j1939_not_available", "j1939_error", "dead", "cross_check", "frozen",
           "spike")
TEXT = {
    "range": "outside the plausible range",
    "j1939_not_available": "the J1939 'not available' code",
    "j1939_error": "the J1939 'error' code",
    "dead": "reads ambient on a running engine (open or shorted thermocouple)",
    "cross_check": "disagrees with its bank's cylinders",
    "frozen": "frozen (the same value for too long)",
    "spike": "jumps and returns faster than physically possible",
}
CODE = {r: i for i, r in enumerate(REASONS)}

# J1939-71 decoding, 2-byte parameters: (resolution, offset); raw 0xFE00.. is an error
# indicator, 0xFF00.. "not available".
_J1939_2BYTE = {
    "engine_speed": (0.125, 0.0),
    "engine_power": (0.5, 0.0),
    **{ch: (0.03125, -273.0) for ch in TEMPERATURES},
}
# 1-byte parameters decode to single values: (error value, not-available value)
_J1939_1BYTE = {"pump_inlet_pressure": (10.16, 10.2)}      # SPN 94, 4 kPa/bit, gauge


@dataclass(frozen=True, slots=True)
class ValidationSettings:
    dead_below_C: float = 120.0
    cross_check_K: float = 80.0
    frozen_s: float = 30.0
    max_rate: tuple[tuple[str, float], ...] = (
        ("engine_speed", 400.0), ("engine_power", 400.0),
        ("fuel_filter_inlet_pressure", 3.0), ("pump_inlet_pressure", 3.0),
        *((ch, 60.0) for ch in TEMPERATURES))


def _j1939(ch: str, v: np.ndarray) -> np.ndarray:
    code = np.zeros(v.shape, dtype=np.int8)
    if ch in _J1939_2BYTE:
        res, off = _J1939_2BYTE[ch]
        err_lo, na_lo = 0xFE00 * res + off, 0xFF00 * res + off
        code[(v >= err_lo) & (v < na_lo)] = CODE["j1939_error"]
        code[v >= na_lo] = CODE["j1939_not_available"]
    elif ch in _J1939_1BYTE:
        err, na = _J1939_1BYTE[ch]
        code[np.isclose(v, err, atol=1e-6)] = CODE["j1939_error"]
        code[np.isclose(v, na, atol=1e-6)] = CODE["j1939_not_available"]
    return code


def reason_codes(data: dict[str, np.ndarray], *, running: np.ndarray,
                 settings: ValidationSettings | None = None) -> dict[str, np.ndarray]:
    """Per channel an int8 array of reason codes (0: valid) for the per-row checks."""
    s = settings or ValidationSettings()
    out = {}
    for ch, v in data.items():
        if ch not in CHANNELS:
            continue
        v = np.asarray(v, dtype=float)
        code = _j1939(ch, np.nan_to_num(v, nan=-1e300))
        lo, hi = CHANNELS[ch].valid_range
        fin = np.isfinite(v)
        code[(code == 0) & fin & ((v < lo) | (v > hi))] = CODE["range"]
        if ch in TEMPERATURES:
            code[(code == 0) & fin & running & (v < s.dead_below_C)] = CODE["dead"]
        out[ch] = code
    return out


def cross_check(data: dict[str, np.ndarray], estimates: dict[str, np.ndarray],
                codes: dict[str, np.ndarray], *, settings: ValidationSettings | None = None) -> None:
    """Flag turbine inlets that disagree with their bank (in place on ``codes``)."""
    s = settings or ValidationSettings()
    banks = {TURBINES[0]: EXHAUST[:3], TURBINES[1]: EXHAUST[3:]}
    for turb, cyls in banks.items():
        if turb not in data or any(c not in data for c in cyls):
            continue
        dev = [np.where(codes[c] == 0, data[c], np.nan) - estimates[c] for c in cyls]
        a, b, c3 = dev
        med = a + b + c3 - np.maximum(np.maximum(a, b), c3) - np.minimum(np.minimum(a, b), c3)
        fin = np.isfinite(a).astype(int) + np.isfinite(b) + np.isfinite(c3)
        ok = fin >= 2
        two = fin == 2                                  # one cylinder invalid: mean of two
        if two.any():
            med[two] = np.nanmean(np.stack([a[two], b[two], c3[two]]), axis=0)
        if not ok.any():
            continue
        dev = (np.asarray(data[turb], dtype=float) - estimates[turb]) - med
        bad = ok & np.isfinite(dev) & (np.abs(dev) > s.cross_check_K) & (codes[turb] == 0)
        codes[turb][bad] = CODE["cross_check"]


def series_codes(time: np.ndarray, data: dict[str, np.ndarray], codes: dict[str, np.ndarray], *,
                 settings: ValidationSettings | None = None) -> None:
    """Frozen channels and spikes (in place on ``codes``)."""
    s = settings or ValidationSettings()
    rates = dict(s.max_rate)
    n = time.size
    if n < 3:
        return
    dt = np.diff(time)
    for ch, v in data.items():
        if ch not in codes or ch not in CHANNELS or CHANNELS[ch].role == "derived":
            continue
        v = np.asarray(v, dtype=float)
        same = np.r_[False, v[1:] == v[:-1]]            # NaN never equals NaN
        if same.any():
            run_start = np.flatnonzero(np.diff(np.r_[0, same.astype(int)]) == 1)
            run_end = np.flatnonzero(np.diff(np.r_[same.astype(int), 0]) == -1)
            for a, b in zip(run_start, run_end):          # rows a-1 .. b are one value
                if time[b] - time[a - 1] >= s.frozen_s:
                    seg = codes[ch][a - 1:b + 1]
                    seg[seg == 0] = CODE["frozen"]
        if ch in rates:
            with np.errstate(invalid="ignore"):
                r = np.diff(v) / dt
            lim = rates[ch]
            spike = np.zeros(n, dtype=bool)
            spike[1:-1] = (np.abs(r[:-1]) > lim) & (np.abs(r[1:]) > lim) & (r[:-1] * r[1:] < 0)
            codes[ch][spike & (codes[ch] == 0)] = CODE["spike"]


def describe(ch: str, code: int, value: float | None = None) -> str:
    """One line for a report: what is wrong with this channel."""
    r = REASONS[code]
    unit = CHANNELS[ch].unit
    val = f"value {value:g} {unit} " if value is not None and np.isfinite(value) else ""
    extra = ""
    if r == "range":
        lo, hi = CHANNELS[ch].valid_range
        extra = f" (valid {lo:g}..{hi:g} {unit})"
    return f"{ch}: {val}is {TEXT[r]}{extra}: sensor problem, channel excluded"
