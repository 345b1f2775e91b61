"""Reliability: properties (hypothesis), loader fuzzing, huge and hostile files, threads."""

from __future__ import annotations

import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from test_diagnosis import snapshot

from fdi_expert.channels import MEASURED
from fdi_expert.diagnosis import load_diagnoser
from fdi_expert.errors import FdiError, InputError, KnowledgeBaseError
from fdi_expert.io.series import read_series
from fdi_expert.io.snapshot import read_snapshots
from fdi_expert.knowledge.base import load_kb
from fdi_expert.reasoning.compiled import posterior
from fdi_expert.reasoning.fuzzy import memberships

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def dx():
    return load_diagnoser()


# -- properties -----------------------------------------------------------------------------

N_NET = len(load_diagnoser().net.channels)


@SETTINGS
@given(st.integers(1, 6).flatmap(lambda n: arrays(np.float64, (n, N_NET, 3),
                                                  elements=st.floats(0, 1))),
       st.lists(st.booleans(), min_size=N_NET, max_size=N_NET))
def test_posteriors_are_finite_and_sum_to_one(dx, mu, unobserved):
    mu[:, np.array(unobserved)] = np.nan
    p = posterior(dx.net, mu)                      # joint over (hypothesis, condition)
    assert np.all(np.isfinite(p)) and np.all(p >= 0)
    assert np.allclose(p.sum(axis=(1, 2)), 1.0, atol=1e-12)


@SETTINGS
@given(arrays(np.float64, 50, elements=st.floats(-1e6, 1e6)))
def test_a_larger_residual_never_lowers_its_increase_membership(z):
    z = np.sort(z)
    mu = memberships(z, threshold_z=1.5, slope=2.5)
    assert np.all(np.diff(mu[:, 2]) >= 0) and np.all(np.diff(mu[:, 0]) <= 0)
    assert np.allclose(mu.sum(axis=1), 1.0) and np.all(mu >= 0)


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=20),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=20)


@SETTINGS
@given(st.dictionaries(st.sampled_from(list(MEASURED) + ["bogus", "time"]), json_values, max_size=8))
def test_arbitrary_json_values_never_raise_anything_but_input_error(dx, meas):
    try:
        d = dx.diagnose(meas)
    except InputError:
        return
    assert d.status in ("fault", "anomaly", "normal", "indeterminate")
    json.dumps(d.to_dict(), allow_nan=False)                     # strict JSON, always


@SETTINGS
@given(st.floats(allow_nan=False, allow_infinity=False), st.sampled_from(MEASURED))
def test_any_finite_value_on_any_channel_gives_a_diagnosis(dx, model, value, channel):
    s = snapshot(model)
    s[channel] = value
    d = dx.diagnose(s)
    assert np.isfinite(d.p_no_fault) or d.status == "indeterminate"


def test_a_healthy_snapshot_ranks_no_fault_first(dx, model):
    d = dx.diagnose(snapshot(model, n=1300.0, x=55.0))
    assert d.p_no_fault > max(r.probability for r in d.ranking)


# -- fuzzing the loaders --------------------------------------------------------------------

@SETTINGS
@given(st.binary(max_size=300))
def test_fuzz_json_loader(tmp_path_factory, data):
    p = tmp_path_factory.mktemp("j") / "s.json"
    p.write_bytes(data)
    try:
        read_snapshots(str(p))
    except InputError:
        pass


@SETTINGS
@given(st.text(alphabet=st.sampled_from(list("time,engine_speed;rack_position\n0123456789.-eE \"NaN")),
               max_size=300))
def test_fuzz_csv_loader(tmp_path_factory, text):
    p = tmp_path_factory.mktemp("c") / "s.csv"
    p.write_text(text)
    try:
        s = read_series(p)
    except InputError:
        return
    assert len(s.time) == len(next(iter(s.channels.values()), s.time))


@SETTINGS
@given(st.text(alphabet=st.sampled_from(list("abc:-[]{}&*!|>'\"\n 0123456789.")), max_size=300))
def test_fuzz_yaml_loader(tmp_path_factory, text):
    p = tmp_path_factory.mktemp("y") / "kb.yaml"
    p.write_text(text)
    with pytest.raises(KnowledgeBaseError):
        load_kb(p)


