"""Builds pipelines from the names and paths a user gives: the glue behind the CLI."""

from __future__ import annotations

import contextlib
import difflib
import json
import logging
from collections.abc import Callable, Collection, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import cv2
import numpy as np
from pydantic import BaseModel, Field, ValidationError

from wigwag import jit
from wigwag.config import (
    given_options,
    load_document,
    load_options,
    options_model,
    resolve_config,
    shipped_configs,
)
from wigwag.control.macros import MacroRecorder, validate_macro_file
from wigwag.control.teleop import TeleopController, TeleopProfile
from wigwag.errors import ConfigError, WigwagError
from wigwag.estimators import Estimator, create_estimator
from wigwag.filter import FilterConfig, StabilityFilter
from wigwag.modelfile import MODEL_FORMATS, ModelFormat, model_format
from wigwag.models import is_model, resolve_model
from wigwag.pipeline import FrameSink, Pipeline, StageTap
from wigwag.recognizers import AngleTemplates, ArmPoseRecognizer, GestureSetFile
from wigwag.recognizers.arm_classifier import ArmPoseClassifier
from wigwag.recognizers.base import Recognizer
from wigwag.recognizers.finger_code import FingerCodeFile
from wigwag.recognizers.hands import HandGestureRecognizer
from wigwag.registry import Registry
from wigwag.robots import LogRobot, Robot, create_robot, robot_names
from wigwag.robots.base import MAX_COORDINATE, ROBOTS, CarriesOut, HasMinimap, Realtime
from wigwag.sources import Source
from wigwag.spec import PipelineSpec, RobotSpec, load_spec
from wigwag.stages import Actuation, Perception
from wigwag.tracking import OperatorTracker
from wigwag.types import command_as_dict
from wigwag.viz import contact_sheet

if TYPE_CHECKING:
    from wigwag.control.automaton import Machine
    from wigwag.control.sequencer import Sequencer
    from wigwag.ros.foxglove import FoxgloveView
    from wigwag.ros.guard_process import GuardProcess

__all__ = [
    "CONFIG_KINDS",
    "ROBOT_OPTIONS",
    "ConfigKind",
    "RunRefusedError",
    "RunnableStages",
    "actuation_from_spec",
    "arm_recognizer",
    "automaton_complexity",
    "automaton_controller",
    "build_pipeline",
    "build_robot",
    "build_robot_from_spec",
    "check_file",
    "check_macro_file",
    "check_robot_carries_out",
    "check_robot_options_file",
    "estimator_stage",
    "event_contact_sheet",
    "foxglove_view",
    "gesture_vocabulary",
    "guard_beside",
    "guard_options",
    "load_gestures",
    "load_robot_options",
    "load_teleop",
    "max_hands",
    "perception_from_spec",
    "resolve_robot_options",
    "robot_options_model",
    "robot_options_schema",
    "robots_for_options",
    "run_macro",
    "run_needs",
    "runnable_stages",
    "shipped_named",
    "teleop_choice",
    "teleop_stages",
    "unmapped_gestures",
]

logger = logging.getLogger(__name__)


def load_gestures(name_or_path: str | Path) -> AngleTemplates:
    """A shipped gesture set by name (``marshalling``) or a gesture YAML by path."""
    return AngleTemplates.load(resolve_config("gestures", name_or_path))


def teleop_choice(name_or_path: str | Path | None, *, gestures: str | Path) -> str | Path:
    """The teleop profile :func:`load_teleop` loads: the one given, else the one shipped
    under the gesture set's (or model's) name, else ``default``."""
    if name_or_path is not None:
        return name_or_path
    name = Path(str(gestures)).stem if str(gestures).endswith(".npz") else str(gestures)
    return name if name in shipped_configs("teleop") else "default"


def load_teleop(name_or_path: str | Path | None, *, gestures: str | Path) -> TeleopProfile:
    """The teleop profile given, else the one shipped under the gesture set's name, else ``default``."""
    chosen = teleop_choice(name_or_path, gestures=gestures)
    if name_or_path is None:
        logger.info("teleop profile: %s", chosen)
    return TeleopProfile.load(resolve_config("teleop", chosen))


def arm_recognizer(gestures: str | Path) -> ArmPoseRecognizer:
    """The arm-gesture stage ``wigwag run`` builds from a gesture set (name or path) or a
    trained arm classifier (``.npz``)."""
    if is_model(gestures):
        path = resolve_model(gestures)
        if model_format(path) != ArmPoseClassifier.FORMAT:
            raise ConfigError(f"{gestures}: not an arm pose model (wigwag train body poses --out model.npz)")
        return ArmPoseRecognizer(ArmPoseClassifier.load(path))
    return ArmPoseRecognizer(load_gestures(gestures))


def teleop_stages(
    profile: TeleopProfile, *, filter_overrides: dict[str, Any] | None = None
) -> tuple[StabilityFilter, TeleopController]:
    """The filter and teleop controller ``wigwag run`` builds from a profile, with some of
    the profile's filter options replaced (a spec's ``filter`` section)."""
    config = profile.filter
    if filter_overrides:
        try:
            config = FilterConfig.model_validate(config.model_dump() | filter_overrides)
        except ValidationError as err:
            reasons = "; ".join(problem["msg"].removeprefix("Value error, ") for problem in err.errors())
            raise ConfigError(f"filter: {reasons}") from None
    return StabilityFilter(config), TeleopController(profile)


def automaton_controller(
    automaton: str | Path,
    *,
    vocabulary: Sequence[str] | None = None,
    recorder: MacroRecorder | None = None,
) -> Sequencer:
    """The automaton stage ``wigwag run --automaton`` builds (name or path); with a
    ``recorder`` the automaton is a dry run, as ``wigwag macro record`` needs."""
    from wigwag.control.automaton import Automaton, load_automaton
    from wigwag.control.sequencer import Sequencer

    machine = load_automaton(automaton, vocabulary=vocabulary)
    return Sequencer(Automaton(machine, dry_run=recorder is not None), recorder=recorder)


