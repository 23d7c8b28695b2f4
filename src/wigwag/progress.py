"""Progress of long work (training, evaluation, spotting, runs on files), reported without
knowing who shows it.

Library code opens a task and advances it; whoever runs the library installs a reporter
for a block of work (:func:`reporting`), and the CLI's reporter draws rich bars on a
terminal. Without one, every call goes to a no-op reporter: a library user sees nothing and
pays one function call per step. Tasks nest (folds, then the models of a fold, then
epochs): ``start`` opens a task inside the current one, ``done`` closes the innermost.

The reporter lives in a context variable rather than in every function's parameters, so
scikit-learn style ``fit(X, y)`` keeps its signature and a deep loop (an MLP's epochs)
reports without its callers passing anything down::

    with task("epochs", total=epochs) as bar:
        for _ in range(epochs):
            ...
            bar.advance(loss=round(loss, 4))
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import Protocol, TypeVar

__all__ = [
    "NO_PROGRESS",
    "ProgressReporter",
    "RecordingReporter",
    "is_reporting",
    "reporter",
    "reporting",
    "task",
    "track",
]

_T = TypeVar("_T")


class ProgressReporter(Protocol):
    """Receives the progress of nested tasks.

    ``start`` opens a task (``total`` steps, None when not known) inside the open one;
    ``advance`` moves the innermost open task on by ``n`` steps, ``fields`` being what to
    show beside it (``fps=24.8``, ``events=3``); ``done`` closes the innermost task. Calls
    come from the thread doing the work; an implementation must be cheap, since ``advance``
    may come once per frame.
    """

    def start(self, task: str, total: int | None = None) -> None: ...

    def advance(self, n: int = 1, **fields: object) -> None: ...

    def done(self) -> None: ...


class _Silent:
    """The reporter when nobody listens."""

    def start(self, task: str, total: int | None = None) -> None:
        pass

    def advance(self, n: int = 1, **fields: object) -> None:
        pass

    def done(self) -> None:
        pass


#: The reporter that reports nothing (the default).
NO_PROGRESS: ProgressReporter = _Silent()

_current: ContextVar[ProgressReporter] = ContextVar("wigwag_progress", default=NO_PROGRESS)


def reporter() -> ProgressReporter:
    """The reporter installed for the work in progress (:data:`NO_PROGRESS` if none)."""
    return _current.get()


def is_reporting() -> bool:
    """Whether a reporter other than the silent one is installed: for loops that would do
    extra work (formatting a field) only to report it."""
    return _current.get() is not NO_PROGRESS


@contextmanager
def reporting(to: ProgressReporter) -> Iterator[ProgressReporter]:
    """Send the progress of the work done inside the block to ``to``."""
    token = _current.set(to)
    try:
        yield to
    finally:
        _current.reset(token)


@contextmanager
def task(name: str, total: int | None = None) -> Iterator[ProgressReporter]:
    """Open a task on the installed reporter for the block, closed however the block ends;
    the block advances it through the reporter it is given."""
    current = _current.get()
    current.start(name, total)
    try:
        yield current
    finally:
        current.done()


def track(items: Iterable[_T], name: str, total: int | None = None) -> Iterator[_T]:
    """Yield ``items``, advancing a task named ``name`` after each one; ``total`` defaults
    to ``len(items)`` when it has one."""
    if total is None and hasattr(items, "__len__"):
        total = len(items)  # type: ignore[arg-type]
    with task(name, total) as bar:
        for item in items:
            yield item
            bar.advance()


class RecordingReporter:
    """A reporter that keeps every call, for tests and for checking what a loop reports.

    ``calls`` holds ``("start", task, total)``, ``("advance", n, fields)`` and
    ``("done",)`` tuples in order; ``completed`` maps each task name to the steps it was
    advanced (summed over every time it ran) and ``totals`` to the totals it was started with.
    """

    def __init__(self) -> None:
        self.calls: list[tuple[object, ...]] = []
        self.completed: dict[str, int] = {}
        self.totals: dict[str, list[int | None]] = {}
        self._open: list[str] = []

    def start(self, task: str, total: int | None = None) -> None:
        self.calls.append(("start", task, total))
        self.totals.setdefault(task, []).append(total)
        self.completed.setdefault(task, 0)
        self._open.append(task)

    def advance(self, n: int = 1, **fields: object) -> None:
        self.calls.append(("advance", n, fields))
        if self._open:
            self.completed[self._open[-1]] += n

    def done(self) -> None:
        self.calls.append(("done",))
        if self._open:
            self._open.pop()

    @property
    def open_tasks(self) -> list[str]:
        """Tasks started and not yet done (empty once every block has closed)."""
        return list(self._open)
