"""The report a shore engineer reads: one self-contained HTML file from a monitor's results.

``fdi-expert report RESULTS.csv --html report.html`` reads the results table of
``fdi-expert monitor`` (CSV or Parquet) and writes one file with no external resource (the
figures are inline SVG, the style inline CSS, no script): the status timeline, the evidence
and posterior plots, every episode with its fault or ambiguity group, the evidence behind it
and the next checks, computed from the episode's strongest row with the knowledge base's
checks. The document is well-formed XML (XHTML), so any XML parser can check it.
"""

from __future__ import annotations

import dataclasses
import html
import io
import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..arrays import labels, nan0
from ..errors import InputError
from ..indicators import MEASURED
from ..monitor.result import (
    EPOCH_MIN_S,
    MISMATCH_EPISODE,
    Episode,
    MonitorResult,
    format_time,
)
from ..monitor.settings import MonitorSettings
from ..monitor.status import MISMATCH_NOTE, units_of_note
from ..prognosis import SECOND
from .text import already_settled

STATUS_COLOURS = {"normal": "#4daf4a", "fault": "#e41a1c", "anomaly": "#377eb8",
                  "indeterminate": "#bdbdbd"}


@dataclass(frozen=True, slots=True)
class Results:
    """A monitor results table read back: the result, the time origin of ISO times."""

    result: MonitorResult
    origin: str | None
    source: str
    # read without the evidence (``read_results(..., evidence=False)``, what the report does):
    # the figure's envelopes, each row's largest |z*|, and the evidence of chosen rows read
    # again from the file; None when the evidence is in ``result``
    figure: Any = None
    absmax: np.ndarray | None = None
    # rows, severity, variant, the measured indicators (filter dp, supply pressure's fall:
    # :data:`fdi_expert.indicators.MEASURED`, one column each)
    sized: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
    # ... and the second fault sized (two faults at once): rows, fault, severity, variant
    second: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
    # the evidence of rows read again so far (row -> z*, zw*): the report asks for the
    # episodes' strongest rows twice (whether another knowledge base decided them, and the
    # table of episodes), and the file is read again only for rows not asked before
    again: dict[int, tuple[np.ndarray, np.ndarray | None]] = dataclasses.field(
        default_factory=dict, compare=False, repr=False)

    def evidence_rows(self, rows: list[int]) -> dict[int, tuple[np.ndarray, np.ndarray | None]]:
        """Row -> (its evidence z*, its evidence with the shared part kept, or None)."""
        r = self.result
        if self.absmax is None:
            whole = r.evidence_whole
            return {i: (r.evidence[i], None if whole is None else whole[i]) for i in rows}
        new = sorted(set(rows) - self.again.keys())
        if new:
            self.again.update(_rows_again(self, new))
        return {i: self.again[i] for i in rows if i in self.again}


READ_ROWS = 25_000
"""Rows of a results file read at a time: the table is never held whole as text, only as the
arrays the report draws from (a few hundred MB for ten days at 1 Hz)."""
TEXT_COLUMNS = ("status", "top_fault", "group", "note", "severity_variant", "engine_id",
                "fault_groups", "second_fault", "second_severity_variant")


def _chunks(p: Path, src: str, skip: Any = None) -> Any:
    """The results table in frames of READ_ROWS rows (CSV: text columns as categories, so that
    a row's status is a reference to one string, not a string of its own); ``skip(column)``:
    columns not read."""
    import pandas as pd
    if src.lower().endswith(".parquet"):
        from ..io.parquet import open_parquet
        f = open_parquet(p)
        cols = [c for c in f.schema_arrow.names if skip is None or not skip(c)]
        for batch in f.iter_batches(batch_size=READ_ROWS, columns=cols):
            yield batch.to_pandas()
        return
    with pd.read_csv(p, dtype={c: "category" for c in TEXT_COLUMNS},
                     keep_default_na=False, na_values=[""], chunksize=READ_ROWS,
                     usecols=None if skip is None else (lambda c: not skip(c))) as reader:
        while True:
            with warnings.catch_warnings():
                # a column of numbers with a bad cell: named by the one-line error of its
                # reader (the filter only around each read, not while this generator waits)
                warnings.simplefilter("ignore", pd.errors.DtypeWarning)
                try:
                    chunk = next(reader, None)
                except pd.errors.ParserError as exc:
                    # a row with more fields than the header, met when the rows are read again
                    # with every column (the first pass may not read that far into a row)
                    first = str(exc).strip().splitlines()[0] if str(exc).strip() else "a bad row"
                    raise InputError(f"{src}: not a results table ({first})") from None
            if chunk is None:
                return
            yield chunk


def _not_drawn(column: str) -> bool:
    """The columns the report does not read in its pass (the sensor and condition hypotheses,
    the evidence with the shared part kept: that is read again for the rows it needs)."""
    return column.startswith("zw_") or re.fullmatch(r"p_[SC]\d+", column) is not None


