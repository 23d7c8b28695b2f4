"""Spotting dynamic gestures in a stream: where one starts and ends, each reported once.

Windows slide over the incoming frames; every ``step`` frames each is classified by a
sequence model that also knows a "no motion" class (``static`` or ``none``). While the
windows see motion, one performance is open; when they have seen stillness for
``patience`` checks it closes, the whole performance is named, and it is reported once
(name, first and last frame, score): a gesture fires once per performance.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from wigwag import progress
from wigwag.errors import ConfigError
from wigwag.types import NOTHING

__all__ = ["MATCHING_RULES", "Detection", "GestureSpotter", "match_detections", "match_detections_shrec2022"]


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
    shorter still, or neighbouring performances merge. Runs of fewer than ``min_checks``
    motion checks are noise and are dropped.

    The spotter also learns how fast features drift when the hand is still: the median
    frame-to-frame speed inside windows the detector calls still. With ``still_factor`` > 0
    (the default) two things use it. A performance stays open while its newest frames move
    faster than ``still_factor`` times that level, so a slow phase of a gesture does not
    split it; and a closed performance is trimmed to the frames that move faster than that,
    since its first window starts before the motion does and the labeller names a gesture
    better without a still lead-in. Until the spotter has seen stillness, neither applies.
    ``min_still_speed`` is a floor under that level.
    A detector trained on windows cut from streams (see
    :func:`wigwag.learn.spotting.detector.spotting_windows`) matches what the spotter asks it.
    """

    def __init__(
        self,
        model: _SequenceModel,
        *,
        windows: Sequence[int] = (16,),
        step: int = 2,
        threshold: float = 0.6,
        static_labels: Sequence[str] = ("static", "none"),
        patience: int = 8,
        min_checks: int = 3,
        labeller: _SequenceModel | None = None,
        longest: int = 200,
        still_factor: float = 2.0,
        min_still_speed: float = 0.0,
    ) -> None:
        self.model = model
        self.labeller = labeller or model
        if all(str(c) in static_labels for c in self.labeller.classes_):
            # _close names a performance by the labeller's best dynamic class: it needs one.
            source = getattr(self.labeller, "source_", "") or "the labeller"
            raise ConfigError(
                f"spotting: {source} has no dynamic gesture to name: its classes "
                f"{[str(c) for c in self.labeller.classes_]} are all still labels"
            )
        self.windows = tuple(sorted(windows))
        self.step = step
        self.threshold = threshold
        self.static_labels = tuple(static_labels)
        self.patience = patience
        self.min_checks = min_checks
        self.still_factor = still_factor
        self.min_still_speed = min_still_speed
        # Long enough to hold a whole performance for the labeller (``longest`` frames).
        self._buffer: deque[np.ndarray] = deque(maxlen=max(longest, self.windows[-1]))
        self._index = -1  # index of the newest frame in the buffer
        self._start = self._end = 0
        self._checks = self._still = 0
        self._last_end = -1
        # Frame-to-frame speeds seen inside windows the detector called still.
        self._still_speeds: deque[float] = deque(maxlen=400)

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
        if not found and len(frames) > self.step:
            self._still_speeds.extend(_speeds(np.asarray(frames[-self.step - 1 :])).tolist())
        return max(found, default=(0.0, None))[1]

    def _still_level(self) -> float | None:
        """``still_factor`` times the still hand's median speed, once it has been seen."""
        if self.still_factor <= 0 or len(self._still_speeds) < 10:
            return None
        # The median, not a high percentile: windows called still may hold a gesture's tail.
        # The floor: features quantised to whole pixels do not move at all on most still
        # frames, and a zero level would count any jitter as motion.
        return max(self.still_factor * float(np.median(self._still_speeds)), self.min_still_speed)

    @property
    def performing(self) -> bool:
        """Whether a performance is open: the detector has seen motion that has not closed."""
        return self._checks > 0

    def _moving_now(self) -> bool:
        """Whether the newest frames move clearly faster than a still hand."""
        level = self._still_level()
        recent = min(len(self._buffer), 9)
        if level is None or recent < 3:
            return False
        return float(np.median(_speeds(np.asarray(list(self._buffer)[-recent:])))) > level

    def update(self, features: np.ndarray, index: int) -> Detection | None:
        """Feed one frame's features; returns a performance when one has just ended."""
        self._buffer.append(np.asarray(features, dtype=float))
        self._index = index
        if index % self.step:
            return None
        start = self._motion(index)
        if start is None and self._checks and self._moving_now():
            start = self._start  # a slow phase of an open performance, not a pause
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
        start, end = max(self._start, first), self._end
        if checks < self.min_checks or end - start + 1 < 2:
            return None
        frames = list(self._buffer)
        level = self._still_level()
        if level is not None:
            speeds = _speeds(np.asarray(frames[start - first : end - first + 1]))
            # Two of three neighbouring speeds above the level: one jittery frame is not motion.
            padded = np.concatenate([speeds[:1], speeds, speeds[-1:]])
            smooth = np.median(np.stack([padded[:-2], padded[1:-1], padded[2:]]), axis=0)
            moving = np.flatnonzero(smooth > level)
            if len(moving) < 2:
                return None  # the detector saw motion the speeds do not bear out
            start, end = start + int(moving[0]), start + int(moving[-1]) + 1
        segment = np.asarray(frames[start - first : end - first + 1])
        # The detector has already seen motion: name it by the labeller's best dynamic class.
        row = self.labeller.predict_proba(segment, [len(segment)])[0]
        classes = [str(c) for c in self.labeller.classes_]
        dynamic = [i for i, name in enumerate(classes) if name not in self.static_labels]
        best = max(dynamic, key=lambda i: row[i])
        return Detection(classes[best], start, end, float(row[best]))

    def finish(self) -> Detection | None:
        """Close a performance still open when the stream ends."""
        return self._close() if self._checks else None

    def spot(self, frames: np.ndarray) -> list[Detection]:
        """Every performance in a recording (T, D), in order."""
        rows = progress.track(frames, "frames spotted", total=len(frames))
        found = [d for i, row in enumerate(rows) if (d := self.update(row, i)) is not None]
        last = self.finish()
        return found + ([last] if last is not None else [])


