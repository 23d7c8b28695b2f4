"""Gesture onset to robot command: how long each stage of wigwag adds, per kind of gesture.

    .venv/bin/python benchmarks/bench_latency.py [--quick] [--dds] [--json out.json | --json -]

For every gesture instance with a known onset, the frames (and milliseconds at the
source's own rate) from the onset to: the first frame the recognizer names the gesture
(``recognized``), the filter's first event of it (``event``), the controller's command
(``command``) and the robot's receipt of that command (``robot``: the simulator's
``execute``, a subclass that notes the frame time of every command it is given). Kinds:

- ``stop``: open_hand.mp4 (real), the open palm shown, through the canned hand set and the
  finger bits, whose profiles map it to ``stop``. Teleop sends a stop only to a moving
  robot, and the video starts with no hand, so the robot is put in motion first: until the
  filter gives the stop gesture's event, the controller is fed its profile's forward event
  with the operator present, and the deadman is off (else it, not the gesture, would stop
  the robot 0.5 s after the last forward). The stop measured is the gesture's own.
- ``static``: thumbs_up.mp4 (real video), the thumb up through the canned set, to the first
  motion command; and ten HaGRID-style photos of ``hagrid_photos/none`` (real photos,
  held, not video): ``onset`` black frames with no hand, then the photo held for ``held``
  frames at 25 fps (:class:`HeldPhoto`), through every hand set whose profile maps the
  photo's shape to motion (canned, hand27, open_close_pointer). An instance whose gesture
  never becomes an event has no command either (another gesture's command is not its).
- ``arm``: the demo's scripted stick figure (synthetic), each pose of its script through
  the marshalling templates, to the first command its teleop mapping gives (motion poses
  only: the script's stop poses follow a transition in which the deadman already stopped it).
- ``dynamic``: SFINGE3D ``Sequences_dev`` (real), a frame spotter trained as ``train
  --recordings`` does on the first 18 recordings and the Dictionary (online, its options
  ``TRAINED_SPOTTER_OPTIONS``), fed the 6 held-apart recordings live (``update``, as
  ``run --dynamic`` does); each gesture found by the dataset's rule (label right, start in
  [start - 20, end]), reported ``k`` frames after its last frame (negative: before it
  ends). ``spot`` and ``update`` give the same names and starts; an online report's end
  is the frame that confirmed it.

With ``--dds``, the stop and static instances also run as ``wigwag run --robot ros2
--realtime`` drives a robot: each video played at its own rate (``PacedSource``) into the
ROS 2 back end over Cyclone DDS on loopback (``loopback_config()``: ``lo``, no multicast; a
random domain unless ``ROS_DOMAIN_ID`` is set), its Twists going to ``cmd_vel_in`` and the
run's guard, in a process of its own, relaying them to ``rt/cmd_vel``. Another process
(:class:`wigwag.ros.receipts.TwistReceipts`) reads both topics and stamps each arrival on
``CLOCK_MONOTONIC``, the clock this process stamps each publication and each frame's due
time with (one clock for the whole machine on Linux; checked every run). Per instance and
p50 / p95: the onset frame's due time → the Twist's arrival on ``rt/cmd_vel``
(``stop_wire_ms_*``, ``static_wire_ms_*``: wall clock, every stage and the wire included),
and every Twist's own delay, published → arrived (``wire_hop_ms_*``; ``wire_first_leg_ms_*``
without the guard). The goals then apply to the wire's figures too. About 30 s more.

Onsets: ``benchmarks/labels/onsets.yaml`` (videos), ``sequencesGT.csv`` (dynamic), the
script (arm). Milliseconds are the media clock's delay plus the run's p50 time to process
one frame (every stage but the source), i.e. what a live camera at that rate would see.
The goals (issue 26): stop ≤ 150 ms p50, ≤ 250 ms p95 at 30 fps; static ≤ 300 / 500 ms;
dynamic ≤ 10 frames after the end. Exits 1 when a goal is missed (not with ``--quick``:
the videos' first 80 frames, a 4-recording spotter on one recording). Exits 0 with
"skipped" when the shared data is absent.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import sys
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from wigwag.app import build_pipeline
from wigwag.image_files import read_image
from wigwag.learn.spotting.frames import TRAINED_SPOTTER_OPTIONS
from wigwag.pipeline import Pipeline, StageRecord
from wigwag.robots.base import Task
from wigwag.robots.ros2 import Ros2Robot
from wigwag.robots.sim import SimRobot
from wigwag.ros.messages import Twist, TwistStamped
from wigwag.ros.network import loopback_config
from wigwag.ros.receipts import Receipt, match_receipts
from wigwag.sidecars import guard_beside
from wigwag.sources import open_source
from wigwag.sources.base import PacedSource, Source, SourceBase
from wigwag.sources.synthetic import SyntheticOperator
from wigwag.spec import PipelineSpec
from wigwag.types import Command, Event, Frame, Stop, Velocity

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
MEDIA = DATA / "media"
SFINGE3D = DATA / "sequences" / "sfinge3d"
ONSETS = ROOT / "benchmarks" / "labels" / "onsets.yaml"
STAGES = ("recognized", "event", "command", "robot")
GOALS = {"stop_ms_p50": 150.0, "stop_ms_p95": 250.0, "static_ms_p50": 300.0, "static_ms_p95": 500.0}
DYNAMIC_GOAL_FRAMES = 10.0
QUICK_FRAMES = 80
#: A hand set's profile: the event that puts the robot in motion before a stop is measured.
FORWARD = {"canned": "thumb_up", "finger_bits": "ok_go"}
#: The marshalling script's motion poses. Its stop poses are left out: the script reaches
#: them through a transition the deadman already stops the robot in, so no stop follows.
ARM_MAPPING_OF = {"forward": "motion", "left": "motion", "right": "motion", "slow_down": "motion"}


#: The rate a held photo plays at: the shared videos'.
HELD_FPS = 25.0


class HeldPhoto(SourceBase):
    """A photo made into a clip: ``lead`` black frames (no hand), then the photo for
    ``frames`` frames, at :data:`HELD_FPS`. Tracked as a video is (not ``stills``), as a
    camera would see a hand appear and stay."""

    def __init__(self, path: Path, *, lead: int, frames: int) -> None:
        self.name, self.fps = str(path), HELD_FPS
        self._photo = read_image(path)
        self._lead, self.frame_count, self._next = lead, lead + frames, 0

    def read(self) -> Frame | None:
        index = self._next
        if index >= (self.frame_count or 0):
            return None
        self._next += 1
        image = self._photo if index >= self._lead else np.zeros_like(self._photo)
        return Frame(t=index / HELD_FPS, index=index, image=image, source=self.name)

    def close(self) -> None:
        self._next = self.frame_count or 0


def open_instance(name: str, label: dict[str, Any]) -> Source:
    """The source of a labelled instance: the video, or the photo made into held frames."""
    if "held" in label:
        return HeldPhoto(MEDIA / name, lead=label["onset"], frames=label["held"])
    return open_source(str(MEDIA / name))


class ReceiptRobot(SimRobot):
    """The simulator, noting the frame time at which it is given each command."""

    def __init__(self) -> None:
        super().__init__()
        self.receipts: list[tuple[float, Command]] = []

    def execute(self, command: Command, t: float) -> Task | None:
        self.receipts.append((t, command))
        return super().execute(command, t)


@dataclass
class Trace:
    """Every frame's time, gestures' top name, event name and commands, as a tap sees them."""

    truth: SyntheticOperator | None = None
    rows: list[tuple[int, float, str | None, str | None, tuple[Command, ...], str | None]] = field(
        default_factory=list
    )

    def write(self, record: StageRecord) -> None:
        if record.frame is None:
            return
        top = max(record.gestures, key=lambda g: g.score).name if record.gestures else None
        pose = None if self.truth is None else self.truth.truth(record.t)
        event = None if record.event is None else record.event.name
        self.rows.append((record.frame.index, record.t, top, event, record.commands, pose))

    def close(self) -> None:
        """Nothing to release."""


class PrimedController:
    """The teleop controller with the robot kept moving until the stop gesture's event:
    before it, every frame is its profile's forward event with the operator present."""

    def __init__(self, inner: Any, forward: str, stop: str, onset_t: float) -> None:
        self.inner, self.forward, self.stop, self.released = inner, forward, stop, False
        self.onset_t = onset_t
        inner.profile = inner.profile.model_copy(update={"deadman_timeout": 1e9})

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def step(self, event: Event | None, t: float, *, operator_present: bool = True) -> list[Command]:
        shown = t >= self.onset_t and event is not None and event.name == self.stop
        self.released = self.released or shown
        if not self.released:
            event, operator_present = Event(name=self.forward, t=t, since=0.0, score=1.0), True
        return list(self.inner.step(event, t, operator_present=operator_present))


