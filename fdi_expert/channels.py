"""The channel table of interfaces.md §1: one table, used everywhere.

Channel ids are the keys of snapshots, the column names of CSV files and the names used in the
knowledge base. Units at the edge are fixed (rpm, %, kW, bar gauge, °C); the model works in SI
(rad/s, fraction of travel, W, Pa, K) and converts with :func:`to_si` and :func:`from_si`.

>>> CHANNELS["engine_power"].unit
'kW'
>>> ESTIMATED[:2]
('engine_power', 'fuel_filter_inlet_pressure')
>>> round(to_si("engine_speed", 1800.0), 3)
188.496
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Literal

Role = Literal["input", "charge_air", "estimated", "derived"]


@dataclass(frozen=True, slots=True)
class Channel:
    """One sensor channel.

    ``valid_range`` is the physically plausible range at the edge unit: a value outside it is a
    sensor problem (the channel is invalid), never an engine fault.
    """

    id: str
    paper: str
    sensor: str
    unit: str
    spn: int | None
    role: Role
    valid_range: tuple[float, float]
    group: str


def _cyl(k: int) -> Channel:
    return Channel(f"exhaust_temp_cyl{k}", f"T_ech{k}", f"cylinder {k} outlet exhaust temperature",
                   "°C", 1136 + k, "estimated", (-40.0, 900.0), "exhaust")


_TABLE: tuple[Channel, ...] = (
    Channel("engine_speed", "omega", "engine speed", "rpm", 190, "input", (0.0, 2500.0), "input"),
    Channel("rack_position", "x_rack", "injection pump rack position", "%", 1210, "input",
            (0.0, 105.0), "input"),
    Channel("engine_power", "Po_eng", "engine power", "kW", 1242, "estimated", (-50.0, 600.0),
            "power"),
    Channel("fuel_filter_inlet_pressure", "P_efc", "fuel filter inlet pressure", "bar", None,
            "estimated", (-1.0, 15.0), "pressure"),
    Channel("pump_inlet_pressure", "P_epi", "injection pump inlet pressure", "bar", 94,
            "estimated", (-1.0, 15.0), "pressure"),
    *(_cyl(k) for k in range(1, 7)),
    Channel("turbine_inlet_temp_flywheel", "T_flw", "turbine inlet, flywheel side (cylinders 1-3)",
            "°C", 1180, "estimated", (-40.0, 900.0), "turbine"),
    Channel("turbine_inlet_temp_gear", "T_dis", "turbine inlet, gear side (cylinders 4-6)", "°C",
            1181, "estimated", (-40.0, 900.0), "turbine"),
    Channel("fuel_filter_dp", "P_dfc", "fuel filter differential pressure (derived)", "bar", None,
            "derived", (-2.0, 15.0), "pressure"),
    Channel("charge_air_pressure", "p_a", "admission (intake) manifold pressure", "bar", 102,
            "charge_air", (-0.5, 4.5), "charge_air"),
    Channel("charge_air_temp", "T_a", "admission (intake) manifold temperature", "°C", 105,
            "charge_air", (-40.0, 120.0), "charge_air"),
)

CHANNELS: dict[str, Channel] = {c.id: c for c in _TABLE}
"""Every channel by id, in table order."""

CHANNEL_INDEX: dict[str, int] = {c.id: j for j, c in enumerate(_TABLE)}
"""The column of each channel in per-channel arrays (reason codes), in table order."""

INPUTS: tuple[str, ...] = ("engine_speed", "rack_position")
"""The model's inputs, always needed."""

CHARGE_AIR: tuple[str, ...] = ("charge_air_pressure", "charge_air_temp")
"""Optional inputs: when logged they replace the constants p_a and T_a of eq. (6), (9), (10)."""

ESTIMATED: tuple[str, ...] = tuple(c.id for c in _TABLE if c.role == "estimated")
"""Channels the model estimates from the inputs, each yielding a residual (measured − estimated)."""

MEASURED: tuple[str, ...] = INPUTS + ESTIMATED + CHARGE_AIR
"""Every channel a sensor provides (the CSV and snapshot columns)."""

PAPER_SENSORS: tuple[str, ...] = INPUTS + ESTIMATED
"""The paper's standard sensors S1-S8 (the bench had no charge-air channels)."""

DERIVED: tuple[str, ...] = ("fuel_filter_dp",)
"""Channels computed from others: fuel_filter_dp = fuel_filter_inlet_pressure − pump_inlet_pressure."""

RESIDUAL_CHANNELS: tuple[str, ...] = ESTIMATED + DERIVED
"""Every channel with a residual, in a fixed order (signatures use it)."""

