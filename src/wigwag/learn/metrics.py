"""Scoring a recognizer that may answer "nothing": closed-set accuracy plus open-set rejection.

A robot must not move on a hand it was never taught, so rows whose true label is not one of
the model's gestures (the open set) are scored too: answering ``nothing`` to them is right,
naming any gesture is a false accept.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wigwag.types import NOTHING

__all__ = ["Evaluation", "evaluate"]


@dataclass(frozen=True)
class Evaluation:
    """The scores of one recognizer on one test set; see :func:`evaluate`.

    ``per_class`` maps each gesture, plus the open set under the ``nothing`` name when there
    are open-set rows or ``nothing`` answers, to precision, recall and support (row count).
    ``confusion`` holds ``labels`` and a count ``matrix`` with rows = true, columns =
    predicted, in the same label order. ``false_accept_rate`` is ``None`` without open-set rows.
    ``truth`` and ``answers`` are the scored rows' labels as the matrix counts them (unknown
    truths and rejections pooled as ``nothing``), in the order given: what a report's
    misclassified examples are picked from. They are not part of :meth:`as_dict`.
    """

    accuracy: float
    per_class: dict[str, dict[str, float]]
    confusion: dict[str, Any]
    false_accept_rate: float | None
    open_set_rows: int
    n: int
    truth: tuple[str, ...] = field(default=(), repr=False, compare=False)
    answers: tuple[str, ...] = field(default=(), repr=False, compare=False)

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready copy: accuracy, per_class, confusion, false_accept_rate, n, open_set_rows."""
        return {
            "accuracy": self.accuracy,
            "per_class": self.per_class,
            "confusion": self.confusion,
            "false_accept_rate": self.false_accept_rate,
            "n": self.n,
            "open_set_rows": self.open_set_rows,
        }


def evaluate(
    y_true: Sequence[str],
    y_pred: Sequence[str],
    *,
    known: Sequence[str],
    nothing: str = NOTHING,
    none_labels: Sequence[str] = ("none",),
) -> Evaluation:
    """Score predictions against truth, treating unknown truths as an open set.

    ``known`` are the model's gesture classes. A row whose true label is not among them, or
    is ``nothing`` or one of ``none_labels`` (a dataset's "no gesture" class), is an open-set
    row: it is correct only when the prediction is ``nothing`` or a none label, which are
    pooled as one answer, ``nothing``; any gesture is a false accept. Known rows are correct
    when the prediction equals the truth. The open set appears in ``per_class`` and the
    confusion matrix as one class named ``nothing``, so its recall is 1 - false-accept rate
    and its precision the share of ``nothing`` answers given to open-set rows. Precision is
    0.0 for a class never predicted. Raises ``ValueError`` for unequal lengths, no rows, or a
    prediction that is neither a known class nor a rejection (a label mismatch).
    """
    if len(y_true) != len(y_pred):
        raise ValueError(f"y_true has {len(y_true)} rows but y_pred has {len(y_pred)}")
    if len(y_true) == 0:
        raise ValueError("no rows to evaluate")
    rejections = {nothing, *none_labels}
    gestures = [name for name in dict.fromkeys(known) if name not in rejections]
    gesture_set = set(gestures)
    truth = [name if name in gesture_set else nothing for name in y_true]
    answers = [nothing if name in rejections else name for name in y_pred]
    strangers = sorted(set(answers) - gesture_set - {nothing})
    if strangers:
        raise ValueError(f"predictions {strangers} are neither known classes {gestures} nor {nothing!r}")
    open_set_rows = truth.count(nothing)
    labels = [*gestures, nothing] if nothing in truth or nothing in answers else gestures
    index = {name: i for i, name in enumerate(labels)}
    matrix = np.zeros((len(labels), len(labels)), dtype=int)
    np.add.at(matrix, ([index[t] for t in truth], [index[p] for p in answers]), 1)
    hits = np.diag(matrix)
    predicted = matrix.sum(axis=0)
    support = matrix.sum(axis=1)
    per_class = {
        name: {
            "precision": float(hits[i] / predicted[i]) if predicted[i] else 0.0,
            "recall": float(hits[i] / support[i]) if support[i] else 0.0,
            "support": int(support[i]),
        }
        for i, name in enumerate(labels)
    }
    false_accepts = open_set_rows - int(matrix[index[nothing], index[nothing]]) if open_set_rows else 0
    return Evaluation(
        accuracy=float(hits.sum() / len(truth)),
        per_class=per_class,
        confusion={"labels": labels, "matrix": matrix.tolist()},
        false_accept_rate=false_accepts / open_set_rows if open_set_rows else None,
        open_set_rows=open_set_rows,
        n=len(truth),
        truth=tuple(truth),
        answers=tuple(answers),
    )
