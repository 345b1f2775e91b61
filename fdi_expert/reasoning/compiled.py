"""The compiled inference engine: the knowledge base's network as numpy arrays.

Network: a hypothesis node H whose states are "no fault" and every variant of the engine
faults and sensor problems (single-fault assumption, as the paper's); a conditions node C whose
states are "none" and every variant of the knowledge base's operating-condition hypotheses
(warmer or colder intake air), independent of H: a change of conditions can come with a fault;
one child per symptom channel with states decrease / normal / increase.

Each child's CPD is a noisy-OR with a leak. For a variant whose signature moves channel c in
direction d with strength s, and the channel's false-alarm rate a,

    P(c = d | H)        = 1 - (1 - s)(1 - a)
    P(c = not d | H)    = a (1 - s)
    P(c = normal | H)   = the rest

and for a variant that does not touch c (and for "no fault") P(increase) = P(decrease) = a.
A condition that moves c with strength s_c combines with the hypothesis' own symptom as two
independent causes. In the same direction, P(c = d) = 1 - (1 - s)(1 - s_c)(1 - a) and
P(c = not d) = a (1 - s)(1 - s_c). In opposite directions d_h (the hypothesis') and d_c (the
condition's), with k = :data:`CANCEL_SHARE` (1/3),
P(c = d_h) = s (1 - s_c) + s s_c (1 - k) / 2 + a (1 - s)(1 - s_c),
P(c = d_c) = s_c (1 - s) + s s_c (1 - k) / 2 + a (1 - s)(1 - s_c),
and normal the rest: each shows when the other does not, and when both do they cancel in a
share k of the cases and otherwise show one direction or the other as often. Two effects of
their own sizes rarely sum to nothing: with k = 1 (the old rule) a condition that would cancel
a fault's symptom "explained" every channel where the noise hid that symptom.
Fuzzy memberships enter as virtual (soft) evidence: the likelihood of channel c given (H, C) is
sum_s P(c = s | H, C) mu_c(s). An unobserved channel contributes a likelihood of 1. The engine
enumerates the joint states (H, C) and sums them out: :func:`posterior` gives the joint, (n,
n_H, n_C).

Model mismatch. A third root node M (``fits``, ``mismatch``; prior ``network.mismatch_prior``
of the knowledge base, 0.001 by default) is a parent of every channel: under ``mismatch`` the
readings come from something the knowledge base does not describe (a model that does not fit
the engine there, two faults in a network of one, a fault it does not hold), and each channel
deviates whatever H and C: decrease and increase with probability 0.45 each, normal 0.1
(:data:`MISMATCH_ROW`). So

    P(M = mismatch | e) = w = m Z1 / (m Z1 + (1 - m) Z0),

with Z0 = P(e | fits) the network's own evidence and Z1 = P(e | mismatch), the product over
the observed channels of their memberships weighed by MISMATCH_ROW (times the checks'
outcomes averaged over the prior); and the posterior of (H, C) is (1 - w) times the network's
plus w times the prior (updated by the checks' outcomes alone). Where a hypothesis explains the
readings, Z0 is many orders above Z1 and nothing changes (a healthy row: w below 10^-8, each
channel read normal weighs 10 to 1 against M); where most channels deviate in directions no
hypothesis gives together, w takes the posterior, the faults fall back towards their priors
instead of being pinned at 0 or 1, and the outcome of a check still moves them (issue #20). A
uniform row (1/3 each) took the posterior from two faults in a network of one too often
(docs/knowledge-and-model.md). pgmpy's network (:mod:`.network`) has the node M too.
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass, field

import numpy as np

from ..knowledge.base import KnowledgeBase, Variant

STATES = ("decrease", "normal", "increase")
CANCEL_SHARE = 1.0 / 3.0      # two opposite effects that both show cancel this often
MISMATCH_ROW = (0.45, 0.10, 0.45)   # P(decrease, normal, increase) of a channel under M = mismatch
CHUNK = 8192                  # rows per block: bounded temporaries, cache-friendly
NO_FAULT = "no_fault"
NO_CONDITION = "none"


@dataclass(frozen=True, slots=True)
class CompiledNetwork:
    """Arrays of the network. ``cpt`` has shape (n_H, n_channels, 3) (conditions "none"),
    ``joint_cpt`` (n_H, n_C, n_channels, 3)."""

    hypotheses: tuple[str, ...]         # NO_FAULT, then variant ids of engine and sensor faults
    fault_of: tuple[str, ...]           # fault id of each hypothesis (NO_FAULT for the first)
    conditions: tuple[str, ...]         # NO_CONDITION, then condition variant ids
    condition_of: tuple[str, ...]       # condition id of each state (NO_CONDITION first)
    channels: tuple[str, ...]
    prior: np.ndarray                   # (n_H,)
    condition_prior: np.ndarray         # (n_C,)
    cpt: np.ndarray                     # (n_H, n_channels, 3)
    joint_cpt: np.ndarray               # (n_H, n_C, n_channels, 3)
    conditioned: tuple[str, ...]        # channels some condition moves (their CPD has C too)
    faults: tuple[str, ...]             # fault ids of H in KB order
    condition_faults: tuple[str, ...]   # condition ids in KB order
    rows: np.ndarray                    # (n_rows, n_channels*3): the distinct CPT rows, flattened
    scatter: np.ndarray                 # (n_rows, n_H * n_C): which joint states use each row
    log_prior: np.ndarray               # (n_H * n_C,)
    to_fault: np.ndarray                # (n_H, n_faults) 0/1: hypothesis -> fault
    to_condition: np.ndarray            # (n_C, n_condition_faults) 0/1
    marginal: np.ndarray                # (n_H * n_C, n_H + n_C) 0/1: joint state -> H, C
    row_spans: tuple[tuple[int, int], ...] = ()   # per channel: its rows of ``rows``
    max_faults: int = 1                 # engine faults at once (2: pairs are states of H)
    members: tuple[tuple[tuple[str, str], ...], ...] = ()   # per state: (fault, variant) present
    variant_ids: tuple[str, ...] = ()   # every variant of the faults of H, in KB order
    to_variant: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))  # (n_H, n_var)
    # per variant of ``variant_ids`` and per condition state: channel index -> (state, strength)
    variant_causes: tuple[dict[int, tuple[int, float]], ...] = ()
    condition_causes: tuple[dict[int, tuple[int, float]], ...] = ()
    fault_kinds: tuple[str, ...] = ()   # the kind (engine, sensor) of each fault of ``faults``
    mismatch_prior: float = 0.0         # P(M = mismatch): no hypothesis describes the readings
    # derived: ``rows`` transposed and contiguous (one likelihood product for all channels)
    rows_t: np.ndarray = field(init=False, repr=False, compare=False)
    # derived: joint state -> [no fault (healthy), each fault of H, each condition, total]
    fused: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "rows_t", np.ascontiguousarray(self.rows.T))
        H, K = len(self.hypotheses), len(self.conditions)
        healthy = np.zeros((H, 1))
        healthy[0] = 1.0
        cols = [np.kron(np.hstack([healthy, self.to_fault]), np.ones((K, 1))),
                np.kron(np.ones((H, 1)), self.to_condition), np.ones((H * K, 1))]
        object.__setattr__(self, "fused", np.ascontiguousarray(np.hstack(cols)))

    @property
    def variants(self) -> tuple[str, ...]:
        return self.hypotheses


def _signature(v: Variant, chans: tuple[str, ...]) -> dict[int, tuple[int, float]]:
    out = {}
    for s in v.symptoms:
        out[chans.index(s.channel)] = (2 if s.direction == "increase" else 0, s.strength)
    return out


@dataclass(frozen=True, slots=True)
class _Hypothesis:
    id: str                                  # a variant id, or "id+id" for two faults
    fault: str                               # its fault id, or "F1+F3"
    members: tuple[tuple[str, str], ...]     # (fault id, variant id) of each fault present
    prior: float
    signature: tuple[dict[int, tuple[int, float]], ...]   # each member's


def _hypotheses(kb: KnowledgeBase, hyp_faults: list, chans: tuple[str, ...],
                max_faults: int) -> list[_Hypothesis]:
    """The states of H: no fault, every single variant (engine faults and sensor problems),
    and with ``max_faults`` 2 every pair of variants of two different engine faults.

    With one fault at a time, P(no fault) = 1 - sum of the priors and P(variant) = prior x
    weight, as the paper's single-fault network. With pairs, every fault is a node of its own,
    present with its prior independently of the others (pgmpy's network,
    :func:`fdi_expert.reasoning.network.to_pgmpy`), restricted to at most two engine faults and
    to a sensor problem coming alone: P(state) is the product of each fault's probability
    (prior x weight present, 1 - prior absent), renormalised over those states, so that two
    faults are rarer than one by about a fault's prior."""
    sig = {v.id: _signature(v, chans) for f in hyp_faults for v in f.variants}
    out = [_Hypothesis(NO_FAULT, NO_FAULT, (), 1.0, ())]
    if max_faults <= 1:
        out[0] = _Hypothesis(NO_FAULT, NO_FAULT, (), 1.0 - sum(f.prior for f in hyp_faults), ())
        out += [_Hypothesis(v.id, f.id, ((f.id, v.id),), f.prior * v.weight, (sig[v.id],))
                for f in hyp_faults for v in f.variants]
        return out
    absent = {f.id: 1.0 - f.prior for f in hyp_faults}
    none = float(np.prod(list(absent.values())))
    out[0] = _Hypothesis(NO_FAULT, NO_FAULT, (), none, ())
    for f in hyp_faults:
        for v in f.variants:
            out.append(_Hypothesis(v.id, f.id, ((f.id, v.id),),
                                   none / absent[f.id] * f.prior * v.weight, (sig[v.id],)))
    engine = [f for f in hyp_faults if f.kind == "engine"]
    for i, f in enumerate(engine):
        for g in engine[i + 1:]:
            both = none / absent[f.id] / absent[g.id] * f.prior * g.prior
            for v in f.variants:
                for w in g.variants:
                    out.append(_Hypothesis(f"{v.id}+{w.id}", f"{f.id}+{g.id}",
                                           ((f.id, v.id), (g.id, w.id)),
                                           both * v.weight * w.weight, (sig[v.id], sig[w.id])))
    total = sum(h.prior for h in out)
    return [dataclasses.replace(h, prior=h.prior / total) for h in out]


