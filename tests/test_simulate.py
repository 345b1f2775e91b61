"""Simulation: scenarios, faults with onset/end, noise, lag, determinism, the paper's bench."""

from __future__ import annotations

import numpy as np
import pytest

from fdi_expert.errors import ScenarioError
from fdi_expert.io.series import read_series
from fdi_expert.model.simulate import first_order_lag, load_scenario, simulate
from fdi_expert.resources import shipped


def write(tmp_path, text):
    p = tmp_path / "s.yaml"
    p.write_text(text, encoding="utf-8")
    return p


BASE = """schema_version: 1
kind: fdi-expert-scenario
seed: 3
profile:
  - {hold: 100, engine_speed: 1500, propeller_law: true}
  - {ramp: 50, engine_speed: 1700, rack_position: 85}
  - {propeller_sweep: 100, from_speed: 900, to_speed: 1800}
"""


def test_profile_segments(model, tmp_path):
    sc = load_scenario(write(tmp_path, BASE), model)
    assert sc.time.size == 250
    assert sc.engine_speed[0] == 1500 and sc.engine_speed[149] == pytest.approx(1700)
    assert sc.rack_position[149] == pytest.approx(85)
    assert sc.engine_speed[150] == 900 and sc.engine_speed[-1] == 1800


def test_fault_onset_and_end(model, tmp_path):
    text = BASE + "faults:\n  - {fault: F3, onset: 20, end: 60, severity: 0.1}\nnoise: false\nlag: false\n"
    run = simulate(model, load_scenario(write(tmp_path, text), model))
    dp = run["fuel_filter_inlet_pressure"] - run["pump_inlet_pressure"]
    assert dp[25] > dp[10] * 1.3
    assert dp[70] == pytest.approx(dp[10])
    assert list(run["true_fault"][[10, 25, 70]]) == ["none", "F3", "none"]


def test_seeded_and_deterministic(model, tmp_path):
    sc = load_scenario(write(tmp_path, BASE), model)
    a, b = simulate(model, sc), simulate(model, sc)
    assert np.array_equal(a["engine_power"], b["engine_power"])
    from dataclasses import replace
    c = simulate(model, replace(sc, seed=4))
    assert not np.array_equal(a["engine_power"], c["engine_power"])


def test_thermocouple_lag_is_first_order():
    u = np.r_[np.zeros(5), np.ones(200)]
    y = first_order_lag(u, tau_s=10.0, dt_s=1.0)
    assert y[4] == 0.0
    assert y[4 + 10] == pytest.approx(1 - np.exp(-1), rel=1e-9)


@pytest.mark.parametrize(("text", "match"), [
    (BASE.replace("seed: 3", "seed: yes"), r"seed: expected a whole number, got bool"),
    (BASE + "faults:\n  - {fault: F9, onset: 1, severity: 0.1}\n", r"unknown fault 'F9'"),
    (BASE + "faults:\n  - {fault: F1, onset: 1, severity: 0.1}\n", r"F1 needs 'cylinder'"),
    (BASE + "faults:\n  - {fault: F3, onset: 1, severity: 2}\n", r"severity: 2 is not allowed; expected a number within"),
    (BASE + "bogus: 1\n", r"bogus: unknown key"),
    ("profile: []\n", r"profile: expected a list of at least 1 item"),
], ids=["yes-seed", "unknown-fault", "f1-no-cylinder", "severity-range", "unknown-key", "empty"])
def test_bad_scenarios(model, tmp_path, text, match):
    with pytest.raises(ScenarioError, match=match):
        load_scenario(write(tmp_path, text), model)


def test_paper_bench_scenario_runs_from_cli(tmp_path, run_cli):
    out = tmp_path / "bench.csv"
    code, _, err = run_cli("simulate", "shipped:scenarios/paper-bench.yaml", "--out", out,
                           cwd=tmp_path)
    assert code == 0, err
    s = read_series(out)
    assert len(s) == 3800
    dp = s.channels["fuel_filter_inlet_pressure"] - s.channels["pump_inlet_pressure"]
    assert dp[1700:2150].mean() > dp[100:900].mean() + 0.02     # rough clogging
    assert s.channels["engine_power"][3300:].mean() < s.channels["engine_power"][100:900].mean() - 4
    assert shipped("scenarios/paper-bench.yaml").exists()
