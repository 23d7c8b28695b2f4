"""How fast a hand or a body moves between two frames, in its own sizes per second.

A static gesture is a hand held still, and the filter's fast path may ask for that
(``FilterConfig.sure_max_speed``). The speed is the median of the joints' displacements
between two frames, divided by the skeleton's size and the time between the frames: a
median, so that one joint MediaPipe misplaces does not make a still hand move, and over
the skeleton's size, so that a hand near the camera is not faster than the same hand far
away. The size is the palm (wrist to middle-finger MCP, :func:`wigwag.features.palm_size`'s
unit) for a hand, the shoulder width for a body. An unknown speed is NaN: one frame only,
too few joints seen in both frames, another person, a size of zero, or no time between
the frames. Callers must treat NaN as "not still".
"""

from __future__ import annotations

import math

import numpy as np

from wigwag.skeletons import MP_HAND21
from wigwag.types import Layout, Skeleton

__all__ = ["MIN_SHARED_JOINTS", "keypoint_speed", "skeleton_size", "skeleton_speed"]

#: Fewest joints seen in both frames for a speed: with fewer, the median is one joint's.
MIN_SHARED_JOINTS = 3
#: The two joints whose distance is a skeleton's size, by layout: a hand's palm, a body's
#: shoulders (every body layout names them).
_HAND_SIZE = ("wrist", "middle_finger_mcp")
_BODY_SIZE = ("left_shoulder", "right_shoulder")


def _size_joints(layout: Layout) -> tuple[str, str] | None:
    if layout == MP_HAND21:
        return _HAND_SIZE
    if all(joint in layout for joint in _BODY_SIZE):
        return _BODY_SIZE
    return None


def skeleton_size(points: np.ndarray, layout: Layout) -> float:
    """The size of one skeleton's points (J, 2 or 3; only x and y are read) in the same
    units: palm length for a hand, shoulder width for a body; NaN when a joint is missing,
    the two coincide, or the layout has neither."""
    joints = _size_joints(layout)
    if joints is None:
        return math.nan
    a, b = (np.asarray(points[layout.index(joint), :2], dtype=float) for joint in joints)
    size = float(np.hypot(*(a - b)))
    return size if math.isfinite(size) and size > 0.0 else math.nan


def keypoint_speed(previous: np.ndarray, current: np.ndarray, dt: float, *, size: float) -> float:
    """The median displacement of the joints present in both (J, D) point arrays, over
    ``size`` and ``dt`` seconds: sizes per second. NaN when fewer than
    :data:`MIN_SHARED_JOINTS` joints are in both, the shapes differ, or ``size`` or ``dt``
    is not a positive finite number."""
    previous, current = np.asarray(previous, dtype=float), np.asarray(current, dtype=float)
    if previous.shape != current.shape or previous.ndim != 2:
        return math.nan
    if not (math.isfinite(dt) and dt > 0.0 and math.isfinite(size) and size > 0.0):
        return math.nan
    shared = np.isfinite(previous).all(axis=1) & np.isfinite(current).all(axis=1)
    if int(shared.sum()) < MIN_SHARED_JOINTS:
        return math.nan
    moved = np.linalg.norm(current[shared] - previous[shared], axis=1)
    return float(np.median(moved)) / size / dt


def _image_xy(skeleton: Skeleton) -> np.ndarray:
    """x and y in one scale (pixel-proportional when the image size is known): a hand moving
    sideways in a wide image is not slower than one moving up."""
    sx, sy = skeleton.pixel_factors()
    xy: np.ndarray = skeleton.points[:, :2] * np.array([sx, sy])
    return xy


def skeleton_speed(previous: Skeleton | None, current: Skeleton | None, dt: float) -> float:
    """How fast ``current`` moved since ``previous``, ``dt`` seconds before, in its sizes per
    second (image x and y only: MediaPipe's depth is too noisy to tell still from moving).
    NaN (unknown) when either is None, their layouts differ, they are different tracked
    people, or :func:`keypoint_speed` cannot tell. The size is the mean of both frames'."""
    if previous is None or current is None or previous.layout != current.layout:
        return math.nan
    if (
        previous.track_id is not None
        and current.track_id is not None
        and previous.track_id != current.track_id
    ):
        return math.nan
    before, after = _image_xy(previous), _image_xy(current)
    size = (skeleton_size(before, current.layout) + skeleton_size(after, current.layout)) / 2.0
    return keypoint_speed(before, after, dt, size=size)
