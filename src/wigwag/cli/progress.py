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
    """A task being shown: its bar, the steps not yet pushed to it, the latest fields, and
    when it was last pushed (0: push at the next advance)."""

    bar: TaskID
    steps: int = 0
    fields: dict[str, object] = field(default_factory=dict)
    pushed: float = 0.0


class RichReporter:
    """Draws the open tasks as rich progress bars on ``console`` (transient: they vanish
    when done, leaving the command's own output alone).

    ``advance`` only counts; a task's counts and fields reach the display at most every
    0.1 s and when it ends, so a loop of thousands of frames a second is not slowed. A task
    whose inner task has just ended is pushed at its next advance, and its steps not yet
    shown are pushed when an inner task starts: outer tasks advance once per inner task,
    and one clock shared by all of them had kept an outer count at 0 while its inner
    tasks pushed. Each bar's spinner and clock move while a long inner step reports nothing.
    """

    def __init__(self, console: Console) -> None:
        # Imported here: a run whose stderr is not a terminal never draws a bar.
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            SpinnerColumn,
            TextColumn,
            TimeElapsedColumn,
        )

        self._progress = Progress(
            SpinnerColumn(),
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

    def start(self, task: str, total: int | None = None) -> None:
        if self._open:
            self._push(self._open[-1])  # what the outer task has done shows while this one runs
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
        if now - entry.pushed >= _PUSH_EVERY:
            entry.pushed = now
            self._push(entry)

    def done(self) -> None:
        if not self._open:
            return
        entry = self._open.pop()
        self._push(entry)
        self._progress.remove_task(entry.bar)
        if self._open:
            self._open[-1].pushed = 0.0  # the outer task's advance for this one shows at once
        else:
            self._progress.stop()

    def shown(self) -> dict[str, tuple[float, float | None]]:
        """What the bars show now: each open task's steps done and total, by name."""
        tasks = {task.id: task for task in self._progress.tasks}
        return {
            tasks[entry.bar].description: (tasks[entry.bar].completed, tasks[entry.bar].total)
            for entry in self._open
        }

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
