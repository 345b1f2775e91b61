"""How soon: a fault's severity trended over running hours and projected to its limit.

Input: a monitor's results (``monitor --out RESULTS.csv``), whose ``severity`` columns size the
leading fault on the first row of each minute that is a fault row
(:func:`fdi_expert.monitor.stages.severity`),
and the knowledge base's limits (``faults[].limit``, ``fdi-expert kb limits``).

* **Running hours** are the time with the engine running: a row's step from the row before
  counts when the row is not "engine stopped or below idle" (nor without valid speed) and the
  step is not a gap (more than :data:`GAP_FACTOR` times the median step). Gaps and stops cost
  nothing, so a history logged only while running, or with its stops, gives the same hours.
* **A repair resets the trend**: a fault's points are taken since the last stretch without
  it (no fault leading; its ``normal`` rows' running hours) of :data:`QUIET_RUNNING_H`, or of
  :data:`RESET_RUNNING_H` after which its sizes are lower than its sizes before would give
  (:func:`_dropped`: the filter changed, the injector overhauled, and the new one starts
  small). Another fault leading for a while does not reset it (two faults at once), but
  the monitor sizes only the leading fault, so the first one is not sized meanwhile.
* **One trend per variant**: the results' ``severity_variant`` says which variant the monitor
  sized (cylinder and direction of F1, F2's property); each has its own trend and limit
  (cylinder 2's injector is not cylinder 5's).
* **Faults the sensors cannot tell apart share one trend**: the members of an ambiguity group
  (the results' ``group`` column) whose faults vary the same parameters (F4 lift pump, F5
  injection pump and F6 leak all lose fuel delivery, eq. 22) are sized by the same number,
  whichever of them leads; each is trended on the rows of any of them and projected to its own
  limit (``shares_trend_with``), so a lift pump losing delivery is not hidden behind the leak
  the monitor happens to name first.
* **The trend**: the severities are gathered in bins of :data:`BIN_RUNNING_H` running hours
  (their medians: the severity of one minute carries the noise of one row and the model's
  error at its operating point, which the bins average over the operating points of an hour);
  the Theil-Sen line through the bins (``scipy.stats.theilslopes``: robust to the odd bin at a
  point the model fits badly) gives the rate per running hour with its ``level`` interval,
  widened by the bins' lag-1 autocorrelation (the model's error at a hold's operating point
  and the temperatures' wander last longer than a bin: sqrt((1 + rho) / (1 - rho))). A
  fault trends (``rising``) when the interval's lower end is above zero and it has at least
  :data:`MIN_BINS` bins; otherwise ``trend: none`` and no limit is predicted. A rising trend
  whose last size is further back than its own span and than :data:`STALE_MIN_RUNNING_H`
  running hours is ``stale``: no limit is projected from it (its line says nothing of now:
  the fault was repaired without a healthy stretch, or another explanation took over).
* **The limit**: the knowledge base's indicator limit turned into a severity by the model
  (:func:`fdi_expert.indicators.severity_at_limit`); the running hours left are (severity at
  the limit - severity now on the line) / rate, their interval a moving-block bootstrap of the
  bins (:func:`_interval`) combined with the severity's own interval (the model's measured
  uncertainty, a scale every bin shares: :func:`_with_scale`). The date is the last row's time
  plus those hours at the history's own share of running time.
* **Measured indicators**: the clog's limit is mapped by the filter dp the results measure
  (:func:`_measured_scale`); the lift pump's trend is that of the supply pressure's fall the
  results measure (``supply_drop_rated``), each bin's reading turned into the model's severity
  (:func:`_as_severity`), where at least :data:`MIN_BINS` bins have one (``trend_of``).

Theil-Sen rather than a Kalman filter or ProgPy's degradation models: the monitor already did
the state estimation (one severity a minute), the growth of a clogging element over a few
hundred running hours is close to linear in its flow diameter, and a robust line with a
distribution-free interval needs no process-noise tuning that a user could not check.
"""

from __future__ import annotations

import io
import math
import warnings
from dataclasses import dataclass
from datetime import UTC
from pathlib import Path
from typing import Any

import numpy as np

from .arrays import labels
from .diagnosis import STATUSES
from .errors import InputError
from .faults import CATALOGUE, FaultSpec
from .indicators import MEASURED, indicator_name, indicator_value, severity_at_limit
from .severity import LEVEL as SEVERITY_LEVEL
from .severity import interval_ratio, sized_apart

SCHEMA_VERSION = 1
GAP_FACTOR = 5.0            # a step of more than this many median steps is a gap
RESET_RUNNING_H = 2.0       # running hours without the fault that reset it, its sizes lower
QUIET_RUNNING_H = 24.0      # running hours without the fault that reset it, sizes or not
BIN_RUNNING_H = 1.0         # running hours per bin of the trend
MIN_BINS = 5                # bins needed for a trend
STALE_MIN_RUNNING_H = 24.0  # a trend not sized for longer than this and than its own span is stale
BLOCK_BINS = 12            # bins per block of the bootstrap (half a running day)
BOOTSTRAP = 300            # resamples
LEVEL = 0.9
STOPPED_NOTES = ("engine stopped or below idle", "no valid engine_speed or rack_position")
TRENDED = ("supply_drop_rated",)
"""Measured indicators whose readings are trended instead of the sizes (the lift pump's)."""
CURVE_GRID = np.linspace(0.0, 0.9, 361)
"""Severities at which a measured indicator's curve is taken from the model (its readings are
mapped through it: :func:`_measured_scale`, :func:`_as_severity`)."""


