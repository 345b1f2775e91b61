"""How bad (issue #21, part 1): the severity of a probable fault with its interval."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fdi_expert.channels import ESTIMATED
from fdi_expert.diagnosis import load_diagnoser
from fdi_expert.evaluate.engines import truth_engine
from fdi_expert.evaluate.physics import Conditions
from fdi_expert.faults import FaultSpec
from fdi_expert.severity import estimate_severity, severity_of
from fdi_expert.signatures import variant_residuals

SPECS = (FaultSpec("F3"), FaultSpec("F1", cylinder=2, direction="decrease"),
         FaultSpec("F1", cylinder=5, direction="increase"), FaultSpec("F6"),
         FaultSpec("F2", mode="lhv_down"))


@pytest.fixture(scope="module")
def dx():
    return load_diagnoser()


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: f"{s.fault}{s.detail() or ''}")
def test_noise_free_residuals_give_the_severity_back(model, spec):
    speed, rack = np.array([1100.0, 1700.0]), np.array([45.0, 80.0])
    g = variant_residuals(model, spec, speed, rack, 0.1, speed_coupling=0.0)
    chans = list(ESTIMATED)
    R = np.stack([g[ch] for ch in chans], axis=1)
    S = np.full(R.shape, 1.0)
    now, low, high = estimate_severity(model, spec, speed, rack, R, S, chans)
    np.testing.assert_allclose(now, 0.1, atol=2e-3)
    assert np.all(low < 0.1) and np.all(high > 0.1)


def test_the_interval_widens_with_the_spread_and_unobserved_channels_drop_out(model):
    spec = FaultSpec("F3")
    speed, rack = np.array([1500.0]), np.array([70.0])
    g = variant_residuals(model, spec, speed, rack, 0.1, speed_coupling=0.0)
    chans = list(ESTIMATED)
    R = np.stack([g[ch] for ch in chans], axis=1)
    base = np.array([[model.file.noise[ch].std for ch in chans]])
    _, lo1, hi1 = estimate_severity(model, spec, speed, rack, R, base, chans)
    _, lo2, hi2 = estimate_severity(model, spec, speed, rack, R, 3 * base, chans)
    assert hi2 - lo2 > hi1 - lo1
    only_temps = np.where([[ch.startswith(("exhaust", "turbine")) for ch in chans]], R, np.nan)
    now, *_ = estimate_severity(model, spec, speed, rack, only_temps, base, chans)
    assert np.isnan(now[0])          # a clog moves no temperature: nothing to size it by
    assert severity_of(model, spec, 1500.0, 70.0,
                       {ch: float(v) for ch, v in zip(chans, only_temps[0]) if np.isfinite(v)},
                       {ch: 1.0 for ch in chans}) is None


def _snapshots(truth, spec, sev, rng):
    n = sev.size
    speed = rng.uniform(900, 1800, n)
    rack = np.clip(truth.propeller_rack(speed) * rng.uniform(0.9, 1.1, n), 5, 100)
    return truth.measure(time=np.arange(n, dtype=float), speed=speed, rack=rack,
                         faults=[(spec, sev)], conditions=Conditions(room_C=30.0, sea_C=20.0),
                         rng=rng, lag=False, independent=True)


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: f"{s.fault}{s.detail() or ''}")
def test_the_90_percent_interval_holds_the_truth_on_the_engine_of_the_model(model, dx, spec):
    """Snapshots of the engine the model describes (its own equations, white sensor noise),
    faults 4-12 %, three seeds: the interval holds the true severity about as often as it says
    (measured 0.88-0.99 per fault and seed), the estimate is unbiased (|mean error| under 0.01;
    measured under 0.007)."""
    err, hit = [], []
    for seed in (3, 11, 19):
        rng = np.random.default_rng(seed)
        truth = truth_engine("reference", model, seed=seed)
        sev = rng.uniform(0.04, 0.12, 40)
        out = _snapshots(truth, spec, sev, rng)
        for i in range(sev.size):
            d = dx.diagnose({ch: float(v[i]) for ch, v in out.items()})
            r = next(r for r in d.ranking if r.fault == spec.fault)
            if r.severity is None or r.detail != spec.detail():
                continue
            err.append(r.severity.now - sev[i])
            hit.append(r.severity.low <= sev[i] <= r.severity.high)
    assert len(hit) >= 60                 # most snapshots are sized (the fault is probable)
    assert np.mean(hit) >= 0.8
    assert abs(np.mean(err)) < 0.01


def test_a_healthy_snapshot_sizes_nothing_and_json_carries_the_field(run_cli):
    code, out, err = run_cli("diagnose", "shipped:examples/snapshot.json", "--format", "json")
    assert code == 0, err
    d = json.loads(out)
    d = d[0] if isinstance(d, list) else d
    assert all("severity" in r for r in d["ranking"])
    assert all(r["severity"] is None for r in d["ranking"])


def test_a_clog_is_sized_in_the_report_and_the_json(model, dx, tmp_path, run_cli):
    truth = truth_engine("reference", model, seed=3)
    out = _snapshots(truth, FaultSpec("F3"), np.array([0.15]), np.random.default_rng(4))
    snap = tmp_path / "clog.json"
    snap.write_text(json.dumps({"time": 0, "measurements": {k: float(v[0])
                                                            for k, v in out.items()}}))
    code, text, err = run_cli("diagnose", str(snap))
    assert code == 0, err
    assert "how bad:" in text and "of the filter's flow diameter lost" in text
    code, js, err = run_cli("diagnose", str(snap), "--format", "json")
    top = json.loads(js)["ranking"][0]
    assert top["fault"] == "F3"
    s = top["severity"]
    assert set(s) == {"now", "low", "high", "unit", "level"}
    assert s["low"] <= s["now"] <= s["high"] and s["level"] == 0.9
    assert abs(s["now"] - 0.15) < 0.05


def test_the_rated_point_is_each_model_files_own_and_kept_once_computed(model, monkeypatch):
    """The rated point is the bisection's on each model file (one whose fuel map differs gets
    its own, not the first's), computed once per file, and the files kept are bounded."""
    from dataclasses import replace

    import fdi_expert.model.simulate as sim
    from fdi_expert import indicators
    from fdi_expert.model import EngineModel

    n = float(model.file.rated.engine_speed)
    plain = sim.propeller_rack
    assert indicators.rated_point(model) == (n, float(plain(model, np.array([n]))[0]))
    c = model.constants
    other = EngineModel(replace(model.file, constants=replace(
        c, b_c=(c.b_c[0], c.b_c[1] * 1.1, c.b_c[2]))))
    x_other = float(plain(other, np.array([n]))[0])
    assert indicators.rated_point(other) == (n, x_other) != indicators.rated_point(model)
    calls = []
    monkeypatch.setattr(sim, "propeller_rack", lambda *a: calls.append(1) or plain(*a))
    assert indicators.rated_point(other) == (n, x_other) and not calls
    for i in range(indicators.RATED_CACHED + 5):
        indicators.rated_point(EngineModel(replace(model.file, name=f"m{i}")))
    assert len(calls) == indicators.RATED_CACHED + 5
    assert len(indicators._RATED) <= indicators.RATED_CACHED
