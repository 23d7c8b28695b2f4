"""The operator's look, remembered by the tracker: one more cue beside body and paths.

:class:`OperatorLook` holds the colour histogram of the operator's torso
(:func:`wigwag.features.appearance.appearance`), learnt on the frames where the operator is
unambiguous (nobody else's box touches theirs) and moved slowly towards each such frame's
(light changes as they move), and frozen while somebody is near or in front of them: then
the pixels at the operator's joints may be the bystander's. A candidate in the operator's
place whose look is too unlike the remembered one is somebody else in the same place (a
bystander of the same size, walking in front).

The look is computed only on frames with more than one person in view: a one-person run
never reads its pixels, so its speed and its answers stay as they were. Without a frame
image (keypoints from OpenPose, the split pipeline's recognizer node) there is no look and
the tracker decides as before. See docs/operator.md.
"""

from __future__ import annotations

import numpy as np

from wigwag.bodies import Box, box_iou
from wigwag.features.appearance import appearance, look_similarity
from wigwag.types import Skeleton

__all__ = ["LOOK_WEIGHT", "MIN_LOOK_SIMILARITY", "OperatorLook"]

#: A candidate whose look is less like the operator's than this is somebody else. The
#: operator against their own remembered look, and other people against it, on the
#: composited crossing clip (benchmarks/bench_crossing_video.py; docs/operator.md):
#: see the figures there.
MIN_LOOK_SIMILARITY = 0.6
#: How much of each unambiguous frame's look goes into the remembered one.
LOOK_WEIGHT = 0.1
#: The operator is unambiguous while nobody else's box, grown by this part of its size on
#: each side, touches theirs.
_CLEARANCE = 0.25


def _grown(box: Box, part: float) -> Box:
    dx, dy = (box[2] - box[0]) * part, (box[3] - box[1]) * part
    return (box[0] - dx, box[1] - dy, box[2] + dx, box[3] + dy)


class OperatorLook:
    """The operator's remembered look; ``forget`` with a new operator."""

    def __init__(self, min_joint_score: float) -> None:
        self.min_joint_score = min_joint_score
        self.look: np.ndarray | None = None
        #: This frame's looks by skeleton (matched, then learnt from: computed once).
        self._seen: dict[int, tuple[Skeleton, np.ndarray | None]] = {}

    def forget(self) -> None:
        self.look = None
        self._seen.clear()

    def new_frame(self) -> None:
        """Drop the last frame's looks: call before each frame's first :meth:`of`."""
        self._seen.clear()

    def of(self, image: np.ndarray, skeleton: Skeleton) -> np.ndarray | None:
        """``skeleton``'s look in ``image`` (None: the frame cannot say), once a frame."""
        known = self._seen.get(id(skeleton))
        if known is not None and known[0] is skeleton:
            return known[1]
        look = appearance(image, skeleton, self.min_joint_score)
        self._seen[id(skeleton)] = (skeleton, look)
        return look

    def matches(self, image: np.ndarray, skeleton: Skeleton, *, sure: bool = False) -> bool:
        """Whether ``skeleton`` can be the operator by their look: True without a
        remembered look, or without one of theirs (no evidence either way) unless ``sure``
        (an operator given back after a long cover: their look must be measured)."""
        if self.look is None:
            return True
        theirs = self.of(image, skeleton)
        if theirs is None:
            return not sure
        return look_similarity(self.look, theirs) >= MIN_LOOK_SIMILARITY

    def like(self, image: np.ndarray, skeleton: Skeleton) -> bool:
        """Whether ``skeleton``'s look, measured, is like the remembered one (False where
        either is missing: no evidence)."""
        return self.look is not None and self.matches(image, skeleton, sure=True)

    def learn(self, image: np.ndarray, operator: Skeleton, box: Box, others: list[Box]) -> None:
        """Move the remembered look towards ``operator``'s on this frame, unless somebody
        else's box (``others``, this frame's and the bystanders' predicted ones) is near
        theirs: then the pixels may be that person's and the look stays frozen."""
        grown = _grown(box, _CLEARANCE)
        if any(box_iou(grown, _grown(other, _CLEARANCE)) > 0 for other in others):
            return
        seen = self.of(image, operator)
        if seen is None:
            return
        self.look = seen if self.look is None else self.look + LOOK_WEIGHT * (seen - self.look)
