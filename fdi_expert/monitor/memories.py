"""The monitor's memories and the evidence they give (stages, as in :mod:`.stages`).

* :func:`memories`: two EWMA memories per channel, not updated during transients, the hold-off
  after them and after every restart, and where a channel is unobserved; each memory is
  debiased by the number of samples it has seen and normalised by its healthy spread measured
  on the engine's own healthy data (:mod:`.calibration`): no memory can turn a model bias into
  a symptom. When a channel's fast memory has been back inside its healthy band for
  ``reset_s`` while its slow memory still alarms, the slow memory restarts from the fast one's
  reading (a cleared fault ends promptly).
* :func:`change`: the slow memory's departure from the reference of the current operating
  point (a soft fault that appears during steady running stands out of the noise long before
  it stands out of the model error).
* :func:`evidence`: per channel the memory with the larger deviation, its healthy common mode
  removed, scaled so that ``alarm_sigma`` of its spread falls on the knowledge base's
  ``threshold_z``; with the temperatures' shared part kept beside it, where some was taken
  off (:func:`shared_weights`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..arrays import columns, nan0, row_nanmedian
from ..filters import recursion
from ..model.correction import FADE_SCALE
from .calibration import MemoryCalibration
from .context import Context
from .settings import MonitorSettings
from .stages import Clock, Segments
from .state import ChangeState, MemoryState

SHARED_MIX = 0.5     # within the shared band: as likely the wander as a move of them all


class Readings(NamedTuple):
    """The memories of a chunk as the evidence reads them: ``val`` (2, n, C) the fast and the
    slow memory debiased and divided by their fast spread (NaN before a first update), ``q2``
    (2, n, C) their (model error / fast spread)^2, and the slow memory's debiased value and
    fast spread (n, C) for the change detector."""

    val: np.ndarray
    q2: np.ndarray
    x_slow: np.ndarray
    sf_slow: np.ndarray
    val_whole: np.ndarray           # (2, n, C) as ``val``, the temperatures' shared part kept
    removed: np.ndarray             # (n,) bool: a shared part was taken off the temperatures

DEBIAS_TABLE_MAX = 1 << 22      # entries (32 MB) of the largest table :func:`debias` keeps
DEBIAS_CACHE_BYTES = 64 << 20   # the tables kept together (cleared when a new one would pass)
_DEBIAS: dict[float, np.ndarray] = {}


def _debias_length(lam: float) -> int:
    """The first k from which 1 - (1 - lam)^k is 1.0 exactly (the power below 2^-56 rounds
    away), or 0 when there is no such table (``lam`` outside (0, 1], or so small that 1 - lam
    is 1.0)."""
    if not 0.0 < lam <= 1.0:
        return 0
    beta = 1.0 - lam
    if beta >= 1.0:
        return 0
    return 1 if beta == 0.0 else math.ceil(56.0 * math.log(2.0) / -math.log(beta)) + 2


def _debias_table(lam: float, n: int) -> np.ndarray | None:
    """The cached table of ``lam``, made when it is no longer than about four times the ``n``
    elements asked for (a ``lam`` met once on a few elements costs no table)."""
    t = _DEBIAS.get(lam)
    if t is not None:
        return t
    K = _debias_length(lam)
    if not 0 < K <= min(DEBIAS_TABLE_MAX, 4 * n):
        return None
    d = 1.0 - (1.0 - lam) ** np.arange(K + 1)
    if d[-1] != 1.0:
        return None
    if sum(v.nbytes for v in _DEBIAS.values()) + d.nbytes > DEBIAS_CACHE_BYTES:
        _DEBIAS.clear()
    _DEBIAS[lam] = d
    return d


def debias(lam: float, k: np.ndarray) -> np.ndarray:
    """1 - (1 - lam)^k elementwise for an array ``k`` of update counts, the debiasing factor of
    an EWMA after k updates: bit for bit the power's, looked up in a table per ``lam`` once the
    elements asked for are about as many as the table's (the power of every element of a chunk
    was a quarter of the monitor's arithmetic); a few elements (one sample), a ``lam`` met once,
    counts that are not integers or not 0 or more, get the power itself."""
    k = np.asarray(k)
    lam = float(lam)
    t = _debias_table(lam, k.size) if k.dtype.kind in "iu" and k.ndim else None
    if t is None or (k.size and int(k.min()) < 0):
        return 1.0 - (1.0 - lam) ** k
    return t[np.minimum(k.astype(np.int64, copy=False), t.size - 1)]



Returns = tuple[list[tuple[int, int, "bool | np.ndarray", float]], np.ndarray, np.ndarray]
"""What :func:`returns` gives: the segments cut where channels restart, the stale cells and
the last reading of each channel."""


def returns(ctx: Context, st: MemoryState, z: np.ndarray, segments: Segments,
            time: np.ndarray) -> Returns:
    """Where each channel restarts (every channel at a restart of the clock, one channel
    reading again after a gap of its own): :func:`_returns` from the state's last readings;
    the memories restart there, and the clip's window of recent samples starts again."""
    C = z.shape[1]
    seen0 = np.array(st.seen, dtype=float) if len(st.seen) == C else \
        np.full(C, time[0] if z.shape[0] else np.nan)
    return _returns(segments, z, time, seen0, ctx.settings)


