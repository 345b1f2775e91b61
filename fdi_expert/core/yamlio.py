"""Safe YAML loading with line numbers, shared by every YAML file the package reads.

Only the safe loader is used (``yaml.CSafeLoader`` when present). On top of it:

* duplicate keys are errors (PyYAML keeps the last one silently);
* the document's *expanded* size is bounded: an alias repeats the whole node it names, so a few
  dozen aliases nested a few levels deep expand to hundreds of millions of nodes (the "billion
  laughs"); the size is counted with the aliases expanded (memoised, so the count itself is
  cheap) and refused above :data:`MAX_EXPANDED_NODES`, and so is a file with more than
  :data:`MAX_ALIASES` aliases;
* merge keys (``<<``) are refused, and so are documents nested more than :data:`MAX_DEPTH`
  levels deep;
* every mapping and list remembers its source file and the line of each item, so errors can
  say ``file:line: key.path`` (:mod:`fdi_expert.core.validate` formats them).
"""

from __future__ import annotations

import datetime
import math
import os
from pathlib import Path
from typing import Any

import yaml

from ..errors import FdiError, one_line

_Base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
MAX_ALIASES = 100
MAX_EXPANDED_NODES = 1_000_000
MAX_BYTES = 20_000_000
MAX_DEPTH = 64


class LineDict(dict[str, Any]):
    """A dict that remembers its source file, its own line and the line of each key (1-based)."""

    __slots__ = ("lines", "line", "source")

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.lines: dict[str, int] = {}
        self.line: int = 0
        self.source: str = ""


class LineList(list[Any]):
    """A list that remembers its source file, its own line and the line of each item."""

    __slots__ = ("lines", "line", "source")

    def __init__(self, *args: Any) -> None:
        super().__init__(*args)
        self.lines: list[int] = []
        self.line: int = 0
        self.source: str = ""


def load_yaml(path: str | os.PathLike[str], *, error: type[FdiError],
              max_bytes: int = MAX_BYTES) -> Any:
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
            raise error(f"{source}:{line}: malformed YAML: "
                        f"{one_line(exc.problem or exc.context)}") from exc
        except yaml.reader.ReaderError as exc:      # a character YAML does not allow
            line = text.count("\n", 0, exc.position) + 1 if isinstance(exc.position, int) else "?"
            ch = exc.character
            shown = f"U+{ch:04X}" if isinstance(ch, int) else repr(ch)
            raise error(f"{source}:{line}: malformed YAML: character {shown} is not allowed in "
                        "YAML text (control characters are not)") from exc
        except yaml.YAMLError as exc:
            raise error(f"{source}: malformed YAML: {one_line(exc)}") from exc
        if root is None:
            raise error(f"{source}: empty document, expected a YAML mapping")
        _check_size(root, source, error)
        return _construct(loader, root, source, error)
    finally:
        loader.dispose()


def _children(n: yaml.Node) -> list[yaml.Node]:
    if isinstance(n, yaml.MappingNode):
        return [x for kv in n.value for x in kv]
    if isinstance(n, yaml.SequenceNode):
        return list(n.value)
    return []


def _check_size(root: yaml.Node, source: str, error: type[FdiError]) -> None:
    """Refuse documents with too many aliases or too large an expanded size."""
    size: dict[int, int] = {}          # expanded size of each node, memoised by identity
    open_: set[int] = set()
    aliases = 0
    stack: list[tuple[yaml.Node, bool, int]] = [(root, False, 1)]
    while stack:
        n, done, depth = stack.pop()
        if done:
            kids = _children(n)
            if any(id(c) not in size for c in kids):
                raise error(f"{source}:{n.start_mark.line + 1}: a YAML alias refers to a node "
                            "that contains it (recursive); write the values out instead")
            size[id(n)] = 1 + sum(size[id(c)] for c in kids)
            if size[id(n)] > MAX_EXPANDED_NODES:
                raise error(f"{source}:{n.start_mark.line + 1}: the document expands to more than "
                            f"{MAX_EXPANDED_NODES:,} nodes (YAML aliases repeat whole nodes); "
                            "write the values out instead")
            continue
        if id(n) in size or id(n) in open_:          # a node reached again: an alias
            aliases += 1
            if aliases > MAX_ALIASES:
                raise error(f"{source}:{n.start_mark.line + 1}: too many YAML aliases "
                            f"(more than {MAX_ALIASES}); write the values out instead")
            continue
        if depth > MAX_DEPTH:
            raise error(f"{source}:{n.start_mark.line + 1}: nested more than {MAX_DEPTH} levels "
                        "deep; expected a document of a few levels")
        open_.add(id(n))
        stack.append((n, True, depth))
        stack.extend((c, False, depth + 1) for c in reversed(_children(n)))


