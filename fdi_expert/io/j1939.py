"""The SAE J1939 adapter: CAN logs and a live bus become rows of channel values in edge units.

The parameters, one J1939 SPN each, are described by the shipped database ``j1939.dbc`` (next to
this module, loaded with :func:`load_database`); the DBC is the single source of layout and
scaling, and this module converts its units to the edge units of the channel table (``kPa`` ->
``bar`` and so on). Units are converted here and nowhere else.

===========================  ====  =========  ==============  ==========================
channel                      unit  SPN        PGN (acronym)   position, scaling
===========================  ====  =========  ==============  ==========================
engine_speed                 rpm   190        61444 (EEC1)    bytes 4-5, 0.125 rpm/bit
rack_position                %     1210       65170 (EI1)     byte 4, 0.4 %/bit
engine_power                 kW    1242       65170 (EI1)     bytes 7-8, 0.5 kW/bit
pump_inlet_pressure          bar   94         65263 (EFL/P1)  byte 1, 4 kPa/bit, gauge
fuel_filter_inlet_pressure   bar   94 + 95    + 65276 (DD1)   see below
exhaust_temp_cyl1..4         °C    1137-1140  65187 (EPT1)    bytes 1-2, 3-4, 5-6, 7-8
exhaust_temp_cyl5..6         °C    1141-1142  65186 (EPT2)    bytes 1-2, 3-4
turbine_inlet_temp_flywheel  °C    1180       65176 (TCI4)    bytes 1-2
turbine_inlet_temp_gear      °C    1181       65176 (TCI4)    bytes 3-4
charge_air_pressure          bar   102        65270 (IC1)     byte 2, 2 kPa/bit, gauge
charge_air_temp              °C    105        65270 (IC1)     byte 3, 1 °C/bit, -40 °C
===========================  ====  =========  ==============  ==========================

All temperatures are 2 bytes, 0.03125 °C/bit, offset -273 °C. J1939 has no fuel filter *inlet*
pressure; it has SPN 95, Engine Fuel Filter Differential Pressure (PGN 65276 DD1, byte 3,
2 kPa/bit), so ``fuel_filter_inlet_pressure = pump_inlet_pressure + filter dP``.

Sources (also in the DBC's comment header):

* SAE J1939 Digital Annex (J1939DA, 2018 edition), the rows of PGN 65170, 65176, 65186, 65187,
  65263, 65270 and 65276, as redistributed in the public repository
  ``OlegShishlyannikov/canscope`` (``thirdparty/j1939da_2018.csv``): start position, length,
  resolution, offset, data range and default priority of every SPN above but 190.
* EEC1 / SPN 190: the CSS Electronics J1939 demo DBC (``EngineSpeed : 24|16@1+ (0.125,0)
  [0|8031.875]``) as quoted in public code, a public J1939 ECU simulator listing of PGN 61444
  (bytes 4-5, default priority 3) and the SPN table of ``leandrogithubf/buslab-socket_full-php``.
* SPN 1210 and SPN 1242 have public definitions (J1939DA, PGN 65170 EI1), so no substitute
  parameter was needed. SPN 95 is in PGN 65276 (DD1), not in PGN 65263 (J1939DA and an
  independent ECU simulator listing agree); the decoder combines the two PGNs.

J1939-71 ranges, per parameter (the most significant byte decides):

* ``0x00-0xFA`` (1 byte), ``0x0000-0xFAFF`` (2 bytes): a measurement;
* ``0xFE``, ``0xFE00-0xFEFF``: *error indicator*: the value is NaN and its status
  ``"error"``; the monitor takes the status as a mask (the channel is then a sensor problem,
  reason ``j1939_error``), and ``j1939 decode`` writes it as a ``<channel>_status`` column
  (``error``) that the series reader turns back into the mask. Validation
  (:mod:`fdi_expert.validation`) knows no J1939 code: the DBC and these bits are the single
  source;
* ``0xFF``, ``0xFF00-0xFFFF``: *not available*: NaN (unobserved), status ``"na"``;
* ``0xFB-0xFD``, ``0xFB00-0xFDFF`` (parameter specific or reserved): not a measurement: NaN,
  status ``"reserved"``.

fuel_filter_inlet_pressure is NaN when either SPN is not available, reserved or unheld (its
status then ``"na"``, ``"reserved"`` or ``"missing"``); when either is an error (and both are
held), its status is ``"error"``.

Rows: a stream of frames becomes rows at a fixed period; row ``k`` stands at ``t_k = k *
period_s`` (multiples of the period in the frames' time base) and holds, for each channel, the
latest value received at or before ``t_k``, no older than ``max_age_s`` (default three periods),
else NaN. A period without any accepted frame is a gap: no row. Every row (a :class:`Row`:
time, values, status) has every channel of :data:`CHANNEL_IDS`, NaN where unobserved, and the
status of each (``"ok"``, ``"error"``, ``"na"``, ``"reserved"``, or ``"missing"``: nothing
held). At the end of a log, a last row whose period is partial (a PGN that came in each of the
two rows before it did not come in it: the log was cut within its period) is dropped.

Frames are matched on the 18-bit PGN (priority ignored). One source address is kept for every
PGN of a run, so that two engines' ECUs on one bus never mix their signals: the one given
(``source_address``), or the first source address seen sending a known PGN; frames of known PGNs
from another source address are dropped, with one :class:`J1939Warning` per address from a
stream or a bus, and a log that has them is refused (:func:`decode_log`: give its source
address).

>>> pgn_of(0x18FEEF00), source_address_of(0x18FEEF00)
(65263, 0)
>>> pgn_of(0x0CF00417)
61444
>>> CHANNEL_SPN["exhaust_temp_cyl1"], CHANNEL_SPN["turbine_inlet_temp_gear"]
(1137, 1181)
>>> "fuel_filter_inlet_pressure" in CHANNEL_SPN       # derived from SPN 94 + SPN 95
False
"""