@dataclass(frozen=True, slots=True)
class History:
    """What prognosis reads of a monitor's results, one entry per row, sorted by time."""

    time: np.ndarray             # seconds
    running_h: np.ndarray        # cumulative running hours at each row
    normal: np.ndarray           # bool: status normal (no engine fault)
    top_fault: np.ndarray        # object: the leading fault on fault rows, else ""
    severity: np.ndarray         # (n, 3) now, low, high (NaN where not sized)
    engine_id: str | None = None
    group: np.ndarray | None = None  # object: the leading fault's ambiguity group ("F4 F5 F6")
    variant: np.ndarray | None = None  # object: the variant sized ("cylinder=2 direction=decrease")
    source: str = "<results>"          # where it was read from (for the messages)
    groups: tuple[str, ...] | None = None  # the distinct ambiguity groups of its fault rows
    # the indicators the monitor measured (:data:`fdi_expert.indicators.MEASURED`: the filter
    # dp, the supply pressure's fall, both at the rated point, bar), by indicator id
    measured: dict[str, np.ndarray] | None = None


def running_hours(time: np.ndarray, running: np.ndarray) -> np.ndarray:
    """Cumulative running hours at each row (``running``: the row's engine above idle)."""
    t = np.asarray(time, dtype=float)
    if t.size < 2:
        return np.zeros(t.size)
    dt = np.diff(t)
    pos = dt[dt > 0]
    step = float(np.median(pos)) if pos.size else 1.0
    ok = running[1:] & (dt > 0) & (dt <= GAP_FACTOR * step)
    return np.r_[0.0, np.cumsum(np.where(ok, dt, 0.0))] / 3600.0


def history_from_frame(df: Any, *, source: str = "<results>", ordered: bool = False
                       ) -> History:
    """A :class:`History` from a results table (pandas DataFrame of ``monitor --out``);
    ``ordered``: a file's rows, whose time must not go back (an error naming the row: a line
    of a CSV file), as ``monitor`` writes them; otherwise they are sorted."""
    need = ("time", "status", "top_fault", "severity", "severity_low", "severity_high")
    missing = [c for c in need if c not in df.columns]
    if missing:
        from .channels import CHANNELS
        if "status" in missing and any(c in CHANNELS for c in df.columns):
            hint = (" (this is a series of readings: run 'fdi-expert monitor' on it with "
                    "--out RESULTS.csv, then prognose RESULTS.csv)")
        elif "time" in df.columns and "status" in df.columns and "severity" in missing:
            hint = " (results of an older fdi-expert: run 'fdi-expert monitor' again)"
        else:
            hint = ""
        raise InputError(f"{source}: no column {', '.join(missing)}; expected the results of "
                         f"'fdi-expert monitor'{hint}")
    seconds = _seconds(df["time"], source)
    if ordered and seconds.size > 1 and (back := np.flatnonzero(np.diff(seconds) < 0)).size:
        i = int(back[0]) + 1
        raise InputError(f"{source}:{i + 2}: time goes back ({df['time'].iloc[i]} "
                         f"after {df['time'].iloc[i - 1]}); expected the rows in time "
                         "order, as 'fdi-expert monitor' writes them")
    status = _text(df["status"])
    if (bad := np.flatnonzero(~np.isin(status, STATUSES))).size:
        i = int(bad[0])
        where = f"{source}:{i + 2}" if ordered else f"{source}: row {i}"
        raise InputError(f"{where}: status {status[i]!r}; expected one of {', '.join(STATUSES)} "
                         "(a row cut short or edited?)")
    eng = None
    if "engine_id" in df.columns and df["engine_id"].notna().any():
        eng = str(df["engine_id"].dropna().iloc[-1])
    return history(seconds, status,
                   _text(df["note"]) if "note" in df.columns else None,
                   _text(df["top_fault"]),
                   np.column_stack([_numbers(df[c], source, c)
                                    for c in ("severity", "severity_low", "severity_high")]),
                   engine_id=eng, group=_text(df["group"]) if "group" in df.columns else None,
                   variant=(_text(df["severity_variant"]) if "severity_variant" in df.columns
                            else None), source=source, second=_second_columns(df, source),
                   measured={c: _numbers(df[c], source, c) for c in MEASURED
                             if c in df.columns} or None)


SECOND = ("second_fault", "second_severity", "second_severity_low", "second_severity_high",
          "second_severity_variant")
"""The columns of the second fault sized (two faults at once in the network)."""


def _second_columns(df: Any, source: str
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None] | None:
    """(fault, severity (n, 3), variant) of the second fault sized, from a results table with
    those columns (two faults at once in the network), else None."""
    if not all(c in df.columns for c in SECOND[:4]):
        return None
    f2 = _text(df["second_fault"])
    top = _text(df["top_fault"])
    named = f2 != ""
    if named.any():
        engine = [k.id for k in CATALOGUE.kinds if k.diagnosable]
        bad = named & (~np.isin(f2, engine) | (f2 == top))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            why = ("the row's top_fault too" if f2[i] == top[i]
                   else f"expected one of {', '.join(engine)} or an empty cell")
            raise InputError(f"{source}: column second_fault, row {i + 2}: {f2[i]!r}: {why}")
    v2 = _text(df[SECOND[4]]) if SECOND[4] in df.columns else None
    if v2 is not None and named.any():
        for f, v in dict.fromkeys(zip(f2[named].tolist(), v2[named].tolist())):
            detail_of(v, f, source=source, column=SECOND[4])
    return (f2, np.column_stack([_numbers(df[c], source, c) for c in SECOND[1:4]]), v2)


