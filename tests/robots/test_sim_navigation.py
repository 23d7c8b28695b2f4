"""Planning, path following, and the simulator in a world: navigation, parcels, exploration."""

from __future__ import annotations

import inspect
import itertools
import logging
import math
import re
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import imageio.v3 as iio
import numpy as np
import pytest

from wigwag.robots import SimRobot, create_robot
from wigwag.robots.grid import FREE, UNKNOWN, OccupancyGrid
from wigwag.robots.navigation import (
    FollowerSettings,
    FollowState,
    astar,
    follow_path,
    inflate,
    line_of_sight,
    path_length,
    plan_path,
    simplify,
)
from wigwag.robots.sim_render import write_frames
from wigwag.robots.sim_tasks import NavigationTask, SimTask
from wigwag.robots.world import World, load_world
from wigwag.types import Cancel, NavigateTo, Publish, Stop, Task, TaskStatus, Velocity

from . import test_robots as contract

FPS = 25
ARM = "/control_arm"
STRING = "std_msgs.msg.String"


def grid(*rows: str) -> np.ndarray:
    """A blocked-cell array from characters, first row = row 0 (``#`` blocked)."""
    return np.array([[c == "#" for c in row] for row in rows])


def run(robot: SimRobot, task: Task, t: float, *, limit: float = 120.0) -> float:
    """Advance frame by frame until the task has finished or ``limit`` seconds passed."""
    end = t + limit
    while task.status in (TaskStatus.ACTIVE, TaskStatus.PENDING) and t < end:
        t = round(t + 1 / FPS, 6)
        robot.update(t)
    return t


def arm(robot: SimRobot, text: str, t: float) -> Task:
    task = robot.execute(Publish(ARM, STRING, {"data": text}), t)
    assert task is not None
    return task


def warehouse_robot(**options: Any) -> SimRobot:
    return SimRobot(world=load_world("warehouse"), **options)


def corridor(known: bool = True) -> World:
    """A 10 m x 2 m corridor, start at its west end facing east."""
    return World.from_rows(["#" * 22, "#" + "." * 20 + "#", "#" + "." * 20 + "#", "#" * 22], 0.5,
                           start=[1.0, 1.0, 0.0], known=known)  # fmt: skip


# --- A* --------------------------------------------------------------------------------


def test_astar_takes_the_diagonal_across_an_open_floor() -> None:
    assert astar(grid("....", "....", "....", "...."), (0, 0), (3, 3)) == [(0, 0), (1, 1), (2, 2), (3, 3)]


def test_astar_goes_around_a_wall_through_its_only_gap() -> None:
    blocked = grid(
        ".....",
        "####.",
        ".....",
    )
    # No corner cutting: the path rounds the wall's end square by square.
    assert astar(blocked, (0, 0), (2, 0)) == [
        (0, 0), (0, 1), (0, 2), (0, 3), (0, 4), (1, 4), (2, 4), (2, 3), (2, 2), (2, 1), (2, 0),
    ]  # fmt: skip


def test_astar_never_cuts_a_corner() -> None:
    # The only way from the top-left to the bottom-right cell is a diagonal squeezed between
    # two blocked corners; without corner cutting there is no path at all.
    assert astar(grid(".#", "#."), (0, 0), (1, 1)) is None
    # With one side open, the path steps around the corner instead of across it.
    assert astar(grid("..", "#."), (0, 0), (1, 1)) == [(0, 0), (0, 1), (1, 1)]


def test_astar_returns_none_when_the_goal_is_walled_off_blocked_or_outside() -> None:
    blocked = grid(
        "..#..",
        "..#..",
        "..#..",
    )
    assert astar(blocked, (0, 0), (0, 4)) is None
    assert astar(blocked, (0, 0), (0, 2)) is None
    assert astar(blocked, (0, 0), (0, 9)) is None


def test_astar_starts_from_a_blocked_cell_the_robot_already_occupies() -> None:
    assert astar(grid("#..", "..."), (0, 0), (0, 2)) == [(0, 0), (0, 1), (0, 2)]


