"""The pipeline spec: every option of a wigwag run, declared once, as typed data.

A :class:`PipelineSpec` says what each stage is and how it is set up: the source, the
estimator, the operator tracker, the recognizers, the stability filter, the controller,
the robot, the sinks, and (for the split pipeline) the DDS nodes. It loads from YAML with
errors that name file, line and field (``wigwag run --config pipeline.yaml``, ``wigwag
check pipeline.yaml``); every command-line option of ``run``, ``demo``, ``replay``,
``launch``, each ``node`` and ``macro run`` is an override of one of its fields (see
:data:`COMMANDS` and :func:`flags_of`), so a new option is one field here. ``--print-config``
shows the spec a command line amounts to, and a recorded bag stores its spec.

A spec is data: building it opens nothing and loads no model; :mod:`wigwag.app` builds the
stages from it.
"""

from __future__ import annotations

import difflib
import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path, PurePath
from typing import Annotated, Any

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    field_validator,
    model_validator,
)

from wigwag.config import load_model
from wigwag.errors import ConfigError
from wigwag.filter import MAX_WINDOW

__all__ = [
    "COMMANDS",
    "ControllerSpec",
    "EstimatorSpec",
    "FilterSpec",
    "Flag",
    "GuardSpec",
    "NodesSpec",
    "PipelineSpec",
    "RecognizerSpec",
    "RobotSpec",
    "SinksSpec",
    "SourceSpec",
    "TrackerSpec",
    "apply_flags",
    "command_spec",
    "flags_of",
    "load_spec",
    "replay_spec",
    "spec_yaml",
]

_Seconds = Annotated[float, Field(gt=0, allow_inf_nan=False)]


def _field(default: Any, help: str, **extra: Any) -> Any:
    """A spec field: its default, the help text its flag shows, and ``flags`` (a flag name
    per command where it is not ``--<field-name>``)."""
    return Field(default, description=help, json_schema_extra=extra or None)


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    @model_validator(mode="before")
    @classmethod
    def _paths_as_text(cls, data: Any) -> Any:
        # Names and paths alike are text in a spec: a caller may pass a Path for either.
        if isinstance(data, dict):
            return {key: str(value) if isinstance(value, PurePath) else value for key, value in data.items()}
        return data


class SourceSpec(_Section):
    """Where frames come from."""

    source: str | None = _field(
        None, "Camera index (0), video file, image folder, GIF, OpenPose JSON folder or bag."
    )
    fps: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = _field(
        None, "Frame rate for image and JSON folders."
    )
    image_size: tuple[Annotated[int, Field(ge=1)], Annotated[int, Field(ge=1)]] | None = _field(
        None, "WIDTHxHEIGHT: the frames OpenPose saw; resizes images."
    )
    max_frames: Annotated[int, Field(ge=1)] | None = _field(None, "Stop after this many frames.")
    realtime: bool = _field(False, "Play a file at its own speed, as a camera would.")

    @field_validator("image_size", mode="before")
    @classmethod
    def _image_size_text(cls, value: Any) -> Any:
        # "1280x720" on the command line and in YAML; [1280, 720] in YAML too.
        if isinstance(value, str):
            try:
                width, height = (int(part) for part in value.lower().split("x"))
            except ValueError:
                raise ValueError(f"must look like 1280x720, got {value!r}") from None
            return (width, height)
        return value


class EstimatorSpec(_Section):
    """What finds the keypoints in a frame."""

    estimator: str = _field("auto", "auto, pose, hands or passthrough.")
    mirrored: bool = _field(False, "The camera image is flipped like a selfie view.")
    max_hands: Annotated[int, Field(ge=1, le=4)] | None = _field(
        None, "Hands MediaPipe Hands looks for (default 1, the operator's; 2 costs palm detection per frame)."
    )
    min_detection_confidence: Annotated[float, Field(ge=0, le=1)] | None = _field(
        None,
        "MediaPipe's detection threshold for a new hand or person (higher: fewer, surer, faster; "
        "default 0.5, MediaPipe's).",
    )

    @field_validator("estimator")
    @classmethod
    def _known_estimator(cls, value: str) -> str:
        from wigwag.estimators import ESTIMATORS

        if value != "auto" and value not in ESTIMATORS:
            raise ValueError(f"{ESTIMATORS.unknown(value)} (or auto)")
        return value


