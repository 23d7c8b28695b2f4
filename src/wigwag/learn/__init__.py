"""Learning from labelled landmarks: dataset readers and writer, honest splits, open-set
metrics and human-readable reports.

The names below are imported on first use (``from wigwag.learn import blocked_split``), so
that importing one submodule, say ``wigwag.learn.datasets`` for ``wigwag record``, does not
pay for scikit-learn and SciPy (the splits) or matplotlib (the reports).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from wigwag.lazy_exports import lazy_exports

if TYPE_CHECKING:
    from wigwag.learn.datasets import (
        LandmarkDataset,
        append_takahashi_rows,
        default_label_path,
        read_landmark_dataset,
        read_pose_kit_hand_csv,
        read_takahashi_csv,
    )
    from wigwag.learn.metrics import Evaluation, evaluate
    from wigwag.learn.report import confusion_png, write_report
    from wigwag.learn.sequences import (
        SequenceDataset,
        read_point_history_csv,
        read_sequence_dataset,
        read_sfinge3d_dictionary,
        read_sfinge3d_sequence,
        read_ts,
    )
    from wigwag.learn.splits import blocked_split, grouped_kfold, random_split, stratified_kfold

#: Names of this package's API imported on first access, with the module holding each.
_LAZY = {
    "Evaluation": "wigwag.learn.metrics",
    "LandmarkDataset": "wigwag.learn.datasets",
    "SequenceDataset": "wigwag.learn.sequences",
    "append_takahashi_rows": "wigwag.learn.datasets",
    "blocked_split": "wigwag.learn.splits",
    "confusion_png": "wigwag.learn.report",
    "default_label_path": "wigwag.learn.datasets",
    "evaluate": "wigwag.learn.metrics",
    "grouped_kfold": "wigwag.learn.splits",
    "random_split": "wigwag.learn.splits",
    "read_landmark_dataset": "wigwag.learn.datasets",
    "read_point_history_csv": "wigwag.learn.sequences",
    "read_pose_kit_hand_csv": "wigwag.learn.datasets",
    "read_sequence_dataset": "wigwag.learn.sequences",
    "read_sfinge3d_dictionary": "wigwag.learn.sequences",
    "read_sfinge3d_sequence": "wigwag.learn.sequences",
    "read_takahashi_csv": "wigwag.learn.datasets",
    "read_ts": "wigwag.learn.sequences",
    "stratified_kfold": "wigwag.learn.splits",
    "write_report": "wigwag.learn.report",
}

__all__ = [
    "Evaluation",
    "LandmarkDataset",
    "SequenceDataset",
    "append_takahashi_rows",
    "blocked_split",
    "confusion_png",
    "default_label_path",
    "evaluate",
    "grouped_kfold",
    "random_split",
    "read_landmark_dataset",
    "read_point_history_csv",
    "read_pose_kit_hand_csv",
    "read_sequence_dataset",
    "read_sfinge3d_dictionary",
    "read_sfinge3d_sequence",
    "read_takahashi_csv",
    "read_ts",
    "stratified_kfold",
    "write_report",
]


__getattr__, __dir__ = lazy_exports(__name__, globals(), _LAZY)
