"""Sensor validation: implausible values are sensor problems, never engine faults."""

from __future__ import annotations

import numpy as np
import pytest
from test_diagnosis import snapshot

from fdi_expert.diagnosis import load_diagnoser
from fdi_expert.model.simulate import load_scenario, simulate
from fdi_expert.monitor import Monitor
from fdi_expert.resources import shipped
from fdi_expert.validation import CODE, reason_codes, series_codes


@pytest.fixture(scope="module")
def dx():
    return load_diagnoser()


@pytest.mark.parametrize(("channel", "value", "expect"), [
    # what J1939 "not available" and "error" codes decode to, read as plain numbers: invalid
    # by the physical checks (validation knows no J1939 code; the decoder's mask does)
    ("exhaust_temp_cyl3", 1774.97, "outside the plausible range (valid -40..900 °C)"),
    ("exhaust_temp_cyl3", 1760.0, "outside the plausible range (valid -40..900 °C)"),
    ("exhaust_temp_cyl3", 950.0, "outside the plausible range (valid -40..900 °C)"),
    ("exhaust_temp_cyl3", 22.0, "is an ambient reading on a running engine"),
    ("turbine_inlet_temp_gear", 1774.97, "outside the plausible range"),
    ("pump_inlet_pressure", 10.2, "impossible at this operating point"),
    ("engine_power", -400.0, "outside the plausible range"),
], ids=["temp-na", "temp-error", "temp-range", "temp-dead", "turbine-na", "pressure-na",
        "power-range"])
def test_invalid_channel_is_excluded_and_reported_never_a_fault(dx, model, channel, value, expect):
    s = snapshot(model)
    s[channel] = value
    d = dx.diagnose(s)
    assert d.status == "normal", d.ranking[0]
    assert channel in d.unobserved and channel not in d.residuals
    assert any(w.startswith(f"{channel}: value {value:g}") and expect in w
               and "sensor problem" in w for w in d.warnings), d.warnings


def test_an_engine_idling_declutched_reads_cold_exhausts_not_dead_thermocouples(dx, model):
    """At 700 rpm and 25-26 % rack (idling, no propeller load) the shipped model's exhausts read
    75-120 °C: those readings are the engine's, not open thermocouples (every probe was flagged
    dead on such a hold); a probe reading ambient there still is."""
    for x in (25.0, 26.0):
        s = snapshot(model, n=700.0, x=x)
        assert min(s[ch] for ch in s if "temp" in ch) < 120.0
        d = dx.diagnose(s)
        assert d.invalid == {} and d.status == "normal", (x, d.invalid, d.status)
        d = dx.diagnose({**s, "exhaust_temp_cyl2": 25.0})
        assert d.invalid == {"exhaust_temp_cyl2": "dead"}, d.invalid


@pytest.mark.parametrize(("channel", "value"), [
    ("engine_speed", 8191.875), ("engine_speed", -5.0), ("rack_position", 140.0),
    ("engine_speed", 300.0)], ids=["speed-na", "speed-negative", "rack-over", "below-idle"])
def test_bad_inputs_are_indeterminate(dx, model, channel, value):
    s = snapshot(model)
    s[channel] = value
    d = dx.diagnose(s)
    assert d.status == "indeterminate" and d.warnings


def test_turbine_inlet_that_disagrees_with_its_bank_is_a_sensor_problem(dx, model):
    s = snapshot(model)
    s["turbine_inlet_temp_flywheel"] += 150.0
    d = dx.diagnose(s)
    assert d.status == "normal"
    assert any("turbine_inlet_temp_flywheel" in w and "in disagreement with its bank" in w
               for w in d.warnings)


def test_a_drifting_thermocouple_is_a_sensor_problem_not_an_injector(dx, model):
    s = snapshot(model)
    s["exhaust_temp_cyl4"] += 45.0
    d = dx.diagnose(s)
    assert d.status == "normal"
    assert d.sensor_problems and d.sensor_problems[0].fault == "S1"
    assert d.sensor_problems[0].detail == {"channel": "exhaust_temp_cyl4", "direction": "increase"}
    # an injector fault of the same cylinder moves its turbine inlet and the power too
    from fdi_expert.model.faults import fault_variation
    d = dx.diagnose(snapshot(model, fault_variation("F1", severity=0.15, cylinder=4,
                                                    direction="increase", speed_coupling=0.0)))
    assert d.status == "fault" and d.ranking[0].fault == "F1"


def test_frozen_channel_and_spikes_in_a_series():
    t = np.arange(200.0)
    rng = np.random.default_rng(0)
    est = np.r_[np.full(60, 480.0), np.linspace(480.0, 520.0, 140)]    # the load rises
    v = est + rng.normal(0, 1.5, 200)
    v[50:120] = 481.25                                  # stuck for 70 s while the load rises
    v[150] = 900.0 - 1.0                                # spike in and straight out
    codes = reason_codes({"exhaust_temp_cyl1": v}, running=np.ones(200, bool))
    memory = series_codes(t, {"exhaust_temp_cyl1": v}, codes, {},
                          estimates={"exhaust_temp_cyl1": est},
                          noise={"exhaust_temp_cyl1": 1.5})
    c = codes["exhaust_temp_cyl1"]
    # frozen once the run has lasted 30 s and the estimate has moved by more than 3 sigma
    assert np.all(c[80:120] == CODE["frozen"]) and np.all(c[:80] == 0) and c[121] == 0
    assert c[150] == CODE["spike"] and c[149] == 0 and c[152] == 0
    # the same series in chunks gives the same verdicts (causal, with memory)
    codes2 = reason_codes({"exhaust_temp_cyl1": v}, running=np.ones(200, bool))
    mem: dict = {}
    for a in range(0, 200, 17):
        part = {"exhaust_temp_cyl1": codes2["exhaust_temp_cyl1"][a:a + 17]}
        mem = series_codes(t[a:a + 17], {"exhaust_temp_cyl1": v[a:a + 17]}, part, mem,
                           estimates={"exhaust_temp_cyl1": est[a:a + 17]},
                           noise={"exhaust_temp_cyl1": 1.5})
    assert np.array_equal(codes2["exhaust_temp_cyl1"], c) and mem == memory


