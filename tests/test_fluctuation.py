"""The wander of the exhaust temperatures on the campaign's engines of other physics, measured
as the facts of a ship's main engine were (docs/engines.md, "The temperatures wander"): seven
months of 30-s samples, a centred 2 h mean removed."""

from __future__ import annotations

import numpy as np
import pytest

from fdi_expert.channels import TEMPERATURES
from fdi_expert.evaluate.fluctuation import (
    Wander,
    acf,
    detrended_statistics,
    wander_draws,
    wander_series,
)
from fdi_expert.evaluate.physics import ENGINES, Conditions, unseen_physics, with_wander

# the facts, with the tolerance each is checked to (seven months of one simulated engine: the
# sampling error of a 10-min acf is about 0.01, of a 1-h means' std about 3 %)
FACTS = {"acf_30s": (0.98, 0.02), "acf_120s": (0.83, 0.04), "acf_300s": (0.51, 0.05),
         "acf_600s": (0.16, 0.05), "acf_1200s": (0.0, 0.06)}


@pytest.fixture(scope="module")
def seven_months():
    t = np.arange(0.0, 210 * 86400.0, 30.0)
    return wander_series(t, Wander(1.75), np.random.default_rng(19))


def test_the_wander_has_the_statistics_of_a_ships_main_engine(seven_months):
    for k in range(6):                                   # every cylinder
        s = detrended_statistics(seven_months[:, k], dt_s=30.0)
        assert 1.6 <= s["std"] <= 1.9, (k, s)            # the facts' 1.6-1.9 K
        for key, (want, tol) in FACTS.items():
            assert abs(s[key] - want) <= tol, (k, key, s[key])
        assert abs(s["means_600s"] - 1.5) <= 0.15, (k, s)   # 10-min means vary by 1.5 K
        assert abs(s["means_3600s"] - 0.6) <= 0.1, (k, s)   # 1-h means by 0.6 K


def test_sixty_percent_of_the_variance_is_shared_and_each_turbine_follows_its_bank(seven_months):
    c = np.corrcoef(seven_months.T)
    cyl = c[:6, :6][~np.eye(6, dtype=bool)]
    assert np.all(np.abs(cyl - 0.6) <= 0.03), cyl        # cylinders share 60 %
    # a turbine inlet: the shared part and the mean of its bank's own parts
    own = np.sqrt(0.4 / 3 / (0.6 + 0.4 / 3))
    assert abs(c[6, 0] - (0.6 + 0.4 / 3) / np.sqrt(0.6 + 0.4 / 3)) <= 0.03
    assert abs(c[6, 3] - 0.6 / np.sqrt(0.6 + 0.4 / 3)) <= 0.03
    assert own > 0


def test_stationary_from_the_first_sample_at_any_sampling_period():
    w = Wander(1.75)
    for dt in (1.0, 60.0, 600.0):
        first = np.array([wander_series(np.arange(3) * dt, w, np.random.default_rng(i))[0, 0]
                          for i in range(3000)])
        assert abs(first.std() / w.raw_std_K - 1.0) <= 0.05, dt
    # one series sampled at 1 Hz and at 600 s: the same correlation at 600 s (exact
    # discretisation, not a finite-difference step)
    x = wander_series(np.arange(0.0, 3e6, 600.0), w, np.random.default_rng(3))[:, 0]
    r = np.corrcoef(x[:-1], x[1:])[0, 1]
    assert abs(r - float(acf(600.0))) <= 0.02
    # snapshots: independent stationary draws
    d = wander_draws(20000, w, np.random.default_rng(4))
    assert abs(d[:, 0].std() / w.raw_std_K - 1.0) <= 0.03
    assert abs(np.corrcoef(d[:-1, 0], d[1:, 0])[0, 1]) <= 0.03


def test_the_engines_of_other_physics_wander_in_every_run():
    eng = with_wander(ENGINES["physics-a"], 3)
    assert eng.p.wander is not None and 1.6 <= eng.p.wander.std_K <= 1.9
    assert with_wander(ENGINES["physics-a"], 11).p.wander.std_K != eng.p.wander.std_K
    u = unseen_physics(27)
    assert u.p.wander is not None and 1.6 <= u.p.wander.std_K <= 1.9
    t = np.arange(20000.0)
    speed, rack = np.full(t.size, 1500.0), np.full(t.size, 60.0)
    kw = {"time": t, "speed": speed, "rack": rack, "conditions": Conditions()}
    calm = ENGINES["physics-a"].measure(rng=np.random.default_rng(1), **kw)
    wild = eng.measure(rng=np.random.default_rng(1), **kw)
    ch = TEMPERATURES[0]
    assert np.std(calm[ch][1000:]) < 1.8 < np.std(wild[ch][1000:])
    # slow: one-minute means keep most of it, white noise averages away
    m = wild[ch][:19980].reshape(-1, 60).mean(axis=1)
    assert np.std(m) > 1.5
    # independent snapshots draw it once per row; noise=False leaves it out
    snap = eng.measure(rng=np.random.default_rng(2), independent=True, lag=False, **kw)
    assert abs(np.corrcoef(snap[ch][:-1], snap[ch][1:])[0, 1]) < 0.05
    clean = eng.measure(rng=np.random.default_rng(2), noise=False, **kw)
    assert np.ptp(clean[ch][100:]) < 1e-9


