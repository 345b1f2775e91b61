"""Monte-Carlo evaluation campaigns through the full pipeline (``fdi-expert evaluate``).

A campaign (:mod:`.campaign`) names the engines that make the data (:mod:`.engines`; engines of
other physics in :mod:`.physics`), whether the diagnosis model is first identified on each
engine's own healthy data (as on board), with and without the charge-air channels, and what is
run: labelled snapshots, monitor runs with faults, long healthy runs and the paper's bench test
(:mod:`.runs`). :mod:`.scoring` measures, :mod:`.format` writes the report.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..diagnosis import Diagnoser
from ..knowledge.base import KnowledgeBase
from ..model import EngineModel, load_default_model
from ..model.faults import FaultSpec
from ..monitor import Monitor
from .campaign import Campaign, load_campaign
from .engines import ModelTruth, Truth, drop_charge_air, truth_engine, unseen_engine
from .format import format_report
from .runs import (
    BENCH_FAULTS,
    bench_run,
    holds_run,
    identification_data,
    series_runs,
    snapshot_data,
    voyage_run,
)
from .scoring import (
    score_bench,
    score_ideal,
    score_long,
    score_series,
    score_snapshots,
    score_troubleshooting,
)

ALONE = (("F3", (FaultSpec("F3"), 600.0, None, 0.08)),
         ("F6", (FaultSpec("F6"), 600.0, None, 0.05)),
         ("F1", (FaultSpec("F1", cylinder=3, direction="decrease"), 600.0, None, 0.05)))
"""Rough faults started alone on a healthy engine (the bench's rough clog and leak, and an
injector)."""


def diagnosis_model(c: Campaign, truth: Truth, reference: EngineModel, *, charge_air: bool,
                    rng: np.random.Generator) -> tuple[EngineModel, dict[str, Any]]:
    """The model diagnosis uses: the reference (or the truth's own file), or one identified on
    the truth's healthy data; and a summary of the identification."""
    if not c.identify:
        return (truth.model if isinstance(truth, ModelTruth) else reference), {}
    from ..model.identify import identify
    data = identification_data(truth, c.identification, rng)
    if not charge_air:
        data = drop_charge_air(data)
    res = identify(data, prior=reference.file, source=f"{c.name}-{truth.name}-healthy",
                   sha256="0" * 64, name=f"{truth.name}-identified")
    summary = {"rows": res.n_rows, "regions": res.n_regions, "inputs": list(res.model.inputs),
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
                      kb: KnowledgeBase | None, expert: str | None = None) -> dict[str, Any]:
    """One engine, with or without the charge-air channels: identify, then every measure."""
    seed = c.seed                  # the same data with and without the charge-air channels
    model, ident = diagnosis_model(c, truth, reference, charge_air=charge_air,
                                   rng=np.random.default_rng(seed + 1))
    knowledge = knowledge_for(c, model, kb, expert)
    dx = Diagnoser(model, knowledge)
    mon = Monitor(dx)
    keep = (lambda d: d) if charge_air else drop_charge_air
    out: dict[str, Any] = {"truth": truth.name, "charge_air": charge_air,
                           "identified": c.identify, "model": model.file.name,
                           "kb": {"path": knowledge.path, "sha256": knowledge.sha256}}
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
        if c.troubleshooting is not None:
            out["troubleshooting"] = score_troubleshooting(dx, keep(data), specs,
                                                           c.troubleshooting, seed=seed)
    if c.series is not None:
        rng = np.random.default_rng(seed + 7)
        runs = ((spec, sv, keep(d), t) for spec, sv, d, t in series_runs(truth, c.series, rng))
        out["series"] = score_series(mon, runs, onset_s=c.series.onset_s,
                                     duration_s=c.series.duration_s)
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
            t, d = bench_run(truth, rng)
            out["bench"] = score_bench(mon.run(t, keep(d)), faults=BENCH_FAULTS)
            alone = {}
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
    """Run a campaign; ``model``/``kb`` override the shipped ones (``kb`` a KnowledgeBase);
    ``expert`` (an expert layer's path) is built over each configuration's model instead."""
    reference = model or load_default_model()
    configs = []
    for name in c.truths:
        truth = truth_engine(name, reference, seed=c.seed)
        for ca in (c.charge_air if c.identify else (False,)):
            configs.append(run_configuration(c, truth, reference, charge_air=ca, kb=kb,
                                             expert=expert))
    return {"campaign": c.name, "seed": c.seed, "configurations": configs}


__all__ = ["Campaign", "diagnosis_model", "format_report", "load_campaign", "run_campaign",
           "run_configuration", "truth_engine", "unseen_engine"]
