"""How soon (issue #21): running hours, severity trends, the running hours left to a limit."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fdi_expert.diagnosis import load_diagnoser
from fdi_expert.evaluate.engines import truth_engine
from fdi_expert.evaluate.runs import hours_to_filter_limit, hours_to_limit, service_history
from fdi_expert.faults import FaultSpec
from fdi_expert.indicators import severity_at_limit
from fdi_expert.monitor import Monitor
from fdi_expert.prognosis import history_from_frame, prognose, running_hours

RATE = 0.30 / (24 * 18)          # the filter loses 30 % of its flow diameter in 24 days of 18 h


def test_running_hours_skip_stops_and_gaps():
    t = np.r_[np.arange(0, 3600, 10.0), np.arange(7200, 10800, 10.0)]   # a 1 h gap
    running = np.ones(t.size, bool)
    running[10:20] = False                                             # 100 s stopped
    h = running_hours(t, running)
    assert h[-1] == pytest.approx((3590 - 100 + 3590) / 3600.0)


def _truth_left(truth, model, s_now):
    """Running hours until the truth engine's filter differential pressure at the rated point
    reaches 0.8 bar, growing at RATE."""
    return hours_to_filter_limit(truth, model, rate=RATE, severity_now=s_now)


@pytest.fixture(scope="module")
def dx():
    return load_diagnoser()


def _run(dx, truth, seed, days, **kw):
    t, data, sev = service_history(truth, np.random.default_rng(seed), days=days, **kw)
    res = Monitor(dx).run(t, data)
    return t, sev, res, prognose(history_from_frame(res.to_frame()), model=dx.model, kb=dx.kb)


@pytest.mark.parametrize("seed", [3, 11, 19])
def test_a_steady_clog_is_projected_to_its_limit(model, dx, seed):
    """12 days of 18 h (10 s rows, none while stopped), the filter clogging steadily, on the
    engine the model describes: the running hours left until 0.8 bar at the rated point within
    10 % of the truth (measured 0.8-1.8 % at these seeds) and the 90 % interval holding it
    (measured: at all three)."""
    truth = truth_engine("reference", model, seed=seed)
    _t, sev, _res, p = _run(dx, truth, seed, 12, faults=((FaultSpec("F3"), RATE),))
    assert p["running_hours"] == pytest.approx(12 * 18, abs=0.1)
    f3 = next(r for r in p["faults"] if r["fault"] == "F3")
    assert f3["trend"] == "rising"
    assert f3["rate_per_running_hour"] == pytest.approx(RATE, rel=0.1)
    assert f3["indicator"]["id"] == "filter_dp_rated" and f3["indicator"]["limit"] == 0.8
    lim = f3["limit_in_running_hours"]
    true_left = _truth_left(truth, model, float(sev[-1, 0]))
    assert abs(lim["estimate"] - true_left) <= 0.1 * true_left
    assert lim["low"] <= true_left <= lim["high"]
    assert f3["due_time"] > _t[-1]


def test_a_healthy_history_has_nothing_due(model, dx, run_cli, tmp_path):
    """12 healthy days: no fault is predicted to reach its limit within 2000 running hours,
    and the report says that nothing is due rather than leaving the section out."""
    truth = truth_engine("reference", model, seed=5)
    _t, _sev, res, p = _run(dx, truth, 5, 12)
    for r in p["faults"]:
        lim = r["limit_in_running_hours"]
        assert lim is None or lim["estimate"] > 2000, r
    assert not any(r["trend"] == "rising" for r in p["faults"])
    f = tmp_path / "healthy.csv"
    res.to_frame().to_csv(f, index=False)
    code, _o, err = run_cli("report", str(f), "--html", str(tmp_path / "h.html"))
    assert code == 0, err
    text = (tmp_path / "h.html").read_text(encoding="utf-8")
    assert "Trends: how soon" in text and "nothing is due" in text


def test_a_repair_resets_the_trend(model, dx):
    """The filter changed at 60 running hours (20 % lost by then), clogging again after: the
    trend starts after the change and its rate is the new element's."""
    truth = truth_engine("reference", model, seed=7)
    rate = 0.2 / 60.0
    _t, sev, res, p = _run(dx, truth, 7, 8, faults=((FaultSpec("F3"), rate),),
                           repaired_at_h=60.0)
    f3 = next(r for r in p["faults"] if r["fault"] == "F3")
    assert f3["since_running_hours"] > 60.0
    assert f3["rate_per_running_hour"] == pytest.approx(rate, rel=0.15)
    assert f3["over_limit"]          # the new element is at 27 % by the end: past 0.8 bar



@pytest.mark.parametrize("seed", [5, 7])
def test_a_filter_changed_while_small_resets_the_trend(model, dx, seed):
    """The filter changed at 60 running hours of a slow clog (about 4 % lost, sized near what
    the monitor can see): the new element is seen again a day or more later at about the old
    one's size, well below where the old line would be by then (seed 5), or only after a
    whole running day without the fault (seed 7: the sizes alone do not tell). The trend is
    the new element's: the hours left within 10 % of the truth (measured 0.9 % and 0.6 %;
    before, 21 % and 13 % late from a line across both elements) and inside the interval."""
    truth = truth_engine("reference", model, seed=seed)
    _t, sev, _res, p = _run(dx, truth, seed, 10, faults=((FaultSpec("F3"), RATE),),
                            repaired_at_h=60.0)
    f3 = next(r for r in p["faults"] if r["fault"] == "F3")
    assert f3["since_running_hours"] > 60.0 and f3["trend"] == "rising"
    lim = f3["limit_in_running_hours"]
    true_left = _truth_left(truth, model, float(sev[-1, 0]))
    assert abs(lim["estimate"] - true_left) <= 0.1 * true_left
    assert lim["low"] <= true_left <= lim["high"]