def build_pipeline(
    source: Source,
    spec: PipelineSpec | None = None,
    *,
    sinks: Sequence[FrameSink] = (),
    taps: Sequence[StageTap] = (),
    banner: str | None = None,
    recorder: MacroRecorder | None = None,
    robot: str | Robot | None = None,
    **fields: Any,
) -> Pipeline:
    """The pipeline over ``source`` that ``spec`` describes (see :mod:`wigwag.spec`), every
    stage built from its names and paths.

    ``fields`` change single spec fields by name (``build_pipeline(frames, gestures="x",
    log=path)``); ``robot`` is a field too, or a ready robot back end. Not part of a spec
    are the things a caller makes: ``sinks`` for the annotated frames, ``taps`` that see
    every stage's output (a bag recorder), the overlay's ``banner``, and ``recorder``,
    which collects the accepted symbols on a dry-run automaton (nothing waits for the
    robot), for ``wigwag macro record``.

    Arm gestures by default; with ``hands`` every hand is classified instead, through
    MediaPipe Hands; ``dynamic`` adds dynamic hand gestures, which take priority over the
    static ones. With ``automaton`` the gestures drive a gesture-sequence automaton instead
    of teleop (its onsets are symbols; the teleop profile still gives the filter). The
    frame watchdog (``controller.watchdog``, wall seconds without a frame before the robot
    is sent a stop; 0: off) defaults to the teleop profile's deadman timeout when the source
    is live or the robot moves in real time (a ROS 2 robot), and to none for a recording
    played into the simulator, whose clock is the recording's.
    """
    backend = robot if robot is not None and not isinstance(robot, str) else None
    if isinstance(robot, str):
        fields["robot"] = robot
    spec = (spec or PipelineSpec()).replace(**fields) if fields else (spec or PipelineSpec())
    stages = runnable_stages(spec, robot=backend, recorder=recorder, describe=bool(sinks))
    controller, robot_backend = stages.controller, stages.robot
    minimap = _minimap(robot_backend, controller)
    # Compile now, not on the first frames; teleop never plans a path, an automaton may.
    jit.warm_up(stages.recognizer, None if isinstance(controller, TeleopController) else robot_backend)
    watchdog: float | None
    if spec.controller.watchdog is None:
        realtime = source.live or (isinstance(robot_backend, Realtime) and robot_backend.realtime)
        watchdog = stages.profile.deadman_timeout if realtime else None
    else:
        watchdog = spec.controller.watchdog or None
    return Pipeline(
        source=source,
        estimator=estimator_stage(spec, source),
        tracker=_tracker_stage(spec),
        recognizer=stages.recognizer,
        stability=stages.stability,
        controller=controller,
        robot=robot_backend,
        sinks=sinks,
        log_path=spec.sinks.log,
        banner=banner,
        minimap=minimap,
        taps=taps,
        watchdog=watchdog,
    )


class RunRefusedError(ConfigError):
    """Files that are valid each, but with which ``wigwag run`` refuses to start: no gesture
    of the recognizer stops the robot, or the robot cannot carry out the automaton's actions.
    The message says what to change; ``need`` names what is missing, in a few words ("a
    gesture mapped to stop")."""

    def __init__(self, message: str, *, need: str) -> None:
        super().__init__(message)
        self.need = need

    def reworded(self, message: str) -> RunRefusedError:
        """The same refusal with another message (one that names the file, say)."""
        return RunRefusedError(message, need=self.need)


@dataclass(frozen=True)
class RunnableStages:
    """The stages ``wigwag run`` builds from a spec before the first frame (see
    :func:`runnable_stages`): the recognizer and the gestures it can answer, the teleop
    profile, the stability filter, the controller and the robot back end."""

    recognizer: Recognizer
    classes: list[str]
    profile: TeleopProfile
    stability: StabilityFilter
    controller: TeleopController | Sequencer
    robot: Robot


def runnable_stages(
    spec: PipelineSpec,
    *,
    robot: Robot | None = None,
    recorder: MacroRecorder | None = None,
    describe: bool = False,
) -> RunnableStages:
    """Build the recognizer, filter, controller and robot of ``spec`` (a given ``robot``
    instead of the spec's), refusing every set-up ``wigwag run`` refuses before its first
    frame: a file that does not load (ConfigError naming it), no gesture of the recognizer
    that stops the robot, an automaton whose actions the robot cannot carry out
    (:class:`RunRefusedError`). ``run`` (through :func:`build_pipeline`), ``check`` (for gesture
    sets, code tables, models and pipeline specs, with the shipped defaults) and ``train``
    (saying what a new set still needs) all ask this one function, so that ``check`` passes
    what ``run`` starts and nothing else. A robot built here is closed when it is refused;
    the caller closes it otherwise."""
    with _said_with_origin(spec):
        recognizer, classes, profile = _recognizer_stage(spec, describe=describe)
        stability, controller = _control_stages(spec, profile, classes, recorder=recorder)
        backend = robot if robot is not None else build_robot_from_spec(spec.robot)
        try:
            check_robot_carries_out(controller, backend)
        except ConfigError:
            if robot is None:
                backend.close(0.0)  # ours: a ros2 robot has joined DDS
            raise
    return RunnableStages(recognizer, classes, profile, stability, controller, backend)


def unmapped_gestures(classes: Sequence[str], profile: TeleopProfile) -> list[str]:
    """The gestures of ``classes`` the teleop profile maps to nothing: the robot ignores them."""
    return sorted(set(classes) - set(profile.mappings))


def run_needs(spec: PipelineSpec) -> list[str]:
    """What ``wigwag run`` with ``spec`` still lacks, in words, for ``train`` to say of the
    set it wrote: a teleop mapping for gestures that have none (run warns, and the robot
    ignores them), and the reason run refuses to start (:func:`runnable_stages`' refusal).
    Empty when the set runs as it is and every gesture drives the robot."""
    needs: list[str] = []
    refusal = None
    try:
        stages = runnable_stages(spec)
    except RunRefusedError as refused:
        refusal = refused
        _, classes, profile = _recognizer_stage(spec, describe=False)
    else:
        stages.robot.close(0.0)
        classes, profile = stages.classes, stages.profile
    unmapped = unmapped_gestures(classes, profile)
    if unmapped:
        them = "it" if len(unmapped) == 1 else "them"
        needs.append(
            f"a teleop mapping for {_listed(unmapped)}: the teleop profile {_teleop_name(spec)} maps "
            f"{them} to nothing, so the robot would ignore {them}; give a profile that maps {them} "
            "with --teleop"
        )
    if refusal is not None:
        needs.append(f"{refusal.need} (run refuses it as it is: {refusal})")
    return needs