@pytest.mark.parametrize("seed", range(8))
def test_astar_finds_a_shortest_valid_path_on_random_mazes_or_none_when_there_is_none(seed: int) -> None:
    rng = np.random.default_rng(seed)
    blocked = rng.random((30, 30)) < 0.3
    blocked[0, 0] = blocked[29, 29] = False
    path = astar(blocked, (0, 0), (29, 29))
    shortest = _dijkstra(blocked, (0, 0), (29, 29))  # over the same moves
    if path is None:
        assert shortest == math.inf
        return
    assert path[0] == (0, 0) and path[-1] == (29, 29)
    steps = np.abs(np.diff(np.array(path), axis=0))
    assert np.all(steps.max(axis=1) == 1)  # 8-connected
    assert not any(blocked[c] for c in path)
    for (r0, c0), (r1, c1) in itertools.pairwise(path):
        if r0 != r1 and c0 != c1:
            assert not blocked[r0, c1] and not blocked[r1, c0]  # no corner cut
    # Costs in integer milli-cells (1.414 per diagonal) can pick a path longer by 0.0002 m
    # per diagonal step; nothing more.
    assert _cost(path) == pytest.approx(shortest, rel=1e-3)


def test_astar_plans_across_a_200_by_200_serpentine_in_well_under_a_second() -> None:
    # A regression guard, not a benchmark: the worst case floods ~36 000 cells.
    blocked = np.zeros((200, 200), dtype=bool)
    for k, row in enumerate(range(5, 200, 10)):
        blocked[row, :] = True
        blocked[row, : 5 if k % 2 else 0] = False  # gaps alternate between the two ends
        blocked[row, 200 if k % 2 else -5 :] = False
    began = time.perf_counter()
    path = astar(blocked, (0, 0), (199, 0))
    elapsed = time.perf_counter() - began
    assert path is not None and len(path) > 3000
    assert elapsed < 0.5


# --- Inflation, line of sight, simplification -------------------------------------------


def test_inflation_blocks_every_cell_within_the_radius_of_a_wall_and_of_the_edges() -> None:
    solid = np.zeros((15, 15), dtype=bool)
    solid[7, 7] = True
    grown = inflate(solid, 0.15, 0.1)
    # Cells two apart come within 0.1 m of the wall cell; diagonally two apart, 0.14 m.
    assert grown[7, 5] and grown[5, 7] and grown[5, 5] and grown[9, 9]
    assert not grown[7, 4] and not grown[4, 4]
    # Beyond the edges counts as solid: the two outer rings are blocked, the third is not.
    assert grown[:2].all() and grown[-2:].all() and grown[:, :2].all() and grown[:, -2:].all()
    assert not grown[2, 2:-2].any()
    assert not inflate(np.zeros((9, 9), dtype=bool), 0.05, 0.1)[1:-1, 1:-1].any()


def test_line_of_sight_refuses_a_segment_that_grazes_a_blocked_cell() -> None:
    blocked = grid(
        ".....",
        "..#..",
        ".....",
    )
    assert line_of_sight(blocked, (0, 0), (0, 4))
    assert not line_of_sight(blocked, (0, 0), (2, 4))
    assert not line_of_sight(blocked, (0, 1), (1, 3))


def test_simplify_keeps_only_the_turns_that_a_straight_line_cannot_skip() -> None:
    blocked = grid(
        ".......",
        ".......",
        "#####..",
        ".......",
    )
    path = astar(blocked, (3, 0), (0, 0))
    assert path is not None
    assert simplify(path, blocked) == [(3, 0), (3, 5), (1, 5), (0, 0)]


def test_plan_path_goes_through_unknown_space_only_when_told_it_is_free() -> None:
    data = np.full((10, 30), FREE, dtype=np.int8)
    data[:, 10:20] = UNKNOWN
    world_grid = OccupancyGrid(data, 0.1)
    assert plan_path(world_grid, (0.5, 0.5), (2.5, 0.5), robot_radius=0.1) is None
    path = plan_path(world_grid, (0.5, 0.5), (2.5, 0.5), robot_radius=0.1, unknown_is_free=True)
    assert path is not None
    assert path[0] == (0.5, 0.5) and path[-1] == (2.5, 0.5)


