"""The map of an exploration run (``wigwag explore --out``): the trajectory plot of the
simulator plus where the operator pointed each time the robot asked.

Only this module (and the simulator's renderer) loads matplotlib, when a picture is asked for.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.lines import Line2D

from wigwag.control.explore import robot_point_to_map
from wigwag.robots.sim import SimRobot
from wigwag.robots.sim_render import trajectory_figure
from wigwag.scenarios.explore_records import ExplorationResult

__all__ = ["POINTING_GID", "PointingMark", "draw_pointings", "pointing_marks", "render_exploration_png"]

#: The gid of every artist :func:`draw_pointings` adds (tests find them by it).
POINTING_GID = "pointing"
#: How far (m) a pointing that chose no goal is drawn along its ray.
_RAY_M = 1.3


@dataclass(frozen=True)
class PointingMark:
    """Where the operator pointed, on the map (metres, map frame).

    ``origin`` is where the pointing ray starts (the operator), ``direction`` its unit
    direction; ``target`` is the point of the ray the chosen goal lies nearest to (seed
    003's foot H + λv, equation 1), and ``goal`` (x, y) and ``number`` that goal; all three
    are None for a pointing that chose no goal (``outcome``: ``no_goal``, ``unusable_pointing``).
    ``request`` is the pointing request's number.
    """

    request: int
    origin: tuple[float, float]
    direction: tuple[float, float]
    target: tuple[float, float] | None
    goal: tuple[float, float] | None
    number: int | None
    outcome: str


def _unit(v: Sequence[float]) -> np.ndarray:
    vector = np.asarray(v, dtype=float)
    unit: np.ndarray = vector / float(np.linalg.norm(vector))
    return unit


def pointing_marks(result: ExplorationResult) -> list[PointingMark]:
    """One mark per goal sent (each leg of a pointing has its own) and one per pointing
    that chose none, in time order; requests without a usable pointing have none."""
    marks: list[tuple[float, PointingMark]] = []
    for goal in result.goals:
        origin, direction = np.asarray(goal.operator_map), _unit(goal.v_map)
        foot = origin + float((np.asarray(goal.goal) - origin) @ direction) * direction
        mark = PointingMark(
            request=goal.request,
            origin=(float(origin[0]), float(origin[1])),
            direction=(float(direction[0]), float(direction[1])),
            target=(float(foot[0]), float(foot[1])),
            goal=goal.goal,
            number=goal.number,
            outcome="goal",
        )
        marks.append((goal.t, mark))
    for request in result.requests:
        if request.outcome == "goal" or request.v_map is None or request.operator_xy is None:
            continue
        origin = robot_point_to_map(request.robot_pose, request.operator_xy)
        direction = _unit(request.v_map)
        mark = PointingMark(
            request=request.number,
            origin=(float(origin[0]), float(origin[1])),
            direction=(float(direction[0]), float(direction[1])),
            target=None,
            goal=None,
            number=None,
            outcome=request.outcome,
        )
        marks.append((request.t, mark))
    return [mark for _, mark in sorted(marks, key=lambda item: (item[0], item[1].request))]


def draw_pointings(ax: Any, marks: Sequence[PointingMark]) -> list[Line2D]:
    """Draw each pointing on ``ax``: the operator where the ray starts (a green triangle),
    the ray, the pointed target (a gold star) and a dotted line on to the goal chosen; a
    pointing that chose no goal as a short dashed ray. Returns legend handles for them."""
    for mark in marks:
        ox, oy = mark.origin
        if mark.target is not None and mark.goal is not None:
            tx, ty = mark.target
            ax.plot([ox, tx], [oy, ty], color="tab:green", lw=1.6, zorder=4, gid=POINTING_GID)
            ax.plot([tx, mark.goal[0]], [ty, mark.goal[1]], ":", color="tab:purple", lw=1.0, zorder=4,
                    gid=POINTING_GID)  # fmt: skip
            ax.plot(tx, ty, "*", color="gold", mec="black", mew=0.6, ms=11, zorder=6, gid=POINTING_GID)
            ax.plot(*mark.goal, "o", color="tab:purple", mec="black", ms=5, zorder=6, gid=POINTING_GID)
        else:
            dx, dy = mark.direction
            ray = ([ox, ox + _RAY_M * dx], [oy, oy + _RAY_M * dy])
            ax.plot(*ray, "--", color="yellowgreen", lw=1.2, zorder=4, gid=POINTING_GID)
        ax.plot(ox, oy, "^", color="tab:green", mec="black", mew=0.6, ms=8, zorder=6, gid=POINTING_GID)
    return [
        Line2D(
            [],
            [],
            marker="^",
            color="tab:green",
            mec="black",
            ls="",
            label="operator (pointing ray's origin)",
        ),
        Line2D([], [], color="tab:green", lw=1.6, label="pointing ray"),
        Line2D([], [], marker="*", color="gold", mec="black", ms=11, ls="", label="pointed target (H + λv)"),
        Line2D([], [], marker="o", color="tab:purple", mec="black", ls=":", label="goal chosen"),
        Line2D([], [], color="yellowgreen", lw=1.2, ls="--", label="pointing that chose no goal"),
    ]


def render_exploration_png(
    robot: SimRobot,
    result: ExplorationResult,
    path: str | os.PathLike[str],
    *,
    title: str | None = None,
) -> Path:
    """Write the run's map to ``path``: the simulator's trajectory plot (what the robot
    knows, its path), with every pointing of :func:`pointing_marks` drawn on it and in
    the legend; the run's ``reason`` goes under the title."""
    fig = trajectory_figure(robot, title=title, status_text=result.reason)
    (ax,) = fig.axes
    handles = draw_pointings(ax, pointing_marks(result))
    trajectory_handles, _ = ax.get_legend_handles_labels()
    # Beside the map, not on it: the map is full of the marks the legend explains.
    ax.legend(
        handles=[*trajectory_handles, *handles], loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7
    )
    out = Path(path)
    fig.savefig(out, bbox_inches="tight")
    return out
