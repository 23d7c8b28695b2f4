"""Soak: memory of a long ``wigwag run`` on OpenPose input, which must stay flat.

A real marshaller's poses (BodyPose_Dataset rows: rest, forward, left, rest, right-turn
shapes, 30 s at 30 fps) are written as an OpenPose ``--write_json`` folder and played over
and over, re-read from disk every lap, with times running on, for ``--minutes`` of input
(60 by default: 108,000 frames). The pipeline is the one ``wigwag run --source folder
--log run.jsonl`` builds (marshalling gestures, simulator robot), optionally with
``--record`` (a bag). The resident set size is sampled once a minute of input.

Reported: RSS after the warm-up (the first 10 % of the run, at least one minute) and at
the end, their ratio, the growth per frame, and the events and commands, so the run is
known to have driven the robot. ``--plot`` draws RSS against input time. Exits 1 when
the end is more than 5 % above the warm-up figure; 0 with "skipped" when the real data is
absent (``--synthetic`` uses the synthetic operator instead).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import psutil

from wigwag.app import build_pipeline
from wigwag.sources import Source, SourceBase, open_source
from wigwag.sources.datasets import read_body_pose_csv
from wigwag.sources.synthetic import SyntheticOperator
from wigwag.types import Frame

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
BODY_POSES = DATA / "body_poses" / "body25_poses" / "BodyPose_Dataset.csv"
FPS = 30.0
#: The performance of one lap: dataset class and seconds held.
SCRIPT = (
    ("Stand", 4.0),
    ("Traffic_AllStop", 6.0),  # forward
    ("Stand", 3.0),
    ("Traffic_BackFrontStop", 5.0),  # left
    ("Stand", 4.0),
    ("Traffic_AllStop", 4.0),
    ("Stand", 4.0),
)
GROWTH_LIMIT = 0.05


class LoopedSource(SourceBase):
    """Plays the source ``open_lap()`` makes again and again, each lap's times continuing
    where the last ended (one frame period of ``fps`` on), for ``frames`` frames in all."""

    def __init__(self, open_lap: Callable[[], Source], *, frames: int, fps: float = FPS) -> None:
        self._open_lap = open_lap
        self._lap: Source | None = None
        self._remaining = frames
        self._offset = 0.0
        self._last_t = -1.0 / fps
        self._index = 0
        self.name = "looped"
        self.fps: float | None = fps

    def read(self) -> Frame | None:
        if self._remaining <= 0:
            return None
        for _ in range(2):  # a lap that ends opens the next
            if self._lap is None:
                self._lap = self._open_lap()
                self._offset = self._last_t + 1.0 / (self.fps or FPS)
            frame = self._lap.read()
            if frame is not None:
                break
            self._lap.close()
            self._lap = None
        else:
            return None
        t = self._offset + frame.t
        self._last_t = t
        frame = Frame(t=t, index=self._index, image=frame.image, skeletons=frame.skeletons, source=self.name)
        self._index += 1
        self._remaining -= 1
        return frame

    def close(self) -> None:
        if self._lap is not None:
            self._lap.close()
            self._lap = None


def write_marshaller(folder: Path) -> Path:
    """The lap as OpenPose JSON files of real BODY_25 poses (pixels of a 1280x720 frame)."""
    data = read_body_pose_csv(BODY_POSES)
    folder.mkdir(parents=True, exist_ok=True)
    index = 0
    for label, seconds in SCRIPT:
        rows = data.points[data.labels == label]
        for i in range(round(seconds * FPS)):
            pixels = rows[(37 * index + i) % len(rows)] * 250.0 + (640, 360)
            flat: list[float] = []
            for x, y in pixels:
                flat += [0.0, 0.0, 0.0] if np.isnan(x) or np.isnan(y) else [float(x), float(y), 0.8]
            person = {"person_id": [-1], "pose_keypoints_2d": flat}
            text = json.dumps({"version": 1.3, "people": [person]})
            (folder / f"marshaller_{index:012d}_keypoints.json").write_text(text, encoding="utf-8")
            index += 1
    return folder


@dataclass
class SoakResult:
    frames: int
    rss_mb: list[tuple[float, float]] = field(default_factory=list)  # (input minutes, MB)
    summary: dict[str, Any] = field(default_factory=dict)
    wall_seconds: float = 0.0

    def figures(self) -> dict[str, Any]:
        warm_index = max(1, len(self.rss_mb) // 10)
        warm = self.rss_mb[min(warm_index, len(self.rss_mb) - 1)]
        end = self.rss_mb[-1]
        frames_between = (end[0] - warm[0]) * 60 * FPS
        return {
            "frames": self.frames,
            "input_minutes": round(self.frames / FPS / 60, 2),
            "wall_seconds": round(self.wall_seconds, 1),
            "rss_warm_mb": round(warm[1], 1),
            "rss_warm_at_min": round(warm[0], 2),
            "rss_end_mb": round(end[1], 1),
            "rss_peak_mb": round(max(mb for _, mb in self.rss_mb), 1),
            "growth": round(end[1] / warm[1] - 1, 4),
            "bytes_per_frame": round((end[1] - warm[1]) * 2**20 / frames_between, 1) if frames_between else 0,
            "events": self.summary.get("event_count"),
            "commands": self.summary.get("commands"),
            "stalls": self.summary.get("stalls"),
        }


def soak(
    open_lap: Callable[[], Source],
    *,
    frames: int,
    work: Path,
    record: bool = False,
    sample_every: int = int(60 * FPS),
    progress: Callable[[int, float], None] | None = None,
) -> SoakResult:
    """Run the looped pipeline for ``frames`` frames, sampling RSS every ``sample_every``."""
    process = psutil.Process()
    result = SoakResult(frames=frames)
    taps = []
    if record:
        from wigwag.bags import BagRecorder

        taps.append(BagRecorder(work / "soak_bag"))

    def sample(n: int) -> None:
        if n % sample_every == 0 or n == frames:
            mb = process.memory_info().rss / 2**20
            result.rss_mb.append((n / FPS / 60, mb))
            if progress is not None:
                progress(n, mb)

    with LoopedSource(open_lap, frames=frames) as source:
        pipeline = build_pipeline(
            source, gestures="marshalling", robot="sim", log=work / "soak.jsonl", taps=taps,
            estimator="passthrough",
        )  # fmt: skip
        result.rss_mb.append((0.0, process.memory_info().rss / 2**20))
        started = time.perf_counter()
        summary = pipeline.run(on_frame=sample)
        result.wall_seconds = time.perf_counter() - started
    result.summary = summary.as_dict()
    return result


def _plot(result: SoakResult, path: Path, compare: Path | None = None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    minutes, mb = zip(*result.rss_mb, strict=True)
    figure, axes = plt.subplots(figsize=(7, 3.2))
    top = max(mb)
    if compare is not None:
        earlier = json.loads(compare.read_text(encoding="utf-8"))
        old_minutes, old_mb = zip(*earlier["rss_mb"], strict=True)
        top = max(top, *old_mb)
        axes.plot(old_minutes, old_mb, marker=".", color="tab:red", label=earlier.get("label", "before"))
    axes.plot(minutes, mb, marker=".", color="tab:blue", label="now")
    figures = result.figures()
    warm = figures["rss_warm_mb"]
    axes.axhspan(warm, warm * (1 + GROWTH_LIMIT), color="tab:green", alpha=0.15, label="warm-up RSS + 5 %")
    axes.set_xlabel("input time [min] (30 fps, OpenPose JSON of a real marshaller)")
    axes.set_ylabel("RSS [MB]")
    axes.set_ylim(0, top * 1.15)
    growth = 100 * figures["growth"]
    axes.set_title(f"wigwag run, {figures['frames']} frames: RSS {growth:+.1f} % after warm-up")
    axes.legend(loc="lower right")
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=60.0, help="Minutes of input at 30 fps.")
    parser.add_argument("--record", action="store_true", help="Also record the session as a bag.")
    parser.add_argument("--synthetic", action="store_true", help="The synthetic operator, not real poses.")
    parser.add_argument("--plot", type=Path, help="Write RSS over input time here (PNG).")
    parser.add_argument("--json", type=Path, help="Write the figures here.")
    parser.add_argument("--compare", type=Path, help="Also plot an earlier run's --json (e.g. before a fix).")
    args = parser.parse_args(argv)
    if not args.synthetic and not BODY_POSES.exists():
        print(f"skipped: real data absent ({BODY_POSES})")
        return 0
    frames = round(args.minutes * 60 * FPS)
    with tempfile.TemporaryDirectory() as scratch:
        work = Path(scratch)
        if args.synthetic:
            open_lap: Callable[[], Source] = SyntheticOperator
        else:
            folder = write_marshaller(work / "marshaller")
            open_lap = lambda: open_source(str(folder), fps=FPS, image_size=(1280, 720))  # noqa: E731

        def report(n: int, mb: float) -> None:
            print(f"  {n:>7} frames ({n / FPS / 60:5.1f} min of input): RSS {mb:6.1f} MB", flush=True)

        result = soak(open_lap, frames=frames, work=work, record=args.record, progress=report)
    figures = result.figures()
    print(json.dumps(figures, indent=2))
    if args.plot is not None:
        _plot(result, args.plot, args.compare)
        print(f"wrote {args.plot}")
    if args.json is not None:
        args.json.write_text(json.dumps({**figures, "rss_mb": result.rss_mb}, indent=2) + "\n")
    if figures["growth"] > GROWTH_LIMIT:
        print(f"FAIL: RSS grew {100 * figures['growth']:.1f} % after the warm-up (limit 5 %)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
