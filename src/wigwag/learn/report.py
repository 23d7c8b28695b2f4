"""An evaluation as files a person reads: a confusion-matrix PNG, JSON and one HTML page."""

from __future__ import annotations

import base64
import html
import json
import logging
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from wigwag.learn.metrics import Evaluation

__all__ = ["confusion_png", "write_report"]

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


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.3f}"
    if isinstance(value, dict):
        return ", ".join(f"{k} {v}" for k, v in value.items())
    return str(value)


def _page(evaluation: Evaluation, title: str, meta: dict[str, Any], png: bytes) -> str:
    far = evaluation.false_accept_rate
    meta_rows = "".join(
        f"<tr><th>{html.escape(str(key))}</th><td>{html.escape(_cell(value))}</td></tr>"
        for key, value in meta.items()
    )
    class_rows = "".join(
        f"<tr><td>{html.escape(name)}</td><td>{scores['precision']:.3f}</td>"
        f"<td>{scores['recall']:.3f}</td><td>{int(scores['support'])}</td></tr>"
        for name, scores in evaluation.per_class.items()
    )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>
body {{ font-family: sans-serif; margin: 2em; color: #222; }}
table {{ border-collapse: collapse; margin-bottom: 1.5em; }}
th, td {{ border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; }}
td + td {{ text-align: right; }}
.score {{ font-size: 1.3em; }}
img {{ max-width: 100%; }}
</style></head><body>
<h1>{html.escape(title)}</h1>
<table>{meta_rows}</table>
<p class="score">Accuracy <b>{evaluation.accuracy:.3f}</b> on {evaluation.n} rows;
false-accept rate <b>{"n/a" if far is None else f"{far:.3f}"}</b>
on {evaluation.open_set_rows} open-set rows.</p>
<h2>Per class</h2>
<table><tr><th>class</th><th>precision</th><th>recall</th><th>support</th></tr>{class_rows}</table>
<h2>Confusion</h2>
<img alt="confusion matrix" src="data:image/png;base64,{base64.b64encode(png).decode("ascii")}">
</body></html>
"""


def write_report(evaluation: Evaluation, folder: Path, *, title: str, meta: dict[str, Any]) -> Path:
    """Write ``confusion.png``, ``report.json`` and ``report.html`` into ``folder``; return the HTML path.

    ``meta`` describes the run (dataset, model, split, sizes, time: the caller supplies the
    time, this reads no clock); it is shown as a table and stored under ``"meta"`` in the
    JSON next to :meth:`Evaluation.as_dict`. Values that are not JSON are stored as text.
    The HTML embeds the PNG, so it can be moved or mailed on its own.
    """
    folder.mkdir(parents=True, exist_ok=True)
    png_path = folder / "confusion.png"
    confusion_png(evaluation, png_path, title=title)
    report = {**evaluation.as_dict(), "meta": meta}
    (folder / "report.json").write_text(json.dumps(report, indent=2, default=str) + "\n", encoding="utf-8")
    html_path = folder / "report.html"
    html_path.write_text(_page(evaluation, title, meta, png_path.read_bytes()), encoding="utf-8")
    log.info("wrote %s (accuracy %.3f)", html_path, evaluation.accuracy)
    return html_path
