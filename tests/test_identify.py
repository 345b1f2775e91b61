"""Identification: reference-engine data, a differently parameterised engine, refusals."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from fdi_expert.channels import PAPER_SENSORS as MEASURED
from fdi_expert.channels import RESIDUAL_CHANNELS
from fdi_expert.errors import ModelError
from fdi_expert.io.series import write_csv
from fdi_expert.model import EngineModel
from fdi_expert.model.equations import paper_from_reduced, reduced_from_paper
from fdi_expert.model.identify import identify
from fdi_expert.model.simulate import bench_scenario, simulate


def noise_floor(model: EngineModel, seed: int) -> dict[str, float]:
    """Residual std of the true model on its own noisy data: the best any fit can do."""
    run = simulate(model, bench_scenario(model, n_points=60, hold_s=40, seed=seed))
    res = model.residuals(run)
    return {ch: float(np.std(res[ch])) for ch in RESIDUAL_CHANNELS}


def other_engine(model: EngineModel) -> EngineModel:
    """An engine that is not the reference: other fuel map, breathing, efficiency, pipes, noise."""
    c = model.constants
    b1, b2, b3 = c.b_c
    a1, a2, a3 = c.a_c
    red = reduced_from_paper(c.a_T)
    red[:, 0] += np.linspace(-15, 15, 8)
    red[:, 1] *= 1.05
    aT = paper_from_reduced(red)
    c2 = replace(c, b_c=(b1, b2 * 1.04, b3 * 0.97), a_c=(a1 * 1.05, a2, a3),
                 d_c=tuple(np.array(c.d_c) * np.array([1.02, 1, 1, 1, 1, 1, 1])),
                 a_T=tuple(map(tuple, aT)),
                 filter=replace(c.filter, length=c.filter.length * 1.6, diameter=c.filter.diameter * 1.3),
                 feed=replace(c.feed, length=c.feed.length * 0.7), P_ref=c.P_ref * 1.2)
    s = model.file.sensors
    sensors = replace(s, noise_std={**s.noise_std, "engine_power": 0.6,
                                    "pump_inlet_pressure": 0.01, "exhaust_temp_cyl3": 2.5})
    return EngineModel(replace(model.file, constants=c2, sensors=sensors, name="other"))


@pytest.mark.parametrize("which", ["reference", "other"])
def test_held_out_residuals_reach_the_noise(model, which):
    truth = model if which == "reference" else other_engine(model)
    run = simulate(truth, bench_scenario(truth, n_points=80, hold_s=50, seed=11))
    res = identify(run, prior=model.file, source=f"{which}.csv", sha256="0" * 64)
    floor = noise_floor(truth, seed=12)
    for f in res.fits:
        assert f.rms_held_out <= 1.15 * floor[f.channel] + 1e-4, (f.channel, f, floor[f.channel])
        if f.channel != "fuel_filter_dp":   # its signal is near its noise: R2 says little
            assert f.r2_held_out > 0.8
    assert res.model.provenance["data_sha256"] == "0" * 64
    assert res.model.operating_range.engine_speed[0] >= 690


def test_identified_model_file_round_trips(model, tmp_path):
    from fdi_expert.model import load_model
    from fdi_expert.model.modelfile import dump_model
    run = simulate(model, bench_scenario(model, n_points=30, hold_s=30, seed=3))
    res = identify(run, prior=model.file, source="a.csv", sha256="1" * 64)
    p = tmp_path / "m.yaml"
    p.write_text(dump_model(res.model), encoding="utf-8")
    back = load_model(p)
    assert back.constants == res.model.constants
    assert back.noise == res.model.noise


def test_rack_on_one_load_line_is_warned_of_and_a_varied_load_is_not(model):
    """Holds on the propeller law only (a fixed-pitch ship's data) cannot tell the fuel map
    from the combustion: identify warns (it does not refuse), and says what data would."""
    one = simulate(model, bench_scenario(model, n_points=12, hold_s=30, seed=4,
                                         load_band=(1.0, 1.0)))
    res = identify(one, prior=model.file, source="a.csv", sha256="")
    assert any("one load line" in w and "another load for the same speed" in w
               for w in res.warnings), res.warnings
    varied = identify(_bench(model), prior=model.file, source="a.csv", sha256="")
    assert not any("one load line" in w for w in varied.warnings), varied.warnings


def _bench(model, n_points=30):
    return simulate(model, bench_scenario(model, n_points=n_points, hold_s=30, seed=4))


@pytest.mark.parametrize(("mutate", "match"), [
    (lambda d: {k: v[:20] for k, v in d.items()}, r"only 20 complete rows"),
    (lambda d: {k: (np.full_like(v, v[0]) if k in ("engine_speed", "rack_position") else v)
                for k, v in d.items()}, r"1 operating point"),
    (lambda d: {k: v for k, v in d.items() if k != "pump_inlet_pressure"},
     r"missing column\(s\) pump_inlet_pressure"),
    (lambda d: {k: (np.full(v.shape, np.nan) if k == "engine_power" else v) for k, v in d.items()},
     r"column engine_power: no numeric value"),
], ids=["too-few-rows", "single-point", "missing-channel", "nan-everywhere"])
def test_data_that_cannot_identify_is_refused(model, mutate, match):
    d = {k: np.asarray(v, dtype=float) for k, v in _bench(model).items() if k in MEASURED}
    with pytest.raises(ModelError, match=match):
        identify(mutate(d), prior=model.file, source="x.csv", sha256="")


def test_cli_identify_prints_fit_and_writes_model(model, tmp_path, run_cli):
    run = _bench(model, n_points=40)
    csv = tmp_path / "healthy.csv"
    write_csv(csv, {"time": run["time"], **{ch: run[ch] for ch in MEASURED}})
    out = tmp_path / "m.yaml"
    code, stdout, err = run_cli("identify", csv, "--out", out)
    assert code == 0, err
    assert "held out" in stdout and "operating regions in" in stdout and "engine_power" in stdout
    assert "nan" not in stdout                     # fuel_filter_dp's figures it has none of
    dp = next(ln for ln in stdout.splitlines() if ln.startswith("fuel_filter_dp "))
    assert dp.split()[-2:] == ["-", "-"], dp
    assert "fuel_filter_dp: derived (inlet minus pump inlet pressure)" in stdout
    assert out.exists()
    code, _, err = run_cli("signatures", "--model", out)
    assert code == 0, err


def test_cli_identify_refusal_is_one_line_exit_2_and_writes_nothing(tmp_path, run_cli):
    csv = tmp_path / "one.csv"
    csv.write_text("time,engine_speed,rack_position\n0,1500,70\n", encoding="utf-8")
    out = tmp_path / "m.yaml"
    code, _, err = run_cli("identify", csv, "--out", out)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("fdi-expert: error:") and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("tau", [6.0, 20.0])
def test_thermocouple_time_constant_is_identified_from_settling_rows(model, tau):
    from fdi_expert.model.simulate import bench_scenario
    truth = EngineModel(replace(model.file, sensors=replace(model.file.sensors,
                                                            temperature_tau_s=tau)))
    run = simulate(truth, bench_scenario(truth, n_points=50, hold_s=60 + 6 * tau, seed=21, lag=True))
    res = identify(run, prior=model.file, source="lagged.csv", sha256="0" * 64)
    got = res.model.sensors.temperature_tau_s
    assert abs(got - tau) <= 0.15 * tau, got
    assert "fitted per probe on" in res.model.provenance["temperature_tau"]
    floor = noise_floor(truth, seed=22)               # steady rows reach the noise again
    for f in res.fits:
        if f.channel.startswith("exhaust_temp"):
            assert f.rms_held_out <= 1.2 * floor[f.channel], (f.channel, f.rms_held_out)


def test_without_time_the_prior_time_constant_is_kept(model):
    from fdi_expert.model.simulate import bench_scenario
    run = simulate(model, bench_scenario(model, n_points=40, hold_s=40, seed=3))
    run = {k: v for k, v in run.items() if k != "time"}
    res = identify(run, prior=model.file, source="x.csv", sha256="0" * 64)
    assert res.model.sensors.temperature_tau_s == model.file.sensors.temperature_tau_s
    assert "kept from the prior" in res.model.provenance["temperature_tau"]
