"""Monitor on the real pipeline: simulate with the model, monitor, check episodes and delays;
the stateful monitor: chunked, streamed and restored runs equal the whole-series run."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fdi_expert.channels import ESTIMATED, TEMPERATURES
from fdi_expert.diagnosis import load_diagnoser
from fdi_expert.errors import InputError
from fdi_expert.model.faults import FaultSpec
from fdi_expert.model.simulate import FaultEvent, load_scenario, simulate
from fdi_expert.monitor import Monitor, MonitorResult, MonitorSettings
from fdi_expert.resources import shipped


@pytest.fixture(scope="module")
def dx():
    return load_diagnoser()


@pytest.fixture(scope="module")
def mon(dx):
    return Monitor(dx)


def run_scenario(mon, model, name, **changes):
    from dataclasses import replace
    sc = load_scenario(shipped(f"scenarios/{name}.yaml"), model)
    if changes:
        sc = replace(sc, **changes)
    run = simulate(model, sc)
    data = {k: v for k, v in run.items() if k not in ("time", "true_fault")}
    return run, mon.run(run["time"], data)


def test_a_results_row_diagnosed_again_gives_the_monitors_posterior(mon, model, dx, tmp_path):
    """troubleshoot --results and the report diagnose a row again from its z_ and zw_ columns:
    the temperatures read with and without their shared part, mixed as the monitor mixed them
    (with z_ alone the bench's 1 % leak came back as F2 on the rows the monitor gives F6), and
    each channel's memberships as sharp as the monitor's (``monitor_slopes``)."""
    from fdi_expert.monitor.memories import SHARED_MIX
    from fdi_expert.report.html import read_results
    run, res = run_scenario(mon, model, "paper-bench")
    p = tmp_path / "r.csv"
    res.to_frame().to_csv(p, index=False)
    back = read_results(p).result
    assert back.evidence_whole is not None
    assert np.isfinite(back.evidence_whole).any()
    t = back.time
    rows = np.flatnonzero((t >= 2700) & (t < 3300) & (back.status != "indeterminate"))[::7]
    # ... and with the memberships' slopes the monitor read its evidence with
    from fdi_expert.monitor import monitor_slopes
    slope = monitor_slopes(dx, back.time)
    assert slope["pump_inlet_pressure"] > dx.kb.membership["slope"]
    for i in rows:
        z = {ch: float(back.evidence[i, c]) for c, ch in enumerate(back.channels)}
        zw = {ch: float(back.evidence_whole[i, c]) for c, ch in enumerate(back.channels)}
        d, _ = dx.assess_evidence(z, whole=zw, whole_weight=SHARED_MIX, slope=slope)
        assert d.p_no_fault == pytest.approx(res.p_no_fault[i], abs=1e-6), t[i]
        got = {r.fault: r.probability for r in d.ranking}
        for k, f in enumerate(res.faults):
            assert got[f] == pytest.approx(res.p_fault[i, k], abs=1e-6), (t[i], f)


def test_an_episode_is_named_after_its_leading_group_not_a_lone_fault(mon, model):
    """Without the power, the bench's leak moves the pressures alone at first (F2 ranks first
    there) and then every channel (the F4-F6 group): the group's three faults share what F2
    holds alone, and the episode is the group's when the group is the more probable."""
    sc = load_scenario(shipped("scenarios/paper-bench.yaml"), model)
    run = simulate(model, sc)
    data = {k: v for k, v in run.items() if k not in ("time", "true_fault", "engine_power")}
    res = mon.run(run["time"], data)
    last = res.episodes[-1]
    t = res.time
    rows = (t >= last.start) & (res.status == "fault")
    group = np.isin(res.faults, ["F4", "F5", "F6"])
    p = res.p_fault[rows]
    assert p[:, group].sum(axis=1).mean() > p[:, res.faults.index("F2")].mean()
    assert set(last.group) == {"F4", "F5", "F6"}, last


def first_fault(res, start, stop=None):
    t = res.time
    m = (t >= start) & (t < (stop if stop is not None else np.inf)) & (res.status == "fault")
    return float(t[m][0] - start) if m.any() else None


def hold(model, *, seconds=900, speed=1500.0, faults=(), seed=3):
    from fdi_expert.model.simulate import Scenario, propeller_rack
    x = float(propeller_rack(model, [speed])[0])
    t = np.arange(float(seconds))
    sc = Scenario(name="hold", seed=seed, dt_s=1.0, time=t, engine_speed=np.full(t.size, speed),
                  rack_position=np.full(t.size, x), faults=tuple(faults))
    run = simulate(model, sc)
    return t, {k: v for k, v in run.items() if k not in ("time", "true_fault")}


def test_paper_bench_finds_both_faults_and_keeps_healthy_stretches_quiet(mon, model):
    run, res = run_scenario(mon, model, "paper-bench")
    t = res.time
    assert not np.any(res.status[t < 950] == "fault")               # healthy start
    d_clog = first_fault(res, 950, 1640)                              # soft clogging, 2 %
    d_leak = first_fault(res, 2595, 3190)                             # soft leak, 1 %
    assert d_clog is not None and d_clog <= 300, d_clog
    assert d_leak is not None and d_leak <= 120, d_leak
    during = res.status[(t >= 1300) & (t < 2200)]
    assert np.mean(during == "fault") >= 0.95
    assert set(res.top_fault[(t >= 1100) & (t < 2200)]) <= {"F3", ""}
    # the 1 % leak moves the power and both pressures but its temperatures less than their
    # noise: on some of its rows a lighter fuel (F2, pressures only) ranks first (28 % of them
    # on the shipped bench); the episode is the group's, and every row of the rough leak is
    soft = res.top_fault[(t >= 2800) & (t < 3190)]
    assert np.mean(np.isin(soft, ["F4", "F5", "F6"])) >= 2 / 3
    assert set(res.top_fault[t >= 3250]) <= {"F4", "F5", "F6"}
    # the clogging episode ends within 60 s of the clog's removal: the slow memory, still
    # full of the clog the fast one has left, restarts from the fast one (96 s before)
    clog = next(e for e in res.episodes if e.fault == "F3")
    assert clog.end is not None and 2200 < clog.end <= 2200 + 60, clog
    assert not np.any(res.status[(t >= 2320) & (t < 2595)] == "fault")
    assert set(res.episodes[-1].group) == {"F4", "F5", "F6"}


