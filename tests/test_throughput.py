"""The monitor's costs (issue #22) without asserting times: what a jittered clock computes, and
that the faster forms give the same numbers."""

from __future__ import annotations

import numpy as np
import pytest

from fdi_expert.monitor import Monitor
from fdi_expert.monitor.calibration import _weights_variance
from fdi_expert.monitor.stages import PERIOD_SAMPLES, PERIOD_TOLERANCE, period_of


def _direct(rho: np.ndarray, lam: float, k_max: int) -> np.ndarray:
    """V_k by its definition, w' R w / (sum w)^2 over the k newest weights, R the Toeplitz
    matrix of rho (zero beyond its end)."""
    beta = 1.0 - lam
    V = np.ones(k_max + 1)
    full = np.zeros(k_max + 1)
    full[:min(rho.size, k_max + 1)] = rho[:k_max + 1]
    for k in range(1, k_max + 1):
        w = beta ** np.arange(k)
        lag = np.abs(np.subtract.outer(np.arange(k), np.arange(k)))
        V[k] = w @ full[lag] @ w / w.sum() ** 2
    return V


@pytest.mark.parametrize("lags", [0, 3, 40, 150, 400])
@pytest.mark.parametrize("lam", [0.05, 0.4])
def test_memory_variance_factors_are_their_definition(lags, lam):
    """The convolution (FFT beyond 64 lags) gives the variance of the debiased EWMA as its
    definition does, to 1e-12."""
    rng = np.random.default_rng(lags)
    rho = np.r_[1.0, np.exp(-np.arange(1, lags + 1) / 30.0) * rng.uniform(0.5, 1.0, lags)]
    k_max = 200
    assert np.allclose(_weights_variance(rho, lam, k_max)[1:], _direct(rho, lam, k_max)[1:],
                       rtol=1e-12, atol=0)


def test_a_regular_clock_has_its_step_as_period():
    assert period_of([0.1] * 5) == 0.1
    assert period_of([]) == 1.0
    assert period_of([1.0, 1.0, 10.0, 10.0, 10.0]) == 10.0          # a slower logger wins


def test_a_jittered_clock_settles_on_a_few_periods():
    """+-5 % jitter at 10 Hz: the period of the first rows moves only when the median moves
    more than 2 % (each period is a calibration of the memories to compute), and ends within 2 %
    of the median of the steps. Over 200 clocks: 2.5 periods on average, at most 8 (the median
    of each new step, as before: 13.8 on average, up to 21)."""
    import statistics
    counts = []
    for seed in range(200):
        dts = list(0.1 + np.random.default_rng(seed).uniform(-0.005, 0.005, PERIOD_SAMPLES))
        counts.append(len({period_of(dts[:j]) for j in range(1, PERIOD_SAMPLES + 1)}))
        final = period_of(dts)
        assert abs(final - statistics.median(dts)) <= PERIOD_TOLERANCE * final * 1.0001
    assert np.mean(counts) <= 4.0 and max(counts) <= 10


def test_jitter_costs_a_calibration_or_two_and_chunks_agree():
    """The monitor on 600 rows at 10 Hz with +-5 % jitter computes a few calibrations (one per
    period; each a set of memory variance factors), and a run cut into uneven chunks gives the
    rows of the whole run (the live noise's memory weighs each row by its own period, not the
    chunk's first row's)."""
    from fdi_expert.diagnosis import load_diagnoser
    from fdi_expert.model import load_default_model
    from fdi_expert.model.simulate import Scenario, propeller_rack, simulate
    model, dx = load_default_model(), load_diagnoser()
    n = 900
    t = np.arange(n) * 0.1
    speed = np.full(n, 1500.0)
    run = simulate(model, Scenario(name="hold", seed=4, dt_s=0.1, time=t, engine_speed=speed,
                                   rack_position=propeller_rack(model, speed), faults=(),
                                   noise=True, lag=True))
    data = {c: run[c] for c in dx.kb.channels + ("engine_speed", "rack_position")
            if c in run}
    tj = t + np.random.default_rng(5).uniform(-0.005, 0.005, n)
    mon = Monitor(dx)
    whole = mon.run(tj, data)
    assert len(mon.ctx._cal) <= 4
    m2 = Monitor(dx)
    parts = [m2.update(tj[a:b], {k: v[a:b] for k, v in data.items()})
             for a, b in zip([0, 7, 8, 40, 333, 700], [7, 8, 40, 333, 700, n])]
    import pandas as pd

    from fdi_expert.monitor import MonitorResult
    pd.testing.assert_frame_equal(MonitorResult.concat(parts).to_frame(), whole.to_frame())
    assert (whole.status != "indeterminate").sum() >= n // 3     # after a 30 s warm-up


def test_row_medians_are_numpys():
    """The per-row median of finite values the per-sample paths use is np.nanmedian's, bit for
    bit, on rows with NaN anywhere, of any length, and all-NaN rows (NaN)."""
    import warnings

    from fdi_expert.arrays import row_nanmedian
    rng = np.random.default_rng(1)
    for _ in range(2000):
        n, c = int(rng.integers(1, 30)), int(rng.integers(1, 12))
        x = rng.normal(size=(n, c)) * 10 ** rng.uniform(-3, 3)
        x[rng.random((n, c)) < 0.4] = np.nan
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)      # all-NaN rows
            want = np.nanmedian(x, axis=1)
        assert np.array_equal(row_nanmedian(x), want, equal_nan=True)


