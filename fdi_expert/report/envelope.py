"""The monitor's figure in bounded memory: min/max envelopes of every drawn series per bucket of
rows, so that a plot of any length keeps a few thousand points per line and loses no peak.

A bucket holds ``rows_per_bucket`` consecutive rows (1 at first); when there are more than
``2 * width`` buckets, neighbours are merged two by two and the next rows go into buckets twice
as long. Each bucket keeps its first and last time, each series' minimum and maximum (NaN
ignored; NaN where all are) and whether any of its rows is indeterminate. Drawn as two points
per bucket (the minimum at its first time, the maximum at its last), a line covers every value
of its rows: a 5 s spike in ten days at 1 Hz still reaches its height, at one pixel column or
more. While there are fewer rows than buckets (runs of up to ``2 * width`` rows) every row is its
own bucket and the figure is the rows' own.

>>> import numpy as np
>>> env = Envelope(width=2)
>>> for k in range(3):
...     env.add_arrays(np.arange(4.0) + 4 * k, np.c_[np.arange(4.0) + 4 * k],
...                    np.zeros(4, dtype=bool))
>>> env.rows, env.rows_per_bucket, env.buckets
(12, 4, 3)
>>> t0, t1, lo, hi, _ = env.arrays()
>>> t0.tolist(), t1.tolist(), lo[:, 0].tolist(), hi[:, 0].tolist()
([0.0, 4.0, 8.0], [3.0, 7.0, 11.0], [0.0, 4.0, 8.0], [3.0, 7.0, 11.0])
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

WIDTH = 2000             # about the figure's pixel columns: buckets are kept at 1-2x this


class _Acc:
    """A bucket being filled: first and last time, minima, maxima, flag, rows in it."""

    __slots__ = ("t0", "t1", "lo", "hi", "flag", "n")

    def __init__(self, t0: float, t1: float, lo: np.ndarray, hi: np.ndarray, flag: bool,
                 n: int):
        self.t0, self.t1, self.lo, self.hi, self.flag, self.n = t0, t1, lo, hi, flag, n

    @classmethod
    def of(cls, t: np.ndarray, v: np.ndarray, f: np.ndarray) -> _Acc:
        return cls(float(t[0]), float(t[-1]), np.fmin.reduce(v, axis=0),
                   np.fmax.reduce(v, axis=0), bool(f.any()), int(t.size))

    def then(self, later: _Acc) -> _Acc:
        """This bucket and a later one as one."""
        return _Acc(self.t0, later.t1, np.fmin(self.lo, later.lo), np.fmax(self.hi, later.hi),
                    self.flag or later.flag, self.n + later.n)


class Envelope:
    """Per-bucket minima and maxima of a series of rows (time, values (n, S), a flag (n,))."""

    def __init__(self, width: int = WIDTH):
        self.width = int(width)
        self.rows_per_bucket = 1
        self.rows = 0
        self._t0: list[np.ndarray] = []     # full buckets, in blocks
        self._t1: list[np.ndarray] = []
        self._lo: list[np.ndarray] = []
        self._hi: list[np.ndarray] = []
        self._flag: list[np.ndarray] = []
        self._full = 0
        self._acc: _Acc | None = None        # the bucket being filled

    @property
    def buckets(self) -> int:
        return self._full + (self._acc is not None)

    def add_arrays(self, t: np.ndarray, values: np.ndarray, flag: np.ndarray) -> None:
        """The next rows: times (n,), values (n, S), flag (n,) bool."""
        t = np.asarray(t, dtype=float)
        v = np.asarray(values, dtype=float).reshape(t.size, -1)
        f = np.asarray(flag, dtype=bool)
        if not t.size:
            return
        self.rows += t.size
        b = self.rows_per_bucket
        i = 0
        if self._acc is not None:                 # fill the open bucket first
            i = min(b - self._acc.n, t.size)
            self._acc = self._acc.then(_Acc.of(t[:i], v[:i], f[:i]))
            if self._acc.n == b:
                self._push(self._acc)
                self._acc = None
        k = (t.size - i) // b
        if k:
            j = i + k * b
            vv = v[i:j].reshape(k, b, -1)
            self._t0.append(t[i:j:b])
            self._t1.append(t[i + b - 1:j:b])
            self._lo.append(np.fmin.reduce(vv, axis=1))
            self._hi.append(np.fmax.reduce(vv, axis=1))
            self._flag.append(np.asarray(f[i:j].reshape(k, b).any(axis=1)))
            self._full += k
            i = j
        if i < t.size:
            self._acc = _Acc.of(t[i:], v[i:], f[i:])
        while self._full > 2 * self.width:
            self._halve()

    def _push(self, a: _Acc) -> None:
        self._t0.append(np.array([a.t0]))
        self._t1.append(np.array([a.t1]))
        self._lo.append(a.lo[None, :])
        self._hi.append(a.hi[None, :])
        self._flag.append(np.array([a.flag]))
        self._full += 1

    def _halve(self) -> None:
        """Merge neighbouring buckets two by two (the rows a bucket holds doubled); an odd
        last one joins the open bucket, which it precedes (together fewer rows than the new
        size)."""
        t0, t1 = np.concatenate(self._t0), np.concatenate(self._t1)
        lo, hi = np.concatenate(self._lo), np.concatenate(self._hi)
        fl = np.concatenate(self._flag)
        k = t0.size // 2 * 2
        b = self.rows_per_bucket
        if k < t0.size:
            odd = _Acc(float(t0[k]), float(t1[k]), lo[k], hi[k], bool(fl[k]), b)
            self._acc = odd if self._acc is None else odd.then(self._acc)
        self._t0, self._t1 = [t0[:k:2]], [t1[1:k:2]]
        self._lo = [np.fmin(lo[:k:2], lo[1:k:2])]
        self._hi = [np.fmax(hi[:k:2], hi[1:k:2])]
        self._flag = [fl[:k:2] | fl[1:k:2]]
        self._full = k // 2
        self.rows_per_bucket = 2 * b

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(first time (k,), last time (k,), minima (k, S), maxima (k, S), flag (k,)) of every
        bucket, the open one last."""
        parts = [(self._t0, self._t1, self._lo, self._hi, self._flag)]
        t0, t1, lo, hi, fl = (list(x) for x in parts[0])
        if self._acc is not None:
            a = self._acc
            t0.append(np.array([a.t0]))
            t1.append(np.array([a.t1]))
            lo.append(a.lo[None, :])
            hi.append(a.hi[None, :])
            fl.append(np.array([a.flag]))
        if not t0:
            z = np.zeros(0)
            return z, z, np.zeros((0, 0)), np.zeros((0, 0)), np.zeros(0, bool)
        return (np.concatenate(t0), np.concatenate(t1), np.concatenate(lo), np.concatenate(hi),
                np.concatenate(fl))

    def drawn(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(time (2k,), values (2k, S), flag (2k,)): each bucket's minimum at its first time
        and its maximum at its last, the points a line through the envelope is drawn on."""
        t0, t1, lo, hi, fl = self.arrays()
        t = np.empty(2 * t0.size)
        t[0::2], t[1::2] = t0, t1
        v = np.empty((2 * t0.size, lo.shape[1]))
        v[0::2], v[1::2] = lo, hi
        return t, v, np.repeat(fl, 2)


@dataclass
class PlotSeries:
    """What :func:`~fdi_expert.report.plot.monitor_figure` draws, as a MonitorResult has it."""

    time: np.ndarray
    evidence: np.ndarray
    p_no_fault: np.ndarray
    p_fault: np.ndarray
    status: np.ndarray
    channels: tuple[str, ...]
    faults: tuple[str, ...]
    episodes: tuple[Any, ...]


class MonitorEnvelope:
    """A monitor run's figure gathered as its results come (``add`` each MonitorResult): the
    evidence of every channel, the posterior of no fault and of every fault, the indeterminate
    rows, and the episodes (those that ended, and the last one still open)."""

    def __init__(self, width: int = WIDTH):
        self.env = Envelope(width)
        self.channels: tuple[str, ...] = ()
        self.faults: tuple[str, ...] = ()
        self._ended: list[Any] = []
        self._open: list[Any] = []

    def add_arrays(self, time: np.ndarray, evidence: np.ndarray, p_no_fault: np.ndarray,
                   p_fault: np.ndarray, status: np.ndarray, channels: tuple[str, ...],
                   faults: tuple[str, ...]) -> None:
        """Rows given as arrays (a results table read back); the episodes are set after."""
        self.channels, self.faults = tuple(channels), tuple(faults)
        vals = np.column_stack([evidence, p_no_fault, p_fault])
        self.env.add_arrays(time, vals, np.asarray(status) == "indeterminate")

    @property
    def episodes(self) -> tuple[Any, ...]:
        return tuple(self._ended + self._open)

    @episodes.setter
    def episodes(self, eps: tuple[Any, ...]) -> None:
        self._ended, self._open = list(eps), []

    def add(self, res: Any) -> None:
        if not len(res):
            self._open = [e for e in res.episodes if e.end is None] or self._open
            self._ended += [e for e in res.episodes if e.end is not None]
            return
        self.channels, self.faults = tuple(res.channels), tuple(res.faults)
        vals = np.column_stack([res.evidence, res.p_no_fault, res.p_fault])
        self.env.add_arrays(res.time, vals, np.asarray(res.status) == "indeterminate")
        self._ended += [e for e in res.episodes if e.end is not None]
        self._open = [e for e in res.episodes if e.end is None]

    @property
    def rows(self) -> int:
        return self.env.rows

    def series(self) -> PlotSeries:
        t, v, indet = self.env.drawn()
        C = len(self.channels)
        return PlotSeries(time=t, evidence=v[:, :C], p_no_fault=v[:, C],
                          p_fault=v[:, C + 1:], status=np.where(indet, "indeterminate", "-"),
                          channels=self.channels, faults=self.faults,
                          episodes=tuple(self._ended + self._open))
