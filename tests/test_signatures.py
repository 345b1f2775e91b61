"""The signature table against the paper's Table I, cell by cell."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from fdi_expert.channels import ESTIMATED, EXHAUST, RESIDUAL_CHANNELS, TURBINES
from fdi_expert.model import EngineModel
from fdi_expert.signatures import signature_table

ROOT = Path(__file__).resolve().parents[1]
BANK = {k: "turbine_inlet_temp_flywheel" if k <= 3 else "turbine_inlet_temp_gear"
        for k in range(1, 7)}
ALL_T = EXHAUST + TURBINES
FUEL = ("engine_power", "fuel_filter_inlet_pressure", "pump_inlet_pressure") + ALL_T


def table_i() -> dict[tuple, dict[str, str]]:
    """Table I of the paper, over the eleven sensor channels (a blank cell is '0').

    Rows keyed by (fault, detail items). fuel_filter_dp (the derived P_dfc) appears in
    Table I only for F3 and is compared there only.
    """
    zero = {ch: "0" for ch in ESTIMATED}
    t = {}
    for k in range(1, 7):
        for d, s in (("increase", "+"), ("decrease", "-")):
            t[("F1", k, d)] = {**zero, f"exhaust_temp_cyl{k}": s, BANK[k]: s, "engine_power": s}
    t[("F2", "viscosity_up")] = {**zero, "fuel_filter_inlet_pressure": "+", "pump_inlet_pressure": "+"}
    t[("F2", "viscosity_down")] = {**zero, "fuel_filter_inlet_pressure": "-", "pump_inlet_pressure": "-"}
    t[("F2", "density_up")] = {**zero, "fuel_filter_inlet_pressure": "+", "pump_inlet_pressure": "+"}
    t[("F2", "density_down")] = {**zero, "fuel_filter_inlet_pressure": "-", "pump_inlet_pressure": "-"}
    t[("F2", "lhv_down")] = {**zero, **{ch: "-" for ch in ALL_T}, "engine_power": "-"}
    t[("F3",)] = {**zero, "fuel_filter_inlet_pressure": "+", "fuel_filter_dp": "+"}
    for f in ("F4", "F5", "F6"):
        t[(f,)] = {**zero, **{ch: "-" for ch in FUEL}}
    return t


def key(row) -> tuple:
    s = row.spec
    if s.fault == "F1":
        return ("F1", s.cylinder, s.direction)
    if s.fault == "F2":
        return ("F2", s.mode)
    return (s.fault,)


# the cells where the model, kept honest, disagrees with Table I (docs/table-i.md explains)
DOCUMENTED_DISAGREEMENTS: set = set()   # none since eq. (10) reads the heat-equivalent lambda


@pytest.fixture(scope="module")
def rows(model):
    return signature_table(model)


def test_one_row_per_variant_with_every_channel(rows):
    assert len(rows) == 12 + 5 + 4
    for r in rows:
        assert set(r.symptoms) == set(RESIDUAL_CHANNELS)
        assert set(r.symptoms.values()) <= {"+", "-", "0"}


def test_table_i_cell_by_cell(rows):
    want = table_i()
    mismatches = []
    for r in rows:
        cells = want[key(r)]
        for ch, sign in cells.items():
            if (key(r), ch) in DOCUMENTED_DISAGREEMENTS:
                continue
            if r.symptoms[ch] != sign:
                mismatches.append((key(r), ch, r.symptoms[ch], sign))
    assert mismatches == []


def test_lhv_row_agrees_through_the_heat_equivalent_air_fuel_ratio(rows, model):
    lhv = next(r for r in rows if key(r) == ("F2", "lhv_down"))
    assert lhv.symptoms["engine_power"] == "-"
    assert all(lhv.symptoms[ch] == "-" for ch in ALL_T)
    # and the healthy model is untouched by it: LHV multiplier 1 is the paper's eq. (10)
    from fdi_expert.model.equations import HEALTHY, Variation
    a = model.estimate(engine_speed=[1500.0], rack_position=[70.0], variation=HEALTHY)
    b = model.estimate(engine_speed=[1500.0], rack_position=[70.0], variation=Variation(LHV=1.0))
    assert all(float(a[ch][0]) == float(b[ch][0]) for ch in ALL_T)
    doc = (ROOT / "docs" / "table-i.md").read_text(encoding="utf-8")
    assert "heat-equivalent" in doc and "eq. (10)" in doc


def test_f4_f5_f6_share_one_signature(rows):
    sig = {key(r)[0]: r.symptoms for r in rows if r.spec.fault in ("F4", "F5", "F6")}
    assert sig["F4"] == sig["F5"] == sig["F6"]


def test_cli_json_matches_library(run_cli, rows):
    code, out, err = run_cli("signatures", "--format", "json")
    assert code == 0, err
    data = json.loads(out)
    assert [d["symptoms"] for d in data] == [r.symptoms for r in rows]
    assert data[0]["detail"] == {"cylinder": 1, "direction": "increase"}
    assert {d["detail"].get("mode") for d in data if d["fault"] == "F2"} == {
        "viscosity_up", "viscosity_down", "density_up", "density_down", "lhv_down"}
    assert all(d["detail"] == {} for d in data if d["fault"] in ("F3", "F4", "F5", "F6"))


# --- two faults present together (``signatures --pairs``) ------------------------------------

def test_a_pair_is_the_two_variations_simulated_at_once(model):
    """The pair's residuals are the model run with both parameter variations (eq. 15-22
    together), not the two single residuals added: at 30 % each, a clogged filter with a weak
    lift pump moves the filter inlet pressure unlike the sum of the two rows."""
    import numpy as np

    from fdi_expert.faults import FaultSpec
    from fdi_expert.model.faults import faults_variation
    from fdi_expert.model.simulate import propeller_rack
    from fdi_expert.signatures import pair_signature_table, variant_residuals

    a, b = FaultSpec("F3"), FaultSpec("F4")
    n = np.array([1000.0, 1400.0, 1800.0])
    x = propeller_rack(model, n)
    joint = variant_residuals(model, (a, b), n, x, 0.3)
    var = faults_variation([(a, 0.3), (b, 0.3)])
    direct = model.estimate(engine_speed=n, rack_position=x, variation=var)
    healthy = model.estimate(engine_speed=n * np.asarray(var.omega), rack_position=x)
    for ch in RESIDUAL_CHANNELS:
        np.testing.assert_allclose(joint[ch], direct[ch] - healthy[ch], rtol=1e-12, atol=1e-12)
    ra, rb = (variant_residuals(model, s, n, x, 0.3) for s in (a, b))
    sigma = model.file.noise["fuel_filter_inlet_pressure"].std
    gap = np.abs(joint["fuel_filter_inlet_pressure"] - ra["fuel_filter_inlet_pressure"]
                 - rb["fuel_filter_inlet_pressure"]) / sigma
    assert gap.max() > 5.0
    (row,) = pair_signature_table(model, (("F3", "F4"),), severity=0.3)
    assert row.symptoms["fuel_filter_inlet_pressure"] != row.added["fuel_filter_inlet_pressure"]
    assert row.interaction > 5.0


def test_at_the_papers_one_percent_a_pair_reads_as_its_rows_added(model):
    """In the paper's small-variation regime the joint simulation and the sum of the two
    rows agree in sign on every channel, for every pair of variants of different faults."""
    from fdi_expert.signatures import pair_signature_table, parse_pairs

    rows = pair_signature_table(model, parse_pairs("all"))
    assert len(rows) == 134            # 21 variants, pairs of variants of different faults
    for r in rows:
        assert r.symptoms == r.added, r.variation


def test_cli_pairs_json_and_text(run_cli):
    code, out, err = run_cli("signatures", "--pairs", "F3+F1", "--severity", "10",
                             "--format", "json")
    assert code == 0, err
    data = json.loads(out)
    assert len(data) == 12 and all(d["faults"] == ["F3", "F1"] for d in data)
    assert data[0]["variation"].startswith("D_c1 -10 % & m_f1 +10 %")
    assert set(data[0]["symptoms"]) == set(RESIDUAL_CHANNELS)
    code, out, err = run_cli("signatures", "--pairs", "F3+F6")
    assert code == 0 and out.splitlines()[1].startswith("F3+F6")


@pytest.mark.parametrize("pairs, expected", [("F3+F3", "two different faults"),
                                             ("F3+F9", "one of F1"), ("F3", "two faults")])
def test_cli_pairs_bad_input_is_one_line(run_cli, pairs, expected):
    code, out, err = run_cli("signatures", "--pairs", pairs)
    assert code == 2 and expected in err and len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


def test_a_response_crossing_zero_by_a_little_at_one_speed_keeps_its_direction():
    """The signs across the evaluation speeds: a response that flattens at the top and
    crosses zero by 2 % of the largest keeps its direction (an identified model's injector
    heating its cylinder by 11 K per 1 % at 1000 rpm, cooling it by 0.2 K at 1800 rpm); one
    that goes the other way by a quarter of the largest or more has no symptom; the
    sensitivity is the largest point's."""
    from fdi_expert.channels import RESIDUAL_CHANNELS
    from fdi_expert.signatures import OPPOSITE_SHARE, _symptoms
    base = {ch: np.zeros(5) for ch in RESIDUAL_CHANNELS}
    sigma = {ch: 1.0 for ch in RESIDUAL_CHANNELS}
    ch = "exhaust_temp_cyl1"
    flat = dict(base, **{ch: np.array([11.0, 8.7, 6.2, 2.8, -0.2])})   # residual per 1 %
    sym, sens = _symptoms(flat, sigma, 0.01, 0.01)
    assert sym[ch] == "+" and sens[ch] == pytest.approx(11.0)
    assert all(sym[k] == "0" for k in RESIDUAL_CHANNELS if k != ch)
    both = dict(base, **{ch: np.array([1.0, 0.5, 0.0, -0.3, -OPPOSITE_SHARE - 0.05])})
    sym, sens = _symptoms(both, sigma, 0.01, 0.01)
    assert sym[ch] == "0" and sens[ch] == 0.0
    # a small share of a large response, but one a 5 % fault shows the other way (-12
    # sigma at the top): no direction either (it was "+" by the share alone)
    large = dict(base, **{ch: np.array([10.0, 6.0, 2.0, -1.0, -2.4])})
    sym, sens = _symptoms(large, sigma, 0.01, 0.01)
    assert sym[ch] == "0" and sens[ch] == 0.0


