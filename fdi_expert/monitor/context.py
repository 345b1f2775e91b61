"""What every stage of the monitor reads and never changes: the diagnoser, the settings, the
channel layout, and the memories' calibration (computed once per sampling period)."""

from __future__ import annotations

import dataclasses
import threading
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..channels import CHANNEL_INDEX, ESTIMATED, INPUTS, TEMPERATURES
from ..diagnosis import Diagnoser
from ..model.uncertainty import WANDER_SHARED
from .calibration import MemoryCalibration, calibrate, membership_slopes, white_uncertainty
from .settings import MonitorSettings

SHARED_BAND = 3.0
"""The temperatures' shared part removed from their memories up to this many of the shared
wander's std (:func:`fdi_expert.monitor.memories.shared_removed`)."""


def _shared_wander(u: Any, channels: tuple[str, ...]) -> float:
    """The std (K) of the wander all the temperatures share."""
    w = [u.channels[ch].wander for ch in channels if ch in TEMPERATURES and ch in u.channels]
    return float(np.median(w)) * float(np.sqrt(max(u.wander_shared, WANDER_SHARED))) if w else 0.0


COLD_NOISE = 3.0
"""A probe reading more than this many times a single sample's healthy spread below the
estimate at a restart has cooled (:func:`fdi_expert.monitor.stages.lag`)."""


@dataclass(frozen=True, slots=True)
class Context:
    """The fixed part of one engine's monitor (shared by its stages, safe across threads).

    ``temp`` are the columns of the temperature channels, ``lag_groups`` the probes of one
    thermocouple time constant (lagged together), ``groups`` (F, F) the ambiguity-group matrix
    of the engine faults.
    """

    dx: Diagnoser
    settings: MonitorSettings
    channels: tuple[str, ...]
    temp: np.ndarray
    channel_codes: list[int]
    input_codes: list[int]
    lag_groups: list[tuple[float, Any]]
    noise: dict[str, float]
    fault_ids: np.ndarray
    fault_groups: np.ndarray
    groups: np.ndarray
    uncertainty: Any
    fast: np.ndarray            # (C,) the identified fast part (edge units)
    hf_noise: np.ndarray        # (C,) what it implies of second differences (the noise's std)
    prior_noise: np.ndarray     # (C,) the sensors' noise of the model file
    own_wander: np.ndarray      # (C,) each channel's own wander (edge units)
    shared_band: float          # how far the temperatures' shared wander moves them (K)
    # with two faults at once in the network: the faults (columns of p_fault) of each
    # ambiguity group, each with an episode of its own; () one fault at a time
    fault_sets: tuple[np.ndarray, ...] = ()
    # the thermocouples' time constants the model could not tell (lowest, highest, s): the
    # temperatures are read against the estimates through both (:func:`.stages.lag`)
    tau_band: tuple[float, float] | None = None
    # (len(temp),) with ``tau_band``: how far below its estimate (bias off) a probe reads at a
    # restart when it has cooled, :data:`COLD_NOISE` times a single sample's healthy spread
    cold_margin: np.ndarray | None = None
    # ... and per fault, the hypotheses holding any fault of its group (n_H, F): the group's
    # probability is posterior @ any_of (the faults' marginals summed would count a pair of
    # two of them twice)
    any_of: np.ndarray | None = None
    # the series checks' settings: a temperature may move as fast as the fastest probe the
    # model allows can (:func:`series_settings`)
    validation: Any = None
    _cal: dict[float, tuple[MemoryCalibration, MemoryCalibration]] = field(
        default_factory=dict, repr=False, compare=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False, compare=False)
    # small constants the per-sample stages derive from the fields above (:meth:`memo`)
    _memo: dict[Any, Any] = field(default_factory=dict, repr=False, compare=False)

    @classmethod
    def of(cls, dx: Diagnoser, settings: MonitorSettings) -> Context:
        kb = dx.kb
        channels: tuple[str, ...] = kb.channels
        temp = np.array([c for c, ch in enumerate(channels) if ch in TEMPERATURES], dtype=int)
        sensors = dx.model.file.sensors
        taus = np.array([sensors.tau_of(channels[c]) for c in temp])
        # probes of one time constant are lagged together (one group: all of them, by slice)
        tau_groups = [(float(tau), np.flatnonzero(taus == tau)) for tau in np.unique(taus)]
        lag_groups: list[tuple[float, Any]] = (
            [(tau_groups[0][0], slice(None))] if len(tau_groups) == 1 else tau_groups)
        F = len(dx.faults)
        band = sensors.thermocouple_tau_range_s if temp.size else None
        noise = {ch: dx.model.file.noise[ch].std for ch in ESTIMATED}
        u = dx.model.file.uncertainty or white_uncertainty(dx.model.file, channels)
        fast = np.array([u.channels[ch].fast for ch in channels])
        acf = [tuple(u.channels[ch].acf) + (0.0, 0.0) for ch in channels]
        rho1 = np.array([a[0] for a in acf])
        rho2 = np.array([a[1] for a in acf])
        sens = dx.model.file.sensors
        rated = dx.model.file.rated.engine_power
        prior = np.array([sens.noise_std.get(ch, 0.0) + (sens.power_noise_rel * 0.5 * rated
                                                         if ch == "engine_power" else 0.0)
                          for ch in channels])
        prior_noise = np.where(prior > 0, prior, fast)
        return cls(
            dx=dx, settings=settings, channels=channels, temp=temp,
            channel_codes=[CHANNEL_INDEX[ch] for ch in channels],
            input_codes=[CHANNEL_INDEX[ch] for ch in INPUTS], lag_groups=lag_groups,
            noise=noise,
            fault_ids=np.array(dx.faults, dtype=object),
            fault_groups=np.array([" ".join(dx.groups[f]) for f in dx.faults], dtype=object),
            groups=np.array([[g in dx.groups[f] for g in dx.faults] for f in dx.faults],
                            dtype=float).reshape(F, F),
            fault_sets=tuple(np.array([dx.faults.index(g) for g in grp], dtype=int)
                             for grp in dict.fromkeys(dx.groups[f] for f in dx.faults))
            if dx.net.max_faults > 1 else (),
            any_of=dx.group_any if dx.net.max_faults > 1 and dx.faults else None,
            uncertainty=u, fast=fast,
            hf_noise=fast * np.sqrt(np.maximum((6.0 - 8.0 * rho1 + 2.0 * rho2) / 6.0, 0.1)),
            prior_noise=prior_noise,
            own_wander=np.array([u.own_wander(ch) for ch in channels]),
            shared_band=SHARED_BAND * _shared_wander(u, channels),
            tau_band=band,
            validation=series_settings(float(min(band[0] if band else np.inf,
                                                 taus.min() if taus.size else np.inf))),
            cold_margin=None if band is None else COLD_NOISE * np.array(
                [max(noise[channels[c]], prior_noise[c]) for c in temp]))

    def slopes(self, period_s: float) -> np.ndarray:
        """(C,) the slope of each channel's memberships at a sampling period
        (:func:`.calibration.membership_slopes`, computed once per period)."""
        return self.memo(("slopes", round(float(period_s), 9)), lambda: membership_slopes(
            float(self.dx.kb.membership["slope"]), self.settings.white_slope,
            self.calibration(period_s)))

    def memo(self, key: Any, make: Any) -> Any:
        """``make()``, computed once per ``key`` (a constant of this context that a stage would
        otherwise rebuild at every sample; two threads may both compute it, to the same
        value)."""
        got = self._memo.get(key)
        if got is None:
            got = self._memo[key] = make()
        return got

    def calibration(self, period_s: float) -> tuple[MemoryCalibration, MemoryCalibration]:
        """The (fast, slow) memory calibrations at a sampling period (computed once each)."""
        key = round(float(period_s), 9)
        got = self._cal.get(key)                  # computed already: no lock needed to read
        if got is not None:
            return got
        with self._lock:
            if key not in self._cal:
                self._cal[key] = tuple(calibrate(self.uncertainty, self.channels,  # type: ignore[assignment]
                                                 memory_s=m, period_s=key)
                                       for m in self.settings.memories_s)
            return self._cal[key]


