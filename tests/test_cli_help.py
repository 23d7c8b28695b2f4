"""What a new user types first: --version, -h, and the shipped configurations by name."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from wigwag import __version__
from wigwag.cli import app

runner = CliRunner()


def test_version_prints_wigwags_version() -> None:
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0 and result.stdout.strip() == f"wigwag {__version__}"


def test_dash_h_is_help_on_the_program_and_its_commands() -> None:
    for argv in (
        ["-h"],
        ["run", "-h"],
        ["train", "-h"],
        ["node", "controller", "-h"],
        ["macro", "run", "-h"],
    ):
        result = runner.invoke(app, argv)
        assert result.exit_code == 0, (argv, result.output)
        assert "Usage:" in result.stdout, argv


def test_list_names_the_shipped_configurations_and_the_back_ends() -> None:
    result = runner.invoke(app, ["list"])
    said = " ".join(result.stdout.split())
    assert result.exit_code == 0
    assert "marshalling" in said and "warehouse_asl" in said and "camera_hands" in said
    assert "log, ros2, sim" in said
    wrong = runner.invoke(app, ["list", "gesture"])
    assert wrong.exit_code == 2 and "did you mean 'gestures'" in " ".join(wrong.stderr.split())


def test_show_prints_a_shipped_file_that_check_accepts_and_asks_when_a_name_is_ambiguous(
    tmp_path: Path,
) -> None:
    shown = runner.invoke(app, ["show", "gestures/marshalling"])
    assert shown.exit_code == 0
    copy = tmp_path / "mine.yaml"
    copy.write_text(shown.stdout)
    assert runner.invoke(app, ["check", str(copy)]).exit_code == 0
    ambiguous = runner.invoke(app, ["show", "marshalling"])
    assert ambiguous.exit_code == 2
    assert "gestures/marshalling, teleop/marshalling" in " ".join(ambiguous.stderr.split())


def test_check_takes_shipped_names() -> None:
    result = runner.invoke(app, ["check", "marshalling", "seed002"])
    said = " ".join(result.stdout.split())
    assert result.exit_code == 0
    assert said.count("✓") == 4  # marshalling: gestures and teleop; seed002: teleop and finger codes


def test_check_prints_the_schema_of_each_robots_options() -> None:
    for robot in ("sim", "log", "ros2"):
        result = runner.invoke(app, ["check", "--schema", f"robot:{robot}"])
        assert result.exit_code == 0, result.output
        assert json.loads(result.stdout)["additionalProperties"] is False
    assert (
        "waypoints"
        in json.loads(runner.invoke(app, ["check", "--schema", "robot:ros2"]).stdout)["properties"]
    )
