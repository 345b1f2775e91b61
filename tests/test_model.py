"""The physical model: eq. (1)-(14), the reference engine, vectorisation, both flow regimes."""

from __future__ import annotations

import numpy as np
import pytest

from fdi_expert.channels import ESTIMATED, RESIDUAL_CHANNELS
from fdi_expert.model import Variation, load_model
from fdi_expert.model.equations import (
    RE_LAMINAR,
    RE_TURBULENT,
    friction_factor,
    paper_from_reduced,
    pipe_pressure_drop,
    reduced_from_paper,
    temperature_basis,
)
from fdi_expert.model.simulate import propeller_rack

# engine-facts.md, nominal map on the propeller law
MAP = [  # rpm, kW, rack %, T cyl, T turbine, P_epi, P_dfc, P_efc
    (650, 16, 29, 197, 185, 1.12, 0.03, 1.15),
    (1000, 57, 43, 308, 296, 1.33, 0.07, 1.40),
    (1200, 98, 53, 381, 369, 1.45, 0.10, 1.55),
    (1400, 156, 64, 450, 438, 1.57, 0.13, 1.70),
    (1600, 233, 76, 511, 499, 1.66, 0.17, 1.83),
    (1800, 331, 89, 562, 550, 1.73, 0.20, 1.94),
]


@pytest.mark.parametrize("row", MAP, ids=[f"{r[0]}rpm" for r in MAP])
def test_reference_engine_reproduces_nominal_map(model, row):
    n, P, rack, Tc, Tt, Pepi, Pdfc, Pefc = row
    e = model.estimate(engine_speed=[n], rack_position=[rack])
    assert e["engine_power"][0] == pytest.approx(P, rel=0.05, abs=1.0)
    assert np.mean([e[f"exhaust_temp_cyl{k}"][0] for k in range(1, 7)]) == pytest.approx(Tc, rel=0.05)
    assert np.mean([e["turbine_inlet_temp_flywheel"][0], e["turbine_inlet_temp_gear"][0]]) == \
        pytest.approx(Tt, rel=0.05)
    assert e["pump_inlet_pressure"][0] == pytest.approx(Pepi, rel=0.02)
    assert e["fuel_filter_inlet_pressure"][0] == pytest.approx(Pefc, rel=0.02)
    assert e["fuel_filter_dp"][0] == pytest.approx(Pdfc, abs=0.01)


def test_healthy_cylinders_spread_and_turbines_below_bank(model):
    e = model.estimate(engine_speed=[1800.0], rack_position=[89.0])
    cyl = np.array([e[f"exhaust_temp_cyl{k}"][0] for k in range(1, 7)])
    assert 10 < np.ptp(cyl) < 60
    assert 8 < cyl[:3].mean() - e["turbine_inlet_temp_flywheel"][0] < 16
    assert 8 < cyl[3:].mean() - e["turbine_inlet_temp_gear"][0] < 16


def test_vectorised_over_100000_points(model):
    rng = np.random.default_rng(0)
    n = rng.uniform(650, 1850, 100_000)
    x = rng.uniform(20, 100, 100_000)
    e = model.estimate(engine_speed=n, rack_position=x)
    assert set(e) == set(RESIDUAL_CHANNELS)
    for ch in RESIDUAL_CHANNELS:
        assert e[ch].shape == (100_000,)
        assert np.all(np.isfinite(e[ch]))
    one = model.estimate(engine_speed=n[:1], rack_position=x[:1])
    assert one["engine_power"][0] == pytest.approx(e["engine_power"][0], rel=1e-12)


def test_power_and_temperatures_rise_with_rack_inside_the_envelope(model):
    # near idle at the lightest racks eq. (8)'s polynomial is flat (a few kW): not checked
    for n in (900.0, 1100.0, 1300.0, 1600.0, 1800.0):
        lo, hi = model.file.operating_range.rack_limits(n)
        x = np.linspace(lo, hi, 30)
        e = model.estimate(engine_speed=np.full_like(x, n), rack_position=x)
        assert np.all(np.diff(e["engine_power"]) > 0)
        assert np.all(np.diff(e["exhaust_temp_cyl1"]) > 0)


