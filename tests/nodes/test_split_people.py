"""The split pipeline's ``people``: the recognizer node counts the frame's people into the
``events`` message, and the controller node's log line carries them as ``wigwag run``'s does.
(The process tests comparing whole logs are in ``tests/ros/test_nodes.py``.)"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from wigwag.codec.jsonl import EventsMessage, decode, encode, events_message, read_events_message
from wigwag.codec.log_lines import log_line, people_in
from wigwag.skeletons import MP_HAND21, MP_POSE33
from wigwag.types import Skeleton


def _skeleton(layout: Any) -> Skeleton:
    joints = len(layout.joints)
    return Skeleton(layout=layout, points=np.zeros((joints, 3)), scores=np.ones(joints))


def test_people_counts_bodies_not_hands() -> None:
    frame = [_skeleton(MP_POSE33), _skeleton(MP_HAND21), _skeleton(MP_POSE33)]
    assert people_in(frame) == 2
    assert people_in([]) == 0


def test_the_count_crosses_the_events_topic_into_the_controllers_log_line() -> None:
    data = decode(encode(events_message(3, 0.1, operator=True, gestures=[], event=None, people=2)))
    message = read_events_message(data)
    assert isinstance(message, EventsMessage) and message.people == 2
    split = log_line(0.1, 3, operator=True, gestures=[], event=None, commands=[], people=message.people)
    frame = [_skeleton(MP_POSE33), _skeleton(MP_POSE33)]
    in_process = log_line(0.1, 3, operator=True, gestures=[], event=None, commands=[], skeletons=frame)
    assert split == in_process and split["people"] == 2


def test_an_older_message_has_no_count_and_a_bad_count_is_refused() -> None:
    data = decode(encode(events_message(3, 0.1, operator=True, gestures=[], event=None)))
    message = read_events_message(data)
    assert isinstance(message, EventsMessage) and message.people is None
    assert "people" not in log_line(0.1, 3, operator=True, gestures=[], event=None, commands=[], people=None)
    for bad in (-1, 1.5, "2", True):
        with pytest.raises(ValueError, match="events people: a count"):
            read_events_message(data | {"people": bad})


def test_a_hand_gestures_side_crosses_the_topic_so_both_logs_name_it() -> None:
    from wigwag.types import Gesture

    said = [Gesture(name="left:fist", score=0.9, t=0.1, recognizer="finger_code", payload={"side": "left"})]
    data = decode(encode(events_message(3, 0.1, operator=True, gestures=said, event=None)))
    message = read_events_message(data)
    assert isinstance(message, EventsMessage)
    split = log_line(0.1, 3, operator=True, gestures=message.gestures, event=None, commands=[])
    in_process = log_line(0.1, 3, operator=True, gestures=said, event=None, commands=[])
    assert split == in_process and split["gestures"][0]["hand"] == "left"
