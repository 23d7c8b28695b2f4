"""Sessions recorded as ROS 2 bags: what ROS tools read in them, and replay to the same commands."""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pytest

pytest.importorskip("rosbags", reason="rosbags (the ROS 2 bag library) is not installed")

from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from wigwag.app import build_pipeline, load_gestures
from wigwag.bags import BagRecorder, Session, is_bag, read_session
from wigwag.bags.bagdir import reindex
from wigwag.errors import SourceError, WigwagError
from wigwag.learn.agreement import commands_from_log, compare_commands, recorded_labels, score_session
from wigwag.pipeline import StageRecord
from wigwag.recognizers import ArmPoseRecognizer
from wigwag.recognizers.hands import HandGestureRecognizer
from wigwag.skeletons import MP_HAND21, MP_POSE33
from wigwag.sources import open_source
from wigwag.sources.bag import BagSource
from wigwag.sources.synthetic import SyntheticOperator
from wigwag.types import (
    NOTHING,
    Cancel,
    Event,
    Frame,
    Gesture,
    Layout,
    NavigateTo,
    Publish,
    Skeleton,
    Stop,
    Velocity,
    command_as_dict,
)

TYPESTORE = get_typestore(Stores.ROS2_HUMBLE)


@dataclass(frozen=True)
class Recorded:
    bag: Path
    log: Path
    session: Session


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Recorded:
    """The synthetic operator's whole demo script, run on the simulator, logged and recorded."""
    folder = tmp_path_factory.mktemp("recorded")
    bag, log = folder / "session.mcap", folder / "run.jsonl"
    pipeline = build_pipeline(
        SyntheticOperator(), gestures="marshalling", robot="sim", log=log, taps=[BagRecorder(bag)]
    )
    pipeline.run()
    return Recorded(bag, log, read_session(bag))


def _pose(seed: int, layout: Layout = MP_POSE33) -> Skeleton:
    rng = np.random.default_rng(seed)
    points = rng.random((len(layout), 3))
    scores = rng.random(len(layout))
    points[[1, 4]] = np.nan
    scores[[1, 4]] = 0.0
    return Skeleton(layout, points, scores, image_size=(640, 480))


def _records(tmp_path: Path, records: list[StageRecord], *, start_ns: int = 0) -> Path:
    bag = tmp_path / "records.mcap"
    with BagRecorder(bag, start_ns=start_ns) as recorder:
        for record in records:
            recorder.write(record)
    return bag


def _messages(bag: Path) -> list[tuple[str, str, int, object]]:
    """Every message of every connection, deserialised with the ROS 2 Humble type store."""
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        return [
            (c.topic, c.msgtype, stamp, reader.deserialize(raw, c.msgtype))
            for c, stamp, raw in reader.messages()
        ]


# --- Round trip ---------------------------------------------------------------------------


def test_a_recording_holds_the_commands_of_the_run_log(recorded: Recorded) -> None:
    logged = commands_from_log(recorded.log)
    kinds = Counter(c["type"] for _, c in recorded.session.commands)
    assert kinds["velocity"] > 100 and kinds["stop"] >= 2
    assert compare_commands(logged, recorded.session.commands) == []
    # The log rounds times to 0.1 ms; the bag keeps them exact.
    assert [c for _, c in logged] == [c for _, c in recorded.session.commands]


def test_replaying_a_recording_gives_the_same_commands_at_the_same_times(
    recorded: Recorded, tmp_path: Path
) -> None:
    replay_bag, replay_log = tmp_path / "replay.mcap", tmp_path / "replay.jsonl"
    with BagSource(recorded.bag) as source:
        pipeline = build_pipeline(
            source,
            gestures="marshalling",
            robot="sim",
            estimator="passthrough",
            log=replay_log,
            taps=[BagRecorder(replay_bag)],
        )
        summary = pipeline.run()
    assert summary.frames == len(recorded.session.frames)
    assert commands_from_log(replay_log) == commands_from_log(recorded.log)
    replayed = read_session(replay_bag)
    assert compare_commands(recorded.session.commands, replayed.commands, time_tolerance=0.0) == []
    assert replayed.commands == recorded.session.commands


