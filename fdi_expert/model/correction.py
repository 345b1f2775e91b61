"""The grey-box residual correction: what the paper's equations leave, learned once on healthy data.

The physical model (eq. 1-14) stays the backbone: signatures, Table I and the knowledge base
come from it. On a real engine its structural error is not white noise but a smooth bias over
the operating point (another boost law, another combustion law, cylinder-to-cylinder spread).
After ``identify`` has fitted the constants, it learns, from the same healthy rows, a low-order
polynomial of each estimated channel's residual over the operating point (speed, rack, and the
charge air when logged), in normalised coordinates ``u = (x - center) / scale``::

    estimate_c(x) = physical_c(x) + w(d) * sum_k coef_ck * prod_j u_j ** powers_kj

Its degree (0: a constant bias, up to 3) and ridge penalty are chosen by cross-validation
blocked by operating region (``GroupKFold`` over regions of 100 rpm x 5 % rack, never random
rows, so the score is that of an operating point the fit has not seen). It is learned once and
never online: it cannot absorb a fault. Outside the identified envelope it fades out, ``w(d) =
max(0, 1 - d)`` with ``d`` the distance outside in units of :data:`FADE_SCALE`, while the
uncertainty grows (:mod:`fdi_expert.model.uncertainty`); far outside the point is
indeterminate, as without a correction. Hybrid residual generators of this kind (a physical
model with a data-driven correction of what it leaves) follow Jung et al., "Residual
generation using physically-based grey-box recurrent neural networks" and "Combining
model-based diagnosis and data-driven anomaly classifiers" (Control Engineering Practice,
2018), and Wohlthan et al. (J. Sens. Sens. Syst., 2022); with 600 to 100,000 healthy rows a
low-order polynomial with blocked cross-validation is the part of those designs that is
identifiable here.

Evaluation is numpy only; fitting (:func:`fit_correction`) uses scikit-learn and is imported
by ``identify`` alone.

>>> import numpy as np
>>> p = Polynomial(("engine_speed",), (1500.0,), (300.0,), ((0,), (1,)), (2.0, 0.5))
>>> p({"engine_speed": np.array([1500.0, 1800.0])}).tolist()
[2.0, 2.5]
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..arrays import nan0

FADE_SCALE: dict[str, float] = {"engine_speed": 100.0, "rack_position": 5.0,
                                "charge_air_pressure": 0.2, "charge_air_temp": 5.0}
"""Distance scale (edge units) outside the identified envelope: the correction is gone one
scale outside, and the uncertainty has grown by the model error's size."""

DEGREES = (0, 1, 2, 3)
ALPHAS = (1e-3, 1e-1, 3.0)


@dataclass(frozen=True, slots=True)
class Polynomial:
    """sum_k coef_k prod_j ((x_j - center_j) / scale_j) ** powers_kj; ``powers`` (n_terms, n_features)."""

    features: tuple[str, ...]
    center: tuple[float, ...]
    scale: tuple[float, ...]
    powers: tuple[tuple[int, ...], ...]
    coef: tuple[float, ...]

    def __call__(self, x: Mapping[str, np.ndarray]) -> np.ndarray:
        first = np.asarray(x[self.features[0]], dtype=float) if self.features else np.zeros(1)
        u = np.stack([(np.asarray(x[f], dtype=float) - c) / s
                      for f, c, s in zip(self.features, self.center, self.scale)], axis=-1) \
            if self.features else np.zeros(first.shape + (0,))
        P = np.asarray(self.powers, dtype=float).reshape(len(self.coef), len(self.features))
        out = np.zeros(first.shape)
        for k, cf in enumerate(self.coef):
            term = np.full(first.shape, cf)
            for j in range(len(self.features)):
                if P[k, j]:
                    term = term * u[..., j] ** P[k, j]
            out = out + term
        return out

    @property
    def degree(self) -> int:
        return int(max((sum(p) for p in self.powers), default=0))

    def to_dict(self) -> dict[str, Any]:
        return {"powers": [list(p) for p in self.powers], "coef": list(self.coef)}


@dataclass(frozen=True, slots=True)
class ChannelCorrection:
    """The correction of one channel and what cross-validation measured (edge units)."""

    channel: str
    poly: Polynomial
    alpha: float
    rms_before: float           # held-out RMS of the physical model's residual
    rms_after: float            # held-out RMS with the correction (blocked cross-validation)


