"""What tests ask about processes a run started."""

from __future__ import annotations

import ctypes
import signal
import time

import psutil


def die_with_parent() -> None:
    """A ``preexec_fn`` for a test's child: it is killed when the test's process dies
    (PR_SET_PDEATHSIG), so no child outlives the test."""
    ctypes.CDLL(None).prctl(1, signal.SIGKILL)


def process_gone(pid: int, timeout: float = 10.0) -> bool:
    """Whether process ``pid`` has exited (or is a zombie), or does within ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            if psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
                return True
        except psutil.NoSuchProcess:
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.05)
