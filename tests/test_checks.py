"""Checks: validated in the knowledge base, their outcomes as evidence, the next best check
(against brute force on the pgmpy network), `diagnose --observe`, `troubleshoot`, simulated
sessions."""

from __future__ import annotations

import json
import math
import re
import warnings

import numpy as np
import pytest
import yaml

from fdi_expert.diagnosis import load_diagnoser
from fdi_expert.errors import InputError, KnowledgeBaseError
from fdi_expert.knowledge.base import kb_from_data, load_kb
from fdi_expert.reasoning.checks import rank_checks
from fdi_expert.resources import shipped
from fdi_expert.troubleshoot import POLICIES, Session, simulate_session, simulate_sessions

LEAK = shipped("examples/fuel-leak.json")
CLOG = shipped("examples/clogged-filter.json")


def strict(text: str):
    def bad(c):
        raise ValueError(f"not strict JSON: {c}")
    return json.loads(text, parse_constant=bad)


@pytest.fixture(scope="module")
def dx():
    return load_diagnoser()


@pytest.fixture(scope="module")
def leak():
    return json.loads(LEAK.read_text())


# -- the knowledge ----------------------------------------------------------------------------

def test_every_fault_sensor_problem_and_condition_has_a_check(dx):
    looked_for = {t for c in dx.kb.checks for t in c.targets()}
    assert {"F1", "F2", "F3", "F4", "F5", "F6", "S1", "C1"} <= looked_for
    for c in dx.kb.checks:
        assert c.minutes > 0 and len(c.outcomes) >= 2 and c.procedure
        assert c.provenance["source"] == "expert" and c.provenance["reason"]
        for row in c.likelihoods.values():
            assert math.isclose(sum(row), 1.0)
    # one pop test per cylinder, one cross-check per thermocouple
    ids = {c.id for c in dx.kb.checks}
    assert {f"injector_pop_test_cyl{k}" for k in range(1, 7)} <= ids
    assert sum(i.startswith("thermocouple_cross_check_") for i in ids) == 8


def test_every_check_is_documented_in_the_knowledge_readme(dx):
    readme = shipped("knowledge/README.md").read_text(encoding="utf-8")
    for c in dx.kb.checks:
        name = re.sub(r"_cyl\d$|_(cyl\d|turbine_\w+)$", "", c.id)
        assert name in readme, c.id


def _kb_with(check: dict) -> dict:
    data = yaml.safe_load(shipped("knowledge/injection.yaml").read_text(encoding="utf-8"))
    data["checks"] = [check]
    return data


GOOD = {"id": "x", "name": "x", "procedure": "do it",
        "cost": {"minutes": 5, "engine_stopped": False}, "outcomes": ["yes", "no"],
        "likelihoods": {"F6": {"yes": 0.9, "no": 0.1}, "default": {"yes": 0.1, "no": 0.9}},
        "provenance": {"source": "expert", "author": "a", "date": "2026-12-13", "reason": "r"}}


@pytest.mark.parametrize("change, match", [
    ({"likelihoods": {"F9": {"yes": 0.5, "no": 0.5}}}, r"unknown hypothesis 'F9'"),
    ({"likelihoods": {"default": {"yes": 0.5, "no": 0.4}}}, r"sum to 0\.9; expected 1"),
    ({"likelihoods": {"default": {"yes": 1.0}}}, r"no"),
    ({"likelihoods": {"F6": {"yes": 0.9, "no": 0.1}}}, r"no likelihood for hypothesis "
                                                       r"'no_fault'; add 'default' for every"),
    ({"likelihoods": {"F6": {"yes": 0.9, "no": 0.1}, "no_fault": {"yes": 0.1, "no": 0.9}}},
     r"no likelihood for hypothesis 'F1\.cyl1\.increase' \(nor for its fault 'F1'\); add"),
    ({"likelihoods": {"F6": {"yes": 0.9, "no": 0.1}, "C1": {"yes": 0.9, "no": 0.1},
                      "default": {"yes": 0.1, "no": 0.9}}}, r"not both"),
    ({"outcomes": ["yes", "yes"]}, r"outcome 'yes' is listed twice"),
    ({"outcomes": ["skip", "no"]}, r"'skip' cannot be an outcome"),
    ({"outcomes": ["yes"]}, r"at least 2"),
    ({"cost": {"minutes": 0, "engine_stopped": False}}, r"minutes"),
    ({"cost": {"minutes": 5, "engine_stopped": "no"}}, r"expected true or false"),
    ({"cost": {"minutes": 5}}, r"engine_stopped"),
    ({"provenance": {"source": "expert", "author": "a", "date": "13/12/2026", "reason": "r"}},
     r"date"),
])
def test_a_bad_check_is_refused_with_its_place(change, match):
    with pytest.raises(KnowledgeBaseError, match=match) as e:
        kb_from_data(_kb_with({**GOOD, **change}), path="kb.yaml")
    assert "kb.yaml" in str(e.value) and "checks[x]" in str(e.value)


