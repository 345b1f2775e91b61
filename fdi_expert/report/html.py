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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..monitor.result import Episode, MonitorResult, format_time
from .text import already_settled

STATUS_COLOURS = {"normal": "#4daf4a", "fault": "#e41a1c", "anomaly": "#377eb8",
                  "indeterminate": "#bdbdbd"}


@dataclass(frozen=True, slots=True)
class Results:
    """A monitor results table read back: the result, the time origin of ISO times."""

    result: MonitorResult
    origin: str | None
    source: str


def read_results(path: str | Path) -> Results:
    """The results file of ``fdi-expert monitor`` (CSV or Parquet), checked: the contract's
    columns (time, status, p_no_fault, p_<fault>, top_fault, group, z_<channel>) must be there.
    """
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
    try:
        if src.lower().endswith(".parquet"):
            df = pd.read_parquet(p)
        else:
            df = pd.read_csv(p, dtype={"status": str, "top_fault": str, "group": str,
                                       "note": str}, keep_default_na=False,
                             na_values=[""], low_memory=False)
    except UnicodeDecodeError:
        raise InputError(f"{src}: not UTF-8 text; expected the results of 'fdi-expert monitor' "
                         "(CSV or Parquet)") from None
    except pd.errors.EmptyDataError:
        raise InputError(f"{src}: no header row; expected the results of 'fdi-expert monitor'"
                         ) from None
    except (ValueError, OSError, pd.errors.ParserError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{src}: not a results table ({first})") from None
    need = ["time", "status", "p_no_fault", "top_fault", "group"]
    missing = [c for c in need if c not in df.columns]
    if missing:
        raise InputError(f"{src}: column(s) {', '.join(missing)} missing; expected the results "
                         "of 'fdi-expert monitor' (time, status, p_no_fault, p_<fault>, "
                         "top_fault, group, z_<channel>)")
    if len(df) == 0:
        raise InputError(f"{src}: no rows")
    status = df["status"].fillna("").astype(str).to_numpy()
    bad = ~np.isin(status, list(STATUS_COLOURS))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f"{src}:{i + 2}: status {status[i]!r}; expected one of "
                         f"{', '.join(STATUS_COLOURS)}")
    origin = None
    tcol = df["time"]
    if pd.api.types.is_numeric_dtype(tcol):
        t = tcol.to_numpy(dtype=float)
    else:
        stamps = pd.to_datetime(tcol, utc=True, errors="coerce", format="ISO8601")
        if stamps.isna().any():
            i = int(np.flatnonzero(stamps.isna().to_numpy())[0])
            raise InputError(f"{src}:{i + 2}: time {tcol.iloc[i]!r} is neither seconds nor an "
                             "ISO 8601 time")
        origin = stamps.iloc[0].isoformat()
        t = (stamps - stamps.iloc[0]).dt.total_seconds().to_numpy()
    if not np.all(np.isfinite(t)):
        i = int(np.flatnonzero(~np.isfinite(t))[0])
        raise InputError(f"{src}:{i + 2}: time is not a number")

    from ..io.series import column_numbers
    lines = 2 + np.arange(len(df))

    def numbers(col: str) -> np.ndarray:
        return column_numbers(df[col], src, col, lines)

    pcols = [c for c in df.columns if c.startswith("p_") and c != "p_no_fault"]
    faults = tuple(c[2:] for c in pcols if re.fullmatch(r"p_F\d+", c))
    sensors = tuple(c[2:] for c in pcols if re.fullmatch(r"p_S\d+", c))
    conds = tuple(c[2:] for c in pcols if re.fullmatch(r"p_C\d+", c))
    chans = tuple(c[2:] for c in df.columns if c.startswith("z_"))
    if not faults:
        raise InputError(f"{src}: no p_<fault> column; expected the results of "
                         "'fdi-expert monitor'")

    def stack(cols: tuple[str, ...], prefix: str) -> np.ndarray:
        if not cols:
            return np.empty((len(df), 0))
        return np.column_stack([numbers(prefix + c) for c in cols])

    def text(col: str) -> np.ndarray:
        return (df[col].fillna("").astype(str).to_numpy(dtype=object) if col in df.columns
                else np.full(len(df), "", dtype=object))
    whole = None
    if any(f"zw_{c}" in df.columns for c in chans):    # results written before them: none
        whole = np.column_stack([numbers(f"zw_{c}") if f"zw_{c}" in df.columns
                                 else np.full(len(df), np.nan) for c in chans]) \
            if chans else np.empty((len(df), 0))
    res = MonitorResult(
        time=t, status=status.astype(object), p_no_fault=numbers("p_no_fault"),
        p_fault=stack(faults, "p_"), p_sensor=stack(sensors, "p_"),
        p_condition=stack(conds, "p_"), faults=faults, sensor_faults=sensors,
        condition_faults=conds, top_fault=text("top_fault"), group=text("group"),
        note=text("note"), transient=numbers("transient") if "transient" in df.columns
        else np.zeros(len(df)), evidence=stack(chans, "z_"), channels=chans,
        episodes=(), changes=(), evidence_whole=whole)
    return Results(_with_episodes(res), origin, src)