def test_episode_of_a_group_says_group_and_fault_apart(mon, model):
    """The leak's episode: its group's peak, and the fault's own peak, never one for the other;
    the results carry the group of their top fault."""
    t, data = hold(model, faults=(FaultEvent(FaultSpec("F6"), 200.0, None, 0.05),))
    res = mon.run(t, data)
    ep = res.episodes[-1]
    assert ep.kind == "fault" and set(ep.group) == {"F4", "F5", "F6"}
    assert ep.peak_group_probability > 0.9
    assert ep.peak_probability < 0.6                  # F6 alone never passes 0.5 here
    assert ep.peak_probability == pytest.approx(np.nanmax(res.p_fault[:, 5]))
    d = ep.to_dict()
    assert d["peak_group_probability"] > d["peak_probability"]
    rows = res.status == "fault"
    assert set(res.group[rows]) == {"F4 F5 F6"}
    assert "F4, F5, F6 (cannot be told apart" in ep.describe({"F6": "fuel leak"})


@pytest.mark.parametrize(("spec", "sev", "expect"), [
    (FaultSpec("F3"), 0.08, {"F3"}),
    (FaultSpec("F6"), 0.05, {"F4", "F5", "F6"}),
    (FaultSpec("F1", cylinder=4, direction="decrease"), 0.05, {"F1"}),
], ids=["rough-clogging", "rough-leak", "F1-cyl4"])
def test_rough_faults_found_within_a_minute(mon, model, spec, sev, expect):
    t, data = hold(model, seconds=900, faults=(FaultEvent(spec, 300.0, None, sev),))
    res = mon.run(t, data)
    d = first_fault(res, 300)
    assert d is not None and d <= 60, d
    assert set(res.top_fault[t >= 600]) <= expect


def test_transients_of_speed_and_rack_raise_no_alarm(mon, model):
    _, res = run_scenario(mon, model, "manoeuvres")
    assert not np.any(res.status == "fault"), res.episodes
    assert res.transient.any()


def test_one_wild_sample_does_not_toggle_the_status(mon, model):
    t, data = hold(model, seconds=400)
    data["fuel_filter_inlet_pressure"] = data["fuel_filter_inlet_pressure"].copy()
    data["fuel_filter_inlet_pressure"][200] += 2.0
    res = mon.run(t, data)
    assert not np.any(res.status == "fault")


def test_blank_input_cells_restart_like_a_gap(mon, model):
    """Five blank engine_speed cells: the memories restart after them (as after a gap), and no
    episode is raised (the lag and memories do not carry stale estimates across)."""
    t, data = hold(model, seconds=1500)
    data["engine_speed"] = data["engine_speed"].copy()
    data["engine_speed"][700:705] = np.nan
    res = mon.run(t, data)
    assert not res.episodes, res.episodes
    assert np.all(res.status[700:705] == "indeterminate")
    assert set(res.note[700:705]) == {"no valid engine_speed or rack_position"}
    # the stretch after the blank cells warms up again, like the start
    assert np.all(res.status[705:735] == "indeterminate")
    assert set(res.note[705:735]) == {"warming up after a start or a gap"}
    assert any("restarts the memories" in w for w in res.warnings), res.warnings


def test_a_blank_input_cell_now_and_then_is_a_row_missing_not_a_restart(mon, model):
    """A blank engine_speed cell every 50 rows during a clog: each such row is indeterminate,
    and the others are decided as if those rows were not in the file (they restarted the
    memories each time, and 30 rows warmed up again after every one); chunked and streamed
    alike, and the warning no longer says the rack was blank too."""
    t, data = hold(model, seconds=1500, faults=(FaultEvent(FaultSpec("F3"), 600.0, None,
                                                           0.08),))
    blank = np.zeros(t.size, dtype=bool)
    blank[100::50] = True
    cut = dict(data, engine_speed=np.where(blank, np.nan, data["engine_speed"]))
    res = mon.run(t, cut)
    dropped = mon.run(t[~blank], {k: v[~blank] for k, v in data.items()})
    assert np.all(res.status[blank] == "indeterminate")
    assert list(res.status[~blank]) == list(dropped.status)
    np.testing.assert_allclose(res.p_no_fault[~blank], dropped.p_no_fault, rtol=0, atol=1e-12)
    assert [(e.start, e.fault) for e in res.episodes] == [(e.start, e.fault)
                                                          for e in dropped.episodes]
    assert any(w.startswith(f"{int(blank.sum())} row(s) without a valid engine_speed or "
                            "rack_position") for w in res.warnings), res.warnings
    m = Monitor(mon.dx)
    rows = [m.update(t[i], {ch: v[i] for ch, v in cut.items()}) for i in range(t.size)]
    assert list(MonitorResult.concat(rows).status) == list(res.status)


