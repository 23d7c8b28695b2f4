"""``wigwag node recognizer``: ``skeletons`` in, the operator tracked, gestures recognized
and filtered, ``gestures`` and ``events`` out.

For each event's latency (:mod:`wigwag.latency`) the node follows the run of frames in
which the recognizer names each gesture, as ``wigwag run`` does
(:class:`~wigwag.latency.NamingRuns`), and sends with the event, on the frame it begins,
the first frame of its run and the estimator's ``read_ns`` stamp of that frame
(:class:`~wigwag.codec.jsonl.NamedFrame`); every ``events`` message forwards its frame's
``read_ns``. The controller node turns them into the event's delay.

After each frame's ``events`` it sends the tracker's operator on ``operator`` while an
estimator node listens (:class:`~wigwag.nodes.follow.OperatorTeller`), so a multi-person
estimator updates the operator on every frame, as in-process."""

from __future__ import annotations

import logging
import time
from contextlib import ExitStack
from typing import Any, NamedTuple

from wigwag.app import perception_from_spec
from wigwag.codec.jsonl import (
    EndOfStream,
    FrameMessage,
    NamedFrame,
    end_message,
    events_message,
    gestures_message,
    read_frame_message,
)
from wigwag.codec.log_lines import people_in
from wigwag.errors import BackendError
from wigwag.latency import NamingRuns
from wigwag.nodes.follow import OperatorTeller
from wigwag.nodes.options import check_recognizer
from wigwag.nodes.topics import (
    EVENTS_TOPIC,
    GESTURES_TOPIC,
    MAX_WAIT_S,
    SKELETONS_TOPIC,
    Status,
    linger,
    node_transport,
    publish_json,
    stream_qos,
    take,
)
from wigwag.pipeline import StageRecord, StageTap
from wigwag.ros.messages import String
from wigwag.ros.qos import COMMANDS, SENSOR_DATA
from wigwag.ros.transport import DdsTransport, Publisher, Subscription
from wigwag.shutdown import StopRequest, stop_requested
from wigwag.sidecars import foxglove_view
from wigwag.spec import NodesSpec, PipelineSpec
from wigwag.stages import Perception
from wigwag.types import Frame

__all__ = ["recognizer_main", "recognizer_perception"]

logger = logging.getLogger(__name__)


def recognizer_main(spec: PipelineSpec) -> int:
    """Recognize every frame of ``skeletons`` into ``gestures`` and ``events`` until the
    end marker (forwarded) or a signal (SIGTERM, SIGHUP, SIGINT); returns 0, or 1 when
    DDS fails (logged). Reads the sections :func:`recognizer_perception` reads, and
    ``nodes``. A ``wait_for`` node that is not downstream, and unknown gesture sets, models
    or profiles, raise ConfigError before anything runs. With ``sinks.foxglove`` it serves
    the skeletons, the operator, the gestures and the events to Foxglove
    (:func:`wigwag.sidecars.foxglove_view`)."""
    check_recognizer(spec)
    stages = recognizer_perception(spec)
    nodes = spec.nodes
    view = foxglove_view(spec, name="wigwag recognizer")
    with stop_requested("recognizer") as stop, ExitStack() as stack:
        if view is not None:
            stack.callback(view.close)
        try:
            with node_transport(spec) as dds:
                _recognize(nodes, stages, dds, stop, view)
        except BackendError as err:
            logger.error("recognizer: %s", err)
            return 1
    return 0


def recognizer_perception(spec: PipelineSpec) -> Perception:
    """The tracker, recognizer and filter exactly as :func:`wigwag.app.build_pipeline`
    configures them for ``wigwag run`` (from the ``tracker``, ``recognizer`` and ``filter``
    sections, ``controller.teleop`` and ``estimator.mirrored``), so a split run cannot
    drift from the in-process one."""
    return perception_from_spec(spec)


