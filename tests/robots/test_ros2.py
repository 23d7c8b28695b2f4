"""The ROS 2 robot back end over Cyclone DDS, on loopback only.

Every DDS test runs with ``CYCLONEDDS_URI = loopback_config()`` (only ``lo``, no multicast,
unicast discovery at 127.0.0.1) and one random ``ROS_DOMAIN_ID`` per run, as in
``test_ros_transport.py``. The robot side is either a child process (a separate ROS 2 node,
for what must cross a process boundary: the messages and their DDS type names, odometry,
navigation) or a second participant in this process (a faster observer for the rest).
Every wait has a timeout, so a broken DDS fails rather than hangs.

``wigwag.robots.ros2`` is imported inside fixtures, never at module level. ``"ros2"`` is
always listed (a lazy registry entry), but ``test_robots.py`` leaves it out of its contract
(built there without options, a Ros2Robot would use the default network and domain): it
runs here, each test on a copy of the registry that teardown throws away.
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import logging
import math
import os
import queue
import random
import subprocess
import sys
import textwrap
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest

pytest.importorskip("cyclonedds", reason="cyclonedds (Cyclone DDS for Python) is not installed")

from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsPublication
from cyclonedds.core import Policy
from cyclonedds.domain import DomainParticipant

from wigwag.app import automaton_controller, check_robot_carries_out
from wigwag.errors import BackendError, ConfigError
from wigwag.robots import Robot, base
from wigwag.ros import COMMANDS, QosProfile, loopback_config
from wigwag.ros.codec import quaternion_from_yaw, time_from_seconds, yaw_from_quaternion
from wigwag.ros.messages import (
    Header,
    Odometry,
    Point,
    Pose,
    PoseArray,
    PoseStamped,
    PoseWithCovariance,
    String,
    Twist,
    TwistStamped,
    TwistWithCovariance,
    Vector3,
)
from wigwag.ros.transport import DdsTransport, Subscription
from wigwag.types import Cancel, Command, NavigateTo, Publish, Stop, Task, TaskStatus, Velocity

from . import test_robots as contract

if TYPE_CHECKING:
    from wigwag.robots.ros2 import Ros2Robot

DOMAIN_ID = random.SystemRandom().randint(1, 200)
TIMEOUT = 10.0


@pytest.fixture(scope="module", autouse=True)
def loopback_dds() -> Iterator[None]:
    """Cyclone reads CYCLONEDDS_URI when a process first joins a domain; set here, before
    any participant, and inherited by children, it keeps all traffic on lo."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CYCLONEDDS_URI", loopback_config())
        for variable in ("ROS_LOCALHOST_ONLY", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS"):
            mp.delenv(variable, raising=False)  # the scope every child shares: loopback_config's
        mp.setenv("ROS_DOMAIN_ID", str(DOMAIN_ID))
        yield


@pytest.fixture(autouse=True)
def ros2_registered_here(monkeypatch: pytest.MonkeyPatch) -> None:
    """Register "ros2" in a copy of the registry that teardown throws away."""
    robots = base.ROBOTS.copy()
    monkeypatch.setattr(base, "ROBOTS", robots)
    from wigwag.robots.ros2 import Ros2Robot  # the first import registers into the copy

    robots.register("ros2", Ros2Robot)


def unique_namespace() -> str:
    """A namespace of its own per robot, so no test hears another."""
    return f"/wigwag_test_{uuid.uuid4().hex[:8]}"


@pytest.fixture
def make_robot() -> Iterator[Callable[..., Ros2Robot]]:
    """Build Ros2Robots over DDS (in a fresh namespace unless given); all closed afterwards."""
    from wigwag.robots.ros2 import Ros2Robot

    made: list[Ros2Robot] = []

    def make(**options: Any) -> Ros2Robot:
        options.setdefault("namespace", unique_namespace())
        options.setdefault("backend", "dds")
        robot = Ros2Robot(**options)
        made.append(robot)
        return robot

    yield make
    for robot in made:
        robot.close(robot.state.t)


@pytest.fixture
def observer() -> Iterator[DdsTransport]:
    """A second participant in this process: the robot side where no process boundary is needed."""
    with DdsTransport() as dds:
        yield dds


def twist(linear: float, angular: float) -> Twist:
    return Twist(linear=Vector3(x=linear), angular=Vector3(z=angular))


def settle(robot: Ros2Robot, t: float, done: Callable[[], bool], *, timeout: float = TIMEOUT) -> None:
    """Call ``robot.update(t)`` until ``done()``: DDS delivers asynchronously."""
    deadline = time.monotonic() + timeout
    while True:
        robot.update(t)
        if done():
            return
        assert time.monotonic() < deadline, f"not settled within {timeout} s"
        time.sleep(0.005)


def received(sub: Subscription[Any], count: int, *, quiet: float = 0.3) -> list[Any]:
    """``count`` messages (waiting up to TIMEOUT), then whatever else arrives within ``quiet`` s."""
    got: list[Any] = []
    deadline = time.monotonic() + TIMEOUT
    while len(got) < count and time.monotonic() < deadline:
        got += sub.receive(timeout=deadline - time.monotonic())
    end = time.monotonic() + quiet
    while time.monotonic() < end:
        got += sub.receive(timeout=end - time.monotonic())
    return got


# --- The robot side as a separate process ----------------------------------------------------

# A child node: subscribes the listed topics and prints each message as a JSON line; prints
# "ready" once every listed writer is matched (reader side) and its odometry writer has a
# reader; publishes nav_msgs/Odometry every 10 ms once told a pose on stdin. It exits on
# "quit" or stdin closing, and by itself after HARD_LIMIT seconds.
ROBOT_SIDE = textwrap.dedent(
    """
    import dataclasses, json, math, queue, sys, threading, time

    from wigwag.ros import COMMANDS, QosProfile
    from wigwag.ros.codec import quaternion_from_yaw, time_from_seconds
    from wigwag.ros.messages import (
        Header, Odometry, Point, Pose, PoseWithCovariance, Twist, TwistWithCovariance, Vector3,
        message_type,
    )
    from wigwag.ros.transport import DdsTransport

    HARD_LIMIT = 20.0
    spec = json.loads(sys.argv[1])
    inbox = queue.Queue()

    def read_stdin():
        for line in sys.stdin:
            inbox.put(json.loads(line))
        inbox.put({"quit": True})

    def emit(**event):
        print(json.dumps(event), flush=True)

    threading.Thread(target=read_stdin, daemon=True).start()
    deadline = time.monotonic() + HARD_LIMIT
    with DdsTransport(namespace=spec["namespace"]) as dds:
        subs = [dds.subscription(topic, message_type(kind), qos=QosProfile(depth=100))
                for topic, kind in spec["listen"]]
        odom_pub = dds.publisher("odom", Odometry, qos=COMMANDS)
        for sub in subs:
            if not sub.wait_for_publishers(timeout=10.0):
                sys.exit(f"no publisher on {sub.topic} within 10 s")
        if not odom_pub.wait_for_subscribers(timeout=10.0):
            sys.exit("nobody subscribed to odom within 10 s")
        emit(event="ready")
        odom, count = None, 0
        while time.monotonic() < deadline:
            try:
                command = inbox.get_nowait()
            except queue.Empty:
                command = {}
            if command.get("quit"):
                break
            if "odom" in command:
                odom = command["odom"]
            for sub in subs:
                for message in sub.take():
                    emit(event="message", topic=sub.topic, type=type(message).__idl_typename__,
                         data=dataclasses.asdict(message))
            if odom is not None:
                x, y, yaw, linear, angular = odom
                count += 1
                odom_pub.publish(Odometry(
                    header=Header(stamp=time_from_seconds(count * 0.01), frame_id="odom"),
                    child_frame_id="base_link",
                    pose=PoseWithCovariance(pose=Pose(
                        position=Point(x=x, y=y), orientation=quaternion_from_yaw(yaw))),
                    twist=TwistWithCovariance(twist=Twist(
                        linear=Vector3(x=linear), angular=Vector3(z=angular))),
                ))
            time.sleep(0.01)
    """
)


class RobotSide:
    """The child node seen from the test: its events, and commands to it."""

    def __init__(self, proc: subprocess.Popen[str]) -> None:
        self.proc = proc
        self._events: queue.Queue[dict[str, Any]] = queue.Queue()
        self._held: list[dict[str, Any]] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self._events.put(json.loads(line))

    def wait_ready(self) -> None:
        event = self._events.get(timeout=TIMEOUT)
        assert event == {"event": "ready"}, event

    def send(self, **command: Any) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(json.dumps(command) + "\n")
        self.proc.stdin.flush()

    def messages(self, topic: str, count: int, *, quiet: float = 0.3) -> list[dict[str, Any]]:
        """``count`` messages received on ``topic`` (waiting up to TIMEOUT), then any more
        that arrive within ``quiet`` seconds; each {"topic", "type", "data"}."""
        got = [e for e in self._held if e["topic"] == topic]
        self._held = [e for e in self._held if e["topic"] != topic]
        deadline = time.monotonic() + TIMEOUT
        end: float | None = None
        while True:
            now = time.monotonic()
            if end is None and len(got) >= count:
                end = now + quiet
            limit = deadline if end is None else end
            if now >= limit:
                return got
            try:
                event = self._events.get(timeout=limit - now)
            except queue.Empty:
                continue
            (got if event["topic"] == topic else self._held).append(event)


@contextmanager
def robot_side(namespace: str, listen: list[tuple[str, str]]) -> Iterator[RobotSide]:
    proc = subprocess.Popen(
        [sys.executable, "-c", ROBOT_SIDE, json.dumps({"namespace": namespace, "listen": listen})],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ),
    )
    side = RobotSide(proc)
    try:
        yield side
    finally:
        try:
            side.send(quit=True)
            proc.wait(timeout=TIMEOUT)
        except (OSError, subprocess.TimeoutExpired):
            pass
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        stderr = proc.stderr.read() if proc.stderr is not None else ""
        for stream in (proc.stdin, proc.stdout, proc.stderr):
            if stream is not None:
                stream.close()
    assert proc.returncode == 0, f"robot side failed ({proc.returncode}):\n{stderr}"


