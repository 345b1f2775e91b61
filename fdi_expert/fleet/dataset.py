"""The fleet layout: a Parquet dataset in hive layout, partitioned by engine and day.

.. code-block:: text

    HISTORY/
      engine_id=ME-port/
        day=2026-12-01/part-0.parquet      # columns: time, then channel ids (see channels.py)
        day=2026-12-02/part-0.parquet
      engine_id=ME-stbd/
        ...

``time`` is seconds or timestamps; times increase from one day to the next of an engine. The
results of ``fleet monitor`` use the same layout by ``engine_id`` and day, with the monitor's
columns; :func:`partition_path` names one partition's file.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from .registry import ENGINE_ID

DAY = re.compile(r"^\d{4}-\d{2}-\d{2}$")


def _is_day(text: str) -> bool:
    import datetime as dt
    if not DAY.match(text):
        return False
    try:
        dt.date.fromisoformat(text)
    except ValueError:
        return False
    return True


@dataclass(frozen=True, slots=True)
class Partition:
    """One day of one engine: its files in name order."""

    engine_id: str
    day: str
    files: tuple[str, ...]


def discover(history: str | Path) -> dict[str, tuple[Partition, ...]]:
    """The engines of a history dataset and their days in time order.

    Anything that does not follow the layout is an ``InputError`` naming it: a file outside an
    ``engine_id=<id>/day=<YYYY-MM-DD>/`` folder, a folder of another name, an empty dataset.
    """
    root = Path(history)
    if not root.exists():
        raise InputError(f"{root}: no such directory")
    if not root.is_dir():
        raise InputError(f"{root}: is a file; expected a directory in hive layout "
                         "(engine_id=<id>/day=<YYYY-MM-DD>/*.parquet)")
    out: dict[str, tuple[Partition, ...]] = {}
    for eng in sorted(root.iterdir()):
        if eng.name.startswith((".", "_")):
            continue                        # hidden files, _SUCCESS and similar markers
        key, _, eid = eng.name.partition("=")
        if not eng.is_dir() or key != "engine_id" or not ENGINE_ID.match(eid):
            raise InputError(f"{eng}: not in the layout; expected a folder engine_id=<id> "
                             "(letters, digits, '.', '_', '-')")
        parts = []
        for day in sorted(eng.iterdir()):
            if day.name.startswith((".", "_")):
                continue
            dkey, _, d = day.name.partition("=")
            if not day.is_dir() or dkey != "day" or not _is_day(d):
                raise InputError(f"{day}: not in the layout; expected a folder "
                                 "day=<YYYY-MM-DD> (a calendar date)")
            other = [f for f in sorted(day.iterdir()) if not f.name.startswith((".", "_"))
                     and not (f.is_file() and f.name.endswith(".parquet"))]
            if other:
                raise InputError(f"{other[0]}: not a Parquet file; a day folder holds the "
                                 "day's *.parquet files only (convert CSV first, for example "
                                 "with pandas: read_csv, then to_parquet)")
            files = tuple(str(f) for f in sorted(day.glob("*.parquet")))
            if files:
                parts.append(Partition(eid, d, files))
        if parts:
            out[eid] = tuple(parts)
    if not out:
        raise InputError(f"{root}: no Parquet files in the layout "
                         "engine_id=<id>/day=<YYYY-MM-DD>/*.parquet")
    return out


def engine_path(out: str | Path, engine_id: str) -> Path:
    """The folder of one engine's results."""
    return Path(out) / f"engine_id={engine_id}"


def partition_path(out: str | Path, engine_id: str, day: str) -> Path:
    """The results file of one partition."""
    return engine_path(out, engine_id) / f"day={day}" / "part-0.parquet"

