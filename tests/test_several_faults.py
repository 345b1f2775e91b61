"""Several faults at once (issue #20): what the campaign measures and what it must reach.

The measurement is built and tested here: two-fault snapshots of the four pairs of the issue
(clog + injector, clog + leak, clog + contaminated fuel, injector + contaminated fuel, each
fault 8-30 %), the per-fault calibration over healthy, single- and two-fault snapshots
(reliability table, expected calibration error, Brier), and the monitor run of a clog joined by
an injector fault. The network is still one hypothesis node (one fault at a time), so the
targets of #20 are marked ``xfail(strict=True)`` with what was measured: the marks come off
when the network allows several faults.

The campaign: the project's engines of other physics (physics-a) and engines never seen
(unseen-physics), each identified from 600 of its own healthy 1 Hz rows, with the charge-air
channels, at the five seeds of ``campaigns/real-engines.yaml``.
"""

from __future__ import annotations

import numpy as np
import pytest

from fdi_expert.evaluate import load_campaign, run_campaign
from fdi_expert.evaluate.scoring import reliability

SEEDS = (3, 11, 19, 27, 35)

CAMPAIGN = """\
schema_version: 1
kind: fdi-expert-campaign
name: several-faults-reduced
seeds: [3, 11, 19, 27, 35]
truth: [physics-a, unseen-physics]
identify: true
kb_from_model: true
charge_air: [true]
fluctuation: true
identification: {shape: holds, rows: 600, hold_s: 60, intake_spread_K: 2}
snapshots:
  healthy: 1000
  per_variant: 5
  severities: [0.04, 0.08, 0.12]
  per_sensor: 0
  pairs: {per_pair: 50, severity: [0.08, 0.30]}
"""


# --- the calibration measure itself ------------------------------------------------------

def test_reliability_of_calibrated_probabilities_is_near_zero():
    rng = np.random.default_rng(5)
    P = rng.uniform(0, 1, (20000, 3))
    Y = rng.uniform(0, 1, P.shape) < P          # present with exactly the stated probability
    r = reliability(P, Y)
    assert r["ece"] < 0.02
    assert sum(row["n"] for row in r["table"]) == P.size
    for b, row in enumerate(r["table"]):
        assert b / 10 <= row["predicted"] < (b + 1) / 10 + 1e-12
    assert r["brier"] == pytest.approx(np.mean((P - Y) ** 2))


def test_reliability_of_certain_wrong_answers_is_one():
    P = np.array([[1.0, 0.0], [0.0, 1.0]])
    Y = np.array([[False, True], [True, False]])
    r = reliability(P, Y)
    assert r["ece"] == pytest.approx(1.0) and r["brier"] == pytest.approx(1.0)


def test_reliability_weights_a_kind_as_a_whole():
    """Weights per snapshot: 1000 right healthy rows and 10 wrong faulty rows weigh alike."""
    P = np.r_[np.zeros(1000), np.zeros(10)][:, None]
    Y = np.r_[np.zeros(1000, bool), np.ones(10, bool)][:, None]
    w = np.r_[np.full(1000, 1 / 1000), np.full(10, 1 / 10)]
    assert reliability(P, Y)["ece"] == pytest.approx(10 / 1010)
    assert reliability(P, Y, weights=w)["ece"] == pytest.approx(0.5)


def test_reliability_skips_undecided_rows():
    P = np.array([[np.nan, 0.2], [0.9, 0.1]])
    Y = np.array([[True, False], [True, False]])
    r = reliability(P, Y)
    assert r["n"] == 3


# --- the campaign's several-faults section -----------------------------------------------

@pytest.fixture(scope="module")
def report(tmp_path_factory):
    p = tmp_path_factory.mktemp("campaign") / "several-faults-reduced.yaml"
    p.write_text(CAMPAIGN)
    return run_campaign(load_campaign(p))


def _records(report):
    return [(c, s, c["per_seed"][str(s)]) for c in report["configurations"] for s in SEEDS
            if not c["per_seed"][str(s)].get("failed")]