def compile_network(kb: KnowledgeBase, max_faults: int | None = None) -> CompiledNetwork:
    """The knowledge base's network as arrays; ``max_faults`` (default: the knowledge base's
    ``network.max_faults``) engine faults at once."""
    from ..knowledge.base import MAX_FAULTS
    chans = kb.channels
    C = len(chans)
    m = kb.max_faults if max_faults is None else int(max_faults)
    if not 1 <= m <= MAX_FAULTS:
        raise ValueError(f"max_faults: expected 1 to {MAX_FAULTS}, got {max_faults!r}")
    hyp_faults = [f for f in kb.faults if f.kind != "condition"]
    cond_faults = [f for f in kb.faults if f.kind == "condition"]
    states = _hypotheses(kb, hyp_faults, chans, m)
    hyps = [h.id for h in states]
    fault_of = [h.fault for h in states]
    conds = [NO_CONDITION] + [v.id for f in cond_faults for v in f.variants]
    cond_of = [NO_CONDITION] + [f.id for f in cond_faults for _v in f.variants]
    prior = [h.prior for h in states]
    cprior = [1.0 - sum(f.prior for f in cond_faults)]
    for f in cond_faults:
        cprior += [f.prior * v.weight for v in f.variants]
    a = np.array([kb.false_alarm[ch] for ch in chans])
    H, K = len(hyps), len(conds)
    c_sig: list[dict[int, tuple[int, float]]] = [{}] + [_signature(v, chans) for f in cond_faults
                                                        for v in f.variants]
    joint = np.zeros((H, K, C, 3))
    for h, st in enumerate(states):
        for k in range(K):
            for c in range(C):
                causes = [sg[c] for sg in st.signature if c in sg]
                joint[h, k, c] = _cpd_row(causes, c_sig[k].get(c), a[c])
    cpt = joint[:, 0].copy()
    conditioned = tuple(ch for c, ch in enumerate(chans) if any(c in sig for sig in c_sig))
    faults = tuple(f.id for f in hyp_faults)
    cond_ids = tuple(f.id for f in cond_faults)
    # Each channel's CPT has few distinct rows (most joint states leave a channel at its leak):
    # the likelihood is evaluated once per distinct row and scattered to the joint states.
    flat = joint.reshape(H * K, C, 3)
    rows: list[np.ndarray] = []
    scatter: list[np.ndarray] = []
    spans: list[tuple[int, int]] = []
    for c in range(C):
        uniq, inv = np.unique(flat[:, c, :], axis=0, return_inverse=True)
        spans.append((len(rows), len(rows) + len(uniq)))
        for u in range(len(uniq)):
            r = np.zeros(C * 3)
            r[3 * c:3 * c + 3] = uniq[u]
            rows.append(r)
            scatter.append((inv.reshape(-1) == u).astype(float))
    variant_ids = tuple(v.id for f in hyp_faults for v in f.variants)
    to_fault = np.zeros((H, len(faults)))
    to_variant = np.zeros((H, len(variant_ids)))
    for h, st in enumerate(states):
        for fid, vid in st.members:
            to_fault[h, faults.index(fid)] = 1.0
            to_variant[h, variant_ids.index(vid)] = 1.0
    to_cond = np.zeros((K, len(cond_ids)))
    for k in range(1, K):
        to_cond[k, cond_ids.index(cond_of[k])] = 1.0
    prior_a, cprior_a = np.array(prior), np.array(cprior)
    log_joint = (np.log(prior_a)[:, None] + np.log(cprior_a)[None, :]).reshape(-1)
    marginal = np.concatenate([np.kron(np.eye(H), np.ones((K, 1))),      # joint -> its H
                               np.kron(np.ones((H, 1)), np.eye(K))], axis=1)  # ... its C
    return CompiledNetwork(tuple(hyps), tuple(fault_of), tuple(conds), tuple(cond_of), chans,
                           prior_a, cprior_a, cpt, joint, conditioned, faults, cond_ids,
                           np.array(rows), np.array(scatter), log_joint, to_fault, to_cond,
                           marginal, tuple(spans), m, tuple(h.members for h in states),
                           variant_ids, to_variant,
                           tuple(_signature(v, chans) for f in hyp_faults for v in f.variants),
                           tuple(c_sig), tuple(f.kind for f in hyp_faults),
                           float(kb.mismatch_prior))


