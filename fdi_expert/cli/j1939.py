"""``j1939 decode``: an SAE J1939 CAN log (candump -l, ASC, BLF) to a series (the ``can``
extra)."""

from __future__ import annotations

import sys
from typing import Any

from ..extras import require
from .common import PROG, SERIES_SUFFIXES, resolve, warn


def cmd_j1939(a: Any) -> int:
    """``fdi-expert j1939 decode``: a CAN log to a series; its warnings after the work."""
    require("can", what=f"{PROG} j1939 decode")
    import numpy as np

    from ..core.files import check_output
    from ..io.j1939 import ERROR_STATUS, decode_log
    from ..io.parquet import write_series

    log = resolve(a.log)
    assert log is not None
    check_output(a.out, option="--out", inputs=(log,), suffixes=SERIES_SUFFIXES)
    import warnings as _warnings
    with _warnings.catch_warnings(record=True) as caught:
        _warnings.simplefilter("always")
        cols = decode_log(log, period_s=a.period, source_address=a.source_address)
    write_series(a.out, cols)
    for w in dict.fromkeys(str(c.message) for c in caught):     # one line each, after the work
        warn(w if w.startswith(str(log)) else f"{log}: {w}")
    flagged = [f"{name} ({int(np.sum(v == ERROR_STATUS))} row(s))" for name, v in cols.items()
               if name.endswith("_status")]
    print(f"{PROG}: wrote {len(cols['time'])} rows to {a.out}"
          + (f"; the J1939 error indicator in {', '.join(flagged)}" if flagged else ""),
          file=sys.stderr)
    return 0
