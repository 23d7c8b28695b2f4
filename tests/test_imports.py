"""Import hygiene: light packages stay light, and wigwag's packages import each other
without cycles."""

from __future__ import annotations

import ast
import importlib
import json
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

import wigwag

SRC = Path(wigwag.__file__).resolve().parent
#: Libraries that take seconds to import and that a robot back end or a controller never needs.
HEAVY = ("matplotlib", "mediapipe", "sklearn", "torch", "scipy", "cv2")

#: Libraries that ``wigwag --help`` and a ``wigwag run`` on a video with ``--robot log``
#: never use, so must not load (MediaPipe loads only when the estimator is built). Each
#: costs a second of start-up or tens of MiB of memory (issue 15).
STARTUP_HEAVY = (
    "sklearn",
    "scipy",
    "matplotlib",
    "torch",
    "hmmlearn",
    "dtaidistance",
    "numba",
    "foxglove",
    "av",
    "mediapipe",
    "cyclonedds",
)

#: Imports that close a cycle between packages, as (importing file, imported package). Empty
#: since the split pipeline's nodes left ``ros`` for ``nodes``; do not add to it.
ALLOWED_CYCLE_EDGES: frozenset[tuple[str, str]] = frozenset()


@pytest.mark.subprocess
@pytest.mark.parametrize("module", ["wigwag.robots", "wigwag.control"])
def test_importing_a_light_package_loads_no_heavy_library(module: str) -> None:
    code = f"import json, sys; import {module}; print(json.dumps(sorted(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    loaded = {name.partition(".")[0] for name in json.loads(done.stdout)}
    assert sorted(loaded.intersection(HEAVY)) == []


@pytest.mark.subprocess
@pytest.mark.parametrize(
    "module", ["wigwag.recognizers", "wigwag.robots", "wigwag.control", "wigwag.features", "wigwag.app"]
)
def test_importing_a_package_does_not_load_the_jit_compiler(module: str) -> None:
    # numba takes about half a second to import: only a kernel's first use may load it.
    code = f"import json, sys; import {module}; print(json.dumps(sorted(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    loaded = {name.partition(".")[0] for name in json.loads(done.stdout)}
    assert sorted(loaded.intersection({"numba", "llvmlite"})) == []


@pytest.mark.subprocess
def test_simulating_a_robot_in_a_world_loads_no_plotting_library() -> None:
    code = (
        "import sys; from wigwag.robots import SimRobot; from wigwag.types import NavigateTo\n"
        "robot = SimRobot(world='warehouse')\n"
        "robot.execute(NavigateTo(waypoint='B'), 0.0); robot.update(1.0)\n"
        "print('matplotlib' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert done.stdout.split() == ["False"]


@pytest.mark.subprocess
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


def _heavy_loaded(code: str, *, jit: bool = True) -> list[str]:
    """The STARTUP_HEAVY libraries loaded after running ``code`` in a fresh interpreter
    (``jit=False``: with wigwag's compiled kernels off, ``WIGWAG_NO_JIT=1``)."""
    probe = f"{code}\nimport json, sys; print(json.dumps(sorted(sys.modules)))"
    env = {key: value for key, value in os.environ.items() if key != "WIGWAG_NO_JIT"}
    if not jit:
        env["WIGWAG_NO_JIT"] = "1"
    done = subprocess.run([sys.executable, "-c", probe], check=True, capture_output=True, text=True, env=env)
    loaded = {name.partition(".")[0] for name in json.loads(done.stdout.splitlines()[-1])}
    return sorted(loaded.intersection(STARTUP_HEAVY))


# The CLI's commands: sys.exit is caught so that the probe can print what was imported.
_CLI = (
    "import sys\nfrom wigwag.cli import main\nsys.argv = ['wigwag', *{args!r}]\n"
    "try:\n    main()\nexcept SystemExit as exit:\n    assert not exit.code, exit.code\n"
)


@pytest.mark.subprocess
@pytest.mark.parametrize(
    "code",
    ["import wigwag.cli", _CLI.format(args=["--help"]), _CLI.format(args=["run", "--help"])],
    ids=["import", "help", "run-help"],
)
def test_the_cli_loads_no_heavy_library_before_a_command_needs_one(code: str) -> None:
    assert _heavy_loaded(code) == []


@pytest.fixture(scope="module")
def small_video(tmp_path_factory: pytest.TempPathFactory) -> Path:
    import cv2
    import numpy as np

    path = tmp_path_factory.mktemp("video") / "small.mp4"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"mp4v"), 25.0, (64, 48))
    for value in range(0, 250, 50):
        writer.write(np.full((48, 64, 3), value, np.uint8))
    writer.release()
    return path


