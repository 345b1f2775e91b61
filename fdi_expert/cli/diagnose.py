"""``diagnose`` and ``troubleshoot``: one snapshot (or an array of them) ranked, and the
dialogue from a diagnosis to a confirmed fault, one check at a time."""

from __future__ import annotations

import functools
import sys
from typing import Any

from ..errors import InputError
from .common import (
    diagnosis_kinds,
    fail_set,
    load_dx,
    observations,
    print_out,
    resolve,
    warn,
)


def cmd_diagnose(a: Any) -> int:
    """``fdi-expert diagnose``: rank the faults of each snapshot; 1 when ``--fail-on`` matches."""
    from ..core.jsonout import dumps
    from ..io.snapshot import read_snapshots
    from ..report.text import format_diagnosis, format_summary

    snaps, is_array = read_snapshots(resolve(a.snapshot) or "-")
    dx = load_dx(a)
    obs = observations(a.observe)
    results = [dx.diagnose(s, observations=obs) for s in snaps]
    if a.format == "json":
        body = [r.to_dict() for r in results]
        print_out(dumps(body if is_array else body[0], indent=2))
    elif is_array:
        parts = [format_summary(results)]
        if a.verbose:
            parts += [format_diagnosis(r, dx.kb, splits=dx.isolability.splits) for r in results]
        print_out("\n\n".join(parts))
    else:
        print_out(format_diagnosis(results[0], dx.kb, splits=dx.isolability.splits))
    fail = fail_set(a)
    return 1 if any(diagnosis_kinds(r) & fail for r in results) else 0


