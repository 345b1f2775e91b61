"""Build a knowledge base from the signature table, then merge the hand-written expert layer.

The simulated layer is recomputed on every build; the expert layer (``knowledge/expert.yaml``)
is never touched by the build, so hand-written entries survive. Merging is by id: an expert
fault with a known id overrides the fields it gives (name, prior, check_first, ...), an expert
variant with a known id overrides the symptoms it lists, channel by channel; new ids are added.
"""

from __future__ import annotations

import copy
import math
from typing import Any

from ..core.yamlio import LineDict, LineList, dump_yaml, load_yaml
from ..errors import KnowledgeBaseError
from ..faults import CATALOGUE, Catalogue, FaultSpec
from ..model.engine import EngineModel
from ..signatures import SIGNIFICANCE, signature_table
from .base import KIND, SCHEMA_VERSION, KnowledgeBase, check_expert, kb_from_data

DEFAULT_FALSE_ALARM = 0.01
CLEARLY = 10.0
"""Opposite variants moving a channel the same way by at least this many times the
significance of a symptom (signatures.SIGNIFICANCE) make the model implausible."""


def variant_id(s: FaultSpec, *, catalogue: Catalogue = CATALOGUE) -> str:
    """The knowledge-base id of a fault variant: F1.cyl2.increase, F2.viscosity_up, F3."""
    return catalogue.variant_id(s)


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
                    threshold_z: float, catalogue: Catalogue = CATALOGUE) -> dict[str, Any]:
    from ..residuals import common_mode_of
    rows = signature_table(model, catalogue=catalogue)
    psi = dict(zip(channels, common_mode_of(model, channels).psi))
    faults: dict[str, dict] = {}
    for sig in rows:
        f = faults.setdefault(sig.spec.fault, {"id": sig.spec.fault,
                                               "name": catalogue[sig.spec.fault].name,
                                               "prior": 0.01, "variants": []})
        sens = {ch: sig.sensitivity[ch] for ch in channels if sig.symptoms[ch] != "0"}
        f["variants"].append({
            "id": catalogue.variant_id(sig.spec),
            "detail": sig.spec.detail(),
            "symptoms": {ch: {"direction": "increase" if sig.symptoms[ch] == "+" else "decrease",
                              "strength": strength_from_sensitivity(
                                  s, psi=psi[ch], threshold_z=threshold_z)}
                         for ch, s in sens.items()},
            "provenance": {"source": "simulated", "model": model.file.name,
                           "model_sha256": model.file.sha256, "variation": sig.variation,
                           "sensitivity_per_percent": {ch: round(s, 4) for ch, s in sens.items()}},
        })
    empty = [v["id"] for f in faults.values() for v in f["variants"] if not v["symptoms"]]
    sensitivities = [abs(x) for sig in rows for x in sig.sensitivity.values()]
    if empty or not all(math.isfinite(x) for x in sensitivities):
        what = (f"fault variant(s) {', '.join(empty)} move no channel" if empty else
                "a sensitivity is not a finite number")
        raise KnowledgeBaseError(f"{model.file.path or model.file.name}: {what} on this model's "
                                 "signature table (eq. 1-14 with its constants); the model is "
                                 "implausible, check its constants (or identify it again, "
                                 "from points at more than one load for a speed)")
    backwards = _same_both_ways(rows, channels, catalogue)
    if backwards:
        raise KnowledgeBaseError(f"{model.file.path or model.file.name}: {backwards} on this "
                                 "model's signature table (eq. 1-14 with its constants): a 1 % "
                                 "variation and its opposite must move a channel in opposite "
                                 "directions; the model is implausible, check its constants (or "
                                 "identify it again, from points at more than one load for a "
                                 "speed)")
    # more fuel in a cylinder heats its own exhaust, less cools it (Table I): a model whose
    # table says otherwise at every point it is read at is implausible, and its knowledge
    # base would read an injector fault as its neighbours' or the turbine's
    own = [catalogue.variant_id(sig.spec) for sig in rows
           if sig.spec.fault == "F1" and sig.spec.cylinder is not None
           and f"exhaust_temp_cyl{sig.spec.cylinder}" in channels
           and sig.symptoms[f"exhaust_temp_cyl{sig.spec.cylinder}"]
           != ("+" if sig.spec.direction == "increase" else "-")]
    if own:
        raise KnowledgeBaseError(f"{model.file.path or model.file.name}: fault variant(s) "
                                 f"{', '.join(own[:3])}"
                                 + (f" and {len(own) - 3} more" if len(own) > 3 else "")
                                 + " do not move their own cylinder's exhaust "
                                 "temperature their way on this model's signature table (eq. "
                                 "1-14 with its constants); the model is implausible, check "
                                 "its constants (or identify it again, from points at more "
                                 "than one load for a speed)")
    for f in faults.values():
        k = len(f["variants"])
        for var in f["variants"]:
            var["weight"] = round(1.0 / k, 12)
    return {"faults": list(faults.values())}


