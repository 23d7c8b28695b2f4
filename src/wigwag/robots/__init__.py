"""Robot back ends behind one Protocol, built by name from a registry.

The built-in back ends are registered by name without being imported: ``"sim"`` (the 2D
simulator, the default), ``"log"`` (dry run) and ``"ros2"``. ``SimRobot`` is imported on
first use (``from wigwag.robots import SimRobot``, or ``create_robot("sim")``), so that
importing this package does not pay for the simulator's world models (pydantic, YAML).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from wigwag.robots.base import Robot, RobotState, create_robot, register_robot, robot_names
from wigwag.robots.log import LogRobot

if TYPE_CHECKING:
    from wigwag.robots.sim import SimRobot

__all__ = ["LogRobot", "Robot", "RobotState", "SimRobot", "create_robot", "register_robot", "robot_names"]

#: Names of this package's API imported on first access, with the module holding each.
_LAZY = {"SimRobot": "wigwag.robots.sim"}


def __getattr__(name: str) -> Any:
    # Only for names not set yet; an AttributeError lets ``from wigwag.robots import world``
    # fall back to importing the submodule.
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})