def test_cli_prognose_text_json_and_bad_input(model, dx, tmp_path, run_cli, monkeypatch):
    truth = truth_engine("reference", model, seed=3)
    _t, _sev, res, _p = _run(dx, truth, 3, 4, faults=((FaultSpec("F3"), 3 * RATE),))
    f = tmp_path / "results.csv"
    res.to_frame().to_csv(f, index=False)
    code, out, err = run_cli("prognose", str(f))
    assert code == 0, err
    assert "F3 clogged fuel filter" in out and "limit in" in out and "running hours" in out
    code, out, err = run_cli("prognose", str(f), "--format", "json")
    d = json.loads(out)
    assert d["schema_version"] == 1 and d["faults"][0]["fault"] == "F3"
    assert set(d["faults"][0]["limit_in_running_hours"]) == {"estimate", "low", "high", "level"}
    old = tmp_path / "old.csv"
    res.to_frame().drop(columns=["severity", "severity_low", "severity_high"]).to_csv(old)
    code, out, err = run_cli("prognose", str(old))
    assert code == 2 and "no column severity" in err and len(err.strip().splitlines()) == 1
    code, out, err = run_cli("prognose", str(tmp_path / "missing.csv"))
    assert code == 2 and "no such file" in err
    # a status no monitor writes (a row cut short or edited) and a time cell that is no
    # number among seconds: one line naming the file's line
    import pandas as pd
    df = pd.read_csv(f, dtype=str, keep_default_na=False)
    bad = df.copy()
    bad.loc[100, "status"] = "fa"
    bad.to_csv(tmp_path / "bad-status.csv", index=False)
    code, out, err = run_cli("prognose", str(tmp_path / "bad-status.csv"))
    assert code == 2 and "bad-status.csv:102: status 'fa'" in err, err
    bad = df.copy()
    bad.loc[200, "time"] = "abc"
    bad.to_csv(tmp_path / "bad-time.csv", index=False)
    code, out, err = run_cli("prognose", str(tmp_path / "bad-time.csv"))
    assert code == 2 and "row 202" in err and "'abc'" in err, err
    code, out, err = run_cli("fleet", "prognose", str(f))
    assert code == 2 and "a file" in err and "fdi-expert prognose" in err
    # a fleet's results directory given to prognose: pointed to fleet prognose, one line
    code, out, err = run_cli("prognose", str(tmp_path))
    assert code == 2 and "a directory" in err and "fleet prognose" in err
    assert len(err.strip().splitlines()) == 1
    code, out, err = run_cli("prognose", str(f), "--level", "1.5")
    assert code == 2
    # the HTML report shows the trend with its limit and forecast (well-formed XHTML)
    import xml.etree.ElementTree as ET
    page = tmp_path / "report.html"
    code, _o, err = run_cli("report", str(f), "--html", str(page))
    assert code == 0, err
    text = page.read_text(encoding="utf-8")
    assert "Trends: how soon" in text and "limit in" in text
    ET.fromstring(text.split("\n", 1)[1])
    code, _o, err = run_cli("report", str(old), "--html", str(tmp_path / "old.html"))
    assert code == 0 and "Trends" not in (tmp_path / "old.html").read_text(encoding="utf-8")
    # a row with more fields than the header, in the middle of the file: one line, no page
    lines = f.read_text(encoding="utf-8").splitlines(keepends=True)
    lines[300] = lines[300].rstrip("\r\n") + ",1,2,3\n"
    extra = tmp_path / "extra.csv"
    extra.write_text("".join(lines), encoding="utf-8")
    code, _o, err = run_cli("report", str(extra), "--html", str(tmp_path / "extra.html"))
    assert code == 2 and "extra.csv" in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "extra.html").exists()
    # a row cut short in the middle of the file (its status kept), and one too long: both
    # commands name the line, whatever the columns they read
    lines = f.read_text(encoding="utf-8").splitlines(keepends=True)
    n_fields = lines[0].count(",") + 1
    for name, row in (("cut.csv", ",".join(lines[400].split(",")[:8]) + "\n"),
                      ("long.csv", lines[400].rstrip("\r\n") + ",1,2\n")):
        bad = lines.copy()
        bad[400] = row
        g = tmp_path / name
        g.write_text("".join(bad), encoding="utf-8")
        got = len(row.split(","))
        for cmd in (("prognose", str(g)), ("report", str(g), "--html", str(tmp_path / "x.html"))):
            code, _o, err = run_cli(*cmd)
            assert code == 2 and f"{name}:401: {got} field(s) where the header has {n_fields}" \
                in err and len(err.strip().splitlines()) == 1, (cmd, err)
    # read in small chunks without the evidence (as the report does): the same document but
    # the figure as from the whole table, the trend section included
    import re

    from fdi_expert.report import html as H
    whole = H.read_results(f)
    monkeypatch.setattr(H, "READ_ROWS", 997)
    slim = H.read_results(f, evidence=False)

    def sections(r):
        return re.sub(r"<h2>Evidence and posteriors</h2>.*?</svg>", "",
                      H.build_html(r, dx=dx, threshold_z=1.5), count=1, flags=re.S)
    a, b = sections(whole), sections(slim)
    assert "Trends: how soon" in a and a == b


# --- results as users have them: calendar times, Parquet, two faults, past the limit --------

def _frame(hours=60.0, dt=60.0, rate=0.002, s0=0.05, top="F3", t0=0.0):
    import pandas as pd
    t = t0 + np.arange(0.0, hours * 3600.0, dt)
    s = s0 + rate * (t - t0) / 3600.0
    rng = np.random.default_rng(1)
    s = s + rng.normal(0, 0.005, t.size)
    return pd.DataFrame({"time": t, "status": "fault", "top_fault": top, "severity": s,
                         "severity_low": s - 0.02, "severity_high": s + 0.02, "note": ""})