def foxglove_view(spec: PipelineSpec, *, name: str = "wigwag") -> FoxgloveView | None:
    """The live view ``sinks.foxglove`` asks for (a tap serving Foxglove on
    ``sinks.foxglove_host``:``foxglove_port``), started now, or None. A port in use is a
    WigwagError naming ``--foxglove-port``. The caller closes it (a pipeline closes its
    taps at its end; close it yourself on a way out before the run)."""
    sinks = spec.sinks
    if not sinks.foxglove:
        return None
    # Imported here: the Foxglove SDK and the ROS messages only for runs that serve a view.
    from wigwag.ros.foxglove import FoxgloveView

    return FoxgloveView(host=sinks.foxglove_host, port=sinks.foxglove_port, name=name)


def guard_options(spec: PipelineSpec) -> tuple[PipelineSpec, PipelineSpec | None]:
    """For a ros2 robot with ``robot.guard`` on (the default): the spec the run drives
    it with, whose Twists go to ``<cmd_vel>_in``, and the spec of the guard that relays
    them to the robot's ``cmd_vel`` (its guard section, and its namespace, TwistStamped or
    not, DDS domain and discovery, from the robot's options). The guard's watchdog is the
    run's frame watchdog (``controller.watchdog``; the guard's default when unset or off),
    and at least two intervals of the robot's ``rate_limit``, so that a rate-limited
    stream does not look silent. Otherwise ``spec`` itself and None."""
    robot = spec.robot
    if robot.robot != "ros2" or not robot.guard:
        return spec, None
    options = {} if robot.options_file is None else load_robot_options(robot.options_file, "ros2")
    options |= check_robot_options(dict(robot.options), "ros2") if robot.options else {}
    cmd_vel = str(options.get("cmd_vel_topic", "cmd_vel"))
    watchdog = spec.controller.watchdog or spec.guard.watchdog
    if options.get("rate_limit"):
        watchdog = max(watchdog, 2.0 / float(options["rate_limit"]))
    guard = PipelineSpec.of(
        guard_input=cmd_vel + "_in",
        guard_output=cmd_vel,
        guard_watchdog=watchdog,
        robot_stamped=bool(options.get("stamped", False)),
        robot_namespace=str(options.get("namespace", "/")),
        domain_id=options.get("domain_id"),
        discovery=options.get("discovery"),
        static_peers=tuple(options.get("static_peers", ())),
    )
    return spec.replace(options={**robot.options, "cmd_vel_topic": guard.guard.input}), guard


@contextlib.contextmanager
def guard_beside(spec: PipelineSpec) -> Iterator[tuple[PipelineSpec, GuardProcess | None]]:
    """The guard :func:`guard_options` asks for, started in its own process for the block
    (see :mod:`wigwag.ros.guard_process`) and stopped after it, with the spec to build the
    pipeline from; ``(spec, None)`` when there is none."""
    driven, guarded = guard_options(spec)
    if guarded is None:
        yield spec, None
        return
    from wigwag.ros.guard_process import GuardProcess

    with GuardProcess(guarded) as guard:
        yield driven, guard


def perception_from_spec(spec: PipelineSpec, source: Source | None = None) -> Perception:
    """The estimator, operator tracker, recognizer and stability filter that
    :func:`build_pipeline` builds for ``spec``, as one :class:`~wigwag.stages.Perception`
    (the recognizer node's). Without a ``source`` the skeletons come estimated (from the
    estimator node), so the estimator is the pass-through one. Unknown gesture sets,
    models or profiles raise ConfigError."""
    recognizer, _, profile = _recognizer_stage(spec, describe=False)
    stability, _ = teleop_stages(profile, filter_overrides=spec.filter.overrides())
    estimator = create_estimator("passthrough") if source is None else estimator_stage(spec, source)
    jit.warm_up(recognizer)
    return Perception(
        estimator=estimator, tracker=_tracker_stage(spec), recognizer=recognizer, stability=stability
    )


def actuation_from_spec(
    spec: PipelineSpec, robot: Robot, *, recorder: MacroRecorder | None = None
) -> Actuation:
    """The controller :func:`build_pipeline` builds for ``spec`` (teleop, or a sequencer
    over the spec's automaton), driving ``robot``, as one :class:`~wigwag.stages.Actuation`
    (the controller node's). The recognizer is built too, for the gestures it can answer:
    a gesture with no teleop mapping is warned about as in-process."""
    _, classes, profile = _recognizer_stage(spec, describe=False)
    with _said_with_origin(spec):
        _, controller = _control_stages(spec, profile, classes, recorder=recorder)
        check_robot_carries_out(controller, robot)
    jit.warm_up(None if isinstance(controller, TeleopController) else robot)
    return Actuation(controller=controller, robot=robot)


def _tracker_stage(spec: PipelineSpec) -> OperatorTracker:
    return OperatorTracker(**spec.tracker.model_dump())


def _control_stages(
    spec: PipelineSpec, profile: TeleopProfile, classes: Sequence[str], *, recorder: MacroRecorder | None
) -> tuple[StabilityFilter, TeleopController | Sequencer]:
    """The stability filter (the teleop profile's, with the spec's filter options) and the
    controller: teleop, or a sequencer when the spec names an automaton.

    Unless ``controller.stop_gesture`` is off, a controller that no gesture of the
    recognizer (``classes``) can stop is refused with a ConfigError naming what is
    missing: an automaton refuses every other input while a long action runs, so without
    a stop gesture the operator could only wait. A dry run (``recorder``) moves nothing
    and needs none."""
    stability, teleop_controller = teleop_stages(profile, filter_overrides=spec.filter.overrides())
    required = spec.controller.stop_gesture and recorder is None
    if spec.controller.automaton is not None:
        sequencer = automaton_controller(spec.controller.automaton, recorder=recorder)
        if required:
            _require_automaton_stop(
                sequencer.automaton.machine, spec.controller.automaton, classes, _gesture_source(spec)
            )
        return stability, sequencer
    unmapped = unmapped_gestures(classes, profile)
    if unmapped:
        logger.warning("gestures with no teleop mapping (the robot ignores them): %s", ", ".join(unmapped))
    if required and not any(profile.mappings.get(name) == "stop" for name in classes):
        stops = [name for name, mapping in profile.mappings.items() if mapping == "stop"]
        mapped = f"maps {', '.join(stops)} to stop" if stops else "maps no gesture to stop"
        raise RunRefusedError(
            f"no gesture of the recognizer stops the robot: the teleop profile {_teleop_name(spec)} "
            f"{mapped}, and the gestures of {_gesture_source(spec)} "
            f"are {_listed(classes)}; map one of them to stop in the profile, or pass "
            "--no-stop-gesture to run without a stop gesture",
            need="a gesture mapped to stop",
        )
    return stability, teleop_controller