def memories(ctx: Context, st: MemoryState, z: np.ndarray, upd: np.ndarray, ret: Returns,
             time: np.ndarray, sigma: np.ndarray, slow_d: np.ndarray, fast_scale: np.ndarray
             ) -> tuple[MemoryState, Readings]:
    """The fast and slow memories at every row, debiased and normalised by their own
    calibration (what the evidence and the change detector read); ``upd`` (n,) the rows that
    update them; ``ret`` where the channels restart (:func:`returns`); ``fast_scale`` (n, C)
    the live noise's factor on their fast part."""
    n, C = z.shape
    S = ctx.settings
    vals = np.full((2, n, C), np.nan)
    whole = np.full((2, n, C), np.nan)
    removed = np.zeros(n, dtype=bool)
    q2s = np.zeros((2, n, C))
    x_slow = np.full((n, C), np.nan)
    sf_slow = np.full((n, C), np.nan)
    y = [np.array(st.y[0], dtype=float), np.array(st.y[1], dtype=float)]
    k = [np.array(st.k[0], dtype=np.int64), np.array(st.k[1], dtype=np.int64)]
    since = np.array(st.normal_since, dtype=float)
    cut, stale, seen = ret
    for a, b, restarted, p in cut:
        if restarted is not False:
            if restarted is True:
                y = [np.zeros(C), np.zeros(C)]
                k = [np.zeros(C, dtype=np.int64), np.zeros(C, dtype=np.int64)]
                since = np.full(C, np.nan)
            else:               # channels back after going without readings: they restart
                for m_ in (y[0], y[1], k[0], k[1]):
                    m_[restarted] = 0
                since[restarted] = np.nan
        gone = stale[a:b]
        fast_cal, slow_cal = ctx.calibration(p)
        lam_f, lam_s = fast_cal.lam, slow_cal.lam
        u = upd[a:b, None] & np.isfinite(z[a:b])
        zz = z[a:b]
        fs = fast_scale[a:b]
        yf, kf = ewma_frozen(y[0], k[0], zz, u, lam_f)
        # the fast memory's normalised reading, and how long it has been normal
        xf, sf_f, q2_f, vf, wf, rf, xf0 = _reading(yf, kf, fast_cal, sigma[a:b], slow_d[a:b],
                                                   fs, ctx, gone)
        nf = xf / (sf_f * np.sqrt(1.0 + q2_f))          # over its whole healthy spread
        nf[kf == 0] = np.nan
        normal = np.abs(nf) < S.reset_band
        sn = _since(since, normal, time[a:b])
        # the fast memory as the slow one is compared with it: its debiased value (the
        # shared part kept) and its spread without the model error both carry
        fast_raw = np.where(kf > 0, xf0, np.nan)
        fast_spread = fast_cal.scale(np.maximum(kf, 1), sigma[a:b], np.zeros_like(zz),
                                     fast_scale=fs)
        ys_, ks_ = _slow_with_resets(y[1], k[1], zz, u, lam_s, xf, sn, time[a:b],
                                     slow_cal, sigma[a:b], slow_d[a:b], S, fs,
                                     fast_raw, fast_spread, lam_f)
        xs_, sf_s, q2_s, vs, ws, rs, _ = _reading(ys_, ks_, slow_cal, sigma[a:b], slow_d[a:b],
                                                  fs, ctx, gone)
        vals[0, a:b], q2s[0, a:b], vals[1, a:b], q2s[1, a:b] = vf, q2_f, vs, q2_s
        whole[0, a:b], whole[1, a:b], removed[a:b] = wf, ws, rf | rs
        x_slow[a:b], sf_slow[a:b] = xs_, sf_s
        # a channel without a reading for longer than its gap: its memories are no evidence
        if gone.any():
            for arr in (vals, whole):
                arr[0, a:b][gone] = np.nan
                arr[1, a:b][gone] = np.nan
            x_slow[a:b][gone] = np.nan
        y = [yf[-1].copy(), ys_[-1].copy()]
        k = [kf[-1].copy(), ks_[-1].copy()]
        since = sn[-1].copy()
    new = MemoryState([y[0].tolist(), y[1].tolist()],          # plain floats and ints (JSON)
                      [k[0].tolist(), k[1].tolist()], since.tolist(), seen.tolist())
    return new, Readings(vals, q2s, x_slow, sf_slow, whole, removed)