# --- The follower ----------------------------------------------------------------------


def test_the_follower_keeps_to_the_limits_turns_at_corners_and_ends_facing_the_goal_yaw() -> None:
    settings = FollowerSettings(max_linear=0.5, max_angular=1.5, max_linear_accel=1.0, max_angular_accel=3.0)
    path = [(0.0, 0.0), (2.0, 0.0), (2.0, 1.5)]
    x, y, yaw, state = 0.0, 0.0, math.pi, FollowState()  # facing away from the path
    deviation = 0.0
    for _ in range(3000):
        linear, angular, state = follow_path((x, y, yaw), path, state, settings, goal_yaw=math.pi)
        assert abs(linear) <= 0.5 + 1e-12 and abs(angular) <= 1.5 + 1e-12
        if state.done:
            break
        # An ideal unicycle is enough to check the geometry of the commands.
        x += linear * 0.01 * math.cos(yaw)
        y += linear * 0.01 * math.sin(yaw)
        yaw = math.remainder(yaw + angular * 0.01, math.tau)
        deviation = max(deviation, min(abs(y) if x <= 2.0 else 9.0, abs(x - 2.0) if y >= 0 else 9.0))
    assert state.done
    assert math.dist((x, y), (2.0, 1.5)) < 0.05
    assert abs(math.remainder(yaw - math.pi, math.tau)) < 0.05
    assert deviation < 0.03


# --- Navigating in the warehouse -------------------------------------------------------


@pytest.mark.parametrize("waypoint", ["A", "B", "C", "F"])
def test_navigation_to_a_warehouse_position_succeeds_in_bounded_time_and_never_touches_an_inflated_cell(
    waypoint: str,
) -> None:
    robot = warehouse_robot()
    world = robot.world
    assert world is not None
    task = robot.execute(NavigateTo(waypoint=waypoint), 0.0)
    assert isinstance(task, NavigationTask)
    assert task.status is TaskStatus.ACTIVE
    t = run(robot, task, 0.0)
    assert task.status is TaskStatus.SUCCEEDED, task.reason
    assert t < 60.0
    goal = world.waypoints[waypoint]
    assert math.dist((robot.state.x, robot.state.y), (goal.x, goal.y)) <= 0.05
    assert (robot.state.linear, robot.state.angular) == (0, 0)
    assert all(world.inflated.value_at(s.x, s.y) == FREE for s in robot.trajectory)
    assert min(world.clearance(s.x, s.y) for s in robot.trajectory) >= world.robot_radius


def test_navigation_keeps_to_the_acceleration_limits() -> None:
    robot = warehouse_robot()
    task = robot.execute(NavigateTo(waypoint="B"), 0.0)
    assert task is not None
    run(robot, task, 0.0)
    states = robot.trajectory
    dt = np.diff([s.t for s in states])
    assert np.all(np.abs(np.diff([s.linear for s in states])) <= 1.0 * dt + 1e-9)
    assert np.all(np.abs(np.diff([s.angular for s in states])) <= 3.0 * dt + 1e-9)
    assert max(abs(s.linear) for s in states) <= 0.5 + 1e-9


def test_navigation_feedback_reports_the_remaining_distance_shrinking_to_zero() -> None:
    robot = warehouse_robot()
    task = robot.execute(NavigateTo(waypoint="B"), 0.0)
    assert task is not None
    first = task.feedback["distance_remaining"]
    assert first == pytest.approx(path_length(robot.navigation.path if robot.navigation else []))
    assert task.feedback["goal"] == {"x": 8.25, "y": 9.75, "yaw": None, "waypoint": "B"}
    robot.update(10.0)
    middle = task.feedback["distance_remaining"]
    assert 0 < middle < first - 2.0
    assert task.feedback["navigation_time"] == pytest.approx(10.0)
    run(robot, task, 10.0)
    assert task.feedback["distance_remaining"] == 0.0


