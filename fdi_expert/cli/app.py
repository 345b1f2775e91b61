"""Running a command: the parser's result dispatched to its command module, every error at
the boundary folded to one line with its exit status (docs/interfaces.md §5), SIGTERM read as
an interruption, and standard error kept writable when its reader has gone."""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable
from typing import Any

from ..errors import FdiError, one_line
from .common import PROG
from .diagnose import cmd_diagnose, cmd_troubleshoot
from .evaluate import cmd_evaluate
from .fleet import cmd_fleet
from .j1939 import cmd_j1939
from .kb import cmd_kb
from .model import cmd_identify, cmd_signatures, cmd_simulate
from .monitor import cmd_monitor
from .parser import Usage, build_parser
from .prognose import cmd_prognose
from .report import cmd_report

COMMANDS: dict[str, Callable[[Any], int]] = {
    "identify": cmd_identify, "simulate": cmd_simulate, "signatures": cmd_signatures,
    "diagnose": cmd_diagnose, "monitor": cmd_monitor, "j1939": cmd_j1939,
    "evaluate": cmd_evaluate, "kb": cmd_kb, "fleet": cmd_fleet,
    "troubleshoot": cmd_troubleshoot, "report": cmd_report, "prognose": cmd_prognose}


class _Terminated(Exception):
    pass


def _on_term(_sig: int, _frame: Any) -> None:
    raise _Terminated()


class _Stderr:
    """Standard error that a vanished reader cannot stop: messages are for the engineer, the
    results are the job. Once a write fails (the pipe closed), later messages are dropped and
    the run goes on."""

    def __init__(self, f: Any):
        self.f, self.ok = f, True

    def write(self, text: str) -> int:
        if self.ok:
            try:
                return int(self.f.write(text))
            except (BrokenPipeError, OSError, ValueError):
                self.ok = False
        return len(text)

    def flush(self) -> None:
        if self.ok:
            try:
                self.f.flush()
            except (BrokenPipeError, OSError, ValueError):
                self.ok = False

    def __getattr__(self, name: str) -> Any:
        return getattr(self.f, name)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status (docs/interfaces.md §5)."""
    saved = sys.stderr
    sys.stderr = _Stderr(saved)  # type: ignore[assignment]
    try:
        return _main(argv)
    finally:
        sys.stderr = saved


def _main(argv: list[str] | None) -> int:
    parser = build_parser()
    try:
        try:
            a = parser.parse_args(argv)
        except Usage as exc:
            print(f"{exc} (see '{PROG} --help')", file=sys.stderr)
            return 2
        except SystemExit as exc:   # --help, --version
            return int(exc.code or 0)
        previous = None
        try:
            previous = signal.signal(signal.SIGTERM, _on_term)
        except ValueError:          # not the main thread
            pass
        try:
            return COMMANDS[a.command](a)
        finally:
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)
    except FdiError as exc:
        print(f"{PROG}: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, _Terminated):
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        try:
            sys.stdout = None       # type: ignore[assignment]
        except Exception:           # pragma: no cover
            pass
        return 0


def entry() -> None:
    """The console script: run the CLI and exit with its status."""
    sys.exit(main())
