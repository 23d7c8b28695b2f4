"""The operator's speed between frames, in hand sizes (or shoulder widths) per second: the
stillness the filter's fast path may ask for."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wigwag.features.stillness import MIN_SHARED_JOINTS, keypoint_speed, skeleton_size, skeleton_speed
from wigwag.skeletons import MP_HAND21, MP_POSE33
from wigwag.stillness import OperatorSpeed
from wigwag.types import Skeleton

DT = 0.04  # 25 fps
#: A palm 0.1 image heights long: the wrist below the middle finger's MCP.
PALM = 0.1


def _hand(
    shift: tuple[float, float] = (0.0, 0.0), *, scale: float = 1.0, track_id: int | None = 1
) -> Skeleton:
    rng = np.random.default_rng(0)  # the same hand every call: only shift and scale change it
    offsets = rng.uniform(-1.5, 1.5, size=(len(MP_HAND21), 3)) * PALM
    offsets[MP_HAND21.index("wrist")] = (0.0, 0.0, 0.0)
    offsets[MP_HAND21.index("middle_finger_mcp")] = (0.0, -PALM, 0.0)
    points = np.array([0.5 + shift[0], 0.6 + shift[1], 0.0]) + scale * offsets
    return Skeleton(layout=MP_HAND21, points=points, scores=np.ones(len(MP_HAND21)), track_id=track_id)


def test_a_hand_that_does_not_move_has_speed_zero() -> None:
    assert skeleton_speed(_hand(), _hand(), DT) == 0.0


def test_speed_is_the_displacement_in_palm_lengths_per_second() -> None:
    # A tenth of a palm in one frame at 25 fps: 2.5 palms per second.
    moved = skeleton_speed(_hand(), _hand((0.0, PALM / 10)), DT)
    assert moved == pytest.approx(2.5)
    # A hand twice as near the camera moving twice as far is as fast: the unit is its palm.
    near = skeleton_speed(_hand(scale=2.0), _hand((2 * PALM / 10, 0.0), scale=2.0), DT)
    assert near == pytest.approx(2.5)


def test_the_median_ignores_a_few_joints_that_jump() -> None:
    jumpy = _hand()
    points = jumpy.points.copy()
    points[MP_HAND21.index("pinky_tip")] += 0.3  # three palms: a misplaced landmark
    points[MP_HAND21.index("thumb_tip")] -= 0.3
    assert skeleton_speed(_hand(), Skeleton(MP_HAND21, points, jumpy.scores, track_id=1), DT) == 0.0


def test_the_first_frame_another_person_or_no_time_give_an_unknown_speed() -> None:
    assert math.isnan(skeleton_speed(None, _hand(), DT))
    assert math.isnan(skeleton_speed(_hand(), None, DT))
    assert math.isnan(skeleton_speed(_hand(track_id=1), _hand(track_id=2), DT))
    for dt in (0.0, -DT, math.nan):
        assert math.isnan(skeleton_speed(_hand(), _hand(), dt))


def test_missing_joints_are_skipped_and_too_few_give_an_unknown_speed() -> None:
    hand = _hand()
    points = hand.points.copy()
    points[MP_HAND21.index("pinky_tip")] = np.nan
    assert skeleton_speed(hand, Skeleton(MP_HAND21, points, hand.scores, track_id=1), DT) == 0.0
    few = np.full_like(points, np.nan)
    few[: MIN_SHARED_JOINTS - 1] = points[: MIN_SHARED_JOINTS - 1]
    assert math.isnan(keypoint_speed(points, few, DT, size=PALM))
    # No wrist: no palm, so no unit to measure in.
    points[MP_HAND21.index("wrist")] = np.nan
    assert math.isnan(skeleton_speed(hand, Skeleton(MP_HAND21, points, hand.scores, track_id=1), DT))
    assert math.isnan(keypoint_speed(points, points, DT, size=0.0))


def test_a_body_is_measured_in_shoulder_widths() -> None:
    points = np.full((len(MP_POSE33), 3), np.nan)
    for i, joint in enumerate(("left_shoulder", "right_shoulder", "left_elbow", "right_elbow")):
        points[MP_POSE33.index(joint)] = (0.3 + 0.1 * (i % 2), 0.4 + 0.1 * (i // 2), 0.0)
    assert skeleton_size(points, MP_POSE33) == pytest.approx(0.1)
    body = Skeleton(MP_POSE33, points, np.ones(len(MP_POSE33)))
    moved = Skeleton(MP_POSE33, points + np.array([0.01, 0.0, 0.0]), body.scores)
    assert skeleton_speed(body, moved, DT) == pytest.approx(2.5)  # a tenth of the width per frame


def test_operator_speed_follows_a_stream_and_forgets_a_lost_operator() -> None:
    meter = OperatorSpeed()
    speeds = [meter.update(hand, i * DT) for i, hand in enumerate([_hand(), _hand(), None, _hand(), _hand()])]
    assert math.isnan(speeds[0]) and speeds[1] == 0.0
    assert math.isnan(speeds[2]) and math.isnan(speeds[3])  # lost, then back: unknown again
    assert speeds[4] == 0.0
