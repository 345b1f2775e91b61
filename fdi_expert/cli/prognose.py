"""``prognose``: how soon each trending fault of a monitor's results reaches its limit."""

from __future__ import annotations

from typing import Any

from .common import print_out, resolve


def cmd_prognose(a: Any) -> int:
    """``fdi-expert prognose``: severity trends over running hours, projected to the limits of
    the knowledge base (``interfaces.md`` §9); 0 when done."""
    from ..core.jsonout import dumps
    from ..diagnosis import default_kb_path
    from ..knowledge.base import load_kb
    from ..model import load_engine
    from ..prognosis import format_prognosis, prognose, read_history

    src = resolve(a.results)
    assert src is not None
    h = read_history(src)
    model = load_engine(resolve(a.model))
    kb = load_kb(resolve(a.kb) if a.kb is not None else default_kb_path())
    p = prognose(h, model=model, kb=kb, level=a.level)
    print_out(dumps(p, indent=2) if a.format == "json"
              else format_prognosis(p, source="<stdin>" if src == "-" else src))
    return 0
