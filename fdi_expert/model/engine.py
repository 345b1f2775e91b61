"""The model at the edge: channel ids and edge units in, channel ids and edge units out.

:meth:`EngineModel.predict` is what diagnosis uses: the physical estimate of eq. (1)-(14) at the
measured speed and rack (and charge air, when the model was identified with it), plus the
grey-box correction faded by the distance outside the identified envelope.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..arrays import nan0
from ..channels import CHARGE_AIR, ESTIMATED, EXHAUST, P_AMBIENT_BAR, TURBINES, from_si, to_si
from .equations import HEALTHY, Constants, Outputs, Variation, evaluate
from .modelfile import ModelFile


def outputs_to_channels(out: Outputs) -> dict[str, np.ndarray]:
    """SI model outputs -> {channel id: array in edge units}, fuel_filter_dp included."""
    res = {
        "engine_power": from_si("engine_power", out.Po_eng),
        "fuel_filter_inlet_pressure": from_si("fuel_filter_inlet_pressure", out.P_efc),
        "pump_inlet_pressure": from_si("pump_inlet_pressure", out.P_epi),
    }
    T = from_si(EXHAUST[0], out.T)               # the eight temperatures (°C) converted at once
    for k, ch in enumerate(EXHAUST + TURBINES):
        res[ch] = T[..., k]
    res["fuel_filter_dp"] = from_si("fuel_filter_dp", out.P_dfc)
    return res


@dataclass(frozen=True, slots=True)
class Prediction:
    """The corrected estimate of every estimated channel (and fuel_filter_dp), shape (n,) each.

    ``distance``: how far outside the identified envelope each point is (fade scales, 0
    inside); ``charge_air_fallback``: rows where the model, identified with charge air, had to
    use its fallback (boost map and mean temperature) because the channels were not logged;
    ``extrapolation``: per channel, for points outside the envelope (0 inside), the change the
    model predicts between the nearest point of the envelope and the point itself (trusted to
    no better than its own size beyond what the model was identified on) together with the
    part of the correction that fades out there; ``data_distance``:
    the distance to the nearest healthy data the model was identified on (fade scales; None
    for a model file without that record).
    """

    values: dict[str, np.ndarray]
    distance: np.ndarray
    charge_air_fallback: np.ndarray
    extrapolation: dict[str, np.ndarray] = field(default_factory=dict)
    data_distance: np.ndarray | None = None     # to the nearest healthy data (fade scales)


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

    def charge_air(self, data: Mapping[str, Any]) -> tuple[dict[str, np.ndarray] | None,
                                                         np.ndarray]:
        """The charge air the model uses at each row (edge units) and where it fell back.

        A model identified without charge air uses its constants (None). One identified with
        it uses the measured values where both are finite, elsewhere its fallback.
        """
        n = np.shape(data["engine_speed"])
        if not self.file.uses_charge_air:
            return None, np.zeros(n, dtype=bool)
        fb = self.file.charge_air
        assert fb is not None
        p = np.asarray(data.get("charge_air_pressure", np.full(n, np.nan)), dtype=float)
        T = np.asarray(data.get("charge_air_temp", np.full(n, np.nan)), dtype=float)
        p, T = np.broadcast_to(p, n), np.broadcast_to(T, n)
        missing = ~(np.isfinite(p) & np.isfinite(T))
        if missing.any():
            p_fb = fb.pressure({"engine_speed": np.asarray(data["engine_speed"], dtype=float),
                                "rack_position": np.asarray(data["rack_position"], dtype=float)})
            p = np.where(missing, p_fb, p)
            T = np.where(missing, fb.temp, T)
        return {"charge_air_pressure": p, "charge_air_temp": T}, missing

    def evaluate_si(self, engine_speed: Any, rack_position: Any,
                    variation: Variation = HEALTHY, *,
                    charge_air: Mapping[str, np.ndarray] | None = None) -> Outputs:
        omega = to_si("engine_speed", np.asarray(engine_speed, dtype=float))
        x = to_si("rack_position", np.asarray(rack_position, dtype=float))
        if charge_air is None:
            return evaluate(self.file.constants, omega, x, variation)
        p_a = (np.asarray(charge_air["charge_air_pressure"], dtype=float) + P_AMBIENT_BAR) * 1e5
        T_a = to_si("charge_air_temp", np.asarray(charge_air["charge_air_temp"], dtype=float))
        return evaluate(self.file.constants, omega, x, variation, p_a=p_a, T_a=T_a)

    def estimate(self, *, engine_speed: Any, rack_position: Any,
                 variation: Variation = HEALTHY,
                 charge_air: Mapping[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
        """The physical estimates (no correction) of every estimated channel and
        fuel_filter_dp, edge units, shape (n,)."""
        return outputs_to_channels(self.evaluate_si(engine_speed, rack_position, variation,
                                                    charge_air=charge_air))

    def predict(self, data: Mapping[str, Any]) -> Prediction:
        """Corrected estimates at the measured inputs (``data``: channel -> (n,) arrays with at
        least engine_speed and rack_position; finite there)."""
        speed = np.asarray(data["engine_speed"], dtype=float)
        rack = np.asarray(data["rack_position"], dtype=float)
        ca, fallback = self.charge_air(data)
        values = self.estimate(engine_speed=speed, rack_position=rack, charge_air=ca)
        features: dict[str, np.ndarray] = {"engine_speed": speed, "rack_position": rack}
        if ca is not None:
            features.update(ca)
        rng = self.file.operating_range
        distance = rng.distance(features)
        corr = self.file.correction
        if corr is not None:
            for ch, c in corr.apply(features, distance).items():
                values[ch] = values[ch] + c
            if "fuel_filter_inlet_pressure" in corr.channels or "pump_inlet_pressure" in corr.channels:
                values["fuel_filter_dp"] = (values["fuel_filter_inlet_pressure"]
                                            - values["pump_inlet_pressure"])
        extrapolation: dict[str, np.ndarray] = {}
        outside = np.flatnonzero(nan0(distance) > 0)
        if outside.size:
            # beyond the envelope the model's own extrapolated change is not trusted to better
            # than its size (a lower-load combustion or boost law of its own is not seen in
            # the data), and the faded part of the correction is not known to hold
            near = rng.clamp({k: np.asarray(v)[outside] for k, v in features.items()})
            here_f = {k: np.asarray(v)[outside] for k, v in features.items()}
            ca_near = {ch: near[ch] for ch in CHARGE_AIR} if ca is not None else None
            at_edge = self.estimate(engine_speed=near["engine_speed"],
                                    rack_position=near["rack_position"], charge_air=ca_near)
            here = self.estimate(engine_speed=speed[outside], rack_position=rack[outside],
                                 charge_air=None if ca is None else
                                 {ch: ca[ch][outside] for ch in CHARGE_AIR})
            faded: dict[str, np.ndarray] = {}
            if corr is not None:
                full = corr.apply(near, np.zeros(outside.size))
                applied = corr.apply(here_f, distance[outside])
                faded = {ch: full[ch] - applied[ch] for ch in full}
            for ch in ESTIMATED:
                e = np.zeros(speed.shape)
                e[outside] = np.hypot(here[ch] - at_edge[ch], faded.get(ch, 0.0))
                extrapolation[ch] = e
        sup = self.file.support
        delta = sup.distance(features) if sup is not None else None
        return Prediction(values, distance, fallback, extrapolation, delta)

    def residuals(self, data: Mapping[str, Any]) -> dict[str, np.ndarray]:
        """Residuals measured − corrected estimate at the measured inputs, edge units, (n,).

        ``data`` maps channel ids to arrays; a channel that is absent gives no residual, a NaN
        gives a NaN residual. fuel_filter_dp is derived from the two pressures.
        """
        est = self.predict(data).values
        out: dict[str, np.ndarray] = {}
        for ch in ESTIMATED:
            if ch in data:
                out[ch] = np.asarray(data[ch], dtype=float) - est[ch]
        if "fuel_filter_inlet_pressure" in data and "pump_inlet_pressure" in data:
            dp = (np.asarray(data["fuel_filter_inlet_pressure"], dtype=float)
                  - np.asarray(data["pump_inlet_pressure"], dtype=float))
            out["fuel_filter_dp"] = dp - est["fuel_filter_dp"]
        return out


__all__ = ["CHARGE_AIR", "EngineModel", "Prediction", "outputs_to_channels"]
