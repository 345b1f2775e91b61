"""One engine's history through the monitor: the task a fleet worker runs.

The engine's days are read in time order, chunk by chunk, into one stateful
:class:`~fdi_expert.monitor.Monitor` per knowledge base (one for ``fleet monitor``, two for
``fleet backtest``), so that the state (lag, memories, hysteresis, the episode in progress)
carries from one day to the next: the rows are those of ``monitor`` on the engine's
concatenated history. Results are written per day; what is returned is small (a summary and
the episodes), so that the scheduler never holds rows.
"""

from __future__ import annotations

import functools
import time as _time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import FdiError, InputError
from .dataset import Partition, engine_path, partition_path


@dataclass(frozen=True, slots=True)
class EngineJob:
    """What a worker needs to run one engine (plain, picklable data)."""

    engine_id: str
    partitions: tuple[Partition, ...]
    model: str
    kbs: tuple[str, ...]                       # one knowledge base, or (new, old) to compare
    threshold: float = 0.5
    out: str | None = None                     # results dataset (for the first knowledge base)
    registered: bool = True


TRUTH = "true_fault"        # the label column (what 'fdi-expert simulate --truth' writes)
REPAIR_GRACE_S = 120.0
"""After a labelled fault ends, the rows of this many seconds are neither healthy nor faulty:
the monitor is allowed that long to end the episode (evaluate's bench replay, docs/evaluation.md:
"alarm rows in the healthy stretches")."""


@dataclass(slots=True)
class _Labels:
    """Row counts against a ``true_fault`` column, where the history has one, with the
    definitions of ``evaluate``'s bench replay: a false-alarm row is a row the labels say healthy
    (empty or ``none``), not within :data:`REPAIR_GRACE_S` after a labelled fault ended, whose
    status is ``fault`` or ``anomaly``; a detected row is a faulty row whose status is
    ``fault``. The end of a fault is carried from one file (and day) to the next."""

    healthy_rows: int = 0
    healthy_in_alarm: int = 0
    grace_rows: int = 0
    faulty_rows: int = 0
    faulty_in_fault: int = 0
    last_faulty: bool = False
    fault_end: float = -np.inf             # the first healthy row's time after a fault

    def add(self, truth: np.ndarray, status: np.ndarray, time: np.ndarray) -> None:
        healthy = (truth == "") | (truth == "none")
        before = np.concatenate(([self.last_faulty], ~healthy[:-1])) if healthy.size else healthy
        ends = np.where(healthy & before, time, -np.inf)
        end = np.maximum.accumulate(np.concatenate(([self.fault_end], ends)))[1:]
        grace = healthy & (time - end < REPAIR_GRACE_S)
        counted = healthy & ~grace
        alarm = (status == "fault") | (status == "anomaly")
        self.healthy_rows += int(counted.sum())
        self.healthy_in_alarm += int((counted & alarm).sum())
        self.grace_rows += int(grace.sum())
        self.faulty_rows += int((~healthy).sum())
        self.faulty_in_fault += int((~healthy & (status == "fault")).sum())
        if healthy.size:
            self.last_faulty = bool(~healthy[-1])
            self.fault_end = float(end[-1])

    def to_dict(self) -> dict[str, Any]:
        return {"healthy_rows": self.healthy_rows, "healthy_rows_in_alarm": self.healthy_in_alarm,
                "false_alarm_rate": (self.healthy_in_alarm / self.healthy_rows
                                     if self.healthy_rows else None),
                "rows_after_repair": self.grace_rows,
                "faulty_rows": self.faulty_rows, "faulty_rows_in_fault": self.faulty_in_fault,
                "detection_rate": (self.faulty_in_fault / self.faulty_rows
                                   if self.faulty_rows else None)}


@dataclass(slots=True)
class _Track:
    """What one knowledge base's monitor gathers over the engine's history."""

    monitor: Any
    rows: int = 0
    episodes: list[dict[str, Any]] = field(default_factory=list)
    labels: _Labels = field(default_factory=_Labels)
    days: dict[str, dict[str, int]] = field(default_factory=dict)     # day: {status: rows}
    # two faults at once in the network: each group's episodes within the alarms
    fault_episodes: list[dict[str, Any]] = field(default_factory=list)

    @property
    def status_rows(self) -> dict[str, int]:
        """Rows per status over the whole history: the days' counts summed."""
        out: dict[str, int] = {}
        for counts in self.days.values():
            for st, n in counts.items():
                out[st] = out.get(st, 0) + n
        return out


