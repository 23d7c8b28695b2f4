"""Readers and a writer for labelled 21-point hand landmark datasets.

Two published formats are read into one :class:`LandmarkDataset`: the Takahashi-style
``keypoint.csv`` (Kazuhito00's hand-gesture-recognition-using-mediapipe and the projects
built on it, label ids plus a side file of names) and pose-classification-kit's
``HandPose_Dataset.csv`` (OpenPose hands, label names and handedness per row). Labels are
always carried as names, never as ids or row positions.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wigwag.errors import SourceError
from wigwag.user_files import MAX_DATASET_BYTES, first_line, read_user_text

__all__ = [
    "LandmarkDataset",
    "append_labelled_rows",
    "append_takahashi_rows",
    "default_label_path",
    "read_landmark_dataset",
    "read_pose_kit_hand_csv",
    "read_takahashi_csv",
]

_JOINTS = 21
_POSE_KIT_HEADER = ["label", "hand", "accuracy", *(f"{a}{i}" for i in range(_JOINTS) for a in "xy")]


@dataclass(frozen=True, eq=False)
class LandmarkDataset:
    """Labelled hands, one row per frame, in file order.

    ``points`` is (N, 21, 2) float in isotropic units (x and y share one scale) with y
    pointing down, as in images; a missing joint is NaN in both coordinates. ``labels`` is an
    (N,) object array of label names; ``handedness`` an (N,) object array of ``"left"`` /
    ``"right"``, or ``None`` when the format records none. ``label_names`` lists every name
    the file declares, in label-id order for id-based formats (so it may include names with
    no rows), else sorted. ``lines`` is each row's line number in ``source`` (1-based), or
    ``None`` for a dataset not read from a file.
    """

    points: np.ndarray
    labels: np.ndarray
    handedness: np.ndarray | None
    label_names: list[str]
    source: str
    lines: np.ndarray | None = None

    def subset(self, rows: np.ndarray) -> LandmarkDataset:
        """The dataset's ``rows`` (indices or a mask), still naming its file, so that its
        own rows stay out of a model's negatives."""
        return LandmarkDataset(
            points=self.points[rows],
            labels=self.labels[rows],
            handedness=None if self.handedness is None else self.handedness[rows],
            label_names=self.label_names,
            source=self.source,
            lines=None if self.lines is None else self.lines[rows],
        )


def default_label_path(path: Path) -> Path:
    """Where a Takahashi CSV keeps its label names: ``keypoint.csv`` → ``keypoint_classifier_label.csv``."""
    return path.with_name(f"{path.stem}_classifier_label.csv")


def _read_rows(path: Path, what: str) -> list[list[str]]:
    text = read_user_text(path, what=what, max_bytes=MAX_DATASET_BYTES, error=SourceError)
    try:
        return list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as err:  # NUL bytes, huge fields
        raise SourceError(f"Could not read the {what} {path}: {err}") from err


def _read_label_names(path: Path, data: Path) -> list[str]:
    if not path.exists():  # a pipe or a device is there, and refused as such by the reader
        raise SourceError(
            f"{data}: its label names were looked for in {path}, which does not exist; "
            "give the label file with --labels"
        )
    rows = _read_rows(path, "label file")
    while rows and not rows[-1]:
        rows.pop()
    names: list[str] = []
    for line, row in enumerate(rows, start=1):
        name = row[0].strip() if len(row) == 1 else ""
        if not name:
            raise SourceError(f"{path}, line {line}: expected one label name, got {len(row)} fields")
        if name in names:
            raise SourceError(
                f"{path}, line {line}: its label name is already on line {names.index(name) + 1}"
            )
        names.append(name)
    return names


def _label_id(text: str, names: list[str], path: Path, line: int, label_path: Path) -> int:
    """A row's label id, checked against the names of its label file."""
    label_id = int(text)
    if label_id >= len(names):
        raise SourceError(
            f"{path}, line {line}: label id {label_id} has no name in {label_path} ({len(names)} names)"
        )
    return label_id


def _parse_values(values: list[str], path: Path, line: int) -> list[float]:
    numbers: list[float] = []
    for column, value in enumerate(values, start=1):
        try:
            numbers.append(float(value))
        except ValueError:
            # Python's message quotes the value: a dataset's text is not repeated in errors.
            raise SourceError(f"{path}, line {line}: coordinate {column} is not a number") from None
    return numbers


def _as_points(values: list[list[float]]) -> np.ndarray:
    points = np.array(values, dtype=float).reshape(len(values), _JOINTS, 2)
    # Half a joint is no joint: features must see both coordinates missing or neither.
    points[np.isnan(points).any(axis=-1)] = np.nan
    return points


def read_takahashi_csv(path: Path, labels: Path | None = None) -> LandmarkDataset:
    """A headerless ``keypoint.csv``: each row is a label id and 42 values (x0, y0 … x20, y20).

    Coordinates are relative to the wrist and divided by their largest absolute value, with
    y down as in the image; the wrist is (0, 0) by construction, so zeros are kept as data.
    Names come from ``labels``, by default :func:`default_label_path` (BOM, CRLF and quoted
    names are accepted). Raises :class:`SourceError` naming file and line when the label file
    is missing, a row is malformed or a label id has no name.
    """
    label_path = labels if labels is not None else default_label_path(path)
    names = _read_label_names(label_path, path)
    ids: list[int] = []
    values: list[list[float]] = []
    lines: list[int] = []
    for line, row in enumerate(_read_rows(path, "Takahashi keypoint CSV"), start=1):
        if not row:
            continue
        lines.append(line)
        if len(row) != 1 + 2 * _JOINTS or not row[0].strip().isdigit():
            raise SourceError(f"{path}, line {line}: expected a label id and {2 * _JOINTS} values")
        ids.append(_label_id(row[0], names, path, line, label_path))
        values.append(_parse_values(row[1:], path, line))
    return LandmarkDataset(
        points=_as_points(values) if values else np.empty((0, _JOINTS, 2)),
        labels=np.array([names[i] for i in ids], dtype=object),
        handedness=None,
        label_names=names,
        source=str(path),
        lines=np.array(lines, dtype=int),
    )