from __future__ import annotations

import functools
import math
import re
import threading
import time
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, Literal, NamedTuple

import numpy as np

from ..errors import InputError, where
from ..extras import require

if TYPE_CHECKING:
    import can
    import cantools.database

__all__ = [
    "CHANNEL_IDS",
    "ERROR_STATUS",
    "CHANNEL_SPN",
    "CHANNEL_UNITS",
    "FILTER_DP",
    "FILTER_DP_SPN",
    "LOG_FORMATS",
    "SIGNAL_CHANNEL",
    "UNIT_CONVERSION",
    "J1939Warning",
    "Row",
    "decode_frames",
    "decode_log",
    "encode_frames",
    "iter_bus",
    "load_database",
    "pgn_of",
    "read_log",
    "source_address_of",
    "status_column",
]

DBC_PATH = Path(__file__).with_name("j1939.dbc")

CHANNEL_IDS: tuple[str, ...] = (
    "engine_speed", "rack_position", "engine_power", "fuel_filter_inlet_pressure",
    "pump_inlet_pressure", *(f"exhaust_temp_cyl{k}" for k in range(1, 7)),
    "turbine_inlet_temp_flywheel", "turbine_inlet_temp_gear", "charge_air_pressure",
    "charge_air_temp",
)
"""Every channel the adapter outputs, in row order (the channel table plus charge air)."""

CHANNEL_UNITS: dict[str, str] = {
    "engine_speed": "rpm", "rack_position": "%", "engine_power": "kW",
    "fuel_filter_inlet_pressure": "bar", "pump_inlet_pressure": "bar",
    **{f"exhaust_temp_cyl{k}": "°C" for k in range(1, 7)},
    "turbine_inlet_temp_flywheel": "°C", "turbine_inlet_temp_gear": "°C",
    "charge_air_pressure": "bar", "charge_air_temp": "°C",
}
"""Edge unit of each output channel."""

CHANNEL_SPN: dict[str, int] = {
    "engine_speed": 190, "rack_position": 1210, "engine_power": 1242, "pump_inlet_pressure": 94,
    **{f"exhaust_temp_cyl{k}": 1136 + k for k in range(1, 7)},
    "turbine_inlet_temp_flywheel": 1180, "turbine_inlet_temp_gear": 1181,
    "charge_air_pressure": 102, "charge_air_temp": 105,
}
"""The SPN of each channel measured by one J1939 parameter (fuel_filter_inlet_pressure has none)."""

FILTER_DP = "fuel_filter_dp"
"""Key of SPN 95 (fuel filter differential pressure, bar) inside the adapter; not an output."""
FILTER_DP_SPN = 95

SIGNAL_CHANNEL: dict[str, str] = {
    "EngSpeed": "engine_speed",
    "EngFuelRackPosition": "rack_position",
    "InstantaneousEstBrakePower": "engine_power",
    "EngFuelDeliveryPress": "pump_inlet_pressure",
    "EngFuelFilterDiffPress": FILTER_DP,
    **{f"EngExhaustGasPort{k}Temp": f"exhaust_temp_cyl{k}" for k in range(1, 7)},
    "EngTurbo1TurbineIntakeTemp": "turbine_inlet_temp_flywheel",
    "EngTurbo2TurbineIntakeTemp": "turbine_inlet_temp_gear",
    "EngIntakeManifold1Press": "charge_air_pressure",
    "EngIntakeManifold1Temp": "charge_air_temp",
}
"""DBC signal name -> channel id (or :data:`FILTER_DP`)."""

UNIT_CONVERSION: dict[str, tuple[str, float]] = {
    "rpm": ("rpm", 1.0), "%": ("%", 1.0), "kW": ("kW", 1.0), "degC": ("°C", 1.0),
    "kPa": ("bar", 100.0),
}
"""DBC unit -> (edge unit, divisor): edge value = DBC physical value / divisor."""

LOG_FORMATS: dict[str, str] = {".log": "candump -l", ".asc": "Vector ASC", ".blf": "Vector BLF"}
"""Log file suffixes read by :func:`read_log`."""

Frame = tuple[float, int, bytes]
Status = Literal["ok", "error", "na", "reserved"]
RowStatus = Literal["ok", "error", "na", "reserved", "missing"]
StopSignal = threading.Event | Callable[[], bool]
ERROR_STATUS = "error"


class Row(NamedTuple):
    """One decoded row: its time (s), every channel's value in edge units (NaN where not a
    measurement) and every channel's status (``"ok"``; ``"error"``: the J1939 error
    indicator, the value NaN; ``"na"``: not available; ``"reserved"``; ``"missing"``: nothing
    received recently enough)."""

    time: float
    values: dict[str, float]
    status: dict[str, RowStatus]