def history(time: np.ndarray, status: np.ndarray, note: np.ndarray | None,
            top_fault: np.ndarray, severity: np.ndarray, *, engine_id: str | None = None,
            group: np.ndarray | None = None, variant: np.ndarray | None = None,
            source: str = "<results>",
            second: tuple[np.ndarray, np.ndarray, np.ndarray | None] | None = None,
            measured: dict[str, np.ndarray] | None = None) -> History:
    """A :class:`History` from a results table's columns (seconds, texts as object arrays,
    severity (n, 3)): sorted by time (copied only when the rows are not in order), the running
    hours from the notes of the rows stopped or without valid inputs.

    ``second`` (fault (n,), severity (n, 3), variant (n,) or None): the second fault the monitor
    sized on a row (two faults at once in the network). Each such row is taken twice, once for
    each fault sized, at the same time (a step of zero adds no running hours), so that each
    fault's trend goes on while the other leads. ``measured``: the indicators the monitor
    measured, by id (:data:`fdi_expert.indicators.MEASURED`)."""
    t = np.asarray(time, dtype=float)
    if second is not None and (two := np.flatnonzero((second[0] != "")
                                                    & np.isfinite(second[1][:, 0]))).size:
        f2, s2, v2 = second
        if group is not None:
            # a second fault's ambiguity group: the one the rows where it leads name (F4 F5
            # F6), else itself
            known = distinct_groups(top_fault, group) or ()
            of = {f: next((g for g in known if f in g.split()), f)
                  for f in dict.fromkeys(f2[two].tolist())}
            group = np.r_[group, np.array([of[f] for f in f2[two]], dtype=object)]
        t = np.r_[t, t[two]]
        status = np.r_[status, status[two]]
        note = None if note is None else np.r_[note, note[two]]
        top_fault = np.r_[top_fault, f2[two]]
        severity = np.r_[severity, s2[two]]
        if measured:
            measured = {k: np.r_[v, v[two]] for k, v in measured.items()}
        if variant is not None:
            variant = np.r_[variant, v2[two] if v2 is not None
                            else np.full(two.size, "", dtype=object)]
    order: Any = (slice(None) if t.size < 2 or bool(np.all(t[1:] >= t[:-1]))
                  else np.argsort(t, kind="stable"))
    t = t[order]
    stopped = np.zeros(t.size, dtype=bool)
    if note is not None:
        note = note[order]
        for s in STOPPED_NOTES:
            stopped |= note == s
    top = top_fault[order]
    grp = None if group is None else group[order]
    return History(t, running_hours(t, ~stopped), status[order] == "normal", top,
                   severity[order], engine_id, grp, None if variant is None else variant[order],
                   source, distinct_groups(top, grp),
                   {k: np.asarray(v, dtype=float)[order] for k, v in measured.items()}
                   if measured else None)


def distinct_groups(top: np.ndarray, group: np.ndarray | None) -> tuple[str, ...] | None:
    """The ambiguity groups the rows with a leading fault name (computed once per history)."""
    if group is None:
        return None
    return tuple(str(g) for g in dict.fromkeys(group[top != ""].tolist()))


def _text(col: Any) -> np.ndarray:
    """A text column as an object array, empty cells '' (one string per distinct value)."""
    return labels(col)


def _numbers(col: Any, source: str, name: str) -> np.ndarray:
    import pandas as pd
    v = pd.to_numeric(col, errors="coerce").to_numpy(dtype=float)
    bad = col.notna().to_numpy() & ~np.isfinite(v)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f"{source}: column {name}, row {i + 2}: expected a number or an empty "
                         f"cell, got {str(col.iloc[i])!r}")
    return v


def _seconds(col: Any, source: str) -> np.ndarray:
    """Seconds from a time column: numbers as they are; timestamps (Parquet) or ISO 8601 text
    as seconds since 1970 (UTC; a time without a zone is taken as UTC)."""
    import pandas as pd
    if pd.api.types.is_datetime64_any_dtype(col):
        ts = pd.to_datetime(col, utc=True)
    else:
        v = pd.to_numeric(col, errors="coerce")
        if v.notna().all():
            return v.to_numpy(dtype=float)
        ts = pd.to_datetime(col.where(v.isna()), errors="coerce", utc=True, format="ISO8601")
        numeric = v.notna().to_numpy()
        # the column is what most of its cells are: in a column of seconds the cells that are
        # no number are the bad ones; in one of ISO times, those that are none (numbers too)
        bad = ~numeric if 2 * numeric.sum() >= numeric.size else ts.isna().to_numpy()
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            got = "an empty cell" if col.isna().iloc[i] else repr(str(col.iloc[i]))
            raise InputError(f"{source}: column time, row {i + 2}: expected seconds or ISO 8601 "
                             f"time (one or the other in the whole column), got {got}")
    return ((ts - pd.Timestamp(0, tz="UTC")) / pd.Timedelta(seconds=1)).to_numpy(dtype=float)


COLUMNS = ("time", "status", "top_fault", "group", "severity", "severity_low", "severity_high",
           "severity_variant", "note", "engine_id", *MEASURED, *SECOND)
"""The columns of a results table prognosis reads (the rest are not read at all)."""


TEXT = {c: "category" for c in ("status", "top_fault", "group", "severity_variant", "note",
                                 "engine_id", "second_fault", "second_severity_variant")}


def _wanted(column: str) -> bool:
    # engine_speed: a series of readings given for results is told as such
    return column in COLUMNS or column == "engine_speed"


def read_history(path: str | Path) -> History:
    """The results file of ``monitor --out`` (CSV, or Parquet with the ``fleet`` extra; ``-``:
    CSV on standard input, ``fdi-expert monitor SERIES.csv | fdi-expert prognose -``)."""
    import sys

    import pandas as pd
    p = Path(path)
    if str(path) == "-":
        path = "<stdin>"
    elif p.is_dir():
        raise InputError(f"{path}: a directory; expected one engine's results file (a fleet's "
                         f"results directory: fdi-expert fleet prognose {path})")
    try:
        if p.suffix.lower() == ".parquet" and str(path) != "<stdin>":
            import pyarrow.parquet as pq
            names = pq.ParquetFile(p).schema_arrow.names
            df = pd.read_parquet(p, columns=[c for c in names if _wanted(c)])
        else:
            # in chunks: the C reader holds a whole file's text at once otherwise (550 MB for
            # ten days at 1 Hz), for the few columns kept
            src = sys.stdin if str(path) == "<stdin>" else p
            if src is p and p.is_file():
                from .core.files import check_csv_table
                check_csv_table(p, expected="the results of 'fdi-expert monitor'")
            with warnings.catch_warnings():
                # a column of numbers with a bad cell: named by the one-line error below
                warnings.simplefilter("ignore", pd.errors.DtypeWarning)
                parts = list(pd.read_csv(src, usecols=_wanted, dtype=TEXT, chunksize=200_000))
            df = (pd.concat(parts, ignore_index=True) if len(parts) > 1 else parts[0]) \
                if parts else pd.read_csv(io.StringIO(""))
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except InputError:
        raise
    except pd.errors.EmptyDataError:
        raise InputError(f"{path}: empty; expected the results of 'fdi-expert monitor'") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not UTF-8 text; expected the results of 'fdi-expert "
                         "monitor' (CSV, UTF-8)") from None
    except (ValueError, pd.errors.ParserError, OSError) as e:
        raise InputError(f"{path}: not a results table ({str(e).splitlines()[0]})") from None
    return history_from_frame(df, source=str(path), ordered=True)


