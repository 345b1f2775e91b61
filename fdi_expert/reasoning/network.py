"""The knowledge base's Bayesian network in pgmpy: build, check, export, read back.

pgmpy is the reference here, never the hot path: importing ``pgmpy.models`` costs about 1.6 s
and 180 MB, so this module is imported only by ``kb compile``, the tests and the benchmarks.
The network is the one the compiled engine (:mod:`fdi_expert.reasoning.compiled`) evaluates:
a hypothesis node ``H`` (``no_fault`` and every fault variant, single-fault assumption), a
conditions node ``C`` (``none`` and every condition variant, when the knowledge base has
conditions), one child per symptom channel, states ``decrease``, ``normal``, ``increase``,
noisy-OR CPDs with a leak; a channel some condition moves has both H and C as parents; with a
mismatch prior (``network.mismatch_prior`` of the knowledge base, above 0) a node ``M``
(``fits``, ``mismatch``) is a parent of every channel, whose CPD under ``mismatch`` is
:data:`~fdi_expert.reasoning.compiled.MISMATCH_ROW` whatever the other parents.

Hypothesis states are the variant ids with ``.`` replaced by ``_`` (BIF identifiers cannot
hold dots); :func:`state_name` gives the mapping.
"""

from __future__ import annotations

import itertools
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ..core.files import atomic_write_text
from ..errors import KnowledgeBaseError
from .compiled import MISMATCH_ROW, STATES, CompiledNetwork

HYPOTHESIS = "H"
CONDITIONS = "C"
MISMATCH = "M"
MISMATCH_STATES = ("fits", "mismatch")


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

    if net.max_faults > 1:
        return _checked(_per_fault(net, checks, TabularCPD, DiscreteBayesianNetwork))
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
    m_parent = _mismatch_node(net, bn, cpds, TabularCPD)
    for c, ch in enumerate(net.channels):
        if with_c and ch in net.conditioned:
            # columns: H major, C minor (pgmpy's order for evidence [H, C])
            values = net.joint_cpt[:, :, c, :].reshape(-1, 3).T
            ev = {HYPOTHESIS: hyp_states, CONDITIONS: cond_states}
        else:
            values = net.cpt[:, c, :].T                      # (3 states, n_hypotheses)
            ev = {HYPOTHESIS: hyp_states}
        if m_parent:
            bn.add_edge(MISMATCH, ch)
            values, ev = _with_mismatch(values), {**ev, MISMATCH: list(MISMATCH_STATES)}
        cpds.append(TabularCPD(ch, 3, values, evidence=list(ev),
                               evidence_card=[len(v) for v in ev.values()],
                               state_names={ch: list(STATES), **ev}))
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
    return _checked(bn)


def _mismatch_node(net: CompiledNetwork, bn: Any, cpds: list, TabularCPD: Any) -> bool:
    """Add the root node M (fits, mismatch) with the network's mismatch prior to ``bn`` and
    its CPD to ``cpds`` (nothing when the prior is 0); whether it was added."""
    pm = float(net.mismatch_prior)
    if pm <= 0.0:
        return False
    bn.add_node(MISMATCH)
    cpds.append(TabularCPD(MISMATCH, 2, np.array([[1.0 - pm], [pm]]),
                           state_names={MISMATCH: list(MISMATCH_STATES)}))
    return True


def _with_mismatch(values: np.ndarray) -> np.ndarray:
    """A channel's CPD columns (3, n) with M as its last parent: each column under ``fits``,
    then the same parents under ``mismatch`` (MISMATCH_ROW): (3, 2 n)."""
    values = np.asarray(values, dtype=float)
    under = np.broadcast_to(np.array(MISMATCH_ROW)[:, None], values.shape)
    return np.stack([values, under], axis=2).reshape(3, -1)


def _checked(bn):
    try:
        ok = bn.check_model()
    except ValueError as exc:
        raise KnowledgeBaseError(f"pgmpy rejects the compiled network: {exc}") from exc
    if not ok:
        raise KnowledgeBaseError("pgmpy rejects the compiled network")
    return bn