def _same_both_ways(rows: list, channels: tuple[str, ...], catalogue: Catalogue) -> str:
    """The first pair of opposite variants (more and less fuel in a cylinder, viscosity up and
    down) whose signatures move a channel clearly the same way (each by at least
    :data:`CLEARLY` times the significance of a symptom), as a phrase; empty when none does.
    A variant without an opposite (the heating value lower, F3-F6) is compared with none."""
    seen: dict[tuple, Any] = {}
    for sig in rows:
        base, _, way = (sig.spec.mode or "").rpartition("_")
        if sig.spec.direction is None and way not in ("up", "down"):
            continue
        key = (sig.spec.fault, sig.spec.cylinder, base if way in ("up", "down")
               else sig.spec.mode)
        other = seen.setdefault(key, sig)
        # a channel moved only at second order (a hair above the significance either way)
        # may keep its sign; one moved clearly both ways the same way is wrong
        same = [ch for ch in channels if other is not sig
                and sig.symptoms[ch] != "0" and sig.symptoms[ch] == other.symptoms[ch]
                and min(abs(sig.sensitivity[ch]), abs(other.sensitivity[ch]))
                >= CLEARLY * SIGNIFICANCE]
        if same:
            return (f"fault variants {catalogue.variant_id(other.spec)} and "
                    f"{catalogue.variant_id(sig.spec)} both move {', '.join(same)} the same "
                    "way")
    return ""


def _from_expert(merged: dict[str, Any], expert: Any) -> LineDict:
    """``merged`` as a LineDict that names the expert file and its lines: an entry the expert
    layer touched is reported where the editor wrote it."""
    out = LineDict(merged)
    out.source = getattr(expert, "source", "")
    out.line = getattr(expert, "line", 0)
    lines = getattr(expert, "lines", {})
    out.lines = {k: lines.get(k, out.line) for k in out}
    return out


