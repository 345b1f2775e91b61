"""Diagnosis over time: persistence, transient suppression, hysteresis, episodes.

A :class:`Monitor` follows one engine. :meth:`Monitor.update` takes the next sample or chunk of
samples and returns their rows, decided at once; :meth:`Monitor.run` is a loop of updates over
a whole series from a fresh start, so a series cut into any chunks, streamed row by row, or
saved and restored half-way (:meth:`Monitor.state_dict`, :meth:`Monitor.from_state`) gives the
rows of the whole-series run. Every stage is causal:

1. sensor validation as for snapshots, plus the series checks (frozen, spike) with their memory;
2. a row is usable when speed and rack are valid and the point is inside the identified range;
   the first usable row after a stretch without usable rows, or after a step of more than
   ``gap_factor`` sampling periods, is a restart: the thermocouple lag starts again from the
   current estimate and the memories forget;
3. residuals against the corrected model, temperature estimates passed through the
   thermocouple lag (each probe's time constant), normalised by the single-sample healthy
   spread (sensor noise plus model error, larger outside the envelope) and clipped to
   ``clip_z``;
4. two EWMA memories per channel, not updated during transients (speed or rack changing fast),
   the ``hold_off_s`` after them and after every restart, and where a channel is unobserved;
   each memory is debiased by the number of samples it has seen and normalised by its healthy
   spread measured on the engine's own healthy data (:mod:`.calibration`): no memory can turn
   a model bias into a symptom; when a channel's fast memory has been back inside its healthy
   band for ``reset_s`` while its slow memory still alarms, the slow memory restarts from the
   fast one's reading (a cleared fault ends promptly);
5. per channel the memory with the larger deviation, its healthy common mode removed, scaled so
   that ``alarm_sigma`` of its spread falls on the knowledge base's ``threshold_z``; memberships
   and posteriors as for snapshots;
6. status with hysteresis: ``fault`` after ``on_s`` with p_no_fault below the threshold, back to
   ``normal`` after ``off_s`` above ``off_threshold``; ``anomaly`` likewise for strong evidence no
   hypothesis explains; ``indeterminate`` where no evidence exists (invalid inputs, outside the
   range, or warming up after a restart); episodes with their leading fault or group.

A Monitor holds the state of one engine: use one per engine (a Monitor is not meant to be fed
by two threads at once; the :class:`~fdi_expert.diagnosis.Diagnoser` it uses is shared safely).
"""

from __future__ import annotations

import math
import statistics
import threading
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

import numpy as np

from ..arrays import columns, nan0, prepend
from ..channels import CHANNEL_INDEX, CHANNELS, ESTIMATED, INPUTS, TEMPERATURES
from ..core.values import MAX_TIME_S, MIN_STEP_S, numeric_column
from ..diagnosis import ANOMALY, Diagnoser
from ..errors import InputError
from ..filters import recursion
from ..model.correction import FADE_SCALE
from ..validation import REASONS, TEXT, series_codes
from .calibration import MemoryCalibration, calibrate, white_uncertainty
from .result import Episode, MonitorResult, StatusChange, format_time
from .settings import MonitorSettings
from .state import Episode_, MonitorState, settings_identity

PERIOD_SAMPLES = 31          # the sampling period is the median of the first steps
CHUNK_ROWS = 65536
NOTES = ("", "no valid engine_speed or rack_position", "engine stopped or below idle",
         "outside the model's identified range", "warming up after a start or a gap")


def _num(x: Any) -> str:
    """A time in an error message, every digit kept (a Unix time in %g loses the seconds)."""
    x = float(x)
    return f"{x:.0f}" if x.is_integer() else repr(x)


class _Readings(NamedTuple):
    """The memories of a chunk as the evidence reads them: ``val`` (2, n, C) the fast and the
    slow memory debiased and divided by their fast spread (NaN before a first update), ``q2``
    (2, n, C) their (model error / fast spread)^2, and the slow memory's debiased value and
    fast spread (n, C) for the change detector."""

    val: np.ndarray
    q2: np.ndarray
    x_slow: np.ndarray
    sf_slow: np.ndarray


