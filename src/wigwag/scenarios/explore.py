"""Pointing to explore in the simulator (seed 003, docs/seeds.md): an operator points, the
robot explores that way, arrives, asks again, until no frontier is left.

:func:`run_exploration` drives an :class:`~wigwag.control.explore.ExploreController` and a
:class:`~wigwag.robots.sim.SimRobot` in a world the robot does not know (``known: false``,
e.g. ``explore_rooms``) in simulated time, one step of ``dt`` seconds at a time: no clock
is read, so the same operator gives the same goals and trajectory. Each step the robot
advances (its laser reveals ``world.known``), the controller sees the operator, the
pointing gesture, the navigation's status and the map, and the commands it returns
(``NavigateTo``, ``Cancel``, ``Stop``) go to the robot.

The operator is simulated. They come into view ``operator_delay`` seconds after the robot
starts waiting and point ``pointing_delay`` seconds later; while the robot explores they
are out of view (so they never interrupt it). What they point is one of

- a script: any iterable of directions, read one per request ("left", "right", "ahead",
  "back", an angle in radians counter-clockwise from the robot's forward axis, a vector
  (vx, vy), a :class:`~wigwag.control.explore.PointingDirection` or a
  :class:`~wigwag.features.pointing.RobotPointing`, or None for "does not point"); the
  session ends when it runs out (``itertools.cycle`` makes an endless one);
- a policy: a function ``(known_grid, robot_pose) -> direction`` asked at each request,
  e.g. :func:`~wigwag.scenarios.operator.operator_pointing_at_largest_unexplored`, a
  person who knows the building.

Every direction is in the robot frame (REP 103: x forward, y left), as
:func:`~wigwag.features.pointing.pointing_in_robot_frame` gives it; directions without an
operator position get ``SessionConfig.operator_xy`` (by default 1.5 m in front of the
robot, facing it). :func:`~wigwag.scenarios.operator.pointing_from_skeleton` builds one
from a recognised body or hand, so recorded poses can feed the same loop.

The map the controller chooses goals on
(:func:`~wigwag.scenarios.explore_map.exploration_view`) is the robot's ``known`` grid
made into the seed's obstacle map, whose "inflated obstacles" keep the robot away from
walls: free cells where the robot's body does not fit (within ``robot_radius`` of a known
wall) count as occupied. Without that, the frontier cells the laser leaves along walls it
sees at a grazing angle become goals the robot cannot stand on, and the same failing goal
is chosen again and again. The cells within ``exhausted_radius`` of goals already reached
or given up (failed, timed out) count as occupied too, so a frontier the laser cannot
clear from where the robot stood is not offered forever.

The session ends when that map has no frontier left (``finished``; when frontiers remain
only where goals were given up, the reason says so and ``finished`` is False), when the
script runs out, after ``max_requests`` pointing requests, or at ``max_time``. Coverage is
the share of the true free cells connected to the start
(:func:`~wigwag.scenarios.explore_map.reachable_free`) that the robot knows as free.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, replace

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from wigwag import progress
from wigwag.control.explore import (
    ExploreConfig,
    ExploreController,
    ExploreInputs,
    ExploreState,
    GoalChoice,
    PointingDirection,
    Pose,
    frontier_goals,
    robot_point_to_map,
    robot_vector_to_map,
)
from wigwag.robots.grid import FREE, OccupancyGrid
from wigwag.robots.sim import SimRobot
from wigwag.robots.sim_tasks import NavigationTask
from wigwag.robots.world import World
from wigwag.scenarios.explore_map import exploration_view, reachable_free
from wigwag.scenarios.explore_records import (
    ExplorationResult,
    Failure,
    FailureKind,
    GoalRecord,
    PointingRequest,
    SessionFrame,
)
from wigwag.scenarios.operator import Direction, OperatorPolicy, as_pointing
from wigwag.types import Command, NavigateTo, TaskStatus

__all__ = ["SessionConfig", "run_exploration"]

logger = logging.getLogger(__name__)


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
    """Run the pointing-to-explore demo on ``robot`` (a SimRobot in a world) until no
    frontier is left, the operator's script runs out, ``max_requests`` pointing requests
    were made, or ``max_time`` simulated seconds have passed; see the module docstring.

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
