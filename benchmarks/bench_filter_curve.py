"""The temporal filter's delay next to what it buys: a sweep of its settings on real data.

    .venv/bin/python benchmarks/bench_filter_curve.py [--quick] [--json out.json | --json -]
        [--plot docs/filter_curve.png]

Each recording is run once through the real pipeline (MediaPipe, the hand or arm gesture
set, its teleop profile, the simulator) and every frame's time, gestures and operator
presence are kept. The filter and the teleop controller, the only stages a filter setting
changes, are then replayed on those frames for each setting of the votes (``k`` of ``n``),
the hold (``min_hold``) and the score floor (``min_score``), built as ``wigwag run``
builds them (``app.teleop_stages``: the profile's filter, stops on the fast path, the
setting over it). The replay of the shipped profiles must give the pipeline's own motion
commands frame for frame, or the benchmark fails: the curve is the pipeline's.

For every setting:

- **static delay**: frames (and ms at 25 fps) from each labelled static onset
  (``benchmarks/labels/onsets.yaml``: thumbs_up.mp4, real video; ten HaGRID-style photos,
  real photos held) to the first motion command after the filter's event of the labelled
  gesture, counting the recognizer (``bench_latency``'s ``command`` stage): p50 / p95, and
  the instances never commanded (recognizer misses: no setting helps them);
- **the stop's event** on open_hand.mp4 (real): the most frames any stop instance takes,
  which a score floor could lengthen;
- **false events and false motion commands** (frames with a motion command) where nobody
  signals: the street video (real, 50 fps) through every shipped hand set and arm set; and
  SFINGE3D ``Sequences_dev``'s non-gesture motion (real Leap Motion recordings 1-24) through
  every hand set, at 20 fps as recorded and resampled to a webcam's 30 fps (a window
  counted in frames is shorter in time there). Its stretches are the frames between the
  ground truth's gestures, 10 frames cut next to each and at least 20 long, as
  ``learn.spotting.paths.non_gesture_motion`` cuts them. No static hand set reads
  SFINGE3D's 20 Leap joints, and ``non_gesture_motion`` keeps only the index fingertip's
  path, so :func:`leap_hand` makes the joints into MediaPipe's 21 landmarks (the wrist and
  the thumb's CMC estimated), seen from the front as ``sfinge3d_fingertip`` sees them.
  That the sets read this as a hand: inside the ground truth's gestures the canned set
  names SFINGE3D's "four" open_palm on 141 of its 166 frames and "one" (the thumb up,
  Italian style) thumb_up on 271 of 433; the finger bits name "two" peace on 382 of 583.

Every frame also keeps the operator's speed (:class:`wigwag.stillness.OperatorSpeed`, hand
sizes per second, NaN when unknown), measured as the pipeline measures it for a filter
whose fast path asks for a still hand (``sure_max_speed``), so the fast path is also tried
with each of :data:`SURE_MAX_SPEEDS`. The held photos are still by construction, which
favours that condition; thumbs_up.mp4 is the one real video of a static onset.

Each hand set gets its own curve and its own choice (a profile may carry it): the setting
with the shortest static delay (p50, then p95) on that set's instances whose false events
and false motion commands (each source apart), early motion commands, misses and longest
stop are each no more than that set's with today's default (``k=4, n=6, min_hold=0.3``,
no floor). open_close_pointer keeps its own floor of 0.8 in every setting. A set without a
static instance (finger_bits) keeps today's. Exits 1 when the shipped profiles miss the
static goal (300 / 500 ms), send a motion command on the street or give a set more false
events or motion commands than today's default (not with ``--quick``: three settings, thumbs_up.mp4,
the street through one hand set and one arm set, one SFINGE3D recording). Exits 0 with "skipped"
when the shared data is absent.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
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

from benchmarks.bench_latency import MEDIA, ONSETS, open_instance
from wigwag.app import build_pipeline, teleop_choice, teleop_stages
from wigwag.config import resolve_config
from wigwag.control.teleop import TeleopProfile
from wigwag.learn.sequences import SFINGE3D_JOINTS, LabelledRecording, read_sfinge3d_recordings
from wigwag.pipeline import StageRecord
from wigwag.recognizers.hands import HandGestureRecognizer
from wigwag.robots.sim import SimRobot
from wigwag.skeletons import MP_HAND21
from wigwag.sources import open_source
from wigwag.stillness import OperatorSpeed
from wigwag.types import Command, Gesture, Skeleton, Velocity

STREET = "videos/street_multi_person.avi"
SFINGE3D = MEDIA.parent / "sequences" / "sfinge3d"
#: SFINGE3D's rate, and the frames cut next to each gesture and the shortest stretch kept
#: (``non_gesture_motion``'s margin and minimum).
LEAP_FPS, LEAP_MARGIN, LEAP_MIN_FRAMES = 20.0, 10, 20
#: The rates SFINGE3D's stretches are replayed at: as recorded, and a webcam's (as
#: ``non_gesture_motion`` resamples them). A window counted in frames is shorter in time
#: at 30 fps, so a setting must pass at both.
LEAP_RATES = (LEAP_FPS, 30.0)
#: Leap millimetres per image unit: a hand (~180 mm) a third of the image's height.
LEAP_MM_PER_IMAGE = 500.0
#: SFINGE3D's four fingers, and each one's joints base to tip (MediaPipe's MCP, PIP, DIP, tip).
FINGERS = ("index", "middle", "ring", "pinky")
FINGER_JOINTS = ("a", "b", "c", "end")
#: Every shipped set a street passer-by could trigger: hand sets, then arm gesture sets.
HAND_SETS = ("canned", "finger_bits", "hand27", "open_close_pointer")
ARM_SETS = ("marshalling", "traffic", "cycling", "custom")
#: Where false events are counted: the street video, SFINGE3D at each of LEAP_RATES.
SOURCES = ("street", "sfinge3d_20fps", "sfinge3d_30fps")
#: Today's default: what every setting's false commands are held against.
#: ``today`` marks it. (The shipped profiles may since carry the chosen setting: the
#: point ``shipped`` replays them as they are, with no override.)
BASELINE = {"today": True, "k": 4, "n": 6, "min_hold": 0.3, "min_score": 0.0}
SHIPPED = {"shipped": True}
#: Floors a profile set for its own recognizer before the curve, kept in every setting: a
#: stop scored under it waits for the deadman (open_close_pointer's Open on open_hand.mp4
#: scores 0.5-0.7), a cost the curve cannot see, so a setting neither raises nor lowers it.
OWN_FLOORS = {"open_close_pointer": 0.8}
WINDOWS = (3, 4, 5, 6, 8, 10, 12)
HOLDS = (0.0, 0.04, 0.08, 0.12, 0.2, 0.3)
#: min_score: answers scored lower count as nothing, which costs no delay where the
#: recognizer is sure of the gesture shown.
SCORES = (0.0, 0.6, 0.8, 0.9)
#: The fast path (sure_frames frames in a row scored >= sure_score skip the votes and the
#: hold), tried over SLOW_PATHS: the slow path is what the less certain frames still get.
SURE_FRAMES = (2, 3, 4, 5, 6, 7, 8)
SURE_SCORES = (0.8, 0.9, 0.95, 0.99, 0.999)
SLOW_PATHS = (
    {"k": 4, "n": 6, "min_hold": 0.3, "min_score": 0.0},
    {"k": 10, "n": 10, "min_hold": 0.04, "min_score": 0.6},
    {"k": 3, "n": 3, "min_hold": 0.2, "min_score": 0.0},
    {"k": 6, "n": 6, "min_hold": 0.12, "min_score": 0.6},
    {"k": 12, "n": 12, "min_hold": 0.3, "min_score": 0.8},
)
#: The stillness gate over the fast path (``sure_max_speed``, hand sizes per second): a
#: frame is sure only while the operator's hand moves at most this fast. Tried with every
#: fast path above.
SURE_MAX_SPEEDS = (0.25, 0.5, 1.0, 2.0, 4.0)
QUICK_SETTINGS = (
    BASELINE,
    SHIPPED,
    {"k": 3, "n": 5, "min_hold": 0.0, "min_score": 0.0},
    {"k": 3, "n": 3, "min_hold": 0.08, "min_score": 0.8},
    {"k": 4, "n": 6, "min_hold": 0.3, "min_score": 0.0, "sure_frames": 3, "sure_score": 0.9},
)
#: Frames a recording gives in quick mode: thumbs_up.mp4's onset (53) and a slow filter after it.
QUICK_FRAMES = 80
#: The one static instance of quick mode.
QUICK_STATIC = "videos/thumbs_up.mp4"
#: Issue 26's goal for a static command: p50, p95.
STATIC_GOAL_MS = (300.0, 500.0)
#: Milliseconds a delay of one frame is at the static instances' rate (25 fps).
STATIC_FPS = 25.0


@dataclass
class Stream:
    """One run's frames as the filter sees them: (t, gestures, operator present, the
    operator's speed in hand sizes per second, NaN when unknown) each."""

    name: str
    set_name: str  # the hand or arm gesture set
    profile: TeleopProfile
    fps: float
    data: str
    onset: int | None = None  # None: no one signals, every event is false
    kind: str = "static"  # or "stop": a stop's event delay must not grow
    gesture: str | None = None
    steps: list[tuple[float, tuple[Gesture, ...], bool, float]] = field(default_factory=list)
    #: The frames on which the pipeline itself sent a motion command (the replay's check);
    #: None where the frames were not a pipeline's (SFINGE3D's, recognized here).
    motion_frames: list[int] | None = field(default_factory=list)
    #: Streams whose false events are added up together (a source through one set).
    group: str = ""
    #: What the false events are reported under: street, sfinge3d_20fps, sfinge3d_30fps.
    source: str = "street"
    #: Measures each frame's speed as the pipeline's Perception does for a filter that asks.
    speed: OperatorSpeed = field(default_factory=OperatorSpeed)

    def write(self, record: StageRecord) -> None:
        if record.frame is None:
            return
        speed = self.speed.update(record.operator, record.t)
        self.steps.append((record.t, record.gestures, record.operator is not None, speed))
        if self.motion_frames is not None and any(_moves(c) for c in record.commands):
            self.motion_frames.append(len(self.steps) - 1)

    def close(self) -> None:
        """Nothing to release."""


