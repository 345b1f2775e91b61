"""Speed and memory of fdi-expert, side by side with the reference libraries, in one run.

    python benchmarks/run.py            # every figure, about two minutes on 2 cores
    python benchmarks/run.py --quick    # smaller sizes, for a smoke run

Prints one line per figure: ours, the reference measured in the same run, the target.
Nothing here is asserted by the tests (house style 15); the figures go to benchmarks/README.md.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fdi_expert.diagnosis import load_diagnoser  # noqa: E402
from fdi_expert.evaluate.campaign import SnapshotPlan  # noqa: E402
from fdi_expert.evaluate.engines import ModelTruth  # noqa: E402
from fdi_expert.evaluate.runs import snapshot_data  # noqa: E402
from fdi_expert.model import load_default_model  # noqa: E402
from fdi_expert.reasoning.fuzzy import memberships  # noqa: E402
from fdi_expert.reasoning.rules import activations, compile_rules  # noqa: E402

FIGS: list[dict] = []


def report(name: str, ours: str, reference: str, target: str, ok: bool | None) -> None:
    FIGS.append({"figure": name, "ours": ours, "reference": reference, "target": target,
                 "met": None if ok is None else bool(ok)})
    mark = {True: "met", False: "MISSED", None: ""}[ok]
    print(f"{name:<34} {ours:<26} {reference:<34} {target:<18} {mark}", flush=True)


def best_of(f, k: int = 3) -> float:
    f()
    times = []
    for _ in range(k):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def run_child(code: str) -> tuple[float, float]:
    """Wall time (s) and peak RSS (MB) of a fresh Python running ``code``.

    The peak is read by a small wrapper process from its child: ``ru_maxrss`` survives
    ``exec``, so a child forked straight from this (large) process would report our size.
    """
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    probe = (f"import subprocess, sys, resource\n"
             f"subprocess.run([sys.executable, '-c', {code!r}], stdout=subprocess.DEVNULL, "
             "stderr=subprocess.DEVNULL)\n"
             "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    p = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=ROOT)
    return wall, int(p.stdout.strip() or 0) / 1024


def run_cli(args: list[str], k: int = 5) -> tuple[float, float]:
    """Median wall time and peak RSS (MB) of the installed console script, fresh processes."""
    exe = Path(sys.executable).with_name("fdi-expert")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "fdi_expert.cli"]
    walls = []
    for _ in range(k):
        t = time.perf_counter()
        subprocess.run(cmd + args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
        walls.append(time.perf_counter() - t)
    code = (f"import subprocess, resource\n"
            f"subprocess.run({cmd + args!r}, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)\n"
            "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    return statistics.median(walls), int(p.stdout.strip() or 0) / 1024


def python_start(code: str, k: int = 7) -> float:
    walls = []
    for _ in range(k):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True)
        walls.append(time.perf_counter() - t)
    return statistics.median(walls)


# -- figures ---------------------------------------------------------------------------------

def batch(n: int, k_ref: int) -> None:
    from fdi_expert.reasoning.compiled import posterior
    from fdi_expert.reasoning.network import pgmpy_posterior, to_pgmpy

    model, dx = load_default_model(), load_diagnoser()
    plan = SnapshotPlan(healthy=n - 21 * 3 * 200, per_variant=200, per_sensor=0)
    data, _, _, _ = snapshot_data(ModelTruth(model, "reference"), plan,
                                  np.random.default_rng(0))
    import pandas as pd
    df = pd.DataFrame(data)
    t0 = time.perf_counter()
    dx.diagnose_frame(df)                           # the public call, first time in the process
    t_first = time.perf_counter() - t0
    t_frame = best_of(lambda: dx.diagnose_frame(df))
    t_frame1 = best_of(lambda: dx.diagnose_frame(df, threads=1))
    t = best_of(lambda: dx.evaluate(data))
    rate = n / t
    out = dx.evaluate(data)
    mu = out.mu
    t_post = best_of(lambda: posterior(dx.net, mu))
    bn = to_pgmpy(dx.net)
    pick = np.random.default_rng(1).choice(n, k_ref, replace=False)
    t0 = time.perf_counter()
    ref = np.array([pgmpy_posterior(bn, mu[i], dx.net.channels) for i in pick])
    t_ref = (time.perf_counter() - t0) / k_ref
    diff = float(np.max(np.abs(ref - out.posterior[pick])))
    # pgmpy's cheapest exact query (hard evidence, VE built once): a lower bound of its cost
    from pgmpy.inference import VariableElimination

    from fdi_expert.reasoning.network import HYPOTHESIS
    ve = VariableElimination(bn)
    ev = {ch: "normal" for ch in dx.net.channels}
    ve.query([HYPOTHESIS], evidence=ev, show_progress=False)
    t0 = time.perf_counter()
    for _ in range(k_ref):
        ve.query([HYPOTHESIS], evidence=ev, show_progress=False)
    t_hard = (time.perf_counter() - t0) / k_ref
    cores = os.cpu_count() or 1
    report("diagnose_frame (public batch call)", f"{n / t_frame:,.0f}/s, first {n / t_first:,.0f}/s",
           f"1 thread {n / t_frame1:,.0f}/s ({t_frame1 / t_frame:.2f}x on {cores})",
           ">= 500,000/s, >= 1.6x", n / t_frame >= 500_000 and t_frame1 / t_frame >= 1.6)
    report("  diagnose_frame over pgmpy", f"{n / t_frame * t_ref:,.0f}x",
           f"pgmpy {1 / t_ref:,.0f} queries/s", ">= 2000x", n / t_frame * t_ref >= 2000)
    report("batch diagnosis (full pipeline)", f"{rate:,.0f} snapshots/s",
           f"pgmpy soft-evidence VE {t_ref * 1e3:.1f} ms", ">= 500,000/s", rate >= 500_000)
    report("  speed-up over pgmpy", f"{rate * t_ref:,.0f}x soft, {rate * t_hard:,.0f}x hard",
           f"hard-evidence VE {t_hard * 1e3:.2f} ms", ">= 1000x (same evidence)", rate * t_ref >= 1000)
    report("  posterior stage alone", f"{n / t_post:,.0f} snapshots/s",
           f"max |dp| vs pgmpy {diff:.1e} ({k_ref})", "agree to 1e-9", diff <= 1e-9)


def pairs(n: int, k_ref: int) -> None:
    """Two engine faults at once (``network.max_faults: 2``) beside one at a time, on the same
    rows in the same run: diagnose_frame's rows/s, the joint states, and the agreement with
    pgmpy's network of one node per fault."""
    import dataclasses

    from fdi_expert.diagnosis import Diagnoser
    from fdi_expert.reasoning.compiled import posterior
    from fdi_expert.reasoning.network import pgmpy_posterior, to_pgmpy

    model, dx = load_default_model(), load_diagnoser()
    dx2 = Diagnoser(model, dataclasses.replace(dx.kb, max_faults=2))
    plan = SnapshotPlan(healthy=n - 21 * 3 * 200, per_variant=200, per_sensor=0)
    data, _, _, _ = snapshot_data(ModelTruth(model, "reference"), plan,
                                  np.random.default_rng(0))
    import pandas as pd
    df = pd.DataFrame(data)
    t1 = best_of(lambda: dx.diagnose_frame(df))
    t2 = best_of(lambda: dx2.diagnose_frame(df))
    j1 = len(dx.net.hypotheses) * len(dx.net.conditions)
    j2 = len(dx2.net.hypotheses) * len(dx2.net.conditions)
    report("diagnose_frame, two faults at once", f"{n / t2:,.0f}/s ({t1 / t2:.2f}x)",
           f"one at a time {n / t1:,.0f}/s", ">= 0.8x (#20)", t1 / t2 >= 0.8)
    report("  joint states (H x C)", f"{j2:,} ({j2 / j1:.1f}x)", f"one at a time {j1:,}", "",
           None)
    bn = to_pgmpy(dx2.net, dx2.kb.checks)
    mu = dx2.evaluate({k: v[:k_ref] for k, v in data.items()}).mu
    ok = np.isfinite(mu).all(axis=(1, 2))
    ref = np.array([pgmpy_posterior(bn, mu[i], dx2.net.channels, net=dx2.net)
                    for i in np.flatnonzero(ok)])
    ours = posterior(dx2.net, mu[ok]).sum(axis=2)
    diff = float(np.max(np.abs(ref - ours))) if ref.size else float("nan")
    report("  pairs network vs pgmpy", f"max |dp| {diff:.1e}",
           f"one node per fault, {int(ok.sum())} rows", "agree to 1e-9", diff <= 1e-9)


