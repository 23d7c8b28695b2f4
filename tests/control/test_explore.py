"""Exploration by pointing (seed 003): frontiers on hand-drawn grids, the goal a pointing
line chooses (equations 1–3 checked by hand), and the interaction state machine."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wigwag.control.explore import (
    TRANSITIONS,
    ExploreConfig,
    ExploreController,
    ExploreInputs,
    ExploreState,
    FrontierGoal,
    PointingDirection,
    choose_goal,
    frontier_cells,
    frontier_goals,
    pointing_line_terms,
    robot_point_to_map,
    robot_vector_to_map,
)
from wigwag.features.pointing import arm_pointing_ray, pointing_in_robot_frame
from wigwag.robots.grid import OccupancyGrid
from wigwag.skeletons import MP_POSE33
from wigwag.types import Cancel, Event, NavigateTo, Skeleton, Stop, TaskStatus

W, R, E = ExploreState.WAITING_FOR_OPERATOR, ExploreState.READING_POINTING, ExploreState.EXPLORING
_CELLS = {"?": -1, ".": 0, "#": 100}


def _grid(text: str, *, resolution: float = 1.0, origin: tuple[float, float] = (0.0, 0.0)) -> OccupancyGrid:
    """A grid drawn as a map: the top line is the highest row (largest y), x grows to the
    right; ``?`` unknown, ``.`` free, ``#`` occupied."""
    lines = [line.strip() for line in text.strip().splitlines()]
    data = np.array([[_CELLS[c] for c in line] for line in reversed(lines)], dtype=np.int8)
    return OccupancyGrid(data, resolution, origin)


# The robot's local map with the robot at (0, 0) in the middle: 10 x 10 metres known, unknown
# beyond on its left (+y, top) and on its right (-y, bottom).
LEFT_AND_RIGHT = _grid(
    "\n".join(["??????????"] * 2 + [".........."] * 10 + ["??????????"] * 2),
    origin=(-5.0, -7.0),
)
LEFT_GOAL = (-0.5, 4.5)
RIGHT_GOAL = (-0.5, -4.5)
OPERATOR = (1.5, 0.0)  # in front of the robot, facing it


# --- frontiers ---------------------------------------------------------------------------


def test_the_frontier_of_the_golden_grid_is_the_two_rows_next_to_the_unknown() -> None:
    mask = frontier_cells(LEFT_AND_RIGHT)
    expected = np.zeros((14, 10), dtype=bool)
    expected[[2, 11], :] = True
    np.testing.assert_array_equal(mask, expected)


def test_the_golden_grid_gives_one_goal_per_side_snapped_onto_its_frontier() -> None:
    goals = frontier_goals(LEFT_AND_RIGHT)
    assert [(g.x, g.y) for g in goals] == [RIGHT_GOAL, LEFT_GOAL]
    assert [g.size for g in goals] == [10, 10]
    # Ten cells centred between columns 4 and 5: the tie goes to the first, column 4.
    assert [g.cell for g in goals] == [(2, 4), (11, 4)]
    assert goals[0].centroid == pytest.approx((0.0, -4.5))
    assert goals[0].yaw == pytest.approx(-math.pi / 2)
    assert goals[1].yaw == pytest.approx(math.pi / 2)


def test_a_free_cell_is_a_frontier_by_its_four_or_eight_neighbours() -> None:
    grid = _grid(
        """
        .....
        .....
        ..?..
        .....
        .....
        """
    )
    assert frontier_cells(grid).sum() == 4
    assert frontier_cells(grid, connectivity=8).sum() == 8
    with pytest.raises(ValueError, match="connectivity"):
        frontier_cells(grid, connectivity=6)


def test_a_goal_is_a_frontier_cell_even_when_the_centroid_is_not() -> None:
    grid = _grid(
        """
        .....
        .....
        ..?..
        .....
        .....
        """
    )
    (goal,) = frontier_goals(grid, min_size=1)
    assert goal.size == 4
    assert goal.centroid == pytest.approx((2.5, 2.5))  # the unknown cell itself
    assert goal.cell == (1, 2)  # the four are equally near: the first in row order
    assert frontier_cells(grid)[goal.cell]
    assert goal.yaw is None  # unknown on every side


