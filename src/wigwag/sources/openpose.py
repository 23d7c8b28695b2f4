"""OpenPose ``--write_json`` folders: one ``*_keypoints.json`` per frame, keypoints in pixels."""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path

import numpy as np

from wigwag.errors import SourceError
from wigwag.skeletons import BODY25, COCO18, MP_HAND21
from wigwag.sources.base import SourceBase
from wigwag.types import Frame, Layout, Skeleton

__all__ = [
    "COMMON_RESOLUTIONS",
    "OpenPoseSource",
    "guess_image_size",
    "read_hand_keypoints",
    "read_keypoints_file",
]

logger = logging.getLogger(__name__)

#: Candidate (width, height) for the guess, smallest first.
COMMON_RESOLUTIONS: tuple[tuple[int, int], ...] = ((640, 480), (1280, 720), (1920, 1080), (3840, 2160))

_LAYOUTS: dict[int, Layout] = {len(BODY25): BODY25, len(COCO18): COCO18}


def read_keypoints_file(path: Path) -> list[np.ndarray]:
    """Each person's ``pose_keypoints_2d`` as a (J, 3) array of x, y (pixels) and confidence.

    Raises :class:`SourceError` naming the file when it is not OpenPose JSON or a person
    has a keypoint count other than 25 (BODY_25) or 18 (COCO).
    """
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        # A person seen only by the hand detector has an empty pose list.
        people = [np.asarray(person.get("pose_keypoints_2d") or [], dtype=float) for person in data["people"]]
    except (OSError, ValueError, TypeError, KeyError) as err:
        raise SourceError(f"{path}: not an OpenPose keypoints file: {type(err).__name__}: {err}") from err
    arrays = []
    for i, flat in enumerate(people):
        if not flat.size:
            continue
        if flat.ndim != 1 or len(flat) % 3 or len(flat) // 3 not in _LAYOUTS:
            raise SourceError(
                f"{path}: person {i} has {flat.size} pose_keypoints_2d values; "
                "expected 75 (BODY_25) or 54 (COCO)"
            )
        arrays.append(flat.reshape(-1, 3))
    return arrays


_HAND_KEYS = {"left": "hand_left_keypoints_2d", "right": "hand_right_keypoints_2d"}


def read_hand_keypoints(path: Path) -> list[tuple[str, np.ndarray]]:
    """Each detected hand (``--hand`` output) as (side, (21, 3) x, y in pixels and
    confidence); the side is the person's own. Hands with no detected keypoint are left out.

    OpenPose's 21 hand keypoints are in MediaPipe's order (wrist, then four per finger).
    Raises :class:`SourceError` naming the file for a hand without 63 values.
    """
    try:
        people = json.loads(path.read_text(encoding="utf-8"))["people"]
        hands = [(side, person.get(key) or []) for person in people for side, key in _HAND_KEYS.items()]
    except (OSError, ValueError, TypeError, KeyError, AttributeError) as err:
        raise SourceError(f"{path}: not an OpenPose keypoints file: {type(err).__name__}: {err}") from err
    found = []
    for side, values in hands:
        flat = np.asarray(values, dtype=float)
        if not flat.size:
            continue
        if flat.shape != (63,):
            raise SourceError(f"{path}: a {side} hand has {flat.size} values; expected 63 (21 keypoints)")
        keypoints = flat.reshape(21, 3)
        if (keypoints[:, 2] > 0).any():
            found.append((side, keypoints))
    return found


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
    keypoint and logged. Undetected keypoints (confidence 0) are NaN; z is 0.
    """

    def __init__(self, folder: Path, *, fps: float = 30.0, image_size: tuple[int, int] | None = None) -> None:
        self.name = str(folder)
        self.fps: float | None = fps
        self._rate = fps
        self._files = sorted(folder.glob("*_keypoints.json"))
        if not self._files:
            raise SourceError(f"{folder}: no *_keypoints.json files")
        self._next = 0
        self.image_size = image_size or self._guess_size()

    def _guess_size(self) -> tuple[int, int] | None:
        for path in self._files:
            people = read_keypoints_file(path) + [k for _, k in read_hand_keypoints(path)]
            if any((p[:, 2] > 0).any() for p in people):
                size = guess_image_size(people)
                logger.info("%s: no image_size given; guessed %dx%d from %s", self.name, *size, path.name)
                return size
        return None  # nobody in any file: no keypoint will ever need normalising

    def _skeleton(self, keypoints: np.ndarray, *, handedness: str | None = None) -> Skeleton:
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
        )

    def read(self) -> Frame | None:
        if self._next >= len(self._files):
            return None
        index = self._next
        self._next += 1
        people = read_keypoints_file(self._files[index])
        hands = [self._skeleton(k, handedness=side) for side, k in read_hand_keypoints(self._files[index])]
        skeletons = (*(self._skeleton(p) for p in people), *hands)
        return Frame(t=index / self._rate, index=index, skeletons=skeletons, source=self.name)

    def close(self) -> None:
        self._next = len(self._files)
