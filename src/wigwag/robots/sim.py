"""The built-in simulator: a 2D unicycle with velocity and acceleration limits, optionally
in a world with walls, waypoints and parcels (see :mod:`wigwag.robots.world`)."""

from __future__ import annotations

import itertools
import logging
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from wigwag.robots.base import Capabilities, RobotState, Trail, navigation_goal, options_with, register_robot
from wigwag.robots.grid import OccupancyGrid
from wigwag.robots.navigation import (
    FollowerSettings,
    FollowState,
    follow_path,
    line_of_sight,
    path_length,
    plan_path,
    warm_up_planner,
)
from wigwag.robots.sim_options import SimOptions
from wigwag.robots.sim_tasks import NavigationTask, SimTask, goal_problem, nearest_free, run_arm
from wigwag.robots.world import World
from wigwag.types import Cancel, Command, NavigateTo, Publish, Stop, Task, TaskStatus, Velocity

__all__ = ["SimRobot"]

logger = logging.getLogger(__name__)

#: Longest integration step in seconds; short enough that ramps and arcs stay accurate.
_SUBSTEP = 0.01
#: Consecutive bumps into a wall after which a navigation gives up.
_MAX_BUMPS = 3
#: A heading error (rad) above which a replanned path starts by turning on the spot.
_REPLAN_TURN = 0.1


