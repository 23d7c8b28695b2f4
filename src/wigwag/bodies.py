"""What the tracker matches a person on from frame to frame: the box of their usable joints,
its velocity, and their body's sizes in the image (:class:`Body`), with the state of one
person followed (:class:`Track`).

Coordinates are pixel-proportional (normalised x and y times the image's sides over the
longer one), so boxes and sizes compare the same in any image shape. Plain Python over
lists, not numpy: see :func:`usable_box`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from wigwag.types import Skeleton

__all__ = [
    "MAX_SCALE_CHANGE",
    "MAX_SHAPE_CHANGE",
    "MAX_VELOCITY_GAP_S",
    "MIN_UNMEASURED_IOU",
    "Body",
    "Box",
    "Track",
    "box_centre",
    "box_iou",
    "pixel_aspect",
    "point_distance",
    "usable_box",
]

#: Each size a candidate shares with the operator (shoulder width, neck, torso) may differ
#: from the operator's by at most this factor. Walking towards the camera at 1.5 m/s from
#: 3 m changes a person's size by about 2 % between frames at 25 fps; a bystander nearer
#: the camera is 1.5x and more.
MAX_SCALE_CHANGE = 1.35
#: The ratios of shoulder width to neck and to torso may change by at most this factor: a
#: person facing the camera against one walking side on (about half as wide for the same
#: torso).
MAX_SHAPE_CHANGE = 1.45
#: A candidate none of whose sizes can be compared with the operator's (shoulders out of
#: view) must overlap the operator's predicted box at least this much (IoU). On
#: thumbs_up.mp4 (MediaPipe Pose, real) the operator's box overlaps the last frame's by a
#: median 0.99 and a 5th percentile 0.83 (0.36 at worst, an arm raised in one frame, when
#: the shoulders are in view and compared instead).
MIN_UNMEASURED_IOU = 0.5
#: How much of each matched frame's size goes into the operator's remembered size.
SIZE_WEIGHT = 0.2
#: The box's velocity (per second) weighs each new frame's motion by this much.
VELOCITY_WEIGHT = 0.5
#: Frames further apart than this do not give a velocity (a gap, not motion).
MAX_VELOCITY_GAP_S = 0.2

Box = tuple[float, float, float, float]


def box_iou(a: Box, b: Box) -> float:
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    if w <= 0 or h <= 0:
        return 0.0
    inter = w * h
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def box_centre(box: Box) -> tuple[float, float]:
    return (box[0] + box[2]) / 2, (box[1] + box[3]) / 2


def pixel_aspect(skeleton: Skeleton) -> tuple[float, float]:
    """Factors that turn normalised x, y into pixel-proportional ones, the longer side 1."""
    width, height = skeleton.pixel_factors()
    longer = max(width, height)
    return width / longer, height / longer


def point_distance(a: tuple[float, float], b: tuple[float, float]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


@dataclass(frozen=True)
class Body:
    """A person's size in the image (pixel-proportional, the longer side 1): shoulder
    width, neck (the nose to the shoulders' midpoint) and torso (the shoulders' midpoint to
    the hips'), each None where not seen; and the diagonal of their usable box, which
    stands in when none of those can be compared."""

    shoulders: float | None
    neck: float | None
    torso: float | None
    diagonal: float

    def sizes(self) -> tuple[float | None, float | None, float | None]:
        return self.shoulders, self.neck, self.torso

    def matches(self, other: Body, overlap: float) -> bool:
        """Whether ``other``, whose box overlaps this body's predicted one by ``overlap``
        (IoU), can be this body a frame or a few later: every size both have within
        :data:`MAX_SCALE_CHANGE`, and the ratios of shoulder width to neck and torso
        within :data:`MAX_SHAPE_CHANGE`. Where they share no size (a shoulder out of
        view), the box must overlap by :data:`MIN_UNMEASURED_IOU` and its diagonal be
        within :data:`MAX_SCALE_CHANGE`."""
        compared = False
        for mine, theirs in zip(self.sizes(), other.sizes(), strict=True):
            if mine and theirs:
                compared = True
                if max(mine / theirs, theirs / mine) > MAX_SCALE_CHANGE:
                    return False
        if not compared:
            mine, theirs = self.diagonal, other.diagonal
            if overlap < MIN_UNMEASURED_IOU or not (mine > 0 and theirs > 0):
                return False
            return max(mine / theirs, theirs / mine) <= MAX_SCALE_CHANGE
        for length in ("neck", "torso"):
            if _shape_changed(self.shoulders, getattr(self, length), other.shoulders, getattr(other, length)):
                return False
        return True

    def blend(self, other: Body) -> Body:
        """This body moved a little towards ``other``, the newest frame's."""

        def mix(mine: float | None, theirs: float | None) -> float | None:
            if mine is None or theirs is None:
                return theirs if mine is None else mine
            return mine + SIZE_WEIGHT * (theirs - mine)

        shoulders, neck, torso = (mix(a, b) for a, b in zip(self.sizes(), other.sizes(), strict=True))
        return Body(shoulders, neck, torso, other.diagonal)


def _shape_changed(
    width: float | None, length: float | None, width2: float | None, length2: float | None
) -> bool:
    if not (width and length and width2 and length2):
        return False
    shape, seen = width / length, width2 / length2
    return max(shape / seen, seen / shape) > MAX_SHAPE_CHANGE


#: The joints a body's sizes are measured between, in the order :func:`_body` reads them.
_BODY_JOINTS = ("nose", "left_shoulder", "right_shoulder", "left_hip", "right_hip")
#: Per layout (by name), the slot in :data:`_BODY_JOINTS` of each joint index it has.
_BODY_SLOTS: dict[str, dict[int, int]] = {}


def _body_slots(skeleton: Skeleton) -> dict[int, int]:
    layout = skeleton.layout
    slots = _BODY_SLOTS.get(layout.name)
    if slots is None:
        slots = {layout.index(j): slot for slot, j in enumerate(_BODY_JOINTS) if j in layout}
        _BODY_SLOTS[layout.name] = slots
    return slots


def _body(parts: list[tuple[float, float] | None], box: Box) -> Body:
    """The :class:`Body` of the usable :data:`_BODY_JOINTS` ``parts`` (pixel-proportional,
    None where not usable) and the usable ``box``; only the diagonal for a layout without
    shoulders (a hand)."""
    nose, left_shoulder, right_shoulder, left_hip, right_hip = parts
    width = neck = torso = None
    if left_shoulder is not None and right_shoulder is not None:
        width = point_distance(left_shoulder, right_shoulder) or None
        middle = ((left_shoulder[0] + right_shoulder[0]) / 2, (left_shoulder[1] + right_shoulder[1]) / 2)
        if nose is not None:
            neck = point_distance(nose, middle) or None
        if left_hip is not None and right_hip is not None:
            hips = ((left_hip[0] + right_hip[0]) / 2, (left_hip[1] + right_hip[1]) / 2)
            torso = point_distance(middle, hips) or None
    return Body(width, neck, torso, math.hypot(box[2] - box[0], box[3] - box[1]))


def usable_box(skeleton: Skeleton, min_joint_score: float) -> tuple[Box | None, list[int], Body | None]:
    """The pixel-proportional bounding box of the joints scoring at least
    ``min_joint_score`` with x and y present (None with fewer than 2), the joints scoring
    below it, and the body those usable joints measure (None without a box).

    Plain Python over lists, not numpy: right after the estimator the caches are cold, and
    a few dozen numpy calls on 33 points then cost about 10x this loop (measured in
    ``benchmarks/bench_pipeline.py``).
    """
    x_lo = y_lo = math.inf
    x_hi = y_hi = -math.inf
    usable = 0
    low: list[int] = []
    points, scores = skeleton.points.tolist(), skeleton.scores.tolist()
    for joint, ((x, y, _), score) in enumerate(zip(points, scores, strict=True)):
        # NaN scores compare False, so they count as low.
        if not score >= min_joint_score:
            low.append(joint)
            continue
        if x != x or y != y:  # NaN
            continue
        usable += 1
        if x < x_lo:
            x_lo = x
        if x > x_hi:
            x_hi = x
        if y < y_lo:
            y_lo = y
        if y > y_hi:
            y_hi = y
    if usable < 2:
        return None, low, None
    sx, sy = pixel_aspect(skeleton)
    box = (x_lo * sx, y_lo * sy, x_hi * sx, y_hi * sy)
    parts: list[tuple[float, float] | None] = [None] * len(_BODY_JOINTS)
    for joint, slot in _body_slots(skeleton).items():
        (x, y, _), score = points[joint], scores[joint]
        if score >= min_joint_score and x == x and y == y:  # not NaN
            parts[slot] = (x * sx, y * sy)
    return box, low, _body(parts, box)


@dataclass
class Track:
    """A person followed from frame to frame (the operator; a bystander by their box alone):
    their last box, its velocity per second, their body (sizes averaged over the frames
    seen), when they were last seen, whether they are hidden, and whether somebody else
    covers them while hidden (the tracker then holds them for longer: tracking.py)."""

    box: Box
    body: Body
    last_seen: float
    velocity: tuple[float, float] = (0.0, 0.0)
    hidden: bool = False
    covered: bool = False
    #: Held past ``lost_after`` because covered: who comes back must be them for certain.
    held: bool = False

    def predicted(self, t: float) -> Box:
        """The box moved on by its velocity to ``t`` (by at most its own diagonal)."""
        box = self.box
        dt = t - self.last_seen
        dx, dy = self.velocity[0] * dt, self.velocity[1] * dt
        most = math.hypot(box[2] - box[0], box[3] - box[1])
        shift = math.hypot(dx, dy)
        if shift > most > 0:
            dx, dy = dx * most / shift, dy * most / shift
        return (box[0] + dx, box[1] + dy, box[2] + dx, box[3] + dy)

    def moved_to(self, box: Box, body: Body, t: float) -> None:
        """Seen at ``t`` with ``box`` and ``body``: the velocity from the last box (not
        across a gap, nor after being hidden), the body blended in."""
        dt = t - self.last_seen
        if 0 < dt <= MAX_VELOCITY_GAP_S and not self.hidden:
            (nx, ny), (ox, oy) = box_centre(box), box_centre(self.box)
            vx, vy = (nx - ox) / dt, (ny - oy) / dt
            w = VELOCITY_WEIGHT
            self.velocity = (
                self.velocity[0] + w * (vx - self.velocity[0]),
                self.velocity[1] + w * (vy - self.velocity[1]),
            )
        elif self.hidden:
            self.velocity = (0.0, 0.0)  # a hidden person may have stopped: do not run on
        self.box, self.body, self.last_seen, self.hidden = box, self.body.blend(body), t, False
        self.covered = self.held = False
