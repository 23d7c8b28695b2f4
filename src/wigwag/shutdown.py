"""SIGTERM and SIGHUP end a run the way Ctrl-C does: through every ``finally``.

systemd, ``docker stop``, ``kill`` and a closed terminal send SIGTERM or SIGHUP, whose
default action ends the process at once: the pipeline's stop is never sent, the log loses
its tail and a bag its index. Inside :func:`stop_on_signals` (the CLI wraps every command
in it) those signals, and SIGINT, raise :class:`TerminationRequest` in the main thread
instead, a ``KeyboardInterrupt``, so every path that already stops the robot on Ctrl-C
does so for them too.

A signal must not cut the stopping itself short: inside :func:`signals_deferred` (the
pipeline's clean-up) a signal is only noted and raised when the block ends, and once one
``TerminationRequest`` has been raised, later signals are logged and ignored, so that a
second SIGTERM from an impatient supervisor cannot interrupt the stop the first one began.
A process stuck in a C call (a camera blocking inside ``read``) runs the handler only
when the call returns; the frame watchdog has stopped the robot by then.

Loops that poll instead (the ROS 2 nodes, the guard) use :func:`stop_requested`: the same
signals set a flag that the loop looks at, and the loop stops the robot itself.
"""

from __future__ import annotations

import logging
import signal
import threading
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from types import FrameType
from typing import Any

__all__ = [
    "HANDLED_SIGNALS",
    "StopRequest",
    "TerminationRequest",
    "signals_deferred",
    "stop_on_signals",
    "stop_requested",
]

logger = logging.getLogger(__name__)

#: The signals that end a run cleanly.
HANDLED_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class TerminationRequest(KeyboardInterrupt):
    """A signal asked the process to end; ``exit_code`` is the shell's 128 + signal number."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(f"{signal.Signals(signum).name} received")

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


class _State:
    def __init__(self) -> None:
        self.deferring = 0
        self.pending: int | None = None
        self.raised = False


_state = _State()


def _on_signal(signum: int, frame: FrameType | None) -> None:
    name = signal.Signals(signum).name
    if _state.raised:
        logger.warning("%s received while already stopping; ignored (SIGKILL forces an exit)", name)
        return
    if _state.deferring:
        logger.warning("%s received while stopping the robot; exiting once that is done", name)
        if _state.pending is None:
            _state.pending = signum
        return
    _state.raised = True
    raise TerminationRequest(signum)


@contextmanager
def stop_on_signals(signals: Sequence[signal.Signals] = HANDLED_SIGNALS) -> Iterator[None]:
    """Turn ``signals`` into :class:`TerminationRequest` while the block runs; the previous
    handlers come back after. Outside the main thread (where Python cannot take signals)
    this does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous: dict[signal.Signals, Any] = {sig: signal.signal(sig, _on_signal) for sig in signals}
    _state.pending, _state.raised = None, False
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


@contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold back :class:`TerminationRequest` until the block ends (nesting allowed): for
    the clean-up that stops the robot, closes the log and finishes a recording."""
    _state.deferring += 1
    try:
        yield
    finally:
        _state.deferring -= 1
        if _state.deferring == 0 and _state.pending is not None and not _state.raised:
            signum, _state.pending = _state.pending, None
            _state.raised = True
            raise TerminationRequest(signum)


class StopRequest:
    """Set by one of the handled signals inside :func:`stop_requested`; a polling loop
    looks at ``requested`` (``signum`` says which signal) at least every ``poll`` seconds."""

    def __init__(self, *, poll: float = 0.05) -> None:
        self.requested = False
        self.signum: int | None = None
        self._poll = poll

    def sleep(self, seconds: float) -> bool:
        """Sleep up to ``seconds``, waking early on a stop request; True when one came."""
        deadline = time.monotonic() + seconds
        while not self.requested and (left := deadline - time.monotonic()) > 0:
            time.sleep(min(left, self._poll))
        return self.requested


@contextmanager
def stop_requested(owner: str, signals: Sequence[signal.Signals] = HANDLED_SIGNALS) -> Iterator[StopRequest]:
    """Turn ``signals`` into a :class:`StopRequest` flag while the block runs (main thread
    only; elsewhere the caller handles signals, and a warning says so); the previous
    handlers come back after. ``owner`` names the loop in the log."""
    stop = StopRequest()

    def request_stop(signum: int, frame: FrameType | None) -> None:
        stop.requested = True
        stop.signum = signum
        logger.info("%s: %s received", owner, signal.Signals(signum).name)

    previous: dict[signal.Signals, Any] = {}
    try:
        for sig in signals:
            previous[sig] = signal.signal(sig, request_stop)
    except ValueError:
        names = ", ".join(sig.name for sig in signals)
        logger.warning("%s: not in the main thread; %s are not handled here", owner, names)
    try:
        yield stop
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
