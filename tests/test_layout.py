"""The tests mirror ``src/wigwag``: each folder under ``tests/`` is a package of wigwag."""

from __future__ import annotations

from pathlib import Path

import wigwag

TESTS = Path(__file__).resolve().parent
SRC = Path(wigwag.__file__).resolve().parent


def _test_folders() -> list[Path]:
    return sorted(
        folder.relative_to(TESTS)
        for folder in TESTS.rglob("*")
        if folder.is_dir() and "__pycache__" not in folder.parts
    )


def test_the_tests_have_folders_to_check() -> None:
    assert Path("ros") in _test_folders()


def test_every_test_folder_names_a_package_of_wigwag() -> None:
    strays = [str(folder) for folder in _test_folders() if not (SRC / folder / "__init__.py").is_file()]
    assert not strays, f"tests/ folders with no package of the same path under src/wigwag/: {strays}"


def test_every_test_folder_is_a_package() -> None:
    # Without __init__.py two folders' test files of the same name would collide in pytest.
    bare = [str(folder) for folder in _test_folders() if not (TESTS / folder / "__init__.py").is_file()]
    assert not bare, f"tests/ folders without __init__.py: {bare}"
