"""Running a monitor over a source: a file in chunks, rows arriving on a pipe, or a CAN bus;
results written as they are decided; the state saved and resumed.

:class:`MonitorRun` ties a :class:`~fdi_expert.monitor.core.Monitor` to a results writer and a
state file. The state file holds the monitor's state, the length of the results file it covers
and the time origin of ISO times, written atomically (temporary file, rename) after the results
are flushed to disk. On a restart with the same state file the results file is cut back to
that length and rows the state has already covered are skipped (by time), so whether the input
is fed again from its start or from where it stopped, the results equal an uninterrupted
run's: no row lost, none duplicated.

:func:`run_monitor` is the whole run the ``monitor`` command makes: it restores the state,
opens the results (a whole file written through a rename; appended, and cut back on a restart,
when the run is resumable or its source is live; standard output), feeds the source (a CSV or
Parquet file in chunks, rows arriving on standard input, a J1939 bus) and, however the run ends
(done, a bad row, Ctrl-C, SIGTERM turned into an exception by the caller), saves the state
covering the rows decided and closes the results: a run that failed before deciding any row
leaves no state and no results file. The adapters (:mod:`fdi_expert.io`) are imported in the
functions that open them, so that importing the monitor imports none.
"""

from __future__ import annotations

import copy
import json
import os
import sys
import time as _time
import warnings
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..core.files import atomic_path, atomic_write_text
from ..core.jsonout import dumps
from ..core.values import Series
from ..errors import InputError
from .core import Monitor, two_threads
from .result import Episode, MonitorResult, StatusChange, format_time
from .status import NOTES, sensor_counts

RUN_KIND = "fdi-expert-monitor-run"
RUN_VERSION = 1


@dataclass(slots=True)
class RunSummary:
    """What a run decided: rows read, written and skipped (covered by the state), the episodes
    that ended, the indeterminate rows (warming up after a start or a gap apart: those are
    ``warming_rows``)."""

    rows_in: int = 0
    rows_out: int = 0
    rows_skipped: int = 0
    episodes: list[Episode] = field(default_factory=list)
    fault_episodes: list[Episode] = field(default_factory=list)   # two faults at once
    indeterminate_rows: int = 0
    warming_rows: int = 0


def load_run_state(path: str | Path, mon: Monitor
                   ) -> tuple[int | None, str | None, str | None] | None:
    """Restore a monitor from a state file; (results length, time origin, SHA-256 of those
    results), or None when the file does not exist."""
    p = Path(path)
    if not p.exists():
        return None
    try:
        d = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{p}: not a monitor state file ({exc})") from None
    if not isinstance(d, dict) or d.get("kind") != RUN_KIND or d.get("version") != RUN_VERSION:
        lib = isinstance(d, dict) and d.get("kind") == "fdi-expert-monitor-state"
        raise InputError(f"{p}: not a monitor state file (expected kind '{RUN_KIND}', version "
                         f"{RUN_VERSION})" + (": this is a library Monitor's state_dict(); "
                                              "--state takes the file monitor --state writes, "
                                              "whose 'monitor' part is such a state"
                                              if lib else ""))
    out = d.get("out_bytes")
    origin = d.get("time_origin")
    if out is not None and (isinstance(out, bool) or not isinstance(out, int) or out < 0):
        raise InputError(f"{p}: out_bytes: expected a whole number of bytes (0 or more), got "
                         f"{out!r}")
    digest = d.get("out_sha256")
    if digest is not None and (not isinstance(digest, str) or len(digest) != 64):
        raise InputError(f"{p}: out_sha256: expected the SHA-256 of the results (64 hex digits), "
                         f"got {digest!r}")
    if origin is not None and not isinstance(origin, str):
        raise InputError(f"{p}: time_origin: expected an ISO 8601 time or null, got {origin!r}")
    if not isinstance(d.get("monitor"), dict):
        raise InputError(f"{p}: monitor: expected the monitor's state (an object), got "
                         f"{type(d.get('monitor')).__name__}")
    # the counts behind the warnings start again: a run's warnings (and --fail-on) are about
    # the rows it decides, not those of the runs before it
    mon.load_state({**d["monitor"], "counts": {}, "first_seen": {}}, source=str(p))
    return out, origin, digest


