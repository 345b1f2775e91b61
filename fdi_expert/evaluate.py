"""Monte-Carlo evaluation campaigns through the full pipeline (``fdi-expert evaluate``).

A campaign (YAML)::

    schema_version: 1
    kind: fdi-expert-campaign
    name: default
    seed: 1
    truth: reference          # engine that makes the data: reference | unseen | MODEL.yaml
    identify: false           # true: identify a model on the truth's healthy bench data first
    snapshots:
      healthy: 3000           # healthy snapshots
      per_variant: 20         # snapshots per fault variant and severity
      severities: [0.03, 0.05, 0.10]
      speed: [900, 1800]      # rpm, uniform
      load_band: [0.9, 1.1]   # rack = propeller-law rack x uniform factor
    series:                   # optional: monitor runs (persistence)
      runs_per_fault: 2
      duration_s: 900
      onset_s: 300
      severities: [0.03]

Measures (those of the diagnosis benchmarks): detection rate (faulty samples flagged), false
alarm rate (healthy samples flagged), isolation accuracy (the true fault, or a fault of its
ambiguity group, ranked first, over faulty samples), the mean probability of the true fault on
detected samples, a confusion matrix per fault, and for series the detection delay.

``unseen`` is an engine the team has not fitted: the reference with its constants moved by
a seeded random amount (fuel map, breathing, efficiency, temperatures, pipes), see
:func:`unseen_engine`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ScenarioError
from .faults import FaultSpec, all_variants, combine, fault_variation
from .model import EngineModel, load_engine
from .model.equations import HEALTHY, paper_from_reduced, reduced_from_paper
from .model.simulate import add_sensor_noise, propeller_rack
from .yamlio import LineDict, line_of, load_yaml, require_number

KIND = "fdi-expert-campaign"


@dataclass(frozen=True, slots=True)
class SnapshotPlan:
    healthy: int = 3000
    per_variant: int = 20
    severities: tuple[float, ...] = (0.03, 0.05, 0.10)
    speed: tuple[float, float] = (900.0, 1800.0)
    load_band: tuple[float, float] = (0.9, 1.1)


@dataclass(frozen=True, slots=True)
class SeriesPlan:
    runs_per_fault: int = 2
    duration_s: float = 900.0
    onset_s: float = 300.0
    severities: tuple[float, ...] = (0.03,)


@dataclass(frozen=True, slots=True)
class Campaign:
    name: str
    seed: int
    truth: str
    identify: bool
    snapshots: SnapshotPlan | None
    series: SeriesPlan | None
    path: str = ""


def unseen_engine(model: EngineModel, *, seed: int) -> EngineModel:
    """An engine the team has not seen: the reference's constants moved by seeded amounts."""
    rng = np.random.default_rng(seed)
    c = model.constants
    b1, b2, b3 = c.b_c
    a1, a2, a3 = c.a_c
    red = reduced_from_paper(c.a_T)
    red[:, 0] += rng.uniform(-15, 15, red.shape[0])
    red[:, 1] *= rng.uniform(0.95, 1.05)
    d = np.array(c.d_c) * np.r_[rng.uniform(0.97, 1.03), np.ones(len(c.d_c) - 1)]
    c2 = replace(c, b_c=(b1, b2 * rng.uniform(0.96, 1.04), b3 * rng.uniform(0.96, 1.04)),
                 a_c=(a1 * rng.uniform(0.95, 1.05), a2, a3), d_c=tuple(d),
                 a_T=tuple(map(tuple, paper_from_reduced(red))),
                 filter=replace(c.filter, length=c.filter.length * rng.uniform(0.7, 1.5)),
                 feed=replace(c.feed, length=c.feed.length * rng.uniform(0.7, 1.3)),
                 P_ref=c.P_ref * rng.uniform(0.9, 1.2))
    return EngineModel(replace(model.file, constants=c2, name=f"unseen-{seed}"))


