"""Latency each relay process adds between a ROS 2 publisher and subscriber, over DDS on lo.

Sends one message at a time (the next once the previous has come back) from this process
through a chain of relay processes and back to this process, for a ``geometry_msgs/Twist``
and a 33-point ``geometry_msgs/PoseArray`` (one MediaPipe Pose skeleton, as wigwag's
keypoint topic carries it), with reliable keep-last-10 QoS (ROS 2's default). Chains of one
and two plain relays give the added latency per hop: one more network leg and one more
process. The chains are open at once and take a message each in turn, so the added latency
is the median of the rounds' differences, both taken in the same moments (two chains run
one after the other met different loads: the difference of their medians moved by
milliseconds). A chain through the guard node (``wigwag.nodes.guard``) shows what its
decisions add to a plain relay. Every figure is the
minimum, median and 95th percentile, in milliseconds, over ``--messages`` round trips after 20
warm-up ones. DDS stays on loopback (``loopback_config()``) on a random domain (or
``ROS_DOMAIN_ID``). Prints JSON.

The PoseArray goes through wigwag's fast CDR (``wigwag.ros.pose_cdr``); the
``pose_array_33_generic`` chains send the same message through a copy of the type without
it (Cyclone's generic Python serialiser), for a before/after under the same load, and
``cdr_us`` times each serialiser in this process (median microseconds per message).
``--quick`` runs 60 round trips per chain and skips the guard: a few seconds.

    .venv/bin/python benchmarks/bench_dds_hops.py [--messages 300 | --quick] [--json out.json]
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import json
import os
import random
import statistics
import subprocess
import sys
import time
import timeit
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from wigwag.ros import COMMANDS, loopback_config

WARMUP = 20
#: How long one round trip may take before it counts as lost.
LOST_AFTER_S = 1.0
KINDS = ("twist", "pose_array_33", "pose_array_33_generic")
QUICK_MESSAGES = 60

GUARD_CHILD = (
    "import json, sys; from wigwag.nodes.guard import guard_main; from wigwag.spec import PipelineSpec; "
    "sys.exit(guard_main(PipelineSpec.of(**json.loads(sys.argv[1]))))"
)


@functools.cache
def _generic_pose_array() -> Any:
    """PoseArray under the same DDS type name, without the fast CDR: what Cyclone's Python
    serialiser does for any struct."""
    from cyclonedds.idl import make_idl_struct
    from cyclonedds.idl.types import sequence

    from wigwag.ros.messages import Header, Pose, PoseArray

    return make_idl_struct(
        "GenericPoseArray", PoseArray.__idl_typename__, {"header": Header, "poses": sequence[Pose]}
    )


def message(kind: str, seq: int) -> Any:
    from wigwag.ros.messages import Header, Point, Pose, Time, Twist, Vector3

    if kind == "twist":
        return Twist(linear=Vector3(x=float(seq)), angular=Vector3(z=0.5))
    poses = [Pose(position=Point(x=0.01 * i, y=0.02 * i, z=-0.5)) for i in range(33)]
    return msg_type(kind)(header=Header(stamp=Time(sec=seq), frame_id="camera"), poses=poses)


def sequence_number(kind: str, msg: Any) -> int:
    return int(msg.linear.x) if kind == "twist" else int(msg.header.stamp.sec)


def msg_type(kind: str) -> Any:
    from wigwag.ros.messages import PoseArray, Twist

    if kind == "pose_array_33_generic":
        return _generic_pose_array()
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


@contextlib.contextmanager
def open_chain(dds: Any, kind: str, hops: list[str]) -> Iterator[Callable[[int], float | None]]:
    """Start ``hops`` ("relay" or "guard") child processes in a chain from this process back
    to it; yields a function that sends message ``seq`` and gives its round trip in ms
    (None: lost)."""
    base = f"/wigwag_bench_{uuid.uuid4().hex[:8]}"
    topics = [f"{base}/t{i}" for i in range(len(hops) + 1)]
    children: list[subprocess.Popen[str]] = []
    try:
        for i, hop in enumerate(hops):
            if hop == "guard":
                options = {"guard_input": topics[i], "guard_output": topics[i + 1], "guard_watchdog": 5.0}
                args = [sys.executable, "-c", GUARD_CHILD, json.dumps(options)]
            else:
                args = [sys.executable, __file__, "--relay", kind, topics[i], topics[i + 1]]
            children.append(
                subprocess.Popen(args, stdin=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
            )
        pub = dds.publisher(topics[0], msg_type(kind), qos=COMMANDS)
        sub = dds.subscription(topics[-1], msg_type(kind), qos=COMMANDS)
        if not (pub.wait_for_subscribers(timeout=10.0) and sub.wait_for_publishers(timeout=10.0)):
            raise RuntimeError(f"the {'-'.join(hops)} chain did not connect within 10 s")

        def round_trip(seq: int) -> float | None:
            sent = time.perf_counter()
            pub.publish(message(kind, seq))
            while time.perf_counter() - sent < LOST_AFTER_S:
                for item in sub.receive(timeout=LOST_AFTER_S):
                    if sequence_number(kind, item) == seq:
                        return (time.perf_counter() - sent) * 1e3
            return None

        yield round_trip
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


def _stats(hops: list[str], latencies: list[float], lost: int) -> dict[str, Any]:
    ordered = sorted(latencies)
    return {
        "hops": hops,
        "min_ms": round(ordered[0], 3) if ordered else None,
        "median_ms": round(statistics.median(ordered), 3) if ordered else None,
        "p95_ms": round(ordered[int(0.95 * (len(ordered) - 1))], 3) if ordered else None,
        "received": len(ordered),
        "lost": lost,
    }


def chains(kind: str, named: dict[str, list[str]], messages: int) -> dict[str, Any]:
    """Round trips through each chain of ``named``, all open at once and taken in turn (one
    message through each, the order turning every round), so that whatever else loads the
    machine meets every chain alike. Also the per-round differences of each chain from the
    first, whose median is steadier than the difference of two medians."""
    from wigwag.ros.transport import DdsTransport

    names = list(named)
    # Each chain's round trip of each counted round (None: lost), rounds in step.
    rounds: dict[str, list[float | None]] = {name: [] for name in names}
    with DdsTransport() as dds, contextlib.ExitStack() as stack:
        trips = {name: stack.enter_context(open_chain(dds, kind, named[name])) for name in names}
        for seq in range(1, WARMUP + messages + 1):
            for name in names if seq % 2 else names[::-1]:
                took = trips[name](seq)
                if seq > WARMUP:
                    rounds[name].append(took)
                time.sleep(0.002)
    figures: dict[str, Any] = {
        name: _stats(named[name], [ms for ms in rounds[name] if ms is not None], rounds[name].count(None))
        for name in names
    }
    for name in names[1:]:
        pairs = zip(rounds[names[0]], rounds[name], strict=True)
        diffs = [b - a for a, b in pairs if a is not None and b is not None]
        figures[f"{name}_minus_{names[0]}_median_ms"] = round(statistics.median(diffs), 3) if diffs else None
    return figures


def cdr_us() -> dict[str, dict[str, float]]:
    """Median microseconds to serialise and to deserialise one PoseArray of 33 and 21 poses,
    fast and generic, in this process."""
    from wigwag.ros.messages import Header, Point, Pose, PoseArray, Time

    figures: dict[str, dict[str, float]] = {}
    for n in (33, 21):
        poses = [Pose(position=Point(x=0.01 * i, y=0.02 * i, z=-0.5)) for i in range(n)]
        fields = {"header": Header(stamp=Time(sec=1), frame_id="camera"), "poses": poses}
        for name, cls in (("fast", PoseArray), ("generic", _generic_pose_array())):
            msg = cls(**fields)
            wire = msg.serialize()

            def per_call(call: Any) -> float:
                return round(statistics.median(timeit.repeat(call, number=50, repeat=7)) / 50 * 1e6, 1)

            figures[f"{n}_{name}"] = {
                "serialize": per_call(msg.serialize),
                "deserialize": per_call(lambda c=cls, w=wire: c.deserialize(w)),
            }
    return figures


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=300, help="round trips per chain (after warm-up)")
    parser.add_argument(
        "--quick", action="store_true", help=f"{QUICK_MESSAGES} round trips per chain, no guard chain"
    )
    parser.add_argument("--json", type=Path, help="also write the figures here")
    parser.add_argument("--relay", nargs=3, metavar=("KIND", "IN", "OUT"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.relay:
        return relay(*args.relay)
    if args.messages < 1:
        parser.error("--messages must be at least 1")
    if args.quick:
        args.messages = QUICK_MESSAGES
    os.environ["CYCLONEDDS_URI"] = loopback_config()
    # The user's domain when set; else one picked at random, away from other runs on this host.
    os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 200)))
    results: dict[str, Any] = {
        "qos": "reliable, volatile, keep last 10",
        "network": "loopback only",
        "messages": args.messages,
        "cpus": os.cpu_count(),
        "load_1min_before": round(os.getloadavg()[0], 2),
        "cdr_us": cdr_us(),
    }
    for kind in KINDS:
        named = {"one_relay": ["relay"], "two_relays": ["relay", "relay"]}
        if kind == "twist" and not args.quick:
            named["one_guard"] = ["guard"]
        figures = chains(kind, named, args.messages)
        one, two = figures["one_relay"], figures["two_relays"]
        # The median of the per-round differences: both chains ran in the same moments.
        figures["added_per_hop_median_ms"] = figures.pop("two_relays_minus_one_relay_median_ms")
        if one["min_ms"] is not None and two["min_ms"] is not None:
            # The fastest round trips are the ones no other process delayed.
            figures["added_per_hop_min_ms"] = round(two["min_ms"] - one["min_ms"], 3)
        results[kind] = figures
    results["load_1min_after"] = round(os.getloadavg()[0], 2)
    text = json.dumps(results, indent=2)
    print(text)
    if args.json:
        args.json.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
