"""Latency each hop of the split pipeline adds, measured on one machine over DDS on lo.

Runs the three nodes of :mod:`wigwag.nodes` as processes (``python -m
wigwag.nodes``: estimator ``--realtime``, so frames come at their own rate as from
a camera; recognizer; controller with a ``ros2`` robot publishing TwistStamped on
``cmd_vel``) while this process subscribes ``skeletons``, ``events``, ``commands`` and
``cmd_vel`` as extra readers and plays the robot. The nodes stamp their JSON messages with
``time.monotonic_ns()`` (one clock for every process of a machine): ``read_ns`` when the
estimator has the frame, ``sent_ns`` when a message is published, ``received_ns`` when a
node takes its input, ``execute_ns`` when the controller hands commands to the robot; the
robot's arrival is this process's clock when the TwistStamped (header stamp: the frame
time) is taken. Per frame:

- ``estimator``: ``skeletons.sent_ns - read_ns`` (the pose model, for a video);
- ``estimator_to_recognizer``: ``events.sent_ns - skeletons.sent_ns`` (DDS to the
  recognizer, ``transport``, plus tracking, recognition and filtering, ``stage``);
- ``recognizer_to_controller``: ``commands.execute_ns - events.sent_ns`` (DDS, JSON and
  the controller's step; frames with commands only);
- ``controller_to_robot``: arrival at the robot ``- commands.execute_ns`` (Ros2Robot and DDS);
- ``end_to_end``: arrival at the robot ``- read_ns``.

Each is reported as median and 95th percentile in ms, with the number of frames measured
and how many frames each reader missed. Cases: ``synthetic`` (the synthetic operator's
demo as an OpenPose JSON folder, 15 fps, pass-through estimator: many commands) and, when
``../shared/data`` has it, ``thumbs_up`` (195 frames at 25 fps through MediaPipe Pose;
marshalling gives it no motion, so only the first hop and the estimator are measured).
QoS are the nodes' defaults (best-effort skeletons) unless ``--reliable``. Prints JSON.

    .venv/bin/python benchmarks/bench_nodes.py [--frames 300 | --quick] [--reliable] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from wigwag.ros import SENSOR_DATA, QosProfile, loopback_config

ROOT = Path(__file__).resolve().parents[1]
VIDEO = ROOT.parent / "shared" / "data" / "media" / "videos" / "thumbs_up.mp4"
NODE = [sys.executable, "-m", "wigwag.nodes"]
START_TIMEOUT_S = 30.0


def synthetic_folder(folder: Path, frames: int) -> Path:
    """The synthetic operator's demo (MP_POSE33 → BODY_25 pixels) as OpenPose JSON files."""
    from wigwag.skeletons import BODY25, convert
    from wigwag.sources.synthetic import SyntheticOperator

    operator = SyntheticOperator()
    folder.mkdir(parents=True, exist_ok=True)
    for i, frame in enumerate(operator):
        if i >= frames:
            break
        people = []
        if frame.skeletons:
            pixels = convert(frame.skeletons[0], BODY25).points[:, :2] * (operator.width, operator.height)
            flat: list[float] = []
            for x, y in pixels:
                flat += [0.0, 0.0, 0.0] if np.isnan(x) or np.isnan(y) else [float(x), float(y), 0.8]
            people.append({"person_id": [-1], "pose_keypoints_2d": flat})
        (folder / f"demo_{i:012d}_keypoints.json").write_text(json.dumps({"people": people}))
    return folder


def figures(values_ns: list[int]) -> dict[str, Any]:
    if not values_ns:
        return {"median_ms": None, "p95_ms": None, "n": 0}
    ms = sorted(v / 1e6 for v in values_ns)
    return {
        "median_ms": round(statistics.median(ms), 3),
        "p95_ms": round(ms[int(0.95 * (len(ms) - 1))], 3),
        "n": len(ms),
    }