def test_every_seed_run_measures_pairs_and_calibration(report):
    recs = _records(report)
    assert len(recs) == 10
    for _c, _s, rec in recs:
        sv = rec["snapshots"]["several"]
        assert sv["pairs"]["n"] == 200
        assert set(sv["pairs"]["per_pair"]) == {"F1+F3", "F3+F6", "F2+F3", "F1+F2"}
        for row in sv["pairs"]["per_pair"].values():
            assert row["n"] == 50
            assert row["both_listed"] <= row["one_listed"]
            assert row["both_listed"] <= row["both_groups_listed"]
        cal = sv["calibration"]
        assert len(cal["table"]) == 10
        assert sum(row["n"] for row in cal["table"]) == cal["n"]
        assert 0.0 <= cal["ece"] <= 1.0 and 0.0 <= cal["brier"] <= 1.0
        assert set(cal["per_kind"]) == {"healthy", "single", "pairs"}
        assert sv["single_detected"]["n"] > 0


def test_two_faults_are_flagged_even_when_one_is_named(report):
    """Today's network names one fault; the pair (two faults of 8-30 %) is still reported as
    a fault (measured 90-98 % over the seed runs; a regression guard)."""
    for c, s, rec in _records(report):
        assert rec["snapshots"]["several"]["pairs"]["detected"] >= 0.8, (c["truth"], s)


def test_the_pairs_do_not_change_the_other_snapshot_figures(report, tmp_path):
    """The two-fault snapshots have their own generator: without them every other figure of
    the snapshots is the same."""
    p = tmp_path / "without-pairs.yaml"
    p.write_text(CAMPAIGN.replace("  pairs: {per_pair: 50, severity: [0.08, 0.30]}\n", "")
                 .replace("seeds: [3, 11, 19, 27, 35]", "seeds: [3]")
                 .replace("truth: [physics-a, unseen-physics]", "truth: physics-a"))
    alone = run_campaign(load_campaign(p))["configurations"][0]["per_seed"]["3"]["snapshots"]
    with_pairs = dict(report["configurations"][0]["per_seed"]["3"]["snapshots"])
    assert report["configurations"][0]["truth"] == "physics-a"
    with_pairs.pop("several")
    assert with_pairs == alone


TARGETS = {
    "two-fault snapshots: both faults at >= 0.5 in >= 80 %":
        lambda sv, snap: sv["pairs"]["both_listed"] >= 0.8,
    "detected single faults: the true fault alone at >= 0.5 in >= 90 %":
        lambda sv, snap: sv["single_detected"]["true_alone_listed"] >= 0.9,
    "calibration: expected calibration error <= 0.05 (healthy, single, pairs)":
        lambda sv, snap: sv["calibration"]["ece"] <= 0.05,
    "snapshot detection >= 90 % of the ideal detector's (this model, 1 % false alarms)":
        lambda sv, snap: (snap["detection_rate"]
                          >= 0.9 * snap["ideal"]["this_model"]["detection_rate"]),
}
XFAIL = {
    "two-fault snapshots: both faults at >= 0.5 in >= 80 %":
        "#20: one hypothesis node: both listed in 0 % of two-fault snapshots at all 10 seed "
        "runs (at least one 62.0-67.0 %; both by ambiguity group 0 %)",
    "detected single faults: the true fault alone at >= 0.5 in >= 90 %":
        "#20: 75.9-79.8 % over the seed runs (by ambiguity group 94.0-97.6 %: F4, F5 and F6 "
        "share one signature, so one of them alone is at about 1/3)",
    "calibration: expected calibration error <= 0.05 (healthy, single, pairs)":
        "#20: ECE 0.084-0.092 with the three kinds weighing alike (every snapshot alike "
        "0.035-0.040; the pairs alone 0.207-0.220), Brier 0.085-0.092",
    "snapshot detection >= 90 % of the ideal detector's (this model, 1 % false alarms)":
        "#20: 0.62-0.78 of it (detection 52-66 % against the ideal's 84-86 %; 0.33 on the "
        "unseen engine of seed 35 before the signatures were read inside its range)",
}


@pytest.mark.parametrize("target", [pytest.param(k, marks=pytest.mark.xfail(
    strict=True, reason=XFAIL[k])) if k in XFAIL else k for k in TARGETS])
