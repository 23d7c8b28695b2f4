"""Latency each relay process adds between a ROS 2 publisher and subscriber, over DDS on lo.

Sends one message at a time (the next once the previous has come back) from this process
through a chain of relay processes and back to this process, for a ``geometry_msgs/Twist``
and a 33-point ``geometry_msgs/PoseArray`` (one MediaPipe Pose skeleton, as wigwag's
keypoint topic carries it), with reliable keep-last-10 QoS (ROS 2's default). Chains of one
and two plain relays give the added latency per hop (the difference of their medians: one
more network leg and one more process); a chain through the guard node
(``wigwag.ros.guard``) shows what its decisions add to a plain relay. Every figure is the
median and 95th percentile, in milliseconds, over ``--messages`` round trips after 20
warm-up ones. DDS stays on loopback (``loopback_config()``) on a random domain. Prints
JSON.

    .venv/bin/python benchmarks/bench_dds_hops.py [--messages 300] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import subprocess
import sys
import time
import uuid
from pathlib import Path
from typing import Any

from wigwag.ros import COMMANDS, loopback_config

WARMUP = 20
#: How long one round trip may take before it counts as lost.
LOST_AFTER_S = 1.0
KINDS = ("twist", "pose_array_33")

GUARD_CHILD = (
    "import json, sys; from wigwag.ros.guard import GuardOptions, guard_main; "
    "sys.exit(guard_main(GuardOptions(**json.loads(sys.argv[1]))))"
)


def message(kind: str, seq: int) -> Any:
    from wigwag.ros.messages import Header, Point, Pose, PoseArray, Time, Twist, Vector3

    if kind == "twist":
        return Twist(linear=Vector3(x=float(seq)), angular=Vector3(z=0.5))
    poses = [Pose(position=Point(x=0.01 * i, y=0.02 * i, z=-0.5)) for i in range(33)]
    return PoseArray(header=Header(stamp=Time(sec=seq), frame_id="camera"), poses=poses)


def sequence_number(kind: str, msg: Any) -> int:
    return int(msg.linear.x) if kind == "twist" else int(msg.header.stamp.sec)


def msg_type(kind: str) -> Any:
    from wigwag.ros.messages import PoseArray, Twist

    return Twist if kind == "twist" else PoseArray


def relay(kind: str, source: str, target: str) -> int:
    """Child mode: republish every message of ``source`` on ``target`` until stdin closes."""
    import threading

    from wigwag.ros.transport import DdsTransport

    done = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.read(), done.set()), daemon=True).start()
    deadline = time.monotonic() + 120.0
    with DdsTransport() as dds:
        sub = dds.subscription(source, msg_type(kind), qos=COMMANDS)
        pub = dds.publisher(target, msg_type(kind), qos=COMMANDS)
        while not done.is_set() and time.monotonic() < deadline:
            if sub.wait(timeout=0.05):
                for item in sub.take():
                    pub.publish(item)
    return 0


def chain(kind: str, hops: list[str], messages: int) -> dict[str, Any]:
    """Round trips through ``hops`` ("relay" or "guard") child processes."""
    from wigwag.ros.transport import DdsTransport

    base = f"/wigwag_bench_{uuid.uuid4().hex[:8]}"
    topics = [f"{base}/t{i}" for i in range(len(hops) + 1)]
    children: list[subprocess.Popen[str]] = []
    try:
        for i, hop in enumerate(hops):
            if hop == "guard":
                options = {"input": topics[i], "output": topics[i + 1], "watchdog": 5.0}
                args = [sys.executable, "-c", GUARD_CHILD, json.dumps(options)]
            else:
                args = [sys.executable, __file__, "--relay", kind, topics[i], topics[i + 1]]
            children.append(
                subprocess.Popen(args, stdin=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
            )
        with DdsTransport() as dds:
            pub = dds.publisher(topics[0], msg_type(kind), qos=COMMANDS)
            sub = dds.subscription(topics[-1], msg_type(kind), qos=COMMANDS)
            if not (pub.wait_for_subscribers(timeout=10.0) and sub.wait_for_publishers(timeout=10.0)):
                raise RuntimeError(f"the {'-'.join(hops)} chain did not connect within 10 s")
            latencies: list[float] = []
            lost = 0
            for seq in range(1, WARMUP + messages + 1):
                sent = time.perf_counter()
                pub.publish(message(kind, seq))
                arrived = None
                while arrived is None and time.perf_counter() - sent < LOST_AFTER_S:
                    for item in sub.receive(timeout=LOST_AFTER_S):
                        if sequence_number(kind, item) == seq:
                            arrived = time.perf_counter()
                if arrived is None:
                    lost += seq > WARMUP
                elif seq > WARMUP:
                    latencies.append((arrived - sent) * 1e3)
                time.sleep(0.002)
    finally:
        for child in children:
            if child.stdin is not None:
                child.stdin.close()
            if child.poll() is None:
                child.terminate()
            try:
                child.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                child.kill()
                child.wait()
    ordered = sorted(latencies)
    return {
        "hops": hops,
        "median_ms": round(statistics.median(ordered), 3) if ordered else None,
        "p95_ms": round(ordered[int(0.95 * (len(ordered) - 1))], 3) if ordered else None,
        "received": len(ordered),
        "lost": lost,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=300, help="round trips per chain (after warm-up)")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    parser.add_argument("--relay", nargs=3, metavar=("KIND", "IN", "OUT"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.relay:
        return relay(*args.relay)
    if args.messages < 1:
        parser.error("--messages must be at least 1")
    os.environ["CYCLONEDDS_URI"] = loopback_config()
    # The user's domain when set; else one picked at random, away from other runs on this host.
    os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 200)))
    results: dict[str, Any] = {
        "qos": "reliable, volatile, keep last 10",
        "network": "loopback only",
        "messages": args.messages,
        "cpus": os.cpu_count(),
    }
    for kind in KINDS:
        one = chain(kind, ["relay"], args.messages)
        two = chain(kind, ["relay", "relay"], args.messages)
        figures: dict[str, Any] = {"one_relay": one, "two_relays": two}
        if one["median_ms"] is not None and two["median_ms"] is not None:
            figures["added_per_hop_median_ms"] = round(two["median_ms"] - one["median_ms"], 3)
        if kind == "twist":
            figures["one_guard"] = chain(kind, ["guard"], args.messages)
        results[kind] = figures
    text = json.dumps(results, indent=2)
    print(text)
    if args.json:
        args.json.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