def test_a_duplicate_check_id_is_refused():
    data = _kb_with(GOOD)
    data["checks"].append(dict(GOOD))
    with pytest.raises(KnowledgeBaseError, match=r"duplicate check id 'x'"):
        kb_from_data(data, path="kb.yaml")


def test_an_expert_layer_check_error_names_the_expert_file_and_line(run_cli, tmp_path):
    text = shipped("knowledge/expert.yaml").read_text(encoding="utf-8")
    bad = text.replace("F6: {found: 0.85, not_found: 0.15}", "F6: {found: 0.85, not_found: 0.25}")
    assert bad != text
    path = tmp_path / "expert.yaml"
    path.write_text(bad, encoding="utf-8")
    line = next(i for i, ln in enumerate(bad.splitlines(), 1) if "not_found: 0.25" in ln)
    code, out, err = run_cli("kb", "build", "--expert", path, "--out", tmp_path / "kb.yaml")
    assert code == 2 and not (tmp_path / "kb.yaml").exists()
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"expert.yaml:{line}" in err and "sum to 1.1; expected 1" in err


# -- the reasoning against pgmpy ----------------------------------------------------------------

def _fault_entropy(dx, post_h):
    p = {}
    for h, ph in enumerate(post_h):
        p[dx.net.fault_of[h]] = p.get(dx.net.fault_of[h], 0.0) + ph
    q = np.array([v for v in p.values() if v > 0])
    return float(-(q * np.log2(q)).sum()), p


@pytest.fixture(scope="module")
def pgmpy_net(dx):
    from fdi_expert.reasoning.network import to_pgmpy
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return to_pgmpy(dx.net, dx.kb.checks)


def test_on_the_f4_f5_f6_tie_the_first_check_has_the_best_gain_per_minute_by_brute_force(
        dx, leak, pgmpy_net):
    """Expected information of every check computed by exact inference in pgmpy, one query per
    outcome; the recommended check is its arg max per minute, and the gains agree."""
    from fdi_expert.reasoning.network import check_node, pgmpy_posterior
    d = dx.diagnose(leak)
    assert d.status == "fault" and d.ranking[0].group == ("F4", "F5", "F6")
    mu = dx.evaluate({k: np.array([v]) for k, v in leak["measurements"].items()}).mu[0]
    chans = dx.net.channels
    h0, _ = _fault_entropy(dx, pgmpy_posterior(pgmpy_net, mu, chans))
    brute = {}
    for c in dx.kb.checks:
        node = check_node(c.id)
        p_o = pgmpy_posterior(pgmpy_net, mu, chans, node=node)
        cond = 0.0
        for o, po in zip(c.outcomes, p_o):
            post = pgmpy_posterior(pgmpy_net, mu, chans, evidence={node: o})
            cond += po * _fault_entropy(dx, post)[0]
        brute[c.id] = (h0 - cond) / c.minutes
    best = max(brute, key=lambda k: brute[k])
    assert d.next_checks[0].id == best == "leak_inspection"
    for a in d.next_checks:
        assert a.gain_per_minute == pytest.approx(brute[a.id], abs=1e-9)
    # the F4, F5, F6 checks come before everything else
    assert {a.id for a in d.next_checks[:3]} == {"leak_inspection", "lift_pump_delivery",
                                                 "injection_pump_element_test"}