def test_the_injector_fault_of_an_identified_model_moves_its_own_cylinder():
    """The engine never seen of seed 35, identified from 1 Hz holds: its eq. 10 flattens at
    the top of the speed range, where a cylinder's own exhaust gets 0.2 K cooler per 1 % more
    fuel. Every injector variant of the knowledge base built on it still has its own
    cylinder's exhaust temperature as a symptom, in the variant's direction (before, none
    had, and 19 % of its injector snapshots were detected)."""
    from fdi_expert.evaluate import diagnosis_model, knowledge_for, load_campaign
    from fdi_expert.evaluate.engines import truth_engine
    from fdi_expert.model import load_default_model
    from fdi_expert.resources import shipped
    c = load_campaign(shipped("campaigns/unseen-engines.yaml")).with_seed(35)
    c = dataclasses.replace(c, kb_from_model=True, identify=True)
    ref = load_default_model()
    truth = truth_engine("unseen-physics", ref, seed=35, fluctuation=True)
    model, _ = diagnosis_model(c, truth, ref, charge_air=True, rng=np.random.default_rng(36),
                               shape="holds")
    kb = knowledge_for(c, model, None)
    f1 = [v for v in kb.variants if v.fault == "F1"]
    assert len(f1) == 12
    for v in f1:
        own = [s for s in v.symptoms if s.channel == f"exhaust_temp_cyl{v.detail['cylinder']}"]
        assert own and own[0].direction == v.detail["direction"], (v.id, v.symptoms)


