"""The split pipeline: its messages as round trips, and the evidence across processes.

Every DDS test runs on loopback (``CYCLONEDDS_URI = loopback_config()``, a random
``ROS_DOMAIN_ID``, a namespace of its own). The nodes are real processes started as
``python -m wigwag.nodes <stage> ...`` (what ``wigwag node <stage>`` runs); this
process subscribes the robot's ``cmd_vel`` and plays the robot. Each split run is compared
with the in-process run of the same input (``build_pipeline(..., robot="log")``): the
controller's ``--log`` must be the same file, line for line (same frames, events, command
types, values and times), and the Twists the robot receives must be those commands (Stop:
a zero Twist), then the zero of the robot's close.

The runs that must reproduce every frame use ``--reliable`` on both ends (reliable, keep
last 1000): with the default best-effort ``skeletons`` a frame may be lost, and then so is
its command. The kill test runs with the defaults. Children are killed in teardown, and by
the kernel if this process dies first.
"""

from __future__ import annotations

import ctypes
import json
import math
import os
import random
import re
import signal
import subprocess
import sys
import time
import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("cyclonedds", reason="cyclonedds (Cyclone DDS for Python) is not installed")

from typer.testing import CliRunner

from tests.codec.test_jsonl import assert_same_skeleton
from tests.conftest import SHARED_DATA
from wigwag.app import build_pipeline
from wigwag.cli.nodes import standalone_app
from wigwag.codec.jsonl import (
    EndOfStream,
    EventsMessage,
    FrameMessage,
    decode,
    encode,
    end_message,
    events_message,
    frame_message,
    read_events_message,
    read_frame_message,
    skeleton_from_json,
    skeleton_json,
)
from wigwag.errors import ConfigError
from wigwag.latency import without_wall_clock
from wigwag.nodes.guard import is_zero
from wigwag.nodes.launch import launch_commands, launch_main, node_specs
from wigwag.nodes.options import check_controller
from wigwag.ros import QosProfile, loopback_config
from wigwag.ros.messages import Twist, Vector3
from wigwag.ros.transport import DdsTransport
from wigwag.skeletons import BODY25, MP_HAND21, MP_POSE33, convert
from wigwag.sources import open_source
from wigwag.sources.datasets import read_body_pose_csv
from wigwag.sources.synthetic import ABSENT, ScriptStep, SyntheticOperator
from wigwag.spec import PipelineSpec, command_spec
from wigwag.types import Event, Gesture, Layout, Skeleton

#: What ``wigwag launch`` starts from: its own defaults (a ros2 robot behind a guard).
LAUNCH = command_spec("launch")

DOMAIN_ID = random.SystemRandom().randint(1, 200)
TIMEOUT = 10.0
#: Longest a whole split run may take (two busy cores, MediaPipe in one of the processes).
RUN_TIMEOUT = 50.0
VIDEO = SHARED_DATA / "media" / "videos" / "thumbs_up.mp4"
BODY_POSES = SHARED_DATA / "body_poses" / "body25_poses" / "BodyPose_Dataset.csv"