def _gesture_source(spec: PipelineSpec) -> str:
    """What the recognizer of a run of ``spec`` is made from (a gesture set, a code table, a
    model, and a dynamic model), as messages name it."""
    options = spec.recognizer
    if options.hands is None:
        return str(options.gestures)
    return str(options.hands) + ("" if options.dynamic is None else f" and {options.dynamic}")


def _teleop_name(spec: PipelineSpec) -> str:
    """The teleop profile a run of ``spec`` uses, as messages name it."""
    options = spec.recognizer
    chosen = teleop_choice(
        spec.controller.teleop, gestures=options.gestures if options.hands is None else options.hands
    )
    return str(chosen)


def _require_automaton_stop(machine: Machine, name: str, classes: Sequence[str], source: str) -> None:
    """RunRefusedError unless a gesture of ``classes`` is (or is an alias of) a stop or cancel symbol."""
    if machine.stop_gestures(classes):
        return
    stops = ", ".join(machine.stop_symbols) or "none"
    raise RunRefusedError(
        f"automaton {name}: no gesture of the recognizer stops the robot: its stop symbols "
        f"({stops}) are not among the gestures of {source} ({_listed(classes)}); give one of them "
        "an alias in the automaton (aliases: {S: stop}), or pass --no-stop-gesture to run without "
        "a stop gesture",
        need="a gesture that is the automaton's stop or cancel symbol",
    )


def _listed(names: Sequence[str], most: int = 12) -> str:
    shown = ", ".join(names[:most]) or "none"
    return shown + (f" and {len(names) - most} more" if len(names) > most else "")


def check_robot_carries_out(controller: TeleopController | Sequencer, robot: Robot) -> None:
    """Refuse (RunRefusedError) an automaton whose actions ``robot`` would not carry out: the
    simulator without a world, the log robot, a ros2 robot without waypoints for
    navigation by name. Such a robot returns no Task, so the automaton would take every
    action as done at once and accept every symbol while nothing moves. A dry run (macro
    record) and a back end that cannot tell (:class:`~wigwag.robots.base.CarriesOut`) pass."""
    if isinstance(controller, TeleopController) or controller.automaton.dry_run:
        return
    if not isinstance(robot, CarriesOut):
        return
    machine = controller.automaton.machine
    refused: dict[str, list[str]] = {}
    for command in machine.commands():
        reason = robot.cannot_execute(command)
        kinds = refused.setdefault(reason, []) if reason is not None else None
        if kinds is not None and type(command).__name__ not in kinds:
            kinds.append(type(command).__name__)
    if refused:
        name = machine.path.stem if machine.path is not None else "the automaton"
        why = "; ".join(
            f"it sends {', '.join(kinds)}, which robot {robot.name} cannot carry out: {reason}"
            for reason, kinds in refused.items()
        )
        raise RunRefusedError(f"automaton {name}: {why}", need=f"a robot that carries out {name}'s actions")


@contextlib.contextmanager
def _said_with_origin(spec: PipelineSpec) -> Iterator[None]:
    """A ConfigError raised while building stages from a spec file names that file."""
    try:
        yield
    except ConfigError as err:
        if spec.origin is None or str(spec.origin) in str(err):
            raise
        message = f"{spec.origin}: {err}"
        raise (err.reworded(message) if isinstance(err, RunRefusedError) else ConfigError(message)) from err


def _recognizer_stage(spec: PipelineSpec, *, describe: bool) -> tuple[Recognizer, list[str], TeleopProfile]:
    """The recognizer ``spec`` asks for, the gestures it can answer, and the teleop
    profile (the spec's, else the one shipped for the gesture set)."""
    options = spec.recognizer
    teleop = spec.controller.teleop
    if options.dynamic is not None and options.hands is None:
        raise ConfigError("dynamic gestures need --hands (the static side: a code table or a model)")
    if options.hands is None:
        arms = arm_recognizer(options.gestures)
        return arms, list(arms.classes_), load_teleop(teleop, gestures=options.gestures)
    mirrored = spec.estimator.mirrored
    profile = load_teleop(teleop, gestures=options.hands)
    if options.dynamic is None:
        hands = HandGestureRecognizer.from_spec(options.hands, describe=describe, mirrored=mirrored)
        return hands, list(hands.classes_), profile
    # Imported here: the spotting recognizers behind it are needed only with --dynamic.
    from wigwag.recognizers.dynamic_hands import DynamicHandRecognizer

    both = DynamicHandRecognizer.from_specs(
        options.hands,
        options.dynamic,
        options.labeller,
        describe=describe,
        mirrored=mirrored,
        static_labels=options.still_labels,
    )
    return both, list(both.classes_), profile


#: MediaPipe Hands' threshold for finding a new hand in a run (MediaPipe's default). 0.7,
#: MediaPipe's hand demo's and Kazuhito00's, is faster where no hand is tracked but missed
#: the hand in 3 of the 40 HaGRID photos of ../shared and in a frame of thumbs_up.mp4
#: (benchmarks/eval_hand_detection.py, docs/hands.md).
HANDS_DETECTION = 0.5
#: MediaPipe Pose's threshold for finding a new person in a run (MediaPipe's default).
POSE_DETECTION = 0.5


