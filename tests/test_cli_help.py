"""What a new user types first: --version, -h on every command."""

from __future__ import annotations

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
