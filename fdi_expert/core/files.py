"""Files written whole or not at all, and file hashes.

Every output of fdi-expert (results, model files, knowledge bases, plots, reports, monitor
state) goes through :func:`atomic_path`: it is written to a temporary file beside its target
and renamed into place, so a reader never sees a half-written file and a crash leaves the old
one. :func:`check_output` refuses, before any work starts, an output path that would overwrite
one of the command's inputs or that cannot be written.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from ..errors import InputError


def sha256_file(path: str | os.PathLike[str]) -> str:
    """The SHA-256 of a file's bytes, as hex."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_FILE_MODE = 0o666 & ~_umask()      # what open() would give: mkstemp's files are 0600


def publish(tmp: str | os.PathLike[str], path: str | os.PathLike[str]) -> None:
    """Give a finished temporary file the usual permissions and rename it into place."""
    os.chmod(tmp, _FILE_MODE)
    os.replace(tmp, path)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], *, suffix: str = ".tmp") -> Iterator[str]:
    """A temporary path beside ``path`` to write to; on success it is renamed onto ``path``
    (with the usual permissions), on failure removed: never a half-written file."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=suffix, dir=p.parent)
    os.close(fd)
    try:
        yield tmp
        publish(tmp, p)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write a file through a temporary file and a rename: never half-written."""
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
        fh.write(text)


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve() or (a.exists() and b.exists() and os.path.samefile(a, b))
    except OSError:
        return False


def check_output(path: str | os.PathLike[str], *, option: str,
                 inputs: tuple[str | os.PathLike[str] | None, ...] = (),
                 outputs: dict[str, str | os.PathLike[str] | None] | None = None,
                 suffixes: tuple[str, ...] | None = None, directory: bool = False) -> None:
    """Refuse an output path before any work: one of the inputs, another output of the command
    (``outputs``: option -> path), an unwritable place, a directory where a file is expected
    (or the reverse), or a suffix not in ``suffixes``.

    >>> check_output("results.csv", option="--out", inputs=("results.csv",))
    Traceback (most recent call last):
    ...
    fdi_expert.errors.InputError: results.csv: --out would overwrite an input file; choose another path
    >>> check_output("r.csv", option="--plot", outputs={"--out": "r.csv"})
    Traceback (most recent call last):
    ...
    fdi_expert.errors.InputError: r.csv: --plot is the file --out writes too; give each output its own path
    """
    p = Path(path)
    for other, q in (outputs or {}).items():
        if q is not None and str(q) != "-" and _same_file(p, Path(q)):
            raise InputError(f"{p}: {option} is the file {other} writes too; give each output "
                             "its own path")
    for q in inputs:
        if q is not None and str(q) != "-" and _same_file(p, Path(q)):
            raise InputError(f"{p}: {option} would overwrite an input file; choose another path")
    if not directory and p.is_dir():
        raise InputError(f"{p}: {option}: is a directory, expected a file path")
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise InputError(f"{p}: {option}: unsupported file type '{p.suffix or '(none)'}'; "
                         f"expected one of {', '.join(suffixes)}")
    if directory:
        if p.exists() and not p.is_dir():
            raise InputError(f"{p}: {option}: exists and is not a directory")
        parent = p if p.exists() else p.parent
    else:
        if p.is_dir():
            raise InputError(f"{p}: {option}: is a directory, expected a file path")
        parent = p.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent          # directories that do not exist yet are created
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"{p}: {option}: cannot write in {parent}")


CHECK_BLOCK_BYTES = 1 << 20
"""The blocks :func:`_check_every_row` reads. A file with a row longer than this (no results
row comes near) is not checked here: pyarrow cannot split the row, and the table's own reader
says what it finds, as for any error but a field count."""


def _check_every_row(src: str, header: str, n_header: int, expected: str) -> None:
    """Refuse a row anywhere in the file with another number of fields than the header (a
    row cut short, two files joined): pyarrow's streaming reader checks every row's count while
    it converts one column only; the line is then found by counting, on that error only."""
    import csv

    import pyarrow as pa
    import pyarrow.csv as pc
    first = next(csv.reader([header]))[0]
    try:
        # blocks of 1 MB: with 16 MB blocks the reader's read-ahead held 315 MB of a 326 MB
        # results file (ten days at 1 Hz), the report's peak; 1 MB holds 115 MB, as fast
        reader = pc.open_csv(src, read_options=pc.ReadOptions(block_size=CHECK_BLOCK_BYTES),
                             convert_options=pc.ConvertOptions(
                                 include_columns=[first], column_types={first: pa.string()}))
        for _batch in reader:
            pass
        del reader
        pa.default_memory_pool().release_unused()   # what the pool kept: not the report's
    except pa.ArrowInvalid as exc:
        if "columns" not in str(exc):
            return                              # not a count: the table's reader words it
        with open(src, encoding="utf-8", errors="replace", newline="") as fh:
            for number, row in enumerate(csv.reader(fh), start=1):
                if row and len(row) != n_header:
                    raise _fields_error(src, number, len(row), n_header, expected) from None


def _fields_error(src: str, number: int, n: int, n_header: int, expected: str) -> InputError:
    """A row of ``n`` fields at line ``number`` where the header has ``n_header``."""
    if n < n_header:
        return InputError(f"{src}:{number}: {n} field(s) where the header has {n_header}: the "
                          "row is cut short (a file copied while it was being written, or "
                          f"truncated); expected {expected}")
    return InputError(f"{src}:{number}: {n} field(s) where the header has {n_header}: the row "
                      f"has too many; expected {expected}")


def check_csv_table(path: str | os.PathLike[str], *, expected: str) -> None:
    """Refuse, before a CSV table is parsed, what a parser would read without complaint: a
    header that is not UTF-8 text, one separated by ';', and a row with another number of
    fields than the header (a file copied while it was being written, or cut short: the last
    row first, then every row), naming the line. ``expected`` says what the file should be
    (for the messages)."""
    import csv

    src = os.fspath(path)
    with open(src, "rb") as fh:
        head = fh.readline(1 << 20)
        try:
            header = head.decode("utf-8-sig").rstrip("\r\n")
        except UnicodeDecodeError:
            raise InputError(f"{src}:1: not UTF-8 text; expected {expected} (CSV, UTF-8)"
                             ) from None
        if "," not in header and ";" in header:
            raise InputError(f"{src}:1: the header uses ';' as separator; expected {expected} "
                             "(comma-separated)")
        n_header = len(next(csv.reader([header]))) if header else 0
        size = fh.seek(0, os.SEEK_END)
        start = max(len(head), size - (1 << 20))
        fh.seek(start)
        tail = fh.read()
        text = tail.rstrip(b"\r\n \t")
        if not text or not n_header:
            return                              # a header and no rows: the reader says so
        n = len(next(csv.reader([text.rsplit(b"\n", 1)[-1].decode("utf-8", errors="replace")
                                 .rstrip("\r")])))
        if n == n_header:
            _check_every_row(src, header, n_header, expected)
            return
        # the line number, only for the message (the whole file's newlines counted): one more
        # than the newlines before the last line with text
        fh.seek(0)
        lines = sum(block.count(b"\n") for block in iter(lambda: fh.read(1 << 20), b""))
    number = lines - tail[len(text):].count(b"\n") + 1
    raise _fields_error(src, number, n, n_header, expected)