@pytest.fixture(scope="module", autouse=True)
def loopback_dds() -> Iterator[None]:
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CYCLONEDDS_URI", loopback_config())
        for variable in ("ROS_LOCALHOST_ONLY", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS"):
            mp.delenv(variable, raising=False)  # the scope every child shares: loopback_config's
        mp.setenv("ROS_DOMAIN_ID", str(DOMAIN_ID))
        yield


def unique(name: str) -> str:
    return f"/{name}_{uuid.uuid4().hex[:8]}"


# --- The messages, without DDS ---------------------------------------------------------------


def person(seed: int = 0) -> Skeleton:
    rng = np.random.default_rng(seed)
    points = rng.uniform(0, 1, (33, 3))
    points[[3, 17, 30]] = np.nan
    scores = rng.uniform(0, 1, 33)
    scores[5] = np.nan
    world = rng.normal(0, 0.3, (33, 3))
    world[17] = np.nan
    return Skeleton(MP_POSE33, points, scores, world=world, track_id=4, image_size=(1280, 720))


def test_skeletons_round_trip_bit_for_bit_with_null_for_missing_joints() -> None:
    hand = Skeleton(MP_HAND21, np.full((21, 3), 0.1 + 1e-17), np.ones(21), handedness="Left")
    frame = frame_message(12, 0.48, [person(), hand], source="video.mp4")

    text = encode(frame)
    back = read_frame_message(decode(text))

    assert "NaN" not in text and json.loads(text)["skeletons"][0]["points"][3] == [None, None, None]
    assert isinstance(back, FrameMessage)
    assert (back.index, back.t, back.source) == (12, 0.48, "video.mp4")
    for original, rebuilt in zip((person(), hand), back.skeletons, strict=True):
        assert_same_skeleton(original, rebuilt)


def test_a_layout_wigwag_does_not_know_travels_with_its_joints() -> None:
    layout = Layout("NATOPS8", ("head", "left_hand", "right_hand"), (("head", "left_hand"),))
    skeleton = Skeleton(layout, np.zeros((3, 3)), np.ones(3))

    back = skeleton_from_json(decode(encode(skeleton_json(skeleton))))

    assert back.layout == layout
    assert_same_skeleton(skeleton, back)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"layout": "NOPE", "points": [], "scores": []}, "unknown layout"),
        ({"layout": "MP_HAND21", "points": [[0, 0, 0]], "scores": [1.0] * 21}, "shape"),
        ({"layout": "MP_HAND21", "scores": [1.0] * 21}, "without 'points'"),
    ],
)
def test_a_malformed_skeleton_is_a_value_error_saying_what(data: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        skeleton_from_json(data)


def test_events_round_trip_with_or_without_an_event() -> None:
    gestures = [Gesture("forward", 0.8125, 3.2, "angle_templates"), Gesture("left", math.nan, 3.2, "x")]
    event = Event("forward", 3.2, since=2.9000000000000004, score=0.8125)

    with_event = read_events_message(
        decode(encode(events_message(80, 3.2, operator=True, gestures=gestures, event=event)))
    )
    without = read_events_message(
        decode(encode(events_message(81, 3.24, operator=False, gestures=[], event=None)))
    )

    assert isinstance(with_event, EventsMessage) and isinstance(without, EventsMessage)
    assert with_event.event == event and with_event.operator
    assert [g.name for g in with_event.gestures] == ["forward", "left"]
    assert with_event.gestures[0] == gestures[0] and math.isnan(with_event.gestures[1].score)
    assert without == EventsMessage(81, 3.24, False, (), None)


def test_the_end_marker_reads_as_end_of_stream_on_every_topic() -> None:
    marker = decode(encode(end_message(195, 7.76)))

    assert read_frame_message(marker) == EndOfStream(195, 7.76)
    assert read_events_message(marker) == EndOfStream(195, 7.76)
    with pytest.raises(ValueError, match="needs frame"):
        read_frame_message({"t": 1.0})


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: _estimator(source="0", wait_for=("controler",)), "cannot wait for 'controler'"),
        (lambda: _estimator(), "estimator: --source is required"),
        (lambda: PipelineSpec.of(source="0", estimator="openpose"), "unknown estimator"),
        (lambda: PipelineSpec.of(source="0", fps=0.0), "fps: Input should be greater than 0"),
        (lambda: PipelineSpec.of(source="0", namespace="wigwag"), "namespace"),
        (lambda: _recognizer(wait_for=("estimator",)), "nodes after it are: controller"),
        (lambda: PipelineSpec.of(domain_id=500), "domain_id"),
        (lambda: PipelineSpec.of(robot="turtle"), "unknown robot"),
        (lambda: PipelineSpec.of(robot_cmd_vel_topic="cmd-vel"), "invalid ROS topic name"),
        (lambda: PipelineSpec.of(frame_id=""), "frame_id: must not be empty"),
        (lambda: _controller(robot="ros2", robot_world="warehouse"), "controller: world is a simulator map"),
        (lambda: PipelineSpec.of(input_timeout=math.inf), "input_timeout"),
        (lambda: node_specs(LAUNCH.replace(source="0", guard_watchdog=-1.0)), "watchdog"),
        (lambda: node_specs(LAUNCH.replace(source="0", discovery="lan")), "discovery must be one of"),
        (lambda: node_specs(LAUNCH.replace(source="0", discovery="off")), "no node can find another"),
        (lambda: PipelineSpec.of(discovery="Localhost"), "discovery: .*did you mean 'localhost'"),
        (lambda: PipelineSpec.of(static_peers=("a;b",)), "static_peers: static peer 'a;b'"),
    ],
)
def test_bad_node_options_raise_config_error_naming_the_option(
    make: Callable[[], object], message: str
) -> None:
    with pytest.raises(ConfigError, match=message):
        make()


def _estimator(**fields: Any) -> int:
    from wigwag.nodes.estimator import estimator_main

    return estimator_main(PipelineSpec.of(**fields))


