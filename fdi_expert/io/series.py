"""Reading and writing time series (CSV, and Parquet for fleets): the edge where text becomes
arrays.

A series has a header row; a ``time`` column in seconds (or ISO 8601 UTC) plus any of the
channel columns; extra columns are ignored and reported; empty cells and NaN mean "not
measured". Degraded results, documented:

* no ``time`` column: rows are taken 1 s apart from 0, with a warning;
* unknown columns: ignored, with a warning naming them;
* a cell that is not a number: an error naming the file line and the column;
* a ``;`` separator: an error saying so (the files here are comma-separated).

Files of any size are read in chunks (:class:`CsvReader`), rows arriving on a pipe line by
line (:class:`LineParser`); results are written whole through a temporary file and a rename
(:func:`write_csv`), or appended row by row with a flush (:class:`CsvAppender`) when they
follow a live source.
"""

from __future__ import annotations

import csv
import io
import itertools
import os
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from ..channels import CHANNELS, MEASURED, describe_known, looks_like
from ..core.files import atomic_path
from ..core.values import (
    ERROR_STATUS,
    MAX_TIME_S,
    MIN_STEP_S,
    MISSING,
    TRUTH_COLUMN,
    Series,
    finite_or_nan,
    status_channel,
)
from ..errors import InputError

if TYPE_CHECKING:
    import pandas as pd

MAX_CSV_BYTES = 20_000_000_000
MAX_HEADER_CHARS = 65_536
REPEAT_ROWS = 65536        # how far back a repeated row is looked for (an overlap's length)
CHUNK_ROWS = 8192          # rows per chunk: bounded memory (about 200 MB for a file of any size)


@dataclass(slots=True)
class SeriesHeader:
    """The checked header of a series: its source, its columns, whether one is ``time``, and
    the warnings the first chunk carries (ignored columns, no time)."""

    source: str
    columns: list[str]
    has_time: bool
    warnings: list[str] = field(default_factory=list)


def no_time_warning(src: str) -> str:
    """What a reader says of a series without a time column."""
    return f"{src}: no 'time' column; rows taken 1 s apart from 0"


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def column_name(name: str, j: int) -> str:
    """A column as a message names it: a blank header is 'column 1 (no name: a pandas index?)'.

    >>> column_name("", 0), column_name("oil", 3)
    ('column 1 (no name: a pandas index?)', 'oil')
    """
    return name if name.strip() else f"column {j + 1} (no name: a pandas index?)"


def _check_header(header: str, src: str) -> SeriesHeader:
    header = header.removeprefix("\ufeff")     # a byte order mark (spreadsheets write one)
    if len(header) > MAX_HEADER_CHARS or "\x00" in header:
        raise InputError(f"{src}:1: the header row is not a line of column names (longer than "
                         f"{MAX_HEADER_CHARS} characters or binary); expected time,engine_speed,...")
    if not header.strip():
        raise InputError(f"{src}:1: empty header row, expected column names")
    cols = next(csv.reader(io.StringIO(header)))
    for sep, name in ((";", "';'"), ("\t", "a tab")):
        if len(cols) == 1 and sep in header:
            raise InputError(f"{src}:1: the header uses {name} as separator; expected a "
                             "comma-separated file (time,engine_speed,...)")
    cols = [c.strip() for c in cols]
    named = [c for c in cols if c]
    if named and all(_is_number(c) for c in named):
        raise InputError(f"{src}:1: the first row is numbers, not a header; expected a header row "
                         "naming the columns (time,engine_speed,...), for example the first line "
                         "of the file being followed")
    dup = sorted({c for c in cols if cols.count(c) > 1})
    if dup:
        raise InputError(f"{src}:1: duplicate column(s) "
                         f"{', '.join(c or 'without a name' for c in dup)}")
    h = SeriesHeader(src, cols, "time" in cols)
    unknown = [column_name(c, j) for j, c in enumerate(cols)
               if c not in ("time", TRUTH_COLUMN) and c not in CHANNELS and not status_channel(c)]
    like = [(c, m) for c in cols if c not in CHANNELS and (m := looks_like(c))]
    hint = ("; " + ", ".join(f"{c!r} looks like {m}" for c, m in like[:3])
            + (f" and {len(like) - 3} more" if len(like) > 3 else "")
            + " (name the columns as the channel table does: its units apply)") if like else ""
    if not any(c in CHANNELS for c in cols):
        raise InputError(f"{src}:1: no column of the channel table{hint or ''}; expected "
                         f"time,engine_speed,... (known: {describe_known()})")
    if unknown:
        h.warnings.append(f"{src}: ignored column(s) not in the channel table: "
                          f"{', '.join(unknown)}{hint} (known: {describe_known()})")
    if not h.has_time:
        h.warnings.append(no_time_warning(src))
    return h