@pytest.mark.parametrize("observed", [{"leak_inspection": "found"},
                                      {"leak_inspection": "not_found"},
                                      {"leak_inspection": "not_found",
                                       "lift_pump_delivery": "low"},
                                      {"charge_air_comparison": "differs"}])
def test_an_outcome_moves_the_posterior_as_pgmpy_says(dx, leak, pgmpy_net, observed):
    from fdi_expert.reasoning.network import CONDITIONS, check_node, pgmpy_posterior
    d = dx.diagnose(leak, observations=observed)
    mu = dx.evaluate({k: np.array([v]) for k, v in leak["measurements"].items()}).mu[0]
    ev = {check_node(k): v for k, v in observed.items()}
    post = pgmpy_posterior(pgmpy_net, mu, dx.net.channels, evidence=ev)
    _, by_fault = _fault_entropy(dx, post)
    for r in d.ranking:
        assert r.probability == pytest.approx(by_fault[r.fault], abs=1e-9)
    cpost = pgmpy_posterior(pgmpy_net, mu, dx.net.channels, node=CONDITIONS, evidence=ev)
    c1 = next((r.probability for r in d.conditions if r.fault == "C1"), None)
    if c1 is not None:
        assert c1 == pytest.approx(1.0 - cpost[0], abs=1e-9)
    assert d.observed == observed
    assert not {a.id for a in d.next_checks} & set(observed)


def test_the_outcomes_say_what_each_would_leave(dx, leak):
    a = dx.diagnose(leak).next_checks[0]
    found, not_found = a.outcomes
    assert found.outcome == "found" and found.leading == "F6"
    assert found.leading_probability > 0.95 and not_found.leading in ("F4", "F5")
    assert found.probability + not_found.probability == pytest.approx(1.0)
    assert a.p_settles == pytest.approx(found.probability)


def test_p_over_c_order_is_heckermans(dx, leak):
    d = dx.diagnose(leak)
    order = d.check_order
    ratios = [r["p_over_c"] for r in order]
    assert ratios == sorted(ratios, reverse=True)
    first = order[0]
    assert first["id"] == "leak_inspection" and first["p"] == pytest.approx(0.5, abs=0.01)


def test_a_healthy_snapshot_gets_no_checks_unless_asked(dx):
    from fdi_expert.report.text import format_checks
    snap = json.loads(shipped("examples/snapshot.json").read_text())
    d = dx.diagnose(snap)
    assert d.status == "normal" and d.next_checks == ()
    d = dx.diagnose(snap, observations={"leak_inspection": "found"})
    assert d.observed == {"leak_inspection": "found"} and d.next_checks
    # no fault is already above 0.95 whatever comes out: nothing to "settle"
    text = "\n".join(format_checks(d))
    assert "either outcome leaves no fault in front" in text and "settles it" not in text


def test_unknown_check_or_outcome_is_an_input_error(dx, leak):
    with pytest.raises(InputError, match=r"unknown check 'nope'; known: filter_dp_reading"):
        dx.diagnose(leak, observations={"nope": "found"})
    with pytest.raises(InputError, match=r"leak_inspection: unknown outcome 'maybe'; expected "
                                         r"one of found, not_found"):
        dx.diagnose(leak, observations={"leak_inspection": "maybe"})


def test_a_knowledge_base_without_checks_still_diagnoses(dx, leak, tmp_path):
    data = yaml.safe_load(shipped("knowledge/injection.yaml").read_text(encoding="utf-8"))
    del data["checks"]
    path = tmp_path / "kb.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    d = load_diagnoser(kb=path).diagnose(leak)
    assert d.status == "fault" and d.next_checks == () and d.to_dict()["next_checks"] == []
    with pytest.raises(InputError, match="unknown check"):
        load_diagnoser(kb=path).diagnose(leak, observations={"leak_inspection": "found"})


