"""The knowledge base: validation errors, schema, isolability, the pgmpy network and its
compiled twin, the fuzzy rules and skfuzzy's ControlSystem, the knowledge editor's workflow."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from fdi_expert.core.yamlio import dump_yaml, parse_yaml, to_plain
from fdi_expert.errors import KnowledgeBaseError
from fdi_expert.knowledge.base import kb_from_data, load_kb
from fdi_expert.knowledge.isolability import isolability
from fdi_expert.reasoning.compiled import compile_network, posterior
from fdi_expert.reasoning.fuzzy import memberships
from fdi_expert.reasoning.rules import activations, compile_rules
from fdi_expert.resources import shipped
from fdi_expert.signatures import signature_table

KB_PATH = shipped("knowledge/injection.yaml")


@pytest.fixture(scope="module")
def kb():
    return load_kb(KB_PATH)


@pytest.fixture(scope="module")
def bn(kb):
    from fdi_expert.reasoning.network import to_pgmpy
    return to_pgmpy(compile_network(kb))


# -- validation -------------------------------------------------------------------------------

def test_shipped_kb_checks_and_reports_the_f456_group(run_cli):
    code, out, err = run_cli("kb", "check", KB_PATH)
    assert code == 0, err
    assert "ok, knowledge base (8 faults, 39 variants, 11 channels)" in out
    assert "faults F4, F5, F6 cannot be told apart" in err
    assert "variant F3 rests on a single symptom" in err


_F1 = "- id: F1\n  name: faulty injector\n"
_BAD = [
    ("prior-range", lambda t: t.replace("prior: 0.02", "prior: 1.5", 1),
     r"kb\.yaml:\d+: faults\[F1\]\.prior: 1\.5 is not allowed; expected a number within \[0, 1\]"),
    ("yes-for-number", lambda t: t.replace("prior: 0.02", "prior: yes", 1),
     r"faults\[F1\]\.prior: expected a number, got bool True \(YAML reads yes, no, on, off as "
     r"true/false: write the number\)"),
    ("exponent-without-dot", lambda t: t.replace("prior: 0.02", "prior: 5e-3", 1),
     r"faults\[F1\]\.prior: expected a number, got str '5e-3' \(YAML 1\.1 reads 5e-3, without "
     r"a dot, as text: write 5\.0e-3 or 0\.005\)"),
    ("yes-for-text", lambda t: t.replace("  outcomes:\n  - high\n  - normal\n",
                                         "  outcomes: [yes, no]\n", 1),
     r"checks\[filter_dp_reading\]\.outcomes\[0\]: expected text, got bool True \(YAML reads "
     r"yes, no, on, off, true and false as true/false: quote the word, 'yes', to mean text\)"),
    ("strength-range", lambda t: t.replace("strength: 0.95", "strength: -0.2", 1),
     r"faults\[F1\]\.variants\[F1\.cyl1\.increase\]\.symptoms\.exhaust_temp_cyl1\.strength: "
     r"-0\.2 is not allowed; expected a number within \[0, 1\]"),
    ("false-alarm-range", lambda t: t.replace("default: 0.0005", "default: 1.01", 1),
     r"false_alarm\.default: 1\.01 is not allowed; expected a number within \[0, 0\.49\]"),
    ("unknown-channel", lambda t: t.replace("  exhaust_temp_cyl1:\n", "  exhaust_temp_cyl7:\n", 1),
     r"unknown channel 'exhaust_temp_cyl7'; known: .*exhaust_temp_cyl1\.\.6"),
    ("unknown-key", lambda t: t.replace("name: injection", "name: injection\nbogus: 1", 1),
     r"kb\.yaml:\d+: bogus: unknown key"),
    ("unknown-fault-key", lambda t: t.replace(_F1, _F1 + "  severity: 3\n", 1),
     r"faults\[F1\]\.severity: unknown key; expected one of check_first, description"),
    ("duplicate-key", lambda t: t.replace("name: injection", "name: injection\nname: again", 1),
     r"duplicate key 'name'"),
    ("duplicate-fault-id", lambda t: t.replace("- id: F2\n", "- id: F1\n", 1),
     r"kb\.yaml:\d+: faults\[F1\]\.id: duplicate fault id 'F1' \(first at line \d+\)"),
    ("duplicate-variant-id", lambda t: t.replace("id: F1.cyl1.decrease", "id: F1.cyl1.increase", 1),
     r"faults\[F1\]\.variants\[F1\.cyl1\.increase\]\.id: duplicate variant id 'F1\.cyl1\.increase' "
     r"\(first at line \d+\)"),
    ("alias-bomb", lambda t: "a: &a [1,2,3,4,5,6,7,8,9]\n" + "".join(
        f"{c}: &{c} [{','.join(['*' + chr(ord(c) - 1)] * 9)}]\n" for c in "bcdefghijklm"),
     r"expands to more than 1,000,000 nodes"),
]


@pytest.mark.parametrize(("edit", "match"), [c[1:] for c in _BAD], ids=[c[0] for c in _BAD])
def test_bad_kb_errors_name_file_line_and_key(tmp_path, edit, match):
    text = KB_PATH.read_text(encoding="utf-8")
    p = tmp_path / "kb.yaml"
    p.write_text(edit(text), encoding="utf-8")
    with pytest.raises(KnowledgeBaseError, match=match):
        load_kb(p)


def _set(path, value):
    def edit(data):
        t = data
        for k in path[:-1]:
            t = t[k]
        if value is None:
            del t[path[-1]]
        else:
            t[path[-1]] = value
    return edit


@pytest.mark.parametrize(("edit", "match"), [
    (_set(("faults", 2, "variants", 0, "symptoms"), {}),
     r"kb\.yaml: faults\[F3\]\.variants\[F3\]\.symptoms: a variant needs at least one symptom"),
    (_set(("faults", 2, "variants"), []), r"faults\[F3\]\.variants: expected a list of at least 1 item\(s\), got 0"),
    (_set(("faults", 2, "variants"), None), r"faults\[F3\]\.variants: missing"),
    (_set(("faults", 0, "prior"), None), r"faults\[F1\]\.prior: missing"),
    (_set(("faults", 0, "variants", 0, "weight"), 0.5), r"faults\[F1\]\.variants: variant weights of 'F1' sum to 1\.41667; expected 1"),
    (_set(("candidate_sensors", 0, "symptoms"), {"F9": "increase"}),
     r"candidate_sensors\[fuel_flow\]\.symptoms\.F9: unknown key; expected one of C1, F1, F2"),
    (_set(("schema_version",), 2), r"schema_version: version 2 is not supported; expected 1"),
], ids=["no-symptom", "no-variant", "variants-missing", "prior-missing", "weights", "candidate-fault",
        "schema-version"])
def test_structural_errors_name_the_key_path(edit, match):
    data = to_plain(parse_yaml(KB_PATH.read_text(encoding="utf-8"), source="kb.yaml",
                               error=KnowledgeBaseError))
    edit(data)
    with pytest.raises(KnowledgeBaseError, match=match):
        kb_from_data(data, path="kb.yaml")


def test_kb_check_on_a_bad_file_is_one_line_exit_2(run_cli, tmp_path):
    p = tmp_path / "kb.yaml"
    p.write_text(KB_PATH.read_text(encoding="utf-8").replace("prior: 0.02", "prior: 7", 1))
    code, out, err = run_cli("kb", "check", p)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"fdi-expert: error: {p}:") and "faults[F1].prior: 7 is not allowed" in err


def test_kb_survives_dump_and_load_unchanged(kb, tmp_path):
    text = KB_PATH.read_text(encoding="utf-8")
    p = tmp_path / "again.yaml"
    p.write_text(dump_yaml(to_plain(parse_yaml(text, source="kb", error=KnowledgeBaseError))))
    again = load_kb(p)
    assert again.faults == kb.faults and again.channels == kb.channels
    assert again.false_alarm == kb.false_alarm and again.candidate_sensors == kb.candidate_sensors


def test_json_schema_accepts_the_shipped_kb_and_rejects_broken_ones(run_cli):
    import jsonschema
    code, out, err = run_cli("kb", "schema")
    assert code == 0, err
    schema = json.loads(out)
    jsonschema.Draft202012Validator.check_schema(schema)
    data = to_plain(parse_yaml(KB_PATH.read_text(encoding="utf-8"), source="kb",
                               error=KnowledgeBaseError))
    jsonschema.validate(data, schema)
    for path, value in [(("faults", 0, "prior"), 1.5), (("faults", 0, "name"), 3),
                        (("channels", 0), "exhaust_temp_cyl7"), (("bogus",), 1)]:
        bad = json.loads(json.dumps(data))
        target = bad
        for k in path[:-1]:
            target = target[k]
        target[path[-1]] = value
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(bad, schema)


# -- the KB reproduces the signature table; isolability ------------------------------------------

def test_shipped_kb_reproduces_the_signature_table(kb, model):
    by_id = {v.id: v for v in kb.variants}
    from fdi_expert.knowledge.build import variant_id
    for sig in signature_table(model):
        v = by_id[variant_id(sig.spec)]
        for ch in kb.channels:
            sym = {s.channel: s.direction for s in v.symptoms}.get(ch)
            if v.provenance.get("expert") and sig.symptoms[ch] == "0":
                continue                               # the LHV row's expert additions
            assert {"+": "increase", "-": "decrease", "0": None}[sig.symptoms[ch]] == sym, (v.id, ch)


def test_isolability_is_sign_aware_and_groups_f4_f5_f6(kb, run_cli):
    iso = isolability(kb)
    assert [g for g in iso.groups if len(g) > 1] == [("F4", "F5", "F6")]
    assert iso.isolable["F1"]["F2"] and not iso.isolable["F4"]["F6"]
    assert iso.detectability["F1"]["exhaust_temp_cyl1"] == "±"
    assert iso.detectability["F3"]["fuel_filter_inlet_pressure"] == "+"
    full = [s.sensor for s in iso.splits[("F4", "F5", "F6")] if s.complete]
    assert "fuel_flow + lift_pump_outlet_pressure" in full
    code, out, err = run_cli("kb", "isolability", "--format", "json")
    assert code == 0, err
    assert ["F4", "F5", "F6"] in json.loads(out)["groups"]


def test_opposite_directions_on_the_same_channels_are_isolable(kb):
    data = to_plain(parse_yaml(KB_PATH.read_text(encoding="utf-8"), source="kb",
                               error=KnowledgeBaseError))
    f5 = next(f for f in data["faults"] if f["id"] == "F5")
    for s in f5["variants"][0]["symptoms"].values():
        s["direction"] = "increase"
    iso = isolability(kb_from_data(data, path="kb.yaml"))
    assert iso.isolable["F5"]["F4"] and not iso.isolable["F4"]["F6"]
    assert ("F4", "F6") in iso.groups and ("F5",) in iso.groups


# -- the network: pgmpy and the compiled engine ---------------------------------------------------

def _random_evidence(net, rng, n):
    mu = rng.dirichlet([0.7, 0.7, 0.7], size=(n, len(net.channels)))
    mu[rng.random((n, len(net.channels))) < 0.15] = np.nan             # some unobserved
    return mu


def test_compiled_posterior_equals_pgmpy_exact_inference(kb, bn):
    from fdi_expert.reasoning.network import CONDITIONS, HYPOTHESIS, pgmpy_posterior
    net = compile_network(kb)
    rng = np.random.default_rng(20261212)
    mu = _random_evidence(net, rng, 25)
    mu[0] = np.nan                                                    # no evidence at all
    ours = posterior(net, mu)                                        # (n, H, C) joint
    assert ours.shape == (len(mu), len(net.hypotheses), len(net.conditions))
    for i in range(len(mu)):
        ref_h = pgmpy_posterior(bn, mu[i], net.channels, node=HYPOTHESIS)
        ref_c = pgmpy_posterior(bn, mu[i], net.channels, node=CONDITIONS)
        assert np.max(np.abs(ours[i].sum(axis=1) - ref_h)) <= 1e-9
        assert np.max(np.abs(ours[i].sum(axis=0) - ref_c)) <= 1e-9
    assert np.allclose(ours[0].sum(axis=1), net.prior)
    assert np.allclose(ours[0].sum(axis=0), net.condition_prior)


@pytest.mark.parametrize("fmt", ["bif", "xmlbif"])
def test_network_export_reads_back_with_the_same_posteriors(kb, run_cli, tmp_path, fmt):
    from fdi_expert.reasoning.network import CONDITIONS, HYPOTHESIS, pgmpy_posterior, read_network
    out = tmp_path / f"net.{fmt}"
    code, _, err = run_cli("kb", "compile", KB_PATH, f"--{fmt}", out)
    assert code == 0, err
    back = read_network(out, fmt=fmt)
    assert back.check_model()
    net = compile_network(kb)
    mu = _random_evidence(net, np.random.default_rng(7), 3)
    ours = posterior(net, mu)
    for i in range(len(mu)):
        for node, axis in ((HYPOTHESIS, 1), (CONDITIONS, 0)):
            ref = pgmpy_posterior(back, mu[i], net.channels, node=node)
            assert np.max(np.abs(ref - ours[i].sum(axis=axis))) <= 1e-9


# -- fuzzy rules: compiled numpy vs skfuzzy's ControlSystemSimulation ---------------------------

def test_compiled_rules_equal_skfuzzy_control_system(kb):
    from skfuzzy import control as ctrl

    from fdi_expert.reasoning.rules import to_skfuzzy
    rules = compile_rules(kb)
    universe = np.round(np.linspace(-10, 10, 2001), 10)            # z on a 0.01 grid
    system, consequents = to_skfuzzy(kb, universe=universe)
    sim = ctrl.ControlSystemSimulation(system)
    rng = np.random.default_rng(3)
    used = sorted({s.channel for v in kb.variants for s in v.symptoms})
    worst, strongest = 0.0, 0.0
    for i in range(40):
        v = kb.variants[i % len(kb.variants)]
        z = rng.normal(0, 1, len(kb.channels))
        for s in v.symptoms:                                       # make this rule fire
            z[kb.channels.index(s.channel)] = rng.uniform(2, 7) * (1 if s.direction == "increase" else -1)
        z = np.clip(np.round(z, 2), -10, 10)
        for ch in used:
            sim.input[ch] = z[kb.channels.index(ch)]
        sim.compute()
        ref = np.array([consequents[r].terms["present"].membership_value[sim] for r in rules.variants])
        ours = activations(rules, memberships(z[None], **kb.membership))[0]
        worst = max(worst, float(np.max(np.abs(ours - ref))))
        strongest = max(strongest, float(ours.max()))
    assert worst <= 1e-9
    assert strongest > 0.5                                         # the comparison saw real firing


def test_rules_ignore_unobserved_channels(kb):
    rules = compile_rules(kb)
    mu = memberships(np.full((1, len(kb.channels)), -6.0), **kb.membership)
    mu[0, 0] = np.nan                                              # power unobserved
    act = activations(rules, mu)[0]
    f4 = rules.variants.index("F4")
    assert act[f4] == pytest.approx(np.mean([s.strength for s in kb.fault("F4").variants[0].symptoms])
                                    * mu[0, 1, 0])


# -- the knowledge editor's workflow (knowledge/README.md), without touching code ----------------

def test_editor_workflow(run_cli, model, tmp_path):
    import re

    from fdi_expert.channels import ESTIMATED
    from fdi_expert.model.equations import HEALTHY
    readme = shipped("knowledge/README.md").read_text(encoding="utf-8")
    block = re.search(r"```yaml\n(.*?)```", readme, re.S).group(1)
    expert = shipped("knowledge/expert.yaml").read_text(encoding="utf-8")
    head, tail = expert.split("\ncandidate_sensors:", 1)
    indent = len(block) - len(block.lstrip(" "))
    added = "\n".join(line[indent - 2:] for line in block.rstrip().splitlines())
    (tmp_path / "expert.yaml").write_text(f"{head}\n{added}\ncandidate_sensors:{tail}")
    kb = tmp_path / "injection.yaml"
    code, _, err = run_cli("kb", "build", "--expert", tmp_path / "expert.yaml", "--out", kb)
    assert code == 0, err
    code, out, err = run_cli("kb", "check", kb)
    assert code == 0 and "ok, knowledge base (9 faults, 40 variants" in out, err
    code, out, err = run_cli("kb", "isolability", kb, "--format", "json")
    assert all(json.loads(out)["isolable"]["S2"].values())
    e = model.estimate(engine_speed=[1500.0], rack_position=[70.0], variation=HEALTHY)
    meas = {"engine_speed": 1500.0, "rack_position": 70.0,
            **{ch: float(e[ch][0]) for ch in ESTIMATED}}
    meas["pump_inlet_pressure"] += 0.12                            # the drift: +0.12 bar, 8 sigma
    snap = tmp_path / "snapshot-with-drift.json"
    snap.write_text(json.dumps({"measurements": meas}))
    code, out, err = run_cli("diagnose", snap, "--kb", kb, "--format", "json")
    assert code == 0, err
    d = json.loads(out)
    # a sensor fault (kind: sensor) is ranked first among the sensor problems; the engine is
    # reported healthy: a drifting transmitter is never an engine fault
    assert d["status"] == "normal"
    top = d["sensor_problems"][0]
    assert top["fault"] == "S2" and top["probability"] > 0.5
    assert top["detail"] == {"channel": "pump_inlet_pressure", "direction": "increase"}
    assert any("sensor problem probable" in w and "drifting fuel pressure sensor" in w
               for w in d["warnings"])
    code, out, _ = run_cli("diagnose", snap, "--kb", kb)
    assert "test gauge" in out                                    # its check_first is shown


def _expert_copy(tmp_path, old: str, new: str):
    text = shipped("knowledge/expert.yaml").read_text(encoding="utf-8")
    assert old in text
    (tmp_path / "knowledge").mkdir(exist_ok=True)
    p = tmp_path / "knowledge" / "expert.yaml"
    p.write_text(text.replace(old, new, 1), encoding="utf-8")
    return p, text.replace(old, new, 1).splitlines().index(new.splitlines()[0]) + 1


def test_kb_build_takes_the_expert_layer_of_the_current_directory_and_says_which(run_cli,
                                                                                 tmp_path):
    """In a checkout whose knowledge/expert.yaml was edited, 'kb build' builds from it (it
    used to build from the installed copy, silently), and names the layer and the model."""
    _expert_copy(tmp_path, "  - id: F1\n    prior: 0.02\n", "  - id: F1\n    prior: 0.03\n")
    code, _, err = run_cli("kb", "build", "--out", "knowledge/injection.yaml", cwd=tmp_path)
    assert code == 0, err
    built = load_kb(tmp_path / "knowledge" / "injection.yaml")
    assert built.fault("F1").prior == 0.03
    assert re.search(r"wrote knowledge/injection\.yaml from the expert layer "
                     r"knowledge/expert\.yaml \(this directory's\) and the model \S+"
                     r"reference-engine\.yaml \(the shipped one\)", err), err
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    code, _, err = run_cli("kb", "build", "--out", "kb.yaml", cwd=elsewhere)
    assert code == 0 and re.search(r"from the expert layer \S+expert\.yaml \(the shipped "
                                   r"one\)", err), err
    assert load_kb(elsewhere / "kb.yaml").fault("F1").prior == 0.02


def test_priors_summing_to_one_are_named_in_the_expert_layer(run_cli, tmp_path):
    p, line = _expert_copy(tmp_path, "    prior: 0.02\n", "    prior: 0.95\n")
    code, out, err = run_cli("kb", "build", "--expert", p, "--out", tmp_path / "kb.yaml")
    assert code == 2 and err.count("\n") == 1, err
    assert f"{p}:{line}: faults[F1].prior: the fault priors sum to 1.07 with this one (0.95, " \
        "the largest); expected a sum below 1" in err, err
    assert not (tmp_path / "kb.yaml").exists()



# -- one channel's CPD row: a fault's symptom and a condition's on it ------------------------------

def test_a_cpd_row_is_a_distribution_and_opposite_effects_cancel_in_a_third():
    from fdi_expert.reasoning.compiled import CANCEL_SHARE, _cpd_row
    assert CANCEL_SHARE == pytest.approx(1 / 3)
    grid = np.linspace(0.0, 1.0, 11)
    for s in grid:
        for sc in grid:
            for a in (0.0, 0.0005, 0.05, 0.49):
                for h, k in (((0, s), None), ((0, s), (0, sc)), ((0, s), (2, sc)),
                             ((2, s), (0, sc)), (None, None)):
                    row = _cpd_row([h] if h else [], k, a)
                    assert row.min() >= -1e-12 and row.sum() == pytest.approx(1.0), (h, k, a)
    # opposite directions: normal when neither shows (or the leak does not) and in a third of
    # the cases where both do; each direction when it alone shows, and half the rest
    s, sc, a = 0.8, 0.6, 0.01
    row = _cpd_row([(0, s)], (2, sc), a)
    assert row[1] == pytest.approx((1 - 2 * a) * (1 - s) * (1 - sc) + s * sc / 3)
    assert row[0] == pytest.approx(s * (1 - sc) + s * sc / 3 + a * (1 - s) * (1 - sc))
    assert row[2] == pytest.approx(sc * (1 - s) + s * sc / 3 + a * (1 - s) * (1 - sc))
    assert _cpd_row([(0, 1.0)], (2, 1.0), 0.0) == pytest.approx([1 / 3, 1 / 3, 1 / 3])
    # the same direction: two independent causes (noisy-OR)
    row = _cpd_row([(0, s)], (0, sc), a)
    assert row[0] == pytest.approx(1 - (1 - s) * (1 - sc) * (1 - a))
    assert row[2] == pytest.approx(a * (1 - s) * (1 - sc))


def _enumerated_row(causes, a):
    """The combination rule by brute force: every subset of causes that shows."""
    import itertools

    from fdi_expert.reasoning.compiled import CANCEL_SHARE
    row = np.zeros(3)
    for shown in itertools.product((0, 1), repeat=len(causes)):
        p = np.prod([s if on else 1 - s for on, (_d, s) in zip(shown, causes)])
        dirs = {d for on, (d, _s) in zip(shown, causes) if on}
        if not dirs:
            row += p * np.array([a, 1 - 2 * a, a])
        elif len(dirs) == 1:
            row[dirs.pop()] += p
        else:
            row += p * np.array([(1 - CANCEL_SHARE) / 2, CANCEL_SHARE, (1 - CANCEL_SHARE) / 2])
    return row


def test_the_closed_forms_of_a_cpd_row_are_the_combination_rule_for_any_number_of_causes():
    """Two faults and a condition on one channel (the network of ``max_faults: 2``): the row
    is the same rule, every subset of the causes that shows; one or two causes in closed
    form give the same numbers."""
    from fdi_expert.reasoning.compiled import _cpd_row
    rng = np.random.default_rng(4)
    for _ in range(200):
        n = int(rng.integers(1, 4))
        causes = [(int(rng.choice([0, 2])), float(rng.uniform(0, 1))) for _ in range(n)]
        a = float(rng.uniform(0, 0.2))
        cond = causes[-1] if n > 1 and rng.random() < 0.5 else None
        hyp = causes[:-1] if cond is not None else causes
        np.testing.assert_allclose(_cpd_row(hyp, cond, a), _enumerated_row(causes, a),
                                   atol=1e-12)


def test_yaml_hints_for_a_quoted_number_and_a_yes_key(tmp_path, run_cli):
    """A prior quoted as text is told to lose its quotes (the hint said 'write 0.02 or 0.02'),
    and a yes/no mapping key is told to be quoted."""
    from fdi_expert.resources import shipped
    text = shipped("knowledge/expert.yaml").read_text()
    quoted = tmp_path / "q.yaml"
    quoted.write_text(text.replace("prior: 0.02", 'prior: "0.02"', 1))
    code, _out, err = run_cli("kb", "check", quoted)
    assert code == 2 and "(quoted, it is text: write it without the quotes, 0.02)" in err, err
    key = tmp_path / "k.yaml"
    key.write_text("yes: 1\n")
    from fdi_expert.core.yamlio import load_yaml
    from fdi_expert.errors import FdiError, KnowledgeBaseError
    with pytest.raises(FdiError, match=r"a mapping key must be a string, got True \(YAML reads "
                                       r"yes, no, on, off, true and false as true/false: quote "
                                       r"the key, 'yes', to mean text\)"):
        load_yaml(key, error=KnowledgeBaseError)
