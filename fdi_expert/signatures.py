"""Parameter variations (eq. 15-22) -> symptom directions: the paper's Table I, computed.

A symptom is the sign of a residual: the faulty engine's output minus the healthy model's
estimate *at the same measured inputs* (speed and rack as the sensors read them, so the speed
change that eq. 17 and 20 attach to F1 and F2/LHV cancels). Each variant is evaluated at the
operating points of :data:`EVALUATION_SPEEDS` on the propeller law.

Significance threshold: a channel shows a symptom when, at some evaluation point, the residual of
the 1 % variation exceeds :data:`SIGNIFICANCE` times the channel's healthy residual standard
deviation (the model file's ``noise``), and no evaluation point shows a significant residual of
the opposite sign. The sign is that of the largest normalised residual; its value (per 1 %) is
reported as ``sensitivity``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from .channels import RESIDUAL_CHANNELS
from .faults import CATALOGUE, Catalogue, FaultSpec
from .model.engine import EngineModel
from .model.faults import faults_variation
from .model.simulate import propeller_rack

EVALUATION_SPEEDS: tuple[float, ...] = (1000.0, 1200.0, 1400.0, 1600.0, 1800.0)
"""Engine speeds (rpm) on the propeller law at which the variations are evaluated."""
SIGNIFICANCE = 0.01
"""A 1 % variation must move a channel by 1 % of its healthy residual sigma to count."""
SEVERITY = 0.01
"""The paper's variation: 1 %."""


@dataclass(frozen=True, slots=True)
class Signature:
    """One row of the signature table."""

    spec: FaultSpec
    variation: str
    symptoms: dict[str, str]          # channel -> "+", "-" or "0"
    sensitivity: dict[str, float]     # channel -> residual / sigma per 1 % (largest point)

    def to_dict(self) -> dict:
        return {"fault": self.spec.fault, "detail": self.spec.detail(),
                "variation": self.variation, "symptoms": dict(self.symptoms),
                "sensitivity": {k: round(v, 6) for k, v in self.sensitivity.items()}}


def variant_residuals(model: EngineModel, spec: FaultSpec | tuple[FaultSpec, ...],
                      engine_speed, rack_position, severity=SEVERITY,
                      speed_coupling: float = 1.0, *,
                      catalogue: Catalogue = CATALOGUE) -> dict[str, np.ndarray]:
    """Residuals of one fault variant (or of several variants present together, each at
    ``severity``: their parameter variations applied at once, eq. 15-22) at the given (healthy)
    operating points."""
    specs = spec if isinstance(spec, tuple) else (spec,)
    var = faults_variation([(s, severity) for s in specs], speed_coupling=speed_coupling,
                           catalogue=catalogue)
    n = np.asarray(engine_speed, dtype=float)
    x = np.asarray(rack_position, dtype=float)
    faulty = model.estimate(engine_speed=n, rack_position=x, variation=var)
    measured_speed = n * np.asarray(var.omega, dtype=float)
    # the physical model alone on both sides: the grey-box correction is the same function of
    # the measured inputs for the faulty engine and its healthy estimate
    healthy = model.estimate(engine_speed=measured_speed, rack_position=x)
    return {ch: faulty[ch] - healthy[ch] for ch in healthy}


def _sized(text: str, severity: float) -> str:
    """A variant's description (the paper's 1 %) at ``severity``."""
    return re.sub(r"(?<![\d.])1 %", f"{severity * 100:g} %", text)


OPPOSITE_SHARE = 0.25
"""A point where a variation moves a channel the other way makes its direction ambiguous (no
symptom) where it moves it by at least this share of the largest response, or
(:data:`OPPOSITE_SHOWN_Z`) by enough to show the other way at a fault of a few percent."""
OPPOSITE_SHOWN_Z = 1.5
OPPOSITE_AT_PERCENT = 5.0
"""... or where a fault of ``OPPOSITE_AT_PERCENT`` (the severity the knowledge base's strengths
refer to) would move it the other way by ``OPPOSITE_SHOWN_Z`` sigma (the shipped expert
layer's symptom threshold): a channel at 10, 6, 2, -1, -2.4 sigma per 1 % over the speeds
would read -12 sigma at 1800 rpm under a 5 % fault, however small a share of the 10 that is.
On the 60 distinct models of the campaigns and the shipped one (five seeds, every truth, shape
and charge-air choice) the largest response the other way a symptom keeps is 0.27 sigma at
5 %: none of their tables depends on this bound."""


