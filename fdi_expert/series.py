"""Reading and writing time series (CSV): the edge where text becomes arrays.

interfaces.md §2: a header row; a ``time`` column in seconds (or ISO 8601 UTC) plus any of the
channel columns; extra columns are ignored and reported; empty cells and NaN mean "not
measured". Degraded results, documented:

* no ``time`` column: rows are taken 1 s apart from 0, with a warning;
* unknown columns: ignored, with a warning naming them;
* a cell that is not a number: an error naming the row and the column;
* a ``;`` separator: an error saying so (the files here are comma-separated).
"""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .channels import CHANNELS, MEASURED, describe_known
from .errors import InputError
from .yamlio import atomic_path

MAX_CSV_BYTES = 2_000_000_000
MAX_HEADER_CHARS = 65_536


@dataclass(frozen=True, slots=True)
class Series:
    """A time series: ``time`` (s, shape (n,)) and channel arrays (edge units, shape (n,))."""

    time: np.ndarray
    channels: dict[str, np.ndarray]
    source: str
    warnings: tuple[str, ...]
    time_monotonic: bool
    time_text: np.ndarray | None = None   # the ISO 8601 times as given, when the file had them

    def __len__(self) -> int:
        return int(self.time.size)


def read_series(path: str | os.PathLike, *, require_monotonic: bool = False) -> Series:
    """Read a CSV series; :class:`InputError` with ``file:where: what`` on bad input."""
    import pandas as pd

    p = Path(path)
    src = str(p)
    try:
        size = p.stat().st_size
    except FileNotFoundError as exc:
        raise InputError(f"{src}: no such file") from exc
    except OSError as exc:
        raise InputError(f"{src}: cannot read: {exc.strerror}") from exc
    if p.is_dir():
        raise InputError(f"{src}: is a directory, expected a CSV file")
    if size == 0:
        raise InputError(f"{src}: empty file, expected a CSV header row and data rows")
    if size > MAX_CSV_BYTES:
        raise InputError(f"{src}: file is {size} bytes; at most {MAX_CSV_BYTES} are read")
    try:
        with open(p, encoding="utf-8", newline="") as fh:
            header = fh.readline(MAX_HEADER_CHARS + 1)
    except UnicodeDecodeError as exc:
        raise InputError(f"{src}:1: not UTF-8 text") from exc
    if len(header) > MAX_HEADER_CHARS or "\x00" in header:
        raise InputError(f"{src}:1: the header row is not a line of column names (longer than "
                         f"{MAX_HEADER_CHARS} characters or binary); expected time,engine_speed,...")
    if not header.strip():
        raise InputError(f"{src}:1: empty header row, expected column names")
    cols = next(csv.reader(io.StringIO(header)))
    if len(cols) == 1 and ";" in header:
        raise InputError(f"{src}:1: the header uses ';' as separator; expected a comma-separated "
                         "file (time,engine_speed,...)")
    cols = [c.strip() for c in cols]
    dup = {c for c in cols if cols.count(c) > 1}
    if dup:
        raise InputError(f"{src}:1: duplicate column(s) {', '.join(sorted(dup))}")
    try:
        # fast path: numbers parsed by pandas' C reader; a column it cannot parse as numbers
        # stays text and goes through _numeric, which names the bad row
        df = pd.read_csv(p, skipinitialspace=True, engine="c", keep_default_na=False,
                         na_values=list(_MISSING), low_memory=False)
    except (pd.errors.ParserError, UnicodeDecodeError, ValueError) as exc:
        raise InputError(f"{src}: malformed CSV: {str(exc).splitlines()[0]}") from exc
    df.columns = [c.strip() for c in df.columns]
    warnings: list[str] = []
    unknown = [c for c in df.columns if c != "time" and c not in CHANNELS]
    if unknown:
        warnings.append(f"{src}: ignored column(s) not in the channel table: "
                        f"{', '.join(unknown)} (known: {describe_known()})")
    channels: dict[str, np.ndarray] = {}
    for ch in [c for c in df.columns if c in MEASURED]:
        channels[ch] = _numeric(df[ch], src, ch)
    n = len(df)
    if n == 0:
        raise InputError(f"{src}: no data rows after the header")
    if "time" in df.columns:
        time = _time_column(df["time"], src)
        time_text = None if df["time"].dtype.kind in "fiu" else \
            df["time"].astype(str).str.strip().to_numpy(dtype=object)
    else:
        warnings.append(f"{src}: no 'time' column; rows taken 1 s apart from 0")
        time = np.arange(n, dtype=float)
        time_text = None
    diffs = np.diff(time)
    monotonic = bool(np.all(diffs > 0)) if n > 1 else True
    if not monotonic:
        k = int(np.argmax(~(diffs > 0))) + 1
        msg = (f"{src}:row {k + 1}: time {time[k]:g} does not increase (previous {time[k - 1]:g}); "
               "expected strictly increasing time")
        if require_monotonic:
            raise InputError(msg)
        warnings.append(msg)
    return Series(time=time, channels=channels, source=src, warnings=tuple(warnings),
                  time_monotonic=monotonic, time_text=time_text)


