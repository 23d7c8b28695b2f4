"""A* compiled (numba) against the Python reference: the same paths, ties included."""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
import pytest

from wigwag import jit
from wigwag.robots import SimRobot
from wigwag.robots.navigation import _ASTAR, Cell, astar

pytestmark = pytest.mark.jit


def _reference(blocked: np.ndarray, start: Cell, goal: Cell) -> list[Cell] | None:
    with jit.disabled():
        return astar(blocked, start, goal)


def _cost(path: list[Cell]) -> float:
    return sum(math.dist(a, b) for a, b in itertools.pairwise(path))


def test_the_compiled_planner_finds_the_reference_path_on_random_grids() -> None:
    rng = np.random.default_rng(3)
    found = 0
    for _ in range(200):
        rows, cols = (int(n) for n in rng.integers(1, 45, 2))
        blocked = rng.random((rows, cols)) < rng.uniform(0.0, 0.45)
        start = (int(rng.integers(rows)), int(rng.integers(cols)))
        goal = (int(rng.integers(rows)), int(rng.integers(cols)))
        compiled, reference = astar(blocked, start, goal), _reference(blocked, start, goal)
        assert compiled == reference, (blocked.shape, start, goal)
        if compiled is not None:
            found += 1
            assert compiled[0] == start and compiled[-1] == goal
            assert all(not blocked[cell] for cell in compiled[1:])
            assert all(max(abs(a[0] - b[0]), abs(a[1] - b[1])) == 1 for a, b in itertools.pairwise(compiled))
    assert found > 50  # enough of the grids have a path for the comparison to mean something


def test_on_an_open_floor_the_tie_break_gives_the_reference_path_of_octile_length() -> None:
    # Many paths share the shortest length on an empty grid: only the same heap order
    # picks the same one.
    blocked = np.zeros((60, 90), dtype=bool)
    compiled = astar(blocked, (5, 3), (50, 80))
    assert compiled == _reference(blocked, (5, 3), (50, 80))
    assert compiled is not None
    assert _cost(compiled) == pytest.approx(45 * math.sqrt(2) + 32)


def test_a_large_heap_grows_and_an_enclosed_goal_gives_none() -> None:
    rng = np.random.default_rng(5)
    blocked = rng.random((300, 300)) < 0.2
    blocked[0, 0] = blocked[299, 299] = False
    assert astar(blocked, (0, 0), (299, 299)) == _reference(blocked, (0, 0), (299, 299))
    walled = np.zeros((20, 20), dtype=bool)
    walled[8:13, 8] = walled[8:13, 12] = walled[8, 8:13] = walled[12, 8:13] = True
    assert astar(walled, (0, 0), (10, 10)) is None


def test_a_sim_robot_warmed_up_plans_without_compiling() -> None:
    SimRobot(world="warehouse").warm_up()
    assert _ASTAR.signatures
    started = time.perf_counter()
    astar(np.zeros((4, 4), dtype=bool), (0, 0), (3, 3))
    assert time.perf_counter() - started < 0.2  # compiling takes seconds
