"""Residuals -> evidence -> ranked Diagnosis.

Snapshot -> validation (ranges: an implausible value makes the channel invalid, never a fault)
-> residuals at the measured speed and rack -> normalised residuals z = (r - bias) / sigma ->
memberships -> soft evidence -> posteriors (compiled network) -> ranking with detail, ambiguity
group and explanation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .channels import CHANNELS, INPUTS
from .knowledge.base import KnowledgeBase, load_kb
from .knowledge.isolability import ambiguity_groups
from .model import EngineModel, load_engine
from .reasoning.compiled import STATES, CompiledNetwork, compile_network, fault_posterior, posterior
from .reasoning.fuzzy import memberships
from .residuals import CommonMode
from .resources import shipped
from .snapshot import Snapshot, snapshot_from_mapping

DEFAULT_KB = "knowledge/injection.yaml"
SCHEMA_VERSION = 1


@dataclass(frozen=True, slots=True)
class RankedFault:
    fault: str
    name: str
    probability: float
    detail: dict
    group: tuple[str, ...]

    def to_dict(self) -> dict:
        return {"fault": self.fault, "name": self.name, "probability": self.probability,
                "detail": dict(self.detail), "group": list(self.group)}


@dataclass(frozen=True, slots=True)
class Diagnosis:
    status: str
    p_no_fault: float
    ranking: tuple[RankedFault, ...]
    residuals: dict[str, float]
    normalized: dict[str, float]
    symptoms: dict[str, dict[str, float]]
    explanation: tuple[str, ...]
    unobserved: tuple[str, ...]
    warnings: tuple[str, ...]
    model: dict[str, str]
    kb: dict[str, str]
    time: float | None = None
    engine_id: str | None = None
    check_first: dict[str, str] = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The JSON object of interfaces.md §4."""
        return {"schema_version": SCHEMA_VERSION, "time": self.time, "engine_id": self.engine_id,
                "status": self.status, "p_no_fault": self.p_no_fault,
                "ranking": [r.to_dict() for r in self.ranking],
                "residuals": dict(self.residuals), "normalized": dict(self.normalized),
                "symptoms": {k: dict(v) for k, v in self.symptoms.items()},
                "explanation": list(self.explanation), "unobserved": list(self.unobserved),
                "warnings": list(self.warnings), "model": dict(self.model), "kb": dict(self.kb)}