def test_a_signature_is_read_inside_the_models_range_where_it_extrapolates_wildly_outside():
    """The never-seen engine of seed 3, identified without the charge-air channels: at
    1000 rpm, below its data's rack envelope, its temperatures answer a 1 % lower heating
    value by about 4e7 sigma (the rows there are indeterminate: no diagnosis reads them).
    Read inside its range, the lower heating value's row has its eight temperatures "-", as
    Table I (before: "0", the wild point the other way)."""
    from fdi_expert.channels import TEMPERATURES
    from fdi_expert.evaluate import diagnosis_model, load_campaign
    from fdi_expert.evaluate.engines import truth_engine
    from fdi_expert.model import load_default_model
    from fdi_expert.resources import shipped
    c = load_campaign(shipped("campaigns/unseen-engines.yaml")).with_seed(3)
    ref = load_default_model()
    truth = truth_engine("unseen-physics", ref, seed=3, fluctuation=True)
    model, _ = diagnosis_model(c, truth, ref, charge_air=False, rng=np.random.default_rng(4),
                               shape="holds")
    (lhv,) = [r for r in signature_table(model) if r.spec.fault == "F2"
              and r.spec.mode == "lhv_down"]
    assert all(lhv.symptoms[ch] == "-" for ch in TEMPERATURES), lhv.symptoms