def test_an_obstacle_splits_a_frontier_and_small_clusters_are_dropped() -> None:
    grid = _grid(
        """
        ??????????
        ....#.....
        ..........
        """
    )
    goals = frontier_goals(grid, min_size=1)
    assert [g.size for g in goals] == [4, 5]
    assert [g.cell for g in goals] == [(1, 1), (1, 7)]
    assert [g.size for g in frontier_goals(grid, min_size=5)] == [5]
    with pytest.raises(ValueError, match="min_size"):
        frontier_goals(grid, min_size=0)


def test_occupied_cells_and_a_known_map_have_no_frontier() -> None:
    walled = _grid(
        """
        ?????
        #####
        .....
        """
    )
    assert not frontier_cells(walled).any()
    assert frontier_goals(_grid("...\n...")) == []


def test_the_grid_edge_counts_as_unknown_only_when_asked() -> None:
    grid = _grid("....\n....\n....")
    assert not frontier_cells(grid).any()
    edge = frontier_cells(grid, edge_is_unknown=True)
    assert edge.sum() == 10 and not edge[1, 1:3].any()
    # Along the edge the clusters join into one ring.
    assert [g.size for g in frontier_goals(grid, edge_is_unknown=True)] == [10]
    joined = frontier_goals(LEFT_AND_RIGHT, edge_is_unknown=True)
    assert [g.size for g in joined] == [10 + 10 + 2 * 8]


def test_goals_are_placed_by_the_grid_resolution_and_origin() -> None:
    grid = _grid(
        """
        ????
        ....
        ....
        """,
        resolution=0.5,
        origin=(1.0, 2.0),
    )
    (goal,) = frontier_goals(grid)
    assert goal.cell == (1, 1)
    assert (goal.x, goal.y) == grid.to_world(1, 1)
    assert (goal.x, goal.y) == pytest.approx((1.75, 2.75))


# --- equations 1-3 and the choice --------------------------------------------------------


def test_equations_one_to_three_match_hand_computed_values() -> None:
    # H = (1, 2), v = (2, 0) (not a unit vector), G = (4, 5): G - H = (3, 3),
    # λ = (3·2 + 3·0) / 4 = 1.5, λv = (3, 0), d_Gv = |(0, 3)| = 3,
    # d_λR = |(1, 2) + (3, 0)| = |(4, 2)| = √20; with the robot at (1, 0), |(3, 2)| = √13.
    lam, d_line, d_robot = pointing_line_terms(np.array([[4.0, 5.0]]), (2.0, 0.0), (1.0, 2.0))
    assert lam.tolist() == [1.5] and d_line.tolist() == [3.0]
    assert d_robot[0] == pytest.approx(math.sqrt(20.0))
    _, _, elsewhere = pointing_line_terms(np.array([[4.0, 5.0]]), (2.0, 0.0), (1.0, 2.0), (1.0, 0.0))
    assert elsewhere[0] == pytest.approx(math.sqrt(13.0))


def test_pointing_left_picks_the_left_frontier_and_right_the_right() -> None:
    goals = frontier_goals(LEFT_AND_RIGHT)
    left = choose_goal(goals, (0.0, 1.0), OPERATOR)
    right = choose_goal(goals, (0.0, -1.0), OPERATOR)
    assert left.goal is not None and (left.goal.x, left.goal.y) == LEFT_GOAL and left.index == 1
    assert right.goal is not None and (right.goal.x, right.goal.y) == RIGHT_GOAL and right.index == 0
    # By hand for the left goal: G - H = (-2, 4.5), λ = 4.5, d_Gv = 2, foot (1.5, 4.5), d_λR = √22.5.
    chosen = left.scores[1]
    assert chosen.in_half_plane and chosen.lam == pytest.approx(4.5) and chosen.d_line == pytest.approx(2.0)
    assert chosen.d_robot == pytest.approx(math.sqrt(22.5))
    assert chosen.weight == pytest.approx(math.exp(-2.0 - math.sqrt(22.5) / 2.0))
    other = left.scores[0]
    assert not other.in_half_plane and other.weight == 0.0 and other.lam == pytest.approx(-4.5)