def as_dict(message: Any) -> dict[str, Any]:
    """A message as the child prints it (JSON turns tuples into lists)."""
    result: dict[str, Any] = json.loads(json.dumps(dataclasses.asdict(message)))
    return result


# --- The contract of tests/robots/test_robots.py -------------------------------------------


class PerfectBase:
    """The robot side of the contract runs: a base in this process, on its own DDS
    participant, that takes on each Twist's velocity at once, integrates its pose between
    steps, and answers each step with Odometry stamped with the step's time."""

    def __init__(self, namespace: str, *, stamped: bool) -> None:
        self.dds = DdsTransport(namespace=namespace)
        msg_type: type[Twist] | type[TwistStamped] = TwistStamped if stamped else Twist
        self.cmd_vel: Subscription[Twist | TwistStamped] = self.dds.subscription(
            "cmd_vel", msg_type, qos=QosProfile(depth=1000)
        )
        self.odom = self.dds.publisher("odom", Odometry, qos=COMMANDS)
        self.last: Twist | TwistStamped | None = None
        self.t: float | None = None
        self.x = self.y = self.yaw = self.linear = self.angular = 0.0

    def connected(self) -> bool:
        return self.cmd_vel.publisher_count > 0 and self.odom.subscriber_count > 0

    def step(self, t: float, expected: Twist | TwistStamped | None) -> None:
        """Take Twists until the last one is ``expected`` (what the robot sent last), then
        move to ``t`` and publish odometry."""
        deadline = time.monotonic() + TIMEOUT
        while True:
            messages = self.cmd_vel.take()
            if messages:
                self.last = messages[-1]
            if expected is None or self.last == expected:
                break
            assert time.monotonic() < deadline, f"the base never received {expected}"
            self.cmd_vel.wait(timeout=0.05)
        if self.t is not None and t > self.t:
            dt = t - self.t
            self.x += self.linear * math.cos(self.yaw) * dt
            self.y += self.linear * math.sin(self.yaw) * dt
            self.yaw = math.remainder(self.yaw + self.angular * dt, math.tau)
        self.t = t if self.t is None else max(self.t, t)
        if self.last is not None:
            command = self.last.twist if isinstance(self.last, TwistStamped) else self.last
            self.linear, self.angular = command.linear.x, command.angular.z
        self.publish(t)

    def publish(self, t: float) -> None:
        self.odom.publish(
            Odometry(
                header=Header(stamp=time_from_seconds(t), frame_id="odom"),
                child_frame_id="base_link",
                pose=PoseWithCovariance(
                    pose=Pose(position=Point(x=self.x, y=self.y), orientation=quaternion_from_yaw(self.yaw))
                ),
                twist=TwistWithCovariance(twist=twist(self.linear, self.angular)),
            )
        )


