"""An evaluation as files a person reads: a confusion-matrix PNG, JSON and one HTML page."""

from __future__ import annotations

import base64
import html
import json
import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from wigwag import __version__
from wigwag.learn.metrics import Evaluation
from wigwag.skeletons import MP_HAND21
from wigwag.types import NOTHING

__all__ = [
    "Example",
    "answer_counts",
    "confusion_png",
    "hand_thumbnail",
    "misclassified",
    "report_meta",
    "shown_classes",
    "write_report",
]

#: Misclassified rows a report shows of each (true, predicted) pair, and at most in all.
PER_PAIR = 3
MAX_EXAMPLES = 120

log = logging.getLogger(__name__)


def confusion_png(evaluation: Evaluation, path: Path, *, title: str) -> None:
    """Draw the confusion matrix to ``path``: rows = true, columns = predicted.

    Colours are row-normalised (the share of each true class), so small classes read as
    clearly as large ones; each non-zero cell also shows its count. The figure grows with
    the number of classes so labels stay legible at 30 and more.
    """
    labels = list(evaluation.confusion["labels"])
    counts = np.asarray(evaluation.confusion["matrix"], dtype=float).reshape(len(labels), len(labels))
    totals = counts.sum(axis=1, keepdims=True)
    shares = np.divide(counts, totals, out=np.zeros_like(counts), where=totals > 0)
    side = max(4.0, 0.42 * len(labels) + 2.5)
    font = 9.0 if len(labels) <= 12 else 7.0
    # matplotlib is imported here, not with the module: train and eval import this module
    # for misclassified() and Example, and only a report draws.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(side + 1.2, side), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    image = axes.imshow(shares, cmap="Blues", vmin=0.0, vmax=1.0)
    figure.colorbar(image, ax=axes, shrink=0.8, label="share of the true class")
    ticks = np.arange(len(labels))
    axes.set_xticks(ticks, labels, rotation=90, fontsize=font)
    axes.set_yticks(ticks, labels, fontsize=font)
    axes.set_xlabel("predicted")
    axes.set_ylabel("true")
    axes.set_title(f"{title}\naccuracy {evaluation.accuracy:.3f}, n = {evaluation.n}")
    for (row, col), count in np.ndenumerate(counts):
        if count:
            colour = "white" if shares[row, col] > 0.5 else "black"
            axes.text(col, row, f"{int(count)}", ha="center", va="center", fontsize=font - 1, color=colour)
    figure.savefig(path, dpi=110)


@dataclass(frozen=True)
class Example:
    """One misclassified row, as a report lists it.

    ``row`` is its index among the dataset's rows (0-based), ``where`` what finds it again
    (``keypoint.csv:1234``, ``frame 12``), ``confidence`` the recognizer's top score when it
    gives one, and ``hand`` its 21 hand points (x, y, any isotropic unit, y down) when it is
    a hand, for a thumbnail.
    """

    row: int
    where: str
    true: str
    predicted: str
    confidence: float | None = None
    hand: np.ndarray | None = None


def misclassified(
    evaluation: Evaluation,
    rows: Sequence[int] | np.ndarray,
    *,
    where: Callable[[int], str] | None = None,
    confidence: Sequence[float] | np.ndarray | None = None,
    hands: np.ndarray | None = None,
    per_pair: int = PER_PAIR,
    limit: int = MAX_EXAMPLES,
) -> list[Example]:
    """The first ``per_pair`` misclassified rows of each (true, predicted) pair, the most
    frequent pairs first, at most ``limit`` in all.

    ``rows[i]`` is the dataset row that the evaluation's row ``i`` scored; ``where`` names a
    dataset row (default ``"row N"``); ``confidence`` and ``hands`` are given per evaluation
    row, like ``rows``. An evaluation without per-row labels gives no examples.
    """
    pairs: dict[tuple[str, str], list[int]] = {}
    for i, (true, answer) in enumerate(zip(evaluation.truth, evaluation.answers, strict=True)):
        if true != answer:
            pairs.setdefault((true, answer), []).append(i)
    examples: list[Example] = []
    for (true, answer), found in sorted(pairs.items(), key=lambda item: (-len(item[1]), item[0])):
        for i in found[:per_pair]:
            row = int(rows[i])
            examples.append(
                Example(
                    row=row,
                    where=where(row) if where is not None else f"row {row}",
                    true=true,
                    predicted=answer,
                    confidence=None if confidence is None else float(confidence[i]),
                    hand=None if hands is None else np.asarray(hands[i]),
                )
            )
    return examples[:limit]


