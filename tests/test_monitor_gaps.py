"""Gaps and stops never make a fault the new normal (fdi_expert/monitor): after a gap, a stop or
an invalid stretch the evidence starts again from the healthy baseline, so that after the
hold-off the rows equal those of a run without it; an episode goes on across a short gap and
is split beyond ``episode_gap_s``."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fdi_expert import Monitor, load_diagnoser
from fdi_expert.channels import ESTIMATED, TEMPERATURES
from fdi_expert.model.simulate import load_scenario, simulate
from fdi_expert.resources import shipped

GAP_AT = 1700.0          # during the bench test's rough clog (1640-2200 s)


@pytest.fixture(scope="module")
def dx():
    return load_diagnoser()


@pytest.fixture(scope="module")
def bench(model):
    run = simulate(model, load_scenario(shipped("scenarios/paper-bench.yaml"), model))
    return run["time"], {ch: run[ch] for ch in ("engine_speed", "rack_position", *ESTIMATED)}


@pytest.fixture(scope="module")
def whole(dx, bench):
    return Monitor(dx).run(*bench)


def _equal_from(a, b, t0=1800.0, *, top=True):
    """The share of rows from t0 on (times both runs have) with the same status (and, with
    ``top``, the same top fault)."""
    ia = {t: i for i, t in enumerate(a.time)}
    rows = [(ia[t], j) for j, t in enumerate(b.time) if t >= t0 and t in ia]
    same = [a.status[i] == b.status[j] and (not top or a.top_fault[i] == b.top_fault[j])
            for i, j in rows]
    return float(np.mean(same))


def _stopped(model, t, d, start=GAP_AT, length=60.0, cool_tau=60.0, probe_tau=None):
    """The bench data with the engine stopped for ``length`` s: speed and rack 0, no power, the
    fuel pressures at the overflow valve's, the temperatures cooling towards 60 °C and heating
    again through each probe's lag once the engine runs (the model's, or ``probe_tau``: one
    per temperature channel)."""
    d = {ch: v.copy() for ch, v in d.items()}
    stop = (t >= start) & (t < start + length)
    after = t >= start + length
    d["engine_speed"][stop] = 0.0
    d["rack_position"][stop] = 0.0
    d["engine_power"][stop] = 0.0
    for ch in ("fuel_filter_inlet_pressure", "pump_inlet_pressure"):
        d[ch][stop] = 0.9
    for k, ch in enumerate(TEMPERATURES):
        t0 = d[ch][np.flatnonzero(stop)[0] - 1]
        cooled = 60.0 + (t0 - 60.0) * np.exp(-(t[stop] - start) / cool_tau)
        d[ch][stop] = cooled
        tau = model.file.sensors.tau_of(ch) if probe_tau is None else probe_tau[k]
        gap = cooled[-1] - d[ch][after][0]
        d[ch][after] = d[ch][after] + gap * np.exp(-(t[after] - t[after][0]) / tau)
    return d


def test_a_short_gap_during_a_fault_leaves_the_rows_after_it_unchanged(dx, bench, whole):
    t, d = bench
    keep = (t < GAP_AT) | (t >= GAP_AT + 5.0)
    res = Monitor(dx).run(t[keep], {ch: v[keep] for ch, v in d.items()})
    assert _equal_from(whole, res) >= 0.99
    assert [(e.fault, e.start, e.end) for e in res.episodes] == \
        [(e.fault, e.start, e.end) for e in whole.episodes]


def test_a_stop_during_a_fault_leaves_the_rows_after_it_unchanged(dx, model, bench, whole):
    t, d = bench
    res = Monitor(dx).run(t, _stopped(model, t, d))
    assert _equal_from(whole, res) >= 0.99
    # the clog's episode continues across the stop and ends when it is removed (2200 s)
    clog = [e for e in res.episodes if e.fault == "F3"]
    assert len(clog) == 1 and clog[0].end is not None and clog[0].end - 2200.0 <= 120.0
    assert not any(e.fault == "F2" for e in res.episodes), res.episodes


def test_probes_other_than_the_model_says_are_no_symptom_where_it_allows_them(model, bench):
    """A stop on a healthy engine whose thermocouples answer in 5 s and 22 s in turn, where
    the model says 10 s: a model that knows its 10 s reads the probes reheating at their own
    pace as symptoms of some cylinders. A model that could not tell its probes' time constants
    (identified on a logbook or on means) allows 5-25 s and reads each probe against the
    estimates through both ends: the rows after the stop are those of the run without it,
    as they are where the probes answer as the model says."""
    from fdi_expert import Diagnoser
    from fdi_expert.model import EngineModel

    t, d = bench
    at = 500.0                                   # healthy: the bench's faults start at 950 s
    taus = [22.0 if k % 2 else 5.0 for k in range(len(TEMPERATURES))]
    mixed = _stopped(model, t, d, start=at, probe_tau=taus)
    f = model.file
    band = EngineModel(dataclasses.replace(f, sensors=dataclasses.replace(
        f.sensors, thermocouple_tau_range_s=(5.0, 25.0))))
    kb = load_diagnoser().kb
    known, allowed = Diagnoser(model, kb), Diagnoser(band, kb)
    healthy = (t >= at + 60.0) & (t < 950.0)

    def alarms(res):
        keep = healthy[np.searchsorted(t, res.time)]
        return int(np.isin(res.status[keep], ("fault", "anomaly")).sum())

    got = Monitor(allowed).run(t, mixed)
    assert alarms(got) == 0, got.episodes
    assert _equal_from(Monitor(allowed).run(t, d), got, t0=at + 120.0) >= 0.99
    # the control: the model that knows 10 s takes the probes' own pace for symptoms
    assert alarms(Monitor(known).run(t, mixed)) > 0
    # where the probes answer as the model says, the band changes nothing after the stop
    assert _equal_from(Monitor(allowed).run(t, d),
                       Monitor(allowed).run(t, _stopped(model, t, d, start=at)),
                       t0=at + 120.0) >= 0.99


def test_a_model_with_a_range_of_time_constants_gives_the_whole_run_in_any_chunks(model, bench,
                                                                                  chunked):
    """The lags through both ends of the range are state: chunks of any size, saved and
    restored through JSON between them, give the rows of one run, across a stop."""
    from fdi_expert import Diagnoser
    from fdi_expert.model import EngineModel

    t, d = bench
    t, d = t[:1400], {ch: v[:1400] for ch, v in _stopped(model, t, d, start=500.0).items()}
    f = model.file
    dx = Diagnoser(EngineModel(dataclasses.replace(f, sensors=dataclasses.replace(
        f.sensors, thermocouple_tau_range_s=(5.0, 25.0)))), load_diagnoser().kb)
    def check(state):
        assert len(state["lag_band"]) == 2 and len(state["lag_band"][0]) == len(TEMPERATURES)
    whole, got = chunked(dx, t, d, [1, 7, 290, 3, 400, 1, 1000], check)
    assert got.status.tolist() == whole.status.tolist()
    np.testing.assert_allclose(got.evidence, whole.evidence, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.p_no_fault, whole.p_no_fault, rtol=0, atol=1e-12)


def _range(model):
    from fdi_expert import Diagnoser
    from fdi_expert.model import EngineModel

    f = model.file
    return Diagnoser(EngineModel(dataclasses.replace(f, sensors=dataclasses.replace(
        f.sensors, thermocouple_tau_range_s=(5.0, 25.0)))), load_diagnoser().kb)


def _blank_restart(t, d, after, rows):
    """``d`` with every temperature cell empty on the first ``rows`` usable rows after the
    stop that ends at ``after`` (the row at ``after`` itself reads a jump of speed)."""
    d = {ch: v.copy() for ch, v in d.items()}
    i = int(np.flatnonzero(t > after)[0])
    for ch in TEMPERATURES:
        d[ch][i:i + rows] = np.nan
    return d, i


@pytest.mark.parametrize("rows", [1, 3])
def test_a_restart_without_temperatures_starts_each_probe_from_its_first_reading(
        model, bench, rows):
    """After a stop the logger's first rows carry no temperature (the probes' module is still
    starting): each probe's lag waits for its own first reading and starts from it, as it
    would at the restart. Starting from the model's estimate read the cooled probes' reheat,
    at 5 s and 22 s where the model says 10, as a faulty injector (49 alarm rows)."""
    t, d = bench
    at = 500.0
    taus = [22.0 if k % 2 else 5.0 for k in range(len(TEMPERATURES))]
    dx = _range(model)
    blank, _i = _blank_restart(t, _stopped(model, t, d, start=at, probe_tau=taus),
                               at + 60.0, rows)
    got = Monitor(dx).run(t, blank)
    healthy = (got.time >= at + 60.0) & (got.time < 950.0)
    assert int(np.isin(got.status[healthy], ("fault", "anomaly")).sum()) == 0, got.episodes
    # the same on the model of one time constant where the probes answer as it says
    plain = _blank_restart(t, _stopped(model, t, d, start=at), at + 60.0, rows)[0]
    res = Monitor(load_diagnoser()).run(t, plain)
    keep = (res.time >= at + 60.0) & (res.time < 950.0)
    assert int(np.isin(res.status[keep], ("fault", "anomaly")).sum()) == 0, res.episodes


def test_a_probe_waiting_for_its_reading_is_state_across_chunks(model, bench):
    """A chunk that ends on the rows without temperatures after a restart: the probes that
    wait are saved in the JSON state (``lag_waiting``) and start from their reading in the
    next chunk, as in one run; one probe that never reads again waits to the end."""
    import json

    from fdi_expert.monitor.result import MonitorResult

    t, d = bench
    d = {ch: v[:1000] for ch, v in _stopped(model, t, d, start=500.0).items()}
    t = t[:1000]
    d, i = _blank_restart(t, d, 560.0, 3)
    d[TEMPERATURES[2]][i:] = np.nan                     # this probe reads no more
    for dx in (_range(model), load_diagnoser()):
        whole = Monitor(dx).run(t, d)
        mon, parts = Monitor(dx), []
        for a, b in [(0, i + 1), (i + 1, i + 2), (i + 2, t.size)]:
            parts.append(mon.update(t[a:b], {ch: v[a:b] for ch, v in d.items()}))
            state = json.loads(json.dumps(mon.state_dict(), allow_nan=False))
            if b < t.size:
                assert state["lag_waiting"] == [True] * len(TEMPERATURES)
            else:
                assert state["lag_waiting"] == [k == 2 for k in range(len(TEMPERATURES))]
            mon = Monitor.from_state(dx, state)
        got = MonitorResult.concat(parts)
        assert got.status.tolist() == whole.status.tolist()
        np.testing.assert_allclose(got.evidence, whole.evidence, rtol=0, atol=1e-12)
        np.testing.assert_allclose(got.p_no_fault, whole.p_no_fault, rtol=0, atol=1e-12)


def test_a_damaged_waiting_list_in_a_state_is_refused(model, bench):
    from fdi_expert.errors import InputError

    t, d = bench
    mon = Monitor(load_diagnoser())
    mon.update(t[:50], {ch: v[:50] for ch, v in d.items()})
    state = mon.state_dict()
    for bad in (["yes"] * len(TEMPERATURES), [True], 3):
        state["lag_waiting"] = bad
        with pytest.raises(InputError, match="damaged monitor state"):
            Monitor.from_state(load_diagnoser(), state)


def test_probes_cooled_in_a_stop_are_no_open_thermocouples_on_the_row_the_speed_jumps(
        dx, model, bench):
    """Probes that cooled below 120 °C in a stop read cold on the row where the speed jumps
    back to running (a jump faster than physics: that speed reading is itself excluded). That
    row cannot tell an open thermocouple: no probe is warned about. A probe really open, later,
    still is, on every running row."""
    t, d = bench
    cold = _stopped(model, t, d, start=500.0, cool_tau=20.0)      # down to about 77 °C
    i = int(np.flatnonzero(t >= 560.0)[0])
    assert all(cold[ch][i] < 120.0 for ch in TEMPERATURES)
    res = Monitor(dx).run(t, cold)
    assert any("jump" in w and w.startswith("engine_speed") for w in res.warnings), res.warnings
    assert not any("open or shorted" in w for w in res.warnings), res.warnings
    opened = {ch: v.copy() for ch, v in cold.items()}
    opened[TEMPERATURES[2]][t >= 700.0] = 25.0
    warned = [w for w in Monitor(dx).run(t, opened).warnings if "open or shorted" in w]
    assert len(warned) == 1 and warned[0].startswith(TEMPERATURES[2]), warned
    running = int(((t >= 700.0) & (opened["engine_speed"] > 600.0)).sum())
    assert warned[0].split(": ")[1].startswith(f"{running} row(s)"), (warned, running)


def test_a_probe_as_fast_as_the_model_allows_reheating_is_no_spike(model, bench):
    """A model that allows probes of 5-25 s: after a stop, 5 s probes cooled to about 77 °C
    reheat by 65 K and more in their first second, which is what such a probe does, not a
    sensor fault (more than the 60 K/s a spike is beyond for probes of 10 s). A spike of
    250 K on one row is still one."""
    t, d = bench
    fast = _stopped(model, t, d, start=500.0, cool_tau=20.0,
                    probe_tau=[5.0] * len(TEMPERATURES))
    i = int(np.flatnonzero(t > 560.0)[0])
    assert max(fast[ch][i + 1] - fast[ch][i] for ch in TEMPERATURES) > 60.0
    res = Monitor(_range(model)).run(t, fast)
    assert not any("jump" in w and w.split(":")[0] in TEMPERATURES for w in res.warnings), \
        res.warnings
    spiked = {ch: v.copy() for ch, v in fast.items()}
    spiked[TEMPERATURES[3]][t == 800.0] += 250.0
    warned = [w for w in Monitor(_range(model)).run(t, spiked).warnings if "jump" in w]
    assert any(w.startswith(TEMPERATURES[3]) for w in warned), warned


def test_a_long_gap_splits_the_episode(dx, bench):
    t, d = bench
    shifted = np.where(t >= GAP_AT, t + 1200.0, t)            # 20 min without rows
    res = Monitor(dx).run(shifted, d)
    clog = [e for e in res.episodes if e.fault == "F3"]
    assert len(clog) == 2, res.episodes
    assert clog[0].end == shifted[t < GAP_AT][-1]             # ends at its last usable row
    assert clog[1].start > GAP_AT + 1200.0


def test_a_gap_shorter_than_the_limit_keeps_one_episode(dx, bench):
    t, d = bench
    shifted = np.where(t >= GAP_AT, t + 300.0, t)             # 5 min without rows
    res = Monitor(dx).run(shifted, d)
    clog = [e for e in res.episodes if e.fault == "F3"]
    assert len(clog) == 1 and clog[0].start < GAP_AT < clog[0].end - 300.0


def test_a_fault_present_at_the_start_never_becomes_the_baseline(dx, bench, whole):
    """The monitor started during the rough clog: the clog is found, and after its repair no
    fault is reported from the reference the change detector would have formed on it."""
    t, d = bench
    keep = t >= GAP_AT
    res = Monitor(dx).run(t[keep], {ch: v[keep] for ch, v in d.items()})
    # the statuses follow the whole run's (the leading fault may differ for a few seconds
    # where the memories' histories differ: the clog's end and the leak's onset)
    assert _equal_from(whole, res, t0=1800.0, top=False) >= 0.99
    after = (res.time > 2400.0) & (res.time < 2595.0)         # repaired, before the leak
    assert set(res.status[after].tolist()) <= {"normal"}