class TrackerSpec(_Section):
    """Who the operator is among the people seen."""

    operator_policy: str = _field("largest", "Which person is the operator: largest or central.")
    min_joint_score: Annotated[float, Field(ge=0, le=1)] = _field(
        0.3, "Joints scored lower than this count as missing."
    )
    lost_after: _Seconds = _field(0.5, "Seconds without the operator before the track is lost.")

    @field_validator("operator_policy")
    @classmethod
    def _known_policy(cls, value: str) -> str:
        from wigwag.tracking import POLICIES

        if value not in POLICIES:
            raise ValueError(f"unknown operator policy {value!r}; known: {', '.join(POLICIES)}")
        return value


class RecognizerSpec(_Section):
    """What gestures are recognized, and with what."""

    gestures: str = _field(
        "marshalling", "Arm gestures: a shipped set or model by name (marshalling, traffic), YAML or .npz."
    )
    hands: str | None = _field(
        None,
        "Hand gestures instead: a shipped model or code table by name (canned, finger_bits), YAML or .npz.",
    )
    dynamic: str | None = _field(
        None, "With --hands: a spotting detector for dynamic gestures, shipped (fingertip_paths) or a .npz."
    )
    labeller: str | None = _field(None, "With --dynamic: a model naming whole performances (.npz).")
    still_labels: tuple[str, ...] = _field(
        (),
        "With --dynamic: the detector's no-motion classes (Stop); repeatable or comma-separated.",
        flags={"*": "--still-label"},
    )

    @field_validator("still_labels", mode="before")
    @classmethod
    def _comma_separated(cls, value: Any) -> Any:
        if isinstance(value, str):
            value = [value]
        if isinstance(value, list | tuple):
            return tuple(part.strip() for item in value for part in str(item).split(",") if part.strip())
        return value


class FilterSpec(_Section):
    """Overrides of the teleop profile's stability filter (unset: the profile's own)."""

    k: Annotated[int, Field(ge=1)] | None = _field(
        None, "Frames out of the last n that must agree.", flags={"*": "--filter-k"}
    )
    n: Annotated[int, Field(ge=1, le=MAX_WINDOW)] | None = _field(
        None, "Length of the voting window in frames.", flags={"*": "--filter-n"}
    )
    min_hold: Annotated[float, Field(ge=0, allow_inf_nan=False)] | None = _field(
        None, "Seconds a gesture must hold before it fires."
    )
    min_score: Annotated[float, Field(ge=0, le=1)] | None = _field(
        None, "Answers scored lower count as nothing."
    )

    def overrides(self) -> dict[str, Any]:
        """The filter options this spec sets, as FilterConfig keys."""
        return {name: value for name, value in self if value is not None}


class ControllerSpec(_Section):
    """What turns gestures into robot commands."""

    teleop: str | None = _field(None, "Teleop profile: name or path (default: the gesture set's own).")
    automaton: str | None = _field(
        None, "Drive a gesture-sequence automaton instead of teleop: name (warehouse) or file."
    )
    watchdog: Annotated[float, Field(ge=0, allow_inf_nan=False)] | None = _field(
        None,
        "Stop the robot after this many seconds without a frame (0: off; default: the deadman "
        "timeout for live sources and ROS 2 robots).",
    )
    input_timeout: _Seconds = _field(0.5, "Seconds without events before the robot is stopped (nodes).")
    stop_gesture: bool = _field(
        True,
        "Refuse to start unless a gesture of the recognizer stops the robot (teleop: one the "
        "profile maps to stop; an automaton: its stop or cancel symbol).",
    )