@pytest.mark.subprocess
def test_recorded_skeletons_are_the_source_skeletons_nan_joints_included(recorded: Recorded) -> None:
    frames = recorded.session.frames
    source = list(SyntheticOperator())
    assert [(f.t, f.index) for f in frames] == [(f.t, f.index) for f in source]
    missing = 0
    for got, sent in zip(frames, source, strict=True):
        assert len(got.skeletons) == len(sent.skeletons or ())
        for a, b in zip(got.skeletons, sent.skeletons or (), strict=True):
            assert a.layout == b.layout and a.image_size == b.image_size
            np.testing.assert_array_equal(a.points, b.points)  # NaN where NaN
            np.testing.assert_array_equal(a.scores, b.scores)
            missing += int(np.isnan(a.points).any(axis=1).sum())
        assert got.operator == (0 if got.skeletons else None)
    assert missing > 0  # the figure drops the odd joint


def test_every_skeleton_field_survives_the_round_trip(tmp_path: Path) -> None:
    hand = _pose(1, MP_HAND21)
    world = np.where(np.isnan(hand.points), np.nan, hand.points * 0.1)
    hand = Skeleton(MP_HAND21, hand.points, hand.scores, world=world, handedness="left", track_id=7)
    # A layout wigwag does not register travels with the recording.
    natops = Layout("NATOPS8", tuple(f"j{i}" for i in range(8)), (("j0", "j1"),))
    custom = Skeleton(natops, np.full((8, 3), np.nan), np.zeros(8))
    frame = Frame(t=1 / 3, index=5, skeletons=(hand, custom))
    bag = _records(tmp_path, [StageRecord(t=1 / 3, frame=frame, skeletons=(hand, custom))])

    (recorded,) = read_session(bag).frames
    assert (recorded.t, recorded.index, recorded.operator) == (1 / 3, 5, None)
    got_hand, got_custom = recorded.skeletons
    np.testing.assert_array_equal(got_hand.points, hand.points)
    assert got_hand.world is not None
    np.testing.assert_array_equal(got_hand.world, world)
    np.testing.assert_array_equal(got_hand.scores, hand.scores)
    assert (got_hand.handedness, got_hand.track_id, got_hand.image_size) == ("left", 7, None)
    assert got_custom.layout == natops
    assert np.isnan(got_custom.points).all()


# --- What ROS tools see -------------------------------------------------------------------


def test_every_message_deserialises_with_the_ros2_humble_type_store(recorded: Recorded) -> None:
    messages = _messages(recorded.bag)
    counts = Counter(topic for topic, *_ in messages)
    assert {t: n for t, (_, n) in recorded.session.topics.items()} == counts
    types = {topic: msgtype for topic, msgtype, *_ in messages}
    assert types == {
        "/wigwag/session": "std_msgs/msg/String",
        "/wigwag/skeletons": "std_msgs/msg/String",
        "/wigwag/keypoints": "geometry_msgs/msg/PoseArray",
        "/wigwag/markers": "visualization_msgs/msg/MarkerArray",
        "/wigwag/image/annotations": "visualization_msgs/msg/ImageMarker",
        "/wigwag/gestures": "std_msgs/msg/String",
        "/wigwag/events": "std_msgs/msg/String",
        "/wigwag/latency": "std_msgs/msg/String",
        "/wigwag/commands": "std_msgs/msg/String",
        "/cmd_vel": "geometry_msgs/msg/Twist",
        "/wigwag/robot/pose": "geometry_msgs/msg/PoseStamped",
        "/wigwag/robot/path": "nav_msgs/msg/Path",
    }
    frames = recorded.session.frames
    assert counts["/wigwag/skeletons"] == counts["/wigwag/markers"] == len(frames)
    assert counts["/wigwag/keypoints"] == sum(len(f.skeletons) for f in frames)

    twists = [m for topic, _, _, m in messages if topic == "/cmd_vel"]
    sent = [c for _, c in recorded.session.commands if c["type"] in {"velocity", "stop"}]
    assert len(twists) == len(sent)
    for twist, command in zip(twists, sent, strict=True):
        assert twist.linear.x == command.get("linear", 0.0)  # type: ignore[attr-defined]
        assert twist.angular.z == command.get("angular", 0.0)  # type: ignore[attr-defined]

    stamps = {f.stamp_ns for f in frames}
    for topic, _, stamp, message in messages:
        if topic == "/wigwag/keypoints":
            assert len(message.poses) == len(MP_POSE33)  # type: ignore[attr-defined]
            assert message.header.frame_id == "camera"  # type: ignore[attr-defined]
            header = message.header  # type: ignore[attr-defined]
            assert header.stamp.sec * 10**9 + header.stamp.nanosec == stamp
            assert stamp in stamps
    first = next(f for f in frames if f.skeletons)
    assert first.stamp_ns == round(first.t * 1e9)  # start_ns defaults to 0