# -- the CLI -------------------------------------------------------------------------------------

def test_diagnose_text_shows_the_next_check(run_cli):
    code, out, err = run_cli("diagnose", LEAK)
    assert code == 0, err
    assert "Next check: leak inspection along the fuel lines [leak_inspection], 20 min, " \
           "engine running" in out
    assert re.search(r"settles it with probability 0\.\d\d", out)
    assert "--observe leak_inspection=found" in out


def test_diagnose_observe_json_is_strict_and_carries_the_contract(run_cli):
    code, out, err = run_cli("diagnose", LEAK, "--observe", "leak_inspection=not_found",
                             "--observe", "lift_pump_delivery=low", "--format", "json")
    assert code == 0, err
    d = strict(out)
    assert d["observed"] == {"leak_inspection": "not_found", "lift_pump_delivery": "low"}
    assert d["ranking"][0]["fault"] == "F4"
    nc = d["next_checks"]
    assert nc and {"id", "name", "procedure", "cost", "outcomes", "expected_gain_bits",
                   "gain_per_minute", "p_settles", "looks_for"} <= set(nc[0])
    assert set(nc[0]["cost"]) == {"minutes", "engine_stopped"}
    assert {"outcome", "probability", "leading", "leading_probability"} <= set(
        nc[0]["outcomes"][0])
    assert not {c["id"] for c in nc} & {"leak_inspection", "lift_pump_delivery"}
    assert d["check_order"][0]["p_over_c"] >= d["check_order"][-1]["p_over_c"]


@pytest.mark.parametrize("args, match", [
    (["--observe", "leak_inspection"], r"'leak_inspection' is not CHECK=OUTCOME"),
    (["--observe", "nope=found"], r"unknown check 'nope'"),
    (["--observe", "leak_inspection=maybe"], r"unknown outcome 'maybe'"),
    (["--observe", "leak_inspection=found", "--observe", "leak_inspection=not_found"],
     r"leak_inspection given twice"),
])
def test_diagnose_bad_observe_is_one_line_exit_2(run_cli, args, match):
    code, out, err = run_cli("diagnose", LEAK, *args)
    assert code == 2 and out == "" and err.count("\n") == 1 and re.search(match, err), err


def test_troubleshoot_from_a_script_of_answers_confirms_the_leak(run_cli):
    code, out, err = run_cli("troubleshoot", LEAK, input="found\n")
    assert code == 0, err
    assert "Outcome of leak_inspection (found / not_found / skip / quit): found" in out
    assert re.search(r"CONCLUSION: F6 fuel leak, p = 0\.9\d, after 1 check\(s\), 20 min", out)


def test_troubleshoot_walks_on_after_a_negative_outcome_skips_and_bad_answers(run_cli):
    code, out, err = run_cli("troubleshoot", LEAK, "--stop-at", "0.9",
                             input="not_found\nperhaps\nskip\nworn\n")
    assert code == 0, err
    asked = re.findall(r"Outcome of (\w+)", out)
    assert asked[0] == "leak_inspection" and asked[1] == asked[2]    # re-asked after 'perhaps'
    assert "'perhaps' is not an outcome" in out
    assert asked[:4] == ["leak_inspection", "lift_pump_delivery", "lift_pump_delivery",
                         "injection_pump_element_test"]              # the skipped one is left
    shown = re.findall(r"Next check: .*? \[(\w+)\]", out)
    assert shown == asked             # each question shows its own check (after a skip: the next)
    assert re.search(r"CONCLUSION: F5 defective injection pump, p = 0\.9\d, after 3 check\(s\), "
                     r"140 min", out), out


