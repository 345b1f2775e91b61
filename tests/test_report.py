"""`fdi-expert report RESULTS --html`: one self-contained, well-formed file with the status
timeline, the plots, the episodes with their evidence and next checks; rendered in headless
Chromium when it is installed."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from fdi_expert.channels import PAPER_SENSORS
from fdi_expert.diagnosis import load_diagnoser
from fdi_expert.io.series import write_csv
from fdi_expert.model.simulate import load_scenario, simulate
from fdi_expert.monitor import Monitor
from fdi_expert.report.html import read_results
from fdi_expert.resources import shipped

XHTML = "{http://www.w3.org/1999/xhtml}"


@pytest.fixture(scope="module")
def bench(model, tmp_path_factory):
    """The paper's bench test, its monitor results (CSV) and the in-memory run."""
    d = tmp_path_factory.mktemp("report")
    run = simulate(model, load_scenario(shipped("scenarios/paper-bench.yaml"), model))
    data = {ch: run[ch] for ch in PAPER_SENSORS}
    res = Monitor(load_diagnoser()).run(run["time"], data)
    path = d / "results.csv"
    write_csv(path, res.columns())
    return {"dir": d, "results": path, "run": res}


@pytest.fixture(scope="module")
def report(bench, run_cli_module):
    out = bench["dir"] / "report.html"
    code, _out, err = run_cli_module("report", bench["results"], "--html", out)
    assert code == 0, err
    assert re.search(r"wrote .*report\.html \(3,800 rows, 2 episode\(s\)\)", err)
    return out.read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def run_cli_module():
    import sys

    def _run(*args, input=None):
        p = subprocess.run([sys.executable, "-m", "fdi_expert.cli", *map(str, args)],
                           capture_output=True, text=True, input=input, timeout=300)
        return p.returncode, p.stdout, p.stderr
    return _run


def test_the_report_is_well_formed_xhtml(report):
    assert report.startswith("<!DOCTYPE html>")
    root = ET.fromstring(report[report.index("<html"):])     # raises if not well-formed
    assert root.tag == XHTML + "html"
    assert root.find(f"{XHTML}head/{XHTML}meta").get("charset") == "utf-8"


def test_the_report_is_self_contained(report):
    root = ET.fromstring(report[report.index("<html"):])
    for el in root.iter():
        for attr in ("src", "href", "{http://www.w3.org/1999/xlink}href"):
            v = el.get(attr)
            assert v is None or v.startswith(("#", "data:")), (el.tag, attr, v)
        assert not el.tag.endswith(("}script", "}link", "}iframe", "}img", "}object")), el.tag
    assert "@import" not in report and not re.search(r"url\((?!#)", report)
    # the only URLs are XML namespace names
    for url in re.findall(r"https?://[^\s\"'<>)]+", report):
        assert url.startswith(("http://www.w3.org/", "https://www.w3.org/")), url


def test_the_report_has_the_timeline_the_plots_and_the_episodes(report, bench):
    root = ET.fromstring(report[report.index("<html"):])
    svgs = list(root.iter("{http://www.w3.org/2000/svg}svg"))
    assert len(svgs) == 2                                    # the timeline and the figure
    timeline = svgs[0]
    fills = {r.get("fill") for r in timeline.iter("{http://www.w3.org/2000/svg}rect")}
    assert {"#4daf4a", "#e41a1c", "#bdbdbd"} <= fills        # normal, fault, indeterminate
    rows = root.findall(f".//{XHTML}table/{XHTML}tr")[1:]
    assert len(rows) == len(bench["run"].episodes) == 2
    first, second = ("".join(r.itertext()) for r in rows)
    assert "F3 clogged fuel filter" in first
    assert "fuel_filter_inlet_pressure increase" in first
    assert "filter differential pressure reading [filter_dp_reading]" in first
    assert "F4, F5, F6 (cannot be told apart" in second and "end of data" in second
    assert "leak inspection along the fuel lines [leak_inspection]" in second
    assert "Indeterminate rows" in report and "warming up after a start or a gap" in report