def test_navigation_to_coordinates_ends_facing_the_requested_yaw() -> None:
    robot = warehouse_robot()
    task = robot.execute(NavigateTo(x=3.0, y=2.25, yaw=-math.pi / 2), 0.0)
    assert isinstance(task, NavigationTask)
    run(robot, task, 0.0)
    assert task.status is TaskStatus.SUCCEEDED, task.reason
    assert math.dist((robot.state.x, robot.state.y), (3.0, 2.25)) <= 0.05
    assert abs(math.remainder(robot.state.yaw + math.pi / 2, math.tau)) <= 0.05


def test_the_command_timeout_does_not_stop_a_robot_that_navigates_on_its_own() -> None:
    robot = warehouse_robot(command_timeout=0.5)
    task = robot.execute(NavigateTo(waypoint="B"), 0.0)
    assert task is not None
    robot.update(5.0)
    assert task.status is TaskStatus.ACTIVE
    assert robot.distance_travelled() > 1.0
    run(robot, task, 5.0)
    assert task.status is TaskStatus.SUCCEEDED


@pytest.mark.parametrize(
    ("command", "reason"),
    [
        (NavigateTo(waypoint="Z"), r"unknown waypoint 'Z'; waypoints: A, B, C, D, E, F, G, H, dock"),
        (NavigateTo(x=4.0, y=8.25), r"the goal \(4\.00, 8\.25\) is inside a wall"),
        (NavigateTo(x=4.0, y=7.9), r"too close to a wall for the robot \(radius 0\.2 m\)"),
        (NavigateTo(x=30.0, y=1.0), r"outside the map \(x 0\.\.20, y 0\.\.11 m\)"),
        (NavigateTo(x=1.0), r"a goal needs a waypoint, or both x and y"),
        (NavigateTo(x=math.nan, y=1.0), r"not finite"),
    ],
)
def test_a_goal_that_cannot_be_reached_fails_at_once_with_a_reason(command: NavigateTo, reason: str) -> None:
    robot = warehouse_robot()
    task = robot.execute(command, 0.0)
    assert isinstance(task, NavigationTask)
    assert task.status is TaskStatus.FAILED
    assert task.done
    assert robot.distance_travelled() == 0.0
    assert re.search(reason, task.reason), task.reason


def test_a_goal_walled_off_from_the_robot_fails_as_unreachable() -> None:
    world = World.from_rows(
        ["#########", "#...#...#", "#...#...#", "#########"], 0.5, start=[0.75, 0.75, 0.0]
    )
    robot = SimRobot(world=world)
    task = robot.execute(NavigateTo(x=3.25, y=0.75), 0.0)
    assert task is not None
    assert task.status is TaskStatus.FAILED
    assert "no path from (0.75, 0.75) to (3.25, 0.75): unreachable" in getattr(task, "reason", "")


def test_navigate_without_a_world_is_logged_and_ignored(caplog: pytest.LogCaptureFixture) -> None:
    robot = SimRobot()
    with caplog.at_level(logging.WARNING, logger="wigwag.robots.sim"):
        assert robot.execute(NavigateTo(waypoint="B"), 0.0) is None
        assert robot.execute(Publish(ARM, STRING, "pick_up D"), 0.0) is None
    assert "NavigateTo is not supported without a world" in caplog.text
    assert robot.published == []


# --- Cancelling and pre-empting ---------------------------------------------------------


def test_cancel_stops_the_robot_and_reports_cancelled() -> None:
    robot = warehouse_robot()
    task = robot.execute(NavigateTo(waypoint="B"), 0.0)
    assert task is not None
    robot.update(6.0)
    assert robot.state.linear > 0 or robot.state.angular != 0
    robot.execute(Cancel(), 6.0)
    assert task.status is TaskStatus.CANCELLED
    robot.update(7.0)
    assert (robot.state.linear, robot.state.angular) == (0, 0)
    resting = robot.state
    robot.update(20.0)
    assert (robot.state.x, robot.state.y) == (resting.x, resting.y)


def test_cancelling_through_the_task_handle_brakes_the_robot() -> None:
    robot = warehouse_robot()
    task = robot.execute(NavigateTo(waypoint="B"), 0.0)
    assert task is not None
    robot.update(6.0)
    task.cancel()
    robot.update(7.0)
    assert task.status is TaskStatus.CANCELLED
    assert robot.navigation is None
    assert (robot.state.linear, robot.state.angular) == (0, 0)


