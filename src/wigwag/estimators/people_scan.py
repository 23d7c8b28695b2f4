"""Finding the smaller, farther people for :class:`~wigwag.estimators.multi_pose.MultiPose`.

MediaPipe's pose detector is made for one person near the camera: on a whole 1280x720
street frame letterboxed to 224 pixels a walker 150 pixels tall is 26 pixels high, and it
finds nobody that small. Looked at through overlapping squares of a half and a third of the
frame's short side (:func:`tile_views`), the same walker is 93 and 140 pixels high.

Each tile also sees parts of people: a near person's head, arm or hand in a tile of their
own can be taken for a small whole person, and the landmark model then fits a second,
smaller skeleton onto the first person. The detector's boxes cannot tell those apart (a
part's box is not where the person's is), so the check is made on the landmark model's
answer (:func:`is_part_of`): a skeleton whose shoulders and hips lie on a kept skeleton's
(also left for right, as the model may see a back as a front), or that is clearly smaller
and lies inside a kept skeleton's seen points, is that person's again.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from wigwag.types import Skeleton

__all__ = [
    "SCAN_CONFIDENCE",
    "SCAN_FRACTIONS",
    "TileSweep",
    "is_part_of",
    "seen_box",
    "tile_views",
]

#: The tiles' sides, as parts of the frame's short side.
SCAN_FRACTIONS = (1 / 2, 1 / 3)
#: The detector's score a person in a tile needs (0.5 on the whole frame): a tile shows more
#: parts of people (heads, hands) that score like small whole ones. Of the COCO photos' people
#: 0.5 found 0.69 with 0.60 false people a photo, 0.7 0.655 with 0.10, 0.75 0.60 with 0.05
#: (benchmarks/eval_people.py; photos and street frames together: 0.032 false people a frame).
SCAN_CONFIDENCE = 0.75
#: Neighbouring tiles overlap by this part of their side, so that a person cut by one tile's
#: edge is whole in the next.
TILE_OVERLAP = 0.5
_SEEN = 0.5  # the visibility above which MediaPipe's own drawing shows a point
_TORSO = (11, 12, 23, 24)  # MP_POSE33: left and right shoulder, left and right hip
_TORSO_MIRRORED = (12, 11, 24, 23)
#: Torsos closer than this part of the larger person's ROI (median of the four joints) are one.
SAME_TORSO = 0.15
#: A skeleton whose seen points lie this much inside a larger one's, and whose ROI is smaller
#: than :data:`SMALLER` of that one's, is a part of it.
INSIDE = 0.8
SMALLER = 0.7
#: A tile's look is kept at this part of its side (a 240-pixel tile as 30x30) to tell whether
#: its pixels changed since the detector last looked at it.
THUMBNAIL = 1 / 8
#: A thumbnail pixel changed when it moved by more than this many levels (of 255) in any
#: colour; a tile changed when more than :data:`CHANGED_SHARE` of its thumbnail pixels did.
CHANGED_LEVEL = 16
CHANGED_SHARE = 0.01
#: A tile lying this much inside a tracked person's seen points can only show that person.
COVERED = 0.9


def tile_views(
    width: int, height: int, fractions: tuple[float, ...] = SCAN_FRACTIONS
) -> list[tuple[int, int, int]]:
    """Overlapping squares, (left, top, side) in pixels, for each of ``fractions`` of the short
    side, row by row; the last column and row end on the frame's edge."""
    views: list[tuple[int, int, int]] = []
    for fraction in fractions:
        side = round(min(width, height) * fraction)
        if side < 8 or not fraction < 1:
            continue
        stride = max(1, int(side * (1 - TILE_OVERLAP)))
        lefts, tops = _steps(width - side, stride), _steps(height - side, stride)
        views += [(left, top, side) for top in tops for left in lefts]
    return views


def _steps(span: int, stride: int) -> list[int]:
    steps = list(range(0, span + 1, stride))
    if steps[-1] != span:
        steps.append(span)
    return steps


def seen_box(skeleton: Skeleton, scale: np.ndarray) -> tuple[float, float, float, float]:
    """The box (pixels) of the points the model deems visible; of all finite ones when fewer
    than two are."""
    xy = skeleton.points[:, :2] * scale
    finite = np.isfinite(xy).all(axis=1)
    seen = finite & (skeleton.scores > _SEEN)
    chosen = xy[seen] if seen.sum() >= 2 else xy[finite]
    if not len(chosen):
        return (0.0, 0.0, 0.0, 0.0)
    low, high = chosen.min(axis=0), chosen.max(axis=0)
    return float(low[0]), float(low[1]), float(high[0]), float(high[1])