class SyncedRobot:
    """A Ros2Robot whose ``update`` waits for the round trip through the base: the Twists
    sent so far reach it, and its odometry for that time comes back. Only then do the
    contract's assertions on ``state`` right after an ``update`` mean anything for a
    robot whose state is what its odometry says."""

    def __init__(self, robot: Ros2Robot, base: PerfectBase) -> None:
        self.robot = robot
        self.base = base
        self.name = robot.name

    @property
    def state(self) -> base.RobotState:
        return self.robot.state

    def execute(self, command: Command, t: float) -> Task | None:
        return self.robot.execute(command, t)

    def update(self, t: float) -> None:
        self.robot.update(t)
        if self.robot.closed:
            return
        now = self.robot.state.t
        self.base.step(now, self.robot.last_cmd_vel)
        stamp = time_from_seconds(now)
        deadline = time.monotonic() + TIMEOUT
        while self.robot.odometry is None or self.robot.odometry.header.stamp != stamp:
            assert time.monotonic() < deadline, f"no odometry for t={now} came back"
            time.sleep(0.005)
            self.base.publish(now)
            self.robot.update(t)

    def close(self, t: float) -> None:
        self.robot.close(t)


@pytest.fixture
def contract_factory(monkeypatch: pytest.MonkeyPatch) -> Iterator[Callable[[bool, bool], None]]:
    """Point ``test_robots.create_robot`` at Ros2Robots with a PerfectBase each."""
    pairs: list[tuple[Any, PerfectBase]] = []

    def install(stamped: bool, synced: bool) -> None:
        def create(name: str, **options: Any) -> Robot:
            namespace = unique_namespace()
            side = PerfectBase(namespace, stamped=stamped)
            robot = base.create_robot(name, namespace=namespace, stamped=stamped, backend="dds", **options)
            pairs.append((robot, side))
            assert robot.wait_for_connection(timeout=TIMEOUT)  # type: ignore[attr-defined]
            deadline = time.monotonic() + TIMEOUT
            while not side.connected():
                assert time.monotonic() < deadline, "the base never connected"
                time.sleep(0.005)
            return SyncedRobot(robot, side) if synced else robot  # type: ignore[arg-type]

        monkeypatch.setattr(contract, "create_robot", create)

    yield install
    for robot, side in pairs:
        robot.close(robot.state.t)
        side.dds.close()


#: The contract tests of test_robots.py (those parametrised by robot name), each with its
#: extra arguments and whether it needs the synced round trip.
CONTRACT = [
    pytest.param(contract.test_robot_is_built_by_name_and_keeps_the_protocol, {}, False, id="protocol"),
    pytest.param(contract.test_robot_starts_at_rest_at_the_origin, {}, True, id="starts_at_rest"),
    pytest.param(contract.test_stop_zeroes_the_velocity, {}, True, id="stop_zeroes"),
    *(
        pytest.param(
            contract.test_non_finite_velocity_never_moves_the_robot, {"bad": bad}, True, id=f"never_{bad}"
        )
        for bad in (math.nan, math.inf, -math.inf)
    ),
    pytest.param(contract.test_non_finite_velocity_stops_a_moving_robot, {}, True, id="non_finite_stops"),
    pytest.param(contract.test_closed_robot_ignores_velocity, {}, True, id="closed_ignores"),
    pytest.param(contract.test_robot_clock_never_goes_backwards, {}, True, id="clock"),
    pytest.param(contract.test_robot_accepts_every_command_type, {}, True, id="every_command"),
]

