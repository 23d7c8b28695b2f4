"""The gesture that claims a free robot: a pure test over one skeleton, and the hold.

With ``tracker.handover`` set (see :class:`~wigwag.tracking.TrackerConfig`), nobody becomes
the operator by being the largest or the most central person in view: somebody has to ask,
by making the hand-over gesture and holding it for ``tracker.handover_hold`` seconds.
:func:`raised_hand` is the test of one frame (a pure function of a skeleton's joints);
:class:`HandoverHold` is the small state that turns a run of frames into a claim.

The gesture claims only a *free* robot: while an operator is in view (or hidden for less
than ``lost_after``), a bystander's raised hand changes nothing. A raised hand is also how
people greet, ask a question or hail a colleague across an aisle; letting it take a moving
robot from the person steering it would hand control to whoever waves, with nobody having
let go. The operator lets go by leaving (``lost_after``), and the robot stops then.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Generic, TypeVar

from wigwag.types import Skeleton

__all__ = ["HANDOVER_GESTURES", "HandoverHold", "handover_test", "raised_hand"]

#: The hand-over gestures by name; ``off`` keeps the policy choosing (the default).
HANDOVER_GESTURES = ("off", "raised_hand")
#: Joints whose highest point is the top of the head, in the layouts that have them.
_HEAD = ("nose", "left_eye", "right_eye", "left_ear", "right_ear")
#: How far above its shoulder a raised arm's elbow is, in shoulder-to-nose heights. On
#: the real BODY_25 poses (pose-classification-kit) a raised arm's elbow is a median 0.9
#: and 1.2 of that height above the shoulder (right, left arm raised), and the marshalling
#: forearms-up signals' at most 0.34 (Traffic_AllStop's 95th percentile).
ELBOW_RISE = 0.5
#: A raised hand may drop out of view for this long (a wrist the estimator misses on a
#: frame or two) without the hold starting again.
MAX_GAP_S = 0.2

Claimant = TypeVar("Claimant")


def _usable_y(skeleton: Skeleton, joint: str, min_joint_score: float) -> float | None:
    """The joint's y (down is larger), or None where the layout lacks it, it scores below
    ``min_joint_score`` or it is NaN."""
    if joint not in skeleton.layout:
        return None
    index = skeleton.layout.index(joint)
    score = float(skeleton.scores[index])
    y = float(skeleton.points[index, 1])
    if not score >= min_joint_score or math.isnan(y):  # NaN scores compare False: low
        return None
    return y


def raised_hand(skeleton: Skeleton, min_joint_score: float = 0.3) -> bool:
    """Whether an arm is raised: its wrist above the top of the head (the highest of the
    nose, eyes and ears) and its elbow above its shoulder by at least
    :data:`ELBOW_RISE` of the height from that shoulder to the nose, each joint scoring at
    least ``min_joint_score``.

    The elbow is what tells a hand raised to ask from the marshalling signals made with
    the forearms up and the upper arms level (``forward``: both wrists above the head too):
    those must drive the robot, not claim it. False where the skeleton has no head or no
    arm it can trust (a hand's layout, a head out of view, NaN joints): no evidence, no
    claim.
    """
    head = [y for joint in _HEAD if (y := _usable_y(skeleton, joint, min_joint_score)) is not None]
    nose = _usable_y(skeleton, "nose", min_joint_score)
    if not head or nose is None:
        return False
    top = min(head)
    for side in ("left", "right"):
        wrist, elbow, shoulder = (
            _usable_y(skeleton, f"{side}_{joint}", min_joint_score)
            for joint in ("wrist", "elbow", "shoulder")
        )
        if wrist is None or elbow is None or shoulder is None or not shoulder > nose:
            continue
        if wrist < top and shoulder - elbow >= ELBOW_RISE * (shoulder - nose):
            return True
    return False


def handover_test(name: str) -> Callable[[Skeleton, float], bool] | None:
    """The one-frame test of hand-over gesture ``name`` (None for ``off``)."""
    if name not in HANDOVER_GESTURES:
        raise ValueError(f"unknown hand-over gesture {name!r}; known: {', '.join(HANDOVER_GESTURES)}")
    return None if name == "off" else raised_hand


class HandoverHold(Generic[Claimant]):
    """Turns frames of a gesture into a claim: ``update`` once per frame with the person
    making it (None: nobody), True on the frame it has been held for ``hold`` seconds.

    ``same(previous, now)`` says whether two frames' claimants are one person (the
    tracker's box match); a different person starts the hold again, and so does a gap
    longer than :data:`MAX_GAP_S`. Time comes from the frames.
    """

    def __init__(self, hold: float, same: Callable[[Claimant, Claimant], bool]) -> None:
        if not hold > 0:
            raise ValueError(f"a hand-over hold must be more than 0 s, not {hold}")
        self.hold = hold
        self.same = same
        self.reset()

    def reset(self) -> None:
        """Forget any hold under way."""
        self._claimant: Claimant | None = None
        self._since = 0.0
        self._last = -math.inf

    def held_for(self, t: float) -> float:
        """How long the current claimant has held the gesture at ``t`` (0 with none)."""
        return 0.0 if self._claimant is None else t - self._since

    def update(self, claimant: Claimant | None, t: float) -> bool:
        """Whether ``claimant`` has now held the gesture for ``hold`` seconds."""
        if claimant is None:
            if t - self._last > MAX_GAP_S:
                self._claimant = None
            return False
        previous = self._claimant
        if previous is None or t - self._last > MAX_GAP_S or not self.same(previous, claimant):
            self._since = t
        self._claimant, self._last = claimant, t
        if t - self._since >= self.hold:
            self.reset()
            return True
        return False
