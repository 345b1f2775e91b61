"""Residuals -> evidence -> ranked Diagnosis.

Snapshot -> sensor validation (an implausible value makes the channel invalid, never a fault)
-> residuals at the measured speed, rack and charge air, against the corrected model ->
normalised residuals z = (r - bias) / sigma, sigma the sensor noise plus the model's remaining
error (larger outside the identified envelope) -> the healthy common mode removed ->
memberships -> soft evidence -> posteriors (compiled network) -> ranking with detail,
ambiguity group and explanation. This module decides; the sentences of the explanation and of
the warnings are written by :mod:`fdi_expert.explain` from what it decided.

Statuses (``STATUSES``): ``fault`` when the probability of no engine fault is below the
threshold; ``anomaly`` when it is not, but a residual is far outside its healthy spread and
the most probable hypothesis does not explain it (a symptom no fault, sensor problem or change
of conditions of the knowledge base produces: never a silent ``normal``); ``normal``;
``indeterminate`` when no residual can be formed.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
import threading
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .arrays import nan0
from .channels import CHANNEL_INDEX, CHANNELS, CHARGE_AIR, INPUTS
from .core.values import frame_columns
from .errors import InputError
from .explain import (
    MISMATCH_AT,
    explanation,
    hypothesis_warnings,
    input_warnings,
    unobserved_text,
    why_fault,
)
from .faults import CATALOGUE, FaultSpec
from .io.snapshot import Snapshot, snapshot_from_mapping, snapshot_from_obj
from .knowledge.base import KnowledgeBase, load_kb
from .knowledge.isolability import Isolability, isolability
from .model import EngineModel, load_engine
from .model.correction import FADE_SCALE
from .model.engine import Prediction
from .model.modelfile import INSIDE_MARGIN_CHARGE_AIR
from .model.uncertainty import default_wander, own_share
from .reasoning.checks import (
    SETTLE_AT,
    CheckAdvice,
    CompiledChecks,
    check_order,
    compile_checks,
    log_evidence,
    rank_checks,
)
from .reasoning.compiled import (
    STATES,
    CompiledNetwork,
    compile_network,
    fault_marginals,
    posterior,
    posterior_marginals,
)
from .reasoning.fuzzy import memberships
from .reasoning.rules import CompiledRules, activations, compile_rules
from .residuals import CommonMode, common_mode_of
from .resources import shipped
from .severity import Severity, severities_together, severity_of, sized_apart
from .units import MISTAKES, PRESSURE_MISTAKES, charge_air_candidates, units_mistakes
from .units import describe as describe_units
from .units import mark as mark_units
from .validation import (
    CODE,
    REASONS,
    SOURCE_CODES,
    cross_check,
    describe,
    implausible,
    reason_matrix,
    revisit_dead,
)

if TYPE_CHECKING:
    import pandas as pd

BLOCK_ROWS = 4096
STATUSES = ("normal", "fault", "anomaly", "indeterminate")
NORMAL, FAULT, ANOMALY, INDETERMINATE = range(4)

DEFAULT_KB = "knowledge/injection.yaml"
SCHEMA_VERSION = 1
ANOMALY_MARGIN_Z = 3.0
SEVERITY_AT = 0.2         # an engine fault this probable gets its severity (how bad)
SECOND_AT = 0.5           # with two faults at once, two this probable are sized together
MIN_GAIN_BITS = 1e-4      # a check expected to tell less than this is not proposed


@dataclass(frozen=True, slots=True)
class RankedFault:
    fault: str
    name: str
    probability: float
    detail: dict[str, Any]
    group: tuple[str, ...]
    severity: Severity | None = None    # engine faults at SEVERITY_AT or more: how bad

    def to_dict(self) -> dict[str, Any]:
        return {"fault": self.fault, "name": self.name, "probability": _num(self.probability),
                "detail": dict(self.detail), "group": list(self.group),
                "severity": None if self.severity is None else self.severity.to_dict()}


@dataclass(frozen=True, slots=True)
class Unexplained:
    """A residual far outside its healthy spread that the leading hypothesis does not explain."""

    channel: str
    direction: str
    z: float

    def to_dict(self) -> dict[str, Any]:
        return {"channel": self.channel, "direction": self.direction, "z": _num(self.z)}


@dataclass(frozen=True, slots=True)
class UnitsMistake:
    """Readings in another unit than their channel's (:mod:`fdi_expert.units`): ``mistake`` is
    kelvin, fahrenheit, offset, kPa, psi or Pa; those ``channels`` are excluded from the diagnosis;
    ``shift`` the temperatures' common shift from the model (K)."""

    mistake: str
    channels: tuple[str, ...]
    shift: float

    def to_dict(self) -> dict[str, Any]:
        return {"mistake": self.mistake, "channels": list(self.channels),
                "shift": _num(round(self.shift, 2) if math.isfinite(self.shift) else None)}


