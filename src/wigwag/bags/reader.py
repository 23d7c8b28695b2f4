"""Reading a recorded session back: :func:`read_session` gives a :class:`Session` of
:class:`RecordedFrame`, commands, gestures, events and the automaton's reports, from a bag
directory or its ``.mcap`` file, complete or not (see :mod:`wigwag.bags`)."""

from __future__ import annotations

import logging
import struct
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, TypeVar

from wigwag.bags.bagdir import Bag, open_bag
from wigwag.bags.schema import FORMAT, STRING, deserialize
from wigwag.codec.jsonl import COMMAND_LINE_KEYS, decode, gesture_from_json, skeleton_from_json
from wigwag.errors import SourceError
from wigwag.ros.names import resolve_topic
from wigwag.types import Gesture, Skeleton

__all__ = ["BAD_MESSAGE", "RecordedFrame", "Session", "read_session"]

logger = logging.getLogger(__name__)

_T = TypeVar("_T")


@dataclass(frozen=True, eq=False)
class RecordedFrame:
    """One recorded frame: its time and index, every skeleton the estimator found, and the
    position among them of the one the tracker chose as operator (None: nobody)."""

    t: float
    index: int
    skeletons: tuple[Skeleton, ...]
    operator: int | None
    stamp_ns: int


@dataclass(frozen=True, eq=False)
class Session:
    """What :func:`read_session` found in a bag.

    ``commands`` are every command sent, exit stop included, as ``(t, command_as_dict)``
    in the order sent (the shape :func:`commands_from_log` gives for a ``--log``).
    ``gestures`` are per frame ``(t, frame index, gestures)`` (scores kept, payloads not);
    ``events`` and ``automaton`` the JSON lines of those topics; ``images`` how many frames
    carry an image; ``topics`` every topic's ``(type, message count)``; ``header`` the
    recorder's ``/wigwag/session`` line; ``namespace`` the recording's topic prefix.
    """

    path: Path
    frames: tuple[RecordedFrame, ...]
    commands: tuple[tuple[float, dict[str, Any]], ...]
    gestures: tuple[tuple[float, int, tuple[Gesture, ...]], ...]
    events: tuple[dict[str, Any], ...]
    automaton: tuple[dict[str, Any], ...]
    images: int
    topics: dict[str, tuple[str, int]]
    namespace: str = "/wigwag"
    header: dict[str, Any] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """Seconds from the first recorded frame to the last."""
        return self.frames[-1].t - self.frames[0].t if self.frames else 0.0


#: Every exception deserialising CDR or parsing JSON can raise on a damaged message (rosbags'
#: SerdeError is an Exception subclass; deep JSON nesting raises RecursionError).
BAD_MESSAGE = (
    ValueError, KeyError, TypeError, IndexError, AttributeError, OverflowError, RecursionError,
    struct.error,
)  # fmt: skip


def _where(bag: Bag) -> Path:
    """The path errors about a bag's content name: its storage file, when it has one."""
    return bag.files[0] if len(bag.files) == 1 else bag.path


def _namespace(path: Path, topics: dict[str, tuple[str, int]], namespace: str | None) -> str:
    if namespace is not None:
        resolved = resolve_topic(namespace.rstrip("/") or "/", namespace="/")
        if f"{resolved.rstrip('/')}/skeletons" not in topics:
            raise SourceError(
                f"{path}: no {resolved.rstrip('/')}/skeletons topic (topics: {', '.join(topics)})"
            )
        return resolved
    found = sorted(t for t, (msgtype, _) in topics.items() if t.endswith("/skeletons") and msgtype == STRING)
    if not found:
        raise SourceError(
            f"{path}: not a wigwag recording: no .../skeletons topic of std_msgs/String "
            f"(topics: {', '.join(sorted(topics)) or 'none'})"
        )
    if len(found) > 1:
        raise SourceError(f"{path}: several wigwag recordings ({', '.join(found)}); pass the namespace")
    return found[0].removesuffix("/skeletons") or "/"