def test_one_row_medians_are_the_general_paths():
    """One row (a streamed sample) takes a path of its own: bit for bit the many-row path's
    median of that row, sign of zero included, on rows with NaN, infinities, ties and zeros."""
    from fdi_expert.arrays import row_nanmedian
    rng = np.random.default_rng(2)
    pool = np.array([np.nan, np.inf, -np.inf, 0.0, -0.0, 1.0, -1.0, 2.5])
    for _ in range(3000):
        c = int(rng.integers(1, 12))
        x = rng.normal(size=(1, c)) * 10 ** rng.uniform(-3, 3)
        special = rng.random((1, c)) < 0.5
        x[special] = rng.choice(pool, size=int(special.sum()))
        one = row_nanmedian(x)
        with np.errstate(invalid="ignore"):                     # inf + -inf in the mean of two
            general = row_nanmedian(np.vstack([x, x]))[:1]      # two rows: the general path
        assert one.shape == (1,) and one.dtype == general.dtype
        assert one.tobytes() == general.tobytes() or (np.isnan(one) & np.isnan(general)).all()


def test_one_row_columns_are_the_general_paths():
    """Columns of one row (a stream) are those of the loop, bit for bit and as float, from
    float, int8, bool and NaN columns; a scalar among them is broadcast as the loop does, a
    longer column refused as it does."""
    from fdi_expert.arrays import columns
    rng = np.random.default_rng(7)
    for _ in range(300):
        c = int(rng.integers(1, 15))
        cols = []
        for _ in range(c):
            kind = rng.integers(0, 4)
            cols.append(np.array([rng.normal()]) if kind == 0 else
                        np.array([rng.integers(-9, 9)], dtype=np.int8) if kind == 1 else
                        np.array([rng.random() < 0.5]) if kind == 2 else np.array([np.nan]))
        one = columns(cols, 1)
        loop = np.empty((1, c))
        for j, a in enumerate(cols):
            loop[:, j] = a
        assert one.dtype == loop.dtype and one.shape == (1, c)
        assert one.tobytes() == loop.tobytes() and one.flags.c_contiguous
    assert columns([np.array([1.0]), np.nan], 1).tolist()[0][0] == 1.0
    with pytest.raises(ValueError):
        columns([np.array([1.0, 2.0]), np.array([])], 1)


def test_one_row_memories_are_the_general_paths():
    """The memories' EWMA on one row (a streamed sample) is the first row of the general path
    on more rows, bit for bit: channels updated or not, NaN where not updated, all updated."""
    from fdi_expert.monitor.memories import ewma_frozen
    rng = np.random.default_rng(4)
    for trial in range(400):
        C = int(rng.integers(1, 12))
        y0 = rng.normal(size=C) * 10 ** rng.uniform(-3, 2)
        k0 = rng.integers(0, 5000, size=C)
        z = rng.normal(size=(3, C)) * 4.0
        u = np.ones((3, C), bool) if trial % 4 == 0 else rng.random((3, C)) < 0.6
        z[~u & (rng.random((3, C)) < 0.5)] = np.nan
        lam = float(rng.uniform(0.001, 0.5))
        y1, k1 = ewma_frozen(y0, k0, z[:1], u[:1], lam)
        yg, kg = ewma_frozen(y0, k0, z, u, lam)
        assert y1.shape == (1, C) and k1.dtype == kg.dtype
        assert y1.tobytes() == yg[:1].tobytes() and k1.tobytes() == kg[:1].tobytes()


def test_warnings_are_worded_again_when_the_counts_change():
    """The words of the last counts are kept for the next call (a stream's rows mostly add
    nothing); counts that differ in any count, first time or peak get their own words."""
    from fdi_expert import load_diagnoser
    from fdi_expert.monitor.state import CountState
    from fdi_expert.monitor.status import _warnings, warnings
    ctx = Monitor(load_diagnoser()).ctx
    states = [CountState({"warming": 31}, {"warming": 0.0}),
              CountState({"warming": 32}, {"warming": 0.0}),
              CountState({"warming": 32, "unobserved:engine_power": 3},
                         {"warming": 0.0, "unobserved:engine_power": 40.0}),
              CountState({"warming": 32, "unobserved:engine_power": 3},
                         {"warming": 0.0, "unobserved:engine_power": 41.0}),
              CountState({"invalid:engine_power:range": 2}, {"invalid:engine_power:range": 5.0},
                         {"range:engine_power": 1e5}),
              CountState({"invalid:engine_power:range": 2}, {"invalid:engine_power:range": 5.0},
                         {"range:engine_power": 2e5})]
    words = [_warnings(ctx, st) for st in states]
    assert len(set(words)) == len(words)
    for i in [0, 0, 1, 2, 2, 3, 1, 4, 5, 5, 4, 0]:
        assert warnings(ctx, states[i]) == words[i]


