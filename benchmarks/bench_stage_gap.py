"""What the stages after the estimator cost against the time between frames.

Inside a run, tracking, recognizer, filter, controller and robot take several times what
they take called again at once (``bench_pipeline.py`` measures them inside real runs).
This asks whether MediaPipe causes it. open_hand.mp4 goes once through MediaPipe Hands
and the skeletons are kept; then the hands path (seed 002 finger codes, sim robot) is run
again and again on those skeletons, fresh copies each frame, with no video decoding and no
model: between frames the estimator's place is taken by a wait of a set length, busy (the
process keeps its core, touching no memory) or asleep (the core idles, as it does while
MediaPipe's threads work). The stages' p50s are summed per wait; each figure is the
median of three interleaved rounds.

If the sum grows with a busy wait, the stages lose their caches between frames whatever
the process does meanwhile: a cost of the frame rate on this machine. What the live run
adds beyond the waits is MediaPipe's and the decoder's.

    .venv/bin/python benchmarks/bench_stage_gap.py [--quick] [--json out.json]

Checks no goal (exit 0); ``--quick`` runs 20 frames at two waits. Exits 0 with "skipped"
when the shared data folder is absent.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table

from wigwag.app import HANDS_DETECTION, build_pipeline
from wigwag.estimators import create_estimator
from wigwag.sources import SourceBase, open_source
from wigwag.types import Frame, Skeleton

VIDEO = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "media" / "videos" / "open_hand.mp4"
#: Waits between frames, in ms, busy or asleep: up to one frame of a 30 fps camera.
WAITS = ((0.25, "busy"), (1.0, "busy"), (4.0, "busy"), (12.0, "busy"), (33.0, "busy"), (12.0, "asleep"))
QUICK_WAITS = ((0.25, "busy"), (12.0, "asleep"))
QUICK_FRAMES = 20
#: Rounds over the waits, interleaved; each figure is the median over them.
ROUNDS = 3
HANDS = "seed002"
#: The stages after the estimator that bench_pipeline.py's share counts.
STAGES = ("tracking", "recognizer", "filter", "controller", "robot")

console = Console()


class _KeptFrames(SourceBase):
    """The kept skeletons as a keypoint source, at the video's times: before each frame it
    waits ``gap_s`` (busy, or asleep with ``asleep``), then gives its skeletons as fresh
    arrays, as an estimator makes them. Nothing is decoded and no model runs."""

    name = "kept skeletons"
    keypoints = True

    def __init__(self, kept: list[list[Skeleton]], fps: float, gap_s: float, *, asleep: bool) -> None:
        self.fps: float | None = fps
        self.kept = kept
        self.gap_s = gap_s
        self.asleep = asleep
        self._next = 0

    def read(self) -> Frame | None:
        if self._next >= len(self.kept):
            return None
        index, self._next = self._next, self._next + 1
        if self.asleep:
            time.sleep(self.gap_s)
        else:
            until = time.perf_counter() + self.gap_s
            while time.perf_counter() < until:
                pass
        fresh = tuple(
            dataclasses.replace(
                skeleton,
                points=np.array(skeleton.points.tolist()),
                scores=np.array(skeleton.scores.tolist()),
                world=None if skeleton.world is None else np.array(skeleton.world.tolist()),
            )
            for skeleton in self.kept[index]
        )
        return Frame(t=index / (self.fps or 30.0), index=index, skeletons=fresh, source=self.name)


def _stages_us(summary: Any) -> dict[str, float]:
    stages = summary.as_dict()["stages_ms"]
    return {name: stages[name]["p50"] * 1e3 for name in (*STAGES, "estimator") if name in stages}


def live_run(frames: int | None) -> dict[str, float]:
    """The stages of ``wigwag run --hands seed002`` on the video: MediaPipe between frames."""
    with open_source(str(VIDEO)) as source:
        pipeline = build_pipeline(source, hands=HANDS, robot="sim")
        summary = pipeline.run(max_frames=frames)
        pipeline.perception.estimator.close()
    return _stages_us(summary)


def keep_skeletons(frames: int | None) -> tuple[list[list[Skeleton]], float]:
    """Each frame's hands as MediaPipe Hands finds them in a run, and the video's frame rate."""
    estimator = create_estimator("hands", max_num_hands=1, min_detection_confidence=HANDS_DETECTION)
    kept: list[list[Skeleton]] = []
    with open_source(str(VIDEO)) as source:
        for frame in source:
            if frames is not None and len(kept) >= frames:
                break
            kept.append(estimator.estimate(frame))
        fps = source.fps or 30.0
    estimator.close()
    return kept, fps


def replay(kept: list[list[Skeleton]], fps: float, gap_ms: float, how: str) -> dict[str, float]:
    source = _KeptFrames(kept, fps, gap_ms / 1e3, asleep=how == "asleep")
    return _stages_us(build_pipeline(source, hands=HANDS, robot="sim").run())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_FRAMES} frames, two waits")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    args = parser.parse_args()
    if not VIDEO.exists():
        console.print(f"skipped: {VIDEO} absent (the shared data folder sits beside the repository)")
        return 0
    frames = QUICK_FRAMES if args.quick else None
    live = live_run(frames)
    kept, fps = keep_skeletons(frames)
    waits = QUICK_WAITS if args.quick else WAITS
    rounds = [
        {f"{how} {ms:g} ms": replay(kept, fps, ms, how) for ms, how in waits}
        for _ in range(1 if args.quick else ROUNDS)
    ]
    replays = {
        wait: {stage: statistics.median(r[wait][stage] for r in rounds) for stage in rounds[0][wait]}
        for wait in rounds[0]
    }

    table = Table(title=f"stages after the estimator, p50 µs, {len(kept)} frames of {VIDEO.name}")
    table.add_column("between frames")
    for stage in (*STAGES, "sum"):
        table.add_column(stage, justify="right")
    rows = list(replays.items())
    rows.append((f"MediaPipe Hands ({live.get('estimator', 0.0) / 1e3:.1f} ms)", live))
    for label, stages in rows:
        total = sum(stages.get(stage, 0.0) for stage in STAGES)
        table.add_row(label, *(f"{stages.get(stage, 0.0):.0f}" for stage in STAGES), f"{total:.0f}")
    console.print(table)
    if args.json is not None:
        figures = {"frames": len(kept), "replays_us": replays, "live_us": live}
        args.json.write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
