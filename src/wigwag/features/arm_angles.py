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
    "ARM_FEATURE_SETS",
    "ARM_JOINT_NAMES",
    "arm_angle_features",
    "arm_angles",
    "arm_angles_from_joints",
    "arm_feature_vector",
    "arm_joints_for_angles",
    "arm_points",
    "arm_shape_features",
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
    return arm_angles_from_joints(arm_points(skeleton))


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


def arm_points(skeleton: Skeleton) -> np.ndarray:
    """The seven joints of :data:`ARM_JOINT_NAMES` (7, 2), pixel-proportional (one scale on
    both axes), y down; what the arm classifier and the angles are computed from."""
    xy: np.ndarray = joints(skeleton.layout, skeleton.points[:, :2], ARM_JOINT_NAMES) * skeleton.pixel_scale()
    return xy


def arm_angle_features(points: np.ndarray) -> np.ndarray:
    """Sine and cosine of the four seed-000 angles (..., 8) from joints (..., 7, 2): the
    angles without their jump from 359 to 0."""
    radians = np.radians(arm_angles_from_joints(points))
    return np.concatenate([np.sin(radians), np.cos(radians)], axis=-1)


# Bones whose mean length is the body's unit: neck-shoulders, upper arms, forearms.
_BONES = ((0, 1), (1, 2), (2, 3), (0, 4), (4, 5), (5, 6))


def arm_shape_features(points: np.ndarray) -> np.ndarray:
    """The six arm joints relative to the neck (..., 12), over the mean length of the six
    bones: where the elbows and wrists are, which the angles alone do not say once an arm is
    foreshortened. The mean of six bones, not the shoulder width, is the unit, because a
    person turned sideways has almost no shoulder width."""
    xy = np.asarray(points, dtype=float)
    lengths = np.stack([np.linalg.norm(xy[..., a, :] - xy[..., b, :], axis=-1) for a, b in _BONES], axis=-1)
    with np.errstate(invalid="ignore"):
        unit = lengths.mean(axis=-1)
    unit = np.where(unit > 0, unit, np.nan)
    relative: np.ndarray = (xy[..., 1:, :] - xy[..., :1, :]) / unit[..., None, None]
    return relative.reshape(*xy.shape[:-2], 2 * (len(ARM_JOINT_NAMES) - 1))


#: Named descriptors of arm joints (..., 7, 2) for :func:`arm_feature_vector`.
ARM_FEATURE_SETS = {"angles": arm_angle_features, "arm_shape": arm_shape_features}


def arm_feature_vector(points: np.ndarray, names: tuple[str, ...] | list[str]) -> np.ndarray:
    """The named :data:`ARM_FEATURE_SETS` concatenated (..., F); NaN where a joint is missing."""
    unknown = [name for name in names if name not in ARM_FEATURE_SETS]
    if unknown or not names:
        raise KeyError(f"unknown arm feature sets {unknown}; known: {', '.join(ARM_FEATURE_SETS)}")
    points = np.asarray(points, dtype=float)
    if points.shape[-2:] != (len(ARM_JOINT_NAMES), 2):
        raise ValueError(f"arm joints must be (..., {len(ARM_JOINT_NAMES)}, 2), got {points.shape}")
    features: np.ndarray = np.concatenate([ARM_FEATURE_SETS[name](points) for name in names], axis=-1)
    return features
