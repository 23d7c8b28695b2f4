"""Readers for published keypoint datasets, as arrays ready for the feature functions."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wigwag.errors import SourceError
from wigwag.skeletons import BODY25
from wigwag.types import Layout

__all__ = ["KeypointDataset", "read_body_pose_csv"]


@dataclass(frozen=True, eq=False)
class KeypointDataset:
    """Labelled keypoints: ``points`` (N, J, 2), isotropic units, y down; missing joints NaN."""

    labels: np.ndarray
    points: np.ndarray
    layout: Layout
    source: str


def read_body_pose_csv(path: Path) -> KeypointDataset:
    """pose-classification-kit's ``BodyPose_Dataset.csv``: label, accuracy, x0, y0 … x24, y24.

    Its coordinates are BODY_25 keypoints centred and scaled with y pointing up, and a
    keypoint OpenPose did not detect is exactly (0, 0); here y is flipped to point down
    (the image convention every feature expects) and undetected points become NaN.
    """
    try:
        with path.open(newline="", encoding="utf-8-sig") as handle:
            rows = list(csv.reader(handle))
    except (OSError, UnicodeDecodeError, csv.Error) as err:  # csv.Error: NUL bytes, huge fields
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