def test_iso_and_timestamp_times_give_the_same_running_hours(model, tmp_path):
    import pandas as pd

    from fdi_expert.diagnosis import load_diagnoser
    kb = load_diagnoser().kb
    df = _frame(t0=1.8e9)
    p0 = prognose(history_from_frame(df), model=model, kb=kb)
    iso = df.assign(time=pd.to_datetime(df["time"], unit="s", utc=True)
                    .dt.strftime("%Y-%m-%dT%H:%M:%SZ"))
    iso.to_csv(tmp_path / "iso.csv", index=False)
    from fdi_expert.prognosis import read_history
    p1 = prognose(read_history(tmp_path / "iso.csv"), model=model, kb=kb)
    ts = df.assign(time=pd.to_datetime(df["time"], unit="s"))          # no zone: UTC
    p2 = prognose(history_from_frame(ts), model=model, kb=kb)
    assert p0["running_hours"] == pytest.approx(60.0, abs=0.05)
    assert p1["running_hours"] == p0["running_hours"] == p2["running_hours"]
    assert p1["faults"][0]["limit_in_running_hours"] == p0["faults"][0]["limit_in_running_hours"]


def test_mixed_or_empty_times_are_one_line_errors(run_cli, tmp_path):
    df = _frame(hours=3)
    df["time"] = df["time"].astype(object)
    df.loc[5, "time"] = "2026-12-01T00:00:00Z"
    df.to_csv(tmp_path / "mixed.csv", index=False)
    code, out, err = run_cli("prognose", str(tmp_path / "mixed.csv"))
    assert code == 2 and "column time" in err and "Traceback" not in err
    df = _frame(hours=3)
    df.loc[4, "severity"] = np.inf
    df.to_csv(tmp_path / "inf.csv", index=False)
    code, out, err = run_cli("prognose", str(tmp_path / "inf.csv"))
    assert code == 2 and "column severity, row 6" in err and "np." not in err


def test_another_fault_leading_or_a_quiet_stretch_does_not_reset_the_trend(model):
    import pandas as pd

    from fdi_expert.diagnosis import load_diagnoser
    kb = load_diagnoser().kb
    df = _frame(hours=60.0)
    later = df["time"] > 40 * 3600.0
    df.loc[later & (df["time"] < 50 * 3600.0), "top_fault"] = "F1"
    p = prognose(history_from_frame(df), model=model, kb=kb)
    f3 = next(r for r in p["faults"] if r["fault"] == "F3")
    assert f3["since_running_hours"] == 0.0 and f3["trend"] == "rising"
    rep = df.copy()
    gap = later & (rep["time"] < 50 * 3600.0)
    rep.loc[gap, "status"] = "normal"
    rep.loc[gap, "top_fault"] = ""
    # 10 h normal and the sizes going on after it as before: the fault unseen for a while
    p = prognose(history_from_frame(pd.DataFrame(rep)), model=model, kb=kb)
    f3 = next(r for r in p["faults"] if r["fault"] == "F3")
    assert f3["since_running_hours"] == 0.0 and f3["trend"] == "rising"
    # the same, the sizes starting small after it (a new element): a repair
    new = rep["time"] >= 50 * 3600.0
    for c in ("severity", "severity_low", "severity_high"):
        rep.loc[new, c] -= 0.002 * 50.0
    p = prognose(history_from_frame(pd.DataFrame(rep)), model=model, kb=kb)
    f3 = next(r for r in p["faults"] if r["fault"] == "F3")
    assert f3["since_running_hours"] >= 50.0 - 0.1 and f3["after_repair"]
    lo, hi = f3["repair_between_running_hours"]
    assert 40.0 - 0.1 <= lo <= 40.0 and hi == f3["since_running_hours"]
    from fdi_expert.prognosis import format_prognosis
    assert "after a repair between 40 and 50 running hours" in format_prognosis(p)


def test_a_running_day_without_the_fault_at_the_end_is_not_counted_down(model):
    """A clog sized for 40 running hours, then 30 running hours of normal rows to the end (the
    filter changed, the new one not seen yet): the old line says nothing of now (stale, no
    limit), however long it was; with 10 h of normal rows it is still counted down."""
    from fdi_expert.diagnosis import load_diagnoser
    kb = load_diagnoser().kb
    for quiet, trend in ((30.0, "stale"), (10.0, "rising")):
        df = _frame(hours=40.0 + quiet)
        after = df["time"] >= 40 * 3600.0
        df.loc[after, "status"] = "normal"
        df.loc[after, "top_fault"] = ""
        for c in ("severity", "severity_low", "severity_high"):
            df.loc[after, c] = np.nan
        f3 = next(r for r in prognose(history_from_frame(df), model=model, kb=kb)["faults"]
                  if r["fault"] == "F3")
        assert f3["trend"] == trend, quiet
        assert (f3["limit_in_running_hours"] is None) == (trend == "stale")


def test_a_fault_past_its_limit_is_due_now(model, run_cli, tmp_path):
    df = _frame(hours=10.0, s0=0.35, rate=0.0)
    df.to_csv(tmp_path / "past.csv", index=False)
    code, out, err = run_cli("prognose", str(tmp_path / "past.csv"))
    assert code == 0, err
    assert "over its limit now" in out
    code, out, err = run_cli("prognose", str(tmp_path / "past.csv"), "--format", "json")
    f3 = json.loads(out)["faults"][0]
    assert f3["over_limit"] and f3["limit_in_running_hours"]["estimate"] == 0.0


