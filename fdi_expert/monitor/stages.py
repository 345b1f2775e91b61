"""The monitor's first stages: sensors, clock, thermocouple lag, residuals, transients.

Each stage is a function ``stage(ctx, state, inputs) -> (state', outputs)`` over a chunk of
rows (one row or many: the same code), its state the part of
:class:`~fdi_expert.monitor.state.MonitorState` it owns, never changed in place. The later
stages are in :mod:`.memories` (the EWMA memories, the change detector, the evidence) and
:mod:`.status` (hysteresis, episodes, counts). :class:`~fdi_expert.monitor.core.Monitor` runs
them in order.
"""

from __future__ import annotations

import functools
import math
import statistics
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np

from ..arrays import columns, nan0, prepend
from ..channels import CHANNEL_INDEX, CHANNELS, ESTIMATED, TEMPERATURES
from ..filters import recursion
from ..units import MISTAKES, PRESSURE_MISTAKES, PRESSURES, channels_of, units_mistakes
from ..validation import (
    CODE,
    SOURCE_CODES,
    SeriesMemory,
    mark_source_errors,
    revisit_dead,
    series_codes,
)
from .context import Context
from .state import ClockState, LagState, TransientState, UnitsState

PERIOD_SAMPLES = 31          # the sampling period is the median of the first steps
PERIOD_TOLERANCE = 0.02      # a median within 2 % of the period in use keeps it (jitter)

PRESSURE_CODES = tuple(MISTAKES.index(m) for m in PRESSURE_MISTAKES)
"""The units mistakes of the fuel pressures, which the monitor tells on every usable row."""
Segments = list[tuple[int, int, bool, float]]
"""Runs of usable rows of one sampling period: (start, end, starts with a restart, period)."""


class Sensors(NamedTuple):
    """The sensor stage's verdicts on a chunk: the diagnoser's validation ``v``, the reason
    codes (n, all channels), the model's estimates, rows with valid speed and rack, usable rows
    (valid inputs, running, inside the identified range), and the readings as given (channel
    -> (n,): the largest out of its range tells a units mistake, validation.unit_hint)."""

    v: Any
    codes: np.ndarray
    est: dict[str, np.ndarray]
    ok_inputs: np.ndarray
    usable: np.ndarray
    raw: dict[str, np.ndarray]


class Clock(NamedTuple):
    """The clock stage's view of a chunk: the sampling period per row, restarts (the first
    usable row after a stretch without, or after a gap), when the current stretch started, the
    time since the last usable row before each row (NaN before the first), and the usable
    segments."""

    period: np.ndarray
    restart: np.ndarray
    restart_time: np.ndarray
    since_usable: np.ndarray
    segments: Segments


class Residuals(NamedTuple):
    """Residuals ``R`` (n, C, edge units), normalised ``z`` (not yet clipped), the
    single-sample spread ``sigma`` and the model error ``slow_d`` at each row (n, C), edge
    units."""

    R: np.ndarray
    z: np.ndarray
    sigma: np.ndarray
    slow_d: np.ndarray


def sensors(ctx: Context, series: dict[str, SeriesMemory], time: np.ndarray,
            data: dict[str, np.ndarray], errors: dict[str, np.ndarray] | None = None
            ) -> tuple[dict[str, SeriesMemory], Sensors]:
    """Sensor validation as for snapshots, plus the series checks (frozen, spike) with their
    memory, and the source's errors (``errors``: channel -> bool (n,), no value there); a row
    is usable when speed and rack are valid and the point is inside the identified range."""
    dx = ctx.dx
    if errors:
        data = {**data, **{ch: np.where(m, np.nan, data.get(ch, np.nan))
                           for ch, m in errors.items()}}
    v = dx.validate(data, units=False)          # units: against the lagged estimates, below
    codes = v.codes.copy()
    if errors:
        mark_source_errors(codes, errors)
    est = dict(v.prediction.values)
    usable0 = v.inside
    raw = {ch: a for ch, a in data.items() if ch in CHANNELS}
    views = {ch: codes[:, CHANNEL_INDEX[ch]] for ch in raw}   # columns: marked in place
    every = bool(usable0.all())
    series = series_codes(time, raw, views, series, noise=ctx.noise, settings=ctx.validation,
                          estimates={ch: est[ch] if every else np.where(usable0, est[ch], np.nan)
                                     for ch in raw if ch in ESTIMATED})
    ok_inputs = v.ok_inputs & np.all(codes[:, ctx.input_codes] == 0, axis=1)
    if not ok_inputs.all():
        _not_dead_unknown_speed(codes, v.clean, raw, ~ok_inputs)
    return series, Sensors(v, codes, est, ok_inputs, usable0 & ok_inputs, raw)


