"""The Foxglove live view: a real WebSocket client (the ``websockets`` package speaking
Foxglove's protocol) connects to a real run, subscribes, and decodes what arrives."""

from __future__ import annotations

import contextlib
import json
import socket
import struct
import threading
import time
from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from wigwag.app import build_pipeline
from wigwag.bags import BagRecorder, read_session
from wigwag.bags.schema import deserialize
from wigwag.bags.topics import SessionTopics
from wigwag.errors import WigwagError
from wigwag.foxglove import FoxgloveView
from wigwag.pipeline import StageRecord
from wigwag.sources import open_source
from wigwag.sources.synthetic import SyntheticOperator
from wigwag.spec import PipelineSpec

websockets_sync = pytest.importorskip("websockets.sync.client", reason="the test client needs websockets")
from websockets.exceptions import ConnectionClosed  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
LAYOUT = ROOT / "docs" / "foxglove" / "wigwag_layout.json"
SUBPROTOCOL = "foxglove.sdk.v1"
#: The binary opcode of a message frame: opcode u8, subscription id u32, log time u64, payload.
MESSAGE_DATA = 1
FRAMES = 60  # 4 s of the synthetic operator at 15 fps: rest, then "forward"


@dataclass
class Received:
    """What a client got: the advertised channels by topic, and the decoded messages."""

    channels: dict[str, dict[str, Any]] = field(default_factory=dict)
    messages: dict[str, list[Any]] = field(default_factory=lambda: defaultdict(list))
    log_times: list[int] = field(default_factory=list)


def _advertised(ws: Any, want: set[str]) -> dict[str, dict[str, Any]]:
    channels: dict[str, dict[str, Any]] = {}
    deadline = time.monotonic() + 5
    while not want <= set(channels):
        message = json.loads(ws.recv(timeout=max(0.01, deadline - time.monotonic())))
        if message["op"] == "advertise":
            channels |= {c["topic"]: c for c in message["channels"]}
    return channels


def _wait_until(condition: Any, what: str) -> None:
    deadline = time.monotonic() + 5
    while not condition():
        assert time.monotonic() < deadline, what
        time.sleep(0.02)


@pytest.fixture(scope="module")
def received() -> Iterator[Received]:
    """One run of the synthetic operator driving the simulator in the warehouse, served
    live, with a client subscribed to every channel before the first frame."""
    got = Received()
    with FoxgloveView(port=0) as view:
        want = set(SessionTopics().topics())
        with websockets_sync.connect(view.url, subprotocols=[SUBPROTOCOL], open_timeout=5) as ws:
            got.channels = _advertised(ws, want)
            by_id = {c["id"]: c for c in got.channels.values()}
            subscriptions = [{"id": i, "channelId": c["id"]} for i, c in enumerate(got.channels.values())]
            ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))
            _wait_until(lambda: set(view.subscribed()) == set(got.channels), "the subscriptions took")
            channel_of = {s["id"]: by_id[s["channelId"]] for s in subscriptions}
            pipeline = build_pipeline(
                SyntheticOperator(fps=15.0),
                PipelineSpec(),
                gestures="marshalling",
                robot="sim",
                world="warehouse",
                taps=[view],
            )
            pipeline.run(max_frames=FRAMES)
            # The pipeline closed the view; what it sent before is still in the socket.
            while True:
                try:
                    frame = ws.recv(timeout=2)
                except (TimeoutError, ConnectionClosed):
                    break
                if isinstance(frame, str):
                    continue
                opcode, subscription, log_time = struct.unpack_from("<BIQ", frame)
                assert opcode == MESSAGE_DATA
                channel = channel_of[subscription]
                got.messages[channel["topic"]].append(deserialize(frame[13:], channel["schemaName"]))
                got.log_times.append(log_time)
    yield got


def test_every_session_topic_is_advertised_as_ros2_cdr(received: Received) -> None:
    for topic, msgtype in SessionTopics().topics().items():
        channel = received.channels[topic]
        assert (channel["schemaName"], channel["encoding"], channel["schemaEncoding"]) == (
            msgtype,
            "cdr",
            "ros2msg",
        )
        assert channel["schema"], topic


def test_a_client_gets_skeletons_gestures_and_the_image_of_every_frame(received: Received) -> None:
    got = received.messages
    assert len(got["/wigwag/skeletons"]) == len(got["/wigwag/gestures"]) == FRAMES
    keypoints = got["/wigwag/keypoints"]
    assert keypoints and all(len(k.poses) == 33 for k in keypoints)  # MediaPipe Pose layout
    skeletons = [json.loads(m.data) for m in got["/wigwag/skeletons"]]
    assert {s["operator"] for s in skeletons} >= {0}
    gestures = {g["name"] for m in got["/wigwag/gestures"] for g in json.loads(m.data)["gestures"]}
    assert "forward" in gestures
    images = got["/wigwag/image/compressed"]
    assert len(images) == FRAMES and images[0].format == "jpeg"
    decoded = cv2.imdecode(np.asarray(images[0].data, np.uint8), cv2.IMREAD_COLOR)
    assert decoded.shape == (480, 640, 3)
    annotations = got["/wigwag/image/annotations"]
    assert max(len(a.points) for a in annotations) > 0
    assert all(0 <= p.x <= 640 and 0 <= p.y <= 480 for a in annotations for p in a.points)


