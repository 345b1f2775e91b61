"""The shipped real-engines campaign: engines whose physics differ from the paper's model, each
identified from 600 of its own healthy rows, with and without the charge-air channels.

These are the figures the README quotes; the test runs the campaign as a user would
(``fdi-expert evaluate shipped:campaigns/real-engines.yaml``, about 25 s) and checks each one.
"""

from __future__ import annotations

import pytest

from fdi_expert.evaluate import load_campaign, run_campaign
from fdi_expert.resources import shipped


@pytest.fixture(scope="module")
def configs():
    r = run_campaign(load_campaign(shipped("campaigns/real-engines.yaml")))
    got = {(c["truth"], c["charge_air"]) for c in r["configurations"]}
    assert got == {(t, ca) for t in ("physics-a", "physics-b") for ca in (True, False)}
    for c in r["configurations"]:
        assert c["identified"] and c["identification"]["rows"] == 600
    return r["configurations"]


def _name(c):
    return f"{c['truth']} {'with' if c['charge_air'] else 'without'} charge air"


def test_long_healthy_runs_raise_no_false_episode(configs):
    for c in configs:
        assert c["holds"]["points"] == 18 and c["holds"]["hours"] >= 4.5
        assert c["voyage"]["hours"] == 8.0 and c["voyage"]["intake_drift_K"] == 4.0
        for run in ("holds", "voyage"):
            r = c[run]
            assert r["time_in_fault"] <= 0.005, (_name(c), run, r)
            assert r["false_episodes"] == 0, (_name(c), run, r["episodes"])


def test_healthy_snapshots_with_the_intake_air_moved(configs):
    for c in configs:
        limit = 0.01 if c["charge_air"] else 0.02
        for offset, row in c["snapshots"]["per_intake_offset"].items():
            assert row["false_alarm_rate"] <= limit, (_name(c), offset, row)
        assert c["snapshots"]["anomaly_rate_healthy"] <= (0.005 if c["charge_air"] else 0.03)


def test_faulty_snapshots_regression_guard(configs):
    # Below the target (97 % detection): a single snapshot of a 4 % viscosity change
    # or clogging is under 2 sigma of the noise, and a 4 % injector fault is often taken for a
    # drifting thermocouple. These bounds hold today's figures; see docs/evaluation.md.
    for c in configs:
        s = c["snapshots"]
        assert s["detection_rate"] >= 0.65, _name(c)
        assert s["isolation_accuracy"] >= 0.93, _name(c)
        assert s["per_severity"]["0.12"]["detection_rate"] >= 0.8, _name(c)
        for f in ("F1", "F5", "F6"):
            assert s["per_fault"][f]["detection_rate"] >= 0.8, (_name(c), f)
        assert s["sensor_faults"]["flagged_as_engine_fault"] <= 0.10, _name(c)


def test_no_snapshot_detector_reaches_the_target_on_this_campaign(configs):
    # The ideal detector (it knows each snapshot's fault signature; Neyman-Pearson at 1 %
    # false alarms) bounds every single-snapshot detector: ours stays below it, and the bound
    # itself is below the issue's 97 % (F2 and F3 at 4-12 % are within the sensors' noise),
    # while the large faults are detectable by it.
    for c in configs:
        s = c["snapshots"]
        ideal = s["ideal"]
        assert ideal["false_alarm_rate"] == 0.01
        for key in ("perfect_model", "this_model"):
            b = ideal[key]
            assert s["detection_rate"] <= b["detection_rate"], (_name(c), key)
            assert b["detection_rate"] < 0.97, (_name(c), key)
            for f in ("F1", "F4", "F5", "F6"):
                assert b["per_fault"][f] >= 0.98, (_name(c), key, f)
            for f in ("F2", "F3"):
                assert b["per_fault"][f] <= 0.7, (_name(c), key, f)
            # a larger fault is never harder for the ideal detector
            sev = [b["per_severity"][k] for k in ("0.04", "0.08", "0.12")]
            assert sev == sorted(sev), (_name(c), key)
        # a perfect model can only help
        assert ideal["this_model"]["detection_rate"] <= ideal["perfect_model"]["detection_rate"] \
            + 0.005, _name(c)
        for f, row in s["per_fault"].items():
            assert row["detection_rate"] <= ideal["perfect_model"]["per_fault"][f] + 0.05, \
                (_name(c), f)


def test_bench_replay_and_faults_alone(configs):
    for c in configs:
        b = c["bench"]
        assert b["alarm_rows_healthy"] == 0, _name(c)
        soft_clog, rough_clog, small_leak, rough_leak = b["faults"]
        assert soft_clog["found_after_s"] is not None and soft_clog["found_after_s"] <= 300
        assert rough_clog["episode_end_after_s"] is not None
        assert rough_clog["episode_end_after_s"] <= 120, (_name(c), rough_clog)
        assert small_leak["found_after_s"] is not None and small_leak["found_after_s"] <= 300
        assert rough_leak["found_after_s"] is not None and rough_leak["found_after_s"] <= 60
        alone = c["bench_alone"]
        for f in ("F3", "F6", "F1"):
            assert alone[f]["found_after_s"] is not None and alone[f]["found_after_s"] <= 60, \
                (_name(c), f, alone[f])
        drop = alone["power_drop"]
        assert drop["reported_after_s"] is not None and drop["status"] != "normal", _name(c)


def test_unexplained_power_drop_snapshots_are_reported(configs):
    for c in configs:
        u = c["snapshots"]["unexplained"]
        assert u["n"] >= 20 and u["reported"] >= 0.9, (_name(c), u)


def test_monitor_runs_with_faults(configs):
    for c in configs:
        s = c["series"]
        assert s["false_alarm_rate"] == 0.0 and s["alarms_before_onset"] == 0, _name(c)
        for f in ("F1", "F3", "F4", "F5", "F6"):
            assert s["per_fault"][f]["detection_rate"] == 1.0, (_name(c), f)


def test_troubleshooting_sessions_recommended_order_costs_least(configs):
    """Simulated sessions on the flagged snapshots of each engine: the recommended order (next
    best check) confirms the true fault at a lower mean cost than the fixed "check first"
    order, itself below a random order, with as many faults confirmed."""
    for c in configs:
        t = c["troubleshooting"]
        assert t["cases"] == 300 and t["by_kind"]["sensor"] > 0, _name(c)
        p = t["policies"]
        rec, fix, rnd = (p[k]["mean_minutes"] for k in ("recommended", "fixed", "random"))
        assert rec < 0.7 * fix and fix < rnd, (_name(c), rec, fix, rnd)
        assert p["recommended"]["confirmed"] >= 0.8, _name(c)
        assert p["recommended"]["confirmed"] >= p["fixed"]["confirmed"] - 0.03, _name(c)
        assert p["recommended"]["sessions"] == p["fixed"]["sessions"] == 300
