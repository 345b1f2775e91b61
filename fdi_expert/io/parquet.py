"""Parquet in and out (pyarrow), with the channel units in the schema's metadata.

A Parquet series has a ``time`` column (seconds as numbers, or timestamps) and channel columns
(see :mod:`fdi_expert.channels`). The schema metadata key ``fdi_expert.units`` maps each channel
column to its unit; a file that says another unit for a channel than the channel table's is
refused (units are converted where data enter, never inside). A file without that key is read
as being in the table's units.

Results (``monitor --out results.parquet``) and simulated series are written with the same key,
a row group per chunk, through a temporary file and a rename.

>>> import numpy as np, tempfile, os
>>> d = tempfile.mkdtemp()
>>> write_parquet(os.path.join(d, "s.parquet"), {"time": np.arange(3.0),
...               "engine_speed": np.full(3, 1500.0)})
>>> s = read_parquet_series(os.path.join(d, "s.parquet"))
>>> s.time.tolist(), s.channels["engine_speed"].tolist()
([0.0, 1.0, 2.0], [1500.0, 1500.0, 1500.0])
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..channels import CHANNELS
from ..core.files import atomic_path
from ..core.values import TRUTH_COLUMN, Series, status_channel
from ..errors import InputError
from .series import (
    CHUNK_ROWS,
    CheckedReader,
    ChunkConverter,
    SeriesHeader,
    column_name,
    concat_series,
    no_time_warning,
    repeats_warning,
    text_array,
)

UNITS_KEY = b"fdi_expert.units"


STREAM_BUFFER = 1 << 20


def open_parquet(path: str | os.PathLike[str]) -> Any:
    """A ``pyarrow.parquet.ParquetFile`` read as a stream: its column chunks are read through a
    buffer of :data:`STREAM_BUFFER` bytes, not whole. Without that, ``iter_batches`` holds a
    whole row group, and a file written with one row group (pandas' ``to_parquet`` of a table
    under 64 M rows) costs memory in proportion to its rows: 350 MB of Arrow buffers for
    3 M rows, against 44 MB streamed (``benchmarks/run.py``, "Parquet read")."""
    import pyarrow.parquet as pq
    return pq.ParquetFile(path, buffer_size=STREAM_BUFFER, pre_buffer=False)


def units_metadata(names: list[str]) -> dict[bytes, bytes]:
    """The schema metadata of a file with these columns: the unit of each channel column."""
    units = {n: CHANNELS[n].unit for n in names if n in CHANNELS}
    return {UNITS_KEY: json.dumps(units, ensure_ascii=False).encode("utf-8")}


def _table(columns: Mapping[str, Any]) -> Any:
    import pyarrow as pa

    arrays = []
    for col in columns.values():
        if getattr(getattr(col, "dtype", None), "tz", None) is not None:
            arrays.append(pa.array(col))               # timestamps with their zone
            continue
        a = np.asarray(col)
        if a.dtype.kind == "f":
            arrays.append(pa.array(a, from_pandas=True))
        elif a.dtype.kind in "biuM":
            arrays.append(pa.array(a))
        else:
            arrays.append(text_array(a, nulls=True))
    table = pa.Table.from_arrays(arrays, names=list(columns))
    return table.replace_schema_metadata(units_metadata(list(columns)))


def _writer_options(table: Any) -> dict[str, Any]:
    """Dictionary encoding for the text columns only (a status, a fault, a note repeat; the
    numbers rarely do): the same values, written in a third of the time of dictionary
    encoding every column, and a smaller file."""
    import pyarrow as pa
    return {"use_dictionary": [f.name for f in table.schema if f.type == pa.string()]}


def write_parquet(path: str | os.PathLike[str], columns: Mapping[str, Any]) -> None:
    """Write columns to a Parquet file atomically, units in the metadata."""
    import pyarrow.parquet as pq

    table = _table(columns)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp, **_writer_options(table))


class ParquetAppender:
    """Results appended as row groups as they are decided; the file appears (by a rename) when
    :meth:`close` is called after a complete run, never half-written."""

    def __init__(self, path: str | os.PathLike[str]):
        self.path = Path(path)
        self._ctx = atomic_path(self.path)
        self._tmp = self._ctx.__enter__()
        self._writer: Any = None
        self.rows = 0

    def write(self, columns: Mapping[str, Any]) -> None:
        import pyarrow.parquet as pq

        table = _table(columns)
        if self._writer is None:
            self._writer = pq.ParquetWriter(self._tmp, table.schema, **_writer_options(table))
        elif table.schema != self._writer.schema:
            table = table.cast(self._writer.schema)
        self._writer.write_table(table)
        self.rows += table.num_rows

    def sync(self) -> None:
        return None

    def close(self, ok: bool = True) -> None:
        if self._writer is not None:
            self._writer.close()
        if ok:
            self._ctx.__exit__(None, None, None)
        else:
            self._ctx.__exit__(Exception, Exception(), None)


SPELLINGS = {"degc": "°c", "deg c": "°c", "deg_c": "°c", "celsius": "°c", "c": "°c",
             "percent": "%", "pct": "%", "r/min": "rpm", "1/min": "rpm", "kilowatt": "kw",
             "barg": "bar", "bar(g)": "bar", "bar g": "bar"}
"""Other spellings of the channel table's units that the same unit is written in."""


