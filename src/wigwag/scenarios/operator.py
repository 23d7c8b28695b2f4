"""The simulated operator's side of an exploration run (:mod:`wigwag.scenarios.explore`):
the directions they point, read into what the controller takes, from a script, a policy
or a recognised pose.

Every direction is in the robot frame (REP 103: x forward, y left).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable

import numpy as np
from scipy import ndimage

from wigwag.control.explore import PointingDirection, Pose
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
from wigwag.robots.grid import UNKNOWN, OccupancyGrid
from wigwag.robots.world import World
from wigwag.scenarios.explore_map import reachable_free
from wigwag.skeletons import MP_HAND21
from wigwag.types import Skeleton

__all__ = [
    "DIRECTION_NAMES",
    "Direction",
    "OperatorPolicy",
    "as_pointing",
    "operator_pointing_at_largest_unexplored",
    "pointing_from_skeleton",
]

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
