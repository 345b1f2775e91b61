"""What limits the "5 % power drop alone reported" figure of issue #19: the identified power
model against the truth, beside the model error it stores (not a speed benchmark).

    python benchmarks/power_model.py              # about 3 minutes: 20 seed runs
    python benchmarks/power_model.py --hold-s 30  # the same 600 rows as 20 holds of 30 s

For each engine of other physics (physics-a, physics-b), with and without the charge-air
channels, at the five seeds of ``campaigns/real-engines.yaml``: the model identified as the
campaign identifies it (600 healthy rows of 1 Hz holds, ``--hold-s`` each), then

* ``terms``: how many of eq. (8)'s terms the fit kept;
* ``stored``: the power channel's held-out model error (kW) the model file stores;
* ``truth``: the RMS of the truth engine's own power (no noise) less the model's estimate at the
  campaign's healthy snapshot points, over all of them and over the upper third of the speed
  range (kW), where the campaign draws its power drops;
* ``reported``: the share of the campaign's 5 % power-drop snapshots that the diagnosis does
  not call ``normal`` (the figure of the campaign, at the same draws).
"""

import argparse
import dataclasses
from pathlib import Path

import numpy as np

import fdi_expert.evaluate as E
from fdi_expert.diagnosis import NORMAL, Diagnoser
from fdi_expert.evaluate.engines import drop_charge_air, truth_engine
from fdi_expert.evaluate.runs import PowerDrop, snapshot_data
from fdi_expert.model import load_default_model
from fdi_expert.resources import shipped


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hold-s", type=float, default=None,
                    help="each hold of the identification data (default: the campaign's)")
    args = ap.parse_args()
    campaign = E.load_campaign(Path(shipped("campaigns/real-engines.yaml")))
    if args.hold_s is not None:
        plan = dataclasses.replace(campaign.identification, hold_s=args.hold_s)
        campaign = dataclasses.replace(campaign, identification=plan)
    ref = load_default_model()
    print(f"{'engine':10} {'seed':>4} {'charge air':>10} {'terms':>5} {'stored':>7} "
          f"{'truth':>6} {'top':>6} {'reported':>8}")
    for name in ("physics-a", "physics-b"):
        for seed in campaign.seeds:
            cs = campaign.with_seed(seed)
            truth = truth_engine(name, ref, seed=seed, fluctuation=campaign.fluctuation)
            for ca in (False, True):
                keep = (lambda d: d) if ca else drop_charge_air
                model, ident = E.diagnosis_model(cs, truth, ref, charge_air=ca,
                                                 rng=np.random.default_rng(seed + 1))
                dx = Diagnoser(model, E.knowledge_for(cs, model, None))
                assert cs.snapshots is not None
                data, specs, *_ = snapshot_data(truth, cs.snapshots, np.random.default_rng(seed))
                clean, *_ = snapshot_data(truth, cs.snapshots, np.random.default_rng(seed),
                                          noise=False, faults=False)
                drop = np.array([isinstance(s, PowerDrop) for s in specs])
                healthy = np.array([s is None for s in specs])
                ev = dx.evaluate({k: np.asarray(v)[drop] for k, v in keep(data).items()})
                pts = {k: np.asarray(v)[healthy] for k, v in keep(clean).items()}
                err = pts["engine_power"] - model.predict(pts).values["engine_power"]
                lo, hi = cs.snapshots.speed
                top = pts["engine_speed"] >= lo + 2.0 * (hi - lo) / 3.0
                print(f"{name:10} {seed:4d} {'with' if ca else 'without':>10} "
                      f"{int(np.count_nonzero(model.file.constants.d_c)):5d} "
                      f"{ident['channels']['engine_power']['model_error']:7.2f} "
                      f"{np.sqrt(np.mean(err ** 2)):6.2f} {np.sqrt(np.mean(err[top] ** 2)):6.2f} "
                      f"{np.mean(ev.status[ev.determinate] != NORMAL):8.2f}", flush=True)


if __name__ == "__main__":
    main()
