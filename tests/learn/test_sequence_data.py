from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from wigwag.errors import SourceError
from wigwag.learn.sequences import (
    SequenceDataset,
    read_point_history_csv,
    read_sequence_dataset,
    read_sfinge3d_dictionary,
    read_sfinge3d_sequence,
    read_ts,
    require_finite,
)

_TS_HEADER = "# a comment\n@problemName Tiny\n@univariate false\n@dimensions 2\n@classLabel true a b\n@data\n"


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def test_from_sequences_round_trips_through_sequences() -> None:
    rng = np.random.default_rng(0)
    seqs = [rng.normal(size=(n, 3)) for n in (4, 1, 7)]
    data = SequenceDataset.from_sequences(seqs, ["b", "a", "b"], groups=[0, 0, 1], channels=["x", "y", "z"])
    assert data.X.shape == (12, 3)
    assert data.lengths.tolist() == [4, 1, 7]
    assert data.label_names == ["a", "b"]
    for got, want in zip(data.sequences(), seqs, strict=True):
        np.testing.assert_array_equal(got, want)


def test_subset_keeps_the_chosen_sequences_in_order() -> None:
    seqs = [np.full((n, 1), float(n)) for n in (2, 3, 4)]
    data = SequenceDataset.from_sequences(seqs, ["a", "b", "c"], groups=[10, 11, 12])
    picked = data.subset(np.array([2, 0]))
    assert picked.lengths.tolist() == [4, 2]
    assert picked.labels.tolist() == ["c", "a"]
    assert picked.groups is not None and picked.groups.tolist() == [12, 10]
    assert picked.X[:, 0].tolist() == [4.0] * 4 + [2.0] * 2
    assert data.subset(np.array([False, True, False])).labels.tolist() == ["b"]
    assert data.subset(np.array([], dtype=int)).X.shape == (0, 1)


def test_from_sequences_rejects_a_label_missing_from_label_names() -> None:
    with pytest.raises(ValueError, match="not in label_names"):
        SequenceDataset.from_sequences([np.zeros((2, 1))], ["z"], label_names=["a"])


def test_read_ts_reads_multivariate_cases_and_missing_values(tmp_path: Path) -> None:
    path = _write(tmp_path / "tiny.ts", _TS_HEADER + "1,2,3:4,5,6:b\n1,?,?:2,?,?:a\n")
    data = read_ts(path)
    assert data.label_names == ["a", "b"]
    assert data.labels.tolist() == ["b", "a"]
    # The second case's trailing all-missing frames are padding.
    assert data.lengths.tolist() == [3, 1]
    np.testing.assert_array_equal(data.sequences()[0], [[1, 4], [2, 5], [3, 6]])


def test_a_ts_file_says_which_line_each_series_came_from_and_a_subset_keeps_it(tmp_path: Path) -> None:
    text = _TS_HEADER + "1,2:3,4:a\n# a comment between\n\n5,6:7,?:b\n9,9:9,9:a\n"
    data = read_ts(_write(tmp_path / "t.ts", text))
    assert data.lines is not None and data.lines.tolist() == [7, 10, 11]
    picked = data.subset(np.array([2, 1]))
    assert picked.where(1) == f"{tmp_path / 't.ts'}, line 10"
    with pytest.raises(SourceError, match=r"t\.ts, line 10: a missing or infinite value \(frame 2 of that b"):
        require_finite(picked)
    require_finite(data.subset(np.array([0, 2])))  # every value there
    made = SequenceDataset.from_sequences([np.array([[1.0], [np.nan]])], ["a"], source="made")
    with pytest.raises(SourceError, match=r"made, sequence 1: a missing or infinite value"):
        require_finite(made)


