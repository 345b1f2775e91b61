"""``kb build``, ``check``, ``schema``, ``isolability`` and ``compile``: knowledge bases and
their expert layers."""

from __future__ import annotations

import sys
from typing import Any

from .common import PROG, YAML_SUFFIXES, print_out, resolve, warn


def _kb_path(a: Any) -> str:
    from ..diagnosis import default_kb_path
    return resolve(a.kb) if a.kb is not None else str(default_kb_path())


def _kb_check(a: Any) -> int:
    from ..core.yamlio import load_yaml
    from ..errors import KnowledgeBaseError
    from ..knowledge.base import EXPERT_KIND, kb_from_data
    from ..knowledge.isolability import isolability

    path = _kb_path(a)
    data = load_yaml(path, error=KnowledgeBaseError)
    if isinstance(data, dict) and data.get("kind") == EXPERT_KIND:
        from ..channels import ESTIMATED
        from ..knowledge.build import build_checked
        from ..model import load_engine
        _text, kb = build_checked(load_engine(resolve(a.model)), path,
                                  out=f"<knowledge base built from {path}>", channels=ESTIMATED)
        what = "expert layer (checked on its own, then built over the model)"
    else:
        from ..core.files import sha256_file
        kb = kb_from_data(data, path=path, sha256=sha256_file(path))
        what = "knowledge base"
    for g in isolability(kb).groups:
        if len(g) > 1:
            warn(f"{path}: faults {', '.join(g)} cannot be told apart (ambiguity group; see "
                 "'fdi-expert kb isolability')")
    for f in kb.faults:
        if f.kind != "engine":          # a sensor problem shows on its own channel by nature
            continue
        for v in f.variants:
            if len(v.symptoms) == 1:
                warn(f"{path}: variant {v.id} rests on a single symptom ({v.symptoms[0].channel})")
    print_out(f"{path}: ok, {what} ({len(kb.faults)} faults, {len(kb.variants)} variants, "
              f"{len(kb.channels)} channels" + (f", up to {kb.max_faults} engine faults at once"
                                                if kb.max_faults > 1 else "") + ")")
    return 0


def _kb_schema(a: Any) -> int:
    from ..core.jsonout import dumps
    from ..knowledge.schema import expert_json_schema, kb_json_schema
    print_out(dumps(expert_json_schema() if a.expert else kb_json_schema(), indent=2))
    return 0


def _kb_isolability(a: Any) -> int:
    from ..core.jsonout import dumps
    from ..knowledge.base import load_kb
    from ..knowledge.isolability import format_isolability, isolability

    iso = isolability(load_kb(_kb_path(a)))
    print_out(dumps(iso.to_dict(), indent=2) if a.format == "json" else format_isolability(iso))
    return 0


def _kb_compile(a: Any) -> int:
    from ..core.files import check_output
    from ..knowledge.base import load_kb
    from ..reasoning.compiled import compile_network
    from ..reasoning.network import to_pgmpy, write_network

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
    if net.mismatch_prior > 0:
        cond += f", a mismatch node (prior {net.mismatch_prior:g})"
    if net.max_faults > 1:
        print_out(f"{path}: network checked by pgmpy: one node per fault ({len(net.faults)}, "
                  f"up to {net.max_faults} engine faults at once: {len(net.hypotheses)} states "
                  f"of the faults together){cond}, {len(net.channels)} symptom nodes, "
                  f"{len(kb.checks)} check nodes")
        return 0
    print_out(f"{path}: network checked by pgmpy: a hypothesis node with {len(net.hypotheses)} "
              f"states{cond}, {len(net.channels)} symptom nodes, {len(kb.checks)} check nodes")
    return 0


LOCAL_EXPERT = "knowledge/expert.yaml"


def _kb_build(a: Any) -> int:
    """Without ``--expert``, the expert layer of the current directory
    (``./knowledge/expert.yaml``, a checkout being edited) when there is one, else the shipped
    one; the expert layer and the model used are always named."""
    from pathlib import Path

    from ..channels import ESTIMATED
    from ..core.files import atomic_write_text, check_output
    from ..knowledge.build import build_checked
    from ..model import load_engine
    from ..resources import shipped

    if a.expert is not None:
        expert_path, whose = resolve(a.expert), "given"
    elif Path(LOCAL_EXPERT).is_file():
        expert_path, whose = LOCAL_EXPERT, "this directory's"
    else:
        expert_path, whose = str(shipped(LOCAL_EXPERT)), "the shipped one"
    check_output(a.out, option="--out", inputs=(expert_path, resolve(a.model)),
                 suffixes=YAML_SUFFIXES)
    model = load_engine(resolve(a.model))
    text, _kb = build_checked(model, expert_path, out=a.out, channels=ESTIMATED)
    atomic_write_text(a.out, text)
    print(f"{PROG}: wrote {a.out} from the expert layer {expert_path} ({whose}) and the model "
          f"{model.file.path or model.file.name}" + ("" if a.model else " (the shipped one)"),
          file=sys.stderr)
    return 0


