"""wigwag: command a robot with hand and arm gestures."""

__version__ = "0.1.0"
