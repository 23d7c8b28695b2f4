from __future__ import annotations

import logging
import math
import time
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt
import pytest

from wigwag.errors import BackendError
from wigwag.registry import Registry
from wigwag.robots import Robot, SimRobot, base, create_robot, register_robot, robot_names
from wigwag.robots.log import LogRobot
from wigwag.types import Cancel, Command, NavigateTo, Publish, Stop, Velocity

FPS = 40  # a frame clock whose ticks land exactly on the times these tests check


def drive(robot: Robot, command: Command, start: float, end: float) -> None:
    """Send ``command`` every frame from ``start`` (inclusive) to ``end``, as teleop does."""
    for k in range(round((end - start) * FPS)):
        robot.execute(command, start + k / FPS)
    robot.update(end)


def colour_at(img: npt.NDArray[np.uint8], row: int, col: int, bgr: tuple[int, int, int]) -> bool:
    return int(np.abs(img[row, col].astype(int) - np.array(bgr)).max()) < 40


# --- Contract: every registered robot --------------------------------------------------

# ros2 is listed (lazily) but runs this contract in test_ros2_robot.py, against a base on a
# loopback network of its own: built here without options it would use the default network.
every_robot = pytest.mark.parametrize("name", [name for name in robot_names() if name != "ros2"])


def test_the_simulator_and_the_dry_run_robot_are_registered() -> None:
    assert {"sim", "log"} <= set(robot_names())


@every_robot
def test_robot_is_built_by_name_and_keeps_the_protocol(name: str) -> None:
    robot = create_robot(name)
    assert isinstance(robot, Robot)
    assert robot.name == name


@every_robot
def test_robot_starts_at_rest_at_the_origin(name: str) -> None:
    state = create_robot(name).state
    assert (state.x, state.y, state.yaw, state.linear, state.angular) == (0, 0, 0, 0, 0)


@every_robot
def test_stop_zeroes_the_velocity(name: str) -> None:
    robot = create_robot(name)
    drive(robot, Velocity(0.3, 0.6), 0.0, 1.0)
    assert robot.state.linear == pytest.approx(0.3)
    assert robot.state.angular == pytest.approx(0.6)
    robot.execute(Stop(), 1.0)
    robot.update(2.0)
    assert (robot.state.linear, robot.state.angular) == (0, 0)


@every_robot
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_velocity_never_moves_the_robot(name: str, bad: float) -> None:
    robot = create_robot(name)
    drive(robot, Velocity(bad, 0.5), 0.0, 1.0)
    drive(robot, Velocity(0.2, bad), 1.0, 2.0)
    state = robot.state
    assert (state.x, state.y, state.yaw, state.linear, state.angular) == (0, 0, 0, 0, 0)


@every_robot
def test_non_finite_velocity_stops_a_moving_robot(name: str) -> None:
    robot = create_robot(name)
    drive(robot, Velocity(0.3, 0.0), 0.0, 1.0)
    drive(robot, Velocity(math.nan, 0.0), 1.0, 1.5)
    assert (robot.state.linear, robot.state.angular) == (0, 0)


@every_robot
def test_close_leaves_the_robot_stopped_and_is_idempotent(name: str) -> None:
    robot = create_robot(name)
    drive(robot, Velocity(0.4, -0.8), 0.0, 1.0)
    robot.close(1.0)
    closed = robot.state
    assert (closed.linear, closed.angular) == (0, 0)
    robot.close(3.0)
    assert robot.state == closed


@every_robot
def test_closed_robot_ignores_velocity(name: str) -> None:
    robot = create_robot(name)
    robot.close(0.0)
    drive(robot, Velocity(0.5, 1.0), 0.0, 2.0)
    state = robot.state
    assert (state.x, state.y, state.yaw, state.linear, state.angular) == (0, 0, 0, 0, 0)


@every_robot
def test_robot_clock_never_goes_backwards(name: str) -> None:
    robot = create_robot(name)
    robot.update(2.0)
    robot.update(1.0)
    robot.execute(Stop(), 0.5)
    assert robot.state.t == 2.0


@every_robot
def test_robot_accepts_every_command_type(name: str) -> None:
    robot = create_robot(name)
    commands: list[Command] = [NavigateTo(x=1.0, y=2.0), Publish("/led", "std_msgs/String", "on"), Cancel()]
    for t, command in enumerate(commands):
        robot.execute(command, float(t))
    assert robot.state.t == 2.0


# --- Registry --------------------------------------------------------------------------


def test_create_robot_with_an_unknown_name_lists_the_known_ones() -> None:
    # ros2 is listed without being imported.
    with pytest.raises(BackendError, match=r"unknown robot 'warp_drive' \(known robots: log, ros2, sim\)"):
        create_robot("warp_drive")


def test_create_robot_names_a_rejected_option() -> None:
    with pytest.raises(BackendError, match="max_speed"):
        create_robot("sim", max_speed=1.0)
    with pytest.raises(BackendError, match="max_linear must be a positive"):
        create_robot("sim", max_linear=-1.0)


