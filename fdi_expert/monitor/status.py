"""The monitor's last stages: status with hysteresis, episodes, row labels, counts, warnings.

Status: ``fault`` after ``on_s`` with p_no_fault below the threshold, back to ``normal`` after
``off_s`` above ``off_threshold``; ``anomaly`` likewise for strong evidence no hypothesis
explains; ``indeterminate`` where no evidence exists (invalid inputs, outside the range, or
warming up after a restart); episodes with their leading fault or group. Stages as in
:mod:`.stages`: ``stage(ctx, state, inputs) -> (state', outputs)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..arrays import columns, nan0, prepend
from ..channels import (
    CHANNELS,
    RACK_FRACTION,
    TEMPERATURES,
    channel_names,
    describe_known,
)
from ..diagnosis import ANOMALY
from ..diagnosis import NORMAL as NORMAL_CODE
from ..explain import MISMATCH_AT, unobserved_faults, unobserved_text
from ..units import MISTAKES, PRESSURE_MISTAKES, PRESSURES
from ..units import TEXT as UNITS_TEXT
from ..validation import REASONS, TEXT, unit_hint
from .context import Context
from .noise import WIDER, comparable
from .result import Episode, StatusChange, format_time
from .state import CountState, Episode_, StatusState

UNITS_NOTE = "likely units mistake ("
"""A row's note on a likely units mistake: this, the mistake (units.MISTAKES), ")"."""
NOTES = ("", "no valid engine_speed or rack_position", "engine stopped or below idle",
         "outside the model's identified range", "warming up after a start or a gap",
         "nothing to compare: no channel the model estimates was measured (or valid)")
"""Why a row is indeterminate (its ``note``); the last is diagnose's (diagnosis.FRAME_NOTES):
a row with speed and rack alone has no evidence however long it is steady, and is not
'warming up'."""


def nothing_to_compare(ctx: Context, sen: Any, rows: np.ndarray) -> np.ndarray:
    """Of ``rows``, those on which no channel the model estimates has a valid reading (absent,
    empty or excluded, every one): no residual, nothing to compare the model with."""
    v = sen.v
    n = rows.size
    if not rows.any():
        return rows
    X = columns([v.clean.get(ch, np.nan) for ch in ctx.channels], n)
    return rows & ~np.isfinite(X).any(axis=1)
MISMATCH_NOTE = "fits no hypothesis"     # P(M = mismatch) >= MISMATCH_AT on the row


def units_of_note(text: str) -> str:
    """The units mistake a results row's ``note`` names ("kelvin" of "likely units mistake
    (kelvin)"), or "" where it names none."""
    return text[len(UNITS_NOTE):-1] if text.startswith(UNITS_NOTE) and text.endswith(")") else ""


