"""The healthy data an engine is identified on, and what their shape lets them tell.

Healthy data reach shore in three shapes, and each tells a different amount:

* **samples** (``samples``): repeated samples at steady points, 1 Hz or so (a bench protocol's
  holds, a data logger): the sensor noise varies from one second to the next while the model's
  error at a point does not, so the two are told apart;
* **a logbook** (``logbook``): one settled reading per operating point, hours apart (noon
  reports, a watch-keeper's log): with one sample per point the noise and the model's error
  cannot be told apart; their total is what the data show;
* **means** (``means``): a historian's 1-min or 10-min averages of 1 Hz samples: the noise is
  averaged down by the square root of the samples in each mean, the model's error is not.

:func:`detect_shape` recognises the shape from the rows: without a time column, or with steps
of more than ``SAMPLE_PERIOD_MAX_S`` seconds between rows each at a new operating point, a
logbook; steps that long with consecutive rows at one point, means over the step; steps of a
few seconds, samples. ``identify --shape`` and ``--averaging`` say it when the data cannot.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..channels import CHARGE_AIR, PAPER_SENSORS, RACK_FRACTION
from ..errors import ModelError
from ..filters import transient_rows
from .modelfile import OperatingRange
from .uncertainty import SHAPES

MIN_ROWS = 50
MIN_POINTS = 5
SAMPLE_PERIOD_MAX_S = 10.0
"""Rows further apart than this are not samples of one steady stretch."""
STEADY_SPEED = 10.0          # rpm: consecutive rows this close (and the rack) are one point
STEADY_RACK = 1.0            # % of travel


@dataclass(frozen=True, slots=True)
class DataShape:
    """The shape of healthy data (:data:`~fdi_expert.model.uncertainty.SHAPES`): ``period_s``
    the median step between rows, ``averaging_s`` what each row is a mean of (0: a sample),
    ``how`` how it was decided (recognised from the rows, or given)."""

    kind: str
    period_s: float
    averaging_s: float
    steady_share: float
    how: str

    def describe(self) -> str:
        what = {"samples": "repeated samples at steady points (noise and model error told "
                           "apart)",
                "logbook": "single settled samples, each at its own operating point (a "
                           "logbook: the noise and the model's error cannot be told apart)",
                "means": f"means over {self.averaging_s:g} s (a historian: the noise is "
                         "averaged down, the model's error is not)"}[self.kind]
        step = f", a row every {self.period_s:g} s" if np.isfinite(self.period_s) else ""
        return f"{what}{step}; {self.how}"


TRANSIENT_HOLD_OFF_S = 5.0
"""How long after a fast change of speed or rack identification leaves 1 Hz rows out."""


def detect_shape(t: np.ndarray | None, speed: np.ndarray, rack: np.ndarray, *,
                 shape: str | None = None, averaging_s: float | None = None) -> DataShape:
    """The shape of the rows (see the module docstring); ``shape`` and ``averaging_s`` as
    given by the user win (checked against the rows' steps).

    >>> import numpy as np
    >>> t = np.arange(0.0, 6000.0, 600.0)
    >>> detect_shape(t, np.linspace(900, 1800, 10), np.linspace(40, 90, 10)).kind
    'logbook'
    >>> detect_shape(np.arange(600.0), np.full(600, 1500.0), np.full(600, 70.0)).kind
    'samples'
    """
    if t is None or len(t) < 2:
        period = float("nan")
        share = 0.0
    else:
        period = float(np.median(np.diff(t)))
        same = (np.abs(np.diff(speed)) <= STEADY_SPEED) & (np.abs(np.diff(rack)) <= STEADY_RACK)
        share = float(np.mean(same))
    if shape is not None:
        if shape not in SHAPES:
            raise ModelError(f"--shape: expected one of {', '.join(SHAPES)}, got {shape!r}")
        avg = float(averaging_s) if averaging_s is not None else (
            period if shape == "means" and np.isfinite(period) else 0.0)
        return DataShape(shape, period, avg if shape == "means" else 0.0, share, "as given")
    if averaging_s is not None and averaging_s > 0:
        return DataShape("means", period, float(averaging_s), share,
                         f"each row a mean over {averaging_s:g} s, as given")
    if not np.isfinite(period):
        return DataShape("logbook", period, 0.0, share, "no time column: rows taken as "
                         "independent samples (say --shape means --averaging S if each is a "
                         "historian's mean over S seconds)")
    if period <= SAMPLE_PERIOD_MAX_S:
        return DataShape("samples", period, 0.0, share, f"recognised: a row every "
                         f"{period:g} s")
    if share >= 0.5:
        return DataShape("means", period, period, share,
                         f"recognised: a row every {period:g} s, {100 * share:.0f} % of "
                         "consecutive rows at one point (a historian's means over the step; "
                         "say --averaging if they are not)")
    return DataShape("logbook", period, 0.0, share,
                     f"recognised: a row every {period:g} s, each at another point "
                     f"({100 * (1 - share):.0f} % of consecutive rows)")


@dataclass(frozen=True, slots=True)
class HealthyData:
    """The complete rows with the engine running (edge units, time order), ``t`` their times
    (None: independent samples), ``lag_t`` the times the thermocouple lag runs on (None where
    each row has settled: a logbook, means over minutes), ``usable`` the rows outside fast
    transients."""

    d: dict[str, np.ndarray]
    t: np.ndarray | None
    lag_t: np.ndarray | None
    usable: np.ndarray
    with_ca: bool
    shape: DataShape
    warnings: tuple[str, ...]

    @property
    def n(self) -> int:
        return int(self.usable.size)

    @property
    def features(self) -> dict[str, np.ndarray]:
        """The operating point of each row: speed, rack (and the charge air when logged)."""
        return {"engine_speed": self.d["engine_speed"], "rack_position": self.d["rack_position"],
                **({ch: self.d[ch] for ch in CHARGE_AIR} if self.with_ca else {})}


def healthy_data(data: Mapping[str, np.ndarray], *, idle_speed: float, source: str,
                 shape: str | None = None, averaging_s: float | None = None,
                 coverage: bool = True, unit_doubt: bool = False) -> HealthyData:
    """The rows identification can use, their shape, and warnings; or a ModelError saying why
    the data cannot identify a model (``coverage``: see :func:`check_identifiable`).
    ``unit_doubt``: the exhaust temperatures read hotter than an exhaust runs (kelvin or °F?),
    so temperature readings outside the plausible range are put down to that, not to a
    sensor."""
    ok, warnings, with_ca = check_identifiable(data, source, idle_speed, coverage=coverage,
                                               unit_doubt=unit_doubt)
    chans = PAPER_SENSORS + (CHARGE_AIR if with_ca else ())
    d = {ch: np.asarray(data[ch], dtype=float)[ok] for ch in chans}
    n = len(d["engine_speed"])
    t = np.asarray(data["time"], dtype=float)[ok] if "time" in data else None
    if t is not None and not (n > 2 and np.all(np.diff(t) > 0)):
        warnings.append(f"{source}: time does not increase; the rows are fitted as independent "
                        "samples (no thermocouple lag)")
        t = None
    sh = detect_shape(t, d["engine_speed"], d["rack_position"], shape=shape,
                      averaging_s=averaging_s)
    if sh.kind == "samples" and t is not None:
        fast_rows = transient_rows(t, d["engine_speed"], d["rack_position"], speed_rate=3.0,
                                   rack_rate=0.3, hold_off_s=TRANSIENT_HOLD_OFF_S)
    elif sh.kind == "means":
        # a mean over a change of operating point holds the change and the probes' settling,
        # and so does the next one: both left out
        moved = np.r_[False, (np.abs(np.diff(d["engine_speed"])) > STEADY_SPEED)
                      | (np.abs(np.diff(d["rack_position"])) > STEADY_RACK)]
        fast_rows = moved | np.r_[False, moved[:-1]]
    else:                    # settled samples: no transient within a row to leave out
        fast_rows = np.zeros(n, dtype=bool)
    usable = ~fast_rows
    if fast_rows.any():
        why = ("means over a change of operating point and the one after it (each holds part "
               "of the change and the probes' settling)" if sh.kind == "means" else
               f"in fast transients: speed or rack changing, and {TRANSIENT_HOLD_OFF_S:g} s "
               "after (the probes lag there)")
        warnings.append(f"{int(fast_rows.sum())} of {n} complete rows left out, {why}")
    if usable.sum() < MIN_ROWS:
        # the rows' shape decides what is left out: say what was taken, and how to say
        # otherwise when it was recognised (settled logbook rows read as means lose the rows
        # at every change of point)
        other = "" if sh.how.endswith("as given") else (
            "; if each row is a settled sample at its own point, say --shape logbook"
            if sh.kind == "means" else
            "; if the rows are a historian's means, say --shape means --averaging S"
            if sh.kind == "samples" else "")
        left = ("rows outside fast transients" if sh.kind == "samples" else
                "rows away from a change of operating point" if sh.kind == "means" else "rows")
        raise ModelError(f"{source}: only {int(usable.sum())} {left} (the rows taken as "
                         f"{sh.describe()}); identification needs at least {MIN_ROWS}{other}")
    # rows minutes apart (a logbook, means): the lag has settled within each
    lag_t = t if sh.kind == "samples" else None
    return HealthyData(d, t, lag_t, usable, with_ca, sh, tuple(warnings))


def check_identifiable(data: Mapping[str, np.ndarray], source: str, idle_speed: float, *,
                       coverage: bool = True, unit_doubt: bool = False
                       ) -> tuple[np.ndarray, list[str], bool]:
    """Rows usable for identification, warnings, and whether the charge air is used; or a
    ModelError saying why the data cannot identify the model (``coverage``: the rows must
    span several operating points, as fitting the constants needs; ``unit_doubt``: as
    :func:`healthy_data`)."""
    missing = [ch for ch in PAPER_SENSORS if ch not in data]
    if missing:
        raise ModelError(f"{source}: missing column(s) {', '.join(missing)}; identification needs "
                         f"every channel ({', '.join(PAPER_SENSORS)})")
    for ch in PAPER_SENSORS:
        if not np.any(np.isfinite(data[ch])):
            raise ModelError(f"{source}: column {ch}: no numeric value in any row; "
                             "identification needs measured values")
    warnings = []
    # a charge-air column without a number in it is not logged
    read = [ch for ch in CHARGE_AIR if ch in data and np.any(np.isfinite(data[ch]))]
    blank = [ch for ch in CHARGE_AIR if ch in data and ch not in read]
    with_ca = len(read) == len(CHARGE_AIR)
    if (read or blank) and not with_ca:
        warnings.append(
            (f"only {read[0]} of charge_air_pressure and charge_air_temp is logged"
             if read else "charge_air_pressure and charge_air_temp are not logged")
            + (f" ({', '.join(blank)}: a column without a number)" if blank else "")
            + ": the model is identified without them")
    need = PAPER_SENSORS + (CHARGE_AIR if with_ca else ())
    ok = np.ones(len(data["engine_speed"]), dtype=bool)
    for ch in need:
        ok &= np.isfinite(data[ch])
    if with_ca and ok.sum() < 0.5 * np.all([np.isfinite(data[c]) for c in PAPER_SENSORS],
                                           axis=0).sum():
        warnings.append("the charge-air channels are missing on most rows: the model is "
                        "identified without them")
        with_ca = False
        ok = np.all([np.isfinite(data[c]) for c in PAPER_SENSORS], axis=0)
    if not ok.all():
        need = PAPER_SENSORS + (CHARGE_AIR if with_ca else ())   # the channels used now
        empty = {ch: int(np.sum(~ok & ~np.isfinite(data[ch]))) for ch in need}
        worst = sorted((k for k, v in empty.items() if v), key=lambda k: -empty[k])
        warnings.append(f"{int(np.sum(~ok))} of {ok.size} rows left out for an empty reading "
                        "(a row needs every channel): "
                        + ", ".join(f"{k} {empty[k]}" for k in worst[:4])
                        + (f" and {len(worst) - 4} more channel(s)" if len(worst) > 4 else ""))
    ok &= _valid_rows(data, PAPER_SENSORS + (CHARGE_AIR if with_ca else ()), source,
                      idle_speed, warnings, unit_doubt=unit_doubt)
    running = data["engine_speed"] >= 0.9 * idle_speed
    if np.any(ok & ~running):
        warnings.append(f"{int(np.sum(ok & ~running))} rows below idle speed ignored")
    ok &= running
    n = int(ok.sum())
    if n < MIN_ROWS:
        raise ModelError(f"{source}: only {n} complete rows with the engine running; "
                         f"identification needs at least {MIN_ROWS}")
    cells = operating_cells(data["engine_speed"][ok], data["rack_position"][ok])
    n_points = int(cells.max()) + 1 if cells.size else 0
    spd = np.ptp(data["engine_speed"][ok])
    rk = np.ptp(data["rack_position"][ok])
    if coverage and (n_points < MIN_POINTS or spd < 100.0 or rk < 5.0):
        top = float(np.max(data["rack_position"][ok])) if n else 0.0
        frac = (f" (rack_position reads at most {top:g}: {RACK_FRACTION})"
                if 0.0 < top <= 1.0 else "")
        raise ModelError(f"{source}: the data cover {n_points} operating point(s) "
                         f"(speed range {spd:.0f} rpm, rack range {rk:.1f} %){frac}; "
                         f"identification needs at least {MIN_POINTS} points spanning >= 100 rpm "
                         "and >= 5 % rack")
    one_line = _one_load_line(data["engine_speed"][ok], data["rack_position"][ok])
    if one_line is not None:
        warnings.append(
            f"the rack follows the speed on one load line at every operating point (within "
            f"{one_line:.1f} % rack, as on the propeller law): the fuel map and the combustion "
            "cannot be told apart, and the knowledge-base build may refuse the model; hold some "
            "points at another load for the same speed")
    return ok, warnings, with_ca


INVALID_SHARE = 0.5      # a channel invalid on this share of its readings is refused
DEAD_BELOW_C = 60.0
"""A thermocouple below this on a running engine reads ambient (open or shorted); lower than
the monitor's 120 °C, since a light-load point of a bench run reads 80-120 °C at the turbine
inlets (the shipped model at 700 rpm), and identification must keep those rows."""


def _valid_rows(data: Mapping[str, np.ndarray], chans: tuple[str, ...], source: str,
                idle_speed: float, warnings: list[str], *, unit_doubt: bool = False
                ) -> np.ndarray:
    """The rows whose readings pass the sensor validation the monitor applies to a row
    (:mod:`fdi_expert.validation`: the plausible range, a dead thermocouple on a running
    engine); each channel's invalid readings counted in a warning, the rows left out. A channel
    invalid on most of its readings is refused: another unit (W for kW), or a dead sensor,
    which a fit would take in. With ``unit_doubt``, a temperature's readings above its range
    are put down to the temperatures' unit (:func:`healthy_data`)."""
    from ..channels import CHANNELS, TEMPERATURES
    from ..validation import REASONS, TEXT, ValidationSettings, reason_matrix

    running = np.asarray(data["engine_speed"], dtype=float) >= 0.9 * idle_speed
    names, V, code = reason_matrix({ch: np.asarray(data[ch], dtype=float) for ch in chans},
                                   running=running,
                                   settings=ValidationSettings(dead_below_C=DEAD_BELOW_C))
    for j, ch in enumerate(names):
        bad = code[:, j] > 0
        if not bad.any():
            continue
        why = REASONS[int(np.bincount(code[bad, j]).argmax())]
        lo, hi = CHANNELS[ch].valid_range
        unit = CHANNELS[ch].unit
        seen = int(np.isfinite(V[:, j]).sum())
        if bad.sum() >= INVALID_SHARE * max(seen, 1):
            if why == "channel_unit":
                raise ModelError(_unit_refusal(source, ch, V, j, names))
            raise ModelError(
                f"{source}: column {ch}: {100 * bad.sum() / seen:.0f} % of its readings "
                f"{TEXT[why]} (median {np.nanmedian(V[:, j]):g} {unit}"
                + (f"; plausible {lo:g} to {hi:g} {unit}" if why == "range" else "")
                + "): another unit, or a dead sensor? identification needs it valid")
        why_not = ("(likely the temperatures' unit, as warned above, not a sensor)"
                   if unit_doubt and ch in TEMPERATURES and why == "range"
                   else "(a sensor problem, not the engine)")
        warnings.append(f"{ch}: {int(bad.sum())} reading(s) {TEXT[why]}, their rows left out "
                        + why_not)
    if not names:
        return np.ones(len(data["engine_speed"]), dtype=bool)
    return np.asarray(~(code > 0).any(axis=1))


def _unit_refusal(source: str, ch: str, V: np.ndarray, j: int, names: tuple[str, ...]) -> str:
    """The refusal of a temperature that reads like the others in kelvin or °F (validation's
    ``channel_unit`` on most of its rows): the unit, and its median offset from the others'
    median (no cylinder runs 273 K hotter than its neighbours, and a fit would take it in)."""
    from ..arrays import row_nanmedian
    from ..channels import TEMPERATURES
    others = [k for k, n in enumerate(names) if n in TEMPERATURES and k != j]
    ok = np.isfinite(V[:, j]) & (np.isfinite(V[:, others]).sum(axis=1) >= 1)
    ref = row_nanmedian(V[ok][:, others])
    d = float(np.median(V[ok, j] - ref))
    f = float(np.median(V[ok, j] - (1.8 * ref + 32.0)))
    # at about 300 °C, 1.8 T + 32 is T + 273 too: the closer of the two names it
    what = "kelvin" if abs(d - 273.15) <= abs(f) else "°F"
    return (f"{source}: likely units mistake ({what}): {ch} reads {d:+.0f} K from the other "
            "temperatures (median over the rows); identify takes °C (convert it first)")


CELL_SPEED = 25.0        # rpm  } an operating point: the rows in one cell of
CELL_RACK = 2.0          # % rack } CELL_SPEED by CELL_RACK


def operating_cells(speed: np.ndarray, rack: np.ndarray) -> np.ndarray:
    """Each row's operating point: the label (0 to k - 1, in the order of the cells) of its
    cell of :data:`CELL_SPEED` by :data:`CELL_RACK` (finite values)."""
    keys = np.round(speed / CELL_SPEED) * 1000 + np.round(rack / CELL_RACK)
    return np.unique(keys, return_inverse=True)[1].reshape(-1)


ONE_LINE_RACK = 2.0     # % rack: points closer than this to one curve rack(speed) are one line


def _one_load_line(speed: np.ndarray, rack: np.ndarray) -> float | None:
    """The largest distance (% rack) of an operating point from one quadratic rack(speed)
    through them all, when every point is within :data:`ONE_LINE_RACK` of it; else None."""
    inv = operating_cells(speed, rack)
    n = int(inv.max()) + 1
    if n < 4:
        return None
    s = np.bincount(inv, speed) / np.bincount(inv)
    x = np.bincount(inv, rack) / np.bincount(inv)
    coef = np.polyfit(s, x, 2)
    dev = float(np.max(np.abs(x - np.polyval(coef, s))))
    return dev if dev < ONE_LINE_RACK else None


def operating_range(speed: np.ndarray, rack: np.ndarray, idle_speed: float, n_bins: int = 8,
                    charge_air: Mapping[str, np.ndarray] | None = None) -> OperatingRange:
    """The range of the data, with its rack envelope over speed bins (edge units).

    Each bin's rack band is that of the rows in it and in its two neighbours: between points
    seen at neighbouring speeds the model interpolates, and the envelope says so.
    """
    edges = np.linspace(speed.min(), speed.max(), n_bins + 1)
    width = edges[1] - edges[0]
    centres, lo, hi = [], [], []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (speed >= a - width) & (speed <= b + width)
        if sel.sum() >= 3:
            centres.append(float(0.5 * (a + b)))
            lo.append(float(rack[sel].min()))
            hi.append(float(rack[sel].max()))
    if len(centres) >= 2:
        centres[0], centres[-1] = float(speed.min()), float(speed.max())
    else:
        centres, lo, hi = [], [], []
    ca = {ch: (float(np.min(v)), float(np.max(v))) for ch, v in (charge_air or {}).items()}
    return OperatingRange(engine_speed=(float(speed.min()), float(speed.max())),
                          rack_position=(float(rack.min()), float(rack.max())),
                          idle_speed=idle_speed, envelope_speed=tuple(centres),
                          envelope_rack_min=tuple(lo), envelope_rack_max=tuple(hi),
                          charge_air=ca)
