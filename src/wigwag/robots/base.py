"""The contract every robot back end keeps, and the registry that builds them by name."""

from __future__ import annotations

import dataclasses
import logging
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Protocol, TypeVar, runtime_checkable

import numpy as np
import numpy.typing as npt

from wigwag.errors import BackendError
from wigwag.registry import Registry
from wigwag.types import Command, NavigateTo, Task, TaskStatus

if TYPE_CHECKING:
    from wigwag.robots.grid import OccupancyGrid

__all__ = [
    "MAX_COORDINATE",
    "ROBOTS",
    "Capabilities",
    "CarriesOut",
    "Described",
    "Goal",
    "HasMinimap",
    "KnowsMap",
    "Option",
    "Realtime",
    "RendersTrajectory",
    "Robot",
    "RobotState",
    "RobotTask",
    "Trail",
    "TravelsDistance",
    "WaitsForConnection",
    "create_robot",
    "navigation_goal",
    "options_with",
    "register_robot",
    "robot_names",
]

logger = logging.getLogger(__name__)

#: The statuses a task ends in.
FINISHED = frozenset({TaskStatus.SUCCEEDED, TaskStatus.FAILED, TaskStatus.CANCELLED})
#: Largest coordinate (and origin) in metres, so that positions stay cells of the grid.
MAX_COORDINATE = 1_000_000.0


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


class Trail:
    """The states a robot went through, oldest first, in bounded memory.

    Every state is kept until ``capacity`` are held; then every other one is dropped and,
    from then on, only every second new state is kept (every fourth after the next
    halving, and so on). A run of hours thus keeps its whole path, at a coarser time step,
    in at most ``capacity`` states; the latest state is always the last one.
    """

    def __init__(self, capacity: int = 20_000) -> None:
        if capacity < 4:
            raise ValueError(f"a trail needs a capacity of at least 4 states, got {capacity}")
        self.capacity = capacity
        self._kept: list[RobotState] = []
        self._latest: RobotState | None = None  # newer than the kept ones, not kept yet
        self._stride = 1
        self._seen = 0

    def append(self, state: RobotState) -> None:
        if self._seen % self._stride == 0:
            self._kept.append(state)
            self._latest = None
            if len(self._kept) >= self.capacity:
                self._kept = self._kept[::2]
                self._stride *= 2
                self._seen = 0
        else:
            self._latest = state
        self._seen += 1

    def states(self) -> list[RobotState]:
        return [*self._kept] if self._latest is None else [*self._kept, self._latest]

    def since(self, t: float) -> list[RobotState]:
        """The states from time ``t`` on, found from the newest end (the minimap's trail)."""
        recent = [] if self._latest is None else [self._latest]
        for state in reversed(self._kept):
            if state.t < t:
                break
            recent.append(state)
        return recent[::-1]

    @property
    def first(self) -> RobotState | None:
        return self._kept[0] if self._kept else self._latest

    @property
    def last(self) -> RobotState | None:
        return self._latest or (self._kept[-1] if self._kept else None)

    def __len__(self) -> int:
        return len(self._kept) + (self._latest is not None)

    def __bool__(self) -> bool:
        return bool(self._kept) or self._latest is not None


class RobotTask:
    """The handle of one long action, as back ends return it: ``status``, ``reason`` (why
    it failed or was cancelled, else ""), ``feedback`` and ``cancel()`` (no effect once it
    has finished). Back ends subclass it and finish it with ``_finish``."""

    backend: ClassVar[str] = "robot"

    def __init__(self, action: str, *, status: TaskStatus = TaskStatus.PENDING) -> None:
        self.action = action
        self._status = status
        self.reason = ""
        self._feedback: dict[str, Any] = {}

    @property
    def status(self) -> TaskStatus:
        return self._status

    @property
    def feedback(self) -> dict[str, Any]:
        return dict(self._feedback)

    @property
    def done(self) -> bool:
        """Whether the task has finished: succeeded, failed or cancelled."""
        return self._status in FINISHED

    def cancel(self) -> None:
        if not self.done:
            self._finish(TaskStatus.CANCELLED, "cancelled")

    def _finish(self, status: TaskStatus, reason: str = "") -> None:
        self._status = status
        self.reason = reason
        if status is TaskStatus.FAILED:
            logger.info("%s: %s failed: %s", self.backend, self.action, reason)

    def __repr__(self) -> str:
        reason = f", reason={self.reason!r}" if self.reason else ""
        return f"{type(self).__name__}({self.action!r}, {self._status.value}{reason})"


