"""Wires the stages together and times each one.

``Pipeline.run`` reads frames until the source ends (or ``max_frames``), and per frame:
estimator → operator tracker → recognizer → filter → controller → robot, then draws the
overlay for any sinks and writes one JSON line to the log. However the loop ends (end of
input, a closed window, an exception, Ctrl-C, SIGTERM or SIGHUP through the CLI), the
controller's final zero command is sent to the robot and logged: the robot is always left
stopped.

With ``watchdog`` seconds set (the CLI sets it for live sources and robots that move in
real time), a :class:`~wigwag.watchdog.FrameWatchdog` sends the robot one stop when no frame
has arrived for that long, whatever the source or a stage is doing; the
log gets a ``"reason": "stall"`` line and the controller starts again from rest.

Memory stays flat however long a run lasts: the summary keeps running statistics (stage
durations in a fixed histogram, counts) and the latest events only.
"""

from __future__ import annotations

import json
import logging
import math
import re
import threading
import time
from collections import Counter, deque
from collections.abc import Callable, Iterator, Sequence
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Protocol

import numpy as np

from wigwag import progress
from wigwag.codec.log_lines import exit_log_line, log_line, stall_log_line
from wigwag.latency import DelayTracker, LabelledOnset, RunDelays
from wigwag.robots import Robot
from wigwag.robots.base import KnowsMap, TravelsDistance
from wigwag.robots.grid import OccupancyGrid
from wigwag.shutdown import signals_deferred
from wigwag.sources import Source
from wigwag.sources.prefetch import ReadAhead
from wigwag.stages import Actuation, Controller, Perception, StageClock
from wigwag.types import Command, Event, Frame, Gesture, Skeleton, Stop, command_as_dict
from wigwag.viz import OverlayInfo, blank_canvas, draw_overlay
from wigwag.watchdog import FrameWatchdog

__all__ = [
    "STAGES",
    "Controller",
    "FrameSink",
    "Pipeline",
    "RunOutputs",
    "RunSummary",
    "StageRecord",
    "StageTap",
    "StageTimes",
    "robot_seen",
]

logger = logging.getLogger(__name__)

STAGES = (
    "source",
    "estimator",
    "tracking",
    "recognizer",
    "filter",
    "controller",
    "robot",
    "latency",
    "taps",
    "overlay",
    "sinks",
)


class FrameSink(Protocol):
    """Where annotated frames go (a video file, a window). ``False`` from write ends the run."""

    def write(self, image: np.ndarray) -> bool | None: ...

    def close(self) -> None: ...


#: Upper edges of the stage-duration bins: 1 µs to 100 s, 100 bins a decade (each 2.3 %
#: wide), so percentiles are good to about 1 % in constant memory however long a run is.
_BIN_EDGES_S: tuple[float, ...] = tuple(10.0 ** (k / 100) for k in range(-600, 201))


def _bin(seconds: float) -> int:
    """``bisect_left(_BIN_EDGES_S, seconds)``, from the logarithm: the bisection's ten
    comparisons are a measurable part of a stage's cost, since every stage adds one."""
    if not seconds > _BIN_EDGES_S[0]:  # NaN as well: it sorts first
        return 0
    if seconds > _BIN_EDGES_S[-1]:
        return len(_BIN_EDGES_S)
    index = min(max(math.ceil(100 * math.log10(seconds)) + 600, 1), len(_BIN_EDGES_S) - 1)
    # The logarithm can round across an edge; the edges themselves decide.
    if _BIN_EDGES_S[index] < seconds:
        return index + 1
    if _BIN_EDGES_S[index - 1] >= seconds:
        return index - 1
    return index