def channel_gap_s(S: MonitorSettings, period: float) -> float:
    """How long a channel may go without a reading before its memories stop standing for it
    (s): ``gap_factor`` sampling periods, and at least ``hold_off_s`` (a channel logged or
    broadcast more slowly than the rows, a thermocouple scanner or a slower J1939 message,
    keeps its memories between its readings)."""
    return max(S.gap_factor * period, S.hold_off_s)


def _returns(segments: Segments, z: np.ndarray, time: np.ndarray, seen0: np.ndarray,
             S: MonitorSettings
             ) -> tuple[list[tuple[int, int, bool | np.ndarray, float]], np.ndarray, np.ndarray]:
    """The segments cut where a channel reads again after more than :func:`channel_gap_s`
    without a reading (a gap of its own): (start, end, True for a restart of every channel,
    the channels that restart there (bool (C,)), or False, period); per row and channel
    whether the channel has gone longer than that without a reading (n, C); and the last
    reading of each channel after the rows (C,; NaN: none yet), from ``seen0`` before them."""
    out: list[tuple[int, int, bool | np.ndarray, float]] = []
    stale = np.zeros(z.shape, dtype=bool)
    last = np.where(np.isfinite(seen0), seen0, -np.inf)         # the last reading so far
    for a, b, restarted, p in segments:
        gap = channel_gap_s(S, p)
        fin = np.isfinite(z[a:b])
        if b - a == 1:                      # one row (a stream): the same, without the stack
            prev = last[None, :]
        else:                               # the last reading before each row
            prev = np.maximum.accumulate(
                np.vstack([last, np.where(fin, time[a:b, None], -np.inf)]), axis=0)[:-1]
        t = time[a:b, None]
        back = fin & (t - prev > gap) & np.isfinite(prev)
        here = np.where(fin, t, prev)                            # ... up to each row
        stale[a:b] = (t - here) > gap
        last = here[-1]
        cuts = [int(r) for r in np.flatnonzero(back.any(axis=1)) if r > 0]
        for j, r0 in enumerate([0] + cuts):
            r1 = cuts[j] if j < len(cuts) else b - a
            flag: bool | np.ndarray = bool(restarted) if r0 == 0 else back[r0]
            if r0 == 0 and not restarted and back[0].any():
                flag = back[0]
            out.append((a + r0, a + r1, flag, p))
    return out, stale, np.where(np.isfinite(last), last, seen0)