def test_stop_brakes_and_cancels_the_navigation() -> None:
    robot = warehouse_robot()
    task = robot.execute(NavigateTo(waypoint="B"), 0.0)
    assert task is not None
    robot.update(6.0)
    robot.execute(Stop(), 6.0)
    assert task.status is TaskStatus.CANCELLED
    assert getattr(task, "reason", "") == "stopped"
    robot.update(7.0)
    assert (robot.state.linear, robot.state.angular) == (0, 0)


def test_a_velocity_command_pre_empts_the_navigation_and_the_operator_drives_again() -> None:
    robot = warehouse_robot()
    task = robot.execute(NavigateTo(waypoint="B"), 0.0)
    assert task is not None
    robot.update(3.0)
    contract.drive(robot, Velocity(0.0, 1.0), 3.0, 4.0)
    assert task.status is TaskStatus.CANCELLED
    assert "pre-empted by a Velocity" in getattr(task, "reason", "")
    assert robot.state.angular == pytest.approx(1.0)
    assert robot.state.linear == pytest.approx(0.0)


def test_a_new_goal_replaces_the_current_one() -> None:
    robot = warehouse_robot()
    first = robot.execute(NavigateTo(waypoint="B"), 0.0)
    robot.update(4.0)
    second = robot.execute(NavigateTo(waypoint="A"), 4.0)
    assert first is not None and second is not None
    assert first.status is TaskStatus.CANCELLED
    assert getattr(first, "reason", "") == "replaced by a new goal"
    run(robot, second, 4.0)
    assert second.status is TaskStatus.SUCCEEDED


# --- Walls -----------------------------------------------------------------------------


def test_teleop_into_a_wall_stops_the_robot_at_the_wall_and_it_can_back_away() -> None:
    robot = SimRobot(world=corridor())
    world = robot.world
    assert world is not None
    contract.drive(robot, Velocity(0.5, 0.0), 0.0, 30.0)  # 10 m corridor, 15 m of driving
    x_wall = 10.5  # the east wall's face
    assert robot.state.x == pytest.approx(x_wall - world.robot_radius, abs=0.01)
    assert robot.state.x <= x_wall - world.robot_radius + 1e-9
    assert robot.state.linear == 0
    assert min(world.clearance(s.x, s.y) for s in robot.trajectory) >= world.robot_radius - 1e-9
    contract.drive(robot, Velocity(-0.3, 0.0), 30.0, 32.0)
    assert robot.state.x < x_wall - world.robot_radius - 0.3


def test_a_robot_cannot_be_placed_inside_a_wall() -> None:
    with pytest.raises(ValueError, match="inside a wall"):
        SimRobot(world=corridor(), x=0.1, y=0.1)


def test_the_sim_is_built_by_name_with_a_shipped_world() -> None:
    robot = create_robot("sim", world="warehouse")
    assert isinstance(robot, SimRobot)
    assert robot.world is not None
    assert (robot.state.x, robot.state.y) == (0.75, 0.75)  # the dock
    assert robot.state.yaw == pytest.approx(math.pi / 2, abs=1e-4)


# --- Parcels ---------------------------------------------------------------------------


def test_picking_up_a_parcel_out_of_reach_fails_with_its_distance_and_place() -> None:
    robot = warehouse_robot()
    task = arm(robot, "pick_up D", 0.0)
    assert task.status is TaskStatus.FAILED
    assert getattr(task, "reason", "") == "parcel D is 11.7 m away at B"
    assert robot.carrying is None


def test_picking_up_a_parcel_in_reach_succeeds_and_the_parcel_rides_with_the_robot() -> None:
    robot = warehouse_robot()
    world = robot.world
    assert world is not None
    nav = robot.execute(NavigateTo(waypoint="B"), 0.0)
    assert nav is not None
    t = run(robot, nav, 0.0)
    task = arm(robot, "pick_up D", t)
    assert task.status is TaskStatus.SUCCEEDED
    assert task.feedback == {"parcel": "D", "from": "B"}
    assert robot.carrying == "D" and world.carried == "D"
    assert world.parcel_at("D") is None
    contract.drive(robot, Velocity(0.3, 0.0), t, t + 2.0)
    parcel = world.parcels["D"]
    assert parcel.carried
    assert (parcel.x, parcel.y) == (robot.state.x, robot.state.y)


