"""A dry-run robot that records the commands it is given and never moves."""

from __future__ import annotations

import logging
import math
from collections import Counter, deque
from typing import Annotated, ClassVar

from wigwag.robots.base import Capabilities, Option, RobotState, register_robot
from wigwag.types import Command, NavigateTo, Publish, Stop, Task, Velocity

__all__ = ["LogRobot"]

logger = logging.getLogger(__name__)


@register_robot("log")
class LogRobot:
    """Records the latest ``history`` executed ``(t, command)`` in ``commands``, counts every
    one by type in ``counts``, and logs each at INFO.

    The pose stays at the origin; ``state`` reports the last commanded velocity (zero after
    Stop, a non-finite Velocity, or close) as if the robot obeyed instantly.
    """

    def describe(self) -> str:
        """For a run's summary: this robot only logs."""
        return "log robot (commands logged, nothing moves)"

    #: A dry run: nothing moves, nothing to connect to.
    capabilities: ClassVar[Capabilities] = Capabilities(simulated=True, builds_offline=True)

    def __init__(
        self,
        *,
        history: Annotated[
            int, Option("How many of the latest commands are kept in memory (all are logged).")
        ] = 10_000,
    ) -> None:
        self.name = "log"
        # Bounded: a dry run of days must not grow without end.
        self.commands: deque[tuple[float, Command]] = deque(maxlen=history)
        self.counts: Counter[str] = Counter()
        self._t = 0.0
        self._linear = self._angular = 0.0
        self._closed = False

    @property
    def state(self) -> RobotState:
        return RobotState(t=self._t, x=0.0, y=0.0, yaw=0.0, linear=self._linear, angular=self._angular)

    def cannot_execute(self, command: Command) -> str | None:
        """NavigateTo and Publish are only recorded: nothing drives or publishes."""
        if isinstance(command, NavigateTo | Publish):
            return "the log robot only records commands; use --robot sim --world warehouse, or --robot ros2"
        return None

    def execute(self, command: Command, t: float) -> Task | None:
        """Record ``command``; ignored (not recorded) once the robot is closed. Returns None."""
        self.update(t)
        if self._closed:
            logger.warning("log: robot is closed; ignoring %r at t=%.3f", command, t)
            return None
        logger.info("log: t=%.3f %r", t, command)
        self.commands.append((t, command))
        self.counts[type(command).__name__] += 1
        if isinstance(command, Velocity):
            if math.isfinite(command.linear) and math.isfinite(command.angular):
                self._linear, self._angular = command.linear, command.angular
            else:
                logger.warning("log: non-finite %r at t=%.3f; stopping instead", command, t)
                self._linear = self._angular = 0.0
        elif isinstance(command, Stop):
            self._linear = self._angular = 0.0
        return None

    def update(self, t: float) -> None:
        """Move the clock to ``t``; earlier or non-finite times are ignored."""
        if math.isfinite(t) and t > self._t:
            self._t = t

    def close(self, t: float) -> None:
        if self._closed:
            return
        self.update(t)
        self._linear = self._angular = 0.0
        self._closed = True
