"""Import hygiene: light packages stay light, and wigwag's packages import each other
without cycles."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

import wigwag

SRC = Path(wigwag.__file__).resolve().parent
#: Libraries that take seconds to import and that a robot back end or a controller never needs.
HEAVY = ("matplotlib", "mediapipe", "sklearn", "torch", "scipy", "cv2")

#: Imports that close a cycle between packages, as (importing file, imported package). Empty
#: since the split pipeline's nodes left ``ros`` for ``nodes``; do not add to it.
ALLOWED_CYCLE_EDGES: frozenset[tuple[str, str]] = frozenset()


@pytest.mark.parametrize("module", ["wigwag.robots", "wigwag.control"])
def test_importing_a_light_package_loads_no_heavy_library(module: str) -> None:
    code = f"import json, sys; import {module}; print(json.dumps(sorted(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    loaded = {name.partition(".")[0] for name in json.loads(done.stdout)}
    assert sorted(loaded.intersection(HEAVY)) == []


@pytest.mark.parametrize(
    "module", ["wigwag.recognizers", "wigwag.robots", "wigwag.control", "wigwag.features", "wigwag.app"]
)
def test_importing_a_package_does_not_load_the_jit_compiler(module: str) -> None:
    # numba takes about half a second to import: only a kernel's first use may load it.
    code = f"import json, sys; import {module}; print(json.dumps(sorted(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    loaded = {name.partition(".")[0] for name in json.loads(done.stdout)}
    assert sorted(loaded.intersection({"numba", "llvmlite"})) == []


def test_simulating_a_robot_in_a_world_loads_no_plotting_library() -> None:
    code = (
        "import sys; from wigwag.robots import SimRobot; from wigwag.types import NavigateTo\n"
        "robot = SimRobot(world='warehouse')\n"
        "robot.execute(NavigateTo(waypoint='B'), 0.0); robot.update(1.0)\n"
        "print('matplotlib' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert done.stdout.split() == ["False"]


def test_the_simulator_loads_on_first_use_of_sim_robot() -> None:
    code = (
        "import sys; import wigwag.robots as robots\n"
        "print('wigwag.robots.sim' in sys.modules, 'pydantic' in sys.modules)\n"
        "lazy = robots.SimRobot\n"
        "from wigwag.robots import SimRobot\n"
        "print(SimRobot is lazy, SimRobot.__module__, 'SimRobot' in dir(robots))"
    )
    done = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert done.stdout.split() == ["False", "False", "True", "wigwag.robots.sim", "True"]


def test_a_name_the_robots_package_lacks_is_an_attribute_error() -> None:
    import wigwag.robots

    with pytest.raises(AttributeError, match="no attribute 'Nope'"):
        wigwag.robots.Nope  # noqa: B018


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _top_level_imports(body: list[ast.stmt]) -> Iterator[ast.Import | ast.ImportFrom]:
    """Imports run when the module is imported: not those inside functions or classes, nor
    those under ``if TYPE_CHECKING``."""
    for node in body:
        if isinstance(node, ast.Import | ast.ImportFrom):
            yield node
        elif isinstance(node, ast.If):
            if not _is_type_checking(node.test):
                yield from _top_level_imports(node.body)
            yield from _top_level_imports(node.orelse)
        elif isinstance(node, ast.Try):
            for block in (node.body, node.orelse, node.finalbody, *(h.body for h in node.handlers)):
                yield from _top_level_imports(block)


def _unit(parts: tuple[str, ...]) -> str:
    """The package (or top-level module) of ``wigwag.<parts>``: ``robots`` for robots.sim."""
    return parts[0] if parts else "wigwag"


def _package_edges() -> dict[tuple[str, str], set[str]]:
    """(importing package, imported package) → the files (relative to src/wigwag) that import."""
    edges: dict[tuple[str, str], set[str]] = {}
    for path in sorted(SRC.rglob("*.py")):
        relative = path.relative_to(SRC)
        module = ("wigwag", *relative.with_suffix("").parts)
        package = module[:-1]  # what a relative import is relative to (for __init__ too)
        if module[-1] == "__init__":
            module = module[:-1]
        source = _unit(module[1:])
        for node in _top_level_imports(ast.parse(path.read_text(), str(path)).body):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            else:
                base = node.module or ""
                if node.level:
                    anchor = package[: len(package) - node.level + 1]
                    base = ".".join((*anchor, base) if base else anchor)
                # `from wigwag import robots` imports the package robots.
                targets = [f"{base}.{a.name}" for a in node.names] if base == "wigwag" else [base]
            for target in targets:
                parts = tuple(target.split("."))
                if parts[0] != "wigwag":
                    continue
                imported = _unit(parts[1:])
                if imported != source and ((SRC / imported).is_dir() or (SRC / f"{imported}.py").is_file()):
                    edges.setdefault((source, imported), set()).add(relative.as_posix())
    return edges


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a path that ends where it starts, or None."""
    state: dict[str, str] = {}  # "open" while on the current path, then "done"
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = "open"
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == "open":
                return [*path[path.index(nxt) :], nxt]
            if nxt not in state:
                found = visit(nxt)
                if found is not None:
                    return found
        state[node] = "done"
        path.pop()
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found is not None:
                return found
    return None


def test_wigwag_packages_import_each_other_without_cycles() -> None:
    graph: dict[str, set[str]] = {}
    for (source, imported), files in _package_edges().items():
        if any((file, imported) not in ALLOWED_CYCLE_EDGES for file in files):
            graph.setdefault(source, set()).add(imported)
    cycle = _cycle(graph)
    assert cycle is None, "packages import each other in a cycle: " + " -> ".join(cycle or [])


def test_the_cycle_finder_sees_a_cycle_and_the_edge_parser_sees_known_imports() -> None:
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": {"c"}}) is None
    edges = _package_edges()
    assert "robots/sim.py" in edges[("robots", "types")]
    # Imports inside functions do not count: open_source imports ros's BagSource when asked.
    assert ("sources", "ros") not in edges
