"""benchmarks/bench_filter_curve.py's rule and its SFINGE3D hands: the choice of a filter
setting from the curve, the floors a setting keeps, and Leap joints made into MediaPipe's
21 landmarks."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from benchmarks.bench_filter_curve import (
    BASELINE,
    SOURCES,
    Stream,
    _profile,
    choose,
    leap_hand,
    non_gesture_stretches,
    overrides,
    replay,
)
from wigwag.learn.sequences import SFINGE3D_JOINTS, read_sfinge3d_recordings
from wigwag.skeletons import MP_HAND21
from wigwag.types import Gesture


def _point(delay: float, false_events: int, **setting: Any) -> dict[str, Any]:
    point: dict[str, Any] = {
        **setting,
        "static_frames_p50": delay,
        "static_frames_p95": delay,
        "static_missed": 0,
        "early_motion_commands": 0,
        "stop_missed": 0,
        "stop_event_frames_max": 3,
        "false_events": false_events * len(SOURCES),
        "false_motion_commands": 0,
    }
    for source in SOURCES:
        point[f"{source}_false_events"] = false_events
        point[f"{source}_false_motion_commands"] = 0
    return point


def test_the_choice_is_the_shortest_delay_with_no_more_false_events_than_today() -> None:
    today = _point(11, 5, **BASELINE)
    faster_but_noisier = _point(3, 6, k=2, n=3, min_hold=0.0, min_score=0.0)
    faster_and_quiet = _point(7, 5, k=6, n=6, min_hold=0.0, min_score=0.6)
    slower_and_quieter = _point(9, 1, k=8, n=8, min_hold=0.0, min_score=0.6)
    chosen = choose([today, faster_but_noisier, faster_and_quiet, slower_and_quieter])
    assert chosen is faster_and_quiet


def test_today_stays_when_every_shorter_setting_adds_false_events_or_loses_a_stop() -> None:
    today = _point(11, 5, **BASELINE)
    noisier = _point(3, 6, k=2, n=3, min_hold=0.0, min_score=0.0)
    later_stop = _point(6, 5, k=6, n=6, min_hold=0.0, min_score=0.9) | {"stop_event_frames_max": 9}
    assert choose([today, noisier, later_stop]) is today


def test_a_set_without_a_static_instance_keeps_today() -> None:
    today = _point(11, 5, **BASELINE) | {"static_frames_p50": None, "static_frames_p95": None}
    assert choose([today, _point(3, 0, k=2, n=3, min_hold=0.0, min_score=0.0)]) is today


def test_a_setting_keeps_the_floor_a_profile_set_for_its_own_recognizer() -> None:
    def stream(name: str) -> Stream:
        return Stream(name, name, _profile(name), 25.0, "real video")

    setting = {"k": 6, "n": 6, "min_hold": 0.04, "min_score": 0.6}
    off = {"sure_frames": 0, "sure_score": None, "sure_max_speed": None}
    assert overrides(stream("open_close_pointer"), setting) == setting | off | {"min_score": 0.8}
    assert overrides(stream("canned"), setting) == setting | off
    assert overrides(stream("canned"), {"shipped": True}) is None
    # The fast path's options reach the filter too, and the floor stays under them; a
    # setting without them turns a profile's own off (open_close_pointer ships one).
    sure = setting | {"sure_frames": 4, "sure_score": 0.99}
    assert overrides(stream("open_close_pointer"), sure) == sure | {"min_score": 0.8, "sure_max_speed": None}
    assert overrides(stream("canned"), sure) == sure | {"sure_max_speed": None}
    still = sure | {"sure_max_speed": 0.5}
    assert overrides(stream("canned"), still) == still


def test_the_replay_gives_the_filter_each_frame_s_speed() -> None:
    # A thumb up scored 1.0 on every frame at 25 fps, the hand still or moving: the
    # stillness gate lets the fast path fire on its fifth frame only for the still hand.
    setting = {"k": 10, "n": 10, "min_hold": 0.04, "min_score": 0.6}
    setting |= {"sure_frames": 5, "sure_score": 0.99, "sure_max_speed": 0.5}
    onsets = {}
    for speed in (0.1, 3.0):
        stream = Stream("thumb", "canned", _profile("canned"), 25.0, "made up")
        stream.steps = [
            (i / 25.0, (Gesture("thumb_up", 1.0, i / 25.0, "test"),), True, speed) for i in range(20)
        ]
        onsets[speed] = replay(stream, setting).events
    assert onsets == {0.1: [(4, "thumb_up")], 3.0: [(10, "thumb_up")]}


@pytest.mark.realdata
def test_leap_joints_become_a_hand_with_the_wrist_behind_the_palm(shared_data: Path) -> None:
    recording = read_sfinge3d_recordings(shared_data / "sequences" / "sfinge3d")[0]
    hands = leap_hand(recording.frames)
    assert hands.shape == (len(recording.frames), len(MP_HAND21), 3)
    joint = {name: i for i, name in enumerate(MP_HAND21.joints)}
    palm = SFINGE3D_JOINTS.index("palm") * 7
    leap_palm = recording.frames[:, palm : palm + 2] * np.array([1.0, -1.0]) / 500.0 + np.array([0.5, 0.8])
    wrist, middle = hands[:, joint["wrist"], :2], hands[:, joint["middle_finger_mcp"], :2]
    # The palm's centre is halfway between the estimated wrist and the middle finger's MCP.
    np.testing.assert_allclose((wrist + middle) / 2.0, leap_palm, atol=1e-9)
    assert np.all(hands[:, joint["wrist"], 2] == 0.0)  # depth relative to the wrist
    stretches = non_gesture_stretches(recording)
    assert stretches and all(end - start >= 20 for start, end in stretches)
    for _name, first, last in recording.truth:
        assert all(end <= first - 10 or start > last + 10 for start, end in stretches)
