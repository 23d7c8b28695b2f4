"""Training from photo folders (photos/<label>/*.jpg): the walk, the counts, the keypoints
they give, the layout errors, and ``wigwag train photos/`` on real HaGRID photos."""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path

import cv2
import numpy as np
import pytest

import wigwag.learn.photos as photos_module
from tests.conftest import SHARED_DATA
from tests.recognizers.test_finger_code import synthetic_hand
from wigwag.cli.train import train
from wigwag.errors import SourceError
from wigwag.learn.datasets import read_landmark_dataset
from wigwag.learn.photos import is_photo_folder, read_photo_dataset
from wigwag.learn.training import evaluate_model
from wigwag.progress import RecordingReporter, reporting
from wigwag.recognizers.static_hand import StaticHandClassifier
from wigwag.skeletons import MP_HAND21
from wigwag.types import Frame, Skeleton

HAGRID = SHARED_DATA / "media" / "hagrid_photos"
#: What a test photo's first pixel says its fake hand is (0: no hand).
SHAPES = {1: "11111", 2: "00000"}


class FakeHands:
    """Stands in for MediaPipe: the first pixel of a photo picks the hand it "finds"."""

    def __init__(self, **_: object) -> None:
        self.rng = np.random.default_rng(0)
        self.closed = False

    def estimate(self, frame: Frame) -> list[Skeleton]:
        assert frame.image is not None
        code = SHAPES.get(int(frame.image[0, 0, 0]))
        if code is None:
            return []
        xy = 0.5 + 0.1 * synthetic_hand(code) + self.rng.normal(0.0, 0.003, (21, 2))
        points = np.column_stack([xy, np.zeros(21)])
        small = np.column_stack([0.5 + 0.3 * (xy - 0.5), np.zeros(21)])  # a second, smaller hand
        return [
            Skeleton(MP_HAND21, small, np.ones(21), handedness="right"),
            Skeleton(MP_HAND21, points, np.ones(21), handedness="right"),
        ]

    def close(self) -> None:
        self.closed = True


def _photo(path: Path, value: int) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    image = np.full((40, 40, 3), 128, dtype=np.uint8)
    image[0, 0] = value
    assert cv2.imwrite(str(path.with_suffix(".png")), image)
    if path.suffix.lower() != ".png":
        path.with_suffix(".png").rename(path)  # a PNG under another suffix: OpenCV reads its bytes
    return path


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    root = tmp_path / "photos"
    for i in range(12):
        _photo(root / "open" / f"{i:02d}.png", 1)
        _photo(root / "fist" / f"{i:02d}.PNG", 2)
    _photo(root / "fist" / "blank.png", 0)
    (root / "fist" / "broken.jpg").write_bytes(b"not a jpeg at all")
    _photo(root / "open" / ".hidden.png", 2)  # hidden: never read
    (root / "open" / "notes.txt").write_text("not a photo")
    (root / ".cache").mkdir()
    _photo(root / ".cache" / "x.png", 1)
    (root / "empty").mkdir()
    return root


def test_every_photo_of_each_label_folder_is_read_in_order_and_counted(
    folder: Path, caplog: pytest.LogCaptureFixture
) -> None:
    progress = RecordingReporter()
    estimator = FakeHands()
    with caplog.at_level(logging.WARNING), reporting(progress):
        result = read_photo_dataset(folder, estimator=estimator)
    assert result.dataset.label_names == ["fist", "open"]
    assert result.photos == {"fist": 14, "open": 12}
    assert result.hands == {"fist": 12, "open": 12}
    assert result.no_hand == [folder / "fist" / "blank.png"]
    assert [p for p, _ in result.unreadable] == [folder / "fist" / "broken.jpg"]
    assert progress.totals["photos"] == [26] and progress.completed["photos"] == 26
    assert not progress.open_tasks
    assert "empty" in caplog.text and "broken.jpg" in caplog.text
    assert not estimator.closed  # the caller's estimator is the caller's to close
    summary = result.summary()
    assert summary["no_hand"] == 1 and summary["unreadable"] == 1
    assert summary["no_hand_first"] == [str(folder / "fist" / "blank.png")]


def test_a_photo_gives_the_keypoints_record_writes_for_its_largest_hand(folder: Path) -> None:
    result = read_photo_dataset(folder, estimator=FakeHands())
    points = result.dataset.points
    assert points.shape == (24, 21, 2) and result.dataset.handedness is None
    assert np.allclose(points[:, 0], 0.0)  # wrist-relative
    assert np.allclose(np.abs(points).reshape(24, -1).max(axis=1), 1.0)  # divided by max abs
    # The larger hand is the one kept: the smaller is a scaled copy, so the shapes agree;
    # what tells them apart is that the fake's first hand is never the largest.
    open_hand = points[result.dataset.labels == "open"][0]
    expected = synthetic_hand("11111")
    assert np.allclose(open_hand, expected / np.abs(expected).max(), atol=0.05)


def test_saved_keypoints_read_back_to_the_same_rows_and_are_never_overwritten(
    folder: Path, tmp_path: Path
) -> None:
    result = read_photo_dataset(folder, estimator=FakeHands())
    saved = result.save_keypoints(tmp_path / "kp.csv")
    back = read_landmark_dataset(saved)
    assert back.labels.tolist() == result.dataset.labels.tolist()
    assert np.array_equal(back.points, result.dataset.points)
    assert (tmp_path / "kp_classifier_label.csv").read_text().split() == ["fist", "open"]
    with pytest.raises(SourceError, match="exists"):
        result.save_keypoints(saved)