def test_the_common_mode_is_removed_row_by_row():
    """The evidence removes the common mode of both readings of the memories in one call: each
    row's result is that of the row alone (rows with NaN, all-NaN rows, full rows)."""
    from fdi_expert import load_diagnoser
    ctx = Monitor(load_diagnoser()).ctx
    cm = ctx.calibration(1.0)[0].common_mode
    rng = np.random.default_rng(5)
    C = len(ctx.channels)
    z = rng.normal(size=(40, C)) * 3.0
    z[rng.random((40, C)) < 0.2] = np.nan
    z[7] = np.nan
    extra = np.abs(rng.normal(size=(40, C)))
    extra[rng.random((40, C)) < 0.1] = np.nan
    with np.errstate(invalid="ignore"):
        whole, f = cm.remove(z, extra=extra)
        for i in range(40):
            one, f1 = cm.remove(z[i:i + 1], extra=extra[i:i + 1])
            assert one.tobytes() == whole[i:i + 1].tobytes() and f1.tobytes() == f[i:i + 1].tobytes()


def test_one_row_live_noise_is_the_general_paths():
    """The live noise fed one row at a time (a stream: the stage's one-row path) gives the rows
    and the state of the general path on the whole: steady and not, NaN residuals, steps
    longer than 1.5 periods that break the chain, a first row without a state."""
    import dataclasses

    from fdi_expert import load_diagnoser
    from fdi_expert.monitor.noise import noise
    from fdi_expert.monitor.state import NoiseState
    ctx = Monitor(load_diagnoser()).ctx
    rng = np.random.default_rng(6)
    n, C = 300, len(ctx.channels)
    R = rng.normal(size=(n, C)) * ctx.fast
    R[rng.random((n, C)) < 0.1] = np.nan
    upd = rng.random(n) < 0.8
    upd[100:140] = True
    dt = np.ones(n)
    dt[[50, 51, 200]] = [3.0, 1.6, 40.0]
    time = np.cumsum(dt)
    period = np.ones(n)
    with np.errstate(invalid="ignore", divide="ignore"):
        whole_st, whole = noise(ctx, NoiseState(), R, upd, time, period)
        st, rows = NoiseState(), []
        for i in range(n):
            st, one = noise(ctx, st, R[i:i + 1], upd[i:i + 1], time[i:i + 1], period[i:i + 1])
            rows.append(one)
    assert np.vstack([r.scale for r in rows]).tobytes() == whole.scale.tobytes()
    assert np.vstack([r.live for r in rows]).tobytes() == whole.live.tobytes()
    assert repr(dataclasses.astuple(st)) == repr(dataclasses.astuple(whole_st))
    assert np.isfinite(whole.live).any()


@pytest.mark.parametrize("seed", range(6))
def test_the_figure_envelope_keeps_every_peak(seed):
    """Rows fed in random chunks: each bucket covers consecutive rows, keeps their exact minimum
    and maximum (NaN ignored) and their flag, and there are never more than 2 * width + 1."""
    import warnings

    from fdi_expert.report.envelope import Envelope
    rng = np.random.default_rng(seed)
    n, width = int(rng.integers(1, 30000)), int(rng.integers(1, 60))
    t = np.arange(n, dtype=float)
    v = rng.normal(size=(n, 3))
    v[rng.random((n, 3)) < 0.1] = np.nan
    f = rng.random(n) < 0.01
    env, i = Envelope(width), 0
    while i < n:
        m = int(rng.integers(1, 3000))
        env.add_arrays(t[i:i + m], v[i:i + m], f[i:i + m])
        i += m
    t0, t1, lo, hi, fl = env.arrays()
    assert env.buckets == t0.size <= 2 * width + 1 and env.rows == n
    assert t0[0] == 0 and t1[-1] == n - 1 and np.all(t0[1:] == t1[:-1] + 1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)          # all-NaN buckets
        for k in range(t0.size):
            a, b = int(t0[k]), int(t1[k]) + 1
            assert np.array_equal(lo[k], np.nanmin(v[a:b], axis=0), equal_nan=True)
            assert np.array_equal(hi[k], np.nanmax(v[a:b], axis=0), equal_nan=True)
            assert fl[k] == f[a:b].any() and b - a <= env.rows_per_bucket


