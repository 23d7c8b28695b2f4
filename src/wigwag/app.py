"""Builds pipelines from the names and paths a user gives: the glue behind the CLI."""

from __future__ import annotations

import json
import logging
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
from pydantic import BaseModel

from wigwag.config import load_document, load_model, resolve_config, shipped_configs
from wigwag.control.teleop import TeleopController, TeleopProfile
from wigwag.errors import ConfigError
from wigwag.estimators import Estimator, create_estimator
from wigwag.filter import FilterConfig, StabilityFilter
from wigwag.pipeline import FrameSink, Pipeline
from wigwag.recognizers import AngleTemplates, ArmPoseRecognizer, GestureSetFile
from wigwag.recognizers.base import Recognizer
from wigwag.recognizers.finger_code import FingerCodeFile
from wigwag.recognizers.hands import HandGestureRecognizer
from wigwag.robots import Robot, create_robot
from wigwag.sources import Source
from wigwag.sources.openpose import OpenPoseSource
from wigwag.sources.synthetic import SyntheticOperator
from wigwag.tracking import OperatorTracker
from wigwag.viz import contact_sheet

__all__ = [
    "CONFIG_KINDS",
    "build_pipeline",
    "check_file",
    "event_contact_sheet",
    "load_gestures",
    "load_teleop",
]

logger = logging.getLogger(__name__)


def load_gestures(name_or_path: str | Path) -> AngleTemplates:
    """A shipped gesture set by name (``marshalling``) or a gesture YAML by path."""
    return AngleTemplates.load(resolve_config("gestures", name_or_path))


def load_teleop(name_or_path: str | Path | None, *, gestures: str | Path) -> TeleopProfile:
    """The teleop profile given, else the one shipped under the gesture set's name, else ``default``."""
    if name_or_path is None:
        name = Path(str(gestures)).stem if str(gestures).endswith(".npz") else str(gestures)
        name_or_path = name if name in shipped_configs("teleop") else "default"
        logger.info("teleop profile: %s", name_or_path)
    return TeleopProfile.load(resolve_config("teleop", name_or_path))


def _default_estimator(source: Source, *, hands: bool, mirrored: bool) -> Estimator:
    # Keypoint sources need no model; images go through MediaPipe Pose or Hands.
    if isinstance(source, OpenPoseSource | SyntheticOperator):
        return create_estimator("passthrough")
    return create_estimator("hands", mirrored=mirrored) if hands else create_estimator("pose")


def build_pipeline(
    source: Source,
    *,
    gestures: str | Path = "marshalling",
    hands: str | Path | None = None,
    teleop: str | Path | None = None,
    robot: str | Robot = "sim",
    estimator: str = "auto",
    mirrored: bool = False,
    filter_config: FilterConfig | None = None,
    sinks: Sequence[FrameSink] = (),
    log_path: Path | None = None,
    banner: str | None = None,
) -> Pipeline:
    """The teleop pipeline over ``source``, with every stage built from names.

    Arm gestures (``gestures``) by default; with ``hands`` (a finger-code table or a trained
    model) every hand is classified instead, through MediaPipe Hands. ``mirrored`` says the
    camera image is flipped like a selfie preview, so that hands keep their true sides.
    """
    recognizer: Recognizer
    if hands is None:
        templates = load_gestures(gestures)
        recognizer, classes = ArmPoseRecognizer(templates), templates.classes_
        profile = load_teleop(teleop, gestures=gestures)
    else:
        hand_recognizer = HandGestureRecognizer.from_spec(hands, describe=bool(sinks), mirrored=mirrored)
        recognizer, classes = hand_recognizer, hand_recognizer.classes()
        profile = load_teleop(teleop, gestures=hands)
    unmapped = sorted(set(classes) - set(profile.mappings))
    if unmapped:
        logger.warning("gestures with no teleop mapping (the robot ignores them): %s", ", ".join(unmapped))
    robot_backend = create_robot(robot) if isinstance(robot, str) else robot
    minimap = getattr(robot_backend, "minimap", None)
    return Pipeline(
        source=source,
        estimator=_default_estimator(source, hands=hands is not None, mirrored=mirrored)
        if estimator == "auto"
        else create_estimator(estimator),
        tracker=OperatorTracker(),
        recognizer=recognizer,
        stability=StabilityFilter(filter_config or profile.filter),
        controller=TeleopController(profile),
        robot=robot_backend,
        sinks=sinks,
        log_path=log_path,
        banner=banner,
        minimap=minimap if callable(minimap) else None,
    )


#: The configuration models ``wigwag check`` knows, by kind.
CONFIG_KINDS: dict[str, type[BaseModel]] = {
    "gestures": GestureSetFile,
    "teleop": TeleopProfile,
    "finger_codes": FingerCodeFile,
}


def check_file(path: Path) -> str:
    """Validate a configuration file, guessing its kind from its keys; returns the kind.

    Raises ConfigError naming file, line and field.
    """
    data, lines = load_document(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}:1: expected a mapping at the top level, got {type(data).__name__}")
    if "gestures" in data:
        kind = "gestures"
    elif "mappings" in data:
        kind = "teleop"
    elif "codes" in data:
        kind = "finger_codes"
    else:
        raise ConfigError(
            f"{path}:1: cannot tell what this file configures: a gesture set has 'gestures', "
            "a teleop profile has 'mappings', a finger-code table has 'codes'"
        )
    load_model(CONFIG_KINDS[kind], path, data, lines)
    return kind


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
