"""The JSON carried by the split pipeline's ``std_msgs/String`` topics, and back.

The nodes of :mod:`wigwag.ros.nodes` hand stages their inputs as strict JSON (no NaN: a
missing value is ``null``) inside ``std_msgs/String``, so any ROS 2 tool can read them and
the next stage rebuilds exactly what the previous one had:

- ``skeletons`` (one per frame): ``{"frame", "t", "source", "skeletons": [...]}`` where
  each skeleton is ``{"layout", "points", "scores", "world", "handedness", "track_id",
  "image_size"}``; points, scores and world are nested lists with ``null`` for NaN (a
  missing joint), and a layout wigwag does not register also carries ``joints`` and
  ``bones``. Floats are written with Python's shortest round-tripping repr, so the
  rebuilt arrays are bit-for-bit the estimator's.
- ``gestures`` (one per frame, seed 000's ``found_pose``): ``{"frame", "t", "gestures":
  [{"name", "score", "recognizer"}]}``.
- ``events`` (one per frame, with or without an event, so a controller runs its deadman
  and timeouts on frame time): ``{"frame", "t", "operator", "gestures", "event": {"name",
  "t", "since", "score"} | null}``.
- the end of the stream, on the same topics (after the last frame, in order):
  ``{"end": true, "frames": n, "t": last_t}``.

``t`` is the frame time in seconds, exact (ROS header stamps, on the PoseArray and
markers, are rounded to the nanosecond). Any message may also carry ``*_ns`` fields:
``time.monotonic_ns()`` when a node read, took or sent it, for latency measurements on one
machine; readers ignore what they do not know.

Plain Python and numpy; no DDS import.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from wigwag.skeletons import LAYOUTS
from wigwag.types import Event, Gesture, Layout, Skeleton

__all__ = [
    "EndOfStream",
    "EventsMessage",
    "FrameMessage",
    "decode",
    "encode",
    "end_message",
    "event_from_json",
    "event_json",
    "events_message",
    "frame_message",
    "gesture_from_json",
    "gesture_json",
    "gestures_message",
    "read_events_message",
    "read_frame_message",
    "read_message",
    "skeleton_from_json",
    "skeleton_json",
]


def encode(message: dict[str, Any]) -> str:
    """Strict, compact JSON; a NaN or infinity left in ``message`` raises ValueError."""
    return json.dumps(message, separators=(",", ":"), allow_nan=False)


def decode(text: str) -> dict[str, Any]:
    """The JSON object in ``text``; anything else raises ValueError saying what came."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise ValueError(f"not JSON: {err}: {text[:80]!r}") from err
    if not isinstance(data, dict):
        raise ValueError(f"expected a JSON object, got {type(data).__name__}: {text[:80]!r}")
    return data


