"""The shipped negatives library: hands of licensed datasets that ``wigwag train`` learns
as ``none`` when the user has built no library of their own.

Only data whose licence lets a derived file ship goes in: Kazuhito's keypoints
(Apache-2.0) and pose-classification-kit's hands (MIT). asl_jjocram has no licence file and
HaGRID's photos are CC BY-SA, whose share-alike terms would bind the library; both stay
out, and serve as unseen data to check what the library buys.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wigwag.errors import WigwagError
from wigwag.learn.datasets import LandmarkDataset, read_landmark_dataset
from wigwag.learn.negatives import NegativeLibrary, build_negatives, compact_library
from wigwag.learn.shipped.recipe import HAND27, KAZUHITO_KEYPOINTS, Figure, Recipe
from wigwag.models import shipped_negatives

__all__ = ["PER_CLASS", "RECIPE", "shipped_library"]

#: Rows kept of each negative class: four times what ``train`` takes of one
#: (:data:`~wigwag.learn.negatives.DEFAULT_CAP`), so a class still offers its spread of
#: people and angles, in a library of a few hundred kB.
PER_CLASS = 200

#: Unseen people for the figures: a dataset the library has nothing of (no licence file,
#: so it may be measured on, never shipped).
_ASL = "hand_landmarks/asl_jjocram/static/keypoint.csv"


def train(root: Path, out: Path) -> Path:
    """Build the library from the licensed hand datasets under ``root`` and write it."""
    library = compact_library(
        build_negatives([root / KAZUHITO_KEYPOINTS.path, root / HAND27.path]), PER_CLASS
    )
    # The sources' paths as the shared data folder names them, not this machine's.
    renamed = [
        type(source)(source.name, rel.path, source.digest, source.rows, source.kind)
        for source, rel in zip(library.sources, (KAZUHITO_KEYPOINTS, HAND27), strict=True)
    ]
    shipped = NegativeLibrary(
        library.points, library.handedness, library.labels, library.source_index, renamed
    )
    return shipped.save(out)


def shipped_library() -> NegativeLibrary:
    """The shipped library, as ``wigwag train`` takes it by default: the hand models that
    ship train with it (``make models`` builds it first)."""
    path = shipped_negatives()
    if path is None:
        raise WigwagError(f"no shipped negatives library: make models builds {RECIPE.name} first")
    return NegativeLibrary.load(path)


def _letters(data: LandmarkDataset, names: list[str]) -> LandmarkDataset:
    return data.subset(np.flatnonzero(np.isin(data.labels, names)))


def evaluate(root: Path, model: Path) -> list[Figure]:
    """What the library buys a user's model of three gestures on hands it never saw: three
    ASL letters of distinct shape (B, L, Y) trained on their blocked split's first three
    quarters, as ``wigwag train`` trains (the library, the novelty check), then with the
    library alone and with neither; the letters of other shapes are offered to each."""
    from wigwag.learn.negatives import finger_code_strings
    from wigwag.learn.training import DEFAULT_NOVELTY, train_model

    library = NegativeLibrary.load(model)
    asl = read_landmark_dataset(root / _ASL)
    taught = ["B", "L", "Y"]
    codes = finger_code_strings(asl.points)
    # Letters sharing a taught letter's finger code are that shape, not another (the rule
    # train uses to drop a negative class as the model's own).
    own = {
        code
        for name in taught
        for code, count in zip(*np.unique(codes[asl.labels == name], return_counts=True), strict=True)
        if count >= 0.1 * (asl.labels == name).sum()
    }
    others = [
        name
        for name in sorted(set(asl.labels.tolist()) - set(taught))
        if np.isin(codes[asl.labels == name], list(own)).mean() < 0.3
    ]
    offered = _letters(asl, others)
    on = f"asl_jjocram static keypoint.csv: {len(offered.labels)} rows of {len(others)} other-shape letters"
    figures: list[Figure] = []
    for how, negatives, novelty in (
        ("as train does (library and novelty check)", library, DEFAULT_NOVELTY),
        ("with the library, no novelty check", library, None),
        ("with neither", None, None),
    ):
        result = train_model(_letters(asl, taught), negatives=negatives, novelty=novelty)
        accepted = float(np.mean(result.model.predict(offered.points) != "nothing"))
        assert result.evaluation is not None
        figures += [
            Figure(f"ASL B, L, Y model {how}: other letters accepted", round(accepted, 3), "unseen", on),
            Figure(
                f"ASL B, L, Y model {how}: its own letters named right",
                round(result.evaluation.accuracy, 3),
                "in distribution",
                "asl_jjocram B, L, Y: the blocked split's test rows",
            ),
        ]
    return figures


def sample(root: Path, model: Path) -> list[str]:
    """The library's class of every 25th row: what a rebuild must hold again."""
    library = NegativeLibrary.load(model)
    return [str(name) for name in library.class_names()[::25]]


RECIPE = Recipe(
    name="hand_negatives",
    flag="--negatives",
    summary="Hands that are none of a user's gestures, learnt as 'none' by wigwag train by default.",
    inputs=(KAZUHITO_KEYPOINTS, HAND27),
    train=train,
    evaluate=evaluate,
    sample=sample,
    notes=(
        f"At most {PER_CLASS} hands of each of the 30 classes (27 of openpose_hand27, 3 of kazuhito), "
        "spread over each class's frames.",
        "train leaves out the classes of the model's own shapes and the rows of its own training file.",
        "asl_jjocram (no licence file) and HaGRID's photos (CC BY-SA 4.0) are not in it.",
    ),
)