class Diagnoser:
    """A model and a knowledge base, compiled once; immutable, safe to share between threads."""

    def __init__(self, model: EngineModel, kb: KnowledgeBase, *, threshold: float = 0.5):
        self.model = model
        self.kb = kb
        self.net: CompiledNetwork = compile_network(kb)
        self.threshold = threshold
        self.groups = ambiguity_groups(kb)
        noise = model.file.noise
        self._bias = np.array([noise[ch].bias for ch in kb.channels])
        self._std = np.array([noise[ch].std for ch in kb.channels])
        self.common_mode = common_mode_of(model, kb.channels)

    # -- arrays ------------------------------------------------------------------------------
    def validate(self, data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Range checks and input masks: {'clean': {channel: (n,)}, 'invalid', 'ok_inputs',
        'running', 'inside'}. An implausible value becomes NaN (invalid, never a fault)."""
        n = len(next(iter(data.values())))
        clean = {}
        invalid = np.zeros((n, len(CHANNELS)), dtype=bool)
        for j, (ch, spec) in enumerate(CHANNELS.items()):
            if ch not in data:
                continue
            v = np.asarray(data[ch], dtype=float).copy()
            lo, hi = spec.valid_range
            bad = np.isfinite(v) & ((v < lo) | (v > hi))
            invalid[:, j] = bad
            v[bad] = np.nan
            clean[ch] = v
        ok_in = np.ones(n, dtype=bool)
        for ch in INPUTS:
            ok_in &= np.isfinite(clean.get(ch, np.full(n, np.nan)))
        speed = clean.get("engine_speed", np.full(n, np.nan))
        rack = clean.get("rack_position", np.full(n, np.nan))
        rng = self.model.file.operating_range
        running = ok_in & (speed >= rng.idle_speed * 0.95)
        inside = running & rng.inside(np.nan_to_num(speed), np.nan_to_num(rack))
        clean["engine_speed"] = np.where(ok_in, speed, 1000.0)     # placeholders, masked below
        clean["rack_position"] = np.where(ok_in, rack, 50.0)
        return {"clean": clean, "invalid": invalid, "ok_inputs": ok_in, "running": running,
                "inside": inside, "n": n}

    def normalise(self, R: np.ndarray) -> np.ndarray:
        """z = (r - bias) / sigma, shape (n, n_channels)."""
        return (R - self._bias) / self._std

    def infer(self, z_star: np.ndarray) -> dict[str, np.ndarray]:
        """Evidence (decorrelated z*, NaN = unobserved) -> memberships and posteriors."""
        mu = memberships(z_star, **self.kb.membership)
        post = posterior(self.net, mu)
        p0, pf = fault_posterior(self.net, post)
        return {"mu": mu, "posterior": post, "p_no_fault": p0, "p_fault": pf}

    # -- arrays ------------------------------------------------------------------------------
    def evaluate(self, data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Batch core: data {channel: (n,)} -> dict of arrays (residuals, z, mu, posteriors)."""
        v = self.validate(data)
        n = v["n"]
        res = self.model.residuals(v["clean"])
        R = np.stack([res.get(ch, np.full(n, np.nan)) for ch in self.kb.channels], axis=1)
        R[~v["inside"]] = np.nan
        Z, f = self.common_mode.remove(self.normalise(R))
        out = self.infer(Z)
        determinate = v["inside"] & np.any(np.isfinite(Z), axis=1)
        return {"residuals": R, "z": Z, "common_mode": f, **out, "determinate": determinate,
                "ok_inputs": v["ok_inputs"], "running": v["running"], "inside": v["inside"],
                "invalid": v["invalid"]}

    # -- one snapshot ------------------------------------------------------------------------
    def diagnose(self, measurements: dict | Snapshot) -> Diagnosis:
        """Diagnose one snapshot (a mapping of channel values or a parsed Snapshot)."""
        snap = measurements if isinstance(measurements, Snapshot) else \
            snapshot_from_mapping(measurements)
        data = {ch: np.array([v]) for ch, v in snap.measurements.items()}
        if not data:
            data = {"engine_speed": np.array([np.nan])}
        out = self.evaluate(data)
        return self._record(out, 0, snap)

    def diagnose_frame(self, df):
        """A pandas DataFrame of channel columns -> DataFrame of posteriors, one row per row."""
        import pandas as pd
        data = {c: df[c].to_numpy(dtype=float) for c in df.columns if c in CHANNELS}
        out = self.evaluate(data)
        status = np.where(~out["determinate"], "indeterminate",
                          np.where(out["p_no_fault"] < self.threshold, "fault", "normal"))
        cols = {"status": status, "p_no_fault": out["p_no_fault"]}
        for k, f in enumerate(self.net.faults):
            cols[f"p_{f}"] = out["p_fault"][:, k]
        top = np.array(self.net.faults)[np.argmax(out["p_fault"], axis=1)]
        cols["top_fault"] = np.where(status == "fault", top, "")
        return pd.DataFrame(cols, index=df.index)

    def _record(self, out, i: int, snap: Snapshot) -> Diagnosis:
        kb = self.kb
        warnings = list(snap.warnings)
        invalid = [ch for j, ch in enumerate(CHANNELS) if out["invalid"][i, j]]
        for ch in invalid:
            warnings.append(f"{ch}: value {snap.measurements[ch]:g} is implausible (valid "
                            f"{CHANNELS[ch].valid_range[0]:g}..{CHANNELS[ch].valid_range[1]:g} "
                            f"{CHANNELS[ch].unit}): sensor problem, channel excluded")
        unobserved = [ch for ch in snap.unobserved if ch in CHANNELS] + invalid
        if not out["ok_inputs"][i]:
            warnings.append("engine_speed or rack_position missing or invalid: no residual can "
                            "be formed")
        elif not out["running"][i]:
            warnings.append("engine stopped or below idle: no diagnosis")
        elif not out["inside"][i]:
            warnings.append("operating point outside the model's identified range: no diagnosis")
        determinate = bool(out["determinate"][i])
        p0 = float(out["p_no_fault"][i]) if determinate else float("nan")
        status = ("indeterminate" if not determinate else
                  "fault" if p0 < self.threshold else "normal")
        post = out["posterior"][i]
        pf = out["p_fault"][i]
        ranking = []
        for k, f in enumerate(kb.faults):
            hs = [h for h in range(1, len(self.net.hypotheses)) if self.net.fault_index[h] == k]
            best = max(hs, key=lambda h: post[h])
            detail = kb.variants[best - 1].detail
            ranking.append(RankedFault(f.id, f.name, float(pf[k]) if determinate else 0.0,
                                       detail, self.groups[f.id]))
        ranking.sort(key=lambda r: -r.probability)
        residuals, normalized, symptoms = {}, {}, {}
        for c, ch in enumerate(kb.channels):
            if np.isfinite(out["z"][i, c]):
                residuals[ch] = round(float(out["residuals"][i, c]), 6)
                normalized[ch] = round(float(out["z"][i, c]), 4)
                symptoms[ch] = {s: round(float(out["mu"][i, c, j]), 4)
                                for j, s in enumerate(STATES)}
        expl = self._explain(ranking[:2], symptoms) if status == "fault" else []
        if status == "normal":
            expl = ["no symptom strong enough to outweigh the no-fault hypothesis"]
        return Diagnosis(status=status, p_no_fault=p0, ranking=tuple(ranking),
                         residuals=residuals, normalized=normalized, symptoms=symptoms,
                         explanation=tuple(expl), unobserved=tuple(dict.fromkeys(unobserved)),
                         warnings=tuple(warnings),
                         model={"path": self.model.file.path, "sha256": self.model.file.sha256},
                         kb={"path": kb.path, "sha256": kb.sha256}, time=snap.time,
                         engine_id=snap.engine_id,
                         check_first={f.id: f.check_first for f in kb.faults})

    def _explain(self, top: list[RankedFault], symptoms) -> list[str]:
        lines = []
        for r in top:
            v = next(v for v in self.kb.fault(r.fault).variants if v.detail == r.detail)
            for s in v.symptoms:
                m = symptoms.get(s.channel)
                if m is None:
                    lines.append(f"{s.channel} unobserved: cannot confirm {r.fault}")
                    continue
                seen = m[s.direction]
                other = m["decrease" if s.direction == "increase" else "increase"]
                if seen >= 0.5:
                    lines.append(f"{s.channel} {s.direction} ({seen:.2f}) supports {r.fault}")
                elif other >= 0.5:
                    lines.append(f"{s.channel} {'decrease' if s.direction == 'increase' else 'increase'}"
                                 f" ({other:.2f}) contradicts {r.fault}")
                elif s.strength >= 0.8:
                    lines.append(f"{s.channel} normal ({m['normal']:.2f}) weighs against "
                                 f"{r.fault} (expected {s.direction})")
        return lines


def common_mode_of(model: EngineModel, channels: tuple[str, ...]) -> CommonMode:
    """The healthy common mode of the model file's residual correlation, on ``channels``."""
    f = model.file
    idx = [f.correlation_channels.index(ch) if ch in f.correlation_channels else -1
           for ch in channels]
    corr = np.eye(len(channels))
    for a, i in enumerate(idx):
        for b, j in enumerate(idx):
            if i >= 0 and j >= 0:
                corr[a, b] = f.correlation[i, j]
    return CommonMode.from_correlation(corr)


def default_kb_path() -> Path:
    return shipped(DEFAULT_KB)


def load_diagnoser(*, model: str | Path | None = None, kb: str | Path | None = None,
                   threshold: float = 0.5) -> Diagnoser:
    """A Diagnoser on the given model and knowledge base (the shipped ones by default)."""
    return Diagnoser(load_engine(model), load_kb(kb if kb is not None else default_kb_path()),
                     threshold=threshold)
