"""The command reference (docs/cli.md), written from the typer app into the committed page.

docs/cli.md holds the help of ``wigwag`` and of every command and subcommand between two
marker lines, so the page reads on GitHub as on the site. ``make cli-reference`` (this file
run as a script) rewrites that part from the program. As an MkDocs hook (``hooks:`` in
mkdocs.yml) it warns when the committed page differs from what the program prints, which
fails ``mkdocs build --strict``; ``tests/test_docs.py`` checks the same, so the page cannot
drift from the program.
"""

from __future__ import annotations

import logging
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

START = "<!-- wigwag-cli-reference:start -->"
END = "<!-- wigwag-cli-reference:end -->"
PAGE = Path(__file__).resolve().parents[1] / "cli.md"
# What a terminal shows, and what fits the site's text column at desktop widths (about 80
# characters of code at Material's sizes): a wider table runs past the column's right edge.
WIDTH = "80"
log = logging.getLogger("mkdocs.hooks.cli_reference")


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
        # .no-wrap (docs/stylesheets/extra.css): the help's boxes keep their lines whole.
        parts.append(f"## `{name}`\n\n{summary}\n\n```{{.text .no-wrap}}\n{help_text(path)}\n```\n")
    return "\n".join(parts)


def split_page(page: str) -> tuple[str, str, str]:
    """The page before the start marker, the generated part between the markers, and the rest."""
    if START not in page or END not in page:
        raise ValueError(f"{PAGE}: no {START} ... {END} lines to hold the command reference")
    before, rest = page.split(START, 1)
    generated, after = rest.split(END, 1)
    return before, generated.strip("\n"), after


def with_reference(page: str) -> str:
    """``page`` with the part between its markers written anew from the program."""
    before, _, after = split_page(page)
    return f"{before}{START}\n\n{reference_markdown()}\n{END}{after}"


def on_page_markdown(markdown: str, page: Any, **kwargs: Any) -> str:
    """Warn (a failure under ``--strict``) when docs/cli.md is not what the program prints."""
    if START not in markdown:
        return markdown
    fresh = with_reference(markdown)
    if fresh != markdown:
        log.warning("docs/cli.md differs from what the program prints: run `make cli-reference`")
    return fresh


def main() -> int:
    """Rewrite docs/cli.md's command reference from the program."""
    page = PAGE.read_text(encoding="utf-8")
    fresh = with_reference(page)
    if fresh == page:
        print(f"{PAGE} is up to date")
    else:
        PAGE.write_text(fresh, encoding="utf-8")
        print(f"{PAGE} rewritten from the program")
    return 0


if __name__ == "__main__":
    sys.exit(main())
