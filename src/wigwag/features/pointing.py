"""Pointing (seed 003, docs/seeds.md, section III.C): is the operator pointing, where, and
what that means on the robot's floor.

Three steps, each a pure function:

1. a ray in the camera's axes from two joints — :func:`hand_pointing_ray` (wrist → hand
   centre, the seed's definition, or wrist → index tip) and :func:`arm_pointing_ray`
   (shoulder → wrist, or elbow → wrist);
2. a detector that says whether the pose is a pointing one at all —
   :func:`detect_arm_pointing` (arm straight and raised away from the body) and
   :func:`detect_hand_pointing` (index open, the other fingers curled);
3. :func:`pointing_in_robot_frame`: the ray turned by a :class:`CameraMount` into the
   robot's frame and projected on the floor, giving the seed's 2D vector ``v`` and the
   operator's position ``(x_H, y_H)`` that exploration (:mod:`wigwag.control.explore`) needs.

Frames
------

*Camera (optical) axes*, those of images and of MediaPipe's world landmarks: x to the
image's right, y down, z away from the camera into the scene (MediaPipe: "the smaller the
value the closer the landmark is to the camera"). World landmarks are metres around the
hips' midpoint (pose) or the hand's centre (hands), so they give directions but not where
the person stands.

*Robot frame* (ROS REP 103, ``base_link``): x forward, y left, z up; yaw counter-clockwise
about z from x; a positive pitch turns x down towards the floor.

Mirror images: the camera faces the operator, who faces the robot, so left and right swap
between the two. A person pointing to their own right points to the robot's left; in a plain
(unflipped) camera image that arm reaches towards the image's left (smaller x), which the
mount turns into +y, the robot's left. Joint names are the person's own sides
(``right_wrist`` is their right wrist), as MediaPipe names them. A selfie preview flipped
horizontally before estimation reverses image x; say so with ``CameraMount(mirrored=True)``.

What 2D can give
----------------

Without depth (``source="image"``) the ray is the joints' displacement in the image plane
and its component along the optical axis is unknown; it is taken as zero, i.e. the arm is
assumed to point across the camera's view. Then the horizontal image component gives left or
right faithfully, but pointing towards or away from the camera (forwards or backwards for
the robot) cannot be seen: such a ray comes out short, mostly vertical, and is rejected or
reads as left/right noise. The vertical image component is the arm's elevation; with an
assumed hand height it gives how far away on the floor the operator points
(:attr:`RobotPointing.reach`), exact only when the arm really lies across the view.
MediaPipe's relative z (``source="image_depth"``) or world landmarks (``source="world"``)
restore the forward component.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from wigwag.features.hand import FINGERS, finger_margins, hand_points
from wigwag.skeletons import MP_HAND21, joints
from wigwag.types import Skeleton

__all__ = [
    "PALM_JOINTS",
    "CameraMount",
    "PointingDetection",
    "PointingRay",
    "RobotPointing",
    "Side",
    "Source",
    "arm_pointing_angles",
    "arm_pointing_ray",
    "body_image_x",
    "detect_arm_pointing",
    "detect_hand_pointing",
    "floor_reach",
    "hand_pointing_ray",
    "operator_position",
    "pointing_in_robot_frame",
]

Side = Literal["left", "right"]

#: Where a ray's coordinates come from: ``auto`` is ``world`` when the skeleton has world
#: landmarks, else ``image``; ``image_depth`` adds MediaPipe's relative z to the image points.
Source = Literal["auto", "world", "image", "image_depth"]

#: The joints whose mean is the hand's centre (the seed's "center of the hand").
PALM_JOINTS = ("wrist", "index_finger_mcp", "middle_finger_mcp", "ring_finger_mcp", "pinky_mcp")

# Optical axes (x right, y down, z ahead) to REP 103 axes of the same camera (x ahead, y left, z up).
_OPTICAL_TO_BODY = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])

# Shorter rays than this (in their source's unit) have no direction.
_EPS = 1e-9


@dataclass(frozen=True)
class CameraMount:
    """Where the camera sits on the robot, in the robot frame (REP 103).

    The defaults are the seed's set-up: a camera on the robot 1 m above the floor, level and
    facing forward, looking at an operator who stands in front of the robot facing it.
    ``horizontal_fov`` (radians) is only used to turn the operator's image column into a
    bearing; ``mirrored`` says the image was flipped horizontally before pose estimation.
    """

    x: float = 0.0
    y: float = 0.0
    z: float = 1.0
    yaw: float = 0.0
    pitch: float = 0.0
    horizontal_fov: float = math.radians(60.0)
    mirrored: bool = False

    def __post_init__(self) -> None:
        values = {"x": self.x, "y": self.y, "z": self.z, "yaw": self.yaw, "pitch": self.pitch}
        bad = [name for name, value in values.items() if not math.isfinite(value)]
        if bad:
            raise ValueError(f"camera mount {', '.join(bad)} must be finite, got {values}")
        if not 0.0 < self.horizontal_fov < math.pi:
            raise ValueError(f"horizontal_fov must be in (0, pi) radians, got {self.horizontal_fov!r}")

    def rotation(self) -> np.ndarray:
        """(3, 3) matrix taking a vector in the camera's optical axes into the robot frame."""
        cy, sy = math.cos(self.yaw), math.sin(self.yaw)
        cp, sp = math.cos(self.pitch), math.sin(self.pitch)
        yaw = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
        pitch = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
        flip = np.diag([-1.0 if self.mirrored else 1.0, 1.0, 1.0])
        result: np.ndarray = yaw @ pitch @ _OPTICAL_TO_BODY @ flip
        return result

    def to_robot(self, vector: np.ndarray) -> np.ndarray:
        """A direction (3,) in the camera's optical axes, in the robot frame."""
        result: np.ndarray = self.rotation() @ np.asarray(vector, dtype=float)
        return result


