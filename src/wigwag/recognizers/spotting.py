"""Spotting dynamic gestures in a stream: where one starts and ends, each reported once.

Windows slide over the incoming frames; every ``step`` frames each is classified by a
sequence model that also knows a "no motion" class (``static`` or ``none``). While the
windows see motion, one performance is open; when they have seen stillness for
``patience`` checks it closes, the whole performance is named, and it is reported once
(name, first and last frame, score): a gesture fires once per performance.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from wigwag.types import NOTHING

__all__ = ["Detection", "GestureSpotter", "match_detections"]


class _SequenceModel(Protocol):
    classes_: np.ndarray

    def predict_proba(self, X: np.ndarray, lengths: Sequence[int]) -> np.ndarray: ...


@dataclass(frozen=True)
class Detection:
    name: str
    start: int  # first frame of the performance
    end: int  # last frame
    score: float

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "start": self.start, "end": self.end, "score": round(self.score, 4)}


class GestureSpotter:
    """Streaming detector over per-frame feature rows; ``update`` once per frame.

    Every ``step`` frames, each window ending at the current frame is classified; the most
    probable dynamic answer at or above ``threshold`` counts as motion, anything else as
    stillness. A performance is a run of motion checks: it starts where the first motion
    check's window started, ends at the last motion check, and closes after ``patience``
    still checks. Then the whole performance, as one sequence, is classified by
    ``labeller`` (the same model unless given), as its most probable dynamic class: windows
    that see part of a gesture are good at telling motion from stillness but poor at naming
    it. Windows should be shorter than the pauses between gestures, and ``patience`` checks
    shorter still, or neighbouring performances merge; a still phase inside a gesture that
    lasts longer than ``patience`` checks splits it. Runs of fewer than ``min_checks``
    motion checks are noise and are dropped.
    """

    def __init__(
        self,
        model: _SequenceModel,
        *,
        windows: Sequence[int] = (24,),
        step: int = 2,
        threshold: float = 0.6,
        static_labels: Sequence[str] = ("static", "none"),
        patience: int = 8,
        min_checks: int = 3,
        labeller: _SequenceModel | None = None,
        longest: int = 200,
    ) -> None:
        self.model = model
        self.labeller = labeller or model
        self.windows = tuple(sorted(windows))
        self.step = step
        self.threshold = threshold
        self.static_labels = tuple(static_labels)
        self.patience = patience
        self.min_checks = min_checks
        # Long enough to hold a whole performance for the labeller (``longest`` frames).
        self._buffer: deque[np.ndarray] = deque(maxlen=max(longest, self.windows[-1]))
        self._index = -1  # index of the newest frame in the buffer
        self._start = self._end = 0
        self._checks = self._still = 0
        self._last_end = -1

    def _best(self, model: _SequenceModel, segments: list[np.ndarray]) -> list[tuple[str, float] | None]:
        """Per segment, its most probable dynamic gesture at or above the threshold, or None."""
        proba = model.predict_proba(np.concatenate(segments), [len(s) for s in segments])
        classes = [str(c) for c in model.classes_]
        answers: list[tuple[str, float] | None] = []
        for row in proba:
            top = int(np.argmax(row))
            name, p = classes[top], float(row[top])
            still = name in self.static_labels or name == NOTHING or p < self.threshold
            answers.append(None if still else (name, p))
        return answers

    def _motion(self, index: int) -> int | None:
        """Where the most confident window that sees a dynamic gesture starts, or None."""
        frames = list(self._buffer)
        usable = [w for w in self.windows if w <= len(frames)]
        if not usable:
            return None
        answers = self._best(self.model, [np.asarray(frames[-w:]) for w in usable])
        found = [(a[1], index - w + 1) for w, a in zip(usable, answers, strict=True) if a is not None]
        return max(found, default=(0.0, None))[1]

    def update(self, features: np.ndarray, index: int) -> Detection | None:
        """Feed one frame's features; returns a performance when one has just ended."""
        self._buffer.append(np.asarray(features, dtype=float))
        self._index = index
        if index % self.step:
            return None
        start = self._motion(index)
        if start is not None:
            if not self._checks:
                # A window may reach back into the previous performance; never before its end.
                self._start = max(start, self._last_end + 1, self._index - len(self._buffer) + 1)
            self._end, self._checks, self._still = index, self._checks + 1, 0
            return None
        if not self._checks:
            return None
        self._still += 1
        return self._close() if self._still >= self.patience else None

    def _close(self) -> Detection | None:
        checks = self._checks
        self._checks, self._still = 0, 0
        self._last_end = self._end
        first = self._index - len(self._buffer) + 1
        start = max(self._start, first)
        if checks < self.min_checks or self._end - start + 1 < 2:
            return None
        segment = np.asarray(list(self._buffer)[start - first : self._end - first + 1])
        # The detector has already seen motion: name it by the labeller's best dynamic class.
        row = self.labeller.predict_proba(segment, [len(segment)])[0]
        classes = [str(c) for c in self.labeller.classes_]
        dynamic = [i for i, name in enumerate(classes) if name not in self.static_labels]
        best = max(dynamic, key=lambda i: row[i])
        return Detection(classes[best], start, self._end, float(row[best]))

    def finish(self) -> Detection | None:
        """Close a performance still open when the stream ends."""
        return self._close() if self._checks else None

    def spot(self, frames: np.ndarray) -> list[Detection]:
        """Every performance in a recording (T, D), in order."""
        found = [d for i, row in enumerate(frames) if (d := self.update(row, i)) is not None]
        last = self.finish()
        return found + ([last] if last is not None else [])


def match_detections(
    detections: Sequence[Detection], truth: Sequence[tuple[str, int, int]], *, early: int = 20
) -> dict[str, Any]:
    """Score as the SFINGE3D authors do: a detection is correct when its label matches a true
    gesture's and its start lies in that gesture's window, extended ``early`` frames before.

    Each true gesture can be matched once. Returns counts, precision, recall and the pairs.
    """
    used: set[int] = set()
    correct = 0
    for detection in detections:
        for i, (label, start, end) in enumerate(truth):
            if i not in used and label == detection.name and start - early <= detection.start <= end:
                used.add(i)
                correct += 1
                break
    return {
        "detections": len(detections),
        "gestures": len(truth),
        "correct": correct,
        "precision": correct / len(detections) if detections else 1.0,
        "recall": correct / len(truth) if truth else 1.0,
    }