def test_a_series_too_short_to_decide_says_so(mon, model):
    """Five rows of an 8 % clog: the monitor cannot decide yet (it warms up after a start) and
    says so: indeterminate with a reason and a warning, never 'normal'."""
    t, data = hold(model, seconds=5, faults=(FaultEvent(FaultSpec("F3"), 0.0, None, 0.08),))
    res = mon.run(t, data)
    assert list(res.status) == ["indeterminate"] * 5
    assert set(res.note) == {"warming up after a start or a gap"}
    assert any("warming up" in w and "diagnose" in w for w in res.warnings)
    # a single row of it, as a snapshot, is a fault
    d = mon.dx.diagnose({ch: float(v[2]) for ch, v in data.items()})
    assert d.status == "fault" and d.ranking[0].fault == "F3"


def test_gap_restarts_and_raises_no_alarm(mon, model):
    t, data = hold(model, seconds=1200)
    t = t.copy()
    t[600:] += 3600.0                                   # an hour without data
    res = mon.run(t, data)
    assert not res.episodes
    assert np.all(res.status[600:630] == "indeterminate")


@pytest.mark.parametrize("dt", [0.2, 5.0], ids=["5Hz", "0.2Hz"])
def test_other_sampling_rates_use_the_same_times(mon, model, dt):
    from fdi_expert.model.simulate import Scenario, propeller_rack
    n = int(1200 / dt)
    x = float(propeller_rack(model, [1500.0])[0])
    t = np.arange(n) * dt
    sc = Scenario(name="x", seed=5, dt_s=dt, time=t, engine_speed=np.full(n, 1500.0),
                  rack_position=np.full(n, x),
                  faults=(FaultEvent(FaultSpec("F3"), 600.0, None, 0.08),))
    run = simulate(model, sc)
    res = mon.run(t, {k: v for k, v in run.items() if k not in ("time", "true_fault")})
    assert not np.any(res.status[t < 600] == "fault")
    d = first_fault(res, 600)
    assert d is not None and d <= 60, d


def test_a_power_drop_alone_is_an_unexplained_anomaly(mon, model):
    t, data = hold(model, seconds=900)
    data["engine_power"] = data["engine_power"].copy()
    data["engine_power"][400:] *= 0.95
    res = mon.run(t, data)
    assert not np.any(res.status[t < 400] != np.where(t[t < 400] <= 30, "indeterminate",
                                                     "normal"))
    assert np.any(res.status[t >= 400] == "anomaly")
    ep = next(e for e in res.episodes if e.kind == "anomaly")
    assert ep.channels == {"engine_power": "decrease"}
    assert any(n.startswith("unexplained: engine_power decrease") for n in res.note[t >= 500])


# -- the stateful monitor -------------------------------------------------------------------

def _bench(model):
    sc = load_scenario(shipped("scenarios/paper-bench.yaml"), model)
    run = simulate(model, sc)
    return run["time"], {k: v for k, v in run.items() if k not in ("time", "true_fault")}


def _equal(a: MonitorResult, b: MonitorResult):
    assert np.array_equal(a.status, b.status)
    for name in ("p_no_fault", "p_fault", "p_sensor", "p_condition", "evidence"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.array_equal(np.isnan(x), np.isnan(y)), name
        assert np.nanmax(np.abs(x - y), initial=0.0) <= 1e-12, name
    assert np.array_equal(a.top_fault, b.top_fault) and np.array_equal(a.note, b.note)
    # episodes: the same, their probabilities (posteriors) to 1e-12 like the rows' (the BLAS
    # may sum a product of one row and of many rows in another order)
    assert len(a.episodes) == len(b.episodes)
    for ea, eb in zip(a.episodes, b.episodes):
        da, db = ea.to_dict(), eb.to_dict()
        assert da.keys() == db.keys()
        for k in da:
            if isinstance(da[k], float) and isinstance(db[k], float):
                assert da[k] == pytest.approx(db[k], rel=0, abs=1e-12), k
            else:
                assert da[k] == db[k], k


@pytest.fixture(scope="module")
def bench(model, mon):
    t, data = _bench(model)
    t = t.copy()
    t[3000:] += 20.0                                    # a gap
    data = {k: v.copy() for k, v in data.items()}
    data["rack_position"][1500:1503] = np.nan           # invalid inputs
    data["pump_inlet_pressure"][2300:2340] = np.nan     # one channel's outage, then back
    data["exhaust_temp_cyl4"][2500:2502] = np.nan       # and a shorter one
    return t, data, mon.run(t, data)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.integers(1, 1200), min_size=1, max_size=40), st.integers(0, 3))
def test_any_chunking_and_restores_give_the_whole_run(bench, dx, sizes, restore_every):
    t, data, whole = bench
    mon = Monitor(dx)
    parts, a, k = [], 0, 0
    while a < t.size:
        b = min(a + sizes[k % len(sizes)], t.size)
        parts.append(mon.update(t[a:b], {ch: v[a:b] for ch, v in data.items()}))
        a, k = b, k + 1
        if restore_every and k % restore_every == 0:      # save and restore through JSON
            state = json.loads(json.dumps(mon.state_dict(), allow_nan=False))
            mon = Monitor.from_state(dx, state)
    _equal(MonitorResult.concat(parts), whole)


def test_row_by_row_updates_give_the_whole_run(model, dx):
    t, data = hold(model, seconds=400, faults=(FaultEvent(FaultSpec("F3"), 200.0, None, 0.08),))
    whole = Monitor(dx).run(t, data)
    mon = Monitor(dx)
    rows = [mon.update(float(t[i]), {ch: float(v[i]) for ch, v in data.items()})
            for i in range(t.size)]
    _equal(MonitorResult.concat(rows), whole)


