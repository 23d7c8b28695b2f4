"""Robot back ends built by name, and their options: a ``--robot-options`` file or a spec's
``robot.options``, checked against the options model the back end declares
(:mod:`wigwag.robots.kinds`)."""

from __future__ import annotations

from collections.abc import Collection
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from wigwag.config import given_options, shipped_configs
from wigwag.errors import ConfigError, WigwagError
from wigwag.robots import Robot, create_robot, robot_names
from wigwag.robots.kinds import read_robot_options, robot_capabilities, robot_options_model

__all__ = [
    "ROBOT_OPTIONS",
    "build_robot",
    "check_robot_options",
    "load_robot_options",
    "resolve_robot_options",
    "robot_options_schema",
    "robots_for_options",
]

#: The folder of the shipped robot options (``configs/robot_options``). Not one of
#: :data:`wigwag.checks.CONFIG_KINDS`: the model that checks such a file depends on the robot it is for.
ROBOT_OPTIONS = "robot_options"


def build_robot(
    robot: str | Robot,
    *,
    world: str | Path | None = None,
    options: Path | None = None,
    inline: dict[str, Any] | None = None,
) -> Robot:
    """A robot back end by name: ``sim``, ``log`` or ``ros2`` (ROS 2 over DDS).

    ``world`` (a shipped name or a file) goes to the simulator; ``options`` is a YAML
    mapping of the back end's keyword options (for ``ros2``: namespace, cmd_vel_topic,
    stamped, goal_topic, odom_topic, waypoints, ...), validated by
    :func:`load_robot_options`; ``inline`` options (a spec's) are added over the file's.
    Raises ConfigError naming the options file when the back end refuses them.
    """
    if not isinstance(robot, str):
        return robot
    kwargs: dict[str, Any] = {} if options is None else load_robot_options(options, robot)
    kwargs |= inline or {}
    if world is not None:
        if not robot_capabilities(robot).has_world:
            raise ConfigError(f"--world is a simulator map; robot {robot!r} lives in the real world")
        kwargs["world"] = world
    try:
        return create_robot(robot, **kwargs)
    except WigwagError as err:
        if options is None or isinstance(err, ConfigError):
            raise
        # The options have the right types; the back end refused their values.
        raise ConfigError(f"{options}: robot {robot} refused these options: {err}") from err


def load_robot_options(path: Path, robot: str) -> dict[str, Any]:
    """The options in a robot-options YAML (or JSON) mapping, checked against the back
    end's constructor: each option's type, and unknown options (with a "did you mean"
    hint). The world is not an option: it is ``--world``. ConfigError names file, line
    and option."""
    return read_robot_options(resolve_robot_options(path), robot)


def resolve_robot_options(path: Path) -> Path:
    """A robot-options file as given, or the shipped one of that name (``ros2_warehouse``:
    the ros2 robot with the warehouse world's waypoints A-H; ``wigwag list robot-options``)."""
    if path.exists() or path.suffix:
        return path
    return shipped_configs(ROBOT_OPTIONS).get(str(path), path)


def check_robot_options(options: dict[str, Any], robot: str) -> dict[str, Any]:
    """Inline robot options (a spec's ``robot.options``), checked as a file's would be;
    ConfigError names the option."""
    model = robot_options_model(robot)
    try:
        validated = model.model_validate(options)
    except ValidationError as err:
        problems = [f"robot.options.{'.'.join(map(str, p['loc']))}: {p['msg']}" for p in err.errors()]
        raise ConfigError("; ".join(problems)) from None
    return given_options(validated)


def robot_options_schema(robot: str) -> dict[str, Any]:
    """The JSON Schema of a robot back end's options (a ``--robot-options`` file)."""
    return robot_options_model(robot).model_json_schema()


def robots_for_options(keys: Collection[str]) -> list[str]:
    """The robots (by name, sorted) that take every one of these options; back ends whose
    options wigwag cannot see (plug-ins taking any option) are left out."""
    return [name for name, known in _robot_option_names().items() if set(keys) <= known]


def _robot_option_names() -> dict[str, set[str]]:
    """Each robot's option names, for the robots whose options wigwag can see."""
    models = {name: robot_options_model(name) for name in robot_names()}
    return {name: set(m.model_fields) for name, m in models.items() if m.model_config.get("extra") != "allow"}
