"""Monte-Carlo evaluation campaigns through the full pipeline (``fdi-expert evaluate``).

A campaign (:mod:`.campaign`) names the engines that make the data (:mod:`.engines`; engines of
other physics in :mod:`.physics`, the wander of their temperatures in :mod:`.fluctuation`),
whether the diagnosis model is first identified on each engine's own healthy data (as on
board, from data of one of three shapes), with and without the charge-air channels, the seeds,
and what is run: labelled snapshots, snapshots in wrong units, monitor runs with faults, long
healthy runs and the paper's bench test (:mod:`.runs`). :mod:`.scoring` measures (the checks
the truth decides in troubleshooting sessions in :mod:`.checks`), :mod:`.summary` gives every
figure over the seeds, :mod:`.format` writes the report.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..diagnosis import Diagnoser
from ..errors import FdiError
from ..knowledge.base import KnowledgeBase
from ..model import EngineModel, load_default_model
from ..model.faults import FaultSpec
from ..monitor import Monitor
from .campaign import (
    CALIBRATION_CAMPAIGN,
    CALIBRATION_SEEDS,
    TRUTHS,
    Campaign,
    PrognosisPlan,
    load_campaign,
)
from .engines import ModelTruth, Truth, drop_charge_air, truth_engine, unseen_engine
from .format import format_report
from .runs import (
    BENCH_FAULTS,
    GAP,
    STOP,
    bench_run,
    holds_run,
    hours_to_limit,
    identification_data,
    pair_snapshot_data,
    series_runs,
    service_history,
    snapshot_data,
    units_data,
    voyage_run,
    without_rows,
)
from .scoring import (
    score_bench,
    score_gap,
    score_healthy_prognosis,
    score_ideal,
    score_long,
    score_prognosis,
    score_series,
    score_several,
    score_snapshots,
    score_troubleshooting,
    score_units,
)
from .summary import summarise

COMPARED_FROM_S = 1800.0
"""The gap and stop runs are compared with the run without from this time on."""

ALONE = (("F3", (FaultSpec("F3"), 600.0, None, 0.08)),
         ("F6", (FaultSpec("F6"), 600.0, None, 0.05)),
         ("F1", (FaultSpec("F1", cylinder=3, direction="decrease"), 600.0, None, 0.05)))
"""Rough faults started alone on a healthy engine (the bench's rough clog and leak, and an
injector)."""


def diagnosis_model(c: Campaign, truth: Truth, reference: EngineModel, *, charge_air: bool,
                    rng: np.random.Generator, shape: str | None = None
                    ) -> tuple[EngineModel, dict[str, Any]]:
    """The model diagnosis uses: the reference (or the truth's own file), or one identified on
    the truth's healthy data (of ``shape``, else the campaign's first); and a summary of the
    identification."""
    if not c.identify:
        return (truth.model if isinstance(truth, ModelTruth) else reference), {}
    from ..model.identify import identify
    shape = shape or c.identification.shape
    data = identification_data(truth, c.identification, rng, shape=shape)
    if not charge_air:
        data = drop_charge_air(data)
    res = identify(data, prior=reference.file, source=f"{c.name}-{truth.name}-healthy",
                   sha256="0" * 64, name=f"{truth.name}-identified")
    t = data["time"]
    summary = {"shape": shape, "data_rows": int(t.size),
               "row_period_s": float(np.median(np.diff(t))) if t.size > 1 else None,
               "rows": res.n_rows, "regions": res.n_regions, "inputs": list(res.model.inputs),
               "channels": {f.channel: {"rms_physical": f.rms_before, "rms_corrected": f.rms_after,
                                        "degree": f.degree, "noise": f.fast, "model_error": f.slow}
                            for f in res.fits}}
    return EngineModel(res.model), summary


def knowledge_for(c: Campaign, model: EngineModel, kb: KnowledgeBase | None,
                  expert: str | None = None) -> KnowledgeBase:
    """The knowledge base: the one given; else an expert layer (``expert``, or the shipped one
    with ``kb_from_model``) over the diagnosis model's signature table, as ``kb build --model``
    makes it; else the shipped knowledge base."""
    if kb is not None:
        return kb
    from ..diagnosis import default_kb_path
    from ..knowledge.base import load_kb
    if expert is None and not (c.kb_from_model and c.identify):
        return load_kb(default_kb_path())
    from ..channels import ESTIMATED
    from ..knowledge.build import build_checked
    from ..resources import shipped
    _text, built = build_checked(model, expert or str(shipped("knowledge/expert.yaml")),
                                 out=f"<knowledge base built on {model.file.name}>",
                                 channels=ESTIMATED)
    return built


def run_configuration(c: Campaign, truth: Truth, reference: EngineModel, *, charge_air: bool,
                      kb: KnowledgeBase | None, expert: str | None = None,
                      shape: str | None = None, truth_name: str | None = None
                      ) -> dict[str, Any]:
    """One engine at the campaign's (first) seed, with or without the charge-air channels,
    identified on data of ``shape``: identify, then every measure."""
    seed = c.seed                  # the same data with and without the charge-air channels
    shape = shape or c.identification.shape
    try:
        model, ident = diagnosis_model(c, truth, reference, charge_air=charge_air,
                                       rng=np.random.default_rng(seed + 1), shape=shape)
        knowledge = knowledge_for(c, model, kb, expert)
        if c.max_faults is not None:
            knowledge = dataclasses.replace(knowledge, max_faults=c.max_faults)
        if c.mismatch_prior is not None:
            knowledge = dataclasses.replace(knowledge, mismatch_prior=c.mismatch_prior)
    except FdiError as e:
        # identification (or the knowledge base built on its model) failed on this engine's
        # data: a result of the campaign, not an error of its files (the expert layer was
        # built over the reference model first, by run_campaign)
        return {"truth": truth_name or truth.name, "engine": truth.name, "seed": seed,
                "charge_air": charge_air, "identified": c.identify,
                **({"shape": shape} if c.identify else {}), "failed": 1,
                "error": f"{type(e).__name__}: {e}"}
    dx = Diagnoser(model, knowledge)
    mon = Monitor(dx)
    keep = (lambda d: d) if charge_air else drop_charge_air
    out: dict[str, Any] = {"truth": truth_name or truth.name, "engine": truth.name,
                           "seed": seed, "charge_air": charge_air, "identified": c.identify,
                           "failed": 0, "model": model.file.name,
                           "kb": {"path": knowledge.path, "sha256": knowledge.sha256}}
    if c.identify:
        out["shape"] = shape
    if ident:
        out["identification"] = ident
    if c.snapshots is not None:
        data, specs, sev, offsets = snapshot_data(truth, c.snapshots,
                                                  np.random.default_rng(seed))
        out["snapshots"] = score_snapshots(dx, keep(data), specs, sev, offsets)
        # the same snapshots without noise, and healthy: what one snapshot can tell at best
        clean, *_ = snapshot_data(truth, c.snapshots, np.random.default_rng(seed), noise=False)
        clean_h, *_ = snapshot_data(truth, c.snapshots, np.random.default_rng(seed),
                                    noise=False, faults=False)
        ideal = score_ideal(dx, keep(data), keep(clean), keep(clean_h), specs, sev, offsets)
        if ideal is not None:
            out["snapshots"]["ideal"] = ideal
        if c.snapshots.pairs is not None:
            pdata, labels, _psev = pair_snapshot_data(truth, c.snapshots,
                                                      np.random.default_rng([seed, 20]))
            at_id = np.flatnonzero(offsets == 0)
            single = dx.evaluate({k: np.asarray(v)[at_id] for k, v in keep(data).items()})
            out["snapshots"]["several"] = score_several(
                dx, single, [specs[i] for i in at_id], dx.evaluate(keep(pdata)), labels)
        if c.troubleshooting is not None:
            out["troubleshooting"] = score_troubleshooting(
                dx, keep(data), specs, c.troubleshooting, seed=seed, sev=sev, clean=clean,
                clean_healthy=clean_h)
    if c.units is not None:
        plan = c.snapshots
        where = {} if plan is None else {"speed": plan.speed, "load_band": plan.load_band}
        cases = units_data(truth, c.units, np.random.default_rng([seed, 13]), **where)
        out["units"] = score_units(dx, [(m, keep(d)) for m, d in cases])
    if c.series is not None:
        out["series"] = _series(c, truth, mon, keep, seed)
    if c.prognosis is not None:
        out["prognosis"] = _prognosis(c.prognosis, truth, dx, keep, seed)
    lr = c.long_runs
    if lr is not None:
        rng = np.random.default_rng(seed + 11)
        if lr.holds is not None:
            t, d = holds_run(truth, lr.holds, rng)
            out["holds"] = score_long(mon.run(t, keep(d)), hours=t.size / 3600.0)
            out["holds"]["points"] = lr.holds.points
        if lr.voyage is not None:
            t, d = voyage_run(truth, lr.voyage, rng)
            out["voyage"] = score_long(mon.run(t, keep(d)), hours=t.size / 3600.0)
            out["voyage"]["intake_drift_K"] = lr.voyage.intake_drift_K
        if lr.bench:
            out.update(_bench(truth, mon, keep, rng, seed))
    return out


def _series(c: Campaign, truth: Truth, mon: Monitor, keep: Any, seed: int) -> dict[str, Any]:
    """Monitor runs with faults: on the first profile at the first intake-air offset (the main
    figures), then on every other profile, and at every other offset, each a set of runs of
    its own (``per_condition``)."""
    plan = c.series
    assert plan is not None
    p0, o0 = plan.profiles[0], plan.intake_offset_K[0]
    conditions = [(p0, o0)] + [(p, o0) for p in plan.profiles[1:]] \
        + [(p0, o) for o in plan.intake_offset_K[1:]]

    def one(k: int, profile: str, offset: float) -> dict[str, Any]:
        rng = np.random.default_rng(seed + 7 if k == 0 else [seed, 7, k])
        runs = ((spec, sv, keep(d), t) for spec, sv, d, t in
                series_runs(truth, plan, rng, profile=profile, intake_offset_K=offset))
        res = score_series(mon, runs, onset_s=plan.onset_s, duration_s=plan.duration_s)
        res.update({"profile": profile, "intake_offset_K": offset})
        return res

    out = one(0, p0, o0)
    if len(conditions) > 1:
        out["per_condition"] = {_condition(p, o, o0): one(k, p, o)
                                for k, (p, o) in enumerate(conditions) if k}
    return out


def _prognosis(plan: PrognosisPlan, truth: Truth, dx: Diagnoser, keep: Any, seed: int
               ) -> dict[str, Any]:
    """Each slowly growing fault alone in weeks of service (``service_history``), the monitor
    over the whole history (it is causal: its rows up to a day are what it gives on the data up
    to that day), ``prognose`` at each of the plan's days against the truth; a healthy
    history."""
    out: dict[str, Any] = {}
    for k, (fault, reach) in enumerate(plan.grows_to):
        rate = reach / (plan.over_days * plan.hours_per_day)
        lim = dx.kb.fault(fault).limit if fault in dx.kb.of_kind("engine") else None
        if lim is None:
            out[fault] = {"fault": fault, "error": "no limit in the knowledge base"}
            continue
        t, d, sev = service_history(truth, np.random.default_rng([seed, 21, k]), days=plan.days,
                                    hours_per_day=plan.hours_per_day, dt_s=plan.dt_s,
                                    faults=((FaultSpec(fault), rate),))
        frame = Monitor(dx).run(t, keep(d)).to_frame()
        out[fault] = score_prognosis(
            frame, lambda s, lim=lim, rate=rate: hours_to_limit(
                truth, dx.model, lim, rate=rate, severity_now=s),
            sev[:, 0], fault, at_days=plan.at_days, model=dx.model, kb=dx.kb)
        out[fault].update({"grows_to": reach, "over_days": plan.over_days,
                           "rate_per_running_hour": rate, "limit": lim.value,
                           "indicator": lim.indicator})
    if plan.healthy_days:
        t, d, _sev = service_history(truth, np.random.default_rng([seed, 22]),
                                     days=plan.healthy_days, hours_per_day=plan.hours_per_day,
                                     dt_s=plan.dt_s)
        out["healthy"] = score_healthy_prognosis(Monitor(dx).run(t, keep(d)).to_frame(),
                                                 model=dx.model, kb=dx.kb,
                                                 horizon_h=plan.horizon_h)
    return out


def _condition(profile: str, offset: float, base: float) -> str:
    return profile if offset == base else f"{profile}, intake {offset:+g} K"


def _bench(truth: Truth, mon: Monitor, keep: Any, rng: np.random.Generator, seed: int
           ) -> dict[str, Any]:
    """The bench replay; the same run with a gap and with a stop (the same noise draws
    elsewhere); the faults alone."""
    out: dict[str, Any] = {}
    t, d = bench_run(truth, np.random.default_rng([seed, 17]))
    ref = mon.run(t, keep(d))
    out["bench"] = score_bench(ref, faults=BENCH_FAULTS)
    tg, dg = without_rows(t, d, GAP)
    out["bench_gap"] = score_gap(ref, mon.run(tg, keep(dg)), after_s=COMPARED_FROM_S,
                                 faults=BENCH_FAULTS)
    out["bench_gap"].update({"gap_from_s": GAP[0], "gap_s": GAP[1]})
    ts, ds = bench_run(truth, np.random.default_rng([seed, 17]), stop=STOP)
    out["bench_stop"] = score_gap(ref, mon.run(ts, keep(ds)), after_s=COMPARED_FROM_S,
                                  faults=BENCH_FAULTS)
    out["bench_stop"].update({"stop_from_s": STOP[0], "stop_s": STOP[1]})
    alone: dict[str, Any] = {}
    for name, fault in ALONE:
        t, d = bench_run(truth, rng, duration_s=1200.0, faults=(fault,))
        alone[name] = score_bench(mon.run(t, keep(d)), faults=(fault,))["faults"][0]
    t, d = bench_run(truth, rng, duration_s=1200.0,
                     faults=((FaultSpec("P"), 600.0, None, 0.05),))
    res = mon.run(t, keep(d))
    after = t >= 600.0
    flagged = np.flatnonzero(after & ~np.isin(res.status, ("normal", "indeterminate")))
    alone["power_drop"] = {"severity": 0.05, "reported_after_s":
                           float(t[flagged[0]] - 600.0) if flagged.size else None,
                           "status": str(res.status[-1])}
    out["bench_alone"] = alone
    return out


def run_campaign(c: Campaign, *, model: EngineModel | None = None,
                 kb: KnowledgeBase | None = None, expert: str | None = None) -> dict[str, Any]:
    """Run a campaign, every configuration once per seed; ``model``/``kb`` override the shipped
    ones (``kb`` a KnowledgeBase); ``expert`` (an expert layer's path) is built over each
    configuration's model instead.

    The report has one entry per configuration (truth, charge-air setting, identification
    shape): its figures at each seed (``per_seed``, each today's configuration record) and over
    the seeds (``summary``: every figure as mean, min, max and the seeds that gave it)."""
    reference = model or load_default_model()
    if expert is not None and kb is None:
        knowledge_for(c, reference, None, expert)     # a bad expert layer is an error here
    groups: dict[tuple[str, bool, str], dict[str, dict[str, Any]]] = {}
    for seed in c.seeds:
        cs = c.with_seed(seed)
        for name in c.truths:
            truth = truth_engine(name, reference, seed=seed, fluctuation=c.fluctuation)
            label = name if name in TRUTHS else truth.name
            for ca in (c.charge_air if c.identify else (False,)):
                for shape in (c.shapes if c.identify else (c.identification.shape,)):
                    cfg = run_configuration(cs, truth, reference, charge_air=ca, kb=kb,
                                            expert=expert, shape=shape, truth_name=label)
                    groups.setdefault((label, ca, shape), {})[str(seed)] = cfg
    configs = []
    for (label, ca, shape), per_seed in groups.items():
        ok = [cfg for cfg in per_seed.values() if not cfg.get("failed")]
        entry: dict[str, Any] = {"truth": label, "charge_air": ca, "identified": c.identify,
                                 "seeds": [int(s) for s in per_seed]}
        if c.identify:
            entry["shape"] = shape
        entry["engines"] = [cfg["engine"] for cfg in per_seed.values()]
        entry["failed"] = {s: cfg["error"] for s, cfg in per_seed.items() if cfg.get("failed")}
        entry["model"] = ok[0]["model"] if ok else None
        entry["kb"] = ok[0]["kb"] if ok else None
        entry["summary"] = summarise(per_seed)
        entry["per_seed"] = per_seed
        configs.append(entry)
    overlap = list(c.calibration_overlap())
    return {"campaign": c.name, "seeds": list(c.seeds),
            "calibration": {"campaign": CALIBRATION_CAMPAIGN, "seeds": list(CALIBRATION_SEEDS),
                            "overlap": overlap},
            "configurations": configs}


def calibration_note(c: Campaign) -> str | None:
    """The note ``evaluate`` prints when a campaign's seeds overlap the calibration seeds."""
    overlap = c.calibration_overlap()
    if not overlap:
        return None
    return (f"note: seed(s) {', '.join(map(str, overlap))} of this campaign are the ones "
            f"knowledge/expert.yaml's membership threshold and false-alarm leak were calibrated "
            f"on ({CALIBRATION_CAMPAIGN}); figures at them are not independent of that "
            "calibration")


__all__ = ["Campaign", "calibration_note", "diagnosis_model", "format_report", "load_campaign",
           "run_campaign", "run_configuration", "truth_engine", "unseen_engine"]