def _moves(command: Command) -> bool:
    return isinstance(command, Velocity) and (command.linear != 0.0 or command.angular != 0.0)


def _profile(gestures: str) -> TeleopProfile:
    """The teleop profile ``wigwag run`` gives a gesture set or hand set of this name."""
    return TeleopProfile.load(resolve_config("teleop", teleop_choice(None, gestures=gestures)))


def _gestures(label: dict[str, Any]) -> dict[str, str]:
    """The instance's gesture in each set the curve runs it through."""
    return {**label["gesture"], **label.get("curve_gesture", {})}


def record(
    name: str,
    label: dict[str, Any] | None,
    *,
    hands: str | None,
    gestures: str | None,
    frames: int | None = None,
) -> Stream:
    """Run ``name`` once through the pipeline and keep what the filter was given."""
    chosen = hands or gestures or "marshalling"
    with open_instance(name, label) if label else open_source(str(MEDIA / name)) as source:
        stream = Stream(
            name=f"{name} ({chosen})",
            set_name=chosen,
            profile=_profile(chosen),
            fps=source.fps or 30.0,
            data="real photo, held" if label and "held" in label else "real video",
            onset=None if label is None else label["onset"],
            gesture=None if label is None or hands is None else _gestures(label)[hands],
            kind="static" if label is None else label["kind"],
        )
        kwargs: dict[str, Any] = {"hands": hands} if hands else {"gestures": gestures}
        pipeline = build_pipeline(source, robot=SimRobot(), taps=[stream], **kwargs)
        pipeline.run(max_frames=frames)
        pipeline.perception.estimator.close()
    return stream


