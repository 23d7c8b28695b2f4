"""Checks that a ``--log`` file's commands follow from its events and the teleop profile."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from wigwag.control.teleop import Motion, TeleopProfile
from wigwag.latency import without_wall_clock


def read_log(path: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def replayable_log(path: Path) -> list[dict[str, Any]]:
    """A log's lines as two runs of one recording must give them: all but the wall time
    measured in an event's latency (``wigwag.latency.WALL_CLOCK_FIELDS``)."""
    return [without_wall_clock(line) for line in read_log(path)]


def _same_direction(value: float, target: float, previous: float) -> bool:
    # A ramped value moves from the previous one towards the target, never past it.
    low, high = sorted((previous, target))
    return low - 1e-9 <= value <= high + 1e-9


def assert_commands_follow_events(lines: list[dict[str, Any]], profile: TeleopProfile) -> None:
    """Every command is explained: motion by the latest mapped event, stops by a stop event,
    a lost operator, the deadman or the exit; the log ends with a stop."""
    assert lines, "empty log"
    assert lines[-1]["reason"] == "exit" and lines[-1]["commands"] == [{"type": "stop"}]
    last_motion: tuple[float, Motion] | None = None
    linear = angular = 0.0
    for line in lines[:-1]:
        event = line["event"]
        mapping = profile.mappings.get(event["name"]) if event else None
        if isinstance(mapping, Motion):
            last_motion = (line["t"], mapping)
        for command in line["commands"]:
            if command["type"] == "velocity":
                assert math.isfinite(command["linear"]) and math.isfinite(command["angular"])
                assert last_motion is not None, f"motion with no event before it at t={line['t']}"
                since, motion = last_motion
                assert line["t"] - since < profile.deadman_timeout + 1e-9, f"stale motion at t={line['t']}"
                assert _same_direction(command["linear"], motion.linear, linear), line
                assert _same_direction(command["angular"], motion.angular, angular), line
                linear, angular = command["linear"], command["angular"]
            elif command["type"] == "stop":
                explained = (
                    mapping == "stop"
                    or not line["operator"]
                    or last_motion is None
                    or line["t"] - last_motion[0] >= profile.deadman_timeout - 1e-9
                )
                assert explained, f"unexplained stop at t={line['t']}"
                linear = angular = 0.0
                last_motion = None
            else:
                raise AssertionError(f"unexpected command {command}")