@functools.lru_cache(maxsize=16)
def _diagnoser(model: str, kb: str, threshold: float) -> Any:
    """Diagnosers are built once per worker process and shared by the engines it runs."""
    from ..diagnosis import load_diagnoser
    return load_diagnoser(model=model, kb=kb, threshold=threshold)


class _Truth:
    """A file's ``true_fault`` column, handed out in the lengths of the monitor's chunks (read as
    a stream beside them, so that a labelled file of any size is read in bounded memory);
    ``present`` is False where the file has no such column."""

    def __init__(self, path: str):
        from ..io.parquet import open_parquet
        from ..io.series import CHUNK_ROWS

        f = open_parquet(path)
        self.path = path
        self.present = TRUTH in f.schema_arrow.names
        self._batches = (iter(f.iter_batches(batch_size=CHUNK_ROWS, columns=[TRUTH]))
                         if self.present else iter(()))
        self._buf = np.zeros(0, dtype=object)

    def take(self, n: int) -> np.ndarray:
        while self._buf.size < n:
            b = next(self._batches, None)
            if b is None:
                raise InputError(f"{self.path}: true_fault has fewer rows than the file")
            col = np.array(["" if v is None else str(v) for v in b.column(0).to_pylist()],
                           dtype=object)
            self._buf = np.concatenate([self._buf, col]) if self._buf.size else col
        out, self._buf = self._buf[:n], self._buf[n:]
        return out


def _iso(origin: Any, seconds: float | None) -> str | None:
    if seconds is None or origin is None:
        return None
    import pandas as pd
    return (origin + pd.Timedelta(seconds=float(seconds))).isoformat()


TRIM_BYTES = 64 << 20
MMAP_BYTES = 32 << 20


@functools.cache
def allocator_for_arrays() -> bool:
    """Set the C allocator of this (worker) process for the monitor's arrays, once: glibc
    ``mallopt`` with a trim threshold of :data:`TRIM_BYTES` and an mmap threshold of
    :data:`MMAP_BYTES`. True where it was set (glibc), False elsewhere (nothing changed).

    Why: Dask's nanny starts every worker with ``MALLOC_TRIM_THRESHOLD_=65536`` (its
    ``distributed.nanny.pre-spawn-environ``, to hand freed memory back to the system). Setting
    it turns off glibc's adaptive mmap threshold, so every array above 128 kB of a chunk's
    decision is a fresh ``mmap`` whose pages fault in again, and the monitor ran at half its
    speed in a worker: 20,600 rows/s against 42,900 in a plain process on the same 7-day
    history, the same in a plain process given that variable (``benchmarks/run.py``, "Dask
    worker env"; docs/usage.md, "Speed"). These two values put a worker back at a plain
    process's speed; freed memory up to 64 MB at the top of each of the allocator's heaps stays
    with the process. The setting is the process's: on a cluster of your own (``--scheduler``)
    it stays with its workers after the run."""
    import platform
    import sys

    if platform.system() != "Linux":
        return False
    try:
        import ctypes
        import ctypes.util
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (ImportError, OSError, AttributeError):    # no ctypes, or not glibc (musl)
        return False
    m_trim_threshold, m_mmap_threshold = -1, -3
    if sys.maxsize <= 2**32 or not mallopt(m_mmap_threshold, MMAP_BYTES):
        return False                   # 32-bit: glibc caps the mmap threshold at 512 kB
    return bool(mallopt(m_trim_threshold, TRIM_BYTES))


def run_engine(job: EngineJob) -> dict[str, Any]:
    """Run one engine's history; returns its summary (rows, statuses, episodes per knowledge
    base, label counts, warnings). An input problem is returned as ``error``, not raised, so
    that one bad engine does not stop a fleet."""
    t0 = _time.perf_counter()
    allocator_for_arrays()
    try:
        return _run(job, t0)
    except FdiError as exc:
        if job.out is not None:            # no half an engine in the results dataset
            import shutil
            shutil.rmtree(engine_path(job.out, job.engine_id), ignore_errors=True)
        return {"engine_id": job.engine_id, "error": str(exc), "rows": 0,
                "seconds": _time.perf_counter() - t0}


