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
from .knowledge.isolability import isolability
from .model import EngineModel, load_engine
from .reasoning.compiled import STATES, CompiledNetwork, compile_network, fault_posterior, posterior
from .reasoning.fuzzy import memberships
from .reasoning.rules import activations, compile_rules
from .residuals import common_mode_of
from .resources import shipped
from .snapshot import Snapshot, snapshot_from_mapping
from .validation import cross_check, describe, reason_codes, series_codes

CHANNEL_INDEX = {ch: j for j, ch in enumerate(CHANNELS)}
BLOCK_ROWS = 16384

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
    sensor_problems: tuple[RankedFault, ...] = ()

    def to_dict(self) -> dict:
        """The JSON object of interfaces.md §4 (plus ``sensor_problems``, see the README)."""
        return {"schema_version": SCHEMA_VERSION, "time": self.time, "engine_id": self.engine_id,
                "status": self.status, "p_no_fault": self.p_no_fault,
                "ranking": [r.to_dict() for r in self.ranking],
                "residuals": dict(self.residuals), "normalized": dict(self.normalized),
                "symptoms": {k: dict(v) for k, v in self.symptoms.items()},
                "explanation": list(self.explanation), "unobserved": list(self.unobserved),
                "warnings": list(self.warnings), "model": dict(self.model), "kb": dict(self.kb),
                "sensor_problems": [r.to_dict() for r in self.sensor_problems]}


