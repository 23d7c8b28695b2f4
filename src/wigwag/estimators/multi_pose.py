"""Several people per frame: MediaPipe's own pose models, run per person through ai-edge-litert.

MediaPipe Pose (:class:`~wigwag.estimators.mediapipe_solutions.MediaPipePose`) follows one
person. :class:`MultiPose` runs the two models that graph runs, taken from inside the
``mediapipe==0.10.21`` wheel (nothing is downloaded), through the ``ai-edge-litert`` TFLite
runtime, with the graph's pre- and post-processing (``pose_detection_cpu``,
``pose_detection_to_roi``, ``pose_landmark_by_roi_cpu``, ``pose_landmarks_to_roi``):

- the detector (224x224, letterboxed) on the whole frame and on tiles (people_scan.py) gives
  boxes and keypoints; after weighted non-maximum suppression, each person's region of
  interest (ROI) is a square turned so the body stands upright, centred on the hips;
- the landmark model (256x256) on each ROI's warped crop gives 39 points (33 of the layout
  and two that place the next frame's ROI), a pose flag and metric world points;
- in a video, each person's next ROI comes from their landmarks, as MediaPipe tracks one
  person; the detector runs again every ``detect_every`` frames, or when a person is lost,
  to find newcomers (a detection overlapping a tracked person is that person).

Cost: the landmark model per person is most of it. The tracker's operator (:meth:`follow`;
else the largest, the nearest) is updated every frame; the others share ``others_budget``
landmark runs a frame (a third: one other every third frame, two each every sixth),
staggered, at most every ``others_every`` frames, their last skeleton carried between: only
the operator commands, and the tracker needs the others' positions, not their every frame.
"""

from __future__ import annotations

import importlib.util
import logging
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from wigwag.errors import ConfigError
from wigwag.estimators.follow import followed_index
from wigwag.estimators.mediapipe_solutions import MediaPipePose, _RgbAhead, checked_image
from wigwag.estimators.operator_search import OperatorSearch
from wigwag.estimators.people_scan import SCAN_CONFIDENCE, SCAN_FRACTIONS, TileSweep, is_part_of
from wigwag.skeletons import MP_POSE33
from wigwag.types import Frame, Skeleton

__all__ = [
    "MAX_PEOPLE",
    "MultiPose",
    "PersonRoi",
    "pose_estimator",
    "refine_from_heatmap",
    "ssd_anchors",
    "weighted_nms",
]

logger = logging.getLogger(__name__)

#: The most people ``max_people`` may ask for: a street frame holds 9-15 (the others share a
#: budget of landmark runs, so more people do not cost more per frame).
MAX_PEOPLE = 16

_DETECTOR_SIZE = 224
_LANDMARK_SIZE = 256
_LANDMARKS = 39  # 33 of MP_POSE33, then the two that place the next ROI, then four unused
_HIP_CENTRE, _BODY_SCALE = 33, 34
# pose_detection_to_roi and pose_landmarks_to_roi enlarge a person's square by 1.25, the
# margin the landmark model was trained with. (A pose_landmarks_to_roi.pbtxt on GitHub says
# 1.5; the graph compiled into the 0.10.21 wheel holds 1.25 twice beside its name and no 1.5,
# and with 1.5 a tracked close-up grew 10-20 % a frame until lost.)
_MARGIN = 1.25
_NMS_IOU = 0.3
_HEATMAP_KERNEL = 7
_HEATMAP_MIN_CONFIDENCE = 0.5
# Two ROIs centred (on the hips) closer than this part of their size are one person's:
# people side by side, even hugging, stand further apart than that.
_SAME_PLACE = 0.15
# Two tracks whose points lie this close (median, part of the ROI) have come onto one person.
_SAME_POSE = 0.05
_SEEN = 0.5  # the visibility above which MediaPipe's own drawing shows a point
# Another person becomes the first (updated every frame) when their ROI is this much larger.
_NEW_FIRST = 1.2


def _model_path(folder: str, name: str) -> Path:
    spec = importlib.util.find_spec("mediapipe")
    if spec is None or spec.origin is None:
        raise ConfigError("--max-people above 1 needs the mediapipe package, which is not installed")
    path = Path(spec.origin).parent / "modules" / folder / name
    if not path.exists():
        raise ConfigError(f"--max-people above 1 needs {path}, which the installed mediapipe wheel lacks")
    return path


