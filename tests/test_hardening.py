"""Each defect found trying the tool as its users would (issue #11), with the test that would
have caught it. Items are numbered as in the issue; the monitor's (5, 8, 9, 10 for Monitor.run)
are in test_monitor.py, strict JSON of every output kind in test_cli.py."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from fdi_expert.channels import ESTIMATED
from fdi_expert.diagnosis import load_diagnoser
from fdi_expert.errors import InputError, ModelError, ScenarioError
from fdi_expert.resources import shipped


@pytest.fixture(scope="module")
def dx():
    return load_diagnoser()


def _meas(model, variation=None, n=1500.0, x=70.0):
    from fdi_expert.model.equations import HEALTHY
    e = model.estimate(engine_speed=[n], rack_position=[x], variation=variation or HEALTHY)
    return {"engine_speed": n, "rack_position": x, **{ch: float(e[ch][0]) for ch in ESTIMATED}}


# -- 1: strict JSON on every status ---------------------------------------------------------

@pytest.mark.parametrize("meas", [{"rack_position": 0.0, "engine_speed": 1500.0},
                                  {"rack_position": 70.0}, {"engine_speed": 8191.875,
                                                            "rack_position": 70.0}, {}])
def test_1_indeterminate_results_are_strict_json_in_the_library_and_the_cli(dx, meas, tmp_path,
                                                                            run_cli):
    d = dx.diagnose(meas)
    assert d.status == "indeterminate"
    text = json.dumps(d.to_dict(), allow_nan=False)          # raises on NaN
    assert json.loads(text)["p_no_fault"] is None
    many = tmp_path / "many.json"
    many.write_text(json.dumps([{"measurements": meas}] * 3 + [{"measurements": {}}]))
    code, out, err = run_cli("diagnose", many, "--format", "json")
    assert code == 0, err
    assert [r["status"] for r in json.loads(out)] == ["indeterminate"] * 4


# -- 2: a path is that path ---------------------------------------------------------------------

def test_2_a_missing_file_is_an_error_not_the_shipped_example(run_cli, tmp_path):
    code, out, err = run_cli("diagnose", "snapshot.json", cwd=tmp_path)
    assert code == 2 and out == "" and "snapshot.json: no such file" in err


# -- 3: outputs checked before any work ----------------------------------------------------------

def test_3_monitor_never_overwrites_its_input_and_checks_the_plot_first(run_cli, tmp_path):
    code, _, err = run_cli("simulate", "shipped:scenarios/paper-bench.yaml", "--out",
                           tmp_path / "bench.csv")
    assert code == 0, err
    before = (tmp_path / "bench.csv").read_bytes()
    code, _, err = run_cli("monitor", tmp_path / "bench.csv", "--out", tmp_path / "bench.csv")
    assert code == 2 and "would overwrite an input file" in err
    assert (tmp_path / "bench.csv").read_bytes() == before
    code, _, err = run_cli("monitor", tmp_path / "bench.csv", "--out", tmp_path / "r.csv",
                           "--plot", tmp_path / "o.xyz")
    assert code == 2 and "unsupported file type '.xyz'" in err and "Traceback" not in err
    assert not (tmp_path / "r.csv").exists()


# -- 4: one answer for indeterminate rows ------------------------------------------------------

def test_4_diagnose_frame_gives_nan_where_diagnose_gives_null(dx, model):
    import pandas as pd
    rows = [_meas(model), {"engine_speed": 1500.0}]
    frame = dx.diagnose_frame(pd.DataFrame(rows))
    assert list(frame["status"]) == ["normal", "indeterminate"]
    d = dx.diagnose(rows[1])
    assert math.isnan(frame["p_no_fault"].iloc[1]) and math.isnan(d.p_no_fault)
    assert d.to_dict()["p_no_fault"] is None
    assert frame.filter(regex="^p_").iloc[1].isna().all()


# -- 6: every figure of evaluate --compare with its change ---------------------------------------

def test_6_compare_deltas_follow_the_printed_rounding():
    from fdi_expert.evaluate.format import delta_pct
    assert delta_pct(0.003, 0.004) == " (+0.1)"
    assert delta_pct(0.0031, 0.0034) == ""                    # both print as 0.3 %
    assert delta_pct(0.5, 0.25) == " (-25.0)"


def test_6_every_line_of_a_comparison_carries_its_change(run_cli, tmp_path):
    camp = tmp_path / "c.yaml"
    camp.write_text("schema_version: 1\nkind: fdi-expert-campaign\nname: c\nseed: 3\n"
                    "snapshots: {healthy: 300, per_variant: 4, severities: [0.05], "
                    "per_sensor: 2}\n")
    kb = shipped("knowledge/injection.yaml").read_text(encoding="utf-8")
    edited = tmp_path / "edited.yaml"
    edited.write_text(kb.replace("threshold_z: 1.5", "threshold_z: 1.0"))
    code, out, err = run_cli("evaluate", camp, "--compare", edited)
    assert code == 0, err
    for marker in ("false alarms", "thermocouple drifts", "by severity", "confusion"):
        block = out[out.index(marker):].split("\n", 2)
        assert "(" in block[0] + block[1], (marker, block[:2])


# -- 7: dead transmitters ------------------------------------------------------------------------

@pytest.mark.parametrize("channel", ["pump_inlet_pressure", "engine_power",
                                     "fuel_filter_inlet_pressure"])
def test_7_a_value_impossible_at_the_operating_point_is_a_sensor_problem(dx, model, channel):
    m = _meas(model)
    m[channel] = 0.0
    d = dx.diagnose(m)
    assert d.status != "fault" and not any(r.fault == "F2" and r.probability > 0.5
                                            for r in d.ranking)
    assert any(channel in w and "sensor problem" in w for w in d.warnings), d.warnings
    assert channel in d.unobserved


# -- 10: the library takes what callers have ----------------------------------------------------

def test_10_numpy_scalars_and_a_pandas_series_are_measurements(dx, model):
    import pandas as pd
    m = _meas(model)
    want = dx.diagnose(m).p_no_fault
    as_np = {k: (np.float32(v) if i % 2 else np.float64(v)) for i, (k, v) in enumerate(m.items())}
    as_np["engine_speed"] = np.int64(1500)
    assert dx.diagnose(as_np).p_no_fault == pytest.approx(want, abs=1e-4)
    assert dx.diagnose(pd.Series(m)).p_no_fault == pytest.approx(want, abs=1e-12)


@pytest.mark.parametrize(("frame", "match"), [
    (None, r"frame: expected a pandas DataFrame or a mapping of channel columns, got NoneType"),
    ([1, 2, 3], r"frame: expected a pandas DataFrame or a mapping of channel columns, got list"),
    ({"engine_speed": ["fast", 1500.0]}, r"frame: row 0: column engine_speed: 'fast' is not a "
                                         r"number"),
    ({"engine_speed": [1500.0, 1500.0], "rack_position": [70.0]},
     r"frame: columns of different lengths \(engine_speed 2, rack_position 1\)"),
])
def test_10_diagnose_frame_refuses_what_it_cannot_read_with_an_input_error(dx, frame, match):
    with pytest.raises(InputError, match=match):
        dx.diagnose_frame(frame)


def test_10_a_duplicated_column_is_named(dx):
    import pandas as pd
    df = pd.DataFrame([[1500.0, 1500.0, 70.0]],
                      columns=["engine_speed", "engine_speed", "rack_position"])
    with pytest.raises(InputError, match=r"frame: duplicated column\(s\) engine_speed"):
        dx.diagnose_frame(df)


def test_10_a_dict_of_lists_is_a_frame(dx, model):
    m = _meas(model)
    out = dx.diagnose_frame({k: [v, v] for k, v in m.items()})
    assert list(out["status"]) == ["normal", "normal"]


# -- 11: the diagnoser's threshold and the whole snapshot object -------------------------------

@pytest.mark.parametrize("bad", [float("nan"), 2.0, 0.0, -0.1, "0.5", None])
def test_11_a_threshold_outside_0_1_is_refused(bad):
    with pytest.raises(InputError, match=r"threshold"):
        load_diagnoser(threshold=bad)


def test_11_a_diagnoser_is_immutable_and_takes_the_snapshot_object(dx, model):
    with pytest.raises(AttributeError):
        dx.threshold = 0.9
    assert dx.with_threshold(0.9).threshold == 0.9 and dx.threshold == 0.5
    d = dx.diagnose({"time": "2026-12-13T08:00:00Z", "engine_id": "ME-stbd",
                     "measurements": _meas(model)})
    assert d.status == "normal" and d.engine_id == "ME-stbd"
    assert d.to_dict()["time"] == "2026-12-13T08:00:00Z"
    d = dx.diagnose(_meas(model), time=12.5, engine_id="ME-port")
    assert d.to_dict()["time"] == 12.5 and d.engine_id == "ME-port"


# -- 12: ISO times in snapshot JSON ----------------------------------------------------------

def test_12_snapshot_json_takes_iso_8601_times(run_cli, tmp_path, model):
    p = tmp_path / "s.json"
    p.write_text(json.dumps({"time": "2026-12-13T08:00:00+01:00", "measurements": _meas(model)}))
    code, out, err = run_cli("diagnose", p, "--format", "json")
    assert code == 0, err
    assert json.loads(out)["time"] == "2026-12-13T08:00:00+01:00"
    p.write_text(json.dumps({"time": "yesterday", "measurements": _meas(model)}))
    code, _, err = run_cli("diagnose", p)
    assert code == 2 and "time" in err and "ISO 8601" in err


# -- 13, 14: the knowledge editor's path -------------------------------------------------------

EXPERT = shipped("knowledge/expert.yaml")


def _expert_edit(tmp_path, old, new):
    text = EXPERT.read_text(encoding="utf-8")
    assert old in text, old
    p = tmp_path / "e.yaml"
    p.write_text(text.replace(old, new, 1), encoding="utf-8")
    return p


def test_13_an_expert_error_names_the_file_and_line_the_editor_typed(run_cli, tmp_path):
    p = _expert_edit(tmp_path, "prior: 0.02", "prior: 2.0")
    line = next(i for i, ln in enumerate(p.read_text().splitlines(), 1) if "prior: 2.0" in ln)
    out = tmp_path / "kb.yaml"
    code, _, err = run_cli("kb", "build", "--expert", p, "--out", out)
    assert code == 2 and f"{p}:{line}: faults[F1].prior: 2 is not allowed" in err, err
    assert not out.exists()
    code, _, err = run_cli("kb", "check", p)
    assert code == 2 and f"{p}:{line}:" in err


def test_13_the_expert_layer_has_its_own_check_and_schema(run_cli):
    import jsonschema
    import yaml
    code, out, err = run_cli("kb", "check", EXPERT)
    assert code == 0 and "expert layer" in out, err
    code, out, _ = run_cli("kb", "schema", "--expert")
    # as a YAML-to-JSON tool gives it to a schema checker: dates as text
    doc = json.loads(json.dumps(yaml.safe_load(EXPERT.read_text(encoding="utf-8")), default=str))
    jsonschema.validate(doc, json.loads(out))
    doc["faults"][0]["prior"] = "high"
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(doc, json.loads(out))


@pytest.mark.parametrize(("old", "new", "match"), [
    ("  - id: F2\n", "  - id: F1\n", r"faults\[F1\]\.id: duplicate fault id 'F1' \(first at line \d+\)"),
    ("      date: 2026-12-12\n", "      date: 12/12/2026\n",
     r"faults\[F1\]\.provenance\.date: expected an ISO 8601 date \(YYYY-MM-DD\), got "
     r"'12/12/2026'"),
    ("detail: {channel: exhaust_temp_cyl1, direction: increase}",
     "detail: {channel: exhaust_temp_cyl9, direction: increase}",
     r"variants\[S1\.cyl1\.increase\]\.detail\.channel: unknown channel 'exhaust_temp_cyl9'"),
], ids=["duplicate-fault", "date", "detail-channel"])
def test_14_the_expert_layer_is_checked_as_the_readme_promises(run_cli, tmp_path, old, new,
                                                               match):
    p = _expert_edit(tmp_path, old, new)
    for args in (["kb", "check", p], ["kb", "build", "--expert", p, "--out", tmp_path / "k.yaml"]):
        code, _, err = run_cli(*args)
        assert code == 2 and re.search(match, err), (args, err)


def test_14_a_new_variant_needs_its_provenance(tmp_path, run_cli):
    text = EXPERT.read_text(encoding="utf-8")
    start = text.index("      - id: S1.cyl1.increase")
    block = text[start:text.index("      - id: S1.cyl1.decrease")]
    p = tmp_path / "e.yaml"
    p.write_text(text.replace(block, block[:block.index("        provenance:")], 1))
    code, _, err = run_cli("kb", "check", p)
    assert code == 2 and re.search(r"e\.yaml:\d+: faults\[S1\]\.variants\[S1\.cyl1\.increase\]"
                                   r"\.provenance: missing", err), err


# -- 16: one-bound numbers and schema versions -------------------------------------------------

@pytest.mark.parametrize(("kind", "text", "match"), [
    ("scenario", "schema_version: 1\nkind: fdi-expert-scenario\nname: s\nseed: 1\n"
     "profile: [{hold: 10, engine_speed: 1500, propeller_law: true}]\n"
     "faults: [{fault: F3, severity: 0.05, onset: -5}]\n",
     r"x\.yaml:6: faults\[0\]\.onset: -5 is not allowed; expected a number at least 0"),
    ("scenario", "schema_version: 99\nkind: fdi-expert-scenario\nname: s\n"
     "profile: [{hold: 10, engine_speed: 1500, propeller_law: true}]\n",
     r"schema_version: version 99 is not supported"),
    ("campaign", "schema_version: 1\nkind: fdi-expert-campaign\nseed: -1\n",
     r"x\.yaml:3: seed: -1 is not allowed; expected a whole number within \[0, "),
    ("campaign", "schema_version: 99\nkind: fdi-expert-campaign\n",
     r"schema_version: version 99 is not supported"),
], ids=["onset", "scenario-version", "seed", "campaign-version"])
def test_16_loaders_format_one_bound_and_refuse_unknown_versions(tmp_path, model, kind, text,
                                                                 match):
    p = tmp_path / "x.yaml"
    p.write_text(text)
    if kind == "scenario":
        from fdi_expert.model.simulate import load_scenario
        with pytest.raises(ScenarioError, match=match):
            load_scenario(p, model)
    else:
        from fdi_expert.evaluate import load_campaign
        with pytest.raises(ScenarioError, match=match):
            load_campaign(p)


def test_16_a_negative_cylinder_volume_in_a_model_file_is_one_line(tmp_path):
    from fdi_expert.model import load_engine
    text = shipped("models/reference-engine.yaml").read_text(encoding="utf-8")
    m = re.search(r"(\n  V_cyl:\n    value: )([0-9.e+-]+)", text)
    assert m, "V_cyl not found in the model file"
    p = tmp_path / "m.yaml"
    p.write_text(text.replace(m.group(0), m.group(1) + "-0.001", 1))
    with pytest.raises(ModelError, match=r"m\.yaml:\d+: constants\.V_cyl\.value: -0\.001 is not "
                                         r"allowed; expected a number above 0"):
        load_engine(p)


# -- Also: messages ------------------------------------------------------------------------------

def test_also_the_rack_0_message_gives_the_value_and_the_range(dx, model):
    m = _meas(model)
    m["rack_position"] = 0.0
    d = dx.diagnose(m)
    text = " ".join(d.warnings)
    assert "rack 0 %" in text and "rack 49..80 % at 1500 rpm" in text, text
    assert "is reads" not in text and d.status == "indeterminate"


def test_also_a_sensor_problem_is_printed_once(run_cli, tmp_path, model):
    m = _meas(model)
    m["exhaust_temp_cyl3"] += 60.0                  # a drifting thermocouple
    p = tmp_path / "s.json"
    p.write_text(json.dumps({"measurements": m}))
    code, out, err = run_cli("diagnose", p)
    assert code == 0, err
    assert out.count("exhaust_temp_cyl3") >= 1
    lines = [ln for ln in out.splitlines() if "sensor problem" in ln]
    assert len(lines) == len(set(lines)) and len(lines) <= 2, out


def test_also_csv_errors_name_the_file_line(tmp_path):
    from fdi_expert.io.series import read_series
    p = tmp_path / "s.csv"
    p.write_text("time,engine_speed,rack_position\n0,1500,70\n\n1,fast,70\n")
    with pytest.raises(InputError, match=r"s\.csv:4: column engine_speed: 'fast' is not a number"):
        read_series(p)


def test_also_no_reference_outside_the_repository():
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    for f in [root / "README.md", *sorted((root / "docs").glob("*.md")),
              *sorted((root / "knowledge").glob("*.md"))]:
        text = f.read_text(encoding="utf-8")
        # links to the repository's own docs/interfaces.md are fine, the shared one is not
        own = (text.replace("docs/interfaces.md", "").replace("](interfaces.md", "](")
               .replace("[interfaces.md]", "[]"))
        assert "../shared" not in text and "interfaces.md" not in own \
            and "engine-facts.md" not in text, f


# -- house issue #23: rooms with one job ------------------------------------------------------

def _private_imports(path, package="fdi_expert"):
    """(line, 'from MODULE import NAME') of every import of a private name (``_x``, not a dunder
    such as ``__version__``) from a module of the package, relative or absolute."""
    import ast
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if not isinstance(node, ast.ImportFrom) or node.module == "__future__":
            continue
        module = node.module or ""
        if node.level == 0 and module != package and not module.startswith(package + "."):
            continue
        for alias in node.names:
            name = alias.name
            if name.startswith("_") and not (name.startswith("__") and name.endswith("__")):
                found.append((node.lineno, f"from {'.' * node.level}{module} import {name}"))
    return found


def test_no_module_imports_a_private_name_of_another(tmp_path):
    from pathlib import Path
    package = Path(__file__).resolve().parents[1] / "fdi_expert"
    bad = [f"{p.relative_to(package.parent)}:{line}: {what}"
           for p in sorted(package.rglob("*.py")) for line, what in _private_imports(p)]
    assert bad == [], "\n".join(bad)
    # the check sees what it is for: relative and absolute imports, not dunders or other packages
    probe = tmp_path / "probe.py"
    probe.write_text("from __future__ import annotations\nfrom . import __version__\n"
                     "from .series import _Header, Series\nfrom ..io.series import _numeric\n"
                     "from fdi_expert.cli import _main\nfrom os import _exit\n")
    assert [w for _, w in _private_imports(probe)] == [
        "from .series import _Header", "from ..io.series import _numeric",
        "from fdi_expert.cli import _main"]


def test_the_library_and_the_monitor_load_no_series_adapter():
    """The model, knowledge, diagnosis and monitor layers take what they share with the adapters
    from fdi_expert.core; the monitor's driver opens an adapter only when it runs one."""
    code = ("import sys, fdi_expert, fdi_expert.monitor.driver, fdi_expert.cli\n"
            "print(sorted(m for m in sys.modules if m.startswith('fdi_expert.io.')))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert p.stdout.split() == ["['fdi_expert.io.snapshot']"], p.stdout


# -- done when: mypy is clean -----------------------------------------------------------------

def test_mypy_is_clean_on_the_package():
    pytest.importorskip("mypy")
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    p = subprocess.run([sys.executable, "-m", "mypy", "fdi_expert"], cwd=root,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-4000:]


def test_ruff_is_clean_on_the_project():
    """pyproject.toml's [tool.ruff] rules hold on the package, the tests and the scripts."""
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    p = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "."], cwd=root,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout[-4000:]


