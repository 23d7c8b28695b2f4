"""Controllers: stable events in, robot commands out."""

from wigwag.control.teleop import Motion, TeleopController, TeleopLimits, TeleopProfile

__all__ = ["Motion", "TeleopController", "TeleopLimits", "TeleopProfile"]
