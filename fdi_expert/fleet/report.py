"""Text reports of fleet runs and backtests, for the engineer and the knowledge editor."""

from __future__ import annotations

from typing import Any

from .engine import REPAIR_GRACE_S


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.2f}%"


def _when(e: dict[str, Any], key: str) -> str:
    from ..monitor.result import format_time
    iso = e.get(f"{key}_time")
    v = e.get(key)
    if v is None:
        return "end of data"
    return str(iso) if iso else format_time(float(v))        # Unix times as ISO 8601 UTC


def _episode(e: dict[str, Any]) -> str:
    what = ("readings that fit no hypothesis" if e["kind"] == "anomaly" and e.get("mismatch") else
            f"unexplained anomaly ({', '.join(f'{c} {d}' for c, d in e['channels'].items())})"
            if e["kind"] == "anomaly" else
            (", ".join(e["group"]) + f" (most probable {e['fault']})" if len(e["group"]) > 1
             else str(e["fault"])))
    return f"{_when(e, 'start')} - {_when(e, 'end')}: {what}"


def format_fleet(s: dict[str, Any]) -> str:
    t = s["total"]
    lines = [f"fleet: {t['engines']} engine(s), {t['rows']:,} rows, {t['episodes']} episode(s)"
             + (f", {t['failed']} engine(s) failed" if t["failed"] else "")
             + f"; results in {s['out']}"]
    if t["episodes_per_fault"]:
        lines.append("  episodes per fault: " + ", ".join(f"{f} {n}" for f, n in
                                                         t["episodes_per_fault"].items()))
    if t["false_alarm_rate"] is not None:
        lines.append(f"  false alarms (rows in fault or anomaly where the labels say healthy, "
                     f"the {REPAIR_GRACE_S:g} s after a repair apart): "
                     f"{_pct(t['false_alarm_rate'])}")
    lines.append(f"  {'engine':<14} {'rows':>12} {'days':>5} {'in fault':>9} "
                 f"{'undecided':>9} {'episodes':>9}  model")
    for e in s["engines"]:
        if "error" in e:
            lines.append(f"  {e['engine_id']:<14} error: {e['error']}")
            continue
        lines.append(f"  {e['engine_id']:<14} {e['rows']:>12,} {e['days']:>5} "
                     f"{_pct(e['time_in_fault']):>9} {_pct(e.get('time_indeterminate')):>9} "
                     f"{e['episodes']:>9}  "
                     f"{e['model'].rsplit('/', 1)[-1]}{'' if e['registered'] else ' (default)'}")
    for e in s["engines"]:
        lines += [f"  {e['engine_id']}: warning: {w}" for w in e.get("warnings", [])]
    for eid, eps in s.get("episodes", {}).items():
        for ep in eps:
            lines.append(f"  {eid}: {_episode(ep)}")
    lines += [f"  note: {n}" for n in s.get("notes", [])]
    return "\n".join(lines)


def format_backtest(b: dict[str, Any]) -> str:
    t = b["total"]
    lines = [f"backtest of {b['kb']} against {b['against']}",
             f"  episodes {t['episodes_old']} -> {t['episodes_new']}: {t['gained']} gained, "
             f"{t['lost']} lost, {t['changed']} changed"]
    for e in b["engines"]:
        if "error" in e:
            lines.append(f"  {e['engine_id']}: error: {e['error']}")
            continue
        head = (f"  {e['engine_id']}: episodes {e['episodes_old']} -> {e['episodes_new']}, "
                f"time in fault {_pct(e['time_in_fault_old'])} -> {_pct(e['time_in_fault_new'])}")
        lab_new, lab_old = e.get("labels_new"), e.get("labels_old")
        if lab_new and lab_old and lab_new["false_alarm_rate"] is not None:
            head += (f", false alarms {_pct(lab_old['false_alarm_rate'])} -> "
                     f"{_pct(lab_new['false_alarm_rate'])}")
        lines.append(head)
        lines += [f"    gained  {_episode(x)}" for x in e["gained"]]
        lines += [f"    lost    {_episode(x)}" for x in e["lost"]]
        lines += [f"    changed {_episode(x['old'])}  ->  {_episode(x['new'])}" for x in e["changed"]]
    lines += [f"  note: {n}" for n in b.get("notes", [])]
    return "\n".join(lines)
