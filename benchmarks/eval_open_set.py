"""Open set on real data: hand shapes no class of a model has, with a negatives library.

    .venv/bin/python benchmarks/eval_open_set.py [--json out.json] [--only kazuhito,asl_letters]

Prints the README's open-set figures:

- in distribution: ``wigwag train``'s default model (negatives, novelty check) on each
  dataset's blocked split of its own file, accuracy with the open-set threshold and top-1;
- unseen, left-out classes: ``wigwag eval --open-set`` on each dataset (one class left out
  at a time; negatives from the other sources only), per class and pooled;
- unseen, other source: a Kazuhito model (all its rows, negatives built without the
  evaluated source) on the classes of the other datasets that are not Open / Close /
  Pointer shapes (false accepts), and on those that are (share named as that shape).

The library is built in memory from ../shared/data (wigwag negatives build does the same).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from wigwag.learn.datasets import read_landmark_dataset
from wigwag.learn.negatives import (
    NegativeLibrary,
    build_negatives,
    default_negative_sources,
    select_negatives,
)
from wigwag.learn.open_set import open_set_protocol
from wigwag.learn.training import DEFAULT_NOVELTY, train_model
from wigwag.skeletons import MP_HAND21
from wigwag.types import NOTHING

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
HANDS = DATA / "hand_landmarks"
DATASETS = {
    "kazuhito": HANDS / "kazuhito" / "keypoint.csv",
    "asl_letters": HANDS / "asl_jjocram" / "static" / "keypoint.csv",
    "openpose_hand27": HANDS / "openpose_hand27" / "HandPose_Dataset.csv",
}


def shared_library() -> NegativeLibrary:
    return build_negatives(default_negative_sources(DATA))


def in_distribution(library: NegativeLibrary, name: str) -> dict[str, Any]:
    """``wigwag train``'s default (negatives from the other sources, novelty check) on the
    dataset's blocked split: accuracy with the open-set threshold, and top-1."""
    result = train_model(read_landmark_dataset(DATASETS[name]), negatives=library, novelty=DEFAULT_NOVELTY)
    assert result.evaluation is not None and result.top1 is not None and result.negatives is not None
    return {
        "accuracy": result.evaluation.accuracy,
        "top1_accuracy": result.top1.accuracy,
        "negatives": result.negatives.summary(),
        "fit_seconds": result.fit_seconds,
    }


def cross_source(library: NegativeLibrary, target: str) -> dict[str, Any]:
    """A kazuhito model on every row of ``target``, negatives built without ``target``."""
    data = read_landmark_dataset(DATASETS[target])
    source = next(s for s in library.sources if Path(s.path).resolve() == DATASETS[target].resolve())
    kazuhito = read_landmark_dataset(DATASETS["kazuhito"])
    model = train_model(
        kazuhito, split="all", negatives=library, exclude_sources=[source.digest], novelty=DEFAULT_NOVELTY
    ).model
    # Which target classes are Open / Close / Pointer shapes: the rule train drops negatives by.
    alone = library.subset(np.flatnonzero(library.source_index == library.sources.index(source)))
    shapes = select_negatives(alone, kazuhito.points, kazuhito.labels, cap=1).dropped_own
    same = {name.split(":", 1)[1]: owners for name, owners in shapes.items()}
    sides = None if data.handedness is None else list(data.handedness)
    said = model.predict(data.points, sides)
    per_class: dict[str, dict[str, Any]] = {}
    for name in sorted(set(data.labels.tolist())):
        rows = data.labels == name
        entry: dict[str, Any] = {"rows": int(rows.sum()), "accepted": float(np.mean(said[rows] != NOTHING))}
        if name in same:
            entry["shape_of"] = same[name]
            entry["named_as_that_shape"] = float(np.mean(np.isin(said[rows], same[name])))
        per_class[name] = entry
    other = [n for n in per_class if n not in same]
    rows_other = sum(per_class[n]["rows"] for n in other)
    shaped = [n for n in per_class if n in same]
    rows_shaped = sum(per_class[n]["rows"] for n in shaped)
    return {
        "target": target,
        "false_accept_rate_other_shapes": sum(per_class[n]["accepted"] * per_class[n]["rows"] for n in other)
        / rows_other,
        "other_shape_classes": other,
        "same_shape_named_right": (
            sum(per_class[n]["named_as_that_shape"] * per_class[n]["rows"] for n in shaped) / rows_shaped
            if rows_shaped
            else None
        ),
        "same_shape_classes": same,
        "per_class": per_class,
    }