def pgmpy_posterior(bn, mu: np.ndarray, channels: tuple[str, ...],
                    node: str = HYPOTHESIS, evidence: dict[str, str] | None = None,
                    net: CompiledNetwork | None = None) -> np.ndarray:
    """Exact posterior over H (or C, or a check node) by pgmpy's VariableElimination with
    virtual evidence.

    ``mu`` has shape (n_channels, 3); a NaN row is an unobserved channel (no evidence);
    ``evidence`` maps check nodes (:func:`check_node`) to observed outcomes. Returns an array
    of shape (n_states,) in the network's state order. In a network of one node per fault
    (``network.max_faults`` 2), H is the compiled network ``net``'s hypotheses: the joint
    posterior of the fault nodes read at each of its states (the others have probability 0).
    """
    from pgmpy.factors.discrete import TabularCPD
    from pgmpy.inference import VariableElimination

    virtual = [TabularCPD(ch, 3, np.asarray(mu[c], dtype=float).reshape(3, 1),
                          state_names={ch: list(STATES)})
               for c, ch in enumerate(channels) if np.all(np.isfinite(mu[c]))]
    ve = VariableElimination(bn.copy())        # virtual evidence adds nodes to the model
    if ALLOWED in bn.nodes():
        evidence = {**(evidence or {}), ALLOWED: "yes"}
        if node == HYPOTHESIS:
            if net is None:
                raise ValueError("a network of one node per fault needs net= to read H")
            nodes = _fault_nodes(net)
            q = ve.query(nodes, evidence=evidence, virtual_evidence=virtual or None,
                         joint=True, show_progress=False)
            out = np.empty(len(net.hypotheses))
            for h, members in enumerate(net.members):
                present = {f: state_name(v) for f, v in members}
                out[h] = q.get_value(**{f: present.get(f, ABSENT) for f in nodes})
            return out / out.sum()
    q = ve.query([node], evidence=evidence or None, virtual_evidence=virtual or None,
                 show_progress=False)
    order = [q.state_names[node].index(s) for s in bn.get_cpds(node).state_names[node]]
    return np.asarray(q.values, dtype=float)[order]


ABSENT = "absent"
ALLOWED = "allowed"


def _fault_nodes(net: CompiledNetwork) -> list[str]:
    """The fault nodes of a network of one node per fault: the faults of H, in KB order."""
    return list(net.faults)


def effect_node(fault: str, channel: str) -> str:
    """The node of one fault's effect on one channel: ``effect_<fault>_<channel>``."""
    return f"effect_{state_name(fault)}_{channel}"


COUNT_STATES = ("zero", "one", "two", "more")