def status_column(channel: str) -> str:
    """The column of a channel's status in a decoded series (``j1939 decode``): ``error`` where
    the J1939 error indicator came, empty elsewhere.

    >>> status_column("rack_position")
    'rack_position_status'
    """
    return f"{channel}_status"


class J1939Warning(UserWarning):
    """A degraded but usable J1939 input: a second source address on a stream or a bus."""


def pgn_of(arbitration_id: int) -> int:
    """The 18-bit PGN of a 29-bit J1939 identifier (priority and source address dropped).

    For PDU1 formats (PF < 240) the PDU specific byte is a destination address and is not part
    of the PGN.
    """
    pgn = (arbitration_id >> 8) & 0x3FFFF
    if (pgn >> 8) & 0xFF < 240:
        pgn &= 0x3FF00
    return pgn


def source_address_of(arbitration_id: int) -> int:
    """The source address (low byte) of a J1939 identifier."""
    return arbitration_id & 0xFF


def load_database() -> cantools.database.Database:
    """Load the shipped DBC (``j1939.dbc`` next to this module) with cantools.

    Returns
    -------
    cantools.database.Database
        A new database object on each call.

    Raises
    ------
    InputError
        If the file is missing or cannot be parsed.
    """
    require("can", what="the J1939 database")
    import cantools
    import cantools.database.errors

    try:
        db = cantools.database.load_file(str(DBC_PATH), database_format="dbc", strict=True)
    except FileNotFoundError as exc:
        raise InputError(f"{DBC_PATH}: no such file; the J1939 database ships with "
                         "fdi_expert") from exc
    except (cantools.database.errors.Error, ValueError) as exc:
        raise InputError(f"{DBC_PATH}: not a valid DBC file: {exc}") from exc
    if not isinstance(db, cantools.database.can.Database):
        raise InputError(f"{DBC_PATH}: not a CAN database")
    return db


# --------------------------------------------------------------------------------------------
# the codec: DBC signals <-> edge values


@dataclass(frozen=True, slots=True)
class _Param:
    key: str                # channel id, or FILTER_DP
    signal: str
    spn: int
    bits: int
    scale: float
    offset: float
    minimum: float
    maximum: float
    divisor: float          # edge = physical / divisor
    edge_unit: str

    def to_edge(self, raw: int) -> float:
        return (raw * self.scale + self.offset) / self.divisor

    def to_raw(self, edge: float) -> int:
        return int(round((edge * self.divisor - self.offset) / self.scale))


@dataclass(frozen=True, slots=True)
class _Msg:
    name: str
    pgn: int
    priority: int
    message: cantools.database.can.Message
    params: tuple[_Param, ...]


@dataclass(frozen=True, slots=True)
class _Codec:
    by_pgn: dict[int, _Msg]
    by_key: dict[str, tuple[_Msg, _Param]]


@functools.cache
def _codec() -> _Codec:
    db = load_database()
    by_pgn: dict[int, _Msg] = {}
    by_key: dict[str, tuple[_Msg, _Param]] = {}
    for m in db.messages:
        params = []
        for s in m.signals:
            key = SIGNAL_CHANNEL.get(s.name)
            if key is None:
                raise InputError(f"{DBC_PATH}:{m.name}.{s.name}: signal not mapped to a channel")
            unit = s.unit or ""
            if unit not in UNIT_CONVERSION:
                raise InputError(f"{DBC_PATH}:{m.name}.{s.name}: unit {unit!r} has no edge "
                                 f"conversion; expected one of {', '.join(UNIT_CONVERSION)}")
            edge_unit, divisor = UNIT_CONVERSION[unit]
            expected_spn = FILTER_DP_SPN if key == FILTER_DP else CHANNEL_SPN[key]
            if s.spn != expected_spn:
                raise InputError(f"{DBC_PATH}:{m.name}.{s.name}: SPN {s.spn}, expected "
                                 f"{expected_spn} for {key}")
            if s.length % 8 or s.minimum is None or s.maximum is None:
                raise InputError(f"{DBC_PATH}:{m.name}.{s.name}: expected a whole number of "
                                 "bytes and a data range")
            params.append(_Param(key=key, signal=s.name, spn=expected_spn, bits=s.length,
                                 scale=float(s.scale), offset=float(s.offset),
                                 minimum=float(s.minimum), maximum=float(s.maximum),
                                 divisor=divisor, edge_unit=edge_unit))
        pgn = pgn_of(m.frame_id)
        msg = _Msg(name=m.name, pgn=pgn, priority=(m.frame_id >> 26) & 0x7, message=m,
                   params=tuple(params))
        by_pgn[pgn] = msg
        for p in params:
            by_key[p.key] = (msg, p)
    missing = [k for k in (*CHANNEL_SPN, FILTER_DP) if k not in by_key]
    if missing:
        raise InputError(f"{DBC_PATH}: no signal for {', '.join(missing)}")
    return _Codec(by_pgn=by_pgn, by_key=by_key)


def _status(raw: int, bits: int) -> Status:
    """J1939-71 range of a raw value: the most significant byte decides."""
    top = raw >> (bits - 8)
    if top <= 0xFA:
        return "ok"
    if top == 0xFE:
        return "error"
    if top == 0xFF:
        return "na"
    return "reserved"


