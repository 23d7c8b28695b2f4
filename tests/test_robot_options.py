"""Robot options files: told apart by ``check``, checked for the right robot, shipped by name
(the ros2 warehouse waypoints a macro's goals need)."""

from __future__ import annotations

import json
import random
from pathlib import Path

import pytest
import yaml

from wigwag.app import check_file, load_robot_options, resolve_robot_options, robots_for_options
from wigwag.cli import check, demo, macro_run
from wigwag.errors import ConfigError


def _yaml(tmp_path: Path, text: str, name: str = "robot.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _joined(text: str) -> str:
    return " ".join(text.split())


def test_check_tells_a_ros2_options_file_by_its_keys(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _yaml(tmp_path, "namespace: /robot1\nstamped: true\n")
    assert check([path]) == 0
    assert "valid ros2 robot options file" in _joined(capsys.readouterr().out)


def test_options_several_robots_take_are_checked_for_each(tmp_path: Path) -> None:
    assert check_file(_yaml(tmp_path, "max_linear: 0.3\n")) == "ros2 or sim robot options"
    assert robots_for_options(["max_linear"]) == ["ros2", "sim"]


def test_a_bad_value_for_the_simulator_names_the_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"robot\.yaml.*refused"):
        check_file(_yaml(tmp_path, "max_linear: -1\nplan_through_unknown: false\n"))


def test_check_robot_checks_the_file_as_that_robots_options(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _yaml(tmp_path, "namespce: /robot1\n")
    assert check([path], robot="ros2") == 1
    assert "did you mean 'namespace'?" in _joined(capsys.readouterr().err)
    assert check([_yaml(tmp_path, "max_linear: 0.3\n", "m.yaml")], robot="log") == 1
    assert "unknown key 'max_linear'" in _joined(capsys.readouterr().err)


def test_a_file_of_no_kind_says_how_to_name_the_robot(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert check([_yaml(tmp_path, "namespce: /robot1\n")]) == 1
    assert "check --robot NAME" in _joined(capsys.readouterr().err)


def test_check_robot_with_an_unknown_robot_lists_ros2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert check([_yaml(tmp_path, "max_linear: 0.3\n")], robot="sym") == 1
    assert "known robots: log, ros2, sim" in _joined(capsys.readouterr().err)


def test_robot_sym_is_refused_naming_every_robot_ros2_too(capsys: pytest.CaptureFixture[str]) -> None:
    assert demo(robot="sym") == 2
    assert "did you mean 'sim'? known robots: log, ros2, sim" in _joined(capsys.readouterr().err)


def test_the_shipped_ros2_warehouse_options_name_the_warehouse_places() -> None:
    options = load_robot_options(Path("ros2_warehouse"), "ros2")
    assert set(options["waypoints"]) == {*"ABCDEFGH", "dock"}
    assert list(options["waypoints"]["B"]) == [8.25, 9.75]
    assert check_file(resolve_robot_options(Path("ros2_warehouse"))) == "ros2 robot options"


def test_list_shows_the_shipped_robot_options(capsys: pytest.CaptureFixture[str]) -> None:
    from wigwag.cli import list_

    assert list_("robot-options") == 0
    assert "ros2_warehouse" in capsys.readouterr().out


@pytest.fixture
def dds_loopback(monkeypatch: pytest.MonkeyPatch) -> None:
    # tests/conftest.py keeps DDS on loopback; a domain of its own keeps other tests' goals out.
    monkeypatch.setenv("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 200)))


@pytest.mark.dds
def test_a_macro_on_ros2_with_the_warehouse_waypoints_sends_the_goal_at_b(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], dds_loopback: None
) -> None:
    # The shipped file as is, but for a goal timeout short enough for a test: nobody answers.
    options = yaml.safe_load(resolve_robot_options(Path("ros2_warehouse")).read_text(encoding="utf-8"))
    robot_yaml = _yaml(tmp_path, yaml.safe_dump(options | {"goal_timeout": 0.3, "publishers": None}))
    tour = _yaml(tmp_path, "go_to\nb\n", "tour.txt")
    assert macro_run(tour, robot="ros2", robot_options=robot_yaml, json_output=True) == 1
    result = json.loads(capsys.readouterr().out)
    commands = [entry["command"] for entry in result["log"] if "command" in entry]
    assert commands[0]["type"] == "navigate" and commands[0]["waypoint"] == "B"
    (failure,) = result["failed"]
    assert "unknown waypoint" not in failure["reason"] and "after it was sent" in failure["reason"]
