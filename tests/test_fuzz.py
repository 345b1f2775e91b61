"""Hostile input at every command and at the library's entry points (hypothesis), against the
contract of docs/interfaces.md §3 and §7:

* the exit status is 0, 1 or 2, never anything else, and never a Python traceback;
* bad input gives status 2 and ONE line on stderr, starting with ``fdi-expert`` and naming the
  file; nothing half-written (an output that did not exist before does not exist after, and no
  temporary file is left beside it);
* under ``--format json`` standard output is strict JSON (no NaN, no Infinity), whatever the
  status;
* the library raises only its documented error class (``InputError`` for data, ``ModelError``,
  ``KnowledgeBaseError``, ``ScenarioError`` for their files) or returns a result.

Commands run in-process (``fdi_expert.cli.main`` with capsys: a subprocess per example would be
too slow); a few run through the real entry point in a subprocess. Runs are deterministic
(``derandomize=True``, no example database). Inputs start from the shipped files and the
shipped model's own values, so that most examples get past the first check and go deep, then
one or a few hostile changes are made to them.
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tracemalloc
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from fdi_expert.channels import ESTIMATED, MEASURED
from fdi_expert.cli import main
from fdi_expert.errors import FdiError, InputError, KnowledgeBaseError, ModelError, ScenarioError
from fdi_expert.resources import shipped

_SETTINGS = dict(deadline=None, derandomize=True, database=None,
                 suppress_health_check=[HealthCheck.function_scoped_fixture,
                                        HealthCheck.too_slow, HealthCheck.data_too_large,
                                        HealthCheck.filter_too_much])


SCALE = float(os.environ.get("FDI_FUZZ_SCALE", "1"))
"""More examples for a longer search (FDI_FUZZ_SCALE=10 pytest tests/test_fuzz.py)."""


def fuzz(n: int):
    """Settings of a property: ``n`` examples (times FDI_FUZZ_SCALE); FDI_FUZZ_NOSHRINK=1
    reports the first failure as found, without shrinking it."""
    extra: dict = {}
    if os.environ.get("FDI_FUZZ_NOSHRINK"):
        from hypothesis import Phase
        extra["phases"] = [Phase.explicit, Phase.reuse, Phase.generate]
        extra["report_multiple_bugs"] = False
    return settings(max_examples=max(1, int(n * SCALE)), **_SETTINGS, **extra)


# -- the contract ---------------------------------------------------------------------------------

def strict_json(text: str):
    """json.loads that refuses NaN and Infinity."""
    def bad(c):
        raise AssertionError(f"non-standard JSON constant {c}")
    return json.loads(text, parse_constant=bad)


def cli(capsys, *argv):
    """``main(argv)`` in-process: (status, stdout, stderr). Python warnings are not raised
    (pytest's filter makes them errors) but added to stderr as a real run prints them; stderr
    replaces what it cannot encode, as Python's does; stdout is strict UTF-8. An exception
    escaping ``main`` is a traceback in a real run: it is left to fail the test."""
    capsys.readouterr()
    sys.stderr.reconfigure(errors="backslashreplace")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    err += "".join(warnings.formatwarning(w.message, w.category, w.filename, w.lineno)
                   for w in caught)
    return code, out, err


def listing(d: Path) -> set[str]:
    return {str(p.relative_to(d)) for p in d.rglob("*")}


class WarningBeforeError(AssertionError):
    """Defect A (fdi_expert/cli.py): a status-2 run prints the input's warnings, then the
    error: more than one line on stderr."""


class RawPythonWarning(AssertionError):
    """Defect H (fdi_expert/cli.py): a library warning (J1939Warning) reaches stderr as
    Python shows it (``file.py:744: J1939Warning: ...`` and the source line), not as one
    ``fdi-expert: warning:`` line."""


class HalfWritten(AssertionError):
    """Defect G (fdi_expert/cli.py): an output that did not exist is there after a status-2
    run."""


def check_contract(code, out, err, *, names=(), json_out=False, before=None, workdir=None,
                   outputs=()):
    """The contract of one run. ``names``: the files one of which a status-2 message must name;
    ``before``/``workdir``: the listing of the work directory before the run (a status-2 run
    leaves it as it was: no output, no temporary file); ``outputs``: outputs that did not exist
    before the run."""
    assert code in (0, 1, 2), (code, err)
    assert "Traceback" not in err and "Traceback" not in out, err
    if code == 2:
        lines = err.splitlines()
        if any(re.search(r"\.py:\d+: \w*Warning: ", ln) for ln in lines):
            raise RawPythonWarning(lines)
        if len(lines) > 1 and all(ln.startswith("fdi-expert: warning:") for ln in lines[:-1]):
            raise WarningBeforeError(lines)
        assert len(lines) == 1, f"status 2 must give ONE line on stderr, got {lines!r}"
        assert lines[0].startswith("fdi-expert"), lines
        if names:
            assert any(str(n) in lines[0] for n in names), (names, lines[0])
        for p in outputs:
            if Path(p).exists():
                raise HalfWritten(f"{p} exists after a status-2 run")
        if before is not None:
            after = listing(workdir)
            if after != before:
                raise HalfWritten(f"left after a status-2 run: {sorted(after - before)}")
    if json_out and (code in (0, 1) or out.strip()):
        strict_json(out)                     # an error prints nothing, or strict JSON


@pytest.fixture()
def workdir(tmp_path_factory):
    """A fresh directory per example (tmp_path is per test, examples are many)."""
    def make():
        return Path(tmp_path_factory.mktemp("fz", numbered=True))
    return make


DEFECT_A = ("A: cli.py prints the input's warnings before the error of a status-2 run (two or "
            "more lines on stderr); see test_defect_a_*")
DEFECT_G = ("G: cli.py monitor --state leaves an empty results file and a state file after a "
            "status-2 run; see test_defect_g_*")
DEFECT_MONITOR_STATE = ("C, D, E: monitor/driver.py, monitor/state.py and monitor/core.py let a "
                        "damaged state raise ValueError, TypeError, OverflowError, OSError, "
                        "AttributeError, IndexError; see test_defect_c_*, test_defect_d_*, "
                        "test_defect_e_*")
DEFECT_MONITOR_UPDATE = ("B, I, J: monitor/core.py allocates (window / period) per row "
                         "(MemoryError at a 1 ns period), lets ragged samples raise ValueError "
                         "and times near 1e308 overflow (RuntimeWarning); see test_defect_b_*, "
                         "test_defect_i_*, test_defect_j_*")


# -- hostile values -----------------------------------------------------------------------------

SPECIAL_FLOATS = [0.0, -0.0, -1.0, 1e-300, 5e-324, 1e308, -1e308, 1e20, -1e20, 8191.875,
                  1774.97, 10.2, 105.1, 900.5, 3.0e38, 2.0 ** 63, 65535.0, 0.1]
numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                    st.sampled_from(SPECIAL_FLOATS), st.integers(-2 ** 80, 2 ** 80))
WEIRD_TEXT = ["", " ", "yes", "no", "NaN", "nan", "Infinity", "-inf", "1500", "1,5", "0x10",
              "1e400", "null", "None", "true", "\x00", "\ud800", "\udcff", "é", "٣",
              "2026-12-13T08:00:00Z", "2026-02-30", "../../etc/passwd", "shipped:", "a" * 300]
texts = st.one_of(st.text(max_size=10), st.sampled_from(WEIRD_TEXT))
scalars = st.one_of(numbers, st.none(), st.booleans(), texts)
json_any = st.recursive(scalars, lambda c: st.one_of(st.lists(c, max_size=3),
                                                     st.dictionaries(texts, c, max_size=3)),
                        max_leaves=8)
WEIRD_CHANNELS = ["Engine_Speed", "engine_speed ", " engine_speed", "", "time", "measurements",
                  "fuel_filter_dp", "exhaust_temp_cyl7", "exhaust_temp_cyl0", "__proto__",
                  "\ud800", "engine_speed\x00", "p_no_fault"]
channels_st = st.one_of(st.sampled_from(MEASURED), st.sampled_from(WEIRD_CHANNELS),
                        st.text(max_size=12))
values_st = st.one_of(numbers, numbers, st.none(), json_any)


class _Quiet(dict):
    """A fixture's value (a dict), shown short in hypothesis' falsifying examples."""

    def __init__(self, *args, name="fixture"):
        super().__init__(*args)
        self.name = name

    def __repr__(self):
        return f"<{self.name}>"


@pytest.fixture(scope="module")
def base_measurements(model):
    """The shipped model's own healthy values at 1500 rpm and 70 % rack."""
    e = model.estimate(engine_speed=[1500.0], rack_position=[70.0])
    return _Quiet({"engine_speed": 1500.0, "rack_position": 70.0,
                   **{ch: float(e[ch][0]) for ch in ESTIMATED}}, name="healthy measurements")


# -- diagnose -----------------------------------------------------------------------------------

TIMES = ["2026-12-13T08:00:00Z", "2026-12-13T08:00:00+01:00", "2026-12-13", "yesterday", "",
         " ", "2026-13-45T00:00:00", "24:00", "T", "\ud800"]
_ABSENT = object()


@st.composite
def snapshot_objects(draw, base):
    start = draw(st.sampled_from(["base", "base", "empty", "partial"]))
    meas = dict(base) if start != "empty" else {}
    if start == "partial":
        for k in draw(st.lists(st.sampled_from(sorted(base)), max_size=5, unique=True)):
            del meas[k]
    meas.update(draw(st.dictionaries(channels_st, values_st, max_size=5)))
    obj = {"measurements": meas if draw(st.integers(0, 9)) else draw(json_any)}
    t = draw(st.one_of(st.just(_ABSENT), numbers, st.none(), st.sampled_from(TIMES), json_any))
    if t is not _ABSENT:
        obj["time"] = t
    eid = draw(st.one_of(st.just(_ABSENT), texts, st.integers(), st.booleans(), json_any))
    if eid is not _ABSENT:
        obj["engine_id"] = eid
    if draw(st.integers(0, 9)) == 0:
        obj.update(draw(st.dictionaries(texts, json_any, max_size=2)))
    if draw(st.integers(0, 19)) == 0:
        obj.pop("measurements")
    return obj


@st.composite
def snapshot_files(draw, base):
    """The bytes of a hostile snapshot file."""
    kind = draw(st.sampled_from(["object"] * 4 + ["array"] * 2 + ["random", "text"]))
    if kind == "object":
        doc = draw(snapshot_objects(base))
    elif kind == "array":
        doc = draw(st.lists(st.one_of(snapshot_objects(base), json_any), max_size=4))
    elif kind == "random":
        doc = draw(json_any)
    else:
        return draw(st.sampled_from([
            b"", b"   \n", b"\xef\xbb\xbf{\"measurements\": {}}", b"\xff\xfe{}", b"{",
            b"[" * 100_000 + b"]" * 100_000,
            b'{"measurements": ' * 5000 + b"{}" + b"}" * 5000,
            b'{"measurements": {"engine_speed": 1500, "engine_speed": 1500}}',
            b'{"measurements": {"engine_speed": ' + b"9" * 5000 + b"}}",
            b'{"measurements": {"engine_speed": 1e400}}',
            b'{"time": 1e400, "measurements": {}}',
            b'{"time": -Infinity, "measurements": {}}',
            b'{"measurements": {"engine_speed": NaN, "rack_position": Infinity}}',
            b'{"measurements": {"engine_speed": 1500}} trailing',
            b'{"measurements": {}, "engine_id": "\\ud800"}',
            b'{"measurements": {"\\ud800": 1}}',
            b'{"measurements": {"engine_speed": "\\ud800"}}',
            b'{"time": "\\udcff", "measurements": {}}',
            b"\x00\x00\x00",
        ]))
    text = json.dumps(doc, allow_nan=True, indent=draw(st.sampled_from([None, 1])))
    mutation = draw(st.sampled_from(["none"] * 6 + ["truncate", "bom", "latin1", "nan"]))
    if mutation == "truncate":
        text = text[:draw(st.integers(0, max(len(text) - 1, 0)))]
    elif mutation == "bom":
        text = "\ufeff" + text
    elif mutation == "nan":
        text = text.replace("1500.0", draw(st.sampled_from(["NaN", "-Infinity", "1e999",
                                                              "-0", "1E+308"])), 1)
    data = text.encode("utf-8", errors="surrogatepass")
    if mutation == "latin1":
        data = data.replace(b"e", b"\xe9", 1)
    return data


THRESHOLDS = ["0.5", "0.01", "0.99", "nan", "inf", "-0", "0", "1", "1e-400", "abc", "", "0x1",
              " 0.5", "5e-1"]


def _threshold_ok(t: str) -> bool:
    try:
        return 0.0 < float(t) < 1.0
    except ValueError:
        return False


@fuzz(160)
@given(data=st.data())
def test_diagnose_takes_any_snapshot_file(capsys, workdir, base_measurements, data):
    d = workdir()
    snap = d / "snap.json"
    snap.write_bytes(data.draw(snapshot_files(base_measurements), label="file"))
    fmt = data.draw(st.sampled_from(["json", "text"]), label="format")
    args = ["diagnose", snap, "--format", fmt]
    threshold = data.draw(st.one_of(st.none(), st.sampled_from(THRESHOLDS)), label="threshold")
    if threshold is not None:
        args += [f"--threshold={threshold}"]
    args += data.draw(st.sampled_from([[], [], ["--verbose"], ["--fail-on", "fault,sensor"],
                                       ["--fail-on", "indeterminate"]]), label="more")
    before = listing(d)
    code, out, err = cli(capsys, *args)
    valid_args = threshold is None or _threshold_ok(threshold)
    check_contract(code, out, err, names=(snap,) if valid_args else ("--threshold",),
                   json_out=fmt == "json", before=before, workdir=d)
    if code != 2:
        assert out.strip(), "a diagnosis prints something"
        if fmt == "json":
            body = strict_json(out)
            for r in body if isinstance(body, list) else [body]:
                assert r["status"] in ("normal", "fault", "anomaly", "indeterminate")
                p = r["p_no_fault"]
                assert p is None or 0.0 <= p <= 1.0


# -- YAML files: a shipped document, mutated ------------------------------------------------------

HOSTILE_LEAVES = [None, True, False, "yes", "no", "", " ", "nan", float("nan"), float("inf"),
                  -float("inf"), -1, 0, -1e-9, 10 ** 30, 2 ** 63, 1.5, "1.5", [], {}, [1, "a"],
                  {"a": 1}, "2026-13-40", "shipped:nope.yaml", "../../etc/passwd", "\x00",
                  "F1", "F9", "increase", "engine_speed", [[[[[[[[[[[[1]]]]]]]]]]]]]
hostile_leaf = st.one_of(st.sampled_from(HOSTILE_LEAVES).map(copy.deepcopy), numbers,
                         st.text(max_size=6))


def _containers(doc, path=()):
    """Every (path, container) of a document, mappings and lists."""
    out = [(path, doc)]
    items = doc.items() if isinstance(doc, dict) else enumerate(doc)
    for k, v in items:
        if isinstance(v, (dict, list)) and v:
            out += _containers(v, path + (k,))
    return out


@st.composite
def mutated_documents(draw, doc, n_max=2):
    doc = copy.deepcopy(dict(doc))              # a plain dict: shown in full when it fails
    for _ in range(draw(st.integers(1, n_max))):
        spots = _containers(doc)
        _path, node = draw(st.sampled_from(spots))
        op = draw(st.sampled_from(["replace", "replace", "replace", "delete", "unknown",
                                   "duplicate", "wrap"]))
        keys = list(node) if isinstance(node, dict) else list(range(len(node)))
        if not keys:
            continue
        k = draw(st.sampled_from(keys))
        if op == "replace":
            node[k] = draw(hostile_leaf)
        elif op == "delete":
            del node[k]
        elif op == "unknown" and isinstance(node, dict):
            node[draw(st.sampled_from(["colour", "prior ", "Kind", "x"]))] = draw(hostile_leaf)
        elif op == "duplicate" and isinstance(node, list):
            node.append(copy.deepcopy(node[k]))
        elif op == "wrap":
            node[k] = draw(st.sampled_from([[node[k]], {"value": node[k]}]))
    return doc


YAML_TEXT_ATTACKS = [
    "lol: &a [x, x, x, x, x, x, x, x, x]\nlol2: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
    "lol3: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\nlol4: &d [*c, *c, *c, *c, *c, *c, *c, *c]\n"
    "lol5: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d]\nlol6: [*e, *e, *e, *e, *e, *e, *e, *e, *e]\n",
    "base: &b {x: 1}\nother:\n  <<: *b\n",
    "a: &a [*a]\n",
    "a: !!python/object/apply:os.system ['echo pwned']\n",
    "a: !!binary AAAA\n", "a: !!set {x}\n", "a: !!timestamp 2020-13-45\n",
    "date: 2026-02-30\n", "a: " + "9" * 5000 + "\n", "a: 0x" + "f" * 5000 + "\n",
    "a: " + "1:" * 3000 + "0\n", "a: 1.0e+99999\n", "? [a, b]\n: 1\n", "? {a: 1}\n: 1\n",
    "a: 1\na: 2\n", "---\na: 1\n---\nb: 2\n", "a: [\n", "a: {b: [c, d}\n", "\ta: 1\n",
    "a: \"\\uD800\"\n", "a: \"\\x00\"\n", "- 1\n- 2\n", "just text\n",
    "a: " + "[" * 2000 + "]" * 2000,
    "\ufeffa: 1\n", "%YAML 1.2\n---\na: 1\n", "a: *nope\n", "!!map {a: 1}\n", "1: 2\n",
    "null: 1\n", "~\n", "", "# only a comment\n",
]


@st.composite
def yaml_files(draw, doc):
    """The bytes of a hostile YAML file: the document mutated, or a known attack, and sometimes
    damaged as text."""
    if draw(st.integers(0, 5)) == 0:
        text = draw(st.sampled_from(YAML_TEXT_ATTACKS))
        if draw(st.booleans()):      # the attack inside the real document
            base = yaml.safe_dump(doc, sort_keys=False)
            text = base + text if not text.startswith(("-", "\ufeff", "%", "!", "?")) else text
    else:
        text = yaml.safe_dump(draw(mutated_documents(doc)), sort_keys=False, allow_unicode=True)
    damage = draw(st.sampled_from(["none"] * 6 + ["truncate", "tab", "nul", "latin1", "crlf"]))
    if damage == "truncate":
        text = text[:draw(st.integers(0, max(len(text) - 1, 0)))]
    elif damage == "tab":
        text = text.replace("  ", "\t", 1)
    elif damage == "nul":
        text = text.replace(":", ":\x00", 1)
    elif damage == "crlf":
        text = text.replace("\n", "\r\n")
    data = text.encode("utf-8", errors="surrogatepass")
    if damage == "latin1":
        data = data.replace(b"a", b"\xe4", 1)
    return data


def _plain(path: str):
    from fdi_expert.core.yamlio import to_plain
    return to_plain(yaml.safe_load(shipped(path).read_text(encoding="utf-8")))


SCENARIO = {"schema_version": 1, "kind": "fdi-expert-scenario", "name": "s", "seed": 3,
            "dt_s": 1.0,
            "profile": [{"hold": 20, "engine_speed": 1500, "rack_position": 70},
                        {"ramp": 10, "engine_speed": 1600, "propeller_law": True},
                        {"propeller_sweep": 10, "from_speed": 1000, "to_speed": 1400}],
            "faults": [{"fault": "F3", "onset": 5, "severity": 0.05},
                       {"fault": "F1", "cylinder": 2, "direction": "decrease", "onset": 10,
                        "end": 30, "severity": 0.03, "ramp_s": 2}],
            "noise": True, "lag": True, "speed_coupling": 0.0}
CAMPAIGN = {"schema_version": 1, "kind": "fdi-expert-campaign", "name": "c", "seed": 3,
            "truth": "reference", "identify": False, "charge_air": [False],
            "snapshots": {"healthy": 20, "per_variant": 1, "severities": [0.05],
                          "speed": [900, 1800], "load_band": [0.9, 1.1], "intake_offset_K": [0],
                          "sensor_drift_K": [20], "per_sensor": 1, "power_drop": 0.05}}
"""Small enough that a valid mutation still runs in a fraction of a second."""
REGISTRY = {"schema_version": 1, "kind": "fdi-expert-fleet-registry",
            "defaults": {"model": "shipped:models/reference-engine.yaml",
                         "kb": "shipped:knowledge/injection.yaml", "threshold": 0.5},
            "engines": {"ME-port": {"threshold": 0.6},
                        "ME-stbd": {"kb": "shipped:knowledge/injection.yaml"}}}


@pytest.fixture(scope="module")
def docs():
    """The documents hostile YAML files start from: the shipped knowledge base, expert layer
    and model, and a small valid scenario, campaign and registry."""
    return _Quiet({"kb": _plain("knowledge/injection.yaml"),
                   "expert": _plain("knowledge/expert.yaml"),
                   "model": _plain("models/reference-engine.yaml"),
                   "scenario": SCENARIO, "campaign": CAMPAIGN, "registry": REGISTRY},
                  name="shipped documents")


@fuzz(60)
@given(data=st.data())
def test_kb_check_takes_any_knowledge_base_or_expert_layer(capsys, workdir, docs, data):
    d = workdir()
    which = data.draw(st.sampled_from(["kb", "expert"]), label="which")
    p = d / "k.yaml"
    p.write_bytes(data.draw(yaml_files(docs[which]), label="file"))
    code, out, err = cli(capsys, "kb", "check", p)
    check_contract(code, out, err, names=(p,))
    assert code in (0, 2)
    if code == 0:
        assert "ok" in out


@fuzz(40)
@given(data=st.data())
def test_kb_build_takes_any_expert_layer_and_model(capsys, workdir, docs, data):
    d = workdir()
    args, names = ["kb", "build"], []
    if data.draw(st.booleans(), label="hostile expert"):
        e = d / "e.yaml"
        e.write_bytes(data.draw(yaml_files(docs["expert"]), label="expert"))
        args += ["--expert", e]
        names.append(e)
    else:
        m = d / "m.yaml"
        m.write_bytes(data.draw(yaml_files(docs["model"]), label="model"))
        args += ["--model", m]
        names.append(m)
    out_path = d / "out" / "kb.yaml"
    before = listing(d)
    code, out, err = cli(capsys, *args, "--out", out_path)
    check_contract(code, out, err, names=names, before=before, workdir=d, outputs=(out_path,))
    assert code in (0, 2)
    if code == 0:
        from fdi_expert.knowledge.base import load_kb
        load_kb(out_path)                    # what it wrote reads back


@fuzz(40)
@given(data=st.data())
def test_kb_isolability_and_compile_take_any_knowledge_base(capsys, workdir, docs, data):
    d = workdir()
    p = d / "k.yaml"
    p.write_bytes(data.draw(yaml_files(docs["kb"]), label="file"))
    before = listing(d)
    if data.draw(st.booleans(), label="compile"):
        bif = d / "net.bif"
        code, out, err = cli(capsys, "kb", "compile", p, "--bif", bif)
        check_contract(code, out, err, names=(p,), before=before, workdir=d, outputs=(bif,))
    else:
        fmt = data.draw(st.sampled_from(["json", "text"]), label="format")
        code, out, err = cli(capsys, "kb", "isolability", p, "--format", fmt)
        check_contract(code, out, err, names=(p,), json_out=fmt == "json")
    assert code in (0, 2)


def test_kb_schema_is_strict_json(capsys):
    for args in (["kb", "schema"], ["kb", "schema", "--expert"]):
        code, out, err = cli(capsys, *args)
        check_contract(code, out, err, json_out=True)
        assert code == 0 and strict_json(out)["type"] == "object"


@fuzz(40)
@given(data=st.data())
def test_signatures_take_any_model_file(capsys, workdir, docs, data):
    d = workdir()
    m = d / "m.yaml"
    m.write_bytes(data.draw(yaml_files(docs["model"]), label="model"))
    fmt = data.draw(st.sampled_from(["json", "text"]), label="format")
    code, out, err = cli(capsys, "signatures", "--model", m, "--format", fmt)
    check_contract(code, out, err, names=(m,), json_out=fmt == "json")
    assert code in (0, 2)


@fuzz(30)
@given(data=st.data())
def test_diagnose_with_any_model_file_is_strict_json(capsys, workdir, docs, data):
    """A model file that loads may still hold odd constants: the diagnosis stays strict JSON."""
    d = workdir()
    m = d / "m.yaml"
    m.write_bytes(data.draw(yaml_files(docs["model"]), label="model"))
    snap = shipped("examples/clogged-filter.json")
    code, out, err = cli(capsys, "diagnose", snap, "--model", m, "--format", "json")
    check_contract(code, out, err, names=(m,), json_out=True)
    assert code in (0, 2)


# -- simulate, identify -------------------------------------------------------------------------

@fuzz(50)
@given(data=st.data())
def test_simulate_takes_any_scenario(capsys, workdir, docs, data):
    d = workdir()
    sc = d / "s.yaml"
    sc.write_bytes(data.draw(yaml_files(docs["scenario"]), label="scenario"))
    out_path = d / data.draw(st.sampled_from(["x.csv", "x.parquet"]), label="out")
    before = listing(d)
    code, out, err = cli(capsys, "simulate", sc, "--out", out_path)
    check_contract(code, out, err, names=(sc,), before=before, workdir=d, outputs=(out_path,))
    assert code in (0, 2)


def test_fixed_a_scenario_too_long_to_hold_in_memory_is_refused(capsys, workdir):
    """10^7 s at dt 1 ms asked model/simulate.py for a 75 GiB array (MemoryError, a traceback,
    status 1); now a one-line error before any array is made."""
    d = workdir()
    sc = d / "s.yaml"
    sc.write_text("kind: fdi-expert-scenario\ndt_s: 0.001\nprofile:\n"
                  "  - {hold: 10000000, engine_speed: 1500, rack_position: 70}\n")
    tracemalloc.start()
    try:
        code, out, err = cli(capsys, "simulate", sc, "--out", d / "x.csv")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 50e6, f"refused only after allocating {peak / 1e6:.0f} MB"
    check_contract(code, out, err, names=(sc,), outputs=(d / "x.csv",))
    assert code == 2 and "profile[0].hold" in err and "samples" in err, err


class _Rows(tuple):
    """(columns, rows) of a fixture, shown short in falsifying examples."""

    def __repr__(self):
        return "<healthy rows>"


@pytest.fixture(scope="module")
def healthy_rows(model):
    """A small healthy bench run (the shipped model, noise, no lag): 8 holds of 15 s."""
    from fdi_expert.channels import PAPER_SENSORS
    from fdi_expert.model.simulate import bench_scenario, simulate
    run = simulate(model, bench_scenario(model, n_points=8, hold_s=15.0, seed=5))
    cols = ["time", *PAPER_SENSORS]
    return _Rows((cols, np.column_stack([run[c] for c in cols])))


HOSTILE_CELLS = ["", "NaN", "nan", "NA", "null", "inf", "-inf", "1e309", "-1e309", "fast", "1,5",
                 '"1500"', " 1500 ", "0x10", "1_500", "١٥٠٠", "½", "1e-400", "--1", "True",
                 "None", "\x00", '"', "'", "=1+1", "2026-12-13T08:00:00Z", "-0", "1e20",
                 "-1500", "8191.875"]
HEADER_EXTRAS = ["time", "Time", "unknown", "", "engine_speed", "true_fault", "p_F1", '"a,b"',
                 "fuel_filter_dp", "charge_air_pressure", "charge_air_temp", "\ufefftime"]


@st.composite
def csv_files(draw, base):
    """The bytes of a hostile CSV series: a real healthy run, then hostile changes to its
    header, cells, rows, times and separators."""
    cols, rows = base
    cols = list(cols)
    n = draw(st.integers(0, len(rows)))
    start = draw(st.integers(0, len(rows) - n))
    cells = [[repr(float(v)) if j else f"{v:g}" for j, v in enumerate(r)]
             for r in rows[start:start + n]]
    # header changes
    for _ in range(draw(st.integers(0, 2))):
        op = draw(st.sampled_from(["drop", "rename", "add", "swap"]))
        if op == "drop" and len(cols) > 1:
            j = draw(st.integers(0, len(cols) - 1))
            cols.pop(j)
            cells = [r[:j] + r[j + 1:] for r in cells]
        elif op == "rename":
            j = draw(st.integers(0, len(cols) - 1))
            cols[j] = draw(st.one_of(st.sampled_from(HEADER_EXTRAS), st.text(max_size=8)))
        elif op == "add":
            cols.append(draw(st.sampled_from(HEADER_EXTRAS)))
            cells = [r + [draw(st.sampled_from(HOSTILE_CELLS + ["1", "0"]))] for r in cells]
        elif op == "swap" and len(cols) > 1:
            cols.reverse()
            cells = [r[::-1] for r in cells]
    # cell changes
    for _ in range(draw(st.integers(0, 4))):
        if not cells:
            break
        i = draw(st.integers(0, len(cells) - 1))
        j = draw(st.integers(0, len(cells[i]) - 1)) if cells[i] else 0
        if cells[i]:
            cells[i][j] = draw(st.one_of(st.sampled_from(HOSTILE_CELLS), st.text(max_size=5)))
    # row changes
    lines = [",".join(cols)] + [",".join(r) for r in cells]
    for _ in range(draw(st.integers(0, 3))):
        op = draw(st.sampled_from(["blank", "short", "long", "dup", "swap", "iso"]))
        if len(lines) < 2:
            break
        i = draw(st.integers(1, len(lines) - 1))
        if op == "blank":
            lines.insert(i, draw(st.sampled_from(["", " ", ",,,", "\t"])))
        elif op == "short":
            lines[i] = lines[i].rsplit(",", 1)[0]
        elif op == "long":
            lines[i] += ",1"
        elif op == "dup":
            lines.insert(i, lines[i])
        elif op == "swap" and i + 1 < len(lines):
            lines[i], lines[i + 1] = lines[i + 1], lines[i]
        elif op == "iso":
            head, _, rest = lines[i].partition(",")
            lines[i] = draw(st.sampled_from(["2026-12-13T08:00:00Z", "2026-12-13 08:00:01",
                                              "1970-01-01T00:00:00", "9999-12-31T23:59:59Z",
                                              "0001-01-01T00:00:00"])) + "," + rest
    text = "\n".join(lines) + draw(st.sampled_from(["\n", "", "\n\n"]))
    damage = draw(st.sampled_from(["none"] * 8 + ["semicolon", "crlf", "bom", "truncate",
                                                  "latin1", "nul", "quote"]))
    if damage == "semicolon":
        text = text.replace(",", ";")
    elif damage == "crlf":
        text = text.replace("\n", "\r\n")
    elif damage == "bom":
        text = "\ufeff" + text
    elif damage == "truncate":
        text = text[:draw(st.integers(0, max(len(text) - 1, 0)))]
    elif damage == "nul":
        text = text.replace(",", "\x00", 1)
    elif damage == "quote":
        text = text.replace(",", ',"', 1)
    data = text.encode("utf-8", errors="surrogatepass")
    if damage == "latin1":
        data = data.replace(b"0", b"\xb0", 1)
    return data


@fuzz(40)
@given(data=st.data())
def test_identify_takes_any_csv(capsys, workdir, healthy_rows, data):
    d = workdir()
    src = d / "healthy.csv"
    src.write_bytes(data.draw(csv_files(healthy_rows), label="csv"))
    out_path = d / "m.yaml"
    fmt = data.draw(st.sampled_from(["json", "text"]), label="format")
    before = listing(d)
    correction = data.draw(st.sampled_from([[], ["--no-correction"]]), label="correction")
    code, out, err = cli(capsys, "identify", src, "--out", out_path, "--format", fmt,
                         *correction)
    check_contract(code, out, err, names=(src,), json_out=fmt == "json", before=before,
                   workdir=d, outputs=(out_path,))
    assert code in (0, 2)
    if code == 0:
        from fdi_expert.model import load_engine
        load_engine(out_path)                # what it wrote reads back


# -- monitor ------------------------------------------------------------------------------------

MONITOR_OPTIONS = [[], ["--out", "r.csv"], ["--out", "r.parquet"],
                   ["--out", "r.csv", "--format", "json"], ["--out", "r.csv", "--state", "s.json"],
                   ["--out", "r.csv", "--fail-on", "fault,anomaly,indeterminate,sensor"],
                   ["--out", "r.parquet", "--format", "json", "--threshold", "0.9"]]


@fuzz(80)
@given(data=st.data())
def test_monitor_takes_any_csv(capsys, workdir, healthy_rows, data):
    d = workdir()
    src = d / "series.csv"
    src.write_bytes(data.draw(csv_files(healthy_rows), label="csv"))
    opts = data.draw(st.sampled_from(MONITOR_OPTIONS), label="options")
    outputs = [d / o for o in opts if o.startswith(("r.", "s."))]
    before = listing(d)
    code, out, err = cli(capsys, "monitor", src, *[d / o if o.startswith(("r.", "s.")) else o
                                                    for o in opts], "--no-progress")
    json_out = "--format" in opts
    check_contract(code, out, err, names=(src,), json_out=json_out, before=before, workdir=d,
                   outputs=outputs)
    if code != 2:
        if json_out:
            assert strict_json(out)["rows"] >= 1
        elif "--out" not in opts:
            assert out.startswith("time,status,p_no_fault")


STATE_ATTACKS = [b"", b"{", b"[]", b"null", b'{"kind": "fdi-expert-monitor-run"}',
                 b'{"kind": "fdi-expert-monitor-run", "version": 1, "monitor": []}',
                 b'{"kind": "fdi-expert-monitor-run", "version": 1, "monitor": {}}',
                 b"\xff\xfe", b'{"kind": "fdi-expert-monitor-run", "version": 1, '
                 b'"out_bytes": "x", "monitor": {"kind": "fdi-expert-monitor-state"}}']


@pytest.fixture(scope="module")
def saved_run_state(tmp_path_factory, healthy_rows):
    """A real monitor run's state file (--state), as a document to damage."""
    import io
    from contextlib import redirect_stderr, redirect_stdout
    d = tmp_path_factory.mktemp("state")
    cols, rows = healthy_rows
    (d / "s.csv").write_text(",".join(cols) + "\n" + "\n".join(
        ",".join(repr(float(v)) for v in r) for r in rows[:60]) + "\n")
    with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()), \
            warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["monitor", str(d / "s.csv"), "--out", str(d / "r.csv"), "--state",
                     str(d / "st.json"), "--no-progress"]) == 0
    return _Quiet(json.loads((d / "st.json").read_text()), name="saved state")