@dataclass(frozen=True)
class Replayed:
    """What one setting made of one stream: event onsets and motion commands, by frame."""

    events: list[tuple[int, str]]
    motion_frames: list[int]
    #: Each frame's event (None: no stable gesture), onsets and repeats alike.
    held: list[str | None]


def overrides(stream: Stream, setting: dict[str, Any] | None) -> dict[str, Any] | None:
    """What ``setting`` sets in the filter of ``stream``'s profile: k, n, min_hold, the fast
    path (sure_frames, sure_score, sure_max_speed: off when unset) and min_score, but a set's
    :data:`OWN_FLOORS` as they are. None (or :data:`SHIPPED`): the
    profile's filter as shipped."""
    if setting is None or setting.get("shipped"):
        return None
    chosen = {key: setting[key] for key in ("k", "n", "min_hold")}
    # A setting without the fast path turns off a profile's own (open_close_pointer's).
    chosen |= {key: setting.get(key) for key in ("sure_score", "sure_max_speed")}
    chosen["sure_frames"] = setting.get("sure_frames", 0)
    return chosen | {"min_score": OWN_FLOORS.get(stream.set_name, setting["min_score"])}


def replay(stream: Stream, setting: dict[str, Any] | None) -> Replayed:
    """The filter and controller of ``stream``'s profile with ``setting`` over its filter."""
    stability, controller = teleop_stages(stream.profile, filter_overrides=overrides(stream, setting))
    events, motion, held = [], [], []
    for index, (t, gestures, present, speed) in enumerate(stream.steps):
        event = stability.update(gestures, t, speed=speed)
        held.append(None if event is None else event.name)
        if event is not None and event.is_onset:
            events.append((index, event.name))
        if any(_moves(c) for c in controller.step(event, t, operator_present=present)):
            motion.append(index)
    return Replayed(events, motion, held)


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