def test_keypoints_are_the_pose_arrays_of_wigwag_ros_convert(recorded: Recorded) -> None:
    pytest.importorskip("cyclonedds", reason="cyclonedds (wigwag's own ROS 2 types) is not installed")
    from wigwag.ros.codec import pose_array_from_skeleton

    frame = next(f for f in recorded.session.frames if f.skeletons)
    with AnyReader([recorded.bag], default_typestore=TYPESTORE) as reader:
        connections = [c for c in reader.connections if c.topic == "/wigwag/keypoints"]
        _, stamp, raw = next(reader.messages(connections=connections))
    assert stamp == frame.stamp_ns
    assert bytes(raw) == pose_array_from_skeleton(frame.skeletons[0], frame.t).serialize()


def test_commands_go_to_their_ros_topics_and_all_to_the_commands_topic(tmp_path: Path) -> None:
    commands = (
        Velocity(0.25, -0.5),
        NavigateTo(x=2.0, y=-1.0, yaw=math.pi / 2),
        NavigateTo(waypoint="B"),
        Publish("/control_arm", "std_msgs.msg.String", {"data": "pick_up D"}),
        Publish("led", "std_msgs/String", "on"),
        Publish("/odom_reset", "geometry_msgs/msg/Twist", {"linear": {"x": 1.0}}),
        Cancel(),
    )
    report = {"state": "q1", "accepted": "go_to"}
    event = Event("go_to", t=0.5, since=0.5, score=0.9)
    frame = Frame(t=0.5, index=3, skeletons=())
    records = [
        StageRecord(
            t=0.5,
            frame=frame,
            gestures=(Gesture("go_to", 0.9, 0.5, "templates"),),
            event=event,
            commands=commands,
            automaton=report,
        ),
        StageRecord(t=0.5, commands=(Stop(),), automaton={"state": "q1"}, final=True),
    ]
    bag = _records(tmp_path, records, start_ns=1_700_000_000_000_000_000)
    by_topic: dict[str, list[object]] = {}
    for topic, _, stamp, message in _messages(bag):
        assert stamp == 1_700_000_000_500_000_000
        by_topic.setdefault(topic, []).append(message)

    twists = by_topic["/cmd_vel"]
    assert [(m.linear.x, m.angular.z) for m in twists] == [(0.25, -0.5), (0.0, 0.0)]  # type: ignore[attr-defined]
    (goal,) = by_topic["/goal_pose"]
    assert (goal.pose.position.x, goal.pose.position.y) == (2.0, -1.0)  # type: ignore[attr-defined]
    assert goal.pose.orientation.z == pytest.approx(math.sqrt(0.5))  # type: ignore[attr-defined]
    assert goal.header.frame_id == "map"  # type: ignore[attr-defined]
    assert [m.data for m in by_topic["/control_arm"]] == ["pick_up D"]  # type: ignore[attr-defined]
    assert [m.data for m in by_topic["/led"]] == ["on"]  # type: ignore[attr-defined]
    assert "/odom_reset" not in by_topic  # not a std_msgs/String: on the commands topic only

    session = read_session(bag)
    assert session.commands == tuple((0.5, command_as_dict(c)) for c in (*commands, Stop()))
    assert session.gestures[0][2][0].name == "go_to"
    assert session.events == ({"t": 0.5, "frame": 3, "name": "go_to", "since": 0.5, "score": 0.9},)
    assert session.automaton == ({"t": 0.5, "frame": 3, "state": "q1", "accepted": "go_to"},)