@dataclass(frozen=True, slots=True)
class Correction:
    """Per-channel corrections over shared normalised features."""

    features: tuple[str, ...]
    center: tuple[float, ...]
    scale: tuple[float, ...]
    channels: Mapping[str, ChannelCorrection] = field(default_factory=dict)

    def apply(self, inputs: Mapping[str, np.ndarray], distance: np.ndarray
              ) -> dict[str, np.ndarray]:
        """{channel: correction (n,)}: the polynomial, faded out by the distance outside the
        identified envelope (0 one fade scale outside)."""
        w = np.clip(1.0 - nan0(distance, 1.0), 0.0, 1.0)
        return {ch: w * c.poly(inputs) for ch, c in self.channels.items()}


@dataclass(frozen=True, slots=True)
class Support:
    """Where the healthy data were: operating points in fade scales (:data:`FADE_SCALE`), a
    few hundred at most; :meth:`distance` is a point's distance to the nearest of them."""

    features: tuple[str, ...]
    points: np.ndarray                   # (m, n_features), each feature divided by its scale

    def distance(self, inputs: Mapping[str, np.ndarray]) -> np.ndarray:
        first = np.asarray(inputs[self.features[0]], dtype=float)
        if self.points.size == 0:
            return np.zeros(first.shape)
        X = np.stack([np.asarray(inputs[f], dtype=float) / FADE_SCALE[f]
                      if f in inputs and inputs[f] is not None else np.full(first.shape, np.nan)
                      for f in self.features], axis=-1)
        use = [j for j in range(len(self.features)) if np.isfinite(X[..., j]).all()]
        d = np.full(first.shape, np.inf)
        P = self.points[:, use]
        Xu = X[..., use].reshape(-1, len(use))
        for a in range(0, Xu.shape[0], 4096):
            blk = Xu[a:a + 4096]
            dist = np.sqrt(((blk[:, None, :] - P[None, :, :]) ** 2).sum(axis=-1)).min(axis=1)
            d.reshape(-1)[a:a + 4096] = dist
        return d


def support_of(inputs: Mapping[str, np.ndarray], *, resolution: float = 0.25,
               max_points: int = 400) -> Support:
    """The support of healthy rows: their operating points rounded to ``resolution`` fade
    scales, distinct, thinned to ``max_points``."""
    feats = tuple(inputs)
    X = np.stack([np.asarray(inputs[f], dtype=float) / FADE_SCALE[f] for f in feats], axis=1)
    pts = np.unique(np.round(X / resolution) * resolution, axis=0)
    if len(pts) > max_points:
        pts = pts[np.linspace(0, len(pts) - 1, max_points).astype(int)]
    return Support(feats, pts)


def fold_distance(inputs: Mapping[str, np.ndarray], groups: np.ndarray) -> np.ndarray:
    """For each row, its distance (fade scales) to the rows of the other operating regions:
    how far the fit that predicted it (leaving its region out) had to reach."""
    feats = tuple(inputs)
    X = np.stack([np.asarray(inputs[f], dtype=float) / FADE_SCALE[f] for f in feats], axis=1)
    out = np.zeros(X.shape[0])
    ids = np.unique(groups)
    if ids.size < 2:
        return out
    for g in ids:
        te = np.flatnonzero(groups == g)
        P = np.unique(np.round(X[groups != g] * 4) / 4, axis=0)
        for a in range(0, te.size, 2048):
            blk = X[te[a:a + 2048]]
            out[te[a:a + 2048]] = np.sqrt(((blk[:, None, :] - P[None]) ** 2).sum(-1)).min(axis=1)
    return out


def _design(u: np.ndarray, powers: np.ndarray) -> np.ndarray:
    """Monomials of u (n, F) for ``powers`` (T, F): shape (n, T)."""
    out = np.ones((u.shape[0], powers.shape[0]))
    for k in range(powers.shape[0]):
        for j in range(powers.shape[1]):
            if powers[k, j]:
                out[:, k] *= u[:, j] ** powers[k, j]
    return out


