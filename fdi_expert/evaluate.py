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
      sensor_drift_K: [20, 40]  # thermocouple drifts (sensor faults), each thermocouple and sign
      per_sensor: 10
    series:                   # optional: monitor runs (persistence)
      runs_per_fault: 2
      duration_s: 900
      onset_s: 300
      severities: [0.03]

Measures (those of the diagnosis benchmarks): detection rate (faulty samples flagged), false
alarm rate (healthy samples flagged), isolation accuracy (the true fault, or a fault of its
ambiguity group, ranked first, over the detected faulty samples; for a monitor run, over the
last 10 % of the run), the mean probability of the true fault on detected samples, a
confusion matrix per fault, for series the detection delay, and for drifting thermocouples how
often the right one is named and how often an engine fault is reported instead.

``unseen`` is an engine the team has not fitted: the reference with its constants moved by
a seeded random amount (fuel map, breathing, efficiency, temperatures, pipes), see
:func:`unseen_engine`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import ScenarioError
from .faults import FaultSpec, all_variants, combine, fault_variation
from .model import EngineModel, load_engine
from .model.equations import HEALTHY, paper_from_reduced, reduced_from_paper
from .model.simulate import add_sensor_noise, propeller_rack
from .yamlio import LineDict, line_of, load_yaml, require_number

if TYPE_CHECKING:
    from .diagnosis import Diagnoser
    from .knowledge.base import KnowledgeBase

KIND = "fdi-expert-campaign"


@dataclass(frozen=True, slots=True)
class SnapshotPlan:
    healthy: int = 3000
    per_variant: int = 20
    severities: tuple[float, ...] = (0.03, 0.05, 0.10)
    speed: tuple[float, float] = (900.0, 1800.0)
    load_band: tuple[float, float] = (0.9, 1.1)
    sensor_drift_K: tuple[float, ...] = (20.0, 40.0)   # thermocouple drifts (sensor faults)
    per_sensor: int = 10                              # snapshots per thermocouple, sign, drift


@dataclass(frozen=True, slots=True)
class SensorDrift:
    """A drifting thermocouple: the label of a sensor-fault sample."""

    channel: str
    direction: str
    fault: str = "sensor"

    def detail(self) -> dict:
        return {"channel": self.channel, "direction": self.direction}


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
        keys(s, {"healthy", "per_variant", "severities", "speed", "load_band", "sensor_drift_K",
                 "per_sensor"}, "snapshots.")
        w = "snapshots."
        snaps = SnapshotPlan(int(num(s, "healthy", w, 3000, 0, 1e7)),
                             int(num(s, "per_variant", w, 20, 0, 1e6)),
                             nums(s, "severities", w, (0.03, 0.05, 0.10), 0.0, 0.9),
                             nums(s, "speed", w, (900.0, 1800.0), 300, 2500, 2),
                             nums(s, "load_band", w, (0.9, 1.1), 0.3, 1.5, 2),
                             nums(s, "sensor_drift_K", w, (20.0, 40.0), 0.0, 500.0),
                             int(num(s, "per_sensor", w, 10, 0, 1e6)))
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


def snapshot_data(truth: EngineModel, plan: SnapshotPlan, rng: np.random.Generator
                  ) -> tuple[dict[str, np.ndarray], list, np.ndarray]:
    """Measured snapshots (dict of arrays, edge units) and labels (spec, SensorDrift or None;
    severity: fraction for engine faults, kelvin for drifts)."""
    from .channels import TEMPERATURES
    specs: list = [None] * plan.healthy
    sev = [0.0] * plan.healthy
    variants = all_variants()
    for spec in variants:
        for s in plan.severities:
            specs += [spec] * plan.per_variant
            sev += [s] * plan.per_variant
    drifts = [SensorDrift(ch, d) for ch in TEMPERATURES for d in ("increase", "decrease")]
    for dr in drifts:
        for k in plan.sensor_drift_K:
            specs += [dr] * plan.per_sensor
            sev += [k] * plan.per_sensor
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
    for dr in drifts:
        mask = np.array([sp is dr for sp in specs])
        out[dr.channel][mask] += (1 if dr.direction == "increase" else -1) * sev_arr[mask]
    return out, specs, sev_arr


# -- measures --------------------------------------------------------------------------------

def _rate(k: int, n: int) -> float | None:
    return k / n if n else None


def _rows(out: dict[str, np.ndarray], mask: np.ndarray) -> dict[str, np.ndarray]:
    """The rows ``mask`` of every per-row array of a Diagnoser.evaluate result."""
    return {k: v[mask] for k, v in out.items()
            if isinstance(v, np.ndarray) and v.shape[:1] == mask.shape}


