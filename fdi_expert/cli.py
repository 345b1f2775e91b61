"""The command line: parse, call the library, print. The one place that prints and exits.

Exit status (docs/interfaces.md §5): 0 done; 1 ``--fail-on`` matched; 2 usage error or bad input
(one line on stderr, no traceback); 130 interrupted (Ctrl-C or SIGTERM; a monitor saves its
state first).

Paths are taken as given. The shipped model, knowledge base, scenarios, campaigns and examples
are reached with the ``shipped:`` prefix (``shipped:examples/snapshot.json``), from any
directory.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path
from typing import Any, overload

from . import __version__
from .errors import FdiError, InputError, one_line
from .extras import require

PROG = "fdi-expert"
YAML_SUFFIXES = (".yaml", ".yml")
SERIES_SUFFIXES = (".csv", ".parquet")
SHIPPED = "shipped:"
FAIL_ON = ("fault", "anomaly", "indeterminate", "sensor")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> Any:  # usage errors: one line, exit 2
        raise _Usage(f"{self.prog}: {message}")


class _Usage(Exception):
    pass


class _Terminated(Exception):
    pass


def _fmt(p: argparse.ArgumentParser) -> None:
    p.add_argument("--format", choices=("text", "json"), default="text",
                   help="output format (default: text)")


def _sub(sp: Any, name: str, help_: str, example: str) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sp.add_parser(
        name, help=help_.replace("%", "%%"), description=help_,   # help is %-formatted
        epilog=f"example:\n  {example}",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    return p


def _fleet_args(q: argparse.ArgumentParser) -> None:
    q.add_argument("--registry", metavar="ENGINES.yaml",
                   help="engine_id -> model and knowledge base (default: the shipped ones)")
    q.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing Dask scheduler (default: a local cluster, one worker per "
                        "core)")
    q.add_argument("--workers", type=_count, default=None, metavar="N",
                   help="workers of the local cluster (default: the number of cores)")
    _fmt(q)


def _count(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number of at least 1, got {text!r}") \
            from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number of at least 1, got {text}")
    return v


def _probability(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), got {text!r}") from None
    if not 0.0 < v < 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), got {text}")
    return v


def _positive(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not v > 0 or v != v or v == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text}")
    return v


def _fail_on(text: str) -> list[str]:
    items = [t.strip() for t in text.split(",") if t.strip()]
    bad = [t for t in items if t not in FAIL_ON]
    if bad or not items:
        raise argparse.ArgumentTypeError(f"expected one or more of {', '.join(FAIL_ON)} "
                                         f"(comma-separated), got {text!r}")
    return items


def _diagnoser_args(q: argparse.ArgumentParser, when: str) -> None:
    q.add_argument("--model", metavar="MODEL.yaml", help="model file (default: shipped)")
    q.add_argument("--kb", metavar="KB.yaml", help="knowledge base (default: shipped)")
    q.add_argument("--threshold", type=_probability, default=0.5,
                   help="status is 'fault' when p_no_fault is below this (default 0.5)")
    q.add_argument("--fail-on", type=_fail_on, action="append", default=[], metavar="WHAT",
                   help=f"exit 1 when {when}: {', '.join(FAIL_ON)} (comma-separated or "
                        "repeated)")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Diagnostic expert system for the fuel injection system "
                "of marine Diesel engines.",
                epilog="example:\n  fdi-expert diagnose shipped:examples/snapshot.json\n\n"
                       "Shipped files (model, knowledge base, scenarios, campaigns, examples) "
                       "are reached\nwith the 'shipped:' prefix from any directory.",
                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sp = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sp.required = True

    q = _sub(sp, "identify", "fit the model constants, the grey-box correction and the residual "
             "uncertainty to healthy data",
             "fdi-expert identify bench.csv --out models/my-engine.yaml")
    q.add_argument("csv", metavar="HEALTHY.csv")
    q.add_argument("--out", required=True, metavar="MODEL.yaml")
    q.add_argument("--prior", metavar="MODEL.yaml",
                   help="model whose fixed constants and anchors are used (default: shipped)")
    q.add_argument("--name", default=None, help="name recorded in the model file")
    q.add_argument("--no-correction", action="store_true",
                   help="the physical model alone, without the grey-box correction")
    _fmt(q)

    q = _sub(sp, "simulate", "simulate a scenario (profile, faults, noise, lag) to a CSV series",
             "fdi-expert simulate shipped:scenarios/paper-bench.yaml --out bench.csv")
    q.add_argument("scenario", metavar="SCENARIO.yaml")
    q.add_argument("--out", required=True, metavar="SERIES.csv")
    q.add_argument("--model", metavar="MODEL.yaml")
    q.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    q.add_argument("--truth", action="store_true",
                   help="add a 'true_fault' column (ignored by monitor, used by evaluations)")

    q = _sub(sp, "signatures", "the fault -> symptom table of the paper's ±1 % variations",
             "fdi-expert signatures --format json")
    q.add_argument("--model", metavar="MODEL.yaml")
    _fmt(q)

    q = _sub(sp, "diagnose", "rank the faults F1-F6 for each snapshot",
             "fdi-expert diagnose shipped:examples/snapshot.json")
    q.add_argument("snapshot", metavar="SNAPSHOT.json", help="a JSON object or array ('-': stdin)")
    _diagnoser_args(q, "a snapshot has that status (or a sensor problem)")
    q.add_argument("--observe", action="append", default=[], metavar="CHECK=OUTCOME",
                   help="the outcome of a check made on the engine (repeatable), e.g. "
                        "leak_inspection=not_found; see 'fdi-expert kb checks'")
    q.add_argument("--verbose", action="store_true",
                   help="for an array, the full report of every snapshot after the summary")
    _fmt(q)

    q = _sub(sp, "troubleshoot", "from a diagnosis to a confirmed fault: the next best check, "
             "its outcome, the updated ranking, until one fault passes --stop-at",
             "fdi-expert troubleshoot shipped:examples/snapshot.json")
    q.add_argument("snapshot", metavar="SNAPSHOT.json", help="one snapshot (a JSON object)")
    _diagnoser_args(q, "the session ends without a conclusion")
    q.add_argument("--observe", action="append", default=[], metavar="CHECK=OUTCOME",
                   help="outcomes already known (repeatable)")
    q.add_argument("--stop-at", type=_probability, default=0.95, metavar="P",
                   help="stop when one hypothesis passes this probability (default 0.95)")
    _fmt(q)

    q = _sub(sp, "monitor", "diagnose a time series with persistence; one result row per input "
             "row (a file of any size, a live pipe '-' or a CAN bus)",
             "fdi-expert monitor bench.csv --out results.csv --plot results.png")
    q.add_argument("series", metavar="SERIES.csv", nargs="?", default=None,
                   help="a CSV file, '-' for rows arriving on standard input")
    q.add_argument("--can", metavar="INTERFACE:CHANNEL",
                   help="listen to a J1939 CAN bus instead (python-can, listen-only), e.g. "
                        "socketcan:can0, or udp_multicast:239.74.163.2 to try it without hardware")
    q.add_argument("--out", metavar="RESULTS.csv",
                   help="results file (default: standard output, CSV)")
    q.add_argument("--plot", metavar="FIG.png", help="evidence and posteriors over time")
    q.add_argument("--state", metavar="STATE.json",
                   help="save the monitor's state here (atomically) and resume from it")
    q.add_argument("--state-every", type=_positive, default=10.0, metavar="S",
                   help="seconds between state saves (default 10)")
    q.add_argument("--period", type=_positive, default=None, metavar="S",
                   help="with --can: the row period in seconds (default 1)")
    q.add_argument("--idle-exit", type=_positive, default=None, metavar="S",
                   help="with --can: end cleanly once the bus has been quiet for S seconds "
                        "(default: listen until interrupted)")
    _diagnoser_args(q, "an episode of that kind occurs (indeterminate: any such row)")
    q.add_argument("--no-progress", action="store_true", help="no progress on stderr")
    _fmt(q)

    q = _sub(sp, "report", "a self-contained HTML report of a monitor's results (status "
             "timeline, evidence and posteriors, episodes with their evidence and next checks)",
             "fdi-expert report results.csv --html report.html")
    q.add_argument("results", metavar="RESULTS.csv", help="results of 'fdi-expert monitor' "
                   "(CSV or Parquet)")
    q.add_argument("--html", required=True, metavar="REPORT.html", help="the report to write")
    q.add_argument("--model", metavar="MODEL.yaml", help="model file (default: shipped)")
    q.add_argument("--kb", metavar="KB.yaml", help="knowledge base the monitor used (default: "
                   "shipped): fault names and checks")
    q.add_argument("--title", help="the report's title (default: from the file name)")

    q = _sub(sp, "j1939", "SAE J1939 CAN logs", "fdi-expert j1939 decode engine.log --out "
             "series.csv")
    jsp = q.add_subparsers(dest="j1939_command", metavar="J1939_COMMAND", parser_class=_Parser)
    jsp.required = True
    q = _sub(jsp, "decode", "decode a candump -l / ASC / BLF log into a CSV series (one column "
             "per channel, edge units)", "fdi-expert j1939 decode engine.log --out series.csv")
    q.add_argument("log", metavar="LOG")
    q.add_argument("--out", required=True, metavar="SERIES.csv")
    q.add_argument("--period", type=_positive, default=1.0, metavar="S",
                   help="row period in seconds (default 1)")
    q.add_argument("--source-address", type=lambda s: int(s, 0), default=None, metavar="SA",
                   help="keep only frames from this source address (default: the first seen)")

    q = _sub(sp, "evaluate", "Monte-Carlo campaign through the full pipeline: detection, false "
             "alarms, isolation, confusion, delays, long healthy runs",
             "fdi-expert evaluate shipped:campaigns/default.yaml --compare my-edited-kb.yaml")
    q.add_argument("campaign", metavar="CAMPAIGN.yaml")
    q.add_argument("--model", metavar="MODEL.yaml", help="reference model (default: shipped)")
    q.add_argument("--kb", metavar="KB.yaml",
                   help="a knowledge base, or an expert layer (built over each engine's "
                        "model, as kb build --model does)")
    q.add_argument("--compare", metavar="KB2.yaml",
                   help="run the same campaign with this knowledge base or expert layer and "
                        "show the changes")
    _fmt(q)

    fl = _sub(sp, "fleet", "many engines' history (Parquet, hive layout) on a Dask cluster",
              "fdi-expert fleet monitor history/ --registry engines.yaml --out results/")
    fsp = fl.add_subparsers(dest="fleet_command", metavar="FLEET_COMMAND", parser_class=_Parser)
    fsp.required = True
    q = _sub(fsp, "monitor", "monitor every engine of HISTORY/engine_id=<id>/day=<YYYY-MM-DD>/"
             "*.parquet, each with its registry model and knowledge base; results in the same "
             "layout", "fdi-expert fleet monitor history/ --registry engines.yaml --out results/")
    q.add_argument("history", metavar="HISTORY/")
    q.add_argument("--out", required=True, metavar="RESULTS/")
    _fleet_args(q)
    q = _sub(fsp, "backtest", "the history run with an edited knowledge base and with the "
             "current one: the episodes gained, lost and changed, per engine",
             "fdi-expert fleet backtest history/ --kb edited.yaml --against knowledge/injection.yaml")
    q.add_argument("history", metavar="HISTORY/")
    q.add_argument("--kb", required=True, metavar="NEW.yaml", help="the edited knowledge base")
    q.add_argument("--against", metavar="OLD.yaml",
                   help="the base to compare with (default: each engine's, from the registry)")
    _fleet_args(q)

    kb = _sub(sp, "kb", "build and check knowledge bases",
              "fdi-expert kb check knowledge/injection.yaml")
    ksp = kb.add_subparsers(dest="kb_command", metavar="KB_COMMAND", parser_class=_Parser)
    ksp.required = True
    q = _sub(ksp, "build", "signature table + expert layer -> knowledge base",
             "fdi-expert kb build --out knowledge/injection.yaml")
    q.add_argument("--model", metavar="MODEL.yaml")
    q.add_argument("--expert", metavar="EXPERT.yaml",
                   help="hand-written layer merged over the simulated one (default: shipped)")
    q.add_argument("--out", required=True, metavar="KB.yaml")
    q = _sub(ksp, "check", "validate a knowledge base or an expert layer; errors name file, line "
             "and key path", "fdi-expert kb check knowledge/expert.yaml")
    q.add_argument("kb", metavar="KB.yaml")
    q.add_argument("--model", metavar="MODEL.yaml",
                   help="for an expert layer: the model it is built over (default: shipped)")
    q = _sub(ksp, "schema", "print the JSON Schema of knowledge base files (for editors)",
             "fdi-expert kb schema --expert > expert.schema.json")
    q.add_argument("--expert", action="store_true", help="the schema of an expert layer")
    q = _sub(ksp, "isolability", "detectability and isolability matrices, ambiguity groups, "
             "and which candidate sensor would split each group",
             "fdi-expert kb isolability knowledge/injection.yaml")
    q.add_argument("kb", metavar="KB.yaml", nargs="?", default=None,
                   help="knowledge base (default: shipped)")
    _fmt(q)
    q = _sub(ksp, "compile", "build the Bayesian network with pgmpy, check it, export BIF/XMLBIF",
             "fdi-expert kb compile knowledge/injection.yaml --bif injection.bif")
    q.add_argument("kb", metavar="KB.yaml", nargs="?", default=None,
                   help="knowledge base (default: shipped)")
    q.add_argument("--bif", metavar="FILE.bif")
    q.add_argument("--xmlbif", metavar="FILE.xml")
    return p


# -- helpers -----------------------------------------------------------------------------------

@overload
def resolve(path: str) -> str: ...
@overload
def resolve(path: None) -> None: ...
@overload
def resolve(path: str | None) -> str | None: ...
def resolve(path: str | None) -> str | None:
    """A path as given; ``shipped:REL`` is the shipped file REL (an error when there is none)."""
    if path is None:
        return None
    from .resources import resolve as resolve_shipped
    return resolve_shipped(path)


def _print(text: str) -> None:
    print(text)


def _warn(msg: str) -> None:
    print(f"{PROG}: warning: {msg}", file=sys.stderr)


def _dx(a: Any) -> Any:
    from .diagnosis import load_diagnoser
    return load_diagnoser(model=resolve(a.model), kb=resolve(a.kb), threshold=a.threshold)


def _fail_set(a: Any) -> set[str]:
    return {x for group in (a.fail_on or []) for x in group}


# -- commands ----------------------------------------------------------------------------------

def _cmd_identify(a: Any) -> int:
    from .io.files import atomic_write_text, check_output, sha256_file
    from .io.jsonout import dumps
    from .io.series import read_series
    from .model import load_engine
    from .model.identify import identify
    from .model.modelfile import dump_model

    src, prior_path = resolve(a.csv), resolve(a.prior)
    assert src is not None
    check_output(a.out, option="--out", inputs=(src, prior_path), suffixes=YAML_SUFFIXES)
    prior = load_engine(prior_path).file
    s = read_series(src)
    data = {"time": s.time, **s.channels} if s.time_monotonic else dict(s.channels)
    res = identify(data, prior=prior, source=src, sha256=sha256_file(src),
                   name=a.name or Path(a.out).stem, correct=not a.no_correction)
    for w in s.warnings:                # after the work: an error stays the only line
        _warn(w)
    for w in res.warnings:
        _warn(f"{src}: {w}")
    header = f"# Identified by fdi-expert identify from {a.csv}\n"
    atomic_write_text(a.out, dump_model(res.model, header))
    if a.format == "json":
        _print(dumps({"out": a.out, "rows_fit": res.n_fit, "rows_held_out": res.n_held_out,
                      "regions": res.n_regions, "inputs": list(res.model.inputs),
                      "channels": [{k: getattr(f, k) for k in f.__slots__} for f in res.fits]},
                     indent=2))
    else:
        _print(res.format())
        _print(f"wrote {a.out}")
    return 0


def _cmd_simulate(a: Any) -> int:
    import numpy as np

    from .channels import PAPER_SENSORS
    from .io.files import check_output
    from .io.parquet import write_series
    from .model import load_engine
    from .model.simulate import load_scenario, simulate

    scenario = resolve(a.scenario)
    assert scenario is not None
    check_output(a.out, option="--out", inputs=(scenario, resolve(a.model)),
                 suffixes=SERIES_SUFFIXES)
    model = load_engine(resolve(a.model))
    sc = load_scenario(scenario, model)
    if sc.model_path and not a.model:
        model = load_engine(resolve(sc.model_path))
        sc = load_scenario(scenario, model)
    if a.seed is not None:
        from dataclasses import replace
        sc = replace(sc, seed=a.seed)
    run = simulate(model, sc)
    cols = {"time": run["time"], **{ch: run[ch] for ch in PAPER_SENSORS}}
    if a.truth:
        cols["true_fault"] = np.asarray(run["true_fault"])
    write_series(a.out, cols)
    print(f"{PROG}: wrote {len(run['time'])} rows to {a.out}", file=sys.stderr)
    return 0


def _cmd_signatures(a: Any) -> int:
    from .io.jsonout import dumps
    from .model import load_engine
    from .signatures import format_table, signature_table

    rows = signature_table(load_engine(resolve(a.model)))
    _print(dumps([r.to_dict() for r in rows], indent=2) if a.format == "json"
           else format_table(rows))
    return 0


def _matches(results: list[Any], fail: set[str]) -> bool:
    for r in results:
        if r.status in fail:
            return True
        if "sensor" in fail and any(s.probability >= 0.5 for s in r.sensor_problems):
            return True
        if "sensor" in fail and any("sensor problem" in w for w in r.warnings):
            return True
    return False


def _cmd_diagnose(a: Any) -> int:
    from .io.jsonout import dumps
    from .io.snapshot import read_snapshots
    from .report.text import format_diagnosis, format_summary

    snaps, is_array = read_snapshots(resolve(a.snapshot) or "-")
    dx = _dx(a)
    obs = _observations(a.observe)
    results = [dx.diagnose(s, observations=obs) for s in snaps]
    if a.format == "json":
        body = [r.to_dict() for r in results]
        _print(dumps(body if is_array else body[0], indent=2))
    elif is_array:
        parts = [format_summary(results)]
        if a.verbose:
            parts += [format_diagnosis(r, dx.kb, splits=dx.isolability.splits) for r in results]
        _print("\n\n".join(parts))
    else:
        _print(format_diagnosis(results[0], dx.kb, splits=dx.isolability.splits))
    return 1 if _matches(results, _fail_set(a)) else 0


def _observations(items: list[str]) -> dict[str, str]:
    from .reasoning.checks import parse_observation
    obs: dict[str, str] = {}
    for text in items:
        cid, outcome = parse_observation(text)
        if cid in obs and obs[cid] != outcome:
            raise InputError(f"--observe: {cid} given twice ({obs[cid]}, {outcome})")
        obs[cid] = outcome
    return obs


def _cmd_troubleshoot(a: Any) -> int:
    from .io.jsonout import dumps
    from .io.snapshot import read_snapshots
    from .report.text import format_checks, format_diagnosis
    from .troubleshoot import Session

    path = resolve(a.snapshot) or "-"
    snaps, is_array = read_snapshots(path)
    if is_array and len(snaps) != 1:
        raise InputError(f"{path}: troubleshoot takes one snapshot; this file has "
                         f"{len(snaps)} (diagnose them with 'fdi-expert diagnose')")
    dx = _dx(a)
    if not dx.kb.checks:
        raise InputError(f"{dx.kb.path}: this knowledge base has no checks (checks: in the "
                         "expert layer)")
    session = Session(dx, snaps[0], stop_at=a.stop_at)
    for cid, outcome in _observations(a.observe).items():
        session.observe(cid, outcome)
    # the dialogue goes to stdout, or to stderr when stdout carries the JSON transcript
    say = sys.stderr if a.format == "json" else sys.stdout

    def emit(text: str = "") -> None:
        print(text, file=say, flush=True)

    d = session.diagnosis
    assert d is not None
    emit(format_diagnosis(d, dx.kb, splits=dx.isolability.splits, checks=False))
    if d.status == "indeterminate":
        emit("No diagnosis: nothing to troubleshoot from this snapshot.")
        if a.format == "json":
            doc = session.to_dict()
            doc["ended"] = "indeterminate"
            _print(dumps(doc, indent=2))
        return 1 if "indeterminate" in _fail_set(a) else 0
    ended = "answers ended"
    while True:
        c = session.conclusion
        if c is not None:
            who = ("no fault (a healthy engine and sensors)" if c[0] == "no_fault"
                   else f"{c[0]} {dx.kb.fault(c[0]).name}")
            emit(f"\nCONCLUSION: {who}, p = {c[1]:.2f}, after {len(session.steps)} check(s), "
                 f"{session.minutes:g} min")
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
    if a.format == "json":
        doc = session.to_dict()
        doc["ended"] = ended or "conclusion"
        _print(dumps(doc, indent=2))
    return 1 if ended and _fail_set(a) & {"fault", "anomaly", "indeterminate", "sensor"} else 0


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


def _progress(enabled: bool) -> Any:
    state = {"last": 0.0}

    def show(rows: int, final: bool = False) -> None:
        import time as _t
        if not enabled:
            return
        now = _t.monotonic()
        if final or now - state["last"] >= 0.5:
            state["last"] = now
            end = "\n" if final else ""
            print(f"\r{PROG}: monitor: {rows:,} rows", end=end, file=sys.stderr, flush=True)
    return show


def _cmd_monitor(a: Any) -> int:
    from .io.files import atomic_path, check_output
    from .io.jsonout import dumps
    from .io.parquet import ParquetAppender, open_series
    from .io.series import CsvAppender
    from .monitor import Monitor, MonitorResult
    from .monitor.driver import MonitorRun, describe_change, load_run_state
    from .monitor.result import format_time

    PLOT_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")

    if a.idle_exit is not None and a.can is None:
        raise InputError("monitor: --idle-exit applies to --can only")
    if a.period is not None and a.can is None:
        raise InputError("monitor: --period applies to --can only (a series has its own times)")
    if (a.series is None) == (a.can is None):
        raise InputError("monitor: give a series (a CSV file, or '-' for standard input) or "
                         "--can INTERFACE:CHANNEL, not both")
    if a.can is not None:
        require("can", what=f"{PROG} monitor --can")
    source = resolve(a.series) if a.series else None
    inputs = (source, resolve(a.model), resolve(a.kb))
    if a.out:
        check_output(a.out, option="--out", inputs=inputs, suffixes=SERIES_SUFFIXES)
        if a.state and a.out.lower().endswith(".parquet"):
            raise InputError(f"{a.out}: --out: a resumable run (--state) writes CSV results "
                             "(they are appended and cut back on a restart); use a .csv file")
    if a.plot:
        check_output(a.plot, option="--plot", inputs=inputs + (a.out,), suffixes=PLOT_SUFFIXES)
    if a.state:
        check_output(a.state, option="--state", inputs=inputs + (a.out, a.plot),
                     suffixes=(".json",))
    if a.format == "json" and not a.out:
        raise InputError("monitor: --format json prints a summary on standard output; give "
                         "--out for the results")
    dx = _dx(a)
    mon = Monitor(dx)
    names = {f.id: f.name for f in dx.kb.faults}
    streaming = source == "-" or a.can is not None
    resume = load_run_state(a.state, mon) if a.state else None
    out_bytes, origin, out_sha256 = resume if resume else (None, None, None)
    if resume and a.out and out_bytes is None:
        raise InputError(f"{a.state}: the state was saved by a run that wrote no results file "
                         f"(its rows went to standard output); {a.out} would miss them (start "
                         "without the state, or resume without --out)")
    keep: list[MonitorResult] = []

    def on_result(res: MonitorResult, _text: Any) -> None:
        if a.plot:
            keep.append(res)
        if streaming:
            for c in res.changes:
                print(f"{PROG}: {describe_change(c, origin=run.time_origin)}", file=sys.stderr,
                      flush=True)
            for e in res.episodes:
                if e.end is not None:
                    print(f"{PROG}: episode {e.describe(names, when).strip()}",
                          file=sys.stderr, flush=True)
        bar(mon.rows_seen)

    def when(t: float) -> str:
        return format_time(t, run.time_origin)

    out_was_new = bool(a.out) and not Path(a.out).exists()
    bar = _progress(not a.no_progress and not streaming and sys.stderr.isatty())
    # results: a whole file written through a rename; a resumable or live run appended
    tmp_ctx = None
    if a.out and not a.state and not streaming:
        writer: Any
        if a.out.lower().endswith(".parquet"):
            writer = ParquetAppender(a.out)
        else:
            tmp_ctx = atomic_path(a.out)
            writer = CsvAppender(tmp_ctx.__enter__())
    elif a.out:
        writer = CsvAppender(a.out, resume_at=out_bytes if resume else None,
                             resume_sha256=out_sha256, state=f"the monitor state {a.state}")
    else:
        writer = CsvAppender(sys.stdout.buffer)
    run = MonitorRun(mon, writer=writer, state_path=a.state, state_every_s=a.state_every,
                     on_result=on_result, time_origin=origin)
    # a file's warnings are shown after the run (an error is then the only line); a live
    # source's at once
    pending: list[str] = []
    say = _warn if streaming else pending.append
    ok = False
    try:
        if a.can:
            _monitor_can(run, a)
        elif source == "-":
            _monitor_stdin(run, origin)
        else:
            assert source is not None
            reader = open_series(source, require_monotonic=True, time_origin=origin)
            for w in reader.header.warnings:
                say(w)
            for chunk in reader:
                for w in chunk.warnings:
                    if w not in reader.header.warnings:
                        say(w)
                run.feed(chunk, time_origin=reader.time_origin)
        ok = True
    finally:
        bar(mon.rows_seen, final=True)
        # a run that failed before deciding any row leaves no state and no results file
        nothing = not ok and resume is None and run.summary.rows_out == 0
        if a.state and not nothing:
            run.save()
        writer.close(ok)
        if nothing and a.out and out_was_new and tmp_ctx is None:
            Path(a.out).unlink(missing_ok=True)
        if tmp_ctx is not None:
            if ok:
                tmp_ctx.__exit__(None, None, None)
            else:
                tmp_ctx.__exit__(Exception, Exception(), None)
    for w in pending:
        _warn(w)
    where = "<stdin>" if source == "-" else (source or a.can)
    for w in mon.warnings():
        _warn(f"{where}: {w}")
    episodes = run.episodes()
    if a.plot and keep:
        from .report.plot import plot
        plot(MonitorResult.concat(keep), a.plot, threshold_z=dx.kb.membership["threshold_z"],
             title=Path(source).name if source and source != "-" else str(a.can or "stdin"))
    rows = run.summary.rows_out
    if a.format == "json":
        _print(dumps({"rows": rows, "rows_skipped": run.summary.rows_skipped, "out": a.out,
                      "episodes": [e.to_dict() for e in episodes],
                      "warnings": list(mon.warnings())}, indent=2))
    elif not streaming or a.out:
        lines = [f"{rows} rows" + (f" ({run.summary.rows_skipped} already covered by the state, "
                                    "skipped)" if run.summary.rows_skipped else "")
                 + f", {len(episodes)} episode(s)" + (f"; results in {a.out}" if a.out else "")]
        lines += [e.describe(names, when) for e in episodes]
        # standard output carries the result rows when there is no --out
        print("\n".join(lines), file=sys.stdout if a.out else sys.stderr)
    fail = _fail_set(a)
    hit = (("fault" in fail and any(e.kind == "fault" for e in episodes))
           or ("anomaly" in fail and any(e.kind == "anomaly" for e in episodes))
           or ("indeterminate" in fail and run.summary.indeterminate_rows > 0)
           or ("sensor" in fail and any("sensor problem" in w or "probable" in w
                                        for w in mon.warnings())))
    return 1 if hit else 0


def _monitor_stdin(run: Any, origin: str | None) -> None:
    """Rows as they arrive on standard input: every complete line read is decided and written
    at once."""
    import copy
    import os

    from .io.series import LineParser
    fd = sys.stdin.fileno()
    buf = b""
    parser = None
    rows = 0
    while True:
        try:
            data = os.read(fd, 1 << 16)
        except InterruptedError:
            continue
        if not data:
            break
        buf += data
        if b"\n" not in buf:
            continue
        *complete, buf = buf.split(b"\n")
        lines = [ln.decode("utf-8", errors="replace").rstrip("\r") for ln in complete]
        if parser is None:
            parser = LineParser(lines[0], source="<stdin>", time_origin=origin)
            for w in parser.header.warnings:
                _warn(w)
            lines = lines[1:]
        before = copy.deepcopy(parser)
        try:
            chunk = parser.parse(lines)         # blank lines counted, so errors name the line
        except InputError:
            # the rows before the bad one are decided and written first, then it is reported
            for line in lines:
                one = before.parse([line])      # raises again at the bad line
                if one.time.size:
                    run.feed(one, time_origin=before.time_origin)
            raise
        if chunk.time.size:
            rows += chunk.time.size
            run.feed(chunk, time_origin=parser.time_origin)
    rest = buf.decode("utf-8", errors="replace").strip()
    if rest:
        if parser is None:
            raise InputError("<stdin>:1: a header row and no data rows")
        chunk = parser.parse([rest])
        rows += chunk.time.size
        run.feed(chunk, time_origin=parser.time_origin)
    elif parser is None:
        raise InputError("<stdin>: no input; expected a CSV header row and rows")
    if rows == 0:
        raise InputError("<stdin>: no data rows after the header")


def _monitor_can(run: Any, a: Any) -> None:
    """Rows decoded from a live J1939 bus (listen-only) until interrupted or the bus closes."""
    import numpy as np

    from .io.j1939 import CHANNEL_IDS, iter_bus
    for t, row in iter_bus(a.can, period_s=a.period or 1.0, idle_exit_s=a.idle_exit):
        run.feed_rows(np.array([t]), {ch: np.array([row.get(ch, np.nan)]) for ch in CHANNEL_IDS})


def _cmd_report(a: Any) -> int:
    from .diagnosis import load_diagnoser
    from .io.files import check_output
    from .report.html import read_results, write_html

    src = resolve(a.results)
    assert src is not None
    check_output(a.html, option="--html", inputs=(src,), suffixes=(".html", ".htm"))
    results = read_results(src)
    dx = load_diagnoser(model=resolve(a.model), kb=resolve(a.kb))
    write_html(results, a.html, dx=dx, threshold_z=dx.kb.membership["threshold_z"],
               title=a.title or "")
    r = results.result
    print(f"{PROG}: wrote {a.html} ({len(r):,} rows, {len(r.episodes)} episode(s))",
          file=sys.stderr)
    return 0


def _cmd_j1939(a: Any) -> int:
    require("can", what=f"{PROG} j1939 decode")
    from .io.files import check_output
    from .io.j1939 import decode_log
    from .io.parquet import write_series

    log = resolve(a.log)
    assert log is not None
    check_output(a.out, option="--out", inputs=(log,), suffixes=SERIES_SUFFIXES)
    import warnings as _warnings
    with _warnings.catch_warnings(record=True) as caught:
        _warnings.simplefilter("always")
        cols = decode_log(log, period_s=a.period, source_address=a.source_address)
    write_series(a.out, cols)
    for w in dict.fromkeys(str(c.message) for c in caught):     # one line each, after the work
        _warn(w if w.startswith(str(log)) else f"{log}: {w}")
    print(f"{PROG}: wrote {len(cols['time'])} rows to {a.out}", file=sys.stderr)
    return 0


def _cmd_evaluate(a: Any) -> int:
    from .evaluate import calibration_note, format_report, load_campaign, run_campaign
    from .io.jsonout import dumps
    from .knowledge.base import load_kb
    from .model import load_engine

    camp = load_campaign(resolve(a.campaign) or "")
    model = load_engine(resolve(a.model))
    note = calibration_note(camp)
    if note:
        print(f"{PROG}: {note}", file=sys.stderr)

    def knowledge(path: str | None, option: str) -> dict[str, Any]:
        """--kb / --compare: a knowledge base (used as it is) or an expert layer (built over
        each configuration's model)."""
        from .errors import KnowledgeBaseError
        from .io.yamlio import load_yaml
        from .knowledge.base import EXPERT_KIND
        if path is None:
            return {}
        p = resolve(path)
        assert p is not None
        data = load_yaml(p, error=KnowledgeBaseError)
        if isinstance(data, dict) and data.get("kind") == EXPERT_KIND:
            return {"expert": p}          # validated when it is built over the first model
        kb = load_kb(p)
        if camp.kb_from_model and camp.identify:
            _warn(f"{option} {path}: a knowledge base replaces the campaign's per-engine builds "
                  "(kb_from_model); give an expert layer to have it built over each engine's "
                  "model")
        return {"kb": kb}

    base = run_campaign(camp, model=model, **knowledge(a.kb, "--kb"))
    if a.compare is None:
        _print(dumps(base, indent=2) if a.format == "json" else format_report(base))
        return 0
    new = run_campaign(camp, model=model, **knowledge(a.compare, "--compare"))
    if a.format == "json":
        _print(dumps({"base": base, "compare": new}, indent=2))
    else:
        _print(f"with {a.compare}; changes against {a.kb or 'the base knowledge base'} in "
               "parentheses (percentage points for rates, the figure's own unit otherwise)\n"
               + format_report(new, against=base))
    return 0


def _kb_path(a: Any) -> str:
    from .diagnosis import default_kb_path
    return resolve(a.kb) if a.kb is not None else str(default_kb_path())


def _kb_check(a: Any) -> int:
    from .errors import KnowledgeBaseError
    from .io.yamlio import load_yaml
    from .knowledge.base import EXPERT_KIND, kb_from_data
    from .knowledge.isolability import isolability

    path = _kb_path(a)
    data = load_yaml(path, error=KnowledgeBaseError)
    if isinstance(data, dict) and data.get("kind") == EXPERT_KIND:
        from .channels import ESTIMATED
        from .knowledge.build import build_checked
        from .model import load_engine
        _text, kb = build_checked(load_engine(resolve(a.model)), path,
                                  out=f"<knowledge base built from {path}>", channels=ESTIMATED)
        what = "expert layer (checked on its own, then built over the model)"
    else:
        from .io.files import sha256_file
        kb = kb_from_data(data, path=path, sha256=sha256_file(path))
        what = "knowledge base"
    for g in isolability(kb).groups:
        if len(g) > 1:
            _warn(f"{path}: faults {', '.join(g)} cannot be told apart (ambiguity group; see "
                  "'fdi-expert kb isolability')")
    for f in kb.faults:
        if f.kind != "engine":          # a sensor problem shows on its own channel by nature
            continue
        for v in f.variants:
            if len(v.symptoms) == 1:
                _warn(f"{path}: variant {v.id} rests on a single symptom ({v.symptoms[0].channel})")
    _print(f"{path}: ok, {what} ({len(kb.faults)} faults, {len(kb.variants)} variants, "
           f"{len(kb.channels)} channels)")
    return 0


def _kb_schema(a: Any) -> int:
    from .io.jsonout import dumps
    from .knowledge.schema import expert_json_schema, kb_json_schema
    _print(dumps(expert_json_schema() if a.expert else kb_json_schema(), indent=2))
    return 0


def _kb_isolability(a: Any) -> int:
    from .io.jsonout import dumps
    from .knowledge.base import load_kb
    from .knowledge.isolability import format_isolability, isolability

    iso = isolability(load_kb(_kb_path(a)))
    _print(dumps(iso.to_dict(), indent=2) if a.format == "json" else format_isolability(iso))
    return 0


def _kb_compile(a: Any) -> int:
    from .io.files import check_output
    from .knowledge.base import load_kb
    from .reasoning.compiled import compile_network
    from .reasoning.network import to_pgmpy, write_network

    path = _kb_path(a)
    for opt, out, suffixes in (("--bif", a.bif, (".bif",)),
                               ("--xmlbif", a.xmlbif, (".xml", ".xmlbif"))):
        if out:
            check_output(out, option=opt, inputs=(path,), suffixes=suffixes)
    kb = load_kb(path)
    net = compile_network(kb)
    bn = to_pgmpy(net, kb.checks)
    for fmt, out in (("bif", a.bif), ("xmlbif", a.xmlbif)):
        if out:
            write_network(bn, out, fmt=fmt)
            print(f"{PROG}: wrote {out} ({fmt}, read back by pgmpy)", file=sys.stderr)
    cond = (f", a condition node with {len(net.conditions)} states"
            if len(net.conditions) > 1 else "")
    _print(f"{path}: network checked by pgmpy: a hypothesis node with {len(net.hypotheses)} "
           f"states{cond}, {len(net.channels)} symptom nodes, {len(kb.checks)} check nodes")
    return 0


def _kb_build(a: Any) -> int:
    from .channels import ESTIMATED
    from .io.files import atomic_write_text, check_output
    from .knowledge.build import build_checked
    from .model import load_engine
    from .resources import shipped

    expert_path = resolve(a.expert) or str(shipped("knowledge/expert.yaml"))
    check_output(a.out, option="--out", inputs=(expert_path, resolve(a.model)),
                 suffixes=YAML_SUFFIXES)
    text, _kb = build_checked(load_engine(resolve(a.model)), expert_path, out=a.out,
                              channels=ESTIMATED)
    atomic_write_text(a.out, text)
    print(f"{PROG}: wrote {a.out}", file=sys.stderr)
    return 0


def _cmd_kb(a: Any) -> int:
    return {"check": _kb_check, "schema": _kb_schema, "isolability": _kb_isolability,
            "compile": _kb_compile, "build": _kb_build}[a.kb_command](a)


def _fleet_progress(p: dict[str, Any]) -> None:
    dash = f"; dashboard {p['dashboard']}" if p.get("dashboard") else ""
    print(f"{PROG}: fleet: {p['done']}/{p['engines']} engine(s) done ({p['engine_id']}), "
          f"{p['rows']:,} rows{dash}", file=sys.stderr, flush=True)


def _cmd_fleet(a: Any) -> int:
    require("fleet", what=f"{PROG} fleet {a.fleet_command}")
    from .fleet import fleet_backtest, fleet_monitor
    from .fleet.report import format_backtest, format_fleet
    from .io.jsonout import dumps

    if a.fleet_command == "monitor":
        r = fleet_monitor(a.history, out=a.out, registry=resolve(a.registry),
                          scheduler=a.scheduler, workers=a.workers, progress=_fleet_progress)
        _print(dumps(r, indent=2) if a.format == "json" else format_fleet(r))
        return 2 if r["total"]["failed"] else 0
    r = fleet_backtest(a.history, kb=a.kb, against=a.against, registry=resolve(a.registry),
                       scheduler=a.scheduler, workers=a.workers, progress=_fleet_progress)
    _print(dumps(r, indent=2) if a.format == "json" else format_backtest(r))
    return 2 if any("error" in e for e in r["engines"]) else 0


_COMMANDS = {"identify": _cmd_identify, "simulate": _cmd_simulate, "signatures": _cmd_signatures,
             "diagnose": _cmd_diagnose, "monitor": _cmd_monitor, "j1939": _cmd_j1939,
             "evaluate": _cmd_evaluate, "kb": _cmd_kb, "fleet": _cmd_fleet,
             "troubleshoot": _cmd_troubleshoot, "report": _cmd_report}


def _on_term(_sig: int, _frame: Any) -> None:
    raise _Terminated()


class _Stderr:
    """Standard error that a vanished reader cannot stop: messages are for the engineer, the
    results are the job. Once a write fails (the pipe closed), later messages are dropped and
    the run goes on."""

    def __init__(self, f: Any):
        self.f, self.ok = f, True

    def write(self, text: str) -> int:
        if self.ok:
            try:
                return int(self.f.write(text))
            except (BrokenPipeError, OSError, ValueError):
                self.ok = False
        return len(text)

    def flush(self) -> None:
        if self.ok:
            try:
                self.f.flush()
            except (BrokenPipeError, OSError, ValueError):
                self.ok = False

    def __getattr__(self, name: str) -> Any:
        return getattr(self.f, name)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status (docs/interfaces.md §5)."""
    saved = sys.stderr
    sys.stderr = _Stderr(saved)  # type: ignore[assignment]
    try:
        return _main(argv)
    finally:
        sys.stderr = saved


def _main(argv: list[str] | None) -> int:
    parser = build_parser()
    try:
        try:
            a = parser.parse_args(argv)
        except _Usage as exc:
            print(f"{exc} (see '{PROG} --help')", file=sys.stderr)
            return 2
        except SystemExit as exc:   # --help, --version
            return int(exc.code or 0)
        previous = None
        try:
            previous = signal.signal(signal.SIGTERM, _on_term)
        except ValueError:          # not the main thread
            pass
        try:
            return _COMMANDS[a.command](a)
        finally:
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)
    except FdiError as exc:
        print(f"{PROG}: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, _Terminated):
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        try:
            sys.stdout = None       # type: ignore[assignment]
        except Exception:           # pragma: no cover
            pass
        return 0


def entry() -> None:
    sys.exit(main())


if __name__ == "__main__":
    entry()
