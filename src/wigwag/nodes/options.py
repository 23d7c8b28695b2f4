"""What each node takes (``EstimatorOptions``, ``RecognizerOptions``,
``ControllerOptions``; the guard's ``GuardOptions`` live with it in :mod:`wigwag.ros.guard`),
and how each is read from a pipeline spec (``estimator_options(spec)`` and the others).
Invalid values raise ConfigError naming the node and the option."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from wigwag.config import positive_option
from wigwag.errors import ConfigError
from wigwag.estimators import ESTIMATORS
from wigwag.ros.guard import GuardOptions
from wigwag.ros.names import resolve_topic
from wigwag.ros.network import (
    MAX_DOMAIN_ID,
    check_discovery,
)
from wigwag.spec import FilterSpec, PipelineSpec, TrackerSpec

__all__ = [
    "NODES",
    "ROBOTS",
    "ControllerOptions",
    "EstimatorOptions",
    "RecognizerOptions",
    "check_common",
    "controller_options",
    "estimator_options",
    "guard_options",
    "recognizer_options",
]

#: The stages, in pipeline order; ``wait_for`` names come from here.
NODES = ("estimator", "recognizer", "controller")


def check_common(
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
        check_common(
            "estimator", self.namespace, self.domain_id, self.wait_for, self.discovery, self.static_peers
        )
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
        check_common(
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
        check_common("controller", self.namespace, self.domain_id, (), self.discovery, self.static_peers)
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
