"""Checks on the compiled network: their outcomes as evidence, and the next best check.

Each check of the knowledge base (:mod:`fdi_expert.knowledge.checks`) becomes a matrix
``L[j]`` of shape (n_H * n_C, n_outcomes): P(outcome | joint state), a child of the hypothesis
node H (or of the conditions node C). Entering an outcome multiplies the joint posterior by
its column (:func:`log_evidence` adds its log to the prior); checks are conditionally
independent given the state, as in the pgmpy network with one node per check
(:func:`fdi_expert.reasoning.network.to_pgmpy` with ``checks``).

The next best check (:func:`rank_checks`) is the one with the largest expected reduction of
the entropy of the fault (no fault, each engine fault, each sensor problem: the fault of H,
whatever the variant; with two faults at once, the set of faults present, so that a check that
confirms one of two faults gains what it tells about the pair) per minute of work:

    gain(j) = H(F) - sum_o P(o) H(F | o),    P(o) = sum_s p(s) L[j][s, o]

with ``p`` the current joint posterior. Under two faults a check's outcome has the row of the
one of them it looks for (:func:`state_likelihood`). Beside it, the order of Heckerman, Breese
and Rommelse (1995) for a single fault with checks that each look for one fault: by p/c, the
probability of the faults a check looks for over its cost (:func:`check_order`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..knowledge.checks import NO_FAULT_KEY, Check
from .compiled import NO_FAULT, CompiledNetwork

SETTLE_AT = 0.95         # a check "settles it" when an outcome leaves one fault above this


@dataclass(frozen=True, slots=True)
class CompiledChecks:
    checks: tuple[Check, ...]
    lik: tuple[np.ndarray, ...]          # per check (n_H * n_C, n_outcomes)
    target_ids: tuple[str, ...]          # "no_fault", then the faults of H
    target: np.ndarray                   # (n_H * n_C, n_targets) 0/1: joint state -> faults
    set_ids: tuple[str, ...] = ()        # the sets of faults present ("F1+F3"), no_fault first
    sets: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))   # joint state -> set

    def index(self, cid: str) -> int:
        for j, c in enumerate(self.checks):
            if c.id == cid:
                return j
        raise KeyError(cid)


def compile_checks(checks: tuple[Check, ...], net: CompiledNetwork) -> CompiledChecks:
    """The checks of a knowledge base (validated: every state has a row) on its network."""
    H, K = len(net.hypotheses), len(net.conditions)
    lik = []
    for c in checks:
        if c.about == "conditions":
            per = np.array([c.likelihood(net.conditions[k], net.condition_of[k])
                            for k in range(K)])
            L = np.repeat(per[None, :, :], H, axis=0)               # (H, K, n_out)
        else:
            per = np.array([state_likelihood(c, net.members[h] if net.members else
                                             ((net.fault_of[h], net.hypotheses[h]),))
                            if h else c.likelihood(NO_FAULT_KEY, NO_FAULT_KEY)
                            for h in range(H)])
            L = np.repeat(per[:, None, :], K, axis=1)               # (H, K, n_out)
        lik.append(L.reshape(H * K, len(c.outcomes)))
    targets = (NO_FAULT,) + net.faults
    T = np.zeros((H, len(targets)))
    T[0, 0] = 1.0
    T[1:, 1:] = net.to_fault[1:]
    # the entropy is that of the set of faults present (one fault at a time: the fault itself)
    sets = list(dict.fromkeys(net.fault_of))
    S = np.zeros((H, len(sets)))
    S[np.arange(H), [sets.index(f) for f in net.fault_of]] = 1.0
    return CompiledChecks(tuple(checks), tuple(lik), targets, np.repeat(T, K, axis=0),
                          tuple(sets), np.repeat(S, K, axis=0))


def state_likelihood(check: Check, members: tuple[tuple[str, str], ...]
                     ) -> tuple[float, ...] | None:
    """P(outcomes | the faults present), ``members`` (fault id, variant id) each: one fault's
    row of the check; with two, the row of the one the check looks for, that is the row
    farthest (in total variation) from the no-fault row, the first on a tie (None where the
    check has no row for a fault: a base not validated as complete)."""
    rows = [check.likelihood(vid, fid) for fid, vid in members]
    if len(rows) == 1 or any(r is None for r in rows):
        return rows[0] if len(rows) == 1 else None
    base = np.asarray(check.likelihood(NO_FAULT_KEY, NO_FAULT_KEY), dtype=float)
    far = [float(np.abs(np.asarray(r, dtype=float) - base).sum()) for r in rows]
    return rows[int(np.argmax(far))]


def parse_observation(text: str, *, where: str = "--observe") -> tuple[str, str]:
    """``ID=OUTCOME`` -> (id, outcome)."""
    cid, sep, outcome = str(text).partition("=")
    if not sep or not cid.strip() or not outcome.strip():
        raise InputError(f"{where}: {text!r} is not CHECK=OUTCOME (e.g. leak_inspection=found)")
    return cid.strip(), outcome.strip()


def log_evidence(cc: CompiledChecks, observations: Mapping[str, str] | None,
                 *, where: str = "observations") -> np.ndarray | None:
    """The log-likelihood of the observed outcomes per joint state, shape (n_H * n_C,), or
    None when nothing was observed. An unknown check or outcome is an :class:`InputError`
    naming the known ones."""
    if not observations:
        return None
    total = np.zeros(cc.target.shape[0])
    for cid, outcome in observations.items():
        try:
            j = cc.index(cid)
        except KeyError:
            known = ", ".join(c.id for c in cc.checks) or "none in this knowledge base"
            raise InputError(f"{where}: unknown check {cid!r}; known: {known}") from None
        check = cc.checks[j]
        # answers match outcomes in any case (NOT_FOUND is not_found)
        outcome = {o.lower(): o for o in check.outcomes}.get(str(outcome).lower(), outcome)
        if outcome not in check.outcomes:
            raise InputError(f"{where}: {cid}: unknown outcome {outcome!r}; expected one of "
                             f"{', '.join(check.outcomes)}")
        col = cc.lik[j][:, check.outcomes.index(outcome)]
        with np.errstate(divide="ignore"):
            total += np.log(col)
    if not np.isfinite(total).any():
        raise InputError(f"{where}: these outcomes together are impossible under every "
                         "hypothesis of the knowledge base (a likelihood of 0 each)")
    return total


@dataclass(frozen=True, slots=True)
class OutcomeAdvice:
    outcome: str
    probability: float                  # predictive probability of the outcome
    leading: str                        # the most probable fault, or set of faults ("F1+F3"),
                                        # or no_fault, after it
    leading_probability: float

    def to_dict(self) -> dict[str, object]:
        return {"outcome": self.outcome, "probability": round(self.probability, 6),
                "leading": self.leading,
                "leading_probability": round(self.leading_probability, 6)}


@dataclass(frozen=True, slots=True)
class CheckAdvice:
    check: Check
    expected_gain_bits: float
    gain_per_minute: float
    p_settles: float                    # P(an outcome leaves one fault above ``settle_at``)
    outcomes: tuple[OutcomeAdvice, ...]
    p_targets: float                    # probability of the faults the check looks for

    @property
    def id(self) -> str:
        return self.check.id

    def to_dict(self) -> dict[str, object]:
        c = self.check
        return {"id": c.id, "name": c.name, "procedure": c.procedure,
                "cost": {"minutes": c.minutes, "engine_stopped": c.engine_stopped},
                "looks_for": list(c.targets()),
                "expected_gain_bits": round(self.expected_gain_bits, 6),
                "gain_per_minute": round(self.gain_per_minute, 8),
                "p_settles": round(self.p_settles, 6),
                "outcomes": [o.to_dict() for o in self.outcomes]}


def _entropy(p: np.ndarray) -> np.ndarray:
    """Entropy in bits along the last axis."""
    q = np.clip(p, 1e-300, 1.0)
    return -np.sum(np.where(p > 0, p * np.log2(q), 0.0), axis=-1)


def rank_checks(cc: CompiledChecks, joint: np.ndarray, *, exclude: Iterable[str] = (),
                settle_at: float = SETTLE_AT) -> list[CheckAdvice]:
    """The checks not yet done, best first: expected entropy reduction of the fault per
    minute (ties: the cheaper, then by id). ``joint`` is the current joint posterior over
    (H, C), flattened, summing to 1."""
    p = np.asarray(joint, dtype=float).reshape(-1)
    p = p / p.sum()
    ps = p @ cc.sets
    h0 = float(_entropy(ps))
    done = set(exclude)
    out = []
    for j, c in enumerate(cc.checks):
        if c.id in done:
            continue
        L = cc.lik[j]
        po = p @ L                                        # (n_out,)
        pl = (p[:, None] * L).T
        post = pl @ cc.target                             # (n_out, n_targets), unnormalised
        pset = pl @ cc.sets
        with np.errstate(invalid="ignore", divide="ignore"):
            post = np.where(po[:, None] > 0, post / po[:, None], 0.0)
            pset = np.where(po[:, None] > 0, pset / po[:, None], 0.0)
        gain = max(0.0, h0 - float(np.sum(po * _entropy(pset))))
        # what an outcome leaves in front: the set of faults present (one fault at a time,
        # the fault; with two at once "F1+F3", or one of them alone)
        top = np.argmax(pset, axis=1)
        lead = pset[np.arange(len(po)), top]
        settles = float(np.sum(po[lead >= settle_at]))
        targets = set(c.targets())
        if c.about == "conditions":
            p_t = float("nan")
        else:
            # P(any fault it looks for is present): by the sets of faults (with one fault at a
            # time, the sum of their probabilities)
            p_t = float(sum(ps[k] for k, t in enumerate(cc.set_ids)
                            if targets.intersection(t.split("+"))))
        outs = tuple(OutcomeAdvice(o, float(po[i]), cc.set_ids[int(top[i])], float(lead[i]))
                     for i, o in enumerate(c.outcomes))
        out.append(CheckAdvice(c, gain, gain / c.minutes, settles, outs, p_t))
    out.sort(key=lambda a: (-round(a.gain_per_minute, 12), a.check.minutes, a.check.id))
    return out


def check_order(advice: list[CheckAdvice]) -> list[dict[str, object]]:
    """Heckerman's order for a single fault: checks by p/c, the probability of the faults each
    looks for over its minutes (checks of the operating conditions are left out)."""
    rows = [a for a in advice if math.isfinite(a.p_targets)]
    rows.sort(key=lambda a: (-a.p_targets / a.check.minutes, a.check.id))
    return [{"id": a.id, "looks_for": list(a.check.targets()),
             "p": round(a.p_targets, 6), "minutes": a.check.minutes,
             "p_over_c": round(a.p_targets / a.check.minutes, 8)} for a in rows]


def fault_probabilities(cc: CompiledChecks, joint: np.ndarray) -> dict[str, float]:
    """The fault marginal (``no_fault`` and every fault of H) of a joint posterior."""
    p = np.asarray(joint, dtype=float).reshape(-1)
    pt = (p / p.sum()) @ cc.target
    return {t: float(pt[k]) for k, t in enumerate(cc.target_ids)}


def set_probabilities(cc: CompiledChecks, joint: np.ndarray) -> dict[str, float]:
    """The probability of each set of faults present (``no_fault``, ``F3``, ``F1+F3``, ...)
    of a joint posterior; with one fault at a time, :func:`fault_probabilities`."""
    p = np.asarray(joint, dtype=float).reshape(-1)
    ps = (p / p.sum()) @ cc.sets
    return {t: float(ps[k]) for k, t in enumerate(cc.set_ids)}


def update(cc: CompiledChecks, joint: np.ndarray, cid: str, outcome: str) -> np.ndarray:
    """The joint posterior after one outcome (Bayes' rule with the check's column)."""
    ev = log_evidence(cc, {cid: outcome})
    assert ev is not None
    p = np.asarray(joint, dtype=float).reshape(-1) * np.exp(ev)
    s = p.sum()
    if not s > 0:
        raise InputError(f"{cid}={outcome}: impossible given the evidence so far")
    return p / s
