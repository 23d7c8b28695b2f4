"""Output files: check, before any work, that a file a command will write can be written."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from wigwag.errors import WigwagError

__all__ = ["prepare_output"]


def prepare_output(path: str | os.PathLike[str], *, what: str = "file") -> Path:
    """Make sure a file can be written at ``path``: create its missing parent folders and
    check that the file can be created (or, if it exists, overwritten). Nothing is written
    to ``path`` itself, so a run that fails later leaves an existing file alone.

    Returns the path; raises :class:`WigwagError` naming ``what`` and the path when it cannot
    be written (a file where a folder should be, a folder at ``path``, no permission)."""
    out = Path(path)
    problem: str | None = None
    if out.is_dir():
        problem = "it is a folder"
    else:
        blocking = next((p for p in out.parents if p.exists() and not p.is_dir()), None)
        if blocking is not None:
            problem = f"{blocking} is a file, not a folder"
    if problem is None:
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
            if out.exists():
                if not os.access(out, os.W_OK):
                    problem = "no permission to overwrite it"
            else:
                # Creating a file is the only reliable test (ACLs, read-only mounts).
                with tempfile.NamedTemporaryFile(dir=out.parent, prefix=".wigwag-probe-"):
                    pass
        except OSError as err:
            problem = err.strerror or str(err)
    if problem is not None:
        raise WigwagError(f"Could not write {what} {out}: {problem}")
    return out
