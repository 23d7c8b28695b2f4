"""The temporal filter's delay next to what it buys: a sweep of its settings on real data.

    .venv/bin/python benchmarks/bench_filter_curve.py [--quick] [--json out.json | --json -]
        [--plot docs/filter_curve.png]

Each recording is run once through the real pipeline (MediaPipe, the hand or arm gesture
set, its teleop profile, the simulator) and every frame's time, gestures and operator
presence are kept. The filter and the teleop controller, the only stages a filter setting
changes, are then replayed on those frames for each setting of the votes (``k`` of ``n``)
and the hold (``min_hold``), built as ``wigwag run`` builds them (``app.teleop_stages``:
the profile's filter, stops on the fast path, the setting over it). The replay of the
shipped default must give the pipeline's own motion commands frame for frame, or the
benchmark fails: the curve is the pipeline's, not a model of it.

For every setting:

- **static delay**: frames (and ms at the source's rate) from each labelled static onset
  (``benchmarks/labels/onsets.yaml``: thumbs_up.mp4, real video; ten HaGRID-style photos,
  real photos held) to the first motion command after the filter's event of the labelled
  gesture, counting the recognizer (as ``bench_latency``'s ``command`` stage): p50 / p95,
  and the instances never commanded (recognizer misses: no setting helps them);
- **false events and false motion commands** on the street video (real, 50 fps: nobody
  signals, so every event is false) through every shipped hand set and arm gesture set,
  and motion commands before a static onset; per minute of video.

SFINGE3D ``Sequences_dev``'s non-gesture motion is not in the curve: its recordings are
20 Leap Motion joints (palm, no wrist, a three-joint thumb), which no static hand set
reads (they take MediaPipe's 21 landmarks), and ``non_gesture_motion`` gives only the
index fingertip's path, which only the dynamic spotters read.

The chosen setting is the one with the shortest static delay (p50, then p95) whose false
events, false motion commands and missed instances are each no more than today's default
(``k=4, n=6, min_hold=0.3``). ``--quick``: a few settings, the street video through one
hand set and one arm set. Exits 0 with "skipped" when the shared data is absent.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

# Run as a script, the repo root is not on the path: benchmarks.bench_latency needs it.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.bench_latency import MEDIA, ONSETS, open_instance  # noqa: E402
from wigwag.app import build_pipeline, teleop_choice, teleop_stages  # noqa: E402
from wigwag.config import resolve_config  # noqa: E402
from wigwag.control.teleop import TeleopProfile  # noqa: E402
from wigwag.pipeline import StageRecord  # noqa: E402
from wigwag.robots.sim import SimRobot  # noqa: E402
from wigwag.sources import open_source  # noqa: E402
from wigwag.types import Command, Gesture, Velocity  # noqa: E402

STREET = "videos/street_multi_person.avi"
#: Every shipped set a street passer-by could trigger: hand sets, then arm gesture sets.
HAND_SETS = ("canned", "finger_bits", "hand27", "open_close_pointer")
ARM_SETS = ("marshalling", "traffic", "cycling", "custom")
#: Today's default: what every setting's false commands are held against.
BASELINE = {"k": 4, "n": 6, "min_hold": 0.3}
WINDOWS = (2, 3, 4, 5, 6, 8)
HOLDS = (0.0, 0.04, 0.08, 0.12, 0.16, 0.2, 0.3)
QUICK_SETTINGS = (BASELINE, {"k": 3, "n": 5, "min_hold": 0.0}, {"k": 2, "n": 3, "min_hold": 0.08})
#: Static instances in quick mode: the video and two photos.
QUICK_STATICS = 3
#: Milliseconds a delay of one frame is at the static instances' rate (25 fps).
STATIC_FPS = 25.0


@dataclass
class Stream:
    """One run's frames as the filter sees them: (t, gestures, operator present) each."""

    name: str
    profile: TeleopProfile
    fps: float
    data: str
    onset: int | None = None  # None: no one signals, every event is false
    gesture: str | None = None
    steps: list[tuple[float, tuple[Gesture, ...], bool]] = field(default_factory=list)
    #: The frames on which the pipeline itself sent a motion command (the replay's check).
    motion_frames: list[int] = field(default_factory=list)

    def write(self, record: StageRecord) -> None:
        if record.frame is None:
            return
        self.steps.append((record.t, record.gestures, record.operator is not None))
        if any(_moves(c) for c in record.commands):
            self.motion_frames.append(len(self.steps) - 1)

    def close(self) -> None:
        """Nothing to release."""


def _moves(command: Command) -> bool:
    return isinstance(command, Velocity) and (command.linear != 0.0 or command.angular != 0.0)


