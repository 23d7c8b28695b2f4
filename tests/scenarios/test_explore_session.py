"""Seed 003's demo run end to end in the simulator: a scripted (or simulated) operator
points, the robot picks frontier goals on what its laser has revealed, drives there and
asks again, until the shipped unknown worlds are explored."""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from wigwag.cli.run import explore as explore_command
from wigwag.control.explore import ExploreConfig, ExploreState, PointingDirection
from wigwag.robots.grid import FREE, OCCUPIED, UNKNOWN
from wigwag.robots.sim import SimRobot
from wigwag.robots.world import World
from wigwag.scenarios.explore import run_exploration
from wigwag.scenarios.explore_map import exploration_view, reachable_free
from wigwag.scenarios.explore_records import ExplorationResult, SessionFrame
from wigwag.scenarios.operator import (
    Direction,
    as_pointing,
    operator_pointing_at_largest_unexplored,
    pointing_from_skeleton,
)
from wigwag.skeletons import MP_POSE33
from wigwag.types import Cancel, NavigateTo, Skeleton, Stop

#: The scripted operator of the coverage tests: in the robot frame, as it stands each time.
SCRIPT = ("left", "ahead", "right", "ahead")

# Measured with SCRIPT (dt 0.1 s): explore_rooms 100 % in 226 s, explore_office 100 % in
# 363 s; the largest-unexplored operator 100 % in 261 s and 380 s. Bounds keep a margin.
COVERAGE = 0.95
TIME_BOUND = {"explore_rooms": 300.0, "explore_office": 480.0}


def explore(
    world: str, pointings: Iterable[Direction] | None = None, **options: Any
) -> tuple[SimRobot, ExplorationResult]:
    """A fresh robot in ``world`` run from ``pointings`` (default: SCRIPT, repeated)."""
    robot = SimRobot(world=world)
    script = itertools.cycle(SCRIPT) if pointings is None else pointings
    return robot, run_exploration(robot, script, **options)


def assert_never_collides(robot: SimRobot, result: ExplorationResult) -> None:
    world = robot.world
    assert world is not None
    assert result.trajectory
    assert not any(world.is_solid(x, y) for _, x, y, _ in result.trajectory)
    assert not any(world.collides(x, y) for _, x, y, _ in result.trajectory)


def first_goal_in_robot_frame(direction: Direction) -> tuple[float, float]:
    _, result = explore("explore_rooms", [direction], max_time=30.0)
    assert result.goals, result.failures
    return result.goals[0].in_robot_frame()


# --- covering the shipped worlds ---------------------------------------------------------


@pytest.mark.parametrize("world", ["explore_rooms", "explore_office"])
def test_a_scripted_operator_gets_the_unknown_world_explored_without_a_collision(world: str) -> None:
    robot, result = explore(world, max_time=600.0)
    assert result.finished, result.reason
    assert "no frontier left" in result.reason
    assert result.final_coverage >= COVERAGE
    assert result.duration <= TIME_BOUND[world]
    assert result.coverage[0][1] < 0.35  # the laser saw little from the start
    coverage = [c for _, c in result.coverage]
    assert coverage == sorted(coverage)  # the map only ever grows
    assert_never_collides(robot, result)
    assert len(result.goals) >= 5
    assert result.pointing_requests >= len(result.goals)
    assert result.distance > 30.0


def test_an_operator_who_points_at_the_largest_unexplored_region_also_covers_the_rooms() -> None:
    robot = SimRobot(world="explore_rooms")
    assert robot.world is not None
    result = run_exploration(robot, operator_pointing_at_largest_unexplored(robot.world), max_time=600.0)
    assert result.finished, result.reason
    assert result.final_coverage >= COVERAGE
    assert result.duration <= TIME_BOUND["explore_rooms"]
    assert_never_collides(robot, result)


def test_the_run_stops_at_max_time_and_says_so() -> None:
    _, result = explore("explore_rooms", max_time=20.0)
    assert not result.finished
    assert result.reason.startswith("max_time")
    assert result.final_time == pytest.approx(20.0)
    assert 0.0 < result.final_coverage < COVERAGE


# --- the seed's goal rule on the robot's map ---------------------------------------------


@pytest.mark.slow
def test_every_goal_lies_in_the_half_plane_the_operator_pointed_to() -> None:
    _, result = explore("explore_office", max_time=600.0)
    assert result.goals
    for goal in result.goals:
        x, y, yaw = goal.robot_pose
        # The robot-frame direction turned by the robot's yaw at the request is v_map ...
        c, s = math.cos(yaw), math.sin(yaw)
        vx, vy = goal.direction
        assert goal.v_map == pytest.approx((c * vx - s * vy, s * vx + c * vy))
        # ... and the goal lies beyond the line through the robot perpendicular to it.
        assert (goal.goal[0] - x) * goal.v_map[0] + (goal.goal[1] - y) * goal.v_map[1] > 0.0
        assert 0.0 < goal.weight <= 1.0
        assert 1 <= goal.in_half_plane <= goal.candidates


