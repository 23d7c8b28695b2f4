"""Static hand gestures on real data, and MediaPipe Hands end to end (figures in the README)."""

from __future__ import annotations

from typing import Any

import pytest

from benchmarks import eval_hands
from tests.conftest import SHARED_DATA
from wigwag.learn.datasets import read_landmark_dataset
from wigwag.learn.training import TrainResult, train_model
from wigwag.recognizers.hands import HandGestureRecognizer

pytestmark = pytest.mark.realdata

if not (SHARED_DATA / "hand_landmarks").is_dir():
    pytest.skip(f"real data not found at {SHARED_DATA} (tests read ../shared/data)", allow_module_level=True)


@pytest.fixture(scope="module")
def scores(kazuhito_blocked: TrainResult) -> dict[str, dict[str, Any]]:
    # Kazuhito's blocked-split model is the one tests/conftest.py trains once per worker.
    shared = {"kazuhito": kazuhito_blocked}
    return {name: eval_hands.dataset_scores(name, trained=shared.get(name)) for name in eval_hands.DATASETS}


def test_kazuhito_blocked_split_beats_the_nearest_neighbour_baseline(
    scores: dict[str, dict[str, Any]],
) -> None:
    kazuhito = scores["kazuhito"]
    print(kazuhito)
    assert kazuhito["top1_accuracy"] >= 0.95
    assert kazuhito["accuracy"] >= 0.94  # with the open-set threshold, unsure rows say nothing
    assert kazuhito["baseline_1nn_accuracy"] == pytest.approx(0.89, abs=0.02)
    assert kazuhito["top1_accuracy"] > kazuhito["baseline_1nn_accuracy"] + 0.04


def test_asl_letters_blocked_split(scores: dict[str, dict[str, Any]]) -> None:
    assert scores["asl_letters"]["accuracy"] >= 0.98


def test_openpose_hand27_blocked_split(scores: dict[str, dict[str, Any]]) -> None:
    assert scores["openpose_hand27"]["accuracy"] >= 0.95


def test_training_on_five_thousand_samples_takes_seconds(scores: dict[str, dict[str, Any]]) -> None:
    # A sanity bound, not the benchmark (benchmarks/bench_hands.py measures it).
    assert scores["kazuhito"]["fit_seconds"] < 30


def test_gestures_left_out_of_training_are_reported_as_false_accepts() -> None:
    result = eval_hands.unseen_classes()
    print(result)
    assert result["unseen_rows"] > 300
    assert result["false_accept_rate"] is not None and 0.0 <= result["false_accept_rate"] <= 1.0


def test_hagrid_photos_through_mediapipe_hands_with_a_model_from_openpose_hands() -> None:
    result = eval_hands.hagrid_photos(eval_hands.hagrid_model())
    print(result)
    assert result["accuracy_on_gestures"] >= 0.8
    assert result["none_false_accepts"] <= 2
    for name in ("call", "four", "rock"):
        answers = result["per_class"][name]
        assert answers.get(name, 0) >= sum(answers.values()) - 3, name


def test_the_thumbs_up_video_is_a_thumbs_up_in_most_frames_with_a_hand() -> None:
    result = eval_hands.video_rate(SHARED_DATA / "media" / "videos" / "thumbs_up.mp4", "seed002", "ok_go")
    assert result["hand_frames"] > 150
    assert result["rate"] >= 0.75


def test_the_open_hand_video_is_an_open_hand_by_finger_code_and_by_a_trained_model() -> None:
    video = SHARED_DATA / "media" / "videos" / "open_hand.mp4"
    kazuhito = train_model(read_landmark_dataset(eval_hands.DATASETS["kazuhito"]), split="all").model
    # One pass of MediaPipe Hands for both (eval_hands.main runs one each: the same hands).
    codes, trained = eval_hands.video_rates(
        video, [("seed002", "stop"), (HandGestureRecognizer(kazuhito), "Open")]
    )
    assert codes["rate"] >= 0.75
    assert trained["rate"] >= 0.65