def test_troubleshoot_ends_cleanly_when_the_answers_end(run_cli):
    code, out, err = run_cli("troubleshoot", LEAK, "--format", "json", input="not_found\n")
    assert code == 0, err
    t = strict(out)
    assert t["conclusion"] is None and [s["outcome"] for s in t["steps"]] == ["not_found"]
    assert t["ended"] == "answers ended"
    assert t["minutes"] == 20 and "answers ended" in err
    code, out, err = run_cli("troubleshoot", LEAK, "--fail-on", "inconclusive",
                             input="skip\nquit\n")
    assert code == 1 and "Session ended (quit)" in out
    assert "checks made: none; skipped: leak_inspection" in out
    code, out, err = run_cli("troubleshoot", LEAK, input="FOUND\n")    # any case
    assert code == 0 and "CONCLUSION: F6" in out


@pytest.mark.parametrize(("snapshot", "answers", "fail_on", "code"), [
    (LEAK, "skip\nquit\n", "anomaly", 0),          # was 1: any --fail-on tripped on a quit
    (LEAK, "skip\nquit\n", "sensor,condition", 0),
    (LEAK, "skip\nquit\n", "fault", 1),            # the last diagnosis is a fault
    (LEAK, "skip\nquit\n", "inconclusive", 1),
    (CLOG, "high\n", "inconclusive", 0),            # concluded
    (CLOG, "high\n", "fault", 1),
], ids=["quit-anomaly", "quit-sensor-condition", "quit-fault", "quit-inconclusive",
        "concluded-inconclusive", "concluded-fault"])
def test_troubleshoot_fail_on_names_the_last_diagnosis_or_an_inconclusive_session(
        run_cli, snapshot, answers, fail_on, code):
    got, out, err = run_cli("troubleshoot", snapshot, "--fail-on", fail_on, input=answers)
    assert got == code, (out, err)


def test_troubleshoot_fail_on_refuses_what_it_does_not_know(run_cli):
    code, out, err = run_cli("troubleshoot", LEAK, "--fail-on", "broken", input="")
    assert code == 2 and out == "" and "Traceback" not in err
    assert ("expected one or more of fault, anomaly, indeterminate, sensor, condition, "
            "inconclusive" in err), err
    code, _, err = run_cli("diagnose", LEAK, "--fail-on", "inconclusive")
    assert code == 2 and "expected one or more of fault, anomaly, indeterminate, sensor, " \
        "condition (comma-separated), got 'inconclusive'" in err, err


