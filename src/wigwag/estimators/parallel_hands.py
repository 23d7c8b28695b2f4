"""MediaPipe Hands in worker processes taking frames in turn (``estimator.workers``).

One MediaPipe hand graph runs on one core (its CPU time equals its wall time, measured in
``benchmarks/bench_hands_peer.py``), and it is about 80–90 % of a frame's time. So
:class:`ParallelHands` runs ``workers`` graphs, each in a process of its own (started with
``spawn``, each building its own :class:`~wigwag.estimators.MediaPipeHands`), and deals
the frames out in turn: frame *k* goes to graph *k mod workers*. A frame's image goes to its
worker through shared memory (one copy, no pickling); its hands come back as small arrays.

The pipeline's read-ahead calls :meth:`ParallelHands.prepare` with the next frame while the
current one is estimated, which hands it to the next graph at once: two graphs work at the
same time, and a frame still waits only for its own graph. :meth:`ParallelHands.estimate`
returns each frame's hands, in the pipeline's order.

Each graph tracks a hand from the landmarks of the last frame *it* saw, two frames back
with two workers; the landmarks therefore differ slightly from one serial graph's (see the
"Throughput" section of docs/latency.md for how much on the shared videos).

Workers end with :meth:`ParallelHands.close`, with the parent process (their end of the pipe
closes) and never on Ctrl-C alone (the parent ends them). A worker that dies or hangs makes
``estimate`` raise :class:`~wigwag.errors.BackendError`, which ends the run with the robot
stopped.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import signal
import threading
import time
import weakref
from collections.abc import Sequence
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from multiprocessing.shared_memory import SharedMemory
from typing import Any

import numpy as np

from wigwag.errors import BackendError, ConfigError
from wigwag.estimators.mediapipe_solutions import MediaPipeHands, checked_image
from wigwag.skeletons import MP_HAND21
from wigwag.types import Frame, Skeleton

__all__ = ["ParallelHands", "hands_estimator"]

logger = logging.getLogger(__name__)

#: Seconds a worker may take to import MediaPipe and build its graph (about 1 s idle; a
#: loaded machine is slower).
START_TIMEOUT_S = 120.0
#: Seconds one frame may take in a worker before it counts as hung (a frame takes ~10 ms).
FRAME_TIMEOUT_S = 30.0
#: Seconds a worker gets to end on its own at close before it is terminated, then killed.
JOIN_TIMEOUT_S = 2.0
#: Frames queued and not yet sent beyond which the oldest are dropped: a file's read-ahead
#: queues at most its depth (4) plus one; a camera's grabs can outrun the workers.
MAX_QUEUED = 8
#: Seconds between checks that a worker is still alive while its answer is awaited.
_POLL_S = 0.2

#: One hand as a worker sends it: points, scores, world points (or None), handedness.
_Hand = tuple[np.ndarray, np.ndarray, np.ndarray | None, str | None]


def _serve(connection: Connection, options: dict[str, Any]) -> None:
    """A worker's loop: build a graph, then answer ``(memory, shape, t, index, source)``
    requests with ``("ok", hands)`` or ``("error", text)`` until None or the end of the pipe."""
    # Ctrl-C and a closed terminal reach the whole process group; the parent ends its
    # workers itself, after the frame in hand, so the run's last frame is estimated.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
    try:
        hands = MediaPipeHands(**options)
    except Exception as err:
        connection.send(("error", f"{type(err).__name__}: {err}"))
        return
    connection.send(("ready", os.getpid()))
    memories: dict[str, SharedMemory] = {}
    try:
        while True:
            try:
                request = connection.recv()
            except EOFError:
                return  # the parent is gone
            if request is None:
                return
            name, shape, t, index, source = request
            if name not in memories:
                memories[name] = SharedMemory(name=name)
            image: np.ndarray = np.ndarray(shape, dtype=np.uint8, buffer=memories[name].buf)
            try:
                found = hands.estimate(Frame(t=t, index=index, image=image, source=source))
                answer: tuple[str, Any] = (
                    "ok",
                    [(s.points, s.scores, s.world, s.handedness) for s in found],
                )
            except Exception as err:
                answer = ("error", f"{type(err).__name__}: {err}")
            del image  # a view of the memory, which cannot close while one exists
            try:
                connection.send(answer)
            except OSError:
                return  # the parent is gone
    finally:
        hands.close()
        for memory in memories.values():
            memory.close()


@dataclass(eq=False)
class _Job:
    """A frame for the workers: its image until it is sent, the worker it went to, and
    (once received) the hands found."""

    frame: Frame
    image: np.ndarray | None
    worker: _Worker | None = None
    hands: list[_Hand] | None = None


@dataclass(eq=False)
class _Worker:
    """One worker process, its end of the pipe, its shared image memory and its job."""

    number: int
    process: Any  # multiprocessing's SpawnProcess
    connection: Connection
    memory: SharedMemory | None = None
    job: _Job | None = None  # sent, answer not yet received
    memories: list[SharedMemory] = field(default_factory=list)

    def send(self, job: _Job) -> None:
        image = job.image
        assert image is not None
        if self.memory is None or self.memory.size < image.nbytes:
            # A larger frame than any before: a new memory (the worker opens it by name).
            self.memory = SharedMemory(create=True, size=max(image.nbytes, 1))
            self.memories.append(self.memory)
        np.ndarray(image.shape, dtype=np.uint8, buffer=self.memory.buf)[...] = image
        frame = job.frame
        try:
            self.connection.send((self.memory.name, image.shape, frame.t, frame.index, frame.source))
        except OSError as err:
            raise self.died(err) from None
        job.image, job.worker, self.job = None, self, job

    def died(self, why: object) -> BackendError:
        return BackendError(
            f"MediaPipe Hands worker {self.number} (pid {self.process.pid}) died: {why} "
            f"(exit code {self.process.exitcode})"
        )

    def receive(self, timeout: float) -> tuple[str, Any]:
        """The worker's next answer; :class:`BackendError` when it died or hung."""
        deadline = time.monotonic() + timeout
        while not self.connection.poll(_POLL_S):
            if not self.process.is_alive():
                raise self.died("it ended")
            if time.monotonic() > deadline:
                raise BackendError(
                    f"MediaPipe Hands worker {self.number} (pid {self.process.pid}) gave no answer "
                    f"in {timeout:g} s"
                )
        try:
            answer: tuple[str, Any] = self.connection.recv()
        except (EOFError, OSError) as err:
            raise self.died(err or "its pipe closed") from None
        return answer


