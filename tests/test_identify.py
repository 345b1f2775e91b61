"""Identification: reference-engine data, a differently parameterised engine, refusals."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from fdi_expert.channels import PAPER_SENSORS as MEASURED
from fdi_expert.channels import RESIDUAL_CHANNELS, TEMPERATURES
from fdi_expert.errors import ModelError
from fdi_expert.io.series import write_csv
from fdi_expert.model import EngineModel
from fdi_expert.model.equations import paper_from_reduced, reduced_from_paper
from fdi_expert.model.identify import identify
from fdi_expert.model.simulate import bench_scenario, simulate
from fdi_expert.units import PRESSURES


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
    (lambda d: {k: (v / 100.0 if k == "rack_position" else v) for k, v in d.items()},
     r"rack range 0\.\d %\) \(rack_position reads at most 0\.\d+: a fraction of travel\?"),
], ids=["too-few-rows", "single-point", "missing-channel", "nan-everywhere", "rack-fraction"])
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


def test_cli_identify_without_a_time_column_fits_independent_samples(model, tmp_path, run_cli):
    """A logbook written without its time column: the rows are independent samples, as they
    are with the times (not 1 s apart, which left one row outside "fast transients"); the
    figures are those identified with the times, and the shape line says how it was read."""
    import json

    from fdi_expert.evaluate.campaign import IdentificationPlan
    from fdi_expert.evaluate.engines import truth_engine
    from fdi_expert.evaluate.runs import identification_data
    truth = truth_engine("unseen-physics", model, seed=3)
    data = identification_data(truth, IdentificationPlan(shape="logbook", rows=200),
                               np.random.default_rng(4))
    got = {}
    for name, cols in (("timed", {"time": data["time"]}), ("untimed", {})):
        csv = tmp_path / f"{name}.csv"
        write_csv(csv, {**cols, **{ch: data[ch] for ch in MEASURED}})
        # the path as given, not as the reader names it (a doubled slash)
        code, stdout, err = run_cli("identify", f"{tmp_path}//{name}.csv", "--out",
                                    tmp_path / f"{name}.yaml", "--format", "json")
        assert code == 0, err
        assert "1 s apart" not in err
        d = json.loads(stdout)
        got[name] = d["channels"]
        # what was decided about the data, and every warning printed, in the JSON too
        assert d["data"]["shape"] == "logbook" and d["data"]["averaging_s"] == 0
        assert d["data"]["period_s"] == (600 if name == "timed" else None)
        assert d["thermocouples"]["tau_s"] > 0 and "kept from the prior" in d[
            "thermocouples"]["how"]
        assert d["warnings"] and all(w in err for w in d["warnings"])
        assert any("stored together as model error" in w for w in d["warnings"])
        assert d["rows_complete"] == d["rows_fit"] == 200
    assert got["untimed"] == got["timed"]
    code, stdout, err = run_cli("identify", tmp_path / "untimed.csv", "--out",
                                tmp_path / "u2.yaml")
    assert code == 0, err
    assert "no time column: rows taken as independent samples" in stdout
    assert "--shape means --averaging" in stdout
    assert "held-out RMS above" not in stdout        # these figures add up
    # a calibration run is a time series: one without a time column is refused
    code, _, err = run_cli("identify", tmp_path / "timed.csv", "--out", tmp_path / "c.yaml",
                           "--calibration", tmp_path / "untimed.csv")
    assert code == 2 and "a calibration run needs a time column" in err, err
    assert not (tmp_path / "c.yaml").exists()


def test_a_table_whose_held_out_figures_do_not_add_up_says_why(model):
    """Held-out temperatures well above noise, model error and wander together (helper-26's
    logbook: 5.3 K held out against 1.5, 2.3 and 2.4 K; the temperatures there share a shift
    of 4.5 K, which the model error leaves to the conditions' hypothesis): a line after the
    table names the channels and the two reasons; a channel that adds up is not named."""
    from fdi_expert.model.identify import ChannelFit, IdentifyResult

    def fit(ch, held):
        return ChannelFit(ch, 1.0, 0.9, held, 0.8, 0.0, held, held, 1, 1.5, 2.27, 2.4)
    res = IdentifyResult(model.file, (fit("exhaust_temp_cyl1", 5.34), fit("exhaust_temp_cyl2",
                                                                          5.0),
                                      fit("engine_power", 3.7)), 70, 70, 70, 30, (), None, 5)
    (line,) = [ln for ln in res.format().splitlines() if ln.startswith("held-out RMS above")]
    assert "(exhaust_temp_cyl1, exhaust_temp_cyl2)" in line and "engine_power" not in line
    assert "conditions' hypothesis (C1)" in line and "'growth'" in line


def test_identify_on_means_says_which_rows_it_left_out_and_why(model, tmp_path, run_cli):
    """A historian's 1-min means: the means over a change of operating point (and the one
    after each) are left out; a warning counts them and says why, the table's first line says
    how many of the complete rows were used, and the JSON has the shape and the averaging."""
    import json

    from fdi_expert.evaluate.campaign import IdentificationPlan
    from fdi_expert.evaluate.engines import truth_engine
    from fdi_expert.evaluate.runs import identification_data
    truth = truth_engine("unseen-physics", model, seed=3)
    data = identification_data(truth, IdentificationPlan(shape="historian", rows=300),
                               np.random.default_rng(4))
    csv = tmp_path / "means.csv"
    write_csv(csv, {"time": data["time"], **{ch: data[ch] for ch in MEASURED}})
    code, stdout, err = run_cli("identify", csv, "--out", tmp_path / "m.yaml")
    assert code == 0, err
    (w,) = [w for w in err.splitlines() if "complete rows left out" in w]
    left = int(w.split(".csv: ", 1)[1].split(" of ")[0])
    assert 0 < left < 300 and "means over a change of operating point" in w, w
    assert f"identified on {300 - left} rows of 300 complete ({left} left out" in stdout
    code, stdout, err = run_cli("identify", csv, "--out", tmp_path / "m2.yaml", "--format",
                                "json")
    d = json.loads(stdout)
    assert d["data"]["shape"] == "means" and d["data"]["averaging_s"] == 60
    assert d["rows_complete"] - d["rows_fit"] == left


def test_a_logbook_of_two_rows_per_point_read_as_means_says_how_to_say_otherwise(
        model, tmp_path, run_cli):
    """A logbook that wrote two settled rows at each point, 10 min apart: half its consecutive
    rows at one point, so the rows are recognised as a historian's means, and the means at a
    change of point are left out, leaving too few. The refusal said "only 2 rows outside fast
    transients"; it now says how the rows were taken and to say --shape logbook, with which
    the same file identifies (helper-32's trial)."""
    from fdi_expert.evaluate.campaign import IdentificationPlan
    from fdi_expert.evaluate.engines import truth_engine
    from fdi_expert.evaluate.runs import identification_data
    truth = truth_engine("unseen-physics", model, seed=3)
    data = identification_data(truth, IdentificationPlan(shape="logbook", rows=60),
                               np.random.default_rng(4))
    pairs = {ch: np.repeat(data[ch], 2) for ch in MEASURED}        # each point logged twice
    csv = tmp_path / "pairs.csv"
    write_csv(csv, {"time": np.arange(pairs["engine_speed"].size) * 600.0, **pairs})
    code, _, err = run_cli("identify", csv, "--out", tmp_path / "m.yaml")
    assert code == 2 and err.count("\n") == 1, err
    assert "taken as means over 600 s" in err and "say --shape logbook" in err, err
    code, _, err = run_cli("identify", csv, "--shape", "logbook", "--out", tmp_path / "m.yaml")
    assert code == 0, err


def test_cli_identify_refusal_is_one_line_exit_2_and_writes_nothing(tmp_path, run_cli):
    csv = tmp_path / "one.csv"
    csv.write_text("time,engine_speed,rack_position\n0,1500,70\n", encoding="utf-8")
    out = tmp_path / "m.yaml"
    code, _, err = run_cli("identify", csv, "--out", out)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("fdi-expert: error:") and "Traceback" not in err
    assert not out.exists()


def test_cli_identify_drops_repeated_rows_refuses_times_out_of_order_and_counts_empty_cells(
        model, tmp_path, run_cli):
    """A row repeating the one before it, or a block repeating earlier rows (an export's
    overlap), is dropped with a warning that names its line, and the rows stay a time series (the thermocouple lag still fitted); a time
    going back is a one-line error naming the line, as in the monitor; the rows left out for an
    empty reading are counted per channel, not only in the row count."""
    import pandas as pd
    run = _bench(model, n_points=20)
    df = pd.DataFrame({"time": run["time"], **{ch: run[ch] for ch in MEASURED}})
    df.loc[[30, 31, 32, 33], "exhaust_temp_cyl3"] = np.nan
    df.loc[[50], "engine_power"] = np.nan
    rep = pd.concat([df.iloc[:100], df.iloc[99:100], df.iloc[99:100], df.iloc[100:]])
    csv = tmp_path / "healthy.csv"
    rep.to_csv(csv, index=False)
    out = tmp_path / "m.yaml"
    code, stdout, err = run_cli("identify", csv, "--out", out)
    assert code == 0, err
    # line 102: the header is line 1, row 99 line 101, its first repeat line 102
    assert "healthy.csv:102: 2 row(s) repeating an earlier row" in err, err
    assert "5 of 600 rows left out for an empty reading" in err, err
    assert "exhaust_temp_cyl3 4, engine_power 1" in err, err
    assert "a row every" in stdout and "time constants" in stdout and "fitted" in stdout
    # a block written twice (an export's overlap) is dropped in the same way
    overlap = pd.concat([df.iloc[:100], df.iloc[90:100], df.iloc[100:]])
    overlap.to_csv(csv, index=False)
    out.unlink()
    code, _, err = run_cli("identify", csv, "--out", out)
    assert code == 0 and "healthy.csv:102: 10 row(s) repeating an earlier row" in err, err
    out.unlink()
    # a time going back with other readings than the row first read at that time is refused
    stray = df.iloc[95:96].copy()
    stray["engine_speed"] += 1.0
    back = pd.concat([df.iloc[:100], stray, df.iloc[100:]])
    back.to_csv(csv, index=False)
    code, _, err = run_cli("identify", csv, "--out", out)
    assert code == 2 and err.count("\n") == 1, err
    assert "healthy.csv:102: time" in err and "does not increase" in err, err
    assert not out.exists()


@pytest.mark.parametrize(("mistake", "convert"), [
    ("kPa", lambda d: {**d, **{ch: 100.0 * d[ch] for ch in PRESSURES}}),
    ("psi", lambda d: {**d, **{ch: 14.5038 * d[ch] for ch in PRESSURES}}),
    ("Pa", lambda d: {**d, **{ch: 1e5 * d[ch] for ch in PRESSURES}}),   # was 'out of range'
])
def test_identification_data_with_pressures_in_another_unit_are_refused(model, mistake,
                                                                          convert):
    d = {k: np.asarray(v, dtype=float) for k, v in _bench(model).items()
         if k in MEASURED or k == "time"}
    with pytest.raises(ModelError, match=rf"likely units mistake \({mistake}\): the fuel "
                       rf"pressures .* look like {mistake}, not bar"):
        identify(convert(d), prior=model.file, source="x.csv", sha256="")


@pytest.mark.parametrize("ch", ["exhaust_temp_cyl2", "exhaust_temp_cyl3",
                                "turbine_inlet_temp_gear"])
@pytest.mark.parametrize(("convert", "unit"), [(lambda v: v + 273.15, "kelvin"),
                                               (lambda v: 1.8 * v + 32.0, "°F")],
                         ids=["kelvin", "fahrenheit"])
def test_one_temperature_in_another_unit_is_refused(model, convert, unit, ch):
    """Named for its unit on any channel (at about 300 °C, 1.8 T + 32 is T + 273 too: the
    closer of the two names it)."""
    d = {k: np.asarray(v, dtype=float) for k, v in _bench(model).items()
         if k in MEASURED or k == "time"}
    with pytest.raises(ModelError, match=rf"likely units mistake \({unit}\): {ch} reads "
                                         r"\+\d+ K from the other temperatures"):
        identify({**d, ch: convert(d[ch])}, prior=model.file, source="x.csv", sha256="")


def test_identification_data_in_kelvin_are_warned_of_and_in_celsius_are_not(model):
    """The exhaust temperatures of engines of other physics differ too much from the prior's
    for its pattern to decide (the prior extrapolated to another engine's rack reads below
    0 °C): a median hotter than any exhaust's is a warning, not a refusal; °C data get none."""
    d = {k: np.asarray(v, dtype=float) for k, v in _bench(model).items()
         if k in MEASURED or k == "time"}
    plain = identify(d, prior=model.file, source="x.csv", sha256="")
    assert not any("kelvin" in w for w in plain.warnings), plain.warnings
    kelvin = identify({k: v + 273.15 if k in TEMPERATURES else v for k, v in d.items()},
                      prior=model.file, source="x.csv", sha256="")
    assert any("if they are in kelvin or °F, convert them first" in w
               for w in kelvin.warnings), kelvin.warnings
    # a hotter engine's data in kelvin: its hottest readings are beyond the plausible range;
    # the unit is warned of first, and those rows are put down to it, not to a sensor
    hot = identify({k: v + 150.0 + 273.15 if k in TEMPERATURES else v for k, v in d.items()},
                   prior=model.file, source="x.csv", sha256="")
    assert "convert them first" in hot.warnings[0], hot.warnings
    ranged = [w for w in hot.warnings if "outside the plausible range" in w]
    assert ranged and all("likely the temperatures' unit" in w and "sensor problem" not in w
                          for w in ranged), hot.warnings


MANOEUVRES = """schema_version: 1
kind: fdi-expert-scenario
name: manoeuvres-short
seed: 4
dt_s: 1.0
profile:
  - {hold: 100, engine_speed: 1200, propeller_law: true}
  - {ramp: 20, engine_speed: 1700, propeller_law: true}
  - {hold: 100, engine_speed: 1700, propeller_law: true}
  - {ramp: 5, engine_speed: 1700, rack_position: 60}
  - {hold: 100, engine_speed: 1700, rack_position: 60}
  - {ramp: 30, engine_speed: 1000, propeller_law: true}
  - {hold: 100, engine_speed: 1000, propeller_law: true}
  - {propeller_sweep: 300, from_speed: 1000, to_speed: 1800}
  - {hold: 100, engine_speed: 1800, propeller_law: true}
  - {ramp: 10, engine_speed: 1400, propeller_law: true}
  - {hold: 200, engine_speed: 1400, propeller_law: true}
noise: true
lag: true
"""


def test_a_model_that_gets_the_physics_backwards_is_warned_of_and_no_knowledge_is_built_on_it(
        tmp_path, run_cli):
    """Healthy manoeuvres on the propeller law with a single hold off it: the fit reproduces
    the rows and its constants trade against each other (d_c of order 1e6), so that more fuel
    in a cylinder lowers the power and cools its exhaust. ``identify`` says so (it does not
    refuse); ``kb build`` refuses the model in one line, since more and less fuel move the
    power the same way on its signature table; the shipped model passes both checks."""
    from fdi_expert.model import load_default_model
    from fdi_expert.model.plausible import implausible
    scen = tmp_path / "manoeuvres.yaml"
    scen.write_text(MANOEUVRES, encoding="utf-8")
    csv, out = tmp_path / "healthy.csv", tmp_path / "m.yaml"
    code, _, err = run_cli("simulate", scen, "--out", csv)
    assert code == 0, err
    code, _, err = run_cli("identify", csv, "--out", out)
    assert code == 0, err
    assert "the model gets the physics backwards: " in err, err
    code, _, err = run_cli("kb", "build", "--model", out, "--out", tmp_path / "kb.yaml")
    assert code == 2 and err.count("\n") == 1, err
    assert " both move " in err and "the model is implausible" in err, err
    assert not (tmp_path / "kb.yaml").exists()
    ref = load_default_model()
    r = ref.file.operating_range
    speed = np.array(r.envelope_speed)
    rack = 0.5 * (np.array(r.envelope_rack_min) + np.array(r.envelope_rack_max))
    assert implausible(ref.file, speed, rack) == []


def test_the_knowledge_build_refuses_opposite_variants_that_move_a_channel_clearly_one_way(
        model):
    """On the shipped model's signature table every pair of opposite variants moves each
    channel opposite ways; a pair made to move the power the same way, clearly, is refused; one
    moved the same way at second order only (a hair above the significance) is not."""
    from dataclasses import replace as rep

    from fdi_expert.channels import ESTIMATED
    from fdi_expert.faults import CATALOGUE
    from fdi_expert.knowledge.build import CLEARLY, _same_both_ways
    from fdi_expert.signatures import SIGNIFICANCE, signature_table
    channels = ESTIMATED + ("fuel_filter_dp",)
    rows = signature_table(model)
    assert _same_both_ways(rows, channels, CATALOGUE) == ""
    i = next(k for k, r in enumerate(rows) if r.spec.fault == "F1" and r.spec.cylinder == 2
             and r.spec.direction == "decrease")
    up = next(r for r in rows if r.spec.fault == "F1" and r.spec.cylinder == 2
              and r.spec.direction == "increase")

    def like_up(scale: float) -> list:
        s = up.sensitivity["engine_power"] * scale
        bad = rep(rows[i], symptoms={**rows[i].symptoms, "engine_power": "+"},
                  sensitivity={**rows[i].sensitivity, "engine_power": s})
        return [bad if k == i else r for k, r in enumerate(rows)]

    assert up.sensitivity["engine_power"] > CLEARLY * SIGNIFICANCE
    assert _same_both_ways(like_up(1.0), channels, CATALOGUE) == (
        "fault variants F1.cyl2.increase and F1.cyl2.decrease both move engine_power the same "
        "way")
    hair = 2 * SIGNIFICANCE / up.sensitivity["engine_power"]
    assert _same_both_ways(like_up(hair), channels, CATALOGUE) == ""


def test_a_lag_over_missing_rows_decays_by_each_steps_own_length():
    """The lag against a plain per-row recursion: a step of k periods (rows missing) decays by
    (1 - a)^k with the new row's value as input, k its length rounded to whole periods; steps
    within half a period of one (a jittered clock) one period; a gap of more than five periods
    restarts from the row's value."""
    from fdi_expert.model.fit import _Lag
    rng = np.random.default_rng(8)
    t = np.arange(0.0, 4000.0)
    t = t[rng.random(t.size) > 0.15] + rng.uniform(-0.2, 0.2, 1)[0]
    t = t + rng.uniform(-0.03, 0.03, t.size)
    t[2000:] += 50.0                                  # a gap: a new stretch
    X = rng.normal(size=(t.size, 2)).cumsum(axis=0)
    tau = 7.0
    dt = np.diff(t)
    p = float(np.median(dt))
    a = 1.0 - np.exp(-p / tau)
    want = np.empty_like(X)
    for i in range(t.size):
        if i == 0 or dt[i - 1] > 5 * p:
            want[i] = X[i]
            continue
        step = dt[i - 1] / p
        k = 1 if abs(step - 1) <= 0.5 else max(1, round(step))
        want[i] = (1 - a) ** k * want[i - 1] + (1 - (1 - a) ** k) * X[i]
    got = _Lag(t, t.size, 10.0)(X, tau)
    assert np.max(np.abs(got - want)) < 1e-9


def test_invalid_readings_are_left_out_with_a_warning_and_a_channel_invalid_throughout_refused(
        model):
    """The monitor's validation of a row before fitting: a J1939 "not available" value read as
    a number (1774.97 °C), a power spike, a dead thermocouple for 31 s are left out, each
    channel counted in a warning (they would otherwise be fitted: 49 K of RMS on that probe);
    the power logged in W is refused, naming the range."""
    d = {k: np.asarray(v, dtype=float).copy() for k, v in _bench(model).items()
         if k in MEASURED or k == "time"}
    d["exhaust_temp_cyl1"][10] = 1774.97
    d["engine_power"][20] = 1e6
    d["exhaust_temp_cyl2"][100:131] = 20.0
    res = identify(d, prior=model.file, source="x.csv", sha256="")
    assert "exhaust_temp_cyl1: 1 reading(s) outside the plausible range, their rows left out " \
        "(a sensor problem, not the engine)" in res.warnings, res.warnings
    assert any(w.startswith("engine_power: 1 reading(s) outside") for w in res.warnings)
    assert any(w.startswith("exhaust_temp_cyl2: 31 reading(s) an ambient reading")
               for w in res.warnings), res.warnings
    cyl1 = next(f for f in res.fits if f.channel == "exhaust_temp_cyl1")
    assert cyl1.rms_fit < 5.0, cyl1
    with pytest.raises(ModelError, match=r"column engine_power: 100 % of its readings outside "
                       r"the plausible range \(median .* kW; plausible -50 to 600 kW\): another "
                       "unit"):
        identify({**d, "engine_power": d["engine_power"] * 1000.0}, prior=model.file,
                 source="x.csv", sha256="")


def test_a_charge_air_in_another_unit_is_refused(model):
    d = {k: np.asarray(v, dtype=float) for k, v in _bench(model).items()
         if k in MEASURED or k == "time"}
    n = d["time"].size
    for ch, value in (("charge_air_temp", 318.15), ("charge_air_pressure", 140.0)):
        ca = {"charge_air_temp": np.full(n, 45.0), "charge_air_pressure": np.full(n, 1.4)}
        ca[ch] = np.full(n, value)
        with pytest.raises(ModelError, match=rf"column {ch}: 100 % of its readings outside the "
                           rf"plausible range \(median {value:g} .*\): another unit"):
            identify({**d, **ca}, prior=model.file, source="x.csv", sha256="")


def test_a_model_backwards_at_a_few_points_is_told_so_in_places(model):
    """An engine of other physics identified from a logbook (seed 3): its power stops rising
    with the rack at a few of its 200 operating points, at the top of the range; the warning
    says where, and that it is in places, not that the model is backwards."""
    from fdi_expert.evaluate.campaign import IdentificationPlan
    from fdi_expert.evaluate.engines import truth_engine
    from fdi_expert.evaluate.runs import identification_data
    truth = truth_engine("unseen-physics", model, seed=3)
    plan = IdentificationPlan(shape="logbook", rows=600)
    data = identification_data(truth, plan, np.random.default_rng(4))
    res = identify(data, prior=model.file, source="logbook.csv", sha256="")
    (w,) = [w for w in res.warnings if "backwards" in w]
    assert w.startswith("the model's response is backwards in places: more rack lowers the "
                        "power at "), w
    assert " rpm, rack " in w and "gets the physics backwards" not in w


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


def test_rows_missing_here_and_there_leave_the_time_constant_and_the_fit_as_they_were(model):
    """An eighth of the rows gone at random (a logger dropping samples, rows with an empty
    reading left out): the lag steps over each missing row with its own length, so the time
    constant and the temperatures' fit on the whole run stay those of the complete data (the lag
    stepping one period per row gave 8.8 s instead of 10 s, and twice the residual)."""
    from fdi_expert.model.fit import lag_of
    from fdi_expert.model.healthy import healthy_data
    run = simulate(model, bench_scenario(model, n_points=20, hold_s=60, seed=5, lag=True))
    full = identify(run, prior=model.file, source="a.csv", sha256="")
    keep = np.random.default_rng(6).random(run["time"].size) >= 0.125
    gapped = identify({k: np.asarray(v)[keep] for k, v in run.items()}, prior=model.file,
                      source="a.csv", sha256="")
    tau = model.file.sensors.temperature_tau_s
    assert abs(gapped.model.sensors.temperature_tau_s - tau) <= 0.05 * tau
    # fitted per probe: no range of time constants it could not tell
    assert gapped.model.sensors.thermocouple_tau_range_s is None
    assert not any("time constants do not show" in w for w in gapped.warnings)
    h = healthy_data({k: np.asarray(v, dtype=float) for k, v in run.items()
                      if k in MEASURED or k == "time"},
                     idle_speed=model.file.operating_range.idle_speed, source="a.csv")

    def rms(mf):
        est = EngineModel(mf).predict(h.d).values
        taus = np.array([mf.sensors.thermocouple_tau_s[ch] for ch in TEMPERATURES])
        lag = lag_of(h, taus)
        return np.mean([np.sqrt(np.mean((h.d[ch] - lag(est[ch], taus[j]))[h.usable] ** 2))
                        for j, ch in enumerate(TEMPERATURES)])

    assert rms(gapped.model) <= 1.1 * rms(full.model), (rms(gapped.model), rms(full.model))


def test_without_time_the_prior_time_constant_is_kept(model):
    from fdi_expert.model.simulate import bench_scenario
    run = simulate(model, bench_scenario(model, n_points=40, hold_s=40, seed=3))
    run = {k: v for k, v in run.items() if k != "time"}
    res = identify(run, prior=model.file, source="x.csv", sha256="0" * 64)
    assert res.model.sensors.temperature_tau_s == model.file.sensors.temperature_tau_s
    assert "kept from the prior" in res.model.provenance["temperature_tau"]
    # the prior's time constant is another engine's: these probes may lie anywhere in 5-25 s,
    # recorded in the model file (the monitor reads the temperatures against both ends) and
    # said
    assert res.model.sensors.thermocouple_tau_range_s == (5.0, 25.0)
    assert any("time constants do not show" in w and "5-25 s" in w for w in res.warnings), \
        res.warnings


@pytest.mark.parametrize(("tau", "band"), [(0.0, None), (300.0, (150.0, 600.0))])
def test_the_range_of_time_constants_stays_within_what_a_model_file_holds(model, tmp_path, tau,
                                                                         band):
    """A prior without a lag gives no range; one of 300 s a range cut at 600 s: either way the
    model file identify writes loads again."""
    import dataclasses

    from fdi_expert.model import load_model
    from fdi_expert.model.modelfile import dump_model
    from fdi_expert.model.simulate import bench_scenario
    run = simulate(model, bench_scenario(model, n_points=40, hold_s=40, seed=3))
    run = {k: v for k, v in run.items() if k != "time"}
    prior = dataclasses.replace(model.file, sensors=dataclasses.replace(
        model.file.sensors, temperature_tau_s=tau))
    res = identify(run, prior=prior, source="x.csv", sha256="0" * 64)
    assert res.model.sensors.thermocouple_tau_range_s == band
    p = tmp_path / "m.yaml"
    p.write_text(dump_model(res.model), encoding="utf-8")
    assert load_model(p).sensors.thermocouple_tau_range_s == band


def test_a_model_file_records_the_time_constants_it_could_not_tell(model, tmp_path):
    """The range round-trips through the file; a range the wrong way round is refused with
    its key."""
    import dataclasses

    from fdi_expert.model import load_model
    from fdi_expert.model.modelfile import dump_model

    f = dataclasses.replace(model.file, sensors=dataclasses.replace(
        model.file.sensors, thermocouple_tau_range_s=(5.0, 25.0)))
    p = tmp_path / "m.yaml"
    p.write_text(dump_model(f), encoding="utf-8")
    assert load_model(p).sensors.thermocouple_tau_range_s == (5.0, 25.0)
    text = p.read_text(encoding="utf-8")
    assert "thermocouple_tau_range_s:" in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("thermocouple_tau_range_s:\n  - 5.0\n  - 25.0",
                                "thermocouple_tau_range_s:\n  - 25.0\n  - 5.0"),
                   encoding="utf-8")
    with pytest.raises(ModelError, match=r"sensors\.thermocouple_tau_range_s: expected "
                                         r"\[lowest, highest\]"):
        load_model(bad)
    assert model.file.sensors.thermocouple_tau_range_s is None      # the shipped model's 10 s


