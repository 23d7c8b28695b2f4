"""Learning mode and tools: record → train → eval, and run --hands, as a user calls them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from tests.logcheck import assert_commands_follow_events, read_log
from wigwag.app import load_teleop
from wigwag.cli.evaluate import eval_
from wigwag.cli.record import record
from wigwag.cli.run import run
from wigwag.cli.train import train
from wigwag.learn.datasets import append_takahashi_rows, read_landmark_dataset

KAZUHITO = SHARED_DATA / "hand_landmarks" / "kazuhito" / "keypoint.csv"
VIDEOS = SHARED_DATA / "media" / "videos"


def _needs(path: Path) -> None:
    if not path.exists():
        pytest.skip(f"real data not found at {path}")


@pytest.mark.realdata
def test_train_then_eval_on_the_blocked_split_prints_one_json_object(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _needs(KAZUHITO)
    model = tmp_path / "kazuhito.npz"
    assert train(KAZUHITO, out=model) == 0
    assert "held-out rows (blocked split)" in capsys.readouterr().out
    assert eval_(KAZUHITO, model=model, report=tmp_path / "report", json_output=True) == 0
    result = json.loads(capsys.readouterr().out)
    assert {"accuracy", "per_class", "confusion", "false_accept_rate"} <= set(result)
    # train's default takes the shipped negatives library: 0.898 here (docs/hands.md).
    assert result["accuracy"] > 0.88
    assert set(result["per_class"]) >= {"Open", "Close", "Pointer"}
    assert result["false_accept_rate"] is None  # every test row is a known gesture
    html = (tmp_path / "report" / "report.html").read_text()
    assert "data:image/png;base64," in html and (tmp_path / "report" / "confusion.png").stat().st_size > 5000
    report = json.loads((tmp_path / "report" / "report.json").read_text())
    assert report["meta"]["model"] == str(model) and report["meta"]["split"] == "blocked"
    wrong = report["misclassified"]
    assert wrong and all(e["true"] != e["predicted"] for e in wrong)
    assert all(e["where"].startswith("keypoint.csv:") for e in wrong)
    assert 'alt="hand of row' in html


@pytest.mark.realdata
def test_eval_all_counts_gestures_the_model_does_not_know_as_false_accepts_unless_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _needs(KAZUHITO)
    data = read_landmark_dataset(KAZUHITO)
    known = tmp_path / "known.csv"
    for label in ("Open", "Close"):
        append_takahashi_rows(known, label, data.points[data.labels == label])
    model = tmp_path / "open_close.npz"
    assert train(known, out=model, split="all") == 0
    capsys.readouterr()
    assert eval_(KAZUHITO, model=model, split="all", json_output=True) == 0
    result = json.loads(capsys.readouterr().out)
    pointer_rows = int(np.sum(data.labels == "Pointer"))
    nothing = result["per_class"]["nothing"]
    assert nothing["support"] == pointer_rows
    assert result["false_accept_rate"] == pytest.approx(1.0 - nothing["recall"])
    assert 0.0 < result["false_accept_rate"] <= 1.0


def test_train_refuses_an_unknown_split_with_a_clear_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = tmp_path / "tiny.csv"
    append_takahashi_rows(data, "a", np.random.default_rng(0).normal(size=(8, 42)))
    append_takahashi_rows(data, "b", np.random.default_rng(1).normal(size=(8, 42)))
    assert train(data, out=tmp_path / "m.npz", split="shuffled") == 2
    assert "unknown split 'shuffled'" in capsys.readouterr().err


def test_train_on_one_gesture_is_a_clear_error_saying_to_record_another(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = tmp_path / "one.csv"
    append_takahashi_rows(data, "open", np.random.default_rng(0).normal(size=(12, 42)))
    assert train(data, out=tmp_path / "m.npz", no_negatives=True) == 2
    said = " ".join(capsys.readouterr().err.split())
    assert "at least two gestures" in said and "['open']" in said and "record another gesture" in said
    assert not (tmp_path / "m.npz").exists()


@pytest.mark.realdata
def test_record_adds_a_gesture_to_a_dataset_and_appending_extends_it(tmp_path: Path) -> None:
    video = VIDEOS / "open_hand.mp4"
    _needs(video)
    dataset = tmp_path / "mine.csv"
    assert record(label="open", source=str(video), out=dataset, max_samples=30, every=2) == 0
    assert record(label="thumb", source=str(VIDEOS / "thumbs_up.mp4"), out=dataset, max_samples=20) == 0
    assert record(label="open", source=str(video), out=dataset, max_samples=10) == 0
    data = read_landmark_dataset(dataset)
    assert data.label_names == ["open", "thumb"]
    assert (data.labels == "open").sum() == 40 and (data.labels == "thumb").sum() == 20
    assert (tmp_path / "mine_classifier_label.csv").read_text().split() == ["open", "thumb"]
    assert np.allclose(data.points[:, 0], 0.0)  # Takahashi rows are wrist-relative


@pytest.mark.realdata
def test_run_with_finger_codes_drives_forward_on_a_thumbs_up(tmp_path: Path) -> None:
    video = VIDEOS / "thumbs_up.mp4"
    _needs(video)
    log = tmp_path / "run.jsonl"
    assert run(source=str(video), hands="seed002", robot="sim", log=log, save=tmp_path / "run.mp4") == 0
    lines = read_log(log)
    assert_commands_follow_events(lines, load_teleop(None, gestures="seed002"))
    onsets = [
        line["event"]["name"] for line in lines[:-1] if line["event"] and line["event"]["since"] == line["t"]
    ]
    assert "ok_go" in onsets
    assert any(c["type"] == "velocity" and c["linear"] > 0 for line in lines for c in line["commands"])
    first_hand = next(line for line in lines if line["gestures"])
    assert first_hand["gestures"][0]["recognizer"] == "finger_code"


@pytest.mark.realdata
def test_record_dynamic_writes_point_history_rows_that_train_reads_as_sequences(tmp_path: Path) -> None:
    video = VIDEOS / "open_hand.mp4"
    _needs(video)
    dataset = tmp_path / "history.csv"
    assert record(label="hold", source=str(video), out=dataset, kind="dynamic", max_samples=12) == 0
    assert (
        record(
            label="hold2", source=str(VIDEOS / "thumbs_up.mp4"), out=dataset, kind="dynamic", max_samples=12
        )
        == 0
    )
    from wigwag.learn.sequences import read_sequence_dataset

    data = read_sequence_dataset(dataset)
    assert data.lengths.tolist() == [16] * 24 and data.X.shape[1] == 2
    assert np.allclose(data.X[0], 0.0)  # each history is relative to its first point
    assert train(dataset, out=tmp_path / "m.npz", recognizer="dtw") == 0
