"""An error about a file that is not wigwag's own format says where and what is wrong,
never the file's text (issue 29, item 3): a secret in a file given by mistake (a
credentials file as a macro, a dataset's cell) does not reach stderr."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from typer.testing import CliRunner

from wigwag.cli import app
from wigwag.errors import WigwagError
from wigwag.learn.datasets import read_takahashi_csv
from wigwag.learn.sequences import read_point_history_csv, read_sfinge3d_recordings, read_ts
from wigwag.sources.mediapipe_text import read_landmarks_text

runner = CliRunner()

SECRET = "AKIAX7SECRET"
CREDENTIALS = f"[default]\naws_access_key_id = {SECRET}\n"


def _said(args: list[str]) -> tuple[int, str]:
    result = runner.invoke(app, args)
    return result.exit_code, " ".join((result.stderr + result.stdout).split())


@pytest.mark.parametrize(
    ("text", "where", "what"),
    [
        (CREDENTIALS, ":2:", "one symbol per line, got 3 words"),
        (f"go_to\n{SECRET}\n", ":2:", "this symbol would be refused"),
    ],
    ids=["several words", "one unknown word"],
)
def test_a_file_given_as_a_macro_that_is_not_one_is_refused_without_its_text(
    tmp_path: Path, text: str, where: str, what: str
) -> None:
    macro = tmp_path / "credentials.txt"  # .txt: check reads it as a macro too
    macro.write_text(text, encoding="utf-8")
    for args in (
        ["macro", "run", str(macro), "--robot", "log"],
        ["check", str(macro), "--automaton", "warehouse"],
    ):
        code, said = _said(args)
        assert code in (1, 2), said
        assert f"{macro}{where}" in said and what in said, said
        assert SECRET not in said and "aws_access_key_id" not in said, said  # before: the line was quoted


def _label_file(tmp_path: Path) -> Callable[[], object]:
    (tmp_path / "data.csv").write_text("0," + ",".join(["0.5"] * 42) + "\n", encoding="utf-8")
    (tmp_path / "labels.csv").write_text(f"Open\n{SECRET},x\n", encoding="utf-8")
    return lambda: read_takahashi_csv(tmp_path / "data.csv", tmp_path / "labels.csv")


def _duplicate_label(tmp_path: Path) -> Callable[[], object]:
    (tmp_path / "data.csv").write_text("0," + ",".join(["0.5"] * 42) + "\n", encoding="utf-8")
    (tmp_path / "labels.csv").write_text(f"{SECRET}\n{SECRET}\n", encoding="utf-8")
    return lambda: read_takahashi_csv(tmp_path / "data.csv", tmp_path / "labels.csv")


def _coordinate(tmp_path: Path) -> Callable[[], object]:
    (tmp_path / "data.csv").write_text("0," + ",".join(["0.5"] * 41) + f",{SECRET}\n", encoding="utf-8")
    (tmp_path / "labels.csv").write_text("Open\n", encoding="utf-8")
    return lambda: read_takahashi_csv(tmp_path / "data.csv", tmp_path / "labels.csv")


def _point_history(tmp_path: Path) -> Callable[[], object]:
    (tmp_path / "ph.csv").write_text("0," + ",".join(["0"] * 31) + f",{SECRET}\n", encoding="utf-8")
    (tmp_path / "ph_classifier_label.csv").write_text("A\n", encoding="utf-8")
    return lambda: read_point_history_csv(tmp_path / "ph.csv")


_TS_HEADER = "@problemName Tiny\n@univariate false\n@dimensions 2\n@classLabel true a b\n@data\n"


def _ts_value(tmp_path: Path) -> Callable[[], object]:
    (tmp_path / "bad.ts").write_text(_TS_HEADER + f"1,{SECRET}:3,4:a\n", encoding="utf-8")
    return lambda: read_ts(tmp_path / "bad.ts")


def _ts_label(tmp_path: Path) -> Callable[[], object]:
    (tmp_path / "bad.ts").write_text(_TS_HEADER + f"1,2:3,4:{SECRET}\n", encoding="utf-8")
    return lambda: read_ts(tmp_path / "bad.ts")


def _ts_dimensions(tmp_path: Path) -> Callable[[], object]:
    header = _TS_HEADER.replace("@dimensions 2", f"@dimensions {SECRET}")
    (tmp_path / "bad.ts").write_text(header + "1,2:3,4:a\n", encoding="utf-8")
    return lambda: read_ts(tmp_path / "bad.ts")


def _sfinge3d_truth(tmp_path: Path) -> Callable[[], object]:
    (tmp_path / "sequencesGT.csv").write_text(f"1,1,{SECRET}\n", encoding="utf-8")
    (tmp_path / "1.txt").write_text(";".join(["0"] * 140) + "\n", encoding="utf-8")
    return lambda: read_sfinge3d_recordings(tmp_path)


def _mediapipe_text(tmp_path: Path) -> Callable[[], object]:
    (tmp_path / "hand.pbtxt").write_text(f"landmark {{\n  x: 0.5\n}}\n{SECRET} = 1\n", encoding="utf-8")
    return lambda: read_landmarks_text(tmp_path / "hand.pbtxt")


@pytest.mark.parametrize(
    ("make", "where"),
    [
        (_label_file, "labels.csv, line 2"),
        (_duplicate_label, "labels.csv, line 2"),
        (_coordinate, "data.csv, line 1"),
        (_point_history, "ph.csv, line 1"),
        (_ts_value, "bad.ts, line 6"),
        (_ts_label, "bad.ts, line 6"),
        (_ts_dimensions, "bad.ts"),
        (_sfinge3d_truth, "sequencesGT.csv, line 1"),
        (_mediapipe_text, "hand.pbtxt"),
    ],
    ids=lambda v: getattr(v, "__name__", "").strip("_") or None,
)
def test_a_dataset_file_error_names_the_file_and_line_but_not_its_text(
    tmp_path: Path, make: Callable[[Path], Callable[[], object]], where: str
) -> None:
    read = make(tmp_path)
    with pytest.raises(WigwagError) as raised:
        read()
    said = str(raised.value)
    assert where in said, said
    assert SECRET not in said, said  # before: the value, label or line was quoted