def hysteresis(ctx: Context, st: StatusState, time: np.ndarray, clk: Any,
               determinate: np.ndarray, transient: np.ndarray, inf: dict[str, np.ndarray],
               units: np.ndarray | None = None
               ) -> tuple[StatusState, np.ndarray, np.ndarray, list[StatusChange], np.ndarray]:
    """(state', status per row, mode per row (indeterminate rows keep the mode around them),
    status changes, and per row the end of an episode split there: after a stretch without
    usable rows longer than ``episode_gap_s``, the status starts again from normal and the
    episode in progress ends at its last usable row (NaN on other rows)). A row with a likely
    units mistake (``units`` > 0) that the reasoning calls anomalous is an anomaly at once, with
    no ``on_s`` to wait: a units mistake is decided on its own rows, and a row read in the wrong
    units is never ``normal``."""
    S, thr = ctx.settings, ctx.dx.threshold
    period = clk.period
    split = clk.restart & (clk.since_usable > S.episode_gap_s)
    split_end = np.full(time.size, np.nan)
    n = time.size
    p0 = inf["p_no_fault"]
    code = inf["status"]
    below = (p0 < thr) & determinate
    above = (p0 > S.off_threshold) & determinate
    unexpl = (code == ANOMALY) & determinate
    at_once = unexpl & (units > 0) if units is not None else np.zeros(time.size, dtype=bool)
    on_rows = np.maximum(np.rint(S.on_s / period), 1)
    off_rows = np.maximum(np.rint(S.off_s / period), 1)
    mode = st.mode
    run_on, run_off, run_an = st.run_on, st.run_off, st.run_anomaly
    status = np.empty(n, dtype=object)
    modes = np.empty(n, dtype=object)
    changes: list[StatusChange] = []
    # the common chunks without a row that could change the mode (healthy rows in normal, a
    # fault's rows in fault): what the loop below gives, without the loop
    if not split.any() and not at_once.any() and (
            (mode == "normal" and not below.any() and not unexpl.any())
            or (mode == "fault" and not above.any())):
        status[:] = "indeterminate"
        status[determinate] = mode
        modes[:] = mode
        if determinate.any():          # every usable row sets its counter back to 0
            if mode == "normal":
                run_on, run_an = 0, 0
            else:
                run_off = 0
        return StatusState(mode, run_on, run_off, run_an, st.episode), status, modes, \
            changes, split_end
    for i in range(n):
        if split[i] and mode != "normal":
            split_end[i] = time[i] - clk.since_usable[i]
            changes.append(StatusChange(float(split_end[i]), mode, "normal"))
            mode, run_on, run_off, run_an = "normal", 0, 0, 0
        if not determinate[i]:
            status[i] = "indeterminate"
            modes[i] = mode
            continue
        before = mode
        quiet_t = bool(transient[i])
        if mode == "normal":
            run_on = run_on + 1 if (below[i] and not quiet_t) else 0
            run_an = run_an + 1 if (unexpl[i] and not quiet_t) else 0
            if run_on >= on_rows[i]:
                mode, run_off = "fault", 0
            elif run_an >= on_rows[i] or at_once[i]:
                mode, run_off = "anomaly", 0
        elif mode == "fault":
            run_off = run_off + 1 if above[i] else 0
            if run_off >= off_rows[i]:
                mode, run_on, run_an = "normal", 0, 0
                if at_once[i]:
                    mode, run_off = "anomaly", 0
        else:                                      # anomaly
            run_on = run_on + 1 if (below[i] and not quiet_t) else 0
            run_off = run_off + 1 if (not unexpl[i] and not below[i]) else 0
            if run_on >= on_rows[i]:
                mode, run_off = "fault", 0
            elif run_off >= off_rows[i]:
                mode, run_on, run_an = "normal", 0, 0
        if mode != before:
            changes.append(StatusChange(float(time[i]), before, mode))
        status[i] = mode
        modes[i] = mode
    new = StatusState(mode, run_on, run_off, run_an, st.episode)
    return new, status, modes, changes, split_end


def episodes(ctx: Context, st: StatusState, time: np.ndarray, status: np.ndarray,
             modes: np.ndarray, inf: dict[str, np.ndarray],
             sen_units: np.ndarray | None = None, split_end: np.ndarray | None = None
             ) -> tuple[StatusState, list[Episode]]:
    """Close and open episodes along the chunk; aggregate each episode's rows. Returns the
    state with the episode in progress and the episodes that ended in the chunk.
    ``sen_units`` (n,) the likely units mistake of each row (:mod:`fdi_expert.units`);
    ``split_end`` (n,) where an episode is split after a long gap, its end (NaN elsewhere)."""
    F = len(ctx.dx.faults)
    H = inf["posterior"].shape[1]
    out: list[Episode] = []
    n = time.size
    ep = st.episode.copy() if st.episode is not None else None
    # stretches of one mode (indeterminate rows belong to the mode around them)
    cut = prepend(True, modes[1:] != modes[:-1]) if n else np.zeros(0, dtype=bool)
    if split_end is not None:
        cut |= np.isfinite(split_end)          # a split ends the episode even into a new one
    starts = np.flatnonzero(cut)
    ends = np.append(starts[1:], n)
    for a, b in zip(starts, ends):
        m = modes[a]
        split = split_end is not None and bool(np.isfinite(split_end[a]))
        if ep is not None and (ep.kind != m or split):     # the open episode ends here
            out.append(episode_of(ctx, ep, float(split_end[a]) if split  # type: ignore[index]
                                  else float(time[a])))
            ep = None
        if m == "normal":
            continue
        if ep is None:
            ep = Episode_(m, float(time[a]), 0, [0.0] * F, [0.0] * F, [0.0] * F, [0.0] * H, {})
        rows = np.arange(a, b)[status[a:b] == m]     # determinate rows of the stretch
        if rows.size == 0:
            continue
        pf = nan0(inf["p_fault"][rows])
        ep.rows += int(rows.size)
        ep.p_sum = list(np.asarray(ep.p_sum) + pf.sum(axis=0))
        ep.p_peak = list(np.maximum(ep.p_peak, pf.max(axis=0)))
        grp = (pf @ ctx.groups.T if ctx.any_of is None       # one fault at a time: exclusive
               else nan0(inf["posterior"][rows]) @ ctx.any_of)
        ep.g_peak = list(np.maximum(ep.g_peak, grp.max(axis=0)))
        ep.post_sum = list(np.asarray(ep.post_sum) + nan0(inf["posterior"][rows]).sum(axis=0))
        units = sen_units[rows] if sen_units is not None else np.zeros(0)
        if units.any():
            ep.units = MISTAKES[int(units[units > 0][-1])]
            ep.units_rows += int(np.count_nonzero(units))
        if m == "anomaly":
            un = inf["unexplained"][rows]
            for c in np.flatnonzero((un != 0).any(axis=0)):
                last = un[:, c][un[:, c] != 0][-1]
                ep.channels[ctx.channels[c]] = "increase" if last > 0 else "decrease"
    return StatusState(st.mode, st.run_on, st.run_off, st.run_anomaly, ep), out


