"""The command line as users drive it: every command's help, every status in every output
format, every exit code, strict JSON, and hostile arguments. Each call is a fresh process of
``python -m fdi_expert.cli``, the installed entry point's module."""

from __future__ import annotations

import json
import re

import pytest

from fdi_expert import __version__
from fdi_expert.channels import ESTIMATED
from fdi_expert.model.faults import fault_variation

COMMANDS = ["identify", "simulate", "signatures", "diagnose", "monitor", "evaluate", "kb",
            "kb check", "kb build", "kb compile", "kb schema", "kb isolability", "j1939",
            "j1939 decode", "troubleshoot", "report", "fleet", "fleet monitor", "fleet backtest"]


def strict_json(text):
    """json.loads that refuses NaN and Infinity (what JavaScript and most parsers refuse)."""
    def bad(c):
        raise AssertionError(f"non-standard JSON constant {c}")
    return json.loads(text, parse_constant=bad)


def _snap(model, variation=None, drop=None, power_factor=1.0):
    from fdi_expert.model.equations import HEALTHY
    e = model.estimate(engine_speed=[1650.0], rack_position=[85.0],
                       variation=variation or HEALTHY)
    meas = {"engine_speed": 1650.0, "rack_position": 85.0,
            **{ch: float(e[ch][0]) for ch in ESTIMATED}}
    meas["engine_power"] *= power_factor
    if drop:
        meas[drop] = None
    return {"time": 10.0, "engine_id": "ME-1", "measurements": meas}


@pytest.fixture(scope="module")
def snaps(model, tmp_path_factory):
    d = tmp_path_factory.mktemp("snaps")
    cases = {
        "normal": _snap(model),
        "fault": _snap(model, fault_variation("F3", severity=0.1, speed_coupling=0.0)),
        "anomaly": _snap(model, power_factor=0.85),          # power low, nothing else moves
        "indeterminate": _snap(model, drop="rack_position"),
    }
    paths = {}
    for status, s in cases.items():
        paths[status] = d / f"{status}.json"
        paths[status].write_text(json.dumps(s), encoding="utf-8")
    return paths


@pytest.mark.parametrize("command", COMMANDS)
def test_every_help_page_prints(run_cli, command):
    code, out, err = run_cli(*command.split(), "--help")
    assert code == 0, err
    assert out.startswith("usage: fdi-expert") and err == ""


def test_version_and_no_command(run_cli):
    code, out, _ = run_cli("--version")
    assert code == 0 and out.strip() == f"fdi-expert {__version__}"
    code, out, err = run_cli()
    assert code == 2 and "Traceback" not in err and out == ""
    assert "required: COMMAND (see 'fdi-expert --help')" in err


@pytest.mark.parametrize("status", ["normal", "fault", "anomaly", "indeterminate"])
@pytest.mark.parametrize("fmt", ["text", "json"])
def test_troubleshoot_on_each_status_ends_cleanly(run_cli, snaps, status, fmt):
    """No answers (standard input at its end): every status ends with exit 0, and the JSON
    transcript is strict whatever the status."""
    code, out, err = run_cli("troubleshoot", snaps[status], "--format", fmt, input="")
    assert code == 0, err
    assert "Traceback" not in err
    if fmt == "json":
        t = strict_json(out)
        assert t["diagnosis"]["status"] == status and t["steps"] == []
        if status == "indeterminate":
            assert t["conclusion"] is None and t["probabilities"] == {}
    else:
        assert f"STATUS: {status.upper()}" in out


@pytest.mark.parametrize("status", ["normal", "fault", "anomaly", "indeterminate"])
def test_each_status_in_text_and_json(run_cli, snaps, status):
    code, out, err = run_cli("diagnose", snaps[status], "--format", "json")
    assert code == 0, err
    d = strict_json(out)
    assert d["status"] == status and d["schema_version"] == 1 and d["engine_id"] == "ME-1"
    if status == "indeterminate":
        # the same shape for integrators: every fault listed, no probability given
        assert d["p_no_fault"] is None and len(d["ranking"]) == 6
        assert all(r["probability"] is None for r in d["ranking"])
        assert "rack_position" in d["unobserved"]
    else:
        assert 0.0 <= d["p_no_fault"] <= 1.0 and len(d["ranking"]) == 6
    if status == "fault":
        assert d["ranking"][0]["fault"] == "F3"
    if status == "anomaly":
        assert d["unexplained"] and d["unexplained"][0]["channel"] == "engine_power"
        assert d["unexplained"][0]["direction"] == "decrease"
    code, out, err = run_cli("diagnose", snaps[status])
    assert code == 0, err
    assert f"STATUS: {status.upper()}" in out and "Traceback" not in err


