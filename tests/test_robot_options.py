"""Robot options files: told apart by ``check``, checked for the right robot, shipped by name
(the ros2 warehouse waypoints a macro's goals need)."""

from __future__ import annotations

import json
import random
from pathlib import Path
from typing import Annotated

import pytest
import yaml

from wigwag.app import build_robot_from_spec
from wigwag.checks import check_file
from wigwag.cli.configs import check
from wigwag.cli.macro import macro_run
from wigwag.cli.run import demo
from wigwag.errors import ConfigError
from wigwag.robot_docs import robot_options_markdown
from wigwag.robots import LogRobot, base
from wigwag.robots.base import Capabilities, Option
from wigwag.robots.kinds import robot_capabilities, robot_options_model
from wigwag.robots.options import (
    load_robot_options,
    resolve_robot_options,
    robot_options_schema,
    robots_for_options,
)
from wigwag.spec import RobotSpec, load_spec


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
    from wigwag.cli.configs import list_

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


# --- a plug-in back end: one registration, and its options are checked ----------------------


class TinyRobot(LogRobot):
    """A plug-in back end: its options are its constructor's keyword options."""

    capabilities = Capabilities(builds_offline=True)

    def __init__(
        self,
        *,
        speed: Annotated[float, Option("How fast it goes (m/s).", gt=0)] = 1.0,
        history: Annotated[int, Option("Commands kept.")] = 10,
    ) -> None:
        super().__init__(history=history)
        self.name = "tiny"
        self.speed = speed


class GlowingTinyRobot(TinyRobot):
    """The plug-in with one option added: one annotated keyword, nothing else."""

    def __init__(
        self,
        *,
        speed: Annotated[float, Option("How fast it goes (m/s).", gt=0)] = 1.0,
        history: Annotated[int, Option("Commands kept.")] = 10,
        glow: Annotated[bool, Option("Lights up while it moves.")] = False,
    ) -> None:
        super().__init__(speed=speed, history=history)
        self.glow = glow


@pytest.fixture
def tiny(monkeypatch: pytest.MonkeyPatch) -> str:
    """Register the plug-ins, lazily as a plug-in would, in a registry teardown throws away."""
    monkeypatch.setattr(base, "ROBOTS", base.ROBOTS.copy())
    base.ROBOTS.register("tiny", f"{__name__}:TinyRobot")
    base.ROBOTS.register("glowing", f"{__name__}:GlowingTinyRobot")
    return "tiny"


def test_a_plug_in_robots_wrong_option_is_refused_naming_file_and_line(
    tmp_path: Path, tiny: str, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _yaml(tmp_path, "history: 5\nsped: 2.0\n")
    with pytest.raises(ConfigError, match=r"robot\.yaml:2.*sped.*did you mean 'speed'"):
        build_robot_from_spec(RobotSpec(robot=tiny, options_file=path))
    assert check([path], robot=tiny) == 1
    assert "robot.yaml:2" in _joined(capsys.readouterr().err)
    with pytest.raises(ConfigError, match=r"robot\.yaml:1.*speed.*greater than 0"):
        load_robot_options(_yaml(tmp_path, "speed: -1\n"), tiny)


def test_a_plug_in_robots_right_options_reach_the_class(tmp_path: Path, tiny: str) -> None:
    path = _yaml(tmp_path, "speed: 2.5\n")
    robot = build_robot_from_spec(RobotSpec(robot=tiny, options_file=path, options={"history": 3}))
    assert isinstance(robot, TinyRobot) and robot.speed == 2.5 and robot.commands.maxlen == 3
    assert check_file(path, robot=tiny) == "tiny robot options"
    assert robot_capabilities(tiny) == Capabilities(builds_offline=True)


def test_an_added_option_appears_in_the_spec_the_schema_print_config_and_the_docs(
    tmp_path: Path, tiny: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    from typer.testing import CliRunner

    from wigwag import robot_docs
    from wigwag.cli import app

    assert "glow" not in robot_options_model(tiny).model_fields
    # The spec's inline options and a --robot-options file take it, and it reaches the class.
    spec = _yaml(tmp_path, "robot:\n  robot: glowing\n  options:\n    glow: true\n", "spec.yaml")
    robot = build_robot_from_spec(load_spec(spec).robot)
    assert isinstance(robot, GlowingTinyRobot) and robot.glow and robot.speed == 1.0
    assert load_robot_options(_yaml(tmp_path, "glow: true\n"), "glowing") == {"glow": True}
    with pytest.raises(ConfigError, match=r"robot\.yaml:1.*glow.*boolean"):
        load_robot_options(_yaml(tmp_path, "glow: maybe\n"), "glowing")
    printed = CliRunner().invoke(app, ["run", "--config", str(spec), "--print-config"])
    assert printed.exit_code == 0 and "glow: true" in printed.output
    schema = robot_options_schema("glowing")["properties"]["glow"]
    assert schema["type"] == "boolean" and schema["description"] == "Lights up while it moves."
    monkeypatch.setitem(robot_docs.ROBOT_SUMMARIES, "glowing", "A plug-in that glows.")
    assert "| `glow` | `bool` | `false` | Lights up while it moves. |" in robot_options_markdown()
