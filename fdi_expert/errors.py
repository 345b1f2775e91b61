"""The error tree of fdi_expert.

::

    FdiError(Exception)                 base of every error fdi_expert raises
    ├── InputError(FdiError, ValueError)          a snapshot, series or CLI argument unfit for use
    ├── ModelError(FdiError, ValueError)          an unusable model file, or data that cannot identify one
    ├── KnowledgeBaseError(FdiError, ValueError)  bad knowledge base content (file, line, key path)
    ├── ScenarioError(FdiError, ValueError)       a simulation scenario that cannot be run
    └── MissingExtraError(FdiError, ImportError)  a job whose extra of the install is missing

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


class MissingExtraError(FdiError, ImportError):
    """A job that needs an extra of the install (``fleet``, ``can``) that is not installed."""


def where(path: object, place: object | None = None) -> str:
    """Format the ``<file>:<where>`` prefix of an error message.

    >>> where("a.csv", "row 3")
    'a.csv:row 3'
    >>> where("a.csv")
    'a.csv'
    """
    return f"{path}:{place}" if place not in (None, "") else f"{path}"


def one_line(text: object) -> str:
    r"""Any message (a dependency's included, which may span lines) as one line.

    >>> one_line("while constructing\n  in line 1\nexceeded maximum (1000) places")
    'while constructing in line 1 exceeded maximum (1000) places'
    """
    return " ".join(str(text).split())
