"""``fleet monitor`` and ``fleet backtest``: many engines' history on a Dask cluster (the
``fleet`` extra)."""

from __future__ import annotations

import sys
from typing import Any

from ..extras import require
from .common import PROG, print_out, resolve


def _fleet_progress(p: dict[str, Any]) -> None:
    dash = f"; dashboard {p['dashboard']}" if p.get("dashboard") else ""
    print(f"{PROG}: fleet: {p['done']}/{p['engines']} engine(s) done ({p['engine_id']}), "
          f"{p['rows']:,} rows{dash}", file=sys.stderr, flush=True)


def cmd_fleet(a: Any) -> int:
    """``fdi-expert fleet monitor|backtest|prognose``; 2 when an engine failed."""
    require("fleet", what=f"{PROG} fleet {a.fleet_command}")
    from ..core.jsonout import dumps
    from ..fleet import fleet_backtest, fleet_monitor
    from ..fleet.report import format_backtest, format_fleet

    if a.fleet_command == "prognose":
        from ..fleet.prognosis import fleet_prognose, format_fleet_prognosis
        r = fleet_prognose(a.results, registry=resolve(a.registry), within_h=a.within,
                           level=a.level)
        print_out(dumps(r, indent=2) if a.format == "json" else format_fleet_prognosis(r))
        return 0
    if a.fleet_command == "monitor":
        r = fleet_monitor(a.history, out=a.out, registry=resolve(a.registry),
                          scheduler=a.scheduler, workers=a.workers, progress=_fleet_progress)
        print_out(dumps(r, indent=2) if a.format == "json" else format_fleet(r))
        return 2 if r["total"]["failed"] else 0
    r = fleet_backtest(a.history, kb=a.kb, against=a.against, registry=resolve(a.registry),
                       scheduler=a.scheduler, workers=a.workers, progress=_fleet_progress)
    print_out(dumps(r, indent=2) if a.format == "json" else format_backtest(r))
    return 2 if any("error" in e for e in r["engines"]) else 0
