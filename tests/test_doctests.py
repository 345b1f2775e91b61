"""The docstring examples run (house style 6), on the installed package."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import fdi_expert

MODULES = sorted(m.name for m in pkgutil.walk_packages(fdi_expert.__path__, "fdi_expert.")
                 if not m.name.endswith(("__main__", "network")))   # network needs pgmpy: tested apart


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"


def test_the_examples_exist():
    counts = {}
    for name in MODULES:
        finder = doctest.DocTestFinder()
        counts[name] = sum(len(t.examples) for t in finder.find(importlib.import_module(name)))
    assert sum(counts.values()) >= 15, counts
