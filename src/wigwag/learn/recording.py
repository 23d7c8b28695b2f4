"""What ``wigwag record`` may append to: a dataset file holds one kind of sample.

A static sample is 42 landmark values, a dynamic one 2 x ``history`` fingertip values, an
arm sample a pose-kit body row; a file that already holds rows of another kind (or another
history length) must be refused before anything is recorded, or the file is spoilt for
``train`` and the user's recording session is lost when the write fails at the end.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

from wigwag.errors import SourceError
from wigwag.learn.datasets import default_label_path
from wigwag.sources.datasets import is_body_pose_csv
from wigwag.user_files import check_user_file, open_user_file

__all__ = ["check_record_target", "record_label_file"]

_STATIC_VALUES = 42


def record_label_file(out: str = "<stem>.csv") -> str:
    """The name of the file where ``record`` keeps the label names of the dataset ``out``
    (static and dynamic samples; arm rows carry their names): ``<stem>_classifier_label.csv``."""
    return default_label_path(Path(out)).name


def _kind_of_width(values: int) -> str:
    if values == _STATIC_VALUES:
        return "static samples (42 landmark values)"
    return f"rows of {values} values (dynamic samples of {values // 2} fingertip frames)"


def _first_row(path: Path) -> list[str]:
    try:
        with open_user_file(path, what="dataset", error=SourceError) as raw:
            handle = io.TextIOWrapper(raw, encoding="utf-8-sig", newline="")
            return next((row for row in csv.reader(handle) if row), [])
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise SourceError(f"Could not read {path} to append to it: {err}") from err


def check_record_target(path: Path, kind: str, *, history: int = 16) -> None:
    """Raise :class:`SourceError` when ``path`` exists with rows that samples of ``kind``
    ("static", "dynamic" with ``history`` frames, or "arm") cannot join; the message says
    what the file holds and what to do. A missing or empty file is fine."""
    if not path.exists():
        return
    # Samples are never appended to a pipe or a device, which could block or swallow them.
    if check_user_file(path, what="dataset", error=SourceError) == 0:
        return
    need = _STATIC_VALUES if kind == "static" else 2 * history
    wanted = "arm poses (pose-kit body rows)" if kind == "arm" else _kind_of_width(need)
    if is_body_pose_csv(path):
        if kind == "arm":
            return
        raise SourceError(
            f"{path} holds arm poses (a pose-kit body CSV), but --kind {kind} records {wanted}; "
            "record into another --out, or use --kind arm"
        )
    row = _first_row(path)
    if not row:
        return
    if not row[0].strip().isdigit():
        raise SourceError(
            f"{path}, line 1: not a dataset that record writes (a label id and values, or a "
            f"pose-kit body CSV); choose another --out"
        )
    values = len(row) - 1
    if kind == "arm":
        raise SourceError(
            f"{path} holds {_kind_of_width(values)}, but --kind arm records {wanted}; "
            "record arm poses into another --out"
        )
    if values == need:
        return
    if kind == "dynamic" and values != _STATIC_VALUES and values % 2 == 0:
        hint = f"use --history {values // 2} or another --out"
    elif values == _STATIC_VALUES:
        hint = "use --kind static or another --out"
    elif values % 2 == 0:
        hint = f"use --kind dynamic --history {values // 2} or another --out"
    else:
        hint = "choose another --out"
    raise SourceError(f"{path} holds {_kind_of_width(values)}, but --kind {kind} records {wanted}; {hint}")