def test_state_is_versioned_plain_json_and_checked_on_restore(dx, model, tmp_path):
    t, data = hold(model, seconds=120)
    mon = Monitor(dx)
    mon.update(t, data)
    state = mon.state_dict()
    text = json.dumps(state, allow_nan=False)
    assert state["kind"] == "fdi-expert-monitor-state" and state["version"] == 2
    assert state["identity"]["model_sha256"] == dx.model.file.sha256
    other = Monitor(dx, MonitorSettings(on_s=20.0))
    with pytest.raises(InputError, match=r"state was saved with settings"):
        other.load_state(json.loads(text))
    with pytest.raises(InputError, match=r"not a monitor state"):
        mon.load_state({"kind": "something else"})
    with pytest.raises(InputError, match=r"state version 99 is not supported"):
        mon.load_state({**state, "version": 99})
    bad = {**state, "y": "nonsense"}
    with pytest.raises(InputError, match=r"damaged monitor state"):
        mon.load_state(bad)
    # damaged parts are named, never a traceback at load or at the next rows (helper-32)
    for damage, match in [({"units": []}, r"units: expected \[code, shift\]"),
                          ({"last_time": None, "dts": None}, r"damaged monitor state"),
                          ({"seen": [0.0] * 3}, r"seen of the wrong size"),
                          ({"units": [99, 0.0]}, r"units: code 99 is none of the units"),
                          ({"units": [1e308, 0.0]}, r"damaged monitor state"),
                          ({"noise": {**state["noise"], "k": [10 ** 30] * len(
                              state["noise"]["k"])}}, r"counts of the wrong size or value")]:
        with pytest.raises(InputError, match=match):
            Monitor(dx).load_state({**state, **damage})
    gone = dict(state)
    del gone["last_time"]
    with pytest.raises(InputError, match=r"the key 'last_time' is missing"):
        Monitor(dx).load_state(gone)
    # a state saved before a setting existed (white_slope) resumes with its default; with the
    # setting given otherwise it is refused
    old = json.loads(text)
    del old["identity"]["settings"]["white_slope"]
    Monitor(dx).load_state(old)
    with pytest.raises(InputError, match=r"state was saved with settings"):
        Monitor(dx, MonitorSettings(white_slope=1.0)).load_state(old)


@pytest.mark.parametrize(("time", "samples", "match"), [
    ([0, 1, 2], {"engine_speed": [1500, 1500]}, r"samples\['engine_speed'\]: 2 value\(s\) for 3"),
    ([2, 1, 0], {"engine_speed": [1500] * 3}, r"time\[1\]: 1 does not increase"),
    ([0, float("nan")], {"engine_speed": [1500] * 2}, r"time\[1\]: expected a finite number"),
    ("soon", {"engine_speed": [1500]}, r"time: expected seconds"),
    ([0, 1], {"engine_speed": ["fast", 1]}, r"column engine_speed: 'fast' is not a number"),
    ([0, 1], [1500, 1500], r"samples: expected a mapping"),
], ids=["lengths", "decreasing", "nan-time", "text-time", "text-value", "not-mapping"])
def test_bad_input_to_the_library_is_an_input_error(dx, time, samples, match):
    with pytest.raises(InputError, match=match):
        Monitor(dx).update(time, samples)
    with pytest.raises(InputError, match=match):
        Monitor(dx).run(time, samples)


def test_a_channel_without_readings_is_told_never_a_silent_normal(dx, model):
    """A channel absent from the data, or one whose readings stop (empty cells from 120 s): the
    diagnosis goes on without it, and a warning says which channel, on how many decided rows,
    from when, and which faults show on it; chunked and streamed alike. A run with every
    channel read says nothing of the kind."""
    t, data = hold(model, seconds=300)
    full = Monitor(dx).run(t, data)
    assert not any("no reading" in w for w in full.warnings), full.warnings
    without = Monitor(dx).run(t, {k: v for k, v in data.items() if k != "engine_power"})
    (w,) = [w for w in without.warnings if "no reading" in w]
    assert w.startswith("engine_power: no reading on ") and "diagnosed without it" in w, w
    assert "F1" in w and "F4" in w and "are harder to see there" in w, w
    dies = dict(data, pump_inlet_pressure=np.where(t >= t[0] + 120, np.nan,
                                                   data["pump_inlet_pressure"]))
    whole = Monitor(dx).run(t, dies)
    (w,) = [w for w in whole.warnings if "no reading" in w]
    assert w.startswith(f"pump_inlet_pressure: no reading on {int(np.sum(t >= t[0] + 120))} "
                        "decided row(s) from "), w
    mon = Monitor(dx)
    rows = [mon.update(t[i], {ch: v[i] for ch, v in dies.items()}) for i in range(t.size)]
    assert MonitorResult.concat(rows).warnings == whole.warnings
    # every temperature missing: one line for them, not eight alike
    temps = Monitor(dx).run(t, {k: v for k, v in data.items() if k not in TEMPERATURES})
    (w,) = [w for w in temps.warnings if "no reading" in w]
    assert w.startswith("exhaust_temp_cyl1..6, turbine_inlet_temp_flywheel, "
                        "turbine_inlet_temp_gear: no reading on "), w
    assert "diagnosed without them; " in w and "F1" in w and "show on them" in w, w