def _finite(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _rows(array: np.ndarray) -> list[Any]:
    """An array as nested lists, each non-finite value as None (a missing value)."""
    if array.ndim == 1:
        return [_finite(v) for v in array]
    return [_rows(row) for row in array]


def _array(rows: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    # None becomes NaN in a float array, which is what a missing joint is.
    try:
        array = np.array(rows, dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{what}: not an array of numbers: {err}") from err
    if array.shape != shape:
        raise ValueError(f"{what}: expected shape {shape}, got {array.shape}")
    return array


# --- Skeletons -----------------------------------------------------------------------------


def skeleton_json(skeleton: Skeleton) -> dict[str, Any]:
    """The JSON form of one skeleton (see the module docstring); NaN becomes null."""
    layout = skeleton.layout
    data: dict[str, Any] = {"layout": layout.name}
    if LAYOUTS.get(layout.name) != layout:
        # Not one of wigwag's registered layouts: carry it along so the reader can rebuild it.
        data["joints"] = list(layout.joints)
        data["bones"] = [list(bone) for bone in layout.bones]
    data["points"] = _rows(np.asarray(skeleton.points, dtype=float))
    data["scores"] = _rows(np.asarray(skeleton.scores, dtype=float))
    data["world"] = None if skeleton.world is None else _rows(np.asarray(skeleton.world, dtype=float))
    data["handedness"] = skeleton.handedness
    data["track_id"] = None if skeleton.track_id is None else int(skeleton.track_id)
    data["image_size"] = None if skeleton.image_size is None else [int(v) for v in skeleton.image_size]
    return data


def skeleton_from_json(data: dict[str, Any]) -> Skeleton:
    """The skeleton :func:`skeleton_json` wrote. Raises ValueError naming what is wrong."""
    try:
        name = str(data["layout"])
        if "joints" in data:
            layout = Layout(
                name=name,
                joints=tuple(str(j) for j in data["joints"]),
                bones=tuple((str(a), str(b)) for a, b in data.get("bones", [])),
            )
        elif name in LAYOUTS:
            layout = LAYOUTS[name]
        else:
            raise ValueError(f"unknown layout {name!r} (known: {', '.join(LAYOUTS)})")
        count = len(layout)
        world = data.get("world")
        size = data.get("image_size")
        track_id = data.get("track_id")
        handedness = data.get("handedness")
        return Skeleton(
            layout=layout,
            points=_array(data["points"], (count, 3), f"{name} points"),
            scores=_array(data["scores"], (count,), f"{name} scores"),
            world=None if world is None else _array(world, (count, 3), f"{name} world"),
            handedness=None if handedness is None else str(handedness),
            track_id=None if track_id is None else int(track_id),
            image_size=None if size is None else (int(size[0]), int(size[1])),
        )
    except KeyError as err:
        raise ValueError(f"skeleton without {err.args[0]!r}") from None


# --- Frames --------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class FrameMessage:
    """What the ``skeletons`` topic says about one frame."""

    index: int
    t: float
    skeletons: tuple[Skeleton, ...]
    source: str = ""


@dataclass(frozen=True)
class EndOfStream:
    """The source ended after ``frames`` frames, the last at ``t`` (0.0 when there were none)."""

    frames: int
    t: float


def frame_message(index: int, t: float, skeletons: Sequence[Skeleton], *, source: str = "") -> dict[str, Any]:
    """The ``skeletons`` message of one frame (before encoding; add ``*_ns`` fields freely)."""
    return {
        "frame": int(index),
        "t": float(t),
        "source": source,
        "skeletons": [skeleton_json(s) for s in skeletons],
    }


def end_message(frames: int, t: float) -> dict[str, Any]:
    """The end-of-stream marker every pipeline topic carries after its last frame."""
    return {"end": True, "frames": int(frames), "t": float(t)}


def _time(data: dict[str, Any], what: str) -> float:
    t = data.get("t")
    if isinstance(t, bool) or not isinstance(t, int | float) or not math.isfinite(t):
        raise ValueError(f"{what} without a finite time t: {t!r}")
    return float(t)


def _end(data: dict[str, Any]) -> EndOfStream | None:
    if data.get("end") is not True:
        return None
    return EndOfStream(frames=int(data.get("frames", 0)), t=_time(data, "end of stream"))


def read_frame_message(data: dict[str, Any]) -> FrameMessage | EndOfStream:
    """A decoded ``skeletons`` message as a frame or the end of the stream; ValueError when
    it is neither."""
    end = _end(data)
    if end is not None:
        return end
    if "frame" not in data or not isinstance(data.get("skeletons"), list):
        raise ValueError(f"a skeletons message needs frame and skeletons, got keys {sorted(data)}")
    return FrameMessage(
        index=int(data["frame"]),
        t=_time(data, "frame"),
        skeletons=tuple(skeleton_from_json(s) for s in data["skeletons"]),
        source=str(data.get("source", "")),
    )


# --- Gestures and events -------------------------------------------------------------------


def gesture_json(gesture: Gesture) -> dict[str, Any]:
    """A gesture's name, score (null when not finite) and recognizer; the payload (angles,
    notes for the overlay) stays in the recognizer's process."""
    return {"name": gesture.name, "score": _finite(gesture.score), "recognizer": gesture.recognizer}


def gesture_from_json(data: dict[str, Any], t: float) -> Gesture:
    score = data.get("score")
    return Gesture(
        name=str(data["name"]),
        score=math.nan if score is None else float(score),
        t=t,
        recognizer=str(data.get("recognizer", "")),
    )


def event_json(event: Event | None) -> dict[str, Any] | None:
    if event is None:
        return None
    return {"name": event.name, "t": event.t, "since": event.since, "score": _finite(event.score)}


def event_from_json(data: dict[str, Any] | None) -> Event | None:
    if data is None:
        return None
    score = data.get("score")
    return Event(
        name=str(data["name"]),
        t=float(data["t"]),
        since=float(data["since"]),
        score=math.nan if score is None else float(score),
    )


def gestures_message(index: int, t: float, gestures: Sequence[Gesture]) -> dict[str, Any]:
    """The ``gestures`` message of one frame (seed 000's ``found_pose``, with scores)."""
    return {"frame": int(index), "t": float(t), "gestures": [gesture_json(g) for g in gestures]}


@dataclass(frozen=True)
class EventsMessage:
    """What the ``events`` topic says about one frame: all a controller needs to step."""

    index: int
    t: float
    operator: bool
    gestures: tuple[Gesture, ...]
    event: Event | None


def events_message(
    index: int, t: float, *, operator: bool, gestures: Sequence[Gesture], event: Event | None
) -> dict[str, Any]:
    """The ``events`` message of one frame; ``event`` None when no gesture is stable."""
    return {
        "frame": int(index),
        "t": float(t),
        "operator": bool(operator),
        "gestures": [gesture_json(g) for g in gestures],
        "event": event_json(event),
    }


def read_events_message(data: dict[str, Any]) -> EventsMessage | EndOfStream:
    """A decoded ``events`` message as a frame's events or the end of the stream."""
    end = _end(data)
    if end is not None:
        return end
    try:
        t = _time(data, "events")
        return EventsMessage(
            index=int(data["frame"]),
            t=t,
            operator=bool(data["operator"]),
            gestures=tuple(gesture_from_json(g, t) for g in data["gestures"]),
            event=event_from_json(data["event"]),
        )
    except (KeyError, TypeError) as err:
        raise ValueError(f"an events message needs frame, operator, gestures and event: {err}") from err


def read_message(text: str, topic: str) -> dict[str, Any]:
    """``decode`` with the topic named in the error."""
    try:
        return decode(text)
    except ValueError as err:
        raise ValueError(f"{topic}: {err}") from err
