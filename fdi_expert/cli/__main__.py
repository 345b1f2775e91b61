"""``python -m fdi_expert.cli``: the console script ``fdi-expert``."""

from __future__ import annotations

from .app import entry

if __name__ == "__main__":
    entry()
