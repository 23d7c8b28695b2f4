"""The tracker's events on the live view: ``/wigwag/operator``, one JSON String a event
(a real WebSocket client speaking Foxglove's protocol, as tests/test_foxglove.py)."""

from __future__ import annotations

import json
import struct
import time

import pytest

from wigwag.bags.schema import deserialize
from wigwag.foxglove import FoxgloveView
from wigwag.pipeline import StageRecord
from wigwag.types import Frame

websockets_sync = pytest.importorskip("websockets.sync.client", reason="the test client needs websockets")

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 1


def test_the_live_view_sends_each_operator_event_on_its_topic() -> None:
    with (
        FoxgloveView(port=0) as view,
        websockets_sync.connect(view.url, subprotocols=[SUBPROTOCOL], open_timeout=5) as ws,
    ):
        channels: dict[str, dict[str, object]] = {}
        while "/wigwag/operator" not in channels:
            message = json.loads(ws.recv(timeout=5))
            if message["op"] == "advertise":
                channels |= {c["topic"]: c for c in message["channels"]}
        channel = channels["/wigwag/operator"]
        assert channel["schemaName"] == "std_msgs/msg/String"
        subscribe = {"op": "subscribe", "subscriptions": [{"id": 3, "channelId": channel["id"]}]}
        ws.send(json.dumps(subscribe))
        deadline = time.monotonic() + 5
        while view.subscribed() != ["/wigwag/operator"]:
            assert time.monotonic() < deadline, "the subscription took"
            time.sleep(0.02)
        view.write(StageRecord(t=0.96, frame=Frame(t=0.96, index=24)))  # no event: nothing sent
        events = ({"event": "lost", "track": 0}, {"event": "handover", "track": 1})
        view.write(StageRecord(t=1.0, frame=Frame(t=1.0, index=25), operator_events=events))
        got = []
        while len(got) < 2:
            frame = ws.recv(timeout=5)
            if isinstance(frame, str):
                continue
            assert struct.unpack_from("<BI", frame) == (MESSAGE_DATA, 3)
            got.append(json.loads(deserialize(frame[13:], "std_msgs/msg/String").data))
    assert got == [
        {"t": 1.0, "frame": 25, "event": "lost", "track": 0},
        {"t": 1.0, "frame": 25, "event": "handover", "track": 1},
    ]