@pytest.mark.parametrize(
    ("make", "said"),
    [
        (lambda root: None, "no label folders"),
        (lambda root: _photo(root / "a.jpg", 1), "1 photos but no label folders"),
        (lambda root: (root / "open").mkdir(), "none of its folders (open) holds a photo"),
    ],
)
def test_a_folder_of_another_layout_is_refused_saying_which_layout_is_expected(
    tmp_path: Path, make: object, said: str, capsys: pytest.CaptureFixture[str]
) -> None:
    root = tmp_path / "photos"
    root.mkdir()
    make(root)  # type: ignore[operator]
    assert train(root, out=tmp_path / "m.npz") == 2
    err = " ".join(capsys.readouterr().err.split())
    assert said in err and "FOLDER/<label>/*.jpg" in err and "photos/open/1.jpg" in err


def test_a_photo_folder_is_told_from_openpose_json_and_sfinge3d_folders(tmp_path: Path) -> None:
    _photo(tmp_path / "photos" / "open" / "1.jpg", 1)
    (tmp_path / "poses" / "stop").mkdir(parents=True)
    (tmp_path / "poses" / "stop" / "000_keypoints.json").write_text("{}")
    assert is_photo_folder(tmp_path / "photos")
    assert not is_photo_folder(tmp_path / "poses")
    assert not is_photo_folder(tmp_path / "photos" / "open" / "1.jpg")


def test_train_learns_from_photos_and_reports_the_photos_without_a_hand(
    folder: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(photos_module, "MediaPipeHands", FakeHands)
    model = tmp_path / "m.npz"
    keypoints = tmp_path / "kp.csv"
    assert train(folder, out=model, save_keypoints=keypoints, no_negatives=True) == 0
    said = " ".join(capsys.readouterr().out.split())
    assert "no hand found in 1 of 26 photos" in said and str(folder / "fist" / "blank.png") in said
    assert "1 files could not be read" in said and "broken.jpg" in said
    assert "2 classes" in said and f"wrote {model}" in said and f"wrote the keypoints to {keypoints}" in said
    assert StaticHandClassifier.load(model).classes_.tolist() == ["fist", "open"]
    # The saved rows train the same model without MediaPipe.
    again = tmp_path / "again.npz"
    assert train(keypoints, out=again, no_negatives=True, json_summary=True) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["train_counts"] == {"fist": 9, "open": 9}
    rows = read_landmark_dataset(keypoints).points
    first, second = StaticHandClassifier.load(model), StaticHandClassifier.load(again)
    assert np.array_equal(first.predict_proba(rows), second.predict_proba(rows))


def test_save_keypoints_is_refused_before_any_photo_is_read_when_the_file_exists(
    folder: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def never(**_: object) -> None:
        raise AssertionError("MediaPipe was started")

    monkeypatch.setattr(photos_module, "MediaPipeHands", never)
    taken = tmp_path / "kp.csv"
    taken.write_text("")
    assert train(folder, out=tmp_path / "m.npz", save_keypoints=taken) == 2
    assert "exists" in capsys.readouterr().err


def test_save_keypoints_is_refused_for_data_that_is_not_photos(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = tmp_path / "kp.csv"
    data.write_text("0," + ",".join(["0.5"] * 42) + "\n")
    assert train(data, out=tmp_path / "m.npz", save_keypoints=tmp_path / "new.csv") == 2
    assert "not a photo folder" in " ".join(capsys.readouterr().err.split())


def _link_split(target: Path, photos: list[Path]) -> None:
    for photo in photos:
        link = target / photo.parent.name / photo.name
        link.parent.mkdir(parents=True, exist_ok=True)
        os.symlink(photo, link)


@pytest.mark.realdata
def test_train_on_hagrid_photos_recognises_held_out_photos(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    if not HAGRID.is_dir():
        pytest.skip(f"real data not found at {HAGRID}")
    train_dir, test_dir = tmp_path / "train", tmp_path / "test"
    for label in sorted(p.name for p in HAGRID.iterdir()):
        photos = sorted((HAGRID / label).glob("*.jpg"))
        _link_split(train_dir, photos[:7])
        _link_split(test_dir, photos[7:])  # other photos (HaGRID: other people, mostly)
    _photo(train_dir / "rock" / "blank.jpg", 0)  # a grey picture: no hand in it
    (train_dir / "call" / "damaged.jpg").write_bytes(
        (HAGRID / "call").glob("*.jpg").__next__().read_bytes()[:300]
    )
    model = tmp_path / "hagrid.npz"
    assert train(train_dir, out=model, split="all", json_summary=True) == 0
    summary = json.loads(capsys.readouterr().out)
    photos = summary["photos"]
    assert photos["photos"] == {"call": 8, "four": 7, "none": 7, "rock": 8}
    assert photos["unreadable"] + photos["no_hand"] >= 2
    assert str(train_dir / "rock" / "blank.jpg") in photos["no_hand_first"]
    held_out = read_photo_dataset(test_dir)
    classifier = StaticHandClassifier.load(model)
    rows = np.arange(len(held_out.dataset.labels))
    top1 = evaluate_model(classifier, held_out.dataset, rows=rows, open_set=False)
    # 7 photos a class is far too few for a good model (top-1 0.91 on the 11 held-out hands
    # when this was written, the open-set answer far lower: the novelty check rejects most
    # of so few rows); this checks that photos train a model that recognises other photos
    # well above chance (1 in 4), not how good such a model is.
    assert top1.accuracy > 0.5, top1.accuracy
