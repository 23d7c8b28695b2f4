"""MkDocs hook: the CLI reference page (docs/cli.md) is written from the typer app at build time.

docs/cli.md holds a marker line; this hook replaces it with ``wigwag --help`` and the help
of every command and subcommand, so the page cannot go stale. Run by ``mkdocs build``
through ``hooks:`` in mkdocs.yml; ``tests/test_docs.py`` checks that every command appears.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from typing import Any

MARKER = "<!-- wigwag-cli-reference -->"
# Wide enough for the option tables, narrow enough for a page.
WIDTH = "100"


def commands() -> Iterator[tuple[list[str], Any]]:
    """Every command of ``wigwag``: its path of names (empty for the program) and its click command."""
    import typer
    import typer.main

    from wigwag.cli import app

    # typer bundles its own click, so groups are told by what they can do, not by their class.
    def walk(command: Any, path: list[str]) -> Iterator[tuple[list[str], Any]]:
        yield path, command
        if hasattr(command, "list_commands"):
            ctx = typer.Context(command)
            for name in command.list_commands(ctx):
                sub = command.get_command(ctx, name)
                if sub is not None and not sub.hidden:
                    yield from walk(sub, [*path, name])

    yield from walk(typer.main.get_command(app), [])


def help_text(path: list[str]) -> str:
    """What ``wigwag PATH... --help`` prints, without colour, at a fixed width."""
    from typer.testing import CliRunner

    from wigwag.cli import app

    env = {"COLUMNS": WIDTH, "TERM": "dumb", "NO_COLOR": "1"}
    saved = {key: os.environ.get(key) for key in env}
    os.environ.update(env)  # rich reads the width from the environment when its console is made
    try:
        result = CliRunner().invoke(app, [*path, "--help"], env=env, prog_name="wigwag")
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
    if result.exit_code != 0:
        raise RuntimeError(f"wigwag {' '.join(path)} --help exited {result.exit_code}: {result.output}")
    return "\n".join(line.rstrip() for line in result.stdout.splitlines()).strip("\n")


def reference_markdown() -> str:
    """The generated part of docs/cli.md: one section per command, with its help in a code block."""
    parts = []
    for path, command in commands():
        name = " ".join(["wigwag", *path])
        summary = (command.short_help or command.help or "").strip().split("\n")[0]
        parts.append(f"## `{name}`\n\n{summary}\n\n```text\n{help_text(path)}\n```\n")
    return "\n".join(parts)


def on_page_markdown(markdown: str, page: Any, **kwargs: Any) -> str:
    """Fill the marker of docs/cli.md; other pages pass through."""
    if MARKER not in markdown:
        return markdown
    return markdown.replace(MARKER, reference_markdown())
