"""Files a user names, checked before a byte of them is read.

A path given on the command line or in a spec may name a FIFO, whose open blocks until
something writes to it, a device such as ``/dev/zero``, which never ends, or a file far
larger than any input of its kind (a 112 MB OpenPose frame took over 20 s to parse, a
3.8 GB one ran out of memory). Every reader of a user's file therefore opens it here: it
must be a regular file of at most the size its kind allows, else the error the reader
asks for (a :class:`~wigwag.errors.WigwagError`, the CLI's exit 2) names the file before
anything is read. The check is made on the path without opening it (opening a FIFO is what blocks),
and again on the opened descriptor, which is opened non-blocking, so a file swapped for a
pipe in between cannot hang the reader either.
"""

from __future__ import annotations

import contextlib
import os
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

from wigwag.errors import WigwagError

__all__ = [
    "MAX_DATASET_BYTES",
    "check_user_file",
    "file_problem",
    "first_line",
    "open_user_file",
    "read_user_bytes",
    "read_user_text",
]

#: Largest dataset or recording read as text (landmark and body-pose CSVs, point-history
#: CSVs, .ts files, SFINGE3D and feature-row recordings, label files): six times the
#: largest published one (pose-classification-kit's 10.7 MB BodyPose_Dataset.csv, read in
#: 0.55 s), so reading one at the limit takes a few seconds, not minutes.
MAX_DATASET_BYTES = 64 * 1024 * 1024
#: Longest first line :func:`first_line` reads to tell a file's format.
_FIRST_LINE_BYTES = 1024 * 1024

_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a named pipe (FIFO)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _label(what: str) -> str:
    return f"{what} " if what else ""


def _problem(mode: int, size: int, max_bytes: int | None) -> str | None:
    if not stat.S_ISREG(mode):
        kind = next((name for test, name in _KINDS if test(mode)), "not a file")
        return f"not a regular file but {kind} (a pipe or a device could block or never end)"
    if max_bytes is not None and size > max_bytes:
        return f"file larger than the limit of {max_bytes} bytes ({size} bytes)"
    return None


def _check_status(
    path: Path, mode: int, size: int, *, what: str, max_bytes: int | None, error: type[Exception]
) -> None:
    problem = _problem(mode, size, max_bytes)
    if problem is None:
        return
    if stat.S_ISREG(mode):  # too large: "x.json: OpenPose frame file larger than ..."
        raise error(f"{path}: {_label(what)}{problem}")
    raise error(f"Could not read {_label(what)}{path}: {problem}")


def file_problem(path: str | Path, *, max_bytes: int | None = None) -> str | None:
    """Why ``path`` is no file to read (its error's words, without the path: "No such file
    or directory", "not a regular file but a named pipe (FIFO) (...)", "file larger than the
    limit of ..."), or None when it is a regular file of at most ``max_bytes``. For readers
    whose errors name the file themselves; nothing is opened."""
    try:
        status = os.stat(path)
    except OSError as err:
        return str(err.strerror or err)
    return _problem(status.st_mode, status.st_size, max_bytes)


def check_user_file(
    path: str | Path, *, what: str = "", max_bytes: int | None = None, error: type[Exception] = WigwagError
) -> int:
    """The size in bytes of ``path`` when it is a regular file of at most ``max_bytes``
    (None: any size); else raises ``error`` naming the file and saying why (missing, a
    directory, a FIFO, a device, too large). Nothing is opened. ``what`` names the kind of
    file in the message ("macro", "OpenPose frame")."""
    path = Path(path)
    try:
        status = os.stat(path)
    except OSError as err:
        raise error(f"Could not read {_label(what)}{path}: {err.strerror or err}") from err
    _check_status(path, status.st_mode, status.st_size, what=what, max_bytes=max_bytes, error=error)
    return status.st_size


@contextlib.contextmanager
def open_user_file(
    path: str | Path, *, what: str = "", max_bytes: int | None = None, error: type[Exception] = WigwagError
) -> Iterator[BinaryIO]:
    """``path`` opened for reading in binary, once :func:`check_user_file` has passed it;
    closed on leaving the block. The opened file is checked again, so a path replaced by a
    pipe after the first check is refused too, without blocking."""
    path = Path(path)
    check_user_file(path, what=what, max_bytes=max_bytes, error=error)
    try:
        # Non-blocking: opening a FIFO would otherwise wait for a writer.
        descriptor = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except OSError as err:
        raise error(f"Could not read {_label(what)}{path}: {err.strerror or err}") from err
    with os.fdopen(descriptor, "rb") as handle:
        status = os.fstat(descriptor)
        _check_status(path, status.st_mode, status.st_size, what=what, max_bytes=max_bytes, error=error)
        if hasattr(os, "set_blocking"):
            os.set_blocking(descriptor, True)
        yield handle


def read_user_bytes(
    path: str | Path, *, what: str = "", max_bytes: int, error: type[Exception] = WigwagError
) -> bytes:
    """Every byte of ``path``, a regular file of at most ``max_bytes`` (see
    :func:`open_user_file`); ``error`` names the file otherwise, also when it grew past
    the limit while being read."""
    path = Path(path)
    with open_user_file(path, what=what, max_bytes=max_bytes, error=error) as handle:
        try:
            data = handle.read(max_bytes + 1)
        except OSError as err:
            raise error(f"Could not read {_label(what)}{path}: {err.strerror or err}") from err
    if len(data) > max_bytes:
        raise error(f"{path}: {_label(what)}file larger than the limit of {max_bytes} bytes")
    return data


def read_user_text(
    path: str | Path,
    *,
    what: str = "",
    max_bytes: int,
    error: type[Exception] = WigwagError,
) -> str:
    """The UTF-8 text of ``path`` (see :func:`read_user_bytes`), a byte-order mark dropped;
    a file that is not UTF-8 is an ``error`` naming the file, the line and the byte where
    decoding failed."""
    path = Path(path)
    raw = read_user_bytes(path, what=what, max_bytes=max_bytes, error=error)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise error(
            f"{path}:{line}: {_label(what)}file is not UTF-8 text (byte {err.start}: {err.reason}); "
            "save it as UTF-8"
        ) from err


def first_line(
    path: str | Path, *, what: str = "", max_bytes: int | None = None, error: type[Exception] = WigwagError
) -> str:
    """The first line of ``path`` (without its end of line; at most 1 MiB of it), to tell
    a file's format before reading it, with :func:`open_user_file`'s checks. Bytes that are
    not UTF-8 are replaced, not refused: the reader that follows says where they are."""
    with open_user_file(path, what=what, max_bytes=max_bytes, error=error) as handle:
        try:
            raw = handle.readline(_FIRST_LINE_BYTES)
        except OSError as err:
            raise error(f"Could not read {_label(what)}{path}: {err.strerror or err}") from err
    return raw.decode("utf-8-sig", errors="replace").rstrip("\r\n")