def test_target_of_issue_20_at_every_seed_run(report, target):
    missed = [(c["truth"], s) for c, s, rec in _records(report)
              if not TARGETS[target](rec["snapshots"]["several"], rec["snapshots"])]
    assert not missed, f"{target}: missed at {missed}"


# --- the same campaign with two faults at once in the network (network.max_faults: 2) ----------

PAIR_SEEDS = (3, 19, 35)


@pytest.fixture(scope="module")
def pairs_report(tmp_path_factory):
    p = tmp_path_factory.mktemp("campaign") / "several-faults-pairs.yaml"
    p.write_text(CAMPAIGN.replace("kb_from_model: true\n", "kb_from_model: true\nmax_faults: 2\n")
                 .replace("seeds: [3, 11, 19, 27, 35]", "seeds: [3, 19, 35]"))
    return run_campaign(load_campaign(p))


def _side_by_side(report, pairs_report):
    for one, two in zip(report["configurations"], pairs_report["configurations"]):
        assert one["truth"] == two["truth"]
        for s in PAIR_SEEDS:
            a, b = one["per_seed"][str(s)], two["per_seed"][str(s)]
            if not (a.get("failed") or b.get("failed")):
                yield one["truth"], s, a["snapshots"], b["snapshots"]


def test_with_pairs_in_the_network_both_faults_are_named_and_calibration_improves(
        report, pairs_report):
    """Measured over the 10 seed runs of the campaign (``max_faults: 2`` against 1): both
    faults at >= 0.5 in 31-43 % of the two-fault snapshots (0 % with one fault at a time),
    clog + injector 84-94 %; the ECE 0.057-0.068 (0.084-0.092), lower at every seed run; the
    true single fault alone at >= 0.5 in 80.0-85.9 % (75.9-79.8 %); false alarms the same to
    0.1 %, detection to 0.7 %."""
    rows = list(_side_by_side(report, pairs_report))
    assert len(rows) == 2 * len(PAIR_SEEDS)
    for truth, s, one, two in rows:
        sv1, sv2 = one["several"], two["several"]
        assert sv1["pairs"]["both_listed"] == 0.0
        assert sv2["pairs"]["both_listed"] >= 0.15, (truth, s)
        assert sv2["pairs"]["per_pair"]["F1+F3"]["both_listed"] >= 0.5, (truth, s)
        assert sv2["calibration"]["ece"] < sv1["calibration"]["ece"], (truth, s)
        assert (sv2["single_detected"]["true_alone_listed"]
                >= sv1["single_detected"]["true_alone_listed"]), (truth, s)
        assert two["false_alarm_rate"] <= one["false_alarm_rate"] + 0.002, (truth, s)
        assert abs(two["detection_rate"] - one["detection_rate"]) <= 0.02, (truth, s)


PAIR_XFAIL = {
    "two-fault snapshots: both faults at >= 0.5 in >= 80 %":
        "#20: with pairs in the network 31-43 % over the seed runs (clog + injector 84-94 %; "
        "clog + leak 0-32 %, clog + fuel 6-30 %, injector + fuel 22-32 %: a symptom of one "
        "masked by the other's, which directions alone cannot tell)",
    "detected single faults: the true fault alone at >= 0.5 in >= 90 %":
        "#20: with pairs 80.0-85.9 % (by ambiguity group 92.7-97.6 %)",
    "calibration: expected calibration error <= 0.05 (healthy, single, pairs)":
        "#20: with pairs ECE 0.057-0.068 (the pairs alone 0.132-0.149), Brier 0.060-0.069",
    "snapshot detection >= 90 % of the ideal detector's (this model, 1 % false alarms)":
        "#20: the same with pairs: 0.62-0.77 of it",
}


@pytest.mark.parametrize("target", [pytest.param(k, marks=pytest.mark.xfail(
    strict=True, reason=PAIR_XFAIL[k])) if k in PAIR_XFAIL else k for k in TARGETS])
def test_target_of_issue_20_with_pairs_in_the_network(pairs_report, target):
    missed = [(c["truth"], s) for c, s, rec in
              ((c, s, c["per_seed"][str(s)]) for c in pairs_report["configurations"]
               for s in PAIR_SEEDS) if not rec.get("failed")
              and not TARGETS[target](rec["snapshots"]["several"], rec["snapshots"])]
    assert not missed, f"{target}: missed at {missed}"


