"""Hand landmark dataset readers, the learning-mode writer and the train/test splits."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from sklearn.neighbors import KNeighborsClassifier

from wigwag.errors import SourceError
from wigwag.learn import (
    append_takahashi_rows,
    blocked_split,
    grouped_kfold,
    random_split,
    read_landmark_dataset,
    read_pose_kit_hand_csv,
    read_takahashi_csv,
    stratified_kfold,
)

WRIST, MIDDLE_TIP = 0, 12


@pytest.fixture
def hands(shared_data: Path) -> Path:
    return shared_data / "hand_landmarks"


def _row(label_id: object, value: str = "0.5") -> str:
    return ",".join([str(label_id), *[value] * 42])


def test_kazuhito_keypoints_read_with_names_from_a_bom_crlf_label_file(hands: Path) -> None:
    data = read_takahashi_csv(hands / "kazuhito" / "keypoint.csv")
    assert data.points.shape == (4450, 21, 2)
    assert data.label_names == ["Open", "Close", "Pointer"]
    assert Counter(data.labels) == {"Open": 1522, "Close": 1572, "Pointer": 1356}
    assert data.handedness is None
    np.testing.assert_array_equal(data.points[:, WRIST], 0.0)


def test_asl_letters_read_with_quoted_names_and_no_j_or_z(hands: Path) -> None:
    data = read_landmark_dataset(hands / "asl_jjocram" / "static" / "keypoint.csv")
    assert len(data.labels) == 3707
    assert len(set(data.labels)) == 24
    assert not {"J", "Z"} & set(data.labels)
    assert data.label_names[:3] == ["A", "B", "C"]


def test_pose_kit_hands_read_with_27_classes_both_hands_and_y_down(hands: Path) -> None:
    data = read_landmark_dataset(hands / "openpose_hand27" / "HandPose_Dataset.csv")
    assert data.points.shape == (11204, 21, 2)
    assert len(data.label_names) == 27
    assert {"0", "9", "Stop", "Vulcan_Salute"} <= set(data.label_names)
    assert data.handedness is not None and set(data.handedness) == {"left", "right"}
    for name in ("5", "Stop"):
        hand = data.points[data.labels == name]
        # An open hand held up: the middle fingertip is above the wrist, i.e. smaller y.
        assert np.nanmean(hand[:, MIDDLE_TIP, 1] - hand[:, WRIST, 1]) < -0.5


def test_kazuhito_open_hand_also_has_its_fingertips_at_smaller_y(hands: Path) -> None:
    data = read_takahashi_csv(hands / "kazuhito" / "keypoint.csv")
    hand = data.points[data.labels == "Open"]
    assert np.mean(hand[:, MIDDLE_TIP, 1] - hand[:, WRIST, 1]) < -0.3


def test_pose_kit_zero_points_become_nan_and_y_is_flipped(tmp_path: Path) -> None:
    header = "label,hand,accuracy," + ",".join(f"x{i},y{i}" for i in range(21))
    values = ["0.0", "0.0"] + ["0.1", "0.4"] * 20
    path = tmp_path / "hands.csv"
    path.write_text(f"{header}\n5,right,12.0,{','.join(values)}\n", encoding="utf-8")
    data = read_pose_kit_hand_csv(path)
    assert np.isnan(data.points[0, WRIST]).all()
    np.testing.assert_allclose(data.points[0, 1], [0.1, -0.4])
    assert list(data.labels) == ["5"]


def test_a_missing_label_file_names_the_path_tried_and_the_labels_option(tmp_path: Path) -> None:
    path = tmp_path / "keypoint.csv"
    path.write_text(_row(0) + "\n")
    with pytest.raises(SourceError, match=r"keypoint_classifier_label\.csv.*--labels"):
        read_takahashi_csv(path)


def test_an_explicit_label_file_is_used_instead_of_the_default(tmp_path: Path) -> None:
    path = tmp_path / "keypoint.csv"
    path.write_text(_row(1) + "\n")
    names = tmp_path / "names.txt"
    names.write_text("Stop\nGo\n")
    assert list(read_landmark_dataset(path, labels=names).labels) == ["Go"]


def test_a_label_id_without_a_name_names_file_and_line(tmp_path: Path) -> None:
    path = tmp_path / "keypoint.csv"
    path.write_text(_row(0) + "\n" + _row(3) + "\n")
    (tmp_path / "keypoint_classifier_label.csv").write_text("Open\nClose\n")
    with pytest.raises(SourceError, match=rf"{path}, line 2: label id 3 has no name"):
        read_takahashi_csv(path)


@pytest.mark.parametrize(
    "bad_row", [_row(0, "oops"), _row(0)[:-4], _row("x")], ids=["not a number", "too short", "bad id"]
)
def test_a_malformed_row_names_file_and_line(tmp_path: Path, bad_row: str) -> None:
    path = tmp_path / "keypoint.csv"
    path.write_text(_row(0) + "\n" + bad_row + "\n")
    (tmp_path / "keypoint_classifier_label.csv").write_text("Open\n")
    with pytest.raises(SourceError, match=rf"{path}, line 2"):
        read_takahashi_csv(path)


def test_a_malformed_pose_kit_row_names_file_and_line(tmp_path: Path) -> None:
    header = "label,hand,accuracy," + ",".join(f"x{i},y{i}" for i in range(21))
    path = tmp_path / "hands.csv"
    path.write_text(f"{header}\nStop,middle,1.0,{','.join(['0.1'] * 42)}\n")
    with pytest.raises(SourceError, match=rf"{path}, line 2"):
        read_landmark_dataset(path)


def test_nan_values_read_as_missing_joints(tmp_path: Path) -> None:
    path = tmp_path / "keypoint.csv"
    path.write_text("0,nan," + ",".join(["0.5"] * 41) + "\n")
    (tmp_path / "keypoint_classifier_label.csv").write_text("Open\n")
    points = read_takahashi_csv(path).points
    assert np.isnan(points[0, 0]).all() and not np.isnan(points[0, 1:]).any()


def test_appended_labels_read_back_with_their_names_and_exact_values(tmp_path: Path) -> None:
    path = tmp_path / "new" / "keypoint.csv"
    rng = np.random.default_rng(0)
    stop, go, more_stop = (
        rng.uniform(-1, 1, (3, 42)),
        rng.uniform(-1, 1, (2, 42)),
        rng.uniform(-1, 1, (1, 42)),
    )
    assert append_takahashi_rows(path, "Stop", stop) == 0
    assert append_takahashi_rows(path, "Go", go) == 1
    assert append_takahashi_rows(path, "Stop", more_stop) == 0
    data = read_takahashi_csv(path)
    assert data.label_names == ["Stop", "Go"]
    assert list(data.labels) == ["Stop"] * 3 + ["Go"] * 2 + ["Stop"]
    np.testing.assert_array_equal(data.points.reshape(6, 42), np.vstack([stop, go, more_stop]))


def test_appending_to_a_label_file_without_a_final_newline_keeps_its_names(tmp_path: Path) -> None:
    path = tmp_path / "keypoint.csv"
    (tmp_path / "keypoint_classifier_label.csv").write_bytes(b'\xef\xbb\xbf"A"\r\n"B"')
    assert append_takahashi_rows(path, "C", np.zeros((1, 42))) == 2
    assert read_takahashi_csv(path).label_names == ["A", "B", "C"]


def test_blocked_split_trains_on_each_class_first_rows_in_order() -> None:
    labels = ["a"] * 8 + ["b"] * 5 + ["a"] * 2 + ["c"]
    train, test = blocked_split(labels)
    # a: 10 rows -> floor(7.5) = 7 train; b: 5 -> 3; c: 1 -> 0.
    np.testing.assert_array_equal(train, [0, 1, 2, 3, 4, 5, 6, 8, 9, 10])
    np.testing.assert_array_equal(test, [7, 11, 12, 13, 14, 15])


def test_blocked_split_on_kazuhito_covers_every_row_once(hands: Path) -> None:
    labels = read_takahashi_csv(hands / "kazuhito" / "keypoint.csv").labels
    train, test = blocked_split(labels)
    assert not set(train) & set(test)
    np.testing.assert_array_equal(np.sort(np.concatenate([train, test])), np.arange(len(labels)))
    for name, count in Counter(labels).items():
        rows = np.flatnonzero(labels == name)
        np.testing.assert_array_equal(train[labels[train] == name], rows[: int(count * 0.75)])


def test_one_nearest_neighbour_on_the_blocked_split_matches_the_published_figure(hands: Path) -> None:
    data = read_takahashi_csv(hands / "kazuhito" / "keypoint.csv")
    features = data.points.reshape(len(data.labels), -1)
    train, test = blocked_split(data.labels)
    model = KNeighborsClassifier(1).fit(features[train], data.labels[train])
    accuracy = float(np.mean(model.predict(features[test]) == data.labels[test]))
    assert 0.89 <= accuracy <= 0.92


def test_random_split_is_stratified_and_reproducible() -> None:
    labels = ["a"] * 40 + ["b"] * 20
    train, test = random_split(labels, seed=3)
    assert len(train) == 45 and Counter(np.asarray(labels)[test]) == {"a": 10, "b": 5}
    np.testing.assert_array_equal(train, random_split(labels, seed=3)[0])


def test_kfold_splits_cover_each_row_once_and_grouped_folds_keep_groups_whole() -> None:
    labels = ["a"] * 30 + ["b"] * 30
    groups = [i // 6 for i in range(60)]
    for folds in (list(stratified_kfold(labels, k=5)), list(grouped_kfold(groups, labels, k=5))):
        assert len(folds) == 5
        np.testing.assert_array_equal(np.sort(np.concatenate([t for _, t in folds])), np.arange(60))
    for train, test in grouped_kfold(groups, labels, k=5):
        assert not {groups[i] for i in train} & {groups[i] for i in test}


def test_a_train_fraction_outside_zero_to_one_is_rejected() -> None:
    with pytest.raises(ValueError, match="train_fraction"):
        blocked_split(["a", "b"], train_fraction=1.0)
