"""Text reports an engineer reads at a glance."""

from __future__ import annotations

import textwrap
from collections.abc import Mapping, Sequence
from typing import Any

from ..explain import MISMATCH_AT
from ..knowledge.base import KnowledgeBase


def detail_text(d: Mapping[str, Any]) -> str:
    """' (cylinder 3, injecting less)', ' (viscosity up)', ' (exhaust_temp_cyl4 increase)'."""
    if "cylinder" in d:
        more = "more" if d.get("direction") == "increase" else "less"
        return f" (cylinder {d['cylinder']}, injecting {more})"
    if "mode" in d:
        return f" ({str(d['mode']).replace('_', ' ')})"
    if "channel" in d:
        return f" ({d['channel']} {d.get('direction', '')})".replace(" )", ")")
    if "direction" in d:
        return f" ({d['direction']})"
    return ""


def _when(d: Any) -> str:
    parts = [d.engine_id or ""]
    if d.time is not None:
        parts.append(f"t={d.time:g} s" if isinstance(d.time, (int, float)) else f"t={d.time}")
    return " ".join(p for p in parts if p)


def format_diagnosis(d: Any, kb: KnowledgeBase, *, splits: Mapping[Any, Any] | None = None,
                     checks: bool = True) -> str:
    """The text report of one Diagnosis; ``splits`` (Isolability.splits) adds which candidate
    sensor would tell an ambiguity group apart; ``checks`` the checks entered and the next
    check (:func:`format_checks`)."""
    head = []
    if _when(d):
        head.append(_when(d))
    if d.status == "indeterminate":
        head.append("STATUS: INDETERMINATE - no diagnosis could be made")
        head += [f"  ! {w}" for w in d.warnings]
        if d.unobserved:
            head.append(f"Unobserved: {', '.join(d.unobserved)}")
        return "\n".join(head)
    status = d.status.upper()
    head.append(f"STATUS: {status}   (probability of no engine fault {d.p_no_fault:.2f})")
    shown: set[str] = set()
    for r in d.sensor_problems:
        if r.probability >= 0.5:
            head.append(f"SENSOR PROBLEM ({r.probability:.2f}): {r.fault} {r.name}"
                        f"{detail_text(r.detail)}; not an engine fault")
            cf = kb.fault(r.fault).check_first
            if cf:
                head.append(f"  check first: {cf}")
            shown.add("sensor problem probable")
    for r in d.conditions:
        if r.probability >= 0.5:
            head.append(f"CONDITIONS ({r.probability:.2f}): {r.name}{detail_text(r.detail)}; "
                        "not an engine fault")
            cf = kb.fault(r.fault).check_first
            if cf:
                head.append(f"  check first: {cf}")
            shown.add("operating conditions differ")
    if d.unexplained:
        what = ", ".join(f"{u.channel} {u.direction} (z = {u.z:+.1f})" for u in d.unexplained)
        head.append(f"UNEXPLAINED: {what}")
        head.append("  no fault, sensor problem or change of conditions of the knowledge base "
                    "produces this: check the sensor first, then the engine")
        shown.add("unexplained anomaly")
    if d.p_mismatch >= MISMATCH_AT:
        head.append(f"NO HYPOTHESIS FITS ({d.p_mismatch:.2f}): the readings fit no fault, sensor "
                    "problem or change of conditions of the knowledge base; the probabilities "
                    "below fall back towards their priors")
        head.append("  the model may not describe this engine here: identify it on this "
                    "engine's healthy data (or "
                    + ("two faults are present at once, or " if kb.max_faults == 1 else "")
                    + "the fault is not in the knowledge base)")
        shown.add("the readings fit no hypothesis")
    lines = head + ["", "Most probable faults:"]
    for r in d.ranking[:3]:
        lines.append(f"  {r.probability:5.2f}  {r.fault} {r.name}{detail_text(r.detail)}")
        if r.severity is not None:
            lines.append(f"         how bad: {r.severity.text()}")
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
        for ch, m in seen:
            s = "increase" if m["increase"] > m["decrease"] else "decrease"
            lines.append(f"  {ch:30s} {s} ({m[s]:.2f}, z = {d.normalized[ch]:+.1f})")
        if not seen:
            lines.append("  none alone is strong; the combination is")
        lines += ["", "Why:"] + [f"  {e}" for e in d.explanation[:8]]
        lines += ["", "Check first:"]
        # the leading fault's group, then every other fault at 0.5 or more (with two faults at
        # once, both are probable; one at a time, at most one can be)
        first = list(dict.fromkeys([*top.group, *(f for r in d.ranking[1:]
                                                  if r.probability >= 0.5 for f in r.group)]))
        for f in first:
            cf = kb.fault(f).check_first
            if cf:
                lines.append(f"  {f}: {cf}")
    if checks:
        lines += format_checks(d)
    if d.unobserved:
        lines += ["", f"Unobserved: {', '.join(d.unobserved)}"]
    lines += [f"  ! {w}" for w in d.warnings if not any(w.startswith(s) for s in shown)]
    return "\n".join(lines)