def test_dropping_at_c_leaves_the_parcel_at_c() -> None:
    robot = warehouse_robot()
    world = robot.world
    assert world is not None
    to_b = robot.execute(NavigateTo(waypoint="B"), 0.0)
    assert to_b is not None
    t = run(robot, to_b, 0.0)
    arm(robot, "pick_up D", t)
    to_c = robot.execute(NavigateTo(waypoint="C"), t)
    assert to_c is not None
    t = run(robot, to_c, t)
    task = arm(robot, "drop_down", t)
    assert task.status is TaskStatus.SUCCEEDED
    assert task.feedback["at"] == "C"
    assert world.parcel_at("D") == "C"
    assert robot.carrying is None
    robot.execute(Velocity(-0.2, 0.0), t)
    robot.update(t + 1.0)
    assert world.parcel_at("D") == "C"  # it stays behind


def test_dropping_with_nothing_carried_fails() -> None:
    task = arm(warehouse_robot(), "drop_down", 0.0)
    assert task.status is TaskStatus.FAILED
    assert getattr(task, "reason", "") == "not carrying a parcel"


@pytest.mark.parametrize(
    ("data", "reason"),
    [
        ("pick_up Q", "no parcel 'Q'; parcels: A, D, K, M"),
        ({"data": "wave"}, "unknown arm command 'wave'"),
        ({"text": "pick_up D"}, "an arm command is a string"),
        (42, "an arm command is a string"),
    ],
)
def test_arm_commands_that_make_no_sense_fail_with_a_reason(data: object, reason: str) -> None:
    robot = SimRobot(world=load_world("warehouse"), x=8.25, y=9.75)
    task = robot.execute(Publish(ARM, STRING, data), 0.0)
    assert task is not None and task.status is TaskStatus.FAILED
    assert reason in getattr(task, "reason", "")


def test_the_arm_accepts_a_plain_string_and_refuses_a_second_parcel() -> None:
    robot = SimRobot(world=load_world("warehouse"), x=18.25, y=9.75)  # at E, where K waits
    assert arm(robot, "pick_up K", 0.0).status is TaskStatus.SUCCEEDED
    task = robot.execute(Publish("control_arm", STRING, "pick_up K"), 0.0)
    assert task is not None and task.status is TaskStatus.FAILED
    assert getattr(task, "reason", "") == "already carrying K"


def test_an_arm_command_sent_while_driving_waits_and_acts_on_arrival() -> None:
    robot = warehouse_robot()
    nav = robot.execute(NavigateTo(waypoint="B"), 0.0)
    assert nav is not None
    pick = arm(robot, "pick_up D", 1.0)
    assert pick.status is TaskStatus.PENDING
    run(robot, nav, 1.0)
    assert nav.status is TaskStatus.SUCCEEDED
    assert pick.status is TaskStatus.SUCCEEDED
    assert robot.carrying == "D"


def test_an_arm_command_waiting_for_a_cancelled_navigation_is_cancelled_too() -> None:
    robot = warehouse_robot()
    nav = robot.execute(NavigateTo(waypoint="B"), 0.0)
    pick = arm(robot, "pick_up D", 1.0)
    robot.execute(Cancel(), 2.0)
    assert nav is not None and nav.status is TaskStatus.CANCELLED
    assert pick.status is TaskStatus.CANCELLED
    assert robot.carrying is None


def test_other_topics_are_recorded_and_succeed() -> None:
    robot = warehouse_robot()
    command = Publish("/led", STRING, {"data": "green"})
    task = robot.execute(command, 1.5)
    assert isinstance(task, SimTask)
    assert task.status is TaskStatus.SUCCEEDED
    assert robot.published == [(1.5, command)]


