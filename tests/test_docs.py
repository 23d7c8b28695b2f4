"""The documentation: README.md and docs/*.md link only to what exists, their lists render as
lists on the site, mkdocs.yml's nav lists every page, and the committed command reference is
what the program prints.

The strict site build itself (``mkdocs build --strict``) runs in ``make test`` as ``make docs``,
not here: it takes about 20 s, and it checks the API reference, which pytest need not.
"""

from __future__ import annotations

import ast
import functools
import importlib.util
import re
from html.parser import HTMLParser
from pathlib import Path
from types import ModuleType
from typing import Any

import markdown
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


# A list item's first line: "- ", "* ", "+ " or "1. ", indented or not.
LIST_ITEM = re.compile(r"^(\s*)([-*+]|\d+\.)(\s+)(.*)$")
RUN_ON = "not rendered as a list item (no blank line before the list?)"
NOT_NESTED = (
    "not nested (indent sub-items and their paragraphs by 4 spaces; "
    "in an item of paragraphs, leave a blank line before a sub-list)"
)


@functools.cache
def _site_markdown() -> markdown.Markdown:
    """Python-Markdown with the extensions mkdocs.yml gives the site (what MkDocs renders with)."""
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    names, options = [], {}
    for entry in config["markdown_extensions"]:
        name, settings = next(iter(entry.items())) if isinstance(entry, dict) else (entry, None)
        names.append(name)
        options[name] = settings or {}
    return markdown.Markdown(extensions=names, extension_configs=options)


class _ListItemDepths(HTMLParser):
    """Each tag ``wwitem<N>x`` that opens the text of an ``<li>``, with how many ``<li>`` enclose it.

    A tag found anywhere else is an item run into the text before it (a paragraph, or the
    previous item), and is not recorded; one inside ``<pre>`` was in an indented code block.
    """

    def __init__(self) -> None:
        super().__init__()
        self.depth = 0
        self.item_opened = False
        self.in_pre = 0
        self.found: dict[int, int] = {}
        self.in_code: set[int] = set()

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.in_pre += tag == "pre"
        if tag == "li":
            self.depth += 1
            self.item_opened = True

    def handle_endtag(self, tag: str) -> None:
        self.in_pre -= tag == "pre"
        self.depth -= tag == "li"

    def handle_data(self, data: str) -> None:
        if self.in_pre:
            self.in_code.update(int(number) for number in re.findall(r"wwitem(\d+)x", data))
        elif self.item_opened and data.strip():
            self.item_opened = False
            if found := re.match(r"\s*wwitem(\d+)x", data):
                self.found[int(found.group(1))] = self.depth


def _unrendered_list_items(text: str) -> list[str]:
    """The list items of a Markdown text that the site would not render as the list they look like.

    Each list-item line outside code blocks gets a tag; the text is rendered as MkDocs renders
    it, and every tag must open an ``<li>`` of its own, nested at least as deep as its
    indentation says. Python-Markdown needs a blank line before a list (after a paragraph
    line, the items run on as text) and four spaces to nest one (with two, sub-items become
    siblings, and a two-space paragraph inside an item ends the list); in an item holding
    several paragraphs, a sub-list also needs a blank line before it. GitHub renders all of
    these as lists, so only a test sees the difference.
    """
    lines, fenced = text.splitlines(), False
    expected: dict[int, int] = {}
    indents: list[int] = []  # the indentation of each enclosing list item
    for number, line in enumerate(lines):
        if FENCE.match(line):
            fenced = not fenced
            continue
        item = LIST_ITEM.match(line)
        if fenced or not item:
            if line.strip() and not line[0].isspace():
                indents = []  # text at the margin: what follows is a new list, if any
            continue
        indent = len(item.group(1))
        while indents and indents[-1] >= indent:
            indents.pop()
        expected[number] = len(indents) + 1
        indents.append(indent)
        lines[number] = f"{item.group(1)}{item.group(2)}{item.group(3)}wwitem{number}x {item.group(4)}"
    if not expected:
        return []
    parser = _ListItemDepths()
    parser.feed(_site_markdown().reset().convert("\n".join(lines)))
    problems = []
    for number, depth in expected.items():
        if number in parser.in_code:
            continue
        found = parser.found.get(number, 0)
        if found == 0:
            problems.append(f"line {number + 1}: {RUN_ON}")
        elif found < depth:
            problems.append(f"line {number + 1}: {NOT_NESTED}")
    return problems