def test_faults_the_sensors_cannot_tell_apart_share_one_trend(model, run_cli, tmp_path):
    """A loss of fuel delivery the monitor names F6 (its ambiguity group F4 F5 F6: eq. 22 gives
    them one signature and one parameter): each of the three is trended on the same rows and
    projected to its own limit (F6 0.05 and F5 0.10 of the delivery, F4 0.2 bar of supply
    pressure at the rated point)."""
    from fdi_expert.diagnosis import load_diagnoser
    kb = load_diagnoser().kb
    df = _frame(hours=60.0, rate=0.001, s0=0.02, top="F6").assign(group="F4 F5 F6")
    p = prognose(history_from_frame(df), model=model, kb=kb)
    rows = {r["fault"]: r for r in p["faults"]}
    assert set(rows) == {"F4", "F5", "F6"}
    assert rows["F4"]["shares_trend_with"] == ["F5", "F6"]
    assert rows["F6"]["over_limit"]                      # 8 % leaked: past 5 %
    assert rows["F4"]["severity"]["now"] == rows["F6"]["severity"]["now"]
    # F4's limit is on the supply pressure's fall at the rated point (0.2 bar): on the model
    # that is 14 % of the delivery
    f4 = severity_at_limit(model, "supply_drop_rated", FaultSpec("F4"), 0.2)
    assert 0.13 < f4 < 0.15
    for f, lim in (("F5", 0.10), ("F4", f4)):                   # 0.08 at 60 h, 0.001 / h
        assert rows[f]["trend"] == "rising"
        assert rows[f]["limit_in_running_hours"]["estimate"] == pytest.approx(
            (lim - 0.08) / 0.001, rel=0.1)
    assert [r["fault"] for r in p["faults"]] == ["F6", "F5", "F4"]     # most urgent first
    # without the group column (results of another tool): the named fault alone
    alone = prognose(history_from_frame(df.drop(columns=["group"])), model=model, kb=kb)
    assert [r["fault"] for r in alone["faults"]] == ["F6"]
    df.to_csv(tmp_path / "delivery.csv", index=False)
    code, out, err = run_cli("prognose", str(tmp_path / "delivery.csv"))
    assert code == 0, err
    assert "F4 defective lift pump" in out and "not told apart from F5, F6" in out
    # from standard input (monitor ... --out - | prognose -): the same
    code, out2, err = run_cli("prognose", "-", input=(tmp_path / "delivery.csv").read_text())
    assert code == 0, err
    assert out2.replace("<stdin>", str(tmp_path / "delivery.csv")) == out
    # a variant that is none of the fault's: one line, exit 2, naming the column
    bad = df.assign(top_fault="F1", group="F1", severity_variant="cylinder=9 direction=up")
    bad.to_csv(tmp_path / "badvar.csv", index=False)
    code, _o, err = run_cli("prognose", str(tmp_path / "badvar.csv"))
    assert code == 2 and "column severity_variant: 'cylinder=9 direction=up' is not a " \
        "variant of F1" in err and len(err.strip().splitlines()) == 1
    code, _o, err = run_cli("prognose", "-", input="")
    assert code == 2 and err.strip() == "fdi-expert: error: <stdin>: empty; expected the " \
        "results of 'fdi-expert monitor'"


def test_the_severity_interval_widens_the_hours_left(model):
    """The bins share the model's error (a model that sizes the clog 20 % small sizes every bin
    so): the severity's own interval widens the interval of the running hours left, not the
    estimate."""
    from fdi_expert.diagnosis import load_diagnoser
    kb = load_diagnoser().kb
    narrow = _frame(hours=60.0, rate=0.002, s0=0.05)
    wide = narrow.assign(severity_low=narrow["severity"] - 0.04,
                         severity_high=narrow["severity"] + 0.04)
    narrow = narrow.assign(severity_low=narrow["severity"] - 1e-4,
                           severity_high=narrow["severity"] + 1e-4)
    a, b = (next(r for r in prognose(history_from_frame(df), model=model, kb=kb)["faults"]
                 if r["fault"] == "F3")["limit_in_running_hours"] for df in (narrow, wide))
    assert a["estimate"] == b["estimate"]
    assert b["low"] < a["low"] and b["high"] > a["high"]
    assert b["high"] - b["low"] > 2 * (a["high"] - a["low"])



def test_a_lower_level_gives_a_narrower_interval(model):
    """The severity's interval (given at the monitor's 90 %) is moved to the prognosis's level
    before it widens the hours left: a 50 % interval is inside the 90 % one, which is inside
    the 99 % one, around one estimate."""
    from fdi_expert.diagnosis import load_diagnoser
    kb = load_diagnoser().kb
    df = _frame(hours=60.0, rate=0.002, s0=0.05)
    df = df.assign(severity_low=df["severity"] - 0.04, severity_high=df["severity"] + 0.04)
    h = history_from_frame(df)
    lims = [next(r for r in prognose(h, model=model, kb=kb, level=level)["faults"]
                 if r["fault"] == "F3")["limit_in_running_hours"] for level in (0.5, 0.9, 0.99)]
    assert lims[0]["estimate"] == lims[1]["estimate"] == lims[2]["estimate"]
    for a, b in zip(lims[:-1], lims[1:]):
        assert b["low"] < a["low"] <= a["estimate"] <= a["high"] < b["high"]
    width = [x["high"] - x["low"] for x in lims]
    # the severity's part dominates here: the widths go nearly as the normal quantiles
    # (0.67, 1.64, 2.58)
    assert width[0] < 0.55 * width[1] and width[2] > 1.3 * width[1]


def test_sizes_at_one_value_of_the_grid_give_a_defined_interval(model):
    """The monitor sizes on a grid, so the hourly medians can sit at one value but for the
    last hour: the residuals' lag-1 correlation is not defined there, and it must not turn the
    rate's interval into NaN (which strict JSON cannot carry) or warn."""
    import pandas as pd

    from fdi_expert.diagnosis import load_diagnoser
    kb = load_diagnoser().kb
    t = np.arange(0.0, 10 * 3600.0, 60.0)
    s = np.where(t >= 9 * 3600.0, 0.0525, 0.05)
    df = pd.DataFrame({"time": t, "status": "fault", "top_fault": "F3", "severity": s,
                       "severity_low": s - 0.02, "severity_high": s + 0.02, "note": ""})
    p = prognose(history_from_frame(df), model=model, kb=kb)
    f3 = next(r for r in p["faults"] if r["fault"] == "F3")
    assert f3["trend"] == "none" and np.all(np.isfinite(f3["rate_interval"]))
    json.dumps(p, allow_nan=False)

