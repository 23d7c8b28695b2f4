"""A stop's delay on a fixed real recording: open_hand.mp4's open palm (onset labelled in
benchmarks/labels/onsets.yaml) to the stop at the robot, in frames, against issue 26's goal
of 150 ms turned into frames at the video's own rate."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from benchmarks.bench_latency import ONSETS, run_video

pytestmark = [pytest.mark.realdata, pytest.mark.slow]

STOP_GOAL_S = 0.150
VIDEO = "videos/open_hand.mp4"
#: Enough frames for the onset (46) and a slow filter's confirmation after it.
FRAMES = 90


def _stop_frames(hands: str) -> tuple[int | None, int]:
    label = yaml.safe_load(ONSETS.read_text(encoding="utf-8"))[VIDEO]
    found = run_video(VIDEO, hands, label, FRAMES, prime=True)
    return found["frames"]["robot"], math.floor(STOP_GOAL_S * found["fps"])


def test_the_finger_bits_stop_reaches_the_robot_within_the_goal(shared_data: Path) -> None:
    delay, goal = _stop_frames("finger_bits")
    assert delay is not None and delay <= goal, f"stop {delay} frames after the palm, goal {goal}"


@pytest.mark.xfail(
    strict=True,
    reason="issue 26: the canned model names the rising open palm 5 frames after its onset (6 frames in all)",
)
def test_the_canned_open_palm_stop_reaches_the_robot_within_the_goal(shared_data: Path) -> None:
    delay, goal = _stop_frames("canned")
    assert delay is not None and delay <= goal, f"stop {delay} frames after the palm, goal {goal}"