# -- huge and hostile files: bounded time and memory ---------------------------------------

@pytest.mark.parametrize(("suffix", "command", "match"), [
    (".json", ["diagnose"], "bytes"),
    (".csv", ["monitor", "--out", "{out}"], "header row is not a line"),
    (".yaml", ["kb", "check"], "bytes"),
], ids=["json", "csv", "yaml"])
def test_a_200_mb_file_is_refused_quickly_with_bounded_memory(tmp_path, suffix, command, match):
    p = tmp_path / f"big{suffix}"
    with open(p, "wb") as fh:                         # 200 MB, sparse: no disk, no time
        fh.truncate(200 * 1024 * 1024)
    out = tmp_path / "out.csv"
    args = [a.replace("{out}", str(out)) for a in command]
    if command[0] == "kb":
        args = args + [str(p)]
    else:
        args = [args[0], str(p)] + args[1:]
    code = ("import resource, subprocess, sys\n"
            f"p = subprocess.run([sys.executable, '-m', 'fdi_expert.cli', *{args!r}], "
            "capture_output=True, text=True)\n"
            "print(p.returncode); print(p.stderr.strip())\n"
            "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    rc, err, rss_kb = r.stdout.strip().splitlines()
    assert rc == "2" and match in err and "Traceback" not in err, err
    assert int(rss_kb) < 400 * 1024                    # never reads the 200 MB in
    assert not out.exists()


def test_alias_bomb_in_a_campaign_is_refused(tmp_path):
    from fdi_expert.errors import ScenarioError
    from fdi_expert.evaluate import load_campaign
    p = tmp_path / "c.yaml"
    p.write_text("a: &a [1,2,3,4,5,6,7,8,9]\n" + "".join(
        f"{c}: &{c} [{','.join(['*' + chr(ord(c) - 1)] * 9)}]\n" for c in "bcdefghijklm"))
    with pytest.raises(ScenarioError, match=r"c\.yaml:\d+: the document expands to more than "
                       r"1,000,000 nodes"):
        load_campaign(p)


def test_many_aliases_and_recursive_aliases_are_refused(tmp_path):
    from fdi_expert.errors import ScenarioError
    from fdi_expert.evaluate import load_campaign
    p = tmp_path / "c.yaml"
    p.write_text("a: &a 1\nb: [" + ", ".join(["*a"] * 101) + "]\n")
    with pytest.raises(ScenarioError, match=r"c\.yaml:\d+: too many YAML aliases \(more than 100\)"):
        load_campaign(p)
    p.write_text("a: &a [1, *a]\n")
    with pytest.raises(ScenarioError, match=r"c\.yaml:1: a YAML alias refers to a node that "
                       r"contains it \(recursive\)"):
        load_campaign(p)


# -- threads ----------------------------------------------------------------------------------

def test_one_diagnoser_shared_by_threads_gives_the_same_results(dx, model):
    from fdi_expert.model.faults import fault_variation
    rng = np.random.default_rng(9)
    snaps = []
    for _ in range(64):
        var = fault_variation("F3", severity=float(rng.uniform(0, 0.1)), speed_coupling=0.0)
        s = snapshot(model, var, n=float(rng.uniform(1000, 1700)), x=60.0)
        s["exhaust_temp_cyl1"] += float(rng.normal(0, 5))
        snaps.append(s)
    alone = [json.dumps(dx.diagnose(s).to_dict()) for s in snaps]
    with ThreadPoolExecutor(4) as ex:
        together = list(ex.map(lambda s: json.dumps(dx.diagnose(s).to_dict()), snaps * 4))
    assert together == alone * 4


def test_every_error_is_an_fdi_error_and_a_builtin():
    from fdi_expert import errors
    for name in ("InputError", "KnowledgeBaseError", "ModelError", "ScenarioError"):
        cls = getattr(errors, name)
        assert issubclass(cls, FdiError) and issubclass(cls, ValueError)
