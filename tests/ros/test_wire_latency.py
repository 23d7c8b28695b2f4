"""The stop on the wire: open_hand.mp4 (real, onset labelled in benchmarks/labels/onsets.yaml)
played at its own rate into the ROS 2 robot as ``wigwag run --robot ros2 --realtime`` drives
it (a guard in its own process relays ``cmd_vel_in`` to ``cmd_vel``), DDS on loopback, and
read by another process. Issue 26's goal: the zero Twist on the wire within 150 ms of the
palm, here in frames at the video's own rate."""

from __future__ import annotations

import math
import random
from collections.abc import Iterator
from typing import Any

import pytest
import yaml

from benchmarks.bench_latency import MEDIA, ONSETS, run_wire

pytestmark = [pytest.mark.realdata, pytest.mark.slow, pytest.mark.dds, pytest.mark.subprocess]

STOP_GOAL_S = 0.150
VIDEO = "videos/open_hand.mp4"
#: Enough for the onset (46) and a few frames after it; the run ends there (end of input).
FRAMES = 60


@pytest.fixture(scope="module")
def on_the_wire() -> Iterator[dict[str, Any]]:
    if not (MEDIA / VIDEO).is_file():
        pytest.skip(f"real data not found at {MEDIA / VIDEO} (tests read ../shared/data beside the repo)")
    label = yaml.safe_load(ONSETS.read_text(encoding="utf-8"))[VIDEO]
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("ROS_DOMAIN_ID", str(random.randint(1, 200)))
        yield run_wire(VIDEO, "finger_bits", label, FRAMES, prime=True)


def test_the_finger_bits_zero_twist_reaches_another_process_within_the_stop_goal(
    on_the_wire: dict[str, Any],
) -> None:
    goal = math.floor(STOP_GOAL_S * on_the_wire["fps"])
    assert on_the_wire["clock"]["shared"]
    frames, ms = on_the_wire["frames"]["wire"], on_the_wire["wire_ms"]
    assert frames is not None, "no zero Twist for the stop arrived on cmd_vel"
    assert frames <= goal, f"the stop arrived {ms} ms ({frames} frames) after the palm, goal {goal} frames"
    # The stop's own Twist, not an earlier one: published after the palm's frame was due.
    assert 0.0 < on_the_wire["publish_ms"] <= on_the_wire["wire_ms"]


def test_the_exit_stop_at_the_end_of_input_reaches_the_wire(on_the_wire: dict[str, Any]) -> None:
    exit_stop = on_the_wire["exit"]
    assert exit_stop["arrived"] and exit_stop["zero"], exit_stop
    assert 0.0 < exit_stop["ms_after_last_frame_due"] < 1000.0, exit_stop


def test_every_twist_the_robot_sent_arrived_through_the_guard(on_the_wire: dict[str, Any]) -> None:
    assert on_the_wire["twists_sent"] > FRAMES // 2  # primed: a forward Twist every frame before the palm
    assert on_the_wire["twists_lost"] == 0
