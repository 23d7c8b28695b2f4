"""What each extra person costs with ``--max-people``: the estimator's time per frame for 1 to 6
people in view, against today's one-person MediaPipe Pose on the same footage.

Two kinds of footage, each run through the estimator frame by frame in order (a video, so
tracked), timing ``estimate`` alone (the tracker, recognizer and filter add about 0.3 ms to
every configuration alike):

- **synthetic tiling** (exact counts): the one boy of the COCO photo ``000000000474``
  (333x500, real, unseen) N times side by side (N x 333 wide), the same image every
  frame, for N = 1..6. The baseline is MediaPipe Pose (``max_people`` 1, the Solutions
  graph) on the photo alone. MultiPose runs with its defaults (the first person every
  frame, the others sharing a third of a landmark run a frame; the detector every 10
  frames on one view, and every second frame on the next tile in turn unless the tile
  shows nothing new); as before this work (``before``: every tile in its turn, the others
  sharing half a run); without the tile scan (``scan=()``); with each other person every
  second frame; and with everyone every frame. ``people_found_mean`` says how many it found;
- **real**: ``street_multi_person.avi`` (1280x720, 205 frames, unseen), MediaPipe Pose against
  MultiPose with ``max_people`` 16, its defaults and ``before``; each frame's time is
  grouped by how many people it found.

Every configuration runs in lockstep with the others: each frame is given to every
estimator in turn (the order rotating), so load on the shared machine falls on all alike
(``--repeats`` rounds). Each figure is the median and mean wall milliseconds per frame and
the mean CPU milliseconds (of all the process's threads: steadier than wall time on a
loaded machine) over every timed frame (the first 30 of each run left out), the means'
ratios to the baseline's beside issue 27's goal (<= 1.6x with 3 people in view), and for
MultiPose the landmark-model and detector runs a frame (counted, so free of the load).
Prints JSON (also to ``--json``) with the load average. ``--quick``: N in 1 and 3, 15 timed
frames, one round.

    .venv/bin/python benchmarks/bench_people.py [--quick] [--repeats 3] [--json out.json]
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import itertools
import json
import math
import os
import statistics
import sys
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from wigwag.estimators import Estimator, MediaPipePose, MultiPose, people_scan
from wigwag.sources import open_source
from wigwag.types import Frame

VIDEOS = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "media" / "videos"
GOAL_RATIO = 1.6
#: People MultiPose may find in the street video (frames hold 9-15).
STREET_PEOPLE = 16
SKIP = 30
#: MultiPose's defaults; as before this work (every tile in its turn, the others sharing half a
#: landmark run a frame); without the tile scan; each other person every second frame; and
#: everyone every frame.
VARIANTS: dict[str, dict[str, Any]] = {
    "default": {},
    "before": {"others_budget": 0.5, "every_tile": True},
    "no_tile_scan": {"scan": ()},
    "others_every_2": {"others_budget": 100.0},
    "everyone_every_frame": {"others_every": 1, "others_budget": 100.0},
}
PHOTO = VIDEOS.parent / "coco_people" / "COCO_val2014_000000000474.jpg"


def read_frames(path: Path, count: int) -> list[np.ndarray]:
    """The first ``count`` images of a video, read as ``wigwag run`` reads it."""
    with open_source(str(path)) as source:
        frames = itertools.islice(iter(source.read, None), count)
        return [frame.image for frame in frames if frame.image is not None]


@dataclass
class Timed:
    """Per timed frame: wall and CPU milliseconds (all of this process's threads) and people found."""

    wall: list[float] = field(default_factory=list)
    cpu: list[float] = field(default_factory=list)
    found: list[int] = field(default_factory=list)
    landmark_runs: list[int] = field(default_factory=list)
    detector_runs: list[int] = field(default_factory=list)

    def add(self, other: Timed) -> None:
        self.wall += other.wall
        self.cpu += other.cpu
        self.found += other.found
        self.landmark_runs += other.landmark_runs
        self.detector_runs += other.detector_runs

    def summary(self, baseline: Timed | None = None) -> dict[str, Any]:
        row: dict[str, Any] = {
            "frames": len(self.wall),
            "wall_median_ms": round(statistics.median(self.wall), 2),
            "wall_mean_ms": round(statistics.fmean(self.wall), 2),
            "cpu_mean_ms": round(statistics.fmean(self.cpu), 2),
            "people_found_mean": round(statistics.fmean(self.found), 2),
        }
        if self.landmark_runs:
            row["landmark_runs_a_frame"] = round(statistics.fmean(self.landmark_runs), 3)
            row["detector_runs_a_frame"] = round(statistics.fmean(self.detector_runs), 3)
        if baseline is not None:
            row["wall_mean_ratio"] = round(statistics.fmean(self.wall) / statistics.fmean(baseline.wall), 2)
            row["cpu_mean_ratio"] = round(statistics.fmean(self.cpu) / statistics.fmean(baseline.cpu), 2)
        return row


@contextlib.contextmanager
def every_tile(on: bool) -> Iterator[None]:
    """With ``on``, MultiPose's tile sweep skips no turn (as before this work): no tile is
    unchanged or inside a tracked person."""
    saved = people_scan.CHANGED_SHARE, people_scan.COVERED
    if on:
        people_scan.CHANGED_SHARE, people_scan.COVERED = -1.0, math.inf
    try:
        yield
    finally:
        people_scan.CHANGED_SHARE, people_scan.COVERED = saved


class Counted:
    """An estimator, its ``estimate`` timed and, for MultiPose, its model runs counted."""

    def __init__(self, make: Callable[[], Estimator], *, every: bool = False) -> None:
        self.estimator, self.every, self.timed = make(), every, Timed()
        self.runs = {"landmarks": 0, "_detect_in": 0}
        if isinstance(self.estimator, MultiPose):
            for name in self.runs:
                setattr(self.estimator, name, self._counting(name, getattr(self.estimator, name)))

    def _counting(self, name: str, method: Callable[..., Any]) -> Callable[..., Any]:
        def counted(*args: Any) -> Any:
            self.runs[name] += 1
            return method(*args)

        return counted

    def step(self, index: int, image: np.ndarray) -> None:
        frame = Frame(t=index / 30, index=index, image=image, source="bench")
        before = dict(self.runs)
        with every_tile(self.every):
            wall, cpu = time.perf_counter(), time.process_time()
            people = self.estimator.estimate(frame)
            cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
        if index >= SKIP:
            self.timed.add(Timed([wall * 1000], [cpu * 1000], [len(people)]))
            if isinstance(self.estimator, MultiPose):
                self.timed.landmark_runs.append(self.runs["landmarks"] - before["landmarks"])
                self.timed.detector_runs.append(self.runs["_detect_in"] - before["_detect_in"])


def lockstep(configs: dict[str, tuple[Callable[[], Estimator], list[np.ndarray], bool]]) -> dict[str, Timed]:
    """Every configuration (its estimator, frames, and whether every tile is looked at) run
    frame by frame in lockstep, each frame given to each in turn, the order rotating."""
    runs = {name: Counted(make, every=every) for name, (make, _, every) in configs.items()}
    names = list(runs)
    try:
        for index in range(max(len(images) for _, images, _ in configs.values())):
            shift = index % len(names)
            for name in names[shift:] + names[:shift]:
                images = configs[name][1]
                if index < len(images):
                    runs[name].step(index, images[index])
    finally:
        for run in runs.values():
            run.estimator.close()
    return {name: run.timed for name, run in runs.items()}


def multipose(max_people: int, options: dict[str, Any]) -> tuple[Callable[[], Estimator], bool]:
    """A MultiPose factory for a variant's ``options``, and whether it looks at every tile."""
    options = dict(options)
    every = bool(options.pop("every_tile", False))
    return functools.partial(MultiPose, max_people=max_people, **options), every


def row_of(person: np.ndarray, count: int) -> np.ndarray:
    """``count`` copies of ``person`` side by side."""
    return np.ascontiguousarray(np.hstack([person] * count))


def tiling_curve(
    counts: list[int], frames: int, repeats: int, variants: dict[str, dict[str, Any]]
) -> dict[str, Any]:
    """The synthetic tiling: baseline and each N, in lockstep."""
    person = cv2.imread(str(PHOTO))
    configs: dict[str, tuple[Callable[[], Estimator], list[np.ndarray], bool]] = {
        "baseline": (MediaPipePose, [row_of(person, 1)] * frames, False)
    }
    for n in counts:
        for name, options in variants.items():
            make, every = multipose(max(n, 2), options)
            configs[f"{n}_people_{name}"] = (make, [row_of(person, n)] * frames, every)
    timed: dict[str, Timed] = defaultdict(Timed)
    for _ in range(repeats):
        for name, run in lockstep(configs).items():
            timed[name].add(run)
    base = timed["baseline"]
    rows: dict[str, Any] = {"baseline_mediapipe_pose_1_person": base.summary()}
    rows.update({name: timed[name].summary(base) for name in configs if name != "baseline"})
    return rows


def street(frames: int, repeats: int) -> dict[str, Any]:
    """The real street video: MediaPipe Pose against MultiPose (default and before), by
    people found."""
    images = read_frames(VIDEOS / "street_multi_person.avi", frames)
    configs: dict[str, tuple[Callable[[], Estimator], list[np.ndarray], bool]] = {
        "baseline": (MediaPipePose, images, False)
    }
    for name in ("default", "before"):
        make, every = multipose(STREET_PEOPLE, VARIANTS[name])
        configs[name] = (make, images, every)
    base = Timed()
    by_people: dict[str, dict[int, Timed]] = {"default": defaultdict(Timed), "before": defaultdict(Timed)}
    for _ in range(repeats):
        runs = lockstep(configs)
        base.add(runs["baseline"])
        for name, grouped in by_people.items():
            run = runs[name]
            for row in zip(run.wall, run.cpu, run.found, run.landmark_runs, run.detector_runs, strict=True):
                grouped[row[2]].add(Timed(*([value] for value in row)))
    result: dict[str, Any] = {"baseline_mediapipe_pose": base.summary()}
    for name, grouped in by_people.items():
        every = Timed()
        for timed in grouped.values():
            every.add(timed)
        result[f"multipose_{name}_all_frames"] = every.summary(base)
        result[f"multipose_{name}_by_people_found"] = {
            str(k): v.summary(base) for k, v in sorted(grouped.items())
        }
    return result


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
    variants = {"default": {}} if args.quick else VARIANTS
    result: dict[str, Any] = {
        "load_average_before": [round(x, 2) for x in os.getloadavg()],
        "synthetic_tiling": tiling_curve(counts, frames, repeats, variants),
        "real_street_video": street(frames if args.quick else 205, repeats),
        "goal": f"<= {GOAL_RATIO}x the one-person estimator's mean frame time with 3 people in view",
        "load_average_after": [round(x, 2) for x in os.getloadavg()],
    }
    three = result["synthetic_tiling"].get("3_people_default")
    if three is not None:
        result["goal_met_with_3_people"] = {
            "wall": three["wall_mean_ratio"] <= GOAL_RATIO,
            "cpu": three["cpu_mean_ratio"] <= GOAL_RATIO,
        }
    text = json.dumps(result, indent=2)
    print(text)
    if args.json is not None:
        args.json.write_text(text + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
