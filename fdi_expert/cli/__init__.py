"""The command line: parse, call the library, print. The one place that prints and exits.

Exit status (docs/interfaces.md §5): 0 done; 1 ``--fail-on`` matched; 2 usage error or bad input
(one line on stderr, no traceback); 130 interrupted (Ctrl-C or SIGTERM; a monitor saves its
state first).

Paths are taken as given. The shipped model, knowledge base, scenarios, campaigns and examples
are reached with the ``shipped:`` prefix (``shipped:examples/snapshot.json``), from any
directory.

One module per job; a command module only turns the parsed options into library calls and
prints, importing the library inside its functions (``import fdi_expert.cli`` and the
``diagnose`` path stay light):

* :mod:`~fdi_expert.cli.app`: :func:`main` and :func:`entry`, the dispatch, the exit statuses,
  SIGTERM;
* :mod:`~fdi_expert.cli.parser`: the argparse tree (:func:`build_parser`) and the options'
  checks;
* :mod:`~fdi_expert.cli.common`: what the commands share (``shipped:`` paths, printing,
  warnings, the diagnoser, ``--fail-on``, ``--observe``);
* :mod:`~fdi_expert.cli.model`: ``identify``, ``simulate``, ``signatures``;
* :mod:`~fdi_expert.cli.diagnose`: ``diagnose``, ``troubleshoot``;
* :mod:`~fdi_expert.cli.monitor`: ``monitor`` (the run itself is
  :func:`fdi_expert.monitor.driver.run_monitor`);
* :mod:`~fdi_expert.cli.report`: ``report``;
* :mod:`~fdi_expert.cli.j1939`: ``j1939 decode``;
* :mod:`~fdi_expert.cli.evaluate`: ``evaluate``;
* :mod:`~fdi_expert.cli.kb`: ``kb build``, ``check``, ``schema``, ``isolability``, ``compile``;
* :mod:`~fdi_expert.cli.fleet`: ``fleet monitor``, ``fleet backtest``.

``python -m fdi_expert.cli`` runs it too (:mod:`fdi_expert.cli.__main__`).
"""

from __future__ import annotations

from .app import entry, main
from .common import PROG
from .parser import build_parser

__all__ = ["PROG", "build_parser", "entry", "main"]
