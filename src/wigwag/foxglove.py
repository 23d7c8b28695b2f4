"""The live view: :class:`FoxgloveView`, a pipeline tap serving a Foxglove WebSocket.

Foxglove (the app, or app.foxglove.dev in a browser) connects to ``ws://HOST:PORT`` and
subscribes to what its panels show. The view publishes the session's messages
(:class:`~wigwag.bags.topics.SessionTopics`): the same topics, the same ROS 2 types, the
same CDR bytes as a ``--record`` bag, so one layout (``docs/foxglove/wigwag_layout.json``)
shows both. Besides those, the view sends the tracker's decisions about the operator
(``tracker.events`` or ``tracker.handover`` on: who was chosen, each loss, re-acquisition
and hand-over) on ``<namespace>/operator`` as std_msgs/String JSON, one message per event,
for a Raw Messages or Log panel; a bag does not record them (the log has them).

It never slows or breaks the run: a message goes out only on a channel somebody has
subscribed to (the frame's JPEG is encoded only then, and with nobody subscribed at all a
frame costs a few checks); the server sends from its own threads and drops what a slow
client cannot take; and an error while publishing is logged once, never raised into the
pipeline.
"""

from __future__ import annotations

import json
import logging
import socket
import threading
import time
from types import TracebackType
from typing import TYPE_CHECKING

import foxglove
from foxglove.websocket import ChannelView, Client, ServerListener

from wigwag.bags.schema import STRING, typestore
from wigwag.bags.topics import RosMessage, SessionTopics
from wigwag.errors import WigwagError
from wigwag.ros.messages import String

if TYPE_CHECKING:
    from wigwag.pipeline import StageRecord

__all__ = ["DEFAULT_PORT", "FoxgloveView"]

logger = logging.getLogger(__name__)

DEFAULT_PORT = 8765
#: How long :meth:`FoxgloveView.close` waits for the server's port: the server's ``stop``
#: returns while its own thread still listens (about 1 ms, measured under load in more than
#: half of 300 stops), and a run started right after on the same port would be refused.
PORT_RELEASE_S = 1.0
#: How long :meth:`FoxgloveView.close` lets the server go on sending after the last message
#: while a client is subscribed. The server's ``stop`` discards what it still holds for a
#: client (its send queue is dropped, only the close frame goes out), and that is always
#: the run's end: its exit stop and last pose. Under load its sending threads lagged the
#: pipeline by enough that the tail was lost in 8 of 20 runs; the SDK tells nobody when a
#: queue is empty, so the view waits this long (a client further behind than that still
#: loses the tail).
DRAIN_S = 0.5


class _Listener(ServerListener):
    """The server's callbacks (its threads): note who subscribed to the map or the path,
    so the next frame sends them again for the newcomer."""

    def __init__(self, resend_topics: set[str]) -> None:
        self._resend_topics = resend_topics
        self.resend = threading.Event()

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        logger.debug("foxglove: client %d subscribed to %s", client.id, channel.topic)
        if channel.topic in self._resend_topics:
            self.resend.set()

    def on_unsubscribe(self, client: Client, channel: ChannelView) -> None:
        logger.debug("foxglove: client %d unsubscribed from %s", client.id, channel.topic)


