"""Pick one operator among the people (or hands) in view, and keep them.

The operator is sticky: once chosen, the tracker follows the skeleton whose bounding box
matches the previous one (overlap, else a nearby centre), and a bigger or more central
newcomer does not take over while the operator is still visible. Only after the operator
has been out of sight for ``lost_after`` seconds is a new one chosen, with a new track id.
Time comes from the frames (``t``), never the wall clock.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from wigwag.types import Skeleton
from wigwag.values import Seconds

__all__ = ["POLICIES", "OperatorTracker", "TrackerConfig"]

logger = logging.getLogger(__name__)

POLICIES = ("largest", "central")

#: A candidate whose box centre is within this many previous-box diagonals still matches.
_MAX_CENTRE_SHIFT = 0.5
#: Masks of usable joints kept at most (one per set of low joints seen lately).
_MAX_MASKS = 64

Box = tuple[float, float, float, float]
#: A skeleton in view, its usable box, and its joints that score too low.
_Candidate = tuple[Skeleton, Box, list[int]]


def _iou(a: Box, b: Box) -> float:
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    if w <= 0 or h <= 0:
        return 0.0
    inter = w * h
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def _centre(box: Box) -> tuple[float, float]:
    return (box[0] + box[2]) / 2, (box[1] + box[3]) / 2


def _aspect(skeleton: Skeleton) -> tuple[float, float]:
    """Factors that turn normalised x, y into pixel-proportional ones, the longer side 1."""
    width, height = skeleton.pixel_factors()
    longer = max(width, height)
    return width / longer, height / longer


def _usable_box(skeleton: Skeleton, min_joint_score: float) -> tuple[Box | None, list[int]]:
    """The pixel-proportional bounding box of the joints scoring at least
    ``min_joint_score`` with x and y present (None with fewer than 2), and the joints
    scoring below it.

    Plain Python over lists, not numpy: right after the estimator the caches are cold, and
    a few dozen numpy calls on 33 points then cost about 10x this loop (measured in
    ``benchmarks/bench_pipeline.py``).
    """
    x_lo = y_lo = math.inf
    x_hi = y_hi = -math.inf
    usable = 0
    low: list[int] = []
    rows = zip(skeleton.points.tolist(), skeleton.scores.tolist(), strict=True)
    for joint, ((x, y, _), score) in enumerate(rows):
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
        return None, low
    sx, sy = _aspect(skeleton)
    return (x_lo * sx, y_lo * sy, x_hi * sx, y_hi * sy), low


class TrackerConfig(BaseModel):
    """The tracker's options, declared once: :class:`OperatorTracker`'s keyword arguments
    and the pipeline spec's ``tracker`` section."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    policy: str = Field(
        "largest",
        description="Which person is the operator: largest or central.",
    )
    min_joint_score: float = Field(
        0.3, ge=0, le=1, description="Joints scored lower than this count as missing."
    )
    lost_after: Seconds = Field(0.5, description="Seconds without the operator before the track is lost.")

    @field_validator("policy")
    @classmethod
    def _known_policy(cls, value: str) -> str:
        if value not in POLICIES:
            raise ValueError(f"unknown operator policy {value!r}; known: {', '.join(POLICIES)}")
        return value


_DEFAULTS = TrackerConfig()


