"""Units mistakes (fdi_expert/units.py): readings in kelvin, °F, shifted further than intake air
can move them, or pressures in kPa, psi or Pa are never a normal engine and never a change of
conditions; the diagnosis names the likely mistake and goes on without those readings."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fdi_expert import Monitor, load_diagnoser
from fdi_expert.channels import ESTIMATED, TEMPERATURES
from fdi_expert.faults import FaultSpec
from fdi_expert.model.faults import faults_variation
from fdi_expert.units import CONDITION_BOUND_K

PRESSURES = ("fuel_filter_inlet_pressure", "pump_inlet_pressure")
MISTAKES = {
    "kelvin": (TEMPERATURES, lambda v: v + 273.15),
    "fahrenheit": (TEMPERATURES, lambda v: 1.8 * v + 32.0),
    "offset": (TEMPERATURES, lambda v: v - 150.0),
    "kPa": (PRESSURES, lambda v: 100.0 * v),
    "psi": (PRESSURES, lambda v: 14.5038 * v),
    "Pa": (PRESSURES, lambda v: 1e5 * v),     # out of the plausible range: was 'sensor problem'
}


@pytest.fixture(scope="module")
def dx():
    return load_diagnoser()


def _healthy(model, n, x, variation=None, rng=None):
    e = model.estimate(engine_speed=[n], rack_position=[x], **(
        {"variation": variation} if variation is not None else {}))
    m = {"engine_speed": n, "rack_position": x, **{ch: float(e[ch][0]) for ch in ESTIMATED}}
    if rng is not None:              # the sensors' own noise (not the model's whole spread)
        for ch in ESTIMATED:
            m[ch] += float(rng.normal(0, 1.0 if ch in TEMPERATURES else
                                      0.5 if ch == "engine_power" else 0.005))
    return m


@pytest.mark.parametrize("mistake", list(MISTAKES))
def test_a_units_mistake_is_never_normal_and_is_named(dx, model, mistake):
    """Over the operating range (700-1800 rpm on the propeller law, noisy readings), every
    snapshot with the mistake is an anomaly (or a fault) that names it, never normal."""
    from fdi_expert.model.simulate import propeller_rack
    chans, f = MISTAKES[mistake]
    rng = np.random.default_rng(5)
    speeds = np.linspace(700.0, 1800.0, 23)
    for n, x in zip(speeds, propeller_rack(model, speeds)):
        m = _healthy(model, float(n), float(x), rng=rng)
        bad = {ch: (f(v) if ch in chans else v) for ch, v in m.items()}
        d = dx.diagnose(bad)
        assert d.status in ("anomaly", "fault"), (n, mistake, d.status, d.warnings)
        named = [u.mistake for u in d.units]
        t_mean = np.mean([m[ch] for ch in TEMPERATURES])
        if mistake in ("kelvin", "fahrenheit") and abs(t_mean - 301.0) < 40.0:
            # near 301 °C, 1.8 T + 32 = T + 273.15: both read alike, either is named
            assert named in (["kelvin"], ["fahrenheit"]), (n, named)
        else:
            assert named == [mistake], (n, mistake, d.units)
        assert set(d.units[0].channels) == set(chans) and set(chans) <= set(d.unobserved)
        assert any(f"likely units mistake ({named[0]})" in w for w in d.warnings)
        assert not any("operating conditions differ" in w for w in d.warnings), d.warnings


@pytest.mark.parametrize(("convert", "channel"), [
    (lambda v: v + 273.15, "exhaust_temp_cyl3"), (lambda v: 1.8 * v + 32.0, "exhaust_temp_cyl5"),
    (lambda v: v + 273.15, "turbine_inlet_temp_gear")])
def test_one_temperature_in_another_unit_is_excluded_and_named(dx, model, convert, channel):
    """One probe logged in kelvin or °F while the others read °C: over the operating range
    that channel is invalid (``channel_unit``: it reads about the others in that unit), named
    in a warning and excluded, never a reading of the engine; a snapshot in °C has no such
    code; the monitor counts it in its warnings."""
    from fdi_expert.model.simulate import propeller_rack
    rng = np.random.default_rng(6)
    speeds = np.linspace(700.0, 1800.0, 12)
    for n, x in zip(speeds, propeller_rack(model, speeds)):
        m = _healthy(model, float(n), float(x), rng=rng)
        assert dx.diagnose(m).invalid == {}
        d = dx.diagnose({**m, channel: convert(m[channel])})
        assert d.invalid.get(channel) == "channel_unit", (n, d.invalid)
        assert channel in d.unobserved
        assert any(w.startswith(f"{channel}: value") and "this channel's unit is wrong" in w
                   for w in d.warnings), d.warnings
    t = np.arange(120.0)
    m = _healthy(model, 1500.0, float(propeller_rack(model, [1500.0])[0]))
    data = {ch: np.full(t.size, v) + (rng.normal(0, 1.0, t.size) if ch != "engine_speed"
                                      and ch != "rack_position" else 0.0)
            for ch, v in m.items()}
    data[channel] = convert(data[channel])
    res = Monitor(dx).run(t, data)
    assert any(w.startswith(f"{channel}: ") and "this channel's unit is wrong" in w
               for w in res.warnings), res.warnings


def test_a_change_of_intake_air_within_its_bound_is_a_condition(dx, model):
    m = _healthy(model, 1500.0, 70.0)
    warm = {ch: (v + 0.6 * CONDITION_BOUND_K if ch in TEMPERATURES else v) for ch, v in m.items()}
    d = dx.diagnose(warm)
    assert d.units == () and d.status == "normal"
    assert d.conditions and d.conditions[0].fault == "C1"


def test_a_large_fuel_flow_fault_is_not_taken_for_an_offset(dx, model):
    """A leak large enough to move every temperature by tens of kelvin moves the power too."""
    v = faults_variation([(FaultSpec("F6"), 0.3)], speed_coupling=0.0)
    d = dx.diagnose(_healthy(model, 1600.0, 76.0, variation=v))
    assert d.units == () and d.status == "fault"


def test_the_json_names_the_mistake(run_cli, model, tmp_path):
    m = _healthy(model, 1500.0, 70.0)
    p = tmp_path / "k.json"
    p.write_text(json.dumps({"measurements": {ch: (v + 273.15 if ch in TEMPERATURES else v)
                                              for ch, v in m.items()}}))
    code, out, err = run_cli("diagnose", p, "--format", "json")
    assert code == 0, err
    d = json.loads(out)
    assert d["status"] == "anomaly" and d["units"][0]["mistake"] == "kelvin"
    assert d["units"][0]["shift"] == pytest.approx(273.15, abs=1.0)


@pytest.mark.parametrize("mistake", ["kelvin", "kPa", "Pa"])
def test_the_monitor_reports_a_units_mistake_as_an_anomaly_episode(dx, model, mistake):
    from fdi_expert.model.simulate import bench_scenario, simulate
    run = simulate(model, bench_scenario(model, n_points=3, hold_s=120.0, seed=2))
    pressures = ("fuel_filter_inlet_pressure", "pump_inlet_pressure")

    def wrong(ch, v):
        if mistake == "kelvin":
            return v + 273.15 if ch in TEMPERATURES else v
        return v * {"kPa": 100.0, "Pa": 1e5}[mistake] if ch in pressures else v
    data = {ch: wrong(ch, run[ch]) for ch in ("engine_speed", "rack_position", *ESTIMATED)}
    res = Monitor(dx).run(run["time"], data)
    # every decided row is an anomaly from the first: a units mistake waits no on_s to show
    decided = res.status[res.status != "indeterminate"]
    assert decided.size > 0 and set(decided.tolist()) == {"anomaly"}, set(decided.tolist())
    assert any(e.kind == "anomaly" and e.units == mistake for e in res.episodes), res.episodes
    assert any(f"likely units mistake ({mistake})" in w for w in res.warnings)
    # each anomalous row of the results says why (during a change of load a row may read as
    # another mistake: the probes lag the model there)
    notes = res.note[res.status == "anomaly"].tolist()
    assert all(n.startswith("likely units mistake (") for n in notes), set(notes)
    # ... and the warnings give one line for the mistake made (a temperature mistake: one
    # line for all the rows, naming the one most rows show)
    (line,) = [w for w in res.warnings if f"likely units mistake ({mistake})" in w]
    if mistake == "kelvin":
        assert line.startswith(f"{len(notes)} row(s) from "), line
        # why some rows read as another mistake: °F near 301 °C (steady rows: 309-312 °C
        # here), an offset while the probes settle after a change of load
        assert "read as fahrenheit" in line and "nearly the same readings" in line, line
        assert len([w for w in res.warnings if "likely units mistake" in w]) == 1
    assert notes.count(f"likely units mistake ({mistake})") > 0.8 * len(notes)


@pytest.mark.parametrize("mistake", ["fahrenheit", "kPa"])
def test_a_units_mistake_is_never_a_sensor_problem_not_even_warming_up(model, mistake,
                                                                       tmp_path, run_cli):
    """A whole log in °F or with the pressures in kPa: the rows warming up after the start read
    out of the plausible range before the mistake can be told (a pressure's is told there too:
    pressures lag nothing); those are the logger's units, not a sensor problem: no "sensor
    problem" line, and --fail-on sensor does not fire."""
    from fdi_expert.io.series import write_csv
    from fdi_expert.model.simulate import load_scenario, simulate
    from fdi_expert.resources import shipped
    run = simulate(model, load_scenario(shipped("scenarios/paper-bench.yaml"), model))
    pressures = ("fuel_filter_inlet_pressure", "pump_inlet_pressure")

    def wrong(ch, v):
        if mistake == "fahrenheit":
            return 1.8 * v + 32.0 if ch in TEMPERATURES else v
        return v * 100.0 if ch in pressures else v
    src = tmp_path / "log.csv"
    write_csv(src, {"time": run["time"], **{ch: wrong(ch, run[ch]) for ch in
                                              ("engine_speed", "rack_position", *ESTIMATED)}})
    code, _out, err = run_cli("monitor", src, "--out", tmp_path / "r.csv", "--fail-on",
                              "sensor", "--no-progress")
    assert code == 0, err
    assert f"likely units mistake ({mistake})" in err
    assert "sensor problem" not in err, err
    if mistake == "kPa":
        assert "row(s) from 0 s with a likely units mistake (kPa)" in err, err
    else:
        assert "before it was told, " in err and "read out of the plausible range" in err, err