@pytest.mark.parametrize("status", ["normal", "fault", "anomaly", "indeterminate"])
def test_fail_on_gives_exit_1_for_the_statuses_named_only(run_cli, snaps, status):
    others = [s for s in ("fault", "anomaly", "indeterminate") if s != status]
    if status != "normal":
        code, _, err = run_cli("diagnose", snaps[status], "--fail-on", status)
        assert code == 1, err
    code, _, err = run_cli("diagnose", snaps[status], "--fail-on", ",".join(others))
    assert code == 0, err


def test_fail_on_refuses_an_unknown_status(run_cli, snaps):
    code, out, err = run_cli("diagnose", snaps["normal"], "--fail-on", "broken")
    assert code == 2 and out == "" and "Traceback" not in err
    assert "--fail-on: expected one or more of fault, anomaly, indeterminate, sensor, " \
        "condition (comma-separated), got 'broken'" in err, err


@pytest.fixture(scope="module")
def hypothesis_snaps(model, tmp_path_factory):
    """Snapshots whose status is normal but that show a sensor problem or a condition."""
    from fdi_expert.channels import TEMPERATURES
    from fdi_expert.units import CONDITION_BOUND_K
    d = tmp_path_factory.mktemp("hypotheses")
    invalid = _snap(model)
    invalid["measurements"]["exhaust_temp_cyl3"] = 950.0          # outside the plausible range
    warm = _snap(model)
    warm["measurements"] = {ch: v + 0.6 * CONDITION_BOUND_K if ch in TEMPERATURES else v
                            for ch, v in warm["measurements"].items()}
    paths = {"drift": "shipped:examples/thermocouple-drift.json"}
    for name, s in (("invalid", invalid), ("warm", warm)):
        paths[name] = d / f"{name}.json"
        paths[name].write_text(json.dumps(s), encoding="utf-8")
    return paths


@pytest.mark.parametrize(("name", "fail_on", "code"), [
    ("drift", "sensor", 1), ("drift", "condition", 0),
    ("invalid", "sensor", 1), ("invalid", "condition", 0),
    ("warm", "condition", 1), ("warm", "sensor", 0), ("warm", "fault,anomaly", 0),
], ids=["drift-sensor", "drift-condition", "invalid-sensor", "invalid-condition",
        "warm-condition", "warm-sensor", "warm-fault-anomaly"])
def test_fail_on_sensor_and_condition_decide_on_the_probabilities_and_invalid_channels(
        run_cli, hypothesis_snaps, name, fail_on, code):
    got, out, err = run_cli("diagnose", hypothesis_snaps[name], "--format", "json",
                            "--fail-on", fail_on)
    assert got == code, err
    d = strict_json(out)
    assert d["status"] == "normal"
    if name == "invalid":
        assert d["invalid"] == {"exhaust_temp_cyl3": "range"}
    if name == "warm":
        assert d["conditions"][0]["fault"] == "C1" and d["conditions"][0]["probability"] >= 0.5


def test_an_array_gives_a_summary_and_verbose_gives_every_report(run_cli, snaps, tmp_path):
    many = [json.loads(snaps[s].read_text()) for s in ("normal", "fault", "anomaly", "indeterminate")]
    p = tmp_path / "many.json"
    p.write_text(json.dumps(many))
    code, out, err = run_cli("diagnose", p)
    assert code == 0, err
    assert re.search(r"4 snapshot\(s\): 1 fault, 1 anomaly, 1 normal, 1 indeterminate", out), out
    code, verbose, _ = run_cli("diagnose", p, "--verbose")
    assert verbose.count("STATUS:") == 4
    code, out, _ = run_cli("diagnose", p, "--format", "json")
    assert [d["status"] for d in strict_json(out)] == ["normal", "fault", "anomaly",
                                                       "indeterminate"]


