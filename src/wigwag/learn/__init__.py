"""Learning from labelled landmarks: dataset readers and writer, honest splits, open-set
metrics and human-readable reports."""

from __future__ import annotations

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