def _is(command: Command, want: str) -> bool:
    if want == "stop":
        return isinstance(command, Stop) or (
            isinstance(command, Velocity) and command.linear == 0.0 and command.angular == 0.0
        )
    return isinstance(command, Velocity) and (command.linear != 0.0 or command.angular != 0.0)


def _first(rows: list[Any], start: int, test: Any) -> int | None:
    return next((row[0] for row in rows if row[0] >= start and test(row)), None)


def delays(
    trace: Trace, receipts: list[tuple[float, Command]], *, onset: int, gesture: str, want: str
) -> dict[str, int | None]:
    """Frames from ``onset`` to each stage's first answer of ``gesture`` (None: never)."""
    rows = trace.rows
    found = {
        "recognized": _first(rows, onset, lambda r: r[2] == gesture),
        "event": _first(rows, onset, lambda r: r[3] == gesture),
    }
    after = found["event"]
    if after is None:
        # No event of the gesture: a command then is another gesture's (hand27 naming a
        # thumb down Super), not this one's.
        return {stage: None if f is None else f - onset for stage, f in found.items()} | {
            "command": None,
            "robot": None,
        }
    found["command"] = _first(rows, after, lambda r: any(_is(c, want) for c in r[4]))
    # A receipt is the command of the frame whose controller sent it (not the exit stop).
    sent = {id(c): i for i, _t, _g, _e, commands, _p in rows for c in commands}
    at_robot = [sent[id(c)] for _t, c in receipts if id(c) in sent and sent[id(c)] >= after and _is(c, want)]
    found["robot"] = min(at_robot) if at_robot else None
    return {stage: None if f is None else f - onset for stage, f in found.items()}