# --------------------------------------------------------------------------------------------
# frames -> rows


@dataclass(slots=True)
class _Held:
    t: float
    status: Status
    value: float          # edge units; NaN unless ok


class _RowBuilder:
    """Sample-and-hold state turning time-ordered frames into rows (bounded memory)."""

    def __init__(self, *, period_s: float, max_age_s: float | None,
                 source_address: int | None, mixed: Literal["warn", "refuse"] = "warn") -> None:
        self.codec = _codec()
        self.period = _check_period(period_s)
        # row times k * period rounded to the period's decimals: 0.1 s rows at 1800000900.1,
        # not 1800000900.1000001
        self.decimals = len(f"{self.period:.9f}".rstrip("0").partition(".")[2])
        self.max_age = 3.0 * self.period if max_age_s is None else _check_age(max_age_s)
        self.source_address = _check_sa(source_address, "source_address", allow_none=True)
        self.mixed = mixed
        self.held: dict[str, _Held] = {}
        self.k: int | None = None              # index of the pending row
        self.last_emitted: int | None = None
        self.locked: int | None = self.source_address   # the source address of every PGN
        self.warned: set[object] = set()
        self.n_frames = 0
        self.n_known = 0
        self.n_accepted = 0
        self.sources: set[int] = set()
        self.pgns: set[int] = set()            # PGNs accepted in the pending row
        self.recent: list[set[int]] = []       # ... in the last two rows emitted

    @property
    def pending(self) -> bool:
        return self.k is not None

    def push(self, t: float, arbitration_id: int, data: bytes) -> Row | None:
        self.n_frames += 1
        msg = self.codec.by_pgn.get(pgn_of(arbitration_id))
        if msg is None:
            return None
        self.n_known += 1
        sa = source_address_of(arbitration_id)
        self.sources.add(sa)
        if self.locked is None:
            self.locked = sa                   # the first source address of a known PGN
        if sa != self.locked:
            if self.source_address is None:
                self._second_source(sa, msg)
            return None
        q = t / self.period
        if not math.isfinite(q):
            raise InputError(f"time {t!r} s is not a finite number of periods of "
                             f"{self.period:g} s")
        k = math.ceil(q - 1e-9)
        out = None
        if self.k is not None and k > self.k:
            out = self._emit()
        floor = self.k if self.k is not None else (
            self.last_emitted + 1 if self.last_emitted is not None else None)
        if floor is not None and k < floor:
            k = floor                           # a late frame counts in the open row
        self.k = k
        self.n_accepted += 1
        self.pgns.add(msg.pgn)
        self._apply(t, msg, data)
        return out

    def _second_source(self, sa: int, msg: _Msg) -> None:
        """A known PGN from another source address than the one kept: refused (a log) or
        dropped with one warning per address (a stream, a bus)."""
        text = (f"source addresses 0x{self.locked:02X} and 0x{sa:02X} both send J1939 "
                f"parameters of the channel table (PGN {msg.pgn} {msg.name} from 0x{sa:02X}): "
                "two ECUs on one bus")
        if self.mixed == "refuse":
            raise InputError(f"{text}, whose signals would mix; give the source address "
                             "of the engine to decode (--source-address, or source_address=)")
        if sa not in self.warned:
            self.warned.add(sa)
            warnings.warn(f"{text}; keeping 0x{self.locked:02X}, the first seen, for "
                          "every PGN (choose with --source-address, or source_address=)",
                          J1939Warning, stacklevel=4)

    def _apply(self, t: float, msg: _Msg, data: bytes) -> None:
        decoded = msg.message.decode(data, decode_choices=False, scaling=False,
                                     allow_truncated=True, allow_excess=True)
        assert isinstance(decoded, dict)
        for p in msg.params:
            old = self.held.get(p.key)
            if old is not None and t < old.t:
                continue                        # an older value never replaces a newer one
            raw = decoded.get(p.signal)
            if not isinstance(raw, int):        # truncated frame: the parameter is absent
                self.held[p.key] = _Held(t, "na", math.nan)
                continue
            st = _status(raw, p.bits)
            self.held[p.key] = _Held(t, st, p.to_edge(raw) if st == "ok" else math.nan)

    def flush(self, *, end: bool = False) -> Row | None:
        """The pending row; at the ``end`` of a log, None when its period is partial (a PGN
        that came in each of the two rows before it has not come in it)."""
        if self.k is None:
            return None
        regular = set.intersection(*self.recent) if len(self.recent) == 2 else set()
        if end and not regular <= self.pgns:
            self.k, self.pgns = None, set()
            return None
        return self._emit()

    def _emit(self) -> Row:
        assert self.k is not None
        t_k = round(self.k * self.period, self.decimals)
        cells = [self._value(ch, t_k) for ch in CHANNEL_IDS]
        self.last_emitted = self.k
        self.k = None
        self.recent = [*self.recent[-1:], self.pgns]
        self.pgns = set()
        return Row(t_k, {ch: v for ch, (v, _) in zip(CHANNEL_IDS, cells)},
                   {ch: st for ch, (_, st) in zip(CHANNEL_IDS, cells)})

    def _fresh(self, key: str, t_k: float) -> _Held | None:
        h = self.held.get(key)
        if h is None or t_k - h.t > self.max_age + 1e-9:
            return None
        return h

    def _value(self, ch: str, t_k: float) -> tuple[float, RowStatus]:
        if ch == "fuel_filter_inlet_pressure":
            pip, dp = self._fresh("pump_inlet_pressure", t_k), self._fresh(FILTER_DP, t_k)
            if pip is None or dp is None:
                return math.nan, "missing"
            for st in ("na", "reserved", "error"):      # unobserved first, then an error
                if st in (pip.status, dp.status):
                    return math.nan, st                 # type: ignore[return-value]
            return pip.value + dp.value, "ok"
        h = self._fresh(ch, t_k)
        if h is None:
            return math.nan, "missing"
        return h.value, h.status


