"""Safe YAML loading with line numbers, shared by model files, scenarios and knowledge bases.

Only the safe loader is used (``yaml.CSafeLoader`` when present). On top of it:

* duplicate keys are errors (PyYAML keeps the last one silently);
* aliases are refused beyond a small count, so an alias bomb cannot expand;
* every mapping remembers the line of each key, so errors can say ``file:line: key.path``.
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import yaml

from .errors import FdiError

_Base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
MAX_ALIASES = 100
MAX_BYTES = 20_000_000


class LineDict(dict):
    """A dict that remembers the source line (1-based) of each key, and its own."""

    __slots__ = ("lines", "line")

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.lines: dict[str, int] = {}
        self.line: int = 0


class LineList(list):
    """A list that remembers the source line of each item, and its own."""

    __slots__ = ("lines", "line")

    def __init__(self, *args):
        super().__init__(*args)
        self.lines: list[int] = []
        self.line: int = 0


def load_yaml(path: str | os.PathLike, *, error: type[FdiError], max_bytes: int = MAX_BYTES) -> Any:
    """Load one YAML document safely; raise ``error`` with ``file:line: what`` on any problem."""
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > max_bytes:
            raise error(f"{p}: file is {size} bytes; a YAML file here is at most {max_bytes} bytes")
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise error(f"{p}: no such file") from exc
    except IsADirectoryError as exc:
        raise error(f"{p}: is a directory, expected a YAML file") from exc
    except UnicodeDecodeError as exc:
        raise error(f"{p}: not UTF-8 text (byte {exc.start})") from exc
    except OSError as exc:
        raise error(f"{p}: cannot read: {exc.strerror}") from exc
    return parse_yaml(text, source=str(p), error=error)


def parse_yaml(text: str, *, source: str, error: type[FdiError]) -> Any:
    """Parse YAML text (see :func:`load_yaml`)."""
    if not text.strip():
        raise error(f"{source}: empty file, expected a YAML mapping")
    loader = _Base(text)
    try:
        try:
            root = loader.get_single_node()
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or exc.context_mark
            line = mark.line + 1 if mark else "?"
            raise error(f"{source}:{line}: malformed YAML: {exc.problem or exc.context}") from exc
        except yaml.YAMLError as exc:
            raise error(f"{source}: malformed YAML: {exc}") from exc
        if root is None:
            raise error(f"{source}: empty document, expected a YAML mapping")
        counter = {"aliases": 0}
        _count_aliases(root, source, error, counter, set())
        return _construct(loader, root, source, error)
    finally:
        loader.dispose()


def _count_aliases(node, source, error, counter, seen_ids) -> None:
    # an alias is a node reached a second time; counting visits bounds the expansion
    stack = [node]
    visits = 0
    while stack:
        n = stack.pop()
        visits += 1
        if id(n) in seen_ids:
            counter["aliases"] += 1
            if counter["aliases"] > MAX_ALIASES:
                raise error(f"{source}:{n.start_mark.line + 1}: too many YAML aliases "
                            f"(more than {MAX_ALIASES}); write the values out instead")
            continue
        if isinstance(n, (yaml.MappingNode, yaml.SequenceNode)):
            seen_ids.add(id(n))
        if isinstance(n, yaml.MappingNode):
            for k, v in n.value:
                stack.append(k)
                stack.append(v)
        elif isinstance(n, yaml.SequenceNode):
            stack.extend(n.value)
        if visits > 2_000_000:
            raise error(f"{source}: document too large (more than 2,000,000 nodes)")


def _construct(loader, node, source, error):
    if isinstance(node, yaml.MappingNode):
        out = LineDict()
        out.line = node.start_mark.line + 1
        for k_node, v_node in node.value:
            if k_node.tag == "tag:yaml.org,2002:merge":
                raise error(f"{source}:{k_node.start_mark.line + 1}: YAML merge keys ('<<') "
                            "are not supported; write the keys out")
            key = _construct(loader, k_node, source, error)
            line = k_node.start_mark.line + 1
            if not isinstance(key, (str, int, float, bool)) or isinstance(key, bool):
                raise error(f"{source}:{line}: a mapping key must be a string, got {key!r}")
            key = str(key)
            if key in out:
                raise error(f"{source}:{line}: duplicate key '{key}' (first at line "
                            f"{out.lines[key]})")
            out[key] = _construct(loader, v_node, source, error)
            out.lines[key] = line
        return out
    if isinstance(node, yaml.SequenceNode):
        out_l = LineList()
        out_l.line = node.start_mark.line + 1
        for item in node.value:
            out_l.append(_construct(loader, item, source, error))
            out_l.lines.append(item.start_mark.line + 1)
        return out_l
    try:
        return loader.construct_object(node, deep=True)
    except yaml.YAMLError as exc:
        raise error(f"{source}:{node.start_mark.line + 1}: bad YAML value: {exc}") from exc


def line_of(container: Any, key: str | int | None = None) -> int | str:
    """Best-known line of ``container[key]`` (or of the container), '?' if unknown."""
    try:
        if key is None:
            return container.line or "?"
        if isinstance(container, LineDict):
            return container.lines.get(str(key), container.line) or "?"
        if isinstance(container, LineList):
            return container.lines[key]
    except (AttributeError, IndexError, TypeError):
        pass
    return "?"


def require_number(value: Any, *, where: str, error: type[FdiError], lo: float | None = None,
                   hi: float | None = None) -> float:
    """A finite real number (not a bool, not a string such as 'yes'), optionally in [lo, hi]."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise error(f"{where}: expected a number, got {type(value).__name__} {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise error(f"{where}: expected a finite number, got {value!r}")
    if lo is not None and v < lo or hi is not None and v > hi:
        raise error(f"{where}: {v:g} is outside [{lo:g}, {hi:g}]")
    return v


def sha256_file(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def to_plain(obj: Any) -> Any:
    """Loaded YAML (LineDict, LineList, numpy scalars) -> plain dicts, lists and scalars."""
    if isinstance(obj, dict):
        return {str(k): to_plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_plain(v) for v in obj]
    if hasattr(obj, "item") and callable(obj.item):   # numpy scalars
        return obj.item()
    if isinstance(obj, (datetime.date, datetime.datetime)):   # YAML timestamps -> ISO text
        return obj.isoformat()
    return obj


def dump_yaml(data: Any) -> str:
    """Dump plain data as block YAML, keys in insertion order."""
    return yaml.safe_dump(to_plain(data), sort_keys=False, allow_unicode=True, width=100)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_FILE_MODE = 0o666 & ~_umask()      # what open() would give: mkstemp's files are 0600


def publish(tmp: str | os.PathLike, path: str | os.PathLike) -> None:
    """Give a finished temporary file the usual permissions and rename it into place."""
    os.chmod(tmp, _FILE_MODE)
    os.replace(tmp, path)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, suffix: str = ".tmp"):
    """A temporary path beside ``path`` to write to; on success it is renamed onto ``path``
    (with the usual permissions), on failure removed: never a half-written file."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=suffix, dir=p.parent)
    os.close(fd)
    try:
        yield tmp
        publish(tmp, p)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write a file through a temporary file and a rename: never half-written."""
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
        fh.write(text)
