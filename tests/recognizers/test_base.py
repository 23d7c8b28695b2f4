"""The open-set decision the trained recognizers share."""

from __future__ import annotations

import numpy as np
import pytest

from wigwag.recognizers.base import open_set_decision
from wigwag.types import NOTHING

CLASSES = np.array(["a", "b", "none", "c"], dtype=object)


def _novel_when_c(rows: np.ndarray, names: np.ndarray) -> np.ndarray:
    """Says every row named "c" is far from what the model knows."""
    assert rows.dtype == bool and len(names) == int(rows.sum())
    return np.array([name == "c" for name in names], dtype=bool)


ROWS = {
    "sure a": [0.9, 0.05, 0.03, 0.02],
    "unsure b": [0.3, 0.4, 0.2, 0.1],
    "a none label": [0.1, 0.1, 0.7, 0.1],
    "novel c": [0.0, 0.1, 0.0, 0.9],
    "a tie goes to the first": [0.1, 0.6, 0.0, 0.6],
    "at the threshold": [0.5, 0.2, 0.2, 0.1],
    "a NaN": [0.9, float("nan"), 0.05, 0.05],
    "an infinity": [float("inf"), 0.0, 0.0, 0.0],
}


@pytest.mark.parametrize("novel", [None, _novel_when_c], ids=["no novelty check", "novelty check"])
@pytest.mark.parametrize("case", list(ROWS))
def test_one_row_is_decided_as_in_a_batch(case: str, novel: object) -> None:
    row = np.array([ROWS[case]])
    batch = np.array(list(ROWS.values()))
    where = list(ROWS).index(case)
    options = {"threshold": 0.5, "none_labels": ("none",), "novel": novel}
    names, scores = open_set_decision(row, CLASSES, **options)  # type: ignore[arg-type]
    batch_names, batch_scores = open_set_decision(batch, CLASSES, **options)  # type: ignore[arg-type]
    assert names.dtype == object and scores.dtype == float
    assert names.tolist() == [batch_names[where]]
    assert scores.tolist() == [batch_scores[where]]


def test_one_row_answers() -> None:
    def decide(case: str) -> tuple[str, float]:
        names, scores = open_set_decision(
            np.array([ROWS[case]]), CLASSES, threshold=0.5, none_labels=("none",), novel=_novel_when_c
        )
        return names[0], float(scores[0])

    assert decide("sure a") == ("a", 0.9)
    assert decide("unsure b") == (NOTHING, 0.4)
    assert decide("a none label") == (NOTHING, 0.7)
    assert decide("novel c") == (NOTHING, 0.9)
    assert decide("a tie goes to the first") == ("b", 0.6)
    assert decide("at the threshold") == ("a", 0.5)
    assert decide("a NaN") == (NOTHING, 0.0)
    assert decide("an infinity") == (NOTHING, 0.0)