def test_episodes_read_back_from_the_results_are_the_monitors(bench):
    back = read_results(bench["results"]).result.episodes
    run = bench["run"].episodes
    assert [(e.kind, e.fault, e.group) for e in back] == [(e.kind, e.fault, e.group) for e in run]
    for a, b in zip(back, run):
        assert a.start == pytest.approx(b.start) and (a.end is None) == (b.end is None)
        if a.end is not None:
            assert a.end == pytest.approx(b.end)
        assert a.peak_probability == pytest.approx(b.peak_probability, abs=1e-6)


def test_an_episode_cut_by_a_stop_ends_where_the_monitor_ends_it(tmp_path):
    """The bench test with 650 s of rows missing during the clog (a stop longer than the
    monitor's 10 min): the report reads back the monitor's episodes, each ending at its own
    end, not at the first row after the stop."""
    dx = load_diagnoser()
    run = simulate(dx.model, load_scenario(shipped("scenarios/paper-bench.yaml"), dx.model))
    keep = (run["time"] < 1400.0) | (run["time"] >= 2050.0)
    cut = Monitor(dx).run(run["time"][keep], {ch: run[ch][keep] for ch in PAPER_SENSORS})
    path = tmp_path / "cut.csv"
    write_csv(path, cut.columns())
    back = read_results(path).result.episodes
    assert [(e.kind, e.fault) for e in back] == [(e.kind, e.fault) for e in cut.episodes]
    ends = [e.end for e in cut.episodes]
    assert 1399.0 in ends             # the clog's first episode ends at the stop's last row
    for a, b in zip(back, cut.episodes):
        assert a.start == pytest.approx(b.start) and (a.end is None) == (b.end is None)
        if a.end is not None:
            assert a.end == pytest.approx(b.end)


def test_an_episode_across_a_short_stop_is_one_as_the_monitor_keeps_it(tmp_path):
    """The bench test with the engine stopped for 60 s during the rough clog (the rows there
    indeterminate, then warming up): the monitor keeps the clog's episode across it, and the
    report reads back the same one episode, not one on each side of the stop."""
    dx = load_diagnoser()
    run = simulate(dx.model, load_scenario(shipped("scenarios/paper-bench.yaml"), dx.model))
    data = {ch: run[ch].copy() for ch in PAPER_SENSORS}
    stop = (run["time"] >= 1700.0) & (run["time"] < 1760.0)
    data["engine_speed"][stop] = 0.0
    data["rack_position"][stop] = 0.0
    res = Monitor(dx).run(run["time"], data)
    clog = [e for e in res.episodes if e.fault == "F3"]
    assert len(clog) == 1 and clog[0].start < 1700.0 < 1760.0 < clog[0].end, res.episodes
    path = tmp_path / "stop.csv"
    write_csv(path, res.columns())
    back = read_results(path).result.episodes
    assert [(e.kind, e.fault) for e in back] == [(e.kind, e.fault) for e in res.episodes]
    for a, b in zip(back, res.episodes):
        assert a.start == pytest.approx(b.start) and (a.end is None) == (b.end is None)
        if a.end is not None:
            assert a.end == pytest.approx(b.end)


@pytest.mark.parametrize("content, match", [
    ("time,engine_speed\n0,1500\n", r"column\(s\) status, p_no_fault, top_fault, group missing"
                                     r".*a series of readings: run 'fdi-expert monitor'"),
    ("time,status,p_no_fault,p_F1,top_fault,group\n0,broken,0.5,0.5,,\n",
     r"results\.csv:2: status 'broken'; expected one of normal, fault"),
    ("time,status,p_no_fault,p_F1,top_fault,group\n0,normal,high,0.5,,\n",
     r"results\.csv:2: column p_no_fault: 'high' is not a number"),
    ("time,status,p_no_fault,p_F1,top_fault,group\n", r"results\.csv: no rows"),
    ("time,status,p_no_fault,top_fault,group\n0,normal,0.9,,\n", r"no p_<fault> column"),
    ("time,status,p_no_fault,p_F1,top_fault,group\nyesterday,normal,0.9,0.1,,\n",
     r"results\.csv:2: time 'yesterday' is neither seconds nor an ISO 8601 time"),
])
def test_bad_results_are_one_line_exit_2_and_nothing_written(run_cli_module, tmp_path, content,
                                                             match):
    src = tmp_path / "results.csv"
    src.write_text(content)
    out = tmp_path / "report.html"
    code, stdout, err = run_cli_module("report", src, "--html", out)
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert re.search(match, err), err
    assert not out.exists()