@pytest.mark.subprocess
def test_a_run_on_a_video_to_the_log_robot_loads_no_heavy_library(small_video: Path) -> None:
    # Everything a pose run builds and runs, except MediaPipe itself (the passthrough
    # estimator stands in for it): source, pipeline, recognizer, filter, teleop, log robot.
    args = ["run", "--source", str(small_video), "--estimator", "passthrough", "--robot", "log", "--json"]
    assert _heavy_loaded(_CLI.format(args=args), jit=False) == []
    # With the compiled kernels on, the arm recognizer uses numba (which imports SciPy),
    # and nothing else heavy.
    assert _heavy_loaded(_CLI.format(args=args), jit=True) in ([], ["numba", "scipy"])


#: wigwag's own modules a teleop run never uses, whose import costs it start-up (issue 15).
RUN_UNUSED = (
    "wigwag.control.automaton",
    "wigwag.control.sequencer",
    "wigwag.robots.world",
    "wigwag.learn.training",
)


@pytest.mark.subprocess
def test_a_teleop_run_imports_neither_the_automaton_nor_the_world_nor_training(small_video: Path) -> None:
    args = ["run", "--source", str(small_video), "--estimator", "passthrough", "--robot", "log", "--json"]
    probe = f"{_CLI.format(args=args)}\nimport json, sys; print(json.dumps(sorted(sys.modules)))"
    env = {**os.environ, "WIGWAG_NO_JIT": "1"}
    done = subprocess.run([sys.executable, "-c", probe], check=True, capture_output=True, text=True, env=env)
    loaded = json.loads(done.stdout.splitlines()[-1])
    assert [m for m in loaded if m.startswith(RUN_UNUSED)] == []
    assert "rich.progress" not in loaded  # stderr is not a terminal: no bar is drawn


@pytest.mark.subprocess
def test_reading_a_dataset_loads_neither_scikit_learn_nor_matplotlib() -> None:
    # wigwag record and the dataset readers go through wigwag.learn; the splits and the
    # reports import their libraries when called.
    code = "import wigwag.learn.datasets, wigwag.learn.report, wigwag.learn.splits, wigwag.learn.training"
    assert _heavy_loaded(code) == []


@pytest.mark.parametrize("package", ["wigwag.learn", "wigwag.ros"])
def test_every_name_a_lazy_package_exports_resolves(package: str) -> None:
    module = importlib.import_module(package)
    missing = [name for name in module.__all__ if getattr(module, name, None) is None]
    assert missing == []
    assert set(module.__all__) <= set(dir(module))


@pytest.mark.subprocess
def test_the_probe_sees_a_heavy_library_when_one_is_imported() -> None:
    assert _heavy_loaded("import scipy.ndimage") == ["scipy"]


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


@pytest.mark.slow
def test_wigwag_packages_import_each_other_without_cycles() -> None:
    graph: dict[str, set[str]] = {}
    for (source, imported), files in _package_edges().items():
        if any((file, imported) not in ALLOWED_CYCLE_EDGES for file in files):
            graph.setdefault(source, set()).add(imported)
    cycle = _cycle(graph)
    assert cycle is None, "packages import each other in a cycle: " + " -> ".join(cycle or [])


@pytest.mark.slow
def test_the_cycle_finder_sees_a_cycle_and_the_edge_parser_sees_known_imports() -> None:
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": {"c"}}) is None
    edges = _package_edges()
    assert "robots/sim.py" in edges[("robots", "types")]
    # Imports inside functions do not count: open_source imports the bag's reader when asked.
    assert ("sources", "bags") in edges  # sources/bag.py, the BagSource, imports it on top
    assert "sources/base.py" not in edges[("sources", "bags")]


def test_ros_is_the_wire_and_imports_nothing_built_on_it() -> None:
    # Bags, the Foxglove view and the guard node are built on ros/, never the reverse; the
    # value types (a domain id checked once) are data, below every stage.
    imported = {target for (source, target) in _package_edges() if source == "ros"}
    assert imported <= {"codec", "errors", "lazy_exports", "types", "values"}, sorted(imported)
