"""The split pipeline's estimator told the operator: the recognizer node sends the tracker's
operator on ``operator`` and the estimator node hands it to MultiPose before each frame, so
an operator smaller than a bystander is updated on every frame, as in ``wigwag run``.

The messages as round trips and bad data; the two ends over loopback DDS in this process;
and ``wigwag launch`` on real footage: two real clips of ``thumbs_up.mp4`` composited at test
time (in tmp), the operator small in the middle, a bystander twice her size beside her."""

from __future__ import annotations

import dataclasses
import itertools
import logging
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("cyclonedds", reason="cyclonedds (Cyclone DDS for Python) is not installed")

from tests.ros.test_nodes import (  # noqa: F401 (fixtures: the children, loopback DDS)
    RUN_TIMEOUT,
    TIMEOUT,
    VIDEO,
    Spawn,
    loopback_dds,
    person,
    read_lines,
    spawn,
    unique,
)
from wigwag.codec.jsonl import decode, encode, read_frame_message, skeleton_json
from wigwag.codec.operator_topic import operator_message, read_operator_message
from wigwag.estimators.follow import followed_index
from wigwag.nodes.follow import FOLLOW_QOS, OperatorListener, OperatorTeller, can_follow
from wigwag.nodes.topics import OPERATOR_TOPIC, RELIABLE_STREAM, SKELETONS_TOPIC
from wigwag.ros.codec import string_from_json
from wigwag.ros.messages import String
from wigwag.ros.transport import DdsTransport
from wigwag.types import Skeleton

# --- The message -----------------------------------------------------------------------------


def test_the_operator_crosses_bit_for_bit_without_its_world_points() -> None:
    operator = person(3)
    message = read_operator_message(decode(encode(operator_message(12, 0.48, operator))))
    assert (message.index, message.t) == (12, 0.48)
    assert message.operator is not None and message.operator.world is None
    assert np.array_equal(message.operator.points, operator.points, equal_nan=True)
    assert np.array_equal(message.operator.scores, operator.scores, equal_nan=True)
    assert message.operator.track_id == operator.track_id


def test_no_operator_is_null() -> None:
    data = decode(encode(operator_message(4, 0.2, None)))
    assert data["operator"] is None
    assert read_operator_message(data).operator is None


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"frame": None}, "frame index"),
        ({"frame": True}, "frame index"),
        ({"frame": -1}, "frame index"),
        ({"t": "0.2"}, "finite time"),
        ({"t": None}, "finite time"),
        ({"operator": 3}, "a skeleton or null"),
        ({"operator": {"layout": "MP_POSE33"}}, "operator: skeleton without 'points'"),
        ({"operator": {"layout": "nobody", "points": [], "scores": []}}, "unknown layout"),
        ({"operator": {"layout": "MP_POSE33", "points": [[0, 0, 0]], "scores": [1]}}, "shape"),
        ({"operator": {**skeleton_json(person()), "image_size": []}}, "operator: "),
    ],
)
def test_a_malformed_operator_message_is_a_value_error_saying_what(
    change: dict[str, Any], message: str
) -> None:
    data = decode(encode(operator_message(4, 0.2, person())))
    with pytest.raises(ValueError, match=message):
        read_operator_message(data | change)
    without = {k: v for k, v in data.items() if k != "operator"}
    with pytest.raises(ValueError, match="needs operator"):
        read_operator_message(without)


# --- The two ends, over DDS in this process ----------------------------------------------------


class _Following:
    """Stands for MultiPose: keeps whom it was told to follow."""

    def __init__(self) -> None:
        self.told: list[Skeleton | None] = []

    def follow(self, operator: Skeleton | None) -> None:
        self.told.append(operator)


def _until(condition: Any, timeout: float = TIMEOUT) -> bool:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def _moved(skeleton: Skeleton, dx: float) -> Skeleton:
    return dataclasses.replace(skeleton, points=skeleton.points + np.array([dx, 0.0, 0.0]))


