"""First-order recursive smoothing, y_t = (1 - a) y_(t-1) + a x_t, with a given initial state.

The thermocouple lag and the monitor's EWMA are both this recursion. It is evaluated by
pandas' exponentially weighted mean (``adjust=False``, compiled), with the initial state
prepended as the first value: importing ``scipy.signal`` for ``lfilter`` costs about 0.6 s,
more than a whole day of monitoring.

>>> import numpy as np
>>> smooth(np.array([1.0, 1.0, 1.0]), alpha=0.5, initial=0.0).tolist()
[0.5, 0.75, 0.875]
"""

from __future__ import annotations

import numpy as np


def smooth(x: np.ndarray, *, alpha: float, initial: float) -> np.ndarray:
    """The recursion over x (shape (n,), finite), starting from ``initial``; shape (n,)."""
    import pandas as pd

    x = np.asarray(x, dtype=float)
    if x.size == 0:
        return x.copy()
    s = pd.Series(np.concatenate([[initial], x]))
    return s.ewm(alpha=alpha, adjust=False).mean().to_numpy()[1:]
