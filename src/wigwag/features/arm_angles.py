"""The four arm joint angles of seed 000, in its code's convention.

For a joint J with neighbours A and B, ``v1 = A - J`` and ``v2 = B - J`` in pixel
coordinates (x right, y down), and

    angle = degrees(atan2(v1 · v2, v1 × v2)) + 180,   v1 × v2 = v1x·v2y − v1y·v2x

which lies in [0, 360). Seed 000's gestures.yaml values assume exactly this (its thesis'
equation 1 swaps the arguments). Shoulder: A = neck, B = elbow. Elbow: A = shoulder,
B = wrist. For the right arm of a person facing the camera: arm down 180, straight out
sideways 90, straight up 0; a straight elbow is 90 and a forearm raised from an arm held
out is 0. The left arm mirrors this: left = (180 − right) mod 360.
"""

from __future__ import annotations

import numpy as np

from wigwag.skeletons import joints
from wigwag.types import Skeleton

__all__ = [
    "ARM_ANGLE_NAMES",
    "ARM_JOINT_NAMES",
    "arm_angles",
    "arm_angles_from_joints",
    "arm_joints_for_angles",
    "joint_angle",
]

#: Column order of every arm-angle array.
ARM_ANGLE_NAMES = ("right_shoulder", "right_elbow", "left_shoulder", "left_elbow")

#: The seven joints the four angles need, in the row order of :func:`arm_angles_from_joints`.
ARM_JOINT_NAMES = (
    "neck",
    "right_shoulder",
    "right_elbow",
    "right_wrist",
    "left_shoulder",
    "left_elbow",
    "left_wrist",
)

# (vertex, first neighbour, second neighbour) as rows of ARM_JOINT_NAMES, per angle.
_TRIPLES = ((1, 0, 2), (2, 1, 3), (4, 0, 5), (5, 4, 6))


def joint_angle(vertex: np.ndarray, first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Angle at ``vertex`` between the rays to ``first`` and ``second`` (..., 2), in [0, 360).

    NaN where any point is NaN or a ray has zero length.
    """
    v1 = np.asarray(first, dtype=float) - vertex
    v2 = np.asarray(second, dtype=float) - vertex
    dot = v1[..., 0] * v2[..., 0] + v1[..., 1] * v2[..., 1]
    cross = v1[..., 0] * v2[..., 1] - v1[..., 1] * v2[..., 0]
    degenerate = (np.hypot(v1[..., 0], v1[..., 1]) == 0) | (np.hypot(v2[..., 0], v2[..., 1]) == 0)
    angle = np.mod(np.degrees(np.arctan2(dot, cross)) + 180.0, 360.0)
    return np.where(degenerate, np.nan, angle)


def arm_angles_from_joints(points: np.ndarray) -> np.ndarray:
    """Four arm angles (..., 4) from joints (..., 7, 2) in :data:`ARM_JOINT_NAMES` order.

    Coordinates must share one scale on both axes (pixels, or any isotropic unit).
    """
    points = np.asarray(points, dtype=float)
    return np.stack(
        [joint_angle(points[..., v, :], points[..., a, :], points[..., b, :]) for v, a, b in _TRIPLES],
        axis=-1,
    )


def arm_angles(skeleton: Skeleton) -> np.ndarray:
    """Seed 000's four arm angles of one skeleton, in :data:`ARM_ANGLE_NAMES` order.

    Normalised coordinates are scaled back by the image size so that angles are the
    pixel-space ones; a layout without a neck gets the midpoint of the shoulders.
    A missing joint makes the angles that use it NaN.
    """
    xy = joints(skeleton.layout, skeleton.points[:, :2], ARM_JOINT_NAMES) * skeleton.pixel_scale()
    return arm_angles_from_joints(xy)


def _rotate(direction: np.ndarray, degrees: float) -> np.ndarray:
    rad = np.radians(degrees)
    c, s = np.cos(rad), np.sin(rad)
    return np.array([c * direction[0] - s * direction[1], s * direction[0] + c * direction[1]])


def arm_joints_for_angles(
    angles: np.ndarray,
    *,
    neck: tuple[float, float] = (0.0, 0.0),
    half_shoulder_width: float = 1.0,
    upper_arm: float = 1.3,
    forearm: float = 1.2,
) -> np.ndarray:
    """The inverse of :func:`arm_angles_from_joints` for an upright torso.

    Given the four angles, returns the seven joints (7, 2) of :data:`ARM_JOINT_NAMES` in the
    same isotropic y-down units, with the right shoulder at ``neck - half_shoulder_width``.
    Used to pose synthetic operators.
    """
    # From the definition, the signed angle from v1 to v2 (y down) is 270 - angle.
    angles = np.asarray(angles, dtype=float)
    neck_xy = np.asarray(neck, dtype=float)
    result = [neck_xy]
    for side, (shoulder_angle, elbow_angle) in ((-1.0, angles[:2]), (1.0, angles[2:])):
        shoulder = neck_xy + np.array([side * half_shoulder_width, 0.0])
        to_neck = (neck_xy - shoulder) / np.linalg.norm(neck_xy - shoulder)
        elbow = shoulder + upper_arm * _rotate(to_neck, 270.0 - shoulder_angle)
        to_shoulder = (shoulder - elbow) / np.linalg.norm(shoulder - elbow)
        wrist = elbow + forearm * _rotate(to_shoulder, 270.0 - elbow_angle)
        result += [shoulder, elbow, wrist]
    return np.stack(result)
