"""What a shipped model is made of: its data, how it is trained, and the figures on its card.

A :class:`Recipe` rebuilds one file of ``wigwag/models`` from the shared data folder
(``../shared/data``, or ``$WIGWAG_DATA``): ``train`` writes the model (seeded, so a rebuild
answers as the shipped file does), ``evaluate`` measures it, and ``sample`` gives its
answers on a fixed sample of real rows, which the reproduction test compares between a
rebuild and the shipped file. :func:`wigwag.learn.shipped.build` puts the card (what it
recognises, its inputs with their licence and SHA-256, the command, the figures) into the
model's metadata.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal

__all__ = [
    "BODY25_POSES",
    "FIGURE_KINDS",
    "HAND27",
    "KAZUHITO_KEYPOINTS",
    "KAZUHITO_POINT_HISTORY",
    "DataInput",
    "Figure",
    "Recipe",
]

#: What a figure was measured on, relative to what the model trained on: held-out rows of
#: its own data; people, recordings, sources or classes it never saw; generated data.
FIGURE_KINDS = ("in distribution", "unseen", "synthetic")


@dataclass(frozen=True)
class DataInput:
    """One file or folder a shipped model is trained on, under the shared data folder.

    ``licence`` is the SPDX name of the data's licence; ``origin`` where it was published
    (repository and commit, as ``../shared/data/SOURCES.md`` gives them)."""

    path: str
    licence: str
    origin: str


@dataclass(frozen=True)
class Figure:
    """One measured figure of a model's card: ``what`` it is, its ``value`` (a share from 0
    to 1 unless ``unit`` says otherwise), on which ``data``, and its ``kind`` (one of
    :data:`FIGURE_KINDS`)."""

    what: str
    value: float
    kind: Literal["in distribution", "unseen", "synthetic"]
    data: str
    unit: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {key: value for key, value in asdict(self).items() if value != ""}


@dataclass(frozen=True)
class Recipe:
    """How one shipped model is rebuilt from the shared data.

    - ``name``: the name it is loaded by (``--hands canned``); ``flag`` the option taking it.
    - ``summary``: one sentence of what it recognises, for ``wigwag list`` and the card.
    - ``train(root, out)``: writes the model to ``out`` from the data under ``root``;
      deterministic for a given machine (every random number seeded).
    - ``evaluate(root, model)``: the card's figures, each saying in distribution or unseen.
    - ``sample(root, model)``: the model's answers on a fixed sample of real rows.
    - ``notes``: what the card should say besides the figures (a shape it lacks, a limit).
    """

    name: str
    flag: str
    summary: str
    inputs: tuple[DataInput, ...]
    train: Callable[[Path, Path], Path]
    evaluate: Callable[[Path, Path], list[Figure]]
    sample: Callable[[Path, Path], list[str]]
    notes: Sequence[str] = field(default=())


_KAZUHITO = "Kazuhito00/hand-gesture-recognition-using-mediapipe @ 19311a6"
_POSE_KIT = "PyPI pose-classification-kit 1.1.5"
#: The licensed datasets of ``../shared/data`` that shipped models train on (SOURCES.md).
KAZUHITO_KEYPOINTS = DataInput("hand_landmarks/kazuhito/keypoint.csv", "Apache-2.0", _KAZUHITO)
KAZUHITO_POINT_HISTORY = DataInput("hand_landmarks/kazuhito/point_history.csv", "Apache-2.0", _KAZUHITO)
HAND27 = DataInput("hand_landmarks/openpose_hand27/HandPose_Dataset.csv", "MIT", _POSE_KIT)
BODY25_POSES = DataInput("body_poses/body25_poses/BodyPose_Dataset.csv", "MIT", _POSE_KIT)
