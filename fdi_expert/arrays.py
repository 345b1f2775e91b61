"""Small array helpers for the per-sample paths, where numpy's general versions cost more
than the arithmetic they wrap (``np.nan_to_num`` also scans for infinities; ``np.r_`` parses
its index). On one row of the monitor they are called dozens of times.

>>> import numpy as np
>>> nan0(np.array([1.0, np.nan])).tolist(), prepend(0.5, np.array([1.0, 2.0])).tolist()
([1.0, 0.0], [0.5, 1.0, 2.0])
"""

from __future__ import annotations

import functools
import operator
from collections.abc import Sequence
from typing import Any

import numpy as np


def nan0(x: Any, fill: float = 0.0) -> np.ndarray:
    """``x`` as a float array with NaN replaced by ``fill`` (infinities kept)."""
    a = np.asarray(x, dtype=float)
    return np.where(np.isnan(a), fill, a)


def prepend(first: Any, rest: np.ndarray) -> np.ndarray:
    """One value followed by an array (``np.r_[first, rest]``)."""
    out = np.empty(rest.size + 1, dtype=np.result_type(rest.dtype, np.asarray(first).dtype))
    out[0] = first
    out[1:] = rest
    return out


_SHAPE = operator.attrgetter("shape")


def columns(arrays: Sequence[Any], n: int) -> np.ndarray:
    """Arrays of length ``n`` as the columns of one (n, len(arrays)) float array
    (``np.stack(arrays, axis=1)``, at a fraction of its cost on a few rows)."""
    if n == 1 and arrays:
        # one row (a stream): one concatenation of the one-element arrays; anything else (a
        # scalar, a longer array, text) goes the loop's way, which broadcasts or refuses it
        try:
            if set(map(_SHAPE, arrays)) == {(1,)}:
                return np.concatenate(arrays, dtype=float).reshape(1, -1)
        except (AttributeError, ValueError, TypeError):
            pass
    out = np.empty((n, len(arrays)))
    for j, a in enumerate(arrays):
        out[:, j] = a
    return out


@functools.lru_cache(maxsize=256)
def const_array(values: tuple[Any, ...]) -> np.ndarray:
    """A constant table (a tuple, or a tuple of tuples) as a read-only float array, converted
    once per table instead of at every call."""
    a = np.asarray(values, dtype=float)
    a.flags.writeable = False
    return a


def row_nanmedian(x: np.ndarray) -> np.ndarray:
    """The median of each row's finite values (NaN for a row without any), as
    ``np.nanmedian(x, axis=1)`` gives it, at a fraction of its cost on few rows (numpy takes
    masked arrays for small inputs): NaN sorts last, so the middle of a row's finite values is
    at (k - 1) // 2 and k // 2 of its sorted values.

    >>> row_nanmedian(np.array([[3.0, np.nan, 1.0, 2.0], [np.nan] * 4, [4.0, 1.0, 2.0, 3.0]]))
    array([2. , nan, 2.5])
    """
    x = np.asarray(x, dtype=float)
    if x.shape[0] == 1 and x.shape[1]:
        return _one_row_nanmedian(x[0])
    a = np.sort(x, axis=1)
    if a.shape[1] == 0:
        return np.full(a.shape[0], np.nan)
    k = np.sum(~np.isnan(a), axis=1)
    r = np.arange(a.shape[0])
    lo = a[r, np.maximum((k - 1) // 2, 0)]
    hi = a[r, np.minimum(k // 2, a.shape[1] - 1)]
    out = np.where(k % 2 == 1, lo, (lo + hi) / 2.0)
    out[k == 0] = np.nan
    return out


def _one_row_nanmedian(x: np.ndarray) -> np.ndarray:
    """:func:`row_nanmedian` of one row (the monitor's sample), on Python floats: the same
    sort, the same middle values and the same mean of two (tests/test_arrays.py)."""
    a = np.sort(x).tolist()
    k = len(a)
    while k and a[k - 1] != a[k - 1]:        # NaN sorts last: k finite values before them
        k -= 1
    if k == 0:
        return np.array([np.nan])
    lo, hi = a[(k - 1) // 2], a[k // 2]
    return np.array([lo if k % 2 == 1 else (lo + hi) / 2.0])


def labels(col: Any) -> np.ndarray:
    """A text column (pandas Series, any dtype) as an object array of its values as text, empty
    cells "": one string object per distinct value (a column of a million statuses holds four
    strings, not a million).

    >>> import pandas as pd
    >>> labels(pd.Series(["fault", None, "fault", 3])).tolist()
    ['fault', '', 'fault', '3']
    """
    import pandas as pd
    cat = col if isinstance(col.dtype, pd.CategoricalDtype) else col.astype("category")
    names = np.array([str(c) for c in cat.cat.categories] + [""], dtype=object)
    codes = cat.cat.codes.to_numpy()
    return names[np.where(codes >= 0, codes, names.size - 1)]
