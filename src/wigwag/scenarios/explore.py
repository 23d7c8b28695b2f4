"""Seed 003's demo run in the simulator: an operator points, the robot explores that way,
arrives, asks again, until no frontier is left.

:func:`run_exploration` drives an :class:`~wigwag.control.explore.ExploreController` and a
:class:`~wigwag.robots.sim.SimRobot` in a world the robot does not know
(``known: false``, e.g. ``explore_rooms``) in simulated time, one step of ``dt`` seconds
at a time: no clock is read, so the same operator gives the same goals and trajectory.
Each step the robot advances (its laser reveals ``world.known``), the controller sees the
operator, the pointing gesture, the navigation's status and the map, and the commands it
returns (``NavigateTo``, ``Cancel``, ``Stop``) go to the robot.

The operator is simulated. They come into view ``operator_delay`` seconds after the robot
starts waiting and point ``pointing_delay`` seconds later; while the robot explores they
are out of view (so they never interrupt it). What they point is one of

- a script: any iterable of directions, read one per request ("left", "right", "ahead",
  "back", an angle in radians counter-clockwise from the robot's forward axis, a vector
  (vx, vy), a :class:`~wigwag.control.explore.PointingDirection` or a
  :class:`~wigwag.features.pointing.RobotPointing`, or None for "does not point"); the
  session ends when it runs out (``itertools.cycle`` makes an endless one);
- a policy: a function ``(known_grid, robot_pose) -> direction`` asked at each request,
  e.g. :func:`operator_pointing_at_largest_unexplored`, a person who knows the building.

Every direction is in the robot frame (REP 103: x forward, y left), as
:func:`~wigwag.features.pointing.pointing_in_robot_frame` gives it; directions without an
operator position get ``SessionConfig.operator_xy`` (by default 1.5 m in front of the
robot, facing it). :func:`pointing_from_skeleton` builds one from a recognised body or
hand, so recorded poses can feed the same loop.

The map the controller chooses goals on (:func:`exploration_view`) is the robot's
``known`` grid made into the seed's obstacle map, whose "inflated obstacles" keep the robot
away from walls: free cells where the robot's body does not fit (within ``robot_radius`` of
a known wall) count as occupied. Without that, the frontier cells the laser leaves along
walls it sees at a grazing angle become goals the robot cannot stand on, and the same
failing goal is chosen again and again. The cells within ``exhausted_radius`` of goals
already reached or given up (failed, timed out) count as occupied too, so a frontier the
laser cannot clear from where the robot stood is not offered forever.

The session ends when that map has no frontier left (``finished``; when frontiers remain
only where goals were given up, the reason says so and ``finished`` is False), when the
script runs out, after ``max_requests`` pointing requests, or at ``max_time``. Coverage is
the share of the true free cells connected to the start (:func:`reachable_free`) that the
robot knows as free.
"""

from __future__ import annotations

import difflib
import logging
import math
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field
from scipy import ndimage

from wigwag import progress
from wigwag.control.explore import (
    ExploreConfig,
    ExploreController,
    ExploreInputs,
    ExploreState,
    GoalChoice,
    PointingDirection,
    frontier_goals,
    robot_point_to_map,
    robot_vector_to_map,
)
from wigwag.features.pointing import (
    CameraMount,
    RobotPointing,
    Source,
    arm_pointing_ray,
    body_image_x,
    detect_arm_pointing,
    detect_hand_pointing,
    hand_pointing_ray,
    pointing_in_robot_frame,
)
from wigwag.robots.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from wigwag.robots.sim import SimRobot
from wigwag.robots.sim_tasks import NavigationTask
from wigwag.robots.world import World
from wigwag.skeletons import MP_HAND21
from wigwag.types import Command, NavigateTo, Skeleton, TaskStatus, command_as_dict