#: A navigation goal: x and y in metres, and the yaw to arrive in (None: any heading).
Goal = tuple[float, float, float | None]


def navigation_goal(
    command: NavigateTo, waypoints: Mapping[str, Goal], *, no_waypoints: str = "none"
) -> tuple[Goal, str | None]:
    """The goal ``command`` asks for, and why it cannot be driven to (None when it can).

    A waypoint name resolves through ``waypoints`` (the command's yaw, when given, replaces
    the waypoint's); otherwise the command needs both x and y. Every coordinate must be
    finite. An unknown waypoint's message lists the known ones, or says ``no_waypoints``
    when there are none; the goal is then ``(nan, nan, None)``, as it is for a command with
    neither a waypoint nor both coordinates. Back ends fail the task with this message, so
    every back end answers a bad goal alike.
    """
    if command.waypoint is not None:
        waypoint = waypoints.get(command.waypoint)
        if waypoint is None:
            known = ", ".join(sorted(waypoints)) or no_waypoints
            return (math.nan, math.nan, None), f"unknown waypoint {command.waypoint!r}; waypoints: {known}"
        goal = (waypoint[0], waypoint[1], command.yaw if command.yaw is not None else waypoint[2])
    elif command.x is None or command.y is None:
        return (math.nan, math.nan, None), "a goal needs a waypoint, or both x and y"
    else:
        goal = (command.x, command.y, command.yaw)
    values = [goal[0], goal[1]] + ([] if goal[2] is None else [goal[2]])
    if not all(math.isfinite(v) for v in values):
        return goal, f"the goal {values} is not finite"
    return goal, None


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


# Optional capabilities: what some back ends can do beyond the Robot contract. Callers
# check for one with isinstance (they are runtime-checkable) before using it.


@runtime_checkable
class CarriesOut(Protocol):
    """Can tell before a run which commands it would not carry out (a dry run, a simulator
    without a world): ``cannot_execute(command)`` is why not, with what to change, or None
    when it can. A controller whose actions wait for their results (an automaton) is
    refused at start on such a robot, rather than seeing every action succeed at once.
    A waypoint or topic may hold ``$with`` (an automaton's placeholder): only whether the
    robot can go to named waypoints at all is asked then."""

    def cannot_execute(self, command: Command) -> str | None: ...


@runtime_checkable
class HasMinimap(Protocol):
    """Draws a small top-down view of itself for the overlay (the simulator)."""

    def minimap(
        self, size_px: int = 200, *, span_m: float = 5.0, status_text: str | None = None
    ) -> npt.NDArray[np.uint8]: ...


@runtime_checkable
class KnowsMap(Protocol):
    """Knows a map of the world it drives in (the simulator in a world)."""

    def known_map(self) -> tuple[OccupancyGrid, int] | None:
        """What the robot knows of its world (updated in place as it explores) and a version
        that grows with every change; None when it drives on open floor."""
        ...


@runtime_checkable
class RendersTrajectory(Protocol):
    """Writes a plot of the path it drove to a PNG file (the simulator)."""

    def render_trajectory_png(
        self,
        path: str | os.PathLike[str],
        *,
        title: str | None = None,
        events: Sequence[tuple[float, str]] | None = None,
        status_text: str | None = None,
    ) -> Path: ...


@runtime_checkable
class TravelsDistance(Protocol):
    """Knows the length of the path it drove, in metres (the simulator)."""

    def distance_travelled(self) -> float: ...


@runtime_checkable
class WaitsForConnection(Protocol):
    """Can tell whether the real robot listens (ROS 2): ``wait_for_connection`` waits at
    most ``timeout`` seconds for a subscriber (and, with ``odometry``, for odometry)."""

    def wait_for_connection(self, *, timeout: float, odometry: bool = True) -> bool: ...


@runtime_checkable
class Realtime(Protocol):
    """A back end whose ``realtime`` says it moves in wall-clock time (a real robot), so a
    stalled pipeline must stop it itself."""

    realtime: bool


