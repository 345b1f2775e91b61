"""``evaluate``: a Monte-Carlo campaign through the full pipeline, and the comparison of two
knowledge bases (or expert layers) on it."""

from __future__ import annotations

from typing import Any

from .common import print_out, resolve, warn


def cmd_evaluate(a: Any) -> int:
    """``fdi-expert evaluate``: the campaign's report, or two knowledge bases compared on it."""
    from ..core.jsonout import dumps
    from ..evaluate import calibration_note, format_report, load_campaign, run_campaign
    from ..knowledge.base import load_kb
    from ..model import load_engine

    camp = load_campaign(resolve(a.campaign) or "")
    model = load_engine(resolve(a.model))
    note = calibration_note(camp)
    if note:
        warn(note)

    def knowledge(path: str | None, option: str) -> dict[str, Any]:
        """--kb / --compare: a knowledge base (used as it is) or an expert layer (built over
        each configuration's model)."""
        from ..core.yamlio import load_yaml
        from ..errors import KnowledgeBaseError
        from ..knowledge.base import EXPERT_KIND
        if path is None:
            return {}
        p = resolve(path)
        assert p is not None
        data = load_yaml(p, error=KnowledgeBaseError)
        if isinstance(data, dict) and data.get("kind") == EXPERT_KIND:
            return {"expert": p}          # validated when it is built over the first model
        kb = load_kb(p)
        if camp.kb_from_model and camp.identify:
            warn(f"{option} {path}: a knowledge base replaces the campaign's per-engine builds "
                 "(kb_from_model); give an expert layer to have it built over each engine's "
                 "model")
        return {"kb": kb}

    base = run_campaign(camp, model=model, **knowledge(a.kb, "--kb"))
    if a.compare is None:
        print_out(dumps(base, indent=2) if a.format == "json" else format_report(base))
        return 0
    new = run_campaign(camp, model=model, **knowledge(a.compare, "--compare"))
    if a.format == "json":
        print_out(dumps({"base": base, "compare": new}, indent=2))
    else:
        print_out(f"with {a.compare}; changes against {a.kb or 'the base knowledge base'} in "
                  "parentheses (percentage points for rates, the figure's own unit otherwise)\n"
                  + format_report(new, against=base))
    return 0
