"""Damaged dataset files: every reader returns a dataset or raises an error naming the file.

Each format is written small in a temporary folder the way its publishers lay it out
(the values are made up: only the structure matters here), then damaged byte by byte and
by swapping values, and read again.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from tests.fuzzing import FUZZ_CASES, byte_mutations, fuzz_file, fuzz_special_files, yaml_mutations
from wigwag.errors import SourceError
from wigwag.learn.datasets import append_labelled_rows, append_takahashi_rows, read_landmark_dataset
from wigwag.learn.sequences import read_sequence_dataset, read_sfinge3d_sequence
from wigwag.sources.datasets import read_body_pose_csv
from wigwag.user_files import MAX_DATASET_BYTES

RNG = np.random.default_rng(0)


def _takahashi(folder: Path) -> Path:
    path = folder / "keypoint.csv"
    for label in ("Open", "Close", "Pointer"):
        append_takahashi_rows(path, label, RNG.uniform(-1, 1, (3, 42)))
    return path


def _point_history(folder: Path) -> Path:
    path = folder / "point_history.csv"
    for label in ("Stop", "Clockwise"):
        append_labelled_rows(path, label, RNG.uniform(-0.2, 0.2, (3, 32)))
    return path


def _pose_kit_hands(folder: Path) -> Path:
    header = ["label", "hand", "accuracy", *(f"{a}{i}" for i in range(21) for a in "xy")]
    rows = [
        [label, side, "12.5", *map(str, RNG.uniform(-1, 1, 42).round(4))]
        for label in ("5", "Stop")
        for side in ("left", "right")
    ]
    path = folder / "HandPose_Dataset.csv"
    path.write_text("\n".join(",".join(row) for row in [header, *rows]) + "\n", encoding="utf-8")
    return path


def _body_poses(folder: Path) -> Path:
    header = ["label", "accuracy", *(f"{a}{i}" for i in range(25) for a in "xy")]
    rows = [[label, "20.1", *map(str, RNG.uniform(-0.5, 0.5, 50).round(4))] for label in ("T", "Stand", "T")]
    path = folder / "BodyPose_Dataset.csv"
    path.write_text("\n".join(",".join(row) for row in [header, *rows]) + "\n", encoding="utf-8")
    return path


def _ts(folder: Path) -> Path:
    cases = [
        ":".join(",".join(map(str, RNG.normal(size=n).round(3))) for _ in range(2)) + f":{label}"
        for n, label in ((8, "1.0"), (6, "2.0"), (7, "1.0"))
    ]
    header = "#made up\n@problemName Tiny\n@timeStamps false\n@missing false\n@univariate false\n"
    header += "@dimensions 2\n@equalLength false\n@classLabel true 1.0 2.0\n@data\n"
    path = folder / "tiny_TRAIN.ts"
    path.write_text(header + "\n".join(cases) + "\n", encoding="utf-8")
    return path


def _sfinge3d(folder: Path) -> Path:
    path = folder / "1.txt"
    path.write_text("".join(";".join(map(str, RNG.normal(size=140).round(4))) + ";\n" for _ in range(4)))
    return path


FORMATS: dict[str, tuple[Callable[[Path], Path], Callable[[Path], object]]] = {
    "takahashi keypoints": (_takahashi, read_landmark_dataset),
    "takahashi labels": (
        lambda folder: _takahashi(folder).with_name("keypoint_classifier_label.csv"),
        lambda path: read_landmark_dataset(path.with_name("keypoint.csv")),
    ),
    "point history": (_point_history, read_sequence_dataset),
    "pose-kit hands": (_pose_kit_hands, read_landmark_dataset),
    "pose-kit bodies": (_body_poses, read_body_pose_csv),
    "UEA .ts": (_ts, read_sequence_dataset),
    "SFINGE3D": (_sfinge3d, read_sfinge3d_sequence),
}


@pytest.mark.parametrize("name", FORMATS)
def test_damaged_dataset_files_are_read_or_refused_naming_the_file(name: str, tmp_path: Path) -> None:
    write, read = FORMATS[name]
    path = write(tmp_path)
    read(path)  # the undamaged file reads
    good = path.read_bytes()
    half = FUZZ_CASES // 2
    cases = [
        *byte_mutations(good, seed=5, count=half),
        *yaml_mutations(good, seed=5, count=FUZZ_CASES - half),
    ]
    outcomes = fuzz_file(cases, read, folder=tmp_path, name=path.name)
    assert outcomes["refused"] and sum(outcomes.values()) == FUZZ_CASES, outcomes


@pytest.mark.parametrize("name", FORMATS)
def test_a_fifo_a_device_or_an_oversized_file_as_a_dataset_is_refused_unread(
    name: str, tmp_path: Path
) -> None:
    write, read = FORMATS[name]
    path = write(tmp_path)
    outcomes = fuzz_special_files(read, folder=tmp_path, name=path.name, limit=MAX_DATASET_BYTES)
    assert outcomes["refused"] == 3


@pytest.mark.parametrize(
    ("damage", "why"),
    [
        (lambda text: text.encode("utf-8").replace(b"Stand", b"St\xffnd"), "not UTF-8 text"),
        (lambda text: text.replace(",20.1,", ",20.1,1.0,", 1).encode(), "line 2"),  # a value too many
        (lambda text: (text + "\n\n").encode(), None),  # blank lines are nothing
    ],
    ids=["not UTF-8", "ragged row", "blank lines"],
)
def test_a_damaged_body_pose_csv_is_a_source_error_naming_file_and_line(
    damage: Callable[[str], bytes], why: str | None, tmp_path: Path
) -> None:
    path = _body_poses(tmp_path)
    path.write_bytes(damage(path.read_text(encoding="utf-8")))
    if why is None:
        assert len(read_body_pose_csv(path).labels) == 3
        return
    with pytest.raises(SourceError) as error:
        read_body_pose_csv(path)
    assert path.name in str(error.value) and why in str(error.value)
