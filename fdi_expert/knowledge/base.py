"""The knowledge base: faults, their variants and symptom signatures, priors, provenance.

Loaded from YAML with validation at the boundary: unknown keys, channels not in the channel
table, duplicate ids, probabilities outside [0, 1], a variant with no symptom are errors naming
the file, the line and the key path.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..channels import CHANNELS, ESTIMATED, describe_known
from ..errors import KnowledgeBaseError
from ..yamlio import line_of, load_yaml, require_number, sha256_file, to_plain

SCHEMA_VERSION = 1
KIND = "fdi-expert-knowledge-base"
DIRECTIONS = ("increase", "decrease")


@dataclass(frozen=True, slots=True)
class Symptom:
    channel: str
    direction: str        # increase | decrease
    strength: float       # P(symptom shows | fault present)


@dataclass(frozen=True, slots=True)
class Variant:
    id: str
    fault: str
    detail: dict
    weight: float                       # share of the fault's prior
    symptoms: tuple[Symptom, ...]
    provenance: dict


@dataclass(frozen=True, slots=True)
class Fault:
    id: str
    name: str
    description: str
    prior: float
    check_first: str
    variants: tuple[Variant, ...]
    kind: str = "engine"               # engine | sensor


@dataclass(frozen=True, slots=True)
class CandidateSensor:
    """A sensor that is not installed, with the direction each fault would move it."""

    id: str
    description: str
    symptoms: dict[str, str]            # fault id -> increase | decrease (absent: no change)
    provenance: dict


@dataclass(frozen=True, slots=True)
class KnowledgeBase:
    name: str
    channels: tuple[str, ...]
    false_alarm: dict[str, float]
    membership: dict[str, float]       # threshold_z, slope
    faults: tuple[Fault, ...]
    candidate_sensors: tuple[CandidateSensor, ...] = ()
    path: str = ""
    sha256: str = ""
    warnings: tuple[str, ...] = field(default_factory=tuple)

    @property
    def variants(self) -> tuple[Variant, ...]:
        return tuple(v for f in self.faults for v in f.variants)

    def fault(self, fid: str) -> Fault:
        return next(f for f in self.faults if f.id == fid)


_TOP = {"schema_version", "kind", "name", "description", "channels", "false_alarm",
        "membership", "faults", "candidate_sensors", "provenance"}
_FAULT = {"id", "name", "description", "prior", "check_first", "variants", "kind"}
_VARIANT = {"id", "detail", "weight", "symptoms", "provenance"}
_SYMPTOM = {"direction", "strength"}
_CANDIDATE = {"id", "description", "symptoms", "provenance"}


class _V:
    def __init__(self, path: str):
        self.path = path

    def err(self, container, key, keypath, what) -> KnowledgeBaseError:
        return KnowledgeBaseError(f"{self.path}:{line_of(container, key)}: {keypath}: {what}")

    def keys(self, d, allowed, keypath):
        if not isinstance(d, dict):
            raise self.err(d, None, keypath or "(top)", f"expected a mapping, got {type(d).__name__}")
        for k in d:
            if k not in allowed:
                raise self.err(d, k, f"{keypath}.{k}".lstrip("."),
                               f"unknown key; expected one of {', '.join(sorted(allowed))}")

    def prob(self, d, key, keypath):
        return require_number(d[key], where=f"{self.path}:{line_of(d, key)}: {keypath}",
                              error=KnowledgeBaseError, lo=0.0, hi=1.0)

    def text(self, d, key, keypath, required=True) -> str:
        if key not in d:
            if required:
                raise self.err(d, None, keypath, "missing")
            return ""
        v = d[key]
        if not isinstance(v, str):
            raise self.err(d, key, keypath, f"expected text, got {type(v).__name__}")
        return v

    def channel(self, d, key, keypath, channels):
        if key not in CHANNELS or CHANNELS[key].role != "estimated":
            raise self.err(d, key, keypath, f"unknown channel '{key}'; known: "
                           f"{describe_known(ESTIMATED)}")
        if key not in channels:
            raise self.err(d, key, keypath, f"channel '{key}' is not listed under 'channels'")


def load_kb(path: str | Path) -> KnowledgeBase:
    """Load and validate a knowledge base file."""
    path = str(path)
    data = load_yaml(path, error=KnowledgeBaseError)
    return kb_from_data(data, path=path, sha256=sha256_file(path))


def kb_from_data(data: Any, *, path: str, sha256: str = "") -> KnowledgeBase:
    v = _V(path)
    v.keys(data, _TOP, "")
    if data.get("kind") != KIND:
        raise v.err(data, "kind", "kind", f"expected '{KIND}'")
    ver = require_number(data.get("schema_version"), where=f"{path}:{line_of(data, 'schema_version')}: "
                         "schema_version", error=KnowledgeBaseError)
    if ver != SCHEMA_VERSION:
        raise v.err(data, "schema_version", "schema_version",
                    f"version {ver:g} not supported; expected {SCHEMA_VERSION}")
    chans = data.get("channels")
    if not isinstance(chans, list) or not chans:
        raise v.err(data, "channels", "channels", "expected a non-empty list of channel ids")
    for i, ch in enumerate(chans):
        if not isinstance(ch, str) or ch not in ESTIMATED:
            raise v.err(chans, i, f"channels[{i}]", f"unknown channel {ch!r}; known: "
                        f"{describe_known(ESTIMATED)}")
    if len(set(chans)) != len(chans):
        raise v.err(data, "channels", "channels", "a channel is listed twice")
    fa_d = data.get("false_alarm", {})
    v.keys(fa_d, {"default", *chans}, "false_alarm")
    default_fa = v.prob(fa_d, "default", "false_alarm.default") if "default" in fa_d else 0.01
    fa = {ch: (v.prob(fa_d, ch, f"false_alarm.{ch}") if ch in fa_d else default_fa) for ch in chans}
    for ch, p in fa.items():
        if p >= 0.5:
            raise v.err(fa_d, ch, f"false_alarm.{ch}", f"{p:g} is not a false-alarm rate (< 0.5)")
    mem = data.get("membership", {})
    v.keys(mem, {"threshold_z", "slope"}, "membership")
    membership = {
        "threshold_z": require_number(mem.get("threshold_z", 2.5), where=f"{path}:{line_of(mem, 'threshold_z')}: membership.threshold_z", error=KnowledgeBaseError, lo=0.1, hi=20),
        "slope": require_number(mem.get("slope", 2.5), where=f"{path}:{line_of(mem, 'slope')}: membership.slope", error=KnowledgeBaseError, lo=0.1, hi=50),
    }
    faults_d = data.get("faults")
    if not isinstance(faults_d, list) or not faults_d:
        raise v.err(data, "faults", "faults", "expected a non-empty list of faults")
    faults, seen_f, seen_v = [], {}, {}
    for i, f in enumerate(faults_d):
        kp = f"faults[{i}]"
        v.keys(f, _FAULT, kp)
        fid = v.text(f, "id", f"{kp}.id")
        if fid in seen_f:
            raise v.err(f, "id", f"{kp}.id", f"duplicate fault id '{fid}' (also faults[{seen_f[fid]}])")
        seen_f[fid] = i
        if "prior" not in f:
            raise v.err(f, None, f"{kp}.prior", "missing")
        prior = v.prob(f, "prior", f"{kp}.prior")
        kind = v.text(f, "kind", f"{kp}.kind", required=False) or "engine"
        if kind not in ("engine", "sensor"):
            raise v.err(f, "kind", f"{kp}.kind", "expected 'engine' or 'sensor'")
        vlist = f.get("variants")
        if not isinstance(vlist, list) or not vlist:
            raise v.err(f, "variants" if "variants" in f else None, f"{kp}.variants",
                        f"fault '{fid}' has no variant; expected a list of variants with symptoms")
        variants = []
        for j, var in enumerate(vlist):
            vk = f"{kp}.variants[{j}]"
            v.keys(var, _VARIANT, vk)
            vid = v.text(var, "id", f"{vk}.id")
            if vid in seen_v:
                raise v.err(var, "id", f"{vk}.id", f"duplicate variant id '{vid}'")
            seen_v[vid] = vk
            detail = var.get("detail", {}) or {}
            if not isinstance(detail, dict):
                raise v.err(var, "detail", f"{vk}.detail", "expected a mapping")
            weight = v.prob(var, "weight", f"{vk}.weight") if "weight" in var else 1.0 / len(vlist)
            sym_d = var.get("symptoms")
            if not isinstance(sym_d, dict) or not sym_d:
                raise v.err(var, "symptoms" if "symptoms" in var else None, f"{vk}.symptoms",
                            f"variant '{vid}' has no symptom; expected channel: "
                            "{direction: increase|decrease, strength: 0..1}")
            syms = []
            for ch, s in sym_d.items():
                sk = f"{vk}.symptoms.{ch}"
                v.channel(sym_d, ch, sk, chans)
                v.keys(s, _SYMPTOM, sk)
                d = s.get("direction")
                if d not in DIRECTIONS:
                    raise v.err(s, "direction", f"{sk}.direction",
                                f"expected increase or decrease, got {d!r}")
                if "strength" not in s:
                    raise v.err(s, None, f"{sk}.strength", "missing")
                syms.append(Symptom(ch, d, v.prob(s, "strength", f"{sk}.strength")))
            prov = var.get("provenance", {}) or {}
            if not isinstance(prov, dict):
                raise v.err(var, "provenance", f"{vk}.provenance", "expected a mapping")
            variants.append(Variant(vid, fid, to_plain(detail), weight, tuple(syms), to_plain(prov)))
        total = sum(x.weight for x in variants)
        if abs(total - 1.0) > 1e-6:
            raise v.err(f, "variants", f"{kp}.variants", f"variant weights sum to {total:g}; "
                        "expected 1")
        faults.append(Fault(fid, v.text(f, "name", f"{kp}.name"),
                            v.text(f, "description", f"{kp}.description", required=False),
                            prior, v.text(f, "check_first", f"{kp}.check_first", required=False),
                            tuple(variants), kind))
    if sum(f.prior for f in faults) >= 1.0:
        raise v.err(data, "faults", "faults", "fault priors sum to 1 or more; the no-fault "
                    "hypothesis needs the rest")
    cands = _candidates(v, data, {f.id for f in faults})
    return KnowledgeBase(name=str(data.get("name", Path(path).stem)), channels=tuple(chans),
                         false_alarm=fa, membership=membership, faults=tuple(faults),
                         candidate_sensors=cands, path=path, sha256=sha256)



def _candidates(v: _V, data: dict, fault_ids: set[str]) -> tuple[CandidateSensor, ...]:
    cand = data.get("candidate_sensors", []) or []
    if not isinstance(cand, list):
        raise v.err(data, "candidate_sensors", "candidate_sensors", "expected a list")
    out, seen = [], set()
    for i, c in enumerate(cand):
        kp = f"candidate_sensors[{i}]"
        v.keys(c, _CANDIDATE, kp)
        cid = v.text(c, "id", f"{kp}.id")
        if cid in seen or cid in CHANNELS:
            raise v.err(c, "id", f"{kp}.id", f"'{cid}' is already a channel or a candidate")
        seen.add(cid)
        sym = c.get("symptoms", {}) or {}
        v.keys(sym, fault_ids, f"{kp}.symptoms")
        for fid, d in sym.items():
            if d not in DIRECTIONS:
                raise v.err(sym, fid, f"{kp}.symptoms.{fid}",
                            f"expected increase or decrease, got {d!r}")
        out.append(CandidateSensor(cid, v.text(c, "description", f"{kp}.description",
                                                required=False),
                                   {str(k): str(d) for k, d in sym.items()},
                                   to_plain(c.get("provenance", {}) or {})))
    return tuple(out)