def score_snapshots(dx: Diagnoser, data: dict[str, np.ndarray], specs: list,
                    sev: np.ndarray) -> dict[str, Any]:
    """Measures over labelled snapshots: engine faults, healthy cases and thermocouple drifts."""
    out_all = dx.evaluate(data)
    is_drift = np.array([isinstance(s, SensorDrift) for s in specs])
    res = _score_engine(dx, _rows(out_all, ~is_drift),
                        [s for s, d in zip(specs, is_drift) if not d], sev[~is_drift])
    if is_drift.any():
        res["sensor_faults"] = _score_drifts(dx, _rows(out_all, is_drift),
                                             [s for s, d in zip(specs, is_drift) if d])
    return res


def _score_engine(dx: Diagnoser, out: dict[str, np.ndarray], specs: list,
                  sev: np.ndarray) -> dict[str, Any]:
    faults = dx.faults
    flagged = out["determinate"] & (out["p_no_fault"] < dx.threshold)
    top = np.argmax(out["p_fault"], axis=1)
    truth = np.array([-1 if s is None else faults.index(s.fault) for s in specs])
    healthy = truth < 0
    faulty = ~healthy
    group_ok = np.array([t >= 0 and faults[top[i]] in dx.groups[faults[t]]
                         for i, t in enumerate(truth)])
    p_true = np.array([out["p_fault"][i, t] if t >= 0 else np.nan for i, t in enumerate(truth)])
    hit = flagged & faulty
    res: dict[str, Any] = {
        "healthy": int(healthy.sum()), "faulty": int(faulty.sum()),
        "false_alarm_rate": _rate(int(flagged[healthy].sum()), int(healthy.sum())),
        "detection_rate": _rate(int(hit.sum()), int(faulty.sum())),
        "isolation_accuracy": _rate(int(group_ok[hit].sum()), int(hit.sum())),
        "mean_p_true_detected": float(np.nanmean(p_true[hit])) if hit.any() else None,
        "indeterminate": int((~out["determinate"]).sum()),
        "per_fault": {}, "per_severity": {}, "confusion": {}}
    labels = ["no_fault", *faults]
    pred = np.where(flagged, top + 1, 0)
    for t, f in enumerate(faults):
        m = truth == t
        if not m.any():
            continue
        row = {"n": int(m.sum()), "detection_rate": _rate(int(flagged[m].sum()), int(m.sum())),
               "isolation_accuracy": _rate(int(group_ok[m & flagged].sum()),
                                           int((m & flagged).sum()))}
        if f == "F1":      # the sub-hypothesis on detected samples: right cylinder and direction
            ok = [dx.best_detail("F1", out["posterior"][i]) == specs[i].detail()
                  for i in np.flatnonzero(m & flagged)]
            row["sub_hypothesis_accuracy"] = float(np.mean(ok)) if ok else None
        res["per_fault"][f] = row
        res["confusion"][f] = {lab: int(np.sum(pred[m] == j)) for j, lab in enumerate(labels)}
    res["confusion"]["no_fault"] = {lab: int(np.sum(pred[healthy] == j))
                                    for j, lab in enumerate(labels)}
    for sv in sorted(set(sev[faulty].tolist())):
        m = faulty & (sev == sv)
        res["per_severity"][f"{sv:g}"] = {
            "detection_rate": _rate(int(flagged[m].sum()), int(m.sum())),
            "isolation_accuracy": _rate(int(group_ok[m & flagged].sum()), int((m & flagged).sum()))}
    return res


def _score_drifts(dx: Diagnoser, out: dict[str, np.ndarray],
                  drifts: list[SensorDrift]) -> dict[str, Any]:
    """How often a drifting thermocouple is named (channel, direction), and how often an
    engine fault is reported instead."""
    flagged = out["determinate"] & (out["p_no_fault"] < dx.threshold)
    named = 0
    for j, d in enumerate(drifts):
        ps = out["p_sensor"][j]
        if ps.size and ps.max() >= 0.5:
            f = dx.sensor_faults[int(np.argmax(ps))]
            named += dx.best_detail(f, out["posterior"][j]) == d.detail()
    return {"n": len(drifts), "flagged_as_engine_fault": _rate(int(flagged.sum()), len(drifts)),
            "identified": _rate(int(named), len(drifts))}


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
    run = simulate(truth, bench_scenario(truth, n_points=80, hold_s=120, seed=c.seed + 1,
                                         lag=True))      # bench data: thermocouples lag
    return EngineModel(identify(run, prior=reference.file, source=f"{c.name}-bench",
                                sha256="0" * 64).model)