#: Contract tests that do not apply, and why.
NOT_APPLICABLE = {
    # close() releases DDS after sending its zero Twist, so no odometry can show the base
    # at rest afterwards; state stays at the last odometry (the base was doing 0.4 m/s).
    # What close must do is checked here instead: test_close_sends_a_zero_twist_*.
    "test_close_leaves_the_robot_stopped_and_is_idempotent": "state after close is the last odometry",
}


def test_every_contract_test_runs_against_ros2_or_is_excused() -> None:
    contract_tests = {
        name
        for name, fn in vars(contract).items()
        if name.startswith("test_") and callable(fn) and "name" in inspect.signature(fn).parameters
    }
    covered = {p.values[0].__name__ for p in CONTRACT}  # type: ignore[union-attr]

    assert covered | set(NOT_APPLICABLE) == contract_tests
    assert not covered & set(NOT_APPLICABLE)


@pytest.mark.dds
@pytest.mark.parametrize("stamped", [False, True], ids=["Twist", "TwistStamped"])
@pytest.mark.parametrize(("case", "kwargs", "synced"), CONTRACT)
def test_ros2_robot_keeps_the_robot_contract(
    case: Callable[..., None],
    kwargs: dict[str, Any],
    synced: bool,
    stamped: bool,
    contract_factory: Callable[[bool, bool], None],
) -> None:
    contract_factory(stamped, synced)
    case("ros2", **kwargs)


# --- Options -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"discovery": "lan"}, "ros2 robot: discovery must be one of subnet, localhost, off, system_default"),
        ({"discovery": False}, "write 'off' in quotes"),
        ({"static_peers": "10.0.0.5"}, "static_peers must be a list"),
        ({"discovery": "localhost", "backend": "rclpy"}, "for the dds backend"),
    ],
)
def test_a_bad_discovery_option_is_a_config_error(options: dict[str, Any], message: str) -> None:
    from wigwag.robots.ros2 import Ros2Robot

    with pytest.raises(ConfigError, match=message):
        Ros2Robot(namespace=unique_namespace(), **{"backend": "dds", **options})


@pytest.mark.dds
def test_the_robot_options_yaml_chooses_localhost_discovery(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    from wigwag.robots.options import build_robot

    domain = DOMAIN_ID + 1  # a domain of its own: this module's others use the environment's scope
    path = tmp_path / "robot.yaml"
    path.write_text(
        f"namespace: {unique_namespace()}\nbackend: dds\ndiscovery: localhost\ndomain_id: {domain}\n"
    )
    with caplog.at_level(logging.INFO, logger="wigwag.ros.transport"):
        robot = build_robot("ros2", options=path)
    try:
        assert f"DDS domain {domain}: localhost only (discovery option 'localhost')" in caplog.text
    finally:
        robot.close(0.0)


@pytest.mark.dds
def test_ros2_robot_is_registered_and_built_by_name(make_robot: Callable[..., Ros2Robot]) -> None:
    from wigwag.robots.ros2 import Ros2Robot

    robot = base.create_robot("ros2", namespace=unique_namespace(), backend="dds")
    try:
        assert isinstance(robot, Ros2Robot)
        assert isinstance(robot, Robot)
        assert robot.name == "ros2"
        assert "ros2" in base.robot_names()
    finally:
        robot.close(0.0)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"max_linear": -1.0}, "max_linear must be a positive"),
        ({"max_angular": math.nan}, "max_angular must be a positive"),
        ({"rate_limit": 0}, "rate_limit must be a positive"),
        ({"goal_timeout": math.inf}, "goal_timeout must be a positive"),
        ({"stamped": "yes"}, "stamped must be true or false"),
        ({"namespace": "robot1"}, "namespace 'robot1'"),
        ({"cmd_vel_topic": "cmd-vel"}, "invalid ROS topic name 'cmd-vel'"),
        ({"backend": "rclp"}, "did you mean 'rclpy'"),
        ({"domain_id": 999}, "domain_id must be an integer"),
        ({"base_frame": ""}, "base_frame must be a non-empty"),
        ({"waypoints": {"A": (1.0,)}}, r"waypoints\['A'\]"),
        ({"waypoints": {"A": (1.0, math.nan)}}, r"waypoints\['A'\]"),
        (
            {"publishers": {"/led": "std_msgs/Strin"}},
            r"publishers\['/led'\].*did you mean std_msgs/msg/String",
        ),
        ({"publishers": {"cmd_vel": "geometry_msgs/Twist"}}, "only Velocity commands drive"),
        ({"publishers": ["/led"]}, "publishers must map topics to type names"),
        ({"max_speed": 1.0}, "max_speed"),
    ],
)
def test_bad_options_raise_backend_error_naming_the_option(options: dict[str, Any], message: str) -> None:
    with pytest.raises(BackendError, match=message):
        base.create_robot("ros2", **options)


@pytest.mark.dds
@pytest.mark.skipif(
    __import__("importlib").util.find_spec("rclpy") is not None, reason="rclpy is importable here"
)
def test_without_rclpy_auto_picks_dds_and_rclpy_is_refused(make_robot: Callable[..., Ros2Robot]) -> None:
    assert make_robot(backend="auto").backend == "dds"
    with pytest.raises(BackendError, match="needs a sourced ROS 2"):
        make_robot(backend="rclpy")


