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
