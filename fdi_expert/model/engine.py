"""The model at the edge: channel ids and edge units in, channel ids and edge units out."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..channels import ESTIMATED, EXHAUST, TURBINES, from_si, to_si
from .equations import HEALTHY, Constants, Outputs, Variation, evaluate
from .modelfile import ModelFile


def outputs_to_channels(out: Outputs) -> dict[str, np.ndarray]:
    """SI model outputs -> {channel id: array in edge units}, fuel_filter_dp included."""
    res = {
        "engine_power": from_si("engine_power", out.Po_eng),
        "fuel_filter_inlet_pressure": from_si("fuel_filter_inlet_pressure", out.P_efc),
        "pump_inlet_pressure": from_si("pump_inlet_pressure", out.P_epi),
    }
    for k, ch in enumerate(EXHAUST + TURBINES):
        res[ch] = from_si(ch, out.T[..., k])
    res["fuel_filter_dp"] = from_si("fuel_filter_dp", out.P_dfc)
    return res


@dataclass(frozen=True, slots=True)
class EngineModel:
    """A model file ready to evaluate.

    >>> from fdi_expert.model import load_default_model
    >>> m = load_default_model()
    >>> est = m.estimate(engine_speed=[1800.0], rack_position=[89.0])
    >>> 300 < float(est["engine_power"][0]) < 360
    True
    """

    file: ModelFile

    @property
    def constants(self) -> Constants:
        return self.file.constants

    def evaluate_si(self, engine_speed, rack_position, variation: Variation = HEALTHY) -> Outputs:
        omega = to_si("engine_speed", np.asarray(engine_speed, dtype=float))
        x = to_si("rack_position", np.asarray(rack_position, dtype=float))
        return evaluate(self.file.constants, omega, x, variation)

    def estimate(self, *, engine_speed, rack_position,
                 variation: Variation = HEALTHY) -> dict[str, np.ndarray]:
        """Estimates of every estimated channel and fuel_filter_dp, edge units, shape (n,)."""
        return outputs_to_channels(self.evaluate_si(engine_speed, rack_position, variation))

    def residuals(self, data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Residuals measured − estimated at the measured inputs, edge units, shape (n,).

        ``data`` maps channel ids to arrays; a channel that is absent gives no residual, a NaN
        gives a NaN residual. fuel_filter_dp is derived from the two pressures.
        """
        est = self.estimate(engine_speed=data["engine_speed"], rack_position=data["rack_position"])
        out: dict[str, np.ndarray] = {}
        for ch in ESTIMATED:
            if ch in data:
                out[ch] = np.asarray(data[ch], dtype=float) - est[ch]
        if "fuel_filter_inlet_pressure" in data and "pump_inlet_pressure" in data:
            dp = (np.asarray(data["fuel_filter_inlet_pressure"], dtype=float)
                  - np.asarray(data["pump_inlet_pressure"], dtype=float))
            out["fuel_filter_dp"] = dp - est["fuel_filter_dp"]
        return out