def fuzzy(n: int, k_ref: int) -> None:
    from skfuzzy import control as ctrl

    from fdi_expert.reasoning.rules import to_skfuzzy

    dx = load_diagnoser()
    kb = dx.kb
    rules = compile_rules(kb)
    rng = np.random.default_rng(2)
    z = np.round(rng.normal(0, 3, (n, len(kb.channels))), 2)
    z = np.clip(z, -10, 10)
    t = best_of(lambda: activations(rules, memberships(z, **kb.membership)))
    ours = activations(rules, memberships(z, **kb.membership))
    system, cons = to_skfuzzy(kb, universe=np.round(np.linspace(-10, 10, 2001), 10))
    sim = ctrl.ControlSystemSimulation(system)
    used = sorted({s.channel for v in kb.variants for s in v.symptoms})
    t0 = time.perf_counter()
    worst = 0.0
    for i in range(k_ref):
        for ch in used:
            sim.input[ch] = z[i, kb.channels.index(ch)]
        sim.compute()
        ref = np.array([cons[v].terms["present"].membership_value[sim] for v in rules.variants])
        worst = max(worst, float(np.max(np.abs(ref - ours[i]))))
    t_ref = (time.perf_counter() - t0) / k_ref
    report("fuzzy rules (memberships+rules)", f"{n / t:,.0f} snapshots/s",
           f"skfuzzy {1 / t_ref:,.0f}/s ({t_ref * 1e3:.1f} ms each)", ">= 1000x",
           (n / t) * t_ref >= 1000)
    report("  speed-up over skfuzzy", f"{(n / t) * t_ref:,.0f}x", f"max |d| {worst:.1e} on {k_ref}",
           "same outputs", worst <= 1e-9)


