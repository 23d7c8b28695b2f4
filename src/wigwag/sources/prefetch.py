"""Reading a source on a thread of its own, ahead of the pipeline (``source.prefetch``).

Decoding a video frame (or grabbing a camera's) and estimating the previous one then run
at the same time, on two cores, where a serial loop does one after the other. What the
pipeline decides does not change:

- a file (any source that is not :attr:`~wigwag.sources.base.SourceBase.newest_only`):
  at most ``depth`` decoded frames wait, every frame is handed out once, in order, so a
  run logs byte for byte what a serial run logs;
- a camera (``newest_only``): only the newest grabbed frame waits; an older one that the
  pipeline had no time for is dropped, so a frame is never older than one grab and no
  queue grows however slow the estimator is.

An exception raised by the source's ``read`` is raised by :meth:`ReadAhead.read` in its
place (after the frames read before it); the end of the source is None, as from the
source itself.
"""

from __future__ import annotations

import logging
import threading
from collections import deque
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from wigwag.sources.base import Source
from wigwag.types import Frame

__all__ = ["ReadAhead", "read_ahead"]

logger = logging.getLogger(__name__)

#: Seconds the caller's ``read`` waits at a time: short, so Ctrl-C is acted on at once.
_WAIT_S = 0.1
#: Seconds :meth:`ReadAhead.running` waits on the way out for a reader still inside the
#: source's ``read`` (a hung camera driver) before it leaves it behind.
JOIN_TIMEOUT_S = 2.0


class ReadAhead:
    """Frames of ``source`` read by a thread ahead of :meth:`read`, ``depth`` at most
    waiting (``newest_only``: the newest one only, older ones dropped).

    The thread runs inside :meth:`running` only and has ended when it returns, however
    the ``with`` block is left; frames read ahead and not yet taken are kept for the next
    :meth:`running`, so a run stopped after ``max_frames`` loses none. The source itself
    is not closed: its opener closes it.
    """

    def __init__(self, source: Source, depth: int = 1, *, newest_only: bool = False) -> None:
        if depth < 1:
            raise ValueError(f"a read-ahead needs depth >= 1, got {depth}")
        self.source = source
        self.depth = depth
        self.newest_only = newest_only
        self._items: deque[Frame | BaseException | None] = deque()
        self._changed = threading.Condition()
        self._ended = False  # the source returned None or raised: nothing more to read
        self._arrived: Callable[[], None] | None = None
        self._prepare: Callable[[Frame], None] | None = None

    @contextmanager
    def running(
        self,
        *,
        arrived: Callable[[], None] | None = None,
        prepare: Callable[[Frame], None] | None = None,
    ) -> Iterator[ReadAhead]:
        """The reader thread, started on entry and ended (joined) on the way out.

        ``arrived`` (a frame watchdog's) is called as each frame comes from the source, on
        the reader's thread, so a frame that waits for the pipeline is not counted as a
        stall; with ``newest_only`` it is called as :meth:`read` hands a frame out, since a
        camera's grabs go on while the pipeline hangs, which a watchdog must still see.
        ``prepare`` (an estimator's) is called on the reader's thread with each frame read,
        before it is handed out: work on one frame that needs no earlier one.
        """
        self._arrived, self._prepare = arrived, prepare
        stop = threading.Event()
        thread = threading.Thread(target=self._fill, args=(stop,), name="wigwag-read-ahead", daemon=True)
        thread.start()
        try:
            yield self
        finally:
            with self._changed:
                stop.set()
                self._changed.notify_all()
            thread.join(JOIN_TIMEOUT_S)
            if thread.is_alive():
                logger.warning(
                    "%s: still inside read() %.1f s after the run ended; its reader thread is left behind",
                    self.source.name,
                    JOIN_TIMEOUT_S,
                )

    def read(self) -> Frame | None:
        """The next frame (the newest, with ``newest_only``), waiting for it; None at the
        end of the source. Raises what the source's ``read`` raised."""
        with self._changed:
            while not self._items:
                if self._ended:
                    return None
                self._changed.wait(_WAIT_S)
            item = self._items.popleft()
            self._changed.notify_all()
        if isinstance(item, BaseException):
            raise item
        if self.newest_only and item is not None and self._arrived is not None:
            self._arrived()
        return item

    def _fill(self, stop: threading.Event) -> None:
        while True:
            with self._changed:
                while not self.newest_only and len(self._items) >= self.depth and not stop.is_set():
                    self._changed.wait()
                if stop.is_set() or self._ended:
                    return
            item: Frame | BaseException | None
            try:
                item = self.source.read()
                if item is not None and self._prepare is not None:
                    self._prepare(item)
            except BaseException as err:  # handed to the caller, whose read raises it
                item = err
            if not self.newest_only and isinstance(item, Frame) and self._arrived is not None:
                self._arrived()
            with self._changed:
                if self.newest_only and isinstance(item, Frame):
                    self._items.clear()  # only frames wait: the end and errors end the reading
                self._items.append(item)
                self._ended = not isinstance(item, Frame)
                self._changed.notify_all()


@contextmanager
def read_ahead(source: Source, prefetch: int) -> Iterator[Callable[[], Frame | None]]:
    """``source``'s ``read`` for one pass over it: read ahead on a thread of its own with
    ``prefetch`` frames (1 or 2; ended on the way out), the source's own with 0."""
    if not prefetch:
        yield source.read
        return
    ahead = ReadAhead(source, prefetch, newest_only=bool(getattr(source, "newest_only", False)))
    with ahead.running():
        yield ahead.read
