"""The campaign report as text; with a second report, every figure with its change.

Each figure is its mean over the campaign's seeds, with its range when there are several:
``0.2% (0.0-0.5 over 5 seeds)``; a figure some seeds did not give (a fault not found) says in
how many (``; none in 1``). A comparison gives the change of the mean.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from .summary import mean_of

Getter = Callable[[dict[str, Any]], Any]


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def _is_leaf(v: Any) -> bool:
    return isinstance(v, Mapping) and "seeds" in v and ("mean" in v or "counts" in v)


def _range(leaf: Any, show: Callable[[float], str]) -> str:
    """`` (lo-hi over n seeds)`` and ``; none in k`` for a summary leaf over several seeds."""
    if not _is_leaf(leaf) or "mean" not in leaf:
        return ""
    n, missing = len(leaf["seeds"]), len(leaf.get("missing", ()))
    if n + missing <= 1 or (not missing and show(leaf["min"]) == show(leaf["max"])):
        return ""                   # one seed, or the same at every seed
    out = f" ({show(leaf['min'])}-{show(leaf['max'])} over {n} seeds" if n else " (none"
    if missing and n:
        out += f"; none in {missing}"
    elif missing:
        out += f" in {missing} seeds"
    return out + ")"


def val(v: Any) -> Any:
    """A figure's value as the text shows it: a summary leaf's mean, a text's most common
    value, or the value itself."""
    if _is_leaf(v) and "counts" in v:
        return max(v["counts"], key=lambda k: v["counts"][k]) if v["counts"] else None
    return mean_of(v)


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
        leaf = _get(rep, path)
        v = val(leaf)
        s = _pct(v)
        if self.against is not None and v is not None:
            w = val(_get(self.against, path))
            if w is not None:
                s += delta_pct(w, v)
        return s + _range(leaf, lambda x: f"{100 * x:.1f}")

    def num(self, rep: dict[str, Any], path: tuple[Any, ...], fmt: str = "{:.0f}", *,
            spread: bool = True) -> str:
        leaf = _get(rep, path) if spread else val(_get(rep, path))
        v = val(leaf)
        mfmt = fmt
        if fmt == "{:.0f}" and _is_leaf(leaf) and len(leaf["seeds"]) > 1 and v is not None \
                and abs(v - round(v)) > 1e-9:
            mfmt = "{:.1f}"             # a mean of whole numbers over seeds: one decimal
        s = "-" if v is None else mfmt.format(v)
        if self.against is not None and v is not None:
            w = val(_get(self.against, path))
            if w is not None and mfmt.format(v) != mfmt.format(w):
                d = float(mfmt.format(v)) - float(mfmt.format(w))
                s += f" ({d:+.10g})"
        return s + _range(leaf, fmt.format)

    def text(self, rep: dict[str, Any], path: tuple[Any, ...]) -> str:
        """A text figure: its value, or its values over the seeds with their counts."""
        leaf = _get(rep, path)
        if _is_leaf(leaf) and "counts" in leaf:
            c = leaf["counts"]
            if len(c) == 1:
                return next(iter(c))
            return ", ".join(f"{k} ({n} of {len(leaf['seeds'])})" for k, n in c.items())
        return "-" if leaf is None else str(leaf)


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
    seeds = r.get("seeds", [r.get("seed")])
    lines = [f"campaign {r['campaign']} (seed{'s' if len(seeds) > 1 else ''} "
             f"{', '.join(map(str, seeds))}; each figure the mean over the seeds, with its "
             "range)" if len(seeds) > 1 else f"campaign {r['campaign']} (seed {seeds[0]})"]
    cal = r.get("calibration") or {}
    if cal.get("overlap"):
        lines.append(f"note: seed(s) {', '.join(map(str, cal['overlap']))} are the calibration "
                     f"seeds of knowledge/expert.yaml ({cal['campaign']}): these figures are "
                     "not independent of that calibration")
    for i, cfg in enumerate(r["configurations"]):
        base: tuple[Any, ...] = ("configurations", i, "summary")
        S = cfg["summary"]
        lines.append("")
        lines.append(f"== engine '{cfg['truth']}'"
                     + (", model identified on its own healthy data" if cfg["identified"] else "")
                     + (f" ({cfg['shape']})" if cfg.get("shape") else "")
                     + (", with the charge-air channels" if cfg["charge_air"] else
                        ", without the charge-air channels" if cfg["identified"] else ""))
        if len(cfg.get("engines", ())) > 1 and len(set(cfg["engines"])) > 1:
            lines.append(f"engines: {', '.join(cfg['engines'])}")
        for seed, why in (cfg.get("failed") or {}).items():
            lines.append(f"seed {seed}: not measured: {why}")
        ident = S.get("identification")
        if ident:
            p = base + ("identification",)
            period = val(ident.get("row_period_s"))
            lines.append(f"identification: {F.text(r, p + ('shape',))} data, "
                         f"{F.num(r, p + ('data_rows',))} rows"
                         + (f" {period:g} s apart" if period is not None else "")
                         + f", {F.num(r, p + ('rows',))} used, {F.num(r, p + ('regions',))} "
                         "operating regions; held-out RMS physical -> corrected (noise, model "
                         "error)" + (", means over the seeds:" if len(cfg.get("seeds", ())) > 1
                                     else ":"))
            for ch, f in ident["channels"].items():
                if ch == "fuel_filter_dp":
                    continue
                q = p + ("channels", ch)
                deg = f["degree"]
                lo, hi = (deg.get("min"), deg.get("max")) if isinstance(deg, Mapping) \
                    else (deg, deg)
                how = ("no correction" if hi is None or hi < 0 else
                       f"degree {F.num(r, q + ('degree',))}" if lo is not None and lo >= 0 else
                       "a correction at some seeds")
                g = "{:.3g}"
                lines.append(f"  {ch:28s} {F.num(r, q + ('rms_physical',), g, spread=False)} -> "
                             f"{F.num(r, q + ('rms_corrected',), g, spread=False)}  ({how}, noise "
                             f"{F.num(r, q + ('noise',), g, spread=False)}, model error "
                             f"{F.num(r, q + ('model_error',), g, spread=False)})")
        if "snapshots" in S:
            lines += _snapshots(F, r, base + ("snapshots",), S["snapshots"])
        if "units" in S:
            lines.append("healthy snapshots in wrong units: not normal, named as the mistake")
            for m in S["units"]:
                q = base + ("units", m)
                lines.append(f"  {m:10s} ({F.num(r, q + ('n',))}): not normal "
                             f"{F.pct(r, q + ('not_normal',))}, reported as an engine fault "
                             f"{F.pct(r, q + ('as_fault',))}, mistake named "
                             f"{F.pct(r, q + ('named',))}")
        if val((S.get("troubleshooting") or {}).get("cases")):
            t = S["troubleshooting"]
            q = base + ("troubleshooting",)
            lines.append(f"troubleshooting, {F.num(r, q + ('cases',))} flagged snapshots "
                         f"({F.num(r, q + ('by_kind', 'engine'))} engine faults, "
                         f"{F.num(r, q + ('by_kind', 'sensor'))} drifts), confirmed at "
                         f"{val(t['stop_at']):g}, outcomes from "
                         f"{F.text(r, q + ('outcomes',))}: mean minutes (checks) of a session, "
                         "minutes when confirmed, share confirmed")
            for name in ("recommended", "fixed", "random"):
                p = q + ("policies", name)
                lines.append(f"  {name:12s} {F.num(r, p + ('mean_minutes',), '{:.0f}')} min "
                             f"({F.num(r, p + ('mean_checks',), '{:.1f}')} checks), "
                             f"{F.num(r, p + ('mean_minutes_confirmed',), '{:.0f}')} min when "
                             "confirmed, confirmed "
                             f"{F.pct(r, p + ('confirmed',))}, misled on the way "
                             f"{F.pct(r, p + ('misled',))}")
        if "series" in S:
            lines += _series(F, r, base + ("series",), S["series"])
            for name, sc in (S["series"].get("per_condition") or {}).items():
                lines += _series(F, r, base + ("series", "per_condition", name), sc, name)
        for key, what in (("holds", "holds"), ("voyage", "voyage")):
            if key in S:
                s = S[key]
                extra = (f" at {val(s['points']):g} operating points" if key == "holds" else
                         f" with the intake air drifting +-{val(s['intake_drift_K']):g} K")
                lines.append(f"monitor, {val(s['hours']):.1f} h of healthy {what}{extra}: in "
                             f"fault {F.pct(r, base + (key, 'time_in_fault'))} of the time, "
                             f"anomaly {F.pct(r, base + (key, 'time_in_anomaly'))}, false "
                             f"episodes {F.num(r, base + (key, 'false_episodes'))} "
                             f"({F.num(r, base + (key, 'false_episodes_per_hour'), '{:.2f}')}/h)")
        if "bench" in S:
            lines += _bench(F, r, base, S)
        if "prognosis" in S:
            lines += _prognosis(F, r, base + ("prognosis",), S["prognosis"])
    return "\n".join(lines)


def _prognosis(F: _Figures, r: dict[str, Any], p: tuple[Any, ...], s: dict[str, Any]
               ) -> list[str]:
    """Slowly growing faults over weeks of service, ``prognose`` at several days of each."""
    out = ["prognosis, a fault growing steadily over weeks of service (monitor, then prognose "
           "on the history up to each day): running hours left to the knowledge base's limit, "
           "true -> predicted (error), the interval holding the truth"]
    for fault, f in s.items():
        if fault == "healthy" or "at" not in f:
            continue
        q = p + (fault,)
        lines = [f"  {fault} to {100 * val(f['grows_to']):g} % in {val(f['over_days']):g} days "
                 f"(limit {val(f['indicator'])} {val(f['limit']):g}): mean |error| "
                 f"{F.num(r, q + ('mean_abs_error_pct',), '{:.1f}')} %, within 25 % "
                 f"{F.pct(r, q + ('within_25pct',))}, interval holds the truth "
                 f"{F.pct(r, q + ('coverage',))}, predicted {F.pct(r, q + ('predicted',))}"]
        for day in f["at"]:
            w = q + ("at", day)
            lines.append(f"    {day}: {F.num(r, w + ('true_h',))} h -> "
                         f"{F.num(r, w + ('predicted_h',))} h (error "
                         f"{F.num(r, w + ('error_pct',), '{:+.1f}')} %), holds "
                         f"{F.pct(r, w + ('holds',))}; severity true "
                         f"{F.num(r, w + ('severity_true',), '{:.3f}', spread=False)}, sized "
                         f"{F.num(r, w + ('severity_sized',), '{:.3f}')}; led by "
                         f"{F.text(r, w + ('led_by',))}")
        out += lines
    h = s.get("healthy")
    if h:
        q = p + ("healthy",)
        out.append(f"  healthy, {F.num(r, q + ('running_hours',))} running hours: faults due "
                   f"within {val(h['horizon_h']):g} h {F.num(r, q + ('false_due',))}, in fault "
                   f"{F.pct(r, q + ('time_in_fault',))} of the time")
    return out


def _bench(F: _Figures, r: dict[str, Any], base: tuple[Any, ...], S: dict[str, Any]
           ) -> list[str]:
    lines = [f"bench replay: {F.num(r, base + ('bench', 'alarm_rows_healthy'))} alarm "
             "row(s) in the healthy stretches"]
    for j, f in enumerate(S["bench"]["faults"]):
        lines.append(_bench_fault(F, r, base + ("bench", "faults", j), f))
    for key, what in (("bench_gap", "with a {gap_s:g} s gap from {gap_from_s:g} s"),
                      ("bench_stop", "with a {stop_s:g} s stop at 0 rpm from {stop_from_s:g} s")):
        if key not in S:
            continue
        b = S[key]
        q = base + (key,)
        desc = what.format(**{k: val(v) for k, v in b.items() if k.endswith("_s")})
        lines.append(f"  {desc}: rows from {val(b['compared_from_s']):g} s decided as without "
                     f"it {F.pct(r, q + ('rows_equal_after',))}, alarm rows in the healthy "
                     f"stretches {F.num(r, q + ('alarm_rows_healthy',))}")
        for j, f in enumerate(b["faults"]):
            if "episode_end_after_s" in f:
                lines.append("  " + _bench_fault(F, r, q + ("faults", j), f))
    for name, f in S.get("bench_alone", {}).items():
        p = base + ("bench_alone", name)
        if name == "power_drop":
            lines.append(f"  power 5 % low alone: reported after "
                         f"{F.num(r, p + ('reported_after_s',))} s (status at the end: "
                         f"{F.text(r, p + ('status',))})")
        else:
            lines.append(f"  {name} {100 * val(f['severity']):g} % alone: found after "
                         f"{F.num(r, p + ('found_after_s',))} s")
    return lines


def _bench_fault(F: _Figures, r: dict[str, Any], p: tuple[Any, ...], f: dict[str, Any]) -> str:
    end = ""
    if "episode_end_after_s" in f:
        end = (f", episode ends {F.num(r, p + ('episode_end_after_s',))} s after "
               "its removal")
        share = val(f.get("open_at_removal"))
        if share is not None and share < 1:
            end += (" (no episode open at the removal)" if share == 0 else
                    f" (an episode open at the removal at {100 * share:.0f}% of the seeds)")
    return (f"  {val(f['fault'])} {100 * val(f['severity']):g} % from {val(f['onset_s']):g} s:"
            f" found after {F.num(r, p + ('found_after_s',))} s{end}")


def _snapshots(F: _Figures, r: dict[str, Any], p: tuple[Any, ...], s: dict[str, Any]) -> list[str]:
    out = [f"snapshots: {F.num(r, p + ('healthy',))} healthy, {F.num(r, p + ('faulty',))} "
           "faulty (at the intake air of identification)",
           f"  false alarms {F.pct(r, p + ('false_alarm_rate',))}   detection "
           f"{F.pct(r, p + ('detection_rate',))}   isolation {F.pct(r, p + ('isolation_accuracy',))}"
           f"   healthy reported as anomaly {F.pct(r, p + ('anomaly_rate_healthy',))}"]
    if s.get("per_intake_offset") and len(s["per_intake_offset"]) > 1:
        out.append("  false alarms by intake air offset from identification: " + ", ".join(
            f"{k} K {F.pct(r, p + ('per_intake_offset', k, 'false_alarm_rate'))}"
            for k in s["per_intake_offset"]))
        far = [k for k, row in s["per_intake_offset"].items() if "detection_rate" in row]
        if far:
            out.append("  faulty snapshots at other intake air: " + ", ".join(
                f"{k} K: det {F.pct(r, p + ('per_intake_offset', k, 'detection_rate'))} iso "
                f"{F.pct(r, p + ('per_intake_offset', k, 'isolation_accuracy'))}"
                for k in far))
    if val(s.get("mean_p_true_detected")) is not None:
        out.append(f"  mean probability of the true fault when detected: "
                   f"{F.num(r, p + ('mean_p_true_detected',), '{:.2f}')}")
    out.append("  fault   detection  isolation")
    for f, row in s["per_fault"].items():
        extra = ""
        if val(row.get("sub_hypothesis_accuracy")) is not None:
            extra = (f"  (the right variant: "
                     f"{F.pct(r, p + ('per_fault', f, 'sub_hypothesis_accuracy'))})")
        out.append(f"  {f:<6} {F.pct(r, p + ('per_fault', f, 'detection_rate')):>10} "
                   f"{F.pct(r, p + ('per_fault', f, 'isolation_accuracy')):>10}{extra}")
    if "sensor_faults" in s:
        out.append(f"  thermocouple drifts ({F.num(r, p + ('sensor_faults', 'n'))}): named with "
                   "the right channel and "
                   f"direction {F.pct(r, p + ('sensor_faults', 'identified'))}, flagged as an "
                   f"engine fault {F.pct(r, p + ('sensor_faults', 'flagged_as_engine_fault'))}")
    if "unexplained" in s:
        u = s["unexplained"]
        out.append(f"  power {100 * val(u['severity']):g} % low alone "
                   f"({F.num(r, p + ('unexplained', 'n'))}): reported "
                   f"{F.pct(r, p + ('unexplained', 'reported'))} (as an unexplained anomaly "
                   f"{F.pct(r, p + ('unexplained', 'as_anomaly'))})")
    out += _per_severity(F, r, p, s)
    if "ideal" in s:
        q = p + ("ideal",)
        fa = 100 * val(s["ideal"]["false_alarm_rate"])
        out.append(f"  at best (an ideal detector that knows each snapshot's fault signature, "
                   f"{fa:g} % false alarms): detection {F.pct(r, q + ('perfect_model', 'detection_rate'))}"
                   f" with a perfect model, {F.pct(r, q + ('this_model', 'detection_rate'))} with "
                   "this one")
        out.append("    per fault: " + ", ".join(
            f"{f} {F.pct(r, q + ('perfect_model', 'per_fault', f))}"
            for f in s["ideal"]["perfect_model"]["per_fault"]) + "; by severity: " + ", ".join(
            f"{k} {F.pct(r, q + ('perfect_model', 'per_severity', k))}"
            for k in s["ideal"]["perfect_model"]["per_severity"]))
    if "several" in s:
        out += _several(F, r, p + ("several",), s["several"])
    out.append("  confusion (rows: true fault; columns: flagged as; the mean over the seeds)")
    labels = list(next(iter(s["confusion"].values())).keys())
    out.append("           " + " ".join(f"{lab[:8]:>10}" for lab in labels))
    for f in s["confusion"]:
        out.append(f"  {f:<8} " + " ".join(
            f"{F.num(r, p + ('confusion', f, lab), '{:.4g}', spread=False):>10}"
            for lab in labels))
    return out


def _several(F: _Figures, r: dict[str, Any], p: tuple[Any, ...], s: dict[str, Any]
             ) -> list[str]:
    """Two-fault snapshots and the calibration of the per-fault probabilities."""
    q = p + ("pairs",)
    out = [f"  two faults together ({F.num(r, q + ('n',))} snapshots): both at probability "
           f">= 0.5 {F.pct(r, q + ('both_listed',))}, at least one "
           f"{F.pct(r, q + ('one_listed',))}, both by ambiguity group "
           f"{F.pct(r, q + ('both_groups_listed',))}, flagged {F.pct(r, q + ('detected',))}",
           "    per pair (both / at least one / both groups): " + ", ".join(
               f"{k} {F.pct(r, q + ('per_pair', k, 'both_listed'))} / "
               f"{F.pct(r, q + ('per_pair', k, 'one_listed'))} / "
               f"{F.pct(r, q + ('per_pair', k, 'both_groups_listed'))}"
               for k in s["pairs"]["per_pair"]),
           f"  single faults detected: the true fault alone at >= 0.5 "
           f"{F.pct(r, p + ('single_detected', 'true_alone_listed'))} (by ambiguity group "
           f"{F.pct(r, p + ('single_detected', 'true_group_alone_listed'))})"]
    c = p + ("calibration",)
    out.append(f"  calibration of P(fault present) over healthy, single- and two-fault "
               f"snapshots: expected calibration error {F.num(r, c + ('ece',), '{:.3f}')}, "
               f"Brier {F.num(r, c + ('brier',), '{:.3f}')}, the three kinds weighing alike "
               f"(every snapshot alike: {F.num(r, c + ('ece_pooled',), '{:.3f}')}; each kind "
               "alone: "
               + ", ".join(f"{k} {F.num(r, c + ('per_kind', k, 'ece'), '{:.3f}')}"
                           for k in s["calibration"]["per_kind"]) + ")")
    out.append("    bin          cases  predicted  observed")
    bins = len(s["calibration"]["table"])
    for i in range(bins):
        t = c + ("table", i)
        out.append(f"    {i / bins:.1f}-{(i + 1) / bins:.1f}  "
                   f"{F.num(r, t + ('n',), '{:.0f}', spread=False):>9}  "
                   f"{F.num(r, t + ('predicted',), '{:.2f}', spread=False):>9}  "
                   f"{F.num(r, t + ('observed',), '{:.2f}')}")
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


def _series(F: _Figures, r: dict[str, Any], p: tuple[Any, ...], s: dict[str, Any],
            condition: str | None = None) -> list[str]:
    where = f" ({condition})" if condition else ""
    out = [f"monitor runs{where}: {val(s['runs']):g} of {val(s['duration_s']):g} s, fault "
           f"onset at {val(s['onset_s']):g} s",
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
