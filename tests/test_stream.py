"""Following a live source: `fdi-expert monitor -` fed row by row through a pipe, results
flushed as they are decided, the state saved and resumed after SIGKILL, clean ends on SIGTERM
and Ctrl-C. Each test runs the real command in a subprocess."""

from __future__ import annotations

import json
import queue
import signal
import subprocess
import sys
import threading
import time

import pytest

from fdi_expert.channels import PAPER_SENSORS
from fdi_expert.io.series import write_csv
from fdi_expert.model.simulate import load_scenario, simulate
from fdi_expert.resources import shipped

CLI = [sys.executable, "-m", "fdi_expert.cli"]


@pytest.fixture(scope="module")
def bench(model, tmp_path_factory):
    """The paper's bench test as a CSV, and the uninterrupted results of `monitor` on it."""
    d = tmp_path_factory.mktemp("stream")
    run = simulate(model, load_scenario(shipped("scenarios/paper-bench.yaml"), model))
    path = d / "bench.csv"
    write_csv(path, {"time": run["time"], **{ch: run[ch] for ch in PAPER_SENSORS}})
    ref = d / "ref.csv"
    p = subprocess.run([*CLI, "monitor", str(path), "--out", str(ref)], capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    return {"csv": path, "ref": ref.read_text(encoding="utf-8"), "header": lines[0],
            "rows": lines[1:]}


def _reader(stream, q):
    for line in iter(stream.readline, ""):
        q.put(line)
    q.put(None)


def test_rows_from_a_pipe_are_decided_and_flushed_one_by_one(bench):
    with subprocess.Popen([*CLI, "monitor", "-"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                          stderr=subprocess.DEVNULL, text=True, bufsize=1) as p:
        q: queue.Queue = queue.Queue()
        reader = threading.Thread(target=_reader, args=(p.stdout, q), daemon=True)
        reader.start()
        p.stdin.write(bench["header"])
        p.stdin.flush()
        got = []
        for row in bench["rows"][:40]:
            p.stdin.write(row)
            p.stdin.flush()
            # the result of this row arrives before the next row is sent
            while True:
                line = q.get(timeout=30)
                assert line is not None, "the monitor ended early"
                if line.startswith("time,"):
                    continue                              # the header, first
                got.append(line)
                break
        p.stdin.close()
        assert p.wait(timeout=60) == 0
        reader.join(timeout=30)
    ref = bench["ref"].splitlines(keepends=True)
    assert got == ref[1:41]


def _feed_and_kill(bench, out, state, rows):
    """Start a resumable monitor, feed ``rows`` in a few writes, wait for a state that covers
    some of them, then SIGKILL it."""
    with subprocess.Popen([*CLI, "monitor", "-", "--out", str(out), "--state", str(state),
                           "--state-every", "0.001"], stdin=subprocess.PIPE,
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, text=True) as p:
        p.stdin.write(bench["header"])
        for a in range(0, rows, 250):
            p.stdin.writelines(bench["rows"][a:min(a + 250, rows)])
            p.stdin.flush()
            time.sleep(0.05)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if state.exists():
                covered = json.loads(state.read_text())["monitor"]["n_rows"]
                if covered >= rows // 2:
                    break
            time.sleep(0.05)
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=30)
        assert p.returncode == -signal.SIGKILL
        try:
            p.stdin.close()
        except BrokenPipeError:
            pass
    return json.loads(state.read_text())["monitor"]["n_rows"]


def _restart(bench, out, state, rows):
    p = subprocess.run([*CLI, "monitor", "-", "--out", str(out), "--state", str(state)],
                       input=bench["header"] + "".join(rows), capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    return p


@pytest.mark.parametrize("restart", ["replay", "continue"])
def test_sigkill_and_restart_lose_and_duplicate_nothing(bench, tmp_path, restart):
    out, state = tmp_path / "r.csv", tmp_path / "state.json"
    covered = _feed_and_kill(bench, out, state, rows=2000)
    assert 0 < covered <= 2000
    # the results file may hold rows the state does not cover (written after the last save)
    rest = bench["rows"] if restart == "replay" else bench["rows"][covered:]
    p = _restart(bench, out, state, rest)
    if restart == "replay":
        assert "already covered by the state, skipped" in p.stdout
    assert out.read_text(encoding="utf-8") == bench["ref"]
    assert json.loads(state.read_text())["monitor"]["n_rows"] == len(bench["rows"])


def test_a_replay_says_it_speaks_for_its_own_rows(bench, tmp_path):
    """The same file run again with its state: no new row is decided, and the summary says
    that a resumed run lists the episodes of its own rows (here the one still open from the
    state) and where every episode is (helper-28: it listed only the open episode, as if the
    bench had one); the JSON says ``resumed``."""
    out, state = tmp_path / "r.csv", tmp_path / "state.json"
    cmd = [*CLI, "monitor", str(bench["csv"]), "--out", str(out), "--state", str(state),
           "--format", "json"]
    first = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert first.returncode == 0, first.stderr
    d = json.loads(first.stdout)
    assert d["resumed"] is False and len(d["episodes"]) == 2, d
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    d = json.loads(again.stdout)
    assert d["resumed"] is True and d["rows"] == 0 and d["rows_skipped"] == len(bench["rows"])
    assert [e["end"] for e in d["episodes"]] == [None], d["episodes"]
    text = subprocess.run(cmd[:-2], capture_output=True, text=True, timeout=300)
    assert text.returncode == 0, text.stderr
    head = text.stdout.splitlines()[0]
    assert "a resumed run: no new row" in head and f"fdi-expert report {out}" in head, head
    assert out.read_text(encoding="utf-8") == bench["ref"]


def test_a_state_from_another_model_is_refused(bench, tmp_path):
    out, state = tmp_path / "r.csv", tmp_path / "state.json"
    _restart(bench, out, state, bench["rows"][:100])
    d = json.loads(state.read_text())
    d["monitor"]["identity"]["model_sha256"] = "0" * 64
    state.write_text(json.dumps(d))
    p = subprocess.run([*CLI, "monitor", "-", "--out", str(out), "--state", str(state)],
                       input=bench["header"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert "state.json" in p.stderr and "model" in p.stderr


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_sigterm_and_ctrl_c_end_cleanly_with_the_state_saved(bench, tmp_path, sig):
    out, state = tmp_path / "r.csv", tmp_path / "state.json"
    with subprocess.Popen([*CLI, "monitor", "-", "--out", str(out), "--state", str(state),
                           "--state-every", "3600"], stdin=subprocess.PIPE,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) as p:
        p.stdin.write(bench["header"] + "".join(bench["rows"][:300]))
        p.stdin.flush()
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and (not out.exists() or
                                               out.read_text().count("\n") < 301):
            time.sleep(0.05)
        p.send_signal(sig)
        err = p.communicate(timeout=60)[1]
    assert p.returncode == 130, err
    assert "Traceback" not in err
    d = json.loads(state.read_text())                  # saved at the end, not every hour
    assert d["monitor"]["n_rows"] == 300
    assert out.read_text().count("\n") == 301
    # and it continues from there
    _restart(bench, out, state, bench["rows"][300:])
    assert out.read_text(encoding="utf-8") == bench["ref"]


def _monitor_stdin(args, text, timeout=300):
    return subprocess.run([*CLI, "monitor", "-", *args], input=text, capture_output=True,
                          text=True, timeout=timeout)


@pytest.mark.parametrize("damage", ["shorter", "missing", "another file"])
def test_a_results_file_that_is_not_the_one_the_state_covers_is_refused(bench, tmp_path,
                                                                         damage):
    out, state = tmp_path / "r.csv", tmp_path / "state.json"
    _restart(bench, out, state, bench["rows"][:500])
    covered = out.read_bytes()
    if damage == "shorter":
        out.write_bytes(covered[:1000])
    elif damage == "missing":
        out.unlink()
    else:
        out.write_bytes(bench["csv"].read_bytes())       # an input series, not results
    before = out.read_bytes() if out.exists() else None
    p = _monitor_stdin(["--out", str(out), "--state", str(state)],
                       bench["header"] + "".join(bench["rows"]))
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    assert p.stderr.count("\n") == 1 and "r.csv" in p.stderr, p.stderr
    # nothing padded, cut or created
    assert (out.read_bytes() if out.exists() else None) == before


def test_a_state_with_results_on_a_pipe_resumes_there(bench, tmp_path):
    # standard output may be a pipe: the state then covers no results file
    state = tmp_path / "state.json"
    cmd = [*CLI, "monitor", "-", "--state", str(state)]
    with subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True) as p:
        out, err = p.communicate(bench["header"] + "".join(bench["rows"][:300]), timeout=300)
    assert p.returncode == 0 and "Traceback" not in err, err
    assert out.splitlines()[1:] == bench["ref"].splitlines()[1:301]
    d = json.loads(state.read_text())
    assert d["out_bytes"] is None and d["monitor"]["n_rows"] == 300
    # a results file cannot take over from a run whose rows went to the pipe
    p = _monitor_stdin(["--state", str(state), "--out", str(tmp_path / "r.csv")],
                       bench["header"] + "".join(bench["rows"][300:]))
    assert p.returncode == 2 and "standard output" in p.stderr, p.stderr
    assert not (tmp_path / "r.csv").exists()


def test_a_state_with_a_results_file_is_refused_without_out(bench, tmp_path):
    """The reverse of the case above: a run with --out, then the same state without it used to
    be accepted and to rewrite the state as covering no file, so that the results file could
    never be completed."""
    state, out = tmp_path / "state.json", tmp_path / "r.csv"
    p = _monitor_stdin(["--state", str(state), "--out", str(out)],
                       bench["header"] + "".join(bench["rows"][:300]))
    assert p.returncode == 0, p.stderr
    before = state.read_bytes()
    p = _monitor_stdin(["--state", str(state)], bench["header"] + "".join(bench["rows"][300:]))
    assert p.returncode == 2 and p.stdout == "" and p.stderr.count("\n") == 1, p.stderr
    assert "the state covers the first" in p.stderr and "without --out" in p.stderr, p.stderr
    assert state.read_bytes() == before                     # untouched: R can be completed
    p = _monitor_stdin(["--state", str(state), "--out", str(out)],
                       bench["header"] + "".join(bench["rows"][300:]))
    assert p.returncode == 0, p.stderr
    assert out.read_text(encoding="utf-8") == bench["ref"]


def test_a_resumed_run_warns_of_its_own_rows_only(bench, tmp_path):
    """Two days of one engine, each a file, the second after the engine stood 2 h: each run
    warms up once and says so with its own count (the second said 62 rows: the counts lived in
    the state and added up across resumed runs)."""
    header, rows = bench["header"], bench["rows"][:400]
    day1, day2 = tmp_path / "day1.csv", tmp_path / "day2.csv"
    day1.write_text(header + "".join(rows[:200]), encoding="utf-8")
    later = [f"{float(r.split(',', 1)[0]) + 7200:g},{r.split(',', 1)[1]}" for r in rows[200:]]
    day2.write_text(header + "".join(later), encoding="utf-8")
    state, out = tmp_path / "state.json", tmp_path / "r.csv"
    errs = []
    for day in (day1, day2):
        p = subprocess.run([*CLI, "monitor", str(day), "--state", str(state), "--out", str(out),
                            "--fail-on", "indeterminate"], capture_output=True, text=True,
                           timeout=300)
        assert p.returncode == 0, p.stderr               # warming up is not indeterminate
        errs.append(p.stderr)
    assert all("31 row(s) warming up" in e for e in errs), errs


def test_the_rows_before_a_bad_row_are_decided_and_written(bench, tmp_path):
    out = tmp_path / "r.csv"
    rows = list(bench["rows"])
    rows[1500] = "oops," + rows[1500].split(",", 1)[1]
    p = _monitor_stdin(["--out", str(out)], bench["header"] + "".join(rows))
    assert p.returncode == 2 and "<stdin>:1502:" in p.stderr and "oops" in p.stderr, p.stderr
    assert out.read_text(encoding="utf-8").splitlines() == bench["ref"].splitlines()[:1501]


def test_a_header_without_rows_is_an_error_and_writes_nothing(bench, tmp_path):
    out = tmp_path / "r.csv"
    p = _monitor_stdin(["--out", str(out)], bench["header"])
    assert p.returncode == 2 and "no data rows" in p.stderr, p.stderr
    assert not out.exists()


def test_a_reader_of_stderr_going_away_does_not_stop_the_run(bench, tmp_path):
    # status changes and episodes go to stderr; whoever reads them (a log pipe) may go away
    out = tmp_path / "r.csv"
    with subprocess.Popen([*CLI, "monitor", "-", "--out", str(out)], stdin=subprocess.PIPE,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) as p:
        p.stderr.close()                               # the reader is gone before the first line
        p.stdin.write(bench["header"] + "".join(bench["rows"]))
        p.stdin.close()
        assert p.wait(timeout=300) == 0
    assert out.read_text(encoding="utf-8") == bench["ref"]


def test_rows_without_their_header_are_refused(bench, tmp_path):
    # following a file from its middle (tail -f without the header line)
    p = _monitor_stdin(["--out", str(tmp_path / "r.csv")], "".join(bench["rows"][:50]))
    assert p.returncode == 2 and "<stdin>:1: the first row is numbers, not a header" in p.stderr
    assert not (tmp_path / "r.csv").exists()


def test_a_results_file_of_other_columns_is_not_appended_to(bench, tmp_path):
    """A state saved by an older fdi-expert covers results with fewer columns (no
    filter_dp_rated): resuming with this one used to append rows of 39 fields under a 38-field
    header, exit 0. It is a one-line error naming the columns, and the file is left as it was."""
    import hashlib
    state, out = tmp_path / "state.json", tmp_path / "r.csv"
    p = _monitor_stdin(["--state", str(state), "--out", str(out)],
                       bench["header"] + "".join(bench["rows"][:300]))
    assert p.returncode == 0, p.stderr
    lines = out.read_text(encoding="utf-8").splitlines(keepends=True)
    cols = lines[0].rstrip("\n").split(",")
    k = cols.index("filter_dp_rated")
    old = "".join(",".join(c for j, c in enumerate(ln.rstrip("\n").split(",")) if j != k) + "\n"
                  for ln in lines)
    out.write_text(old, encoding="utf-8")
    d = json.loads(state.read_text())
    d["out_bytes"] = len(old.encode("utf-8"))
    d["out_sha256"] = hashlib.sha256(old.encode("utf-8")).hexdigest()
    state.write_text(json.dumps(d))
    before = out.read_bytes()
    p = _monitor_stdin(["--state", str(state), "--out", str(out)],
                       bench["header"] + "".join(bench["rows"][300:]))
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "Traceback" not in p.stderr, \
        p.stderr
    assert "r.csv" in p.stderr and "new: filter_dp_rated" in p.stderr, p.stderr
    assert out.read_bytes() == before