__all__ = [
    "DIRECTION_NAMES",
    "Direction",
    "ExplorationResult",
    "Failure",
    "GoalRecord",
    "OperatorPolicy",
    "PointingRequest",
    "SessionConfig",
    "SessionFrame",
    "as_pointing",
    "exploration_view",
    "operator_pointing_at_largest_unexplored",
    "pointing_from_skeleton",
    "reachable_free",
    "run_exploration",
]

logger = logging.getLogger(__name__)

Pose = tuple[float, float, float]

#: Named directions in the robot frame (x forward, y left).
DIRECTION_NAMES: dict[str, tuple[float, float]] = {
    "ahead": (1.0, 0.0),
    "forward": (1.0, 0.0),
    "left": (0.0, 1.0),
    "right": (0.0, -1.0),
    "back": (-1.0, 0.0),
    "behind": (-1.0, 0.0),
}

#: One pointing as an operator gives it (see the module docstring); None: no pointing.
Direction = str | float | tuple[float, float] | np.ndarray | PointingDirection | RobotPointing | None

#: A simulated operator asked at each request: (robot's known map, robot pose) → direction.
OperatorPolicy = Callable[[OccupancyGrid, Pose], Direction]

FailureKind = Literal[
    "unusable_pointing", "no_pointing", "pointing_timeout", "no_goal", "navigation_failed", "goal_timeout"
]


class SessionConfig(BaseModel):
    """The simulated operator's timing and the session's own bookkeeping."""

    model_config = ConfigDict(extra="forbid")

    operator_delay: float = Field(
        default=1.0, ge=0.0, description="Seconds from waiting until an operator comes into view."
    )
    pointing_delay: float = Field(
        default=1.0, ge=0.0, description="Seconds from being seen (or a rejected gesture) to pointing."
    )
    operator_xy: tuple[float, float] = Field(
        default=(1.5, 0.0), description="Operator's position, robot frame, for directions without one."
    )
    exhausted_radius: float = Field(
        default=0.5, ge=0.0, description="Metres around a reached or failed goal no longer offered."
    )
    coverage_every: float = Field(default=1.0, gt=0.0, description="Seconds between coverage samples.")


# --- directions ------------------------------------------------------------------------


def as_pointing(
    direction: Direction, *, operator_xy: tuple[float, float], since: float
) -> PointingDirection | None:
    """A direction as the operator gives it, as the controller takes it; None for None.

    ``since`` becomes the gesture's start, so each request is one new gesture (a given
    PointingDirection keeps its own vector and operator). Non-finite values are passed on
    as they are (the controller rejects them: "a controller never emits a command from
    NaN"); an unknown name raises ValueError with the nearest known one.
    """
    if direction is None:
        return None
    operator = np.asarray(operator_xy, dtype=float)
    if isinstance(direction, PointingDirection):
        return PointingDirection(direction.v, direction.operator_xy, since)
    if isinstance(direction, RobotPointing):
        return PointingDirection(np.asarray(direction.v, dtype=float), direction.operator_xy, since)
    if isinstance(direction, str):
        key = direction.strip().lower()
        if key not in DIRECTION_NAMES:
            hint = difflib.get_close_matches(key, DIRECTION_NAMES, n=1)
            known = ", ".join(DIRECTION_NAMES)
            did_you_mean = f"; did you mean {hint[0]!r}?" if hint else ""
            raise ValueError(f"unknown pointing direction {direction!r} (known: {known}){did_you_mean}")
        return PointingDirection(np.array(DIRECTION_NAMES[key]), operator, since)
    if isinstance(direction, int | float):
        angle = float(direction)
        return PointingDirection(np.array([math.cos(angle), math.sin(angle)]), operator, since)
    v = np.asarray(direction, dtype=float)
    if v.shape != (2,):
        raise ValueError(f"a pointing vector is (vx, vy) in the robot frame, got shape {v.shape}")
    return PointingDirection(v, operator, since)