PROGNOSIS_CAMPAIGN = """schema_version: 1
kind: fdi-expert-campaign
seed: {seed}
truth: reference
prognosis: {{days: 10, at_days: [6, 10], grows_to: {{F3: 0.30, F4: 0.20}}, over_days: 15,
            healthy_days: 4}}
"""


@pytest.mark.parametrize("seed", [3])
def test_evaluate_scores_the_prognosis_of_growing_faults(tmp_path, run_cli, seed):
    """``evaluate``'s prognosis section through the real pipeline (service history, monitor,
    prognose at two days, the truth engine's running hours left): on the engine the model
    describes, the clog within 10 % and the lift-pump loss within 15 % at both days and the
    interval holding the truth (measured at seeds 3, 11, 19, 27, 35: the clog 0.2-4.2 %, the
    lift pump 0.8-12.8 %, trended from its supply pressure readings, whose day 10 leaves about
    12 running hours; the interval held it at all 20 points), the lift pump trended though the
    monitor names its group's F6, nothing due on the healthy history."""
    from fdi_expert.evaluate import load_campaign, run_campaign
    from fdi_expert.evaluate.format import format_report
    (tmp_path / "c.yaml").write_text(PROGNOSIS_CAMPAIGN.format(seed=seed))
    rep = run_campaign(load_campaign(tmp_path / "c.yaml"))
    pr = rep["configurations"][0]["per_seed"][str(seed)]["prognosis"]
    for f, bound in (("F3", 10.0), ("F4", 15.0)):
        assert pr[f]["predicted"] == 1.0
        for day in ("day 6", "day 10"):
            a = pr[f]["at"][day]
            assert abs(a["error_pct"]) <= bound and a["holds"], (f, day, a)
    assert pr["F3"]["indicator"] == "filter_dp_rated"
    assert pr["F4"]["indicator"] == "supply_drop_rated"
    assert pr["F4"]["at"]["day 10"]["led_by"] in ("F4", "F5", "F6")
    assert pr["healthy"]["false_due"] == 0
    text = format_report(rep)
    assert "prognosis, a fault growing steadily" in text and "F4 to 20 % in 15 days" in text
    # bad sections are one-line errors naming the place
    (tmp_path / "bad.yaml").write_text(PROGNOSIS_CAMPAIGN.format(seed=seed)
                                       .replace("F4: 0.20", "F1: 0.20"))
    code, _o, err = run_cli("evaluate", str(tmp_path / "bad.yaml"))
    assert code == 2 and "prognosis.grows_to" in err and "F1" in err
    (tmp_path / "zero.yaml").write_text(PROGNOSIS_CAMPAIGN.format(seed=seed)
                                        .replace("F4: 0.20", "F4: 0"))
    code, _o, err = run_cli("evaluate", str(tmp_path / "zero.yaml"))
    assert code == 2 and "prognosis.grows_to.F4" in err and "above 0" in err
    (tmp_path / "late.yaml").write_text(PROGNOSIS_CAMPAIGN.format(seed=seed)
                                        .replace("[6, 10]", "[6, 12]"))
    code, _o, err = run_cli("evaluate", str(tmp_path / "late.yaml"))
    assert code == 2 and "at_days" in err and "at most days (10)" in err


def test_an_injector_wearing_has_its_cylinders_own_trend(model, dx):
    """Cylinder 2's injector delivering less and less (10 % less in 10 days of 18 h), 6 days
    of service on the engine the model describes: the monitor's results say which variant it
    sized (``severity_variant``), and prognose trends that cylinder's injector to its own
    limit (10 %): measured 71, 73 and 72 running hours left at seeds 3, 11, 19 against 72."""
    rate = 0.10 / (10 * 18)
    truth = truth_engine("reference", model, seed=3)
    _t, sev, res, p = _run(dx, truth, 3, 6,
                           faults=((FaultSpec("F1", cylinder=2, direction="decrease"), rate),))
    sized = res.severity_variant[np.isfinite(res.severity[:, 0])]
    assert set(sized) == {"cylinder=2 direction=decrease"}
    f1 = next(r for r in p["faults"] if r["fault"] == "F1")
    assert f1["detail"] == {"cylinder": 2, "direction": "decrease"}
    assert "cylinder 2" in f1["name"] and f1["trend"] == "rising"
    true_left = (0.10 - float(sev[-1, 0])) / rate
    lim = f1["limit_in_running_hours"]
    assert abs(lim["estimate"] - true_left) <= 0.1 * true_left
    assert lim["low"] <= true_left <= lim["high"]


def test_two_cylinders_have_two_trends(model):
    """Rows that size cylinder 2's injector (rising) and cylinder 5's (steady) are two trends:
    one rising to its limit, the other without a trend; results without the variant column
    give one F1 trend, as before."""
    from fdi_expert.diagnosis import load_diagnoser
    kb = load_diagnoser().kb
    df = _frame(hours=60.0, rate=0.001, s0=0.02, top="F1")
    five = np.arange(len(df)) % 2 == 1
    df["severity_variant"] = np.where(five, "cylinder=5 direction=increase",
                                      "cylinder=2 direction=decrease")
    df.loc[five, ["severity", "severity_low", "severity_high"]] = [0.03, 0.01, 0.05]
    p = prognose(history_from_frame(df), model=model, kb=kb)
    rows = {r["detail"]["cylinder"]: r for r in p["faults"] if r["fault"] == "F1"}
    assert set(rows) == {2, 5}
    assert rows[2]["trend"] == "rising" and rows[2]["limit_in_running_hours"] is not None
    assert rows[5]["trend"] == "none"
    assert rows[2]["severity"]["unit"].endswith("(less)")
    one = prognose(history_from_frame(df.drop(columns=["severity_variant"])), model=model,
                   kb=kb)
    assert [r["fault"] for r in one["faults"]] == ["F1"]