def _with_episodes(r: MonitorResult) -> MonitorResult:
    """Episodes as the status column shows them: each stretch of ``fault`` or ``anomaly``."""
    st = np.asarray(r.status)
    eps: list[Episode] = []
    n = st.size
    i = 0
    while i < n:
        if st[i] not in ("fault", "anomaly"):
            i += 1
            continue
        j = i
        while j + 1 < n and st[j + 1] == st[i]:
            j += 1
        end = None if j == n - 1 else float(r.time[j + 1])
        rows = slice(i, j + 1)
        if st[i] == "fault":
            mean = np.nanmean(r.p_fault[rows], axis=0)
            k = int(np.nanargmax(mean)) if np.isfinite(mean).any() else 0
            f = r.faults[k]
            groups = [g for g in r.group[rows] if g]
            group = tuple(max(set(groups), key=groups.count).split()) if groups else (f,)
            if f not in group:
                group = (f,)
            cols = [r.faults.index(g) for g in group if g in r.faults]
            eps.append(Episode(float(r.time[i]), end, "fault", f, group,
                               float(np.nanmax(r.p_fault[rows, k])),
                               float(np.nanmax(np.nansum(r.p_fault[rows][:, cols], axis=1)))))
        else:
            chans: dict[str, str] = {}
            for note in r.note[rows]:
                if str(note).startswith("unexplained: "):
                    for part in str(note)[len("unexplained: "):].split(", "):
                        ch, _, d = part.rpartition(" ")
                        chans.setdefault(ch, d)
            eps.append(Episode(float(r.time[i]), end, "anomaly", channels=chans))
        i = j + 1
    return dataclasses.replace(r, episodes=tuple(eps))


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


def episode_evidence(r: MonitorResult, e: Episode, threshold_z: float
                     ) -> tuple[int, list[str]]:
    """(the episode's strongest row, the channels beyond the threshold there)."""
    t = r.time
    end = e.end if e.end is not None else float(t[-1]) + 1.0
    rows = np.flatnonzero((t >= e.start) & (t < end))
    if e.kind == "fault" and e.fault in r.faults:
        k = r.faults.index(e.fault)
        i = int(rows[np.nanargmax(np.nan_to_num(r.p_fault[rows, k], nan=-1.0))])
    else:
        i = int(rows[np.nanargmax(np.nan_to_num(np.nanmax(np.abs(r.evidence[rows]), axis=1)
                                                if r.evidence.size else np.zeros(rows.size),
                                                nan=-1.0))])
    out = []
    for c, ch in enumerate(r.channels):
        z = r.evidence[i, c]
        if math.isfinite(z) and abs(z) >= threshold_z:
            out.append(f"{ch} {'increase' if z > 0 else 'decrease'} (z* = {z:+.1f})")
    return i, out


def row_at(results: Results, at: str | None) -> tuple[int, Episode | None]:
    """The row of a results table to troubleshoot from: with ``at`` (seconds as in the file,
    ``1054`` or ``1054 s``, or an ISO 8601 time) the strongest row of the episode that holds
    that time, or the row at (or just before) it when no episode does; without, the strongest
    row of the last episode. Returns (row, its episode or None)."""
    import pandas as pd
    r = results.result
    t = r.time
    if at is None:
        if not r.episodes:
            raise InputError(f"{results.source}: no fault or anomaly episode; give --at TIME for "
                             "the row to troubleshoot from")
        e = r.episodes[-1]
        return episode_evidence(r, e, 0.0)[0], e
    text = at.strip().removesuffix("s").strip()
    try:
        x = float(text)
    except ValueError:
        try:
            stamp = pd.Timestamp(text)
            if stamp.tzinfo is None:
                stamp = stamp.tz_localize("UTC")
            x = (stamp - pd.Timestamp(results.origin)).total_seconds() if results.origin \
                else stamp.timestamp()
        except (ValueError, TypeError):
            raise InputError(f"--at: {at!r} is neither seconds nor an ISO 8601 time") from None
    for e in r.episodes:
        if e.start <= x and (e.end is None or x < e.end):
            return episode_evidence(r, e, 0.0)[0], e
    before = np.flatnonzero(t <= x)
    if before.size == 0:
        raise InputError(f"--at: {at} is before the first row of {results.source} "
                         f"({format_time(float(t[0]), results.origin)})")
    return int(before[-1]), None


def _checks_at(dx: Any, r: MonitorResult, i: int) -> tuple[Any, ...]:
    """The next checks from the monitor's evidence at row ``i``."""
    if dx is None or not dx.kb.checks or not r.channels:
        return ()
    from ..monitor.memories import SHARED_MIX
    from ..reasoning.compiled import posterior

    def at_row(ev: np.ndarray) -> np.ndarray:
        out = np.full((1, len(dx.kb.channels)), np.nan)
        for c, ch in enumerate(dx.kb.channels):
            if ch in r.channels:
                out[0, c] = ev[i, r.channels.index(ch)]
        return out
    z = at_row(r.evidence)
    if not np.isfinite(z).any():
        return ()
    # the temperatures read as the monitor read them: with their shared part kept too
    alternative = (None if r.evidence_whole is None else
                   (at_row(r.evidence_whole), np.full(z.shape, SHARED_MIX)))
    ranked, _order = dx.advise(posterior(dx.net, dx.memberships(z, alternative)).reshape(-1))
    return ranked[:3]


