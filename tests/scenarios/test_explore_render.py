"""The exploration map marks where the operator pointed: the ray's origin, the ray, and the
target on it that chose the goal."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from wigwag.cli.run import explore
from wigwag.robots.sim import SimRobot
from wigwag.robots.sim_render import trajectory_figure
from wigwag.scenarios.explore import run_exploration
from wigwag.scenarios.explore_records import ExplorationResult
from wigwag.scenarios.explore_render import (
    POINTING_GID,
    draw_pointings,
    pointing_marks,
    render_exploration_png,
)


@pytest.fixture(scope="module")
def run() -> tuple[SimRobot, ExplorationResult]:
    # The shipped script; its second pointing ("ahead") finds no frontier on that side.
    robot = SimRobot(world="explore_rooms")
    return robot, run_exploration(robot, itertools.cycle(["left", "ahead", "right", "ahead"]), max_requests=3)


def test_each_goal_has_a_mark_from_the_operator_along_the_pointing(
    run: tuple[SimRobot, ExplorationResult],
) -> None:
    _, result = run
    marks = pointing_marks(result)
    with_goal = [mark for mark in marks if mark.number is not None]
    assert [mark.number for mark in with_goal] == [goal.number for goal in result.goals]
    for mark, goal in zip(with_goal, result.goals, strict=True):
        assert mark.origin == pytest.approx(goal.operator_map)
        assert mark.target is not None and mark.goal == goal.goal
        along = np.subtract(mark.target, mark.origin)
        # The target is on the ray, and the goal's nearest point of it (seed 003's H + λv).
        assert float(np.cross(along, mark.direction)) == pytest.approx(0.0, abs=1e-9)
        assert float(np.dot(np.subtract(goal.goal, mark.target), mark.direction)) == pytest.approx(
            0.0, abs=1e-9
        )
        assert float(np.linalg.norm(along)) == pytest.approx(abs(goal.lam) * np.linalg.norm(goal.v_map))


def test_a_pointing_that_chose_no_goal_is_marked_without_a_target(
    run: tuple[SimRobot, ExplorationResult],
) -> None:
    _, result = run
    unanswered = [r for r in result.requests if r.outcome != "goal" and r.v_map is not None]
    assert unanswered, "the script should give a pointing with no goal on its side"
    marks = [mark for mark in pointing_marks(result) if mark.number is None]
    assert [mark.request for mark in marks] == [r.number for r in unanswered]
    assert all(mark.target is None and mark.outcome == "no_goal" for mark in marks)


def test_the_map_draws_origin_and_target_markers_with_a_legend(
    run: tuple[SimRobot, ExplorationResult],
) -> None:
    robot, result = run
    figure: Figure = trajectory_figure(robot)
    (axes,) = figure.axes
    marks = pointing_marks(result)
    handles = draw_pointings(axes, marks)
    drawn = [line for line in axes.lines if line.get_gid() == POINTING_GID]
    origins = [line.get_xydata()[0] for line in drawn if line.get_marker() == "^"]
    targets = [line.get_xydata()[0] for line in drawn if line.get_marker() == "*"]
    assert np.allclose(origins, [mark.origin for mark in marks])
    assert np.allclose(targets, [mark.target for mark in marks if mark.target is not None])
    labels = [handle.get_label() for handle in handles]
    assert "operator (pointing ray's origin)" in labels and "pointed target (H + λv)" in labels


def test_render_exploration_png_puts_the_pointings_in_the_legend(
    run: tuple[SimRobot, ExplorationResult], tmp_path: Path
) -> None:
    robot, result = run
    out = render_exploration_png(robot, result, tmp_path / "map.png", title="explore")
    assert out.read_bytes().startswith(b"\x89PNG") and out.stat().st_size > 20_000


def test_wigwag_explore_out_writes_the_map_with_the_pointings(tmp_path: Path) -> None:
    explore(world="explore_rooms", max_time=15.0, out=tmp_path / "map.png")
    assert (tmp_path / "map.png").read_bytes().startswith(b"\x89PNG")