class FoxgloveView:
    """A pipeline tap (:class:`~wigwag.pipeline.StageTap`) that serves the run live to
    Foxglove over a WebSocket on ``host``:``port`` (port 0: any free port, see
    :attr:`port`).

    The server starts here, so a port in use is a :class:`~wigwag.errors.WigwagError`
    (naming ``flag``, the option that sets the port) before the run starts. ``namespace``
    prefixes wigwag's topics (as the recorder's); ``jpeg_quality`` is the images'; ``name``
    is the server's name shown in Foxglove. Timestamps are the wall clock at the first
    record plus the frame time, so the frames keep their spacing. :meth:`close` stops the
    server and is idempotent; also a context manager.
    """

    def __init__(
        self,
        *,
        host: str = "127.0.0.1",
        port: int = DEFAULT_PORT,
        namespace: str = "/wigwag",
        jpeg_quality: int = 80,
        name: str = "wigwag",
        flag: str = "--foxglove-port",
    ) -> None:
        try:
            import foxglove
        except ImportError as err:  # a dependency: only a broken install lacks it
            raise WigwagError(
                f"the live view needs the foxglove-sdk package: pip install foxglove-sdk ({err})"
            ) from err
        self._topics = SessionTopics(
            namespace=namespace, jpeg_quality=jpeg_quality, where=f"foxglove {host}:{port}"
        )
        self._context = foxglove.Context()
        self._channels: dict[str, foxglove.Channel] = {}
        for topic, msgtype in self._topics.topics().items():
            self._channel(topic, msgtype)
        self._image_topic = self._topics.topic("image/compressed")
        self._operator_topic = self._topics.topic("operator")
        self._channel(self._operator_topic, STRING)
        self._listener = _Listener({self._topics.topic("map"), self._topics.topic("robot/path")})
        try:
            self._server = foxglove.start_server(
                name=name, host=host, port=port, context=self._context, server_listener=self._listener
            )
        except RuntimeError as err:
            raise WigwagError(
                f"cannot serve the Foxglove view on {host}:{port}: {err}; choose another port with {flag}"
            ) from err
        self.host = host
        self.port: int = self._server.port
        self._start_ns: int | None = None
        self._last_sent: float | None = None  # monotonic time of the last message sent
        self._failed = False
        self._closed = False
        logger.info("Foxglove live view on ws://%s:%d", host, self.port)

    @property
    def url(self) -> str:
        """The address to open in Foxglove (``ws://host:port``)."""
        return f"ws://{self.host}:{self.port}"

    def subscribed(self) -> list[str]:
        """The topics some client is subscribed to now."""
        return sorted(topic for topic, channel in self._channels.items() if channel.has_sinks())

    def _channel(self, topic: str, msgtype: str) -> foxglove.Channel:
        channel = self._channels.get(topic)
        if channel is None:
            msgdef, _ = typestore().generate_msgdef(msgtype, ros_version=2)
            schema = foxglove.Schema(name=msgtype, encoding="ros2msg", data=msgdef.encode())
            channel = foxglove.Channel(topic, schema=schema, message_encoding="cdr", context=self._context)
            self._channels[topic] = channel
        return channel

    def write(self, record: StageRecord) -> None:
        """Publish one record's messages to the subscribed clients; never raises."""
        if self._closed:
            return
        try:
            self._publish(record)
        except Exception as err:
            # The view is an onlooker: whatever goes wrong here, the robot keeps being driven.
            if not self._failed:
                logger.warning(
                    "foxglove: could not publish frame at t=%.3f: %s", record.t, err, exc_info=True
                )
            self._failed = True

    def _publish(self, record: StageRecord) -> None:
        if self._start_ns is None:
            self._start_ns = time.time_ns() - round(record.t * 1e9)
        stamp_ns = self._start_ns + round(record.t * 1e9)
        again = self._listener.resend.is_set()
        if again:
            self._listener.resend.clear()
        if not again and not any(channel.has_sinks() for channel in self._channels.values()):
            self._topics.skip(record)
            return
        images = self._channels[self._image_topic].has_sinks()
        for message in self._topics.messages(record, stamp_ns, images=images, map_again=again):
            self._send(message, stamp_ns)
        for event in record.operator_events:
            self._send(self._operator_message(record, event), stamp_ns)

    def _operator_message(self, record: StageRecord, event: dict[str, object]) -> RosMessage:
        """One of the tracker's events (``{"event", "track"}``) as the ``operator`` topic's
        JSON, with the frame's time and index."""
        index = None if record.frame is None else record.frame.index
        data = json.dumps({"t": record.t, "frame": index, **event})
        return RosMessage(self._operator_topic, STRING, String(data=data))

    def _send(self, message: RosMessage, stamp_ns: int) -> None:
        channel = self._channel(message.topic, message.msgtype)
        if channel.has_sinks():
            # Serialising is the cost; a message nobody subscribed to is never serialised.
            channel.log(message.message.serialize(), log_time=stamp_ns)
            self._last_sent = time.monotonic()

    def close(self) -> None:
        """Stop the server (clients see it close); its port is free again on return.

        While a client is subscribed, the server first gets up to :data:`DRAIN_S` seconds
        from the last message to send what it still holds, so a viewer sees the run's end."""
        if self._closed:
            return
        self._closed = True
        if self._last_sent is not None and self.subscribed():
            time.sleep(max(0.0, self._last_sent + DRAIN_S - time.monotonic()))
        self._server.stop()
        for channel in self._channels.values():
            channel.close()
        if not _port_freed(self.host, self.port):
            logger.warning(
                "Foxglove live view: %s still taken %.1f s after closing", self.url, PORT_RELEASE_S
            )
        logger.info("Foxglove live view on %s closed", self.url)

    def __enter__(self) -> FoxgloveView:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"FoxgloveView({self.url!r})"


def _port_freed(host: str, port: int, timeout: float = PORT_RELEASE_S) -> bool:
    """Whether nothing listens on ``host``:``port`` within ``timeout`` seconds.

    Probed as a new server would take it (``create_server``, with SO_REUSEADDR), so a
    connection of the stopped server's that lingers in TIME_WAIT does not count."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            with socket.create_server((host, port)):
                return True
        except OSError:
            if time.monotonic() >= deadline:
                return False
        time.sleep(0.001)
