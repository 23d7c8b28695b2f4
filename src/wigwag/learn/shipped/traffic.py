"""The shipped ``--gestures traffic``: six traffic-officer arm signals, by an arm classifier
with an open set, learnt from ``body_poses/body25_poses/BodyPose_Dataset.csv`` (MIT).

The six ``Traffic_*`` classes are the signals; the file's 14 other classes (standing,
seated, a raised arm, a salute, fitness and yoga poses) train as its explicit ``none``, so
they answer ``nothing``. The model is trained on the blocked split's train rows (each
class's first 75%), so the in-distribution figures of its card are of the shipped file
itself, on rows it never saw. ``teleop/traffic.yaml`` is its profile (``run`` picks it by
the model's name).

Why a classifier and not learnt templates (``wigwag train ... --out set.yaml``): on
non-signal poses neither saw, the classifier's novelty check answers ``nothing`` where a
template set accepts whatever falls inside a tolerance box (see :func:`template_figures`).
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from wigwag.features.arm_angles import pose_arm_angles, pose_arm_points
from wigwag.learn.arms import ArmScores, choose_classes, score_per_class, train_arm_classifier
from wigwag.learn.shipped.recipe import BODY25_POSES, Figure, Recipe
from wigwag.learn.splits import blocked_split
from wigwag.learn.templates import train_templates
from wigwag.learn.training import DEFAULT_NOVELTY
from wigwag.recognizers.arm_classifier import ArmPoseClassifier
from wigwag.sources.datasets import KeypointDataset, read_body_poses
from wigwag.types import NOTHING

__all__ = ["RECIPE", "SIGNALS", "TAUGHT_NONE", "evaluate", "sample", "template_figures", "train"]

logger = logging.getLogger(__name__)

POSES = Path(BODY25_POSES.path)
#: The classes the model names; every other class of the file trains as ``none``.
SIGNALS = "Traffic_*"
#: For the unseen figure: the only none classes a sibling model is taught, so that the
#: file's 12 other non-signal classes are poses it never saw.
TAUGHT_NONE = ("Stand", "Seated")
#: The classifier's seed (its MLP ensemble and novelty check); the rest are its defaults.
SEED = 0
#: The novelty check ``wigwag train`` gives a classifier by default: a pose far from every
#: training row of its class answers nothing. Without it, 0.71 of the unseen poses were
#: taken for a signal (benchmarks/eval_body_poses.py).
NOVELTY = DEFAULT_NOVELTY


def _poses(root: Path) -> tuple[KeypointDataset, np.ndarray]:
    """The file and its rows' seven arm joints (N, 7, 2) in the image plane."""
    data = read_body_poses(root / POSES)
    return data, pose_arm_points(data.layout, data.points, "image", data.world)


def _signal(labels: np.ndarray) -> np.ndarray:
    return np.array([str(label).startswith("Traffic_") for label in labels])


def train(root: Path, out: Path) -> Path:
    """Write the arm classifier of the blocked split's train rows: signals by name, all
    other classes as ``none``."""
    data, points = _poses(root)
    train_rows, test_rows = blocked_split(data.labels)
    trained = train_arm_classifier(
        points, data.labels, train_rows, test_rows, gestures=[SIGNALS], random_state=SEED, novelty=NOVELTY
    )
    assert trained.model is not None
    logger.info("traffic: %d training rows, %d none classes", trained.train_rows, len(trained.none_classes))
    return trained.model.save(out, trained_on={**trained.summary(), "source": str(POSES), "split": "blocked"})


def _answers(model: ArmPoseClassifier, points: np.ndarray) -> np.ndarray:
    return np.array([str(name) for name in model.predict(points)], dtype=object)


def _in_distribution(scores: ArmScores, what: str) -> list[Figure]:
    data = f"BodyPose_Dataset.csv, blocked split: each class's last 25% of rows ({scores.test_rows} rows)"
    return [
        Figure(
            f"{what}: Traffic_* signals named right (mean over the 6 classes)",
            float(scores.gesture_accuracy or 0.0),
            "in distribution",
            data,
        ),
        Figure(
            f"{what}: the 14 non-signal classes answered nothing (mean over classes)",
            float(scores.none_accuracy or 0.0),
            "in distribution",
            data,
        ),
    ]


def _unseen_data(data: KeypointDataset) -> str:
    unseen = sorted({str(c) for c in data.labels if not str(c).startswith("Traffic_")} - set(TAUGHT_NONE))
    return (
        f"BodyPose_Dataset.csv: every row of the {len(unseen)} non-signal classes a sibling model "
        f"(same recipe, none classes {' and '.join(TAUGHT_NONE)} only) never saw: {', '.join(unseen)}"
    )


