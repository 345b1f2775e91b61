"""Readings no hypothesis fits (issue #20, part 3): the mismatch node of the network.

The knowledge base's ``network: {mismatch_prior: p}`` (0.001 by default) adds a root node M
(fits, mismatch) parent of every channel; under ``mismatch`` each channel deviates whatever
the faults (``MISMATCH_ROW``), so M takes the posterior only where most channels deviate in
directions no hypothesis gives together, and the faults' probabilities fall back towards their
priors instead of being pinned at 0 or 1, where a check's outcome can still move them. pgmpy's network has the node too
and gives the same posteriors; the case of the issue (a leak on one engine read with a model
and knowledge base identified on another) is run through the real pipeline.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from fdi_expert.errors import KnowledgeBaseError
from fdi_expert.knowledge.base import DEFAULT_MISMATCH_PRIOR, kb_from_data, load_kb
from fdi_expert.reasoning.compiled import compile_network, posterior, posterior_marginals


@pytest.fixture(scope="module")
def kb():
    from fdi_expert.diagnosis import default_kb_path
    return load_kb(default_kb_path())


def _contradicting(net, n, rng):
    """Memberships that read every channel at random, strongly: most rows fit no hypothesis."""
    mu = rng.dirichlet([0.3, 0.3, 0.3], size=(n, len(net.channels)))
    if n > 1:
        mu[1, :3] = np.nan
    return mu


def test_the_shipped_knowledge_base_has_the_node_at_its_default_prior(kb):
    assert kb.mismatch_prior == DEFAULT_MISMATCH_PRIOR == 0.001
    assert compile_network(kb).mismatch_prior == 0.001


def test_pgmpy_gives_the_posteriors_with_the_mismatch_node(kb):
    from fdi_expert.reasoning.network import (
        CONDITIONS,
        HYPOTHESIS,
        MISMATCH,
        pgmpy_posterior,
        to_pgmpy,
    )
    k = dataclasses.replace(kb, mismatch_prior=0.2)
    net = compile_network(k)
    bn = to_pgmpy(net)
    assert MISMATCH in bn.nodes() and HYPOTHESIS in bn.nodes()
    mu = _contradicting(net, 3, np.random.default_rng(11))
    joint = posterior(net, mu)
    _h, _c, _p, w = posterior_marginals(net, mu)
    assert np.all((w > 0.0) & (w < 1.0)) and w.max() > 0.5
    for i in range(len(mu)):
        ref_h = pgmpy_posterior(bn, mu[i], net.channels)
        ref_c = pgmpy_posterior(bn, mu[i], net.channels, node=CONDITIONS)
        ref_m = pgmpy_posterior(bn, mu[i], net.channels, node=MISMATCH)
        np.testing.assert_allclose(joint[i].sum(axis=1), ref_h, atol=1e-9, rtol=0)
        np.testing.assert_allclose(joint[i].sum(axis=0), ref_c, atol=1e-9, rtol=0)
        assert abs(ref_m[1] - w[i]) <= 1e-9


def test_the_network_of_one_node_per_fault_has_the_node_too(kb):
    """pgmpy's network of one node per fault with M: every channel has M as a parent, with the
    mismatch row under ``mismatch``; with M observed the faults' posterior is the compiled
    network's without the node (``fits``) or the prior (``mismatch``). (The full query with M
    summed out takes minutes in pgmpy on this network; the mixing is the single network's, whose
    agreement is tested above.)"""
    from fdi_expert.reasoning.compiled import MISMATCH_ROW
    from fdi_expert.reasoning.network import MISMATCH, pgmpy_posterior, to_pgmpy
    k2 = dataclasses.replace(kb, max_faults=2, mismatch_prior=0.2)
    net = compile_network(k2)
    bn = to_pgmpy(net)
    assert MISMATCH in bn.nodes()
    for ch in net.channels:
        cpd = bn.get_cpds(ch)
        assert MISMATCH in cpd.variables
        under = cpd.reduce([(MISMATCH, "mismatch")], inplace=False).values.reshape(3, -1)
        np.testing.assert_allclose(under, np.array(MISMATCH_ROW)[:, None]
                                   * np.ones_like(under), atol=1e-15)
    mu = _contradicting(net, 1, np.random.default_rng(2))[0]
    off = compile_network(dataclasses.replace(k2, mismatch_prior=0.0))
    fits = pgmpy_posterior(bn, mu, net.channels, net=net, evidence={MISMATCH: "fits"})
    np.testing.assert_allclose(fits, posterior(off, mu[None])[0].sum(axis=1), atol=1e-9, rtol=0)
    mis = pgmpy_posterior(bn, mu, net.channels, net=net, evidence={MISMATCH: "mismatch"})
    np.testing.assert_allclose(mis, net.prior, atol=1e-9, rtol=0)


def test_a_check_moves_the_posterior_under_mismatch_as_pgmpy_says(kb):
    from fdi_expert.reasoning.checks import compile_checks, log_evidence
    from fdi_expert.reasoning.network import check_node, pgmpy_posterior, to_pgmpy
    k = dataclasses.replace(kb, mismatch_prior=0.2)
    net = compile_network(k)
    bn = to_pgmpy(net, k.checks)
    cc = compile_checks(k.checks, net)
    mu = _contradicting(net, 1, np.random.default_rng(3))
    obs = {"fuel_sample": "in_spec"}
    joint = posterior(net, mu, log_evidence(cc, obs))[0]
    ref = pgmpy_posterior(bn, mu[0], net.channels,
                          evidence={check_node("fuel_sample"): "in_spec"})
    np.testing.assert_allclose(joint.sum(axis=1), ref, atol=1e-9, rtol=0)


def test_prior_zero_is_the_network_without_the_node(kb):
    from fdi_expert.reasoning.network import MISMATCH, to_pgmpy
    off = compile_network(dataclasses.replace(kb, mismatch_prior=0.0))
    assert MISMATCH not in to_pgmpy(off).nodes()
    mu = _contradicting(off, 4, np.random.default_rng(5))
    _h, _c, _p, w = posterior_marginals(off, mu)
    assert np.all(w == 0.0)
    # by hand: prior x the product of each channel's likelihood, normalised
    m = np.where(np.isnan(mu), 1.0, mu)
    logp = np.zeros((len(mu), len(off.hypotheses), len(off.conditions)))
    for c in range(len(off.channels)):
        logp += np.log(np.einsum("ni,hki->nhk", m[:, c], off.joint_cpt[:, :, c, :]))
    logp += np.log(off.prior)[None, :, None] + np.log(off.condition_prior)[None, None, :]
    p = np.exp(logp - logp.max(axis=(1, 2), keepdims=True))
    p /= p.sum(axis=(1, 2), keepdims=True)
    np.testing.assert_allclose(posterior(off, mu), p, atol=1e-12, rtol=0)


def test_readings_that_fit_a_hypothesis_leave_the_node_at_nothing(kb):
    net = compile_network(kb)
    n = len(net.channels)
    healthy = np.tile([0.0, 1.0, 0.0], (1, n, 1))
    _h, _c, _p, w = posterior_marginals(net, healthy)
    assert w[0] < 1e-8


def test_the_node_takes_the_posterior_where_every_hypothesis_is_contradicted(kb):
    net = compile_network(kb)
    n = len(net.channels)
    mu = np.tile([0.0, 1.0, 0.0], (1, n, 1))
    # every channel reads in the direction no single fault gives them all at once
    for c in range(n):
        mu[0, c] = [1.0, 0.0, 0.0] if c % 2 else [0.0, 0.0, 1.0]
    post, _c, _p, w = posterior_marginals(net, mu)
    assert w[0] > 0.99
    # the posterior is (1 - w) times the network's without the node plus w times the prior
    off = compile_network(dataclasses.replace(kb, mismatch_prior=0.0))
    post_off = posterior(off, mu)[0].sum(axis=1)
    np.testing.assert_allclose(post[0], (1.0 - w[0]) * post_off + w[0] * net.prior,
                               atol=1e-12, rtol=0)


@pytest.mark.parametrize("max_faults", [1, 2])
def test_far_below_underflow_and_impossible_outcomes_stay_finite_and_consistent(kb, max_faults):
    """Rows whose log-likelihoods reach far below exp's range (memberships of 0 on every
    channel's likely states), checks' outcomes of probability 0 (log -inf) for some states:
    the closed form stays finite, its three entry points agree, and a brute-force sum over M
    in logs gives the same posterior and P(M)."""
    from scipy.special import logsumexp

    from fdi_expert.reasoning.compiled import fault_marginals
    net = compile_network(dataclasses.replace(kb, max_faults=max_faults, mismatch_prior=0.05))
    rng = np.random.default_rng(8)
    mu = _contradicting(net, 6, rng)
    mu[2] = np.tile([1.0, 0.0, 0.0], (len(net.channels), 1))
    mu[3] = np.tile([0.0, 1e-200, 1.0], (len(net.channels), 1))
    mu[4, :4] = 0.0
    J = len(net.hypotheses) * len(net.conditions)
    for extra in (None, np.where(rng.random(J) < 0.3, -np.inf, rng.normal(0, 30, J))):
        ev = None if extra is None else extra.copy()
        joint = posterior(net, mu, ev).reshape(len(mu), -1)
        post, _c, _fit, w = posterior_marginals(net, mu, ev)
        ph, pf, _pc, _fit2, w2 = fault_marginals(net, mu, ev)
        assert np.all(np.isfinite(joint)) and np.all(np.isfinite(w))
        np.testing.assert_allclose(post, joint.reshape(len(mu), len(net.hypotheses), -1)
                                   .sum(axis=2), atol=1e-12)
        np.testing.assert_allclose(ph, post[:, 0], atol=1e-12)
        np.testing.assert_allclose(pf, post @ net.to_fault, atol=1e-12)
        np.testing.assert_allclose(w, w2, atol=0)
        # brute force: log P(h, k, e, fits) and log P(h, k, e, mismatch), summed in logs
        m = np.where(np.isnan(mu), 1.0, mu)
        lik = np.zeros((len(mu), J))
        for c in range(len(net.channels)):
            rows = net.joint_cpt[:, :, c, :].reshape(J, 3)
            lik += np.log(np.maximum(m[:, c] @ rows.T, 1e-300))
        lp = lik + net.log_prior + (0.0 if ev is None else ev)
        lm = (np.log(np.maximum(m @ np.array([0.45, 0.10, 0.45]), 1e-300)).sum(axis=1)[:, None]
              + net.log_prior + (0.0 if ev is None else ev))
        a, b = np.log1p(-0.05) + lp, np.log(0.05) + lm
        total = np.logaddexp(logsumexp(a, axis=1), logsumexp(b, axis=1))
        np.testing.assert_allclose(w, np.exp(logsumexp(b, axis=1) - total), atol=1e-9)
        np.testing.assert_allclose(joint, np.exp(np.logaddexp(a, b) - total[:, None]),
                                   atol=1e-9)


@pytest.mark.parametrize("value", [-0.1, 0.6, "yes"])
def test_a_mismatch_prior_out_of_range_is_refused_on_one_line(kb, value):
    data = {"schema_version": 1, "kind": "fdi-expert-knowledge-base",
            "channels": ["engine_power"], "network": {"mismatch_prior": value},
            "faults": [{"id": "F3", "name": "clog", "prior": 0.01,
                        "variants": [{"id": "F3", "symptoms": {
                            "engine_power": {"direction": "decrease", "strength": 0.5}},
                            "provenance": {"source": "test"}}]}]}
    with pytest.raises(KnowledgeBaseError, match="mismatch_prior") as e:
        kb_from_data(data, path="kb.yaml")
    assert "\n" not in str(e.value) and "kb.yaml" in str(e.value)


# -- the case of the issue: a model identified on another engine -------------------------------

@pytest.fixture(scope="module")
def foreign(tmp_path_factory):
    """A model and knowledge base identified on physics-a (600 rows of 1 Hz holds, seed 3), and
    leak snapshots (10 %) of physics-b at 1200-1800 rpm."""
    import fdi_expert.evaluate as E
    from fdi_expert.evaluate.engines import truth_engine
    from fdi_expert.evaluate.physics import Conditions
    from fdi_expert.model import load_default_model
    from fdi_expert.model.faults import FaultSpec
    from fdi_expert.resources import shipped
    ref = load_default_model()
    c = E.load_campaign(shipped("campaigns/real-engines.yaml"))
    model, _ = E.diagnosis_model(c, truth_engine("physics-a", ref, seed=3), ref,
                                 charge_air=True, rng=np.random.default_rng(4))
    kb = E.knowledge_for(c, model, None)
    b = truth_engine("physics-b", ref, seed=3)
    rng = np.random.default_rng(2)
    n = 12
    speed = rng.uniform(1200, 1800, n)
    rack = b.propeller_rack(speed) * rng.uniform(0.9, 1.1, n)
    out = b.measure(time=np.arange(n, dtype=float), speed=speed, rack=rack,
                    faults=[(FaultSpec("F6"), np.full(n, 0.10))],
                    conditions=Conditions(room_C=30.0, sea_C=20.0),
                    rng=np.random.default_rng(9), lag=False, independent=True)
    rows = [{k: float(v[i]) for k, v in out.items() if k != "time"} for i in range(n)]
    return model, kb, rows


def _p(d, fault):
    return next(r.probability for r in d.ranking if r.fault == fault)


def test_a_leak_read_with_another_engines_model_is_no_longer_pinned(foreign):
    from fdi_expert.diagnosis import Diagnoser
    model, kb, rows = foreign
    off = Diagnoser(model, dataclasses.replace(kb, mismatch_prior=0.0))
    on = Diagnoser(model, kb)
    before = [off.diagnose(r) for r in rows]
    after = [on.diagnose(r) for r in rows]
    # without the node F2 (contamination) is pinned near 1 and the fuel sample hardly moves it
    assert min(_p(d, "F2") for d in before) > 0.99
    checked = [off.diagnose(r, observations={"fuel_sample": "in_spec"}) for r in rows]
    assert min(_p(c, "F2") / _p(d, "F2") for c, d in zip(checked, before)) > 0.95
    # with it, the readings fit no hypothesis on most rows: F2 not pinned there, never normal
    misfit = [d for d in after if d.p_mismatch >= 0.5]
    assert len(misfit) >= len(rows) // 2
    assert all(d.status != "normal" for d in after)
    for d in misfit:
        assert _p(d, "F2") < 0.5 and d.status == "anomaly"
        assert any("fit no hypothesis" in w for w in d.warnings)
    # ... and a fuel sample in spec moves F2 down on every row, by 8 % of itself or more
    for r, d in zip(rows, after):
        c = on.diagnose(r, observations={"fuel_sample": "in_spec"})
        assert _p(c, "F2") <= 0.92 * _p(d, "F2")


def test_the_report_and_json_say_no_hypothesis_fits(foreign, tmp_path, run_cli):
    from fdi_expert.model.modelfile import dump_model
    model, kb, rows = foreign
    mpath = tmp_path / "a.yaml"
    mpath.write_text(dump_model(model.file))
    kpath = tmp_path / "kb.yaml"
    code, _out, err = run_cli("kb", "build", "--model", mpath, "--out", kpath)
    assert code == 0, err
    d = None
    for r in rows:
        snap = tmp_path / "s.json"
        snap.write_text(json.dumps({"measurements": r}))
        code, out, err = run_cli("diagnose", snap, "--model", mpath, "--kb", kpath,
                                 "--format", "json")
        assert code == 0, err
        d = json.loads(out)
        if d["p_mismatch"] >= 0.5:
            break
    assert d is not None and d["p_mismatch"] >= 0.5
    code, out, err = run_cli("diagnose", snap, "--model", mpath, "--kb", kpath)
    assert code == 0, err
    assert "NO HYPOTHESIS FITS" in out and "identify it on this engine" in out


def test_the_batch_call_gives_p_mismatch_as_one_snapshot_does(foreign):
    import pandas as pd

    from fdi_expert.diagnosis import Diagnoser
    model, kb, rows = foreign
    dx = Diagnoser(model, kb)
    frame = dx.diagnose_frame(pd.DataFrame(rows))
    assert list(frame.columns[-2:]) == ["p_mismatch", "note"]
    one = np.array([dx.diagnose(r).p_mismatch for r in rows])
    np.testing.assert_allclose(frame["p_mismatch"].to_numpy(), one, atol=1e-12, rtol=0)
    assert (frame["status"].astype(str)[one >= 0.5] == "anomaly").all()


def test_unexplained_channels_are_judged_against_the_networks_own_reading(kb):
    """The channels a row calls unexplained are those the network's most probable state does
    not explain, as without the node (the mixture's prior would make that state no fault)."""
    from fdi_expert.diagnosis import Diagnoser
    from fdi_expert.model import load_default_model
    model = load_default_model()
    on = Diagnoser(model, dataclasses.replace(kb, mismatch_prior=0.3))
    off = Diagnoser(model, dataclasses.replace(kb, mismatch_prior=0.0))
    rng = np.random.default_rng(4)
    z = rng.normal(0.0, 6.0, (400, len(kb.channels)))
    det = np.ones(len(z), dtype=bool)
    a, b = on.infer(z, det), off.infer(z, det)
    assert a["p_mismatch"].max() > 0.5 and (a["unexplained"] != 0).any()
    np.testing.assert_array_equal(a["unexplained"], b["unexplained"])


def test_the_monitor_gives_p_mismatch_per_row_whole_and_in_chunks(tmp_path):
    """A hold whose readings turn, at 600 s, to what no hypothesis gives together (every other
    exhaust 25 K up and down, the power 10 % up, the pump inlet pressure 20 % down): the
    results' p_mismatch column rises there and stays low before, the rows it puts at 0.5 or more
    are never normal, the note says so where no channel is named, the same in chunks as whole,
    and the report's reader reads the column back."""
    from test_monitor import hold

    from fdi_expert.arrays import nan0
    from fdi_expert.diagnosis import load_diagnoser
    from fdi_expert.io.series import write_csv
    from fdi_expert.monitor import Monitor
    from fdi_expert.monitor.status import MISMATCH_NOTE
    from fdi_expert.report.html import read_results
    dx = load_diagnoser()
    t, d = hold(dx.model, seconds=1200)
    late = t >= 600
    exhausts = sorted(c for c in d if c.startswith("exhaust_temp"))
    for i, ch in enumerate(exhausts):
        d[ch] = np.where(late, d[ch] + (25.0 if i % 2 else -25.0), d[ch])
    d["engine_power"] = np.where(late, d["engine_power"] * 1.10, d["engine_power"])
    d["pump_inlet_pressure"] = np.where(late, d["pump_inlet_pressure"] * 0.8,
                                        d["pump_inlet_pressure"])
    res = Monitor(dx).run(t, d)
    cols = res.columns()
    names = list(cols)
    assert names.index("p_mismatch") == names.index("note") - 1
    pm = res.p_mismatch
    det = res.status != "indeterminate"
    assert np.isnan(pm[~det]).all() and np.isfinite(pm[det]).all()
    assert ((pm[det] >= 0.0) & (pm[det] <= 1.0)).all()
    early = det & (t >= 300) & ~late
    assert early.any() and pm[early].max() < 0.05
    assert np.mean(pm[late & det] >= 0.5) > 0.9
    # never normal once it has lasted the monitor's on_s (the hysteresis every alarm has)
    first = float(t[np.flatnonzero(nan0(pm) >= 0.5)[0]])
    settled = t >= first + Monitor(dx).settings.on_s
    assert not (res.status[(nan0(pm) >= 0.5) & settled] == "normal").any()
    assert (pm[res.note == MISMATCH_NOTE] >= 0.5).all()
    mon = Monitor(dx)
    parts = [mon.update(t[a:a + 250], {k: v[a:a + 250] for k, v in d.items()})
             for a in range(0, t.size, 250)]
    np.testing.assert_allclose(np.concatenate([p.p_mismatch for p in parts]), pm, rtol=0,
                               atol=1e-12)
    out = tmp_path / "results.csv"
    write_csv(out, cols)
    back = read_results(out).result
    # (written to 8 significant digits)
    np.testing.assert_allclose(back.p_mismatch, pm, rtol=1e-7, atol=1e-12, equal_nan=True)