def save_run_state(path: str | Path, mon: Monitor, *, out_bytes: int | None,
                   time_origin: str | None, out_sha256: str | None = None,
                   state: Any = None) -> None:
    """Write a run's state file: the monitor's state (``state``: an earlier
    :attr:`Monitor.current_state` instead of the current one) and the results it covers."""
    atomic_write_text(path, dumps({"kind": RUN_KIND, "version": RUN_VERSION,
                                   "out_bytes": out_bytes, "out_sha256": out_sha256,
                                   "time_origin": time_origin,
                                   "monitor": mon.state_dict(state)}))


class MonitorRun:
    """A monitor, a results writer (or none) and a state file (or none).

    ``on_result(result, text_times)`` is called for every decided chunk (for status changes,
    episodes and plots); ``state_every_s`` is wall-clock seconds between state saves.
    """

    def __init__(self, mon: Monitor, *, writer: Any, state_path: str | None,
                 state_every_s: float = 10.0,
                 on_result: Callable[[MonitorResult, Any], None] | None = None,
                 time_origin: str | None = None):
        self.mon = mon
        self.writer = writer
        self.state_path = state_path
        self.state_every_s = state_every_s
        self.on_result = on_result
        self.time_origin = time_origin
        self.summary = RunSummary()
        self._last_save = _time.monotonic()
        # what a saved state covers: the monitor's state after the last chunk whose rows are
        # all written, with the results' length and hash then (a run stopped while a chunk
        # was being decided or written saves the state before that chunk, and a restart cuts
        # the results back to its length: its rows are decided again, none lost); taken when
        # the first rows are fed (a state loaded after the run was made counts)
        self._covered: tuple[Any, int | None, str | None] | None = None

    def _start(self) -> None:
        if self._covered is None:
            self._covered = (self.mon.current_state, *self._written())

    def feed(self, series: Series, *, time_origin: str | None = None) -> MonitorResult | None:
        """Diagnose a chunk; rows the state already covers are skipped."""
        self._start()
        if time_origin is not None:
            self.time_origin = time_origin
        got = self._kept(series, self.mon.last_time)
        if got is None:
            return None
        t, data, errors, text = got
        res = self.mon.update(t, data, errors=errors)
        self.emit(res, text)
        return res

    def _kept(self, series: Series, last: float | None) -> tuple[Any, ...] | None:
        """(time, channels, errors or None, results' time text) of the rows of a chunk after
        ``last`` (the rows a state covers are skipped and counted), or None if none is."""
        t = series.time
        self.summary.rows_in += t.size
        keep = np.ones(t.size, dtype=bool) if last is None else t > last
        if keep.all():
            return t, series.channels, series.errors or None, series.results_time(keep)
        self.summary.rows_skipped += int((~keep).sum())
        if not keep.any():
            return None
        return (t[keep], {ch: v[keep] for ch, v in series.channels.items()},
                {ch: m[keep] for ch, m in series.errors.items()} or None,
                series.results_time(keep))

    def feed_chunks(self, chunks: Iterable[Series], *, origin: Callable[[], str | None],
                    warn: Callable[[str], None], overlap: bool = True) -> None:
        """:meth:`feed` over a file's chunks, each chunk's first stages overlapping the
        previous chunk's later stages and its writing (:meth:`Monitor.update_chunks`): the
        same rows, results and state. ``origin()`` the reader's time origin once known;
        ``warn`` gets each chunk's warnings, in order. ``warn``, the time origin and the
        summary's rows read are updated as each chunk is read, one chunk ahead of its rows
        being decided."""
        self._start()

        def prepare(series: Series, last: float | None) -> tuple[Any, ...] | None:
            self.time_origin = origin() or self.time_origin
            for w in series.warnings:
                warn(w)
            return self._kept(series, last)

        source = read_ahead(chunks) if overlap else None
        try:
            for text, res in self.mon.update_chunks(chunks if source is None else source,
                                                    prepare, overlap=overlap):
                self.emit(res, text)
        finally:
            if source is not None:
                source.close()

    def feed_rows(self, time: np.ndarray, data: Mapping[str, np.ndarray],
                  errors: Mapping[str, np.ndarray] | None = None) -> MonitorResult:
        """Diagnose rows given as arrays (a CAN bus), with the source's error mask."""
        self._start()
        self.summary.rows_in += time.size
        res = self.mon.update(time, data, errors=errors or None)
        self.emit(res, None)
        return res

    def emit(self, res: MonitorResult, text: Any) -> None:
        """Write and count decided rows; ``text`` is their time column as the input gave it
        (:meth:`Series.results_time`; None: the monitor's seconds)."""
        cols = res.columns()
        if text is not None:
            cols["time"] = text
        if self.writer is not None:
            self.writer.write(cols)
        self._covered = (self.mon.current_state, *self._written())
        self.summary.rows_out += len(res)
        # a row warming up (the hold-off after a start or a gap) is a transient row; one with
        # nothing to compare (no estimated channel read) is indeterminate however it stands
        undecided = res.status == "indeterminate"
        warming = undecided & res.transient & (res.note != NOTES[5])
        self.summary.indeterminate_rows += int(np.sum(undecided & ~warming))
        self.summary.warming_rows += int(np.sum(warming))
        self.summary.episodes += [e for e in res.episodes if e.end is not None]
        self.summary.fault_episodes += [e for e in res.fault_episodes if e.end is not None]
        if self.on_result:
            self.on_result(res, text)
        if self.state_path and _time.monotonic() - self._last_save >= self.state_every_s:
            self.save()

    def _written(self) -> tuple[int | None, str | None]:
        """The results' length and SHA-256 now (None on a stream such as standard output,
        which a state cannot cover)."""
        w = self.writer
        try:
            length = int(w.tell())
        except (AttributeError, OSError, ValueError):    # no writer, a pipe
            return None, None
        return length, (w.sha256() if hasattr(w, "sha256") else None)

    def save(self) -> None:
        """Flush the results to disk, then write the state that covers them: the state after
        the last chunk whose rows were all written (see ``_covered``)."""
        if not self.state_path:
            return
        out = self.writer.sync() if self.writer is not None else None
        self._start()
        assert self._covered is not None
        state, length, digest = self._covered
        if out is None:
            length = digest = None
        save_run_state(self.state_path, self.mon, out_bytes=length,
                       time_origin=self.time_origin, out_sha256=digest, state=state)
        self._last_save = _time.monotonic()

    def episodes(self) -> list[Episode]:
        """Episodes that ended, then the one still open."""
        return self.summary.episodes + self.mon.open_episodes()

    def fault_episodes(self) -> list[Episode]:
        """With two faults at once in the network: each group's episodes within the alarms,
        those that ended then those still open, by start."""
        return sorted(self.summary.fault_episodes + self.mon.open_fault_episodes(),
                      key=lambda e: e.start)

    def kinds(self) -> set[str]:
        """What the rows of this run showed, in the words of ``--fail-on``, decided on the
        episodes and the monitor's counts: ``fault`` and ``anomaly`` episodes;
        ``indeterminate`` rows (warming up after a start or a gap is not); ``sensor``: a
        sensor problem probable (0.5 or more) or a channel invalid on a row; ``condition``:
        changed operating conditions probable on a row."""
        out = {e.kind for e in self.episodes()}
        if self.summary.indeterminate_rows:
            out.add("indeterminate")
        if sensor_counts(self.mon.counts):           # the logger's units are not a sensor's
            out.add("sensor")
        for key, n in self.mon.counts.items():
            if n and key.startswith("condition:"):
                out.add("condition")
        return out