def _not_dead_unknown_speed(codes: np.ndarray, clean: dict[str, np.ndarray],
                            raw: Mapping[str, np.ndarray], rows: np.ndarray) -> None:
    """Clear ``dead`` (in place) on ``rows`` whose speed or rack reading is itself a sensor
    problem: "an ambient reading on a running engine" needs the engine known to run. The row
    where the speed jumps from 0 back to running after a stop (a jump faster than physics
    allows) read every probe, still cool, as an open thermocouple: eight warnings after every
    stop."""
    for ch, x in raw.items():
        if ch not in TEMPERATURES:
            continue
        col = codes[:, CHANNEL_INDEX[ch]]
        back = rows & (col == CODE["dead"])
        if back.any():
            col[back] = 0
            if ch in clean:
                clean[ch][back] = np.asarray(x, dtype=float)[back]


def clock(ctx: Context, st: ClockState, time: np.ndarray, usable: np.ndarray,
          ok_inputs: np.ndarray | None = None) -> tuple[ClockState, Clock]:
    """The sampling period (the setting, or the median of the first PERIOD_SAMPLES steps seen,
    fixed once that many have been seen, and kept while the median stays within
    PERIOD_TOLERANCE of it: :func:`period_of`) and the restarts: a step of more than
    ``gap_factor`` periods, or the first usable row after unusable ones when the engine was
    stopped or outside the range in between (``ok_inputs``: rows with speed and rack read), or
    more than ``gap_factor`` periods passed since the last usable row. Rows without a speed or
    rack reading for less than that are rows missing, as in a short gap: the memories go on
    (a blank cell every minute restarted them each time, and the rows warmed up again)."""
    S = ctx.settings
    n = time.size
    t_prev = prepend(st.last_time if st.last_time is not None else np.nan, time[:-1])
    dt = time - t_prev
    dts = list(st.dts)
    if S.period_s is not None:
        period = np.full(n, float(S.period_s))
    else:
        period = np.empty(n)
        i = 0
        while i < n and len(dts) < PERIOD_SAMPLES:
            if np.isfinite(dt[i]) and dt[i] > 0:
                dts.append(float(dt[i]))
            period[i] = period_of(dts)
            i += 1
        if i < n:
            period[i:] = period_of(dts)
    usable_prev = prepend(st.usable_prev, usable[:-1])
    gap = nan0(dt) > S.gap_factor * period
    lu0 = st.last_usable if st.last_usable is not None else -np.inf
    last_usable = np.maximum.accumulate(prepend(lu0, np.where(usable, time, -np.inf)))
    since_usable = time - last_usable[:-1]               # inf before any usable row
    blocked = ~usable if ok_inputs is None else (np.asarray(ok_inputs, dtype=bool) & ~usable)
    lb0 = st.last_blocked if st.last_blocked is not None else -np.inf
    last_blocked = np.maximum.accumulate(prepend(lb0, np.where(blocked, time, -np.inf)))
    interrupted = (last_blocked[:-1] > last_usable[:-1]) | (since_usable > S.gap_factor * period)
    restart = usable & ((~usable_prev & interrupted) | gap)
    rt0 = st.restart_time if st.restart_time is not None else -np.inf
    restart_time = np.maximum.accumulate(prepend(rt0, np.where(restart, time, -np.inf)))[1:]
    new = ClockState(n_rows=st.n_rows + n, last_time=float(time[-1]), dts=tuple(dts),
                     usable_prev=bool(usable[-1]),
                     restart_time=(float(restart_time[-1]) if np.isfinite(restart_time[-1])
                                   else None),
                     last_usable=(float(last_usable[-1]) if np.isfinite(last_usable[-1])
                                  else None),
                     last_blocked=(float(last_blocked[-1]) if np.isfinite(last_blocked[-1])
                                   else None))
    return new, Clock(period, restart, restart_time, since_usable,
                      _segments(usable, restart, period))


@functools.lru_cache(maxsize=256)
def _period_of(dts: tuple[float, ...]) -> float:
    cur = None
    for j in range(1, len(dts) + 1):
        m = float(statistics.median(dts[:j]))
        if cur is None or abs(m - cur) > PERIOD_TOLERANCE * cur:
            cur = m
    return 1.0 if cur is None else cur


def period_of(dts: list[float] | tuple[float, ...]) -> float:
    """The sampling period after the steps ``dts`` (at most PERIOD_SAMPLES): the median of the
    first step, then of the first two, ..., each taken only when it moves more than
    PERIOD_TOLERANCE from the period in use. A regular clock gives its step from the first row
    (the median of equal steps); a jittered one (+-5 % at 10 Hz) a period or two in its first
    rows instead of one for every new median, each of which is a calibration of the memories
    to compute. Replayed from the steps alone, so a run cut into chunks, or resumed from its
    state, gives the same periods. 1 s before any step (remembered: after the first steps a
    stream asks it for the same steps at every update)."""
    return _period_of(tuple(dts))