@fuzz(50)
@given(data=st.data())
def test_monitor_resumes_from_any_state_file(capsys, workdir, healthy_rows, saved_run_state,
                                             data):
    d = workdir()
    cols, rows = healthy_rows
    src = d / "series.csv"
    src.write_text(",".join(cols) + "\n" + "\n".join(
        ",".join(repr(float(v)) for v in r) for r in rows) + "\n")    # 60 rows past the state
    state = d / "s.json"
    if data.draw(st.integers(0, 4), label="attack") == 0:
        state.write_bytes(data.draw(st.sampled_from(STATE_ATTACKS), label="state"))
    else:
        doc = data.draw(mutated_documents(saved_run_state, n_max=3), label="state")
        state.write_text(json.dumps(doc, allow_nan=True))
    code, out, err = cli(capsys, "monitor", src, "--out", d / "r.csv", "--state", state,
                         "--no-progress", "--format", "json")
    check_contract(code, out, err, names=(state, src), json_out=True)


@st.composite
def parquet_tables(draw, base):
    import pyarrow as pa
    cols, rows = base
    n = draw(st.integers(0, 40))
    arrays, names = [], []
    for j, c in enumerate(cols):
        if draw(st.integers(0, 9)) == 0:
            continue
        kind = draw(st.sampled_from(["float"] * 6 + ["int", "str", "bool", "ts", "null",
                                                     "float32", "nan"]))
        v = rows[:n, j]
        if kind == "float":
            a = pa.array(v)
        elif kind == "float32":
            a = pa.array(v.astype(np.float32))
        elif kind == "int":
            a = pa.array(v.astype(np.int64))
        elif kind == "str":
            a = pa.array([draw(st.sampled_from(HOSTILE_CELLS + [repr(x)])) for x in v])
        elif kind == "bool":
            a = pa.array(v > 100)
        elif kind == "ts":
            a = pa.array((v * 1e9).astype("datetime64[ns]"))
        elif kind == "nan":
            a = pa.array(np.where(np.arange(n) % 2, np.nan, np.inf))
        else:
            a = pa.nulls(n)
        arrays.append(a)
        names.append(draw(st.sampled_from([c] * 8 + HEADER_EXTRAS)))
    meta = draw(st.sampled_from([None, b'{"engine_speed": "rpm"}', b'{"engine_speed": "rad/s"}',
                                 b"not json", b"[]", b'{"engine_speed": 1}', b"{}",
                                 b'{"x": "y"}']))
    table = pa.Table.from_arrays(arrays, names=names) if arrays else pa.table({})
    if meta is not None:
        table = table.replace_schema_metadata({b"fdi_expert.units": meta})
    return table