def _check_period(period_s: float) -> float:
    if not isinstance(period_s, (int, float)) or not math.isfinite(period_s) or period_s <= 0:
        raise InputError(f"period_s: {period_s!r} is not a positive number of seconds")
    return float(period_s)


def _check_age(max_age_s: float) -> float:
    if not isinstance(max_age_s, (int, float)) or not math.isfinite(max_age_s) or max_age_s < 0:
        raise InputError(f"max_age_s: {max_age_s!r} is not a number of seconds >= 0")
    return float(max_age_s)


def _check_sa(value: int | None, name: str, *, allow_none: bool) -> int | None:
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 0xFF:
        raise InputError(f"{name}: {value!r} is not a J1939 source address; expected an "
                         "integer 0..255 (0x00..0xFF)")
    return value


def _check_frame(i: int, frame: Any) -> Frame:
    try:
        t_in, id_in, data_in = frame
        t = float(t_in)
        arbitration_id = int(id_in)
        data = bytes(data_in)
    except (TypeError, ValueError) as exc:
        raise InputError(f"frames:frame {i}: {frame!r} is not a (time s, arbitration id, data "
                         "bytes) tuple") from exc
    if not math.isfinite(t):
        raise InputError(f"frames:frame {i}: time {t!r} is not a finite number of seconds")
    if not 0 <= arbitration_id <= 0x1FFFFFFF:
        raise InputError(f"frames:frame {i}: arbitration id {arbitration_id:#x} is not a "
                         "29-bit CAN identifier")
    return t, arbitration_id, data


def decode_frames(frames: Iterable[tuple[float, int, bytes]], *, period_s: float = 1.0,
                  max_age_s: float | None = None,
                  source_address: int | None = None) -> Iterator[Row]:
    """Turn a time-ordered stream of J1939 frames into rows at a fixed period.

    Parameters
    ----------
    frames
        ``(time s, 29-bit arbitration id, data)`` tuples, in time order; may be infinite.
    period_s
        Row period; row ``k`` stands at ``t_k = k * period_s`` and covers ``(t_k - period_s,
        t_k]``.
    max_age_s
        How long a value is held when no newer one arrives (default ``3 * period_s``); older
        values are NaN.
    source_address
        Accept only frames from this source address; ``None``: the first source address seen
        sending a known PGN, for every PGN.

    Yields
    ------
    Row
        ``(t_k, values, status)``: every channel of :data:`CHANNEL_IDS`, in edge units, NaN
        where unobserved, and its status (``"error"``: the J1939 error indicator). A row is
        yielded as soon as a frame beyond its period arrives (and the last one when the stream
        ends, unless its period is partial); a period without any accepted frame yields no row
        (a gap). A frame earlier than the open row (out of order) counts in the open row, and
        never replaces a newer value.

    Raises
    ------
    InputError
        On a bad argument or a frame that is not a ``(time, id, data)`` tuple.

    Warns
    -----
    J1939Warning
        Known PGNs from a second source address (dropped), once per address.
    """
    builder = _RowBuilder(period_s=period_s, max_age_s=max_age_s, source_address=source_address)
    for i, frame in enumerate(frames):
        t, arbitration_id, data = _check_frame(i, frame)
        row = builder.push(t, arbitration_id, data)
        if row is not None:
            yield row
    row = builder.flush(end=True)
    if row is not None:
        yield row


# --------------------------------------------------------------------------------------------
# logs


_CANDUMP_LINE = re.compile(
    r"^\(\s*-?\d+(?:\.\d*)?\)\s+\S+\s+[0-9A-Fa-f]{1,8}#(?:#[0-9A-Fa-f])?"
    r"(?:[0-9A-Fa-f]{2})*(?:[Rr]\d*)?(?:\s+[RrTt])?$")


class _Lines:
    """A text view of a binary file that counts lines (for error messages) and checks them."""

    def __init__(self, fh: IO[bytes], path: str, check: re.Pattern[str] | None,
                 expected: str) -> None:
        self._fh = fh
        self._path = path
        self._check = check
        self._expected = expected
        self.lineno = 0

    def __iter__(self) -> Iterator[str]:
        for raw in self._fh:
            self.lineno += 1
            try:
                line = raw.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise InputError(f"{where(self._path, self.lineno)}: not text (bytes that are "
                                 f"not UTF-8); expected {self._expected}") from exc
            if self._check is not None and line.strip() and not self._check.match(line.strip()):
                raise InputError(f"{where(self._path, self.lineno)}: {line.strip()[:80]!r} is "
                                 f"not a log line; expected {self._expected}")
            yield line

    def close(self) -> None:
        self._fh.close()

    @property
    def closed(self) -> bool:
        return self._fh.closed


