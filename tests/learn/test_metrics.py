"""Open-set evaluation and the reports written from it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from wigwag.learn import Evaluation, confusion_png, evaluate, write_report
from wigwag.types import NOTHING

KNOWN = ["up", "down"]


def test_closed_set_accuracy_precision_recall_and_confusion() -> None:
    result = evaluate(["up", "up", "up", "down"], ["up", "up", "down", "down"], known=KNOWN)
    assert result.accuracy == pytest.approx(0.75)
    assert result.per_class["up"] == {"precision": 1.0, "recall": pytest.approx(2 / 3), "support": 3}
    assert result.per_class["down"] == {"precision": 0.5, "recall": 1.0, "support": 1}
    assert result.confusion == {"labels": ["up", "down"], "matrix": [[2, 1], [0, 1]]}
    assert result.false_accept_rate is None and result.open_set_rows == 0


def test_open_set_rows_are_right_only_when_answered_nothing() -> None:
    y_true = ["up", "down", "wave", "wave", "none", "fist"]
    y_pred = ["up", "down", NOTHING, "up", "none", "down"]
    result = evaluate(y_true, y_pred, known=KNOWN)
    assert result.open_set_rows == 4
    assert result.false_accept_rate == pytest.approx(2 / 4)
    assert result.accuracy == pytest.approx(4 / 6)
    assert result.confusion["labels"] == ["up", "down", NOTHING]
    assert result.confusion["matrix"] == [[1, 0, 0], [0, 1, 0], [1, 1, 2]]
    assert result.per_class[NOTHING] == {"precision": 1.0, "recall": 0.5, "support": 4}
    assert result.per_class["up"]["precision"] == 0.5


def test_a_known_row_answered_nothing_is_a_miss_and_adds_the_nothing_column() -> None:
    result = evaluate(["up", "down"], ["up", NOTHING], known=KNOWN)
    assert result.accuracy == 0.5
    assert result.confusion["matrix"] == [[1, 0, 0], [0, 0, 1], [0, 0, 0]]
    assert result.per_class["down"]["recall"] == 0.0
    assert result.per_class[NOTHING] == {"precision": 0.0, "recall": 0.0, "support": 0}
    assert result.false_accept_rate is None


def test_every_open_set_row_accepted_gives_a_false_accept_rate_of_one() -> None:
    result = evaluate(["wave", "wave"], ["up", "down"], known=KNOWN)
    assert result.false_accept_rate == 1.0 and result.accuracy == 0.0


def test_a_prediction_outside_the_known_classes_is_a_label_mismatch() -> None:
    with pytest.raises(ValueError, match="wave"):
        evaluate(["up"], ["wave"], known=KNOWN)


def test_unequal_lengths_are_rejected() -> None:
    with pytest.raises(ValueError, match="rows"):
        evaluate(["up"], [], known=KNOWN)


def test_as_dict_holds_exactly_the_reported_fields() -> None:
    result = evaluate(["up", "wave"], ["up", "up"], known=KNOWN)
    assert set(result.as_dict()) == {
        "accuracy",
        "per_class",
        "confusion",
        "false_accept_rate",
        "n",
        "open_set_rows",
    }
    json.dumps(result.as_dict())


@pytest.fixture
def evaluation() -> Evaluation:
    classes = [f"class_{i}" for i in range(28)]
    y_true = [c for c in classes for _ in range(5)] + ["other"] * 6
    y_pred = [c if j < 4 else classes[(i + 1) % 28] for i, c in enumerate(classes) for j in range(5)]
    return evaluate(y_true, y_pred + [NOTHING] * 4 + ["class_0"] * 2, known=classes)


def test_confusion_png_for_many_classes_is_a_large_non_trivial_image(
    evaluation: Evaluation, tmp_path: Path
) -> None:
    path = tmp_path / "confusion.png"
    confusion_png(evaluation, path, title="28 classes")
    data = path.read_bytes()
    assert data.startswith(b"\x89PNG") and len(data) > 20_000
    width = int.from_bytes(data[16:20], "big")
    assert width > 1000


def test_write_report_writes_json_png_and_a_self_contained_html(
    evaluation: Evaluation, tmp_path: Path
) -> None:
    meta = {"dataset": "synthetic", "model": "1-NN", "split": "blocked", "sizes": {"train": 420, "test": 146}}
    html_path = write_report(evaluation, tmp_path / "out", title="Test <report>", meta=meta)
    assert html_path == tmp_path / "out" / "report.html"
    assert (tmp_path / "out" / "confusion.png").stat().st_size > 20_000
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report["accuracy"] == pytest.approx(evaluation.accuracy)
    assert report["meta"] == meta
    page = html_path.read_text()
    assert f"{evaluation.accuracy:.3f}" in page
    assert "data:image/png;base64," in page
    assert "Test &lt;report&gt;" in page and "class_27" in page and "1-NN" in page
    assert f"{evaluation.false_accept_rate:.3f}" in page
