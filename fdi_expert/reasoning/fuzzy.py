"""Fuzzification of normalised residuals z = (r - bias) / sigma into decrease / normal / increase.

``increase`` is scikit-fuzzy's sigmoid ``sigmf(z, b=threshold_z, c=slope)``, ``decrease`` its
mirror ``sigmf(-z, threshold_z, slope)`` and ``normal`` the rest, so the three sum to 1. The
formula is evaluated here with numpy (importing skfuzzy costs ~0.4 s); tests check it against
``skfuzzy.membership.sigmf``.
"""

from __future__ import annotations

import numpy as np


def sigmf(x, b: float, c: float | np.ndarray):
    """scikit-fuzzy's sigmoid membership 1 / (1 + exp(-c (x - b))), written as
    (1 + tanh(c (x - b) / 2)) / 2: the same function, faster, and never overflows."""
    return 0.5 + 0.5 * np.tanh((0.5 * c) * (x - b))


def memberships(z, *, threshold_z: float, slope: float | np.ndarray) -> np.ndarray:
    """Memberships of z, shape z.shape + (3,): (decrease, normal, increase); NaN stays NaN.
    ``slope`` one number, or one per channel (the last axis of z)."""
    z = np.asarray(z, dtype=float)
    # clipped: memberships are 0 or 1 long before; exp stays finite (np.minimum/np.maximum:
    # np.clip's wrapper costs more than the work on the one row of a stream)
    zc = np.minimum(np.maximum(z, -100.0), 100.0)
    inc = sigmf(zc, threshold_z, slope)
    dec = sigmf(-zc, threshold_z, slope)
    out = np.empty(z.shape + (3,))                 # filled in place: np.stack is 10x slower
    out[..., 0] = dec
    out[..., 2] = inc
    np.maximum(1.0 - inc - dec, 0.0, out=out[..., 1])
    out[~np.isfinite(z)] = np.nan
    return out
