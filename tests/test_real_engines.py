"""The real-engines campaign, reduced for the suite: engines whose physics differ from the
paper's model, their temperatures wandering as a ship's do, each identified from 600 of its own
healthy rows, with and without the charge-air channels, at the five seeds of
``campaigns/real-engines.yaml``.

The reduced campaign keeps everything the bounds below read at the shipped size (identification,
snapshots, holds, the 8 h voyage, the bench replay) and makes fewer monitor runs with faults
(one per fault and severity), troubleshooting cases (100) and units snapshots (10). Every bound
(:data:`BOUNDS`: the regression guards of the single-seed campaign before issue #19, and the
targets of #19) is checked at every seed of every configuration and on the mean over the seeds.
The bounds that today's data break are marked ``xfail(strict=True)`` (:data:`XFAIL`) with the
figure measured: the mark comes off when the diagnosis meets them again.
"""

from __future__ import annotations

import pytest

from fdi_expert.evaluate import load_campaign, run_campaign

SEEDS = (3, 11, 19, 27, 35)

CAMPAIGN = """\
schema_version: 1
kind: fdi-expert-campaign
name: real-engines-reduced
seeds: [3, 11, 19, 27, 35]
truth: [physics-a, physics-b]
identify: true
kb_from_model: true
charge_air: [true, false]
fluctuation: true
identification: {shape: holds, rows: 600, hold_s: 60, intake_spread_K: 2}
snapshots:
  healthy: 1000
  per_variant: 10
  severities: [0.04, 0.08, 0.12]
  intake_offset_K: [-4, 0, 4]
  faulty_offsets: true
  sensor_drift_K: [20, 40]
  per_sensor: 5
  power_drop: 0.05
units: {snapshots: 10}
series: {runs_per_fault: 1, duration_s: 900, onset_s: 300, severities: [0.04, 0.08]}
long_runs:
  holds: {points: 18, hold_s: 900}
  voyage: {duration_s: 28800, intake_drift_K: 4}
  bench: true
troubleshooting: {cases: 100, outcomes: physics}
"""