def _recognizer(**fields: Any) -> int:
    from wigwag.nodes.recognizer import recognizer_main

    return recognizer_main(PipelineSpec.of(**fields))


def _controller(**fields: Any) -> int:
    from wigwag.nodes.controller import controller_main

    return controller_main(PipelineSpec.of(**fields))


def test_the_controller_node_takes_a_registered_robot_as_run_does(monkeypatch: pytest.MonkeyPatch) -> None:
    from wigwag.robots import base

    monkeypatch.setattr(base, "ROBOTS", base.ROBOTS.copy())
    base.ROBOTS.register("lazy_dry_run", "wigwag.robots.log:LogRobot")
    check_controller(PipelineSpec.of(robot="lazy_dry_run"))
    nodes = node_specs(LAUNCH.replace(source="0", robot="lazy_dry_run"))
    assert "guard" not in nodes  # it speaks no ROS: it lives in the controller
    with pytest.raises(ConfigError, match="controller: world is a simulator map"):
        check_controller(PipelineSpec.of(robot="lazy_dry_run", world="warehouse"))


def test_launch_is_the_four_node_commands_chained_by_wait_for() -> None:
    options = LAUNCH.replace(source="video.mp4", reliable=True, log=Path("out/run.jsonl"))

    commands = launch_commands(options, program=("wigwag", "node"))

    assert list(commands) == ["guard", "controller", "recognizer", "estimator"]
    assert commands["guard"] == ["wigwag", "node", "guard"]
    assert commands["controller"] == [
        *("wigwag", "node", "controller", "--log", "out/run.jsonl", "--wait-robot", "--reliable"),
        *("--namespace", "/wigwag"),
    ]
    assert commands["recognizer"][-4:] == ["--wait-for", "controller", "--namespace", "/wigwag"]
    assert commands["estimator"][3:5] == ["--source", "video.mp4"]
    assert "--wait-for" in commands["estimator"] and "recognizer" in commands["estimator"]
    assert "guard" not in launch_commands(LAUNCH.replace(source="0", robot="sim"))


def test_launch_gives_every_node_the_discovery_scope() -> None:
    options = LAUNCH.replace(source="video.mp4", discovery="localhost", static_peers=("10.0.0.5", "robot"))

    commands = launch_commands(options, program=("wigwag", "node"))

    scope = ["--discovery", "localhost", "--static-peers", "10.0.0.5", "--static-peers", "robot"]
    for argv in commands.values():
        assert argv[-len(scope) :] == scope
    parsed = CliRunner().invoke(
        standalone_app, ["launch", "--source", "v.mp4", "--discovery", "of", "--dry-run"]
    )
    assert parsed.exit_code == 2 and "did you mean 'off'" in parsed.output