def read_log(path: str | Path, *, source_address: int | None = None) -> Iterator[Frame]:
    """Read the extended CAN frames of a log file.

    Parameters
    ----------
    path
        A ``.log`` file of ``candump -l`` (lines like ``(1670000000.123456) can0
        18FEEF00#0102030405060708``), a Vector ``.asc`` or a Vector ``.blf`` file, read with
        python-can's ``CanutilsLogReader``, ``ASCReader`` or ``BLFReader``. Times are absolute,
        as logged: an ASC file's are counted from the date of its header (``Begin
        Triggerblock``, or ``date``; Vector writes it in the logging computer's local time, and
        it is read in this computer's), not from 0.
    source_address
        Only frames from this source address (``None``: all).

    Yields
    ------
    tuple of (float, int, bytes)
        ``(timestamp s, 29-bit arbitration id, data)``; error frames, remote frames and 11-bit
        frames are skipped (J1939 uses 29-bit identifiers only).

    Raises
    ------
    InputError
        Missing file, unknown suffix, a line that is not a log line (with its number), or a
        file python-can cannot read.
    """
    require("can", what="reading a CAN log")
    import can

    sa = _check_sa(source_address, "source_address", allow_none=True)
    p = Path(path)
    src = str(p)
    suffix = p.suffix.lower()
    if suffix not in LOG_FORMATS:
        known = ", ".join(f"{k} ({v})" for k, v in LOG_FORMATS.items())
        raise InputError(f"{src}: unknown log format {p.suffix or '(no suffix)'!r}; expected "
                         f"{known}")
    if not p.exists():
        raise InputError(f"{src}: no such file")
    if p.is_dir():
        raise InputError(f"{src}: is a directory, expected a {LOG_FORMATS[suffix]} log file")
    import struct

    lines: _Lines | None = None
    reader: can.io.generic.MessageReader
    try:
        fh = open(p, "rb")  # noqa: SIM115 - closed by the reader's stop(), or below
    except OSError as exc:
        raise InputError(f"{src}: cannot read: {exc.strerror or exc}") from exc
    try:
        if suffix == ".blf":
            reader = can.BLFReader(fh)
        elif suffix == ".log":
            lines = _Lines(fh, src, _CANDUMP_LINE,
                           "'(timestamp) interface ID#DATA' as written by candump -l")
            reader = can.CanutilsLogReader(lines)  # type: ignore[arg-type]
        else:
            lines = _Lines(fh, src, None, "a Vector ASC log")
            reader = can.ASCReader(lines, relative_timestamp=False)  # type: ignore[arg-type]
    except (can.io.blf.BLFParseError, struct.error, ValueError, OSError) as exc:
        fh.close()
        raise InputError(f"{src}: not a readable {LOG_FORMATS[suffix]} file: {exc}") from exc
    # a closed BLF log records its length in its header: a shorter file was cut
    size = p.stat().st_size
    if isinstance(reader, can.BLFReader) and reader.file_size and size < reader.file_size:
        reader.stop()
        raise InputError(f"{src}: truncated: {size:,} bytes, its header says "
                         f"{reader.file_size:,} (a log cut short; decode a whole copy)")
    try:
        yield from _messages(reader, src, lines, sa)
    finally:
        reader.stop()


def _messages(reader: Iterable[can.Message], src: str, lines: _Lines | None,
              sa: int | None) -> Iterator[Frame]:
    import struct
    import zlib

    import can

    it = iter(reader)
    while True:
        try:
            msg = next(it)
        except StopIteration:
            return
        except InputError:
            raise
        except (ValueError, IndexError, struct.error, zlib.error,
                can.io.blf.BLFParseError) as exc:
            place = where(src, lines.lineno) if lines is not None else src
            raise InputError(f"{place}: cannot parse the log: {exc}") from exc
        if msg.is_error_frame or msg.is_remote_frame or not msg.is_extended_id:
            continue
        if not math.isfinite(msg.timestamp):
            place = where(src, lines.lineno) if lines is not None else src
            raise InputError(f"{place}: timestamp {msg.timestamp} is not a finite number of "
                             "seconds")
        if sa is not None and source_address_of(msg.arbitration_id) != sa:
            continue
        yield float(msg.timestamp), int(msg.arbitration_id), bytes(msg.data)


