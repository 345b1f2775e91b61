"""The knowledge base: faults, their variants and symptom signatures, priors, provenance.

Two kinds of YAML document are read here, through the one validator
(:class:`fdi_expert.core.validate.Node`), with the same rules for every entry:

* a **knowledge base** (``kind: fdi-expert-knowledge-base``), what the diagnoser reads, built by
  ``kb build`` from the model's signature table and the expert layer;
* an **expert layer** (``kind: fdi-expert-knowledge-expert``), what knowledge editors write:
  changes to known faults and variants (any field, by id) and new ones. It is checked on its
  own first (:func:`check_expert`), so a mistake is reported at the line the editor typed.

Rules: unknown keys, channels not in the channel table, duplicate ids, probabilities outside
[0, 1], a variant with no symptom or without provenance, an expert provenance without author,
ISO date and reason, a ``detail`` that names an unknown channel or cylinder are errors naming
the file, the line and the key path (list items by their id: ``faults[F3].variants[F3]``).

Fault kinds: ``engine`` (F1-F6 and any an editor adds: ranked), ``sensor`` (a drifting
sensor: reported under ``sensor_problems``), ``condition`` (operating conditions that differ
from identification, such as warmer intake air: reported under ``conditions``). Sensor and
condition hypotheses compete in the same network but never count as an engine fault.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..channels import CHANNELS, ESTIMATED, MEASURED, N_CYL, describe_known
from ..core.files import sha256_file
from ..core.validate import Node
from ..core.yamlio import load_yaml, to_plain
from ..errors import KnowledgeBaseError
from ..faults import CATALOGUE
from .checks import Check, read_checks

SCHEMA_VERSION = 1
KIND = "fdi-expert-knowledge-base"
EXPERT_KIND = "fdi-expert-knowledge-expert"
DIRECTIONS = ("increase", "decrease")
FAULT_KINDS = ("engine", "sensor", "condition")


@dataclass(frozen=True, slots=True)
class Symptom:
    channel: str
    direction: str        # increase | decrease
    strength: float       # P(symptom shows | fault present)


@dataclass(frozen=True, slots=True)
class Variant:
    id: str
    fault: str
    detail: dict[str, Any]
    weight: float                       # share of the fault's prior
    symptoms: tuple[Symptom, ...]
    provenance: dict[str, Any]


@dataclass(frozen=True, slots=True)
class Limit:
    """When a fault must be fixed: its ``indicator`` (fdi_expert.indicators) reaching ``value``."""

    indicator: str
    value: float
    provenance: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class Fault:
    id: str
    name: str
    description: str
    prior: float
    check_first: str
    variants: tuple[Variant, ...]
    kind: str = "engine"               # engine | sensor | condition
    provenance: dict[str, Any] = field(default_factory=dict)
    limit: Limit | None = None


@dataclass(frozen=True, slots=True)
class CandidateSensor:
    """A sensor that is not installed, with the direction each fault would move it."""

    id: str
    description: str
    symptoms: dict[str, str]            # fault id -> increase | decrease (absent: no change)
    provenance: dict[str, Any]


DEFAULT_MISMATCH_PRIOR = 0.001   # network.mismatch_prior: see _network


@dataclass(frozen=True, slots=True)
class KnowledgeBase:
    name: str
    channels: tuple[str, ...]
    false_alarm: dict[str, float]
    membership: dict[str, float]       # threshold_z, slope
    faults: tuple[Fault, ...]
    candidate_sensors: tuple[CandidateSensor, ...] = ()
    checks: tuple[Check, ...] = ()
    path: str = ""
    sha256: str = ""
    warnings: tuple[str, ...] = field(default_factory=tuple)
    model: str = ""                    # the model it was built from (provenance), if it says
    model_sha256: str = ""
    max_faults: int = 1                # engine faults present at once in the network (1 or 2)
    mismatch_prior: float = DEFAULT_MISMATCH_PRIOR   # P(the readings fit no hypothesis)

    @property
    def variants(self) -> tuple[Variant, ...]:
        return tuple(v for f in self.faults for v in f.variants)

    def fault(self, fid: str) -> Fault:
        return next(f for f in self.faults if f.id == fid)

    def of_kind(self, kind: str) -> tuple[str, ...]:
        """Ids of the faults of one kind, in knowledge-base order."""
        return tuple(f.id for f in self.faults if f.kind == kind)

    def check(self, cid: str) -> Check:
        """The check ``cid`` (an :class:`~fdi_expert.errors.InputError` naming the known ones
        when the knowledge base has none of that id)."""
        for c in self.checks:
            if c.id == cid:
                return c
        from ..errors import InputError
        known = ", ".join(c.id for c in self.checks) or "none in this knowledge base"
        raise InputError(f"unknown check {cid!r}; known: {known}")


_TOP = {"schema_version", "kind", "name", "description", "channels", "false_alarm",
        "membership", "network", "faults", "candidate_sensors", "checks", "provenance"}
_EXPERT_TOP = {"schema_version", "kind", "description", "false_alarm", "membership", "network",
               "faults", "candidate_sensors", "checks"}
MAX_FAULTS = 2             # the most engine faults the network can hold at once
_FAULT = {"id", "name", "description", "prior", "check_first", "variants", "kind", "provenance",
          "limit"}
_LIMIT = {"indicator", "value", "provenance"}
_VARIANT = {"id", "detail", "weight", "symptoms", "provenance"}
_SYMPTOM = {"direction", "strength"}
_CANDIDATE = {"id", "description", "symptoms", "provenance"}


# -- entries ----------------------------------------------------------------------------------

def read_limit(f: Node, fid: str) -> Limit | None:
    """A fault's ``limit``: an indicator of :data:`fdi_expert.indicators.INDICATORS` that
    applies to the fault, a positive value, and who set it (provenance)."""
    from ..indicators import INDICATORS

    if not f.has("limit"):
        return None
    node = f.child("limit")
    node.mapping(_LIMIT, required=("indicator", "value", "provenance"))
    ind = node.choice("indicator", tuple(INDICATORS))
    allowed = INDICATORS[ind].faults
    if allowed is not None and fid not in allowed:
        raise node.fail(f"the indicator {ind} applies to {', '.join(allowed)}, not {fid}",
                        "indicator")
    # a severity is sized up to 60 % (fdi_expert.severity.GRID): a limit above is never reached
    hi = 0.6 if ind == "severity" else 1e6
    return Limit(ind, node.number("value", lo=1e-9, hi=hi), read_provenance(node))


def read_provenance(node: Node, *, required: bool = True) -> dict[str, Any]:
    """A provenance mapping: ``source`` says where the entry comes from; an expert entry names
    its author, an ISO date and a reason; a merged entry carries its expert part under
    ``expert``."""
    if not node.has("provenance"):
        if required:
            raise node.missing("provenance", "every entry says where it comes from (source: "
                               "expert with author, date and reason)")
        return {}
    p = node.child("provenance").mapping()
    if p.text("source") == "expert":
        _expert_provenance(p)
    elif p.has("date"):
        p.date("date")
    if p.has("expert"):
        _expert_provenance(p.child("expert").mapping())
    return to_plain(p.value)


def _expert_provenance(p: Node) -> None:
    p.text("author")
    p.date("date")
    p.text("reason")


def read_detail(node: Node, fault_id: str) -> dict[str, Any]:
    """A variant's ``detail``: known keys are checked (cylinder 1-6, direction, a known
    channel, and the text choices the fault catalogue gives the fault, such as F2's mode);
    others are kept as the editor wrote them."""
    if not node.has("detail") or node.get("detail") is None:
        return {}
    d = node.child("detail").mapping()
    if d.has("cylinder"):
        d.integer("cylinder", lo=1, hi=N_CYL)
    if d.has("direction"):
        d.choice("direction", DIRECTIONS)
    if d.has("channel"):
        ch = d.get("channel")
        if not isinstance(ch, str) or ch not in MEASURED:
            raise d.child("channel").fail(f"unknown channel {ch!r}; known: {describe_known()}")
    kind = CATALOGUE.get(fault_id)
    for key, allowed in (kind.choices.items() if kind is not None else ()):
        if key not in ("cylinder", "direction") and d.has(key):
            d.choice(key, tuple(allowed))
    return to_plain(d.value)


def read_symptoms(node: Node, channels: tuple[str, ...], *, required: bool = True
                  ) -> tuple[Symptom, ...]:
    """``channel: {direction, strength}`` for every symptom of a variant."""
    if not node.has("symptoms"):
        if required:
            raise node.missing("symptoms", "expected channel: {direction: increase|decrease, "
                               "strength: 0..1}")
        return ()
    sym = node.child("symptoms").mapping()
    if not sym.value and required:
        raise sym.fail("a variant needs at least one symptom; expected channel: "
                       "{direction: increase|decrease, strength: 0..1}")
    out = []
    for ch, s in sym.items():
        if ch not in CHANNELS or CHANNELS[ch].role != "estimated":
            raise sym.fail(f"unknown channel '{ch}'; known: {describe_known(ESTIMATED)}", ch)
        if ch not in channels:
            raise sym.fail(f"channel '{ch}' is not listed under 'channels'", ch)
        s.mapping(_SYMPTOM, required=_SYMPTOM)
        out.append(Symptom(ch, s.choice("direction", DIRECTIONS),
                           s.number("strength", lo=0.0, hi=1.0)))
    return tuple(out)


def _where(first: Node) -> str:
    """Where a duplicated item was first seen, for the error on the second one."""
    if first.line != "?":
        return f"first at line {first.line}"
    return f"first at {first.path}"


def _id(node: Node) -> str:
    """A fault's or variant's id; ``+`` is refused (it joins the faults of a pair: F1+F3)."""
    value = node.text("id")
    if "+" in value:
        raise node.child("id").fail(f"id '{value}' holds '+', which names two faults at once "
                                    "(F1+F3); expected an id without it")
    return value


def _variant_id(v: Node, seen: dict[str, Node]) -> str:
    """The id of a variant, refused when another variant has it; recorded in ``seen``."""
    vid = _id(v)
    if vid in seen:
        raise v.child("id").fail(f"duplicate variant id '{vid}' ({_where(seen[vid])})")
    seen[vid] = v
    return vid


def check_unique(items: list[Node], what: str) -> None:
    """Refuse two entries with one ``id`` (faults, checks, candidate sensors): the error names
    the second and where the first is."""
    seen: dict[str, Node] = {}
    for it in items:
        i = it.text("id")
        if i in seen:
            raise it.child("id").fail(f"duplicate {what} id '{i}' ({_where(seen[i])})")
        seen[i] = it


def read_candidates(root: Node, fault_ids: set[str]) -> tuple[CandidateSensor, ...]:
    items = root.list("candidate_sensors", default=[])
    check_unique(items, "candidate sensor")
    out = []
    for c in items:
        c.mapping(_CANDIDATE, required=("id",))
        cid = c.text("id")
        if cid in CHANNELS:
            raise c.child("id").fail(f"'{cid}' is already a channel of the engine")
        sym = c.child("symptoms", default={}).mapping(fault_ids)
        dirs = {fid: sym.choice(fid, DIRECTIONS) for fid in sym.value}
        out.append(CandidateSensor(cid, c.text("description", default=""), dirs,
                                   read_provenance(c)))
    return tuple(out)


# -- a whole knowledge base -------------------------------------------------------------------

def load_kb(path: str | Path) -> KnowledgeBase:
    """Load and validate a knowledge base file."""
    path = str(path)
    data = load_yaml(path, error=KnowledgeBaseError)
    return kb_from_data(data, path=path, sha256=sha256_file(path))


def kb_from_data(data: Any, *, path: str, sha256: str = "") -> KnowledgeBase:
    """Validate plain or loaded data as a knowledge base (errors name the file each entry came
    from: an entry merged from an expert layer names the expert file and its line)."""
    root = Node.root(data, source=path, error=KnowledgeBaseError)
    if isinstance(data, dict) and "kind" in data:      # another kind of file says so first
        root.kind(KIND, what="a knowledge base; an expert layer has kind " + EXPERT_KIND)
    root.mapping(_TOP, required=("schema_version", "kind", "channels", "faults"))
    root.kind(KIND, what="a knowledge base; an expert layer has kind " + EXPERT_KIND)
    root.version(SCHEMA_VERSION)
    chans_n = root.list("channels", min_items=1)
    chans = []
    for c in chans_n:
        ch = c.value
        if not isinstance(ch, str) or ch not in ESTIMATED:
            raise c.fail(f"unknown channel {ch!r}; known: {describe_known(ESTIMATED)}")
        if ch in chans:
            raise c.fail(f"channel '{ch}' is listed twice")
        chans.append(ch)
    channels = tuple(chans)
    false_alarm, membership = _false_alarm(root, channels), _membership(root)
    max_faults, mismatch_prior = _network(root)
    faults_n = root.list("faults", min_items=1)
    check_unique(faults_n, "fault")
    variant_ids: dict[str, Node] = {}
    faults = []
    nodes = []
    for f in faults_n:
        nodes.append(f)
        f.mapping(_FAULT, required=("id", "name", "prior", "variants"))
        fid = _id(f)
        kind = f.choice("kind", FAULT_KINDS, default="engine")
        vlist = f.list("variants", min_items=1)
        variants = []
        for v in vlist:
            v.mapping(_VARIANT, required=("id",))
            vid = _variant_id(v, variant_ids)
            weight = v.number("weight", lo=0.0, hi=1.0, default=1.0 / len(vlist))
            variants.append(Variant(vid, fid, read_detail(v, fid), weight,
                                    read_symptoms(v, channels), read_provenance(v)))
        total = sum(x.weight for x in variants)
        if abs(total - 1.0) > 1e-6:
            raise f.fail(f"variant weights of '{fid}' sum to {total:g}; expected 1", "variants")
        faults.append(Fault(fid, f.text("name"), f.text("description", default=""),
                            f.number("prior", lo=0.0, hi=1.0, positive=True),
                            f.text("check_first", default=""), tuple(variants), kind,
                            read_provenance(f, required=False), read_limit(f, fid)))
    total = sum(f.prior for f in faults)
    if total >= 1.0:           # named where the largest was written (an expert layer's line)
        k = max(range(len(faults)), key=lambda i: faults[i].prior)
        raise nodes[k].fail(f"the fault priors sum to {total:g} with this one ({faults[k].prior:g}, "
                            "the largest); expected a sum below 1: the no-fault hypothesis "
                            "needs the rest", "prior")
    cands = read_candidates(root, {f.id for f in faults})
    checks = read_checks(root, fault_ids={f.id: f.kind for f in faults},
                         variant_ids={v.id: f.id for f in faults for v in f.variants},
                         complete=True)
    built = root.child("provenance", default={}).mapping()
    return KnowledgeBase(name=root.text("name", default=Path(path).stem), channels=channels,
                         false_alarm=false_alarm, membership=membership, faults=tuple(faults),
                         candidate_sensors=cands, checks=checks, path=path, sha256=sha256,
                         model=str(built.get("model") or ""),
                         model_sha256=str(built.get("model_sha256") or ""),
                         max_faults=max_faults, mismatch_prior=mismatch_prior)


def _false_alarm(root: Node, channels: tuple[str, ...]) -> dict[str, float]:
    fa = root.child("false_alarm", default={}).mapping({"default", *channels})
    default = fa.number("default", lo=0.0, hi=0.49, default=0.01)
    return {ch: fa.number(ch, lo=0.0, hi=0.49, default=default) for ch in channels}


def _network(root: Node) -> tuple[int, float]:
    """The ``network`` section: (``max_faults``, ``mismatch_prior``).

    ``max_faults: N``: how many engine faults the network holds at once (1, the paper's
    single-fault assumption, by default; 2: every pair of engine fault variants is a state of
    its own, see :mod:`fdi_expert.reasoning.compiled`).

    ``mismatch_prior: p``: the prior probability that the readings come from something the
    knowledge base does not describe (a model that does not fit the engine there, two faults
    in a network of one, a fault it does not hold). Under that hypothesis the channels deviate
    whatever the faults, so it takes the posterior only where most channels deviate in
    directions no hypothesis gives together, and the faults' probabilities then fall back
    towards their priors instead of being pinned at 0 or 1. 0 turns it off."""
    net = root.child("network", default={}).mapping({"max_faults", "mismatch_prior"})
    return (net.integer("max_faults", lo=1, hi=MAX_FAULTS, default=1),
            net.number("mismatch_prior", lo=0.0, hi=0.5, default=DEFAULT_MISMATCH_PRIOR))


def _membership(root: Node) -> dict[str, float]:
    m = root.child("membership", default={}).mapping({"threshold_z", "slope"})
    return {"threshold_z": m.number("threshold_z", lo=0.1, hi=20.0, default=2.5),
            "slope": m.number("slope", lo=0.1, hi=50.0, default=2.5)}


# -- the expert layer -------------------------------------------------------------------------

def check_expert(data: Any, *, path: str, known_faults: dict[str, set[str]] | None = None
                 ) -> Node:
    """Validate an expert layer on its own; returns its root node.

    ``known_faults`` maps the fault ids of the simulated layer to their variant ids: an entry
    with a known id changes it (every field optional), a new fault must be complete (name,
    prior, variants), a new variant needs symptoms; every variant the layer writes needs its
    provenance (author, date, reason).
    """
    known = known_faults or {}
    root = Node.root(data, source=path, error=KnowledgeBaseError)
    root.mapping(_EXPERT_TOP, required=("schema_version", "kind"))
    root.kind(EXPERT_KIND, what="an expert layer; a built knowledge base has kind " + KIND)
    root.version(SCHEMA_VERSION)
    channels = ESTIMATED
    _false_alarm(root, channels)
    _membership(root)
    _network(root)
    faults_n = root.list("faults", default=[])
    check_unique(faults_n, "fault")
    variant_ids: dict[str, Node] = {}
    ids = set(known)
    kinds = {fid: "engine" for fid in known}
    variants_of = {vid: fid for fid, vids in known.items() for vid in vids}
    for f in faults_n:
        f.mapping(_FAULT, required=("id",))
        fid = _id(f)
        ids.add(fid)
        kinds[fid] = f.get("kind") if f.get("kind") in FAULT_KINDS else kinds.get(fid, "engine")
        new = fid not in known
        if new:
            f.mapping(_FAULT, required=("id", "name", "prior", "variants"))
        for k in ("name", "description", "check_first"):
            if f.has(k):
                f.text(k)
        if f.has("prior"):
            f.number("prior", lo=0.0, hi=1.0, positive=True)
        if f.has("kind"):
            f.choice("kind", FAULT_KINDS)
        read_provenance(f, required=False)
        read_limit(f, fid)
        for v in f.list("variants", default=[], min_items=1 if new else 0):
            v.mapping(_VARIANT, required=("id",))
            vid = _variant_id(v, variant_ids)
            variants_of[vid] = fid
            new_variant = vid not in known.get(fid, set())
            if v.has("weight"):
                v.number("weight", lo=0.0, hi=1.0)
            read_detail(v, fid)
            read_symptoms(v, channels, required=new_variant)
            read_provenance(v)
    read_candidates(root, ids)
    read_checks(root, fault_ids=kinds, variant_ids=variants_of, complete=False)
    return root