def test_an_engine_fault_with_a_conditions_signature_is_warned_of_not_a_traceback(
        tmp_path, run_cli):
    """A knowledge base built on a model whose signatures collapse (found identifying a model
    on data that could not fix it) gave a fuel-contamination variant the signature of colder
    intake air: F2 and C1 were one ambiguity group, and loading it was a ValueError traceback
    in diagnose, monitor and fleet. Now the engine faults' groups leave the condition out, a
    warning names the two, and the diagnosis and the monitor run."""
    import yaml

    from fdi_expert.diagnosis import default_kb_path
    from fdi_expert.monitor import Monitor

    doc = yaml.safe_load(default_kb_path().read_text())
    faults = {f["id"]: f for f in doc["faults"]}
    colder = next(v for v in faults["C1"]["variants"] if v["detail"]["direction"] == "decrease")
    for v in faults["F2"]["variants"]:
        v["symptoms"] = dict(colder["symptoms"])
    doc.pop("provenance", None)
    kb = tmp_path / "collapsed.yaml"
    kb.write_text(yaml.safe_dump(doc, sort_keys=False))
    d = load_diagnoser(kb=str(kb))
    assert "C1" in d.isolability.group_of("F2")
    assert all(g in d.faults for f in d.faults for g in d.groups[f])
    assert any("F2" in w and "C1 (condition)" in w for w in d.warnings), d.warnings
    snap = _meas(d.model)
    assert d.diagnose(snap).status in ("normal", "fault", "anomaly", "indeterminate")
    mon = Monitor(d)
    res = mon.update(np.arange(40.0), {k: np.full(40, v) for k, v in snap.items()})
    assert len(res) == 40
    code, out, err = run_cli("diagnose", str(shipped("examples/snapshot.json")), "--kb", str(kb))
    assert code == 0 and "Traceback" not in err and "cannot be told apart" in err


