"""The signature table against the paper's Table I, cell by cell."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fdi_expert.channels import ESTIMATED, EXHAUST, RESIDUAL_CHANNELS, TURBINES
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
