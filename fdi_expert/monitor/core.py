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

import dataclasses
import math
import os
import threading
from collections.abc import Callable, Iterable, Iterator, Mapping
from typing import Any, NamedTuple

import numpy as np

from ..arrays import columns
from ..channels import CHANNELS
from ..core.values import MAX_TIME_S, MIN_STEP_S, error_mask, numeric_column
from ..diagnosis import Diagnoser
from ..errors import InputError
from . import memories as M
from . import noise as N
from . import stages as S_
from . import status as St
from .calibration import MemoryCalibration
from .context import Context
from .result import Episode, MonitorResult
from .settings import MonitorSettings
from .stages import PERIOD_SAMPLES
from .state import CountState, MonitorState, settings_identity

CHUNK_ROWS = 65536
NOTES = St.NOTES
_STATE = object()                  # _check's default: the last time of the monitor's state
# Monitor.run: a series longer than this is decided in chunks of this many rows on two threads
OVERLAP_ROWS = 8192


def _cores() -> int:
    """The cores this process may run on (its CPU affinity where the system tells it)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def two_threads(threads: int | None) -> bool:
    """Whether to decide on two threads: ``threads`` 1 or 2, default (None) 2 where this
    process may run on two cores or more."""
    if threads is None:
        return _cores() >= 2
    if threads not in (1, 2):
        raise ValueError(f"threads: expected 1 or 2, got {threads!r}")
    return threads == 2


class _OneBlasThread:
    """The BLAS on one thread per call while any monitor decides chunks (its threads and ours
    would share the cores, and one thread or two then give the same bits): the limit is set
    by the first to enter and lifted by the last to leave, in whatever order they leave."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._users = 0
        self._limit: Any = None

    def __enter__(self) -> None:
        with self._lock:
            if self._users == 0:
                from threadpoolctl import threadpool_limits
                self._limit = threadpool_limits(limits=1, user_api="blas")
            self._users += 1

    def __exit__(self, *exc: Any) -> None:
        with self._lock:
            self._users -= 1
            if self._users == 0 and self._limit is not None:
                self._limit.restore_original_limits()
                self._limit = None


ONE_BLAS_THREAD = _OneBlasThread()


def _num(x: Any) -> str:
    """A time in an error message, every digit kept (a Unix time in %g loses the seconds)."""
    x = float(x)
    return f"{x:.0f}" if x.is_integer() else repr(x)