def test_the_images_option_records_decodable_jpeg_frames(tmp_path: Path) -> None:
    video = tmp_path / "tiny.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter.fourcc(*"MJPG"), 10.0, (64, 48))
    for i in range(5):
        writer.write(np.full((48, 64, 3), 40 * i, np.uint8))
    writer.release()
    bag = tmp_path / "images.mcap"
    with open_source(str(video)) as source:
        pipeline = build_pipeline(source, estimator="passthrough", taps=[BagRecorder(bag, images=True)])
        frames = pipeline.run().frames
    assert frames == 5

    images = [m for topic, _, _, m in _messages(bag) if topic == "/wigwag/image/compressed"]
    assert len(images) == read_session(bag).images == frames
    for i, message in enumerate(images):
        assert message.format == "jpeg"  # type: ignore[attr-defined]
        decoded = cv2.imdecode(np.asarray(message.data, np.uint8), cv2.IMREAD_COLOR)  # type: ignore[attr-defined]
        assert decoded.shape == (48, 64, 3)
        assert abs(float(decoded.mean()) - 40 * i) < 6
    with BagSource(bag, images=True) as replay:
        assert [f.image.shape for f in replay if f.image is not None] == [(48, 64, 3)] * 5
    with BagSource(bag) as replay:
        assert all(f.image is None for f in replay)


def test_a_source_can_retime_a_recording(recorded: Recorded) -> None:
    with BagSource(recorded.bag, fps=30.0) as source:
        times = [f.t for f in source][:3]
    assert times == [0.0, 1 / 30, 2 / 30]
    assert BagSource(recorded.bag).fps == pytest.approx(15.0)


# --- Paths and errors ---------------------------------------------------------------------


@pytest.mark.slow
def test_a_path_ending_in_mcap_is_that_file_and_any_other_a_bag_folder(
    recorded: Recorded, chunked: Recorded
) -> None:
    assert recorded.bag.is_file() and is_bag(recorded.bag)
    with Reader(recorded.bag) as reader:  # the lone file, as rosbags and ros2 bag open it
        assert reader.message_count == sum(count for _, count in recorded.session.topics.values())
    assert sorted(p.name for p in chunked.bag.iterdir()) == ["metadata.yaml", "session.mcap"]
    assert is_bag(chunked.bag) and is_bag(chunked.bag / "session.mcap")
    inner = read_session(chunked.bag / "session.mcap")
    assert inner.commands == chunked.session.commands == recorded.session.commands


def test_a_recorder_refuses_to_overwrite_an_existing_bag_unless_told(tmp_path: Path) -> None:
    bag = tmp_path / "old.mcap"
    _records(tmp_path / "a", [StageRecord(t=0.0, frame=Frame(0.0, 0), commands=(Velocity(1.0, 0.0),))])
    os.replace(tmp_path / "a" / "records.mcap", bag)
    with pytest.raises(WigwagError, match=r"old\.mcap exists already"):
        BagRecorder(bag)
    with BagRecorder(bag, overwrite=True) as recorder:
        recorder.write(StageRecord(t=0.0, frame=Frame(0.0, 0), commands=(Stop(),)))
    assert read_session(bag).commands == ((0.0, {"type": "stop"}),)

    folder = tmp_path / "notes"
    folder.mkdir()
    (folder / "todo.txt").write_text("keep me")
    with pytest.raises(WigwagError, match="not a ROS 2 bag"):
        BagRecorder(folder, overwrite=True)
    assert (folder / "todo.txt").exists()


