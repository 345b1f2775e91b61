"""Evaluation campaigns: accuracy on an engine the team has not seen, reports and --compare."""

from __future__ import annotations

import json

import pytest

from fdi_expert.errors import ScenarioError
from fdi_expert.evaluate import load_campaign, run_campaign
from fdi_expert.resources import shipped


@pytest.fixture(scope="module")
def campaign_report():
    r = run_campaign(load_campaign(shipped("campaigns/default.yaml")))
    assert r["campaign"] == "default" and len(r["configurations"]) == 1
    assert r["seeds"] == [3, 11, 19, 27, 35] and not r["calibration"]["overlap"]
    return r["configurations"][0]


SEEDS = (3, 11, 19, 27, 35)


def _seeds(xfail: dict[int, str]):
    """The seeds as parameters, and "mean" (the summary's means), those of ``xfail`` marked
    strictly with the figure measured (issue #19: bounds that some seed breaks)."""
    return [pytest.param(s, marks=[pytest.mark.xfail(strict=True, reason=f"#19: {xfail[s]}")]
                         if s in xfail else [], id=str(s)) for s in (*SEEDS, "mean")]


def _means(node):
    if isinstance(node, dict) and "seeds" in node and "mean" in node:
        return node["mean"]
    if isinstance(node, dict):
        return {k: _means(v) for k, v in node.items()}
    return node


def _record(campaign_report, seed):
    if seed == "mean":
        return {**_means(campaign_report["summary"]), "truth": campaign_report["truth"],
                "identified": campaign_report["identified"]}
    return campaign_report["per_seed"][str(seed)]


def test_every_seed_is_another_unseen_engine(campaign_report):
    engines = campaign_report["engines"]
    assert len(set(engines)) == 5 and all(e.startswith("unseen-") for e in engines)
    s = campaign_report["summary"]["snapshots"]["false_alarm_rate"]
    assert s["seeds"] == [3, 11, 19, 27, 35] and s["min"] <= s["mean"] <= s["max"] <= 0.01


@pytest.mark.parametrize("seed", _seeds({
    11: "default campaign, seed 11: F5 snapshot detection 75.0 % (bound 80 %; mean over the "
        "seeds 82.0 %)",
    35: "default campaign, seed 35: F4 snapshot detection 78.3 % (bound 80 %; mean over the "
        "seeds 86.3 %)"}))
def test_default_campaign_snapshots_on_an_unseen_identified_engine(campaign_report, seed):
    report = _record(campaign_report, seed)
    snaps = report["snapshots"]
    assert report["truth"].startswith("unseen") and report["identified"]
    assert report["identification"]["rows"] == 9600
    # snapshots: false alarms well under 1 %, nothing healthy reported as an anomaly; F1 and
    # the F4-F6 group found from one sample in most cases, F1's cylinder and direction right
    assert snaps["false_alarm_rate"] <= 0.01 and snaps["anomaly_rate_healthy"] <= 0.01
    assert snaps["per_fault"]["F1"]["detection_rate"] >= 0.8
    assert snaps["per_fault"]["F1"]["sub_hypothesis_accuracy"] >= 0.95
    for f in ("F4", "F5", "F6"):
        assert snaps["per_fault"][f]["detection_rate"] >= 0.8, f
    assert snaps["isolation_accuracy"] >= 0.95
    # a single snapshot of a 3 % viscosity change is below the noise: honest, not hidden
    assert snaps["per_fault"]["F2"]["detection_rate"] < 0.5


@pytest.mark.parametrize("seed", _seeds({
    **{s: f"default campaign, seed {s}: monitor runs with F1 detected in 9 of 10 (bound: all; "
          "all before the pressures' and the power's memberships were made sharper, which "
          "found F3 in all of seed 19's runs, 9 of 10 before)" for s in (3, 11)},
    "mean": "default campaign, mean over the seeds: monitor runs with F1 detected in 96 % "
            "(seeds 3 and 11: 9 of 10; bound: all)"}))
def test_default_campaign_monitor_runs_on_an_unseen_identified_engine(campaign_report, seed):
    series = _record(campaign_report, seed)["series"]
    # monitor runs at 3 and 5 %: no false alarm; F1 and F3-F6 always found and isolated, the
    # F4-F6 group within 60 s, a clog within 400 s (F1's delay: the next test)
    assert series["false_alarm_rate"] == 0.0 and series["alarms_before_onset"] == 0
    for f in ("F1", "F3", "F4", "F5", "F6"):
        row = series["per_fault"][f]
        assert row["detection_rate"] == 1.0 and row["isolation_accuracy"] >= 0.9, (f, row)
        if f != "F1":
            assert row["max_delay_s"] <= (400 if f == "F3" else 60), (f, row)


_F1_SLOW = {3: 368, 11: 112, 19: 246, 27: 266, 35: 189}


@pytest.mark.parametrize("seed", _seeds({
    **{s: f"default campaign, seed {s}: an injector fault (3 or 5 %) found after {d} s at worst (bound "
          "60 s; medians 38-69 s): the temperatures' wander the model assumes when its "
          "identification data (holds of 120 s) cannot show it (2.4 K) slows F1, the "
          "one-cylinder symptom" for s, d in _F1_SLOW.items()},
    "mean": "default campaign, mean over the seeds: F1 found after 236 s at worst (bound 60 s)"}))
def test_default_campaign_monitor_finds_an_injector_within_60_s(campaign_report, seed):
    row = _record(campaign_report, seed)["series"]["per_fault"]["F1"]
    assert row["max_delay_s"] <= 60, row