class Monitor:
    """A diagnoser plus the persistence layer, following one engine."""

    def __init__(self, dx: Diagnoser, settings: MonitorSettings | None = None):
        self.dx = dx
        self.settings = settings or MonitorSettings()
        self.ctx = Context.of(dx, self.settings)
        self.channels: tuple[str, ...] = self.ctx.channels
        self._feed = threading.RLock()         # the stream state: one feeder at a time
        self._state = self.new_state()

    # -- state -------------------------------------------------------------------------------
    def identity(self) -> dict[str, Any]:
        """What a saved state must match: model, knowledge base, threshold and settings."""
        return {"model_sha256": self.dx.model.file.sha256, "kb_sha256": self.dx.kb.sha256,
                "threshold": self.dx.threshold, "settings": settings_identity(self.settings)}

    def new_state(self) -> MonitorState:
        return MonitorState.new(len(self.channels), len(self.ctx.temp))

    def reset(self) -> None:
        """Forget everything: the next sample is a start."""
        with self._feed:
            self._state = self.new_state()

    def state_dict(self, state: MonitorState | None = None) -> dict[str, Any]:
        """The state as plain JSON (versioned); :meth:`from_state` restores it. ``state``: an
        earlier :attr:`current_state` of this monitor instead of the current one."""
        with self._feed:
            return (state or self._state).to_dict(self.identity())

    @property
    def current_state(self) -> MonitorState:
        """The state after the rows fed so far (immutable: a value to keep, e.g. the state
        that covers the results written, for :meth:`state_dict`)."""
        return self._state

    def load_state(self, state: Mapping[str, Any], *, source: str = "state") -> None:
        """Continue from a saved state (it must come from the same model, knowledge base,
        threshold and settings)."""
        if not isinstance(state, Mapping):
            raise InputError(f"{source}: not a monitor state (expected a mapping, got "
                             f"{type(state).__name__})")
        st = MonitorState.from_dict(dict(state), identity=self.identity(), source=source)
        C = len(self.channels)
        m, ch, t, c, s = st.memory, st.change, st.transient, st.clock, st.status
        T = len(self.ctx.temp)
        band_ok = (len(st.lag.low) == len(st.lag.high) == T if st.lag.low or st.lag.high
                   else True)
        if len(m.y) != 2 or any(len(r) != C for r in m.y) or len(st.lag.values) != T \
                or not band_ok:
            raise InputError(f"{source}: the state does not match this knowledge base's channels")
        big = 2 ** 62
        counts_ok = all(0 <= v < big for v in (*[x for r in m.k for x in r], *ch.ref_n,
                                               *st.noise.k,
                                               s.run_on, s.run_off, s.run_anomaly,
                                               c.n_rows, *st.counts.counts.values()))
        sizes = {"k": (len(m.k) == 2 and all(len(r) == C for r in m.k)),
                 "counts": counts_ok,
                 "ma_prev": len(t.ma_prev) == 2, "normal_since": len(m.normal_since) == C,
                 "anchor": len(ch.anchor) in (0, 2),
                 "reference": len(ch.reference) in (0, C) and len(ch.ref_sum) == len(
                     ch.reference) and len(ch.ref_n) == len(ch.reference),
                 "ma_speed": len(t.ma_speed) == len(t.ma_rack),
                 "dts": len(c.dts) <= PERIOD_SAMPLES and all(x > 0 for x in c.dts),
                 "n_rows": c.n_rows >= 0,
                 "fault_status": len(st.fault_status) in (0, len(self.ctx.fault_sets)) and all(
                     0 <= g.run_on < big and 0 <= g.run_off < big for g in st.fault_status),
                 "seen": len(m.seen) in (0, C),
                 "clip_recent": all(len(r) == C for r in m.recent),
                 "noise": all(len(v) in (0, C) for v in (st.noise.y, st.noise.k, st.noise.prev,
                                                         st.noise.prev2))
                 and len(st.noise.y) == len(st.noise.k),
                 "lag_waiting": len(st.lag.waiting) in (0, T),
                 # an episode in progress: its sums per fault and per hypothesis
                 "episode": all(self._episode_fits(e) for e in (
                     s.episode, *(g.episode for g in st.fault_status)) if e is not None)}
        bad = [k for k, ok in sizes.items() if not ok]
        if bad:
            raise InputError(f"{source}: damaged monitor state ({', '.join(bad)} of the wrong "
                             "size or value)")
        with self._feed:
            self._state = st

    def _episode_fits(self, e: Any) -> bool:
        """A saved episode's sums have one value per fault (and per hypothesis, or none where
        the network gives no posterior over them)."""
        F, H = len(self.dx.faults), len(self.dx.net.hypotheses)
        return (len(e.p_sum) == len(e.p_peak) == len(e.g_peak) == F
                and len(e.post_sum) in (0, H) and e.rows >= 0)

    @classmethod
    def from_state(cls, dx: Diagnoser, state: Mapping[str, Any], *,
                   settings: MonitorSettings | None = None) -> Monitor:
        mon = cls(dx, settings)
        mon.load_state(state)
        return mon

    @property
    def rows_seen(self) -> int:
        return self._state.clock.n_rows

    @property
    def last_time(self) -> float | None:
        return self._state.clock.last_time

    def open_episode(self) -> Episode | None:
        """The episode in progress, if any (end None)."""
        ep = self._state.status.episode
        return St.episode_of(self.ctx, ep, None) if ep else None

    def open_episodes(self) -> list[Episode]:
        """The episode in progress as a list (empty or one)."""
        ep = self.open_episode()
        return [ep] if ep else []

    def open_fault_episodes(self) -> list[Episode]:
        """With two faults at once in the network, each ambiguity group's episode in progress
        within the alarm (by start); empty one fault at a time."""
        return open_fault_episodes(self.ctx, self._state)

    def calibration(self, period_s: float) -> tuple[MemoryCalibration, MemoryCalibration]:
        """The (fast, slow) memory calibrations at a sampling period (computed once each)."""
        return self.ctx.calibration(period_s)

    # -- feeding -----------------------------------------------------------------------------
    def update(self, time: Any, samples: Mapping[str, Any], *,
               errors: Mapping[str, Any] | None = None) -> MonitorResult:
        """Feed the next sample(s): ``time`` a number or a sequence (seconds, increasing, after
        the last time fed), ``samples`` channel -> value or sequence of the same length;
        ``errors`` channel -> bool (or bools, one per time) where the source reported an error
        instead of a value (the J1939 decoder's mask): a sensor problem, reason
        ``j1939_error``. Returns the rows of these samples, decided. Threads feeding one
        monitor take turns."""
        with self._feed:
            t, data = self._check(time, samples)
            err = error_mask(errors, t.size) if errors else None
            self._state, res = self._process(self._state, t, data, err, _unknown(samples))
            return res

    def update_chunks(self, chunks: Iterable[Any],
                      prepare: Callable[[Any, float | None], tuple[Any, ...] | None], *,
                      overlap: bool = True) -> Iterator[tuple[Any, MonitorResult]]:
        """:meth:`update` over a sequence of chunks, each chunk's first stages (up to the
        evidence) run on a second thread while the previous chunk's later stages run here, so
        that the two share the machine's cores (numpy releases the GIL in its loops). The rows,
        the state and the errors are those of :meth:`update` chunk by chunk, in the same order.

        ``prepare(chunk, last_time)`` (called on that thread, in order, with the last time
        the monitor will have been fed before this chunk) gives ``(time, samples, errors,
        tag)``, or None to skip the chunk; each decided chunk is yielded as ``(tag,
        result)``. While the generator runs, feed the monitor only through it: a monitor fed,
        reset or given a state meanwhile is a RuntimeError; ``overlap=False`` runs everything
        on this thread (one core)."""
        with self._feed:
            last = self._state
            for tag, res, st in self._decided(self._state, chunks, prepare, overlap):
                if self._state is not last:       # fed, reset or loaded meanwhile
                    raise RuntimeError("the monitor was fed, reset or given a state while "
                                       "update_chunks was deciding its chunks; feed it "
                                       "through update_chunks only until it ends")
                self._state = last = st
                yield tag, res

    def _decided(self, st: MonitorState, chunks: Iterable[Any],
                 prepare: Callable[[Any, float | None], tuple[Any, ...] | None], overlap: bool
                 ) -> Iterator[tuple[Any, MonitorResult, MonitorState]]:
        """:meth:`update_chunks` from the state ``st``: (tag, rows, state after them)."""
        ctx = self.ctx

        def first_stages(st: MonitorState, it: Iterator[Any]) -> tuple[Any, Front] | None:
            for chunk in it:
                got = prepare(chunk, st.clock.last_time)
                if got is None:
                    continue
                time, samples, errors, tag = got
                t, data = self._check(time, samples, last=st.clock.last_time)
                if t.size == 0:
                    continue
                err = error_mask(errors, t.size) if errors else None
                with np.errstate(invalid="ignore", divide="ignore"):
                    return tag, front(ctx, st, t, data, err, _unknown(samples))
            return None

        # the BLAS on one thread per call, with one thread of ours or two: its threads and
        # ours would share the cores, and the two ways give the same bits
        with ONE_BLAS_THREAD:
            it = iter(chunks)
            if not overlap:
                while (got := first_stages(st, it)) is not None:
                    with np.errstate(invalid="ignore", divide="ignore"):
                        st, res = back(ctx, st, got[1])
                    yield got[0], res, st
                return
            from concurrent.futures import ThreadPoolExecutor
            pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="fdi-expert-monitor")
            try:
                pending = pool.submit(first_stages, st, it)
                while (got := pending.result()) is not None:
                    tag, fr = got
                    pending = pool.submit(first_stages, fr.state, it)
                    with np.errstate(invalid="ignore", divide="ignore"):
                        st, res = back(ctx, st, fr)
                    yield tag, res, st
            finally:
                pool.shutdown(wait=True, cancel_futures=True)

    def run(self, time: Any, data: Mapping[str, Any], *,
            errors: Mapping[str, Any] | None = None,
            progress: Callable[[int, int], None] | None = None,
            chunk_rows: int = CHUNK_ROWS, threads: int | None = None) -> MonitorResult:
        """Diagnose a whole series from a fresh start (this monitor's own stream state is left
        as it was): the same rows as :meth:`update` fed the series in any chunks. A series
        longer than :data:`OVERLAP_ROWS` is decided in chunks of that many rows on ``threads``
        threads (1 or 2; default 2 where this process may run on two cores or more): with 2,
        each chunk's first stages overlap the previous chunk's later stages on a second thread
        (:meth:`update_chunks`); the same bits either way."""
        t, d = self._check(time, data, fresh=True)
        err = error_mask(errors, t.size) if errors else {}
        n = t.size
        unknown = _unknown(data)
        if n > OVERLAP_ROWS:
            # the chunks of two threads on one thread too (the same bits either way)
            step = min(chunk_rows, OVERLAP_ROWS)
            overlap = two_threads(threads)

            def prepare(a: int, _last: float | None) -> tuple[Any, ...]:
                sl = slice(a, a + step)
                # the names that are not channels go along, to be warned of as update does
                return (t[sl], {**{ch: v[sl] for ch, v in d.items()},
                                **{k: None for k in unknown}},
                        {ch: v[sl] for ch, v in err.items()}, a)

            parts = []
            for a, part, _st in self._decided(self.new_state(), range(0, n, step), prepare,
                                              overlap):
                parts.append(part)
                if progress:
                    progress(min(a + step, n), n)
            return MonitorResult.concat(parts)
        two_threads(threads)                          # checked on a short series too
        st = self.new_state()
        parts = []
        for a in range(0, max(n, 1), chunk_rows):
            st, part = self._process(st, t[a:a + chunk_rows],
                                     {ch: v[a:a + chunk_rows] for ch, v in d.items()},
                                     {ch: v[a:a + chunk_rows] for ch, v in err.items()},
                                     unknown)
            parts.append(part)
            if progress:
                progress(min(a + chunk_rows, n), n)
        return MonitorResult.concat(parts)

    @property
    def counts(self) -> dict[str, int]:
        """The counts behind the warnings, a copy: rows ``no_inputs``, ``outside``, ``warming``,
        ``invalid:<channel>:<reason>``, ``units:<mistake>``, ``sensor:<id>`` and
        ``condition:<id>`` (probable, 0.5 or more), and the like."""
        return dict(self._state.counts.counts)

    def warnings(self, state: MonitorState | None = None) -> tuple[str, ...]:
        """What the monitor has seen that the engineer should know (counts so far)."""
        return St.warnings(self.ctx, (state or self._state).counts)

    # -- input checks ------------------------------------------------------------------------
    def _check(self, time: Any, samples: Mapping[str, Any], *, fresh: bool = False,
               last: Any = _STATE) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """The samples as arrays, checked; ``last`` the last time fed (default: the state's;
        None after a fresh start)."""
        if last is _STATE:
            last = None if fresh else self._state.clock.last_time
        if isinstance(time, (int, float)) and not isinstance(time, bool) \
                and isinstance(samples, Mapping):
            fast = self._check_one(float(time), samples, last)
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

    def _check_one(self, t: float, samples: Mapping[str, Any], last: float | None
                   ) -> tuple[np.ndarray, dict[str, np.ndarray]] | None:
        """The common live case, one sample of plain numbers, checked without numpy's
        per-call costs; None when anything needs the general path (which also words the
        errors)."""
        if not math.isfinite(t) or abs(t) > MAX_TIME_S:
            return None
        if last is not None and (t <= last or t - last < MIN_STEP_S):
            return None
        names, values = [], []
        for ch, v in samples.items():
            if ch not in CHANNELS:
                continue
            if type(v) is not float and type(v) is not int and not isinstance(v, np.floating):
                return None
            x = float(v)
            if math.isinf(x):
                return None                    # the general path says where
            names.append(str(ch))
            values.append(x)
        row = np.array(values)                 # one array, each channel a one-element view
        return np.array([t]), {ch: row[j:j + 1] for j, ch in enumerate(names)}

    # -- the pipeline ------------------------------------------------------------------------
    def _process(self, st: MonitorState, time: np.ndarray, data: dict[str, np.ndarray],
                 errors: dict[str, np.ndarray] | None = None, unknown: tuple[str, ...] = ()
                 ) -> tuple[MonitorState, MonitorResult]:
        if time.size == 0:
            return st, self._empty(st)
        # NaN is "unobserved" throughout: the stages run under this errstate
        with np.errstate(invalid="ignore", divide="ignore"):
            return pipeline(self.ctx, st, time, data, errors, unknown)

    def _empty(self, st: MonitorState) -> MonitorResult:
        dx = self.dx
        e = np.zeros(0)
        pairs = bool(self.ctx.fault_sets)
        text = np.zeros(0, dtype=object)
        return MonitorResult(e, np.zeros(0, dtype=object), e, np.zeros((0, len(dx.faults))),
                             np.zeros((0, len(dx.sensor_faults))),
                             np.zeros((0, len(dx.condition_faults))), dx.faults, dx.sensor_faults,
                             dx.condition_faults, np.zeros(0, dtype=object),
                             np.zeros(0, dtype=object), np.zeros(0, dtype=object),
                             np.zeros(0, dtype=bool), np.zeros((0, len(self.channels))),
                             self.channels, (), (), St.warnings(self.ctx, st.counts),
                             evidence_whole=np.zeros((0, len(self.channels))),
                             severity=np.zeros((0, 3)),
                             severity_variant=np.zeros(0, dtype=object),
                             filter_dp_rated=np.zeros(0), supply_drop_rated=np.zeros(0),
                             p_mismatch=np.zeros(0),
                             fault_groups=text if pairs else None,
                             second_fault=text if pairs else None,
                             second_severity=np.zeros((0, 3)) if pairs else None,
                             second_variant=text if pairs else None)


