"""Engines nobody tuned on (``unseen-physics``: an engine of other physics drawn per seed),
identified from healthy data of each shape ships keep (1 Hz holds, a logbook, historian means),
with the charge-air channels, at the five seeds of ``campaigns/unseen-engines.yaml``: the
targets of issue #19 at every seed and on the mean over the seeds.

Reduced for the suite: with the charge-air channels only (the shipped campaign has both), the
snapshots and units snapshots smaller, no monitor runs with faults and no troubleshooting; the
holds, the 8 h voyage and the bench replay at the shipped size. Every target is checked for
each shape at every seed and on the mean over the seeds; those today's diagnosis misses are
marked ``xfail(strict=True)`` with the figures measured (issue #19).
"""

from __future__ import annotations

import pytest

from fdi_expert.evaluate import load_campaign, run_campaign

SEEDS = (3, 11, 19, 27, 35)
SHAPES = ("holds", "logbook", "historian")

CAMPAIGN = """\
schema_version: 1
kind: fdi-expert-campaign
name: unseen-engines-reduced
seeds: [3, 11, 19, 27, 35]
truth: unseen-physics
identify: true
kb_from_model: true
charge_air: true
fluctuation: true
identification: {shape: [holds, logbook, historian], rows: 600, hold_s: 60, intake_spread_K: 2}
snapshots:
  healthy: 1000
  per_variant: 3
  severities: [0.08]
  intake_offset_K: [-4, 0, 4]
  per_sensor: 1
  power_drop: 0.05
units: {snapshots: 10}
long_runs:
  holds: {points: 18, hold_s: 900}
  voyage: {duration_s: 28800, intake_drift_K: 4}
  bench: true
"""


XFAIL: dict[str, str] = {
    'holds: snapshots: false alarms <= 1 % (with charge air) at every intake offset':
        '#19: holds: snapshots: false alarms <= 1 % (with charge air) at every intake offset: measured 0.3 %-1.1 % over the seeds (mean 0.4 %); 1 of 5 seeds out of bound',
    'holds: snapshots: power 5 % low alone reported >= 90 %':
        '#19: holds: snapshots: power 5 % low alone reported >= 90 %: measured 0.0 %-95.0 % over the seeds (mean 53.0 %); 4 of 5 seeds out of bound',
    'holds: bench: 1 % leak found within 300 s':
        '#19: holds: bench: 1 % leak found within 300 s: measured 90-106 over the seeds (mean 98), none in 3; 3 of 5 seeds out of bound',
    'holds: bench: F1 alone found within 60 s':
        '#19: holds: bench: F1 alone found within 60 s: measured 47-94 over the seeds (mean 74.2); 4 of 5 seeds out of bound',
    'holds: bench: power 5 % low alone reported':
        '#19: holds: bench: power 5 % low alone reported: measured 17-78 over the seeds (mean 41), none in 1; 1 of 5 seeds out of bound',
    'logbook: snapshots: false alarms <= 1 % (with charge air) at every intake offset':
        '#19: logbook: snapshots: false alarms <= 1 % (with charge air) at every intake offset: measured 0.2 %-2.7 % over the seeds (mean 0.8 %); 1 of 5 seeds out of bound',
    'logbook: snapshots: power 5 % low alone reported >= 90 %':
        '#19: logbook: snapshots: power 5 % low alone reported >= 90 %: measured 85.0 %-100.0 % over the seeds (mean 94.0 %); 1 of 5 seeds out of bound',
    'logbook: bench: soft clog found within 300 s':
        '#19: logbook: bench: soft clog found within 300 s: measured 87-220 over the seeds (mean 131), none in 1; 1 of 5 seeds out of bound',
    'logbook: bench: 1 % leak found within 300 s':
        '#19: logbook: bench: 1 % leak found within 300 s: measured none in 5; 5 of 5 seeds out of bound',
    'logbook: bench: F6 alone found within 60 s':
        '#19: logbook: bench: F6 alone found within 60 s: measured 34-63 over the seeds (mean 53.4); 1 of 5 seeds out of bound',
    'logbook: bench: F1 alone found within 60 s':
        '#19: logbook: bench: F1 alone found within 60 s: measured 153-209 over the seeds (mean 181); 5 of 5 seeds out of bound',
    'historian: snapshots: false alarms <= 1 % (with charge air) at every intake offset':
        '#19: historian: snapshots: false alarms <= 1 % (with charge air) at every intake offset: measured 0.2 %-1.5 % over the seeds (mean 0.6 %); 1 of 5 seeds out of bound',
    'historian: bench: soft clog found within 300 s':
        '#19: historian: bench: soft clog found within 300 s: measured 30-69 over the seeds (mean 51.5), none in 1; 1 of 5 seeds out of bound',
    'historian: bench: 1 % leak found within 300 s':
        '#19: historian: bench: 1 % leak found within 300 s: measured 82-459 over the seeds (mean 332), none in 2; 4 of 5 seeds out of bound',
    'historian: bench: F1 alone found within 60 s':
        '#19: historian: bench: F1 alone found within 60 s: measured 40-74 over the seeds (mean 57.6); 3 of 5 seeds out of bound',
}
"""Targets missed today (issue #19): "<shape>: <bound>" -> the figure measured here."""


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    p = tmp_path_factory.mktemp("campaign") / "unseen-engines-reduced.yaml"
    p.write_text(CAMPAIGN)
    r = run_campaign(load_campaign(p))
    assert {c["shape"] for c in r["configurations"]} == set(SHAPES)
    return r


