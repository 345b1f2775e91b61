"""The monitor's memory between samples, explicit and serialisable: one part per stage.

Everything the monitor remembers of the past lives here, each stage's own part apart
(:mod:`.stages` reads a part and returns the next one, never changing the one it was given):

* :class:`ClockState`: rows seen, the last time, the steps the sampling period is measured on,
  whether the last row was usable, when the current stretch of usable data started;
* ``series``: the series checks of every channel (:class:`~fdi_expert.validation.SeriesMemory`);
* :class:`LagState`: the thermocouple lag of each temperature estimate;
* :class:`TransientState`: the recent speed and rack, and the last fast change;
* :class:`MemoryState`: the two memories of every channel, how many samples each has seen, how
  long each fast memory has been back to normal, when each channel last had a reading;
* :class:`NoiseState`: the live noise of every channel (:mod:`.noise`);
* :class:`ChangeState`: the change detector's operating point and its reference;
* :class:`StatusState`: the status, its hysteresis timers and the episode in progress;
* :class:`CountState`: the counts behind the warnings.

:meth:`MonitorState.to_dict` gives plain JSON (``NaN`` as ``null``) with a ``version`` and the
identity of what produced it (model and knowledge-base hashes, threshold, settings); restoring
it into another configuration is refused.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from ..errors import InputError
from ..validation import SeriesMemory

STATE_VERSION = 2
KIND = "fdi-expert-monitor-state"


def _f(v: Any) -> float | None:
    return None if v is None or (isinstance(v, float) and not math.isfinite(v)) else float(v)


def _episode(ep: Any) -> Episode_ | None:
    """An episode in progress from its saved form (None for none)."""
    if ep is None:
        return None
    return Episode_(str(ep["kind"]), float(ep["start"]), int(ep["rows"]),
                    [float(x) for x in ep["p_sum"]], [float(x) for x in ep["p_peak"]],
                    [float(x) for x in ep["g_peak"]], [float(x) for x in ep["post_sum"]],
                    {str(a): str(b) for a, b in ep["channels"].items()},
                    str(ep.get("units", "")), int(ep.get("units_rows", 0)))


def _units_state(u: Any) -> UnitsState:
    """The units stage's part of a saved state: [code, shift]."""
    from ..units import MISTAKES
    if not isinstance(u, list) or len(u) != 2:
        raise ValueError(f"units: expected [code, shift], got {u!r}")
    code = int(u[0])
    if not 0 <= code < len(MISTAKES):
        raise ValueError(f"units: code {u[0]!r} is none of the units mistakes (0 to "
                         f"{len(MISTAKES) - 1})")
    return UnitsState(code, _back(u[1]))


def _back(v: Any) -> float:
    return float("nan") if v is None else float(v)


def _lag_state(d: dict[str, Any]) -> LagState:
    """The lag's part of a saved state (``lag_band``: the lows and highs, where the model
    allows a range of time constants)."""
    values = [_back(v) for v in d["lag"]]
    waiting = [bool(v) for v in d.get("lag_waiting", [])]
    if waiting and (len(waiting) != len(values)
                    or not all(isinstance(v, bool) for v in d["lag_waiting"])):
        raise ValueError("lag_waiting: expected one true or false per temperature")
    if "lag_band" not in d:
        return LagState(values, waiting=waiting)
    low, high = ([_back(v) for v in row] for row in d["lag_band"])
    return LagState(values, low, high, _opt(d.get("lag_cold_time")), waiting)


def _opt(v: Any) -> float | None:
    return None if v is None else float(v)


@dataclass(slots=True)
class Episode_:
    """The episode in progress (its sums grow while it lasts)."""

    kind: str
    start: float
    rows: int = 0
    p_sum: list[float] = field(default_factory=list)       # per engine fault
    p_peak: list[float] = field(default_factory=list)      # per engine fault
    g_peak: list[float] = field(default_factory=list)      # per engine fault: its group's peak
    post_sum: list[float] = field(default_factory=list)    # per hypothesis
    channels: dict[str, str] = field(default_factory=dict)
    units: str = ""                                        # a likely units mistake seen
    units_rows: int = 0                                    # the rows it was seen on

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "start": self.start, "rows": self.rows, "p_sum": self.p_sum,
                "p_peak": self.p_peak, "g_peak": self.g_peak, "post_sum": self.post_sum,
                "channels": self.channels, "units": self.units, "units_rows": self.units_rows}

    def copy(self) -> Episode_:
        return Episode_(self.kind, self.start, self.rows, list(self.p_sum), list(self.p_peak),
                        list(self.g_peak), list(self.post_sum), dict(self.channels), self.units,
                        self.units_rows)


