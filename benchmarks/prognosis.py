"""The figures of issue #21's "done when", measured through the real pipeline (not a speed
benchmark: the time ``prognose`` takes is printed beside each figure).

    python benchmarks/prognosis.py unseen-physics      # about 4 minutes
    python benchmarks/prognosis.py physics-a
    python benchmarks/prognosis.py physics-a --seeds 43,51,59,67,75   # other seeds
    python benchmarks/prognosis.py timing              # about 1 minute

``timing``: the "done when"'s time for ``prognose`` on 24 days of 10 s rows (18 h a day, a
clog growing, on the engine the shipped model describes, seeds 3 and 11): ``monitor``'s
results to CSV, then the installed ``fdi-expert prognose RESULTS.csv --format json`` in a
fresh process, three times, beside ``fdi-expert diagnose examples/snapshot.json`` (start-up).

For each of five seeds: an engine of other physics, identified from 600 of its own healthy
1 Hz rows (with the charge-air channels) and given a knowledge base built on that model; a
filter clogging steadily (30 % of its flow diameter in 24 days of 18 h running, 10 s rows,
none while stopped, holds of 1-3 h joined by slow ramps: ``evaluate.runs.service_history``),
``monitor`` then ``prognose`` on the data up to day 12 and up to day 16, against the truth
engine's own running hours until its filter differential pressure at the rated point reaches
0.8 bar; and a healthy 12-day history, with what it predicts due within 2000 running hours.
"""

import sys
import tempfile
import time as T
from pathlib import Path

import numpy as np

from fdi_expert.diagnosis import Diagnoser
from fdi_expert.evaluate import diagnosis_model, knowledge_for, load_campaign
from fdi_expert.evaluate.engines import truth_engine
from fdi_expert.evaluate.runs import hours_to_filter_limit, service_history
from fdi_expert.faults import FaultSpec
from fdi_expert.model import load_default_model
from fdi_expert.monitor import Monitor
from fdi_expert.prognosis import history_from_frame, prognose

RATE = 0.30 / (24 * 18)          # the filter loses 30 % of its diameter in 24 days of 18 h
IDENTIFY = """schema_version: 1
kind: fdi-expert-campaign
name: identify
seeds: [3]
truth: unseen-physics
identify: true
kb_from_model: true
charge_air: [true]
identification: {shape: holds, rows: 600, hold_s: 60, intake_spread_K: 2}
snapshots: {healthy: 10}
"""


def timing() -> None:
    import subprocess

    from fdi_expert.diagnosis import load_diagnoser
    from fdi_expert.evaluate.engines import ModelTruth
    from fdi_expert.io.series import write_csv

    root = Path(__file__).resolve().parents[1]
    exe = Path(sys.executable).with_name("fdi-expert")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "fdi_expert.cli"]
    m, dx = load_default_model(), load_diagnoser()
    tmp = Path(tempfile.mkdtemp())
    for seed in (3, 11):
        t, d, _sev = service_history(ModelTruth(m, "reference"), np.random.default_rng(seed),
                                     days=24, faults=((FaultSpec("F3"), RATE),))
        out = tmp / f"results-{seed}.csv"
        write_csv(out, Monitor(dx).run(t, d).columns())
        walls = []
        for _ in range(3):
            t0 = T.perf_counter()
            p = subprocess.run([*cmd, "prognose", str(out), "--format", "json"], cwd=root,
                               capture_output=True, text=True)
            walls.append(T.perf_counter() - t0)
        t0 = T.perf_counter()
        subprocess.run([*cmd, "diagnose", "examples/snapshot.json"], cwd=root,
                       capture_output=True)
        start = T.perf_counter() - t0
        print(f"timing seed {seed}: {t.size:,} rows; prognose exit {p.returncode}, "
              f"{min(walls):.2f}-{max(walls):.2f} s (target < 10 s; diagnose start-up "
              f"{start:.2f} s)", flush=True)


def main() -> None:
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("engine", nargs="?", default="unseen-physics",
                    help="physics-a, unseen-physics or timing")
    ap.add_argument("--seeds", default="3,11,19,27,35",
                    help="comma-separated seeds (default: the campaign's five)")
    args = ap.parse_args()
    tname = args.engine
    seeds = [int(x) for x in args.seeds.split(",") if x.strip()]
    if tname == "timing":
        timing()
        return
    ref = load_default_model()
    path = Path(tempfile.mkdtemp()) / "identify.yaml"
    path.write_text(IDENTIFY)
    c = load_campaign(path)
    for seed in seeds:
        truth = truth_engine(tname, ref, seed=seed)
        m, _ = diagnosis_model(c, truth, ref, charge_air=True,
                               rng=np.random.default_rng(seed + 1), shape="holds")
        dx = Diagnoser(m, knowledge_for(c, m, None, None))
        for days in (12, 16):
            t, d, sev = service_history(truth, np.random.default_rng(seed), days=days,
                                        faults=((FaultSpec("F3"), RATE),))
            res = Monitor(dx).run(t, d)
            t0 = T.time()
            p = prognose(history_from_frame(res.to_frame()), model=m, kb=dx.kb)
            took = T.time() - t0
            f = next((r for r in p["faults"] if r["fault"] == "F3"), None)
            lim = f["limit_in_running_hours"] if f else None
            tl = hours_to_filter_limit(truth, m, rate=RATE, severity_now=float(sev[-1, 0]))
            if lim:
                inside = lim["low"] <= tl <= (lim["high"] if lim["high"] is not None else np.inf)
                print(f"{tname} seed {seed} day {days}: true {tl:.0f} h, predicted "
                      f"{lim['estimate']:.0f} ({lim['low']:.0f}-{lim['high']}) error "
                      f"{100 * (lim['estimate'] - tl) / tl:+.1f} %, interval holds it: {inside}; "
                      f"sizes scaled by {f.get('sizing_scale')} to the measured dp; "
                      f"prognose {took:.1f} s", flush=True)
            else:
                print(f"{tname} seed {seed} day {days}: true {tl:.0f} h, no limit predicted "
                      f"({f and f['trend']})", flush=True)
        t, d, _sev = service_history(truth, np.random.default_rng(seed + 100), days=12)
        p = prognose(history_from_frame(Monitor(dx).run(t, d).to_frame()), model=m, kb=dx.kb)
        due = [r["fault"] for r in p["faults"] if r["limit_in_running_hours"]
               and r["limit_in_running_hours"]["estimate"] <= 2000]
        print(f"{tname} seed {seed} healthy 12 days: faults led "
              f"{[r['fault'] for r in p['faults']]}, due within 2000 h: {due}", flush=True)


if __name__ == "__main__":
    main()