def _plain_combustion_cost(prior, w, x, Po, T, weights, theta, bsfc_ref, w_ref, p_a, T_a, fit,
                           lag, taus, terms):
    """The combustion fit's cost computed plainly, every part at every call (the form the
    identification had before its parts that do not depend on theta were computed once)."""
    from fdi_expert.channels import TEMPERATURES
    from fdi_expert.model.equations import air_flow, fuel_flow, temperature_basis
    from fdi_expert.model.fit import _power_columns

    t1, t3, s1, s2 = theta
    q = t1 + x + t3 * x**2
    if np.any(q <= 0):
        return None
    Pf = Po[fit]
    top = fit & (Po >= np.quantile(Pf, 0.9))
    k = bsfc_ref * np.mean(Po[top]) / np.mean(w[top] * q[top])
    eta_ref = prior.a_c[0] + prior.a_c[1] * w_ref + prior.a_c[2] * w_ref**2
    a3 = eta_ref * s2 / w_ref**2
    a2 = eta_ref * (s1 / w_ref - 2 * s2 / w_ref)
    a1 = eta_ref * (1 - s1 + s2)
    c = replace(prior, b_c=(k * t1, k, k * t3), a_c=(a1, a2, a3))
    m_f = fuel_flow(c, w, x)
    m_ei = air_flow(c, w, p_a, T_a)
    if np.any(m_ei <= 0):
        return None
    lam = m_ei / m_f
    cols = _power_columns(lam, w, m_ei * c.LHV / c.eta_m)[fit, :terms]
    cs = np.abs(cols).max(axis=0)
    d, *_ = np.linalg.lstsq(cols / cs, Pf, rcond=None)
    d = np.r_[d / cs, np.zeros(7 - terms)]
    cols = np.pad(cols, ((0, 0), (0, 7 - terms)))
    sse = {"engine_power": float(np.sum((cols @ d - Pf) ** 2))}
    B0 = np.column_stack([temperature_basis(lam, w),
                          np.full(w.shape, c.T_a) if T_a is None else T_a])
    lagged = {tau: lag(B0, tau)[fit] for tau in np.unique(taus)}
    red = []
    for j, ch in enumerate(TEMPERATURES):
        B, Ta = lagged[taus[j]][:, :4], lagged[taus[j]][:, 4]
        coef, *_ = np.linalg.lstsq(B, T[fit, j] - Ta, rcond=None)
        red.append(coef)
        sse[ch] = float(np.sum((B @ coef + Ta - T[fit, j]) ** 2))
    a_T = tuple(tuple(r) for r in paper_from_reduced(np.array(red)))
    return sum(sse[ch] / weights[ch] for ch in sse), replace(c, d_c=tuple(d), a_T=a_T)