def test_rclpy_link_sends_goals_to_navigate_to_pose(make_robot: Callable[..., Ros2Robot]) -> None:
    pytest.importorskip("rclpy", reason="no ROS 2 here: the rclpy link is untested (see rclpy_backend.py)")
    robot = make_robot(backend="rclpy")
    assert robot.backend == "rclpy"
    task = robot.execute(NavigateTo(x=1.0, y=0.0), 0.0)
    assert task is not None and task.status is TaskStatus.ACTIVE


# --- Across a process boundary -------------------------------------------------------------


@pytest.mark.dds
@pytest.mark.subprocess
@pytest.mark.parametrize("stamped", [False, True], ids=["Twist", "TwistStamped"])
def test_a_separate_process_receives_twists_goals_and_strings_under_ros2_names(
    stamped: bool, make_robot: Callable[..., Ros2Robot]
) -> None:
    namespace = unique_namespace()
    robot = make_robot(namespace=namespace, stamped=stamped, publishers={"/led": "std_msgs/msg/String"})
    cmd_type = "geometry_msgs/msg/TwistStamped" if stamped else "geometry_msgs/msg/Twist"
    listen = [
        ("cmd_vel", cmd_type),
        ("goal_pose", "geometry_msgs/msg/PoseStamped"),
        ("/led", "std_msgs/msg/String"),
    ]
    observer = DomainParticipant(DOMAIN_ID)
    publications = BuiltinDataReader(observer, BuiltinTopicDcpsPublication)
    with robot_side(namespace, listen) as side:
        side.wait_ready()
        assert robot.wait_for_connection(timeout=TIMEOUT)

        robot.execute(Velocity(0.3, -0.4), 1.25)
        goal_task = robot.execute(NavigateTo(x=2.0, y=-1.0, yaw=math.pi / 2), 2.5)
        led_task = robot.execute(Publish("/led", "std_msgs.msg.String", {"data": "pick_up D"}), 3.0)

        twists = side.messages(f"{namespace}/cmd_vel", 2)  # the goal stops the drive first
        goals = side.messages(f"{namespace}/goal_pose", 1)
        strings = side.messages("/led", 1)
        endpoints = {e.topic_name: e for e in publications.take(N=256) if namespace in e.topic_name}

    expected: list[Twist | TwistStamped] = [twist(0.3, -0.4), Twist()]
    if stamped:
        expected = [
            TwistStamped(header=Header(stamp=time_from_seconds(t), frame_id="base_link"), twist=m)
            for t, m in zip((1.25, 2.5), expected, strict=True)
        ]
    assert [m["data"] for m in twists] == [as_dict(m) for m in expected]
    assert twists[0]["type"] == f"geometry_msgs::msg::dds_::{'TwistStamped' if stamped else 'Twist'}_"
    assert len(goals) == 1 and goals[0]["type"] == "geometry_msgs::msg::dds_::PoseStamped_"
    goal = goals[0]["data"]
    assert goal["header"] == {"stamp": {"sec": 2, "nanosec": 500_000_000}, "frame_id": "map"}
    assert goal["pose"]["position"] == {"x": 2.0, "y": -1.0, "z": 0.0}
    assert goal["pose"]["orientation"] == as_dict(quaternion_from_yaw(math.pi / 2))
    assert [(m["type"], m["data"]) for m in strings] == [
        ("std_msgs::msg::dds_::String_", {"data": "pick_up D"})
    ]
    assert goal_task is not None and goal_task.status is TaskStatus.ACTIVE
    assert led_task is not None and led_task.status is TaskStatus.SUCCEEDED
    cmd_vel = endpoints[f"rt{namespace}/cmd_vel"]
    assert cmd_vel.type_name == f"geometry_msgs::msg::dds_::{'TwistStamped' if stamped else 'Twist'}_"
    assert isinstance(cmd_vel.qos[Policy.Reliability], Policy.Reliability.Reliable)
    assert endpoints[f"rt{namespace}/goal_pose"].type_name == "geometry_msgs::msg::dds_::PoseStamped_"


@pytest.mark.dds
@pytest.mark.subprocess
def test_odometry_from_a_separate_process_becomes_the_robot_state(
    make_robot: Callable[..., Ros2Robot],
) -> None:
    namespace = unique_namespace()
    robot = make_robot(namespace=namespace)
    assert robot.state == base.RobotState(t=0.0, x=0.0, y=0.0, yaw=0.0, linear=0.0, angular=0.0)
    with robot_side(namespace, []) as side:
        side.wait_ready()
        side.send(odom=[1.5, -0.5, 0.7, 0.2, -0.1])

        settle(robot, 4.0, lambda: robot.odometry is not None)

    state = robot.state
    assert (state.t, state.x, state.y, state.linear, state.angular) == (4.0, 1.5, -0.5, 0.2, -0.1)
    assert state.yaw == pytest.approx(0.7, abs=1e-12)


