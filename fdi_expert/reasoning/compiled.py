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
    return CompiledNetwork(tuple(hyps), tuple(fault_of), chans, np.array(prior), cpt, faults, idx)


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
    observed = np.all(np.isfinite(mu), axis=-1)                       # (n, C)
    mu0 = np.where(observed[..., None], mu, 0.0)
    lik = np.einsum("hcs,ncs->nhc", net.cpt, mu0)                      # (n, H, C)
    lik = np.where(observed[:, None, :], lik, 1.0)
    logp = np.log(net.prior)[None, :] + np.sum(np.log(np.maximum(lik, 1e-300)), axis=-1)
    logp -= logp.max(axis=1, keepdims=True)
    p = np.exp(logp)
    return p / p.sum(axis=1, keepdims=True)


def fault_posterior(net: CompiledNetwork, post: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(p_no_fault (n,), p per fault (n, n_faults)) from a hypothesis posterior."""
    pf = np.zeros((post.shape[0], len(net.faults)))
    np.add.at(pf.T, net.fault_index[1:], post[:, 1:].T)
    return post[:, 0], pf