@pytest.fixture(scope="module")
def charge_air_engine():
    """A model identified with the charge air logged (its identified range holds the intake
    air's temperature), and the engine it was identified on."""
    from dataclasses import replace

    from fdi_expert.diagnosis import Diagnoser
    from fdi_expert.evaluate import diagnosis_model, knowledge_for, load_campaign
    from fdi_expert.evaluate.engines import truth_engine
    from fdi_expert.model import load_default_model
    from fdi_expert.resources import shipped
    c = load_campaign(shipped("campaigns/real-engines.yaml"))
    c = replace(c, seeds=(3,))
    ref = load_default_model()
    truth = truth_engine(c.truths[0], ref, seed=3)
    model, _ = diagnosis_model(c, truth, ref, charge_air=True, rng=np.random.default_rng(4))
    assert "charge_air_temp" in model.file.operating_range.charge_air
    return Diagnoser(model, knowledge_for(c, model, None)), truth


@pytest.mark.parametrize("mistake", ["kelvin", "fahrenheit"])
def test_a_charge_air_temperature_in_the_same_wrong_unit_is_named_too(charge_air_engine, mistake):
    """A logger that writes the exhaust temperatures in kelvin or °F writes the intake air's so
    too: that reading is outside the identified range, but the diagnosis names the mistake on
    it as well and goes on without the charge air, rather than calling the row indeterminate."""
    from fdi_expert.evaluate.campaign import UnitsPlan
    from fdi_expert.evaluate.runs import units_data
    dx, truth = charge_air_engine
    (_, data), = units_data(truth, UnitsPlan(snapshots=20, mistakes=(mistake,)),
                            np.random.default_rng([3, 3]))
    assert np.all(data["charge_air_temp"] > 80.0)          # outside any intake air's range
    named = 0
    for i in range(20):
        d = dx.diagnose({ch: float(v[i]) for ch, v in data.items()})
        assert d.status != "normal", (i, d.warnings)
        if d.units and "charge_air_temp" in d.units[0].channels:
            assert set(TEMPERATURES) <= set(d.units[0].channels)
            named += 1
    assert named >= 16, named
    # a charge-air reading no unit explains (a broken probe) is not named a units mistake:
    # the range check gives its reason
    row = {ch: float(v[0]) for ch, v in data.items()}
    row["charge_air_temp"] = 200.0
    d = dx.diagnose(row)
    assert d.status != "normal"
    assert not any("charge_air_temp" in u.channels for u in d.units), d.units
    assert "charge_air_temp" in d.invalid and d.invalid["charge_air_temp"] != "units"