def test_an_open_recording_has_every_frame_older_than_flush_seconds_on_disk(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    """What a reader finds while the recorder still runs is what a SIGKILL would leave."""
    bag = tmp_path / "live.mcap"
    recorder = BagRecorder(bag, flush_seconds=0.05)
    for i in range(5):
        recorder.write(StageRecord(t=i / 30, frame=Frame(i / 30, i), skeletons=(_pose(i),)))
    # No further frame comes (a stalled camera): the recorder writes them out by itself.
    deadline = time.monotonic() + 5
    frames: list[int] = []
    with caplog.at_level(logging.WARNING, logger="wigwag"):
        while len(frames) < 5 and time.monotonic() < deadline:
            time.sleep(0.02)
            with contextlib.suppress(SourceError):  # nothing on disk yet
                frames = [f.index for f in read_session(bag).frames]
    assert frames == [0, 1, 2, 3, 4]
    assert "was not closed" in caplog.records[-1].getMessage()
    recorder.close()
    assert len(read_session(bag).frames) == 5


def test_a_recorder_that_never_wrote_leaves_nothing(tmp_path: Path) -> None:
    with BagRecorder(tmp_path / "unused.mcap"):
        pass
    assert not (tmp_path / "unused.mcap").exists()


def _foreign_bag(path: Path) -> None:
    with Writer(path, version=8, storage_plugin=StoragePlugin.MCAP) as writer:
        connection = writer.add_connection("/chatter", "std_msgs/msg/String", typestore=TYPESTORE)
        message = TYPESTORE.types["std_msgs/msg/String"](data="hello")
        writer.write(connection, 0, TYPESTORE.serialize_cdr(message, "std_msgs/msg/String"))


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        ("missing", "no such file"),
        ("empty_folder", "no metadata.yaml and no .mcap file"),
        ("compressed", "compression_mode 'file' is not supported"),
        ("random_mcap", "not an MCAP file"),
        ("foreign", "not a wigwag recording"),
    ],
)
def test_a_missing_foreign_or_non_mcap_bag_is_a_clear_source_error(
    tmp_path: Path, damage: str, message: str
) -> None:
    bag = tmp_path / "bad.mcap"
    if damage == "foreign":
        _foreign_bag(bag)
    elif damage == "random_mcap":
        bag.write_bytes(np.random.default_rng(0).bytes(4096))
    elif damage == "empty_folder":
        bag.mkdir()
    elif damage == "compressed":
        bag.mkdir()
        (bag / "bad.mcap.mcap.zstd").write_bytes(b"(zstd frames)")
        information = {"storage_identifier": "mcap", "compression_mode": "file", "relative_file_paths": ["x"]}
        (bag / "metadata.yaml").write_text(json.dumps({"rosbag2_bagfile_information": information}))
    for read in (read_session, BagSource):
        with pytest.raises(SourceError, match=message) as caught:
            read(bag)
        assert str(bag) in str(caught.value)


@pytest.fixture(scope="module")
def chunked(tmp_path_factory: pytest.TempPathFactory) -> Recorded:
    """The demo again, its chunks written out every millisecond: a cut anywhere keeps most."""
    folder = tmp_path_factory.mktemp("chunked")
    bag, log = folder / "session", folder / "run.jsonl"
    recorder = BagRecorder(bag, flush_seconds=0.001)
    build_pipeline(SyntheticOperator(), gestures="marshalling", robot="sim", log=log, taps=[recorder]).run()
    return Recorded(bag, log, read_session(bag))