def _frame_ms(pipeline_summary: Any) -> float:
    stages = pipeline_summary.stage_times.percentiles_ms()
    return sum(v["p50"] for k, v in stages.items() if k != "source")


def run_video(
    name: str, hands: str, label: dict[str, Any], frames: int | None, *, prime: bool
) -> dict[str, Any]:
    """One video instance through ``hands``: its delays per stage, in frames and ms."""
    gesture = label["gesture"][hands]
    want = "stop" if label["kind"] == "stop" else "motion"
    robot, trace = ReceiptRobot(), Trace()
    with open_instance(name, label) as source:
        pipeline: Pipeline = build_pipeline(source, hands=hands, robot=robot, taps=[trace])
        if prime:
            onset_t = label["onset"] / (source.fps or 30.0)
            primed = PrimedController(pipeline.actuation.controller, FORWARD[hands], gesture, onset_t)
            pipeline.actuation.controller = primed
        summary = pipeline.run(max_frames=frames)
        pipeline.perception.estimator.close()
        fps = source.fps or 30.0
    found = delays(trace, robot.receipts, onset=label["onset"], gesture=gesture, want=want)
    data = "real photo, held" if "held" in label else "real video"
    return _instance(f"{name} ({hands})", found, fps, _frame_ms(summary), synthetic=False) | {"data": data}


def _instance(
    name: str, found: dict[str, int | None], fps: float, frame_ms: float, *, synthetic: bool
) -> dict[str, Any]:
    return {
        "instance": name,
        "synthetic": synthetic,
        "fps": fps,
        "frame_ms": round(frame_ms, 2),
        "frames": found,
        "ms": {k: None if v is None else round(1000.0 * v / fps + frame_ms, 1) for k, v in found.items()},
    }