def estimator_stage(spec: PipelineSpec, source: Source) -> Estimator:
    """The keypoint estimator ``spec`` asks for; ``auto``: none for a keypoint source,
    MediaPipe Hands for hand gestures, else MediaPipe Pose. Hands looks for
    :func:`max_hands` hands and honours ``estimator.mirrored``, chosen or automatic; both
    MediaPipe models take ``estimator.min_detection_confidence``, by default
    :data:`HANDS_DETECTION` and :data:`POSE_DETECTION`. A source of still photos (its
    ``stills``) is read in MediaPipe's static image mode, every photo on its own."""
    name = spec.estimator.estimator
    if name == "auto":
        # Keypoint sources need no model; images go through MediaPipe Pose or Hands.
        images = "pose" if spec.recognizer.hands is None else "hands"
        name = "passthrough" if source.keypoints else images
    detection = spec.estimator.min_detection_confidence
    # Tracking carries a hand or person from one frame to the next; across unrelated photos
    # it lost the hand in every other HaGRID photo of a folder (benchmarks/eval_hand_detection.py).
    still = bool(getattr(source, "stills", False))
    if name == "hands":
        return create_estimator(
            "hands",
            mirrored=spec.estimator.mirrored,
            max_num_hands=max_hands(spec),
            min_detection_confidence=HANDS_DETECTION if detection is None else detection,
            static_image_mode=still,
        )
    if name == "pose":
        return create_estimator(
            "pose",
            min_detection_confidence=POSE_DETECTION if detection is None else detection,
            static_image_mode=still,
        )
    return create_estimator(name)


def max_hands(spec: PipelineSpec) -> int:
    """How many hands MediaPipe Hands looks for in a run of ``spec``: ``estimator.max_hands``
    when set, else 1.

    Every recognizer wigwag ships or trains (finger codes, static models, dynamic
    gestures) reads one hand at a time and the operator gives the gestures, so one hand is
    enough. It is also twice as fast: while it tracks as many hands as it looks for,
    MediaPipe skips palm detection, so with 2 and one hand in view it runs palm detection
    on every frame. Set 2 where several hands in view should each be answered.
    """
    chosen = spec.estimator.max_hands
    hands = 1 if chosen is None else chosen
    logger.info(
        "MediaPipe Hands looks for %d hand%s (%s)",
        hands,
        "" if hands == 1 else "s",
        "default: the operator's" if chosen is None else "estimator.max_hands",
    )
    return hands


def build_robot_from_spec(spec: RobotSpec) -> Robot:
    """The robot back end a spec's ``robot`` section describes: ``options_file``
    and the inline ``options`` (which win), and the world for the simulator."""
    inline = check_robot_options(dict(spec.options), spec.robot) if spec.options else None
    return build_robot(spec.robot, world=spec.world, options=spec.options_file, inline=inline)


def build_robot(
    robot: str | Robot,
    *,
    world: str | Path | None = None,
    options: Path | None = None,
    inline: dict[str, Any] | None = None,
) -> Robot:
    """A robot back end by name: ``sim``, ``log`` or ``ros2`` (ROS 2 over DDS).

    ``world`` (a shipped name or a file) goes to the simulator; ``options`` is a YAML
    mapping of the back end's keyword options (for ``ros2``: namespace, cmd_vel_topic,
    stamped, goal_topic, odom_topic, waypoints, ...), validated by
    :func:`load_robot_options`; ``inline`` options (a spec's) are added over the file's.
    Raises ConfigError naming the options file when the back end refuses them.
    """
    if not isinstance(robot, str):
        return robot
    kwargs: dict[str, Any] = {} if options is None else load_robot_options(options, robot)
    kwargs |= inline or {}
    if world is not None:
        if robot != "sim":
            raise ConfigError(f"--world is a simulator map; robot {robot!r} lives in the real world")
        kwargs["world"] = world
    try:
        if robot == "ros2":
            # Imported only when asked for: it needs cyclonedds and opens DDS participants.
            from wigwag.robots.ros2 import Ros2Robot

            try:
                return Ros2Robot(**kwargs)
            except TypeError as err:
                raise ConfigError(f"robot ros2: {err}") from err
        return create_robot(robot, **kwargs)
    except WigwagError as err:
        if options is None or isinstance(err, ConfigError):
            raise
        # The options have the right types; the back end refused their values.
        raise ConfigError(f"{options}: robot {robot} refused these options: {err}") from err


def _any_options(**options: Any) -> None:
    """Stands for a back end whose options wigwag cannot see: any mapping passes."""


def load_robot_options(path: Path, robot: str) -> dict[str, Any]:
    """The options in a robot-options YAML (or JSON) mapping, checked against the back
    end's constructor: each option's type, and unknown options (with a "did you mean"
    hint). The world is not an option: it is ``--world``. ConfigError names file, line
    and option."""
    factory, types = _robot_factory(robot)
    path = resolve_robot_options(path)
    return load_options(path, factory, name=f"robot {robot} options", exclude=("world",), types=types)


def resolve_robot_options(path: Path) -> Path:
    """A robot-options file as given, or the shipped one of that name (``ros2_warehouse``:
    the ros2 robot with the warehouse world's waypoints A-H; ``wigwag list robot-options``)."""
    if path.exists() or path.suffix:
        return path
    return shipped_configs(ROBOT_OPTIONS).get(str(path), path)


def robot_options_model(robot: str) -> type[BaseModel]:
    """The pydantic model a robot back end's options (a ``--robot-options`` file, or a
    spec's ``robot.options``) are validated with: one field per keyword option of its
    constructor, with its type and default; the world is not among them (it is ``--world``).
    A back end registered by a plug-in that wigwag cannot see lets any option through."""
    factory, types = _robot_factory(robot)
    return options_model(factory, name=f"robot {robot} options", exclude=("world",), types=types)


def check_robot_options(options: dict[str, Any], robot: str) -> dict[str, Any]:
    """Inline robot options (a spec's ``robot.options``), checked as a file's would be;
    ConfigError names the option."""
    model = robot_options_model(robot)
    try:
        validated = model.model_validate(options)
    except ValidationError as err:
        problems = [f"robot.options.{'.'.join(map(str, p['loc']))}: {p['msg']}" for p in err.errors()]
        raise ConfigError("; ".join(problems)) from None
    return given_options(validated)


