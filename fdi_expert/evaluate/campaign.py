"""Campaign files (YAML): what ``fdi-expert evaluate`` runs.

A campaign::

    schema_version: 1
    kind: fdi-expert-campaign
    name: default             # default: the file name
    description: ...          # free text, not used
    seeds: [3, 11, 19, 27, 35] # every configuration runs once per seed; the report gives
                              #   each figure as mean and range over them (seed: N is one
                              #   seed; not both; default seed 0)
    truth: unseen             # the engine that makes the data: reference | unseen | MODEL.yaml
                              #   (relative to this file, or shipped:...) | physics-a |
                              #   physics-b (engines of other physics, docs/engines.md), or a
                              #   list of them; default reference
    identify: true            # identify a model on the truth's healthy data first, as on board
    kb_from_model: false      # build the knowledge base from the identified model and the
                              #   shipped expert layer (kb build --model), as on board
    max_faults: 2             # engine faults the network holds at once (default: the
                              #   knowledge base's network.max_faults)
    mismatch_prior: 0         # the prior that no hypothesis describes the readings (default:
                              #   the knowledge base's network.mismatch_prior; 0: off)
    charge_air: [true, false] # identify and diagnose with / without the charge-air channels
    fluctuation: true         # the exhaust temperatures of the engines of other physics wander
                              #   (coloured, part shared by all eight; default true)
    identification:           # the healthy data the model is identified on
      shape: holds            # holds | logbook | historian, or a list (one configuration each)
      rows: 600               # rows of the data (holds: 1 Hz rows at points around the
                              #   propeller law; logbook: one settled row per point;
                              #   historian: means of 1 Hz holds)
      hold_s: 60              # holds: length of a hold
      intake_spread_K: 0      # intake-air variation while the healthy data were logged
      logbook_every_s: 600    # logbook: time between rows
      historian_mean_s: 60    # historian: the averaging period of a row
      historian_hold_s: 900   # historian: length of a hold of the 1 Hz data averaged
    snapshots:
      healthy: 3000           # healthy snapshots
      per_variant: 20         # snapshots per fault variant and severity
      severities: [0.03, 0.05, 0.10]
      speed: [900, 1800]      # rpm, uniform
      load_band: [0.9, 1.1]   # rack = propeller-law rack x uniform factor
      intake_offset_K: [0]    # intake air offsets from identification (each a healthy set)
      sensor_drift_K: [20, 40]  # thermocouple drifts (sensor faults), each thermocouple and sign
      per_sensor: 10
      power_drop: 0.05        # a symptom no fault explains: power alone low by this fraction
      faulty_offsets: true    # faulty snapshots at every intake_offset_K too (not only 0 K)
      pairs:                  # two faults present together (and the calibration of the
        per_pair: 50          #   per-fault probabilities over healthy, single- and two-fault
        severity: [0.08, 0.30]  # snapshots); each fault's severity uniform in this range
        faults: [F3+F1, F3+F6, F3+F2, F1+F2]
    series:                   # optional: monitor runs (persistence)
      runs_per_fault: 2
      duration_s: 900
      onset_s: 300
      severities: [0.03]
      profiles: [hold, manoeuvre]   # hold: one operating point; manoeuvre: a slow speed change
      intake_offset_K: [0, 4]  # the intake air moved from identification (each a set of runs)
    long_runs:                # optional: long healthy monitor runs (false episodes per hour)
      holds: {points: 18, hold_s: 900}
      voyage: {duration_s: 28800, intake_drift_K: 4}
      bench: true             # the paper's bench test replayed on the truth engine (also with
                              #   a 5 s gap and a 60 s stop during the rough clog)
    units:                    # optional: healthy snapshots logged in the wrong units
      snapshots: 30           #   per mistake
      mistakes: [kelvin, fahrenheit, offset, kPa]   # (psi too)
    prognosis:                # optional: slowly growing faults over weeks of service, then
      days: 16                #   monitor and prognose on the history up to each of at_days
      at_days: [8, 12, 16]    #   (days of hours_per_day running, 10 s rows, none while
      hours_per_day: 18       #   stopped, holds of 1-3 h joined by slow ramps)
      grows_to: {F3: 0.30, F4: 0.20}   # each fault, alone in its history, grows steadily to
      over_days: 24           #   this severity in over_days days of running
      healthy_days: 12        # a healthy history: is anything predicted due within horizon_h?
      horizon_h: 2000
    troubleshooting:          # optional: simulated troubleshooting sessions on the snapshots
      cases: 300              #   flagged faulty snapshots (engine faults and drifts), evenly
      sessions: 1             #   sessions per case (outcomes drawn from the likelihoods)
      stop_at: 0.95           #   the true fault is confirmed at this probability
      outcomes: physics       #   physics: a check the truth's state decides is drawn from it;
                              #   likelihoods: every outcome from the knowledge base's

The values shown are examples; every key of a section is optional and has a default (see the
loader below and docs/evaluation.md); unknown keys are errors. ``charge_air`` and
``kb_from_model`` need ``identify: true``; a campaign needs at least one of ``snapshots``,
``series``, ``long_runs``, ``units``, ``prognosis``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from ..core.validate import Node, default_of, fields_of
from ..core.yamlio import load_yaml
from ..errors import ScenarioError
from ..knowledge.base import MAX_FAULTS

KIND = "fdi-expert-campaign"
SCHEMA_VERSION = 1
TRUTHS = ("reference", "unseen", "physics-a", "physics-b", "unseen-physics")
SHAPES = ("holds", "logbook", "historian")
"""The shapes of healthy identification data (docs/evaluation.md §5): 1 Hz holds, a logbook
of settled single rows at new points, historian means of 1 Hz holds."""
PROFILES = ("hold", "manoeuvre")
MISTAKES = ("kelvin", "fahrenheit", "offset", "kPa", "psi")
"""Units mistakes the units snapshots can carry (the names of ``Diagnosis.units[].mistake``)."""
OUTCOMES = ("physics", "likelihoods")

CALIBRATION_CAMPAIGN = "campaigns/calibration.yaml"
CALIBRATION_SEEDS: tuple[int, ...] = (1,)
"""The campaign and seeds ``knowledge/expert.yaml``'s membership threshold and false-alarm
leak were calibrated on (``campaigns/default.yaml`` at its seed then, 1; kept as
``campaigns/calibration.yaml``). A campaign run at these seeds scores the data the thresholds
were fitted to: ``fdi-expert evaluate`` prints a note."""


@dataclass(frozen=True, slots=True)
class IdentificationPlan:
    rows: int = 600
    hold_s: float = 60.0
    intake_spread_K: float = 0.0
    shape: str = "holds"
    logbook_every_s: float = 600.0
    historian_mean_s: float = 60.0
    historian_hold_s: float = 900.0


PAIRS_DEFAULT: tuple[tuple[str, str], ...] = (("F3", "F1"), ("F3", "F6"), ("F3", "F2"),
                                              ("F1", "F2"))
"""The pairs of faults the two-fault snapshots carry by default: a slowly clogging filter
with each other kind of fault that comes while it is there, and an injector with bad fuel."""


@dataclass(frozen=True, slots=True)
class PairsPlan:
    per_pair: int = 50                                 # snapshots per pair of faults
    severity: tuple[float, float] = (0.08, 0.30)       # each fault's severity, uniform
    faults: tuple[tuple[str, str], ...] = PAIRS_DEFAULT


@dataclass(frozen=True, slots=True)
class SnapshotPlan:
    healthy: int = 3000
    per_variant: int = 20
    severities: tuple[float, ...] = (0.03, 0.05, 0.10)
    speed: tuple[float, float] = (900.0, 1800.0)
    load_band: tuple[float, float] = (0.9, 1.1)
    intake_offset_K: tuple[float, ...] = (0.0,)
    sensor_drift_K: tuple[float, ...] = (20.0, 40.0)   # thermocouple drifts (sensor faults)
    per_sensor: int = 10                              # snapshots per thermocouple, sign, drift
    power_drop: float = 0.0                           # 0: no unexplained-symptom cases
    faulty_offsets: bool = False                      # faulty snapshots at every offset too
    pairs: PairsPlan | None = None                    # two-fault snapshots (and calibration)


@dataclass(frozen=True, slots=True)
class SeriesPlan:
    runs_per_fault: int = 2
    duration_s: float = 900.0
    onset_s: float = 300.0
    severities: tuple[float, ...] = (0.03,)
    profiles: tuple[str, ...] = ("hold",)
    intake_offset_K: tuple[float, ...] = (0.0,)


@dataclass(frozen=True, slots=True)
class HoldsPlan:
    points: int = 18
    hold_s: float = 900.0


@dataclass(frozen=True, slots=True)
class VoyagePlan:
    duration_s: float = 28800.0
    intake_drift_K: float = 4.0


@dataclass(frozen=True, slots=True)
class LongRunsPlan:
    holds: HoldsPlan | None = None
    voyage: VoyagePlan | None = None
    bench: bool = False


@dataclass(frozen=True, slots=True)
class PrognosisPlan:
    days: int = 16
    at_days: tuple[float, ...] = (8.0, 12.0, 16.0)
    hours_per_day: float = 18.0
    grows_to: tuple[tuple[str, float], ...] = (("F3", 0.30), ("F4", 0.20))
    over_days: float = 24.0
    healthy_days: int = 12
    horizon_h: float = 2000.0
    dt_s: float = 10.0


PROGNOSIS_FAULTS = ("F3", "F4", "F5", "F6")
"""The faults a prognosis history can grow: the ones without variants (one parameter each)."""


@dataclass(frozen=True, slots=True)
class TroubleshootingPlan:
    cases: int = 300
    sessions: int = 1
    stop_at: float = 0.95
    outcomes: str = "physics"


@dataclass(frozen=True, slots=True)
class UnitsPlan:
    snapshots: int = 30
    mistakes: tuple[str, ...] = ("kelvin", "fahrenheit", "offset", "kPa")


@dataclass(frozen=True, slots=True)
class Campaign:
    name: str
    seeds: tuple[int, ...]
    truths: tuple[str, ...]
    identify: bool
    snapshots: SnapshotPlan | None
    series: SeriesPlan | None
    identification: IdentificationPlan = IdentificationPlan()
    charge_air: tuple[bool, ...] = (False,)
    long_runs: LongRunsPlan | None = None
    kb_from_model: bool = False
    troubleshooting: TroubleshootingPlan | None = None
    path: str = ""
    shapes: tuple[str, ...] = ("holds",)
    fluctuation: bool = True
    units: UnitsPlan | None = None
    prognosis: PrognosisPlan | None = None
    max_faults: int | None = None       # overrides the knowledge base's network.max_faults
    mismatch_prior: float | None = None  # ... and its network.mismatch_prior

    @property
    def seed(self) -> int:
        """The first seed (the only one of a one-seed campaign)."""
        return self.seeds[0]

    def calibration_overlap(self) -> tuple[int, ...]:
        """The seeds of this campaign that :data:`CALIBRATION_SEEDS` also holds."""
        return tuple(s for s in self.seeds if s in CALIBRATION_SEEDS)

    def with_seed(self, seed: int) -> Campaign:
        """The same campaign at one seed."""
        return replace(self, seeds=(seed,))


def _numbers(node: Node, cls: type, key: str, *, lo: float | None = None,
             hi: float | None = None) -> tuple[float, ...]:
    n = 2 if key in ("speed", "load_band") else None
    return node.numbers(key, n=n, default=default_of(cls, key), lo=lo, hi=hi)


def _snapshots(node: Node) -> SnapshotPlan:
    node.mapping(fields_of(SnapshotPlan))
    d = SnapshotPlan
    return SnapshotPlan(
        healthy=node.integer("healthy", lo=0, hi=10_000_000, default=default_of(d, "healthy")),
        per_variant=node.integer("per_variant", lo=0, hi=1_000_000,
                                 default=default_of(d, "per_variant")),
        severities=_numbers(node, d, "severities", lo=0.0, hi=0.9),
        speed=_numbers(node, d, "speed", lo=300, hi=2500),      # type: ignore[arg-type]
        load_band=_numbers(node, d, "load_band", lo=0.3, hi=1.5),   # type: ignore[arg-type]
        intake_offset_K=_numbers(node, d, "intake_offset_K", lo=-30.0, hi=30.0),
        sensor_drift_K=_numbers(node, d, "sensor_drift_K", lo=0.0, hi=500.0),
        per_sensor=node.integer("per_sensor", lo=0, hi=1_000_000,
                                default=default_of(d, "per_sensor")),
        power_drop=node.number("power_drop", lo=0.0, hi=0.5, default=default_of(d, "power_drop")),
        faulty_offsets=node.flag("faulty_offsets", default=False),
        pairs=_pairs(node.child("pairs")) if node.has("pairs") else None)


def _pairs(node: Node) -> PairsPlan:
    from ..signatures import parse_pairs

    node.mapping(fields_of(PairsPlan))
    d = PairsPlan
    lo, hi = node.numbers("severity", n=2, default=default_of(d, "severity"), lo=0.0, hi=0.9)
    if not 0.0 < lo <= hi:
        raise node.fail("expected [low, high] with 0 < low <= high (a fault of size 0 is not "
                        "present)", "severity")
    faults = default_of(d, "faults")
    if node.has("faults"):
        child = node.child("faults")
        items = child.list(min_items=1)
        try:
            faults = tuple(dict.fromkeys(p for it in items for p in parse_pairs(it.text())))
        except ValueError as e:
            raise child.fail(str(e)) from None
    return PairsPlan(per_pair=node.integer("per_pair", lo=1, hi=1_000_000,
                                           default=default_of(d, "per_pair")),
                     severity=(lo, hi), faults=faults)


def _series(node: Node) -> SeriesPlan:
    node.mapping(fields_of(SeriesPlan))
    d = SeriesPlan
    plan = SeriesPlan(
        runs_per_fault=node.integer("runs_per_fault", lo=0, hi=1000,
                                    default=default_of(d, "runs_per_fault")),
        duration_s=node.number("duration_s", lo=60, hi=1e6, default=default_of(d, "duration_s")),
        onset_s=node.number("onset_s", lo=0, hi=1e6, default=default_of(d, "onset_s")),
        severities=_numbers(node, d, "severities", lo=0.0, hi=0.9),
        profiles=_names(node, "profiles", PROFILES, default=default_of(d, "profiles")),
        intake_offset_K=_numbers(node, d, "intake_offset_K", lo=-30.0, hi=30.0))
    if plan.onset_s >= plan.duration_s:
        raise node.fail("must be below duration_s", "onset_s")
    return plan


def _long_runs(node: Node) -> LongRunsPlan:
    node.mapping(fields_of(LongRunsPlan))
    holds = voyage = None
    if node.has("holds"):
        h = node.child("holds").mapping(fields_of(HoldsPlan))
        holds = HoldsPlan(h.integer("points", lo=1, hi=1000, default=18),
                          h.number("hold_s", lo=60, hi=1e5, default=900.0))
    if node.has("voyage"):
        v = node.child("voyage").mapping(fields_of(VoyagePlan))
        voyage = VoyagePlan(v.number("duration_s", lo=600, hi=1e6, default=28800.0),
                            v.number("intake_drift_K", lo=0.0, hi=30.0, default=4.0))
    return LongRunsPlan(holds, voyage, node.flag("bench", default=False))


def _prognosis(node: Node) -> PrognosisPlan:
    node.mapping(fields_of(PrognosisPlan) - {"dt_s"})
    d = PrognosisPlan()
    days = node.integer("days", lo=1, hi=400, default=d.days)
    at = node.numbers("at_days", lo=0.5, hi=400.0) if node.has("at_days") \
        else tuple(x for x in d.at_days if x <= days) or (float(days),)
    if max(at) > days:
        raise node.fail(f"every day must be at most days ({days})", "at_days")
    grows = d.grows_to
    if node.has("grows_to"):
        child = node.child("grows_to").mapping(PROGNOSIS_FAULTS)
        grows = tuple((k, v.number(lo=0.0, hi=0.6)) for k, v in child.items())
        for (_name, v), (_key, node_v) in zip(grows, child.items()):
            if v <= 0.0:
                raise node_v.fail("expected a severity above 0 (a fault that does not grow "
                                  "has no time to its limit)")
        if not grows:
            raise child.fail(f"expected at least one of {', '.join(PROGNOSIS_FAULTS)} with "
                             "the severity it grows to")
    return PrognosisPlan(
        days=days, at_days=tuple(sorted(at)),
        hours_per_day=node.number("hours_per_day", lo=1.0, hi=24.0, default=d.hours_per_day),
        grows_to=grows, over_days=node.number("over_days", lo=1.0, hi=1000.0,
                                              default=d.over_days),
        healthy_days=node.integer("healthy_days", lo=0, hi=400, default=d.healthy_days),
        horizon_h=node.number("horizon_h", lo=1.0, hi=1e6, default=d.horizon_h))


def _troubleshooting(root: Node) -> TroubleshootingPlan | None:
    if not root.has("troubleshooting"):
        return None
    if not root.has("snapshots"):
        raise root.fail("troubleshooting runs on the snapshots; add a snapshots section",
                        "troubleshooting")
    t = root.child("troubleshooting").mapping(fields_of(TroubleshootingPlan))
    return TroubleshootingPlan(t.integer("cases", lo=1, hi=1_000_000, default=300),
                               t.integer("sessions", lo=1, hi=1000, default=1),
                               t.number("stop_at", lo=0.5, hi=0.999, default=0.95),
                               t.choice("outcomes", OUTCOMES, default="physics"))


def _names(node: Node, key: str, options: tuple[str, ...], *, default: tuple[str, ...]
           ) -> tuple[str, ...]:
    """One name of ``options`` or a list of them (no repeats)."""
    if not node.has(key):
        return default
    child = node.child(key)
    items = child.list(min_items=1) if isinstance(child.value, list) else [child]
    names = tuple(it.choice(None, options) for it in items)
    if len(set(names)) != len(names):
        raise child.fail("a name is repeated")
    return names


def _seeds(root: Node) -> tuple[int, ...]:
    if root.has("seed") and root.has("seeds"):
        raise root.fail("give seed (one) or seeds (a list), not both", "seeds")
    if not root.has("seeds"):
        return (root.integer("seed", lo=0, hi=2**32 - 1, default=0),)
    seeds = tuple(it.integer(lo=0, hi=2**32 - 1) for it in root.list("seeds", min_items=1))
    if len(set(seeds)) != len(seeds):
        raise root.fail("a seed is repeated", "seeds")
    return seeds


def _identification(root: Node) -> tuple[IdentificationPlan, tuple[str, ...]]:
    if not root.has("identification"):
        return IdentificationPlan(), ("holds",)
    i = root.child("identification").mapping(fields_of(IdentificationPlan))
    shapes = _names(i, "shape", SHAPES, default=("holds",))
    plan = IdentificationPlan(
        i.integer("rows", lo=50, hi=10_000_000, default=600),
        i.number("hold_s", lo=10, hi=1e5, default=60.0),
        i.number("intake_spread_K", lo=0.0, hi=30.0, default=0.0), shapes[0],
        i.number("logbook_every_s", lo=1.0, hi=1e6, default=600.0),
        i.number("historian_mean_s", lo=2.0, hi=3600.0, default=60.0),
        i.number("historian_hold_s", lo=10.0, hi=1e5, default=900.0))
    if plan.historian_hold_s < plan.historian_mean_s:
        raise i.fail("must be at least historian_mean_s", "historian_hold_s")
    return plan, shapes


def _units(root: Node) -> UnitsPlan | None:
    if not root.has("units"):
        return None
    u = root.child("units").mapping(fields_of(UnitsPlan))
    return UnitsPlan(u.integer("snapshots", lo=1, hi=1_000_000, default=30),
                     _names(u, "mistakes", MISTAKES, default=default_of(UnitsPlan, "mistakes")))


def load_campaign(path: str | Path) -> Campaign:
    """Read and validate a campaign file."""
    path = str(path)
    root = Node.root(load_yaml(path, error=ScenarioError), source=path, error=ScenarioError)
    root.mapping({"schema_version", "kind", "name", "description", "seed", "seeds", "truth",
                  "identify", "kb_from_model", "charge_air", "fluctuation", "identification",
                  "snapshots", "series", "long_runs", "troubleshooting", "units",
                  "prognosis", "max_faults", "mismatch_prior"},
                 required=("kind",))
    root.kind(KIND, what="a campaign")
    if root.has("schema_version"):
        root.version(SCHEMA_VERSION)
    if root.has("truth") and isinstance(root.get("truth"), list):
        truths = tuple(n.text() for n in root.list("truth", min_items=1))
        nodes = root.list("truth")
    else:
        truths = (root.text("truth", default="reference"),)
        nodes = [root.child("truth", default="reference")]
    from ..resources import resolve
    resolved = []
    for name, node in zip(truths, nodes):
        if name not in TRUTHS and not name.endswith((".yaml", ".yml")):
            raise node.fail(f"expected one of {', '.join(TRUTHS)} or a model file path "
                            f"(.yaml), got {name!r}")
        if name not in TRUTHS:          # a model file: shipped:, absolute, or beside the campaign
            p = resolve(name)
            assert p is not None
            if not name.startswith("shipped:") and not Path(p).is_absolute():
                p = str(Path(path).parent / p)
            if not Path(p).is_file():
                raise node.fail(f"model file {name!r} not found (looked for {p})")
            name = p
        resolved.append(name)
    truths = tuple(resolved)
    ca: tuple[bool, ...] = (False,)
    if root.has("charge_air"):
        node = root.child("charge_air")
        if isinstance(node.value, bool):
            ca = (node.value,)
        else:
            items = node.list(min_items=1)
            ca = tuple(it.value for it in items)
            if any(not isinstance(v, bool) for v in ca):
                raise node.fail("expected true, false or a list of them")
    ident, shapes = _identification(root)
    camp = Campaign(
        name=root.text("name", default=Path(path).stem), seeds=_seeds(root),
        truths=truths, identify=root.flag("identify", default=False),
        kb_from_model=root.flag("kb_from_model", default=False),
        snapshots=_snapshots(root.child("snapshots")) if root.has("snapshots") else None,
        series=_series(root.child("series")) if root.has("series") else None,
        identification=ident, charge_air=ca,
        long_runs=_long_runs(root.child("long_runs")) if root.has("long_runs") else None,
        troubleshooting=_troubleshooting(root), path=path, shapes=shapes,
        fluctuation=root.flag("fluctuation", default=True), units=_units(root),
        prognosis=_prognosis(root.child("prognosis")) if root.has("prognosis") else None,
        max_faults=(root.integer("max_faults", lo=1, hi=MAX_FAULTS) if root.has("max_faults")
                    else None),
        mismatch_prior=(root.number("mismatch_prior", lo=0.0, hi=0.5)
                        if root.has("mismatch_prior") else None))
    if not root.flag("identify", default=False):
        for key in ("charge_air", "kb_from_model"):
            if root.has(key):
                raise root.fail(f"'{key}' needs identify: true (it applies to the model "
                                "identified on the engine's own data)", key)
    if not root.flag("identify", default=False) and root.has("identification") \
            and root.child("identification").has("shape"):
        raise root.child("identification").fail("'shape' needs identify: true", "shape")
    if not any(root.has(k) for k in ("snapshots", "series", "long_runs", "units", "prognosis")):
        raise root.fail("nothing to run: give at least one of snapshots, series, long_runs, "
                        "units, prognosis")
    return camp