def _segments(usable: np.ndarray, restart: np.ndarray, period: np.ndarray) -> Segments:
    n = usable.size
    cut = np.zeros(n + 1, dtype=bool)
    cut[0] = True
    cut[1:n] = (usable[1:] != usable[:-1]) | restart[1:] | (period[1:] != period[:-1])
    cut[n] = True
    edges = np.flatnonzero(cut)
    out = []
    for a, b in zip(edges[:-1], edges[1:]):
        if usable[a]:
            out.append((int(a), int(b), bool(restart[a]), float(period[a])))
    return out


def measured(ctx: Context, sen: Sensors, data: Mapping[str, np.ndarray]) -> np.ndarray:
    """The valid readings of the knowledge base's channels, (n, C), NaN where invalid or not
    measured or the row is not usable."""
    return _readings(ctx, sen, data, dead=False)


def cooled(ctx: Context, sen: Sensors, data: Mapping[str, np.ndarray]) -> np.ndarray:
    """The readings a restart may start a probe's lag from, (n, C): the valid ones and those
    read as dead (a probe that cooled during a stop reads below 120 °C on the engine running
    again, as an open one does), NaN elsewhere."""
    return _readings(ctx, sen, data, dead=True)


def _readings(ctx: Context, sen: Sensors, data: Mapping[str, np.ndarray], *, dead: bool
              ) -> np.ndarray:
    """The readings of the knowledge base's channels, (n, C), on usable rows where valid (and,
    with ``dead``, where read as dead), NaN elsewhere."""
    n = sen.usable.size
    nan = np.full(n, np.nan)
    X = columns([data.get(ch, nan) for ch in ctx.channels], n)
    codes = sen.codes[:, ctx.channel_codes]
    X = np.where((codes == 0) | (codes == CODE["dead"]) if dead else codes == 0, X, np.nan)
    X[~sen.usable] = np.nan
    return X


def revisit_dead_lagged(ctx: Context, sen: Sensors, data: Mapping[str, np.ndarray],
                        E: np.ndarray) -> None:
    """Clear ``dead`` (in place, on ``sen.codes``) where the reading is within the validation's
    margin of the temperature estimate through the thermocouple lag (``E`` (n, C)): after a
    step of load the probe lags an estimate that jumped, and a probe of an engine at light
    load reading 117 °C while the steady estimate is already 40 K above is lagging, not
    open."""
    if not (sen.codes == CODE["dead"]).any():
        return
    temps = [(c, ch) for c, ch in enumerate(ctx.channels) if ch in TEMPERATURES and ch in data]
    raw = {ch: np.asarray(data[ch], dtype=float) for _c, ch in temps}
    views = {ch: sen.codes[:, CHANNEL_INDEX[ch]] for _c, ch in temps}
    was = {ch: v == CODE["dead"] for ch, v in views.items()}
    revisit_dead(raw, {ch: E[:, c] for c, ch in temps}, views, rows=sen.usable)
    for ch, v in views.items():
        back = was[ch] & (v == 0)
        if back.any() and ch in sen.v.clean:       # the reading is a reading again
            sen.v.clean[ch][back] = raw[ch][back]


def lag(ctx: Context, st: LagState, E: np.ndarray, segments: Segments, X: np.ndarray,
        time: np.ndarray
        ) -> tuple[LagState, np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray] | None]:
    """The temperature estimates through each probe's thermocouple lag (a copy of ``E`` (n, C)
    with its temperature columns lagged). A restart starts each probe's lag from its reading
    ``X`` (n, C) where it reads below the estimate (after a stop the probe has cooled: it reads
    what it has cooled to, not what the model says now), else from the current estimate. A
    probe without a reading at the restart waits for its first one (in this chunk or a later):
    its lag starts there, from that reading, as at a restart (until then its estimate is the
    model's, and it has no residual to read).

    Where the model could not tell the probes' time constants (``ctx.tau_band``), also the
    estimates through the lowest and the highest of them, (n, len(ctx.temp)) each, for
    :func:`residuals`, and at each row the time of the last (re)start where a probe started
    cold (its bias taken off, more than ``ctx.cold_margin`` below the estimate: it cooled in a
    stop, and heats at its own pace), for :func:`transients`; else None."""
    cols = ctx.temp
    if cols.size == 0:
        return st, E, None
    x = E[:, cols]
    E = E.copy()
    Xt = X[:, cols]
    pieces, waiting = _pieces(segments, Xt, st.waiting)
    E[:, cols], last = _lagged(ctx.lag_groups, st.values, x, pieces, Xt)
    if ctx.tau_band is None:
        return LagState(last, waiting=waiting), E, None
    every = slice(None)
    lo, last_lo = _lagged([(ctx.tau_band[0], every)], st.low or st.values, x, pieces, Xt)
    hi, last_hi = _lagged([(ctx.tau_band[1], every)], st.high or st.values, x, pieces, Xt)
    mid = E[:, cols]
    bias = ctx.dx.bias[cols]
    margin = ctx.cold_margin if ctx.cold_margin is not None else np.zeros(cols.size)
    cold = np.full(time.size, -np.inf)
    for a, _b, _p, start, _w in pieces:
        if start.any() and bool(np.any((Xt[a] - bias < x[a] - margin)[start])):  # not NaN
            cold[a] = time[a]
    c0 = st.cold_time if st.cold_time is not None else -np.inf
    cold_time = np.maximum.accumulate(prepend(c0, cold))[1:]
    last_cold = float(cold_time[-1]) if cold_time.size and np.isfinite(cold_time[-1]) \
        else st.cold_time
    band = (np.minimum(np.minimum(lo, hi), mid), np.maximum(np.maximum(lo, hi), mid),
            cold_time)
    return LagState(last, last_lo, last_hi, last_cold, waiting), E, band


