"""A run's summary says what it knows: the input's rate apart from wigwag's, and no pose
for a robot that reports none."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from wigwag.cli import app
from wigwag.robots import LogRobot, SimRobot
from wigwag.robots.base import Described

runner = CliRunner()


def _frames(tmp_path: Path, count: int) -> Path:
    folder = tmp_path / "frames"
    folder.mkdir()
    for index in range(count):
        (folder / f"{index:03d}_keypoints.json").write_text('{"people": []}')
    return folder


def test_the_summary_of_a_log_robot_run_gives_no_pose_and_the_inputs_own_rate(tmp_path: Path) -> None:
    result = runner.invoke(
        app, ["run", "--source", str(_frames(tmp_path, 11)), "--fps", "10", "--robot", "log"]
    )

    said = " ".join(result.stdout.split())
    assert result.exit_code == 0, result.output
    assert "11 (1.0 s of input at 10.0 fps; processed at" in said
    assert "not known: this robot reports no pose" in said and "distance" not in said


def test_the_json_summary_says_whether_the_pose_is_known(tmp_path: Path) -> None:
    folder = _frames(tmp_path, 3)
    for robot, known in (("log", False), ("sim", True)):
        result = runner.invoke(app, ["run", "--source", str(folder), "--robot", robot, "--json"])
        assert result.exit_code == 0, result.output
        assert json.loads(result.stdout)["pose_known"] is known


def test_robots_describe_what_they_drive_for_the_summary() -> None:
    assert isinstance(SimRobot(), Described) and SimRobot().describe() == "simulator, open floor"
    assert isinstance(LogRobot(), Described) and "nothing moves" in LogRobot().describe()


def test_a_record_path_ending_in_mcap_is_that_one_file_and_the_summary_says_where_it_went(
    tmp_path: Path,
) -> None:
    folder = _frames(tmp_path, 4)
    file, directory = tmp_path / "out.mcap", tmp_path / "session"
    result = runner.invoke(app, ["run", "--source", str(folder), "--robot", "log", "--record", str(file)])
    assert result.exit_code == 0, result.output
    assert file.is_file() and sorted(p.name for p in tmp_path.iterdir()) == ["frames", "out.mcap"]
    said = "".join(result.stdout.replace("│", " ").split())  # the table wraps the long path
    assert f"wrote{file}(recording:oneMCAPfile," in said

    result = runner.invoke(
        app, ["run", "--source", str(folder), "--robot", "log", "--record", str(directory), "--json"]
    )
    assert result.exit_code == 0, result.output
    wrote = json.loads(result.stdout)["wrote"]
    assert sorted(p.name for p in directory.iterdir()) == ["metadata.yaml", "session.mcap"]
    assert wrote["recording"] == str(directory)
    assert wrote["recording_files"] == [str(directory / "session.mcap"), str(directory / "metadata.yaml")]
    assert wrote["recording_messages"] > 4
