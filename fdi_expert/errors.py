"""The error tree of fdi_expert.

::

    FdiError(Exception)                 base of every error fdi_expert raises
    ├── InputError(FdiError, ValueError)          a snapshot, series or CLI argument that cannot be used
    ├── ModelError(FdiError, ValueError)          a model file that cannot be used, or data that cannot identify one
    ├── KnowledgeBaseError(FdiError, ValueError)  bad knowledge base content (file, line, key path)
    └── ScenarioError(FdiError, ValueError)       a simulation scenario that cannot be run

Every message says what was wrong, where (file, line or row, key path) and what was expected.
"""

from __future__ import annotations


class FdiError(Exception):
    """Base of every error fdi_expert raises."""


class InputError(FdiError, ValueError):
    """A snapshot, series or argument that cannot be read or used."""


class ModelError(FdiError, ValueError):
    """A model file that cannot be used, or data that cannot identify a model."""


class KnowledgeBaseError(FdiError, ValueError):
    """Bad knowledge base content (file, line, key path)."""


class ScenarioError(FdiError, ValueError):
    """A simulation scenario that cannot be run."""


def where(path: object, place: object | None = None) -> str:
    """Format the ``<file>:<where>`` prefix of an error message.

    >>> where("a.csv", "row 3")
    'a.csv:row 3'
    >>> where("a.csv")
    'a.csv'
    """
    return f"{path}:{place}" if place not in (None, "") else f"{path}"