@dataclass(frozen=True, eq=False)
class PointingRay:
    """A pointing direction as the camera sees it.

    ``direction`` is a unit vector (3,) in the camera's optical axes (x right, y down, z away
    from the camera); for ``source == "image"`` its z is 0 by assumption (see the module
    docstring). ``joints`` names the start and end of the ray (the end may be ``"hand_centre"``);
    ``image_xy`` is the start joint's normalised image position, or None when unknown.
    """

    direction: np.ndarray
    source: Literal["world", "image", "image_depth"]
    joints: tuple[str, str]
    image_xy: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class RobotPointing:
    """A pointing gesture in the robot frame: what exploration needs.

    ``v`` is the unit direction (2,) on the floor, robot frame; ``operator_xy`` is the
    operator's assumed position (2,), robot frame; ``elevation`` is how far below the
    horizon the ray points, radians (negative above); ``reach`` is the horizontal distance
    from the hand to where the ray meets the floor for the assumed hand height, ``inf`` when
    the ray never does.
    """

    v: np.ndarray
    operator_xy: np.ndarray
    elevation: float
    reach: float
    ray: PointingRay


@dataclass(frozen=True)
class PointingDetection:
    """Whether a skeleton shows a pointing gesture, and how sure that is.

    ``side`` is the pointing arm (body) or the hand's handedness (hands; None when unknown),
    the person's own side; ``confidence`` is in [0, 1]; ``scores`` holds the parts it was
    made of, for logs.
    """

    is_pointing: bool
    side: Side | None
    confidence: float
    scores: dict[str, float]


def _source(skeleton: Skeleton, source: Source) -> Literal["world", "image", "image_depth"]:
    if source == "auto":
        return "world" if skeleton.world is not None else "image"
    if source == "world" and skeleton.world is None:
        raise ValueError(f"source='world' needs world landmarks, and this {skeleton.layout.name} has none")
    if source not in ("world", "image", "image_depth"):
        raise ValueError(f"unknown pointing source {source!r}; known: auto, world, image, image_depth")
    return source


def _coordinates(
    skeleton: Skeleton, names: tuple[str, ...], source: Literal["world", "image", "image_depth"]
) -> np.ndarray:
    """Named joints (k, 3) in one isotropic unit and the camera's axes; NaN where missing."""
    if source == "world":
        assert skeleton.world is not None  # _source made sure
        return joints(skeleton.layout, np.asarray(skeleton.world, dtype=float), names)
    points = joints(skeleton.layout, np.asarray(skeleton.points, dtype=float), names)
    scale = skeleton.pixel_scale()
    # MediaPipe gives relative z on roughly the scale of x, so it is scaled by the width.
    depth = scale[0] if source == "image_depth" else 0.0
    scaled: np.ndarray = points * np.array([scale[0], scale[1], depth])
    return scaled