@pytest.mark.dds
def test_the_listener_carries_the_newest_operator_to_the_estimators_newest_frame(
    caplog: pytest.LogCaptureFixture,
) -> None:
    namespace, estimator = unique("wigwag_test"), _Following()
    with DdsTransport(namespace=namespace) as dds:
        listener = OperatorListener.for_estimator(dds, estimator)
        assert listener is not None
        assert listener.apply() is None and estimator.told == []  # nothing said: nothing told
        teller = OperatorTeller(dds)
        assert _until(lambda: teller.tell(0, 0.0, None))  # sent once the reader has matched
        assert _until(lambda: listener.apply() == 0)
        assert estimator.told[-1] is None
        # The estimator's frames 5 to 7: the operator moves 0.03 of their height a frame,
        # so frame 5's operator is not on frame 7's points (FOLLOW_DISTANCE 0.05).
        bystander, op5 = person(2), person(1)
        op6, op7 = _moved(op5, 0.03), _moved(op5, 0.06)
        assert followed_index([op7], op5) is None
        listener.saw(5, [bystander, op5])
        listener.saw(6, [op6, bystander])
        tracked = dataclasses.replace(op5, points=np.where(np.arange(33)[:, None] < 11, np.nan, op5.points))
        teller.tell(5, 0.2, tracked)  # the tracker's copy: some points blanked, no world
        assert _until(lambda: listener.apply() == 5)
        assert estimator.told[-1] is op6  # the estimator's own skeleton of its newest frame
        listener.saw(7, [bystander, op7])
        assert listener.apply() == 5 and estimator.told[-1] is op7  # and on, until the next
        listener.saw(8, [bystander])  # lost there: the last found is kept
        assert listener.apply() == 5 and estimator.told[-1] is op7
        stray = dds.publisher(OPERATOR_TOPIC, String, qos=FOLLOW_QOS)
        assert stray.wait_for_subscribers(timeout=TIMEOUT)
        bad = (
            (String(data="not json"), "skipping a message"),
            (string_from_json({"frame": 9, "t": 0.3}), "ignoring an operator message"),
            (string_from_json(operator_message(3, 0.1, None)), ""),  # older than 5
        )
        with caplog.at_level(logging.WARNING, logger="wigwag"):
            for message, said in bad:
                caplog.clear()
                stray.publish(message)
                time.sleep(0.05)
                assert _until(lambda said=said: listener.apply() == 5 and said in caplog.text), caplog.text
                assert estimator.told[-1] is op7  # ignored, no crash
        teller.tell(9, 0.3, None)  # the tracker lost them: the largest again
        assert _until(lambda: listener.apply() == 9) and estimator.told[-1] is None


@pytest.mark.dds
def test_an_estimator_that_cannot_follow_gets_no_listener_and_nothing_is_sent() -> None:
    from wigwag.estimators.mediapipe_solutions import MediaPipeHands, MediaPipePose
    from wigwag.estimators.multi_pose import MultiPose

    # Checked on the classes: MediaPipe Pose (max_people 1), Hands and pass-through.
    assert not any(can_follow(kind) for kind in (MediaPipePose, MediaPipeHands, object))
    assert can_follow(MultiPose) and can_follow(_Following())
    with DdsTransport(namespace=unique("wigwag_test")) as dds:
        assert OperatorListener.for_estimator(dds, object()) is None
        teller = OperatorTeller(dds)
        time.sleep(0.2)
        assert not teller.tell(0, 0.0, person())


# --- wigwag launch on real footage ------------------------------------------------------------

#: Frames of thumbs_up.mp4 the composite uses: the operator's from 64 (the woman holding her
#: thumb up), the bystander's from 4, mirrored; in-process MultiPose keeps both throughout.
_OPERATOR_FROM, _BYSTANDER_FROM, _FRAMES = 64, 4, 24
#: Where the two go in a 1280x720 frame: (top, left, height, width), bottom-aligned, so that a
#: region reaching past the frame's edge extends their bodies as the original's does.
_OPERATOR_AT, _BYSTANDER_AT = (432, 360, 288, 320), (180, 680, 540, 600)
#: x (normalised) between the two.
_BETWEEN = 0.53