def read_pose_kit_hand_csv(path: Path) -> LandmarkDataset:
    """pose-classification-kit's ``HandPose_Dataset.csv``: label, hand, accuracy, x0, y0 … x20, y20.

    Labels are names (digits such as ``"5"`` stay strings); ``hand`` is left or right. The
    kit stores y pointing up: on its open-hand classes ("5", "Stop") the middle fingertip lies
    about 0.93 above the wrist in y, where kazuhito's data (y down) has it about 0.47 below.
    y is therefore flipped to point down, and joints OpenPose missed, stored as exactly
    (0, 0), become NaN. ``accuracy`` (OpenPose's summed confidence) is not kept.
    """
    rows = _read_rows(path, "pose-kit hand CSV")
    if not rows or [c.strip() for c in rows[0]] != _POSE_KIT_HEADER:
        raise SourceError(f"{path}, line 1: expected the header label, hand, accuracy, x0, y0 … x20, y20")
    labels: list[str] = []
    hands: list[str] = []
    values: list[list[float]] = []
    lines: list[int] = []
    for line, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        lines.append(line)
        hand = row[1].strip().lower() if len(row) > 1 else ""
        if len(row) != len(_POSE_KIT_HEADER) or not row[0].strip() or hand not in ("left", "right"):
            expected = f"a label, left or right, an accuracy and {2 * _JOINTS} coordinates"
            raise SourceError(f"{path}, line {line}: expected {expected}")
        labels.append(row[0].strip())
        hands.append(hand)
        values.append(_parse_values(row[3:], path, line))
    points = _as_points(values) if values else np.empty((0, _JOINTS, 2))
    points[(points == 0.0).all(axis=-1)] = np.nan
    points[..., 1] *= -1.0
    return LandmarkDataset(
        points=points,
        labels=np.array(labels, dtype=object),
        handedness=np.array(hands, dtype=object),
        label_names=sorted(set(labels)),
        source=str(path),
        lines=np.array(lines, dtype=int),
    )


def read_landmark_dataset(path: Path, labels: Path | None = None) -> LandmarkDataset:
    """Read either format, told apart by the first line: a pose-kit header or a Takahashi row.

    ``labels`` is only used by (and only allowed for) Takahashi files.
    """
    first = first_line(path, what="landmark dataset", max_bytes=MAX_DATASET_BYTES, error=SourceError)
    if first.startswith("label,"):
        if labels is not None:
            raise SourceError(f"{path} names its labels in each row; --labels does not apply to it")
        return read_pose_kit_hand_csv(path)
    if first.split(",", 1)[0].strip().isdigit():
        return read_takahashi_csv(path, labels)
    raise SourceError(f"{path}, line 1: neither a pose-kit header nor a Takahashi row (label id, values)")


def _append_text(path: Path, text: str) -> None:
    # A file whose last line lacks its end of line would glue the new row onto it.
    needs_newline = path.is_file() and path.stat().st_size > 0 and not path.read_bytes().endswith(b"\n")
    with path.open("a", encoding="utf-8", newline="") as handle:
        handle.write(("\n" if needs_newline else "") + text)


def append_takahashi_rows(path: Path, label: str, rows: np.ndarray) -> int:
    """Append landmark rows under ``label`` to a Takahashi CSV and return the label's id.

    ``rows`` is (N, 42) (or (N, 21, 2)), already normalised as the file expects. A label
    already in the side label file (:func:`default_label_path`) keeps its id; a new one gets
    the next id and is appended there as a UTF-8 line. Both files and their folder are
    created when absent. Values are written exactly (``repr``), NaN as ``nan``.
    """
    flat = np.asarray(rows, dtype=float).reshape(len(rows), -1)
    if flat.shape[1] != 2 * _JOINTS:
        raise ValueError(f"rows must be (N, {2 * _JOINTS}), got {np.shape(rows)}")
    return append_labelled_rows(path, label, flat)


def append_labelled_rows(path: Path, label: str, rows: np.ndarray) -> int:
    """Append rows (N, any width) under ``label`` to a label-id CSV (Takahashi's layout, also
    used by point-history files) and return the label's id; see :func:`append_takahashi_rows`."""
    if not label or label != label.strip() or "\n" in label or "\r" in label:
        raise ValueError(f"label {label!r} must be non-empty, one line, without surrounding spaces")
    flat = np.asarray(rows, dtype=float).reshape(len(rows), -1)
    label_path = default_label_path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        names = _read_label_names(label_path, path) if label_path.exists() else []
        if label not in names:
            line = io.StringIO()
            csv.writer(line, lineterminator="\n").writerow([label])
            _append_text(label_path, line.getvalue())
            names.append(label)
        label_id = names.index(label)
        _append_text(path, "".join(f"{label_id},{','.join(map(repr, map(float, r)))}\n" for r in flat))
    except OSError as err:
        raise SourceError(f"Could not append to {path} or {label_path}: {err}") from err
    return label_id
