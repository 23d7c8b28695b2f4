"""Data passed between pipeline stages.

Frozen dataclasses holding numpy arrays. This module imports nothing else of wigwag, so
every stage can depend on it without cycles.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any, Protocol

import numpy as np

__all__ = [
    "NOTHING",
    "Cancel",
    "Command",
    "Event",
    "Frame",
    "Gesture",
    "Layout",
    "NavigateTo",
    "Publish",
    "Skeleton",
    "Stop",
    "Task",
    "TaskStatus",
    "Velocity",
    "command_as_dict",
]

#: The label every recognizer answers when no known gesture is shown.
NOTHING = "nothing"


@dataclass(frozen=True)
class Layout:
    """Named joints and the bones that join them, for one keypoint format."""

    name: str
    joints: tuple[str, ...]
    bones: tuple[tuple[str, str], ...] = ()

    def index(self, joint: str) -> int:
        try:
            return self.joints.index(joint)
        except ValueError as err:
            raise KeyError(f"layout {self.name} has no joint {joint!r}") from err

    def __contains__(self, joint: object) -> bool:
        return joint in self.joints

    def __len__(self) -> int:
        return len(self.joints)


@dataclass(frozen=True, eq=False)
class Skeleton:
    """One person's (or one hand's) keypoints in one frame.

    ``points`` are x, y normalised to the image (0..1, y down) plus relative depth;
    missing joints are NaN, never 0. ``image_size`` (width, height) lets features undo the
    normalisation where pixel geometry matters; ``None`` means x and y share one scale.
    """

    layout: Layout
    points: np.ndarray
    scores: np.ndarray
    world: np.ndarray | None = None
    handedness: str | None = None
    track_id: int | None = None
    image_size: tuple[int, int] | None = None

    def __post_init__(self) -> None:
        expected = (len(self.layout), 3)
        if self.points.shape != expected:
            raise ValueError(f"{self.layout.name} points must be {expected}, got {self.points.shape}")
        if self.scores.shape != (len(self.layout),):
            raise ValueError(
                f"{self.layout.name} scores must be ({len(self.layout)},), got {self.scores.shape}"
            )

    def joint(self, name: str) -> np.ndarray:
        """The (x, y, z) of a named joint; NaN when the layout lacks it or it is missing."""
        if name not in self.layout:
            return np.full(3, np.nan)
        return np.asarray(self.points[self.layout.index(name)])

    def pixel_scale(self) -> np.ndarray:
        """Factors that turn normalised x, y into pixel-proportional ones."""
        return np.array(self.pixel_factors())

    def pixel_factors(self) -> tuple[float, float]:
        """:meth:`pixel_scale` as Python floats, for a live frame's scalar paths."""
        size = self.image_size
        return (1.0, 1.0) if size is None else (float(size[0]), float(size[1]))

    def bbox(self) -> tuple[float, float, float, float] | None:
        """(x_min, y_min, x_max, y_max) of the present joints, or None when none are."""
        xy = self.points[:, :2]
        present = ~np.isnan(xy).any(axis=1)
        if not present.any():
            return None
        lo = xy[present].min(axis=0)
        hi = xy[present].max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


@dataclass(frozen=True, eq=False)
class Frame:
    """What a source yields: a timestamp, and an image or skeletons (or both)."""

    t: float
    index: int
    image: np.ndarray | None = None
    skeletons: tuple[Skeleton, ...] | None = None
    source: str = ""

    @property
    def size(self) -> tuple[int, int] | None:
        """(width, height) of the image, when there is one."""
        if self.image is None:
            return None
        height, width = self.image.shape[:2]
        return int(width), int(height)


@dataclass(frozen=True)
class Gesture:
    """One recognizer's answer for one frame."""

    name: str
    score: float
    t: float
    recognizer: str
    payload: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Event:
    """A gesture that passed the temporal filter: what controllers see.

    ``since`` is when this stable gesture began; ``t == since`` marks its onset.
    """

    name: str
    t: float
    since: float
    score: float = 1.0
    payload: dict[str, Any] = field(default_factory=dict)

    @property
    def is_onset(self) -> bool:
        return self.t == self.since


@dataclass(frozen=True)
class Velocity:
    linear: float
    angular: float


@dataclass(frozen=True)
class Stop:
    """Zero velocity, now."""


@dataclass(frozen=True)
class NavigateTo:
    x: float | None = None
    y: float | None = None
    yaw: float | None = None
    waypoint: str | None = None


@dataclass(frozen=True)
class Publish:
    topic: str
    type: str
    data: Any = None


@dataclass(frozen=True)
class Cancel:
    """Cancel the running long action."""


Command = Velocity | Stop | NavigateTo | Publish | Cancel


def command_as_dict(command: Command) -> dict[str, Any]:
    """The JSON form of a command, as ``--log`` lines carry it: ``{"type": ..., ...}``."""
    if isinstance(command, Velocity):
        return {"type": "velocity", "linear": command.linear, "angular": command.angular}
    if isinstance(command, Stop):
        return {"type": "stop"}
    if isinstance(command, NavigateTo):
        fields = {"x": command.x, "y": command.y, "yaw": command.yaw, "waypoint": command.waypoint}
        return {"type": "navigate", **{k: v for k, v in fields.items() if v is not None}}
    if isinstance(command, Publish):
        return {"type": "publish", "topic": command.topic, "msg_type": command.type, "data": command.data}
    return {"type": "cancel"}


class TaskStatus(str, Enum):
    PENDING = "pending"
    ACTIVE = "active"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    CANCELLED = "cancelled"


class Task(Protocol):
    """Handle a robot returns for a long action."""

    @property
    def status(self) -> TaskStatus: ...

    @property
    def reason(self) -> str:
        """Why it failed or was cancelled; "" otherwise."""
        ...

    @property
    def feedback(self) -> dict[str, Any]: ...

    def cancel(self) -> None: ...