def _speeds(frames: np.ndarray) -> np.ndarray:
    """Frame-to-frame distances of a (T, D) run: T - 1 values."""
    return np.asarray(np.linalg.norm(np.diff(frames, axis=0), axis=1))


def match_detections(
    detections: Sequence[Detection], truth: Sequence[tuple[str, int, int]], *, early: int = 20
) -> dict[str, Any]:
    """Score as the SFINGE3D authors do: a detection is correct when its label matches a true
    gesture's and its start lies in that gesture's window, extended ``early`` frames before.

    Each true gesture can be matched once. Returns counts, precision and recall.
    """

    def fits(detection: Detection, start: int, end: int) -> bool:
        return start - early <= detection.start <= end

    return _match(detections, truth, fits)


def match_detections_shrec2022(
    detections: Sequence[Detection], truth: Sequence[tuple[str, int, int]]
) -> dict[str, Any]:
    """Score by the SHREC 2022 online-gesture track's rule, stricter about boundaries: a
    detection is correct when its label matches a true gesture's, it covers at least half
    of that gesture's frames and it is at most twice as long as the gesture.

    Lengths count frames, both ends included. Each true gesture can be matched once.
    Returns what :func:`match_detections` returns.
    """

    def fits(detection: Detection, start: int, end: int) -> bool:
        length = end - start + 1
        overlap = min(end, detection.end) - max(start, detection.start) + 1
        return 2 * overlap >= length and detection.end - detection.start + 1 <= 2 * length

    return _match(detections, truth, fits)


def _match(
    detections: Sequence[Detection],
    truth: Sequence[tuple[str, int, int]],
    fits: Callable[[Detection, int, int], bool],
) -> dict[str, Any]:
    """Each detection, in order, takes the first unmatched true gesture of its label it fits."""
    used: set[int] = set()
    correct = 0
    for detection in detections:
        for i, (label, start, end) in enumerate(truth):
            if i not in used and label == detection.name and fits(detection, start, end):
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


#: Scoring rule name → matcher: ``sfinge3d`` (the dataset's own) and ``shrec2022``.
MATCHING_RULES: dict[str, Callable[[Sequence[Detection], Sequence[tuple[str, int, int]]], dict[str, Any]]] = {
    "sfinge3d": match_detections,
    "shrec2022": match_detections_shrec2022,
}