class Diagnoser:
    """A model and a knowledge base, compiled once; immutable, safe to share between threads."""

    def __init__(self, model: EngineModel, kb: KnowledgeBase, *, threshold: float = 0.5):
        self.model = model
        self.kb = kb
        self.net: CompiledNetwork = compile_network(kb)
        self.threshold = threshold
        self.isolability = isolability(kb)
        self.groups = {f: self.isolability.group_of(f) for f in self.isolability.faults}
        noise = model.file.noise
        self._bias = np.array([noise[ch].bias for ch in kb.channels])
        self._std = np.array([noise[ch].std for ch in kb.channels])
        self.common_mode = common_mode_of(model, kb.channels)
        self.rules = compile_rules(kb)
        # engine faults are ranked; sensor-fault hypotheses (kind: sensor) compete in the same
        # network but count as "no engine fault" and are reported as sensor problems
        self.faults = tuple(f.id for f in kb.faults if f.kind == "engine")
        self.sensor_faults = tuple(f.id for f in kb.faults if f.kind == "sensor")
        all_ids = self.net.faults
        self._engine_cols = np.array([all_ids.index(f) for f in self.faults], dtype=int)
        self._sensor_cols = np.array([all_ids.index(f) for f in self.sensor_faults], dtype=int)
        self._hyps = {f: [h for h in range(1, len(self.net.hypotheses))
                          if self.net.fault_of[h] == f] for f in all_ids}

    # -- arrays ------------------------------------------------------------------------------
    def validate(self, data: dict[str, np.ndarray], *,
                 time: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Sensor validation (:mod:`fdi_expert.validation`) and input masks.

        Returns {'clean': {channel: (n,)} with invalid values as NaN, 'estimates' (the model at
        the measured speed and rack), 'codes' (n, n_channels) reason codes, 'invalid',
        'ok_inputs', 'running', 'inside', 'n'}. With ``time`` the series checks (frozen
        channels, spikes) run too.
        """
        n = len(next(iter(data.values())))
        data = {ch: np.asarray(v, dtype=float) for ch, v in data.items() if ch in CHANNELS}
        rng = self.model.file.operating_range
        nan = np.full(n, np.nan)
        speed0 = data.get("engine_speed", nan)
        codes = reason_codes(data, running=np.nan_to_num(speed0) >= rng.idle_speed * 0.95)
        if time is not None:
            series_codes(time, data, codes)
        ok_in = np.ones(n, dtype=bool)
        for ch in INPUTS:
            v = data.get(ch, nan)
            ok_in &= np.isfinite(v) & (codes.get(ch, np.zeros(n, np.int8)) == 0)
        speed = np.where(ok_in, data.get("engine_speed", nan), np.nan)
        rack = np.where(ok_in, data.get("rack_position", nan), np.nan)
        running = ok_in & (np.nan_to_num(speed) >= rng.idle_speed * 0.95)
        inside = running & rng.inside(np.nan_to_num(speed), np.nan_to_num(rack))
        # the model is evaluated only inside its range; other rows get a placeholder point
        # (their residuals are masked: those rows are indeterminate)
        est = self.model.estimate(engine_speed=np.where(inside, speed, 1000.0),
                                  rack_position=np.where(inside, rack, 50.0))
        cross_check(data, est, codes)
        clean = {ch: np.where(codes[ch] == 0, v, np.nan) for ch, v in data.items()}
        clean["engine_speed"], clean["rack_position"] = speed, rack
        code_arr = np.zeros((n, len(CHANNELS)), dtype=np.int8)
        for j, ch in enumerate(CHANNELS):
            if ch in codes:
                code_arr[:, j] = codes[ch]
        return {"clean": clean, "estimates": est, "codes": code_arr, "invalid": code_arr > 0,
                "ok_inputs": ok_in, "running": running, "inside": inside, "n": n}

    def normalise(self, R: np.ndarray) -> np.ndarray:
        """z = (r - bias) / sigma, shape (n, n_channels)."""
        return (R - self._bias) / self._std

    def infer(self, z_star: np.ndarray) -> dict[str, np.ndarray]:
        """Evidence (decorrelated z*, NaN = unobserved) -> memberships and posteriors."""
        mu = memberships(z_star, **self.kb.membership)
        post = posterior(self.net, mu)
        p_healthy, pf = fault_posterior(self.net, post)
        p_sensor = pf[:, self._sensor_cols]
        return {"mu": mu, "posterior": post, "p_healthy": p_healthy,
                "p_no_fault": p_healthy + p_sensor.sum(axis=1),
                "p_fault": pf[:, self._engine_cols], "p_sensor": p_sensor}

    # -- arrays ------------------------------------------------------------------------------
    def evaluate(self, data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Batch core: data {channel: (n,)} -> dict of arrays (residuals, z, mu, posteriors).

        Large batches are evaluated in blocks of ``BLOCK_ROWS`` rows: the temporaries then stay
        in cache, which doubles the throughput of a 500,000-row batch.
        """
        data = {ch: np.asarray(v, dtype=float) for ch, v in data.items() if ch in CHANNELS}
        n = len(next(iter(data.values()))) if data else 0
        if n <= BLOCK_ROWS:
            return self._evaluate_block(data)
        parts = [self._evaluate_block({ch: v[a:a + BLOCK_ROWS] for ch, v in data.items()})
                 for a in range(0, n, BLOCK_ROWS)]
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}

    def _evaluate_block(self, data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        v = self.validate(data)
        n = v["n"]
        clean, est = v["clean"], v["estimates"]
        R = np.full((n, len(self.kb.channels)), np.nan)
        for c, ch in enumerate(self.kb.channels):
            if ch in clean:
                np.subtract(clean[ch], est[ch], out=R[:, c])
        R[~v["inside"]] = np.nan
        Z, f = self.common_mode.remove(self.normalise(R))
        out = self.infer(Z)
        determinate = v["inside"] & np.any(np.isfinite(Z), axis=1)
        return {"residuals": R, "z": Z, "common_mode": f, **out, "determinate": determinate,
                "ok_inputs": v["ok_inputs"], "running": v["running"], "inside": v["inside"],
                "invalid": v["invalid"], "codes": v["codes"]}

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
        if not data:                      # no channel at all: every row is indeterminate
            data = {"engine_speed": np.full(len(df), np.nan)}
        out = self.evaluate(data)
        status = np.where(~out["determinate"], "indeterminate",
                          np.where(out["p_no_fault"] < self.threshold, "fault", "normal"))
        cols = {"status": status, "p_no_fault": out["p_no_fault"]}
        for k, f in enumerate(self.faults):
            cols[f"p_{f}"] = out["p_fault"][:, k]
        top = np.array(self.faults)[np.argmax(out["p_fault"], axis=1)]
        cols["top_fault"] = np.where(status == "fault", top, "")
        for k, f in enumerate(self.sensor_faults):
            cols[f"p_{f}"] = out["p_sensor"][:, k]
        return pd.DataFrame(cols, index=df.index)

    def best_detail(self, fault: str, posterior_row: np.ndarray) -> dict:
        """The detail of the fault's most probable sub-hypothesis."""
        best = max(self._hyps[fault], key=lambda h: posterior_row[h])
        return self.kb.variants[best - 1].detail

    def _record(self, out, i: int, snap: Snapshot) -> Diagnosis:
        kb = self.kb
        warnings = list(snap.warnings)
        invalid = [ch for j, ch in enumerate(CHANNELS) if out["invalid"][i, j]]
        for ch in invalid:
            warnings.append(describe(ch, int(out["codes"][i, CHANNEL_INDEX[ch]]),
                                     snap.measurements.get(ch)))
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
        pf, ps = out["p_fault"][i], out["p_sensor"][i]
        ranking = [RankedFault(f, kb.fault(f).name, float(pf[k]) if determinate else 0.0,
                               self.best_detail(f, post), self.groups[f])
                   for k, f in enumerate(self.faults)]
        ranking.sort(key=lambda r: -r.probability)
        sensors = [RankedFault(f, kb.fault(f).name, float(ps[k]), self.best_detail(f, post),
                               self.groups[f])
                   for k, f in enumerate(self.sensor_faults) if determinate and ps[k] >= 0.05]
        sensors.sort(key=lambda r: -r.probability)
        for r in sensors:
            if r.probability >= 0.5:
                where = ", ".join(f"{k} {v}" for k, v in r.detail.items())
                warnings.append(f"sensor problem probable ({r.probability:.2f}): {r.name} "
                                f"({where}); not an engine fault")
        residuals, normalized, symptoms = {}, {}, {}
        for c, ch in enumerate(kb.channels):
            if np.isfinite(out["z"][i, c]):
                residuals[ch] = round(float(out["residuals"][i, c]), 6)
                normalized[ch] = round(float(out["z"][i, c]), 4)
                symptoms[ch] = {s: round(float(out["mu"][i, c, j]), 4)
                                for j, s in enumerate(STATES)}
        expl = self._explain(ranking[:2], symptoms, out["mu"][i]) if status == "fault" else []
        if status == "normal":
            expl = ["no symptom strong enough to outweigh the no-fault hypothesis"]
        f = float(out["common_mode"][i]) if determinate else 0.0
        lim = self.common_mode.limit
        if abs(f) >= 1.0:
            expl.append(f"power and temperatures moved together by {f:+.1f} sigma: "
                        + (f"read as speed/rack sensor noise and removed" if abs(f) <= lim else
                           f"more than speed/rack noise explains ({lim:g} sigma); the rest is "
                           "kept as evidence"))
        return Diagnosis(status=status, p_no_fault=p0, ranking=tuple(ranking),
                         residuals=residuals, normalized=normalized, symptoms=symptoms,
                         explanation=tuple(expl), unobserved=tuple(dict.fromkeys(unobserved)),
                         warnings=tuple(warnings),
                         model={"path": self.model.file.path, "sha256": self.model.file.sha256},
                         kb={"path": kb.path, "sha256": kb.sha256}, time=snap.time,
                         engine_id=snap.engine_id,
                         check_first={f.id: f.check_first for f in kb.faults},
                         sensor_problems=tuple(sensors))

    def _explain(self, top: list[RankedFault], symptoms, mu: np.ndarray) -> list[str]:
        lines = []
        act = activations(self.rules, mu[None])[0]
        for r in top:
            v = next(v for v in self.kb.fault(r.fault).variants if v.detail == r.detail)
            a = act[self.rules.variants.index(v.id)]
            if np.isfinite(a):
                what = ("its symptom shows" if len(v.symptoms) == 1 else
                        f"all {len(v.symptoms)} of its symptoms show together")
                lines.append(f"fuzzy rule {v.id}: {a:.2f} (how strongly {what})")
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


def default_kb_path() -> Path:
    return shipped(DEFAULT_KB)


def load_diagnoser(*, model: str | Path | None = None, kb: str | Path | None = None,
                   threshold: float = 0.5) -> Diagnoser:
    """A Diagnoser on the given model and knowledge base (the shipped ones by default)."""
    return Diagnoser(load_engine(model), load_kb(kb if kb is not None else default_kb_path()),
                     threshold=threshold)