def cold_start() -> None:
    snap = str(ROOT / "examples" / "snapshot.json")
    wall, rss = run_cli(["diagnose", snap])
    py = python_start("pass")
    npy = python_start("import numpy")
    report("cold start: diagnose one.json", f"{wall:.3f} s, {rss:.0f} MB",
           f"python {py:.3f} s, +numpy {npy:.3f} s", "<= 0.35 s", wall <= 0.35)
    w, r = run_child("import pgmpy.models")
    report("  reference: import pgmpy.models", "-", f"{w:.2f} s, {r:.0f} MB", "not on our path", None)


def _day(model, n: int, seed: int = 5) -> dict[str, np.ndarray]:
    """A simulated healthy day of slow manoeuvres at 1 Hz (time and the paper's sensors)."""
    from fdi_expert.channels import PAPER_SENSORS
    from fdi_expert.model.simulate import Scenario, propeller_rack, simulate

    t = np.arange(n, dtype=float)
    speed = 1300 + 400 * np.sin(2 * np.pi * t / 7200.0)        # slow manoeuvres all day
    x = propeller_rack(model, speed)
    sc = Scenario(name="day", seed=seed, dt_s=1.0, time=t, engine_speed=speed,
                  rack_position=x, faults=(), noise=True, lag=True)
    run = simulate(model, sc)
    return {"time": t, **{ch: run[ch] for ch in PAPER_SENSORS}}


def monitor(rows: int) -> None:
    from fdi_expert.io.series import write_csv

    model = load_default_model()
    tmp = Path(tempfile.mkdtemp(prefix="fdi-bench-"))
    figures = {}
    for n in (rows, 10 * rows):
        day = _day(model, n)
        path = tmp / f"day-{n}.csv"
        write_csv(path, day)
        out = tmp / f"res-{n}.csv"
        wall, rss = run_cli(["monitor", str(path), "--out", str(out), "--no-progress"],
                            k=1 if n > rows else 3)
        figures[n] = (wall, rss)
    (w1, r1), (w10, r10) = figures[rows], figures[10 * rows]
    report(f"monitor {rows:,} rows end to end", f"{w1:.2f} s, {r1:.0f} MB",
           "(CSV read and write incl.)", "<= 3 s, <= 300 MB", w1 <= 3.0 and r1 <= 300)
    report(f"  10x rows ({10 * rows:,})", f"{w10:.2f} s, {r10:.0f} MB", f"ratio {w10 / w1:.1f}x",
           "<= 300 MB, linear", r10 <= 300 and w10 / w1 <= 12)
    # beside it, the batch engine on the same rows (in memory, its default threads): the
    # monitor decides these rows plus its memories, and reads and writes CSV
    import pandas as pd
    df = pd.DataFrame({k: v for k, v in day.items() if k != "time"})
    dx = load_diagnoser()
    dx.diagnose_frame(df.iloc[:1000])
    t_frame = best_of(lambda: dx.diagnose_frame(df), k=3)
    n10 = 10 * rows
    ratio = (n10 / w10) / (n10 / t_frame)
    report("  monitor CLI over diagnose_frame", f"{n10 / w10:,.0f} rows/s = {ratio:.2f}x",
           f"diagnose_frame {n10 / t_frame:,.0f}/s", ">= 0.35x", ratio >= 0.35)