def _confident(skeleton: Skeleton, names: tuple[str, ...], min_score: float) -> bool:
    if min_score <= 0.0:
        return True
    scores = joints(skeleton.layout, np.asarray(skeleton.scores, dtype=float)[:, None], names)[:, 0]
    return bool(np.all(scores >= min_score))


def _unit(vector: np.ndarray) -> np.ndarray | None:
    if not np.all(np.isfinite(vector)):
        return None
    length = float(np.linalg.norm(vector))
    if length <= _EPS:
        return None
    unit: np.ndarray = vector / length
    return unit


def _image_xy(skeleton: Skeleton, name: str) -> np.ndarray | None:
    xy = joints(skeleton.layout, np.asarray(skeleton.points, dtype=float), (name,))[0, :2]
    return xy if bool(np.all(np.isfinite(xy))) else None


def hand_pointing_ray(
    hand: Skeleton,
    *,
    to: Literal["centre", "index_tip"] = "centre",
    source: Source = "auto",
    min_score: float = 0.0,
) -> PointingRay | None:
    """The pointing ray of an MP_HAND21 hand: wrist → hand centre (the seed's choice, the
    centre being the mean of :data:`PALM_JOINTS`) or wrist → index fingertip.

    None when a joint it needs is missing (NaN), scores below ``min_score``, or the two
    points coincide: never a direction from garbage. Raises ValueError for other layouts.
    """
    if hand.layout != MP_HAND21:
        raise ValueError(f"hand_pointing_ray needs an {MP_HAND21.name} skeleton, got {hand.layout.name}")
    if to not in ("centre", "index_tip"):
        raise ValueError(f"unknown hand ray end {to!r}; known: centre, index_tip")
    resolved = _source(hand, source)
    names = PALM_JOINTS if to == "centre" else ("wrist", "index_finger_tip")
    if not _confident(hand, names, min_score):
        return None
    points = _coordinates(hand, names, resolved)
    end = points.mean(axis=0) if to == "centre" else points[1]
    direction = _unit(end - points[0])
    if direction is None:
        return None
    end_name = "hand_centre" if to == "centre" else "index_finger_tip"
    return PointingRay(direction, resolved, ("wrist", end_name), _image_xy(hand, "wrist"))


def arm_pointing_ray(
    body: Skeleton,
    side: Side,
    *,
    start: Literal["shoulder", "elbow"] = "shoulder",
    source: Source = "auto",
    min_score: float = 0.0,
) -> PointingRay | None:
    """The pointing ray of one arm of a body skeleton: shoulder → wrist or elbow → wrist.

    Any layout with ``{side}_shoulder`` / ``{side}_elbow`` and ``{side}_wrist`` works. None
    when a joint is missing (NaN or absent from the layout), scores below ``min_score``, or
    the two joints coincide.
    """
    if side not in ("left", "right"):
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    if start not in ("shoulder", "elbow"):
        raise ValueError(f"unknown arm ray start {start!r}; known: shoulder, elbow")
    resolved = _source(body, source)
    names = (f"{side}_{start}", f"{side}_wrist")
    if not _confident(body, names, min_score):
        return None
    points = _coordinates(body, names, resolved)
    direction = _unit(points[1] - points[0])
    if direction is None:
        return None
    return PointingRay(direction, resolved, names, _image_xy(body, names[0]))


def _angle_deg(u: np.ndarray, v: np.ndarray) -> float:
    nu, nv = float(np.linalg.norm(u)), float(np.linalg.norm(v))
    if not (math.isfinite(nu) and math.isfinite(nv)) or nu <= _EPS or nv <= _EPS:
        return math.nan
    cos = float(np.dot(u, v)) / (nu * nv)
    return math.degrees(math.acos(max(-1.0, min(1.0, cos))))


def arm_pointing_angles(body: Skeleton, side: Side, *, source: Source = "auto") -> tuple[float, float]:
    """(elbow, raise) of one arm, degrees; NaN where a joint is missing.

    ``elbow`` is the inner angle between upper arm and forearm: 180 is straight. ``raise`` is
    the angle between the torso's downward line (shoulder → hip of that side) and the arm
    (shoulder → wrist): 0 hanging down, 90 held out level, 180 straight up. Without the hip
    (an upper-body crop) the downward line is the camera's y axis, down in a level camera.
    In 2D (``image``) both angles are those of the arm's image, shortened when it points
    towards or away from the camera.
    """
    resolved = _source(body, source)
    shoulder, elbow, wrist, hip = _coordinates(
        body, (f"{side}_shoulder", f"{side}_elbow", f"{side}_wrist", f"{side}_hip"), resolved
    )
    down = hip - shoulder if bool(np.all(np.isfinite(hip))) else np.array([0.0, 1.0, 0.0])
    return _angle_deg(shoulder - elbow, wrist - elbow), _angle_deg(down, wrist - shoulder)


