"""``identify``, ``simulate`` and ``signatures``: the commands of the engine model."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from .common import PROG, SERIES_SUFFIXES, YAML_SUFFIXES, print_out, resolve, warn


def cmd_identify(a: Any) -> int:
    """``fdi-expert identify``: fit a model file to healthy data; 0 when written."""
    from ..core.files import atomic_write_text, check_output, sha256_file
    from ..core.jsonout import dumps
    from ..io.series import no_time_warning, read_series
    from ..model import load_engine
    from ..model.identify import identify
    from ..model.modelfile import dump_model

    src, prior_path, cal_path = resolve(a.csv), resolve(a.prior), resolve(a.calibration)
    assert src is not None
    check_output(a.out, option="--out", inputs=(src, prior_path, cal_path),
                 suffixes=YAML_SUFFIXES)
    prior = load_engine(prior_path).file
    # times must increase, as in the monitor (a row repeating the one before it, an export's
    # overlap, is dropped with a warning): out of order, they are not a time series
    s = read_series(src, require_monotonic=True, drop_repeats=True)
    cal = read_series(cal_path, require_monotonic=True, drop_repeats=True) if cal_path else None
    # without a time column the rows are independent samples (a logbook), not 1 s apart
    data = {"time": s.time, **s.channels} if s.time_given else dict(s.channels)
    res = identify(data, prior=prior, source=src, sha256=sha256_file(src),
                   name=a.name or Path(a.out).stem, correct=not a.no_correction,
                   shape=a.shape, averaging_s=a.averaging)
    notes: list[str] = []
    if cal is not None:
        from dataclasses import replace

        from ..model.calibrate import calibrate
        # a calibration run is a time series: without a time column calibrate refuses it
        model, notes = calibrate(res.model, {**({"time": cal.time} if cal.time_given else {}),
                                             **cal.channels},
                                 source=str(cal_path))
        res = replace(res, model=model, fits=_calibrated_fits(res.fits, model))
    reader_said = [w for w in s.warnings if s.time_given or w != no_time_warning(s.source)]
    # after the work: an error stays the only line; calibration's after identification's
    said = [*reader_said, *(cal.warnings if cal else ()), *(f"{src}: {w}" for w in res.warnings),
            *(f"calibration: {n}" for n in notes)]
    for w in said:
        warn(w)
    header = f"# Identified by fdi-expert identify from {a.csv}\n"
    atomic_write_text(a.out, dump_model(res.model, header))
    if a.format == "json":
        sh, sen = res.shape, res.model.sensors
        print_out(dumps({
            "out": a.out, "rows_complete": res.n_rows, "rows_fit": res.n_fit,
            "rows_held_out": res.n_held_out,
            "regions": res.n_regions, "folds": res.folds, "inputs": list(res.model.inputs),
            "data": None if sh is None else {
                "shape": sh.kind, "period_s": sh.period_s, "averaging_s": sh.averaging_s,
                "steady_share": sh.steady_share, "how": sh.how, "described": sh.describe()},
            "thermocouples": {
                "tau_s": sen.temperature_tau_s, "tau_s_by_probe": dict(sen.thermocouple_tau_s),
                "tau_range_s": (list(sen.thermocouple_tau_range_s)
                                if sen.thermocouple_tau_range_s is not None else None),
                "how": res.model.provenance.get("temperature_tau", "")},
            "channels": [{k: getattr(f, k) for k in f.__slots__} for f in res.fits],
            "warnings": said}, indent=2))
    else:
        print_out(res.format())
        print_out(f"wrote {a.out}")
    return 0


def _calibrated_fits(fits: Any, model: Any) -> tuple[Any, ...]:
    """The table's rows with the noise, model error and wander the calibration run left in the
    model (the table printed is the file written)."""
    from dataclasses import replace

    u = model.uncertainty
    out = []
    for f in fits:
        c = u.channels.get(f.channel) if u is not None else None
        if c is None:
            out.append(f)
            continue
        told = f.told_apart.replace("; wander: default", "")
        if c.wander_measured:
            told += "; wander: calibration run"
        elif "wander" not in told:
            told += "; wander: default"
        out.append(replace(f, fast=c.fast, slow=c.slow, wander=c.wander, told_apart=told))
    return tuple(out)


def cmd_simulate(a: Any) -> int:
    """``fdi-expert simulate``: a scenario to a CSV or Parquet series."""
    import numpy as np

    from ..channels import PAPER_SENSORS
    from ..core.files import check_output
    from ..io.parquet import write_series
    from ..model import load_engine
    from ..model.simulate import load_scenario, simulate

    scenario = resolve(a.scenario)
    assert scenario is not None
    check_output(a.out, option="--out", inputs=(scenario, resolve(a.model)),
                 suffixes=SERIES_SUFFIXES)
    model = load_engine(resolve(a.model))
    sc = load_scenario(scenario, model)
    if sc.model_path and not a.model:
        model = load_engine(resolve(sc.model_path))
        sc = load_scenario(scenario, model)
    if a.seed is not None:
        from dataclasses import replace
        sc = replace(sc, seed=a.seed)
    run = simulate(model, sc)
    cols = {"time": run["time"], **{ch: run[ch] for ch in PAPER_SENSORS}}
    if a.truth:
        cols["true_fault"] = np.asarray(run["true_fault"])
    write_series(a.out, cols)
    print(f"{PROG}: wrote {len(run['time'])} rows to {a.out}", file=sys.stderr)
    return 0


def cmd_signatures(a: Any) -> int:
    """``fdi-expert signatures``: the fault -> symptom table of the model (``--pairs``: of two
    faults present together)."""
    from ..core.jsonout import dumps
    from ..errors import InputError
    from ..model import load_engine
    from ..signatures import (
        format_pair_table,
        format_table,
        pair_signature_table,
        parse_pairs,
        signature_table,
    )

    severity = a.severity / 100.0
    if a.pairs is not None:
        try:
            pairs = parse_pairs(a.pairs)
        except ValueError as e:
            raise InputError(f"--pairs: {e}") from None
        prs = pair_signature_table(load_engine(resolve(a.model)), pairs, severity=severity)
        print_out(dumps([r.to_dict() for r in prs], indent=2) if a.format == "json"
                  else format_pair_table(prs))
        return 0
    rows = signature_table(load_engine(resolve(a.model)), severity=severity)
    print_out(dumps([r.to_dict() for r in rows], indent=2) if a.format == "json"
              else format_table(rows))
    return 0