class ChunkConverter:
    """Turns chunks of text columns into Series, carrying what spans chunks: the number of rows
    before (for line numbers), the first ISO time, the last time (monotonic check)."""

    def __init__(self, header: SeriesHeader, *, require_monotonic: bool,
                 time_origin: str | None = None, drop_repeats: bool = False):

        self.h = header
        self.require_monotonic = require_monotonic
        # a row that repeats an earlier one, time and readings (an export's overlap), is
        # dropped with a warning instead of refused
        self.drop_repeats = drop_repeats
        # the rows kept (times, readings) a repeat is looked for among, and without a time
        # column the hashes of every row's readings
        self.kept: list[tuple[np.ndarray, np.ndarray]] = []
        self.seen = np.empty(0, dtype=np.uint64)
        self.repeats = 0                          # rows dropped so, and the first one's line
        self.first_repeat = 0
        self.rows_before = 0
        # the first ISO time (seconds count from it); a resumed run gives the original one
        self.t0: Any = _origin(time_origin, header.source) if time_origin else None
        self.last_time: float | None = None
        self.monotonic = True
        self.warned: list[str] = []
        self.zone: str | None = None              # the zone of timestamps that had one
        self.integer = False                      # whole seconds (int64)
        # what the time column holds ("seconds" or "iso"), fixed by the first chunk: a later
        # chunk in the other format is refused as mixed formats, not read from a new origin
        self.kind: str | None = "iso" if self.t0 is not None else None
        self.kind_line = 0                        # the first cell read in that format
        self.kind_text = str(time_origin or "")

    def convert(self, df: pd.DataFrame, lines: np.ndarray | None = None) -> Series:
        """Check and convert rows; ``lines`` holds the file line of each (by default the rows
        follow the header without blank lines)."""
        src = self.h.source
        first = self.rows_before == 0
        if lines is None:
            lines = 2 + self.rows_before + np.arange(len(df))
        df.columns = [str(c).strip() for c in df.columns]
        # every column is checked before one is refused: the error is the first bad cell in
        # file order (the lowest line, then the leftmost column), as a pipe read in small
        # chunks finds it, not the first bad cell of the first column that has one
        channels: dict[str, np.ndarray] = {}
        errors = {}
        failed: list[tuple[int, int, InputError]] = []
        for j, col in enumerate(df.columns):
            ch = status_channel(col)
            try:
                if col in MEASURED:
                    channels[col] = column_numbers(df[col], src, col, lines)
                elif ch is not None:
                    errors[ch] = status_mask(df[col], src, col, lines)
            except InputError as e:
                failed.append((first_bad_cell(df[col], status=col not in MEASURED), j, e))
        if failed:
            k, j, err = min(failed, key=lambda f: (f[0], f[1]))
            if k > 0:     # the rows before it, their times too, may hold an earlier error
                self.convert(df.iloc[:k].copy(), lines[:k])
            # the error of that cell itself (a column's own error names its first text cell
            # before an infinite one, which may lie below the cell found first)
            col = df.columns[j]
            one = df[col].iloc[k:k + 1]
            try:
                if col in MEASURED:
                    column_numbers(one, src, col, lines[k:k + 1])
                else:
                    status_mask(one, src, col, lines[k:k + 1])
            except InputError as cell:
                raise cell from None
            raise err
        for ch, mask in errors.items():
            if ch in channels:
                channels[ch][mask] = np.nan                # an error is not a value
        n = len(df)
        time_text = None
        if self.h.has_time:
            time, time_text = self._time(df["time"], lines)
        else:
            time = np.arange(self.rows_before, self.rows_before + n, dtype=float)
        if self.drop_repeats and n:
            time, channels, errors, time_text, lines = self._drop_repeats(
                time, channels, errors, time_text, lines)
            n = time.size
        prev = np.r_[self.last_time if self.last_time is not None else -np.inf, time[:-1]]
        bad = ~(time > prev)
        if bad.any():
            k = int(np.argmax(bad))
            before = prev[k]
            # the times as the file wrote them, when it wrote ISO times (a clock set back at
            # the end of summer time reads 02:00 twice, not -3000 s)
            shown = str(time_text[k]) if time_text is not None else f"{time[k]:g}"
            was = (str(time_text[k - 1]) if time_text is not None and k > 0
                   else f"{before:g}")
            msg = (f"{src}:{lines[k]}: time {shown} does not increase"
                   + (f" (previous {was})" if np.isfinite(before) else "")
                   + "; expected strictly increasing time")
            if self.require_monotonic:
                raise InputError(msg)
            if self.monotonic:
                self.warned.append(msg)
            self.monotonic = False
        elif self.require_monotonic:
            # what the monitor takes (its memories count samples): at most 100 per second, and
            # times it can add periods to
            short = (time - prev) < MIN_STEP_S
            huge = np.abs(time) > MAX_TIME_S
            if short.any() or huge.any():
                k = int(np.argmax(short | huge))
                raise InputError(
                    f"{src}:{lines[k]}: time {time[k]:g}: " + (
                        f"a step of {time[k] - prev[k]:g} s; fdi-expert takes at most "
                        f"{1 / MIN_STEP_S:g} samples per second (resample faster data first)"
                        if short[k] else f"beyond +-{MAX_TIME_S:g} s; expected seconds"
                        + (" (milliseconds since 1970? divide by 1000)"
                           if 1e11 < abs(time[k]) < 1e14 else "")))
        self.rows_before += len(df)
        if n:
            self.last_time = float(time[-1])
        warnings = tuple(self.h.warnings + self.warned) if first else tuple(self.warned)
        self.warned = []
        return Series(time=time, channels=channels, source=src, warnings=warnings,
                      time_monotonic=self.monotonic, time_text=time_text,
                      first_line=int(lines[0]) if n else 2, errors=errors,
                      time_zone=self.zone, time_integer=self.integer,
                      time_given=self.h.has_time)

    def _drop_repeats(self, time: np.ndarray, channels: dict[str, np.ndarray],
                      errors: dict[str, np.ndarray], time_text: np.ndarray | None,
                      lines: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray],
                                                  dict[str, np.ndarray], np.ndarray | None,
                                                  np.ndarray]:
        """The rows without those that repeat an earlier row, counted for
        :func:`repeats_warning`.

        With a time column, a repeat is a row whose time does not increase and that equals the
        row read before at that time: the same readings (empty cells alike) and error flags.
        That is one row written twice, or a block (an export's overlap, two exports pasted with
        rows in common), within a chunk or across chunks, as far back as the last
        ``REPEAT_ROWS`` rows kept. A row at an earlier time with other readings stays, and is
        then a time that does not increase. Without a time column (independent samples, a
        logbook), a repeat is a row whose readings and flags all equal an earlier row's (a
        logbook pasted twice): fourteen readings agreeing to the last digit are one sample
        written twice, not two samples."""
        names = sorted(channels)
        vals = np.column_stack([channels[c] for c in names]
                               + [errors[c].astype(float) for c in sorted(errors)]
                               + [np.zeros(time.size)]) + 0.0     # -0.0 reads as 0.0
        vals = np.where(np.isnan(vals), np.nan, vals)             # one NaN for every NaN
        if self.h.has_time:
            same = self._timed_repeats(time, vals)
        else:
            same = self._untimed_repeats(vals)
        if not same.any():
            return time, channels, errors, time_text, lines
        keep = ~same
        if not self.repeats:
            self.first_repeat = int(lines[same][0])
        self.repeats += int(same.sum())
        return (time[keep], {c: v[keep] for c, v in channels.items()},
                {c: v[keep] for c, v in errors.items()},
                time_text[keep] if time_text is not None else None, lines[keep])

    def _timed_repeats(self, time: np.ndarray, vals: np.ndarray) -> np.ndarray:
        """Rows whose time does not pass every time before it and that equal the row kept at
        that time (``self.kept``: the chunks of the last ``REPEAT_ROWS`` rows kept, times
        increasing)."""
        last = self.last_time if self.last_time is not None else -np.inf
        before = np.maximum.accumulate(np.r_[last, time[:-1]])
        back = ~(time > before) & np.isfinite(time)
        same = np.zeros(time.size, dtype=bool)
        kept = [(t, v) for t, v in self.kept if v.shape[1] == vals.shape[1]]
        if back.any():
            ahead = ~back
            ref_t = np.concatenate([t for t, _ in kept] + [time[ahead]])
            ref_v = np.vstack([v for _, v in kept] + [vals[ahead]])
            if ref_t.size:
                i = np.flatnonzero(back)
                j = np.minimum(np.searchsorted(ref_t, time[i]), ref_t.size - 1)
                eq = (ref_v[j] == vals[i]) | (np.isnan(ref_v[j]) & np.isnan(vals[i]))
                same[i] = (ref_t[j] == time[i]) & eq.all(axis=1)
        kept.append((time[~same], vals[~same]))
        while sum(t.size for t, _ in kept[1:]) >= REPEAT_ROWS:
            kept.pop(0)
        self.kept = kept
        return same

    def _untimed_repeats(self, vals: np.ndarray) -> np.ndarray:
        """Rows whose readings and flags equal an earlier row's, by a 64-bit hash of each row
        (kept for every row read: 8 bytes a row)."""
        import pandas as pd

        h = pd.util.hash_pandas_object(pd.DataFrame(vals), index=False).to_numpy()
        same = np.array(pd.Series(h).duplicated(), dtype=bool)    # writable (pandas 3: not)
        if self.seen.size:
            same |= np.isin(h, self.seen)
        self.seen = np.union1d(self.seen, h[~same])
        return same

    def _time(self, col: pd.Series, lines: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        import pandas as pd

        src = self.h.source
        if col.dtype.kind == "M" or isinstance(col.dtype, pd.DatetimeTZDtype):
            if isinstance(col.dtype, pd.DatetimeTZDtype):  # the results keep the zone
                self.zone = str(col.dtype.tz)
            ts_col = pd.to_datetime(col, utc=True)         # timestamps (Parquet): as ISO times
            if ts_col.isna().any():
                i = int(np.argmax(ts_col.isna().to_numpy()))
                raise InputError(f"{src}:{lines[i]}: column time: empty; every row needs a "
                                 "time")
            self._kind("iso", lines[0], str(ts_col.iloc[0]))
            if self.t0 is None:
                self.t0 = ts_col.iloc[0]
            return ((ts_col - self.t0).dt.total_seconds().to_numpy(dtype=float),
                    ts_col.dt.tz_convert(None).to_numpy())
        if col.dtype.kind in "fiu":
            self.integer = col.dtype.kind in "iu"
            t = col.to_numpy(dtype=float)
            if not np.isfinite(t).all():
                i = int(np.argmax(~np.isfinite(t)))
                raise InputError(f"{src}:{lines[i]}: column time: empty; every row needs "
                                 "a time")
            if len(t):
                self._kind("seconds", lines[0], f"{t[0]:g}")
            return t, None
        s = col.astype(str).str.strip()
        num = pd.to_numeric(s, errors="coerce")
        if num.notna().all() and self.kind != "iso":
            if len(s):
                self._kind("seconds", lines[0], s.iloc[0])
            return num.to_numpy(dtype=float), None
        # a cell that is a plain number is seconds, never an ISO time (pandas reads a
        # four-digit number as a year: 8192 s would be the year 8192)
        numeric = num.notna()
        try:
            ts = pd.to_datetime(s, utc=True, format="ISO8601")
        except (ValueError, TypeError):
            iso = pd.to_datetime(s, utc=True, format="ISO8601", errors="coerce").notna()
            self._mixed(s, numeric, iso & ~numeric, lines)
            bad = (~iso & ~numeric).to_numpy()
            i = int(np.argmax(bad)) if bad.any() else 0
            raise InputError(f"{src}:{lines[i]}: column time: {s.iloc[i]!r} is neither "
                             "seconds nor an ISO 8601 time") from None
        self._mixed(s, numeric, ts.notna() & ~numeric, lines)
        if ts.isna().any():
            i = int(np.argmax(ts.isna().to_numpy()))
            raise InputError(f"{src}:{lines[i]}: column time: empty; every row needs a "
                             "time")
        if len(s):
            self._kind("iso", lines[0], s.iloc[0])
        if self.t0 is None:
            self.t0 = ts.iloc[0]
        return ((ts - self.t0).dt.total_seconds().to_numpy(dtype=float),
                s.to_numpy(dtype=object))

    def _mixed(self, s: pd.Series, numeric: pd.Series, iso: pd.Series,
               lines: np.ndarray) -> None:
        """Refuse a chunk that holds seconds and ISO 8601 times (``numeric`` and ``iso``,
        masks of its cells), or the other format than the chunks before: the first cell in
        the other format is named, with the first format's line."""
        j = int(np.argmax(numeric.to_numpy())) if numeric.any() else None
        k = int(np.argmax(iso.to_numpy())) if iso.any() else None
        if self.kind is None and j is not None and k is not None:
            # the first format met is what the column holds
            self._kind(*(("seconds", lines[j], s.iloc[j]) if j < k
                         else ("iso", lines[k], s.iloc[k])))
        if self.kind == "seconds" and k is not None:
            self._kind("iso", lines[k], s.iloc[k])
        if self.kind == "iso" and j is not None:
            self._kind("seconds", lines[j], s.iloc[j])

    def _kind(self, kind: str, line: Any, text: str) -> None:
        """Fix the column's format at its first cell; a cell in the other one is refused as
        mixed formats, not read from a new origin."""
        if self.kind is None:
            self.kind, self.kind_line, self.kind_text = kind, int(line), str(text)
            return
        if self.kind == kind:
            return
        name = {"seconds": "seconds", "iso": "an ISO 8601 time"}
        where = (f"line {self.kind_line} has {name[self.kind]} ({self.kind_text!r})"
                 if self.kind_line else
                 f"the resumed run's times are ISO 8601 (from {self.kind_text!r})")
        raise InputError(f"{self.h.source}:{int(line)}: column time: mixed formats: "
                         f"{str(text)!r} is {name[kind]}, {where}; expected one format in "
                         "the whole column")


def _origin(time_origin: Any, src: str) -> Any:
    """The ISO 8601 time seconds are counted from (given by a resumed run's state)."""
    import pandas as pd

    try:
        if not isinstance(time_origin, str):
            raise TypeError
        t0 = pd.Timestamp(time_origin)
        if pd.isna(t0):
            raise ValueError
    except (ValueError, TypeError, OverflowError, ArithmeticError):
        raise InputError(f"{src}: time origin {time_origin!r} is not an ISO 8601 time "
                         "(a damaged monitor state?)") from None
    return t0


def _open_checked(path: str | os.PathLike[str]) -> tuple[Path, str]:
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
    except OSError as exc:
        raise InputError(f"{src}: cannot read: {exc.strerror}") from exc
    return p, header


class CheckedReader:
    """What a reader of checked CSV rows tells: its source and its time origin."""

    header: Any
    converter: Any

    @property
    def source(self) -> str:
        return str(self.header.source)

    @property
    def time_origin(self) -> str | None:
        """The ISO time seconds are counted from (None for a file in seconds)."""
        return None if self.converter.t0 is None else str(self.converter.t0.isoformat())


class CsvReader(CheckedReader):
    """A CSV series read in chunks of ``chunk_rows`` rows: any size in bounded memory.

    The header is checked when the reader is made; iterating yields :class:`Series` chunks
    (the first carries the header's warnings).
    """

    def __init__(self, path: str | os.PathLike[str], *, chunk_rows: int = CHUNK_ROWS,
                 require_monotonic: bool = False, time_origin: str | None = None):
        self.path, header = _open_checked(path)
        self.header = _check_header(header, str(self.path))
        self.chunk_rows = chunk_rows
        self.converter = ChunkConverter(self.header, require_monotonic=require_monotonic,
                                time_origin=time_origin)

    def __iter__(self) -> Iterator[Series]:
        import pandas as pd

        src = self.header.source
        try:
            # numbers parsed by pandas' C reader; a column it cannot parse as numbers stays text
            # and goes through column_numbers, which names the bad line
            # blank lines are kept (as empty rows, then dropped) so that every message names
            # the line of the file
            with pd.read_csv(self.path, skipinitialspace=True, engine="c",
                             keep_default_na=False, na_values=list(MISSING),
                             skip_blank_lines=False, low_memory=False,
                             chunksize=self.chunk_rows) as reader, \
                    _FieldCounts(self.path, self.header) as counts:
                rows = 0
                line = 2                                   # the file line of the next row
                for df in reader:
                    lines = line + np.arange(len(df))
                    counts.check(len(df))                  # a short row: pandas fills it
                    line += len(df)
                    blank = df.isna().all(axis=1).to_numpy()
                    if blank.any():
                        df, lines = df[~blank], lines[~blank]
                    if len(df) == 0:
                        continue
                    rows += len(df)
                    yield self.converter.convert(df.reset_index(drop=True), lines)
            if rows == 0:
                raise InputError(f"{src}: no data rows after the header")
        except (pd.errors.ParserError, UnicodeDecodeError) as exc:
            first = str(exc).splitlines()[0]
            m = re.search(r"Expected (\d+) fields in line (\d+), saw (\d+)", first)
            if m:                                    # the same words as a live source's
                n, at, saw = m.groups()
                raise InputError(f"{src}:{at}: {saw} field(s); expected {n} "
                                 f"({','.join(self.header.columns)})") from None
            raise InputError(f"{src}: malformed CSV: {first}") from exc
        except pd.errors.EmptyDataError as exc:
            raise InputError(f"{src}: no data rows after the header") from exc
        except ValueError as exc:
            if isinstance(exc, InputError):
                raise
            raise InputError(f"{src}: malformed CSV: {str(exc).splitlines()[0]}") from exc


class _FieldCounts:
    """The rows of a CSV file read beside pandas' reader, to refuse a row with too few fields
    (pandas fills the missing cells as not measured; a pipe's rows are refused, and so are a
    file's, with the same words). A line with a quote is split as CSV, the others by commas."""

    def __init__(self, path: Path, header: SeriesHeader):
        self.fh = open(path, "rb")  # noqa: SIM115 - closed by __exit__
        self.fh.readline()                                 # the header
        self.header = header
        self.line = 1

    def __enter__(self) -> _FieldCounts:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.fh.close()

    def check(self, n: int) -> None:
        """The next ``n`` lines: an error at the first with fewer fields than the header (the
        commas of the lines without a quote counted at once, over the chunk's bytes)."""
        want = len(self.header.columns)
        first = self.line + 1                              # the file line of lines[0]
        self.line += n
        lines = list(itertools.islice(self.fh, n))         # fewer at the end of the file
        if not lines:
            return
        a = np.frombuffer(b"".join(lines), dtype=np.uint8)
        lens = np.fromiter(map(len, lines), dtype=np.int64, count=len(lines))
        starts = np.zeros(len(lines), dtype=np.int64)
        np.cumsum(lens[:-1], out=starts[1:])
        got = np.add.reduceat(a == 44, starts, dtype=np.int64) + 1
        for j in np.flatnonzero(np.add.reduceat(a == 34, starts, dtype=np.int64) > 0):  # as CSV
            got[j] = len(next(csv.reader([lines[j].decode("utf-8", errors="replace")])))
        for i in np.flatnonzero(got < want):
            if lines[i].strip():                          # a line of whitespace is blank
                raise InputError(f"{self.header.source}:{first + int(i)}: {int(got[i])} "
                                 f"field(s); expected {want} ({','.join(self.header.columns)})")


class LineParser(CheckedReader):
    """Rows of a CSV arriving line by line (a pipe from a live source): give it the header
    line, then lists of data lines; it returns :class:`Series` chunks with the same checks and
    line numbers as a file's."""

    def __init__(self, header: str, *, source: str = "<stdin>", require_monotonic: bool = True,
                 time_origin: str | None = None):
        self.header = _check_header(header, source)
        self.converter = ChunkConverter(self.header, require_monotonic=require_monotonic,
                                time_origin=time_origin)
        self._line = 1                                     # the header's

    def parse(self, lines: list[str]) -> Series:
        import pandas as pd

        cols = self.header.columns
        rows, where = [], []
        for line in csv.reader(lines):
            self._line += 1
            if not line or not any(v.strip() for v in line):
                continue                                   # a blank line
            if len(line) != len(cols):
                raise InputError(f"{self.header.source}:{self._line}: {len(line)} field(s); "
                                 f"expected {len(cols)} ({','.join(cols)})")
            rows.append([v.strip() for v in line])
            where.append(self._line)
        df = pd.DataFrame(rows, columns=cols, dtype=object)
        return self.converter.convert(df, np.array(where, dtype=np.int64))


def repeats_warning(series: Series, converter: ChunkConverter) -> Series:
    """The series with one warning for the rows its reader dropped as repeats, if any."""
    if not converter.repeats:
        return series
    return replace(series, warnings=series.warnings + (
        f"{converter.h.source}:{converter.first_repeat}: {converter.repeats} row(s) repeating "
        + ("an earlier row (the same time and readings: an export's overlap?)"
           if converter.h.has_time else
           "an earlier row's readings exactly (no time column: rows pasted twice?)")
        + " dropped, the first at this line",))


def read_series(path: str | os.PathLike[str], *, require_monotonic: bool = False,
                drop_repeats: bool = False) -> Series:
    """A whole series in memory (CSV, or Parquet for a ``.parquet`` file). ``drop_repeats``
    drops a row that repeats an earlier one (time and readings; readings alone without a time
    column: :meth:`ChunkConverter._drop_repeats`) with a warning, before the times are
    checked."""
    if str(path).lower().endswith(".parquet"):
        from .parquet import read_parquet_series
        return read_parquet_series(path, require_monotonic=require_monotonic,
                                   drop_repeats=drop_repeats)
    reader = CsvReader(path, require_monotonic=require_monotonic)
    reader.converter.drop_repeats = drop_repeats
    return repeats_warning(concat_series(list(reader), reader.source), reader.converter)


def concat_series(parts: list[Series], source: str) -> Series:
    """One Series of the chunks of a reader, in order."""
    if len(parts) == 1:
        return parts[0]
    text = [p.time_text for p in parts]
    errors = {ch: np.concatenate([p.errors.get(ch, np.zeros(len(p), dtype=bool)) for p in parts])
              for ch in dict.fromkeys(ch for p in parts for ch in p.errors)}
    return Series(time=np.concatenate([p.time for p in parts]),
                  channels={ch: np.concatenate([p.channels[ch] for p in parts])
                            for ch in parts[0].channels},
                  source=source, warnings=tuple(w for p in parts for w in p.warnings),
                  time_monotonic=parts[-1].time_monotonic,
                  time_text=None if text[0] is None
                  else np.concatenate([t for t in text if t is not None]), errors=errors,
                  time_zone=parts[-1].time_zone, time_integer=parts[-1].time_integer,
                  time_given=parts[0].time_given)


def column_numbers(col: pd.Series, src: str, name: str, lines: np.ndarray) -> np.ndarray:
    """A column read from a file as float64 (an empty cell or NaN: not measured); a cell that is
    not a number, or infinite, is an error naming its file line (``lines``, one per row)."""
    import pandas as pd

    if col.dtype.kind in "fiu":                         # parsed by the C reader already
        arr = col.to_numpy(dtype=float, copy=True)
        return finite_or_nan(arr, lambda i: f"{src}:{lines[i]}: column {name}")
    s = col.astype(str).str.strip()
    s = s.mask(s.isin(MISSING))
    out = pd.to_numeric(s, errors="coerce")
    bad = out.isna() & s.notna()
    if bad.any():
        i = int(np.argmax(bad.to_numpy()))
        raise InputError(f"{src}:{lines[i]}: column {name}: {s.iloc[i]!r} is not a number; "
                         "expected a number or an empty cell")
    arr = np.array(out.to_numpy(dtype=float), dtype=float, copy=True)
    return finite_or_nan(arr, lambda i: f"{src}:{lines[i]}: column {name}")


def first_bad_cell(col: pd.Series, *, status: bool = False) -> int:
    """The row of the first cell :func:`column_numbers` (``status``: :func:`status_mask`)
    refuses in ``col`` (only asked of a column it refused)."""
    import pandas as pd

    if status:
        t = col.astype(str).str.strip().mask(col.isna(), "")
        bad = ~t.mask(t.isin(MISSING), "").isin(("", ERROR_STATUS))
    elif col.dtype.kind in "fiu":
        bad = pd.Series(np.isinf(col.to_numpy(dtype=float)))
    else:
        t = col.astype(str).str.strip()
        t = t.mask(t.isin(MISSING))
        num = pd.to_numeric(t, errors="coerce")
        bad = (num.isna() & t.notna()) | np.isinf(num.to_numpy(dtype=float))
    return int(np.argmax(np.asarray(bad, dtype=bool)))


def status_mask(col: pd.Series, src: str, name: str, lines: np.ndarray) -> np.ndarray:
    """A ``<channel>_status`` column as a bool mask, True where it says ``error`` (an empty
    cell: the value's own); anything else is an error naming its file line."""
    s = col.astype(str).str.strip().mask(col.isna(), "")
    s = s.mask(s.isin(MISSING), "")
    bad = ~s.isin(("", ERROR_STATUS))
    if bad.any():
        i = int(np.argmax(bad.to_numpy()))
        raise InputError(f"{src}:{lines[i]}: column {name}: {s.iloc[i]!r} is not a status; "
                         f"expected '{ERROR_STATUS}' (the source reported an error) or an empty "
                         "cell")
    return (s == ERROR_STATUS).to_numpy()


# -- writing ----------------------------------------------------------------------------------

def _arrays(columns: Mapping[str, Any]) -> tuple[Any, bool]:
    """pyarrow arrays of the columns (time in double precision, other floats as float32: about
    seven significant digits, more than any sensor here resolves; NaN as an empty cell)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    arrays = []
    for name, col in columns.items():
        if getattr(getattr(col, "dtype", None), "tz", None) is not None:
            arrays.append(pa.array(col))               # timestamps with their zone
            continue
        a = np.asarray(col)
        if a.dtype.kind == "f":
            a = a if name == "time" else a.astype(np.float32)
            arrays.append(pa.array(a, from_pandas=True))
        elif a.dtype.kind in "biuM":
            arrays.append(pa.array(a))
        else:
            arrays.append(_strings(a))
    table = pa.Table.from_arrays(arrays, names=list(columns))
    safe = not any(pc.any(pc.match_substring_regex(a, '[,"\n\r]')).as_py()
                   for a in arrays if a.type == pa.string() and len(a))
    return table, safe


def _strings(a: np.ndarray) -> Any:
    """A column of text as a pyarrow string array for CSV, None as an empty string
    (:func:`text_array`)."""
    return text_array(a, nulls=False)


def text_array(a: np.ndarray, *, nulls: bool) -> Any:
    """A column of text as a pyarrow string array, None as a null (``nulls``) or an empty
    string, anything else as str() gives it: pyarrow converts an array of str (and None) at
    once; other columns (numbers or bytes among the text, NaN, numpy bytes) element by
    element."""
    import pyarrow as pa
    from pandas.api.types import infer_dtype

    if a.dtype.kind == "U":
        return pa.array(a, type=pa.string())
    values = a.tolist()
    if a.dtype == object and a.ndim == 1 and infer_dtype(a, skipna=True) in ("string", "empty"):
        try:
            out = pa.array(a, type=pa.string(), from_pandas=False)
        except (pa.ArrowInvalid, pa.ArrowTypeError):   # a NaN or pd.NA among the text
            out = None
        # only None may become a null (anything else is written as str() gives it)
        if out is not None and out.null_count == values.count(None):
            return out.fill_null("") if out.null_count and not nulls else out
    none = None if nulls else ""
    return pa.array([none if v is None else str(v) for v in values], type=pa.string())


def _header_bytes(names: list[str]) -> bytes:
    head = io.StringIO()
    csv.writer(head, lineterminator="\n").writerow(names)
    return head.getvalue().encode("utf-8")


def write_rows(fh: IO[bytes], columns: Mapping[str, Any], *, header: bool) -> None:
    """Append the rows of ``columns`` to an open binary file (with the header row first)."""
    import pyarrow.csv as pacsv

    if header:
        fh.write(_header_bytes(list(columns)))
    n = len(next(iter(columns.values()))) if columns else 0
    if n == 0:
        return
    table, safe = _arrays(columns)
    pacsv.write_csv(table, fh, write_options=pacsv.WriteOptions(
        include_header=False, quoting_style="none" if safe else "needed"))


def write_csv(path: str | os.PathLike[str], columns: Mapping[str, Any]) -> None:
    """Write columns to CSV atomically (temporary file, then rename), with pyarrow's writer."""
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        write_rows(fh, columns, header=True)


class _Hashed:
    """A binary file that keeps the SHA-256 of everything written through it."""

    def __init__(self, fh: IO[bytes], digest: Any):
        self.fh, self.digest, self.closed = fh, digest, False

    def write(self, b: bytes) -> int:
        self.digest.update(b)
        return self.fh.write(b)

    def flush(self) -> None:
        self.fh.flush()

    def writable(self) -> bool:
        return True

    def tell(self) -> int:
        return self.fh.tell()


class CsvAppender:
    """Results written as they are decided: the header first, then rows appended and flushed.

    On a file it can be made durable (``sync``: flush and fsync) and cut back to a length
    (``resume_at``): the monitor's state records the length of the results it covers and their
    SHA-256 (``digest``), so that a restart after a crash drops the rows written after the last
    saved state and writes them again, no row lost, none duplicated. A results file shorter
    than that length, missing, or whose first bytes are not those results (another file) is
    refused, never padded or cut.
    """

    def __init__(self, target: str | os.PathLike[str] | IO[bytes], *, resume_at: int | None = None,
                 resume_sha256: str | None = None, state: str | None = None):
        import hashlib

        self._own = not hasattr(target, "write")
        digest = hashlib.sha256()
        if self._own:
            p = Path(target)                      # type: ignore[arg-type]
            if resume_at is not None and resume_at > 0:
                _check_resumed(p, resume_at, resume_sha256, digest, state or "the monitor state")
                self.fh: IO[bytes] = open(p, "r+b")
                # the header the file was written with: the rows appended must have its columns
                # (a state saved by an older fdi-expert, whose results had fewer), checked
                # before anything of the file is cut
                self._resumed_header: bytes | None = self.fh.readline()
                self._path = p
                self.fh.seek(resume_at)
            else:
                p.parent.mkdir(parents=True, exist_ok=True)
                self.fh = open(p, "wb")
        else:
            self.fh = target                      # type: ignore[assignment]
        self._out = _Hashed(self.fh, digest)
        self.header_written = resume_at is not None and resume_at > 0
        if not self.header_written:
            self._resumed_header = None

    def write(self, columns: Mapping[str, Any]) -> None:
        if self._resumed_header is not None:
            want = _header_bytes(list(columns))
            if want != self._resumed_header:
                got = self._resumed_header.decode("utf-8", "replace").strip().split(",")
                new = [c for c in columns if c not in got]
                gone = [c for c in got if c not in columns]
                raise InputError(
                    f"{self._path}: its columns are not those this fdi-expert writes "
                    f"(new: {', '.join(new) or 'none'}; gone: {', '.join(gone) or 'none'}; "
                    "written by another version?): start a new results file (--out) without "
                    "the state, or resume with the version that wrote it")
            self._resumed_header = None
            self.fh.truncate(self.fh.tell())
        write_rows(self._out, columns, header=not self.header_written)  # type: ignore[arg-type]
        self.header_written = True
        self.fh.flush()

    def tell(self) -> int:
        return self.fh.tell()

    def sha256(self) -> str:
        """The SHA-256 of the results written (from the file's start, on a resumed file)."""
        return str(self._out.digest.hexdigest())

    def sync(self) -> int | None:
        """Flush to the disk; the length of what is written (None on a stream such as
        standard output, which a state cannot cover: it may be a pipe)."""
        self.fh.flush()
        if not self._own:
            return None
        os.fsync(self.fh.fileno())
        return self.fh.tell()

    def close(self, ok: bool = True) -> None:
        if self._resumed_header is not None and ok:      # resumed, nothing appended
            self.fh.truncate(self.fh.tell())
        self.fh.flush()
        if self._own:
            self.fh.close()


def _check_resumed(p: Path, length: int, sha256: str | None, digest: Any, state: str) -> None:
    """The results file a state covers: at least ``length`` bytes whose SHA-256 is the
    state's (when it has one); ``digest`` is left holding those bytes' hash."""
    why = "start without the state, or give the results file that run wrote"
    if not p.exists():
        raise InputError(f"{p}: missing; {state} covers its first {length:,} bytes of results "
                         f"({why})")
    if not p.is_file():
        raise InputError(f"{p}: not a file; expected the results file {state} covers")
    size = p.stat().st_size
    if size < length:
        raise InputError(f"{p}: {size:,} bytes, shorter than the {length:,} bytes of results "
                         f"{state} covers ({why})")
    with open(p, "rb") as fh:
        left = length
        while left:
            block = fh.read(min(left, 1 << 20))
            if not block:
                break
            digest.update(block)
            left -= len(block)
    if sha256 is not None and digest.hexdigest() != sha256:
        raise InputError(f"{p}: its first {length:,} bytes are not the results {state} covers "
                         f"(another file?; {why})")
