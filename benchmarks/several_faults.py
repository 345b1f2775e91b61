"""The monitor figure of issue #20's "done when", measured through the real pipeline on engines
of other physics (not a speed benchmark).

    python benchmarks/several_faults.py unseen-physics     # about 2 minutes
    python benchmarks/several_faults.py physics-a

For each of five seeds: the engine, identified from 600 of its own healthy 1 Hz rows (with the
charge-air channels) and given a knowledge base built on that model, once as built (one fault
at a time) and once with ``network: {max_faults: 2}``; a hold at 1500 rpm on the propeller law,
the filter clogged 8 % from 400 s and cylinder 2 injecting 5 % less from 1200 s (the two-fault
scenario ``scenarios/clog-then-injector.yaml`` on the truth engine); ``monitor`` on it: the
share of rows after 1400 s with p_F3 and p_F1 both at 0.5 or more, the episodes, and the
sizes over the last 400 s (the median of each fault's severity, as the top fault or the second
fault sized beside it, against the truth: 8 % and 5 %).
"""

import dataclasses
import sys
import tempfile
from pathlib import Path

import numpy as np
from prognosis import IDENTIFY  # benchmarks/prognosis.py: the same identification

from fdi_expert.diagnosis import Diagnoser
from fdi_expert.evaluate import diagnosis_model, knowledge_for, load_campaign
from fdi_expert.evaluate.engines import truth_engine
from fdi_expert.evaluate.runs import bench_run
from fdi_expert.faults import FaultSpec
from fdi_expert.model import load_default_model
from fdi_expert.monitor import Monitor

FAULTS = ((FaultSpec("F3"), 400.0, None, 0.08),
          (FaultSpec("F1", cylinder=2, direction="decrease"), 1200.0, None, 0.05))


def main() -> None:
    tname = sys.argv[1] if len(sys.argv) > 1 else "unseen-physics"
    ref = load_default_model()
    path = Path(tempfile.mkdtemp()) / "identify.yaml"
    path.write_text(IDENTIFY)
    c = load_campaign(path)
    for seed in (3, 11, 19, 27, 35):
        truth = truth_engine(tname, ref, seed=seed)
        m, _ = diagnosis_model(c, truth, ref, charge_air=True,
                               rng=np.random.default_rng(seed + 1), shape="holds")
        kb = knowledge_for(c, m, None, None)
        t, d = bench_run(truth, np.random.default_rng([seed, 20]), duration_s=2400.0,
                         faults=FAULTS)
        for max_faults in (1, 2):
            dx = Diagnoser(m, dataclasses.replace(kb, max_faults=max_faults))
            res = Monitor(dx).run(t, d)
            late = np.asarray(res.time) >= 1400.0
            p = {f: np.nan_to_num(res.p_fault[:, res.faults.index(f)]) for f in ("F1", "F3")}
            both = float(((p["F3"] >= 0.5) & (p["F1"] >= 0.5))[late].mean())
            eps = ", ".join(f"{e.fault or e.kind} {e.start:.0f}-"
                            f"{'end' if e.end is None else f'{e.end:.0f}'} s"
                            for e in (res.fault_episodes or res.episodes))
            print(f"{tname} seed {seed} max_faults {max_faults}: both at >= 0.5 after 1400 s "
                  f"on {100 * both:.1f} % of the rows; episodes: {eps or 'none'}; "
                  f"sized after 2000 s: {sizes(res.columns(), 2000.0)}", flush=True)


def sizes(cols: dict, after: float) -> str:
    """The median severity (%) of F1 and F3 over the rows after ``after`` where each is sized,
    as the top fault or as the second fault."""
    t = np.asarray(cols["time"], dtype=float)
    late = t >= after
    out = []
    for f in ("F3", "F1"):
        vals = []
        for fc, sc in (("top_fault", "severity"), ("second_fault", "second_severity")):
            if fc in cols and sc in cols:
                who = np.asarray(cols[fc], dtype=object)
                v = np.asarray(cols[sc], dtype=float)
                vals.append(v[late & (who == f) & np.isfinite(v)])
        v = np.concatenate(vals) if vals else np.zeros(0)
        out.append(f"{f} {100 * np.median(v):.1f} % ({v.size} rows)" if v.size
                   else f"{f} not sized")
    return ", ".join(out)


if __name__ == "__main__":
    main()
