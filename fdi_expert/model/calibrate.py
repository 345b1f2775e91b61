"""A longer healthy run that calibrates an identified model's uncertainty (``identify
--calibration``).

Identification data are often short, or of a shape that cannot tell everything: a logbook
cannot tell the sensors' noise from the model's error, a historian's means hide the noise of
1 Hz samples, and holds of a minute cannot show the temperatures' wander over tens of minutes.
A longer healthy run logged as the monitor will read it (a day at 1 Hz under way) can: its
residuals against the identified model (the thermocouple lag and the correction included) give

* the **wander** of each channel and the share the temperatures move by together, from its
  steady stretches of 10 min or more (:func:`~fdi_expert.model.uncertainty.measure_wander`);
* when the run is of samples a few seconds apart, the **fast noise** of each channel and its
  autocorrelation at that sampling period (what the monitor's memories average), where the
  identification data could not measure them (a logbook, means) or measured them at another
  period;
* a check of the **model error** on operating points the fit has not seen: the model error
  the run shows at its points (between-region) is kept when larger than identification's.

The run is not used to fit anything: the constants and the correction are identification's.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from ..channels import ESTIMATED, TEMPERATURES
from ..errors import ModelError
from .correction import operating_groups
from .engine import EngineModel
from .healthy import healthy_data
from .modelfile import ModelFile
from .uncertainty import Uncertainty, measure, measure_wander


def calibrate(model: ModelFile, data: Mapping[str, np.ndarray], *, source: str
              ) -> tuple[ModelFile, list[str]]:
    """The model with its uncertainty calibrated on the healthy run ``data`` (edge units, with
    a time column); and what was calibrated, for the report. A ModelError when the run cannot
    calibrate anything (no time, too short)."""
    if "time" not in data:
        raise ModelError(f"{source}: a calibration run needs a time column (a healthy run "
                         "logged as the monitor reads it)")
    u = model.uncertainty
    if u is None:
        raise ModelError(f"{source}: the model has no uncertainty section to calibrate")
    h = healthy_data(data, idle_speed=model.operating_range.idle_speed, source=source,
                     coverage=False)
    if h.t is None or h.shape.kind != "samples":
        raise ModelError(f"{source}: a calibration run needs samples a few seconds apart "
                         f"(these are {h.shape.describe()})")
    em = EngineModel(model)
    pred = em.predict(h.d)
    est = dict(pred.values)
    inside = pred.distance <= 0.05
    from .fit import lag_of
    taus = np.array([model.sensors.tau_of(ch) for ch in TEMPERATURES])
    lag = lag_of(h, taus)
    for j, ch in enumerate(TEMPERATURES):
        est[ch] = lag(est[ch], float(taus[j]))
    rows = h.usable & inside
    if rows.sum() < 600:
        raise ModelError(f"{source}: only {int(rows.sum())} steady rows inside the model's "
                         "identified range; a calibration run needs at least 600")
    res = {ch: (h.d[ch] - est[ch])[rows] for ch in ESTIMATED}
    t = h.t[rows]
    feats = {k: v[rows] for k, v in h.features.items()}
    groups = operating_groups(feats)
    period = float(np.median(np.diff(t)))
    notes: list[str] = []
    got = measure_wander(res, time=t, groups=groups)
    cal = measure(res, groups=groups, time=t, period_s=period, common=TEMPERATURES)
    noise_here = (u.shape != "samples" or abs(np.log(period / u.period_s)) > np.log(2.0)
                  or not all(u.channels[ch].noise_measured for ch in ESTIMATED))
    chans = {}
    for ch in ESTIMATED:
        cu = u.channels[ch]
        c = cal.channels[ch]
        new = cu
        if noise_here:
            new = replace(new, fast=c.fast, acf=c.acf, noise_measured=True)
        if got is not None and ch in got[0]:
            new = replace(new, wander=got[0][ch], wander_measured=True)
        new = replace(new, slow=max(cu.slow, c.slow))
        chans[ch] = new
    if noise_here:
        notes.append(f"the fast noise of each channel measured on {source} at its "
                     f"{period:g} s sampling")
    if got is not None:
        tw = [got[0][ch] for ch in TEMPERATURES if ch in got[0]]
        left = [ch for ch in ESTIMATED if ch not in got[0]]
        notes.append(f"the wander measured on {source}'s steady stretches"
                     + (f" (temperatures {min(tw):.2g}-{max(tw):.2g} K"
                        + (f", {100 * got[1]:.0f} % shared)" if got[1] is not None
                           else "; the shared part as it was)") if tw else "")
                     + (f"; not on {', '.join(left)} (no readings on enough of them: the "
                        "wander stays as it was)" if left else ""))
    else:
        notes.append(f"{source} has no steady stretch of 10 min or more adding up to an hour: "
                     "the wander stays as it was")
    unc = Uncertainty(period if noise_here else u.period_s, chans, u.order,
                      cal.corr_fast if noise_here else u.corr_fast, u.corr_slow,
                      "samples" if noise_here else u.shape,
                      0.0 if noise_here else u.averaging_s,
                      got[1] if got is not None and got[1] is not None else u.wander_shared)
    prov = {**model.provenance, "calibration": f"{source}: " + "; ".join(notes)}
    return replace(model, uncertainty=unc, provenance=prov), notes
