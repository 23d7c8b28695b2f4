"""Every ``wigwag`` command the README and the docs show still parses: each option it
names is one the command takes (old spellings are hidden aliases, so a page written before
a flag was renamed keeps working)."""

from __future__ import annotations

import re
import shlex
from pathlib import Path
from typing import Any

import pytest
import typer.main

from wigwag.cli import app

ROOT = Path(__file__).resolve().parents[1]
# cli.md is the generated reference: its option lists are the program's own.
_PAGES = [ROOT / "README.md", *sorted(p for p in (ROOT / "docs").glob("*.md") if p.name != "cli.md")]
# A command starts its line (after a shell prompt) or follows && or ;, as a shell reads it.
_COMMAND = re.compile(r"(?:^\s*(?:\$\s+)?|&&\s*|;\s*)(?:\.venv/bin/)?wigwag\s+([a-z][^`|#;&\n]*)")


def _code_blocks(text: str) -> list[str]:
    """The code blocks of a page but those fenced as ``text`` (a program's output)."""
    return [body for info, body in re.findall(r"```([^\n]*)\n(.*?)```", text, re.S) if "text" not in info]


def documented_commands(text: str) -> list[str]:
    """The ``wigwag ...`` command lines in a page's code blocks (continuations joined,
    comments and redirections dropped)."""
    found: list[str] = []
    for block in _code_blocks(text):
        for line in block.replace("\\\n", " ").splitlines():
            if line.lstrip().startswith("#"):
                continue
            found += [match.strip() for match in _COMMAND.findall(line)]
    return found


def _option_names(command: Any) -> set[str]:
    return {name for param in command.params for name in (*param.opts, *param.secondary_opts)}


def unknown_options(words: list[str]) -> tuple[str, list[str]]:
    """The command path the words name (``macro run``) and the options in them it does not take."""
    # Typer's own click types: a group is what has sub-commands.
    command: Any = typer.main.get_command(app)
    path: list[str] = []
    rest = list(words)
    while rest and rest[0] in getattr(command, "commands", {}):
        path.append(rest[0])
        command = command.commands[rest.pop(0)]
    known = _option_names(command)
    flags = [word.split("=", 1)[0] for word in rest if word.startswith("--")]
    return " ".join(path), [flag for flag in flags if flag not in known]


def _cases() -> list[tuple[str, str]]:
    cases: list[tuple[str, str]] = []
    for page in _PAGES:
        for command in documented_commands(page.read_text(encoding="utf-8")):
            cases.append((str(page.relative_to(ROOT)), command))
    return cases


@pytest.mark.parametrize(("page", "command"), _cases())
def test_a_documented_command_names_only_options_the_command_takes(page: str, command: str) -> None:
    words = shlex.split(re.split(r"\s[>|]\s|\s2>", command)[0], comments=True)
    path, unknown = unknown_options(words)
    assert path, f"{page}: `wigwag {command}` names no command"
    assert not unknown, f"{page}: `wigwag {command}`: {path} takes no {', '.join(unknown)}"


def test_the_check_sees_a_flag_no_command_takes_and_the_readme_has_commands() -> None:
    assert unknown_options(["run", "--source", "0", "--no-such-flag"]) == ("run", ["--no-such-flag"])
    assert unknown_options(["macro", "run", "tour.txt", "--world", "warehouse"]) == ("macro run", [])
    assert len(documented_commands((ROOT / "README.md").read_text(encoding="utf-8"))) >= 20
