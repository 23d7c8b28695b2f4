"""Pick one operator among the people (or hands) in view, and keep them.

The operator is sticky: once chosen, the tracker follows the skeleton whose bounding box
matches the previous one (overlap, else a nearby centre), and a bigger or more central
newcomer does not take over while the operator is still visible. Only after the operator
has been out of sight for ``lost_after`` seconds is a new one chosen, with a new track id.
Time comes from the frames (``t``), never the wall clock.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Sequence

import numpy as np

from wigwag.types import Skeleton

__all__ = ["POLICIES", "OperatorTracker"]

logger = logging.getLogger(__name__)

POLICIES = ("largest", "central")

#: A candidate whose box centre is within this many previous-box diagonals still matches.
_MAX_CENTRE_SHIFT = 0.5

Box = tuple[float, float, float, float]


def _iou(a: Box, b: Box) -> float:
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    if w <= 0 or h <= 0:
        return 0.0
    inter = w * h
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def _centre(box: Box) -> np.ndarray:
    return np.array([(box[0] + box[2]) / 2, (box[1] + box[3]) / 2])


class OperatorTracker:
    """Chooses and follows the operator; ``update`` once per frame.

    Options (keyword-only): ``min_joint_score`` — joints scoring below it are NaN in the
    returned copy; ``policy`` — how a new operator is chosen: "largest" bounding box or
    "central" (box centre nearest the image centre); ``lost_after`` — seconds out of
    sight before the operator is given up.
    """

    def __init__(
        self, *, min_joint_score: float = 0.3, policy: str = "largest", lost_after: float = 0.5
    ) -> None:
        if policy not in POLICIES:
            raise ValueError(f"unknown operator policy {policy!r}; choose from {', '.join(POLICIES)}")
        self.min_joint_score = min_joint_score
        self.policy = policy
        self.lost_after = lost_after
        self._next_id = 0  # never reset, so track ids stay unique for the tracker's life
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
        candidates = [
            (s, box) for s in map(self._masked, skeletons) if (box := self._pixel_box(s)) is not None
        ]
        if self._box is not None:
            match = self._match(candidates, self._box)
            if match is not None:
                return self._follow(*match, t)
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
        return self._follow(*self._choose(candidates), t)

    def _follow(self, skeleton: Skeleton, box: Box, t: float) -> Skeleton:
        self._box = box
        self._last_seen = t
        return dataclasses.replace(skeleton, track_id=self.track_id_)

    def _masked(self, skeleton: Skeleton) -> Skeleton:
        # NaN scores compare False, so they are dropped too.
        low = ~(skeleton.scores >= self.min_joint_score)
        if not low.any():
            return skeleton
        points = skeleton.points.copy()
        points[low] = np.nan
        world = None
        if skeleton.world is not None:
            world = skeleton.world.copy()
            world[low] = np.nan
        return dataclasses.replace(skeleton, points=points, world=world)

    @staticmethod
    def _pixel_box(skeleton: Skeleton) -> Box | None:
        """Bounding box in pixel-proportional units (so "central" and overlap respect aspect)."""
        valid = ~np.isnan(skeleton.points[:, :2]).any(axis=1)
        if valid.sum() < 2:
            return None
        scale = skeleton.pixel_scale() / skeleton.pixel_scale().max()
        xy = skeleton.points[valid, :2] * scale
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    @staticmethod
    def _match(candidates: list[tuple[Skeleton, Box]], previous: Box) -> tuple[Skeleton, Box] | None:
        reach = _MAX_CENTRE_SHIFT * max(
            float(np.hypot(previous[2] - previous[0], previous[3] - previous[1])), 0.05
        )
        best: tuple[float, float, tuple[Skeleton, Box]] | None = None
        for candidate in candidates:
            overlap = _iou(candidate[1], previous)
            distance = float(np.linalg.norm(_centre(candidate[1]) - _centre(previous)))
            if overlap <= 0 and distance > reach:
                continue
            if best is None or (overlap, -distance) > best[:2]:
                best = (overlap, -distance, candidate)
        return None if best is None else best[2]

    def _choose(self, candidates: list[tuple[Skeleton, Box]]) -> tuple[Skeleton, Box]:
        if self.policy == "largest":
            return max(candidates, key=lambda c: (c[1][2] - c[1][0]) * (c[1][3] - c[1][1]))

        def off_centre(c: tuple[Skeleton, Box]) -> float:
            centre = c[0].pixel_scale() / c[0].pixel_scale().max() / 2
            return float(np.linalg.norm(_centre(c[1]) - centre))

        return min(candidates, key=off_centre)