class OperatorTracker:
    """Chooses and follows the operator; ``update`` once per frame.

    Options (keyword-only) are :class:`TrackerConfig`'s, and checked by it (a pydantic
    ValidationError, which is a ValueError); ``OperatorTracker(**config.model_dump())``
    builds one from a config.
    """

    def __init__(
        self,
        *,
        min_joint_score: float = _DEFAULTS.min_joint_score,
        policy: str = _DEFAULTS.policy,
        lost_after: float = _DEFAULTS.lost_after,
    ) -> None:
        TrackerConfig(min_joint_score=min_joint_score, policy=policy, lost_after=lost_after)
        self.min_joint_score = min_joint_score
        self.policy = policy
        self.lost_after = lost_after
        self._next_id = 0  # never reset, so track ids stay unique for the tracker's life
        self._masks: dict[tuple[int, ...], np.ndarray] = {}
        self.reset()

    def reset(self) -> None:
        """Forget the operator; the next usable skeleton starts a new track."""
        self.track_id_: int | None = None
        self._box: Box | None = None
        self._last_seen = -np.inf

    def update(self, skeletons: Sequence[Skeleton], t: float) -> Skeleton | None:
        """The operator among ``skeletons`` at time ``t``, or None when not visible.

        The returned copy has low-score joints set to NaN and ``track_id`` set. None means
        nobody usable (at least 2 joints with x and y) is in view, or the current operator
        is briefly out of sight and nobody matches them.
        """
        candidates: list[_Candidate] = []
        for skeleton in skeletons:
            box, low = _usable_box(skeleton, self.min_joint_score)
            if box is not None:
                candidates.append((skeleton, box, low))
        if self._box is not None:
            match = self._match(candidates, self._box)
            if match is not None:
                return self._follow(match, t)
            if t - self._last_seen <= self.lost_after:
                return None
            logger.info("operator %s lost for more than %.2f s", self.track_id_, self.lost_after)
            self._box = None
        if not candidates:
            return None
        self.track_id_ = self._next_id
        self._next_id += 1
        logger.info(
            "new operator %d (policy %s, %d candidates)", self.track_id_, self.policy, len(candidates)
        )
        return self._follow(self._choose(candidates), t)

    def _follow(self, candidate: _Candidate, t: float) -> Skeleton:
        skeleton, self._box, low = candidate
        self._last_seen = t
        points, world = skeleton.points, skeleton.world
        if low:
            # np.where, not a copy and a fancy-indexed assignment: half the time here.
            usable = self._usable_mask(len(points), low)
            points = np.where(usable, points, np.nan)
            if world is not None:
                world = np.where(usable, world, np.nan)
        return Skeleton(
            layout=skeleton.layout,
            points=points,
            scores=skeleton.scores,
            world=world,
            handedness=skeleton.handedness,
            track_id=self.track_id_,
            image_size=skeleton.image_size,
        )

    def _usable_mask(self, joints: int, low: list[int]) -> np.ndarray:
        """(joints, 1) True but at ``low``: kept per set of low joints, which changes little
        from frame to frame (building it is two numpy calls, cold after the estimator)."""
        key = (joints, *low)
        mask = self._masks.get(key)
        if mask is None:
            if len(self._masks) >= _MAX_MASKS:
                self._masks.clear()
            mask = np.ones((joints, 1), dtype=bool)
            mask[low] = False
            self._masks[key] = mask
        return mask

    @staticmethod
    def _match(candidates: list[_Candidate], previous: Box) -> _Candidate | None:
        reach = _MAX_CENTRE_SHIFT * max(
            math.hypot(previous[2] - previous[0], previous[3] - previous[1]), 0.05
        )
        px, py = _centre(previous)
        best: tuple[float, float, _Candidate] | None = None
        for candidate in candidates:
            overlap = _iou(candidate[1], previous)
            cx, cy = _centre(candidate[1])
            distance = math.hypot(cx - px, cy - py)
            if overlap <= 0 and distance > reach:
                continue
            if best is None or (overlap, -distance) > best[:2]:
                best = (overlap, -distance, candidate)
        return None if best is None else best[2]

    def _choose(self, candidates: list[_Candidate]) -> _Candidate:
        if self.policy == "largest":
            return max(candidates, key=lambda c: (c[1][2] - c[1][0]) * (c[1][3] - c[1][1]))

        def off_centre(c: _Candidate) -> float:
            sx, sy = _aspect(c[0])
            cx, cy = _centre(c[1])
            return math.hypot(cx - sx / 2, cy - sy / 2)

        return min(candidates, key=off_centre)