def test_a_client_gets_the_events_commands_and_twists(received: Received) -> None:
    got = received.messages
    events = [json.loads(m.data) for m in got["/wigwag/events"]]
    assert "forward" in {e["name"] for e in events}
    commands = [json.loads(m.data) for m in got["/wigwag/commands"]]
    assert {"velocity", "stop"} <= {c["type"] for c in commands}
    twists = got["/cmd_vel"]
    assert len(twists) == len([c for c in commands if c["type"] in {"velocity", "stop"}])
    assert max(t.linear.x for t in twists) > 0
    assert twists[-1].linear.x == 0.0  # the exit stop


def test_a_client_gets_each_events_delay_on_the_frame_it_began(received: Received) -> None:
    got = received.messages
    delays = [json.loads(m.data) for m in got["/wigwag/latency"]]
    began = [e for e in (json.loads(m.data) for m in got["/wigwag/events"]) if e.get("name") is not None]
    assert [(d["frame"], d["event"]) for d in delays] == [(e["frame"], e["name"]) for e in began]
    (forward,) = [d for d in delays if d["event"] == "forward"]
    # The default filter at 15 fps: 4 votes then 0.3 s of hold, 8 frames; the ramp starts at once.
    assert (forward["frames"], forward["commanded"]) == (8, True)
    assert forward["ms"] == pytest.approx(forward["media_ms"] + forward["processing_ms"], abs=0.02)


def test_a_client_gets_the_robot_its_path_and_the_map(received: Received) -> None:
    got = received.messages
    poses = got["/wigwag/robot/pose"]
    assert len(poses) == FRAMES + 1  # every frame and the exit
    assert {p.header.frame_id for p in poses} == {"map"}
    paths = got["/wigwag/robot/path"]
    assert paths and len(paths[-1].poses) >= 2
    assert paths[-1].poses[-1].pose.position.x == pytest.approx(poses[-1].pose.position.x, abs=0.06)
    (grid,) = got["/wigwag/map"]
    assert grid.info.width * grid.info.height == len(grid.data) > 0
    assert {100, 0} <= set(np.asarray(grid.data).tolist())


def test_the_log_times_are_the_wall_clock_spaced_as_the_frames(received: Received) -> None:
    first, last = min(received.log_times), max(received.log_times)
    assert abs(time.time_ns() - first) < 60e9
    # The source is not paced: the frames' times, not the (faster) processing, set the spacing.
    assert (last - first) / 1e9 == pytest.approx((FRAMES - 1) / 15.0, abs=1e-6)


class _EndMark:
    """A tap ahead of the view: notes when the pipeline hands the taps its final record."""

    def __init__(self) -> None:
        self.reached = threading.Event()

    def write(self, record: StageRecord) -> None:
        if record.final:
            self.reached.set()

    def close(self) -> None:
        pass


def test_a_client_that_fell_behind_still_gets_the_runs_last_messages(shared_data: Path) -> None:
    # A viewer on a slow link: it takes nothing while the run goes on, so beyond what the
    # sockets hold (about 4 MB here) the run's HD frames wait in the server's queue for it;
    # it catches up from the end of the run on. Stopping the server at once discarded that
    # queue, the exit stop with it.
    end = _EndMark()
    video = shared_data / "media" / "videos" / "thumbs_up.mp4"  # 195 frames, 62 KB as JPEG
    with (
        FoxgloveView(port=0) as view,
        open_source(str(video)) as frames,
        websockets_sync.connect(view.url, subprotocols=[SUBPROTOCOL], open_timeout=5, max_size=None) as ws,
    ):
        channels = _advertised(ws, set(SessionTopics().topics()))
        subscriptions = [{"id": i, "channelId": c["id"]} for i, c in enumerate(channels.values())]
        ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))
        _wait_until(lambda: set(view.subscribed()) == set(channels), "the subscriptions took")
        topic_of = {s["id"]: topic for s, topic in zip(subscriptions, channels, strict=True)}
        got: list[tuple[str, bytes]] = []

        def catch_up() -> None:
            end.reached.wait(timeout=60)
            with contextlib.suppress(TimeoutError, ConnectionClosed):
                while True:
                    frame = ws.recv(timeout=5)
                    if isinstance(frame, bytes):
                        got.append((topic_of[struct.unpack_from("<BI", frame)[1]], frame))

        reader = threading.Thread(target=catch_up)
        reader.start()
        pipeline = build_pipeline(frames, gestures="marshalling", estimator="passthrough", taps=[end, view])
        pipeline.run()
        reader.join()
    messages = defaultdict(list)
    for topic, frame in got:
        messages[topic].append(deserialize(frame[13:], channels[topic]["schemaName"]))
    # Nobody is in the video's frames, so the run's only command is its exit stop; the
    # queue's oldest messages made way for newer ones, but the end of the run came through.
    assert [json.loads(m.data)["type"] for m in messages["/wigwag/commands"]] == ["stop"]
    assert [(t.linear.x, t.angular.z) for t in messages["/cmd_vel"]] == [(0.0, 0.0)]


