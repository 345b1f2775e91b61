"""What the monitor gives back: rows, episodes and status changes."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..channels import TEMPERATURES

if TYPE_CHECKING:
    import pandas as pd


def _num(v: float | None) -> float | None:
    return float(v) if v is not None and math.isfinite(v) else None


@dataclass(frozen=True, slots=True)
class Episode:
    """A stretch of status ``fault`` (or ``anomaly``).

    For a fault episode ``fault`` is the fault that led it (the highest mean probability) and
    ``group`` its ambiguity group; ``peak_probability`` is the peak of that fault's own
    probability, ``peak_group_probability`` the peak of the group's (the same for a fault
    alone). When the group has several faults, the sensors cannot tell them apart: say the
    group, and read ``peak_group_probability``. An anomaly episode names the ``channels`` whose
    residuals no hypothesis explained; ``mismatch`` says its readings fit no hypothesis (the
    network's mismatch node: no channel or units mistake named).
    """

    start: float
    end: float | None                  # None: still open at the end of the data
    kind: str                          # fault | anomaly
    fault: str = ""
    group: tuple[str, ...] = ()
    peak_probability: float = float("nan")
    peak_group_probability: float = float("nan")
    detail: dict[str, Any] = field(default_factory=dict)
    channels: dict[str, str] = field(default_factory=dict)     # anomaly: channel -> direction
    units: str = ""                    # a likely units mistake on its rows (fdi_expert.units):
    #                                    an anomaly's cause, or readings a fault was decided without
    mismatch: bool = False             # anomaly: the readings fit no hypothesis

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "start": self.start, "end": self.end, "fault": self.fault or None,
                "group": list(self.group), "peak_probability": _num(self.peak_probability),
                "peak_group_probability": _num(self.peak_group_probability),
                "detail": dict(self.detail), "channels": dict(self.channels),
                "units": self.units or None, "mismatch": self.mismatch}

    def describe(self, names: dict[str, str], time_text: Any = None) -> str:
        """One line for the engineer; ``time_text(t)`` formats a time (default
        :func:`format_time`)."""
        def when(t: float | None) -> str:
            if t is None:
                return "end of data"
            return str(time_text(t)) if time_text else format_time(t)
        span = f"{when(self.start)} - {when(self.end)}"
        if self.kind == "anomaly" and self.units:
            return f"  {span}: likely units mistake ({self.units}): those readings excluded " \
                   "(check the logger's units and offsets)"
        if self.kind == "anomaly" and self.mismatch:
            return f"  {span}: {MISMATCH_EPISODE}"
        if self.kind == "anomaly":
            chans = ", ".join(f"{c} {d}" for c, d in self.channels.items())
            return f"  {span}: unexplained anomaly ({chans}): no fault of the knowledge base " \
                   "explains it"
        det = "".join(f", {k} {v}" for k, v in self.detail.items())
        without = (f"; decided without the readings of a likely units mistake ({self.units}): "
                   "check the logger's units and offsets" if self.units else "")
        if len(self.group) > 1:
            return (f"  {span}: {', '.join(self.group)} (cannot be told apart by these sensors; "
                    f"most probable {self.fault}{det}), peak p(group) = "
                    f"{self.peak_group_probability:.2f}{without}")
        return f"  {span}: {self.fault} {names.get(self.fault, '')}{det}, peak p = " \
               f"{self.peak_probability:.2f}{without}"


MISMATCH_EPISODE = ("readings that fit no hypothesis of the knowledge base (the model may not "
                    "describe this engine here, two faults may be present at once, or the "
                    "fault is not in the knowledge base)")
EPOCH_MIN_S = 1e8      # a time above this (1973-03-03) is read as Unix time


def format_time(t: float, origin: str | None = None) -> str:
    """A monitor time as the engineer reads it: ``origin`` + ``t`` as an ISO 8601 time when the
    series had ISO times, a Unix time (a CAN bus, a decoded log) as ISO 8601 UTC, seconds
    otherwise.

    >>> format_time(1054.0), format_time(1670000000.0)
    ('1054 s', '2022-12-02T16:53:20Z')
    >>> format_time(90.0, "2026-12-01T00:00:00+00:00")
    '2026-12-01T00:01:30+00:00'
    """
    import datetime as dt
    if origin is not None:
        return (dt.datetime.fromisoformat(origin) + dt.timedelta(seconds=float(t))).isoformat()
    if t >= EPOCH_MIN_S:
        stamp = dt.datetime.fromtimestamp(float(t), dt.UTC)
        text = stamp.isoformat(timespec="seconds" if float(t).is_integer() else "milliseconds")
        return text.replace("+00:00", "Z")
    return f"{t:g} s"


@dataclass(frozen=True, slots=True)
class StatusChange:
    time: float
    before: str
    after: str


@dataclass(frozen=True, slots=True)
class MonitorResult:
    """Rows decided by a run or an update: arrays of shape (n,) or (n, k), one row per input
    row. Probabilities are NaN on indeterminate rows (``note`` says why). ``warnings`` says
    everything the monitor has seen so far (its counts, repeated on every update);
    ``new_warnings`` only what first appeared in these rows, so that a stream is told each
    thing once."""

    time: np.ndarray
    status: np.ndarray                 # "normal" | "fault" | "anomaly" | "indeterminate"
    p_no_fault: np.ndarray
    p_fault: np.ndarray                # (n, n_faults) engine faults
    p_sensor: np.ndarray               # (n, n_sensor) sensor problems
    p_condition: np.ndarray            # (n, n_condition) changed operating conditions
    faults: tuple[str, ...]
    sensor_faults: tuple[str, ...]
    condition_faults: tuple[str, ...]
    top_fault: np.ndarray              # "" where status is not fault
    group: np.ndarray                  # ambiguity group of top_fault, "F4 F5 F6"
    note: np.ndarray                   # why a row is indeterminate, or which channels are unexplained
    transient: np.ndarray
    evidence: np.ndarray               # (n, n_channels) accumulated evidence z*
    channels: tuple[str, ...]
    episodes: tuple[Episode, ...]      # episodes that ended in these rows, then an open one
    changes: tuple[StatusChange, ...]
    warnings: tuple[str, ...] = ()     # everything seen so far (the counts of the whole stream)
    new_warnings: tuple[str, ...] = ()  # ... those first seen in these rows (each once)
    # (n, n_channels) the temperatures' evidence with their shared part kept, where the monitor
    # read it beside ``evidence`` (its memberships mixed in at SHARED_MIX), NaN elsewhere;
    # None: not known (results read back from a file without those columns)
    evidence_whole: np.ndarray | None = None
    # with two faults at once in the network: each ambiguity group's episodes within the
    # alarms (those that ended in these rows, then those still open); () one at a time
    fault_episodes: tuple[Episode, ...] = ()
    # ... and per row the groups in such an episode there ("F1;F3"), None one at a time
    fault_groups: np.ndarray | None = None
    # (n, 3) the leading fault's severity, its 90 % interval's low and high, on the first row of
    # each minute where it is a fault row (NaN elsewhere; None: results read without them)
    severity: np.ndarray | None = None
    # (n,) the variant sized on those rows ("cylinder=2 direction=decrease"; "" for a fault
    # without variants and elsewhere; None: results read without the column)
    severity_variant: np.ndarray | None = None
    # (n,) on those rows, the filter differential pressure measured brought to the rated point
    # (bar; NaN elsewhere; None: results read without the column)
    filter_dp_rated: np.ndarray | None = None
    # (n,) on those rows, how far the fuel supply (pump inlet) pressure has fallen below its
    # healthy estimate, brought to the rated point (bar; NaN elsewhere; None: read without it)
    supply_drop_rated: np.ndarray | None = None
    # with two faults at once in the network: on the sized rows, the second fault of at least
    # 0.5 probability (n,) ("" where none), its severity and interval (n, 3) and variant (n,),
    # sized together with the leading one; None one fault at a time
    second_fault: np.ndarray | None = None
    second_severity: np.ndarray | None = None
    second_variant: np.ndarray | None = None
    # (n,) P(no hypothesis of the knowledge base describes the row's readings): the network's
    # mismatch node (NaN on indeterminate rows; None: results read without the column)
    p_mismatch: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.time.size)

    def columns(self) -> dict[str, np.ndarray]:
        """The results table: the contract's columns first (time, status, p_no_fault, p_<fault>,
        top_fault), then group, severity, severity_low, severity_high (the leading fault's
        size and its 90 % interval, on the first row of each minute if a fault row) and
        severity_variant (the variant sized: cylinder and direction, F2's mode), filter_dp_rated
        and supply_drop_rated (on those rows the filter differential pressure measured and the
        fall of the fuel supply pressure below its healthy value, at the rated point), with two
        faults at once second_fault, second_severity, second_severity_low,
        second_severity_high and second_severity_variant (the second probable fault sized with
        the leading one), the sensor and condition hypotheses, p_mismatch (the readings fit no
        hypothesis), note, transient, the evidence z_<channel>, and zw_<channel> for each
        temperature: its evidence with the temperatures' shared part kept, where the monitor
        read it too (NaN elsewhere), so that a row's evidence can be diagnosed again as the
        monitor did (:meth:`~fdi_expert.diagnosis.Diagnoser.assess_evidence`)."""
        cols: dict[str, np.ndarray] = {"time": self.time, "status": self.status,
                                       "p_no_fault": self.p_no_fault}
        for k, f in enumerate(self.faults):
            cols[f"p_{f}"] = self.p_fault[:, k]
        cols["top_fault"] = self.top_fault
        cols["group"] = self.group
        if self.fault_groups is not None:      # two faults at once in the network
            cols["fault_groups"] = self.fault_groups
        sev = self.severity if self.severity is not None else np.full((self.time.size, 3), np.nan)
        cols["severity"], cols["severity_low"], cols["severity_high"] = sev.T
        cols["severity_variant"] = (self.severity_variant if self.severity_variant is not None
                                    else np.full(self.time.size, "", dtype=object))
        cols["filter_dp_rated"] = (self.filter_dp_rated if self.filter_dp_rated is not None
                                   else np.full(self.time.size, np.nan))
        cols["supply_drop_rated"] = (self.supply_drop_rated if self.supply_drop_rated is not None
                                     else np.full(self.time.size, np.nan))
        if self.second_fault is not None:      # two faults at once in the network
            cols["second_fault"] = self.second_fault
            sev2 = (self.second_severity if self.second_severity is not None
                    else np.full((self.time.size, 3), np.nan))
            (cols["second_severity"], cols["second_severity_low"],
             cols["second_severity_high"]) = sev2.T
            cols["second_severity_variant"] = (
                self.second_variant if self.second_variant is not None
                else np.full(self.time.size, "", dtype=object))
        for k, f in enumerate(self.sensor_faults):
            cols[f"p_{f}"] = self.p_sensor[:, k]
        for k, f in enumerate(self.condition_faults):
            cols[f"p_{f}"] = self.p_condition[:, k]
        cols["p_mismatch"] = (self.p_mismatch if self.p_mismatch is not None
                              else np.full(self.time.size, np.nan))
        cols["note"] = self.note
        cols["transient"] = self.transient.astype(np.int8)
        for c, ch in enumerate(self.channels):
            cols[f"z_{ch}"] = self.evidence[:, c]
        whole = self.evidence_whole
        for c, ch in enumerate(self.channels):
            if ch in TEMPERATURES:
                cols[f"zw_{ch}"] = (whole[:, c] if whole is not None
                                    else np.full(self.time.size, np.nan))
        return cols

    def to_frame(self) -> pd.DataFrame:
        import pandas as pd
        return pd.DataFrame(self.columns())

    @classmethod
    def concat(cls, parts: list[MonitorResult]) -> MonitorResult:
        """One result from consecutive ones (episodes still open in a part are dropped unless
        it is the last part: the later parts carry them on)."""
        first, last = parts[0], parts[-1]
        arrays = {}
        for name in ("time", "status", "p_no_fault", "p_fault", "p_sensor", "p_condition",
                     "top_fault", "group", "note", "transient", "evidence"):
            arrays[name] = np.concatenate([getattr(p, name) for p in parts])
        arrays["severity"] = np.concatenate([
            p.severity if p.severity is not None else np.full((p.time.size, 3), np.nan)
            for p in parts])
        arrays["severity_variant"] = np.concatenate([
            p.severity_variant if p.severity_variant is not None
            else np.full(p.time.size, "", dtype=object) for p in parts])
        for name in ("filter_dp_rated", "supply_drop_rated", "p_mismatch"):
            arrays[name] = np.concatenate([
                getattr(p, name) if getattr(p, name) is not None else np.full(p.time.size, np.nan)
                for p in parts])
        arrays["evidence_whole"] = np.concatenate([
            p.evidence_whole if p.evidence_whole is not None else np.full(p.evidence.shape, np.nan)
            for p in parts])
        episodes = [e for p in parts[:-1] for e in p.episodes if e.end is not None]
        episodes += list(last.episodes)
        fault_eps = [e for p in parts[:-1] for e in p.fault_episodes if e.end is not None]
        fault_eps += list(last.fault_episodes)
        if all(p.fault_groups is not None for p in parts):
            arrays["fault_groups"] = np.concatenate([p.fault_groups for p in parts])
        if all(p.second_fault is not None for p in parts):
            arrays["second_fault"] = np.concatenate([p.second_fault for p in parts])
            arrays["second_severity"] = np.concatenate([
                p.second_severity if p.second_severity is not None
                else np.full((p.time.size, 3), np.nan) for p in parts])
            arrays["second_variant"] = np.concatenate([
                p.second_variant if p.second_variant is not None
                else np.full(p.time.size, "", dtype=object) for p in parts])
        return cls(**arrays, faults=first.faults, sensor_faults=first.sensor_faults,
                   condition_faults=first.condition_faults, channels=first.channels,
                   episodes=tuple(episodes), fault_episodes=tuple(fault_eps),
                   changes=tuple(c for p in parts for c in p.changes),
                   warnings=last.warnings,
                   new_warnings=tuple(w for p in parts for w in p.new_warnings))