def _end_workers(workers: Sequence[_Worker]) -> None:
    """Ask every worker to end, wait a little, then terminate and kill what is left, and
    free the shared memory. Safe to call twice."""
    for worker in workers:
        with contextlib.suppress(OSError, ValueError):  # dead already, or the pipe closed
            worker.connection.send(None)
    deadline = time.monotonic() + JOIN_TIMEOUT_S
    for worker in workers:
        worker.process.join(max(0.0, deadline - time.monotonic()))
        if worker.process.is_alive():
            logger.warning("MediaPipe Hands worker %d did not end; terminating it", worker.number)
            worker.process.terminate()
            worker.process.join(JOIN_TIMEOUT_S)
        if worker.process.is_alive():
            worker.process.kill()
            worker.process.join(JOIN_TIMEOUT_S)
        worker.connection.close()
        for memory in worker.memories:
            memory.close()
            with contextlib.suppress(FileNotFoundError):
                memory.unlink()
        worker.memories.clear()
        worker.memory = None


class ParallelHands:
    """MediaPipe Hands (:class:`~wigwag.estimators.MediaPipeHands`, the same options) in
    ``workers`` processes taking frames in turn; see the module's docstring.

    Frames are estimated in the order ``estimate`` is given them; a frame passed to
    ``prepare`` and never to ``estimate`` (a camera's dropped frame) is skipped. Bad frames
    give what the serial estimator gives: no image or one MediaPipe cannot take, no hands.
    """

    def __init__(self, *, workers: int = 2, **options: Any) -> None:
        if workers < 1:
            raise ConfigError(f"hands workers must be at least 1, got {workers!r}")
        self._check(options)
        self.mirrored = bool(options.get("mirrored", False))
        self.max_num_hands = int(options.get("max_num_hands", 2))
        self._lock = threading.Lock()
        self._jobs: list[_Job] = []  # handed out and not yet estimated, oldest first
        self._turn = 0
        self._workers: list[_Worker] = []
        self._closed = False
        self._finalizer = weakref.finalize(self, _end_workers, self._workers)
        context = multiprocessing.get_context("spawn")
        try:
            for number in range(workers):
                ours, theirs = context.Pipe()
                process = context.Process(
                    target=_serve, args=(theirs, options), name=f"wigwag-hands-{number}", daemon=True
                )
                process.start()
                theirs.close()
                self._workers.append(_Worker(number, process, ours))
            for worker in self._workers:
                kind, detail = worker.receive(START_TIMEOUT_S)
                if kind != "ready":
                    raise BackendError(f"MediaPipe Hands worker {worker.number} could not start: {detail}")
        except BaseException:
            self.close()
            raise
        # Said at warning level: each graph tracks from the frame it saw last, N frames back,
        # and on a fast hand that gives other answers than one graph (docs/latency.md).
        logger.warning(
            "MediaPipe Hands runs in %d worker processes, taking frames in turn; each tracks "
            "every %dth frame, so a fast hand can be fitted worse than with one graph",
            workers,
            workers,
        )

    @staticmethod
    def _check(options: dict[str, Any]) -> None:
        # The workers would find the same errors, later and less plainly.
        unknown = set(options) - {
            "max_num_hands",
            "model_complexity",
            "min_detection_confidence",
            "min_tracking_confidence",
            "static_image_mode",
            "mirrored",
        }
        if unknown:
            raise ConfigError(f"hands: unknown option {sorted(unknown)[0]!r}")
        if options.get("model_complexity", 1) not in (0, 1):
            raise ConfigError(f"hands model_complexity must be 0 or 1, got {options['model_complexity']!r}")
        if options.get("max_num_hands", 2) < 1:
            raise ConfigError(f"hands max_num_hands must be at least 1, got {options['max_num_hands']!r}")

    @property
    def pids(self) -> list[int]:
        """The workers' process ids (for tests and diagnostics)."""
        return [worker.process.pid for worker in self._workers]

    def prepare(self, frame: Frame) -> None:
        """Queue ``frame`` for the workers now (a read-ahead's thread calls this, in frame
        order); it is sent as soon as the worker whose turn it is is free. Never raises for
        a bad frame: ``estimate`` warns of it, where a serial run would."""
        image = checked_image(frame, quiet=True)  # estimate warns of a frame skipped
        if image is None:
            return
        with self._lock:
            if self._closed or self._find(frame) is not None:
                return
            self._queue(_Job(frame, image))
            with contextlib.suppress(BackendError):  # a dead worker: estimate raises it
                self._send_ready()

    def _find(self, frame: Frame) -> _Job | None:
        return next((job for job in self._jobs if job.frame is frame), None)

    def _queue(self, job: _Job) -> None:
        """Add ``job`` in frame order (a frame not prepared comes before later ones that
        were); drop the oldest unsent ones past :data:`MAX_QUEUED` (a camera's, never to be
        asked for). Call with the lock held."""
        later = next((i for i, other in enumerate(self._jobs) if other.frame.index > job.frame.index), None)
        self._jobs.insert(len(self._jobs) if later is None else later, job)
        unsent = [other for other in self._jobs if other.worker is None]
        for stale in unsent[: max(0, len(unsent) - MAX_QUEUED)]:
            self._jobs.remove(stale)

    def _send_ready(self) -> None:
        """Send queued frames, oldest first, while the worker whose turn it is is free, so
        each graph sees its frames in order. Call with the lock held."""
        for job in self._jobs:
            if job.worker is not None:
                continue
            worker = self._workers[self._turn]
            if worker.job is not None:
                return
            worker.send(job)
            self._turn = (self._turn + 1) % len(self._workers)

    def _receive(self, worker: _Worker) -> None:
        """Wait for ``worker``'s answer to the job it has, keep it with that job, and send
        what waited for the worker."""
        job = worker.job
        assert job is not None
        kind, detail = worker.receive(FRAME_TIMEOUT_S)
        with self._lock:
            worker.job = None
            if kind != "ok":
                frame = job.frame
                raise BackendError(f"MediaPipe Hands worker {worker.number}: frame {frame.index}: {detail}")
            job.hands = detail
            self._send_ready()

    def estimate(self, frame: Frame) -> list[Skeleton]:
        if self._closed:
            raise ValueError("MediaPipe Hands: estimate() after close()")
        image = checked_image(frame)
        if image is None:
            return []
        with self._lock:
            job = self._find(frame)
            if job is None:
                job = _Job(frame, image)
                self._queue(job)
                self._send_ready()
        while job.hands is None:
            with self._lock:
                # Its own worker once it is sent; until then the one whose turn it is.
                worker = job.worker if job.worker is not None else self._workers[self._turn]
            self._receive(worker)
        with self._lock:
            # Earlier frames will never be asked for (a camera's dropped frames).
            self._jobs = [other for other in self._jobs if other.frame.index > frame.index]
        return [self._skeleton(hand, frame) for hand in job.hands]

    def _skeleton(self, hand: _Hand, frame: Frame) -> Skeleton:
        points, scores, world, handedness = hand
        return Skeleton(
            layout=MP_HAND21,
            points=points,
            scores=scores,
            world=world,
            handedness=handedness,
            image_size=frame.size,
        )

    def close(self) -> None:
        """End the workers and free their memory; later calls do nothing."""
        with self._lock:
            self._closed = True
            self._jobs.clear()
        self._finalizer()


def hands_estimator(*, workers: int = 1, **options: Any) -> MediaPipeHands | ParallelHands:
    """MediaPipe Hands with ``options``: one graph in this process (``workers`` 1, the
    default), else :class:`ParallelHands` with that many worker processes."""
    if workers == 1:
        return MediaPipeHands(**options)
    return ParallelHands(workers=workers, **options)