def test_only_readings_out_of_range_while_warming_up_are_the_units_mistakes():
    """The exemption from 'sensor problem' covers the rows warming up before a units mistake
    could be told, of the channels the mistake concerns: a probe out of range at another time
    stays a sensor problem, and a pressure out of range under a temperature mistake too."""
    from fdi_expert.monitor.status import explained_by_units, sensor_counts
    c = {"units:fahrenheit": 3769, "invalid:exhaust_temp_cyl2:range": 31 + 200,
         "warming_range:exhaust_temp_cyl2": 31, "invalid:pump_inlet_pressure:range": 5,
         "warming_range:pump_inlet_pressure": 5, "invalid:exhaust_temp_cyl3:dead": 7}
    assert explained_by_units(c) == {"invalid:exhaust_temp_cyl2:range": 31}
    assert sensor_counts(c) == {"invalid:exhaust_temp_cyl2:range": 200,
                                "invalid:pump_inlet_pressure:range": 5,
                                "invalid:exhaust_temp_cyl3:dead": 7}
    assert sensor_counts({"units:kPa": 10, "invalid:pump_inlet_pressure:range": 31,
                          "warming_range:pump_inlet_pressure": 31}) == {}


def test_readings_equal_to_the_model_at_light_load_are_not_fahrenheit(dx, model):
    """At the bottom of the shipped model's envelope (800 rpm, 24.5 % rack) its exhaust is
    about 40 °C, where 1.8 E + 32 lies within the °F tolerance of E: readings that are the
    model's own (they fit °C better than °F) are normal, not a units mistake."""
    lo, _hi = model.file.operating_range.rack_limits(np.array([800.0]))
    est = model.estimate(engine_speed=np.array([800.0]), rack_position=lo)
    snap = {ch: float(v[0]) for ch, v in est.items() if ch in ESTIMATED}
    d = dx.diagnose({"engine_speed": 800.0, "rack_position": float(lo[0]), **snap})
    assert d.status == "normal" and not d.units, (d.status, d.units)