@dataclass
class StageTimes:
    """Per-stage durations as running statistics: a count per log-spaced bin.

    A run of a week costs the same memory as a run of a second.
    """

    counts: dict[str, list[int]] = field(
        default_factory=lambda: {stage: [0] * (len(_BIN_EDGES_S) + 1) for stage in STAGES}
    )

    def add(self, stage: str, seconds: float) -> None:
        self.counts[stage][_bin(seconds)] += 1

    def count(self, stage: str) -> int:
        return sum(self.counts[stage])

    def percentile(self, stage: str, q: float) -> float:
        """The ``q``-th percentile (0–100) of a stage's durations in seconds, interpolated
        geometrically inside its bin; NaN when the stage never ran."""
        bins = self.counts[stage]
        n = sum(bins)
        if n == 0:
            return math.nan
        rank = q / 100 * n
        seen = 0
        for index, count in enumerate(bins):
            if count and seen + count >= rank:
                low = _BIN_EDGES_S[index - 1] if index > 0 else _BIN_EDGES_S[0] / 10**0.01
                high = _BIN_EDGES_S[index] if index < len(_BIN_EDGES_S) else low
                return float(low * (high / low) ** ((rank - seen) / count))
            seen += count
        return _BIN_EDGES_S[-1]

    def percentiles_ms(self) -> dict[str, dict[str, float]]:
        """``{stage: {"p50": ms, "p95": ms, "n": count}}`` for the stages that ran."""
        return {
            stage: {
                "p50": self.percentile(stage, 50) * 1e3,
                "p95": self.percentile(stage, 95) * 1e3,
                "n": self.count(stage),
            }
            for stage in self.counts
            if self.count(stage)
        }


#: How many event onsets a summary lists (the latest); ``event_count`` counts them all.
SUMMARY_EVENTS = 1000

#: Media seconds the overlay keeps showing why the automaton refused an input: one frame
#: is too short to read.
REFUSAL_SHOWN_SECONDS = 2.0

_DECIMAL = re.compile(r"\d+\.\d+")


def refusal_kind(reason: str) -> str:
    """A refusal's reason without its measured numbers ("cool-down: 1.2 s left" becomes
    "cool-down: … s left"), so that the summary counts refusals of one kind together."""
    return _DECIMAL.sub("…", reason)


@dataclass
class RunSummary:
    frames: int = 0
    media_seconds: float = 0.0
    wall_seconds: float = 0.0
    operator_frames: int = 0
    gesture_frames: Counter[str] = field(default_factory=Counter)
    #: The latest event onsets (t, name), at most SUMMARY_EVENTS of them.
    events: deque[tuple[float, str]] = field(default_factory=lambda: deque(maxlen=SUMMARY_EVENTS))
    event_count: int = 0
    #: Times the frame watchdog stopped the robot because frames stopped coming.
    stalls: int = 0
    command_counts: Counter[str] = field(default_factory=Counter)
    final_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    distance: float = 0.0
    #: Whether the robot knows where it went (the simulator); the log and ROS 2 robots do not.
    pose_known: bool = True
    stage_times: StageTimes = field(default_factory=StageTimes)
    #: Inputs the automaton refused, by kind of reason (see :func:`refusal_kind`).
    refusals: Counter[str] = field(default_factory=Counter)
    #: The automaton's state when the run ended (None without an automaton), and the
    #: action it was still waiting for then (cancelled on the way out), if any.
    automaton_state: str | None = None
    automaton_pending: str | None = None
    latency: RunDelays = field(default_factory=RunDelays)

    @property
    def fps(self) -> float:
        return self.frames / self.wall_seconds if self.wall_seconds > 0 else 0.0

    def as_dict(self) -> dict[str, Any]:
        return {
            "frames": self.frames,
            "media_seconds": round(self.media_seconds, 3),
            "wall_seconds": round(self.wall_seconds, 3),
            "fps": round(self.fps, 2),
            "operator_frames": self.operator_frames,
            "gesture_frames": dict(self.gesture_frames),
            "events": [{"t": round(t, 3), "name": name} for t, name in self.events],
            "event_count": self.event_count,
            "stalls": self.stalls,
            "commands": dict(self.command_counts),
            "final_pose": {"x": self.final_pose[0], "y": self.final_pose[1], "yaw": self.final_pose[2]},
            "distance_m": round(self.distance, 3),
            "pose_known": self.pose_known,
            "stages_ms": self.stage_times.percentiles_ms(),
            "refusals": {
                "count": sum(self.refusals.values()),
                "reasons": [{"reason": r, "count": n} for r, n in self.refusals.most_common()],
            },
            "automaton": None
            if self.automaton_state is None
            else {"state": self.automaton_state, "pending": self.automaton_pending},
            "latency": self.latency.as_dict(),
        }