def _stop_delays(setting: dict[str, Any], stops: list[Stream]) -> dict[str, Any]:
    """Frames from each stop onset to the filter's event of the stop gesture: what a floor
    on the score could cost the fast path (the stop then reaches the robot on that frame)."""
    delays, missed = [], 0
    for stream in stops:
        assert stream.onset is not None
        held = replay(stream, setting).held
        found = next((i for i in range(stream.onset, len(held)) if held[i] == stream.gesture), None)
        if found is None:
            missed += 1
        else:
            delays.append(found - stream.onset)
    return {"stop_event_frames_max": max(delays, default=None), "stop_missed": missed}


def _static_delays(setting: dict[str, Any], statics: list[Stream]) -> dict[str, Any]:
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
    ms = [1000.0 * d / STATIC_FPS for d in delays]
    return {
        "static_frames_p50": _pct(delays, 50),
        "static_frames_p95": _pct(delays, 95),
        "static_ms_p50": _pct(ms, 50),
        "static_ms_p95": _pct(ms, 95),
        "static_found": len(delays),
        "static_missed": missed,
        "early_motion_commands": early,
    }


def _false(setting: dict[str, Any], negatives: list[Stream], source: str) -> dict[str, Any]:
    """False events and motion commands of ``source``'s streams (:data:`SOURCES`), in all
    and by set."""
    events = motion = 0
    minutes = sum(len(s.steps) / s.fps for s in negatives) / 60.0
    by_group: dict[str, int] = {}
    motion_by_group: dict[str, int] = {}
    for stream in negatives:
        done = replay(stream, setting)
        events, motion = events + len(done.events), motion + len(done.motion_frames)
        group = stream.group or stream.name
        by_group[group] = by_group.get(group, 0) + len(done.events)
        motion_by_group[group] = motion_by_group.get(group, 0) + len(done.motion_frames)
    return {
        f"{source}_false_events": events,
        f"{source}_false_motion_commands": motion,
        f"{source}_false_events_per_min": round(events / minutes, 2) if minutes else None,
        f"{source}_false_motion_commands_per_min": round(motion / minutes, 2) if minutes else None,
        f"{source}_false_events_by_set": by_group,
        f"{source}_false_motion_commands_by_set": motion_by_group,
    }


def score(setting: dict[str, Any], statics: list[Stream], negatives: list[Stream]) -> dict[str, Any]:
    """One point of the curve: the static delay and the false events and commands."""
    point = {**setting, **_static_delays(setting, [s for s in statics if s.kind == "static"])}
    point |= _stop_delays(setting, [s for s in statics if s.kind == "stop"])
    for source in SOURCES:
        point |= _false(setting, [s for s in negatives if s.source == source], source)
    point["false_events"] = sum(point[f"{source}_false_events"] for source in SOURCES)
    point["false_motion_commands"] = sum(point[f"{source}_false_motion_commands"] for source in SOURCES)
    return point


