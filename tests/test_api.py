"""The public surface and the light import (house style 1 and 8)."""

from __future__ import annotations

import json
import subprocess
import sys

import fdi_expert

HEAVY = ("pgmpy", "sklearn", "statsmodels", "matplotlib", "skfuzzy", "torch", "pandas",
         "scipy.signal", "scipy.stats", "scipy.optimize")


def test_all_is_sorted_explicit_and_importable():
    assert fdi_expert.__all__ == sorted(fdi_expert.__all__)
    for name in fdi_expert.__all__:
        assert hasattr(fdi_expert, name), name


def _loaded_after(code: str) -> list[str]:
    prog = code + f"\nimport sys, json; print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"
    p = subprocess.run([sys.executable, "-c", prog], capture_output=True, text=True, check=True)
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_import_is_light():
    assert _loaded_after("import fdi_expert, fdi_expert.cli") == []


def test_diagnose_path_is_light(tmp_path):
    from fdi_expert.resources import shipped
    path = shipped("examples/snapshot.json")
    code = ("import io, contextlib\nfrom fdi_expert.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    assert main(['diagnose', {str(path)!r}, '--format', 'json']) == 0")
    assert _loaded_after(code) == []


def test_library_example_of_the_contract():
    dx = fdi_expert.load_diagnoser()
    from fdi_expert.resources import shipped
    meas = json.loads(shipped("examples/snapshot.json").read_text())["measurements"]
    d = dx.diagnose(meas)
    assert d.to_dict()["status"] == d.status
    assert [r.fault for r in d.ranking] and len(d.ranking) == 6