@runtime_checkable
class Described(Protocol):
    """A back end that can say in a few words what it drives, for a run's summary
    ("ROS 2 robot: Twists on /cmd_vel, DDS domain 0")."""

    def describe(self) -> str: ...


@dataclass(frozen=True)
class Capabilities:
    """What the rest of wigwag may ask of a back end by name, before building one.

    A back end declares its own as the class attribute ``capabilities``, read through
    :data:`ROBOTS` by :func:`wigwag.robots.kinds.robot_capabilities`; one that declares none
    has none of them. Callers ask these, never the back end's name.
    """

    #: Drives in a simulator map (``--world``); other back ends refuse one.
    has_world: bool = False
    #: Moves only in memory, so a replay may drive it as the recording did (a replay of
    #: any other robot drives the log robot unless ``--robot`` says otherwise).
    simulated: bool = False
    #: Building one opens no connection, so ``check`` builds one to check option values.
    builds_offline: bool = False
    #: Moves in wall-clock time, so a synthetic operator's frames are paced for it.
    realtime: bool = False
    #: A ROS 2 robot: takes the options namespace, cmd_vel_topic, stamped, domain_id,
    #: discovery and static_peers, and obeys Twists on cmd_vel, so a guard process can stand
    #: between the pipeline and it (``run``, ``launch``).
    speaks_ros: bool = False


class Option:
    """What a back end's keyword option means, as its constructor's annotation declares it
    (``max_linear: Annotated[float, Option("Clamp on the forward speed (m/s).")] = 0.5``),
    with pydantic bounds (``ge=0``) checked before the robot is built. The meaning is the
    option's description in the schema and its line in ``docs/robot_options.md``."""

    __slots__ = ("bounds", "meaning")

    def __init__(self, meaning: str, **bounds: Any) -> None:
        self.meaning = meaning
        self.bounds = bounds

    def __repr__(self) -> str:
        return f"Option({self.meaning!r})"


OptionsT = TypeVar("OptionsT")


def options_with(
    options_type: type[OptionsT], options: OptionsT | None, overrides: Mapping[str, Any]
) -> OptionsT:
    """A back end's options (a frozen dataclass of ``options_type`` whose fields carry
    :class:`Option` annotations): ``options`` (the defaults when None) with the keyword
    ``overrides`` in place of theirs. An unknown keyword raises TypeError naming it."""
    if options is None:
        return options_type(**overrides)
    if not isinstance(options, options_type):
        raise TypeError(f"options must be {options_type.__name__}, got {type(options).__name__}")
    replaced: OptionsT = dataclasses.replace(options, **overrides)  # type: ignore[type-var]
    return replaced


RobotFactory = Callable[..., Robot]
F = TypeVar("F", bound=RobotFactory)

#: The robot back ends by name. The built-in ones are lazy entries: listing them imports
#: nothing, and ``ros2`` (which needs cyclonedds) is imported only when it is used. One
#: registration is all a plug-in needs: its options model comes from its constructor's
#: keyword options and their :class:`Option` annotations, its :class:`Capabilities` from
#: its class attribute ``capabilities`` (see :mod:`wigwag.robots.kinds`).
ROBOTS: Registry[RobotFactory] = Registry("robot", error=BackendError)
ROBOTS.register("sim", "wigwag.robots.sim:SimRobot")
ROBOTS.register("log", "wigwag.robots.log:LogRobot")
ROBOTS.register("ros2", "wigwag.robots.ros2:Ros2Robot")


def register_robot(name: str) -> Callable[[F], F]:
    """Decorator registering a factory (usually the class) under ``name`` in :data:`ROBOTS`.

    Raises ValueError when another factory already holds the name.
    """

    def decorate(factory: F) -> F:
        ROBOTS.register(name, factory)
        return factory

    return decorate


def create_robot(name: str, **options: Any) -> Robot:
    """Build the robot registered as ``name`` with keyword ``options``.

    Raises BackendError for an unknown name (with a did-you-mean hint and the known ones)
    or options the back end rejects.
    """
    factory = ROBOTS.get(name)
    try:
        return factory(**options)
    except (TypeError, ValueError) as err:
        raise BackendError(f"Could not create robot {name!r} with options {options}: {err}") from err


def robot_names() -> list[str]:
    """The registered robot names, sorted (imports none of the back ends)."""
    return ROBOTS.names()