def test_launch_refuses_to_start_nodes_that_could_not_discover_each_other(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")

    with pytest.raises(ConfigError, match="no node can find another"):
        launch_main(LAUNCH.replace(source="video.mp4"), program=("/no/such/program",))


def test_launch_dry_run_prints_the_commands_and_bad_input_exits_2() -> None:
    runner = CliRunner()

    dry = runner.invoke(standalone_app, ["launch", "--source", "video.mp4", "--dry-run"])
    bad = runner.invoke(standalone_app, ["estimator", "--source", "/no/such/video.mp4"])
    wrong = runner.invoke(standalone_app, ["recognizer", "--wait-for", "estimator"])

    assert dry.exit_code == 0
    assert [line.split()[:3] for line in dry.stdout.splitlines()] == [
        ["wigwag", "node", stage] for stage in ("guard", "controller", "recognizer", "estimator")
    ]
    assert bad.exit_code == 2 and "/no/such/video.mp4" in bad.stderr
    assert wrong.exit_code == 2 and "cannot wait for 'estimator'" in wrong.stderr


# --- Inputs ------------------------------------------------------------------------------------


def write_openpose(folder: Path, people: list[np.ndarray | None]) -> Path:
    """OpenPose ``--write_json`` files, one per frame: BODY_25 pixels (NaN: undetected),
    or None for a frame with nobody in it."""
    folder.mkdir(parents=True)
    for i, pixels in enumerate(people):
        found = []
        if pixels is not None:
            flat: list[float] = []
            for x, y in pixels:
                flat += [0.0, 0.0, 0.0] if np.isnan(x) or np.isnan(y) else [float(x), float(y), 0.8]
            found.append({"person_id": [-1], "pose_keypoints_2d": flat})
        (folder / f"clip_{i:012d}_keypoints.json").write_text(json.dumps({"version": 1.3, "people": found}))
    return folder


def real_poses_folder(tmp_path: Path) -> Path:
    """Real recorded BODY_25 poses as an OpenPose recording: rest, forward, left, rest,
    forward, rest (40 frames each), as tests/test_pipeline.py builds them."""
    if not BODY_POSES.exists():
        pytest.skip(f"real data not found at {BODY_POSES}")
    data = read_body_pose_csv(BODY_POSES)
    script = ["Stand", "Traffic_AllStop", "Traffic_BackFrontStop", "Stand", "Traffic_AllStop", "Stand"]
    frames = [p * 250.0 + (640, 360) for label in script for p in data.points[data.labels == label][100:140]]
    return write_openpose(tmp_path / "real_poses", list(frames))


def synthetic_folder(tmp_path: Path, script: tuple[ScriptStep, ...] | None = None) -> Path:
    """The synthetic operator's skeletons (MP_POSE33) as BODY_25 OpenPose files."""
    operator = SyntheticOperator(script) if script is not None else SyntheticOperator()
    people: list[np.ndarray | None] = []
    for frame in operator:
        skeletons = frame.skeletons or ()
        if not skeletons:
            people.append(None)
            continue
        body = convert(skeletons[0], BODY25)
        people.append(body.points[:, :2] * np.array([operator.width, operator.height]))
    return write_openpose(tmp_path / "synthetic", people)


def in_process_log(tmp_path: Path, source: str, *, fps: float | None = None) -> list[dict[str, Any]]:
    log = tmp_path / "in_process.jsonl"
    with open_source(source, fps=fps) as frames:
        build_pipeline(frames, gestures="marshalling", robot="log", log=log).run()
    # The split controller logs each event's latency as the in-process run does: the same
    # frames and media time; its wall-clock fields differ from run to run.
    return [without_wall_clock(line) for line in read_lines(log)]


def read_lines(path: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]


def twists_of(lines: list[dict[str, Any]]) -> list[Twist]:
    """What a ros2 robot sends for a log's commands: each Velocity's Twist, a zero Twist
    for each Stop, then the zero of the robot's close."""
    twists = []
    for line in lines:
        for command in line["commands"]:
            if command["type"] == "velocity":
                twists.append(
                    Twist(linear=Vector3(x=command["linear"]), angular=Vector3(z=command["angular"]))
                )
            elif command["type"] == "stop":
                twists.append(Twist())
    return [*twists, Twist()]


# --- Processes ---------------------------------------------------------------------------------


def _die_with_parent() -> None:
    # Linux: the child gets SIGKILL when the test process dies, so no node outlives a crash.
    ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


@dataclass
class Child:
    name: str
    proc: subprocess.Popen[bytes]
    stderr: Path
    stdout: Path

    def errors(self) -> str:
        return f"{self.name} stderr:\n{self.stderr.read_text(errors='replace')[-3000:]}"

    def output(self) -> str:
        """What it printed, lines unwrapped (the console wraps at 80 columns)."""
        return " ".join(self.stdout.read_text(errors="replace").split())


Spawn = Callable[..., Child]


@pytest.fixture
def spawn(tmp_path: Path) -> Iterator[Spawn]:
    """Start ``python -m wigwag.nodes <args>``; every child still running is killed
    at teardown."""
    children: list[Child] = []

    def start(*args: str) -> Child:
        name = f"{args[0]}_{len(children)}"
        stderr, stdout = tmp_path / f"{name}.stderr", tmp_path / f"{name}.stdout"
        with stderr.open("wb") as err, stdout.open("wb") as out:
            proc = subprocess.Popen(
                [sys.executable, "-m", "wigwag.nodes", *args],
                stdin=subprocess.DEVNULL,
                stdout=out,
                stderr=err,
                env=dict(os.environ),
                preexec_fn=_die_with_parent if sys.platform == "linux" else None,
            )
        child = Child(name, proc, stderr, stdout)
        children.append(child)
        return child

    yield start
    for child in children:
        if child.proc.poll() is None:
            child.proc.kill()
        child.proc.wait(timeout=TIMEOUT)


@dataclass
class SplitRun:
    lines: list[dict[str, Any]]
    twists: list[Twist]


def receive_until_exit(cmd_vel: Any, child: Child, timeout: float) -> list[Twist]:
    """Every Twist until ``child`` exits, and for half a second after."""
    twists: list[Twist] = []
    deadline = time.monotonic() + timeout
    while child.proc.poll() is None:
        assert time.monotonic() < deadline, (
            f"{child.name} did not finish within {timeout} s\n{child.errors()}"
        )
        twists += cmd_vel.receive(timeout=0.1)
    end = time.monotonic() + 0.5
    while (left := end - time.monotonic()) > 0:
        twists += cmd_vel.receive(timeout=left)
    return twists


def split_run(spawn: Spawn, tmp_path: Path, source: str, *extra: str) -> SplitRun:
    """estimator, recognizer and controller (ros2 robot on cmd_vel) as three processes, all
    ``--reliable``; this process is the robot. Returns the controller's log and the Twists."""
    namespace, robot_namespace = unique("wigwag_test"), unique("robot")
    log = tmp_path / "split.jsonl"
    with DdsTransport() as dds:
        cmd_vel = dds.subscription(f"{robot_namespace}/cmd_vel", Twist, qos=QosProfile(depth=5000))
        controller = spawn(
            "controller", "--namespace", namespace, "--gestures", "marshalling", "--robot", "ros2",
            "--robot-namespace", robot_namespace, "--cmd-vel-topic", "cmd_vel", "--wait-robot",
            "--log", str(log), "--reliable", "--input-timeout", "5",
        )  # fmt: skip
        recognizer = spawn(
            "recognizer", "--namespace", namespace, "--gestures", "marshalling", "--reliable",
            "--wait-for", "controller",
        )  # fmt: skip
        # This reader must know the controller's writer before anything is sent (the
        # controller's --wait-robot covers the other direction).
        assert cmd_vel.wait_for_publishers(timeout=TIMEOUT), controller.errors()
        estimator = spawn(
            "estimator", "--source", source, "--namespace", namespace, "--reliable",
            "--wait-for", "recognizer", *extra,
        )  # fmt: skip
        twists = receive_until_exit(cmd_vel, controller, RUN_TIMEOUT)
    assert controller.proc.returncode == 0, controller.errors()
    for child in (recognizer, estimator):
        assert child.proc.wait(timeout=TIMEOUT) == 0, child.errors()
    return SplitRun([without_wall_clock(line) for line in read_lines(log)], twists)


# --- The evidence ------------------------------------------------------------------------------


@pytest.mark.dds
@pytest.mark.subprocess
@pytest.mark.realdata
def test_three_nodes_on_a_real_video_log_the_commands_of_the_in_process_run(
    spawn: Spawn, tmp_path: Path
) -> None:
    if not VIDEO.exists():
        pytest.skip(f"real video not found at {VIDEO}")
    expected = in_process_log(tmp_path, str(VIDEO))

    split = split_run(spawn, tmp_path, str(VIDEO))

    assert len(split.lines) == 195 + 1
    assert sum(line["operator"] for line in split.lines[:-1]) > 150  # MediaPipe found the person
    assert split.lines == expected
    # Marshalling finds "stop" in this clip and nothing that moves: the commands are the
    # exit's Stop, whence the keypoint runs below for many commands.
    assert split.twists == twists_of(expected)


@pytest.mark.dds
@pytest.mark.subprocess
@pytest.mark.realdata
def test_three_nodes_on_real_openpose_poses_reproduce_every_command_and_twist(
    spawn: Spawn, tmp_path: Path
) -> None:
    folder = real_poses_folder(tmp_path)
    expected = in_process_log(tmp_path, str(folder), fps=10.0)

    split = split_run(spawn, tmp_path, str(folder), "--fps", "10")

    velocities = [c for line in expected for c in line["commands"] if c["type"] == "velocity"]
    assert len(velocities) > 100 and {c["angular"] for c in velocities} != {0.0}
    assert split.lines == expected
    assert split.twists == twists_of(expected)
    assert any(not is_zero(t) for t in split.twists)


@pytest.mark.dds
@pytest.mark.subprocess
def test_launch_runs_the_split_pipeline_behind_the_guard_with_the_in_process_commands(
    spawn: Spawn, tmp_path: Path
) -> None:
    # Paced like a camera: the guard, like twist_mux, keeps only the last 10 inputs, which
    # a recording replayed as fast as it can be read would overrun.
    script = tuple(
        ScriptStep(p, hold)
        for p, hold in [
            ("rest", 0.5),
            ("forward", 2.0),
            ("left", 1.5),
            ("stop", 0.8),
            ("slow_down", 1.5),
            ("rest", 0.5),
        ]
    )
    folder = synthetic_folder(tmp_path, script)
    expected = in_process_log(tmp_path, str(folder), fps=15.0)
    namespace, robot_namespace = unique("wigwag_test"), unique("robot")
    log = tmp_path / "launch.jsonl"
    with DdsTransport() as dds:
        cmd_vel = dds.subscription(f"{robot_namespace}/cmd_vel", Twist, qos=QosProfile(depth=5000))
        launch = spawn(
            "launch", "--source", str(folder), "--fps", "15", "--realtime", "--namespace", namespace,
            "--robot-namespace", robot_namespace, "--reliable", "--log", str(log),
        )  # fmt: skip
        twists = receive_until_exit(cmd_vel, launch, RUN_TIMEOUT)

    assert launch.proc.returncode == 0, launch.errors()
    assert [without_wall_clock(line) for line in read_lines(log)] == expected
    # Its summary says what ran, how it ended and what it wrote, as run's does.
    summary = launch.output()
    assert "guard 0, controller 0, recognizer 0, estimator 0" in summary
    assert "the controller finished the stream" in summary
    frames = sum(line["frame"] is not None for line in expected)
    assert re.search(rf"frames\W+{frames}\b", summary) and "forward@2.0s" in summary
    assert f"wrote {log} ({len(expected)} lines; ends with the exit stop)" in summary
    # The guard relays every command as it comes, and adds a zero of its own after a
    # silence (its watchdog) and on exit: the moving Twists are the commands', in order.
    moving = [t for t in twists if not is_zero(t)]
    assert len(moving) > 50
    assert moving == [t for t in twists_of(expected) if not is_zero(t)]
    assert is_zero(twists[-1])


@pytest.mark.dds
@pytest.mark.subprocess
def test_killing_the_recognizer_mid_run_gets_the_robot_a_zero_twist_from_the_controller(
    spawn: Spawn, tmp_path: Path
) -> None:
    folder = synthetic_folder(tmp_path, (ScriptStep("rest", 0.5), ScriptStep("forward", 40.0)))
    namespace, robot_namespace = unique("wigwag_test"), unique("robot")
    input_timeout, margin = 0.5, 0.5
    with DdsTransport() as dds:
        cmd_vel = dds.subscription(f"{robot_namespace}/cmd_vel", Twist, qos=QosProfile(depth=5000))
        # Default QoS (best-effort skeletons), a source paced like a live camera.
        controller = spawn(
            "controller", "--namespace", namespace, "--robot-namespace", robot_namespace,
            "--cmd-vel-topic", "cmd_vel", "--wait-robot", "--input-timeout", str(input_timeout),
        )  # fmt: skip
        recognizer = spawn("recognizer", "--namespace", namespace, "--wait-for", "controller")
        assert cmd_vel.wait_for_publishers(timeout=TIMEOUT), controller.errors()
        estimator = spawn(
            "estimator", "--source", str(folder), "--fps", "15", "--realtime", "--namespace", namespace,
            "--wait-for", "recognizer",
        )  # fmt: skip
        moving: list[Twist] = []
        deadline = time.monotonic() + RUN_TIMEOUT
        while len(moving) < 10:  # two thirds of a second of driving forward
            assert time.monotonic() < deadline, f"the robot never drove\n{controller.errors()}"
            moving += [t for t in cmd_vel.receive(timeout=0.1) if not is_zero(t)]
        assert moving[-1].linear.x > 0 and moving[-1].angular.z == 0

        recognizer.proc.send_signal(signal.SIGKILL)
        killed = time.monotonic()
        got: list[tuple[float, Twist]] = []
        while (left := killed + input_timeout + margin + 1.0 - time.monotonic()) > 0:
            got += [(time.monotonic(), t) for t in cmd_vel.receive(timeout=left)]

        assert controller.proc.poll() is None, (
            f"the controller died with the recognizer\n{controller.errors()}"
        )
        controller.proc.send_signal(signal.SIGTERM)
        assert controller.proc.wait(timeout=TIMEOUT) == 0, controller.errors()
        after_exit = cmd_vel.receive(timeout=1.0)
        estimator.proc.send_signal(signal.SIGTERM)
        assert estimator.proc.wait(timeout=TIMEOUT) == 0, estimator.errors()

    zeros = [i for i, (_, t) in enumerate(got) if is_zero(t)]
    assert len(zeros) == 1, f"expected one zero after the kill, got {[t for _, t in got]}"
    reaction = got[zeros[0]][0] - killed
    print(f"controller stop after the recognizer's SIGKILL: {reaction * 1000:.0f} ms")
    assert reaction < input_timeout + margin
    assert all(not is_zero(t) for _, t in got[: zeros[0]]) and got[zeros[0] + 1 :] == []
    assert after_exit and all(is_zero(t) for t in after_exit)  # close: the robot's zero


@pytest.mark.dds
@pytest.mark.subprocess
def test_interrupting_the_controller_while_driving_stops_the_robot_and_exits_0(
    spawn: Spawn, tmp_path: Path
) -> None:
    folder = synthetic_folder(tmp_path, (ScriptStep("rest", 0.5), ScriptStep("left", 40.0)))
    namespace, robot_namespace = unique("wigwag_test"), unique("robot")
    with DdsTransport() as dds:
        cmd_vel = dds.subscription(f"{robot_namespace}/cmd_vel", Twist, qos=QosProfile(depth=5000))
        controller = spawn(
            "controller", "--namespace", namespace, "--robot-namespace", robot_namespace,
            "--cmd-vel-topic", "cmd_vel", "--wait-robot",
        )  # fmt: skip
        spawn("recognizer", "--namespace", namespace, "--wait-for", "controller")
        assert cmd_vel.wait_for_publishers(timeout=TIMEOUT), controller.errors()
        spawn(
            "estimator", "--source", str(folder), "--fps", "15", "--realtime", "--namespace", namespace,
            "--wait-for", "recognizer",
        )  # fmt: skip
        turning: list[Twist] = []
        deadline = time.monotonic() + RUN_TIMEOUT
        while len(turning) < 10:
            assert time.monotonic() < deadline, f"the robot never turned\n{controller.errors()}"
            turning += [t for t in cmd_vel.receive(timeout=0.1) if not is_zero(t)]

        controller.proc.send_signal(signal.SIGINT)
        assert controller.proc.wait(timeout=TIMEOUT) == 0, controller.errors()
        rest = receive_until_exit(cmd_vel, controller, TIMEOUT)

    assert turning[-1].angular.z > 0
    assert rest and is_zero(rest[-1]), f"the last Twist was not zero: {rest[-3:]}"


@pytest.mark.dds
@pytest.mark.subprocess
def test_an_operator_who_walks_off_is_stopped_by_the_split_pipeline_as_in_process(
    spawn: Spawn, tmp_path: Path
) -> None:
    script = (ScriptStep("forward", 2.0), ScriptStep(ABSENT, 1.0), ScriptStep("left", 2.0))
    folder = synthetic_folder(tmp_path, script)
    expected = in_process_log(tmp_path, str(folder), fps=15.0)

    split = split_run(spawn, tmp_path, str(folder), "--fps", "15")

    kinds = [c["type"] for line in expected for c in line["commands"]]
    assert kinds.count("stop") >= 2 and "velocity" in kinds
    assert split.lines == expected
    assert split.twists == twists_of(expected)


def test_the_recognizer_node_refuses_dynamic_gestures_without_a_static_side() -> None:
    from wigwag.nodes.recognizer import recognizer_main

    with pytest.raises(ConfigError, match="dynamic gestures need --hands"):
        recognizer_main(PipelineSpec.of(dynamic="detector.npz"))


def test_launch_passes_dynamic_gestures_to_the_recognizer_only() -> None:
    options = LAUNCH.replace(source="v.mp4", hands="a.npz", dynamic="d.npz", still_labels=("Stop",))
    commands = launch_commands(options, program=("wigwag", "node"))
    recognizer = commands["recognizer"]
    assert recognizer[recognizer.index("--dynamic") + 1] == "d.npz"
    assert recognizer[recognizer.index("--still-labels") + 1] == "Stop"
    assert "--dynamic" not in commands["controller"] and "--dynamic" not in commands["estimator"]


# --- The live view of a node -----------------------------------------------------------------


def _free_port() -> int:
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def _connect_foxglove(sync_client: Any, node: Any, port: int, deadline: float) -> Any:
    """A WebSocket client of ``node``'s Foxglove view, once its server listens."""
    while True:
        assert node.proc.poll() is None, node.errors()
        assert time.monotonic() < deadline, node.errors()
        try:
            url = f"ws://127.0.0.1:{port}"
            return sync_client.connect(url, subprotocols=["foxglove.sdk.v1"], open_timeout=2)
        except OSError:
            time.sleep(0.1)


def _subscribe_foxglove(ws: Any, wanted: set[str]) -> dict[int, dict[str, Any]]:
    """Wait until the view has advertised every ``wanted`` topic, subscribe to them, and
    return the advertised channels by subscription id."""
    channels: dict[str, Any] = {}
    while not wanted <= set(channels):
        message = json.loads(ws.recv(timeout=TIMEOUT))
        if message["op"] == "advertise":
            channels |= {c["topic"]: c for c in message["channels"] if c["topic"] in wanted}
    by_subscription = dict(enumerate(channels.values()))
    subscriptions = [{"id": i, "channelId": c["id"]} for i, c in by_subscription.items()]
    ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))
    return by_subscription