def draw_hand(ax: Axes, points: np.ndarray, title: str, colour: str) -> None:
    """One hand's 21 landmarks as a skeleton, image y down, wrist at the origin."""
    xy = points[:, :2] - points[0, :2]
    for a, b in MP_HAND21.bones:
        i, j = MP_HAND21.index(a), MP_HAND21.index(b)
        ax.plot(xy[[i, j], 0], xy[[i, j], 1], "-", color=colour, lw=1.6)
    ax.plot(xy[:, 0], xy[:, 1], "o", color=colour, ms=2.5)
    ax.set_aspect("equal")
    ax.invert_yaxis()
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title, fontsize=8)


def rejected_open_figure(library: NegativeLibrary, path: Path, *, columns: int = 7) -> dict[str, Any]:
    """Kazuhito's blocked-test Open frames that the default model answers ``nothing``, each
    above the nearest negative it learnt (in the model's standardised features), and a row
    of Open frames it trained on: the picture behind the known-class accuracy figure."""
    data = read_landmark_dataset(DATASETS["kazuhito"])
    result = train_model(data, negatives=library, novelty=DEFAULT_NOVELTY)
    model, selection, test = result.model, result.negatives, result.test_rows
    assert selection is not None
    said = model.predict(data.points[test])
    rejected = test[(data.labels[test] == "Open") & (said == NOTHING)]
    trained = result.train_rows[data.labels[result.train_rows] == "Open"]
    shown = rejected[np.linspace(0, len(rejected) - 1, min(columns, len(rejected))).round().astype(int)]

    def standardised(points: np.ndarray) -> np.ndarray:
        return (model.transform(points) - model.mean_) / model.scale_

    negatives = standardised(selection.points)
    fig = Figure(figsize=(1.7 * columns, 6.2), dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, columns, squeeze=False)
    for k, row in enumerate(shown):
        nearest = int(((negatives - standardised(data.points[row : row + 1])) ** 2).sum(axis=1).argmin())
        draw_hand(axes[0][k], data.points[row], f"test row {row}: nothing", "tab:red")
        source, label = str(selection.row_classes[nearest]).rsplit(":", 1)
        draw_hand(
            axes[1][k], selection.points[nearest], f"nearest: {source.split('/')[0]} {label}", "tab:grey"
        )
    for k, row in enumerate(trained[np.linspace(0, len(trained) - 1, columns).round().astype(int)]):
        draw_hand(axes[2][k], data.points[row], f"train row {row}: Open", "tab:green")
    fig.suptitle(
        f"kazuhito 'Open' test frames answered nothing ({len(rejected)} of "
        f"{int((data.labels[test] == 'Open').sum())}), the negative nearest each, and Open frames trained on",
        fontsize=10,
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return {"figure": str(path), "open_test_rows_rejected": len(rejected), "shown": shown.tolist()}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="also write the figures here")
    parser.add_argument("--only", help="comma-separated datasets for the leave-out protocol")
    parser.add_argument(
        "--figure", type=Path, help="draw kazuhito's rejected Open test frames here, and stop"
    )
    args = parser.parse_args()
    if not HANDS.is_dir():
        print(f"skipped: {HANDS} absent (the shared data folder sits beside the repository)")
        return 0
    started = time.perf_counter()
    library = shared_library()
    if args.figure is not None:
        print(json.dumps(rejected_open_figure(library, args.figure), indent=2))
        return 0
    report: dict[str, Any] = {
        "library_rows": len(library),
        "in_distribution": {name: in_distribution(library, name) for name in DATASETS},
    }
    names = args.only.split(",") if args.only else list(DATASETS)
    report["left_out"] = {}
    for name in names:
        print(f"leave-classes-out: {name}", file=sys.stderr)
        result = open_set_protocol(read_landmark_dataset(DATASETS[name]), library)
        report["left_out"][name] = result
    report["cross_source"] = {t: cross_source(library, t) for t in ("asl_letters", "openpose_hand27")}
    report["seconds"] = time.perf_counter() - started
    print(json.dumps(report, indent=2))
    if args.json:
        args.json.write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