def _cost(c: Any) -> str:
    return f"{c.minutes:g} min, " + ("engine stopped" if c.engine_stopped else "engine running")


def _lead(o: Any) -> str:
    who = "no fault" if o.leading == "no_fault" else o.leading
    return f"{who} {o.leading_probability:.2f}"


def already_settled(a: Any, at: float = 0.95) -> bool:
    """Every outcome leaves the same hypothesis in front, and it is already above ``at`` (its
    probability now is the outcomes' weighted mean): the check would not settle anything."""
    leads = {o.leading for o in a.outcomes}
    now = sum(o.probability * o.leading_probability for o in a.outcomes)
    return len(leads) == 1 and now >= at


def format_checks(d: Any, *, more: int = 2, advice: Sequence[Any] | None = None) -> list[str]:
    """The checks entered and the next best check, for the text report; ``advice`` (a ranking
    of checks, default the diagnosis' ``next_checks``) is what to show."""
    ranked = d.next_checks if advice is None else advice
    lines: list[str] = []
    if d.observed:
        lines += ["", "Checks entered: " + ", ".join(f"{k} = {v}" for k, v in d.observed.items())]
    if not ranked:
        return lines
    a = ranked[0]
    c = a.check
    lines += ["", f"Next check: {c.name} [{c.id}], {_cost(c)}",
              (f"  either outcome leaves {_lead(a.outcomes[0]).rsplit(' ', 1)[0]} in front"
               if already_settled(a) else f"  settles it with probability {a.p_settles:.2f}")
              + f" (expected gain {a.expected_gain_bits:.2f} bits, "
                f"{a.gain_per_minute:.3f} bits/min)",
              "  if " + "; if ".join(f"{o.outcome} (p {o.probability:.2f}): {_lead(o)}"
                                      for o in a.outcomes),
              textwrap.fill(c.procedure, 96, initial_indent="  how: ",
                            subsequent_indent="       ")]
    then = [f"{x.check.id} ({x.check.minutes:g} min)" for x in ranked[1:1 + more]]
    if then:
        lines.append(f"  then: {', '.join(then)}")
    lines.append("  enter the result: --observe " + f"{c.id}={c.outcomes[0]}")
    return lines


def format_summary(results: Sequence[Any]) -> str:
    """One line per snapshot and a count per status, for an array of snapshots."""
    counts: dict[str, int] = {}
    lines = []
    for i, d in enumerate(results):
        counts[d.status] = counts.get(d.status, 0) + 1
        who = _when(d) or f"[{i}]"
        if d.status == "fault":
            # the leading fault, and every other at 0.5 or more (two faults at once)
            shown = [d.ranking[0], *(r for r in d.ranking[1:] if r.probability >= 0.5)]
            parts = []
            group_p = {tuple(g): p for g, p in d.groups}
            for r in shown:
                if len(r.group) > 1:          # the group's probability, as the JSON's groups
                    p = group_p.get(tuple(r.group), r.probability)
                    parts.append(f"{', '.join(r.group)} (cannot be told apart; most probable "
                                 f"{r.fault}), p(group) = {p:.2f}")
                else:
                    parts.append(f"{r.fault} {r.name}{detail_text(r.detail)}, "
                                 f"p = {r.probability:.2f}")
            lines.append(f"  [{i}] {who}: FAULT " + " and ".join(parts))
        elif d.status == "anomaly":
            what = ", ".join(f"{u.channel} {u.direction}" for u in d.unexplained)
            lines.append(f"  [{i}] {who}: ANOMALY unexplained {what}")
        elif d.status == "indeterminate":
            why = d.warnings[-1] if d.warnings else ""
            lines.append(f"  [{i}] {who}: INDETERMINATE {why}")
        else:
            extra = "; ".join(f"{r.name}{detail_text(r.detail)}" for r in
                              (*d.sensor_problems, *d.conditions) if r.probability >= 0.5)
            lines.append(f"  [{i}] {who}: normal" + (f" ({extra})" if extra else ""))
    order = ("fault", "anomaly", "normal", "indeterminate")
    total = f"{len(results)} snapshot(s): " + (", ".join(f"{counts[s]} {s}" for s in order
                                                          if counts.get(s)) or "none")
    return "\n".join([total, *lines])
