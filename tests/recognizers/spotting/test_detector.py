"""Spotting dynamic gestures in a stream, and the sequence side of the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from wigwag.cli.evaluate import eval_, spot
from wigwag.cli.train import train
from wigwag.learn.sequences import SequenceDataset
from wigwag.learn.spotting.detector import pause_stream, spotting_windows
from wigwag.recognizers.sequence import create_sequence_recognizer
from wigwag.recognizers.spotting.detector import (
    Detection,
    GestureSpotter,
    match_detections,
    match_detections_shrec2022,
)


def _gesture(kind: str, rng: np.random.Generator, length: int = 40) -> np.ndarray:
    t = np.linspace(0.0, 1.0, length)
    path = {"circle": np.stack([np.cos(2 * np.pi * t), np.sin(2 * np.pi * t)], 1),
            "swipe": np.stack([3 * t, 0 * t], 1),
            "zigzag": np.stack([t, np.abs(((4 * t) % 2) - 1)], 1)}[kind]  # fmt: skip
    return path + rng.normal(0, 0.02, path.shape)


def _still(rng: np.random.Generator, length: int) -> np.ndarray:
    return np.zeros((length, 2)) + rng.normal(0, 0.005, (length, 2))


def _models(rng: np.random.Generator):  # type: ignore[no-untyped-def]
    """A detector trained as the spotter uses it: on windows cut from streams with pauses."""
    sequences, labels = [], []
    for kind in ("circle", "swipe", "zigzag"):
        for _ in range(20):
            sequences.append(_gesture(kind, rng, int(rng.integers(30, 50))))
            labels.append(kind)
    order = rng.permutation(len(sequences))
    stream, truth = pause_stream(
        [sequences[i] for i in order], [labels[i] for i in order], pause=(20, 60), jitter=0.005, rng=rng
    )
    windows = spotting_windows(stream, truth, window=16)
    detector = create_sequence_recognizer("mlp", rescale=False)
    detector.fit(windows.X, windows.labels.tolist(), windows.lengths.tolist())
    whole = SequenceDataset.from_sequences(sequences, labels)
    labeller = create_sequence_recognizer("dtw")
    labeller.fit(whole.X, whole.labels.tolist(), whole.lengths.tolist())
    return detector, labeller


@pytest.mark.slow
def test_a_stream_with_pauses_gives_each_gesture_once_in_order_and_nothing_in_the_pauses() -> None:
    rng = np.random.default_rng(0)
    detector, labeller = _models(rng)
    order = ["swipe", "circle", "zigzag", "circle"]
    stream, truth = pause_stream([_gesture(kind, rng) for kind in order], order, pause=(40, 40),
                                 jitter=0.005, rng=rng)  # fmt: skip
    detections = GestureSpotter(detector, labeller=labeller).spot(stream)
    assert [d.name for d in detections] == order
    assert match_detections(detections, truth)["correct"] == len(order)
    # Trimmed to the motion, performances start nearer the truth than their first windows do.
    untrimmed = GestureSpotter(detector, labeller=labeller, still_factor=0).spot(stream)

    def start_error(found: list[Detection]) -> float:
        return float(np.mean([abs(d.start - t[1]) for d, t in zip(found, truth, strict=True)]))

    assert start_error(detections) < start_error(untrimmed) / 2


def test_spotting_windows_are_labelled_by_the_gesture_they_mostly_hold() -> None:
    stream = np.zeros((40, 1))
    data = spotting_windows(stream, [("swipe", 10, 19)], window=8, step=1)
    labels = data.labels.tolist()
    # Windows end at frames 7..39: all-still before 10, mostly swipe once 4 of 8 frames are.
    assert labels[0] == "static"
    assert labels[labels.index("swipe") - 1] == "static" or "swipe" in labels
    ends = list(range(7, 40))
    kept = [e for e in ends if not (0 < len(set(range(e - 7, e + 1)) & set(range(10, 20))) < 4)]
    assert len(labels) == len(kept)
    assert labels[-1] == "static"


@pytest.mark.slow
def test_stillness_alone_fires_nothing() -> None:
    rng = np.random.default_rng(1)
    detector, labeller = _models(rng)
    assert GestureSpotter(detector, labeller=labeller).spot(_still(rng, 300)) == []


def test_match_detections_follows_the_sfinge3d_rule() -> None:
    truth = [("swipe", 100, 140)]
    early = [Detection("swipe", 81, 130, 0.9)]  # 19 frames early: still counts
    too_early = [Detection("swipe", 79, 130, 0.9)]
    wrong = [Detection("circle", 100, 140, 0.9)]
    assert match_detections(early, truth)["correct"] == 1
    assert match_detections(too_early, truth)["correct"] == 0
    assert match_detections(wrong, truth)["correct"] == 0
    twice = match_detections(early + early, truth)
    assert twice["correct"] == 1 and twice["precision"] == 0.5


@pytest.mark.realdata
def test_train_on_a_ts_file_and_eval_a_separate_test_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = SHARED_DATA / "sequences" / "ucr" / "GunPoint"
    if not folder.exists():
        pytest.skip(f"real data not found at {folder}")
    model = tmp_path / "gunpoint.npz"
    assert train(folder / "GunPoint_TRAIN.ts", out=model, recognizer="dtw", split="all") == 0
    capsys.readouterr()
    assert eval_(folder / "GunPoint_TEST.ts", model=model, split="all", json_output=True) == 0
    result = json.loads(capsys.readouterr().out)
    assert {"accuracy", "per_class", "confusion", "false_accept_rate"} <= set(result)
    assert round((1 - result["accuracy"]) * 150) <= 14


@pytest.mark.slow
def test_spot_lists_the_gestures_of_a_recording_as_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rng = np.random.default_rng(2)
    detector, labeller = _models(rng)
    path = detector.save(tmp_path / "spotter.npz")
    names = labeller.save(tmp_path / "labeller.npz")
    frames = np.concatenate([_still(rng, 40), _gesture("swipe", rng), _still(rng, 40) + 3.0])
    recording = tmp_path / "recording.csv"
    np.savetxt(recording, frames, delimiter=",", header="x,y", comments="")
    assert spot(recording, model=path, labeller=names, json_output=True) == 0
    found = json.loads(capsys.readouterr().out)
    assert [d["name"] for d in found] == ["swipe"]
    assert 20 <= found[0]["start"] <= 60 and found[0]["end"] > found[0]["start"]


@pytest.mark.slow
def test_spot_refuses_a_recording_that_is_not_numbers(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y\n1,2\nthree,4\n")
    model = _models(np.random.default_rng(3))[0].save(tmp_path / "m.npz")
    assert spot(bad, model=model) == 2
    assert "bad.csv" in capsys.readouterr().err


@pytest.mark.slow
def test_spot_refuses_a_recording_with_other_features_than_the_model_naming_both(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rng = np.random.default_rng(4)
    model = _models(rng)[0].save(tmp_path / "m.npz")  # trained on 2 values per frame
    recording = tmp_path / "five.csv"
    np.savetxt(recording, rng.normal(size=(60, 5)), delimiter=",")
    assert spot(recording, model=model) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "five.csv: 5 values per frame" in err and "m.npz was trained on 2" in err


@pytest.mark.slow
def test_train_with_a_spotting_window_gives_a_detector_the_spotter_can_use(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rng = np.random.default_rng(4)
    kinds = ("circle", "swipe", "zigzag")
    rows = [f"{i}," + ",".join(f"{v:.5f}" for v in _gesture(kind, rng, 16).ravel())
            for i, kind in enumerate(kinds) for _ in range(30)]  # fmt: skip
    data = tmp_path / "point_history.csv"
    data.write_text("\n".join(rows) + "\n")
    labels = tmp_path / "point_history_classifier_label.csv"
    labels.write_text("\n".join(kinds) + "\n")
    detector = tmp_path / "detector.npz"
    code = train(data, out=detector, labels=labels, recognizer="mlp", spotting_window=8, json_summary=True)
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert "static" in summary["classes"] and summary["accuracy"] > 0.8


def test_a_detection_cut_short_passes_the_sfinge3d_rule_and_fails_the_shrec2022_rule() -> None:
    truth = [("swipe", 100, 139)]  # 40 frames
    cut_short = [Detection("swipe", 100, 118, 0.9)]  # 19 frames: under half of it
    assert match_detections(cut_short, truth)["correct"] == 1
    assert match_detections_shrec2022(cut_short, truth)["correct"] == 0
    half = [Detection("swipe", 100, 119, 0.9)]  # exactly half: counts
    assert match_detections_shrec2022(half, truth)["correct"] == 1


def test_a_detection_running_long_fails_the_shrec2022_rule() -> None:
    truth = [("swipe", 100, 139)]  # 40 frames
    twice = [Detection("swipe", 90, 169, 0.9)]  # 80 frames, covers it all: at the limit
    too_long = [Detection("swipe", 90, 170, 0.9)]  # 81 frames
    assert match_detections_shrec2022(twice, truth)["correct"] == 1
    assert match_detections(too_long, truth)["correct"] == 1
    assert match_detections_shrec2022(too_long, truth)["correct"] == 0


def test_a_detection_starting_late_in_the_gesture_fails_the_shrec2022_rule_only() -> None:
    """The SFINGE3D rule takes any start up to the gesture's end; SHREC 2022 wants half covered."""
    truth = [("swipe", 100, 139)]
    late = [Detection("swipe", 125, 160, 0.9)]
    assert match_detections(late, truth)["correct"] == 1
    assert match_detections_shrec2022(late, truth)["correct"] == 0


def test_the_shrec2022_rule_wants_the_label_and_matches_each_gesture_once() -> None:
    truth = [("swipe", 100, 139)]
    wrong = [Detection("circle", 100, 139, 0.9)]
    assert match_detections_shrec2022(wrong, truth)["correct"] == 0
    twice = match_detections_shrec2022([Detection("swipe", 100, 139, 0.9)] * 2, truth)
    assert twice["correct"] == 1 and twice["precision"] == 0.5


def test_a_detection_starting_over_20_frames_early_passes_the_shrec2022_rule_only() -> None:
    truth = [("swipe", 100, 139)]
    early = [Detection("swipe", 70, 139, 0.9)]  # 30 frames early, 70 long, covers it all
    assert match_detections(early, truth)["correct"] == 0
    assert match_detections_shrec2022(early, truth)["correct"] == 1