CSS = """
body{font-family:sans-serif;margin:1.5em auto;max-width:1100px;color:#222;line-height:1.4}
h1{font-size:1.4em;margin-bottom:.2em}h2{font-size:1.15em;margin-top:1.6em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;width:100%;font-size:.9em}th,td{border:1px solid #ddd;padding:4px 6px;
text-align:left;vertical-align:top}th{background:#f3f3f3}.meta{color:#555;font-size:.9em}
.key span{display:inline-block;padding:1px 8px;margin-right:6px;color:#fff;border-radius:3px}
.fault{color:#b00}.anomaly{color:#246}.small{font-size:.85em;color:#444}ul{margin:.2em 0 .2em 1.2em;padding:0}
"""


def build_html(results: Results, *, dx: Any = None, threshold_z: float = 1.5,
               title: str = "") -> str:
    """The HTML document (a string) of a monitor's results; ``dx`` (a Diagnoser) names the
    faults and gives the next checks."""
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
    out.append("<h2>Status</h2><p class=\"key\">" + "".join(
        f'<span style="background:{c}">{esc(s)} {100 * share[s]:.1f} %</span>'
        for s, c in STATUS_COLOURS.items()) + "</p>")
    out.append(_timeline(r, origin))
    eps = r.episodes
    groups = {e.group for e in eps if e.kind == "fault" and len(e.group) > 1}
    out.append(f"<p>{len(eps)} episode(s): "
               f"{sum(e.kind == 'fault' for e in eps)} fault, "
               f"{sum(e.kind == 'anomaly' for e in eps)} unexplained anomaly."
               + "".join(f" Faults {esc(', '.join(g))} cannot be told apart by these sensors: "
                         "the report names the group, and the checks split it."
                         for g in sorted(groups)) + "</p>")
    out.append("<h2>Evidence and posteriors</h2>")
    fig = monitor_figure(r, threshold_z=threshold_z, title="")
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
        for k, e in enumerate(eps, 1):
            end = e.end if e.end is not None else float(r.time[-1])
            i, ev = episode_evidence(r, e, threshold_z)
            if e.kind == "fault":
                if len(e.group) > 1:
                    what = (f'<span class="fault">{esc(", ".join(e.group))}</span> (cannot be '
                            f"told apart; most probable {esc(e.fault)} "
                            f"{esc(names.get(e.fault, ''))}), peak p(group) = "
                            f"{e.peak_group_probability:.2f}")
                else:
                    what = (f'<span class="fault">{esc(e.fault)} {esc(names.get(e.fault, ""))}'
                            f"</span>, peak p = {e.peak_probability:.2f}")
            else:
                chans = ", ".join(f"{c} {d}" for c, d in e.channels.items())
                what = (f'<span class="anomaly">unexplained anomaly</span> ({esc(chans)}): no '
                        "fault of the knowledge base explains it")
            checks = _checks_at(dx, r, i)
            chk = "".join(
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


def _trends(results: Results, dx: Any) -> list[str]:
    """The trend section: each fault that trends (``prognose``), its severity against running
    hours, the limit and the forecast with its interval; nothing for results without the
    severity columns, or without a diagnoser (the limits are in its knowledge base)."""
    if dx is None:
        return []
    from ..errors import InputError
    from ..prognosis import format_prognosis, prognose, read_history, trend_bins
    from .plot import trend_figure
    try:
        h = read_history(results.source)
    except InputError:
        return []                       # results written before the severity columns
    p = prognose(h, model=dx.model, kb=dx.kb)
    shown = [f for f in p["faults"] if f["trend"] == "rising" or f.get("over_limit")]
    if not shown:
        return []
    out = ["<h2>Trends: how soon</h2>",
           "<pre>" + html.escape(format_prognosis(p)) + "</pre>"]
    for f in shown:
        xb, yb = trend_bins(h, f["fault"], f.get("variant"))
        out.append(_svg(trend_figure(xb, yb, f, running_h=p["running_hours"])))
    out.append('<p class="small">Each fault\'s severity (the monitor sizes the leading fault '
               "once a minute) against running hours, the trend projected to the severity at "
               "its limit (the knowledge base's <code>limit</code>, <code>fdi-expert kb "
               "limits</code>), and the running hours left with their interval; "
               "<code>fdi-expert prognose</code> gives the same.</p>")
    return out


def write_html(results: Results, path: str | Path, **kwargs: Any) -> None:
    """Write :func:`build_html` atomically."""
    from ..core.files import atomic_write_text
    atomic_write_text(Path(path), build_html(results, **kwargs))