@fuzz(30)
@given(data=st.data())
def test_monitor_takes_any_parquet(capsys, workdir, healthy_rows, data):
    import pyarrow.parquet as pq
    d = workdir()
    src = d / "series.parquet"
    if data.draw(st.integers(0, 5)) == 0:
        src.write_bytes(data.draw(st.sampled_from([b"", b"PAR1", b"PAR1\x00\x00PAR1",
                                                   b"time,engine_speed\n0,1\n"]), label="bytes"))
    else:
        try:
            pq.write_table(data.draw(parquet_tables(healthy_rows), label="table"), src)
        except Exception:            # pyarrow refuses to write it (duplicate names, ...)
            src.write_bytes(b"PAR1")
    out_path = d / "r.csv"
    before = listing(d)
    code, out, err = cli(capsys, "monitor", src, "--out", out_path, "--format", "json",
                         "--no-progress")
    check_contract(code, out, err, names=(src,), json_out=True, before=before, workdir=d,
                   outputs=(out_path,))


# -- evaluate -----------------------------------------------------------------------------------

@fuzz(40)
@given(data=st.data())
def test_evaluate_fails_fast_on_any_bad_campaign(capsys, workdir, docs, data, monkeypatch):
    import fdi_expert.evaluate as evaluate
    d = workdir()
    camp = d / "c.yaml"
    camp.write_bytes(data.draw(yaml_files(docs["campaign"]), label="campaign"))
    fmt = data.draw(st.sampled_from(["json", "text"]), label="format")
    ran: list[str] = []
    real = evaluate.run_configuration

    def counted(c, truth, *args, **kwargs):
        ran.append(truth.name)
        return real(c, truth, *args, **kwargs)

    with monkeypatch.context() as m:
        m.setattr(evaluate, "run_configuration", counted)
        code, out, err = cli(capsys, "evaluate", camp, "--format", fmt)
    check_contract(code, out, err, names=(camp,), json_out=fmt == "json")
    assert code in (0, 2)
    if code == 2:
        assert not ran, f"a bad campaign must fail before any run (ran {ran})"


