"""Measures of a campaign, from the diagnoser's own results (docs/evaluation.md):

* detection rate (faulty samples flagged), false-alarm rate (healthy samples flagged),
  isolation accuracy (the true fault, or a fault of its ambiguity group, ranked first, over
  the detected faulty samples; for a monitor run, over its last 10 %), the mean probability of
  the true fault, a confusion matrix per fault, and for monitor runs the detection delay;
* drifting thermocouples: how often the right one is named and how often an engine fault is
  reported instead; a symptom no fault explains (power low alone): how often it is reported
  (status not normal);
* long healthy monitor runs: the share of time in ``fault`` (and ``anomaly``), false episodes
  and false episodes per hour;
* the paper's bench test: when each fault is found and when the clogging episode ends after
  the clog is removed; rough faults started alone; the same run with a gap or a stop: the
  share of rows after it that the run without decides alike;
* snapshots in wrong units: how often they are not ``normal``, and how often the diagnosis
  names the mistake (``Diagnosis.units``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..diagnosis import ANOMALY, FAULT, NORMAL, Diagnoser, Evaluation
from ..faults import CATALOGUE, FaultSpec
from ..monitor import Monitor, MonitorResult
from .runs import SensorDrift


def _rate(k: int, n: int) -> float | None:
    return k / n if n else None


def score_snapshots(dx: Diagnoser, data: dict[str, np.ndarray], specs: list[Any],
                    sev: np.ndarray, offsets: np.ndarray) -> dict[str, Any]:
    """Measures over labelled snapshots: engine faults and healthy cases (per intake-air
    offset), thermocouple drifts, unexplained symptoms."""
    out_all = dx.evaluate(data)
    kind = np.array([0 if s is None or isinstance(s, FaultSpec) else
                     1 if isinstance(s, SensorDrift) else 2 for s in specs])
    healthy = np.array([s is None for s in specs])
    # the main figures: healthy snapshots at every offset, faulty ones at the intake air of
    # identification; faulty ones at other offsets are scored per offset below
    eng = (kind == 0) & (healthy | (offsets == 0))
    res = _score_engine(dx, out_all.take(eng), [s for s, k in zip(specs, eng) if k],
                        sev[eng], offsets[eng])
    for o in sorted(set(offsets[(kind == 0) & ~healthy].tolist())):
        m = (kind == 0) & ~healthy & (offsets == o)
        part = _score_engine(dx, out_all.take(m), [s for s, k in zip(specs, m) if k], sev[m],
                             offsets[m])
        row = res["per_intake_offset"].setdefault(f"{o:+g}", {})
        row.update({"faulty": part["faulty"], "detection_rate": part["detection_rate"],
                    "isolation_accuracy": part["isolation_accuracy"],
                    "per_fault_detection": {f: r["detection_rate"]
                                            for f, r in part["per_fault"].items()}})
    if (kind == 1).any():
        res["sensor_faults"] = _score_drifts(dx, out_all.take(kind == 1),
                                             [s for s, k in zip(specs, kind) if k == 1])
    if (kind == 2).any():
        o = out_all.take(kind == 2)
        det = o.determinate
        res["unexplained"] = {"n": int(det.size),
                              "reported": _rate(int(np.sum(det & (o.status != NORMAL))),
                                                int(det.sum())),
                              "as_anomaly": _rate(int(np.sum(o.status == ANOMALY)),
                                                  int(det.sum())),
                              "severity": float(sev[kind == 2][0])}
    return res


CALIBRATION_BINS = 10
LISTED = 0.5                    # a fault "at probability >= 0.5": reported as present


def reliability(P: np.ndarray, Y: np.ndarray, *, weights: np.ndarray | None = None,
                bins: int = CALIBRATION_BINS) -> dict[str, Any]:
    """Calibration of per-fault probabilities: ``P`` (n, k) the predicted probability of each
    fault, ``Y`` (n, k) whether it is present, ``weights`` (n,) a weight per snapshot (default
    all alike). The reliability table (``bins`` equal bins of the predicted probability: count,
    weighted mean predicted, weighted observed frequency), the expected calibration error (the
    weight-weighted mean |observed - predicted| over the bins) and the Brier score (the
    weighted mean squared difference over every snapshot and fault)."""
    w = np.ones(P.shape[0]) if weights is None else np.asarray(weights, dtype=float)
    p, y = P.ravel(), Y.ravel().astype(float)
    w = np.repeat(w, P.shape[1]) if P.ndim == 2 else w
    ok = np.isfinite(p)
    p, y, w = p[ok], y[ok], w[ok]
    if not p.size or w.sum() <= 0:
        return {"n": 0, "ece": None, "brier": None, "table": []}
    w = w / w.sum()
    which = np.minimum((p * bins).astype(int), bins - 1)
    table, ece = [], 0.0
    for b in range(bins):
        m = which == b
        k, wb = int(m.sum()), float(w[m].sum())
        row: dict[str, Any] = {"n": k,
                               "predicted": float(np.sum(w[m] * p[m]) / wb) if k else None,
                               "observed": float(np.sum(w[m] * y[m]) / wb) if k else None}
        if k:
            ece += wb * abs(row["observed"] - row["predicted"])
        table.append(row)
    return {"n": int(p.size), "ece": float(ece), "brier": float(np.sum(w * (p - y) ** 2)),
            "table": table}


def score_several(dx: Diagnoser, single: Evaluation, single_specs: list[Any],
                  pairs: Evaluation, pair_labels: list[tuple[FaultSpec, FaultSpec]]
                  ) -> dict[str, Any]:
    """Two faults present together, and the calibration of the per-fault probabilities.

    ``single`` holds the campaign's healthy and single-fault snapshots at the intake air of
    identification (labels ``single_specs``: None or a FaultSpec), ``pairs`` the two-fault
    ones. Measures: for two-fault snapshots how often both faults are at probability >= 0.5
    (the text report lists both), at least one is, both faults' ambiguity groups are (F4, F5
    and F6 show alike: a leak is found when the group is), and the snapshot is flagged; for
    detected
    single-fault snapshots how often the true fault is >= 0.5 and no other is; the reliability
    table, expected calibration error and Brier score of P(fault present) over the three
    kinds together and each alone."""
    faults = list(dx.faults)
    k = len(faults)
    keep = [i for i, s in enumerate(single_specs) if s is None or isinstance(s, FaultSpec)]
    Ps = np.asarray(single.p_fault, dtype=float)[keep]
    Ys = np.zeros((len(keep), k), dtype=bool)
    kinds = np.array(["healthy" if single_specs[i] is None else "single" for i in keep])
    for j, i in enumerate(keep):
        if single_specs[i] is not None:
            Ys[j, faults.index(single_specs[i].fault)] = True
    Pp = np.asarray(pairs.p_fault, dtype=float)
    Yp = np.zeros((len(pair_labels), k), dtype=bool)
    for j, (a, b) in enumerate(pair_labels):
        Yp[j, faults.index(a.fault)] = Yp[j, faults.index(b.fault)] = True
    det_p = pairs.determinate
    # a fault's group probability: its ambiguity group's (F4, F5 and F6 show alike)
    G = np.array([[g in dx.groups[f] for g in faults] for f in faults],
                 dtype=float)
    listed = np.nan_to_num(Pp) >= LISTED
    glisted = np.nan_to_num(Pp) @ G.T >= LISTED
    both = (listed & Yp).sum(axis=1) == 2
    one = (listed & Yp).sum(axis=1) >= 1
    gboth = (glisted & Yp).sum(axis=1) == 2
    flagged = pairs.status == FAULT

    def rates(m: np.ndarray) -> dict[str, Any]:
        n = int(m.sum())
        return {"n": n, "both_listed": _rate(int((both & m).sum()), n),
                "one_listed": _rate(int((one & m).sum()), n),
                "both_groups_listed": _rate(int((gboth & m).sum()), n)}

    out: dict[str, Any] = {"pairs": {**rates(det_p),
                                     "detected": _rate(int((flagged & det_p).sum()),
                                                       int(det_p.sum())),
                                     "per_pair": {}}}
    names = np.array(["+".join(sorted((a.fault, b.fault), key=faults.index))
                      for a, b in pair_labels])
    for name in dict.fromkeys(names.tolist()):
        out["pairs"]["per_pair"][name] = rates((names == name) & det_p)
    sflag = (single.status == FAULT)[keep] & (kinds == "single")
    ls = np.nan_to_num(Ps) >= LISTED
    clean = (ls & Ys).any(axis=1) & ((ls & ~Ys).sum(axis=1) == 0)
    gs = np.nan_to_num(Ps) @ G.T >= LISTED
    Ygs = (Ys.astype(float) @ G) > 0                  # the faults of the true one's group
    gclean = (gs & Ys).any(axis=1) & ((gs & ~Ygs).sum(axis=1) == 0)
    out["single_detected"] = {"n": int(sflag.sum()),
                              "true_alone_listed": _rate(int((clean & sflag).sum()),
                                                         int(sflag.sum())),
                              "true_group_alone_listed": _rate(int((gclean & sflag).sum()),
                                                               int(sflag.sum()))}
    det_s = single.determinate[keep]
    P_all = np.vstack([Ps[det_s], Pp[det_p]])
    Y_all = np.vstack([Ys[det_s], Yp[det_p]])
    kind_all = np.r_[kinds[det_s], np.full(int(det_p.sum()), "pairs")]
    # the three kinds weigh alike (else the healthy snapshots, most of them, would hide how
    # the faulty ones are calibrated); ece_pooled weighs every snapshot alike
    share = {k: 1.0 / max(int((kind_all == k).sum()), 1) for k in ("healthy", "single", "pairs")}
    cal = reliability(P_all, Y_all, weights=np.array([share[k] for k in kind_all]))
    pooled = reliability(P_all, Y_all)
    cal["ece_pooled"], cal["brier_pooled"] = pooled["ece"], pooled["brier"]
    cal["per_kind"] = {}
    for kind, (P_, Y_) in {"healthy": (Ps[det_s & (kinds == "healthy")],
                                       Ys[det_s & (kinds == "healthy")]),
                           "single": (Ps[det_s & (kinds == "single")],
                                      Ys[det_s & (kinds == "single")]),
                           "pairs": (Pp[det_p], Yp[det_p])}.items():
        r = reliability(P_, Y_)
        cal["per_kind"][kind] = {"n": r["n"], "ece": r["ece"], "brier": r["brier"]}
    out["calibration"] = cal
    return out


IDEAL_FALSE_ALARMS = 0.01       # the false-alarm budget the ideal detector is held to


def score_ideal(dx: Diagnoser, noisy: dict[str, np.ndarray], clean: dict[str, np.ndarray],
                clean_healthy: dict[str, np.ndarray], specs: list[Any], sev: np.ndarray,
                offsets: np.ndarray, *, false_alarms: float = IDEAL_FALSE_ALARMS
                ) -> dict[str, Any] | None:
    """What one snapshot can tell at best: the detection of an ideal detector that knows each
    faulty snapshot's fault signature exactly (its fault, severity and operating point), held
    to ``false_alarms`` on healthy snapshots (the Neyman-Pearson test of "healthy" against
    "this signature": no detector with these sensors does better on one snapshot).

    ``noisy`` are the snapshots as measured, ``clean`` the same without sensor noise and
    ``clean_healthy`` the same operating points healthy and without noise. Residuals are the
    diagnosis model's (measured - estimate). The signature of a faulty snapshot is its clean
    residual minus its clean healthy one; the healthy spread is either the sensors' noise alone
    (``perfect_model``: a model without error, the limit of any method) or the whole spread of
    the healthy residuals at identification conditions (``this_model``: sensor noise and this
    model's remaining error). Detection = mean over faulty snapshots of
    Phi(d - z), d the signature's Mahalanobis length, z the (1 - false_alarms) normal quantile.
    """
    from scipy.stats import norm

    R = dx.evaluate(noisy).residuals
    Rc = dx.evaluate(clean).residuals
    Rh = dx.evaluate(clean_healthy).residuals
    ok = np.isfinite(R).all(axis=1) & np.isfinite(Rc).all(axis=1) & np.isfinite(Rh).all(axis=1)
    healthy = np.array([s is None for s in specs]) & (offsets == 0) & ok
    faulty = np.array([isinstance(s, FaultSpec) for s in specs]) & ok
    if healthy.sum() <= 2 * R.shape[1] or not faulty.any():
        return None
    spreads = {"perfect_model": np.cov((R[healthy] - Rh[healthy]).T),
               "this_model": np.cov(R[healthy].T)}
    D = (Rc - Rh)[faulty]
    z = float(norm.ppf(1.0 - false_alarms))
    fault = np.array([s.fault for s, f in zip(specs, faulty) if f])
    severity = sev[faulty]
    out: dict[str, Any] = {"false_alarm_rate": false_alarms, "faulty": int(faulty.sum())}
    for key, cov in spreads.items():
        d = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", D, np.linalg.pinv(cov), D), 0.0))
        pd_ = norm.cdf(d - z)
        out[key] = {"detection_rate": float(pd_.mean()),
                    "per_fault": {f: float(pd_[fault == f].mean()) for f in dx.faults
                                  if (fault == f).any()},
                    "per_severity": {f"{v:g}": float(pd_[severity == v].mean())
                                     for v in sorted(set(severity.tolist()))}}
    return out


def _score_engine(dx: Diagnoser, out: Evaluation, specs: list[FaultSpec | None],
                  sev: np.ndarray, offsets: np.ndarray) -> dict[str, Any]:
    faults = dx.faults
    flagged = out.status == FAULT
    top = np.argmax(np.nan_to_num(out.p_fault), axis=1)
    truth = np.array([-1 if s is None else faults.index(s.fault) for s in specs])
    healthy = truth < 0
    faulty = ~healthy
    group_ok = np.array([t >= 0 and faults[top[i]] in dx.groups[faults[t]]
                         for i, t in enumerate(truth)], dtype=bool)
    p_true = np.array([out.p_fault[i, t] if t >= 0 else np.nan for i, t in enumerate(truth)])
    hit = flagged & faulty
    res: dict[str, Any] = {
        "healthy": int(healthy.sum()), "faulty": int(faulty.sum()),
        "false_alarm_rate": _rate(int(flagged[healthy].sum()), int(healthy.sum())),
        "anomaly_rate_healthy": _rate(int((out.status[healthy] == ANOMALY).sum()),
                                      int(healthy.sum())),
        "detection_rate": _rate(int(hit.sum()), int(faulty.sum())),
        "isolation_accuracy": _rate(int(group_ok[hit].sum()), int(hit.sum())),
        "mean_p_true_detected": float(np.nanmean(p_true[hit])) if hit.any() else None,
        "indeterminate": int((~out.determinate).sum()),
        "per_fault": {}, "per_severity": {}, "per_intake_offset": {}, "confusion": {}}
    labels = ["no_fault", *faults]
    pred = np.where(flagged, top + 1, 0)
    for t, f in enumerate(faults):
        m = truth == t
        if not m.any():
            continue
        row: dict[str, Any] = {"n": int(m.sum()),
                               "detection_rate": _rate(int(flagged[m].sum()), int(m.sum())),
                               "isolation_accuracy": _rate(int(group_ok[m & flagged].sum()),
                                                           int((m & flagged).sum()))}
        kind = CATALOGUE.get(f)
        if kind is not None and len(kind.variants) > 1:
            # the sub-hypothesis on detected samples: the right variant (F1: cylinder and
            # direction, F2: mode)
            ok = [dx.best_detail(f, out.posterior[i]) == specs[i].detail()   # type: ignore[union-attr]
                  for i in np.flatnonzero(m & flagged)]
            row["sub_hypothesis_accuracy"] = float(np.mean(ok)) if ok else None
        res["per_fault"][f] = row
        res["confusion"][f] = {lab: int(np.sum(pred[m] == j)) for j, lab in enumerate(labels)}
    res["confusion"]["no_fault"] = {lab: int(np.sum(pred[healthy] == j))
                                    for j, lab in enumerate(labels)}
    for sv in sorted(set(sev[faulty].tolist())):
        m = faulty & (sev == sv)
        res["per_severity"][f"{sv:g}"] = {
            "detection_rate": _rate(int(flagged[m].sum()), int(m.sum())),
            "isolation_accuracy": _rate(int(group_ok[m & flagged].sum()), int((m & flagged).sum()))}
    for o in sorted(set(offsets[healthy].tolist())):
        m = healthy & (offsets == o)
        res["per_intake_offset"][f"{o:+g}"] = {
            "false_alarm_rate": _rate(int(flagged[m].sum()), int(m.sum())),
            "anomaly_rate": _rate(int((out.status[m] == ANOMALY).sum()), int(m.sum()))}
    return res


def _score_drifts(dx: Diagnoser, out: Evaluation, drifts: list[SensorDrift]) -> dict[str, Any]:
    """How often a drifting thermocouple is named (channel, direction), and how often an
    engine fault is reported instead."""
    flagged = out.status == FAULT
    named = 0
    for j, d in enumerate(drifts):
        ps = np.nan_to_num(out.p_sensor[j])
        if ps.size and ps.max() >= 0.5:
            f = dx.sensor_faults[int(np.argmax(ps))]
            named += dx.best_detail(f, out.posterior[j]) == d.detail()
    return {"n": len(drifts), "flagged_as_engine_fault": _rate(int(flagged.sum()), len(drifts)),
            "identified": _rate(int(named), len(drifts))}


def score_series(mon: Monitor, runs: Any, *, onset_s: float, duration_s: float
                 ) -> dict[str, Any]:
    """Monitor runs with a fault from ``onset_s`` (and healthy ones)."""
    dx = mon.dx
    rows: list[dict[str, Any]] = []       # one record per run (healthy runs have fewer keys)
    for spec, sev, data, t in runs:
        res = mon.run(t, data)
        before = t < onset_s
        after = ~before
        flagged = res.status == "fault"
        if spec is None:
            rows.append({"fault": None, "false_alarm": bool(flagged.any()),
                         "healthy_rows_flagged": float(flagged.mean())})
            continue
        hit = np.flatnonzero(flagged & after)
        tail = after & (t >= t[-1] - 0.1 * (t[-1] - onset_s))
        top = res.top_fault[tail]
        ok = bool(hit.size) and bool(np.mean(np.isin(top, list(dx.groups[spec.fault]))) >= 0.5)
        rows.append({"fault": spec.fault, "severity": sev, "detected": bool(hit.size),
                     "delay_s": float(t[hit[0]] - onset_s) if hit.size else None,
                     "isolated": ok, "false_alarm": bool(flagged[before].any())})
    healthy = [r for r in rows if r["fault"] is None]
    faulty = [r for r in rows if r["fault"] is not None]
    out: dict[str, Any] = {
        "runs": len(rows), "duration_s": duration_s, "onset_s": onset_s,
        "false_alarm_rate": _rate(sum(r["false_alarm"] for r in healthy), len(healthy)),
        "detection_rate": _rate(sum(r["detected"] for r in faulty), len(faulty)),
        "isolation_accuracy": _rate(sum(r["isolated"] for r in faulty),
                                    sum(r["detected"] for r in faulty)),
        "alarms_before_onset": sum(r["false_alarm"] for r in faulty), "per_fault": {},
        "per_severity": {}}
    for sv in sorted({r["severity"] for r in faulty}):
        rs = [r for r in faulty if r["severity"] == sv]
        out["per_severity"][f"{sv:g}"] = {
            "detection_rate": _rate(sum(r["detected"] for r in rs), len(rs)),
            "isolation_accuracy": _rate(sum(r["isolated"] for r in rs),
                                        sum(r["detected"] for r in rs))}
    for f in dx.faults:
        rs = [r for r in faulty if r["fault"] == f]
        if not rs:
            continue
        delays = [r["delay_s"] for r in rs if r["delay_s"] is not None]
        out["per_fault"][f] = {"runs": len(rs),
                               "detection_rate": _rate(sum(r["detected"] for r in rs), len(rs)),
                               "isolation_accuracy": _rate(sum(r["isolated"] for r in rs),
                                                           sum(r["detected"] for r in rs)),
                               "median_delay_s": float(np.median(delays)) if delays else None,
                               "max_delay_s": float(np.max(delays)) if delays else None}
    return out


def score_long(res: MonitorResult, *, hours: float) -> dict[str, Any]:
    """A long healthy run: time in fault / anomaly, false episodes (per hour)."""
    det = res.status != "indeterminate"
    eps = [e for e in res.episodes]
    fault_eps = [e for e in eps if e.kind == "fault"]
    return {"hours": hours, "rows": len(res),
            "time_in_fault": _rate(int(np.sum(res.status == "fault")), int(det.sum())),
            "time_in_anomaly": _rate(int(np.sum(res.status == "anomaly")), int(det.sum())),
            "false_episodes": len(eps), "false_fault_episodes": len(fault_eps),
            "false_episodes_per_hour": len(eps) / hours if hours else None,
            "episodes": [e.to_dict() for e in eps[:20]]}


def score_prognosis(frame: Any, truth_left: Any, true_severity: np.ndarray, fault: str, *,
                    at_days: tuple[float, ...], model: Any, kb: Any) -> dict[str, Any]:
    """A slowly growing fault's history (the monitor's results as a table): ``prognose`` on
    the rows up to each of ``at_days``, against the truth (``truth_left(severity now)``, the
    true running hours left to the fault's limit): the error of the running hours left, whether
    the interval holds the truth, and what led the rows."""
    from ..prognosis import history_from_frame, prognose
    t = frame["time"].to_numpy(dtype=float)
    points: dict[str, Any] = {}
    for day in at_days:
        cut = t < day * 86400.0
        if not cut.any():
            continue
        sub = frame[cut]
        p = prognose(history_from_frame(sub), model=model, kb=kb)
        row = next((r for r in p["faults"] if r["fault"] == fault), None)
        s_true = float(true_severity[np.flatnonzero(cut)[-1]])
        true_h = max(float(truth_left(s_true)), 0.0)
        tops = sub["top_fault"].astype(str)
        tops = tops[tops != ""]
        item: dict[str, Any] = {
            "running_hours": p["running_hours"], "severity_true": round(s_true, 4),
            "severity_sized": row["severity"]["now"] if row else None,
            "led_by": str(tops.value_counts().index[0]) if tops.size else "",
            "trend": row["trend"] if row else "not led",
            "true_h": round(true_h, 1), "predicted_h": None, "low_h": None, "high_h": None,
            "error_h": None, "error_pct": None, "holds": False,
            "over_limit": bool(row and row.get("over_limit"))}
        lim = row["limit_in_running_hours"] if row else None
        if lim is not None:
            hi = lim["high"] if lim["high"] is not None else math.inf
            item.update({"predicted_h": lim["estimate"], "low_h": lim["low"],
                         "high_h": lim["high"], "error_h": round(lim["estimate"] - true_h, 1),
                         # past its limit (0 h left): right when due now, else undefined
                         "error_pct": (round(100.0 * (lim["estimate"] - true_h) / true_h, 1)
                                       if true_h > 0 else 0.0 if lim["estimate"] == 0 else None),
                         "holds": bool(lim["low"] <= true_h <= hi)})
        points[f"day {day:g}"] = item
    errs = [abs(v["error_pct"]) for v in points.values() if v["error_pct"] is not None]
    return {"fault": fault, "at": points,
            "predicted": _rate(sum(v["predicted_h"] is not None for v in points.values()),
                               len(points)),
            "coverage": _rate(sum(v["holds"] for v in points.values()), len(points)),
            "mean_abs_error_pct": sum(errs) / len(errs) if errs else None,
            "within_25pct": _rate(sum(e <= 25.0 for e in errs), len(points))}


def score_healthy_prognosis(frame: Any, *, model: Any, kb: Any, horizon_h: float
                            ) -> dict[str, Any]:
    """A healthy history: the faults ``prognose`` predicts due within ``horizon_h`` running
    hours (each a false "due")."""
    from ..prognosis import history_from_frame, prognose
    p = prognose(history_from_frame(frame), model=model, kb=kb)
    due = [r["fault"] for r in p["faults"] if r["limit_in_running_hours"] is not None
           and r["limit_in_running_hours"]["estimate"] <= horizon_h]
    # faults the sensors cannot tell apart share one trend: one false "due", not three
    trends = {frozenset([r["fault"], *r.get("shares_trend_with", ())]) for r in p["faults"]
              if r["fault"] in due}
    status = frame["status"].astype(str)
    det = status != "indeterminate"
    return {"running_hours": p["running_hours"], "horizon_h": horizon_h,
            "false_due": len(trends), "due": due,
            "trending": [r["fault"] for r in p["faults"] if r["trend"] == "rising"],
            "led": [r["fault"] for r in p["faults"]],
            "time_in_fault": _rate(int((status == "fault").sum()), int(det.sum()))}


def score_bench(res: MonitorResult, *, faults: tuple[tuple[FaultSpec, float, float | None,
                                                            float], ...]) -> dict[str, Any]:
    """The bench replay: alarms in healthy stretches, when each fault is found (status fault
    with the fault, or its ambiguity group, in front: ``found_as`` says which), when the
    episode of a removed fault ends."""
    t = res.time
    status = res.status
    active = np.zeros(t.size, dtype=bool)
    for _spec, a, b, _s in faults:
        active |= (t >= a) & (t < (b if b is not None else np.inf))
    # a healthy stretch starts 120 s after a fault is removed (the allowed end delay)
    grace = np.zeros(t.size, dtype=bool)
    for _spec, _a, b, _s in faults:
        if b is not None:
            grace |= (t >= b) & (t < b + 120.0)
    healthy = ~active & ~grace
    out: dict[str, Any] = {"alarm_rows_healthy": int(np.sum(healthy & (status != "normal")
                                                            & (status != "indeterminate"))),
                           "faults": []}
    episodes = res.episodes
    for spec, a, b, sev in faults:
        window = (t >= a) & (t < (b if b is not None else np.inf))
        right = np.array([spec.fault == f or spec.fault in str(g).split()
                          for f, g in zip(res.top_fault, res.group)], dtype=bool)
        found = np.flatnonzero(window & (status == "fault") & right)
        first = found[0] if found.size else None
        item: dict[str, Any] = {"fault": spec.fault, "severity": sev, "onset_s": a, "end_s": b,
                                "found_after_s": float(t[first] - a) if first is not None
                                else None,
                                "found_as": (str(res.group[first]) or str(res.top_fault[first]))
                                if first is not None else None}
        if b is not None and not any(a2 == b for _s2, a2, _b2, _v2 in faults):
            ep = [e for e in episodes if e.start < b and (e.end is None or e.end >= b)]
            # null either when no episode is open at the removal (the fault was no longer
            # reported) or when the open one never ends: open_at_removal tells which
            item["open_at_removal"] = bool(ep)
            item["episode_end_after_s"] = (None if not ep or ep[-1].end is None
                                           else float(ep[-1].end - b))
        out["faults"].append(item)
    return out


def _true_state(dx: Diagnoser, spec: Any) -> int | None:
    """The hypothesis index of a snapshot's label (an engine fault variant or a drifting
    thermocouple), None for anything else."""
    from ..knowledge.build import variant_id
    if isinstance(spec, FaultSpec) and CATALOGUE[spec.fault].diagnosable:
        vid = variant_id(spec)
    elif isinstance(spec, SensorDrift):        # the sensor variant with the drift's detail
        vid = next((v.id for f in dx.sensor_faults for v in dx.kb.fault(f).variants
                    if v.detail == spec.detail()), "")
    else:
        return None
    hyps = dx.net.hypotheses
    return hyps.index(vid) if vid in hyps else None


def score_troubleshooting(dx: Diagnoser, data: dict[str, np.ndarray], specs: list[Any],
                          plan: Any, *, seed: int, sev: np.ndarray | None = None,
                          clean: dict[str, np.ndarray] | None = None,
                          clean_healthy: dict[str, np.ndarray] | None = None) -> dict[str, Any]:
    """Simulated troubleshooting sessions (:func:`fdi_expert.troubleshoot.simulate_sessions`)
    from the snapshots a diagnosis flags (status fault, or a sensor problem above 0.5) whose
    label is a fault the knowledge base knows: the mean minutes until the true fault is
    confirmed with the recommended order, the fixed "check first" order and a random one.

    With ``plan.outcomes == "physics"`` and the snapshots' true values (``clean``: noise-free
    with the faults, ``clean_healthy``: the same points healthy) and severities, the checks the
    truth decides (:mod:`.checks`) have the outcome the engine shows; the others are drawn from
    the likelihoods."""
    from ..reasoning.compiled import posterior
    from ..troubleshoot import simulate_sessions
    if not dx.kb.checks:
        return {"cases": 0, "note": "the knowledge base has no checks"}
    truth = np.array([-1 if (h := _true_state(dx, sp)) is None else h for sp in specs])
    out = dx.evaluate(data)
    flagged = (out.status == FAULT) | (np.nan_to_num(out.p_sensor).max(axis=1, initial=0.0)
                                       >= 0.5)
    rows = np.flatnonzero(flagged & (truth >= 0))
    if rows.size > plan.cases:
        rows = rows[np.linspace(0, rows.size - 1, plan.cases).round().astype(int)]
    joints = posterior(dx.net, out.mu[rows]).reshape(rows.size, -1)
    physics = (getattr(plan, "outcomes", "likelihoods") == "physics" and clean is not None
               and clean_healthy is not None and sev is not None)
    decided = None
    if physics:
        assert clean is not None and clean_healthy is not None and sev is not None
        from .checks import decided_outcomes
        dp = clean["fuel_filter_inlet_pressure"] - clean["pump_inlet_pressure"]
        dp0 = clean_healthy["fuel_filter_inlet_pressure"] - clean_healthy["pump_inlet_pressure"]
        ids = {c.id for c in dx.kb.checks}
        severities = sev

        def decided(i: int, r: int) -> dict[str, str]:
            j = int(rows[i])
            return decided_outcomes(specs[j], float(severities[j]), filter_dp_bar=float(dp[j]),
                                    clean_filter_dp_bar=float(dp0[j]), checks=ids,
                                    rng=np.random.default_rng([seed, 0xC4EC, i, r]))
    res = simulate_sessions(dx, joints, [(int(truth[i]), 0) for i in rows], seed=seed,
                            stop_at=plan.stop_at, sessions=plan.sessions, decided=decided)
    kinds = {"engine": 0, "sensor": 0}
    for i in rows:
        kinds["sensor" if isinstance(specs[i], SensorDrift) else "engine"] += 1
    return {"cases": int(rows.size), "by_kind": kinds, "stop_at": plan.stop_at,
            "sessions_per_case": plan.sessions,
            "outcomes": "physics" if physics else "likelihoods", "policies": res}


def score_gap(reference: MonitorResult, other: MonitorResult, *, after_s: float,
              faults: tuple[tuple[FaultSpec, float, float | None, float], ...]
              ) -> dict[str, Any]:
    """The bench run with a gap or a stop against the run without: the share of rows from
    ``after_s`` on (at times both have) whose status and top fault are the same, and the
    run's own bench figures (:func:`score_bench`)."""
    t_ref, t = reference.time, other.time
    common, i_ref, i = np.intersect1d(t_ref, t, return_indices=True)
    m = common >= after_s
    a, b = i_ref[m], i[m]
    same = (reference.status[a] == other.status[b]) & \
        (np.asarray(reference.top_fault[a], dtype=str) == np.asarray(other.top_fault[b],
                                                                      dtype=str))
    out = score_bench(other, faults=faults)
    out["rows_compared"] = int(m.sum())
    out["rows_equal_after"] = _rate(int(same.sum()), int(m.sum()))
    out["compared_from_s"] = after_s
    return out


def score_units(dx: Diagnoser, cases: list[tuple[str, dict[str, np.ndarray]]]
                ) -> dict[str, Any]:
    """Healthy snapshots logged in wrong units, per mistake: the share not ``normal`` (the
    diagnosis should never call them normal) and the share whose diagnosis names the mistake
    (``Diagnosis.units``: items with ``.mistake`` and ``.channels``; 0 while the diagnosis has
    no such field)."""
    out: dict[str, Any] = {}
    for mistake, data in cases:
        n = len(next(iter(data.values()))) if data else 0
        statuses, named = [], 0
        for i in range(n):
            d = dx.diagnose({ch: float(v[i]) for ch, v in data.items()})
            statuses.append(d.status)
            named += any(getattr(u, "mistake", None) == mistake
                         for u in getattr(d, "units", ()) or ())
        st = np.array(statuses, dtype=object)
        out[mistake] = {"n": n, "not_normal": _rate(int(np.sum(st != "normal")), n),
                        "as_fault": _rate(int(np.sum(st == "fault")), n),
                        "named": _rate(int(named), n),
                        "statuses": {s: int(np.sum(st == s)) for s in sorted(set(statuses))}}
    return out