def evaluate(root: Path, model: Path) -> list[Figure]:
    """The shipped model on the blocked split's test rows (in distribution), and a sibling
    taught only Stand and Seated as none on the other non-signal classes (unseen)."""
    data, points = _poses(root)
    classifier = ArmPoseClassifier.load(model)
    train_rows, test_rows = blocked_split(data.labels)
    gestures, none = choose_classes(sorted({str(c) for c in data.labels}), [SIGNALS])
    said = _answers(classifier, points[test_rows])
    per_class = score_per_class(said, data.labels[test_rows], gestures, none)
    scores = ArmScores(gestures, none, len(train_rows), len(test_rows), 0, per_class)
    figures = _in_distribution(scores, "shipped classifier")
    taught = _signal(data.labels) | np.isin(data.labels, TAUGHT_NONE)
    sibling = train_arm_classifier(
        points,
        data.labels,
        train_rows[taught[train_rows]],
        np.zeros(0, dtype=int),
        gestures=[SIGNALS],
        none=list(TAUGHT_NONE),
        random_state=SEED,
        novelty=NOVELTY,
    ).model
    assert sibling is not None
    false = float(np.mean(_answers(sibling, points[~taught]) != NOTHING))
    figures.append(
        Figure(
            "false accepts: poses of classes never trained on answered as a signal",
            false,
            "unseen",
            _unseen_data(data),
        )
    )
    # The form not shipped, measured alike: why the classifier ships (module docstring).
    figures += template_figures(root)
    if (root / STREET).is_file():
        figures += street_figures(root, model)
    return figures


#: Several people walking in a street, nobody signalling (OpenPose's example video: a
#: non-commercial research licence, so evaluation only).
STREET = Path("media/videos/street_multi_person.avi")


def street_figures(root: Path, model: Path) -> list[Figure]:
    """``run --source street_multi_person.avi --gestures <model> --robot log``, with the
    shipped profile: the frames answered as a signal, and the motion commands sent."""
    from wigwag.app import build_pipeline
    from wigwag.sources.base import open_source

    source = open_source(str(root / STREET))
    try:
        summary = build_pipeline(source, gestures=str(model), teleop="traffic", robot="log").run()
    finally:
        source.close()
    signals = sum(n for name, n in summary.gesture_frames.items() if name != NOTHING)
    data = f"media/videos/street_multi_person.avi ({summary.frames} frames) through MediaPipe Pose"
    return [
        Figure(
            "frames of people walking answered as a signal", signals / max(summary.frames, 1), "unseen", data
        ),
        Figure(
            "motion commands sent while nobody signals",
            float(summary.command_counts.get("velocity", 0)),
            "unseen",
            data,
            "commands",
        ),
    ]


def template_figures(root: Path) -> list[Figure]:
    """The same figures for learnt templates (``--out set.yaml``), to compare the forms."""
    data = read_body_poses(root / POSES)
    angles = pose_arm_angles(data.layout, data.points, "image", data.world)
    train_rows, test_rows = blocked_split(data.labels)
    learnt = train_templates(angles, data.labels, train_rows, test_rows, gestures=[SIGNALS])
    figures = _in_distribution(learnt, "learnt templates")
    taught = _signal(data.labels) | np.isin(data.labels, TAUGHT_NONE)
    sibling = train_templates(
        angles,
        data.labels,
        train_rows[taught[train_rows]],
        np.flatnonzero(~taught),
        gestures=[SIGNALS],
        none=[c for c in sorted({str(c) for c in data.labels}) if not c.startswith("Traffic_")],
    )
    # Only Stand and Seated were in its training rows; score_per_class gives the rest's share of nothing.
    unseen = [row for name, row in sibling.per_class.items() if name not in TAUGHT_NONE and row["rows"]]
    false = float(
        sum(row["rows"] * (1.0 - row["accuracy"]) for row in unseen) / sum(row["rows"] for row in unseen)
    )
    figures.append(
        Figure(
            "learnt templates: false accepts on classes never trained on", false, "unseen", _unseen_data(data)
        )
    )
    return figures


#: Every 40th row of the file: 268 rows of all 20 classes.
_SAMPLE_STEP = 40


def sample(root: Path, model: Path) -> list[str]:
    """The model's answers on every 40th row of the file."""
    _, points = _poses(root)
    return [str(name) for name in _answers(ArmPoseClassifier.load(model), points[::_SAMPLE_STEP])]


RECIPE = Recipe(
    name="traffic",
    flag="--gestures",
    summary="six traffic-officer arm signals (Traffic_AllStop, _FrontStop, _BackStop, _BackFrontStop, "
    "_LeftTurn, _RightTurn); any other pose is nothing",
    inputs=(BODY25_POSES,),
    train=train,
    evaluate=evaluate,
    sample=sample,
    notes=(
        "Its teleop profile is teleop/traffic.yaml: the three stop signals stop, the turns turn on "
        "the spot, Traffic_BackStop drives on slowly.",
        "Trained on each class's first 75% of rows: the in-distribution figures are of this file.",
        "Learnt from one dataset's people and camera; image-plane arm angles (a person facing the camera).",
    ),
)