def fault_episodes(ctx: Context, states: tuple[StatusState, ...], time: np.ndarray, clk: Any,
                   determinate: np.ndarray, transient: np.ndarray, modes: np.ndarray,
                   inf: dict[str, np.ndarray]
                   ) -> tuple[tuple[StatusState, ...], list[Episode], list[Episode], np.ndarray]:
    """With two faults at once in the network, an episode per ambiguity group within the
    alarms: the status's hysteresis on the group's probability (P(any fault of the group)),
    on after ``on_s`` at the threshold, off after ``off_s`` below 1 - ``off_threshold``, and
    only while the status is ``fault``: a clog's episode goes on when an injector fault comes
    and the injector's has its own start. The alarm's own episodes are unchanged (an alarm
    whose probability is split between groups has no group episode). Returns the groups'
    states, the episodes that ended in the chunk, those still open (by their start), and per
    row the groups in an episode there (``F1;F3``, ``F3;F4 F5 F6``; ``""`` for none: the
    results' ``fault_groups`` column)."""
    n = time.size
    label = np.full(n, "", dtype=object)
    pf = nan0(inf["p_fault"])
    alarm = modes == "fault"
    new, ended, still = [], [], []
    quiet = np.full(n, NORMAL_CODE, dtype=np.int8)
    p_any = nan0(inf["posterior"]) @ ctx.any_of if ctx.any_of is not None else pf
    for g, members in enumerate(ctx.fault_sets):
        st = states[g] if g < len(states) else StatusState()
        pg = np.where(determinate, p_any[:, members[0]], np.nan)
        only = np.zeros_like(pf)
        only[:, members] = pf[:, members]
        sub: dict[str, np.ndarray] = {
            "p_no_fault": 1.0 - pg, "status": quiet, "p_fault": only,
            "posterior": inf["posterior"], "unexplained": np.zeros_like(inf["unexplained"])}
        st, status_g, modes_g, _ch, split_end = hysteresis(ctx, st, time, clk, determinate,
                                                           transient, sub)
        # an episode of the group only within an alarm (the group's timers run outside it)
        inside = np.where(alarm, modes_g, "normal")
        on = inside == "fault"
        if on.any():
            name = " ".join(ctx.dx.groups[ctx.dx.faults[int(members[0])]])
            label[on] = np.where(label[on] == "", name, label[on] + ";" + name)
        status_g = np.where(alarm | (status_g != "fault"), status_g, "normal")
        st, done = episodes(ctx, st, time, status_g, inside, sub, None, split_end)
        new.append(st)
        ended += done
        if st.episode is not None:
            still.append(episode_of(ctx, st.episode, None))
    ended.sort(key=lambda e: e.start)
    still.sort(key=lambda e: e.start)
    return tuple(new), ended, still, label


