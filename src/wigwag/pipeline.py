"""Wires the stages together and times each one.

``Pipeline.run`` reads frames until the source ends (or ``max_frames``), and per frame:
estimator → operator tracker → recognizer → filter → controller → robot, then draws the
overlay for any sinks and writes one JSON line to the log. However the loop ends (end of
input, a closed window, an exception, Ctrl-C), the controller's final zero command is sent
to the robot and logged: the robot is always left stopped.
"""

from __future__ import annotations

import json
import logging
import time
from collections import Counter
from collections.abc import Callable, Sequence
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Protocol

import numpy as np

from wigwag.estimators import Estimator
from wigwag.filter import StabilityFilter
from wigwag.recognizers.base import Recognizer
from wigwag.robots import Robot
from wigwag.sources import Source
from wigwag.tracking import OperatorTracker
from wigwag.types import Command, Event, Frame, Gesture, Skeleton, command_as_dict
from wigwag.viz import OverlayInfo, blank_canvas, draw_overlay

__all__ = [
    "STAGES",
    "Controller",
    "FrameSink",
    "Pipeline",
    "RunSummary",
    "StageRecord",
    "StageTap",
    "StageTimes",
    "exit_log_line",
    "log_line",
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
    "taps",
    "overlay",
    "sinks",
)


class FrameSink(Protocol):
    """Where annotated frames go (a video file, a window). ``False`` from write ends the run."""

    def write(self, image: np.ndarray) -> bool | None: ...

    def close(self) -> None: ...


@dataclass
class StageTimes:
    """Per-stage durations in seconds, one entry per frame that ran the stage."""

    samples: dict[str, list[float]] = field(default_factory=lambda: {stage: [] for stage in STAGES})

    def add(self, stage: str, seconds: float) -> None:
        self.samples[stage].append(seconds)

    def percentiles_ms(self) -> dict[str, dict[str, float]]:
        """``{stage: {"p50": ms, "p95": ms, "n": count}}`` for the stages that ran."""
        return {
            stage: {
                "p50": float(np.percentile(values, 50) * 1e3),
                "p95": float(np.percentile(values, 95) * 1e3),
                "n": len(values),
            }
            for stage, values in self.samples.items()
            if values
        }


@dataclass
class RunSummary:
    frames: int = 0
    media_seconds: float = 0.0
    wall_seconds: float = 0.0
    operator_frames: int = 0
    gesture_frames: Counter[str] = field(default_factory=Counter)
    events: list[tuple[float, str]] = field(default_factory=list)
    command_counts: Counter[str] = field(default_factory=Counter)
    final_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    distance: float = 0.0
    stage_times: StageTimes = field(default_factory=StageTimes)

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
            "commands": dict(self.command_counts),
            "final_pose": {"x": self.final_pose[0], "y": self.final_pose[1], "yaw": self.final_pose[2]},
            "distance_m": round(self.distance, 3),
            "stages_ms": self.stage_times.percentiles_ms(),
        }


class _StageClock:
    """Times consecutive stages of one frame: each ``lap`` closes the stage just run."""

    def __init__(self, times: StageTimes) -> None:
        self.times = times
        self.last = time.perf_counter()

    def lap(self, stage: str) -> None:
        now = time.perf_counter()
        self.times.add(stage, now - self.last)
        self.last = now


def _gesture_json(gesture: Gesture) -> dict[str, Any]:
    return {"name": gesture.name, "score": round(gesture.score, 4), "recognizer": gesture.recognizer}


def _event_json(event: Event | None) -> dict[str, Any] | None:
    if event is None:
        return None
    return {"name": event.name, "since": round(event.since, 4), "score": round(event.score, 4)}