class Monitor:
    """A diagnoser plus the persistence layer, following one engine."""

    def __init__(self, dx: Diagnoser, settings: MonitorSettings | None = None):
        self.dx = dx
        self.settings = settings or MonitorSettings()
        kb = dx.kb
        self.channels: tuple[str, ...] = kb.channels
        self._temp = np.array([c for c, ch in enumerate(kb.channels) if ch in TEMPERATURES],
                              dtype=int)
        self._channel_codes = [CHANNEL_INDEX[ch] for ch in self.channels]
        self._fault_ids = np.array(dx.faults, dtype=object)
        self._fault_groups = np.array([" ".join(dx.groups[f]) for f in dx.faults], dtype=object)
        self._input_codes = [CHANNEL_INDEX[ch] for ch in INPUTS]
        sensors = dx.model.file.sensors
        taus = np.array([sensors.tau_of(kb.channels[c]) for c in self._temp])
        # probes of one time constant are lagged together (one group: all of them, by slice)
        groups = [(float(tau), np.flatnonzero(taus == tau)) for tau in np.unique(taus)]
        self._lag_groups: list[tuple[float, Any]] = (
            [(groups[0][0], slice(None))] if len(groups) == 1 else groups)
        self._u = dx.model.file.uncertainty or white_uncertainty(dx.model.file, kb.channels)
        self._noise = {ch: dx.model.file.noise[ch].std for ch in ESTIMATED}
        self._cal: dict[float, tuple[MemoryCalibration, MemoryCalibration]] = {}
        self._lock = threading.Lock()          # the calibration cache
        self._feed = threading.RLock()         # the stream state: one feeder at a time
        self._groups = np.array([[g in dx.groups[f] for g in dx.faults] for f in dx.faults],
                                dtype=float).reshape(len(dx.faults), len(dx.faults))
        self._state = self.new_state()

    # -- state -------------------------------------------------------------------------------
    def identity(self) -> dict[str, Any]:
        """What a saved state must match: model, knowledge base, threshold and settings."""
        return {"model_sha256": self.dx.model.file.sha256, "kb_sha256": self.dx.kb.sha256,
                "threshold": self.dx.threshold, "settings": settings_identity(self.settings)}

    def new_state(self) -> MonitorState:
        C = len(self.channels)
        return MonitorState(lag=[float("nan")] * len(self._temp), ma_prev=[float("nan")] * 2,
                            y=[[0.0] * C, [0.0] * C], k=[[0] * C, [0] * C],
                            normal_since=[float("nan")] * C)

    def reset(self) -> None:
        """Forget everything: the next sample is a start."""
        with self._feed:
            self._state = self.new_state()

    def state_dict(self) -> dict[str, Any]:
        """The state as plain JSON (versioned); :meth:`from_state` restores it."""
        with self._feed:
            return self._state.to_dict(self.identity())

    def load_state(self, state: Mapping[str, Any], *, source: str = "state") -> None:
        """Continue from a saved state (it must come from the same model, knowledge base,
        threshold and settings)."""
        if not isinstance(state, Mapping):
            raise InputError(f"{source}: not a monitor state (expected a mapping, got "
                             f"{type(state).__name__})")
        st = MonitorState.from_dict(dict(state), identity=self.identity(), source=source)
        C = len(self.channels)
        if len(st.y) != 2 or any(len(r) != C for r in st.y) or len(st.lag) != len(self._temp):
            raise InputError(f"{source}: the state does not match this knowledge base's channels")
        big = 2 ** 62
        counts_ok = all(0 <= v < big for v in (*[x for r in st.k for x in r], *st.ref_n,
                                               st.run_on, st.run_off, st.run_anomaly,
                                               st.n_rows, *st.counts.values()))
        sizes = {"k": (len(st.k) == 2 and all(len(r) == C for r in st.k)),
                 "counts": counts_ok,
                 "ma_prev": len(st.ma_prev) == 2, "normal_since": len(st.normal_since) == C,
                 "anchor": len(st.anchor) in (0, 2),
                 "reference": len(st.reference) in (0, C) and len(st.ref_sum) == len(
                     st.reference) and len(st.ref_n) == len(st.reference),
                 "ma_speed": len(st.ma_speed) == len(st.ma_rack),
                 "dts": len(st.dts) <= PERIOD_SAMPLES and all(x > 0 for x in st.dts),
                 "n_rows": st.n_rows >= 0}
        bad = [k for k, ok in sizes.items() if not ok]
        if bad:
            raise InputError(f"{source}: damaged monitor state ({', '.join(bad)} of the wrong "
                             "size or value)")
        with self._feed:
            self._state = st

    @classmethod
    def from_state(cls, dx: Diagnoser, state: Mapping[str, Any], *,
                   settings: MonitorSettings | None = None) -> Monitor:
        mon = cls(dx, settings)
        mon.load_state(state)
        return mon

    @property
    def rows_seen(self) -> int:
        return self._state.n_rows

    @property
    def last_time(self) -> float | None:
        return self._state.last_time

    def open_episode(self) -> Episode | None:
        """The episode in progress, if any (end None)."""
        return self._episode_of(self._state.episode, None) if self._state.episode else None

    # -- calibration -------------------------------------------------------------------------
    def calibration(self, period_s: float) -> tuple[MemoryCalibration, MemoryCalibration]:
        """The (fast, slow) memory calibrations at a sampling period (computed once each)."""
        key = round(float(period_s), 9)
        got = self._cal.get(key)                  # computed already: no lock needed to read
        if got is not None:
            return got
        with self._lock:
            if key not in self._cal:
                self._cal[key] = tuple(calibrate(self._u, self.channels, memory_s=m,  # type: ignore[assignment]
                                                 period_s=key)
                                       for m in self.settings.memories_s)
            return self._cal[key]

    # -- feeding -----------------------------------------------------------------------------
    def update(self, time: Any, samples: Mapping[str, Any]) -> MonitorResult:
        """Feed the next sample(s): ``time`` a number or a sequence (seconds, increasing, after
        the last time fed), ``samples`` channel -> value or sequence of the same length.
        Returns the rows of these samples, decided. Threads feeding one monitor take turns."""
        with self._feed:
            t, data = self._check(time, samples)
            return self._process(self._state, t, data)

    def run(self, time: Any, data: Mapping[str, Any], *,
            progress: Callable[[int, int], None] | None = None,
            chunk_rows: int = CHUNK_ROWS) -> MonitorResult:
        """Diagnose a whole series from a fresh start (this monitor's own stream state is left
        as it was): the same rows as :meth:`update` fed the series in any chunks."""
        t, d = self._check(time, data, fresh=True)
        st = self.new_state()
        n = t.size
        parts = []
        for a in range(0, max(n, 1), chunk_rows):
            parts.append(self._process(st, t[a:a + chunk_rows],
                                       {ch: v[a:a + chunk_rows] for ch, v in d.items()}))
            if progress:
                progress(min(a + chunk_rows, n), n)
        res = MonitorResult.concat(parts)
        return res

    def warnings(self, state: MonitorState | None = None) -> tuple[str, ...]:
        """What the monitor has seen that the engineer should know (counts so far)."""
        return self._warnings(state or self._state)

    # -- input checks ------------------------------------------------------------------------
    def _check(self, time: Any, samples: Mapping[str, Any], *, fresh: bool = False
               ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        if isinstance(time, (int, float)) and not isinstance(time, bool) \
                and isinstance(samples, Mapping):
            fast = self._check_one(float(time), samples, fresh)
            if fast is not None:
                return fast
        try:
            scalar = np.ndim(time) == 0
            t = np.atleast_1d(np.asarray(time, dtype=float))
        except (TypeError, ValueError):
            raise InputError(f"time: expected seconds (a number or a sequence of numbers), got "
                             f"{type(time).__name__}") from None
        if t.ndim != 1:
            raise InputError(f"time: expected one value per sample, got shape {t.shape}")
        if not np.all(np.isfinite(t)) or np.any(np.abs(t) > MAX_TIME_S):
            i = int(np.argmax(~np.isfinite(t) | (np.abs(t) > MAX_TIME_S)))
            raise InputError(f"time[{i}]: expected a finite number of seconds within "
                             f"+-{MAX_TIME_S:g} (Unix times included)")
        if t.size > 1 and not np.all(np.diff(t) > 0):
            i = int(np.argmax(~(np.diff(t) > 0))) + 1
            raise InputError(f"time[{i}]: {_num(t[i])} does not increase (previous "
                             f"{_num(t[i - 1])}); "
                             "expected strictly increasing time")
        if t.size > 1 and np.any(np.diff(t) < MIN_STEP_S):
            i = int(np.argmax(np.diff(t) < MIN_STEP_S)) + 1
            raise InputError(f"time[{i}]: a step of {t[i] - t[i - 1]:g} s; the monitor takes "
                             f"at most {1 / MIN_STEP_S:g} samples per second (resample faster "
                             "data first)")
        last = None if fresh else self._state.last_time
        if last is not None and t.size and t[0] <= last:
            raise InputError(f"time[0]: {_num(t[0])} is not after the last time fed "
                             f"({_num(last)}); "
                             "expected strictly increasing time")
        if last is not None and t.size and t[0] - last < MIN_STEP_S:
            raise InputError(f"time[0]: a step of {t[0] - last:g} s from the last time fed; the "
                             f"monitor takes at most {1 / MIN_STEP_S:g} samples per second")
        if not isinstance(samples, Mapping):
            raise InputError(f"samples: expected a mapping of channel -> values, got "
                             f"{type(samples).__name__}")
        data: dict[str, np.ndarray] = {}
        for ch, v in samples.items():
            if ch not in CHANNELS:
                continue
            try:
                arr = numeric_column(np.atleast_1d(v) if scalar or np.ndim(v) == 0 else v,
                                     source="samples", name=str(ch))
            except InputError:
                raise
            except (ValueError, TypeError):
                raise InputError(f"samples[{ch!r}]: expected a number or a flat sequence of "
                                 "numbers, one per time") from None
            if arr.size != t.size:
                raise InputError(f"samples[{ch!r}]: {arr.size} value(s) for {t.size} time(s); "
                                 "expected one value per time")
            data[str(ch)] = arr
        return t, data

    def _check_one(self, t: float, samples: Mapping[str, Any], fresh: bool
                   ) -> tuple[np.ndarray, dict[str, np.ndarray]] | None:
        """The common live case, one sample of plain numbers, checked without numpy's
        per-call costs; None when anything needs the general path (which also words the
        errors)."""
        if not math.isfinite(t) or abs(t) > MAX_TIME_S:
            return None
        last = None if fresh else self._state.last_time
        if last is not None and (t <= last or t - last < MIN_STEP_S):
            return None
        data: dict[str, np.ndarray] = {}
        for ch, v in samples.items():
            if ch not in CHANNELS:
                continue
            if type(v) is not float and type(v) is not int and not isinstance(v, np.floating):
                return None
            x = float(v)
            data[str(ch)] = np.array([x if math.isfinite(x) else math.nan])
        return np.array([t]), data

    # -- the pipeline ------------------------------------------------------------------------
    def _process(self, st: MonitorState, time: np.ndarray, data: dict[str, np.ndarray]
                 ) -> MonitorResult:
        if time.size == 0:
            return self._empty()
        # NaN is "unobserved" throughout: the private steps below run under this errstate
        with np.errstate(invalid="ignore", divide="ignore"):
            return self._pipeline(st, time, data)

    def _pipeline(self, st: MonitorState, time: np.ndarray, data: dict[str, np.ndarray]
                  ) -> MonitorResult:
        dx, S = self.dx, self.settings
        n = time.size
        nan = np.full(n, np.nan)
        if not data:
            data = {"engine_speed": nan}
        v = dx.validate(data)
        codes = v.codes.copy()
        est = dict(v.prediction.values)
        usable0 = v.inside
        # series checks (causal, with memory)
        raw = {ch: a for ch, a in data.items() if ch in CHANNELS}
        views = {ch: codes[:, CHANNEL_INDEX[ch]] for ch in raw}   # columns: marked in place
        every = bool(usable0.all())
        st.series = series_codes(time, raw, views, st.series, noise=self._noise,
                                 estimates={ch: est[ch] if every else
                                            np.where(usable0, est[ch], np.nan)
                                            for ch in raw if ch in ESTIMATED})
        ok_inputs = v.ok_inputs & np.all(codes[:, self._input_codes] == 0, axis=1)
        usable = usable0 & ok_inputs

        # sampling period and restarts
        t_prev = prepend(st.last_time if st.last_time is not None else np.nan, time[:-1])
        dt = time - t_prev
        period = self._periods(st, dt)
        usable_prev = prepend(st.usable_prev, usable[:-1])
        gap = nan0(dt) > S.gap_factor * period
        restart = usable & (~usable_prev | gap)
        rt0 = st.restart_time if st.restart_time is not None else -np.inf
        restart_time = np.maximum.accumulate(prepend(rt0, np.where(restart, time, -np.inf)))[1:]
        segments = self._segments(usable, restart, period)

        # residuals with lagged temperature estimates
        E = columns([est[ch] for ch in self.channels], n)
        self._lag(st, E, segments, period)
        X = columns([data.get(ch, nan) for ch in self.channels], n)
        R = np.where(codes[:, self._channel_codes] == 0, X, np.nan) - E
        R[~usable] = np.nan
        sigma, slow_d = dx.uncertainty_at(v.prediction.distance, v.prediction.extrapolation,
                                          v.prediction.data_distance)
        z = np.minimum(np.maximum((R - dx.bias) / sigma, -S.clip_z), S.clip_z)   # clip

        # transients (speed or rack changing fast, the hold-off after them and after restarts)
        speed = np.where(usable, data.get("engine_speed", nan), np.nan)
        rack = np.where(usable, data.get("rack_position", nan), np.nan)
        fast_rows = self._fast_rows(st, speed, rack, segments, period)
        lf0 = st.last_fast if st.last_fast is not None else -np.inf
        last_fast = np.maximum.accumulate(prepend(lf0, np.where(fast_rows, time, -np.inf)))[1:]
        transient = usable & (((time - last_fast) <= S.hold_off_s)
                              | ((time - restart_time) <= S.hold_off_s))

        # the memories
        upd = usable & ~transient
        mem = self._memories(st, z, upd, segments, time, sigma, slow_d)
        change = self._change(st, mem, z, upd, speed, rack, usable, restart, time,
                              period, sigma, slow_d)
        evidence = self._evidence(mem, period, usable, change)

        determinate = usable & np.any(np.isfinite(evidence), axis=1)
        inf = dx.infer(evidence, determinate)
        status, changes, episodes = self._hysteresis(st, time, period, determinate, transient,
                                                     inf)
        # notes, top fault, counts
        note = np.full(n, "", dtype=object)
        if not determinate.all():          # (a usable, determinate row has no note)
            note[~v.ok_inputs | ~ok_inputs] = NOTES[1]
            note[ok_inputs & ~v.running] = NOTES[2]
            note[ok_inputs & v.running & ~v.inside] = NOTES[3]
            note[usable & ~determinate] = NOTES[4]
        unexplained = inf["unexplained"] != 0
        anomalous = (np.flatnonzero(unexplained.any(axis=1) & determinate) if unexplained.any()
                     else ())
        for i in anomalous:
            note[i] = "unexplained: " + ", ".join(
                f"{self.channels[c]} {'increase' if inf['unexplained'][i, c] > 0 else 'decrease'}"
                for c in np.flatnonzero(inf["unexplained"][i]))
        pf = inf["p_fault"]
        top = np.full(n, "", dtype=object)
        group = np.full(n, "", dtype=object)
        is_fault = status == "fault"
        if dx.faults and is_fault.any():
            k = np.argmax(nan0(pf[is_fault]), axis=1)
            top[is_fault] = self._fault_ids[k]
            group[is_fault] = self._fault_groups[k]
        self._count(st, time, v, ok_inputs, usable, determinate, codes, inf)
        st.n_rows += n
        st.last_time = float(time[-1])
        st.usable_prev = bool(usable[-1])
        st.restart_time = float(restart_time[-1]) if np.isfinite(restart_time[-1]) else None
        st.last_fast = float(last_fast[-1]) if np.isfinite(last_fast[-1]) else None
        open_ep = [self._episode_of(st.episode, None)] if st.episode else []
        return MonitorResult(time=time, status=status, p_no_fault=inf["p_no_fault"],
                             p_fault=pf, p_sensor=inf["p_sensor"], p_condition=inf["p_condition"],
                             faults=dx.faults, sensor_faults=dx.sensor_faults,
                             condition_faults=dx.condition_faults, top_fault=top, group=group,
                             note=note, transient=transient, evidence=evidence,
                             channels=self.channels, episodes=tuple(episodes + open_ep),
                             changes=tuple(changes), warnings=self._warnings(st))

    def _empty(self) -> MonitorResult:
        dx = self.dx
        e = np.zeros(0)
        return MonitorResult(e, np.zeros(0, dtype=object), e, np.zeros((0, len(dx.faults))),
                             np.zeros((0, len(dx.sensor_faults))),
                             np.zeros((0, len(dx.condition_faults))), dx.faults, dx.sensor_faults,
                             dx.condition_faults, np.zeros(0, dtype=object),
                             np.zeros(0, dtype=object), np.zeros(0, dtype=object),
                             np.zeros(0, dtype=bool), np.zeros((0, len(self.channels))),
                             self.channels, (), (), self._warnings(self._state))

    def _periods(self, st: MonitorState, dt: np.ndarray) -> np.ndarray:
        """The sampling period at each row: the setting, or the median of the first
        PERIOD_SAMPLES steps seen so far (fixed once that many have been seen)."""
        n = dt.size
        if self.settings.period_s is not None:
            return np.full(n, float(self.settings.period_s))
        period = np.empty(n)
        i = 0
        while i < n and len(st.dts) < PERIOD_SAMPLES:
            if np.isfinite(dt[i]) and dt[i] > 0:
                st.dts.append(float(dt[i]))
            period[i] = float(statistics.median(st.dts)) if st.dts else 1.0
            i += 1
        if i < n:
            period[i:] = float(statistics.median(st.dts)) if st.dts else 1.0
        return period

    @staticmethod
    def _segments(usable: np.ndarray, restart: np.ndarray, period: np.ndarray
                  ) -> list[tuple[int, int, bool, float]]:
        """Runs of usable rows of one sampling period: (start, end, starts with a restart,
        period)."""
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

    def _lag(self, st: MonitorState, E: np.ndarray, segments: list[tuple[int, int, bool, float]],
             period: np.ndarray) -> None:
        """Thermocouple lag of the temperature estimates, in place on E's temperature columns."""
        cols = self._temp
        if cols.size == 0:
            return
        lag = np.array(st.lag, dtype=float)
        for a, b, restarted, p in segments:
            x = E[a:b, cols]
            out = np.empty_like(x)
            for tau, j in self._lag_groups:        # probes of one time constant together
                if tau <= 0:
                    out[:, j] = x[:, j]
                    continue
                a_ = 1.0 - math.exp(-p / tau)
                if restarted:                  # start from the current estimate
                    out[0, j] = x[0, j]
                    if b - a > 1:
                        out[1:, j] = recursion(x[0, j], x[1:, j], a_)
                else:
                    out[:, j] = recursion(lag[j], x[:, j], a_)
            E[a:b, cols] = out
            lag = out[-1].copy()
        st.lag = lag.tolist()

    def _fast_rows(self, st: MonitorState, speed: np.ndarray, rack: np.ndarray,
                   segments: list[tuple[int, int, bool, float]], period: np.ndarray
                   ) -> np.ndarray:
        """Rows where the trailing moving average of speed or rack (over ``rate_window_s``,
        since the last restart) changes faster than the settings' rates."""
        S = self.settings
        fast = np.zeros(speed.size, dtype=bool)
        bufs = [list(st.ma_speed), list(st.ma_rack)]
        prev = list(st.ma_prev)
        for a, b, restarted, p in segments:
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
        if segments and segments[-1][1] == speed.size:
            st.ma_speed, st.ma_rack, st.ma_prev = bufs[0], bufs[1], prev
        else:                               # the chunk ends unusable: the next usable row restarts
            st.ma_speed, st.ma_rack, st.ma_prev = [], [], [float("nan"), float("nan")]
        return fast

    def _memories(self, st: MonitorState, z: np.ndarray, upd: np.ndarray,
                  segments: list[tuple[int, int, bool, float]],
                  time: np.ndarray, sigma: np.ndarray, slow_d: np.ndarray
                  ) -> _Readings:
        """The fast and slow memories at every row, debiased and normalised by their own
        calibration (what the evidence and the change detector read)."""
        n, C = z.shape
        S = self.settings
        vals = np.full((2, n, C), np.nan)
        q2s = np.zeros((2, n, C))
        x_slow = np.full((n, C), np.nan)
        sf_slow = np.full((n, C), np.nan)
        y = [np.array(st.y[0], dtype=float), np.array(st.y[1], dtype=float)]
        k = [np.array(st.k[0], dtype=np.int64), np.array(st.k[1], dtype=np.int64)]
        since = np.array(st.normal_since, dtype=float)
        for a, b, restarted, p in segments:
            if restarted:
                y = [np.zeros(C), np.zeros(C)]
                k = [np.zeros(C, dtype=np.int64), np.zeros(C, dtype=np.int64)]
                since = np.full(C, np.nan)
            fast_cal, slow_cal = self.calibration(p)
            lam_f, lam_s = fast_cal.lam, slow_cal.lam
            u = upd[a:b, None] & np.isfinite(z[a:b])
            zz = z[a:b]
            yf, kf = _ewma_frozen(y[0], k[0], zz, u, lam_f)
            # the fast memory's normalised reading, and how long it has been normal
            xf, sf_f, q2_f, vf = _reading(yf, kf, fast_cal, sigma[a:b], slow_d[a:b])
            nf = xf / (sf_f * np.sqrt(1.0 + q2_f))          # over its whole healthy spread
            nf[kf == 0] = np.nan
            normal = np.abs(nf) < S.reset_band
            sn = _since(since, normal, time[a:b])
            ys_, ks_ = _slow_with_resets(y[1], k[1], zz, u, lam_s, xf, sn, time[a:b],
                                         slow_cal, sigma[a:b], slow_d[a:b], S)
            xs_, sf_s, q2_s, vs = _reading(ys_, ks_, slow_cal, sigma[a:b], slow_d[a:b])
            vals[0, a:b], q2s[0, a:b], vals[1, a:b], q2s[1, a:b] = vf, q2_f, vs, q2_s
            x_slow[a:b], sf_slow[a:b] = xs_, sf_s
            y = [yf[-1].copy(), ys_[-1].copy()]
            k = [kf[-1].copy(), ks_[-1].copy()]
            since = sn[-1].copy()
        st.y = [y[0].tolist(), y[1].tolist()]          # plain floats and ints (JSON)
        st.k = [k[0].tolist(), k[1].tolist()]
        st.normal_since = since.tolist()
        return _Readings(vals, q2s, x_slow, sf_slow)

    def _change(self, st: MonitorState, mem: _Readings, z: np.ndarray,
                upd: np.ndarray, speed: np.ndarray, rack: np.ndarray, usable: np.ndarray,
                restart: np.ndarray, time: np.ndarray, period: np.ndarray, sigma: np.ndarray,
                slow_d: np.ndarray) -> np.ndarray:
        """The slow memory's departure from the reference of the current operating point,
        normalised by the noise of both (and a share of the model error), shape (n, C); NaN
        where there is no reference yet.

        The reference is the mean of the normalised residual over the first
        ``change_settle_s`` the engine spends within ``change_radius`` of a point (updated rows
        only); leaving that neighbourhood, a restart or an unusable row starts a new one.
        """
        S = self.settings
        n, C = z.shape
        out = np.full((n, C), np.nan)
        P = columns([speed / FADE_SCALE["engine_speed"], rack / FADE_SCALE["rack_position"]], n)
        nan2 = [float("nan")] * 2
        anchor = list(st.anchor) if len(st.anchor) == 2 else nan2
        a_time = st.anchor_time
        ref = np.array(st.reference, dtype=float) if len(st.reference) == C else np.full(C, np.nan)
        rsum = np.array(st.ref_sum, dtype=float) if len(st.ref_sum) == C else np.zeros(C)
        rn = np.array(st.ref_n, dtype=np.int64) if len(st.ref_n) == C else np.zeros(C, np.int64)
        ref_rows = np.full((n, C), np.nan)
        ref_n = np.zeros((n, C))
        r2 = S.change_radius ** 2
        zz = np.where(np.isfinite(z), z, 0.0)
        for i in range(n):
            if not usable[i]:
                anchor, a_time = nan2, None
                ref, rsum, rn = np.full(C, np.nan), np.zeros(C), np.zeros(C, np.int64)
                continue
            p0, p1 = P[i, 0], P[i, 1]
            if a_time is None or restart[i] or (p0 - anchor[0]) ** 2 + (p1 - anchor[1]) ** 2 > r2:
                anchor, a_time = [float(p0), float(p1)], float(time[i])
                ref, rsum, rn = np.full(C, np.nan), np.zeros(C), np.zeros(C, np.int64)
            if np.isnan(ref[0]):
                if time[i] - a_time < S.change_settle_s:
                    if upd[i]:
                        ok = np.isfinite(z[i])
                        rsum = rsum + zz[i] * ok
                        rn = rn + ok
                    continue
                ref = np.where(rn > 0, rsum / np.maximum(rn, 1), np.nan)
            ref_rows[i] = ref
            ref_n[i] = rn
        st.anchor, st.anchor_time = anchor, a_time
        st.reference = np.asarray(ref, dtype=float).tolist()
        st.ref_sum = np.asarray(rsum, dtype=float).tolist()
        st.ref_n = np.asarray(rn, dtype=np.int64).tolist()
        have = np.isfinite(ref_rows).any(axis=1) & usable
        if not have.any():
            return out
        ps = period[have]
        for p in (ps[:1] if (ps == ps[0]).all() else np.unique(ps)):
            rows = have & (period == p)
            cal = self.calibration(p)[1]
            x, sf = mem.x_slow[rows], mem.sf_slow[rows]
            # the reference's noise: the fast part's over its samples (white-noise bound
            # scaled by the memory's correlation, 1 + 2 sum rho, as V_k carries it)
            infl = cal.V[-1] * (2.0 - cal.lam) / cal.lam
            ref_var = (cal.fast / sigma[rows]) ** 2 * infl / np.maximum(ref_n[rows], 1)
            allow = S.change_allowance * slow_d[rows] / sigma[rows]
            out[rows] = (x - ref_rows[rows]) / np.sqrt(sf ** 2 + ref_var + allow ** 2)
        return out * (S.alarm_sigma / S.change_alarm_sigma)

    def _evidence(self, mem: _Readings, period: np.ndarray, usable: np.ndarray,
                  change: np.ndarray | None = None) -> np.ndarray:
        """Normalised, decorrelated accumulated evidence z*, shape (n, C): per channel, the
        fast memory, the slow memory or the slow memory's change since its reference, which
        ever departs most."""
        vals, q2s = mem.val, mem.q2
        n, C = vals.shape[1:]
        # the fast and the slow memory normalised (their own calibration, in _memories),
        # decorrelated together (one common mode: the fast correlation of the noise)
        cm = self.calibration(float(period[0]) if period.size else 1.0)[0].common_mode
        have_change = change is not None and bool(np.isfinite(change).any())
        stack = [vals[0], vals[1]] + ([change] if have_change else [])
        extra = [q2s[0], q2s[1]] + ([np.zeros((n, C))] if have_change else [])
        zs, _ = cm.remove(np.concatenate(stack), extra=np.concatenate(extra))
        best = zs[:n]
        for part in range(1, len(stack)):
            z = zs[part * n:(part + 1) * n]
            take = np.isnan(best) | (np.abs(nan0(z)) > np.abs(nan0(best)))
            best = np.where(take & np.isfinite(z), z, best)
        best[~usable] = np.nan
        return best * (self.dx.kb.membership["threshold_z"] / self.settings.alarm_sigma)

    # -- status ------------------------------------------------------------------------------
    def _hysteresis(self, st: MonitorState, time: np.ndarray, period: np.ndarray,
                    determinate: np.ndarray, transient: np.ndarray, inf: dict[str, np.ndarray]
                    ) -> tuple[np.ndarray, list[StatusChange], list[Episode]]:
        S, thr = self.settings, self.dx.threshold
        n = time.size
        p0 = inf["p_no_fault"]
        code = inf["status"]
        below = (p0 < thr) & determinate
        above = (p0 > S.off_threshold) & determinate
        unexpl = (code == ANOMALY) & determinate
        on_rows = np.maximum(np.rint(S.on_s / period), 1)
        off_rows = np.maximum(np.rint(S.off_s / period), 1)
        mode = st.mode
        run_on, run_off, run_an = st.run_on, st.run_off, st.run_anomaly
        status = np.empty(n, dtype=object)
        modes = np.empty(n, dtype=object)
        changes: list[StatusChange] = []
        for i in range(n):
            if not determinate[i]:
                status[i] = "indeterminate"
                modes[i] = mode
                continue
            before = mode
            quiet_t = bool(transient[i])
            if mode == "normal":
                run_on = run_on + 1 if (below[i] and not quiet_t) else 0
                run_an = run_an + 1 if (unexpl[i] and not quiet_t) else 0
                if run_on >= on_rows[i]:
                    mode, run_off = "fault", 0
                elif run_an >= on_rows[i]:
                    mode, run_off = "anomaly", 0
            elif mode == "fault":
                run_off = run_off + 1 if above[i] else 0
                if run_off >= off_rows[i]:
                    mode, run_on, run_an = "normal", 0, 0
            else:                                      # anomaly
                run_on = run_on + 1 if (below[i] and not quiet_t) else 0
                run_off = run_off + 1 if (not unexpl[i] and not below[i]) else 0
                if run_on >= on_rows[i]:
                    mode, run_off = "fault", 0
                elif run_off >= off_rows[i]:
                    mode, run_on, run_an = "normal", 0, 0
            if mode != before:
                changes.append(StatusChange(float(time[i]), before, mode))
            status[i] = mode
            modes[i] = mode
        st.mode = mode
        st.run_on, st.run_off, st.run_anomaly = run_on, run_off, run_an
        episodes = self._episodes(st, time, status, modes, inf)
        return status.astype(object), changes, episodes

    def _episodes(self, st: MonitorState, time: np.ndarray, status: np.ndarray,
                  modes: np.ndarray, inf: dict[str, np.ndarray]) -> list[Episode]:
        """Close and open episodes along the chunk; aggregate each episode's rows."""
        dx = self.dx
        out: list[Episode] = []
        n = time.size
        F = len(dx.faults)
        H = inf["posterior"].shape[1]
        # stretches of one mode (indeterminate rows belong to the mode around them)
        cut = prepend(True, modes[1:] != modes[:-1]) if n else np.zeros(0, dtype=bool)
        starts = np.flatnonzero(cut)
        ends = np.append(starts[1:], n)
        for a, b in zip(starts, ends):
            m = modes[a]
            ep = st.episode
            if ep is not None and ep.kind != m:          # the open episode ends here
                out.append(self._episode_of(ep, float(time[a])))
                st.episode = ep = None
            if m == "normal":
                continue
            if ep is None:
                ep = st.episode = Episode_(m, float(time[a]), 0, [0.0] * F, [0.0] * F,
                                           [0.0] * F, [0.0] * H, {})
            rows = np.arange(a, b)[status[a:b] == m]     # determinate rows of the stretch
            if rows.size == 0:
                continue
            pf = nan0(inf["p_fault"][rows])
            ep.rows += int(rows.size)
            ep.p_sum = list(np.asarray(ep.p_sum) + pf.sum(axis=0))
            ep.p_peak = list(np.maximum(ep.p_peak, pf.max(axis=0)))
            ep.g_peak = list(np.maximum(ep.g_peak, (pf @ self._groups.T).max(axis=0)))
            ep.post_sum = list(np.asarray(ep.post_sum) + nan0(inf["posterior"][rows]).sum(axis=0))
            if m == "anomaly":
                un = inf["unexplained"][rows]
                for c in np.flatnonzero((un != 0).any(axis=0)):
                    last = un[:, c][un[:, c] != 0][-1]
                    ep.channels[self.channels[c]] = "increase" if last > 0 else "decrease"
        return out

    def _episode_of(self, ep: Episode_, end: float | None) -> Episode:
        dx = self.dx
        if ep.kind == "anomaly" or not dx.faults:
            return Episode(ep.start, end, ep.kind, channels=dict(ep.channels))
        k = int(np.argmax(ep.p_sum))
        fid = dx.faults[k]
        return Episode(ep.start, end, "fault", fid, dx.groups[fid], float(ep.p_peak[k]),
                       float(ep.g_peak[k]), dx.best_detail(fid, np.asarray(ep.post_sum)))

    # -- warnings ----------------------------------------------------------------------------
    def _count(self, st: MonitorState, time: np.ndarray, v: Any, ok_inputs: np.ndarray,
               usable: np.ndarray, determinate: np.ndarray, codes: np.ndarray,
               inf: dict[str, np.ndarray]) -> None:
        def add(key: str, mask: np.ndarray) -> None:
            k = int(np.count_nonzero(mask))
            if k:
                st.counts[key] = st.counts.get(key, 0) + k
                st.first_seen.setdefault(key, float(time[np.argmax(mask)]))
        add("no_inputs", ~ok_inputs)
        add("outside", ok_inputs & ~v.inside)
        add("warming", usable & ~determinate)
        add("charge_air_fallback", v.prediction.charge_air_fallback & usable)
        add("beyond_envelope", (v.prediction.distance > 0.05) & usable)
        names = tuple(CHANNELS)
        for j in np.flatnonzero(codes.any(axis=0)):           # channels with a code at all
            col = codes[:, j]
            for c in np.unique(col[col > 0]):
                add(f"invalid:{names[j]}:{REASONS[c]}", col == c)
        for kind, ids, p in (("sensor", self.dx.sensor_faults, inf["p_sensor"]),
                             ("condition", self.dx.condition_faults, inf["p_condition"])):
            if not ids:
                continue
            probable = p >= 0.5                              # False on NaN
            for k in np.flatnonzero(probable.any(axis=0)):
                add(f"{kind}:{ids[k]}", probable[:, k])

    def _warnings(self, st: MonitorState) -> tuple[str, ...]:
        c, first = st.counts, st.first_seen
        dx = self.dx
        out = []
        if c.get("no_inputs"):
            out.append(f"{c['no_inputs']} row(s) without a valid engine_speed and rack_position: "
                       "indeterminate (each such stretch restarts the memories)")
        if c.get("outside"):
            out.append(f"{c['outside']} row(s) outside the model's identified range or below "
                       "idle: indeterminate")
        if c.get("warming"):
            out.append(f"{c['warming']} row(s) warming up: after a start or a gap the monitor "
                       f"waits {self.settings.hold_off_s:g} s of steady data before it decides "
                       "(for single samples use 'fdi-expert diagnose')")
        if c.get("charge_air_fallback"):
            out.append(f"{c['charge_air_fallback']} row(s) without charge_air_pressure and "
                       "charge_air_temp: the model, identified with them, used its boost map and "
                       "mean charge-air temperature instead")
        if c.get("beyond_envelope"):
            out.append(f"{c['beyond_envelope']} row(s) outside the identified envelope: the "
                       "correction fades and the uncertainty grows there")
        for key in sorted(k for k in c if k.startswith("invalid:")):
            _, ch, reason = key.split(":")
            out.append(f"{ch}: {c[key]} row(s) {TEXT[reason]}: sensor problem, excluded")
        for key in sorted(k for k in c if k.startswith(("sensor:", "condition:"))):
            kind, f = key.split(":")
            what = ("not an engine fault" if kind == "sensor" else
                    "operating conditions differ from identification; not an engine fault")
            out.append(f"{dx.kb.fault(f).name} probable on {c[key]} row(s) from "
                       f"{format_time(first[key])}: {what}")
        return tuple(out)


def _ewma_frozen(y0: np.ndarray, k0: np.ndarray, z: np.ndarray, u: np.ndarray, lam: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """EWMA down the rows of z (m, C) from y0 (C,), updated only where ``u`` (m, C); frozen
    rows carry the last value. Returns (y, k) at every row, k the updates since the start."""
    m, C = z.shape
    k = k0[None, :] + np.cumsum(u, axis=0)
    y = np.empty((m, C))
    cols = np.arange(C)
    # channels with the same update rows are smoothed together
    if u.all():
        y[:] = recursion(y0, z, lam)
        return y, k
    for mask_bytes in {u[:, c].tobytes() for c in cols}:
        sel = [c for c in cols if u[:, c].tobytes() == mask_bytes]
        rows = np.flatnonzero(u[:, sel[0]])
        if rows.size == 0:
            y[:, sel] = y0[sel]
            continue
        vals = recursion(y0[sel], z[np.ix_(rows, sel)], lam)
        pos = np.searchsorted(rows, np.arange(m), side="right") - 1
        carried = vals[np.maximum(pos, 0)]
        y[:, sel] = np.where(pos[:, None] >= 0, carried, y0[sel][None, :])
    return y, k


def _reading(y: np.ndarray, k: np.ndarray, cal: MemoryCalibration, sigma: np.ndarray,
             slow_d: np.ndarray) -> tuple[np.ndarray, ...]:
    """A memory as read: (debiased value x, its fast spread sf, (model error / sf)^2, x / sf
    with NaN before a first update)."""
    x = y / (1.0 - (1.0 - cal.lam) ** k)
    sf, q2 = cal.parts(np.maximum(k, 1), sigma, slow_d)
    v = x / sf
    v[k == 0] = np.nan
    return x, sf, q2, v


def _since(since0: np.ndarray, normal: np.ndarray, t: np.ndarray) -> np.ndarray:
    """For each row and channel, the time the current run of ``normal`` rows started (NaN when
    not normal); ``since0`` carries a run from before."""
    m, C = normal.shape
    if m == 1:                  # one row (a stream): a run continues or starts here
        return np.where(normal, np.where(np.isfinite(since0), since0, t[0]), np.nan)
    prev = np.vstack([np.zeros((1, C), dtype=bool), normal[:-1]])
    start = np.where(normal & ~prev, t[:, None], np.nan)
    # the first row continues a run from before when that run was normal
    start[0] = np.where(normal[0], np.where(np.isfinite(since0), since0, t[0]), np.nan)
    # forward fill within runs
    idx = np.where(np.isfinite(start), np.arange(m)[:, None], -1)
    last = np.maximum.accumulate(idx, axis=0)
    filled = np.take_along_axis(start, np.maximum(last, 0), axis=0)
    return np.where(normal & (last >= 0), filled, np.nan)


def _slow_with_resets(y0: np.ndarray, k0: np.ndarray, z: np.ndarray, u: np.ndarray, lam: float,
                      x_fast: np.ndarray, since: np.ndarray, t: np.ndarray,
                      cal: MemoryCalibration, sigma: np.ndarray, slow_d: np.ndarray,
                      S: MonitorSettings) -> tuple[np.ndarray, np.ndarray]:
    """The slow memory, restarted from the fast memory's reading where the fast memory has been
    normal for ``reset_s`` while the slow one still alarms (called under the pipeline's
    errstate: NaN readings are expected)."""
    m, C = z.shape
    y, k = _ewma_frozen(y0, k0, z, u, lam)
    # which channels could restart at all in this stretch (one vectorised test first: most
    # stretches have none, and only those channels are walked row by row)
    val = y / (1.0 - (1.0 - lam) ** k) / cal.scale(np.maximum(k, 1), sigma, slow_d)
    possible = u & (k > 0) & (np.abs(val) > S.alarm_sigma) & \
        ((t[:, None] - since) >= S.reset_s) & np.isfinite(x_fast)
    for c in np.flatnonzero(possible.any(axis=0)):
        start = 0
        while True:
            yc, kc = y[start:, c], k[start:, c]
            val = yc / (1.0 - (1.0 - lam) ** kc) / cal.scale(
                np.maximum(kc, 1)[:, None], sigma[start:, c:c + 1], slow_d[start:, c:c + 1],
                cols=[int(c)])[:, 0]
            cand = u[start:, c] & (kc > 0) & (np.abs(nan0(val)) > S.alarm_sigma) & \
                np.isfinite(since[start:, c]) & (t[start:] - since[start:, c] >= S.reset_s) & \
                np.isfinite(x_fast[start:, c])
            hits = np.flatnonzero(cand)
            if hits.size == 0:
                break
            j = start + int(hits[0])
            # the slow memory restarts with the fast memory's reading as its one sample
            y_new = lam * x_fast[j, c]
            y[j, c], k[j, c] = y_new, 1
            if j + 1 < m:
                yy, kk = _ewma_frozen(np.array([y_new]), np.array([1]), z[j + 1:, c:c + 1],
                                      u[j + 1:, c:c + 1], lam)
                y[j + 1:, c], k[j + 1:, c] = yy[:, 0], kk[:, 0]
            start = j + 1
            if start >= m:
                break
    return y, k