def run_arm(frames: int | None) -> list[dict[str, Any]]:
    """Each pose change of the demo's synthetic operator through the marshalling templates."""
    robot = ReceiptRobot()
    with SyntheticOperator() as source:
        trace = Trace(truth=source)
        pipeline = build_pipeline(
            source, gestures="marshalling", robot=robot, estimator="passthrough", taps=[trace]
        )
        summary = pipeline.run(max_frames=frames)
        fps = source.fps
    frame_ms, out, previous = _frame_ms(summary), [], None
    for index, _t, _top, _event, _commands, pose in trace.rows:
        if pose is not None and pose != previous and pose in ARM_MAPPING_OF:
            found = delays(trace, robot.receipts, onset=index, gesture=pose, want=ARM_MAPPING_OF[pose])
            out.append(_instance(f"synthetic {pose} at frame {index}", found, fps, frame_ms, synthetic=True))
        if pose is not None:
            previous = pose
    return out


def run_dynamic(quick: bool, *, online: bool = True) -> list[dict[str, Any]]:
    """Frames after each held-apart gesture's end at which the live (online) spotter reports it."""
    spotter, test = dynamic_spotter(quick, online=online)
    return dynamic_instances(spotter, test)[0]


def dynamic_spotter(quick: bool, *, online: bool = True) -> tuple[Any, list[Any]]:
    """A frame spotter trained as ``train --recordings`` does (``online`` False: with the
    constructor's defaults, as before online spotting), and the recordings held apart."""
    from wigwag.learn.sequences import read_sfinge3d_dictionary, read_sfinge3d_recordings
    from wigwag.learn.spotting.frames import held_apart_recordings, spotter_training_streams
    from wigwag.recognizers.spotting.frames import FrameSpotter

    recordings = read_sfinge3d_recordings(SFINGE3D)
    train, test = held_apart_recordings(recordings, "blocked")
    dictionary = None if quick else read_sfinge3d_dictionary(SFINGE3D)
    if quick:
        train, test = train[:4], test[:1]
    spotter = FrameSpotter(**(TRAINED_SPOTTER_OPTIONS if online else {}))
    spotter.fit(*spotter_training_streams(dictionary, train, none_label=spotter.none_label))
    return spotter, test


def dynamic_instances(spotter: Any, recordings: list[Any]) -> tuple[list[dict[str, Any]], list[list[Any]]]:
    """Per true gesture of ``recordings``, the frames after its end at which ``spotter``, fed
    live, reported it (SFINGE3D's rule: label right, start in [start - 20, end]); and per
    recording, the detections reported live."""
    from wigwag.learn.sequences import SFINGE3D_DYNAMIC

    out, spotted = [], []
    for recording in recordings:
        reported = live_reports(spotter, recording.frames)
        spotted.append([d for _, d in reported])
        used: set[int] = set()
        for name, start, end in recording.truth:
            match = next(
                (
                    (i, at)
                    for i, (at, d) in enumerate(reported)
                    if i not in used and d.name == name and start - 20 <= d.start <= end
                ),
                None,
            )
            if match is not None:
                used.add(match[0])
            out.append(
                {
                    "instance": f"{recording.name} {name} {start}-{end}",
                    "dynamic": name in SFINGE3D_DYNAMIC,
                    "frames_after_end": None if match is None else match[1] - end,
                }
            )
    return out, spotted


def live_reports(spotter: Any, frames: np.ndarray) -> list[tuple[int, Any]]:
    """(frame index at which ``update`` reported it, detection) for one recording fed live;
    those ``finish`` gives are counted at the last frame plus the spotter's latency."""
    spotter.reset()
    reported = [
        (index, found) for index, row in enumerate(frames) if (found := spotter.update(row)) is not None
    ]
    return reported + [(len(frames) - 1 + spotter.latency, d) for d in spotter.finish()]


def _pct(values: list[float], q: float) -> float | None:
    return round(float(np.percentile(values, q)), 1) if values else None


def summarize(kind: str, instances: list[dict[str, Any]]) -> dict[str, Any]:
    """Per-stage p50 / p95 in frames and ms over ``instances``, and how many never got there."""
    result: dict[str, Any] = {}
    for stage in STAGES:
        frames = [i["frames"][stage] for i in instances if i["frames"][stage] is not None]
        ms = [i["ms"][stage] for i in instances if i["ms"][stage] is not None]
        result[f"{kind}_{stage}_frames_p50"] = _pct(frames, 50)
        result[f"{kind}_{stage}_frames_p95"] = _pct(frames, 95)
        result[f"{kind}_{stage}_ms_p50"] = _pct(ms, 50)
        result[f"{kind}_{stage}_ms_p95"] = _pct(ms, 95)
    robot_ms = [i["ms"]["robot"] for i in instances if i["ms"]["robot"] is not None]
    result[f"{kind}_ms_p50"], result[f"{kind}_ms_p95"] = _pct(robot_ms, 50), _pct(robot_ms, 95)
    result[f"{kind}_instances"] = len(instances)
    result[f"{kind}_missed"] = len(instances) - len(robot_ms)
    return result