Pieces = list[tuple[int, int, float, np.ndarray, np.ndarray]]
"""Runs of rows the lag goes down in one recursion: (start, end, period, the probes whose lag
starts at the run's first row, the probes that wait for a reading through the run)."""


def _pieces(segments: Segments, X: np.ndarray, waiting: list[bool]
            ) -> tuple[Pieces, list[bool]]:
    """The segments cut where a waiting probe gets its first reading (:func:`lag`), and the
    probes still waiting at the end ([] for none). A restart starts the probes that have a
    reading ``X`` (n, T) there and sets the others waiting."""
    T = X.shape[1]
    w = np.zeros(T, dtype=bool) if len(waiting) != T else np.array(waiting, dtype=bool)
    out: Pieces = []
    for a, b, restarted, p in segments:
        fin = np.isfinite(X[a:b])
        if restarted:
            start, w = fin[0].copy(), ~fin[0]
        else:
            start, w = w & fin[0], w & ~fin[0]
        cur = a
        while True:
            nxt = b
            if w.any():
                hit = np.flatnonzero(fin[cur - a + 1:, w].any(axis=1))
                if hit.size:
                    nxt = cur + 1 + int(hit[0])
            out.append((cur, nxt, p, start, w.copy()))
            if nxt >= b:
                break
            cur = nxt
            start, w = w & fin[cur - a], w & ~fin[cur - a]
    return out, (w.tolist() if w.any() else [])


def _lagged(groups: list[tuple[float, Any]], start: list[float], x: np.ndarray,
            pieces: Pieces, X: np.ndarray) -> tuple[np.ndarray, list[float]]:
    """``x`` (n, T) through first-order lags of the ``groups``' time constants, from ``start``
    (T,), a probe starting at a piece's first row (:func:`_pieces`) from its cooled reading
    ``X`` (n, T) or the estimate (:func:`lag`), a waiting probe at its estimate; rows outside
    the pieces as they are. Also the lags' last values (``start`` where there is no piece)."""
    lagged = np.array(start, dtype=float)
    out_all = x.copy()
    for a, b, p, begin, wait in pieces:
        xs = x[a:b]
        out = np.empty_like(xs)
        for tau, j in groups:                # probes of one time constant together
            if tau <= 0:
                out[:, j] = xs[:, j]
                continue
            a_ = 1.0 - math.exp(-p / tau)
            m, w = begin[j], wait[j]
            if m.all():                    # start from a cooled probe's reading, or the estimate
                x0 = X[a][j]
                out[0, j] = np.where(np.isfinite(x0), np.minimum(x0, xs[0, j]), xs[0, j])
                if b - a > 1:
                    out[1:, j] = recursion(out[0, j], xs[1:, j], a_)
            elif not m.any() and not w.any():
                out[:, j] = recursion(lagged[j], xs[:, j], a_)
            else:                          # some start, some wait, the others go on
                x0 = X[a][j]
                on = recursion(lagged[j], xs[:1, j], a_)[0]
                first = np.where(m, np.where(np.isfinite(x0), np.minimum(x0, xs[0, j]),
                                             xs[0, j]), on)
                got = np.empty((b - a,) + first.shape)
                got[0] = first
                if b - a > 1:
                    got[1:] = recursion(first, xs[1:, j], a_)
                got[:, w] = xs[:, j][:, w]
                out[:, j] = got
        out_all[a:b] = out
        lagged = out[-1].copy()
    return out_all, lagged.tolist()