def _ramp(value: float, low: float, high: float) -> float:
    """0 at or below ``low``, 1 at or above ``high``, linear between; 0 for NaN."""
    if not math.isfinite(value):
        return 0.0
    return max(0.0, min(1.0, (value - low) / (high - low)))


def _torso_tilt(body: Skeleton, source: Literal["world", "image", "image_depth"]) -> float:
    """Degrees between the torso (shoulders' midpoint → hips' midpoint) and the camera's down."""
    shoulders = _coordinates(body, ("left_shoulder", "right_shoulder"), source).mean(axis=0)
    hips = _coordinates(body, ("left_hip", "right_hip"), source).mean(axis=0)
    return _angle_deg(hips - shoulders, np.array([0.0, 1.0, 0.0]))


def detect_arm_pointing(
    body: Skeleton,
    *,
    source: Source = "auto",
    straight: tuple[float, float] = (130.0, 165.0),
    raised: tuple[float, float] = (25.0, 55.0),
    overhead: tuple[float, float] = (135.0, 160.0),
    rival: tuple[float, float] = (100.0, 140.0),
    tilted: tuple[float, float] = (30.0, 60.0),
    min_confidence: float = 0.5,
) -> PointingDetection:
    """Is one arm pointing: extended (elbow near straight) and raised away from the body?

    Per arm, from :func:`arm_pointing_angles`: straightness ramps from 0 to 1 as the elbow
    angle goes over ``straight`` (degrees); lifting ramps up over ``raised`` and back down
    over ``overhead`` (an arm held high hails or waves, it does not point along the floor).
    An arm's score is the smaller of the two. The confidence is the best arm's score, times
    (1 − the other arm's rivalry), since both arms out (a T pose) is no pointing with one:
    rivalry is the other arm's lifting capped by its straightness ramped over ``rival``
    (a traffic officer's beckoning arm is lifted but bent, and does not spoil the pointing),
    times (1 − a ramp over ``tilted`` of the torso's tilt from the camera's down), since an
    operator stands (a plank's arms are straight and away from the body too); without hips
    the tilt is not known and not held against the pose. ``is_pointing`` when the
    confidence reaches ``min_confidence``; ``side`` is then the pointing arm.
    """
    resolved = _source(body, source)
    scores: dict[str, float] = {}
    per_arm: dict[Side, float] = {}
    rivalry: dict[Side, float] = {}
    for side in ("right", "left"):
        elbow, raise_angle = arm_pointing_angles(body, side, source=resolved)
        straightness = _ramp(elbow, *straight)
        lifted = _ramp(raise_angle, *raised) * (1.0 - _ramp(raise_angle, *overhead))
        per_arm[side] = min(straightness, lifted)
        rivalry[side] = min(lifted, _ramp(elbow, *rival))
        scores |= {
            f"{side}_elbow": elbow,
            f"{side}_raise": raise_angle,
            f"{side}_straightness": straightness,
            f"{side}_lifted": lifted,
            side: per_arm[side],
        }
    tilt = _torso_tilt(body, resolved)
    upright = 1.0 - _ramp(tilt, *tilted)
    scores |= {"torso_tilt": tilt, "upright": upright}
    best: Side = "right" if per_arm["right"] >= per_arm["left"] else "left"
    other: Side = "left" if best == "right" else "right"
    confidence = per_arm[best] * (1.0 - rivalry[other]) * upright
    pointing = confidence >= min_confidence
    return PointingDetection(pointing, best if pointing else None, confidence, scores)