def _recognize(
    nodes: NodesSpec, stages: Perception, dds: DdsTransport, stop: StopRequest, view: StageTap | None
) -> None:
    stream = stream_qos(nodes.reliable, COMMANDS)
    skeletons_sub: Subscription[String] = dds.subscription(
        SKELETONS_TOPIC, String, qos=stream_qos(nodes.reliable, SENSOR_DATA)
    )
    gestures_pub: Publisher[String] = dds.publisher(GESTURES_TOPIC, String, qos=stream)
    events_pub: Publisher[String] = dds.publisher(EVENTS_TOPIC, String, qos=stream)
    status = Status(dds, "recognizer")
    teller = OperatorTeller(dds)
    runs = NamingRuns.for_perception(stages)
    ready = False
    frames, last_t = 0, 0.0
    last_input = time.monotonic()
    end: EndOfStream | None = None
    while not stop.requested and end is None:
        if not ready and _recognizer_ready(nodes, skeletons_sub, events_pub, status):
            status.announce("ready")
            ready = True
        skeletons_sub.wait(timeout=MAX_WAIT_S)
        batch = take(skeletons_sub, "recognizer")
        if batch:
            last_input = time.monotonic()
        for received_ns, data in batch:
            try:
                message = read_frame_message(data)
            except ValueError as err:
                logger.warning("recognizer: skipping a frame: %s", err)
                continue
            if isinstance(message, EndOfStream):
                end = message
                break
            stamps = _Stamps(received_ns, _read_stamp(data))
            _recognize_frame(stages, runs, message, stamps, (gestures_pub, events_pub), view, teller)
            frames, last_t = frames + 1, message.t
        if (
            end is None
            and status.state_of("estimator") == "end"
            and time.monotonic() - last_input >= nodes.drain
        ):
            logger.warning("recognizer: the estimator ended but its end marker never came")
            end = EndOfStream(frames=frames, t=last_t)
    if end is None:
        logger.info("recognizer: stopped after %d frames; no end marker", frames)
        return
    marker = end_message(frames, last_t)
    publish_json(gestures_pub, dict(marker))
    publish_json(events_pub, dict(marker))
    status.announce("end", frames=frames, t=last_t)
    logger.info("recognizer: end after %d frames", frames)
    linger(status, nodes.wait_for, stop)


class _Stamps(NamedTuple):
    """A frame's ``time.monotonic_ns()`` stamps: taken here, and read by the estimator (None:
    its message had none)."""

    received_ns: int
    read_ns: int | None


def _read_stamp(data: dict[str, Any]) -> int | None:
    """The estimator's ``read_ns`` of a ``skeletons`` message; None when missing or not a stamp."""
    value = data.get("read_ns")
    return value if isinstance(value, int) and not isinstance(value, bool) and value >= 0 else None


def _recognize_frame(
    stages: Perception,
    runs: NamingRuns,
    message: FrameMessage,
    stamps: _Stamps,
    publishers: tuple[Publisher[String], Publisher[String]],
    view: StageTap | None,
    teller: OperatorTeller | None = None,
) -> None:
    """One frame's skeletons recognized, published on ``gestures`` and ``events`` (with the
    event's named frame on its first frame), the operator told to the estimator node, and
    shown."""
    t, (gestures_pub, events_pub) = message.t, publishers
    skeletons = list(message.skeletons)
    seen = stages.recognize(skeletons, t)
    operator, gestures, event = seen.operator, seen.gestures, seen.event
    runs.observe(gestures, message.index, t, stamps.read_ns)
    named = None
    if event is not None and event.is_onset and (run := runs.first(event.name)) is not None:
        named = NamedFrame(run.frame, run.t, run.stamp_ns)
    publish_json(gestures_pub, gestures_message(message.index, t, gestures))
    line = events_message(
        message.index, t, operator=operator is not None, gestures=gestures, event=event,
        named=named, read_ns=stamps.read_ns, people=people_in(skeletons),
        operator_events=seen.operator_events,
    )  # fmt: skip
    line["received_ns"] = stamps.received_ns
    publish_json(events_pub, line)
    if teller is not None:  # after the events: the commands' path comes first
        teller.tell(message.index, t, operator)
    if view is not None:
        frame = Frame(t, message.index, None, tuple(skeletons), "recognizer")
        view.write(
            StageRecord(
                t=t,
                frame=frame,
                skeletons=tuple(skeletons),
                operator=operator,
                gestures=tuple(gestures),
                event=event,
                operator_events=seen.operator_events,
            )
        )


def _recognizer_ready(
    nodes: NodesSpec,
    skeletons_sub: Subscription[String],
    events_pub: Publisher[String],
    status: Status,
) -> bool:
    if skeletons_sub.publisher_count == 0:
        return False
    if not nodes.wait_for:
        return True
    return events_pub.subscriber_count > 0 and all(status.state_of(n) == "ready" for n in nodes.wait_for)