def _cpd_row(hyp: list[tuple[int, float]], k: tuple[int, float] | None,
             a: float) -> np.ndarray:
    """P(decrease, normal, increase) of one channel given the symptoms on it of the faults of a
    hypothesis (``hyp``, (state index, strength) each) and of a condition (``k`` or None),
    leak ``a``. Each cause shows independently with its strength; when none shows, the leak
    does; when those that show agree, the channel moves their way; when they disagree, they
    cancel in a share :data:`CANCEL_SHARE` of the cases and otherwise show one direction or
    the other as often."""
    row = np.array([a, 0.0, a])
    causes = [*hyp, *([k] if k is not None else [])]
    if len(causes) == 1 or (len(causes) == 2 and causes[0][0] == causes[1][0]):
        d = causes[0][0]
        o = 2 - d
        miss = float(np.prod([1.0 - s for _d, s in causes]))
        row[d] = 1.0 - miss * (1.0 - a)
        row[o] = a * miss
    elif len(causes) == 2:                       # opposite directions
        (dh, sh), (dk, sk) = causes
        none = (1.0 - sh) * (1.0 - sk)
        both = sh * sk * (1.0 - CANCEL_SHARE) / 2.0     # both show and do not cancel
        row[dh] = sh * (1.0 - sk) + both + a * none
        row[dk] = sk * (1.0 - sh) + both + a * none
    elif causes:                                 # three or more: every subset that shows
        row[:] = 0.0
        for shown in itertools.product((False, True), repeat=len(causes)):
            p = float(np.prod([s if on else 1.0 - s for on, (_d, s) in zip(shown, causes)]))
            dirs = {d for on, (d, _s) in zip(shown, causes) if on}
            if not dirs:
                row += p * np.array([a, 1.0 - 2.0 * a, a])
            elif len(dirs) == 1:
                row[dirs.pop()] += p
            else:
                row[1] += p * CANCEL_SHARE
                row[0] += p * (1.0 - CANCEL_SHARE) / 2.0
                row[2] += p * (1.0 - CANCEL_SHARE) / 2.0
        return row
    row[1] = 1.0 - row[0] - row[2]
    return row