def _robot_factory(robot: str) -> tuple[Callable[..., object], dict[str, Any] | None]:
    factory: Callable[..., object]
    # Each back end imported here, on first use: the simulator's world and planner, and
    # Cyclone DDS, are not needed for the other robots.
    if robot == "ros2":
        from wigwag.robots.ros2 import Ros2Robot

        factory = Ros2Robot
    elif robot == "sim":
        from wigwag.robots.sim import SimRobot

        factory = SimRobot
    else:
        # A back end registered by a plug-in checks its own options.
        factory = {"log": LogRobot}.get(robot, _any_options)
    # The simulator's start must be a position on a world's grid, as a world's own is.
    types = {"x": _StartCoordinate, "y": _StartCoordinate} if robot == "sim" else None
    return factory, types


_StartCoordinate = Annotated[float | None, Field(ge=-MAX_COORDINATE, le=MAX_COORDINATE, allow_inf_nan=False)]


def _minimap(robot: Robot, controller: TeleopController | Sequencer) -> Callable[[], np.ndarray] | None:
    if not isinstance(robot, HasMinimap):
        return None
    draw = robot.minimap
    if not isinstance(controller, TeleopController):
        return lambda: np.asarray(draw(status_text=f"state {controller.state}"))
    return lambda: np.asarray(draw())


def run_macro(
    macro: Path,
    *,
    automaton: str | Path,
    robot: Robot,
    dt: float = 0.1,
    timeout: float = 600.0,
) -> dict[str, Any]:
    """Validate a macro file against the automaton, then execute it on ``robot``.

    The whole macro is checked before anything moves (a ConfigError names the macro's
    file:line and why); then its symbols are fed one by one in simulated time, each after
    the previous action's Task has ended. Returns the commands sent (with their times), the
    task results, the final automaton state, and whether every symbol was taken.
    """
    from wigwag.control.automaton import Automaton, load_automaton
    from wigwag.control.sequencer import Sequencer

    machine = load_automaton(automaton)
    symbols = validate_macro_file(machine, macro)
    sequencer = Sequencer(Automaton(machine))
    try:
        check_robot_carries_out(sequencer, robot)
    except ConfigError:
        robot.close(0.0)  # as after a run: the macro ends here
        raise
    step = sequencer.automaton.run_macro(symbols, 0.0, name=macro.stem)
    if not step.accepted:
        raise ConfigError(f"{macro}: the automaton refused the macro: {step.reason}")
    actuation = Actuation(controller=sequencer, robot=robot)
    jit.warm_up(robot)
    log: list[dict[str, Any]] = []
    t = 0.0
    pending = list(step.commands)
    try:
        while t <= timeout:
            # What the automaton asked for at the last step goes out one step later, after
            # the robot has moved on to now: the macro's symbols wait for each Task to end.
            robot.update(t)
            actuation.send(pending, t)
            log += [{"t": round(t, 3), "command": command_as_dict(command)} for command in pending]
            pending = sequencer.step(None, t)
            log += [{"t": round(t, 3), "result": r} for r in sequencer.report.results]
            state = sequencer.automaton.state
            if not pending and state.pending is None and state.macro is None:
                break
            t += dt
    finally:
        actuation.close(t)
    state = sequencer.automaton.state
    finished = state.macro is None and state.pending is None and t <= timeout
    results = [entry["result"] for entry in log if "result" in entry]
    failed = [r for r in results if r["status"] != "succeeded"]
    return {
        "macro": str(macro),
        "symbols": symbols,
        "completed": finished and not failed,
        "state": state.current,
        "seconds": round(t, 3),
        "log": log,
        "failed": failed,
    }


def _check_gestures(path: Path, vocabulary: Sequence[str] | None) -> object:
    return _check_runs(path, "--gestures", PipelineSpec.of(gestures=_as_run_names(path, "gestures")))


def _check_teleop(path: Path, vocabulary: Sequence[str] | None) -> object:
    return teleop_stages(load_teleop(path, gestures="marshalling"))


def _check_finger_codes(path: Path, vocabulary: Sequence[str] | None) -> object:
    return _check_runs(path, "--hands", PipelineSpec.of(hands=_as_run_names(path, "finger_codes")))


def _as_run_names(path: Path, kind: str) -> str:
    """A shipped file's name (``check seed002`` is given its path), else the path: run picks
    the teleop profile by the name (teleop/seed002 for finger_codes/seed002), so check must
    build it from the name to check what run builds."""
    shipped = {file.resolve(): name for name, file in shipped_configs(kind).items()}
    return shipped.get(path.resolve(), str(path))


def _check_runs(path: Path, flag: str, spec: PipelineSpec) -> RunnableStages:
    """What ``wigwag run FLAG path`` builds, with the shipped defaults for the rest (teleop
    profile, filter, robot), refusing what run refuses: through :func:`runnable_stages`,
    which run calls too. A refusal names the file and the command."""
    try:
        stages = runnable_stages(spec)
    except RunRefusedError as refused:
        raise refused.reworded(f"{path}: wigwag run {flag} {path} would refuse it: {refused}") from refused
    stages.robot.close(0.0)
    return stages


def _check_automaton(path: Path, vocabulary: Sequence[str] | None) -> object:
    return automaton_controller(path, vocabulary=vocabulary)


def _check_world(path: Path, vocabulary: Sequence[str] | None) -> object:
    return build_robot("sim", world=path)


def _check_pipeline(path: Path, vocabulary: Sequence[str] | None) -> object:
    # The stages run builds from the spec; not the source (a camera would open) and not a
    # ros2 robot (it would join DDS), whose options are checked instead.
    spec = load_spec(path)
    try:
        return _pipeline_stages(spec, vocabulary)
    except ConfigError as err:
        raise ConfigError(f"{path}: {err}") from err


def _pipeline_stages(spec: PipelineSpec, vocabulary: Sequence[str] | None) -> list[object]:
    robot = spec.robot
    if robot.robot == "ros2":
        # Not built (it would join DDS): its options are checked, and the rest as run has it.
        if robot.options_file is not None:
            load_robot_options(robot.options_file, "ros2")
        check_robot_options(dict(robot.options), "ros2")
        recognizer, classes, profile = _recognizer_stage(spec, describe=False)
        stability, controller = _control_stages(spec, profile, classes, recorder=None)
        stages: list[object] = [recognizer, stability, controller]
    else:
        # As run builds them, refusing what run refuses.
        built = runnable_stages(spec)
        built.robot.close(0.0)
        classes = built.classes
        stages = [built.recognizer, built.stability, built.controller, built.robot]
    if spec.controller.automaton is not None:
        stages.append(automaton_controller(spec.controller.automaton, vocabulary=vocabulary or classes))
    return stages


