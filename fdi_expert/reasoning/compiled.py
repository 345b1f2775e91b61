"""The compiled inference engine: the knowledge base's network as numpy arrays.

Network (single-fault assumption, as the paper's): one hypothesis node H whose states are
"no fault" and every fault variant; one child per symptom channel with states decrease /
normal / increase. Each child's CPD is a noisy-OR with a leak: for a variant whose signature
moves channel c in direction d with strength s, and the channel's false-alarm rate a,

    P(c = d | H)        = 1 - (1 - s)(1 - a)
    P(c = not d | H)    = a (1 - s)
    P(c = normal | H)   = the rest

and for a variant that does not touch c (and for "no fault") P(increase) = P(decrease) = a.
Fuzzy memberships enter as virtual (soft) evidence: the likelihood of channel c given H is
sum_s P(c = s | H) mu_c(s). An unobserved channel contributes a likelihood of 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..knowledge.base import KnowledgeBase

STATES = ("decrease", "normal", "increase")
CHUNK = 8192                  # rows per block: bounded temporaries, cache-friendly
NO_FAULT = "no_fault"


@dataclass(frozen=True, slots=True)
class CompiledNetwork:
    """Arrays of the network. ``cpt`` has shape (n_hypotheses, n_channels, 3)."""

    hypotheses: tuple[str, ...]         # NO_FAULT, then variant ids
    fault_of: tuple[str, ...]           # fault id of each hypothesis (NO_FAULT for the first)
    channels: tuple[str, ...]
    prior: np.ndarray                   # (n_hypotheses,)
    cpt: np.ndarray                     # (n_hypotheses, n_channels, 3)
    faults: tuple[str, ...]             # fault ids in KB order
    fault_index: np.ndarray             # (n_hypotheses,) index into faults, -1 for no fault
    rows: np.ndarray                    # (n_rows, n_channels*3): the distinct CPT rows, flattened
    scatter: np.ndarray                 # (n_rows, n_hypotheses): which hypotheses use each row
    log_prior: np.ndarray               # (n_hypotheses,)
    to_fault: np.ndarray                # (n_hypotheses, n_faults) 0/1: hypothesis -> fault


def compile_network(kb: KnowledgeBase) -> CompiledNetwork:
    chans = kb.channels
    hyps = [NO_FAULT] + [v.id for v in kb.variants]
    fault_of = [NO_FAULT] + [v.fault for v in kb.variants]
    prior = [1.0 - sum(f.prior for f in kb.faults)]
    for f in kb.faults:
        prior += [f.prior * v.weight for v in f.variants]
    cpt = np.zeros((len(hyps), len(chans), 3))
    a = np.array([kb.false_alarm[ch] for ch in chans])
    cpt[:, :, 0] = a
    cpt[:, :, 2] = a
    cpt[:, :, 1] = 1.0 - 2.0 * a
    for h, v in enumerate(kb.variants, start=1):
        for s in v.symptoms:
            c = chans.index(s.channel)
            d, o = (2, 0) if s.direction == "increase" else (0, 2)
            cpt[h, c, d] = 1.0 - (1.0 - s.strength) * (1.0 - a[c])
            cpt[h, c, o] = a[c] * (1.0 - s.strength)
            cpt[h, c, 1] = 1.0 - cpt[h, c, d] - cpt[h, c, o]
    faults = tuple(f.id for f in kb.faults)
    idx = np.array([-1] + [faults.index(v.fault) for v in kb.variants])
    # Each channel's CPT has few distinct rows (most hypotheses leave a channel at its leak):
    # the likelihood is evaluated once per distinct row and scattered to the hypotheses.
    C = len(chans)
    rows, scatter = [], []
    for c in range(C):
        uniq, inv = np.unique(cpt[:, c, :], axis=0, return_inverse=True)
        for u in range(len(uniq)):
            r = np.zeros(C * 3)
            r[3 * c:3 * c + 3] = uniq[u]
            rows.append(r)
            scatter.append((inv.reshape(-1) == u).astype(float))
    to_fault = np.zeros((len(hyps), len(faults)))
    for h in range(1, len(hyps)):
        to_fault[h, idx[h]] = 1.0
    prior_a = np.array(prior)
    return CompiledNetwork(tuple(hyps), tuple(fault_of), chans, prior_a, cpt, faults, idx,
                           np.array(rows), np.array(scatter), np.log(prior_a), to_fault)


def posterior(net: CompiledNetwork, mu: np.ndarray) -> np.ndarray:
    """Posterior over hypotheses given memberships.

    Parameters
    ----------
    mu : array, shape (n, n_channels, 3)
        Memberships (decrease, normal, increase) per channel; NaN rows of a channel mean
        unobserved (likelihood 1).

    Returns
    -------
    array, shape (n, n_hypotheses), rows summing to 1.
    """
    mu = np.asarray(mu, dtype=float)
    n = mu.shape[0]
    out = np.empty((n, len(net.hypotheses)))
    for a in range(0, n, CHUNK):                          # bounded memory for any batch
        m = mu[a:a + CHUNK].reshape(-1, len(net.channels) * 3)
        # an unobserved channel gets memberships (1, 1, 1): its likelihood is 1 for every H
        m = np.where(np.isnan(m), 1.0, m)
        lik = m @ net.rows.T                                          # (n, n_rows)
        logp = np.log(np.maximum(lik, 1e-300)) @ net.scatter + net.log_prior
        logp -= logp.max(axis=1, keepdims=True)
        p = np.exp(logp)
        out[a:a + CHUNK] = p / p.sum(axis=1, keepdims=True)
    return out


def fault_posterior(net: CompiledNetwork, post: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(p_no_fault (n,), p per fault (n, n_faults)) from a hypothesis posterior."""
    return post[:, 0], post @ net.to_fault
