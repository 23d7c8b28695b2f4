"""What the nodes share on the wire: the topic names, their QoS, and the ``status``
handshake (each node's ``ready`` and ``end``); see :mod:`wigwag.nodes` for the layout.

Importing this module needs the ``cyclonedds`` package.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from typing import Any

from wigwag.codec.jsonl import (
    read_message,
)
from wigwag.ros.codec import string_from_json
from wigwag.ros.messages import String
from wigwag.ros.network import (
    discovery_scope,
)
from wigwag.ros.qos import LATCHED, QosProfile
from wigwag.ros.transport import DdsTransport, Publisher, Subscription
from wigwag.shutdown import StopRequest
from wigwag.spec import PipelineSpec

__all__ = [
    "AUTOMATON_TOPIC",
    "COMMANDS_TOPIC",
    "EVENTS_TOPIC",
    "GESTURES_TOPIC",
    "KEYPOINTS_TOPIC",
    "LINGER_S",
    "MARKERS_TOPIC",
    "MAX_WAIT_S",
    "OPERATOR_TOPIC",
    "RELIABLE_STREAM",
    "SKELETONS_TOPIC",
    "STATUS_TOPIC",
    "Status",
    "linger",
    "node_transport",
    "publish_json",
    "stream_qos",
    "take",
]

logger = logging.getLogger(__name__)

SKELETONS_TOPIC = "skeletons"
KEYPOINTS_TOPIC = "keypoints"
MARKERS_TOPIC = "keypoints_markers"
GESTURES_TOPIC = "gestures"
EVENTS_TOPIC = "events"
COMMANDS_TOPIC = "commands"
AUTOMATON_TOPIC = "automaton_state"
STATUS_TOPIC = "status"
#: The recognizer's operator, back to the estimator (:mod:`wigwag.nodes.follow`).
OPERATOR_TOPIC = "operator"

#: ``skeletons`` and ``events`` with ``reliable``: every frame arrives while the reader
#: keeps up within 1000 frames (keep last on both ends, so a deep history is what holds).
RELIABLE_STREAM = QosProfile(depth=1000)

#: ``status`` has no key, so every node's announcements share one instance: a reader
#: keeping only the last would lose one node's "end" to another's a millisecond later.
_STATUS_READER = QosProfile(depth=100, transient_local=True)

#: Longest a node blocks in DDS, so a signal is acted on promptly.
MAX_WAIT_S = 0.05
#: How long a node that ended waits for the ``wait_for`` nodes downstream to end too,
#: keeping its writers (and their unacknowledged samples) alive meanwhile.
LINGER_S = 5.0


class Status:
    """This node's announcements on ``status`` and what the others announced."""

    def __init__(self, dds: DdsTransport, node: str) -> None:
        self.node = node
        self._pub: Publisher[String] = dds.publisher(STATUS_TOPIC, String, qos=LATCHED)
        self._sub: Subscription[String] = dds.subscription(STATUS_TOPIC, String, qos=_STATUS_READER)
        self._states: dict[str, dict[str, Any]] = {}

    def announce(self, state: str, **fields: Any) -> None:
        message = {"node": self.node, "state": state, **fields, "sent_ns": time.monotonic_ns()}
        self._pub.publish(string_from_json(message))
        logger.info("%s: %s", self.node, state)

    def state_of(self, node: str) -> str | None:
        """The latest state ``node`` announced (``ready``, ``end``), or None."""
        for message in self._sub.take():
            try:
                data = read_message(message.data, self._sub.topic)
            except ValueError as err:
                logger.warning("%s: %s", self.node, err)
                continue
            if isinstance(data.get("node"), str):
                self._states[data["node"]] = data
        known = self._states.get(node)
        return None if known is None else str(known.get("state"))


def take(sub: Subscription[String], node: str) -> list[tuple[int, dict[str, Any]]]:
    """Decoded messages with their take time; malformed ones are logged and skipped, so a
    stray publisher cannot bring a node down."""
    messages = sub.take()
    received = time.monotonic_ns()
    decoded: list[tuple[int, dict[str, Any]]] = []
    for message in messages:
        try:
            decoded.append((received, read_message(message.data, sub.topic)))
        except ValueError as err:
            logger.warning("%s: skipping a message: %s", node, err)
    return decoded


def publish_json(pub: Publisher[String], message: dict[str, Any]) -> None:
    message["sent_ns"] = time.monotonic_ns()
    pub.publish(string_from_json(message))


def node_transport(spec: PipelineSpec) -> DdsTransport:
    """A node's DDS transport (to enter): ``spec.nodes``' domain and namespace, its
    discovery reaching as far as ``spec.nodes`` says, else as ROS 2's variables say."""
    nodes = spec.nodes
    discovery = discovery_scope(range=nodes.discovery, static_peers=nodes.static_peers)
    return DdsTransport(domain_id=nodes.domain_id, namespace=nodes.namespace, discovery=discovery)


def stream_qos(reliable: bool, default: QosProfile) -> QosProfile:
    return RELIABLE_STREAM if reliable else default


def linger(status: Status, nodes: Sequence[str], stop: StopRequest) -> None:
    """Keep the writers alive until ``nodes`` announce their end (or a few seconds pass)."""
    deadline = time.monotonic() + LINGER_S
    while any(status.state_of(n) != "end" for n in nodes) and time.monotonic() < deadline:
        if stop.sleep(0.02):
            return
