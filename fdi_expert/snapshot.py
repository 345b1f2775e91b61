"""Reading snapshots (JSON): the edge where text becomes numbers.

interfaces.md §2 and §6: one object or an array of objects, each with ``measurements``; a channel
that is absent, null or NaN is unobserved; unknown channels are ignored with a warning; a value
that is a string, boolean, list or object, Infinity, duplicate keys, deep nesting, integers of
thousands of digits and oversized files are errors naming the file and the key path.
"""

from __future__ import annotations

import json
import reprlib
import math
from dataclasses import dataclass
from pathlib import Path

from .channels import CHANNELS, MEASURED
from .errors import InputError

MAX_JSON_BYTES = 50_000_000


@dataclass(frozen=True, slots=True)
class Snapshot:
    measurements: dict[str, float]        # finite values only
    time: float | None
    engine_id: str | None
    unobserved: tuple[str, ...]
    warnings: tuple[str, ...]


def _no_dupes(pairs):
    d = {}
    for k, v in pairs:
        if k in d:
            raise InputError(f"duplicate key '{k}'")
        d[k] = v
    return d


def _constant(name):
    if name == "NaN":
        return float("nan")
    raise InputError(f"{name} is not a measurement; expected a finite number or null")


def parse_json(text: str, source: str):
    try:
        return json.loads(text, object_pairs_hook=_no_dupes, parse_constant=_constant)
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{source}:{exc.lineno}:{exc.colno}: not JSON: {exc.msg}") from None
    except RecursionError:
        raise InputError(f"{source}: JSON nested too deeply") from None
    except ValueError as exc:   # e.g. integers of thousands of digits
        raise InputError(f"{source}: bad JSON number: {str(exc).splitlines()[0]}") from None


def read_snapshots(path: str) -> tuple[list[Snapshot], bool]:
    """Snapshots of a file (or '-' for stdin) and whether the input was an array."""
    import sys
    if path == "-":
        text = sys.stdin.read(MAX_JSON_BYTES + 1)
        src = "<stdin>"
    else:
        p = Path(path)
        src = str(p)
        try:
            size = p.stat().st_size
        except FileNotFoundError:
            raise InputError(f"{src}: no such file") from None
        if p.is_dir():
            raise InputError(f"{src}: is a directory, expected a JSON file")
        if size > MAX_JSON_BYTES:
            raise InputError(f"{src}: file is {size} bytes; a snapshot file is at most "
                             f"{MAX_JSON_BYTES} bytes")
        try:
            text = p.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            raise InputError(f"{src}: not UTF-8 text") from None
    if len(text) > MAX_JSON_BYTES:
        raise InputError(f"{src}: more than {MAX_JSON_BYTES} bytes")
    if not text.strip():
        raise InputError(f"{src}: empty file, expected a JSON object or array")
    data = parse_json(text, src)
    if isinstance(data, dict):
        return [snapshot_from_obj(data, src, "")], False
    if isinstance(data, list):
        return [snapshot_from_obj(o, src, f"[{i}]") for i, o in enumerate(data)], True
    raise InputError(f"{src}: expected a JSON object or an array of objects, got "
                     f"{type(data).__name__}")


def snapshot_from_obj(obj, src: str, where: str) -> Snapshot:
    if not isinstance(obj, dict):
        raise InputError(f"{src}:{where or '(top)'}: expected an object with 'measurements', "
                         f"got {type(obj).__name__}")
    if "measurements" not in obj:
        raise InputError(f"{src}:{where}.measurements: missing; expected an object of channel "
                         "values".replace(":.", ":"))
    return snapshot_from_mapping(obj["measurements"], src=src, where=f"{where}.measurements".lstrip("."),
                                 time=obj.get("time"), engine_id=obj.get("engine_id"))


def snapshot_from_mapping(m, *, src: str = "<input>", where: str = "measurements", time=None,
                          engine_id=None) -> Snapshot:
    if not isinstance(m, dict):
        raise InputError(f"{src}:{where}: expected an object of channel values, got "
                         f"{type(m).__name__}")
    values, unobserved, warnings = {}, [], []
    for k, v in m.items():
        if k not in CHANNELS or k not in MEASURED:
            warnings.append(f"unknown channel '{k}' ignored")
            continue
        if v is None:
            unobserved.append(k)
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise InputError(f"{src}:{where}.{k}: expected a number or null, got "
                             f"{type(v).__name__} {reprlib.repr(v)}")
        try:
            fv = float(v)
        except OverflowError:
            raise InputError(f"{src}:{where}.{k}: number too large") from None
        if math.isnan(fv):
            unobserved.append(k)
            continue
        if not math.isfinite(fv):
            raise InputError(f"{src}:{where}.{k}: expected a finite number")
        values[k] = fv
    for ch in MEASURED:
        if ch not in values and ch not in unobserved:
            unobserved.append(ch)
    t = None
    if time is not None:
        if isinstance(time, bool) or not isinstance(time, (int, float)) or not math.isfinite(float(time)):
            raise InputError(f"{src}:{where.rsplit('.', 1)[0] if '.' in where else ''}time: "
                             "expected a number of seconds")
        t = float(time)
    eid = None if engine_id is None else str(engine_id)
    return Snapshot(values, t, eid, tuple(ch for ch in MEASURED if ch in unobserved),
                    tuple(warnings))
