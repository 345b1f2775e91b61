"""Text reports an engineer reads at a glance."""

from __future__ import annotations

from .knowledge.base import KnowledgeBase


def _detail(d: dict) -> str:
    if "cylinder" in d:
        return f" (cylinder {d['cylinder']}, injecting {'more' if d['direction'] == 'increase' else 'less'})"
    if "mode" in d:
        return f" ({d['mode'].replace('_', ' ')})"
    return ""


def format_diagnosis(d, kb: KnowledgeBase, *, splits: dict | None = None) -> str:
    """The text report of one Diagnosis; ``splits`` (Isolability.splits) adds which candidate
    sensor would tell an ambiguity group apart."""
    head = []
    if d.engine_id or d.time is not None:
        head.append(" ".join(x for x in (d.engine_id or "", f"t={d.time:g} s" if d.time is not None else "") if x))
    if d.status == "indeterminate":
        head.append("STATUS: INDETERMINATE - no diagnosis could be made")
        head += [f"  ! {w}" for w in d.warnings]
        return "\n".join(head)
    head.append(f"STATUS: {d.status.upper()}   (probability of no engine fault {d.p_no_fault:.2f})")
    for r in d.sensor_problems:
        if r.probability >= 0.5:
            where = ", ".join(f"{k} {v}" for k, v in r.detail.items())
            head.append(f"SENSOR PROBLEM ({r.probability:.2f}): {r.fault} {r.name} ({where})")
            cf = kb.fault(r.fault).check_first
            if cf:
                head.append(f"  check first: {cf}")
    lines = head + ["", "Most probable faults:"]
    for r in d.ranking[:3]:
        lines.append(f"  {r.probability:5.2f}  {r.fault} {r.name}{_detail(r.detail)}")
    if d.status == "fault":
        top = d.ranking[0]
        if len(top.group) > 1:
            names = ", ".join(top.group[:-1]) + f" and {top.group[-1]}"
            lines.append(f"  note: {names} cannot be told apart by these sensors")
            full = [sp.sensor for sp in (splits or {}).get(tuple(top.group), ()) if sp.complete]
            if full:
                lines.append(f"  (adding {full[0].replace(' + ', ' and ')} would tell them apart)")
        lines += ["", "Symptoms seen:"]
        seen = [(ch, m) for ch, m in d.symptoms.items() if max(m["increase"], m["decrease"]) >= 0.5]
        for ch, m in seen or []:
            s = "increase" if m["increase"] > m["decrease"] else "decrease"
            lines.append(f"  {ch:30s} {s} ({m[s]:.2f}, z = {d.normalized[ch]:+.1f})")
        if not seen:
            lines.append("  none alone is strong; the combination is")
        lines += ["", "Why:"] + [f"  {e}" for e in d.explanation[:8]]
        lines += ["", "Check first:"]
        for f in top.group:
            cf = kb.fault(f).check_first
            if cf:
                lines.append(f"  {f}: {cf}")
    if d.unobserved:
        lines += ["", f"Unobserved: {', '.join(d.unobserved)}"]
    lines += [f"  ! {w}" for w in d.warnings]
    return "\n".join(lines)
