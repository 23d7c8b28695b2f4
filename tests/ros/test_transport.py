"""ROS 2 topics over Cyclone DDS between processes, on loopback only; and the conversions.

Every DDS test runs with ``CYCLONEDDS_URI = loopback_config()`` (only ``lo``, no multicast,
unicast discovery at 127.0.0.1) and one random ``ROS_DOMAIN_ID`` per run, so nothing leaves
the machine and parallel runs do not hear each other. Publishers run in a child process, as
a separate ROS 2 node would; every wait has a timeout so a broken DDS fails, never hangs.
"""

from __future__ import annotations

import json
import logging
import math
import os
import random
import subprocess
import sys
import textwrap
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import pytest

pytest.importorskip("cyclonedds", reason="cyclonedds (Cyclone DDS for Python) is not installed")

from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsPublication
from cyclonedds.core import Policy
from cyclonedds.domain import DomainParticipant

from wigwag.errors import BackendError, ConfigError
from wigwag.ros import COMMANDS, LATCHED, SENSOR_DATA, QosProfile, loopback_config
from wigwag.ros.codec import (
    marker_array_from_skeleton,
    points_from_pose_array,
    pose_array_from_skeleton,
    pose_stamped_from_navigate,
    quaternion_from_yaw,
    seconds_from_time,
    time_from_seconds,
    twist_from_command,
    yaw_from_quaternion,
)
from wigwag.ros.messages import Marker, PoseArray, String, Twist, Vector3
from wigwag.ros.names import dds_topic_name, resolve_topic
from wigwag.ros.network import DiscoveryScope, domain_id_from_env
from wigwag.ros.transport import DdsTransport
from wigwag.skeletons import MP_HAND21
from wigwag.types import NavigateTo, Skeleton, Stop, Velocity

#: One domain per test run; 0 (ROS 2's default) is never used, so a ROS 2 system running on
#: this machine is not disturbed.
DOMAIN_ID = random.SystemRandom().randint(1, 200)
TIMEOUT = 10.0