def read_results(path: str | Path, *, evidence: bool = True) -> Results:
    """The results file of ``fdi-expert monitor`` (CSV or Parquet), checked: the contract's
    columns (time, status, p_no_fault, p_<fault>, top_fault, group, z_<channel>) must be there.
    Read READ_ROWS rows at a time into the arrays the report uses; without ``evidence`` the
    evidence columns are not kept (the figure's envelopes and each row's largest |z*| are, and
    :meth:`Results.evidence_rows` reads chosen rows again): bounded memory for the report."""
    import pandas as pd
    src = str(path)
    p = Path(src)
    if p.is_dir():
        raise InputError(f"{src}: is a directory; expected the results file of "
                         "'fdi-expert monitor' (CSV or Parquet)")
    if not p.is_file():
        raise InputError(f"{src}: no such file")
    if p.stat().st_size == 0:
        raise InputError(f"{src}: empty file; expected the results of 'fdi-expert monitor'")
    if not src.lower().endswith(".parquet"):
        from ..core.files import check_csv_table
        check_csv_table(p, expected="the results of 'fdi-expert monitor'")
    parts: dict[str, list[np.ndarray]] = {}
    layout: dict[str, Any] = {}
    figure: Any = None
    last_t = -np.inf
    first_line = 2
    origin_ts = None
    try:
        for df in _chunks(p, src, None if evidence else _not_drawn):
            if not layout:
                layout = _layout(df, src)
            if not len(df):
                continue
            lines = first_line + np.arange(len(df))
            first_line += len(df)
            status = labels(df["status"])
            bad = ~np.isin(status, list(STATUS_COLOURS))
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise InputError(f"{src}:{lines[i]}: status {status[i]!r}; expected one of "
                                 f"{', '.join(STATUS_COLOURS)}")
            tcol = df["time"]
            if pd.api.types.is_numeric_dtype(tcol):
                t = tcol.to_numpy(dtype=float)
                if origin_ts is not None:
                    raise InputError(f"{src}:{lines[0]}: time {tcol.iloc[0]!r} is seconds where "
                                     "the rows before gave ISO 8601 times")
                layout.setdefault("numeric_time", True)
            else:
                if layout.get("numeric_time"):
                    raise InputError(f"{src}:{lines[0]}: time {tcol.iloc[0]!r} is an ISO 8601 "
                                     "time where the rows before gave seconds")
                stamps = pd.to_datetime(tcol.astype(str), utc=True, errors="coerce",
                                        format="ISO8601")
                if stamps.isna().any():
                    i = int(np.flatnonzero(stamps.isna().to_numpy())[0])
                    raise InputError(f"{src}:{lines[i]}: time {tcol.iloc[i]!r} is neither "
                                     "seconds nor an ISO 8601 time")
                if origin_ts is None:
                    origin_ts = stamps.iloc[0]
                t = (stamps - origin_ts).dt.total_seconds().to_numpy()
            if not np.all(np.isfinite(t)):
                i = int(np.flatnonzero(~np.isfinite(t))[0])
                raise InputError(f"{src}:{lines[i]}: time is not a number")
            back = np.flatnonzero(np.diff(np.r_[last_t, t]) < 0)
            if back.size:
                i = int(back[0])
                raise InputError(f"{src}:{lines[i]}: time goes back ({tcol.iloc[i]} after an "
                                 "earlier row's later time); expected the rows in time order, "
                                 "as 'fdi-expert monitor' writes them")
            last_t = float(t[-1])

            got = _arrays(df, lines, layout, src, t, status)
            if not evidence and "severity" in got:
                # sized once a minute at most: kept as (row, severity, variant) where sized
                sev = got.pop("severity")
                var = got.pop("severity_variant")
                at = np.flatnonzero(np.isfinite(sev[:, 0]))
                got["sized_rows"] = at + (first_line - 2 - len(df))
                got["sized"] = sev[at]
                got["sized_variant"] = var[at]
                got["sized_measured"] = np.column_stack([got.pop(c)[at] for c in MEASURED])
            if not evidence and "second_fault" in got:
                f2 = got.pop("second_fault")
                s2, v2 = got.pop("second_severity"), got.pop("second_variant")
                at = np.flatnonzero(f2 != "")
                got["second_rows"] = at + (first_line - 2 - len(df))
                got["second_sized_fault"], got["second_sized"] = f2[at], s2[at]
                got["second_sized_variant"] = v2[at]
            if not evidence:
                # the report draws neither the sensor nor the condition hypotheses
                got["p_sensor"] = got["p_sensor"][:, :0]
                got["p_condition"] = got["p_condition"][:, :0]
                ev = got.pop("evidence")
                got.pop("evidence_whole", None)
                with np.errstate(invalid="ignore"):
                    got["absmax"] = (np.fmax.reduce(np.abs(ev), axis=1) if ev.shape[1]
                                     else np.full(len(df), np.nan))
                if figure is None:
                    from .envelope import MonitorEnvelope
                    figure = MonitorEnvelope()
                figure.add_arrays(t, ev, got["p_no_fault"], got["p_fault"], status,
                                  layout["chans"], layout["faults"])
            for k, v in got.items():
                parts.setdefault(k, []).append(v)
    except UnicodeDecodeError:
        raise InputError(f"{src}: not UTF-8 text; expected the results of 'fdi-expert monitor' "
                         "(CSV or Parquet)") from None
    except pd.errors.EmptyDataError:
        raise InputError(f"{src}: no header row; expected the results of 'fdi-expert monitor'"
                         ) from None
    except InputError:
        raise
    except (ValueError, OSError, pd.errors.ParserError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{src}: not a results table ({first})") from None
    if not parts or not parts["time"] or sum(x.size for x in parts["time"]) == 0:
        raise InputError(f"{src}: no rows")
    arrays: dict[str, Any] = {}
    for k in list(parts):                 # one column at a time: its parts freed as it is made
        arrays[k] = np.concatenate(parts.pop(k))
    absmax = arrays.pop("absmax", None)
    sized = ((arrays.pop("sized_rows"), arrays.pop("sized"), arrays.pop("sized_variant"),
              arrays.pop("sized_measured"))
             if "sized_rows" in arrays else None)
    second = ((arrays.pop("second_rows"), arrays.pop("second_sized_fault"),
               arrays.pop("second_sized"), arrays.pop("second_sized_variant"))
              if "second_rows" in arrays else None)
    if absmax is not None:
        arrays["evidence"] = np.empty((absmax.size, 0))
    sensors, conds = ((layout["sensors"], layout["conds"]) if evidence else ((), ()))
    res = MonitorResult(
        **arrays, faults=layout["faults"], sensor_faults=sensors, condition_faults=conds,
        channels=layout["chans"], episodes=(), changes=())
    res = _with_episodes(res)
    if figure is not None:
        figure.episodes = res.episodes
    return Results(res, origin_ts.isoformat() if origin_ts is not None else None, src,
                   figure=figure, absmax=absmax, sized=sized, second=second)


def _rows_again(results: Results, rows: list[int]) -> dict[int, tuple[np.ndarray,
                                                                      np.ndarray | None]]:
    """The evidence of ``rows`` (row numbers of the table) read again from the file."""
    r = results.result
    chans = r.channels
    out: dict[int, tuple[np.ndarray, np.ndarray | None]] = {}
    if not rows:
        return out
    want = np.asarray(rows)
    start = 0
    for df in _chunks(Path(results.source), results.source):
        stop = start + len(df)
        here = want[(want >= start) & (want < stop)]
        for i in here:
            row = df.iloc[int(i - start)]
            z = np.array([_num(row.get(f"z_{c}")) for c in chans])
            zw = (np.array([_num(row.get(f"zw_{c}")) for c in chans])
                  if any(f"zw_{c}" in df.columns for c in chans) else None)
            out[int(i)] = (z, zw)
        start = stop
        if start > want.max():
            break
    return out


def _num(v: Any) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        return float("nan")
    return x if math.isfinite(x) else float("nan")


def _arrays(df: Any, lines: np.ndarray, layout: dict[str, Any], src: str, t: np.ndarray,
            status: np.ndarray) -> dict[str, np.ndarray]:
    """The report's arrays of one frame of a results table (``lines``: its file lines)."""
    from ..io.series import column_numbers

    def numbers(col: str) -> np.ndarray:
        return column_numbers(df[col], src, col, lines)

    def probability(col: str) -> np.ndarray:
        """A probability column: NaN (undecided) or within [0, 1] (an edited or foreign cell
        such as p_F3 = 7 was drawn and summed as it stood)."""
        v = numbers(col)
        with np.errstate(invalid="ignore"):
            bad = np.flatnonzero((v < -1e-9) | (v > 1.0 + 1e-9))
        if bad.size:
            i = int(bad[0])
            raise InputError(f"{src}:{lines[i]}: column {col}: {v[i]:g} is not a probability; "
                             "expected a number from 0 to 1 (or an empty cell), as 'fdi-expert "
                             "monitor' writes it")
        return v

    def stack(cols: tuple[str, ...], prefix: str) -> np.ndarray:
        if not cols:
            return np.empty((len(df), 0))
        return np.column_stack([probability(prefix + c) if prefix == "p_" else
                                numbers(prefix + c) for c in cols])

    def text(col: str) -> np.ndarray:
        if col not in df.columns:
            return np.full(len(df), "", dtype=object)
        return labels(df[col])

    got = {"time": t, "status": status, "p_no_fault": probability("p_no_fault"),
           "p_fault": stack(layout["faults"], "p_"),
           "p_sensor": stack(layout["sensors"], "p_"),
           "p_condition": stack(layout["conds"], "p_"),
           "top_fault": text("top_fault"), "group": text("group"), "note": text("note"),
           "transient": nan0(numbers("transient") if "transient" in df.columns
                             else np.zeros(len(df))).astype(np.int8),
           "evidence": stack(layout["chans"], "z_")}
    if "p_mismatch" in df.columns:              # results written before it: None
        got["p_mismatch"] = probability("p_mismatch")
    # the fault in front is one of the table's own hypotheses (its p_ columns), or none
    known = {"", *layout["faults"], *layout["sensors"], *layout["conds"]}
    odd = [i for i, f in enumerate(got["top_fault"]) if f not in known]
    if odd:
        i = odd[0]
        raise InputError(f"{src}:{lines[i]}: column top_fault: {got['top_fault'][i]!r} is not "
                         f"a hypothesis of this table; expected one of its p_ columns' names "
                         f"({', '.join(sorted(known - {''}))}) or an empty cell")
    if "fault_groups" in df.columns:            # two faults at once in the network
        got["fault_groups"] = text("fault_groups")
    if layout["severity"]:
        got["severity"] = np.column_stack([numbers(c) for c in
                                           ("severity", "severity_low", "severity_high")])
        got["severity_variant"] = text("severity_variant")
        for c in MEASURED:
            got[c] = numbers(c) if c in df.columns else np.full(len(df), np.nan)
    if all(c in df.columns for c in SECOND[:4]):   # two faults at once: the second fault sized
        got["second_fault"] = text("second_fault")
        got["second_severity"] = np.column_stack(
            [numbers(c) if c in df.columns else np.full(len(df), np.nan)
             for c in ("second_severity", "second_severity_low", "second_severity_high")])
        got["second_variant"] = text("second_severity_variant")
    if layout["whole"]:
        got["evidence_whole"] = np.column_stack(
            [numbers(f"zw_{c}") if f"zw_{c}" in df.columns else np.full(len(df), np.nan)
             for c in layout["chans"]]) if layout["chans"] else np.empty((len(df), 0))
    return got


def _layout(df: Any, src: str) -> dict[str, Any]:
    """The columns of a results table (from its first rows): the faults, sensor and condition
    hypotheses and channels it has; the contract's columns must be there."""
    need = ["time", "status", "p_no_fault", "top_fault", "group"]
    missing = [c for c in need if c not in df.columns]
    if missing:
        from ..channels import CHANNELS
        hint = (" (this is a series of readings: run 'fdi-expert monitor' on it with --out "
                "RESULTS.csv, then report RESULTS.csv)"
                if "status" in missing and any(c in CHANNELS for c in df.columns) else "")
        raise InputError(f"{src}: column(s) {', '.join(missing)} missing; expected the results "
                         "of 'fdi-expert monitor' (time, status, p_no_fault, p_<fault>, "
                         f"top_fault, group, z_<channel>){hint}")
    pcols = [c for c in df.columns if c.startswith("p_") and c != "p_no_fault"]
    faults = tuple(c[2:] for c in pcols if re.fullmatch(r"p_F\d+", c))
    if not faults:
        raise InputError(f"{src}: no p_<fault> column; expected the results of "
                         "'fdi-expert monitor'")
    chans = tuple(c[2:] for c in df.columns if c.startswith("z_"))
    return {"faults": faults,
            "sensors": tuple(c[2:] for c in pcols if re.fullmatch(r"p_S\d+", c)),
            "conds": tuple(c[2:] for c in pcols if re.fullmatch(r"p_C\d+", c)),
            "chans": chans,
            # results written before the zw_ columns: none
            "whole": any(f"zw_{c}" in df.columns for c in chans),
            # results written before the severity columns: no trends
            "severity": all(c in df.columns for c in ("severity", "severity_low",
                                                        "severity_high"))}


GAP_FACTOR = MonitorSettings().gap_factor
KEEP_ACROSS_S = MonitorSettings().episode_gap_s + MonitorSettings().hold_off_s
"""An episode goes on across indeterminate rows of a stop or a gap this long (the monitor's
``episode_gap_s``, and its hold-off after the restart)."""


def _run_end(st: np.ndarray, i: int) -> int:
    """The last row of the run of ``st[i]``'s status that starts at row ``i``."""
    j = i
    while j + 1 < st.size and st[j + 1] == st[i]:
        j += 1
    return j


def _with_episodes(r: MonitorResult) -> MonitorResult:
    """Episodes as the status column shows them: each stretch of ``fault`` or ``anomaly``."""
    st = np.asarray(r.status)
    eps: list[Episode] = []
    n = st.size
    # a step longer than the monitor's gap (gap_factor median steps) ends an episode at its
    # last row, as the monitor ends it, not at the first row after the stop or the gap
    steps = np.diff(np.asarray(r.time, dtype=float))
    gap = GAP_FACTOR * float(np.median(steps)) if steps.size else math.inf
    i = 0
    while i < n:
        if st[i] not in ("fault", "anomaly"):
            i += 1
            continue
        j = _run_end(st, i)
        spans = [np.arange(i, j + 1)]
        # the monitor keeps an episode across a stop or a gap of at most episode_gap_s (its
        # rows indeterminate, then warming up): the same status after such rows goes on
        while True:
            k = j + 1
            while k < n and st[k] == "indeterminate":
                k += 1
            if not (j + 1 < k < n and st[k] == st[i]
                    and float(r.time[k]) - float(r.time[j]) <= KEEP_ACROSS_S):
                break
            j = _run_end(st, k)
            spans.append(np.arange(k, j + 1))
        end = (None if j == n - 1 else float(r.time[j]) if steps[j] > gap
               else float(r.time[j + 1]))
        rows = np.concatenate(spans)
        if st[i] == "fault":
            mean = np.nanmean(r.p_fault[rows], axis=0)
            k = int(np.nanargmax(mean)) if np.isfinite(mean).any() else 0
            f = r.faults[k]
            groups = [g for g in r.group[rows] if g]
            group = tuple(max(set(groups), key=groups.count).split()) if groups else (f,)
            if f not in group:
                group = (f,)
            cols = [r.faults.index(g) for g in group if g in r.faults]
            mistake = _mistake_of(r.note[rows])
            eps.append(Episode(float(r.time[i]), end, "fault", f, group,
                               float(np.nanmax(r.p_fault[rows, k])),
                               # the group's probability (a pair of two of its faults
                               # would count twice in the sum)
                               float(np.minimum(np.nanmax(np.nansum(r.p_fault[rows][:, cols],
                                                                    axis=1)), 1.0)),
                               units=mistake))
        else:
            chans: dict[str, str] = {}
            misfit = False
            for note in r.note[rows]:
                text = str(note)
                if text == MISMATCH_NOTE:
                    misfit = True
                elif text.startswith("unexplained: "):
                    for part in text[len("unexplained: "):].split(", "):
                        ch, _, d = part.rpartition(" ")
                        chans.setdefault(ch, d)
            mistake = _mistake_of(r.note[rows])
            eps.append(Episode(float(r.time[i]), end, "anomaly", channels=chans, units=mistake,
                               mismatch=misfit and not chans and not mistake))
        i = j + 1
    return dataclasses.replace(r, episodes=tuple(eps), fault_episodes=_group_episodes(r))


def _mistake_of(notes: np.ndarray) -> str:
    """The units mistake noted on most of an episode's rows ("" for none): the one most of
    them name (during a change of load a row of a kelvin log may read as °F or an offset)."""
    units: dict[str, int] = {}
    for note in notes:
        if what := units_of_note(str(note)):
            units[what] = units.get(what, 0) + 1
    if not units or sum(units.values()) * 2 < len(notes):
        return ""
    return max(units, key=lambda u: units[u])


def _group_episodes(r: MonitorResult) -> tuple[Episode, ...]:
    """With two faults at once in the network, each group's episodes as the results'
    ``fault_groups`` column shows them (the stretches where a group is listed), the fault
    named by its highest mean probability in the stretch; () without the column."""
    if r.fault_groups is None:
        return ()
    lab = np.asarray(r.fault_groups, dtype=object)
    names = sorted({g for x in lab if x for g in str(x).split(";")})
    out = []
    n = lab.size
    for name in names:
        group = tuple(name.split())
        cols = [r.faults.index(f) for f in group if f in r.faults]
        if not cols:
            continue
        on = np.array([name in str(x).split(";") for x in lab], dtype=bool)
        edges = np.flatnonzero(np.diff(np.r_[0, on.astype(np.int8), 0]))
        for a, b in zip(edges[::2], edges[1::2]):
            rows = slice(int(a), int(b))
            mean = np.nanmean(r.p_fault[rows][:, cols], axis=0)
            k = cols[int(np.nanargmax(mean))] if np.isfinite(mean).any() else cols[0]
            end = None if b == n else float(r.time[b])
            out.append(Episode(float(r.time[a]), end, "fault", r.faults[k], group,
                               float(np.nanmax(r.p_fault[rows, k])),
                               float(np.minimum(np.nanmax(np.nansum(r.p_fault[rows][:, cols],
                                                                    axis=1)), 1.0))))
    out.sort(key=lambda e: e.start)
    return tuple(out)


# -- the document -------------------------------------------------------------------------------

def _svg(fig: Any) -> str:
    """A matplotlib figure as inline SVG (text drawn as paths: no font needed)."""
    import matplotlib
    import matplotlib.pyplot as plt
    buf = io.StringIO()
    with matplotlib.rc_context({"svg.fonttype": "path", "svg.hashsalt": "fdi-expert"}):
        fig.savefig(buf, format="svg", metadata={"Date": None}, bbox_inches="tight")
    plt.close(fig)
    text = buf.getvalue()
    text = text[text.index("<svg"):]
    text = re.sub(r"<metadata>.*?</metadata>\s*", "", text, count=1, flags=re.S)   # RDF
    # scale with the page: the viewBox keeps the proportions
    return re.sub(r'<svg([^>]*?) width="[^"]*" height="[^"]*"', r'<svg\1 width="100%"', text,
                  count=1)


def _timeline(r: MonitorResult, origin: str | None) -> str:
    """The status timeline as a hand-made SVG strip (one rectangle per stretch)."""
    t = r.time
    t0, t1 = float(t[0]), float(t[-1]) if t.size > 1 else float(t[0]) + 1.0
    span = max(t1 - t0, 1e-9)
    W, H = 1000.0, 26.0
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {W:g} {H + 18:g}" '
             f'width="100%" role="img" aria-label="status timeline">']
    st = np.asarray(r.status)
    edges = np.flatnonzero(np.r_[True, st[1:] != st[:-1]])
    for a, b in zip(edges, np.r_[edges[1:], st.size]):
        x0 = (float(t[a]) - t0) / span * W
        x1 = ((float(t[b]) if b < st.size else t1) - t0) / span * W
        parts.append(f'<rect x="{x0:.2f}" y="0" width="{max(x1 - x0, 0.5):.2f}" height="{H:g}" '
                     f'fill="{STATUS_COLOURS[str(st[a])]}"><title>{html.escape(str(st[a]))}: '
                     f'{html.escape(format_time(float(t[a]), origin))}</title></rect>')
    for k in range(6):
        x = k / 5 * W
        tt = float(round(t0 + k / 5 * span))
        anchor = "start" if k == 0 else "end" if k == 5 else "middle"
        parts.append(f'<text x="{x:.1f}" y="{H + 14:g}" font-size="11" text-anchor="{anchor}" '
                     f'font-family="sans-serif">{html.escape(format_time(tt, origin))}</text>')
    parts.append("</svg>")
    return "".join(parts)


