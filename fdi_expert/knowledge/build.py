"""Build a knowledge base from the signature table, then merge the hand-written expert layer.

The simulated layer is recomputed on every build; the expert layer (``knowledge/expert.yaml``)
is never touched by the build, so hand-written entries survive. Merging is by id: an expert
fault with a known id overrides the fields it gives (name, prior, check_first, ...), an expert
variant with a known id overrides the symptoms it lists, channel by channel; new ids are added.
"""

from __future__ import annotations

import copy
from typing import Any

from ..faults import FAULT_NAMES
from ..model.engine import EngineModel
from ..signatures import Signature, signature_table
from .base import KIND, SCHEMA_VERSION

DEFAULT_FALSE_ALARM = 0.01


def variant_id(sig: Signature) -> str:
    s = sig.spec
    if s.fault == "F1":
        return f"F1.cyl{s.cylinder}.{s.direction}"
    if s.fault == "F2":
        return f"F2.{s.mode}"
    return s.fault


REFERENCE_SEVERITY_PERCENT = 5.0      # "a few percent": the severity strengths refer to
STRENGTH_RANGE = (0.3, 0.95)


def strength_from_sensitivity(sens: float, *, psi: float, threshold_z: float) -> float:
    """How likely the symptom shows: P(|z*| > threshold) for the fault at the reference severity.

    ``sens`` is the residual per 1 % of the variation in units of the channel's healthy sigma;
    the evidence z* has the healthy common mode removed, so its scale is sigma * sqrt(psi)
    (fdi_expert/residuals.py). The probability is Phi(|shift| - threshold) with
    shift = |sens| * REFERENCE_SEVERITY_PERCENT / sqrt(psi), kept within STRENGTH_RANGE.
    """
    from math import erf, sqrt
    shift = abs(sens) * REFERENCE_SEVERITY_PERCENT / sqrt(max(psi, 1e-6))
    p = 0.5 * (1.0 + erf((shift - threshold_z) / sqrt(2.0)))
    lo, hi = STRENGTH_RANGE
    return round(min(max(p, lo), hi), 3)


def simulated_layer(model: EngineModel, channels: tuple[str, ...], *,
                    threshold_z: float) -> dict[str, Any]:
    from ..residuals import common_mode_of
    rows = signature_table(model)
    psi = dict(zip(channels, common_mode_of(model, channels).psi))
    faults: dict[str, dict] = {}
    for sig in rows:
        f = faults.setdefault(sig.spec.fault, {"id": sig.spec.fault,
                                               "name": FAULT_NAMES[sig.spec.fault],
                                               "prior": 0.01, "variants": []})
        sens = {ch: sig.sensitivity[ch] for ch in channels if sig.symptoms[ch] != "0"}
        f["variants"].append({
            "id": variant_id(sig),
            "detail": sig.spec.detail(),
            "symptoms": {ch: {"direction": "increase" if sig.symptoms[ch] == "+" else "decrease",
                              "strength": strength_from_sensitivity(
                                  s, psi=psi[ch], threshold_z=threshold_z)}
                         for ch, s in sens.items()},
            "provenance": {"source": "simulated", "model": model.file.name,
                           "model_sha256": model.file.sha256, "variation": sig.variation,
                           "sensitivity_per_percent": {ch: round(s, 4) for ch, s in sens.items()}},
        })
    for f in faults.values():
        k = len(f["variants"])
        for var in f["variants"]:
            var["weight"] = round(1.0 / k, 12)
    return {"faults": list(faults.values())}


def merge_expert(base: dict[str, Any], expert: dict[str, Any]) -> dict[str, Any]:
    """Merge an expert layer (plain data) over a built knowledge base (plain data), by id."""
    out = copy.deepcopy(base)
    for key in ("false_alarm", "membership"):
        if key in expert:
            out.setdefault(key, {}).update(copy.deepcopy(expert[key]))
    if "candidate_sensors" in expert:
        out["candidate_sensors"] = list(expert["candidate_sensors"])
    by_id = {f["id"]: f for f in out["faults"]}
    for ef in expert.get("faults", []) or []:
        ef = copy.deepcopy(ef)
        if ef["id"] not in by_id:
            out["faults"].append(ef)
            by_id[ef["id"]] = ef
            continue
        f = by_id[ef["id"]]
        vars_by_id = {v["id"]: v for v in f["variants"]}
        for k, val in ef.items():
            if k != "variants":
                f[k] = val
        for ev in ef.get("variants", []) or []:
            if ev["id"] in vars_by_id:
                v = vars_by_id[ev["id"]]
                v["symptoms"].update(ev.get("symptoms", {}))
                for k in ("detail", "weight"):
                    if k in ev:
                        v[k] = ev[k]
                if "provenance" in ev:
                    v["provenance"] = {**v.get("provenance", {}), "expert": ev["provenance"]}
            else:
                f["variants"].append(ev)
    return out


def build_kb(model: EngineModel, expert: dict[str, Any] | None, *, channels: tuple[str, ...],
             name: str = "injection") -> dict[str, Any]:
    """The knowledge base as plain data: simulated layer + expert layer."""
    base = {"schema_version": SCHEMA_VERSION, "kind": KIND, "name": name,
            "description": "Faults of the fuel injection system (paper, §IV) and their symptoms "
                           "on the standard sensors. Built by 'fdi-expert kb build'; edit "
                           "knowledge/expert.yaml, not this file.",
            "channels": list(channels),
            "false_alarm": {"default": DEFAULT_FALSE_ALARM},
            "membership": {"threshold_z": 2.5, "slope": 2.5},
            **simulated_layer(model, channels, threshold_z=float(
                (expert or {}).get("membership", {}).get("threshold_z", 2.5))),
            "provenance": {"model": model.file.name, "model_sha256": model.file.sha256,
                           "tool": "fdi-expert kb build"}}
    return merge_expert(base, expert or {})