def _others(skeletons: Sequence[Skeleton], operator: Skeleton | None) -> tuple[Skeleton, ...]:
    """Everyone but the operator (the tracker returns a masked copy, so match by position)."""
    if operator is None or not skeletons:
        return tuple(skeletons)

    def distance(skeleton: Skeleton) -> float:
        if skeleton.layout != operator.layout:
            return np.inf
        gaps = np.abs(skeleton.points[:, :2] - operator.points[:, :2])
        return float(np.nanmean(gaps)) if np.isfinite(gaps).any() else np.inf

    closest = min(range(len(skeletons)), key=lambda i: distance(skeletons[i]))
    return tuple(s for i, s in enumerate(skeletons) if i != closest)


@dataclass(frozen=True, eq=False, kw_only=True)
class StageRecord:
    """What every stage produced for one frame, as taps (a bag recorder, a publisher) see it.

    ``commands`` are those sent this frame; ``automaton`` the sequencer's report (state, accepted or refused
    input, ended tasks) when the controller is one, else None. On the final record of a run (``final``) the
    frame is None and the commands are the exit stop. ``pose`` is the robot's (x, y, yaw) after the frame's
    commands when it reports one (the simulator; a ROS 2 or log robot does not), ``world`` what it knows of
    its map (updated in place) with a version that grows with every change, when it has one. ``latency`` is
    the delay of an event that began on this frame (its log line's ``latency``), or None; ``operator_events``
    the tracker's events (its log line's, see :class:`~wigwag.stages.Perceived`).
    """

    t: float
    frame: Frame | None = None
    skeletons: tuple[Skeleton, ...] = ()
    operator: Skeleton | None = None
    gestures: tuple[Gesture, ...] = ()
    event: Event | None = None
    commands: tuple[Command, ...] = ()
    automaton: dict[str, Any] | None = None
    final: bool = False
    pose: tuple[float, float, float] | None = None
    world: tuple[OccupancyGrid, int] | None = None
    latency: dict[str, Any] | None = None
    operator_events: tuple[dict[str, Any], ...] = ()


def robot_seen(robot: Robot) -> tuple[tuple[float, float, float] | None, tuple[OccupancyGrid, int] | None]:
    """The robot's pose and known map for a :class:`StageRecord` (``pose``, ``world``),
    where it has them."""
    pose = None
    if isinstance(robot, TravelsDistance):
        state = robot.state
        pose = (state.x, state.y, state.yaw)
    return pose, robot.known_map() if isinstance(robot, KnowsMap) else None


class StageTap(Protocol):
    """Receives a :class:`StageRecord` per frame (and one final record); closed at the end."""

    def write(self, record: StageRecord) -> None: ...

    def close(self) -> None: ...


@dataclass(frozen=True, kw_only=True)
class RunOutputs:
    """What a :class:`Pipeline` does besides driving the robot: ``sinks`` for the annotated
    frames (drawn with the overlay's ``banner`` and the robot's ``minimap``, when given),
    ``taps`` that see every stage's :class:`StageRecord`, the JSON-lines log at
    ``log_path``, the frame ``watchdog``'s timeout (wall seconds without a frame before
    the robot is sent a stop; None: no watchdog), and the source's labelled ``onsets``."""

    sinks: Sequence[FrameSink] = ()
    taps: Sequence[StageTap] = ()
    log_path: Path | None = None
    banner: str | None = None
    minimap: Callable[[], np.ndarray] | None = None
    watchdog: float | None = None
    onsets: Sequence[LabelledOnset] = ()