def test_a_channel_whose_readings_stop_is_no_evidence_after_a_gap_of_its_own(dx, model):
    """The paper's bench test with every temperature blank from 600 s (a logger losing a
    card): after its own gap (``gap_factor`` sampling periods, at least ``hold_off_s``) without
    a reading a channel's memories are no evidence (its evidence column empty, not its last
    value), so the rows from then on, the episodes and the faults named are those of the run
    without the temperatures at all, which names the leak's group (F4, F5, F6), not
    contaminated fuel. A channel missing for less than that (a slower logger) goes on."""
    from fdi_expert.channels import TEMPERATURES
    t, data = _bench(model)
    gone = dict(data, **{ch: np.where(t >= 600, np.nan, data[ch]) for ch in TEMPERATURES})
    none = {k: v for k, v in data.items() if k not in TEMPERATURES}
    a, b = Monitor(dx).run(t, gone), Monitor(dx).run(t, none)
    cols = [a.channels.index(ch) for ch in TEMPERATURES]
    late = t > 600 + 30.0                               # hold_off_s: 30 s at 1 Hz
    assert np.isnan(a.evidence[np.ix_(late, cols)]).all()
    assert not np.isnan(a.evidence[np.ix_((t > 100) & (t <= 629), cols)]).any()
    # the leak's episode (from about 2650 s): named as without the temperatures
    (ea,), (eb,) = ([e for e in r.episodes if e.start > 2500] for r in (a, b))
    assert ea.start == eb.start and ea.fault == eb.fault and ea.group == eb.group, (ea, eb)
    assert "F6" in (ea.group or ()) or ea.fault in ("F4", "F5", "F6"), ea
    assert np.array_equal(a.status[t >= 1000], b.status[t >= 1000])
    # a 20 s hole is carried over; a 60 s outage is a gap of the channel's own (chunked and
    # streamed alike)
    out = dict(data, pump_inlet_pressure=np.where((t >= 300) & (t < 360), np.nan,
                                                  data["pump_inlet_pressure"]),
               exhaust_temp_cyl2=np.where((t >= 300) & (t < 320), np.nan,
                                          data["exhaust_temp_cyl2"]))
    r = Monitor(dx).run(t, out)
    jp, j2 = r.channels.index("pump_inlet_pressure"), r.channels.index("exhaust_temp_cyl2")
    assert np.isnan(r.evidence[(t > 330) & (t < 360), jp]).all()
    assert np.isfinite(r.evidence[(t >= 300) & (t < 320), j2]).all()
    first = Monitor(dx).run(t[:700], {ch: v[:700] for ch, v in out.items()})
    mon = Monitor(dx)
    rows = [mon.update(t[i:i + 7], {ch: v[i:i + 7] for ch, v in out.items()})
            for i in range(0, 700, 7)]
    _equal(MonitorResult.concat(rows), first)
    few = Monitor(dx).run(t[:420], {ch: v[:420] for ch, v in out.items()})
    mon = Monitor(dx)
    rows = [mon.update(float(t[i]), {ch: float(v[i]) for ch, v in out.items()})
            for i in range(420)]
    _equal(MonitorResult.concat(rows), few)                 # one sample at a time


def test_a_channel_back_after_its_own_gap_starts_its_memories_again(dx, model):
    """A filter clogged 8 % from 100 s and changed at 380 s, while both fuel pressures were
    not logged (300-400 s): when they read again their memories start from the readings, not
    from the clog they last saw, so the filter pressure's evidence is back inside the symptom
    threshold within seconds (carried over, the slow memory held the clog for minutes)."""
    t, data = hold(model, seconds=700, faults=(FaultEvent(FaultSpec("F3"), 100.0, 380.0, 0.08),))
    P = ("fuel_filter_inlet_pressure", "pump_inlet_pressure")
    out = dict(data, **{ch: np.where((t >= 300) & (t < 400), np.nan, data[ch]) for ch in P})
    r = Monitor(dx).run(t, out)
    j = r.channels.index("fuel_filter_inlet_pressure")
    thr = dx.kb.membership["threshold_z"]
    assert np.nanmax(r.evidence[(t > 250) & (t < 300), j]) > 3 * thr      # the clog, seen
    back = (t >= t[0] + 400) & (t < t[0] + 420)
    assert np.all(np.abs(r.evidence[back, j][5:]) < thr), r.evidence[back, j]


@pytest.mark.parametrize("every", [6, 10])
def test_a_channel_logged_more_slowly_than_the_rows_keeps_its_memories(dx, model, every):
    """Both fuel pressures read on one row in 6 (or 10) of a 1 Hz log, a slower logger: a
    filter clogging 3 % from 300 s is still found (the gaps between readings are shorter than
    the channel's own gap: the memories are kept between them, never restarted)."""
    t, data = hold(model, seconds=900, faults=(FaultEvent(FaultSpec("F3"), 300.0, None, 0.03),))
    skip = (np.arange(t.size) % every) != 0
    for ch in ("fuel_filter_inlet_pressure", "pump_inlet_pressure"):
        data[ch] = np.where(skip, np.nan, data[ch])
    r = Monitor(dx).run(t, data)
    assert np.mean(r.status[t >= 700] == "fault") == 1.0
    assert set(r.top_fault[t >= 700]) == {"F3"}


def test_a_rack_logged_as_a_fraction_is_hinted(dx, model):
    """Every row outside the identified range because the rack is logged 0-1: the warning
    says so (as identify and diagnose do)."""
    t, data = hold(model, seconds=60)
    res = Monitor(dx).run(t, dict(data, rack_position=data["rack_position"] / 100.0))
    (w,) = [w for w in res.warnings if "outside the model's identified range" in w]
    assert f"({t.size} of them with rack_position at most 1: a fraction of travel? it is in % " \
        "of travel, 0-100)" in w, w


def test_a_source_error_mask_is_a_sensor_problem_never_a_value(dx, model):
    """The J1939 decoder's "error" status reaches the monitor as a mask: those rows of the
    channel are a sensor problem (reason j1939_error) whatever value is beside them, chunked
    or streamed alike."""
    t, data = hold(model, seconds=200)
    mask = np.zeros(t.size, dtype=bool)
    mask[100:110] = True
    data["exhaust_temp_cyl3"] = np.where(mask, 480.0, data["exhaust_temp_cyl3"])  # plausible
    whole = Monitor(dx).run(t, data, errors={"exhaust_temp_cyl3": mask})
    assert "exhaust_temp_cyl3: 10 row(s) the J1939 'error' indicator (the sensor or its ECU " \
        "reports a fault): sensor problem, excluded" in whole.warnings, whole.warnings
    assert not np.any(whole.status == "fault")
    mon = Monitor(dx)
    rows = [mon.update(t[i], {ch: v[i] for ch, v in data.items()},
                       errors={"exhaust_temp_cyl3": bool(mask[i])}) for i in range(t.size)]
    streamed = MonitorResult.concat(rows)
    assert list(streamed.status) == list(whole.status)
    assert streamed.warnings == whole.warnings
    assert not any("J1939" in w for w in Monitor(dx).run(t, data).warnings)