def strongest_row(r: MonitorResult, e: Episode, absmax: np.ndarray | None = None) -> int:
    """The episode's strongest row: its fault's most probable row, or (an anomaly) the row of
    the largest |z*| (``absmax``: each row's, when the evidence was not kept)."""
    t = r.time
    end = e.end if e.end is not None else float(t[-1]) + 1.0
    rows = np.flatnonzero((t >= e.start) & (t < end))
    if e.kind == "fault" and e.fault in r.faults:
        k = r.faults.index(e.fault)
        return int(rows[np.nanargmax(np.nan_to_num(r.p_fault[rows, k], nan=-1.0))])
    if absmax is None:
        absmax_rows = (np.nanmax(np.abs(r.evidence[rows]), axis=1) if r.evidence.size
                       else np.zeros(rows.size))
    else:
        absmax_rows = absmax[rows]
    return int(rows[np.nanargmax(np.nan_to_num(absmax_rows, nan=-1.0))])


def beyond(channels: tuple[str, ...], z: np.ndarray, threshold_z: float) -> list[str]:
    """The channels of a row's evidence beyond the threshold, with their direction."""
    out = []
    for c, ch in enumerate(channels):
        v = z[c]
        if math.isfinite(v) and abs(v) >= threshold_z:
            out.append(f"{ch} {'increase' if v > 0 else 'decrease'} (z* = {v:+.1f})")
    return out


