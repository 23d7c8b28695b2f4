"""`wigwag demo --robot ros2`: the embedded default drives a ROS 2 robot over DDS (loopback)."""

from __future__ import annotations

import json
import random
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

from wigwag.cli import demo
from wigwag.ros.messages import Twist
from wigwag.ros.network import loopback_config
from wigwag.ros.qos import QosProfile
from wigwag.ros.transport import DdsTransport


@pytest.fixture(autouse=True)
def loopback_dds(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    monkeypatch.setenv("CYCLONEDDS_URI", loopback_config())
    monkeypatch.setenv("ROS_DOMAIN_ID", str(random.randint(1, 200)))
    yield


def test_demo_with_the_ros2_robot_sends_its_velocities_as_twists_on_cmd_vel(tmp_path: Path) -> None:
    namespace = f"/demo_{uuid.uuid4().hex[:8]}"
    options = tmp_path / "robot.yaml"
    options.write_text(f"namespace: {namespace}\nbackend: dds\n", encoding="utf-8")
    with DdsTransport(namespace=namespace) as robot_side:
        # Deep enough to hold the whole demo: it is read once the demo has ended.
        cmd_vel = robot_side.subscription("cmd_vel", Twist, qos=QosProfile(depth=2000))
        assert demo(out=tmp_path / "demo", robot="ros2", robot_options=options) == 0
        received = cmd_vel.receive(timeout=2.0)
        while more := cmd_vel.receive(timeout=0.5):
            received += more
    lines = [json.loads(line) for line in (tmp_path / "demo" / "commands.jsonl").read_text().splitlines()]
    sent = [c for line in lines for c in line["commands"] if c["type"] in ("velocity", "stop")]
    assert len(sent) > 50  # the demo drives for seconds
    # Every velocity and stop the demo sent arrived as a Twist, in order, and closing the
    # robot added one more zero. (Cyclone may drop the very first sample to a new reader;
    # see wigwag.ros.transport.)
    expected = [(c.get("linear", 0.0), c.get("angular", 0.0)) for c in sent] + [(0.0, 0.0)]
    got = [(t.linear.x, t.angular.z) for t in received]
    if len(got) == len(expected) - 1:
        expected = expected[1:]
    assert [v for pair in got for v in pair] == pytest.approx([v for pair in expected for v in pair])
