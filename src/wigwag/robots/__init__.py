"""Robot back ends behind one Protocol, built by name from a registry.

The built-in back ends are registered by name without being imported: ``"sim"`` (the 2D
simulator, the default), ``"log"`` (dry run) and ``"ros2"``. ``SimRobot`` is imported on
first use (``from wigwag.robots import SimRobot``, or ``create_robot("sim")``), so that
importing this package does not pay for the simulator's world models (pydantic, YAML).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from wigwag.lazy_exports import lazy_exports
from wigwag.robots.base import Robot, RobotState, create_robot, register_robot, robot_names
from wigwag.robots.log import LogRobot

if TYPE_CHECKING:
    from wigwag.robots.sim import SimRobot

__all__ = ["LogRobot", "Robot", "RobotState", "SimRobot", "create_robot", "register_robot", "robot_names"]

#: Names of this package's API imported on first access, with the module holding each.
_LAZY = {"SimRobot": "wigwag.robots.sim"}


__getattr__, __dir__ = lazy_exports(__name__, globals(), _LAZY)
