"""The network that holds two engine faults at once (issue #20, part 1): ``network:
{max_faults: 2}`` in the knowledge base.

One node per fault in pgmpy (states ``absent`` and the fault's variants), the compiled engine
enumerating the states it allows (no fault, one fault, two engine faults, a sensor problem
alone); both must give the same posteriors, with and without checks' outcomes, and the
exported BIF/XMLBIF must read back to the same network. Pairs come from the physics: the
model's simulated signature of two faults is compared with the combination rule of the CPDs.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fdi_expert.errors import KnowledgeBaseError
from fdi_expert.knowledge.base import kb_from_data, load_kb
from fdi_expert.reasoning.compiled import compile_network, posterior


@pytest.fixture(scope="module")
def kb():
    from fdi_expert.diagnosis import default_kb_path
    return load_kb(default_kb_path())


@pytest.fixture(scope="module")
def kb2(kb):
    # without the mismatch node: with it every channel has one more parent, and pgmpy's
    # variable elimination on this network takes minutes a query (tests/test_mismatch.py
    # checks the node on this network with M observed)
    return dataclasses.replace(kb, max_faults=2, mismatch_prior=0.0)


@pytest.fixture(scope="module")
def net2(kb2):
    return compile_network(kb2)


@pytest.fixture(scope="module")
def bn2(net2, kb2):
    from fdi_expert.reasoning.network import to_pgmpy
    return to_pgmpy(net2, kb2.checks)


def _memberships(rng, n, channels):
    mu = rng.dirichlet([1.0, 3.0, 1.0], size=(n, channels))
    mu[1, 2] = np.nan                      # an unobserved channel
    mu[2, :4] = np.nan
    return mu


def test_the_network_states_are_no_fault_singles_and_engine_pairs(kb, net2):
    engine = [f for f in kb.faults if f.kind == "engine"]
    sensor = [f for f in kb.faults if f.kind == "sensor"]
    n_single = sum(len(f.variants) for f in (*engine, *sensor))
    n_pairs = sum(len(f.variants) * len(g.variants)
                  for i, f in enumerate(engine) for g in engine[i + 1:])
    assert len(net2.hypotheses) == 1 + n_single + n_pairs
    assert net2.max_faults == 2
    # a sensor problem comes alone: no pair holds one
    for members in net2.members:
        kinds = [kb.fault(f).kind for f, _v in members]
        assert len(members) <= 2 and ("sensor" not in kinds or len(members) == 1)
    assert abs(net2.prior.sum() - 1.0) < 1e-12
    # the marginals of a pair's faults both count it
    pair = next(h for h, m in enumerate(net2.members) if len(m) == 2)
    assert net2.to_fault[pair].sum() == 2 and net2.to_variant[pair].sum() == 2


def test_two_faults_are_rarer_than_one_by_about_a_faults_prior(kb, net2):
    single = {m[0][1]: h for h, m in enumerate(net2.members) if len(m) == 1}
    for h, members in enumerate(net2.members):
        if len(members) != 2:
            continue
        (f, v), (g, w) = members
        # P(v and w) / P(v alone) = prior(g) weight(w) / (1 - prior(g))
        pg = kb.fault(g).prior
        ww = next(x.weight for x in kb.fault(g).variants if x.id == w)
        assert net2.prior[h] / net2.prior[single[v]] == pytest.approx(pg * ww / (1 - pg),
                                                                       rel=1e-12)
        assert net2.prior[h] < min(net2.prior[single[v]], net2.prior[single[w]])


def test_one_fault_at_a_time_is_the_default_and_unchanged(kb):
    data = {"schema_version": 1, "kind": "fdi-expert-knowledge-base", "channels": ["engine_power"],
            "faults": [{"id": "F3", "name": "clog", "prior": 0.02,
                        "variants": [{"id": "F3", "symptoms": {"engine_power": {
                            "direction": "decrease", "strength": 0.5}},
                            "provenance": {"source": "simulation"}}]}]}
    one = kb_from_data(data, path="kb.yaml")
    assert one.max_faults == 1
    explicit = kb_from_data({**data, "network": {"max_faults": 1}}, path="kb.yaml")
    a, b = compile_network(one), compile_network(explicit)
    assert a.hypotheses == b.hypotheses and np.array_equal(a.joint_cpt, b.joint_cpt)
    # the shipped knowledge base: the paper's single-fault network
    net = compile_network(kb)
    assert net.max_faults == 1 and all(len(m) == 1 for m in net.members[1:])
    assert net.prior[0] == pytest.approx(1.0 - sum(f.prior for f in kb.faults
                                                   if f.kind != "condition"))


def test_an_expert_layer_sets_max_faults_for_the_base_it_builds(model, tmp_path):
    import yaml

    from fdi_expert.knowledge.build import build_checked
    from fdi_expert.resources import shipped
    layer = yaml.safe_load(shipped("knowledge/expert.yaml").read_text())
    layer["network"] = {"max_faults": 2}
    p = tmp_path / "expert.yaml"
    p.write_text(yaml.safe_dump(layer, sort_keys=False))
    kb0 = load_kb(shipped("knowledge/injection.yaml"))
    text, built = build_checked(model, str(p), out=str(tmp_path / "kb.yaml"),
                                channels=kb0.channels)
    assert built.max_faults == 2
    (tmp_path / "kb.yaml").write_text(text)
    assert load_kb(tmp_path / "kb.yaml").max_faults == 2


@pytest.mark.parametrize("value", [0, 3, "two", 1.5])
def test_a_bad_max_faults_is_a_one_line_error_naming_the_key(value):
    data = {"schema_version": 1, "kind": "fdi-expert-knowledge-base", "channels": ["engine_power"],
            "network": {"max_faults": value},
            "faults": [{"id": "F3", "name": "clog", "prior": 0.02,
                        "variants": [{"id": "F3", "symptoms": {}}]}]}
    with pytest.raises(KnowledgeBaseError, match="max_faults") as e:
        kb_from_data(data, path="kb.yaml")
    assert "\n" not in str(e.value) and "kb.yaml" in str(e.value)


def test_pgmpy_one_node_per_fault_gives_the_compiled_posteriors(net2, bn2):
    from fdi_expert.reasoning.network import ALLOWED, CONDITIONS, pgmpy_posterior
    assert set(net2.faults) <= set(bn2.nodes()) and ALLOWED in bn2.nodes()
    assert "H" not in bn2.nodes()
    rng = np.random.default_rng(5)
    mu = _memberships(rng, 4, len(net2.channels))
    joint = posterior(net2, mu)
    for i in range(len(mu)):
        ref_h = pgmpy_posterior(bn2, mu[i], net2.channels, net=net2)
        ref_c = pgmpy_posterior(bn2, mu[i], net2.channels, node=CONDITIONS)
        np.testing.assert_allclose(joint[i].sum(axis=1), ref_h, atol=1e-9, rtol=0)
        np.testing.assert_allclose(joint[i].sum(axis=0), ref_c, atol=1e-9, rtol=0)


def test_checks_outcomes_give_the_same_posteriors_in_pgmpy(kb2, net2, bn2):
    from fdi_expert.reasoning.checks import compile_checks, log_evidence
    from fdi_expert.reasoning.network import check_node, pgmpy_posterior
    cc = compile_checks(kb2.checks, net2)
    rng = np.random.default_rng(9)
    mu = _memberships(rng, 3, len(net2.channels))
    fault_checks = [c for c in kb2.checks if c.about == "faults"]
    for i, chk in enumerate(fault_checks[:3]):
        obs = {chk.id: chk.outcomes[0]}
        joint = posterior(net2, mu[i:i + 1], log_evidence(cc, obs))[0]
        ref = pgmpy_posterior(bn2, mu[i], net2.channels, net=net2,
                              evidence={check_node(chk.id): chk.outcomes[0]})
        np.testing.assert_allclose(joint.sum(axis=1), ref, atol=1e-9, rtol=0)


def test_a_check_under_two_faults_has_the_row_of_the_one_it_looks_for(kb2):
    from fdi_expert.reasoning.checks import state_likelihood
    chk = kb2.check("filter_dp_reading")
    clog = chk.likelihood("F3", "F3")
    assert state_likelihood(chk, (("F1", "F1.cyl2.decrease"), ("F3", "F3"))) == clog
    assert state_likelihood(chk, (("F3", "F3"), ("F6", "F6"))) == clog
    assert state_likelihood(chk, (("F3", "F3"),)) == clog


def test_the_exported_network_reads_back_to_the_same_posteriors(net2, bn2, tmp_path):
    from fdi_expert.reasoning.network import pgmpy_posterior, read_network, write_network
    rng = np.random.default_rng(2)
    mu = _memberships(rng, 3, len(net2.channels))
    path = tmp_path / "pairs.xml"
    write_network(bn2, path, fmt="xmlbif")
    back = read_network(path)
    for i in range(len(mu)):
        np.testing.assert_allclose(pgmpy_posterior(back, mu[i], net2.channels, net=net2),
                                   posterior(net2, mu[i:i + 1])[0].sum(axis=1),
                                   atol=1e-9, rtol=0)


def test_kb_compile_names_one_node_per_fault(tmp_path, kb, capsys):
    import yaml

    from fdi_expert.cli import main
    from fdi_expert.diagnosis import default_kb_path
    data = yaml.safe_load(default_kb_path().read_text())
    data["network"] = {"max_faults": 2}
    p = tmp_path / "pairs.yaml"
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    assert main(["kb", "compile", str(p), "--bif", str(tmp_path / "pairs.bif")]) == 0
    out = capsys.readouterr()
    assert "one node per fault" in out.out and (tmp_path / "pairs.bif").stat().st_size > 0


# --- the diagnosis on snapshots of two faults ------------------------------------------------

@pytest.fixture(scope="module")
def clog_then_injector(model):
    from fdi_expert.model.simulate import load_scenario, simulate
    from fdi_expert.resources import shipped
    sc = load_scenario(shipped("scenarios/clog-then-injector.yaml"), model)
    runs = []
    for seed in (3, 11, 19):
        s = simulate(model, dataclasses.replace(sc, seed=seed))
        runs.append(s)
    return runs


@pytest.mark.parametrize("max_faults", [1, 2])
def test_snapshots_of_a_clog_and_an_injector_name_both_with_pairs(model, kb, clog_then_injector,
                                                                  max_faults):
    """Each 1 Hz row diagnosed as a snapshot (no memories): after the injector fault comes
    (1200 s, ramp 30 s), both faults at >= 0.5 in most rows with pairs; never with one fault
    at a time (one hypothesis explains the rows)."""
    from fdi_expert.diagnosis import Diagnoser
    dx = Diagnoser(model, dataclasses.replace(kb, max_faults=max_faults))
    for s in clog_then_injector:
        t = np.asarray(s["time"])
        frame = dx.diagnose_frame({k: v for k, v in s.items()
                                   if k != "time" and np.asarray(v).dtype.kind == "f"})
        late = t >= 1400
        both = ((frame["p_F3"] >= 0.5) & (frame["p_F1"] >= 0.5)).to_numpy()[late]
        early = ((t >= 600) & (t < 1200))
        clog_alone = ((frame["p_F3"] >= 0.5) & (frame["p_F1"] < 0.5)).to_numpy()[early]
        assert clog_alone.mean() >= 0.85
        if max_faults == 2:
            assert both.mean() >= 0.8
        else:
            assert both.mean() == 0.0


def test_a_diagnosis_with_pairs_ranks_each_fault_by_its_marginal(model, kb, clog_then_injector):
    from fdi_expert.diagnosis import Diagnoser
    dx = Diagnoser(model, dataclasses.replace(kb, max_faults=2))
    s = clog_then_injector[0]
    t = np.asarray(s["time"])
    i = int(np.flatnonzero(t >= 2000)[0])
    d = dx.diagnose({k: float(np.asarray(v)[i]) for k, v in s.items()
                     if k != "time" and np.asarray(v).dtype.kind == "f"})
    top = {r.fault: r for r in d.ranking}
    assert d.status == "fault"
    assert top["F3"].probability >= 0.5 and top["F1"].probability >= 0.5
    assert top["F1"].detail == {"cylinder": 2, "direction": "decrease"}
    # marginals: several faults can each be near 1, so they need not sum to 1
    assert sum(r.probability for r in d.ranking) > 1.0


def test_a_table_of_results_gives_the_marginals_of_the_full_posterior(model, kb,
                                                                       clog_then_injector):
    """diagnose_frame takes the faults' marginals without the posterior over every hypothesis
    (172 with pairs): the same probabilities as evaluate() to 1e-12, the same statuses."""
    from fdi_expert.diagnosis import STATUSES, Diagnoser
    dx = Diagnoser(model, dataclasses.replace(kb, max_faults=2))
    s = clog_then_injector[1]
    data = {k: np.asarray(v, dtype=float) for k, v in s.items()
            if k != "time" and np.asarray(v).dtype.kind == "f"}
    ev = dx.evaluate(data)
    frame = dx.diagnose_frame(data)
    for k, f in enumerate(dx.faults):
        np.testing.assert_allclose(frame[f"p_{f}"].to_numpy(), ev.p_fault[:, k], atol=1e-12,
                                   rtol=0)
    np.testing.assert_allclose(frame["p_no_fault"].to_numpy(), ev.p_no_fault, atol=1e-12,
                               rtol=0)
    assert list(frame["status"].astype(str)) == [STATUSES[c] for c in ev.status]


def test_one_engine_fault_and_a_sensor_problem_export_the_states_the_engine_holds():
    """A sensor problem comes alone whatever else the base holds: the exported network counts
    it apart from the engine faults (a review found it allowing F3 with S1 here)."""
    from fdi_expert.reasoning.network import pgmpy_posterior, to_pgmpy
    prov = {"source": "simulation"}
    data = {"schema_version": 1, "kind": "fdi-expert-knowledge-base",
            "channels": ["engine_power", "exhaust_temp_cyl1"], "network": {"max_faults": 2},
            "faults": [
                {"id": "F3", "name": "clog", "prior": 0.02, "variants": [
                    {"id": "F3", "provenance": prov, "symptoms": {
                        "engine_power": {"direction": "decrease", "strength": 0.6}}}]},
                {"id": "S1", "name": "drift", "prior": 0.01, "kind": "sensor", "variants": [
                    {"id": "S1.t1", "provenance": prov, "symptoms": {
                        "exhaust_temp_cyl1": {"direction": "increase", "strength": 0.8}}}]}]}
    net = compile_network(kb_from_data(data, path="kb.yaml"))
    assert [m for m in net.members] == [(), (("F3", "F3"),), (("S1", "S1.t1"),)]
    bn = to_pgmpy(net)
    mu = np.array([[0.7, 0.3, 0.0], [0.0, 0.2, 0.8]])
    np.testing.assert_allclose(pgmpy_posterior(bn, mu, net.channels, net=net),
                               posterior(net, mu[None])[0].sum(axis=1), atol=1e-12, rtol=0)


def test_a_plus_in_an_id_is_refused_and_max_faults_is_checked(kb):
    data = {"schema_version": 1, "kind": "fdi-expert-knowledge-base", "channels": ["engine_power"],
            "faults": [{"id": "F3+F6", "name": "clog", "prior": 0.02,
                        "variants": [{"id": "F3", "symptoms": {}}]}]}
    with pytest.raises(KnowledgeBaseError, match=r"holds '\+'"):
        kb_from_data(data, path="kb.yaml")
    with pytest.raises(ValueError, match="max_faults"):
        compile_network(kb, max_faults=3)


def test_the_diagnosis_gives_each_ambiguity_groups_probability(model, kb, clog_then_injector):
    """``groups``: P(any fault of the group). One fault at a time it is the sum of the
    members' probabilities; with two at once both faults of a clog + injector snapshot are
    there, and a pair of two members of a group is counted once."""
    import json

    from fdi_expert.diagnosis import Diagnoser, load_diagnoser
    from fdi_expert.resources import shipped
    one = load_diagnoser()
    leak = one.diagnose(json.loads(shipped("examples/fuel-leak.json").read_text()))
    d = leak.to_dict()
    by = {tuple(g["faults"]): g["probability"] for g in d["groups"]}
    p = {r["fault"]: r["probability"] for r in d["ranking"]}
    assert by[("F4", "F5", "F6")] == pytest.approx(p["F4"] + p["F5"] + p["F6"], abs=1e-12)
    assert [g["probability"] for g in d["groups"]] == sorted(by.values(), reverse=True)
    dx = Diagnoser(model, dataclasses.replace(kb, max_faults=2))
    s = clog_then_injector[0]
    i = int(np.flatnonzero(np.asarray(s["time"]) >= 2000)[0])
    two = dx.diagnose({k: float(np.asarray(v)[i]) for k, v in s.items()
                       if k != "time" and np.asarray(v).dtype.kind == "f"}).to_dict()
    by = {tuple(g["faults"]): g["probability"] for g in two["groups"]}
    assert by[("F1",)] >= 0.5 and by[("F3",)] >= 0.5
    assert all(0.0 <= x <= 1.0 + 1e-12 for x in by.values())


@pytest.mark.parametrize("seed", [3, 4, 5])
def test_a_snapshot_of_two_faults_sizes_both_together(model, kb2, seed):
    """The clog at 15 % and cylinder 2 injecting 10 % less, one snapshot at 1500 rpm of the
    model's own engine: with two faults at once both are probable and each is sized with the
    other's effect taken out of the residuals (measured: F3 14.2-15.6 %, F1 10.0-10.5 %, each
    interval holding the truth at these seeds); one fault at a time, F3 is not even sized."""
    from fdi_expert.diagnosis import Diagnoser, load_diagnoser
    from fdi_expert.evaluate.engines import truth_engine
    from fdi_expert.evaluate.physics import Conditions
    from fdi_expert.faults import FaultSpec
    dx = load_diagnoser()
    pairs = Diagnoser(dx.model, kb2)
    truth = truth_engine("reference", model, seed=3)
    speed = np.full(1, 1500.0)
    d = truth.measure(time=np.zeros(1), speed=speed, rack=truth.propeller_rack(speed),
                      faults=[(FaultSpec("F3"), 0.15),
                              (FaultSpec("F1", cylinder=2, direction="decrease"), 0.10)],
                      conditions=Conditions(), rng=np.random.default_rng(seed),
                      independent=True)
    snap = {"time": 0.0, "measurements": {k: float(v[0]) for k, v in d.items()}}
    got = {r.fault: r for r in pairs.diagnose(snap).ranking}
    for f, true in (("F3", 0.15), ("F1", 0.10)):
        assert got[f].probability >= 0.5
        sev = got[f].severity
        assert sev is not None and abs(sev.now - true) <= 0.02
        assert sev.low <= true <= sev.high
    assert got["F1"].detail == {"cylinder": 2, "direction": "decrease"}
    one = {r.fault: r for r in dx.diagnose(snap).ranking}
    assert one["F3"].probability < 0.2 and one["F3"].severity is None


def test_the_second_fault_is_chosen_by_its_groups_probability(kb, kb2):
    """F4, F5 and F6 are one signature: with the clog and a loss of delivery both certain, the
    group holds 1.00 while F6 alone holds 0.50 and F4, F5 0.25 each. The fault sized beside F3
    is the group's most probable member (F6), by the group's probability; beside a member of
    that group the others are not a second fault (one parameter); one fault at a time, none."""
    from fdi_expert.diagnosis import Diagnoser, load_diagnoser
    dx = load_diagnoser()
    pairs = Diagnoser(dx.model, kb2)
    hyp = pairs.net.hypotheses
    post = np.zeros(len(hyp))
    for h, p in (("F3+F6", 0.5), ("F3+F4", 0.25), ("F3+F5", 0.25)):
        post[hyp.index(h)] = p
    assert pairs.second_fault("F3", post) == "F6"
    assert pairs.second_fault("F6", post) == "F3"
    only = np.zeros(len(hyp))
    for h, p in (("F6", 0.5), ("F4", 0.25), ("F5", 0.25)):
        only[hyp.index(h)] = p
    assert pairs.second_fault("F6", only) is None
    low = np.zeros(len(hyp))
    low[hyp.index("F3")], low[hyp.index("F3+F6")] = 0.6, 0.4
    assert pairs.second_fault("F3", low) is None
    assert dx.second_fault("F3", np.full(len(dx.net.hypotheses), 1.0 / len(dx.net.hypotheses))) \
        is None
