"""The healthy spread of the monitor's memories, from the model file's measured uncertainty.

Each memory is an EWMA of the normalised residual z, debiased after a start (divided by
``1 - beta**k`` after k updates, beta = 1 - lambda), so that its first value is one sample and
its later values the exponentially weighted mean of the samples since the start. Its healthy
spread, in units of z, has two parts:

    fast part  fast * sqrt(V_k) / sigma       model error  slow(d) / sigma,

``fast`` the short-term part of the residual seen through the thermocouple lag, with its
autocorrelation rho (measured by ``identify`` on held-out healthy rows of the data the model
was identified on), ``slow`` the model error that no averaging removes, ``sigma`` the
single-sample fast std the residual was normalised by, and
``V_k = sum_ij w_i w_j rho_|i-j| / (sum_i w_i)**2`` with ``w_i = beta**i``: 1 for one sample,
``lambda / (2 - lambda) (1 + 2 sum_l rho_l beta**l)`` in the long run. Nothing is simulated:
the spread is what the engine's own healthy data showed. A model file without an
``uncertainty`` section (written before it existed) is treated as white noise of its ``noise``
std and no model error.

The fast part is correlated across channels by the noise of the speed and rack sensors: its
common mode is removed (with the fast correlation), and what remains is divided by its unique
part and the model error together, which no common mode shapes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.modelfile import ModelFile
from ..model.uncertainty import (
    MAX_LAG_S,
    WANDER_TAUS_S,
    ChannelUncertainty,
    Uncertainty,
    default_wander,
    wander_acf,
)
from ..residuals import CommonMode

K_TAIL = 1e-4            # beyond the k where beta**k falls below this, V_k is its limit
WANDER_LAGS = 12.0       # the wander's correlation is counted out to this many of its tau


@dataclass(frozen=True, slots=True)
class MemoryCalibration:
    """One memory at one sampling period. ``V`` has shape (k_max + 1, C): row k is V_k (row 0
    unused), the fast part's variance factor; ``W`` likewise the variance of the debiased memory
    of the wander (edge units squared); beyond ``k_max`` the last row holds."""

    lam: float
    V: np.ndarray
    W: np.ndarray
    fast: np.ndarray            # (C,) fast std, edge units
    wander: np.ndarray          # (C,) wander std, edge units
    common_mode: CommonMode

    def scale(self, k: np.ndarray, sigma: np.ndarray, slow_d: np.ndarray,
              cols: list[int] | None = None, fast_scale: np.ndarray | float = 1.0
              ) -> np.ndarray:
        """Healthy std of the debiased memory in z units, shape (n, C) (or (n, len(cols))).

        ``k`` (n, C) updates since the start per channel; ``sigma`` (n, C) the single-sample
        std used to normalise z; ``slow_d`` (n, C) the slow part at each row's distance from the
        envelope; ``cols`` selects channels (all by default); ``fast_scale`` (n, C) the live
        noise's factor on the fast part (:mod:`.noise`).
        """
        sf, q2 = self.parts(k, sigma, slow_d, cols, fast_scale)
        return sf * np.sqrt(1.0 + q2)

    def parts(self, k: np.ndarray, sigma: np.ndarray, slow_d: np.ndarray,
              cols: list[int] | None = None, fast_scale: np.ndarray | float = 1.0
              ) -> tuple[np.ndarray, np.ndarray]:
        """(fast std of the debiased memory in z units, (rest / fast)^2): the part of its
        spread that the common mode of input noise shapes, and beside it the model error and
        the wander, which no averaging over the memory's time removes."""
        idx = np.arange(self.V.shape[1]) if cols is None else np.asarray(cols)
        # np.minimum/np.maximum: np.clip's wrapper costs more than the work on one row
        kk = np.minimum(np.maximum(np.asarray(k, dtype=np.int64), 1), self.V.shape[0] - 1)
        if kk.size > len(idx) and kk.ndim == 2 and (kk == kk[0, 0]).all():
            # every row past the memory's warm-up (the common case): one row of the tables
            v, w = self.V[kk[0, 0], idx], self.W[kk[0, 0], idx]
        else:
            v, w = self.V[kk, idx], self.W[kk, idx]
        f = self.fast[idx] * np.sqrt(v) * fast_scale
        return f / sigma, (slow_d ** 2 + w) / f ** 2


def _weights_variance(rho: np.ndarray, lam: float, k_max: int) -> np.ndarray:
    """V_k for k = 0..k_max (V_0 = 1 unused): the variance of the debiased EWMA of weight
    ``lam`` after k samples of a unit-variance process with autocorrelation ``rho`` (rho[l] at
    a lag of l samples, rho[0] = 1, zero beyond its end).

    The sum of the weights' products is built as step k adds its newest weight w_i (i = k - 1):
    w_i^2 + 2 w_i c_i, with c_i = sum_l rho_l w_(i-l) over the lags l = 1..L the newest weight
    is correlated with the older ones: a convolution of the weights with rho (by FFT when long,
    so that a 10 Hz clock's 20,000 updates and 600 lags cost milliseconds), then a running sum.
    """
    beta = 1.0 - lam
    L = min(rho.size - 1, k_max)
    w = beta ** np.arange(k_max + 1)
    r = np.zeros(L + 1)
    r[1:] = rho[1:L + 1]
    if L < 64:
        c = np.convolve(w, r)[:k_max]
    else:                                   # numpy's real FFT: the same sums, O(n log n)
        n = k_max + 1 + L
        nfft = 1 << (n - 1).bit_length()
        c = np.fft.irfft(np.fft.rfft(w, nfft) * np.fft.rfft(r, nfft), nfft)[:k_max]
    wi = w[:k_max]
    num = np.cumsum(wi * wi + 2.0 * wi * c)
    k = np.arange(1, k_max + 1)
    s = (1.0 - beta ** k) / lam if lam < 1.0 else np.ones(k_max)
    V = np.ones(k_max + 1)
    V[1:] = num / (s * s)
    return np.maximum(V, 1e-12)