@pytest.mark.dds
@pytest.mark.subprocess
def test_navigation_succeeds_when_odometry_from_a_separate_process_reaches_the_goal(
    make_robot: Callable[..., Ros2Robot],
) -> None:
    namespace = unique_namespace()
    robot = make_robot(namespace=namespace)
    listen = [("cmd_vel", "geometry_msgs/msg/Twist"), ("goal_pose", "geometry_msgs/msg/PoseStamped")]
    with robot_side(namespace, listen) as side:
        side.wait_ready()
        assert robot.wait_for_connection(timeout=TIMEOUT)
        side.send(odom=[0.0, 0.0, 0.0, 0.0, 0.0])
        settle(robot, 0.0, lambda: robot.odometry is not None)

        task = robot.execute(NavigateTo(x=2.0, y=1.0, yaw=0.5), 3.0)
        assert task is not None
        [goal] = side.messages(f"{namespace}/goal_pose", 1)
        robot.update(3.5)
        assert task.status is TaskStatus.ACTIVE
        assert task.feedback["distance_remaining"] == pytest.approx(math.hypot(2.0, 1.0))

        side.send(odom=[1.9, 1.05, 0.45, 0.1, 0.0])  # within 0.25 m and 0.25 rad
        settle(robot, 8.0, lambda: task.status is not TaskStatus.ACTIVE)

    assert goal["data"]["pose"]["position"] == {"x": 2.0, "y": 1.0, "z": 0.0}
    assert task.status is TaskStatus.SUCCEEDED
    assert task.feedback["navigation_time"] == 5.0
    assert robot.navigation is None


# --- cmd_vel -------------------------------------------------------------------------------


def cmd_vel_of(observer: DdsTransport, namespace: str, msg_type: type[Any] = Twist) -> Subscription[Any]:
    return observer.subscription(f"{namespace}/cmd_vel", msg_type, qos=QosProfile(depth=100))


@pytest.mark.dds
def test_stop_sends_exactly_one_zero_twist_at_once(
    observer: DdsTransport, make_robot: Callable[..., Ros2Robot]
) -> None:
    namespace = unique_namespace()
    sub = cmd_vel_of(observer, namespace)
    robot = make_robot(namespace=namespace, rate_limit=1.0)
    assert robot.wait_for_connection(timeout=TIMEOUT, odometry=False)

    robot.execute(Velocity(0.2, 0.1), 0.0)
    robot.execute(Velocity(0.3, 0.1), 0.1)  # held by the rate limit...
    robot.execute(Stop(), 0.2)  # ...and dropped: a stop is never delayed
    robot.update(5.0)

    assert received(sub, 2) == [twist(0.2, 0.1), Twist()]


@pytest.mark.dds
def test_velocities_are_clamped_and_non_finite_ones_become_zero(
    observer: DdsTransport, make_robot: Callable[..., Ros2Robot]
) -> None:
    namespace = unique_namespace()
    sub = cmd_vel_of(observer, namespace)
    robot = make_robot(namespace=namespace, max_linear=0.4, max_angular=1.0)
    assert robot.wait_for_connection(timeout=TIMEOUT, odometry=False)

    for t, command in enumerate([Velocity(2.0, -3.0), Velocity(-0.1, 0.5), Velocity(math.nan, 0.5)]):
        robot.execute(command, float(t))
    robot.execute(Velocity(0.1, math.inf), 3.0)

    assert received(sub, 4) == [twist(0.4, -1.0), twist(-0.1, 0.5), Twist(), Twist()]


@pytest.mark.dds
def test_rate_limit_holds_fast_velocities_and_sends_the_latest_when_due(
    observer: DdsTransport, make_robot: Callable[..., Ros2Robot]
) -> None:
    namespace = unique_namespace()
    sub = cmd_vel_of(observer, namespace)
    robot = make_robot(namespace=namespace, rate_limit=10.0)
    assert robot.wait_for_connection(timeout=TIMEOUT, odometry=False)

    robot.execute(Velocity(0.1, 0.0), 0.0)
    robot.execute(Velocity(0.2, 0.0), 0.025)
    robot.execute(Velocity(0.3, 0.0), 0.05)
    robot.update(0.075)
    robot.update(0.1)  # the latest held one goes out
    robot.execute(Velocity(0.4, 0.0), 0.125)
    robot.update(0.15)
    robot.execute(Velocity(0.5, 0.0), 0.2)  # due: sent at once, and the held 0.4 is forgotten

    assert [m.linear.x for m in received(sub, 3)] == [0.1, 0.3, 0.5]


@pytest.mark.dds
def test_close_sends_a_zero_twist_and_ignores_later_motion(
    observer: DdsTransport, make_robot: Callable[..., Ros2Robot]
) -> None:
    namespace = unique_namespace()
    sub = cmd_vel_of(observer, namespace, TwistStamped)
    robot = make_robot(namespace=namespace, stamped=True)
    assert robot.wait_for_connection(timeout=TIMEOUT, odometry=False)

    robot.execute(Velocity(0.4, -0.8), 0.5)
    robot.close(1.0)
    closed = robot.state
    assert robot.execute(Velocity(0.5, 1.0), 2.0) is None
    assert robot.execute(NavigateTo(x=1.0, y=1.0), 2.5) is None
    robot.close(3.0)

    got = received(sub, 2, quiet=0.5)
    assert [m.twist for m in got] == [twist(0.4, -0.8), Twist()]
    assert got[1].header == Header(stamp=time_from_seconds(1.0), frame_id="base_link")
    assert robot.closed
    assert closed.t == 1.0
    assert dataclasses.replace(robot.state, t=closed.t) == closed  # the clock alone moves on


