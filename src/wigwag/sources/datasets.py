"""Readers for published keypoint datasets, as arrays ready for the feature functions."""

from __future__ import annotations

import csv
import io
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wigwag.errors import SourceError
from wigwag.skeletons import BODY25
from wigwag.types import Layout
from wigwag.user_files import MAX_DATASET_BYTES, first_line, read_user_text

__all__ = [
    "KeypointDataset",
    "append_body_pose_rows",
    "is_body_pose_csv",
    "is_pose_folder",
    "read_body_pose_csv",
    "read_body_poses",
    "read_openpose_pose_folder",
]

logger = logging.getLogger(__name__)

_BODY_HEADER = ["label", "accuracy", *(f"{axis}{i}" for i in range(len(BODY25)) for axis in "xy")]


@dataclass(frozen=True, eq=False)
class KeypointDataset:
    """Labelled keypoints: ``points`` (N, J, 2), isotropic units, y down; missing joints NaN;
    ``world`` (N, J, 3) when the source also gives 3D keypoints (OpenPose's ``--3d``)."""

    labels: np.ndarray
    points: np.ndarray
    layout: Layout
    source: str
    world: np.ndarray | None = None


def read_body_pose_csv(path: Path) -> KeypointDataset:
    """pose-classification-kit's ``BodyPose_Dataset.csv``: label, accuracy, x0, y0 … x24, y24.

    Its coordinates are BODY_25 keypoints centred and scaled with y pointing up, and a
    keypoint OpenPose did not detect is exactly (0, 0); here y is flipped to point down
    (the image convention every feature expects) and undetected points become NaN.
    """
    text = read_user_text(path, what="body-pose dataset", max_bytes=MAX_DATASET_BYTES, error=SourceError)
    try:
        rows = list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as err:  # NUL bytes, huge fields
        raise SourceError(f"Could not read the body-pose dataset {path}: {err}") from err
    expected = 2 + 2 * len(BODY25)
    if not rows or len(rows[0]) != expected or rows[0][:2] != ["label", "accuracy"]:
        raise SourceError(f"{path}: expected columns label, accuracy, x0, y0 … x24, y24 ({expected} in all)")
    labels: list[str] = []
    values: list[list[float]] = []
    for line, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        if len(row) != expected or not row[0].strip():
            raise SourceError(
                f"{path}, line {line}: expected a label, an accuracy and {expected - 2} coordinates"
            )
        try:
            values.append([float(v) for v in row[2:]])
        except ValueError as err:
            raise SourceError(f"{path}, line {line}: a keypoint value is not a number: {err}") from err
        labels.append(row[0])
    points = np.array(values, dtype=float).reshape(len(values), len(BODY25), 2)
    points[(points == 0.0).all(axis=-1)] = np.nan
    points[..., 1] *= -1.0
    return KeypointDataset(
        labels=np.array(labels, dtype=object), points=points, layout=BODY25, source=str(path)
    )


def is_body_pose_csv(path: Path) -> bool:
    """Whether ``path`` starts with pose-classification-kit's body header (label, accuracy,
    x0, y0 … x24, y24): how ``train`` tells body poses from hand landmarks."""
    if not path.exists() or path.is_dir():
        return False
    # A pipe or a device is refused here, naming it, rather than read.
    line = first_line(path, what="dataset", max_bytes=MAX_DATASET_BYTES, error=SourceError)
    try:
        first = next(csv.reader([line]), [])
    except csv.Error:
        return False
    return [cell.strip() for cell in first] == _BODY_HEADER


def is_pose_folder(path: Path) -> bool:
    """Whether ``path`` is a folder of class sub-folders holding OpenPose ``*_keypoints.json``."""
    return path.is_dir() and any(sub.is_dir() and any(sub.glob("*_keypoints.json")) for sub in path.iterdir())