def _num(v: float | None) -> float | None:
    """A finite float, or None (strict JSON: never NaN or Infinity)."""
    return float(v) if v is not None and math.isfinite(v) else None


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
    time: float | str | None = None
    engine_id: str | None = None
    check_first: dict[str, str] = field(default_factory=dict)
    sensor_problems: tuple[RankedFault, ...] = ()
    conditions: tuple[RankedFault, ...] = ()
    unexplained: tuple[Unexplained, ...] = ()
    observed: dict[str, str] = field(default_factory=dict)
    next_checks: tuple[CheckAdvice, ...] = ()
    check_order: tuple[dict[str, Any], ...] = ()
    units: tuple[UnitsMistake, ...] = ()
    invalid: dict[str, str] = field(default_factory=dict)     # channel -> validation reason
    # each ambiguity group of the engine faults and the probability that any of its faults is
    # present, most probable first
    groups: tuple[tuple[tuple[str, ...], float], ...] = ()
    # P(no hypothesis of the knowledge base describes the readings): the mismatch node
    p_mismatch: float = float("nan")

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of the contract (docs/interfaces.md §4): strict JSON, a value that is
        not a finite number is None."""
        return {"schema_version": SCHEMA_VERSION, "time": self.time, "engine_id": self.engine_id,
                "status": self.status, "p_no_fault": _num(self.p_no_fault),
                "ranking": [r.to_dict() for r in self.ranking],
                "residuals": {k: _num(v) for k, v in self.residuals.items()},
                "normalized": {k: _num(v) for k, v in self.normalized.items()},
                "symptoms": {k: {s: _num(p) for s, p in v.items()}
                             for k, v in self.symptoms.items()},
                "explanation": list(self.explanation), "unobserved": list(self.unobserved),
                "warnings": list(self.warnings), "model": dict(self.model), "kb": dict(self.kb),
                "sensor_problems": [r.to_dict() for r in self.sensor_problems],
                "conditions": [r.to_dict() for r in self.conditions],
                "unexplained": [u.to_dict() for u in self.unexplained],
                "observed": dict(self.observed),
                "next_checks": [a.to_dict() for a in self.next_checks],
                "check_order": [dict(r) for r in self.check_order],
                "units": [u.to_dict() for u in self.units], "invalid": dict(self.invalid),
                "groups": [{"faults": list(g), "probability": _num(p)} for g, p in self.groups],
                "p_mismatch": _num(self.p_mismatch)}


@dataclass(frozen=True, slots=True)
class Validated:
    """Sensor validation of a batch: every array has one row per sample."""

    clean: dict[str, np.ndarray]        # channel -> values, invalid ones NaN
    prediction: Prediction              # corrected estimates at the clean inputs
    codes: np.ndarray                   # (n, n_channels) reason codes (validation.REASONS)
    ok_inputs: np.ndarray               # speed and rack valid
    running: np.ndarray                 # ... and the engine above idle
    inside: np.ndarray                  # ... and inside the identified range
    units: np.ndarray                   # (n,) int8: a likely units mistake (units.MISTAKES)
    units_shift: np.ndarray             # (n,) the temperatures' common shift from the model

    @property
    def n(self) -> int:
        return int(self.ok_inputs.size)

    @property
    def invalid(self) -> np.ndarray:
        return self.codes > 0


@dataclass(frozen=True, slots=True)
class Evaluation:
    """The batch core's result: one row per sample in every array.

    Probabilities are NaN where the row is indeterminate (``determinate`` False).
    ``unexplained`` holds, per channel, -1 / +1 for strong evidence of a decrease / increase
    that the most probable hypothesis does not explain, 0 otherwise.
    """

    residuals: np.ndarray               # (n, C) edge units, against the corrected estimate
    z: np.ndarray                       # (n, C) evidence z*: normalised, common mode removed
    common_mode: np.ndarray             # (n,)
    mu: np.ndarray                      # (n, C, 3)
    posterior: np.ndarray               # (n, H) fault hypotheses (conditions summed out)
    condition_posterior: np.ndarray     # (n, K) conditions (hypotheses summed out)
    p_no_fault: np.ndarray              # (n,) no engine fault (healthy, sensor, condition)
    p_fault: np.ndarray                 # (n, F) engine faults
    p_sensor: np.ndarray                # (n, S) sensor problems
    p_condition: np.ndarray             # (n, K) changed conditions
    unexplained: np.ndarray             # (n, C) int8
    status: np.ndarray                  # (n,) int8 index into STATUSES
    p_mismatch: np.ndarray              # (n,) no hypothesis describes the readings
    determinate: np.ndarray             # (n,) bool
    ok_inputs: np.ndarray
    running: np.ndarray
    inside: np.ndarray
    codes: np.ndarray                   # (n, n_channels)
    distance: np.ndarray                # (n,) outside the identified envelope, fade scales
    charge_air_fallback: np.ndarray     # (n,) bool
    units: np.ndarray                   # (n,) int8 a likely units mistake (units.MISTAKES)
    units_shift: np.ndarray             # (n,) the temperatures' common shift from the model

    def take(self, rows: np.ndarray) -> Evaluation:
        """The same record for a subset of rows (a boolean mask or indices)."""
        return Evaluation(**{f.name: getattr(self, f.name)[rows]
                             for f in dataclasses.fields(self)})

    @classmethod
    def concat(cls, parts: list[Evaluation]) -> Evaluation:
        return cls(**{f.name: np.concatenate([getattr(p, f.name) for p in parts])
                      for f in dataclasses.fields(cls)})

    @property
    def invalid(self) -> np.ndarray:
        return self.codes > 0

    def status_names(self) -> np.ndarray:
        return np.asarray(STATUSES, dtype=object)[self.status]


EVALUATION_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Evaluation))
FRAME_FIELDS = ("status", "p_no_fault", "p_fault", "p_sensor", "p_condition", "p_mismatch",
                "ok_inputs", "running", "inside")
FRAME_NOTES = ("", "no valid engine_speed or rack_position", "engine stopped or below idle",
               "outside the model's identified range",
               "nothing to compare: no channel the model estimates was measured (or valid)")
"""Why a row of :meth:`Diagnoser.diagnose_frame` is indeterminate (its ``note``)."""


def _check_threshold(threshold: Any) -> float:
    import numbers
    if not isinstance(threshold, numbers.Real) or isinstance(threshold, bool):
        raise InputError(f"threshold: expected a number in (0, 1), got {threshold!r}")
    t = float(threshold)
    if not (0.0 < t < 1.0):
        raise InputError(f"threshold: expected a number in (0, 1), got {threshold!r}")
    return t



def _observations(observations: Any) -> dict[str, str]:
    """Checks' outcomes as given by a caller: a mapping of check id to outcome (None: none);
    anything else is an input error naming what was expected (a list of check ids was an
    AttributeError)."""
    if observations is None:
        return {}
    if not isinstance(observations, Mapping):
        raise InputError(f"observations: expected a mapping of check id to outcome (e.g. "
                         f"{{'leak_inspection': 'not_found'}}), got {type(observations).__name__}")
    return {str(k): str(v) for k, v in observations.items()}

class Diagnoser:
    """A model and a knowledge base, compiled once; immutable, safe to share between threads.

    ``with_threshold`` gives a diagnoser with another decision threshold, sharing everything
    compiled.
    """

    __slots__ = ("model", "kb", "net", "checks", "threshold", "isolability", "groups", "faults",
                 "sensor_faults", "condition_faults", "common_mode", "rules", "anomaly_z",
                 "_bias", "_std", "_slow", "_wander", "_uncertain", "_engine_cols",
                 "_sensor_cols", "_hyps", "_conds", "_explains", "_frozen", "warnings",
                 "group_any")

    model: EngineModel
    kb: KnowledgeBase
    net: CompiledNetwork
    checks: CompiledChecks
    threshold: float
    isolability: Isolability
    groups: dict[str, tuple[str, ...]]
    faults: tuple[str, ...]
    sensor_faults: tuple[str, ...]
    condition_faults: tuple[str, ...]
    common_mode: CommonMode
    rules: CompiledRules
    anomaly_z: float
    _bias: np.ndarray                   # (C,) sensor bias
    _std: np.ndarray                    # (C,) identified std
    _slow: np.ndarray                   # (3, C): slow, fast part, growth of the model error
    _wander: np.ndarray                 # (C,) each channel's own wander (its shared part: C1)
    _uncertain: bool
    _engine_cols: np.ndarray            # columns of the engine faults in the posteriors
    _sensor_cols: np.ndarray            # columns of the sensor faults
    _hyps: dict[str, list[int]]         # fault -> its variants' columns of net.to_variant
    _conds: dict[str, list[int]]        # condition fault -> its conditions
    _explains: np.ndarray               # (H * K, C, 3) bool
    _frozen: bool
    warnings: tuple[str, ...]           # about the pair: a base built on another model
    group_any: np.ndarray               # (n_H, F): the hypotheses holding any fault of each
                                        # engine fault's ambiguity group (posterior @ it: the
                                        # group's probability)

    def __init__(self, model: EngineModel, kb: KnowledgeBase, *, threshold: float = 0.5,
                 anomaly_margin_z: float = ANOMALY_MARGIN_Z):
        s = object.__setattr__
        s(self, "model", model)
        s(self, "kb", kb)
        s(self, "threshold", _check_threshold(threshold))
        net = compile_network(kb)
        s(self, "net", net)
        s(self, "checks", compile_checks(kb.checks, net))
        iso = isolability(kb)
        s(self, "isolability", iso)
        # the ambiguity groups the diagnosis reads are among faults of one kind (an engine
        # fault with engine faults): a condition or a sensor problem is another node
        kind = {f.id: f.kind for f in kb.faults}
        s(self, "groups", {f: tuple(g for g in iso.group_of(f) if kind[g] == kind[f])
                           for f in iso.faults})
        noise = model.file.noise
        s(self, "_bias", np.array([noise[ch].bias for ch in kb.channels]))
        s(self, "_std", np.array([noise[ch].std for ch in kb.channels]))
        u = model.file.uncertainty
        slow = np.array([u.channels[ch].slow if u and ch in u.channels else 0.0
                         for ch in kb.channels])
        # a single sample's fast part: the identified std less the model error
        fast = np.sqrt(np.maximum(self._std ** 2 - slow ** 2, (0.2 * self._std) ** 2))
        growth = np.array([u.channels[ch].growth if u and ch in u.channels else 0.0
                           for ch in kb.channels])
        # the wander (minutes) is in every single sample beside the model error
        wander = np.array([u.own_wander(ch) if u and ch in u.channels else
                           default_wander(ch) * np.sqrt(own_share(ch)) for ch in kb.channels])
        s(self, "_slow", np.stack([slow, fast, growth]))
        s(self, "_wander", wander)
        s(self, "_uncertain", u is not None)
        s(self, "common_mode", common_mode_of(model, kb.channels))
        s(self, "rules", compile_rules(kb))
        s(self, "anomaly_z", float(kb.membership["threshold_z"] + anomaly_margin_z))
        # engine faults are ranked; sensor problems and changed conditions compete in the same
        # network but count as "no engine fault" and are reported apart
        s(self, "faults", kb.of_kind("engine"))
        s(self, "sensor_faults", kb.of_kind("sensor"))
        s(self, "condition_faults", kb.of_kind("condition"))
        ids = net.faults
        s(self, "_engine_cols", np.array([ids.index(f) for f in self.faults], dtype=int))
        s(self, "_sensor_cols", np.array([ids.index(f) for f in self.sensor_faults], dtype=int))
        # fault -> the columns of its variants in the variant marginals (posterior @ to_variant)
        s(self, "_hyps", {f: [j for j, vid in enumerate(net.variant_ids)
                              if kb_variant_fault(kb, vid) == f] for f in ids})
        s(self, "_conds", {f: [k for k in range(1, len(net.conditions))
                               if net.condition_of[k] == f] for f in net.condition_faults})
        # (H * K, C, 3): does the joint state predict channel c in state s (explain it)
        expl = net.joint_cpt.reshape(-1, len(kb.channels), 3) >= 0.5
        expl[:, :, 1] = True
        s(self, "_explains", expl)
        s(self, "warnings", model_mismatch(model, kb) + shared_signatures(kb, iso))
        s(self, "group_any", np.stack(
            [net.to_fault[:, [ids.index(g) for g in self.groups[f]]].max(axis=1)
             for f in self.faults], axis=1) if self.faults else np.zeros((len(net.hypotheses), 0)))
        s(self, "_frozen", True)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"Diagnoser is immutable; {name} cannot be set (use "
                             "with_threshold() or load_diagnoser(threshold=...))")

    def __repr__(self) -> str:
        return (f"Diagnoser(model={self.model.file.name!r}, kb={self.kb.name!r}, "
                f"threshold={self.threshold:g})")

    def with_threshold(self, threshold: float) -> Diagnoser:
        """The same diagnoser with another decision threshold (nothing is recompiled)."""
        other = object.__new__(Diagnoser)
        for name in Diagnoser.__slots__:
            object.__setattr__(other, name, getattr(self, name))
        object.__setattr__(other, "threshold", _check_threshold(threshold))
        return other

    # -- arrays ------------------------------------------------------------------------------
    def validate(self, data: Mapping[str, np.ndarray], *, units: bool = True) -> Validated:
        """Per-row sensor validation (:mod:`fdi_expert.validation`) and input masks.

        ``data`` maps channel ids to float arrays of one length (checked by the callers that
        take data from outside). ``units``: look for units mistakes (:mod:`fdi_expert.units`)
        against the estimates here; the monitor does it itself, against the estimates through
        the thermocouple lag and on steady rows (during a change of load the probes lag the
        model by tens of kelvin).
        """
        n = len(next(iter(data.values()))) if data else 0
        data = {ch: np.asarray(v, dtype=float) for ch, v in data.items() if ch in CHANNELS}
        rng = self.model.file.operating_range
        nan = np.full(n, np.nan)
        speed0 = data.get("engine_speed", nan)
        chans, V, code = reason_matrix(data, running=nan0(speed0) >= rng.idle_speed * 0.95)
        codes = {ch: code[:, j] for j, ch in enumerate(chans)}    # views: marked in place below
        ok_in = np.ones(n, dtype=bool)
        for ch in INPUTS:
            ok_in &= np.isfinite(data.get(ch, nan)) & (codes.get(ch, np.zeros(n, np.int8)) == 0)
        speed = np.where(ok_in, data.get("engine_speed", nan), np.nan)
        rack = np.where(ok_in, data.get("rack_position", nan), np.nan)
        running = ok_in & (nan0(speed) >= rng.idle_speed * 0.95)
        ca = {ch: np.where(codes[ch] == 0, data[ch], np.nan) for ch in CHARGE_AIR if ch in data}
        self._charge_air_units(data, codes, ca, speed, rack, running)
        inside = running & rng.inside(nan0(speed), nan0(rack), charge_air=ca)
        # the model is evaluated only inside its range; other rows get a placeholder point
        # (their residuals are masked: those rows are indeterminate)
        pred = self.model.predict({"engine_speed": np.where(inside, speed, 1000.0),
                                   "rack_position": np.where(inside, rack, 50.0),
                                   **{ch: np.where(inside, v, np.nan) for ch, v in ca.items()}})
        est = pred.values
        if (code == CODE["dead"]).any():    # the usual case: no dead reading to revisit
            revisit_dead(data, est, codes, rows=inside)
        cross_check(data, est, codes)
        implausible(data, est, codes, running=running)
        if units:                           # a units mistake: those readings are excluded
            found, shift = mark_units(data, est, codes, rows=inside, unit_code=CODE["units"],
                                      keep=SOURCE_CODES)
        else:
            found, shift = np.zeros(n, dtype=np.int8), np.full(n, np.nan)
        kept = np.where(code == 0, V, np.nan)
        clean = {ch: kept[:, j] for j, ch in enumerate(chans)}
        clean["engine_speed"], clean["rack_position"] = speed, rack
        code_arr = np.zeros((n, len(CHANNELS)), dtype=np.int8)
        if chans:
            code_arr[:, [CHANNEL_INDEX[ch] for ch in chans]] = code
        return Validated(clean, pred, code_arr, ok_in, running, inside, found, shift)

    def _charge_air_units(self, data: Mapping[str, np.ndarray], codes: dict[str, np.ndarray],
                          ca: dict[str, np.ndarray], speed: np.ndarray, rack: np.ndarray,
                          running: np.ndarray) -> None:
        """A charge-air temperature outside the identified range that kelvin or °F would
        explain, on rows whose estimated temperatures (the model run without it) read in that
        same unit: marked a units mistake (``codes``, in place) and left out of ``ca`` (the
        model then runs without the charge air), rather than the whole row indeterminate."""
        rng = self.model.file.operating_range
        ch = "charge_air_temp"
        if ch not in ca or ch not in rng.charge_air:
            return
        a, b = rng.charge_air[ch]
        m = INSIDE_MARGIN_CHARGE_AIR * FADE_SCALE[ch]
        # kelvin reads beyond the channel's plausible range: judged on the raw reading
        cand = charge_air_candidates(np.where(np.isin(codes[ch], SOURCE_CODES), np.nan, data[ch]),
                                     a - m, b + m) * running
        if not cand.any():
            return
        trial = {**ca, ch: np.where(cand > 0, np.nan, ca[ch])}
        rows = (cand > 0) & rng.inside(nan0(speed), nan0(rack), charge_air=trial)
        pred = self.model.predict({"engine_speed": np.where(rows, speed, 1000.0),
                                   "rack_position": np.where(rows, rack, 50.0),
                                   **{c: np.where(rows, v, np.nan) for c, v in trial.items()}})
        found = units_mistakes(data, {c: np.where(rows, e, np.nan)
                                      for c, e in pred.values.items()})[0]
        same = rows & (found == cand)
        if same.any():
            col = codes[ch]
            col[same & ~np.isin(col, SOURCE_CODES)] = CODE["units"]
            ca[ch] = np.where(same, np.nan, ca[ch])

    @property
    def bias(self) -> np.ndarray:
        """Healthy residual bias per channel of the knowledge base, shape (C,)."""
        return self._bias

    def uncertainty_at(self, distance: np.ndarray,
                       extrapolation: Mapping[str, np.ndarray] | None = None,
                       data_distance: np.ndarray | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
        """(fast, slow), each shape (n, C), edge units: the std of a single healthy residual's
        fast part (sensor and input noise, correlated across channels by the input noise) and
        of the model's error at that point, which grows outside the identified envelope
        (``distance`` in fade scales; the change the model extrapolates beyond it,
        ``extrapolation`` per channel, counted as uncertain) and with the distance to the
        nearest healthy data (``data_distance``) at the rate cross-validation measured."""
        d = np.maximum(nan0(np.asarray(distance, dtype=float)), 0.0)[:, None]
        slow, fast, growth = self._slow
        if data_distance is not None:
            dl = np.maximum(nan0(np.asarray(data_distance, dtype=float)), 0.0)[:, None]
            slow = np.sqrt(slow ** 2 + (growth * dl) ** 2)
        grown = slow * (1.0 + d)
        if extrapolation:
            ex = np.stack([np.asarray(extrapolation.get(ch, np.zeros(d.shape[0])), dtype=float)
                           for ch in self.kb.channels], axis=1)
            grown = np.sqrt(grown ** 2 + nan0(ex) ** 2)
        return np.broadcast_to(fast, (d.shape[0], fast.size)), grown

    def normalise(self, R: np.ndarray, prediction: Prediction) -> tuple[np.ndarray, np.ndarray]:
        """(z*, common-mode score): residuals (n, C) normalised by their fast part, the healthy
        common mode of input noise removed, the rest divided by its whole spread (the unique
        part of the noise and the model's error at that point)."""
        fast, slow = self.uncertainty_at(prediction.distance, prediction.extrapolation,
                                         prediction.data_distance)
        z = (R - self._bias) / fast
        # a single sample holds the wander too, beside the model's error (the monitor's
        # memories add it through their own calibration)
        return self.common_mode.remove(z, extra=(slow ** 2 + self._wander ** 2) / fast ** 2)

    def infer(self, z_star: np.ndarray, determinate: np.ndarray,
              extra_log: np.ndarray | None = None, units: np.ndarray | None = None,
              alternative: tuple[np.ndarray, np.ndarray] | None = None, *,
              lean: bool = False, slope: np.ndarray | float | None = None
              ) -> dict[str, np.ndarray]:
        """Evidence (decorrelated z*, NaN = unobserved; ``extra_log`` the log-likelihood of
        checks' outcomes per joint state; ``units`` (n,) a likely units mistake per row, whose
        readings are already excluded: such a row is at least an anomaly; ``alternative``
        (z_alt, w), both (n, C): another reading of the evidence, its memberships mixed in
        with weight w, as the monitor reads the temperatures with and without their shared
        part; ``slope``: the memberships' slope (one, or (C,) one per channel) instead of the
        knowledge base's) -> memberships, posteriors, status."""
        mu = self.memberships(z_star, alternative, slope=slope)
        if lean and self.net.max_faults > 1:
            # a table's columns only (``lean``): with two faults at once the posterior over
            # every hypothesis is wide, and the faults' marginals come without it
            p_healthy, pf, p_cond, scaled, p_mis = fault_marginals(self.net, mu, extra_log)
            post = cpost = np.empty((mu.shape[0], 0))
        else:
            post, cpost, scaled, p_mis = posterior_marginals(self.net, mu, extra_log)
            p_healthy, pf = post[:, 0], post @ self.net.to_fault
            p_cond = cpost @ self.net.to_condition
        p_sensor = pf[:, self._sensor_cols]
        p0 = p_healthy + p_sensor.sum(axis=1)
        unexplained = self.unexplained(z_star, scaled)
        # readings no hypothesis describes are an anomaly (the faults' probabilities have
        # fallen back towards their priors: not a fault, never normal)
        odd = unexplained.any(axis=1) | (p_mis >= MISMATCH_AT)
        if units is not None:
            odd = odd | (units > 0)
        status = np.where(~determinate, INDETERMINATE,
                          np.where(p0 < self.threshold, FAULT, np.where(odd, ANOMALY, NORMAL)))
        nan = ~determinate
        for a in (post, cpost, p0, pf, p_sensor, p_cond, p_mis):
            a[nan] = np.nan
        return {"mu": mu, "posterior": post, "condition_posterior": cpost, "p_no_fault": p0,
                "p_fault": pf[:, self._engine_cols], "p_sensor": p_sensor,
                "p_condition": p_cond, "unexplained": unexplained,
                "status": status.astype(np.int8), "p_mismatch": p_mis}

    def memberships(self, z_star: np.ndarray,
                    alternative: tuple[np.ndarray, np.ndarray] | None = None, *,
                    slope: np.ndarray | float | None = None) -> np.ndarray:
        """The fuzzy memberships (n, C, 3) of evidence z* (n, C); with ``alternative``
        (z_alt, w), another reading's memberships mixed in with weight w where both readings
        exist (see :meth:`infer`); ``slope`` (one, or (C,)) instead of the knowledge base's."""
        shape = self.kb.membership if slope is None else {
            "threshold_z": self.kb.membership["threshold_z"], "slope": slope}
        mu = memberships(z_star, **shape)
        if alternative is not None:
            z_alt, w = alternative
            mu_alt = memberships(z_alt, **shape)
            w = np.where(np.isfinite(z_alt) & np.isfinite(z_star), w, 0.0)[..., None]
            mu = np.where(w > 0, (1.0 - w) * mu + w * mu_alt, mu)
        return mu

    def unexplained(self, z_star: np.ndarray, joint: np.ndarray) -> np.ndarray:
        """Per channel -1/+1 where |z*| passes the anomaly level and the most probable joint
        state (hypothesis and condition; ``joint`` (n, n_H * n_C), up to a factor per row)
        does not predict that direction on that channel; shape (n, C) int8."""
        strong = nan0(np.abs(z_star)) >= self.anomaly_z
        out = np.zeros(z_star.shape, dtype=np.int8)
        if not strong.any():
            return out
        rows = np.flatnonzero(strong.any(axis=1))
        h = np.argmax(joint[rows], axis=1)
        state = np.where(z_star[rows] > 0, 2, 0)
        explained = np.take_along_axis(self._explains[h], state[..., None], axis=2)[..., 0]
        bad = strong[rows] & ~explained
        out[rows] = np.where(bad, np.sign(z_star[rows]), 0).astype(np.int8)
        return out

    def evaluate(self, data: Mapping[str, np.ndarray], *,
                 threads: int | None = None, extra_log: np.ndarray | None = None
                 ) -> Evaluation:
        """Batch core: data {channel: (n,)} -> :class:`Evaluation`.

        Large batches are evaluated in blocks of ``BLOCK_ROWS`` rows (the temporaries then
        stay in cache), the blocks on ``threads`` threads (default: one per core).
        ``extra_log`` (n_H * n_C,): checks' outcomes, the same for every row
        (:func:`fdi_expert.reasoning.checks.log_evidence`).
        """
        return Evaluation(**self._evaluate_fields(data, EVALUATION_FIELDS, threads=threads,
                                                  extra_log=extra_log))

    def _evaluate_fields(self, data: Mapping[str, np.ndarray], names: tuple[str, ...], *,
                         threads: int | None = None, extra_log: np.ndarray | None = None
                         ) -> dict[str, np.ndarray]:
        """:meth:`evaluate`, keeping only the fields ``names`` of the result (a caller that
        needs a few columns of a large batch does not pay for writing the others)."""
        data = {ch: np.asarray(v, dtype=float) for ch, v in data.items() if ch in CHANNELS}
        n = len(next(iter(data.values()))) if data else 0
        lean = not {"posterior", "condition_posterior"} & set(names)
        if n <= BLOCK_ROWS:
            ev = self._evaluate_block(data, extra_log, lean=lean)
            return {k: getattr(ev, k) for k in names}
        blocks = [{ch: v[a:a + BLOCK_ROWS] for ch, v in data.items()}
                  for a in range(0, n, BLOCK_ROWS)]
        workers = min(len(blocks), threads if threads is not None else (os.cpu_count() or 1))
        out: dict[str, np.ndarray] = {}
        made = threading.Lock()
        taken = itertools.count()              # next() on a count is atomic: each block once

        def work() -> None:
            # each block writes its rows into the result in place (no concatenation at the
            # end); the result is allocated when the first block tells the shapes
            while (i := next(taken)) < len(blocks):
                ev = self._evaluate_block(blocks[i], extra_log, lean=lean)
                if not out:
                    with made:
                        if not out:
                            out.update({k: np.empty((n,) + getattr(ev, k).shape[1:],
                                                    dtype=getattr(ev, k).dtype) for k in names})
                a = i * BLOCK_ROWS
                for k in names:
                    out[k][a:a + len(ev.status)] = getattr(ev, k)

        # numpy releases the GIL in its loops: blocks on ``workers`` threads use that many
        # cores (the diagnoser is immutable, so threads share it safely); the BLAS runs one
        # thread per call, or its threads and ours would compete for the same cores (and
        # threads=1 would not be one core)
        from concurrent.futures import ThreadPoolExecutor

        from threadpoolctl import threadpool_limits
        with threadpool_limits(limits=1, user_api="blas"):
            if workers <= 1:
                work()
                return out
            with ThreadPoolExecutor(max_workers=workers - 1) as pool:
                helpers = [pool.submit(work) for _ in range(workers - 1)]
                work()                                  # this thread takes blocks too
                for f in helpers:
                    f.result()                          # a helper's exception is raised here
        return out

    def _evaluate_block(self, data: dict[str, np.ndarray],
                        extra_log: np.ndarray | None = None, *, lean: bool = False
                        ) -> Evaluation:
        v = self.validate(data)
        n = v.n
        est = v.prediction.values
        R = np.full((n, len(self.kb.channels)), np.nan)
        for c, ch in enumerate(self.kb.channels):
            if ch in v.clean:
                np.subtract(v.clean[ch], est[ch], out=R[:, c])
        R[~v.inside] = np.nan
        Z, f = self.normalise(R, v.prediction)
        determinate = v.inside & np.any(np.isfinite(Z), axis=1)
        out = self.infer(Z, determinate, extra_log, units=v.units, lean=lean)
        return Evaluation(residuals=R, z=Z, common_mode=f, determinate=determinate,
                          ok_inputs=v.ok_inputs, running=v.running, inside=v.inside,
                          codes=v.codes, distance=v.prediction.distance,
                          charge_air_fallback=v.prediction.charge_air_fallback & v.inside,
                          units=v.units, units_shift=v.units_shift, **out)

    # -- one snapshot ------------------------------------------------------------------------
    def diagnose(self, measurements: Mapping[str, Any] | Snapshot | Any, *,
                 time: float | str | None = None, engine_id: str | None = None,
                 observations: Mapping[str, str] | None = None,
                 settle_at: float = SETTLE_AT) -> Diagnosis:
        """Diagnose one snapshot (:meth:`assess` without the joint posterior)."""
        return self.assess(measurements, time=time, engine_id=engine_id,
                           observations=observations, settle_at=settle_at)[0]

    def assess(self, measurements: Mapping[str, Any] | Snapshot | Any, *,
               time: float | str | None = None, engine_id: str | None = None,
               observations: Mapping[str, str] | None = None,
               settle_at: float = SETTLE_AT) -> tuple[Diagnosis, np.ndarray | None]:
        """Diagnose one snapshot; returns the :class:`Diagnosis` and the joint posterior over
        (H, C) behind it, flattened (None when the snapshot is indeterminate).

        ``measurements`` is a mapping of channel values (numbers, numpy scalars or None), a
        pandas Series indexed by channel, a parsed :class:`~fdi_expert.io.snapshot.Snapshot`,
        or a whole snapshot object ``{"time": ..., "engine_id": ..., "measurements": {...}}``
        as in the JSON contract. ``time`` (seconds or ISO 8601 text) and ``engine_id`` are
        echoed in the result. ``observations`` maps check ids to the outcome the engineer
        found (``{"leak_inspection": "not_found"}``): each is evidence with the likelihoods of
        the knowledge base, and the report's ``next_checks`` leave them out; ``settle_at`` is
        the probability at which a check's outcome "settles it".
        """
        obs = _observations(observations)
        extra = log_evidence(self.checks, obs)
        if isinstance(measurements, Snapshot):
            snap = measurements
        elif isinstance(measurements, Mapping) and "measurements" in measurements:
            snap = snapshot_from_obj(dict(measurements), "<input>", "")
        else:
            snap = snapshot_from_mapping(measurements, time=time, engine_id=engine_id)
        if time is not None or engine_id is not None:
            snap = snapshot_from_mapping(snap.measurements, time=time if time is not None
                                         else snap.time, engine_id=engine_id if engine_id
                                         is not None else snap.engine_id,
                                         unobserved=snap.unobserved, warnings=snap.warnings)
        data = {ch: np.array([v]) for ch, v in snap.measurements.items()}
        if not data:
            data = {"engine_speed": np.array([np.nan])}
        out = self.evaluate(data, extra_log=extra)
        joint = self.joint_posterior(out, 0, extra) if out.determinate[0] else None
        return (self._record(out, 0, snap, observed=obs, joint=joint, settle_at=settle_at),
                joint)

    def assess_evidence(self, evidence: Mapping[str, float], *, time: float | str | None = None,
                        engine_id: str | None = None,
                        observations: Mapping[str, str] | None = None,
                        settle_at: float = SETTLE_AT,
                        whole: Mapping[str, float] | None = None, whole_weight: float = 0.0,
                        slope: Mapping[str, float] | np.ndarray | None = None
                        ) -> tuple[Diagnosis, np.ndarray | None]:
        """:meth:`assess` from evidence instead of measurements: ``evidence`` maps channels to
        the evidence z* (a monitor's ``z_<channel>`` at a row of its results; NaN or absent:
        unobserved), which goes through the memberships and the network as a snapshot's does.
        ``whole`` (the row's ``zw_<channel>``: the temperatures read with their shared part
        kept, NaN where the monitor did not) is mixed in at ``whole_weight`` as the monitor
        mixed it (``fdi_expert.monitor.memories.SHARED_MIX``), so that the row is diagnosed as
        the monitor diagnosed it; ``slope`` the memberships' slope per channel the monitor
        read its evidence with (:func:`fdi_expert.monitor.monitor_slopes`; a channel not in
        it, or None, the knowledge base's). The diagnosis has no residuals of its own (the
        evidence is shown as ``normalized``)."""
        obs = _observations(observations)
        extra = log_evidence(self.checks, obs)
        z = np.array([[float(evidence.get(ch, np.nan)) for ch in self.kb.channels]])
        determinate = np.isfinite(z).any(axis=1)
        alternative = None
        if whole is not None and whole_weight > 0:
            zw = np.array([[float(whole.get(ch, np.nan)) for ch in self.kb.channels]])
            if np.isfinite(zw).any():
                alternative = (zw, np.where(np.isfinite(zw), whole_weight, 0.0))
        one, zero, no = np.ones(1, dtype=bool), np.zeros(1), np.zeros(1, dtype=np.int8)
        out = Evaluation(residuals=np.full(z.shape, np.nan), z=z, common_mode=zero,
                         determinate=determinate, ok_inputs=one, running=one, inside=one,
                         codes=np.zeros((1, len(CHANNELS)), dtype=np.int8), distance=zero,
                         charge_air_fallback=~one, units=no, units_shift=zero,
                         **self.infer(z, determinate, extra, alternative=alternative,
                                      slope=self._slopes_of(slope)))
        snap = snapshot_from_mapping({}, time=time, engine_id=engine_id)
        snap = dataclasses.replace(snap, unobserved=tuple(
            ch for ch, v in zip(self.kb.channels, z[0]) if not np.isfinite(v)))
        joint = self.joint_posterior(out, 0, extra) if determinate[0] else None
        return (self._record(out, 0, snap, observed=obs, joint=joint, settle_at=settle_at),
                joint)

    def _slopes_of(self, slope: Any) -> np.ndarray | None:
        """The memberships' slopes per channel of the knowledge base, from a mapping (a
        channel not in it: the knowledge base's slope) or one value per channel."""
        if slope is None:
            return None
        base = float(self.kb.membership["slope"])
        if isinstance(slope, Mapping):
            return np.array([float(slope.get(ch, base)) for ch in self.kb.channels])
        arr = np.asarray(slope, dtype=float).reshape(-1)
        if arr.size != len(self.kb.channels) or not np.all(np.isfinite(arr) & (arr > 0)):
            raise InputError(f"slope: expected a mapping of channel to slope or one positive "
                             f"number per channel ({len(self.kb.channels)}), got {slope!r}")
        return arr

    def diagnose_frame(self, frame: pd.DataFrame | Mapping[str, Any], *,
                       threads: int | None = None) -> pd.DataFrame:
        """A table of channel columns -> a DataFrame of results, one row per row (same index).

        ``frame`` is a pandas DataFrame or a mapping of column name -> sequence. Columns:
        ``status``, ``p_no_fault``, ``p_<fault>`` for every engine fault, ``top_fault`` and its
        ambiguity ``group`` (where the status is fault), then ``p_<id>`` of the sensor and
        condition hypotheses, ``p_mismatch`` (the readings fit no hypothesis), and ``note``: why
        a row is indeterminate (:data:`FRAME_NOTES`; ``""`` on the other rows). Probabilities
        are NaN on indeterminate rows.

        ``attrs["warnings"]`` lists, once for the table, the channels the knowledge base reads
        that no row has (absent, or no number in any row: the rows are diagnosed without them,
        never a silent normal) and the columns ignored as not channels (with what they look
        like: ``'pump_inlet_pressure [bar]' looks like pump_inlet_pressure``).
        """
        from .channels import looks_like_hint
        data, index = frame_columns(frame)
        given = [str(c) for c in (frame.columns if hasattr(frame, "columns") else frame)]
        if not data:                      # no channel at all: every row is indeterminate
            data = {"engine_speed": np.full(len(index), np.nan)}
        out = self._frame(self._evaluate_fields(data, FRAME_FIELDS, threads=threads), index)
        warnings = [f"{ch}: no reading in any row: diagnosed without it"
                    + unobserved_text(self.kb, ch) for ch in self.kb.channels
                    if ch not in data or not np.isfinite(data[ch]).any()]
        warnings += [f"column {c!r} ignored: not a channel" + looks_like_hint(c)
                     for c in given if c not in CHANNELS and c not in ("time", "engine_id")]
        out.attrs["warnings"] = warnings
        return out

    def _frame(self, out: Mapping[str, np.ndarray], index: Any) -> pd.DataFrame:
        import pandas as pd
        st = out["status"]
        status = pd.Categorical.from_codes(st, categories=pd.Index(list(STATUSES)))
        cols: dict[str, Any] = {"status": status, "p_no_fault": out["p_no_fault"]}
        for k, f in enumerate(self.faults):
            cols[f"p_{f}"] = out["p_fault"][:, k]
        # the most probable fault and its ambiguity group where the status is fault, "" on the
        # other rows: categoricals like the status (a table of strings costs more to build
        # than the diagnosis of its rows)
        fault_rows = st == FAULT
        top = np.zeros(st.size, dtype=np.int16)                # 0: "", k + 1: fault k
        if fault_rows.any() and self.faults:
            top[fault_rows] = np.argmax(out["p_fault"][fault_rows], axis=1) + 1
        groups = [" ".join(self.groups[f]) for f in self.faults]
        group_names = list(dict.fromkeys(["", *groups]))
        group_of = np.array([0] + [group_names.index(g) for g in groups], dtype=np.int16)
        cols["top_fault"] = pd.Categorical.from_codes(top, categories=pd.Index(["", *self.faults]))
        cols["group"] = pd.Categorical.from_codes(group_of[top], categories=pd.Index(group_names))
        for k, f in enumerate(self.sensor_faults):
            cols[f"p_{f}"] = out["p_sensor"][:, k]
        for k, f in enumerate(self.condition_faults):
            cols[f"p_{f}"] = out["p_condition"][:, k]
        cols["p_mismatch"] = out["p_mismatch"]
        # why a row is indeterminate: the first input mask it fails (as the monitor's notes)
        why = np.where(~out["ok_inputs"], 1, np.where(~out["running"], 2, np.where(
            ~out["inside"], 3, 4))).astype(np.int8) * (st == INDETERMINATE)
        cols["note"] = pd.Categorical.from_codes(why, categories=pd.Index(list(FRAME_NOTES)))
        # the columns are this call's own arrays: no copy (pandas copies on write)
        return pd.DataFrame(cols, index=index, copy=False)

    def best_detail(self, fault: str, posterior_row: np.ndarray) -> dict[str, Any]:
        """The detail of the fault's most probable sub-hypothesis (``posterior_row`` over the
        hypotheses, or over the conditions for a condition)."""
        row = nan0(posterior_row)
        if fault in self._conds:
            best = max(self._conds[fault], key=lambda k: row[k])
            vid = self.net.conditions[best]
        else:
            pv = row @ self.net.to_variant      # each variant's marginal (pairs hold two)
            best = max(self._hyps[fault], key=lambda j: pv[j])
            vid = self.net.variant_ids[best]
        return next(v.detail for v in self.kb.variants if v.id == vid)

    def _ranked(self, ids: tuple[str, ...], p: np.ndarray, post: np.ndarray,
                determinate: bool) -> list[RankedFault]:
        out = [RankedFault(f, self.kb.fault(f).name, float(p[k]) if determinate else float("nan"),
                           self.best_detail(f, post), self.groups[f]) for k, f in enumerate(ids)]
        out.sort(key=lambda r: -nan0(r.probability))
        return out

    def severity_sigma(self, distance: np.ndarray, fast_slow: tuple[np.ndarray, np.ndarray]
                       | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(sigma, common), each (n, C): the spread of a single healthy residual as
        :func:`~fdi_expert.severity.estimate_severity` takes it, the independent parts (the
        sensors' own noise, the model's error at that point, the temperatures' own wander) and
        the loadings of the input noise all share (the common mode); from
        :meth:`uncertainty_at` at ``distance``, or its ``fast_slow`` already computed."""
        fast, slow = self.uncertainty_at(distance) if fast_slow is None else fast_slow
        cm = self.common_mode
        sigma = np.sqrt(fast ** 2 * cm.psi + slow ** 2 + self._wander ** 2)
        return sigma, fast * cm.loadings

    def _with_severity(self, ranking: list[RankedFault], out: Evaluation, i: int,
                       snap: Snapshot) -> list[RankedFault]:
        """The ranking with the severity of each fault at SEVERITY_AT or more (its most
        probable variant), where the snapshot has residuals."""
        if not (out.determinate[i] and np.isfinite(out.residuals[i]).any()):
            return ranking
        speed = snap.measurements.get("engine_speed")
        rack = snap.measurements.get("rack_position")
        if speed is None or rack is None:
            return ranking
        # the spread as the snapshot's residuals were normalised: outside the envelope and far
        # from the healthy data the model's error grows (Diagnoser.normalise)
        pred = self.model.predict({k: np.array([float(snap.measurements[k])])
                                   for k in (*INPUTS, *CHARGE_AIR)
                                   if snap.measurements.get(k) is not None})
        fast_slow = self.uncertainty_at(pred.distance, pred.extrapolation, pred.data_distance)
        sigma, common = (a[0] for a in self.severity_sigma(pred.distance, fast_slow))
        res = {ch: float(out.residuals[i, c] - self._bias[c])
               for c, ch in enumerate(self.kb.channels) if np.isfinite(out.residuals[i, c])}
        sig = {ch: float(sigma[c]) for c, ch in enumerate(self.kb.channels)}
        com = {ch: float(common[c]) for c, ch in enumerate(self.kb.channels)}
        together: dict[str, Severity | None] = {}
        lead = ranking[0] if ranking and ranking[0].fault in CATALOGUE else None
        other = (self.second_fault(lead.fault, out.posterior[i])
                 if lead is not None and out.posterior.shape[1] else None)
        if lead is not None and other is not None:
            # two faults at once: the leading fault and the second one sized together (each
            # on the residuals the other's size leaves); the members of their groups that vary
            # the same parameter (F4-F6) get the same size, in their own unit
            sec = next(r for r in ranking if r.fault == other)
            pair = severities_together(
                self.model, FaultSpec(lead.fault, **lead.detail), FaultSpec(other, **sec.detail),
                float(speed), float(rack), res, sig, com)
            for r0, sv in zip((lead, sec), pair):
                for f in self.groups[r0.fault]:
                    if f == r0.fault or (f in CATALOGUE and not sized_apart(r0.fault, f)):
                        together[f] = sv if sv is None or f == r0.fault else dataclasses.replace(
                            sv, unit=CATALOGUE[f].severity_unit_of(FaultSpec(f)))
        done = []
        for r in ranking:
            if r.fault in together and (nan0(r.probability) >= SEVERITY_AT
                                        or r.fault in (getattr(lead, "fault", None), other)):
                r = dataclasses.replace(r, severity=together[r.fault])
            elif nan0(r.probability) >= SEVERITY_AT and r.fault in CATALOGUE:
                spec = FaultSpec(r.fault, **r.detail)
                r = dataclasses.replace(r, severity=severity_of(
                    self.model, spec, float(speed), float(rack), res, sig, com))
            done.append(r)
        return done

    def joint_posterior(self, out: Evaluation, i: int,
                        extra_log: np.ndarray | None = None) -> np.ndarray:
        """The joint posterior over (H, C) of row ``i``, flattened (n_H * n_C,)."""
        return posterior(self.net, out.mu[i:i + 1], extra_log).reshape(-1)

    def advise(self, joint: np.ndarray, *, done: Any = (), settle_at: float = SETTLE_AT
               ) -> tuple[tuple[CheckAdvice, ...], tuple[dict[str, Any], ...]]:
        """(the checks not in ``done`` ranked by expected information per minute, Heckerman's
        p/c order of them) from a joint posterior (:meth:`joint_posterior`)."""
        ranked = rank_checks(self.checks, joint, exclude=done, settle_at=settle_at)
        order = check_order(ranked)
        return tuple(a for a in ranked if a.expected_gain_bits >= MIN_GAIN_BITS), tuple(order)

    def _record(self, out: Evaluation, i: int, snap: Snapshot, *,
                observed: Mapping[str, str] | None = None, joint: np.ndarray | None = None,
                settle_at: float = SETTLE_AT) -> Diagnosis:
        kb = self.kb
        warnings = [*self.warnings, *snap.warnings]
        invalid = [ch for j, ch in enumerate(CHANNELS) if out.codes[i, j]]
        est: dict[str, np.ndarray] = {}
        if invalid and out.running[i]:          # what the model expected of them
            est = self.model.predict({k: np.array([snap.measurements.get(k, np.nan)])
                                      for k in INPUTS + CHARGE_AIR}).values
        units: tuple[UnitsMistake, ...] = ()
        if out.units[i]:
            u = int(out.units[i])
            chans = tuple(ch for ch in invalid if out.codes[i, CHANNEL_INDEX[ch]] == CODE["units"])
            shift = float(out.units_shift[i]) if MISTAKES[u] not in PRESSURE_MISTAKES else math.nan
            units = (UnitsMistake(MISTAKES[u], chans, shift),)
            warnings.append(describe_units(u, float(out.units_shift[i]), chans))
        for ch in invalid:
            if out.codes[i, CHANNEL_INDEX[ch]] == CODE["units"]:
                continue                       # said once, above
            expected = float(est[ch][0]) if ch in est else None
            warnings.append(describe(ch, int(out.codes[i, CHANNEL_INDEX[ch]]),
                                     snap.measurements.get(ch), expected))
        used = set(INPUTS) | set(kb.channels) | (set(CHARGE_AIR) if self.model.file.uses_charge_air
                                                 else set())
        unobserved = [ch for ch in snap.unobserved if ch in used] + invalid
        warnings += input_warnings(out, i, snap, self.model.file)
        if out.determinate[i] and snap.measurements:
            # a channel the knowledge base reads with no reading: never a silent normal (a
            # diagnosis from a monitor's evidence has no readings: its unobserved list says it)
            warnings += [f"{ch}: no reading: diagnosed without it" + unobserved_text(kb, ch)
                         for ch in snap.unobserved if ch in kb.channels]
        determinate = bool(out.determinate[i])
        status = STATUSES[int(out.status[i])]
        post = out.posterior[i]
        ranking = self._with_severity(self._ranked(self.faults, out.p_fault[i], post,
                                                   determinate), out, i, snap)
        sensors = [r for r in self._ranked(self.sensor_faults, out.p_sensor[i], post, determinate)
                   if determinate and r.probability >= 0.05]
        conditions = [r for r in self._ranked(self.condition_faults, out.p_condition[i],
                                              out.condition_posterior[i], determinate)
                      if determinate and r.probability >= 0.05]
        residuals, normalized, symptoms = {}, {}, {}
        for c, ch in enumerate(kb.channels):
            if np.isfinite(out.z[i, c]):
                residuals[ch] = round(float(out.residuals[i, c]), 6)
                normalized[ch] = round(float(out.z[i, c]), 4)
                symptoms[ch] = {s: round(float(out.mu[i, c, j]), 4) for j, s in enumerate(STATES)}
        unexplained = tuple(
            Unexplained(ch, "increase" if out.unexplained[i, c] > 0 else "decrease",
                        round(float(out.z[i, c]), 2))
            for c, ch in enumerate(kb.channels) if out.unexplained[i, c])
        p_mis = float(out.p_mismatch[i])
        one = self.net.max_faults == 1
        warnings += hypothesis_warnings(sensors, conditions, unexplained, mismatch=p_mis,
                                        one_fault=one)
        fault_lines: list[str] = []
        if status == "fault":
            act = activations(self.rules, out.mu[i][None])[0]
            fault_lines = why_fault(ranking[:2], kb, dict(zip(self.rules.variants, act)),
                                    symptoms)
        advice: tuple[CheckAdvice, ...] = ()
        order: tuple[dict[str, Any], ...] = ()
        concern = status in ("fault", "anomaly") or observed or any(
            r.probability >= 0.5 for r in (*sensors, *conditions))
        if joint is not None and self.kb.checks and concern:
            advice, order = self.advise(joint, done=tuple(observed or ()), settle_at=settle_at)
        expl = explanation(status, fault_lines, unexplained,
                           common_mode=float(out.common_mode[i]) if determinate else 0.0,
                           limit=self.common_mode.limit, mismatch=p_mis, one_fault=one)
        groups = self._group_probabilities(post, determinate)
        return Diagnosis(status=status, p_no_fault=float(out.p_no_fault[i]),
                         ranking=tuple(ranking), residuals=residuals, normalized=normalized,
                         symptoms=symptoms, explanation=expl,
                         unobserved=tuple(dict.fromkeys(unobserved)), warnings=tuple(warnings),
                         model={"path": self.model.file.path, "sha256": self.model.file.sha256},
                         kb={"path": kb.path, "sha256": kb.sha256}, time=snap.time,
                         engine_id=snap.engine_id,
                         check_first={f.id: f.check_first for f in kb.faults},
                         sensor_problems=tuple(sensors), conditions=tuple(conditions),
                         unexplained=unexplained, observed=dict(observed or {}),
                         next_checks=advice, check_order=order, units=units,
                         invalid={ch: REASONS[out.codes[i, CHANNEL_INDEX[ch]]] for ch in invalid},
                         groups=groups, p_mismatch=p_mis)

    def second_fault(self, top: str, post: np.ndarray) -> str | None:
        """With two faults at once in the network, the engine fault to size beside the leading
        one ``top`` from a row's posterior over the hypotheses (n_H,): the most probable member
        of the most probable ambiguity group, other than ``top``'s, whose probability (P(any
        of its faults): F4, F5 and F6 are one signature, each member's own probability a third
        of it) is at least :data:`SECOND_AT` and that varies another parameter than ``top``;
        None if there is none (or one fault at a time)."""
        if self.net.max_faults < 2 or top not in self.faults or not np.isfinite(post).all():
            return None
        pg = post @ self.group_any                      # (F,) each fault's group
        pf = post @ self.net.to_fault[:, self._engine_cols]
        best, p_best = None, SECOND_AT
        for g in dict.fromkeys(self.groups[f] for f in self.faults):
            if top in g or not all(f in CATALOGUE and sized_apart(top, f) for f in g):
                continue
            k = self.faults.index(g[0])
            if pg[k] >= p_best:
                best = max(g, key=lambda f: (pf[self.faults.index(f)], -g.index(f)))
                p_best = float(pg[k])
        return best

    def _group_probabilities(self, post: np.ndarray, determinate: bool
                             ) -> tuple[tuple[tuple[str, ...], float], ...]:
        """Each ambiguity group of the engine faults with P(any of its faults) from the
        posterior over the hypotheses (one fault at a time: the sum of theirs; with two at
        once a pair of two of them counts once), most probable first."""
        p = nan0(post) @ self.group_any if determinate else None
        out = []
        for g in dict.fromkeys(self.groups[f] for f in self.faults):
            k = self.faults.index(g[0])
            out.append((tuple(g), float(p[k]) if p is not None else float("nan")))
        out.sort(key=lambda x: -nan0(x[1]))
        return tuple(out)


def kb_variant_fault(kb: KnowledgeBase, vid: str) -> str:
    """The fault id of a variant id of the knowledge base."""
    return next(v.fault for v in kb.variants if v.id == vid)


def shared_signatures(kb: KnowledgeBase, iso: Isolability) -> tuple[str, ...]:
    """A warning for each ambiguity group that mixes an engine fault with a sensor problem or
    a change of conditions: their signatures are the same in this knowledge base (built on a
    model whose signatures collapse, e.g. one identified on data that could not fix it), so
    the diagnosis cannot tell them apart and names the engine faults' groups without them."""
    kind = {f.id: f.kind for f in kb.faults}
    out = []
    for g in iso.groups:
        kinds = {kind[f] for f in g}
        if "engine" in kinds and len(kinds) > 1:
            engine = [f for f in g if kind[f] == "engine"]
            other = [f"{f} ({kind[f]})" for f in g if kind[f] != "engine"]
            out.append(f"{kb.path or kb.name}: {', '.join(engine)} and {', '.join(other)} have "
                       "the same signature in this knowledge base and cannot be told apart; "
                       "check the model it was built from (fdi-expert signatures --model)")
    return tuple(out)


def model_mismatch(model: EngineModel, kb: KnowledgeBase) -> tuple[str, ...]:
    """A warning when the knowledge base says it was built from another model than ``model``
    (its provenance's hash): its symptom strengths come from another engine's signatures."""
    if not kb.model_sha256 or kb.model_sha256 == model.file.sha256:
        return ()
    return (f"{kb.path or kb.name}: built from the model {kb.model or '?'} (sha256 "
            f"{kb.model_sha256[:12]}...), not from {model.file.path or model.file.name} (sha256 "
            f"{model.file.sha256[:12]}...): its symptom strengths are another model's; rebuild "
            "it (fdi-expert kb build --model ...) or give the model it was built from",)


def default_kb_path() -> Path:
    return shipped(DEFAULT_KB)


def load_diagnoser(*, model: str | Path | None = None, kb: str | Path | None = None,
                   threshold: float = 0.5) -> Diagnoser:
    """A Diagnoser on the given model and knowledge base (the shipped ones by default)."""
    t = _check_threshold(threshold)
    return Diagnoser(load_engine(model), load_kb(kb if kb is not None else default_kb_path()),
                     threshold=t)