# -- j1939 decode -------------------------------------------------------------------------------

@st.composite
def candump_lines(draw):
    kind = draw(st.sampled_from(["good"] * 5 + ["text", "weird"]))
    if kind == "text":
        return draw(st.text(max_size=40))
    t = draw(st.one_of(st.floats(0, 2e9).map(lambda x: f"{x:.6f}"),
                       st.sampled_from(["-1.0", "0", "9" * 400, "1.", "1e5", "nan", "1670000000"])))
    pgn = draw(st.sampled_from([0xF004, 0xFEF2, 0xFEEF, 0xFEDF, 0xFEBE, 0xFEF6, 0xFE92, 0xFEE3,
                                0xFEA3, 0xFEA2, 0xFEF5, 0xFF00, 0xFECA, 0xFEF0]))
    prio = draw(st.integers(0, 7))
    sa = draw(st.sampled_from([0x00, 0x01, 0xFE, 0xFF, 0x17]))
    can_id = (prio << 26) | (pgn << 8) | sa
    ident = draw(st.sampled_from([f"{can_id:08X}", f"{can_id:X}", "7FF", "123", "1FFFFFFF",
                                  "FFFFFFFF", f"{can_id:08x}"]))
    payload = draw(st.binary(min_size=0, max_size=draw(st.sampled_from([8, 8, 8, 64]))))
    sep = draw(st.sampled_from(["#", "#", "##1", "#R", "##"]))
    line = f"({t}) {draw(st.sampled_from(['can0', 'vcan0', 'x']))} {ident}{sep}{payload.hex()}"
    if kind == "weird":
        line = draw(st.sampled_from([line + " R", line + " T", line + "Z", line[:-1],
                                     line.replace("(", ""), line + " extra", "  " + line]))
    return line


