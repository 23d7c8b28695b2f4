"""The recognizer stage's contract."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

from wigwag.types import Gesture, Skeleton

__all__ = ["Recognizer"]


class Recognizer(Protocol):
    """Turns one frame's skeletons into gestures, each with a score (``nothing`` allowed).

    ``operator`` is the tracker's choice (with low-confidence joints already NaN);
    ``skeletons`` is everything the estimator found, for recognizers that look at every
    hand. A gesture's ``payload["note"]``, when present, is a line for the overlay.
    """

    name: str

    def recognize(
        self, skeletons: Sequence[Skeleton], operator: Skeleton | None, t: float
    ) -> list[Gesture]: ...
