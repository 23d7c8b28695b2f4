"""Each event's latency across the split pipeline's processes, on a real video.

``wigwag launch`` (guard, controller, recognizer, estimator as real processes over DDS on
loopback, MediaPipe Hands in the estimator, paced like a camera with ``--realtime``) on
thumbs_up.mp4 with the finger_bits hand gestures: its ok_go sends a velocity, so its delay
reaches the wire. (open_hand.mp4's only event is a stop to a robot at rest, which sends
nothing: its ``ms`` is None by definition, so it could not show a delay to the wire.)

The controller's ``--log`` must carry, on every event's first line, the latency object
``wigwag run`` writes for the same video, equal in everything but the wall-clock fields
(:func:`wigwag.latency.without_wall_clock`); those come from ``time.monotonic_ns()`` stamps
of two processes on this machine and must be positive and plausible."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

pytest.importorskip("cyclonedds", reason="cyclonedds (Cyclone DDS for Python) is not installed")

from tests.conftest import SHARED_DATA
from tests.ros.test_nodes import RUN_TIMEOUT, Spawn, loopback_dds, read_lines, spawn, unique
from wigwag.app import build_pipeline
from wigwag.latency import without_wall_clock
from wigwag.sources import open_source

__all__ = ["loopback_dds", "spawn"]  # the fixtures this module takes from test_nodes

VIDEO = SHARED_DATA / "media" / "videos" / "thumbs_up.mp4"
HANDS = "finger_bits"
#: Longest plausible recognizer-to-wire delay for an event confirmed ~11 frames (0.44 s) after
#: its gesture was first named, on two busy cores: far above the ~0.5 s it takes, far below
#: a clock mixed up between processes (monotonic stamps of unrelated clocks differ by hours).
MAX_MS = 5000.0


@pytest.mark.dds
@pytest.mark.subprocess
@pytest.mark.realdata
@pytest.mark.slow
def test_launch_logs_each_events_latency_as_run_does_with_the_stamps_delay(
    spawn: Spawn, tmp_path: Path
) -> None:
    if not VIDEO.exists():
        pytest.skip(f"real video not found at {VIDEO}")
    in_process = tmp_path / "in_process.jsonl"
    with open_source(str(VIDEO)) as frames:
        build_pipeline(frames, hands=HANDS, robot="log", log=in_process).run()
    expected = read_lines(in_process)
    log = tmp_path / "launch.jsonl"

    launch = spawn(
        "launch", "--source", str(VIDEO), "--hands", HANDS, "--robot", "log", "--realtime",
        "--reliable", "--namespace", unique("wigwag_test"), "--log", str(log),
    )  # fmt: skip
    launch.proc.wait(timeout=RUN_TIMEOUT * 2)

    assert launch.proc.returncode == 0, launch.errors()
    lines = read_lines(log)
    assert [without_wall_clock(line) for line in lines] == [without_wall_clock(line) for line in expected]
    onsets = [line for line in lines if line["event"] is not None and line["event"]["since"] == line["t"]]
    timed = [line for line in lines if "latency" in line]
    assert onsets and timed == onsets  # every event's first line, and only those
    commanded = [line["latency"] for line in timed if line["latency"]["commanded"]]
    assert commanded, "no event of this video sent a command"
    for latency in commanded:
        assert latency["frames"] >= 0
        assert 0 < latency["processing_ms"] <= latency["ms"] < MAX_MS
    # launch's summary gives the rows run's does, from the controller's log.
    assert re.search(r"recognizer → wire\W+p50/p95 \d+/\d+ ms", launch.output()), launch.output()
    print(
        "split pipeline recognizer → wire:", [(t["frames"], t["ms"], t["processing_ms"]) for t in commanded]
    )