def open_fault_episodes(ctx: Context, st: MonitorState) -> list[Episode]:
    """The groups' fault episodes in progress in a state (two faults at once), by start."""
    return sorted((St.episode_of(ctx, g.episode, None) for g in st.fault_status
                   if g.episode is not None), key=lambda e: e.start)


def _unknown(samples: Any) -> tuple[str, ...]:
    """The names given that are not channels (warned of, then ignored)."""
    return tuple(str(k) for k in samples if k not in CHANNELS) if isinstance(samples, Mapping) \
        else ()


class Front(NamedTuple):
    """What the first stages made of a chunk (:func:`front`): the state of those stages after
    it (``state``: a MonitorState whose status, counts and fault_status are still those before
    the chunk) and what the later stages (:func:`back`) read."""

    state: MonitorState
    time: np.ndarray
    sen: Any
    clk: Any
    transient: np.ndarray
    res: Any
    live: Any
    evidence: np.ndarray
    read_whole: np.ndarray
    alternative: Any
    determinate: np.ndarray
    speed: np.ndarray
    rack: np.ndarray
    last_time: float | None              # the clock's last time before the chunk
    unknown: tuple[str, ...]


def pipeline(ctx: Context, st: MonitorState, time: np.ndarray, data: dict[str, np.ndarray],
             errors: dict[str, np.ndarray] | None = None, unknown: tuple[str, ...] = ()
             ) -> tuple[MonitorState, MonitorResult]:
    """Every stage over one chunk of rows, in order: the next state and the rows decided."""
    return back(ctx, st, front(ctx, st, time, data, errors, unknown))