@dataclass(frozen=True)
class ConfigKind:
    """One kind of configuration file ``wigwag check`` knows.

    ``model`` returns the pydantic model that validates it (and gives ``--schema``),
    imported when asked: a run needs neither the automaton's nor the world's. A file is of
    this kind when its top level has one of ``keys``; ``build`` makes of it what ``wigwag
    run`` makes (by the same functions, so that ``check`` accepts exactly the files ``run``
    accepts); ``label`` names the kind in messages ("a gesture set").
    """

    model: Callable[[], type[BaseModel]]
    keys: tuple[str, ...]
    build: Callable[[Path, Sequence[str] | None], object]
    label: str


def _automaton_spec() -> type[BaseModel]:
    from wigwag.control.automaton import AutomatonSpec

    return AutomatonSpec


def _world_file() -> type[BaseModel]:
    from wigwag.robots.world import WorldFile

    return WorldFile


#: The folder of the shipped robot options (``configs/robot_options``). Not one of
#: :data:`CONFIG_KINDS`: the model that checks such a file depends on the robot it is for.
ROBOT_OPTIONS = "robot_options"

#: The configuration kinds, asked in this order when telling a file's kind by its keys.
CONFIG_KINDS: Registry[ConfigKind] = Registry("configuration kind")
CONFIG_KINDS.register(
    "gestures", ConfigKind(lambda: GestureSetFile, ("gestures",), _check_gestures, "a gesture set")
)
CONFIG_KINDS.register(
    "teleop", ConfigKind(lambda: TeleopProfile, ("mappings",), _check_teleop, "a teleop profile")
)
CONFIG_KINDS.register(
    "finger_codes", ConfigKind(lambda: FingerCodeFile, ("codes",), _check_finger_codes, "a finger-code table")
)
CONFIG_KINDS.register(
    "automata",
    ConfigKind(_automaton_spec, ("transitions", "initial_state"), _check_automaton, "an automaton"),
)
CONFIG_KINDS.register("worlds", ConfigKind(_world_file, ("rows", "image"), _check_world, "a world"))
CONFIG_KINDS.register(
    "pipeline",
    ConfigKind(lambda: PipelineSpec, tuple(PipelineSpec.model_fields), _check_pipeline, "a pipeline spec"),
)