def test_nothing_is_serialised_while_nobody_subscribes() -> None:
    with FoxgloveView(port=0) as view:
        pipeline = build_pipeline(SyntheticOperator(fps=15.0), robot="sim", world="warehouse", taps=[view])
        started = time.perf_counter()
        pipeline.run(max_frames=30)
        assert time.perf_counter() - started < 5
        assert view.subscribed() == []


def test_a_newcomer_gets_the_map_again() -> None:
    with FoxgloveView(port=0) as view:
        pipeline = build_pipeline(SyntheticOperator(fps=15.0), robot="sim", world="warehouse", taps=[])
        pose, world = pipeline.actuation.robot.state, pipeline.actuation.robot.known_map()  # type: ignore[attr-defined]
        record = StageRecord(t=0.0, pose=(pose.x, pose.y, pose.yaw), world=world)
        view.write(record)  # nobody is watching yet
        with websockets_sync.connect(view.url, subprotocols=[SUBPROTOCOL], open_timeout=5) as ws:
            channels = _advertised(ws, {"/wigwag/map"})
            ws.send(
                json.dumps(
                    {
                        "op": "subscribe",
                        "subscriptions": [{"id": 7, "channelId": channels["/wigwag/map"]["id"]}],
                    }
                )
            )
            _wait_until(lambda: view.subscribed() == ["/wigwag/map"], "the subscription took")
            view.write(StageRecord(t=0.1, pose=record.pose, world=world))
            while isinstance(frame := ws.recv(timeout=5), str):
                pass
        assert struct.unpack_from("<BI", frame) == (MESSAGE_DATA, 7)
        grid = deserialize(frame[13:], "nav_msgs/msg/OccupancyGrid")
        assert grid.info.resolution > 0


def test_a_port_in_use_is_a_clear_error_naming_the_flag() -> None:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        with pytest.raises(WigwagError, match=rf"127\.0\.0\.1:{port}.*--foxglove-port"):
            FoxgloveView(port=port)


def test_a_closed_view_refuses_connections_and_closing_again_is_harmless() -> None:
    view = FoxgloveView(port=0)
    view.close()
    view.close()
    view.write(StageRecord(t=0.0))  # ignored, not raised
    with pytest.raises(OSError):
        websockets_sync.connect(view.url, subprotocols=[SUBPROTOCOL], open_timeout=2)


def test_a_closed_views_port_is_free_at_once_for_the_next_run() -> None:
    # The server's own stop returns while its thread still listens in about half of the
    # stops here: without close waiting for the port, twenty in a row would not all pass.
    for _ in range(20):
        view = FoxgloveView(port=0)
        view.close()
        with socket.socket() as again:
            again.bind(("127.0.0.1", view.port))


def _layout_topics(node: Any) -> Iterator[str]:
    """Every topic a layout's panels show: image and annotation topics, the 3D panels'
    topics, the message paths of the Raw Messages and Plot panels (``/topic.field``)."""
    if isinstance(node, dict):
        for key, value in node.items():
            if (
                key in {"imageTopic", "topicPath", "value"}
                and isinstance(value, str)
                and value.startswith("/")
            ):
                yield value.split(".")[0]
            elif key in {"topics", "annotations"} and isinstance(value, dict):
                yield from value
            yield from _layout_topics(value)
    elif isinstance(node, list):
        for item in node:
            yield from _layout_topics(item)


def test_every_topic_the_layout_shows_is_served_live_and_recorded(tmp_path: Path) -> None:
    layout = json.loads(LAYOUT.read_text(encoding="utf-8"))
    shown = set(_layout_topics(layout))
    assert {"/wigwag/image/compressed", "/wigwag/map", "/cmd_vel"} <= shown
    served = set(SessionTopics().topics())
    assert shown <= served, f"not served live: {sorted(shown - served)}"
    bag = tmp_path / "run.mcap"
    recorder = BagRecorder(bag, images=True)
    pipeline = build_pipeline(
        SyntheticOperator(fps=15.0), gestures="marshalling", robot="sim", world="warehouse", taps=[recorder]
    )
    pipeline.run(max_frames=FRAMES)
    recorded = set(read_session(bag).topics)
    # The goal only comes with a NavigateTo, which teleop does not send.
    assert shown - {"/goal_pose"} <= recorded, f"not recorded: {sorted(shown - recorded)}"


def test_a_run_whose_source_fails_to_open_leaves_no_server_behind(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from wigwag.cli import app

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    missing = tmp_path / "missing.mp4"
    result = CliRunner().invoke(
        app, ["run", "--source", str(missing), "--foxglove", "--foxglove-port", str(port), "--robot", "log"]
    )
    assert result.exit_code == 2, result.output
    with socket.socket() as again:  # the view's port is free again: its server was closed
        again.bind(("127.0.0.1", port))