def peers(h: History, fault: str) -> tuple[str, ...]:
    """The faults whose rows size ``fault``: itself and the members of any ambiguity group the
    results put it in whose faults vary the same parameters (the same severity)."""
    if h.group is None or fault not in CATALOGUE:
        return (fault,)
    out = [fault]
    groups = h.groups if h.groups is not None else distinct_groups(h.top_fault, h.group)
    for g in groups or ():
        members = str(g).split()
        if fault not in members:
            continue
        out += [m for m in members if m not in out and m in CATALOGUE
                and not sized_apart(fault, m)]
    return tuple(out)


def _segment(h: History, fault: str) -> tuple[int, int | None]:
    """The first row of the fault's current stretch: after the last repair, a stretch of
    ``normal`` rows (no engine fault at all) between two of its rows, of at least
    QUIET_RUNNING_H running hours (a running day: every operating point of a day's service
    without it), or of at least RESET_RUNNING_H after which its sizes are lower than before
    would give (:func:`_dropped`: a new element starts small). A short quiet stretch the sizes
    go on across is the fault unseen for a while (a slow clog is not seen at every operating
    point while it is small), not a repair; rows where another fault leads do not end it
    either: two faults can be present at once, and the monitor sizes the leading one.
    Returns (that row, the fault's last row before the repair, or None without one)."""
    with_fault = np.flatnonzero(np.isin(h.top_fault, peers(h, fault)))
    if not with_fault.size:
        return h.time.size, None
    start = int(with_fault[0])
    before: int | None = None
    sized = with_fault[np.isfinite(h.severity[with_fault, 0])]
    for a, b in zip(with_fault[:-1], with_fault[1:]):
        if b - a < 2 or h.running_h[b] - h.running_h[a] < RESET_RUNNING_H:
            continue
        quiet = _quiet(h, a, b)
        if quiet >= QUIET_RUNNING_H or (quiet >= RESET_RUNNING_H
                                        and _dropped(h, sized[sized >= start], a, b)):
            start, before = int(b), int(a)
    return start, before


def _quiet(h: History, a: int, b: int) -> float:
    """The longest stretch between rows ``a`` and ``b`` without any fault leading, in running
    hours of its ``normal`` rows: the rows that say nothing (warming up after a start, a
    sensor missing) neither end it nor count."""
    inner = slice(a + 1, b)
    step = np.diff(h.running_h[a:b])                   # each inner row's running time
    seg = np.cumsum(h.top_fault[inner] != "")          # a fault leading starts a new stretch
    hours = np.where(h.normal[inner] & (h.top_fault[inner] == ""), step, 0.0)
    return float(np.bincount(seg, weights=hours).max()) if hours.size else 0.0


DROP_SCATTERS = 3.0
"""A quiet stretch is a repair when the sizes after it are below the line before it, carried
across it at its slope's lower end, by more than this many times the bins' scatter about
that line (:func:`_dropped`)."""


def _dropped(h: History, sized: np.ndarray, a: int, b: int) -> bool:
    """Whether the fault's sizes after a quiet stretch (``sized``: its sized rows since the
    current trend's start; those in the BIN_RUNNING_H from row ``b``) are lower than the fault
    before it (row ``a`` and before) would give, had it gone on: their median below

    * the median of the lower ends of the sizes' intervals in the BIN_RUNNING_H up to ``a``
      (a large element changed: the new one is sized below what the old one could be), or
    * the line through the bins before (Theil-Sen, as the trend's), carried across the quiet
      stretch at its slope's lower end, less :data:`DROP_SCATTERS` times the bins' scatter
      about it (a robust standard deviation): an element changed while small is seen again
      only when the new one reaches what the monitor can see, about what the old one was, but
      well below where the old one would be by then. A slow fault unseen for a while at some
      operating points comes back on its line.

    True where either side has no size (nothing says the fault went on)."""
    before = sized[sized <= a]
    after = sized[sized >= b]
    if not before.size or not after.size:
        return True
    after = after[h.running_h[after] < h.running_h[after[0]] + BIN_RUNNING_H]
    got = float(np.median(h.severity[after, 0]))
    last = before[h.running_h[before] > h.running_h[before[-1]] - BIN_RUNNING_H]
    if got < float(np.median(h.severity[last, 1])):
        return True
    _bin, _ub, xb, yb = _bins(h, before)
    if xb.size < MIN_BINS:
        return False
    slope, icpt, s_lo, _s_hi = _fit(xb, yb, LEVEL)
    scatter = 1.4826 * float(np.median(np.abs(yb - (icpt + slope * xb))))
    x_a, x_b = float(h.running_h[a]), float(h.running_h[after[0]])
    carried = icpt + slope * x_a + max(s_lo, 0.0) * (x_b - x_a)
    return got < carried - DROP_SCATTERS * scatter


def _fit(x: np.ndarray, y: np.ndarray, level: float) -> tuple[float, float, float, float]:
    """(slope, intercept, slope low, slope high): Theil-Sen with its ``level`` interval."""
    from scipy.stats import theilslopes
    r = theilslopes(y, x, alpha=level)
    return float(r[0]), float(r[1]), float(r[2]), float(r[3])


def _points(h: History, fault: str, variant: str | None, start: int) -> np.ndarray:
    """The rows since ``start`` that size the fault (or a peer), of ``variant`` when given."""
    rows = np.arange(start, h.time.size)
    keep = np.isin(h.top_fault[rows], peers(h, fault)) & np.isfinite(h.severity[rows, 0])
    if variant is not None and h.variant is not None:
        keep &= h.variant[rows] == variant
    return rows[keep]