def _run(job: EngineJob, t0: float) -> dict[str, Any]:
    from ..io.parquet import ParquetAppender, ParquetReader
    from ..monitor import Monitor

    tracks = [_Track(Monitor(_diagnoser(job.model, kb, job.threshold))) for kb in job.kbs]
    origin: str | None = None
    origin_ts: Any = None
    has_labels = False
    warnings: list[str] = []
    for part in job.partitions:
        # the first knowledge base's rows are written as they are decided (bounded memory)
        writer = None
        if job.out is not None:
            dest = partition_path(job.out, job.engine_id, part.day)
            dest.parent.mkdir(parents=True, exist_ok=True)
            writer = ParquetAppender(dest)
        ok = False
        try:
            for path in part.files:
                reader = ParquetReader(path, require_monotonic=True, time_origin=origin,
                                       used=(TRUTH,))
                warnings += [w for w in reader.header.warnings if w not in warnings]
                truth = _Truth(path)
                has_labels |= truth.present
                for chunk in reader:
                    labels = truth.take(len(chunk.time)) if truth.present else None
                    if origin is None and reader.time_origin is not None:
                        origin = reader.time_origin
                    for i, tr in enumerate(tracks):
                        last = tr.monitor.last_time
                        if last is not None and len(chunk.time) and chunk.time[0] <= last:
                            # said in the history's own times, not the monitor's seconds
                            import pandas as pd
                            o = pd.Timestamp(origin) if origin else None
                            a, b = float(chunk.time[0]), float(last)
                            ta, tb = ((_iso(o, a), _iso(o, b)) if o is not None
                                      else (f"{a:g} s", f"{b:g} s"))
                            raise InputError(
                                f"{path}:{chunk.first_line}: time {ta} is not after the last "
                                f"time of the files before it ({tb}); expected the engine's "
                                "files in time order, each after the one before")
                        try:
                            res = tr.monitor.update(chunk.time, chunk.channels)
                        except InputError as exc:
                            raise InputError(f"{path}:{chunk.first_line}: {exc}") from None
                        if labels is not None:
                            tr.labels.add(labels, res.status, chunk.time)
                        tr.rows += len(res)
                        day = tr.days.setdefault(part.day, {})
                        for st, c in zip(*np.unique(res.status, return_counts=True)):
                            day[str(st)] = day.get(str(st), 0) + int(c)
                        tr.episodes += [e.to_dict() for e in res.episodes if e.end is not None]
                        tr.fault_episodes += [e.to_dict() for e in res.fault_episodes
                                              if e.end is not None]
                        if i == 0 and writer is not None and len(res):
                            cols = res.columns()
                            given = chunk.results_time()    # as the history gave it
                            if given is not None:
                                cols["time"] = given
                            writer.write(cols)
            ok = True
        finally:
            if writer is not None:
                writer.close(ok and writer.rows > 0)
    if origin is not None:
        import pandas as pd
        origin_ts = pd.Timestamp(origin)
    kb_out = []
    for tr in tracks:
        eps = tr.episodes + [e.to_dict() for e in tr.monitor.open_episodes()]
        faults = tr.fault_episodes + [e.to_dict() for e in tr.monitor.open_fault_episodes()]
        for e in (*eps, *faults):
            e["start_time"] = _iso(origin_ts, e["start"])
            e["end_time"] = _iso(origin_ts, e["end"])
        kb_out.append({"rows": tr.rows, "status_rows": tr.status_rows, "episodes": eps,
                       "days": {d: c for d, c in tr.days.items() if c},
                       **({"fault_episodes": faults}
                          if tr.monitor.dx.net.max_faults > 1 else {}),
                       "labels": tr.labels.to_dict() if has_labels else None,
                       "warnings": list(tr.monitor.warnings())})
    return {"engine_id": job.engine_id, "rows": tracks[0].rows, "days": len(job.partitions),
            "model": job.model, "kbs": list(job.kbs), "registered": job.registered,
            "time_origin": origin, "results": kb_out, "warnings": warnings,
            "seconds": _time.perf_counter() - t0}
