"""``report``: a self-contained HTML report of a monitor's results."""

from __future__ import annotations

import sys
from typing import Any

from .common import PROG, resolve, warn


def cmd_report(a: Any) -> int:
    """``fdi-expert report``: the HTML report of a monitor's results."""
    from ..core.files import check_output
    from ..diagnosis import load_diagnoser
    from ..report.html import decided_elsewhere, read_results, write_html

    src = resolve(a.results)
    assert src is not None
    check_output(a.html, option="--html", inputs=(src,), suffixes=(".html", ".htm"))
    results = read_results(src, evidence=False)      # bounded memory: envelopes, rows again
    dx = load_diagnoser(model=resolve(a.model), kb=resolve(a.kb))
    other = decided_elsewhere(results, dx)
    if other:
        warn(other)
    write_html(results, a.html, dx=dx, threshold_z=dx.kb.membership["threshold_z"],
               title=a.title or "", warnings=(other,) if other else ())
    r = results.result
    print(f"{PROG}: wrote {a.html} ({len(r):,} rows, {len(r.episodes)} episode(s))",
          file=sys.stderr)
    return 0