def is_part_of(new: Skeleton, new_size: float, kept: Skeleton, kept_size: float) -> bool:
    """Whether ``new`` (its ROI ``new_size`` pixels) is ``kept``'s person seen again: their
    torsos coincide (or coincide left for right), or ``new`` is clearly smaller and its seen
    points lie inside ``kept``'s."""
    scale = np.asarray(new.pixel_scale(), dtype=float)
    reach = SAME_TORSO * max(new_size, kept_size)
    torso = new.points[list(_TORSO), :2] * scale
    for joints in (_TORSO, _TORSO_MIRRORED):
        apart = np.linalg.norm(torso - kept.points[list(joints), :2] * scale, axis=1)
        if np.isfinite(apart).all() and float(np.median(apart)) < reach:
            return True
    if not new_size < SMALLER * kept_size:
        return False
    inner, outer = seen_box(new, scale), seen_box(kept, scale)
    width = min(inner[2], outer[2]) - max(inner[0], outer[0])
    height = min(inner[3], outer[3]) - max(inner[1], outer[1])
    area = (inner[2] - inner[0]) * (inner[3] - inner[1])
    return bool(width > 0 and height > 0 and width * height > INSIDE * max(area, 1e-9))


Box = tuple[float, float, float, float]


class TileSweep:
    """Which tiles (:func:`tile_views` of ``fractions``) the detector looks at: all of them on
    a video's first frame, then the next in turn each time :meth:`next_due` is asked, unless
    the detector would only see again what it saw last time there:

    - the tile's pixels have not changed since it last looked (a thumbnail compared, tens of
      microseconds): a newcomer has to move into view, and the detector gives the same
      answer on the same pixels;
    - the tile lies inside a tracked person's seen points (:data:`COVERED`): it can only show
      a part of that person, which :func:`is_part_of` would reject after two landmark runs.

    A skipped turn costs nothing; the sweep goes on at its pace, so a changed tile is looked
    at as soon as before. :meth:`forget` (a person was lost) makes every tile due again.
    """

    def __init__(self, fractions: tuple[float, ...] = SCAN_FRACTIONS) -> None:
        self.fractions = tuple(fractions)
        self.tiles: list[tuple[int, int, int]] = []
        self.skipped_unchanged = self.skipped_covered = 0
        self._size = (0, 0)
        self._turn = 0
        self._looks: dict[int, np.ndarray] = {}

    def all_tiles(self, rgb: np.ndarray, *, remember: bool = True) -> list[tuple[int, int, int]]:
        """Every tile of ``rgb``, remembered as looked at now unless not ``remember``."""
        self._fit(rgb)
        if remember:
            self._looks = {index: self._look(rgb, index) for index in range(len(self.tiles))}
        return list(self.tiles)

    def next_due(self, rgb: np.ndarray, tracked: Sequence[Skeleton]) -> list[tuple[int, int, int]]:
        """The next tile in turn, or none when it shows nothing new: its pixels unchanged, or
        it lies inside one of the ``tracked`` people's seen points."""
        self._fit(rgb)
        if not self.tiles:
            return []
        index = self._turn % len(self.tiles)
        self._turn += 1
        left, top, side = self.tiles[index]
        scale = np.array(rgb.shape[1::-1], dtype=float)
        tile = (left, top, left + side, top + side)
        if any(_inside(tile, seen_box(skeleton, scale)) >= COVERED for skeleton in tracked):
            self.skipped_covered += 1
            return []
        look, last = self._look(rgb, index), self._looks.get(index)
        if last is not None and not _changed(look, last):
            self.skipped_unchanged += 1
            return []
        self._looks[index] = look
        return [self.tiles[index]]

    def forget(self) -> None:
        """Look at every tile again in its turn, changed or not."""
        self._looks.clear()

    def _fit(self, rgb: np.ndarray) -> None:
        height, width = rgb.shape[:2]
        if (width, height) != self._size:
            self._size, self.tiles = (width, height), tile_views(width, height, self.fractions)
            self._looks.clear()

    def _look(self, rgb: np.ndarray, index: int) -> np.ndarray:
        left, top, side = self.tiles[index]
        small = max(1, round(side * THUMBNAIL))
        part = rgb[top : top + side, left : left + side]
        return np.asarray(cv2.resize(part, (small, small), interpolation=cv2.INTER_AREA), dtype=np.int16)


def _changed(look: np.ndarray, last: np.ndarray) -> bool:
    if look.shape != last.shape:
        return True
    moved = np.abs(look - last) > CHANGED_LEVEL
    return bool((moved.any(axis=-1) if moved.ndim == 3 else moved).mean() > CHANGED_SHARE)


def _inside(box: Box, outer: Box) -> float:
    """The part of ``box``'s area that lies inside ``outer``."""
    width = min(box[2], outer[2]) - max(box[0], outer[0])
    height = min(box[3], outer[3]) - max(box[1], outer[1])
    area = (box[2] - box[0]) * (box[3] - box[1])
    return max(width, 0.0) * max(height, 0.0) / max(area, 1e-9)