def episode_evidence(r: MonitorResult, e: Episode, threshold_z: float
                     ) -> tuple[int, list[str]]:
    """(the episode's strongest row, the channels beyond the threshold there)."""
    i = strongest_row(r, e)
    return i, beyond(r.channels, r.evidence[i], threshold_z)


def row_at(results: Results, at: str | None) -> tuple[int, Episode | None]:
    """The row of a results table to troubleshoot from: with ``at`` (seconds as in the file,
    ``1054`` or ``1054 s``, or an ISO 8601 time) the strongest row of the episode that holds
    that time, or the row at (or just before) it when no episode does; without, the strongest
    row of the last episode. With two faults at once in the network, the strongest row of the
    alarm's fault episode that holds the time and started last. Returns (row, its episode or
    None)."""
    import pandas as pd
    r = results.result
    t = r.time

    def within(e: Episode, x: float) -> Episode:
        """With two faults at once, the fault episode of the alarm ``e`` that holds ``x`` and
        started last (its strongest row has every fault of the alarm there), else ``e``."""
        holding = [f for f in r.fault_episodes if f.start <= x and (f.end is None or x < f.end)
                   and f.start >= e.start]
        return max(holding, key=lambda f: f.start) if holding else e

    if at is None:
        if not r.episodes:
            raise InputError(f"{results.source}: no fault or anomaly episode; give --at TIME for "
                             "the row to troubleshoot from")
        e = r.episodes[-1]
        last = float(t[-1]) if e.end is None else float(e.end) - 1e-9
        return episode_evidence(r, within(e, last), 0.0)[0], e
    text = at.strip().removesuffix("s").strip()
    try:
        x = float(text)
    except ValueError:
        if not results.origin and float(t[0]) < EPOCH_MIN_S:
            try:
                pd.Timestamp(text)
            except (ValueError, TypeError):
                pass
            else:
                raise InputError(f"--at: {at!r} is an ISO 8601 time, but the times of "
                                 f"{results.source} are seconds: give --at in seconds "
                                 f"({format_time(float(t[0]))} to {format_time(float(t[-1]))})"
                                 ) from None
        try:
            stamp = pd.Timestamp(text)
            if stamp.tzinfo is None:
                stamp = stamp.tz_localize("UTC")
            x = (stamp - pd.Timestamp(results.origin)).total_seconds() if results.origin \
                else stamp.timestamp()
        except (ValueError, TypeError):
            raise InputError(f"--at: {at!r} is neither seconds nor an ISO 8601 time") from None
    if not math.isfinite(x):
        raise InputError(f"--at: {at!r} is not a time")
    if x > float(t[-1]):
        raise InputError(f"--at: {at} is after the last row of {results.source} "
                         f"({format_time(float(t[-1]), results.origin)})")
    for e in r.episodes:
        if e.start <= x and (e.end is None or x < e.end):
            return episode_evidence(r, within(e, x), 0.0)[0], e
    before = np.flatnonzero(t <= x)
    if before.size == 0:
        raise InputError(f"--at: {at} is before the first row of {results.source} "
                         f"({format_time(float(t[0]), results.origin)})")
    return int(before[-1]), None