def _profile(gestures: str) -> TeleopProfile:
    """The teleop profile ``wigwag run`` gives a gesture set or hand set of this name."""
    return TeleopProfile.load(resolve_config("teleop", teleop_choice(None, gestures=gestures)))


def record(name: str, label: dict[str, Any] | None, *, hands: str | None, gestures: str | None) -> Stream:
    """Run ``name`` once through the pipeline and keep what the filter was given."""
    chosen = hands or gestures or "marshalling"
    with open_instance(name, label) if label else open_source(str(MEDIA / name)) as source:
        stream = Stream(
            name=f"{name} ({chosen})",
            profile=_profile(chosen),
            fps=source.fps or 30.0,
            data="real photo, held" if label and "held" in label else "real video",
            onset=None if label is None else label["onset"],
            gesture=None if label is None or hands is None else label["gesture"][hands],
        )
        kwargs: dict[str, Any] = {"hands": hands} if hands else {"gestures": gestures}
        pipeline = build_pipeline(source, robot=SimRobot(), taps=[stream], **kwargs)
        pipeline.run()
        pipeline.perception.estimator.close()
    return stream


@dataclass(frozen=True)
class Replayed:
    """What one setting made of one stream: event onsets and motion commands, by frame."""

    events: list[tuple[int, str]]
    motion_frames: list[int]


def replay(stream: Stream, setting: dict[str, Any] | None) -> Replayed:
    """The filter and controller of ``stream``'s profile with ``setting`` over its filter."""
    stability, controller = teleop_stages(stream.profile, filter_overrides=setting)
    events, motion = [], []
    for index, (t, gestures, present) in enumerate(stream.steps):
        event = stability.update(gestures, t)
        if event is not None and event.is_onset:
            events.append((index, event.name))
        if any(_moves(c) for c in controller.step(event, t, operator_present=present)):
            motion.append(index)
    return Replayed(events, motion)


def static_delay(stream: Stream, done: Replayed) -> int | None:
    """Frames from the onset to the first motion command on or after the labelled
    gesture's first event from the onset (None: never)."""
    assert stream.onset is not None
    event = next((i for i, name in done.events if i >= stream.onset and name == stream.gesture), None)
    if event is None:
        return None
    return next((i - stream.onset for i in done.motion_frames if i >= event), None)


def _pct(values: Sequence[float], q: float) -> float | None:
    return round(float(np.percentile(values, q)), 1) if values else None


def score(setting: dict[str, Any], statics: list[Stream], negatives: list[Stream]) -> dict[str, Any]:
    """One point of the curve: the static delay and the false events and commands."""
    delays, missed, early = [], 0, 0
    for stream in statics:
        done = replay(stream, setting)
        assert stream.onset is not None
        early += sum(1 for i in done.motion_frames if i < stream.onset)
        found = static_delay(stream, done)
        if found is None:
            missed += 1
        else:
            delays.append(found)
    events = motion = 0
    minutes = sum(len(s.steps) / s.fps for s in negatives) / 60.0
    per_set: dict[str, int] = {}
    for stream in negatives:
        done = replay(stream, setting)
        events, motion = events + len(done.events), motion + len(done.motion_frames)
        if done.events:
            per_set[stream.name] = len(done.events)
    ms = [1000.0 * d / STATIC_FPS for d in delays]
    return {
        **setting,
        "static_frames_p50": _pct(delays, 50),
        "static_frames_p95": _pct(delays, 95),
        "static_ms_p50": _pct(ms, 50),
        "static_ms_p95": _pct(ms, 95),
        "static_found": len(delays),
        "static_missed": missed,
        "early_motion_commands": early,
        "false_events": events,
        "false_motion_commands": motion,
        "false_events_per_min": round(events / minutes, 2) if minutes else None,
        "false_motion_commands_per_min": round(motion / minutes, 2) if minutes else None,
        "false_events_by_stream": per_set,
    }


def settings(quick: bool) -> Iterator[dict[str, Any]]:
    """Every k of n in :data:`WINDOWS` with every hold in :data:`HOLDS` (a few in quick)."""
    if quick:
        yield from QUICK_SETTINGS
        return
    for n, hold in itertools.product(WINDOWS, HOLDS):
        for k in range(1, n + 1):
            yield {"k": k, "n": n, "min_hold": hold}


def choose(points: list[dict[str, Any]]) -> dict[str, Any]:
    """The shortest static delay with no more false events, false or early motion commands
    and misses than today's default; the default itself when none is shorter."""
    base = next(p for p in points if all(p[key] == value for key, value in BASELINE.items()))
    limits = ("false_events", "false_motion_commands", "early_motion_commands", "static_missed")
    allowed = [p for p in points if all(p[key] <= base[key] for key in limits)]
    return min(
        allowed,
        key=lambda p: (p["static_frames_p50"], p["static_frames_p95"], p["false_events"], -p["k"], -p["min_hold"]),
    )