@pytest.mark.parametrize(("args", "match"), [
    (["diagnose", "nope.json"], r"nope\.json: no such file"),
    (["diagnose", "."], r"\.: is a directory"),
    (["diagnose", "shipped:examples/none.json"], r"shipped:examples/none\.json: no such shipped file; shipped files: models/"),
    (["monitor", "nope.csv"], r"nope\.csv: no such file"),
    (["diagnose", "shipped:examples/snapshot.json", "--model", "nope.yaml"], r"nope\.yaml: no such file"),
    (["diagnose", "shipped:examples/snapshot.json", "--kb", "nope.yaml"], r"nope\.yaml: no such file"),
    (["diagnose", "shipped:examples/snapshot.json", "--threshold", "2"], r"--threshold: expected a number in \(0, 1\)"),
    (["kb", "check", "nope.yaml"], r"nope\.yaml: no such file"),
    (["evaluate", "nope.yaml"], r"nope\.yaml: no such file"),
    (["simulate", "nope.yaml", "--out", "x.csv"], r"nope\.yaml: no such file"),
    (["identify", "nope.csv", "--out", "m.yaml"], r"nope\.csv: no such file"),
    (["j1939", "decode", "nope.log", "--out", "x.csv"], r"nope\.log"),
], ids=lambda v: "-".join(v) if isinstance(v, list) else None)
def test_bad_arguments_are_one_line_exit_2(run_cli, tmp_path, args, match):
    code, out, err = run_cli(*args, cwd=tmp_path)
    assert code == 2, (out, err)
    assert out == "" and err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("fdi-expert") and re.search(match, err), err
    assert not (tmp_path / "x.csv").exists() and not (tmp_path / "m.yaml").exists()