def test_seed_001_go_to_b_pick_up_d_go_to_c_drop_down_ends_with_d_at_c() -> None:
    # Section 4.3.4 of seed 001, as the automaton's commands, each sent once the previous
    # one has finished (the automaton waits for every result).
    robot = warehouse_robot()
    world = robot.world
    assert world is not None
    t = 0.0
    commands = [
        NavigateTo(waypoint="B"),
        Publish(ARM, STRING, {"data": "pick_up D"}),
        NavigateTo(waypoint="C"),
        Publish(ARM, STRING, {"data": "drop_down"}),
    ]
    for command in commands:
        task = robot.execute(command, t)
        assert task is not None
        t = run(robot, task, t)
        assert task.status is TaskStatus.SUCCEEDED, f"{command}: {getattr(task, 'reason', '')}"
    assert world.parcel_at("D") == "C"
    assert t < 120.0
    assert all(world.inflated.value_at(s.x, s.y) == FREE for s in robot.trajectory)


# --- Exploration -----------------------------------------------------------------------


def test_driving_around_an_unknown_world_reveals_cells_and_known_grows() -> None:
    robot = SimRobot(world=load_world("explore_rooms"))
    world = robot.world
    assert world is not None
    at_start = world.known_fraction()
    assert 0 < at_start < 0.5  # the laser has seen the hall around the start only
    t = 0.0
    for waypoint in ("A", "C"):
        task = robot.execute(NavigateTo(waypoint=waypoint), t)
        assert task is not None
        t = run(robot, task, t)
        assert task.status is TaskStatus.SUCCEEDED, getattr(task, "reason", "")
    assert world.known_fraction() > at_start + 0.2
    assert all(world.inflated.value_at(s.x, s.y) == FREE for s in robot.trajectory)


def test_the_robot_replans_when_its_laser_reveals_a_wall_across_the_path() -> None:
    rows = [
        "####################",
        "#.........#........#",
        "#.........#........#",
        "#.........#........#",
        "#..................#",
        "####################",
    ]
    world = World.from_rows(rows, 0.5, start=[1.0, 2.25, 0.0], known=False, sensor_range=2.0)
    robot = SimRobot(world=world)
    task = robot.execute(NavigateTo(x=8.0, y=2.25), 0.0)
    assert isinstance(task, NavigationTask)
    assert task.path == [(1.0, 2.25), (8.0, 2.25)]  # straight through the unknown
    run(robot, task, 0.0)
    assert task.status is TaskStatus.SUCCEEDED, task.reason
    assert task.replans >= 1
    assert min(s.y for s in robot.trajectory) < 1.0  # it went round by the door
    assert min(world.clearance(s.x, s.y) for s in robot.trajectory) >= world.robot_radius


def test_planning_through_unexplored_space_can_be_turned_off() -> None:
    robot = SimRobot(world=corridor(known=False), plan_through_unknown=False)
    task = robot.execute(NavigateTo(x=9.0, y=1.0), 0.0)
    assert task is not None and task.status is TaskStatus.FAILED
    assert "unexplored" in getattr(task, "reason", "")


# --- The robot contract, in a world -----------------------------------------------------

#: The contract tests of tests/robots/test_robots.py: those run for every registered robot's name.
CONTRACT = [
    test
    for key, test in vars(contract).items()
    if key.startswith("test_") and callable(test) and list(inspect.signature(test).parameters)[:1] == ["name"]
]


def open_room() -> World:
    """A 10 m square room centred on the origin, the start at the origin facing +x."""
    rows = ["#" * 20] + ["#" + "." * 18 + "#"] * 18 + ["#" * 20]
    return World.from_rows(rows, 0.5, origin=[-5.0, -5.0], start=[0.0, 0.0, 0.0])


@pytest.mark.parametrize("test", CONTRACT, ids=lambda f: f.__name__)
def test_the_simulator_in_a_world_keeps_the_robot_contract(
    test: Callable[..., None], monkeypatch: pytest.MonkeyPatch
) -> None:
    def build(name: str, **options: Any) -> SimRobot:
        assert name == "sim"
        return SimRobot(world=open_room(), **options)

    monkeypatch.setattr(contract, "create_robot", build)
    if "bad" in inspect.signature(test).parameters:
        for bad in (math.nan, math.inf):
            test("sim", bad)
    else:
        test("sim")


# --- Rendering -------------------------------------------------------------------------


