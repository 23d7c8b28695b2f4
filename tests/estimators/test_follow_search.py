"""MultiPose searches the last place of an operator the tracker has lost sight of
(estimators/operator_search.py), so they are found again on the frame they reappear.

Real footage: two copies of ``thumbs_up.mp4`` side by side (the right one mirrored), the
left person the operator. For a few frames the left half is black (the operator fully
covered), while the right person stays in view and tracked, so MultiPose's detector runs
only in turn. The test tells MultiPose the operator as the tracker would (their skeleton
while seen, None while hidden).
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from wigwag.estimators import operator_search
from wigwag.estimators.multi_pose import MultiPose, PersonRoi
from wigwag.estimators.operator_search import SEARCH_VIEW, search_view
from wigwag.types import Frame, Skeleton

VIDEO = SHARED_DATA / "media" / "videos" / "thumbs_up.mp4"
#: Frames shown, the first covered one and the first seen again.
FRAMES, COVERED, BACK = 12, 6, 9
#: The operator's points lie at x 0.25-0.26 of the frame (median); a skeleton found further
#: right is the other person seen through the operator's ROI (a close-up's ROI is wide).
LEFT = 0.35


def test_the_search_view_is_a_square_around_the_last_region_inside_the_frame() -> None:
    assert search_view(PersonRoi(500, 300, 200, 0.0), 1280, 720) == (325, 125, int(SEARCH_VIEW * 200))
    # At the frame's edge it moves in; larger than the frame's short side, it shrinks to it.
    assert search_view(PersonRoi(20, 700, 200, 0.0), 1280, 720) == (0, 720 - 350, 350)
    assert search_view(PersonRoi(640, 360, 600, 0.0), 1280, 720) == (280, 0, 720)
    assert search_view(PersonRoi(640, 360, 4, 0.0), 1280, 720) is None  # too small to search
    assert search_view(PersonRoi(float("nan"), 360, 200, 0.0), 1280, 720) is None


def _frames() -> list[np.ndarray]:
    if not VIDEO.is_file():
        pytest.skip(f"real video not found at {VIDEO} (tests read ../shared/data beside the repository)")
    capture = cv2.VideoCapture(str(VIDEO))
    pairs = []
    try:
        while len(pairs) < FRAMES:
            ok, image = capture.read()
            assert ok, len(pairs)
            small = cv2.resize(image, (640, 360), interpolation=cv2.INTER_AREA)
            pair = np.zeros((360, 1280, 3), dtype=np.uint8)
            if not COVERED <= len(pairs) < BACK:
                pair[:, :640] = small
            pair[:, 640:] = small[:, ::-1]
            pairs.append(pair)
    finally:
        capture.release()
    return pairs


def _operator_frames(pairs: list[np.ndarray]) -> list[bool]:
    """Run MultiPose over ``pairs``, told the left person while seen: per frame, whether
    the left person (the operator, median x under :data:`LEFT`) was among the skeletons."""
    estimator = MultiPose(max_people=3)
    found = []
    try:
        for index, image in enumerate(pairs):
            skeletons = estimator.estimate(Frame(t=index / 25, index=index, image=image))
            left: Skeleton | None = next((s for s in skeletons if np.nanmedian(s.points[:, 0]) < LEFT), None)
            found.append(left is not None)
            estimator.follow(left if not COVERED <= index < BACK else None)
    finally:
        estimator.close()
    return found


@pytest.mark.realdata
@pytest.mark.slow
def test_a_covered_operator_is_found_again_on_the_frame_they_reappear(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    pairs = _frames()
    found = _operator_frames(pairs)
    assert all(found[:COVERED]) and not any(found[COVERED:BACK]), found
    assert found[BACK], found  # the first frame back
    assert all(found[BACK:]), found
    # Without the search, the detector's turn (every 10th frame, a tile every 2nd) finds
    # them later: the search is what finds them at once.
    monkeypatch.setattr(operator_search, "SEARCH_S", 0.0)
    assert not _operator_frames(pairs[: BACK + 1])[BACK]