def hand_thumbnail(points: np.ndarray, *, size: int = 72) -> bytes:
    """A small PNG of a hand drawn as MediaPipe's 21 points and their bones, fitted into
    ``size`` pixels (y down, as given). Missing joints (NaN) and their bones are left out."""
    image = np.full((size, size, 3), 255, dtype=np.uint8)
    xy = np.asarray(points, dtype=float)[:, :2]
    seen = np.isfinite(xy).all(axis=1)
    if seen.any():
        low, high = xy[seen].min(axis=0), xy[seen].max(axis=0)
        scale = (size - 10) / max(float((high - low).max()), 1e-9)
        centre = (low + high) / 2
        pixels = np.where(seen[:, None], (xy - centre) * scale + size / 2, 0).round().astype(int)
        for a, b in MP_HAND21.bones:
            i, j = MP_HAND21.index(a), MP_HAND21.index(b)
            if seen[i] and seen[j]:
                cv2.line(image, tuple(pixels[i]), tuple(pixels[j]), (150, 90, 40), 2, cv2.LINE_AA)
        for i in np.flatnonzero(seen):
            cv2.circle(image, tuple(pixels[i]), 2, (40, 40, 200), -1, cv2.LINE_AA)
    ok, encoded = cv2.imencode(".png", image)
    if not ok:  # pragma: no cover - encoding a small uint8 image does not fail
        raise RuntimeError("could not encode a hand thumbnail")
    return encoded.tobytes()


def report_meta(
    *,
    command: str,
    dataset: str | Path,
    model: str | Path | None,
    split: str,
    rows: int,
    when: datetime,
) -> dict[str, Any]:
    """The header of an evaluation report: the command and its options, the model and data
    files, the split, the rows scored, ``when`` (the caller's clock: this reads none) and
    the wigwag version."""
    return {
        "command": command,
        "model": None if model is None else str(model),
        "dataset": str(dataset),
        "split": split,
        "rows": rows,
        "date": when.isoformat(timespec="seconds"),
        "wigwag version": __version__,
    }


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.3f}"
    if isinstance(value, dict):
        return ", ".join(f"{k} {v}" for k, v in value.items())
    return str(value)


def answer_counts(evaluation: Evaluation) -> dict[str, int]:
    """How often each class was answered (the confusion matrix's column sums)."""
    labels = list(evaluation.confusion["labels"])
    counts = np.asarray(evaluation.confusion["matrix"], dtype=int).reshape(len(labels), len(labels))
    return dict(zip(labels, counts.sum(axis=0).tolist(), strict=True))


def shown_classes(evaluation: Evaluation) -> list[str]:
    """The classes a per-class table shows, in order.

    A class with no rows to score has no recall; it is left out, unless it is a gesture that
    was answered (wrongly, every time): those answers are false accepts, so it is shown
    (greyed in the HTML). ``nothing`` without open-set rows is always left out: its answers
    are misses, counted in the other classes' recall and in the confusion's column.
    """
    answered = answer_counts(evaluation)
    return [
        name
        for name, scores in evaluation.per_class.items()
        if scores["support"] or (answered.get(name, 0) and name != NOTHING)
    ]


def _class_rows(evaluation: Evaluation) -> tuple[str, list[str]]:
    """The per-class table's rows, and the classes left out of it (see :func:`shown_classes`)."""
    answered = answer_counts(evaluation)
    shown = set(shown_classes(evaluation))
    rows: list[str] = []
    left_out: list[str] = []
    for name, scores in evaluation.per_class.items():
        support = int(scores["support"])
        if name not in shown:
            left_out.append(name)
        elif support:
            rows.append(
                f"<tr><td>{html.escape(name)}</td><td>{scores['precision']:.3f}</td>"
                f"<td>{scores['recall']:.3f}</td><td>{support}</td></tr>"
            )
        else:
            times = answered[name]
            rows.append(
                f'<tr class="unscored"><td>{html.escape(name)}</td><td>{scores["precision"]:.3f}</td>'
                f"<td>n/a</td><td>0</td><td>no rows of this class; answered {times} "
                f"time{'' if times == 1 else 's'}, all wrong</td></tr>"
            )
    return "".join(rows), left_out