EXHAUST: tuple[str, ...] = tuple(f"exhaust_temp_cyl{k}" for k in range(1, 7))
TURBINES: tuple[str, ...] = ("turbine_inlet_temp_flywheel", "turbine_inlet_temp_gear")
TEMPERATURES: tuple[str, ...] = EXHAUST + TURBINES

BANKS: dict[str, tuple[int, ...]] = {
    "turbine_inlet_temp_flywheel": (1, 2, 3),
    "turbine_inlet_temp_gear": (4, 5, 6),
}
"""Cylinders (1-based) feeding each turbine inlet (paper, Fig. 1): the one place the bank
layout is written; the model (eq. 10 per bank) and sensor validation (the cross-check of a
turbine inlet against its bank) both read it."""

P_AMBIENT_BAR = 1.01325
"""Absolute pressure (bar) added to a gauge charge-air pressure to give p_a of eq. (6)."""

N_CYL = 6

_RPM_TO_RAD_S = 2.0 * math.pi / 60.0
_CELSIUS_ZERO = 273.15


def _factor(unit: str) -> tuple[float, float]:
    """(scale, offset) so that si = edge * scale + offset."""
    return {
        "rpm": (_RPM_TO_RAD_S, 0.0),
        "%": (0.01, 0.0),
        "kW": (1e3, 0.0),
        "bar": (1e5, 0.0),
        "°C": (1.0, _CELSIUS_ZERO),
    }[unit]


def to_si(channel: str, value):
    """Convert a value (scalar or array) from the channel's edge unit to SI."""
    scale, offset = _factor(CHANNELS[channel].unit)
    return value * scale + offset


def from_si(channel: str, value):
    """Convert a value (scalar or array) from SI to the channel's edge unit."""
    scale, offset = _factor(CHANNELS[channel].unit)
    return (value - offset) / scale


def looks_like(name: str) -> str | None:
    """The channel id a column or key name means once its case, a unit in brackets and spaces
    are set aside ('Engine Speed [rpm]' -> engine_speed); None when none.

    >>> looks_like("Exhaust Temp Cyl1 (°C)"), looks_like("engine_speed"), looks_like("rpm")
    ('exhaust_temp_cyl1', None, None)
    """
    base = re.sub(r"\s*[\[(].*?[\])]\s*$", "", name).strip().lower()
    base = re.sub(r"[\s\-]+", "_", base)
    return base if base in CHANNELS and base != name else None


def looks_like_hint(name: str) -> str:
    """" ('x [°C]' looks like x: name it as the channel table does, in its unit)" for a name
    that :func:`looks_like` a channel id once its unit is set aside; else ""."""
    like = looks_like(name)
    return (f" ({name!r} looks like {like}: name it as the channel table does, in its unit)"
            if like else "")


RACK_FRACTION = "a fraction of travel? it is in % of travel, 0-100"
"""What a rack that reads at most 1 is likely logged as (the hint's words, wherever given)."""


def channel_names(ids: tuple[str, ...]) -> str:
    """Channels named in a message: consecutive cylinders' exhaust temperatures as a range.

    >>> channel_names(("exhaust_temp_cyl1", "exhaust_temp_cyl2", "exhaust_temp_cyl3", "x"))
    'exhaust_temp_cyl1..3, x'
    >>> channel_names(("exhaust_temp_cyl1", "exhaust_temp_cyl3"))
    'exhaust_temp_cyl1, exhaust_temp_cyl3'
    """
    cyl = sorted(int(i.removeprefix("exhaust_temp_cyl")) for i in ids
                 if i.startswith("exhaust_temp_cyl") and i[16:].isdigit())
    if len(cyl) > 2 and cyl == list(range(cyl[0], cyl[-1] + 1)):
        rest = [i for i in ids if not (i.startswith("exhaust_temp_cyl") and i[16:].isdigit())]
        return ", ".join([f"exhaust_temp_cyl{cyl[0]}..{cyl[-1]}", *rest])
    return ", ".join(ids)


def describe_known(ids: tuple[str, ...] = MEASURED) -> str:
    """A short list of known channel ids for error messages.

    >>> describe_known(("engine_speed", "exhaust_temp_cyl1", "exhaust_temp_cyl2"))
    'engine_speed, exhaust_temp_cyl1..2'
    """
    out: list[str] = []
    cyl = [i for i in ids if i.startswith("exhaust_temp_cyl")]
    for i in ids:
        if i in cyl:
            if i == cyl[0]:
                out.append(f"exhaust_temp_cyl{cyl[0][-1]}..{cyl[-1][-1]}" if len(cyl) > 1 else i)
            continue
        out.append(i)
    return ", ".join(out)