def test_report_refuses_a_directory_an_empty_file_and_binary_junk(run_cli_module, tmp_path):
    (tmp_path / "d").mkdir()
    (tmp_path / "empty.csv").write_text("")
    (tmp_path / "junk.csv").write_bytes(bytes(range(128, 256)))
    for name, match in (("d", "is a directory"), ("empty.csv", "empty file"),
                        ("junk.csv", "not UTF-8 text")):
        code, _o, err = run_cli_module("report", tmp_path / name, "--html", tmp_path / "r.html")
        assert code == 2 and err.count("\n") == 1 and match in err, err
        assert not (tmp_path / "r.html").exists()


def test_report_refuses_a_wrong_suffix_and_a_missing_file(run_cli_module, bench, tmp_path):
    code, _o, err = run_cli_module("report", bench["results"], "--html", tmp_path / "r.txt")
    assert code == 2 and "--html" in err and ".html" in err
    code, _o, err = run_cli_module("report", tmp_path / "none.csv", "--html", tmp_path / "r.html")
    assert code == 2 and "none.csv: no such file" in err


def test_iso_times_are_shown_as_iso(run_cli_module, tmp_path):
    src = tmp_path / "results.csv"
    src.write_text("time,status,p_no_fault,p_F1,top_fault,group,z_engine_power\n"
                   "2026-12-01T00:00:00Z,normal,0.9,0.1,,,0.1\n"
                   "2026-12-01T00:00:01Z,fault,0.1,0.9,F1,F1,3.0\n")
    out = tmp_path / "r.html"
    code, _o, err = run_cli_module("report", src, "--html", out)
    assert code == 0, err
    text = out.read_text()
    assert "2026-12-01T00:00:01+00:00" in text


def test_a_units_mistake_is_named_as_the_monitor_named_it(model, run_cli_module, tmp_path):
    """The bench test logged with every temperature in kelvin: the monitor names the units
    mistake on its rows and episodes, and so do the episodes the report reads back from the
    results (it said 'unexplained anomaly ()')."""
    from fdi_expert.channels import TEMPERATURES
    run = simulate(model, load_scenario(shipped("scenarios/paper-bench.yaml"), model))
    data = {ch: run[ch] + (273.15 if ch in TEMPERATURES else 0.0) for ch in PAPER_SENSORS}
    res = Monitor(load_diagnoser()).run(run["time"], data)
    assert any(e.units == "kelvin" for e in res.episodes)
    src = tmp_path / "results.csv"
    write_csv(src, res.columns())
    back = read_results(src).result
    assert [(e.kind, e.units) for e in back.episodes if e.kind == "anomaly"] == \
        [(e.kind, e.units) for e in res.episodes if e.kind == "anomaly"]
    # the clog's fault episode was decided without the temperatures: it says so too (its
    # JSON said "units": null while they stayed excluded), live and read back
    clog = [e for e in res.episodes if e.kind == "fault" and e.fault == "F3"]
    assert clog and all(e.units == "kelvin" and e.to_dict()["units"] == "kelvin"
                        for e in clog), res.episodes
    assert "decided without the readings of a likely units mistake (kelvin)" in \
        clog[0].describe({})
    assert [(e.kind, e.fault, e.units) for e in back.episodes] == \
        [(e.kind, e.fault, e.units) for e in res.episodes]
    out = tmp_path / "r.html"
    code, _o, err = run_cli_module("report", src, "--html", out)
    assert code == 0, err
    text = out.read_text(encoding="utf-8")
    assert "likely units mistake (kelvin)</span>: those readings excluded" in text
    assert "unexplained anomaly</span> ()" not in text
    # its next checks are the logger's units, not the engine's (helper-28: filter dp, leak)
    row = text[text.index("likely units mistake (kelvin)</span>"):].split("</tr>")[0]
    assert "the logger's units first (kelvin)" in row and "[filter_dp_reading]" not in row
    # the clog's row names the units and still gives the engine's checks
    row = text[text.index("F3 clogged fuel filter"):].split("</tr>")[0]
    assert "decided without the readings of a likely units mistake (kelvin)" in row, row
    assert "the logger's units first (kelvin)" in row and "[filter_dp_reading]" in row, row
    # and troubleshoot from it says the same and asks for no engine check
    code, o, err = run_cli_module("troubleshoot", "--results", src, "--at", "500",
                                  input="quit\n")
    assert code == 0, err
    assert "STATUS: ANOMALY" in o and "likely units mistake (kelvin)" in o, o
    assert "Next check" not in o and "filter" not in o.split("STATUS:")[1], o
    # its JSON is the session's, ended "units"; it ends without a conclusion
    code, o, err = run_cli_module("troubleshoot", "--results", src, "--at", "500", "--format",
                                  "json", "--fail-on", "inconclusive", input="quit\n")
    doc = json.loads(o)
    assert code == 1 and doc["ended"] == "units" and doc["units"] == "kelvin", (code, doc)
    assert doc["steps"] == [] and "stop_at" in doc
    # the clog's fault episode (its temperatures excluded for the units) is troubleshot
    code, o, err = run_cli_module("troubleshoot", "--results", src, "--at", "1500",
                                  input="quit\n")
    assert code == 0, err
    assert "STATUS: FAULT" in o and "F3" in o and "[filter_dp_reading]" in o, o