@pytest.mark.parametrize("timed", [True, False])
@pytest.mark.parametrize("terms", [7, 3])
@pytest.mark.parametrize("charge_air", [False, True])
def test_combustion_cost_is_the_plain_computation_bit_for_bit(model, terms, charge_air, timed):
    """Nelder-Mead's objective computes once what does not depend on the shape: at shapes
    around the prior's, on rows with a gap (the lag restarts) or without times (no lag), with
    one time constant, one per probe, and none, its cost and every constant it fits have the
    same bits as computed plainly, so the identified model is the one the plain computation
    gives; a shape that is not physical is refused by both."""
    from fdi_expert.channels import TEMPERATURES, to_si
    from fdi_expert.model.fit import _CombustionFit, _Lag

    run = simulate(model, bench_scenario(model, n_points=12, hold_s=40, seed=5, lag=True))
    n = run["time"].size
    t = run["time"] + np.where(np.arange(n) >= n // 2, 300.0, 0.0)      # a gap mid-way
    w = to_si("engine_speed", run["engine_speed"])
    x = to_si("rack_position", run["rack_position"])
    Po = to_si("engine_power", run["engine_power"])
    T = np.stack([to_si(ch, run[ch]) for ch in TEMPERATURES], axis=1)
    rng = np.random.default_rng(8)
    p_a = 2.2e5 + 1e3 * rng.standard_normal(n) if charge_air else None
    T_a = 318.0 + rng.standard_normal(n) if charge_air else None
    fit = rng.random(n) < 0.8
    lag = _Lag(t if timed else None, n, 5.0)
    assert lag.starts.size == (2 if timed else 1)
    c = model.constants
    w_ref = float(np.max(w))
    weights = {"engine_power": 3.1e6, **{ch: 4.0 + j for j, ch in enumerate(TEMPERATURES)}}
    theta0 = np.array([c.b_c[0] / c.b_c[1], c.b_c[2] / c.b_c[1], 0.1, -0.05])
    for taus in (np.full(8, 5.0), np.linspace(3.0, 9.0, 8), np.r_[np.zeros(4), np.full(4, 6.0)]):
        problem = _CombustionFit(c, w, x, Po, T, 2.3e-8, w_ref, p_a, T_a, fit, lag, taus, terms)
        for _ in range(6):
            theta = theta0 * (1.0 + 0.05 * rng.standard_normal(4))
            want = _plain_combustion_cost(c, w, x, Po, T, weights, theta, 2.3e-8, w_ref, p_a,
                                          T_a, fit, lag, taus, terms)
            got = problem(theta, weights)
            assert want is not None and got is not None
            assert got[0] == want[0] == problem.cost(theta, weights)
            assert got[1] == want[1]                     # every constant, to the last bit
        bad = np.array([-2.0 * float(np.max(x)), 0.0, 0.1, -0.05])    # fuel map <= 0 somewhere
        assert _plain_combustion_cost(c, w, x, Po, T, weights, bad, 2.3e-8, w_ref, p_a, T_a,
                                      fit, lag, taus, terms) is None
        assert problem(bad, weights) is None and problem.cost(bad, weights) == 1e30


def test_a_charge_air_column_without_a_number_is_not_logged(model):
    """An empty charge-air column beside no other: said as not logged (it said 'only one of
    charge_air_pressure and charge_air_temp is logged'); one logged alone is named."""
    from fdi_expert.model.healthy import healthy_data
    d = {k: np.asarray(v, dtype=float) for k, v in _bench(model).items()
         if k in MEASURED or k == "time"}
    idle = model.file.operating_range.idle_speed
    h = healthy_data({**d, "charge_air_temp": np.full(d["time"].size, np.nan)},
                     idle_speed=idle, source="x.csv")
    assert "charge_air_pressure and charge_air_temp are not logged (charge_air_temp: a column " \
        "without a number): the model is identified without them" in h.warnings, h.warnings
    h = healthy_data({**d, "charge_air_temp": np.full(d["time"].size, 40.0)}, idle_speed=idle,
                     source="x.csv")
    assert any(w.startswith("only charge_air_temp of charge_air_pressure and charge_air_temp is "
                            "logged") for w in h.warnings), h.warnings


def test_the_wander_of_historian_means_is_measured_on_holds_at_a_cells_edge(model):
    """1-min means of 20-min holds, two of them at 1000 rpm: the cross-validation's cells are
    100 rpm wide, a hold there alternated between two of them, and the wander, read on
    stretches in one region, found no stretch of 10 min and kept the default (helper-32's
    trial: 10 holds of 40 min). It is read on stretches at one operating point."""
    import pandas as pd

    from fdi_expert.evaluate.engines import truth_engine
    from fdi_expert.evaluate.physics import Conditions
    truth = truth_engine("unseen-physics", model, seed=3)
    points = [(1000.0, 1.0), (1000.0, 0.9), (1300.0, 1.0), (1300.0, 1.1), (1600.0, 1.0),
              (1600.0, 0.9), (1800.0, 1.0)]
    hold = 1200
    speed = np.concatenate([np.full(hold, s) for s, _ in points])
    rack = np.concatenate([np.full(hold, float(truth.propeller_rack([s])[0]) * f)
                           for s, f in points])
    t = np.arange(speed.size, dtype=float)
    d = truth.measure(time=t, speed=speed, rack=rack, faults=[], conditions=Conditions(),
                      rng=np.random.default_rng(5))
    frame = pd.DataFrame({"time": t, "engine_speed": speed, "rack_position": rack,
                          **{ch: d[ch] for ch in MEASURED if ch in d}})
    frame = frame.groupby(frame["time"] // 60).mean()          # a historian's 1-min means
    frame["time"] = (frame.index + 1) * 60.0
    res = identify({c: frame[c].to_numpy() for c in frame.columns}, prior=model.file,
                   source="means.csv", sha256="")
    u = res.model.uncertainty
    assert u is not None and u.shape == "means"
    assert all(u.channels[ch].wander_measured for ch in TEMPERATURES), \
        {ch: u.channels[ch].wander for ch in TEMPERATURES}
    assert not any("no steady stretch" in w for w in res.warnings), res.warnings