def _monitor_slopes(dx: Any, time: np.ndarray) -> dict[str, float] | None:
    """The memberships' slopes the monitor's default settings read the rows with
    (:func:`fdi_expert.monitor.monitor_slopes`), None without a knowledge base."""
    if dx is None:
        return None
    from ..monitor.context import monitor_slopes
    return monitor_slopes(dx, time)


def _checks_at(dx: Any, channels: tuple[str, ...], z_row: np.ndarray,
               zw_row: np.ndarray | None, slope: dict[str, float] | None
               ) -> tuple[Any, ...]:
    """The next checks from the monitor's evidence at a row (``z_row``; ``zw_row`` the
    temperatures' with their shared part kept, or None), read with the memberships' slopes
    the monitor used (``slope``, :func:`_monitor_slopes`)."""
    if dx is None or not dx.kb.checks or not channels:
        return ()
    from ..monitor.memories import SHARED_MIX
    from ..reasoning.compiled import posterior

    def at_row(ev: np.ndarray) -> np.ndarray:
        out = np.full((1, len(dx.kb.channels)), np.nan)
        for c, ch in enumerate(dx.kb.channels):
            if ch in channels:
                out[0, c] = ev[channels.index(ch)]
        return out
    z = at_row(z_row)
    if not np.isfinite(z).any():
        return ()
    # the temperatures read as the monitor read them: with their shared part kept too
    alternative = (None if zw_row is None else (at_row(zw_row), np.full(z.shape, SHARED_MIX)))
    slopes = None if slope is None else np.array(
        [slope.get(ch, dx.kb.membership["slope"]) for ch in dx.kb.channels])
    ranked, _order = dx.advise(posterior(dx.net, dx.memberships(z, alternative, slope=slopes))
                               .reshape(-1))
    return ranked[:3]


