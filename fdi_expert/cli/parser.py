"""The argparse tree of every command: options, their checks (a bad value is a usage error,
one line, exit 2), help pages and examples. Nothing here reads a file or imports the library
beyond the version."""

from __future__ import annotations

import argparse
from typing import Any

from .. import __version__
from .common import FAIL_ON, PROG, TROUBLESHOOT_FAIL_ON


class Usage(Exception):
    """A usage error: one line (the program and the message), exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> Any:  # usage errors: one line, exit 2
        raise Usage(f"{self.prog}: {message}")


def _level(q: argparse.ArgumentParser) -> None:
    """``--level P``: the level of a prediction interval (prognose, fleet prognose)."""
    q.add_argument("--level", type=_probability, default=0.9, metavar="P",
                   help="the level of the prediction interval (default 0.9)")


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


def _number(cast: Any, ok: Any, expected: str, name: str) -> Any:
    """An argparse type: ``cast`` the text, ``ok`` the value, else a usage error saying what
    was ``expected`` (the text quoted when it is not a number at all)."""
    def parse(text: str) -> Any:
        try:
            v = cast(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None
        if not ok(v):
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text}")
        return v
    parse.__name__ = name                 # argparse names the type in its messages
    return parse


_count = _number(int, lambda v: v >= 1, "a whole number of at least 1", "count")
_probability = _number(float, lambda v: 0.0 < v < 1.0, "a number in (0, 1)", "probability")
_stop_at = _number(float, lambda v: 0.5 <= v < 1.0, "a probability in [0.5, 1)", "probability")
_percent_severity = _number(float, lambda v: 0.0 < v <= 50.0, "a percentage in (0, 50]",
                            "percentage")
_positive = _number(float, lambda v: 0.0 < v < float("inf"), "a positive number", "positive")


def _source_address(text: str) -> int:
    try:
        v = int(text, 0)
    except ValueError:
        v = -1
    if not 0 <= v <= 0xFF:
        raise argparse.ArgumentTypeError(f"expected a J1939 source address, 0..255 or "
                                         f"0x00..0xFF, got {text!r}")
    return v


_source_address.__name__ = "--source-address"


def _fail_on(choices: tuple[str, ...]) -> Any:
    def parse(text: str) -> list[str]:
        items = [t.strip() for t in text.split(",") if t.strip()]
        bad = [t for t in items if t not in choices]
        if bad or not items:
            raise argparse.ArgumentTypeError(f"expected one or more of {', '.join(choices)} "
                                             f"(comma-separated), got {text!r}")
        return items
    parse.__name__ = "--fail-on"          # argparse names the type in its messages
    return parse


def _diagnoser_args(q: argparse.ArgumentParser, when: str,
                    fail_on: tuple[str, ...] = FAIL_ON) -> None:
    q.add_argument("--model", metavar="MODEL.yaml", help="model file (default: shipped)")
    q.add_argument("--kb", metavar="KB.yaml", help="knowledge base (default: shipped)")
    q.add_argument("--threshold", type=_probability, default=0.5,
                   help="status is 'fault' when p_no_fault is below this (default 0.5)")
    q.add_argument("--fail-on", type=_fail_on(fail_on), action="append", default=[],
                   metavar="WHAT", help=f"exit 1 when {when}: {', '.join(fail_on)} "
                                        "(comma-separated or repeated)")


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``fdi-expert`` and its subcommands."""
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
    q.add_argument("--shape", choices=("samples", "logbook", "means"), default=None,
                   help="what the rows are, when the data cannot tell: repeated samples at "
                        "steady points, single settled samples (a logbook), or means (a "
                        "historian); default: recognised from the rows")
    q.add_argument("--averaging", type=_positive, default=None, metavar="S",
                   help="each row is a mean over S seconds (a historian's)")
    q.add_argument("--calibration", default=None, metavar="RUN.csv",
                   help="a longer healthy run, logged as the monitor will read it (e.g. a day "
                        "at 1 Hz): measures the noise and the temperatures' wander the "
                        "identification data cannot show (nothing is fitted on it)")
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
    q.add_argument("--pairs", metavar="FA+FB[,...]",
                   help="two faults present together, simulated at once (eq. 15-22 "
                        "together), every variant of each, beside the two single rows added; "
                        "'all' for every pair, e.g. --pairs F3+F1,F3+F6")
    q.add_argument("--severity", type=_percent_severity, default=1.0, metavar="PCT",
                   help="the size of each variation in percent (default 1, the paper's)")
    _fmt(q)

    q = _sub(sp, "diagnose", "rank the faults F1-F6 for each snapshot",
             "fdi-expert diagnose shipped:examples/snapshot.json")
    q.add_argument("snapshot", metavar="SNAPSHOT.json", help="a JSON object or array ('-': stdin)")
    _diagnoser_args(q, "a snapshot has that status, a probable sensor problem or invalid "
                    "channel (sensor), or probable changed conditions (condition)")
    q.add_argument("--observe", action="append", default=[], metavar="CHECK=OUTCOME",
                   help="the outcome of a check made on the engine (repeatable), e.g. "
                        "leak_inspection=not_found; see 'fdi-expert kb checks'")
    q.add_argument("--verbose", action="store_true",
                   help="for an array, the full report of every snapshot after the summary")
    _fmt(q)

    q = _sub(sp, "troubleshoot", "from a diagnosis to a confirmed fault: the next best check, "
             "its outcome, the updated ranking, until one fault passes --stop-at",
             "fdi-expert troubleshoot shipped:examples/snapshot.json\n"
             "  fdi-expert troubleshoot --results results.csv --at 1054")
    q.add_argument("snapshot", metavar="SNAPSHOT.json", nargs="?", default=None,
                   help="one snapshot (a JSON object)")
    q.add_argument("--results", metavar="RESULTS.csv",
                   help="instead of a snapshot: a monitor's results, from the evidence at the "
                        "strongest row of an episode")
    q.add_argument("--at", metavar="TIME",
                   help="with --results: a time of the episode (as monitor prints it, seconds or "
                        "ISO 8601), or of a row outside any (default: the last episode)")
    _diagnoser_args(q, "the session's last diagnosis shows it (as for diagnose), or the "
                    "session ends without a conclusion (inconclusive)", TROUBLESHOOT_FAIL_ON)
    q.add_argument("--observe", action="append", default=[], metavar="CHECK=OUTCOME",
                   help="outcomes already known (repeatable)")
    q.add_argument("--stop-at", type=_stop_at, default=0.95, metavar="P",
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
    q.add_argument("--source-address", type=_source_address, default=None, metavar="SA",
                   help="with --can: the source address of the engine's ECU, e.g. 0x00 "
                        "(default: the first seen, kept for every parameter)")
    q.add_argument("--idle-exit", type=_positive, default=None, metavar="S",
                   help="with --can: end cleanly once the bus has been quiet for S seconds "
                        "(default: listen until interrupted)")
    _diagnoser_args(q, "a fault or anomaly episode occurs, a row is indeterminate (warming "
                    "up after a start or a gap is not), a sensor problem is probable or a "
                    "channel invalid on a row (sensor), or changed conditions are probable on "
                    "a row (condition)")
    q.add_argument("--threads", type=int, choices=(1, 2), default=None,
                   help="for a file: 2 overlaps the next chunk's first stages with this chunk's "
                        "later stages and writing, and reads the file ahead, on two cores (the "
                        "same results); 1 keeps to one core (default: 2 where the machine has "
                        "two cores or more)")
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

    q = _sub(sp, "prognose", "how bad and how soon: each fault's severity trended over "
             "running hours and the running hours left to its limit (kb limits)",
             "fdi-expert prognose results.csv")
    q.add_argument("results", metavar="RESULTS.csv", help="results of 'fdi-expert monitor' "
                   "(CSV or Parquet; - reads CSV from standard input)")
    q.add_argument("--model", metavar="MODEL.yaml", help="model file the monitor used "
                   "(default: shipped)")
    q.add_argument("--kb", metavar="KB.yaml", help="knowledge base the monitor used (default: "
                   "shipped): names and limits")
    _level(q)
    _fmt(q)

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
    q.add_argument("--source-address", type=_source_address, default=None, metavar="SA",
                   help="the source address of the engine's ECU, e.g. 0x00 (default: the only "
                        "one sending the parameters; a log where two do is refused)")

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

    q = _sub(fsp, "prognose", "what is due on each engine of a fleet's results, most urgent "
             "first (the same code as 'fdi-expert prognose', each engine with its registry "
             "model and knowledge base)", "fdi-expert fleet prognose results/ --within 500")
    q.add_argument("results", metavar="RESULTS/", help="the --out of 'fdi-expert fleet monitor'")
    q.add_argument("--registry", metavar="ENGINES.yaml",
                   help="engine_id -> model and knowledge base (default: the one the run's "
                        "summary names, else the shipped ones)")
    q.add_argument("--within", type=_positive, default=500.0, metavar="H",
                   help="list the faults due within H running hours (default 500)")
    _level(q)
    _fmt(q)

    kb = _sub(sp, "kb", "build and check knowledge bases",
              "fdi-expert kb check knowledge/injection.yaml")
    ksp = kb.add_subparsers(dest="kb_command", metavar="KB_COMMAND", parser_class=_Parser)
    ksp.required = True
    q = _sub(ksp, "build", "signature table + expert layer -> knowledge base",
             "fdi-expert kb build --out knowledge/injection.yaml")
    q.add_argument("--model", metavar="MODEL.yaml")
    q.add_argument("--expert", metavar="EXPERT.yaml",
                   help="hand-written layer merged over the simulated one (default: "
                        "./knowledge/expert.yaml when the current directory has one, else the "
                        "shipped one)")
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
    q = _sub(ksp, "checks", "the checks an engineer can make (--observe CHECK=OUTCOME): cost "
             "and outcomes", "fdi-expert kb checks")
    q.add_argument("kb", metavar="KB.yaml", nargs="?", default=None,
                   help="knowledge base (default: shipped)")
    _fmt(q)
    q = _sub(ksp, "limits", "each fault's indicator and the limit at which it is due (the "
             "expert layer's limit:), and the severity that is on the model",
             "fdi-expert kb limits")
    q.add_argument("kb", metavar="KB.yaml", nargs="?", default=None,
                   help="knowledge base (default: shipped)")
    q.add_argument("--model", metavar="MODEL.yaml")
    _fmt(q)
    q = _sub(ksp, "compile", "build the Bayesian network with pgmpy, check it, export BIF/XMLBIF",
             "fdi-expert kb compile knowledge/injection.yaml --bif injection.bif")
    q.add_argument("kb", metavar="KB.yaml", nargs="?", default=None,
                   help="knowledge base (default: shipped)")
    q.add_argument("--bif", metavar="FILE.bif")
    q.add_argument("--xmlbif", metavar="FILE.xml")
    return p