@pytest.mark.parametrize(("errors", "match"), [
    ({"oil_pressure": [True, False]}, r"errors\['oil_pressure'\]: unknown channel"),
    ({"engine_speed": [1, 0]}, r"errors\['engine_speed'\]: expected one true/false per time"),
    ({"engine_speed": [True]}, r"errors\['engine_speed'\]: expected one true/false per time "
                               r"\(2\), got bool of shape \(1,\)"),
    ([True, False], r"errors: expected a mapping of channel -> bools, got list"),
], ids=["unknown-channel", "not-bools", "length", "not-mapping"])
def test_a_bad_error_mask_is_an_input_error(dx, errors, match):
    with pytest.raises(InputError, match=match):
        Monitor(dx).update([0.0, 1.0], {"engine_speed": [1500.0] * 2}, errors=errors)


def test_a_stream_is_told_each_new_thing_once_and_of_unknown_channels(dx, model):
    """MonitorResult.warnings repeats every count on every update; new_warnings gives what first
    appeared in those rows, once. A name the channel table does not have is warned of (it was
    dropped silently)."""
    t, data = hold(model, seconds=120)
    mon = Monitor(dx)
    seen: list[str] = []
    for i in range(t.size):
        res = mon.update(t[i], {**{ch: v[i] for ch, v in data.items()}, "oil_pressure": 4.2})
        seen += res.new_warnings
        assert set(res.new_warnings) <= set(res.warnings)
    unknown = [w for w in seen if w.startswith("unknown channel(s) 'oil_pressure' ignored (not "
                                               "in the channel table; known: engine_speed")]
    assert len(unknown) == 1 and len(seen) == len(set(seen))
    assert sum("warming up" in w for w in seen) == 1
    assert any("warming up" in w for w in res.warnings) and unknown[0] in res.warnings
    assert res.new_warnings == ()                        # nothing new in the last row
    whole = Monitor(dx).run(t, {**data, "oil_pressure": np.full(t.size, 4.2)})
    assert whole.new_warnings == whole.warnings            # a whole run: all of it is new


def test_list_times_and_scalars_are_accepted(dx):
    mon = Monitor(dx)
    res = mon.run([0.0, 1.0, 2.0], {"engine_speed": [1500.0] * 3, "rack_position": [70.0] * 3})
    assert len(res) == 3
    mon.update(2.0, {"engine_speed": 1500.0})   # run() left the stream state untouched
    with pytest.raises(InputError, match=r"time\[0\]: 2 is not after the last time fed"):
        mon.update(2.0, {"engine_speed": 1500.0})


def test_cli_monitor_writes_the_contract_columns_and_a_plot(run_cli, tmp_path, model):
    t, data = _bench(model)
    from fdi_expert.io.series import write_csv
    series = tmp_path / "bench.csv"
    write_csv(series, {"time": t, **data})
    out, fig = tmp_path / "r.csv", tmp_path / "r.png"
    code, _, err = run_cli("monitor", series, "--out", out, "--plot", fig, "--format", "json")
    assert code == 0, err
    import pandas as pd
    df = pd.read_csv(out)
    assert list(df.columns[:10]) == ["time", "status", "p_no_fault", "p_F1", "p_F2", "p_F3",
                                     "p_F4", "p_F5", "p_F6", "top_fault"]
    assert "group" in df.columns and len(df) == t.size
    assert fig.stat().st_size > 10_000


def test_the_json_summary_of_iso_input_gives_the_episodes_clock_times(run_cli, tmp_path,
                                                                       model):
    """The paper bench with ISO 8601 times from 06:00: the JSON summary's episodes keep
    ``start``/``end`` in seconds from the first row, as the results do, and give the clock
    times the text prints (``start_time``, ``end_time``, with ``time_origin``); a file starting
    at 00:00 would otherwise give the same JSON. Seconds input has no such fields."""
    import json

    import pandas as pd

    from fdi_expert.io.series import write_csv
    t, data = _bench(model)
    iso = (pd.Timestamp("2026-03-01T06:00:00Z") + pd.to_timedelta(t, unit="s")).strftime(
        "%Y-%m-%dT%H:%M:%SZ")
    p = tmp_path / "iso.csv"
    pd.DataFrame({"time": iso, **data}).to_csv(p, index=False)
    code, out, err = run_cli("monitor", p, "--out", tmp_path / "r.csv", "--format", "json")
    assert code == 0, err
    d = json.loads(out)
    assert d["time_origin"].startswith("2026-03-01T06:00:00")
    (clog, *_) = d["episodes"]
    assert clog["start"] == 1019.0 and clog["start_time"].startswith("2026-03-01T06:16:59")
    assert clog["end_time"].startswith("2026-03-01T06:37:37")      # 2257 s
    assert d["episodes"][-1]["end"] is None and d["episodes"][-1]["end_time"] is None
    s = tmp_path / "s.csv"
    write_csv(s, {"time": t, **data})
    code, out, err = run_cli("monitor", s, "--out", tmp_path / "r2.csv", "--format", "json")
    d = json.loads(out)
    assert "time_origin" not in d and "start_time" not in d["episodes"][0]