def test_a_model_identified_on_a_narrow_band_of_speed_is_read_inside_it(model):
    """A model whose range is 1450-1550 rpm has none of the evaluation speeds (1000-1800) in
    it: its signature is read at points spread over its own range, not at the five speeds it
    extrapolates to."""
    from fdi_expert.signatures import _evaluation_points
    rng = dataclasses.replace(model.file.operating_range, engine_speed=(1450.0, 1550.0))
    narrow = EngineModel(dataclasses.replace(model.file, operating_range=rng))
    n, _x = _evaluation_points(narrow, (1000.0, 1200.0, 1400.0, 1600.0, 1800.0))
    assert n.size >= 2 and n.min() >= 1450.0 - 1e-9 and n.max() <= 1550.0 + 1e-9, n


def test_kb_build_refuses_a_model_whose_injectors_do_not_move_their_own_cylinder(
        tmp_path, monkeypatch):
    """A model whose signature table gives every injector variant its neighbour's exhaust
    temperature instead of its own (the shipped table so edited): kb build refuses it, naming
    the variants. Absurd constants are refused too (an air-flow coefficient of -1281: its
    lower heating value moves no channel; before the signatures were read as they are now, a
    sign flip at one speed refused it by chance); the seed-35 model of the campaign, whose
    injectors lost their own cylinder to the old reading, is accepted (test above)."""
    import re

    import fdi_expert.knowledge.build as build
    from fdi_expert.errors import KnowledgeBaseError
    from fdi_expert.model import load_default_model, load_engine
    from fdi_expert.resources import shipped
    from fdi_expert.signatures import signature_table

    def neighbours(model, **kw):
        rows = []
        for sig in signature_table(model, **kw):
            if sig.spec.fault == "F1" and sig.spec.cylinder is not None:
                own = f"exhaust_temp_cyl{sig.spec.cylinder}"
                nxt = f"exhaust_temp_cyl{sig.spec.cylinder % 6 + 1}"
                sym = dict(sig.symptoms, **{own: "0", nxt: sig.symptoms[own]})
                sens = dict(sig.sensitivity, **{own: 0.0, nxt: sig.sensitivity[own]})
                sig = dataclasses.replace(sig, symptoms=sym, sensitivity=sens)
            rows.append(sig)
        return rows
    expert = str(shipped("knowledge/expert.yaml"))
    with monkeypatch.context() as mp:
        mp.setattr(build, "signature_table", neighbours)
        with pytest.raises(KnowledgeBaseError, match=r"F1\.cyl1\.increase, F1\.cyl1\.decrease, "
                           r"F1\.cyl2\.increase and 9 more do not move their own cylinder's "
                           r"exhaust temperature"):
            build.build_checked(load_default_model(), expert, out=str(tmp_path / "a.yaml"),
                                channels=ESTIMATED)
    text = shipped("models/reference-engine.yaml").read_text(encoding="utf-8")
    m = re.search(r"  a_c:\n    value:\n    - [^\n]+\n    - ([^\n]+)\n", text)
    p = tmp_path / "m.yaml"
    p.write_text(text.replace(m.group(0), m.group(0).replace(m.group(1), "-1281"), 1))
    # such a model is now refused where it is loaded, naming the constant (its equations give
    # an absurd power inside the operating range), before a knowledge base is built on it; the
    # build's own implausibility rule: test_identify's opposite-variants test
    from fdi_expert.errors import ModelError
    with pytest.raises(ModelError, match=r"m\.yaml:\d+: constants\.a_c: this constant gives a "
                       r"non-finite or absurd engine_power"):
        load_engine(p)