def _means(node):
    """A summary with each figure replaced by its mean: read like one seed's record."""
    if isinstance(node, dict) and "seeds" in node and "mean" in node:
        return node["mean"]
    if isinstance(node, dict):
        return {k: _means(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_means(v) for v in node]
    return node


def _config(report, shape):
    return next(c for c in report["configurations"] if c["shape"] == shape)


def _within(limit):
    return lambda v: v is not None and v <= limit


BOUNDS = [
    *((f"{run}: time in fault or anomaly <= 0.5 %",
       lambda r, run=run: r[run]["time_in_fault"] + r[run]["time_in_anomaly"],
       lambda v: v <= 0.005) for run in ("holds", "voyage")),
    *((f"{run}: no false episode", lambda r, run=run: r[run]["false_episodes"],
       lambda v: v == 0) for run in ("holds", "voyage")),
    ("snapshots: false alarms <= 1 % (with charge air) at every intake offset",
     lambda r: max(row["false_alarm_rate"] for row in r["snapshots"]["per_intake_offset"]
                   .values()), lambda v: v <= 0.01),
    ("snapshots: power 5 % low alone reported >= 90 %",
     lambda r: r["snapshots"]["unexplained"]["reported"], lambda v: v >= 0.9),
    ("bench: no alarm row in the healthy stretches", lambda r: r["bench"]["alarm_rows_healthy"],
     lambda v: v == 0),
    ("bench: soft clog found within 300 s", lambda r: r["bench"]["faults"][0]["found_after_s"],
     _within(300)),
    ("bench: rough clog's episode ends within 120 s of its removal",
     lambda r: r["bench"]["faults"][1]["episode_end_after_s"], _within(120)),
    ("bench: 1 % leak found within 300 s", lambda r: r["bench"]["faults"][2]["found_after_s"],
     _within(300)),
    ("bench: rough leak found within 60 s", lambda r: r["bench"]["faults"][3]["found_after_s"],
     _within(60)),
    *((f"bench: {f} alone found within 60 s",
       lambda r, f=f: r["bench_alone"][f]["found_after_s"], _within(60))
      for f in ("F3", "F6", "F1")),
    ("bench: power 5 % low alone reported",
     lambda r: r["bench_alone"]["power_drop"]["reported_after_s"], lambda v: v is not None),
    *((f"{what}: rows from 1800 s decided as without it >= 99 %",
       lambda r, k=key: r[k]["rows_equal_after"], lambda v: v >= 0.99)
      for key, what in (("bench_gap", "5 s gap"), ("bench_stop", "60 s stop"))),
    *((f"{what}: rough clog's episode ends within 120 s of its removal",
       lambda r, k=key: r[k]["faults"][1]["episode_end_after_s"], _within(120))
      for key, what in (("bench_gap", "5 s gap"), ("bench_stop", "60 s stop"))),
    *((f"units: {m} never normal", lambda r, m=m: r["units"][m]["not_normal"],
       lambda v: v == 1.0) for m in ("kelvin", "fahrenheit", "offset", "kPa")),
]


def _params():
    out = []
    for shape in SHAPES:
        for bound in BOUNDS:
            key = f"{shape}: {bound[0]}"
            marks = ([pytest.mark.xfail(strict=True, reason=XFAIL[key])] if key in XFAIL
                     else [])
            out.append(pytest.param(shape, bound, id=key, marks=marks))
    return out


def measure(report, shape, figure, ok):
    """``figure`` at every measured seed and on the mean over the seeds: (where, value) of
    those ``ok`` refuses."""
    c = _config(report, shape)
    bad = []
    for s in SEEDS:
        rec = c["per_seed"][str(s)]
        if rec.get("failed"):
            continue
        v = figure(rec)
        if not ok(v):
            bad.append((f"seed {s}", v))
    v = figure(_means(c["summary"]))
    if not ok(v):
        bad.append(("mean", v))
    return bad


@pytest.mark.parametrize(("shape", "bound"), _params())
def test_target_at_every_seed_and_on_the_mean(report, shape, bound):
    name, figure, ok = bound
    bad = measure(report, shape, figure, ok)
    assert not bad, (shape, name, bad)


def test_each_seed_is_another_engine_identified_from_each_shape(report):
    for shape in SHAPES:
        c = _config(report, shape)
        assert c["seeds"] == list(SEEDS)
        assert len(set(c["engines"])) == 5 and all(e.startswith("unseen-physics-")
                                                   for e in c["engines"])
        for s in SEEDS:
            rec = c["per_seed"][str(s)]
            if rec.get("failed"):
                continue
            ident = rec["identification"]
            assert ident["shape"] == shape and ident["data_rows"] == 600
            assert ident["row_period_s"] == {"holds": 1.0, "logbook": 600.0,
                                             "historian": 60.0}[shape]
            assert rec["holds"]["hours"] >= 4.5 and rec["voyage"]["hours"] == 8.0
    # the same engine at a seed whatever the shape
    assert _config(report, "holds")["engines"] == _config(report, "logbook")["engines"]


IDENTIFY_XFAIL: dict[str, str] = {}
"""Shapes whose identification fails at some seed today (none on this campaign)."""


@pytest.mark.parametrize("shape", [
    pytest.param(s, marks=[pytest.mark.xfail(strict=True, reason=IDENTIFY_XFAIL[s])]
                 if s in IDENTIFY_XFAIL else []) for s in SHAPES])
def test_identification_succeeds_at_every_seed(report, shape):
    c = _config(report, shape)
    assert not c["failed"], (shape, c["failed"])
