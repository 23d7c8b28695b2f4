"""The recognizer stage's contract, and the classifier surface every recognizer shares."""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Collection, Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

from wigwag.types import NOTHING, Gesture, Skeleton

__all__ = ["Classifier", "ConstructorOptions", "Recognizer", "open_set_decision", "open_set_truth"]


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

    One vocabulary for answers, scikit-learn's where it has a word:

    - ``decision(X, ...)``: wigwag's answer per row, ``(names, scores)`` as above;
    - ``decision_function(X, ...)``: scikit-learn's meaning, raw scores per class
      (N, len(classes_)) before any open-set rule (a model with a linear read-out has one);
    - ``decision_from_proba(proba, ...)``: the trained models' step from probabilities
      (``predict_proba``'s) to ``decision``'s answer, through :func:`open_set_decision`;
    - ``decision_of_row(row)``: ``decision`` of one row given as Python floats (a live
      frame's), where the batch form's numpy calls would cost more than the arithmetic.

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


class ConstructorOptions:
    """Gives a trained model ``_options()``: its constructor's keywords and their values,
    which its model file saves so that ``cls(**options)`` rebuilds it.

    The keywords are read from the ``__init__`` signatures (scikit-learn's ``get_params``
    rule: ``__init__`` stores each keyword under its own name), base classes' first, each
    once, in signature order: the order of the keys a saved file holds. Tuples are saved as
    lists (JSON's arrays). A ``**kwargs`` is not saved: a class that keeps such keywords
    adds them in its own ``_options``.
    """

    def _options(self) -> dict[str, Any]:
        values = {name: getattr(self, name) for name in _constructor_keywords(type(self))}
        return {name: list(value) if isinstance(value, tuple) else value for name, value in values.items()}


def _constructor_keywords(cls: type) -> tuple[str, ...]:
    """The named parameters of every ``__init__`` along ``cls``'s MRO, base classes' first."""
    named = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    names: list[str] = []
    for klass in reversed(cls.__mro__[:-1]):  # not object's
        init = klass.__dict__.get("__init__")
        if init is None:
            continue
        for parameter in list(inspect.signature(init).parameters.values())[1:]:
            if parameter.kind in named and parameter.name not in names:
                names.append(parameter.name)
    return tuple(names)


def open_set_decision(
    proba: np.ndarray,
    classes: np.ndarray,
    *,
    threshold: float,
    none_labels: Collection[str],
    novel: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Names and top probabilities from class probabilities (N, len(classes)), with the
    open-set rule of the trained recognizers.

    A row answers ``nothing`` when its top probability is under ``threshold``, when its top
    class is one of ``none_labels``, when it holds a NaN (its score is then 0), or, with
    ``novel``, when ``novel(rows, names)`` says so: it is called once, only when some rows
    are still answered, with their boolean mask (N,) and their top names, and returns
    whether each of them is far from what the model knows.
    """
    if len(proba) == 1:
        return _one_row_decision(proba[0].tolist(), classes, threshold, none_labels, novel)
    best = proba.argmax(axis=1)
    score = proba.max(axis=1)
    names = classes[best]
    # A row with NaN (an overflow in a net) is no answer, whatever its argmax says.
    broken = ~np.isfinite(proba).all(axis=1)
    unsure = (score < threshold) | broken | np.array([n in none_labels for n in names], dtype=bool)
    if novel is not None:
        # Only rows still answered need the check (a row with NaN is unsure already).
        check = ~unsure
        if check.all():
            unsure = novel(check, names)
        elif check.any():
            unsure[check] = novel(check, names[check])
    return np.where(unsure, NOTHING, names).astype(object), np.where(broken, 0.0, score)


def _one_row_decision(
    row: list[float],
    classes: np.ndarray,
    threshold: float,
    none_labels: Collection[str],
    novel: Callable[[np.ndarray, np.ndarray], np.ndarray] | None,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`open_set_decision` of one row (a live frame's hand) over Python floats: the
    same answer without the dozen numpy calls of the batch form, each of which costs more
    than the arithmetic on one row."""
    if not all(math.isfinite(p) for p in row):
        return np.array([NOTHING], dtype=object), np.zeros(1)
    score = max(row)
    name = classes[row.index(score)]  # the first of equal maxima, as argmax
    unsure = score < threshold or name in none_labels
    if not unsure and novel is not None:
        unsure = bool(novel(np.ones(1, dtype=bool), np.array([name], dtype=object))[0])
    return np.array([NOTHING if unsure else name], dtype=object), np.array([score])


def open_set_truth(labels: Sequence[str], none_labels: Collection[str]) -> np.ndarray:
    """The answers a perfect open-set model gives for ``labels``: ``nothing`` for a none label."""
    return np.array([NOTHING if label in none_labels else label for label in labels], dtype=object)