def shipped_named(name: str) -> list[tuple[str, Path]]:
    """The shipped configurations called ``name`` (``marshalling`` is both a gesture set
    and a teleop profile), as (kind, path); ``kind/name`` picks one kind."""
    kind, _, bare = name.rpartition("/")
    every = [*CONFIG_KINDS.names(), ROBOT_OPTIONS]
    kinds = [kind.replace("-", "_")] if kind else every
    for asked in kinds:
        if asked not in every:
            # Robot options are shipped files too, though not in CONFIG_KINDS (each robot
            # has a model of its own).
            close = difflib.get_close_matches(asked, every, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            raise ConfigError(
                f"unknown configuration kind {asked!r} ({hint}known configuration kinds: {', '.join(every)})"
            )
    return [(k, shipped_configs(k)[bare]) for k in kinds if bare in shipped_configs(k)]


def robot_options_schema(robot: str) -> dict[str, Any]:
    """The JSON Schema of a robot back end's options (a ``--robot-options`` file)."""
    return robot_options_model(robot).model_json_schema()


def check_file(
    path: Path,
    *,
    vocabulary: Sequence[str] | None = None,
    robot: str | None = None,
    automaton: str | Path | None = None,
) -> str:
    """Validate a configuration file, guessing its kind from its keys; returns the kind.

    The file is built into what ``wigwag run`` makes of it (a gesture set into the arm
    recognizer, a teleop profile into its filter and controller, a finger-code table into
    the hand recognizer, an automaton into its sequencer, a world into the simulator), by
    the same functions, so a file passes ``check`` exactly when ``run`` accepts it.
    Automata get their graph checked (unreachable states, a missing initial state, macros
    and, given the gestures a recognizer can answer, symbols nothing can produce). Raises
    ConfigError naming file, line and field.

    A robot's options file (``--robot-options``) is told by its option names, or by
    ``robot`` (a back end's name), which checks the file as that robot's options; see
    :func:`check_robot_options_file`. A ``.txt`` file is a macro: see :func:`check_macro_file`.
    """
    if path.suffix.lower() == ".npz":
        return check_model_file(path)
    if path.suffix.lower() == ".txt":
        return check_macro_file(path, automaton)
    kind = ROBOT_OPTIONS if robot is not None else _config_kind(path)
    if kind == ROBOT_OPTIONS:
        return check_robot_options_file(path, robot)
    CONFIG_KINDS.get(kind).build(path, vocabulary)
    return kind


def robots_for_options(keys: Collection[str]) -> list[str]:
    """The robots (by name, sorted) that take every one of these options; back ends whose
    options wigwag cannot see (plug-ins taking any option) are left out."""
    return [name for name, known in _robot_option_names().items() if set(keys) <= known]


def _robot_option_names() -> dict[str, set[str]]:
    """Each robot's option names, for the robots whose options wigwag can see."""
    models = {name: robot_options_model(name) for name in robot_names()}
    return {name: set(m.model_fields) for name, m in models.items() if m.model_config.get("extra") != "allow"}


def check_robot_options_file(path: Path, robot: str | None = None) -> str:
    """Validate a robot-options file as ``run --robot ROBOT --robot-options FILE`` would:
    each option's name (with a did-you-mean hint) and type, and for the simulator and the
    log robot their values too, by building one (a ros2 robot is not built: it would join
    DDS). Without ``robot`` the file is checked for every robot that has all its options,
    or, when none has, for the one that has the most (whose error names the strays).
    Returns what the file is: ``"ros2 robot options"``, ``"sim or ros2 robot options"``."""
    path = resolve_robot_options(path)
    if robot is not None:
        ROBOTS.get(robot)  # an unknown robot: the registry's error, with its names
        robots = [robot]
    else:
        data, _ = load_document(path, allow_empty=True)
        keys = list(data) if isinstance(data, dict) else []
        robots = robots_for_options(keys)
        if not robots:
            overlap = {name: len(set(keys) & known) for name, known in _robot_option_names().items()}
            robots = [max(overlap, key=lambda name: overlap[name])]
    for name in robots:
        if name in ("sim", "log"):
            build_robot(name, options=path).close(0.0)
        else:
            load_robot_options(path, name)
    return f"{' or '.join(robots)} robot options"


def check_macro_file(path: Path, automaton: str | Path | None = None) -> str:
    """Validate a macro (a text file, one gesture symbol per line) as ``macro run`` reads
    it and, given an ``automaton`` (a shipped name or a file), as that automaton would take
    it, whole, from its initial state; returns what it is. A ConfigError names file:line."""
    from wigwag.control.automaton import load_automaton
    from wigwag.control.macros import read_macro_lines

    if automaton is None:
        count = len(read_macro_lines(path))
        return f"macro of {count} symbols (--automaton checks it against one)"
    count = len(validate_macro_file(load_automaton(automaton), path))
    return f"macro of {count} symbols, taken whole by automaton {automaton}"


def check_model_file(path: Path) -> str:
    """Load a model written by ``wigwag train`` as ``run``, ``spot`` or ``eval`` would and
    return what it is; a ConfigError naming the file when it is damaged or no wigwag model.
    A negatives library (``wigwag negatives build``, the shipped ``hand_negatives``) loads as
    ``train --negatives`` loads it."""
    from wigwag.learn.negatives import LIBRARY_FORMAT, NegativeLibrary

    if model_format(path) == LIBRARY_FORMAT:
        library = NegativeLibrary.load(path)
        kinds = len(set(library.class_names().tolist()))
        return f"negatives library ({len(library)} hands of {kinds} classes)"
    fmt = _model_format_of(path)
    if fmt is None or fmt.kind == "static hand model":
        # A file of no known format fails as the hand model ``run --hands`` would load.
        stages = _check_runs(path, "--hands", PipelineSpec.of(hands=str(path)))
        return f"static hand model ({_gestures(len(stages.classes))})"
    if fmt.kind == "arm pose model":
        stages = _check_runs(path, "--gestures", PipelineSpec.of(gestures=str(path)))
        return f"arm pose model ({_gestures(len(stages.classes))})"
    model = fmt.load(path)
    classes = getattr(model, "classes_", None)
    if fmt.kind == "sequence model" and classes is not None:
        return f"sequence model ({_gestures(len(classes))})"
    return str(fmt.kind)


def _model_format_of(path: str | Path) -> ModelFormat | None:
    """The registered format of a model file; None when it is unreadable or of no known format."""
    tag = model_format(path)
    return MODEL_FORMATS.get(tag) if tag is not None and tag in MODEL_FORMATS else None


def _gestures(count: int) -> str:
    return f"{count} gesture{'' if count == 1 else 's'}"


def gesture_vocabulary(name_or_path: str) -> list[str]:
    """The gestures a recognizer can answer: an arm gesture set, a finger-code table or a
    trained hand or sequence model, by name or path."""
    if is_model(name_or_path):
        name_or_path = resolve_model(name_or_path)
        fmt = _model_format_of(name_or_path)
        kind = None if fmt is None else fmt.kind
        if kind == "arm pose model":
            return arm_recognizer(name_or_path).classes_
        if kind == "static hand model":
            return HandGestureRecognizer.from_spec(name_or_path).classes_
        if kind == "frame spotter":
            from wigwag.recognizers.frame_spotting import FrameSpotter

            spotter = FrameSpotter.load(name_or_path)
            return [str(c) for c in spotter.classes_ if c != spotter.none_label]
        from wigwag.recognizers.sequence import load_sequence_model

        # Anything else answers as a sequence model would (or fails naming the file).
        return [str(c) for c in load_sequence_model(Path(name_or_path)).classes_]
    is_code_table = name_or_path in shipped_configs("finger_codes") or (
        Path(name_or_path).is_file() and _config_kind(Path(name_or_path)) == "finger_codes"
    )
    if is_code_table:
        return HandGestureRecognizer.from_spec(name_or_path).classes_
    return [str(c) for c in load_gestures(name_or_path).classes_]


def automaton_complexity(path: Path) -> float | None:
    """Seed 001's JSON complexity score (its appendix A.1) of an automaton file, or None
    where the seed's score is undefined (a file holding a boolean, which its listing cannot
    score)."""
    data, _ = load_document(path)
    try:
        from wigwag.control.automaton import json_complexity

        return json_complexity(data)
    except ValueError:
        return None


def _config_kind(path: Path) -> str:
    """The kind of configuration a file holds: the first of :data:`CONFIG_KINDS` whose
    keys its top level has."""
    data, _ = load_document(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}:1: expected a mapping at the top level, got {type(data).__name__}")
    for name, kind in CONFIG_KINDS.items():
        if any(key in data for key in kind.keys):
            return name
    if any(key in known for known in _robot_option_names().values() for key in data):
        return ROBOT_OPTIONS
    told = ", ".join(
        f"{kind.label} has {' or '.join(repr(key) for key in kind.keys)}" for _, kind in CONFIG_KINDS.items()
    )
    raise ConfigError(
        f"{path}:1: cannot tell what this file configures: {told}, a robot's options has the "
        f"options of one (check --robot NAME checks it as robot NAME's options)"
    )


def event_contact_sheet(video: Path, log: Path, out: Path) -> int:
    """A grid of the annotated frames where each event began, from a run's video and log.

    Returns the number of events shown.
    """
    onsets: dict[int, str] = {}
    for line in log.read_text(encoding="utf-8").splitlines():
        record = json.loads(line)
        event = record.get("event")
        if event and event["since"] == record["t"] and record["frame"] is not None:
            onsets[record["frame"]] = f"{record['t']:.1f} s  {event['name']}"
    images: list[np.ndarray] = []
    captions: list[str] = []
    capture = cv2.VideoCapture(str(video))
    index = 0
    while onsets and index <= max(onsets):
        ok, image = capture.read()
        if not ok:
            break
        if index in onsets:
            images.append(image)
            captions.append(onsets[index])
        index += 1
    capture.release()
    cv2.imwrite(str(out), contact_sheet(images, captions))
    return len(images)