CSS = """
body{font-family:sans-serif;margin:1.5em auto;max-width:1100px;color:#222;line-height:1.4}
h1{font-size:1.4em;margin-bottom:.2em}h2{font-size:1.15em;margin-top:1.6em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;width:100%;font-size:.9em}th,td{border:1px solid #ddd;padding:4px 6px;
text-align:left;vertical-align:top}th{background:#f3f3f3}.meta{color:#555;font-size:.9em}
.key span{display:inline-block;padding:1px 8px;margin-right:6px;color:#fff;border-radius:3px}
.fault{color:#b00}.anomaly{color:#246}.small{font-size:.85em;color:#444}ul{margin:.2em 0 .2em 1.2em;padding:0}
.warn{background:#fff3cd;border:1px solid #e0c060;padding:4px 8px}
"""


def build_html(results: Results, *, dx: Any = None, threshold_z: float = 1.5,
               title: str = "", warnings: tuple[str, ...] = ()) -> str:
    """The HTML document (a string) of a monitor's results; ``dx`` (a Diagnoser) names the
    faults and gives the next checks; ``warnings`` are shown under the title."""
    from .. import __version__
    from .plot import monitor_figure
    r, origin = results.result, results.origin
    names = {f.id: f.name for f in dx.kb.faults} if dx is not None else {}
    esc = html.escape
    def when(x: float) -> str:
        return format_time(x, origin)
    n = len(r)
    st = np.asarray(r.status)
    share = {s: float(np.mean(st == s)) for s in STATUS_COLOURS}
    title = title or f"fdi-expert report: {Path(results.source).name}"
    out = ['<!DOCTYPE html>\n<html xmlns="http://www.w3.org/1999/xhtml" lang="en"><head>'
           '<meta charset="utf-8"/>'
           f"<title>{esc(title)}</title><style>{CSS}</style></head><body>",
           f"<h1>{esc(title)}</h1>",
           f'<p class="meta">{n:,} rows from {esc(when(float(r.time[0])))} to '
           f"{esc(when(float(r.time[-1])))}; results file {esc(results.source)}"
           + (f"; knowledge base {esc(dx.kb.name)} ({esc(dx.kb.sha256[:12])}), model "
              f"{esc(dx.model.file.name)}" if dx is not None else "")
           + f"; fdi-expert {esc(__version__)}.</p>"]
    out += [f'<p class="warn"><b>Warning:</b> {esc(w)}</p>' for w in warnings]
    out.append("<h2>Status</h2><p class=\"key\">" + "".join(
        f'<span style="background:{c}">{esc(s)} {100 * share[s]:.1f} %</span>'
        for s, c in STATUS_COLOURS.items()) + "</p>")
    out.append(_timeline(r, origin))
    eps = r.episodes
    groups = {e.group for e in eps if e.kind == "fault" and len(e.group) > 1}
    out.append(f"<p>{len(eps)} episode(s): "
               f"{sum(e.kind == 'fault' for e in eps)} fault, "
               f"{sum(e.kind == 'anomaly' for e in eps)} anomaly."
               + "".join(f" Faults {esc(', '.join(g))} cannot be told apart by these sensors: "
                         "the report names the group, and the checks split it."
                         for g in sorted(groups)) + "</p>")
    out.append("<h2>Evidence and posteriors</h2>")
    fig = monitor_figure(results.figure.series() if results.figure is not None else r,
                         threshold_z=threshold_z, title="")
    out.append(_svg(fig))
    out.append('<p class="small">Top: the accumulated evidence z* of each channel (symmetric '
               "log scale; dashed lines: the symptom threshold). Bottom: the probability of no "
               "engine fault and of each fault. Shaded: episodes (red fault, blue anomaly); "
               "hatched: indeterminate (warming up, stopped, outside the identified range).</p>")
    out.append("<h2>Episodes</h2>")
    if not eps:
        out.append("<p>No fault or anomaly episode.</p>")
    else:
        out.append("<table><tr><th>#</th><th>from</th><th>to</th><th>duration</th>"
                   "<th>what</th><th>evidence at its strongest</th><th>next checks</th></tr>")
        strongest = [strongest_row(r, e, results.absmax) for e in eps]
        slope = _monitor_slopes(dx, r.time) if dx is not None and dx.kb.checks else None
        at_rows = results.evidence_rows(strongest)
        for k, (e, i) in enumerate(zip(eps, strongest), 1):
            end = e.end if e.end is not None else float(r.time[-1])
            z_row, zw_row = at_rows[i]
            ev = beyond(r.channels, z_row, threshold_z)
            if e.kind == "fault":
                if len(e.group) > 1:
                    what = (f'<span class="fault">{esc(", ".join(e.group))}</span> (cannot be '
                            f"told apart; most probable {esc(e.fault)} "
                            f"{esc(names.get(e.fault, ''))}), peak p(group) = "
                            f"{e.peak_group_probability:.2f}")
                else:
                    what = (f'<span class="fault">{esc(e.fault)} {esc(names.get(e.fault, ""))}'
                            f"</span>, peak p = {e.peak_probability:.2f}")
            elif e.units:
                what = (f'<span class="anomaly">likely units mistake ({esc(e.units)})</span>: '
                        "those readings excluded (check the logger's units and offsets)")
            elif e.mismatch:
                what = f'<span class="anomaly">{esc(MISMATCH_EPISODE)}</span>'
            else:
                chans = ", ".join(f"{c} {d}" for c, d in e.channels.items())
                what = (f'<span class="anomaly">unexplained anomaly</span> ({esc(chans)}): no '
                        "fault of the knowledge base explains it")
            units_only = bool(e.units) and e.kind == "anomaly"
            if e.units and e.kind == "fault":
                what += (f"; decided without the readings of a likely units mistake "
                         f"({esc(e.units)})")
            checks = [] if units_only else _checks_at(dx, r.channels, z_row, zw_row, slope)
            chk = (f"<li>the logger's units first ({esc(e.units)}): those readings are "
                   "excluded, and the engine is judged without them until they are mended; "
                   "then run the monitor again</li>" if e.units else "") + "".join(
                f"<li><b>{esc(a.check.name)}</b> [{esc(a.id)}], {a.check.minutes:g} min"
                f"{', engine stopped' if a.check.engine_stopped else ''}: "
                + (f"settles it with probability {a.p_settles:.2f}; "
                   if a.p_settles >= 0.005 and not already_settled(a) else "")
                + "; ".join(f"{esc(o.outcome)} (p {o.probability:.2f}) leaves "
                            f"{esc('no fault' if o.leading == 'no_fault' else o.leading)} "
                            f"{o.leading_probability:.2f}" for o in a.outcomes)
                + "</li>" for a in checks)
            out.append(f"<tr><td>{k}</td><td>{esc(when(e.start))}</td><td>"
                       f"{esc(when(e.end)) if e.end is not None else 'end of data'}</td>"
                       f"<td>{end - e.start:,.0f} s</td><td>{what}</td><td>"
                       + ("<ul>" + "".join(f"<li>{esc(x)}</li>" for x in ev) + "</ul>"
                          if ev else "none beyond the threshold alone")
                       + f" <span class=\"small\">(at {esc(when(float(r.time[i])))})</span></td>"
                       f"<td>{'<ol>' + chk + '</ol>' if chk else '-'}</td></tr>")
        out.append("</table>")
        if r.fault_episodes:             # two faults at once: each fault within the alarms
            out.append("<h3>Faults within the alarms</h3><p>The network holds two faults at "
                       "once: each fault (or group the sensors cannot split) has its own "
                       "episode within the alarms above.</p><table><tr><th>from</th><th>to"
                       "</th><th>duration</th><th>what</th></tr>")
            for e in r.fault_episodes:
                end = e.end if e.end is not None else float(r.time[-1])
                what = (f"{esc(', '.join(e.group))} (cannot be told apart; most probable "
                        f"{esc(e.fault)}), peak p(group) = {e.peak_group_probability:.2f}"
                        if len(e.group) > 1 else
                        f"{esc(e.fault)} {esc(names.get(e.fault, ''))}, peak p = "
                        f"{e.peak_probability:.2f}")
                out.append(f"<tr><td>{esc(when(e.start))}</td><td>"
                           f"{esc(when(e.end)) if e.end is not None else 'end of data'}</td>"
                           f"<td>{end - e.start:,.0f} s</td><td><span class=\"fault\">"
                           f"{what}</span></td></tr>")
            out.append("</table>")
        out.append('<p class="small">Next checks: ranked by the information each is expected '
                   "to give about the fault per minute of work, from the monitor's evidence at "
                   "the episode's strongest row; enter an outcome with "
                   "<code>fdi-expert diagnose SNAPSHOT --observe CHECK=OUTCOME</code> or walk "
                   "through them with <code>fdi-expert troubleshoot SNAPSHOT</code>.</p>")
    out += _trends(results, dx)
    indet = st == "indeterminate"
    if indet.any():
        notes: dict[str, int] = {}
        for x in r.note[indet]:
            notes[str(x) or "no reason given"] = notes.get(str(x) or "no reason given", 0) + 1
        out.append("<h2>Indeterminate rows</h2><ul>" + "".join(
            f"<li>{esc(k)}: {v:,} row(s)</li>" for k, v in sorted(notes.items(),
                                                                  key=lambda kv: -kv[1]))
                   + "</ul>")
    out.append("</body></html>\n")
    return "".join(out)