def test_no_estimates_find_no_mistake():
    """Rows without estimates (none steady: the monitor's units stage then skips the check)
    find no mistake and no shift, whatever the readings."""
    from fdi_expert.units import PRESSURES, units_mistakes
    rng = np.random.default_rng(0)
    for n in (1, 5):
        measured = {ch: rng.uniform(300.0, 900.0, n) for ch in TEMPERATURES}
        measured.update({ch: rng.uniform(100.0, 200.0, n) for ch in PRESSURES})
        measured["engine_power"] = rng.uniform(0.0, 300.0, n)
        code, shift, _ = units_mistakes(measured, {ch: np.full(n, np.nan) for ch in measured})
        assert code.dtype == np.int8 and not code.any() and np.isnan(shift).all()


def test_troubleshoot_on_a_snapshot_with_a_units_mistake_ends_units_not_healthy(
        model, tmp_path, run_cli):
    """A snapshot in kelvin: the diagnosis is an anomaly naming the mistake, and troubleshoot
    concluded "no fault (a healthy engine and sensors), p = 0.96, after 0 check(s)" from the
    readings left. Now it ends as on a monitor's row (troubleshoot --results): the logger's
    units, no engine check and no conclusion (JSON ended 'units')."""
    m = _healthy(model, 1500.0, 70.0)
    snap = tmp_path / "kelvin.json"
    snap.write_text(json.dumps({"measurements": {ch: (v + 273.15 if ch in TEMPERATURES else v)
                                                 for ch, v in m.items()}}))
    code, out, err = run_cli("troubleshoot", snap, input="")
    assert code == 0, err
    assert "STATUS: ANOMALY" in out and "likely units mistake (kelvin)" in out
    assert "CONCLUSION" not in out and "healthy engine" not in out, out
    assert "Not troubleshot: the snapshot reads as a likely units mistake (kelvin)" in out
    code, out, err = run_cli("troubleshoot", snap, "--format", "json", input="")
    t = json.loads(out)
    assert code == 0 and t["ended"] == "units" and t["units"] == "kelvin", err
    assert t["conclusion"] is None and t["steps"] == []
    code, _, _ = run_cli("troubleshoot", snap, "--fail-on", "inconclusive", input="")
    assert code == 1