def _interpreter(path: Path) -> Any:
    try:
        from ai_edge_litert.interpreter import Interpreter
    except ImportError as err:
        raise ConfigError(
            "--max-people above 1 needs the ai-edge-litert package (a dependency of wigwag): "
            f"reinstall wigwag ({err})"
        ) from err
    # One thread: the machine's other core reads and decodes frames (sources/prefetch.py).
    interpreter = Interpreter(model_path=str(path), num_threads=1)
    interpreter.allocate_tensors()
    return interpreter


def _sigmoid(values: np.ndarray) -> np.ndarray:
    return np.asarray(1.0 / (1.0 + np.exp(-np.clip(values, -80.0, 80.0))))


def ssd_anchors() -> np.ndarray:
    """The detector's 2254 anchor centres (x, y), normalised, in its output order.

    ``SsdAnchorsCalculator`` with pose_detection_cpu's options: five layers of strides 8,
    16, 32, 32, 32 on a 224x224 input, two anchors a cell per layer (aspect ratio 1 and its
    interpolated scale), layers of one stride merged; fixed anchor size, so every anchor is
    1x1 and only the centres matter.
    """
    strides = (8, 16, 32, 32, 32)
    centres: list[np.ndarray] = []
    layer = 0
    while layer < len(strides):
        stride, per_cell = strides[layer], 0
        while layer < len(strides) and strides[layer] == stride:
            per_cell += 2
            layer += 1
        cells = math.ceil(_DETECTOR_SIZE / stride)
        grid = (np.arange(cells) + 0.5) / cells
        ys, xs = np.meshgrid(grid, grid, indexing="ij")
        cell_centres = np.stack([xs.ravel(), ys.ravel()], axis=1)
        centres.append(np.repeat(cell_centres, per_cell, axis=0))
    return np.concatenate(centres)


@dataclass(frozen=True)
class PersonRoi:
    """A person's square region in pixels: centre, side and rotation (radians, clockwise
    in the image, 0 when the body stands upright)."""

    x: float
    y: float
    size: float
    rotation: float

    @classmethod
    def from_alignment(cls, centre: np.ndarray, scale_point: np.ndarray, margin: float) -> PersonRoi:
        """MediaPipe's ``AlignmentPointsRectsCalculator`` then ``RectTransformationCalculator``:
        centred on ``centre``, side twice its distance to ``scale_point`` times ``margin``,
        turned so that ``scale_point`` is straight above ``centre``."""
        dx, dy = float(scale_point[0] - centre[0]), float(scale_point[1] - centre[1])
        angle = math.pi / 2 - math.atan2(-dy, dx)
        rotation = angle - 2 * math.pi * math.floor((angle + math.pi) / (2 * math.pi))
        size = 2.0 * math.hypot(dx, dy) * margin
        return cls(float(centre[0]), float(centre[1]), size, rotation)

    def corners(self) -> np.ndarray:
        """The crop's top-left, top-right and bottom-left corners in the image (pixels)."""
        cos, sin = math.cos(self.rotation), math.sin(self.rotation)
        across, down = np.array([cos, sin]), np.array([-sin, cos])
        centre, half = np.array([self.x, self.y]), self.size / 2
        top_left = centre - half * across - half * down
        return np.array([top_left, top_left + self.size * across, top_left + self.size * down])

    def iou(self, other: PersonRoi) -> float:
        """Overlap of the two squares, as if upright (their rotations are near alike)."""
        inter_w = min(self.x + self.size / 2, other.x + other.size / 2) - max(
            self.x - self.size / 2, other.x - other.size / 2
        )
        inter_h = min(self.y + self.size / 2, other.y + other.size / 2) - max(
            self.y - self.size / 2, other.y - other.size / 2
        )
        if inter_w <= 0 or inter_h <= 0:
            return 0.0
        inter = inter_w * inter_h
        return inter / (self.size**2 + other.size**2 - inter)

    def same_place(self, other: PersonRoi) -> bool:
        """Centred so close, for their size, that they are one person's."""
        return math.hypot(self.x - other.x, self.y - other.y) < _SAME_PLACE * max(self.size, other.size)

    def usable(self, width: int, height: int) -> bool:
        """Finite, of at least a few pixels, at most eight times the image, and over it (a
        person near the camera has their hips, the centre, far below the frame)."""
        values = (self.x, self.y, self.size, self.rotation)
        if not all(math.isfinite(v) for v in values) or not 8 <= self.size <= 8 * max(width, height):
            return False
        half = self.size / 2
        return -half < self.x < width + half and -half < self.y < height + half


