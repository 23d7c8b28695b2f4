"""Robot back ends behind one Protocol, built by name from a registry.

Importing this package registers the built-in back ends: ``"sim"`` (the 2D simulator, the
default) and ``"log"`` (dry run).
"""

from __future__ import annotations

from wigwag.robots.base import Robot, RobotState, create_robot, register_robot, robot_names
from wigwag.robots.log import LogRobot
from wigwag.robots.sim import SimRobot

__all__ = ["LogRobot", "Robot", "RobotState", "SimRobot", "create_robot", "register_robot", "robot_names"]