def test_troubleshoot_never_clears_the_sensors_it_excluded(model, tmp_path, run_cli):
    """Both fuel pressures out of their plausible range (sensor problems, excluded): troubleshoot
    concluded "no fault (a healthy engine and sensors)". Now the conclusion is about the engine
    as far as the readings left show it, and names the sensors excluded, not cleared."""
    m = _healthy(model, 1500.0, 70.0)
    m.update({ch: -5.0 for ch in PRESSURES})
    snap = tmp_path / "bad_pressures.json"
    snap.write_text(json.dumps({"measurements": m}))
    code, out, err = run_cli("troubleshoot", snap, input="")
    assert code == 0, err
    assert "healthy engine and sensors" not in out, out
    assert "CONCLUSION: no engine fault in the readings left" in out
    assert ("not seen (excluded from the diagnosis, or without a reading): "
            "fuel_filter_inlet_pressure (outside the "
            "plausible range), pump_inlet_pressure (outside the plausible range); check those "
            "sensors: they are not cleared") in out
    code, out, err = run_cli("troubleshoot", snap, "--format", "json", input="")
    t = json.loads(out)
    assert t["ended"] == "conclusion" and t["conclusion"]["hypothesis"] == "no_fault"
    assert t["conclusion"]["excluded"] == {ch: "range" for ch in PRESSURES}


def test_fuel_pressures_in_pa_are_a_units_mistake_not_a_sensor_problem(model, tmp_path,
                                                                       run_cli):
    """Fuel pressures logged in Pa (x 100,000) read far outside the plausible range: they were
    two sensor problems with no unit named (W for kW, kPa and psi were), STATUS: NORMAL, and a
    monitor's rows normal. Now Pa is named as kPa and psi are, the rows are anomalies, and a
    single reading out of range says which smaller unit brings it in."""
    m = _healthy(model, 1500.0, 70.0)
    snap = tmp_path / "pa.json"
    snap.write_text(json.dumps({"measurements": {ch: (1e5 * v if ch in PRESSURES else v)
                                                 for ch, v in m.items()}}))
    code, out, err = run_cli("diagnose", snap)
    assert code == 0, err
    assert "STATUS: ANOMALY" in out and "likely units mistake (Pa)" in out, out
    assert "look like Pa, not bar" in out and "sensor problem" not in out, out
    one = tmp_path / "one_pa.json"          # one pressure in Pa: out of range, Pa suggested
    one.write_text(json.dumps({"measurements": {**m, PRESSURES[1]: 1e5 * m[PRESSURES[1]]}}))
    code, out, err = run_cli("diagnose", one)
    assert code == 0 and "; in Pa? this channel is in bar" in out, out


def test_a_results_row_without_evidence_on_some_channels_never_clears_them():
    """troubleshoot --results on a row whose fuel pressures have no evidence (the monitor
    excluded them, or they were not logged): the session concluded no fault with nothing
    excluded, 'a healthy engine and sensors' (review helper-34); those channels are not seen."""
    from fdi_expert.diagnosis import load_diagnoser
    from fdi_expert.troubleshoot import Session
    dx = load_diagnoser()
    ev = {ch: 0.0 for ch in dx.kb.channels}
    ev.update({ch: float("nan") for ch in PRESSURES if ch in ev})
    s = Session(dx, None, evidence=ev)
    assert s.conclusion is not None and s.conclusion[0] == "no_fault"
    assert s.excluded == {ch: "no reading" for ch in PRESSURES if ch in ev}
