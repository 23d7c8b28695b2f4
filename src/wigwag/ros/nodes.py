"""The pipeline's stages as separate ROS 2 nodes over DDS (``wigwag node <stage>``).

Where one machine is not enough, the stages of :class:`wigwag.pipeline.Pipeline` run as
processes that talk ROS 2 over Cyclone DDS (no ROS install needed)::

    estimator ──skeletons──▶ recognizer ──events──▶ controller ──cmd_vel_in──▶ guard ──cmd_vel──▶ robot

- :func:`estimator_main`: opens a source (:func:`wigwag.sources.open_source`), runs the
  estimator (``auto`` as ``wigwag run`` does: MediaPipe Pose for images, Hands with
  ``hands``, pass-through for keypoint sources) and publishes every frame.
- :func:`recognizer_main`: operator tracker, recognizer and stability filter, built by
  :func:`wigwag.app.build_pipeline` itself so they are configured exactly as in-process.
- :func:`controller_main`: the teleop controller or a sequencer over an automaton (again
  from ``build_pipeline``), a robot back end (``ros2`` by default: :class:`Ros2Robot`
  publishing on ``cmd_vel_in``, for a guard in front; or ``sim``, ``log``), and the same
  ``--log`` JSONL lines :class:`~wigwag.pipeline.Pipeline` writes.
- the guard: :func:`wigwag.ros.guard.guard_main`, re-exported here.

**Topics** (relative ones in ``namespace``, ``/wigwag`` by default; the robot's under
``robot_namespace``). JSON layouts are in :mod:`wigwag.codec.jsonl`.

================== ============================== ================================ ============
topic              type                           what                             QoS
================== ============================== ================================ ============
skeletons          std_msgs/String                JSON per frame, lossless         sensor data
keypoints          geometry_msgs/PoseArray        one per skeleton per frame       sensor data
keypoints_markers  visualization_msgs/MarkerArray one per frame with skeletons     sensor data
gestures           std_msgs/String                JSON per frame: names and scores commands
events             std_msgs/String                JSON per frame: stable event or  commands
                                                  null, operator present, gestures
commands           std_msgs/String                JSON per frame with commands     commands
automaton_state    std_msgs/String                JSON when the sequencer reports  latched
status             std_msgs/String                JSON: a node is ready, or ended  latched
cmd_vel_in         geometry_msgs/Twist            the controller's robot           commands
================== ============================== ================================ ============

QoS: "sensor data" is best effort, keep last 5; "commands" reliable, keep last 10;
"latched" reliable, transient local, keep last 1 (see :mod:`wigwag.ros.qos`). With
``reliable`` (give it to both ends) ``skeletons`` and ``events`` are reliable, keep last
1000: no frame is lost while the next stage keeps up within 1000 frames, which is what a
recorded input needs to give the in-process commands (the tests use it).

**Time.** Every stage takes the frame time ``t`` from the messages (``skeletons`` and
``events`` carry it exactly; PoseArray and marker headers carry it as stamps), so a split
run gives the commands of the in-process run at the same times. Only two things read a
clock, both at the process boundary: the controller's input watchdog (no ``events`` for
``input_timeout`` seconds of arrival time: the recognizer died or the network broke) and
the optional real-time pacing of a recorded source.

**One message per frame.** ``events`` carries every frame, with ``event: null`` when no
gesture is stable, because the controller steps once per frame as in-process: that is what
runs its deadman (a stable gesture gone for ``deadman_timeout`` of frame time) and lets a
sequencer watch its tasks.

**End of stream.** When the source ends, the estimator writes ``{"end": true, "frames": n,
"t": last_t}`` on ``skeletons`` after the last frame; the recognizer forwards it on
``gestures`` and ``events``; the controller then stops the robot and exits. Each node also
announces ``{"node": name, "state": "end"}`` on ``status``; when the in-band marker is
lost (best effort), a node ends ``drain`` seconds after its upstream's status says so.

**Start-up without losing frames.** A reader that has not yet discovered a writer drops
what it sends (ros2/rmw_cyclonedds#367). So each node announces ``{"state": "ready"}`` on
``status`` once its input has a matched writer (and, for ``wait_for`` nodes downstream,
once they are ready); the estimator reads no frame before the nodes in its ``wait_for``
are ready. ``launch`` chains them: estimator waits for the recognizer, which waits for the
controller, which (ros2 robot) waits for the guard.

**Stopping.** SIGTERM, SIGHUP and SIGINT end every node cleanly with exit code 0; a
controller always leaves the robot stopped (its robot's ``close`` sends a zero Twist), also when the
run fails. An estimator or recognizer stopped by a signal writes no end marker: the
controller's watchdog stops the robot and it waits for input to come back. Under
``launch``, a guard that dies is started again, and a starting guard sends the base a
zero Twist first (see :mod:`wigwag.ros.guard` for what the base itself must do when no
guard is left).

**Latency stamps.** Messages carry ``time.monotonic_ns()`` fields (``read_ns``,
``received_ns``, ``execute_ns``, ``sent_ns``); on one machine they give each hop's latency
(``benchmarks/bench_nodes.py``).

``wigwag launch --source video.mp4`` is these four commands, started downstream first
(``--dry-run`` prints them; the defaults say the rest: the guard relays ``/cmd_vel_in`` to
``/cmd_vel`` with a 0.5 s watchdog, the controller drives a ``ros2`` robot on
``/cmd_vel_in`` with the marshalling gestures)::

    wigwag node guard --namespace /
    wigwag node controller --wait-robot --namespace /wigwag
    wigwag node recognizer --wait-for controller --namespace /wigwag
    wigwag node estimator --source video.mp4 --wait-for recognizer --namespace /wigwag

Run by hand they may start in any order and on different machines of one DDS domain.

Importing this module needs the ``cyclonedds`` package.
"""

