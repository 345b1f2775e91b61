"""Fleet history on Dask: Parquet in and out, the registry, `fleet monitor` equal to `monitor`
on each engine's concatenated history (a LocalCluster of 2 workers started here), and
`fleet backtest` reporting the episodes an edited knowledge base gains and loses."""

from __future__ import annotations

import json
import re

import numpy as np
import pandas as pd
import pytest

from fdi_expert.errors import InputError
from fdi_expert.fleet import (
    compare_episodes,
    discover,
    fleet_backtest,
    fleet_monitor,
    load_registry,
)
from fdi_expert.fleet.synth import SeededFault, make_fleet
from fdi_expert.io.parquet import read_parquet_series, write_parquet
from fdi_expert.resources import shipped

FAULTS = (SeededFault("ME-002", "F3", 0.08, 2600.0),
          SeededFault("ME-003", "F1", 0.10, 900.0, cylinder=2, direction="decrease"))


@pytest.fixture(scope="module")
def history(tmp_path_factory):
    d = tmp_path_factory.mktemp("fleet") / "history"
    make_fleet(d, engines=3, days=2, rows_per_day=1800, faults=FAULTS, seed=7)
    return d


@pytest.fixture(scope="module")
def monitored(history, tmp_path_factory):
    out = tmp_path_factory.mktemp("fleet-out") / "results"
    return out, fleet_monitor(history, out=out, workers=2)


def test_parquet_series_round_trip_with_units_and_timestamps(tmp_path):
    t = pd.date_range("2026-12-01", periods=4, freq="s", tz="UTC").tz_convert(None).to_numpy()
    write_parquet(tmp_path / "s.parquet", {"time": t, "engine_speed": np.full(4, 1500.0),
                                           "pump_inlet_pressure": [1.6, np.nan, 1.6, 1.6]})
    s = read_parquet_series(tmp_path / "s.parquet")
    assert s.time.tolist() == [0.0, 1.0, 2.0, 3.0]
    assert np.isnan(s.channels["pump_inlet_pressure"][1])
    import pyarrow.parquet as pq
    meta = json.loads(pq.read_schema(tmp_path / "s.parquet").metadata[b"fdi_expert.units"])
    assert meta == {"engine_speed": "rpm", "pump_inlet_pressure": "bar"}


