"""The terminal holds wigwag's own words: what MediaPipe, TensorFlow Lite and OpenCV print
on their own is kept off it unless asked for (--verbose, WIGWAG_DEBUG), and what a library
says before it aborts the process still gets through (issue 23, item 5)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from wigwag.cli.stderr import CHATTER

SRC = Path(__file__).resolve().parents[1] / "src"
#: What MediaPipe's run printed on every run before: TensorFlow Lite and absl lines.
MEDIAPIPE_LINES = (
    "Created TensorFlow Lite XNNPACK delegate",
    "absl::InitializeLog",
    "Feedback manager requires",
)


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "WIGWAG_DEBUG"}
    return env | {"PYTHONPATH": str(SRC), "MPLBACKEND": "Agg"} | extra


def _wigwag(*args: str, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    command = [sys.executable, "-m", "wigwag", *args]
    return subprocess.run(command, env=env, capture_output=True, text=True, timeout=300)


@pytest.mark.subprocess
def test_a_hands_run_on_a_video_prints_no_line_of_mediapipes_own(shared_data: Path) -> None:
    video = shared_data / "media" / "videos" / "thumbs_up.mp4"
    args = ("run", "--source", str(video), "--hands", "seed002", "--max-frames", "20", "--robot", "log")
    quiet = _wigwag(*args, env=_env())
    assert quiet.returncode == 0, quiet.stderr
    assert [line for line in MEDIAPIPE_LINES if line in quiet.stderr] == []
    assert "gestures with no teleop mapping" in quiet.stderr  # wigwag's own warning stays
    for verbose in (_wigwag("--verbose", *args, env=_env()), _wigwag(*args, env=_env(WIGWAG_DEBUG="1"))):
        assert verbose.returncode == 0, verbose.stderr
        assert all(line in verbose.stderr for line in MEDIAPIPE_LINES), verbose.stderr


@pytest.mark.subprocess
def test_a_camera_that_is_not_there_gets_wigwags_error_alone() -> None:
    quiet = _wigwag("run", "--source", "7", env=_env())
    assert quiet.returncode == 2
    assert quiet.stderr.strip().splitlines() == [
        "error: camera 7: cannot be opened (no such device, or it is busy)"
    ]
    verbose = _wigwag("-v", "run", "--source", "7", env=_env())
    assert verbose.returncode == 2 and "error: camera 7" in verbose.stderr
    assert "[ WARN" in verbose.stderr or "[ERROR" in verbose.stderr  # OpenCV's own, when asked for


@pytest.mark.subprocess
@pytest.mark.skipif(os.name != "posix", reason="the filter is for POSIX descriptors")
def test_what_a_library_writes_before_it_aborts_the_process_still_gets_through() -> None:
    program = textwrap.dedent(
        """
        import os, sys
        from wigwag.cli.stderr import native_chatter_filtered

        with native_chatter_filtered():
            os.write(2, b"W0000 00:00:1798101830.959295    7121 calculator.cc:114] chatter\\n")
            print("INFO: wigwag's own, through sys.stderr", file=sys.stderr, flush=True)
            os.write(2, b"F0000 00:00:1798101830.959295    7121 graph.cc:7] Check failed: last words\\n")
            os.abort()
        """
    )
    command = [sys.executable, "-c", program]
    done = subprocess.run(command, env=_env(), capture_output=True, text=True, timeout=60)
    assert done.returncode == -signal.SIGABRT
    assert "Check failed: last words" in done.stderr
    assert "INFO: wigwag's own, through sys.stderr" in done.stderr
    assert "chatter" not in done.stderr


@pytest.mark.parametrize(
    ("line", "dropped"),
    [
        ("INFO: Created TensorFlow Lite XNNPACK delegate for CPU.", True),
        ("WARNING: All log messages before absl::InitializeLog() is called are written to STDERR", True),
        ("W0000 00:00:1798101830.959295    7121 inference_feedback_manager.cc:114] Feedback manager", True),
        ("I20251220 12:00:01.000001  42 gl_context.cc:357] GL version: 3.2", True),
        ("[ WARN:0@1.3] global cap_v4l.cpp:913 open VIDEOIO(V4L2:/dev/video7): can't open camera", True),
        ("[ERROR:0@0.201] global obsensor_uvc_stream_channel.cpp:158 Camera index out of range", True),
        ("E0000 00:00:1798101830.959295    7121 graph.cc:10] a calculator failed", False),
        ("F0000 00:00:1798101830.959295    7121 graph.cc:7] Check failed: x", False),
        ("ERROR: tensorflow lite could not allocate tensors", False),
        ("[FATAL:0@1.0] global persistence.cpp:1 something", False),
        ("qt.qpa.xcb: could not connect to display :99", False),
        ("Traceback (most recent call last):", False),
    ],
)
def test_only_the_libraries_information_and_warnings_are_dropped(line: str, dropped: bool) -> None:
    assert (CHATTER.match(line) is not None) is dropped