def load_campaign(path: str | Path) -> Campaign:
    path = str(path)
    d = load_yaml(path, error=ScenarioError)
    if not isinstance(d, LineDict):
        raise ScenarioError(f"{path}:1: expected a mapping (a campaign)")

    def err(c, k, what):
        return ScenarioError(f"{path}:{line_of(c, k)}: {what}")

    def keys(c, allowed, where):
        if not isinstance(c, dict):
            raise err(c, None, f"{where}: expected a mapping")
        for k in c:
            if k not in allowed:
                raise err(c, k, f"{where}{k}: unknown key; expected one of {', '.join(sorted(allowed))}")

    keys(d, {"schema_version", "kind", "name", "description", "seed", "truth", "identify",
             "snapshots", "series"}, "")
    if d.get("kind") != KIND:
        raise err(d, "kind", f"kind: expected '{KIND}'")

    def num(c, k, where, default, lo=None, hi=None):
        if k not in c:
            return default
        return require_number(c[k], where=f"{path}:{line_of(c, k)}: {where}{k}",
                              error=ScenarioError, lo=lo, hi=hi)

    def nums(c, k, where, default, lo, hi, n=None):
        if k not in c:
            return default
        v = c[k]
        if not isinstance(v, list) or not v or (n is not None and len(v) != n):
            raise err(c, k, f"{where}{k}: expected a list of {n or 'one or more'} numbers")
        return tuple(require_number(x, where=f"{path}:{line_of(v, i)}: {where}{k}[{i}]",
                                    error=ScenarioError, lo=lo, hi=hi) for i, x in enumerate(v))

    snaps = series = None
    if "snapshots" in d:
        s = d["snapshots"]
        keys(s, {"healthy", "per_variant", "severities", "speed", "load_band"}, "snapshots.")
        w = "snapshots."
        snaps = SnapshotPlan(int(num(s, "healthy", w, 3000, 0, 1e7)),
                             int(num(s, "per_variant", w, 20, 0, 1e6)),
                             nums(s, "severities", w, (0.03, 0.05, 0.10), 0.0, 0.9),
                             nums(s, "speed", w, (900.0, 1800.0), 300, 2500, 2),
                             nums(s, "load_band", w, (0.9, 1.1), 0.3, 1.5, 2))
    if "series" in d:
        s = d["series"]
        keys(s, {"runs_per_fault", "duration_s", "onset_s", "severities"}, "series.")
        w = "series."
        series = SeriesPlan(int(num(s, "runs_per_fault", w, 2, 0, 1000)),
                            num(s, "duration_s", w, 900.0, 60, 1e6),
                            num(s, "onset_s", w, 300.0, 0, 1e6),
                            nums(s, "severities", w, (0.03,), 0.0, 0.9))
        if series.onset_s >= series.duration_s:
            raise err(s, "onset_s", "series.onset_s: must be below duration_s")
    truth = d.get("truth", "reference")
    if not isinstance(truth, str):
        raise err(d, "truth", "truth: expected reference, unseen or a model file path")
    ident = d.get("identify", False)
    if not isinstance(ident, bool):
        raise err(d, "identify", "identify: expected true or false")
    return Campaign(str(d.get("name", Path(path).stem)), int(num(d, "seed", "", 0, 0)), truth,
                    ident, snaps, series, path)


# -- data ------------------------------------------------------------------------------------

def operating_points(model: EngineModel, rng: np.random.Generator, n: int,
                     plan: SnapshotPlan) -> tuple[np.ndarray, np.ndarray]:
    speed = rng.uniform(*plan.speed, n)
    rack = np.clip(propeller_rack(model, speed) * rng.uniform(*plan.load_band, n), 5.0, 100.0)
    return speed, rack


def snapshot_data(truth: EngineModel, plan: SnapshotPlan, rng: np.random.Generator):
    """Measured snapshots (dict of arrays, edge units) and labels (spec or None, severity)."""
    specs: list[FaultSpec | None] = [None] * plan.healthy
    sev = [0.0] * plan.healthy
    variants = all_variants()
    for spec in variants:
        for s in plan.severities:
            specs += [spec] * plan.per_variant
            sev += [s] * plan.per_variant
    n = len(specs)
    speed, rack = operating_points(truth, rng, n, plan)
    sev_arr = np.array(sev)
    variations = []
    for spec in variants:
        mask = np.array([sp is spec for sp in specs])
        if mask.any():
            variations.append(fault_variation(spec.fault, severity=np.where(mask, sev_arr, 0.0),
                                              cylinder=spec.cylinder, direction=spec.direction,
                                              mode=spec.mode, speed_coupling=0.0))
    var = combine(variations) if variations else HEALTHY
    est = truth.estimate(engine_speed=speed, rack_position=rack, variation=var)
    out = {"engine_speed": speed.copy(), "rack_position": rack.copy(),
           **{ch: np.asarray(v, dtype=float).copy() for ch, v in est.items()
              if ch != "fuel_filter_dp"}}
    add_sensor_noise(truth, out, rng, probe_bias=False)
    return out, specs, sev_arr


