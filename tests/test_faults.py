"""The fault catalogue (fdi_expert/faults.py): one entry per kind, read by every layer; a
seventh kind is one entry and its knowledge-base text."""

from __future__ import annotations

import numpy as np
import pytest

from fdi_expert.channels import ESTIMATED, RESIDUAL_CHANNELS
from fdi_expert.diagnosis import Diagnoser
from fdi_expert.evaluate.physics import ENGINES, faults_of
from fdi_expert.faults import CATALOGUE, FaultKind, FaultSpec, apply
from fdi_expert.knowledge.build import build_checked
from fdi_expert.model.faults import faults_variation
from fdi_expert.resources import shipped
from fdi_expert.signatures import signature_table

TOY = FaultKind(
    "F7", "worn lift pump gears", "toy", "D_carb", "fraction of the circuit's flow lost",
    (FaultSpec("F7"),), {}, lambda s, spec, c: {"D_carb": 1.0 - s},
    lambda spec: "D_carb -1 %", lambda s, spec: {"disp": 1.0 - s}, "#17becf")
"""A toy kind: the lift pump delivers less through the circuit while the engine burns the same
fuel (no kind of the paper's does that alone)."""

EXPERT_F7 = """
  - id: F7
    prior: 0.01
    description: The lift pump's gears are worn; the circuit's flow falls, the fuel burnt does not.
    check_first: Measure the lift pump's delivery at rated speed.
    provenance: {source: expert, author: test, date: 2026-12-17, reason: a toy kind}
"""


def test_every_kind_is_complete_and_its_variants_valid():
    for kind in CATALOGUE:
        assert kind.variants and all(v.fault == kind.id for v in kind.variants)
        for v in kind.variants:
            assert CATALOGUE.check(v, diagnosable=False) is None, (kind.id, v)
            assert kind.describe(v) and kind.severity_unit_of(v)
        assert kind.variation is not None or kind.readings is not None
    ids = [CATALOGUE.variant_id(v) for v in CATALOGUE.variants()]
    assert len(ids) == len(set(ids)) == 12 + 5 + 4


@pytest.mark.parametrize(("spec", "why"), [
    (FaultSpec("F9"), r"unknown fault 'F9'; expected one of F1, F2, F3, F4, F5, F6"),
    (FaultSpec("P"), r"unknown fault 'P'"),
    (FaultSpec("F1", cylinder=7, direction="increase"), r"F1 needs 'cylinder' 1\.\.6"),
    (FaultSpec("F1", cylinder=2), r"F1 needs 'direction', one of increase, decrease"),
    (FaultSpec("F2", mode="wet"), r"F2 needs 'mode', one of viscosity_up"),
    (FaultSpec("F3", cylinder=2), r"F3 takes no 'cylinder'"),
], ids=["unknown", "campaign-only", "cylinder", "direction", "mode", "extra-detail"])
def test_a_bad_spec_says_why(spec, why):
    import re
    assert re.match(why, CATALOGUE.check(spec) or ""), CATALOGUE.check(spec)


def test_several_faults_multiply_their_effects():
    clog, inj = (FaultSpec("F3"), 0.1), (FaultSpec("F1", cylinder=2, direction="decrease"), 0.05)
    v = faults_variation([clog, inj])
    assert float(v.D_c1) == pytest.approx(0.9) and v.m_fi.tolist()[1] == pytest.approx(0.95)
    f = faults_of([clog, inj, (FaultSpec("P"), 0.05)])
    assert float(f.D_filter) == pytest.approx(0.9) and f.readings == {"engine_power": 0.95}
    assert apply("variation", [(FaultSpec("F6"), 0.05)] * 2)["m_f"] == pytest.approx(0.9025)


def test_a_seventh_kind_is_one_entry_and_its_knowledge_base_text(model, tmp_path):
    """F7 joins the catalogue as one entry; with its expert text the knowledge base builds,
    the signature table has its row, the campaign's engines of other physics apply it, and a
    snapshot of it is diagnosed as F7."""
    cat = CATALOGUE.with_kind(TOY)
    rows = {r.spec.fault: r for r in signature_table(model, catalogue=cat)}
    assert rows["F7"].variation == "D_carb -1 %"
    assert rows["F7"].symptoms["pump_inlet_pressure"] == "-"
    assert rows["F7"].symptoms["engine_power"] == "0"         # the fuel burnt is the same

    expert = tmp_path / "expert.yaml"
    text = shipped("knowledge/expert.yaml").read_text(encoding="utf-8")
    expert.write_text(text.replace("\nfaults:\n", "\nfaults:" + EXPERT_F7, 1), encoding="utf-8")
    kb_text, kb = build_checked(model, str(expert), out=str(tmp_path / "kb.yaml"),
                                channels=ESTIMATED, catalogue=cat)
    assert "worn lift pump gears" in kb_text and kb.fault("F7").prior == 0.01

    dx = Diagnoser(model, kb)
    n, x = 1500.0, 75.0
    e = model.estimate(engine_speed=[n], rack_position=[x],
                       variation=faults_variation([(FaultSpec("F7"), 0.15)], catalogue=cat))
    d = dx.diagnose({"engine_speed": n, "rack_position": x,
                     **{ch: float(e[ch][0]) for ch in ESTIMATED}})
    assert d.status == "fault" and d.ranking[0].fault == "F7", d.ranking[:3]

    eng = ENGINES["physics-a"]
    healthy = eng.true_values(1500.0, 75.0)
    worn = eng.true_values(1500.0, 75.0, faults=faults_of([(FaultSpec("F7"), 0.15)],
                                                           catalogue=cat))
    assert worn["pump_inlet_pressure"] < healthy["pump_inlet_pressure"]
    assert worn["engine_power"] == pytest.approx(healthy["engine_power"])
    assert set(RESIDUAL_CHANNELS) >= set(rows["F7"].symptoms)


def test_the_shipped_plots_draw_every_kind():
    from fdi_expert.report.plot import FAULT_STYLES
    assert set(FAULT_STYLES) == {k.id for k in CATALOGUE}
    assert len({FAULT_STYLES[k.id] for k in CATALOGUE.diagnosable}) == 6


def test_spec_detail_is_the_kinds_own_keys():
    assert FaultSpec("F1", cylinder=3, direction="decrease").detail() == {
        "cylinder": 3, "direction": "decrease"}
    assert FaultSpec("F2", mode="lhv_down").detail() == {"mode": "lhv_down"}
    assert FaultSpec("F3").detail() == {} and np.isscalar(CATALOGUE["F3"].variants[0].fault)
