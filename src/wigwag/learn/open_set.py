"""Open-set evaluation: how often a model names a hand shape none of its classes has.

Classes are left out of training in turn (one at a time, or in groups for many-class
sets); each model trains on the other classes' blocked-split train rows (each class's first
75%) plus negatives from the *other* sources of a library (never rows of the evaluated
file: the left-out class would leak in), and is scored on

- every row of each left-out class: the false-accept rate is the share not answered
  ``nothing``;
- the blocked test rows of the kept classes: known-class accuracy, threshold on.

A left-out class may share its hand shape with a kept class (an open hand "Help" and an open
hand "5"): then a hand-shape model must accept it, and the report says so per class, by
two objective criteria, rather than hiding it (see :func:`shape_duplicates`).
"""

from __future__ import annotations

import logging
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from wigwag.learn.datasets import LandmarkDataset
from wigwag.learn.negatives import (
    DEFAULT_CAP,
    OWN_SHAPE_SHARE,
    NegativeLibrary,
    common_codes,
    finger_code_strings,
)
from wigwag.learn.splits import blocked_split
from wigwag.learn.training import DEFAULT_NOVELTY, train_model
from wigwag.recognizers.static_hand import StaticHandClassifier
from wigwag.types import NOTHING

__all__ = ["CONFUSION_SHARE", "leave_out_groups", "open_set_protocol", "shape_duplicates"]

logger = logging.getLogger(__name__)

#: A closed-set model (all classes, blocked split) that gives another class at least this
#: share of a class's test rows confuses the two.
CONFUSION_SHARE = 0.10