XFAIL: dict[str, str] = {
    'snapshots: false alarms <= 1 % with charge air, 2 % without, at every intake offset':
        '#19: snapshots: false alarms <= 1 % with charge air, 2 % without, at every intake offset: measured 0.1 %-3.8 % over the seeds (means 0.4 %-1.4 %); 2 of 20 seed runs out of bound (e.g. physics-a without charge air, seed 19 0.022; physics-b without charge air, seed 35 0.038)',
    'snapshots: detection >= 65 %':
        '#19: snapshots: detection >= 65 %: measured 58.6 %-67.0 % over the seeds (means 62.7 %-65.3 %); 11 of 20 seed runs out of bound (e.g. physics-a with charge air, seed 3 0.638; physics-a with charge air, seed 19 0.646; physics-a with charge air, seed 35 0.597)',
    'snapshots: F1 detection >= 80 %':
        '#19: snapshots: F1 detection >= 80 %: measured 72.2 %-79.4 % over the seeds (means 74.7 %-77.2 %); 20 of 20 seed runs out of bound (e.g. physics-a with charge air, seed 3 0.756; physics-a with charge air, seed 11 0.756; physics-a with charge air, seed 19 0.753)',
    'snapshots: F5 detection >= 80 %':
        '#19: snapshots: F5 detection >= 80 %: measured 73.3 %-96.7 % over the seeds (means 83.3 %-88.0 %); 3 of 20 seed runs out of bound (e.g. physics-a without charge air, seed 35 0.767; physics-b with charge air, seed 35 0.733; physics-b without charge air, seed 35 0.767)',
    'snapshots: F6 detection >= 80 %':
        '#19: snapshots: F6 detection >= 80 %: measured 76.7 %-90.0 % over the seeds (means 82.7 %-85.3 %); 1 of 20 seed runs out of bound (e.g. physics-a without charge air, seed 35 0.767)',
    'snapshots: power 5 % low alone reported >= 90 %':
        '#19: snapshots: power 5 % low alone reported >= 90 %: measured 0.0 %-96.7 % over the seeds (means 40.0 %-82.7 %); 15 of 20 seed runs out of bound (e.g. physics-a with charge air, seed 11 0.833; physics-a with charge air, seed 19 0.667; physics-a with charge air, seed 35 0.7)',
    'ideal detector: F1 and F4-F6 at least 98 %':
        '#19: ideal detector: F1 and F4-F6 at least 98 %: measured 0.977-0.996 over the seeds (means 0.986-0.992); 1 of 20 seed runs out of bound (e.g. physics-b with charge air, seed 35 0.977)',
    'snapshots: no fault detected more than 5 points above the ideal detector':
        '#19: snapshots: no fault detected more than 5 points above the ideal detector: measured -0.162-0.051 over the seeds (means -0.117--0.0798); 2 of 20 seed runs out of bound (e.g. physics-a with charge air, seed 27 0.051; physics-a without charge air, seed 27 0.051)',
    'bench: soft clog found within 300 s':
        '#19: bench: soft clog found within 300 s: measured 57-442 over the seeds (means 98.8-175); 2 of 20 seed runs out of bound (e.g. physics-a with charge air, seed 3 415; physics-a without charge air, seed 3 442)',
    'bench: 1 % leak found within 300 s':
        '#19: bench: 1 % leak found within 300 s: measured 88-270 over the seeds (means 89.5-270, 1 mean(s) none), none in 16; 16 of 20 seed runs out of bound (e.g. physics-a with charge air, seed 3 None; physics-a with charge air, seed 11 None; physics-a with charge air, seed 27 None)',
    'bench: F6 alone found within 60 s':
        '#19: bench: F6 alone found within 60 s: measured 14-70 over the seeds (means 22-40.4); 1 of 20 seed runs out of bound (e.g. physics-a without charge air, seed 11 70)',
    'bench: F1 alone found within 60 s':
        '#19: bench: F1 alone found within 60 s: measured 44-351 over the seeds (means 73.6-155); 18 of 20 seed runs out of bound (e.g. physics-a with charge air, seed 3 80; physics-a with charge air, seed 11 76; physics-a with charge air, seed 19 76)',
    'bench: power 5 % low alone reported, not normal at the end':
        '#19: bench: power 5 % low alone reported, not normal at the end: measured 3 false of 20; 3 of 20 seed runs out of bound (e.g. physics-a without charge air, seed 11 false; physics-a without charge air, seed 35 false; physics-b without charge air, seed 27 false)',
    'monitor runs: F1, F3-F6 always detected':
        '#19: monitor runs: F1, F3-F6 always detected: measured 0.5-1 over the seeds (means 0.7-0.9); 7 of 20 seed runs out of bound (e.g. physics-a with charge air, seed 11 0.5; physics-a with charge air, seed 19 0.5; physics-a without charge air, seed 11 0.5)',
    'troubleshooting: recommended order confirms >= 80 %':
        '#19: troubleshooting: recommended order confirms >= 80 %: measured 76.0 %-87.0 % over the seeds (means 80.2 %-83.2 %); 4 of 20 seed runs out of bound (e.g. physics-a with charge air, seed 3 0.79; physics-a without charge air, seed 19 0.76; physics-a without charge air, seed 27 0.79)',
    'troubleshooting: recommended confirms at most 3 points less than the fixed order':
        '#19: troubleshooting: recommended confirms at most 3 points less than the fixed order: measured -0.04-0.01 over the seeds (means -0.008-0.004); 1 of 20 seed runs out of bound (e.g. physics-b without charge air, seed 19 -0.04)',
}
"""Bounds today's data break (issue #19): bound id -> the figure measured on this campaign
("seed runs": the 5 seeds of the 4 configurations that were identified)."""


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    p = tmp_path_factory.mktemp("campaign") / "real-engines-reduced.yaml"
    p.write_text(CAMPAIGN)
    r = run_campaign(load_campaign(p))
    got = {(c["truth"], c["charge_air"]) for c in r["configurations"]}
    assert got == {(t, ca) for t in ("physics-a", "physics-b") for ca in (True, False)}
    for c in r["configurations"]:
        assert c["seeds"] == list(SEEDS)
    return r


def _name(c, seed=None):
    return (f"{c['truth']} {'with' if c['charge_air'] else 'without'} charge air"
            + (f", seed {seed}" if seed is not None else ", mean"))