def _fast_acf(u: ChannelUncertainty, period_s: float, acf_period_s: float) -> np.ndarray:
    """The fast part's autocorrelation at lags 0..MAX_LAG_S of the memory's period."""
    L = int(MAX_LAG_S / period_s)
    rho = np.zeros(L + 1)
    rho[0] = 1.0
    if u.acf:
        lags_s = acf_period_s * np.arange(1, len(u.acf) + 1)
        rho[1:] = np.interp(np.arange(1, L + 1) * period_s, lags_s, np.asarray(u.acf), right=0.0)
    return rho


def white_uncertainty(model_file: ModelFile, channels: tuple[str, ...]) -> Uncertainty:
    """An uncertainty of white noise at the ``noise`` std and no model error (old model files)."""
    chans = {c: ChannelUncertainty(model_file.noise[c].std, 0.0, (), wander=default_wander(c))
             for c in channels}
    idx = [model_file.correlation_channels.index(c) if c in model_file.correlation_channels
           else -1 for c in channels]
    R = np.eye(len(channels))
    for a, i in enumerate(idx):
        for b, j in enumerate(idx):
            if i >= 0 and j >= 0:
                R[a, b] = model_file.correlation[i, j]
    return Uncertainty(1.0, chans, tuple(channels), R, np.eye(len(channels)))


def calibrate(u: Uncertainty, channels: tuple[str, ...], *, memory_s: float,
              period_s: float) -> MemoryCalibration:
    """The calibration of one memory (time constant ``memory_s``) at a sampling period."""
    lam = 1.0 - math.exp(-period_s / memory_s)
    beta = 1.0 - lam
    k_max = int(min(max(math.log(K_TAIL) / math.log(beta), 1.0), 20000)) if beta > 0 else 1
    V = np.stack([_weights_variance(_fast_acf(u.channels[c], period_s, u.period_s), lam, k_max)
                  for c in channels], axis=1)
    wander = np.array([u.own_wander(c) for c in channels])
    # the wander's correlation over the memory's samples (the same for every channel)
    lags = np.arange(min(k_max, int(WANDER_LAGS * max(WANDER_TAUS_S) / period_s)) + 1) \
        * period_s
    Wk = _weights_variance(wander_acf(lags), lam, k_max)
    fast = np.array([u.channels[c].fast for c in channels])
    corr_fast, _ = u.submatrices(channels)
    return MemoryCalibration(lam, V, Wk[:, None] * wander[None, :] ** 2, fast, wander,
                             CommonMode.from_correlation(corr_fast))


def membership_slopes(slope: float, white_slope: float,
                      calibrations: tuple[MemoryCalibration, ...]) -> np.ndarray:
    """(C,) the slope of each channel's memberships in the monitor: the knowledge base's
    ``slope`` times ``1 + (white_slope - 1) max(0, 1 - 2 w)``, ``w`` the wander's share of the
    variance of the channel's memories in the long run, without the model error (the larger
    share of the memories ``calibrations``; 0 where a memory has no spread at all): sharpened
    in full where the memories are white noise, not at all where the wander is half of them
    or more; and in proportion to the independent samples the longer memory averages, in full
    from :data:`WHITE_SAMPLES` (1 Hz to 0.1 Hz rows), not at all for rows minutes apart.

    A memory that averages white noise is near Gaussian, and its spread is measured on many
    independent samples: a reading of six spreads is then far rarer than one of four, and a
    sharper membership says so (the pressures' memories, and the power's). The wander of the
    exhaust temperatures is correlated over minutes to tens of minutes: a memory holds a few
    independent samples of it, its spread is known less well, and an excursion of one
    cylinder's wander moves it and its turbine inlet as an injector fault does; there the
    knowledge base's own slope stays (sharpened, the 8 h voyage of the unseen engines read
    a cylinder's wander as F1 at 6 of 30 seed runs; sharpened by their few percent of white
    noise, 2.50-2.56 against 2.5, 12 days of healthy service at one prognosis seed had four
    minutes of F1: docs/monitor.md, "Settings")."""
    share = np.zeros(calibrations[0].fast.shape)
    n_eff = np.ones(calibrations[0].fast.shape)
    for cal in calibrations:
        fast2 = cal.fast ** 2 * cal.V[-1]
        w = cal.W[-1]
        tot = fast2 + w
        share = np.maximum(share, np.divide(w, tot, out=np.zeros_like(tot), where=tot > 0))
        n_eff = np.maximum(n_eff, 1.0 / np.maximum(cal.V[-1], 1e-12))
    # ... and only where a memory averages: in full from WHITE_SAMPLES independent samples of
    # the fast part, none at one (rows minutes apart: each memory a single sample, a snapshot)
    averages = np.clip((n_eff - 1.0) / (WHITE_SAMPLES - 1.0), 0.0, 1.0)
    return slope * (1.0 + (white_slope - 1.0) * np.maximum(1.0 - 2.0 * share, 0.0) * averages)


WHITE_SAMPLES = 10.0
"""The independent samples of its fast part (1 / V in the long run) a memory must average for
its channel's memberships to be sharpened in full (:func:`membership_slopes`): the slow
memory holds 200 at 1 Hz, 20 at 0.1 Hz, 3.4 at one row a minute and 1 at one row in 10 min."""
