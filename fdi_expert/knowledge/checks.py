"""Checks: what the engineer can do on the engine to confirm or clear a fault.

A check is knowledge, written by knowledge editors in the expert layer (``checks:``) and
copied into the built knowledge base: an id, a name, the procedure, its cost (minutes of work
and whether the engine must stop), its outcomes, and the probability of each outcome under each
hypothesis, with provenance::

    checks:
      - id: leak_inspection
        name: leak inspection along the fuel lines
        procedure: Walk the low- and high-pressure lines ...
        cost: {minutes: 20, engine_stopped: false}
        outcomes: [found, not_found]
        likelihoods:
          F6: {found: 0.85, not_found: 0.15}
          default: {found: 0.03, not_found: 0.97}
        provenance: {source: expert, author: ..., date: 2026-12-13, reason: ...}

A ``likelihoods`` key is a variant id (``F1.cyl3.increase``), a fault id (all its variants),
``no_fault``, or ``default`` (every hypothesis not named); the most specific key applies. A
check informs either about the faults and sensor problems (the network's hypothesis node) or
about the operating conditions (``C1`` and its variants), not both. Each row gives every
outcome a probability and sums to 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..core.validate import Node

NO_FAULT_KEY = "no_fault"
DEFAULT_KEY = "default"
_CHECK = {"id", "name", "procedure", "cost", "outcomes", "likelihoods", "provenance"}
_COST = {"minutes", "engine_stopped"}


@dataclass(frozen=True, slots=True)
class Check:
    id: str
    name: str
    procedure: str
    minutes: float
    engine_stopped: bool
    outcomes: tuple[str, ...]
    likelihoods: dict[str, tuple[float, ...]]   # key -> P(outcome) in ``outcomes`` order
    about: str = "faults"                       # faults | conditions
    provenance: dict[str, Any] = field(default_factory=dict)

    def likelihood(self, variant: str, fault: str) -> tuple[float, ...] | None:
        """P(outcomes | a hypothesis): the row of its variant id, else of its fault id, else
        ``default`` (``variant`` and ``fault`` are ``no_fault`` for the no-fault state)."""
        for key in (variant, fault, DEFAULT_KEY):
            if key in self.likelihoods:
                return self.likelihoods[key]
        return None

    def targets(self) -> tuple[str, ...]:
        """The fault (or condition) ids the check's likelihoods name: what it looks for."""
        return tuple(dict.fromkeys(k.split(".")[0] for k in self.likelihoods
                                   if k not in (DEFAULT_KEY, NO_FAULT_KEY)))

    def to_dict(self) -> dict[str, Any]:
        return {"id": self.id, "name": self.name, "procedure": self.procedure,
                "cost": {"minutes": self.minutes, "engine_stopped": self.engine_stopped},
                "outcomes": list(self.outcomes)}


def read_checks(root: Node, *, fault_ids: dict[str, str], variant_ids: dict[str, str],
                complete: bool) -> tuple[Check, ...]:
    """The ``checks`` list of a knowledge base or an expert layer.

    ``fault_ids`` maps every known fault id to its kind, ``variant_ids`` every known variant id
    to its fault. ``complete`` (a built knowledge base): every hypothesis must get a likelihood
    row (through its variant, its fault or ``default``).
    """
    from .base import check_unique, read_provenance
    items = root.list("checks", default=[])
    check_unique(items, "check")
    out = []
    for c in items:
        c.mapping(_CHECK, required=tuple(sorted(_CHECK)))
        cid = c.text("id")
        cost = c.child("cost").mapping(_COST, required=("minutes", "engine_stopped"))
        minutes = cost.number("minutes", lo=0.0, positive=True, hi=100_000.0)
        stopped = cost.flag("engine_stopped")
        outs_n = c.list("outcomes", min_items=2)
        outcomes = tuple(o.text() for o in outs_n)
        for k, o in enumerate(outcomes):
            if o in outcomes[:k]:
                raise outs_n[k].fail(f"outcome '{o}' is listed twice")
            if o in ("skip", "quit", "?") or "=" in o or "," in o:
                raise outs_n[k].fail(f"'{o}' cannot be an outcome (reserved, or contains '=' "
                                     "or ',')")
        lik = c.child("likelihoods").mapping()
        if not lik.value:
            raise lik.fail("expected a row of outcome probabilities per hypothesis, e.g. "
                           "F6: {found: 0.85, not_found: 0.15} and default: {...}")
        rows: dict[str, tuple[float, ...]] = {}
        kinds = set()
        for key, row in lik.items():
            if key in (DEFAULT_KEY, NO_FAULT_KEY):
                pass
            elif key in fault_ids:
                kinds.add("conditions" if fault_ids[key] == "condition" else "faults")
            elif key in variant_ids:
                kinds.add("conditions" if fault_ids.get(variant_ids[key]) == "condition"
                          else "faults")
            else:
                raise lik.fail(f"unknown hypothesis '{key}'; expected a fault id "
                               f"({', '.join(sorted(fault_ids))}), a variant id, "
                               f"'{NO_FAULT_KEY}' or '{DEFAULT_KEY}'", key)
            row.mapping(outcomes, required=outcomes)
            probs = tuple(row.number(o, lo=0.0, hi=1.0) for o in outcomes)
            if abs(sum(probs) - 1.0) > 1e-6:
                raise row.fail(f"outcome probabilities sum to {sum(probs):g}; expected 1")
            rows[key] = probs
        if len(kinds) > 1:
            raise lik.fail("a check informs about the faults or about the operating conditions, "
                           "not both; split it into two checks")
        about = kinds.pop() if kinds else "faults"
        if about == "conditions" and NO_FAULT_KEY in rows:
            raise lik.fail(f"'{NO_FAULT_KEY}' is a state of the faults; a check of the "
                           f"conditions uses '{DEFAULT_KEY}' for unchanged conditions",
                           NO_FAULT_KEY)
        check = Check(cid, c.text("name"), c.text("procedure"), minutes, stopped, outcomes, rows,
                      about, read_provenance(c))
        if complete and DEFAULT_KEY not in rows:
            kind_ok = (lambda k: k == "condition") if about == "conditions" else \
                (lambda k: k != "condition")
            states = ([] if about == "conditions" else [(NO_FAULT_KEY, NO_FAULT_KEY)]) + \
                [(v, f) for v, f in variant_ids.items() if kind_ok(fault_ids[f])]
            if about == "conditions":
                states.append((DEFAULT_KEY, DEFAULT_KEY))
            for v, f in states:
                if check.likelihood(v, f) is None:
                    which = f"'{v}'" if v == f else f"'{v}' (nor for its fault '{f}')"
                    raise lik.fail(f"no likelihood for hypothesis {which}; add "
                                   f"'{DEFAULT_KEY}' for every hypothesis not named")
        out.append(check)
    return tuple(out)
