"""Diagnosis over time: persistence, transient suppression, hysteresis, episodes.

Per row of a series (all arrays, no per-row Python except the hysteresis scan):

1. validation as for snapshots; residuals at the measured speed and rack, with the model's
   temperature estimates passed through the thermocouple lag (``sensors.temperature_tau_s``)
   so that load changes do not show up as temperature residuals; a gap in the data (a step
   of more than ``gap_factor`` sampling periods) restarts the lag and the memories;
2. z = (r - bias) / sigma, clipped to +-``clip_z`` (one wild sample cannot raise an alarm on
   its own), then two EWMAs per channel (a fast memory for rough faults, a slow one for soft), ``y_t = (1 - lambda) y_(t-1) + lambda z_t``,
   frozen (not updated) while speed or rack change fast and for ``hold_off_s`` after, and while
   a channel is unobserved: a small persistent fault that one noisy sample hides builds up,
   a transient does not;
3. the EWMA is normalised by its own healthy spread and its healthy common mode removed, both
   measured once per model on a seeded healthy simulation of that model (calibration); then
   scaled so that ``alarm_sigma`` (default 5) healthy-EWMA standard deviations fall on the
   knowledge base's ``threshold_z``; per channel and row the memory with the larger deviation
   is the evidence. A snapshot is one decision; a day at 1 Hz is thousands of
   EWMA windows per channel, so the monitor asks for more sigmas before a symptom counts;
4. memberships and posteriors as for snapshots;
5. status with hysteresis: ``fault`` after ``on_s`` seconds with p_no_fault below the
   threshold, back to ``normal`` after ``off_s`` seconds above ``off_threshold``;
   ``indeterminate`` where no residual can be formed;
6. episodes: each stretch of ``fault`` with its start, end, leading fault and peak probability.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np


from .channels import TEMPERATURES
from .diagnosis import Diagnoser
from .filters import transient_rows
from .model.simulate import Scenario, first_order_lag, propeller_rack, simulate
from .residuals import CommonMode

if TYPE_CHECKING:
    import pandas as pd


@dataclass(frozen=True, slots=True)
class MonitorSettings:
    """How evidence accumulates over time. Times are seconds of the series' own time, so the
    same settings hold at 1 Hz and at 10 Hz (the EWMA weight is 1 - exp(-dt / memory))."""

    memories_s: tuple[float, ...] = (20.0, 100.0)   # a fast and a slow memory
    off_threshold: float = 0.8         # p_no_fault above this for off_s ends an episode
    on_s: float = 10.0                 # p_no_fault below the threshold this long raises one
    off_s: float = 30.0
    rack_rate: float = 0.3             # %/s, on a 10 s moving average: above it, a transient
    speed_rate: float = 3.0            # rpm/s, likewise
    hold_off_s: float = 30.0           # after a transient (about 3 thermocouple time constants)
    gap_factor: float = 5.0            # a time step above this many periods is a restart
    alarm_sigma: float = 4.0          # healthy-EWMA sigmas that map onto the KB's threshold_z
    clip_z: float = 4.0                # a single sample moves the EWMA by at most lambda x this
    calibration_seed: int = 20261212


@dataclass(frozen=True, slots=True)
class Episode:
    start: float
    end: float | None                  # None: still open at the end of the series
    fault: str
    group: tuple[str, ...]
    peak_probability: float            # of the fault's ambiguity group (the fault if alone)
    detail: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"start": self.start, "end": self.end, "fault": self.fault,
                "group": list(self.group), "peak_probability": self.peak_probability,
                "detail": dict(self.detail)}


@dataclass(frozen=True, slots=True)
class MonitorResult:
    """Arrays of shape (n,) or (n, k), one row per input row."""

    time: np.ndarray
    status: np.ndarray                 # "fault" | "normal" | "indeterminate"
    p_no_fault: np.ndarray
    p_fault: np.ndarray                # (n, n_faults) engine faults
    p_sensor: np.ndarray               # (n, n_sensor_faults) sensor-fault hypotheses
    faults: tuple[str, ...]
    top_fault: np.ndarray              # "" where status is not fault
    transient: np.ndarray
    evidence: np.ndarray               # (n, n_channels) normalised accumulated residuals z*
    channels: tuple[str, ...]
    episodes: tuple[Episode, ...]
    warnings: tuple[str, ...]
    sensor_faults: tuple[str, ...] = ()

    def to_frame(self) -> pd.DataFrame:
        import pandas as pd
        cols = {"time": self.time, "status": self.status, "p_no_fault": self.p_no_fault}
        for k, f in enumerate(self.faults):
            cols[f"p_{f}"] = self.p_fault[:, k]
        cols["top_fault"] = self.top_fault
        for k, f in enumerate(self.sensor_faults):
            cols[f"p_{f}"] = self.p_sensor[:, k]
        cols["transient"] = self.transient.astype(int)
        for c, ch in enumerate(self.channels):
            cols[f"z_{ch}"] = self.evidence[:, c]
        return pd.DataFrame(cols)


def transients(time: np.ndarray, speed: np.ndarray, rack: np.ndarray,
               s: MonitorSettings) -> np.ndarray:
    """Rows where speed or rack change fast, and the hold-off after them, shape (n,) bool."""
    return transient_rows(time, speed, rack, speed_rate=s.speed_rate, rack_rate=s.rack_rate,
                          hold_off_s=s.hold_off_s)


def ewma_frozen(z: np.ndarray, frozen: np.ndarray, lam: float, *,
                restart: np.ndarray | None = None) -> np.ndarray:
    """EWMA down the rows of z (n, C), not updated where ``frozen`` (n,) or z is NaN.

    Each run of updatable rows is smoothed from the state the previous run left (0 after a
    row marked in ``restart``); frozen rows carry the last value (the evidence holds); rows
    where z is NaN (and not frozen) are NaN.
    """
    from .filters import smooth

    n, C = z.shape
    out = np.full((n, C), np.nan)
    for c in range(C):
        upd = ~frozen & np.isfinite(z[:, c])
        idx = np.flatnonzero(upd)
        if idx.size == 0:
            continue
        y_col = np.full(n, np.nan)
        state, prev_end = 0.0, -1
        restarts = np.flatnonzero(restart) if restart is not None else np.zeros(0, int)
        cut = np.diff(idx) > 1
        if restart is not None:
            cut |= restart[idx[1:]]                      # a restart also ends a run
        for run in np.split(idx, np.flatnonzero(cut) + 1):
            if prev_end >= 0 and np.any((restarts > prev_end) & (restarts <= run[0])):
                state = 0.0
            prev_end = int(run[-1])
            y = smooth(z[run, c], alpha=lam, initial=state)
            y_col[run] = y
            state = float(y[-1])
        pos = np.maximum.accumulate(np.where(np.isfinite(y_col), np.arange(n), -1))
        carried = np.where(pos >= 0, y_col[np.maximum(pos, 0)], np.nan)
        out[:, c] = np.where(np.isfinite(z[:, c]) | frozen, carried, np.nan)
    return out


class Monitor:
    """A diagnoser plus the persistence layer; calibrated once per sampling period (the first
    series at a new period pays about 50 ms), safe to share between threads."""

    def __init__(self, dx: Diagnoser, settings: MonitorSettings | None = None):
        self.dx = dx
        self.settings = settings or MonitorSettings()
        self._temp_cols = [c for c, ch in enumerate(dx.kb.channels) if ch in TEMPERATURES]
        self._calibrations: dict[float, list[tuple[np.ndarray, CommonMode]]] = {}
        self._lock = threading.Lock()
        self.calibration_for(1.0)                  # the usual 1 Hz, computed up front

    # -- stages ------------------------------------------------------------------------------
    def accumulate(self, time: np.ndarray, data: dict[str, np.ndarray], *, dt: float
                   ) -> tuple[list[np.ndarray], np.ndarray, dict[str, np.ndarray]]:
        """Residuals -> z -> frozen EWMA at sampling period ``dt`` (s); returns
        (y (n, C) per memory, transient, validation)."""
        dx = self.dx
        v = dx.validate(data, time=time)
        n = v["n"]
        clean, est = v["clean"], v["estimates"]
        tau = dx.model.file.sensors.temperature_tau_s
        # a gap in the data (more than gap_factor sampling periods) is a restart: the lag
        # starts again, the EWMAs forget, and the hold-off of a transient applies
        restart = np.r_[True, np.diff(time) > self.settings.gap_factor * dt] if n else \
            np.zeros(0, dtype=bool)
        starts = np.flatnonzero(restart)
        R = np.full((n, len(dx.kb.channels)), np.nan)
        for c, ch in enumerate(dx.kb.channels):
            if ch not in clean:
                continue
            e = np.asarray(est[ch], dtype=float).copy()
            if c in self._temp_cols and dt > 0:
                for a, b in zip(starts, np.r_[starts[1:], n]):
                    # start from the median of the first estimates: one noisy first sample
                    # must not offset the lagged estimate for a whole time constant
                    k = max(int(round(tau / dt)), 1)
                    seg = e[a:b]
                    init = float(np.nanmedian(seg[:k])) if np.isfinite(seg[:k]).any() else None
                    e[a:b] = first_order_lag(seg, tau_s=tau, dt_s=dt, initial=init)
            R[:, c] = clean[ch] - e
        R[~v["inside"]] = np.nan
        z = dx.normalise(R)
        tr = transients(time, np.where(v["ok_inputs"], clean["engine_speed"], np.nan),
                        np.where(v["ok_inputs"], clean["rack_position"], np.nan), self.settings)
        if starts.size > 1:                      # the hold-off after each restart
            last = np.maximum.accumulate(np.where(restart, time, -np.inf))
            tr = tr | ((time - last) <= self.settings.hold_off_s) & (np.arange(n) >= starts[1])
        z = np.clip(z, -self.settings.clip_z, self.settings.clip_z)   # NaN stays NaN
        ys = [ewma_frozen(z, tr | ~v["inside"], lam, restart=restart)
              for lam in self.lambdas(dt)]
        return ys, tr, v

    def lambdas(self, dt: float) -> list[float]:
        """EWMA weights of the memories at sampling period ``dt`` (s)."""
        return [float(1.0 - np.exp(-max(dt, 1e-9) / m)) for m in self.settings.memories_s]

    def calibration_for(self, dt: float) -> list[tuple[np.ndarray, CommonMode]]:
        """Healthy spread and common mode of each memory at sampling period ``dt``, computed
        once per period (the spread of an EWMA depends on how many samples it averages)."""
        key = round(float(dt), 6)
        with self._lock:
            if key not in self._calibrations:
                self._calibrations[key] = self._calibrate(key)
            return self._calibrations[key]

    def _calibrate(self, dt: float) -> list[tuple[np.ndarray, CommonMode]]:
        """Healthy spread and common mode of the EWMA, from a seeded simulation of the model."""
        m = self.dx.model
        speeds = np.array([1000.0, 1300.0, 1600.0, 1800.0])
        lo, hi = m.file.operating_range.engine_speed
        speeds = np.clip(speeds, lo + 1, hi - 1)
        racks = propeller_rack(m, speeds)
        hold = max(int(round(900.0 / dt)), 50)            # 15 minutes per speed
        t = np.arange(hold * speeds.size, dtype=float) * dt
        sc = Scenario(name="calibration", seed=self.settings.calibration_seed, dt_s=dt, time=t,
                      engine_speed=np.repeat(speeds, hold), rack_position=np.repeat(racks, hold),
                      faults=(), noise=True, lag=True)
        run = simulate(m, sc)
        ys, tr, v = self.accumulate(t, {k: run[k] for k in run if k not in ("time", "true_fault")},
                                    dt=dt)
        warm = (np.arange(t.size) % hold) * dt > 200.0
        ok = warm & ~tr & v["inside"]
        out = []
        for y in ys:
            yy = y[ok]
            scale = np.nanstd(yy, axis=0)
            scale = np.where(np.isfinite(scale) & (scale > 0), scale, 1.0)
            corr = np.nan_to_num(np.corrcoef(np.nan_to_num(yy / scale).T))
            out.append((scale, CommonMode.from_correlation(corr)))
        return out

    def evidence(self, ys: list[np.ndarray], dt: float = 1.0) -> np.ndarray:
        """Normalised, decorrelated accumulated evidence z*, shape (n, C): per channel and row,
        the memory (fast or slow) that sees the larger deviation."""
        best = None
        for y, (scale, cm) in zip(ys, self.calibration_for(dt)):
            z, _ = cm.remove(y / scale)
            if best is None:
                best = z
            else:
                take = np.abs(np.nan_to_num(z)) > np.abs(np.nan_to_num(best))
                best = np.where(take, z, best)
        return best * (self.dx.kb.membership["threshold_z"] / self.settings.alarm_sigma)

    # -- the run -----------------------------------------------------------------------------
    def run(self, time: np.ndarray, data: dict[str, np.ndarray], *, progress=None) -> MonitorResult:
        """Diagnose a series. ``progress(done, total)`` is called as chunks finish (for a bar)."""
        dx = self.dx
        n = time.size
        dt = float(np.median(np.diff(time))) if n > 1 else 1.0
        ys, tr, v = self.accumulate(time, data, dt=dt)
        if progress:
            progress(n // 2, n)
        z_star = self.evidence(ys, dt)
        inf = dx.infer(z_star)
        p0, pf = inf["p_no_fault"], inf["p_fault"]
        determinate = v["inside"] & np.any(np.isfinite(z_star), axis=1)
        status = self._hysteresis(p0, determinate, tr, dt)
        faults = dx.faults
        top = np.array(faults)[np.argmax(pf, axis=1)] if len(faults) else np.full(n, "")
        top = np.where(status == "fault", top, "")
        p0 = np.where(determinate, p0, np.nan)
        pf = np.where(determinate[:, None], pf, np.nan)
        ps = np.where(determinate[:, None], inf["p_sensor"], np.nan)
        episodes = self._episodes(time, status, pf, inf["posterior"])
        warnings = []
        if (~v["inside"] & v["ok_inputs"]).any():
            warnings.append(f"{int((~v['inside'] & v['ok_inputs']).sum())} row(s) outside the "
                            "model's identified range or below idle: indeterminate")
        if (~v["ok_inputs"]).any():
            warnings.append(f"{int((~v['ok_inputs']).sum())} row(s) without a valid speed or "
                            "rack: indeterminate")
        if v["invalid"].any():
            from .channels import CHANNELS
            from .validation import REASONS, TEXT
            for j, ch in enumerate(CHANNELS):
                codes = v["codes"][:, j]
                for code in np.unique(codes[codes > 0]):
                    k = int(np.sum(codes == code))
                    warnings.append(f"{ch}: {k} row(s) {TEXT[REASONS[code]]}: sensor problem, "
                                    "excluded")
        if progress:
            progress(n, n)
        for k, f in enumerate(dx.sensor_faults):
            hot = np.nan_to_num(ps[:, k]) >= 0.5
            if hot.any():
                post = inf["posterior"]
                det = dx.best_detail(f, post[hot].sum(axis=0))
                where = ", ".join(f"{a} {b}" for a, b in det.items())
                warnings.append(f"sensor problem probable on {int(hot.sum())} row(s) from "
                                f"{time[hot][0]:g} s: {dx.kb.fault(f).name} ({where}); not an "
                                "engine fault")
        return MonitorResult(time, status, p0, pf, ps, faults, top, tr, z_star, dx.kb.channels,
                             episodes, tuple(warnings), dx.sensor_faults)

    def _hysteresis(self, p0: np.ndarray, determinate: np.ndarray, transient: np.ndarray,
                    dt: float) -> np.ndarray:
        s, thr = self.settings, self.dx.threshold
        n = p0.size
        on_rows = max(int(round(s.on_s / max(dt, 1e-9))), 1)
        off_rows = max(int(round(s.off_s / max(dt, 1e-9))), 1)
        out = np.empty(n, dtype=object)
        state, run_on, run_off = "normal", 0, 0
        below = (p0 < thr) & determinate
        above = (p0 > s.off_threshold) & determinate
        for i in range(n):
            if not determinate[i]:
                out[i] = "indeterminate"
                continue
            if state == "normal":
                run_on = run_on + 1 if (below[i] and not transient[i]) else 0
                if run_on >= on_rows:
                    state, run_off = "fault", 0
            else:
                run_off = run_off + 1 if above[i] else 0
                if run_off >= off_rows:
                    state, run_on = "normal", 0
            out[i] = state
        return out.astype(str)

    def _episodes(self, time, status, pf, post) -> tuple[Episode, ...]:
        is_f = status == "fault"
        if not is_f.any():
            return ()
        edges = np.flatnonzero(np.diff(np.r_[0, is_f.astype(int), 0]))
        out = []
        for a, b in zip(edges[::2], edges[1::2]):
            seg = np.nan_to_num(pf[a:b])
            k = int(np.argmax(seg.sum(axis=0)))
            fid = self.dx.faults[k]
            group = self.dx.groups[fid]
            gk = [self.dx.faults.index(g) for g in group]
            out.append(Episode(float(time[a]), float(time[b]) if b < time.size else None, fid,
                               group, float(seg[:, gk].sum(axis=1).max()),
                               self.dx.best_detail(fid, post[a:b].sum(axis=0))))
        return tuple(out)


def plot(result: MonitorResult, path: str | Path, *, threshold_z: float, title: str = "") -> None:
    """Residuals with their thresholds and the posteriors over time (paper Fig. 6-9)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .yamlio import atomic_path

    t = result.time
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(11, 7), sharex=True)
    for c, ch in enumerate(result.channels):
        a1.plot(t, result.evidence[:, c], lw=0.8, label=ch)
    for th in (threshold_z, -threshold_z):
        a1.axhline(th, color="k", ls="--", lw=0.8)
    a1.set_yscale("symlog", linthresh=max(2 * threshold_z, 1.0))
    a1.set_ylabel("accumulated residual z* (symlog)")
    a1.legend(fontsize=6, ncol=4, loc="upper left")
    a2.plot(t, result.p_no_fault, color="k", lw=1.2, label="no fault")
    for k, f in enumerate(result.faults):
        a2.plot(t, result.p_fault[:, k], lw=1.0, label=f)
    for e in result.episodes:
        a2.axvspan(e.start, e.end if e.end is not None else t[-1], color="r", alpha=0.08)
    a2.set_ylim(-0.02, 1.02)
    a2.set_ylabel("posterior probability")
    a2.set_xlabel("time (s)")
    a2.legend(fontsize=7, ncol=4, loc="center left")
    if title:
        a1.set_title(title)
    fig.tight_layout()
    try:
        with atomic_path(path, suffix=Path(path).suffix or ".png") as tmp:
            fig.savefig(tmp, dpi=110)
    finally:
        plt.close(fig)
