"""Bad input to the commands is a clear error (exit 2), never a traceback."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from tests.conftest import SHARED_DATA
from wigwag.cli import app
from wigwag.config import shipped_configs

runner = CliRunner()
NATOPS = SHARED_DATA / "sequences" / "natops" / "NATOPS_TRAIN.ts"
GUNPOINT = SHARED_DATA / "sequences" / "ucr" / "GunPoint" / "GunPoint_TEST.ts"


@pytest.fixture(scope="module")
def natops_model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if not (NATOPS.exists() and GUNPOINT.exists()):
        pytest.skip(f"real sequences not found at {NATOPS} and {GUNPOINT}")
    model = tmp_path_factory.mktemp("natops") / "natops.npz"
    trained = runner.invoke(app, ["train", str(NATOPS), "--out", str(model), "--recognizer", "dtw"])
    assert trained.exit_code == 0, trained.output
    return model


def _said(result: object) -> str:
    return " ".join(str(getattr(result, "stderr", "")).split())


@pytest.mark.realdata
def test_eval_with_a_model_trained_on_other_features_says_how_many_each_has(natops_model: Path) -> None:
    result = runner.invoke(app, ["eval", str(GUNPOINT), "--model", str(natops_model)])

    assert result.exit_code == 2, result.output
    assert "1 value per frame, but" in _said(result) and "was trained on 24" in _said(result)
    assert "internal error" not in _said(result)


@pytest.mark.realdata
def test_eval_with_a_configuration_as_the_model_says_a_model_is_what_train_writes(natops_model: Path) -> None:
    gestures = shipped_configs("gestures")["marshalling"]

    result = runner.invoke(app, ["eval", str(GUNPOINT), "--model", str(gestures)])

    assert result.exit_code == 2, result.output
    assert "a configuration file, not a sequence model" in _said(result)
    assert "damaged" not in _said(result) and "pickled" not in _said(result)


def test_an_error_naming_a_long_path_keeps_it_on_one_line(tmp_path: Path) -> None:
    """Errors are not broken at the console's 80 columns: the path stays whole, to copy or
    to grep for in a log."""
    missing = tmp_path / ("a_folder_with_a_long_name_" * 3) / "a_video_that_is_not_there.mp4"
    result = runner.invoke(app, ["run", "--source", str(missing), "--robot", "log"])
    assert result.exit_code == 2, result.output
    lines = [line for line in result.stderr.splitlines() if str(missing) in line]
    assert len(lines) == 1 and len(lines[0]) > 80, result.stderr


# -- the user's data files: exit 2 naming the file and the row, not "internal error" (3) --

KAZUHITO = SHARED_DATA / "hand_landmarks" / "kazuhito"
TS_HEADER = "@problemName Tiny\n@timeStamps false\n@univariate false\n@dimensions 2\n"
TS_HEADER += "@equalLength false\n@classLabel true a b\n@data\n"  # the data starts on line 8


def _history(folder: Path, rows_per_class: int = 12, classes: tuple[str, ...] = ("0", "1", "2", "3")) -> Path:
    """Kazuhito00's real fingertip paths: ``rows_per_class`` rows of each label id, with
    his label file."""
    if not (KAZUHITO / "point_history.csv").exists():
        pytest.skip(f"real data not found at {KAZUHITO}")
    rows = (KAZUHITO / "point_history.csv").read_text(encoding="utf-8").splitlines()
    picked = [
        row for label in classes for row in [r for r in rows if r.split(",")[0] == label][:rows_per_class]
    ]
    path = folder / "point_history.csv"
    path.write_text("\n".join(picked) + "\n", encoding="utf-8")
    labels = (KAZUHITO / "point_history_classifier_label.csv").read_bytes()
    (folder / "point_history_classifier_label.csv").write_bytes(labels)
    return path


def _with_cell(path: Path, line: int, column: int, value: bytes) -> None:
    lines = path.read_bytes().split(b"\n")
    cells = lines[line - 1].split(b",")
    cells[column] = value
    lines[line - 1] = b",".join(cells)
    path.write_bytes(b"\n".join(lines))


@pytest.mark.realdata
def test_a_point_history_csv_that_is_not_utf8_is_refused_naming_file_and_line(tmp_path: Path) -> None:
    data = _history(tmp_path)
    _with_cell(data, 5, 3, b"0.00\xe9")  # a Latin-1 byte, as an editor saving in the wrong encoding
    result = runner.invoke(app, ["train", str(data), "--out", str(tmp_path / "m.npz"), "--recognizer", "dtw"])
    assert result.exit_code == 2, result.output
    assert "point_history.csv:5: point-history CSV file is not UTF-8 text" in _said(result)


@pytest.mark.realdata
def test_nan_cells_in_a_point_history_csv_are_refused_at_train_and_eval_naming_the_line(
    tmp_path: Path,
) -> None:
    data = _history(tmp_path)
    model = tmp_path / "paths.npz"
    trained = runner.invoke(app, ["train", str(data), "--out", str(model), "--recognizer", "dtw"])
    assert trained.exit_code == 0, trained.output
    _with_cell(data, 7, 9, b"nan")
    for command in (
        ["eval", str(data), "--model", str(model), "--split", "all"],
        ["train", str(data), "--out", str(tmp_path / "again.npz"), "--recognizer", "dtw"],
    ):
        result = runner.invoke(app, command)
        assert result.exit_code == 2, result.output
        assert "point_history.csv, line 7: value 9 is not a finite number" in _said(result)


@pytest.mark.realdata
@pytest.mark.parametrize("recognizer", ["dtw", "hmm"])
def test_training_a_sequence_recognizer_on_one_class_says_it_needs_two(
    recognizer: str, tmp_path: Path
) -> None:
    data = _history(tmp_path, classes=("0",))
    result = runner.invoke(
        app, ["train", str(data), "--out", str(tmp_path / "m.npz"), "--recognizer", recognizer]
    )
    assert result.exit_code == 2, result.output
    assert "point_history.csv: a sequence recognizer needs at least two gestures" in _said(result)
    assert "['Stop']" in _said(result)


@pytest.mark.parametrize(
    ("cases", "said"),
    [
        ("", "tiny.ts: no series after @data"),
        ("1,2,3:4,5,6:a\n", "tiny.ts: the blocked split leaves no sequence to train on (1 in the file)"),
        ("1,2:3,4:a\n" * 4, "tiny.ts: a sequence recognizer needs at least two gestures"),
        (
            "1,2:3,4:a\n1,?,3:4,5,6:b\n" * 4,
            "tiny.ts, line 9: a missing or infinite value (frame 2 of that b sequence)",
        ),
        ("1,2:3,4:a\n1e999,2:3,4:b\n" * 4, "tiny.ts, line 9: value 1 is not a finite number"),
    ],
    ids=["no series", "one series", "one class", "a missing value inside", "an infinite value"],
)
def test_a_malformed_ts_file_is_refused_by_train_naming_file_and_line(
    cases: str, said: str, tmp_path: Path
) -> None:
    data = tmp_path / "tiny.ts"
    data.write_text(TS_HEADER + cases, encoding="utf-8")
    result = runner.invoke(app, ["train", str(data), "--out", str(tmp_path / "m.npz"), "--recognizer", "dtw"])
    assert result.exit_code == 2, result.output
    assert said in _said(result)


def test_spotting_a_recording_with_a_lost_frame_with_a_sequence_model_names_the_frame(tmp_path: Path) -> None:
    data = tmp_path / "tiny.ts"
    data.write_text(TS_HEADER + "1,2,3,4:2,3,4,5:a\n4,3,2,1:5,4,3,2:b\n" * 4, encoding="utf-8")
    model = tmp_path / "m.npz"
    trained = runner.invoke(app, ["train", str(data), "--out", str(model), "--recognizer", "dtw"])
    assert trained.exit_code == 0, trained.output
    recording = tmp_path / "recording.csv"
    recording.write_text("x,y\n" + "".join(f"{i},{-i}\n" for i in range(9)) + "nan,1\n" + "1,2\n" * 10)
    result = runner.invoke(app, ["spot", str(recording), "--model", str(model), "--windows", "4"])
    assert result.exit_code == 2, result.output
    assert "recording.csv: frame 10 holds a missing or infinite value" in _said(result)