def variants(h: History, fault: str) -> list[str | None]:
    """The variants of the fault the history sized (one trend each: cylinder 2's injector is
    not cylinder 5's); [None] for a fault without variants or results without the column."""
    if h.variant is None or fault not in CATALOGUE or not CATALOGUE[fault].choices:
        return [None]
    rows = (h.top_fault == fault) & np.isfinite(h.severity[:, 0]) & (h.variant != "")
    found = list(dict.fromkeys(str(v) for v in h.variant[rows]))
    for v in found:
        detail_of(v, fault, source=h.source)              # a label that is no variant: an error
    return list(found) if found else [None]


def detail_of(variant: str | None, fault: str | None = None, *, source: str = "<results>",
              column: str = "severity_variant") -> dict[str, Any]:
    """A variant label (``cylinder=2 direction=decrease``) as a fault spec's detail; with
    ``fault``, checked against its variants (an InputError naming the column otherwise)."""
    out: dict[str, Any] = {}
    for part in (variant or "").split():
        k, _, v = part.partition("=")
        out[k] = int(v) if v.isdigit() else v
    if fault is not None and fault in CATALOGUE and variant:
        kind = CATALOGUE[fault]
        try:
            why = kind.check(FaultSpec(fault, **out))
        except TypeError:                           # a key no fault spec has
            why = f"keys {', '.join(kind.choices) or 'none'}"
        if why is not None:
            raise InputError(f"{source}: column {column}: {variant!r} is not a variant "
                             f"of {fault} ({why})")
    return out