def episode_of(ctx: Context, ep: Episode_, end: float | None) -> Episode:
    """The episode as reported: its leading ambiguity group (the highest mean probability of a
    group: three faults the sensors cannot tell apart share the probability a lone fault holds
    alone), and in it the fault of the highest mean probability."""
    dx = ctx.dx
    if ep.kind == "anomaly" or not dx.faults:
        # an anomaly with no channel and no units mistake is the mismatch node's (the third
        # reason a row is an anomaly: Diagnoser.infer)
        return Episode(ep.start, end, ep.kind, channels=dict(ep.channels), units=ep.units,
                       mismatch=ep.kind == "anomaly" and not ep.channels and not ep.units)
    p_sum = np.asarray(ep.p_sum)
    # a fault decided without the readings of a units mistake on most of its rows says so
    # (as the report reads it from the rows' notes)
    units = ep.units if 2 * ep.units_rows >= max(ep.rows, 1) else ""
    g_sum = ctx.groups @ p_sum                   # per fault: the mean of its group, times rows
    members = np.flatnonzero(ctx.groups[int(np.argmax(g_sum))] > 0)
    k = int(members[np.argmax(p_sum[members])])
    fid = dx.faults[k]
    return Episode(ep.start, end, "fault", fid, dx.groups[fid], float(ep.p_peak[k]),
                   float(ep.g_peak[k]), dx.best_detail(fid, np.asarray(ep.post_sum)),
                   units=units)