def detector_views(width: int, height: int) -> list[tuple[int, int, int]]:
    """Where the detector looks, as (left, top, side) squares, side 0 for the whole frame:
    the whole frame, then, for a frame wider (or taller) than square, squares of its short
    side spread across it. Letterboxed to 224x224, a whole 1280x720 frame makes a person
    250 pixels tall 45 pixels high, too small for the detector (made for people near the
    camera); a 720x720 square makes them 78."""
    views = [(0, 0, 0)]
    side = min(width, height)
    count = math.ceil(max(width, height) / side) if side > 0 else 0
    if count > 1:
        for step in np.linspace(0, max(width, height) - side, count).astype(int):
            views.append((int(step), 0, side) if width > height else (0, int(step), side))
    return views


def _iou(boxes: np.ndarray, box: np.ndarray) -> np.ndarray:
    """IoU of each (x0, y0, x1, y1) row of ``boxes`` with ``box``."""
    inter_w = np.clip(np.minimum(boxes[:, 2], box[2]) - np.maximum(boxes[:, 0], box[0]), 0, None)
    inter_h = np.clip(np.minimum(boxes[:, 3], box[3]) - np.maximum(boxes[:, 1], box[1]), 0, None)
    inter = inter_w * inter_h
    areas = (boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1])
    area = (box[2] - box[0]) * (box[3] - box[1])
    return np.asarray(inter / np.maximum(areas + area - inter, 1e-9))


def weighted_nms(boxes: np.ndarray, keypoints: np.ndarray, scores: np.ndarray) -> list[np.ndarray]:
    """MediaPipe's ``WEIGHTED`` non-maximum suppression (IoU above 0.3 is one person): each
    kept person's keypoints (4, 2) are the score-weighted mean of their overlapping
    candidates', best-scoring person first."""
    order = np.argsort(-scores)
    remaining = order
    people: list[np.ndarray] = []
    while remaining.size:
        best = remaining[0]
        overlapping = _iou(boxes[remaining], boxes[best]) > _NMS_IOU
        members = remaining[overlapping]
        weights = scores[members][:, None, None]
        people.append(np.asarray((keypoints[members] * weights).sum(axis=0) / weights.sum()))
        remaining = remaining[~overlapping]
    return people


@dataclass
class _Person:
    """One tracked person: where to look next, and what they looked like last."""

    roi: PersonRoi
    skeleton: Skeleton | None = None
    updated: int = -1  # the frame it was last updated on


