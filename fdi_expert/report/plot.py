"""The monitor's figure: accumulated evidence and posteriors over time (paper Fig. 6-9)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..faults import CATALOGUE

PLOT_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")   # also in cli/monitor.py (kept light)

# 11 distinct colours (tab10 has 10: two channels would share one)
CHANNEL_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                   "#7f7f7f", "#bcbd22", "#17becf", "#000080", "#808000", "#800000")
FAULT_STYLES = {k.id: (k.colour, k.line) for k in CATALOGUE}


def _spans(mask: np.ndarray, t: np.ndarray) -> list[tuple[float, float]]:
    if not mask.any():
        return []
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(int), 0]))
    return [(float(t[a]), float(t[min(b, t.size - 1)])) for a, b in zip(edges[::2], edges[1::2])]


def monitor_figure(result: Any, *, threshold_z: float, title: str = "") -> Any:
    """The figure (matplotlib) of a MonitorResult: evidence per channel with its thresholds
    (symmetric log scale, labelled), posteriors of every fault (the members of an ambiguity
    group drawn so that none hides another), episodes shaded with their fault or group,
    indeterminate stretches hatched, legends beside the plots."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch
    from matplotlib.ticker import SymmetricalLogLocator

    t = result.time
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(12, 7.5), sharex=True)
    for c, ch in enumerate(result.channels):
        a1.plot(t, result.evidence[:, c], lw=0.8, color=CHANNEL_COLOURS[c % len(CHANNEL_COLOURS)],
                label=ch)
    for th in (threshold_z, -threshold_z):
        a1.axhline(th, color="k", ls="--", lw=0.8)
    lin = max(2 * threshold_z, 1.0)
    a1.set_yscale("symlog", linthresh=lin)
    a1.yaxis.set_major_locator(SymmetricalLogLocator(linthresh=lin, base=10))
    a1.yaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _p: f"{v:g}"))
    a1.set_ylabel("accumulated evidence z*\n(symlog; dashed: symptom threshold)")
    a1.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), title="channel",
              title_fontsize=8)
    a2.plot(t, result.p_no_fault, color="k", lw=1.4, label="no engine fault")
    # the members of an ambiguity group often have equal posteriors: drawn as nested lines
    # (the first widest, underneath) so that each stays visible where they coincide
    place: dict[str, tuple[int, int]] = {}
    for e in result.episodes:
        if e.kind == "fault" and len(e.group) > 1:
            for pos, g in enumerate(e.group):
                place.setdefault(g, (pos, len(e.group)))
    for k, f in enumerate(result.faults):
        colour, ls = FAULT_STYLES.get(f, (None, "-"))
        if f in place:
            pos, size = place[f]
            a2.plot(t, result.p_fault[:, k], lw=1.0 + 1.6 * (size - 1 - pos), ls="-",
                    color=colour, zorder=2 + pos, solid_capstyle="butt",
                    label=f"{f} (group {'/'.join(e for e in place if place[e][1] == size)})")
        else:
            a2.plot(t, result.p_fault[:, k], lw=1.3 if ls != "-" else 1.0, ls=ls, color=colour,
                    label=f)
    handles: list[Any] = []
    first = float(t[0]) if len(t) else 0.0
    for e in result.episodes:
        end = e.end if e.end is not None else float(t[-1])
        # an episode begun before these rows (a resumed run's): shaded from its first row
        start = max(e.start, first)
        colour = "#f4a582" if e.kind == "fault" else "#92c5de"
        for ax in (a1, a2):
            ax.axvspan(start, end, color=colour, alpha=0.25, lw=0)
        label = (f"{e.kind}: {', '.join(e.group)}" if e.kind == "fault" and len(e.group) > 1 else
                 f"{e.kind}: {e.fault}" if e.kind == "fault" else
                 f"units mistake ({e.units})" if e.units else
                 "fits no hypothesis" if e.mismatch else "unexplained anomaly")
        if e.start < first:
            label += f" (since {e.start:g} s, before these rows)"
        a2.text(start, 1.03, label, fontsize=7, va="bottom", ha="left", clip_on=False)
    indet = np.asarray(result.status) == "indeterminate"
    for a, b in _spans(indet, t):
        for ax in (a1, a2):
            ax.axvspan(a, b, facecolor="none", edgecolor="#999999", hatch="///", lw=0)
    handles = [Patch(color="#f4a582", alpha=0.4, label="fault episode"),
               Patch(color="#92c5de", alpha=0.4, label="anomaly episode"),
               Patch(facecolor="none", edgecolor="#999999", hatch="///", label="indeterminate")]
    a2.set_ylim(-0.02, 1.02)
    a2.set_ylabel("posterior probability")
    a2.set_xlabel("time (s)")
    leg = a2.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), title="hypothesis",
                    title_fontsize=8)
    a2.add_artist(leg)
    a2.legend(handles=handles, fontsize=7, loc="lower left", bbox_to_anchor=(1.01, 0.0))
    if title:
        a1.set_title(title)
    fig.tight_layout()
    return fig