def check_replay(streams: Sequence[Stream]) -> None:
    """The shipped default, replayed, must send the pipeline's own motion commands."""
    for stream in streams:
        replayed = replay(stream, None).motion_frames
        if replayed != stream.motion_frames:
            raise SystemExit(
                f"{stream.name}: the replay sent motion on frames {replayed[:10]}, "
                f"the pipeline on {stream.motion_frames[:10]}: the curve would not be the pipeline's"
            )


def plot(points: list[dict[str, Any]], chosen: dict[str, Any], path: Path) -> None:
    """Static delay p50 against false events per minute, today's default and the choice marked."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 4.5), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    found = [p for p in points if p["static_ms_p50"] is not None]
    ax.scatter(
        [p["static_ms_p50"] for p in found],
        [p["false_events_per_min"] for p in found],
        c=[p["min_hold"] for p in found],
        cmap="viridis",
        s=[12 + 6 * p["k"] for p in found],
        alpha=0.7,
    )
    base = next(p for p in points if all(p[key] == value for key, value in BASELINE.items()))
    for point, text, colour in ((base, "today", "tab:red"), (chosen, "chosen", "tab:orange")):
        label = f"{text}: {point['k']} of {point['n']}, hold {point['min_hold']:g} s"
        ax.scatter(
            [point["static_ms_p50"]], [point["false_events_per_min"]],
            marker="*", s=260, color=colour, edgecolor="black", label=label, zorder=3,
        )  # fmt: skip
    ax.axvline(300.0, color="grey", linestyle="--", linewidth=1)
    ax.text(305.0, ax.get_ylim()[1] * 0.9, "goal 300 ms", color="grey")
    ax.set_xlabel("static hand: onset → first motion command, p50 (ms at 25 fps; real)")
    ax.set_ylabel("false events per minute (street video, real)")
    ax.set_title("The filter's delay and what it buys (colour: min_hold; size: k)")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)


def collect(quick: bool) -> tuple[list[Stream], list[Stream]]:
    """The static instances and the street video's runs, each through the real pipeline."""
    labels = yaml.safe_load(ONSETS.read_text(encoding="utf-8"))
    chosen = [(n, label) for n, label in labels.items() if label["kind"] == "static"]
    statics = [
        record(name, label, hands=hands, gestures=None)
        for name, label in (chosen[:QUICK_STATICS] if quick else chosen)
        for hands in label["gesture"]
    ]
    hand_sets, arm_sets = (HAND_SETS[:1], ARM_SETS[1:2]) if quick else (HAND_SETS, ARM_SETS)
    negatives = [record(STREET, None, hands=h, gestures=None) for h in hand_sets]
    negatives += [record(STREET, None, hands=None, gestures=g) for g in arm_sets]
    return statics, negatives


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="three settings, fewer recordings")
    parser.add_argument("--json", default=None, help="write the figures to this file ('-': stdout)")
    parser.add_argument("--plot", type=Path, default=None, help="draw the curve to this PNG")
    args = parser.parse_args()
    needed = [MEDIA / "videos" / "thumbs_up.mp4", MEDIA / STREET, MEDIA / "hagrid_photos" / "none"]
    if missing := [str(p) for p in needed if not p.exists()]:
        print(f"skipped: {', '.join(missing)} absent")
        return 0
    started, load = time.perf_counter(), os.getloadavg()[0]
    statics, negatives = collect(args.quick)
    check_replay([*statics, *negatives])
    points = [score(setting, statics, negatives) for setting in settings(args.quick)]
    chosen = choose(points)
    if args.plot is not None:
        plot(points, chosen, args.plot)
    base = next(p for p in points if all(p[key] == value for key, value in BASELINE.items()))
    result = {
        "baseline": base,
        "chosen": chosen,
        "static_instances": [f"{s.name}: {s.data}" for s in statics],
        "negative_streams": [f"{s.name}: {s.data}, {len(s.steps) / s.fps:.1f} s" for s in negatives],
        "quick": args.quick,
        "load_average_1min_before": round(load, 2),
        "load_average_1min_after": round(os.getloadavg()[0], 2),
        "cores": os.cpu_count(),
        "seconds": round(time.perf_counter() - started, 1),
        "points": points,
    }
    text = json.dumps(result, indent=1)
    if args.json == "-":
        print(text)
    else:
        print(json.dumps({k: v for k, v in result.items() if k != "points"}, indent=1))
        if args.json:
            Path(args.json).write_text(text + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