def pointing_from_skeleton(
    skeleton: Skeleton,
    *,
    t: float | None = None,
    mount: CameraMount | None = None,
    operator_distance: float = 1.5,
    source: Source = "auto",
    min_confidence: float = 0.5,
) -> PointingDirection | None:
    """The pointing direction a recognised pose gives the session, robot frame; None when
    the pose is not a pointing one or its ray cannot be read.

    A body (any layout with shoulders, elbows and wrists) points with the arm
    :func:`~wigwag.features.pointing.detect_arm_pointing` finds, shoulder → wrist; an
    MP_HAND21 hand points wrist → hand centre when
    :func:`~wigwag.features.pointing.detect_hand_pointing` says so. The ray goes through
    ``mount`` into the robot frame (:func:`~wigwag.features.pointing.pointing_in_robot_frame`)
    with the operator ``operator_distance`` metres away at the body's image column. ``t``
    is when the gesture began (``since``).
    """
    if skeleton.layout == MP_HAND21:
        if not detect_hand_pointing(skeleton, min_confidence=min_confidence).is_pointing:
            return None
        ray = hand_pointing_ray(skeleton, source=source)
    else:
        detection = detect_arm_pointing(skeleton, source=source, min_confidence=min_confidence)
        if not detection.is_pointing or detection.side is None:
            return None
        ray = arm_pointing_ray(skeleton, detection.side, source=source)
    if ray is None:
        return None
    pointing = pointing_in_robot_frame(
        ray, mount, operator_distance=operator_distance, operator_image_x=body_image_x(skeleton)
    )
    if pointing is None:
        return None
    return PointingDirection(pointing.v, pointing.operator_xy, t)


# --- maps ------------------------------------------------------------------------------


def reachable_free(world: World) -> np.ndarray:
    """The true free cells (rows, cols) joined to the robot's start by free cells sharing a
    side: what exploring can find, the denominator of coverage."""
    free = world.grid.data == FREE
    labels, _ = ndimage.label(free)
    row, col = world.grid.to_cell(world.start[0], world.start[1])
    mask: np.ndarray = labels == labels[row, col]
    return mask


def exploration_view(
    world: World, exhausted: Iterable[tuple[float, float]] = (), *, radius: float = 0.5
) -> OccupancyGrid:
    """The map goals are chosen on: ``world.known`` with the free cells the robot cannot
    stand on (within its radius of a known wall) and the cells within ``radius`` metres
    of each ``exhausted`` point made OCCUPIED; unknown cells stay unknown."""
    data = world.known.data.copy()
    blocked = world.blocked(unknown_is_free=True)
    data[(data == FREE) & blocked] = OCCUPIED
    points = list(exhausted)
    if points and radius > 0:
        rows, cols = data.shape
        res = world.grid.resolution
        reach = math.ceil(radius / res)
        for x, y in points:
            row, col = world.grid.to_cell(x, y)
            r0, r1 = max(0, row - reach), min(rows, row + reach + 1)
            c0, c1 = max(0, col - reach), min(cols, col + reach + 1)
            if r0 >= r1 or c0 >= c1:
                continue
            rr, cc = np.mgrid[r0:r1, c0:c1]
            xs, ys = world.grid.to_world(rr, cc)
            window = data[r0:r1, c0:c1]
            window[(np.hypot(xs - x, ys - y) <= radius) & (window == FREE)] = OCCUPIED
    return world.known.with_data(data)


def operator_pointing_at_largest_unexplored(world: World) -> OperatorPolicy:
    """A simulated person who knows the building: they point from the robot towards the
    middle (the cell nearest the mean) of the largest region of floor the robot has not
    seen yet, in the robot frame. A stand-in for a human in tests and benchmarks, not a
    planner: it reads the true map, which the robot never does. Points nowhere (None)
    when everything reachable is known."""
    reachable = reachable_free(world)

    def policy(known: OccupancyGrid, pose: Pose) -> Direction:
        unseen = reachable & (known.data == UNKNOWN)
        labels, count = ndimage.label(unseen)
        if count == 0:
            return None
        sizes = ndimage.sum_labels(unseen, labels, index=np.arange(1, count + 1))
        rows, cols = np.nonzero(labels == int(np.argmax(sizes)) + 1)
        nearest = int(np.argmin((rows - rows.mean()) ** 2 + (cols - cols.mean()) ** 2))
        x, y = known.to_world(int(rows[nearest]), int(cols[nearest]))
        dx, dy = x - pose[0], y - pose[1]
        c, s = math.cos(pose[2]), math.sin(pose[2])
        return (c * dx + s * dy, -s * dx + c * dy)

    return policy