def test_monitor_plot_of_a_long_run_shows_a_one_row_spike(tmp_path, run_cli, model):
    """``monitor --plot`` draws envelopes: 20,000 rows (more buckets than the figure keeps), a
    power reading 50 % high on one row: the figure's series holds that row's evidence peak;
    the PNG is written."""
    from fdi_expert.diagnosis import load_diagnoser
    from fdi_expert.io.series import write_csv
    from fdi_expert.model.simulate import Scenario, propeller_rack, simulate
    from fdi_expert.report.envelope import MonitorEnvelope
    n = 20_000
    t = np.arange(n, dtype=float)
    speed = np.full(n, 1500.0)
    run = simulate(model, Scenario(name="hold", seed=2, dt_s=1.0, time=t, engine_speed=speed,
                                   rack_position=propeller_rack(model, speed), faults=(),
                                   noise=True, lag=True))
    data = {"time": t, **{c: run[c] for c in run if c != "time"}}
    data["engine_power"] = data["engine_power"].copy()
    data["engine_power"][12_345] *= 1.5
    dx = load_diagnoser()
    res = Monitor(dx).run(t, {k: v for k, v in data.items() if k != "time"})
    env = MonitorEnvelope(width=500)
    for a in range(0, n, 4096):
        env.add(_slice(res, a, a + 4096))
    s = env.series()
    c = list(res.channels).index("engine_power")
    assert s.time.size <= 2 * (2 * 500 + 1)
    assert np.nanmax(s.evidence[:, c]) == np.nanmax(res.evidence[:, c])
    assert np.nanmin(s.p_no_fault) == np.nanmin(res.p_no_fault)
    write_csv(tmp_path / "day.csv", data)
    code, _o, err = run_cli("monitor", tmp_path / "day.csv", "--plot", tmp_path / "day.png",
                            "--no-progress")
    assert code in (0, 1), err
    assert (tmp_path / "day.png").stat().st_size > 10_000


def _slice(res, a, b):
    """Rows a:b of a MonitorResult, as a run's chunk gives them (episodes: those ending in it,
    the open one with the last chunk)."""
    from dataclasses import replace
    n = len(res)
    b = min(b, n)
    eps = tuple(e for e in res.episodes if (e.end is not None and a <= np.searchsorted(
        res.time, e.end) < b) or (e.end is None and b == n))
    arr = {k: getattr(res, k)[a:b] for k in ("time", "status", "p_no_fault", "p_fault",
                                             "p_sensor", "p_condition", "top_fault", "group",
                                             "note", "transient", "evidence")}
    return replace(res, **arr, episodes=eps, evidence_whole=None, severity=None,
                   severity_variant=None)


# --- the slow memory's change stage: its array form against its row-by-row rule ---------------

from typing import Any  # noqa: E402

from fdi_expert.arrays import columns, nan0  # noqa: E402
from fdi_expert.model.correction import FADE_SCALE  # noqa: E402
from fdi_expert.monitor.state import ChangeState  # noqa: E402


def _change_rows(ctx: Any, st: ChangeState, mem: Any, z: np.ndarray, upd: np.ndarray,
           speed: np.ndarray, rack: np.ndarray, usable: np.ndarray, clk: Any,
           time: np.ndarray, sigma: np.ndarray, slow_d: np.ndarray, fast_scale: np.ndarray
           ) -> tuple[ChangeState, np.ndarray]:
    """``memories.change`` as it was written first, one row after another: the reference
    the array form must equal."""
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
    quiet = ~np.any(nan0(whole) >= S.change_quiet_sigma, axis=(0, 2))
    for i in range(n):
        if not usable[i]:
            continue
        p0, p1 = P[i, 0], P[i, 1]
        away = a_time is None or (p0 - anchor[0]) ** 2 + (p1 - anchor[1]) ** 2 > r2
        back = restart[i] and not away and clk.since_usable[i] <= S.episode_gap_s
        if away or (restart[i] and not back):
            anchor, a_time = [float(p0), float(p1)], float(time[i])
            ref, rsum, rn = np.full(C, np.nan), np.zeros(C), np.zeros(C, np.int64)
        if np.isnan(ref[0]):
            # quiet rows only make the baseline, and it needs half its window of them
            if upd[i] and quiet[i]:
                ok = np.isfinite(z[i])
                rsum = rsum + zz[i] * ok
                rn = rn + ok
            if time[i] - a_time < S.change_settle_s or \
                    rn.max() < 0.5 * S.change_settle_s / period[i]:
                continue
            ref = np.where(rn > 0, rsum / np.maximum(rn, 1), np.nan)
        ref_rows[i] = ref
        ref_n[i] = rn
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


@pytest.mark.parametrize("case", ["bench-gap", "stop", "voyage", "service", "no-power"])
def test_the_change_stage_is_its_row_by_row_rule(case, monkeypatch):
    """Rows that leave and come back to an operating point, gaps, stops, a voyage's drift,
    service rows (10 s) and a channel never read: the change stage's array form gives exactly
    the results, and the state, of the row-by-row rule, whole and in uneven chunks."""
    import pandas as pd

    from fdi_expert.diagnosis import load_diagnoser
    from fdi_expert.evaluate.campaign import HoldsPlan, VoyagePlan
    from fdi_expert.evaluate.engines import truth_engine
    from fdi_expert.evaluate.runs import (
        GAP,
        STOP,
        bench_run,
        holds_run,
        service_history,
        voyage_run,
        without_rows,
    )
    from fdi_expert.faults import FaultSpec
    from fdi_expert.monitor import MonitorResult, core
    dx = load_diagnoser()
    truth = truth_engine("physics-a", dx.model, seed=3)
    rng = np.random.default_rng(1)
    if case == "bench-gap":
        t, d = without_rows(*bench_run(truth, rng), GAP)
    elif case == "stop":
        t, d = bench_run(truth, rng, stop=STOP)
    elif case == "voyage":
        t, d = voyage_run(truth, VoyagePlan(3600.0, 4.0), rng)
    elif case == "service":
        t, d, _s = service_history(truth, rng, days=1, faults=((FaultSpec("F3"), 0.002),))
    else:            # healthy holds, the first channel never read: references without it
        t, d = holds_run(truth, HoldsPlan(points=3, hold_s=600.0), rng)
        d = {k: v for k, v in d.items() if k != "engine_power"}

    def runs():
        whole = Monitor(dx).run(t, d)
        m = Monitor(dx)
        cuts = [0, 1, 8, 308, 1308, 1310, t.size]
        parts = [m.update(t[a:b], {k: v[a:b] for k, v in d.items()})
                 for a, b in zip(cuts[:-1], cuts[1:]) if b > a]
        return whole.to_frame(), MonitorResult.concat(parts).to_frame(), m.state_dict()
    new = runs()
    monkeypatch.setattr(core.M, "change", _change_rows)
    old = runs()
    pd.testing.assert_frame_equal(new[0], old[0], check_exact=True)
    pd.testing.assert_frame_equal(new[1], old[1], check_exact=True)
    assert new[2] == old[2]