def _examples_section(examples: Sequence[Example]) -> str:
    if not examples:
        return "<h2>Misclassified examples</h2>\n<p>None: every scored row was right.</p>"
    with_hands = any(example.hand is not None for example in examples)
    head = "<tr><th>true</th><th>predicted</th><th>row</th><th>where</th><th>confidence</th>"
    head += "<th>hand</th></tr>" if with_hands else "</tr>"
    body = []
    for example in examples:
        confidence = "" if example.confidence is None else f"{example.confidence:.3f}"
        cells = (
            f"<td>{html.escape(example.true)}</td><td>{html.escape(example.predicted)}</td>"
            f"<td>{example.row}</td><td>{html.escape(example.where)}</td><td>{confidence}</td>"
        )
        if with_hands:
            picture = ""
            if example.hand is not None:
                data = base64.b64encode(hand_thumbnail(example.hand)).decode("ascii")
                picture = (
                    f'<img class="hand" alt="hand of row {example.row}" src="data:image/png;base64,{data}">'
                )
            cells += f"<td>{picture}</td>"
        body.append(f'<tr class="example">{cells}</tr>')
    return (
        f"<h2>Misclassified examples</h2>\n<p>The first {PER_PAIR} rows of each confusion, the most "
        f"frequent first (at most {MAX_EXAMPLES}).</p>\n<table>{head}{''.join(body)}</table>"
    )


_CLASS_HEAD = "<tr><th>class</th><th>precision</th><th>recall</th><th>support</th></tr>"


def _page(
    evaluation: Evaluation, title: str, meta: dict[str, Any], png: bytes, examples: Sequence[Example]
) -> str:
    far = evaluation.false_accept_rate
    meta_rows = "".join(
        f"<tr><th>{html.escape(str(key))}</th><td>{html.escape(_cell(value))}</td></tr>"
        for key, value in meta.items()
    )
    class_rows, left_out = _class_rows(evaluation)
    why = " (nothing: no open-set rows; its answers are misses of the classes above)"
    note = (
        f"<p>Left out, having no rows to score: {html.escape(', '.join(left_out))}"
        f"{why if NOTHING in left_out else ''}.</p>"
        if left_out
        else ""
    )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>
body {{ font-family: sans-serif; margin: 2em; color: #222; }}
table {{ border-collapse: collapse; margin-bottom: 1.5em; }}
th, td {{ border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; }}
td + td {{ text-align: right; }}
tr.unscored td {{ color: #999; }}
.score {{ font-size: 1.3em; }}
img {{ max-width: 100%; }}
img.hand {{ width: 72px; height: 72px; }}
</style></head><body>
<h1>{html.escape(title)}</h1>
<table class="meta">{meta_rows}</table>
<p class="score">Accuracy <b>{evaluation.accuracy:.3f}</b> on {evaluation.n} rows;
false-accept rate <b>{"n/a" if far is None else f"{far:.3f}"}</b>
on {evaluation.open_set_rows} open-set rows.</p>
<h2>Per class</h2>
<table class="classes">{_CLASS_HEAD}{class_rows}</table>
{note}
<h2>Confusion</h2>
<img alt="confusion matrix" src="data:image/png;base64,{base64.b64encode(png).decode("ascii")}">
{_examples_section(examples)}
</body></html>
"""


def write_report(
    evaluation: Evaluation,
    folder: Path,
    *,
    title: str,
    meta: Mapping[str, Any],
    examples: Sequence[Example] = (),
) -> Path:
    """Write ``confusion.png``, ``report.json`` and ``report.html`` into ``folder``; return the HTML path.

    ``meta`` describes the run (:func:`report_meta`: command, dataset, model, split, sizes,
    time: the caller supplies the time, this reads no clock); it is shown as a table and
    stored under ``"meta"`` in the JSON next to :meth:`Evaluation.as_dict`. Values that are
    not JSON are stored as text. ``examples`` (:func:`misclassified`) are listed, hands with
    a drawn thumbnail, and stored under ``"misclassified"``. The HTML embeds its pictures,
    so it can be moved or mailed on its own.
    """
    folder.mkdir(parents=True, exist_ok=True)
    png_path = folder / "confusion.png"
    confusion_png(evaluation, png_path, title=title)
    listed = [
        {"row": e.row, "where": e.where, "true": e.true, "predicted": e.predicted, "confidence": e.confidence}
        for e in examples
    ]
    report = {**evaluation.as_dict(), "meta": dict(meta), "misclassified": listed}
    (folder / "report.json").write_text(json.dumps(report, indent=2, default=str) + "\n", encoding="utf-8")
    html_path = folder / "report.html"
    html_path.write_text(
        _page(evaluation, title, dict(meta), png_path.read_bytes(), examples), encoding="utf-8"
    )
    log.info("wrote %s (accuracy %.3f)", html_path, evaluation.accuracy)
    return html_path