def units(ctx: Context, st: UnitsState, sen: Sensors, data: Mapping[str, np.ndarray],
          E: np.ndarray, steady: np.ndarray) -> tuple[UnitsState, Sensors]:
    """Units mistakes (:mod:`fdi_expert.units`) decided on steady rows, against the lagged
    estimates ``E`` (n, C) (during a change of load the probes lag the model by tens of
    kelvin), and carried over the rows between (a logger's units do not change with the
    load): those readings marked invalid (reason ``units``) and each row's mistake kept in the
    validation record (``v.units``)."""
    views = {ch: sen.codes[:, CHANNEL_INDEX[ch]] for ch in data if ch in CHANNEL_INDEX}
    est = {ch: E[:, c] for c, ch in enumerate(ctx.channels)}
    if steady.all():            # every row steady: every estimate read (units_mistakes
        found, shift = units_mistakes(data, est)[:2]          # does not write into them)
    elif steady.any():
        found, shift = units_mistakes(data, {ch: np.where(steady, e, np.nan)
                                              for ch, e in est.items()})[:2]
    else:                       # no estimates to read the units against: what it finds then
        found, shift = np.zeros(steady.size, dtype=np.int8), np.full(steady.size, np.nan)
    usable = sen.usable
    # the verdict of the last steady row holds on the rows that are not steady
    idx = np.where(steady, np.arange(found.size), -1)
    last = np.maximum.accumulate(idx)
    carried = np.where(last >= 0, found[np.maximum(last, 0)], st.code)
    carried_shift = np.where(last >= 0, shift[np.maximum(last, 0)], st.shift)
    found = np.where(usable, carried, 0).astype(np.int8)
    other = usable & ~steady
    if other.any() and all(ch in data and ch in est for ch in PRESSURES) and \
            _pressures_high(data, est, other):
        # the fuel pressures lag nothing: a pressure in kPa, psi or Pa is told on every usable
        # row (warming up after a start, a change of load), where no temperature mistake is
        # carried (one mistake a row: the temperatures' stands)
        p_found = units_mistakes({ch: data[ch] for ch in PRESSURES},
                                 {ch: est[ch] for ch in PRESSURES})[0]
        told = other & np.isin(p_found, PRESSURE_CODES) & (
            (found == 0) | np.isin(found, PRESSURE_CODES))
        if told.any():
            found = np.where(told, p_found, found).astype(np.int8)
    shift = np.where(usable, carried_shift, np.nan)
    temps = tuple(ch for ch in TEMPERATURES if ch in data)
    for code in (np.unique(found[found > 0]) if found.any() else ()):
        hit = found == code
        for ch in channels_of(int(code), temps):
            if ch in views:
                col = views[ch]
                col[hit & ~np.isin(col, SOURCE_CODES)] = CODE["units"]
    new = UnitsState(int(carried[-1]), float(carried_shift[-1])) if found.size else st
    if not found.any():
        return new, sen
    return new, sen._replace(v=replace(sen.v, units=found, units_shift=shift))


PRESSURE_SCREEN = 10.0
"""A fuel pressure at least this many times the model's on a row: kPa (100 x), psi (14.5 x)
or Pa (100,000 x) may be what it is in, and the units check looks (a cheap test first)."""


