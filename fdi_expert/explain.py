"""The words of a diagnosis: the explanation lines and the warnings of a
:class:`~fdi_expert.diagnosis.Diagnosis`, from the numbers the reasoning
(:mod:`fdi_expert.diagnosis`) has decided. Nothing here decides anything: each function is given
what was found and says it.

* :func:`input_warnings`: why a snapshot is not diagnosed (inputs missing, engine stopped,
  outside the identified range), or how the diagnosis was degraded (charge air, envelope);
* :func:`hypothesis_warnings`: a probable sensor problem, changed operating conditions, an
  unexplained anomaly (none of them an engine fault);
* :func:`why_fault`: how the symptoms support or contradict the most probable faults;
* :func:`explanation`: the lines of the report's "Why", by status.

The text report of a whole diagnosis (and its next checks) is :mod:`fdi_expert.report.text`.

>>> explanation("normal", [], (), common_mode=0.0, limit=3.0)
('no symptom strong enough to outweigh the no-fault hypothesis',)
>>> explanation("fault", ["fuzzy rule F1: 0.80"], (), common_mode=-1.5, limit=3.0)[1]
'power and temperatures moved together by -1.5 sigma: read as speed/rack sensor noise and removed'
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from .channels import CHANNEL_INDEX, CHANNELS, CHARGE_AIR, INPUTS, RACK_FRACTION

if TYPE_CHECKING:
    from .diagnosis import Evaluation, RankedFault, Unexplained
    from .io.snapshot import Snapshot
    from .knowledge.base import KnowledgeBase
    from .model.modelfile import ModelFile

NORMAL_EXPLANATION = "no symptom strong enough to outweigh the no-fault hypothesis"
NOTHING_TO_COMPARE = ("no channel the model estimates was measured (or valid): nothing to "
                      "compare the model with")


def input_warnings(out: Evaluation, i: int, snap: Snapshot, model: ModelFile) -> list[str]:
    """The warnings of row ``i`` about its inputs and operating point: why no residual could be
    formed, or the notes of a degraded diagnosis (charge-air fallback, outside the identified
    envelope, no estimated channel measured).

    Parameters
    ----------
    out : Evaluation
        The batch result the row belongs to (input masks, reason codes, distances).
    i : int
        The row.
    snap : Snapshot
        The row's measurements, as given.
    model : ModelFile
        The model's file: its operating range and charge-air fallback.

    Returns
    -------
    list of str
        One warning why there is no diagnosis, or the notes of a degraded one (maybe none).
    """
    m = snap.measurements
    rng = model.operating_range
    if not out.ok_inputs[i]:
        bad = [ch for ch in INPUTS if ch not in m or out.codes[i, CHANNEL_INDEX[ch]]]
        return [f"{' and '.join(bad)} missing or invalid: no residual can be formed "
                "(the model needs engine_speed and rack_position)"]
    if not out.running[i]:
        return [f"engine stopped or below idle ({m['engine_speed']:g} rpm; idle "
                f"{rng.idle_speed:g} rpm): no diagnosis"]
    if not out.inside[i]:
        ca = ", ".join(f"{ch} {m[ch]:g} {CHANNELS[ch].unit}" for ch in CHARGE_AIR if ch in m)
        return [f"operating point {m['engine_speed']:g} rpm, rack {m['rack_position']:g} %"
                + (f", {ca}" if ca else "") + " is outside the model's identified range ("
                + rng.describe(m["engine_speed"])
                + "".join(f", {ch} {a:g}..{b:g} {CHANNELS[ch].unit}"
                          for ch, (a, b) in rng.charge_air.items()) + "): no diagnosis"
                + (f" (rack_position reads at most 1: {RACK_FRACTION})"
                   if 0.0 < m["rack_position"] <= 1.0 else "")]
    notes = []
    if out.charge_air_fallback[i]:
        fb = model.charge_air
        temp = f"{fb.temp:.0f} °C" if fb is not None else "its mean"
        notes.append("charge_air_pressure and charge_air_temp not both logged: the model, "
                     f"identified with them, uses its boost map and {temp} instead")
    elif not model.uses_charge_air and any(ch in m for ch in CHARGE_AIR):
        notes.append("charge-air channels ignored: the model was identified without them "
                     "(identify it on data with them to use them)")
    if out.distance[i] > 0.05:
        notes.append(f"operating point outside the identified envelope by "
                     f"{out.distance[i]:.1f} scale(s): the correction fades and the "
                     "uncertainty grows")
    if not out.determinate[i]:
        notes.append(NOTHING_TO_COMPARE)
    return notes


def unobserved_text(kb: KnowledgeBase, channel: str) -> str:
    """What a channel without a reading costs the diagnosis, after "diagnosed without it": the
    faults of the knowledge base that show on it ("; F2, F3 show on it and are harder to see
    there"), or nothing when none does."""
    shown = unobserved_faults(kb, channel)
    return f"; {', '.join(shown)} show on it and are harder to see there" if shown else ""


def unobserved_faults(kb: KnowledgeBase, channel: str) -> list[str]:
    """The faults of the knowledge base that show on a channel, sorted."""
    return sorted({v.fault for v in kb.variants if any(s.channel == channel for s in v.symptoms)})


def unexplained_text(unexplained: Sequence[Unexplained]) -> str:
    """The unexplained channels in a phrase: ``'engine_power decrease (z = -32.3), ...'``."""
    return ", ".join(f"{u.channel} {u.direction} (z = {u.z:+.1f})" for u in unexplained)


MISMATCH_AT = 0.5      # P(M = mismatch) from which a row's readings fit no hypothesis


def mismatch_text(p: float, *, one_fault: bool = False) -> str:
    """What a probable mismatch says: no hypothesis describes the readings (``one_fault``: the
    network holds one engine fault at a time, so two at once are one more reason)."""
    return (f"the readings fit no hypothesis of the knowledge base ({p:.2f}): the faults' "
            "probabilities fall back towards their priors; the model may not describe this "
            "engine here (identify it on this engine's healthy data), "
            + ("two faults may be present at once (the network holds one at a time; "
               "network: {max_faults: 2} holds two), " if one_fault else "")
            + "or the fault is not in the knowledge base")


def hypothesis_warnings(sensors: Sequence[RankedFault], conditions: Sequence[RankedFault],
                        unexplained: Sequence[Unexplained], *,
                        mismatch: float = 0.0, one_fault: bool = False) -> list[str]:
    """The warnings of what is not an engine fault.

    Parameters
    ----------
    sensors, conditions : sequence of RankedFault
        The sensor problems and changes of operating conditions that were ranked; those at
        probability 0.5 or more are named.
    unexplained : sequence of Unexplained
        Strong residuals the leading hypothesis does not explain.
    mismatch : float
        P(no hypothesis describes the readings); named from :data:`MISMATCH_AT`.
    one_fault : bool
        The network holds one engine fault at a time (:func:`mismatch_text`).

    Returns
    -------
    list of str
        The sensor problems, the changed conditions, the unexplained anomaly, then the
        mismatch.
    """
    warnings = []
    for r in sensors:
        if r.probability >= 0.5:
            where = ", ".join(f"{k} {v}" for k, v in r.detail.items())
            warnings.append(f"sensor problem probable ({r.probability:.2f}): {r.name} "
                            f"({where}); not an engine fault")
    for r in conditions:
        if r.probability >= 0.5:
            warnings.append(f"operating conditions differ from identification "
                            f"({r.probability:.2f}): {r.name}"
                            + (f" ({r.detail['direction']})" if "direction" in r.detail
                               else "") + "; not an engine fault")
    if unexplained:
        warnings.append(f"unexplained anomaly: {unexplained_text(unexplained)}")
    if mismatch >= MISMATCH_AT:
        warnings.append(mismatch_text(mismatch, one_fault=one_fault))
    return warnings


def why_fault(top: Sequence[RankedFault], kb: KnowledgeBase, activation: Mapping[str, float],
              symptoms: Mapping[str, Mapping[str, float]]) -> list[str]:
    """How the evidence bears on each of the most probable faults.

    Parameters
    ----------
    top : sequence of RankedFault
        The faults to explain (the diagnosis takes its first two).
    kb : KnowledgeBase
        Their variants and symptoms.
    activation : mapping of str to float
        The fuzzy rule activation of every variant, by variant id (NaN: not computable).
    symptoms : mapping of str to mapping of str to float
        Channel -> membership of ``decrease``, ``normal`` and ``increase``; a channel not in
        it is unobserved.

    Returns
    -------
    list of str
        Per fault, its rule's activation, then each symptom that supports it, contradicts it,
        or (a strong one) weighs against it by staying normal.
    """
    lines = []
    for r in top:
        v = next(v for v in kb.fault(r.fault).variants if v.detail == r.detail)
        a = activation[v.id]
        if np.isfinite(a):
            what = ("its symptom shows" if len(v.symptoms) == 1 else
                    f"all {len(v.symptoms)} of its symptoms show together")
            lines.append(f"fuzzy rule {v.id}: {a:.2f} (how strongly {what})")
        for s in v.symptoms:
            m = symptoms.get(s.channel)
            if m is None:
                lines.append(f"{s.channel} unobserved: cannot confirm {r.fault}")
                continue
            seen = m[s.direction]
            opposite = "decrease" if s.direction == "increase" else "increase"
            if seen >= 0.5:
                lines.append(f"{s.channel} {s.direction} ({seen:.2f}) supports {r.fault}")
            elif m[opposite] >= 0.5:
                lines.append(f"{s.channel} {opposite} ({m[opposite]:.2f}) contradicts "
                             f"{r.fault}")
            elif s.strength >= 0.8:
                lines.append(f"{s.channel} normal ({m['normal']:.2f}) weighs against "
                             f"{r.fault} (expected {s.direction})")
    return lines


def explanation(status: str, fault_lines: Sequence[str], unexplained: Sequence[Unexplained], *,
                common_mode: float, limit: float, mismatch: float = 0.0,
                one_fault: bool = False) -> tuple[str, ...]:
    """The explanation of a diagnosis, by status.

    Parameters
    ----------
    status : str
        One of :data:`fdi_expert.diagnosis.STATUSES`.
    fault_lines : sequence of str
        :func:`why_fault` of the leading faults, used when ``status`` is ``fault``.
    unexplained : sequence of Unexplained
        Strong residuals the leading hypothesis does not explain.
    common_mode : float
        How far power and temperatures moved together, in sigma (0 when indeterminate).
    limit : float
        The common mode that input noise explains, in sigma.
    mismatch : float
        P(no hypothesis describes the readings).
    one_fault : bool
        The network holds one engine fault at a time (:func:`mismatch_text`).

    Returns
    -------
    tuple of str
        The fault lines (or the no-fault line), the unexplained channels, the mismatch (when
        probable), then what the common mode was read as (when it is 1 sigma or more).
    """
    expl: list[str] = []
    if status == "fault":
        expl = list(fault_lines)
    elif status == "normal":
        expl = [NORMAL_EXPLANATION]
    if unexplained:
        expl.append(f"unexplained: {unexplained_text(unexplained)}; no fault, sensor problem or "
                    "change of conditions of the knowledge base produces this")
    if mismatch >= MISMATCH_AT:
        expl.append(mismatch_text(mismatch, one_fault=one_fault))
    if abs(common_mode) >= 1.0:
        expl.append(f"power and temperatures moved together by {common_mode:+.1f} sigma: "
                    + ("read as speed/rack sensor noise and removed" if abs(common_mode) <= limit
                       else f"more than speed/rack noise explains ({limit:g} sigma); the rest "
                       "is kept as evidence"))
    return tuple(expl)
