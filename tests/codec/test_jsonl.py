"""Round trips through wigwag's wire formats: JSON (wigwag.codec.jsonl) and ROS messages
(wigwag.ros.codec), and the codec's NaN guard as Ros2Robot uses it."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
import pytest

from wigwag.codec.jsonl import (
    EndOfStream,
    EventsMessage,
    FrameMessage,
    command_from_dict,
    command_line,
    commands_message,
    decode,
    encode,
    end_message,
    event_change_line,
    event_from_json,
    event_json,
    events_message,
    frame_message,
    gesture_from_json,
    gesture_json,
    gestures_message,
    read_events_message,
    read_frame_message,
    recorded_frame_line,
    skeleton_from_json,
    skeleton_json,
)
from wigwag.codec.log_lines import exit_log_line, log_line, log_text, stall_log_line
from wigwag.skeletons import MP_HAND21
from wigwag.types import (
    Cancel,
    Command,
    Event,
    Gesture,
    Layout,
    NavigateTo,
    Publish,
    Skeleton,
    Stop,
    Velocity,
    command_as_dict,
)

COMMANDS: list[Command] = [
    Velocity(0.25, -0.5),
    Stop(),
    NavigateTo(x=2.0, y=-1.0, yaw=math.pi / 2),
    NavigateTo(x=1.0, y=3.0),
    NavigateTo(waypoint="B"),
    Publish(topic="/say", type="std_msgs/String", data={"data": "hello"}),
    Cancel(),
]


def hand(*, world: bool = True, track_id: int | None = None) -> Skeleton:
    rng = np.random.default_rng(7)
    points = rng.uniform(0, 1, (21, 3))
    points[[5, 17]] = np.nan  # two missing joints
    return Skeleton(
        MP_HAND21,
        points,
        np.where(np.isnan(points[:, 0]), np.nan, 0.9),
        world=rng.normal(0, 0.05, (21, 3)) if world else None,
        handedness="Right",
        track_id=track_id,
        image_size=(640, 480),
    )


def through_text(message: dict[str, Any]) -> dict[str, Any]:
    return decode(encode(message))


def assert_same_skeleton(a: Skeleton, b: Skeleton) -> None:
    assert a.layout == b.layout
    np.testing.assert_array_equal(a.points, b.points)  # NaN where NaN, bit for bit elsewhere
    np.testing.assert_array_equal(a.scores, b.scores)
    if a.world is None:
        assert b.world is None
    else:
        assert b.world is not None
        np.testing.assert_array_equal(a.world, b.world)
    assert (a.handedness, a.track_id, a.image_size) == (b.handedness, b.track_id, b.image_size)


# --- JSON ----------------------------------------------------------------------------------


def test_a_skeleton_with_missing_joints_and_world_points_round_trips_through_json() -> None:
    skeleton = hand(world=True, track_id=3)
    data = through_text(skeleton_json(skeleton))
    assert data["points"][5] == [None, None, None]
    assert_same_skeleton(skeleton, skeleton_from_json(data))


def test_a_skeleton_of_an_unregistered_layout_carries_its_joints_and_bones() -> None:
    layout = Layout(name="three", joints=("a", "b", "c"), bones=(("a", "b"), ("b", "c")))
    skeleton = Skeleton(layout, np.array([[0.1, 0.2, 0.0], [np.nan] * 3, [0.5, 0.5, 0.1]]), np.ones(3))
    back = skeleton_from_json(through_text(skeleton_json(skeleton)))
    assert_same_skeleton(skeleton, back)


def test_a_skeleton_with_the_wrong_number_of_points_is_refused_by_name() -> None:
    data = skeleton_json(hand())
    data["points"] = data["points"][:3]
    with pytest.raises(ValueError, match="points"):
        skeleton_from_json(data)


@pytest.mark.parametrize("score", [0.87654321, math.nan])
def test_a_gesture_round_trips_through_json_with_its_score_exact(score: float) -> None:
    gesture = Gesture("forward", score, 1.5, recognizer="templates")
    data = through_text(gesture_json(gesture))
    assert data["score"] == (None if math.isnan(score) else score)
    back = gesture_from_json(data, 1.5)
    assert (back.name, back.t, back.recognizer) == ("forward", 1.5, "templates")
    assert back.score == score or (math.isnan(back.score) and math.isnan(score))


def test_the_log_form_of_a_gesture_rounds_its_score_and_keeps_nan() -> None:
    assert gesture_json(Gesture("a", 0.123456, 0.0, recognizer="r"), digits=4)["score"] == 0.1235
    assert math.isnan(gesture_json(Gesture("a", math.nan, 0.0, recognizer="r"), digits=4)["score"])


def test_an_event_and_no_event_round_trip_through_json() -> None:
    event = Event("stop", t=2.25, since=1.125, score=0.75)
    assert event_from_json(through_text({"e": event_json(event)})["e"]) == event
    assert event_json(None) is None
    assert event_from_json(None) is None


def test_the_log_form_of_an_event_has_no_time_and_rounds() -> None:
    event = Event("stop", t=2.25, since=1.123456, score=0.987654)
    assert event_json(event, digits=4) == {"name": "stop", "since": 1.1235, "score": 0.9877}


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: type(c).__name__)
def test_every_command_kind_round_trips_through_json(command: Command) -> None:
    text = json.dumps(command_as_dict(command))
    assert command_from_dict(json.loads(text)) == command


def test_an_unknown_command_type_is_refused_with_the_known_ones() -> None:
    with pytest.raises(ValueError, match="velocity, stop"):
        command_from_dict({"type": "dance"})


def test_a_frame_message_round_trips_with_every_skeleton() -> None:
    skeletons = [hand(track_id=1), hand(world=False)]
    message = read_frame_message(through_text(frame_message(12, 0.4, skeletons, source="cam")))
    assert isinstance(message, FrameMessage)
    assert (message.index, message.t, message.source) == (12, 0.4, "cam")
    for a, b in zip(skeletons, message.skeletons, strict=True):
        assert_same_skeleton(a, b)


def test_gestures_and_events_messages_round_trip() -> None:
    gestures = [Gesture("left", 0.5, 3.0, recognizer="r"), Gesture("right", 0.25, 3.0, recognizer="r")]
    event = Event("left", t=3.0, since=2.5, score=0.5)
    data = through_text(events_message(7, 3.0, operator=True, gestures=gestures, event=event))
    assert read_events_message(data) == EventsMessage(7, 3.0, True, tuple(gestures), event)
    listed = through_text(gestures_message(7, 3.0, gestures))
    assert [gesture_from_json(g, 3.0) for g in listed["gestures"]] == gestures


def test_the_end_of_stream_reads_as_such_on_every_topic() -> None:
    end = through_text(end_message(9, 1.5))
    assert read_frame_message(end) == read_events_message(end) == EndOfStream(9, 1.5)


def test_strict_encoding_refuses_nan_and_lenient_encoding_writes_null() -> None:
    with pytest.raises(ValueError):
        encode({"x": math.nan})
    assert encode({"x": math.nan, "n": np.float32(0.5), "i": np.int64(3)}, strict=False) == (
        '{"x":null,"n":0.5,"i":3}'
    )


def test_a_log_line_is_written_as_the_golden_logs_have_it() -> None:
    line = log_line(
        1.234567,
        3,
        operator=True,
        gestures=[Gesture("forward", 0.912345, 1.234567, recognizer="templates")],
        event=Event("forward", t=1.2, since=1.000049, score=math.nan),
        commands=[Velocity(0.2, 0.0)],
        automaton={"state": "idle"},
    )
    assert log_text(line) == (
        '{"t": 1.2346, "frame": 3, "operator": true, "gestures": [{"name": "forward", "score": 0.9123, '
        '"recognizer": "templates"}], "event": {"name": "forward", "since": 1.0, "score": NaN}, '
        '"commands": [{"type": "velocity", "linear": 0.2, "angular": 0.0}], "automaton": {"state": "idle"}}\n'
    )


def test_log_lines_round_trip_through_their_text() -> None:
    lines = [
        log_line(0.5, 1, operator=False, gestures=[], event=None, commands=[]),
        exit_log_line(2.0, [Stop()], "idle"),
        stall_log_line(1.23456, 0.98765, [Stop()]),
    ]
    for line in lines:
        assert decode(log_text(line)) == line
    assert [command_from_dict(c) for c in lines[1]["commands"]] == [Stop()]
    assert (lines[2]["t"], lines[2]["stalled_s"], lines[2]["reason"]) == (1.2346, 0.988, "stall")


def test_a_recordings_lines_put_time_first_and_keep_the_command() -> None:
    gestures = [Gesture("a", math.nan, 1.0, recognizer="r")]
    assert list(gestures_message(2, 1.0, gestures, time_first=True)) == ["t", "frame", "gestures"]
    assert list(gestures_message(2, 1.0, gestures)) == ["frame", "t", "gestures"]
    line = command_line(1.0, 2, 5, False, NavigateTo(x=1.0, y=2.0))
    assert command_from_dict(decode(encode(line, strict=False))) == NavigateTo(x=1.0, y=2.0)
    assert event_change_line(1.0, 2, None) == {"t": 1.0, "frame": 2, "name": None}
    assert event_change_line(1.0, 2, Event("a", 1.0, 0.5, math.nan))["score"] is None
    frame = decode(encode(recorded_frame_line(1.0, 2, 0, [hand()]), strict=False))
    assert_same_skeleton(hand(), skeleton_from_json(frame["skeletons"][0]))
    assert commands_message(None, 1.0, [Stop()], reason="exit")["commands"] == [{"type": "stop"}]


# --- ROS messages ---------------------------------------------------------------------------

ros = pytest.importorskip("wigwag.ros.codec", reason="cyclonedds (wigwag's own ROS 2 types) is not installed")


@pytest.mark.parametrize("command", [Velocity(0.25, -0.5), Velocity(0.0, 1.0)])
def test_a_velocity_round_trips_through_a_twist(command: Velocity) -> None:
    twist = ros.twist_from_command(command)
    assert ros.velocity_from_twist(type(twist).deserialize(twist.serialize())) == command


def test_stop_is_the_zero_twist() -> None:
    assert ros.twist_from_command(Stop()) == ros.twist_from_command(Velocity(0.0, 0.0))
    assert ros.velocity_from_twist(ros.twist_from_command(Stop())) == Velocity(0.0, 0.0)


@pytest.mark.parametrize("command", [Velocity(math.nan, 0.0), Velocity(0.1, math.inf)])
def test_the_twist_codec_refuses_a_non_finite_velocity(command: Velocity) -> None:
    with pytest.raises(ValueError, match="finite"):
        ros.twist_from_command(command)
    with pytest.raises(ValueError, match="finite"):
        ros.twist_stamped_from_command(command, 1.0, frame_id="base_link")


def test_a_stamped_twist_is_the_twist_with_a_header() -> None:
    stamped = ros.twist_stamped_from_command(Velocity(0.5, 0.1), 2.5, frame_id="base_link")
    assert stamped.twist == ros.twist_from_command(Velocity(0.5, 0.1))
    assert (stamped.header.frame_id, ros.seconds_from_time(stamped.header.stamp)) == ("base_link", 2.5)


@pytest.mark.parametrize("yaw", [0.0, 1.0, -2.5])
def test_a_goal_round_trips_through_a_pose_stamped(yaw: float) -> None:
    goal = ros.pose_stamped_from_navigate(NavigateTo(x=1.5, y=-2.0, yaw=yaw), 3.0)
    back = ros.navigate_from_pose_stamped(type(goal).deserialize(goal.serialize()))
    assert (back.x, back.y) == (1.5, -2.0)
    assert back.yaw == pytest.approx(yaw)


@pytest.mark.parametrize("world", [False, True])
def test_a_skeletons_points_round_trip_through_a_pose_array(world: bool) -> None:
    skeleton = hand(world=world)
    message = ros.pose_array_from_skeleton(skeleton, 1.0)
    expected = skeleton.world if skeleton.world is not None else skeleton.points
    np.testing.assert_array_equal(ros.points_from_pose_array(message), expected)


def test_an_exact_stamp_is_kept_to_the_nanosecond() -> None:
    stamp = ros.time_from_ns(1_700_000_000_123_456_789)
    message = ros.pose_array_from_skeleton(hand(), stamp)
    assert (message.header.stamp.sec, message.header.stamp.nanosec) == (1_700_000_000, 123_456_789)


def test_markers_of_several_skeletons_take_their_ids_from_track_ids_or_order() -> None:
    markers = ros.marker_array_from_skeletons([hand(track_id=4), hand()], 0.0).markers
    assert [m.id for m in markers] == [8, 9, 2, 3]
    grey = (0.6, 0.6, 0.6, 1.0)
    cleared = ros.marker_array_from_skeletons([hand(), hand()], 0.0, other_color=grey, delete_all=True)
    first, *rest = cleared.markers
    assert (first.action, [m.id for m in rest]) == (first.DELETEALL, [0, 1, 2, 3])
    assert rest[2].color.r == pytest.approx(0.6)
    assert rest[0].color.g == pytest.approx(0.5)


def test_json_round_trips_through_a_string_message() -> None:
    message = ros.string_from_json({"frame": 1, "t": 0.5, "x": math.nan}, strict=False)
    assert ros.json_from_string(type(message).deserialize(message.serialize())) == {
        "frame": 1,
        "t": 0.5,
        "x": None,
    }


# --- Ros2Robot builds its Twists through the codec ------------------------------------------


class _Writer:
    def __init__(self) -> None:
        self.sent: list[Any] = []
        self.subscriber_count = 1

    def publish(self, message: Any) -> None:
        self.sent.append(message)


class _Link:
    kind = "fake"

    def __init__(self) -> None:
        self.writers: dict[str, _Writer] = {}

    def writer(self, topic: str, msg_type: type) -> _Writer:
        return self.writers.setdefault(topic, _Writer())

    def take_odometry(self) -> list[Any]:
        return []

    @property
    def odometry_publisher_count(self) -> int:
        return 0

    def poll(self) -> None:
        pass

    def close(self) -> None:
        pass


@pytest.mark.parametrize("stamped", [False, True])
def test_ros2_robot_sends_the_codecs_twists_and_zero_for_nan(
    monkeypatch: pytest.MonkeyPatch, stamped: bool
) -> None:
    import wigwag.robots.ros2 as ros2

    link = _Link()
    monkeypatch.setattr(ros2.Ros2Robot, "_open_link", staticmethod(lambda *args: link))
    built: list[Velocity | Stop] = []

    def spy(command: Velocity | Stop) -> Any:
        built.append(command)
        return ros.twist_from_command(command)

    def stamped_spy(command: Velocity | Stop, t: Any, *, frame_id: str) -> Any:
        built.append(command)
        return ros.twist_stamped_from_command(command, t, frame_id=frame_id)

    monkeypatch.setattr(ros2, "twist_from_command", spy)
    monkeypatch.setattr(ros2, "twist_stamped_from_command", stamped_spy)
    robot = ros2.Ros2Robot(stamped=stamped)
    robot.execute(Velocity(0.25, 0.5), 1.0)
    robot.execute(Velocity(math.nan, 0.5), 1.5)
    robot.close(2.0)
    sent = next(iter(link.writers.values())).sent
    twists = [m.twist if stamped else m for m in sent]
    assert built[:2] == [Velocity(0.25, 0.5), Velocity(0.0, 0.0)]  # the NaN became a zero
    assert twists[:2] == [ros.twist_from_command(Velocity(0.25, 0.5)), ros.twist_from_command(Stop())]
    if stamped:
        assert ros.seconds_from_time(sent[0].header.stamp) == 1.0
