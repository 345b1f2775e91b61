"""Values every layer shares: the series record the adapters produce and the monitor consumes,
the limits on time the monitor takes, and numeric columns checked one way wherever they come
from (a CSV or Parquet file, a pandas DataFrame, a mapping of lists, a supervision program's
arrays).

>>> import numpy as np
>>> numeric_column(np.array([1, 2]), source="frame", name="engine_speed").tolist()
[1.0, 2.0]
>>> numeric_column(["1.5", None, "fast"], source="frame", name="engine_speed")
Traceback (most recent call last):
...
fdi_expert.errors.InputError: frame: row 2: column engine_speed: 'fast' is not a number
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..channels import CHANNELS
from ..errors import InputError

MIN_STEP_S = 0.01           # the monitor's fastest sampling (100 Hz)
MAX_TIME_S = 1e11           # |time| the monitor takes, in seconds (Unix times are about 1.8e9)
MISSING = ("", "NaN", "nan", "NAN", "NA", "null")     # cells that mean "not measured"


STATUS_SUFFIX = "_status"    # column <channel>_status: the source's status of each value
TRUTH_COLUMN = "true_fault"  # what 'fdi-expert simulate --truth' adds: not read, not warned of
ERROR_STATUS = "error"       # ... "error": the source reported an error, not a value


def status_channel(column: str) -> str | None:
    """The channel a ``<channel>_status`` column speaks of, or None.

    >>> status_channel("rack_position_status"), status_channel("rack_position")
    ('rack_position', None)
    """
    ch = column.removesuffix(STATUS_SUFFIX)
    return ch if ch != column and ch in CHANNELS else None


@dataclass(frozen=True, slots=True)
class Series:
    """A time series: ``time`` (s, shape (n,)) and channel arrays (edge units, shape (n,)).

    ``time_text`` holds the times as written when the file gave ISO 8601 times (seconds are
    then counted from the first row); ``first_line`` is the file line of the first row;
    ``errors`` maps a channel to a bool array (n,), True where the source reported an error
    instead of a value (a ``<channel>_status`` column saying ``error``, as ``fdi-expert j1939
    decode`` writes; the value is then NaN).
    """

    time: np.ndarray
    channels: dict[str, np.ndarray]
    source: str
    warnings: tuple[str, ...]
    time_monotonic: bool
    time_text: np.ndarray | None = None
    first_line: int = 2
    errors: dict[str, np.ndarray] = field(default_factory=dict)
    time_zone: str | None = None        # timestamps with a zone (Parquet): that zone
    time_integer: bool = False          # the time column was whole numbers (int64)
    time_given: bool = True             # False: no time column, rows taken 1 s apart from 0

    def results_time(self, rows: np.ndarray | None = None) -> Any:
        """The time column of the results of these rows (all, or a mask), as the input gave
        it: ISO text as written, timestamps in their zone (or without one), whole seconds as
        int64; None for seconds as floats (the monitor's own times)."""
        sel = slice(None) if rows is None else rows
        if self.time_text is not None:
            if self.time_zone is None:
                return self.time_text[sel]
            import pandas as pd
            return pd.DatetimeIndex(self.time_text[sel]).tz_localize("UTC").tz_convert(
                self.time_zone)
        if self.time_integer:
            return self.time[sel].astype(np.int64)
        return None

    def __len__(self) -> int:
        return int(self.time.size)


def frame_columns(frame: Any, *, source: str = "frame") -> tuple[dict[str, np.ndarray], Any]:
    """The channel columns of a pandas DataFrame or a mapping of column -> sequence, checked:
    one length, no duplicated column, numbers only (a text cell is an error naming its row and
    column); returns ({channel: float array}, the row index)."""
    import pandas as pd

    if isinstance(frame, Mapping):
        cols = {str(k): v for k, v in frame.items()}
        for k, v in cols.items():
            if not hasattr(v, "__len__") or isinstance(v, (str, bytes)):
                raise InputError(f"{source}: column {k}: expected a sequence of values")
        lengths = {k: len(v) for k, v in cols.items()}
        if len(set(lengths.values())) > 1:
            raise InputError(f"{source}: columns of different lengths "
                             f"({', '.join(f'{k} {n}' for k, n in lengths.items())})")
        try:
            frame = pd.DataFrame(cols)
        except (ValueError, TypeError) as exc:
            raise InputError(f"{source}: cannot make a table of the columns: {exc}") from None
    if not isinstance(frame, pd.DataFrame):
        raise InputError(f"{source}: expected a pandas DataFrame or a mapping of channel "
                         f"columns, got {type(frame).__name__}")
    names = [str(c) for c in frame.columns]
    dup = sorted({c for c in names if names.count(c) > 1})
    if dup:
        raise InputError(f"{source}: duplicated column(s) {', '.join(dup)}")
    data: dict[str, np.ndarray] = {}
    for j, name in enumerate(names):
        if name in CHANNELS:
            data[name] = numeric_column(frame.iloc[:, j], source=source, name=name)
    return data, frame.index


INFINITE = ("is not a measurement (an infinite value: inf, or a number beyond 1.8e308); "
            "expected a finite number, or NaN or an empty cell for not measured")
"""The one rule for infinity, wherever a value enters (CSV, Parquet, JSON, a DataFrame, a
program's arrays): never a measurement, an error naming the place."""


def finite_or_nan(arr: np.ndarray, where: Any) -> np.ndarray:
    """``arr`` (float) when it holds no infinity; else the error of :data:`INFINITE` for its
    first one, ``where(i)`` naming row ``i`` (``"file:line: column x"``)."""
    inf = np.isinf(arr)
    if inf.any():
        i = int(np.argmax(inf))
        raise InputError(f"{where(i)}: {arr[i]:g} {INFINITE}")
    return arr


def numeric_column(col: Any, *, source: str, name: str) -> np.ndarray:
    """A column as float64 (NaN and None: not measured); a value that is not a number, or is
    infinite, is an error naming its row."""
    if isinstance(col, np.ndarray) and col.dtype.kind in "fiu":     # the fast path
        arr = col.astype(float, copy=True).reshape(-1) if col.ndim <= 1 else col.astype(float)
        if arr.ndim != 1:
            raise InputError(f"{source}: column {name}: expected one value per row")
        return finite_or_nan(arr, lambda i: f"{source}: row {i}: column {name}")
    import pandas as pd

    s = col if isinstance(col, pd.Series) else pd.Series(np.asarray(col, dtype=object)
                                                         if not isinstance(col, np.ndarray)
                                                         else col)
    if s.dtype.kind in "fiu":
        arr = s.to_numpy(dtype=float, copy=True)
    elif s.dtype.kind == "b":
        raise InputError(f"{source}: column {name}: true/false values; expected numbers")
    else:
        is_bool = s.map(lambda v: isinstance(v, (bool, np.bool_)))
        if is_bool.any():
            i = int(np.argmax(is_bool.to_numpy()))
            raise InputError(f"{source}: row {s.index[i]!r}: column {name}: {s.iloc[i]!r} is "
                             "not a number")
        num = pd.to_numeric(s, errors="coerce")
        text = s.map(lambda v: str(v).strip() if v is not None else "")
        bad = num.isna() & s.notna() & ~text.isin(MISSING)
        if bad.any():
            i = int(np.argmax(bad.to_numpy()))
            raise InputError(f"{source}: row {s.index[i]!r}: column {name}: {s.iloc[i]!r} is not "
                             "a number")
        arr = num.to_numpy(dtype=float, copy=True)
    if arr.ndim != 1:
        raise InputError(f"{source}: column {name}: expected one value per row")
    return finite_or_nan(arr, lambda i: f"{source}: row {s.index[i]!r}: column {name}")


def error_mask(errors: Mapping[str, Any], n: int) -> dict[str, np.ndarray]:
    """A source's error mask checked (channel -> bool, or one bool per row): channel -> bool
    array (n,), True where the source reported an error instead of a value."""
    if not isinstance(errors, Mapping):
        raise InputError(f"errors: expected a mapping of channel -> bools, got "
                         f"{type(errors).__name__}")
    out: dict[str, np.ndarray] = {}
    for ch, v in errors.items():
        if ch not in CHANNELS:
            raise InputError(f"errors[{ch!r}]: unknown channel; expected a channel id of the "
                             "channel table")
        a = np.broadcast_to(np.asarray(v), (n,)) if np.ndim(v) == 0 else np.asarray(v)
        if a.dtype.kind != "b" or a.shape != (n,):
            raise InputError(f"errors[{ch!r}]: expected one true/false per time ({n}), got "
                             f"{a.dtype} of shape {a.shape}")
        out[str(ch)] = a
    return out