@dataclass(frozen=True, slots=True)
class ClockState:
    n_rows: int = 0
    last_time: float | None = None
    dts: tuple[float, ...] = ()          # the first steps (the sampling period's median)
    usable_prev: bool = False
    restart_time: float | None = None
    last_usable: float | None = None     # the last usable row's time
    # the last row with valid speed and rack that was not usable (stopped, outside the range)
    last_blocked: float | None = None


@dataclass(frozen=True, slots=True)
class LagState:
    values: list[float] = field(default_factory=list)       # per temperature channel
    # the same through the lowest and highest time constants the model allows, where it
    # could not tell them (:func:`fdi_expert.monitor.stages.lag`); else empty
    low: list[float] = field(default_factory=list)
    high: list[float] = field(default_factory=list)
    cold_time: float | None = None      # the last restart with a cooled probe (band only)
    # per temperature channel: True while its probe waits for its first reading since a
    # restart (its lag starts from that reading); empty: none waits
    waiting: list[bool] = field(default_factory=list)


@dataclass(frozen=True, slots=True)
class TransientState:
    ma_speed: list[float] = field(default_factory=list)
    ma_rack: list[float] = field(default_factory=list)
    ma_prev: list[float] = field(default_factory=lambda: [math.nan, math.nan])  # [speed, rack]
    last_fast: float | None = None


@dataclass(frozen=True, slots=True)
class MemoryState:
    y: list[list[float]] = field(default_factory=list)      # [fast, slow] x channels
    k: list[list[int]] = field(default_factory=list)
    normal_since: list[float] = field(default_factory=list)  # fast memory normal since (NaN: not)
    # the last time each channel had a reading (a finite residual); NaN: none yet. Empty in a
    # state saved before it was kept: the first row fed counts as the last reading
    seen: list[float] = field(default_factory=list)
    # the clip's window (:func:`fdi_expert.monitor.stages.clip`): the normalised residuals of
    # the last rows before the next chunk (CLIP_WINDOW - 1 rows x channels; NaN: no sample)
    recent: list[list[float]] = field(default_factory=list)


@dataclass(frozen=True, slots=True)
class UnitsState:
    code: int = 0                       # the units mistake of the last steady row
    shift: float = math.nan


@dataclass(frozen=True, slots=True)
class NoiseState:
    y: list[float] = field(default_factory=list)            # EWMA of |first differences|
    k: list[int] = field(default_factory=list)              # differences seen
    prev: list[float] = field(default_factory=list)         # the last row's residuals
    prev_time: float | None = None
    prev_steady: bool = False
    prev2: list[float] = field(default_factory=list)        # ... and the row before it
    prev2_time: float | None = None
    prev2_steady: bool = False


@dataclass(frozen=True, slots=True)
class ChangeState:
    anchor: list[float] = field(default_factory=list)       # operating point of the reference
    anchor_time: float | None = None                        # when the engine came there
    reference: list[float] = field(default_factory=list)    # mean of z there (the reference)
    ref_sum: list[float] = field(default_factory=list)      # ... being formed: sum and count
    ref_n: list[int] = field(default_factory=list)


@dataclass(frozen=True, slots=True)
class StatusState:
    mode: str = "normal"
    run_on: int = 0                     # rows in a row with p_no_fault below the threshold
    run_off: int = 0                    # ... above off_threshold (or quiet, for an anomaly)
    run_anomaly: int = 0                # ... with an unexplained residual
    episode: Episode_ | None = None


@dataclass(frozen=True, slots=True)
class CountState:
    counts: dict[str, int] = field(default_factory=dict)
    first_seen: dict[str, float] = field(default_factory=dict)
    peaks: dict[str, float] = field(default_factory=dict)     # the largest value of a figure


