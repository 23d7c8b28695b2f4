"""When each Twist on a topic reached another process: a DDS reader in a child process.

A command's delay on the wire is the time from its publication to its arrival at a reader
that is not the publisher (the base's driver, or a guard in between). :class:`TwistReceipts`
starts ``python -m wigwag.ros.receipts`` with a reader on each topic asked for; the child
notes the arrival of every Twist on ``time.monotonic()``, and hands the list back when
stopped::

    with TwistReceipts(("cmd_vel",), namespace="/robot1") as receipts:
        receipts.wait_for_publishers(timeout=10.0)
        ...  # drive the robot
        arrivals = receipts.stop()

On Linux ``time.monotonic()`` and ``time.perf_counter()`` both read ``CLOCK_MONOTONIC``
(``time.get_clock_info``), one clock for the whole machine (seconds since boot), so an
arrival stamped in the child and a publication stamped in the parent are on one time
axis. :meth:`TwistReceipts.clock_bracket` checks that: the child's reading must fall
between two of the parent's taken around it. :func:`match_receipts` pairs the Twists a
process sent with their arrivals.

The child takes what arrives on a thread per topic, blocked in DDS (ctypes lets go of the
GIL there), so an arrival is stamped when its reader wakes. Its readers keep the last
``depth`` Twists (1000), more than a run's frames between two takes. It ends when its stdin
closes (:meth:`~TwistReceipts.stop`), or after ``max_seconds`` on its own.

Importing this module needs the ``cyclonedds`` package only in the child.
"""

from __future__ import annotations

import argparse
import json
import logging
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from types import TracebackType
from typing import IO, Any

from wigwag.errors import BackendError

__all__ = ["Receipt", "TwistReceipts", "match_receipts"]

logger = logging.getLogger(__name__)

#: History kept by the child's readers: more Twists than arrive between two of its takes.
DEPTH = 1000
#: How long the child blocks in DDS at a time, so it sees its stdin close promptly.
_WAIT_S = 0.05


@dataclass(frozen=True)
class Receipt:
    """One Twist as the child received it: on which topic, when (the child's
    ``time.monotonic()``), and its ``linear.x`` and ``angular.z``."""

    topic: str
    at: float
    linear: float
    angular: float

    @property
    def zero(self) -> bool:
        """Whether it tells the robot to stand still (in the two components a base obeys)."""
        return self.linear == 0.0 and self.angular == 0.0


def match_receipts(
    sent: Sequence[tuple[float, float, float]], receipts: Sequence[Receipt]
) -> list[Receipt | None]:
    """For each Twist sent, as ``(at, linear, angular)`` in the order sent, its arrival
    among ``receipts`` (of one topic, in arrival order), or None if it never arrived.

    One writer's samples arrive in order (reliable DDS), so the pairing walks both lists
    once: a Twist's arrival is the first receipt after the previous one's with the same
    values and an arrival time not before its sending (the same clock). Twists that no one
    of ``sent`` made (a guard's zero when it starts, or after silence) are passed over."""
    matched: list[Receipt | None] = []
    position = 0
    for at, linear, angular in sent:
        found = next(
            (
                i
                for i in range(position, len(receipts))
                if receipts[i].at >= at and (receipts[i].linear, receipts[i].angular) == (linear, angular)
            ),
            None,
        )
        if found is None:
            matched.append(None)
            continue
        matched.append(receipts[found])
        position = found + 1
    return matched