def test_series_checks_row_by_row_are_the_whole_series():
    """One row at a time (a stream, the checks' one-row path) gives the verdicts and the memory
    of the whole series (the general path): frozen runs, spikes, NaN gaps (a channel's last
    value from rows before), a channel first read late, one without an estimate."""
    n = 240
    t = np.cumsum(np.r_[0.0, np.full(n - 1, 1.0) + np.linspace(0.0, 0.5, n - 1)])
    rng = np.random.default_rng(3)
    est = np.r_[np.full(80, 480.0), np.linspace(480.0, 540.0, n - 80)]
    data = {"exhaust_temp_cyl1": est + rng.normal(0, 1.5, n),
            "exhaust_temp_cyl2": est + rng.normal(0, 1.5, n),
            "pump_inlet_pressure": 1.6 + rng.normal(0, 0.01, n),
            "engine_speed": 1500.0 + rng.normal(0, 2.0, n)}
    data["exhaust_temp_cyl1"][60:150] = 481.25                   # frozen while the load rises
    data["exhaust_temp_cyl1"][[100, 101, 170]] = np.nan           # gaps inside and after it
    data["exhaust_temp_cyl2"][:30] = np.nan                       # first read on row 30
    data["exhaust_temp_cyl2"][200] = 900.0                        # a spike
    data["pump_inlet_pressure"][[5, 6, 7, 120]] = np.nan
    data["pump_inlet_pressure"][121] = 9.0                        # a jump after a gap
    estimates = {"exhaust_temp_cyl1": est, "exhaust_temp_cyl2": est,
                 "pump_inlet_pressure": np.full(n, 1.6)}
    noise = {"exhaust_temp_cyl1": 1.5, "exhaust_temp_cyl2": 1.5, "pump_inlet_pressure": 0.01}

    def codes_of():
        return reason_codes(data, running=np.ones(n, bool))

    whole = codes_of()
    memory = series_codes(t, data, whole, {}, estimates=estimates, noise=noise)
    assert (whole["exhaust_temp_cyl1"] == CODE["frozen"]).any()
    assert (whole["exhaust_temp_cyl2"] == CODE["spike"]).any()
    rows = codes_of()
    mem: dict = {}
    for i in range(n):
        part = {ch: c[i:i + 1] for ch, c in rows.items()}
        mem = series_codes(t[i:i + 1], {ch: v[i:i + 1] for ch, v in data.items()}, part, mem,
                           estimates={ch: e[i:i + 1] for ch, e in estimates.items()},
                           noise=noise)
    for ch in data:
        assert np.array_equal(rows[ch], whole[ch]), ch
    assert repr(sorted(mem.items())) == repr(sorted(memory.items()))   # NaN compared as text


def test_two_equal_readings_of_a_logbook_are_no_frozen_sensor():
    """A logbook row every 10 min at a new operating point: two readings that agree to their
    last decimal by chance were 'frozen' (the run lasted 600 s >= 30 s, the estimate moved);
    three in a row are."""
    t = np.arange(6) * 600.0
    est = np.array([480.0, 500.0, 520.0, 540.0, 560.0, 580.0])
    v = np.array([481.0, 499.0, 518.88, 518.88, 561.0, 579.0])
    codes = reason_codes({"exhaust_temp_cyl5": v}, running=np.ones(6, bool))
    series_codes(t, {"exhaust_temp_cyl5": v}, codes, {},
                 estimates={"exhaust_temp_cyl5": est}, noise={"exhaust_temp_cyl5": 1.5})
    assert not codes["exhaust_temp_cyl5"].any()
    v[4] = 518.88                                       # a third reading of the same value
    codes = reason_codes({"exhaust_temp_cyl5": v}, running=np.ones(6, bool))
    series_codes(t, {"exhaust_temp_cyl5": v}, codes, {},
                 estimates={"exhaust_temp_cyl5": est}, noise={"exhaust_temp_cyl5": 1.5})
    assert codes["exhaust_temp_cyl5"][4] == CODE["frozen"] and codes["exhaust_temp_cyl5"][3] == 0


def test_a_quantised_steady_channel_is_not_frozen():
    # J1939 resolution of SPN 94 is 0.04 bar: a steady pressure repeats one value honestly
    t = np.arange(300.0)
    v = np.full(300, 1.64)
    codes = reason_codes({"pump_inlet_pressure": v}, running=np.ones(300, bool))
    series_codes(t, {"pump_inlet_pressure": v}, codes, {},
                 estimates={"pump_inlet_pressure": np.full(300, 1.65)},
                 noise={"pump_inlet_pressure": 0.015})
    assert not codes["pump_inlet_pressure"].any()


def test_monitor_reports_a_frozen_thermocouple_and_raises_no_alarm(dx, model):
    sc = load_scenario(shipped("scenarios/manoeuvres.yaml"), model)
    run = simulate(model, sc)
    data = {k: v.copy() for k, v in run.items() if k not in ("time", "true_fault")}
    data["exhaust_temp_cyl2"][400:1400] = data["exhaust_temp_cyl2"][400]   # frozen 1000 s
    res = Monitor(dx).run(run["time"], data)
    assert not np.any(res.status == "fault"), res.episodes
    assert any(w.startswith("exhaust_temp_cyl2: ") and "frozen" in w for w in res.warnings), \
        res.warnings