def change(ctx: Context, st: ChangeState, mem: Readings, z: np.ndarray, upd: np.ndarray,
           speed: np.ndarray, rack: np.ndarray, usable: np.ndarray, clk: Clock,
           time: np.ndarray, sigma: np.ndarray, slow_d: np.ndarray, fast_scale: np.ndarray
           ) -> tuple[ChangeState, np.ndarray]:
    """The slow memory's departure from the reference of the current operating point,
    normalised by the noise of both (and a share of the model error), shape (n, C); NaN where
    there is no reference yet.

    The reference is the mean of the normalised residual over the first ``change_settle_s``
    the engine spends within ``change_radius`` of a point (updated rows only), formed only
    from quiet rows (every memory within ``change_quiet_sigma`` of its healthy spread), and
    only once it has half its window of them, so that a fault present while it forms never
    becomes the baseline. Leaving the neighbourhood starts a new one; a gap, a stop or an
    unusable stretch keeps it when the engine comes back to the same point within
    ``episode_gap_s`` (after a longer one, or at another point, a new one forms).
    """
    S = ctx.settings
    n, C = z.shape
    out = np.full((n, C), np.nan)
    P = columns([speed / FADE_SCALE["engine_speed"], rack / FADE_SCALE["rack_position"]], n)
    nan2 = [float("nan")] * 2
    anchor = list(st.anchor) if len(st.anchor) == 2 else nan2
    a_time = st.anchor_time
    ref = np.array(st.reference, dtype=float) if len(st.reference) == C else np.full(C, np.nan)
    rsum = np.array(st.ref_sum, dtype=float) if len(st.ref_sum) == C else np.zeros(C)
    rn = np.array(st.ref_n, dtype=np.int64) if len(st.ref_n) == C else np.zeros(C, np.int64)
    restart, period = clk.restart, clk.period
    ref_rows = np.full((n, C), np.nan)
    ref_n = np.zeros((n, C))
    r2 = S.change_radius ** 2
    zz = np.where(np.isfinite(z), z, 0.0)
    # quiet rows: every memory inside its healthy spread (the whole of it, model error too)
    whole = np.abs(mem.val) / np.sqrt(1.0 + mem.q2)
    quiet = ~(whole >= S.change_quiet_sigma).any(axis=(0, 2))     # NaN: not beyond it
    since = clk.since_usable
    thresh = 0.5 * S.change_settle_s / period      # a reference needs this many quiet rows
    pos, searched_from = 0, 0
    while pos < n:
        # the next row that starts a new reference: the engine away from the anchor, or back
        # from a restart after more than episode_gap_s (searched in growing windows)
        j, w = n, 1024
        lo = searched_from
        while lo < n:
            hi = min(lo + w, n)
            idx = np.arange(lo, hi)
            if a_time is None:
                hit = usable[idx]
            else:
                d2 = (P[idx, 0] - anchor[0]) ** 2 + (P[idx, 1] - anchor[1]) ** 2
                hit = usable[idx] & ((d2 > r2) | (restart[idx] & ~(since[idx] <= S.episode_gap_s)))
            k = np.flatnonzero(hit)
            if k.size:
                j = int(idx[k[0]])
                break
            lo, w = hi, 2 * w
        if j > pos:                             # rows pos..j-1 with the current anchor
            ref, rsum, rn = _reference(pos, j, ref, rsum, rn, a_time, usable, upd, quiet, z,
                                       zz, time, thresh, S.change_settle_s, ref_rows, ref_n)
        if j < n:                               # a new anchor at row j, its row processed next
            anchor, a_time = [float(P[j, 0]), float(P[j, 1])], float(time[j])
            ref, rsum, rn = np.full(C, np.nan), np.zeros(C), np.zeros(C, np.int64)
        pos, searched_from = j, j + 1
    new = ChangeState(list(anchor), a_time, np.asarray(ref, dtype=float).tolist(),
                      np.asarray(rsum, dtype=float).tolist(),
                      np.asarray(rn, dtype=np.int64).tolist())
    have = np.isfinite(ref_rows).any(axis=1) & usable
    if not have.any():
        return new, out
    ps = period[have]
    for p in (ps[:1] if (ps == ps[0]).all() else np.unique(ps)):
        rows = have & (period == p)
        cal = ctx.calibration(p)[1]
        x, sf = mem.x_slow[rows], mem.sf_slow[rows]
        # the reference's noise: the fast part's over its samples (white-noise bound
        # scaled by the memory's correlation, 1 + 2 sum rho, as V_k carries it)
        infl = cal.V[-1] * (2.0 - cal.lam) / cal.lam
        ref_var = (cal.fast * fast_scale[rows] / sigma[rows]) ** 2 * infl / np.maximum(
            ref_n[rows], 1)
        allow = S.change_allowance * slow_d[rows] / sigma[rows]
        # the wander now and while the reference formed: at most twice its variance apart
        wander = 2.0 * (cal.wander / sigma[rows]) ** 2
        out[rows] = (x - ref_rows[rows]) / np.sqrt(sf ** 2 + ref_var + allow ** 2 + wander)
    return new, out * (S.alarm_sigma / S.change_alarm_sigma)


