"""MediaPipe Hands in worker processes (``estimator.workers``): every frame answered, in
order, the hands one graph finds, bad frames answered with nothing, and no worker left
behind however the estimator or its run ends."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
import psutil
import pytest

from tests.conftest import SHARED_DATA
from tests.processes import process_gone
from wigwag.app import build_pipeline
from wigwag.errors import BackendError, ConfigError
from wigwag.estimators import MediaPipeHands, ParallelHands, create_estimator
from wigwag.robots import LogRobot
from wigwag.sources import open_source
from wigwag.spec import PipelineSpec
from wigwag.types import Frame, Skeleton

VIDEOS = SHARED_DATA / "media" / "videos"
PHOTO = SHARED_DATA / "media" / "open_hand.jpg"

# Every test here starts worker processes (spawn), and most take seconds to.
pytestmark = [pytest.mark.subprocess, pytest.mark.slow]


@pytest.fixture
def two_workers() -> Iterator[ParallelHands]:
    hands = ParallelHands(workers=2, max_num_hands=1)
    yield hands
    hands.close()


def _frames(path: Path, count: int) -> list[Frame]:
    with open_source(str(path)) as source:
        frames: list[Frame] = []
        while len(frames) < count and (frame := source.read()) is not None:
            frames.append(frame)
    return frames


def _estimate_read_ahead(hands: ParallelHands, frames: list[Frame]) -> list[list[Skeleton]]:
    """As the pipeline's read-ahead gives them: each frame prepared before it is asked for,
    the next one prepared while it is."""
    answers = []
    for number, frame in enumerate(frames):
        for ahead in frames[number : number + 2]:
            hands.prepare(ahead)
        answers.append(hands.estimate(frame))
    return answers


def test_the_factory_builds_one_graph_by_default_and_workers_on_request() -> None:
    one = create_estimator("hands", max_num_hands=1)
    assert type(one) is MediaPipeHands
    one.close()
    two = create_estimator("hands", workers=2, max_num_hands=1)
    try:
        assert isinstance(two, ParallelHands) and len(two.pids) == 2
    finally:
        two.close()


def test_bad_options_are_refused_before_any_worker_starts() -> None:
    with pytest.raises(ConfigError, match="model_complexity"):
        ParallelHands(workers=2, model_complexity=3)
    with pytest.raises(ConfigError, match="smoothing"):
        ParallelHands(workers=2, smoothing=True)
    with pytest.raises(ConfigError, match="at least 1"):
        ParallelHands(workers=0)


def test_the_spec_refuses_workers_for_the_pose_estimator() -> None:
    with pytest.raises(ConfigError, match="hands estimator only"):
        PipelineSpec.of(estimator="pose", workers=2)


def test_closing_ends_every_worker_and_a_second_close_is_harmless(two_workers: ParallelHands) -> None:
    pids = two_workers.pids
    assert all(psutil.pid_exists(pid) for pid in pids)
    two_workers.close()
    assert all(process_gone(pid) for pid in pids)
    two_workers.close()
    with pytest.raises(ValueError, match="after close"):
        two_workers.estimate(Frame(t=0.0, index=0, image=np.zeros((8, 8, 3), np.uint8)))


def test_bad_frames_give_no_hands_and_the_workers_go_on(two_workers: ParallelHands) -> None:
    bad = [
        None,
        np.zeros((0, 0, 3), np.uint8),
        np.zeros((10, 0, 3), np.uint8),
        np.full((64, 64, 3), np.nan),
        np.full((64, 64, 3), 0.5, np.float32),
        np.zeros((64, 64, 5), np.uint8),
    ]
    serial = MediaPipeHands(max_num_hands=1)
    try:
        for index, image in enumerate(bad):
            frame = Frame(t=index / 25, index=index, image=image, source="bad")
            two_workers.prepare(frame)
            assert two_workers.estimate(frame) == []
            assert serial.estimate(frame) == []
    finally:
        serial.close()
    blank = Frame(t=1.0, index=len(bad), image=np.zeros((64, 64, 3), np.uint8), source="blank")
    assert two_workers.estimate(blank) == []  # still answering


def test_a_worker_that_dies_gives_a_clear_error_and_close_still_ends_the_other(
    two_workers: ParallelHands,
) -> None:
    first, second = two_workers.pids
    os.kill(first, signal.SIGKILL)
    assert process_gone(first)
    frame = Frame(t=0.0, index=0, image=np.zeros((64, 64, 3), np.uint8), source="blank")
    with pytest.raises(BackendError, match=rf"worker 0 \(pid {first}\) died"):
        two_workers.estimate(frame)
    two_workers.close()
    assert process_gone(second)


@pytest.mark.realdata
@pytest.mark.skipif(not PHOTO.exists(), reason=f"real photo not found at {PHOTO}")
def test_every_frame_is_answered_in_the_order_given(two_workers: ParallelHands) -> None:
    # A hand, or a blank, in an order no round robin could fake: each answer must be its own frame's.
    hand = cv2.imread(str(PHOTO))
    blank = np.zeros_like(hand)
    pattern = [1, 0, 0, 1, 1, 1, 0, 1, 0, 0, 0, 1, 1, 0, 1]
    frames = [
        Frame(t=i / 25, index=i, image=(hand if shown else blank).copy(), source="pattern")
        for i, shown in enumerate(pattern)
    ]
    answers = _estimate_read_ahead(two_workers, frames)
    assert [int(bool(found)) for found in answers] == pattern


@pytest.mark.realdata
@pytest.mark.skipif(not (VIDEOS / "open_hand.mp4").exists(), reason=f"real video not found in {VIDEOS}")
def test_two_graphs_find_the_hands_one_graph_finds_on_a_real_video(two_workers: ParallelHands) -> None:
    frames = _frames(VIDEOS / "open_hand.mp4", 80)
    serial = MediaPipeHands(max_num_hands=1)
    try:
        ones = [serial.estimate(frame) for frame in frames]
    finally:
        serial.close()
    turns = _estimate_read_ahead(two_workers, frames)
    assert len(turns) == len(frames)
    assert [bool(x) for x in turns] == [bool(x) for x in ones]
    assert sum(map(bool, ones)) >= 70
    distances = [
        np.linalg.norm((a[0].points[:, :2] - b[0].points[:, :2]) * a[0].image_size, axis=1).mean()
        for a, b in zip(ones, turns, strict=True)
        if a and b
    ]
    assert np.median(distances) < 2.0  # pixels, on 640 x 360: the same hand, tracked alike
    assert all(
        b[0].image_size == (640, 360) and b[0].handedness == a[0].handedness
        for a, b in zip(ones, turns, strict=True)
        if a and b
    )


@pytest.mark.realdata
@pytest.mark.skipif(not (VIDEOS / "open_hand.mp4").exists(), reason=f"real video not found in {VIDEOS}")
def test_a_run_whose_worker_dies_stops_the_robot_and_ends_the_other_worker(tmp_path: Path) -> None:
    log, robot = tmp_path / "run.jsonl", LogRobot()
    with open_source(str(VIDEOS / "open_hand.mp4")) as source:
        pipeline = build_pipeline(source, hands="canned", robot=robot, log=log, workers=2)
        estimator = pipeline.perception.estimator
        assert isinstance(estimator, ParallelHands)
        pids = estimator.pids

        def kill_at_ten(done: int) -> None:
            if done == 10:
                os.kill(pids[1], signal.SIGKILL)

        with pytest.raises(BackendError, match="died"):
            pipeline.run(on_frame=kill_at_ten)
    assert all(process_gone(pid) for pid in pids)
    lines = [json.loads(line) for line in log.read_text().splitlines()]
    assert lines[-1]["reason"] == "exit" and 10 <= len(lines) - 1 <= 12
    assert type(robot.commands[-1][1]).__name__ == "Stop"


def _descendants(pid: int) -> list[psutil.Process]:
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


@pytest.mark.realdata
@pytest.mark.skipif(not (VIDEOS / "open_hand.mp4").exists(), reason=f"real video not found in {VIDEOS}")
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL], ids=lambda s: s.name)
def test_a_run_ended_by_a_signal_leaves_no_worker_behind(tmp_path: Path, signum: signal.Signals) -> None:
    stderr = tmp_path / "run.stderr"
    proc = subprocess.Popen(
        [sys.executable, "-m", "wigwag", "run", "--source", str(VIDEOS / "open_hand.mp4"), "--realtime",
         "--hands", "canned", "--robot", "log", "--workers", "2"],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=stderr.open("wb"), start_new_session=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        workers: list[psutil.Process] = []
        while len(workers) < 2 and time.monotonic() < deadline and proc.poll() is None:
            workers = [p for p in _descendants(proc.pid) if "spawn_main" in " ".join(p.cmdline())]
            time.sleep(0.2)
        assert len(workers) == 2, stderr.read_text()
        time.sleep(1.0)  # frames flowing
        everyone = _descendants(proc.pid)
        # Ctrl-C in a terminal reaches the whole group; a supervisor's SIGTERM and SIGKILL the run only.
        if signum == signal.SIGINT:
            os.killpg(proc.pid, signum)
        else:
            proc.send_signal(signum)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert all(process_gone(p.pid) for p in everyone), [p.pid for p in everyone if not process_gone(p.pid, 0)]
    if signum != signal.SIGKILL:
        assert "Traceback" not in stderr.read_text(), stderr.read_text()
