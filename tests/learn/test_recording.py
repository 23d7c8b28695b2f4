"""record refuses to append samples of one kind to a dataset of another, before recording;
its help names the label file it really writes; train's help lists every feature set."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from wigwag.cli import app
from wigwag.cli.record import record
from wigwag.errors import SourceError
from wigwag.learn.datasets import append_labelled_rows, default_label_path
from wigwag.learn.recording import check_record_target, record_label_file
from wigwag.recognizers.static_hand import StaticHandClassifier
from wigwag.skeletons import BODY25
from wigwag.sources.datasets import append_body_pose_rows

runner = CliRunner()


def _said(text: str) -> str:
    return " ".join(text.split())


@pytest.fixture
def files(tmp_path: Path) -> dict[str, Path]:
    rng = np.random.default_rng(0)
    static, dynamic, arm = tmp_path / "static.csv", tmp_path / "dynamic.csv", tmp_path / "arm.csv"
    append_labelled_rows(static, "open", rng.normal(size=(3, 42)))
    append_labelled_rows(dynamic, "swipe", rng.normal(size=(3, 32)))
    append_body_pose_rows(arm, "stop", rng.normal(size=(3, len(BODY25), 2)))
    return {"static": static, "dynamic": dynamic, "arm": arm}


@pytest.mark.parametrize(
    ("kind", "into", "said"),
    [
        ("static", "dynamic", "holds rows of 32 values (dynamic samples of 16 fingertip frames)"),
        ("static", "arm", "holds arm poses"),
        ("dynamic", "static", "holds static samples (42 landmark values)"),
        ("dynamic", "arm", "holds arm poses"),
        ("arm", "static", "holds static samples"),
        ("arm", "dynamic", "holds rows of 32 values"),
    ],
)
def test_record_refuses_a_dataset_of_another_kind_before_opening_the_source(
    files: dict[str, Path], kind: str, into: str, said: str, capsys: pytest.CaptureFixture[str]
) -> None:
    before = files[into].read_bytes()
    # The source does not exist: had record opened it, the error would be about the source.
    assert record(label="x", source="/no/such/video.mp4", out=files[into], kind=kind) == 2
    err = _said(capsys.readouterr().err)
    assert said in err and f"--kind {kind}" in err and "no such" not in err
    assert files[into].read_bytes() == before


def test_the_same_kind_may_be_appended_and_a_new_or_empty_file_is_fine(
    files: dict[str, Path], tmp_path: Path
) -> None:
    for kind, path in files.items():
        check_record_target(path, kind)
    check_record_target(tmp_path / "new.csv", "static")
    (tmp_path / "empty.csv").write_text("")
    check_record_target(tmp_path / "empty.csv", "arm")


def test_a_dynamic_dataset_of_another_history_says_which_history_it_holds(files: dict[str, Path]) -> None:
    with pytest.raises(SourceError, match="use --history 16"):
        check_record_target(files["dynamic"], "dynamic", history=8)


def test_record_help_names_the_label_file_record_writes(files: dict[str, Path]) -> None:
    written = default_label_path(files["static"])
    assert written.is_file() and written.name == "static" + record_label_file().removeprefix("<stem>")
    result = runner.invoke(app, ["record", "-h"])
    assert result.exit_code == 0
    assert record_label_file() in _said(result.stdout) and "<stem>_label.csv" not in result.stdout


def test_train_help_lists_every_feature_set_of_a_hand_model() -> None:
    result = runner.invoke(app, ["train", "-h"])
    said = _said(result.stdout)
    assert "palm" in StaticHandClassifier.FEATURE_NAMES
    for name in StaticHandClassifier.FEATURE_NAMES:
        assert name in said.split("--features", 1)[1].split("[default", 1)[0], name