def test_the_map_plot_shows_walls_waypoints_the_path_and_a_status_line(tmp_path: Path) -> None:
    robot = warehouse_robot()
    task = robot.execute(NavigateTo(waypoint="B"), 0.0)
    assert task is not None
    robot.update(8.0)
    out = robot.render_trajectory_png(tmp_path / "map.png", status_text="state q2 — going to B")
    img = cv2.imread(str(out))
    assert img is not None and img.shape[1] > 500
    dark = (img.max(axis=2) < 60).mean()
    assert dark > 0.05  # walls and shelves
    green = np.all(np.abs(img.astype(int) - np.array([44, 160, 44])) < 40, axis=2)  # tab:green path
    assert green.sum() > 50


def test_the_map_image_and_minimap_show_the_map_parcels_and_the_carried_parcel() -> None:
    robot = SimRobot(world=load_world("warehouse"), x=8.25, y=9.75)
    robot.status_text = "state q3 — carrying D"
    frame = robot.map_image(400)
    assert frame.shape[1] == 400 and frame.dtype == np.uint8
    assert (frame[:22].max(axis=2) > 200).any()  # the status line
    parcel = np.all(np.abs(frame.astype(int) - np.array([40, 90, 160])) < 10, axis=2)
    assert parcel.any()
    mini = robot.minimap(200)
    assert mini.shape == (200, 200, 3)
    # South of B, 1.25 m away, lies a shelf: light pixels below the centre; north, the hall's
    # wall 1 m away.
    assert mini[100 + round(1.25 * 40), 100].min() > 150
    assert mini[100 - round(1.0 * 40), 100].min() > 150
    assert mini[100 - round(0.5 * 40), 100].max() < 60  # free floor between
    arm(robot, "pick_up D", 0.0)
    assert robot.carrying == "D"
    on_robot = robot.minimap(200)
    assert not np.array_equal(on_robot, mini)


def test_unexplored_cells_are_grey_on_the_exploration_map() -> None:
    robot = SimRobot(world=load_world("explore_rooms"))
    frame = robot.map_image(320)
    grey = np.all(frame[22:] == 78, axis=2)
    assert grey.mean() > 0.3


def test_frames_are_written_as_an_animated_gif(tmp_path: Path) -> None:
    robot = warehouse_robot()
    robot.execute(NavigateTo(waypoint="A"), 0.0)
    frames = []
    for k in range(5):
        robot.update(float(k))
        frames.append(robot.map_image(200))
    out = write_frames(frames, tmp_path / "drive.gif", fps=5)
    assert iio.imread(out).shape[0] == 5


def test_frames_are_written_as_an_h264_video_into_missing_folders(tmp_path: Path) -> None:
    import av

    robot = warehouse_robot()
    frames = [robot.map_image(201) for _ in range(4)]  # an odd width, as map_image gives any
    out = write_frames(frames, tmp_path / "new" / "drive.mp4", fps=5)
    with av.open(str(out)) as container:
        stream = container.streams.video[0]
        assert (stream.codec_context.name, stream.average_rate) == ("h264", 5)
        assert sum(1 for _ in container.decode(stream)) == 4


# --- Helpers for the optimality check ---------------------------------------------------


def _cost(path: list[tuple[int, int]]) -> float:
    return sum(math.dist(a, b) for a, b in itertools.pairwise(path))


def _dijkstra(blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> float:
    import heapq

    rows, cols = blocked.shape
    best = {start: 0.0}
    heap = [(0.0, start)]
    while heap:
        d, (r, c) = heapq.heappop(heap)
        if (r, c) == goal:
            return d
        if d > best[(r, c)]:
            continue
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                nr, nc = r + dr, c + dc
                if (dr, dc) == (0, 0) or not (0 <= nr < rows and 0 <= nc < cols) or blocked[nr, nc]:
                    continue
                if dr and dc and (blocked[r + dr, c] or blocked[r, c + dc]):
                    continue
                nd = d + math.hypot(dr, dc)
                if nd < best.get((nr, nc), math.inf):
                    best[(nr, nc)] = nd
                    heapq.heappush(heap, (nd, (nr, nc)))
    return math.inf