def _per_fault(net: CompiledNetwork, checks: Any, TabularCPD: Any, Network: Any):
    """The network of one node per fault (``network.max_faults`` 2).

    - A root node per engine fault and sensor problem, states ``absent`` and its variants;
      P(variant) / P(absent) is the knowledge base's prior x weight / (1 - prior).
    - The conditions node C as in the single-fault network.
    - Noisy-MAX in its causal-independence form: for every fault (or C) that moves a channel,
      an effect node ``effect_<fault>_<channel>`` (states none, decrease, increase): under a
      variant with a symptom of strength s on the channel it shows the symptom's direction with
      probability s, otherwise none. The channel node's parents are its effect nodes; it is
      the leak (P(decrease) = P(increase) = the channel's false-alarm rate) when no effect
      shows, the direction of those that show when they agree, and when they disagree
      ``normal`` in a share :data:`~fdi_expert.reasoning.compiled.CANCEL_SHARE` of the cases,
      either direction as often otherwise. The compiled engine's CPT rows
      (:func:`fdi_expert.reasoning.compiled._cpd_row`) are this sum in closed form.
    - Counting nodes ``count_<fault>`` chain the number of engine faults present (zero, one,
      two, more) and of sensor problems; ``allowed`` is ``yes`` exactly for the states the
      compiled network holds (at most ``max_faults`` engine faults, a sensor problem alone)
      and is observed ``yes`` (:func:`pgmpy_posterior` enters it).
    - One node per check, child of the fault nodes whose rows differ from the no-fault row
      (or of C): under several faults, the row of the fault present farthest from the
      no-fault row (:func:`fdi_expert.reasoning.checks.state_likelihood`).

    The compiled network's posterior over its states equals this network's posterior of the
    fault nodes at those states (``tests/test_pairs_network.py``)."""
    from ..knowledge.checks import NO_FAULT_KEY
    from .compiled import CANCEL_SHARE

    nodes = _fault_nodes(net)
    variants = {f: [v for v in net.variant_ids if _fault_of_variant(net, v) == f] for f in nodes}
    states = {f: [ABSENT] + [state_name(v) for v in variants[f]] for f in nodes}
    single = {m[0][1]: h for h, m in enumerate(net.members) if len(m) == 1}
    bn = Network()
    bn.add_nodes_from(nodes)
    cpds = []
    prior0 = net.prior[0]
    for f in nodes:
        ratio = np.array([1.0] + [net.prior[single[v]] / prior0 for v in variants[f]])
        cpds.append(TabularCPD(f, len(ratio), (ratio / ratio.sum()).reshape(-1, 1),
                               state_names={f: states[f]}))
    cond_states = [state_name(k) for k in net.conditions]
    with_c = len(cond_states) > 1
    if with_c:
        bn.add_node(CONDITIONS)
        cpds.append(TabularCPD(CONDITIONS, len(cond_states), net.condition_prior.reshape(-1, 1),
                               state_names={CONDITIONS: cond_states}))
    effect_states = ["none", "decrease", "increase"]
    m_parent = _mismatch_node(net, bn, cpds, TabularCPD)
    for c, ch in enumerate(net.channels):
        a = float(net.cpt[0, c, 0])                          # the channel's leak
        causes: dict[str, list[dict[int, tuple[int, float]]]] = {
            f: [{}] + [net.variant_causes[net.variant_ids.index(v)] for v in variants[f]]
            for f in nodes}
        if with_c and ch in net.conditioned:
            causes[CONDITIONS] = list(net.condition_causes)
        parents = []
        for f, sigs in causes.items():
            if not any(c in sg for sg in sigs):
                continue
            e = effect_node(f, ch)
            col = np.zeros((3, len(sigs)))
            for k, sg in enumerate(sigs):
                if c in sg:
                    d, st = sg[c]
                    col[0, k], col[1 if d == 0 else 2, k] = 1.0 - st, st
                else:
                    col[0, k] = 1.0
            names = states[f] if f != CONDITIONS else cond_states
            bn.add_node(e)
            bn.add_edge(f, e)
            cpds.append(TabularCPD(e, 3, col, evidence=[f], evidence_card=[len(sigs)],
                                   state_names={e: effect_states, f: names}))
            parents.append(e)
        cols = []
        for shown in itertools.product(range(3), repeat=len(parents)):
            dirs = {x for x in shown if x}
            if not dirs:
                cols.append([a, 1.0 - 2.0 * a, a])
            elif len(dirs) == 1:
                cols.append([1.0, 0.0, 0.0] if dirs == {1} else [0.0, 0.0, 1.0])
            else:
                cols.append([(1.0 - CANCEL_SHARE) / 2.0, CANCEL_SHARE,
                             (1.0 - CANCEL_SHARE) / 2.0])
        bn.add_node(ch)
        bn.add_edges_from((e, ch) for e in parents)
        values = np.array(cols).T
        given = {e: effect_states for e in parents}
        if m_parent:
            bn.add_edge(MISMATCH, ch)
            values, given = _with_mismatch(values), {**given, MISMATCH: list(MISMATCH_STATES)}
        cpds.append(TabularCPD(ch, 3, values, evidence=list(given) or None,
                               evidence_card=[len(v) for v in given.values()] or None,
                               state_names={ch: list(STATES), **given}))
    # how many engine faults and sensor problems are present: a chain of counting nodes
    kinds = {f: ("sensor" if k == "sensor" else "engine")
             for f, k in zip(net.faults, net.fault_kinds)}
    last: dict[str, str | None] = {"engine": None, "sensor": None}
    for f in nodes:
        node = f"count_{state_name(f)}"
        prev = last[kinds[f]]
        n_prev = len(COUNT_STATES) if prev else 1
        col = np.zeros((len(COUNT_STATES), n_prev * len(states[f])))
        for q in range(n_prev):
            for k in range(len(states[f])):
                col[min(q + (1 if k else 0), len(COUNT_STATES) - 1), q * len(states[f]) + k] = 1
        ev = ([prev] if prev else []) + [f]
        bn.add_node(node)
        bn.add_edges_from((x, node) for x in ev)
        cpds.append(TabularCPD(node, len(COUNT_STATES), col, evidence=ev,
                               evidence_card=[n_prev, len(states[f])] if prev
                               else [len(states[f])],
                               state_names={node: list(COUNT_STATES), f: states[f],
                                            **({prev: list(COUNT_STATES)} if prev else {})}))
        last[kinds[f]] = node
    counters = [x for x in (last["engine"], last["sensor"]) if x]
    ok = np.zeros([len(COUNT_STATES)] * len(counters))
    for ne in range(len(COUNT_STATES)):
        for ns in (range(len(COUNT_STATES)) if len(counters) == 2 else (0,)):
            fine = (ns == 0 and ne <= net.max_faults) or (ns == 1 and ne == 0)
            ok[(ne, ns) if len(counters) == 2 else (ne,)] = float(fine)
    flat = ok.reshape(-1)
    bn.add_node(ALLOWED)
    bn.add_edges_from((x, ALLOWED) for x in counters)
    cpds.append(TabularCPD(ALLOWED, 2, np.stack([1.0 - flat, flat]), evidence=counters,
                           evidence_card=[len(COUNT_STATES)] * len(counters),
                           state_names={ALLOWED: ["no", "yes"],
                                        **{x: list(COUNT_STATES) for x in counters}}))
    from .checks import compile_checks
    cc = compile_checks(tuple(checks or ()), net)
    for chk, lik in zip(cc.checks, cc.lik):
        node = check_node(chk.id)
        if chk.about == "conditions":
            if not with_c:
                continue
            L = lik.reshape(len(net.hypotheses), len(cond_states), len(chk.outcomes))[0]
            bn.add_node(node)
            bn.add_edge(CONDITIONS, node)
            cpds.append(TabularCPD(node, len(chk.outcomes), L.T, evidence=[CONDITIONS],
                                   evidence_card=[len(cond_states)],
                                   state_names={node: list(chk.outcomes),
                                                CONDITIONS: cond_states}))
            continue
        # state_likelihood for every combination at once: the row of the fault present
        # farthest from the no-fault row (the first fault node on a tie); a fault whose every
        # row is the no-fault row never changes it, so it is not a parent
        base = np.asarray(chk.likelihood(NO_FAULT_KEY, NO_FAULT_KEY), dtype=float)
        rows_of = {f: np.array([base] + [chk.likelihood(v, f) for v in variants[f]],
                               dtype=float) for f in nodes}
        parents = [f for f in nodes if not (rows_of[f][1:] == base).all()] or nodes[:1]
        rows = [rows_of[f] for f in parents]
        pcards = [len(states[f]) for f in parents]
        far = np.stack([np.broadcast_to(
            np.r_[-1.0, np.abs(r[1:] - base).sum(axis=1)].reshape(
                [-1 if j == i else 1 for j in range(len(parents))]), pcards)
            for i, r in enumerate(rows)])
        pick = np.argmax(far, axis=0).reshape(-1)                      # which node's row
        grid = np.indices(pcards).reshape(len(parents), -1)            # each node's state
        table = np.stack([rows[f][grid[f]] for f in range(len(parents))])  # (nodes, combos, out)
        chosen = table[pick, np.arange(pick.size)]
        chosen[far.max(axis=0).reshape(-1) < 0] = base                 # no fault present
        bn.add_node(node)
        bn.add_edges_from((f, node) for f in parents)
        cpds.append(TabularCPD(node, len(chk.outcomes), chosen.T, evidence=parents,
                               evidence_card=pcards,
                               state_names={node: list(chk.outcomes),
                                            **{f: states[f] for f in parents}}))
    bn.add_cpds(*cpds)
    return bn


def _fault_of_variant(net: CompiledNetwork, vid: str) -> str:
    return next(m[0][0] for m in net.members if len(m) == 1 and m[0][1] == vid)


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