class RobotSpec(_Section):
    """The robot back end and its options."""

    robot: str = _field("sim", "Robot back end: sim, log or ros2.")
    world: str | None = _field(None, "Simulator map: name (warehouse) or YAML.")
    robot_options: Path | None = _field(
        None, "YAML of the robot's options (ros2: namespace, topics, waypoints, ...)."
    )
    options: dict[str, Any] = _field({}, "The robot's options inline (as in --robot-options' file).")
    robot_namespace: str = _field(
        "/", "ROS namespace of the robot's topics (nodes).", flags={"node guard": "--namespace"}
    )
    cmd_vel_topic: str = _field(
        "cmd_vel_in", "Where the node's ros2 robot sends Twists (a guard relays them)."
    )
    stamped: bool = _field(False, "TwistStamped instead of Twist.")
    robot_guard: bool = _field(
        True,
        "ros2: send the Twists through a guard process that stops the robot if this run dies.",
        flags={"*": "--guard"},
    )

    @field_validator("robot")
    @classmethod
    def _known_robot(cls, value: str) -> str:
        from wigwag.robots.base import ROBOTS

        if value not in ROBOTS:
            raise ValueError(str(ROBOTS.unknown(value)))
        return value

    @field_validator("robot_namespace")
    @classmethod
    def _valid_robot_namespace(cls, value: str) -> str:
        _check_ros_name("x", namespace=value)
        return value

    @field_validator("cmd_vel_topic")
    @classmethod
    def _valid_cmd_vel_topic(cls, value: str) -> str:
        # Whether a name is valid does not depend on the (separately checked) namespace.
        _check_ros_name(value)
        return value


class SinksSpec(_Section):
    """Where a run's results go."""

    show: bool = _field(False, "Show the annotated frames in a window (q quits).")
    save: Path | None = _field(None, "Write the annotated video here (.mp4, H.264).")
    log: Path | None = _field(None, "Write one JSON line per frame here.")
    trajectory: Path | None = _field(None, "Write the robot's trajectory as PNG here (sim).")
    record: Path | None = _field(
        None, "Record the session as a ROS 2 bag: NAME.mcap is one MCAP file, another name a bag folder."
    )
    record_images: bool = _field(False, "Also record the frames (CompressedImage, JPEG).")
    foxglove: bool = _field(False, "Serve a live view to Foxglove over a WebSocket.")
    foxglove_host: str = _field("127.0.0.1", "Address the Foxglove view listens on (0.0.0.0: all).")
    foxglove_port: Annotated[int, Field(ge=0, le=65535)] = _field(
        8765, "Port of the Foxglove view (0: any free port)."
    )


class GuardSpec(_Section):
    """The guard node between the controller and a ROS 2 robot's cmd_vel."""

    guard_input: str = _field("cmd_vel_in", "Topic the commands come in on.", flags={"*": "--input"})
    guard_output: str = _field("cmd_vel", "The robot's cmd_vel.", flags={"*": "--output"})
    guard_watchdog: _Seconds = _field(
        0.5, "Seconds of silent input before one zero Twist.", flags={"*": "--watchdog"}
    )
    max_rate: _Seconds | None = _field(None, "At most this many Twists per second.")
    max_linear: _Seconds | None = _field(None, "Clamp linear components (m/s).")
    max_angular: _Seconds | None = _field(None, "Clamp angular components (rad/s).")