def plot_memory(rows: int) -> None:
    """``monitor --plot`` on ten days at 1 Hz beside ``monitor`` alone on the same file, and
    ``report --html`` on its results: peak memory (issue #22: at most 400 MB each; the figure
    is min/max envelopes, the report keeps no evidence column)."""
    from fdi_expert.io.series import write_csv

    model = load_default_model()
    tmp = Path(tempfile.mkdtemp(prefix="fdi-bench-"))
    path = tmp / "days.csv"
    write_csv(path, _day(model, rows))
    w0, r0 = run_cli(["monitor", str(path), "--out", str(tmp / "a.csv"), "--no-progress"], k=1)
    w1, r1 = run_cli(["monitor", str(path), "--out", str(tmp / "b.csv"), "--plot",
                      str(tmp / "b.png"), "--no-progress"], k=1)
    report(f"monitor --plot, {rows:,} rows", f"{w1:.1f} s, {r1:.0f} MB",
           f"without --plot {w0:.1f} s, {r0:.0f} MB", "<= 400 MB", r1 <= 400)
    w2, r2 = run_cli(["report", str(tmp / "b.csv"), "--html", str(tmp / "b.html")], k=1)
    report(f"report --html, {rows:,} rows", f"{w2:.1f} s, {r2:.0f} MB",
           f"monitor alone {r0:.0f} MB", "<= 400 MB", r2 <= 400)