def detect_hand_pointing(
    hand: Skeleton, *, scale: float = 0.5, min_confidence: float = 0.5
) -> PointingDetection:
    """Is a hand pointing: index finger open, middle, ring and pinky curled (thumb free, so
    both of the seed's pointing postures count)?

    Uses the bend-angle finger margins of :func:`wigwag.features.hand.finger_margins`; each
    finger's margin over ``scale`` is clipped to [0, 1] (index: open margin; others: closed
    margin) and the confidence is the smallest. A missing landmark gives confidence 0; layouts
    other than MP_HAND21 raise ValueError.
    """
    margins = finger_margins(hand_points(hand), rule="angles")
    parts = {"index_finger": float(margins[FINGERS.index("index_finger")])}
    parts |= {f: -float(margins[FINGERS.index(f)]) for f in ("middle_finger", "ring_finger", "pinky")}
    clipped = {finger: _ramp(margin, 0.0, scale) for finger, margin in parts.items()}
    confidence = min(clipped.values())
    side = hand.handedness.lower() if hand.handedness else None
    known_side: Side | None = "left" if side == "left" else "right" if side == "right" else None
    return PointingDetection(confidence >= min_confidence, known_side, confidence, clipped)


def body_image_x(skeleton: Skeleton) -> float | None:
    """The operator's image column (normalised x) for a bearing: the mean of the shoulders'
    and hips' x that are present, else the middle of the bounding box; None when no joint is."""
    torso = joints(
        skeleton.layout,
        np.asarray(skeleton.points, dtype=float),
        ("left_shoulder", "right_shoulder", "left_hip", "right_hip"),
    )[:, 0]
    present = torso[np.isfinite(torso)]
    if present.size:
        return float(present.mean())
    box = skeleton.bbox()
    return None if box is None else (box[0] + box[2]) / 2.0


def operator_position(mount: CameraMount, *, distance: float, image_x: float = 0.5) -> np.ndarray | None:
    """(x_H, y_H) in the robot frame of an operator seen at normalised image column
    ``image_x``, ``distance`` metres from the camera along the floor.

    The column gives a bearing through a pinhole camera of the mount's horizontal field of
    view (0.5 is the optical axis); the distance is what depth gives, or an assumption.
    None for a non-finite input or a camera looking straight up or down.
    """
    if not (math.isfinite(distance) and distance >= 0.0 and math.isfinite(image_x)):
        return None
    u = (image_x - 0.5) * 2.0 * math.tan(mount.horizontal_fov / 2.0)
    ahead = mount.to_robot(np.array([u, 0.0, 1.0]))[:2]
    bearing = _unit(ahead)
    if bearing is None:
        return None
    position: np.ndarray = np.array([mount.x, mount.y]) + distance * bearing
    return position


def floor_reach(elevation: float, hand_height: float) -> float:
    """Horizontal distance from a hand ``hand_height`` metres up to where a ray pointing
    ``elevation`` radians below the horizon meets the floor; ``inf`` when it never does."""
    if not (math.isfinite(elevation) and elevation > 0.0):
        return math.inf
    return hand_height / math.tan(elevation)


def pointing_in_robot_frame(
    ray: PointingRay,
    mount: CameraMount | None = None,
    *,
    operator_distance: float = 1.5,
    operator_image_x: float | None = None,
    hand_height: float = 1.2,
    min_horizontal: float = 0.25,
) -> RobotPointing | None:
    """The seed's 2D pointing vector ``v`` and operator position, in the robot frame.

    The ray is turned into the robot frame by ``mount`` (default :class:`CameraMount`) and
    projected onto the floor plane. None when its horizontal part is shorter than
    ``min_horizontal`` (of a unit ray: it points at the sky or at the operator's feet,
    not along the floor). The operator stands ``operator_distance`` metres from the camera
    at image column ``operator_image_x`` (default: the ray's start joint, else the image
    centre); pass :func:`body_image_x` of the body for a steadier bearing.
    """
    mount = CameraMount() if mount is None else mount
    direction = mount.to_robot(ray.direction)
    horizontal = float(np.hypot(direction[0], direction[1]))
    if not math.isfinite(horizontal) or horizontal < min_horizontal:
        return None
    v: np.ndarray = direction[:2] / horizontal
    if operator_image_x is None:
        operator_image_x = 0.5 if ray.image_xy is None else float(ray.image_xy[0])
    operator_xy = operator_position(mount, distance=operator_distance, image_x=operator_image_x)
    if operator_xy is None:
        return None
    elevation = math.atan2(-float(direction[2]), horizontal)
    return RobotPointing(v, operator_xy, elevation, floor_reach(elevation, hand_height), ray)