def history_of(results: Results) -> Any:
    """What ``prognose`` reads, from the results as read (None without the severity
    columns): the same as :func:`fdi_expert.prognosis.read_history` on the file, without
    reading it again."""
    from ..prognosis import history
    r = results.result
    severity, variant = r.severity, r.severity_variant
    measured = {c: getattr(r, c) for c in MEASURED if getattr(r, c) is not None}
    if results.sized is not None:
        rows, vals, var, got = results.sized
        severity = np.full((len(r), 3), np.nan)
        severity[rows] = vals
        variant = np.full(len(r), "", dtype=object)
        variant[rows] = var
        measured = {}
        for k, c in enumerate(MEASURED):
            measured[c] = np.full(len(r), np.nan)
            measured[c][rows] = got[:, k]
    if severity is None:
        return None
    t = r.time
    if results.origin is not None:
        import pandas as pd
        t = t + (pd.Timestamp(results.origin) - pd.Timestamp(0, tz="UTC")).total_seconds()
    second = None
    if r.second_fault is not None and r.second_severity is not None:
        second = (r.second_fault, r.second_severity, r.second_variant)
    elif results.second is not None:
        rows, f2, vals, var = results.second
        second = (np.full(len(r), "", dtype=object), np.full((len(r), 3), np.nan),
                  np.full(len(r), "", dtype=object))
        second[0][rows], second[1][rows], second[2][rows] = f2, vals, var
    return history(t, r.status, r.note, r.top_fault, severity, group=r.group, variant=variant,
                   source=results.source, second=second, measured=measured or None)


