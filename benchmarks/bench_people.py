"""What each extra person costs with ``--max-people``: the estimator's time per frame for 1 to 6
people in view, against today's one-person MediaPipe Pose on the same footage.

Two kinds of footage, each run through the estimator frame by frame in order (a video, so
tracked), timing ``estimate`` alone (the tracker, recognizer and filter add about 0.3 ms to
every configuration alike):

- **synthetic tiling** (exact counts): the one boy of the COCO photo ``000000000474``
  (real, unseen) in N of the six cells of a 3x2 grid (999x1000 pixels, the other cells
  black), the same image every frame, for N = 1..6. The baseline is MediaPipe Pose
  (``max_people`` 1, the Solutions graph) on the grid with one cell filled. MultiPose runs
  with its defaults (the first person every frame, the others every ``others_every``
  frames, the detector every 10 frames on one view), with ``others_every`` 2 and with 1
  (everyone every frame);
- **real**: ``street_multi_person.avi`` (1280x720, 205 frames, unseen), MediaPipe Pose against
  MultiPose with ``max_people`` 6; each frame's time is grouped by how many people it found.

The configurations are interleaved (``--repeats`` rounds of each), so load on the machine
falls on all alike; each figure is the median and mean milliseconds per frame over every
timed frame (the first 30 of each run left out: the detector finding everyone), and the mean's ratio
to the baseline's, beside issue 27's goal (<= 1.6x with 3 people in view). Prints JSON (also
to ``--json``) with the load average. ``--quick``: N in 1 and 3, 15 timed frames, one round.

    .venv/bin/python benchmarks/bench_people.py [--quick] [--repeats 3] [--json out.json]
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import statistics
import sys
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from wigwag.estimators import Estimator, MediaPipePose, MultiPose
from wigwag.types import Frame

VIDEOS = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "media" / "videos"
GOAL_RATIO = 1.6
SKIP = 30
PHOTO = VIDEOS.parent / "coco_people" / "COCO_val2014_000000000474.jpg"
GRID = (2, 3)  # rows, columns


def read_frames(path: Path, count: int) -> list[np.ndarray]:
    capture = cv2.VideoCapture(str(path))
    frames = []
    while len(frames) < count:
        ok, image = capture.read()
        if not ok:
            break
        frames.append(image)
    capture.release()
    return frames


def time_run(make: Callable[[], Estimator], images: list[np.ndarray]) -> tuple[list[float], list[int]]:
    """Milliseconds per frame and people found per frame, after the first SKIP frames."""
    estimator = make()
    times, found = [], []
    try:
        for index, image in enumerate(images):
            frame = Frame(t=index / 30, index=index, image=image, source="bench")
            started = time.perf_counter()
            people = estimator.estimate(frame)
            elapsed = (time.perf_counter() - started) * 1000
            if index >= SKIP:
                times.append(elapsed)
                found.append(len(people))
    finally:
        estimator.close()
    return times, found


def summary(times: list[float], baseline_mean: float | None = None) -> dict[str, Any]:
    mean = statistics.fmean(times)
    row: dict[str, Any] = {
        "frames": len(times),
        "median_ms": round(statistics.median(times), 2),
        "mean_ms": round(mean, 2),
    }
    if baseline_mean:
        row["mean_ratio"] = round(mean / baseline_mean, 2)
    return row


def grid(person: np.ndarray, count: int) -> np.ndarray:
    """``count`` copies of ``person`` in the first cells of a GRID of its size, others black."""
    rows, cols = GRID
    height, width = person.shape[:2]
    canvas = np.zeros((rows * height, cols * width, 3), np.uint8)
    for cell in range(count):
        row, col = divmod(cell, cols)
        canvas[row * height : (row + 1) * height, col * width : (col + 1) * width] = person
    return canvas


def tiling_curve(counts: list[int], frames: int, repeats: int, others: tuple[int, ...]) -> dict[str, Any]:
    """The synthetic tiling: baseline and each N, interleaved."""
    person = cv2.imread(str(PHOTO))
    configs: dict[str, tuple[Callable[[], Estimator], list[np.ndarray]]] = {
        "baseline": (MediaPipePose, [grid(person, 1)] * frames)
    }
    for n in counts:
        for every in others:
            make = functools.partial(MultiPose, max_people=max(n, 2), others_every=every)
            configs[f"{n}_people_others_every_{every}"] = (make, [grid(person, n)] * frames)
    times: dict[str, list[float]] = defaultdict(list)
    found: dict[str, list[int]] = defaultdict(list)
    for _ in range(repeats):
        for name, (make_one, images) in configs.items():
            run_times, run_found = time_run(make_one, images)
            times[name] += run_times
            found[name] += run_found
    base = statistics.fmean(times["baseline"])
    rows: dict[str, Any] = {"baseline_mediapipe_pose_1_person": summary(times["baseline"])}
    for name in configs:
        if name != "baseline":
            rows[name] = {
                **summary(times[name], base),
                "people_found_mean": round(statistics.fmean(found[name]), 2),
            }
    return rows


def street(frames: int, repeats: int) -> dict[str, Any]:
    """The real street video: MediaPipe Pose against MultiPose, by people found."""
    images = read_frames(VIDEOS / "street_multi_person.avi", frames)
    base_times: list[float] = []
    by_people: dict[int, list[float]] = defaultdict(list)
    for _ in range(repeats):
        base_times += time_run(MediaPipePose, images)[0]
        run_times, run_found = time_run(lambda: MultiPose(max_people=6), images)
        for elapsed, people in zip(run_times, run_found, strict=True):
            by_people[people].append(elapsed)
    base = statistics.fmean(base_times)
    return {
        "baseline_mediapipe_pose": summary(base_times),
        "multipose_by_people_found": {str(k): summary(v, base) for k, v in sorted(by_people.items())},
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="N in 1 and 3, 15 timed frames, one round")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved rounds of every configuration")
    parser.add_argument("--json", type=Path, help="also write the result here")
    args = parser.parse_args(argv)
    if not (VIDEOS.is_dir() and PHOTO.is_file()):
        print(json.dumps({"skipped": f"no shared data at {VIDEOS}"}))
        return 0
    counts, frames, repeats = (
        ([1, 3], SKIP + 15, 1) if args.quick else ([1, 2, 3, 4, 5, 6], SKIP + 60, args.repeats)
    )
    others = (2,) if args.quick else (1, 2, 3)
    result: dict[str, Any] = {
        "load_average_before": [round(x, 2) for x in os.getloadavg()],
        "synthetic_tiling": tiling_curve(counts, frames, repeats, others),
        "real_street_video": street(frames if args.quick else 205, repeats),
        "goal": f"<= {GOAL_RATIO}x the one-person estimator's mean frame time with 3 people in view",
        "load_average_after": [round(x, 2) for x in os.getloadavg()],
    }
    three = result["synthetic_tiling"].get("3_people_others_every_2")
    if three is not None:
        result["goal_met_with_3_people"] = three["mean_ratio"] <= GOAL_RATIO
    text = json.dumps(result, indent=2)
    print(text)
    if args.json is not None:
        args.json.write_text(text + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
