"""`wigwag demo --robot ros2`: the embedded default drives a ROS 2 robot over DDS (loopback)."""

from __future__ import annotations

import json
import random
import re
import threading
import time
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

from wigwag.cli.run import demo
from wigwag.ros.messages import Twist
from wigwag.ros.network import loopback_config
from wigwag.ros.qos import QosProfile
from wigwag.ros.transport import DdsTransport

pytestmark = [pytest.mark.dds, pytest.mark.subprocess]


@pytest.fixture(autouse=True)
def loopback_dds(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    monkeypatch.setenv("CYCLONEDDS_URI", loopback_config())
    monkeypatch.setenv("ROS_DOMAIN_ID", str(random.randint(1, 200)))
    yield


def _zeros_as_one(twists: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """``twists`` with each run of zero Twists as one: the guard adds a zero when the demo
    falls silent after a stop, and says stop when it starts and ends."""
    kept: list[tuple[float, float]] = []
    for twist in twists:
        if twist != (0.0, 0.0) or not kept or kept[-1] != (0.0, 0.0):
            kept.append(twist)
    return kept


def test_demo_with_the_ros2_robot_sends_its_velocities_as_twists_on_cmd_vel_at_the_operators_pace(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    namespace = f"/demo_{uuid.uuid4().hex[:8]}"
    options = tmp_path / "robot.yaml"
    options.write_text(f"namespace: {namespace}\nbackend: dds\n", encoding="utf-8")
    arrivals: list[tuple[float, Twist]] = []
    done = threading.Event()
    with DdsTransport(namespace=namespace) as robot_side:
        cmd_vel = robot_side.subscription("cmd_vel", Twist, qos=QosProfile(depth=2000))

        def listen() -> None:
            while not done.is_set():
                arrivals.extend((time.monotonic(), t) for t in cmd_vel.receive(timeout=0.02))

        listener = threading.Thread(target=listen)
        listener.start()
        try:
            assert demo(out=tmp_path / "demo", robot="ros2", robot_options=options) == 0
            time.sleep(1.0)
        finally:
            done.set()
            listener.join()
    # It lists what it wrote, and only that: a ROS 2 robot draws no trajectory.
    out = capsys.readouterr().out
    listed = re.findall(r"[\w.]+\.(?:mp4|png|jsonl|json)\b", out[out.index("wrote ") :])
    assert sorted(listed) == sorted(p.name for p in (tmp_path / "demo").iterdir())
    assert "trajectory.png" not in listed
    lines = [json.loads(line) for line in (tmp_path / "demo" / "commands.jsonl").read_text().splitlines()]
    moves = [line["t"] for line in lines for c in line["commands"] if c.get("linear") or c.get("angular")]
    sent = [c for line in lines for c in line["commands"] if c["type"] in ("velocity", "stop")]
    assert len(sent) > 50  # the demo drives for seconds
    # Every velocity and stop the demo sent arrived as a Twist, in order, and the demo ended
    # on a zero. (Cyclone may drop the very first sample to a new reader; see
    # wigwag.ros.transport.)
    expected = _zeros_as_one([(c.get("linear", 0.0), c.get("angular", 0.0)) for c in sent] + [(0.0, 0.0)])
    got = _zeros_as_one([(t.linear.x, t.angular.z) for _, t in arrivals])
    if got and got[0] == (0.0, 0.0) and expected[0] != (0.0, 0.0):
        got = got[1:]  # the guard's first word
    if len(got) == len(expected) - 1:
        expected = expected[1:]
    assert [v for pair in got for v in pair] == pytest.approx([v for pair in expected for v in pair])
    # At the operator's pace: the moving Twists spread over (at least) the media time
    # between the first and the last, not squeezed into however fast frames were made.
    moving = [at for at, t in arrivals if (t.linear.x, t.angular.z) != (0.0, 0.0)]
    assert moving[-1] - moving[0] >= 0.95 * (moves[-1] - moves[0])
