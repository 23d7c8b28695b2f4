"""What an exploration run (:mod:`wigwag.scenarios.explore`) records: the pointing
requests, the goals and what came of them, the failures, and the whole run's result."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

from wigwag.control.explore import ExploreState, Pose
from wigwag.robots.sim import SimRobot
from wigwag.types import Command, TaskStatus, command_as_dict

__all__ = ["ExplorationResult", "Failure", "FailureKind", "GoalRecord", "PointingRequest", "SessionFrame"]

FailureKind = Literal[
    "unusable_pointing", "no_pointing", "pointing_timeout", "no_goal", "navigation_failed", "goal_timeout"
]


@dataclass(frozen=True)
class GoalRecord:
    """One goal the controller sent, and what came of it.

    ``number`` counts goals from 1; ``request`` is the pointing request it answered.
    ``direction`` and ``operator_xy`` are the pointing in the robot frame as the robot
    stood at that request, ``v_map`` and ``operator_map`` the same in the map frame,
    ``robot_pose`` (x, y, yaw) where the robot was when it chose this goal (a later leg
    along the same line, with ``max_legs`` > 1, is chosen from where the last one ended);
    ``goal`` (x, y), map frame; ``lam``, ``d_line``, ``d_robot`` and
    ``weight`` its terms in the pointing paper's equations 1–3 (docs/seeds.md);
    ``candidates`` the frontier goals there were and ``in_half_plane`` how many lay on the
    pointed side; ``reason`` the
    controller's sentence. ``status`` is the navigation's end (``active`` while it runs),
    ``ended`` when, ``outcome`` why it failed (else "").
    """

    number: int
    request: int
    t: float
    direction: tuple[float, float]
    operator_xy: tuple[float, float]
    robot_pose: Pose
    v_map: tuple[float, float]
    operator_map: tuple[float, float]
    goal: tuple[float, float]
    lam: float
    d_line: float
    d_robot: float
    weight: float
    candidates: int
    in_half_plane: int
    reason: str
    status: str = TaskStatus.ACTIVE.value
    ended: float | None = None
    outcome: str = ""

    def in_robot_frame(self) -> tuple[float, float]:
        """The goal in the robot frame at the time it was chosen."""
        x, y, yaw = self.robot_pose
        dx, dy = self.goal[0] - x, self.goal[1] - y
        c, s = math.cos(yaw), math.sin(yaw)
        return c * dx + s * dy, -s * dx + c * dy


@dataclass(frozen=True)
class Failure:
    """Something that did not go to plan: ``kind`` (unusable_pointing, no_pointing,
    pointing_timeout, no_goal, navigation_failed, goal_timeout), when, why, and the
    pointing request or goal number it belongs to."""

    t: float
    kind: FailureKind
    reason: str
    request: int | None = None
    goal: int | None = None


@dataclass(frozen=True)
class PointingRequest:
    """One time the robot asked for a direction, and what became of the answer.

    ``direction`` and ``operator_xy`` are the answer in the robot frame (None when the
    operator did not point), ``v_map`` the direction in the map frame, ``robot_pose`` where
    the robot stood; ``outcome`` is ``goal`` (then ``goal`` is its number),
    ``no_goal``, ``unusable_pointing`` or ``no_pointing``, and ``reason`` says why.
    """

    number: int
    t: float
    robot_pose: Pose
    direction: tuple[float, float] | None
    operator_xy: tuple[float, float] | None
    v_map: tuple[float, float] | None
    outcome: str = "pending"
    goal: int | None = None
    reason: str = ""


@dataclass(frozen=True)
class SessionFrame:
    """What ``on_frame`` sees after each step: the time, the controller's state and last
    reason, the robot (to render), the latest coverage sample, and the goals so far."""

    t: float
    state: ExploreState
    reason: str
    robot: SimRobot
    coverage: float
    goals: tuple[GoalRecord, ...]


@dataclass(frozen=True, eq=False)
class ExplorationResult:
    """The run: how much of the world became known and what it took.

    ``coverage`` holds (t, fraction) samples, fraction being the reachable true free cells
    the robot knows as free over all of them (``reachable_cells``); ``finished`` is True when
    the run ended because no frontier was left, and ``reason`` says in words why it ended.
    ``requests`` are the pointing requests in order, ``goals`` the goals sent; ``commands``
    are those sent to the robot with their times; ``trajectory`` the robot's (t, x, y, yaw)
    over the run.
    """

    world: str
    finished: bool
    reason: str
    start_time: float
    final_time: float
    distance: float
    reachable_cells: int
    coverage: tuple[tuple[float, float], ...]
    requests: tuple[PointingRequest, ...]
    goals: tuple[GoalRecord, ...]
    failures: tuple[Failure, ...]
    commands: tuple[tuple[float, Command], ...]
    trajectory: tuple[tuple[float, float, float, float], ...] = field(repr=False)

    @property
    def final_coverage(self) -> float:
        return self.coverage[-1][1] if self.coverage else 0.0

    @property
    def duration(self) -> float:
        return self.final_time - self.start_time

    @property
    def pointing_requests(self) -> int:
        return len(self.requests)

    def time_to_coverage(self, fraction: float) -> float | None:
        """Seconds from the start until coverage first reached ``fraction``, or None."""
        return next((t - self.start_time for t, c in self.coverage if c >= fraction), None)

    def as_dict(self, *, trajectory: bool = False) -> dict[str, Any]:
        """A JSON-able summary (plain floats, lists and strings); the trajectory only when
        asked, since it holds one row per step."""
        data: dict[str, Any] = {
            "world": self.world,
            "finished": self.finished,
            "reason": self.reason,
            "start_time": self.start_time,
            "final_time": self.final_time,
            "duration": self.duration,
            "distance": self.distance,
            "pointing_requests": self.pointing_requests,
            "reachable_cells": self.reachable_cells,
            "final_coverage": self.final_coverage,
            "coverage": [list(sample) for sample in self.coverage],
            "requests": [_plain(vars(request)) for request in self.requests],
            "goals": [_plain(vars(goal)) for goal in self.goals],
            "failures": [_plain(vars(failure)) for failure in self.failures],
            "commands": [{"t": t, **command_as_dict(command)} for t, command in self.commands],
        }
        if trajectory:
            data["trajectory"] = [list(row) for row in self.trajectory]
        return data


def _plain(values: dict[str, Any]) -> dict[str, Any]:
    return {key: list(value) if isinstance(value, tuple) else value for key, value in values.items()}