@pytest.mark.dds
@pytest.mark.subprocess
def test_the_controller_node_serves_its_commands_and_the_robot_to_foxglove(spawn: Spawn) -> None:
    sync_client = pytest.importorskip("websockets.sync.client", reason="the test client needs websockets")
    from wigwag.bags.schema import deserialize
    from wigwag.ros.messages import String

    namespace, port = unique("wigwag_test"), _free_port()
    controller = spawn(
        "controller", "--namespace", namespace, "--robot", "sim", "--world", "warehouse",
        "--foxglove", "--foxglove-port", str(port),
    )  # fmt: skip
    deadline = time.monotonic() + RUN_TIMEOUT
    ws = _connect_foxglove(sync_client, controller, port, deadline)
    wanted = {f"/wigwag/{name}" for name in ("commands", "robot/pose", "map")}
    with ws, DdsTransport(namespace=namespace) as dds:
        by_subscription = _subscribe_foxglove(ws, wanted)
        events = dds.publisher("events", String, qos=QosProfile(depth=100))
        got: dict[str, list[Any]] = {topic: [] for topic in wanted}
        t = 0.0
        while not all(got.values()):
            assert time.monotonic() < deadline, (
                f"got {[k for k, v in got.items() if v]}\n{controller.errors()}"
            )
            t += 0.1
            event = Event("forward", t, since=0.1)
            events.publish(
                String(encode(events_message(round(t * 10), t, operator=True, gestures=[], event=event)))
            )
            try:
                frame = ws.recv(timeout=0.1)
            except TimeoutError:
                continue
            if isinstance(frame, bytes):
                channel = by_subscription[int.from_bytes(frame[1:5], "little")]
                got[channel["topic"]].append(deserialize(frame[13:], channel["schemaName"]))
    controller.proc.send_signal(signal.SIGINT)
    assert controller.proc.wait(timeout=TIMEOUT) == 0, controller.errors()
    assert {json.loads(m.data)["type"] for m in got["/wigwag/commands"]} <= {"velocity", "stop"}
    assert got["/wigwag/robot/pose"][-1].header.frame_id == "map"
    assert got["/wigwag/map"][0].info.width > 0


