"""The split pipeline's event latency without DDS: the ``events`` message carries an event's
named frame and the frame's ``read_ns`` across a round trip, an older message without them
still decodes (no latency, no crash), and the controller node's delay is the one
``wigwag run`` gives for the same frames, with ``ms`` the stamp difference.

The process tests (launch on a real video) are in ``tests/ros/test_split_latency.py``."""

from __future__ import annotations

import json
from typing import Any

import pytest

from wigwag.app import load_teleop
from wigwag.codec.jsonl import (
    EventsMessage,
    NamedFrame,
    decode,
    encode,
    events_message,
    read_events_message,
)
from wigwag.control.teleop import TeleopController
from wigwag.latency import EventDelay, NamingRuns, RunDelays, summary_rows
from wigwag.nodes.controller import event_delay
from wigwag.nodes.launch import LogSummary
from wigwag.stages import Actuated
from wigwag.types import Event, Gesture, Stop, Velocity

FPS = 25.0
READ_NS = 5_000_000_000  # a monotonic stamp: where the estimator read frame 0


def _gesture(name: str, t: float, score: float = 0.9) -> Gesture:
    return Gesture(name=name, score=score, t=t, recognizer="test")


def _wire(index: int, event: Event | None, named: NamedFrame | None, read_ns: int | None) -> dict[str, Any]:
    """The events message as the controller decodes it: encoded to strict JSON and back."""
    t = index / FPS
    message = events_message(
        index, t, operator=True, gestures=[_gesture("ok_go", t)], event=event, named=named, read_ns=read_ns
    )
    return decode(encode(message))


def _onset(index: int, name: str = "ok_go") -> Event:
    t = index / FPS
    return Event(name=name, t=t, since=t, score=0.9)


def test_the_named_frame_and_read_stamp_survive_the_round_trip() -> None:
    named = NamedFrame(24, 24 / FPS, READ_NS + 24 * 40_000_000)
    data = _wire(35, _onset(35), named, READ_NS + 35 * 40_000_000)

    message = read_events_message(data)

    assert isinstance(message, EventsMessage)
    assert message.named == named
    assert message.read_ns == READ_NS + 35 * 40_000_000
    assert data["event"]["named"] == {"frame": 24, "t": 24 / FPS, "read_ns": named.read_ns}


def test_an_older_message_without_the_fields_decodes_with_no_latency() -> None:
    data = _wire(35, _onset(35), NamedFrame(24, 24 / FPS, READ_NS), READ_NS)
    del data["event"]["named"], data["read_ns"]

    message = read_events_message(data)

    assert isinstance(message, EventsMessage)
    assert message.event == _onset(35) and message.named is None and message.read_ns is None
    done = Actuated((Velocity(0.1, 0.0),), None)
    assert event_delay(message, done, READ_NS, controller=None) is None


@pytest.mark.parametrize(
    ("named", "said"),
    [
        ({"frame": "24", "t": 0.96}, "named frame"),
        ({"frame": 24}, "without a finite time"),
        ({"frame": 24, "t": 0.96, "read_ns": -3}, "monotonic_ns"),
        ([24, 0.96], "named frame"),
    ],
)
def test_a_malformed_named_frame_is_a_value_error_saying_what(named: Any, said: str) -> None:
    data = _wire(35, _onset(35), None, READ_NS)
    data["event"]["named"] = named
    with pytest.raises(ValueError, match=said):
        read_events_message(data)


def test_the_controllers_delay_counts_frames_from_the_named_frame_and_ms_from_its_stamp() -> None:
    first_ns, event_ns, executed_ns = READ_NS, READ_NS + 460_000_000, READ_NS + 470_500_000
    message = read_events_message(_wire(35, _onset(35), NamedFrame(24, 24 / FPS, first_ns), event_ns))
    assert isinstance(message, EventsMessage)

    delay = event_delay(message, Actuated((Velocity(0.1, 0.0),), None), executed_ns, controller=None)

    assert delay is not None
    line = delay.as_dict()
    assert line["recognized_frame"] == 24 and line["frames"] == 11
    assert line["media_ms"] == pytest.approx(440.0)
    assert line["processing_ms"] == pytest.approx(10.5)  # the event frame's read to execute
    assert line["ms"] == pytest.approx(470.5)  # the first naming frame's read to execute
    assert line["commanded"] is True and "no_command" not in line


