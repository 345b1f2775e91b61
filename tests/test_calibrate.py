"""A longer healthy run calibrates an identified model (fdi_expert/model/calibrate.py): the noise
a logbook cannot tell from the model error, and the temperatures' wander over tens of minutes."""

from __future__ import annotations

import numpy as np
import pytest

from fdi_expert.channels import PAPER_SENSORS, TEMPERATURES
from fdi_expert.errors import ModelError
from fdi_expert.evaluate.campaign import HoldsPlan, IdentificationPlan
from fdi_expert.evaluate.engines import PhysicsTruth
from fdi_expert.evaluate.physics import ENGINES, with_wander
from fdi_expert.evaluate.runs import holds_run, identification_data
from fdi_expert.model.calibrate import calibrate
from fdi_expert.model.identify import identify


@pytest.fixture(scope="module")
def engine():
    eng = with_wander(ENGINES["physics-a"], 11)
    return PhysicsTruth(eng), eng.p.wander


@pytest.fixture(scope="module")
def logbook_model(model, engine):
    truth, _ = engine
    data = identification_data(truth, IdentificationPlan(rows=600, shape="logbook",
                                                         intake_spread_K=2.0),
                               np.random.default_rng(4))
    data = {k: v for k, v in data.items() if k in ("time", *PAPER_SENSORS)}
    return identify(data, prior=model.file, source="logbook.csv", sha256="0" * 64).model


def test_a_day_of_holds_measures_the_noise_and_the_wander_a_logbook_cannot(logbook_model,
                                                                          engine):
    truth, wander = engine
    u0 = logbook_model.uncertainty
    assert u0.shape == "logbook" and not u0.channels["exhaust_temp_cyl1"].noise_measured
    t, d = holds_run(truth, HoldsPlan(points=12, hold_s=1800), np.random.default_rng(5))
    run = {"time": t, **{ch: d[ch] for ch in PAPER_SENSORS}}
    cal, notes = calibrate(logbook_model, run, source="day.csv")
    u = cal.uncertainty
    assert u.shape == "samples" and u.period_s == pytest.approx(1.0)
    for ch in TEMPERATURES:
        cu = u.channels[ch]
        assert cu.noise_measured and cu.wander_measured
        # the sensors' 1.5 K of noise (the fast part also carries the input noise's share)
        assert 1.2 <= cu.fast <= 2.6, (ch, cu.fast)
    exhaust = np.mean([u.channels[ch].wander for ch in TEMPERATURES[:6]])
    # the wander the engine was given (its raw std), measured on 6 h of holds of 30 min
    assert 0.6 * wander.raw_std_K <= exhaust <= 1.5 * wander.raw_std_K, (exhaust, wander)
    assert 0.3 <= u.wander_shared <= 0.9
    assert any("wander measured" in n for n in notes) and "calibration" in cal.provenance


@pytest.mark.parametrize(("cut", "match"), [
    (lambda r: {k: v for k, v in r.items() if k != "time"}, r"needs a time column"),
    (lambda r: {k: v[:300] for k, v in r.items()}, r"at least 600"),
    (lambda r: {**{k: v[::20] for k, v in r.items()}}, r"samples a few seconds apart"),
], ids=["no-time", "short", "minutes-apart"])
def test_a_run_that_cannot_calibrate_says_why(logbook_model, engine, cut, match):
    truth, _ = engine
    t, d = holds_run(truth, HoldsPlan(points=3, hold_s=600), np.random.default_rng(6))
    run = {"time": t, **{ch: d[ch] for ch in PAPER_SENSORS}}
    with pytest.raises(ModelError, match=match):
        calibrate(logbook_model, cut(run), source="run.csv")


def test_identify_calibration_on_the_command_line(run_cli, tmp_path, engine, model):
    from fdi_expert.io.series import write_csv
    truth, _ = engine
    data = identification_data(truth, IdentificationPlan(rows=600, shape="logbook",
                                                         intake_spread_K=2.0),
                               np.random.default_rng(4))
    write_csv(tmp_path / "log.csv", {k: data[k] for k in ("time", *PAPER_SENSORS)})
    t, d = holds_run(truth, HoldsPlan(points=4, hold_s=1200), np.random.default_rng(7))
    write_csv(tmp_path / "day.csv", {"time": t, **{ch: d[ch] for ch in PAPER_SENSORS}})
    code, out, err = run_cli("identify", tmp_path / "log.csv", "--calibration",
                             tmp_path / "day.csv", "--out", tmp_path / "m.yaml")
    assert code == 0, err
    assert "calibration: the fast noise of each channel measured on" in err
    assert "wander measured" in err
    # the table printed is the file written: the wander the run measured, not the default
    from fdi_expert.model import load_model
    written = load_model(tmp_path / "m.yaml").uncertainty
    row = next(ln for ln in out.splitlines() if ln.startswith("exhaust_temp_cyl1 "))
    assert row.endswith("wander: calibration run"), row
    assert f"{written.channels['exhaust_temp_cyl1'].wander:.4g}" in row.split(), row
    code, out, err = run_cli("identify", tmp_path / "log.csv", "--calibration",
                             tmp_path / "log.csv", "--out", tmp_path / "m2.yaml")
    assert code == 2 and "samples a few seconds apart" in err and err.count("\n") == 1
    assert not (tmp_path / "m2.yaml").exists()