def test_results_decided_with_another_knowledge_base_are_said_so(bench, run_cli_module,
                                                                 tmp_path):
    """The bench's results read with a knowledge base that is not the one the monitor used
    (the shipped one with the clogged filter's prior 0.2 instead of 0.02): the report and
    troubleshoot --results warn, naming a row whose probabilities their evidence does not give
    back; with the monitor's own knowledge base, no warning (its rows come back to 1e-6)."""
    kb = tmp_path / "other.yaml"
    text = shipped("knowledge/injection.yaml").read_text(encoding="utf-8")
    i = text.index("- id: F3")
    j = text.index("prior:", i)
    k = text.index("\n", j)
    kb.write_text(text[:j] + "prior: 0.2" + text[k:], encoding="utf-8")
    out = tmp_path / "r.html"
    code, _o, err = run_cli_module("report", bench["results"], "--html", out, "--kb", kb)
    assert code == 0, err
    (w,) = [ln for ln in err.splitlines() if "decided with another knowledge base" in ln]
    assert "give --model and --kb as the monitor had them" in w, w
    assert "decided with another knowledge base" in out.read_text(encoding="utf-8")
    code, _o, err = run_cli_module("troubleshoot", "--results", bench["results"], "--kb", kb,
                                   input="quit\n")
    assert "decided with another knowledge base" in err, err
    code, _o, err = run_cli_module("report", bench["results"], "--html", tmp_path / "s.html")
    assert code == 0 and "decided with another" not in err, err


@pytest.mark.skipif(shutil.which("chromium") is None, reason="Chromium not installed "
                    "(Debian: apt-get install chromium)")
