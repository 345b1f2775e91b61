"""Troubleshooting: from a diagnosis to a confirmed fault, one check at a time.

A :class:`Session` holds a snapshot's evidence and the outcomes of the checks made so far; it
proposes the next best check (expected information about the fault per minute, on the
compiled network), takes its outcome as evidence, and ends when one hypothesis (a fault, a
sensor problem, or no fault) passes ``stop_at``. ``fdi-expert troubleshoot`` is this loop in
the terminal; :func:`simulate_sessions` runs it with outcomes drawn from the knowledge base's
likelihoods, to compare orders of checks.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .diagnosis import Diagnoser, Diagnosis
from .errors import InputError
from .explain import MISMATCH_AT
from .knowledge.checks import NO_FAULT_KEY
from .reasoning.checks import CheckAdvice, fault_probabilities, set_probabilities, update

STOP_AT = 0.95


@dataclass
class Step:
    check: str
    outcome: str                        # an outcome, or "skip"
    minutes: float
    engine_stopped: bool
    leading: str
    leading_probability: float

    def to_dict(self) -> dict[str, Any]:
        return {"check": self.check, "outcome": self.outcome, "minutes": self.minutes,
                "engine_stopped": self.engine_stopped, "leading": self.leading,
                "leading_probability": round(self.leading_probability, 6)}


@dataclass
class Session:
    """One troubleshooting session on one snapshot."""

    dx: Diagnoser
    snapshot: Any                       # measurements; or None with ``evidence``
    stop_at: float = STOP_AT
    observations: dict[str, str] = field(default_factory=dict)
    skipped: list[str] = field(default_factory=list)
    steps: list[Step] = field(default_factory=list)
    diagnosis: Diagnosis | None = None
    joint: np.ndarray | None = None
    evidence: dict[str, float] | None = None      # a monitor's z* at a row, instead
    time: float | str | None = None               # ... and that row's time
    whole: dict[str, float] | None = None         # ... its zw_ (assess_evidence's whole)
    whole_weight: float = 0.0                     # ... mixed in at this weight
    slope: dict[str, float] | None = None         # ... read with these membership slopes

    def __post_init__(self) -> None:
        if not 0.5 <= self.stop_at < 1.0:
            raise InputError(f"stop_at: expected a probability in [0.5, 1), got {self.stop_at}")
        if not self.dx.kb.checks:
            raise InputError(f"{self.dx.kb.path or 'knowledge base'}: no checks; add them to "
                             "the expert layer (checks:) and rebuild")
        self._refresh()

    def _refresh(self) -> None:
        if self.evidence is not None:
            self.diagnosis, self.joint = self.dx.assess_evidence(
                self.evidence, time=self.time, observations=self.observations,
                settle_at=self.stop_at, whole=self.whole, whole_weight=self.whole_weight,
                slope=self.slope)
            return
        self.diagnosis, self.joint = self.dx.assess(self.snapshot,
                                                    observations=self.observations,
                                                    settle_at=self.stop_at)

    @property
    def probabilities(self) -> dict[str, float]:
        """no_fault and every fault of the network (engine faults and sensor problems)."""
        if self.joint is None:
            return {}
        return fault_probabilities(self.dx.checks, self.joint)

    @property
    def conclusion(self) -> tuple[str, float] | None:
        """(hypothesis, probability) once one passes ``stop_at``: a fault, ``no_fault``, or
        with two faults at once the pair (``F1+F3``); confirming one of two faults is not a
        conclusion, the session goes on with the other. While the readings fit no hypothesis
        (the diagnosis' ``p_mismatch`` at :data:`~fdi_expert.explain.MISMATCH_AT` or more),
        ``no_fault`` is its prior, not a finding, and is never concluded."""
        p = set_probabilities(self.dx.checks, self.joint) if self.joint is not None else {}
        if not p:
            return None
        best = max(p, key=lambda k: p[k])
        if best == NO_FAULT_KEY and self.misfit:
            return None
        return (best, p[best]) if p[best] >= self.stop_at else None

    @property
    def misfit(self) -> bool:
        """The readings fit no hypothesis of the knowledge base (the mismatch node)."""
        d = self.diagnosis
        return d is not None and bool(np.nan_to_num(d.p_mismatch) >= MISMATCH_AT)

    @property
    def excluded(self) -> dict[str, str]:
        """The channels the diagnosis did not see (channel -> why: a validation reason, a
        sensor problem or a units mistake, or ``no reading``: not in the snapshot, or no
        evidence at the results row, where the monitor excluded it or it was not logged). A
        conclusion is about what the readings left show: with any not seen, 'no fault' clears
        the engine as far as those readings go, never those sensors (``to_dict``'s conclusion
        lists them)."""
        d = self.diagnosis
        if d is None:
            return {}
        out = dict(d.invalid)
        for ch in d.unobserved:
            out.setdefault(ch, "no reading")
        return out

    def advice(self) -> tuple[CheckAdvice, ...]:
        if self.joint is None:
            return ()
        done = (*self.observations, *self.skipped)
        ranked, _order = self.dx.advise(self.joint, done=done, settle_at=self.stop_at)
        return ranked

    @property
    def next_check(self) -> CheckAdvice | None:
        a = self.advice()
        return a[0] if a else None

    def _step(self, cid: str, outcome: str) -> None:
        c = self.dx.kb.check(cid)
        p = set_probabilities(self.dx.checks, self.joint) if self.joint is not None else {}
        best = max(p, key=lambda k: p[k]) if p else ""
        self.steps.append(Step(cid, outcome, c.minutes if outcome != "skip" else 0.0,
                               c.engine_stopped and outcome != "skip", best,
                               p.get(best, float("nan"))))

    def observe(self, cid: str, outcome: str) -> None:
        """Enter the outcome of a check (an :class:`InputError` for an unknown one)."""
        if cid in self.observations:
            raise InputError(f"{cid}: already entered ({self.observations[cid]})")
        self.observations[cid] = outcome
        try:
            self._refresh()
        except InputError:
            del self.observations[cid]
            raise
        self._step(cid, outcome)

    def skip(self, cid: str) -> None:
        """Leave a check out (cannot be done now)."""
        self.dx.kb.check(cid)
        self.skipped.append(cid)
        self._step(cid, "skip")

    @property
    def minutes(self) -> float:
        return sum(s.minutes for s in self.steps)

    def to_dict(self) -> dict[str, Any]:
        c = self.conclusion
        return {"stop_at": self.stop_at, "steps": [s.to_dict() for s in self.steps],
                "minutes": self.minutes,
                "conclusion": None if c is None else {"hypothesis": c[0],
                                                      "probability": round(c[1], 6),
                                                      **({"excluded": self.excluded}
                                                         if self.excluded else {})},
                "probabilities": {k: round(v, 6) for k, v in self.probabilities.items()},
                "diagnosis": self.diagnosis.to_dict() if self.diagnosis else None}


# -- simulated sessions ------------------------------------------------------------------------

Policy = Callable[[Diagnoser, np.ndarray, Sequence[str], np.random.Generator,
                   dict[str, Any]], str | None]


def recommended(dx: Diagnoser, joint: np.ndarray, done: Sequence[str],
                rng: np.random.Generator, memo: dict[str, Any]) -> str | None:
    """The next best check (expected information per minute)."""
    ranked, _ = dx.advise(joint, done=done)
    return ranked[0].id if ranked else None


def fixed_order(dx: Diagnoser, joint: np.ndarray, done: Sequence[str],
                rng: np.random.Generator, memo: dict[str, Any]) -> str | None:
    """The report's "check first" practice: down the first ranking of the faults (engine
    faults and sensor problems, most probable first), each fault's checks in knowledge-base
    order (a check of one variant, such as one cylinder, by its variant's probability)."""
    if "order" not in memo:
        p = fault_probabilities(dx.checks, joint)
        # each variant's probability (with two faults at once, its marginal over the pairs)
        ph = joint.reshape(len(dx.net.hypotheses), -1).sum(axis=1) @ dx.net.to_variant
        post = {vid: float(p) for vid, p in zip(dx.net.variant_ids, ph)}
        faults = sorted((f for f in p if f != "no_fault"), key=lambda f: -p[f])
        order: list[str] = []
        for f in faults:
            mine = [c for c in dx.kb.checks if c.about == "faults" and f in c.targets()]
            mine.sort(key=lambda c: -max((post.get(k, 0.0) for k in c.likelihoods
                                          if k.startswith(f + ".")), default=1.0))
            order += [c.id for c in mine if c.id not in order]
        order += [c.id for c in dx.kb.checks if c.id not in order]
        memo["order"] = order
    return next((c for c in memo["order"] if c not in done), None)


def random_order(dx: Diagnoser, joint: np.ndarray, done: Sequence[str],
                 rng: np.random.Generator, memo: dict[str, Any]) -> str | None:
    """Any check not done yet, uniformly (seeded)."""
    left = [c.id for c in dx.kb.checks if c.id not in done]
    return str(left[int(rng.integers(len(left)))]) if left else None


POLICIES: dict[str, Policy] = {"recommended": recommended, "fixed": fixed_order,
                               "random": random_order}


def simulate_session(dx: Diagnoser, joint: np.ndarray, truth: tuple[int, int],
                     policy: Policy, rng: np.random.Generator, *, stop_at: float = STOP_AT,
                     decided: Mapping[str, str] | None = None) -> dict[str, Any]:
    """One session: checks chosen by ``policy``, outcomes drawn from the likelihoods under the
    true joint state ``truth`` (hypothesis index, condition index), until the true fault
    passes ``stop_at`` or no check is left; a check in ``decided`` (check id -> outcome: what
    the engine itself would show) has that outcome instead. Returns minutes, checks and
    whether (and after which wrong conclusions) the true fault was confirmed."""
    cc = dx.checks
    K = len(dx.net.conditions)
    s_true = truth[0] * K + truth[1]
    t_true = int(np.argmax(cc.sets[s_true]))      # the set of faults present (one: the fault)
    p = np.asarray(joint, dtype=float).reshape(-1)
    # one uniform draw per check: a check gives the same outcome whatever the order it is made
    # in, so the policies are compared on the same draws
    u = rng.random(len(cc.checks))
    prng = np.random.default_rng(rng.integers(2**63))
    done: list[str] = []
    minutes, wrong = 0.0, False
    memo: dict[str, Any] = {}
    while True:
        pt = p @ cc.sets
        if pt[t_true] >= stop_at:
            return {"minutes": minutes, "checks": len(done), "confirmed": True, "wrong": wrong}
        if int(np.argmax(pt)) != t_true and pt.max() >= stop_at:
            wrong = True                  # a wrong fault passed: the engineer goes on
        cid = policy(dx, p, done, prng, memo)
        if cid is None:
            return {"minutes": minutes, "checks": len(done), "confirmed": False, "wrong": wrong}
        j = cc.index(cid)
        check = cc.checks[j]
        cdf = np.cumsum(cc.lik[j][s_true])
        o = min(int(np.searchsorted(cdf, u[j] * cdf[-1], side="right")), len(cdf) - 1)
        if decided and cid in decided and decided[cid] in check.outcomes:
            o = list(check.outcomes).index(decided[cid])
        p = update(cc, p, cid, check.outcomes[o])
        done.append(cid)
        minutes += check.minutes


def simulate_sessions(dx: Diagnoser, joints: np.ndarray, truths: Sequence[tuple[int, int]], *,
                      seed: int, stop_at: float = STOP_AT, sessions: int = 1,
                      decided: Callable[[int, int], Mapping[str, str]] | None = None
                      ) -> dict[str, dict[str, Any]]:
    """Every policy of :data:`POLICIES` on the same cases and the same outcome draws: per
    policy the mean minutes and checks of a session (until the true fault is confirmed, or
    until no check is left: a check that misses the fault is not repeated), the mean minutes of
    the confirmed sessions, the share confirmed and the share misled on the way (a wrong fault
    passed ``stop_at`` first). ``decided(case, session)`` gives the outcomes the engine itself
    decides in that session (the same for every policy), the others are drawn from the
    likelihoods."""
    out: dict[str, dict[str, Any]] = {}
    for name, policy in POLICIES.items():
        rows = []
        for i, (joint, truth) in enumerate(zip(joints, truths)):
            for r in range(sessions):
                rng = np.random.default_rng([seed, i, r])
                rows.append(simulate_session(dx, joint, truth, policy, rng, stop_at=stop_at,
                                             decided=decided(i, r) if decided else None))
        n = len(rows)
        ok = [x["minutes"] for x in rows if x["confirmed"]]
        out[name] = {"sessions": n,
                     "mean_minutes": float(np.mean([x["minutes"] for x in rows])) if n else None,
                     "mean_minutes_confirmed": float(np.mean(ok)) if ok else None,
                     "mean_checks": float(np.mean([x["checks"] for x in rows])) if n else None,
                     "confirmed": float(np.mean([x["confirmed"] for x in rows])) if n else None,
                     "misled": float(np.mean([x["wrong"] for x in rows])) if n else None}
    return out
