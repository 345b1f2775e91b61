"""The campaign report as text; with a second report, every figure with its change."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

Getter = Callable[[dict[str, Any]], Any]


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def delta_pct(before: float, after: float) -> str:
    """The change of a rate as printed, in percentage points: " (+0.1)" for 0.3 % -> 0.4 %
    (never "+0.0"), "" when both print the same.

    >>> delta_pct(0.003, 0.004), delta_pct(0.0031, 0.0034)
    (' (+0.1)', '')
    """
    d = round(100 * after, 1) - round(100 * before, 1)
    return f" ({d:+.1f})" if abs(d) >= 0.05 else ""


class _Figures:
    """Formats a figure of the report, with its change against the other report if any."""

    def __init__(self, against: dict[str, Any] | None):
        self.against = against

    def pct(self, rep: dict[str, Any], path: tuple[Any, ...]) -> str:
        v = _get(rep, path)
        s = _pct(v)
        if self.against is not None and v is not None:
            w = _get(self.against, path)
            if w is not None:
                s += delta_pct(w, v)
        return s

    def num(self, rep: dict[str, Any], path: tuple[Any, ...], fmt: str = "{:.0f}") -> str:
        v = _get(rep, path)
        s = "-" if v is None else fmt.format(v)
        if self.against is not None and v is not None:
            w = _get(self.against, path)
            if w is not None and fmt.format(v) != fmt.format(w):
                d = float(fmt.format(v)) - float(fmt.format(w))
                s += f" ({d:+g})"
        return s


def _get(rep: dict[str, Any] | None, path: tuple[Any, ...]) -> Any:
    cur: Any = rep
    for p in path:
        if isinstance(cur, list):
            cur = cur[p] if isinstance(p, int) and p < len(cur) else None
        elif isinstance(cur, dict):
            cur = cur.get(p)
        else:
            return None
        if cur is None:
            return None
    return cur


def format_report(r: dict[str, Any], *, against: dict[str, Any] | None = None) -> str:
    """The campaign report as text; with ``against``, each figure with its change in points."""
    F = _Figures(against)
    lines = [f"campaign {r['campaign']} (seed {r['seed']})"]
    for i, cfg in enumerate(r["configurations"]):
        base: tuple[Any, ...] = ("configurations", i)
        lines.append("")
        lines.append(f"== engine '{cfg['truth']}'"
                     + (", model identified on its own healthy data" if cfg["identified"] else "")
                     + (", with the charge-air channels" if cfg["charge_air"] else
                        ", without the charge-air channels" if cfg["identified"] else ""))
        ident = cfg.get("identification")
        if ident:
            lines.append(f"identification: {ident['rows']} rows, {ident['regions']} operating "
                         "regions; held-out RMS physical -> corrected (noise, model error):")
            for ch, f in ident["channels"].items():
                if ch == "fuel_filter_dp":
                    continue
                how = f"degree {f['degree']}" if f["degree"] >= 0 else "no correction"
                lines.append(f"  {ch:28s} {f['rms_physical']:8.3g} -> {f['rms_corrected']:8.3g}"
                             f"  ({how}, noise {f['noise']:.3g}, model error "
                             f"{f['model_error']:.3g})")
        if "snapshots" in cfg:
            lines += _snapshots(F, r, base + ("snapshots",), cfg["snapshots"])
        if cfg.get("troubleshooting", {}).get("cases"):
            t = cfg["troubleshooting"]
            lines.append(f"troubleshooting, {t['cases']} flagged snapshots ({t['by_kind']['engine']} "
                         f"engine faults, {t['by_kind']['sensor']} drifts), confirmed at "
                         f"{t['stop_at']:g}: mean minutes (checks) of a session, minutes when "
                         "confirmed, share confirmed")
            for name in ("recommended", "fixed", "random"):
                p = base + ("troubleshooting", "policies", name)
                lines.append(f"  {name:12s} {F.num(r, p + ('mean_minutes',), '{:.0f}')} min "
                             f"({F.num(r, p + ('mean_checks',), '{:.1f}')} checks), "
                             f"{F.num(r, p + ('mean_minutes_confirmed',), '{:.0f}')} min when "
                             "confirmed, confirmed "
                             f"{F.pct(r, p + ('confirmed',))}, misled on the way "
                             f"{F.pct(r, p + ('misled',))}")
        if "series" in cfg:
            lines += _series(F, r, base + ("series",), cfg["series"])
        for key, what in (("holds", "holds"), ("voyage", "voyage")):
            if key in cfg:
                s = cfg[key]
                extra = (f" at {s['points']} operating points" if key == "holds" else
                         f" with the intake air drifting +-{s['intake_drift_K']:g} K")
                lines.append(f"monitor, {s['hours']:.1f} h of healthy {what}{extra}: in fault "
                             f"{F.pct(r, base + (key, 'time_in_fault'))} of the time, anomaly "
                             f"{F.pct(r, base + (key, 'time_in_anomaly'))}, false episodes "
                             f"{F.num(r, base + (key, 'false_episodes'))} "
                             f"({F.num(r, base + (key, 'false_episodes_per_hour'), '{:.2f}')}/h)")
        if "bench" in cfg:
            b = cfg["bench"]
            lines.append(f"bench replay: {F.num(r, base + ('bench', 'alarm_rows_healthy'))} alarm "
                         "row(s) in the healthy stretches")
            for j, f in enumerate(b["faults"]):
                p = base + ("bench", "faults", j)
                end = ""
                if "episode_end_after_s" in f:
                    end = (f", episode ends {F.num(r, p + ('episode_end_after_s',))} s after "
                           "its removal")
                lines.append(f"  {f['fault']} {100 * f['severity']:g} % from {f['onset_s']:g} s:"
                             f" found after {F.num(r, p + ('found_after_s',))} s{end}")
            for name, f in cfg.get("bench_alone", {}).items():
                p = base + ("bench_alone", name)
                if name == "power_drop":
                    lines.append(f"  power 5 % low alone: reported after "
                                 f"{F.num(r, p + ('reported_after_s',))} s (status at the end: "
                                 f"{f['status']})")
                else:
                    lines.append(f"  {name} {100 * f['severity']:g} % alone: found after "
                                 f"{F.num(r, p + ('found_after_s',))} s")
    return "\n".join(lines)


def _snapshots(F: _Figures, r: dict[str, Any], p: tuple[Any, ...], s: dict[str, Any]) -> list[str]:
    out = [f"snapshots: {s['healthy']} healthy, {s['faulty']} faulty",
           f"  false alarms {F.pct(r, p + ('false_alarm_rate',))}   detection "
           f"{F.pct(r, p + ('detection_rate',))}   isolation {F.pct(r, p + ('isolation_accuracy',))}"
           f"   healthy reported as anomaly {F.pct(r, p + ('anomaly_rate_healthy',))}"]
    if s.get("per_intake_offset") and len(s["per_intake_offset"]) > 1:
        out.append("  false alarms by intake air offset from identification: " + ", ".join(
            f"{k} K {F.pct(r, p + ('per_intake_offset', k, 'false_alarm_rate'))}"
            for k in s["per_intake_offset"]))
    if s.get("mean_p_true_detected") is not None:
        out.append(f"  mean probability of the true fault when detected: "
                   f"{F.num(r, p + ('mean_p_true_detected',), '{:.2f}')}")
    out.append("  fault   detection  isolation")
    for f, row in s["per_fault"].items():
        extra = ""
        if row.get("sub_hypothesis_accuracy") is not None:
            extra = (f"  (the right variant: "
                     f"{F.pct(r, p + ('per_fault', f, 'sub_hypothesis_accuracy'))})")
        out.append(f"  {f:<6} {F.pct(r, p + ('per_fault', f, 'detection_rate')):>10} "
                   f"{F.pct(r, p + ('per_fault', f, 'isolation_accuracy')):>10}{extra}")
    if "sensor_faults" in s:
        sf = s["sensor_faults"]
        out.append(f"  thermocouple drifts ({sf['n']}): named with the right channel and "
                   f"direction {F.pct(r, p + ('sensor_faults', 'identified'))}, flagged as an "
                   f"engine fault {F.pct(r, p + ('sensor_faults', 'flagged_as_engine_fault'))}")
    if "unexplained" in s:
        u = s["unexplained"]
        out.append(f"  power {100 * u['severity']:g} % low alone ({u['n']}): reported "
                   f"{F.pct(r, p + ('unexplained', 'reported'))} (as an unexplained anomaly "
                   f"{F.pct(r, p + ('unexplained', 'as_anomaly'))})")
    out += _per_severity(F, r, p, s)
    if "ideal" in s:
        q = p + ("ideal",)
        fa = 100 * s["ideal"]["false_alarm_rate"]
        out.append(f"  at best (an ideal detector that knows each snapshot's fault signature, "
                   f"{fa:g} % false alarms): detection {F.pct(r, q + ('perfect_model', 'detection_rate'))}"
                   f" with a perfect model, {F.pct(r, q + ('this_model', 'detection_rate'))} with "
                   "this one")
        out.append("    per fault: " + ", ".join(
            f"{f} {F.pct(r, q + ('perfect_model', 'per_fault', f))}"
            for f in s["ideal"]["perfect_model"]["per_fault"]) + "; by severity: " + ", ".join(
            f"{k} {F.pct(r, q + ('perfect_model', 'per_severity', k))}"
            for k in s["ideal"]["perfect_model"]["per_severity"]))
    out.append("  confusion (rows: true fault; columns: flagged as)")
    labels = list(next(iter(s["confusion"].values())).keys())
    out.append("           " + " ".join(f"{lab[:8]:>10}" for lab in labels))
    for f in s["confusion"]:
        out.append(f"  {f:<8} " + " ".join(f"{F.num(r, p + ('confusion', f, lab)):>10}"
                                           for lab in labels))
    return out


def _per_severity(F: _Figures, r: dict[str, Any], p: tuple[Any, ...], s: dict[str, Any]
                  ) -> list[str]:
    """The by-severity line of snapshots and of monitor runs (none when absent)."""
    if not s.get("per_severity"):
        return []
    return ["  by severity: " + ", ".join(
        f"{k}: det {F.pct(r, p + ('per_severity', k, 'detection_rate'))} iso "
        f"{F.pct(r, p + ('per_severity', k, 'isolation_accuracy'))}"
        for k in s["per_severity"])]


def _series(F: _Figures, r: dict[str, Any], p: tuple[Any, ...], s: dict[str, Any]) -> list[str]:
    out = [f"monitor runs: {s['runs']} of {s['duration_s']:g} s, fault onset at {s['onset_s']:g} s",
           f"  false alarms {F.pct(r, p + ('false_alarm_rate',))}   detection "
           f"{F.pct(r, p + ('detection_rate',))}   isolation "
           f"{F.pct(r, p + ('isolation_accuracy',))}",
           "  fault   detection  isolation  median/max delay"]
    for f in s["per_fault"]:
        q = p + ("per_fault", f)
        out.append(f"  {f:<6} {F.pct(r, q + ('detection_rate',)):>10} "
                   f"{F.pct(r, q + ('isolation_accuracy',)):>10}  "
                   f"{F.num(r, q + ('median_delay_s',))} / {F.num(r, q + ('max_delay_s',))} s")
    out += _per_severity(F, r, p, s)
    return out