class TwistReceipts:
    """A child process with a Twist reader on each of ``topics`` (resolved in
    ``namespace``; ``stamped``: TwistStamped), on the DDS domain and network of this
    process's environment (``ROS_DOMAIN_ID``, ``CYCLONEDDS_URI``). A context manager: the
    child is started on entry (BackendError when it does not come up within
    ``start_timeout`` seconds) and killed on exit if :meth:`stop` has not ended it."""

    def __init__(
        self,
        topics: Sequence[str] = ("cmd_vel",),
        *,
        namespace: str = "/",
        stamped: bool = False,
        start_timeout: float = 30.0,
        max_seconds: float = 600.0,
    ) -> None:
        self.topics = tuple(topics)
        self.namespace = namespace
        self.stamped = stamped
        self.start_timeout = start_timeout
        self.max_seconds = max_seconds
        self._child: subprocess.Popen[str] | None = None

    def __enter__(self) -> TwistReceipts:
        args = [sys.executable, "-m", "wigwag.ros.receipts", "--namespace", self.namespace]
        args += ["--max-seconds", str(self.max_seconds), *(["--stamped"] if self.stamped else [])]
        args += [arg for topic in self.topics for arg in ("--topic", topic)]
        self._child = subprocess.Popen(
            args, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        try:
            self._expect("ready", timeout=self.start_timeout)
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def _running(self) -> subprocess.Popen[str]:
        if self._child is None or self._child.stdin is None or self._child.stdin.closed:
            raise BackendError("the Twist receipts child is not running (use it as a context manager)")
        return self._child

    def _ask(self, request: str) -> str:
        child = self._running()
        assert child.stdin is not None
        child.stdin.write(request + "\n")
        child.stdin.flush()
        return self._expect(request, timeout=self.start_timeout)

    def _expect(self, word: str, *, timeout: float) -> str:
        """The rest of the child's next line, which must start with ``word``."""
        child = self._running()
        line = _read_line(child.stdout, timeout)
        if line is None or not line.startswith(word):
            child.kill()
            err = child.stderr.read() if child.stderr is not None else ""
            raise BackendError(
                f"the Twist receipts child said {line!r}, not {word!r}, within {timeout:g} s: {err.strip()}"
            )
        return line[len(word) :].strip()

    def clock_bracket(self) -> tuple[float, float, float]:
        """This process's ``time.monotonic()`` before asking, the child's, and this
        process's after its answer: one clock when the middle one lies between the others."""
        before = time.monotonic()
        child = float(self._ask("clock"))
        return before, child, time.monotonic()

    def publisher_counts(self) -> list[int]:
        """How many writers each topic's reader has matched now."""
        return [int(n) for n in json.loads(self._ask("publishers"))]

    def wait_for_publishers(self, *, timeout: float) -> bool:
        """Block until every topic's reader has matched a writer, or ``timeout`` seconds
        pass; True when they all have."""
        deadline = time.monotonic() + timeout
        while min(self.publisher_counts()) < 1:
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.01)
        return True

    def stop(self, *, settle: float = 0.3) -> list[Receipt]:
        """Wait ``settle`` seconds for Twists still on their way, end the child and return
        every Twist it received, in arrival order."""
        time.sleep(settle)
        child = self._running()
        try:  # closing its stdin, which is the child's cue to end
            out, err = child.communicate(timeout=self.start_timeout)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
            raise BackendError("the Twist receipts child did not end when asked") from None
        lines = [line for line in out.splitlines() if line.startswith("receipts ")]
        if child.returncode != 0 or not lines:
            raise BackendError(f"the Twist receipts child failed (exit {child.returncode}): {err.strip()}")
        rows = json.loads(lines[-1][len("receipts ") :])
        return sorted((Receipt(*row) for row in rows), key=lambda r: r.at)

    def close(self) -> None:
        """Kill the child if it is still running. Idempotent."""
        child, self._child = self._child, None
        if child is not None and child.poll() is None:
            child.kill()
            child.wait()


def _read_line(stream: IO[str] | None, timeout: float) -> str | None:
    """The next line of ``stream`` (without its end), or None at its end or after
    ``timeout`` seconds."""
    if stream is None:
        return None
    got: list[str] = []
    reader = threading.Thread(target=lambda: got.append(stream.readline()), daemon=True)
    reader.start()
    reader.join(timeout)
    return got[0].rstrip("\n") if got and got[0] else None


# --- The child ------------------------------------------------------------------------


def _listen(subscription: Any, stamped: bool, out: list[list[Any]], done: threading.Event) -> None:
    while not done.is_set():
        if subscription.wait(timeout=_WAIT_S):
            _listen_once(subscription, stamped, out)


def _listen_once(subscription: Any, stamped: bool, out: list[list[Any]]) -> None:
    """Take what has arrived, each stamped with the moment the reader woke to it."""
    at = time.monotonic()
    for message in subscription.take():
        twist = message.twist if stamped else message
        out.append([subscription.topic, at, twist.linear.x, twist.angular.z])


def _answer(readers: Sequence[Any], done: threading.Event) -> None:
    """Answer the parent's questions on stdin until it closes (the cue to end)."""
    for line in sys.stdin:
        if line.strip() == "clock":
            print(f"clock {time.monotonic()!r}", flush=True)
        elif line.strip() == "publishers":
            print(f"publishers {json.dumps([r.publisher_count for r in readers])}", flush=True)
    done.set()


def _child_main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m wigwag.ros.receipts", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--topic", action="append", required=True, help="a Twist topic to read")
    parser.add_argument("--namespace", default="/", help="where relative topics resolve")
    parser.add_argument("--stamped", action="store_true", help="TwistStamped instead of Twist")
    parser.add_argument("--max-seconds", type=float, default=600.0, help="end on its own after this")
    args = parser.parse_args(argv)
    from wigwag.ros.messages import Twist, TwistStamped
    from wigwag.ros.qos import QosProfile
    from wigwag.ros.transport import DdsTransport

    done = threading.Event()
    received: list[list[Any]] = []
    with DdsTransport(namespace=args.namespace) as dds:
        kind = TwistStamped if args.stamped else Twist
        readers = [dds.subscription(topic, kind, qos=QosProfile(depth=DEPTH)) for topic in args.topic]
        threads = [
            threading.Thread(target=_listen, args=(reader, args.stamped, received, done), daemon=True)
            for reader in readers
        ]
        for thread in threads:
            thread.start()
        print("ready", flush=True)
        threading.Thread(target=_answer, args=(readers, done), daemon=True).start()
        done.wait(args.max_seconds)
        done.set()
        for thread in threads:
            thread.join()
        # One last look, for what came as the threads ended.
        for reader in readers:
            if reader.wait(timeout=0.0):
                _listen_once(reader, args.stamped, received)
    print(f"receipts {json.dumps(received)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(_child_main())