@fuzz(50)
@given(data=st.data())
def test_j1939_decode_takes_any_log(capsys, workdir, data):
    d = workdir()
    suffix = data.draw(st.sampled_from([".log"] * 4 + [".asc", ".blf", ".txt"]), label="suffix")
    log = d / f"engine{suffix}"
    if suffix == ".blf" or data.draw(st.integers(0, 9)) == 0:
        log.write_bytes(data.draw(st.binary(max_size=200), label="bytes"))
    elif suffix == ".asc":
        body = "\n".join(data.draw(st.lists(st.one_of(
            st.text(max_size=40),
            st.sampled_from(["date Mon Dec 13 08:00:00.000 am 2026",
                             "base hex  timestamps absolute",
                             "   0.010000 1  18FEF100x       Rx   d 8 00 01 02 03 04 05 06 07",
                             "   0.020000 1  CF00400x        Rx   d 8 FF FF FF FF FF FF FF FF",
                             "   nan 1  CF00400x        Rx   d 8 FF FF",
                             "   0.030000 1  CF00400x        Rx   d 9 00"])), max_size=8),
            label="asc"))
        log.write_text(body, encoding="utf-8", errors="surrogatepass")
    else:
        lines = data.draw(st.lists(candump_lines(), max_size=25), label="lines")
        log.write_text("\n".join(lines) + "\n", encoding="utf-8", errors="surrogatepass")
    out_path = d / data.draw(st.sampled_from(["s.csv", "s.parquet"]), label="out")
    args = ["j1939", "decode", log, "--out", out_path]
    args += data.draw(st.sampled_from([[], ["--period", "0.5"], ["--source-address", "0x01"],
                                       ["--source-address", "300"], ["--period", "1e-9"]]),
                      label="options")
    before = listing(d)
    code, out, err = cli(capsys, *args)
    names = (log,) if "300" not in args else ("--source-address", "source address", log)
    check_contract(code, out, err, names=names, before=before, workdir=d, outputs=(out_path,))
    assert code in (0, 2)


# -- fleet monitor ------------------------------------------------------------------------------

@st.composite
def history_trees(draw):
    """(relative path, is a directory, bytes) of a malformed history."""
    names = st.sampled_from(["engine_id=ME-port", "engine_id=", "engine_id=../x", "ME-port",
                             "engine_id=ME port", "day=2026-12-01", "_SUCCESS", ".hidden",
                             "engine_id=" + "x" * 80])
    days = st.sampled_from(["day=2026-12-01", "day=2026-13-01", "day=yesterday", "2026-12-01",
                            "day=", "_tmp", ".DS_Store"])
    entries = []
    for _ in range(draw(st.integers(0, 3))):
        e = draw(names)
        if draw(st.booleans()):
            entries.append((e, False, draw(st.binary(max_size=20))))
            continue
        entries.append((e, True, b""))
        for _ in range(draw(st.integers(0, 2))):
            day = draw(days)
            entries.append((f"{e}/{day}", True, b""))
            # files that are not Parquet; .parquet only where the layout is already wrong, so
            # that no cluster is started for a dataset that would then be read
            entries.append((f"{e}/{day}/{draw(st.sampled_from(['part-0.csv', 'notes.txt']))}",
                            False, draw(st.binary(max_size=20))))
    return entries


@fuzz(40)
@given(data=st.data())
def test_fleet_monitor_refuses_any_malformed_history_or_registry(capsys, workdir, docs, data):
    d = workdir()
    hist = d / "history"
    hist.mkdir()
    for rel, is_dir, content in data.draw(history_trees(), label="tree"):
        p = hist / rel
        if not p.resolve().is_relative_to(hist.resolve()) or p.exists():
            continue
        try:
            if is_dir:
                p.mkdir(parents=True)
            elif p.parent.is_dir():
                p.write_bytes(content)
        except OSError:             # a file where the tree wants a folder
            pass
    args = ["fleet", "monitor", hist, "--out", d / "results"]
    names = [hist]
    if data.draw(st.booleans(), label="registry"):
        reg = d / "engines.yaml"
        reg.write_bytes(data.draw(yaml_files(docs["registry"]), label="registry file"))
        args += ["--registry", reg]
        names.append(reg)
    fmt = data.draw(st.sampled_from(["json", "text"]), label="format")
    code, out, err = cli(capsys, *args, "--format", fmt)
    check_contract(code, out, err, names=names, json_out=fmt == "json",
                   outputs=(d / "results",))
    assert code == 2            # no such history can be monitored


# -- the library --------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def dx():
    from fdi_expert import load_diagnoser
    return load_diagnoser()