@dataclass(frozen=True, slots=True)
class MonitorState:
    """See the module docstring: the parts of every stage."""

    clock: ClockState = ClockState()
    series: dict[str, SeriesMemory] = field(default_factory=dict)
    lag: LagState = LagState()
    transient: TransientState = TransientState()
    memory: MemoryState = MemoryState()
    noise: NoiseState = NoiseState()
    units: UnitsState = UnitsState()
    change: ChangeState = ChangeState()
    status: StatusState = StatusState()
    counts: CountState = CountState()
    # with two faults at once in the network: each ambiguity group's own status and episode
    # (:func:`fdi_expert.monitor.status.fault_episodes`), in the order of Context.fault_sets
    fault_status: tuple[StatusState, ...] = ()

    @classmethod
    def new(cls, n_channels: int, n_temperatures: int) -> MonitorState:
        C = n_channels
        return cls(lag=LagState([math.nan] * n_temperatures),
                   memory=MemoryState([[0.0] * C, [0.0] * C], [[0] * C, [0] * C],
                                      [math.nan] * C, [math.nan] * C))

    def to_dict(self, identity: dict[str, Any]) -> dict[str, Any]:
        c, t, m, ch, s, n = (self.clock, self.transient, self.memory, self.change, self.status,
                             self.counts)
        return {
            "kind": KIND, "version": STATE_VERSION, "identity": identity,
            "n_rows": c.n_rows, "last_time": _f(c.last_time), "dts": list(c.dts),
            "usable_prev": c.usable_prev, "restart_time": _f(c.restart_time),
            "lag": [_f(v) for v in self.lag.values],
            **({"lag_band": [[_f(v) for v in self.lag.low], [_f(v) for v in self.lag.high]],
                "lag_cold_time": _f(self.lag.cold_time)} if self.lag.low else {}),
            **({"lag_waiting": list(self.lag.waiting)} if any(self.lag.waiting) else {}),
            "ma_speed": t.ma_speed,
            "ma_rack": t.ma_rack, "ma_prev": [_f(v) for v in t.ma_prev],
            "last_fast": _f(t.last_fast),
            "y": [[_f(v) for v in row] for row in m.y], "k": m.k,
            "normal_since": [_f(v) for v in m.normal_since],
            "seen": [_f(v) for v in m.seen],
            "clip_recent": [[_f(v) for v in row] for row in m.recent],
            "noise": {"y": [_f(v) for v in self.noise.y], "k": list(self.noise.k),
                      "prev": [_f(v) for v in self.noise.prev],
                      "prev_time": _f(self.noise.prev_time),
                      "prev_steady": self.noise.prev_steady,
                      "prev2": [_f(v) for v in self.noise.prev2],
                      "prev2_time": _f(self.noise.prev2_time),
                      "prev2_steady": self.noise.prev2_steady},
            "units": [self.units.code, _f(self.units.shift)],
            "anchor": [_f(v) for v in ch.anchor], "anchor_time": _f(ch.anchor_time),
            "reference": [_f(v) for v in ch.reference],
            "ref_sum": [_f(v) for v in ch.ref_sum], "ref_n": list(ch.ref_n),
            "last_usable": _f(c.last_usable), "last_blocked": _f(c.last_blocked),
            "series": {name: [_f(x.value), _f(x.time), _f(x.run_start), _f(x.run_estimate)]
                       for name, x in self.series.items()},
            "mode": s.mode, "run_on": s.run_on, "run_off": s.run_off,
            "run_anomaly": s.run_anomaly,
            "episode": s.episode.to_dict() if s.episode else None,
            "counts": dict(n.counts), "first_seen": dict(n.first_seen),
            "peaks": dict(n.peaks),
            "fault_status": [{"mode": g.mode, "run_on": g.run_on, "run_off": g.run_off,
                              "episode": g.episode.to_dict() if g.episode else None}
                             for g in self.fault_status]}

    @classmethod
    def from_dict(cls, d: Any, *, identity: dict[str, Any], source: str = "state") -> MonitorState:
        if not isinstance(d, dict) or d.get("kind") != KIND:
            run = isinstance(d, dict) and d.get("kind") == "fdi-expert-monitor-run"
            raise InputError(f"{source}: not a monitor state (expected kind '{KIND}')" + (
                ": this is the state file of 'fdi-expert monitor --state'; the monitor's state "
                "is its 'monitor' part (its times shifted by the file's time_origin where the "
                "run had ISO times)" if run else ""))
        if d.get("version") != STATE_VERSION:
            raise InputError(f"{source}: state version {d.get('version')!r} is not supported; "
                             f"expected {STATE_VERSION}")
        saved = d.get("identity", {})
        if not isinstance(saved, dict):
            raise InputError(f"{source}: damaged monitor state (identity: expected an object, "
                             f"got {type(saved).__name__})")
        for key, value in identity.items():
            got = saved.get(key)
            if key == "settings" and isinstance(got, dict) and isinstance(value, dict):
                # a setting added since the state was saved (white_slope) has its default
                got = {**settings_identity(_default_settings()), **got}
            if got != value:
                raise InputError(f"{source}: the state was saved with {key} {saved.get(key)!r}; "
                                 f"this monitor has {value!r} (start without the state, or use "
                                 "the model, knowledge base and settings it was saved with)")
        try:
            episode = _episode(d.get("episode"))
            return cls(
                clock=ClockState(int(d["n_rows"]), _opt(d["last_time"]),
                                 tuple(float(x) for x in d["dts"]), bool(d["usable_prev"]),
                                 _opt(d["restart_time"]), _opt(d["last_usable"]),
                                 _opt(d.get("last_blocked"))),
                series={str(name): SeriesMemory(*(_back(x) for x in m))
                        for name, m in d["series"].items()},
                lag=_lag_state(d),
                transient=TransientState([float(x) for x in d["ma_speed"]],
                                         [float(x) for x in d["ma_rack"]],
                                         [_back(v) for v in d["ma_prev"]],
                                         _opt(d["last_fast"])),
                memory=MemoryState([[_back(v) for v in row] for row in d["y"]],
                                   [[int(v) for v in row] for row in d["k"]],
                                   [_back(v) for v in d["normal_since"]],
                                   [_back(v) for v in d.get("seen", [])],
                                   [[_back(v) for v in row] for row in d.get("clip_recent", [])]),
                noise=NoiseState([_back(v) for v in d["noise"]["y"]],
                                 [int(v) for v in d["noise"]["k"]],
                                 [_back(v) for v in d["noise"]["prev"]],
                                 _opt(d["noise"]["prev_time"]), bool(d["noise"]["prev_steady"]),
                                 [_back(v) for v in d["noise"]["prev2"]],
                                 _opt(d["noise"]["prev2_time"]),
                                 bool(d["noise"]["prev2_steady"])),
                units=_units_state(d["units"]),
                change=ChangeState([_back(v) for v in d["anchor"]], _opt(d["anchor_time"]),
                                   [_back(v) for v in d["reference"]],
                                   [_back(v) for v in d["ref_sum"]],
                                   [int(v) for v in d["ref_n"]]),
                status=StatusState(str(d["mode"]), int(d["run_on"]), int(d["run_off"]),
                                   int(d["run_anomaly"]), episode),
                counts=CountState({str(a): int(b) for a, b in d["counts"].items()},
                                  {str(a): float(b) for a, b in d["first_seen"].items()},
                                  {str(a): float(b) for a, b in d["peaks"].items()}),
                fault_status=tuple(StatusState(str(g["mode"]), int(g["run_on"]),
                                               int(g["run_off"]), 0, _episode(g["episode"]))
                                   for g in d.get("fault_status", [])))
        except KeyError as exc:
            raise InputError(f"{source}: damaged monitor state (the key {exc} is missing)") \
                from None
        except (TypeError, ValueError, AttributeError, OverflowError, IndexError) as exc:
            raise InputError(f"{source}: damaged monitor state ({type(exc).__name__}: {exc})") \
                from None


def _default_settings() -> Any:
    from .settings import MonitorSettings
    return MonitorSettings()


def settings_identity(settings: Any) -> dict[str, Any]:
    return {f.name: (list(v) if isinstance(v := getattr(settings, f.name), tuple) else v)
            for f in dataclasses.fields(settings)}
