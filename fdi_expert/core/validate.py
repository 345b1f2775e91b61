"""The one validator of YAML documents: a node that knows its file, line and key path.

Model files, knowledge bases and their expert layers, scenarios, campaigns and fleet
registries are all read through :class:`Node`, so every message is formatted in one place::

    <file>:<line>: <key path>: <what was wrong>; expected <what was expected>

A key path names mapping keys with dots and list items by their ``id`` when they have one
(``faults[F3].variants[F3].symptoms.fuel_filter_inlet_pressure.strength``), by their index
otherwise (``profile[2].hold``).

>>> from fdi_expert.errors import ScenarioError
>>> from fdi_expert.core.yamlio import parse_yaml
>>> root = Node.root(parse_yaml("seed: -1\\nname: x\\n", source="s.yaml", error=ScenarioError),
...                  source="s.yaml", error=ScenarioError)
>>> root.mapping({"seed", "name"}).number("seed", lo=0, integer=True)
Traceback (most recent call last):
...
fdi_expert.errors.ScenarioError: s.yaml:1: seed: -1 is not allowed; expected a whole number at least 0
"""

from __future__ import annotations

import dataclasses
import datetime
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from ..errors import FdiError
from .yamlio import LineDict, LineList, line_of, require_number, yaml11_hint

MISSING: Any = object()
"""Sentinel: no default, the key is required."""


def fields_of(cls: type) -> set[str]:
    """The field names of a dataclass: the keys a mapping read into it may carry."""
    return {f.name for f in dataclasses.fields(cls)}


def default_of(cls: type, name: str) -> Any:
    """The default of a dataclass field (MISSING when it has none)."""
    for f in dataclasses.fields(cls):
        if f.name == name:
            if f.default is not dataclasses.MISSING:
                return f.default
            if f.default_factory is not dataclasses.MISSING:
                return f.default_factory()
            return MISSING
    raise KeyError(name)


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _at(source: str, line: int | str) -> str:
    """``file:line``, or the file alone when the line is not known (data built in memory)."""
    return f"{source}:{line}" if line != "?" else source