def _only(error: type[FdiError], f, *args, **kwargs):
    """Call f: a result, or the documented error; no other exception, and no RuntimeWarning
    (numbers gone wrong); the documented J1939Warning is allowed."""
    from fdi_expert.io.j1939 import J1939Warning
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        warnings.simplefilter("ignore", J1939Warning)
        try:
            return f(*args, **kwargs)
        except error:
            return None


@fuzz(300)
@given(meas=st.one_of(
    st.dictionaries(channels_st, values_st, max_size=8),
    st.builds(lambda ch, extra: {**{c: 1500.0 if c == "engine_speed" else 70.0 for c in ch},
                                 **extra},
              st.lists(st.sampled_from(MEASURED), unique=True),
              st.dictionaries(st.sampled_from(MEASURED), values_st, max_size=4)),
    json_any),
    t=st.one_of(st.none(), numbers, st.sampled_from(TIMES), json_any),
    eid=st.one_of(st.none(), texts, st.integers(), json_any))
def test_library_diagnose_takes_any_mapping(dx, base_measurements, meas, t, eid):
    if isinstance(meas, dict) and meas and all(k in MEASURED for k in meas):
        meas = {**base_measurements, **meas}
    d = _only(InputError, dx.diagnose, meas, time=t, engine_id=eid)
    if d is not None:
        doc = d.to_dict()
        json.dumps(doc, allow_nan=False)
        assert d.status in ("normal", "fault", "anomaly", "indeterminate")
        assert d.p_no_fault is None or math.isnan(d.p_no_fault) or 0 <= d.p_no_fault <= 1


@fuzz(60)
@given(frame=st.one_of(
    st.dictionaries(channels_st, st.lists(values_st, min_size=0, max_size=4), max_size=5),
    st.dictionaries(st.sampled_from(MEASURED), st.lists(numbers, min_size=3, max_size=3),
                    min_size=1),
    json_any))
def test_library_diagnose_frame_takes_any_columns(dx, frame):
    out = _only(InputError, dx.diagnose_frame, frame)
    if out is not None:
        assert set(out["status"]) <= {"normal", "fault", "anomaly", "indeterminate"}


@fuzz(60)
@given(data=st.data())
def test_library_monitor_update_takes_any_samples(dx, base_measurements, data):
    from fdi_expert import Monitor
    mon = Monitor(dx)
    for _ in range(data.draw(st.integers(1, 3), label="calls")):
        n = data.draw(st.integers(0, 5), label="n")
        t = data.draw(st.one_of(
            st.lists(numbers, min_size=n, max_size=n),
            st.builds(lambda a, s, n=n: [a + i * s for i in range(n)],
                      st.floats(0, 1e6), st.sampled_from([1.0, 0.2, 1e-9, 60.0, -1.0])),
            numbers, json_any), label="time")
        samples = data.draw(st.one_of(
            st.builds(lambda m, n=n: {k: [v] * n for k, v in m.items()},
                      st.just(base_measurements)),
            st.dictionaries(channels_st, st.one_of(values_st, st.lists(values_st, min_size=n,
                                                                       max_size=n)),
                            max_size=4),
            json_any), label="samples")
        _only(InputError, mon.update, t, samples)
    json.dumps(mon.state_dict(), allow_nan=False)


@fuzz(60)
@given(data=st.data())
def test_library_monitor_from_state_takes_any_document(dx, saved_run_state, data):
    from fdi_expert import Monitor
    state = data.draw(st.one_of(mutated_documents(saved_run_state["monitor"], n_max=3),
                                json_any), label="state")
    mon = _only(InputError, Monitor.from_state, dx, state)
    if mon is not None:           # a restored monitor goes on, or refuses the next rows
        t0 = (mon.last_time or 0.0) + 1.0
        _only(InputError, mon.update, [t0, t0 + 1.0],
              {"engine_speed": [1500.0, 1500.0], "rack_position": [70.0, 70.0]})


@fuzz(60)
@given(data=st.data())
def test_library_loaders_take_any_yaml(workdir, docs, model, data):
    from fdi_expert import load_engine, load_kb
    from fdi_expert.evaluate import load_campaign
    from fdi_expert.fleet import load_registry
    from fdi_expert.model.simulate import load_scenario
    which = data.draw(st.sampled_from(["kb", "expert", "model", "scenario", "campaign",
                                       "registry"]), label="which")
    p = workdir() / "x.yaml"
    p.write_bytes(data.draw(yaml_files(docs[which]), label="file"))
    if which in ("kb", "expert"):
        _only(KnowledgeBaseError, load_kb, p)
    elif which == "model":
        _only(ModelError, load_engine, p)
    elif which == "scenario":
        _only(ScenarioError, load_scenario, p, model)
    elif which == "campaign":
        _only(ScenarioError, load_campaign, p)
    else:
        _only(InputError, load_registry, p)


@fuzz(60)
@given(data=st.data())
def test_library_series_and_snapshot_readers_take_any_text(workdir, healthy_rows,
                                                           base_measurements, data):
    from fdi_expert.io.series import CsvReader, read_series
    from fdi_expert.io.snapshot import read_snapshots
    d = workdir()
    csv_path = d / "s.csv"
    csv_path.write_bytes(data.draw(st.one_of(csv_files(healthy_rows), st.binary(max_size=60)),
                                   label="csv"))
    mono = data.draw(st.booleans(), label="monotonic")
    s = _only(InputError, read_series, csv_path, require_monotonic=mono)
    if s is not None:
        assert all(len(v) == len(s.time) for v in s.channels.values())
    reader = _only(InputError, CsvReader, csv_path, chunk_rows=data.draw(st.integers(1, 7)))
    if reader is not None:
        _only(InputError, lambda: list(reader))
    j = d / "s.json"
    j.write_bytes(data.draw(st.one_of(snapshot_files(base_measurements), st.binary(max_size=60)),
                            label="json"))
    _only(InputError, read_snapshots, str(j))


@fuzz(40)
@given(data=st.data())
def test_library_j1939_decoders_take_any_frames(data):
    from fdi_expert.io import j1939 as J
    frames = data.draw(st.lists(st.one_of(
        st.tuples(st.floats(0, 1e5), st.integers(0, 2 ** 29 - 1), st.binary(max_size=8)),
        st.tuples(numbers, st.integers(-5, 2 ** 32), st.binary(max_size=70)),
        json_any), max_size=20), label="frames")
    period = data.draw(st.sampled_from([1.0, 0.1, 1e-9, 0.0, -1.0, float("nan"), 1e300]),
                       label="period")
    _only(InputError, lambda: J.decode_frames(frames, period_s=period))


@fuzz(25)
@given(data=st.data())
def test_library_fleet_engine_task_takes_any_parquet(workdir, healthy_rows, data):
    """One engine's task (what a fleet worker runs) returns its error, never raises: a raised
    exception would come back from the cluster as a traceback."""
    import pyarrow.parquet as pq

    from fdi_expert.fleet import EngineJob, Partition, run_engine
    d = workdir()
    p = d / "part-0.parquet"
    if data.draw(st.integers(0, 4)) == 0:
        p.write_bytes(data.draw(st.binary(max_size=40), label="bytes"))
    else:
        try:
            pq.write_table(data.draw(parquet_tables(healthy_rows), label="table"), p)
        except Exception:
            p.write_bytes(b"PAR1")
    job = EngineJob("ME-port", (Partition("ME-port", "2026-12-01", (str(p),)),),
                    str(shipped("models/reference-engine.yaml")),
                    (str(shipped("knowledge/injection.yaml")),), 0.5, str(d / "out"))
    r = run_engine(job)
    assert r["engine_id"] == "ME-port"
    if "error" in r:
        assert isinstance(r["error"], str) and r["error"]
        assert not (d / "out").exists() or not list((d / "out").rglob("*.tmp"))


# -- the real entry point -----------------------------------------------------------------------

def _entry():
    exe = shutil.which("fdi-expert")
    return [exe] if exe else [sys.executable, "-m", "fdi_expert.cli"]


@settings(max_examples=3, **_SETTINGS)
@given(data=st.data())
@example(data=None)
def test_the_installed_command_never_shows_a_traceback(tmp_path, base_measurements, data):
    """Hostile standard input through the installed console script: ``diagnose -`` and
    ``monitor -`` (a live pipe)."""
    if data is None:      # the nastiest known inputs
        snap = b'{"measurements": {"engine_speed": ' + b"9" * 5000 + b"}}"
        rows = b"time,engine_speed,rack_position\n0,1500,70\n\n1,fast,70\n"
    else:
        snap = data.draw(snapshot_files(base_measurements), label="snapshot")
        rows = data.draw(st.binary(max_size=80), label="rows")
    for args, stdin in ((["diagnose", "-", "--format", "json"], snap),
                        (["monitor", "-", "--no-progress"], rows)):
        p = subprocess.run(_entry() + args, input=stdin, capture_output=True, cwd=tmp_path,
                           timeout=120)
        err = p.stderr.decode("utf-8", errors="replace")
        out = p.stdout.decode("utf-8", errors="replace")
        check_contract(p.returncode, "" if args[0] == "monitor" else out, err,
                       json_out=args[0] == "diagnose")
        if p.returncode == 2:
            assert "<stdin>" in err, err


