"""The contract every robot back end keeps, and the registry that builds them by name."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, TypeVar, runtime_checkable

from wigwag.errors import BackendError
from wigwag.types import Command, Task

__all__ = ["Robot", "RobotState", "create_robot", "register_robot", "robot_names"]


@dataclass(frozen=True)
class RobotState:
    """Where the robot is at time ``t``: pose in metres and radians (yaw 0 = +x, CCW
    positive), and its actual (not commanded) linear and angular velocity."""

    t: float
    x: float
    y: float
    yaw: float
    linear: float
    angular: float


@runtime_checkable
class Robot(Protocol):
    """A robot back end.

    Every time is a frame timestamp in seconds supplied by the caller; back ends never read
    the wall clock, so a recording replays to the same motion. Time that goes backwards is
    ignored. A command takes effect at the ``t`` passed with it.
    """

    name: str

    def execute(self, command: Command, t: float) -> Task | None:
        """Act on ``command`` at time ``t``; long actions return a Task, the rest None."""
        ...

    def update(self, t: float) -> None:
        """Advance the robot to time ``t``."""
        ...

    def close(self, t: float) -> None:
        """Leave the robot stopped; later motion commands are ignored. Idempotent."""
        ...

    @property
    def state(self) -> RobotState: ...


RobotFactory = Callable[..., Robot]
F = TypeVar("F", bound=RobotFactory)

_FACTORIES: dict[str, RobotFactory] = {}


def register_robot(name: str) -> Callable[[F], F]:
    """Decorator registering a factory (usually the class) under ``name``.

    Raises ValueError when another factory already holds the name.
    """

    def decorate(factory: F) -> F:
        known = _FACTORIES.get(name)
        if known is not None and known is not factory:
            raise ValueError(f"robot {name!r} is already registered by {known!r}")
        _FACTORIES[name] = factory
        return factory

    return decorate


def create_robot(name: str, **options: Any) -> Robot:
    """Build the robot registered as ``name`` with keyword ``options``.

    Raises BackendError for an unknown name (listing the known ones) or options the back
    end rejects.
    """
    factory = _FACTORIES.get(name)
    if factory is None:
        raise BackendError(f"Unknown robot {name!r}; known robots: {', '.join(robot_names())}")
    try:
        return factory(**options)
    except (TypeError, ValueError) as err:
        raise BackendError(f"Could not create robot {name!r} with options {options}: {err}") from err


def robot_names() -> list[str]:
    """The registered robot names, sorted."""
    return sorted(_FACTORIES)