def series_runs(truth: EngineModel, plan: SeriesPlan, rng: np.random.Generator,
                speed: tuple[float, float] = (1000.0, 1800.0)):
    """Monitor runs: (label spec or None, severity, data dict, time) for healthy and faulty runs."""
    from .model.simulate import FaultEvent, Scenario, simulate
    variants = all_variants()
    by_fault: dict[str, list[FaultSpec]] = {}
    for v in variants:
        by_fault.setdefault(v.fault, []).append(v)
    jobs: list[tuple[FaultSpec | None, float]] = []
    for _ in range(plan.runs_per_fault):
        jobs.append((None, 0.0))
        for f, vs in by_fault.items():
            for s in plan.severities:
                jobs.append((vs[int(rng.integers(len(vs)))], s))
    n = int(round(plan.duration_s))
    t = np.arange(n, dtype=float)
    for spec, sev in jobs:
        n_op = float(rng.uniform(*speed))
        x_op = float(propeller_rack(truth, [n_op])[0] * rng.uniform(0.9, 1.1))
        faults = () if spec is None else (FaultEvent(spec, plan.onset_s, None, sev),)
        sc = Scenario(name="campaign", seed=int(rng.integers(2 ** 31)), dt_s=1.0, time=t,
                      engine_speed=np.full(n, n_op), rack_position=np.full(n, x_op),
                      faults=faults, noise=True, lag=True)
        run = simulate(truth, sc)
        yield spec, sev, {k: v for k, v in run.items() if k not in ("time", "true_fault")}, t


def score_series(dx: Diagnoser, truth: EngineModel, plan: SeriesPlan,
                 rng: np.random.Generator) -> dict[str, Any]:
    from .monitor import Monitor
    mon = Monitor(dx)
    rows = []
    for spec, sev, data, t in series_runs(truth, plan, rng):
        res = mon.run(t, data)
        before = t < plan.onset_s
        after = ~before
        flagged = res.status == "fault"
        alarm_before = bool(flagged[before].any())
        if spec is None:
            rows.append({"fault": None, "false_alarm": bool(flagged.any()),
                         "healthy_rows_flagged": float(flagged.mean())})
            continue
        hit = np.flatnonzero(flagged & after)
        tail = after & (t >= t[-1] - 0.1 * (t[-1] - plan.onset_s))
        top = res.top_fault[tail]
        ok = bool(hit.size) and np.mean(np.isin(top, list(dx.groups[spec.fault]))) >= 0.5
        rows.append({"fault": spec.fault, "severity": sev, "detected": bool(hit.size),
                     "delay_s": float(t[hit[0]] - plan.onset_s) if hit.size else None,
                     "isolated": ok, "false_alarm": alarm_before})
    healthy = [r for r in rows if r["fault"] is None]
    faulty = [r for r in rows if r["fault"] is not None]
    out: dict[str, Any] = {
        "runs": len(rows), "duration_s": plan.duration_s, "onset_s": plan.onset_s,
        "false_alarm_rate": _rate(sum(r["false_alarm"] for r in healthy), len(healthy)),
        "detection_rate": _rate(sum(r["detected"] for r in faulty), len(faulty)),
        "isolation_accuracy": _rate(sum(r["isolated"] for r in faulty),
                                    sum(r["detected"] for r in faulty)),
        "alarms_before_onset": sum(r["false_alarm"] for r in faulty), "per_fault": {},
        "per_severity": {}}
    for sv in sorted({r["severity"] for r in faulty}):
        rs = [r for r in faulty if r["severity"] == sv]
        out["per_severity"][f"{sv:g}"] = {
            "detection_rate": _rate(sum(r["detected"] for r in rs), len(rs)),
            "isolation_accuracy": _rate(sum(r["isolated"] for r in rs), sum(r["detected"] for r in rs))}
    for f in dx.faults:
        rs = [r for r in faulty if r["fault"] == f]
        if not rs:
            continue
        delays = [r["delay_s"] for r in rs if r["delay_s"] is not None]
        out["per_fault"][f] = {"runs": len(rs),
                               "detection_rate": _rate(sum(r["detected"] for r in rs), len(rs)),
                               "isolation_accuracy": _rate(sum(r["isolated"] for r in rs),
                                                           sum(r["detected"] for r in rs)),
                               "median_delay_s": float(np.median(delays)) if delays else None,
                               "max_delay_s": float(np.max(delays)) if delays else None}
    return out