def labels(ctx: Context, sen: Any, determinate: np.ndarray, status: np.ndarray,
           inf: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(note, top fault, its group) per row: why a row is indeterminate or which channels are
    unexplained; the most probable fault where the status is fault."""
    v, usable, ok_inputs = sen.v, sen.usable, sen.ok_inputs
    n = status.size
    note = np.full(n, "", dtype=object)
    if not determinate.all():          # (a usable, determinate row has no note)
        note[~v.ok_inputs | ~ok_inputs] = NOTES[1]
        note[ok_inputs & ~v.running] = NOTES[2]
        note[ok_inputs & v.running & ~v.inside] = NOTES[3]
        note[usable & ~determinate] = NOTES[4]
        note[nothing_to_compare(ctx, sen, usable & ~determinate)] = NOTES[5]
    unexplained = inf["unexplained"] != 0
    anomalous = (np.flatnonzero(unexplained.any(axis=1) & determinate) if unexplained.any()
                 else ())
    for i in anomalous:
        note[i] = "unexplained: " + ", ".join(
            f"{ctx.channels[c]} {'increase' if inf['unexplained'][i, c] > 0 else 'decrease'}"
            for c in np.flatnonzero(inf["unexplained"][i]))
    # a row anomalous for a units mistake says so (its results row had no reason)
    mistaken = (v.units > 0) & determinate & (note == "")
    for u in np.unique(v.units[mistaken]) if mistaken.any() else ():
        note[mistaken & (v.units == u)] = f"{UNITS_NOTE}{MISTAKES[u]})"
    # a row no hypothesis fits says so (after a units mistake, which names what to mend)
    misfit = (nan0(inf["p_mismatch"]) >= MISMATCH_AT) & determinate & (note == "")
    note[misfit] = MISMATCH_NOTE
    pf = inf["p_fault"]
    top = np.full(n, "", dtype=object)
    group = np.full(n, "", dtype=object)
    is_fault = status == "fault"
    if ctx.dx.faults and is_fault.any():
        k = np.argmax(nan0(pf[is_fault]), axis=1)
        top[is_fault] = ctx.fault_ids[k]
        group[is_fault] = ctx.fault_groups[k]
    return note, top, group


def counts(ctx: Context, st: CountState, time: np.ndarray, sen: Any, determinate: np.ndarray,
           inf: dict[str, np.ndarray], live: Any, period: np.ndarray,
           unknown: tuple[str, ...] = ()) -> CountState:
    """The counts behind the warnings, with when each was first seen (and the peaks of the
    live noise's figures); ``unknown``: channel names given that the channel table does not
    have, ignored on these rows."""
    v, usable, ok_inputs, codes = sen.v, sen.usable, sen.ok_inputs, sen.codes
    c, first, peaks = dict(st.counts), dict(st.first_seen), dict(st.peaks)
    for name in unknown:
        c[f"unknown:{name}"] = c.get(f"unknown:{name}", 0) + int(time.size)
        first.setdefault(f"unknown:{name}", float(time[0]))

    def add(key: str, mask: np.ndarray) -> None:
        k = int(np.count_nonzero(mask))
        if k:
            c[key] = c.get(key, 0) + k
            first.setdefault(key, float(time[np.argmax(mask)]))
    add("no_inputs", ~ok_inputs)
    add("outside", ok_inputs & ~v.inside)
    rack = v.clean.get("rack_position")
    out_rows = v.running & ~v.inside
    if rack is not None and out_rows.any():
        with np.errstate(invalid="ignore"):
            add("rack_fraction", out_rows & (rack > 0.0) & (rack <= 1.0))
    nothing = nothing_to_compare(ctx, sen, usable & ~determinate)
    add("nothing", nothing)
    add("warming", usable & ~determinate & ~nothing)
    add("charge_air_fallback", v.prediction.charge_air_fallback & usable)
    add("beyond_envelope", (v.prediction.distance > 0.05) & usable)
    # a channel of the knowledge base with no reading (absent, or an empty cell) on a decided
    # row: the diagnosis goes on without it, and the engineer is told (an invalid reading is
    # counted with its reason below)
    # (all the channels at once as columns; each column added as its own mask, in order)
    n = time.size
    absent = np.array([ch not in v.clean for ch in ctx.channels])
    X = columns([v.clean.get(ch, np.nan) for ch in ctx.channels], n)
    unobserved = determinate[:, None] & (absent | (~np.isfinite(X)
                                                   & (codes[:, ctx.channel_codes] == 0)))
    for q in np.flatnonzero(unobserved.any(axis=0)):
        add(f"unobserved:{ctx.channels[q]}", unobserved[:, q])
    names = tuple(CHANNELS)
    warming = usable & ~determinate
    for j in np.flatnonzero(codes.any(axis=0)):           # channels with a code at all
        col = codes[:, j]
        for r in np.unique(col[col > 0]):
            if REASONS[r] != "units":                     # counted per mistake, below
                add(f"invalid:{names[j]}:{REASONS[r]}", col == r)
            x = sen.raw.get(names[j]) if REASONS[r] == "range" else None
            if x is not None:
                # the largest reading out of range: a power in W, a pressure in kPa says so
                with np.errstate(invalid="ignore"):
                    top = float(np.nanmax(np.where(col == r, x, np.nan), initial=-np.inf))
                if np.isfinite(top):
                    key = f"range:{names[j]}"
                    peaks[key] = max(peaks.get(key, -np.inf), top)
            if REASONS[r] == "range" and warming.any() and (names[j] in TEMPERATURES
                                                              or names[j] in PRESSURES):
                # out of range while warming up: before a units mistake can be told
                add(f"warming_range:{names[j]}", (col == r) & warming)
    if v.units.any():
        for u in np.unique(v.units[v.units > 0]):
            add(f"units:{MISTAKES[u]}", (v.units == u) & usable)
    for kind, ids, p in (("sensor", ctx.dx.sensor_faults, inf["p_sensor"]),
                         ("condition", ctx.dx.condition_faults, inf["p_condition"])):
        if not ids:
            continue
        probable = p >= 0.5                              # False on NaN
        for k in np.flatnonzero(probable.any(axis=0)):
            add(f"{kind}:{ids[k]}", probable[:, k])
    # the live noise: wider than identified (same sampling), or measured because
    # identification could not (means, a logbook, another period)
    comp = comparable(ctx, float(period[0])) if period.size else np.ones(len(ctx.channels), bool)
    ready = np.isfinite(live.live) & usable[:, None]
    wider = ready & (live.scale >= WIDER)
    # the channels with something to count (all at once), then each in order
    for q in np.flatnonzero(np.where(comp, wider.any(axis=0), ready.any(axis=0))):
        ch = ctx.channels[q]
        if comp[q]:
            wide = wider[:, q]
            add(f"noise:{ch}:wider", wide)
            peaks[f"noise:{ch}"] = max(peaks.get(f"noise:{ch}", 0.0),
                                       float(live.scale[wide, q].max()))
        else:
            add(f"noise:{ch}:live", ready[:, q])
            peaks[f"noise:{ch}"] = float(live.live[ready[:, q], q][-1])
    return CountState(c, first, peaks)


def explained_by_units(counts: dict[str, int]) -> dict[str, int]:
    """Of the counts of readings out of their plausible range, how many a units mistake the
    run found explains (count key -> rows): those on the rows warming up after a start or a
    gap, before the mistake can be told there (``warming_range:<channel>``), of a temperature
    where the temperatures' unit was found wrong, of a fuel pressure where the pressures'
    was. Not a sensor problem: the logger's units. A reading out of range at another time
    stays a sensor problem."""
    temps = any(k.startswith("units:") and k.split(":")[1] not in PRESSURE_MISTAKES
                for k in counts)
    press = any(f"units:{m}" in counts for m in PRESSURE_MISTAKES)
    out = {}
    for k in counts:
        if k.startswith("invalid:") and k.endswith(":range"):
            ch = k.split(":")[1]
            if (temps and ch in TEMPERATURES) or (press and ch in PRESSURES):
                n = min(counts.get(f"warming_range:{ch}", 0), counts[k])
                if n:
                    out[k] = n
    return out


def sensor_counts(counts: dict[str, int]) -> dict[str, int]:
    """The counts that are sensor problems (``invalid:`` and ``sensor:`` keys), less the
    readings a units mistake explains (:func:`explained_by_units`); zero counts left out."""
    by_units = explained_by_units(counts)
    out = {k: n - by_units.get(k, 0) for k, n in counts.items()
           if k.startswith(("invalid:", "sensor:"))}
    return {k: n for k, n in out.items() if n > 0}


def warnings(ctx: Context, st: CountState) -> tuple[str, ...]:
    """What the monitor has seen that the engineer should know (counts so far): worded again
    only when the counts have changed since the last call (a stream's rows mostly add
    nothing)."""
    key = (tuple(st.counts.items()), tuple(st.first_seen.items()), tuple(st.peaks.items()))
    last = ctx.memo("status.warnings", lambda: [None])     # [(key, words)] of the last call
    got = last[0]                   # one read: another thread may write it meanwhile
    if got is not None and got[0] == key:
        return got[1]
    out = _warnings(ctx, st)
    last[0] = (key, out)
    return out


def _warnings(ctx: Context, st: CountState) -> tuple[str, ...]:
    c, first = st.counts, st.first_seen
    dx = ctx.dx
    out = []
    by_units = explained_by_units(c)
    if c.get("no_inputs"):
        out.append(f"{c['no_inputs']} row(s) without a valid engine_speed or rack_position: "
                   "indeterminate (a stretch longer than a gap restarts the memories; a "
                   "shorter one is rows missing)")
    if c.get("outside"):
        out.append(f"{c['outside']} row(s) outside the model's identified range or below "
                   "idle: indeterminate"
                   + (f" ({c['rack_fraction']} of them with rack_position at most 1: "
                      f"{RACK_FRACTION})" if c.get("rack_fraction") else ""))
    if c.get("nothing"):
        out.append(f"{c['nothing']} row(s) from {format_time(first['nothing'])}: no channel the "
                   "model estimates was measured (or valid): nothing to compare the model with, "
                   "indeterminate (speed and rack are its inputs; log engine_power, the fuel "
                   "pressures or the exhaust temperatures)")
    if c.get("warming"):
        out.append(f"{c['warming']} row(s) warming up: after a start or a gap the monitor "
                   f"waits {ctx.settings.hold_off_s:g} s of steady data before it decides "
                   "(for single samples use 'fdi-expert diagnose')")
    if c.get("charge_air_fallback"):
        out.append(f"{c['charge_air_fallback']} row(s) without charge_air_pressure and "
                   "charge_air_temp: the model, identified with them, used its boost map and "
                   "mean charge-air temperature instead")
    if c.get("beyond_envelope"):
        out.append(f"{c['beyond_envelope']} row(s) outside the identified envelope: the "
                   "correction fades and the uncertainty grows there")
    unknown = sorted(k.split(":", 1)[1] for k in c if k.startswith("unknown:"))
    if unknown:
        out.append(f"unknown channel(s) {', '.join(map(repr, unknown))} ignored (not in the "
                   f"channel table; known: {describe_known()})")
    # the temperatures' mistakes in one line, the most frequent named: during a change of
    # load the probes lag the model, and a row of a kelvin log may read as °F or an offset
    temp = sorted((k for k in c if k.startswith("units:")
                   and k.split(":")[1] not in PRESSURE_MISTAKES), key=lambda k: (-c[k], k))
    for key in temp[:1] + sorted(k for k in c if k.startswith("units:")
                                 and k.split(":")[1] in PRESSURE_MISTAKES):
        what = key.split(":")[1]
        kind = "fuel pressures" if what in PRESSURE_MISTAKES else "temperatures"
        others = temp[1:] if temp and key == temp[0] else []
        total = c[key] + sum(c[k] for k in others)
        since = min([first[key]] + [first[k] for k in others])
        parts = [f"{c[k]} of them read as {k.split(':')[1]}" for k in others]
        # (not only "during changes of load": near 301 °C a reading in kelvin and one in
        # °F are within a kelvin of each other, on steady rows too)
        also = (" (" + ", ".join(parts) + ": rows that mistake fits as well, where two "
                "mistakes give nearly the same readings or a probe is still settling)"
                if parts else "")
        before = max([n for k, n in by_units.items() if (k.split(":")[1] in PRESSURES)
                      == (what in PRESSURE_MISTAKES)], default=0)
        out.append(f"{total} row(s) from {format_time(since)} with a likely units "
                   f"mistake ({what}){also}: the {kind} {UNITS_TEXT[what]}; excluded, the rows "
                   "anomalous (check the logger's units and offsets)"
                   + (f"; before it was told, {before} row(s) read out of the plausible range"
                      if before else ""))
    wider = [k.split(":")[1] for k in sorted(c) if k.startswith("noise:") and
             k.endswith(":wider")]
    if wider:
        what = ", ".join(f"{ch} {st.peaks.get(f'noise:{ch}', 0.0):.1f}x" for ch in wider)
        out.append(f"the live noise is wider than identification measured ({what}): the live "
                   "figure is used for the healthy spread (never as a symptom)")
    live = [k.split(":")[1] for k in sorted(c) if k.startswith("noise:") and k.endswith(":live")]
    if live:
        u = ctx.uncertainty
        why = {"means": f"on {u.averaging_s:g}-s means", "logbook": "on a logbook (single "
               "settled samples)"}.get(u.shape, f"at another sampling period ({u.period_s:g} s)")
        what = ", ".join(f"{ch} {st.peaks.get(f'noise:{ch}', float('nan')):.3g} "
                         f"{CHANNELS[ch].unit}" for ch in live)
        out.append(f"the model was identified {why}: the fast noise of each channel is "
                   f"measured live ({what}) and used, before that the sensors' figures")
    # channels without a reading on the same rows (a logger's temperatures all missing): one
    # line for them, not one each
    alike: dict[tuple[int, float], list[str]] = {}
    for key in sorted(k for k in c if k.startswith("unobserved:")):
        alike.setdefault((c[key], first[key]), []).append(key.split(":")[1])
    for (count, since), chans in sorted(alike.items(), key=lambda kv: kv[1][0]):
        if len(chans) == 1:
            out.append(f"{chans[0]}: no reading on {count} decided row(s) from "
                       f"{format_time(since)}: diagnosed without it"
                       + unobserved_text(dx.kb, chans[0]))
            continue
        shown = sorted({h for ch in chans for h in unobserved_faults(dx.kb, ch)})
        out.append(f"{channel_names(tuple(chans))}: no reading on {count} decided row(s) from "
                   f"{format_time(since)}: diagnosed without them"
                   + (f"; {', '.join(shown)} show on them and are harder to see there"
                      if shown else ""))
    sensor = sensor_counts(c)
    for key in sorted(k for k in sensor if k.startswith("invalid:")):
        _, ch, reason = key.split(":")
        hint = unit_hint(ch, st.peaks.get(f"range:{ch}")) if reason == "range" else ""
        out.append(f"{ch}: {sensor[key]} row(s) {TEXT[reason]}"
                   + (f" (up to {st.peaks[f'range:{ch}']:g} {CHANNELS[ch].unit}{hint})" if hint
                      else "") + ": sensor problem, excluded")
    for key in sorted(k for k in c if k.startswith(("sensor:", "condition:"))):
        kind, f = key.split(":")
        what = ("not an engine fault" if kind == "sensor" else
                "operating conditions differ from identification; not an engine fault")
        out.append(f"{dx.kb.fault(f).name} probable on {c[key]} row(s) from "
                   f"{format_time(first[key])}: {what}")
    return tuple(out)