def test_a_temperature_that_never_varies_is_left_out_of_the_shared_share():
    """The wander measured from held-out residuals where one exhaust channel reads one value
    the whole time (a held channel): its std is 0 and the share the others move by together
    is measured from them, a number, not a NaN carried into the model file."""
    from fdi_expert.model.uncertainty import measure_wander

    t = np.arange(0.0, 4 * 3600.0, 1.0)
    w = wander_series(t, Wander(1.75), np.random.default_rng(3))
    rng = np.random.default_rng(4)
    res = {ch: w[:, j] + rng.normal(0.0, 1.5, t.size) for j, ch in enumerate(TEMPERATURES[:4])}
    res[TEMPERATURES[4]] = np.zeros(t.size)
    with np.errstate(all="raise"):
        got = measure_wander(res, time=t, groups=np.zeros(t.size, int))
    assert got is not None
    stds, shared = got
    assert stds[TEMPERATURES[4]] == 0.0
    assert np.isfinite(shared) and 0.0 < shared <= 0.95


def _historian(seed, wander_std, noise_std, holds=40, hold_s=900.0, missing=None):
    """1-min means of ``holds`` steady holds of ``hold_s`` one after another (each its own
    operating region): the wander sampled every minute plus the noise of one mean; the
    temperatures without a reading where ``missing`` (a mask of the rows) says."""
    from fdi_expert.model.uncertainty import measure_wander

    t = np.arange(0.0, holds * hold_s, 60.0)
    rng = np.random.default_rng(seed)
    w = (wander_series(t, Wander(wander_std), rng)[:, :4] if wander_std > 0
         else np.zeros((t.size, 4)))
    res = {ch: w[:, j] + rng.normal(0.0, noise_std, t.size)
           for j, ch in enumerate(TEMPERATURES[:4])}
    if missing is not None:
        for ch in TEMPERATURES[:4]:
            res[ch][missing(t)] = np.nan
    res["fuel_filter_inlet_pressure"] = rng.normal(0.0, 0.002, t.size)
    got = measure_wander(res, time=t, groups=(t // hold_s).astype(int))
    assert got is not None
    return got[0]


def test_the_noise_of_historian_means_is_not_counted_as_wander():
    """On 1-min means of data with no wander, only the means' noise (0.6 K), over 40 holds of
    15 min: the wander measured is small at every seed (the noise of the means, divided by the
    share of the wander a 15-min stretch keeps, read as a wander of about 1.1 K before), and a
    pressure without wander gets none either. With a wander of 1.75 K (2.2 K raw, the process
    the residuals carry), the measure is near it."""
    none = [max(_historian(s, 0.0, 0.6)[ch] for ch in TEMPERATURES[:4]) for s in range(6)]
    assert max(none) < 0.5 and np.median(none) < 0.35, none
    assert all(_historian(s, 0.0, 0.6)["fuel_filter_inlet_pressure"] < 0.0015
               for s in range(3))
    raw = Wander(1.75).raw_std_K
    some = [np.mean([_historian(s, 1.75, 0.6)[ch] for ch in TEMPERATURES[:4]])
            for s in range(6)]
    assert abs(np.median(some) / raw - 1.0) < 0.2, (some, raw)


def test_the_wander_of_a_channel_missing_part_of_its_stretches_is_read_from_what_it_has():
    """The second half of every 30-min hold without a temperature reading: the wander the
    blocks read keep about their mean is that of the half they cover, so the measure is that
    of the whole data (before: the whole stretch's share, 20 % low), at six seeds; a channel
    without a reading on any stretch is left out (its default stands), not "measured" 0."""
    raw = Wander(1.75).raw_std_K
    half = lambda t: (t % 1800.0) >= 900.0                              # noqa: E731
    whole = [np.mean([_historian(s, 1.75, 0.6, holds=20, hold_s=1800.0)[ch]
                      for ch in TEMPERATURES[:4]]) for s in range(6)]
    part = [np.mean([_historian(s, 1.75, 0.6, holds=20, hold_s=1800.0, missing=half)[ch]
                     for ch in TEMPERATURES[:4]]) for s in range(6)]
    assert abs(np.median(part) / np.median(whole) - 1.0) < 0.1, (part, whole)
    assert abs(np.median(part) / raw - 1.0) < 0.2, (part, raw)
    got = _historian(0, 1.75, 0.6, missing=lambda t: np.ones(t.size, dtype=bool))
    assert not set(TEMPERATURES[:4]) & set(got) and "fuel_filter_inlet_pressure" in got


def test_a_probe_never_logged_leaves_the_share_of_the_others_and_a_short_read_no_wander():
    """One thermocouple without a reading leaves the shared part measured on the others (it
    fell back to the default 0.6 for them all: every block had a NaN), and a channel read
    on 10 of 600 minutes is not "measured" (under the hour the measure needs of any
    channel)."""
    from fdi_expert.model.uncertainty import WANDER_SHARED, measure_wander
    t = np.arange(0.0, 40 * 900.0, 60.0)
    rng = np.random.default_rng(2)
    w = wander_series(t, Wander(1.75), rng)[:, :6]
    res = {ch: w[:, j] + rng.normal(0.0, 0.6, t.size) for j, ch in enumerate(TEMPERATURES[:6])}
    groups = (t // 900.0).astype(int)
    _, whole = measure_wander(res, time=t, groups=groups)
    res[TEMPERATURES[5]] = np.full(t.size, np.nan)
    got, shared = measure_wander(res, time=t, groups=groups)
    assert whole is not None and shared is not None and abs(shared - whole) < 0.1, (
        shared, whole)
    assert abs(shared - WANDER_SHARED) > 0.05 or abs(whole - WANDER_SHARED) <= 0.05
    short = dict(res)
    short[TEMPERATURES[0]] = np.where(t < 600.0, res[TEMPERATURES[0]], np.nan)
    got, _ = measure_wander(short, time=t, groups=groups)
    assert TEMPERATURES[0] not in got and TEMPERATURES[1] in got