def describe_change(c: StatusChange, names: Mapping[str, str] | None = None,
                    origin: str | None = None) -> str:
    return f"{format_time(c.time, origin)}: status {c.before} -> {c.after}"


def check_resumable(out: str | None, state: str | None) -> None:
    """Refuse a Parquet results file for a resumable run (``state``): its results are appended
    and cut back on a restart, which only a CSV file allows."""
    if out and state and out.lower().endswith(".parquet"):
        raise InputError(f"{out}: --out: a resumable run (--state) writes CSV results "
                         "(they are appended and cut back on a restart); use a .csv file")


def run_monitor(mon: Monitor, *, source: str | None = None, can: str | None = None,
                out: str | None = None, state: str | None = None, state_every_s: float = 10.0,
                period_s: float | None = None, idle_exit_s: float | None = None,
                source_address: int | None = None, threads: int | None = None,
                on_result: Callable[[MonitorRun, MonitorResult], None] | None = None,
                progress: Callable[[int, bool], None] | None = None,
                warn: Callable[[str], None] | None = None) -> MonitorRun:
    """Run a monitor over a file, standard input or a J1939 bus, its results written as they
    are decided and its state saved, however the run ends.

    Parameters
    ----------
    mon : Monitor
        The monitor; restored from ``state`` when that file exists.
    source : str, optional
        A CSV or Parquet file, or ``-`` for CSV rows arriving on standard input.
    can : str, optional
        Instead of ``source``: a J1939 bus, ``INTERFACE:CHANNEL`` (python-can, listen-only).
    out : str, optional
        The results file (CSV or Parquet); None: CSV rows on standard output.
    state : str, optional
        The state file of a resumable run: the results are then appended (CSV), and cut back
        to what the state covers on a restart.
    state_every_s : float
        Wall-clock seconds between state saves.
    period_s : float, optional
        With ``can``: the row period (default 1 s).
    idle_exit_s : float, optional
        With ``can``: end once the bus has been quiet this long (default: never).
    source_address : int, optional
        With ``can``: the source address of the engine's ECU (default: the first seen sending
        a known PGN, kept for every PGN).
    threads : int, optional
        For a file: 2 decides each chunk's first stages on a second thread while the previous
        chunk's later stages and writing run on this one (:meth:`Monitor.update_chunks`; the
        same results), 1 keeps to this thread; default 2 where this process may run on two
        cores or more.
    on_result : callable, optional
        ``on_result(run, result)`` for every decided chunk (status changes, episodes, plots).
    progress : callable, optional
        ``progress(rows, final)`` after every chunk, and once more (``final``) at the end.
    warn : callable, optional
        Gets the input's warnings (default: standard error): at once from a live source,
        after the run from a file (an error is then the only line).

    Returns
    -------
    MonitorRun
        The run: its summary, its episodes and the time origin of ISO times.

    Raises
    ------
    InputError
        A damaged state, a state that does not cover ``out``, a bad row (the state saved then
        covers the rows decided before it).
    """
    warn = warn or _to_stderr
    streaming = source == "-" or can is not None
    resume = load_run_state(state, mon) if state else None
    out_bytes, origin, out_sha256 = resume if resume else (None, None, None)
    if resume and out and out_bytes is None:
        raise InputError(f"{state}: the state was saved by a run that wrote no results file "
                         f"(its rows went to standard output); {out} would miss them (start "
                         "without the state, or resume without --out)")
    if resume and not out and out_bytes is not None:
        raise InputError(f"{state}: the state covers the first {out_bytes:,} bytes of a results "
                         "file (its run had --out); without --out the rows would go to standard "
                         "output and that file could never be completed (resume with --out and "
                         "that file, or start without the state)")
    out_was_new = bool(out and not Path(out).exists())
    # results: a whole file written through a rename; a resumable or live run appended
    from ..io.series import CsvAppender
    tmp_ctx = None
    writer: Any
    if out and not state and not streaming:
        if out.lower().endswith(".parquet"):
            from ..io.parquet import ParquetAppender
            writer = ParquetAppender(out)
        else:
            tmp_ctx = atomic_path(out)
            writer = CsvAppender(tmp_ctx.__enter__())
    elif out:
        writer = CsvAppender(out, resume_at=out_bytes if resume else None,
                             resume_sha256=out_sha256, state=f"the monitor state {state}")
    else:
        writer = CsvAppender(sys.stdout.buffer)

    def decided(res: MonitorResult, _text: Any) -> None:
        if on_result is not None:
            on_result(run, res)
        if progress is not None:
            progress(mon.rows_seen, False)

    run = MonitorRun(mon, writer=writer, state_path=state, state_every_s=state_every_s,
                     on_result=decided, time_origin=origin)
    # a file's warnings are shown after the run (an error is then the only line); a live
    # source's at once
    pending: list[str] = []
    say = warn if streaming else pending.append
    ok = False
    try:
        if can:
            feed_bus(run, can, period_s=period_s or 1.0, idle_exit_s=idle_exit_s,
                     source_address=source_address, warn=warn)
            if run.summary.rows_in == 0:       # a silent bus: nothing to write, not a file
                raise InputError(f"{can}: no row: no frame of a J1939 parameter of the channel "
                                 "table was heard" + (f" in {idle_exit_s:g} s (--idle-exit)"
                                                      if idle_exit_s is not None else "")
                                 + "; check the interface, the bitrate and the wiring")
        elif source == "-":
            feed_stdin(run, origin, warn=warn)
        else:
            assert source is not None
            feed_file(run, source, origin, warn=say, overlap=two_threads(threads))
        ok = True
    finally:
        if progress is not None:
            progress(mon.rows_seen, True)
        # a run that failed before deciding any row leaves no state and no results file
        nothing = not ok and resume is None and run.summary.rows_out == 0
        if state and not nothing:
            run.save()
        writer.close(ok)
        if nothing and out and out_was_new and tmp_ctx is None:
            Path(out).unlink(missing_ok=True)
        if tmp_ctx is not None:
            if ok:
                tmp_ctx.__exit__(None, None, None)
            else:
                tmp_ctx.__exit__(Exception, Exception(), None)
    for w in pending:
        warn(w)
    return run