def operating_groups(inputs: Mapping[str, np.ndarray], *, radius: float = 0.5) -> np.ndarray:
    """Operating region of each row (rows in time order): stretches of rows whose point stays
    within ``radius`` fade scales of where the stretch began, then stretches whose centres lie
    within ``radius`` of one another merged (union-find). Two holds at the same point are one
    region, and a hold whose noise straddles a cell boundary is not split: leaving a region
    out of a fit leaves nothing of it in."""
    import pandas as pd

    feats = tuple(inputs)
    X = np.stack([pd.Series(np.asarray(inputs[f], dtype=float)).rolling(5, center=True,
                  min_periods=1).median().to_numpy() / FADE_SCALE[f] for f in feats], axis=1)
    n = X.shape[0]
    stretch = np.zeros(n, dtype=int)
    start = X[0] if n else np.zeros(len(feats))
    k = 0
    for i in range(1, n):
        if np.sqrt(np.sum((X[i] - start) ** 2)) > radius:
            k += 1
            start = X[i]
        stretch[i] = k
    centres = np.array([X[stretch == j].mean(axis=0) for j in range(k + 1)])
    parent = list(range(k + 1))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a in range(k + 1):
        d = np.sqrt(((centres[a + 1:] - centres[a]) ** 2).sum(axis=1))
        for b in np.flatnonzero(d <= radius) + a + 1:
            parent[find(int(b))] = find(a)
    roots = np.array([find(j) for j in range(k + 1)])
    _, ids = np.unique(roots, return_inverse=True)
    return ids.reshape(-1)[stretch]


def region_groups(inputs: Mapping[str, np.ndarray]) -> np.ndarray:
    """Operating region of each row: cells of one :data:`FADE_SCALE` per feature (100 rpm x 5 %
    rack, 0.2 bar, 5 K), numbered; the blocks of the cross-validation."""
    keys = np.stack([np.floor(np.asarray(inputs[f], dtype=float) / FADE_SCALE[f])
                     for f in inputs], axis=1)
    _, groups = np.unique(keys, axis=0, return_inverse=True)
    return groups.reshape(-1)


def fit_correction(inputs: Mapping[str, np.ndarray], residuals: Mapping[str, np.ndarray], *,
                   rows: np.ndarray, groups: np.ndarray, max_degree: int = 3,
                   lag: Callable[[np.ndarray, str], np.ndarray] | None = None,
                   lagged: frozenset[str] = frozenset()
                   ) -> tuple[Correction, dict[str, np.ndarray]]:
    """Fit one correction per channel; also return the cross-validated residuals.

    Parameters
    ----------
    inputs : {feature: (N,)}
        Operating point of each healthy row, in time order (edge units).
    residuals : {channel: (N,)}
        Measured minus physical estimate, same rows (for the ``lagged`` channels, against the
        thermocouple-lagged estimate).
    rows : (N,) bool
        The rows to fit on (not in a fast transient).
    groups : (n_rows,) int
        Operating region of each fitted row (:func:`region_groups`): cross-validation leaves
        whole regions out.
    lag : callable, optional
        ``lag(D, channel)``: the channel's thermocouple lag over the N rows (columns of an
        (N, k) array): the correction of a ``lagged`` channel is seen through it, as its
        estimate is.

    Returns
    -------
    (Correction, {channel: (n_rows,) residual after the chosen correction, each region
    predicted by a fit without it (its cross-validation fold)})
    """
    from sklearn.linear_model import Ridge
    from sklearn.model_selection import GroupKFold
    from sklearn.preprocessing import PolynomialFeatures

    feats = tuple(inputs)
    X = np.stack([np.asarray(inputs[f], dtype=float) for f in feats], axis=1)
    Xr = X[rows]
    center = Xr.mean(axis=0)
    scale = np.maximum(Xr.std(axis=0), np.array([FADE_SCALE[f] for f in feats]))
    U = (X - center) / scale
    n_groups = int(np.unique(groups).size)
    folds = min(5, n_groups)
    all_powers = PolynomialFeatures(max_degree).fit(U[:1]).powers_
    D_all = _design(U, all_powers)
    splits = list(GroupKFold(n_splits=folds).split(Xr, groups=groups)) if folds >= 2 else []
    out: dict[str, ChannelCorrection] = {}
    cv_res: dict[str, np.ndarray] = {}
    for ch, r_all in residuals.items():
        r = np.asarray(r_all, dtype=float)[rows]
        base = (lag(D_all, ch) if lag is not None and ch in lagged else D_all)[rows]
        # no correction at all is a candidate too: a correction must earn its place on data it
        # has not seen
        scores: list[tuple[float, int, float, np.ndarray]] = [
            (float(np.sqrt(np.mean(r ** 2))), -1, 0.0, r.copy())]
        for deg in DEGREES:
            if deg > max_degree or (deg > 0 and folds < 2):
                continue
            k = int(np.sum(all_powers.sum(axis=1) <= deg))
            # a design with more terms than regions cannot be checked region by region
            if deg > 0 and k > max(n_groups - 1, 1):
                continue
            D = base[:, :k]
            for alpha in (ALPHAS if deg > 0 else (0.0,)):
                pred = np.empty_like(r)
                if splits:
                    for tr, te in splits:
                        pred[te] = D[te] @ _ridge(D[tr], r[tr], alpha, Ridge)
                else:
                    pred[:] = r.mean()
                res = r - pred
                scores.append((float(np.sqrt(np.mean(res ** 2))), deg, alpha, res))
        lowest = min(sc[0] for sc in scores)
        # the simplest design within 2 % of the best held-out RMS
        best = next(sc for sc in sorted(scores, key=lambda sc: (sc[1], -sc[2]))
                    if sc[0] <= 1.02 * lowest)
        rms, deg, alpha, res = best
        if deg < 0:                      # the physical model alone does best
            cv_res[ch] = r.copy()
            continue
        k = int(np.sum(all_powers.sum(axis=1) <= deg))
        coef = _ridge(base[:, :k], r, alpha, Ridge)
        poly = Polynomial(feats, tuple(map(float, center)), tuple(map(float, scale)),
                          tuple(tuple(int(v) for v in p) for p in all_powers[:k]),
                          tuple(float(c) for c in coef))
        out[ch] = ChannelCorrection(ch, poly, float(alpha), float(np.sqrt(np.mean(r ** 2))), rms)
        cv_res[ch] = res
    return Correction(feats, tuple(map(float, center)), tuple(map(float, scale)), out), cv_res