# -- a file's chunks decided on two threads (Monitor.update_chunks) --------------------------

@pytest.fixture(scope="module")
def manoeuvres(model, tmp_path_factory):
    """Two hours of slow manoeuvres at 1 Hz with the filter clogging from the first hour, as
    a CSV file (several of the reader's chunks)."""
    from fdi_expert.channels import PAPER_SENSORS
    from fdi_expert.faults import FaultSpec
    from fdi_expert.io.series import write_csv
    from fdi_expert.model.simulate import FaultEvent, Scenario, propeller_rack, simulate
    t = np.arange(7200.0)
    speed = 1300 + 400 * np.sin(2 * np.pi * t / 1800.0)
    sc = Scenario(name="m", seed=4, dt_s=1.0, time=t, engine_speed=speed,
                  rack_position=propeller_rack(model, speed),
                  faults=(FaultEvent(FaultSpec("F3"), 3600.0, None, 0.15, 1200.0),),
                  noise=True, lag=True)
    run = simulate(model, sc)
    path = tmp_path_factory.mktemp("chunks") / "m.csv"
    write_csv(path, {"time": t, **{ch: run[ch] for ch in PAPER_SENSORS}})
    return path


@pytest.fixture(scope="module")
def dx():
    from fdi_expert.diagnosis import load_diagnoser
    return load_diagnoser()


def _fed(dx, path, *, overlap, state=None, chunk_rows=700, fail_at=None):
    """A MonitorRun over ``path`` in chunks of ``chunk_rows``: (results bytes, state, summary,
    the error raised or None); ``fail_at`` the index of a chunk whose writing fails."""
    import io

    from fdi_expert.errors import InputError
    from fdi_expert.io.series import CsvAppender, CsvReader
    from fdi_expert.monitor.driver import MonitorRun
    mon = Monitor(dx)
    if state is not None:
        mon.load_state(state)
    buf = io.BytesIO()
    seen = []

    def on_result(res, _text):
        seen.append(len(res))
        if fail_at is not None and len(seen) == fail_at:
            raise RuntimeError("the writer failed")

    run = MonitorRun(mon, writer=CsvAppender(buf), state_path=None, on_result=on_result)
    reader = CsvReader(path, chunk_rows=chunk_rows, require_monotonic=True)
    err = None
    try:
        run.feed_chunks(reader, origin=lambda: reader.time_origin, warn=lambda w: None,
                        overlap=overlap)
    except (InputError, RuntimeError) as exc:
        err = str(exc)
    return buf.getvalue(), mon.state_dict(), run.summary, err


def test_chunks_on_two_threads_give_the_rows_and_state_of_one(dx, manoeuvres):
    """The next chunk's first stages run while this one's later stages do: the results bytes,
    the state after the run and the episodes are those of one thread, and of the chunks fed
    one at a time (MonitorRun.feed)."""
    from fdi_expert.io.series import CsvAppender, CsvReader
    from fdi_expert.monitor.driver import MonitorRun
    two = _fed(dx, manoeuvres, overlap=True)
    one = _fed(dx, manoeuvres, overlap=False)
    assert two[0] == one[0] and two[1] == one[1]
    assert [e.start for e in two[2].episodes] == [e.start for e in one[2].episodes]
    assert two[2].rows_in == two[2].rows_out == 7200
    import io

    from threadpoolctl import threadpool_limits
    for blas in (None, 1):
        # the chunks one at a time: the same results file; the same state to the last bit
        # with the BLAS on one thread, as the chunks' feed runs it (its threads may sum a
        # matrix product in another order)
        buf, mon = io.BytesIO(), Monitor(dx)
        run = MonitorRun(mon, writer=CsvAppender(buf), state_path=None)
        with threadpool_limits(limits=blas, user_api="blas"):
            for chunk in CsvReader(manoeuvres, chunk_rows=700, require_monotonic=True):
                run.feed(chunk)
        assert buf.getvalue() == two[0]
        if blas == 1:
            assert mon.state_dict() == two[1]
    assert b",fault," in two[0]                         # the clog is found


