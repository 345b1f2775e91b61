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