def read_openpose_pose_folder(path: Path) -> KeypointDataset:
    """Labelled body poses from OpenPose JSON: one sub-folder per class (its name is the
    label), one ``*_keypoints.json`` per frame; of several people in a frame the one with the
    most detected keypoints is taken (the operator is usually the nearest). Points are in
    pixels, y down; undetected keypoints are NaN. Frames with nobody are left out. When
    every frame has ``pose_keypoints_3d``, they are the dataset's ``world`` (N, 25, 3)."""
    from wigwag.sources.openpose import read_frame_file  # a source module, not a dataset one

    labels: list[str] = []
    poses: list[np.ndarray] = []
    worlds: list[np.ndarray | None] = []
    empty = 0
    for sub in sorted(p for p in path.iterdir() if p.is_dir()):
        for frame_file in sorted(sub.glob("*_keypoints.json")):
            frame = read_frame_file(frame_file)
            for problem in frame.problems:
                logger.warning("%s", problem)
            people = [(p, w) for p, w in zip(frame.poses, frame.worlds, strict=True) if len(p) == len(BODY25)]
            if not people:
                empty += 1
                continue
            best, world = max(people, key=lambda person: int((person[0][:, 2] > 0).sum()))
            points = best[:, :2].copy()
            points[best[:, 2] <= 0] = np.nan
            poses.append(points)
            worlds.append(world)
            labels.append(sub.name)
    if empty:
        logger.info("%s: %d frames without a BODY_25 person left out", path, empty)
    if not poses:
        raise SourceError(f"{path}: no BODY_25 pose in any <class>/*_keypoints.json")
    world = None
    if all(w is not None for w in worlds):
        world = np.stack([w for w in worlds if w is not None])
    elif any(w is not None for w in worlds):
        logger.warning(
            "%s: only some frames have pose_keypoints_3d; body-frame angles use the 2D points", path
        )
    return KeypointDataset(
        labels=np.array(labels, dtype=object),
        points=np.stack(poses),
        layout=BODY25,
        source=str(path),
        world=world,
    )


def read_body_poses(path: Path) -> KeypointDataset:
    """A pose-kit body CSV or an OpenPose JSON folder of class sub-folders."""
    if is_pose_folder(path):
        return read_openpose_pose_folder(path)
    return read_body_pose_csv(path)


def append_body_pose_rows(
    path: Path, label: str, points: np.ndarray, scores: np.ndarray | None = None
) -> int:
    """Append BODY_25 poses (N, 25, 2; any isotropic unit, y down; NaN: undetected) to a
    pose-kit body CSV, writing its header when the file is new. Returns the rows written.

    Rows are centred on the mean of their detected keypoints (units kept: angles need only
    one scale on both axes), y flipped to point up, and an undetected keypoint is (0, 0), as
    pose-classification-kit writes them; ``accuracy``
    is the mean score of the detected keypoints (0 without ``scores``).
    """
    if "," in label or not label.strip():
        raise SourceError(f"a label must be a non-empty name without commas, got {label!r}")
    points = np.asarray(points, dtype=float).reshape(-1, len(BODY25), 2)
    if path.exists() and path.stat().st_size and not is_body_pose_csv(path):
        raise SourceError(f"{path} exists and is not a pose-kit body CSV; choose another --out")
    rows = []
    for i, pose in enumerate(points):
        detected = np.isfinite(pose).all(axis=1)
        centre = pose[detected].mean(axis=0) if detected.any() else np.zeros(2)
        values = (pose - centre) * np.array([1.0, -1.0])
        # (0, 0) means "not detected" in this format: a seen joint must never land on it.
        values[detected & (values == 0.0).all(axis=1)] = (1e-9, 0.0)
        values[~detected] = 0.0
        accuracy = float(np.mean(scores[i][detected])) if scores is not None and detected.any() else 0.0
        rows.append([label, repr(accuracy), *(repr(float(v)) for v in values.reshape(-1))])
    new = not path.exists() or not path.stat().st_size
    path.parent.mkdir(parents=True, exist_ok=True)
    needs_newline = not new and not path.read_bytes().endswith(b"\n")
    with path.open("a", encoding="utf-8", newline="") as handle:
        if needs_newline:
            handle.write("\n")
        writer = csv.writer(handle, lineterminator="\n")
        if new:
            writer.writerow(_BODY_HEADER)
        writer.writerows(rows)
    return len(rows)