def test_pointing_left_or_right_at_the_start_sends_the_robot_to_that_side() -> None:
    left = first_goal_in_robot_frame("left")
    right = first_goal_in_robot_frame("right")
    # Golden: the robot starts in the hall facing +x; left is +y in its frame.
    assert left[1] > 1.0
    assert right[1] < -1.0
    ahead = first_goal_in_robot_frame("ahead")
    assert ahead[0] > 1.0


def test_an_angle_a_vector_and_a_name_are_the_same_direction() -> None:
    assert first_goal_in_robot_frame((0.0, 2.0)) == first_goal_in_robot_frame("left")
    # Not pi / 2: its cosine, 6e-17, would put goals straight ahead inside the half-plane.
    by_angle = first_goal_in_robot_frame(math.radians(60.0))
    assert by_angle == pytest.approx(first_goal_in_robot_frame((1.0, math.sqrt(3.0))))


def test_a_nan_direction_sends_nothing_and_is_reported() -> None:
    _, result = explore("explore_rooms", [math.nan, (math.nan, 1.0), (0.0, 0.0)], max_time=30.0)
    assert result.commands == ()
    assert result.goals == ()
    assert [f.kind for f in result.failures] == ["unusable_pointing"] * 3
    assert result.pointing_requests == 3
    assert "script ran out after 3" in result.reason
    assert result.distance == 0.0


def test_a_session_with_no_frontier_ends_at_once_with_a_reason() -> None:
    rows = ["##########", "#........#", "#........#", "##########"]
    robot = SimRobot(world=World.from_rows(rows, 0.5, start=[1.25, 0.75, 0.0], known=True))
    result = run_exploration(robot, itertools.cycle(SCRIPT), max_time=60.0)
    assert result.finished
    assert result.reason.startswith("no frontier left")
    assert result.commands == ()
    assert result.pointing_requests == 0
    assert result.final_time == result.start_time


def test_goals_that_time_out_are_cancelled_and_not_taken_for_a_finished_map() -> None:
    _, result = explore("explore_rooms", config=ExploreConfig(goal_timeout=5.0), max_time=300.0)
    assert result.goals and all(goal.status == "timeout" for goal in result.goals)
    assert sum(f.kind == "goal_timeout" for f in result.failures) == len(result.goals)
    kinds = [type(command) for _, command in result.commands]
    assert kinds.count(Cancel) == kinds.count(Stop) == kinds.count(NavigateTo) == len(result.goals)
    # Every frontier left was tried and given up on: the run says so and is not "finished".
    assert not result.finished
    assert result.reason.startswith("no untried frontier left")
    assert result.final_coverage < COVERAGE


def test_no_pointing_at_all_ends_the_script_without_moving() -> None:
    _, result = explore("explore_rooms", [None, None], max_time=30.0)
    assert [f.kind for f in result.failures] == ["no_pointing", "no_pointing"]
    assert result.commands == ()


def test_an_unknown_direction_name_is_rejected_with_a_hint() -> None:
    with pytest.raises(ValueError, match="did you mean 'left'"):
        as_pointing("lfet", operator_xy=(1.5, 0.0), since=0.0)
    with pytest.raises(TypeError, match=r"\['left'\]"):
        run_exploration(SimRobot(world="explore_rooms"), "left")


@pytest.mark.slow
def test_every_pointing_request_says_what_became_of_it() -> None:
    _, result = explore("explore_rooms", max_time=600.0)
    outcomes = [request.outcome for request in result.requests]
    assert len(outcomes) == result.pointing_requests
    assert set(outcomes) == {"goal", "no_goal"}  # the script always points somewhere usable
    led = [request.goal for request in result.requests if request.outcome == "goal"]
    assert led == [goal.number for goal in result.goals]  # one leg per pointing by default
    for goal in result.goals:
        request = result.requests[goal.request - 1]
        assert (request.direction, request.robot_pose, request.v_map) == (
            goal.direction,
            goal.robot_pose,
            goal.v_map,
        )
    refused = [r for r in result.requests if r.outcome == "no_goal"]
    assert all("pointed side" in r.reason for r in refused)
    assert len(refused) == sum(f.kind == "no_goal" for f in result.failures)


# --- replay, results, frames -------------------------------------------------------------


@pytest.mark.slow
def test_replaying_the_same_script_gives_the_same_goals_and_trajectory() -> None:
    _, first = explore("explore_rooms", max_time=80.0)
    _, second = explore("explore_rooms", max_time=80.0)
    assert len(first.goals) >= 3
    assert first.as_dict() == second.as_dict()
    assert first.trajectory == second.trajectory


def test_the_result_is_json_with_goals_scores_and_coverage_over_time() -> None:
    _, result = explore("explore_rooms", max_time=60.0)
    data = json.loads(json.dumps(result.as_dict()))
    assert data["world"] == "explore_rooms"
    assert data["pointing_requests"] == result.pointing_requests
    assert data["final_coverage"] == result.final_coverage
    goal = data["goals"][0]
    assert {"goal", "direction", "robot_pose", "d_line", "d_robot", "weight", "reason", "status"} <= set(goal)
    assert goal["status"] == "succeeded"
    assert data["commands"][0]["type"] == "navigate"
    times = [t for t, _ in data["coverage"]]
    assert times == sorted(times) and times[0] == 0.0
    assert "trajectory" not in data
    assert len(result.as_dict(trajectory=True)["trajectory"]) == len(result.trajectory)