def read_session(path: str | Path, *, namespace: str | None = None) -> Session:
    """Read a bag written by :class:`BagRecorder`: the directory or its ``.mcap`` file.

    ``namespace`` picks the recording when a bag holds several (default: the only one).
    A bag that was never closed (the recorder was killed), or is damaged, gives every
    complete record it holds, and a warning saying what was wrong and how much was
    recovered. Raises :class:`~wigwag.errors.SourceError` naming the file for a missing,
    unreadable or foreign bag, or a message that is not what the recorder writes.
    """
    bag = open_bag(path)
    where = _where(bag)
    topics = bag.topics
    base = _namespace(where, topics, namespace).rstrip("/")
    wanted = {
        f"{base}/{name}"
        for name in ("session", "skeletons", "gestures", "events", "automaton", "commands")
        if topics.get(f"{base}/{name}", ("", 0))[0] == STRING
    }
    lines: dict[str, list[tuple[int, dict[str, Any]]]] = {
        f"{base}/{name}": []
        for name in ("session", "skeletons", "gestures", "events", "automaton", "commands")
    }
    for file, topic, stamp, raw in bag.messages(wanted):
        try:
            value = decode(deserialize(raw, STRING).data)
        except BAD_MESSAGE as err:
            raise SourceError(f"{file}: bad message on {topic} at {stamp} ns: {err}") from err
        lines[topic].append((stamp, value))
    images = topics.get(f"{base}/image/compressed", ("", 0))[1]
    session = _session(where, base, lines, images, topics)
    if bag.problems or not bag.closed:
        logger.warning("%s", _recovery_note(bag, session))
    return replace(session, path=bag.path)


def _recovery_note(bag: Bag, session: Session) -> str:
    """What was wrong with ``bag``, what was recovered, and what to do about it."""
    state = "was not closed (the recording was interrupted)" if not bag.closed else "is damaged"
    shown = "; ".join(bag.problems[:3]) + (
        f"; and {len(bag.problems) - 3} more" if len(bag.problems) > 3 else ""
    )
    frames = session.frames
    span = f" ({frames[0].t:.1f}–{frames[-1].t:.1f} s)" if frames else ""
    lost = bag.size - bag.read
    tail = f"; the last {lost} bytes could not be read" if lost else ""
    return (
        f"{bag.path} {state}: {shown}. Recovered {len(frames)} frames{span} and {bag.message_count} "
        f"messages{tail}. `wigwag bag reindex {bag.path}` repairs it for other tools (ros2 bag, Foxglove)."
    )


def _parsed(
    path: Path,
    topic: str,
    lines: list[tuple[int, dict[str, Any]]],
    parse: Callable[[int, dict[str, Any]], _T],
) -> list[_T]:
    parsed = []
    for stamp, value in lines:
        try:
            parsed.append(parse(stamp, value))
        except (ValueError, KeyError, TypeError, IndexError, AttributeError) as err:
            raise SourceError(
                f"{path}: bad message on {topic} at {stamp} ns: {type(err).__name__}: {err}"
            ) from err
    return parsed


def _frame_from_json(stamp: int, value: dict[str, Any]) -> RecordedFrame:
    skeletons = tuple(skeleton_from_json(s) for s in value["skeletons"])
    operator = value.get("operator")
    if operator is not None and not 0 <= int(operator) < len(skeletons):
        raise ValueError(f"operator {operator} but {len(skeletons)} skeletons")
    return RecordedFrame(
        t=float(value["t"]),
        index=int(value["frame"]),
        skeletons=skeletons,
        operator=None if operator is None else int(operator),
        stamp_ns=stamp,
    )


def _gestures_from_json(stamp: int, value: dict[str, Any]) -> tuple[float, int, tuple[Gesture, ...]]:
    t = float(value["t"])
    return t, int(value["frame"]), tuple(gesture_from_json(g, t) for g in value["gestures"])


def _command_from_json(stamp: int, value: dict[str, Any]) -> tuple[int, int, float, dict[str, Any]]:
    command = {k: v for k, v in value.items() if k not in COMMAND_LINE_KEYS}
    if "type" not in command:
        raise KeyError("type")
    return stamp, int(value.get("seq", 0)), float(value["t"]), command


def _session(
    path: Path,
    base: str,
    lines: dict[str, list[tuple[int, dict[str, Any]]]],
    images: int,
    topics: dict[str, tuple[str, int]],
) -> Session:
    topic = f"{base}/session"
    header = next((value for _, value in lines[topic]), {})
    (version,) = _parsed(path, topic, [(0, header)], lambda _, v: int(v.get("format", FORMAT)))
    if version > FORMAT:
        raise SourceError(f"{path}: recorded in wigwag format {version}; this wigwag reads up to {FORMAT}")
    topic = f"{base}/commands"
    # Sorted by time, then by the order the recorder sent them within a frame.
    commands = sorted(_parsed(path, topic, lines[topic], _command_from_json), key=lambda c: c[:2])
    return Session(
        path=path,
        frames=tuple(_parsed(path, f"{base}/skeletons", lines[f"{base}/skeletons"], _frame_from_json)),
        commands=tuple((t, command) for _, _, t, command in commands),
        gestures=tuple(_parsed(path, f"{base}/gestures", lines[f"{base}/gestures"], _gestures_from_json)),
        events=tuple(v for _, v in lines[f"{base}/events"]),
        automaton=tuple(v for _, v in lines[f"{base}/automaton"]),
        images=images,
        topics=topics,
        namespace=base or "/",
        header=header,
    )
