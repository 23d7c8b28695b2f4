"""MultiPose keeps looking for an operator the tracker has just lost sight of (issue 27).

:class:`~wigwag.estimators.multi_pose.MultiPose` runs its detector on one view every
``detect_every`` frames. A person lost behind a bystander crossing in front of them is then
found again up to ``detect_every`` frames after they are back in view: 0.4 s at 25 fps,
often more, as the view in turn may not be the one they stand in. For the operator that is
too long (the tracker gives up on them after ``lost_after``, and the robot waits stopped).

:class:`OperatorSearch` remembers where the tracker's operator was (their person's ROI on
the last frame the tracker followed them, :meth:`OperatorSearch.told`). While the operator
is missing, for up to :data:`SEARCH_S` after they were last followed, each frame runs the
detector on one square view around that ROI (:data:`SEARCH_VIEW` times its side, clipped
to the frame); what it finds goes through MultiPose's own check for newcomers (the
landmark model twice, not a tracked person or a part of one). So the operator comes back
on the frame they reappear. The landmark model is not tried on the last ROI itself every
frame: a close-up's ROI is several times the person's height and takes in whoever stands
near, so it found parts of other people and cost two landmark runs a frame, where the
detector on the view costs about two thirds of one and finds the operator on the same
frame (tests/estimators/test_follow_search.py). A frame where a tracked person's ROI is in
the operator's last place (the person in front of them) is not searched: whatever is found
there is that person. The cost is that one detector run, and the landmark runs of what it
finds, on the frames an operator is missing only; nothing while the operator is followed,
nor in a run without a tracker's operator (one person: ``--max-people 1`` never builds a
MultiPose).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from wigwag.estimators.follow import followed_index
from wigwag.types import Frame, Skeleton

if TYPE_CHECKING:
    from wigwag.estimators.multi_pose import MultiPose, PersonRoi, _Person

__all__ = ["SEARCH_S", "SEARCH_VIEW", "OperatorSearch", "search_view"]

#: Seconds after the operator was last followed that their last place is searched on every
#: frame. A bystander walking past covers an operator for 0.5-1 s (docs/operator.md);
#: after this, MultiPose's detector in turn still finds them, within ``detect_every``
#: frames, while the tracker holds a covered operator for up to 3 s (tracking.COVER_HOLD_S).
SEARCH_S = 1.5
#: The detector's view around the operator's last ROI, in ROI sides: the ROI is already the
#: person's size times 1.25, and a person who moved on a little while covered stays inside.
SEARCH_VIEW = 1.75


def search_view(roi: PersonRoi, width: int, height: int) -> tuple[int, int, int] | None:
    """The (left, top, side) square around ``roi``, :data:`SEARCH_VIEW` times its side, moved
    (and shrunk to the frame's short side) to lie inside a ``width`` x ``height`` frame;
    None for an ROI too small or not finite."""
    side = min(SEARCH_VIEW * roi.size, width, height)
    if not (math.isfinite(side) and math.isfinite(roi.x) and math.isfinite(roi.y)) or side < 16:
        return None
    left = min(max(roi.x - side / 2, 0.0), width - side)
    top = min(max(roi.y - side / 2, 0.0), height - side)
    return int(left), int(top), int(side)


class OperatorSearch:
    """Where the tracker's operator was, and whether to search for them this frame."""

    def __init__(self) -> None:
        self._roi: PersonRoi | None = None  # the operator's ROI when last followed
        self._seen_at = -math.inf  # the frame time they were last followed
        self._now = -math.inf  # this frame's time (from the frame, never the wall clock)
        self._followed = False
        #: Frames searched (the cost's count, read by benchmarks/bench_crossing_video.py).
        self.searches = 0

    def told(self, operator: Skeleton | None, people: list[_Person]) -> None:
        """The tracker's operator after a frame (None: hidden, lost or nobody yet), among
        ``people``, MultiPose's tracked persons that frame."""
        index = followed_index([person.skeleton for person in people], operator)
        self._followed = index is not None
        if index is not None:
            self._roi, self._seen_at = people[index].roi, self._now

    def run(self, pose: MultiPose, rgb: np.ndarray, frame: Frame, count: int) -> None:
        """Before ``pose`` updates its people on ``frame`` (``count``-th of the video): while
        the operator is missing, look for them at their last place (the module's text)."""
        self._now = frame.t
        roi = self._roi
        if self._followed or roi is None or pose.static_image_mode or frame.t - self._seen_at > SEARCH_S:
            return
        if any(roi.same_place(person.roi) for person in pose._people):
            # Somebody tracked stands there (the person in front, or a region that slid
            # onto them): a detection there would be theirs, and their region slides back
            # onto the operator as they reappear. Nothing to search for.
            return
        height, width = rgb.shape[:2]
        view = search_view(roi, width, height)
        found = [] if view is None else pose.detect(rgb, [view])
        self.searches += 1
        pose._add_newcomers(rgb, found, count, frame.size)
