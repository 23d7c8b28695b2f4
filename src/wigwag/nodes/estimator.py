"""``wigwag node estimator``: a source's frames, estimated, on ``skeletons``,
``keypoints`` and ``keypoints_markers``.

An estimator that can follow the tracker's operator (MultiPose, ``max_people`` above 1) is
told the newest the recognizer sent on ``operator`` before each frame
(:class:`~wigwag.nodes.follow.OperatorListener`), and that frame's ``skeletons`` message
says whose: ``followed_frame``, the frame after which the tracker kept that operator
(absent until one came, and for the other estimators, which do not subscribe)."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

from wigwag.app import estimator_stage
from wigwag.codec.jsonl import (
    end_message,
    frame_message,
)
from wigwag.errors import BackendError
from wigwag.estimators import Estimator
from wigwag.nodes.follow import OperatorListener
from wigwag.nodes.options import check_estimator
from wigwag.nodes.topics import (
    KEYPOINTS_TOPIC,
    MARKERS_TOPIC,
    SKELETONS_TOPIC,
    STATUS_TOPIC,
    Status,
    linger,
    node_transport,
    publish_json,
    stream_qos,
)
from wigwag.ros.codec import marker_array_from_skeletons, pose_array_from_skeleton
from wigwag.ros.messages import MarkerArray, PoseArray, String
from wigwag.ros.names import resolve_topic
from wigwag.ros.network import (
    domain_id_from_env,
)
from wigwag.ros.qos import SENSOR_DATA
from wigwag.ros.transport import DdsTransport, Publisher
from wigwag.shutdown import StopRequest, stop_requested
from wigwag.sources import Source, open_source
from wigwag.sources.prefetch import read_ahead
from wigwag.spec import NodesSpec, PipelineSpec
from wigwag.types import Frame

__all__ = ["estimator_main"]

logger = logging.getLogger(__name__)


def _estimator_for(spec: PipelineSpec, source: Source) -> Estimator:
    # estimator_stage honours mirrored (and max_hands) for an explicit hands estimator too.
    return estimator_stage(spec, source)


def estimator_main(spec: PipelineSpec) -> int:
    """Publish the frames of ``spec``'s source until it ends (then the end marker),
    ``max_frames`` is reached, or a signal (SIGTERM, SIGHUP, SIGINT); returns 0. Returns 1
    when DDS fails or the ``wait_for`` nodes are not ready in time (logged).

    Reads the ``source`` and ``estimator`` sections, ``recognizer.hands`` (MediaPipe Hands
    under ``auto``) and ``nodes``. ConfigError, before anything opens, when there is no
    source or ``wait_for`` names a node that is not downstream; a source that cannot be
    opened or read raises its SourceError."""
    check_estimator(spec)
    given = spec.source
    assert given.source is not None  # check_estimator
    with open_source(given.source, fps=given.fps, image_size=given.image_size) as source:
        estimator = _estimator_for(spec, source)
        try:
            with (
                stop_requested("estimator") as stop,
                node_transport(spec) as dds,
                read_ahead(source, given.prefetch) as read,
            ):
                return _estimate(spec, source, read, estimator, dds, stop)
        except BackendError as err:
            logger.error("estimator: %s", err)
            return 1
        finally:
            estimator.close()


def _estimate(
    spec: PipelineSpec,
    source: Source,
    read: Callable[[], Frame | None],
    estimator: Estimator,
    dds: DdsTransport,
    stop: StopRequest,
) -> int:
    nodes, max_frames, realtime = spec.nodes, spec.source.max_frames, spec.source.realtime
    skeletons_pub: Publisher[String] = dds.publisher(
        SKELETONS_TOPIC, String, qos=stream_qos(nodes.reliable, SENSOR_DATA)
    )
    keypoints_pub: Publisher[PoseArray] = dds.publisher(KEYPOINTS_TOPIC, PoseArray, qos=SENSOR_DATA)
    markers_pub: Publisher[MarkerArray] | None = (
        dds.publisher(MARKERS_TOPIC, MarkerArray, qos=SENSOR_DATA) if nodes.markers else None
    )
    status = Status(dds, "estimator")
    # Before the handshake, so the recognizer's writer has matched it by the first frame.
    listener = OperatorListener.for_estimator(dds, estimator)
    if nodes.wait_for and not _wait_ready(nodes, skeletons_pub, status, stop):
        return 0 if stop.requested else 1
    status.announce("ready")
    logger.info("estimator: %s -> %s", source.name, skeletons_pub.topic)
    frames, last_t = 0, 0.0
    started: tuple[float, float] | None = None  # (monotonic, frame t) of the first frame
    while not stop.requested and (max_frames is None or frames < max_frames):
        frame = read()
        if frame is None:
            break
        if realtime:
            if started is None:
                started = (time.monotonic(), frame.t)
            if stop.sleep(started[0] + (frame.t - started[1]) - time.monotonic()):
                break
        read_ns = time.monotonic_ns()
        followed = None if listener is None else listener.apply()
        skeletons = estimator.estimate(frame)
        if listener is not None:
            listener.saw(frame.index, skeletons)
        message = frame_message(frame.index, frame.t, skeletons, source=frame.source)
        message["read_ns"] = read_ns
        if followed is not None:
            message["followed_frame"] = followed  # whose operator it followed, for the record
        publish_json(skeletons_pub, message)
        for skeleton in skeletons:
            keypoints_pub.publish(pose_array_from_skeleton(skeleton, frame.t, frame_id=nodes.frame_id))
        if markers_pub is not None and skeletons:
            markers_pub.publish(marker_array_from_skeletons(skeletons, frame.t, frame_id=nodes.frame_id))
        frames, last_t = frames + 1, frame.t
    if stop.requested:
        logger.info("estimator: stopped after %d frames; no end marker", frames)
        return 0
    publish_json(skeletons_pub, end_message(frames, last_t))
    status.announce("end", frames=frames, t=last_t)
    logger.info("estimator: end of %s after %d frames", source.name, frames)
    linger(status, nodes.wait_for, stop)
    return 0


def _wait_ready(
    nodes: NodesSpec, skeletons_pub: Publisher[String], status: Status, stop: StopRequest
) -> bool:
    deadline = time.monotonic() + nodes.wait_timeout
    while True:
        missing = [n for n in nodes.wait_for if status.state_of(n) != "ready"]
        if not missing and skeletons_pub.subscriber_count > 0:
            return True
        if stop.requested:
            return False
        if time.monotonic() >= deadline:
            logger.error(
                "estimator: %s not ready on %s within %g s (are they running, on domain %d, "
                "in namespace %s, with the same --reliable?)",
                " and ".join(missing) or "no subscriber",
                resolve_topic(STATUS_TOPIC, namespace=nodes.namespace),
                nodes.wait_timeout,
                domain_id_from_env() if nodes.domain_id is None else nodes.domain_id,
                nodes.namespace,
            )
            return False
        stop.sleep(0.02)
