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

from dataclasses import dataclass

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


def variant_residuals(model: EngineModel, spec: FaultSpec, engine_speed, rack_position,
                      severity=SEVERITY, speed_coupling: float = 1.0, *,
                      catalogue: Catalogue = CATALOGUE) -> dict[str, np.ndarray]:
    """Residuals of one fault variant at the given (healthy) operating points."""
    var = faults_variation([(spec, severity)], speed_coupling=speed_coupling,
                           catalogue=catalogue)
    n = np.asarray(engine_speed, dtype=float)
    x = np.asarray(rack_position, dtype=float)
    faulty = model.estimate(engine_speed=n, rack_position=x, variation=var)
    measured_speed = n * np.asarray(var.omega, dtype=float)
    # the physical model alone on both sides: the grey-box correction is the same function of
    # the measured inputs for the faulty engine and its healthy estimate
    healthy = model.estimate(engine_speed=measured_speed, rack_position=x)
    return {ch: faulty[ch] - healthy[ch] for ch in healthy}


def signature_table(model: EngineModel, *, speeds=EVALUATION_SPEEDS,
                    significance: float = SIGNIFICANCE,
                    catalogue: Catalogue = CATALOGUE) -> list[Signature]:
    """Every variant of §IV.A of the paper (of the catalogue) -> its symptom directions on
    every residual channel."""
    n = np.asarray(speeds, dtype=float)
    x = propeller_rack(model, n)
    sigma = {ch: model.file.noise[ch].std for ch in RESIDUAL_CHANNELS}
    rows = []
    for spec in catalogue.variants():
        res = variant_residuals(model, spec, n, x, catalogue=catalogue)
        symptoms, sens = {}, {}
        for ch in RESIDUAL_CHANNELS:
            z = res[ch] / sigma[ch] / (SEVERITY * 100)
            k = int(np.argmax(np.abs(z)))
            big = np.abs(z) > significance
            sign = np.sign(z[k])
            if big[k] and not np.any(big & (np.sign(z) == -sign)):
                symptoms[ch] = "+" if sign > 0 else "-"
            else:
                symptoms[ch] = "0"
            sens[ch] = float(z[k]) if symptoms[ch] != "0" else 0.0
        rows.append(Signature(spec, catalogue.describe(spec), symptoms, sens))
    return rows


def format_table(rows: list[Signature]) -> str:
    """The table as text, one row per variant, one column per channel."""
    short = {"engine_power": "Po", "fuel_filter_inlet_pressure": "Pefc",
             "pump_inlet_pressure": "Pepi", "turbine_inlet_temp_flywheel": "Tflw",
             "turbine_inlet_temp_gear": "Tdis", "fuel_filter_dp": "Pdfc",
             **{f"exhaust_temp_cyl{k}": f"T{k}" for k in range(1, 7)}}
    head = f"{'fault':5} {'variation':22} " + " ".join(f"{short[c]:>4}" for c in RESIDUAL_CHANNELS)
    lines = [head]
    for r in rows:
        lines.append(f"{r.spec.fault:5} {r.variation:22} "
                     + " ".join(f"{r.symptoms[c]:>4}" for c in RESIDUAL_CHANNELS))
    return "\n".join(lines)