def test_read_ts_keeps_a_frame_missing_in_one_channel_only(tmp_path: Path) -> None:
    data = read_ts(_write(tmp_path / "t.ts", _TS_HEADER + "1,2:3,?:a\n"))
    assert data.lengths.tolist() == [2]
    assert np.isnan(data.X[1, 1])


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("1,2:a\n", "line 7: 1 channels"),
        ("1,2:3,4:c\n", "line 7: its class label is not one @classLabel declares"),
        ("1,x:3,4:a\n", "line 7: value 2 is not a number"),
        ("1,2:3:a\n", "line 7: channels have different lengths"),
    ],
)
def test_read_ts_names_file_and_line_of_a_malformed_case(tmp_path: Path, line: str, message: str) -> None:
    path = _write(tmp_path / "bad.ts", _TS_HEADER + line)
    with pytest.raises(SourceError, match=message) as info:
        read_ts(path)
    assert str(path) in str(info.value)


def test_read_ts_refuses_a_file_without_data_or_labels(tmp_path: Path) -> None:
    with pytest.raises(SourceError, match="no @data"):
        read_ts(_write(tmp_path / "a.ts", "@problemName x\n"))
    with pytest.raises(SourceError, match="classLabel"):
        read_ts(_write(tmp_path / "b.ts", "@univariate true\n@classLabel false\n@data\n1,2\n"))


def test_read_point_history_csv_splits_rows_into_frames(tmp_path: Path) -> None:
    row = np.arange(32, dtype=float)
    _write(tmp_path / "ph.csv", "1," + ",".join(map(str, row)) + "\n\n")
    (tmp_path / "ph_classifier_label.csv").write_bytes(b'\xef\xbb\xbfStop\r\n"Go, on"\r\n')
    data = read_point_history_csv(tmp_path / "ph.csv")
    assert data.labels.tolist() == ["Go, on"]
    assert data.lengths.tolist() == [16]
    np.testing.assert_array_equal(data.X, row.reshape(16, 2))


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        ("0," + ",".join(["0"] * 31) + "\n", "line 1: expected a label id"),
        ("0," + ",".join(["0"] * 32) + "\n0," + ",".join(["0"] * 64) + "\n", "line 2: expected a label id"),
        ("5," + ",".join(["0"] * 32) + "\n", "line 1: label id 5 has no name"),
        ("0," + ",".join(["0"] * 31) + ",x\n", "line 1: value 32 is not a number"),
    ],
)
def test_read_point_history_csv_names_the_line_of_a_malformed_row(
    tmp_path: Path, rows: str, message: str
) -> None:
    _write(tmp_path / "ph.csv", rows)
    _write(tmp_path / "ph_classifier_label.csv", "A\n")
    with pytest.raises(SourceError, match=message):
        read_point_history_csv(tmp_path / "ph.csv")


def test_read_sfinge3d_sequence_accepts_both_separators_and_names_a_short_line(tmp_path: Path) -> None:
    semi = _write(tmp_path / "a.txt", ";".join(["1.5"] * 140) + ";\n" + ";".join(["2"] * 140) + "\n")
    comma = _write(tmp_path / "b.txt", ",".join(["1.5"] * 140) + "\n")
    assert read_sfinge3d_sequence(semi).shape == (2, 140)
    assert read_sfinge3d_sequence(comma).shape == (1, 140)
    short = _write(tmp_path / "c.txt", ";".join(["1"] * 140) + "\n" + ";".join(["1"] * 139) + "\n")
    with pytest.raises(SourceError, match="line 2: expected 140 values"):
        read_sfinge3d_sequence(short)


def test_read_sequence_dataset_refuses_an_unknown_kind(tmp_path: Path) -> None:
    with pytest.raises(SourceError, match=r"not a \.ts file"):
        read_sequence_dataset(tmp_path / "x.json")


# Real data (../shared/data, see its SOURCES.md).


def test_natops_train_has_180_sequences_of_51_frames_by_24_channels(shared_data: Path) -> None:
    data = read_sequence_dataset(shared_data / "sequences/natops/NATOPS_TRAIN.ts")
    assert len(data.lengths) == 180
    assert data.X.shape == (180 * 51, 24)
    assert set(data.lengths.tolist()) == {51}
    assert data.label_names == ["1.0", "2.0", "3.0", "4.0", "5.0", "6.0"]
    assert Counter(data.labels.tolist()) == {name: 30 for name in data.label_names}
    assert not np.isnan(data.X).any()