def cmd_troubleshoot(a: Any) -> int:
    """``fdi-expert troubleshoot``: the check-by-check dialogue on standard input; 1 when
    ``--fail-on`` names what the session's last diagnosis shows (its status, ``sensor``,
    ``condition``) or, with ``inconclusive``, when the session ends without a conclusion."""
    from ..core.jsonout import dumps
    from ..io.snapshot import read_snapshots
    from ..monitor.result import format_time
    from ..report.text import format_checks, format_diagnosis
    from ..troubleshoot import Session
    from ..validation import TEXT

    if (a.snapshot is None) == (a.results is None):
        raise InputError("troubleshoot: give a snapshot (SNAPSHOT.json, or '-') or --results "
                         "RESULTS.csv, not both")
    if a.at is not None and a.results is None:
        raise InputError("troubleshoot: --at applies to --results only")
    start = ""
    if a.results is not None:
        from ..report.html import read_results, row_at
        results = read_results(resolve(a.results))
        i, episode = row_at(results, a.at)
        r = results.result
        evidence = {ch: float(r.evidence[i, c]) for c, ch in enumerate(r.channels)}
        whole = (None if r.evidence_whole is None else
                 {ch: float(r.evidence_whole[i, c]) for c, ch in enumerate(r.channels)})
        at: float | str = (float(r.time[i]) if results.origin is None
                           else format_time(float(r.time[i]), results.origin))
        start = (f"{results.source}: the monitor's evidence at "
                 f"{format_time(float(r.time[i]), results.origin)}")
        if episode is None:
            start += f" (status {r.status[i]})"
    else:
        path = resolve(a.snapshot) or "-"
        snaps, is_array = read_snapshots(path)
        if is_array and len(snaps) != 1:
            raise InputError(f"{path}: troubleshoot takes one snapshot; this file has "
                             f"{len(snaps)} (diagnose them with 'fdi-expert diagnose')")
    dx = load_dx(a)
    if not dx.kb.checks:
        raise InputError(f"{dx.kb.path}: this knowledge base has no checks (checks: in the "
                         "expert layer)")
    if a.results is not None:
        from ..monitor.status import units_of_note
        from ..report.html import decided_elsewhere
        other = decided_elsewhere(results, dx)
        if other:
            warn(other)
        if episode is not None:
            start += (", the strongest row of the episode " + episode.describe(
                {f.id: f.name for f in dx.kb.faults},
                functools.partial(format_time, origin=results.origin)).strip())
        note = str(r.note[i]) if len(r.note) else ""
        mistake = (episode.units if episode is not None and episode.units
                   else units_of_note(note))
        from ..monitor.context import monitor_slopes
        from ..monitor.memories import SHARED_MIX
        session = Session(dx, None, stop_at=a.stop_at, evidence=evidence, time=at,
                          whole=whole, whole_weight=SHARED_MIX,
                          slope=monitor_slopes(dx, r.time))
        if mistake and str(r.status[i]) == "anomaly":
            # the logger's units first: the monitor excluded those readings and called the
            # row an anomaly for them; checks on the engine from what is left would be read
            # against a wrong picture (a fault row with a units mistake is troubleshot: its
            # fault shows without the readings excluded)
            say = sys.stderr if a.format == "json" else sys.stdout
            print(start, file=say)
            print(f"STATUS: ANOMALY   the monitor read this row as a likely units mistake "
                  f"({mistake}): those readings are excluded (check the logger's units and "
                  "offsets). Mend the logger and run the monitor again; the engine is not "
                  "troubleshot from these readings.", file=say, flush=True)
            if a.format == "json":
                doc = session.to_dict()
                doc.update(ended="units", units=mistake, conclusion=None)
                print_out(dumps(doc, indent=2))
            return 1 if fail_set(a) & {"anomaly", "inconclusive"} else 0
    else:
        session = Session(dx, snaps[0], stop_at=a.stop_at)
    for cid, outcome in observations(a.observe).items():
        session.observe(cid, outcome)
    # the dialogue goes to stdout, or to stderr when stdout carries the JSON transcript
    say = sys.stderr if a.format == "json" else sys.stdout

    def emit(text: str = "") -> None:
        print(text, file=say, flush=True)

    d = session.diagnosis
    assert d is not None
    if start:
        emit(start)
    emit(format_diagnosis(d, dx.kb, splits=dx.isolability.splits, checks=False))
    if d.status == "indeterminate":
        emit("No diagnosis: nothing to troubleshoot from this snapshot.")
        if a.format == "json":
            doc = session.to_dict()
            doc["ended"] = "indeterminate"
            print_out(dumps(doc, indent=2))
        return 1 if fail_set(a) & (diagnosis_kinds(d) | {"inconclusive"}) else 0
    if d.units and d.status == "anomaly" and not start:
        # a snapshot read as a units mistake is not troubleshot, as a monitor's row is not
        # (--results above): its readings are excluded and the answer is the logger's units;
        # the network's 'no fault' from what is left would clear an engine it never saw
        mistake = ", ".join(u.mistake for u in d.units)
        emit(f"\nNot troubleshot: the snapshot reads as a likely units mistake ({mistake}): "
             "those readings are excluded (check the logger's units and offsets). Mend the "
             "logger and diagnose again; the engine is not troubleshot from these readings.")
        if a.format == "json":
            doc = session.to_dict()
            doc.update(ended="units", units=mistake, conclusion=None)   # no engine conclusion
            print_out(dumps(doc, indent=2))
        return 1 if fail_set(a) & (diagnosis_kinds(d) | {"inconclusive"}) else 0
    ended = "answers ended"
    while True:
        c = session.conclusion
        if c is not None:
            excluded = session.excluded
            if c[0] == "no_fault" and excluded:
                # the excluded channels were not seen: nothing is said of those sensors, and
                # of the engine only what the readings left show
                who = "no engine fault in the readings left"
            else:
                who = ("no fault (a healthy engine and sensors)" if c[0] == "no_fault"
                       else " and ".join(f"{f} {dx.kb.fault(f).name}" for f in c[0].split("+")))
            emit(f"\nCONCLUSION: {who}, p = {c[1]:.2f}, after {len(session.steps)} check(s), "
                 f"{session.minutes:g} min")
            if excluded:
                emit("  not seen (excluded from the diagnosis, or without a reading): " + ", ".join(
                    f"{ch} ({TEXT.get(r, r)})" for ch, r in excluded.items())
                     + "; check those sensors: they are not cleared")
            ended = ""
            break
        ranked = session.advice()             # what is left (entered and skipped ones out)
        if not ranked:
            emit("\nNo check left that would tell more; the most probable remain as ranked.")
            ended = "no check left"
            break
        for line in format_checks(session.diagnosis, advice=ranked):
            if not line.startswith(("  enter the result", "Checks entered")):
                emit(line)
        chk = ranked[0].check
        answer = _ask(f"Outcome of {chk.id} ({' / '.join(chk.outcomes)} / skip / quit): ", say)
        if answer is not None and answer.lower() in ("quit", "skip"):
            answer = answer.lower()                          # QUIT is quit
        if answer is None or answer == "quit":
            ended = "answers ended" if answer is None else "quit"
            break
        if answer == "skip":
            session.skip(chk.id)
            continue
        match = {o.lower(): o for o in chk.outcomes}
        answer = match.get(answer.lower(), answer)         # FOUND is found
        if answer not in chk.outcomes:
            emit(f"  '{answer}' is not an outcome of {chk.id}; expected one of "
                 f"{', '.join(chk.outcomes)}, skip or quit")
            continue
        session.observe(chk.id, answer)
        p = session.probabilities
        top = sorted(p, key=lambda k: -p[k])[:3]
        emit("  now: " + ", ".join(f"{'no fault' if k == 'no_fault' else k} {p[k]:.2f}"
                                   for k in top))
    if ended:
        made = [f"{s.check}={s.outcome}" for s in session.steps if s.outcome != "skip"]
        skipped = [s.check for s in session.steps if s.outcome == "skip"]
        emit(f"Session ended ({ended}) without a conclusion at {a.stop_at:g}; checks made: "
             + (", ".join(made) or "none") + (f"; skipped: {', '.join(skipped)}" if skipped
                                              else ""))
        if session.misfit:
            emit("  the readings fit no hypothesis of the knowledge base: 'no fault' is then "
                 "only its prior and is not concluded; identify the model on this engine's "
                 "healthy data")
    if a.format == "json":
        doc = session.to_dict()
        doc["ended"] = ended or "conclusion"
        print_out(dumps(doc, indent=2))
    last = session.diagnosis
    assert last is not None
    shown = diagnosis_kinds(last) | ({"inconclusive"} if ended else set())
    return 1 if fail_set(a) & shown else 0


def _ask(prompt: str, out: Any) -> str | None:
    """One answer from standard input (None at its end)."""
    print(prompt, end="", file=out, flush=True)
    line = sys.stdin.readline()
    if not line:
        print(file=out, flush=True)
        return None
    text = line.strip()
    if not sys.stdin.isatty():
        print(text, file=out, flush=True)       # a scripted answer is echoed
    return text
