"""MediaPipe's protobuf text files of landmarks (``*.pbtxt``, ``*.prototxt``), without protobuf.

Three shapes occur in MediaPipe's test data and are read:

- a bare ``NormalizedLandmarkList``: ``landmark { x y z }`` repeated at the top level;
- ``LandmarksDetectionResult``: ``landmarks { landmark ... }`` with ``classifications``
  (the handedness) and ``world_landmarks`` beside it, repeated once per hand;
- ``HolisticResult``: ``pose_landmarks``, ``left_hand_landmarks``, ``right_hand_landmarks``
  (and their ``*_world_landmarks``), plus face and auxiliary landmarks, which have no
  wigwag layout and are skipped.

Other messages (palm ``detections``, ``hand_rects``, blendshapes) hold no skeleton and are
skipped, so such a file reads as an empty list.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from wigwag.config import MAX_CONFIG_BYTES
from wigwag.errors import SourceError
from wigwag.skeletons import MP_HAND21, MP_POSE33
from wigwag.types import Layout, Skeleton
from wigwag.user_files import read_user_text

__all__ = ["read_landmarks_text"]

logger = logging.getLogger(__name__)

_LAYOUTS: dict[int, Layout] = {len(MP_HAND21): MP_HAND21, len(MP_POSE33): MP_POSE33}
_TOKEN = re.compile(
    r"""\s*(?:
        (?P<end>\Z)
      | (?P<comment>\#[^\n]*)
      | (?P<open>[A-Za-z_]\w*)\s*:?\s*\{
      | (?P<close>\})
      | (?P<field>[A-Za-z_]\w*)\s*:\s*(?P<value>"(?:[^"\\]|\\.)*"|[^\s{}]+)
    )""",
    re.VERBOSE,
)
# Holistic messages whose landmarks wigwag has a layout for, with the handedness they imply.
_HOLISTIC = {"pose_landmarks": None, "left_hand_landmarks": "left", "right_hand_landmarks": "right"}


@dataclass
class _Message:
    fields: dict[str, list[str]] = field(default_factory=dict)
    children: list[tuple[str, _Message]] = field(default_factory=list)

    def all(self, name: str) -> list[_Message]:
        return [child for key, child in self.children if key == name]


def _parse(text: str) -> _Message:
    """Protobuf text format into nested messages; raises ValueError naming the line."""
    stack = [_Message()]
    pos = 0
    while True:
        match = _TOKEN.match(text, pos)
        if match is None:
            rest = text[pos:].lstrip()
            line = text.count("\n", 0, len(text) - len(rest)) + 1
            raise ValueError(f"line {line}: cannot parse it as protobuf text")  # its text is not quoted
        pos = match.end()
        if match["end"] is not None:
            break
        if match["open"]:
            child = _Message()
            stack[-1].children.append((match["open"], child))
            stack.append(child)
        elif match["close"]:
            if len(stack) == 1:
                raise ValueError(f"line {text.count(chr(10), 0, pos) + 1}: unbalanced '}}'")
            stack.pop()
        elif match["field"]:
            stack[-1].fields.setdefault(match["field"], []).append(match["value"].strip('"'))
    if len(stack) != 1:
        raise ValueError("unclosed '{' at end of file")
    return stack[0]


def _landmarks(landmarks: list[_Message]) -> tuple[np.ndarray, np.ndarray | None]:
    """(N, 3) x, y, z (missing z is 0) and the visibilities, or None when there are none."""
    points = np.array(
        [[float(m.fields.get(axis, ["0"])[0]) for axis in "xyz"] for m in landmarks], dtype=float
    ).reshape(-1, 3)
    if not all("visibility" in m.fields for m in landmarks):
        return points, None
    visibility = np.array([float(m.fields["visibility"][0]) for m in landmarks])
    # Holistic results store logits rather than probabilities; squash them.
    if ((visibility < 0) | (visibility > 1)).any():
        visibility = 1.0 / (1.0 + np.exp(-visibility))
    return points, visibility


def _skeleton(message: _Message, world: _Message | None, handedness: str | None, what: str) -> Skeleton:
    points, visibility = _landmarks(message.all("landmark"))
    layout = _LAYOUTS.get(len(points))
    if layout is None:
        raise ValueError(f"{what} has {len(points)} landmarks; expected 21 (hand) or 33 (pose)")
    world_points = None if world is None else _landmarks(world.all("landmark"))[0]
    if world_points is not None and world_points.shape != points.shape:
        raise ValueError(f"{what} has {len(points)} landmarks but its world landmarks {len(world_points)}")
    return Skeleton(
        layout=layout,
        points=points,
        scores=np.ones(len(points)) if visibility is None else visibility,
        world=world_points,
        handedness=handedness,
    )


def _person_side(classifications: _Message | None, mirrored: bool) -> str | None:
    if classifications is None:
        return None
    labels = [c.fields["label"][0] for c in classifications.all("classification") if "label" in c.fields]
    if not labels:
        return None
    side = labels[0].lower()
    if mirrored or side not in ("left", "right"):
        return side
    return "left" if side == "right" else "right"


def _skeletons(root: _Message, mirrored: bool) -> list[Skeleton]:
    if root.all("landmark"):
        return [_skeleton(root, None, None, "the landmark list")]
    hands = root.all("landmarks")
    labels = root.all("classifications")
    worlds = root.all("world_landmarks")
    found = [
        _skeleton(
            hand,
            worlds[i] if i < len(worlds) else None,
            _person_side(labels[i] if i < len(labels) else None, mirrored),
            f"landmarks block {i}",
        )
        for i, hand in enumerate(hands)
    ]
    for name, handedness in _HOLISTIC.items():
        for message in root.all(name):
            world = root.all(name.replace("_landmarks", "_world_landmarks"))
            found.append(_skeleton(message, world[0] if world else None, handedness, name))
    skipped = {key for key, _ in root.children} - {"landmarks", "classifications", "world_landmarks"}
    skipped -= {*_HOLISTIC, *(n.replace("_landmarks", "_world_landmarks") for n in _HOLISTIC)}
    if skipped:
        logger.debug("skipped messages without a wigwag layout: %s", ", ".join(sorted(skipped)))
    return found


def read_landmarks_text(path: str | Path, *, mirrored: bool = False) -> list[Skeleton]:
    """Every hand (MP_HAND21) and pose (MP_POSE33) in a MediaPipe protobuf text file.

    Points are MediaPipe's normalised x, y (0..1, y down) and relative z; ``image_size`` is
    None since the files do not say it. ``handedness`` is the person's own hand, lower case,
    as :class:`~wigwag.estimators.mediapipe_solutions.MediaPipeHands` gives it: MediaPipe's
    classifier labels hands as if the image were a mirrored selfie, so its label is swapped
    unless ``mirrored`` (the photo was flipped). A holistic result's ``left_hand`` is
    already the person's left (its wrist is the pose's left wrist) and is kept. A bare
    landmark list has no handedness (None). Scores are the landmarks' visibility where the
    file gives one (holistic logits turned into probabilities), else 1.0. Raises
    :class:`SourceError` naming the file when it cannot be read or parsed, or a landmark
    list is neither 21 nor 33 points long.
    """
    path = Path(path)
    # MediaPipe's expected outputs are a few kB; a configuration's limit is ample.
    text = read_user_text(path, what="MediaPipe landmarks", max_bytes=MAX_CONFIG_BYTES, error=SourceError)
    try:
        return _skeletons(_parse(text), mirrored)
    except ValueError as err:
        raise SourceError(f"{path}: not a MediaPipe landmarks text file: {err}") from err