def _bins(h: History, pts: np.ndarray
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(each point's bin, the bins, their running hours, their severity): BIN_RUNNING_H bins
    of the points, medians."""
    x_all, s_all = h.running_h[pts], h.severity[pts, 0]
    bins = np.floor((x_all - x_all[0]) / BIN_RUNNING_H).astype(int)
    ub = np.unique(bins)
    return (bins, ub, np.array([np.median(x_all[bins == b]) for b in ub]),
            np.array([np.median(s_all[bins == b]) for b in ub]))


def _readings(h: History, indicator: str, pts: np.ndarray, bins: np.ndarray, ub: np.ndarray
              ) -> np.ndarray | None:
    """A measured indicator's median in each bin (NaN where none), or None where the history
    does not have it."""
    if not h.measured or indicator not in h.measured:
        return None
    d_all = h.measured[indicator][pts]
    out = np.full(ub.size, np.nan)
    for k, b in enumerate(ub):
        d = d_all[bins == b]
        if np.isfinite(d).any():
            out[k] = np.nanmedian(d)
    return out


def _reading_now(h: History, indicator: str, pts: np.ndarray, bins: np.ndarray,
                 ub: np.ndarray, dpb: np.ndarray) -> float:
    """A measured indicator now (where its last bin's reading is kept): its median over the
    fault's points of the last BIN_RUNNING_H running hours, in the bins whose reading ``dpb``
    (per bin of ``ub``) is kept (a bin set aside is not the indicator's now either). Not the
    last bin's alone: a bin the history's end cuts after a few rows is noise (a lift pump 11
    running hours from its limit read past it on a last bin of two rows, and was due now)."""
    if not h.measured or indicator not in h.measured:
        return math.nan
    kept = np.isfinite(dpb)[np.searchsorted(ub, bins)]
    d = h.measured[indicator][pts]
    x = h.running_h[pts]
    d = d[(x >= x[-1] - BIN_RUNNING_H) & kept]
    return float(np.nanmedian(d)) if np.isfinite(d).any() else math.nan


def trend_bins(h: History, fault: str, variant: str | None = None, *, model: Any = None,
               kb: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """(running hours, severity) of the bins the fault's current trend is fitted to (its
    points since the last repair, of ``variant`` when given, BIN_RUNNING_H bins, medians; with
    ``model`` and ``kb``, the readings' bins where the trend is theirs, ``trend_of``); empty
    when it has none."""
    pts = _points(h, fault, variant, _segment(h, fault)[0])
    if not pts.size:
        return np.zeros(0), np.zeros(0)
    bins, ub, xb, yb = _bins(h, pts)
    if model is not None and kb is not None and fault in kb.of_kind("engine") \
            and fault in CATALOGUE and not CATALOGUE[fault].choices:
        lim = kb.fault(fault).limit
        dpb = _readings(h, lim.indicator, pts, bins, ub) if lim is not None else None
        eq, stopped = (_trended(model, lim.indicator, FaultSpec(fault), dpb)
                       if dpb is not None else (None, False))
        if eq is not None and not stopped:
            keep = np.isfinite(eq)
            return xb[keep], eq[keep]
    return xb, yb


def prognose_fault(h: History, fault: str, *, model: Any, kb: Any, level: float = LEVEL,
                   variant: str | None = None) -> dict[str, Any] | None:
    """The prognosis of one fault of the history, of one of its variants when given (None when
    it never led)."""
    start, repaired = _segment(h, fault)
    shared = peers(h, fault)
    pts = _points(h, fault, variant, start)
    if not pts.size:
        return None
    f = kb.fault(fault) if fault in kb.of_kind("engine") else None
    detail = detail_of(variant, fault, source=h.source)
    spec = (FaultSpec(fault) if fault in CATALOGUE and not CATALOGUE[fault].choices
            else FaultSpec(fault, **detail) if detail else None)
    name = f.name if f is not None else fault
    if detail:
        name += ", " + ", ".join(f"{k} {v}" for k, v in detail.items())
    bins, ub, xb, yb = _bins(h, pts)
    last = bins == ub[-1]
    now = [float(np.median(h.severity[pts][last, k])) for k in range(3)]
    unit = (CATALOGUE[fault].severity_unit_of(spec) if spec is not None
            else CATALOGUE[fault].severity_unit if fault in CATALOGUE else "fraction")
    out: dict[str, Any] = {
        "fault": fault, "name": name, "detail": detail,
        "severity": {"now": round(now[0], 4), "low": round(now[1], 4), "high": round(now[2], 4),
                     "unit": unit},
        "indicator": None, "rate_per_running_hour": None, "limit_in_running_hours": None,
        "due_time": None, "trend": "none", "points": int(pts.size), "bins": int(ub.size),
        "since_running_hours": round(float(h.running_h[start]), 3),
        # the fault led before a repair the history shows (its trend restarted after it)
        "after_repair": repaired is not None}
    if repaired is not None:
        # the repair is somewhere between the fault's last row before it and its first after
        out["repair_between_running_hours"] = [round(float(h.running_h[repaired]), 3),
                                               round(float(h.running_h[start]), 3)]
    if variant:
        out["variant"] = variant
    if len(shared) > 1:
        out["shares_trend_with"] = list(shared[1:])
    lim = f.limit if f is not None else None
    ispec = spec if spec is not None else (FaultSpec(fault, **kb.fault(fault).variants[0].detail)
                                           if f is not None and fault in CATALOGUE else None)
    # the indicator measured (the filter dp, the supply pressure's fall, at the rated point),
    # in the trend's bins
    dpb = scale = None
    trended: str | None = None                 # the line is the readings' (not the sizes')
    if lim is not None and (dpb := _readings(h, lim.indicator, pts, bins, ub)) is not None:
        eq, stopped = (_trended(model, lim.indicator, ispec, dpb) if ispec is not None
                       else (None, False))
        if ispec is not None and lim.indicator == "filter_dp_rated":
            scale = _measured_scale(model, ispec, yb, dpb)
        elif eq is not None:
            # the readings themselves trended, in the model's severity (the lift pump); a
            # reading set aside is not the indicator's now either
            keep = np.isfinite(eq)
            dpb = np.where(keep, dpb, np.nan)
            if not stopped:
                xb, yb, trended = xb[keep], eq[keep], lim.indicator
            else:
                out["readings_stopped_running_hours"] = round(float(xb[keep][-1]), 3)
    if lim is not None and ispec is not None:
        iname, iunit = indicator_name(lim.indicator, ispec)
        if lim.indicator == "severity":
            iname = CATALOGUE[fault].severity_unit
        ind_now = float(indicator_value(model, lim.indicator, ispec, now[0])[0])
        out["indicator"] = {"name": iname, "id": lim.indicator, "now": round(ind_now, 4),
                            "limit": lim.value, "unit": iunit}
        last = (_reading_now(h, lim.indicator, pts, bins, ub, dpb)
                if dpb is not None and np.isfinite(dpb[-1]) else math.nan)
        if (scale is not None or trended) and np.isfinite(last):
            # the engineer's indicator as the pressures read it, beside the model's
            out["indicator"].update(now=round(last, 4), measured=True,
                                    model_now=round(ind_now, 4))
    if scale is not None:
        out["sizing_scale"] = round(scale, 4)
    if trended:
        out["trend_of"] = trended
    over = out["indicator"] is not None and out["indicator"]["now"] >= out["indicator"]["limit"]
    if over:                                   # past its limit: due now, whatever the trend
        out["over_limit"] = True
        out["limit_in_running_hours"] = {"estimate": 0.0, "low": 0.0, "high": 0.0,
                                         "level": level}
        out["due_time"] = float(h.time[-1])
    if xb.size < MIN_BINS:
        return out
    slope, icpt, s_lo, s_hi = _fit(xb, yb, level)
    # the bins' errors are not independent (the model's error at an operating point lasts as
    # long as the hold, the temperatures wander for tens of minutes): the interval is widened
    # by the effective number of bins their lag-1 autocorrelation leaves
    e = yb - (icpt + slope * xb)
    rho = _lag1(e)
    widen = math.sqrt((1 + max(rho, 0.0)) / (1 - min(max(rho, 0.0), 0.95)))
    s_lo, s_hi = slope - widen * (slope - s_lo), slope + widen * (s_hi - slope)
    out["rate_per_running_hour"] = slope
    out["rate_interval"] = [s_lo, s_hi]
    out["line"] = {"intercept": icpt, "slope": slope}      # severity = intercept + slope h
    if not (s_lo > 0.0):
        return out
    out["trend"] = "rising"
    # a trend the monitor has not sized for longer than its own span (and than a running day)
    # is not carried forward: the fault was repaired without a healthy stretch, or another
    # explanation took over; its line says nothing of now
    x_last = float(h.running_h[pts[-1]])
    quiet = float(h.running_h[-1]) - x_last
    # ... nor one the history has been without for a running day since (a repair, as between
    # two of its rows: :func:`_segment`), however long its trend
    if quiet > max(STALE_MIN_RUNNING_H, x_last - float(h.running_h[pts[0]])) \
            or _quiet(h, int(pts[-1]), h.time.size) >= QUIET_RUNNING_H:
        out["trend"] = "stale"
        out["last_sized_running_hours"] = round(x_last, 3)
        return out
    if lim is None or ispec is None or over:
        return out
    s_lim = severity_at_limit(model, lim.indicator, ispec, lim.value)
    if not math.isfinite(s_lim):
        return out
    if scale is not None:
        # the limit where the measured indicator puts it: the model's indicator reaches it at
        # ``scale`` times the sizes, so the sizes reach it at the model's severity / scale
        s_lim /= scale
    x_now = float(h.running_h[-1])
    left = (s_lim - (icpt + slope * x_now)) / slope
    lo, hi = _interval(xb, yb, s_lim, x_now, level)
    if not trended:
        # the sizes' own uncertainty, which every bin shares (a line of readings has none)
        lo, hi = _with_scale(left, lo, hi, s_lim, icpt + slope * x_now, slope,
                             _at_level(now, level))
    high = max(hi, left, 0.0)
    out["limit_in_running_hours"] = {"estimate": round(max(left, 0.0), 1),
                                     "low": round(max(min(lo, left), 0.0), 1),
                                     "high": round(high, 1) if math.isfinite(high) else None,
                                     "level": level}
    out["severity_at_limit"] = round(s_lim, 4)
    span_h = (h.time[-1] - h.time[0]) / 3600.0
    share = float(h.running_h[-1]) / span_h if span_h > 0 else 1.0
    if share > 0:
        out["due_time"] = float(h.time[-1] + max(left, 0.0) * 3600.0 / share)
    return out


def _lag1(e: np.ndarray) -> float:
    """The lag-1 autocorrelation of the bins' residuals; 0 with fewer than 4 bins or where
    either the leading or the trailing ones do not vary (the sizes at one value of the
    monitor's grid), where it is not defined (a NaN would have widened the interval to NaN and
    taken the trend away)."""
    if e.size < 4 or not (np.std(e[:-1]) > 0 and np.std(e[1:]) > 0):
        return 0.0
    return float(np.corrcoef(e[:-1], e[1:])[0, 1])


def _trended(model: Any, indicator: str, spec: FaultSpec, readings: np.ndarray
             ) -> tuple[np.ndarray | None, bool]:
    """(the bins' readings as the model's severity, :func:`_as_severity`, or None where the
    indicator's readings are not trended (not in :data:`TRENDED`, too few usable); whether
    they stopped: none in the last :data:`MIN_BINS` bins while the sizes go on (the
    transmitter failed, the column stopped), where the sizes are trended instead)."""
    if indicator not in TRENDED:
        return None, False
    eq = _as_severity(model, indicator, spec, readings)
    return eq, eq is not None and not np.isfinite(eq[-MIN_BINS:]).any()


def _as_severity(model: Any, indicator: str, spec: FaultSpec, readings: np.ndarray
                 ) -> np.ndarray | None:
    """The bins' readings of a measured ``indicator`` as the severity at which the model gives
    them (its inverse; a reading below zero, the noise of a fault not yet there, in
    proportion to the law's slope at zero): the readings' own trend, in the units of the
    sizes and the limit. NaN where no reading, or one beyond anything the model gives (a
    transmitter's offset); None with fewer than :data:`MIN_BINS` usable readings."""
    grid = CURVE_GRID
    curve = indicator_value(model, indicator, spec, grid)
    if not (np.all(np.diff(curve) > 0)):
        return None
    r = np.asarray(readings, dtype=float)
    ok = np.isfinite(r) & (r <= curve[-1])
    if ok.sum() < MIN_BINS:
        return None
    out = np.full(r.shape, np.nan)
    out[ok] = np.where(r[ok] >= 0.0, np.interp(np.maximum(r[ok], 0.0), curve, grid),
                       r[ok] * grid[1] / (curve[1] - curve[0]))
    return out


SCALES = np.linspace(0.5, 2.0, 301)
"""The scales of the sizes :func:`_measured_scale` considers."""


def _measured_scale(model: Any, spec: FaultSpec, yb: np.ndarray, dpb: np.ndarray
                    ) -> float | None:
    """The scale c such that the model's filter dp at the rated point at c times the sized
    severity is the one measured (the bins' medians: least absolute deviations over
    :data:`SCALES`): the model's sizes and the limit's severity are mapped by the model, and a
    model that sizes the clog 15 % small on an engine of other physics predicts it late by
    more; the measured dp is the engine's own. None with fewer than :data:`MIN_BINS` bins
    measured, or where the best scale is at an end of :data:`SCALES` (the readings do not
    follow the model's law: the model's mapping is kept)."""
    ok = np.isfinite(dpb) & np.isfinite(yb) & (dpb > 0)
    if ok.sum() < MIN_BINS:
        return None
    curve = indicator_value(model, "filter_dp_rated", spec, CURVE_GRID)
    pred = np.interp(np.outer(SCALES, yb[ok]), CURVE_GRID, curve)
    k = int(np.argmin(np.abs(pred - dpb[ok]).sum(axis=1)))
    if k in (0, SCALES.size - 1):
        # at an end of what is considered: the readings do not follow the model's law at any
        # scale (a transmitter's offset, another fault moving the flow): the model's mapping
        return None
    return float(SCALES[k])


def _at_level(now: list[float], level: float) -> list[float]:
    """The severity now with its interval moved from the monitor's level
    (:data:`fdi_expert.severity.LEVEL`, at which the results' ``severity_low`` and
    ``severity_high`` are given) to ``level``: each half-width times the ratio of the normal
    quantiles (the profile-likelihood interval's ends move with the chi-square quantile, whose
    square root is the normal one), so that a 50 % prognosis is not given a 90 % severity."""
    r = interval_ratio(level, SEVERITY_LEVEL)
    sized, s_low, s_high = now
    return [sized, sized - r * (sized - s_low), sized + r * (s_high - sized)]


def _with_scale(left: float, lo: float, hi: float, s_lim: float, s_now: float, slope: float,
                now: list[float]) -> tuple[float, float]:
    """The bootstrap's interval of the running hours left widened by the severity's own
    interval (the model's measured uncertainty, which the bins share: a model that sizes the
    fault 20 % small sizes every bin 20 % small, and no resampling of the bins shows it). The
    interval [low, high] of the severity now gives the scale the sizes may be off by, k in
    [now/high, now/low]; the true severity reaches the limit when the sized line reaches
    k times it. The two parts are independent, so their half-widths add in quadrature."""
    sized, s_low, s_high = now
    if not (sized > 0 and s_high > 0 and slope > 0):
        return lo, hi
    k_lo = sized / s_high                    # (each side's half-width only: never mirrored)
    k_hi = sized / s_low if s_low > 0 else math.inf
    left_lo = (k_lo * s_lim - s_now) / slope
    left_hi = (k_hi * s_lim - s_now) / slope
    d_lo = math.hypot(max(left - lo, 0.0), max(left - left_lo, 0.0))
    d_hi = (math.hypot(max(hi - left, 0.0), max(left_hi - left, 0.0)) if math.isfinite(hi)
            else math.inf)
    return left - d_lo, left + d_hi


def _interval(xb: np.ndarray, yb: np.ndarray, s_lim: float, x_now: float, level: float
              ) -> tuple[float, float]:
    """The ``level`` interval of the running hours left: a moving-block bootstrap of the bins
    (blocks of :data:`BLOCK_BINS`, so that errors that last hours stay together), the line
    refitted on each resample, seeded (the same history gives the same interval)."""
    from scipy.stats import theilslopes
    rng = np.random.default_rng(0)
    n = xb.size
    b = min(BLOCK_BINS, max(n // 3, 1))
    starts = np.arange(n - b + 1)
    k = -(-n // b)
    lefts = []
    for _ in range(BOOTSTRAP):
        idx = np.concatenate([np.arange(s0, s0 + b) for s0 in rng.choice(starts, k)])[:n]
        if np.unique(xb[idx]).size < 3:
            continue
        r = theilslopes(yb[idx], xb[idx])
        if r[0] > 0:
            lefts.append((s_lim - (r[1] + r[0] * x_now)) / r[0])
        else:
            lefts.append(math.inf)
    if not lefts:
        return 0.0, math.inf
    # inverted_cdf: an order statistic, so resamples without a rising line (inf) give inf
    q = np.quantile(np.array(lefts), [(1 - level) / 2, (1 + level) / 2], method="inverted_cdf")
    return float(q[0]), float(q[1])


def prognose(h: History, *, model: Any, kb: Any, level: float = LEVEL) -> dict[str, Any]:
    """The prognosis of every fault that led in the history (``interfaces.md`` §9)."""
    faults = [f for f in kb.of_kind("engine") if np.isin(h.top_fault, peers(h, f)).any()]
    rows = [r for f in faults for v in variants(h, f)
            if (r := prognose_fault(h, f, model=model, kb=kb, level=level, variant=v))]
    rows.sort(key=lambda r: (r["limit_in_running_hours"] is None,
                             (r["limit_in_running_hours"] or {}).get("estimate", 0.0)))
    return {"schema_version": SCHEMA_VERSION, "engine_id": h.engine_id,
            "running_hours": round(float(h.running_h[-1]) if h.time.size else 0.0, 3),
            "last_time": float(h.time[-1]) if h.time.size else None, "level": level,
            "faults": rows}


def format_prognosis(p: dict[str, Any], *, source: str = "") -> str:
    """The text report of :func:`prognose`."""
    head = f"{source}: " if source else ""
    lines = [f"{head}{p['running_hours']:.1f} running hours"]
    if p["last_time"] is None:
        lines.append("no rows: nothing to trend")
        return "\n".join(lines)
    if not p["faults"]:
        lines.append("nothing is due: no fault led in this history")
        return "\n".join(lines)
    for r in p["faults"]:
        sev = r["severity"]
        unit = sev["unit"].removeprefix("fraction of ")
        lines.append(f"{r['fault']} {r['name']}: {100 * sev['now']:.1f} % "
                     f"({100 * sev['low']:.1f}-{100 * sev['high']:.1f} %, "
                     f"{100 * SEVERITY_LEVEL:g} %) of {unit}")
        if r.get("shares_trend_with"):
            lines.append(f"  not told apart from {', '.join(r['shares_trend_with'])} by the "
                         "sensors: one trend, each fault's own limit")
        ind = r["indicator"]
        if ind is not None and ind["id"] != "severity":
            how = "read" if ind.get("measured") else "by the model from the size"
            lines.append(f"  {ind['name']}: {ind['now']:.3g} {ind['unit']}, {how} (limit "
                         f"{ind['limit']:g} {ind['unit']})")
        if r.get("over_limit"):
            lines.append("  over its limit now: due" if r["trend"] != "stale" else
                         f"  over its limit when last sized, at "
                         f"{r['last_sized_running_hours']:.0f} running hours: due")
            continue
        if r["trend"] == "none":
            why = ("too short a history to trend" if r["bins"] < MIN_BINS
                   else "no significant trend")
            lines.append(f"  trend: none ({why}{_repair(r, ', since ')}); no limit predicted")
            continue
        rate = r["rate_per_running_hour"]
        if r["trend"] == "stale":
            quiet = p["running_hours"] - r["last_sized_running_hours"]
            lines.append(f"  trend: stale (rose {100 * rate:.3g} % per running hour until "
                         f"{r['last_sized_running_hours']:.0f} h, not sized in the "
                         f"{quiet:.0f} running hours since); no limit predicted")
            continue
        lines.append(f"  rising {100 * rate:.3g} % of {unit} per running hour"
                     + (f" (from the readings of the {r['indicator']['name']})"
                        if r.get("trend_of") and r.get("indicator") else "")
                     + f", since {_hours(r['since_running_hours'])} running hours"
                     + _repair(r, " (after ", ": sizes from before it left out)"))
        lim = r["limit_in_running_hours"]
        if lim is None:
            lines.append("  no limit in the knowledge base (fdi-expert kb limits)")
            continue
        if r.get("over_limit"):
            lines.append("  over its limit now: due")
            continue
        span = (f"{_hours(lim['low'])}-{_hours(lim['high'])}" if lim["high"] is not None
                else f"{_hours(lim['low'])} or more")
        lines.append(f"  limit in {_hours(lim['estimate'])} running hours ({span}, "
                     f"{100 * lim['level']:g} %)" + _date(r["due_time"]))
    return "\n".join(lines)


def _repair(r: dict[str, Any], head: str, tail: str = "") -> str:
    """The repair the trend starts after, in words ('' without one)."""
    at = r.get("repair_between_running_hours")
    if not at:
        return ""
    return f"{head}a repair between {_hours(at[0])} and {_hours(at[1])} running hours{tail}"


def _hours(h: float) -> str:
    """Running hours as the report prints them: whole hours from 10 h up, tenths below."""
    return f"{h:.0f}" if h >= 10 else f"{h:.1f}"


def _date(t: float | None) -> str:
    if t is None or not (1e8 <= t < 1e11):    # seconds from a start, not a calendar time
        return ""
    from datetime import datetime
    return f", about {datetime.fromtimestamp(t, tz=UTC):%Y-%m-%d}"


__all__ = ["History", "detail_of", "format_prognosis", "history", "history_from_frame", "peers",
           "prognose", "prognose_fault", "read_history", "running_hours", "trend_bins",
           "variants"]