def _damaged_copy(recorded: Recorded, bag: Path, damage: str) -> None:
    bag.mkdir()
    data = (recorded.bag / "session.mcap").read_bytes()
    if damage == "truncated":
        data = data[: len(data) // 2]
    (bag / "bad.mcap").write_bytes(data)
    metadata = (recorded.bag / "metadata.yaml").read_text().replace("session.mcap", "bad.mcap")
    if damage == "garbage_metadata":
        metadata = ": : [not yaml"
    if damage != "no_metadata":
        (bag / "metadata.yaml").write_text(metadata)


@pytest.mark.parametrize(
    ("damage", "note", "whole"),
    [
        ("no_metadata", "was not closed (the recording was interrupted): no metadata.yaml", True),
        ("garbage_metadata", "is damaged: metadata.yaml: not valid YAML", True),
        ("truncated", "was not closed (the recording was interrupted): bad.mcap: byte", False),
    ],
)
def test_an_unclosed_or_damaged_bag_gives_what_it_holds_with_a_warning(
    chunked: Recorded, tmp_path: Path, caplog: pytest.LogCaptureFixture, damage: str, note: str, whole: bool
) -> None:
    recorded = chunked
    bag = tmp_path / "bad"
    _damaged_copy(recorded, bag, damage)
    with caplog.at_level(logging.WARNING, logger="wigwag"):
        session = read_session(bag)
    frames = recorded.session.frames
    assert [f.index for f in session.frames] == [f.index for f in frames[: len(session.frames)]]
    assert (len(session.frames) == len(frames)) is whole and len(session.frames) > len(frames) // 3
    (warning,) = [r.getMessage() for r in caplog.records]
    assert warning.startswith(f"{bag} {note}")
    assert f"Recovered {len(session.frames)} frames" in warning and "wigwag bag reindex" in warning
    with caplog.at_level(logging.WARNING, logger="wigwag"):
        assert len(list(BagSource(bag))) == len(session.frames)
    assert is_bag(bag)


def test_reindexing_makes_a_killed_bag_whole_for_rosbags_and_quiet_for_wigwag(
    chunked: Recorded, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    bag = tmp_path / "bad"
    _damaged_copy(chunked, bag, "truncated")
    with caplog.at_level(logging.WARNING, logger="wigwag"):
        before = read_session(bag)
    repair = reindex(bag)
    assert repair.rewritten and repair.lost_bytes > 0 and repair.problems
    assert {p.name for p in bag.iterdir()} == {"metadata.yaml", "bad.mcap"}
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="wigwag"):
        after = read_session(bag)
    assert not caplog.records
    assert [f.index for f in after.frames] == [f.index for f in before.frames]
    assert after.commands == before.commands and after.topics == before.topics
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        assert reader.message_count == sum(count for _, count in after.topics.values())
    again = reindex(bag)
    assert not again.rewritten and not again.problems


# --- Scoring against a recording ----------------------------------------------------------


def test_the_recording_recognizer_agrees_with_itself_on_every_frame(
    recorded: Recorded, caplog: pytest.LogCaptureFixture
) -> None:
    session = recorded.session
    labels = recorded_labels(session)
    stable = recorded_labels(session, stable=True)
    assert len(labels) == len(stable) == len(session.frames)
    assert {"forward", "left", "right", "stop", "slow_down"} <= set(stable)
    assert stable[0] == NOTHING
    templates = load_gestures("marshalling")
    with caplog.at_level(logging.WARNING, logger="wigwag"):
        evaluation = score_session(session, ArmPoseRecognizer(templates), known=templates.classes_)
    assert evaluation.accuracy == 1.0 and evaluation.n == len(session.frames)
    assert not caplog.records, "the names are the model's: nothing to warn of"


def test_a_model_of_other_gestures_scored_on_a_recording_is_warned_of_once(
    recorded: Recorded, caplog: pytest.LogCaptureFixture
) -> None:
    hands = HandGestureRecognizer.from_spec("seed002")  # hand signs; of the arm signals only stop
    with caplog.at_level(logging.WARNING, logger="wigwag"):
        score_session(recorded.session, hands, known=hands.classes_)
    (warning,) = [r.getMessage() for r in caplog.records]
    foreign, _, rest = warning.partition(" are not classes of the model (")
    assert foreign.startswith(f"{recorded.bag}: the recording's gestures ")
    assert "forward" in foreign and "slow_down" in foreign and "stop" not in foreign
    assert rest.startswith("attention, ") and "scored as the open set" in rest