def _reference(a: int, b: int, ref: np.ndarray, rsum: np.ndarray, rn: np.ndarray,
               a_time: float | None, usable: np.ndarray, upd: np.ndarray, quiet: np.ndarray,
               z: np.ndarray, zz: np.ndarray, time: np.ndarray, thresh: np.ndarray,
               settle_s: float, ref_rows: np.ndarray, ref_n: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows a..b-1 at one anchor: the reference as it forms and holds, written into
    ``ref_rows``/``ref_n``; returns (reference, sum, count) after them. The rows' own rule, in
    array form: while the reference is not formed (its first channel NaN), each usable, updated,
    quiet row adds its finite z to the sum (in row order, as one row after another would), and
    a usable row at least ``settle_s`` after the anchor with enough rows counted forms it (and
    holds it from the first such row whose first channel has a count)."""
    u = usable[a:b]
    if not np.isnan(ref[0]):
        ref_rows[a:b][u] = ref
        ref_n[a:b][u] = rn
        return ref, rsum, rn
    q = u & upd[a:b] & quiet[a:b]
    ok = np.isfinite(z[a:b]) & q[:, None]
    cs = np.cumsum(np.vstack([rsum[None, :], zz[a:b] * ok]), axis=0)[1:]
    cn = rn[None, :] + np.cumsum(ok, axis=0)
    assert a_time is not None or not u.any()
    t_ok = (time[a:b] - a_time >= settle_s) if a_time is not None else np.zeros(b - a, bool)
    cond = u & t_ok & (cn.max(axis=1) >= thresh[a:b])
    hold = np.flatnonzero(cond & (cn[:, 0] > 0))
    f = int(hold[0]) if hold.size else b - a
    k = np.flatnonzero(cond[:f])
    if k.size:                                 # formed with its first channel still NaN
        ref_rows[a + k] = np.where(cn[k] > 0, cs[k] / np.maximum(cn[k], 1), np.nan)
        ref_n[a + k] = cn[k]
    if hold.size:
        ref = np.where(cn[f] > 0, cs[f] / np.maximum(cn[f], 1), np.nan)
        rest = u.copy()
        rest[:f] = False
        ref_rows[a:b][rest] = ref
        ref_n[a:b][rest] = cn[f]
        return ref, cs[f], cn[f]
    if k.size:
        ref = ref_rows[a + k[-1]].copy()
    return ref, cs[-1], cn[-1]


def evidence(ctx: Context, mem: Readings, period: np.ndarray, usable: np.ndarray,
             change: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """Normalised, decorrelated accumulated evidence z*, shape (n, C): per channel, the
    fast memory, the slow memory or the slow memory's change since its reference, which
    ever departs most; and the same with the temperatures' shared part kept, where some was
    taken off (None where none was: :func:`shared_weights`)."""
    if not mem.removed.any():
        return _evidence(ctx, (mem.val,), mem.q2, period, usable, change)[0], None
    z, whole = _evidence(ctx, (mem.val, mem.val_whole), mem.q2, period, usable, change)
    return z, whole


def shared_weights(ctx: Context, mem: Readings) -> np.ndarray:
    """(n, C): the weight of the evidence with the shared part kept, beside the evidence
    without it. Within the band the shared wander explains, a shared move of the
    temperatures is as likely the wander as a fault or a change of conditions that moves
    them all: the temperatures' memberships are the even mixture of both readings, so that
    they neither confirm nor deny a shared move (a leak whose temperature drop the wander
    could hide is not read as a leak with the intake air warmer), while a cylinder that
    stands out of the others shows in both."""
    w = np.zeros((mem.removed.size, len(ctx.channels)))
    rows = np.flatnonzero(mem.removed)
    if rows.size:
        w[rows[:, None], ctx.temp] = SHARED_MIX
    return w


def _evidence(ctx: Context, readings: tuple[np.ndarray, ...], q2s: np.ndarray,
              period: np.ndarray, usable: np.ndarray, change: np.ndarray | None
              ) -> list[np.ndarray]:
    """The evidence of each reading of the memories (``readings``: each (2, n, C)), their
    common mode removed in one call (row by row: the rows of one do not touch another's)."""
    n, C = readings[0].shape[1:]
    # the fast and the slow memory normalised (their own calibration, in memories),
    # decorrelated together (one common mode: the fast correlation of the noise)
    cm = ctx.calibration(float(period[0]) if period.size else 1.0)[0].common_mode
    have_change = change is not None and bool(np.isfinite(change).any())
    stack: list[np.ndarray] = []
    extra: list[np.ndarray] = []
    for vals in readings:
        stack += [vals[0], vals[1]] + ([change] if have_change else [])
        extra += [q2s[0], q2s[1]] + ([np.zeros((n, C))] if have_change else [])
    zs, _ = cm.remove(np.concatenate(stack), extra=np.concatenate(extra))
    parts = len(stack) // len(readings)
    out = []
    for r in range(len(readings)):
        zr = zs[r * parts * n:(r + 1) * parts * n]
        best = zr[:n]
        for part in range(1, parts):
            z = zr[part * n:(part + 1) * n]
            take = np.isnan(best) | (np.abs(nan0(z)) > np.abs(nan0(best)))
            best = np.where(take & np.isfinite(z), z, best)
        best[~usable] = np.nan
        out.append(best * (ctx.dx.kb.membership["threshold_z"] / ctx.settings.alarm_sigma))
    return out


def ewma_frozen(y0: np.ndarray, k0: np.ndarray, z: np.ndarray, u: np.ndarray, lam: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """EWMA down the rows of z (m, C) from y0 (C,), updated only where ``u`` (m, C); frozen
    rows carry the last value. Returns (y, k) at every row, k the updates since the start."""
    m, C = z.shape
    if m == 1:      # one row (a stream): the recursion's one step where updated, else carried
        y1 = np.asarray(y0, dtype=float)[None, :]
        return np.where(u, (1.0 - lam) * y1 + lam * np.asarray(z, dtype=float), y1), \
            k0[None, :] + np.cumsum(u, axis=0)
    k = k0[None, :] + np.cumsum(u, axis=0)
    y = np.empty((m, C))
    cols = np.arange(C)
    # channels with the same update rows are smoothed together
    if u.all():
        y[:] = recursion(y0, z, lam)
        return y, k
    for mask_bytes in {u[:, c].tobytes() for c in cols}:
        sel = [c for c in cols if u[:, c].tobytes() == mask_bytes]
        rows = np.flatnonzero(u[:, sel[0]])
        if rows.size == 0:
            y[:, sel] = y0[sel]
            continue
        vals = recursion(y0[sel], z[np.ix_(rows, sel)], lam)
        pos = np.searchsorted(rows, np.arange(m), side="right") - 1
        carried = vals[np.maximum(pos, 0)]
        y[:, sel] = np.where(pos[:, None] >= 0, carried, y0[sel][None, :])
    return y, k


def shared_removed(ctx: Context, x: np.ndarray, sigma: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Memory values ``x`` (m, C, z units) without the part all temperatures share, as far as
    the shared wander explains it: the median of the temperatures' values (K) clipped to
    ``shared_band`` of the shared wander's std, taken off each (a copy). All the temperatures
    move together with the load, the weather and the intake air; what the shared wander cannot
    explain stays, for the change of conditions (C1) and the faults that move them all.
    Returns (the values, per row whether a shared part was taken off)."""
    cols = ctx.temp
    band = ctx.shared_band
    none = np.zeros(x.shape[0], dtype=bool)
    if cols.size < 4 or band <= 0:
        return x, none
    xk = x[:, cols] * sigma[:, cols]
    fin = np.isfinite(xk)
    enough = fin.sum(axis=1) >= 4
    if not enough.any():
        return x, none
    m = np.zeros(x.shape[0])
    if enough.all() and fin.all():
        m = row_nanmedian(xk)                       # np.median's, at a fraction of its cost
    else:
        m[enough] = row_nanmedian(xk[enough])
    m = np.minimum(np.maximum(m, -band), band)
    out = x.copy()
    out[:, cols] = x[:, cols] - m[:, None] / sigma[:, cols]
    return out, m != 0.0


def _reading(y: np.ndarray, k: np.ndarray, cal: MemoryCalibration, sigma: np.ndarray,
             slow_d: np.ndarray, fast_scale: np.ndarray, ctx: Context | None = None,
             gone: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
    """A memory as read: (debiased value x, its fast spread sf, (model error / sf)^2, x / sf
    with NaN before a first update, x / sf with the shared part kept, per row whether a
    shared part was taken off, the debiased value with the shared part kept); with ``ctx``,
    the temperatures' shared part removed as far as the shared wander explains it
    (:func:`shared_removed`); ``gone`` (m, C): the channels without a reading for longer than
    their gap, left out of it (NaN)."""
    x0 = y / debias(cal.lam, k)
    if gone is not None and gone.any():
        x0 = np.where(gone, np.nan, x0)
    x, removed = shared_removed(ctx, x0, sigma) if ctx is not None else \
        (x0, np.zeros(x0.shape[0], dtype=bool))
    sf, q2 = cal.parts(np.maximum(k, 1), sigma, slow_d, fast_scale=fast_scale)
    v = x / sf
    v[k == 0] = np.nan
    w = v if x is x0 else x0 / sf
    if w is not v:
        w[k == 0] = np.nan
    return x, sf, q2, v, w, removed, x0


def _since(since0: np.ndarray, normal: np.ndarray, t: np.ndarray) -> np.ndarray:
    """For each row and channel, the time the current run of ``normal`` rows started (NaN when
    not normal); ``since0`` carries a run from before."""
    m, C = normal.shape
    if m == 1:                  # one row (a stream): a run continues or starts here
        return np.where(normal, np.where(np.isfinite(since0), since0, t[0]), np.nan)
    prev = np.vstack([np.zeros((1, C), dtype=bool), normal[:-1]])
    start = np.where(normal & ~prev, t[:, None], np.nan)
    # the first row continues a run from before when that run was normal
    start[0] = np.where(normal[0], np.where(np.isfinite(since0), since0, t[0]), np.nan)
    # forward fill within runs
    idx = np.where(np.isfinite(start), np.arange(m)[:, None], -1)
    last = np.maximum.accumulate(idx, axis=0)
    filled = np.take_along_axis(start, np.maximum(last, 0), axis=0)
    return np.where(normal & (last >= 0), filled, np.nan)


def _slow_with_resets(y0: np.ndarray, k0: np.ndarray, z: np.ndarray, u: np.ndarray, lam: float,
                      x_fast: np.ndarray, since: np.ndarray, t: np.ndarray,
                      cal: MemoryCalibration, sigma: np.ndarray, slow_d: np.ndarray,
                      S: MonitorSettings, fast_scale: np.ndarray, fast_raw: np.ndarray,
                      fast_spread: np.ndarray, lam_fast: float
                      ) -> tuple[np.ndarray, np.ndarray]:
    """The slow memory, restarted from the fast memory's reading where the fast memory has been
    normal for ``reset_s`` while the slow one still alarms (from the fast reading as the
    evidence reads it, the temperatures' shared part removed), or where the slow one holds a
    deviation the fast one has left (:func:`_left_behind`: a fault removed, the slow memory
    still full of it; from the fast memory's own value, the one compared). The second rule
    needs a slow memory of more samples than the fast one's time constant (``1 / lam_fast``):
    a younger one, a plain mean of its few samples, can run ahead of the fast one while a
    fault grows. Called under the pipeline's errstate: NaN readings are expected."""
    m, C = z.shape
    y, k = ewma_frozen(y0, k0, z, u, lam)
    zero = np.zeros_like(z)

    def slow_reading(yc: np.ndarray, kc: np.ndarray, start: int, c: int | None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(the slow memory's debiased value, its whole reading, its spread without the model
        error), of every channel (``c`` None) or of channel ``c`` from row ``start``."""
        x = yc / debias(lam, kc)
        if c is None:
            kk = np.maximum(kc, 1)
            return (x, x / cal.scale(kk, sigma, slow_d, fast_scale=fast_scale),
                    cal.scale(kk, sigma, zero, fast_scale=fast_scale))
        one = slice(c, c + 1)
        kk = np.maximum(kc, 1)[:, None]
        sig, fs = sigma[start:, one], fast_scale[start:, one]
        whole = cal.scale(kk, sig, slow_d[start:, one], cols=[c], fast_scale=fs)[:, 0]
        bare = cal.scale(kk, sig, zero[start:, one], cols=[c], fast_scale=fs)[:, 0]
        return x, x / whole, bare

    old_enough = math.ceil(1.0 / lam_fast)

    def left_behind(x: np.ndarray, kc: np.ndarray, spread: np.ndarray, rows: slice,
                    c: int | slice) -> np.ndarray:
        return (kc >= old_enough) & _left_behind(x, spread, fast_raw[rows, c],
                                                 fast_spread[rows, c], S.alarm_sigma)

    # which channels could restart at all in this stretch (one vectorised test first: most
    # stretches have none, and only those channels are walked row by row)
    x, val, spread = slow_reading(y, k, 0, None)
    possible = u & (k > 0) & np.isfinite(x_fast) & (
        ((np.abs(val) > S.alarm_sigma) & ((t[:, None] - since) >= S.reset_s))
        | left_behind(x, k, spread, slice(None), slice(None)))
    for c in np.flatnonzero(possible.any(axis=0)):
        start = 0
        while True:
            rows = slice(start, m)
            yc, kc = y[start:, c], k[start:, c]
            x, val, spread = slow_reading(yc, kc, start, int(c))
            ok = u[start:, c] & (kc > 0) & np.isfinite(x_fast[start:, c])
            first = ok & (np.abs(nan0(val)) > S.alarm_sigma) & np.isfinite(since[start:, c]) \
                & (t[start:] - since[start:, c] >= S.reset_s)
            second = ok & left_behind(x, kc, spread, rows, int(c))
            hits = np.flatnonzero(first | second)
            if hits.size == 0:
                break
            j = start + int(hits[0])
            # the slow memory restarts with the fast memory's reading as its one sample
            y_new = lam * (x_fast[j, c] if first[j - start] else fast_raw[j, c])
            y[j, c], k[j, c] = y_new, 1
            if j + 1 < m:
                yy, kk = ewma_frozen(np.array([y_new]), np.array([1]), z[j + 1:, c:c + 1],
                                      u[j + 1:, c:c + 1], lam)
                y[j + 1:, c], k[j + 1:, c] = yy[:, 0], kk[:, 0]
            start = j + 1
            if start >= m:
                break
    return y, k


def _left_behind(x_slow: np.ndarray, s_slow: np.ndarray, x_fast: np.ndarray,
                 s_fast: np.ndarray, alarm_sigma: float) -> np.ndarray:
    """Where the slow memory holds a deviation the fast one has left: the slow one farther
    from healthy than the fast one, on its own side, by more than ``alarm_sigma`` of the two
    memories' spreads without the model error (which both carry alike). After a fault is
    removed the fast memory comes back within a minute while the slow one keeps the fault for
    many; while a fault lasts or grows the two agree, or the fast one leads; healthy, their
    difference stays within their noise and wander."""
    d = x_slow - x_fast
    with np.errstate(invalid="ignore"):
        return (np.abs(nan0(x_slow)) > np.abs(nan0(x_fast))) & (nan0(d * x_slow) > 0.0) & (
            np.abs(nan0(d)) > alarm_sigma * np.sqrt(s_slow ** 2 + s_fast ** 2))