def _construct(loader: Any, node: yaml.Node, source: str, error: type[FdiError]) -> Any:
    if isinstance(node, yaml.MappingNode):
        out = LineDict()
        out.line = node.start_mark.line + 1
        out.source = source
        for k_node, v_node in node.value:
            if k_node.tag == "tag:yaml.org,2002:merge":
                raise error(f"{source}:{k_node.start_mark.line + 1}: YAML merge keys ('<<') "
                            "are not supported; write the keys out")
            key = _construct(loader, k_node, source, error)
            line = k_node.start_mark.line + 1
            if not isinstance(key, (str, int, float)) or isinstance(key, bool):
                raise error(f"{source}:{line}: a mapping key must be a string, got {key!r}"
                            + yaml11_hint(key, expected="text").replace("the word", "the key"))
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
        out_l.source = source
        for item in node.value:
            out_l.append(_construct(loader, item, source, error))
            out_l.lines.append(item.start_mark.line + 1)
        return out_l
    try:
        value = loader.construct_object(node, deep=True)
        if isinstance(value, int) and value.bit_length() > 1024:   # 1:2:3:... is base 60
            raise ValueError("a whole number beyond any float" + _base60_hint(node))
        return value
    except yaml.MarkedYAMLError as exc:     # e.g. "exceeded maximum (1000) places" (PyYAML 6.0.5)
        raise error(f"{source}:{node.start_mark.line + 1}: bad YAML value "
                    f"{_shown(node.value)}: {one_line(exc.problem or exc.context)}"
                    f"{_base60_hint(node)}") from None
    except yaml.YAMLError as exc:
        raise error(f"{source}:{node.start_mark.line + 1}: bad YAML value "
                    f"{_shown(node.value)}: {one_line(exc)}") from None
    except (ValueError, OverflowError) as exc:
        # a scalar the resolver typed but Python cannot hold: an impossible date (2026-02-30),
        # an integer of thousands of digits
        raise error(f"{source}:{node.start_mark.line + 1}: bad YAML value {_shown(node.value)}: "
                    f"{one_line(str(exc).split(';')[0])}") from None


def _base60_hint(node: yaml.Node) -> str:
    if node.tag == "tag:yaml.org,2002:int" and ":" in str(node.value):
        return " (YAML 1.1 reads 1:2:3 as a base-60 number: quote the value if it is text)"
    return ""


def _shown(text: str) -> str:
    return repr(text if len(text) <= 40 else text[:37] + "...")


def line_of(container: Any, key: str | int | None = None) -> int | str:
    """Best-known line of ``container[key]`` (or of the container), '?' if unknown."""
    try:
        if key is None:
            return container.line or "?"
        if isinstance(container, LineDict):
            return container.lines.get(str(key), container.line) or "?"
        if isinstance(container, LineList) and isinstance(key, int):
            return container.lines[key]
    except (AttributeError, IndexError, TypeError):
        pass
    return "?"


def _bounds(lo: float | None, hi: float | None) -> str:
    if lo is not None and hi is not None:
        return f"within [{lo:g}, {hi:g}]"
    if lo is not None:
        return f"at least {lo:g}"
    return f"at most {hi:g}"


def yaml11_hint(value: Any, *, expected: str) -> str:
    """How YAML 1.1 (PyYAML's) misread a value the editor meant as ``expected`` (``"number"``
    or ``"text"``), as the end of a message; empty when it did not.

    >>> yaml11_hint("5e-3", expected="number")
    ' (YAML 1.1 reads 5e-3, without a dot, as text: write 5.0e-3 or 0.005)'
    >>> yaml11_hint(True, expected="text")
    " (YAML reads yes, no, on, off, true and false as true/false: quote the word, 'yes', to mean text)"
    """
    if expected == "number":
        if isinstance(value, bool):
            return " (YAML reads yes, no, on, off as true/false: write the number)"
        if isinstance(value, str):
            try:
                float(value)
            except ValueError:
                return ""
            text = value.strip()
            if "e" in text.lower() and "." not in text.lower().partition("e")[0]:
                return (f" (YAML 1.1 reads {text}, without a dot, as text: write "
                        f"{_with_dot(text)} or {float(value):g})")
            return f" (quoted, it is text: write it without the quotes, {float(value):g})"
        return ""
    if isinstance(value, bool):
        return (" (YAML reads yes, no, on, off, true and false as true/false: quote the word, "
                "'yes', to mean text)")
    if isinstance(value, (int, float, datetime.date)):
        return " (YAML read it as a number or a date: quote it to mean text)"
    return ""


def _with_dot(text: str) -> str:
    mantissa, _, exponent = text.lower().partition("e")
    return (mantissa if "." in mantissa else mantissa + ".0") + (f"e{exponent}" if exponent
                                                                 else "")


def require_number(value: Any, *, where: str, error: type[FdiError], lo: float | None = None,
                   hi: float | None = None, integer: bool = False,
                   positive: bool = False) -> float:
    """A finite real number (not a bool, not a string such as 'yes'), optionally in [lo, hi]
    and (``positive``) above 0.

    >>> from fdi_expert.errors import ModelError
    >>> require_number(-5, where="s.yaml:3: onset", error=ModelError, lo=0)
    Traceback (most recent call last):
    ...
    fdi_expert.errors.ModelError: s.yaml:3: onset: -5 is not allowed; expected a number at least 0
    """
    what = "a whole number" if integer else "a number"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        shown = repr(value) if len(repr(value)) <= 40 else repr(value)[:37] + "..."
        raise error(f"{where}: expected {what}, got {type(value).__name__} {shown}"
                    + yaml11_hint(value, expected="number"))
    try:
        v = float(value)
    except OverflowError:
        raise error(f"{where}: number too large; expected {what}") from None
    if not math.isfinite(v):
        raise error(f"{where}: expected a finite number, got {value!r}")
    if integer and v != int(v):
        raise error(f"{where}: {v:g} is not {what}")
    if positive and v <= 0:
        raise error(f"{where}: {v:g} is not allowed; expected {what} above 0")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise error(f"{where}: {v:g} is not allowed; expected {what} {_bounds(lo, hi)}")
    return v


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
