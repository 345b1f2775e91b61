"""``python -m fdi_expert``: the ``fdi-expert`` command, where the console script is not on the
path (a checkout run with ``PYTHONPATH``)."""

from .cli import entry

if __name__ == "__main__":
    entry()
