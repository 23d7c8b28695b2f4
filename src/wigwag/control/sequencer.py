"""The controller that drives a robot through a gesture-sequence automaton (seed 001,
docs/seeds.md).

Where teleoperation maps each held gesture to a velocity, the sequencer feeds gesture
onsets to an :class:`~wigwag.control.automaton.Automaton`, sends the commands its
transitions produce, and watches the Tasks the robot returns for long actions: when one
ends, its result goes back to the automaton, which then accepts input again. Losing the
operator stops any motion the automaton started with ``velocity`` (navigation carries on:
the robot drives itself there) and exiting cancels the running task and stops the robot.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Any

from wigwag.control.automaton import Automaton, Step
from wigwag.control.macros import MacroRecorder
from wigwag.types import Cancel, Command, Event, Stop, Task, TaskStatus, Velocity

__all__ = ["Sequencer", "SequencerReport"]

logger = logging.getLogger(__name__)

_FINAL = (TaskStatus.SUCCEEDED, TaskStatus.FAILED, TaskStatus.CANCELLED)


@dataclass
class SequencerReport:
    """What the last :meth:`Sequencer.step` did, for the log and the overlay."""

    state: str
    accepted: str | None = None  # the symbol an input fired
    rejected: str | None = None  # why an input was refused
    results: list[dict[str, Any]] = field(default_factory=list)  # tasks that ended
    notes: list[str] = field(default_factory=list)
    #: The action the automaton waits for after the step (its label), or None. Not in
    #: ``as_dict``: the log's lines stay as they were; the run summary reports it.
    pending: str | None = None

    def as_dict(self) -> dict[str, Any]:
        line: dict[str, Any] = {"state": self.state}
        if self.accepted is not None:
            line["accepted"] = self.accepted
        if self.rejected is not None:
            line["rejected"] = self.rejected
        if self.results:
            line["results"] = self.results
        if self.notes:
            line["notes"] = self.notes
        return line


class Sequencer:
    """Automaton in, commands out, with the robot's Tasks watched in between.

    Same surface as :class:`~wigwag.control.teleop.TeleopController` (the
    :class:`~wigwag.stages.Controller` protocol: ``step``, ``close``, ``started``, ``reset``,
    ``report``); :meth:`started` is where the Tasks of long actions come in.
    ``recorder`` (optional) collects accepted symbols, for ``wigwag macro record``.
    """

    def __init__(self, automaton: Automaton, *, recorder: MacroRecorder | None = None) -> None:
        self.automaton = automaton
        self.recorder = recorder
        self._task: Task | None = None
        self._task_label = ""
        self._moving = False
        self.report = SequencerReport(state=automaton.state.current)

    @property
    def state(self) -> str:
        return self.automaton.state.current

    def started(self, command: Command, task: Task | None) -> None:
        """The robot took ``command`` and returned ``task`` (None for instant commands)."""
        if task is None:
            return
        if self.automaton.state.pending is None:
            # Only tasks the automaton waits for are tracked; anything else is fire-and-forget.
            return
        self._task = task
        self._task_label = self.automaton.state.pending.label

    def reset(self) -> None:
        """Nothing to reset after a stall stop: the automaton's state and any task it waits
        for stand, so a navigation's result still reaches the automaton."""

    def step(self, event: Event | None, t: float, *, operator_present: bool = True) -> list[Command]:
        """Advance by one frame: report ended tasks, then feed the event (if any)."""
        self.report = SequencerReport(state=self.state)
        commands: list[Command] = []
        if self._task is not None and self._task.status in _FINAL:
            commands += self._resolve(self._task, t)
        elif self._task is None and self.automaton.state.pending is not None:
            # An action the robot gave no Task for (e.g. an unsupported topic) is done at once.
            commands += self._apply(self.automaton.resolve(TaskStatus.SUCCEEDED, t))
        if not operator_present and self._moving:
            self._moving = False
            commands.append(Stop())
            self.report.notes.append("operator lost: stopping")
        if event is not None:
            commands += self._apply(self.automaton.feed(event, t))
        self.report.state = self.state
        pending = self.automaton.state.pending
        self.report.pending = None if pending is None else pending.label
        return commands

    def close(self) -> list[Command]:
        """Cancel what runs and stop: wigwag is exiting."""
        commands: list[Command] = []
        if self._task is not None and self._task.status not in _FINAL:
            commands.append(Cancel())
        self._task = None
        commands.append(Stop())
        return commands

    def _resolve(self, task: Task, t: float) -> list[Command]:
        status = task.status
        reason = str(task.reason or "")
        result: dict[str, Any] = {"task": self._task_label, "status": status.value}
        if reason:
            result["reason"] = reason
        self.report.results.append(result)
        logger.info("%s %s%s", self._task_label, status.value, f": {reason}" if reason else "")
        self._task = None
        return self._apply(self.automaton.resolve(status, t))

    def _apply(self, step: Step) -> list[Command]:
        if step.ignored:
            return []
        if step.accepted:
            if step.symbol is not None:
                self.report.accepted = step.symbol
            if self.recorder is not None:
                self.recorder.add(step)
        elif step.reason:
            self.report.rejected = step.reason
            logger.info("refused %s: %s", step.symbol, step.reason)
        if step.note:
            self.report.notes.append(step.note)
        for command in step.commands:
            if isinstance(command, Velocity):
                self._moving = command.linear != 0 or command.angular != 0
            elif isinstance(command, Stop | Cancel):
                self._moving = False
        return list(step.commands)
