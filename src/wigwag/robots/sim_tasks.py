"""The simulator's Tasks and what decides them apart from the motion: a navigation (where
a goal may be, where a path may start) and the arm moving parcels."""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from wigwag.robots.base import Goal, RobotTask
from wigwag.robots.grid import OCCUPIED, UNKNOWN
from wigwag.robots.navigation import FollowState, path_length
from wigwag.robots.world import World
from wigwag.types import TaskStatus

__all__ = ["NavigationTask", "SimTask", "goal_problem", "nearest_free", "run_arm"]

# The simulator's own logger: these lines read as they did when they lived in sim.py.
logger = logging.getLogger("wigwag.robots.sim")


class SimTask(RobotTask):
    """The handle of a simulated action; ``cancel()`` takes effect at the next update."""

    backend = "sim"


class NavigationTask(SimTask):
    """A drive to ``goal`` (x, y, yaw or None), named ``waypoint`` when it is one.

    ``feedback`` holds ``distance_remaining`` (metres along the path), ``goal``,
    ``navigation_time`` (simulated seconds) and ``replans``; ``path`` is the polyline being
    followed (empty when planning failed).
    """

    def __init__(self, goal: Goal, waypoint: str | None, started: float) -> None:
        #: The waypoint's name, or the goal's coordinates as text.
        self.target = waypoint if waypoint is not None else f"({goal[0]:.2f}, {goal[1]:.2f})"
        super().__init__(f"navigate to {self.target}", status=TaskStatus.ACTIVE)
        self.goal = goal
        self.waypoint = waypoint
        self.started = started
        self.path: list[tuple[float, float]] = []
        self.replans = 0
        self.follow = FollowState()
        self.checked_version = -1
        self.bumps = 0
        self._feedback = {"distance_remaining": math.nan, "goal": self._goal_dict()}

    def _goal_dict(self) -> dict[str, Any]:
        x, y, yaw = self.goal
        return {"x": x, "y": y, "yaw": yaw, "waypoint": self.waypoint}

    def _report(self, x: float, y: float, t: float) -> None:
        if self.path and not self.done:
            index = min(self.follow.index, len(self.path) - 1)
            remaining = math.dist((x, y), self.path[index]) + path_length(self.path[index:])
        elif self._status is TaskStatus.SUCCEEDED:
            remaining = 0.0
        else:
            remaining = self._feedback["distance_remaining"]
        self._feedback = {
            "distance_remaining": remaining,
            "goal": self._goal_dict(),
            "navigation_time": t - self.started,
            "replans": self.replans,
        }


def goal_problem(world: World, x: float, y: float, *, plan_through_unknown: bool) -> str:
    """Why the robot cannot stand at (x, y) as far as it knows ``world``, or ""."""
    where = f"({x:.2f}, {y:.2f})"
    x0, x1, y0, y1 = world.extent
    if not (x0 <= x < x1 and y0 <= y < y1):
        return f"the goal {where} is outside the map (x {x0:g}..{x1:g}, y {y0:g}..{y1:g} m)"
    value = world.known.value_at(x, y)
    if value == OCCUPIED:
        return f"the goal {where} is inside a wall"
    if value == UNKNOWN and not plan_through_unknown:
        return f"the goal {where} is unexplored and plan_through_unknown is off"
    row, col = world.grid.to_cell(x, y)
    if world.blocked(unknown_is_free=plan_through_unknown)[row, col]:
        return f"the goal {where} is too close to a wall for the robot (radius {world.robot_radius:g} m)"
    return ""


def nearest_free(blocked: np.ndarray, row: int, col: int, radius: int) -> tuple[int, int] | None:
    """The cell nearest (row, col) within ``radius`` cells that ``blocked`` leaves free."""
    rows, cols = blocked.shape
    r0, r1 = max(0, row - radius), min(rows, row + radius + 1)
    c0, c1 = max(0, col - radius), min(cols, col + radius + 1)
    free = np.argwhere(~blocked[r0:r1, c0:c1])
    if free.size == 0:
        return None
    best = free[np.argmin(np.hypot(free[:, 0] + r0 - row, free[:, 1] + c0 - col))]
    return int(best[0] + r0), int(best[1] + c0)


def run_arm(task: SimTask, words: tuple[str, ...], world: World, here: tuple[float, float]) -> None:
    """Carry out an arm command (``pick_up D``, ``drop_down``) with the robot at ``here``,
    moving the parcel in ``world``, and finish ``task`` with the outcome."""
    verb = words[0].lower().replace("-", "_")
    if verb == "pick_up" and len(words) == 2:
        _pick_up(task, words[1], world, here)
    elif verb == "drop_down" and len(words) <= 2:
        _drop_down(task, words[1] if len(words) == 2 else None, world, here)
    else:
        task._finish(
            TaskStatus.FAILED,
            f"unknown arm command {' '.join(words)!r}; expected 'pick_up <parcel>' or 'drop_down'",
        )


def _pick_up(task: SimTask, name: str, world: World, here: tuple[float, float]) -> None:
    carried = world.carried
    parcel = world.parcels.get(name)
    if parcel is None:
        known = ", ".join(sorted(world.parcels)) or "none"
        task._finish(TaskStatus.FAILED, f"no parcel {name!r}; parcels: {known}")
        return
    if carried is not None:
        task._finish(TaskStatus.FAILED, f"already carrying {carried}")
        return
    distance = math.dist(here, (parcel.x, parcel.y))
    at = world.parcel_at(name)
    where = at if at is not None else f"({parcel.x:.2f}, {parcel.y:.2f})"
    if distance > world.reach:
        task._finish(TaskStatus.FAILED, f"parcel {name} is {distance:.1f} m away at {where}")
        return
    parcel.carried = True
    parcel.x, parcel.y = here
    task._feedback = {"parcel": name, "from": at}
    task._finish(TaskStatus.SUCCEEDED)
    logger.info("sim: picked up parcel %s at %s", name, where)


def _drop_down(task: SimTask, name: str | None, world: World, here: tuple[float, float]) -> None:
    carried = world.carried
    if carried is None:
        task._finish(TaskStatus.FAILED, "not carrying a parcel")
        return
    if name is not None and name != carried:
        task._finish(TaskStatus.FAILED, f"carrying {carried}, not {name}")
        return
    parcel = world.parcels[carried]
    parcel.carried = False
    parcel.x, parcel.y = here
    at = world.parcel_at(carried)
    task._feedback = {"parcel": carried, "at": at, "x": here[0], "y": here[1]}
    task._finish(TaskStatus.SUCCEEDED)
    logger.info("sim: dropped parcel %s at %s", carried, at or f"({here[0]:.2f}, {here[1]:.2f})")