def parquet_read(rows: int) -> None:
    """``ParquetReader`` on a file written as one row group (what pandas' ``to_parquet`` does
    below 64 M rows): the most Arrow memory held while its chunks are read, streamed
    (:func:`fdi_expert.io.parquet.open_parquet`) beside pyarrow's default reader, in one run."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from fdi_expert.io.parquet import ParquetReader
    from fdi_expert.io.series import CHUNK_ROWS

    model = load_default_model()
    tmp = Path(tempfile.mkdtemp(prefix="fdi-bench-"))
    path = tmp / "one-group.parquet"
    table = pa.table(_day(model, rows))
    pq.write_table(table, path, row_group_size=table.num_rows)
    del table

    def most(chunks) -> float:
        top = 0
        for _ in chunks:
            top = max(top, pa.total_allocated_bytes())
        return top / 2**20

    ours = most(ParquetReader(path))
    ref = most(pq.ParquetFile(path).iter_batches(batch_size=CHUNK_ROWS))
    report(f"Parquet read, {rows:,} rows, 1 group", f"{ours:.0f} MB of Arrow buffers",
           f"pyarrow default {ref:.0f} MB ({ours / ref:.2f}x)", "bounded", None)


def worker_allocator(rows: int) -> None:
    """``Monitor.run`` in a process started as Dask's nanny starts a worker
    (``MALLOC_TRIM_THRESHOLD_=65536``), with and without the fleet task's allocator setting
    (:func:`fdi_expert.fleet.engine.allocator_for_arrays`), beside a plain process; each in a
    fresh process, the same rows."""
    code = ("import sys, time, numpy as np\n"
            f"sys.path.insert(0, {str(ROOT)!r})\n"
            "from benchmarks.run import _day\n"
            "from fdi_expert.diagnosis import load_diagnoser\n"
            "from fdi_expert.model import load_default_model\n"
            "from fdi_expert.monitor import Monitor\n"
            "from fdi_expert.fleet.engine import allocator_for_arrays\n"
            "if sys.argv[1] == '1': allocator_for_arrays()\n"
            f"day = _day(load_default_model(), {rows})\n"
            "t = day.pop('time'); dx = load_diagnoser()\n"
            "s = time.perf_counter(); Monitor(dx).run(t, day); print(time.perf_counter() - s)")

    def wall(env: dict[str, str], arg: str) -> float:
        p = subprocess.run([sys.executable, "-c", code, arg], capture_output=True, text=True,
                           check=True, cwd=ROOT, env={**os.environ, **env})
        return float(p.stdout.split()[-1])

    dask_env = {"MALLOC_TRIM_THRESHOLD_": "65536"}
    plain = min(wall({}, "0") for _ in range(2))
    bare = min(wall(dask_env, "0") for _ in range(2))
    fixed = min(wall(dask_env, "1") for _ in range(2))
    report(f"monitor {rows:,} rows, Dask worker env", f"{fixed:.2f} s (allocator set)",
           f"plain {plain:.2f} s, unset {bare:.2f} s ({plain / fixed:.2f}x)", ">= 0.9x plain",
           plain / fixed >= 0.9)


def jitter(rows: int) -> None:
    """``Monitor.run`` on rows at 10 Hz with +-5 % timestamp jitter beside the same rows on a
    regular 10 Hz clock (issue #22: jitter must cost no more than 1.5x), each on a fresh
    monitor (its calibrations computed in the run, as a new process does)."""
    from fdi_expert.monitor import Monitor

    model, dx = load_default_model(), load_diagnoser()
    day = _day(model, rows)
    chans = {c: v for c, v in day.items() if c != "time"}
    regular = np.arange(rows) * 0.1
    jittered = regular + np.random.default_rng(7).uniform(-0.005, 0.005, rows)
    t_reg = best_of(lambda: Monitor(dx).run(regular, chans), k=3)
    t_jit = best_of(lambda: Monitor(dx).run(jittered, chans), k=3)
    report(f"monitor {rows:,} rows at 10 Hz, +-5 % jitter", f"{t_jit:.2f} s",
           f"regular clock {t_reg:.2f} s ({t_jit / t_reg:.2f}x)", "<= 1.5x", t_jit / t_reg <= 1.5)


def streaming(rows: int, engines: int) -> None:
    """Monitor.update fed one sample at a time: latency per sample, and a fleet at 1 Hz."""
    from fdi_expert.monitor import Monitor

    model, dx = load_default_model(), load_diagnoser()
    day = _day(model, rows)
    t, chans = day["time"], [c for c in day if c != "time"]
    samples = [{c: float(day[c][i]) for c in chans} for i in range(rows)]
    mon = Monitor(dx)
    lat = np.empty(rows)
    for i in range(rows):
        t0 = time.perf_counter()
        mon.update(float(t[i]), samples[i])
        lat[i] = time.perf_counter() - t0
    warm = lat[60:]                                    # after the first minute
    med, p99 = np.median(warm) * 1e3, np.quantile(warm, 0.99) * 1e3
    # the reference: what a program without state does, rerunning the whole history each
    # second; its cost at one hour of history
    hist = 3600
    batch = {c: day[c][:hist] for c in chans}
    t_rerun = best_of(lambda: Monitor(dx).run(t[:hist], batch), k=3)
    report("streaming: one sample, one engine", f"{med:.2f} ms median, p99 {p99:.2f} ms",
           f"rerun of 1 h history {t_rerun * 1e3:.0f} ms", "< 1 ms per sample", med < 1.0)
    # a fleet: one monitor per engine, each fed its sample of the second in turn, one core
    fleet = [Monitor(dx) for _ in range(engines)]
    seconds = 120
    t0 = time.perf_counter()
    for i in range(seconds):
        for m in fleet:
            m.update(float(t[i]), samples[i])
    per_second = (time.perf_counter() - t0) / seconds
    report(f"  fleet of {engines} engines at 1 Hz", f"{per_second * 1e3:.0f} ms per second",
           f"{per_second * 100:.0f} % of one core", "< 1 s per second", per_second < 1.0)


def identification(rows: int) -> None:
    from fdi_expert.model.identify import identify
    from fdi_expert.model.simulate import bench_scenario, simulate

    model = load_default_model()
    run = simulate(model, bench_scenario(model, n_points=rows // 50, hold_s=50, seed=3))
    t0 = time.perf_counter()
    identify(run, prior=model.file, source="bench", sha256="0" * 64)
    t = time.perf_counter() - t0
    report(f"identify {len(run['time']):,} healthy rows", f"{t:.2f} s", "-", "<= 30 s", t <= 30)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    a = ap.parse_args()
    q = a.quick
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, numpy {np.__version__}")
    print(f"{'figure':<34} {'ours':<26} {'reference (same run)':<34} {'target':<18}")
    batch(100_000 if q else 500_000, 10 if q else 40)
    pairs(100_000 if q else 500_000, 10 if q else 20)
    fuzzy(100_000 if q else 500_000, 10 if q else 30)
    cold_start()
    monitor(8_640 if q else 86_400)
    jitter(2_000 if q else 20_000)
    parquet_read(300_000 if q else 3_000_000)
    worker_allocator(20_000 if q else 200_000)
    plot_memory(86_400 if q else 864_000)
    streaming(600 if q else 3_600, 50)
    identification(2_000 if q else 10_000)
    if a.json:
        Path(a.json).write_text(json.dumps(FIGS, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