# --- the monitor: a clog joined by an injector fault ----------------------------------------

@pytest.fixture(scope="module")
def two_fault_run(model):
    from fdi_expert.diagnosis import load_diagnoser
    from fdi_expert.model.simulate import load_scenario, simulate
    from fdi_expert.monitor import Monitor
    from fdi_expert.resources import shipped

    sc = load_scenario(shipped("scenarios/clog-then-injector.yaml"), model)
    s = simulate(model, sc)
    return s, Monitor(load_diagnoser()).run(s["time"], s)


def test_the_two_fault_run_is_a_fault_from_the_clog_on(two_fault_run):
    _s, res = two_fault_run
    t = np.asarray(res.time)
    st = np.asarray(res.status)
    assert (st[(t >= 600)] == "fault").mean() >= 0.95
    first = res.episodes[0]
    assert 400 <= first.start <= 700


@pytest.mark.xfail(strict=True, reason="#20: one hypothesis node: after 1400 s p_F1 >= 0.998 "
                                       "and p_F3 <= 0.001 on every row; one episode from 445 s "
                                       "named F1 (445-1200 s: F3 at 0.90-0.93)")
def test_after_the_injector_fault_both_are_probable_and_have_their_own_episodes(two_fault_run):
    _s, res = two_fault_run
    t = np.asarray(res.time)
    late = t >= 1400
    p = {f: res.p_fault[:, res.faults.index(f)] for f in ("F1", "F3")}
    both = (p["F3"][late] >= 0.5) & (p["F1"][late] >= 0.5)
    assert both.mean() >= 0.9
    starts = sorted(e.start for e in res.episodes)
    assert len(starts) >= 2 and starts[0] < 800 and starts[1] >= 1200


@pytest.fixture(scope="module")
def two_fault_run_with_pairs(model, two_fault_run):
    import dataclasses

    from fdi_expert.diagnosis import Diagnoser, load_diagnoser
    from fdi_expert.monitor import Monitor
    dx = load_diagnoser()
    s, _res = two_fault_run
    pairs = Diagnoser(dx.model, dataclasses.replace(dx.kb, max_faults=2))
    return s, Monitor(pairs).run(s["time"], s)


def test_with_pairs_the_monitor_keeps_the_clog_when_the_injector_fault_comes(
        two_fault_run_with_pairs):
    """``max_faults: 2``: after 1400 s p_F3 and p_F1 both >= 0.5 (measured on every row at
    the scenario's seed and at seeds 3 and 11); before the injector fault, the clog alone."""
    _s, res = two_fault_run_with_pairs
    t = np.asarray(res.time)
    p = {f: res.p_fault[:, res.faults.index(f)] for f in ("F1", "F3")}
    late = t >= 1400
    assert ((p["F3"][late] >= 0.5) & (p["F1"][late] >= 0.5)).mean() >= 0.9
    early = (t >= 700) & (t < 1200)
    assert ((p["F3"][early] >= 0.5) & (p["F1"][early] < 0.5)).mean() >= 0.9


def test_with_pairs_each_fault_has_its_own_episode(two_fault_run_with_pairs):
    """Within the alarm (one episode from 445 s, as one fault at a time), the clog's episode
    goes on when the injector fault comes (measured from 446 s at the scenario's seed), the
    injector's starts on its own (1262 s)."""
    _s, res = two_fault_run_with_pairs
    assert len(res.episodes) == 1 and res.episodes[0].end is None
    eps = sorted(res.fault_episodes, key=lambda e: e.start)
    assert [e.fault for e in eps] == ["F3", "F1"]
    assert res.episodes[0].start <= eps[0].start < 800 and eps[0].end is None
    assert 1200 <= eps[1].start <= 1400 and eps[1].end is None
    assert eps[1].detail == {"cylinder": 2, "direction": "decrease"}
    assert all(e.peak_group_probability <= 1.0 for e in (*res.episodes, *eps))