def decode_log(path: str | Path, *, period_s: float = 1.0, max_age_s: float | None = None,
               source_address: int | None = None) -> dict[str, np.ndarray]:
    """Decode a CAN log into channel arrays.

    Parameters
    ----------
    path
        A ``.log`` (candump -l), ``.asc`` or ``.blf`` file (see :func:`read_log`).
    period_s, max_age_s, source_address
        As in :func:`decode_frames`.

    Returns
    -------
    dict of str to numpy.ndarray
        ``"time"`` (s, float64, shape (n,)) and one float64 array per channel of
        :data:`CHANNEL_IDS` in edge units, NaN where unobserved; then, for each channel that
        had the J1939 error indicator on a row, its :func:`status_column` (text, ``error`` on
        those rows, empty elsewhere), which the series reader turns back into the monitor's
        mask: ``write_series(path, decode_log(log))`` is what ``j1939 decode`` writes.

    Raises
    ------
    InputError
        As :func:`read_log`; when the log has no frame, or no frame of a known PGN (from the
        requested source address); when two source addresses send known PGNs and
        ``source_address`` is None (their signals would mix).
    """
    src = str(path)
    builder = _RowBuilder(period_s=period_s, max_age_s=max_age_s, source_address=source_address,
                          mixed="refuse")
    times: list[float] = []
    cols: dict[str, list[float]] = {ch: [] for ch in CHANNEL_IDS}
    errors: dict[str, list[int]] = {}

    def add(row: Row | None) -> None:
        if row is not None:
            for ch in CHANNEL_IDS:
                cols[ch].append(row.values[ch])
                if row.status[ch] == ERROR_STATUS:
                    errors.setdefault(ch, []).append(len(times))
            times.append(row.time)

    for t, arbitration_id, data in read_log(path):
        try:
            add(builder.push(t, arbitration_id, data))
        except InputError as exc:
            raise InputError(f"{src}: {exc}") from None
    add(builder.flush(end=True))
    if builder.n_frames == 0:
        raise InputError(f"{src}: empty log, no extended CAN frame; expected J1939 frames")
    if builder.n_known == 0:
        known = ", ".join(f"{m.pgn} {m.name}" for m in builder.codec.by_pgn.values())
        raise InputError(f"{src}: none of the {builder.n_frames} frames carries a known J1939 "
                         f"PGN; expected one of {known}")
    if builder.n_accepted == 0 and source_address is not None:
        seen = ", ".join(f"0x{s:02X}" for s in sorted(builder.sources))
        raise InputError(f"{src}: no frame of a known PGN from source address "
                         f"0x{source_address:02X}; the log has source address(es) {seen}")
    out = {"time": np.asarray(times, dtype=np.float64)}
    out.update({ch: np.asarray(v, dtype=np.float64) for ch, v in cols.items()})
    for ch in CHANNEL_IDS:
        if ch in errors:
            status = np.full(len(times), "", dtype=object)
            status[errors[ch]] = ERROR_STATUS
            out[status_column(ch)] = status
    return out


# --------------------------------------------------------------------------------------------
# rows -> frames


def encode_frames(rows: Iterable[tuple[float, Mapping[str, float]]], *,
                  source_address: int = 0x00, priority: int | None = 6) -> list[Frame]:
    """Encode rows of edge values as J1939 frames, with the same database as the decoder.

    Parameters
    ----------
    rows
        ``(time s, {channel: value})``. Each row yields one frame per PGN that carries at least
        one of its channels; the PGN's other parameters, and NaN values, are sent as "not
        available". ``fuel_filter_inlet_pressure`` is sent as SPN 95 = it minus
        ``pump_inlet_pressure`` of the same row (not available when either is missing).
    source_address
        Source address of every frame.
    priority
        J1939 priority 0..7 of every frame; ``None``: each PGN's default priority (J1939DA).

    Returns
    -------
    list of (float, int, bytes)
        ``(time, 29-bit arbitration id, 8 data bytes)``, in row order.

    Raises
    ------
    InputError
        An unknown channel, or a value outside the SPN's data range.
    """
    codec = _codec()
    sa = _check_sa(source_address, "source_address", allow_none=False)
    assert sa is not None
    if priority is not None and (isinstance(priority, bool) or not isinstance(priority, int)
                                 or not 0 <= priority <= 7):
        raise InputError(f"priority: {priority!r} is not a J1939 priority; expected 0..7 or None")
    frames: list[Frame] = []
    for i, (t, values) in enumerate(rows):
        unknown = [ch for ch in values if ch not in CHANNEL_UNITS]
        if unknown:
            raise InputError(f"rows:row {i}: unknown channel(s) {', '.join(unknown)}; expected "
                             f"{', '.join(CHANNEL_IDS)}")
        edge: dict[str, float] = {ch: float(v) for ch, v in values.items()
                                  if ch != "fuel_filter_inlet_pressure"}
        if "fuel_filter_inlet_pressure" in values:
            edge[FILTER_DP] = float(values["fuel_filter_inlet_pressure"]) - float(
                values.get("pump_inlet_pressure", math.nan))
        for msg in codec.by_pgn.values():
            if not any(p.key in edge for p in msg.params):
                continue
            raw: dict[str, int] = {}
            for p in msg.params:
                v = edge.get(p.key, math.nan)
                if not math.isfinite(v):
                    raw[p.signal] = (1 << p.bits) - 1          # not available
                    continue
                r = p.to_raw(v)
                lo, hi = p.to_raw(p.minimum / p.divisor), p.to_raw(p.maximum / p.divisor)
                if not lo <= r <= hi:
                    what = ("fuel_filter_inlet_pressure - pump_inlet_pressure (SPN 95)"
                            if p.key == FILTER_DP else p.key)
                    raise InputError(
                        f"rows:row {i}: {what} = {v:g} {p.edge_unit} is outside SPN {p.spn}'s "
                        f"range {p.minimum / p.divisor:g}..{p.maximum / p.divisor:g} "
                        f"{p.edge_unit}")
                raw[p.signal] = r
            data = msg.message.encode(raw, scaling=False, padding=True, strict=False)
            prio = msg.priority if priority is None else priority
            frames.append((float(t), (prio << 26) | (msg.pgn << 8) | sa, bytes(data)))
    return frames


# --------------------------------------------------------------------------------------------
# the live bus