PROBE_STEP_K = 400.0
"""The largest difference between an exhaust probe and the gas it reads (one cooled to about
100 °C in a stop, in a 500 °C exhaust once the engine runs)."""


def series_settings(tau_fast: float) -> Any:
    """The series checks' settings (:class:`fdi_expert.validation.ValidationSettings`) for
    probes whose fastest time constant is ``tau_fast`` (s): a temperature's jump is a spike
    beyond the default's 60 K/s or what such a probe does across :data:`PROBE_STEP_K`,
    whichever is higher (a 5 s probe reheating after a stop moves 65-80 K in its first
    second; a model that allows 5 s probes read that as a sensor problem)."""
    from ..validation import ValidationSettings
    s = ValidationSettings()
    if not np.isfinite(tau_fast) or tau_fast <= 0:
        return s
    fast = PROBE_STEP_K / tau_fast
    rates = tuple((ch, max(r, fast) if ch in TEMPERATURES else r) for ch, r in s.max_rate)
    return dataclasses.replace(s, max_rate=rates) if rates != s.max_rate else s


def monitor_slopes(dx: Diagnoser, time: Any = None, settings: MonitorSettings | None = None
                   ) -> dict[str, float]:
    """The memberships' slope of each channel as a monitor with ``settings`` (the defaults)
    reads its evidence (:func:`.calibration.membership_slopes`), at the sampling period of
    ``time`` (the period the monitor takes from its first steps; 1 s without), so that a
    results row can be diagnosed again as the monitor did
    (:meth:`fdi_expert.diagnosis.Diagnoser.assess_evidence`: ``troubleshoot --results``, the
    report). Settings a results file does not record (a run with another ``white_slope`` or
    ``period_s``) are not known here."""
    from .stages import PERIOD_SAMPLES, period_of
    S = settings or MonitorSettings()
    period = 1.0 if S.period_s is None else float(S.period_s)
    if time is not None and S.period_s is None:
        steps = np.diff(np.asarray(time[:PERIOD_SAMPLES + 1], dtype=float))
        steps = steps[np.isfinite(steps) & (steps > 0)]
        if steps.size:                  # the period the monitor settles on, from the same steps
            period = period_of(tuple(float(x) for x in steps[:PERIOD_SAMPLES]))
    ctx = Context.of(dx, S)
    return {ch: float(s) for ch, s in zip(ctx.channels, ctx.slopes(period))}
