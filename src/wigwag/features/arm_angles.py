"""The four arm joint angles of the angle templates, in the convention of their source's
code (seed 000, docs/seeds.md).

For a joint J with neighbours A and B, ``v1 = A - J`` and ``v2 = B - J`` in pixel
coordinates (x right, y down), and

    angle = degrees(atan2(v1 · v2, v1 × v2)) + 180,   v1 × v2 = v1x·v2y − v1y·v2x

which lies in [0, 360). The thesis' gestures.yaml values assume exactly this (its thesis'
equation 1 swaps the arguments). Shoulder: A = neck, B = elbow. Elbow: A = shoulder,
B = wrist. For the right arm of a person facing the camera: arm down 180, straight out
sideways 90, straight up 0; a straight elbow is 90 and a forearm raised from an arm held
out is 0. The left arm mirrors this: left = (180 − right) mod 360.
"""

from __future__ import annotations

import math

import numpy as np

from wigwag import jit
from wigwag.skeletons import joint_sources, joints
from wigwag.types import Layout, Skeleton

__all__ = [
    "ANGLE_CONVENTIONS",
    "ARM_ANGLE_NAMES",
    "ARM_FEATURE_SETS",
    "ARM_JOINT_NAMES",
    "BODY_FRAME_JOINT_NAMES",
    "arm_angle_features",
    "arm_angles",
    "arm_angles_from_joints",
    "arm_feature_vector",
    "arm_joints_for_angles",
    "arm_points",
    "arm_shape_features",
    "body_frame_arm_angles",
    "body_frame_points",
    "image_arm_angle_row",
    "joint_angle",
    "pose_arm_angles",
    "pose_arm_points",
    "skeleton_arm_angles",
    "skeleton_arm_points",
]

#: Column order of every arm-angle array.
ARM_ANGLE_NAMES = ("right_shoulder", "right_elbow", "left_shoulder", "left_elbow")

