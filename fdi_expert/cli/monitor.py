"""``monitor``: a time series diagnosed with persistence, one result row per input row (a file
of any size, a live pipe or a J1939 bus). The run itself (results file, state, resume, the
source) is :func:`fdi_expert.monitor.driver.run_monitor`; here are the options' checks, what
is printed while it runs (status changes and episodes of a live source, the progress of a
file), and the summary."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..extras import require
from .common import PROG, SERIES_SUFFIXES, fail_set, load_dx, print_out, resolve, warn

PLOT_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")


def progress_bar(enabled: bool) -> Callable[[int, bool], None]:
    """The rows decided so far on standard error, at most twice a second (nothing when not
    ``enabled``); the final call ends the line."""
    state = {"last": 0.0}

    def show(rows: int, final: bool = False) -> None:
        import time as _t
        if not enabled:
            return
        now = _t.monotonic()
        if final or now - state["last"] >= 0.5:
            state["last"] = now
            end = "\n" if final else ""
            print(f"\r{PROG}: monitor: {rows:,} rows", end=end, file=sys.stderr, flush=True)
    return show


def cmd_monitor(a: Any) -> int:
    """``fdi-expert monitor``: the options checked, the run, its warnings, plot and summary;
    1 when ``--fail-on`` names what the run's rows showed (:meth:`MonitorRun.kinds`)."""
    from ..core.files import check_output
    from ..core.jsonout import dumps
    from ..monitor import Monitor, MonitorResult
    from ..monitor.driver import MonitorRun, check_resumable, describe_change, run_monitor
    from ..monitor.result import format_time

    if a.idle_exit is not None and a.can is None:
        raise InputError("monitor: --idle-exit applies to --can only")
    if a.source_address is not None and a.can is None:
        raise InputError("monitor: --source-address applies to --can only (decode a log with "
                         "'fdi-expert j1939 decode --source-address')")
    if a.period is not None and a.can is None:
        raise InputError("monitor: --period applies to --can only (a series has its own times)")
    if (a.series is None) == (a.can is None):
        raise InputError("monitor: give a series (a CSV file, or '-' for standard input) or "
                         "--can INTERFACE:CHANNEL, not both")
    if a.can is not None:
        require("can", what=f"{PROG} monitor --can")
    source = resolve(a.series) if a.series else None
    inputs = (source, resolve(a.model), resolve(a.kb))
    if a.out:
        check_output(a.out, option="--out", inputs=inputs, suffixes=SERIES_SUFFIXES)
        check_resumable(a.out, a.state)
    if a.plot:
        check_output(a.plot, option="--plot", inputs=inputs, outputs={"--out": a.out},
                     suffixes=PLOT_SUFFIXES)
    if a.state:
        check_output(a.state, option="--state", inputs=inputs,
                     outputs={"--out": a.out, "--plot": a.plot}, suffixes=(".json",))
    if a.format == "json" and not a.out:
        raise InputError("monitor: --format json prints a summary on standard output; give "
                         "--out for the results")
    dx = load_dx(a)
    mon = Monitor(dx)
    names = {f.id: f.name for f in dx.kb.faults}
    streaming = source == "-" or a.can is not None
    # the figure in bounded memory: min/max envelopes of a few thousand buckets, whatever the
    # length of the run (a peak of one row still shows)
    figure = None
    if a.plot:
        from ..report.envelope import MonitorEnvelope
        figure = MonitorEnvelope()

    def on_result(run: MonitorRun, res: MonitorResult) -> None:
        def when(t: float) -> str:
            return format_time(t, run.time_origin)

        if figure is not None:
            figure.add(res)
        if streaming:
            for c in res.changes:
                print(f"{PROG}: {describe_change(c, origin=run.time_origin)}", file=sys.stderr,
                      flush=True)
            for e in res.episodes:
                if e.end is not None:
                    print(f"{PROG}: episode {e.describe(names, when).strip()}",
                          file=sys.stderr, flush=True)
            for e in res.fault_episodes:
                if e.end is not None:
                    print(f"{PROG}: fault episode {e.describe(names, when).strip()}",
                          file=sys.stderr, flush=True)

    resumed = bool(a.state) and Path(a.state).is_file()   # the summary: these rows' episodes
    bar = progress_bar(not a.no_progress and not streaming and sys.stderr.isatty())
    run = run_monitor(mon, source=source, can=a.can, out=a.out, state=a.state,
                      state_every_s=a.state_every, period_s=a.period, idle_exit_s=a.idle_exit,
                      source_address=a.source_address, threads=a.threads,
                      on_result=on_result, progress=bar, warn=warn)

    def when(t: float) -> str:
        return format_time(t, run.time_origin)

    where = "<stdin>" if source == "-" else (source or a.can)
    for w in mon.warnings():
        warn(f"{where}: {w}")
    episodes = run.episodes()
    faults = run.fault_episodes()               # two faults at once: each group's own
    if figure is not None and figure.rows:
        from ..report.plot import plot
        plot(figure.series(), a.plot, threshold_z=dx.kb.membership["threshold_z"],
             title=Path(source).name if source and source != "-" else str(a.can or "stdin"))
    elif figure is not None:            # nothing decided this run: say so, not a silent exit
        warn(f"{where}: --plot: no row decided in this run (all covered by the state or none "
             f"read), {a.plot} not written")
    rows = run.summary.rows_out

    def timed(e: Any) -> dict[str, Any]:
        """An episode's JSON with, for ISO 8601 input, its start and end as the text gives them
        (``start`` and ``end`` stay seconds from the first row, as in the results)."""
        d = e.to_dict()
        if run.time_origin:
            d["start_time"] = when(e.start)
            d["end_time"] = when(e.end) if e.end is not None else None
        return d
    if a.format == "json":
        print_out(dumps({"rows": rows, "rows_skipped": run.summary.rows_skipped,
                         "resumed": resumed, "out": a.out,
                         **({"time_origin": run.time_origin} if run.time_origin else {}),
                         "episodes": [timed(e) for e in episodes],
                         **({"fault_episodes": [timed(e) for e in faults]}
                            if dx.net.max_faults > 1 else {}),
                         "warnings": list(mon.warnings())}, indent=2))
    elif not streaming or a.out:
        lines = [f"{rows} rows" + (f" ({run.summary.rows_skipped} already covered by the state, "
                                    "skipped)" if run.summary.rows_skipped else "")
                 + f", {len(episodes)} episode(s)" + (f"; results in {a.out}" if a.out else "")]
        if resumed:
            # a resumed run speaks for its own rows: the episodes that ended in them, and the
            # one still open (begun in an earlier run, its start says when); the results file
            # holds every episode of every run
            lines[0] += (" (a resumed run: " + ("no new row; " if not rows else "")
                         + "the episodes ended or still open in these rows; every episode is "
                         "in the results" + (f": fdi-expert report {a.out} --html REPORT.html"
                                             if a.out else "") + ")")
        for e in episodes:
            lines.append(e.describe(names, when))
            # two faults at once: the faults of the alarm, each with its own start and end
            within = [f for f in faults if f.start >= e.start
                      and (e.end is None or f.start < e.end)]
            if len(within) > 1 or (within and within[0].fault != e.fault):
                lines += ["    " + f.describe(names, when).strip() for f in within]
        # standard output carries the result rows when there is no --out
        print("\n".join(lines), file=sys.stdout if a.out else sys.stderr)
    return 1 if run.kinds() & fail_set(a) else 0
