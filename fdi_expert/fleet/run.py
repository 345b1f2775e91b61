"""Fleet runs on Dask: every engine's history through its monitor, and knowledge-base backtests.

One task per engine (:func:`~fdi_expert.fleet.engine.run_engine`) goes to a Dask
``distributed`` cluster: a ``LocalCluster`` started and stopped here (one single-threaded worker
process per core by default), or an existing scheduler. An engine's days run in order inside its
task, the monitor's state carried from day to day, so the results for an engine are those of
``monitor`` on its concatenated history; engines run in parallel, the largest first. Results go
to a Parquet dataset in the history's layout; each task counts its engine's rows per day and
status as it writes them, which is the summary's per-day table (no second pass over the
results).
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from ..core.files import atomic_write_text
from ..core.jsonout import dumps
from ..errors import InputError
from ..extras import require
from .dataset import discover
from .engine import EngineJob, run_engine
from .registry import Registry, load_registry

SUMMARY = "fleet-summary.json"
Progress = Callable[[dict[str, Any]], None]

LOCAL_WORKER_CONFIG = {"distributed.worker.profile.enabled": False}
"""The Dask settings of the workers of a LocalCluster started here: Dask's statistical profiler
off. It samples each worker's stack every 10 ms and keeps an hour of the samples, and that
history is what made a worker's peak grow with the length of its run: on 20 engines x 7 days at
1 Hz, one worker peaked at 331 MB with it and 276 MB without (``benchmarks/fleet.py``, in one
run; the time within this machine's spread, 235 s and 250 s). The dashboard's Profile page is
empty for such a run; a cluster of your own (``--scheduler``) keeps its own settings."""


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: on the scheduler given, or on a LocalCluster of ``workers``
    single-threaded processes (one per core by default, :data:`LOCAL_WORKER_CONFIG`) that is
    stopped afterwards."""
    require("fleet", what="a fleet run on Dask")
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise InputError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        try:
            yield client
        finally:
            client.close()
        return
    try:
        import bokeh  # noqa: F401  (the dashboard needs it)
        dashboard: str | None = "127.0.0.1:0"
    except ImportError:
        dashboard = None
    import dask

    n = workers or os.cpu_count() or 1
    with dask.config.set(LOCAL_WORKER_CONFIG), \
            LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                         dashboard_address=dashboard, silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        yield client


def _jobs(history: str | Path, registry: Registry, kbs: list[str | None], out: str | None
          ) -> tuple[list[EngineJob], list[str]]:
    parts = discover(history)
    notes = []
    unknown = sorted(e for e in parts if e not in registry.engines)
    if unknown:
        notes.append(f"{len(unknown)} engine(s) not in the registry use the defaults "
                     f"({Path(registry.defaults.model).name}, {Path(registry.defaults.kb).name}):"
                     f" {', '.join(unknown)}")
    missing = sorted(e for e in registry.engines if e not in parts)
    if missing:
        notes.append(f"registry engine(s) without history: {', '.join(missing)}")
    jobs = []
    for eid, p in parts.items():
        entry = registry.entry(eid)
        job_kbs = tuple(kb if kb is not None else entry.kb for kb in kbs)
        jobs.append(EngineJob(eid, p, entry.model, job_kbs, entry.threshold, out,
                              entry.registered))
    # every model and knowledge base the run names is loaded here first: a wrong file is an
    # error before the cluster starts, not an engine failing halfway through the fleet
    from ..diagnosis import load_diagnoser
    for model, kb, thr in sorted({(j.model, k, j.threshold) for j in jobs for k in j.kbs}):
        load_diagnoser(model=model, kb=kb, threshold=thr)
    size = {j.engine_id: sum(os.path.getsize(f) for pt in j.partitions for f in pt.files)
            for j in jobs}
    jobs.sort(key=lambda j: -size[j.engine_id])         # the largest first: a shorter tail
    return jobs, notes


def _prepare_out(out: str | Path, history: str | Path, engines: list[str]) -> Path:
    o, h = Path(out).resolve(), Path(history).resolve()
    if o == h or h in o.parents or o in h.parents:
        raise InputError(f"{out}: --out must not be inside the history (or contain it)")
    if o.exists() and not o.is_dir():
        raise InputError(f"{out}: --out is a file; expected a directory")
    if o.exists() and any(o.iterdir()) and not (o / SUMMARY).exists():
        raise InputError(f"{out}: --out is not empty and holds no fleet results "
                         f"({SUMMARY}); choose a new or empty directory")
    o.mkdir(parents=True, exist_ok=True)
    # the results of a previous run are replaced, engines this history no longer has included
    for old in o.glob("engine_id=*"):
        if old.is_dir():
            shutil.rmtree(old, ignore_errors=True)
    (o / SUMMARY).unlink(missing_ok=True)
    return o


def _gather(client: Any, jobs: list[EngineJob], progress: Progress | None) -> list[dict]:
    from distributed import as_completed

    futures = [client.submit(run_engine, j, key=f"engine-{j.engine_id}-{id(jobs)}",
                             pure=False) for j in jobs]
    out, rows = [], 0
    link = getattr(client, "dashboard_link", None)
    for k, fut in enumerate(as_completed(futures), 1):
        r = fut.result()
        out.append(r)
        rows += int(r.get("rows", 0))
        if progress:
            progress({"done": k, "engines": len(jobs), "rows": rows,
                      "engine_id": r["engine_id"], "dashboard": link})
    return sorted(out, key=lambda r: r["engine_id"])


def _episode_counts(eps: list[dict[str, Any]]) -> dict[str, int]:
    c: dict[str, int] = {}
    for e in eps:
        key = e["fault"] if e["kind"] == "fault" else "anomaly"
        c[key] = c.get(key, 0) + 1
    return dict(sorted(c.items()))


def _engine_summary(r: dict[str, Any], k: int = 0) -> dict[str, Any]:
    if "error" in r:
        return {"engine_id": r["engine_id"], "error": r["error"]}
    res = r["results"][k]
    rows = max(res["rows"], 1)
    return {"engine_id": r["engine_id"], "rows": res["rows"], "days": r["days"],
            "model": r["model"], "kb": r["kbs"][k], "registered": r["registered"],
            "time_in_fault": res["status_rows"].get("fault", 0) / rows,
            "time_indeterminate": res["status_rows"].get("indeterminate", 0) / rows,
            "episodes": len(res["episodes"]), "episodes_per_fault": _episode_counts(res["episodes"]),
            # two faults at once in the network: each fault's episodes within the alarms
            **({"fault_episodes": res["fault_episodes"]} if "fault_episodes" in res else {}),
            "labels": res["labels"], "seconds": r["seconds"],
            "warnings": list(dict.fromkeys(r.get("warnings", []) + res.get("warnings", [])))}


def _daily(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows per engine, day and status, as each engine's task counted them while it wrote its
    results (the first knowledge base's; engines that failed have none)."""
    days = [(r["engine_id"], d, c) for r in results if "error" not in r
            for d, c in r["results"][0]["days"].items()]
    return [{"engine_id": e, "day": d, "rows": sum(c.values()),
             "fault": c.get("fault", 0), "anomaly": c.get("anomaly", 0),
             "indeterminate": c.get("indeterminate", 0)}
            for e, d, c in sorted(days, key=lambda x: x[:2])]


def fleet_monitor(history: str | Path, *, out: str | Path, registry: str | Path | None = None,
                  scheduler: str | None = None, workers: int | None = None,
                  progress: Progress | None = None) -> dict[str, Any]:
    """Monitor every engine of a history dataset; results to ``out`` (hive layout) and a
    summary (also written to ``out/fleet-summary.json``)."""
    require("fleet", what="fleet_monitor")
    reg = load_registry(registry)
    jobs, notes = _jobs(history, reg, [None], str(out))
    o = _prepare_out(out, history, [j.engine_id for j in jobs])
    with dask_client(scheduler, workers) as client:
        results = _gather(client, jobs, progress)
    daily = _daily(results)
    engines = [_engine_summary(r) for r in results]
    ok = [e for e in engines if "error" not in e]
    per_fault: dict[str, int] = {}
    for e in ok:
        for f, n in e["episodes_per_fault"].items():
            per_fault[f] = per_fault.get(f, 0) + n
    lab = [e["labels"] for e in ok if e["labels"]]
    healthy = sum(x["healthy_rows"] for x in lab)
    summary = {"kind": "fdi-expert-fleet-summary", "version": 1, "history": str(history),
               "registry": reg.source, "out": str(out), "engines": engines,
               "total": {"engines": len(engines), "failed": len(engines) - len(ok),
                         "rows": sum(e["rows"] for e in ok),
                         "episodes": sum(e["episodes"] for e in ok),
                         "episodes_per_fault": dict(sorted(per_fault.items())),
                         "false_alarm_rate": (sum(x["healthy_rows_in_alarm"] for x in lab)
                                              / healthy if healthy else None)},
               "days": daily, "notes": notes,
               "episodes": {r["engine_id"]: r["results"][0]["episodes"] for r in results
                            if "error" not in r}}
    atomic_write_text(o / SUMMARY, dumps(summary, indent=2))
    return summary


def _overlap(a: dict[str, Any], b: dict[str, Any]) -> bool:
    inf = float("inf")
    a_end = a["end"] if a["end"] is not None else inf
    b_end = b["end"] if b["end"] is not None else inf
    return a["kind"] == b["kind"] and a["start"] <= b_end and b["start"] <= a_end


def compare_episodes(new: list[dict[str, Any]], old: list[dict[str, Any]], *,
                     tolerance_s: float = 60.0) -> dict[str, list[dict[str, Any]]]:
    """Episodes the new knowledge base gains (no overlapping old one), loses (an old one with
    no overlapping new one) and changes (overlapping, but another fault or group, or a start or
    end moved by more than ``tolerance_s``)."""
    gained = [e for e in new if not any(_overlap(e, o) for o in old)]
    lost = [o for o in old if not any(_overlap(e, o) for e in new)]
    changed = []
    for e in new:
        for o in old:
            if not _overlap(e, o):
                continue
            moved_start = abs(e["start"] - o["start"]) > tolerance_s
            moved_end = ((e["end"] is None) != (o["end"] is None)) or (
                e["end"] is not None and o["end"] is not None
                and abs(e["end"] - o["end"]) > tolerance_s)
            if e["fault"] != o["fault"] or e["group"] != o["group"] or moved_start or moved_end:
                changed.append({"new": e, "old": o})
    return {"gained": gained, "lost": lost, "changed": changed}


def fleet_backtest(history: str | Path, *, kb: str | Path, against: str | Path | None = None,
                   registry: str | Path | None = None, scheduler: str | None = None,
                   workers: int | None = None, progress: Progress | None = None
                   ) -> dict[str, Any]:
    """Run every engine's history with two knowledge bases (``kb``, the edited one, and
    ``against``: by default each engine's own from the registry) and report, per engine and in
    total, the episodes gained, lost and changed."""
    from ..resources import resolve
    require("fleet", what="fleet_backtest")
    reg = load_registry(registry)
    new = resolve(str(kb))
    old = resolve(str(against)) if against is not None else None
    for p in (new, old):
        if p is not None and not Path(p).is_file():
            raise InputError(f"{p}: no such file")
    from ..knowledge.base import load_kb
    load_kb(new)                                  # a bad knowledge base fails here, once
    if old is not None:
        load_kb(old)
    jobs, notes = _jobs(history, reg, [new, old], None)
    with dask_client(scheduler, workers) as client:
        results = _gather(client, jobs, progress)
    engines = []
    total = {"gained": 0, "lost": 0, "changed": 0, "episodes_new": 0, "episodes_old": 0}
    for r in results:
        if "error" in r:
            engines.append({"engine_id": r["engine_id"], "error": r["error"]})
            continue
        a, b = r["results"][0], r["results"][1]
        cmp = compare_episodes(a["episodes"], b["episodes"])
        row = {"engine_id": r["engine_id"], "rows": r["rows"], "kb": r["kbs"][0],
               "against": r["kbs"][1], "episodes_new": len(a["episodes"]),
               "episodes_old": len(b["episodes"]),
               "time_in_fault_new": a["status_rows"].get("fault", 0) / max(a["rows"], 1),
               "time_in_fault_old": b["status_rows"].get("fault", 0) / max(b["rows"], 1),
               "labels_new": a["labels"], "labels_old": b["labels"], **cmp}
        for k in ("gained", "lost", "changed"):
            total[k] += len(cmp[k])
        total["episodes_new"] += len(a["episodes"])
        total["episodes_old"] += len(b["episodes"])
        engines.append(row)
    return {"kind": "fdi-expert-fleet-backtest", "version": 1, "history": str(history),
            "kb": new, "against": old or "(each engine's registry knowledge base)",
            "engines": engines, "total": total, "notes": notes}


def read_summary(out: str | Path) -> dict[str, Any]:
    """The summary a fleet run wrote to its results directory."""
    p = Path(out) / SUMMARY
    try:
        return dict(json.loads(p.read_text(encoding="utf-8")))
    except FileNotFoundError:
        raise InputError(f"{p}: no such file (not a fleet results directory)") from None