class Pipeline:
    """One run of the arm-gesture teleoperation pipeline over one source.

    The stages run as a :class:`~wigwag.stages.Perception` (``perception``: estimator to
    event) and an :class:`~wigwag.stages.Actuation` (``actuation``: controller and robot);
    the pipeline adds the source loop, the ``outputs`` (sinks, taps, the log), the frame
    watchdog and the summary. With ``prefetch`` frames (1 or 2) the source is read on a
    thread of its own while the stages run (:class:`~wigwag.sources.prefetch.ReadAhead`:
    a file's frames all, in order; a camera's newest only), ended with each run; 0 reads
    it between frames.
    """

    def __init__(
        self,
        source: Source,
        perception: Perception,
        actuation: Actuation,
        outputs: RunOutputs | None = None,
        *,
        prefetch: int = 0,
    ) -> None:
        self.source = source
        newest_only = bool(getattr(source, "newest_only", False))
        self._read_ahead = ReadAhead(source, prefetch, newest_only=newest_only) if prefetch else None
        self.perception = perception
        self.actuation = actuation
        self.outputs = RunOutputs() if outputs is None else outputs
        self._run_started = time.perf_counter()
        # The robot is driven from the loop and, during a stall, from the watchdog's thread.
        self._robot_lock = threading.Lock()
        self._last_t = 0.0
        self._running = False
        self._stall: tuple[float, float] | None = None  # (t of the stop, seconds without a frame)
        self._refusal: tuple[float, str] | None = None  # (t, reason) of the latest refusal

    def run(
        self, *, max_frames: int | None = None, on_frame: Callable[[int], None] | None = None
    ) -> RunSummary:
        """Run until the source ends or ``max_frames`` frames; ``on_frame`` is called with
        the number of frames done after each one. The frames done (of the source's
        ``frame_count`` when it has one), the rate and the events so far go to the
        installed :mod:`wigwag.progress` reporter."""
        with progress.task("frames", total=self._expected_frames(max_frames)) as bar:
            return self._run(max_frames, on_frame, bar)

    def _expected_frames(self, max_frames: int | None) -> int | None:
        known = getattr(self.source, "frame_count", None)
        known = known if isinstance(known, int) and known > 0 else None
        if max_frames is None or known is None:
            return known if max_frames is None else max_frames
        return min(max_frames, known)

    def _run(
        self, max_frames: int | None, on_frame: Callable[[int], None] | None, bar: progress.ProgressReporter
    ) -> RunSummary:
        reporting = progress.is_reporting()
        summary = RunSummary()
        times = summary.stage_times
        wall_start = self._run_started = time.perf_counter()
        self._last_t = 0.0
        self._refusal = None
        self._running = True
        self._delays = DelayTracker.for_run(self.perception, self.actuation, self.outputs, summary.latency)
        with ExitStack() as stack:
            log: IO[str] | None = None
            if self.outputs.log_path is not None:
                self.outputs.log_path.parent.mkdir(parents=True, exist_ok=True)
                # Line-buffered: a run that is killed keeps every line up to its last frame.
                log = stack.enter_context(self.outputs.log_path.open("w", encoding="utf-8", buffering=1))
            watchdog = None
            if self.outputs.watchdog is not None:
                watchdog = stack.enter_context(FrameWatchdog(self.outputs.watchdog, self._stalled))
            # The deadman counts from a frame's arrival (from the source, not the read-ahead).
            read = stack.enter_context(self._reading(None if watchdog is None else watchdog.frame_arrived))
            try:
                while max_frames is None or summary.frames < max_frames:
                    started = time.perf_counter()
                    frame = read()
                    times.add("source", time.perf_counter() - started)
                    self._after_stall(summary, log)
                    if frame is None:
                        break
                    # A frame is done whole or not at all: a signal during it is acted on
                    # after it, so the log and a recording agree on the last frame.
                    with signals_deferred():
                        keep_going = self._step(frame, summary, log)
                    summary.frames += 1
                    if on_frame is not None:
                        on_frame(summary.frames)
                    if reporting:
                        elapsed = time.perf_counter() - wall_start
                        fps = round(summary.frames / elapsed, 1) if elapsed > 0 else 0.0
                        bar.advance(fps=fps, events=summary.event_count)
                    if not keep_going:
                        logger.info("stopped by the viewer at frame %d", frame.index)
                        break
            finally:
                # Whatever ended the loop, the robot is left stopped; a signal arriving now waits until it is.
                with signals_deferred():
                    if watchdog is not None:
                        watchdog.stop()
                    self._after_stall(summary, log)
                    self._finish(summary, log)
        summary.wall_seconds = time.perf_counter() - wall_start
        summary.media_seconds = self._last_t
        state = self.actuation.robot.state
        summary.final_pose = (state.x, state.y, state.yaw)
        robot = self.actuation.robot
        summary.distance = float(robot.distance_travelled()) if isinstance(robot, TravelsDistance) else 0.0
        summary.pose_known = isinstance(robot, TravelsDistance)
        return summary

    @contextmanager
    def _reading(self, arrived: Callable[[], None] | None) -> Iterator[Callable[[], Frame | None]]:
        """The source's ``read``, or the read-ahead's while its thread runs; ``arrived``
        is called as each frame comes from the source."""
        if self._read_ahead is not None:
            # An estimator's work on one frame alone (MediaPipe's RGB image) goes ahead too.
            prepare = getattr(self.perception.estimator, "prepare", None)
            with self._read_ahead.running(arrived=arrived, prepare=prepare) as ahead:
                yield ahead.read
            return

        def read() -> Frame | None:
            frame = self.source.read()
            if frame is not None and arrived is not None:
                arrived()
            return frame

        yield read

    def _finish(self, summary: RunSummary, log: IO[str] | None) -> None:
        """Stop the robot, then write the log's exit line and the taps' final record, and
        release the estimator. The exit line is written even when closing the robot or the
        controller fails (with the closing commands that did go out), and before the
        estimator is released, whose failure must not cost the log its last line."""
        last_t = self._last_t
        try:
            with self._robot_lock:
                self._running = False
                self.actuation.close(last_t)
        finally:
            try:
                self._write_exit(summary, log, last_t)
            finally:
                self.perception.close()

    def _write_exit(self, summary: RunSummary, log: IO[str] | None, last_t: float) -> None:
        final = self.actuation.closing
        report = self.actuation.controller.report
        summary.command_counts.update(command_as_dict(c)["type"] for c in final)
        automaton_state = None if report is None else str(report.state)
        summary.automaton_state = automaton_state
        summary.automaton_pending = None if report is None else report.pending
        if log is not None:
            log.write(json.dumps(exit_log_line(last_t, final, automaton_state)) + "\n")
            log.flush()
        automaton = None if automaton_state is None else {"state": automaton_state}
        if not self.outputs.taps:
            return
        pose, world = self._robot_seen()
        for tap in self.outputs.taps:
            tap.write(
                StageRecord(
                    t=last_t, commands=tuple(final), automaton=automaton, final=True, pose=pose, world=world
                )
            )
            tap.close()

    def _robot_seen(self) -> tuple[tuple[float, float, float] | None, tuple[OccupancyGrid, int] | None]:
        return robot_seen(self.actuation.robot)

    def _stalled(self, seconds: float) -> None:
        """The watchdog's callback (its own thread): no frame for ``seconds``, so stop the
        robot now; the loop logs it and resets the controller when it runs again."""
        with self._robot_lock:
            if not self._running:
                return
            # Stamped with the last frame's time: the robot's clock is the frames' clock, and
            # a recording's media time has not moved on during the stall.
            t = self._last_t
            self.actuation.stop(t)
            self._stall = (t, seconds)
        logger.warning("no frame for %.2f s: the robot was sent a stop", seconds)

    def _after_stall(self, summary: RunSummary, log: IO[str] | None) -> None:
        """On the loop's thread after a stall: log the stop and make the controller start
        from rest, since the robot is no longer doing what the controller last asked."""
        with self._robot_lock:
            stall, self._stall = self._stall, None
            if stall is None:
                return
            self.actuation.restart()
        t, seconds = stall
        summary.stalls += 1
        summary.command_counts["stop"] += 1
        if log is not None:
            log.write(json.dumps(stall_log_line(t, seconds, [Stop()])) + "\n")
        pose, world = self._robot_seen() if self.outputs.taps else (None, None)
        for tap in self.outputs.taps:
            tap.write(StageRecord(t=t, commands=(Stop(),), pose=pose, world=world))

    def _step(self, frame: Frame, summary: RunSummary, log: IO[str] | None) -> bool:
        t = frame.t
        clock = StageClock(summary.stage_times.add)
        seen = self.perception.step(frame, clock=clock)
        skeletons, operator, gestures, event = seen.skeletons, seen.operator, seen.gestures, seen.event
        with self._robot_lock:
            # Before the robot moves: a stall stop from now on is stamped with this frame.
            self._last_t = max(self._last_t, t)
            done = self.actuation.step(event, t, operator_present=operator is not None, clock=clock)
        commands, report = done.commands, done.report
        latency = self._delays.observe(frame, seen, done, clock)  # an event's delay, when one began
        if report is not None and report.rejected:
            summary.refusals[refusal_kind(report.rejected)] += 1
            self._refusal = (t, report.rejected)

        if operator is not None:
            summary.operator_frames += 1
        summary.gesture_frames.update(g.name for g in gestures)
        if event is not None and event.is_onset:
            summary.events.append((t, event.name))
            summary.event_count += 1
        summary.command_counts.update(command_as_dict(c)["type"] for c in commands)
        if log is not None:
            line = log_line(
                t, frame.index, operator=operator is not None, gestures=gestures, event=event,
                commands=commands, automaton=None if report is None else report.as_dict(),
                latency=latency, skeletons=skeletons,
            )  # fmt: skip
            log.write(json.dumps(line | seen.log_fields()) + "\n")
        if self.outputs.taps:
            pose, world = self._robot_seen()
            record = StageRecord(
                t=t, frame=frame, skeletons=skeletons, operator=operator, gestures=gestures,
                event=event, commands=commands, automaton=None if report is None else report.as_dict(),
                pose=pose, world=world, latency=latency, operator_events=seen.operator_events,
            )  # fmt: skip
            for tap in self.outputs.taps:
                tap.write(record)
            clock.lap("taps")
        if not self.outputs.sinks:
            return True
        image = self._overlay(frame, skeletons, operator, gestures, event, commands, summary)
        clock.lap("overlay")
        results = [sink.write(image) for sink in self.outputs.sinks]
        clock.lap("sinks")
        return all(result is not False for result in results)

    def _controller_notes(self, t: float) -> tuple[str, ...]:
        report = self.actuation.controller.report
        if report is None:
            return ()
        lines = [f"automaton: {report.state}"]
        refusal = self._refusal
        if refusal is not None and refusal[0] <= t < refusal[0] + REFUSAL_SHOWN_SECONDS:
            lines.append(f"refused: {refusal[1]}")
        lines += [f"{r['task']}: {r['status']}" for r in report.results]
        return tuple(lines)

    def _overlay(
        self,
        frame: Frame,
        skeletons: Sequence[Skeleton],
        operator: Skeleton | None,
        gestures: Sequence[Gesture],
        event: Event | None,
        commands: Sequence[Command],
        summary: RunSummary,
    ) -> np.ndarray:
        if frame.image is not None:
            image = frame.image
        else:
            size = next((s.image_size for s in skeletons if s.image_size), None) or (640, 480)
            image = blank_canvas(*size)
        angles = gestures[0].payload.get("angles") if gestures else None
        elapsed = time.perf_counter() - self._run_started
        info = OverlayInfo(
            skeleton=operator,
            others=_others(skeletons, operator),
            angles=angles,
            gestures=tuple(gestures),
            event=event,
            commands=tuple(commands),
            fps=summary.frames / elapsed if summary.frames and elapsed > 0 else None,
            minimap=self.outputs.minimap() if self.outputs.minimap is not None else None,
            banner=self.outputs.banner,
            status=None if operator is not None else "no operator",
            notes=(
                *(g.payload["note"] for g in gestures if "note" in g.payload),
                *self._controller_notes(frame.t),
            ),
        )
        return draw_overlay(image, info)