# --- On the wire (--dds) -----------------------------------------------------------------

#: The issue's goals, for the command's arrival on the wire (``--dds``).
WIRE_GOALS = {
    "stop_wire_ms_p50": 150.0,
    "stop_wire_ms_p95": 250.0,
    "static_wire_ms_p50": 300.0,
    "static_wire_ms_p95": 500.0,
}


class _StampingWriter:
    """A Twist writer that notes, on the machine's monotonic clock, when each Twist is
    handed to DDS, with the two components a base obeys."""

    def __init__(self, inner: Any, sent: list[tuple[float, float, float]]) -> None:
        self.inner, self.sent = inner, sent

    @property
    def subscriber_count(self) -> int:
        return int(self.inner.subscriber_count)

    def publish(self, message: Any) -> None:
        twist = message.twist if isinstance(message, TwistStamped) else message
        self.sent.append((time.monotonic(), twist.linear.x, twist.angular.z))
        self.inner.publish(message)


class _StampingLink:
    """The robot's DDS link, its Twist writers stamping what they send."""

    def __init__(self, inner: Any, sent: list[tuple[float, float, float]]) -> None:
        self.inner, self.sent = inner, sent

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def writer(self, topic: str, msg_type: Any) -> Any:
        writer = self.inner.writer(topic, msg_type)
        return _StampingWriter(writer, self.sent) if msg_type in (Twist, TwistStamped) else writer


class WireRobot(Ros2Robot):
    """The ROS 2 robot back end, noting each command it is given (with its frame time, as
    :class:`ReceiptRobot` does), which of its Twists each command sent (``twists_of``, by
    the command's id) and when each Twist went to DDS (``sent``: monotonic time, linear,
    angular). Otherwise the robot ``wigwag run --robot ros2`` drives."""

    def __init__(self, **options: Any) -> None:
        self.sent: list[tuple[float, float, float]] = []
        self.receipts: list[tuple[float, Command]] = []
        self.twists_of: dict[int, range] = {}
        super().__init__(**options)

    def _open_link(self, backend: str, topics: Any, discovery: Any) -> Any:  # type: ignore[override]
        return _StampingLink(Ros2Robot._open_link(backend, topics, discovery), self.sent)

    def execute(self, command: Command, t: float) -> Task | None:
        before = len(self.sent)
        task = super().execute(command, t)
        self.receipts.append((t, command))
        self.twists_of[id(command)] = range(before, len(self.sent))
        return task


class DuePacedSource(PacedSource):
    """A recording played at its own rate (``wigwag run --realtime``), noting when each
    frame was due (``due``, by index): the monotonic time the first frame was handed out
    plus the frame's media time since the first's; what a camera at that rate would keep."""

    def __init__(self, source: Any) -> None:
        self._first_wall: float | None = None
        self._first_media: float | None = None
        self.due: dict[int, float] = {}
        super().__init__(source, clock=self._reading)

    def _reading(self) -> float:
        now = time.monotonic()
        self._first_wall = now if self._first_wall is None else self._first_wall
        return now

    def read(self) -> Any:
        frame = super().read()
        if frame is not None and self._first_wall is not None:
            self._first_media = frame.t if self._first_media is None else self._first_media
            self.due[frame.index] = self._first_wall + frame.t - self._first_media
        return frame


def _measured(robot: WireRobot, trace: Trace, after: int, want: str) -> Command | None:
    """The command ``delays`` times at the robot: the first ``want`` one of a frame from
    ``after`` on (the exit stop excluded)."""
    sent = {id(c): i for i, _t, _g, _e, commands, _p in trace.rows for c in commands}
    return next((c for _t, c in robot.receipts if sent.get(id(c), -1) >= after and _is(c, want)), None)


