"""The knowledge base's Bayesian network in pgmpy: build, check, export, read back.

pgmpy is the reference here, never the hot path: importing ``pgmpy.models`` costs about 1.6 s
and 180 MB, so this module is imported only by ``kb compile``, the tests and the benchmarks.
The network is the one the compiled engine (:mod:`fdi_expert.reasoning.compiled`) evaluates:
a hypothesis node ``H`` (``no_fault`` and every fault variant, single-fault assumption), a
conditions node ``C`` (``none`` and every condition variant, when the knowledge base has
conditions), one child per symptom channel, states ``decrease``, ``normal``, ``increase``,
noisy-OR CPDs with a leak; a channel some condition moves has both H and C as parents.

Hypothesis states are the variant ids with ``.`` replaced by ``_`` (BIF identifiers cannot
hold dots); :func:`state_name` gives the mapping.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ..core.files import atomic_write_text
from ..errors import KnowledgeBaseError
from .compiled import STATES, CompiledNetwork

HYPOTHESIS = "H"
CONDITIONS = "C"


def state_name(hypothesis: str) -> str:
    """The BIF-safe state name of a hypothesis id: ``F1.cyl2.increase`` -> ``F1_cyl2_increase``."""
    return hypothesis.replace(".", "_").replace("-", "_")


def check_node(cid: str) -> str:
    """The network node of a check: ``check_<id>``."""
    return "check_" + state_name(cid)


def to_pgmpy(net: CompiledNetwork, checks: Any = None):
    """A checked ``pgmpy.models.DiscreteBayesianNetwork`` equal to the compiled network.

    ``checks`` (the knowledge base's :class:`~fdi_expert.knowledge.checks.Check` tuple) adds
    one node per check, ``check_<id>``, child of H (or of C for a check of the operating
    conditions), states its outcomes, CPD its likelihoods.

    Raises
    ------
    KnowledgeBaseError
        If pgmpy's ``check_model`` rejects the network (it should not: that is a bug to report).
    """
    with warnings.catch_warnings():      # pgmpy 1.x announces deprecations on import
        warnings.simplefilter("ignore", FutureWarning)
        warnings.simplefilter("ignore", DeprecationWarning)
        from pgmpy.factors.discrete import TabularCPD
        from pgmpy.models import DiscreteBayesianNetwork

    hyp_states = [state_name(h) for h in net.hypotheses]
    cond_states = [state_name(k) for k in net.conditions]
    for states in (hyp_states, cond_states):
        if len(set(states)) != len(states):
            raise KnowledgeBaseError("two ids map to the same network state name: "
                                     f"{sorted(states)}")
    with_c = len(cond_states) > 1
    edges = [(HYPOTHESIS, ch) for ch in net.channels]
    edges += [(CONDITIONS, ch) for ch in net.conditioned] if with_c else []
    bn = DiscreteBayesianNetwork(edges)
    cpds = [TabularCPD(HYPOTHESIS, len(hyp_states), net.prior.reshape(-1, 1),
                       state_names={HYPOTHESIS: hyp_states})]
    if with_c:
        cpds.append(TabularCPD(CONDITIONS, len(cond_states), net.condition_prior.reshape(-1, 1),
                               state_names={CONDITIONS: cond_states}))
    for c, ch in enumerate(net.channels):
        if with_c and ch in net.conditioned:
            # columns: H major, C minor (pgmpy's order for evidence [H, C])
            values = net.joint_cpt[:, :, c, :].reshape(-1, 3).T
            cpds.append(TabularCPD(ch, 3, values, evidence=[HYPOTHESIS, CONDITIONS],
                                   evidence_card=[len(hyp_states), len(cond_states)],
                                   state_names={ch: list(STATES), HYPOTHESIS: hyp_states,
                                                CONDITIONS: cond_states}))
        else:
            values = net.cpt[:, c, :].T                      # (3 states, n_hypotheses)
            cpds.append(TabularCPD(ch, 3, values, evidence=[HYPOTHESIS],
                                   evidence_card=[len(hyp_states)],
                                   state_names={ch: list(STATES), HYPOTHESIS: hyp_states}))
    from .checks import compile_checks
    cc = compile_checks(tuple(checks or ()), net)
    for chk, lik in zip(cc.checks, cc.lik):
        node = check_node(chk.id)
        L = lik.reshape(len(hyp_states), len(cond_states), len(chk.outcomes))
        if chk.about == "conditions":
            if not with_c:
                continue
            parent, states, rows = CONDITIONS, cond_states, L[0]
        else:
            parent, states, rows = HYPOTHESIS, hyp_states, L[:, 0]
        bn.add_edge(parent, node)
        cpds.append(TabularCPD(node, len(chk.outcomes), rows.T,
                               evidence=[parent], evidence_card=[len(states)],
                               state_names={node: list(chk.outcomes), parent: states}))
    bn.add_cpds(*cpds)
    try:
        ok = bn.check_model()
    except ValueError as exc:
        raise KnowledgeBaseError(f"pgmpy rejects the compiled network: {exc}") from exc
    if not ok:
        raise KnowledgeBaseError("pgmpy rejects the compiled network")
    return bn


def pgmpy_posterior(bn, mu: np.ndarray, channels: tuple[str, ...],
                    node: str = HYPOTHESIS, evidence: dict[str, str] | None = None
                    ) -> np.ndarray:
    """Exact posterior over H (or C, or a check node) by pgmpy's VariableElimination with
    virtual evidence.

    ``mu`` has shape (n_channels, 3); a NaN row is an unobserved channel (no evidence);
    ``evidence`` maps check nodes (:func:`check_node`) to observed outcomes. Returns an array
    of shape (n_states,) in the network's state order.
    """
    from pgmpy.factors.discrete import TabularCPD
    from pgmpy.inference import VariableElimination

    virtual = [TabularCPD(ch, 3, np.asarray(mu[c], dtype=float).reshape(3, 1),
                          state_names={ch: list(STATES)})
               for c, ch in enumerate(channels) if np.all(np.isfinite(mu[c]))]
    ve = VariableElimination(bn.copy())        # virtual evidence adds nodes to the model
    q = ve.query([node], evidence=evidence or None, virtual_evidence=virtual or None,
                 show_progress=False)
    order = [q.state_names[node].index(s) for s in bn.get_cpds(node).state_names[node]]
    return np.asarray(q.values, dtype=float)[order]


def write_network(bn, path: str | Path, *, fmt: str) -> None:
    """Write the network as BIF or XMLBIF atomically, then read it back with pgmpy to check."""
    from pgmpy.readwrite import BIFReader, BIFWriter, XMLBIFReader, XMLBIFWriter

    if fmt == "bif":
        text = str(BIFWriter(bn, round_values=None))
        reader = BIFReader
    elif fmt == "xmlbif":
        text = str(XMLBIFWriter(bn))
        reader = XMLBIFReader
    else:
        raise ValueError(f"unknown network format {fmt!r}; expected bif or xmlbif")
    back = reader(string=text).get_model()
    if set(back.nodes()) != set(bn.nodes()) or not back.check_model():
        raise KnowledgeBaseError(f"{path}: pgmpy cannot read back the {fmt} it wrote")
    atomic_write_text(Path(path), text)


def read_network(path: str | Path, *, fmt: str | None = None):
    """Read a BIF or XMLBIF file with pgmpy (format from the suffix unless given)."""
    from pgmpy.readwrite import BIFReader, XMLBIFReader

    fmt = fmt or ("xmlbif" if str(path).endswith((".xml", ".xmlbif")) else "bif")
    return (XMLBIFReader if fmt == "xmlbif" else BIFReader)(path=str(path)).get_model()