@pytest.fixture(scope="module")
def bench_results(tmp_path_factory):
    import subprocess
    import sys
    d = tmp_path_factory.mktemp("results")
    cli = [sys.executable, "-m", "fdi_expert.cli"]
    for args in (["simulate", "shipped:scenarios/paper-bench.yaml", "--out", d / "bench.csv"],
                 ["monitor", d / "bench.csv", "--out", d / "r.csv"]):
        p = subprocess.run([*cli, *map(str, args)], capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, p.stderr
    return d / "r.csv"


def test_troubleshoot_opens_on_the_strongest_row_of_an_episode_of_a_results_file(
        run_cli, bench_results):
    """The monitor printed '1019 s - 2257 s: F3 clogged fuel filter': the engineer opens the
    dialogue there, from the monitor's evidence at the episode's strongest row."""
    code, out, err = run_cli("troubleshoot", "--results", bench_results, "--at", "1019",
                             input="high\n")
    assert code == 0, err
    assert re.search(r"r\.csv: the monitor's evidence at \d+ s, the strongest row of the "
                     r"episode 1019 s - 2257 s: F3 clogged fuel filter, peak p = 0\.9\d", out), out
    assert "STATUS: FAULT" in out and "CONCLUSION: F3 clogged fuel filter" in out
    code, out, err = run_cli("troubleshoot", "--results", bench_results, "--format", "json",
                             input="")
    assert code == 0, err
    t = strict(out)                                  # without --at: the last episode (the leak)
    assert t["diagnosis"]["status"] == "fault" and 2635 <= t["diagnosis"]["time"]
    assert t["diagnosis"]["ranking"][0]["group"] == ["F4", "F5", "F6"]
    assert t["diagnosis"]["next_checks"][0]["id"] == "leak_inspection"
    code, out, err = run_cli("troubleshoot", "--results", bench_results, "--at", "500 s",
                             input="")
    assert code == 0 and "evidence at 500 s (status normal)" in out, err


@pytest.mark.parametrize(("args", "match"), [
    (["--at", "-5"], r"--at: -5 is before the first row of \S+r\.csv \(0 s\)"),
    (["--at", "99999"], r"--at: 99999 is after the last row of \S+r\.csv \(3799 s\)"),
    (["--at", "2026-12-01T08:00:00Z"], r"--at: '2026-12-01T08:00:00Z' is an ISO 8601 time, but "
                                       r"the times of \S+r\.csv are seconds: give --at in "
                                       r"seconds \(0 s to 3799 s\)"),
    (["--at", "soon"], r"--at: 'soon' is neither seconds nor an ISO 8601 time"),
    (["--at", "nan"], r"--at: 'nan' is not a time"),
    (["shipped:examples/snapshot.json"], r"troubleshoot: give a snapshot .* or --results "
                                         r"RESULTS\.csv, not both"),
], ids=["before", "after", "iso-on-seconds", "not-a-time", "nan", "both"])
def test_troubleshoot_on_results_refuses_what_it_cannot_open(run_cli, bench_results, args,
                                                              match):
    code, out, err = run_cli("troubleshoot", "--results", bench_results, *args, input="")
    assert code == 2 and out == "" and err.count("\n") == 1 and re.search(match, err), err
    code, _, err = run_cli("troubleshoot", LEAK, "--at", "5", input="")
    assert code == 2 and "--at applies to --results only" in err, err


def test_troubleshoot_json_transcript_with_a_conclusion(run_cli):
    code, out, err = run_cli("troubleshoot", CLOG, "--format", "json", input="high\n")
    assert code == 0, err
    t = strict(out)
    assert t["conclusion"]["hypothesis"] == "F3" and t["conclusion"]["probability"] >= 0.95
    assert t["ended"] == "conclusion"
    assert t["steps"][0]["check"] == "filter_dp_reading" and t["diagnosis"]["status"] == "fault"
    assert "Outcome of filter_dp_reading" in err         # the dialogue went to stderr


def test_troubleshoot_refuses_an_array_and_tolerates_an_indeterminate_snapshot(run_cli, tmp_path):
    arr = tmp_path / "two.json"
    one = json.loads(LEAK.read_text())
    arr.write_text(json.dumps([one, one]))
    code, out, err = run_cli("troubleshoot", arr)
    assert code == 2 and "troubleshoot takes one snapshot; this file has 2" in err
    stopped = tmp_path / "stopped.json"
    stopped.write_text(json.dumps({"measurements": {"engine_speed": 0.0, "rack_position": 0.0}}))
    code, out, err = run_cli("troubleshoot", stopped, "--format", "json", input="")
    assert code == 0, err
    assert strict(out)["conclusion"] is None and "nothing to troubleshoot" in err


# -- simulated sessions ---------------------------------------------------------------------------

def test_session_library_matches_the_cli(dx, leak):
    s = Session(dx, leak)
    assert s.next_check.id == "leak_inspection"
    s.observe("leak_inspection", "found")
    assert s.conclusion[0] == "F6" and s.minutes == 20
    with pytest.raises(InputError, match="already entered"):
        s.observe("leak_inspection", "not_found")


def test_a_session_draws_outcomes_from_the_true_state_and_stops_at_confirmation(dx, leak):
    s = Session(dx, leak)
    h_f6 = dx.net.hypotheses.index("F6")
    r = simulate_session(dx, s.joint, (h_f6, 0), POLICIES["recommended"],
                         np.random.default_rng(0))
    assert r == {"minutes": 20.0, "checks": 1, "confirmed": True, "wrong": False}
    # the leak inspection misses the leak (p 0.15): the pump checks clear F4 and F5, and no
    # check is left that can confirm F6 -- an honest "not confirmed", with its cost
    r = simulate_session(dx, s.joint, (h_f6, 0), POLICIES["recommended"],
                         np.random.default_rng(1))
    assert r == {"minutes": 185.0, "checks": 3, "confirmed": False, "wrong": False}
    assert r == simulate_session(dx, s.joint, (h_f6, 0), POLICIES["recommended"],
                                 np.random.default_rng(1))      # seeded: the same session


def test_recommended_order_costs_less_than_fixed_and_random_on_the_tie(dx, leak):
    s = Session(dx, leak)
    truths = [(dx.net.hypotheses.index(f), 0) for f in ("F4", "F5", "F6")]
    res = simulate_sessions(dx, np.array([s.joint] * 3), truths, seed=7, sessions=40)
    rec, fix, rnd = (res[k]["mean_minutes"] for k in ("recommended", "fixed", "random"))
    assert rec <= fix < rnd
    assert res["recommended"]["confirmed"] > 0.8


def test_rank_checks_excludes_done_checks(dx, leak):
    s = Session(dx, leak)
    ranked = rank_checks(dx.checks, s.joint, exclude=("leak_inspection",))
    assert "leak_inspection" not in {a.id for a in ranked}
    assert load_kb(shipped("knowledge/injection.yaml")).checks == dx.kb.checks


def test_troubleshoot_at_takes_an_iso_time_on_results_timed_in_unix_seconds(tmp_path):
    """Results of a CAN bus or a decoded log are timed in Unix seconds: --at as ISO 8601 finds
    the same row as the seconds do (refused only where the times are seconds from a start)."""
    from fdi_expert.diagnosis import load_diagnoser
    from fdi_expert.io.series import write_csv
    from fdi_expert.model import load_default_model
    from fdi_expert.model.simulate import Scenario, propeller_rack, simulate
    from fdi_expert.monitor import Monitor
    from fdi_expert.report.html import read_results, row_at
    model = load_default_model()
    x = float(propeller_rack(model, [1500.0])[0])
    t = np.arange(120.0)
    run = simulate(model, Scenario(name="h", seed=3, dt_s=1.0, time=t,
                                   engine_speed=np.full(t.size, 1500.0),
                                   rack_position=np.full(t.size, x), faults=()))
    res = Monitor(load_diagnoser()).run(t + 1764568800.0, {k: v for k, v in run.items()
                                                           if k not in ("time", "true_fault")})
    write_csv(tmp_path / "unix.csv", res.columns())
    back = read_results(tmp_path / "unix.csv")
    assert row_at(back, "2025-12-01T06:01:00Z") == row_at(back, "1764568860") == (60, None)


def test_outcomes_skip_and_quit_are_taken_in_any_case(run_cli, dx):
    """Answers match outcomes in any case, skip and quit too, and --observe as well; a check
    id misspelled in the library's Session.skip is the tool's own error naming the known."""
    code, out, err = run_cli("troubleshoot", LEAK, input="SKIP\nQUIT\n")
    assert code == 0 and "is not an outcome" not in err and "Session ended (quit)" in out + err
    code, out, err = run_cli("diagnose", LEAK, "--observe", "leak_inspection=NOT_FOUND")
    assert code == 0, err
    s = Session(dx, json.loads(LEAK.read_text())["measurements"])
    with pytest.raises(InputError, match=r"unknown check 'leak_inspecton'; known: .*"
                                         r"leak_inspection"):
        s.skip("leak_inspecton")


@pytest.mark.parametrize("observations", [["leak_inspection"], "leak_inspection=found", 3])
def test_observations_that_are_no_mapping_are_an_input_error(dx, leak, observations):
    """``observations`` given as a list of check ids (helper-32's trial) was an
    AttributeError out of the library; every caller error is an FdiError naming what was
    expected."""
    from fdi_expert.errors import InputError
    with pytest.raises(InputError, match=r"observations: expected a mapping of check id"):
        dx.diagnose(leak, observations=observations)
    assert dx.diagnose(leak, observations=None).status == dx.diagnose(leak).status
