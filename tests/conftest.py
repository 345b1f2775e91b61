from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from fdi_expert.model import load_default_model

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def model():
    return load_default_model()


@pytest.fixture()
def run_cli():
    """Run the installed console entry point in a subprocess: (returncode, stdout, stderr)."""
    def _run(*args, cwd=None, input=None):
        p = subprocess.run([sys.executable, "-m", "fdi_expert.cli", *map(str, args)],
                           capture_output=True, text=True, cwd=cwd, input=input, timeout=300)
        return p.returncode, p.stdout, p.stderr
    return _run
