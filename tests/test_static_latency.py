"""A static hand command's delay on a fixed real recording, and the street video that must
stay silent, with the shipped filter settings: thumbs_up.mp4's thumb (onset labelled in
benchmarks/labels/onsets.yaml) to the first motion command at the robot, in frames,
against issue 26's goal of 300 ms turned into frames at the video's own rate (a strict
xfail while the goal is not met: it turns into a failure the day it is), and no frame
later than the shipped filter's measured 10. open_close_pointer's Pointer and canned's thumb
down, on the filter's fast path, do reach the goal: on real photos held still (not video),
which canned's fast path takes only because the hand is still."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from benchmarks.bench_latency import ONSETS, run_video
from wigwag.app import build_pipeline
from wigwag.robots import LogRobot
from wigwag.sources import open_source
from wigwag.types import Velocity

pytestmark = [pytest.mark.realdata, pytest.mark.slow]

STATIC_GOAL_S = 0.300
VIDEO = "videos/thumbs_up.mp4"
#: Enough frames for the onset (53) and a slow filter's confirmation after it.
FRAMES = 90
#: What the shipped canned filter measured (bench_filter_curve.py); the default took 11.
MEASURED_FRAMES = 10
#: A real photo of an index up (HaGRID-style, held still as a 25 fps clip; not video).
POINTER_PHOTO = "hagrid_photos/none/00b85ea4-8c5d-4302-b847-0a5de1d7dab2.jpg"
#: A real photo of a thumb down, held still as a 25 fps clip (not video): canned's fast path,
#: which asks for a still hand, takes it.
THUMB_DOWN_PHOTO = "hagrid_photos/none/0a038096-c14f-46ac-9155-980161ebc440.jpg"
#: What canned's fast path measured on it (bench_filter_curve.py); its slow path takes 10.
MEASURED_HELD_FRAMES = 5
#: Every shipped hand set: each has a teleop profile of its own, with its own filter.
HAND_SETS = ("canned", "finger_bits", "hand27", "open_close_pointer")


def _thumb_frames() -> tuple[int | None, int]:
    label = yaml.safe_load(ONSETS.read_text(encoding="utf-8"))[VIDEO]
    found = run_video(VIDEO, "canned", label, FRAMES, prime=False)
    return found["frames"]["robot"], math.floor(STATIC_GOAL_S * found["fps"])


@pytest.mark.xfail(
    strict=True,
    reason="issue 26: the canned set's slow path (10 of 10 frames, 0.04 s, min_score 0.6, chosen from "
    "bench_filter_curve.py) moves the robot 10 frames after the thumb; its fast path asks for a "
    "hand still to 0.5 palm lengths per second, and this hand is still rising into the shape "
    "(5-33 palms per second over the 12 frames after the onset); without that condition a fast "
    "path that reaches 7 frames adds false motion between SFINGE3D's gestures",
)
def test_the_canned_thumb_up_moves_the_robot_within_the_goal(shared_data: Path) -> None:
    delay, goal = _thumb_frames()
    assert delay is not None and delay <= goal, f"first motion {delay} frames after the thumb, goal {goal}"


def test_the_canned_thumb_up_moves_the_robot_no_later_than_measured(shared_data: Path) -> None:
    delay, goal = _thumb_frames()
    assert goal == 7, "floor(300 ms x 25 fps)"
    assert delay is not None and delay <= MEASURED_FRAMES, f"first motion {delay} frames after the thumb"


def _held_photo_frames(photo: str, hands: str) -> tuple[int | None, int]:
    """Frames from a held photo's labelled onset to the first motion command through
    ``hands``, and the goal in frames (floor(300 ms x 25 fps) = 7)."""
    label = yaml.safe_load(ONSETS.read_text(encoding="utf-8"))[photo]
    found = run_video(photo, hands, label, label["onset"] + 30, prime=False)
    goal = math.floor(STATIC_GOAL_S * found["fps"])
    assert goal == 7, "floor(300 ms x 25 fps)"
    return found["frames"]["robot"], goal


def test_a_sure_pointer_moves_the_robot_within_the_goal_on_the_fast_path(shared_data: Path) -> None:
    # open_close_pointer's profile confirms a Pointer scored >= 0.999 on 5 frames in a row;
    # without that fast path its 12 of 12 frames and 0.3 s take 19 frames.
    delay, goal = _held_photo_frames(POINTER_PHOTO, "open_close_pointer")
    assert delay is not None and delay <= goal, f"first motion {delay} frames after the Pointer, goal {goal}"


def test_a_thumb_held_still_moves_the_robot_within_the_goal_on_canned_s_fast_path(shared_data: Path) -> None:
    # The photo is still by construction, so the stillness condition lets the fast path
    # (5 frames scored >= 0.99) fire; without it, or with the hand's speed unknown, the
    # slow path takes 10 frames, which fails this.
    delay, goal = _held_photo_frames(THUMB_DOWN_PHOTO, "canned")
    assert delay is not None and delay <= MEASURED_HELD_FRAMES <= goal, f"first motion {delay} frames after"


@pytest.mark.parametrize("hands", HAND_SETS)
def test_a_street_where_nobody_signals_gets_no_motion_command_from_a_hand_set(
    shared_data: Path, hands: str
) -> None:
    robot = LogRobot()
    with open_source(str(shared_data / "media" / "videos" / "street_multi_person.avi")) as frames:
        summary = build_pipeline(frames, hands=hands, robot=robot).run()
    assert summary.frames == 205
    moving = [c for _, c in robot.commands if isinstance(c, Velocity) and (c.linear or c.angular)]
    assert not moving, f"{hands}: {len(moving)} motion commands on the street"