def log_line(
    t: float,
    frame: int | None,
    *,
    operator: bool,
    gestures: Sequence[Gesture],
    event: Event | None,
    commands: Sequence[Command],
    automaton: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """One ``--log`` line: what a frame's stages produced, as JSON-ready values."""
    line: dict[str, Any] = {
        "t": round(t, 4),
        "frame": frame,
        "operator": operator,
        "gestures": [_gesture_json(g) for g in gestures],
        "event": _event_json(event),
        "commands": [command_as_dict(c) for c in commands],
    }
    if automaton is not None:
        line["automaton"] = automaton
    return line


def exit_log_line(
    t: float, commands: Sequence[Command], automaton_state: str | None = None
) -> dict[str, Any]:
    """The last ``--log`` line of a run: the commands that left the robot stopped."""
    line: dict[str, Any] = {
        "t": t,
        "frame": None,
        "gestures": [],
        "event": None,
        "commands": [command_as_dict(c) for c in commands],
        "reason": "exit",
    }
    if automaton_state is not None:
        line["automaton"] = {"state": automaton_state}
    return line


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


@dataclass(frozen=True, eq=False)
class StageRecord:
    """What every stage produced for one frame, as taps (a bag recorder, a publisher) see it.

    ``commands`` are those sent this frame; ``automaton`` the sequencer's report (state,
    accepted or refused input, ended tasks) when the controller is one, else None. On the
    final record of a run (``final``) the frame is None and the commands are the exit stop.
    """

    t: float
    frame: Frame | None
    skeletons: tuple[Skeleton, ...]
    operator: Skeleton | None
    gestures: tuple[Gesture, ...]
    event: Event | None
    commands: tuple[Command, ...]
    automaton: dict[str, Any] | None = None
    final: bool = False


class StageTap(Protocol):
    """Receives a :class:`StageRecord` per frame (and one final record); closed at the end."""

    def write(self, record: StageRecord) -> None: ...

    def close(self) -> None: ...


class Controller(Protocol):
    """Events in, commands out: teleop, or a sequencer over an automaton."""

    def step(self, event: Event | None, t: float, *, operator_present: bool = True) -> list[Command]: ...

    def close(self) -> list[Command]: ...


class Pipeline:
    """One run of the arm-gesture teleoperation pipeline over one source."""

    def __init__(
        self,
        *,
        source: Source,
        estimator: Estimator,
        tracker: OperatorTracker,
        recognizer: Recognizer,
        stability: StabilityFilter,
        controller: Controller,
        robot: Robot,
        sinks: Sequence[FrameSink] = (),
        log_path: Path | None = None,
        banner: str | None = None,
        minimap: Callable[[], np.ndarray] | None = None,
        taps: Sequence[StageTap] = (),
    ) -> None:
        self.source = source
        self.estimator = estimator
        self.tracker = tracker
        self.recognizer = recognizer
        self.stability = stability
        self.controller = controller
        self.robot = robot
        self.sinks = list(sinks)
        self.log_path = log_path
        self.banner = banner
        self.minimap = minimap
        self.taps = list(taps)
        self._run_started = time.perf_counter()

    def run(
        self, *, max_frames: int | None = None, on_frame: Callable[[int], None] | None = None
    ) -> RunSummary:
        summary = RunSummary()
        times = summary.stage_times
        wall_start = self._run_started = time.perf_counter()
        last_t = 0.0
        with ExitStack() as stack:
            log: IO[str] | None = None
            if self.log_path is not None:
                self.log_path.parent.mkdir(parents=True, exist_ok=True)
                log = stack.enter_context(self.log_path.open("w", encoding="utf-8"))
            try:
                while max_frames is None or summary.frames < max_frames:
                    started = time.perf_counter()
                    frame = self.source.read()
                    times.add("source", time.perf_counter() - started)
                    if frame is None:
                        break
                    last_t = frame.t
                    keep_going = self._step(frame, summary, log)
                    summary.frames += 1
                    if on_frame is not None:
                        on_frame(summary.frames)
                    if not keep_going:
                        logger.info("stopped by the viewer at frame %d", frame.index)
                        break
            finally:
                # Whatever ended the loop, the robot is left stopped.
                final = self.controller.close()
                self._send(final, last_t)
                self.robot.close(last_t)
                self.estimator.close()
                summary.command_counts.update(command_as_dict(c)["type"] for c in final)
                report = getattr(self.controller, "report", None)
                automaton_state = None if report is None else str(report.state)
                if log is not None:
                    log.write(json.dumps(exit_log_line(last_t, final, automaton_state)) + "\n")
                automaton = None if automaton_state is None else {"state": automaton_state}
                for tap in self.taps:
                    tap.write(StageRecord(last_t, None, (), None, (), None, tuple(final), automaton, True))
                    tap.close()
        summary.wall_seconds = time.perf_counter() - wall_start
        summary.media_seconds = last_t
        state = self.robot.state
        summary.final_pose = (state.x, state.y, state.yaw)
        distance = getattr(self.robot, "distance_travelled", None)
        summary.distance = float(distance()) if callable(distance) else 0.0
        return summary

    def _send(self, commands: Sequence[Command], t: float) -> None:
        started = getattr(self.controller, "started", None)
        for command in commands:
            task = self.robot.execute(command, t)
            if callable(started):
                started(command, task)  # a sequencer watches the Tasks of long actions

    def _step(self, frame: Frame, summary: RunSummary, log: IO[str] | None) -> bool:
        t = frame.t
        clock = _StageClock(summary.stage_times)
        skeletons = self.estimator.estimate(frame)
        clock.lap("estimator")
        operator = self.tracker.update(skeletons, t)
        clock.lap("tracking")
        gestures = self.recognizer.recognize(skeletons, operator, t)
        clock.lap("recognizer")
        event = self.stability.update(gestures, t)
        clock.lap("filter")
        commands = self.controller.step(event, t, operator_present=operator is not None)
        clock.lap("controller")
        self.robot.update(t)
        self._send(commands, t)
        clock.lap("robot")

        if operator is not None:
            summary.operator_frames += 1
        summary.gesture_frames.update(g.name for g in gestures)
        if event is not None and event.is_onset:
            summary.events.append((t, event.name))
        summary.command_counts.update(command_as_dict(c)["type"] for c in commands)
        if log is not None:
            report = getattr(self.controller, "report", None)
            line = log_line(
                t, frame.index, operator=operator is not None, gestures=gestures, event=event,
                commands=commands, automaton=None if report is None else report.as_dict(),
            )  # fmt: skip
            log.write(json.dumps(line) + "\n")
        if self.taps:
            report = getattr(self.controller, "report", None)
            record = StageRecord(
                t, frame, tuple(skeletons), operator, tuple(gestures), event, tuple(commands),
                None if report is None else report.as_dict(),
            )  # fmt: skip
            for tap in self.taps:
                tap.write(record)
            clock.lap("taps")
        if not self.sinks:
            return True
        image = self._overlay(frame, skeletons, operator, gestures, event, commands, summary)
        clock.lap("overlay")
        results = [sink.write(image) for sink in self.sinks]
        clock.lap("sinks")
        return all(result is not False for result in results)

    def _controller_notes(self) -> tuple[str, ...]:
        report = getattr(self.controller, "report", None)
        if report is None:
            return ()
        lines = [f"automaton: {report.state}"]
        if report.rejected:
            lines.append(f"refused: {report.rejected}")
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
            minimap=self.minimap() if self.minimap is not None else None,
            banner=self.banner,
            status=None if operator is not None else "no operator",
            notes=(*(g.payload["note"] for g in gestures if "note" in g.payload), *self._controller_notes()),
        )
        return draw_overlay(image, info)