class Node:
    """A value of a loaded document with its file, line and key path.

    Methods that read a key (``number(key)``, ``text(key)``, ...) raise the node's error class
    with the line of that key; a method called without a key reads the node itself.
    """

    __slots__ = ("value", "source", "path", "line", "error")

    def __init__(self, value: Any, *, source: str, path: str, line: int | str,
                 error: type[FdiError]) -> None:
        self.value = value
        self.source = getattr(value, "source", "") or source
        self.path = path
        self.line = line
        self.error = error

    @classmethod
    def root(cls, value: Any, *, source: str, error: type[FdiError]) -> Node:
        return cls(value, source=source, path="", line=line_of(value) if line_of(value) != "?"
                   else 1, error=error)

    # -- messages ------------------------------------------------------------------------------
    def _key_path(self, key: str | None) -> str:
        if key is None:
            return self.path or "(top)"
        return f"{self.path}.{key}" if self.path else key

    def fail(self, what: str, key: str | None = None) -> FdiError:
        """The error for this node (or its ``key``): ``file:line: path: what``."""
        line = line_of(self.value, key) if key is not None else self.line
        if line == "?":
            line = self.line
        return self.error(f"{_at(self.source, line)}: {self._key_path(key)}: {what}")

    def missing(self, key: str, why: str = "") -> FdiError:
        """The error for a required ``key`` this mapping does not have."""
        return self.error(f"{_at(self.source, self.line)}: {self._key_path(key)}: missing"
                          + (f"; {why}" if why else ""))

    # -- structure -----------------------------------------------------------------------------
    def mapping(self, allowed: Iterable[str] | None = None, *,
                required: Iterable[str] = ()) -> Node:
        """Check the node is a mapping with only ``allowed`` keys and every ``required`` one."""
        if not isinstance(self.value, dict):
            raise self.fail(f"expected a mapping, got {type(self.value).__name__} "
                            f"{_describe(self.value)}")
        if allowed is not None:
            allowed = set(allowed)
            for k in self.value:
                if k not in allowed:
                    raise self.fail(f"unknown key; expected one of {', '.join(sorted(allowed))}",
                                    str(k))
        for k in required:
            if k not in self.value:
                raise self.missing(k)
        return self

    def has(self, key: str) -> bool:
        return isinstance(self.value, dict) and key in self.value

    def get(self, key: str, default: Any = None) -> Any:
        """The raw value of ``key`` (``default`` when absent)."""
        return self.value.get(key, default) if isinstance(self.value, dict) else default

    def child(self, key: str, *, default: Any = MISSING) -> Node:
        """The node of ``key`` (a missing key is an error unless a default is given)."""
        if not isinstance(self.value, dict):
            raise self.fail(f"expected a mapping, got {type(self.value).__name__}")
        if key not in self.value:
            if default is MISSING:
                raise self.missing(key)
            return Node(default, source=self.source, path=self._key_path(key), line=self.line,
                        error=self.error)
        return Node(self.value[key], source=self.source, path=self._key_path(key),
                    line=line_of(self.value, key), error=self.error)

    def items(self) -> Iterator[tuple[str, Node]]:
        """(key, node) for every key of a mapping."""
        self.mapping()
        for k in self.value:
            yield str(k), self.child(str(k))

    def list(self, key: str | None = None, *, min_items: int = 0, default: Any = MISSING,
             label: Callable[[Any], str | None] | None = None) -> list[Node]:
        """The items of a list (of ``key``, or of the node itself) as nodes.

        ``label`` gives an item's name in key paths (its ``id``, by default, when it has one).
        """
        node = self if key is None else self.child(key, default=default)
        if node.value is None and default is not MISSING:
            return []
        if not isinstance(node.value, list):
            raise node.fail(f"expected a list, got {type(node.value).__name__} "
                            f"{_describe(node.value)}")
        if len(node.value) < min_items:
            raise node.fail(f"expected a list of at least {min_items} item(s), got "
                            f"{len(node.value)}")
        name = label or _id_label
        out = []
        for i, item in enumerate(node.value):
            tag = name(item)
            out.append(Node(item, source=node.source, path=f"{node.path}[{tag or i}]",
                            line=line_of(node.value, i), error=self.error))
        return out

    # -- scalars -------------------------------------------------------------------------------
    def _scalar(self, key: str | None, default: Any) -> tuple[Any, Node | None]:
        if key is None:
            return self.value, self
        if not isinstance(self.value, dict):
            raise self.fail(f"expected a mapping, got {type(self.value).__name__}")
        if key not in self.value or self.value[key] is None and default is not MISSING:
            if default is MISSING:
                raise self.missing(key)
            return default, None
        return self.value[key], self.child(key)

    def number(self, key: str | None = None, *, lo: float | None = None, hi: float | None = None,
               integer: bool = False, positive: bool = False, default: Any = MISSING) -> float:
        """A finite number (not a bool, not text such as 'yes'), optionally in [lo, hi] and
        (``positive``) above 0."""
        v, node = self._scalar(key, default)
        if node is None:
            return v
        return require_number(v, where=f"{_at(node.source, node.line)}: {node.path or '(top)'}",
                              error=self.error, lo=lo, hi=hi, integer=integer,
                              positive=positive)

    def integer(self, key: str | None = None, *, lo: float | None = None, hi: float | None = None,
                default: Any = MISSING) -> int:
        """A whole number, optionally in [lo, hi]."""
        return int(self.number(key, lo=lo, hi=hi, integer=True, default=default))

    def numbers(self, key: str | None = None, *, n: int | None = None, lo: float | None = None,
                hi: float | None = None, positive: bool = False, min_items: int = 1,
                default: Any = MISSING) -> tuple[float, ...]:
        """A list of numbers (exactly ``n`` of them when given)."""
        if key is not None and not self.has(key) and default is not MISSING:
            return default
        node = self if key is None else self.child(key)
        if not isinstance(node.value, list) or (n is not None and len(node.value) != n) \
                or len(node.value) < min_items:
            count = f"{n}" if n is not None else f"{min_items} or more"
            raise node.fail(f"expected a list of {count} numbers, got {_describe(node.value)}")
        return tuple(item.number(lo=lo, hi=hi, positive=positive) for item in node.list())

    def text(self, key: str | None = None, *, default: Any = MISSING,
             nonempty: bool = True) -> str:
        """A string (YAML may read a bare date or number where text was meant: refused)."""
        v, node = self._scalar(key, default)
        if node is None:
            return v
        if not isinstance(v, str):
            raise node.fail(f"expected text, got {type(v).__name__} {_describe(v)}"
                            + yaml11_hint(v, expected="text"))
        if nonempty and not v.strip():
            raise node.fail("expected text, got an empty string")
        return v

    def flag(self, key: str, *, default: Any = MISSING) -> bool:
        """true or false."""
        v, node = self._scalar(key, default)
        if node is not None and not isinstance(v, bool):
            raise node.fail(f"expected true or false, got {_describe(v)}")
        return bool(v)

    def choice(self, key: str | None, options: Iterable[str], *, default: Any = MISSING) -> str:
        """One of ``options``."""
        options = tuple(options)
        v, node = self._scalar(key, default)
        if node is not None and (not isinstance(v, str) or v not in options):
            raise node.fail(f"expected one of {', '.join(options)}, got {_describe(v)}")
        return v

    def date(self, key: str, *, default: Any = MISSING) -> str:
        """An ISO 8601 date (YYYY-MM-DD), returned as text."""
        v, node = self._scalar(key, default)
        if node is None:
            return v
        if isinstance(v, datetime.date):
            return v.isoformat()
        if isinstance(v, str):
            try:
                return datetime.date.fromisoformat(v.strip()).isoformat()
            except ValueError:
                pass
        raise node.fail(f"expected an ISO 8601 date (YYYY-MM-DD), got {_describe(v)}")

    def version(self, expected: int, key: str = "schema_version") -> int:
        """The document's schema version, which must be ``expected``."""
        v = self.integer(key)
        if v != expected:
            raise self.child(key).fail(f"version {v} is not supported; expected {expected}")
        return v

    def kind(self, expected: str, *, what: str, default: Any = MISSING) -> str:
        """The document's ``kind``, which must be ``expected``."""
        v, node = self._scalar("kind", default)
        if node is not None and v != expected:
            raise node.fail(f"expected '{expected}' (is this {what}?), got {_describe(v)}")
        return expected


def _id_label(item: Any) -> str | None:
    """An item's ``id`` when it is short text, for key paths."""
    if isinstance(item, dict):
        v = item.get("id")
        if isinstance(v, str) and v and len(v) <= 60 and "]" not in v:
            return v
    return None


__all__ = ["MISSING", "LineDict", "LineList", "Node", "default_of", "fields_of"]