READ_AHEAD = 2          # chunks a file's reader may be ahead of the monitor


class read_ahead:  # noqa: N801 - used as a function that returns an iterator
    """The items of ``chunks`` in order, read on a thread of their own up to ``depth`` ahead:
    a file's parsing (pandas' and pyarrow's readers release the GIL) shares the cores with the
    monitor's two threads as the machine allows, instead of running in turn with the first
    stages. An exception of the reader (also from ``iter(chunks)``) reaches the consumer where
    its item would have; :meth:`close`, from any thread and at any time, stops the reader,
    which closes its iterator on its own thread (an error there is dropped: the items the
    consumer wanted are delivered or refused already)."""

    _ITEM, _END, _ERROR = 0, 1, 2
    _POLL_S = 0.1

    def __init__(self, chunks: Iterable[Any], depth: int = READ_AHEAD):
        import queue
        import threading

        self._q: queue.Queue[tuple[int, Any]] = queue.Queue(maxsize=max(int(depth), 1))
        self._stop = threading.Event()
        self._done = False
        # the thread holds the queue and the event, not this object: a consumer that drops it
        # without closing it stops the reader too (__del__)
        self._thread = threading.Thread(target=self._work, args=(chunks, self._q, self._stop),
                                        name="fdi-expert-reader", daemon=True)
        self._thread.start()

    @classmethod
    def _work(cls, chunks: Iterable[Any], q: Any, stop: Any) -> None:
        import queue

        def put(kind: int, value: Any) -> bool:
            while not stop.is_set():
                try:
                    q.put((kind, value), timeout=cls._POLL_S)
                    return True
                except queue.Full:
                    continue
            return False

        it: Any = None
        try:
            it = iter(chunks)
            for item in it:
                if not put(cls._ITEM, item):
                    break
            else:
                put(cls._END, None)
        except BaseException as exc:          # handed to the consumer, raised there
            put(cls._ERROR, exc)
        finally:
            close = getattr(it, "close", None)
            if close is not None:
                try:
                    close()
                except Exception:             # noqa: BLE001 - nothing left to tell it to
                    pass

    def __del__(self) -> None:
        self._stop.set()

    def __iter__(self) -> read_ahead:
        return self

    def __next__(self) -> Any:
        import queue
        while not self._done:
            try:
                kind, value = self._q.get(timeout=self._POLL_S)
            except queue.Empty:
                if self._stop.is_set() or not self._thread.is_alive() and self._q.empty():
                    self._done = True         # closed meanwhile, or the reader died silently
                    break
                continue
            if kind == self._ITEM:
                return value
            self._done = True
            if kind == self._ERROR:
                raise value
        raise StopIteration

    def close(self) -> None:
        """Stop the reader and wait for it (its iterator closed); safe from any thread."""
        self._done = True
        self._stop.set()
        import threading
        if self._thread is not threading.current_thread():
            self._thread.join()



