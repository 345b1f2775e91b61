"""Running a monitor over a source: a file in chunks, rows arriving on a pipe, or a CAN bus;
results written as they are decided; the state saved and resumed.

:class:`MonitorRun` ties a :class:`~fdi_expert.monitor.core.Monitor` to a results writer and a
state file. The state file holds the monitor's state, the length of the results file it covers
and the time origin of ISO times, written atomically (temporary file, rename) after the results
are flushed to disk. On a restart with the same state file the results file is cut back to
that length and rows the state has already covered are skipped (by time), so whether the input
is fed again from its start or from where it stopped, the results equal an uninterrupted
run's: no row lost, none duplicated.
"""

from __future__ import annotations

import json
import time as _time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..core.files import atomic_write_text
from ..core.jsonout import dumps
from ..core.values import Series
from ..errors import InputError
from .core import Monitor
from .result import Episode, MonitorResult, StatusChange, format_time

RUN_KIND = "fdi-expert-monitor-run"
RUN_VERSION = 1


@dataclass(slots=True)
class RunSummary:
    rows_in: int = 0
    rows_out: int = 0
    rows_skipped: int = 0
    episodes: list[Episode] = field(default_factory=list)
    indeterminate_rows: int = 0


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
        raise InputError(f"{p}: not a monitor state file (expected kind '{RUN_KIND}', version "
                         f"{RUN_VERSION})")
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
    mon.load_state(d["monitor"], source=str(p))
    return out, origin, digest


def save_run_state(path: str | Path, mon: Monitor, *, out_bytes: int | None,
                   time_origin: str | None, out_sha256: str | None = None) -> None:
    atomic_write_text(path, dumps({"kind": RUN_KIND, "version": RUN_VERSION,
                                   "out_bytes": out_bytes, "out_sha256": out_sha256,
                                   "time_origin": time_origin,
                                   "monitor": mon.state_dict()}))


class MonitorRun:
    """A monitor, a results writer (or none) and a state file (or none).

    ``on_result(result, text_times)`` is called for every decided chunk (for status changes,
    episodes and plots); ``state_every_s`` is wall-clock seconds between state saves.
    """

    def __init__(self, mon: Monitor, *, writer: Any, state_path: str | None,
                 state_every_s: float = 10.0,
                 on_result: Callable[[MonitorResult, np.ndarray | None], None] | None = None,
                 time_origin: str | None = None):
        self.mon = mon
        self.writer = writer
        self.state_path = state_path
        self.state_every_s = state_every_s
        self.on_result = on_result
        self.time_origin = time_origin
        self.summary = RunSummary()
        self._last_save = _time.monotonic()

    def feed(self, series: Series, *, time_origin: str | None = None) -> MonitorResult | None:
        """Diagnose a chunk; rows the state already covers are skipped."""
        if time_origin is not None:
            self.time_origin = time_origin
        t = series.time
        self.summary.rows_in += t.size
        last = self.mon.last_time
        keep = np.ones(t.size, dtype=bool) if last is None else t > last
        if not keep.all():
            self.summary.rows_skipped += int((~keep).sum())
            if not keep.any():
                return None
        data = {ch: v[keep] for ch, v in series.channels.items()}
        res = self.mon.update(t[keep], data)
        text = series.time_text[keep] if series.time_text is not None else None
        self.emit(res, text)
        return res

    def feed_rows(self, time: np.ndarray, data: Mapping[str, np.ndarray]) -> MonitorResult:
        """Diagnose rows given as arrays (a CAN bus)."""
        self.summary.rows_in += time.size
        res = self.mon.update(time, data)
        self.emit(res, None)
        return res

    def emit(self, res: MonitorResult, text: np.ndarray | None) -> None:
        cols = res.columns()
        if text is not None:
            cols["time"] = text
        if self.writer is not None:
            self.writer.write(cols)
        self.summary.rows_out += len(res)
        self.summary.indeterminate_rows += int(np.sum(res.status == "indeterminate"))
        self.summary.episodes += [e for e in res.episodes if e.end is not None]
        if self.on_result:
            self.on_result(res, text)
        if self.state_path and _time.monotonic() - self._last_save >= self.state_every_s:
            self.save()

    def save(self) -> None:
        """Flush the results to disk, then write the state that covers them."""
        if not self.state_path:
            return
        out = self.writer.sync() if self.writer is not None else None
        digest = self.writer.sha256() if out is not None and hasattr(self.writer, "sha256") \
            else None
        save_run_state(self.state_path, self.mon, out_bytes=out, time_origin=self.time_origin,
                       out_sha256=digest)
        self._last_save = _time.monotonic()

    def episodes(self) -> list[Episode]:
        """Episodes that ended, then the one still open."""
        open_ep = self.mon.open_episode()
        return self.summary.episodes + ([open_ep] if open_ep else [])


def describe_change(c: StatusChange, names: Mapping[str, str] | None = None,
                    origin: str | None = None) -> str:
    return f"{format_time(c.time, origin)}: status {c.before} -> {c.after}"


__all__ = ["MonitorRun", "RunSummary", "describe_change", "load_run_state", "save_run_state",
           "Iterable"]
