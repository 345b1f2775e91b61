"""The fleet registry: which model and knowledge base each engine is diagnosed with.

.. code-block:: yaml

    schema_version: 1
    kind: fdi-expert-fleet-registry
    defaults:                       # optional: for every engine the list does not name
      model: shipped:models/reference-engine.yaml
      kb: shipped:knowledge/injection.yaml
      threshold: 0.5
    engines:
      ME-port: {model: models/me-port.yaml, kb: knowledge/me-port.yaml}
      ME-stbd: {model: models/me-stbd.yaml}          # the default knowledge base

Relative paths are relative to the registry file; ``shipped:`` names a shipped file. The file
is validated like every YAML file of the project (``file:line: key.path: what``), and every
path it names must exist.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from ..core.validate import Node
from ..core.yamlio import load_yaml
from ..errors import InputError
from ..resources import resolve, shipped

KIND = "fdi-expert-fleet-registry"
SCHEMA_VERSION = 1
ENGINE_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")


@dataclass(frozen=True, slots=True)
class EngineEntry:
    """One engine's model, knowledge base and threshold (absolute paths)."""

    model: str
    kb: str
    threshold: float = 0.5
    registered: bool = True           # False: the defaults, for an engine the registry omits


@dataclass(frozen=True, slots=True)
class Registry:
    """The engines named by a registry file, and the defaults for the others."""

    engines: dict[str, EngineEntry] = field(default_factory=dict)
    defaults: EngineEntry = EngineEntry(str(shipped("models/reference-engine.yaml")),
                                        str(shipped("knowledge/injection.yaml")), 0.5, False)
    source: str = "(shipped defaults)"

    def entry(self, engine_id: str) -> EngineEntry:
        """The entry of an engine (the defaults, marked not registered, when it has none)."""
        return self.engines.get(engine_id, self.defaults)


def _path(node: Node, key: str, base: Path, default: str | None) -> str:
    if not node.has(key):
        if default is None:
            raise node.missing(key)
        return default
    text = node.text(key)
    try:
        p = resolve(text)
    except InputError as exc:
        raise node.fail(str(exc), key) from None
    path = Path(p)
    if not path.is_absolute():
        path = base / path
    if not path.is_file():
        raise node.fail(f"no such file {text!r} (looked for {path})", key)
    return str(path)


def _entry(node: Node, base: Path, default: EngineEntry | None) -> EngineEntry:
    node.mapping({"model", "kb", "threshold"})
    threshold = node.number("threshold", default=None)
    if threshold is not None and not 0.0 < threshold < 1.0:
        raise node.fail(f"{threshold:g} is not allowed; expected a number in (0, 1)", "threshold")
    d = default
    return EngineEntry(_path(node, "model", base, d.model if d else None),
                       _path(node, "kb", base, d.kb if d else None),
                       threshold if threshold is not None else (d.threshold if d else 0.5))


def load_registry(path: str | Path | None) -> Registry:
    """Read and check a registry file (``None``: every engine on the shipped defaults)."""
    if path is None:
        return Registry()
    p = Path(resolve(str(path)))
    root = Node.root(load_yaml(p, error=InputError), source=str(p), error=InputError)
    root.mapping({"schema_version", "kind", "defaults", "engines"}, required=("kind", "engines"))
    root.kind(KIND, what="a fleet registry")
    if root.has("schema_version"):
        root.version(SCHEMA_VERSION)
    base = p.parent
    shipped_defaults = Registry().defaults
    defaults = shipped_defaults
    if root.has("defaults"):
        d = _entry(root.child("defaults"), base, shipped_defaults)
        defaults = EngineEntry(d.model, d.kb, d.threshold, registered=False)
    engines: dict[str, EngineEntry] = {}
    for eid, node in root.child("engines").items():
        if not ENGINE_ID.match(eid):
            raise node.fail(f"engine id {eid!r} is not allowed; expected letters, digits, '.', "
                            "'_' or '-' (up to 64), as in the history's engine_id=<id> folders")
        engines[eid] = _entry(node, base, defaults)
    return Registry(engines, defaults, str(p))