def _composite(out: Path) -> Path:
    """The operator (thumbs_up.mp4's woman, 288 pixels high) in the middle of a 1280x720
    frame and a bystander (the same clip earlier, mirrored, 540 high) on the right."""
    import cv2

    capture, clip = cv2.VideoCapture(str(VIDEO)), {}
    wanted = set(range(_BYSTANDER_FROM, _BYSTANDER_FROM + _FRAMES))
    wanted |= set(range(_OPERATOR_FROM, _OPERATOR_FROM + _FRAMES))
    for index in range(max(wanted) + 1):
        if index not in wanted:
            assert capture.grab(), f"{VIDEO}: ends after {index} frames"  # decoded, not converted
            continue
        ok, image = capture.read()
        assert ok, f"{VIDEO}: ends after {index} frames"
        clip[index] = image[:, 200:1000]  # the woman, 800x720
    capture.release()
    writer = cv2.VideoWriter(str(out), cv2.VideoWriter.fourcc(*"mp4v"), 25.0, (1280, 720))
    for i in range(_FRAMES):
        canvas = np.zeros((720, 1280, 3), np.uint8)
        for image, (top, left, height, width) in (
            (cv2.flip(clip[_BYSTANDER_FROM + i], 1), _BYSTANDER_AT),
            (clip[_OPERATOR_FROM + i], _OPERATOR_AT),
        ):
            canvas[top : top + height, left : left + width] = cv2.resize(
                image, (width, height), interpolation=cv2.INTER_AREA
            )
        writer.write(canvas)
    writer.release()
    return out


def _updated(frames: list[list[Skeleton]], operator: bool) -> list[bool]:
    """Per frame after the first: whether the operator's (else the bystander's) skeleton is
    new, not the last one carried again; a frame without them counts as not updated."""

    def theirs(skeletons: list[Skeleton]) -> Skeleton | None:
        found = [s for s in skeletons if (float(np.nanmedian(s.points[:, 0])) < _BETWEEN) == operator]
        return found[0] if found else None

    seen = [theirs(f) for f in frames]
    return [
        a is not None and b is not None and not np.array_equal(a.points, b.points, equal_nan=True)
        for a, b in itertools.pairwise(seen)
    ]


@pytest.mark.dds
@pytest.mark.subprocess
@pytest.mark.realdata
@pytest.mark.slow
def test_launch_updates_a_smaller_operator_on_every_frame(spawn: Spawn, tmp_path: Path) -> None:  # noqa: F811
    if not VIDEO.exists():
        pytest.skip(f"real video not found at {VIDEO}")
    scene = _composite(tmp_path / "scene.mp4")
    namespace, log = unique("wigwag_test"), tmp_path / "split.jsonl"
    with DdsTransport(namespace=namespace) as dds:
        skeletons = dds.subscription(SKELETONS_TOPIC, String, qos=RELIABLE_STREAM)
        launch = spawn(
            "launch", "--source", str(scene), "--max-people", "2", "--tracker-policy", "central",
            "--namespace", namespace, "--robot", "log", "--reliable", "--log", str(log),
        )  # fmt: skip
        assert launch.proc.wait(timeout=RUN_TIMEOUT) == 0, launch.errors()
        sent = [decode(m.data) for m in skeletons.receive(timeout=TIMEOUT)]
    frames = [m for m in sent if "end" not in m]
    assert [m["frame"] for m in frames] == list(range(_FRAMES))
    # The tracker had an operator on every frame (central: the smaller), MultiPose both people.
    lines = [line for line in read_lines(log) if line["frame"] is not None]
    assert all(line["operator"] and line["people"] == 2 for line in lines), lines
    # The estimator follows the operator of a frame or two before (never one still to come;
    # bounds left loose for a loaded machine, whose pauses can make it later).
    followed = [m.get("followed_frame") for m in frames]
    assert followed[0] is None
    told = [(m["frame"], f) for m, f in zip(frames, followed, strict=True) if f is not None]
    assert told and told[0][0] <= 6 and all(0 < frame - f <= 6 for frame, f in told), followed
    decoded = [list(read_frame_message(m).skeletons) for m in frames]  # type: ignore[union-attr]
    start = told[0][0]
    # From then on the operator is updated on every frame and the larger bystander takes
    # the others' turn, every second frame; untold, it is the other way round.
    assert all(_updated(decoded, operator=True)[start - 1 :]), (followed, _updated(decoded, operator=True))
    bystander = _updated(decoded, operator=False)[start - 1 :]
    assert 0.3 <= np.mean(bystander) <= 0.7, bystander