def _pressures_high(data: Mapping[str, np.ndarray], est: Mapping[str, np.ndarray],
                    rows: np.ndarray) -> bool:
    ch = PRESSURES[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        return bool(np.any(np.asarray(data[ch], dtype=float)[rows]
                           > PRESSURE_SCREEN * np.asarray(est[ch], dtype=float)[rows]))


SETTLE_TAUS = math.log(1000.0)
"""A probe has settled to 0.1 % of a step after this many of its time constants."""


def residuals(ctx: Context, sen: Sensors, E: np.ndarray, X: np.ndarray,
              band: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
              settling: np.ndarray | None = None) -> Residuals:
    """Residuals of the valid readings ``X`` against the (lagged) estimates, normalised by the
    single-sample healthy spread (sensor noise plus model error, larger outside the envelope);
    :func:`clip` limits them once the live noise is known.

    With ``band`` (:func:`lag`: the lowest and highest of the estimates through every time
    constant the model allows), on the ``settling`` rows (:func:`transients`: after a restart
    with a cooled probe or a change of load, until the slowest probe the model allows has
    settled), a
    temperature's normalised residual is its distance from the band: a probe that heats after
    a stop or follows a change of load as a probe of the allowed time constants does is no
    symptom. Elsewhere the estimates through the band's ends differ by the estimate's own
    noise only, and the residual is as without a band. ``R`` stays the reading less the
    estimate (the live noise is measured on it)."""
    dx = ctx.dx
    R = X - E
    pred = sen.v.prediction
    sigma, slow_d = dx.uncertainty_at(pred.distance, pred.extrapolation, pred.data_distance)
    if band is None or settling is None or not settling.any():
        return Residuals(R, (R - dx.bias) / sigma, sigma, slow_d)
    cols, rows = ctx.temp, np.flatnonzero(settling)
    dev = R - dx.bias
    Y = X[np.ix_(rows, cols)] - dx.bias[cols]
    dev[np.ix_(rows, cols)] = Y - np.minimum(np.maximum(Y, band[0][rows]), band[1][rows])
    return Residuals(R, dev / sigma, sigma, slow_d)


CLIP_WINDOW = 5
"""Samples a channel's recent level is the median of (this one and the four before)."""
CLIP_MIN_SAMPLES = 3
"""Samples that window must hold for a level; with fewer, the level is 0 (the model's)."""


def clip(ctx: Context, z: np.ndarray, fast_scale: np.ndarray, sigma: np.ndarray,
         upd: np.ndarray, cut: list[tuple[int, int, bool | np.ndarray, float]],
         recent: list[list[float]]) -> tuple[list[list[float]], np.ndarray]:
    """z clipped to ``clip_z`` of a single sample's healthy spread: its fast part (``sigma``
    (n, C), the std z was normalised by, or the identified one times ``fast_scale``, the live
    noise's factor, where that is wider) and its own wander; one sample moves a memory by at
    most lambda times this beyond the channel's recent level or 0, whichever is nearer.

    The recent level is the median of the channel's last :data:`CLIP_WINDOW` samples (this
    one and those before it on the rows ``upd`` that update the memories, since the
    channel's last restart: ``cut``, the segments of :func:`.memories.returns`, a restart of
    every channel or of one back after a gap of its own, as its memories restart;
    ``recent``: those of the chunks before, (CLIP_WINDOW - 1, C), NaN-padded at the front),
    where there are at least :data:`CLIP_MIN_SAMPLES`; else 0. A z is kept as it is within
    the clip around 0 or around that level, or between them, and clipped to the nearer end
    beyond them (the clipped z is monotone in z): a lone outlier is held to the clip, as
    before, while a step of the residual that persists for three samples passes whole, and so
    does its return to 0. Before, every sample of a persistent shift was clipped around 0: a
    5 % injector fault (a 21 K drop, on a model identified on a logbook whose single-sample
    spread is the sensor's 1.5 K) was read as a 9 K drop. Returns (the window for the next chunk, the
    clipped z)."""
    fast = np.maximum(ctx.fast[None, :] * fast_scale / sigma, 1.0)
    lim = ctx.settings.clip_z * np.sqrt(fast ** 2 + (ctx.own_wander[None, :] / sigma) ** 2)
    n, C = z.shape
    H = CLIP_WINDOW - 1
    hist = np.array(recent, dtype=float) if len(recent) == H and all(
        len(r) == C for r in recent) else np.full((H, C), np.nan)
    ext = np.concatenate([hist, np.where(upd[:, None], z, np.nan)])   # z's row r at r + H
    # each channel's samples before its last restart are out of its window
    start = np.zeros((n + H, C), dtype=np.int64)
    for a, _b, restarted, _p in cut:
        if restarted is True:
            start[a + H] = a + H
        elif restarted is not False:
            start[a + H, restarted] = a + H
    start = np.maximum.accumulate(start, axis=0)
    fin = np.isfinite(ext)
    out = np.minimum(np.maximum(z, -lim), lim)
    with np.errstate(invalid="ignore"):
        beyond = (np.abs(z) > lim) & upd[:, None]
    if bool(fin[-H:].all()) and bool((start[-1] <= n).all()):  # usual: the last rows, whole
        tail = ext[-H:].copy()
    else:
        tail = np.full((H, C), np.nan)
        for j in range(C):
            p = np.flatnonzero(fin[:, j])
            keep = p[p >= start[-1, j]][-H:]
            if keep.size:
                tail[H - keep.size:, j] = ext[keep, j]
    for c in np.flatnonzero(beyond.any(axis=0)):
        rows = np.flatnonzero(beyond[:, c])
        p = np.flatnonzero(fin[:, c])              # the channel's samples, in ext rows
        at = rows + H
        k = np.searchsorted(p, at, side="right")   # samples up to each row, itself included
        idx = k[:, None] - CLIP_WINDOW + np.arange(CLIP_WINDOW)[None, :]
        ok = idx >= 0
        src = p[np.maximum(idx, 0)]
        ok &= src >= start[at, c][:, None]
        win = np.where(ok, ext[src, c], np.nan)
        count = ok.sum(axis=1)
        srt = np.sort(win, axis=1)                 # NaN last
        m = np.arange(rows.size)
        lo = srt[m, np.maximum(count - 1, 0) // 2]
        hi = srt[m, np.maximum(count, 1) // 2]
        level = np.where(count >= CLIP_MIN_SAMPLES,
                         np.where(count % 2 == 1, lo, 0.5 * (lo + hi)), 0.0)
        d = lim[rows, c]
        out[rows, c] = np.clip(z[rows, c], np.minimum(level, 0.0) - d,
                               np.maximum(level, 0.0) + d)
    return tail.tolist(), out


def transients(ctx: Context, st: TransientState, time: np.ndarray, speed: np.ndarray,
               rack: np.ndarray, usable: np.ndarray, clk: Clock,
               cold_time: np.ndarray | None = None
               ) -> tuple[TransientState, np.ndarray, np.ndarray | None]:
    """Rows in a transient: where the trailing moving average of speed or rack (over
    ``rate_window_s``, since the last restart) changes faster than the settings' rates, and
    the ``hold_off_s`` after such a row and after every restart. With ``cold_time``
    (:func:`lag`, where the model could not tell its thermocouples' time constants), also the
    rows within :data:`SETTLE_TAUS` of the slowest of them after such a row or after a
    restart with a cooled probe (the probes may still be settling there: :func:`residuals`);
    else None."""
    S = ctx.settings
    fast = np.zeros(speed.size, dtype=bool)
    bufs = [list(st.ma_speed), list(st.ma_rack)]
    prev = list(st.ma_prev)
    for a, b, restarted, p in clk.segments:
        k = max(int(round(S.rate_window_s / p)), 1)
        if restarted:
            bufs, prev = [[], []], [float("nan"), float("nan")]
        ma = []
        # samples of the window since the restart: a rate needs a full window
        seen = len(bufs[0]) + np.arange(1, b - a + 1)
        for j, x in enumerate((speed[a:b], rack[a:b])):
            xs = np.concatenate((np.asarray(bufs[j][-(k - 1):] if k > 1 else [],
                                            dtype=float), x))
            pad = np.concatenate((np.full(k - 1, np.nan), xs))
            # the window ending at each row of x: rows of pad[j .. j + k - 1]
            first = pad.size - x.size - k + 1
            win = (pad[first:][None, :] if x.size == 1 else
                   pad[first + np.arange(x.size)[:, None] + np.arange(k)[None, :]])
            m_ = win.sum(axis=1) / k            # win.mean(axis=1), without its wrapper
            gaps = np.isnan(m_)                 # windows reaching back before a restart
            if gaps.any():
                m_[gaps] = np.nanmean(win[gaps], axis=1)
            ma.append(m_)
            bufs[j] = xs[-(k - 1):].tolist() if k > 1 else []
        f = np.zeros(b - a, dtype=bool)
        for j, (m_, lim) in enumerate(zip(ma, (S.speed_rate, S.rack_rate))):
            before = prepend(prev[j], m_[:-1])
            f |= np.abs(m_ - before) / p > lim             # False where NaN
        fast[a:b] = f & (seen > k)
        prev = [float(ma[0][-1]), float(ma[1][-1])]
    lf0 = st.last_fast if st.last_fast is not None else -np.inf
    last_fast = np.maximum.accumulate(prepend(lf0, np.where(fast, time, -np.inf)))[1:]
    transient = usable & (((time - last_fast) <= S.hold_off_s)
                          | ((time - clk.restart_time) <= S.hold_off_s))
    settling = None
    if ctx.tau_band is not None and cold_time is not None:
        w = SETTLE_TAUS * ctx.tau_band[1]
        settling = usable & (((time - last_fast) <= w) | ((time - cold_time) <= w))
    lf = float(last_fast[-1]) if np.isfinite(last_fast[-1]) else None
    if clk.segments and clk.segments[-1][1] == speed.size:
        new = TransientState(bufs[0], bufs[1], prev, lf)
    else:                               # the chunk ends unusable: the next usable row restarts
        new = TransientState([], [], [float("nan"), float("nan")], lf)
    return new, transient, settling


SEVERITY_EVERY_S = 60.0
"""The monitor sizes the leading fault on the first fault row of each minute of the clock."""


@dataclass(frozen=True, slots=True)
class Sizes:
    """What :func:`severity` sized: the leading fault's severity (n, 3) and variant (n,), the
    filter differential pressure and the fall of the fuel supply pressure measured there, each
    brought to the rated point (n,); with
    two faults at once in the network, the second probable fault (n,) ("" where none), its
    severity (n, 3) and variant (n,) (None one fault at a time)."""

    severity: np.ndarray
    variant: np.ndarray
    filter_dp_rated: np.ndarray
    supply_drop_rated: np.ndarray
    second: np.ndarray | None = None
    second_severity: np.ndarray | None = None
    second_variant: np.ndarray | None = None


def severity(ctx: Context, last_time: float | None, time: np.ndarray, status: np.ndarray,
             top: np.ndarray, inf: dict[str, np.ndarray], sen: Sensors, res: Residuals,
             speed: np.ndarray, rack: np.ndarray) -> Sizes:
    """The severity of the row's leading fault (its most probable variant) with its 90 %
    interval (:mod:`fdi_expert.severity`), from the row's own residuals, on the first row of
    each :data:`SEVERITY_EVERY_S` of the clock where that row is a ``fault`` row
    (``last_time``: the row before this chunk); NaN on every other row. And the variant sized
    (:func:`variant_label`: ``cylinder=2 direction=decrease``, ``mode=lhv_down``; "" for a fault
    without variants and on the rows not sized). A trend of these over running hours is what
    ``prognose`` reads, one per variant. On the same rows, the filter differential pressure
    the two pressures measure, brought to the rated point by the model's healthy flow law
    (:func:`fdi_expert.indicators.measured_filter_dp_rated`), and how far the pump inlet
    pressure has fallen below its healthy estimate, brought to the rated point by the model's
    law (:func:`fdi_expert.indicators.measured_supply_drop_rated`): what ``prognose`` maps the
    clog's and the lift pump's limits by, without the model's sizing of them.

    With two faults at once in the network (``ctx.fault_sets``), a second engine fault
    (:meth:`~fdi_expert.diagnosis.Diagnoser.second_fault`: of an ambiguity group other than the
    leading one's, the group at least 0.5 probable, varying another parameter) is sized too,
    the two together
    (:func:`fdi_expert.severity.estimate_together`: each on the residuals less the other's
    effect at its size). Each interval is then the one given the other's size."""
    from ..faults import CATALOGUE, FaultSpec
    from ..severity import MONITOR_GRID, estimate_severity, estimate_together

    dx = ctx.dx
    n = time.size
    out = np.full((n, 3), np.nan)
    label = np.full(n, "", dtype=object)
    pairs = bool(ctx.fault_sets)
    second = np.full(n, "", dtype=object) if pairs else None
    out2 = np.full((n, 3), np.nan) if pairs else None
    label2 = np.full(n, "", dtype=object) if pairs else None
    dp_rated = np.full(n, np.nan)
    supply_rated = np.full(n, np.nan)
    sizes = Sizes(out, label, dp_rated, supply_rated, second, out2, label2)
    is_fault = (status == "fault") & (top != "")
    if not is_fault.any():
        return sizes
    slot = np.floor(time / SEVERITY_EVERY_S)
    prev = np.r_[np.floor(last_time / SEVERITY_EVERY_S) if last_time is not None else -np.inf,
                 slot[:-1]]
    # the first row of each slot, where it is a fault row: decided by the row's time and the
    # one before it only, so that any chunking gives the same rows
    idx = np.flatnonzero(is_fault & (slot != prev))
    if not idx.size:
        return sizes
    pred = sen.v.prediction
    fast_slow = dx.uncertainty_at(pred.distance[idx],
                                  {k: np.asarray(v)[idx] for k, v in pred.extrapolation.items()}
                                  if pred.extrapolation else None,
                                  None if pred.data_distance is None else pred.data_distance[idx])
    sigma, common = dx.severity_sigma(pred.distance[idx], fast_slow)
    R = res.R[idx] - dx.bias
    chans = ctx.channels
    if ("fuel_filter_inlet_pressure" in chans and "pump_inlet_pressure" in chans
            and "fuel_filter_dp" in sen.est):
        from ..indicators import measured_filter_dp_rated
        a, b = chans.index("fuel_filter_inlet_pressure"), chans.index("pump_inlet_pressure")
        est = np.asarray(sen.est["fuel_filter_dp"], dtype=float)[idx]
        # the measured dp: the two readings (residual plus estimate), their estimates' dp
        dp_rated[idx] = measured_filter_dp_rated(dx.model, res.R[idx, a] - res.R[idx, b] + est,
                                                 est)
    if "pump_inlet_pressure" in chans:
        from ..indicators import measured_supply_drop_rated
        # the healthy value (estimate plus healthy bias) less the reading: minus the residual
        supply_rated[idx] = measured_supply_drop_rated(
            dx.model, -R[:, chans.index("pump_inlet_pressure")], speed[idx], rack[idx])
    by_spec: dict[tuple[FaultSpec, FaultSpec | None], list[int]] = {}
    for j, i in enumerate(idx):
        f = str(top[i])
        if f not in CATALOGUE:
            continue
        spec = FaultSpec(f, **dx.best_detail(f, inf["posterior"][i]))
        other = dx.second_fault(f, inf["posterior"][i]) if pairs else None
        spec2 = (FaultSpec(other, **dx.best_detail(other, inf["posterior"][i]))
                 if other is not None else None)
        by_spec.setdefault((spec, spec2), []).append(j)

    for (spec, spec2), js in by_spec.items():
        jj = np.array(js)
        args = (speed[idx[jj]], rack[idx[jj]], R[jj], sigma[jj], ctx.channels)
        if spec2 is None:
            now, low, high = estimate_severity(dx.model, spec, *args, common=common[jj],
                                               grid=MONITOR_GRID)
        else:
            assert out2 is not None and label2 is not None and second is not None
            (now, low, high), two = estimate_together(dx.model, spec, spec2, *args,
                                                      common=common[jj], grid=MONITOR_GRID)
            out2[idx[jj]] = np.column_stack(two)
            sized2 = idx[jj][np.isfinite(two[0])]
            second[sized2] = spec2.fault
            label2[sized2] = variant_label(spec2)
        out[idx[jj]] = np.column_stack([now, low, high])
        sized = idx[jj][np.isfinite(now)]               # "" where nothing was sized
        label[sized] = variant_label(spec)
    return sizes


def variant_label(spec: Any) -> str:
    """The variant of a fault spec as ``key=value`` pairs (``cylinder=2 direction=decrease``,
    ``mode=lhv_down``); "" for a fault without variants."""
    return " ".join(f"{k}={v}" for k, v in spec.detail().items() if v is not None)