def _to_stderr(msg: str) -> None:
    print(msg, file=sys.stderr)


def feed_file(run: MonitorRun, source: str, origin: str | None, *,
              warn: Callable[[str], None], overlap: bool = True) -> None:
    """Feed ``run`` a CSV or Parquet file in chunks (times strictly increasing).

    Parameters
    ----------
    run : MonitorRun
        The run to feed.
    source : str
        The file.
    origin : str, optional
        The ISO time seconds are counted from (a resumed run's).
    warn : callable
        Gets the header's warnings once, then each chunk's new ones.
    overlap : bool
        Each chunk's first stages on a second thread (:meth:`MonitorRun.feed_chunks`).
    """
    from ..io.parquet import open_series
    reader = open_series(source, require_monotonic=True, time_origin=origin)
    for w in reader.header.warnings:
        warn(w)
    run.feed_chunks(reader, origin=lambda: reader.time_origin, overlap=overlap,
                    warn=lambda w: None if w in reader.header.warnings else warn(w))


def feed_stdin(run: MonitorRun, origin: str | None, *, warn: Callable[[str], None]) -> None:
    """Feed ``run`` rows as they arrive on standard input: every complete line read is decided
    and written at once.

    Parameters
    ----------
    run : MonitorRun
        The run to feed.
    origin : str, optional
        The ISO time seconds are counted from (a resumed run's).
    warn : callable
        Gets the header's warnings, at once.

    Raises
    ------
    InputError
        No input, a header and no rows, or a bad row (the rows before it are fed first).
    """
    from ..io.series import LineParser
    fd = sys.stdin.fileno()
    buf = b""
    parser = None
    rows = 0
    while True:
        try:
            data = os.read(fd, 1 << 16)
        except InterruptedError:
            continue
        if not data:
            break
        buf += data
        if b"\n" not in buf:
            continue
        *complete, buf = buf.split(b"\n")
        lines = [ln.decode("utf-8", errors="replace").rstrip("\r") for ln in complete]
        if parser is None:
            parser = LineParser(lines[0], source="<stdin>", time_origin=origin)
            for w in parser.header.warnings:
                warn(w)
            lines = lines[1:]
        before = copy.deepcopy(parser)
        try:
            chunk = parser.parse(lines)         # blank lines counted, so errors name the line
        except InputError:
            # the rows before the bad one are decided and written first, then it is reported
            for line in lines:
                one = before.parse([line])      # raises again at the bad line
                if one.time.size:
                    run.feed(one, time_origin=before.time_origin)
            raise
        if chunk.time.size:
            rows += chunk.time.size
            run.feed(chunk, time_origin=parser.time_origin)
    rest = buf.decode("utf-8", errors="replace").strip()
    if rest:
        if parser is None:
            raise InputError("<stdin>:1: a header row and no data rows")
        chunk = parser.parse([rest])
        rows += chunk.time.size
        run.feed(chunk, time_origin=parser.time_origin)
    elif parser is None:
        raise InputError("<stdin>: no input; expected a CSV header row and rows")
    if rows == 0:
        raise InputError("<stdin>: no data rows after the header")