def test_a_parquet_file_in_other_units_is_refused(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq
    table = pa.table({"time": [0.0, 1.0], "pump_inlet_pressure": [160.0, 160.0]})
    table = table.replace_schema_metadata({b"fdi_expert.units": b'{"pump_inlet_pressure": "kPa"}'})
    pq.write_table(table, tmp_path / "k.parquet")
    with pytest.raises(InputError, match=r"k\.parquet: column pump_inlet_pressure is in 'kPa' "
                                         r"\(schema metadata\); expected 'bar'"):
        read_parquet_series(tmp_path / "k.parquet")
    (tmp_path / "bad.parquet").write_bytes(b"not parquet at all")
    with pytest.raises(InputError, match=r"bad\.parquet: not a Parquet file"):
        read_parquet_series(tmp_path / "bad.parquet")
    # the table's own units in other spellings are the same units
    table = pa.table({"time": [0.0, 1.0], "exhaust_temp_cyl1": [400.0, 401.0],
                      "engine_speed": [1500.0, 1500.0], "pump_inlet_pressure": [1.6, 1.6]})
    table = table.replace_schema_metadata({b"fdi_expert.units": json.dumps(
        {"exhaust_temp_cyl1": "degC", "engine_speed": "r/min",
         "pump_inlet_pressure": "bar(g)"}).encode()})
    pq.write_table(table, tmp_path / "spelled.parquet")
    assert read_parquet_series(tmp_path / "spelled.parquet").channels["exhaust_temp_cyl1"][1] \
        == 401.0


def test_a_parquet_file_of_one_row_group_is_read_in_bounded_memory(tmp_path):
    """pandas' to_parquet writes one row group below 64 M rows; pyarrow's default reader holds
    the whole group while it hands out batches, the series reader streams it: the same
    columns read, the Arrow memory it holds does not grow with the rows, the same values."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from fdi_expert.io.parquet import ParquetReader
    rng = np.random.default_rng(3)
    chans = ("engine_speed", "rack_position", "engine_power", "fuel_filter_inlet_pressure",
             "pump_inlet_pressure")

    def held(n):
        path = tmp_path / f"one-{n}.parquet"
        cols = {"time": np.arange(n, dtype=float), **{c: rng.normal(1.6, 0.01, n) for c in chans}}
        pq.write_table(pa.table(cols), path, row_group_size=n)
        reader = ParquetReader(path)
        out = []
        for chunks in (reader, pq.ParquetFile(path).iter_batches(batch_size=8192,
                                                                   columns=reader.columns)):
            base, top, rows = pa.total_allocated_bytes(), 0, 0
            for c in chunks:
                top = max(top, pa.total_allocated_bytes() - base)
                rows += len(c)
            assert rows == n
            out.append(top)
        return out, path, cols

    (ours, whole), _, _ = held(400_000)
    (ours2, whole2), path, cols = held(800_000)
    # 400,000 rows more of 6 float columns are 19.2 MB: the default reader holds most of them
    # (17.7 MB here), the stream none (0.05 MB)
    assert whole2 - whole > 0.5 * 400_000 * 6 * 8
    assert ours2 - ours < 0.1 * (whole2 - whole)
    assert ours2 < whole2
    s = read_parquet_series(path)
    assert np.array_equal(s.channels["pump_inlet_pressure"], cols["pump_inlet_pressure"])


def test_the_fleet_task_sets_the_allocator_a_dask_worker_is_started_with():
    """Dask's nanny starts workers with MALLOC_TRIM_THRESHOLD_=65536, which halves the
    monitor's speed (benchmarks/run.py, "Dask worker env"); each engine's task sets glibc's
    thresholds back, once per process."""
    import platform

    from fdi_expert.fleet import engine
    engine.allocator_for_arrays.cache_clear()
    got = engine.allocator_for_arrays()
    import sys
    if platform.system() == "Linux" and platform.libc_ver()[0] == "glibc" \
            and sys.maxsize > 2**32:
        assert got is True
    else:
        assert got is False
    assert engine.allocator_for_arrays.cache_info().currsize == 1


def _profiling(dask_worker):
    import dask
    return (dask.config.get("distributed.worker.profile.enabled"),
            "profile" in dask_worker.periodic_callbacks)


def test_the_workers_fleet_monitor_starts_run_without_dasks_profiler():
    """Dask's statistical profiler samples a worker's stack every 10 ms and keeps an hour of
    samples (benchmarks/fleet.py: a worker's time and peak memory with it); the LocalCluster
    that fleet runs start has it off in every worker."""
    from fdi_expert.fleet.run import dask_client

    with dask_client(workers=1) as client:
        got = client.run(_profiling)
    assert got and all(v == (False, False) for v in got.values()), got


def test_monitor_reads_and_writes_parquet_as_it_does_csv(run_cli, tmp_path):
    code, _, err = run_cli("simulate", "shipped:scenarios/paper-bench.yaml", "--out",
                           tmp_path / "b.parquet")
    assert code == 0, err
    code, _, err = run_cli("simulate", "shipped:scenarios/paper-bench.yaml", "--out",
                           tmp_path / "b.csv")
    assert code == 0, err
    for src in ("b.parquet", "b.csv"):
        code, _, err = run_cli("monitor", tmp_path / src, "--out", tmp_path / f"r-{src}.parquet")
        assert code == 0, err
    a = pd.read_parquet(tmp_path / "r-b.parquet.parquet")
    b = pd.read_parquet(tmp_path / "r-b.csv.parquet")
    assert list(a["status"]) == list(b["status"])
    assert np.allclose(a["p_no_fault"], b["p_no_fault"], equal_nan=True, atol=1e-4)
    code, _, err = run_cli("monitor", tmp_path / "b.csv", "--out", tmp_path / "r.parquet",
                           "--state", tmp_path / "s.json")
    assert code == 2 and "a resumable run (--state) writes CSV results" in err


def test_the_layout_is_checked(tmp_path):
    (tmp_path / "engine_id=ME-1" / "2026-12-01").mkdir(parents=True)
    with pytest.raises(InputError, match=r"2026-12-01: not in the layout; expected a folder "
                                         r"day=<YYYY-MM-DD>"):
        discover(tmp_path)
    with pytest.raises(InputError, match=r"nope: no such directory"):
        discover(tmp_path / "nope")


def test_a_day_folder_holds_parquet_files_of_a_calendar_day(tmp_path):
    day = tmp_path / "engine_id=ME-1" / "day=2026-12-01"
    day.mkdir(parents=True)
    write_parquet(day / "part-0.parquet", {"time": [0.0, 1.0], "engine_speed": [1500.0, 1500.0]})
    (day / "part-1.csv").write_text("time,engine_speed\n2,1500\n")
    with pytest.raises(InputError, match=r"part-1\.csv: not a Parquet file"):
        discover(tmp_path)
    (day / "part-1.csv").unlink()
    assert len(discover(tmp_path)["ME-1"]) == 1
    (tmp_path / "engine_id=ME-1" / "day=2026-13-45").mkdir()
    with pytest.raises(InputError, match=r"day=2026-13-45: not in the layout; expected a folder "
                                         r"day=<YYYY-MM-DD> \(a calendar date\)"):
        discover(tmp_path)


def test_the_registry_is_validated_like_every_yaml_file(tmp_path, history):
    p = tmp_path / "engines.yaml"
    p.write_text("kind: fdi-expert-fleet-registry\nengines:\n  ME-001: {model: nope.yaml}\n")
    with pytest.raises(InputError, match=r"engines\.yaml:3: engines\.ME-001\.model: no such file "
                                         r"'nope\.yaml'"):
        load_registry(p)
    p.write_text("kind: fdi-expert-fleet-registry\nengines:\n  ME-001: {threshold: 2}\n")
    with pytest.raises(InputError, match=r"threshold: 2 is not allowed; expected a number in "
                                         r"\(0, 1\)"):
        load_registry(p)
    p.write_text("kind: fdi-expert-fleet-registry\nengines:\n  ME-001: {modle: x}\n")
    with pytest.raises(InputError, match=r"engines\.ME-001\.modle: unknown key"):
        load_registry(p)
    p.write_text("kind: fdi-expert-fleet-registry\nengines:\n  ME-001:\n"
                 "    model: shipped:models/reference-engine.yaml\n    threshold: 0.6\n")
    reg = load_registry(p)
    assert reg.entry("ME-001").threshold == 0.6 and reg.entry("ME-001").registered
    assert not reg.entry("ME-009").registered


def test_fleet_results_equal_monitor_on_each_engines_concatenated_history(monitored, history):
    from fdi_expert.diagnosis import load_diagnoser
    from fdi_expert.monitor import Monitor
    dx = load_diagnoser()
    out, summary = monitored
    assert summary["total"]["engines"] == 3 and summary["total"]["failed"] == 0
    parts = discover(history)
    for eid, days in parts.items():
        frames = [pd.read_parquet(f) for p in days for f in p.files]
        hist = pd.concat(frames, ignore_index=True)
        t = (hist["time"] - hist["time"].iloc[0]).dt.total_seconds().to_numpy()
        chans = {c: hist[c].to_numpy(dtype=float) for c in hist.columns
                 if c not in ("time", "true_fault")}
        whole = Monitor(dx).run(t, chans)
        res = pd.concat([pd.read_parquet(out / f"engine_id={eid}" / f"day={p.day}")
                         for p in days], ignore_index=True)
        assert len(res) == len(hist)
        assert list(res["status"]) == list(whole.status), eid
        assert np.allclose(res["p_no_fault"].to_numpy(dtype=float), whole.p_no_fault,
                           rtol=0, atol=1e-12, equal_nan=True), eid
        assert (res["time"].to_numpy() == hist["time"].to_numpy()).all()
        eps = summary["episodes"][eid]
        assert [(e["fault"], e["start"]) for e in eps] == \
            [(e.fault or None, e.start) for e in whole.episodes]
        # the per-day table, counted by the task as it wrote: that of the results dataset
        for p in days:
            st = pd.read_parquet(out / f"engine_id={eid}" / f"day={p.day}")["status"]
            row = next(d for d in summary["days"] if (d["engine_id"], d["day"]) == (eid, p.day))
            assert (row["rows"], row["fault"], row["anomaly"], row["indeterminate"]) == \
                (len(st), int((st == "fault").sum()), int((st == "anomaly").sum()),
                 int((st == "indeterminate").sum())), (eid, p.day)


def test_fleet_summary_names_the_seeded_faults_and_no_false_alarm(monitored):
    out, s = monitored
    by = {e["engine_id"]: e for e in s["engines"]}
    assert by["ME-001"]["episodes"] == 0 and by["ME-001"]["labels"]["false_alarm_rate"] == 0.0
    # each day logs 30 min (the engine stopped between): ME-002's clog starts on the second
    # day, ME-003's injector on the first and goes on the next, an episode each day (a gap
    # of more than episode_gap_s splits an episode)
    assert by["ME-002"]["episodes_per_fault"] == {"F3": 1}
    assert by["ME-003"]["episodes_per_fault"] == {"F1": 2}
    assert s["total"]["false_alarm_rate"] == 0.0
    assert len(s["days"]) == 6 and all(d["rows"] == 1800 for d in s["days"])
    assert "not in the registry use the defaults" in s["notes"][0]
    assert json.loads((out / "fleet-summary.json").read_text())["total"] == s["total"]


def test_backtest_reports_the_episodes_an_edit_gains_and_loses(history, tmp_path):
    kb = shipped("knowledge/injection.yaml").read_text(encoding="utf-8")
    # an edit that makes the filter fault (F3) all but impossible: its episode is lost (or
    # taken by another fault), and nothing is gained on the healthy engine
    edited = tmp_path / "edited.yaml"
    edited.write_text(kb.replace("- id: F3\n  name: clogged fuel filter\n  prior: 0.02",
                                 "- id: F3\n  name: clogged fuel filter\n  prior: 1.0e-09"),
                      encoding="utf-8")
    assert edited.read_text() != kb
    b = fleet_backtest(history, kb=edited, workers=2)
    by = {e["engine_id"]: e for e in b["engines"]}
    assert by["ME-001"]["gained"] == [] and by["ME-001"]["lost"] == []
    e2 = by["ME-002"]
    assert e2["episodes_old"] == 1
    assert len(e2["lost"]) + len(e2["changed"]) == 1
    assert all(x["fault"] == "F3" for x in e2["lost"])
    assert all(x["old"]["fault"] == "F3" for x in e2["changed"])
    assert by["ME-003"]["lost"] == [] and by["ME-003"]["gained"] == []
    assert b["total"]["lost"] + b["total"]["changed"] >= 1


def test_compare_episodes_by_overlap():
    old = [{"kind": "fault", "start": 100.0, "end": 200.0, "fault": "F3", "group": ["F3"]},
           {"kind": "fault", "start": 500.0, "end": 800.0, "fault": "F6", "group": ["F4", "F5", "F6"]}]
    new = [{"kind": "fault", "start": 110.0, "end": 205.0, "fault": "F3", "group": ["F3"]},
           {"kind": "fault", "start": 900.0, "end": 950.0, "fault": "F1", "group": ["F1"]},
           {"kind": "fault", "start": 400.0, "end": 820.0, "fault": "F6", "group": ["F4", "F5", "F6"]}]
    c = compare_episodes(new, old)
    assert [e["fault"] for e in c["gained"]] == ["F1"] and c["lost"] == []
    assert len(c["changed"]) == 1 and c["changed"][0]["new"]["start"] == 400.0


def test_cli_fleet_monitor_text_json_and_bad_paths(run_cli, history, tmp_path):
    code, out, err = run_cli("fleet", "monitor", history, "--out", tmp_path / "r",
                             "--workers", "2")
    assert code == 0, err
    assert "fleet: 3 engine(s), 10,800 rows, 3 episode(s)" in out
    assert "fleet: 3/3 engine(s) done" in err
    code, out, err = run_cli("fleet", "monitor", history, "--out", tmp_path / "r",
                             "--workers", "2", "--format", "json")
    assert code == 0 and json.loads(out)["total"]["engines"] == 3
    code, out, err = run_cli("fleet", "monitor", history, "--out", history / "x")
    assert code == 2 and "must not be inside the history" in err
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "keep.txt").write_text("mine")
    code, out, err = run_cli("fleet", "monitor", history, "--out", tmp_path / "full")
    assert code == 2 and "is not empty and holds no fleet results" in err
    assert (tmp_path / "full" / "keep.txt").read_text() == "mine"
    code, out, err = run_cli("fleet", "backtest", history, "--kb", tmp_path / "nope.yaml")
    assert code == 2 and "nope.yaml: no such file" in err and "Traceback" not in err


def test_registry_files_are_loaded_before_the_run_and_old_results_replaced(run_cli, history,
                                                                            tmp_path):
    reg = tmp_path / "engines.yaml"
    reg.write_text("kind: fdi-expert-fleet-registry\nengines:\n  ME-001:\n"
                   "    kb: shipped:models/reference-engine.yaml\n")
    out = tmp_path / "r"
    code, _, err = run_cli("fleet", "monitor", history, "--out", out, "--registry", reg)
    assert code == 2 and "reference-engine.yaml" in err and "Traceback" not in err, err
    assert not out.exists() or not any(out.iterdir())          # nothing ran, nothing written
    # results of an engine the history no longer has do not stay in the results dataset
    code, _, err = run_cli("fleet", "monitor", history, "--out", out, "--workers", "1")
    assert code == 0, err
    (out / "engine_id=ME-OLD" / "day=2026-11-30").mkdir(parents=True)
    code, _, err = run_cli("fleet", "monitor", history, "--out", out, "--workers", "1")
    assert code == 0, err
    assert sorted(p.name for p in out.glob("engine_id=*")) == [
        "engine_id=ME-001", "engine_id=ME-002", "engine_id=ME-003"]


def test_an_engine_without_usable_channels_is_shown_undecided_with_its_warnings(run_cli,
                                                                                 tmp_path):
    h = tmp_path / "h"
    day = h / "engine_id=ME-X" / "day=2026-12-01"
    day.mkdir(parents=True)
    t = 1796170000.0 + np.arange(120.0)                     # Unix times
    write_parquet(day / "part-0.parquet", {"time": t, "ENGINE_SPEED": np.full(120, 1500.0)})
    code, out, err = run_cli("fleet", "monitor", h, "--out", tmp_path / "r", "--workers", "1")
    assert code == 0, err
    row = next(line for line in out.splitlines() if line.strip().startswith("ME-X "))
    assert "100.00%" in row                                  # undecided, not "0 % in fault"
    assert "ME-X: warning:" in out and "ENGINE_SPEED" in out


def test_false_alarms_are_counted_as_evaluate_counts_them_on_the_bench(model, tmp_path):
    """The bench with its labels (simulate --truth) as one engine's day: the fleet's false
    alarms are evaluate's alarm rows in the healthy stretches (fault or anomaly, the 120 s
    after a repair apart): 0, where the rows between the repair and the end of its episode
    used to count (7.06 %); and the label column it reads is not called ignored."""
    import os

    from fdi_expert import Monitor, load_diagnoser
    from fdi_expert.evaluate.scoring import score_bench
    from fdi_expert.fleet.dataset import discover
    from fdi_expert.fleet.engine import EngineJob, run_engine
    from fdi_expert.model.simulate import load_scenario, simulate

    sc = load_scenario(shipped("scenarios/paper-bench.yaml"), model)
    run = simulate(model, sc)
    day = tmp_path / "history" / "engine_id=BENCH" / "day=2026-12-01"
    os.makedirs(day)
    write_parquet(day / "a.parquet", dict(run))
    job = EngineJob("BENCH", discover(tmp_path / "history")["BENCH"],
                    str(shipped("models/reference-engine.yaml")),
                    (str(shipped("knowledge/injection.yaml")),))
    got = run_engine(job)
    labels = got["results"][0]["labels"]
    res = Monitor(load_diagnoser()).run(run["time"], {k: v for k, v in run.items()
                                                      if k not in ("time", "true_fault")})
    bench = score_bench(res, faults=tuple((f.spec, f.onset, f.end, f.severity)
                                          for f in sc.faults))
    assert labels["healthy_rows_in_alarm"] == bench["alarm_rows_healthy"] == 0, labels
    assert labels["false_alarm_rate"] == 0.0 and labels["rows_after_repair"] == 120
    assert labels["healthy_rows"] + labels["rows_after_repair"] + labels["faulty_rows"] == 3800
    assert not any("true_fault" in w for w in got["warnings"]), got["warnings"]


def test_a_files_labels_are_handed_out_in_the_monitors_chunks(tmp_path):
    """The true_fault column is read as a stream beside the chunks, whatever their lengths
    (missing cells healthy); a file without it has no labels."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from fdi_expert.fleet.engine import _Truth
    n = 20_000
    lab = np.where(np.arange(n) % 7 == 0, "F3", "none").astype(object)
    lab[5] = None
    pq.write_table(pa.table({"time": np.arange(n, dtype=float), "true_fault": list(lab)}),
                   tmp_path / "l.parquet", row_group_size=3000)
    tr = _Truth(str(tmp_path / "l.parquet"))
    got = np.concatenate([tr.take(k) for k in (8192, 1, 8191, 3616)])
    want = np.array(["" if v is None else v for v in lab], dtype=object)
    assert tr.present and (got == want).all()
    with pytest.raises(InputError, match=r"l\.parquet: true_fault has fewer rows"):
        tr.take(1)
    write_parquet(tmp_path / "u.parquet", {"time": [0.0, 1.0], "engine_speed": [1.0, 1.0]})
    assert not _Truth(str(tmp_path / "u.parquet")).present


def test_label_counts_do_not_depend_on_how_the_rows_are_chunked():
    """The fleet adds each chunk's labels as the monitor decides it (a labelled file is read as
    a stream): the counts of any chunking are those of the whole file, a fault's end and its
    grace carried across chunk boundaries."""
    from fdi_expert.fleet.engine import _Labels
    rng = np.random.default_rng(5)
    for _ in range(20):
        n = int(rng.integers(50, 600))
        time = np.cumsum(rng.choice([1.0, 1.0, 1.0, 40.0], n))
        truth = np.where(rng.random(n) < 0.3, "F3", rng.choice(["", "none"], n)).astype(object)
        truth[rng.integers(0, n, 3)] = "F1"
        runs = rng.integers(1, 40, n)          # faults in stretches, as histories have them
        truth = np.repeat(truth, runs)[:n]
        status = rng.choice(["normal", "fault", "anomaly", "indeterminate"], n)
        whole = _Labels()
        whole.add(truth, status, time)
        parts = _Labels()
        cuts = np.sort(rng.choice(np.arange(1, n), int(rng.integers(1, 12)), replace=False))
        for a, b in zip(np.r_[0, cuts], np.r_[cuts, n]):
            parts.add(truth[a:b], status[a:b], time[a:b])
        assert parts.to_dict() == whole.to_dict()


@pytest.mark.parametrize(("kind", "expect"), [
    ("zone", "timestamp[us, tz=Europe/Oslo]"), ("utc", "timestamp[us, tz=UTC]"),
    ("naive", "timestamp[us]"), ("int", "int64")], ids=["zone", "utc", "naive", "int"])
def test_results_keep_the_type_of_the_input_time(model, tmp_path, kind, expect):
    """Parquet timestamps came back without their zone, and whole Unix seconds as float64, in
    the results of monitor and of a fleet."""
    import pyarrow.parquet as pq

    from fdi_expert import Monitor, load_diagnoser
    from fdi_expert.fleet.dataset import discover
    from fdi_expert.fleet.engine import EngineJob, run_engine
    from fdi_expert.model.simulate import load_scenario, simulate
    from fdi_expert.monitor.driver import run_monitor

    run = simulate(model, load_scenario(shipped("scenarios/paper-bench.yaml"), model))
    df = pd.DataFrame({k: v[:120] for k, v in run.items() if k != "true_fault"})
    df["time"] = {"zone": pd.date_range("2026-12-01", periods=120, freq="s", tz="Europe/Oslo"),
                  "utc": pd.date_range("2026-12-01", periods=120, freq="s", tz="UTC"),
                  "naive": pd.date_range("2026-12-01", periods=120, freq="s"),
                  "int": (1_800_000_000 + np.arange(120)).astype(np.int64)}[kind]
    day = tmp_path / "history" / "engine_id=ME" / "day=2026-12-01"
    day.mkdir(parents=True)
    df.to_parquet(day / "a.parquet")
    assert str(pq.read_schema(day / "a.parquet").field("time").type) == expect
    run_monitor(Monitor(load_diagnoser()), source=str(day / "a.parquet"),
                out=str(tmp_path / "r.parquet"), warn=lambda w: None)
    assert str(pq.read_schema(tmp_path / "r.parquet").field("time").type) == expect
    job = EngineJob("ME", discover(tmp_path / "history")["ME"],
                    str(shipped("models/reference-engine.yaml")),
                    (str(shipped("knowledge/injection.yaml")),), out=str(tmp_path / "out"))
    assert "error" not in run_engine(job)
    got = pq.read_table(next((tmp_path / "out").rglob("*.parquet")))
    assert str(got.schema.field("time").type) == expect
    assert got.column("time").to_pylist() == pq.read_table(day / "a.parquet").column(
        "time").to_pylist()



def test_fleet_prognose_lists_what_is_due_most_urgent_first(monitored, run_cli, tmp_path):
    """`fleet prognose` on the fleet's results: each engine through `prognose`'s code. The
    seeded faults of two 30-min days are too short to trend, so nothing is due; an engine whose
    filter clogs steadily for 60 running hours (its results written as `fleet monitor` writes
    them) is listed, and one past its limit first."""
    import shutil

    from fdi_expert.fleet.prognosis import fleet_prognose
    out, _s = monitored
    r = fleet_prognose(out)
    assert [p["engine_id"] for p in r["engines"]] == ["ME-001", "ME-002", "ME-003"]
    by = {p["engine_id"]: p for p in r["engines"]}
    assert by["ME-001"]["faults"] == []
    assert [f["trend"] for f in by["ME-002"]["faults"]] == ["none"]
    # ME-003's injector is seeded at 10 %, F1's limit: sized at about that, and if listed as
    # due, then as past its limit (no trend in an hour of data)
    (f1,) = by["ME-003"]["faults"]
    assert f1["fault"] == "F1" and abs(f1["severity"]["now"] - 0.10) < 0.03
    assert all(d["engine_id"] == "ME-003" and d["over_limit"] for d in r["due"])

    res = tmp_path / "results"
    shutil.copytree(out, res)
    t = pd.Timestamp("2026-12-01", tz="UTC") + pd.to_timedelta(np.arange(0, 60 * 3600, 60), "s")
    for eid, s0, rate, top in (("ME-010", 0.05, 0.002, "F3"), ("ME-011", 0.35, 0.0, "F3"),
                               ("ME-012", 0.02, 0.001, "F6")):
        s = s0 + rate * np.arange(t.size) / 60.0 + np.random.default_rng(2).normal(0, 0.004,
                                                                                    t.size)
        df = pd.DataFrame({"time": t, "status": "fault", "top_fault": top, "note": "",
                           "group": "F4 F5 F6" if top == "F6" else top,
                           "severity": s, "severity_low": s - 0.02, "severity_high": s + 0.02,
                           "severity_variant": ""})
        d = res / f"engine_id={eid}" / "day=2026-12-01"
        d.mkdir(parents=True)
        df.to_parquet(d / "part-0.parquet", index=False)
    code, text, err = run_cli("fleet", "prognose", str(res), "--within", "1000")
    assert code == 0, err
    code, js, err = run_cli("fleet", "prognose", str(res), "--within", "1000", "--format", "json")
    due = json.loads(js)["due"]
    # a delivery loss named F6: its group's F4 and F5 trended on the same rows, each due at
    # its own limit, as prognose does
    assert {d["fault"] for d in due if d["engine_id"] == "ME-012"} == {"F4", "F5", "F6"}
    due = [d for d in due if d["engine_id"] not in ("ME-003", "ME-012")]
    assert [(d["engine_id"], d["over_limit"]) for d in due] == [("ME-011", True),
                                                                 ("ME-010", False)]
    assert 0 < due[1]["limit_in_running_hours"]["estimate"] < 1000
    assert "over its limit now" in text and "ME-010" in text
    # a window that holds the low end of ME-010's interval but not its estimate: may be due
    lim = due[1]["limit_in_running_hours"]
    assert lim["low"] < lim["estimate"]
    w = f"{(lim['low'] + lim['estimate']) / 2:.1f}"
    code, js, err = run_cli("fleet", "prognose", str(res), "--within", w, "--format", "json")
    got = json.loads(js)
    assert "ME-010" not in {d["engine_id"] for d in got["due"]}
    assert [d["fault"] for d in got["may_be_due"] if d["engine_id"] == "ME-010"] == ["F3"]
    assert all(d["limit_in_running_hours"]["low"] <= float(w) < d["limit_in_running_hours"]
               ["estimate"] for d in got["may_be_due"])
    code, text, err = run_cli("fleet", "prognose", str(res), "--within", w)
    assert code == 0 and "may be due within" in text
    code, _o, err = run_cli("fleet", "prognose", str(tmp_path / "nowhere"))
    assert code == 2 and "no such directory" in err


def test_fleet_prognose_names_each_variant_and_refuses_the_history_it_was_given(
        history, run_cli, tmp_path):
    """An engine whose contaminated fuel was sized as two modes gets one line per mode in the
    text (not "F2 none, F2 none"); the history folder instead of the results is a one-line
    error that names the missing columns, not pyarrow's message."""
    t = pd.Timestamp("2026-12-01", tz="UTC") + pd.to_timedelta(np.arange(0, 20 * 3600, 60), "s")
    s = np.full(t.size, 0.06)
    mode = np.where(np.arange(t.size) % 2 == 0, "mode=viscosity_up", "mode=density_down")
    df = pd.DataFrame({"time": t, "status": "fault", "top_fault": "F2", "note": "",
                       "group": "F2", "severity": s, "severity_low": s - 0.02,
                       "severity_high": s + 0.02, "severity_variant": mode})
    d = tmp_path / "res" / "engine_id=ME-030" / "day=2026-12-01"
    d.mkdir(parents=True)
    df.to_parquet(d / "part-0.parquet", index=False)
    code, text, err = run_cli("fleet", "prognose", str(tmp_path / "res"))
    assert code == 0, err
    line = next(ln for ln in text.splitlines() if "ME-030:" in ln)
    assert "F2 (mode=viscosity_up)" in line and "F2 (mode=density_down)" in line, line
    code, _o, err = run_cli("fleet", "prognose", str(history))
    assert code == 2 and "no column status" in err and "--out" in err, err
    assert "FieldRef" not in err and len(err.strip().splitlines()) == 1, err


def test_fleet_prognose_reads_a_column_that_only_later_days_have(tmp_path):
    """An engine's first day written without ``supply_drop_rated`` (an older fdi-expert), the
    later ones with it: the column is read from the days that have it (the lift pump's trend
    is then the readings', as ``prognose`` gives on the same rows), not dropped for all."""
    from fdi_expert.diagnosis import load_diagnoser
    from fdi_expert.faults import FaultSpec
    from fdi_expert.fleet.prognosis import fleet_prognose
    from fdi_expert.indicators import indicator_value
    from fdi_expert.model import load_default_model
    from fdi_expert.prognosis import history_from_frame, prognose
    model = load_default_model()
    t = pd.Timestamp("2026-12-01", tz="UTC") + pd.to_timedelta(np.arange(0, 72 * 3600, 60), "s")
    s = 0.02 + 0.001 * np.arange(t.size) / 60.0 + np.random.default_rng(2).normal(0, 0.004,
                                                                                 t.size)
    df = pd.DataFrame({"time": t, "status": "fault", "top_fault": "F4", "note": "",
                       "group": "F4", "severity": s, "severity_low": s - 0.02,
                       "severity_high": s + 0.02, "severity_variant": "",
                       "supply_drop_rated": indicator_value(model, "supply_drop_rated",
                                                            FaultSpec("F4"), 1.3 * s)})
    for k, day in enumerate(("2026-12-01", "2026-12-02", "2026-12-03")):
        part = df.iloc[k * 1440:(k + 1) * 1440]
        if k == 0:
            part = part.drop(columns=["supply_drop_rated"])
        d = tmp_path / "res" / "engine_id=ME-020" / f"day={day}"
        d.mkdir(parents=True)
        part.to_parquet(d / "part-0.parquet", index=False)
    (f4,) = fleet_prognose(tmp_path / "res")["engines"][0]["faults"]
    assert f4["trend_of"] == "supply_drop_rated"
    want = prognose(history_from_frame(df.assign(supply_drop_rated=df["supply_drop_rated"]
                                                 .where(np.arange(len(df)) >= 1440))),
                    model=model, kb=load_diagnoser().kb)["faults"][0]
    assert f4["limit_in_running_hours"] == want["limit_in_running_hours"]


def test_a_fleet_on_a_knowledge_base_of_two_faults_at_once_lists_each_faults_episodes(
        history, tmp_path):
    """``network: {max_faults: 2}``: each engine's results carry ``fault_episodes`` beside its
    alarms' episodes (the clog of ME-002 among them)."""
    import yaml
    data = yaml.safe_load(shipped("knowledge/injection.yaml").read_text(encoding="utf-8"))
    data["network"] = {"max_faults": 2}
    kb = tmp_path / "pairs.yaml"
    kb.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    reg = tmp_path / "engines.yaml"
    reg.write_text("kind: fdi-expert-fleet-registry\nengines:\n  ME-002:\n"
                   f"    kb: {kb}\n")
    s = fleet_monitor(history, out=tmp_path / "r", registry=reg, workers=1)
    by = {e["engine_id"]: e for e in s["engines"]}
    assert "fault_episodes" in by["ME-002"], by["ME-002"].keys()
    assert any(e["fault"] == "F3" and e["start_time"] for e in by["ME-002"]["fault_episodes"])
    assert "fault_episodes" not in by["ME-001"]


def test_a_day_that_goes_back_in_time_is_named_in_the_historys_own_times(model, tmp_path):
    """The second day's file starts before the first ended: the engine's error names the
    file and both times as the history gives them (ISO), not the monitor's seconds."""
    from fdi_expert.fleet.dataset import discover
    from fdi_expert.fleet.engine import EngineJob, run_engine
    from fdi_expert.model.simulate import load_scenario, simulate

    run = simulate(model, load_scenario(shipped("scenarios/paper-bench.yaml"), model))
    df = pd.DataFrame({k: v[:120] for k, v in run.items() if k != "true_fault"})
    for day, start in (("2026-12-01", "2026-12-01T06:00:00Z"),
                       ("2026-12-02", "2026-12-01T06:01:00Z")):
        d = tmp_path / "history" / "engine_id=ME" / f"day={day}"
        d.mkdir(parents=True)
        df.assign(time=pd.date_range(start, periods=120, freq="s")).to_parquet(d / "a.parquet")
    job = EngineJob("ME", discover(tmp_path / "history")["ME"],
                    str(shipped("models/reference-engine.yaml")),
                    (str(shipped("knowledge/injection.yaml")),), out=None)
    err = run_engine(job)["error"]
    assert re.search(r"day=2026-12-02/a\.parquet:\d+: time 2026-12-01T06:01:00\+00:00 is not "
                     r"after the last time of the files before it \(2026-12-01T06:01:59\+00:00"
                     r"\); expected the engine's files in time order", err), err