def test_the_bench_report_renders_in_headless_chromium(tmp_path):
    out = tmp_path / "report.png"
    script = Path(__file__).resolve().parents[1] / "docs" / "render-report.sh"
    p = subprocess.run(["sh", str(script), str(out)], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 50_000


def test_the_report_read_in_bounded_memory_says_what_the_whole_table_says(bench):
    """The report reads the results without keeping their evidence (envelopes for the figure,
    the strongest rows read again): every section but the figure is the same as from the
    whole table, and the figure's series reach the same extremes."""
    import numpy as np

    from fdi_expert.report.html import build_html
    dx = load_diagnoser()
    whole, slim = read_results(bench["results"]), read_results(bench["results"],
                                                               evidence=False)
    assert slim.result.evidence.shape[1] == 0 and slim.figure is not None
    assert slim.result.episodes == whole.result.episodes

    def sections(r):
        text = build_html(r, dx=dx, threshold_z=dx.kb.membership["threshold_z"])
        return re.sub(r"<h2>Evidence and posteriors</h2>.*?</svg>", "", text, count=1,
                      flags=re.S)
    assert sections(slim) == sections(whole)
    s = slim.figure.series()
    assert np.nanmax(s.evidence) == np.nanmax(whole.result.evidence)
    assert np.nanmin(s.p_no_fault) == np.nanmin(whole.result.p_no_fault)


def test_the_report_reads_the_rows_it_needs_again_once(bench, monkeypatch):
    """``report`` asks for the episodes' strongest rows twice (whether another knowledge base
    decided the results, then the table of episodes): the file is read again once, for the
    rows the first asks, and the second finds them read (a pass over a large file each)."""
    import fdi_expert.report.html as html
    calls: list[list[int]] = []
    real = html._rows_again

    def counted(results, rows):
        calls.append(list(rows))
        return real(results, rows)
    monkeypatch.setattr(html, "_rows_again", counted)
    dx = load_diagnoser()
    slim = read_results(bench["results"], evidence=False)
    assert html.decided_elsewhere(slim, dx) is None
    html.build_html(slim, dx=dx, threshold_z=dx.kb.membership["threshold_z"])
    assert len(calls) == 1 and len(calls[0]) > len(slim.result.episodes), calls
    whole = read_results(bench["results"])
    assert html.build_html(whole, dx=dx, threshold_z=1.5) != ""      # from memory: no read
    assert len(calls) == 1


def test_results_out_of_time_order_or_with_empty_transient_cells(bench, run_cli_module,
                                                                 tmp_path):
    """Rows that go back in time are a one-line error naming the line (an episode is a stretch
    of rows in time); empty ``transient`` cells are read as 0, silently."""
    import pandas as pd
    df = pd.read_csv(bench["results"])
    df.loc[10, "time"], df.loc[11, "time"] = df.loc[11, "time"], df.loc[10, "time"]
    df.to_csv(tmp_path / "back.csv", index=False)
    code, _o, err = run_cli_module("report", tmp_path / "back.csv", "--html", tmp_path / "b.html")
    assert code == 2 and "back.csv:13: time goes back" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "b.html").exists()
    # a file cut short in its last row (copied while the monitor was writing it), or in UTF-16
    text = Path(bench["results"]).read_text()
    (tmp_path / "cut.csv").write_text(text.rstrip("\n")[:-40])
    (tmp_path / "u16.csv").write_text(text, encoding="utf-16")
    for name, says in (("cut.csv", "field(s) where the header has"),
                       ("u16.csv", "u16.csv:1: not UTF-8")):
        code, _o, err = run_cli_module("report", tmp_path / name, "--html", tmp_path / "d.html")
        assert code == 2 and says in err and len(err.splitlines()) == 1, err
        assert not (tmp_path / "d.html").exists()
    df = pd.read_csv(bench["results"])
    df.loc[5:20, "transient"] = np.nan
    df.to_csv(tmp_path / "blank.csv", index=False)
    code, _o, err = run_cli_module("report", tmp_path / "blank.csv", "--html", tmp_path / "c.html")
    assert code == 0 and "Warning" not in err, err


@pytest.mark.parametrize("column, value, match", [
    ("p_F3", "7", r"column p_F3: 7 is not a probability; expected a number from 0 to 1"),
    ("p_no_fault", "-0.5", r"column p_no_fault: -0.5 is not a probability"),
    ("top_fault", "F9", r"column top_fault: 'F9' is not a hypothesis of this table"),
])
def test_report_refuses_an_edited_probability_or_fault_naming_its_line(
        run_cli_module, bench, tmp_path, column, value, match):
    """One cell of the bench's results edited (helper-32's trial: p_F3 = 7 and top_fault = F9
    were drawn and summed as they stood): refused, naming the file line, nothing written."""
    import pandas as pd
    df = pd.read_csv(bench["results"], keep_default_na=False, dtype=str)
    df.loc[1498, column] = value                    # file line 1500 (the header is line 1)
    bad = tmp_path / "edited.csv"
    df.to_csv(bad, index=False)
    out = tmp_path / "r.html"
    code, _o, err = run_cli_module("report", bad, "--html", out)
    assert code == 2 and err.count("\n") == 1, err
    assert "edited.csv:1500:" in err and re.search(match, err), err
    assert not out.exists()
