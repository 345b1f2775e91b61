"""Monitor on the real pipeline: simulate with the model, monitor, check episodes and delays."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from fdi_expert.diagnosis import load_diagnoser
from fdi_expert.faults import FaultSpec
from fdi_expert.model.simulate import FaultEvent, load_scenario, simulate
from fdi_expert.monitor import Monitor, ewma_frozen
from fdi_expert.resources import shipped


@pytest.fixture(scope="module")
def mon():
    return Monitor(load_diagnoser())


def run_scenario(mon, model, name, **changes):
    from dataclasses import replace
    sc = load_scenario(shipped(f"scenarios/{name}.yaml"), model)
    if changes:
        sc = replace(sc, **changes)
    run = simulate(model, sc)
    data = {k: v for k, v in run.items() if k not in ("time", "true_fault")}
    return run, mon.run(run["time"], data)


def first_fault(res, start, stop=None):
    t = res.time
    m = (t >= start) & (t < (stop if stop is not None else np.inf)) & (res.status == "fault")
    return float(t[m][0] - start) if m.any() else None


def test_paper_bench_finds_both_faults_and_keeps_healthy_stretches_quiet(mon, model):
    run, res = run_scenario(mon, model, "paper-bench")
    t = res.time
    assert not np.any(res.status[t < 950] == "fault")               # healthy start
    d_clog = first_fault(res, 950, 1640)                              # soft clogging, 2 %
    d_leak = first_fault(res, 2595, 3190)                             # soft leak, 1 %
    assert d_clog is not None and d_clog <= 300, d_clog                # the slow memory finds it
    assert d_leak is not None and d_leak <= 120, d_leak
    during = res.status[(t >= 1300) & (t < 2200)]
    assert np.mean(during == "fault") >= 0.95
    assert set(res.top_fault[(t >= 1100) & (t < 2200)]) <= {"F3", ""}
    assert set(res.top_fault[t >= 2800]) <= {"F4", "F5", "F6"}
    # healthy again: the episode closes once the slow memory (100 s) has forgotten the fault
    assert not np.any(res.status[(t >= 2200 + 300) & (t < 2595)] == "fault")
    kinds = [e.fault for e in res.episodes]
    assert kinds[0] == "F3" and set(res.episodes[-1].group) == {"F4", "F5", "F6"}
    print(f"\ndetection delay: soft clogging {d_clog:.0f} s, soft leak {d_leak:.0f} s")


@pytest.mark.parametrize(("spec", "sev", "expect"), [
    (FaultSpec("F3"), 0.08, {"F3"}),
    (FaultSpec("F6"), 0.05, {"F4", "F5", "F6"}),
    (FaultSpec("F1", cylinder=4, direction="decrease"), 0.05, {"F1"}),
], ids=["rough-clogging", "rough-leak", "F1-cyl4"])
def test_rough_faults_found_within_a_minute(mon, model, spec, sev, expect):
    run, res = run_scenario(mon, model, "paper-bench",
                            faults=(FaultEvent(spec, 600.0, None, sev),),
                            time=np.arange(1200.0), engine_speed=np.full(1200, 1500.0),
                            rack_position=np.full(1200, load_scenario(
                                shipped("scenarios/paper-bench.yaml"), model).rack_position[0]))
    delay = first_fault(res, 600)
    assert delay is not None and delay <= 60, delay
    assert not np.any(res.status[res.time < 600] == "fault")
    top = res.top_fault[res.time >= 700]
    assert np.mean(np.isin(top, list(expect))) >= 0.95, dict(zip(*np.unique(top, return_counts=True)))
    assert res.episodes[0].fault in expect
    if spec.fault == "F1":
        assert res.episodes[0].detail == {"cylinder": 4, "direction": "decrease"}


def test_transients_of_speed_and_rack_raise_no_alarm(mon, model):
    run, res = run_scenario(mon, model, "manoeuvres")
    assert res.transient.any()                                        # the steps were seen
    assert not np.any(res.status == "fault"), res.episodes


def test_one_wild_sample_does_not_toggle_the_status(mon, model):
    run, res0 = run_scenario(mon, model, "manoeuvres")
    data = {k: v.copy() for k, v in run.items() if k not in ("time", "true_fault")}
    data["fuel_filter_inlet_pressure"][700] += 0.5                    # one sample, 30 sigma
    data["exhaust_temp_cyl2"][800] += 60.0
    res = mon.run(run["time"], data)
    assert not np.any(res.status == "fault")


def test_ewma_freezes_over_transients_and_unobserved_rows():
    z = np.ones((6, 1))
    z[3, 0] = np.nan
    frozen = np.array([False, False, True, False, False, False])
    y = ewma_frozen(z, frozen, 0.5)[:, 0]
    assert y[0] == pytest.approx(0.5) and y[1] == pytest.approx(0.75)
    assert y[2] == pytest.approx(0.75)                                # frozen: holds
    assert np.isnan(y[3])                                             # unobserved: no evidence
    assert y[4] == pytest.approx(0.875)                               # resumes from the state


def test_cli_monitor_writes_the_contract_columns_and_a_plot(run_cli, tmp_path):
    series = tmp_path / "bench.csv"
    code, _, err = run_cli("simulate", "paper-bench.yaml", "--out", series)
    assert code == 0, err
    out, fig = tmp_path / "results.csv", tmp_path / "fig.png"
    code, _, err = run_cli("monitor", series, "--out", out, "--plot", fig)
    assert code == 0, err
    df = pd.read_csv(out, keep_default_na=False)
    assert list(df.columns[:10]) == ["time", "status", "p_no_fault", "p_F1", "p_F2", "p_F3",
                                     "p_F4", "p_F5", "p_F6", "top_fault"]
    assert len(df) == 3800 and set(df["status"]) <= {"fault", "normal", "indeterminate"}
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "episode(s)" in err and "F3 clogged fuel filter" in err
    assert "F4, F5, F6 (cannot be told apart by these sensors)" in err
    first = out.read_bytes()
    code, _, _ = run_cli("monitor", series, "--out", out)
    assert out.read_bytes() == first                                   # deterministic
    code, _, _ = run_cli("monitor", series, "--out", out, "--fail-on", "fault")
    assert code == 1


@pytest.mark.parametrize(("text", "match"), [
    ("time;engine_speed\n0;1500\n", r"uses ';' as separator"),
    ("time,engine_speed,rack_position\n0,1500,70\n2,1500,70\n1,1500,70\n", r"row 3: time 1 does not increase"),
    ("time,engine_speed\n0,fast\n", r"row 1.*engine_speed"),
    ("", r"empty"),
], ids=["semicolon", "non-monotonic", "not-a-number", "empty"])
def test_cli_monitor_bad_series_one_line_exit_2(run_cli, tmp_path, text, match):
    import re
    p = tmp_path / "s.csv"
    p.write_text(text)
    out = tmp_path / "r.csv"
    code, stdout, err = run_cli("monitor", p, "--out", out)
    assert code == 2 and not out.exists()
    assert err.count("\n") == 1 and "Traceback" not in err and re.search(match, err), err


def test_missing_channel_degrades_never_crashes(mon, model):
    run, _ = run_scenario(mon, model, "manoeuvres")
    data = {k: v for k, v in run.items() if k not in ("time", "true_fault", "engine_power")}
    data["rack_position"] = data["rack_position"].copy()
    data["rack_position"][100:200] = np.nan
    res = mon.run(run["time"], data)
    assert np.all(res.status[100:200] == "indeterminate")
    assert np.all(np.isnan(res.evidence[:, 0]))                       # power: unobserved
    assert any("without a valid speed or rack" in w for w in res.warnings)


def test_iso_times_come_back_as_given(run_cli, tmp_path, model):
    from fdi_expert.channels import MEASURED
    sc = load_scenario(shipped("scenarios/manoeuvres.yaml"), model)
    run = simulate(model, sc)
    t = pd.Timestamp("2026-12-01T00:00:00Z") + pd.to_timedelta(run["time"][:600], unit="s")
    iso = t.strftime("%Y-%m-%dT%H:%M:%SZ")
    df = pd.DataFrame({"time": iso, **{ch: run[ch][:600] for ch in MEASURED}})
    p = tmp_path / "iso.csv"
    df.to_csv(p, index=False)
    out = tmp_path / "r.csv"
    code, _, err = run_cli("monitor", p, "--out", out)
    assert code == 0, err
    back = pd.read_csv(out, keep_default_na=False)
    assert list(back["time"][:2]) == ["2026-12-01T00:00:00Z", "2026-12-01T00:00:01Z"]


def test_a_gap_in_the_data_restarts_and_raises_no_alarm(mon, model):
    from dataclasses import replace
    sc = load_scenario(shipped("scenarios/manoeuvres.yaml"), model)
    run = simulate(model, sc)
    keep = np.r_[np.arange(0, 1000), np.arange(1900, run["time"].size)]  # 15 min missing
    data = {k: v[keep] for k, v in run.items() if k not in ("time", "true_fault")}
    t = run["time"][keep]
    res = mon.run(t, data)
    assert not np.any(res.status == "fault"), res.episodes
    assert res.transient[1000]                            # the hold-off after the restart
    # and a fault that starts during the gap is found after it
    sc2 = replace(sc, faults=(FaultEvent(FaultSpec("F6"), 1500.0, None, 0.05),))
    run2 = simulate(model, sc2)
    res2 = mon.run(t, {k: v[keep] for k, v in run2.items() if k not in ("time", "true_fault")})
    assert np.any(res2.status[t >= 1900] == "fault") and not np.any(res2.status[t < 1000] == "fault")


def test_ewma_restarts_from_zero():
    z = np.ones((6, 1))
    restart = np.array([True, False, False, True, False, False])
    y = ewma_frozen(z, np.zeros(6, bool), 0.5, restart=restart)[:, 0]
    assert y[2] == pytest.approx(0.875) and y[3] == pytest.approx(0.5)


@pytest.mark.parametrize("dt", [0.2, 5.0], ids=["5Hz", "0.2Hz"])
def test_other_sampling_rates_use_the_same_times(mon, model, dt):
    from fdi_expert.model.simulate import Scenario, propeller_rack
    n = int(round(1500 / dt))
    t = np.arange(n) * dt
    x = float(propeller_rack(model, [1500.0])[0])
    sc = Scenario(name="rate", seed=8, dt_s=dt, time=t, engine_speed=np.full(n, 1500.0),
                  rack_position=np.full(n, x), faults=(FaultEvent(FaultSpec("F6"), 800.0, None, 0.05),),
                  noise=True, lag=True)
    run = simulate(model, sc)
    res = mon.run(t, {k: v for k, v in run.items() if k not in ("time", "true_fault")})
    assert not np.any(res.status[t < 800] == "fault")
    delay = first_fault(res, 800)
    assert delay is not None and delay <= 60, delay
    assert set(res.episodes[0].group) == {"F4", "F5", "F6"}