#: The seven joints the four angles need, in the row order of :func:`arm_angles_from_joints`.
ARM_JOINT_NAMES = (
    "neck",
    *(f"{side}_{joint}" for side in ("right", "left") for joint in ("shoulder", "elbow", "wrist")),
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

    Coordinates must share one scale on both axes (pixels, or any isotropic unit). Fewer
    than :data:`wigwag.jit.BATCH_ROWS` sets of joints (a live frame) take a scalar Python
    path that never loads numba; batches run compiled (:mod:`wigwag.jit`), or as numpy when
    the JIT is off. The scalar and compiled paths give bit-identical angles (both call the
    C library's atan2); numpy's form agrees to the bit too, except on a CPU with AVX-512,
    where numpy's own arctan2 kernel rounds differently and the angles differ in the last
    few bits.
    """
    points = np.asarray(points, dtype=float)
    if points.shape[-2:] == (len(ARM_JOINT_NAMES), 2):
        rows = points.reshape(-1, len(ARM_JOINT_NAMES), 2)
        if len(rows) < jit.BATCH_ROWS:
            return np.array(_scalar_arm_angles(rows.tolist())).reshape(*points.shape[:-2], len(_TRIPLES))
        if jit.ENABLED:
            angles: np.ndarray = _ARM_ANGLES.compiled(np.ascontiguousarray(rows))
            return angles.reshape(*points.shape[:-2], len(_TRIPLES))
    return _reference_arm_angles(points)


def _reference_arm_angles(points: np.ndarray) -> np.ndarray:
    """The numpy form, through :func:`joint_angle`: the reference the others are tested against."""
    return np.stack(
        [joint_angle(points[..., v, :], points[..., a, :], points[..., b, :]) for v, a, b in _TRIPLES],
        axis=-1,
    )


def _scalar_arm_angles(rows: list[list[list[float]]]) -> list[list[float]]:
    """:func:`joint_angle` for the four triples over Python floats, per set of joints (7, 2):
    the kernel's operations in the same order, so the same bits, without numba."""
    result = []
    for row in rows:
        angles = []
        for v, a, b in _TRIPLES:
            vx, vy = row[v]
            x1, y1 = row[a][0] - vx, row[a][1] - vy
            x2, y2 = row[b][0] - vx, row[b][1] - vy
            # hypot(x, y) == 0 exactly when both are 0 (NaN is not 0): a zero-length ray.
            if (x1 == 0.0 and y1 == 0.0) or (x2 == 0.0 and y2 == 0.0):
                angles.append(math.nan)
            else:
                angles.append(
                    (math.degrees(math.atan2(x1 * x2 + y1 * y2, x1 * y2 - y1 * x2)) + 180.0) % 360.0
                )
        result.append(angles)
    return result


def _arm_angles_kernel(points: np.ndarray) -> np.ndarray:
    """:func:`joint_angle` for the four triples of rows of joints (N, 7, 2), as loops for
    numba: the same operations in the same order, so the same bits."""
    result = np.empty((points.shape[0], len(_TRIPLES)))
    for i in range(points.shape[0]):
        for k in range(len(_TRIPLES)):
            v, a, b = _TRIPLES[k]
            x1, y1 = points[i, a, 0] - points[i, v, 0], points[i, a, 1] - points[i, v, 1]
            x2, y2 = points[i, b, 0] - points[i, v, 0], points[i, b, 1] - points[i, v, 1]
            dot = x1 * x2 + y1 * y2
            cross = x1 * y2 - y1 * x2
            if np.hypot(x1, y1) == 0 or np.hypot(x2, y2) == 0:
                result[i, k] = np.nan
            else:
                result[i, k] = (np.degrees(np.arctan2(dot, cross)) + 180.0) % 360.0
    return result


_ARM_ANGLES = jit.Kernel(_arm_angles_kernel)


def arm_angles(skeleton: Skeleton) -> np.ndarray:
    """The four arm angles of one skeleton, in :data:`ARM_ANGLE_NAMES` order.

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


#: How arm angles are measured: ``image`` is the templates' own, in the camera image;
#: ``body`` is the same four angles in the person's own frontal plane, the same whichever
#: way the person faces the camera (see :func:`body_frame_points`).
ANGLE_CONVENTIONS = ("image", "body")

#: The joints the body frame needs: the arms' seven, then the hips (for "down").
BODY_FRAME_JOINT_NAMES = (*ARM_JOINT_NAMES, "right_hip", "left_hip")


def _unit(v: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit: np.ndarray = np.where(norm > 1e-9, v / norm, np.nan)
    return unit


def body_frame_points(points: np.ndarray) -> np.ndarray:
    """The arm joints (..., 7, 2) in the person's frontal plane, from 3D joints (..., 9, 3)
    in :data:`BODY_FRAME_JOINT_NAMES` order (y down, any metric or isotropic unit).

    The frame's x axis runs from the right shoulder to the left one; its y axis is "down
    the body", from the shoulders' midpoint to the hips' midpoint, made square to x; each
    joint is projected onto that plane. For a person squarely facing the camera this is the
    image itself, so the angles are the image convention's; turned away, side-on or filmed
    from above, they stay what the person does. Without hips, "down" is the coordinate
    system's +y (MediaPipe's world landmarks, like the image, have y pointing down).
    """
    xyz = np.asarray(points, dtype=float)
    if xyz.shape[-2:] != (len(BODY_FRAME_JOINT_NAMES), 3):
        raise ValueError(
            f"body-frame joints must be (..., {len(BODY_FRAME_JOINT_NAMES)}, 3), got {xyz.shape}"
        )
    right_shoulder, left_shoulder = xyz[..., 1, :], xyz[..., 4, :]
    across = _unit(left_shoulder - right_shoulder)
    hips = 0.5 * (xyz[..., 7, :] + xyz[..., 8, :])
    down = hips - 0.5 * (right_shoulder + left_shoulder)
    gravity = np.broadcast_to(np.array([0.0, 1.0, 0.0]), down.shape)
    down = np.where(np.isfinite(down).all(axis=-1, keepdims=True), down, gravity)
    down = _unit(down - (down * across).sum(axis=-1, keepdims=True) * across)
    arms = xyz[..., : len(ARM_JOINT_NAMES), :]
    planar: np.ndarray = np.stack(
        [(arms * across[..., None, :]).sum(axis=-1), (arms * down[..., None, :]).sum(axis=-1)], axis=-1
    )
    return planar


def body_frame_arm_angles(points: np.ndarray) -> np.ndarray:
    """The four arm angles (..., 4) measured in the person's frontal plane, from 3D
    joints (..., 9, 3) in :data:`BODY_FRAME_JOINT_NAMES` order (see :func:`body_frame_points`)."""
    return arm_angles_from_joints(body_frame_points(points))


def skeleton_arm_points(skeleton: Skeleton, convention: str = "image") -> np.ndarray:
    """The seven arm joints (7, 2) of one skeleton in ``convention``'s plane: ``image``
    (pixel-proportional image points) or ``body`` (the person's frontal plane).

    ``body`` uses the skeleton's metric world landmarks when it has them (MediaPipe Pose);
    otherwise its image points with z = 0, which still undoes a tilted or rolled camera but
    not a person turned away from it.
    """
    if convention == "image":
        return arm_points(skeleton)
    _check_convention(convention)
    if skeleton.world is not None:
        xyz = joints(skeleton.layout, skeleton.world, BODY_FRAME_JOINT_NAMES)
    else:
        flat = (
            joints(skeleton.layout, skeleton.points[:, :2], BODY_FRAME_JOINT_NAMES) * skeleton.pixel_scale()
        )
        xyz = np.concatenate([flat, np.zeros((*flat.shape[:-1], 1))], axis=-1)
    return body_frame_points(xyz)


def skeleton_arm_angles(skeleton: Skeleton, convention: str = "image") -> np.ndarray:
    """The four angles of one skeleton in ``convention`` (see :func:`skeleton_arm_points`).

    ``image`` angles (a live frame's) are :func:`image_arm_angle_row`'s, bit-identical to
    :func:`arm_angles_from_joints` of :func:`arm_points`.
    """
    if convention != "image":
        _check_convention(convention)
        return np.array(body_arm_angle_row(skeleton))
    return np.array(image_arm_angle_row(skeleton))


def body_arm_angle_row(skeleton: Skeleton) -> list[float]:
    """One skeleton's four ``body`` angles as Python floats: :func:`body_frame_points` and
    :func:`arm_angles_from_joints` of :func:`skeleton_arm_points` over the joints' rows, the
    same operations in the same order, so the same bits. In a run the numpy form on one
    skeleton took 0.45 ms a frame (a dozen small array calls with cold caches)."""
    if skeleton.world is not None:
        rows, scale = np.asarray(skeleton.world, dtype=float).tolist(), None
    else:
        rows, scale = skeleton.points[:, :2].tolist(), skeleton.pixel_factors()
    xyz = []
    for source in joint_sources(skeleton.layout, BODY_FRAME_JOINT_NAMES):
        if source is None:
            xyz.append([math.nan] * 3)
            continue
        a, b = rows[source[0]], rows[source[1]]
        joint = list(a) if source[0] == source[1] else [(x + y) / 2.0 for x, y in zip(a, b, strict=True)]
        if scale is not None:
            joint = [joint[0] * scale[0], joint[1] * scale[1], 0.0]
        xyz.append(joint)
    return _scalar_arm_angles([_scalar_body_frame(xyz)])[0]


def _dot3(u: list[float], v: list[float]) -> float:
    total = 0.0  # numpy's sum of three starts from 0.0 too (a -0.0 sum is 0.0)
    for x, y in zip(u, v, strict=True):
        total += x * y
    return total


def _unit3(v: list[float]) -> list[float]:
    norm = math.sqrt(_dot3(v, v))
    return [x / norm for x in v] if norm > 1e-9 else [math.nan] * 3


def _scalar_body_frame(xyz: list[list[float]]) -> list[list[float]]:
    """:func:`body_frame_points` of one set of joints (9, 3) over Python floats."""
    right_shoulder, left_shoulder = xyz[1], xyz[4]
    across = _unit3([lft - rgt for lft, rgt in zip(left_shoulder, right_shoulder, strict=True)])
    down = [
        0.5 * (h1 + h2) - 0.5 * (rgt + lft)
        for h1, h2, rgt, lft in zip(xyz[7], xyz[8], right_shoulder, left_shoulder, strict=True)
    ]
    if not all(math.isfinite(x) for x in down):
        down = [0.0, 1.0, 0.0]
    along = _dot3(down, across)
    down = _unit3([d - along * a for d, a in zip(down, across, strict=True)])
    return [[_dot3(joint, across), _dot3(joint, down)] for joint in xyz[: len(ARM_JOINT_NAMES)]]


def image_arm_angle_row(skeleton: Skeleton) -> list[float]:
    """One skeleton's four ``image`` angles as Python floats, computed over the joints'
    rows: right after the estimator the caches are cold, and there a dozen numpy calls on
    seven joints cost several times the arithmetic. Bit-identical to
    :func:`arm_angles_from_joints` of :func:`arm_points`."""
    rows = skeleton.points.tolist()
    sx, sy = skeleton.pixel_factors()
    arm: list[list[float]] = []
    for source in joint_sources(skeleton.layout, ARM_JOINT_NAMES):
        if source is None:
            arm.append([math.nan, math.nan])
            continue
        a, b = source
        if a == b:
            x, y = rows[a][0], rows[a][1]
        else:
            x, y = (rows[a][0] + rows[b][0]) / 2.0, (rows[a][1] + rows[b][1]) / 2.0
        arm.append([x * sx, y * sy])
    return _scalar_arm_angles([arm])[0]


def _check_convention(convention: str) -> None:
    if convention not in ANGLE_CONVENTIONS:
        raise ValueError(
            f"unknown angle convention {convention!r}; choose from {', '.join(ANGLE_CONVENTIONS)}"
        )


def pose_arm_points(
    layout: Layout, points: np.ndarray, convention: str = "image", world: np.ndarray | None = None
) -> np.ndarray:
    """The arm joints (N, 7, 2) of rows of image keypoints (N, J, 2) in ``layout`` (a
    dataset, one scale on both axes) in ``convention``'s plane: ``image`` from them;
    ``body`` from the rows' 3D ``world`` keypoints (N, J, 3) when given, else from the
    image keypoints with z = 0."""
    points = np.asarray(points, dtype=float)[..., :2]
    if convention == "image":
        return joints(layout, points, ARM_JOINT_NAMES)
    _check_convention(convention)
    if world is None:
        world = np.concatenate([points, np.zeros((*points.shape[:-1], 1))], axis=-1)
    return body_frame_points(joints(layout, np.asarray(world, dtype=float), BODY_FRAME_JOINT_NAMES))


def pose_arm_angles(
    layout: Layout, points: np.ndarray, convention: str = "image", world: np.ndarray | None = None
) -> np.ndarray:
    """The four angles (N, 4) of rows of keypoints in ``convention`` (see :func:`pose_arm_points`)."""
    return arm_angles_from_joints(pose_arm_points(layout, points, convention, world))
