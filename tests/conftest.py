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


@pytest.fixture()
def chunked():
    """``chunked(dx, t, data, sizes, check)``: the monitor run over ``data`` in chunks of
    ``sizes`` rows, its state saved to JSON and restored between every two (``check(state)``
    on each saved state); returns (the whole run, the chunks' rows concatenated)."""
    import json

    from fdi_expert.monitor import Monitor
    from fdi_expert.monitor.result import MonitorResult

    def _run(dx, t, data, sizes, check=None):
        whole = Monitor(dx).run(t, data)
        mon, parts, a = Monitor(dx), [], 0
        for size in sizes:
            b = min(a + size, t.size)
            parts.append(mon.update(t[a:b], {ch: v[a:b] for ch, v in data.items()}))
            a = b
            state = json.loads(json.dumps(mon.state_dict(), allow_nan=False))
            if check is not None:
                check(state)
            mon = Monitor.from_state(dx, state)
        return whole, MonitorResult.concat(parts)
    return _run