def settings(quick: bool) -> Iterator[dict[str, Any]]:
    """Every k of n (k at least half of n: fewer only adds false events) in :data:`WINDOWS`,
    with every hold in :data:`HOLDS` and floor in :data:`SCORES`; today's default too; and
    the fast path, every :data:`SURE_FRAMES` and :data:`SURE_SCORES`, over each of
    :data:`SLOW_PATHS`."""
    if quick:
        yield from QUICK_SETTINGS
        return
    yield BASELINE
    yield SHIPPED
    for n, hold, floor in itertools.product(WINDOWS, HOLDS, SCORES):
        for k in range(math.ceil(n / 2), n + 1):
            setting = {"k": k, "n": n, "min_hold": hold, "min_score": floor}
            yield setting
    for slow, frames, sure in itertools.product(SLOW_PATHS, SURE_FRAMES, SURE_SCORES):
        yield slow | {"sure_frames": frames, "sure_score": sure}
        for speed in SURE_MAX_SPEEDS:
            yield slow | {"sure_frames": frames, "sure_score": sure, "sure_max_speed": speed}


def choose(points: list[dict[str, Any]]) -> dict[str, Any]:
    """The shortest static delay with no more false events, false or early motion commands,
    misses and stop frames than today's default; today's itself when none is shorter, or
    when the set has no static instance (nothing to shorten)."""
    base = next(p for p in points if p.get("today"))
    if base["static_frames_p50"] is None:
        return base
    limits = [f"{source}_false_{what}" for source in SOURCES for what in ("events", "motion_commands")]
    limits += ["early_motion_commands", "static_missed", "stop_missed", "stop_event_frames_max"]
    limits = [key for key in limits if base[key] is not None]
    allowed = [
        p
        for p in points
        if not p.get("shipped")
        and p["static_frames_p50"] is not None
        and all(p[key] is not None and p[key] <= base[key] for key in limits)
    ]

    def rank(p: dict[str, Any]) -> tuple[float, float, int, int, float, float]:
        # Between equal figures: no fast path, else the stricter one (a higher score, a
        # stiller hand), which the figures cannot tell apart but unseen hands may.
        strict = (-(p.get("sure_score") or 2.0), p.get("sure_max_speed") or math.inf)
        return (
            p["static_frames_p50"],
            p["static_frames_p95"],
            p["false_events"],
            p["false_motion_commands"],
            *strict,
        )

    return min(allowed, key=rank)


def check_replay(streams: Sequence[Stream]) -> None:
    """The shipped default, replayed, must send the pipeline's own motion commands."""
    for stream in streams:
        if stream.motion_frames is None:
            continue
        replayed = replay(stream, None).motion_frames
        if replayed != stream.motion_frames:
            raise SystemExit(
                f"{stream.name}: the replay sent motion on frames {replayed[:10]}, "
                f"the pipeline on {stream.motion_frames[:10]}: the curve would not be the pipeline's"
            )


