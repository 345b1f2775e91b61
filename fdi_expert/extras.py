"""Optional parts of the install and the check that names the one missing.

The core install (``pip install fdi-expert``) diagnoses, monitors, troubleshoots, reports,
identifies, evaluates and edits knowledge bases. Two jobs need more, each an extra:

=========  ===================================  ==========================================
extra      installs                             for
=========  ===================================  ==========================================
``fleet``  dask, distributed, bokeh            ``fdi-expert fleet`` (many engines on Dask)
``can``    python-can, cantools                 ``fdi-expert j1939``, ``monitor --can``
``all``    both                                 everything
=========  ===================================  ==========================================

:func:`require` is called where such a job starts, so that a missing extra is one line that
says what to install, never an ``ImportError`` from deep inside a run.
"""

from __future__ import annotations

import importlib

from .errors import MissingExtraError

EXTRAS: dict[str, tuple[tuple[str, str], ...]] = {
    "fleet": (("dask", "dask"), ("distributed", "distributed")),
    "can": (("can", "python-can"), ("cantools", "cantools")),
}
"""Each extra's modules, with the distribution that provides each."""


def require(extra: str, *, what: str) -> None:
    """Import the modules of ``extra`` or raise :class:`MissingExtraError` naming it.

    >>> require("can", what="reading a CAN log")      # installed here (the test extra has all)
    """
    for module, dist in EXTRAS[extra]:
        try:
            importlib.import_module(module)
        except ImportError:
            raise MissingExtraError(
                f"{what} needs the '{extra}' extra ({dist} is not installed): "
                f"pip install 'fdi-expert[{extra}]'") from None
