"""``fleet prognose``: what is due on each engine of a fleet's results, sorted by urgency.

Each engine's results (``RESULTS/engine_id=<id>/day=*/part-0.parquet``, as ``fleet monitor``
writes them) go through the same code as ``fdi-expert prognose``
(:func:`fdi_expert.prognosis.prognose`) with the engine's registry model and knowledge base.
Prognosis reads a few columns of each engine's results and fits a line: it runs in this process,
engine after engine (seconds per engine), not on the cluster.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import InputError
from .dataset import engine_path
from .registry import load_registry

KIND = "fdi-expert-fleet-prognosis"
COLUMNS = ("time", "status", "top_fault", "note", "severity", "severity_low", "severity_high")
OPTIONAL = ("group", "severity_variant", "filter_dp_rated", "supply_drop_rated", "second_fault",
            "second_severity", "second_severity_low", "second_severity_high",
            "second_severity_variant")
"""Read where the results have them (results of an older fdi-expert do not): the ambiguity
group (faults told apart from no other share one trend) and the variant sized (one trend per
cylinder's injector), as ``prognose`` reads them."""


def _engines(results: Path) -> list[str]:
    if results.is_file():
        raise InputError(f"{results}: a file; expected a directory, the --out of 'fdi-expert "
                         f"fleet monitor' (one engine's results file: fdi-expert prognose "
                         f"{results})")
    if not results.is_dir():
        raise InputError(f"{results}: no such directory (expected the --out of 'fdi-expert "
                         "fleet monitor')")
    ids = sorted(p.name.split("=", 1)[1] for p in results.iterdir()
                 if p.is_dir() and p.name.startswith("engine_id="))
    if not ids:
        raise InputError(f"{results}: no engine_id=<id> folder (expected the --out of "
                         "'fdi-expert fleet monitor')")
    return ids


def fleet_prognose(results: str | Path, *, registry: str | Path | None = None,
                   within_h: float = 500.0, level: float = 0.9) -> dict[str, Any]:
    """The prognosis of every engine of a fleet's results, and the faults due within
    ``within_h`` running hours (or past their limit), most urgent first. ``registry``: the
    one the run used (default: the one its summary names, else the shipped defaults)."""

    from ..knowledge.base import load_kb
    from ..model import load_engine
    from ..prognosis import history_from_frame, prognose
    from .run import SUMMARY, read_summary

    root = Path(results)
    ids = _engines(root)
    if registry is None and (root / SUMMARY).is_file():
        named = read_summary(root).get("registry")
        registry = named if named and Path(str(named)).is_file() else None
    reg = load_registry(registry)
    cache: dict[tuple[str, str], tuple[Any, Any]] = {}
    engines: list[dict[str, Any]] = []
    due: list[dict[str, Any]] = []
    maybe: list[dict[str, Any]] = []
    for eid in ids:
        entry = reg.entry(eid)
        key = (entry.model, entry.kb)
        if key not in cache:
            cache[key] = (load_engine(entry.model), load_kb(entry.kb))
        model, kb = cache[key]
        src = engine_path(root, eid)
        try:
            import pyarrow as pa
            import pyarrow.dataset as ds
            # the columns of every day's file, not of the first one only: a day written by an
            # older fdi-expert without a column leaves it empty there, not everywhere
            found = ds.dataset(src, format="parquet", partitioning="hive")
            schema = pa.unify_schemas([f.physical_schema for f in found.get_fragments()])
            names = set(schema.names)
            absent = [c for c in COLUMNS if c not in names]
            df = None if absent else ds.dataset(src, format="parquet", schema=schema).to_table(
                columns=list(COLUMNS) + [c for c in OPTIONAL if c in names]).to_pandas()
        except (OSError, ValueError, KeyError) as e:
            raise InputError(f"{src}: not the results of 'fdi-expert fleet monitor' "
                             f"({str(e).splitlines()[0]})") from None
        if df is None:
            raise InputError(f"{src}: not the results of 'fdi-expert fleet monitor' (no column "
                             f"{', '.join(absent)}; is it the history the run read? give the "
                             "folder of its --out)")
        h = history_from_frame(df, source=str(src))
        p = prognose(h, model=model, kb=kb, level=level)
        p["engine_id"] = eid
        engines.append(p)
        for f in p["faults"]:
            lim = f["limit_in_running_hours"]
            if lim is None or lim["low"] > within_h:
                continue
            # due: the estimate within the window; may be due: only the interval's low end
            (due if lim["estimate"] <= within_h else maybe).append(
                {"engine_id": eid, "fault": f["fault"], "name": f["name"],
                 "over_limit": bool(f.get("over_limit")),
                 "limit_in_running_hours": lim, "due_time": f["due_time"],
                 "severity": f["severity"], "indicator": f["indicator"]})
    due.sort(key=lambda d: (not d["over_limit"], d["limit_in_running_hours"]["estimate"],
                            d["engine_id"]))
    maybe.sort(key=lambda d: (d["limit_in_running_hours"]["low"], d["engine_id"]))
    return {"kind": KIND, "version": 1, "results": str(root),
            "registry": reg.source, "within_running_hours": within_h, "level": level,
            "due": due, "may_be_due": maybe, "engines": engines}


def format_fleet_prognosis(r: dict[str, Any]) -> str:
    """The fleet's due list as text, most urgent first, then each engine in one line."""
    n = r["within_running_hours"]
    lines = [f"{r['results']}: {len(r['engines'])} engine(s); due within {n:g} running hours: "
             f"{len(r['due'])}"]
    if r["due"]:
        lines += _table(r["due"])
    maybe = r.get("may_be_due") or []
    if maybe:
        lines.append(f"may be due within {n:g} running hours (the {100 * r['level']:g} % "
                     f"interval's low end inside, the estimate beyond): {len(maybe)}")
        lines += _table(maybe)
    for p in r["engines"]:
        trending = [f"{f['fault']}" + (f" ({f['variant']})" if f.get("variant") else "")
                    + f" {f['trend']}" for f in p["faults"]]
        lines.append(f"  {p['engine_id']}: {p['running_hours']:.1f} running hours; "
                     + (", ".join(trending) if trending else "no fault led"))
    return "\n".join(lines)


def _table(rows: list[dict[str, Any]]) -> list[str]:
    lines = [f"  {'engine':<14} {'fault':<6} {'running hours left':<24} name"]
    for d in rows:
        lim = d["limit_in_running_hours"]
        if d["over_limit"]:
            left = "over its limit now"
        else:
            hi = "or more" if lim["high"] is None else f"{lim['high']:.0f}"
            left = f"{lim['estimate']:.0f} ({lim['low']:.0f}-{hi})"
        lines.append(f"  {d['engine_id']:<14} {d['fault']:<6} {left:<24} {d['name']}")
    return lines


__all__ = ["fleet_prognose", "format_fleet_prognosis"]
