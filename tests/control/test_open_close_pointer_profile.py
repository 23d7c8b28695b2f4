"""The shipped teleop profile of ``--hands open_close_pointer``: only Pointer moves the
robot; Open and Close stop it at once; unsure answers move nothing (fake clock)."""

from __future__ import annotations

from wigwag.app import load_teleop
from wigwag.control.teleop import TeleopController
from wigwag.filter import StabilityFilter
from wigwag.types import Event, Gesture, Stop, Velocity

DT = 1 / 30


def _profile_events(answers: list[tuple[str, float]]) -> list[str | None]:
    stability = StabilityFilter(load_teleop("open_close_pointer", gestures="custom").filter)
    events = []
    for i, (name, score) in enumerate(answers):
        event = stability.update([Gesture(name, score, i * DT, "static_hand")], i * DT)
        events.append(None if event is None else event.name)
    return events


def test_pointer_drives_forward_and_open_or_close_stop_at_once() -> None:
    for stop in ("Open", "Close"):
        controller = TeleopController(load_teleop("open_close_pointer", gestures="custom"))
        moving = [controller.step(Event("Pointer", i * DT, 0.0), i * DT) for i in range(30)]
        assert moving[-1] == [Velocity(0.2, 0.0)]
        assert controller.step(Event(stop, 1.0, 1.0), 1.0) == [Stop()]
        assert controller.step(Event(stop, 1.0 + DT, 1.0), 1.0 + DT) == []


def test_a_confident_stop_fires_on_its_second_frame_and_beats_pointer() -> None:
    events = _profile_events([("Pointer", 0.99)] * 20 + [("Open", 0.95)] * 2)
    assert events[-1] == "Open"


def test_an_unsure_pointer_moves_nothing() -> None:
    # a relaxed hand rising into view was named Pointer at 0.5-0.8 (open_hand.mp4)
    assert set(_profile_events([("Pointer", 0.75)] * 60)) == {None}
    assert _profile_events([("Pointer", 0.95)] * 30)[-1] == "Pointer"
