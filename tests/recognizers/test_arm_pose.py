"""The arm-gesture stage on a live frame's operator."""

from __future__ import annotations

import math

import pytest

from wigwag.app import load_gestures
from wigwag.features.arm_angles import ARM_ANGLE_NAMES, skeleton_arm_angles
from wigwag.recognizers.arm_pose import ArmPoseRecognizer
from wigwag.sources.synthetic import SyntheticOperator
from wigwag.tracking import OperatorTracker
from wigwag.types import NOTHING


@pytest.mark.slow
@pytest.mark.parametrize("gestures", ["marshalling", "cycling"])
def test_a_live_frame_gets_the_answer_and_angles_of_the_batch_path(gestures: str) -> None:
    templates = load_gestures(gestures)
    recognizer = ArmPoseRecognizer(templates)
    tracker = OperatorTracker()
    seen = set()
    with SyntheticOperator() as source:
        for frame in source:
            operator = tracker.update(list(frame.skeletons or ()), frame.t)
            if operator is None:
                continue
            (gesture,) = recognizer.recognize([operator], operator, frame.t)
            angles = skeleton_arm_angles(operator, templates.convention)
            names, scores = templates.decision(angles)
            assert gesture.name == names[0]
            assert gesture.score == (float(scores[0]) if names[0] != NOTHING else 0.0)
            expected = dict(zip(ARM_ANGLE_NAMES, angles.tolist(), strict=True))
            got = gesture.payload["angles"]
            assert got.keys() == expected.keys()
            assert all(got[k] == expected[k] or (math.isnan(got[k]) and math.isnan(expected[k])) for k in got)
            seen.add(gesture.name)
    assert len(seen - {NOTHING}) >= 2, seen  # the script shows gestures, not only nothing
