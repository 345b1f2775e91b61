"""Knowledge base and diagnosis on the real pipeline: model -> signatures -> KB -> diagnosis."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from fdi_expert.channels import ESTIMATED
from fdi_expert.diagnosis import load_diagnoser
from fdi_expert.model.faults import all_variants, fault_variation
from fdi_expert.reasoning.fuzzy import memberships


@pytest.fixture(scope="module")
def dx():
    return load_diagnoser()


def snapshot(model, variation=None, n=1500.0, x=70.0):
    from fdi_expert.model.equations import HEALTHY
    e = model.estimate(engine_speed=[n], rack_position=[x], variation=variation or HEALTHY)
    return {"engine_speed": n, "rack_position": x,
            **{ch: float(e[ch][0]) for ch in ESTIMATED}}


def test_healthy_snapshot_is_normal(dx, model):
    d = dx.diagnose(snapshot(model))
    assert d.status == "normal"
    assert d.p_no_fault > 0.9
    total = d.p_no_fault + sum(r.probability for r in d.ranking)
    assert total == pytest.approx(1.0)


def _severities(spec):
    if spec.fault == "F2":       # viscosity moves the pressures least: Table I's weakest row
        return (0.3, 0.4) if spec.mode.startswith("viscosity") else (0.1, 0.2)
    return {"F1": (0.05, 0.10), "F3": (0.1, 0.2)}.get(spec.fault, (0.04, 0.10))


_CASES = [(n, spec, sev) for n in (1200.0, 1500.0, 1750.0) for spec in all_variants()
          for sev in _severities(spec)]


@pytest.mark.parametrize(("n", "spec", "sev"), _CASES,
                         ids=[f"{s.fault}-{'-'.join(str(v) for v in s.detail().values()) or 'x'}"
                              f"-{sev:g}-{n:g}rpm" for n, s, sev in _CASES])
def test_every_fault_variant_ranks_first(dx, model, n, spec, sev):
    from fdi_expert.model.simulate import propeller_rack
    x = float(propeller_rack(model, [n])[0])
    var = fault_variation(spec.fault, severity=sev, cylinder=spec.cylinder,
                          direction=spec.direction, mode=spec.mode, speed_coupling=0.0)
    d = dx.diagnose(snapshot(model, var, n=n, x=x))
    assert d.status == "fault"
    top = d.ranking[0]
    expect = {"F4", "F5", "F6"} if spec.fault in ("F4", "F5", "F6") else {spec.fault}
    assert top.fault in expect and set(top.group) == expect
    if spec.fault == "F1":
        assert top.detail == spec.detail()
    assert d.p_no_fault + sum(r.probability for r in d.ranking) == pytest.approx(1.0)


def test_missing_input_is_indeterminate_never_normal(dx, model):
    s = snapshot(model)
    del s["rack_position"]
    d = dx.diagnose(s)
    assert d.status == "indeterminate"
    assert "rack_position" in d.unobserved


def test_implausible_value_is_a_sensor_problem_not_a_fault(dx, model):
    s = snapshot(model)
    s["exhaust_temp_cyl3"] = 1774.97        # what J1939 "not available" decodes to
    d = dx.diagnose(s)
    assert d.status == "normal"
    assert "exhaust_temp_cyl3" in d.unobserved and d.invalid == {"exhaust_temp_cyl3": "range"}
    assert any("exhaust_temp_cyl3: value 1774.97 °C is outside the plausible range (valid "
               "-40..900 °C): sensor problem" in w for w in d.warnings), d.warnings


def test_memberships_match_skfuzzy_sigmf():
    import skfuzzy
    z = np.linspace(-8, 8, 161)
    mu = memberships(z, threshold_z=2.5, slope=2.5)
    assert np.allclose(mu[:, 2], skfuzzy.sigmf(z, 2.5, 2.5), atol=1e-12)
    assert np.allclose(mu[:, 0], skfuzzy.sigmf(-z, 2.5, 2.5), atol=1e-12)
    assert np.allclose(mu.sum(axis=1), 1.0)
    assert np.all(np.diff(mu[:, 2]) >= 0)


def test_cli_diagnose_json_and_fail_on(run_cli, tmp_path):
    code, out, err = run_cli("diagnose", "shipped:examples/snapshots.json", "--format", "json",
                             "--fail-on", "fault", cwd=tmp_path)
    assert code == 1, err
    data = json.loads(out)
    assert [d["status"] for d in data] == ["normal", "fault"]
    assert data[1]["ranking"][0]["fault"] == "F3"
    assert len(data[1]["ranking"]) == 6


@pytest.mark.parametrize(("text", "match"), [
    ("", r"empty file"),
    ("{not json", r"not JSON"),
    ("42", r"expected a JSON object or an array"),
    ('{"time": 1}', r"measurements: missing"),
    ('{"measurements": {"engine_speed": "fast"}}', r"engine_speed: expected a number or null, got str"),
    ('{"measurements": {"engine_speed": true}}', r"engine_speed: expected a number or null, got bool"),
    ('{"measurements": {"engine_speed": [1500]}}', r"engine_speed: expected a number or null, got list"),
    ('{"measurements": {"engine_speed": {"v": 1}}}', r"engine_speed: expected a number or null, got dict"),
    ('{"measurements": 5}', r"measurements: expected an object of channel values, got int"),
    ('{"measurements": {"engine_speed": Infinity}}', r"s\.json:1:35: Infinity is not a "
                                                     r"measurement \(an infinite value"),
    ('{"measurments": {"engine_speed": 1500}}', r"measurements: missing \(unknown key\(s\) "
                                               r"measurments: a typo\?\)"),
    ('{"measurements": {"engine_speed": 1, "engine_speed": 2}}', r"duplicate key 'engine_speed'"),
    ("[" * 100000 + "]" * 100000, r"nested too deeply|not JSON"),
    ('{"measurements": {"engine_speed": ' + "9" * 5000 + "}}", r"bad JSON number"),
    ('{"measurements": {"engine_spe', r"s\.json:1:19: not JSON: Unterminated string starting "
                                     r"here$"),
], ids=["empty", "not-json", "scalar", "no-measurements", "string", "bool", "list", "object",
        "measurements-not-object", "infinity", "typo", "duplicate", "deep", "huge-int",
        "cut-off"])
def test_bad_snapshots_one_line_exit_2(run_cli, tmp_path, text, match):
    p = tmp_path / "s.json"
    p.write_text(text, encoding="utf-8")
    code, out, err = run_cli("diagnose", p)
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    import re
    assert re.search(match, err), err


def test_a_snapshot_with_a_byte_order_mark_is_read_as_csv_files_are(run_cli, tmp_path):
    p = tmp_path / "bom.json"
    p.write_bytes(b"\xef\xbb\xbf" + shipped_bytes("examples/snapshot.json"))
    code, out, err = run_cli("diagnose", p)
    assert code == 0 and "STATUS: NORMAL" in out, err
    code, out, err = run_cli("diagnose", "-", input=(b"\xef\xbb\xbf" + shipped_bytes(
        "examples/snapshot.json")).decode("utf-8"))
    assert code == 0 and "STATUS: NORMAL" in out, err


def shipped_bytes(rel):
    from fdi_expert.resources import shipped
    return shipped(rel).read_bytes()


INFINITE = r"inf is not a measurement \(an infinite value: inf, or a number beyond 1\.8e308\)"


def test_infinity_is_never_a_measurement_wherever_it_enters(dx, model, tmp_path):
    """One rule: diagnose() refused it while diagnose_frame, the monitor and CSV took it as
    not measured; now it is an error naming the place everywhere (NaN stays unobserved)."""
    from fdi_expert.errors import InputError
    from fdi_expert.monitor import Monitor
    s = snapshot(model)
    with pytest.raises(InputError, match=r"<input>:measurements\.engine_power: " + INFINITE):
        dx.diagnose({**s, "engine_power": float("inf")})
    with pytest.raises(InputError, match=r"frame: row 1: column engine_power: -" + INFINITE):
        dx.diagnose_frame({k: [v, v] for k, v in s.items()}
                          | {"engine_power": [s["engine_power"], float("-inf")]})
    with pytest.raises(InputError, match=r"samples: row 0: column engine_power: " + INFINITE):
        Monitor(dx).update(0.0, {**s, "engine_power": float("inf")})
    with pytest.raises(InputError, match=r"samples: row 1: column engine_power: " + INFINITE):
        Monitor(dx).update([0.0, 1.0], {k: [v, v] for k, v in s.items()}
                           | {"engine_power": [1.0, np.inf]})
    assert dx.diagnose({**s, "engine_power": float("nan")}).status == "normal"


def test_diagnose_frame_one_row_per_row_and_blocks_agree(dx, model):
    import pandas as pd

    from fdi_expert.diagnosis import BLOCK_ROWS
    from fdi_expert.evaluate.campaign import SnapshotPlan
    from fdi_expert.evaluate.engines import ModelTruth
    from fdi_expert.evaluate.runs import snapshot_data
    data, _, _, _ = snapshot_data(ModelTruth(model, "reference"),
                                  SnapshotPlan(healthy=BLOCK_ROWS + 500, per_variant=1,
                                               per_sensor=0), np.random.default_rng(4))
    df = pd.DataFrame(data)
    frame = dx.diagnose_frame(df)
    assert len(frame) == len(df) and list(frame.columns[:3]) == ["status", "p_no_fault", "p_F1"]
    one = dx.evaluate({k: v[-30:] for k, v in data.items()})          # a single block
    assert np.allclose(frame["p_no_fault"].to_numpy()[-30:], one.p_no_fault, rtol=0, atol=1e-12)
    empty = dx.diagnose_frame(pd.DataFrame({"bogus": [1.0, 2.0]}))
    assert list(empty["status"]) == ["indeterminate"] * 2


def test_diagnose_frame_says_why_a_row_is_indeterminate(dx, model):
    s = snapshot(model)
    rows = [s, {**s, "rack_position": np.nan}, {**s, "engine_speed": 300.0},
            {**s, "rack_position": 5.0}, {"engine_speed": 1500.0, "rack_position": 70.0}]
    import pandas as pd
    frame = dx.diagnose_frame(pd.DataFrame(rows))
    assert list(frame["status"]) == ["normal"] + ["indeterminate"] * 4
    assert list(frame["note"]) == [
        "", "no valid engine_speed or rack_position", "engine stopped or below idle",
        "outside the model's identified range",
        "nothing to compare: no channel the model estimates was measured (or valid)"]
    assert [dx.diagnose(r).status for r in rows] == list(frame["status"])


def test_explanation_names_the_rule_and_the_common_mode(dx, model):
    from fdi_expert.model.faults import fault_variation
    d = dx.diagnose(snapshot(model, fault_variation("F3", severity=0.1, speed_coupling=0.0)))
    assert d.explanation[0].startswith("fuzzy rule F3: 0.9")
    s = snapshot(model, x=70.0)
    s["rack_position"] = 70.0 * 1.006                   # a rack reading 0.4 % high: noise
    d = dx.diagnose(s)
    assert d.status == "normal"
    assert any("moved together by" in e and "sensor noise" in e for e in d.explanation), d.explanation


def test_text_report_states_the_ambiguity_and_what_would_split_it(run_cli, model, tmp_path):
    from fdi_expert.model.faults import fault_variation
    p = tmp_path / "leak.json"
    p.write_text(json.dumps({"measurements": snapshot(
        model, fault_variation("F6", severity=0.05, speed_coupling=0.0))}))
    code, out, err = run_cli("diagnose", p)
    assert code == 0, err
    assert "STATUS: FAULT" in out
    assert "F4, F5 and F6 cannot be told apart by these sensors" in out
    assert "adding fuel_flow and lift_pump_outlet_pressure would tell them apart" in out
    for f in ("F4:", "F5:", "F6:"):                     # what to check first, for each
        assert f"  {f} " in out


def test_an_array_summary_gives_an_ambiguity_groups_own_probability(run_cli, model, tmp_path):
    """A leak read among snapshots: the summary line names the group F4-F6 with the group's
    probability (the JSON's ``groups``), not the probability of its most probable member."""
    from fdi_expert.model.faults import fault_variation
    p = tmp_path / "two.json"
    leak = snapshot(model, fault_variation("F6", severity=0.05, speed_coupling=0.0))
    p.write_text(json.dumps([{"measurements": snapshot(model)}, {"measurements": leak}]))
    code, out, err = run_cli("diagnose", p)
    assert code == 0, err
    code, js, err = run_cli("diagnose", p, "--format", "json")
    got = json.loads(js)
    got = got if isinstance(got, list) else got["results"]
    group = next(g for g in got[1]["groups"] if set(g["faults"]) == {"F4", "F5", "F6"})
    line = next(ln for ln in out.splitlines() if ln.startswith("  [1]"))
    assert "F4, F5, F6 (cannot be told apart; most probable" in line, line
    assert line.endswith(f"p(group) = {group['probability']:.2f}"), (line, group)
    assert got[1]["ranking"][0]["probability"] < group["probability"] - 0.05


def test_unknown_null_nan_and_huge_values_degrade_as_documented(run_cli, model, tmp_path):
    s = snapshot(model)
    s["exhaust_temp_cyl7"] = 500.0                     # unknown channel: ignored, warned
    s["engine_power"] = None                            # null: unobserved
    s["pump_inlet_pressure"] = 1e308                    # huge: implausible, invalid
    text = json.dumps({"measurements": s}).replace('"fuel_filter_inlet_pressure": ',
                                                  '"fuel_filter_inlet_pressure": NaN, "x": ')
    p = tmp_path / "s.json"
    p.write_text(text)
    code, out, err = run_cli("diagnose", p, "--format", "json")
    assert code == 0, err
    d = json.loads(out)
    assert d["status"] == "normal"
    assert {"engine_power", "fuel_filter_inlet_pressure", "pump_inlet_pressure"} <= set(d["unobserved"])
    assert any("exhaust_temp_cyl7" in w and "ignored" in w for w in d["warnings"])
    assert any(w.startswith("pump_inlet_pressure: value 1e+308") for w in d["warnings"])


def test_a_knowledge_base_built_from_another_model_is_warned_of(run_cli, tmp_path):
    from fdi_expert.resources import shipped
    assert load_diagnoser().warnings == ()              # the shipped pair
    other = tmp_path / "other-engine.yaml"
    other.write_text(shipped("models/reference-engine.yaml").read_text(encoding="utf-8")
                     + "\n# another engine's file\n", encoding="utf-8")
    code, out, err = run_cli("diagnose", "shipped:examples/snapshot.json", "--model", other,
                             "--format", "json")
    assert code == 0, err
    want = (r"injection\.yaml: built from the model reference-engine \(sha256 [0-9a-f]{12}"
            r"\.\.\.\), not from \S*other-engine\.yaml \(sha256 [0-9a-f]{12}\.\.\.\): its "
            r"symptom strengths are another model's")
    assert any(re.search(want, w) for w in json.loads(out)["warnings"]), out
    assert re.search("fdi-expert: warning: .*" + want, err), err



def test_a_missing_channel_is_never_a_silent_normal(dx):
    """The clogged-filter example without its filter inlet pressure: the clog is not seen
    (the pump inlet alone does not tell it), and the diagnosis says which channel it went
    without and which faults show on it, as the monitor does; with every channel, no such
    warning."""
    from fdi_expert.resources import shipped
    snap = json.loads(shipped("examples/clogged-filter.json").read_text())
    full = dx.diagnose(snap["measurements"])
    assert not any("no reading" in w for w in full.warnings), full.warnings
    m = {k: v for k, v in snap["measurements"].items() if k != "fuel_filter_inlet_pressure"}
    d = dx.diagnose(m)
    (w,) = [w for w in d.warnings if "no reading" in w]
    assert w.startswith("fuel_filter_inlet_pressure: no reading: diagnosed without it; ") and \
        "F3" in w and "harder to see" in w, w
    assert "fuel_filter_inlet_pressure" in d.unobserved


@pytest.mark.parametrize(("change", "hint"), [
    (lambda m: dict(m, engine_power=m["engine_power"] * 1000.0),
     "(valid -50..600 kW; in W? this channel is in kW)"),
    (lambda m: dict(m, rack_position=m["rack_position"] / 100.0),
     "(rack_position reads at most 1: a fraction of travel? it is in % of travel, 0-100)"),
    (lambda m: {(f"{k} [°C]" if k.startswith("exhaust") else k): v for k, v in m.items()},
     "'exhaust_temp_cyl1 [°C]' looks like exhaust_temp_cyl1: name it as the channel table "
     "does, in its unit"),
], ids=["power-in-W", "rack-fraction", "unit-in-key"])
def test_common_unit_mistakes_of_one_channel_are_hinted(dx, change, hint):
    """A power in W, a rack as a fraction of travel, a key with its unit: the warning says
    what was likely meant, as identify and the CSV reader do."""
    from fdi_expert.resources import shipped
    snap = json.loads(shipped("examples/snapshot.json").read_text())
    d = dx.diagnose(change(snap["measurements"]))
    assert any(hint in w for w in d.warnings), d.warnings


def test_diagnose_frame_says_which_channels_it_went_without(dx):
    """A table without the filter inlet pressure and with the pump pressure's column named with
    its unit: diagnosed as without them, and attrs['warnings'] says so once for the table, as
    diagnose does for a snapshot (it was a silent normal); pandas' NA is not measured."""
    import pandas as pd

    from fdi_expert.resources import shipped
    m = json.loads(shipped("examples/clogged-filter.json").read_text())["measurements"]
    df = pd.DataFrame([m] * 3).drop(columns=["fuel_filter_inlet_pressure"]).rename(
        columns={"pump_inlet_pressure": "pump_inlet_pressure [bar]"}).assign(time=[0, 1, 2])
    out = dx.diagnose_frame(df)
    w = out.attrs["warnings"]
    assert any(x.startswith("fuel_filter_inlet_pressure: no reading in any row: diagnosed "
                            "without it; F2, F3") for x in w), w
    assert "column 'pump_inlet_pressure [bar]' ignored: not a channel ('pump_inlet_pressure " \
        "[bar]' looks like pump_inlet_pressure: name it as the channel table does, in its " \
        "unit)" in w, w
    assert not any("'time'" in x for x in w), w
    assert dx.diagnose_frame(pd.DataFrame([m])).attrs["warnings"] == []
    na = pd.DataFrame([m]).astype("Float64")
    na.loc[0, "engine_power"] = pd.NA
    assert "engine_power" in dx.diagnose(na.iloc[0]).unobserved
