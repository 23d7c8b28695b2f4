"""The frame watchdog: a stop for the robot when frames stop coming, whatever the cause.

Every decision in wigwag runs on frame time, so a loop that is stuck (a camera blocking
inside ``read()``, a hung estimator, a full disk under the log) makes no decisions at all,
and a real robot keeps its last velocity. :class:`FrameWatchdog` is the one exception to
"time is an input": a thread that reads the monotonic clock and calls ``on_stall`` once when
no frame has arrived for ``timeout`` seconds, at that deadline rather than at the next
look. It fires again only after frames have resumed (``frame_arrived``) and stalled once
more, as the teleop deadman sends one zero and then nothing.

The silence is counted from when the last frame arrived, not from when its stages were
done: the deadman time is the robot's time without fresh input, and counting from the end
of the frame's processing made every stop late by that processing (0.51-0.57 s for a
0.5 s timeout, with the polling's lateness).

The callback runs on the watchdog's thread; the pipeline serialises it with its own robot
calls through a lock.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from types import TracebackType
from typing import cast

from wigwag.config import positive_option

__all__ = ["FrameWatchdog"]

logger = logging.getLogger(__name__)


class FrameWatchdog:
    """Calls ``on_stall(seconds_since_last_frame)`` once per stall of at least ``timeout``
    seconds (wall time). ``start`` the thread, call ``frame_arrived`` as each frame comes
    from the source, and ``stop`` (or leave the ``with`` block) at the end; ``stop`` waits
    for a callback that is running to finish. Injected ``clock`` is for tests (the thread
    still sleeps in wall time, at most a fifth of the timeout or 50 ms at a time)."""

    def __init__(
        self,
        timeout: float,
        on_stall: Callable[[float], None],
        *,
        clock: Callable[[], float] = time.monotonic,
        name: str = "wigwag-frame-watchdog",
    ) -> None:
        self.timeout = cast(float, positive_option("watchdog", "timeout", timeout))
        self._on_stall = on_stall
        self._clock = clock
        self._last = clock()
        self._fired = False
        self._stopping = threading.Event()
        self._thread = threading.Thread(target=self._watch, name=name, daemon=True)
        self.stalls = 0

    def start(self) -> FrameWatchdog:
        self._last = self._clock()
        self._thread.start()
        return self

    def frame_arrived(self) -> None:
        """A frame came from the source: the next stall is measured from now."""
        self._last = self._clock()
        self._fired = False

    def stop(self) -> None:
        self._stopping.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join()

    def _watch(self) -> None:
        # Sleeping until the deadline (never longer than a fraction of the timeout, so that a
        # frame's arrival is seen) makes the stop due at the deadline, not up to a poll later.
        period = min(0.05, self.timeout / 5)
        while True:
            due = self._last + self.timeout - self._clock()
            if self._stopping.wait(period if self._fired else min(period, max(0.0, due))):
                return
            silent = self._clock() - self._last
            if self._fired or silent < self.timeout:
                continue
            self._fired = True
            self.stalls += 1
            try:
                self._on_stall(silent)
            except Exception:  # the watchdog must outlive a failing robot link
                logger.exception("the frame watchdog's stop failed")

    def __enter__(self) -> FrameWatchdog:
        return self.start()

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.stop()