def _ms(seconds: float | None) -> float | None:
    return None if seconds is None else round(1000.0 * seconds, 2)


def _exit_twist(robot: WireRobot, trace: Trace) -> int | None:
    """Index in ``robot.sent`` of the first Twist sent after the last frame's commands: the
    exit stop at the end of input."""
    frame_commands = {id(c) for row in trace.rows for c in row[4]}
    last = max((robot.twists_of[i].stop for i in frame_commands if i in robot.twists_of), default=0)
    return last if last < len(robot.sent) else None


def wire_figures(
    robot: WireRobot,
    trace: Trace,
    arrivals: dict[str, list[Receipt]],
    due: dict[int, float],
    *,
    onset: int,
    fps: float,
    want: str,
    found: dict[str, int | None],
) -> dict[str, Any]:
    """An instance's delays on the wire: the onset frame's due time to the measured Twist's
    publication and its arrival in the other process, on ``cmd_vel_in`` (the robot's own
    write, one leg) and on ``cmd_vel`` (through the guard); every Twist's hop; the exit
    stop's arrival. ``found``: the instance's frames from :func:`delays`."""
    at_guard = match_receipts(robot.sent, arrivals["cmd_vel_in"])
    at_base = match_receipts(robot.sent, arrivals["cmd_vel"])
    after = onset + (found["event"] if found["event"] is not None else 0)
    command = _measured(robot, trace, after, want)
    index = robot.twists_of[id(command)][0] if command is not None and robot.twists_of[id(command)] else None
    start = due.get(onset)
    figures: dict[str, Any] = {"publish_ms": None, "wire_ms": None, "hop_ms": None, "first_leg_ms": None}
    if index is not None and start is not None:
        published, base, guard = robot.sent[index][0], at_base[index], at_guard[index]
        figures["publish_ms"] = _ms(published - start)
        figures["wire_ms"] = _ms(None if base is None else base.at - start)
        figures["hop_ms"] = _ms(None if base is None else base.at - published)
        figures["first_leg_ms"] = _ms(None if guard is None else guard.at - published)
    wire_frames = None if figures["wire_ms"] is None else math.floor(figures["wire_ms"] * fps / 1000.0)
    # The last frame the pipeline took (the read-ahead may have read one more).
    exit_index, last_due = _exit_twist(robot, trace), due.get(trace.rows[-1][0]) if trace.rows else None
    exit_arrival = None if exit_index is None else at_base[exit_index]
    return {
        **figures,
        "frames": {**found, "wire": wire_frames},
        "exit": {
            "arrived": exit_arrival is not None,
            "zero": exit_arrival is not None and exit_arrival.zero,
            "ms_after_last_frame_due": None
            if exit_arrival is None or last_due is None
            else _ms(exit_arrival.at - last_due),
        },
        "twists_sent": len(robot.sent),
        "twists_lost": sum(a is None for a in at_base),
        "hops_ms": [_ms(a.at - s[0]) for s, a in zip(robot.sent, at_base, strict=True) if a is not None],
        "first_leg_hops_ms": [
            _ms(a.at - s[0]) for s, a in zip(robot.sent, at_guard, strict=True) if a is not None
        ],
    }