# --- results ---------------------------------------------------------------------------


@dataclass(frozen=True)
class GoalRecord:
    """One goal the controller sent, and what came of it.

    ``number`` counts goals from 1; ``request`` is the pointing request it answered.
    ``direction`` and ``operator_xy`` are the pointing in the robot frame as the robot
    stood at that request, ``v_map`` and ``operator_map`` the same in the map frame,
    ``robot_pose`` (x, y, yaw) where the robot was when it chose this goal (a later leg
    along the same line, with ``max_legs`` > 1, is chosen from where the last one ended);
    ``goal`` (x, y), map frame; ``lam``, ``d_line``, ``d_robot`` and
    ``weight`` its terms in seed 003's equations 1–3; ``candidates`` the frontier goals
    there were and ``in_half_plane`` how many lay on the pointed side; ``reason`` the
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


# --- the run ---------------------------------------------------------------------------


def _xy(array: np.ndarray) -> tuple[float, float]:
    return float(array[0]), float(array[1])


def _pose(robot: SimRobot) -> Pose:
    state = robot.state
    return (state.x, state.y, state.yaw)


@dataclass(frozen=True)
class _End:
    """The session is over: why, and whether because no frontier was left."""

    reason: str
    finished: bool = False


class _Operator:
    """The operator's answers, one per request, from a script or a policy."""

    def __init__(self, pointings: Iterable[Direction] | OperatorPolicy) -> None:
        if isinstance(pointings, str | bytes):
            raise TypeError(
                f"pointings must be a sequence of directions or a policy, got the string {pointings!r}; "
                f"write [{pointings!r}] for one direction"
            )
        self._policy: OperatorPolicy | None = None
        self._script: Iterator[Direction] | None = None
        if callable(pointings):
            self._policy = pointings
        else:
            self._script = iter(pointings)
        self.exhausted = False

    def ask(self, known: OccupancyGrid, pose: Pose) -> Direction:
        if self._policy is not None:
            return self._policy(known, pose)
        assert self._script is not None
        try:
            return next(self._script)
        except StopIteration:
            self.exhausted = True
            return None