def run_campaign(c: Campaign, *, model: EngineModel | None = None,
                 kb: KnowledgeBase | None = None) -> dict[str, Any]:
    """Run a campaign; ``model``/``kb`` override the shipped ones (``kb`` a KnowledgeBase)."""
    from .diagnosis import Diagnoser, default_kb_path
    from .knowledge.base import load_kb
    from .model import load_default_model
    reference = model or load_default_model()
    truth = truth_engine(c, reference)
    diag_model = diagnosis_model(c, truth, reference)
    kb = kb or load_kb(default_kb_path())
    dx = Diagnoser(diag_model, kb)
    report: dict[str, Any] = {"campaign": c.name, "seed": c.seed, "truth": truth.file.name,
                              "identified": c.identify, "kb": {"path": kb.path, "sha256": kb.sha256}}
    if c.snapshots is not None:
        rng = np.random.default_rng(c.seed)
        data, specs, sev = snapshot_data(truth, c.snapshots, rng)
        report["snapshots"] = score_snapshots(dx, data, specs, sev)
    if c.series is not None:
        report["series"] = score_series(dx, truth, c.series, np.random.default_rng(c.seed + 7))
    return report


def _pct(x) -> str:
    return "   -  " if x is None else f"{100 * x:5.1f}%"


def format_report(r: dict[str, Any], *, against: dict[str, Any] | None = None) -> str:
    """The campaign report as text; with ``against``, each figure with its change."""
    def fig(section, key, sub=None):
        def get(rep):
            d = rep.get(section, {})
            d = d.get("per_fault", {}).get(sub, {}) if sub else d
            return d.get(key)
        v = get(r)
        s = _pct(v)
        if against is not None:
            w = get(against)
            if v is not None and w is not None and abs(v - w) > 1e-12:
                s += f" ({100 * (v - w):+.1f})"
        return s

    lines = [f"campaign {r['campaign']} (seed {r['seed']}), data from engine '{r['truth']}'"
             + (", model identified on its bench data" if r["identified"] else "")]
    for section, what in (("snapshots", "snapshots"), ("series", "monitor runs")):
        if section not in r:
            continue
        s = r[section]
        lines.append("")
        n = (f"{s['healthy']} healthy, {s['faulty']} faulty {what}" if section == "snapshots"
             else f"{s['runs']} {what} of {s['duration_s']:g} s, fault onset at {s['onset_s']:g} s")
        lines.append(f"{section}: {n}")
        lines.append(f"  false alarms {fig(section, 'false_alarm_rate')}   detection "
                     f"{fig(section, 'detection_rate')}   isolation {fig(section, 'isolation_accuracy')}")
        if section == "snapshots" and s.get("mean_p_true_detected") is not None:
            lines.append(f"  mean probability of the true fault when detected: "
                         f"{s['mean_p_true_detected']:.2f}")
        lines.append("  fault   detection  isolation" + ("  median/max delay" if section == "series" else ""))
        for f, row in s["per_fault"].items():
            extra = ""
            if section == "series":
                md, mx = row.get("median_delay_s"), row.get("max_delay_s")
                extra = f"  {md:.0f} / {mx:.0f} s" if md is not None else "  -"
            if row.get("sub_hypothesis_accuracy") is not None:
                extra += f"  (cylinder and direction right: {_pct(row['sub_hypothesis_accuracy'])})"
            lines.append(f"  {f:<6} {fig(section, 'detection_rate', f):>10} "
                         f"{fig(section, 'isolation_accuracy', f):>10}{extra}")
        if section == "snapshots" and "sensor_faults" in s:
            sf = s["sensor_faults"]
            lines.append(f"  thermocouple drifts ({sf['n']}): named with the right channel and "
                         f"direction {_pct(sf['identified']).strip()}, flagged as an engine fault "
                         f"{_pct(sf['flagged_as_engine_fault']).strip()}")
        if s.get("per_severity"):
            lines.append("  by severity: " + ", ".join(
                f"{k}: det {_pct(v['detection_rate']).strip()} iso {_pct(v['isolation_accuracy']).strip()}"
                for k, v in s["per_severity"].items()))
        if section == "snapshots":
            lines.append("  confusion (rows: true fault; columns: flagged as)")
            labels = list(next(iter(s["confusion"].values())).keys())
            lines.append("           " + " ".join(f"{lab[:8]:>8}" for lab in labels))
            for f, row in s["confusion"].items():
                lines.append(f"  {f:<8} " + " ".join(f"{row[lab]:>8}" for lab in labels))
    return "\n".join(lines)