def plot(by_set: dict[str, dict[str, Any]], path: Path) -> None:
    """Per hand set with static instances: the static delay p50 against false events per
    minute on SFINGE3D's non-gesture motion at 30 fps, today's default and the choice
    marked, and the shipped profile where it differs from the choice; settings that miss
    more static instances than today (a floor too high) grey, the fast path's ringed
    (magenta: for a still hand only)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    shown_sets = [
        name for name, found in by_set.items() if found["baseline"]["static_frames_p50"] is not None
    ]
    fig = Figure(figsize=(4.2 * len(shown_sets) + 1.5, 4.6), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(shown_sets), squeeze=False)[0]
    y = "sfinge3d_30fps_false_events_per_min"
    for ax, name in zip(axes, shown_sets, strict=True):
        points, base, chosen = by_set[name]["points"], by_set[name]["baseline"], by_set[name]["chosen"]
        found = [p for p in points if p["static_ms_p50"] is not None and not p.get("shipped")]
        kept = [p for p in found if p["static_missed"] <= base["static_missed"]]
        lost = [p for p in found if p["static_missed"] > base["static_missed"]]
        ax.scatter([p["static_ms_p50"] for p in lost], [p[y] for p in lost], color="lightgrey", s=14)
        shown = ax.scatter(
            [p["static_ms_p50"] for p in kept], [p[y] for p in kept], c=[p["min_score"] for p in kept],
            cmap="viridis", vmin=0.0, vmax=0.9, s=[10 + 5 * p["k"] for p in kept], alpha=0.75,
            marker="o",
        )  # fmt: skip
        # The fast path's settings, drawn over the others with a ring so they can be told
        # apart: black without the stillness condition, magenta with it.
        for still, ring in ((False, "black"), (True, "magenta")):
            sure = [p for p in kept if p.get("sure_frames") and bool(p.get("sure_max_speed")) == still]
            ax.scatter(
                [p["static_ms_p50"] for p in sure], [p[y] for p in sure], facecolors="none",
                edgecolors=ring, linewidths=0.6, s=[10 + 5 * p["k"] for p in sure],
            )  # fmt: skip
        for point, text, colour in ((base, "today", "tab:red"), (chosen, "chosen", "tab:orange")):
            floor = OWN_FLOORS.get(name, point["min_score"])
            label = f"{text}: {point['k']} of {point['n']}, {point['min_hold']:g} s, min_score {floor:g}"
            if point.get("sure_frames"):
                label += f",\nfast path {point['sure_frames']} frames >= {point['sure_score']:g}"
            if point.get("sure_max_speed"):
                label += f", hand <= {point['sure_max_speed']:g} palms/s"
            ax.scatter(
                [point["static_ms_p50"]], [point[y]],
                marker="*", s=260, color=colour, edgecolor="black", label=label, zorder=3,
            )  # fmt: skip
        shipped = by_set[name]["shipped"]
        if (shipped["static_ms_p50"], shipped[y]) != (chosen["static_ms_p50"], chosen[y]):
            # A profile may ship another setting than the curve's choice (docs/latency.md says why).
            ax.scatter(
                [shipped["static_ms_p50"]], [shipped[y]], marker="D", s=70, color="tab:blue",
                edgecolor="black", label="shipped: the profile's filter", zorder=3,
            )  # fmt: skip
        ax.axvline(300.0, color="grey", linestyle="--", linewidth=1)
        instances = base["static_found"] + base["static_missed"]
        ax.set_title(f"{name} ({instances} static instances)", fontsize=10)
        ax.set_xlabel("static: onset → first motion, p50 (ms, 25 fps)")
        ax.legend(loc="upper right", fontsize=7)
    axes[0].set_ylabel("false events / min, SFINGE3D between\ngestures (real, resampled to 30 fps)")
    fig.colorbar(
        shown,
        ax=list(axes),
        label="min_score (size: k; ring: fast path, magenta: still; grey: misses)",
    )
    fig.suptitle("The filter's delay and what it buys, per hand set (dashed: the 300 ms goal)")
    fig.savefig(path)


def _joint(frames: np.ndarray, name: str) -> np.ndarray:
    column = SFINGE3D_JOINTS.index(name) * 7  # x, y, z, then a quaternion
    return np.asarray(frames[:, column : column + 3])


def leap_hand(frames: np.ndarray) -> np.ndarray:
    """SFINGE3D rows (T, 140) → MediaPipe's 21 hand landmarks (T, 21, 3), normalised to
    the image as a camera in front of the hand would see it: x as the Leap's, y down.

    The four fingers' joints are MediaPipe's MCP, PIP, DIP and tip; the thumb's three its
    MCP, IP and tip. The Leap gives no wrist: it is put as far behind the palm's centre
    as the middle finger's MCP is ahead of it, and the thumb's CMC halfway from it to the
    thumb's MCP. Depth is relative to the wrist, negative toward the camera."""
    joint = {name: _joint(frames, name) for name in SFINGE3D_JOINTS}
    wrist = 2.0 * joint["palm"] - joint["middle_a"]
    points = [wrist, (wrist + joint["thumb_a"]) / 2.0, joint["thumb_a"], joint["thumb_b"], joint["thumb_end"]]
    points += [joint[f"{finger}_{j}"] for finger in FINGERS for j in FINGER_JOINTS]
    stacked = np.stack(points, axis=1) * np.array([1.0, -1.0, -1.0]) / LEAP_MM_PER_IMAGE
    stacked[..., 2] -= stacked[:, :1, 2]
    return np.asarray(stacked + np.array([0.5, 0.8, 0.0]))