# logp below this (log of the smallest normal float is about -708) would underflow in exp
UNDERFLOW_LOG = -700.0


def _scaled_joint(net: CompiledNetwork, m: np.ndarray, extra_log: np.ndarray | None = None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(P(h, k, evidence) with the mismatch node M summed out, shifted per row where it would
    underflow, (n, n_H * n_C): the joint posterior up to a factor per row; P(M = mismatch |
    evidence) (n,), zeros without the node; the network's own joint P(h, k, evidence, fits)
    up to the same factor, for its most probable state (the same array without the node)).
    ``m`` is (n, n_channels * 3) memberships, NaN where unobserved; ``extra_log``
    (n_H * n_C,) is added to the log prior (the outcomes of checks)."""
    # an unobserved channel gets memberships (1, 1, 1): its likelihood is 1 for every state
    m = np.where(np.isnan(m), 1.0, m)
    # the likelihood of each distinct CPT row (a row touches one channel's three memberships)
    lik = m @ net.rows_t
    if lik.size and lik.min() <= 1e-300:     # a zero probability met a zero membership
        np.maximum(lik, 1e-300, out=lik)
    np.log(lik, out=lik)
    logp = lik @ net.scatter
    lq = net.log_prior if extra_log is None else net.log_prior + extra_log
    logp += lq
    n = logp.shape[0]
    pm = net.mismatch_prior
    if pm <= 0.0 or n == 0:
        # log P <= 0 (memberships and rows sum to 1): exp only underflows far below; only the
        # rows that reach there are shifted by their maximum (a row's values do not depend on
        # the others in its block, so a stream and a batch give the same bits)
        if logp.size and logp.min() < UNDERFLOW_LOG:
            low = np.flatnonzero(logp.min(axis=1) < UNDERFLOW_LOG)
            logp[low] -= logp[low].max(axis=1, keepdims=True)
        np.exp(logp, out=logp)
        return logp, np.zeros(n), logp
    # under M = mismatch each observed channel reads MISMATCH_ROW whatever the joint state:
    # log P(h, k, e, mismatch) = log pm + log P(h, k) (+ checks) + lu; an unobserved
    # channel's memberships (1, 1, 1) give it 1, as in the network's own rows
    u = m.reshape(n, -1, 3) @ np.asarray(MISMATCH_ROW)
    lu = np.log(np.maximum(u, 1e-300)).sum(axis=1) + np.log(pm)
    top_q = float(lq.max())
    logp += np.log1p(-pm)
    shift = np.zeros(n)
    low = (logp.min(axis=1) < UNDERFLOW_LOG) | (lu + lq.min() < UNDERFLOW_LOG)
    if low.any():
        shift[low] = np.maximum(logp[low].max(axis=1), lu[low] + top_q)
        logp -= shift[:, None]
    np.exp(logp, out=logp)
    zf = logp.sum(axis=1)
    q = np.exp(lq - top_q)                  # P(h, k) (x the checks' outcomes), up to a factor
    um = np.exp(lu + top_q - shift)
    zm = um * q.sum()
    return logp + um[:, None] * q, zm / (zf + zm), logp


def posterior(net: CompiledNetwork, mu: np.ndarray,
              extra_log: np.ndarray | None = None) -> np.ndarray:
    """Joint posterior over (hypothesis, condition) given memberships (the mismatch node M
    summed out: see the module docstring).

    Parameters
    ----------
    mu : array, shape (n, n_channels, 3)
        Memberships (decrease, normal, increase) per channel; NaN rows of a channel mean
        unobserved (likelihood 1).
    extra_log : array, shape (n_H * n_C,), optional
        Log-likelihood of other evidence per joint state (checks' outcomes).

    Returns
    -------
    array, shape (n, n_H, n_C), each row summing to 1.
    """
    mu = np.asarray(mu, dtype=float)
    n = mu.shape[0]
    H, K = len(net.hypotheses), len(net.conditions)
    out = np.empty((n, H * K))
    for a in range(0, n, CHUNK):                          # bounded memory for any batch
        p, _w, _fit = _scaled_joint(net, mu[a:a + CHUNK].reshape(-1, len(net.channels) * 3),
                                    extra_log)
        p /= p.sum(axis=1, keepdims=True)
        out[a:a + CHUNK] = p
    return out.reshape(n, H, K)


def posterior_marginals(net: CompiledNetwork, mu: np.ndarray,
                        extra_log: np.ndarray | None = None
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(posterior over H (n, n_H), over C (n, n_C), the network's joint without the mismatch
    node up to a factor per row (n, n_H * n_C), for its most probable state, P(M = mismatch)
    (n,)): the marginals of :func:`posterior` without normalising the whole joint (one matrix
    product gives both marginals)."""
    mu = np.asarray(mu, dtype=float)
    n = mu.shape[0]
    H = len(net.hypotheses)
    p, w, fit = _scaled_joint(net, mu.reshape(n, len(net.channels) * 3), extra_log)
    both = p @ net.marginal
    both /= both[:, :H].sum(axis=1, keepdims=True)
    return both[:, :H], both[:, H:], fit, w


def fault_marginals(net: CompiledNetwork, mu: np.ndarray,
                    extra_log: np.ndarray | None = None
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(P(healthy) (n,), each fault of H (n, n_faults), each condition (n, n_condition_faults),
    the network's joint without the mismatch node up to a factor per row (n, n_H * n_C),
    P(M = mismatch) (n,)): what a table of results needs, without the posterior over every
    hypothesis (one small matrix product; with two faults at once the hypotheses are many)."""
    mu = np.asarray(mu, dtype=float)
    n = mu.shape[0]
    p, w, fit = _scaled_joint(net, mu.reshape(n, len(net.channels) * 3), extra_log)
    f = p @ net.fused
    f /= f[:, -1:]
    F = len(net.faults)
    return f[:, 0], f[:, 1:1 + F], f[:, 1 + F:-1], fit, w


def marginals(net: CompiledNetwork, joint: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(posterior over H (n, n_H), over C (n, n_C)) of a joint posterior (n, n_H, n_C), as one
    matrix product (faster than sums over the middle and last axes of a large batch)."""
    flat = joint.reshape(joint.shape[0], -1)
    both = flat @ net.marginal
    H = len(net.hypotheses)
    return both[:, :H], both[:, H:]