def merge_expert(base: dict[str, Any], expert: dict[str, Any]) -> dict[str, Any]:
    """Merge an expert layer over a built knowledge base (plain data), by id.

    The expert layer's own mappings are kept (not copied), so that their file and line survive
    into the merged data for error messages.
    """
    out = copy.deepcopy(base)
    for key in ("false_alarm", "membership", "network"):
        if key in expert:
            merged = {**out.get(key, {}), **expert[key]}
            out[key] = _from_expert(merged, expert[key])
    for key in ("candidate_sensors", "checks"):
        if key in expert:
            out[key] = expert[key]
    faults = LineList(out["faults"])
    efaults = expert.get("faults") or []
    faults.source = getattr(efaults, "source", "")
    faults.line = getattr(efaults, "line", 0)
    faults.lines = [faults.line] * len(faults)
    by_id = {f["id"]: i for i, f in enumerate(faults)}
    for j, ef in enumerate(efaults):
        line = efaults.lines[j] if isinstance(efaults, LineList) else faults.line
        if ef["id"] not in by_id:
            faults.append(ef)
            faults.lines.append(line)
            by_id[ef["id"]] = len(faults) - 1
            continue
        i = by_id[ef["id"]]
        f = dict(faults[i])
        variants = LineList(f["variants"])
        variants.source, variants.line = faults.source, line
        variants.lines = [line] * len(variants)
        vars_by_id = {v["id"]: k for k, v in enumerate(variants)}
        for k, val in ef.items():
            if k != "variants":
                f[k] = val
        evs = ef.get("variants") or []
        for m, ev in enumerate(evs):
            vline = evs.lines[m] if isinstance(evs, LineList) else line
            if ev["id"] not in vars_by_id:
                variants.append(ev)
                variants.lines.append(vline)
                continue
            k = vars_by_id[ev["id"]]
            v = dict(variants[k])
            v["symptoms"] = _from_expert({**v["symptoms"], **ev.get("symptoms", {})},
                                         ev.get("symptoms", ev))
            for key in ("detail", "weight"):
                if key in ev:
                    v[key] = ev[key]
            if "provenance" in ev:
                v["provenance"] = {**v.get("provenance", {}), "expert": ev["provenance"]}
            variants[k] = _from_expert(v, ev)
            variants.lines[k] = vline
        f["variants"] = variants
        faults[i] = _from_expert(f, ef)
        faults.lines[i] = line
    out["faults"] = faults
    return out


def build_kb(model: EngineModel, expert: dict[str, Any] | None, *, channels: tuple[str, ...],
             name: str = "injection", catalogue: Catalogue = CATALOGUE) -> dict[str, Any]:
    """The knowledge base as plain data: simulated layer + expert layer."""
    base = {"schema_version": SCHEMA_VERSION, "kind": KIND, "name": name,
            "description": "Faults of the fuel injection system (paper, §IV) and their symptoms "
                           "on the standard sensors. Built by 'fdi-expert kb build'; edit "
                           "knowledge/expert.yaml, not this file.",
            "channels": list(channels),
            "false_alarm": {"default": DEFAULT_FALSE_ALARM},
            "membership": {"threshold_z": 2.5, "slope": 2.5},
            **simulated_layer(model, channels, threshold_z=float(
                (expert or {}).get("membership", {}).get("threshold_z", 2.5)),
                catalogue=catalogue),
            "provenance": {"model": model.file.name, "model_sha256": model.file.sha256,
                           "tool": "fdi-expert kb build"}}
    return merge_expert(base, expert or {})


HEADER = ("# Built by 'fdi-expert kb build' from the signature table of the model and the\n"
          "# expert layer {expert}. Do not edit: edit the expert layer, rebuild.\n")


def build_checked(model: EngineModel, expert_path: str, *, out: str,
                  channels: tuple[str, ...], catalogue: Catalogue = CATALOGUE
                  ) -> tuple[str, KnowledgeBase]:
    """The text of the knowledge base built from ``model`` and the expert layer at
    ``expert_path``, and the base itself, validated.

    The expert layer is checked on its own first, then the merged base: an error names the
    expert file and the line the editor typed, never the output (which is not written).
    """
    from pathlib import Path

    expert = load_yaml(expert_path, error=KnowledgeBaseError)
    known: dict[str, set[str]] = {}
    for spec in catalogue.variants():
        known.setdefault(spec.fault, set()).add(catalogue.variant_id(spec))
    check_expert(expert, path=str(expert_path), known_faults=known)
    layer = {k: v for k, v in expert.items() if k not in ("kind", "schema_version", "description")}
    data = build_kb(model, layer, channels=channels, catalogue=catalogue)
    kb = kb_from_data(data, path=out)
    text = HEADER.format(expert=Path(expert_path).name) + dump_yaml(data)
    return text, kb
