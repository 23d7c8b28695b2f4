"""The guard beside a run: a :mod:`wigwag.nodes.guard` relay in a child process.

A run that drives a ROS 2 robot stops it on every way out it sees (the end of input, an
error, SIGTERM, SIGHUP, Ctrl-C, a stall), but a process that is killed (SIGKILL, the
out-of-memory killer) or frozen sends nothing, and the base goes on obeying the last
Twist. So ``wigwag run --robot ros2`` (and ``demo``) start :class:`GuardProcess`, as
``wigwag launch`` starts ``wigwag node guard``: the robot's Twists go to ``<cmd_vel>_in``,
the guard relays them to ``cmd_vel``, publishes one zero when they go quiet for its
watchdog, and a zero when it ends.

It ends when the run closes it, and as soon as the run is gone: its standard input is a
pipe from the run that nothing is ever written to, and the kernel closes the run's end
however the run dies, so the guard reads end-of-file within its 50 ms loop and sends the
zero then, without waiting for its watchdog. It runs in a session of its own, so a Ctrl-C
or a SIGHUP from the terminal reaches only the run, whose final zero the guard relays
before the run closes it. A guard that dies while the run goes on is started again (after
0.2 s, at most 5 times, as ``launch`` does); a new guard's first word is a zero Twist.

``python -m wigwag.nodes.guard_process SPEC_JSON`` is the child's side: the pipeline spec
whose guard, robot and nodes sections say what the guard relays (:func:`wigwag.nodes.guard.run_guard`).
"""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from types import TracebackType
from typing import Protocol, runtime_checkable

from wigwag.errors import BackendError
from wigwag.nodes.guard import check_guard, run_guard
from wigwag.ros.names import resolve_topic
from wigwag.shutdown import stop_requested
from wigwag.spec import PipelineSpec

__all__ = ["GuardProcess", "main"]

logger = logging.getLogger(__name__)

#: A guard that dies while its run goes on is started again after this delay, at most this
#: many times (``wigwag launch``'s values).
RESPAWN_DELAY_S = 0.2
RESPAWNS = 5
#: How long :meth:`GuardProcess.close` waits for the guard to send its zero and exit.
EXIT_S = 5.0


@runtime_checkable
class _Connects(Protocol):
    """A robot that can say whether its cmd_vel has a reader (the ros2 robot)."""

    def wait_for_connection(self, *, timeout: float, odometry: bool = True) -> bool: ...


class GuardProcess:
    """A guard relaying ``spec.guard.input`` to its ``output`` in a child process, started
    here; :meth:`close` (or leaving the ``with`` block) stops it with its zero Twist."""

    def __init__(self, spec: PipelineSpec) -> None:
        check_guard(spec)
        self.spec = spec
        self.input = resolve_topic(spec.guard.input, namespace=spec.robot.namespace)
        self.output = resolve_topic(spec.guard.output, namespace=spec.robot.namespace)
        self._argv = [sys.executable, "-m", __name__, spec.model_dump_json()]
        self._lock = threading.Lock()
        self._closing = threading.Event()
        self.restarts = 0
        self._child = self._spawn()
        self._monitor = threading.Thread(target=self._respawn, name="wigwag-guard-monitor", daemon=True)
        self._monitor.start()

    @property
    def pid(self) -> int:
        """The process id of the guard running now."""
        return self._child.pid

    def describe(self) -> str:
        return f"a guard (pid {self.pid}) relays {self.input} to {self.output}"

    def _spawn(self) -> subprocess.Popen[bytes]:
        # stdin: the lifeline (see the module's docstring); stdout is unused.
        return subprocess.Popen(
            self._argv, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, start_new_session=True
        )

    def _respawn(self) -> None:
        while True:
            code = self._child.wait()
            if self._closing.wait(RESPAWN_DELAY_S):
                return
            with self._lock:
                if self._closing.is_set():
                    return
                if self.restarts >= RESPAWNS:
                    logger.error(
                        "the guard exited with code %s after %d restarts; %s gets no more commands",
                        code,
                        self.restarts,
                        self.output,
                    )
                    return
                self.restarts += 1
                logger.error(
                    "the guard exited with code %s; started it again (%d of %d)",
                    code,
                    self.restarts,
                    RESPAWNS,
                )
                self._child = self._spawn()

    def wait_relaying(self, robot: object, *, timeout: float = 30.0) -> None:
        """Block until the guard has subscribed to ``robot``'s Twists (a ros2 robot), so that
        none of the run's commands is sent before it listens. Raises BackendError when the
        guard exits first or ``timeout`` seconds pass."""
        if not isinstance(robot, _Connects):
            raise TypeError(f"a guard relays a ros2 robot's Twists, not {robot!r}'s")
        deadline = time.monotonic() + timeout
        child = self._child
        while not robot.wait_for_connection(timeout=0.05, odometry=False):
            code = child.poll()
            if code is not None:
                raise BackendError(f"the guard for {self.output} exited with code {code} as it started")
            if time.monotonic() >= deadline:
                raise BackendError(
                    f"the guard for {self.output} did not subscribe to {self.input} within {timeout:g} s"
                )

    def close(self) -> None:
        """Stop the guard: it relays what is still coming, sends its zero and exits. Waits
        up to 5 s for it, then kills it. Idempotent."""
        with self._lock:
            if self._closing.is_set():
                return
            self._closing.set()
            child = self._child
        if child.stdin is not None:
            child.stdin.close()  # end-of-file: the guard's cue to stop
        try:
            code = child.wait(timeout=EXIT_S)
        except subprocess.TimeoutExpired:
            logger.error("the guard (pid %d) did not stop within %g s; killing it", child.pid, EXIT_S)
            child.kill()
            code = child.wait()
        if code != 0:
            logger.warning("the guard (pid %d) exited with code %s", child.pid, code)

    def __enter__(self) -> GuardProcess:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


def main(argv: Sequence[str] | None = None) -> int:
    """The child: relay until the run closes the pipe on stdin (or is gone) or a signal
    comes; then the zero Twist, and 0. Returns 1 when DDS fails."""
    args = sys.argv[1:] if argv is None else list(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    # The relay warns at every silence, which after a run's stop is every time the robot
    # rests; beside a run only its failures are news.
    logging.getLogger("wigwag.nodes.guard").setLevel(logging.ERROR)
    spec = PipelineSpec.model_validate_json(args[0])
    run_gone = threading.Event()

    def watch_lifeline() -> None:
        while os.read(0, 4096):
            pass
        run_gone.set()

    threading.Thread(target=watch_lifeline, name="wigwag-guard-lifeline", daemon=True).start()
    with stop_requested("guard") as stop:
        try:
            run_guard(spec, should_stop=lambda: stop.requested or run_gone.is_set())
        except BackendError as err:
            logger.error("guard: %s", err)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