class MultiPose:
    """Up to ``max_people`` 33-point poses per frame, in ``MP_POSE33``, as MediaPipePose gives
    them: normalised (x, y, z), scores the visibility, world in metres about the hips.

    ``static_image_mode=True`` (unrelated photos) runs the detector on every image and
    tracks nothing. In a video the detector runs every ``detect_every`` frames and whenever
    nobody is tracked, and on one tile (``scan``) every ``scan_every``; the followed (else the
    largest) person is updated every frame, the others every :meth:`others_interval` frames
    (between, their last skeleton is given again). Landmarks are not smoothed across frames.
    """

    def __init__(
        self,
        *,
        max_people: int = 2,
        min_detection_confidence: float = 0.5,
        min_tracking_confidence: float = 0.5,
        static_image_mode: bool = False,
        detect_every: int = 10,
        others_every: int = 2,
        others_budget: float = 1 / 3,
        scan: tuple[float, ...] = SCAN_FRACTIONS,
        scan_every: int = 2,
        scan_confidence: float = SCAN_CONFIDENCE,
    ) -> None:
        if not 1 <= max_people <= MAX_PEOPLE:
            raise ConfigError(f"max_people must be 1..{MAX_PEOPLE}, got {max_people!r}")
        if min(detect_every, others_every, scan_every) < 1:
            raise ConfigError(
                "detect_every, others_every and scan_every must be >= 1, got "
                f"{detect_every}, {others_every}, {scan_every}"
            )
        if not others_budget > 0:
            raise ConfigError(f"others_budget must be above 0, got {others_budget!r}")
        self.others_budget = others_budget
        self.max_people = max_people
        self.min_detection_confidence = min_detection_confidence
        self.min_tracking_confidence = min_tracking_confidence
        self.static_image_mode = static_image_mode
        self.detect_every = detect_every
        self.others_every = others_every
        self.scan, self.scan_every = tuple(scan), scan_every
        self.scan_confidence = max(scan_confidence, min_detection_confidence)
        self._sweep = TileSweep(self.scan)
        self._operator: Skeleton | None = None
        self._search = OperatorSearch()  # where the operator was, while they are missing
        self._detector: Any = _interpreter(_model_path("pose_detection", "pose_detection.tflite"))
        self._landmarker: Any = _interpreter(_model_path("pose_landmark", "pose_landmark_full.tflite"))
        self._anchors = ssd_anchors()
        self._outputs = self._landmark_outputs()
        self._people: list[_Person] = []
        self._frames = 0
        self._detections = 0
        self._lost = True  # the first frame of a video is searched all over, as a photo is
        self._ahead = _RgbAhead()

    def _landmark_outputs(self) -> dict[str, int]:
        """The landmark model's output tensor indices by what they hold, told by shape."""
        by_shape = {tuple(d["shape"]): d["index"] for d in self._landmarker.get_output_details()}
        wanted = {
            "landmarks": (1, _LANDMARKS * 5),
            "flag": (1, 1),
            "heatmap": (1, 64, 64, _LANDMARKS),
            "world": (1, _LANDMARKS * 3),
        }
        missing = [name for name, shape in wanted.items() if shape not in by_shape]
        if missing:
            raise ConfigError(f"pose_landmark_full.tflite lacks outputs {missing}; shapes {list(by_shape)}")
        return {name: by_shape[shape] for name, shape in wanted.items()}

    def prepare(self, frame: Frame) -> None:
        """Convert ``frame``'s image to RGB now, on a read-ahead's thread."""
        self._ahead.put(frame)

    def estimate(self, frame: Frame) -> list[Skeleton]:
        if self._detector is None:
            raise ValueError("MultiPose: estimate() after close()")
        rgb = self._ahead.take(frame)
        rgb = _to_rgb(frame) if rgb is None else rgb
        if rgb is None:
            self._people = []
            return []
        count = self._frames
        self._frames += 1
        if self.static_image_mode:
            self._people = []
        views = self._views_due(rgb, count)
        if views:
            self._add_newcomers(rgb, self.detect(rgb, views), count, frame.size)
        self._search.run(self, rgb, frame, count)
        self._lost = self._update(rgb, count, frame.size)
        skeletons = [p.skeleton for p in self._people if p.skeleton is not None]
        return skeletons[: self.max_people]

    def _views_due(self, rgb: np.ndarray, count: int) -> list[tuple[int, int, int]]:
        """Where the detector looks this frame: every view and tile for a photo and the first
        frame of a video; every view after a person was lost (to find them again at once);
        else one view in turn, on every frame while nobody is tracked and every
        ``detect_every`` frames while somebody is, and every ``scan_every`` frames the next
        tile in turn unless it shows nothing new (:class:`TileSweep`): a steady cost."""
        views = detector_views(*rgb.shape[1::-1])
        if self.static_image_mode or count == 0:
            return views + self._sweep.all_tiles(rgb, remember=not self.static_image_mode)
        due = views if self._lost else []
        if self._lost:
            self._sweep.forget()
        if not due and (not self._people or count % self.detect_every == 0):
            self._detections += 1
            due = [views[(self._detections - 1) % len(views)]]
        if count % self.scan_every == 0:
            due += self._sweep.next_due(rgb, [p.skeleton for p in self._people if p.skeleton is not None])
        return due

    def detect(self, rgb: np.ndarray, views: list[tuple[int, int, int]] | None = None) -> list[PersonRoi]:
        """People's ROIs (pixels) in an RGB image, best detection first, from the detector on
        each of ``views`` (default :func:`detector_views`); one person seen in two views is
        given once."""
        rois: list[PersonRoi] = []
        for left, top, side in detector_views(*rgb.shape[1::-1]) if views is None else views:
            part = rgb if side == 0 else rgb[top : top + side, left : left + side]
            tile = 0 < side < min(rgb.shape[:2])
            for roi in self._detect_in(part, self.scan_confidence if tile else self.min_detection_confidence):
                moved = PersonRoi(roi.x + left, roi.y + top, roi.size, roi.rotation)
                if moved.usable(*rgb.shape[1::-1]) and not any(moved.same_place(o) for o in rois):
                    rois.append(moved)
        return rois

    def _detect_in(self, rgb: np.ndarray, threshold: float) -> list[PersonRoi]:
        """The detector on one (letterboxed) image: ROIs in its pixels of the people scored
        at least ``threshold``."""
        height, width = rgb.shape[:2]
        scale = _DETECTOR_SIZE / max(width, height)
        pad_x, pad_y = (_DETECTOR_SIZE - width * scale) / 2, (_DETECTOR_SIZE - height * scale) / 2
        letterbox = np.array([[scale, 0, pad_x], [0, scale, pad_y]])
        square = cv2.warpAffine(
            rgb, letterbox, (_DETECTOR_SIZE, _DETECTOR_SIZE), flags=cv2.INTER_LINEAR, borderValue=(0, 0, 0)
        )
        detector = self._detector
        detector.set_tensor(detector.get_input_details()[0]["index"], (square / np.float32(127.5) - 1)[None])
        detector.invoke()
        outputs = {tuple(d["shape"]): d["index"] for d in detector.get_output_details()}
        raw = detector.get_tensor(outputs[(1, len(self._anchors), 12)])[0]
        logits = detector.get_tensor(outputs[(1, len(self._anchors), 1)])[0, :, 0]
        scores = _sigmoid(np.clip(logits, -100.0, 100.0))
        keep = scores >= threshold
        if not keep.any():
            return []
        raw, scores, anchors = raw[keep], scores[keep], self._anchors[keep]
        centres = raw[:, :2] / _DETECTOR_SIZE + anchors
        half = raw[:, 2:4] / _DETECTOR_SIZE / 2
        boxes = np.concatenate([centres - half, centres + half], axis=1)
        keypoints = raw[:, 4:12].reshape(-1, 4, 2) / _DETECTOR_SIZE + anchors[:, None, :]
        # From the letterboxed square back to the image's pixels.
        return [
            PersonRoi.from_alignment(pixels[0], pixels[1], _MARGIN)
            for pixels in (
                (points * _DETECTOR_SIZE - [pad_x, pad_y]) / scale
                for points in weighted_nms(boxes, keypoints, scores)
            )
        ]

    def _add_newcomers(
        self, rgb: np.ndarray, rois: list[PersonRoi], count: int, size: tuple[int, int] | None
    ) -> None:
        """Track each detected person, largest first, while there is room, when the landmark
        model finds a person in their ROI twice (the second time in the ROI its first answer
        gives, as a tracked person's next frame would) and that person is not a tracked one
        or a part of one (:func:`~wigwag.estimators.people_scan.is_part_of`)."""
        height, width = rgb.shape[:2]
        for roi in sorted(rois, key=lambda roi: -roi.size):
            if len(self._people) >= self.max_people:
                break
            if any(roi.same_place(person.roi) for person in self._people):
                continue
            found = self.landmarks(rgb, roi, size)
            if found is None or not found[1].usable(width, height):
                continue
            skeleton, next_roi = found
            if self.landmarks(rgb, next_roi, size) is None:
                continue
            if not any(
                person.skeleton is not None
                and is_part_of(skeleton, roi.size, person.skeleton, person.roi.size)
                for person in self._people
            ):
                self._people.append(_Person(next_roi, skeleton, count))

    def _update(self, rgb: np.ndarray, count: int, size: tuple[int, int] | None) -> bool:
        """Run the landmark model for the people due this frame; drop the lost and the
        duplicates (two tracks that came onto one person). True when somebody was lost."""
        height, width = rgb.shape[:2]
        self._people = _largest_first(
            self._people, followed_index([p.skeleton for p in self._people], self._operator)
        )
        interval = self.others_interval(len(self._people) - 1)
        kept: list[_Person] = []
        lost = False
        for rank, person in enumerate(self._people):
            due = person.skeleton is None or rank == 0 or (count + rank) % interval == 0
            if due and person.updated != count:
                found = self.landmarks(rgb, person.roi, size)
                if found is None or not found[1].usable(width, height):
                    lost = lost or person.skeleton is not None
                    continue
                person.skeleton, person.roi = found
                person.updated = count
            if not any(_same_pose(person, other) for other in kept):
                kept.append(person)
        self._people = kept
        return lost

    def others_interval(self, others: int) -> int:
        """Every how many frames each of ``others`` people beside the first is updated: at
        least ``others_every``, and so that together they take ``others_budget`` landmark
        runs a frame."""
        return max(self.others_every, math.ceil(others / self.others_budget - 1e-9))

    def landmarks(
        self, rgb: np.ndarray, roi: PersonRoi, size: tuple[int, int] | None
    ) -> tuple[Skeleton, PersonRoi] | None:
        """The person in ``roi``: their skeleton and the ROI their landmarks give for the next
        frame, or None when the model says no person is there."""
        height, width = rgb.shape[:2]
        target = np.array([[0, 0], [_LANDMARK_SIZE, 0], [0, _LANDMARK_SIZE]], dtype=np.float32)
        warp = cv2.getAffineTransform(roi.corners().astype(np.float32), target)
        crop = cv2.warpAffine(
            rgb,
            warp,
            (_LANDMARK_SIZE, _LANDMARK_SIZE),
            flags=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_REPLICATE,
        )
        model = self._landmarker
        model.set_tensor(model.get_input_details()[0]["index"], (crop.astype(np.float32) / 255.0)[None])
        model.invoke()
        flag = float(model.get_tensor(self._outputs["flag"]).ravel()[0])
        if not math.isfinite(flag) or flag < self.min_tracking_confidence:
            return None
        raw = model.get_tensor(self._outputs["landmarks"]).reshape(_LANDMARKS, 5)
        in_crop = raw[:, :3] / _LANDMARK_SIZE
        in_crop[:, :2] = refine_from_heatmap(in_crop[:, :2], model.get_tensor(self._outputs["heatmap"])[0])
        pixels = _project(in_crop, roi)
        if not np.isfinite(pixels).all():
            return None
        points = pixels / [width, height, width]
        world = _rotate(model.get_tensor(self._outputs["world"]).reshape(_LANDMARKS, 3), roi.rotation)
        skeleton = Skeleton(
            layout=MP_POSE33,
            points=points[: len(MP_POSE33)].astype(float),
            scores=_sigmoid(raw[: len(MP_POSE33), 3].astype(float)),
            world=world[: len(MP_POSE33)].astype(float),
            image_size=size,
        )
        next_roi = PersonRoi.from_alignment(pixels[_HIP_CENTRE, :2], pixels[_BODY_SCALE, :2], _MARGIN)
        return skeleton, next_roi

    def follow(self, operator: Skeleton | None) -> None:
        """Update the tracker's ``operator`` first from the next frame (None: search, operator_search.py)."""
        self._operator = operator
        self._search.told(operator, self._people)

    def close(self) -> None:
        """Release both models; later calls do nothing."""
        self._detector = self._landmarker = None
        self._people = []