@pytest.mark.parametrize(
    "path", [ROOT / "README.md", *_pages()], ids=lambda p: str(Path(p).relative_to(ROOT))
)
def test_every_list_renders_as_a_list_on_the_site(path: Path) -> None:
    problems = _unrendered_list_items(path.read_text(encoding="utf-8"))
    assert not problems, f"{path.relative_to(ROOT)}: " + "; ".join(problems)


@pytest.mark.slow
def test_every_list_in_a_docstring_renders_as_a_list_on_the_api_pages() -> None:
    # mkdocstrings renders docstrings with the same Markdown as the pages.
    problems = []
    for source in sorted((ROOT / "src" / "wigwag").rglob("*.py")):
        for node in ast.walk(ast.parse(source.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
                where = f"{source.relative_to(ROOT)}:{getattr(node, 'lineno', 1)}"
                found = _unrendered_list_items(ast.get_docstring(node) or "")
                problems += [f"{where} docstring {problem}" for problem in found]
    assert not problems, "; ".join(problems)


def test_the_list_check_finds_a_list_run_into_a_paragraph_and_a_flattened_sub_list() -> None:
    page = (
        "Intro line:\n- runs on\n\nA paragraph.\n\n- fine\n  - two spaces\n- after\n\n"
        "  a two-space paragraph\n- runs on too\n\n1. first\n    - four spaces\n\n"
        "- loose\n\n    a second paragraph\n- runs into it\n\nCode:\n\n    - indented code\n\n"
        "```\ntext\n- in a code block\n```\n"
    )
    problems = _unrendered_list_items(page)
    assert [problem.split(":")[0] for problem in problems] == ["line 2", "line 7", "line 11", "line 19"]
    assert "no blank line" in problems[0] and "not nested" in problems[1]


def _nav_section(entries: list[Any], title: str) -> list[Any]:
    """The entries of the nav section called ``title`` among ``entries``."""
    return next(entry[title] for entry in entries if isinstance(entry, dict) and title in entry)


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


def test_the_api_reference_has_an_index_that_the_nav_opens_and_that_lists_every_module() -> None:
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    api = _nav_section(_nav_section(config["nav"], "Reference"), "API")
    # First and untitled: with navigation.indexes it is the API section's own page, /api/.
    assert api[0] == "api/index.md"
    assert "navigation.indexes" in config["theme"]["features"]
    listed = {target.partition("#")[0] for target in _links(DOCS / "api" / "index.md")}
    modules = {page.name for page in (DOCS / "api").glob("*.md")} - {"index.md"}
    assert not sorted(modules - listed), "API pages missing from docs/api/index.md"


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


@pytest.mark.slow
def test_the_committed_command_reference_is_what_the_program_prints() -> None:
    hook = _cli_reference()
    page = (DOCS / "cli.md").read_text(encoding="utf-8")
    _, committed, _ = hook.split_page(page)
    assert committed == hook.reference_markdown().strip("\n"), (
        "docs/cli.md differs from what the program prints: run `make cli-reference`"
    )


def test_the_command_reference_has_a_section_for_every_command() -> None:
    hook = _cli_reference()
    _, committed, _ = hook.split_page((DOCS / "cli.md").read_text(encoding="utf-8"))
    names = [" ".join(path) for path, _ in hook.commands()]
    # The commands a user reaches first, so the walk cannot silently stop at the top level.
    assert {"run", "demo", "train", "node controller", "macro run", "bag reindex"} <= set(names)
    for name in names:
        assert f"## `{' '.join(['wigwag', name]).strip()}`" in committed, name


@pytest.mark.slow
def test_the_docs_build_warns_when_the_command_reference_is_stale(caplog: pytest.LogCaptureFixture) -> None:
    hook = _cli_reference()
    page = (DOCS / "cli.md").read_text(encoding="utf-8")
    stale = page.replace("## `wigwag run`", "## `wigwag go`")
    with caplog.at_level("WARNING", logger="mkdocs"):
        assert hook.on_page_markdown(page, page=None) == page
        assert not caplog.records
        assert hook.on_page_markdown(stale, page=None) == page
    assert "make cli-reference" in caplog.text


def test_the_command_reference_shows_what_wigwag_help_prints() -> None:
    shown = " ".join(_cli_reference().help_text(["node", "controller"]).split())
    assert shown.startswith("Usage: wigwag node controller [OPTIONS]")
    assert "--namespace" in shown