def _kb_checks(a: Any) -> int:
    """The checks an engineer can make (``--observe CHECK=OUTCOME``), their cost and outcomes."""
    from ..core.jsonout import dumps
    from ..knowledge.base import load_kb

    kb = load_kb(_kb_path(a))
    rows: list[dict[str, Any]] = [{"id": c.id, "name": c.name, "minutes": c.minutes,
             "engine_stopped": c.engine_stopped, "outcomes": list(c.outcomes),
             "about": c.about, "procedure": c.procedure} for c in kb.checks]
    if a.format == "json":
        print_out(dumps(rows, indent=2))
        return 0
    if not rows:
        print_out(f"{kb.path}: no checks")
        return 0
    lines = []
    for r in rows:
        stop = ", engine stopped" if r["engine_stopped"] else ""
        lines.append(f"{r['id']}: {r['name']} ({r['minutes']:g} min{stop}); outcomes: "
                     + ", ".join(r["outcomes"]))
    print_out("\n".join(lines))
    return 0


def _kb_limits(a: Any) -> int:
    """Each fault's indicator and limit (the expert layer's ``limit``), and the severity the
    limit is on the model."""
    from ..core.jsonout import dumps
    from ..faults import CATALOGUE, FaultSpec
    from ..indicators import indicator_name, severity_at_limit
    from ..knowledge.base import load_kb
    from ..model import load_engine

    kb = load_kb(_kb_path(a))
    model = load_engine(resolve(a.model))
    rows = []
    for f in kb.faults:
        if f.kind != "engine":
            continue
        lim = f.limit
        row: dict[str, Any] = {"fault": f.id, "name": f.name, "limit": None}
        if lim is not None:
            spec = (FaultSpec(f.id, **f.variants[0].detail) if f.id in CATALOGUE
                    else FaultSpec(f.id))
            name, unit = indicator_name(lim.indicator, spec)
            if lim.indicator == "severity" and f.id in CATALOGUE:
                name = CATALOGUE[f.id].severity_unit       # every variant's, not the first's
            sev = (severity_at_limit(model, lim.indicator, spec, lim.value)
                   if f.id in CATALOGUE else float("nan"))
            row["limit"] = {"indicator": lim.indicator, "name": name, "value": lim.value,
                            "unit": unit, "severity": None if sev != sev else round(sev, 4),
                            "provenance": dict(lim.provenance)}
        rows.append(row)
    if a.format == "json":
        print_out(dumps(rows, indent=2))
        return 0
    lines = []
    for r in rows:
        lim = r["limit"]
        if lim is None:
            lines.append(f"{r['fault']} {r['name']}: no limit (nothing is ever due)")
            continue
        value = (f"{100 * lim['value']:g} %" if lim["unit"] == "fraction"
                 else f"{lim['value']:g} {lim['unit']}")
        what = lim["name"] if lim["unit"] != "fraction" else lim["name"].removeprefix("fraction of ")
        at = ("" if lim["indicator"] == "severity" or lim["severity"] is None
              else f" (a severity of {100 * lim['severity']:.1f} % on this model)")
        who = lim["provenance"].get("author", lim["provenance"].get("source", ""))
        lines.append(f"{r['fault']} {r['name']}: due when {what} reaches {value}{at}; set by "
                     f"{who}: {lim['provenance'].get('reason', '')}")
    print_out("\n".join(lines))
    return 0


def cmd_kb(a: Any) -> int:
    """``fdi-expert kb ...``: the knowledge-base command named by ``kb_command``."""
    return {"check": _kb_check, "schema": _kb_schema, "isolability": _kb_isolability,
            "compile": _kb_compile, "build": _kb_build, "checks": _kb_checks,
            "limits": _kb_limits}[a.kb_command](a)
