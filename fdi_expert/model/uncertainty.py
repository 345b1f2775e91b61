"""Honest uncertainty of the residuals: sensor noise plus the model's remaining error.

A healthy residual (measured minus corrected estimate) has two parts that behave differently
over time:

* a **fast** part: sensor noise, and the noise of the speed and rack sensors carried through
  the model, correlated over a few seconds at most (the thermocouple lag); averaging over time
  shrinks it;
* a **slow** part: what the model, even corrected, gets wrong at an operating point it was not
  fitted on. It is constant while the engine holds a point, so no averaging shrinks it.

``identify`` measures both on held-out healthy rows: cross-validation blocked by operating
region gives residuals at unseen points; their mean per region is the slow part, the rest the
fast part, whose autocorrelation is measured at the data's sampling period. A snapshot's
memberships use ``sqrt(fast**2 + slow**2)``; a monitor memory's healthy spread is its fast
part averaged by the memory's weights (with this autocorrelation) beside the slow part, which
no averaging removes (:mod:`fdi_expert.monitor.calibration`), so no memory can turn a model
bias into a symptom by averaging the noise away.

A third part wanders: real exhaust temperatures at sea drift over minutes with the load, the
weather and the sea (a ship's main engine, seven months of 30-s samples under way, a centred 2 h
mean removed: std 1.6-1.9 K, autocorrelation 0.98 at 30 s, 0.83 at 2 min, 0.51 at 5 min, 0.16
at 10 min, about 0 at 20 min; 10-min means still vary by 1.5 K, 1-h means by 0.6 K). No memory
that averages over seconds or minutes shrinks it, and a reference taken minutes ago does not
hold it. Its autocorrelation (:func:`wander_acf`) is that of two critically damped processes
(white noise through two equal first-order lags, each ``(1 + t/tau) exp(-t/tau)``), 55 % of the
variance at tau = 160 s and 45 % at 1370 s: measured as the figures above were, that gives
them (one component alone has too little of it beyond 10 min). Its std ``wander`` per channel
is measured where the healthy data show it (long steady stretches), else
:data:`WANDER_DEFAULT` for the temperatures (the upper end of the figures above, 1.9 K once a
2 h mean is removed, 2.4 K in all: a conservative default) and none for the other channels;
:data:`WANDER_SHARED` of its variance all temperatures share (load, weather), which the
knowledge base's change of conditions explains, the rest is each channel's own.

The slow part is not the same everywhere: it grows with the distance ``delta`` from the
operating point to the nearest healthy data the model was identified on (in the correction's
fade scales), at the rate cross-validation measured (each held-out region lies at some
distance from the regions fitted): ``slow(delta)**2 = slow**2 + (growth * delta)**2``. Outside
the identified envelope it grows further with the envelope distance ``d``, ``(1 + d)``.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

MAX_LAG_S = 60.0
PRIOR_SLOW = 0.3        # the prior model error, as a share of the fast part
PRIOR_WEIGHT = 5.0      # ... worth this many operating regions of cross-validation
SHAPES: tuple[str, ...] = ("samples", "logbook", "means")
"""Shapes of healthy data: repeated samples at steady points (noise and model error told
apart), single settled samples (a logbook: confounded), averaged samples (a historian)."""
WANDER_TAUS_S = (160.0, 1370.0)
WANDER_WEIGHTS = (0.55, 0.45)
WANDER_DEFAULT = 2.4    # K, the temperatures' wander when the data cannot show it
WANDER_SHARED = 0.6     # ... of which this share of the variance all temperatures share


def wander_acf(lag_s: np.ndarray | float) -> np.ndarray:
    """Autocorrelation of the wander at a lag (s), the sum of its two components.

    >>> [round(float(wander_acf(t)), 2) for t in (30, 120, 300, 600, 1200)]
    [0.99, 0.9, 0.68, 0.48, 0.35]
    """
    t = np.abs(np.asarray(lag_s, dtype=float))
    out = np.zeros_like(t)
    for tau, w in zip(WANDER_TAUS_S, WANDER_WEIGHTS):
        out = out + w * (1.0 + t / tau) * np.exp(-t / tau)
    return out


def own_share(channel: str, shared: float = WANDER_SHARED) -> float:
    """The share of a channel's wander variance that is its own (see
    :meth:`Uncertainty.own_wander`)."""
    from ..channels import EXHAUST, TURBINES
    if channel in EXHAUST:
        return 1.0 - shared
    if channel in TURBINES:
        return (1.0 - shared) / 3.0
    return 1.0


def default_wander(channel: str) -> float:
    """The wander assumed for a channel when the healthy data cannot show it."""
    from ..channels import TEMPERATURES
    return WANDER_DEFAULT if channel in TEMPERATURES else 0.0


@dataclass(frozen=True, slots=True)
class ChannelUncertainty:
    """Residual uncertainty of one channel, edge units."""

    fast: float                 # std of the short-term part
    slow: float                 # std of the model error left, next to the healthy data
    acf: tuple[float, ...]      # autocorrelation of the fast part at lags 1, 2, ... periods
    growth: float = 0.0         # growth of the model error per fade scale from the data
    wander: float = 0.0         # std of the part that wanders over minutes
    wander_measured: bool = False   # measured on the healthy data (else the default)
    noise_measured: bool = True     # ``fast`` told apart from the model error by the data


@dataclass(frozen=True, slots=True)
class Uncertainty:
    """Per-channel parts and their correlations across channels, measured at ``period_s``."""

    period_s: float
    channels: Mapping[str, ChannelUncertainty]
    order: tuple[str, ...]              # channel order of the matrices
    corr_fast: np.ndarray
    corr_slow: np.ndarray
    shape: str = "samples"              # of the healthy data: samples | logbook | means
    averaging_s: float = 0.0            # each row a mean over this (means)
    wander_shared: float = WANDER_SHARED  # of the temperatures' wander, the share all move by

    def own_wander(self, channel: str) -> float:
        """The part of a channel's wander that is its own: all the temperatures move by the
        shared part together, which the knowledge base's change of conditions (C1) explains,
        so a channel's own healthy spread holds only the rest; a turbine inlet mixes the gas of
        its bank's three cylinders, and with it the mean of their own parts (a third of the
        variance)."""
        w = self.channels[channel].wander if channel in self.channels else 0.0
        # a measured share above the default is not trusted for a channel's own spread (the
        # model's own error moves all temperatures together too): the conservative side
        return w * float(np.sqrt(own_share(channel, min(self.wander_shared, WANDER_SHARED))))

    def submatrices(self, channels: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """(corr_fast, corr_slow) on ``channels`` (identity where a channel is not known)."""
        idx = [self.order.index(c) if c in self.order else -1 for c in channels]
        out = []
        for M in (self.corr_fast, self.corr_slow):
            R = np.eye(len(channels))
            for a, i in enumerate(idx):
                for b, j in enumerate(idx):
                    if i >= 0 and j >= 0:
                        R[a, b] = M[i, j]
            out.append(R)
        return out[0], out[1]


def measure(residuals: Mapping[str, np.ndarray], *, groups: np.ndarray,
            time: np.ndarray | None, period_s: float, window_s: float = 30.0,
            common: Sequence[str] = (), delta: np.ndarray | None = None) -> Uncertainty:
    """Fast and slow parts of held-out residuals (cross-validated).

    With ``time``, the parts are told apart by their time scale: within each stretch of
    consecutive rows, the slow part is the centred mean over ``window_s`` and the fast part the
    rest, whose autocorrelation is measured over consecutive rows; what the window mean keeps of
    the fast part is subtracted from the slow part's variance. Without ``time``, the slow part
    is the mean of each operating region (``groups``) and the fast part the rest.

    ``delta`` is each row's distance to the healthy data its cross-validation fold was fitted
    on: the slow part's growth with it is measured by a least-squares fit of the slow part's
    square on ``delta**2`` (intercept and slope both non-negative).

    ``common`` names channels whose slow parts share a common shift that is not model error
    but a change of operating conditions (the exhaust and turbine temperatures, all moved by
    the intake air): that shift, the median of their slow parts at each row, is left out of
    their model error; the knowledge base's condition hypothesis explains it.

    Parameters
    ----------
    residuals : {channel: (n,)}
        Residuals after the cross-validated correction, edge units.
    groups : (n,) int
        Operating region of each row.
    time : (n,) or None
        Row times (s).
    period_s : float
        The data's sampling period.
    """
    chans = tuple(residuals)
    R = np.stack([np.asarray(residuals[c], dtype=float) for c in chans], axis=1)
    n = R.shape[0]
    if time is not None and n > 2:
        t = np.asarray(time, dtype=float)
        seg = np.cumsum(np.r_[True, np.abs(np.diff(t) - period_s) > 0.5 * period_s])
        W = max(int(round(window_s / period_s)), 3)
        slow_part = np.empty_like(R)
        for s_id in np.unique(seg):
            rows = np.flatnonzero(seg == s_id)
            import pandas as pd
            slow_part[rows] = pd.DataFrame(R[rows]).rolling(W, center=True, min_periods=1) \
                .mean().to_numpy()
        fast = R - slow_part
        same = np.r_[False, seg[1:] == seg[:-1]]
        means = slow_part
        counts_eff = np.full(len(chans), float(W))
    else:
        ids, inv, counts = np.unique(groups, return_inverse=True, return_counts=True)
        inv = inv.reshape(-1)
        gm = np.zeros((ids.size, len(chans)))
        np.add.at(gm, inv, R)
        gm /= counts[:, None]
        fast = R - gm[inv]
        seg = inv
        same = np.zeros(n, dtype=bool)
        means = gm[inv]
        counts_eff = np.full(len(chans), float(np.mean(counts)))
    cols = [j for j, c in enumerate(chans) if c in common]
    if len(cols) >= 3:
        shift = np.median(means[:, cols], axis=1, keepdims=True)
        means = means.copy()
        means[:, cols] = means[:, cols] - shift
    var = np.maximum(np.mean(fast ** 2, axis=0), 1e-300)
    acf: list[list[float]] = [[] for _ in chans]
    max_lag = int(min(MAX_LAG_S / period_s, 60))
    if same.any():
        for k in range(1, max_lag + 1):
            ok = np.ones(n - k, dtype=bool)
            for j in range(1, k + 1):           # k consecutive steps within one stretch
                ok &= same[j:n - k + j]
            if ok.sum() < 30:
                break
            r_k = np.mean(fast[k:][ok] * fast[:-k][ok], axis=0) / var
            for j in range(len(chans)):
                acf[j].append(float(np.clip(r_k[j], -1.0, 1.0)))
    # a measured autocorrelation is cut where it first falls to noise level
    for j in range(len(chans)):
        cut = next((i for i, v in enumerate(acf[j]) if v < 0.05), len(acf[j]))
        acf[j] = acf[j][:cut]
    inflation = np.array([1.0 + 2.0 * sum(a) for a in acf])
    # the window mean (or region mean) of the fast part also removes some of it: undo that
    fast_var = var / np.maximum(1.0 - inflation / counts_eff, 0.5)
    noise_in_means = fast_var * inflation / counts_eff
    slow_var = np.maximum(np.mean(means ** 2, axis=0) - noise_in_means, 0.0)
    n_groups = int(np.unique(groups).size)
    if n_groups > 1:
        slow_var *= n_groups / (n_groups - 1.0)           # a few regions: do not under-state
    growth = np.zeros(len(chans))
    if delta is not None and np.ptp(delta) > 0:
        d2 = np.asarray(delta, dtype=float) ** 2
        X = np.stack([np.ones_like(d2), d2], axis=1)
        for j in range(len(chans)):
            y = means[:, j] ** 2 - noise_in_means[j]
            coef, *_ = np.linalg.lstsq(X, y, rcond=None)
            a0, b0 = coef
            if b0 > 0:
                a0 = max(a0, 0.0)
                b0 = max(float(np.dot(d2, y - a0) / np.dot(d2, d2)), 0.0)
                growth[j] = np.sqrt(b0)
                slow_var[j] = min(slow_var[j], a0) if a0 > 0 else 0.0
    # shrink towards the prior (a few regions say little)
    prior_var = (PRIOR_SLOW ** 2) * fast_var
    w = PRIOR_WEIGHT / (n_groups + PRIOR_WEIGHT)
    slow_var = (1.0 - w) * slow_var + w * prior_var
    growth = np.sqrt((1.0 - w) * growth ** 2 + w * prior_var)
    chan_u = {c: ChannelUncertainty(float(np.sqrt(fast_var[j])), float(np.sqrt(slow_var[j])),
                                    tuple(round(v, 4) for v in acf[j]), float(growth[j]),
                                    wander=default_wander(c))
              for j, c in enumerate(chans)}
    corr_fast = _corr(fast)
    corr_slow = _corr(means) if n_groups >= 3 else np.eye(len(chans))
    shrink = min(1.0, 3.0 / max(n_groups, 1))            # few regions: towards independence
    corr_slow = (1.0 - shrink) * corr_slow + shrink * np.eye(len(chans))
    return Uncertainty(period_s, chan_u, chans, corr_fast, corr_slow)


def _corr(X: np.ndarray) -> np.ndarray:
    sd = np.sqrt(np.mean(X ** 2, axis=0))
    sd = np.where(sd > 0, sd, 1.0)
    C = (X.T @ X) / X.shape[0] / np.outer(sd, sd)
    np.fill_diagonal(C, 1.0)
    return np.clip(C, -1.0, 1.0)


def total_correlation(u: Uncertainty, channels: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """(std (C,), correlation (C, C)) of a single residual: fast and slow parts together."""
    Rf, Rs = u.submatrices(channels)
    f = np.array([u.channels[c].fast for c in channels])
    s = np.array([u.channels[c].slow for c in channels])
    cov = Rf * np.outer(f, f) + Rs * np.outer(s, s)
    sd = np.sqrt(np.diag(cov))
    return sd, cov / np.outer(sd, sd)


WANDER_MIN_STRETCH_S = 600.0       # a stretch this long at one point shows the wander
WANDER_MIN_TOTAL_S = 3600.0        # ... and this much of them in all measures it
WANDER_BLOCK_S = 30.0


def measure_wander(residuals: Mapping[str, np.ndarray], *, time: np.ndarray,
                   groups: np.ndarray) -> tuple[dict[str, float], float | None] | None:
    """The wander's std per channel, from the steady stretches of the held-out residuals (runs
    of consecutive rows in one operating region, at least :data:`WANDER_MIN_STRETCH_S` long),
    and the share of it the temperatures move by together (the mean correlation of their
    30-s means). None when the stretches add up to less than :data:`WANDER_MIN_TOTAL_S`: the
    data cannot show it; a channel that read less than that of them is left out (its default
    stands, not a wander of 0 "measured"), and the share is None where fewer than two
    temperatures were read on ten blocks (the default stands).

    Each stretch's 30-s means (or its rows, where they are further apart: a historian's
    means) hold the wander and the noise of one such mean. About the stretch's own mean their
    variance V keeps a share ``keep`` of the wander's variance w^2 (the wander's
    autocorrelation :func:`wander_acf` over the stretch) and (1 - 1/k) of the noise's s^2
    (k means); half their mean squared step D keeps s^2 and a share ``step`` = 1 - rho(one
    step) of w^2. Over all stretches (weighted by their length) the two give w^2 and s^2.
    Before, V / keep was taken for w^2 whole: the noise of the means counted as wander, a
    wander of 1.1-1.2 K on 1-min means of data that had none (and on the pressures)."""
    from ..channels import TEMPERATURES
    t = np.asarray(time, dtype=float)
    n = t.size
    if n < 3:
        return None
    period = float(np.median(np.diff(t)))
    cut = np.r_[True, (np.diff(t) > 1.5 * period) | (groups[1:] != groups[:-1])]
    ids = np.cumsum(cut) - 1
    m = max(int(round(WANDER_BLOCK_S / period)), 1)
    step = 1.0 - float(wander_acf(m * period))
    # per channel the sums (over stretches, weighted by length) of V, D and their coefficients
    sv = {ch: 0.0 for ch in residuals}
    sd = {ch: 0.0 for ch in residuals}
    a_v = {ch: 0.0 for ch in residuals}      # noise's coefficient in V
    b_v = {ch: 0.0 for ch in residuals}      # wander's in V
    w_t = {ch: 0.0 for ch in residuals}      # the weights of D (noise 1, wander ``step``)
    total = 0.0
    temps = [ch for ch in residuals if ch in TEMPERATURES]
    devs: list[np.ndarray] = []
    for s in np.unique(ids):
        rows = np.flatnonzero(ids == s)
        T = float(t[rows[-1]] - t[rows[0]] + period)
        nb = rows.size // m
        if T < WANDER_MIN_STRETCH_S or nb < 4:
            continue
        lags = np.abs(np.arange(nb)[:, None] - np.arange(nb)[None, :]) * m * period
        acf = wander_acf(lags)
        keep_all = 1.0 - float(np.mean(acf))              # of the variance, mean removed
        if keep_all <= 0.05:
            continue
        blocks = {}
        for ch, r in residuals.items():
            x = np.asarray(r, dtype=float)[rows[:nb * m]].reshape(nb, m)
            with warnings.catch_warnings():               # a block without a reading: NaN
                warnings.simplefilter("ignore", RuntimeWarning)
                b = np.nanmean(x, axis=1)
                blocks[ch] = b - np.nanmean(b)
            fin = np.isfinite(b)
            if fin.sum() < 4:
                continue
            bf = b[fin]
            d = np.diff(b)
            d = d[np.isfinite(d)]
            if d.size < 3:
                continue
            # the share of the wander the blocks read keep about their mean (not all the
            # stretch's: a channel missing part of it keeps less)
            keep = keep_all if fin.all() else 1.0 - float(np.mean(acf[np.ix_(fin, fin)]))
            if keep <= 0.05:
                continue
            Tc = T * float(fin.mean())        # the part of the stretch the channel read
            sv[ch] += float(np.var(bf)) * Tc
            a_v[ch] += (1.0 - 1.0 / bf.size) * Tc
            b_v[ch] += keep * Tc
            sd[ch] += 0.5 * float(np.mean(d ** 2)) * Tc
            w_t[ch] += Tc
        if len(temps) >= 2:
            devs.append(np.stack([blocks[ch] for ch in temps], axis=1))
        total += T
    if total < WANDER_MIN_TOTAL_S:
        return None
    out: dict[str, float] = {}
    for ch in residuals:
        if w_t[ch] < WANDER_MIN_TOTAL_S or b_v[ch] <= 0:
            continue                  # too little of its own read: not measured (default)
        # V = a s^2 + b w^2 and D = s^2 + step w^2 (each per unit weight)
        V, D = sv[ch] / w_t[ch], sd[ch] / w_t[ch]
        a, b = a_v[ch] / w_t[ch], b_v[ch] / w_t[ch]
        det = b - a * step
        w2 = (V - a * D) / det if det > 1e-9 else V / b
        s2 = D - step * w2
        if s2 < 0.0:                                   # no noise left: all of V is wander
            w2 = V / b
        out[ch] = float(np.sqrt(max(w2, 0.0)))
    shared: float | None = None
    if devs:
        Dm = np.vstack(devs)
        # a temperature read on under half the blocks is left out of the share, not every
        # block where it has no reading (one probe never logged left no block at all)
        Dm = Dm[:, np.isfinite(Dm).mean(axis=0) >= 0.5]
        Dm = Dm[np.isfinite(Dm).all(axis=1)]
        # a channel whose block means do not vary (held, or read at one value) has no
        # correlation with the others: left out, not a NaN carried into the model file
        Dm = Dm[:, np.std(Dm, axis=0) > 0] if Dm.shape[0] else Dm
        if Dm.shape[0] >= 10 and Dm.shape[1] >= 2:
            Cm = np.corrcoef(Dm, rowvar=False)
            shared = float(np.clip(np.mean(Cm[~np.eye(Dm.shape[1], dtype=bool)]), 0.0, 0.95))
    return out, shared


def shaped(u: Uncertainty, shape: Any, *, prior: Any, residuals: Mapping[str, np.ndarray],
           time: np.ndarray | None, groups: np.ndarray) -> tuple[Uncertainty, dict[str, str]]:
    """The measured uncertainty as the data's shape lets it be told (``shape`` a
    :class:`~fdi_expert.model.healthy.DataShape`, ``prior`` the prior model's sensors): with a
    logbook the noise and the model's error are one total, stored as model error beside the
    sensors' own noise (``prior.noise_std``), not as noise; with means the noise is that of
    the means (recorded, so the monitor measures the live noise); the wander measured where
    long steady stretches show it, else the conservative default. Also returns, per channel,
    what the data told apart (for ``identify``'s report)."""
    got = measure_wander(residuals, time=time, groups=groups) if time is not None else None
    wander, got_shared = got if got is not None else (None, None)
    shared = WANDER_SHARED if got_shared is None else got_shared
    chans: dict[str, ChannelUncertainty] = {}
    told: dict[str, str] = {}
    for ch, cu in u.channels.items():
        w_meas = wander is not None and ch in wander
        w = wander[ch] if w_meas and wander is not None else default_wander(ch)
        if shape.kind == "logbook":
            total2 = cu.fast ** 2 + cu.slow ** 2
            fast = min(float(prior.noise_std.get(ch, cu.fast)), 0.9 * np.sqrt(total2))
            slow = float(np.sqrt(max(total2 - fast ** 2 - w ** 2, 0.25 * total2)))
            chans[ch] = replace(cu, fast=fast, slow=slow, acf=(), wander=w,
                                wander_measured=False, noise_measured=False)
            told[ch] = "not told apart (one sample per point): all model error"
            continue
        chans[ch] = replace(cu, wander=w, wander_measured=w_meas)
        if shape.kind == "means":
            told[ch] = (f"model error; the noise of {shape.averaging_s:g}-s means only"
                        + ("" if w_meas else "; wander: default"))
        else:
            told[ch] = "noise and model error" + (", wander" if w_meas else
                                                  "; wander: default")
    period = u.period_s if shape.kind != "logbook" else (
        shape.period_s if np.isfinite(shape.period_s) else u.period_s)
    return (Uncertainty(period, chans, u.order, u.corr_fast, u.corr_slow, shape.kind,
                        shape.averaging_s, shared), told)
