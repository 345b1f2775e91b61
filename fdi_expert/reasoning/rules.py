"""Fuzzy rules compiled from the knowledge base: one Mamdani rule per fault variant.

Rule of variant v:  IF c1 is d1 AND c2 is d2 AND ... THEN support_v is present (weight w_v),
with AND the minimum (scikit-fuzzy's default ``np.fmin``) and ``w_v`` the mean strength of the
variant's symptoms. The activation of the rule is ``w_v * min_k mu[c_k, d_k]``. An unobserved
channel drops out of the conjunction (``fmin`` ignores NaN); a rule whose channels are all
unobserved has activation NaN.

The compiled form is two index arrays and a weight vector, evaluated with numpy for any batch.
Tests check it against ``skfuzzy.control.ControlSystemSimulation`` built by
:func:`to_skfuzzy`, which reads the same rules from the knowledge base.

>>> from fdi_expert.knowledge.base import load_kb
>>> from fdi_expert.diagnosis import default_kb_path
>>> rules = compile_rules(load_kb(default_kb_path()))
>>> mu = np.full((1, len(rules.channels), 3), [0.0, 1.0, 0.0])   # every channel normal
>>> float(activations(rules, mu).max())
0.0
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..knowledge.base import KnowledgeBase
from .compiled import STATES


@dataclass(frozen=True, slots=True)
class CompiledRules:
    """``index`` (n_rules, max_terms) flat index channel*3 + state, -1 padding; ``weight`` (n_rules,)."""

    variants: tuple[str, ...]
    channels: tuple[str, ...]
    index: np.ndarray
    weight: np.ndarray


def compile_rules(kb: KnowledgeBase) -> CompiledRules:
    width = max(len(v.symptoms) for v in kb.variants)
    index = np.full((len(kb.variants), width), -1, dtype=np.int64)
    weight = np.zeros(len(kb.variants))
    for r, v in enumerate(kb.variants):
        for k, s in enumerate(v.symptoms):
            index[r, k] = kb.channels.index(s.channel) * 3 + STATES.index(s.direction)
        weight[r] = float(np.mean([s.strength for s in v.symptoms]))
    return CompiledRules(tuple(v.id for v in kb.variants), kb.channels, index, weight)


def activations(rules: CompiledRules, mu: np.ndarray) -> np.ndarray:
    """Rule activations, shape (n, n_rules), from memberships of shape (n, n_channels, 3)."""
    flat = np.asarray(mu, dtype=float).reshape(len(mu), -1)
    flat = np.concatenate([flat, np.full((len(mu), 1), np.nan)], axis=1)   # -1 -> NaN pad
    terms = flat[:, rules.index]                                              # (n, R, K)
    with np.errstate(invalid="ignore"):
        firing = np.fmin.reduce(terms, axis=2)
    return firing * rules.weight


def to_skfuzzy(kb: KnowledgeBase, *, universe: np.ndarray):
    """The same rules as a ``skfuzzy.control.ControlSystem`` (the oracle for tests/benchmarks).

    Each channel is an Antecedent over ``universe`` (normalised residual z) whose terms are
    built with ``skfuzzy.membership.sigmf`` exactly as :mod:`fdi_expert.reasoning.fuzzy`
    defines them; each variant a Consequent ``support_<n>`` with a term ``present``.
    Returns (control system, {variant id: consequent}).
    """
    import skfuzzy as fuzz
    from skfuzzy import control as ctrl

    b, c = kb.membership["threshold_z"], kb.membership["slope"]
    ante = {}
    for ch in kb.channels:
        a = ctrl.Antecedent(universe, ch)
        inc = fuzz.sigmf(universe, b, c)
        dec = fuzz.sigmf(-universe, b, c)
        a["decrease"], a["normal"], a["increase"] = dec, np.maximum(1.0 - inc - dec, 0.0), inc
        ante[ch] = a
    out, rules = {}, []
    support = np.linspace(0.0, 1.0, 11)
    for r, v in enumerate(kb.variants):
        cons = ctrl.Consequent(support, f"support_{r}")
        cons["present"] = fuzz.trimf(support, [0.0, 1.0, 1.0])
        cond = None
        for s in v.symptoms:
            term = ante[s.channel][s.direction]
            cond = term if cond is None else cond & term
        w = float(np.mean([s.strength for s in v.symptoms]))
        rules.append(ctrl.Rule(cond, cons["present"] % w, label=f"rule_{r}"))
        out[v.id] = cons
    return ctrl.ControlSystem(rules), out