def run_wire(
    name: str, hands: str, label: dict[str, Any], frames: int | None, *, prime: bool
) -> dict[str, Any]:
    """One video instance as ``wigwag run --robot ros2 --realtime`` drives it: played at its
    own rate into the ROS 2 robot over DDS (``CYCLONEDDS_URI`` and ``ROS_DOMAIN_ID`` as the
    environment has them), its Twists going to ``cmd_vel_in`` and a guard in a process of
    its own relaying them to ``cmd_vel``, while another process (``TwistReceipts``) reads
    both topics and stamps each Twist's arrival. Primed as :func:`run_video` does."""
    from wigwag.ros.names import resolve_topic
    from wigwag.ros.receipts import TwistReceipts

    gesture = label["gesture"][hands]
    want = "stop" if label["kind"] == "stop" else "motion"
    namespace = f"/wigwag_latency_{uuid.uuid4().hex[:8]}"
    spec = PipelineSpec.of(robot="ros2", options={"namespace": namespace, "backend": "dds"}, hands=hands)
    trace = Trace()
    with TwistReceipts(("cmd_vel_in", "cmd_vel"), namespace=namespace) as listener:
        before, child, after = listener.clock_bracket()
        with guard_beside(spec) as (driven, guard):
            robot = WireRobot(**driven.robot.options)
            try:
                if guard is not None:
                    guard.wait_relaying(robot)
                if not listener.wait_for_publishers(timeout=20.0):
                    raise RuntimeError(f"nothing published on {namespace}/cmd_vel(_in) within 20 s")
            except BaseException:
                robot.close(0.0)
                raise
            with DuePacedSource(open_instance(name, label)) as source:
                pipeline = build_pipeline(source, driven, robot=robot, taps=[trace])
                fps = source.fps or 30.0
                if prime:
                    onset_t = label["onset"] / fps
                    primed = PrimedController(pipeline.actuation.controller, FORWARD[hands], gesture, onset_t)
                    pipeline.actuation.controller = primed
                summary = pipeline.run(max_frames=frames)
                pipeline.perception.estimator.close()
            arrived = listener.stop()
    topics = {key: resolve_topic(key, namespace=namespace) for key in ("cmd_vel_in", "cmd_vel")}
    arrivals = {key: [r for r in arrived if r.topic == topic] for key, topic in topics.items()}
    found = delays(trace, robot.receipts, onset=label["onset"], gesture=gesture, want=want)
    figures = wire_figures(
        robot, trace, arrivals, source.due, onset=label["onset"], fps=fps, want=want, found=found
    )
    return {
        "instance": f"{name} ({hands}), on the wire",
        "synthetic": False,
        "fps": fps,
        "frame_ms": round(_frame_ms(summary), 2),
        **figures,
        "clock": {"shared": before <= child <= after, "bracket_ms": _ms(after - before)},
    }


def summarize_wire(by_kind: dict[str, list[dict[str, Any]]]) -> dict[str, Any]:
    """p50 / p95 of onset → wire per kind, and of every Twist's hop over all instances."""
    result: dict[str, Any] = {}
    for kind, instances in by_kind.items():
        for figure in ("wire_ms", "publish_ms"):
            values = [i[figure] for i in instances if i[figure] is not None]
            name = figure.removesuffix("_ms")
            result[f"{kind}_{name}_ms_p50"], result[f"{kind}_{name}_ms_p95"] = (
                _pct(values, 50),
                _pct(values, 95),
            )
        frames = [i["frames"]["wire"] for i in instances if i["frames"]["wire"] is not None]
        result[f"{kind}_wire_frames_p50"], result[f"{kind}_wire_frames_p95"] = (
            _pct(frames, 50),
            _pct(frames, 95),
        )
        result[f"{kind}_wire_missed"] = sum(i["wire_ms"] is None for i in instances)
    every = [i for instances in by_kind.values() for i in instances]
    hops = [h for i in every for h in i["hops_ms"]]
    legs = [h for i in every for h in i["first_leg_hops_ms"]]
    result.update(
        wire_hop_ms_p50=_pct(hops, 50),
        wire_hop_ms_p95=_pct(hops, 95),
        wire_first_leg_ms_p50=_pct(legs, 50),
        wire_first_leg_ms_p95=_pct(legs, 95),
        wire_twists=f"{len(hops)} / {sum(i['twists_sent'] for i in every)} arrived",
        wire_exit_stops=f"{sum(i['exit']['zero'] for i in every)} / {len(every)} arrived",
        wire_clock_shared=all(i["clock"]["shared"] for i in every),
        wire="rt/cmd_vel over DDS on loopback (lo, no multicast), through the run's guard process, "
        "read in another process; the source at its own rate",
    )
    return result


