"""The simulator's options: what each means (:class:`SimOptions`, the declaration its
options model and ``docs/robot_options.md`` are read from), checked when made."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Any

from wigwag.robots.base import MAX_COORDINATE, Option

__all__ = ["SimOptions"]

#: The start must be a position on a world's grid, as a world's own start is.
_ON_GRID: dict[str, Any] = {"ge": -MAX_COORDINATE, "le": MAX_COORDINATE, "allow_inf_nan": False}

#: The options that must be positive finite numbers.
_POSITIVE = (
    "max_linear",
    "max_angular",
    "max_linear_accel",
    "max_angular_accel",
    "stop_decel",
    "stop_angular_decel",
    "command_timeout",
    "goal_tolerance",
    "yaw_tolerance",
)


@dataclass(frozen=True, kw_only=True)
class SimOptions:
    """The keyword options of ``SimRobot`` (its world apart), each with its meaning and
    default; a limit that is not a positive finite number, or a start that is not finite,
    raises ValueError naming it."""

    max_linear: Annotated[float, Option("Clamp on the forward speed (m/s).")] = 0.5
    max_angular: Annotated[float, Option("Clamp on the turn rate (rad/s).")] = 1.5
    max_linear_accel: Annotated[
        float, Option("How fast the forward speed ramps toward the command (m/s²).")
    ] = 1.0
    max_angular_accel: Annotated[
        float, Option("How fast the turn rate ramps toward the command (rad/s²).")
    ] = 3.0
    stop_decel: Annotated[
        float, Option("Braking after a stop, a bad command or the command timeout (m/s²).")
    ] = 2.0
    stop_angular_decel: Annotated[float, Option("Braking of the turn rate (rad/s²).")] = 6.0
    command_timeout: Annotated[
        float,
        Option(
            "Seconds without a velocity command before the robot brakes, as a real base does "
            "(not while it navigates by itself)."
        ),
    ] = 1.0
    x: Annotated[float | None, Option("Start x (m); default: the world's start, else 0.", **_ON_GRID)] = None
    y: Annotated[float | None, Option("Start y (m); default: the world's start, else 0.", **_ON_GRID)] = None
    yaw: Annotated[
        float | None,
        Option("Start heading (rad, 0 = +x, counter-clockwise); default: the world's start, else 0."),
    ] = None
    arm_topic: Annotated[str, Option('Topic whose "pick_up D" / "drop_down" messages move parcels.')] = (
        "/control_arm"
    )
    plan_through_unknown: Annotated[
        bool,
        Option("Plan through unexplored cells as if free (exploration); false treats them as walls."),
    ] = True
    goal_tolerance: Annotated[float, Option("Distance (m) to a goal that counts as arrived.")] = 0.05
    yaw_tolerance: Annotated[float, Option("Heading error (rad) that counts as facing a goal's yaw.")] = 0.05
    trail_capacity: Annotated[
        int,
        Option(
            "States of the trajectory kept in memory (older ones are thinned, never dropped: "
            "a long run keeps its whole path, coarser)."
        ),
    ] = 20_000

    def __post_init__(self) -> None:
        for key in _POSITIVE:
            value = getattr(self, key)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{key} must be a positive finite number, got {value!r}")
        for key in ("x", "y", "yaw"):
            given = getattr(self, key)
            if given is not None and not math.isfinite(given):
                raise ValueError(f"{key} must be finite, got {given!r}")
