"""Where the shipped model, knowledge base, scenarios and examples live.

Installed, they are inside the package (``fdi_expert/_shipped/``); in a source checkout they are
the top-level folders ``models/``, ``knowledge/``, ``scenarios/`` and ``examples/``.
"""

from __future__ import annotations

from pathlib import Path

_PKG = Path(__file__).resolve().parent


def shipped(relative: str) -> Path:
    """Absolute path of a shipped file such as ``models/reference-engine.yaml``."""
    inside = _PKG / "_shipped" / relative
    if inside.exists():
        return inside
    return _PKG.parent / relative
