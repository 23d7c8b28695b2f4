"""Spotting dynamic gestures in a stream, and the sequence side of the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from wigwag.cli import eval_, spot, train
from wigwag.learn.sequences import SequenceDataset
from wigwag.recognizers.sequence import create_sequence_recognizer
from wigwag.recognizers.spotting import Detection, GestureSpotter, match_detections

from .conftest import SHARED_DATA


def _gesture(kind: str, rng: np.random.Generator, length: int = 40) -> np.ndarray:
    t = np.linspace(0.0, 1.0, length)
    path = {"circle": np.stack([np.cos(2 * np.pi * t), np.sin(2 * np.pi * t)], 1),
            "swipe": np.stack([3 * t, 0 * t], 1),
            "zigzag": np.stack([t, np.abs(((4 * t) % 2) - 1)], 1)}[kind]  # fmt: skip
    return path + rng.normal(0, 0.02, path.shape)


def _still(rng: np.random.Generator, length: int) -> np.ndarray:
    return np.zeros((length, 2)) + rng.normal(0, 0.005, (length, 2))


def _model(rng: np.random.Generator):  # type: ignore[no-untyped-def]
    sequences, labels = [], []
    for kind in ("circle", "swipe", "zigzag"):
        for _ in range(20):
            sequences.append(_gesture(kind, rng, int(rng.integers(30, 50))))
            labels.append(kind)
    for _ in range(30):
        sequences.append(_still(rng, int(rng.integers(24, 48))))
        labels.append("static")
    data = SequenceDataset.from_sequences(sequences, labels)
    model = create_sequence_recognizer("mlp", rescale=False)
    return model.fit(data.X, data.labels.tolist(), data.lengths.tolist())


def test_a_stream_with_pauses_gives_each_gesture_once_in_order_and_nothing_in_the_pauses() -> None:
    rng = np.random.default_rng(0)
    model = _model(rng)
    order = ["swipe", "circle", "zigzag", "circle"]
    parts, truth, at = [_still(rng, 40)], [], 40
    for kind in order:
        gesture = _gesture(kind, rng)
        parts += [gesture, _still(rng, 40) + gesture[-1]]
        truth.append((kind, at, at + len(gesture) - 1))
        at += len(gesture) + 40
    detections = GestureSpotter(model).spot(np.concatenate(parts))
    assert [d.name for d in detections] == order
    assert match_detections(detections, truth)["correct"] == len(order)


def test_stillness_alone_fires_nothing() -> None:
    rng = np.random.default_rng(1)
    assert GestureSpotter(_model(rng)).spot(_still(rng, 300)) == []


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


def test_spot_lists_the_gestures_of_a_recording_as_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rng = np.random.default_rng(2)
    model = _model(rng)
    path = model.save(tmp_path / "spotter.npz")
    frames = np.concatenate([_still(rng, 40), _gesture("swipe", rng), _still(rng, 40) + 3.0])
    recording = tmp_path / "recording.csv"
    np.savetxt(recording, frames, delimiter=",", header="x,y", comments="")
    assert spot(recording, model=path, json_output=True) == 0
    found = json.loads(capsys.readouterr().out)
    assert [d["name"] for d in found] == ["swipe"]
    assert 20 <= found[0]["start"] <= 60 and found[0]["end"] > found[0]["start"]


def test_spot_refuses_a_recording_that_is_not_numbers(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y\n1,2\nthree,4\n")
    model = _model(np.random.default_rng(3)).save(tmp_path / "m.npz")
    assert spot(bad, model=model) == 2
    assert "bad.csv" in capsys.readouterr().err