# -- measures --------------------------------------------------------------------------------

def _rate(k: int, n: int) -> float | None:
    return k / n if n else None


def score_snapshots(dx, data, specs, sev) -> dict[str, Any]:
    out = dx.evaluate(data)
    flagged = out["determinate"] & (out["p_no_fault"] < dx.threshold)
    faults = dx.net.faults
    top = np.argmax(out["p_fault"], axis=1)
    truth = np.array([-1 if s is None else faults.index(s.fault) for s in specs])
    healthy = truth < 0
    group_ok = np.array([t >= 0 and faults[top[i]] in dx.groups[faults[t]]
                         for i, t in enumerate(truth)])
    p_true = np.array([out["p_fault"][i, t] if t >= 0 else np.nan for i, t in enumerate(truth)])
    res: dict[str, Any] = {
        "healthy": int(healthy.sum()), "faulty": int((~healthy).sum()),
        "false_alarm_rate": _rate(int(flagged[healthy].sum()), int(healthy.sum())),
        "detection_rate": _rate(int(flagged[~healthy].sum()), int((~healthy).sum())),
        "isolation_accuracy": _rate(int(group_ok[~healthy].sum()), int((~healthy).sum())),
        "mean_p_true_detected": float(np.nanmean(p_true[flagged & ~healthy]))
        if (flagged & ~healthy).any() else None,
        "indeterminate": int((~out["determinate"]).sum()),
        "per_fault": {}, "per_severity": {}, "confusion": {}}
    labels = ["no_fault", *faults]
    pred = np.where(flagged, top + 1, 0)
    for t, f in enumerate(faults):
        m = truth == t
        if not m.any():
            continue
        row = {"n": int(m.sum()), "detection_rate": _rate(int(flagged[m].sum()), int(m.sum())),
               "isolation_accuracy": _rate(int(group_ok[m].sum()), int(m.sum()))}
        if f == "F1":      # the sub-hypothesis: right cylinder and direction
            best = out["posterior"][:, 1:].argmax(axis=1)
            ok = [dx.kb.variants[best[i]].detail == specs[i].detail() for i in np.flatnonzero(m)]
            row["sub_hypothesis_accuracy"] = float(np.mean(ok))
        res["per_fault"][f] = row
        res["confusion"][f] = {lab: int(np.sum(pred[m] == j)) for j, lab in enumerate(labels)}
    res["confusion"]["no_fault"] = {lab: int(np.sum(pred[healthy] == j))
                                    for j, lab in enumerate(labels)}
    for s in sorted(set(sev[~healthy].tolist())):
        m = (~healthy) & (sev == s)
        res["per_severity"][f"{s:g}"] = {
            "detection_rate": _rate(int(flagged[m].sum()), int(m.sum())),
            "isolation_accuracy": _rate(int(group_ok[m].sum()), int(m.sum()))}
    return res


def truth_engine(c: Campaign, reference: EngineModel) -> EngineModel:
    if c.truth == "reference":
        return reference
    if c.truth == "unseen":
        return unseen_engine(reference, seed=c.seed + 1000)
    return load_engine(c.truth)


def diagnosis_model(c: Campaign, truth: EngineModel, reference: EngineModel) -> EngineModel:
    """The model diagnosis uses: the reference, or one identified on the truth's bench data."""
    if not c.identify:
        return reference if c.truth == "reference" else truth
    from .model.identify import identify
    from .model.simulate import bench_scenario, simulate
    run = simulate(truth, bench_scenario(truth, n_points=80, hold_s=50, seed=c.seed + 1))
    return EngineModel(identify(run, prior=reference.file, source=f"{c.name}-bench",
                                sha256="0" * 64).model)