def run_wire_kinds(labels: dict[str, Any], frames: int | None) -> dict[str, list[dict[str, Any]]]:
    """Every stop and static instance of ``labels`` on the wire, on loopback DDS (a random
    domain unless ``ROS_DOMAIN_ID`` is set)."""
    os.environ["CYCLONEDDS_URI"] = loopback_config()
    os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 200)))
    by_kind: dict[str, list[dict[str, Any]]] = {"stop": [], "static": []}
    for name, label in labels.items():
        for hands in label["gesture"]:
            by_kind[label["kind"]].append(run_wire(name, hands, label, frames, prime=label["kind"] == "stop"))
    return by_kind


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help=f"{QUICK_FRAMES} frames a video, a small spotter; no goal"
    )
    parser.add_argument(
        "--json", default=None, help="write the figures to this file as one object ('-': stdout)"
    )
    parser.add_argument(
        "--dds",
        action="store_true",
        help="also play the videos at their own rate into the ROS 2 robot over loopback DDS and "
        "time each Twist's arrival on rt/cmd_vel in another process",
    )
    args = parser.parse_args()
    needed = [
        MEDIA / "videos" / "open_hand.mp4",
        MEDIA / "videos" / "thumbs_up.mp4",
        SFINGE3D / "Sequences_dev",
    ]
    if missing := [str(p) for p in needed if not p.exists()]:
        print(f"skipped: {', '.join(missing)} absent")
        return 0
    started, load = time.perf_counter(), os.getloadavg()[0]
    frames = QUICK_FRAMES if args.quick else None
    labels = yaml.safe_load(ONSETS.read_text(encoding="utf-8"))
    by_kind: dict[str, list[dict[str, Any]]] = {"stop": [], "static": []}
    for name, label in labels.items():
        for hands in label["gesture"]:
            by_kind[label["kind"]].append(
                run_video(name, hands, label, frames, prime=label["kind"] == "stop")
            )
    by_kind["arm"] = run_arm(None if not args.quick else 150)
    dynamic = run_dynamic(args.quick)
    wire = run_wire_kinds(labels, frames) if args.dds else {}
    result: dict[str, Any] = {}
    for kind, instances in by_kind.items():
        result.update(summarize(kind, instances))
    if wire:
        result.update(summarize_wire(wire))
        result["wire_by_instance"] = {
            i["instance"]: {k: i[k] for k in ("wire_ms", "publish_ms", "hop_ms")}
            | {"frames": i["frames"]["wire"]}
            for instances in wire.values()
            for i in instances
        }
    after = [d["frames_after_end"] for d in dynamic if d["dynamic"] and d["frames_after_end"] is not None]
    every = [d["frames_after_end"] for d in dynamic if d["frames_after_end"] is not None]
    result.update(
        dynamic_frames_after_end_p50=_pct(after, 50),
        dynamic_frames_after_end_p95=_pct(after, 95),
        dynamic_reported_before_end=sum(a < 0 for a in after),
        dynamic_spotter_options=TRAINED_SPOTTER_OPTIONS,
        dynamic_found=f"{len(after)} / {sum(d['dynamic'] for d in dynamic)}",
        all_spotted_frames_after_end_p50=_pct(every, 50),
        all_spotted_found=f"{len(every)} / {len(dynamic)}",
        arm_synthetic=True,
        quick=args.quick,
        load_average_1min_before=round(load, 2),
        load_average_1min_after=round(os.getloadavg()[0], 2),
        cores=os.cpu_count(),
        seconds=round(time.perf_counter() - started, 1),
        dds=args.dds,
        instances={**by_kind, "dynamic": dynamic, **{f"{k}_wire": v for k, v in wire.items()}},
    )
    missed = [] if args.quick else _missed(result)
    text = json.dumps(result, indent=1)
    if args.json == "-":
        print(text)
    else:
        brief = {k: v for k, v in result.items() if k != "instances"}
        print(json.dumps(brief, indent=1))
        if args.json:
            Path(args.json).write_text(text + "\n", encoding="utf-8")
    for goal in missed:
        print(f"goal missed: {goal}", file=sys.stderr)
    return 1 if missed else 0


def _missed(result: dict[str, Any]) -> list[str]:
    goals = {**GOALS, **(WIRE_GOALS if result["dds"] else {})}
    missed = [
        f"{key} {result[key]} > {goal:g} ms"
        for key, goal in goals.items()
        if result[key] is None or result[key] > goal
    ]
    dynamic = result["dynamic_frames_after_end_p50"]
    if dynamic is None or dynamic > DYNAMIC_GOAL_FRAMES:
        missed.append(f"dynamic_frames_after_end_p50 {dynamic} > {DYNAMIC_GOAL_FRAMES:g}")
    return missed


if __name__ == "__main__":
    sys.exit(main())