def _records(report):
    """(configuration, seed, record) of every seed that was measured (an identification that
    failed on a seed's data is test_identification_at_every_seed's finding)."""
    return [(c, s, c["per_seed"][str(s)]) for c in report["configurations"] for s in SEEDS
            if not c["per_seed"][str(s)].get("failed")]


def _means(node):
    """A summary with each figure replaced by its mean: read like one seed's record."""
    if isinstance(node, dict) and "seeds" in node and "mean" in node:
        return node["mean"]
    if isinstance(node, dict):
        return {k: _means(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_means(v) for v in node]
    return node


def _found_within(limit):
    return lambda v, c: v is not None and v <= limit


def _ca(with_ca, without_ca):
    """A bound that depends on the charge-air setting: at most ``with_ca`` / ``without_ca``."""
    return lambda v, c: v <= (with_ca if c["charge_air"] else without_ca)


def _offsets_max(r, key):
    return max(row[key] for k, row in r["snapshots"]["per_intake_offset"].items())


def _ratio(r):
    p = r["troubleshooting"]["policies"]
    return p["recommended"]["mean_minutes"] / p["fixed"]["mean_minutes"]


BOUNDS = [
    # long healthy monitor runs: at most 0.5 % of the time in fault, no episode (the targets
    # also count the time in anomaly)
    ("holds: time in fault <= 0.5 %", lambda r: r["holds"]["time_in_fault"],
     lambda v, c: v <= 0.005),
    ("holds: time in fault or anomaly <= 0.5 %",
     lambda r: r["holds"]["time_in_fault"] + r["holds"]["time_in_anomaly"],
     lambda v, c: v <= 0.005),
    ("holds: no false episode", lambda r: r["holds"]["false_episodes"], lambda v, c: v == 0),
    ("voyage: time in fault <= 0.5 %", lambda r: r["voyage"]["time_in_fault"],
     lambda v, c: v <= 0.005),
    ("voyage: time in fault or anomaly <= 0.5 %",
     lambda r: r["voyage"]["time_in_fault"] + r["voyage"]["time_in_anomaly"],
     lambda v, c: v <= 0.005),
    ("voyage: no false episode", lambda r: r["voyage"]["false_episodes"], lambda v, c: v == 0),
    # healthy snapshots, the intake air at -4, 0 and +4 K from identification
    ("snapshots: false alarms <= 1 % with charge air, 2 % without, at every intake offset",
     lambda r: _offsets_max(r, "false_alarm_rate"), _ca(0.01, 0.02)),
    ("snapshots: healthy reported as anomaly <= 0.5 % with charge air, 3 % without",
     lambda r: r["snapshots"]["anomaly_rate_healthy"], _ca(0.005, 0.03)),
    # faulty snapshots: regression guards below the 97 % (docs/evaluation.md)
    ("snapshots: detection >= 65 %", lambda r: r["snapshots"]["detection_rate"],
     lambda v, c: v >= 0.65),
    ("snapshots: isolation >= 93 %", lambda r: r["snapshots"]["isolation_accuracy"],
     lambda v, c: v >= 0.93),
    ("snapshots: detection at 12 % >= 80 %",
     lambda r: r["snapshots"]["per_severity"]["0.12"]["detection_rate"], lambda v, c: v >= 0.8),
    *((f"snapshots: {f} detection >= 80 %",
       lambda r, f=f: r["snapshots"]["per_fault"][f]["detection_rate"], lambda v, c: v >= 0.8)
      for f in ("F1", "F5", "F6")),
    ("snapshots: thermocouple drifts flagged as an engine fault <= 10 %",
     lambda r: r["snapshots"]["sensor_faults"]["flagged_as_engine_fault"],
     lambda v, c: v <= 0.10),
    ("snapshots: power 5 % low alone reported >= 90 %",
     lambda r: r["snapshots"]["unexplained"]["reported"], lambda v, c: v >= 0.9),
    # the ideal detector (it knows each snapshot's fault signature; Neyman-Pearson at 1 % false
    # alarms) bounds every single-snapshot detector: ours stays below it, and the bound itself
    # is below the issue's 97 % (F2 and F3 at 4-12 % are within the sensors' noise), while the
    # large faults are detectable by it
    ("ideal detector: ours at most its detection",
     lambda r: max(r["snapshots"]["detection_rate"] - r["snapshots"]["ideal"][k]
                   ["detection_rate"] for k in ("perfect_model", "this_model")),
     lambda v, c: v <= 0.0),
    ("ideal detector: below the 97 % target",
     lambda r: max(r["snapshots"]["ideal"][k]["detection_rate"]
                   for k in ("perfect_model", "this_model")), lambda v, c: v < 0.97),
    ("ideal detector: F1 and F4-F6 at least 98 %",
     lambda r: min(r["snapshots"]["ideal"][k]["per_fault"][f]
                   for k in ("perfect_model", "this_model") for f in ("F1", "F4", "F5", "F6")),
     lambda v, c: v >= 0.98),
    ("ideal detector: a larger fault is never harder",
     lambda r: all([b["per_severity"][k] for k in ("0.04", "0.08", "0.12")]
                   == sorted(b["per_severity"][k] for k in ("0.04", "0.08", "0.12"))
                   for b in (r["snapshots"]["ideal"]["perfect_model"],
                             r["snapshots"]["ideal"]["this_model"])), lambda v, c: bool(v)),
    ("ideal detector: a perfect model can only help",
     lambda r: r["snapshots"]["ideal"]["this_model"]["detection_rate"]
     - r["snapshots"]["ideal"]["perfect_model"]["detection_rate"], lambda v, c: v <= 0.005),
    ("snapshots: no fault detected more than 5 points above the ideal detector",
     lambda r: max(row["detection_rate"] - r["snapshots"]["ideal"]["perfect_model"]
                   ["per_fault"][f] for f, row in r["snapshots"]["per_fault"].items()),
     lambda v, c: v <= 0.05),
    ("ideal detector: F2 and F3 at most 70 % (within the sensors' noise)",
     lambda r: max(r["snapshots"]["ideal"][k]["per_fault"][f]
                   for k in ("perfect_model", "this_model") for f in ("F2", "F3")),
     lambda v, c: v <= 0.7),
    # the bench replay, its faults alone, a gap and a stop during the rough clog
    ("bench: no alarm row in the healthy stretches",
     lambda r: r["bench"]["alarm_rows_healthy"], lambda v, c: v == 0),
    ("bench: soft clog found within 300 s", lambda r: r["bench"]["faults"][0]["found_after_s"],
     _found_within(300)),
    ("bench: rough clog's episode ends within 120 s of its removal",
     lambda r: r["bench"]["faults"][1]["episode_end_after_s"], _found_within(120)),
    ("bench: 1 % leak found within 300 s", lambda r: r["bench"]["faults"][2]["found_after_s"],
     _found_within(300)),
    ("bench: rough leak found within 60 s", lambda r: r["bench"]["faults"][3]["found_after_s"],
     _found_within(60)),
    *((f"bench: {f} alone found within 60 s",
       lambda r, f=f: r["bench_alone"][f]["found_after_s"], _found_within(60))
      for f in ("F3", "F6", "F1")),
    ("bench: power 5 % low alone reported, not normal at the end",
     lambda r: (r["bench_alone"]["power_drop"]["reported_after_s"] is not None
                and r["bench_alone"]["power_drop"]["status"] != "normal")
     if isinstance(r["bench_alone"]["power_drop"]["status"], str)
     else r["bench_alone"]["power_drop"]["reported_after_s"] is not None,
     lambda v, c: bool(v)),
    *((f"{what}: rows from 1800 s decided as without it >= 99 %",
       lambda r, k=key: r[k]["rows_equal_after"], lambda v, c: v >= 0.99)
      for key, what in (("bench_gap", "5 s gap"), ("bench_stop", "60 s stop"))),
    *((f"{what}: rough clog's episode ends within 120 s of its removal",
       lambda r, k=key: r[k]["faults"][1]["episode_end_after_s"], _found_within(120))
      for key, what in (("bench_gap", "5 s gap"), ("bench_stop", "60 s stop"))),
    # snapshots in wrong units are never normal
    *((f"units: {m} never normal", lambda r, m=m: r["units"][m]["not_normal"],
       lambda v, c: v == 1.0) for m in ("kelvin", "fahrenheit", "offset", "kPa")),
    # monitor runs with faults
    ("monitor runs: no healthy run with a fault row", lambda r: r["series"]["false_alarm_rate"],
     lambda v, c: v == 0.0),
    ("monitor runs: no fault row before the onset", lambda r: r["series"]["alarms_before_onset"],
     lambda v, c: v == 0),
    ("monitor runs: F1, F3-F6 always detected",
     lambda r: min(r["series"]["per_fault"][f]["detection_rate"]
                   for f in ("F1", "F3", "F4", "F5", "F6")), lambda v, c: v == 1.0),
    # troubleshooting sessions, the checks the physics decides read from the engine
    ("troubleshooting: recommended order < 0.7 x the fixed order's minutes", _ratio,
     lambda v, c: v < 0.7),
    ("troubleshooting: fixed order cheaper than a random one",
     lambda r: r["troubleshooting"]["policies"]["fixed"]["mean_minutes"]
     - r["troubleshooting"]["policies"]["random"]["mean_minutes"], lambda v, c: v < 0),
    ("troubleshooting: recommended order confirms >= 80 %",
     lambda r: r["troubleshooting"]["policies"]["recommended"]["confirmed"],
     lambda v, c: v >= 0.8),
    ("troubleshooting: recommended confirms at most 3 points less than the fixed order",
     lambda r: r["troubleshooting"]["policies"]["recommended"]["confirmed"]
     - r["troubleshooting"]["policies"]["fixed"]["confirmed"],
     lambda v, c: v >= -0.03 - 1e-9),     # exactly 3 points is within (float rounding)
]


def _params():
    out = []
    for bound in BOUNDS:
        marks = ([pytest.mark.xfail(strict=True, reason=XFAIL[bound[0]])]
                 if bound[0] in XFAIL else [])
        out.append(pytest.param(bound, id=bound[0], marks=marks))
    return out


def measure(report, figure, ok):
    """``figure`` at every seed of every configuration, and on the mean over the seeds
    (``figure`` of the summary's means): (where, value) of those ``ok`` refuses."""
    bad = []
    for c, s, rec in _records(report):
        v = figure(rec)
        if not ok(v, c):
            bad.append((_name(c, s), v))
    for c in report["configurations"]:
        v = figure(_means(c["summary"]))
        if not ok(v, c):
            bad.append((_name(c), v))
    return bad


@pytest.mark.parametrize("bound", _params())
def test_bound_at_every_seed_and_on_the_mean(report, bound):
    name, figure, ok = bound
    bad = measure(report, figure, ok)
    assert not bad, (name, bad)


def test_identification_at_every_seed(report):
    failed = [(_name(c), c["failed"]) for c in report["configurations"] if c["failed"]]
    for c, s, rec in _records(report):
        assert rec["identified"] and rec["identification"]["rows"] == 600, _name(c, s)
        assert rec["identification"]["shape"] == "holds"
    assert not failed, failed


def test_the_campaign_measures_what_the_bounds_read(report):
    for c, s, rec in _records(report):
        assert rec["holds"]["points"] == 18 and rec["holds"]["hours"] >= 4.5, _name(c, s)
        assert rec["voyage"]["hours"] == 8.0 and rec["voyage"]["intake_drift_K"] == 4.0
        for off in ("-4", "+4"):            # faulty snapshots away from identification
            row = rec["snapshots"]["per_intake_offset"][off]
            assert row["faulty"] == rec["snapshots"]["faulty"] and \
                0.0 <= row["detection_rate"] <= 1.0, (_name(c, s), off)
        u = rec["snapshots"]["unexplained"]
        assert u["n"] >= 20
        t = rec["troubleshooting"]
        assert t["cases"] == 100 and t["by_kind"]["sensor"] > 0 and t["outcomes"] == "physics"
        q = t["policies"]
        assert q["recommended"]["sessions"] == q["fixed"]["sessions"] == 100
        for key in ("bench_gap", "bench_stop"):
            assert rec[key]["rows_compared"] > 1900 and rec[key]["compared_from_s"] == 1800
        assert rec["snapshots"]["ideal"]["false_alarm_rate"] == 0.01