def non_gesture_stretches(recording: LabelledRecording) -> list[tuple[int, int]]:
    """(first, end) frame ranges no gesture of the ground truth covers, as
    ``non_gesture_motion`` cuts them."""
    covered = np.zeros(len(recording.frames), dtype=bool)
    for _name, first, last in recording.truth:
        covered[max(first - LEAP_MARGIN, 0) : last + LEAP_MARGIN + 1] = True
    edges = np.flatnonzero(np.diff(np.concatenate([[1], covered.astype(int), [1]])))
    pairs = zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True)
    return [(start, end) for start, end in pairs if end - start >= LEAP_MIN_FRAMES]


def _resampled(landmarks: np.ndarray, fps: float) -> np.ndarray:
    """(T, 21, 3) landmarks at the Leap's rate → at ``fps``, linearly interpolated (a NaN
    frame spoils its neighbours, as a lost hand would)."""
    if fps == LEAP_FPS:
        return landmarks
    times = np.arange(0.0, len(landmarks) - 1 + 1e-9, LEAP_FPS / fps)
    low = np.floor(times).astype(int)
    high = np.minimum(low + 1, len(landmarks) - 1)
    weight = (times - low)[:, None, None]
    return np.asarray(landmarks[low] * (1.0 - weight) + landmarks[high] * weight)


def sfinge3d_streams(hands: str, recordings: Sequence[LabelledRecording], fps: float) -> list[Stream]:
    """Every non-gesture stretch of ``recordings`` as ``hands`` sees it at ``fps``, one
    stream each."""
    recognizer = HandGestureRecognizer.from_spec(hands, describe=False)
    profile, streams, rate = _profile(hands), [], f"{fps:g} fps"
    for recording in recordings:
        landmarks = leap_hand(recording.frames)
        for start, end in non_gesture_stretches(recording):
            data = "real Leap Motion joints as landmarks" + ("" if fps == LEAP_FPS else ", resampled")
            stream = Stream(
                f"SFINGE3D {recording.name} {start}-{end - 1} ({hands})", hands, profile, fps, data,
                motion_frames=None, group=f"SFINGE3D non-gesture at {rate} ({hands})",
                source=f"sfinge3d_{fps:g}fps",
            )  # fmt: skip
            for offset, points in enumerate(_resampled(landmarks[start:end], fps)):
                t = offset / fps
                if not np.isfinite(points).all():
                    stream.steps.append((t, (), False, stream.speed.update(None, t)))
                    continue
                hand = Skeleton(
                    layout=MP_HAND21, points=points, scores=np.ones(len(MP_HAND21)), handedness="right"
                )
                gestures = tuple(recognizer.recognize([hand], hand, t))
                stream.steps.append((t, gestures, True, stream.speed.update(hand, t)))
            streams.append(stream)
    return streams


def collect(quick: bool) -> tuple[list[Stream], list[Stream]]:
    """The static instances and the street video's runs, each through the real pipeline."""
    labels = yaml.safe_load(ONSETS.read_text(encoding="utf-8"))
    frames = QUICK_FRAMES if quick else None
    chosen = [(n, label) for n, label in labels.items() if label["kind"] in ("static", "stop")]
    statics = [
        record(name, label, hands=hands, gestures=None, frames=frames)
        for name, label in chosen
        if not quick or name == QUICK_STATIC
        for hands in _gestures(label)
    ]
    hand_sets, arm_sets = (HAND_SETS[:1], ARM_SETS[1:2]) if quick else (HAND_SETS, ARM_SETS)
    negatives = [record(STREET, None, hands=h, gestures=None, frames=frames) for h in hand_sets]
    negatives += [record(STREET, None, hands=None, gestures=g, frames=frames) for g in arm_sets]
    recordings = read_sfinge3d_recordings(SFINGE3D)[: 1 if quick else None]
    for hands, fps in itertools.product(hand_sets, LEAP_RATES):
        negatives += sfinge3d_streams(hands, recordings, fps)
    return statics, negatives