def test_chunks_on_two_threads_skip_what_a_state_covers(dx, manoeuvres):
    """Resumed from a state covering the first 2,500 rows, the whole file fed again: those
    rows are skipped (counted), the rest decided as one thread decides them."""
    import pandas as pd

    from fdi_expert.io.series import read_series
    s = read_series(manoeuvres)
    mon = Monitor(dx)
    mon.update(s.time[:2500], {ch: v[:2500] for ch, v in s.channels.items()})
    state = mon.state_dict()
    two = _fed(dx, manoeuvres, overlap=True, state=state)
    one = _fed(dx, manoeuvres, overlap=False, state=state)
    assert two[0] == one[0] and two[1] == one[1]
    assert two[2].rows_skipped == 2500 and two[2].rows_out == 4700
    whole = _fed(dx, manoeuvres, overlap=False)[0].decode().splitlines()
    assert two[0].decode().splitlines()[1:] == whole[2501:]
    assert pd.read_csv(manoeuvres).shape[0] == 7200


def test_a_bad_row_or_a_failed_write_on_two_threads_stops_where_one_thread_stops(
        dx, manoeuvres, tmp_path):
    """A bad row in a later chunk: the rows before its chunk decided and written, the same
    message and state as one thread; a writer that fails at the third chunk: the same error
    raised, no thread left running, and the monitor can be fed again."""
    lines = manoeuvres.read_text().splitlines(keepends=True)
    lines[3001] = "3000,oops" + lines[3001][lines[3001].index(",", 5):]
    bad = tmp_path / "bad.csv"
    bad.write_text("".join(lines))
    two = _fed(dx, bad, overlap=True)
    one = _fed(dx, bad, overlap=False)
    assert two[3] is not None and "bad.csv:3002" in two[3] and "oops" in two[3]
    assert two[3] == one[3] and two[0] == one[0] and two[1] == one[1]
    assert two[1]["n_rows"] == 2800                               # four chunks of 700
    failed = _fed(dx, manoeuvres, overlap=True, fail_at=3)
    assert failed[3] == "the writer failed"
    assert failed[1] == _fed(dx, manoeuvres, overlap=False, fail_at=3)[1]
    import threading
    assert not [t for t in threading.enumerate() if t.name.startswith("fdi-expert-monitor")]


def test_the_monitor_command_gives_the_same_file_on_one_thread_and_two(manoeuvres, tmp_path,
                                                                          run_cli):
    outs = []
    for threads in ("1", "2"):
        out = tmp_path / f"r{threads}.csv"
        code, _out, err = run_cli("monitor", str(manoeuvres), "--out", str(out), "--threads",
                                  threads, "--no-progress")
        assert code == 0, err
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]
    code, _out, err = run_cli("monitor", str(manoeuvres), "--threads", "3")
    assert code == 2 and "Traceback" not in err and "--threads" in err


@pytest.mark.parametrize("written", [0.0, 0.5])
@pytest.mark.parametrize("threads", [1, 2])
def test_a_run_stopped_while_writing_a_chunk_resumes_without_losing_its_rows(
        dx, manoeuvres, tmp_path, monkeypatch, written, threads):
    """SIGTERM or Ctrl-C arriving while a chunk's rows are written (a share ``written`` of
    its bytes on disk): the state saved covers the chunks before it, with their length, and
    the restart cuts the file back and decides that chunk again: the results equal an
    uninterrupted run's. (The state used to cover the chunk, so a restart skipped its rows.)"""
    import fdi_expert.io.series as series
    from fdi_expert.io.series import CsvReader
    from fdi_expert.monitor.driver import run_monitor
    whole = tmp_path / "whole.csv"
    run_monitor(Monitor(dx), source=str(manoeuvres), out=str(whole), threads=threads)
    out, state = tmp_path / "r.csv", tmp_path / "state.json"
    real = series.write_rows
    calls = []

    def stopped(fh, columns, *, header):
        calls.append(1)
        if len(calls) == 3:                           # the third chunk, part of it written
            import io
            buf = io.BytesIO()
            real(buf, columns, header=header)
            fh.write(buf.getvalue()[:int(len(buf.getvalue()) * written)])
            raise KeyboardInterrupt
        real(fh, columns, header=header)

    monkeypatch.setattr(series, "write_rows", stopped)
    monkeypatch.setitem(CsvReader.__init__.__kwdefaults__, "chunk_rows", 1000)
    with pytest.raises(KeyboardInterrupt):
        run_monitor(Monitor(dx), source=str(manoeuvres), out=str(out), state=str(state),
                    threads=threads)
    import json
    assert json.loads(state.read_text())["monitor"]["n_rows"] == 2000
    monkeypatch.setattr(series, "write_rows", real)
    run_monitor(Monitor(dx), source=str(manoeuvres), out=str(out), state=str(state),
                threads=threads)
    assert out.read_bytes() == whole.read_bytes()


