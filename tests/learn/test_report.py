"""The HTML evaluation report: its header, its per-class table and its misclassified examples,
read back with an HTML parser as a browser would."""

from __future__ import annotations

import json
from datetime import UTC, datetime
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from wigwag import __version__
from wigwag.learn.metrics import evaluate
from wigwag.learn.report import hand_thumbnail, misclassified, report_meta, shown_classes, write_report
from wigwag.types import NOTHING


class _Tables(HTMLParser):
    """Every table row's cells (text; an <img> counts as its alt text), with its class,
    and the headings."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[tuple[str | None, list[str]]] = []
        self.headings: list[str] = []
        self.images: list[str] = []
        self._cell: list[str] | None = None
        self._heading: list[str] | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        found = dict(attrs)
        if tag == "tr":
            self.rows.append((found.get("class"), []))
        elif tag in ("td", "th"):
            self._cell = []
        elif tag in ("h1", "h2"):
            self._heading = []
        elif tag == "img":
            self.images.append(found.get("src") or "")
            if self._cell is not None:
                self._cell.append(found.get("alt") or "")

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th") and self._cell is not None:
            self.rows[-1][1].append("".join(self._cell).strip())
            self._cell = None
        elif tag in ("h1", "h2") and self._heading is not None:
            self.headings.append("".join(self._heading).strip())
            self._heading = None

    def handle_data(self, data: str) -> None:
        for part in (self._cell, self._heading):
            if part is not None:
                part.append(data)


def _hand(spread: float) -> np.ndarray:
    angles = np.linspace(0.0, np.pi, 21)
    return np.stack([np.cos(angles) * spread, -np.sin(angles)], axis=1)


# Known rows only, some answered nothing: the nothing column is real, a nothing row is not.
TRUE = ["up"] * 6 + ["down"] * 4
SAID = ["up", "up", "up", "down", NOTHING, "down", "down", "down", "up", "up"]


@pytest.fixture(scope="module")
def page(tmp_path_factory: pytest.TempPathFactory) -> tuple[_Tables, Path]:
    evaluation = evaluate(TRUE, SAID, known=["up", "down", "wave"])
    rows = np.arange(100, 110)
    confidence = np.linspace(0.5, 0.95, 10)
    examples = misclassified(
        evaluation,
        rows,
        where=lambda row: f"keypoint.csv:{row + 1}",
        confidence=confidence,
        hands=np.stack([_hand(1.0 + i / 10) for i in range(10)]),
    )
    meta = report_meta(
        command="wigwag eval keypoint.csv --model hands.npz --split blocked --report out",
        dataset="keypoint.csv",
        model="hands.npz",
        split="blocked",
        rows=10,
        when=datetime(2026, 12, 22, 9, 30, tzinfo=UTC),
    )
    folder = tmp_path_factory.mktemp("report")
    html_path = write_report(
        evaluation, folder, title="hands.npz on keypoint.csv", meta=meta, examples=examples
    )
    parser = _Tables()
    parser.feed(html_path.read_text(encoding="utf-8"))
    return parser, folder


def _cells(parser: _Tables, first: str) -> list[list[str]]:
    return [cells for _, cells in parser.rows if cells and cells[0] == first]


def test_the_header_names_command_model_data_split_date_and_version(page: tuple[_Tables, Path]) -> None:
    parser, _ = page
    header = {cells[0]: cells[1] for _, cells in parser.rows if len(cells) == 2}
    assert header["command"].startswith("wigwag eval keypoint.csv --model hands.npz")
    assert header["model"] == "hands.npz" and header["dataset"] == "keypoint.csv"
    assert header["split"] == "blocked" and header["rows"] == "10"
    assert header["date"] == "2026-12-22T09:30:00+00:00"
    assert header["wigwag version"] == __version__


def test_a_class_without_rows_has_no_row_in_the_per_class_table(page: tuple[_Tables, Path]) -> None:
    parser, _ = page
    assert _cells(parser, "up") and _cells(parser, "down")
    assert not _cells(parser, NOTHING)  # answered once, but no open-set rows to score
    assert not _cells(parser, "wave")  # never shown, never answered


def test_the_misclassified_examples_list_each_confusion_most_frequent_first(
    page: tuple[_Tables, Path],
) -> None:
    parser, _ = page
    assert "Misclassified examples" in parser.headings
    examples = [cells for kind, cells in parser.rows if kind == "example"]
    pairs = [(cells[0], cells[1]) for cells in examples]
    # down→up and up→down twice each (in name order), then up→nothing once.
    assert pairs == [("down", "up"), ("down", "up"), ("up", "down"), ("up", "down"), ("up", NOTHING)]
    first = examples[0]
    assert first[2:5] == ["108", "keypoint.csv:109", "0.900"]
    assert first[5] == "hand of row 108"


def test_each_hand_example_has_an_inline_thumbnail(page: tuple[_Tables, Path]) -> None:
    parser, folder = page
    pictures = [src for src in parser.images if src.startswith("data:image/png;base64,")]
    assert len(pictures) == 1 + 5  # the confusion matrix and five hands
    report = json.loads((folder / "report.json").read_text(encoding="utf-8"))
    assert [e["where"] for e in report["misclassified"]][:2] == ["keypoint.csv:109", "keypoint.csv:110"]
    assert report["meta"]["wigwag version"] == __version__


def test_a_gesture_answered_but_without_rows_is_greyed_and_explained(tmp_path: Path) -> None:
    evaluation = evaluate(["up", "up", "up"], ["up", "down", "up"], known=["up", "down"])
    parser = _Tables()
    parser.feed(write_report(evaluation, tmp_path, title="t", meta={}).read_text(encoding="utf-8"))
    ((kind, cells),) = [(kind, cells) for kind, cells in parser.rows if cells and cells[0] == "down"]
    assert kind == "unscored" and cells[3] == "0" and "answered 1 time, all wrong" in cells[4]


def test_examples_are_at_most_per_pair_of_each_confusion() -> None:
    evaluation = evaluate(["up"] * 5, ["down"] * 5, known=["up", "down"])
    examples = misclassified(evaluation, list(range(5)), per_pair=2)
    assert [(e.row, e.where, e.confidence, e.hand) for e in examples] == [
        (0, "row 0", None, None),
        (1, "row 1", None, None),
    ]


def test_a_hand_thumbnail_is_a_small_png_and_survives_missing_joints() -> None:
    hand = _hand(1.0)
    hand[5:9] = np.nan
    data = hand_thumbnail(hand)
    assert data.startswith(b"\x89PNG") and int.from_bytes(data[16:20], "big") == 72
    assert hand_thumbnail(np.full((21, 2), np.nan)).startswith(b"\x89PNG")


def test_shown_classes_leave_out_nothing_without_open_set_rows_but_keep_a_false_accepted_gesture() -> None:
    evaluation = evaluate(["up", "up", "up"], ["up", "down", NOTHING], known=["up", "down", "wave"])
    assert evaluation.per_class[NOTHING]["support"] == 0
    assert shown_classes(evaluation) == ["up", "down"]
