"""The slow wander of real exhaust temperatures, for the campaign's engines of other physics.

A ship's main engine under way (seven months of 30-s samples, a centred 2 h mean removed:
docs/engines.md) shows exhaust temperatures wandering with a std of 1.6-1.9 K, an
autocorrelation of 0.98 at 30 s, 0.83 at 2 min, 0.51 at 5 min, 0.16 at 10 min and about 0 at
20 min; 10-min means still vary by 1.5 K and 1-h means by 0.6 K. Part of it is shared by all
cylinders (load, weather, sea state), part is each cylinder's own.

The process here is the sum of two critically damped second-order processes (white noise
through two equal first-order lags), each with the autocorrelation ``(1 + t/tau) exp(-t/tau)``:
55 % of the variance with tau = 160 s and 45 % with tau = 1370 s. A single one (tau = 181 s)
has the right raw autocorrelation but, measured as the facts were (the centred 2 h mean
removed), too little of it at 10 min (0.05) and 1-h means too small (0.28 of the std); the sum
gives, so measured, 0.99 / 0.85 / 0.49 / 0.17 / -0.02 and 10-min and 1-h means at 0.83 and
0.36 of the std (1.46 K and 0.63 K at 1.75 K). The std an engine is given
(:attr:`Wander.std_K`) is the one the facts measure, after the 2 h mean is removed; the
process's own std is larger by :func:`raw_per_detrended` (1.26).

Shares: :attr:`Wander.shared` (60 %) of the variance is one process common to all eight
temperatures, the rest each cylinder's own; each turbine inlet has the shared part and the mean
of its bank's own parts. Every series starts from the stationary distribution (no settling),
and is exact at any sampling period (the discretisation of the linear stochastic system, not
a finite-difference step); independent snapshots get independent stationary draws.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

N_OWN = 6                 # one own process per cylinder
BANKS = ((0, 1, 2), (3, 4, 5))
DETREND_S = 7200.0        # the centred mean the facts removed
TAUS_S = (160.0, 1370.0)  # the two components' time constants
WEIGHTS = (0.55, 0.45)    # their shares of the variance


@dataclass(frozen=True, slots=True)
class Wander:
    """The wander of one engine's eight temperatures (K).

    ``std_K`` is the std after a centred 2 h mean is removed (what the facts give, 1.6-1.9 K);
    ``shared`` the share of the variance common to all eight; ``taus_s`` and ``weights`` the
    time constants of the two critically damped components and their shares of the variance.
    """

    std_K: float
    shared: float = 0.6
    taus_s: tuple[float, ...] = TAUS_S
    weights: tuple[float, ...] = WEIGHTS

    @property
    def raw_std_K(self) -> float:
        """The std of the process itself (the long-run variance healthy residuals carry)."""
        return self.std_K * raw_per_detrended(self.taus_s, self.weights)


def acf(lag_s: np.ndarray | float, *, taus_s: tuple[float, ...] = TAUS_S,
        weights: tuple[float, ...] = WEIGHTS) -> np.ndarray:
    """The process's autocorrelation at ``lag_s``.

    >>> [round(float(acf(t, taus_s=(181.0,), weights=(1.0,))), 3) for t in (30, 120, 300, 600)]
    [0.988, 0.857, 0.507, 0.157]
    """
    t = np.abs(np.asarray(lag_s, dtype=float))
    out = np.zeros_like(t)
    for tau, w in zip(taus_s, weights):
        out = out + w * (1.0 + t / tau) * np.exp(-t / tau)
    return out


@lru_cache(maxsize=8)
def raw_per_detrended(taus_s: tuple[float, ...], weights: tuple[float, ...], *,
                      dt_s: float = 30.0) -> float:
    """The process's std over its std once a centred 2 h mean is removed (sampled at 30 s, as
    the facts were).

    >>> round(raw_per_detrended((160.0, 1370.0), (0.55, 0.45)), 2)
    1.26
    """
    w = int(round(DETREND_S / dt_s)) + 1
    g = -np.ones(w) / w
    g[w // 2] += 1.0                               # x minus its centred mean
    k = np.arange(-(w - 1), w)
    gg = np.correlate(g, g, mode="full")           # the filter's own autocorrelation
    var = float(np.sum(gg * acf(k * dt_s, taus_s=taus_s, weights=weights)))
    return float(1.0 / np.sqrt(var))


def _transition(dt: float, tau: float) -> tuple[np.ndarray, np.ndarray]:
    """(F, chol Q) of one critically damped process with unit output variance over ``dt``: the
    states (first lag, second lag) have the stationary covariance [[2, 1], [1, 1]]."""
    S = np.array([[2.0, 1.0], [1.0, 1.0]])
    F = np.exp(-dt / tau) * np.array([[1.0, 0.0], [dt / tau, 1.0]])
    Q = S - F @ S @ F.T
    Q = 0.5 * (Q + Q.T) + 1e-15 * np.eye(2)
    return F, np.linalg.cholesky(Q)


def _critical(time: np.ndarray, tau: float, m: int, rng: np.random.Generator) -> np.ndarray:
    """``m`` independent unit-variance critically damped processes on ``time`` (N, m), each
    started from its stationary distribution."""
    from scipy.signal import lfilter
    n = time.size
    S_chol = np.linalg.cholesky(np.array([[2.0, 1.0], [1.0, 1.0]]))
    x0 = rng.normal(size=(m, 2)) @ S_chol.T
    out = np.empty((n, m))
    if n == 0:
        return out
    out[0] = x0[:, 1]
    if n == 1:
        return out
    dts = np.diff(time)
    z = rng.normal(size=(n - 1, m, 2))
    if np.allclose(dts, dts[0], rtol=1e-9, atol=1e-9):
        F, L = _transition(float(dts[0]), tau)
        e = z @ L.T                                     # (n-1, m, 2)
        phi, c = F[0, 0], F[1, 0]
        x1 = np.empty((n, m))
        x1[0] = x0[:, 0]
        x1[1:] = lfilter([1.0], [1.0, -phi], e[:, :, 0], axis=0, zi=phi * x0[None, :, 0])[0]
        u = c * x1[:-1] + e[:, :, 1]
        out[1:] = lfilter([1.0], [1.0, -phi], u, axis=0, zi=phi * x0[None, :, 1])[0]
        return out
    x = x0
    cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
    for k, dt in enumerate(dts):
        key = float(dt)
        if key not in cache:
            cache[key] = _transition(max(key, 0.0), tau)
        F, L = cache[key]
        x = x @ F.T + z[k] @ L.T
        out[k + 1] = x[:, 1]
    return out


def _combine(shared: np.ndarray, own: np.ndarray, wander: Wander) -> np.ndarray:
    """Eight temperatures (N, 8) from the unit shared process (N,) and the own ones (N, 6)."""
    a, b = np.sqrt(wander.shared), np.sqrt(1.0 - wander.shared)
    cyl = a * shared[:, None] + b * own
    turb = [a * shared + b * own[:, list(bank)].mean(axis=1) for bank in BANKS]
    return wander.raw_std_K * np.column_stack([cyl, *turb])


def wander_series(time: np.ndarray, wander: Wander, rng: np.random.Generator) -> np.ndarray:
    """The wander of the eight temperatures (exhaust 1-6, turbine inlets flywheel, gear) on a
    time series (N, 8), stationary from the first row, exact at any sampling period."""
    t = np.asarray(time, dtype=float)
    unit = np.zeros((t.size, 1 + N_OWN))
    for tau, w in zip(wander.taus_s, wander.weights):
        unit += np.sqrt(w) * _critical(t, tau, 1 + N_OWN, rng)
    return _combine(unit[:, 0], unit[:, 1:], wander)


def wander_draws(n: int, wander: Wander, rng: np.random.Generator) -> np.ndarray:
    """Independent stationary draws of the wander (n, 8): snapshots taken far apart."""
    unit = rng.normal(size=(n, 1 + N_OWN))
    return _combine(unit[:, 0], unit[:, 1:], wander)


def detrended_statistics(x: np.ndarray, *, dt_s: float) -> dict[str, float]:
    """What the facts measure on a series sampled every ``dt_s``: the centred 2 h mean removed,
    its std, its autocorrelation at 30 s, 2, 5, 10 and 20 min, and the std of its 10-min and
    1-h means (docs/engines.md)."""
    w = int(round(DETREND_S / dt_s)) + 1
    mean = np.convolve(x, np.ones(w) / w, mode="same")
    r = (x - mean)[w:-w]
    out = {"std": float(r.std())}
    for lag in (30, 120, 300, 600, 1200):
        k = int(round(lag / dt_s))
        out[f"acf_{lag}s"] = float(np.corrcoef(r[:-k], r[k:])[0, 1])
    for span in (600, 3600):
        k = int(round(span / dt_s))
        out[f"means_{span}s"] = float(r[:r.size // k * k].reshape(-1, k).mean(axis=1).std())
    return out


__all__ = ["Wander", "acf", "detrended_statistics", "raw_per_detrended", "wander_draws",
           "wander_series"]