def _described(streams: list[Stream]) -> dict[str, str]:
    """Each group of streams (a source through one set): its data and minutes."""
    seconds: dict[str, float] = {}
    data: dict[str, str] = {}
    for stream in streams:
        group = stream.group or stream.name
        seconds[group] = seconds.get(group, 0.0) + len(stream.steps) / stream.fps
        data[group] = stream.data
    return {group: f"{data[group]}, {seconds[group] / 60.0:.2f} min" for group in seconds}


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
    overall = {
        name: score(setting, statics, negatives)
        for name, setting in (("baseline", BASELINE), ("shipped", SHIPPED))
    }
    by_set = {name: curve(name, statics, negatives, args.quick) for name in HAND_SETS}
    if args.plot is not None:
        plot(by_set, args.plot)
    result = {
        **overall,
        "chosen_by_set": {name: found["chosen"] for name, found in by_set.items()},
        "shipped_by_set": {name: found["shipped"] for name, found in by_set.items()},
        "baseline_by_set": {name: found["baseline"] for name, found in by_set.items()},
        "static_instances": [f"{s.name}: {s.data}" for s in statics],
        "negative_streams": _described(negatives),
        "quick": args.quick,
        "load_average_1min_before": round(load, 2),
        "load_average_1min_after": round(os.getloadavg()[0], 2),
        "cores": os.cpu_count(),
        "seconds": round(time.perf_counter() - started, 1),
        "points_by_set": {name: found["points"] for name, found in by_set.items()},
    }
    text = json.dumps(result, indent=1)
    if args.json == "-":
        print(text)
    else:
        print(json.dumps({k: v for k, v in result.items() if k != "points_by_set"}, indent=1))
        if args.json:
            Path(args.json).write_text(text + "\n", encoding="utf-8")
    missed = [] if args.quick else _missed(overall["shipped"], by_set)
    for goal in missed:
        print(f"goal missed: {goal}", file=sys.stderr)
    return 1 if missed else 0


def curve(name: str, statics: list[Stream], negatives: list[Stream], quick: bool) -> dict[str, Any]:
    """One hand set's curve: every setting on its static instances and its own false
    events, today's default, the choice and the shipped profile. A set with no static
    instance (finger_bits) gets today's and the shipped profile's points only."""
    mine = [s for s in statics if s.set_name == name]
    theirs = [s for s in negatives if s.set_name == name]
    chosen = settings(quick) if any(s.kind == "static" for s in mine) else iter((BASELINE, SHIPPED))
    points = [score(setting, mine, theirs) for setting in chosen]
    return {
        "points": points,
        "baseline": next(p for p in points if p.get("today")),
        "shipped": next(p for p in points if p.get("shipped")),
        "chosen": choose(points),
    }


def _missed(shipped: dict[str, Any], by_set: dict[str, dict[str, Any]]) -> list[str]:
    """Where the shipped profiles miss the static goal, move the robot on the street, or
    give a hand set more false events or motion commands than today's default."""
    missed = []
    if shipped["street_false_motion_commands"]:
        missed.append(f"street: {shipped['street_false_motion_commands']} motion commands")
    for key, goal in (("static_ms_p50", STATIC_GOAL_MS[0]), ("static_ms_p95", STATIC_GOAL_MS[1])):
        if shipped[key] is None or shipped[key] > goal:
            missed.append(f"{key} {shipped[key]} > {goal:g} ms")
    for name, found in by_set.items():
        for source, what in itertools.product(SOURCES, ("events", "motion_commands")):
            key = f"{source}_false_{what}"
            now, before = found["shipped"][key], found["baseline"][key]
            if now > before:
                missed.append(f"{name}: {key} {now}, more than 4 of 6 and 0.3 s's {before}")
    return missed


if __name__ == "__main__":
    sys.exit(main())