@register_robot("sim")
class SimRobot:
    """A differential-drive base: x, y in metres, yaw in radians (0 = +x, counter-clockwise
    positive, wrapped to [-pi, pi]).

    ``execute(Velocity)`` sets a target clamped to ``max_linear`` / ``max_angular``; actual
    velocities ramp toward it at ``max_linear_accel`` / ``max_angular_accel``. ``Stop``, a
    non-finite Velocity, and ``command_timeout`` seconds without a Velocity (as on a real
    base) all set the target to zero and brake at ``stop_decel`` / ``stop_angular_decel``.

    Without a world the plane is empty and NavigateTo, Publish and Cancel are logged and
    ignored. With a ``world`` (a :class:`World`, a world file, or a shipped world's name):

    - the robot starts at the world's start unless x, y, yaw are given, and stops against
      walls instead of passing through them (it may still turn, or back away);
    - ``NavigateTo`` (a waypoint, or x, y and an optional yaw) plans with A* on what the
      robot knows of the map and returns a :class:`NavigationTask` that is ACTIVE while the
      robot drives itself (the command timeout does not apply), then SUCCEEDED, or FAILED
      with a ``reason``. A new goal replaces the current one; the robot replans when its
      laser reveals a wall across the path. ``plan_through_unknown`` treats unexplored
      cells as free (optimistic exploration) rather than as walls;
    - ``Cancel`` cancels the navigation (CANCELLED) and brakes; ``Stop`` brakes and cancels
      it too; a ``Velocity`` pre-empts it (CANCELLED) and the operator drives again;
    - ``Publish`` on ``arm_topic`` with ``"pick_up D"`` or ``"drop_down"`` (a plain string or
      ``{"data": ...}``) picks up a parcel within the world's ``reach`` or drops the carried
      one where the robot stands. While a navigation is active the arm waits (PENDING) and
      acts once the robot has arrived; when that navigation fails or is cancelled, so is
      the arm action. Every Publish is recorded in ``published``; other topics SUCCEED.

    A :class:`World` instance is used as is, and changed (parcels move, ``known`` grows);
    a name or path loads a fresh one.

    ``status_text`` is a free line (e.g. the automaton's state) the renderings show.
    """

    #: A simulator: a map to drive in, nothing real moves, nothing to connect to.
    capabilities: ClassVar[Capabilities] = Capabilities(has_world=True, simulated=True, builds_offline=True)

    #: Its options, with their meanings (read by :mod:`wigwag.robots.kinds`).
    options_type: ClassVar[type[SimOptions]] = SimOptions

    def __init__(
        self,
        options: SimOptions | None = None,
        /,
        *,
        world: World | str | os.PathLike[str] | None = None,
        **overrides: Any,
    ) -> None:
        """Options as a :class:`~wigwag.robots.sim_options.SimOptions`, or as its keywords
        (``SimRobot(max_linear=1.0)``), which replace the given ones."""
        options = options_with(SimOptions, options, overrides)
        self.world: World | None = world if isinstance(world, World) or world is None else World.load(world)
        start = self.world.start if self.world is not None else (0.0, 0.0, 0.0)
        x = start[0] if options.x is None else options.x
        y = start[1] if options.y is None else options.y
        yaw = start[2] if options.yaw is None else options.yaw
        if self.world is not None and self.world.collides(x, y):
            raise ValueError(
                f"the robot at ({x:g}, {y:g}) would be inside a wall of world {self.world.name!r}"
            )
        self.name = "sim"
        self._store(options)
        self.status_text: str | None = None
        #: Every Publish executed, with its time.
        self.published: list[tuple[float, Publish]] = []
        self._x, self._y, self._yaw = x, y, math.remainder(yaw, math.tau)
        self._linear = self._angular = 0.0
        self._target_linear = self._target_angular = 0.0
        # True while the zero target comes from a stop (brake hard), not from a Velocity.
        self._braking = True
        self._t: float | None = None  # the clock starts at the first time we are given
        self._last_velocity_t = -math.inf
        self._distance = 0.0
        self._closed = False
        self._trajectory = Trail(options.trail_capacity)
        self._nav: NavigationTask | None = None
        self._last_nav: NavigationTask | None = None
        self._waiting: list[SimTask] = []  # arm actions waiting for the navigation to end
        self._arm: dict[SimTask, tuple[str, ...]] = {}
        self._in_contact = False
        self._bumped = False
        self._seen_from = (x, y)
        if self.world is not None:
            self.world.reveal(x, y)

    def _store(self, options: SimOptions) -> None:
        """Keep the options the simulation reads as it runs."""
        self.max_linear = options.max_linear
        self.max_angular = options.max_angular
        self.max_linear_accel = options.max_linear_accel
        self.max_angular_accel = options.max_angular_accel
        self.stop_decel = options.stop_decel
        self.stop_angular_decel = options.stop_angular_decel
        self.command_timeout = options.command_timeout
        self.arm_topic = options.arm_topic
        self.plan_through_unknown = options.plan_through_unknown
        self.follower = FollowerSettings(
            max_linear=options.max_linear,
            max_angular=options.max_angular,
            max_linear_accel=options.max_linear_accel,
            max_angular_accel=options.max_angular_accel,
            goal_tolerance=options.goal_tolerance,
            yaw_tolerance=options.yaw_tolerance,
        )

    def warm_up(self) -> None:
        """Compile (or load from the cache) the A* planner, so the first NavigateTo is not
        slowed by it; a no-op when the JIT is off."""
        warm_up_planner()

    def describe(self) -> str:
        """For a run's summary: the simulator and its world."""
        return "simulator, open floor" if self.world is None else f"simulator, world {self.world.name}"

    def cannot_execute(self, command: Command) -> str | None:
        """Without a world there is nowhere to drive to and no parcel: NavigateTo and
        Publish are ignored."""
        if self.world is None and isinstance(command, NavigateTo | Publish):
            return "the simulator has no world; add --world warehouse (or another world)"
        return None

    @property
    def state(self) -> RobotState:
        """The current state; ``t`` is 0.0 until the first update or command."""
        return RobotState(
            t=0.0 if self._t is None else self._t,
            x=self._x,
            y=self._y,
            yaw=self._yaw,
            linear=self._linear,
            angular=self._angular,
        )

    @property
    def trajectory(self) -> list[RobotState]:
        """One state per distinct time the robot was advanced to, oldest first; on runs of
        more than 20,000 such times, every 2nd (4th, ...) of the older ones (see Trail)."""
        return list(self._trajectory.states())

    @property
    def trail(self) -> Trail:
        """The bounded record behind :attr:`trajectory`, for readers that want only its recent
        part (``trail.since(t)``) or its ends; do not append to it."""
        return self._trajectory

    @property
    def navigation(self) -> NavigationTask | None:
        """The active navigation, or None."""
        return self._nav

    @property
    def carrying(self) -> str | None:
        """The name of the parcel on the robot, if any."""
        return self.world.carried if self.world is not None else None

    def known_map(self) -> tuple[OccupancyGrid, int] | None:
        """What the robot knows of its world (all of it unless the world says ``known:
        false``), updated in place, and its version; None on open floor."""
        if self.world is None:
            return None
        return self.world.known, self.world.known_version

    def distance_travelled(self) -> float:
        """Path length in metres since creation; reversing counts as distance too."""
        return self._distance

    def execute(self, command: Command, t: float) -> Task | None:
        """Advance to ``t``, then act on ``command``.

        Returns a Task for NavigateTo and Publish in a world, None otherwise.
        """
        if not math.isfinite(t):
            logger.warning("sim: %r arrived with non-finite time %r; stopping instead", command, t)
            self._stop()
            self._end_navigation(TaskStatus.CANCELLED, "stopped: a command came with a non-finite time")
            return None
        self.update(t)
        if self._closed:
            logger.warning("sim: robot is closed; ignoring %r at t=%.3f", command, t)
            return None
        if isinstance(command, Velocity) and not (
            math.isfinite(command.linear) and math.isfinite(command.angular)
        ):
            logger.warning("sim: non-finite %r at t=%.3f; stopping instead", command, t)
            command = Stop()
        if isinstance(command, Velocity):
            self._end_navigation(TaskStatus.CANCELLED, "pre-empted by a Velocity command")
            self._target_linear = _limit(command.linear, self.max_linear)
            self._target_angular = _limit(command.angular, self.max_angular)
            self._braking = False
            self._last_velocity_t = self.state.t
        elif isinstance(command, Stop):
            self._stop()
            self._end_navigation(TaskStatus.CANCELLED, "stopped")
        elif self.world is None:
            logger.warning("sim: %s is not supported without a world; ignoring it", type(command).__name__)
        elif isinstance(command, NavigateTo):
            return self._navigate(command, self.world)
        elif isinstance(command, Publish):
            return self._publish(command, self.world)
        elif isinstance(command, Cancel):
            if self._nav is None and not self._waiting:
                logger.info("sim: nothing to cancel at t=%.3f", self.state.t)
            self._end_navigation(TaskStatus.CANCELLED, "cancelled")
            for task in self._waiting:
                task.cancel()
                self._arm.pop(task, None)
            self._waiting.clear()
        return None

    def update(self, t: float) -> None:
        """Integrate the motion up to ``t``; a ``t`` earlier than the clock is ignored."""
        if not math.isfinite(t):
            logger.warning("sim: ignoring update to non-finite time %r", t)
            return
        if self._t is None:
            self._t = t
        elif t < self._t:
            logger.warning("sim: time went backwards (%.3f -> %.3f); ignoring it", self._t, t)
            return
        else:
            self._integrate(self._t, t)
        if self._nav is not None:
            self._nav._report(self._x, self._y, t)
        last = self._trajectory.last
        if last is None or last.t != t:
            self._trajectory.append(self.state)

    def close(self, t: float) -> None:
        """Brake to rest and ignore motion commands from then on; a navigation is cancelled.

        The sim brakes physically, so afterwards ``state.t`` is the moment it came to rest,
        which is later than ``t`` when it was moving.
        """
        if self._closed:
            return
        self.update(t)
        self._stop()
        self._end_navigation(TaskStatus.CANCELLED, "the robot was closed")
        self._closed = True
        now = self.state.t
        braking_time = max(abs(self._linear) / self.stop_decel, abs(self._angular) / self.stop_angular_decel)
        if braking_time > 0:
            # One sub-step of slack absorbs rounding in the ramp; integration ends at rest.
            self.update(now + braking_time + _SUBSTEP)

    # --- Motion ------------------------------------------------------------------------

    def _stop(self) -> None:
        self._target_linear = self._target_angular = 0.0
        self._braking = True

    def _integrate(self, start: float, t: float) -> None:
        steps = max(1, math.ceil((t - start) / _SUBSTEP))
        h = (t - start) / steps
        for i in range(steps):
            now = start + i * h
            if self._nav is not None:
                self._drive(now)
            elif not self._braking and now - self._last_velocity_t >= self.command_timeout:
                logger.info("sim: no Velocity for %.2f s at t=%.3f; stopping", self.command_timeout, now)
                self._stop()
            at_rest = (self._linear, self._angular, self._target_linear, self._target_angular) == (0, 0, 0, 0)
            if at_rest and self._nav is None:
                break  # at rest with nothing to do: skip ahead, however long the gap
            self._step(h)
            self._sense()
        self._t = t

    def _step(self, h: float) -> None:
        linear_accel = self.stop_decel if self._braking else self.max_linear_accel
        angular_accel = self.stop_angular_decel if self._braking else self.max_angular_accel
        v0, w0 = self._linear, self._angular
        self._linear = v0 + _limit(self._target_linear - v0, linear_accel * h)
        self._angular = w0 + _limit(self._target_angular - w0, angular_accel * h)
        # Mean velocities over the step make the linear ramps exact; the midpoint heading
        # keeps arcs accurate.
        v = (v0 + self._linear) / 2
        w = (w0 + self._angular) / 2
        heading = self._yaw + w * h / 2
        x = self._x + v * h * math.cos(heading)
        y = self._y + v * h * math.sin(heading)
        self._yaw = math.remainder(self._yaw + w * h, math.tau)
        if self.world is not None and v != 0 and self._hits_wall(self.world, x, y):
            self._linear = 0.0  # a bump: the base stops; turning in place stays possible
            self._bumped = True
            if not self._in_contact:
                logger.info("sim: bumped into a wall at (%.2f, %.2f)", self._x, self._y)
            self._in_contact = True
            return
        self._in_contact = False
        self._x, self._y = x, y
        self._distance += abs(v) * h

    def _hits_wall(self, world: World, x: float, y: float) -> bool:
        """Whether moving to (x, y) overlaps a wall and gets closer to it (so a robot in
        contact can still back away)."""
        if not world.collides(x, y):
            return False
        return world.clearance(x, y) <= world.clearance(self._x, self._y)

    def _sense(self) -> None:
        world = self.world
        if world is None:
            return
        carried = world.carried
        if carried is not None:
            parcel = world.parcels[carried]
            parcel.x, parcel.y = self._x, self._y
        # A 360-degree laser: only moving, not turning, changes what it sees.
        if not world.fully_known and math.dist(self._seen_from, (self._x, self._y)) >= world.grid.resolution:
            world.reveal(self._x, self._y)
            self._seen_from = (self._x, self._y)

    # --- Navigation --------------------------------------------------------------------

    def _navigate(self, command: NavigateTo, world: World) -> NavigationTask:
        now = self.state.t
        self._end_navigation(TaskStatus.CANCELLED, "replaced by a new goal")
        # A new goal ends whatever motion it replaces, even when it cannot be planned.
        self._stop()
        poses = {name: (w.x, w.y, w.yaw) for name, w in world.waypoints.items()}
        goal, problem = navigation_goal(command, poses)
        task = NavigationTask(goal, command.waypoint, now)
        if problem:
            task._finish(TaskStatus.FAILED, problem)
            return self._remember(task)
        problem = self._goal_problem(world, goal[0], goal[1])
        if problem:
            task._finish(TaskStatus.FAILED, problem)
            return self._remember(task)
        if not self._plan(task, world):
            return self._remember(task)
        self._nav = task
        self._bumped = False  # a bump while driving by hand is not this navigation's
        task.checked_version = world.known_version
        task._report(self._x, self._y, now)
        segments, length = len(task.path) - 1, path_length(task.path)
        logger.info("sim: navigating to %s along %d segments, %.2f m", task.target, segments, length)
        return task

    def _remember(self, task: NavigationTask) -> NavigationTask:
        self._last_nav = task
        return task

    def _goal_problem(self, world: World, x: float, y: float) -> str:
        """Why the robot cannot stand at (x, y) as far as it knows, or ""."""
        return goal_problem(world, x, y, plan_through_unknown=self.plan_through_unknown)

    def _plan(self, task: NavigationTask, world: World) -> bool:
        """Plan from the current pose to the task's goal; on failure, fail the task."""
        blocked = world.blocked(unknown_is_free=self.plan_through_unknown)
        start = (self._x, self._y)
        prefix: list[tuple[float, float]] = []
        row, col = world.grid.to_cell(*start)
        if not world.grid.contains(row, col) or blocked[row, col]:
            # Closer to a wall than planned paths go (a revealed wall, a teleop drive): head
            # first for the nearest cell the planner accepts.
            escape = nearest_free(
                blocked, row, col, math.ceil(2 * world.robot_radius / world.grid.resolution) + 2
            )
            if escape is not None:
                prefix = [start]
                start = world.grid.to_world(*escape)
        path = plan_path(world.grid, start, (task.goal[0], task.goal[1]), robot_radius=world.robot_radius,
                         blocked=blocked)  # fmt: skip
        if path is None:
            goal = task.waypoint or f"({task.goal[0]:.2f}, {task.goal[1]:.2f})"
            task._finish(
                TaskStatus.FAILED, f"no path from ({self._x:.2f}, {self._y:.2f}) to {goal}: unreachable"
            )
            return False
        task.path = prefix + path
        bearing = math.atan2(task.path[1][1] - self._y, task.path[1][0] - self._x)
        turning = task.replans == 0 or abs(math.remainder(bearing - self._yaw, math.tau)) > _REPLAN_TURN
        task.follow = FollowState(index=1, turning=turning)
        return True

    def _drive(self, now: float) -> None:
        task, world = self._nav, self.world
        assert task is not None and world is not None  # only called while navigating
        if task.done:  # cancelled through its handle
            self._end_navigation(task.status, task.reason)
            return
        if world.known_version != task.checked_version:
            task.checked_version = world.known_version
            problem = self._goal_problem(world, task.goal[0], task.goal[1])
            if problem:
                self._end_navigation(TaskStatus.FAILED, problem)
                return
            if not self._path_clear(task, world) and not self._replan(task, world, "a wall across the path"):
                return
        if self._bumped:
            self._bumped = False
            task.bumps += 1
            if task.bumps > _MAX_BUMPS:
                self._end_navigation(
                    TaskStatus.FAILED, f"blocked by a wall at ({self._x:.2f}, {self._y:.2f})"
                )
                return
            if not self._replan(task, world, "a bump"):
                return
        linear, angular, task.follow = follow_path(
            (self._x, self._y, self._yaw), task.path, task.follow, self.follower, goal_yaw=task.goal[2]
        )
        self._target_linear, self._target_angular = linear, angular
        self._braking = False
        # Arrived: the task succeeds once the base has come to rest (within the tolerance,
        # since the approach slows down enough to stop on the goal).
        if task.follow.done and abs(self._linear) < 1e-6 and abs(self._angular) < 1e-6:
            self._end_navigation(TaskStatus.SUCCEEDED)

    def _path_clear(self, task: NavigationTask, world: World) -> bool:
        blocked = world.blocked(unknown_is_free=self.plan_through_unknown)
        index = min(task.follow.index, len(task.path) - 1)
        points = [(self._x, self._y), *task.path[index:]]
        cells = [world.grid.to_cell(x, y) for x, y in points]
        return all(line_of_sight(blocked, a, b) for a, b in itertools.pairwise(cells))

    def _replan(self, task: NavigationTask, world: World, why: str) -> bool:
        task.replans += 1
        logger.info("sim: replanning to %s after %s", task.target, why)
        if self._plan(task, world):
            return True
        self._end_navigation(task.status, task.reason)
        return False

    def _end_navigation(self, status: TaskStatus, reason: str = "") -> None:
        """Finish the active navigation (if any) and let waiting arm actions run."""
        task = self._nav
        if task is None:
            return
        self._nav = None
        self._last_nav = task
        if not task.done:
            task._finish(status, reason)
        if status is not TaskStatus.SUCCEEDED:
            self._stop()
        else:
            self._target_linear = self._target_angular = 0.0
            self._braking = False
        task._report(self._x, self._y, self.state.t)
        waiting, self._waiting = self._waiting, []
        for arm in waiting:
            if arm.done or self.world is None:
                self._arm.pop(arm, None)
            elif status is TaskStatus.SUCCEEDED:
                self._run_arm(arm, self.world)
            else:
                self._arm.pop(arm, None)
                arm._finish(status, f"the {task.action} it waited for was {status.value}: {task.reason}")

    # --- Parcels and topics ------------------------------------------------------------

    def _publish(self, command: Publish, world: World) -> SimTask:
        self.published.append((self.state.t, command))
        if command.topic.lstrip("/") != self.arm_topic.lstrip("/"):
            logger.info("sim: published on %s (%s): %r", command.topic, command.type, command.data)
            return SimTask(f"publish on {command.topic}", status=TaskStatus.SUCCEEDED)
        data = command.data
        if isinstance(data, Mapping):
            data = data.get("data")
        task = SimTask(f"arm: {data}")
        if not isinstance(data, str) or not data.split():
            task._finish(
                TaskStatus.FAILED, f"an arm command is a string such as 'pick_up D', got {command.data!r}"
            )
            return task
        self._arm[task] = tuple(data.split())
        if self._nav is not None:
            self._waiting.append(task)  # the arm acts once the base has arrived
            return task
        self._run_arm(task, world)
        return task

    def _run_arm(self, task: SimTask, world: World) -> None:
        run_arm(task, self._arm.pop(task), world, (self._x, self._y))

    # --- Rendering ---------------------------------------------------------------------

    def planned_path(self) -> list[tuple[float, float]]:
        """What is left of the active navigation's path, from the robot's position on; empty
        without one. The renderings draw it."""
        task = self._nav
        if task is None or not task.path:
            return []
        index = min(task.follow.index, len(task.path) - 1)
        return [(self._x, self._y), *task.path[index:]]

    def render_trajectory_png(
        self,
        path: str | os.PathLike[str],
        *,
        title: str | None = None,
        events: Sequence[tuple[float, str]] | None = None,
        status_text: str | None = None,
    ) -> Path:
        """Write a top-down plot of the trajectory to ``path`` and return the path.

        Heading arrows mark every second (sparser on long drives); ``events`` are
        (t, label) pairs annotated where the robot was at that time. In a world the plot
        shows the map (what the robot knows; unexplored cells grey, with the walls it has
        not seen yet fainter), waypoints, parcels (a carried one rides on the robot), the
        planned path and the robot; ``status_text`` (default ``self.status_text``) is
        written under the title.
        """
        from wigwag.robots import sim_render  # matplotlib loads only when a picture is asked for

        return sim_render.render_trajectory_png(
            self, path, title=title, events=events, status_text=status_text
        )

    def minimap(
        self, size_px: int = 200, *, span_m: float = 5.0, status_text: str | None = None
    ) -> npt.NDArray[np.uint8]:
        """A north-up BGR uint8 image (size_px, size_px, 3) centred on the robot, showing
        ``span_m`` metres across: metre grid, the last 10 s of trail, start point, the robot
        as a triangle pointing along its heading, and its velocities. In a world it also
        shows the map as the robot knows it (walls light, unexplored mid grey), waypoint
        letters, parcels, the planned path and ``status_text`` (default ``self.status_text``)."""
        from wigwag.robots import sim_render

        return sim_render.minimap(self, size_px, span_m=span_m, status_text=status_text)

    def map_image(self, width_px: int = 640, *, status_text: str | None = None) -> npt.NDArray[np.uint8]:
        """The whole world top-down as a BGR uint8 image ``width_px`` wide, north up: the
        map as the robot knows it, waypoints, parcels, planned path, trail, robot and
        ``status_text`` (default ``self.status_text``): a video frame. Needs a world."""
        from wigwag.robots import sim_render

        return sim_render.map_image(self, width_px, status_text=status_text)


def _limit(value: float, bound: float) -> float:
    return min(max(value, -bound), bound)
