"""The CLI's progress reporter: rich bars on stderr, one per open task (folds, then the
models of a fold, then epochs), each removed when its task is done.

Only the CLI imports this (and rich); the library reports through :mod:`wigwag.progress`.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from rich.console import Console

from wigwag.progress import NO_PROGRESS, ProgressReporter, reporting

if TYPE_CHECKING:
    from rich.progress import TaskID

__all__ = ["RichReporter", "terminal_progress"]

#: Seconds between two pushes of counts to the display: a per-frame ``advance`` costs a
#: clock read and an addition, never a redraw or string formatting.
_PUSH_EVERY = 0.1


@dataclass
class _Open:
    """A task being shown: its bar, the steps not yet pushed to it, the latest fields."""

    bar: TaskID
    steps: int = 0
    fields: dict[str, object] = field(default_factory=dict)


class RichReporter:
    """Draws the open tasks as rich progress bars on ``console`` (transient: they vanish
    when done, leaving the command's own output alone).

    ``advance`` only counts; the counts and fields reach the display at most every 0.1 s
    and when a task ends, so a loop of thousands of frames a second is not slowed.
    """

    def __init__(self, console: Console) -> None:
        # Imported here: a run whose stderr is not a terminal never draws a bar.
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self._progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TextColumn("{task.fields[info]}"),
            console=console,
            transient=True,
            refresh_per_second=4,
        )
        self._open: list[_Open] = []
        self._pushed = 0.0

    def start(self, task: str, total: int | None = None) -> None:
        self._open.append(_Open(self._progress.add_task(task, total=total, info="")))
        if len(self._open) == 1:
            self._progress.start()  # after the task is added: its first drawing shows it

    def advance(self, n: int = 1, **fields: object) -> None:
        if not self._open:
            return
        entry = self._open[-1]
        entry.steps += n
        if fields:
            entry.fields = fields
        now = time.perf_counter()
        if now - self._pushed >= _PUSH_EVERY:
            self._pushed = now
            self._push(entry)

    def done(self) -> None:
        if not self._open:
            return
        entry = self._open.pop()
        self._push(entry)
        self._progress.remove_task(entry.bar)
        if not self._open:
            self._progress.stop()

    def close(self) -> None:
        """End every open task (a block that raised leaves some open)."""
        while self._open:
            self.done()

    def _push(self, entry: _Open) -> None:
        info = "  ".join(f"{k} {v}" for k, v in entry.fields.items())
        self._progress.update(entry.bar, advance=entry.steps, info=info)
        entry.steps = 0


@contextmanager
def terminal_progress(console: Console, *, quiet: bool = False) -> Iterator[ProgressReporter]:
    """Report the progress of the block on ``console`` when it is a terminal and not
    ``quiet`` (``--json``); otherwise report nothing at all."""
    if quiet or not console.is_terminal:
        yield NO_PROGRESS
        return
    reporter = RichReporter(console)
    try:
        with reporting(reporter):
            yield reporter
    finally:
        reporter.close()