def feed_bus(run: MonitorRun, can: str, *, period_s: float = 1.0,
             idle_exit_s: float | None = None, source_address: int | None = None,
             warn: Callable[[str], None] | None = None) -> None:
    """Feed ``run`` rows decoded from a live J1939 bus (listen-only) until interrupted, the bus
    closes or it has been quiet ``idle_exit_s`` seconds.

    Parameters
    ----------
    run : MonitorRun
        The run to feed.
    can : str
        ``INTERFACE:CHANNEL`` (python-can).
    period_s : float
        The row period.
    idle_exit_s : float, optional
        The quiet time that ends the run (default: never).
    source_address : int, optional
        The source address of the engine's ECU (default: the first seen, for every PGN).
    warn : callable, optional
        Gets the decoder's warnings (another source address), one line each, at once.
    """
    warn = warn or _to_stderr
    from ..io.j1939 import CHANNEL_IDS, ERROR_STATUS, iter_bus
    with warnings.catch_warnings(record=True) as caught:    # the decoder's, one line each
        warnings.simplefilter("always")
        told = 0
        for t, values, status in iter_bus(can, period_s=period_s, idle_exit_s=idle_exit_s,
                                          source_address=source_address):
            for w in caught[told:]:
                warn(f"{can}: {w.message}")
            told = len(caught)
            run.feed_rows(np.array([t]), {ch: np.array([values[ch]]) for ch in CHANNEL_IDS},
                          {ch: np.array([True]) for ch, st in status.items()
                           if st == ERROR_STATUS})
        for w in caught[told:]:
            warn(f"{can}: {w.message}")


__all__ = ["MonitorRun", "RunSummary", "check_resumable", "describe_change", "feed_bus",
           "feed_file", "feed_stdin", "load_run_state", "run_monitor", "save_run_state"]