def test_a_trend_not_sized_for_longer_than_its_span_is_stale(model):
    """A fault variant sized rising from 29 to 55 running hours, then never again while the
    history runs to 144 h with another fault leading: its line is not projected to 144 h (which
    said "limit in 0 h"); the same trend cut at 70 h, 15 h after its last size, still is."""
    from fdi_expert.diagnosis import load_diagnoser
    from fdi_expert.prognosis import format_prognosis
    kb = load_diagnoser().kb
    df = _frame(hours=144.0, rate=0.0018, s0=-0.04, top="F2")     # 1.2 % at 29 h, 5.9 % at 55 h
    df["severity_variant"] = "mode=lhv_down"
    h = df["time"] / 3600.0
    other = (h < 29.0) | (h >= 55.0)
    df.loc[other, "top_fault"] = "F1"
    df.loc[other, ["severity", "severity_low", "severity_high"]] = np.nan
    df.loc[other, "severity_variant"] = ""
    p = prognose(history_from_frame(df), model=model, kb=kb)
    f2 = next(r for r in p["faults"] if r["fault"] == "F2")
    assert f2["trend"] == "stale" and f2["limit_in_running_hours"] is None
    assert f2["due_time"] is None and f2["last_sized_running_hours"] == pytest.approx(55, abs=0.1)
    assert f2["rate_per_running_hour"] == pytest.approx(0.0018, rel=0.2)
    assert not f2.get("over_limit")
    assert "trend: stale" in format_prognosis(p) and "not sized in the 89 running" in format_prognosis(p)
    recent = prognose(history_from_frame(df[h < 70.0]), model=model, kb=kb)
    f2 = next(r for r in recent["faults"] if r["fault"] == "F2")
    assert f2["trend"] == "rising" and f2["limit_in_running_hours"] is not None


@pytest.mark.parametrize("seed", [3, 11])
def test_with_pairs_a_clog_keeps_its_trend_while_an_injector_fault_leads(model, dx, seed,
                                                                         tmp_path, run_cli):
    """10 days of 18 h, the filter clogging steadily and cylinder 2 injecting 10 % less from 60
    running hours on (the monitor then names F1). With two faults at once in the network
    (``max_faults: 2``) the clog is sized as the second fault beside F1 and its trend goes on:
    the running hours left within 10 % of the truth (measured +0.5 to +3.7 % at seeds 3, 11,
    19), the interval holding it. One fault at a time, the clog is not sized after 60 h (its
    trend stale or none at those seeds, 4-6 % sized against 12.5 %). The results file gives
    ``prognose`` and the report's trends the same."""
    import dataclasses

    from fdi_expert.diagnosis import Diagnoser
    from fdi_expert.prognosis import read_history
    from fdi_expert.report.html import history_of, read_results
    pairs = Diagnoser(dx.model, dataclasses.replace(dx.kb, max_faults=2))
    truth = truth_engine("reference", model, seed=seed)
    t, data, sev = service_history(
        truth, np.random.default_rng(seed), days=10, faults=((FaultSpec("F3"), RATE),),
        steps=((FaultSpec("F1", cylinder=2, direction="decrease"), 0.10, 60.0),))
    res = Monitor(pairs).run(t, data)
    p = prognose(history_from_frame(res.to_frame()), model=model, kb=pairs.kb)
    f3 = next(r for r in p["faults"] if r["fault"] == "F3")
    assert f3["trend"] == "rising" and f3["since_running_hours"] < 60.0    # before F1 came
    lim = f3["limit_in_running_hours"]
    true_left = _truth_left(truth, model, float(sev[-1, 0]))
    assert abs(lim["estimate"] - true_left) <= 0.1 * true_left
    assert lim["low"] <= true_left <= lim["high"]
    f1 = next(r for r in p["faults"] if r["fault"] == "F1")
    assert f1["detail"] == {"cylinder": 2, "direction": "decrease"}
    assert f1["severity"]["now"] == pytest.approx(0.10, abs=0.015)
    path = tmp_path / "res.csv"
    res.to_frame().to_csv(path, index=False)
    assert prognose(read_history(path), model=model, kb=pairs.kb)["faults"] == p["faults"]
    back = prognose(history_of(read_results(path, evidence=False)), model=model, kb=pairs.kb)
    assert back["faults"] == p["faults"]
    rc, out, err = run_cli("prognose", str(path), "--format", "json")
    assert rc == 0, err
    assert "F3" in {r["fault"] for r in json.loads(out)["faults"]}


def test_second_fault_columns_are_checked(model, tmp_path, run_cli):
    """A second fault that is no engine fault, or the row's own top_fault, or a variant that is
    none of its fault's: one-line errors naming the column (and row), exit 2."""
    df = _frame(hours=10.0)
    df["second_fault"] = ""
    df["second_severity"] = np.nan
    df["second_severity_low"] = np.nan
    df["second_severity_high"] = np.nan
    df["second_severity_variant"] = ""
    for col, value, says in (("second_fault", "F99", "column second_fault, row 4: 'F99'"),
                             ("second_fault", "F3", "the row's top_fault too"),
                             ("second_severity_variant", "cylinder=99 direction=up",
                              "column second_severity_variant")):
        bad = df.copy()
        bad.loc[2, ["second_fault", "second_severity"]] = ["F1", 0.05]
        bad.loc[2, col] = value
        path = tmp_path / "bad.csv"
        bad.to_csv(path, index=False)
        rc, out, err = run_cli("prognose", str(path))
        assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err, err
        assert says in err, err


