"""Knowledge base and diagnosis on the real pipeline: model -> signatures -> KB -> diagnosis."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fdi_expert.channels import MEASURED
from fdi_expert.diagnosis import load_diagnoser
from fdi_expert.errors import KnowledgeBaseError
from fdi_expert.faults import fault_variation
from fdi_expert.knowledge.base import load_kb
from fdi_expert.reasoning.fuzzy import memberships
from fdi_expert.resources import shipped


@pytest.fixture(scope="module")
def dx():
    return load_diagnoser()


def snapshot(model, variation=None, n=1500.0, x=70.0):
    from fdi_expert.model.equations import HEALTHY
    e = model.estimate(engine_speed=[n], rack_position=[x], variation=variation or HEALTHY)
    return {"engine_speed": n, "rack_position": x,
            **{ch: float(e[ch][0]) for ch in MEASURED[2:]}}


def test_healthy_snapshot_is_normal(dx, model):
    d = dx.diagnose(snapshot(model))
    assert d.status == "normal"
    assert d.p_no_fault > 0.9
    total = d.p_no_fault + sum(r.probability for r in d.ranking)
    assert total == pytest.approx(1.0)


@pytest.mark.parametrize(("fault", "kw", "expect"), [
    ("F3", {}, {"F3"}),
    ("F6", {}, {"F4", "F5", "F6"}),
    ("F1", {"cylinder": 2, "direction": "increase"}, {"F1"}),
    ("F2", {"mode": "viscosity_up"}, {"F2"}),
], ids=["F3", "F6-group", "F1-cyl2", "F2-viscosity"])
def test_simulated_faults_rank_first(dx, model, fault, kw, expect):
    # F1 at 5 % stays "normal" with the uncalibrated priors (issue #4 note): 10 % here
    sev = {"F3": 0.08, "F6": 0.05, "F1": 0.10, "F2": 0.3}[fault]
    d = dx.diagnose(snapshot(model, fault_variation(fault, severity=sev, speed_coupling=0.0, **kw)))
    assert d.status == "fault"
    top = d.ranking[0]
    assert top.fault in expect
    assert set(top.group) >= (expect if len(expect) > 1 else {top.fault})
    if fault == "F1":
        assert top.detail == {"cylinder": 2, "direction": "increase"}


def test_missing_input_is_indeterminate_never_normal(dx, model):
    s = snapshot(model)
    del s["rack_position"]
    d = dx.diagnose(s)
    assert d.status == "indeterminate"
    assert "rack_position" in d.unobserved


def test_implausible_value_is_a_sensor_problem_not_a_fault(dx, model):
    s = snapshot(model)
    s["exhaust_temp_cyl3"] = 1774.97        # J1939 "not available"
    d = dx.diagnose(s)
    assert d.status == "normal"
    assert "exhaust_temp_cyl3" in d.unobserved
    assert any("implausible" in w for w in d.warnings)


def test_memberships_match_skfuzzy_sigmf():
    import skfuzzy
    z = np.linspace(-8, 8, 161)
    mu = memberships(z, threshold_z=2.5, slope=2.5)
    assert np.allclose(mu[:, 2], skfuzzy.sigmf(z, 2.5, 2.5), atol=1e-12)
    assert np.allclose(mu[:, 0], skfuzzy.sigmf(-z, 2.5, 2.5), atol=1e-12)
    assert np.allclose(mu.sum(axis=1), 1.0)
    assert np.all(np.diff(mu[:, 2]) >= 0)


def test_shipped_kb_checks_and_reports_the_f456_group(run_cli):
    code, out, err = run_cli("kb", "check", shipped("knowledge/injection.yaml"))
    assert code == 0, err
    assert "F4, F5, F6 have identical signatures" in err


@pytest.mark.parametrize(("edit", "match"), [
    (lambda t: t.replace("prior: 0.02", "prior: 1.5", 1), r"prior: 1\.5 is outside \[0, 1\]"),
    (lambda t: t.replace("prior: 0.02", "prior: yes", 1), r"prior: expected a number, got bool"),
    (lambda t: t.replace("  exhaust_temp_cyl1:\n", "  exhaust_temp_cyl7:\n", 1),
     r"unknown channel 'exhaust_temp_cyl7'"),
    (lambda t: t.replace("name: injection", "name: injection\nbogus: 1", 1), r"bogus: unknown key"),
    (lambda t: t.replace("name: injection", "name: injection\nname: again", 1), r"duplicate key 'name'"),
    (lambda t: "a: &a [1,2,3,4,5,6,7,8,9]\n" + "".join(
        f"{c}: &{c} [{','.join(['*' + chr(ord(c) - 1)] * 9)}]\n" for c in "bcdefghijklm"),
     r"too many YAML aliases"),
], ids=["prior-range", "yes-for-number", "unknown-channel", "unknown-key", "duplicate-key",
        "alias-bomb"])
def test_bad_kb_errors_name_file_line_and_key(tmp_path, edit, match):
    text = shipped("knowledge/injection.yaml").read_text(encoding="utf-8")
    p = tmp_path / "kb.yaml"
    p.write_text(edit(text), encoding="utf-8")
    with pytest.raises(KnowledgeBaseError, match=match):
        load_kb(p)


def test_cli_diagnose_json_and_fail_on(run_cli, tmp_path):
    code, out, err = run_cli("diagnose", "examples/snapshots.json", "--format", "json",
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
    ('{"measurements": {"engine_speed": Infinity}}', r"Infinity is not a measurement"),
    ('{"measurements": {"engine_speed": 1, "engine_speed": 2}}', r"duplicate key 'engine_speed'"),
    ("[" * 100000 + "]" * 100000, r"nested too deeply|not JSON"),
    ('{"measurements": {"engine_speed": ' + "9" * 5000 + "}}", r"bad JSON number"),
], ids=["empty", "not-json", "scalar", "no-measurements", "string", "infinity", "duplicate",
        "deep", "huge-int"])
def test_bad_snapshots_one_line_exit_2(run_cli, tmp_path, text, match):
    p = tmp_path / "s.json"
    p.write_text(text, encoding="utf-8")
    code, out, err = run_cli("diagnose", p)
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    import re
    assert re.search(match, err), err
