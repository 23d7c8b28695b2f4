"""The test tiers hold: tests that need real data, a child process or DDS say so with a
marker, and ``make test-fast`` leaves out every tier marker that pyproject declares."""

from __future__ import annotations

import ast
import re
from collections.abc import Iterator
from pathlib import Path

import pytest
import tomllib

from tests import conftest
from tests.conftest import SHARED_DATA

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent

#: The markers that say what a test needs, beside pytest-xdist's grouping one.
TIERS = ("realdata", "slow", "jit", "dds", "subprocess")


def _declared_markers() -> dict[str, str]:
    with (ROOT / "pyproject.toml").open("rb") as file:
        lines = tomllib.load(file)["tool"]["pytest"]["ini_options"]["markers"]
    return dict(line.split(":", 1) for line in lines)


def _marks(decorators: list[ast.expr]) -> set[str]:
    """The marker names among decorators (``@pytest.mark.realdata``, ``@pytest.mark.jit``)
    or in a ``pytestmark`` value (a mark or a list of them)."""
    found = set()
    for node in decorators:
        for part in ast.walk(node):
            is_mark = isinstance(part, ast.Attribute) and isinstance(part.value, ast.Attribute)
            if is_mark and part.value.attr == "mark":
                found.add(part.attr)
    return found


def _names(node: ast.AST) -> set[str]:
    return {part.id for part in ast.walk(node) if isinstance(part, ast.Name)} | {
        part.arg for part in ast.walk(node) if isinstance(part, ast.arg)
    }


def _defined(statement: ast.stmt) -> set[str]:
    if isinstance(statement, ast.FunctionDef | ast.ClassDef):
        return {statement.name}
    if isinstance(statement, ast.Assign | ast.AnnAssign):
        targets = statement.targets if isinstance(statement, ast.Assign) else [statement.target]
        return {name.id for target in targets for name in ast.walk(target) if isinstance(name, ast.Name)}
    return set()


def _reading_names(tree: ast.Module) -> set[str]:
    """SHARED_DATA and every module-level constant, helper or fixture built on it."""
    reading = {"SHARED_DATA"}
    grew = True
    while grew:
        grew = False
        for statement in tree.body:
            names = _defined(statement) - reading
            if names and not any(name.startswith("test_") for name in names) and _names(statement) & reading:
                reading |= names
                grew = True
    return reading


def _tests(tree: ast.Module) -> Iterator[tuple[str, set[str], ast.FunctionDef]]:
    """(name, markers of its class, the function) of every test function in a module."""
    for statement in tree.body:
        if isinstance(statement, ast.FunctionDef) and statement.name.startswith("test_"):
            yield statement.name, set(), statement
        elif isinstance(statement, ast.ClassDef) and statement.name.startswith("Test"):
            for method in statement.body:
                if isinstance(method, ast.FunctionDef) and method.name.startswith("test_"):
                    yield f"{statement.name}::{method.name}", _marks(statement.decorator_list), method


def _module_marks(tree: ast.Module) -> set[str]:
    values = [
        statement.value
        for statement in tree.body
        if isinstance(statement, ast.Assign)
        and any(isinstance(target, ast.Name) and target.id == "pytestmark" for target in statement.targets)
    ]
    return _marks(values)


def _unmarked_readers(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    if "realdata" in _module_marks(tree):
        return []
    reading = _reading_names(tree)
    return [
        f"{path.relative_to(ROOT)}::{name}"
        for name, class_marks, function in _tests(tree)
        if "realdata" not in _marks(function.decorator_list) | class_marks and _names(function) & reading
    ]


def test_every_tier_marker_is_declared_with_its_meaning() -> None:
    declared = _declared_markers()
    for marker in TIERS:
        assert declared.get(marker, "").strip(), f"pyproject declares no meaning for the {marker} marker"


def test_every_test_that_reads_the_shared_data_is_marked_realdata() -> None:
    # Statically, through module constants and helpers (a video read by OpenCV opens no file
    # Python sees); tests/conftest.py also fails, while it runs, a test that opens a file there.
    files = sorted(
        path
        for path in TESTS.rglob("test_*.py")
        if "__pycache__" not in path.parts and path != Path(__file__)
    )
    unmarked = [test for path in files for test in _unmarked_readers(path)]
    assert not unmarked, "tests that use SHARED_DATA without @pytest.mark.realdata:\n" + "\n".join(unmarked)


def test_the_static_check_follows_constants_and_helpers() -> None:
    source = (
        "VIDEO = SHARED_DATA / 'v.mp4'\n"
        "def _frames():\n    return read(VIDEO)\n"
        "def test_reads():\n    _frames()\n"
        "@pytest.mark.realdata\ndef test_marked():\n    _frames()\n"
        "def test_unit():\n    assert 1\n"
    )
    tree = ast.parse(source)
    reading = _reading_names(tree)
    flagged = [name for name, _, function in _tests(tree) if _names(function) & reading]
    assert flagged == ["test_reads", "test_marked"]
    assert _marks(next(f for n, _, f in _tests(tree) if n == "test_marked").decorator_list) == {"realdata"}


def test_make_test_fast_leaves_out_every_tier() -> None:
    makefile = (ROOT / "Makefile").read_text(encoding="utf-8")
    recipe = re.search(r"^test-fast:.*\n((?:\t.*\n)+)", makefile, re.MULTILINE)
    assert recipe, "the Makefile has no test-fast target"
    expression = re.search(r"-m \"([^\"]+)\"", recipe.group(1))
    assert expression, "make test-fast selects no markers"
    assert set(re.findall(r"\w+", expression.group(1))) - {"not", "or", "and"} == set(TIERS)


def test_the_watch_sees_a_read_under_the_shared_data_only_while_a_test_runs() -> None:
    watch = conftest._TierWatch()
    watch.saw("realdata", "read a file")
    assert watch.found == {}
    watch.running = True
    watch.saw("realdata", "read a file")
    assert watch.found == {"realdata": "read a file"}


@pytest.mark.parametrize(
    ("path", "inside"),
    [
        (SHARED_DATA / "media" / "videos" / "thumbs_up.mp4", True),
        (SHARED_DATA, True),
        (Path(str(SHARED_DATA) + "_other") / "x.csv", False),
        (ROOT / "README.md", False),
        (3, False),
    ],
)
def test_a_path_counts_as_shared_data_only_under_its_folder(path: object, inside: bool) -> None:
    assert (conftest._shared_path(path) is not None) is inside