from __future__ import annotations

import ctypes
import logging
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from wigwag.app import build_pipeline, build_robot, estimator_stage, load_robot_options
from wigwag.codec.jsonl import (
    EndOfStream,
    EventsMessage,
    commands_message,
    end_message,
    events_message,
    exit_log_line,
    frame_message,
    gestures_message,
    log_line,
    log_text,
    read_events_message,
    read_frame_message,
    read_message,
)
from wigwag.config import positive_option
from wigwag.errors import BackendError, ConfigError
from wigwag.estimators import ESTIMATORS, Estimator, create_estimator
from wigwag.pipeline import Controller, Pipeline
from wigwag.robots import LogRobot, Robot
from wigwag.ros.codec import marker_array_from_skeletons, pose_array_from_skeleton, string_from_json
from wigwag.ros.guard import GuardOptions, guard_main
from wigwag.ros.messages import MarkerArray, PoseArray, String
from wigwag.ros.names import resolve_topic
from wigwag.ros.network import (
    MAX_DOMAIN_ID,
    DiscoveryScope,
    check_discovery,
    discovery_scope,
    domain_id_from_env,
)
from wigwag.ros.qos import COMMANDS, LATCHED, SENSOR_DATA, QosProfile
from wigwag.ros.transport import DdsTransport, Publisher, Subscription
from wigwag.shutdown import StopRequest, stop_requested
from wigwag.sources import Source, SourceBase, open_source
from wigwag.spec import FilterSpec, PipelineSpec, TrackerSpec, command_spec, flags_of
from wigwag.types import Command, Frame

