"""Direct teleoperation: each gesture name maps to a velocity, with limits and a deadman.

A profile is YAML, one per gesture set, in the spirit of teleop_twist_joy's per-device
files::

    deadman_timeout: 0.5
    limits: {max_linear: 0.5, max_angular: 1.2, max_linear_accel: 0.8, max_angular_accel: 2.5}
    mappings:
      forward: {linear: 0.3}
      left: {angular: 0.8}
      stop: stop

Safety rules, all in :meth:`TeleopController.step`:

- ``stop`` pre-empts everything and is sent at once, not ramped;
- when the operator is lost, or no mapped gesture arrives for ``deadman_timeout`` seconds,
  exactly one zero command is sent, then nothing until a gesture comes back;
- velocities are clamped to the limits and ramped within the accelerations;
- :meth:`TeleopController.close` always ends with a zero command.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from wigwag.config import load_model
from wigwag.filter import FilterConfig
from wigwag.types import Command, Event, Stop, Task, Velocity

__all__ = ["Motion", "TeleopController", "TeleopLimits", "TeleopProfile"]

# Time step assumed for the very first command, before two frames give a real one.
_FIRST_STEP = 0.1


class Motion(BaseModel):
    model_config = ConfigDict(extra="forbid")

    linear: float = Field(default=0.0, allow_inf_nan=False, description="m/s, forward positive.")
    angular: float = Field(default=0.0, allow_inf_nan=False, description="rad/s, counter-clockwise positive.")


class TeleopLimits(BaseModel):
    model_config = ConfigDict(extra="forbid")

    max_linear: float = Field(default=0.5, gt=0.0, allow_inf_nan=False)
    max_angular: float = Field(default=1.2, gt=0.0, allow_inf_nan=False)
    max_linear_accel: float = Field(default=0.8, gt=0.0, allow_inf_nan=False)
    max_angular_accel: float = Field(default=2.5, gt=0.0, allow_inf_nan=False)


class TeleopProfile(BaseModel):
    """A teleop profile file."""

    model_config = ConfigDict(extra="forbid")

    description: str | None = None
    deadman_timeout: float = Field(default=0.5, gt=0.0, allow_inf_nan=False)
    limits: TeleopLimits = Field(default_factory=TeleopLimits)
    filter: FilterConfig = Field(default_factory=FilterConfig, description="How stable a gesture must be.")
    mappings: dict[str, Motion | Literal["stop"]] = Field(min_length=1)

    @classmethod
    def load(cls, path: str | Path) -> TeleopProfile:
        return load_model(cls, Path(path))


def _approach(current: float, target: float, max_step: float) -> float:
    return current + max(-max_step, min(max_step, target - current))


def _clamp(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))


class TeleopController:
    """Turns stable events into velocity commands; call :meth:`step` once per frame."""

    def __init__(self, profile: TeleopProfile) -> None:
        self.profile = profile
        self.linear = 0.0
        self.angular = 0.0
        self.stopped = True
        self._last_t: float | None = None
        self._last_valid_t = -math.inf

    @property
    def report(self) -> None:
        """Teleop has no state worth reporting (an automaton's controller has)."""
        return None

    def started(self, command: Command, task: Task | None) -> None:
        """Nothing to watch: teleop's commands are instant."""

    def reset(self) -> None:
        """Start again from rest (the robot was stopped behind the controller's back)."""
        self.linear = self.angular = 0.0
        self.stopped = True
        self._last_t = None
        self._last_valid_t = -math.inf

    def _stop(self) -> list[Command]:
        self.linear = self.angular = 0.0
        if self.stopped:
            return []
        self.stopped = True
        return [Stop()]

    def step(self, event: Event | None, t: float, *, operator_present: bool = True) -> list[Command]:
        """Commands for this frame; ``operator_present=False`` stops at once."""
        dt = _FIRST_STEP if self._last_t is None else max(0.0, t - self._last_t)
        self._last_t = t
        if not operator_present:
            return self._stop()
        mapping = self.profile.mappings.get(event.name) if event is not None else None
        if mapping == "stop":
            self._last_valid_t = t
            return self._stop()
        if not isinstance(mapping, Motion):
            if self.stopped or t - self._last_valid_t >= self.profile.deadman_timeout:
                return self._stop()
            # A brief gap (a blink of the estimator) keeps the current motion alive.
            return [Velocity(self.linear, self.angular)]
        self._last_valid_t = t
        limits = self.profile.limits
        self.linear = _approach(
            self.linear, _clamp(mapping.linear, limits.max_linear), limits.max_linear_accel * dt
        )
        self.angular = _approach(
            self.angular, _clamp(mapping.angular, limits.max_angular), limits.max_angular_accel * dt
        )
        self.stopped = False
        return [Velocity(self.linear, self.angular)]

    def close(self) -> list[Command]:
        """The final command on exit: always one zero command."""
        self.linear = self.angular = 0.0
        self.stopped = True
        return [Stop()]
