"""What the robot registry knows of each back end by name: its factory, its capabilities and
its options model.

Everything outside ``robots/`` asks these, never a back end's name, so a plug-in registered
with ``ROBOTS.register("name", "module:Class")`` gets what the built-in ones get: its
options checked (types, bounds, unknown keys with a hint, file:line) from its constructor's
keyword options (or from the options dataclass its class names as ``options_type``), and its
:class:`~wigwag.robots.base.Capabilities` from its class.
"""

from __future__ import annotations

import functools
import typing
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, Field

from wigwag.config import load_options, options_model
from wigwag.robots import base
from wigwag.robots.base import Capabilities, Option, RobotFactory

__all__ = [
    "read_robot_options",
    "robot_capabilities",
    "robot_factory",
    "robot_option_meanings",
    "robot_options_declaration",
    "robot_options_model",
]

#: Not an option: the world is ``--world`` (``robot.world``), given to the simulator apart.
_NOT_OPTIONS = ("world",)


def robot_factory(name: str) -> RobotFactory:
    """The factory (usually the class) registered as ``name``, imported on first use;
    BackendError for an unknown name, with a did-you-mean hint and the known names."""
    return base.ROBOTS.get(name)


def robot_capabilities(name: str) -> Capabilities:
    """What the back end ``name`` declares it can do (its class's ``capabilities``); none
    of them for a back end that declares nothing."""
    declared = getattr(robot_factory(name), "capabilities", None)
    return declared if isinstance(declared, Capabilities) else Capabilities()


def robot_options_model(name: str) -> type[BaseModel]:
    """The pydantic model a back end's options (a ``--robot-options`` file, a spec's
    ``robot.options``) are validated with: one field per keyword option of its constructor
    (per field of its ``options_type`` when its class declares one), with its type,
    default, and the meaning and bounds of its :class:`Option` annotation; the world is not
    among them (it is ``--world``). A factory taking ``**options`` (and declaring no
    ``options_type``) lets unknown options through."""
    return _options_model(robot_factory(name), name)


def robot_options_declaration(name: str) -> Callable[..., object]:
    """What declares the options of the back end ``name``, with their annotations as
    written: the dataclass its class names as ``options_type``
    (:class:`~wigwag.robots.ros2_options.Ros2Options` for ``ros2``), else its factory."""
    return _declaring(robot_factory(name))


@functools.cache
def _options_model(factory: RobotFactory, name: str) -> type[BaseModel]:
    declaring = _declaring(factory)
    return options_model(declaring, name=_model_name(name), exclude=_NOT_OPTIONS, types=_declared(declaring))


def _declaring(factory: RobotFactory) -> Callable[..., object]:
    """What declares a back end's options: the dataclass its class names as
    ``options_type`` (``Ros2Robot``'s :class:`~wigwag.robots.ros2_options.Ros2Options`),
    else the factory's own keyword options."""
    declared = getattr(factory, "options_type", None)
    return declared if isinstance(declared, type) else factory


def _model_name(name: str) -> str:
    return f"robot {name} options"


def _declared(factory: Callable[..., object]) -> dict[str, Any]:
    """The options whose annotation carries an :class:`Option`, as pydantic annotations
    with its description and bounds."""
    target = factory.__init__ if isinstance(factory, type) else factory  # type: ignore[misc]
    try:
        hints = typing.get_type_hints(target, include_extras=True)
    except Exception:  # an unresolvable annotation: options_model validates names only
        return {}
    declared: dict[str, Any] = {}
    for option, hint in hints.items():
        if typing.get_origin(hint) is not Annotated:
            continue
        kind, *extras = typing.get_args(hint)
        for extra in extras:
            if isinstance(extra, Option):
                declared[option] = Annotated[kind, Field(description=extra.meaning, **extra.bounds)]
    return declared


def robot_option_meanings(name: str) -> dict[str, str]:
    """Each option of the back end ``name`` and its meaning ("" where it declares none)."""
    fields = robot_options_model(name).model_fields
    return {option: field.description or "" for option, field in fields.items()}


def read_robot_options(path: Path, name: str) -> dict[str, Any]:
    """The options a YAML (or JSON) mapping file gives the back end ``name``, checked as
    :func:`robot_options_model` checks them; only those the file gives, none for an empty
    file. ConfigError names file, line and option."""
    declaring = _declaring(robot_factory(name))
    return load_options(
        path, declaring, name=_model_name(name), exclude=_NOT_OPTIONS, types=_declared(declaring)
    )
