"""Normalising residuals: bias, scale, and the common mode of input-sensor noise.

On a healthy engine the residuals of power and of the eight temperatures move together
(engine-facts note 9): speed and rack are measured with noise, and 0.3 % of rack travel moves
the estimated fuel flow by about 0.5 %. In the reference model's healthy data the temperatures
correlate at 0.9 and power at 0.5. Treated as independent, one noisy rack sample would read as
a small fuel-flow fault on nine channels at once.

The healthy correlation matrix (written by ``identify`` into the model file) is summarised by
one common factor, z = g f + e, with loadings g (the leading eigenvector, scaled) and
independent parts e of variance psi = 1 - g^2. For each snapshot the common-mode score f is
estimated by generalised least squares with a N(0, 1) prior,

    f_hat = (sum_c g_c z_c / psi_c) / (1 + sum_c g_c^2 / psi_c),

and *clipped to the band healthy input noise can explain* (|f| <= ``CommonMode.limit``,
default 3). What lies inside the band is removed; a fault that moves the fuel flow further
than input noise could (F4-F6, F2) keeps the rest. Each channel loses it only as far as it
moved in that direction itself (``m_c``, the smaller of g_c clip(f_hat) and z_c when they
agree in sign, 0 when they do not). The evidence per channel is then

    z*_c = (z_c - m_c) / sqrt(psi_c)

which is close to independent N(0, 1) on healthy data, so the network's independence
assumption holds. Unobserved channels (NaN) drop out of the estimate.

>>> import numpy as np
>>> R = np.full((3, 3), 0.81) + np.diag([0.19] * 3)        # three channels, one factor g = 0.9
>>> cm = CommonMode.from_correlation(R)
>>> np.round(cm.loadings, 3).tolist()
[0.9, 0.9, 0.9]
>>> zs, f = cm.remove(np.array([[2.0, 2.0, 2.0]]))        # a common shift is input noise
>>> (np.round(zs, 6) + 0.0).tolist(), round(float(f[0]), 3)
([[0.0, 0.0, 0.0]], 2.222)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arrays import nan0, row_nanmedian

LOADING_MIN = 0.3         # channels that load on the factor enter its estimate
MIN_PSI = 0.04            # an independent part of at least 20 % of the channel's std


@dataclass(frozen=True, slots=True)
class CommonMode:
    """One-factor model of healthy residual correlation. ``loadings`` shape (n_channels,)."""

    loadings: np.ndarray
    psi: np.ndarray
    limit: float = 3.0

    @classmethod
    def from_correlation(cls, corr: np.ndarray, *, limit: float = 3.0) -> CommonMode:
        corr = np.asarray(corr, dtype=float)
        w, v = np.linalg.eigh(corr)
        g = v[:, -1] * np.sqrt(max(w[-1], 0.0))
        if g.sum() < 0:
            g = -g
        # one-factor refinement: a few iterations of principal-axis factoring
        for _ in range(20):
            psi = np.clip(1.0 - g ** 2, MIN_PSI, 1.0)
            w, v = np.linalg.eigh(corr - np.diag(psi))
            g = v[:, -1] * np.sqrt(max(w[-1], 0.0))
            g = -g if g.sum() < 0 else g
        g = np.clip(g, -np.sqrt(1 - MIN_PSI), np.sqrt(1 - MIN_PSI))
        return cls(g, 1.0 - g ** 2, limit)

    @classmethod
    def none(cls, n: int) -> CommonMode:
        return cls(np.zeros(n), np.ones(n), 0.0)

    def score(self, z: np.ndarray) -> np.ndarray:
        """Robust common-mode score, shape (n,), from z of shape (n, n_channels); 0 if none loads."""
        load = np.abs(self.loadings) >= LOADING_MIN
        if not load.any():
            return np.zeros(len(z))
        ratio = z[:, load] / self.loadings[load]
        fin = np.isfinite(ratio)
        full = fin.all(axis=1)
        out = np.zeros(len(z))
        if full.any():                                        # every channel seen: sorted
            r = np.sort(ratio[full], axis=1)                  # middle (np.median, cheaper on
            m = r.shape[1]                                    # the few rows of a stream)
            out[full] = 0.5 * (r[:, (m - 1) // 2] + r[:, m // 2])
        part = ~full & fin.any(axis=1)
        if part.any():
            out[part] = row_nanmedian(ratio[part])
        return out

    def remove(self, z: np.ndarray, extra: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
        """(z*, f_hat): residuals with the healthy common mode removed, and the raw score.

        Each channel loses the common mode only as far as it moved in that direction itself:
        removing input noise never creates a deviation of the opposite sign (temperatures that
        all rise while the power stays put are not input noise, and must not make the power
        look low). ``extra`` (shape of z) is the variance, in units of z, of a part of the
        residual outside the one-factor model (the model's own error): it is independent per
        channel, so what remains is divided by ``sqrt(psi + extra)``, not amplified as noise.
        """
        z = np.asarray(z, dtype=float)
        f = self.score(z)
        fc = np.minimum(np.maximum(f, -self.limit), self.limit)           # clip, cheaper
        delta = self.loadings * fc[:, None]
        with np.errstate(invalid="ignore"):
            removed = np.sign(delta) * np.minimum(np.abs(delta),
                                                  np.maximum(np.sign(delta) * z, 0.0))
        var = self.psi if extra is None else self.psi + nan0(extra)
        return (z - np.where(np.isfinite(z), removed, 0.0)) / np.sqrt(var), f


def common_mode_of(model, channels: tuple[str, ...]) -> CommonMode:
    """The healthy common mode of the model file's residual correlation, on ``channels``."""
    f = model.file
    idx = [f.correlation_channels.index(ch) if ch in f.correlation_channels else -1
           for ch in channels]
    corr = np.eye(len(channels))
    for a, i in enumerate(idx):
        for b, j in enumerate(idx):
            if i >= 0 and j >= 0:
                corr[a, b] = f.correlation[i, j]
    return CommonMode.from_correlation(corr)
