"""The split pipeline's estimator told whom the tracker keeps as the operator (issue 27).

In-process, the pipeline's perception step tells a multi-person estimator the tracker's
operator after each frame (:func:`wigwag.estimators.follow.follow_operator`), and
:class:`~wigwag.estimators.multi_pose.MultiPose` updates that person on every frame from
the next one. Split, the tracker is in the recognizer node and the estimator in another
process, so the recognizer sends its operator back on the ``operator`` topic
(:mod:`wigwag.codec.operator_topic`) and the estimator node hands the newest it has to its
estimator before each frame:

- :class:`OperatorTeller` (recognizer node): after each frame's ``events``, the operator,
  or null when there is none; only while an estimator listens (a matched reader), so a run
  whose estimator cannot follow anyone (MediaPipe Pose, Hands, keypoints) sends nothing.
- :class:`OperatorListener` (estimator node, only for an estimator with ``follow``):
  before each frame, the newest message taken, decoded and passed on. It does not wait:
  the operator of frame N comes back a few milliseconds after the estimator sent N, before
  it starts on N+1 or while it estimates it, so the tracker's choice is in force from frame
  N+1 (as in-process) or N+2. By then the estimator has moved on: MultiPose looks
  for the operator among its last frame's skeletons (within
  :data:`~wigwag.estimators.follow.FOLLOW_DISTANCE`), and an unsmoothed close-up moves
  further than that in two frames. So the listener keeps the estimator's last frames
  (:data:`FOLLOW_HISTORY`) and carries the operator forward through them, frame by frame,
  to the estimator's own skeleton of them in its newest frame (as in-process, where the
  tracker's operator is a copy of one of the last frame's skeletons), and on to each new
  frame until the next message.

A message that does not decode is logged and ignored: it only decides whom the estimator
updates first, never a command. Importing this module needs the ``cyclonedds`` package.
"""

from __future__ import annotations

import logging
from collections import deque
from collections.abc import Sequence

from wigwag.codec.operator_topic import OperatorMessage, operator_message, read_operator_message
from wigwag.estimators.follow import follow_operator, followed_index
from wigwag.nodes.topics import OPERATOR_TOPIC, publish_json, take
from wigwag.ros.messages import String
from wigwag.ros.qos import QosProfile
from wigwag.ros.transport import DdsTransport, Publisher, Subscription
from wigwag.types import Skeleton

__all__ = ["FOLLOW_HISTORY", "FOLLOW_QOS", "OperatorListener", "OperatorTeller", "can_follow"]

logger = logging.getLogger(__name__)

#: Reliable, keep last 1, on both ends: only the newest operator matters, and an older one
#: still unread when a newer comes is replaced, not queued.
FOLLOW_QOS = QosProfile(depth=1)
#: How many of its last frames the estimator node keeps to carry the operator forward: a
#: message later than this finds no frame of its own and is carried from the newest.
FOLLOW_HISTORY = 16


def can_follow(estimator: object) -> bool:
    """Whether ``estimator`` takes the tracker's operator (has ``follow``: MultiPose)."""
    return callable(getattr(estimator, "follow", None))


class OperatorTeller:
    """The recognizer node's side: the tracker's operator on ``operator`` after each frame."""

    def __init__(self, dds: DdsTransport) -> None:
        self._pub: Publisher[String] = dds.publisher(OPERATOR_TOPIC, String, qos=FOLLOW_QOS)

    def tell(self, index: int, t: float, operator: Skeleton | None) -> bool:
        """Send frame ``index``'s operator (None: nobody) when an estimator listens; True
        when it was sent."""
        if self._pub.subscriber_count == 0:
            return False
        publish_json(self._pub, operator_message(index, t, operator))
        return True


class OperatorListener:
    """The estimator node's side: the newest ``operator`` message, carried forward to the
    estimator's newest frame and handed to ``estimator`` (:meth:`apply`, before each frame;
    :meth:`saw`, after it)."""

    def __init__(self, dds: DdsTransport, estimator: object) -> None:
        self._estimator = estimator
        self._sub: Subscription[String] = dds.subscription(OPERATOR_TOPIC, String, qos=FOLLOW_QOS)
        self._frames: deque[tuple[int, tuple[Skeleton, ...]]] = deque(maxlen=FOLLOW_HISTORY)
        #: The operator as last found, and the first frame index not yet looked at for them.
        self._operator: Skeleton | None = None
        self._from = 0
        #: The frame whose operator the estimator follows now (None: told nothing yet).
        self.followed_frame: int | None = None

    @classmethod
    def for_estimator(cls, dds: DdsTransport, estimator: object) -> OperatorListener | None:
        """A listener for ``estimator``, or None (no subscription at all) when it cannot
        follow anyone."""
        return cls(dds, estimator) if can_follow(estimator) else None

    def saw(self, index: int, skeletons: Sequence[Skeleton]) -> None:
        """Keep frame ``index``'s skeletons, as the estimator gave them, to carry the
        operator through."""
        self._frames.append((index, tuple(skeletons)))

    def apply(self) -> int | None:
        """Tell the estimator the operator before its next frame: the newest received since
        the last call when newer than the one it follows, else the one it follows, each
        carried to the newest frame seen; returns the frame of the tracker's operator in
        force (None: none received yet, and the estimator is told nothing)."""
        newest = self._newest()
        if newest is not None and (self.followed_frame is None or newest.index > self.followed_frame):
            self.followed_frame, self._operator, self._from = newest.index, newest.operator, newest.index
        if self.followed_frame is None:
            return None
        self._carry()
        follow_operator(self._estimator, self._operator)
        return self.followed_frame

    def _carry(self) -> None:
        """Find the operator in each kept frame from ``_from`` on, in order; through a frame
        with no one on their points (they were lost there) the last found is kept."""
        for index, skeletons in self._frames:
            if index < self._from or self._operator is None:
                continue
            found = followed_index(skeletons, self._operator)
            if found is not None:
                self._operator = skeletons[found]
            self._from = index + 1

    def _newest(self) -> OperatorMessage | None:
        newest: OperatorMessage | None = None
        for _, data in take(self._sub, "estimator"):
            try:
                message = read_operator_message(data)
            except ValueError as err:
                logger.warning("estimator: ignoring an operator message: %s", err)
                continue
            if newest is None or message.index > newest.index:
                newest = message
        return newest