class NodesSpec(_Section):
    """How the split pipeline's nodes meet over DDS."""

    namespace: str = _field("/wigwag", "ROS namespace of the pipeline's topics.")
    domain_id: int | None = _field(None, "DDS domain (default: ROS_DOMAIN_ID, else 0).")
    reliable: bool = _field(False, "Lossless skeletons and events (reliable, keep last 1000); both ends.")
    discovery: str | None = _field(
        None,
        "DDS discovery: localhost, subnet, off or system_default (default: "
        "ROS_AUTOMATIC_DISCOVERY_RANGE; ROS_LOCALHOST_ONLY=1 overrides).",
    )
    static_peers: tuple[str, ...] = _field(
        (), "Also discover nodes at this address (default: ROS_STATIC_PEERS); repeatable."
    )
    frame_id: str = _field("camera", "Header frame of the keypoints and markers.")
    markers: bool = _field(True, "Publish RViz markers on keypoints_markers.")
    drain: _Seconds = _field(0.5, "Seconds of silence after the node upstream ended before ending.")
    wait_for: tuple[str, ...] = _field((), "Wait until this node downstream is ready; repeatable.")
    wait_timeout: _Seconds = _field(30.0, "Seconds to wait for --wait-for nodes.")
    wait_robot: bool = _field(False, "Say ready only once the robot's cmd_vel has a subscriber.")

    @field_validator("namespace")
    @classmethod
    def _valid_namespace(cls, value: str) -> str:
        _check_ros_name("x", namespace=value)
        return value

    @field_validator("domain_id")
    @classmethod
    def _domain_in_range(cls, value: int | None) -> int | None:
        if value is None:
            return value
        # Imported only for a given domain: ros.network's XML helpers load urllib, http
        # and ssl, a few hundredths of a second of every run.
        from wigwag.ros.network import MAX_DOMAIN_ID

        if not 0 <= value <= MAX_DOMAIN_ID:
            raise ValueError(f"must be an integer 0..{MAX_DOMAIN_ID}, got {value!r}")
        return value

    @field_validator("discovery", mode="before")
    @classmethod
    def _known_discovery(cls, value: Any) -> Any:
        # Before the type check, so that YAML's bare off (read as false) gets its hint.
        _check_discovery(value, ())
        return value

    @field_validator("static_peers")
    @classmethod
    def _valid_static_peers(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        _check_discovery(None, value)
        return value

    @field_validator("frame_id")
    @classmethod
    def _frame_id_given(cls, value: str) -> str:
        if not value:
            raise ValueError("must not be empty")
        return value


def _check_ros_name(name: str, *, namespace: str = "/") -> None:
    """ValueError (what a pydantic validator raises) unless ``name`` in ``namespace`` is a
    valid ROS topic name; imported here so that loading a spec needs no ROS module."""
    from wigwag.ros.names import resolve_topic

    try:
        resolve_topic(name, namespace=namespace)
    except ConfigError as err:
        raise ValueError(str(err)) from None


def _check_discovery(range: Any, static_peers: Any) -> None:
    """ValueError unless ``range`` and ``static_peers`` are what
    :func:`wigwag.ros.network.check_discovery` accepts."""
    if range is None and isinstance(static_peers, tuple | list) and not static_peers:
        # Nothing to check (every run's defaults): ros.network need not be imported.
        return
    from wigwag.ros.network import check_discovery

    try:
        check_discovery("nodes", range, static_peers)
    except ConfigError as err:
        raise ValueError(str(err).removeprefix("nodes: ")) from None


class PipelineSpec(BaseModel):
    """A whole pipeline: what ``wigwag run --config`` reads and ``--print-config`` shows."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    source: SourceSpec = SourceSpec()
    estimator: EstimatorSpec = EstimatorSpec()
    tracker: TrackerSpec = TrackerSpec()
    recognizer: RecognizerSpec = RecognizerSpec()
    filter: FilterSpec = FilterSpec()
    controller: ControllerSpec = ControllerSpec()
    robot: RobotSpec = RobotSpec()
    sinks: SinksSpec = SinksSpec()
    guard: GuardSpec = GuardSpec()
    nodes: NodesSpec = NodesSpec()
    _origin: Path | None = PrivateAttr(default=None)

    @property
    def origin(self) -> Path | None:
        """The file this spec was read from (:func:`load_spec`), if any."""
        return self._origin

    @classmethod
    def of(cls, **fields: Any) -> PipelineSpec:
        """A spec from field names alone (``PipelineSpec.of(gestures="x", robot="log")``):
        each name is unique across the sections."""
        return _with_values(cls(), {_path_of(name): value for name, value in fields.items()})

    def replace(self, **fields: Any) -> PipelineSpec:
        """This spec with some fields (by name, as :meth:`of`) changed, validated again."""
        return _with_values(self, {_path_of(name): value for name, value in fields.items()})


@dataclass(frozen=True)
class CommandOptions:
    """The spec sections and single fields a command takes as flags, less ``without``;
    ``defaults``: fields (by name) it starts from other than the spec's."""

    sections: tuple[str, ...]
    fields: tuple[str, ...] = ()
    without: tuple[str, ...] = ()
    defaults: Mapping[str, Any] | None = None

    def field_paths(self) -> list[tuple[str, str]]:
        paths = [
            (section, name) for section in self.sections for name in _section_model(section).model_fields
        ]
        paths += [_path_of(name) for name in self.fields]
        return [path for path in paths if path[1] not in self.without]


#: The spec sections (and fields) each command takes, with the defaults it starts from
#: where they differ from the spec's own. A field a command takes is one of its flags.
_NODE_WIRING = ("namespace", "domain_id", "discovery", "static_peers")
_LIVE_VIEW = ("foxglove", "foxglove_host", "foxglove_port")
COMMANDS: dict[str, CommandOptions] = {
    "run": CommandOptions(
        ("source", "estimator", "tracker", "recognizer", "filter", "controller", "robot", "sinks"),
        without=("input_timeout", "options", "robot_namespace", "cmd_vel_topic", "stamped"),
    ),
    "replay": CommandOptions(
        ("tracker", "recognizer", "filter", "controller", "robot"),
        fields=("log",),
        without=("input_timeout", "options", "robot_namespace", "cmd_vel_topic", "stamped", "robot_guard"),
        defaults={"robot": "log"},
    ),
    "demo": CommandOptions((), fields=("robot", "robot_options", "robot_guard")),
    "macro run": CommandOptions(
        (),
        fields=("automaton", "robot", "robot_options", "world", "trajectory"),
        defaults={"automaton": "warehouse", "world": "warehouse"},
    ),
    "launch": CommandOptions(
        ("source", "estimator", "tracker", "recognizer", "filter"),
        fields=(
            "teleop",
            "automaton",
            "input_timeout",
            "stop_gesture",
            "robot",
            "world",
            "robot_options",
            "robot_namespace",
            "stamped",
            "guard_watchdog",
            "max_rate",
            "max_linear",
            "max_angular",
            "log",
            "reliable",
            *_NODE_WIRING,
        ),
        defaults={"robot": "ros2"},
    ),
    "node estimator": CommandOptions(
        ("source", "estimator"),
        fields=("hands", "reliable", "frame_id", "markers", "wait_for", "wait_timeout", *_NODE_WIRING),
    ),
    "node recognizer": CommandOptions(
        ("tracker", "recognizer", "filter"),
        fields=("mirrored", "teleop", "reliable", "wait_for", "drain", *_LIVE_VIEW, *_NODE_WIRING),
    ),
    "node controller": CommandOptions(
        ("controller",),
        fields=(
            "gestures",
            "hands",
            "robot",
            "world",
            "robot_options",
            "robot_namespace",
            "cmd_vel_topic",
            "stamped",
            "log",
            "wait_robot",
            "reliable",
            "drain",
            *_LIVE_VIEW,
            *_NODE_WIRING,
        ),
        without=("watchdog",),
        defaults={"robot": "ros2"},
    ),
    "node guard": CommandOptions(
        ("guard",),
        fields=("stamped", "robot_namespace", "domain_id", "discovery", "static_peers"),
    ),
}


@dataclass(frozen=True)
class Flag:
    """One command-line option: its name (``--fps``), the spec field it sets, the field's
    type and help."""

    name: str
    path: tuple[str, str]
    annotation: Any
    help: str
    default: Any


def flags_of(command: str) -> list[Flag]:
    """The flags ``command`` takes, one per spec field it uses, in spec order."""
    flags: list[Flag] = []
    base = command_spec(command)
    for section, name in COMMANDS[command].field_paths():
        info = _section_model(section).model_fields[name]
        extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
        names = extra.get("flags") or {}
        assert isinstance(names, dict)
        flag = names.get(command) or names.get("*") or "--" + name.replace("_", "-")
        default = getattr(getattr(base, section), name)
        flags.append(Flag(str(flag), (section, name), info.annotation, info.description or "", default))
    seen = [f.name for f in flags]
    duplicated = {name for name in seen if seen.count(name) > 1}
    assert not duplicated, f"{command}: flags declared twice: {duplicated}"
    return flags


def command_spec(command: str, config: PipelineSpec | None = None) -> PipelineSpec:
    """The spec ``command`` starts from: ``config`` (a ``--config`` file), else the
    spec's defaults with the command's own."""
    if config is not None:
        return config
    defaults = COMMANDS[command].defaults or {}
    return PipelineSpec.of(**defaults) if defaults else PipelineSpec()


def apply_flags(spec: PipelineSpec, command: str, given: Mapping[str, Any]) -> PipelineSpec:
    """``spec`` with the flags the user gave (``given``: parameter name → value, None for a
    flag not given) written into their fields. A ConfigError names the flag."""
    flags = {_parameter(flag): flag for flag in flags_of(command)}
    values = {flags[name].path: value for name, value in given.items() if value is not None and name in flags}
    try:
        return _with_values(spec, values)
    except ConfigError as err:
        by_path = {flag.path: flag.name for flag in flags.values()}
        raise ConfigError(_flag_message(str(err), by_path)) from None


def replay_spec(recorded: Mapping[str, Any], *, where: str) -> PipelineSpec:
    """The spec ``replay`` runs for a session recorded with spec ``recorded`` (its JSON):
    the same recognizers, filter, tracker and controller; no sinks; and the recorded robot
    only when it is simulated (the simulator, the log robot), else the log robot, so a
    replay never drives a real robot unless ``--robot`` says so. A recorded spec this
    wigwag cannot read is a ConfigError naming ``where`` (the bag)."""
    try:
        spec = PipelineSpec.model_validate(dict(recorded))
    except ValidationError as err:
        raise ConfigError(
            f"{where}: the recorded pipeline spec is not one this wigwag reads: {err}"
        ) from None
    from wigwag.robots.kinds import robot_capabilities

    robot = spec.robot if robot_capabilities(spec.robot.robot).simulated else command_spec("replay").robot
    return spec.model_copy(update={"source": SourceSpec(), "sinks": SinksSpec(), "robot": robot})


def load_spec(path: Path) -> PipelineSpec:
    """A pipeline spec from YAML or JSON; ConfigError names file, line and field. The spec
    remembers the file (:attr:`PipelineSpec.origin`), so that what its names refuse later
    (a gesture set that does not exist) is said with the file too."""
    spec = load_model(PipelineSpec, path)
    spec._origin = path
    return spec


def spec_yaml(spec: PipelineSpec) -> str:
    """The spec as the YAML ``--config`` reads: every field, defaults included."""
    data = json.loads(spec.model_dump_json())
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


def _parameter(flag: Flag) -> str:
    """The Python parameter name of a flag (``--still-label`` → ``still_label``)."""
    return flag.name.removeprefix("--").replace("-", "_")


def _section_model(section: str) -> type[BaseModel]:
    annotation = PipelineSpec.model_fields[section].annotation
    assert isinstance(annotation, type) and issubclass(annotation, BaseModel)
    return annotation


def _all_paths() -> Iterator[tuple[str, str]]:
    for section in PipelineSpec.model_fields:
        for name in _section_model(section).model_fields:
            yield section, name


_PATHS: dict[str, tuple[str, str]] = {name: (section, name) for section, name in _all_paths()}
assert len(_PATHS) == sum(1 for _ in _all_paths()), "spec field names must be unique across sections"


def _path_of(name: str) -> tuple[str, str]:
    try:
        return _PATHS[name]
    except KeyError:
        close = difflib.get_close_matches(name, list(_PATHS), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ConfigError(f"no pipeline option {name!r}{hint}") from None


def _with_values(spec: PipelineSpec, values: Mapping[tuple[str, str], Any]) -> PipelineSpec:
    data = spec.model_dump()
    for (section, name), value in values.items():
        data[section][name] = value
    try:
        changed = PipelineSpec.model_validate(data)
        changed._origin = spec.origin
        return changed
    except ValidationError as err:
        problems = []
        for problem in err.errors():
            loc = ".".join(str(part) for part in problem["loc"][:2])
            problems.append(f"{loc}: {problem['msg'].removeprefix('Value error, ')}")
        raise ConfigError("; ".join(problems)) from None


def _flag_message(message: str, flags: Mapping[tuple[str, str], str]) -> str:
    for (section, name), flag in flags.items():
        message = message.replace(f"{section}.{name}:", f"{flag}:")
    return message