def _parse_spec(channel_spec: str) -> tuple[str, str]:
    interface, sep, channel = channel_spec.partition(":") if isinstance(channel_spec, str) \
        else ("", "", "")
    if not sep or not interface.strip() or not channel.strip():
        raise InputError(f"channel_spec: {channel_spec!r} is not 'interface:channel'; expected "
                         "e.g. 'socketcan:can0' or 'virtual:vcan0'")
    return interface.strip(), channel.strip()


def _stopper(stop: StopSignal | None) -> Callable[[], bool]:
    if stop is None:
        return lambda: False
    if isinstance(stop, threading.Event):
        return stop.is_set
    if callable(stop):
        return lambda: bool(stop())
    raise InputError(f"stop: {stop!r} is neither a threading.Event nor a callable")


def iter_bus(channel_spec: str, *, period_s: float = 1.0, max_age_s: float | None = None,
             stop: StopSignal | None = None, source_address: int | None = None,
             bitrate: int | None = None, ready: threading.Event | None = None,
             idle_flush_s: float | None = None, poll_s: float = 0.05,
             idle_exit_s: float | None = None) -> Iterator[Row]:
    """Listen to a live CAN bus and yield the same rows as :func:`decode_frames`.

    The bus is opened with python-can, ``can.Bus(interface=..., channel=...,
    receive_own_messages=False)``; nothing is ever sent. Where the interface supports it the bus
    is put in listen-only mode (``bus.state = can.BusState.PASSIVE``); for socketcan, set
    listen-only on the link itself (``ip link set can0 type can listen-only on``).

    Parameters
    ----------
    channel_spec
        ``"interface:channel"``, e.g. ``"socketcan:can0"``, ``"virtual:vcan0"``,
        ``"pcan:PCAN_USBBUS1"``.
    period_s, max_age_s, source_address
        As in :func:`decode_frames`.
    stop
        A :class:`threading.Event` or a callable returning True to end the loop; the pending row
        is yielded, then the bus is shut down. ``None``: run until the consumer stops iterating.
    bitrate
        Passed to the interface when given (J1939: 250000 or 500000).
    ready
        Set once the bus is open and listening.
    idle_flush_s
        Yield the pending row after this many seconds without any frame (default: ``period_s``),
        so a quiet bus does not hold the last row back; a frame of an already yielded period
        then counts in the next row.
    poll_s
        Receive timeout between checks of ``stop``.
    idle_exit_s
        End the loop (as ``stop`` would) once no frame has arrived for this many seconds,
        counted from the last frame or, before any, from the opening of the bus. ``None``
        (default): a quiet bus never ends the loop.

    Yields
    ------
    Row
        ``(t_k, values, status)`` as :func:`decode_frames`; times are the bus timestamps.

    Warns
    -----
    J1939Warning
        Known PGNs from a second source address (dropped), once per address.

    Raises
    ------
    InputError
        A bad ``channel_spec``, an interface that cannot be opened, or a bus error; the message
        names the interface and channel.
    """
    require("can", what="listening to a CAN bus")
    import can

    interface, channel = _parse_spec(channel_spec)
    should_stop = _stopper(stop)
    builder = _RowBuilder(period_s=period_s, max_age_s=max_age_s, source_address=source_address)
    idle = builder.period if idle_flush_s is None else _check_age(idle_flush_s)
    poll = _check_age(poll_s)
    idle_exit = None if idle_exit_s is None else _check_age(idle_exit_s)
    kwargs: dict[str, object] = {"interface": interface, "channel": channel,
                                 "receive_own_messages": False}
    if bitrate is not None:
        kwargs["bitrate"] = bitrate
    try:
        bus = can.Bus(**kwargs)  # type: ignore[arg-type]
    except (can.CanError, OSError, ValueError, ImportError, NotImplementedError) as exc:
        raise InputError(f"{channel_spec}: cannot open CAN interface {interface!r} on channel "
                         f"{channel!r}: {exc}") from exc
    try:
        try:
            bus.state = can.BusState.PASSIVE            # listen-only, where supported
        except (NotImplementedError, can.CanError):
            pass
        if ready is not None:
            ready.set()
        last_frame: tuple[float, float] | None = None   # (bus time, monotonic) of the last frame
        opened = time.monotonic()
        while not should_stop():
            try:
                msg = bus.recv(timeout=poll)
            except can.CanError as exc:
                raise InputError(f"{channel_spec}: bus error on CAN interface {interface!r} "
                                 f"channel {channel!r}: {exc}") from exc
            if msg is None:
                if idle_exit is not None and (time.monotonic() - (
                        last_frame[1] if last_frame is not None else opened)) >= idle_exit:
                    break
                if builder.pending and last_frame is not None:
                    quiet = time.monotonic() - last_frame[1]
                    assert builder.k is not None
                    if quiet >= idle and last_frame[0] + quiet > builder.k * builder.period:
                        row = builder.flush()
                        if row is not None:
                            yield row
                continue
            if msg.is_error_frame or msg.is_remote_frame or not msg.is_extended_id:
                continue
            t = float(msg.timestamp)
            last_frame = (t, time.monotonic())
            row = builder.push(t, int(msg.arbitration_id), bytes(msg.data))
            if row is not None:
                yield row
        row = builder.flush()
        if row is not None:
            yield row
    finally:
        bus.shutdown()