def _largest_first(people: list[_Person], followed: int | None = None) -> list[_Person]:
    """``people`` by ROI size, largest first, except that the ``followed`` one (the
    tracker's operator) is first, and else the first stays first until another is clearly
    larger: two people of about one size would otherwise take turns at being updated every
    frame."""
    ordered = sorted(people, key=lambda person: -person.roi.size)
    if followed is not None:
        ordered.remove(people[followed])
        return [people[followed], *ordered]
    if people and ordered[0] is not people[0] and ordered[0].roi.size < _NEW_FIRST * people[0].roi.size:
        ordered.remove(people[0])
        ordered.insert(0, people[0])
    return ordered


def _same_pose(one: _Person, other: _Person) -> bool:
    """Whether two tracks are one person's: the points both see (visibility above 0.5; all
    points when fewer than three are) lie on each other, in pixels. A crop of part of a
    person gives a second skeleton whose seen points are the first's."""
    if one.skeleton is None or other.skeleton is None or one.skeleton.image_size is None:
        return one.roi.same_place(other.roi)
    scale = one.skeleton.pixel_scale()
    apart = np.linalg.norm((one.skeleton.points[:, :2] - other.skeleton.points[:, :2]) * scale, axis=1)
    both = (one.skeleton.scores > _SEEN) & (other.skeleton.scores > _SEEN)
    if both.sum() >= 3:
        apart = apart[both]
    return bool(np.median(apart) < _SAME_POSE * max(one.roi.size, other.roi.size))