_MISSING = ("", "NaN", "nan", "NAN", "NA", "null")


def _numeric(col, src: str, name: str) -> np.ndarray:
    import pandas as pd

    if col.dtype.kind in "fiu":                         # parsed by the C reader already
        arr = col.to_numpy(dtype=float, copy=True)
        arr[~np.isfinite(arr)] = np.nan   # inf is not a measurement
        return arr
    s = col.astype(str).str.strip()
    s = s.mask(s.isin(_MISSING))
    out = pd.to_numeric(s, errors="coerce")
    bad = out.isna() & s.notna()
    if bad.any():
        i = int(np.argmax(bad.to_numpy()))
        raise InputError(f"{src}:row {i + 1}: column {name}: {s.iloc[i]!r} is not a number; "
                         "expected a number or an empty cell")
    arr = np.array(out.to_numpy(dtype=float), dtype=float, copy=True)
    arr[~np.isfinite(arr)] = np.nan   # inf is not a measurement
    return arr


def _time_column(col, src: str) -> np.ndarray:
    import pandas as pd

    if col.dtype.kind in "fiu":
        t = col.to_numpy(dtype=float)
        if not np.isfinite(t).all():
            i = int(np.argmax(~np.isfinite(t)))
            raise InputError(f"{src}:row {i + 1}: column time: empty; every row needs a time")
        return t
    s = col.astype(str).str.strip()
    num = pd.to_numeric(s, errors="coerce")
    if num.notna().all():
        return num.to_numpy(dtype=float)
    try:
        t = pd.to_datetime(s, utc=True, format="ISO8601")
    except (ValueError, TypeError):
        i = int(np.argmax(num.isna().to_numpy()))
        raise InputError(f"{src}:row {i + 1}: column time: {s.iloc[i]!r} is neither seconds nor "
                         "an ISO 8601 time") from None
    if t.isna().any():
        i = int(np.argmax(t.isna().to_numpy()))
        raise InputError(f"{src}:row {i + 1}: column time: empty; every row needs a time")
    return (t - t.iloc[0]).dt.total_seconds().to_numpy(dtype=float)


def write_csv(path: str | os.PathLike, columns: dict[str, np.ndarray]) -> None:
    """Write columns to CSV atomically (temporary file, then rename), with pyarrow's writer.

    ``time`` keeps double precision; other float columns are written as float32 (about seven
    significant digits, more than any sensor here resolves), NaN as an empty cell.
    """
    import pyarrow as pa
    import pyarrow.csv as pacsv

    arrays = []
    for name, col in columns.items():
        a = np.asarray(col)
        if a.dtype.kind == "f":
            a = a if name == "time" else a.astype(np.float32)
            arrays.append(pa.array(a, from_pandas=True))
        elif a.dtype.kind in "biu":
            arrays.append(pa.array(a))
        else:
            arrays.append(pa.array([("" if v is None else str(v)) for v in a.tolist()],
                                   type=pa.string()))
    table = pa.Table.from_arrays(arrays, names=list(columns))
    safe = all(not any(c in v for c in ',"\n\r') for a in arrays if a.type == pa.string()
               for v in set(a.to_pylist()))
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        head = io.StringIO()
        csv.writer(head, lineterminator="\n").writerow(list(columns))
        fh.write(head.getvalue().encode("utf-8"))
        pacsv.write_csv(table, fh, write_options=pacsv.WriteOptions(
            include_header=False, quoting_style="none" if safe else "needed"))