@pytest.mark.dds
@pytest.mark.subprocess
def test_the_recognizer_node_serves_the_skeletons_and_gestures_to_foxglove(spawn: Spawn) -> None:
    sync_client = pytest.importorskip("websockets.sync.client", reason="the test client needs websockets")
    from wigwag.bags.schema import deserialize
    from wigwag.ros.messages import String

    namespace, port = unique("wigwag_test"), _free_port()
    recognizer = spawn("recognizer", "--namespace", namespace, "--foxglove", "--foxglove-port", str(port))
    deadline = time.monotonic() + RUN_TIMEOUT
    ws = _connect_foxglove(sync_client, recognizer, port, deadline)
    wanted = {"/wigwag/skeletons", "/wigwag/keypoints", "/wigwag/gestures"}
    operator = SyntheticOperator(fps=15.0)
    with ws, DdsTransport(namespace=namespace) as dds:
        by_subscription = _subscribe_foxglove(ws, wanted)
        skeletons = dds.publisher("skeletons", String, qos=QosProfile(depth=100))
        got: dict[str, list[Any]] = {topic: [] for topic in wanted}
        while not all(got.values()):
            assert time.monotonic() < deadline, (
                f"got {[k for k, v in got.items() if v]}\n{recognizer.errors()}"
            )
            frame = operator.read()
            assert frame is not None and frame.skeletons is not None
            skeletons.publish(String(encode(frame_message(frame.index, frame.t, frame.skeletons))))
            try:
                data = ws.recv(timeout=0.05)
            except TimeoutError:
                continue
            if isinstance(data, bytes):
                channel = by_subscription[int.from_bytes(data[1:5], "little")]
                got[channel["topic"]].append(deserialize(data[13:], channel["schemaName"]))
    recognizer.proc.send_signal(signal.SIGINT)
    assert recognizer.proc.wait(timeout=TIMEOUT) == 0, recognizer.errors()
    assert len(got["/wigwag/keypoints"][0].poses) == 33
    assert json.loads(got["/wigwag/skeletons"][0].data)["skeletons"]
