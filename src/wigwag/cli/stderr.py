"""The CLI's stderr without the libraries' own chatter: MediaPipe's TensorFlow Lite and
absl lines (``Created TensorFlow Lite XNNPACK delegate``, ``W0000 ... Feedback manager
requires ...``) and OpenCV's log (``[ WARN:0@1.3] ... can't open camera by index``).

Those libraries write to file descriptor 2 from C++, past ``sys.stderr`` and
:mod:`logging`, some of it at any time of a run (absl's ``landmark_projection_calculator``
warning comes with the first detection), and none of their own settings quiets them from
here: ``GLOG_minloglevel``, ``TF_CPP_MIN_LOG_LEVEL`` and ``ABSL_MIN_LOG_LEVEL`` changed
nothing with mediapipe 0.10.21 (absl's log thresholds are flags of a C++ program, not
reachable from Python). So :func:`native_chatter_filtered` points descriptor 2 at a pipe
that a small filter process reads: it drops the lines of :data:`CHATTER` and passes
everything else on, unchanged and in order, while ``sys.stderr`` (wigwag's messages,
logging, the progress bars) writes to the terminal directly. A process, not a thread: when
a library aborts the process (a failed CHECK, Qt without a display), its last words are
still in the pipe, and the filter, which outlives it, passes them on.

Only the CLI uses this (``wigwag --verbose`` and ``WIGWAG_DEBUG=1`` leave stderr alone);
child processes the command starts (``launch``'s nodes) write through the same filter.
"""

from __future__ import annotations

import contextlib
import os
import re
import subprocess
import sys
from collections.abc import Iterator

__all__ = ["CHATTER", "native_chatter_filtered"]

#: Lines that libraries write on their own and a user has no use for (a match at the start).
CHATTER = re.compile(
    "|".join(
        (
            # TensorFlow Lite's information lines (its ERROR: lines pass).
            r"INFO: ",
            # absl before its logging is set up, once per process.
            r"WARNING: All log messages before absl::InitializeLog\(\) is called are written to STDERR",
            # absl and glog information and warnings (E and F, errors and fatal, pass);
            # the date is MMDD (glog: YYYYMMDD), and before absl is set up 0000 with the
            # seconds since 1970 for a time: W0000 00:00:1798101830.959295.
            r"[IW](?:\d{4}){1,2} [\d:.]+ +\d+ [\w.\-]+:\d+\] ",
            # OpenCV's log below FATAL (wigwag reports what failed in its own words).
            r"\[ *(?:VERBOSE|DEBUG|INFO|WARN|ERROR) *:\d+@ *[\d.]+\] ",
        )
    )
)

# The filter: stdin is the pipe, stdout the terminal's stderr. Signals that end the
# command (Ctrl-C goes to the whole process group) must not end the filter before it has
# passed on what the command still writes: it ends when the last writer has closed the pipe.
_FILTER = r"""
import os, re, signal, sys
for name in ("SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT"):
    if hasattr(signal, name):
        signal.signal(getattr(signal, name), signal.SIG_IGN)
chatter = re.compile(sys.argv[1].encode())
pending = b""
while chunk := os.read(0, 65536):
    *lines, pending = (pending + chunk).split(b"\n")
    kept = b"".join(line + b"\n" for line in lines if not chatter.match(line))
    if kept:
        os.write(1, kept)
if pending and not chatter.match(pending):
    os.write(1, pending)
"""

#: Seconds to wait at the end for the filter to pass on the last lines.
_DRAIN_TIMEOUT = 2.0


@contextlib.contextmanager
def native_chatter_filtered(*, enabled: bool = True) -> Iterator[None]:
    """Within the block, what is written to descriptor 2 other than through ``sys.stderr``
    passes through the filter (see the module's docstring); ``sys.stderr`` is a new stream
    on the terminal's descriptor. Does nothing when not ``enabled``, off POSIX, or when
    ``sys.stderr`` is not descriptor 2 (a test capturing it). On the way out descriptor 2
    and ``sys.stderr`` are put back and the filter is given time to pass on what it holds.
    For a process's main function: it leaves one descriptor open, to the terminal."""
    if not enabled or os.name != "posix" or _descriptor(sys.stderr) != 2:
        yield
        return
    original = sys.stderr
    original.flush()
    terminal = os.dup(2)
    read_end, write_end = os.pipe()
    try:
        filter_process = subprocess.Popen(
            [sys.executable, "-I", "-S", "-c", _FILTER, CHATTER.pattern],
            stdin=read_end,
            stdout=terminal,
            stderr=terminal,
        )
    except OSError:
        os.close(read_end)
        os.close(write_end)
        os.close(terminal)
        yield  # no filter to be had: the chatter shows, nothing else changes
        return
    os.close(read_end)
    os.dup2(write_end, 2)
    os.close(write_end)
    # Left open after the block, on a descriptor left open: a logging handler made inside
    # it keeps writing to the terminal through it until the process ends.
    direct = open(terminal, "w", buffering=1, encoding=original.encoding, errors=original.errors)  # noqa: SIM115
    sys.stderr = direct
    try:
        yield
    finally:
        direct.flush()
        if sys.stderr is direct:
            sys.stderr = original
        os.dup2(terminal, 2)  # the pipe's last write end here: the filter reads to its end
        with contextlib.suppress(subprocess.TimeoutExpired):
            filter_process.wait(timeout=_DRAIN_TIMEOUT)


def _descriptor(stream: object) -> int | None:
    try:
        return int(stream.fileno())  # type: ignore[attr-defined]
    except (AttributeError, OSError, ValueError):
        return None