def test_a_long_run_on_two_threads_is_the_run_on_one(dx, manoeuvres):
    """Monitor.run beyond OVERLAP_ROWS: in chunks on two threads, the same rows and episodes
    as on one thread (to the last bit), and as the chunks of the monitor's own size fed one by
    one (to 1e-12: the BLAS may sum in another order); an unknown name is warned of the same."""
    from fdi_expert.io.series import read_series
    from fdi_expert.monitor.core import OVERLAP_ROWS
    s = read_series(manoeuvres)
    assert s.time.size > 2 * OVERLAP_ROWS / 3          # several chunks at 2,500 rows below
    data = {**s.channels, "shaft_rpm": s.channels["engine_speed"]}
    mon = Monitor(dx)
    import fdi_expert.monitor.core as core
    keep = core.OVERLAP_ROWS
    core.OVERLAP_ROWS = 2500
    try:
        two = mon.run(s.time, data, threads=2)
        one = mon.run(s.time, data, threads=1)
    finally:
        core.OVERLAP_ROWS = keep
    f2, f1 = two.to_frame(), one.to_frame()
    assert f2.equals(f1)
    assert [e.to_dict() for e in two.episodes] == [e.to_dict() for e in one.episodes]
    assert two.warnings == one.warnings and any("shaft_rpm" in w for w in two.warnings)
    m = Monitor(dx)
    parts = [m.update(s.time[a:a + 2500], {ch: v[a:a + 2500] for ch, v in data.items()})
             for a in range(0, s.time.size, 2500)]
    fed = type(two).concat(parts).to_frame()
    num = [c for c in f2.columns if f2[c].dtype.kind == "f"]
    assert (f2.drop(columns=num).astype(str) == fed.drop(columns=num).astype(str)).all().all()
    np.testing.assert_allclose(f2[num].to_numpy(float), fed[num].to_numpy(float), rtol=1e-12,
                               atol=1e-12)
    with pytest.raises(ValueError, match="threads"):
        mon.run(s.time[:10], {ch: v[:10] for ch, v in s.channels.items()}, threads=3)


def test_feeding_the_monitor_while_its_chunks_are_decided_is_refused(dx, manoeuvres):
    """update_chunks holds the monitor: a callback that feeds it meanwhile would have its rows
    overwritten by the next chunk's, so it is an error, not a silent loss."""
    from fdi_expert.io.series import read_series
    s = read_series(manoeuvres)
    mon = Monitor(dx)
    chunks = [(s.time[a:a + 1000], {ch: v[a:a + 1000] for ch, v in s.channels.items()})
              for a in range(0, 3000, 1000)]
    gen = mon.update_chunks(chunks, lambda c, _last: (c[0], c[1], None, None))
    next(gen)
    mon.update(s.time[5000], {ch: float(v[5000]) for ch, v in s.channels.items()})
    with pytest.raises(RuntimeError, match="update_chunks"):
        next(gen)


def test_the_blas_limit_is_lifted_by_the_last_monitor_to_leave():
    """Two monitors deciding chunks at once, leaving in either order: BLAS on one thread while
    either decides, its own setting back after both."""
    from threadpoolctl import threadpool_info

    from fdi_expert.monitor.core import ONE_BLAS_THREAD
    blas = [i for i in threadpool_info() if i["user_api"] == "blas"]
    if not blas:
        pytest.skip("no BLAS library that threadpoolctl controls")
    before = [i["num_threads"] for i in blas]

    def now():
        return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]

    a = ONE_BLAS_THREAD
    a.__enter__()
    a.__enter__()                       # a second monitor on the same limiter
    assert now() == [1] * len(before)
    a.__exit__(None, None, None)        # the first to have entered leaves first
    assert now() == [1] * len(before)
    a.__exit__(None, None, None)
    assert now() == before


@pytest.mark.parametrize("lam", [1.0, 0.5, 0.1, 1 / 60, 1 - np.exp(-1 / 600), 1 - np.exp(-0.1 / 600),
                                 1e-6])
def test_the_debiasing_table_gives_the_power_bit_for_bit(lam):
    """``debias`` (a table per lam once a chunk is about as long as it) is 1 - (1 - lam)^k to
    the last bit: on one row, on a chunk, past the table's end, and for counts as floats."""
    from fdi_expert.monitor.memories import debias

    rng = np.random.default_rng(7)
    for k in (rng.integers(0, 50, (1, 11)), rng.integers(0, 10 ** 6, (8192, 11)),
              np.arange(300_000), rng.integers(0, 10 ** 6, (8192, 11)).astype(float),
              rng.integers(0, 100, 300_000).astype(np.int8),
              rng.integers(0, 60_000, 300_000).astype(np.uint16),
              rng.integers(0, 10 ** 6, 300_000).astype(np.uint64), np.array(7),
              np.array([], dtype=np.int64), np.array([3, -1] * 50_000)):
        with np.errstate(divide="ignore"):               # 0 ** -1, both ways
            got, want = debias(lam, k), 1.0 - (1.0 - lam) ** k
        assert np.asarray(got).dtype == np.asarray(want).dtype
        assert np.shape(got) == np.shape(want)
        assert np.array_equal(got, want)


