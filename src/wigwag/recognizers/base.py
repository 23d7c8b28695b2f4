"""The recognizer stage's contract, and the classifier surface every recognizer shares."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

from wigwag.types import Gesture, Skeleton

__all__ = ["Classifier", "Recognizer"]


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


@runtime_checkable
class Classifier(Protocol):
    """The scikit-learn style surface of every recognizer, trained or rule-based, so that
    evaluation treats all alike.

    - ``classes_``: the names it can answer (a list or an object array), besides
      ``nothing``;
    - ``predict(X, ...)``: one name per row of ``X``, an object array (N,) holding
      ``"nothing"`` where it does not know;
    - ``decision(X, ...)``: ``(names, scores)``, the names of ``predict`` and a float
      array (N,) of how sure each answer is, in [0, 1] (a probability for the trained
      models, a closeness to the template for rule-based ones; for a ``nothing`` the
      score of the best class it turned down, or 0);
    - ``predict_proba(X, ...)``, where the recognizer has probabilities: (N, len(classes_))
      for trained models (whose ``classes_`` then includes their none labels).

    ``X`` is what the recognizer classifies, in rows: arm angles (N, 4) for angle
    templates, hand landmarks (N, 21, D) for hand classifiers, stacked frames plus
    ``lengths`` for sequence models, a recording (T, D) for the frame spotter (one row per
    frame). Extra arguments (``lengths``, ``handedness``, a layout) are the same for
    ``predict``, ``decision`` and ``predict_proba`` of one recognizer.
    """

    @property
    def classes_(self) -> Any: ...

    def predict(self, X: Any, /, *args: Any, **kwargs: Any) -> np.ndarray: ...

    def decision(self, X: Any, /, *args: Any, **kwargs: Any) -> tuple[np.ndarray, np.ndarray]: ...