@pytest.mark.dds
def test_namespaces_prefix_every_relative_topic(
    observer: DdsTransport, make_robot: Callable[..., Ros2Robot]
) -> None:
    first, second = unique_namespace(), unique_namespace()
    subs = {ns: cmd_vel_of(observer, ns) for ns in (first, second)}
    leds = {ns: observer.subscription(f"{ns}/led", String) for ns in (first, second)}
    shared = observer.subscription("/wigwag_test_shared_led", String)
    robots = {ns: make_robot(namespace=ns, publishers={"led": "std_msgs/String"}) for ns in (first, second)}
    for robot in robots.values():
        assert robot.wait_for_connection(timeout=TIMEOUT, odometry=False)

    robots[first].execute(Velocity(0.1, 0.0), 0.0)
    robots[second].execute(Velocity(0.2, 0.0), 0.0)
    robots[first].execute(Publish("led", "std_msgs/String", "one"), 0.0)
    robots[second].execute(Publish("led", "std_msgs/String", "two"), 0.0)
    absolute = robots[first].execute(Publish("/wigwag_test_shared_led", "std_msgs/String", "absolute"), 0.0)
    assert absolute is not None
    settle(robots[first], 0.0, lambda: absolute.status is not TaskStatus.PENDING)

    assert received(subs[first], 1) == [twist(0.1, 0.0)]
    assert received(subs[second], 1) == [twist(0.2, 0.0)]
    assert received(leds[first], 1) == [String("one")]
    assert received(leds[second], 1) == [String("two")]
    assert received(shared, 1) == [String("absolute")]
    assert robots[first].topics == {
        "cmd_vel_topic": f"{first}/cmd_vel",
        "goal_topic": f"{first}/goal_pose",
        "odom_topic": f"{first}/odom",
    }


# --- Navigation ------------------------------------------------------------------------------


@pytest.mark.dds
def test_waypoint_names_resolve_through_the_waypoints_option(
    observer: DdsTransport, make_robot: Callable[..., Ros2Robot]
) -> None:
    namespace = unique_namespace()
    goals = observer.subscription(f"{namespace}/goal_pose", PoseStamped, qos=QosProfile(depth=10))
    robot = make_robot(namespace=namespace, waypoints={"A": (1.0, 2.0), "B": [3.0, 4.0, 1.5]})
    assert goals.wait_for_publishers(timeout=TIMEOUT)

    a = robot.execute(NavigateTo(waypoint="A"), 0.0)
    b = robot.execute(NavigateTo(waypoint="B"), 1.0)
    z = robot.execute(NavigateTo(waypoint="Z"), 2.0)

    got = received(goals, 2)
    assert [(g.pose.position.x, g.pose.position.y) for g in got] == [(1.0, 2.0), (3.0, 4.0)]
    assert yaw_from_quaternion(got[0].pose.orientation) == 0.0
    assert yaw_from_quaternion(got[1].pose.orientation) == pytest.approx(1.5)
    assert a is not None and a.status is TaskStatus.CANCELLED  # replaced by B
    assert b is not None and b.status is TaskStatus.CANCELLED  # replaced by Z's attempt
    assert z is not None and z.status is TaskStatus.FAILED
    assert z.reason == "unknown waypoint 'Z'; waypoints: A, B"  # type: ignore[attr-defined]


@pytest.mark.dds
def test_a_waypoint_without_the_waypoints_option_fails_with_a_reason(
    make_robot: Callable[..., Ros2Robot],
) -> None:
    task = make_robot().execute(NavigateTo(waypoint="dock"), 0.0)

    assert task is not None and task.status is TaskStatus.FAILED
    assert "set the waypoints option" in task.reason  # type: ignore[attr-defined]


@pytest.mark.dds
def test_an_automaton_that_navigates_by_name_needs_the_waypoints_option(
    make_robot: Callable[..., Ros2Robot],
) -> None:
    warehouse = automaton_controller("warehouse")
    with pytest.raises(ConfigError, match="waypoints option"):
        check_robot_carries_out(warehouse, make_robot())
    check_robot_carries_out(warehouse, make_robot(waypoints={"B": [1.0, 2.0]}))
    assert make_robot().cannot_execute(NavigateTo(x=1.0, y=2.0)) is None


@pytest.mark.dds
@pytest.mark.parametrize(
    ("how", "reason"),
    [
        ("cancel_command", "cancelled"),
        ("task_cancel", "cancelled"),
        ("stop", "stopped"),
        ("velocity", "pre-empted by a Velocity command"),
    ],
)
def test_cancelling_a_navigation_sends_one_zero_twist(
    how: str, reason: str, observer: DdsTransport, make_robot: Callable[..., Ros2Robot]
) -> None:
    namespace = unique_namespace()
    sub = cmd_vel_of(observer, namespace)
    robot = make_robot(namespace=namespace)
    assert robot.wait_for_connection(timeout=TIMEOUT, odometry=False)
    task = robot.execute(NavigateTo(x=5.0, y=0.0), 0.0)
    assert task is not None and robot.navigation is task

    if how == "cancel_command":
        robot.execute(Cancel(), 1.0)
    elif how == "task_cancel":
        task.cancel()
    elif how == "stop":
        robot.execute(Stop(), 1.0)
    else:
        robot.execute(Velocity(0.0, 0.3), 1.0)

    assert task.status is TaskStatus.CANCELLED
    assert task.reason == reason  # type: ignore[attr-defined]
    assert robot.navigation is None
    assert received(sub, 1) == [twist(0.0, 0.3) if how == "velocity" else Twist()]


