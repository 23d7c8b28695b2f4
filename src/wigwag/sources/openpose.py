"""OpenPose ``--write_json`` folders: one ``*_keypoints.json`` per frame, keypoints in pixels.

Frame files come from another program and may be damaged (a write cut short, a disk
error, a hand-edited file). The rule is to keep going through bad data when what is bad can
be told apart from what is good, and to stop with an error naming the file when it cannot:

- **The file as a whole** is unreadable, no regular file (a pipe, a device), larger than
  :data:`MAX_FRAME_BYTES`, not UTF-8, not JSON (a truncated write), not a
  JSON object, or has no ``people`` list: :class:`SourceError` naming the file. Nothing in
  it can be trusted, so the run stops there rather than guess.
- **3D keypoints** (``pose_keypoints_3d``, OpenPose's ``--3d``: x, y, z, confidence) become
  the pose's world landmarks, which body-frame arm angles use; a damaged 3D list is
  skipped with a warning and the 2D pose kept.
- **One keypoint list** of a person (``pose_keypoints_2d``, ``hand_left_keypoints_2d``,
  ``hand_right_keypoints_2d``) is not a flat list of numbers (a string, a nested list,
  ``true``...) or has the wrong length (a pose needs 75 values for BODY_25 or 54 for COCO,
  a hand 63), or the ``people`` entry is not an object at all: that list (or that entry)
  is skipped with a warning naming the file and the person, and the rest of the frame is
  kept. A list that is missing, ``null`` or empty means nothing was detected.
- **One keypoint** has a NaN or infinite x, y or confidence, a coordinate beyond
  :data:`MAX_PIXELS`, or a confidence of 0 or less: that joint is missing (a NaN point,
  score 0), exactly like a joint OpenPose did not detect. Recognizers treat missing joints
  as unknown, so no command is ever made from them, and the image-size guess never sees them.

A source logs its first :data:`MAX_WARNINGS` skipped lists at WARNING and the rest at DEBUG,
then a count when it closes, so that a folder of damaged files does not flood the log.
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from wigwag.errors import SourceError
from wigwag.skeletons import BODY25, COCO18, MP_HAND21
from wigwag.sources.base import SourceBase
from wigwag.types import Frame, Layout, Skeleton
from wigwag.user_files import read_user_bytes

__all__ = [
    "COMMON_RESOLUTIONS",
    "MAX_FRAME_BYTES",
    "MAX_PIXELS",
    "MAX_WARNINGS",
    "FrameKeypoints",
    "OpenPoseSource",
    "guess_image_size",
    "read_frame_file",
    "read_hand_keypoints",
    "read_keypoints_file",
]

logger = logging.getLogger(__name__)

#: Candidate (width, height) for the guess, smallest first.
COMMON_RESOLUTIONS: tuple[tuple[int, int], ...] = ((640, 480), (1280, 720), (1920, 1080), (3840, 2160))

#: Coordinates beyond this many pixels (either way) are no image's: the joint is missing.
MAX_PIXELS = 100_000.0
#: Largest frame file read, in bytes. A person with 3D pose, both hands and face is about
#: 4.7 kB of OpenPose JSON, so a crowd of 890 fits; reading a frame of this size took
#: 0.2 s, where a 112 MB one took over 20 s.
MAX_FRAME_BYTES = 4 * 1024 * 1024
#: Skipped keypoint lists a source reports at WARNING before it turns to DEBUG.
MAX_WARNINGS = 10

_LAYOUTS: dict[int, Layout] = {len(BODY25): BODY25, len(COCO18): COCO18}
_POSE_KEY = "pose_keypoints_2d"
#: OpenPose's ``--3d`` output: x, y, z and a confidence per keypoint, beside the 2D list.
_POSE_3D_KEY = "pose_keypoints_3d"
_HAND_KEYS = {"left": "hand_left_keypoints_2d", "right": "hand_right_keypoints_2d"}
_HAND_VALUES = 3 * len(MP_HAND21)


@dataclass
class FrameKeypoints:
    """What one frame file holds: each person's pose (J, 3) and each detected hand as
    (side, (21, 3)), x and y in pixels then confidence; ``worlds`` holds, for each pose,
    its 3D keypoints (J, 3), NaN where missing, when the file has ``pose_keypoints_3d``
    (else None); ``problems`` says what was skipped."""

    poses: list[np.ndarray] = field(default_factory=list)
    worlds: list[np.ndarray | None] = field(default_factory=list)
    hands: list[tuple[str, np.ndarray]] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)


def read_frame_file(path: Path) -> FrameKeypoints:
    """Every person's pose and hands in one frame file (see the module docstring for what
    is skipped, and what is an error).

    Raises :class:`SourceError` naming the file when it is not OpenPose JSON at all.
    """
    raw = read_user_bytes(path, what="OpenPose frame", max_bytes=MAX_FRAME_BYTES, error=SourceError)
    try:
        data = json.loads(raw.decode("utf-8-sig"))
    except (ValueError, RecursionError) as err:  # UnicodeDecodeError is a ValueError
        raise SourceError(f"{path}: not an OpenPose keypoints file: {type(err).__name__}: {err}") from err
    people = data.get("people") if isinstance(data, dict) else None
    if not isinstance(people, list):
        found = "no 'people' list" if isinstance(data, dict) else f"a JSON {type(data).__name__}"
        raise SourceError(f"{path}: not an OpenPose keypoints file: {found}")
    frame = FrameKeypoints()
    for i, person in enumerate(people):
        if not isinstance(person, dict):
            frame.problems.append(
                f"{path}: person {i} is a JSON {type(person).__name__}, not an object; skipped"
            )
            continue
        pose = _keypoints(person.get(_POSE_KEY))
        if isinstance(pose, str):
            frame.problems.append(f"{path}: person {i}: {_POSE_KEY} {pose}; skipped")
        elif pose is not None:
            if len(pose) not in _LAYOUTS:
                frame.problems.append(
                    f"{path}: person {i}: {_POSE_KEY} has {3 * len(pose)} values; "
                    "expected 75 (BODY_25) or 54 (COCO); skipped"
                )
            else:
                frame.poses.append(pose)
                frame.worlds.append(_world(person.get(_POSE_3D_KEY), len(pose), path, i, frame.problems))
        for side, key in _HAND_KEYS.items():
            hand = _keypoints(person.get(key))
            if isinstance(hand, str):
                frame.problems.append(f"{path}: person {i}: {key} {hand}; skipped")
            elif hand is not None:
                if len(hand) != len(MP_HAND21):
                    frame.problems.append(
                        f"{path}: person {i}: {key} has {3 * len(hand)} values; "
                        f"expected {_HAND_VALUES}; skipped"
                    )
                elif (hand[:, 2] > 0).any():  # a hand with no detected keypoint is no hand
                    frame.hands.append((side, hand))
    return frame


def _keypoints(values: object) -> np.ndarray | str | None:
    """A keypoint list as (J, 3) x, y, confidence with unusable joints zeroed; None for no
    detection; a string saying what is wrong when it is not a list of (x, y, c) numbers."""
    if values is None or values == []:
        return None
    if not isinstance(values, list):
        return f"is a JSON {type(values).__name__}, not a list"
    # type(), not isinstance(): JSON true/false are bools, which are ints to isinstance.
    if not all(type(v) in (int, float) for v in values):
        return "holds something other than numbers"
    if len(values) % 3:
        return f"has {len(values)} values, not a whole number of (x, y, confidence)"
    try:
        flat = np.array(values, dtype=float)
    except OverflowError:  # an integer too big for a float: as good as infinite
        flat = np.array([_to_float(v) for v in values])
    keypoints = flat.reshape(-1, 3)
    with np.errstate(invalid="ignore"):
        unusable = ~np.isfinite(keypoints).all(axis=1) | (np.abs(keypoints[:, :2]) > MAX_PIXELS).any(axis=1)
    keypoints[unusable] = 0.0  # confidence 0: missing, as OpenPose writes an undetected joint
    return keypoints


def _world(values: object, joints: int, path: Path, person: int, problems: list[str]) -> np.ndarray | None:
    """A person's ``pose_keypoints_3d`` as (J, 3), NaN where missing; None when absent or
    unusable (a problem is noted: the 2D pose is kept)."""
    if values is None or values == []:
        return None
    if not isinstance(values, list) or not all(type(v) in (int, float) for v in values):
        problems.append(f"{path}: person {person}: {_POSE_3D_KEY} is not a list of numbers; 3D skipped")
        return None
    if len(values) != 4 * joints:
        problems.append(
            f"{path}: person {person}: {_POSE_3D_KEY} has {len(values)} values, not {4 * joints}; 3D skipped"
        )
        return None
    with np.errstate(over="ignore", invalid="ignore"):
        flat = np.array([_to_float(v) for v in values], dtype=float).reshape(joints, 4)
        missing = ~np.isfinite(flat).all(axis=1) | (flat[:, 3] <= 0)
    xyz = flat[:, :3]
    xyz[missing] = np.nan
    return xyz


def _to_float(value: float) -> float:
    try:
        return float(value)
    except OverflowError:
        return math.inf


def read_keypoints_file(path: Path) -> list[np.ndarray]:
    """Each person's ``pose_keypoints_2d`` as a (J, 3) array of x, y (pixels) and confidence.

    Unusable lists are skipped with a warning; raises :class:`SourceError` naming the file
    when it is not OpenPose JSON at all.
    """
    return _read_warning(path).poses


def read_hand_keypoints(path: Path) -> list[tuple[str, np.ndarray]]:
    """Each detected hand (``--hand`` output) as (side, (21, 3) x, y in pixels and
    confidence); the side is the person's own. Hands with no detected keypoint are left out.

    OpenPose's 21 hand keypoints are in MediaPipe's order (wrist, then four per finger).
    Unusable lists are skipped with a warning; raises :class:`SourceError` naming the file
    when it is not OpenPose JSON at all.
    """
    return _read_warning(path).hands


def _read_warning(path: Path) -> FrameKeypoints:
    """:func:`read_frame_file`, each of its problems logged as a warning."""
    frame = read_frame_file(path)
    for problem in frame.problems:
        logger.warning("%s", problem)
    return frame


def guess_image_size(people: list[np.ndarray]) -> tuple[int, int]:
    """The smallest common resolution holding every detected keypoint of ``people``."""
    detected = np.concatenate([p[p[:, 2] > 0, :2] for p in people])
    max_x, max_y = detected.max(axis=0) if len(detected) else (0.0, 0.0)
    for width, height in COMMON_RESOLUTIONS:
        if max_x <= width and max_y <= height:
            return width, height
    return math.ceil(max_x), math.ceil(max_y)


class OpenPoseSource(SourceBase):
    """Frames of an OpenPose JSON folder, sorted by file name; t = index / fps.

    Frames carry ``skeletons`` (every person listed, BODY25 or COCO18 layout, then every
    detected hand as MP_HAND21 with its side) and no image.
    Keypoints are normalised by ``image_size`` (width, height), the size of the images
    OpenPose saw; when not given it is guessed from the first file with a detected
    keypoint and logged. Undetected keypoints (confidence 0) are NaN; z is 0. Damaged
    files are handled as the module docstring says.
    """

    keypoints = True

    def __init__(self, folder: Path, *, fps: float = 30.0, image_size: tuple[int, int] | None = None) -> None:
        self.name = str(folder)
        self.fps: float | None = fps
        self._rate = fps
        self._files = sorted(folder.glob("*_keypoints.json"))
        self.frame_count = len(self._files)
        if not self._files:
            raise SourceError(f"{folder}: no *_keypoints.json files")
        self._next = 0
        self._skipped = 0
        self.image_size = image_size or self._guess_size()

    def _guess_size(self) -> tuple[int, int] | None:
        for path in self._files:
            frame = read_frame_file(path)
            people = frame.poses + [k for _, k in frame.hands]
            if any((p[:, 2] > 0).any() for p in people):
                size = guess_image_size(people)
                logger.info("%s: no image_size given; guessed %dx%d from %s", self.name, *size, path.name)
                return size
        return None  # nobody in any file: no keypoint will ever need normalising

    def _skeleton(
        self, keypoints: np.ndarray, *, handedness: str | None = None, world: np.ndarray | None = None
    ) -> Skeleton:
        missing = keypoints[:, 2] <= 0
        points = np.zeros((len(keypoints), 3))
        # image_size is None only when no file has a detected keypoint, so all are NaN anyway.
        points[:, :2] = keypoints[:, :2] / np.asarray(self.image_size or (1, 1), dtype=float)
        points[missing] = np.nan
        return Skeleton(
            layout=MP_HAND21 if handedness is not None else _LAYOUTS[len(keypoints)],
            points=points,
            scores=np.where(missing, 0.0, keypoints[:, 2]),
            handedness=handedness,
            image_size=self.image_size,
            world=world,
        )

    def _report(self, problems: list[str]) -> None:
        for problem in problems:
            self._skipped += 1
            if self._skipped <= MAX_WARNINGS:
                logger.warning("%s", problem)
                if self._skipped == MAX_WARNINGS:
                    logger.warning("%s: further skipped keypoint lists are logged at DEBUG level", self.name)
            else:
                logger.debug("%s", problem)

    def read(self) -> Frame | None:
        if self._next >= len(self._files):
            return None
        index = self._next
        self._next += 1
        frame = read_frame_file(self._files[index])
        self._report(frame.problems)
        hands = [self._skeleton(k, handedness=side) for side, k in frame.hands]
        poses = (self._skeleton(p, world=w) for p, w in zip(frame.poses, frame.worlds, strict=True))
        skeletons = (*poses, *hands)
        return Frame(t=index / self._rate, index=index, skeletons=skeletons, source=self.name)

    def close(self) -> None:
        if self._skipped:
            logger.warning("%s: %d unusable keypoint lists were skipped", self.name, self._skipped)
            self._skipped = 0
        self._next = len(self._files)
