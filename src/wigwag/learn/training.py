"""Train and evaluate static hand classifiers on landmark datasets: what ``wigwag train``
and ``wigwag eval`` run.

The default split is blocked (each class's first 75% of rows train, the rest test): rows
are consecutive video frames, and a random split puts near-copies on both sides.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from wigwag import progress
from wigwag.errors import ConfigError, WigwagError
from wigwag.learn.datasets import LandmarkDataset
from wigwag.learn.metrics import Evaluation, evaluate
from wigwag.learn.negatives import (
    DEFAULT_CAP,
    NegativeLibrary,
    NegativeSelection,
    file_digest,
    select_negatives,
)
from wigwag.learn.report import Example, misclassified
from wigwag.learn.splits import blocked_split, random_split
from wigwag.recognizers.oriented_hand import OrientedHandClassifier
from wigwag.recognizers.static_hand import DEFAULT_NOVELTY, StaticHandClassifier
from wigwag.types import NOTHING

__all__ = [
    "DEFAULT_NOVELTY",
    "NEGATIVE_CLASS",
    "SPLITS",
    "TrainResult",
    "evaluate_model",
    "fit_with_negatives",
    "hand_examples",
    "split_labels",
    "split_rows",
    "train_model",
]

SPLITS = ("blocked", "random", "all")
#: The label negatives train under: one of the classifier's default ``none_labels``.
NEGATIVE_CLASS = "none"


def split_labels(labels: np.ndarray, split: str) -> tuple[np.ndarray, np.ndarray]:
    """(train rows, test rows) of a dataset with these labels; ``all`` trains and tests on every row."""
    if split == "blocked":
        return blocked_split(labels)
    if split == "random":
        return random_split(labels)
    if split == "all":
        every = np.arange(len(labels))
        return every, every
    raise ConfigError(f"unknown split {split!r}; choose from {', '.join(SPLITS)}")


def split_rows(dataset: LandmarkDataset, split: str) -> tuple[np.ndarray, np.ndarray]:
    """(train rows, test rows) of a landmark dataset, see :func:`split_labels`."""
    return split_labels(dataset.labels, split)


def _handedness(dataset: LandmarkDataset, rows: np.ndarray) -> list[str | None] | None:
    return None if dataset.handedness is None else list(dataset.handedness[rows])


@dataclass(frozen=True)
class TrainResult:
    model: StaticHandClassifier
    train_rows: np.ndarray
    test_rows: np.ndarray
    evaluation: Evaluation | None
    top1: Evaluation | None
    fit_seconds: float
    negatives: NegativeSelection | None = None

    def summary(self, dataset: LandmarkDataset, split: str) -> dict[str, Any]:
        counts = dict(zip(*np.unique(dataset.labels[self.train_rows], return_counts=True), strict=True))
        return {
            "dataset": dataset.source,
            "recognizer": self.model.recognizer,
            "features": list(self.model.features),
            "classes": self.model.classes_.tolist(),
            "train_counts": {str(k): int(v) for k, v in counts.items()},
            "split": split,
            "train_rows": len(self.train_rows),
            "test_rows": 0 if self.evaluation is None else len(self.test_rows),
            "accuracy": None if self.evaluation is None else self.evaluation.accuracy,
            "top1_accuracy": None if self.top1 is None else self.top1.accuracy,
            "fit_seconds": round(self.fit_seconds, 3),
            "negatives": None if self.negatives is None else self.negatives.summary(),
        }


def train_model(
    dataset: LandmarkDataset,
    *,
    split: str = "blocked",
    negatives: NegativeLibrary | None = None,
    keep_out: Sequence[str] = (),
    exclude_sources: Sequence[str] = (),
    negative_cap: int = DEFAULT_CAP,
    negative_weight: float = 1.0,
    library_name: str | None = None,
    **options: Any,
) -> TrainResult:
    """Fit a :class:`StaticHandClassifier` on the split's train rows, score its test rows.

    With ``split="all"`` every row trains and no test score is given. With ``negatives``,
    the library's rows that are not from the dataset's own file (nor from a source whose
    digest is in ``exclude_sources``), not kept out by name and not of one of the model's
    own hand shapes train as the class ``none`` (see :func:`fit_with_negatives`).
    """
    with progress.task("hand model: fit, then score", total=1 if split == "all" else 2) as bar:
        return _train_model(
            dataset, split, negatives, keep_out, exclude_sources, negative_cap, negative_weight,
            library_name, options, bar,
        )  # fmt: skip


def _train_model(
    dataset: LandmarkDataset,
    split: str,
    negatives: NegativeLibrary | None,
    keep_out: Sequence[str],
    exclude_sources: Sequence[str],
    negative_cap: int,
    negative_weight: float,
    library_name: str | None,
    options: dict[str, Any],
    bar: progress.ProgressReporter,
) -> TrainResult:
    train, test = split_rows(dataset, split)
    learnt = sorted({str(label) for label in dataset.labels[train]})
    if len(learnt) < 2 and negatives is None:
        # A classifier tells gestures apart: with one, every hand would be that gesture.
        raise WigwagError(
            f"{dataset.source}: a hand model needs at least two gestures to tell apart, and its "
            f"training rows hold {learnt or 'none'}; record another gesture (a 'none' class of "
            "hands that are no gesture works too), or train with a negatives library"
        )
    model = StaticHandClassifier(**options)
    started = time.perf_counter()
    selection = None
    if negatives is None:
        model.fit(dataset.points[train], dataset.labels[train], _handedness(dataset, train))
    else:
        selection = select_negatives(
            negatives,
            dataset.points[train],
            dataset.labels[train],
            exclude_digests=[*exclude_sources, *_own_digest(dataset)],
            exclude_paths=[dataset.source],
            keep_out=keep_out,
            none_labels=model.none_labels,
            cap=negative_cap,
            library_name=library_name,
        )
        fit_with_negatives(
            model,
            dataset.points[train],
            dataset.labels[train],
            _handedness(dataset, train),
            selection,
            weight=negative_weight,
        )
    seconds = time.perf_counter() - started
    bar.advance()
    if split == "all":
        return TrainResult(model, train, test, None, None, seconds, selection)
    evaluation = evaluate_model(model, dataset, rows=test)
    top1 = evaluate_model(model, dataset, rows=test, open_set=False)
    bar.advance()
    return TrainResult(model, train, test, evaluation, top1, seconds, selection)


def _own_digest(dataset: LandmarkDataset) -> list[str]:
    path = Path(dataset.source)
    return [file_digest(path)] if path.is_file() else []


def fit_with_negatives(
    model: StaticHandClassifier,
    points: np.ndarray,
    labels: Sequence[str] | np.ndarray,
    handedness: Sequence[str | None] | None,
    selection: NegativeSelection,
    *,
    weight: float = 1.0,
) -> StaticHandClassifier:
    """Fit ``model`` on the gestures plus ``selection``'s rows as the class ``none``.

    Together the negatives weigh at most ``weight`` times an average gesture class (their
    rows share that weight, none weighing more than a gesture row), so a large library
    cannot drown the gestures: what the model learns is "these shapes are none", not "none
    is the likely answer".
    """
    y = np.asarray(labels, dtype=object)
    if not len(selection.points):
        model.fit(points, y.tolist(), handedness)
        return model
    gestures = [c for c in set(y.tolist()) if c not in model.none_labels]
    per_class = len(y) / max(1, len(set(y.tolist())))
    w = np.ones(len(y) + len(selection.points))
    # Never above a gesture row's weight: a handful of negatives (40 photos) would
    # otherwise each weigh as dozens of rows and carve a wide "none" around themselves.
    w[len(y) :] = min(1.0, weight * per_class / len(selection.points))
    sides: list[str | None] = [None] * len(y) if handedness is None else list(handedness)
    if NEGATIVE_CLASS not in model.none_labels:
        raise ConfigError(f"negatives train as {NEGATIVE_CLASS!r}, which must be one of none_labels")
    model.fit(
        np.concatenate([np.asarray(points, dtype=float)[..., :2], selection.points]),
        np.concatenate([y, np.full(len(selection.points), NEGATIVE_CLASS, dtype=object)]).tolist(),
        [*sides, *selection.handedness],
        sample_weight=w,
    )
    if not gestures:
        raise ValueError("no gesture classes to train besides none")
    return model


def hand_examples(
    model: StaticHandClassifier | OrientedHandClassifier,
    dataset: LandmarkDataset,
    *,
    rows: np.ndarray,
    evaluation: Evaluation,
) -> list[Example]:
    """The misclassified rows of ``evaluation`` (:func:`evaluate_model` of ``rows``) for a
    report: each with its file and line, the model's top probability, and the hand."""
    _, confidence = model.decision(dataset.points[rows], _handedness(dataset, rows))
    name = Path(dataset.source).name
    lines = dataset.lines

    def where(row: int) -> str:
        return f"{name}:{int(lines[row])}" if lines is not None else f"{name} row {row}"

    return misclassified(evaluation, rows, where=where, confidence=confidence, hands=dataset.points[rows])


def evaluate_model(
    model: StaticHandClassifier | OrientedHandClassifier,
    dataset: LandmarkDataset,
    *,
    rows: np.ndarray,
    open_set: bool = True,
) -> Evaluation:
    """Score ``rows``; labels the model does not know count as correct only when it says nothing.

    ``open_set=False`` scores the plain top class instead (no threshold): the closed-set
    accuracy that published baselines report.
    """
    if open_set:
        predicted = model.predict(dataset.points[rows], _handedness(dataset, rows))
    else:
        proba = model.predict_proba(dataset.points[rows], _handedness(dataset, rows))
        predicted = np.where(proba.max(axis=1) > 0, model.classes_[proba.argmax(axis=1)], NOTHING)
    return evaluate(
        dataset.labels[rows].tolist(),
        predicted.tolist(),
        known=[c for c in model.classes_.tolist() if c not in model.none_labels],
        none_labels=model.none_labels,
    )