def front(ctx: Context, st: MonitorState, time: np.ndarray, data: dict[str, np.ndarray],
          errors: dict[str, np.ndarray] | None = None, unknown: tuple[str, ...] = ()) -> Front:
    """The stages up to the evidence (sensors, clock, lag, transients, units, residuals, live
    noise, memories, change): they read and write only their own parts of the state, so a
    chunk's :func:`front` can run while the previous chunk's :func:`back` does."""
    n = time.size
    nan = np.full(n, np.nan)
    if not data:
        data = {"engine_speed": nan}
    series, sen = S_.sensors(ctx, st.series, time, data, errors)
    clock, clk = S_.clock(ctx, st.clock, time, sen.usable, sen.ok_inputs)
    usable = sen.usable
    E = columns([sen.est[ch] for ch in ctx.channels], n)
    lag, E, band = S_.lag(ctx, st.lag, E, clk.segments, S_.cooled(ctx, sen, data), time)
    S_.revisit_dead_lagged(ctx, sen, data, E)
    speed = np.where(usable, data.get("engine_speed", nan), np.nan)
    rack = np.where(usable, data.get("rack_position", nan), np.nan)
    transient_st, transient, settling = S_.transients(
        ctx, st.transient, time, speed, rack, usable, clk, None if band is None else band[2])
    upd = usable & ~transient
    units_st, sen = S_.units(ctx, st.units, sen, data, E, upd)
    res = S_.residuals(ctx, sen, E, S_.measured(ctx, sen, data), band, settling)
    noise_st, live = N.noise(ctx, st.noise, res.R, upd, time, clk.period)
    ret = M.returns(ctx, st.memory, res.z, clk.segments, time)
    recent, z = S_.clip(ctx, res.z, live.scale, res.sigma, upd, ret[0], st.memory.recent)
    memory, mem = M.memories(ctx, st.memory, z, upd, ret, time, res.sigma, res.slow_d,
                             live.scale)
    change_st, chg = M.change(ctx, st.change, mem, z, upd, speed, rack, usable, clk, time,
                              res.sigma, res.slow_d, live.scale)
    evidence, whole = M.evidence(ctx, mem, clk.period, usable, chg)
    determinate = usable & np.isfinite(evidence).any(axis=1)
    if whole is None:
        alternative, read_whole = None, np.full(evidence.shape, np.nan)
    else:
        w = M.shared_weights(ctx, mem)
        alternative = (whole, w)
        read_whole = np.where((w > 0) & np.isfinite(whole) & np.isfinite(evidence), whole, np.nan)
    memory = dataclasses.replace(memory, recent=recent)
    new = dataclasses.replace(st, clock=clock, series=series, lag=lag, transient=transient_st,
                              memory=memory, noise=noise_st, units=units_st, change=change_st)
    return Front(new, time, sen, clk, transient, res, live, evidence, read_whole, alternative,
                 determinate, speed, rack, st.clock.last_time, unknown)


