"""The command line: parse, call the library, print. The one place that prints and exits.

Exit status (interfaces.md §5): 0 done; 1 ``--fail-on fault`` matched; 2 usage error or bad
input (one line on stderr, no traceback); 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .errors import FdiError

PROG = "fdi-expert"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # usage errors: one line, exit 2
        raise _Usage(f"{self.prog}: {message}")


class _Usage(Exception):
    pass


def _fmt(p: argparse.ArgumentParser) -> None:
    p.add_argument("--format", choices=("text", "json"), default="text",
                   help="output format (default: text)")


def _sub(sp, name: str, help_: str, example: str) -> argparse.ArgumentParser:
    return sp.add_parser(name, help=help_, description=help_, epilog=f"example:\n  {example}",
                         formatter_class=argparse.RawDescriptionHelpFormatter)


def _probability(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), got {text!r}") from None
    if not 0.0 < v < 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), got {text}")
    return v


def _diagnoser_args(q: argparse.ArgumentParser, when: str) -> None:
    q.add_argument("--model", metavar="MODEL.yaml", help="model file (default: shipped)")
    q.add_argument("--kb", metavar="KB.yaml", help="knowledge base (default: shipped)")
    q.add_argument("--threshold", type=_probability, default=0.5,
                   help="status is 'fault' when p_no_fault is below this (default 0.5)")
    q.add_argument("--fail-on", choices=("fault",), default=None,
                   help=f"exit 1 when {when} status fault")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Diagnostic expert system for the fuel injection system "
                "of marine Diesel engines.",
                epilog="example:\n  fdi-expert diagnose examples/snapshot.json",
                formatter_class=argparse.RawDescriptionHelpFormatter)
    sp = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sp.required = True

    q = _sub(sp, "identify", "fit the model constants and residual noise to healthy bench data",
             "fdi-expert identify bench.csv --out models/my-engine.yaml")
    q.add_argument("csv", metavar="HEALTHY.csv")
    q.add_argument("--out", required=True, metavar="MODEL.yaml")
    q.add_argument("--prior", metavar="MODEL.yaml",
                   help="model whose fixed constants and anchors are used (default: shipped)")
    q.add_argument("--name", default=None, help="name recorded in the model file")
    _fmt(q)

    q = _sub(sp, "simulate", "simulate a scenario (profile, faults, noise, lag) to a CSV series",
             "fdi-expert simulate scenarios/paper-bench.yaml --out bench.csv")
    q.add_argument("scenario", metavar="SCENARIO.yaml")
    q.add_argument("--out", required=True, metavar="SERIES.csv")
    q.add_argument("--model", metavar="MODEL.yaml")
    q.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    q.add_argument("--truth", action="store_true",
                   help="add a 'true_fault' column (ignored by monitor, used by evaluations)")

    q = _sub(sp, "signatures", "the fault -> symptom table of the paper's ±1 %% variations",
             "fdi-expert signatures --format json")
    q.add_argument("--model", metavar="MODEL.yaml")
    _fmt(q)
    q = _sub(sp, "diagnose", "rank the faults F1-F6 for each snapshot",
             "fdi-expert diagnose examples/snapshot.json")
    q.add_argument("snapshot", metavar="SNAPSHOT.json", help="a JSON object or array ('-': stdin)")
    _diagnoser_args(q, "a snapshot has")
    _fmt(q)

    q = _sub(sp, "monitor", "diagnose a time series with persistence; one result row per input row",
             "fdi-expert monitor bench.csv --out results.csv --plot results.png")
    q.add_argument("series", metavar="SERIES.csv")
    q.add_argument("--out", required=True, metavar="RESULTS.csv")
    q.add_argument("--plot", metavar="FIG.png", help="residuals and posteriors over time")
    _diagnoser_args(q, "any row has")
    q.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    _fmt(q)

    q = _sub(sp, "evaluate", "Monte-Carlo campaign through the full pipeline: detection, false "
             "alarms, isolation, confusion, delays",
             "fdi-expert evaluate campaigns/default.yaml --compare my-edited-kb.yaml")
    q.add_argument("campaign", metavar="CAMPAIGN.yaml")
    q.add_argument("--model", metavar="MODEL.yaml", help="reference model (default: shipped)")
    q.add_argument("--kb", metavar="KB.yaml")
    q.add_argument("--compare", metavar="KB2.yaml",
                   help="run the same campaign with this knowledge base and show the changes")
    _fmt(q)

    kb = _sub(sp, "kb", "build and check knowledge bases", "fdi-expert kb check knowledge/injection.yaml")
    ksp = kb.add_subparsers(dest="kb_command", metavar="KB_COMMAND", parser_class=_Parser)
    ksp.required = True
    q = _sub(ksp, "build", "signature table + expert layer -> knowledge base",
             "fdi-expert kb build --out knowledge/injection.yaml")
    q.add_argument("--model", metavar="MODEL.yaml")
    q.add_argument("--expert", metavar="EXPERT.yaml",
                   help="hand-written layer merged over the simulated one (default: shipped)")
    q.add_argument("--out", required=True, metavar="KB.yaml")
    q = _sub(ksp, "check", "validate a knowledge base; errors name file, line and key path",
             "fdi-expert kb check knowledge/injection.yaml")
    q.add_argument("kb", metavar="KB.yaml")
    q = _sub(ksp, "schema", "print the JSON Schema of knowledge base files (for editors)",
             "fdi-expert kb schema > kb.schema.json")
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


def _resolve_shipped(path: str, folder: str) -> str:
    """A path as given, or the shipped file of that name when it does not exist here."""
    if path == "-" or Path(path).exists():
        return path
    from .resources import shipped
    alt = shipped(path if path.startswith(f"{folder}/") else f"{folder}/{path}")
    return str(alt) if alt.exists() else path


def _resolve_scenario(path: str) -> Path:
    p = Path(path)
    if p.exists():
        return p
    from .resources import shipped
    alt = shipped(path if path.startswith("scenarios/") else f"scenarios/{path}")
    return alt if alt.exists() else p


def _cmd_identify(a) -> int:
    from .model import load_engine
    from .model.identify import identify
    from .model.modelfile import dump_model
    from .series import read_series
    from .yamlio import atomic_write_text, sha256_file

    prior = load_engine(a.prior).file
    s = read_series(a.csv)
    for w in s.warnings:
        print(f"{PROG}: warning: {w}", file=sys.stderr)
    data = {"time": s.time, **s.channels} if s.time_monotonic else dict(s.channels)
    res = identify(data, prior=prior, source=a.csv, sha256=sha256_file(a.csv),
                   name=a.name or Path(a.out).stem)
    for w in res.warnings:
        print(f"{PROG}: warning: {a.csv}: {w}", file=sys.stderr)
    header = f"# Identified by fdi-expert identify from {a.csv}\n"
    atomic_write_text(a.out, dump_model(res.model, header))
    if a.format == "json":
        print(json.dumps({"out": a.out, "rows_fit": res.n_fit, "rows_held_out": res.n_held_out,
                          "channels": [f.__dict__ if hasattr(f, "__dict__") else
                                       {k: getattr(f, k) for k in f.__slots__} for f in res.fits]},
                         indent=2))
    else:
        print(res.format())
        print(f"wrote {a.out}")
    return 0


def _cmd_simulate(a) -> int:
    import numpy as np

    from .channels import MEASURED
    from .model import load_engine
    from .model.simulate import load_scenario, simulate
    from .series import write_csv

    model = load_engine(a.model)
    sc = load_scenario(_resolve_scenario(a.scenario), model)
    if sc.model_path and not a.model:
        model = load_engine(sc.model_path)
        sc = load_scenario(_resolve_scenario(a.scenario), model)
    if a.seed is not None:
        from dataclasses import replace
        sc = replace(sc, seed=a.seed)
    run = simulate(model, sc)
    cols = {"time": run["time"], **{ch: run[ch] for ch in MEASURED}}
    if a.truth:
        cols["true_fault"] = np.asarray(run["true_fault"])
    write_csv(a.out, cols)
    print(f"{PROG}: wrote {len(run['time'])} rows to {a.out}", file=sys.stderr)
    return 0


def _cmd_signatures(a) -> int:
    from .model import load_engine
    from .signatures import format_table, signature_table

    rows = signature_table(load_engine(a.model))
    if a.format == "json":
        print(json.dumps([r.to_dict() for r in rows], indent=2, ensure_ascii=False))
    else:
        print(format_table(rows))
    return 0


def _cmd_diagnose(a) -> int:
    from .diagnosis import load_diagnoser
    from .report import format_diagnosis
    from .snapshot import read_snapshots

    snaps, is_array = read_snapshots(_resolve_shipped(a.snapshot, "examples"))
    dx = load_diagnoser(model=a.model, kb=a.kb, threshold=a.threshold)
    results = [dx.diagnose(s) for s in snaps]
    if a.format == "json":
        body = [r.to_dict() for r in results]
        print(json.dumps(body if is_array else body[0], indent=2, ensure_ascii=False,
                         allow_nan=False, default=str).replace("NaN", "null"))
    else:
        print("\n\n".join(format_diagnosis(r, dx.kb, splits=dx.isolability.splits)
                           for r in results))
    if a.fail_on == "fault" and any(r.status == "fault" for r in results):
        return 1
    return 0


def _progress_bar(label: str, enabled: bool):
    def show(done: int, total: int) -> None:
        if not enabled or total <= 0:
            return
        w = 30
        k = int(w * done / total)
        end = "\n" if done >= total else ""
        print(f"\r{PROG}: {label} [{'#' * k}{'.' * (w - k)}] {done}/{total} rows", end=end,
              file=sys.stderr, flush=True)
    return show


def _cmd_monitor(a) -> int:
    from .diagnosis import load_diagnoser
    from .monitor import Monitor, plot
    from .series import read_series, write_csv

    s = read_series(_resolve_shipped(a.series, "examples"), require_monotonic=True)
    for w in s.warnings:
        print(f"{PROG}: warning: {w}", file=sys.stderr)
    if len(s) == 0:
        from .errors import InputError
        raise InputError(f"{s.source}: no data rows; expected a header and at least one row")
    dx = load_diagnoser(model=a.model, kb=a.kb, threshold=a.threshold)
    mon = Monitor(dx)
    bar = _progress_bar("monitor", not a.no_progress and len(s) >= 10_000)
    res = mon.run(s.time, s.channels, progress=bar)
    for w in res.warnings:
        print(f"{PROG}: warning: {s.source}: {w}", file=sys.stderr)
    df = res.to_frame()
    cols = {c: df[c].to_numpy() for c in df.columns}
    if s.time_text is not None:              # ISO 8601 in, the same times out
        cols["time"] = s.time_text
    write_csv(a.out, cols)
    if a.plot:
        plot(res, a.plot, threshold_z=dx.kb.membership["threshold_z"], title=Path(s.source).name)
    summary = [e.to_dict() for e in res.episodes]
    if a.format == "json":
        print(json.dumps({"rows": len(s), "out": a.out, "episodes": summary,
                          "warnings": list(res.warnings)}, indent=2))
    else:
        names = {f.id: f.name for f in dx.kb.faults}
        lines = [f"{len(s)} rows, {len(res.episodes)} episode(s); results in {a.out}"]
        for e in res.episodes:
            who = (f"{e.fault} {names[e.fault]}" if len(e.group) == 1 else
                   f"{', '.join(e.group)} (cannot be told apart by these sensors)")
            end = f"{e.end:g} s" if e.end is not None else "end of data"
            det = "".join(f", {k} {v}" for k, v in e.detail.items())
            lines.append(f"  {e.start:g} s - {end}: {who}{det}, peak p = {e.peak_probability:.2f}")
        print("\n".join(lines), file=sys.stderr)
    if a.fail_on == "fault" and res.episodes:
        return 1
    return 0


def _cmd_evaluate(a) -> int:
    from .diagnosis import default_kb_path
    from .evaluate import format_report, load_campaign, run_campaign
    from .knowledge.base import load_kb
    from .model import load_engine

    camp = load_campaign(_resolve_shipped(a.campaign, "campaigns"))
    model = load_engine(a.model)
    kb = load_kb(a.kb if a.kb else default_kb_path())
    other = load_kb(a.compare) if a.compare else None
    base = run_campaign(camp, model=model, kb=kb)
    if other is None:
        print(json.dumps(base, indent=2) if a.format == "json" else format_report(base))
        return 0
    new = run_campaign(camp, model=model, kb=other)
    if a.format == "json":
        print(json.dumps({"base": base, "compare": new}, indent=2))
    else:
        print(f"with {a.compare} (changes against {kb.path} in points)\n"
              + format_report(new, against=base))
    return 0


def _kb_path(a) -> str:
    from .diagnosis import default_kb_path
    return a.kb if a.kb is not None else str(default_kb_path())


def _kb_check(a) -> int:
    from .knowledge.base import load_kb
    from .knowledge.isolability import isolability

    kb = load_kb(a.kb)
    for g in isolability(kb).groups:
        if len(g) > 1:
            print(f"{PROG}: warning: {a.kb}: faults {', '.join(g)} cannot be told apart "
                  "(ambiguity group; see 'fdi-expert kb isolability')", file=sys.stderr)
    for f in kb.faults:
        if f.kind == "sensor":          # a sensor fault shows on its own channel by nature
            continue
        for v in f.variants:
            if len(v.symptoms) == 1:
                print(f"{PROG}: warning: {a.kb}: variant {v.id} rests on a single symptom "
                      f"({v.symptoms[0].channel})", file=sys.stderr)
    print(f"{a.kb}: ok ({len(kb.faults)} faults, {len(kb.variants)} variants, "
          f"{len(kb.channels)} channels)")
    return 0


def _kb_schema(a) -> int:
    from .knowledge.schema import kb_json_schema
    print(json.dumps(kb_json_schema(), indent=2, ensure_ascii=False))
    return 0


def _kb_isolability(a) -> int:
    from .knowledge.base import load_kb
    from .knowledge.isolability import format_isolability, isolability

    iso = isolability(load_kb(_kb_path(a)))
    print(json.dumps(iso.to_dict(), indent=2, ensure_ascii=False) if a.format == "json"
          else format_isolability(iso))
    return 0


def _kb_compile(a) -> int:
    from .knowledge.base import load_kb
    from .reasoning.compiled import compile_network
    from .reasoning.network import to_pgmpy, write_network

    path = _kb_path(a)
    net = compile_network(load_kb(path))
    bn = to_pgmpy(net)
    for fmt, out in (("bif", a.bif), ("xmlbif", a.xmlbif)):
        if out:
            write_network(bn, out, fmt=fmt)
            print(f"{PROG}: wrote {out} ({fmt}, read back by pgmpy)", file=sys.stderr)
    print(f"{path}: network checked by pgmpy: 1 hypothesis node with {len(net.hypotheses)} "
          f"states, {len(net.channels)} symptom nodes")
    return 0


def _kb_build(a) -> int:
    from .channels import ESTIMATED
    from .errors import KnowledgeBaseError
    from .knowledge.base import kb_from_data
    from .knowledge.build import build_kb
    from .model import load_engine
    from .resources import shipped
    from .yamlio import atomic_write_text, dump_yaml, load_yaml, parse_yaml

    model = load_engine(a.model)
    expert_path = a.expert or shipped("knowledge/expert.yaml")
    expert = load_yaml(expert_path, error=KnowledgeBaseError)
    if not isinstance(expert, dict) or expert.get("kind") != "fdi-expert-knowledge-expert":
        raise KnowledgeBaseError(f"{expert_path}:1: kind: expected 'fdi-expert-knowledge-expert'")
    data = build_kb(model, {k: v for k, v in expert.items() if k not in ("kind", "schema_version")},
                    channels=ESTIMATED)
    text = ("# Built by 'fdi-expert kb build' from the signature table of the model and the\n"
            f"# expert layer {Path(expert_path).name}. Do not edit: edit the expert layer, rebuild.\n"
            + dump_yaml(data))
    kb_from_data(parse_yaml(text, source=a.out, error=KnowledgeBaseError), path=a.out)
    atomic_write_text(a.out, text)
    print(f"{PROG}: wrote {a.out}", file=sys.stderr)
    return 0


def _cmd_kb(a) -> int:
    return {"check": _kb_check, "schema": _kb_schema, "isolability": _kb_isolability,
            "compile": _kb_compile, "build": _kb_build}[a.kb_command](a)


_COMMANDS = {"identify": _cmd_identify, "simulate": _cmd_simulate, "signatures": _cmd_signatures,
             "diagnose": _cmd_diagnose, "monitor": _cmd_monitor,
             "evaluate": _cmd_evaluate, "kb": _cmd_kb}


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status (interfaces.md §5)."""
    parser = build_parser()
    try:
        try:
            a = parser.parse_args(argv)
        except _Usage as exc:
            print(f"{exc}", file=sys.stderr)
            print(f"usage: see '{PROG} --help'", file=sys.stderr)
            return 2
        except SystemExit as exc:   # --help
            return int(exc.code or 0)
        return _COMMANDS[a.command](a)
    except FdiError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


def entry() -> None:
    sys.exit(main())


if __name__ == "__main__":
    entry()