def test_an_event_the_recognizer_never_named_and_one_without_a_command_say_so() -> None:
    never = read_events_message(_wire(35, _onset(35), None, READ_NS))
    stop = read_events_message(_wire(35, _onset(35, "stop"), NamedFrame(30, 30 / FPS, READ_NS), READ_NS))
    held = read_events_message(_wire(36, Event("ok_go", 36 / FPS, 35 / FPS, 0.9), None, READ_NS))
    assert isinstance(never, EventsMessage) and isinstance(stop, EventsMessage)
    assert isinstance(held, EventsMessage)
    teleop = TeleopController(load_teleop(None, gestures="finger_bits"))  # maps ok_go and stop

    unnamed = event_delay(never, Actuated((Velocity(0.1, 0.0),), None), READ_NS + 1_000_000, teleop)
    at_rest = event_delay(stop, Actuated((), None), READ_NS + 1_000_000, teleop)

    assert unnamed is not None and unnamed.as_dict()["recognized_frame"] is None
    assert unnamed.ms is None and unnamed.processing_ms == pytest.approx(1.0)
    assert at_rest is not None and at_rest.ms is None
    assert at_rest.no_command == "nothing to send: the robot was already stopped"
    assert event_delay(held, Actuated((), None), READ_NS, teleop) is None  # not the event's first frame


def test_the_recognizers_runs_are_the_in_process_trackers_runs() -> None:
    # The run restarts once the gesture was absent for more than the window: the split
    # pipeline's recognizer follows it with the class the in-process DelayTracker uses.
    runs = NamingRuns(window=3, min_score=0.5)
    names = ["ok_go", "ok_go", None, None, None, None, "ok_go", "stop", "ok_go"]
    for index, name in enumerate(names):
        gestures = [] if name is None else [_gesture(name, index / FPS), _gesture("weak", index / FPS, 0.4)]
        runs.observe(gestures, index, index / FPS, READ_NS + index)
    ok_go, stop = runs.first("ok_go"), runs.first("stop")
    assert ok_go is not None and (ok_go.frame, ok_go.stamp_ns) == (6, READ_NS + 6)
    assert stop is not None and stop.frame == 7
    assert runs.first("weak") is None  # under min_score: never named


def test_launchs_summary_reads_the_delays_back_from_the_controllers_log(tmp_path: Any) -> None:
    message = read_events_message(
        _wire(35, _onset(35), NamedFrame(24, 24 / FPS, READ_NS), READ_NS + 460_000_000)
    )
    assert isinstance(message, EventsMessage)
    delay = event_delay(message, Actuated((Stop(),), None), READ_NS + 470_000_000, controller=None)
    assert delay is not None
    line = {
        "t": 35 / FPS,
        "frame": 35,
        "event": {"name": "ok_go"},
        "commands": [],
        "latency": delay.as_dict(),
    }
    log = tmp_path / "controller.jsonl"
    log.write_text(json.dumps(line) + "\n" + json.dumps({"t": 1.5, "frame": None, "reason": "exit"}) + "\n")

    seen = LogSummary.read(log)

    direct = RunDelays()
    direct.add(delay)
    assert summary_rows(seen.delays.as_dict()) == summary_rows(direct.as_dict())
    assert summary_rows(seen.delays.as_dict()) == [
        ("recognizer → wire", "p50/p95 470/470 ms, 11/11 frames (1 of 1 events sent a command)")
    ]
    with pytest.raises(ValueError, match="latency needs the fields"):
        EventDelay.from_log({"frame": 1, "t": 0.0, "event": {"name": "x"}, "latency": {}})