def _ridge(D: np.ndarray, r: np.ndarray, alpha: float, Ridge: Any) -> np.ndarray:
    """Coefficients for the columns of D (its first column is the constant): a ridge fit of
    the other columns with an unpenalised intercept."""
    if D.shape[1] == 1:
        return np.array([float(np.mean(r))])
    m = Ridge(alpha=alpha, fit_intercept=True).fit(D[:, 1:], r)
    return np.r_[float(m.intercept_), m.coef_]


def refit_correction(c: Correction, inputs: Mapping[str, np.ndarray],
                     residuals: Mapping[str, np.ndarray], *, rows: np.ndarray,
                     lag: Callable[[np.ndarray, str], np.ndarray] | None = None,
                     lagged: frozenset[str] = frozenset()) -> Correction:
    """The same designs (features, centre, scale, each channel's monomials and ridge penalty)
    with their coefficients fitted on ``rows`` only: a cross-validation fold's correction."""
    from sklearn.linear_model import Ridge

    U = _normalised(c, inputs)
    out: dict[str, ChannelCorrection] = {}
    for ch, cc in c.channels.items():
        D = _design(U, np.asarray(cc.poly.powers, dtype=int).reshape(len(cc.poly.coef), -1))
        base = lag(D, ch) if lag is not None and ch in lagged else D
        r = np.asarray(residuals[ch], dtype=float)
        coef = _ridge(base[rows], r[rows], cc.alpha, Ridge)
        out[ch] = ChannelCorrection(ch, Polynomial(cc.poly.features, cc.poly.center,
                                                   cc.poly.scale, cc.poly.powers,
                                                   tuple(float(v) for v in coef)),
                                    cc.alpha, cc.rms_before, cc.rms_after)
    return Correction(c.features, c.center, c.scale, out)


def correction_values(c: Correction, inputs: Mapping[str, np.ndarray], *,
                      lag: Callable[[np.ndarray, str], np.ndarray] | None = None,
                      lagged: frozenset[str] = frozenset()) -> dict[str, np.ndarray]:
    """{channel: the correction at every row (N,)}, seen through the thermocouple lag for the
    ``lagged`` channels (inside the data: no fade)."""
    U = _normalised(c, inputs)
    out = {}
    for ch, cc in c.channels.items():
        D = _design(U, np.asarray(cc.poly.powers, dtype=int).reshape(len(cc.poly.coef), -1))
        base = lag(D, ch) if lag is not None and ch in lagged else D
        out[ch] = base @ np.asarray(cc.poly.coef)
    return out


def _normalised(c: Correction, inputs: Mapping[str, np.ndarray]) -> np.ndarray:
    X = np.stack([np.asarray(inputs[f], dtype=float) for f in c.features], axis=1)
    return (X - np.asarray(c.center)) / np.asarray(c.scale)