def _symptoms(res: dict[str, np.ndarray], sigma: dict[str, float], severity: float,
              significance: float) -> tuple[dict[str, str], dict[str, float]]:
    """Symptom directions and sensitivities (residual / sigma per 1 % at the largest point).

    A channel the variation moves the other way at some speed has no symptom where that
    response is significant and at least :data:`OPPOSITE_SHARE` of the largest: a response
    that flattens out at the edge of the speed range and crosses zero there by a few
    hundredths of the largest (more fuel in a cylinder heating its exhaust by 11 K per 1 % at
    1000 rpm and cooling it by 0.2 K at 1800 rpm, an identified model's eq. 10 at the top of
    its range) keeps its direction; before, it cost the injector fault its own cylinder. One
    that a fault of a few percent would show the other way (:data:`OPPOSITE_SHOWN_Z`) has none,
    whatever its share."""
    symptoms, sens = {}, {}
    for ch in RESIDUAL_CHANNELS:
        z = res[ch] / sigma[ch] / (severity * 100)
        k = int(np.argmax(np.abs(z)))
        big = np.abs(z) > max(significance, min(OPPOSITE_SHARE * abs(float(z[k])),
                                                OPPOSITE_SHOWN_Z / OPPOSITE_AT_PERCENT))
        sign = np.sign(z[k])
        if abs(z[k]) > significance and not np.any(big & (np.sign(z) == -sign)):
            symptoms[ch] = "+" if sign > 0 else "-"
        else:
            symptoms[ch] = "0"
        sens[ch] = float(z[k]) if symptoms[ch] != "0" else 0.0
    return symptoms, sens


def _evaluation_points(model: EngineModel, speeds: Any) -> tuple[np.ndarray, np.ndarray]:
    """The speeds (and their propeller-law racks) a signature is read at: those inside the
    model's operating range, as the diagnosis decides rows (with its margins), where at least
    two are and one is inside without them; else as many points spread over its own speed
    range; else all of them. Outside
    its range an identified model extrapolates, and there it can answer anything: a model of
    the campaign's never-seen engine identified without the charge-air channels gave the
    temperatures 4e7 sigma per 1 % of a lower heating value at 1000 rpm, below its data,
    which made their symptom "0" (the rows there are indeterminate: no diagnosis reads
    them)."""
    rng = model.file.operating_range
    n = np.asarray(speeds, dtype=float)
    for cand in (n, np.linspace(*rng.engine_speed, n.size)):
        # a model identified over a narrow band of speed, with none of the speeds inside it
        # but within the margins: points spread over its own range
        x = propeller_rack(model, cand)
        ok = rng.inside(cand, x)
        if ok.sum() >= 2 and rng.inside(cand, x, margin_rpm=0.0, margin_rack=0.0).any():
            return cand[ok], x[ok]
    return n, propeller_rack(model, n)


def signature_table(model: EngineModel, *, speeds=EVALUATION_SPEEDS,
                    significance: float = SIGNIFICANCE, severity: float = SEVERITY,
                    catalogue: Catalogue = CATALOGUE) -> list[Signature]:
    """Every variant of §IV.A of the paper (of the catalogue) -> its symptom directions on
    every residual channel, for a variation of ``severity`` (the paper's 1 %)."""
    n, x = _evaluation_points(model, speeds)
    sigma = {ch: model.file.noise[ch].std for ch in RESIDUAL_CHANNELS}
    rows = []
    for spec in catalogue.variants():
        res = variant_residuals(model, spec, n, x, severity, catalogue=catalogue)
        symptoms, sens = _symptoms(res, sigma, severity, significance)
        rows.append(Signature(spec, _sized(catalogue.describe(spec), severity), symptoms, sens))
    return rows


@dataclass(frozen=True, slots=True)
class PairSignature:
    """One row of the two-fault table: both variants present at once, simulated together."""

    specs: tuple[FaultSpec, FaultSpec]
    variation: str
    symptoms: dict[str, str]          # channel -> "+", "-" or "0", the pair simulated together
    sensitivity: dict[str, float]     # channel -> residual / sigma per 1 % of each
    added: dict[str, str]             # channel -> the sign of the two single residuals added
    interaction: float                # largest |pair - (a + b)| / sigma over channels, points

    def to_dict(self) -> dict:
        return {"faults": [s.fault for s in self.specs],
                "details": [s.detail() for s in self.specs], "variation": self.variation,
                "symptoms": dict(self.symptoms),
                "sensitivity": {k: round(v, 6) for k, v in self.sensitivity.items()},
                "added": dict(self.added),
                "differs_from_added": [c for c in RESIDUAL_CHANNELS
                                       if self.symptoms[c] != self.added[c]],
                "interaction_sigma": round(self.interaction, 6)}


