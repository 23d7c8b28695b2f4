"""A live recording to be killed: ``python -m tests.bags.killed_recorder BAG [--images] [--term-closes]``.

Records the synthetic operator through the real :class:`~wigwag.bags.BagRecorder`, paced
to real time like a camera, and prints ``INDEX MONOTONIC`` on stdout after each frame has
been handed to the recorder (the reporting tap runs after the recorder), so the test that
kills this process knows which frames were written when. The monotonic clock is the
system's, shared with the parent.

``--term-closes`` installs what ``wigwag run`` does on SIGTERM
(:func:`wigwag.shutdown.stop_on_signals`): the signal ends the run like Ctrl-C once the
frame under way is done, so the pipeline's ``finally`` closes the recorder normally.
"""

from __future__ import annotations

import signal
import sys
import time
from pathlib import Path

from wigwag.app import build_pipeline
from wigwag.bags import BagRecorder
from wigwag.pipeline import StageRecord
from wigwag.shutdown import TerminationRequest, stop_on_signals
from wigwag.sources.synthetic import SyntheticOperator
from wigwag.types import Frame

#: Frames per second of the paced source.
FPS = 30.0


class PacedOperator(SyntheticOperator):
    """The synthetic operator delivering each frame at its media time, as a camera would."""

    def __init__(self) -> None:
        super().__init__(fps=FPS)
        self._started: float | None = None

    def read(self) -> Frame | None:
        frame = super().read()
        if frame is not None:
            if self._started is None:
                self._started = time.monotonic()
            delay = self._started + frame.t - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        return frame


class Report:
    """A tap printing each frame's index and the time it was written."""

    def write(self, record: StageRecord) -> None:
        if record.frame is not None:
            sys.stdout.write(f"{record.frame.index} {time.monotonic():.6f}\n")
            sys.stdout.flush()

    def close(self) -> None:
        sys.stdout.write("closed\n")
        sys.stdout.flush()


def main(argv: list[str]) -> int:
    bag = Path(argv[0])
    recorder = BagRecorder(bag, images="--images" in argv)
    pipeline = build_pipeline(PacedOperator(), gestures="marshalling", robot="sim", taps=[recorder, Report()])
    if "--term-closes" not in argv:
        pipeline.run()
        return 0
    try:
        with stop_on_signals([signal.SIGTERM]):
            pipeline.run()
    except TerminationRequest as request:
        return request.exit_code
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
