"""Static hand gestures on real data: datasets (blocked split), the open set, and MediaPipe
Hands end to end on photos and videos recorded by others.

    .venv/bin/python benchmarks/eval_hands.py [--json out.json]

Every figure of the README's hand section comes from here; tests/learn/test_realdata_hands.py
asserts the same numbers against their targets.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from wigwag.estimators import MediaPipeHands
from wigwag.learn.datasets import read_landmark_dataset
from wigwag.learn.training import TrainResult, evaluate_model, split_rows, train_model
from wigwag.recognizers.hands import HandGestureRecognizer
from wigwag.recognizers.static_hand import StaticHandClassifier
from wigwag.sources import open_source
from wigwag.types import NOTHING

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
HANDS = DATA / "hand_landmarks"
MEDIA = DATA / "media"
DATASETS = {
    "kazuhito": HANDS / "kazuhito" / "keypoint.csv",
    "asl_letters": HANDS / "asl_jjocram" / "static" / "keypoint.csv",
    "openpose_hand27": HANDS / "openpose_hand27" / "HandPose_Dataset.csv",
}
#: Classes of openpose_hand27 kept out of training to measure false accepts of unseen poses.
UNSEEN = ("Help", "Water", "Vulcan_Salute", "7")
#: HaGRID photo class <- openpose_hand27 classes with the same hand shape; the rest is "none".
HAGRID_FROM_HAND27 = {"four": ("4",), "call": ("Phone", "Shaka"), "rock": ("Horns", "Metal")}


def dataset_scores(name: str, *, trained: TrainResult | None = None) -> dict[str, Any]:
    """Blocked-split accuracy of the default model, its top-1 accuracy, and a 1-NN baseline.

    ``trained`` is ``train_model(read_landmark_dataset(DATASETS[name]), split="blocked")``
    when the caller has it already (the tests train Kazuhito's once per worker)."""
    data = read_landmark_dataset(DATASETS[name])
    result = train_model(data, split="blocked") if trained is None else trained
    baseline = train_model(data, split="blocked", recognizer="knn", features=["takahashi"], threshold=0.0)
    assert result.evaluation is not None and result.top1 is not None and baseline.top1 is not None
    return {
        "rows": len(data.labels),
        "classes": len(set(data.labels.tolist())),
        "accuracy": result.evaluation.accuracy,
        "top1_accuracy": result.top1.accuracy,
        "baseline_1nn_accuracy": baseline.top1.accuracy,
        "fit_seconds": result.fit_seconds,
    }


def unseen_classes() -> dict[str, Any]:
    """Train openpose_hand27 without UNSEEN; score its test rows, unseen classes included."""
    data = read_landmark_dataset(DATASETS["openpose_hand27"])
    train, test = split_rows(data, "blocked")
    seen = train[~np.isin(data.labels[train], UNSEEN)]
    sides = None if data.handedness is None else data.handedness[seen]
    model = StaticHandClassifier().fit(data.points[seen], data.labels[seen], sides)
    evaluation = evaluate_model(model, data, rows=test)
    return {
        "unseen": list(UNSEEN),
        "accuracy": evaluation.accuracy,
        "false_accept_rate": evaluation.false_accept_rate,
        "unseen_rows": evaluation.open_set_rows,
    }


def hagrid_model() -> StaticHandClassifier:
    """A model of call / four / rock / none, trained on OpenPose hands (another source)."""
    data = read_landmark_dataset(DATASETS["openpose_hand27"])
    target = {source: photo for photo, sources in HAGRID_FROM_HAND27.items() for source in sources}
    labels = np.array([target.get(label, "none") for label in data.labels.tolist()], dtype=object)
    return StaticHandClassifier().fit(data.points, labels, data.handedness)


def hagrid_photos(model: StaticHandClassifier) -> dict[str, Any]:
    """Every photo through MediaPipe Hands; a photo's answer is its most confident hand."""
    recognizer = HandGestureRecognizer(model)
    estimator = MediaPipeHands(static_image_mode=True)
    answers: dict[str, list[str]] = {}
    for folder in sorted((MEDIA / "hagrid_photos").iterdir()):
        with open_source(str(folder)) as frames:
            for frame in frames:
                gestures = recognizer.recognize(estimator.estimate(frame), None, frame.t)
                best = max(gestures, key=lambda g: g.score, default=None)
                answers.setdefault(folder.name, []).append(best.name if best else "no hand")
    estimator.close()
    gestures = [name for name in answers if name != "none"]
    correct = sum(a == name for name in gestures for a in answers[name])
    total = sum(len(answers[name]) for name in gestures)
    none_answers = answers.get("none", [])
    return {
        "per_class": {name: dict(Counter(a)) for name, a in answers.items()},
        "accuracy_on_gestures": correct / total,
        "none_photos": len(none_answers),
        "none_false_accepts": sum(a not in (NOTHING, "no hand") for a in none_answers),
    }


def video_rate(video: Path, spec: str | Path | HandGestureRecognizer, expected: str) -> dict[str, Any]:
    """Share of frames with a hand in which ``expected`` is the answer of the best hand."""
    (rate,) = video_rates(video, [(spec, expected)])
    return rate


def video_rates(
    video: Path, asked: Sequence[tuple[str | Path | HandGestureRecognizer, str]]
) -> list[dict[str, Any]]:
    """:func:`video_rate` of each (recognizer, expected answer) in ``asked``, on one pass of
    MediaPipe Hands over the video: each recognizer gets the hands of every frame, as it
    would on a pass of its own."""
    recognizers = [
        HandGestureRecognizer.from_spec(spec) if not isinstance(spec, HandGestureRecognizer) else spec
        for spec, _ in asked
    ]
    estimator = MediaPipeHands()
    frames_total = 0
    hand_frames, hits = [0] * len(asked), [0] * len(asked)
    answers: list[Counter[str]] = [Counter() for _ in asked]
    with open_source(str(video)) as frames:
        for frame in frames:
            frames_total += 1
            hands = estimator.estimate(frame)
            for k, (recognizer, (_, expected)) in enumerate(zip(recognizers, asked, strict=True)):
                gestures = recognizer.recognize(hands, None, frame.t)
                if not gestures:
                    continue
                hand_frames[k] += 1
                best = max(gestures, key=lambda g: g.score)
                answers[k][best.name] += 1
                hits[k] += best.name == expected
    estimator.close()
    return [
        {"frames": frames_total, "hand_frames": hand_frames[k], "expected": expected,
         "rate": hits[k] / hand_frames[k] if hand_frames[k] else 0.0, "answers": dict(answers[k])}
        for k, (_, expected) in enumerate(asked)
    ]  # fmt: skip


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="also write the figures here")
    args = parser.parse_args()
    if not HANDS.is_dir():
        print(f"skipped: {HANDS} absent (the shared data folder sits beside the repository)")
        return 0
    report: dict[str, Any] = {name: dataset_scores(name) for name in DATASETS}
    report["unseen_classes"] = unseen_classes()
    started = time.perf_counter()
    report["hagrid"] = hagrid_photos(hagrid_model())
    kazuhito = train_model(read_landmark_dataset(DATASETS["kazuhito"]), split="all").model
    videos = MEDIA / "videos"
    report["thumbs_up_video"] = video_rate(videos / "thumbs_up.mp4", "seed002", "ok_go")
    report["open_hand_video_codes"] = video_rate(videos / "open_hand.mp4", "seed002", "stop")
    report["open_hand_video_kazuhito"] = video_rate(
        videos / "open_hand.mp4", HandGestureRecognizer(kazuhito), "Open"
    )
    report["media_seconds"] = time.perf_counter() - started
    print(json.dumps(report, indent=2))
    if args.json:
        args.json.write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