@pytest.mark.parametrize("seed", _seeds({}))
def test_drifting_thermocouples_are_sensor_problems_not_engine_faults(campaign_report, seed):
    sf = _record(campaign_report, seed)["snapshots"]["sensor_faults"]
    assert sf["n"] == 320
    assert sf["identified"] >= 0.85                 # right thermocouple and direction named
    assert sf["flagged_as_engine_fault"] <= 0.08    # the rest mostly read as a faulty injector


@pytest.mark.parametrize("seed", SEEDS)
def test_confusion_rows_add_up(campaign_report, seed):
    s = campaign_report["per_seed"][str(seed)]["snapshots"]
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
    assert code == 0, err
    assert json.loads(out)["configurations"][0]["per_seed"]["3"]["snapshots"]["healthy"] == 300
    # an edit that makes every channel alarm-prone: the comparison shows the figures move
    kb = shipped("knowledge/injection.yaml").read_text(encoding="utf-8")
    edited = tmp_path / "edited.yaml"
    edited.write_text(kb.replace("false_alarm:\n  default: 0.0005", "false_alarm:\n  default: 0.05"))
    code, out, err = run_cli("evaluate", camp, "--compare", edited)
    assert code == 0, err
    assert f"with {edited}" in out and ("(+" in out or "(-" in out)


@pytest.mark.parametrize(("text", "match"), [
    ("kind: fdi-expert-campaign\nsnapshots: {healthy: lots}\n", r"c\.yaml:2: snapshots\.healthy: expected a whole number, got str 'lots'"),
    ("kind: fdi-expert-campaign\nbogus: 1\n", r"bogus: unknown key"),
    ("kind: something-else\n", r"kind: expected 'fdi-expert-campaign'"),
    ("kind: fdi-expert-campaign\nseries: {duration_s: 100, onset_s: 200}\n", r"onset_s: must be below"),
], ids=["not-a-number", "unknown-key", "kind", "onset"])
def test_bad_campaigns_name_the_place(tmp_path, text, match):
    p = tmp_path / "c.yaml"
    p.write_text(text)
    with pytest.raises(ScenarioError, match=match):
        load_campaign(p)


def test_compare_with_an_expert_layer_builds_it_over_each_engines_model(run_cli, tmp_path):
    """On a campaign that builds its knowledge bases from each identified model, --compare
    takes an edited expert layer (a lower symptom threshold here): it is built over each
    engine's model, so the two runs differ by the edit alone, and the change shows."""
    from fdi_expert.resources import shipped
    camp = tmp_path / "c.yaml"
    camp.write_text("schema_version: 1\nkind: fdi-expert-campaign\nseed: 3\ntruth: physics-a\n"
                    "identify: true\nkb_from_model: true\n"
                    "snapshots: {healthy: 300, per_variant: 3, severities: [0.06], "
                    "per_sensor: 0, power_drop: 0}\n")
    text = shipped("knowledge/expert.yaml").read_text(encoding="utf-8")
    edited = text.replace("membership: {threshold_z: 1.5, slope: 2.5}",
                          "membership: {threshold_z: 0.8, slope: 2.5}")
    assert edited != text
    exp = tmp_path / "expert.yaml"
    exp.write_text(edited, encoding="utf-8")
    code, out, err = run_cli("evaluate", camp, "--compare", exp, "--format", "json")
    assert code == 0, err
    r = json.loads(out)
    base, new = (r[k]["configurations"][0]["per_seed"]["3"]["snapshots"]
                 for k in ("base", "compare"))
    assert new["false_alarm_rate"] > base["false_alarm_rate"]
    assert new["detection_rate"] > base["detection_rate"]
    assert "built on" in r["compare"]["configurations"][0]["kb"]["path"]
    # a knowledge base there replaces the per-engine builds: said on stderr
    code, out, err = run_cli("evaluate", camp, "--kb", shipped("knowledge/injection.yaml"))
    assert code == 0 and "replaces the campaign's per-engine builds" in err


@pytest.mark.parametrize("body, match", [
    ("truth: reference\n", r"nothing to run: give at least one of snapshots, series, long_runs"),
    ("charge_air: true\nsnapshots: {healthy: 10}\n", r"'charge_air' needs identify: true"),
    ("kb_from_model: true\nsnapshots: {healthy: 10}\n", r"'kb_from_model' needs identify: true"),
    ("truth: nowhere.yaml\nsnapshots: {healthy: 10}\n",
     r"model file 'nowhere\.yaml' not found \(looked for .*c\.yaml\.d|model file 'nowhere\.yaml' "
     r"not found"),
])
def test_campaign_mistakes_are_refused(tmp_path, body, match):
    from fdi_expert.errors import FdiError
    from fdi_expert.evaluate import load_campaign
    p = tmp_path / "c.yaml"
    p.write_text("schema_version: 1\nkind: fdi-expert-campaign\n" + body)
    with pytest.raises(FdiError, match=match):
        load_campaign(p)


def test_a_model_truth_is_found_beside_the_campaign_or_shipped(tmp_path, monkeypatch):
    import shutil

    from fdi_expert.evaluate import load_campaign
    from fdi_expert.resources import shipped
    d = tmp_path / "campaigns"
    d.mkdir()
    shutil.copy(shipped("models/reference-engine.yaml"), d / "engine.yaml")
    p = d / "c.yaml"
    p.write_text("schema_version: 1\nkind: fdi-expert-campaign\ntruth: [engine.yaml, "
                 "shipped:models/reference-engine.yaml]\nsnapshots: {healthy: 10}\n")
    monkeypatch.chdir(tmp_path)                  # not the campaign's folder
    c = load_campaign(p)
    assert c.truths[0] == str(d / "engine.yaml")
    assert c.truths[1] == str(shipped("models/reference-engine.yaml"))