def test_the_installed_command_on_a_bad_scenario_and_model(tmp_path):
    sc = tmp_path / "s.yaml"
    sc.write_text("kind: fdi-expert-scenario\nprofile:\n  - {hold: 10, engine_speed: 1500, "
                  "rack_position: " + "9" * 5000 + "}\n")
    m = tmp_path / "m.yaml"
    m.write_text(shipped("models/reference-engine.yaml").read_text(encoding="utf-8")
                 .replace("date: ", "date: 2026-02-30 #", 1))
    for args, name in ((["simulate", sc, "--out", tmp_path / "x.csv"], sc),
                       (["signatures", "--model", m], m)):
        p = subprocess.run(_entry() + [str(a) for a in args], capture_output=True, text=True,
                           cwd=tmp_path, timeout=120)
        check_contract(p.returncode, p.stdout, p.stderr, names=(name,),
                       outputs=(tmp_path / "x.csv",))
        assert p.returncode == 2, p.stderr


# -- defects found by these properties, fixed (fdi_expert/io/, model/): each as it was found -------

@pytest.mark.parametrize(("name", "text", "match"), [
    ("huge-int", "a: " + "9" * 5000 + "\n", r"x\.yaml:1: bad YAML value '9+\.\.\.': Exceeds the "
                                            r"limit \(4300 digits\)"),
    ("impossible-date", "date: 2026-02-30\n", r"x\.yaml:1: bad YAML value '2026-02-30': day is "
                                               r"out of range for month"),
    ("base-60", "a: " + "1:" * 3000 + "0\n", r"x\.yaml:1: bad YAML value '1:1:1.*\.\.\.': "
                                       # our bound, or PyYAML's own (6.0.5 and later)
                                       r"(a whole number beyond any float|exceeded maximum \(1000\) "
                                       r"places) \(YAML 1\.1 reads 1:2:3 as a base-60 number"),
    ("control-character", "a: 1\nb:\x00 2\n", r"x\.yaml:2: malformed YAML: character U\+0000 is "
                                                r"not allowed"),
    # ours, or PyYAML's own limit (6.0.4 and later parse no deeper than their maximum)
    ("deep-nesting", "a: " + "[" * 2000 + "]" * 2000 + "\n",
     r"x\.yaml:1: (nested more than 64 levels deep|malformed YAML: exceeded maximum nesting "
     r"depth)"),
], ids=lambda v: v if isinstance(v, str) and len(v) < 20 else None)
def test_fixed_yaml_values_python_cannot_hold_are_one_line_errors(capsys, workdir, name, text,
                                                                  match):
    """Were ValueError (int digits limit, datetime), RecursionError, or a two-line message, from
    io/yamlio.py: a traceback (status 1) from every command reading YAML."""
    d = workdir()
    p = d / "x.yaml"
    p.write_text(text, encoding="utf-8")
    for args in (["kb", "check", p], ["simulate", p, "--out", d / "s.csv"], ["evaluate", p],
                 ["signatures", "--model", p]):
        code, out, err = cli(capsys, *args)
        check_contract(code, out, err, names=(p,), outputs=(d / "s.csv",))
        assert code == 2 and re.search(match, err), (args, err)


@pytest.mark.parametrize("fmt", ["json", "text"])
def test_fixed_a_lone_surrogate_in_a_snapshot_is_an_input_error(capsys, workdir, fmt):
    """JSON allows "\\ud800" alone; printing it failed (UnicodeEncodeError, a traceback,
    status 1) in io/snapshot.py's caller. Now refused where the JSON is read."""
    d = workdir()
    p = d / "s.json"
    p.write_bytes(b'{"engine_id": "\\ud800", "measurements": {"engine_speed": 1500}}')
    code, out, err = cli(capsys, "diagnose", p, "--format", fmt)
    check_contract(code, out, err, names=(p,))
    assert code == 2 and "engine_id: text with a lone UTF-16 surrogate" in err, err
    p.write_bytes(b'{"measurements": {"a\\nb\\ud800": 1}}')        # a key: shown on one line
    code, out, err = cli(capsys, "diagnose", p, "--format", fmt)
    check_contract(code, out, err, names=(p,))
    assert code == 2 and "measurements.'a\\nb\\ud800'" in err, err
    p.write_bytes(b'{"engine_id": "\\ud83d\\ude00 ME-port", "measurements": {}}')
    code, out, err = cli(capsys, "diagnose", p, "--format", "json")   # a pair is one character
    assert code == 0 and strict_json(out)["engine_id"] == "\U0001f600 ME-port"


def test_fixed_a_csv_with_a_byte_order_mark_keeps_its_time_column(workdir):
    """A spreadsheet's "CSV UTF-8" starts with a BOM: the header read '\\ufefftime', so the time
    column was ignored and rows taken 1 s apart (times 0, 5, 10 read as 0, 1, 2)."""
    from fdi_expert.io.series import read_series
    p = workdir() / "s.csv"
    p.write_bytes(b"\xef\xbb\xbftime,engine_speed,rack_position\n"
                  b"0,1500,70\n5,1500,70\n10,1500,70\n")
    s = read_series(p)
    assert s.time.tolist() == [0.0, 5.0, 10.0] and s.warnings == ()


