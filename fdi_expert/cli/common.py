"""What the command modules share: the program's name, output suffixes, the ``shipped:``
paths, printing to standard output and warnings to standard error, the diagnoser of the
common options, ``--fail-on`` and ``--observe``."""

from __future__ import annotations

import sys
from typing import Any, overload

from ..errors import InputError

PROG = "fdi-expert"
YAML_SUFFIXES = (".yaml", ".yml")
SERIES_SUFFIXES = (".csv", ".parquet")
FAIL_ON = ("fault", "anomaly", "indeterminate", "sensor", "condition")
"""What ``--fail-on`` of ``diagnose`` and ``monitor`` names (docs/interfaces.md §3, §7)."""
TROUBLESHOOT_FAIL_ON = FAIL_ON + ("inconclusive",)
"""``troubleshoot``'s: the statuses of its last diagnosis, or a session ended without a
conclusion."""


@overload
def resolve(path: str) -> str: ...
@overload
def resolve(path: None) -> None: ...
@overload
def resolve(path: str | None) -> str | None: ...
def resolve(path: str | None) -> str | None:
    """A path as given; ``shipped:REL`` is the shipped file REL (an error when there is none)."""
    if path is None:
        return None
    from ..resources import resolve as resolve_shipped
    return resolve_shipped(path)


def print_out(text: str) -> None:
    """A command's output, on standard output."""
    print(text)


def warn(msg: str) -> None:
    """One warning line on standard error."""
    print(f"{PROG}: warning: {msg}", file=sys.stderr)


def load_dx(a: Any) -> Any:
    """The diagnoser of ``--model``, ``--kb`` and ``--threshold``; its warnings on standard
    error."""
    from ..diagnosis import load_diagnoser
    dx = load_diagnoser(model=resolve(a.model), kb=resolve(a.kb), threshold=a.threshold)
    for w in dx.warnings:               # a knowledge base built on another model
        warn(w)
    return dx


def fail_set(a: Any) -> set[str]:
    """What ``--fail-on`` (comma-separated or repeated) names."""
    return {x for group in (a.fail_on or []) for x in group}


def diagnosis_kinds(d: Any) -> set[str]:
    """What a diagnosis shows, in the words of ``--fail-on``, decided on its data: its status;
    ``sensor`` when a sensor problem is probable (0.5 or more) or a channel is invalid (any
    validation reason but a units mistake, which is the logger's); ``condition`` when a
    changed operating condition is probable (0.5 or more)."""
    kinds = {str(d.status)}
    if any(s.probability >= 0.5 for s in d.sensor_problems) or any(
            reason != "units" for reason in d.invalid.values()):
        kinds.add("sensor")
    if any(c.probability >= 0.5 for c in d.conditions):
        kinds.add("condition")
    return kinds


def observations(items: list[str]) -> dict[str, str]:
    """``--observe CHECK=OUTCOME`` items as {check: outcome}; a check given twice with two
    outcomes is an error."""
    from ..reasoning.checks import parse_observation
    obs: dict[str, str] = {}
    for text in items:
        cid, outcome = parse_observation(text)
        if cid in obs and obs[cid] != outcome:
            raise InputError(f"--observe: {cid} given twice ({obs[cid]}, {outcome})")
        obs[cid] = outcome
    return obs