def test_a_measured_dp_that_follows_no_scale_keeps_the_models_mapping(model):
    """filter_dp_rated far from anything the model's law gives at any scale (a transmitter's
    offset, 5 bar), or not positive: the limit stays mapped by the model (no sizing_scale), as
    without the column; readings that follow it at 1.1 times the sizes give that scale."""
    from fdi_expert.diagnosis import load_diagnoser
    from fdi_expert.indicators import indicator_value
    kb = load_diagnoser().kb
    df = _frame(hours=60.0)
    base = prognose(history_from_frame(df), model=model, kb=kb)["faults"][0]
    for dp in (5.0, -1.0, 0.0):
        got = prognose(history_from_frame(df.assign(filter_dp_rated=dp)), model=model,
                       kb=kb)["faults"][0]
        assert "sizing_scale" not in got
        assert got["limit_in_running_hours"] == base["limit_in_running_hours"]
    dp = indicator_value(model, "filter_dp_rated", FaultSpec("F3"), 1.1 * df["severity"])
    got = prognose(history_from_frame(df.assign(filter_dp_rated=dp)), model=model,
                   kb=kb)["faults"][0]
    assert got["sizing_scale"] == pytest.approx(1.1, abs=0.01)
    assert got["indicator"]["measured"]
    assert got["limit_in_running_hours"]["estimate"] < base["limit_in_running_hours"]["estimate"]


def test_the_supply_pressure_fall_is_the_engines_reading_not_the_models_sizing(model, dx):
    """F4's limit is on the fuel supply pressure's fall at the rated point, read from the
    engine's own pump inlet pressure and brought to the rated point by the model's law. On
    engines of other physics, with models identified from their own 1 Hz holds, a reading at
    any point from 1000 rpm up lands within 15 % of the engine's own fall at the rated point
    (measured at seeds 3, 11, 19: -4 to +11 %; +17 % at 800 rpm), however the model sizes the
    delivery lost (the lift pump's sizes, read from every channel, scatter by a factor of two
    on these engines)."""
    import tempfile
    from pathlib import Path

    from fdi_expert.evaluate import diagnosis_model, load_campaign
    from fdi_expert.evaluate.physics import Conditions
    from fdi_expert.indicators import indicator_value, measured_supply_drop_rated, rated_point

    path = Path(tempfile.mkdtemp()) / "identify.yaml"
    path.write_text("schema_version: 1\nkind: fdi-expert-campaign\nseeds: [3]\n"
                    "truth: unseen-physics\nidentify: true\nkb_from_model: true\n"
                    "charge_air: [true]\nidentification: {shape: holds, rows: 600, hold_s: 60, "
                    "intake_spread_K: 2}\nsnapshots: {healthy: 10}\n")
    camp = load_campaign(path)
    for seed in (3, 19):
        truth = truth_engine("unseen-physics", model, seed=seed)
        m, _ = diagnosis_model(camp, truth, model, charge_air=True,
                               rng=np.random.default_rng(seed + 1), shape="holds")
        n_rated, _x = rated_point(m)
        speed = np.array([1000.0, 1200.0, 1400.0, 1600.0, n_rated])
        rack = truth.propeller_rack(speed)
        kw = dict(time=np.arange(speed.size, dtype=float), speed=speed, rack=rack,
                  conditions=Conditions(room_C=30.0, sea_C=20.0), rng=np.random.default_rng(0),
                  noise=False, lag=False, independent=True)
        healthy = truth.measure(faults=[], **kw)["pump_inlet_pressure"]
        for s in (0.05, 0.15):
            lost = truth.measure(faults=[(FaultSpec("F4"), np.full(speed.size, s))],
                                 **kw)["pump_inlet_pressure"]
            drop = healthy - lost
            got = measured_supply_drop_rated(m, drop, speed, rack)
            assert np.all(np.abs(got / drop[-1] - 1.0) < 0.15), (seed, s, got, drop[-1])
    # through the monitor on the engine the model describes: the reading is the model's
    # indicator at the true delivery lost, on the rows it sizes
    truth = truth_engine("reference", model, seed=3)
    rate = 0.10 / 72.0                             # 10 % of the delivery lost in 4 days
    _t, sev, res, p = _run(dx, truth, 3, 4, faults=((FaultSpec("F4"), rate),))
    rows = np.flatnonzero(np.isfinite(res.supply_drop_rated))
    assert rows.size > 100
    late = rows[rows > 0.8 * res.time.size]
    want = indicator_value(model, "supply_drop_rated", FaultSpec("F4"), sev[late, 0])
    assert np.median(res.supply_drop_rated[late] / want) == pytest.approx(1.0, abs=0.1)
    f4 = next(r for r in p["faults"] if r["fault"] == "F4")
    assert f4["indicator"]["id"] == "supply_drop_rated" and f4["indicator"]["measured"]
    assert f4["trend_of"] == "supply_drop_rated"
    true_left = hours_to_limit(truth, model, dx.kb.fault("F4").limit, rate=rate,
                               severity_now=float(sev[-1, 0]))
    lim = f4["limit_in_running_hours"]
    assert abs(lim["estimate"] - true_left) <= 0.1 * true_left
    assert lim["low"] <= true_left <= lim["high"]


