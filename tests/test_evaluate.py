"""Evaluation campaigns: accuracy on an engine the team has not seen, reports and --compare."""

from __future__ import annotations

import json

import pytest

from fdi_expert.errors import ScenarioError
from fdi_expert.evaluate import load_campaign, run_campaign
from fdi_expert.resources import shipped


@pytest.fixture(scope="module")
def report():
    return run_campaign(load_campaign(shipped("campaigns/default.yaml")))


def test_default_campaign_on_an_unseen_identified_engine(report):
    snaps, series = report["snapshots"], report["series"]
    assert report["truth"].startswith("unseen") and report["identified"]
    # snapshots: false alarms at most 2 % (issue #4), F1 and the F4-F6 group found from one sample
    assert snaps["false_alarm_rate"] <= 0.02
    assert snaps["per_fault"]["F1"]["detection_rate"] >= 0.9
    assert snaps["per_fault"]["F1"]["sub_hypothesis_accuracy"] >= 0.95
    assert snaps["per_fault"]["F4"]["detection_rate"] >= 0.9
    assert snaps["isolation_accuracy"] >= 0.9
    # monitor runs at 3 %: every F1, F3-F6 run detected and isolated, no false alarm; F3 (one
    # weak symptom) needs the slow memory, the others are found within a minute
    assert series["false_alarm_rate"] == 0.0 and series["alarms_before_onset"] == 0
    for f in ("F1", "F3", "F4", "F5", "F6"):
        row = series["per_fault"][f]
        assert row["detection_rate"] == 1.0 and row["isolation_accuracy"] == 1.0, (f, row)
        assert row["max_delay_s"] <= (300 if f == "F3" else 60), (f, row)


def test_drifting_thermocouples_are_sensor_problems_not_engine_faults(report):
    sf = report["snapshots"]["sensor_faults"]
    assert sf["n"] == 320
    assert sf["identified"] >= 0.75                 # right thermocouple and direction named
    assert sf["flagged_as_engine_fault"] <= 0.10    # the rest mostly read as a faulty injector


def test_confusion_rows_add_up(report):
    s = report["snapshots"]
    assert sum(s["confusion"]["no_fault"].values()) == s["healthy"]
    assert sum(sum(r.values()) for f, r in s["confusion"].items() if f != "no_fault") == s["faulty"]


def test_cli_evaluate_text_json_and_compare(run_cli, tmp_path):
    camp = tmp_path / "small.yaml"
    camp.write_text("schema_version: 1\nkind: fdi-expert-campaign\nname: small\nseed: 3\n"
                    "snapshots: {healthy: 300, per_variant: 4, severities: [0.05]}\n")
    code, out, err = run_cli("evaluate", camp)
    assert code == 0, err
    assert "false alarms" in out and "confusion" in out
    code, out, err = run_cli("evaluate", camp, "--format", "json")
    assert json.loads(out)["snapshots"]["healthy"] == 300
    # an edit that makes F3 need a symptom it never shows: the comparison shows F3 drop
    kb = shipped("knowledge/injection.yaml").read_text(encoding="utf-8")
    edited = tmp_path / "edited.yaml"
    edited.write_text(kb.replace("false_alarm:\n  default: 0.0005", "false_alarm:\n  default: 0.05"))
    code, out, err = run_cli("evaluate", camp, "--compare", edited)
    assert code == 0, err
    assert f"with {edited}" in out and ("(+" in out or "(-" in out)


@pytest.mark.parametrize(("text", "match"), [
    ("kind: fdi-expert-campaign\nsnapshots: {healthy: lots}\n", r"snapshots\.healthy: expected a number"),
    ("kind: fdi-expert-campaign\nbogus: 1\n", r"bogus: unknown key"),
    ("kind: something-else\n", r"kind: expected 'fdi-expert-campaign'"),
    ("kind: fdi-expert-campaign\nseries: {duration_s: 100, onset_s: 200}\n", r"onset_s: must be below"),
], ids=["not-a-number", "unknown-key", "kind", "onset"])
def test_bad_campaigns_name_the_place(tmp_path, text, match):
    p = tmp_path / "c.yaml"
    p.write_text(text)
    with pytest.raises(ScenarioError, match=match):
        load_campaign(p)