def test_a_plot_of_a_resumed_run_with_no_new_row_is_said_not_written(run_cli, tmp_path, model):
    """A resumed run whose rows the state already covers decides nothing: ``--plot`` writes
    no figure and a warning says so (before: exit 0, no file, no word)."""
    from fdi_expert.io.series import write_csv
    t, data = hold(model, seconds=120)
    p = tmp_path / "h.csv"
    write_csv(p, {"time": t, **data})
    args = ("monitor", p, "--out", tmp_path / "r.csv", "--state", tmp_path / "st.json")
    code, _, err = run_cli(*args)
    assert code == 0, err
    code, _, err = run_cli(*args, "--plot", tmp_path / "again.png")
    assert code == 0, err
    assert "--plot: no row decided in this run" in err and "not written" in err
    assert not (tmp_path / "again.png").exists()


def test_iso_times_come_back_as_given(run_cli, tmp_path, model):
    import pandas as pd
    t, data = hold(model, seconds=120)
    iso = pd.date_range("2026-12-01T00:00:00Z", periods=t.size, freq="s").strftime(
        "%Y-%m-%dT%H:%M:%SZ")
    df = pd.DataFrame({"time": iso, **data})
    p = tmp_path / "iso.csv"
    df.to_csv(p, index=False)
    out = tmp_path / "r.csv"
    code, _, err = run_cli("monitor", p, "--out", out)
    assert code == 0, err
    back = pd.read_csv(out)
    assert list(back["time"]) == list(iso)


def test_a_load_step_at_light_load_is_no_dead_thermocouple(dx, model, tmp_path):
    """900 rpm at 30 % rack, then 42 % within 10 s: the probes lag the estimate, which jumps
    above them by more than the dead check's margin while they still read below 120 °C; read
    against the estimate through the lag they are lagging, not open: no sensor problem."""
    from fdi_expert.model.simulate import load_scenario
    sc = tmp_path / "step.yaml"
    sc.write_text("schema_version: 1\nkind: fdi-expert-scenario\nname: step\nseed: 3\n"
                  "dt_s: 1.0\nprofile:\n"
                  "  - {hold: 200, engine_speed: 900, rack_position: 30}\n"
                  "  - {ramp: 10, engine_speed: 900, rack_position: 42}\n"
                  "  - {hold: 200, engine_speed: 900, rack_position: 42}\n"
                  "noise: true\nlag: true\n")
    run = simulate(model, load_scenario(sc, model))
    res = Monitor(dx).run(run["time"], {k: v for k, v in run.items()
                                        if k not in ("time", "true_fault")})
    assert not any("ambient reading" in w or "sensor problem" in w for w in res.warnings), \
        res.warnings
    assert not any("no reading" in w for w in res.warnings), res.warnings


@pytest.mark.parametrize("name", ["alarm_sigma", "clip_z", "change_alarm_sigma"])
def test_a_setting_the_monitor_divides_by_must_be_above_zero(name):
    """0 was accepted ('expected >= 0') and the first run divided by it."""
    from fdi_expert.errors import InputError
    with pytest.raises(InputError, match=rf"MonitorSettings\.{name}: expected a number > 0"):
        MonitorSettings(**{name: 0})


@pytest.mark.parametrize("channel, factor, hint", [
    ("engine_power", 1000.0, "in W? this channel is in kW"),
    ("pump_inlet_pressure", 100.0, "in kPa"),
])
def test_a_reading_out_of_range_in_a_smaller_unit_is_named_so(model, dx, channel, factor, hint):
    """A power logged in W (a pressure in kPa) is out of its plausible range on every row: the
    warning gives the largest reading and the unit it looks like, as diagnose does."""
    t, data = _bench(model)
    t, data = t[:600], {k: v[:600].copy() for k, v in data.items()}
    data[channel] = data[channel] * factor
    res = Monitor(dx).run(t, data)
    (w,) = [w for w in res.warnings if w.startswith(f"{channel}: ") and "plausible" in w]
    assert hint in w and "up to" in w, w
    # the same rows in chunks (the peak kept in the counts' state) say the same
    mon = Monitor(dx)
    for a in range(0, 600, 150):
        mon.update(t[a:a + 150], {k: v[a:a + 150] for k, v in data.items()})
    assert w in mon.warnings(), mon.warnings()


def test_the_plot_of_a_resumed_run_shades_an_episode_from_its_own_first_row(dx, model):
    """A run resumed inside an episode (the paper bench's clog, resumed at 1500 s): the plot of
    the rows after the restart shades the episode from their first row, not from its start
    before them (which widened the axes to an empty stretch), and its label says when it
    began."""
    pytest.importorskip("matplotlib")
    from fdi_expert.report.plot import monitor_figure
    run = simulate(model, load_scenario(shipped("scenarios/paper-bench.yaml"), model))
    keys = ("engine_speed", "rack_position", *ESTIMATED)
    first = Monitor(dx)
    a = run["time"] < 1500.0
    first.update(run["time"][a], {k: run[k][a] for k in keys})
    resumed = Monitor.from_state(dx, json.loads(json.dumps(first.state_dict())))
    res = resumed.update(run["time"][~a], {k: run[k][~a] for k in keys})
    (ep,) = [e for e in res.episodes if e.start < 1500.0]
    fig = monitor_figure(res, threshold_z=3.0)
    for ax in fig.axes:
        for p in ax.patches:
            x0 = p.get_x() if hasattr(p, "get_x") else np.asarray(p.get_xy())[:, 0].min()
            assert x0 >= res.time[0] - 1e-9, x0
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert any(f"(since {ep.start:g} s, before these rows)" in t for t in texts), texts