@pytest.fixture(scope="module", autouse=True)
def loopback_dds() -> Iterator[None]:
    """Cyclone reads CYCLONEDDS_URI when a process makes its first participant; setting it
    here, before any, and in the environment children inherit, keeps all traffic on lo."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CYCLONEDDS_URI", loopback_config())
        for variable in ("ROS_LOCALHOST_ONLY", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS"):
            mp.delenv(variable, raising=False)  # the scope every child shares: loopback_config's
        mp.setenv("ROS_DOMAIN_ID", str(DOMAIN_ID))
        yield


def unique_topic(name: str) -> str:
    """A topic of its own per test, so samples from one test never reach another."""
    return f"/wigwag_test_{uuid.uuid4().hex[:8]}/{name}"


# The child: a publisher node in its own process. It publishes what the spec says, then keeps
# its writer alive until the parent closes stdin (so reliable samples are acknowledged before
# the writer goes), and gives up by itself after HARD_LIMIT seconds. Before a burst it sends
# priming samples (linear.x = -1) until the parent, having received one, sends a "go" line:
# a match on both sides is not enough, since Cyclone may drop a sample that reaches a new
# volatile reader before the writer's first heartbeat (ros2/rmw_cyclonedds#367).
CHILD = textwrap.dedent(
    """
    import json, sys, threading, time

    import numpy as np

    from wigwag.ros import COMMANDS, SENSOR_DATA
    from wigwag.ros.codec import pose_array_from_skeleton, twist_from_command
    from wigwag.ros.messages import PoseArray, Twist
    from wigwag.ros.transport import DdsTransport
    from wigwag.skeletons import MP_HAND21
    from wigwag.types import Skeleton, Velocity

    HARD_LIMIT = 15.0
    spec = json.loads(sys.argv[1])
    go, done = threading.Event(), threading.Event()

    def watch_stdin():
        if sys.stdin.readline():
            go.set()
        sys.stdin.read()
        done.set()

    threading.Thread(target=watch_stdin, daemon=True).start()
    deadline = time.monotonic() + HARD_LIMIT

    with DdsTransport() as dds:
        if spec["kind"] == "skeleton":
            points = np.array(spec["points"], dtype=float)
            world = None if spec["world"] is None else np.array(spec["world"], dtype=float)
            skeleton = Skeleton(MP_HAND21, points, np.ones(len(points)), world=world)
            message = pose_array_from_skeleton(skeleton, spec["t"], frame_id="camera")
            pub = dds.publisher(spec["topic"], PoseArray, qos=SENSOR_DATA)
        else:
            pub = dds.publisher(spec["topic"], Twist, qos=COMMANDS)
        if not pub.wait_for_subscribers(timeout=10.0):
            sys.exit("no subscriber matched within 10 s")
        if spec["kind"] == "burst":
            while not go.wait(0.02):
                if time.monotonic() > deadline:
                    sys.exit("no go from the parent in time")
                pub.publish(twist_from_command(Velocity(-1.0, 0.0)))
            for i in range(spec["count"]):
                pub.publish(twist_from_command(Velocity(float(i), -0.5 * i)))
        else:
            if spec["kind"] == "twist":
                message = twist_from_command(Velocity(spec["linear"], spec["angular"]))
            # Best effort may drop a sample, so repeat until the parent has what it needs.
            while not done.is_set() and time.monotonic() < deadline:
                pub.publish(message)
                time.sleep(0.02)
        done.wait(max(0.0, deadline - time.monotonic()))
    """
)


@contextmanager
def publisher_process(**spec: Any) -> Iterator[subprocess.Popen[str]]:
    """Run CHILD with ``spec``; on leaving, tell it to finish and check it exited cleanly."""
    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD, json.dumps(spec)],
        stdin=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ),
    )
    try:
        yield proc
    finally:
        try:  # closing stdin (communicate does) tells the child to finish
            _, stderr = proc.communicate(timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            proc.kill()
            _, stderr = proc.communicate()
    assert proc.returncode == 0, f"publisher process failed ({proc.returncode}):\n{stderr}"


def hand(seed: int = 0, *, world: bool = False) -> Skeleton:
    rng = np.random.default_rng(seed)
    points = rng.uniform(0, 1, (21, 3))
    points[[5, 17]] = np.nan  # two missing joints
    return Skeleton(
        MP_HAND21,
        points,
        np.where(np.isnan(points[:, 0]), 0.0, 0.9),
        world=rng.normal(0, 0.05, (21, 3)) if world else None,
    )


# --- names, domain, QoS, network (no traffic) ----------------------------------------------


@pytest.mark.parametrize(
    ("name", "namespace", "expected"),
    [
        ("/cmd_vel", "/", "rt/cmd_vel"),
        ("cmd_vel", "/", "rt/cmd_vel"),
        ("cmd_vel", "/robot1", "rt/robot1/cmd_vel"),
        ("/cmd_vel", "/robot1", "rt/cmd_vel"),
        ("wigwag/hand_joints", "/edge/cam0", "rt/edge/cam0/wigwag/hand_joints"),
    ],
)
def test_ros_topic_names_become_rt_prefixed_dds_names(name: str, namespace: str, expected: str) -> None:
    assert dds_topic_name(name, namespace=namespace) == expected


@pytest.mark.parametrize("name", ["", "~/private", "cmd_vel/", "/a//b", "2fast", "bad-name", "a__b"])
def test_invalid_ros_topic_names_are_refused(name: str) -> None:
    with pytest.raises(ConfigError, match="invalid ROS topic name"):
        resolve_topic(name)


def test_namespace_must_be_absolute() -> None:
    with pytest.raises(ConfigError, match="namespace"):
        resolve_topic("cmd_vel", namespace="robot1")


@pytest.mark.parametrize(
    ("env", "expected"), [({}, 0), ({"ROS_DOMAIN_ID": ""}, 0), ({"ROS_DOMAIN_ID": " 42 "}, 42)]
)
def test_domain_id_comes_from_ros_domain_id(env: dict[str, str], expected: int) -> None:
    assert domain_id_from_env(env) == expected


@pytest.mark.parametrize("raw", ["abc", "-1", "233", "1.5"])
def test_bad_ros_domain_id_names_the_variable(raw: str) -> None:
    with pytest.raises(ConfigError, match="ROS_DOMAIN_ID"):
        domain_id_from_env({"ROS_DOMAIN_ID": raw})


def test_qos_presets_are_the_ros2_profiles() -> None:
    assert QosProfile(depth=10, reliable=True, transient_local=False) == COMMANDS
    assert QosProfile(depth=5, reliable=False, transient_local=False) == SENSOR_DATA
    assert QosProfile(depth=1, reliable=True, transient_local=True) == LATCHED


def test_loopback_config_keeps_dds_on_lo_without_multicast() -> None:
    config = loopback_config()

    assert '<NetworkInterface name="lo"/>' in config
    assert "<AllowMulticast>false</AllowMulticast>" in config
    assert '<Peer Address="127.0.0.1"/>' in config
    assert "<ParticipantIndex>auto</ParticipantIndex>" in config


@pytest.mark.dds
def test_transport_reads_domain_from_environment() -> None:
    with DdsTransport() as dds:
        assert dds.domain_id == DOMAIN_ID


@pytest.mark.dds
def test_transports_of_one_process_share_a_domain_only_with_one_scope(
    caplog: pytest.LogCaptureFixture,
) -> None:
    topic = unique_topic("scope")
    local = DiscoveryScope("localhost", source="test")
    with caplog.at_level(logging.INFO, logger="wigwag.ros.transport"), DdsTransport(discovery=local) as a:
        with pytest.raises(BackendError, match="is open in this process with localhost only"):
            DdsTransport()
        with DdsTransport(discovery=local) as b:
            sub = b.subscription(topic, String)
            pub = a.publisher(topic, String)
            assert pub.wait_for_subscribers(timeout=TIMEOUT)
            pub.publish(String(data="shared"))
            assert sub.take_one(timeout=TIMEOUT) == String(data="shared")
    with DdsTransport() as c:  # the last one closed the domain: another scope may open it
        assert c.discovery.range == "subnet"

    assert f"DDS domain {DOMAIN_ID}: localhost only (test) + CYCLONEDDS_URI" in caplog.text


# --- conversions ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("command", "linear", "angular"),
    [(Velocity(0.3, -0.8), 0.3, -0.8), (Velocity(-0.1, 0.0), -0.1, 0.0), (Stop(), 0.0, 0.0)],
)
def test_commands_become_cmd_vel_twists(command: Velocity | Stop, linear: float, angular: float) -> None:
    assert twist_from_command(command) == Twist(linear=Vector3(x=linear), angular=Vector3(z=angular))


def test_a_nan_velocity_never_becomes_a_twist() -> None:
    with pytest.raises(ValueError, match="finite"):
        twist_from_command(Velocity(math.nan, 0.0))


@pytest.mark.parametrize("yaw", [0.0, 0.5, math.pi / 2, -2.5, math.pi])
def test_navigate_to_becomes_goal_pose_with_yaw_quaternion(yaw: float) -> None:
    goal = pose_stamped_from_navigate(NavigateTo(x=1.5, y=-2.0, yaw=yaw), 12.25, frame_id="map")

    assert (goal.pose.position.x, goal.pose.position.y, goal.pose.position.z) == (1.5, -2.0, 0.0)
    q = goal.pose.orientation
    assert math.isclose(q.x**2 + q.y**2 + q.z**2 + q.w**2, 1.0)
    assert math.isclose(math.remainder(yaw_from_quaternion(q) - yaw, math.tau), 0.0, abs_tol=1e-12)
    assert goal.header.frame_id == "map"
    assert (goal.header.stamp.sec, goal.header.stamp.nanosec) == (12, 250_000_000)


def test_navigate_to_without_yaw_faces_along_x() -> None:
    goal = pose_stamped_from_navigate(NavigateTo(x=1.0, y=2.0), 0.0)

    assert goal.pose.orientation == quaternion_from_yaw(0.0)


def test_navigate_to_a_waypoint_name_needs_coordinates_first() -> None:
    with pytest.raises(ValueError, match="waypoint 'A'"):
        pose_stamped_from_navigate(NavigateTo(waypoint="A"), 0.0)


@pytest.mark.parametrize("t", [0.0, 1.5, 1_700_000_000.123456789, -0.25])
def test_times_round_trip_to_the_nanosecond(t: float) -> None:
    stamp = time_from_seconds(t)

    assert 0 <= stamp.nanosec < 1_000_000_000
    assert abs(seconds_from_time(stamp) - t) < 1e-6


@pytest.mark.parametrize("world", [False, True])
def test_skeleton_round_trips_through_pose_array_with_nan_for_missing_joints(world: bool) -> None:
    skeleton = hand(world=world)

    message = pose_array_from_skeleton(skeleton, 3.0, frame_id="camera")
    back = points_from_pose_array(PoseArray.deserialize(message.serialize()))

    expected = skeleton.world if world else skeleton.points
    np.testing.assert_array_equal(back, expected)
    assert all(p.orientation.w == 1.0 and p.orientation.z == 0.0 for p in message.poses)


def test_world_landmarks_can_be_left_out_of_the_pose_array() -> None:
    skeleton = hand(world=True)

    back = points_from_pose_array(pose_array_from_skeleton(skeleton, 0.0, use_world=False))

    np.testing.assert_array_equal(back, skeleton.points)


def test_skeleton_markers_are_present_joints_and_complete_bones() -> None:
    skeleton = hand()
    present = ~np.isnan(skeleton.points).any(axis=1)
    complete = [
        (a, b) for a, b in MP_HAND21.bones if present[MP_HAND21.index(a)] and present[MP_HAND21.index(b)]
    ]

    joints, bones = marker_array_from_skeleton(skeleton, 1.0, frame_id="camera").markers

    assert (joints.type, bones.type) == (Marker.SPHERE_LIST, Marker.LINE_LIST)
    assert len(joints.points) == present.sum() == 19
    assert len(bones.points) == 2 * len(complete)
    assert len(complete) < len(MP_HAND21.bones)
    assert not any(math.isnan(p.x) for p in joints.points + bones.points)
    wrist, thumb_cmc = bones.points[:2]
    assert (wrist.x, thumb_cmc.x) == (skeleton.points[0, 0], skeleton.points[1, 0])
    assert joints.lifetime.sec == 0 and joints.lifetime.nanosec == 500_000_000


def test_markers_of_different_tracks_do_not_share_ids() -> None:
    first = marker_array_from_skeleton(hand(), 0.0)
    second = marker_array_from_skeleton(Skeleton(MP_HAND21, hand().points, hand().scores, track_id=3), 0.0)

    assert {m.id for m in first.markers}.isdisjoint({m.id for m in second.markers})


# --- DDS in one process --------------------------------------------------------------------


@pytest.mark.dds
def test_latched_topic_reaches_a_subscriber_that_joins_later() -> None:
    topic = unique_topic("state")
    with DdsTransport() as pub_side, DdsTransport() as sub_side:
        pub = pub_side.publisher(topic, String, qos=LATCHED)
        pub.publish(String("old"))
        pub.publish(String("latest ✓"))

        late = sub_side.subscription(topic, String, qos=LATCHED)

        assert late.take_one(timeout=TIMEOUT) == String("latest ✓")
        assert late.receive(timeout=0.2) == []


@pytest.mark.dds
def test_namespace_resolves_relative_topics() -> None:
    topic = unique_topic("ns")
    with DdsTransport(namespace=topic) as robot, DdsTransport() as observer:
        sub = observer.subscription(f"{topic}/cmd_vel", Twist)
        pub = robot.publisher("cmd_vel", Twist)
        assert pub.topic == f"{topic}/cmd_vel"
        assert pub.wait_for_subscribers(timeout=TIMEOUT)

        pub.publish(twist_from_command(Velocity(0.25, 0.5)))

        assert sub.take_one(timeout=TIMEOUT) == twist_from_command(Velocity(0.25, 0.5))


@pytest.mark.dds
def test_best_effort_reader_hears_a_reliable_writer_but_not_the_reverse() -> None:
    with DdsTransport() as dds:
        ok_topic, bad_topic = unique_topic("ok"), unique_topic("bad")
        reliable_writer = dds.publisher(ok_topic, Twist, qos=COMMANDS)
        dds.subscription(ok_topic, Twist, qos=SENSOR_DATA)
        best_effort_writer = dds.publisher(bad_topic, Twist, qos=SENSOR_DATA)
        dds.subscription(bad_topic, Twist, qos=COMMANDS)

        assert reliable_writer.wait_for_subscribers(timeout=TIMEOUT)
        assert not best_effort_writer.wait_for_subscribers(timeout=0.3)


@pytest.mark.dds
def test_take_is_empty_and_take_one_times_out_when_nothing_was_sent() -> None:
    with DdsTransport() as dds:
        sub = dds.subscription(unique_topic("silent"), Twist)

        assert sub.take() == []
        started = time.monotonic()
        with pytest.raises(TimeoutError, match="geometry_msgs/msg/Twist"):
            sub.take_one(timeout=0.2)
        assert time.monotonic() - started < 2.0


@pytest.mark.dds
def test_closed_transport_refuses_to_publish() -> None:
    dds = DdsTransport()
    pub = dds.publisher(unique_topic("closed"), Twist)
    dds.close()
    dds.close()  # idempotent

    with pytest.raises(BackendError, match="closed"):
        pub.publish(Twist())


@pytest.mark.dds
def test_one_topic_carries_one_type() -> None:
    topic = unique_topic("typed")
    with DdsTransport() as dds:
        dds.publisher(topic, Twist)
        with pytest.raises(BackendError, match="already carries"):
            dds.subscription(topic, String)


# --- DDS between processes -----------------------------------------------------------------


@pytest.mark.dds
@pytest.mark.subprocess
def test_twist_from_another_process_arrives_under_ros2_wire_names() -> None:
    topic = unique_topic("cmd_vel")
    with DdsTransport() as dds:
        sub = dds.subscription(topic, Twist, qos=COMMANDS)
        observer = DomainParticipant(DOMAIN_ID)
        publications = BuiltinDataReader(observer, BuiltinTopicDcpsPublication)
        with publisher_process(kind="twist", topic=topic, linear=0.4, angular=-1.25):
            received = sub.take_one(timeout=TIMEOUT)

            endpoints = [e for e in publications.take(N=256) if e.topic_name == dds_topic_name(topic)]

    assert received == Twist(linear=Vector3(x=0.4), angular=Vector3(z=-1.25))
    assert len(endpoints) == 1
    endpoint = endpoints[0]
    assert endpoint.type_name == "geometry_msgs::msg::dds_::Twist_"
    assert isinstance(endpoint.qos[Policy.Reliability], Policy.Reliability.Reliable)
    assert endpoint.qos[Policy.Durability] == Policy.Durability.Volatile
    assert endpoint.qos[Policy.History] == Policy.History.KeepLast(10)


@pytest.mark.dds
@pytest.mark.subprocess
@pytest.mark.parametrize("world", [False, True])
def test_skeleton_pose_array_from_another_process_arrives_as_points(world: bool) -> None:
    topic = unique_topic("hand_joints")
    skeleton = hand(seed=7, world=world)
    spec_world = None if skeleton.world is None else skeleton.world.tolist()
    with DdsTransport() as dds:
        sub = dds.subscription(topic, PoseArray, qos=SENSOR_DATA)
        with publisher_process(
            kind="skeleton", topic=topic, points=skeleton.points.tolist(), world=spec_world, t=4.5
        ):
            received = sub.take_one(timeout=TIMEOUT)

    expected = skeleton.world if world else skeleton.points
    np.testing.assert_array_equal(points_from_pose_array(received), expected)
    assert received.header.frame_id == "camera"
    assert (received.header.stamp.sec, received.header.stamp.nanosec) == (4, 500_000_000)


@pytest.mark.dds
@pytest.mark.subprocess
def test_a_hundred_reliable_commands_from_another_process_arrive_complete_and_in_order() -> None:
    count = 100
    topic = unique_topic("cmd_vel")
    got: list[Twist] = []
    with DdsTransport() as dds:
        # Keep-last 10 on the writer (COMMANDS); the reader keeps all 100 so that a slow test
        # process cannot lose any to its own history depth.
        sub = dds.subscription(topic, Twist, qos=QosProfile(depth=count))
        with publisher_process(kind="burst", topic=topic, count=count) as child:
            assert sub.take_one(timeout=TIMEOUT).linear.x == -1.0  # primed: in sync with the writer
            assert child.stdin is not None
            child.stdin.write("go\n")
            child.stdin.flush()
            deadline = time.monotonic() + TIMEOUT
            while len(got) < count and time.monotonic() < deadline:
                got += [m for m in sub.receive(timeout=deadline - time.monotonic()) if m.linear.x != -1.0]

    assert [m.linear.x for m in got] == [float(i) for i in range(count)]
    assert [m.angular.z for m in got] == [-0.5 * i for i in range(count)]
