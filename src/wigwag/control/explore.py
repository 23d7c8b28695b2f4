"""Pointing to explore (seed 003, docs/seeds.md, sections IV and V): frontier goals on an
occupancy grid, the goal a pointing gesture chooses, and the interaction loop around it.

- :func:`frontier_cells` / :func:`frontier_goals`: free cells next to unknown ones, grouped
  into clusters; each cluster gives one reachable goal (its centroid snapped onto the
  cluster) and the direction its unknown side lies in.
- :func:`choose_goal`: the seed's rule. Goals outside the half-plane the gesture points to
  are dropped, the rest weighted by their distance to the pointing line from the operator
  (equations 1–2) and by how far along that line they are from the robot (equation 3).
- :class:`ExploreController`: the demo's state machine as a pure function of its inputs and
  the time: waiting for an operator → reading a pointing gesture → exploring (goal sent) →
  back to waiting on arrival, failure or timeout.

Every position here is in one planar frame, the grid's (the map frame when the grid is a
map; the robot frame when it is the robot's local map, as in the seed), in metres; yaw is
counter-clockwise from +x. A pointing gesture arrives in the robot frame (REP 103: x
forward, y left), so the controller turns it into the grid's frame with the robot's pose
(x, y, yaw) at the moment it is read.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field
from scipy import ndimage

from wigwag.robots.grid import FREE, OccupancyGrid
from wigwag.types import Cancel, Command, Event, NavigateTo, Stop, TaskStatus

__all__ = [
    "TRANSITIONS",
    "ExploreConfig",
    "ExploreController",
    "ExploreInputs",
    "ExploreState",
    "FrontierGoal",
    "GoalChoice",
    "GoalScore",
    "PointingDirection",
    "Transition",
    "choose_goal",
    "frontier_cells",
    "frontier_goals",
    "pointing_line_terms",
    "robot_point_to_map",
    "robot_vector_to_map",
]

Pose = tuple[float, float, float]

_CROSS = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)
_SQUARE = np.ones((3, 3), dtype=bool)


# --- frontiers -------------------------------------------------------------------------


@dataclass(frozen=True)
class FrontierGoal:
    """One exploration goal: a frontier cell's centre (x, y), grid frame.

    ``size`` is its cluster's number of cells; ``cell`` the goal's (row, col); ``centroid``
    the cluster's mean position, which may lie off the cluster (a curved frontier) and so is
    not the goal; ``yaw`` the direction from the frontier into the unknown, the seed's
    "gradient orientation" (None when its sides cancel out).
    """

    x: float
    y: float
    size: int = 1
    cell: tuple[int, int] | None = None
    centroid: tuple[float, float] | None = None
    yaw: float | None = None


def _neighbourhood(connectivity: int) -> np.ndarray:
    if connectivity == 4:
        return _CROSS
    if connectivity == 8:
        return _SQUARE
    raise ValueError(f"connectivity must be 4 or 8, got {connectivity!r}")


def frontier_cells(
    grid: OccupancyGrid, *, connectivity: int = 4, edge_is_unknown: bool = False
) -> np.ndarray:
    """A boolean mask (rows, cols): free cells with at least one unknown neighbour.

    Free is exactly :data:`~wigwag.robots.grid.FREE`; unknown is any negative value.
    Neighbours are the 4 sharing a side (``connectivity=4``) or all 8. Beyond the grid's
    edge counts as known unless ``edge_is_unknown`` (for a local map that moves with the
    robot, where the edge is where sight ends).
    """
    structure = _neighbourhood(connectivity)
    data = np.asarray(grid.data)
    unknown = data < 0
    near_unknown = ndimage.binary_dilation(unknown, structure=structure, border_value=int(edge_is_unknown))
    mask: np.ndarray = (data == FREE) & near_unknown
    return mask


def _unknown_side(data: np.ndarray, structure: np.ndarray, edge_is_unknown: bool) -> np.ndarray:
    """Per cell, the sum of unit steps (d_col, d_row) towards its unknown neighbours (rows, cols, 2)."""
    padded = np.pad(data < 0, 1, constant_values=edge_is_unknown)
    rows, cols = data.shape
    total = np.zeros((rows, cols, 2))
    for dr, dc in zip(*np.nonzero(structure), strict=True):
        dr, dc = int(dr) - 1, int(dc) - 1
        if dr == dc == 0:
            continue
        unknown = padded[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols]
        step = np.array([dc, dr], dtype=float) / math.hypot(dc, dr)
        total += unknown[..., None] * step
    return total


def frontier_goals(
    grid: OccupancyGrid, *, min_size: int = 3, connectivity: int = 4, edge_is_unknown: bool = False
) -> list[FrontierGoal]:
    """Frontier cells (:func:`frontier_cells`) clustered into 8-connected components, one
    goal per cluster of at least ``min_size`` cells.

    A cluster's goal is the cell of that cluster nearest its centroid (ties: the first in
    row-major order), so it is a free cell next to the unknown, not a point that may fall
    behind a wall. Clusters come in row-major order of their first cell. Occupied cells split
    a frontier, as in the seed ("a split of a border occurs if an obstacle prohibits a
    direct neighborhood").
    """
    if min_size < 1:
        raise ValueError(f"min_size must be at least 1 cell, got {min_size!r}")
    mask = frontier_cells(grid, connectivity=connectivity, edge_is_unknown=edge_is_unknown)
    labels, count = ndimage.label(mask, structure=_SQUARE)
    if count == 0:
        return []
    sides = _unknown_side(np.asarray(grid.data), _neighbourhood(connectivity), edge_is_unknown)
    rows, cols = np.nonzero(labels)
    order = np.argsort(labels[rows, cols], kind="stable")
    rows, cols = rows[order], cols[order]
    starts = np.searchsorted(labels[rows, cols], np.arange(1, count + 1))
    goals = []
    for r, c in zip(np.split(rows, starts[1:]), np.split(cols, starts[1:]), strict=True):
        if len(r) < min_size:
            continue
        centre_row, centre_col = float(r.mean()), float(c.mean())
        nearest = int(np.argmin((r - centre_row) ** 2 + (c - centre_col) ** 2))
        row, col = int(r[nearest]), int(c[nearest])
        x, y = grid.to_world(row, col)
        side = sides[r, c].sum(axis=0)
        # Row grows with y and column with x, so (d_col, d_row) is already (dx, dy).
        yaw = math.atan2(side[1], side[0]) if math.hypot(side[0], side[1]) > 1e-9 else None
        goals.append(
            FrontierGoal(
                x=x,
                y=y,
                size=len(r),
                cell=(row, col),
                centroid=grid.to_world(centre_row, centre_col),
                yaw=yaw,
            )
        )
    return goals


# --- choosing a goal -------------------------------------------------------------------


def robot_point_to_map(pose: Pose, xy: np.ndarray | Sequence[float]) -> np.ndarray:
    """A point (2,) given in the robot frame, in the frame of the robot's ``pose`` (x, y, yaw)."""
    point: np.ndarray = np.array([pose[0], pose[1]]) + robot_vector_to_map(pose, xy)
    return point


def robot_vector_to_map(pose: Pose, v: np.ndarray | Sequence[float]) -> np.ndarray:
    """A direction (2,) given in the robot frame, in the frame of the robot's ``pose``."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    vx, vy = (float(value) for value in v)
    return np.array([c * vx - s * vy, s * vx + c * vy])


def _point(name: str, value: np.ndarray | Sequence[float]) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != (2,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be 2 finite numbers, got {value!r}")
    return array


def pointing_line_terms(
    points: np.ndarray,
    v: np.ndarray | Sequence[float],
    operator_xy: np.ndarray | Sequence[float],
    robot_xy: np.ndarray | Sequence[float] = (0.0, 0.0),
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pointing paper's equations 1–3 for goals ``points`` (N, 2): (λ_G, d_Gv, d_λR),
    each (N,).

    With G a goal, H the operator and R the robot::

        λ_G  = ((G − H) · v) / |v|²         (1)  where along the pointing line G's foot lies
        d_Gv = |(G − H) − λ_G v|            (2)  G's distance to the pointing line
        d_λR = |H + λ_G v − R|              (3)  the foot's distance to the robot

    The seed writes (3) as |H + λ_G v| with the robot at the origin of its own frame; R
    makes it hold in any frame.
    """
    goals = np.asarray(points, dtype=float).reshape(-1, 2)
    direction = _point("v", v)
    squared = float(direction @ direction)
    if squared <= 1e-18:
        raise ValueError(f"the pointing vector v must not be zero, got {v!r}")
    human = _point("operator_xy", operator_xy)
    robot = _point("robot_xy", robot_xy)
    offset = goals - human
    lam: np.ndarray = offset @ direction / squared
    feet = human + lam[:, None] * direction
    d_line: np.ndarray = np.linalg.norm(offset - lam[:, None] * direction, axis=1)
    d_robot: np.ndarray = np.linalg.norm(feet - robot, axis=1)
    return lam, d_line, d_robot


@dataclass(frozen=True)
class GoalScore:
    """How :func:`choose_goal` saw one goal: the half-plane test, equations 1–3, the weight
    (0 outside the half-plane)."""

    goal: FrontierGoal
    in_half_plane: bool
    lam: float
    d_line: float
    d_robot: float
    weight: float


@dataclass(frozen=True)
class GoalChoice:
    """The chosen goal (None when none qualifies) and its position in the input, every
    goal's score in input order, and a sentence saying why, for logs and for the operator."""

    goal: FrontierGoal | None
    index: int | None
    scores: tuple[GoalScore, ...]
    reason: str


def choose_goal(
    goals: Sequence[FrontierGoal],
    v: np.ndarray | Sequence[float],
    operator_xy: np.ndarray | Sequence[float],
    robot_xy: np.ndarray | Sequence[float] = (0.0, 0.0),
    *,
    line_scale: float = 1.0,
    robot_scale: float = 2.0,
    half_plane: Literal["robot", "operator"] = "robot",
) -> GoalChoice:
    """The exploration goal a pointing gesture asks for, by the pointing paper's section IV.

    All positions in one frame; ``v`` is the pointing direction (any length, not zero),
    ``operator_xy`` the pointing human H, ``robot_xy`` the robot R.

    1. "Firstly, we only consider the goals that are located within the half-plane of the
       robot's local frame the gesture was pointing to": with ``half_plane="robot"`` (the
       default) a goal G qualifies when (G − R) · v > 0, i.e. it lies beyond the line
       through the robot perpendicular to v; ``"operator"`` uses the line through the
       operator instead (λ_G > 0: ahead of the hand, never behind the operator).
    2. "Secondly, we weight the goals by their distance d_Gv to the line given by the
       vector v that originates in the position of the pointing human" and "take [d_λR]
       into account in a second weighting step"; "the closer a goal is to the robot and the
       pointing direction, the higher its weight". The seed gives neither the weights nor
       how they combine; here each step multiplies by a decaying exponential, so

           weight = exp(−d_Gv / line_scale) · exp(−d_λR / robot_scale)

       in (0, 1], largest wins; ties go to the earliest goal. The default scales (1 m, 2 m)
       make the pointing line count twice as much as the distance along it;
       ``robot_scale=math.inf`` drops the second step.
    """
    if not line_scale > 0.0 or not robot_scale > 0.0:
        raise ValueError(f"line_scale and robot_scale must be > 0, got {line_scale!r}, {robot_scale!r}")
    if half_plane not in ("robot", "operator"):
        raise ValueError(f"half_plane must be 'robot' or 'operator', got {half_plane!r}")
    direction = _point("v", v)
    robot = _point("robot_xy", robot_xy)
    points = np.array([(goal.x, goal.y) for goal in goals], dtype=float).reshape(-1, 2)
    lam, d_line, d_robot = pointing_line_terms(points, direction, operator_xy, robot)
    # Strictly inside, by a margin: a goal on the boundary (cos 90° is 6e-17, not 0) is not
    # "where the gesture pointed", and grid-aligned maps put many goals exactly there.
    offsets = points - robot
    margin = 1e-6 * np.linalg.norm(direction) * np.maximum(np.linalg.norm(offsets, axis=1), 1.0)
    inside = offsets @ direction > margin if half_plane == "robot" else lam > 1e-9
    weights = np.where(inside, np.exp(-d_line / line_scale - d_robot / robot_scale), 0.0)
    scores = tuple(
        GoalScore(goal, bool(ok), float(la), float(dl), float(dr), float(w))
        for goal, ok, la, dl, dr, w in zip(goals, inside, lam, d_line, d_robot, weights, strict=True)
    )
    return _best_goal(goals, scores, weights, half_plane)


def _best_goal(
    goals: Sequence[FrontierGoal], scores: tuple[GoalScore, ...], weights: np.ndarray, half_plane: str
) -> GoalChoice:
    """The heaviest goal, or none and why, once every goal is scored."""
    if not goals:
        return GoalChoice(None, None, scores, "no frontier goals: nothing left to explore on this map")
    if not any(score.in_half_plane for score in scores):
        side = "the robot" if half_plane == "robot" else "the operator"
        return GoalChoice(
            None, None, scores, f"none of the {len(goals)} frontier goals lies on the pointed side of {side}"
        )
    best = int(np.argmax(weights))
    chosen = scores[best]
    reason = (
        f"goal {best} of {len(goals)} at ({chosen.goal.x:.2f}, {chosen.goal.y:.2f}): "
        f"{chosen.d_line:.2f} m from the pointing line, its foot {chosen.d_robot:.2f} m from the robot"
    )
    return GoalChoice(goals[best], best, scores, reason)


# --- the interaction loop --------------------------------------------------------------


class ExploreState(str, Enum):
    WAITING_FOR_OPERATOR = "waiting_for_operator"
    READING_POINTING = "reading_pointing"
    EXPLORING = "exploring"


@dataclass(frozen=True, eq=False)
class PointingDirection:
    """A pointing gesture as the controller takes it: ``v`` (2,) and the operator's position
    ``operator_xy`` (2,), both in the robot frame at the time it is read; ``since`` is when
    the gesture began (``Event.since``), so a gesture held over many frames counts once."""

    v: np.ndarray
    operator_xy: np.ndarray
    since: float | None = None

    @classmethod
    def from_event(cls, event: Event) -> PointingDirection | None:
        """From an event whose payload holds ``direction`` (vx, vy) and ``operator_xy``
        (x, y), robot frame; None when either is missing, malformed or not finite."""
        try:
            v = _point("direction", event.payload["direction"])
            operator = _point("operator_xy", event.payload["operator_xy"])
        except (KeyError, TypeError, ValueError):
            return None
        direction = cls(v, operator, event.since)
        return direction if _usable(direction) else None


@dataclass(frozen=True, eq=False)
class ExploreInputs:
    """What the controller sees in one step.

    ``operator_seen``: a person to interact with is in view (the seed: legs and face
    detected together). ``pointing``: a pointing gesture this frame, or None. ``task``: the
    status of the navigation the controller's last :class:`NavigateTo` started (None until
    the robot reports one). ``robot_pose``: (x, y, yaw) in the grid's frame. ``grid``: the
    latest map, needed when a goal is chosen.
    """

    operator_seen: bool = False
    pointing: PointingDirection | None = None
    task: TaskStatus | None = None
    robot_pose: Pose = (0.0, 0.0, 0.0)
    grid: OccupancyGrid | None = None


class ExploreConfig(BaseModel):
    """Timeouts, frontier extraction and goal weighting of :class:`ExploreController`."""

    model_config = ConfigDict(extra="forbid")

    pointing_timeout: float | None = Field(
        default=15.0, gt=0.0, description="Seconds to wait for a usable pointing gesture; None waits forever."
    )
    goal_timeout: float | None = Field(
        default=120.0, gt=0.0, description="Seconds a goal may take before it is cancelled; None never."
    )
    interrupt_on_operator: bool = Field(
        default=True, description="Stop exploring when an operator comes into view (the seed's manager)."
    )
    interrupt_grace: float = Field(
        default=3.0, ge=0.0, description="Seconds after a goal is sent during which no operator interrupts."
    )
    max_legs: int = Field(
        default=1, ge=1, description="Goals chosen in a row along one pointing line before waiting again."
    )
    min_frontier_size: int = Field(default=3, ge=1, description="Smallest frontier cluster, in cells.")
    connectivity: Literal[4, 8] = Field(default=4, description="Neighbours that make a free cell a frontier.")
    edge_is_unknown: bool = Field(default=False, description="Whether beyond the grid's edge is unexplored.")
    line_scale: float = Field(default=1.0, gt=0.0, description="Metres of d_Gv that divide a weight by e.")
    robot_scale: float = Field(default=2.0, gt=0.0, description="Metres of d_λR that divide a weight by e.")
    half_plane: Literal["robot", "operator"] = Field(
        default="robot", description="Which line bounds the half-plane goals must lie in."
    )


@dataclass(frozen=True)
class Transition:
    """One row of the controller's table: in ``source``, ``trigger`` leads to ``dest``."""

    source: ExploreState
    trigger: str
    dest: ExploreState
    commands: str = ""


_W, _R, _E = ExploreState.WAITING_FOR_OPERATOR, ExploreState.READING_POINTING, ExploreState.EXPLORING

#: Every transition :class:`ExploreController` makes; ``commands`` says what it emits.
TRANSITIONS: tuple[Transition, ...] = (
    Transition(_W, "operator_seen", _R),
    Transition(_R, "operator_lost", _W),
    Transition(_R, "pointing_timeout", _W),
    Transition(_R, "goal_chosen", _E, "NavigateTo"),
    Transition(_R, "no_goal", _R),
    Transition(_E, "arrived", _W),
    Transition(_E, "next_leg", _E, "NavigateTo"),
    Transition(_E, "failed", _W, "Stop"),
    Transition(_E, "goal_timeout", _W, "Cancel, Stop"),
    Transition(_E, "operator_appeared", _R, "Cancel, Stop"),
)

_TABLE = {(row.source, row.trigger): row for row in TRANSITIONS}


@dataclass
class _Line:
    """The pointing line of the current direction, in the grid's frame."""

    v: np.ndarray
    operator_xy: np.ndarray
    legs: int = 0


def _usable(pointing: PointingDirection) -> bool:
    v = np.asarray(pointing.v, dtype=float)
    operator = np.asarray(pointing.operator_xy, dtype=float)
    if v.shape != (2,) or operator.shape != (2,):
        return False
    return bool(np.all(np.isfinite(v)) and np.all(np.isfinite(operator)) and np.hypot(*v) > 1e-9)


class ExploreController:
    """The pointing-to-explore loop: find an operator, read where they point, explore that
    way.

    Call :meth:`step` once per frame with that frame's :class:`ExploreInputs` and time; it
    returns the commands to send and the state after the step, and never reads a clock.
    :attr:`reason` says in words what the last transition was for (why no goal was chosen,
    why exploring ended); :attr:`choice` keeps the last goal choice with every goal's score.

    - waiting_for_operator → reading_pointing as soon as an operator is seen;
    - reading_pointing → waiting_for_operator when the operator is lost or no usable
      gesture comes within ``pointing_timeout``; → exploring with a ``NavigateTo`` when a
      pointing gesture chooses a goal; when it chooses none (no map, no frontier, none on
      the pointed side) the robot stays put, still reading, and that gesture is not
      tried again, a new one is awaited;
    - exploring → waiting_for_operator on arrival (after ``max_legs`` goals along the same
      line; before that the next goal is chosen on the new map), on failure (``Stop``) or
      after ``goal_timeout`` (``Cancel``, ``Stop``); → reading_pointing with ``Cancel``,
      ``Stop`` when an operator comes into view (was not seen the step before) once
      ``interrupt_grace`` has passed: the seed's manager stopping exploration "in favor of
      another interaction". The operator who just pointed, still in view, does not count.

    Losing the operator while exploring does not stop the robot: exploring is autonomous
    navigation, not teleoperation.
    """

    def __init__(self, config: ExploreConfig | None = None) -> None:
        self.config = config or ExploreConfig()
        self.reset()

    def reset(self) -> None:
        self.state = ExploreState.WAITING_FOR_OPERATOR
        self.reason = "waiting for an operator"
        self.choice: GoalChoice | None = None
        self.goal: FrontierGoal | None = None
        self.last_transition: Transition | None = None
        self._entered = 0.0
        self._goal_sent = 0.0
        self._seen_before = False
        self._rejected_since: float | None = None
        self._line: _Line | None = None

    def _go(self, trigger: str, t: float, reason: str) -> None:
        row = _TABLE[(self.state, trigger)]
        if row.dest != self.state:
            self._entered = t
        self.state = row.dest
        self.reason = reason
        self.last_transition = row

    def _choose(self, inputs: ExploreInputs, line: _Line) -> GoalChoice | None:
        if inputs.grid is None:
            return None
        config = self.config
        goals = frontier_goals(
            inputs.grid,
            min_size=config.min_frontier_size,
            connectivity=config.connectivity,
            edge_is_unknown=config.edge_is_unknown,
        )
        return choose_goal(
            goals,
            line.v,
            line.operator_xy,
            inputs.robot_pose[:2],
            line_scale=config.line_scale,
            robot_scale=config.robot_scale,
            half_plane=config.half_plane,
        )

    def _send(self, choice: GoalChoice, line: _Line, t: float) -> list[Command]:
        assert choice.goal is not None
        self.goal = choice.goal
        self._goal_sent = t
        line.legs += 1
        return [NavigateTo(x=choice.goal.x, y=choice.goal.y)]

    def step(self, inputs: ExploreInputs, t: float) -> tuple[list[Command], ExploreState]:
        """Commands for this step and the state after it."""
        self.last_transition = None
        commands: list[Command] = []
        if self.state is ExploreState.WAITING_FOR_OPERATOR:
            if inputs.operator_seen:
                self._rejected_since = None
                self._go("operator_seen", t, "operator in view: waiting for a pointing gesture")
        elif self.state is ExploreState.READING_POINTING:
            commands = self._read(inputs, t)
        else:
            commands = self._explore(inputs, t)
        self._seen_before = inputs.operator_seen
        return commands, self.state

    def _read(self, inputs: ExploreInputs, t: float) -> list[Command]:
        timeout = self.config.pointing_timeout
        pointing = inputs.pointing
        if not inputs.operator_seen:
            self._go("operator_lost", t, "operator lost before pointing")
        elif pointing is not None and (pointing.since is None or pointing.since != self._rejected_since):
            if not _usable(pointing):
                self._rejected_since = pointing.since
                self._go("no_goal", t, "no goal: the pointing direction is not a finite, non-zero vector")
                return []
            pose = inputs.robot_pose
            line = _Line(
                robot_vector_to_map(pose, pointing.v), robot_point_to_map(pose, pointing.operator_xy)
            )
            choice = self._choose(inputs, line)
            self.choice = choice
            if choice is None or choice.goal is None:
                self._rejected_since = pointing.since
                why = "no map yet" if choice is None else choice.reason
                self._go("no_goal", t, f"no goal in the pointed direction: {why}")
                return []
            self._line = line
            commands = self._send(choice, line, t)
            self._go("goal_chosen", t, f"exploring: {choice.reason}")
            return commands
        elif timeout is not None and t - self._entered >= timeout:
            self._go("pointing_timeout", t, f"no usable pointing gesture within {timeout:g} s")
        return []

    def _explore(self, inputs: ExploreInputs, t: float) -> list[Command]:
        config = self.config
        status = inputs.task
        if status is TaskStatus.SUCCEEDED:
            line = self._line
            if line is not None and line.legs < config.max_legs:
                choice = self._choose(inputs, line)
                if choice is not None and choice.goal is not None:
                    self.choice = choice
                    commands = self._send(choice, line, t)
                    self._go("next_leg", t, f"goal reached, next along the same line: {choice.reason}")
                    return commands
            self._finish("arrived", t, "goal reached")
            return []
        if status in (TaskStatus.FAILED, TaskStatus.CANCELLED):
            self._finish("failed", t, f"navigation {status.value}: the goal could not be reached")
            return [Stop()]
        if config.goal_timeout is not None and t - self._goal_sent >= config.goal_timeout:
            self._finish("goal_timeout", t, f"goal not reached within {config.goal_timeout:g} s")
            return [Cancel(), Stop()]
        appeared = inputs.operator_seen and not self._seen_before
        if config.interrupt_on_operator and appeared and t - self._goal_sent >= config.interrupt_grace:
            self._rejected_since = None
            self._finish("operator_appeared", t, "an operator came into view: asking for a new direction")
            return [Cancel(), Stop()]
        return []

    def _finish(self, trigger: str, t: float, reason: str) -> None:
        self.goal = None
        self._line = None
        self._go(trigger, t, reason)