__all__ = [
    "AUTOMATON_TOPIC",
    "COMMANDS_TOPIC",
    "EVENTS_TOPIC",
    "GESTURES_TOPIC",
    "KEYPOINTS_TOPIC",
    "MARKERS_TOPIC",
    "NODES",
    "RELIABLE_STREAM",
    "ROBOTS",
    "SKELETONS_TOPIC",
    "STATUS_TOPIC",
    "ControllerOptions",
    "EstimatorOptions",
    "GuardOptions",
    "RecognizerOptions",
    "controller_main",
    "controller_options",
    "estimator_main",
    "estimator_options",
    "guard_main",
    "guard_options",
    "launch_commands",
    "launch_main",
    "node_arguments",
    "node_specs",
    "recognizer_main",
    "recognizer_options",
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

#: The stages, in pipeline order; ``wait_for`` names come from here.
NODES = ("estimator", "recognizer", "controller")

#: ``skeletons`` and ``events`` with ``reliable``: every frame arrives while the reader
#: keeps up within 1000 frames (keep last on both ends, so a deep history is what holds).
RELIABLE_STREAM = QosProfile(depth=1000)

#: ``status`` has no key, so every node's announcements share one instance: a reader
#: keeping only the last would lose one node's "end" to another's a millisecond later.
_STATUS_READER = QosProfile(depth=100, transient_local=True)

#: Longest a node blocks in DDS, so a signal is acted on promptly.
_MAX_WAIT_S = 0.05
#: How long a node that ended waits for the ``wait_for`` nodes downstream to end too,
#: keeping its writers (and their unacknowledged samples) alive meanwhile.
_LINGER_S = 5.0
#: prctl option: the signal a child gets when its parent dies (Linux).
_PR_SET_PDEATHSIG = 1
#: How long ``launch`` gives a child to exit after a signal before killing it.
_CHILD_EXIT_S = 10.0
#: A guard that dies is started again after this delay (ROS 2 launch's ``respawn_delay``),
#: short because the base gets no zero until a guard runs, at most this many times per
#: launch (its ``respawn_max_retries``), so a guard that cannot start ends the launch.
_GUARD_RESPAWN_DELAY_S = 0.2
_GUARD_RESPAWNS = 5


# --- Options ---------------------------------------------------------------------------------


def _common(
    node: str,
    namespace: str,
    domain_id: int | None,
    wait_for: Sequence[str] = (),
    discovery: str | None = None,
    static_peers: Sequence[str] = (),
) -> None:
    check_discovery(node, discovery, static_peers)
    try:
        resolve_topic("x", namespace=namespace)
    except ConfigError as err:
        raise ConfigError(f"{node}: {err}") from None
    if domain_id is not None and (
        isinstance(domain_id, bool) or not isinstance(domain_id, int) or not 0 <= domain_id <= MAX_DOMAIN_ID
    ):
        raise ConfigError(f"{node}: domain_id must be an integer 0..{MAX_DOMAIN_ID}, got {domain_id!r}")
    downstream = NODES[NODES.index(node) + 1 :]
    for name in wait_for:
        if name not in downstream:
            known = ", ".join(downstream) or "none"
            raise ConfigError(f"{node}: cannot wait for {name!r}; the nodes after it are: {known}")


@dataclass(frozen=True)
class EstimatorOptions:
    """What ``wigwag node estimator`` takes.

    ``source``, ``fps`` and ``image_size`` as :func:`~wigwag.sources.open_source` takes
    them; ``estimator`` ``auto`` (as ``wigwag run``), ``pose``, ``hands`` or
    ``passthrough``, with ``hands`` (the recognizer's hand model) choosing MediaPipe Hands
    under ``auto`` and
    ``mirrored`` a selfie-view camera; ``max_frames`` stops early (None: the whole source);
    ``realtime`` paces a recorded source to its own frame times, as a camera would;
    ``frame_id`` the keypoints' header frame; ``markers`` publishes RViz markers;
    ``reliable`` the lossless ``skeletons`` QoS; ``wait_for`` the nodes downstream that
    must be ready before the first frame (``launch``: the recognizer), waiting at most
    ``wait_timeout`` seconds; ``namespace`` and ``domain_id`` (default ``ROS_DOMAIN_ID``)
    where the topics live, and ``discovery`` / ``static_peers`` how far DDS discovery
    reaches (default: ROS 2's variables; see :mod:`wigwag.ros.network`). Invalid values
    raise ConfigError naming the option.
    """

    source: str
    estimator: str = "auto"
    hands: str | None = None
    mirrored: bool = False
    fps: float | None = None
    image_size: tuple[int, int] | None = None
    max_frames: int | None = None
    realtime: bool = False
    frame_id: str = "camera"
    markers: bool = True
    reliable: bool = False
    wait_for: tuple[str, ...] = ()
    wait_timeout: float = 30.0
    namespace: str = "/wigwag"
    domain_id: int | None = None
    discovery: str | None = None
    static_peers: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        _common("estimator", self.namespace, self.domain_id, self.wait_for, self.discovery, self.static_peers)
        if self.estimator != "auto" and self.estimator not in ESTIMATORS:
            raise ConfigError(
                f"estimator: unknown estimator {self.estimator!r} (auto, {', '.join(ESTIMATORS)})"
            )
        positive_option("estimator", "fps", self.fps, optional=True)
        positive_option("estimator", "wait_timeout", self.wait_timeout)
        if self.max_frames is not None and (isinstance(self.max_frames, bool) or self.max_frames < 1):
            raise ConfigError(f"estimator: max_frames must be at least 1, got {self.max_frames!r}")
        if not self.frame_id:
            raise ConfigError("estimator: frame_id must not be empty")


@dataclass(frozen=True)
class RecognizerOptions:
    """What ``wigwag node recognizer`` takes.

    ``gestures`` (an arm gesture set) or ``hands`` (a finger-code table or a trained
    model), ``teleop`` (whose ``filter`` section configures the stability filter) and
    ``mirrored``, and ``dynamic`` / ``labeller`` / ``still_labels`` for dynamic hand
    gestures, as :func:`wigwag.app.build_pipeline` takes them; ``reliable`` for
    lossless ``skeletons`` and ``events``; ``wait_for`` (``controller``) must be ready
    before this node says it is; ``drain``: seconds of silence after the estimator's
    status says it ended before this node ends too (when the in-band marker was lost).
    """

    gestures: str = "marshalling"
    hands: str | None = None
    teleop: str | None = None
    mirrored: bool = False
    reliable: bool = False
    wait_for: tuple[str, ...] = ()
    drain: float = 0.5
    namespace: str = "/wigwag"
    domain_id: int | None = None
    dynamic: str | None = None
    labeller: str | None = None
    still_labels: tuple[str, ...] = ()
    discovery: str | None = None
    static_peers: tuple[str, ...] = ()
    tracker: TrackerSpec = field(default_factory=TrackerSpec)
    filter: FilterSpec = field(default_factory=FilterSpec)

    def __post_init__(self) -> None:
        _common(
            "recognizer", self.namespace, self.domain_id, self.wait_for, self.discovery, self.static_peers
        )
        positive_option("recognizer", "drain", self.drain)


ROBOTS = ("ros2", "sim", "log")


@dataclass(frozen=True)
class ControllerOptions:
    """What ``wigwag node controller`` takes.

    ``gestures``, ``hands``, ``teleop`` (the profile, chosen as ``build_pipeline`` does),
    ``automaton`` (sequence an automaton instead of teleop) and ``world`` (the simulator's
    map); ``robot``: ``ros2`` (Twists on ``robot_namespace``/``cmd_vel_topic``,
    TwistStamped with ``stamped``), ``sim`` or ``log``; ``robot_options``: the back end's
    options file (as ``wigwag run --robot-options``; the topic options above win for
    ros2); ``log``: the ``--log`` JSONL file; ``input_timeout``: seconds without
    ``events`` after which the robot is stopped as if the operator were lost;
    ``wait_robot``: say ready only once the robot's ``cmd_vel`` has a subscriber (the
    guard); ``reliable``, ``drain``, ``namespace``, ``domain_id`` as for the recognizer;
    ``discovery`` and ``static_peers`` as for the estimator (the ros2 robot shares them:
    one scope per domain and process).
    """

    gestures: str = "marshalling"
    hands: str | None = None
    teleop: str | None = None
    automaton: str | None = None
    world: str | None = None
    robot: str = "ros2"
    robot_namespace: str = "/"
    cmd_vel_topic: str = "cmd_vel_in"
    stamped: bool = False
    log: Path | None = None
    robot_options: Path | None = None
    input_timeout: float = 0.5
    wait_robot: bool = False
    reliable: bool = False
    drain: float = 0.5
    namespace: str = "/wigwag"
    domain_id: int | None = None
    discovery: str | None = None
    static_peers: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        _common("controller", self.namespace, self.domain_id, (), self.discovery, self.static_peers)
        if self.robot not in ROBOTS:
            raise ConfigError(f"controller: robot must be one of {', '.join(ROBOTS)}, got {self.robot!r}")
        try:
            resolve_topic(self.cmd_vel_topic, namespace=self.robot_namespace)
        except ConfigError as err:
            raise ConfigError(f"controller: {err}") from None
        if self.world is not None and self.robot != "sim":
            raise ConfigError(f"controller: world is a simulator map; robot {self.robot!r} has none")
        positive_option("controller", "input_timeout", self.input_timeout)
        positive_option("controller", "drain", self.drain)


def estimator_options(spec: PipelineSpec) -> EstimatorOptions:
    """What ``wigwag node estimator`` takes from a pipeline spec."""
    if spec.source.source is None:
        raise ConfigError("estimator: --source is required (or source.source in --config)")
    nodes = spec.nodes
    return EstimatorOptions(
        source=spec.source.source,
        estimator=spec.estimator.estimator,
        hands=spec.recognizer.hands,
        mirrored=spec.estimator.mirrored,
        fps=spec.source.fps,
        image_size=spec.source.image_size,
        max_frames=spec.source.max_frames,
        realtime=spec.source.realtime,
        frame_id=nodes.frame_id,
        markers=nodes.markers,
        reliable=nodes.reliable,
        wait_for=nodes.wait_for,
        wait_timeout=nodes.wait_timeout,
        **_scope_of(spec),
    )


def recognizer_options(spec: PipelineSpec) -> RecognizerOptions:
    """What ``wigwag node recognizer`` takes from a pipeline spec."""
    recognizer = spec.recognizer
    return RecognizerOptions(
        gestures=recognizer.gestures,
        hands=recognizer.hands,
        teleop=spec.controller.teleop,
        mirrored=spec.estimator.mirrored,
        reliable=spec.nodes.reliable,
        wait_for=spec.nodes.wait_for,
        drain=spec.nodes.drain,
        dynamic=recognizer.dynamic,
        labeller=recognizer.labeller,
        still_labels=recognizer.still_labels,
        tracker=spec.tracker,
        filter=spec.filter,
        **_scope_of(spec),
    )


def controller_options(spec: PipelineSpec) -> ControllerOptions:
    """What ``wigwag node controller`` takes from a pipeline spec."""
    robot = spec.robot
    return ControllerOptions(
        gestures=spec.recognizer.gestures,
        hands=spec.recognizer.hands,
        teleop=spec.controller.teleop,
        automaton=spec.controller.automaton,
        world=robot.world,
        robot=robot.robot,
        robot_namespace=robot.robot_namespace,
        cmd_vel_topic=robot.cmd_vel_topic,
        stamped=robot.stamped,
        log=spec.sinks.log,
        robot_options=robot.robot_options,
        input_timeout=spec.controller.input_timeout,
        wait_robot=spec.nodes.wait_robot,
        reliable=spec.nodes.reliable,
        drain=spec.nodes.drain,
        **_scope_of(spec),
    )


def guard_options(spec: PipelineSpec) -> GuardOptions:
    """What ``wigwag node guard`` takes from a pipeline spec."""
    guard, nodes = spec.guard, spec.nodes
    return GuardOptions(
        input=guard.guard_input,
        output=guard.guard_output,
        watchdog=guard.guard_watchdog,
        max_rate=guard.max_rate,
        max_linear=guard.max_linear,
        max_angular=guard.max_angular,
        stamped=spec.robot.stamped,
        namespace=spec.robot.robot_namespace,
        domain_id=nodes.domain_id,
        discovery=nodes.discovery,
        static_peers=nodes.static_peers,
    )


def _scope_of(spec: PipelineSpec) -> dict[str, Any]:
    nodes = spec.nodes
    return {
        "namespace": nodes.namespace,
        "domain_id": nodes.domain_id,
        "discovery": nodes.discovery,
        "static_peers": nodes.static_peers,
    }


# --- Plumbing shared by the nodes ----------------------------------------------------------------


class _Status:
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


def _take(sub: Subscription[String], node: str) -> list[tuple[int, dict[str, Any]]]:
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


def _publish_json(pub: Publisher[String], message: dict[str, Any]) -> None:
    message["sent_ns"] = time.monotonic_ns()
    pub.publish(string_from_json(message))


def _scope(options: EstimatorOptions | RecognizerOptions | ControllerOptions) -> DiscoveryScope:
    return discovery_scope(range=options.discovery, static_peers=options.static_peers)


def _stream_qos(reliable: bool, default: QosProfile) -> QosProfile:
    return RELIABLE_STREAM if reliable else default


def _linger(status: _Status, nodes: Sequence[str], stop: StopRequest) -> None:
    """Keep the writers alive until ``nodes`` announce their end (or a few seconds pass)."""
    deadline = time.monotonic() + _LINGER_S
    while any(status.state_of(n) != "end" for n in nodes) and time.monotonic() < deadline:
        if stop.sleep(0.02):
            return


class _NoFrames(SourceBase):
    """``build_pipeline`` wants a source; the stages a node takes from it never read one."""

    def __init__(self) -> None:
        self.name = "dds"
        self.fps: float | None = None

    def read(self) -> Frame | None:
        return None


def _in_process_stages(
    *,
    gestures: str,
    hands: str | None,
    teleop: str | None,
    mirrored: bool,
    automaton: str | None = None,
    robot: Robot | None = None,
    dynamic: str | None = None,
    labeller: str | None = None,
    still_labels: tuple[str, ...] = (),
    tracker: TrackerSpec | None = None,
    filter: FilterSpec | None = None,
) -> Pipeline:
    """The stages exactly as :func:`wigwag.app.build_pipeline` configures them for ``wigwag
    run``, so a split run cannot drift from the in-process one."""
    spec = PipelineSpec(tracker=tracker or TrackerSpec(), filter=filter or FilterSpec())
    return build_pipeline(
        _NoFrames(),
        spec,
        gestures=gestures,
        hands=hands,
        teleop=teleop,
        robot=robot if robot is not None else LogRobot(),
        estimator="passthrough",
        mirrored=mirrored,
        automaton=automaton,
        dynamic=dynamic,
        labeller=labeller,
        still_labels=still_labels,
    )


# --- Estimator -------------------------------------------------------------------------------


def _estimator_for(options: EstimatorOptions, source: Source) -> Estimator:
    if options.estimator == "hands":
        return create_estimator("hands", mirrored=options.mirrored)
    spec = PipelineSpec.of(estimator=options.estimator, hands=options.hands, mirrored=options.mirrored)
    return estimator_stage(spec, source)


def estimator_main(options: EstimatorOptions) -> int:
    """Publish the source's frames until it ends (then the end marker), ``max_frames`` is
    reached, or a signal (SIGTERM, SIGHUP, SIGINT); returns 0. Returns 1 when DDS fails or
    the ``wait_for`` nodes are not ready in time (logged). A source that cannot be opened or read raises
    its SourceError."""
    with open_source(options.source, fps=options.fps, image_size=options.image_size) as source:
        estimator = _estimator_for(options, source)
        try:
            with (
                stop_requested("estimator") as stop,
                DdsTransport(
                    domain_id=options.domain_id, namespace=options.namespace, discovery=_scope(options)
                ) as dds,
            ):
                return _estimate(options, source, estimator, dds, stop)
        except BackendError as err:
            logger.error("estimator: %s", err)
            return 1
        finally:
            estimator.close()


def _estimate(
    options: EstimatorOptions, source: Source, estimator: Estimator, dds: DdsTransport, stop: StopRequest
) -> int:
    skeletons_pub: Publisher[String] = dds.publisher(
        SKELETONS_TOPIC, String, qos=_stream_qos(options.reliable, SENSOR_DATA)
    )
    keypoints_pub: Publisher[PoseArray] = dds.publisher(KEYPOINTS_TOPIC, PoseArray, qos=SENSOR_DATA)
    markers_pub: Publisher[MarkerArray] | None = (
        dds.publisher(MARKERS_TOPIC, MarkerArray, qos=SENSOR_DATA) if options.markers else None
    )
    status = _Status(dds, "estimator")
    if options.wait_for and not _wait_ready(options, skeletons_pub, status, stop):
        return 0 if stop.requested else 1
    status.announce("ready")
    logger.info("estimator: %s -> %s", source.name, skeletons_pub.topic)
    frames, last_t = 0, 0.0
    started: tuple[float, float] | None = None  # (monotonic, frame t) of the first frame
    while not stop.requested and (options.max_frames is None or frames < options.max_frames):
        frame = source.read()
        if frame is None:
            break
        if options.realtime:
            if started is None:
                started = (time.monotonic(), frame.t)
            if stop.sleep(started[0] + (frame.t - started[1]) - time.monotonic()):
                break
        read_ns = time.monotonic_ns()
        skeletons = estimator.estimate(frame)
        message = frame_message(frame.index, frame.t, skeletons, source=frame.source)
        message["read_ns"] = read_ns
        _publish_json(skeletons_pub, message)
        for skeleton in skeletons:
            keypoints_pub.publish(pose_array_from_skeleton(skeleton, frame.t, frame_id=options.frame_id))
        if markers_pub is not None and skeletons:
            markers_pub.publish(marker_array_from_skeletons(skeletons, frame.t, frame_id=options.frame_id))
        frames, last_t = frames + 1, frame.t
    if stop.requested:
        logger.info("estimator: stopped after %d frames; no end marker", frames)
        return 0
    _publish_json(skeletons_pub, end_message(frames, last_t))
    status.announce("end", frames=frames, t=last_t)
    logger.info("estimator: end of %s after %d frames", source.name, frames)
    _linger(status, options.wait_for, stop)
    return 0


def _wait_ready(
    options: EstimatorOptions, skeletons_pub: Publisher[String], status: _Status, stop: StopRequest
) -> bool:
    deadline = time.monotonic() + options.wait_timeout
    while True:
        missing = [n for n in options.wait_for if status.state_of(n) != "ready"]
        if not missing and skeletons_pub.subscriber_count > 0:
            return True
        if stop.requested:
            return False
        if time.monotonic() >= deadline:
            logger.error(
                "estimator: %s not ready on %s within %g s (are they running, on domain %d, "
                "in namespace %s, with the same --reliable?)",
                " and ".join(missing) or "no subscriber",
                resolve_topic(STATUS_TOPIC, namespace=options.namespace),
                options.wait_timeout,
                domain_id_from_env() if options.domain_id is None else options.domain_id,
                options.namespace,
            )
            return False
        stop.sleep(0.02)


# --- Recognizer ------------------------------------------------------------------------------


def recognizer_main(options: RecognizerOptions) -> int:
    """Recognize every frame of ``skeletons`` into ``gestures`` and ``events`` until the
    end marker (forwarded) or a signal (SIGTERM, SIGHUP, SIGINT); returns 0, or 1 when
    DDS fails (logged). Unknown gesture sets, models or profiles raise ConfigError before anything runs."""
    stages = _in_process_stages(
        gestures=options.gestures, hands=options.hands, teleop=options.teleop, mirrored=options.mirrored,
        dynamic=options.dynamic, labeller=options.labeller, still_labels=options.still_labels,
        tracker=options.tracker, filter=options.filter,
    )  # fmt: skip
    with stop_requested("recognizer") as stop:
        try:
            with DdsTransport(
                domain_id=options.domain_id, namespace=options.namespace, discovery=_scope(options)
            ) as dds:
                _recognize(options, stages, dds, stop)
        except BackendError as err:
            logger.error("recognizer: %s", err)
            return 1
    return 0


def _recognize(options: RecognizerOptions, stages: Pipeline, dds: DdsTransport, stop: StopRequest) -> None:
    stream = _stream_qos(options.reliable, COMMANDS)
    skeletons_sub: Subscription[String] = dds.subscription(
        SKELETONS_TOPIC, String, qos=_stream_qos(options.reliable, SENSOR_DATA)
    )
    gestures_pub: Publisher[String] = dds.publisher(GESTURES_TOPIC, String, qos=stream)
    events_pub: Publisher[String] = dds.publisher(EVENTS_TOPIC, String, qos=stream)
    status = _Status(dds, "recognizer")
    ready = False
    frames, last_t = 0, 0.0
    last_input = time.monotonic()
    end: EndOfStream | None = None
    while not stop.requested and end is None:
        if not ready and _recognizer_ready(options, skeletons_sub, events_pub, status):
            status.announce("ready")
            ready = True
        skeletons_sub.wait(timeout=_MAX_WAIT_S)
        batch = _take(skeletons_sub, "recognizer")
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
            t = message.t
            skeletons = list(message.skeletons)
            operator = stages.tracker.update(skeletons, t)
            gestures = stages.recognizer.recognize(skeletons, operator, t)
            event = stages.stability.update(gestures, t)
            _publish_json(gestures_pub, gestures_message(message.index, t, gestures))
            line = events_message(
                message.index, t, operator=operator is not None, gestures=gestures, event=event
            )
            line["received_ns"] = received_ns
            _publish_json(events_pub, line)
            frames, last_t = frames + 1, t
        if (
            end is None
            and status.state_of("estimator") == "end"
            and time.monotonic() - last_input >= options.drain
        ):
            logger.warning("recognizer: the estimator ended but its end marker never came")
            end = EndOfStream(frames=frames, t=last_t)
    if end is None:
        logger.info("recognizer: stopped after %d frames; no end marker", frames)
        return
    marker = end_message(frames, last_t)
    _publish_json(gestures_pub, dict(marker))
    _publish_json(events_pub, dict(marker))
    status.announce("end", frames=frames, t=last_t)
    logger.info("recognizer: end after %d frames", frames)
    _linger(status, options.wait_for, stop)


def _recognizer_ready(
    options: RecognizerOptions,
    skeletons_sub: Subscription[String],
    events_pub: Publisher[String],
    status: _Status,
) -> bool:
    if skeletons_sub.publisher_count == 0:
        return False
    if not options.wait_for:
        return True
    return events_pub.subscriber_count > 0 and all(status.state_of(n) == "ready" for n in options.wait_for)


# --- Controller ------------------------------------------------------------------------------


def _build_controller_robot(options: ControllerOptions) -> Robot:
    if options.robot == "ros2":
        from wigwag.robots.ros2 import Ros2Robot

        given: dict[str, Any] = {}
        if options.robot_options is not None:
            given = load_robot_options(options.robot_options, "ros2")
        given |= {
            "namespace": options.robot_namespace,
            "cmd_vel_topic": options.cmd_vel_topic,
            "stamped": options.stamped,
            "domain_id": options.domain_id,
            "discovery": options.discovery,
            "static_peers": options.static_peers,
        }
        return Ros2Robot(**given)
    return build_robot(options.robot, world=options.world, options=options.robot_options)


def _log_line(message: EventsMessage, commands: Sequence[Command], report: Any) -> dict[str, Any]:
    """The ``--log`` line :class:`~wigwag.pipeline.Pipeline` writes for this frame."""
    return log_line(
        message.t, message.index, operator=message.operator, gestures=message.gestures,
        event=message.event, commands=commands, automaton=None if report is None else report.as_dict(),
    )  # fmt: skip


class _ControllerRun:
    """One controller node's state: the controller, its robot, the log and the topics."""

    def __init__(
        self,
        options: ControllerOptions,
        controller: Controller,
        robot: Robot,
        dds: DdsTransport,
        log: IO[str] | None,
    ) -> None:
        self.options = options
        self.controller = controller
        self.robot = robot
        self.log = log
        self.events = dds.subscription(EVENTS_TOPIC, String, qos=_stream_qos(options.reliable, COMMANDS))
        self.commands: Publisher[String] = dds.publisher(COMMANDS_TOPIC, String, qos=COMMANDS)
        self.automaton: Publisher[String] | None = (
            dds.publisher(AUTOMATON_TOPIC, String, qos=LATCHED)
            if getattr(controller, "report", None) is not None
            else None
        )
        self.status = _Status(dds, "controller")
        self.t = 0.0  # the latest time given to the controller and the robot
        self.last_report: dict[str, Any] | None = None

    def send(self, commands: Sequence[Command], t: float) -> None:
        started: Callable[[Command, Any], None] | None = getattr(self.controller, "started", None)
        for command in commands:
            task = self.robot.execute(command, t)
            if started is not None:
                started(command, task)  # a sequencer watches the Tasks of long actions

    def step(self, message: EventsMessage, received_ns: int) -> None:
        t = message.t
        self.t = t
        commands = self.controller.step(message.event, t, operator_present=message.operator)
        self.robot.update(t)
        execute_ns = time.monotonic_ns()
        self.send(commands, t)
        report = getattr(self.controller, "report", None)
        self.write(_log_line(message, commands, report))
        self.announce(message.index, t, commands, received_ns=received_ns, execute_ns=execute_ns)
        if report is not None:
            self.publish_report(message.index, t, report.as_dict())

    def stall(self, silence: float) -> None:
        """No ``events`` for ``silence`` seconds: stop as if the operator were lost."""
        t = self.t + silence
        self.t = t
        logger.warning("controller: no events for %.2f s; stopping the robot", silence)
        commands = self.controller.step(None, t, operator_present=False)
        self.robot.update(t)
        self.send(commands, t)
        # The node's own stall line: a frameless log line without stalled_s (there is no
        # frame watchdog here, only the silence of the events topic).
        line = log_line(t, None, operator=False, gestures=(), event=None, commands=commands)
        self.write({**line, "reason": "stall"})
        self.announce(None, t, commands, reason="stall")

    def close(self) -> None:
        """What Pipeline does on its way out: the controller's last commands, then the robot's close."""
        final = self.controller.close()
        try:
            self.send(final, self.t)
        finally:
            self.robot.close(self.t)
        report = getattr(self.controller, "report", None)
        self.write(exit_log_line(self.t, final, None if report is None else str(report.state)))
        try:
            self.announce(None, self.t, final, reason="exit")
        except BackendError as err:
            logger.warning("controller: could not announce the exit on %s: %s", self.commands.topic, err)

    def write(self, line: dict[str, Any]) -> None:
        if self.log is not None:
            self.log.write(log_text(line))
            self.log.flush()

    def announce(self, index: int | None, t: float, commands: Sequence[Command], **fields: Any) -> None:
        if commands or "reason" in fields:
            _publish_json(self.commands, commands_message(index, t, commands, **fields))

    def publish_report(self, index: int | None, t: float | None, report: dict[str, Any]) -> None:
        # "Still in state s" every frame says nothing new; anything else is published.
        if self.automaton is None or report == self.last_report:
            return
        self.last_report = report
        self.automaton.publish(string_from_json({"frame": index, "t": t, **report}))


def controller_main(options: ControllerOptions) -> int:
    """Drive the robot from ``events`` until the end marker or a signal (SIGTERM, SIGHUP,
    SIGINT); the robot is always left stopped (the controller's last commands, then its close: a zero Twist
    for ``ros2``). Returns 0, or 1 when DDS fails (logged). Bad configuration raises
    ConfigError or BackendError before anything moves."""
    robot = _build_controller_robot(options)
    try:
        stages = _in_process_stages(
            gestures=options.gestures,
            hands=options.hands,
            teleop=options.teleop,
            mirrored=False,
            automaton=options.automaton,
            robot=robot,
        )
    except BaseException:
        robot.close(0.0)
        raise
    with ExitStack() as stack:
        stop = stack.enter_context(stop_requested("controller"))
        log: IO[str] | None = None
        try:
            if options.log is not None:
                options.log.parent.mkdir(parents=True, exist_ok=True)
                log = stack.enter_context(options.log.open("w", encoding="utf-8"))
            dds = stack.enter_context(
                DdsTransport(
                    domain_id=options.domain_id, namespace=options.namespace, discovery=_scope(options)
                )
            )
            run = _ControllerRun(options, stages.controller, robot, dds, log)
        except BaseException as err:
            robot.close(0.0)
            if isinstance(err, BackendError):
                logger.error("controller: %s", err)
                return 1
            raise
        try:
            _control(run, stop)
        except BackendError as err:
            logger.error("controller: %s", err)
            return 1
        finally:
            run.close()
    return 0


def _robot_connected(robot: Robot) -> bool:
    check = getattr(robot, "wait_for_connection", None)
    return not callable(check) or bool(check(timeout=0.0, odometry=False))


def _control(run: _ControllerRun, stop: StopRequest) -> None:
    options = run.options
    report = getattr(run.controller, "report", None)
    if report is not None:
        run.publish_report(None, None, report.as_dict())
    ready = False
    last_input: float | None = None  # arrival (monotonic) of the latest events; None: none yet
    watching = False  # input came since the last stall stop
    while not stop.requested:
        if (
            not ready
            and run.events.publisher_count > 0
            and (not options.wait_robot or _robot_connected(run.robot))
        ):
            run.status.announce("ready")
            ready = True
        timeout = _MAX_WAIT_S
        if watching and last_input is not None:
            timeout = min(timeout, max(0.0, last_input + options.input_timeout - time.monotonic()))
        run.events.wait(timeout=timeout)
        for received_ns, data in _take(run.events, "controller"):
            try:
                message = read_events_message(data)
            except ValueError as err:
                logger.warning("controller: skipping events: %s", err)
                continue
            if isinstance(message, EndOfStream):
                logger.info("controller: end of stream after %d frames", message.frames)
                run.status.announce("end", frames=message.frames, t=run.t)
                return
            last_input, watching = time.monotonic(), True
            run.step(message, received_ns)
        now = time.monotonic()
        if watching and last_input is not None and now - last_input >= options.input_timeout:
            run.stall(now - last_input)
            watching = False
        if (
            run.status.state_of("recognizer") == "end"
            and now - (last_input if last_input is not None else 0.0) >= options.drain
        ):
            logger.warning("controller: the recognizer ended but its end marker never came")
            run.status.announce("end", t=run.t)
            return


# --- Launch ----------------------------------------------------------------------------------


_OFF_LAUNCH = "launch: with discovery off no node can find another, so the launched nodes could not talk"


def node_specs(spec: PipelineSpec) -> dict[str, PipelineSpec]:
    """The spec of each node ``wigwag launch`` starts for ``spec``, in start order
    (downstream first): the same pipeline, each node told whom to wait for. A ros2 robot
    gets a guard between the controller (on ``cmd_vel_in``) and the robot's ``cmd_vel``;
    ``sim`` and ``log`` live in the controller. Each node's options are checked here, so
    a mistake is reported before anything starts."""
    ros2 = spec.robot.robot == "ros2"
    nodes: dict[str, PipelineSpec] = {}
    if ros2:
        nodes["guard"] = spec.replace(guard_input="cmd_vel_in", guard_output="cmd_vel")
    nodes["controller"] = spec.replace(cmd_vel_topic="cmd_vel_in", wait_robot=ros2, wait_for=())
    nodes["recognizer"] = spec.replace(wait_for=("controller",), wait_robot=False)
    nodes["estimator"] = spec.replace(wait_for=("recognizer",), wait_robot=False)
    if ros2:
        guard_options(nodes["guard"])
    controller_options(nodes["controller"])
    recognizer_options(nodes["recognizer"])
    estimator_options(nodes["estimator"])
    if spec.nodes.discovery == "off":
        raise ConfigError(_OFF_LAUNCH)
    return nodes


def node_arguments(command: str, spec: PipelineSpec) -> list[str]:
    """The flags that give ``command`` (``node controller``) the fields of ``spec`` that
    differ from the command's defaults; the source and the namespace are always given."""
    defaults = command_spec(command)
    args: list[str] = []
    for flag in flags_of(command):
        section, name = flag.path
        value, default = getattr(getattr(spec, section), name), getattr(getattr(defaults, section), name)
        if value == default and flag.name not in ("--source", "--namespace"):
            continue  # every node must agree on the namespace, so it is spelled out
        if name == "options" and value:
            raise ConfigError(f"{command}: robot options go in a --robot-options file for the nodes")
        if isinstance(value, bool):
            args.append(flag.name if value else "--no-" + flag.name.removeprefix("--"))
        elif name == "image_size" and value is not None:
            args += [flag.name, "{}x{}".format(*value)]
        elif isinstance(value, tuple):
            for item in value:
                args += [flag.name, str(item)]
        elif value is not None:
            args += [flag.name, str(value)]
    return args


def launch_commands(
    spec: PipelineSpec, *, program: Sequence[str] = (sys.executable, "-m", "wigwag.ros.cli_nodes")
) -> dict[str, list[str]]:
    """The command line of each node, in start order (guard, controller, recognizer,
    estimator): ``program`` then the stage and its flags. With ``program=("wigwag",
    "node")`` these are the commands to type by hand."""
    return {
        name: [*program, name, *node_arguments(f"node {name}", node)]
        for name, node in node_specs(spec).items()
    }


def launch_main(spec: PipelineSpec, *, program: Sequence[str] | None = None) -> int:
    """Start the split pipeline's nodes as child processes and wait until the controller
    has finished the stream; then stop the guard (its zero Twist is the last word).

    A guard that exits while the controller runs (killed, crashed) is started again after
    0.2 s, as ROS 2 launch's ``respawn=True``, at most 5 times; each start is logged, and
    the new guard's first word is a zero Twist. SIGTERM, SIGHUP or SIGINT stops every child (each
    stops cleanly; any still running after 10 s is killed) and returns 130. Returns the
    first failing child's exit code (the guard's, once it may not start again), else 0.
    Raises ConfigError when discovery is off, which would leave every node alone."""
    nodes = spec.nodes
    if discovery_scope(range=nodes.discovery, static_peers=nodes.static_peers).range == "off":
        raise ConfigError(_OFF_LAUNCH + " (ROS_AUTOMATIC_DISCOVERY_RANGE=OFF)")
    commands = launch_commands(spec) if program is None else launch_commands(spec, program=program)
    children: dict[str, subprocess.Popen[bytes]] = {}
    code = 0
    with stop_requested("launch") as stop:
        try:
            for name, argv in commands.items():
                children[name] = _start(name, argv)
            code = _supervise(children, commands, stop)
        finally:
            _stop_children(children)
    if stop.requested:
        return 130
    return code


def _terminate_with_parent() -> None:
    """In the child before it runs (Linux): SIGTERM when launch dies, so that even a killed
    launch leaves no node running and the controller still stops its robot."""
    if sys.platform == "linux":
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def _start(name: str, argv: Sequence[str]) -> subprocess.Popen[bytes]:
    logger.info("launch: %s", " ".join(argv))
    return subprocess.Popen(argv, stdin=subprocess.DEVNULL, preexec_fn=_terminate_with_parent)


def _supervise(
    children: dict[str, subprocess.Popen[bytes]], commands: dict[str, list[str]], stop: StopRequest
) -> int:
    controller = children["controller"]
    respawns = 0
    while not stop.requested:
        for name, child in list(children.items()):
            code = child.poll()
            if code is None:
                continue
            if name == "guard" and controller.poll() is None and respawns < _GUARD_RESPAWNS:
                respawns += 1
                logger.error(
                    "launch: the guard exited with code %s; starting it again in %g s (%d of %d)",
                    code,
                    _GUARD_RESPAWN_DELAY_S,
                    respawns,
                    _GUARD_RESPAWNS,
                )
                if stop.sleep(_GUARD_RESPAWN_DELAY_S):
                    return 130
                children[name] = _start(name, commands[name])
            elif code != 0 or name == "guard":
                again = f" after {respawns} restarts" if name == "guard" and respawns else ""
                logger.error("launch: %s exited with code %s%s; stopping the others", name, code, again)
                return code or 1
        if controller.poll() is not None:
            # The stream is over; the estimator and recognizer end by themselves.
            for name in ("estimator", "recognizer"):
                child = children[name]
                try:
                    child.wait(timeout=_LINGER_S)
                except subprocess.TimeoutExpired:
                    logger.warning("launch: %s still running after the controller ended", name)
            return next((c.returncode for c in children.values() if c.returncode not in (None, 0)), 0)
        stop.sleep(0.1)
    return 130


def _stop_children(children: dict[str, subprocess.Popen[bytes]]) -> None:
    # Upstream first and the guard last, so that the guard's zero Twist comes after the
    # controller's.
    for group in (("estimator", "recognizer", "controller"), ("guard",)):
        running = [children[n] for n in group if n in children and children[n].poll() is None]
        for child in running:
            child.send_signal(signal.SIGINT)
        for child in running:
            try:
                child.wait(timeout=_CHILD_EXIT_S)
            except subprocess.TimeoutExpired:
                logger.error("launch: pid %d did not stop within %g s; killing it", child.pid, _CHILD_EXIT_S)
                child.kill()
                child.wait()
