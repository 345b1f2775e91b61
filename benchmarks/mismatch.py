"""The network's mismatch node (issue #20, part 3) on models identified from each shape of
healthy data ships keep, measured through the real pipeline (not a speed benchmark).

    python benchmarks/mismatch.py                 # five seeds, about 70 s
    python benchmarks/mismatch.py --seeds 43,51

For each shape (1 Hz holds, a logbook, 1-min historian means) and seed: physics-a identified
from 600 of its own healthy rows (with the charge-air channels, the real-engines campaign's
identification) and a knowledge base built on that model. Then

* the case of the issue: 12 snapshots of a 10 % leak on physics-b (another engine) at
  1200-1800 rpm, 90-110 % of the propeller law, read with physics-a's model: the share that
  fits no hypothesis (p_mismatch >= 0.5), the largest p_F2 without the node (mismatch_prior
  0) and with it, the share where a fuel sample in spec moves p_F2 down by 8 % of itself or
  more, and the share not read `normal`;
* 200 healthy snapshots of physics-a at the same points, read with its own model: the share
  where the node takes the posterior, and the share not read `normal`.
"""

import argparse
import dataclasses

import numpy as np

from fdi_expert.diagnosis import Diagnoser
from fdi_expert.evaluate import diagnosis_model, knowledge_for, load_campaign
from fdi_expert.evaluate.engines import truth_engine
from fdi_expert.evaluate.physics import Conditions
from fdi_expert.faults import FaultSpec
from fdi_expert.model import load_default_model
from fdi_expert.resources import shipped

SHAPES = ("holds", "logbook", "historian")


def snapshots(truth, n: int, faults, seed: int) -> list[dict[str, float]]:
    rng = np.random.default_rng([seed, 2])
    speed = rng.uniform(1200, 1800, n)
    rack = truth.propeller_rack(speed) * rng.uniform(0.9, 1.1, n)
    out = truth.measure(time=np.arange(n, dtype=float), speed=speed, rack=rack,
                        faults=[(FaultSpec(f), np.full(n, s)) for f, s in faults],
                        conditions=Conditions(room_C=30.0, sea_C=20.0),
                        rng=np.random.default_rng([seed, 9]), lag=False, independent=True)
    return [{k: float(v[i]) for k, v in out.items() if k != "time"} for i in range(n)]


def p(d, fault: str) -> float:
    return next(r.probability for r in d.ranking if r.fault == fault)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="3,11,19,27,35")
    seeds = [int(s) for s in ap.parse_args().seeds.split(",")]
    ref = load_default_model()
    c = load_campaign(shipped("campaigns/real-engines.yaml"))
    print("shape     seed | leak on another engine: misfit  F2 max without node  F2 max with  "
          "moved by a sample  not normal | healthy: misfit  not normal")
    for shape in SHAPES:
        for seed in seeds:
            a = truth_engine("physics-a", ref, seed=seed)
            model, _ = diagnosis_model(c, a, ref, charge_air=True,
                                       rng=np.random.default_rng([seed, 4]), shape=shape)
            kb = knowledge_for(c, model, None)
            on = Diagnoser(model, kb)
            off = Diagnoser(model, dataclasses.replace(kb, mismatch_prior=0.0))
            rows = snapshots(truth_engine("physics-b", ref, seed=seed), 12, [("F6", 0.10)], seed)
            before = [off.diagnose(r) for r in rows]
            after = [on.diagnose(r) for r in rows]
            sample = [on.diagnose(r, observations={"fuel_sample": "in_spec"}) for r in rows]
            moved = np.mean([p(s, "F2") <= 0.92 * p(d, "F2") for s, d in zip(sample, after)])
            healthy = [on.diagnose(r) for r in snapshots(a, 200, [], seed + 100)]
            print(f"{shape:9s} {seed:4d} | {np.mean([d.p_mismatch >= 0.5 for d in after]):29.2f}"
                  f"  {max(p(d, 'F2') for d in before):19.3f}  "
                  f"{max(p(d, 'F2') for d in after):11.3f}  {moved:17.2f}  "
                  f"{np.mean([d.status != 'normal' for d in after]):10.2f} | "
                  f"{np.mean([d.p_mismatch >= 0.5 for d in healthy]):15.3f}  "
                  f"{np.mean([d.status != 'normal' for d in healthy]):10.3f}", flush=True)


if __name__ == "__main__":
    main()