@contextmanager
def nodes(commands: list[list[str]]) -> Iterator[list[subprocess.Popen[bytes]]]:
    children = [
        subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for argv in commands
    ]
    try:
        yield children
    finally:
        for child in children:
            if child.poll() is None:
                child.send_signal(signal.SIGTERM)
        for child in children:
            try:
                child.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                child.kill()
                child.wait()


def play_robot(cmd_vel: Any, arrivals: list[tuple[int, Any]], done: threading.Event) -> None:
    """The robot: block on ``cmd_vel`` and note when each Twist is taken."""
    while not done.is_set():
        if cmd_vel.wait(timeout=0.05):
            taken = cmd_vel.take()
            now = time.monotonic_ns()
            arrivals += [(now, m) for m in taken]


def run_case(source: str, *, fps: float | None, frames: int | None, reliable: bool) -> dict[str, Any]:
    from wigwag.ros.messages import String, TwistStamped
    from wigwag.ros.transport import DdsTransport

    namespace, robot_namespace = f"/wigwag_bench_{uuid.uuid4().hex[:8]}", f"/robot_{uuid.uuid4().hex[:8]}"
    qos = ["--reliable"] if reliable else []
    pace = ["--fps", str(fps)] if fps is not None else []
    limit = ["--max-frames", str(frames)] if frames is not None else []
    stream = QosProfile(depth=5000, reliable=reliable)
    arrivals: dict[str, list[tuple[int, Any]]] = {
        "skeletons": [],
        "events": [],
        "commands": [],
        "cmd_vel": [],
    }
    with DdsTransport(namespace=namespace) as dds:
        subs = {
            "skeletons": dds.subscription("skeletons", String, qos=stream if reliable else SENSOR_DATA),
            "events": dds.subscription("events", String, qos=QosProfile(depth=5000)),
            "commands": dds.subscription("commands", String, qos=QosProfile(depth=5000)),
            "cmd_vel": dds.subscription(
                f"{robot_namespace}/cmd_vel", TwistStamped, qos=QosProfile(depth=5000)
            ),
        }
        controller = [
            *NODE, "controller", "--namespace", namespace, "--robot", "ros2", "--robot-namespace",
            robot_namespace, "--cmd-vel-topic", "cmd_vel", "--stamped", "--wait-robot", *qos,
        ]  # fmt: skip
        recognizer = [*NODE, "recognizer", "--namespace", namespace, "--wait-for", "controller", *qos]
        estimator = [
            *NODE, "estimator", "--source", source, "--namespace", namespace, "--realtime",
            "--wait-for", "recognizer", *pace, *limit, *qos,
        ]  # fmt: skip
        with nodes([controller, recognizer]) as (control, _):
            if not subs["cmd_vel"].wait_for_publishers(timeout=START_TIMEOUT_S):
                raise RuntimeError("the controller's robot never came up")
            done = threading.Event()
            robot = threading.Thread(target=play_robot, args=(subs["cmd_vel"], arrivals["cmd_vel"], done))
            robot.start()
            try:
                with nodes([estimator]):
                    deadline = time.monotonic() + 600.0
                    # Only the robot's arrival times count (the JSON carries the nodes' own
                    # stamps), so these readers are merely polled.
                    while control.poll() is None and time.monotonic() < deadline:
                        for name in ("skeletons", "events", "commands"):
                            arrivals[name] += [(0, m) for m in subs[name].take()]
                        time.sleep(0.005)
            finally:
                done.set()
                robot.join()
                if control.returncode != 0:
                    raise RuntimeError(f"the controller exited with {control.returncode}")
    return analyse(arrivals)