def test_a_goal_behind_the_half_plane_is_never_chosen_even_on_the_line_and_nearest() -> None:
    behind = FrontierGoal(-0.5, 0.0)  # on the pointing line, 0.5 m from the robot
    ahead = FrontierGoal(4.0, 2.0)  # 2 m off the line, its foot 4 m away
    choice = choose_goal([behind, ahead], (1.0, 0.0), OPERATOR)
    assert choice.goal is ahead
    assert choice.scores[0].d_line == 0.0 and choice.scores[0].d_robot == pytest.approx(0.5)
    assert not choice.scores[0].in_half_plane and choice.scores[0].weight == 0.0
    only_behind = choose_goal([behind], (1.0, 0.0), OPERATOR)
    assert only_behind.goal is None and only_behind.index is None
    assert "pointed side" in only_behind.reason


def test_a_goal_on_the_half_planes_boundary_is_outside_even_when_the_angle_rounds() -> None:
    # Pointing left as the angle pi/2: its cosine is 6e-17, not 0. The goal straight ahead
    # lies on the boundary and must not count as "on the pointed side".
    ahead = FrontierGoal(3.5, 0.0)
    left = FrontierGoal(0.3, 3.5)
    v = (math.cos(math.pi / 2), math.sin(math.pi / 2))
    choice = choose_goal([ahead, left], v, (1.5, 0.0))
    assert choice.goal is left
    assert not choice.scores[0].in_half_plane


def test_the_half_plane_is_bounded_at_the_robot_or_at_the_operator() -> None:
    # The operator stands front-left and points left; the goal is left of the robot but
    # behind the operator's hand (λ = -1).
    goal = FrontierGoal(0.0, 1.0)
    assert choose_goal([goal], (0.0, 1.0), (1.5, 2.0)).goal is goal
    assert choose_goal([goal], (0.0, 1.0), (1.5, 2.0), half_plane="operator").goal is None


def test_the_two_weighting_steps_trade_line_distance_against_robot_distance() -> None:
    on_the_line = FrontierGoal(1.5, 4.0)  # d_Gv 0, d_λR |(1.5, 4)| = 4.272
    near_the_robot = FrontierGoal(0.0, 1.5)  # λ 1.5, d_Gv 1.5, d_λR |(1.5, 1.5)| = 2.121
    goals = [on_the_line, near_the_robot]
    # Defaults: −(0 + 4.272/2) = −2.136 beats −(1.5 + 2.121/2) = −2.561.
    default = choose_goal(goals, (0.0, 1.0), OPERATOR)
    assert default.goal is on_the_line
    assert [s.weight for s in default.scores] == pytest.approx(
        [math.exp(-math.hypot(1.5, 4.0) / 2.0), math.exp(-1.5 - math.hypot(1.5, 1.5) / 2.0)]
    )
    # Weighting robot distance as much as the line: −4.272 loses to −3.621.
    assert choose_goal(goals, (0.0, 1.0), OPERATOR, robot_scale=1.0).goal is near_the_robot
    assert choose_goal(goals, (0.0, 1.0), OPERATOR, robot_scale=math.inf).goal is on_the_line


def test_equal_weights_go_to_the_first_goal() -> None:
    first, second = FrontierGoal(3.0, 1.0), FrontierGoal(3.0, -1.0)
    choice = choose_goal([first, second], (1.0, 0.0), (0.0, 0.0))
    assert choice.scores[0].weight == choice.scores[1].weight
    assert choice.goal is first and choice.index == 0


def test_no_goals_or_a_bad_direction_are_answered_clearly() -> None:
    empty = choose_goal([], (1.0, 0.0), OPERATOR)
    assert empty.goal is None and empty.scores == () and "no frontier goals" in empty.reason
    for bad in ((0.0, 0.0), (math.nan, 1.0)):
        with pytest.raises(ValueError, match="v"):
            choose_goal([FrontierGoal(1.0, 1.0)], bad, OPERATOR)
    with pytest.raises(ValueError, match="operator_xy"):
        choose_goal([FrontierGoal(1.0, 1.0)], (1.0, 0.0), (math.inf, 0.0))