@pytest.mark.parametrize("lam", [2.0 ** -54, 1e-17, 0.0, -0.5, 1.5, float("nan")])
def test_the_debiasing_factor_outside_a_table_is_the_power(lam):
    from fdi_expert.monitor.memories import debias

    k = np.arange(200_000)
    with np.errstate(all="ignore"):
        assert np.array_equal(debias(lam, k), 1.0 - (1.0 - lam) ** k, equal_nan=True)


def test_text_columns_are_written_as_before():
    """The results' text columns through pyarrow at once: None as an empty cell, a cell with a
    comma or a quote quoted, numbers among the text as str() gives them."""
    import io

    import pandas as pd

    from fdi_expert.io.series import write_rows

    def written(col):
        buf = io.BytesIO()
        write_rows(buf, {"time": np.arange(len(col), dtype=float),
                         "note": np.array(col, dtype=object)}, header=True)
        return buf.getvalue().decode()

    assert written(["a", None, "b"]) == "time,note\n0,a\n1,\n2,b\n"
    assert written(["a, b", None]) == 'time,note\n0,"a, b"\n1,""\n'
    assert written(['say "x"']) == 'time,note\n0,"say ""x"""\n'
    assert written(["a", 3, None]) == "time,note\n0,a\n1,3\n2,\n"
    assert written([b"abc", "x"]) == "time,note\n0,b'abc'\n1,x\n"
    assert written([float("nan"), None, "a"]) == "time,note\n0,nan\n1,\n2,a\n"
    assert written([pd.NA, "a"]) == "time,note\n0,<NA>\n1,a\n"


def test_a_file_read_ahead_gives_its_chunks_in_order_and_its_error_where_it_was():
    """``read_ahead`` (a file's chunks parsed on a thread of their own): every item in order,
    the reader's exception raised where its item would have come, after the items before it;
    closing the consumer stops the reader and closes its generator."""
    from fdi_expert.monitor.driver import read_ahead

    assert list(read_ahead(iter(range(50)))) == list(range(50))
    assert list(read_ahead([])) == []

    def failing():
        yield from range(5)
        raise ValueError("row 6 is bad")

    got = []
    with pytest.raises(ValueError, match="row 6 is bad"):
        for x in read_ahead(failing()):
            got.append(x)
    assert got == list(range(5))

    closed = []

    def endless():
        try:
            i = 0
            while True:
                yield i
                i += 1
        finally:
            closed.append(True)

    it = read_ahead(endless(), depth=2)
    assert [next(it) for _ in range(3)] == [0, 1, 2]
    it.close()
    assert closed == [True]
    assert list(it) == []

    class Refuses:
        def __iter__(self):
            raise ValueError("no such file")

    with pytest.raises(ValueError, match="no such file"):
        list(read_ahead(Refuses()))

    def slow_then_bad_close():
        try:
            yield 1
            import time
            time.sleep(0.5)
            yield 2
        finally:
            raise OSError("closing failed")

    import threading
    it = read_ahead(slow_then_bad_close())
    assert next(it) == 1
    waiting = threading.Thread(target=lambda: list(it))   # blocked on the next item
    waiting.start()
    it.close()                                           # from another thread: no hang
    waiting.join(timeout=5)
    assert not waiting.is_alive()
    assert not [t for t in threading.enumerate() if t.name == "fdi-expert-reader"]


def test_the_monitor_cli_on_a_bad_row_far_into_a_file_refuses_it_and_writes_nothing(tmp_path):
    """A bad cell in the fifth chunk, read ahead of the monitor: the same one-line error naming
    its line, exit 2, and no results file."""
    import subprocess
    import sys

    from fdi_expert.channels import PAPER_SENSORS
    from fdi_expert.io.series import CHUNK_ROWS, write_csv
    from fdi_expert.model import load_default_model
    from fdi_expert.model.simulate import Scenario, propeller_rack, simulate

    model = load_default_model()
    n = 4 * CHUNK_ROWS + 500
    t = np.arange(n, dtype=float)
    speed = np.full(n, 1500.0)
    run = simulate(model, Scenario(name="hold", seed=3, dt_s=1.0, time=t, engine_speed=speed,
                                   rack_position=propeller_rack(model, speed), faults=(),
                                   noise=True, lag=True))
    src = tmp_path / "hold.csv"
    write_csv(src, {"time": t, **{ch: run[ch] for ch in PAPER_SENSORS}})
    lines = src.read_text().splitlines()
    bad = 4 * CHUNK_ROWS + 100                    # a data row of the fifth chunk
    cells = lines[bad].split(",")
    cells[3] = "abc"
    lines[bad] = ",".join(cells)
    src.write_text("\n".join(lines) + "\n")
    out = tmp_path / "res.csv"
    p = subprocess.run([sys.executable, "-m", "fdi_expert.cli", "monitor", str(src), "--out",
                        str(out), "--no-progress", "--threads", "2"],
                       capture_output=True, text=True)
    assert p.returncode == 2
    err = [ln for ln in p.stderr.splitlines() if "error" in ln]
    assert len(err) == 1 and f"hold.csv:{bad + 1}:" in err[0] and "not a number" in err[0]
    assert "Traceback" not in p.stderr
    assert not out.exists()