def analyse(arrivals: dict[str, list[tuple[int, Any]]]) -> dict[str, Any]:
    from wigwag.ros.codec import time_from_seconds

    def by_frame(name: str) -> dict[int, dict[str, Any]]:
        out: dict[int, dict[str, Any]] = {}
        for _, message in arrivals[name]:
            data = json.loads(message.data)
            if data.get("frame") is not None and "end" not in data:
                out.setdefault(int(data["frame"]), data)
        return out

    skeletons, events, commands = by_frame("skeletons"), by_frame("events"), by_frame("commands")
    robot: dict[tuple[int, int], int] = {}
    for arrived, twist in arrivals["cmd_vel"]:
        stamp = (twist.header.stamp.sec, twist.header.stamp.nanosec)
        robot.setdefault(stamp, arrived)

    def stamp_of(t: float) -> tuple[int, int]:
        time_stamp = time_from_seconds(t)
        return (time_stamp.sec, time_stamp.nanosec)

    hops: dict[str, list[int]] = {
        k: [] for k in ("estimator", "transport_1", "stage_1", "hop_1", "hop_2", "hop_3", "end_to_end")
    }
    for frame, skel in skeletons.items():
        hops["estimator"].append(skel["sent_ns"] - skel["read_ns"])
        event = events.get(frame)
        if event is None:
            continue
        hops["transport_1"].append(event["received_ns"] - skel["sent_ns"])
        hops["stage_1"].append(event["sent_ns"] - event["received_ns"])
        hops["hop_1"].append(event["sent_ns"] - skel["sent_ns"])
        command = commands.get(frame)
        if command is None:
            continue
        hops["hop_2"].append(command["execute_ns"] - event["sent_ns"])
        arrived = robot.get(stamp_of(command["t"]))
        if arrived is None:
            continue
        hops["hop_3"].append(arrived - command["execute_ns"])
        hops["end_to_end"].append(arrived - skel["read_ns"])
    frames = max([*skeletons, *events, -1]) + 1
    return {
        "frames": frames,
        "missed_by_the_bench": {"skeletons": frames - len(skeletons), "events": frames - len(events)},
        "frames_with_commands": len(commands),
        "twists_received": len(arrivals["cmd_vel"]),
        "estimator_ms": figures(hops["estimator"]),
        "estimator_to_recognizer_ms": {
            **figures(hops["hop_1"]),
            "transport": figures(hops["transport_1"]),
            "stage": figures(hops["stage_1"]),
        },
        "recognizer_to_controller_ms": figures(hops["hop_2"]),
        "controller_to_robot_ms": figures(hops["hop_3"]),
        "end_to_end_ms": figures(hops["end_to_end"]),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300, help="frames of the synthetic case (15 fps)")
    parser.add_argument("--reliable", action="store_true", help="the nodes' --reliable QoS")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    parser.add_argument("--quick", action="store_true", help="30 synthetic frames, no video: does it run?")
    args = parser.parse_args()
    if args.quick:
        args.frames = 30
    if args.frames < 1:
        parser.error("--frames must be at least 1")
    os.environ["CYCLONEDDS_URI"] = loopback_config()
    # The user's domain when set; else one picked at random, away from other runs on this host.
    os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 200)))
    results: dict[str, Any] = {
        "qos": "reliable, keep last 1000"
        if args.reliable
        else "skeletons best effort; events, commands reliable",
        "network": "loopback only",
        "cpus": os.cpu_count(),
        "clock": "time.monotonic_ns, one machine",
    }
    with tempfile.TemporaryDirectory() as tmp:
        folder = synthetic_folder(Path(tmp) / "synthetic", args.frames)
        results["synthetic"] = run_case(str(folder), fps=15.0, frames=args.frames, reliable=args.reliable)
    if args.quick:
        results["thumbs_up"] = "skipped: --quick"
    elif VIDEO.exists():
        results["thumbs_up"] = run_case(str(VIDEO), fps=None, frames=None, reliable=args.reliable)
    else:
        results["thumbs_up"] = f"skipped: {VIDEO} absent"
    text = json.dumps(results, indent=2)
    print(text)
    if args.json:
        args.json.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
