"""Compiled kernels (numba), loaded only when a kernel is first needed.

The hot loops that are wigwag's own work (the angle-template rule, the HMM forward pass,
A* on the occupancy grid) are written once as plain Python loops in the module that uses
them and compiled here with ``numba.njit(cache=True)``. The numpy or Python code next to
each is the reference: it runs instead when the JIT is off, and tests check that both agree.

- ``WIGWAG_NO_JIT=1`` (read at import) or :func:`disabled` turn compilation off: every
  caller then takes its reference path, and numba is never imported.
- numba is imported on the first :meth:`Kernel.compiled`, never when a wigwag package is
  imported: it takes about half a second.
- Compiled code is cached on disk, so a second process loads it instead of compiling. The
  cache goes to ``NUMBA_CACHE_DIR`` when the user set it, else to
  ``$XDG_CACHE_HOME/wigwag/numba`` (``~/.cache/wigwag/numba``): an installed package's own
  folder may not be writable.
- Per-frame calls stay out of numba: the template rule, the arm angles and the hand-shape
  features take a scalar path (the ``math`` module over Python floats) for fewer than
  :data:`BATCH_ROWS` rows, so a live run of the pose or hands path never imports numba,
  whose LLVM library alone adds about 110 MB to a process. Only batches (datasets,
  evaluation) run those kernels compiled.
- Warm-up: stages that use a kernel on a live run (the HMM forward pass, A*) have a
  ``warm_up()`` method that runs it once on a tiny input; :func:`warm_up` calls them while
  a pipeline is built, so compiling (or loading from the cache) never lands in the first
  frames of a live run.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from wigwag.errors import WigwagError

__all__ = ["BATCH_ROWS", "ENABLED", "Kernel", "cache_dir", "disabled", "warm_up"]

logger = logging.getLogger(__name__)

#: Whether kernels are compiled; callers read it on every call, so a test can flip it.
ENABLED: bool = os.environ.get("WIGWAG_NO_JIT", "").strip().lower() in ("", "0", "false", "no")

#: Calls with at least this many rows run a per-row kernel compiled (or, JIT off, as numpy);
#: fewer rows take the scalar Python path. Numba wins from a few rows on once loaded, but
#: loading it costs ~110 MB and half a second: worth it for a dataset, not for the one or
#: two skeletons of a live frame (benchmarks/bench_templates.py measures the crossover).
BATCH_ROWS: int = 32


def cache_dir() -> Path:
    """Where compiled kernels are cached: ``NUMBA_CACHE_DIR`` if set, else
    ``$XDG_CACHE_HOME/wigwag/numba`` (``~/.cache/wigwag/numba`` by default)."""
    chosen = os.environ.get("NUMBA_CACHE_DIR")
    if chosen:
        return Path(chosen)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "wigwag" / "numba"


_numba: Any = None


def _import_numba() -> Any:
    global _numba
    if _numba is None:
        # numba reads NUMBA_CACHE_DIR once, when it is imported; a user's own value wins.
        os.environ.setdefault("NUMBA_CACHE_DIR", str(cache_dir()))
        started = time.perf_counter()
        try:
            import numba
        except ImportError as err:
            raise WigwagError(
                f"wigwag's compiled kernels need numba, which did not import ({err}): "
                "install it (pip install numba) or set WIGWAG_NO_JIT=1 to run the numpy code instead"
            ) from err
        _numba = numba
        logger.debug("numba %s imported in %.2f s", numba.__version__, time.perf_counter() - started)
    return _numba


class Kernel:
    """A plain Python function compiled by numba on first use (``nopython``, cached on disk).

    ``compiled`` is the numba dispatcher; it compiles one specialisation per argument
    types, so a caller passes the same dtypes and layouts (C-contiguous arrays) every time.
    """

    def __init__(self, function: Callable[..., Any]) -> None:
        self.function = function
        self._dispatcher: Any = None

    @property
    def compiled(self) -> Any:
        if self._dispatcher is None:
            numba = _import_numba()
            self._dispatcher = numba.njit(cache=True, nogil=True)(self.function)
        return self._dispatcher

    @property
    def signatures(self) -> list[Any]:
        """The argument types compiled (or loaded from the cache) so far; empty before use."""
        return [] if self._dispatcher is None else list(self._dispatcher.signatures)


@contextmanager
def disabled() -> Iterator[None]:
    """Run the reference (numpy / Python) paths inside the block."""
    global ENABLED
    before = ENABLED
    ENABLED = False
    try:
        yield
    finally:
        ENABLED = before


def warm_up(*stages: object) -> None:
    """Compile (or load from the cache) the kernels these stages will use, by calling each
    one's ``warm_up()`` if it has one. Does nothing when the JIT is off."""
    if not ENABLED:
        return
    started = time.perf_counter()
    for stage in stages:
        method = getattr(stage, "warm_up", None)
        if callable(method):
            method()
    logger.debug("kernels warmed up in %.3f s", time.perf_counter() - started)
