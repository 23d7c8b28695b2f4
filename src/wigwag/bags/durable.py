"""Files written so that a kill or a power cut leaves them whole or not there at all.

Shared by the MCAP writer (:mod:`wigwag.bags.mcap_writer`), which creates its file through
:func:`create_exclusive` and adds to it with :func:`write_at`, and the bag folder
(:mod:`wigwag.bags.bagdir`), which replaces ``metadata.yaml`` and then fsyncs the folder.
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path

__all__ = ["create_exclusive", "fsync_directory", "write_at"]


def write_at(descriptor: int, data: bytes, offset: int) -> None:
    """All of ``data`` at ``offset`` (a short write is continued, as for a full disk)."""
    view = memoryview(data)
    while view:
        if hasattr(os, "pwrite"):
            written = os.pwrite(descriptor, view, offset)
        else:  # Windows: only the recording thread and the lock-holding background one write
            os.lseek(descriptor, offset, os.SEEK_SET)
            written = os.write(descriptor, view)
        view = view[written:]
        offset += written


def create_exclusive(path: Path, start: bytes) -> int:
    """A new file ``path`` holding ``start`` (the MCAP writer's magic, header and open end),
    as a descriptor open for writing. Written under a temporary name and then linked to ``path``, so that
    ``path`` never exists empty or half written; FileExistsError when it exists."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0) | getattr(os, "O_CLOEXEC", 0)
    partial = path.with_name(f".{path.name}.{secrets.token_hex(4)}.partial")
    descriptor = os.open(partial, flags, 0o666)
    try:
        write_at(descriptor, start, 0)
        # The file and its directory entry on disk, so that even a power cut leaves a file.
        os.fsync(descriptor)
        linked = _hard_link(partial, path)
    except BaseException:
        os.close(descriptor)
        raise
    finally:
        partial.unlink(missing_ok=True)
    if not linked:  # a file system without hard links: a plain exclusive create
        os.close(descriptor)
        descriptor = os.open(path, flags, 0o666)
        try:
            write_at(descriptor, start, 0)
            os.fsync(descriptor)
        except BaseException:
            os.close(descriptor)
            raise
    fsync_directory(path.parent)
    return descriptor


def _hard_link(source: Path, target: Path) -> bool:
    """Whether ``target`` was made a second name of ``source``; False where the file system
    has no hard links. FileExistsError when ``target`` exists."""
    try:
        os.link(source, target)
    except FileExistsError:
        raise
    except OSError:
        return False
    return True


def fsync_directory(path: Path) -> None:
    """fsync a directory, so that a file just created or renamed in it survives a power cut."""
    try:
        descriptor = os.open(path, os.O_RDONLY)
    except OSError:
        return  # not every platform opens directories; the file's own fsync still happened
    try:
        os.fsync(descriptor)
    except OSError:
        pass
    finally:
        os.close(descriptor)
