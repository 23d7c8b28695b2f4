"""The documentation: README.md and docs/*.md link only to what exists, mkdocs.yml's nav lists
every page, and the generated command reference names every command.

The strict site build itself (``mkdocs build --strict``) runs in ``make test`` as ``make docs``,
not here: it takes about 20 s, and it checks the API reference, which pytest need not.
"""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
# Links in Markdown: [text](target) and ![alt](target), target up to a space or ")".
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
FENCE = re.compile(r"^\s*(```|~~~)")
CODE_SPAN = re.compile(r"`[^`]*`")
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")


def _pages() -> list[Path]:
    """Every Markdown page of the site (docs/hooks/ holds code, not pages)."""
    return sorted(page for page in DOCS.rglob("*.md") if "hooks" not in page.relative_to(DOCS).parts)


def _prose(path: Path) -> list[str]:
    """The lines of a Markdown file outside code blocks, with inline code removed."""
    lines, fenced = [], False
    for line in path.read_text(encoding="utf-8").splitlines():
        if FENCE.match(line):
            fenced = not fenced
            continue
        if not fenced:
            lines.append(CODE_SPAN.sub("", line))
    return lines


def _slug(heading: str) -> str:
    """The anchor MkDocs gives a heading (Python-Markdown's toc ``slugify``, on ASCII text)."""
    text = re.sub(r"[^\w\s-]", "", heading.replace("`", "")).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def _anchors(path: Path) -> set[str]:
    return {_slug(match.group(2)) for line in _prose(path) if (match := HEADING.match(line))}


def _links(path: Path) -> list[str]:
    return [target for line in _prose(path) for target in LINK.findall(line)]


def _broken_links(path: Path) -> list[str]:
    broken = []
    for target in _links(path):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto: are not checked
            continue
        file_part, _, anchor = target.partition("#")
        linked = (path.parent / file_part).resolve() if file_part else path
        if not linked.exists():
            broken.append(f"{target} (no file {linked})")
        elif anchor and linked.suffix == ".md" and anchor not in _anchors(linked):
            broken.append(f"{target} (no heading #{anchor} in {linked.name})")
    return broken


@pytest.mark.parametrize(
    "path", [ROOT / "README.md", *_pages()], ids=lambda p: str(Path(p).relative_to(ROOT))
)
def test_every_relative_link_points_to_an_existing_file_and_heading(path: Path) -> None:
    assert not _broken_links(path), f"{path.relative_to(ROOT)}: broken links {_broken_links(path)}"


def test_the_link_check_finds_a_broken_link_and_a_missing_anchor(tmp_path: Path) -> None:
    (tmp_path / "other.md").write_text("# Other page\n\n## A section\n")
    page = tmp_path / "page.md"
    page.write_text(
        "[ok](other.md#a-section) [gone](missing.md) [no anchor](other.md#nowhere)\n"
        "`[in code](missing.md)`\n```\n[in a block](missing.md)\n```\n[web](https://example.org/x)\n"
    )
    broken = _broken_links(page)
    assert len(broken) == 2
    assert broken[0].startswith("missing.md") and broken[1].startswith("other.md#nowhere")


def _nav_files(entries: Any) -> list[str]:
    files: list[str] = []
    for entry in entries:
        if isinstance(entry, str):
            files.append(entry)
        elif isinstance(entry, dict):
            for value in entry.values():
                files.extend([value] if isinstance(value, str) else _nav_files(value))
    return files


def test_the_mkdocs_nav_lists_every_page_and_only_pages_that_exist() -> None:
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    listed = _nav_files(config["nav"])
    pages = [str(page.relative_to(DOCS)) for page in _pages()]
    assert not sorted(set(pages) - set(listed)), "docs pages missing from mkdocs.yml's nav"
    assert not sorted(set(listed) - set(pages)), "mkdocs.yml's nav lists pages that do not exist"
    assert len(listed) == len(set(listed)), "a page is listed twice in mkdocs.yml's nav"


def test_the_readme_links_into_docs_relatively_so_github_shows_them() -> None:
    targets = _links(ROOT / "README.md")
    assert any(target.startswith("docs/") and target.endswith(".md") for target in targets)
    assert not [t for t in targets if "site/" in t or t.startswith("/")]


def _cli_reference() -> ModuleType:
    spec = importlib.util.spec_from_file_location("cli_reference", DOCS / "hooks" / "cli_reference.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_command_reference_has_a_section_for_every_command(monkeypatch: pytest.MonkeyPatch) -> None:
    hook = _cli_reference()
    # Rendering all help takes seconds; the real rendering is checked once below, and
    # ``make docs`` renders every command (the hook raises when a --help fails).
    monkeypatch.setattr(hook, "help_text", lambda path: "help of " + " ".join(path))
    page = (DOCS / "cli.md").read_text(encoding="utf-8")
    assert hook.MARKER in page
    written = hook.on_page_markdown(page, page=None)
    names = [" ".join(path) for path, _ in hook.commands()]
    # The commands a user reaches first, so the walk cannot silently stop at the top level.
    assert {"run", "demo", "train", "node controller", "macro run", "bag reindex"} <= set(names)
    for name in names:
        assert f"## `{' '.join(['wigwag', name]).strip()}`" in written, name
    assert hook.MARKER not in written


def test_the_command_reference_shows_what_wigwag_help_prints() -> None:
    shown = " ".join(_cli_reference().help_text(["node", "controller"]).split())
    assert shown.startswith("Usage: wigwag node controller [OPTIONS]")
    assert "--namespace" in shown
