"""The install: a light core, extras that a command names when they are missing, the lock that
CI installs with (pyproject.toml, fdi_expert/extras.py, .ci/)."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from importlib import metadata

import pytest
from conftest import ROOT

HEAVY = {"dask", "distributed", "bokeh", "python-can", "cantools"}


def _name(req: str) -> str:
    return re.split(r"[\s\[<>=!~;(]", req, maxsplit=1)[0].lower().replace("_", "-")


def _core_closure(dist: str) -> set[str]:
    """Every distribution the core install of ``dist`` pulls in (requirements without an
    ``extra ==`` marker, recursively, as installed here)."""
    seen: set[str] = set()
    todo = [dist]
    while todo:
        d = todo.pop()
        if d in seen:
            continue
        seen.add(d)
        try:
            reqs = metadata.requires(d) or []
        except metadata.PackageNotFoundError:
            continue
        for r in reqs:
            marker = r.split(";", 1)[1] if ";" in r else ""
            if "extra" in marker:
                continue
            todo.append(_name(r))
    return seen


def test_the_core_install_pulls_in_no_dask_bokeh_or_can_stack():
    core = _core_closure("fdi-expert")
    assert "pgmpy" in core and "numpy" in core          # the walk saw the real requirements
    assert not core & HEAVY, sorted(core & HEAVY)


def test_extras_are_declared_and_test_takes_them_all():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    extras = project["optional-dependencies"]
    assert {_name(r) for r in extras["fleet"]} == {"dask", "distributed", "bokeh"}
    assert {_name(r) for r in extras["can"]} == {"python-can", "cantools"}
    assert "fdi-expert[fleet,can]" in extras["all"]
    assert "fdi-expert[all]" in extras["test"]
    assert not {_name(r) for r in project["dependencies"]} & HEAVY


def test_every_locked_version_is_what_ci_installs():
    """The lock names each distribution once, pinned exactly, and fdi-expert itself not."""
    lines = [x for x in (ROOT / ".ci" / "constraints.txt").read_text().splitlines()
             if x and not x.startswith("#")]
    names = [_name(x) for x in lines]
    assert all(re.fullmatch(r"[A-Za-z0-9._-]+==[^=\s]+", x) for x in lines), lines
    assert len(names) == len(set(names)) and "fdi-expert" not in names
    assert {"pyyaml", "numpy", "pgmpy", "hypothesis", "dask", "cantools"} <= set(names)


def _without(modules: list[str], *argv: str) -> subprocess.CompletedProcess[str]:
    """The CLI in a process where ``modules`` cannot be imported (as on a core install)."""
    code = ("import sys\n"
            f"for m in {modules!r}: sys.modules[m] = None\n"
            "from fdi_expert.cli import main\n"
            f"sys.exit(main({list(argv)!r}))\n")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)


@pytest.mark.parametrize(("modules", "argv", "extra"), [
    (["dask", "distributed"], ["fleet", "monitor", "history", "--out", "results"], "fleet"),
    (["distributed"], ["fleet", "backtest", "history", "--kb", "k.yaml"], "fleet"),
    (["can", "cantools"], ["j1939", "decode", "engine.log", "--out", "s.csv"], "can"),
    (["can"], ["monitor", "--can", "socketcan:can0"], "can"),
], ids=["fleet-monitor", "fleet-backtest", "j1939-decode", "monitor-can"])
def test_a_command_without_its_extra_says_which_to_install(tmp_path, modules, argv, extra):
    p = _without(modules, *argv)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1, p.stderr
    assert lines[0].startswith("fdi-expert: error: ") and "Traceback" not in p.stderr
    assert f"pip install 'fdi-expert[{extra}]'" in lines[0], lines[0]


def test_the_core_commands_run_without_the_extras(tmp_path):
    """diagnose (and the import of the package) never touch Dask or the CAN stack."""
    p = _without(["dask", "distributed", "bokeh", "can", "cantools"], "diagnose",
                 str(ROOT / "examples" / "snapshot.json"), "--format", "json")
    assert p.returncode == 0, p.stderr
    assert '"status"' in p.stdout


def test_python_m_fdi_expert_is_the_command(tmp_path):
    """``python -m fdi_expert`` runs the ``fdi-expert`` command (a checkout on PYTHONPATH,
    without the console script), with its exit codes."""
    p = subprocess.run([sys.executable, "-m", "fdi_expert", "diagnose",
                        str(ROOT / "examples" / "snapshot.json")], capture_output=True, text=True,
                       cwd=tmp_path)
    assert p.returncode == 0 and "STATUS: NORMAL" in p.stdout, p.stderr
    p = subprocess.run([sys.executable, "-m", "fdi_expert", "diagnose", "nothing.json"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 2 and p.stderr.startswith("fdi-expert: error:"), p.stderr