class _Run:
    """One session: the simulated operator, the inputs the controller is given, and the
    records kept. :func:`run_exploration` calls :meth:`step` once per time step."""

    def __init__(
        self,
        robot: SimRobot,
        world: World,
        pointings: Iterable[Direction] | OperatorPolicy,
        *,
        config: ExploreConfig,
        timing: SessionConfig,
        max_requests: int | None,
        on_frame: Callable[[SessionFrame], None] | None,
    ) -> None:
        self.robot, self.world, self.config, self.timing = robot, world, config, timing
        self.max_requests = max_requests
        self.on_frame = on_frame
        self.controller = ExploreController(config)
        self.operator = _Operator(pointings)
        self.reachable = reachable_free(world)
        self.reachable_cells = int(self.reachable.sum())
        self.start = robot.state.t
        self.start_distance = robot.distance_travelled()
        self.goals: list[GoalRecord] = []
        self.requests: list[PointingRequest] = []
        self.failures: list[Failure] = []
        self.commands: list[tuple[float, Command]] = []
        self.coverage: list[tuple[float, float]] = []
        self.exhausted: list[tuple[float, float]] = []
        self.task: NavigationTask | None = None
        self.arrives = self.start + timing.operator_delay  # when the operator comes into view
        self.next_pointing: float | None = None  # when they point next, while reading
        self.pending: tuple[PointingDirection, np.ndarray, np.ndarray] | None = None
        self.next_sample = self.start
        self._view: tuple[tuple[int, int], OccupancyGrid] | None = None

    # --- the map and what is known of it

    def view(self) -> OccupancyGrid:
        key = (self.world.known_version, len(self.exhausted))
        if self._view is None or self._view[0] != key:
            grid = exploration_view(self.world, self.exhausted, radius=self.timing.exhausted_radius)
            self._view = (key, grid)
        return self._view[1]

    def frontiers(self, grid: OccupancyGrid) -> int:
        config = self.config
        goals = frontier_goals(
            grid,
            min_size=config.min_frontier_size,
            connectivity=config.connectivity,
            edge_is_unknown=config.edge_is_unknown,
        )
        return len(goals)

    def frontier_left(self) -> bool:
        return self.frontiers(self.view()) > 0

    def no_frontier(self) -> _End:
        """How the session ends when the goal map has no frontier: explored, or only
        frontiers that goals already tried (reached or given up) remain."""
        untried = self.frontiers(exploration_view(self.world))
        if not untried:
            return _End("no frontier left: every frontier of the known map has been explored", finished=True)
        return _End(
            f"no untried frontier left: {untried} frontier goals remain, all where goals were "
            "already reached or given up (failed or timed out)"
        )

    def sample(self, t: float) -> float:
        known = int((self.reachable & (self.world.known.data == FREE)).sum())
        value = known / max(1, self.reachable_cells)
        self.coverage.append((t, value))
        self.next_sample = t + self.timing.coverage_every
        return value

    # --- one step

    def step(self, t: float) -> _End | None:
        """Advance everything to ``t``; how the session ends, when it does."""
        robot, controller = self.robot, self.controller
        robot.update(t)
        state = controller.state
        pose = _pose(robot)
        pointing = None
        due = self.next_pointing is not None and t >= self.next_pointing - 1e-9
        if state is ExploreState.READING_POINTING and due:
            answer = self._ask(t, pose)
            if isinstance(answer, _End):
                return answer
            pointing = answer
        task = self.task
        succeeded = task is not None and task.status is TaskStatus.SUCCEEDED
        inputs = ExploreInputs(
            operator_seen=state is not ExploreState.EXPLORING and t >= self.arrives - 1e-9,
            pointing=pointing,
            task=None if task is None else task.status,
            robot_pose=pose,
            grid=self.view() if pointing is not None or succeeded else None,
        )
        choice_before = controller.choice
        commands, new_state = controller.step(inputs, t)
        transition = controller.last_transition
        trigger = None if transition is None else transition.trigger
        ending = self._note(trigger, t, choice_before)
        self._send(commands, t, pose, trigger)
        if new_state is not state:
            reading = new_state is ExploreState.READING_POINTING
            self.next_pointing = t + self.timing.pointing_delay if reading else None
            if new_state is ExploreState.WAITING_FOR_OPERATOR:
                self.arrives = t + self.timing.operator_delay
        robot.status_text = f"{new_state.value}: {controller.reason}"
        coverage = (
            self.sample(t) if trigger is not None or t >= self.next_sample - 1e-9 else self.coverage[-1][1]
        )
        if self.on_frame is not None:
            self.on_frame(SessionFrame(t, new_state, controller.reason, robot, coverage, tuple(self.goals)))
        if ending is not None:
            return ending
        if (
            new_state is ExploreState.WAITING_FOR_OPERATOR
            and trigger is not None
            and not self.frontier_left()
        ):
            return self.no_frontier()
        return None

    def _ask(self, t: float, pose: Pose) -> PointingDirection | _End | None:
        """The operator's answer to a new pointing request, recorded."""
        if self.max_requests is not None and len(self.requests) >= self.max_requests:
            return _End(f"stopped after {len(self.requests)} pointing requests (max_requests)")
        answer = self.operator.ask(self.world.known, pose)
        if self.operator.exhausted:
            return _End(f"the operator's script ran out after {len(self.requests)} pointing requests")
        number = len(self.requests) + 1
        pointing = as_pointing(answer, operator_xy=self.timing.operator_xy, since=t)
        if pointing is None:
            why = "the operator did not point"
            self.requests.append(PointingRequest(number, t, pose, None, None, None, "no_pointing", None, why))
            self.failures.append(Failure(t, "no_pointing", why, number))
            self.next_pointing = t + self.timing.pointing_delay
            return None
        v = np.asarray(pointing.v, dtype=float)
        operator = np.asarray(pointing.operator_xy, dtype=float)
        usable = v.shape == operator.shape == (2,) and bool(
            np.all(np.isfinite(v)) and np.all(np.isfinite(operator))
        )
        v_map = robot_vector_to_map(pose, v) if usable else np.full(2, np.nan)
        operator_map = robot_point_to_map(pose, operator) if usable else np.full(2, np.nan)
        direction = _xy(v) if v.shape == (2,) else None
        where = _xy(operator) if operator.shape == (2,) else None
        self.requests.append(
            PointingRequest(number, t, pose, direction, where, _xy(v_map) if usable else None)
        )
        self.pending = (pointing, v_map, operator_map)
        return pointing

    def _note(self, trigger: str | None, t: float, choice_before: GoalChoice | None) -> _End | None:
        """Record what the controller's transition meant; the end of the session, if it is."""
        controller = self.controller
        if trigger in ("arrived", "failed", "goal_timeout", "operator_appeared", "next_leg") and self.goals:
            goal, task = self.goals[-1], self.task
            assert task is not None
            timed_out = trigger == "goal_timeout"
            status = "timeout" if timed_out else task.status.value
            outcome = controller.reason if timed_out else task.reason
            self.goals[-1] = replace(goal, status=status, ended=t, outcome=outcome)
            self.exhausted.append(goal.goal)
            if trigger in ("failed", "goal_timeout"):
                kind: FailureKind = "goal_timeout" if timed_out else "navigation_failed"
                self.failures.append(Failure(t, kind, outcome, goal.request, goal.number))
        elif trigger == "pointing_timeout":
            self.failures.append(
                Failure(t, "pointing_timeout", controller.reason, len(self.requests) or None)
            )
        elif trigger == "no_goal":
            fresh = controller.choice is not choice_before
            kind = "no_goal" if fresh else "unusable_pointing"
            number = len(self.requests)
            self.failures.append(Failure(t, kind, controller.reason, number))
            self.requests[-1] = replace(self.requests[-1], outcome=kind, reason=controller.reason)
            self.next_pointing = t + self.timing.pointing_delay
            choice = controller.choice
            if fresh and choice is not None and not choice.scores:
                return self.no_frontier()
        return None

    def _send(self, commands: list[Command], t: float, pose: Pose, trigger: str | None) -> None:
        controller = self.controller
        for command in commands:
            self.commands.append((t, command))
            result = self.robot.execute(command, t)
            if not (isinstance(command, NavigateTo) and isinstance(result, NavigationTask)):
                continue
            self.task = result
            assert controller.choice is not None and self.pending is not None
            number = len(self.goals) + 1
            request = len(self.requests)
            self.goals.append(
                _goal_record(number, request, t, self.pending, pose, controller.choice, controller.reason)
            )
            if trigger == "goal_chosen":
                self.requests[-1] = replace(
                    self.requests[-1], outcome="goal", goal=number, reason=controller.reason
                )

    def result(self, t: float, ended: _End) -> ExplorationResult:
        if not self.coverage or self.coverage[-1][0] != t:
            self.sample(t)
        logger.info(
            "explore: %s after %.1f s, %d pointing requests, %d goals, coverage %.1f %%",
            ended.reason,
            t - self.start,
            len(self.requests),
            len(self.goals),
            100 * self.coverage[-1][1],
        )
        robot = self.robot
        return ExplorationResult(
            world=self.world.name,
            finished=ended.finished,
            reason=ended.reason,
            start_time=self.start,
            final_time=t,
            distance=robot.distance_travelled() - self.start_distance,
            reachable_cells=self.reachable_cells,
            coverage=tuple(self.coverage),
            requests=tuple(self.requests),
            goals=tuple(self.goals),
            failures=tuple(self.failures),
            commands=tuple(self.commands),
            trajectory=tuple((s.t, s.x, s.y, s.yaw) for s in robot.trajectory if s.t >= self.start),
        )