def test_an_output_that_cannot_be_written_is_refused_before_the_work(run_cli, tmp_path):
    (tmp_path / "adir").mkdir()
    code, _, err = run_cli("simulate", "shipped:scenarios/paper-bench.yaml", "--out",
                           tmp_path / "adir")
    assert code == 2 and "is a directory" in err and "Traceback" not in err
    code, _, err = run_cli("simulate", "shipped:scenarios/paper-bench.yaml", "--out",
                           tmp_path / "x.txt")
    assert code == 2 and "unsupported file type '.txt'; expected one of .csv" in err
    code, _, err = run_cli("monitor", "shipped:examples/snapshot.json", "--out",
                           tmp_path / "r.csv", "--plot", tmp_path / "r.csv")
    assert code == 2 and f"{tmp_path / 'r.csv'}: --plot is the file --out writes too; give " \
        "each output its own path" in err, err               # it said "an input file"
    for args in (["identify", "shipped:examples/snapshot.json", "--out", tmp_path / "m.json"],
                 ["kb", "compile", "--bif", tmp_path / "net.txt"],
                 ["monitor", "shipped:examples/snapshot.json", "--state", tmp_path / "s.yaml"]):
        code, _, err = run_cli(*args)
        assert code == 2 and "unsupported file type" in err, (args, err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adir"]
    # a directory that does not exist yet is created (documented), with the file in it
    code, _, err = run_cli("simulate", "shipped:scenarios/paper-bench.yaml", "--out",
                           tmp_path / "new" / "x.csv")
    assert code == 0 and (tmp_path / "new" / "x.csv").exists(), err


def test_shipped_files_are_reached_from_any_directory(run_cli, tmp_path):
    code, out, err = run_cli("diagnose", "shipped:examples/snapshot.json", cwd=tmp_path)
    assert code == 0 and "STATUS: NORMAL" in out, err
    code, out, err = run_cli("kb", "check", "shipped:knowledge/injection.yaml", cwd=tmp_path)
    assert code == 0 and "ok, knowledge base" in out, err
    code, out, err = run_cli("kb", "check", "shipped:knowledge/expert.yaml", cwd=tmp_path)
    assert code == 0 and "expert layer" in out, err


def test_signatures_and_kb_schema_are_strict_json(run_cli):
    for args in (["signatures", "--format", "json"], ["kb", "schema"], ["kb", "schema", "--expert"],
                 ["kb", "isolability", "--format", "json"]):
        code, out, err = run_cli(*args)
        assert code == 0, (args, err)
        strict_json(out)


def test_monitor_text_json_and_csv_outputs_and_fail_on(run_cli, tmp_path):
    out_csv = tmp_path / "r.csv"
    code, out, err = run_cli("simulate", "shipped:scenarios/paper-bench.yaml", "--out",
                             tmp_path / "bench.csv")
    assert code == 0, err
    code, out, err = run_cli("monitor", tmp_path / "bench.csv", "--out", out_csv,
                             "--format", "json", "--fail-on", "fault")
    assert code == 1, err                       # the bench has faults: --fail-on fault trips
    d = strict_json(out)
    assert d["rows"] > 3000 and d["episodes"] and d["episodes"][0]["fault"] == "F3"
    header = out_csv.read_text().splitlines()[0].split(",")
    assert header[:4] == ["time", "status", "p_no_fault", "p_F1"]
    code, out, err = run_cli("monitor", tmp_path / "bench.csv", "--out", out_csv)
    assert code == 0, err
    assert "episode" in out and "F3" in out
    # without --out the result rows go to standard output, header first
    code, out, err = run_cli("monitor", tmp_path / "bench.csv")
    assert code == 0 and out.splitlines()[0].startswith("time,status,p_no_fault")
    assert len(out.splitlines()) == d["rows"] + 1


def test_monitor_fail_on_decides_on_episodes_counts_and_rows(run_cli, tmp_path):
    """The shipped bench has two fault episodes, no sensor problem and no change of conditions;
    its warm-up rows are not indeterminate for --fail-on; with every temperature 25 K up from
    the middle of its healthy stretch, the intake air differs (C1) there."""
    bench = tmp_path / "bench.csv"
    code, _, err = run_cli("simulate", "shipped:scenarios/paper-bench.yaml", "--out", bench)
    assert code == 0, err
    expect = {"sensor": 0, "indeterminate": 0, "anomaly": 0, "condition": 0, "fault": 1}
    for what, want in expect.items():
        code, _, err = run_cli("monitor", bench, "--out", tmp_path / "r.csv", "--fail-on", what)
        assert code == want, (what, err)
        assert "warming up" in err                      # the warm-up is there all the same
    # rows without a rack reading are indeterminate; a thermocouple at 950 °C is invalid
    lines = bench.read_text().splitlines()[:301]
    head = lines[0].split(",")
    rack, cyl3 = head.index("rack_position"), head.index("exhaust_temp_cyl3")
    rows = [ln.split(",") for ln in lines[1:]]
    for r in rows[200:210]:
        r[rack] = ""
    for r in rows[100:105]:
        r[cyl3] = "950"
    short = tmp_path / "short.csv"
    short.write_text("\n".join([lines[0], *(",".join(r) for r in rows)]) + "\n")
    for what, want in {"indeterminate": 1, "sensor": 1, "condition": 0}.items():
        code, _, err = run_cli("monitor", short, "--out", tmp_path / "r.csv", "--fail-on", what)
        assert code == want, (what, err)
    temps = [j for j, c in enumerate(head) if c.startswith(("exhaust", "turbine"))]
    rows = [ln.split(",") for ln in bench.read_text().splitlines()[1:901]]
    for r in rows[450:]:
        for j in temps:
            r[j] = f"{float(r[j]) + 25.0:.3f}"
    warm = tmp_path / "warm.csv"
    warm.write_text("\n".join([lines[0], *(",".join(r) for r in rows)]) + "\n")
    for what, want in {"condition": 1, "fault": 0, "sensor": 0}.items():
        code, _, err = run_cli("monitor", warm, "--out", tmp_path / "r.csv", "--fail-on", what)
        assert code == want, (what, err)


@pytest.mark.parametrize("args", [
    ["diagnose"], ["monitor"], ["diagnose", "--format", "xml", "x.json"],
    ["monitor", "-", "--can", "vcan0"], ["evaluate", "--compare"], ["--bogus"],
    ["diagnose", "shipped:examples/snapshot.json", "--threshold", "nan"],
    ["monitor", "x.csv", "--state-every", "-3"],
])
def test_misuse_never_shows_a_traceback(run_cli, tmp_path, args):
    code, out, err = run_cli(*args, cwd=tmp_path)
    assert code == 2 and "Traceback" not in err and "Traceback" not in out, err