def test_gunpoint_has_50_train_and_150_test_series_of_150_frames(shared_data: Path) -> None:
    folder = shared_data / "sequences/ucr/GunPoint"
    train, test = read_ts(folder / "GunPoint_TRAIN.ts"), read_ts(folder / "GunPoint_TEST.ts")
    assert (len(train.lengths), len(test.lengths)) == (50, 150)
    assert set(train.lengths.tolist()) == set(test.lengths.tolist()) == {150}
    assert train.X.shape[1] == 1
    assert train.label_names == ["1", "2"]


def test_pickup_gesture_keeps_variable_lengths_and_the_eq_files_pad(shared_data: Path) -> None:
    folder = shared_data / "sequences/ucr/PickupGestureWiimoteZ"
    for split in ("TRAIN", "TEST"):
        data = read_ts(folder / f"PickupGestureWiimoteZ_{split}.ts")
        padded = read_ts(folder / f"PickupGestureWiimoteZ_eq_{split}.ts")
        assert len(data.lengths) == len(padded.lengths) == 50
        assert data.lengths.min() >= 29 and data.lengths.max() <= 361
        assert len(set(data.lengths.tolist())) > 10
        assert set(padded.lengths.tolist()) == {361}
        # The padded files start with the original series.
        for short, long in zip(data.sequences(), padded.sequences(), strict=True):
            np.testing.assert_allclose(long[: len(short)], short)
    assert read_ts(folder / "PickupGestureWiimoteZ_TRAIN.ts").lengths.min() == 29


def test_sfinge3d_dictionary_has_13_classes_of_36_instances(shared_data: Path) -> None:
    data = read_sfinge3d_dictionary(shared_data / "sequences/sfinge3d")
    assert len(data.lengths) == 13 * 36
    assert data.X.shape[1] == 140
    assert data.lengths.min() >= 24 and data.lengths.max() <= 96
    assert Counter(data.labels.tolist()) == {name: 36 for name in data.label_names}
    assert data.label_names[4] == "OK" and data.label_names[12] == "swipe_O"
    assert data.channels is not None and data.channels[:4] == ["palm_x", "palm_y", "palm_z", "palm_qx"]
    assert data.groups is not None and sorted(set(data.groups.tolist())) == list(range(12))
    # The quaternions are unit quaternions, so the columns are where the README says.
    quats = data.X.reshape(len(data.X), 20, 7)[..., 3:]
    np.testing.assert_allclose(np.linalg.norm(quats, axis=-1), 1.0, atol=1e-3)


def test_sfinge3d_folder_is_found_by_read_sequence_dataset(shared_data: Path) -> None:
    data = read_sequence_dataset(shared_data / "sequences/sfinge3d/Dictionary")
    assert len(data.lengths) == 468


def test_kazuhito_point_history_has_5296_rows_of_16_points(shared_data: Path) -> None:
    data = read_sequence_dataset(shared_data / "hand_landmarks/kazuhito/point_history.csv")
    assert len(data.lengths) == 5296
    assert data.X.shape == (5296 * 16, 2)
    assert Counter(data.labels.tolist()) == {
        "Stop": 1481,
        "Clockwise": 1234,
        "Counter Clockwise": 1279,
        "Move": 1302,
    }


def test_asl_point_histories_read_five_and_one_fingertips(shared_data: Path) -> None:
    folder = shared_data / "hand_landmarks/asl_jjocram/dynamic"
    five = read_point_history_csv(folder / "point_history.csv")
    one = read_point_history_csv(folder / "point_history_one_finger.csv")
    assert (len(five.lengths), five.X.shape[1]) == (461, 10)
    assert (len(one.lengths), one.X.shape[1]) == (994, 2)
    assert five.label_names == one.label_names == ["Z", "J", "Static", "Go to", "Pick up", "Drop down"]
    assert five.channels is not None and five.channels[:2] == ["thumb_tip_x", "thumb_tip_y"]
    # Frame-major order: every row starts at the thumb tip's first position, and a tip
    # moves little from one frame to the next.
    frames = np.stack(five.sequences())
    assert (frames[:, 0, :2] == 0).all()
    assert np.abs(np.diff(frames, axis=1)).mean() < 0.03