def test_on_frame_sees_every_step_and_the_robot_shows_the_state() -> None:
    frames: list[SessionFrame] = []
    robot, result = explore("explore_rooms", max_time=12.0, on_frame=frames.append)
    assert [round(f.t, 6) for f in frames] == [round(0.1 * k, 6) for k in range(1, 121)]
    states = {f.state for f in frames}
    assert states == {
        ExploreState.WAITING_FOR_OPERATOR,
        ExploreState.READING_POINTING,
        ExploreState.EXPLORING,
    }
    assert robot.status_text is not None and robot.status_text.startswith(frames[-1].state.value)
    assert isinstance(result.commands[0][1], NavigateTo)


def test_the_goal_map_marks_where_the_robot_cannot_stand_and_exhausted_goals() -> None:
    robot = SimRobot(world="explore_rooms")
    world = robot.world
    assert world is not None
    plain = exploration_view(world)
    known = world.known.data
    assert np.array_equal(plain.data == UNKNOWN, known == UNKNOWN)
    squeezed = (known == FREE) & (plain.data == OCCUPIED)
    assert squeezed.any()  # the free cells along the walls the robot sees
    assert np.all(world.blocked(unknown_is_free=True)[squeezed])
    x, y, _ = world.start
    masked = exploration_view(world, [(x, y)], radius=0.5)
    assert masked.value_at(x, y) == OCCUPIED and plain.value_at(x, y) == FREE
    assert masked.value_at(x + 0.7, y) == plain.value_at(x + 0.7, y)
    assert reachable_free(world).sum() > 0.9 * (world.grid.data == FREE).sum()


# --- fed from a recognised pose ----------------------------------------------------------

# A person facing the camera, MediaPipe world axes (x to the image's right, y down, z away
# from the camera), origin between the hips; their right side is on the image's left.
TORSO = {
    "right_shoulder": (-0.2, -0.5, 0.0),
    "left_shoulder": (0.2, -0.5, 0.0),
    "right_hip": (-0.12, 0.0, 0.0),
    "left_hip": (0.12, 0.0, 0.0),
    "left_elbow": (0.22, -0.22, 0.0),
    "left_wrist": (0.23, 0.05, 0.0),
}


def body(arm: dict[str, tuple[float, float, float]]) -> Skeleton:
    """An MP_POSE33 body, world landmarks as given and image points of an orthographic view."""
    points = np.full((len(MP_POSE33), 3), np.nan)
    world = np.full((len(MP_POSE33), 3), np.nan)
    for name, xyz in (TORSO | arm).items():
        i = MP_POSE33.index(name)
        world[i] = xyz
        points[i] = (0.5 + xyz[0] / 2, 0.5 + xyz[1] / 2, xyz[2] / 2)
    scores = np.where(np.isnan(points[:, 0]), 0.0, 0.9)
    return Skeleton(MP_POSE33, points, scores, world, image_size=(640, 640))


# The right arm held out straight to the person's right: towards the robot's left.
POINTING_TO_THEIR_RIGHT = body({"right_elbow": (-0.47, -0.5, 0.0), "right_wrist": (-0.74, -0.5, 0.0)})
ARMS_DOWN = body({"right_elbow": (-0.22, -0.22, 0.0), "right_wrist": (-0.23, 0.05, 0.0)})


def test_a_body_pointing_to_its_right_gives_the_robots_left_from_the_skeleton() -> None:
    pointing = pointing_from_skeleton(POINTING_TO_THEIR_RIGHT, t=4.0)
    assert isinstance(pointing, PointingDirection)
    np.testing.assert_allclose(pointing.v, [0.0, 1.0], atol=1e-9)
    np.testing.assert_allclose(pointing.operator_xy, [1.5, 0.0], atol=1e-9)
    assert pointing.since == 4.0
    assert pointing_from_skeleton(ARMS_DOWN) is None


def test_the_session_fed_from_a_skeleton_explores_to_the_robots_left() -> None:
    pointing = pointing_from_skeleton(POINTING_TO_THEIR_RIGHT)
    assert pointing is not None
    _, result = explore("explore_rooms", [pointing], max_time=30.0)
    assert result.goals[0].in_robot_frame()[1] > 1.0
    assert result.goals[0].in_robot_frame() == pytest.approx(first_goal_in_robot_frame("left"))


@pytest.mark.slow
def test_the_explore_command_maps_the_rooms_and_refuses_an_unknown_pointing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    picture = tmp_path / "explore.png"
    assert explore_command(world="explore_rooms", out=picture, json_output=True) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["finished"] and summary["final_coverage"] >= 0.95
    assert picture.stat().st_size > 10_000
    assert explore_command(script="left,sideways") == 2
    assert "sideways" in capsys.readouterr().err
