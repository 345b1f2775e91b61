"""The monitor's memory between samples, explicit and serialisable.

Everything the monitor remembers of the past lives here: the sampling period it measured, where
the current stretch of usable data started, the thermocouple lag of each temperature estimate,
the recent speed and rack (for the transient detector), the two memories of every channel and
how many samples each has seen, how long each fast memory has been back to normal, the series
checks of every channel, the status and its hysteresis timers, the episode in progress, and
the counts behind the warnings. :meth:`MonitorState.to_dict` gives plain JSON (``NaN`` as
``null``) with a ``version`` and the identity of what produced it (model and knowledge-base
hashes, threshold, settings); restoring it into another configuration is refused.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from ..errors import InputError
from ..validation import SeriesMemory

STATE_VERSION = 1
KIND = "fdi-expert-monitor-state"


def _f(v: Any) -> float | None:
    return None if v is None or (isinstance(v, float) and not math.isfinite(v)) else float(v)


def _back(v: Any) -> float:
    return float("nan") if v is None else float(v)


@dataclass(slots=True)
class Episode_:
    """The episode in progress (mutable while it lasts)."""

    kind: str
    start: float
    rows: int = 0
    p_sum: list[float] = field(default_factory=list)       # per engine fault
    p_peak: list[float] = field(default_factory=list)      # per engine fault
    g_peak: list[float] = field(default_factory=list)      # per engine fault: its group's peak
    post_sum: list[float] = field(default_factory=list)    # per hypothesis
    channels: dict[str, str] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "start": self.start, "rows": self.rows, "p_sum": self.p_sum,
                "p_peak": self.p_peak, "g_peak": self.g_peak, "post_sum": self.post_sum,
                "channels": self.channels}


@dataclass(slots=True)
class MonitorState:
    """See the module docstring. Lists are per channel of the knowledge base (or per
    temperature channel for ``lag``); ``y`` and ``k`` are [fast, slow] x channels."""

    n_rows: int = 0
    last_time: float | None = None
    dts: list[float] = field(default_factory=list)
    usable_prev: bool = False
    restart_time: float | None = None
    lag: list[float] = field(default_factory=list)
    ma_speed: list[float] = field(default_factory=list)
    ma_rack: list[float] = field(default_factory=list)
    ma_prev: list[float] = field(default_factory=list)        # [speed, rack] moving averages
    last_fast: float | None = None
    y: list[list[float]] = field(default_factory=list)
    k: list[list[int]] = field(default_factory=list)
    normal_since: list[float] = field(default_factory=list)   # fast memory normal since (NaN: not)
    anchor: list[float] = field(default_factory=list)         # operating point of the reference
    anchor_time: float | None = None                          # when the engine came there
    reference: list[float] = field(default_factory=list)      # mean of z there (the reference)
    ref_sum: list[float] = field(default_factory=list)        # ... being formed: sum and count
    ref_n: list[int] = field(default_factory=list)
    series: dict[str, SeriesMemory] = field(default_factory=dict)
    mode: str = "normal"
    run_on: int = 0                     # rows in a row with p_no_fault below the threshold
    run_off: int = 0                    # ... above off_threshold (or quiet, for an anomaly)
    run_anomaly: int = 0                # ... with an unexplained residual
    episode: Episode_ | None = None
    counts: dict[str, int] = field(default_factory=dict)
    first_seen: dict[str, float] = field(default_factory=dict)

    def to_dict(self, identity: dict[str, Any]) -> dict[str, Any]:
        return {
            "kind": KIND, "version": STATE_VERSION, "identity": identity,
            "n_rows": self.n_rows, "last_time": _f(self.last_time), "dts": self.dts,
            "usable_prev": self.usable_prev, "restart_time": _f(self.restart_time),
            "lag": [_f(v) for v in self.lag], "ma_speed": self.ma_speed, "ma_rack": self.ma_rack,
            "ma_prev": [_f(v) for v in self.ma_prev], "last_fast": _f(self.last_fast),
            "y": [[_f(v) for v in row] for row in self.y], "k": self.k,
            "normal_since": [_f(v) for v in self.normal_since],
            "anchor": [_f(v) for v in self.anchor], "anchor_time": _f(self.anchor_time),
            "reference": [_f(v) for v in self.reference],
            "ref_sum": [_f(v) for v in self.ref_sum], "ref_n": list(self.ref_n),
            "series": {ch: [_f(m.value), _f(m.time), _f(m.run_start), _f(m.run_estimate)]
                       for ch, m in self.series.items()},
            "mode": self.mode, "run_on": self.run_on, "run_off": self.run_off,
            "run_anomaly": self.run_anomaly,
            "episode": self.episode.to_dict() if self.episode else None,
            "counts": dict(self.counts), "first_seen": dict(self.first_seen)}

    @classmethod
    def from_dict(cls, d: Any, *, identity: dict[str, Any], source: str = "state") -> MonitorState:
        if not isinstance(d, dict) or d.get("kind") != KIND:
            raise InputError(f"{source}: not a monitor state (expected kind '{KIND}')")
        if d.get("version") != STATE_VERSION:
            raise InputError(f"{source}: state version {d.get('version')!r} is not supported; "
                             f"expected {STATE_VERSION}")
        saved = d.get("identity", {})
        if not isinstance(saved, dict):
            raise InputError(f"{source}: damaged monitor state (identity: expected an object, "
                             f"got {type(saved).__name__})")
        for key, value in identity.items():
            if saved.get(key) != value:
                raise InputError(f"{source}: the state was saved with {key} {saved.get(key)!r}; "
                                 f"this monitor has {value!r} (start without the state, or use "
                                 "the model, knowledge base and settings it was saved with)")
        try:
            ep = d.get("episode")
            episode = None
            if ep is not None:
                episode = Episode_(str(ep["kind"]), float(ep["start"]), int(ep["rows"]),
                                   [float(x) for x in ep["p_sum"]],
                                   [float(x) for x in ep["p_peak"]],
                                   [float(x) for x in ep["g_peak"]],
                                   [float(x) for x in ep["post_sum"]],
                                   {str(a): str(b) for a, b in ep["channels"].items()})
            return cls(
                n_rows=int(d["n_rows"]),
                last_time=None if d["last_time"] is None else float(d["last_time"]),
                dts=[float(x) for x in d["dts"]], usable_prev=bool(d["usable_prev"]),
                restart_time=None if d["restart_time"] is None else float(d["restart_time"]),
                lag=[_back(v) for v in d["lag"]], ma_speed=[float(x) for x in d["ma_speed"]],
                ma_rack=[float(x) for x in d["ma_rack"]],
                ma_prev=[_back(v) for v in d["ma_prev"]],
                last_fast=None if d["last_fast"] is None else float(d["last_fast"]),
                y=[[_back(v) for v in row] for row in d["y"]],
                k=[[int(v) for v in row] for row in d["k"]],
                normal_since=[_back(v) for v in d["normal_since"]],
                anchor=[_back(v) for v in d["anchor"]],
                anchor_time=None if d["anchor_time"] is None else float(d["anchor_time"]),
                reference=[_back(v) for v in d["reference"]],
                ref_sum=[_back(v) for v in d["ref_sum"]], ref_n=[int(v) for v in d["ref_n"]],
                series={str(ch): SeriesMemory(*(_back(x) for x in m))
                        for ch, m in d["series"].items()},
                mode=str(d["mode"]), run_on=int(d["run_on"]), run_off=int(d["run_off"]),
                run_anomaly=int(d["run_anomaly"]),
                episode=episode, counts={str(a): int(b) for a, b in d["counts"].items()},
                first_seen={str(a): float(b) for a, b in d["first_seen"].items()})
        except (KeyError, TypeError, ValueError, AttributeError, OverflowError) as exc:
            raise InputError(f"{source}: damaged monitor state ({type(exc).__name__}: {exc})") \
                from None


def settings_identity(settings: Any) -> dict[str, Any]:
    return {f.name: (list(v) if isinstance(v := getattr(settings, f.name), tuple) else v)
            for f in dataclasses.fields(settings)}