def _spelled(unit: Any) -> str:
    """A unit as compared: case and spaces aside, its other spellings as the table's."""
    u = " ".join(str(unit).split()).lower()
    return SPELLINGS.get(u, u)


def _check_units(schema: Any, src: str) -> None:
    meta = schema.metadata or {}
    if UNITS_KEY not in meta:
        return
    try:
        units = json.loads(meta[UNITS_KEY].decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise InputError(f"{src}: the schema metadata '{UNITS_KEY.decode()}' is not JSON; "
                         "expected {channel: unit}") from None
    if not isinstance(units, dict):
        raise InputError(f"{src}: the schema metadata '{UNITS_KEY.decode()}' is not an object "
                         "of channel units")
    for ch, unit in units.items():
        if ch in CHANNELS and _spelled(unit) != _spelled(CHANNELS[ch].unit):
            raise InputError(f"{src}: column {ch} is in {unit!r} (schema metadata); expected "
                             f"{CHANNELS[ch].unit!r} (convert it before)")


class ParquetReader(CheckedReader):
    """A Parquet series read in chunks of ``chunk_rows`` (bounded memory for any size);
    iterating yields :class:`~fdi_expert.core.values.Series` chunks, with the checks of CSV."""

    def __init__(self, path: str | os.PathLike[str], *, chunk_rows: int = CHUNK_ROWS,
                 require_monotonic: bool = False, time_origin: str | None = None,
                 used: tuple[str, ...] = ()):
        """``used``: columns the caller reads itself (a fleet's ``true_fault``): not named as
        ignored."""
        import pyarrow as pa

        self.path = Path(path)
        src = str(self.path)
        if not self.path.exists():
            raise InputError(f"{src}: no such file")
        if self.path.is_dir():
            raise InputError(f"{src}: is a directory, expected a Parquet file")
        try:
            self._file = open_parquet(self.path)
        except (pa.ArrowInvalid, OSError) as exc:
            raise InputError(f"{src}: not a Parquet file ({str(exc).splitlines()[0]})") from None
        schema = self._file.schema_arrow
        _check_units(schema, src)
        names = list(schema.names)
        dup = sorted({c for c in names if names.count(c) > 1})
        if dup:
            raise InputError(f"{src}: duplicate column(s) {', '.join(dup)}")
        self.header = SeriesHeader(src, names, "time" in names)
        unknown = [column_name(c, j) for j, c in enumerate(names) if c not in
                   ("time", TRUTH_COLUMN) and c not in CHANNELS and not status_channel(c)
                   and c not in used]
        if unknown:
            self.header.warnings.append(f"{src}: ignored column(s) not in the channel table: "
                                        f"{', '.join(unknown)}")
        if not self.header.has_time:
            self.header.warnings.append(no_time_warning(src))
        self.columns = [c for c in names if c == "time" or c in CHANNELS or status_channel(c)]
        self.chunk_rows = chunk_rows
        self.converter = ChunkConverter(self.header, require_monotonic=require_monotonic,
                                time_origin=time_origin)

    @property
    def rows(self) -> int:
        return int(self._file.metadata.num_rows)

    def __iter__(self) -> Iterator[Series]:
        import pyarrow as pa

        line = 1                                   # rows are counted from 1 in messages
        try:
            for batch in self._file.iter_batches(batch_size=self.chunk_rows,
                                                 columns=self.columns):
                df = batch.to_pandas()
                lines = line + np.arange(len(df))
                line += len(df)
                if len(df):
                    yield self.converter.convert(df, lines)
        except (pa.ArrowInvalid, OSError) as exc:
            raise InputError(f"{self.header.source}: cannot read the Parquet data "
                             f"({str(exc).splitlines()[0]})") from None
        if line == 1:
            raise InputError(f"{self.header.source}: no data rows")


def read_parquet_series(path: str | os.PathLike[str], *, require_monotonic: bool = False,
                        time_origin: str | None = None, drop_repeats: bool = False) -> Series:
    """A whole Parquet series in memory (``drop_repeats``: as :func:`.series.read_series`)."""
    reader = ParquetReader(path, require_monotonic=require_monotonic, time_origin=time_origin)
    reader.converter.drop_repeats = drop_repeats
    return repeats_warning(concat_series(list(reader), reader.source), reader.converter)


def write_series(path: str | os.PathLike[str], columns: Mapping[str, Any]) -> None:
    """Write a series (or results) as CSV or Parquet, by the file's suffix."""
    if str(path).lower().endswith(".parquet"):
        write_parquet(path, columns)
    else:
        from .series import write_csv
        write_csv(path, columns)


def open_series(path: str | os.PathLike[str], **kwargs: Any) -> Any:
    """A chunked reader for a CSV or a Parquet file (by suffix)."""
    if str(path).lower().endswith(".parquet"):
        return ParquetReader(path, **kwargs)
    from .series import CsvReader
    return CsvReader(path, **kwargs)
