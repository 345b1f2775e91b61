"""Reading snapshots (JSON): the edge where text becomes numbers.

One object or an array of objects, each with ``measurements``; a channel that is absent, null
or NaN is unobserved; unknown channels are ignored with a warning; a value that is a string,
boolean, list or object, Infinity, duplicate keys, deep nesting, integers of thousands of digits
and oversized files are errors naming the file and the key path. ``time`` is seconds or an ISO
8601 text (echoed back as given); ``engine_id`` is text.

The library takes the same values from a program: numpy scalars (``np.float32``, ``np.int64``)
count as numbers, a pandas Series indexed by channel is a mapping of channel values.
"""

from __future__ import annotations

import datetime
import json
import math
import numbers
import re
import reprlib
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..channels import CHANNELS, MEASURED, looks_like_hint
from ..core.values import INFINITE
from ..errors import InputError

MAX_JSON_BYTES = 50_000_000


@dataclass(frozen=True, slots=True)
class Snapshot:
    measurements: dict[str, float]        # finite values only
    time: float | str | None
    engine_id: str | None
    unobserved: tuple[str, ...]
    warnings: tuple[str, ...]


def _no_dupes(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    d: dict[str, Any] = {}
    for k, v in pairs:
        if k in d:
            raise InputError(f"duplicate key '{k}'")
        d[k] = v
    return d


def _constant(name: str) -> float:
    if name == "NaN":
        return float("nan")
    raise InputError(f"{name} {INFINITE_JSON}")


INFINITE_JSON = INFINITE.replace("NaN or an empty cell", "null or NaN")


_INFINITY = re.compile(r"-?\bInfinity\b")
_SURROGATE_ESCAPE = re.compile(r"\\u[dD][89a-fA-F][0-9a-fA-F]{2}")


def _shown(k: str) -> str:
    """A key as it can be shown on one line."""
    return k if k.isprintable() and k.isascii() else ascii(k)


def _check_text(obj: Any, source: str) -> None:
    """Refuse a string holding a lone UTF-16 surrogate: JSON allows the escape (``\\ud800``)
    alone, but no output can encode it."""
    stack: list[tuple[Any, str]] = [(obj, "")]
    while stack:
        v, at = stack.pop()
        if isinstance(v, str):
            try:
                v.encode("utf-8")
            except UnicodeEncodeError as exc:
                raise InputError(f"{source}:{at or '(top)'}: text with a lone UTF-16 surrogate "
                                 f"({v[exc.start]!a}); expected valid Unicode text") from None
        elif isinstance(v, dict):
            for k, x in v.items():
                path = f"{at}.{_shown(k)}".lstrip(".")
                stack += [(k, path), (x, path)]
        elif isinstance(v, list):
            stack += [(x, f"{at}[{i}]") for i, x in enumerate(v)]


def parse_json(text: str, source: str) -> Any:
    """JSON text to data: duplicate keys, Infinity, deep nesting, numbers too long and text that
    is not valid Unicode are errors naming ``source``; ``NaN`` is read as NaN."""
    try:
        data = json.loads(text, object_pairs_hook=_no_dupes, parse_constant=_constant)
    except InputError as exc:
        m = _INFINITY.search(text) if INFINITE_JSON in str(exc) else None
        if m is not None:                  # where it is: the line and column of the first
            line = text.count("\n", 0, m.start()) + 1
            col = m.start() - (text.rfind("\n", 0, m.start()) + 1) + 1
            raise InputError(f"{source}:{line}:{col}: {exc}") from None
        raise InputError(f"{source}: {exc}") from None
    except json.JSONDecodeError as exc:
        # json's message can end on "at", its place given apart: the line and column say where
        msg = exc.msg[:-3] + " here" if exc.msg.endswith(" at") else exc.msg
        raise InputError(f"{source}:{exc.lineno}:{exc.colno}: not JSON: {msg}") from None
    except RecursionError:
        raise InputError(f"{source}: JSON nested too deeply") from None
    except ValueError as exc:   # e.g. integers of thousands of digits
        raise InputError(f"{source}: bad JSON number: {str(exc).splitlines()[0]}") from None
    if _SURROGATE_ESCAPE.search(text):
        _check_text(data, source)
    return data


def read_snapshots(path: str) -> tuple[list[Snapshot], bool]:
    """Snapshots of a file (or '-' for stdin) and whether the input was an array."""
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
        except OSError as exc:
            raise InputError(f"{src}: cannot read: {exc.strerror}") from None
        if p.is_dir():
            raise InputError(f"{src}: is a directory, expected a JSON file")
        if size > MAX_JSON_BYTES:
            raise InputError(f"{src}: file is {size} bytes; a snapshot file is at most "
                             f"{MAX_JSON_BYTES} bytes")
        try:
            text = p.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            raise InputError(f"{src}: not UTF-8 text") from None
        except OSError as exc:
            raise InputError(f"{src}: cannot read: {exc.strerror}") from None
    text = text.removeprefix("\ufeff")     # a byte order mark (Windows editors write one)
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


_OBJECT_KEYS = {"time", "engine_id", "measurements"}


def snapshot_from_obj(obj: Any, src: str, where: str) -> Snapshot:
    """A snapshot object ``{time, engine_id, measurements}``; unknown keys are warned about."""
    place = where or "(top)"
    if not isinstance(obj, dict):
        raise InputError(f"{src}:{place}: expected an object with 'measurements', "
                         f"got {type(obj).__name__}")
    extra = sorted(str(k) for k in obj if k not in _OBJECT_KEYS)
    if "measurements" not in obj:
        raise InputError(f"{src}:{where + '.' if where else ''}measurements: missing"
                         + (f" (unknown key(s) {', '.join(map(_shown, extra))}: a typo?)"
                            if extra else "") + "; expected an object of channel values")
    warnings = [f"{place}: key(s) {', '.join(extra)} ignored (a snapshot has time, engine_id "
                "and measurements)"] if extra else []
    return snapshot_from_mapping(obj["measurements"], src=src,
                                 where=f"{where}.measurements".lstrip("."),
                                 time=obj.get("time"), engine_id=obj.get("engine_id"),
                                 warnings=tuple(warnings), time_where=f"{where}.time".lstrip("."))


def _is_number(v: Any) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and \
        type(v).__name__ not in ("bool_", "bool")


def parse_time(value: Any, *, where: str) -> float | str:
    """Seconds (a finite number) or ISO 8601 text (kept as given, checked)."""
    if _is_number(value):
        try:
            t = float(value)
        except OverflowError:
            raise InputError(f"{where}: number too large; expected seconds or ISO 8601") from None
        if math.isfinite(t):
            return t
    elif isinstance(value, str) and value.strip():
        text = value.strip()
        try:
            datetime.datetime.fromisoformat(text.replace("Z", "+00:00") if text.endswith("Z")
                                            else text)
            return text
        except ValueError:
            pass
    raise InputError(f"{where}: expected seconds or an ISO 8601 time, got "
                     f"{reprlib.repr(value)}")


def snapshot_from_mapping(m: Any, *, src: str = "<input>", where: str = "measurements",
                          time: Any = None, engine_id: Any = None,
                          unobserved: tuple[str, ...] = (), warnings: tuple[str, ...] = (),
                          time_where: str = "time") -> Snapshot:
    """Channel values (a mapping, or anything with ``items()`` such as a pandas Series)."""
    if not isinstance(m, Mapping) and not (hasattr(m, "items") and hasattr(m, "keys")):
        raise InputError(f"{src}:{where}: expected an object of channel values, got "
                         f"{type(m).__name__}")
    values: dict[str, float] = {}
    missing: list[str] = list(unobserved)
    notes: list[str] = list(warnings)
    try:
        items = list(m.items())
    except Exception as exc:     # a mapping-like object whose items() fails
        raise InputError(f"{src}:{where}: cannot read the channel values: {exc}") from None
    for k, v in items:
        k = str(k)
        if k not in CHANNELS or k not in MEASURED:
            notes.append(f"unknown channel '{k}' ignored" + looks_like_hint(k))
            continue
        if k in values:
            raise InputError(f"{src}:{where}.{k}: given twice")
        if v is None:
            missing.append(k)
            continue
        if hasattr(v, "shape") and getattr(v, "shape", None) == () and hasattr(v, "item"):
            v = v.item()                       # a 0-d numpy array
        if type(v).__name__ in ("NAType", "NaTType"):
            missing.append(k)                  # pandas' missing value: not measured
            continue
        if not _is_number(v):
            raise InputError(f"{src}:{where}.{k}: expected a number or null, got "
                             f"{type(v).__name__} {reprlib.repr(v)}")
        try:
            fv = float(v)
        except OverflowError:
            raise InputError(f"{src}:{where}.{k}: number too large") from None
        if math.isnan(fv):
            missing.append(k)
            continue
        if not math.isfinite(fv):
            raise InputError(f"{src}:{where}.{k}: {fv:g} {INFINITE_JSON}")
        values[k] = fv
    for ch in MEASURED:
        if ch not in values and ch not in missing:
            missing.append(ch)
    t = None if time is None else parse_time(time, where=f"{src}:{time_where}")
    eid = None
    if engine_id is not None:
        if not isinstance(engine_id, (str, int)) or isinstance(engine_id, bool):
            raise InputError(f"{src}:{time_where.rsplit('time', 1)[0]}engine_id: expected text, "
                             f"got {type(engine_id).__name__}")
        eid = str(engine_id)
    return Snapshot(values, t, eid, tuple(ch for ch in MEASURED if ch in missing),
                    tuple(notes))
