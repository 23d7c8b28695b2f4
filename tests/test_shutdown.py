"""Every way a run ends leaves the robot stopped: signals, stalls, and memory over time.

The signal tests start a real ``wigwag run`` process that drives a ROS 2 robot over DDS
(loopback) from an OpenPose recording played at its own speed (``--realtime``); this
process is the robot. The stall tests run the pipeline in-process on a source that blocks
inside ``read()``, as a camera with a dying driver does.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import random
import signal
import subprocess
import sys
import threading
import time
import tracemalloc
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import psutil
import pytest

pytest.importorskip("cyclonedds", reason="cyclonedds (Cyclone DDS for Python) is not installed")

from benchmarks.soak import LoopedSource
from tests.processes import die_with_parent, process_gone
from tests.ros.test_nodes import synthetic_folder
from wigwag.app import build_pipeline
from wigwag.bags import read_session
from wigwag.bags.bagdir import open_bag
from wigwag.pipeline import StageTimes
from wigwag.robots.base import RobotState, Trail
from wigwag.robots.log import LogRobot
from wigwag.robots.sim import SimRobot
from wigwag.ros import QosProfile, loopback_config
from wigwag.ros.messages import Twist
from wigwag.ros.transport import DdsTransport
from wigwag.shutdown import TerminationRequest, signals_deferred, stop_on_signals
from wigwag.sources import PacedSource
from wigwag.sources.base import SourceBase
from wigwag.sources.synthetic import ScriptStep, SyntheticOperator
from wigwag.types import Frame
from wigwag.watchdog import FrameWatchdog

DOMAIN_ID = random.SystemRandom().randint(1, 200)
#: A marshaller who signals forward for a long time after a second of rest.
DRIVING = (ScriptStep("rest", 1.0), ScriptStep("forward", 60.0))


@pytest.fixture(scope="module", autouse=True)
def loopback_dds() -> Iterator[None]:
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CYCLONEDDS_URI", loopback_config())
        mp.setenv("ROS_DOMAIN_ID", str(DOMAIN_ID))
        yield


def _robot_options(tmp_path: Path) -> tuple[Path, str]:
    namespace = f"/robot_{uuid.uuid4().hex[:8]}"
    options = tmp_path / "robot.yaml"
    options.write_text(f"namespace: {namespace}\nbackend: dds\n", encoding="utf-8")
    return options, namespace


def _moving(twist: Twist) -> bool:
    return twist.linear.x != 0.0 or twist.angular.z != 0.0


def _receive_until(cmd_vel: Any, done: Any, timeout: float) -> list[Twist]:
    twists: list[Twist] = []
    deadline = time.monotonic() + timeout
    while not done(twists) and time.monotonic() < deadline:
        twists += cmd_vel.receive(timeout=0.1)
    return twists


# --- Signals ------------------------------------------------------------------------------


@pytest.mark.dds
@pytest.mark.subprocess
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_a_signal_while_driving_stops_the_robot_flushes_the_log_and_closes_the_bag(
    tmp_path: Path, signum: signal.Signals
) -> None:
    folder = synthetic_folder(tmp_path, DRIVING)
    options, namespace = _robot_options(tmp_path)
    log, bag, stderr = tmp_path / "run.jsonl", tmp_path / "session.mcap", tmp_path / "run.stderr"
    with DdsTransport(namespace=namespace) as robot_side, stderr.open("wb") as err:
        cmd_vel = robot_side.subscription("cmd_vel", Twist, qos=QosProfile(depth=5000))
        proc = subprocess.Popen(
            [sys.executable, "-m", "wigwag", "run", "--source", str(folder), "--fps", "15",
             "--realtime", "--robot", "ros2", "--robot-options", str(options), "--log", str(log),
             "--record", str(bag)],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err, env=dict(os.environ),
            preexec_fn=die_with_parent,
        )  # fmt: skip
        try:
            twists = _receive_until(cmd_vel, lambda got: sum(map(_moving, got)) >= 10, timeout=60)
            assert sum(map(_moving, twists)) >= 10, stderr.read_text()
            proc.send_signal(signum)
            code = proc.wait(timeout=20)
            twists += _receive_until(cmd_vel, lambda got: False, timeout=0.5)
        finally:
            if proc.poll() is None:
                proc.kill()
    assert code == 128 + signum, stderr.read_text()
    assert f"{signum.name} received; the robot was sent a stop" in stderr.read_text()
    # The robot's last command is a stop, and it came after the motion.
    assert not _moving(twists[-1])
    assert any(_moving(t) for t in twists[:-1])
    lines = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
    assert lines[-1]["reason"] == "exit" and lines[-1]["commands"] == [{"type": "stop"}]
    assert all(line["frame"] == i for i, line in enumerate(lines[:-1]))
    # The bag was finished normally: one MCAP file with its summary, read as a whole session.
    finished = open_bag(bag)
    assert bag.is_file() and finished.closed and not finished.problems
    session = read_session(bag)
    assert len(session.frames) == len(lines) - 1
    assert session.commands[-1][-1] == {"type": "stop"}


def test_signals_during_the_clean_up_wait_until_the_robot_is_stopped() -> None:
    stopped = []
    with stop_on_signals(), pytest.raises(TerminationRequest) as raised:
        try:
            raise TerminationRequest(signal.SIGTERM)
        finally:
            with signals_deferred():
                os.kill(os.getpid(), signal.SIGTERM)  # an impatient supervisor, twice
                os.kill(os.getpid(), signal.SIGHUP)
                time.sleep(0.05)
                stopped.append("robot stopped")
    assert stopped == ["robot stopped"]
    assert raised.value.exit_code == 143


def test_a_signal_in_the_clean_up_alone_is_raised_when_the_clean_up_ends() -> None:
    order = []
    with stop_on_signals(), pytest.raises(TerminationRequest) as raised:
        with signals_deferred():
            os.kill(os.getpid(), signal.SIGHUP)
            time.sleep(0.05)
            order.append("clean-up done")
        order.append("not reached")
    assert order == ["clean-up done"]
    assert raised.value.signum == signal.SIGHUP


# --- The guard beside a run -------------------------------------------------------------------


def _start_run(folder: Path, options: Path, stderr: Path, *flags: str) -> subprocess.Popen[bytes]:
    """``wigwag run`` on a ros2 robot, the OpenPose ``folder`` played as a camera would give it."""
    return subprocess.Popen(
        [sys.executable, "-m", "wigwag", "run", "--source", str(folder), "--fps", "15", "--realtime",
         "--robot", "ros2", "--robot-options", str(options), *flags],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=stderr.open("wb"), env=dict(os.environ),
        preexec_fn=die_with_parent,
    )  # fmt: skip


def _guards(pid: int) -> list[psutil.Process]:
    """The guard processes of run ``pid`` (its other child filters its stderr)."""
    return [
        child for child in psutil.Process(pid).children() if "wigwag.nodes.guard_process" in child.cmdline()
    ]


def _arrivals(cmd_vel: Any, seconds: float) -> list[tuple[float, Twist]]:
    """What reaches the robot in the next ``seconds``, with when it arrived."""
    got: list[tuple[float, Twist]] = []
    deadline = time.monotonic() + seconds
    while (left := deadline - time.monotonic()) > 0:
        got += [(time.monotonic(), t) for t in cmd_vel.receive(timeout=min(left, 0.02))]
    return got


@pytest.mark.dds
@pytest.mark.subprocess
def test_a_run_killed_with_sigkill_has_its_guard_stop_the_robot_within_half_a_second(tmp_path: Path) -> None:
    options, namespace = _robot_options(tmp_path)
    with DdsTransport(namespace=namespace) as robot_side:
        cmd_vel = robot_side.subscription("cmd_vel", Twist, qos=QosProfile(depth=5000))
        proc = _start_run(synthetic_folder(tmp_path, DRIVING), options, tmp_path / "run.stderr")
        try:
            twists = _receive_until(cmd_vel, lambda got: sum(map(_moving, got)) >= 10, timeout=60)
            assert sum(map(_moving, twists)) >= 10, (tmp_path / "run.stderr").read_text()
            children = _guards(proc.pid)
            assert _moving(twists[-1])
            proc.kill()
            killed = time.monotonic()
            after = _arrivals(cmd_vel, 1.5)
        finally:
            proc.kill()
            proc.wait()
    zeros = [at for at, twist in after if not _moving(twist)]
    assert zeros and zeros[0] - killed < 0.5, after
    assert not _moving(after[-1][1])
    (guard,) = children
    assert process_gone(guard.pid, timeout=5)  # its work done, the guard exits too


def _stopped_then_moving(twists: list[Twist]) -> bool:
    """Whether a zero Twist came, and a moving one after it."""
    stop = next((i for i, twist in enumerate(twists) if not _moving(twist)), None)
    return stop is not None and any(map(_moving, twists[stop + 1 :]))


@pytest.mark.dds
@pytest.mark.subprocess
def test_a_guard_killed_beside_its_run_is_started_again_and_stops_the_robot_first(tmp_path: Path) -> None:
    options, namespace = _robot_options(tmp_path)
    with DdsTransport(namespace=namespace) as robot_side:
        cmd_vel = robot_side.subscription("cmd_vel", Twist, qos=QosProfile(depth=5000))
        proc = _start_run(synthetic_folder(tmp_path, DRIVING), options, tmp_path / "run.stderr")
        try:
            twists = _receive_until(cmd_vel, lambda got: sum(map(_moving, got)) >= 10, timeout=60)
            assert sum(map(_moving, twists)) >= 10, (tmp_path / "run.stderr").read_text()
            (first,) = _guards(proc.pid)
            first.kill()
            after = _receive_until(cmd_vel, _stopped_then_moving, timeout=30)
            (second,) = _guards(proc.pid)
        finally:
            proc.kill()
            proc.wait()
    # (What the killed guard had sent may still have been on its way before the zero.)
    assert _stopped_then_moving(after), after
    assert second.pid != first.pid
    assert "the guard exited with code -9; started it again (1 of 5)" in (tmp_path / "run.stderr").read_text()


@pytest.mark.dds
@pytest.mark.subprocess
def test_the_guard_ends_with_its_run_and_no_guard_runs_without_one(tmp_path: Path) -> None:
    options, namespace = _robot_options(tmp_path)
    folder = synthetic_folder(tmp_path, (ScriptStep("rest", 1.0), ScriptStep("forward", 1.5)))
    stderr = tmp_path / "run.stderr"
    for flags in [(), ("--no-guard",)]:
        with DdsTransport(namespace=namespace) as robot_side:
            cmd_vel = robot_side.subscription("cmd_vel", Twist, qos=QosProfile(depth=5000))
            proc = _start_run(folder, options, stderr, *flags)
            try:
                twists = _receive_until(cmd_vel, lambda got: any(map(_moving, got)), timeout=60)
                children = _guards(proc.pid)
                code = proc.wait(timeout=30)  # the input ends
                twists += _receive_until(cmd_vel, lambda got: False, timeout=0.5)
            finally:
                proc.kill()
                proc.wait()
        assert code == 0, stderr.read_text()
        assert any(map(_moving, twists)) and not _moving(twists[-1])
        if flags:
            assert children == []
        else:
            (guard,) = children
            assert process_gone(guard.pid, timeout=0), "the guard outlived its run"
            assert "ROS 2 guard: a guard (pid" in stderr.read_text()


# --- Stalls -------------------------------------------------------------------------------


class _StallingSource(SourceBase):
    """The synthetic marshaller as a live camera (frames at their rate, t = seconds since
    the first), whose ``read`` blocks for ``stall`` seconds once ``at`` seconds have passed,
    as a camera whose driver hangs. The stall's wall-clock start and end are kept in
    ``stall_began`` and ``stall_ended``, and when the frame before it was handed out in
    ``last_frame_before``."""

    live = True

    def __init__(self, *, at: float, stall: float, script: tuple[ScriptStep, ...] = DRIVING) -> None:
        self._operator = SyntheticOperator(script)
        self.name, self.fps = "stalling camera", self._operator.fps
        self._at, self._stall = at, stall
        self._paced = PacedSource(self._operator)
        self.stall_began = self.stall_ended = self.last_frame_before = math.nan
        self._handed_out = math.nan
        self._t0: float | None = None

    def read(self) -> Frame | None:
        frame = self._paced.read()
        if frame is None:
            return None
        if math.isnan(self.stall_began) and frame.t >= self._at:
            self.last_frame_before = self._handed_out
            self.stall_began = time.monotonic()
            time.sleep(self._stall)
            self.stall_ended = time.monotonic()
        now = time.monotonic()
        self._t0 = now if self._t0 is None else self._t0
        self._handed_out = now
        return Frame(t=now - self._t0, index=frame.index, skeletons=frame.skeletons, source=self.name)


class _SlowDisk:
    """A video sink on a disk that takes ``seconds`` to write each frame."""

    def __init__(self, seconds: float) -> None:
        self.seconds = seconds

    def write(self, image: np.ndarray) -> None:
        time.sleep(self.seconds)

    def close(self) -> None:
        pass


def _run_listening(pipeline: Any, cmd_vel: Any, frames: int) -> tuple[Any, list[tuple[float, Twist]]]:
    """Run ``pipeline`` while a thread notes when each Twist reaches the robot."""
    arrivals: list[tuple[float, Twist]] = []
    done = threading.Event()

    def listen() -> None:
        while not done.is_set():
            arrivals.extend((time.monotonic(), t) for t in cmd_vel.receive(timeout=0.02))

    listener = threading.Thread(target=listen)
    listener.start()
    try:
        summary = pipeline.run(max_frames=frames)
        time.sleep(0.3)
    finally:
        done.set()
        listener.join()
    return summary, arrivals


@pytest.mark.dds
def test_a_camera_that_blocks_in_read_gets_the_ros2_robot_a_stop_within_the_deadman_time(
    tmp_path: Path,
) -> None:
    options, namespace = _robot_options(tmp_path)
    source = _StallingSource(at=4.0, stall=2.0)
    log = tmp_path / "run.jsonl"
    with DdsTransport(namespace=namespace) as robot_side:
        cmd_vel = robot_side.subscription("cmd_vel", Twist, qos=QosProfile(depth=5000))
        pipeline = build_pipeline(
            source, gestures="marshalling", robot="ros2", robot_options=options, log=log,
            estimator="passthrough",
        )  # fmt: skip
        assert pipeline.outputs.watchdog == 0.5  # the marshalling profile's deadman timeout
        summary, arrivals = _run_listening(pipeline, cmd_vel, round(7.0 * source.fps))
    # While read() was blocked the robot heard exactly one thing: a zero, about 0.5 s in.
    during = [(at, t) for at, t in arrivals if source.stall_began < at < source.stall_ended]
    assert len(during) == 1, during
    at, twist = during[0]
    assert not _moving(twist)
    # (The watchdog counts from the last frame, up to a frame period before read() blocked.)
    assert 0.5 - 1.5 / source.fps <= at - source.stall_began < 0.9
    # It was driving before, and drives again (from rest) once frames come back.
    before = [t for at, t in arrivals if at < source.stall_began]
    after = [t for at, t in arrivals if at > source.stall_ended]
    assert _moving(before[-1])
    assert any(_moving(t) for t in after) and not _moving(after[-1])
    assert after[next(i for i, t in enumerate(after) if _moving(t))].linear.x < before[-1].linear.x
    lines = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
    stall_lines = [line for line in lines if line.get("reason") == "stall"]
    assert summary.stalls == 1 and len(stall_lines) == 1
    assert stall_lines[0]["commands"] == [{"type": "stop"}]
    assert 0.5 <= stall_lines[0]["stalled_s"] < 0.9


@pytest.mark.dds
def test_a_stall_stops_the_ros2_robot_the_deadman_time_after_the_last_frame_came_not_later(
    tmp_path: Path,
) -> None:
    # Each frame takes 0.15 s to write after the robot has its command: the deadman counts
    # from when the last frame came, not from when the pipeline was done with it (that made
    # the stop 0.15 s late here, and with polling up to 0.05 s more).
    options, namespace = _robot_options(tmp_path)
    source = _StallingSource(at=2.0, stall=1.5)
    with DdsTransport(namespace=namespace) as robot_side:
        cmd_vel = robot_side.subscription("cmd_vel", Twist, qos=QosProfile(depth=5000))
        pipeline = build_pipeline(
            source, gestures="marshalling", robot="ros2", robot_options=options, estimator="passthrough",
            sinks=[_SlowDisk(0.15)],
        )  # fmt: skip
        assert pipeline.outputs.watchdog == 0.5
        summary, arrivals = _run_listening(pipeline, cmd_vel, round(3.0 * source.fps))
    during = [at for at, _ in arrivals if source.stall_began < at < source.stall_ended]
    assert summary.stalls == 1 and len(during) == 1, during
    # (Cyclone delivers on loopback in about a millisecond; the rest is margin for load.)
    assert 0.5 <= during[0] - source.last_frame_before < 0.6


@pytest.mark.slow
def test_a_stalled_camera_does_not_make_the_simulator_jump_ahead_on_its_last_velocity() -> None:
    source = _StallingSource(at=4.0, stall=1.5)
    robot = SimRobot()
    pipeline = build_pipeline(source, gestures="marshalling", robot=robot, estimator="passthrough")
    assert pipeline.outputs.watchdog == 0.5  # a live source
    pipeline.run(max_frames=round(5.0 * source.fps))
    states = robot.trajectory
    # Over the 1.5 s gap the robot braked at once, rather than driving on until the
    # simulator's own 1 s command timeout.
    gap = [(a, b) for a, b in itertools.pairwise(states) if b.t - a.t > 1.0]
    assert len(gap) == 1
    a, b = gap[0]
    assert math.hypot(b.x - a.x, b.y - a.y) < 0.5 * a.linear * (b.t - a.t)


def test_a_recording_played_into_the_simulator_has_no_watchdog() -> None:
    pipeline = build_pipeline(SyntheticOperator(), gestures="marshalling", robot="sim")
    assert pipeline.outputs.watchdog is None


# --- The watchdog alone ---------------------------------------------------------------------


class _Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_the_watchdog_fires_once_per_stall_and_again_only_after_frames_resume() -> None:
    clock = _Clock()
    stalls: list[float] = []
    with FrameWatchdog(0.5, stalls.append, clock=clock) as watchdog:
        for now in (0.1, 0.2, 0.3):
            clock.now = now
            watchdog.frame_arrived()
            time.sleep(0.03)
        assert stalls == []
        clock.now = 0.85
        time.sleep(0.25)
        clock.now = 3.0  # still stalled: no second stop
        time.sleep(0.25)
        assert stalls == [pytest.approx(0.55)]
        watchdog.frame_arrived()
        clock.now = 3.6
        time.sleep(0.25)
    assert stalls == [pytest.approx(0.55), pytest.approx(0.6)]


def test_the_watchdog_survives_a_stop_that_fails() -> None:
    clock = _Clock()

    def broken(seconds: float) -> None:
        raise RuntimeError("link down")

    with FrameWatchdog(0.2, broken, clock=clock) as watchdog:
        clock.now = 1.0
        time.sleep(0.2)
        assert watchdog.stalls == 1
        watchdog.frame_arrived()
        clock.now = 2.0
        time.sleep(0.2)
        assert watchdog.stalls == 2


def test_a_paced_source_hands_out_frames_at_their_media_times() -> None:
    clock = _Clock()
    slept: list[float] = []

    def sleep(seconds: float) -> None:
        slept.append(seconds)
        clock.now += seconds

    paced = PacedSource(SyntheticOperator(fps=10.0), clock=clock, sleep=sleep)
    times = []
    for _ in range(5):
        frame = paced.read()
        assert frame is not None
        times.append((frame.t, clock.now))
        clock.now += 0.03  # each frame takes 30 ms to process
    assert [wall - times[0][1] for _, wall in times] == pytest.approx([t for t, _ in times])
    assert slept == pytest.approx([0.07] * 4)
    assert paced.live


# --- Memory over long runs ----------------------------------------------------------------


@pytest.mark.slow
def test_a_long_run_allocates_no_memory_per_frame(tmp_path: Path) -> None:
    marshaller = LoopedSource(SyntheticOperator, frames=1500, fps=15.0)
    pipeline = build_pipeline(
        marshaller, gestures="marshalling", robot=SimRobot(trail_capacity=200), estimator="passthrough",
        log=tmp_path / "log.jsonl",
    )  # fmt: skip
    traced: dict[int, int] = {}

    def note(frames: int) -> None:
        if frames in (300, 1500):  # after a warm-up (caches, the trail's first halvings), at the end
            traced[frames] = tracemalloc.get_traced_memory()[0]

    tracemalloc.start()
    try:
        pipeline.run(on_frame=note)
    finally:
        tracemalloc.stop()
    growth = traced[1500] - traced[300]
    # Before summaries were bounded this was about 0.5 KB a frame (550 KB here).
    assert growth < 60_000, f"{growth / 1200:.0f} bytes per frame"


def test_a_trail_keeps_the_whole_path_at_a_coarser_step_in_bounded_memory() -> None:
    trail = Trail(capacity=100)
    states = [RobotState(t=i * 0.1, x=float(i), y=0.0, yaw=0.0, linear=1.0, angular=0.0) for i in range(1000)]
    for state in states:
        trail.append(state)
        assert len(trail) <= 101
    kept = trail.states()
    assert kept[0] == states[0] and kept[-1] == states[-1]
    assert np.all(np.diff([s.t for s in kept]) > 0)
    assert len(kept) > 40
    assert trail.since(95.0) == [s for s in kept if s.t >= 95.0]


def test_stage_percentiles_from_the_histogram_agree_with_numpy_within_three_percent() -> None:
    rng = np.random.default_rng(1)
    samples = rng.lognormal(mean=np.log(2e-3), sigma=0.6, size=20_000)
    times = StageTimes()
    for value in samples:
        times.add("estimator", float(value))
    for q in (50, 95):
        assert times.percentile("estimator", q) == pytest.approx(np.percentile(samples, q), rel=0.03)
    assert times.count("estimator") == 20_000
    assert "robot" not in times.percentiles_ms()


def test_a_durations_bin_is_the_one_bisection_finds_at_and_between_every_edge() -> None:
    import bisect

    from wigwag.pipeline import _BIN_EDGES_S, _bin

    edges = np.array(_BIN_EDGES_S)
    values = [
        *edges, *np.nextafter(edges, 0), *np.nextafter(edges, np.inf),
        *np.random.default_rng(2).lognormal(np.log(1e-3), 3.0, 20_000),
        0.0, -1.0, 1e-12, 1e9, float("inf"), float("nan"),
    ]  # fmt: skip
    for value in values:
        assert _bin(float(value)) == bisect.bisect_left(_BIN_EDGES_S, float(value)), value


def test_the_log_robot_keeps_the_latest_commands_and_counts_them_all() -> None:
    robot = LogRobot(history=10)
    from wigwag.types import Stop, Velocity

    for i in range(100):
        robot.execute(Velocity(0.1, 0.0) if i % 2 else Stop(), i * 0.1)
    assert len(robot.commands) == 10 and robot.commands[-1][0] == pytest.approx(9.9)
    assert robot.counts == {"Velocity": 50, "Stop": 50}