def test_a_supply_pressure_falling_faster_than_the_sizes_brings_the_limit_forward(model):
    """Readings of supply_drop_rated at 1.5 times what the model gives at the sizes (the engine
    loses more pressure than the model's sizes say): the readings are trended (``trend_of``),
    in the model's severity, and the limit comes sooner, where their own line reaches it;
    readings beyond anything the model gives (a transmitter's offset) leave the sizes' trend."""
    from fdi_expert.diagnosis import load_diagnoser
    from fdi_expert.indicators import indicator_value
    kb = load_diagnoser().kb
    df = _frame(hours=60.0, rate=0.001, s0=0.02, top="F4")
    base = prognose(history_from_frame(df), model=model, kb=kb)["faults"][0]
    assert "trend_of" not in base and base["trend"] == "rising"
    spec = FaultSpec("F4")
    drop = indicator_value(model, "supply_drop_rated", spec, 1.5 * df["severity"])
    got = prognose(history_from_frame(df.assign(supply_drop_rated=drop)), model=model,
                   kb=kb)["faults"][0]
    assert got["trend_of"] == "supply_drop_rated" and "sizing_scale" not in got
    assert got["indicator"]["measured"] and got["indicator"]["now"] == pytest.approx(
        float(np.median(drop[-60:])), rel=0.1)
    # the readings' own line, in the model's severity: where it reaches the limit
    grid = np.linspace(0.0, 0.9, 361)
    eq = np.interp(drop, indicator_value(model, "supply_drop_rated", spec, grid), grid)
    hours = df["time"].to_numpy() / 3600.0
    slope, icpt = np.polyfit(hours, eq, 1)
    want = (base["severity_at_limit"] - (icpt + slope * hours[-1])) / slope
    left = got["limit_in_running_hours"]
    assert left["estimate"] == pytest.approx(want, rel=0.1)
    assert left["estimate"] < 0.8 * base["limit_in_running_hours"]["estimate"]
    assert left["low"] <= want <= left["high"]
    far = prognose(history_from_frame(df.assign(supply_drop_rated=5.0)), model=model,
                   kb=kb)["faults"][0]
    assert "trend_of" not in far
    assert far["limit_in_running_hours"] == base["limit_in_running_hours"]


def test_supply_readings_set_aside_or_stopped_leave_the_sizes(model, run_cli, tmp_path):
    """A reading beyond anything the model gives (5 bar: a transmitter's offset) in the last
    bins is neither trended nor the indicator's now (no "due now" from it); readings that
    stopped while the sizes go on (none in the last 5 bins) leave the sizes' trend; a text cell
    in the column is a one-line error naming it."""
    from fdi_expert.diagnosis import load_diagnoser
    from fdi_expert.indicators import indicator_value
    kb = load_diagnoser().kb
    df = _frame(hours=60.0, rate=0.001, s0=0.02, top="F4")
    drop = indicator_value(model, "supply_drop_rated", FaultSpec("F4"), df["severity"])
    good = prognose(history_from_frame(df.assign(supply_drop_rated=drop)), model=model,
                    kb=kb)["faults"][0]
    tail = drop.copy()
    tail[-30:] = 5.0
    got = prognose(history_from_frame(df.assign(supply_drop_rated=tail)), model=model,
                   kb=kb)["faults"][0]
    assert not got.get("over_limit") and got["trend_of"] == "supply_drop_rated"
    assert got["indicator"]["now"] < 0.2 and "measured" not in got["indicator"]
    assert got["limit_in_running_hours"]["estimate"] == pytest.approx(
        good["limit_in_running_hours"]["estimate"], rel=0.05)
    stopped = drop.copy()
    stopped[-36 * 60:] = np.nan                     # the last 36 of 60 h without a reading
    sizes = prognose(history_from_frame(df), model=model, kb=kb)["faults"][0]
    got = prognose(history_from_frame(df.assign(supply_drop_rated=stopped)), model=model,
                   kb=kb)["faults"][0]
    assert "trend_of" not in got and got["readings_stopped_running_hours"] < 25.0
    assert got["limit_in_running_hours"] == sizes["limit_in_running_hours"]
    bad = df.assign(supply_drop_rated=drop).astype({"supply_drop_rated": object})
    bad.loc[7, "supply_drop_rated"] = "abc"
    bad.to_csv(tmp_path / "bad.csv", index=False)
    code, _out, err = run_cli("prognose", str(tmp_path / "bad.csv"))
    assert code == 2 and "supply_drop_rated" in err and "row 9" in err, err
    assert len(err.strip().splitlines()) == 1, err


def test_results_files_a_parser_would_take_are_refused_naming_the_line(tmp_path, run_cli):
    """A results file cut short in its last row, separated by ';', in UTF-16, or whose time
    goes back (rows that pandas would read, or sort, without a word): ``prognose`` gives one
    line naming the file and the line, exit 2 (``report``'s: tests/test_report.py)."""
    df = _frame(hours=3.0, top="F3")
    good = tmp_path / "good.csv"
    df.to_csv(good, index=False)
    text = good.read_text()
    cases = {"cut.csv": (text.rstrip("\n")[:-12], "cut short", f":{len(df) + 1}:"),
             "semi.csv": (text.replace(",", ";"), "';' as separator", ":1:"),
             "back.csv": (text.replace("\n3600.0,", "\n30.0,", 1), "time goes back", ":")}
    for name, (body, _says, _where) in cases.items():
        (tmp_path / name).write_text(body)
    (tmp_path / "utf16.csv").write_text(text, encoding="utf-16")
    cases["utf16.csv"] = ("", "not UTF-8 text", ":1:")
    for name, (_body, says, where) in cases.items():
        code, _out, err = run_cli("prognose", str(tmp_path / name))
        assert code == 2 and says in err and f"{name}{where}" in err, (name, err)
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    code, out, err = run_cli("prognose", str(good))
    assert code == 0, err


def test_a_series_of_readings_given_for_results_is_told_as_such(run_cli, tmp_path, model):
    """prognose on the readings monitor reads (not its results): one line saying so and what
    to run, not 'results of an older fdi-expert'."""
    from fdi_expert.io.series import write_csv
    from fdi_expert.model.simulate import load_scenario, simulate
    from fdi_expert.resources import shipped
    run = simulate(model, load_scenario(shipped("scenarios/paper-bench.yaml"), model))
    src = tmp_path / "bench.csv"
    write_csv(src, {k: v for k, v in run.items() if k != "true_fault"})
    code, out, err = run_cli("prognose", src)
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert "this is a series of readings: run 'fdi-expert monitor' on it" in err, err
    assert "older" not in err, err