def test_friction_factor_is_the_paper_in_each_regime_and_continuous():
    assert friction_factor(np.array([1000.0]))[0] == pytest.approx(16 / 1000)
    assert friction_factor(np.array([5000.0]))[0] == pytest.approx(0.079 * 5000**-0.25)
    Re = np.linspace(RE_LAMINAR - 50, RE_TURBULENT + 50, 2001)
    f = friction_factor(Re)
    assert np.max(np.abs(np.diff(f))) < 1e-5


def test_laminar_pressure_drop_is_poiseuille_and_turbulent_scales_as_flow_1_75():
    L, D, rho, mu = 0.5, 0.02, 820.0, 2.5e-3
    m = np.array([0.01])   # Re ~ 255, laminar
    dP, Re = pipe_pressure_drop(m, length=L, diameter=D, rho_c=rho, mu_c=mu)
    assert Re[0] < RE_LAMINAR
    assert dP[0] == pytest.approx(128 * mu * L * m[0] / (np.pi * rho * D**4))
    m2 = np.array([0.5, 1.0])
    dP2, Re2 = pipe_pressure_drop(m2, length=L, diameter=D, rho_c=rho, mu_c=mu)
    assert np.all(Re2 > RE_TURBULENT)
    assert dP2[1] / dP2[0] == pytest.approx(2**1.75)


def test_reduced_temperature_form_round_trips():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(8, 5))
    a[:, 4] = 0.0
    assert np.allclose(paper_from_reduced(reduced_from_paper(a)), a)
    lam, w = np.array([30.0, 50.0]), np.array([150.0, 100.0])
    a4, a5, a6, a7, a8 = a[0]
    direct = (a4 + a5 * lam + a6 * lam**2) / (1.2 + lam / 15) + a7 / w + a8
    assert np.allclose(temperature_basis(lam, w) @ reduced_from_paper(a)[0], direct)


def test_injector_fault_changes_its_cylinder_and_its_bank_only(model):
    m_fi = np.ones(6)
    m_fi[4] = 1.05
    h = model.estimate(engine_speed=[1500.0], rack_position=[70.0])
    f = model.estimate(engine_speed=[1500.0], rack_position=[70.0], variation=Variation(m_fi=m_fi))
    assert f["exhaust_temp_cyl5"][0] > h["exhaust_temp_cyl5"][0] + 5
    assert f["turbine_inlet_temp_gear"][0] > h["turbine_inlet_temp_gear"][0]
    for ch in ("exhaust_temp_cyl1", "turbine_inlet_temp_flywheel", "pump_inlet_pressure"):
        assert f[ch][0] == pytest.approx(h[ch][0], abs=1e-9)


def test_propeller_rack_puts_model_on_the_law(model):
    n = np.array([800.0, 1200.0, 1800.0])
    x = propeller_rack(model, n)
    p = model.estimate(engine_speed=n, rack_position=x)["engine_power"]
    assert np.allclose(p, 331 * (n / 1800) ** 3, rtol=1e-4)


def test_model_file_records_units_sources_noise_and_range(model):
    f = model.file
    assert f.sources["LHV"] and f.sources["d_c"]
    assert set(f.noise) == set(RESIDUAL_CHANNELS)
    assert f.correlation.shape == (len(ESTIMATED), len(ESTIMATED))
    assert f.operating_range.engine_speed[0] < 650 < f.operating_range.engine_speed[1]
    assert len(f.sha256) == 64


@pytest.mark.parametrize(("edit", "match"), [
    (lambda t: t.replace("kind: fdi-expert-model", "kind: other"), r"kind: expected"),
    (lambda t: t.replace("  LHV:\n    value: 42700000.0", "  LHV:\n    value: yes"),
     r"constants\.LHV\.value: expected a number, got bool"),
    (lambda t: t + "extra_key: 1\n", r"extra_key: unknown key"),
    (lambda t: t.replace("noise:\n", "noise:\n  exhaust_temp_cyl7: {std: 1, bias: 0}\n", 1),
     r"noise\.exhaust_temp_cyl7: unknown key"),
], ids=["kind", "yes-as-number", "unknown-key", "unknown-channel"])
def test_bad_model_file_is_refused_with_line_and_key(model, tmp_path, edit, match):
    from pathlib import Path
    text = Path(model.file.path).read_text(encoding="utf-8")
    p = tmp_path / "m.yaml"
    p.write_text(edit(text), encoding="utf-8")
    from fdi_expert.errors import ModelError
    with pytest.raises(ModelError, match=match):
        load_model(p)