def test_with_pairs_the_second_fault_is_sized_with_the_leading_one(two_fault_run_with_pairs):
    """After the injector fault (5 % less fuel in cylinder 2 from 1200 s) the monitor names F1
    and sizes the clog (8 %) as the second fault, the two together: each on the residuals the
    other's size leaves (measured: F1 4.9-5.2 %, F3 7.8-8.9 % in medians over the minutes)."""
    _s, res = two_fault_run_with_pairs
    t = np.asarray(res.time)
    sized = (t >= 1300) & np.isfinite(res.severity[:, 0])
    assert sized.sum() >= 15
    assert set(res.top_fault[sized]) == {"F1"}
    assert set(res.severity_variant[sized]) == {"cylinder=2 direction=decrease"}
    assert set(res.second_fault[sized]) == {"F3"}
    assert 0.04 <= np.median(res.severity[sized, 0]) <= 0.06
    assert 0.06 <= np.median(res.second_severity[sized, 0]) <= 0.10
    lo, hi = res.second_severity[sized, 1], res.second_severity[sized, 2]
    assert np.mean((lo <= 0.08) & (0.08 <= hi)) >= 0.8
    before = (t >= 700) & (t < 1200) & np.isfinite(res.severity[:, 0])
    assert set(res.top_fault[before]) == {"F3"} and set(res.second_fault[before]) == {""}
    assert not np.isfinite(res.second_severity[~np.isfinite(res.severity[:, 0])]).any()


def test_with_pairs_the_episodes_are_the_same_in_chunks_and_across_a_saved_state(
        two_fault_run_with_pairs):
    import dataclasses

    from fdi_expert.diagnosis import Diagnoser, load_diagnoser
    from fdi_expert.monitor import Monitor
    dx = load_diagnoser()
    pairs = Diagnoser(dx.model, dataclasses.replace(dx.kb, max_faults=2))
    s, whole = two_fault_run_with_pairs
    t = np.asarray(s["time"])
    data = {k: np.asarray(v) for k, v in s.items() if k != "time"}
    mon = Monitor(pairs)
    ended, ended_f, frames = [], [], []
    for a, b in ((0, 700), (700, 1250), (1250, 1300), (1300, t.size)):
        if a == 1250:                                   # a restart from the saved state
            mon = Monitor.from_state(pairs, mon.state_dict())
        r = mon.update(t[a:b], {k: v[a:b] for k, v in data.items()})
        ended += [e for e in r.episodes if e.end is not None]
        ended_f += [e for e in r.fault_episodes if e.end is not None]
        frames.append(r.to_frame())
    import pandas as pd
    cols = ["severity", "severity_low", "severity_high", "severity_variant", "second_fault",
            "second_severity", "second_severity_low", "second_severity_high",
            "second_severity_variant"]
    pd.testing.assert_frame_equal(pd.concat(frames, ignore_index=True)[cols],
                                  whole.to_frame()[cols])
    assert [e.to_dict() for e in ended + mon.open_episodes()] == [
        e.to_dict() for e in whole.episodes]
    assert [e.to_dict() for e in ended_f + mon.open_fault_episodes()] == [
        e.to_dict() for e in whole.fault_episodes]


def test_with_pairs_the_results_file_gives_the_report_each_faults_episode(
        two_fault_run_with_pairs, tmp_path):
    """The results carry ``fault_groups`` (the groups in an episode on each row): the HTML
    report lists each fault's episode as the monitor did, and ``troubleshoot --results --at``
    inside both starts from a row where both faults show."""
    from fdi_expert.report.html import build_html, read_results, row_at
    _s, res = two_fault_run_with_pairs
    path = tmp_path / "res.csv"
    res.to_frame().to_csv(path, index=False)
    back = read_results(path)
    got = [(e.fault, e.start, e.end) for e in back.result.fault_episodes]
    assert got == [(e.fault, e.start, e.end) for e in res.fault_episodes]
    html = build_html(back)
    assert "Faults within the alarms" in html
    row, alarm = row_at(back, "1300")
    assert alarm is not None and alarm.start < 800
    t = float(back.result.time[row])
    assert t >= 1262
    k = {f: back.result.faults.index(f) for f in ("F1", "F3")}
    assert back.result.p_fault[row, k["F1"]] >= 0.5 and back.result.p_fault[row, k["F3"]] >= 0.5