def _to_rgb(frame: Frame) -> np.ndarray | None:
    image = checked_image(frame)
    if image is None:
        return None
    if image.ndim == 2:
        return np.asarray(cv2.cvtColor(image, cv2.COLOR_GRAY2RGB))
    code = cv2.COLOR_BGRA2RGB if image.shape[2] == 4 else cv2.COLOR_BGR2RGB
    return np.asarray(cv2.cvtColor(image, code))


def refine_from_heatmap(points: np.ndarray, heatmap: np.ndarray) -> np.ndarray:
    """``RefineLandmarksFromHeatmapCalculator`` (kernel 7): each point (x, y, normalised to
    the crop) moved to the confidence-weighted centre of its 7x7 heatmap window, where the
    window's best confidence is at least 0.5; others are kept."""
    rows, cols, _ = heatmap.shape
    refined = points.copy()
    finite = np.isfinite(points).all(axis=1)
    # One 7x7 window per point, gathered at once (a loop over 39 points took 0.45 ms a run).
    at = np.where(finite[:, None], points, -1.0) * [cols, rows]
    col, row = np.trunc(at).astype(int).T
    inside = finite & (col >= 0) & (col < cols) & (row >= 0) & (row < rows)
    steps = np.arange(_HEATMAP_KERNEL) - (_HEATMAP_KERNEL - 1) // 2
    row_at, col_at = row[:, None, None] + steps[None, :, None], col[:, None, None] + steps[None, None, :]
    valid = (row_at >= 0) & (row_at < rows) & (col_at >= 0) & (col_at < cols)
    landmark = np.arange(len(points))[:, None, None]
    values = heatmap[np.clip(row_at, 0, rows - 1), np.clip(col_at, 0, cols - 1), landmark]
    window = np.where(valid, _sigmoid(values.astype(float)), 0.0)
    total = window.sum(axis=(1, 2))
    sure = inside & (window.max(axis=(1, 2)) >= _HEATMAP_MIN_CONFIDENCE) & (total > 0)
    total = np.where(sure, total, 1.0)
    refined[sure, 0] = ((col_at * window).sum(axis=(1, 2)) / total / cols)[sure]
    refined[sure, 1] = ((row_at * window).sum(axis=(1, 2)) / total / rows)[sure]
    return refined


