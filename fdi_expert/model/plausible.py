"""What the physics says every engine's model must do, checked on an identified one.

Identification fits the constants to what the data show; where the data cannot pin them (every
operating point near one load line, a single point off it) the least squares can trade huge
constants against each other, reproduce the rows fitted and still say nonsense between them:
the power falling when a cylinder gets more fuel, an exhaust hotter for a leaner mixture. The
signature table built on such a model is wrong (Table I's F1 row with the same sign for more
and less fuel), and so is every diagnosis read from it. These checks are the direction of the
model's response at the data's own operating points:

* more rack at one speed: more power (eq. 3, 8);
* more fuel in one cylinder, speed held: more power, and a hotter exhaust of that cylinder
  (eq. 8-10: a richer mixture burns hotter).

>>> from fdi_expert.model import load_default_model
>>> import numpy as np
>>> implausible(load_default_model().file, np.array([1000.0, 1800.0]), np.array([45.0, 89.0]))
[]
"""

from __future__ import annotations

import numpy as np

from ..channels import EXHAUST
from .engine import EngineModel
from .equations import Variation
from .healthy import operating_cells
from .modelfile import ModelFile

STEP = 0.01        # the variation each check applies: the paper's 1 %
RACK_STEP = 0.5    # % rack


def _points(speed: np.ndarray, rack: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The data's operating points: the mean of the rows in each cell of 25 rpm by 2 % rack
    (:func:`~fdi_expert.model.healthy.operating_cells`)."""
    ok = np.isfinite(speed) & np.isfinite(rack)
    s, x = speed[ok], rack[ok]
    inv = operating_cells(s, x)
    w = np.bincount(inv)
    return np.bincount(inv, s) / w, np.bincount(inv, x) / w


def implausible(model: ModelFile, engine_speed: np.ndarray, rack_position: np.ndarray
                ) -> list[str]:
    """What the model gets backwards at the operating points of the rows given (edge units):
    one phrase per check that fails somewhere, with the number of points and where they are;
    empty when all hold."""
    return [text for text, _share in backwards(model, engine_speed, rack_position)]


def backwards(model: ModelFile, engine_speed: np.ndarray, rack_position: np.ndarray
              ) -> list[tuple[str, float]]:
    """(phrase, share of the data's operating points) for each check that fails somewhere."""
    n, x = _points(np.asarray(engine_speed, dtype=float), np.asarray(rack_position,
                                                                     dtype=float))
    if n.size == 0:
        return []
    em = EngineModel(model)
    ca, _fb = em.charge_air({"engine_speed": n, "rack_position": x})

    def est(rack: np.ndarray = x, v: Variation | None = None) -> dict[str, np.ndarray]:
        return em.estimate(engine_speed=n, rack_position=rack, charge_air=ca,
                           **({"variation": v} if v is not None else {}))

    base = est()
    more_rack = est(rack=x + RACK_STEP)
    power_bad = np.zeros(n.size, dtype=bool)
    temp_bad = np.zeros(n.size, dtype=bool)
    for k, ch in enumerate(EXHAUST):
        m_fi = np.ones(len(EXHAUST))
        m_fi[k] += STEP
        up = est(v=Variation(m_fi=m_fi))
        power_bad |= ~(up["engine_power"] > base["engine_power"])
        temp_bad |= ~(up[ch] > base[ch])
    out = []
    for bad, what in ((~(more_rack["engine_power"] > base["engine_power"]),
                       "more rack lowers the power"),
                      (power_bad, "more fuel in a cylinder lowers the power"),
                      (temp_bad, "more fuel in a cylinder cools its exhaust")):
        if bad.any():
            where = (f"{n[bad].min():.0f}-{n[bad].max():.0f} rpm, rack "
                     f"{x[bad].min():.0f}-{x[bad].max():.0f} %")
            out.append((f"{what} at {int(bad.sum())} of {n.size} operating points of the data "
                        f"({where})", float(bad.mean())))
    return out


__all__ = ["backwards", "implausible"]