def parse_pairs(text: str, catalogue: Catalogue = CATALOGUE) -> tuple[tuple[str, str], ...]:
    """``"F3+F1,F3+F6"`` -> (("F3", "F1"), ("F3", "F6")); ``"all"``: every pair of faults.
    A ValueError names what is wrong."""
    faults = [k.id for k in catalogue.diagnosable]
    if text.strip().lower() == "all":
        return tuple((a, b) for i, a in enumerate(faults) for b in faults[i + 1:])
    out: list[tuple[str, str]] = []
    for part in text.split(","):
        ab = [p.strip() for p in part.split("+")]
        if len(ab) != 2 or not all(ab):
            raise ValueError(f"{part.strip()!r}: expected two faults joined by '+', e.g. "
                             "F3+F1, or 'all'")
        for f in ab:
            if f not in faults:
                raise ValueError(f"{f!r}: expected one of {', '.join(faults)}")
        if ab[0] == ab[1]:
            raise ValueError(f"{part.strip()!r}: expected two different faults")
        if (ab[0], ab[1]) not in out and (ab[1], ab[0]) not in out:
            out.append((ab[0], ab[1]))
    return tuple(out)


def pair_signature_table(model: EngineModel, pairs: tuple[tuple[str, str], ...], *,
                         speeds=EVALUATION_SPEEDS, significance: float = SIGNIFICANCE,
                         severity: float = SEVERITY,
                         catalogue: Catalogue = CATALOGUE) -> list[PairSignature]:
    """The symptoms of two faults present together, every variant of the one with every
    variant of the other, each at ``severity``: the two parameter variations applied at once
    in the model (eq. 15-22 together), beside the signs the two single residuals give when
    added (what adding two rows of Table I would say). ``interaction`` is how far the pair's
    residual is from that sum, in sigmas."""
    n, x = _evaluation_points(model, speeds)
    sigma = {ch: model.file.noise[ch].std for ch in RESIDUAL_CHANNELS}
    by_fault: dict[str, list[FaultSpec]] = {}
    for spec in catalogue.variants():
        by_fault.setdefault(spec.fault, []).append(spec)
    single = {spec: variant_residuals(model, spec, n, x, severity, catalogue=catalogue)
              for specs in by_fault.values() for spec in specs}
    rows = []
    for fa, fb in pairs:
        for a in by_fault.get(fa, []):
            for b in by_fault.get(fb, []):
                res = variant_residuals(model, (a, b), n, x, severity, catalogue=catalogue)
                symptoms, sens = _symptoms(res, sigma, severity, significance)
                add = {ch: single[a][ch] + single[b][ch] for ch in RESIDUAL_CHANNELS}
                added, _ = _symptoms(add, sigma, severity, significance)
                inter = max(float(np.max(np.abs(res[ch] - add[ch]))) / sigma[ch]
                            for ch in RESIDUAL_CHANNELS)
                text = f"{catalogue.describe(a)} & {catalogue.describe(b)}"
                rows.append(PairSignature((a, b), _sized(text, severity), symptoms, sens,
                                          added, inter))
    return rows


_SHORT = {"engine_power": "Po", "fuel_filter_inlet_pressure": "Pefc",
          "pump_inlet_pressure": "Pepi", "turbine_inlet_temp_flywheel": "Tflw",
          "turbine_inlet_temp_gear": "Tdis", "fuel_filter_dp": "Pdfc",
          **{f"exhaust_temp_cyl{k}": f"T{k}" for k in range(1, 7)}}


def format_table(rows: list[Signature]) -> str:
    """The table as text, one row per variant, one column per channel."""
    head = f"{'fault':5} {'variation':22} " + " ".join(f"{_SHORT[c]:>4}" for c in RESIDUAL_CHANNELS)
    lines = [head]
    for r in rows:
        lines.append(f"{r.spec.fault:5} {r.variation:22} "
                     + " ".join(f"{r.symptoms[c]:>4}" for c in RESIDUAL_CHANNELS))
    return "\n".join(lines)


def format_pair_table(rows: list[PairSignature]) -> str:
    """The two-fault table as text: one row per pair of variants; a sign in brackets is where
    the pair simulated together differs from its two single rows added; the last column is
    the interaction in sigmas."""
    width = max([len(r.variation) for r in rows] + [9])
    head = (f"{'faults':6} {'variation':{width}} "
            + " ".join(f"{_SHORT[c]:>4}" for c in RESIDUAL_CHANNELS) + "  inter")
    lines = [head]
    for r in rows:
        cells = [r.symptoms[c] if r.symptoms[c] == r.added[c] else f"({r.symptoms[c]})"
                 for c in RESIDUAL_CHANNELS]
        lines.append(f"{r.specs[0].fault + '+' + r.specs[1].fault:6} {r.variation:{width}} "
                     + " ".join(f"{c:>4}" for c in cells) + f"  {r.interaction:5.2f}")
    return "\n".join(lines)