def test_robot_frame_vectors_and_points_turn_into_the_map_frame() -> None:
    pose = (10.0, 5.0, math.pi / 2)  # facing map +y, so its left is map -x
    np.testing.assert_allclose(robot_vector_to_map(pose, (0.0, 1.0)), [-1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(robot_point_to_map(pose, (1.5, 0.0)), [10.0, 6.5], atol=1e-12)


# --- the state machine -------------------------------------------------------------------


def _left(since: float = 0.9) -> PointingDirection:
    return PointingDirection(np.array([0.0, 1.0]), np.array(OPERATOR), since)


def _right(since: float = 0.9) -> PointingDirection:
    return PointingDirection(np.array([0.0, -1.0]), np.array(OPERATOR), since)


def _seen(**kwargs: object) -> ExploreInputs:
    """Inputs with the operator in view and the golden map, unless ``grid`` says otherwise."""
    return ExploreInputs(**({"operator_seen": True, "grid": LEFT_AND_RIGHT} | kwargs))  # type: ignore[arg-type]


def _controller_in(state: ExploreState, config: ExploreConfig | None = None) -> ExploreController:
    """A controller brought into ``state``: operator seen at t=0, pointing left at t=1."""
    controller = ExploreController(config)
    if state is not W:
        controller.step(_seen(), 0.0)
    if state is E:
        controller.step(_seen(pointing=_left()), 1.0)
    assert controller.state is state
    return controller


NAVIGATE_LEFT = NavigateTo(x=LEFT_GOAL[0], y=LEFT_GOAL[1])
NAVIGATE_RIGHT = NavigateTo(x=RIGHT_GOAL[0], y=RIGHT_GOAL[1])

#: (state before, inputs, time, commands, state after, trigger) — the controller's table.
STEPS = [
    (W, ExploreInputs(), 5.0, [], W, None),
    (W, _seen(), 5.0, [], R, "operator_seen"),
    (R, ExploreInputs(grid=LEFT_AND_RIGHT), 1.0, [], W, "operator_lost"),
    (R, ExploreInputs(pointing=_left(), grid=LEFT_AND_RIGHT), 1.0, [], W, "operator_lost"),
    (R, _seen(), 14.9, [], R, None),
    (R, _seen(), 15.0, [], W, "pointing_timeout"),
    (R, _seen(pointing=_left()), 1.0, [NAVIGATE_LEFT], E, "goal_chosen"),
    (R, _seen(pointing=_right()), 1.0, [NAVIGATE_RIGHT], E, "goal_chosen"),
    (R, ExploreInputs(operator_seen=True, pointing=_left()), 1.0, [], R, "no_goal"),
    (R, _seen(pointing=_left(), grid=_grid("...\n...")), 1.0, [], R, "no_goal"),
    (
        R,
        _seen(pointing=PointingDirection(np.array([math.nan, 1.0]), np.zeros(2), 0.9)),
        1.0,
        [],
        R,
        "no_goal",
    ),
    (R, _seen(pointing=PointingDirection(np.zeros(2), np.zeros(2), 0.9)), 1.0, [], R, "no_goal"),
    (E, _seen(task=TaskStatus.ACTIVE), 2.0, [], E, None),
    (E, ExploreInputs(task=TaskStatus.ACTIVE), 2.0, [], E, None),
    (E, _seen(task=TaskStatus.SUCCEEDED), 9.0, [], W, "arrived"),
    (E, _seen(task=TaskStatus.FAILED), 9.0, [Stop()], W, "failed"),
    (E, _seen(task=TaskStatus.CANCELLED), 9.0, [Stop()], W, "failed"),
    (E, _seen(task=TaskStatus.ACTIVE), 120.9, [], E, None),
    (E, _seen(task=TaskStatus.ACTIVE), 121.0, [Cancel(), Stop()], W, "goal_timeout"),
]


@pytest.mark.parametrize(("before", "inputs", "t", "commands", "after", "trigger"), STEPS)
def test_each_transition_of_the_table(
    before: ExploreState,
    inputs: ExploreInputs,
    t: float,
    commands: list[object],
    after: ExploreState,
    trigger: str | None,
) -> None:
    controller = _controller_in(before)
    assert controller.step(inputs, t) == (commands, after)
    row = controller.last_transition
    assert (row.trigger if row else None) == trigger
    if row is not None:
        assert controller.reason
        # The table's documentation of what each transition emits is what it emits.
        assert row.commands == ", ".join(type(command).__name__ for command in commands)


def test_the_table_lists_each_source_and_trigger_once() -> None:
    keys = [(row.source, row.trigger) for row in TRANSITIONS]
    assert len(keys) == len(set(keys))
    assert {row.source for row in TRANSITIONS} == set(ExploreState)


def test_no_goal_says_why_and_waits_for_a_new_gesture() -> None:
    controller = _controller_in(R)
    assert controller.step(ExploreInputs(operator_seen=True, pointing=_left(0.9)), 1.0) == ([], R)
    assert controller.reason == "no goal in the pointed direction: no map yet"
    # The same gesture held on is not tried again, even once a map exists...
    assert controller.step(_seen(pointing=_left(0.9)), 2.0) == ([], R)
    # ...a new one is.
    assert controller.step(_seen(pointing=_left(2.5)), 3.0) == ([NAVIGATE_LEFT], E)
    assert controller.goal is not None and (controller.goal.x, controller.goal.y) == LEFT_GOAL
    assert controller.choice is not None and len(controller.choice.scores) == 2


def test_a_fully_known_map_gives_a_reason_from_the_goal_choice() -> None:
    controller = _controller_in(R)
    controller.step(_seen(pointing=_left(), grid=_grid("...\n...")), 1.0)
    assert "nothing left to explore" in controller.reason


def test_only_an_operator_who_comes_into_view_interrupts_exploring() -> None:
    controller = _controller_in(E, ExploreConfig(interrupt_grace=3.0))  # goal sent at t=1
    # The operator who pointed stays in view: no interruption.
    assert controller.step(_seen(task=TaskStatus.ACTIVE), 5.0) == ([], E)
    assert controller.step(ExploreInputs(task=TaskStatus.ACTIVE), 6.0) == ([], E)
    assert controller.step(_seen(task=TaskStatus.ACTIVE), 7.0) == ([Cancel(), Stop()], R)
    assert (
        controller.last_transition is not None and controller.last_transition.trigger == "operator_appeared"
    )


def test_no_operator_interrupts_within_the_grace_time_or_when_switched_off() -> None:
    controller = _controller_in(E, ExploreConfig(interrupt_grace=3.0))
    controller.step(ExploreInputs(task=TaskStatus.ACTIVE), 2.0)
    assert controller.step(_seen(task=TaskStatus.ACTIVE), 3.0) == ([], E)
    quiet = _controller_in(E, ExploreConfig(interrupt_on_operator=False))
    quiet.step(ExploreInputs(task=TaskStatus.ACTIVE), 10.0)
    assert quiet.step(_seen(task=TaskStatus.ACTIVE), 11.0) == ([], E)


def test_more_legs_choose_the_next_goal_along_the_same_line() -> None:
    controller = _controller_in(E, ExploreConfig(max_legs=2))
    # Arrived at the left frontier; the map now shows more to the left, further up.
    further = _grid(
        "\n".join(["??????????"] * 2 + [".........."] * 14 + ["??????????"] * 2), origin=(-5.0, -7.0)
    )
    commands, state = controller.step(_seen(task=TaskStatus.SUCCEEDED, grid=further), 9.0)
    assert state is E and commands == [NavigateTo(x=-0.5, y=8.5)]
    assert controller.last_transition is not None and controller.last_transition.trigger == "next_leg"
    assert controller.step(_seen(task=TaskStatus.SUCCEEDED, grid=further), 20.0) == ([], W)


def test_the_goal_timeout_counts_from_the_latest_leg() -> None:
    controller = _controller_in(E, ExploreConfig(max_legs=2, goal_timeout=10.0))
    controller.step(_seen(task=TaskStatus.SUCCEEDED), 9.0)  # next leg sent at t=9
    assert controller.step(_seen(task=TaskStatus.ACTIVE), 18.9) == ([], E)
    assert controller.step(_seen(task=TaskStatus.ACTIVE), 19.0) == ([Cancel(), Stop()], W)


def test_a_pointing_in_the_robot_frame_is_turned_into_the_map_frame_by_the_robot_pose() -> None:
    # The robot stands at (10, 5) facing map +y, in a map with unknown west and east.
    grid = _grid("\n".join(["??..........??"] * 10), origin=(3.0, 0.0))
    controller = _controller_in(R)
    inputs = ExploreInputs(
        operator_seen=True, pointing=_left(), robot_pose=(10.0, 5.0, math.pi / 2), grid=grid
    )
    # The robot's left is map west: the goal on the west frontier (column 2, row 4).
    assert controller.step(inputs, 1.0) == ([NavigateTo(x=5.5, y=4.5)], E)


def test_a_recorded_session_replays_to_the_same_commands() -> None:
    session = [
        (0.0, ExploreInputs()),
        (0.5, _seen()),
        (1.0, _seen(pointing=_right(0.8))),
        (1.5, _seen(pointing=_right(0.8), task=TaskStatus.ACTIVE)),
        (2.0, ExploreInputs(task=TaskStatus.ACTIVE)),
        (9.0, ExploreInputs(task=TaskStatus.SUCCEEDED)),
        (9.5, ExploreInputs()),
        (12.0, _seen()),
        (13.0, ExploreInputs()),
    ]
    expected = [
        ([], W),
        ([], R),
        ([NAVIGATE_RIGHT], E),
        ([], E),
        ([], E),
        ([], W),
        ([], W),
        ([], R),
        ([], W),
    ]
    for _ in range(2):
        controller = ExploreController()
        assert [controller.step(inputs, t) for t, inputs in session] == expected


def test_pointing_directions_come_from_event_payloads_only_when_valid() -> None:
    good = Event("point", t=2.0, since=1.5, payload={"direction": [0.0, 1.0], "operator_xy": [1.5, 0.0]})
    direction = PointingDirection.from_event(good)
    assert direction is not None and direction.since == 1.5
    np.testing.assert_array_equal(direction.v, [0.0, 1.0])
    for payload in (
        {},
        {"direction": [0.0, 1.0]},
        {"direction": [math.nan, 1.0], "operator_xy": [1.5, 0.0]},
        {"direction": [0.0, 0.0], "operator_xy": [1.5, 0.0]},
        {"direction": "left", "operator_xy": [1.5, 0.0]},
    ):
        assert PointingDirection.from_event(Event("point", 2.0, 1.5, payload=payload)) is None


def test_an_operator_pointing_to_their_right_sends_the_robot_to_its_left_frontier() -> None:
    # Landmarks → pointing → goal: MediaPipe world axes, the operator facing the camera
    # holds the right arm out to their right (the image's left).
    world = {
        "right_shoulder": (-0.2, -0.5, 0.0),
        "right_elbow": (-0.47, -0.5, 0.0),
        "right_wrist": (-0.74, -0.5, 0.0),
    }
    points = np.full((len(MP_POSE33), 3), np.nan)
    world_points = np.full((len(MP_POSE33), 3), np.nan)
    for name, xyz in world.items():
        world_points[MP_POSE33.index(name)] = xyz
        points[MP_POSE33.index(name)] = (0.5 + xyz[0] / 2, 0.5 + xyz[1] / 2, 0.0)
    body = Skeleton(MP_POSE33, points, np.ones(len(MP_POSE33)), world_points)
    ray = arm_pointing_ray(body, "right")
    assert ray is not None
    pointing = pointing_in_robot_frame(ray, operator_distance=1.5, operator_image_x=0.5)
    assert pointing is not None
    controller = _controller_in(R)
    inputs = _seen(pointing=PointingDirection(pointing.v, pointing.operator_xy, since=0.9))
    assert controller.step(inputs, 1.0) == ([NAVIGATE_LEFT], E)