def _trends(results: Results, dx: Any) -> list[str]:
    """The trend section: each fault that trends (``prognose``), its severity against running
    hours, the limit and the forecast with its interval; nothing for results without the
    severity columns, or without a diagnoser (the limits are in its knowledge base)."""
    if dx is None:
        return []
    from ..prognosis import format_prognosis, prognose, trend_bins
    from .plot import trend_figure
    h = history_of(results)
    if h is None:
        return []                       # results written before the severity columns
    p = prognose(h, model=dx.model, kb=dx.kb)
    shown = [f for f in p["faults"] if f["trend"] == "rising" or f.get("over_limit")]
    out = ["<h2>Trends: how soon</h2>",
           "<pre>" + html.escape(format_prognosis(p)) + "</pre>"]
    if not shown:                       # said, not left out: nothing rises toward a limit
        return out + ['<p class="small">No fault rises toward its limit in these results '
                      "(the knowledge base's <code>limit</code>, <code>fdi-expert kb "
                      "limits</code>): nothing is due.</p>"]
    for f in shown:
        xb, yb = trend_bins(h, f["fault"], f.get("variant"), model=dx.model, kb=dx.kb)
        out.append(_svg(trend_figure(xb, yb, f, running_h=p["running_hours"])))
    out.append('<p class="small">Each fault\'s severity (the monitor sizes the leading fault '
               "once a minute, and with two faults at once in the network the second one "
               "with it) against running hours (where the trend is that of a measured "
               "indicator, <code>trend_of</code>: its readings, as the severity at which the "
               "model gives them), the trend projected to the severity at "
               "its limit (the knowledge base's <code>limit</code>, <code>fdi-expert kb "
               "limits</code>), and the running hours left with their interval; "
               "<code>fdi-expert prognose</code> gives the same.</p>")
    return out


DECIDED_TOLERANCE = 0.005
"""How far a probability recomputed from a row's evidence (of no engine fault, of each fault)
may be from the one the results give before they are said to be another knowledge base's or
model's. Read with the knowledge base and model that decided them, a row's probabilities come
back to within the float32 rounding of its evidence (1e-6); read with a knowledge base built
on another engine's model, the bench's rows differ by up to 0.03."""
DECIDED_ROWS = 60
"""Rows :func:`decided_elsewhere` reads again besides the episodes' strongest."""


def decided_elsewhere(results: Results, dx: Any, rows: list[int] | None = None) -> str | None:
    """A warning when the results were not decided with ``dx``'s knowledge base (and model),
    else None: at the episodes' strongest rows and :data:`DECIDED_ROWS` others spread over
    the run (``rows``: those), the probabilities of no engine fault and of each fault
    recomputed from the monitor's evidence, as ``troubleshoot --results`` reads a row, differ
    from the results' by more than :data:`DECIDED_TOLERANCE`. A results file does not name
    the knowledge base it was decided with; its rows tell."""
    from ..monitor.memories import SHARED_MIX
    r = results.result
    p0 = np.asarray(r.p_no_fault, dtype=float)
    if rows is None:
        ok = np.flatnonzero(np.isfinite(p0))
        spread = ok[np.linspace(0, ok.size - 1, min(ok.size, DECIDED_ROWS)).astype(int)] \
            if ok.size else ok
        rows = sorted({strongest_row(r, e, results.absmax) for e in r.episodes}
                      | {int(i) for i in spread})
    rows = [i for i in rows if np.isfinite(p0[i])]
    slope = _monitor_slopes(dx, r.time) if rows else None
    worst: tuple[float, int, str, float, float] | None = None
    for i, (z_row, zw_row) in (results.evidence_rows(rows).items() if rows else ()):
        ev = {ch: float(v) for ch, v in zip(r.channels, z_row)}
        if not np.isfinite(list(ev.values())).any():
            continue
        whole = (None if zw_row is None else
                 {ch: float(v) for ch, v in zip(r.channels, zw_row)})
        d, _ = dx.assess_evidence(ev, whole=whole, whole_weight=SHARED_MIX, slope=slope)
        again = {"no engine fault": float(d.p_no_fault),
                 **{x.fault: float(x.probability) for x in d.ranking}}
        given = {"no engine fault": float(p0[i]),
                 **{f: float(r.p_fault[i, k]) for k, f in enumerate(r.faults)}}
        for what, p in given.items():
            if not np.isfinite(p):
                continue
            diff = abs(again.get(what, 0.0) - p)
            if worst is None or diff > worst[0]:
                worst = (diff, i, what, p, again.get(what, 0.0))
    if worst is None or worst[0] <= DECIDED_TOLERANCE:
        return None
    _, i, what, p, q = worst
    return (f"{results.source}: these results were decided with another knowledge base or "
            f"model than {dx.kb.name} ({dx.kb.sha256[:12]}) and {dx.model.file.name}: at "
            f"{format_time(float(r.time[i]), results.origin)} the results give p({what}) "
            f"{p:.3f}, their evidence read with these {q:.3f}; give --model and --kb as the "
            "monitor had them (the next checks and trends here are this knowledge base's)")


def write_html(results: Results, path: str | Path, **kwargs: Any) -> None:
    """Write :func:`build_html` atomically."""
    from ..core.files import atomic_write_text
    atomic_write_text(Path(path), build_html(results, **kwargs))
