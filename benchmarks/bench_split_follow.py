"""What telling the split pipeline's estimator the operator costs, per frame, in microseconds.

On real skeletons: MultiPose (``max_people`` 2) over a composite of two real clips of
``thumbs_up.mp4`` (the one ``tests/nodes/test_split_follow.py`` makes: the operator small
and central, a bystander larger beside her), with the tracker's operator
(``OperatorTracker``, policy ``central``) after each frame. Then, over loopback DDS in this
process, interleaved frame by frame:

- ``tell``: the recognizer node's side with an estimator listening (encode, publish);
- ``tell_unheard``: the same with nobody listening (MediaPipe Pose, Hands, keypoints: the
  estimator node does not subscribe), which is a matched-readers check and no message;
- ``apply``: the estimator node's side, the frame kept and one new message taken, decoded,
  carried to the newest frame and handed to MultiPose;

against MultiPose's own ``estimate`` per frame (the same frames, timed once each). Prints
JSON (medians and 95th percentiles in microseconds, the message's bytes, the load average).

    .venv/bin/python benchmarks/bench_split_follow.py [--repeats 20] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
import uuid
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ for the composite

from wigwag.ros import loopback_config


def _percentiles(values: list[float]) -> dict[str, float]:
    ordered = sorted(values)
    return {
        "p50_us": round(statistics.median(ordered), 1),
        "p95_us": round(ordered[int(0.95 * (len(ordered) - 1))], 1),
    }


def _real_frames(scene: Path) -> tuple[list[Any], list[Any], list[float]]:
    """MultiPose's skeletons per frame, the tracker's operator after each, and estimate's
    wall time per frame (seconds)."""
    from wigwag.estimators.follow import follow_operator
    from wigwag.estimators.multi_pose import MultiPose
    from wigwag.sources import open_source
    from wigwag.tracking import OperatorTracker

    estimator, tracker = MultiPose(max_people=2), OperatorTracker(policy="central")
    frames, operators, times = [], [], []
    with open_source(str(scene)) as source:
        for frame in source:
            start = time.perf_counter()
            skeletons = estimator.estimate(frame)
            times.append(time.perf_counter() - start)
            operator = tracker.update(skeletons, frame.t)
            follow_operator(estimator, operator)
            frames.append(skeletons)
            operators.append(operator)
    return frames, operators, times[1:]  # the first frame looks everywhere: not a frame's cost


class _Following:
    """Stands for MultiPose's ``follow`` alone, so ``apply`` is timed without a model run."""

    def follow(self, operator: Any) -> None:
        self.operator = operator


def _time_both_ends(frames: list[Any], operators: list[Any], repeats: int) -> dict[str, list[float]]:
    from wigwag.nodes.follow import OperatorListener, OperatorTeller
    from wigwag.ros.transport import DdsTransport

    timed: dict[str, list[float]] = {"tell": [], "tell_unheard": [], "apply": []}
    with (
        DdsTransport(namespace=f"/bench_{uuid.uuid4().hex[:8]}") as dds,
        DdsTransport(namespace=f"/bench_{uuid.uuid4().hex[:8]}") as alone,
    ):
        listener = OperatorListener(dds, _Following())
        teller, unheard = OperatorTeller(dds), OperatorTeller(alone)
        deadline = time.monotonic() + 10
        while not teller.tell(0, 0.0, None):
            assert time.monotonic() < deadline, "the listener never matched"
            time.sleep(0.01)
        index = 0
        for _ in range(repeats):
            for skeletons, operator in zip(frames, operators, strict=True):
                index += 1
                start = time.perf_counter()
                unheard.tell(index, 0.0, operator)
                timed["tell_unheard"].append(time.perf_counter() - start)
                start = time.perf_counter()
                teller.tell(index, 0.0, operator)
                timed["tell"].append(time.perf_counter() - start)
                time.sleep(0.002)  # delivered, as it is a frame later in the nodes
                start = time.perf_counter()
                listener.saw(index, skeletons)
                listener.apply()
                timed["apply"].append(time.perf_counter() - start)
    return timed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20, help="passes over the clip's frames")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    args = parser.parse_args(argv)
    os.environ.setdefault("CYCLONEDDS_URI", loopback_config())
    from tests.nodes.test_split_follow import _composite

    from wigwag.codec.jsonl import encode
    from wigwag.codec.operator_topic import operator_message

    with tempfile.TemporaryDirectory() as folder:
        frames, operators, estimate_s = _real_frames(_composite(Path(folder) / "scene.mp4"))
    timed = _time_both_ends(frames, operators, args.repeats)
    sizes = [len(encode(operator_message(0, 0.0, op))) for op in operators if op is not None]
    figures = {
        "frames": len(frames),
        "operator_frames": len(sizes),
        "message_bytes_median": statistics.median(sizes),
        "estimate_p50_us": round(statistics.median(estimate_s) * 1e6, 1),
        **{name: _percentiles([v * 1e6 for v in values]) for name, values in timed.items()},
        "load_average": [round(v, 2) for v in os.getloadavg()],
    }
    text = json.dumps(figures, indent=2)
    print(text)
    if args.json is not None:
        args.json.write_text(text + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