# -- Also: edited model files (trial 32, A) ------------------------------------------------------

def _edited_model(tmp_path, edit):
    """The shipped reference engine's file with ``edit(doc)`` applied, written to m.yaml."""
    import yaml
    doc = yaml.safe_load(shipped("models/reference-engine.yaml").read_text(encoding="utf-8"))
    edit(doc)
    p = tmp_path / "m.yaml"
    p.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return p


def _set(*keys, value):
    def edit(doc):
        node = doc
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value
    return edit


@pytest.mark.parametrize("keys, value, match", [
    # a scalar where the envelope's list of speeds was expected: a TypeError traceback
    (("operating_range", "envelope", "engine_speed"), 1500.0,
     r"operating_range\.envelope\.engine_speed: expected a list .*numbers, got 1500\.0"),
    # a pipe 1e300 m wide: an OverflowError traceback at the first diagnosis
    (("constants", "feed", "diameter", "value"), 1.0e300,
     r"constants\.feed\.diameter\.value: 1e\+300 is not allowed; expected a number within"),
    (("constants", "V_cyl", "value"), 1.0e300,
     r"constants\.V_cyl\.value: 1e\+300 is not allowed"),
    (("constants", "rho_c", "value"), 1.0e300, r"constants\.rho_c\.value: 1e\+300 is not"),
    # polynomial coefficients have no range of their own: the equations at the operating range
    # are not finite, and the constant that does it is named
    (("constants", "filter", "b", "value", 0), 1.0e300,
     r"constants\.filter: this constant gives a non-finite or absurd fuel_filter_inlet_pressure "
     r"at \d+ rpm, rack \d+ % \(inside the operating range\); expected a physically plausible"),
    (("constants", "d_c", "value", 0), 1.0e300, r"constants\.d_c: this constant gives .*"
                                                  r"engine_power"),
    # statistics of the residual whose square overflows in every diagnosis
    (("noise", "engine_power", "std"), 1.0e300, r"noise\.engine_power\.std: 1e\+300 is not"),
    (("uncertainty", "channels", "pump_inlet_pressure", "slow"), 1.0e300,
     r"uncertainty\.channels\.pump_inlet_pressure\.slow: 1e\+300 is not"),
])
def test_an_edited_model_file_with_a_wrong_shape_or_an_absurd_constant_is_one_line(
        tmp_path, run_cli, keys, value, match):
    """Model files edited by hand gave tracebacks (a scalar for the envelope's speeds) or
    overflow warnings and an OverflowError (a constant 1e300). Now each is refused when the
    file is read, in one line naming the file, its line and the key, exit 2, no warning."""
    p = _edited_model(tmp_path, _set(*keys, value=value))
    code, out, err = run_cli("diagnose", shipped("examples/snapshot.json"), "--model", p)
    assert code == 2 and out == "", err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "Warning" not in err
    assert re.search(r"m\.yaml:\d+: " + match, err), err
    with pytest.raises(ModelError, match=match):
        load_diagnoser(model=str(p))


def test_the_shipped_model_passes_the_plausibility_checks(model):
    """The ranges of the constants and the check of the estimates do not refuse a sound
    model: the reference engine's estimates are finite everywhere in its range."""
    from fdi_expert.model.modelfile import _absurd, _estimates_at
    rng = model.file.operating_range
    n = np.linspace(*rng.engine_speed, 5)
    assert _absurd(_estimates_at(model.constants, n, rng.rack_limits(n)[1])) is None