def leave_out_groups(classes: Sequence[str], group_size: int) -> list[list[str]]:
    """Classes in sorted order dealt into groups of about ``group_size`` (1: one at a time);
    a round-robin deal, so neighbours in the name order (3 and 4, Fight_Fist and Power_Fist)
    land in different groups."""
    names = sorted(classes)
    if group_size < 1:
        raise ValueError(f"group size must be at least 1, got {group_size}")
    n_groups = max(1, -(-len(names) // group_size))
    groups = [names[i::n_groups] for i in range(n_groups)]
    return [g for g in groups if g]


@dataclass(frozen=True)
class _Split:
    train: np.ndarray
    test: np.ndarray


def _sides(dataset: LandmarkDataset, rows: np.ndarray) -> list[str | None] | None:
    return None if dataset.handedness is None else list(dataset.handedness[rows])


def shape_duplicates(
    dataset: LandmarkDataset, *, options: dict[str, Any] | None = None
) -> dict[str, dict[str, Any]]:
    """Per class, which other classes of the same file share its hand shape, two ways:

    - ``same_finger_code``: the rule ``wigwag train`` uses to drop a negative class as one
      of the model's own shapes (at least 30% of its rows show a finger code that at least
      10% of the other class's rows show);
    - ``closed_set_confusion``: a closed-set model trained on every class (blocked split)
      gives the other class at least :data:`CONFUSION_SHARE` of this class's test rows.
    """
    split = _Split(*blocked_split(dataset.labels))
    codes = finger_code_strings(dataset.points)
    classes = sorted(set(dataset.labels.tolist()))
    common = {c: common_codes(codes[split.train][dataset.labels[split.train] == c]) for c in classes}
    model = StaticHandClassifier(**(options or {})).fit(
        dataset.points[split.train], dataset.labels[split.train], _sides(dataset, split.train)
    )
    proba = model.predict_proba(dataset.points[split.test], _sides(dataset, split.test))
    top = model.classes_[proba.argmax(axis=1)]
    result: dict[str, dict[str, Any]] = {}
    for c in classes:
        mine = dataset.labels == c
        same_code = [
            o for o in classes if o != c and np.isin(codes[mine], list(common[o])).mean() >= OWN_SHAPE_SHARE
        ]
        tested = dataset.labels[split.test] == c
        counts = Counter(top[tested].tolist())
        confused = {
            o: round(n / tested.sum(), 3)
            for o, n in counts.items()
            if o != c and n / tested.sum() >= CONFUSION_SHARE
        }
        result[c] = {"same_finger_code": same_code, "closed_set_confusion": confused}
    return result


def open_set_protocol(
    dataset: LandmarkDataset,
    library: NegativeLibrary | None,
    *,
    group_size: int = 1,
    groups: Sequence[Sequence[str]] | None = None,
    negative_cap: int = DEFAULT_CAP,
    negative_weight: float = 1.0,
    progress: Callable[[str], None] | None = None,
    duplicates: bool = True,
    **options: Any,
) -> dict[str, Any]:
    """Run the leave-classes-out protocol on ``dataset`` (see the module docstring).

    ``groups`` (lists of class names) replaces the round-robin groups of ``group_size``.
    ``options`` go to every :class:`StaticHandClassifier`; as in ``wigwag train`` the
    novelty check is on (``novelty=DEFAULT_NOVELTY``) unless they say otherwise.
    ``library`` rows from ``dataset``'s own file are never used. ``progress`` is called
    once per trained model with a description. Returns a JSON-ready dict: per left-out
    class its rows, false-accept rate, the answers it got and the model's known-class
    accuracy; per group the negatives used and dropped; and, with ``duplicates``, the
    shape-duplicate verdicts of :func:`shape_duplicates`.
    """
    options.setdefault("novelty", DEFAULT_NOVELTY)
    classes = sorted(set(dataset.labels.tolist()))
    groups = _checked_groups(dataset, classes, groups, group_size)
    per_class: dict[str, dict[str, Any]] = {}
    group_reports: list[dict[str, Any]] = []
    for group in map(list, groups):
        if progress is not None:
            progress(f"leaving out {', '.join(group)}")
        left_out, group_report = _score_left_out(
            dataset,
            group,
            library,
            negative_cap=negative_cap,
            negative_weight=negative_weight,
            options=options,
        )
        per_class.update(left_out)
        group_reports.append(group_report)
    report: dict[str, Any] = {
        "dataset": dataset.source,
        "classes": len(classes),
        "group_size": group_size,
        "novelty": options["novelty"],
        "groups": group_reports,
        "per_class": per_class,
    }
    if duplicates:
        if progress is not None:
            progress("closed-set model of every class (shape duplicates)")
        verdicts = shape_duplicates(dataset, options=options)
        for name, verdict in verdicts.items():
            per_class[name]["shape_duplicate_of"] = verdict
        report["summary"] = _summary(per_class, group_reports)
    return report


def _checked_groups(
    dataset: LandmarkDataset,
    classes: list[str],
    groups: Sequence[Sequence[str]] | None,
    group_size: int,
) -> Sequence[Sequence[str]]:
    """The caller's groups, or round-robin ones of ``group_size``; a ValueError naming the
    dataset when a group names a class it does not have."""
    if groups is None:
        groups = leave_out_groups(classes, group_size)
    unknown = sorted({name for group in groups for name in group} - set(classes))
    if unknown:
        raise ValueError(f"{dataset.source} has no classes {unknown}")
    return groups


def _score_left_out(
    dataset: LandmarkDataset,
    group: list[str],
    library: NegativeLibrary | None,
    *,
    negative_cap: int,
    negative_weight: float,
    options: dict[str, Any],
) -> tuple[dict[str, dict[str, Any]], dict[str, Any]]:
    """Train on every class but ``group`` and score the group's rows: per left-out class its
    entry of the report's ``per_class``, and the group's entry of its ``groups``."""
    # The kept classes' rows: their blocked split is the whole file's, restricted to them.
    kept = np.flatnonzero(~np.isin(dataset.labels, group))
    result = train_model(
        dataset.subset(kept),
        negatives=library,
        negative_cap=negative_cap,
        negative_weight=negative_weight,
        **options,
    )
    model, selection = result.model, result.negatives
    assert result.evaluation is not None  # a blocked split always tests
    known_accuracy, known = result.evaluation.accuracy, result.test_rows
    per_class: dict[str, dict[str, Any]] = {}
    for name in group:
        rows = np.flatnonzero(dataset.labels == name)
        said = model.predict(dataset.points[rows], _sides(dataset, rows))
        counts = Counter(said.tolist())
        per_class[name] = {
            "rows": len(rows),
            "false_accept_rate": float(np.mean(said != NOTHING)),
            "answers": dict(counts.most_common(4)),
            "known_accuracy": known_accuracy,
            "group": group,
        }
    group_report = {
        "left_out": group,
        "known_accuracy": known_accuracy,
        "known_rows": len(known),
        "negatives": None if selection is None else selection.summary(),
    }
    return per_class, group_report


def _summary(per_class: dict[str, dict[str, Any]], groups: list[dict[str, Any]]) -> dict[str, Any]:
    def pooled(names: list[str]) -> float | None:
        rows = sum(per_class[n]["rows"] for n in names)
        if not rows:
            return None
        return float(sum(per_class[n]["false_accept_rate"] * per_class[n]["rows"] for n in names) / rows)

    def distinct(criterion: str) -> list[str]:
        return [n for n, c in per_class.items() if not c["shape_duplicate_of"][criterion]]

    every = list(per_class)
    by_code = distinct("same_finger_code")
    by_confusion = distinct("closed_set_confusion")
    return {
        "false_accept_rate_all": pooled(every),
        "false_accept_rate_distinct_by_code": pooled(by_code),
        "false_accept_rate_distinct_by_confusion": pooled(by_confusion),
        "distinct_by_code": by_code,
        "distinct_by_confusion": by_confusion,
        "worst_distinct_by_code": max(by_code, key=lambda n: per_class[n]["false_accept_rate"], default=None),
        "known_accuracy_min": min(g["known_accuracy"] for g in groups),
        "known_accuracy_mean": float(np.mean([g["known_accuracy"] for g in groups])),
    }