def plot(result: Any, path: str | Path, *, threshold_z: float, title: str = "") -> None:
    """Write the monitor's figure to ``path`` (PNG, PDF, SVG or JPEG), atomically."""
    import matplotlib.pyplot as plt

    from ..core.files import atomic_path
    fig = monitor_figure(result, threshold_z=threshold_z, title=title)
    try:
        with atomic_path(path, suffix=Path(path).suffix or ".png") as tmp:
            fig.savefig(tmp, dpi=110)
    finally:
        plt.close(fig)


def trend_figure(xb: np.ndarray, yb: np.ndarray, prog: dict[str, Any], *,
                 running_h: float) -> Any:
    """A fault's trend (the prognosis of :func:`fdi_expert.prognosis.prognose_fault`): the
    severity of each running-hour bin, the fitted line projected to the severity at the limit
    (a horizontal line), and the running hours left with their interval (a bar on it)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 3.2))
    colour = FAULT_STYLES.get(prog["fault"], ("#333333", "-"))[0]
    what = ("severity (1 running-hour medians)" if not prog.get("trend_of") else
            f"{prog['indicator']['name']} read, as severity (1 running-hour medians)"
            if prog.get("indicator") else "readings, as severity (1 running-hour medians)")
    ax.plot(xb, 100 * yb, ".", ms=3, color=colour, label=what)
    line, lim = prog.get("line"), prog.get("limit_in_running_hours")
    s_lim = prog.get("severity_at_limit")
    end = running_h
    if lim is not None and not prog.get("over_limit"):
        end = running_h + (lim["high"] if lim["high"] is not None else 2 * lim["estimate"])
    if line is not None:
        xs = np.array([float(xb[0]) if xb.size else 0.0, end])
        ax.plot(xs, 100 * (line["intercept"] + line["slope"] * xs), "-", color="#444444",
                lw=1, label="trend (Theil-Sen), projected")
    if s_lim is not None:
        ax.axhline(100 * s_lim, color="#b00000", ls="--", lw=1, label="limit")
        if lim is not None:
            lo = running_h + lim["low"]
            hi = running_h + (lim["high"] if lim["high"] is not None else 2 * lim["estimate"])
            ax.plot([lo, hi], [100 * s_lim] * 2, "-", color="#b00000", lw=5, alpha=0.4,
                    label=f"limit reached ({100 * lim['level']:g} % interval)")
            ax.plot([running_h + lim["estimate"]], [100 * s_lim], "o", color="#b00000")
    ax.axvline(running_h, color="#888888", lw=0.8)
    unit = prog["severity"]["unit"].removeprefix("fraction of ")
    ax.set_xlabel("running hours")
    ax.set_ylabel(f"% of {unit}" if len(unit) < 30 else "severity, %")
    ax.set_title(f"{prog['fault']} {prog['name']}: {unit}", fontsize=10)
    ax.legend(loc="upper left", fontsize=8, frameon=False)
    ax.grid(alpha=0.3)
    return fig