def test_create_robot_passes_options_to_the_factory() -> None:
    robot = create_robot("sim", max_linear=0.2, x=1.0, y=-2.0)
    drive(robot, Velocity(1.0, 0.0), 0.0, 1.0)
    assert robot.state.linear == pytest.approx(0.2)
    assert robot.state.y == -2.0


def test_register_robot_refuses_a_second_factory_for_a_taken_name(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(base, "ROBOTS", Registry("robot", error=BackendError))
    register_robot("dry")(LogRobot)
    register_robot("dry")(LogRobot)  # the same factory again is harmless
    with pytest.raises(ValueError, match="'dry' is already registered"):
        register_robot("dry")(SimRobot)
    assert robot_names() == ["dry"]


# --- SimRobot --------------------------------------------------------------------------


def test_sim_robot_drives_one_metre_forward_at_half_a_metre_per_second_in_two_seconds_plus_ramp() -> None:
    # Reaching 0.5 m/s at 1 m/s² takes 0.5 s and covers 0.125 m instead of 0.25 m: 0.25 s late.
    robot = SimRobot()
    drive(robot, Velocity(0.5, 0.0), 0.0, 2.0)
    assert robot.state.x == pytest.approx(0.875, abs=1e-3)
    drive(robot, Velocity(0.5, 0.0), 2.0, 2.25)
    state = robot.state
    assert state.x == pytest.approx(1.0, abs=1e-3)
    assert (state.y, state.yaw) == (0, 0)
    assert state.linear == pytest.approx(0.5)
    assert robot.distance_travelled() == pytest.approx(1.0, abs=1e-3)


def test_sim_robot_never_exceeds_its_acceleration_limits() -> None:
    robot = SimRobot()
    drive(robot, Velocity(0.5, 1.5), 0.0, 1.0)
    drive(robot, Velocity(-0.5, -1.5), 1.0, 3.0)
    states = robot.trajectory
    dt = np.diff([s.t for s in states])
    assert np.all(np.abs(np.diff([s.linear for s in states])) <= 1.0 * dt + 1e-9)
    assert np.all(np.abs(np.diff([s.angular for s in states])) <= 3.0 * dt + 1e-9)
    # Reversing from +0.5 to -0.5 m/s at 1 m/s² takes a full second.
    at = {round(s.t, 3): s for s in states}
    assert at[1.5].linear == pytest.approx(0.0, abs=1e-9)
    assert at[2.0].linear == pytest.approx(-0.5)


def test_sim_robot_brakes_on_stop_harder_than_it_accelerates() -> None:
    robot = SimRobot()
    drive(robot, Velocity(0.5, 0.0), 0.0, 2.0)
    x_before = robot.state.x
    robot.execute(Stop(), 2.0)
    robot.update(2.125)
    assert robot.state.linear == pytest.approx(0.25)  # 2 m/s², not 1 m/s²
    robot.update(2.25)
    assert robot.state.linear == pytest.approx(0.0, abs=1e-12)
    assert robot.state.x - x_before == pytest.approx(0.5**2 / (2 * 2.0), abs=1e-4)


def test_sim_robot_clamps_velocity_to_its_limits() -> None:
    robot = SimRobot()
    drive(robot, Velocity(5.0, -10.0), 0.0, 2.0)
    assert robot.state.linear == pytest.approx(0.5)
    assert robot.state.angular == pytest.approx(-1.5)


def test_sim_robot_turning_in_place_changes_yaw_not_position() -> None:
    # The angular ramp (1 rad/s at 3 rad/s²) lasts 1/3 s and turns 1/6 rad.
    robot = SimRobot()
    drive(robot, Velocity(0.0, 1.0), 0.0, math.pi / 2 + 1 / 6)
    assert robot.state.yaw == pytest.approx(math.pi / 2, abs=1e-3)
    assert (robot.state.x, robot.state.y) == (0, 0)


def test_sim_robot_yaw_stays_within_plus_minus_pi() -> None:
    robot = SimRobot()
    drive(robot, Velocity(0.0, 1.5), 0.0, 6.0)
    yaws = np.array([s.yaw for s in robot.trajectory])
    assert np.all(np.abs(yaws) <= math.pi)
    unwrapped = np.unwrap(yaws)[-1]
    assert unwrapped == pytest.approx(1.5 * 6.0 - 0.5 * 1.5 * 0.5, abs=1e-3)  # minus the ramp's lag


def test_sim_robot_drives_a_circle_of_radius_linear_over_angular() -> None:
    # Equal accelerations keep linear/angular at 1 m throughout, ramp included.
    robot = SimRobot(max_linear_accel=1.0, max_angular_accel=1.0)
    drive(robot, Velocity(0.5, 0.5), 0.0, 4 * math.pi)
    radii = [math.hypot(s.x, s.y - 1.0) for s in robot.trajectory]
    assert max(radii) == pytest.approx(1.0, abs=1e-4)
    assert min(radii) == pytest.approx(1.0, abs=1e-4)


def test_sim_robot_stops_when_no_velocity_arrives_within_the_command_timeout() -> None:
    robot = SimRobot()
    robot.execute(Velocity(0.5, 0.0), 0.0)
    robot.update(0.95)
    assert robot.state.linear == pytest.approx(0.5)
    robot.update(5.0)
    assert robot.state.linear == 0
    # 0.125 m ramping up, 0.25 m cruising until the 1 s timeout, 0.0625 m braking at 2 m/s².
    assert robot.state.x == pytest.approx(0.4375, abs=0.01)


def test_sim_robot_skips_a_long_gap_at_rest_quickly() -> None:
    robot = SimRobot()
    drive(robot, Velocity(0.5, 0.0), 0.0, 1.0)
    began = time.perf_counter()
    robot.update(1e7)
    assert time.perf_counter() - began < 0.5
    assert robot.state.t == 1e7
    assert robot.state.x < 1.0


def test_sim_robot_ignores_time_going_backwards(caplog: pytest.LogCaptureFixture) -> None:
    robot = SimRobot()
    drive(robot, Velocity(0.5, 0.0), 0.0, 1.0)
    before = robot.state
    with caplog.at_level(logging.WARNING, logger="wigwag.robots.sim"):
        robot.update(0.5)
    assert robot.state == before
    assert "backwards" in caplog.text
    robot.update(1.5)
    assert robot.state.x - before.x == pytest.approx(0.25)
    assert np.all(np.diff([s.t for s in robot.trajectory]) > 0)


def test_sim_robot_closes_by_braking_to_rest() -> None:
    robot = SimRobot()
    drive(robot, Velocity(0.5, 0.0), 0.0, 2.0)
    x_before = robot.state.x
    robot.close(2.0)
    assert robot.state.linear == 0
    assert robot.state.t == pytest.approx(2.25, abs=0.02)
    assert robot.state.x - x_before == pytest.approx(0.0625, abs=1e-4)


def test_sim_robot_logs_and_ignores_unsupported_commands(caplog: pytest.LogCaptureFixture) -> None:
    robot = SimRobot()
    with caplog.at_level(logging.WARNING, logger="wigwag.robots.sim"):
        assert robot.execute(NavigateTo(x=3.0, y=0.0), 0.0) is None
    robot.update(2.0)
    assert "NavigateTo is not supported" in caplog.text
    assert (robot.state.x, robot.state.linear) == (0, 0)


@pytest.mark.parametrize("option", ["max_linear", "stop_decel", "command_timeout"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_sim_robot_rejects_limits_that_are_not_positive_and_finite(option: str, value: float) -> None:
    with pytest.raises(ValueError, match=option):
        SimRobot(**{option: value})


def test_trajectory_png_is_written_and_non_trivial(tmp_path: Path) -> None:
    robot = SimRobot()
    drive(robot, Velocity(0.5, 0.0), 0.0, 3.0)
    drive(robot, Velocity(0.4, 0.8), 3.0, 6.0)
    robot.execute(Stop(), 6.0)
    robot.update(7.0)
    out = robot.render_trajectory_png(
        tmp_path / "trajectory.png",
        title="test drive",
        events=[(0.0, "forward"), (3.0, "left"), (6.0, "stop")],
    )
    assert out == tmp_path / "trajectory.png"
    img = cv2.imread(str(out))
    assert img is not None
    assert img.shape[0] > 500 and img.shape[1] > 500
    path_blue = np.all(np.abs(img.astype(int) - np.array([180, 119, 31])) < 30, axis=2)  # tab:blue
    assert path_blue.sum() > 500
    assert (img.min(axis=2) < 250).mean() > 0.02  # axes, grid, labels and markers


def test_minimap_has_the_right_shape_and_shows_the_robot_and_its_trail() -> None:
    robot = SimRobot()
    drive(robot, Velocity(0.5, 0.0), 0.0, 3.0)
    img = robot.minimap()
    assert img.shape == (200, 200, 3)
    assert img.dtype == np.uint8
    body = 200 / 16  # triangle length in pixels at this size
    assert colour_at(img, 100, round(100 + 0.6 * body), (0, 165, 255))  # robot, ahead of centre
    assert colour_at(img, 100, round(100 - 0.9 * body), (255, 191, 0))  # trail, behind it
    assert robot.minimap(96).shape == (96, 96, 3)


def test_minimap_triangle_points_along_the_heading() -> None:
    robot = SimRobot(yaw=math.pi / 2)
    robot.update(0.0)
    img = robot.minimap()
    body = 200 / 16
    assert colour_at(img, round(100 - 0.6 * body), 100, (0, 165, 255))  # up is +y
    assert not colour_at(img, round(100 + 0.9 * body), 100, (0, 165, 255))