def test_fixed_a_parquet_file_with_a_duplicated_column_is_an_input_error(capsys, workdir):
    """Was AttributeError ('DataFrame' object has no attribute 'dtype') in io/series.py: a
    traceback from monitor, and a fleet task that raised instead of returning its error."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from fdi_expert.fleet import EngineJob, Partition, run_engine
    d = workdir()
    p = d / "s.parquet"
    pq.write_table(pa.Table.from_arrays([pa.array([0.0, 1.0]), pa.array([1500.0, 1500.0]),
                                         pa.array([1500.0, 1500.0])],
                                        names=["time", "engine_speed", "engine_speed"]), p)
    code, out, err = cli(capsys, "monitor", p, "--out", d / "r.csv")
    check_contract(code, out, err, names=(p,), outputs=(d / "r.csv",))
    assert code == 2 and "duplicate column(s) engine_speed" in err, err
    job = EngineJob("ME-port", (Partition("ME-port", "2026-12-01", (str(p),)),),
                    str(shipped("models/reference-engine.yaml")),
                    (str(shipped("knowledge/injection.yaml")),), 0.5, None)
    assert "duplicate column(s) engine_speed" in run_engine(job)["error"]


def test_fixed_a_j1939_timestamp_beyond_any_float_is_an_input_error(capsys, workdir):
    """A candump timestamp of 400 digits reads as inf; math.ceil(inf) raised OverflowError in
    io/j1939.py (a traceback); so did a finite time over a tiny --period."""
    d = workdir()
    log = d / "e.log"
    log.write_text(f"({'9' * 400}) can0 0CF00400#0102030405060708\n")
    code, out, err = cli(capsys, "j1939", "decode", log, "--out", d / "s.csv")
    check_contract(code, out, err, names=(log,), outputs=(d / "s.csv",))
    assert code == 2 and "e.log:1: timestamp inf is not a finite number of seconds" in err, err
    log.write_text(f"({'9' * 300}) can0 0CF00400#0102030405060708\n")
    code, out, err = cli(capsys, "j1939", "decode", log, "--out", d / "s.csv", "--period",
                         "1e-9")
    check_contract(code, out, err, names=(log,), outputs=(d / "s.csv",))
    assert code == 2 and "is not a finite number of periods of 1e-09 s" in err, err


@pytest.mark.parametrize("origin", ["x", "1e30", " ", "2026-02-30T00:00:00"])
def test_fixed_a_damaged_time_origin_is_an_input_error(workdir, origin):
    """A resumed run passes the state's time origin to the reader: pandas' errors
    (OutOfBoundsDatetime, DateParseError, OverflowError) came through io/series.py."""
    from fdi_expert.io.series import CsvReader
    p = workdir() / "s.csv"
    p.write_text("time,engine_speed\n2026-12-13T08:00:00Z,1500\n")
    with pytest.raises(InputError, match=r"s\.csv: time origin .* is not an ISO 8601 time"):
        CsvReader(p, time_origin=origin)


# -- defects these properties found (A-J), fixed: each test is the minimal reproduction ---------

@pytest.mark.parametrize("command", ["monitor", "identify"])
def test_defect_a_warnings_before_the_error_give_two_lines(capsys, workdir, base_measurements,
                                                         command):
    d = workdir()
    p = d / "w.csv"                                # no time column: a warning, then the error
    if command == "monitor":                       # ... a cell that is not a number
        p.write_text("engine_speed,rack_position\n1500,70\n1500,fast\n")
    else:                                          # ... too few rows to identify a model
        p.write_text(",".join(base_measurements) + "\n" +
                     ",".join(str(v) for v in base_measurements.values()) + "\n")
    out_path = d / ("r.csv" if command == "monitor" else "m.yaml")
    code, out, err = cli(capsys, command, p, "--out", out_path)
    assert code == 2 and len(err.splitlines()) == 1, err


def test_defect_g_a_bad_series_with_state_leaves_results_and_state(capsys, workdir):
    d = workdir()
    p = d / "bad.csv"
    p.write_text("time;engine_speed\n0;1500\n")
    before = listing(d)
    code, out, err = cli(capsys, "monitor", p, "--out", d / "r.csv", "--state", d / "s.json")
    assert code == 2
    check_contract(code, out, err, names=(p,), before=before, workdir=d,
                   outputs=(d / "r.csv", d / "s.json"))


def test_defect_h_a_j1939_warning_is_shown_as_python_shows_it(capsys, workdir):
    d = workdir()
    log = d / "w.log"
    log.write_text("(1.0) can0 18FEA201#0102030405060708\n(1.1) can0 18FEA2FE#0102030405060708\n"
                   "(1.2) can0 1FFFFFFF#Rf4\n")       # PGN 65186 from two sources, a bad line
    code, out, err = cli(capsys, "j1939", "decode", log, "--out", d / "s.csv")
    check_contract(code, out, err, names=(log,), outputs=(d / "s.csv",))


def test_defect_b_a_nanosecond_sampling_period_exhausts_memory(capsys, workdir):
    d = workdir()
    p = d / "ns.csv"
    p.write_text("time,engine_speed,rack_position\n0,1500,70\n1e-9,1500,70\n2e-9,1500,70\n")
    code, out, err = cli(capsys, "monitor", p, "--out", d / "r.csv")
    check_contract(code, out, err, names=(p,), outputs=(d / "r.csv",))


@pytest.fixture(scope="module")
def resumable(tmp_path_factory):
    d = tmp_path_factory.mktemp("resumable")
    (d / "s.csv").write_text("time,engine_speed,rack_position\n" +
                             "".join(f"{i},1500,70\n" for i in range(40)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import io
        from contextlib import redirect_stderr, redirect_stdout
        with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()):
            assert main(["monitor", str(d / "s.csv"), "--out", str(d / "r.csv"), "--state",
                         str(d / "st.json"), "--no-progress"]) == 0
    return d, json.loads((d / "st.json").read_text())


@pytest.mark.parametrize(("key", "value"), [("monitor", "x"), ("monitor", None),
                                            ("out_bytes", "yes"), ("out_bytes", -5),
                                            ("out_bytes", 1e400)])
def test_defect_c_a_damaged_run_state_raises_a_python_error(capsys, workdir, resumable, key,
                                                            value):
    src, doc = resumable
    d = workdir()
    shutil.copy(src / "s.csv", d / "s.csv")
    shutil.copy(src / "r.csv", d / "r.csv")
    (d / "st.json").write_text(json.dumps({**doc, key: value}))
    code, out, err = cli(capsys, "monitor", d / "s.csv", "--out", d / "r.csv", "--state",
                         d / "st.json")
    check_contract(code, out, err, names=(d / "st.json",))
    assert code == 2


@pytest.mark.parametrize(("key", "value"), [("n_rows", float("inf")), ("normal_since", "short")])
def test_defect_d_a_damaged_monitor_state_raises_a_python_error(dx, key, value):
    from fdi_expert import Monitor
    m = Monitor(dx)
    m.update([0.0, 1.0, 2.0], {"engine_speed": [1500.0] * 3, "rack_position": [70.0] * 3})
    state = m.state_dict()
    state[key] = state[key][:-1] if value == "short" else value
    with pytest.raises(InputError):
        Monitor.from_state(dx, state).update(
            [3.0, 4.0], {"engine_speed": [1500.0] * 2, "rack_position": [70.0] * 2})


def test_defect_e_a_state_that_is_not_a_mapping_raises_type_error(dx):
    from fdi_expert import Monitor
    with pytest.raises(InputError):
        Monitor.from_state(dx, 0.0)


def test_defect_i_ragged_samples_raise_value_error(dx):
    from fdi_expert import Monitor
    with pytest.raises(InputError):
        Monitor(dx).update([0.0, 1.0], {"engine_speed": [1500.0, [1.0]]})


def test_defect_d_a_state_with_a_short_list_raises_index_error(dx):
    from fdi_expert import Monitor
    m = Monitor(dx)
    m.update([0.0, 1.0, 2.0], {"engine_speed": [1500.0] * 3, "rack_position": [70.0] * 3})
    state = m.state_dict()
    state["ma_prev"] = []
    with pytest.raises(InputError):
        Monitor.from_state(dx, state).update(
            [3.0, 4.0], {"engine_speed": [1500.0] * 2, "rack_position": [70.0] * 2})


def test_defect_j_times_near_the_float_limit_overflow(dx):
    """Times near the float limit are refused (an InputError), not an overflow warning."""
    from fdi_expert import Monitor
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with pytest.raises(InputError, match=r"time\[0\]: expected a finite number of seconds "
                                             r"within \+-1e\+11"):
            Monitor(dx).update([-1e308, 0.0, 10.2], {"engine_speed": [1500.0] * 3,
                                                     "rack_position": [70.0] * 3})


def test_defect_f_kb_build_names_the_expert_layer_for_a_broken_model(capsys, workdir):
    d = workdir()
    text = shipped("models/reference-engine.yaml").read_text(encoding="utf-8")
    m = re.search(r"  a_c:\n    value:\n    - [^\n]+\n    - ([^\n]+)\n", text)
    assert m, "a_c not found in the model file"
    model = d / "m.yaml"                   # air flow coefficient a_c1 made absurd: -1281
    model.write_text(text.replace(m.group(0), m.group(0).replace(m.group(1), "-1281"), 1))
    code, out, err = cli(capsys, "kb", "build", "--model", model, "--out", d / "kb.yaml")
    assert code == 2
    check_contract(code, out, err, names=(model,), outputs=(d / "kb.yaml",))


# -- troubleshoot and report --------------------------------------------------------------------

ANSWERS = ["found", "not_found", "high", "normal", "low", "worn", "good", "skip", "quit", "",
           "?", "found=1", "\x00", "é", "fails", "disagrees", "x" * 300]


@fuzz(60)
@given(data=st.data())
def test_troubleshoot_takes_any_snapshot_and_any_answers(capsys, workdir, base_measurements,
                                                         data, monkeypatch):
    import io
    d = workdir()
    snap = d / "snap.json"
    snap.write_bytes(data.draw(snapshot_files(base_measurements), label="file"))
    answers = data.draw(st.lists(st.one_of(st.sampled_from(ANSWERS), st.text(max_size=8)),
                                 max_size=6), label="answers")
    monkeypatch.setattr(sys, "stdin", io.StringIO("".join(a.replace("\n", " ") + "\n"
                                                          for a in answers)))
    fmt = data.draw(st.sampled_from(["json", "text"]), label="format")
    args = ["troubleshoot", snap, "--format", fmt]
    obs = data.draw(st.lists(st.sampled_from(["leak_inspection=found", "leak_inspection=maybe",
                                              "nope=found", "filter_dp_reading", "=",
                                              "fuel_sample=in_spec"]), max_size=2),
                    label="observe")
    for o in obs:
        args += ["--observe", o]
    stop = data.draw(st.sampled_from([None, "0.5", "0.99", "1.5", "nan", "x"]), label="stop")
    if stop is not None:
        args += [f"--stop-at={stop}"]
    before = listing(d)
    code, out, err = cli(capsys, *args)
    names = (snap, "--observe", "--stop-at", "leak_inspection", "nope", "fuel_sample",
             "filter_dp_reading", "=")
    check_contract(code, out, err, names=names, json_out=fmt == "json", before=before,
                   workdir=d)
    if code == 0 and fmt == "json":
        t = strict_json(out)
        assert t["conclusion"] is None or t["conclusion"]["probability"] >= 0.5


@pytest.fixture(scope="module")
def results_csv(tmp_path_factory, healthy_rows):
    import io
    from contextlib import redirect_stderr, redirect_stdout

    from fdi_expert.io.series import write_csv
    d = tmp_path_factory.mktemp("results")
    cols, values = healthy_rows
    write_csv(d / "s.csv", {c: values[:, j] for j, c in enumerate(cols)})
    with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()):
        assert main(["monitor", str(d / "s.csv"), "--out", str(d / "r.csv"),
                     "--no-progress"]) == 0
    return (d / "r.csv").read_text(encoding="utf-8")


@fuzz(40)
@given(data=st.data())
def test_report_takes_any_results_table(capsys, workdir, results_csv, data):
    d = workdir()
    lines = results_csv.splitlines()
    n_mut = data.draw(st.integers(0, 3), label="mutations")
    for _ in range(n_mut):
        i = data.draw(st.integers(0, len(lines) - 1), label="line")
        cells = lines[i].split(",")
        j = data.draw(st.integers(0, len(cells) - 1), label="cell")
        cells[j] = data.draw(st.one_of(st.sampled_from(["", "nan", "fault", "x", "1e400", "-1",
                                                        "\"", "F9", "2026-13-01"]),
                                       st.text(max_size=5)), label="value")
        lines[i] = ",".join(cells)
    if data.draw(st.booleans(), label="truncate"):
        lines = lines[:data.draw(st.integers(0, len(lines)), label="keep")]
    src = d / "r.csv"
    src.write_text("\n".join(lines) + "\n", encoding="utf-8", errors="surrogatepass")
    out = d / "report.html"
    before = listing(d)
    code, stdout, err = cli(capsys, "report", src, "--html", out)
    check_contract(code, stdout, err, names=(src,), before=before, workdir=d, outputs=(out,))
    if code == 0:
        import xml.etree.ElementTree as ET
        text = out.read_text(encoding="utf-8")
        ET.fromstring(text[text.index("<html"):])          # well-formed, whatever the input
