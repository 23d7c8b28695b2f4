"""Training time and per-hand latency of the static hand classifier, beside the finger codes.

Data: pose-classification-kit's OpenPose ``HandPose_Dataset.csv`` (11,204 hands, 27
classes, grouped by class in the file). The default ``StaticHandClassifier()`` is trained
on 5,000 rows spread evenly over the file (every 2.24th row, so every class and both sides
are in) with their handedness; training is the median of 3 fits. Latencies are per hand on
the live path: one real row turned into an MP_HAND21 ``Skeleton`` (normalised 0..1 points
in a 640x480 image) and passed to ``HandGestureRecognizer.recognize`` as a headless run
builds it (``describe=False``: the classification alone), and as a run with a display
builds it (``describe=True``: also the finger code and top classes the overlay shows),
then the parts of that call on their own; each is the median of 5 repeats of 2,000 calls.
Batch throughput is ``predict`` over every row, median of 5.

Exits 1 if training takes 10 s or more or classifying a hand (headless ``recognize``)
takes 100 µs or more; exits 0 with "skipped" when the shared data folder is absent.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import timeit
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table

from wigwag.config import resolve_config
from wigwag.features.hand import feature_vector, finger_code, finger_states_from_angles, hand_points
from wigwag.learn.datasets import LandmarkDataset, read_landmark_dataset
from wigwag.recognizers.finger_code import FingerCodeRecognizer
from wigwag.recognizers.hands import HandGestureRecognizer, canonical_hand_points
from wigwag.recognizers.static_hand import StaticHandClassifier
from wigwag.skeletons import MP_HAND21
from wigwag.types import Skeleton

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
HANDS_CSV = DATA / "hand_landmarks" / "openpose_hand27" / "HandPose_Dataset.csv"
TRAIN_ROWS = 5_000
TRAIN_REPEATS = 3
REPEATS = 5
CALLS = 2_000
IMAGE_SIZE = (640, 480)
HAND_PIXELS = 200.0  # about the size of a hand at arm's length in a 640x480 frame
TRAIN_TARGET_S = 10.0
RECOGNIZE_TARGET_US = 100.0

console = Console()


def training_subset(data: LandmarkDataset) -> np.ndarray:
    """TRAIN_ROWS rows evenly spread over the file.

    The file is grouped by class, so "every other row until 5,000" would stop short of the
    last classes (it leaves out two of the 27 and keeps 13 rows of a third).
    """
    rows: np.ndarray = np.unique(np.linspace(0, len(data.points) - 1, TRAIN_ROWS).round().astype(int))
    return rows


def live_skeleton(points: np.ndarray, handedness: str) -> Skeleton:
    """One dataset hand (21, 2) as a tracker would give it: x, y in 0..1 of a 640x480 image."""
    centred = points - np.nanmean(points, axis=0)
    pixels = np.array(IMAGE_SIZE, dtype=float) / 2 + centred / np.ptp(centred[:, 1]) * HAND_PIXELS
    normalised = np.column_stack([pixels / np.array(IMAGE_SIZE, dtype=float), np.zeros(len(MP_HAND21))])
    return Skeleton(
        layout=MP_HAND21,
        points=normalised,
        scores=np.ones(len(MP_HAND21)),
        handedness=handedness,
        image_size=IMAGE_SIZE,
    )


def per_call_us(run: Callable[[], object]) -> float:
    """Median over REPEATS of the mean time of one call in a batch of CALLS, in µs."""
    run()  # warm caches and lazy imports outside the timing
    return statistics.median(timeit.repeat(run, number=CALLS, repeat=REPEATS)) / CALLS * 1e6


def bench_training(data: LandmarkDataset) -> tuple[StaticHandClassifier, dict[str, Any]]:
    rows = training_subset(data)
    assert data.handedness is not None  # the pose-kit format always records it
    points, labels, sides = data.points[rows], data.labels[rows], data.handedness[rows]
    models: list[StaticHandClassifier] = []

    def fit() -> None:
        models.append(StaticHandClassifier().fit(points, labels, sides))

    seconds = timeit.repeat(fit, number=1, repeat=TRAIN_REPEATS)
    model = models[0]
    rest = np.setdiff1d(np.arange(len(data.points)), rows)
    return model, {
        "rows": len(rows),
        "classes": len(model.classes_),
        "fit_s": statistics.median(seconds),
        "fit_s_all": seconds,
        "n_iter": model.n_iter_,
        "fewest_per_class": int(np.unique(labels, return_counts=True)[1].min()),
        "n_models": len(model.coefs_),
        # Neighbouring frames of the training rows: optimistic, a sanity check only.
        "accuracy_other_rows": model.score(data.points[rest], data.labels[rest], data.handedness[rest]),
    }


def bench_latency(model: StaticHandClassifier, data: LandmarkDataset) -> dict[str, float]:
    assert data.handedness is not None
    complete = np.flatnonzero(~np.isnan(data.points).any(axis=(1, 2)))
    row = int(complete[len(complete) // 2])
    skeleton = live_skeleton(data.points[row], str(data.handedness[row]))
    static = HandGestureRecognizer(model, describe=False)
    described = HandGestureRecognizer(model, describe=True)
    codes = FingerCodeRecognizer.load(resolve_config("finger_codes", "seed002"))
    finger = HandGestureRecognizer(codes, describe=False)
    points = canonical_hand_points(skeleton)
    stacked = points[None]
    features = feature_vector(stacked, model.features, mirror_left=model.mirror_left)
    raw = hand_points(skeleton)
    return {
        "recognize_us": per_call_us(lambda: static.recognize([skeleton], skeleton, 0.0)),
        "recognize_described_us": per_call_us(lambda: described.recognize([skeleton], skeleton, 0.0)),
        "canonical_points_us": per_call_us(lambda: canonical_hand_points(skeleton)),
        "finger_code_label_us": per_call_us(lambda: finger_code(finger_states_from_angles(points))),
        "predict_proba_us": per_call_us(lambda: model.predict_proba(stacked)),
        "decision_us": per_call_us(lambda: model.decision(stacked)),
        "points_and_decision_us": per_call_us(lambda: model.decision(canonical_hand_points(skeleton)[None])),
        "features_us": per_call_us(
            lambda: feature_vector(stacked, model.features, mirror_left=model.mirror_left)
        ),
        "mlp_forward_us": per_call_us(lambda: model._proba_from_features(features)),
        "finger_codes_recognize_us": per_call_us(lambda: finger.recognize([skeleton], skeleton, 0.0)),
        "finger_codes_classify_points_us": per_call_us(lambda: codes.classify_points(raw, "right")),
    }


def bench_batch(model: StaticHandClassifier, data: LandmarkDataset) -> dict[str, float]:
    assert data.handedness is not None
    sides = data.handedness.tolist()
    seconds = statistics.median(
        timeit.repeat(lambda: model.predict(data.points, sides), number=1, repeat=REPEATS)
    )
    return {"rows": len(data.points), "predict_s": seconds, "hands_per_s": len(data.points) / seconds}


def verdict(ok: bool) -> str:
    return "[green]PASS[/green]" if ok else "[red]FAIL[/red]"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, default=None, help="Write every figure to this file.")
    parser.add_argument("--quick", action="store_true", help="one fit, one repeat: does it run? no target")
    args = parser.parse_args()
    global TRAIN_REPEATS, REPEATS
    if args.quick:
        TRAIN_REPEATS, REPEATS = 1, 1
    if not HANDS_CSV.exists():
        console.print(f"skipped: {HANDS_CSV} absent", highlight=False)
        return 0

    data = read_landmark_dataset(HANDS_CSV)
    model, training = bench_training(data)
    latency = bench_latency(model, data)
    batch = bench_batch(model, data)
    train_ok = training["fit_s"] < TRAIN_TARGET_S
    latency_ok = latency["recognize_us"] < RECOGNIZE_TARGET_US

    title = f"default StaticHandClassifier on {training['rows']:,} rows (median of {TRAIN_REPEATS})"
    table = Table(title=title)
    table.add_column("")
    table.add_column("value", justify="right")
    table.add_column("target", justify="right")
    table.add_row("fit, s", f"{training['fit_s']:.2f}", f"< {TRAIN_TARGET_S:g} {verdict(train_ok)}")
    table.add_row("  each fit, s", ", ".join(f"{s:.2f}" for s in training["fit_s_all"]), "")
    table.add_row("classes / ensemble members", f"{training['classes']} / {training['n_models']}", "")
    table.add_row("rows per class, fewest", str(training["fewest_per_class"]), "")
    table.add_row("most MLP iterations", str(training["n_iter"]), "")
    accuracy = f"{training['accuracy_other_rows']:.3f}"
    table.add_row("accuracy on the other rows (neighbouring frames)", accuracy, "")
    console.print(table)

    full = latency["recognize_us"]
    table = Table(title=f"per hand, µs (median of {REPEATS} x {CALLS:,} calls)")
    table.add_column("")
    table.add_column("µs", justify="right")
    table.add_column("of recognize", justify="right")
    labels = {
        "recognize_us": "HandGestureRecognizer(model).recognize, headless",
        "recognize_described_us": "  the same with the overlay's code and top classes",
        "canonical_points_us": "  canonical_hand_points",
        "finger_code_label_us": "  finger_code(finger_states_from_angles) (overlay code)",
        "predict_proba_us": "  predict_proba(points[None])",
        "decision_us": "  decision(points[None])",
        "points_and_decision_us": "canonical_hand_points + decision",
        "features_us": "  of which feature_vector('shape')",
        "mlp_forward_us": f"  of which scaling + {training['n_models']} MLP forward passes",
        "finger_codes_recognize_us": "HandGestureRecognizer(finger codes seed002).recognize, headless",
        "finger_codes_classify_points_us": "  FingerCodeRecognizer.classify_points",
    }
    for key, label in labels.items():
        table.add_row(label, f"{latency[key]:,.1f}", f"{latency[key] / full:.0%}")
    console.print(table)
    console.print(
        f"predict on all {batch['rows']:,} rows: {batch['predict_s'] * 1e3:,.1f} ms, "
        f"{batch['hands_per_s']:,.0f} hands/s ({1e6 / batch['hands_per_s']:.2f} µs per hand, "
        f"{full * batch['hands_per_s'] / 1e6:,.0f}x cheaper than one at a time)",
        highlight=False,
    )
    console.print(f"training under {TRAIN_TARGET_S:g} s: {verdict(train_ok)}")
    console.print(f"classifying a hand under {RECOGNIZE_TARGET_US:g} µs: {verdict(latency_ok)}")
    if args.json is not None:
        results = {"training": training, "latency_us": latency, "batch": batch}
        args.json.write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
    return 0 if args.quick or (train_ok and latency_ok) else 1


if __name__ == "__main__":
    sys.exit(main())
