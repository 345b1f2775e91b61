"""The live noise of each channel, checked against identification (a stage, as in
:mod:`.stages`).

Identification measured each channel's fast noise on its own healthy data; the data the monitor
reads may be noisier than that, or sampled otherwise: a model identified on a historian's 1-min
means knows the noise of means, √60 smaller than that of the 1 Hz samples it then monitors; a
logbook's single samples cannot tell the noise from the model error at all. So the monitor
measures the high-frequency noise of every channel itself, from the first differences of its
residual over consecutive steady rows (speed and rack settled): a second difference
``r_t - 2 r_(t-1) + r_(t-2)`` removes the model's error, the slow wander and the onset of a
fault seen through the thermocouple lag, leaving the noise; for white noise of std s its mean
absolute value is s sqrt(12 / pi). It is an exponentially weighted mean over ``noise_memory_s`` of
steady time, debiased, each difference clipped (a spike or a step of load must not count as
noise), ready after ``noise_min_samples`` differences.

How it is used, per channel:

* the identified noise was measured at this sampling period on samples (not means, not a
  logbook): the fast part of every memory's healthy spread is scaled by the ratio of the live
  figure to the identified one when it is above 1 (a quieter engine keeps the identified, more
  conservative figure);
* otherwise (means, a logbook, another period) the identified figure does not describe these
  samples: the live figure is the fast part, and until it is ready the sensors' noise of the
  model file (``sensors.noise_std``, the engine data's figures).

The live figure only ever widens or sets the healthy spread; it is never evidence.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..arrays import nan0
from .context import Context
from .memories import debias, ewma_frozen
from .state import NoiseState

SQRT_PI_12 = math.sqrt(math.pi / 12.0)     # s = E|second difference| sqrt(pi / 12), white
CLIP = 4.0                                 # a difference beyond this many sigmas is not noise
COMPARABLE = (0.5, 2.0)                    # sampling period / identification period
WIDER = 1.5                                # a live figure this much wider is reported


class Noise(NamedTuple):
    """The stage's output: ``scale`` (n, C) the factor on the identified fast part, and
    ``live`` (n, C) the live figure (edge units; NaN until ready)."""

    scale: np.ndarray
    live: np.ndarray


def comparable(ctx: Context, period_s: float) -> np.ndarray:
    """Per channel, whether identification measured the noise of these samples (bool (C,),
    read-only: computed once per period)."""
    return ctx.memo(("noise.comparable", float(period_s)), lambda: _comparable(ctx, period_s))


def _comparable(ctx: Context, period_s: float) -> np.ndarray:
    u = ctx.uncertainty
    same_period = COMPARABLE[0] <= period_s / u.period_s <= COMPARABLE[1]
    ok = u.shape == "samples" and u.averaging_s <= 0.0 and same_period
    out = np.array([ok and u.channels[ch].noise_measured if ch in u.channels else False
                    for ch in ctx.channels])
    out.flags.writeable = False
    return out


def _scale(ctx: Context, live: np.ndarray, period_s: float) -> np.ndarray:
    """The factor on the identified fast part of rows of one sampling period, from their live
    figure ``live`` (m, C)."""
    comp = comparable(ctx, period_s)
    # comparable: the ratio to what identification's figure implies of these differences,
    # widening only; else the live figure itself, or the sensors' noise until it is ready
    ratio = live / ctx.hf_noise[None, :]
    wide = np.where(np.isfinite(ratio), np.maximum(ratio, 1.0), 1.0)
    own = np.where(np.isfinite(live), live, ctx.prior_noise[None, :]) / ctx.fast[None, :]
    return np.where(comp[None, :], wide, own)


def _limit(ctx: Context) -> np.ndarray:
    """Per channel, the largest second difference counted as noise (read-only)."""
    lim = CLIP * np.sqrt(6.0) * np.maximum(ctx.prior_noise, ctx.hf_noise)
    lim.flags.writeable = False
    return lim


def noise(ctx: Context, st: NoiseState, R: np.ndarray, upd: np.ndarray, time: np.ndarray,
          period: np.ndarray) -> tuple[NoiseState, Noise]:
    """The live noise of residuals ``R`` (n, C, edge units) over steady rows ``upd`` (n,), and
    the scale of each row's fast part."""
    S = ctx.settings
    n, C = R.shape
    nan = np.full(C, np.nan)
    # the two rows before each row (from the last chunk for the first ones); a step longer than
    # 1.5 periods breaks the chain, and so does a restart (its hold-off rows are not steady)
    prev = [np.array(p, dtype=float) if len(p) == C else nan for p in (st.prev2, st.prev)]
    Rx = np.empty((n + 2, C))
    Rx[0], Rx[1], Rx[2:] = prev[0], prev[1], R
    t2 = st.prev2_time if st.prev2_time is not None else -np.inf
    t1 = st.prev_time if st.prev_time is not None else -np.inf
    if n == 1:
        # one row (a stream): the general form below on it, its chain in Python floats
        p15 = 1.5 * float(period[0])
        chained = np.array([bool(upd[0]) and bool(st.prev_steady) and bool(st.prev2_steady)
                            and float(time[0]) - t1 <= p15 and t1 - t2 <= p15])
        d = np.abs(R - 2.0 * Rx[1] + Rx[0])
        last_times, last_steady = (float(t1), float(time[0])), (bool(st.prev_steady), bool(upd[0]))
    else:
        tx = np.concatenate(([t2, t1], time))
        ux = np.concatenate(([st.prev2_steady, st.prev_steady], upd))
        step_ok = (tx[1:] - tx[:-1]) <= 1.5 * np.concatenate((period[:1], period)) if n \
            else np.zeros(0, bool)
        i = np.arange(2, n + 2)
        chained = ux[i] & ux[i - 1] & ux[i - 2] & step_ok[i - 1] & step_ok[i - 2]
        # second differences: the noise, without the slow part, the wander, or a step of a
        # residual through the thermocouple lag (a fault's onset is not noise)
        d = np.abs(Rx[i] - 2.0 * Rx[i - 1] + Rx[i - 2])
        last_times, last_steady = (float(tx[-2]), float(tx[-1])), (bool(ux[-2]), bool(ux[-1]))
    ok = chained[:, None] & np.isfinite(d)
    lim = ctx.memo("noise.limit", lambda: _limit(ctx))
    d = np.minimum(np.where(ok, d, 0.0), lim[None, :])
    # the memory's weight from each row's own period: a run's first rows have the period of
    # the steps seen so far (1 s before any), so one weight for a chunk would differ with
    # where the chunks start (stretches of one period: a few in a run's first rows, else one)
    y0 = np.array(st.y, dtype=float) if len(st.y) == C else np.zeros(C)
    k0 = np.array(st.k, dtype=np.int64) if len(st.k) == C else np.zeros(C, np.int64)
    one = n == 1 or (n > 1 and bool((period == period[0]).all()))
    if one:                                  # one stretch of one period (a stream: one row)
        lam = 1.0 - math.exp(-float(period[0]) / S.noise_memory_s)
        y, k = ewma_frozen(y0, k0, d, ok, lam)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean_abs = y / debias(lam, k)
    else:
        y = np.empty((n, C))
        k = np.empty((n, C), dtype=np.int64)
        mean_abs = np.empty((n, C))
        edges = np.concatenate((np.flatnonzero(np.concatenate(([True], period[1:] != period[:-1]))),
                                [n])) if n else np.zeros(1, dtype=np.int64)
        for a, b in zip(edges[:-1], edges[1:]):
            lam = 1.0 - math.exp(-float(period[a]) / S.noise_memory_s)
            y[a:b], k[a:b] = ewma_frozen(y0, k0, d[a:b], ok[a:b], lam)
            y0, k0 = y[b - 1], k[b - 1]
            with np.errstate(invalid="ignore", divide="ignore"):
                mean_abs[a:b] = y[a:b] / debias(lam, k[a:b])
    live = np.where(k >= S.noise_min_samples, mean_abs * SQRT_PI_12, np.nan)
    if one:
        scale = _scale(ctx, live, float(period[0]))
    else:
        scale = np.ones((n, C))
        for p in np.unique(period):
            rows = period == p
            scale[rows] = _scale(ctx, live[rows], float(p))
    last = Rx[-2:]
    new = NoiseState(y=y[-1].tolist(), k=k[-1].tolist(), prev=last[1].tolist(),
                     prev_time=last_times[1], prev_steady=last_steady[1],
                     prev2=last[0].tolist(),
                     prev2_time=last_times[0] if np.isfinite(last_times[0]) else None,
                     prev2_steady=last_steady[0])
    return new, Noise(nan0(scale, 1.0), live)
