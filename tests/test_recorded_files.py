"""``wigwag replay`` reads only the files a bag may name (issue 29, item 1): shipped names,
and files in the bag's own folder; anything else is refused unread, with exit 2."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

pytest.importorskip("rosbags", reason="rosbags (the ROS 2 bag library) is not installed")

from wigwag.app import build_pipeline
from wigwag.bags import BagRecorder
from wigwag.cli import app
from wigwag.config import shipped_configs
from wigwag.sources.synthetic import SyntheticOperator
from wigwag.spec import PipelineSpec

runner = CliRunner()

#: A key that only the file outside the bag's folder holds: it must reach no error.
SECRET = "token_3f9a0c"


def _bag(folder: Path, **fields: Any) -> Path:
    """A real recording (the synthetic operator on the simulator) whose recorded spec is
    ``PipelineSpec.of(robot="sim", **fields)``: what a crafted bag may name."""
    folder.mkdir(parents=True, exist_ok=True)
    bag = folder / "session.mcap"
    recorded = PipelineSpec.of(robot="sim").model_dump(mode="json")
    for name, value in fields.items():
        section, field = name.split("__")
        recorded[section][field] = value
    recorder = BagRecorder(bag, spec=recorded)
    pipeline = build_pipeline(SyntheticOperator(), gestures="marshalling", robot="sim", taps=[recorder])
    pipeline.run(max_frames=40)
    recorder.close()
    return bag


@pytest.fixture
def outside(tmp_path: Path) -> Path:
    """A YAML outside any bag's folder, whose unknown key is a secret."""
    path = tmp_path / "elsewhere" / "secret.yaml"
    path.parent.mkdir()
    path.write_text(f"{SECRET}: 1\n", encoding="utf-8")
    return path


def _replay(*args: str) -> tuple[int, str]:
    result = runner.invoke(app, ["replay", *args])
    return result.exit_code, " ".join((result.stderr + result.stdout).split())


#: The fields a crafted bag may point outside its folder (section__field).
FIELDS = (
    "recognizer__gestures",
    "controller__teleop",
    "robot__world",
    "recognizer__hands",
    "controller__automaton",
)


@pytest.mark.parametrize("field", FIELDS)
def test_a_file_outside_the_bag_folder_that_the_bag_names_is_refused_unread(
    tmp_path: Path, outside: Path, field: str
) -> None:
    bag = _bag(tmp_path / "bag", **{field: str(outside)})

    code, said = _replay(str(bag))

    assert code == 2, said
    section, name = field.split("__")
    assert f"the recorded spec's {section}.{name}" in said and "a replay reads no file outside it" in said
    assert SECRET not in said  # before: the unknown key was quoted from the file


def test_etc_passwd_named_by_a_bag_is_refused_and_none_of_it_is_quoted(tmp_path: Path) -> None:
    bag = _bag(tmp_path / "bag", recognizer__gestures="/etc/passwd")

    code, said = _replay(str(bag))

    assert code == 2, said
    assert "neither a shipped name nor a file in the bag's folder" in said
    assert "root" not in said.replace(str(tmp_path), "")


def test_a_relative_path_or_a_symlink_out_of_the_bag_folder_is_refused(tmp_path: Path, outside: Path) -> None:
    escaping = _bag(tmp_path / "one", controller__teleop="../elsewhere/secret.yaml")
    code, said = _replay(str(escaping))
    assert code == 2 and SECRET not in said and "controller.teleop" in said, said

    linked = tmp_path / "two"
    linked.mkdir()
    (linked / "mine.yaml").symlink_to(outside)
    code, said = _replay(str(_bag(linked, recognizer__gestures="mine.yaml")))
    assert code == 2 and SECRET not in said and "recognizer.gestures" in said, said


def test_a_gesture_set_in_the_bag_folder_is_read_there_wherever_replay_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = tmp_path / "bag"
    folder.mkdir()
    shutil.copy(shipped_configs("gestures")["marshalling"], folder / "mine.yaml")
    bag = _bag(folder, recognizer__gestures="mine.yaml", controller__teleop="marshalling")
    elsewhere = tmp_path / "cwd"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # before: the path was taken from the working directory

    code, said = _replay(str(bag), "--check")

    assert code == 0, said


def test_a_missing_file_the_bag_names_is_refused_naming_its_flag(tmp_path: Path) -> None:
    code, said = _replay(str(_bag(tmp_path / "bag", recognizer__gestures="gone.yaml")))
    assert code == 2 and "is no file in the bag's folder" in said and "--gestures" in said, said


def test_a_file_given_on_the_command_line_is_read_wherever_it_lies(tmp_path: Path, outside: Path) -> None:
    mine = outside.parent / "mine.yaml"
    shutil.copy(shipped_configs("gestures")["marshalling"], mine)
    bag = _bag(tmp_path / "bag", recognizer__gestures=str(outside), controller__teleop="marshalling")

    code, said = _replay(str(bag), "--gestures", str(mine), "--check")

    assert code == 0, said
