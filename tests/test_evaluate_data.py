"""The campaign machinery of issue #19: figures over seeds, the shapes of identification data,
engines nobody tuned on, gaps and stops, units mistakes, checks the physics decides."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from fdi_expert.errors import ScenarioError
from fdi_expert.evaluate import load_campaign, run_campaign
from fdi_expert.evaluate.campaign import CALIBRATION_SEEDS, IdentificationPlan, UnitsPlan
from fdi_expert.evaluate.checks import decided_outcomes
from fdi_expert.evaluate.engines import PhysicsTruth, truth_engine
from fdi_expert.evaluate.physics import (
    ENGINES,
    PHYSICS_A,
    PHYSICS_B,
    UNSEEN_RANGES,
    unseen_physics,
)
from fdi_expert.evaluate.runs import (
    STOP,
    bench_run,
    identification_data,
    units_data,
    without_rows,
    wrong_units,
)
from fdi_expert.evaluate.scoring import score_units
from fdi_expert.faults import FaultSpec
from fdi_expert.model import load_default_model

HEAD = "schema_version: 1\nkind: fdi-expert-campaign\n"


def _campaign(tmp_path, body):
    p = tmp_path / "c.yaml"
    p.write_text(HEAD + body)
    return p


@pytest.fixture(scope="module")
def truth():
    return truth_engine("unseen-physics", load_default_model(), seed=11)


# -- seeds --------------------------------------------------------------------------------------

@pytest.mark.parametrize(("body", "match"), [
    ("seed: 3\nseeds: [3, 4]\nsnapshots: {healthy: 10}\n", r"seeds: give seed \(one\) or seeds"),
    ("seeds: [3, 3]\nsnapshots: {healthy: 10}\n", r"seeds: a seed is repeated"),
    ("seeds: []\nsnapshots: {healthy: 10}\n", r"seeds: expected a list of at least 1"),
    ("seeds: [-1]\nsnapshots: {healthy: 10}\n", r"seeds\[0\]: -1 is not allowed"),
    ("identify: true\nidentification: {shape: diary}\nsnapshots: {healthy: 10}\n",
     r"identification\.shape: expected one of holds, logbook, historian"),
    ("identification: {shape: logbook}\nsnapshots: {healthy: 10}\n",
     r"'shape' needs identify: true"),
    ("fluctuation: 1\nsnapshots: {healthy: 10}\n", r"fluctuation: expected true or false"),
    ("units: {mistakes: [rankine]}\n", r"units\.mistakes\[0\]: expected one of kelvin"),
    ("series: {profiles: [hold, hold]}\n", r"series\.profiles: a name is repeated"),
    ("troubleshooting: {cases: 3}\nsnapshots: {healthy: 10}\n"
     "series: {}\nlong_runs: {bench: maybe}\n", r"long_runs\.bench: expected true or false"),
])
def test_new_keys_are_validated(tmp_path, body, match):
    with pytest.raises(ScenarioError, match=match):
        load_campaign(_campaign(tmp_path, body))


def test_seed_or_seeds_and_the_keys_read(tmp_path):
    one = load_campaign(_campaign(tmp_path, "seed: 7\nunits: {}\n"))
    assert one.seeds == (7,) and one.seed == 7 and one.units == UnitsPlan()
    many = load_campaign(_campaign(tmp_path, "seeds: [3, 11]\nidentify: true\n"
                                             "identification: {shape: [logbook, historian]}\n"
                                             "series: {profiles: [manoeuvre], "
                                             "intake_offset_K: [0, 4]}\n"))
    assert many.seeds == (3, 11) and many.shapes == ("logbook", "historian")
    assert many.series is not None and many.series.profiles == ("manoeuvre",)
    assert many.fluctuation and not many.calibration_overlap()
    assert load_campaign(_campaign(tmp_path, "seeds: [1, 2]\nunits: {}\n")
                         ).calibration_overlap() == (1,) == CALIBRATION_SEEDS


def test_every_figure_over_seeds_text_json_and_compare(run_cli, tmp_path):
    p = _campaign(tmp_path, "name: s\nseeds: [1, 4]\n"
                            "snapshots: {healthy: 200, per_variant: 2, severities: [0.05], "
                            "per_sensor: 0}\nunits: {snapshots: 3, mistakes: [kelvin]}\n")
    code, out, err = run_cli("evaluate", p, "--format", "json")
    assert code == 0, err
    assert "note: seed(s) 1 of this campaign are the ones" in err      # the calibration seed
    r = json.loads(out)
    assert r["seeds"] == [1, 4] and r["calibration"]["overlap"] == [1]
    cfg = r["configurations"][0]
    assert set(cfg["per_seed"]) == {"1", "4"} and cfg["seeds"] == [1, 4]
    runs = [cfg["per_seed"][s]["snapshots"]["detection_rate"] for s in ("1", "4")]
    leaf = cfg["summary"]["snapshots"]["detection_rate"]
    assert leaf == {"mean": pytest.approx(np.mean(runs)), "min": min(runs), "max": max(runs),
                    "seeds": [1, 4]}
    assert cfg["summary"]["units"]["kelvin"]["n"]["mean"] == 3
    code, text, err = run_cli("evaluate", p)
    assert code == 0, err
    assert "(seeds 1, 4;" in text and "over 2 seeds)" in text
    kb = (tmp_path / "kb.yaml")
    from fdi_expert.resources import shipped
    kb.write_text(shipped("knowledge/injection.yaml").read_text(encoding="utf-8")
                  .replace("false_alarm:\n  default: 0.0005", "false_alarm:\n  default: 0.05"))
    code, text, err = run_cli("evaluate", p, "--compare", kb)
    assert code == 0, err
    line = next(x for x in text.splitlines() if x.strip().startswith("false alarms"))
    assert "over 2 seeds" in line and ("(-" in line or "(+" in line), line


# -- engines nobody tuned on --------------------------------------------------------------------

def test_unseen_physics_is_another_engine_at_each_seed_within_the_ranges():
    a, b = unseen_physics(3), unseen_physics(11)
    assert a.p != b.p and unseen_physics(3).p == a.p           # seeded
    for eng in (a, b):
        p = eng.p
        for key in ("LHV", "rho", "mu", "q_max", "x0", "x_s", "boost_k", "cooler_eff",
                    "eta_0", "slip", "filter_lam", "filter_quad", "valve_k"):
            lo, hi = UNSEEN_RANGES[key]
            assert lo <= getattr(p, key) <= hi, key
        assert all(UNSEEN_RANGES["tau"][0] <= t <= UNSEEN_RANGES["tau"][1] for t in p.tau)
        assert p.wander is not None
    # the ranges span physics-a's and physics-b's constants, and more
    for key in ("LHV", "rho", "mu", "q_max", "x0", "x_s", "pump_loss", "boost_rated", "boost_k",
                "boost_j", "cooler_eff", "eta_0", "lambda_c", "aux_kW", "slip", "filter_lam",
                "filter_quad", "valve_open", "valve_k", "valve_orifice"):
        lo, hi = UNSEEN_RANGES[key]
        va, vb = getattr(PHYSICS_A, key), getattr(PHYSICS_B, key)
        assert lo < min(va, vb) and max(va, vb) < hi, key
    t = truth_engine("unseen-physics", load_default_model(), seed=3)
    assert isinstance(t, PhysicsTruth) and t.name == "unseen-physics-3"
    calm = truth_engine("physics-a", load_default_model(), seed=3, fluctuation=False)
    assert isinstance(calm, PhysicsTruth) and calm.engine.p.wander is None


# -- identification data of three shapes --------------------------------------------------------

def test_three_shapes_of_healthy_identification_data(truth):
    plan = IdentificationPlan(rows=600, hold_s=60, intake_spread_K=2.0)
    holds = identification_data(truth, plan, np.random.default_rng(1), shape="holds")
    assert holds["time"].size == 600 and np.all(np.diff(holds["time"]) == 1.0)
    assert np.unique(holds["rack_position"].round(0)).size < 100          # holds of 60 rows

    log = identification_data(truth, plan, np.random.default_rng(1), shape="logbook")
    assert log["time"].size == 600 and np.all(np.diff(log["time"]) == 600.0)
    true_speed = np.random.default_rng(1).uniform(850.0, 1850.0, 600)
    assert np.unique(true_speed.round(6)).size == 600                     # a new point each row
    # settled: no thermocouple lag (the same draws without lag give the same rows)
    from fdi_expert.evaluate.runs import _logged_conditions
    rng = np.random.default_rng(1)
    n = rng.uniform(850.0, 1850.0, 600)
    x = np.clip(truth.propeller_rack(n) * rng.uniform(0.88, 1.12, 600), 5.0, 100.0)
    again = truth.measure(time=log["time"], speed=n, rack=x, faults=(), rng=rng, lag=False,
                          conditions=_logged_conditions(log["time"], 2.0))
    assert np.allclose(again["exhaust_temp_cyl1"], log["exhaust_temp_cyl1"])

    hist = identification_data(truth, plan, np.random.default_rng(1), shape="historian")
    assert hist["time"].size == 600 and np.all(np.diff(hist["time"]) == 60.0)
    # each row the mean of 60 one-second samples: the speed sensor's noise shrinks by sqrt(60)
    steady = np.abs(np.diff(hist["engine_speed"])) < 5.0
    assert np.std(np.diff(hist["engine_speed"])[steady]) < 2.0 * np.sqrt(2.0 / 60.0) * 1.5
    assert hist["time"][-1] >= 600 * 60 - 60                             # 40 holds of 15 min


# -- gaps and stops -----------------------------------------------------------------------------

def test_a_stop_and_a_gap_keep_the_noise_draws_of_the_run_without(truth):
    t, d = bench_run(truth, np.random.default_rng(5))
    ts, ds = bench_run(truth, np.random.default_rng(5), stop=STOP)
    still = (t >= 1700) & (t < 1760)
    assert np.all(ds["engine_speed"][still] == 0.0) and np.all(ds["rack_position"][still] == 0)
    assert np.all(np.abs(ds["engine_power"][still]) < 3.0)               # 0 kW and its noise
    assert np.all(np.abs(ds["pump_inlet_pressure"][still]) < 0.1)
    before = t < 1700
    for ch in d:
        assert np.array_equal(d[ch][before], ds[ch][before]), ch          # the same draws
    late = t >= 1760 + 300
    assert np.array_equal(d["pump_inlet_pressure"][late], ds["pump_inlet_pressure"][late])
    # the thermocouples cool through their lags towards the engine room and reheat
    ch = "exhaust_temp_cyl1"
    assert ds[ch][1759] < d[ch][1759] - 150.0
    assert np.allclose(d[ch][late], ds[ch][late], atol=0.01)
    tg, dg = without_rows(t, d, (1700.0, 5.0))
    assert tg.size == t.size - 5 and 1699.0 in tg and 1705.0 in tg and 1702.0 not in tg


# -- units mistakes -----------------------------------------------------------------------------

def test_units_mistakes_and_how_they_are_scored(truth):
    data = {"exhaust_temp_cyl1": np.array([400.0]), "fuel_filter_inlet_pressure": np.array([1.8]),
            "engine_speed": np.array([1500.0]), "charge_air_temp": np.array([40.0])}
    assert wrong_units(data, "kelvin")["exhaust_temp_cyl1"][0] == pytest.approx(673.15)
    assert wrong_units(data, "fahrenheit")["exhaust_temp_cyl1"][0] == pytest.approx(752.0)
    assert wrong_units(data, "offset")["charge_air_temp"][0] == pytest.approx(-110.0)
    kpa = wrong_units(data, "kPa")
    assert kpa["fuel_filter_inlet_pressure"][0] == pytest.approx(180.0)
    assert kpa["exhaust_temp_cyl1"][0] == 400.0 and kpa["engine_speed"][0] == 1500.0
    cases = units_data(truth, UnitsPlan(snapshots=4), np.random.default_rng(2))
    assert [m for m, _ in cases] == ["kelvin", "fahrenheit", "offset", "kPa"]
    assert all(len(d["engine_speed"]) == 4 for _, d in cases)

    class Stub:                # a diagnosis that names kelvin, and one without the field
        def __init__(self, units):
            self.units = units

        def diagnose(self, m):
            if self.units is None:
                return SimpleNamespace(status="normal")
            return SimpleNamespace(status="anomaly", units=(
                SimpleNamespace(mistake="kelvin", channels=("exhaust_temp_cyl1",)),))

    named = score_units(Stub(()), cases)                      # type: ignore[arg-type]
    assert named["kelvin"]["named"] == 1.0 and named["kPa"]["named"] == 0.0
    assert named["kelvin"]["not_normal"] == 1.0
    before = score_units(Stub(None), cases)                   # type: ignore[arg-type]
    assert before["kelvin"]["named"] == 0.0 and before["kelvin"]["not_normal"] == 0.0


# -- troubleshooting outcomes from the physics --------------------------------------------------

def test_checks_the_physics_decides():
    ids = {"filter_dp_reading", "leak_inspection", "lift_pump_delivery",
           *(f"injector_pop_test_cyl{k}" for k in range(1, 7))}

    def many(spec, sev, dp, dp0, n=2000):
        return [decided_outcomes(spec, sev, filter_dp_bar=dp, clean_filter_dp_bar=dp0,
                                 checks=ids, rng=np.random.default_rng([9, i]))
                for i in range(n)]

    def share(rows, cid, outcome):
        return np.mean([r[cid] == outcome for r in rows])

    # a clog that doubles a 0.2 bar differential pressure reads high; a 12 % one does not
    assert share(many(FaultSpec("F3"), 0.3, 0.55, 0.2), "filter_dp_reading", "high") > 0.99
    assert share(many(FaultSpec("F3"), 0.12, 0.33, 0.2), "filter_dp_reading", "high") < 0.01
    assert share(many(None, 0.0, 0.79, 0.6), "filter_dp_reading", "high") > 0.3   # near 0.8
    inj = many(FaultSpec("F1", cylinder=3, direction="decrease"), 0.05, 0.2, 0.2)
    assert 0.93 < share(inj, "injector_pop_test_cyl3", "fails") < 0.97
    assert share(inj, "injector_pop_test_cyl1", "fails") < 0.04
    small = many(FaultSpec("F1", cylinder=3, direction="decrease"), 0.02, 0.2, 0.2)
    assert share(small, "injector_pop_test_cyl3", "fails") < 0.04           # within 3 %
    assert share(many(FaultSpec("F4"), 0.08, 0.2, 0.2), "lift_pump_delivery", "low") > 0.85
    assert share(many(FaultSpec("F5"), 0.08, 0.2, 0.2), "lift_pump_delivery", "low") < 0.02
    assert 0.82 < share(many(FaultSpec("F6"), 0.04, 0.2, 0.2), "leak_inspection", "found") < 0.88
    assert share(many(None, 0.0, 0.2, 0.2), "leak_inspection", "found") < 0.035
    # only the checks asked for
    assert set(decided_outcomes(None, 0.0, filter_dp_bar=0.2, clean_filter_dp_bar=0.2,
                                checks={"leak_inspection", "fuel_sample"},
                                rng=np.random.default_rng(1))) == {"leak_inspection"}


def test_troubleshooting_reads_the_physics_in_a_campaign(tmp_path):
    # the reference model on physics-a's data (no identification): with the mismatch node some
    # faulty snapshots read as fitting no hypothesis (anomaly, not flagged as a fault), so five
    # per variant, that 40 flagged ones remain to troubleshoot (three left 32)
    body = ("seeds: [3]\ntruth: physics-a\nsnapshots: {healthy: 100, per_variant: 5, "
            "severities: [0.12], per_sensor: 1}\ntroubleshooting: {cases: 40, outcomes: %s}\n")
    r = {o: run_campaign(load_campaign(_campaign(tmp_path, body % o)))
         ["configurations"][0]["per_seed"]["3"]["troubleshooting"]
         for o in ("physics", "likelihoods")}
    assert r["physics"]["outcomes"] == "physics" and r["likelihoods"]["outcomes"] == "likelihoods"
    assert r["physics"]["cases"] == r["likelihoods"]["cases"] == 40
    # the same cases and draws of the checks the physics does not decide: the sessions differ
    assert r["physics"]["policies"] != r["likelihoods"]["policies"]


def test_engines_of_other_physics_are_in_engines():
    assert set(ENGINES) == {"physics-a", "physics-b"}
