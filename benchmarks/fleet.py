"""Fleet monitor on Dask: rows/s with 1 and 2 workers beside single-process `monitor` on the
same data, memory per worker, growth with the number of engines, and the cluster that would run
a 200-engine, 8-year fleet overnight.

    python benchmarks/fleet.py              # 20 engines x 7 days at 1 Hz (12 million rows), ~15 min
    python benchmarks/fleet.py --quick      # 4 engines x 1 day, a smoke run
    python benchmarks/fleet.py --json FILE  # also write the figures as JSON

The history is generated once (seeded) in a temporary directory, in the fleet layout
(``engine_id=.../day=.../*.parquet``), and removed at the end. Nothing here is asserted by the
tests; the figures go to benchmarks/README.md.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fdi_expert.fleet.run import fleet_monitor  # noqa: E402
from fdi_expert.fleet.synth import SeededFault, make_fleet  # noqa: E402

FLEET_ROWS = 200 * 8 * 365 * 86_400        # 200 engines, 8 years at 1 Hz: 5.0e10 rows
NIGHT_S = 12 * 3600.0
FIGS: list[dict] = []


def line(name: str, value: str, note: str = "") -> None:
    FIGS.append({"figure": name, "value": value, "note": note})
    print(f"{name:<44} {value:<30} {note}", flush=True)


def _peak_rss_mb() -> float:
    """This process's own peak resident set (MB): ``VmHWM``, which starts again at ``exec``.
    Not ``ru_maxrss``: that survives ``exec``, and a worker process is forked from this one
    (the nanny's spawn) after it has held the single-process runs' tables, so every worker
    reported this process's 700 MB (the figures before 2026-12-24)."""
    try:
        with open("/proc/self/status") as f:
            for ln in f:
                if ln.startswith("VmHWM:"):
                    return int(ln.split()[1]) / 1024
    except OSError:
        pass
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def run_fleet(history: Path, out: Path, workers: int, dask_defaults: bool = False
              ) -> tuple[float, int, list[float]]:
    """Wall time, rows, and the peak memory of each worker (MB) of one fleet monitor run on a
    fresh LocalCluster of ``workers`` single-threaded processes, with the settings of the one
    ``fleet monitor`` starts (``LOCAL_WORKER_CONFIG``), or Dask's defaults."""
    import logging

    import dask
    from distributed import Client, LocalCluster

    from fdi_expert.fleet.run import LOCAL_WORKER_CONFIG
    shutil.rmtree(out, ignore_errors=True)
    with dask.config.set({} if dask_defaults else LOCAL_WORKER_CONFIG), \
            LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                         dashboard_address=None, silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        t0 = time.perf_counter()
        s = fleet_monitor(history, out=out, scheduler=cluster.scheduler_address)
        wall = time.perf_counter() - t0
        mem = sorted(client.run(_peak_rss_mb).values())
    if s["total"]["failed"]:
        raise SystemExit(f"fleet run failed: {s['engines']}")
    return wall, int(s["total"]["rows"]), mem


def single_process(files: list[Path], tmp: Path, threads: int = 1
                   ) -> tuple[float, int, float]:
    """`fdi-expert monitor --threads N` in a fresh process on one engine's concatenated history
    (Parquet): wall time, rows, peak memory (MB). One thread is a Dask worker's like: each
    worker is one single-threaded process."""
    import pandas as pd
    src = tmp / "one-engine.parquet"
    frames = [pd.read_parquet(f) for f in files]
    df = pd.concat(frames, ignore_index=True)
    df.drop(columns=[c for c in ("true_fault",) if c in df.columns]).to_parquet(src)
    out = tmp / "one-engine-results.parquet"
    exe = Path(sys.executable).with_name("fdi-expert")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "fdi_expert.cli"]
    probe = ("import subprocess, sys, time, resource\n"
             f"t = time.perf_counter(); subprocess.run({cmd + ['monitor', str(src), '--out', str(out), '--no-progress', '--threads', str(threads)]!r}, "
             "stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)\n"
             "print(time.perf_counter() - t, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    p = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    wall, rss = p.stdout.split()
    return float(wall), len(df), int(rss) / 1024


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", metavar="FILE")
    a = ap.parse_args()
    engines, days = (4, 1) if a.quick else (20, 7)
    rows_per_day = 86_400
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, numpy {np.__version__}")
    tmp = Path(tempfile.mkdtemp(prefix="fdi-fleet-bench-"))
    try:
        hist = tmp / "history"
        t0 = time.perf_counter()
        faults = (SeededFault("ME-002", "F3", 0.08, onset_s=rows_per_day * days * 0.6),
                  SeededFault("ME-004", "F6", 0.05, onset_s=rows_per_day * days * 0.5))
        files = make_fleet(hist, engines=engines, days=days, rows_per_day=rows_per_day,
                           faults=faults, seed=11)
        gen = time.perf_counter() - t0
        total = engines * days * rows_per_day
        size = sum(f.stat().st_size for fs in files.values() for f in fs) / 1e6
        line("generated history", f"{engines} engines x {days} days, {total:,} rows",
             f"{size:,.0f} MB Parquet, {gen:.0f} s to simulate")
        # single process, on some engines' concatenated histories
        k = min(engines, 2 if a.quick else 3)
        rates = {}
        for threads in (1, 2):
            walls, rows, rss = 0.0, 0, 0.0
            for eid in sorted(files)[:k]:
                w, n, r = single_process(files[eid], tmp, threads)
                walls, rows, rss = walls + w, rows + n, max(rss, r)
            rates[threads] = rows / walls
            line(f"single-process monitor --threads {threads}", f"{rows / walls:,.0f} rows/s",
                 f"{k} engines' {days}-day histories, peak {rss:.0f} MB")
        single = rates[1]
        res = {}
        for w in (1, 2):
            wall, n, mem = run_fleet(hist, tmp / f"out-{w}", w)
            res[w] = (wall, n, mem)
            line(f"fleet monitor, {w} worker(s)", f"{n / wall:,.0f} rows/s ({wall:.0f} s)",
                 f"peak per worker {', '.join(f'{m:.0f}' for m in mem)} MB; "
                 f"{n / wall / single:.2f}x single-process --threads 1, "
                 f"{n / wall / rates[2]:.2f}x --threads 2")
        speedup = res[1][0] / res[2][0]
        line("  2 workers over 1", f"{speedup:.2f}x", "2 cores")
        # beside it, one worker with Dask's defaults (its statistical profiler on)
        wall, n, mem = run_fleet(hist, tmp / "out-defaults", 1, dask_defaults=True)
        line("  1 worker with Dask's defaults", f"{n / wall:,.0f} rows/s ({wall:.0f} s)",
             f"peak {mem[0]:.0f} MB; fleet monitor's settings {res[1][0] / wall:.2f}x the "
             f"time, {res[1][2][0] - mem[0]:+.0f} MB")
        # growth with the number of engines (2 workers)
        grow = []
        for n_eng in sorted({max(1, engines // 4), max(2, engines // 2)}):
            sub = tmp / f"history-{n_eng}"
            sub.mkdir()
            for eid in sorted(files)[:n_eng]:
                os.symlink(hist / f"engine_id={eid}", sub / f"engine_id={eid}")
            wall, n, _mem = run_fleet(sub, tmp / f"out-g{n_eng}", 2)
            grow.append((n_eng, wall, n))
        grow.append((engines, res[2][0], res[2][1]))
        for n_eng, wall, n in grow:
            line(f"  {n_eng} engines, 2 workers", f"{wall:.0f} s, {n / wall:,.0f} rows/s",
                 f"{wall / n_eng:.1f} s per engine")
        # the overnight estimate, from the per-worker rate of the 2-worker run
        per_worker = res[2][1] / res[2][0] / 2
        need = int(np.ceil(FLEET_ROWS / (per_worker * NIGHT_S)))     # whole workers, up
        line("overnight estimate, 200 engines x 8 years", f"{FLEET_ROWS:.2e} rows",
             f"at {per_worker:,.0f} rows/s per worker: {need:,} single-threaded workers "
             f"for 12 h (about {int(np.ceil(need / 32))} machines of 32 cores)")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if a.json:
        Path(a.json).write_text(json.dumps(FIGS, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