def _rotate(points: np.ndarray, angle: float) -> np.ndarray:
    cos, sin = math.cos(angle), math.sin(angle)
    turned = points.astype(float)
    turned[:, 0] = cos * points[:, 0] - sin * points[:, 1]
    turned[:, 1] = sin * points[:, 0] + cos * points[:, 1]
    return turned


def _project(in_crop: np.ndarray, roi: PersonRoi) -> np.ndarray:
    """``LandmarkProjectionCalculator``: points normalised to the crop into image pixels
    (z in pixels too, scaled as x)."""
    centred = in_crop.astype(float) - [0.5, 0.5, 0.0]
    turned = _rotate(centred, roi.rotation) * roi.size
    return np.asarray(turned + np.array([roi.x, roi.y, 0.0]))


def pose_estimator(*, max_people: int = 1, **options: Any) -> MediaPipePose | MultiPose:
    """MediaPipe Pose for one person (``max_people`` 1: the Solutions graph, as before), else
    :class:`MultiPose` for up to ``max_people``; ``options`` go to either (``model_complexity``
    to MediaPipe Pose only)."""
    if max_people == 1:
        return MediaPipePose(**options)
    if options.pop("model_complexity", 1) != 1:
        raise ConfigError("max_people above 1 runs pose_landmark_full.tflite: model_complexity 1 only")
    return MultiPose(max_people=max_people, **options)