@pytest.mark.dds
def test_a_navigation_fails_after_the_goal_timeout(make_robot: Callable[..., Ros2Robot]) -> None:
    robot = make_robot(goal_timeout=30.0)
    task = robot.execute(NavigateTo(x=5.0, y=0.0), 10.0)
    assert task is not None

    robot.update(39.9)
    assert task.status is TaskStatus.ACTIVE
    robot.update(40.0)
    assert task.status is TaskStatus.FAILED
    assert task.reason == "not at the goal 30 s after it was sent"  # type: ignore[attr-defined]


@pytest.mark.dds
def test_a_new_goal_stops_the_operators_drive_first(
    observer: DdsTransport, make_robot: Callable[..., Ros2Robot]
) -> None:
    namespace = unique_namespace()
    sub = cmd_vel_of(observer, namespace)
    robot = make_robot(namespace=namespace)
    assert robot.wait_for_connection(timeout=TIMEOUT, odometry=False)

    robot.execute(Velocity(0.3, 0.0), 0.0)
    robot.execute(NavigateTo(x=1.0, y=0.0), 0.1)
    robot.execute(NavigateTo(x=2.0, y=0.0), 0.2)  # no second zero: nothing was moving

    assert received(sub, 2) == [twist(0.3, 0.0), Twist()]


# --- Publish -------------------------------------------------------------------------------


@pytest.mark.dds
@pytest.mark.parametrize("type_name", ["std_msgs/msg/String", "std_msgs/String", "std_msgs.msg.String"])
@pytest.mark.parametrize("data", ["pick_up D", {"data": "pick_up D"}], ids=["plain", "fields"])
def test_publish_accepts_every_spelling_of_a_string(
    type_name: str, data: Any, observer: DdsTransport, make_robot: Callable[..., Ros2Robot]
) -> None:
    namespace = unique_namespace()
    sub = observer.subscription(f"{namespace}/control_arm", String)
    robot = make_robot(namespace=namespace)

    task = robot.execute(Publish("control_arm", type_name, data), 0.0)
    assert task is not None
    settle(robot, 0.0, lambda: task.status is not TaskStatus.PENDING)

    assert task.status is TaskStatus.SUCCEEDED
    assert received(sub, 1) == [String("pick_up D")]


@pytest.mark.dds
def test_publish_builds_nested_messages_from_fields(
    observer: DdsTransport, make_robot: Callable[..., Ros2Robot]
) -> None:
    namespace = unique_namespace()
    sub = observer.subscription(f"{namespace}/targets", PoseArray)
    robot = make_robot(namespace=namespace)
    data = {
        "header": {"frame_id": "map"},
        "poses": [{"position": {"x": 1.0}}, {"position": {"y": 2.0, "z": 3}}],
    }

    task = robot.execute(Publish("targets", "geometry_msgs/msg/PoseArray", data), 0.0)
    assert task is not None
    settle(robot, 0.0, lambda: task.status is not TaskStatus.PENDING)

    assert task.status is TaskStatus.SUCCEEDED
    assert received(sub, 1) == [
        PoseArray(
            header=Header(frame_id="map"),
            poses=[Pose(position=Point(x=1.0)), Pose(position=Point(y=2.0, z=3))],
        )
    ]


@pytest.mark.dds
@pytest.mark.parametrize(
    ("publish", "reason"),
    [
        (Publish("/led", "std_msgs/Strin", "x"), "did you mean std_msgs/msg/String"),
        (Publish("/led", "std_msgs/String", {"dta": "x"}), "no field 'dta'; did you mean 'data'"),
        (Publish("/led", "std_msgs/String", 3), "takes a mapping of its fields"),
        (Publish("/led", "geometry_msgs/Twist", "fast"), "takes a mapping of its fields"),
        (Publish("/led", "geometry_msgs/Twist", {"linear": {"x": "fast"}}), "cannot hold"),
        (Publish("cmd_vel", "geometry_msgs/Twist", {"linear": {"x": 9.0}}), "send Velocity"),
        (Publish("bad topic", "std_msgs/String", "x"), "invalid ROS topic name"),
    ],
)
def test_publish_that_cannot_be_sent_fails_with_a_reason(
    publish: Publish, reason: str, make_robot: Callable[..., Ros2Robot]
) -> None:
    task = make_robot().execute(publish, 0.0)

    assert task is not None and task.status is TaskStatus.FAILED
    assert reason in task.reason  # type: ignore[attr-defined]


@pytest.mark.dds
def test_publish_nobody_listens_to_waits_then_fails_saying_so(make_robot: Callable[..., Ros2Robot]) -> None:
    robot = make_robot(publish_wait=1.0)
    task = robot.execute(Publish("nobody_here", "std_msgs/String", "hello"), 0.0)
    assert task is not None

    robot.update(0.5)
    assert task.status is TaskStatus.PENDING
    robot.update(1.0)
    assert task.status is TaskStatus.FAILED
    assert "nobody subscribed" in task.reason  # type: ignore[attr-defined]


@pytest.mark.dds
def test_a_publish_still_waiting_fails_when_the_robot_closes(make_robot: Callable[..., Ros2Robot]) -> None:
    robot = make_robot()
    task = robot.execute(Publish("nobody_here", "std_msgs/String", "hello"), 0.0)
    robot.close(0.5)

    assert task is not None and task.status is TaskStatus.FAILED
    assert "closed" in task.reason  # type: ignore[attr-defined]