def _goal_record(
    number: int,
    request: int,
    t: float,
    pending: tuple[PointingDirection, np.ndarray, np.ndarray],
    pose: Pose,
    choice: GoalChoice,
    reason: str,
) -> GoalRecord:
    pointing, v_map, operator_map = pending
    assert choice.index is not None and choice.goal is not None
    score = choice.scores[choice.index]
    return GoalRecord(
        number=number,
        request=request,
        t=t,
        direction=_xy(np.asarray(pointing.v, dtype=float)),
        operator_xy=_xy(np.asarray(pointing.operator_xy, dtype=float)),
        robot_pose=pose,
        v_map=_xy(v_map),
        operator_map=_xy(operator_map),
        goal=(choice.goal.x, choice.goal.y),
        lam=score.lam,
        d_line=score.d_line,
        d_robot=score.d_robot,
        weight=score.weight,
        candidates=len(choice.scores),
        in_half_plane=sum(s.in_half_plane for s in choice.scores),
        reason=reason,
    )


def run_exploration(
    robot: SimRobot,
    pointings: Iterable[Direction] | OperatorPolicy,
    *,
    config: ExploreConfig | None = None,
    session: SessionConfig | None = None,
    dt: float = 0.1,
    max_time: float = 900.0,
    max_requests: int | None = None,
    on_frame: Callable[[SessionFrame], None] | None = None,
) -> ExplorationResult:
    """Run seed 003's demo on ``robot`` (a SimRobot in a world) until no frontier is left,
    the operator's script runs out, ``max_requests`` pointing requests were made, or
    ``max_time`` simulated seconds have passed; see the module docstring.

    ``config`` tunes the controller (timeouts, frontier size, goal weights), ``session``
    the simulated operator. Time starts at the robot's clock and advances by ``dt`` per
    step; ``on_frame`` is called after every step (to render). The robot's
    ``status_text`` follows the controller's state and reason.
    """
    world = robot.world
    if world is None:
        raise ValueError("run_exploration needs a SimRobot in a world, e.g. SimRobot(world='explore_rooms')")
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
    if not (math.isfinite(max_time) and max_time > 0.0):
        raise ValueError(f"max_time must be a positive number of seconds, got {max_time!r}")
    if max_requests is not None and max_requests < 1:
        raise ValueError(f"max_requests must be at least 1, got {max_requests!r}")
    run = _Run(
        robot,
        world,
        pointings,
        config=config or ExploreConfig(),
        timing=session or SessionConfig(),
        max_requests=max_requests,
        on_frame=on_frame,
    )
    start = run.start
    robot.update(start)
    run.sample(start)
    if not run.frontier_left():
        return run.result(
            start, _End("no frontier left: the known map has no edge to explore", finished=True)
        )
    t = start
    steps = math.ceil(max_time / dt - 1e-9)
    with progress.task(f"simulated steps of {dt:g} s", total=steps) as bar:
        # Times are start + k dt, not sums of dt, so long runs do not drift.
        for k in range(1, steps + 1):
            t = start + k * dt
            ended = run.step(t)
            bar.advance(known_pct=round(100 * run.coverage[-1][1]))  # sampled at the start
            if ended is not None:
                return run.result(t, ended)
    return run.result(t, _End(f"max_time: {max_time:g} simulated seconds passed"))
