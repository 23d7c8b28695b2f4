"""Learning arm gestures from labelled body poses: which classes are signals, the trained
arm classifier, and per-class scores (shared with :mod:`wigwag.learn.templates`)."""

from __future__ import annotations

import fnmatch
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from wigwag import progress
from wigwag.errors import ConfigError
from wigwag.recognizers.arm_classifier import ArmPoseClassifier
from wigwag.types import NOTHING

__all__ = [
    "ArmModelTraining",
    "ArmScores",
    "ClassRows",
    "choose_classes",
    "choose_rows",
    "match_labels",
    "score_per_class",
    "train_arm_classifier",
]

#: The label the none classes train under in the classifier.
NONE_LABEL = "none"


def match_labels(labels: Sequence[str], patterns: Sequence[str]) -> list[str]:
    """The labels that match any of ``patterns`` (shell-style: ``Yoga_*``)."""
    return [label for label in labels if any(fnmatch.fnmatchcase(label, p) for p in patterns)]


def choose_classes(
    classes: Sequence[str], gestures: Sequence[str] = (), none: Sequence[str] = ()
) -> tuple[list[str], list[str]]:
    """(gesture classes, none classes) from shell patterns over ``classes``.

    With only ``none``, every other class is a gesture; with only ``gestures``, every other
    class is none; with neither, every class is a gesture. A pattern that names no class,
    a class in both, a class called ``none`` or ``nothing``, or no gesture at all is a
    ConfigError.
    """
    classes = sorted(classes)
    for patterns, what in ((gestures, "--gestures"), (none, "--none")):
        unmatched = [p for p in patterns if not match_labels(classes, [p])]
        if unmatched:
            raise ConfigError(f"{what} {', '.join(unmatched)} names no class; classes: {', '.join(classes)}")
    wanted = match_labels(classes, gestures) if gestures else None
    if none:
        nothing = match_labels(classes, none)
    else:
        nothing = [c for c in classes if wanted is not None and c not in wanted]
    chosen = wanted if wanted is not None else [c for c in classes if c not in nothing]
    both = sorted(set(chosen) & set(nothing))
    if both:
        raise ConfigError(f"classes both gesture and none: {', '.join(both)}")
    reserved = sorted({NONE_LABEL, NOTHING} & set(chosen))
    if reserved:
        raise ConfigError(f"a gesture may not be called {', '.join(reserved)}; list it under --none")
    if not chosen:
        raise ConfigError("no gesture classes to learn: every class is a none class")
    return chosen, nothing


@dataclass(frozen=True)
class ClassRows:
    """The rows of a train/test split that belong to the classes chosen to learn."""

    labels: np.ndarray  # every row's label, as objects
    gestures: list[str]
    none_classes: list[str]
    train: np.ndarray  # row indices
    test: np.ndarray

    def scores(self, said: np.ndarray, *, dropped_rows: int) -> dict[str, Any]:
        """The fields of :class:`ArmScores` for ``said``, the answers on the test rows."""
        return {
            "gestures": self.gestures,
            "none_classes": self.none_classes,
            "train_rows": len(self.train),
            "test_rows": len(self.test),
            "dropped_rows": dropped_rows,
            "per_class": score_per_class(said, self.labels[self.test], self.gestures, self.none_classes),
        }


def choose_rows(
    labels: Sequence[str] | np.ndarray,
    train: np.ndarray,
    test: np.ndarray,
    *,
    gestures: Sequence[str] = (),
    none: Sequence[str] = (),
) -> ClassRows:
    """The classes :func:`choose_classes` picks from ``labels`` by the patterns ``gestures``
    and ``none``, and the ``train`` and ``test`` rows (indices) of those classes."""
    y = np.asarray(labels, dtype=object)
    chosen, nothing = choose_classes(sorted(set(y.tolist())), gestures, none)
    used = np.isin(y, chosen + nothing)
    return ClassRows(y, chosen, nothing, train[used[train]], test[used[test]])


def score_per_class(
    said: np.ndarray, truth: np.ndarray, gestures: Sequence[str], none: Sequence[str]
) -> dict[str, dict[str, Any]]:
    """Per class its test rows, the share answered right (a gesture by its name, a none
    class by ``nothing``) and its two most common answers."""
    per_class: dict[str, dict[str, Any]] = {}
    for name in [*gestures, *none]:
        rows = truth == name
        want = NOTHING if name in none else name
        per_class[name] = {
            "rows": int(rows.sum()),
            "accuracy": float(np.mean(said[rows] == want)) if rows.any() else None,
            "answers": dict(Counter(said[rows].tolist()).most_common(2)),
        }
    return per_class


@dataclass(frozen=True)
class ArmScores:
    """Which classes were learnt, on how many rows, and how the test rows scored."""

    gestures: list[str]
    none_classes: list[str]
    train_rows: int
    test_rows: int
    dropped_rows: int
    per_class: dict[str, dict[str, Any]]

    @property
    def gesture_accuracy(self) -> float | None:
        """Mean over the gesture classes of the share of test rows named right."""
        return self._mean(self.gestures)

    @property
    def none_accuracy(self) -> float | None:
        """Mean over the none classes of the share of test rows answered ``nothing``."""
        return self._mean(self.none_classes)

    def _mean(self, names: Sequence[str]) -> float | None:
        scored = [self.per_class[n]["accuracy"] for n in names if self.per_class.get(n, {}).get("rows")]
        return float(np.mean(scored)) if scored else None

    def summary(self) -> dict[str, Any]:
        return {
            "gestures": self.gestures,
            "none_classes": self.none_classes,
            "train_rows": self.train_rows,
            "test_rows": self.test_rows,
            "rows_without_all_joints": self.dropped_rows,
            "gesture_accuracy": self.gesture_accuracy,
            "none_accuracy": self.none_accuracy,
            "per_class": self.per_class,
        }


@dataclass(frozen=True)
class ArmModelTraining(ArmScores):
    """What :func:`train_arm_classifier` trained, and how it scored the test rows."""

    model: ArmPoseClassifier | None = None


def train_arm_classifier(
    points: np.ndarray,
    labels: Sequence[str] | np.ndarray,
    train: np.ndarray,
    test: np.ndarray,
    *,
    gestures: Sequence[str] = (),
    none: Sequence[str] = (),
    **options: Any,
) -> ArmModelTraining:
    """Fit an :class:`ArmPoseClassifier` on the ``train`` rows of arm joints (N, 7, 2), the
    none classes together as its explicit ``none``, and score the ``test`` rows."""
    rows = choose_rows(labels, train, test, gestures=gestures, none=none)
    x = np.asarray(points, dtype=float)
    targets = np.where(np.isin(rows.labels, rows.none_classes), NONE_LABEL, rows.labels).astype(object)
    model = ArmPoseClassifier(**options)
    with progress.task("arm classifier: fit, then score", total=2) as bar:
        model.fit(x[rows.train], targets[rows.train].tolist())
        bar.advance()
        said = model.predict(x[rows.test]) if len(rows.test) else np.array([], dtype=object)
        bar.advance()
    dropped = int((~np.isfinite(x[rows.train]).all(axis=(1, 2))).sum())
    return ArmModelTraining(**rows.scores(said, dropped_rows=dropped), model=model)
