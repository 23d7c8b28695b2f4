"""What tests ask about processes a run started."""

from __future__ import annotations

import time

import psutil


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