def test_memberships_are_sharper_where_the_memories_average_white_noise(dx):
    """The pressures' and the power's memories average white noise (no wander on the shipped
    model): their memberships' slope is ``white_slope`` times the knowledge base's; the
    temperatures' memories are mostly wander, and keep the knowledge base's own."""
    kb_slope = dx.kb.membership["slope"]
    ctx = Monitor(dx).ctx
    s = dict(zip(ctx.channels, ctx.slopes(1.0)))
    for ch in ("engine_power", "fuel_filter_inlet_pressure", "pump_inlet_pressure"):
        assert s[ch] == pytest.approx(2.0 * kb_slope), ch
    for ch in TEMPERATURES:
        assert s[ch] == kb_slope, (ch, s[ch])
    flat = Monitor(dx, MonitorSettings(white_slope=1.0)).ctx.slopes(1.0)
    assert np.all(flat == kb_slope)
    # only where a memory averages: rows 10 s apart still do, one row in 10 min is a snapshot
    # (review helper-34: every channel was sharpened there, the turbine inlets to 3.9)
    at = {p: dict(zip(ctx.channels, ctx.slopes(p))) for p in (10.0, 60.0, 600.0)}
    assert at[10.0]["pump_inlet_pressure"] == pytest.approx(2.0 * kb_slope)
    assert kb_slope < at[60.0]["pump_inlet_pressure"] < 2.0 * kb_slope
    assert all(v == pytest.approx(kb_slope) for v in at[600.0].values()), at[600.0]
    with pytest.raises(InputError, match=r"MonitorSettings\.white_slope: expected a number > 0"):
        MonitorSettings(white_slope=0)


def test_the_sharper_slope_finds_the_benchs_soft_clog_sooner_and_nothing_in_health(dx, model):
    """The paper bench read with the knowledge base's slope everywhere (``white_slope`` 1) and
    with the default: the soft clog (2 %) is found sooner, the healthy stretches stay quiet in
    both, and with a white slope of 1 the rows are diagnosed exactly as the knowledge base's
    memberships read the monitor's evidence."""
    run = simulate(model, load_scenario(shipped("scenarios/paper-bench.yaml"), model))
    data = {k: v for k, v in run.items() if k not in ("time", "true_fault")}
    flat = Monitor(dx, MonitorSettings(white_slope=1.0)).run(run["time"], data)
    sharp = Monitor(dx).run(run["time"], data)
    d_flat, d_sharp = first_fault(flat, 950, 1640), first_fault(sharp, 950, 1640)
    assert d_sharp is not None and (d_flat is None or d_sharp < d_flat), (d_flat, d_sharp)
    t = sharp.time
    for res in (flat, sharp):
        assert not np.any(res.status[t < 950] == "fault")
        assert not np.any(res.status[(t >= 2320) & (t < 2595)] == "fault")
    # white_slope 1: the knowledge base's memberships of the monitor's own evidence
    from fdi_expert.monitor.memories import SHARED_MIX
    rows = np.flatnonzero(flat.status != "indeterminate")[::97]
    z = flat.evidence[rows]
    zw = flat.evidence_whole[rows]
    w = np.where(np.isfinite(zw), SHARED_MIX, 0.0)
    again = dx.infer(z, np.ones(rows.size, dtype=bool), alternative=(zw, w))
    np.testing.assert_allclose(again["p_no_fault"], flat.p_no_fault[rows], rtol=0, atol=1e-12)


def test_a_damaged_episode_in_a_saved_state_is_refused_at_load(dx, model):
    """A state saved inside the bench's clog episode, its per-fault sums cut to three values:
    refused when loaded (it was accepted, and the next rows raised a numpy broadcast error)."""
    run = simulate(model, load_scenario(shipped("scenarios/paper-bench.yaml"), model))
    keep = run["time"] < 1300
    mon = Monitor(dx)
    mon.update(run["time"][keep], {k: v[keep] for k, v in run.items()
                                   if k not in ("time", "true_fault")})
    state = mon.state_dict()
    assert state["episode"] is not None
    Monitor(dx).load_state(state)
    bad = {**state, "episode": {**state["episode"], "p_sum": [1.0, 2.0, 3.0]}}
    with pytest.raises(InputError, match=r"episode of the wrong size"):
        Monitor(dx).load_state(bad)


def test_a_series_of_speed_and_rack_alone_has_nothing_to_compare_not_warming_up(
        model, dx, tmp_path, run_cli):
    """A log with only time, engine_speed and rack_position (trial 32, D): every row was
    'warming up' and no warning said that no channel the model estimates was there (one
    missing channel is named). Now the rows are indeterminate for that reason, one warning
    says so, and --fail-on indeterminate counts them (they are not a hold-off)."""
    from fdi_expert.io.series import write_csv
    t, data = _bench(model)
    t, data = t[:300], {k: data[k][:300] for k in ("engine_speed", "rack_position")}
    res = Monitor(dx).run(t, data)
    assert set(res.status) == {"indeterminate"}
    assert set(res.note) == {"nothing to compare: no channel the model estimates was measured "
                             "(or valid)"}, set(res.note)
    assert not any("warming up" in w for w in res.warnings), res.warnings
    (w,) = [w for w in res.warnings if "nothing to compare" in w]
    assert w.startswith("300 row(s) from 0 s: no channel the model estimates"), w
    src = tmp_path / "only_inputs.csv"
    write_csv(src, {"time": t, **data})
    code, out, err = run_cli("monitor", src, "--out", tmp_path / "r.csv", "--no-progress",
                             "--fail-on", "indeterminate")
    assert code == 1, err
    assert "nothing to compare the model with" in err and "warming up" not in err, err
    # a log missing the temperatures alone still warms up and decides (no such warning)
    full = dict(_bench(model)[1])
    part = {k: v[:300] for k, v in full.items() if k not in TEMPERATURES}
    res = Monitor(dx).run(t, part)
    assert "normal" in set(res.status) and not any("nothing to compare" in w
                                                   for w in res.warnings)
