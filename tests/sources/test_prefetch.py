"""The read-ahead (``source.prefetch``): the same decisions as a serial loop, a camera's
newest frame only, and no reader thread left once a run has ended, however it ended."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from tests.logcheck import replayable_log
from wigwag.app import build_pipeline
from wigwag.robots import LogRobot
from wigwag.sources import Source, SourceBase, open_source
from wigwag.sources.prefetch import ReadAhead
from wigwag.sources.synthetic import ScriptStep, SyntheticOperator
from wigwag.types import Frame

VIDEO = SHARED_DATA / "media" / "videos" / "thumbs_up.mp4"
SCRIPT = (ScriptStep("forward", 2.0), ScriptStep("left", 1.5), ScriptStep("stop", 1.0))


def _readers_alive() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == "wigwag-read-ahead" and t.is_alive()]


def _wait_until(condition: object, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:  # type: ignore[operator]
        time.sleep(0.005)
    assert condition(), "timed out"  # type: ignore[operator]


class _Counting(SourceBase):
    """Frames 0, 1, 2, … as fast as they are asked for; ``reads`` counts the calls."""

    def __init__(self, *, newest_only: bool = False, gate: threading.Semaphore | None = None) -> None:
        self.name, self.fps, self.newest_only = "counting", 30.0, newest_only
        self.reads = 0
        self._gate = gate

    def read(self) -> Frame | None:
        if self._gate is not None:
            self._gate.acquire()
        frame = Frame(t=self.reads / 30.0, index=self.reads, image=np.zeros((2, 2, 3), np.uint8))
        self.reads += 1
        return frame


def _run_log(
    source: Source, tmp_path: Path, prefetch: int, *, max_frames: int | None = None, **fields: object
) -> bytes:
    """The run's log, its lines as JSON text, without the wall time of event latencies (which
    differs from run to run whatever the read-ahead)."""
    log = tmp_path / f"prefetch_{prefetch}.jsonl"
    build_pipeline(source, robot="log", log=log, prefetch=prefetch, **fields).run(max_frames=max_frames)
    return "".join(json.dumps(line) + "\n" for line in replayable_log(log)).encode()


def test_the_synthetic_operator_logs_the_same_with_prefetch_off_one_and_two(tmp_path: Path) -> None:
    logs = {n: _run_log(SyntheticOperator(SCRIPT), tmp_path, n, gestures="marshalling") for n in (0, 1, 2)}
    assert logs[0] == logs[1] == logs[2]
    assert b'"velocity"' in logs[0]  # the script drives: the logs compared say something
    assert not _readers_alive()


@pytest.mark.realdata
@pytest.mark.slow
@pytest.mark.skipif(not VIDEO.exists(), reason=f"real video not found at {VIDEO}")
def test_a_video_through_mediapipe_logs_the_same_with_prefetch_on_and_off(tmp_path: Path) -> None:
    logs = {}
    for prefetch in (0, 1):
        with open_source(str(VIDEO)) as source:
            logs[prefetch] = _run_log(source, tmp_path, prefetch, estimator="pose", max_frames=60)
    assert logs[0] == logs[1]
    assert len(logs[0].splitlines()) == 60 + 1
    assert not _readers_alive()


class _FailsAtTwelve(SyntheticOperator):
    def read(self) -> Frame | None:
        frame = super().read()
        if frame is not None and frame.index == 12:
            raise OSError("camera unplugged")
        return frame


def test_a_source_that_raises_mid_run_ends_the_run_cleanly_with_prefetch_on(tmp_path: Path) -> None:
    log, robot = tmp_path / "run.jsonl", LogRobot()
    pipeline = build_pipeline(
        _FailsAtTwelve((ScriptStep("forward", 4.0),)),
        gestures="marshalling",
        robot=robot,
        log=log,
        prefetch=2,
    )
    with pytest.raises(OSError, match="unplugged"):
        pipeline.run()
    lines = [json.loads(line) for line in log.read_text().splitlines()]
    assert [line["frame"] for line in lines[:-1]] == list(range(12))  # every frame before, in order
    assert lines[-1]["reason"] == "exit" and lines[-1]["commands"] == [{"type": "stop"}]
    assert type(robot.commands[-1][1]).__name__ == "Stop"
    assert not _readers_alive()


class _SinkThatInterrupts:
    def write(self, image: np.ndarray) -> bool:
        raise KeyboardInterrupt

    def close(self) -> None:
        pass


def test_ctrl_c_mid_run_ends_the_reader_thread_and_leaves_the_robot_stopped(tmp_path: Path) -> None:
    robot = LogRobot()
    pipeline = build_pipeline(
        SyntheticOperator(SCRIPT), robot=robot, sinks=[_SinkThatInterrupts()], prefetch=1
    )
    with pytest.raises(KeyboardInterrupt):
        pipeline.run()
    assert type(robot.commands[-1][1]).__name__ == "Stop"
    assert not _readers_alive()


def test_a_file_is_read_at_most_depth_frames_ahead_and_loses_none_between_runs() -> None:
    source = _Counting()
    ahead = ReadAhead(source, 2)
    with ahead.running():
        _wait_until(lambda: source.reads == 2)
        time.sleep(0.05)
        assert source.reads == 2  # two decoded frames wait; the reader waits for room
        assert [ahead.read().index for _ in range(3)] == [0, 1, 2]  # type: ignore[union-attr]
    with ahead.running():  # the frames read ahead and not taken come first
        assert [ahead.read().index for _ in range(3)] == [3, 4, 5]  # type: ignore[union-attr]
    assert not _readers_alive()


def test_a_live_camera_never_queues_more_than_one_frame_the_newest() -> None:
    gate = threading.Semaphore(0)
    camera = _Counting(newest_only=True, gate=gate)
    ahead = ReadAhead(camera, 2, newest_only=True)
    with ahead.running():
        for _ in range(5):
            gate.release()
        _wait_until(lambda: camera.reads == 5)
        time.sleep(0.02)  # the fifth grab is in the slot
        assert ahead.read().index == 4  # type: ignore[union-attr]  # the newest, four dropped
        gate.release()
        assert ahead.read().index == 5  # type: ignore[union-attr]  # waits for the next grab
        gate.release(100)  # lets the reader out of its grabs on the way out
    assert not _readers_alive()


def test_the_end_of_the_source_is_none_after_its_last_frame() -> None:
    ahead = ReadAhead(SyntheticOperator((ScriptStep("stop", 0.2),)), 1)
    with ahead.running():
        frames = []
        while (frame := ahead.read()) is not None:
            frames.append(frame.index)
        assert frames == list(range(len(frames))) and frames
        assert ahead.read() is None


def test_mediapipes_rgb_made_ahead_is_the_serial_one_and_a_dropped_frames_is_skipped() -> None:
    from wigwag.estimators.mediapipe_solutions import _rgb, _RgbAhead

    rng = np.random.default_rng(0)
    frames = [Frame(t=i / 30, index=i, image=rng.integers(0, 255, (4, 6, 3), np.uint8)) for i in range(3)]
    ahead = _RgbAhead()
    for frame in frames:
        ahead.put(frame)
    taken = ahead.take(frames[1])  # frame 0 was dropped, as a camera's are
    assert taken is not None and np.array_equal(taken, _rgb(frames[1]))  # type: ignore[arg-type]
    assert ahead.take(frames[0]) is None  # gone, and frame 2 is still there
    assert np.array_equal(ahead.take(frames[2]), _rgb(frames[2]))  # type: ignore[arg-type]