def back(ctx: Context, st: MonitorState, fr: Front) -> tuple[MonitorState, MonitorResult]:
    """The stages after the evidence (posteriors, status, episodes, labels, sizes, counts),
    on their own parts of ``st`` (the state before the chunk) and a chunk's :func:`front`:
    the next state and the rows decided."""
    dx = ctx.dx
    time, sen, clk, transient, res, live = fr.time, fr.sen, fr.clk, fr.transient, fr.res, fr.live
    evidence, determinate, speed, rack = fr.evidence, fr.determinate, fr.speed, fr.rack
    read_whole, unknown = fr.read_whole, fr.unknown
    # the memberships' slope per channel: sharper where the memories average white noise (at
    # each row's own sampling period: a chunk of a jittered clock decides as the whole run)
    per = clk.period
    if per.size == 0 or (per == per[0]).all():
        slope = ctx.slopes(float(per[0]) if per.size else 1.0)
    else:
        uniq, inv = np.unique(per, return_inverse=True)
        slope = np.stack([ctx.slopes(float(p)) for p in uniq])[inv.reshape(-1)]
    inf = dx.infer(evidence, determinate, units=sen.v.units, alternative=fr.alternative,
                   slope=slope)
    status_st, status, modes, changes, split_end = St.hysteresis(
        ctx, st.status, time, clk, determinate, transient, inf, sen.v.units)
    status_st, ended = St.episodes(ctx, status_st, time, status, modes, inf, sen.v.units,
                                   split_end)
    fault_st, fault_eps, fault_groups = st.fault_status, [], None
    if ctx.fault_sets:             # two faults at once: each group's episodes in the alarms
        fault_st, ended_f, open_f, fault_groups = St.fault_episodes(
            ctx, st.fault_status, time, clk, determinate, transient, modes, inf)
        fault_eps = ended_f + open_f
    note, top, group = St.labels(ctx, sen, determinate, status, inf)
    sizes = S_.severity(ctx, fr.last_time, time, status, top, inf, sen, res, speed, rack)
    counts = St.counts(ctx, st.counts, time, sen, determinate, inf, live, clk.period, unknown)
    new = dataclasses.replace(fr.state, status=status_st, counts=counts, fault_status=fault_st)
    ep = status_st.episode
    open_ep = [St.episode_of(ctx, ep, None)] if ep else []
    return new, MonitorResult(
        time=time, status=status.astype(object), p_no_fault=inf["p_no_fault"],
        p_fault=inf["p_fault"], p_sensor=inf["p_sensor"], p_condition=inf["p_condition"],
        p_mismatch=inf["p_mismatch"], faults=dx.faults, sensor_faults=dx.sensor_faults,
        condition_faults=dx.condition_faults,
        top_fault=top, group=group, note=note, transient=transient, evidence=evidence,
        evidence_whole=read_whole, severity=sizes.severity, severity_variant=sizes.variant,
        filter_dp_rated=sizes.filter_dp_rated, supply_drop_rated=sizes.supply_drop_rated,
        second_fault=sizes.second, second_severity=sizes.second_severity,
        second_variant=sizes.second_variant,
        channels=ctx.channels, episodes=tuple(ended + open_ep), changes=tuple(changes),
        fault_episodes=tuple(fault_eps), fault_groups=fault_groups,
        warnings=St.warnings(ctx, counts), new_warnings=St.warnings(ctx, CountState(
            {k: n for k, n in counts.counts.items() if k not in st.counts.counts},
            counts.first_seen)) if counts.counts.keys() - st.counts.counts.keys() else ())
