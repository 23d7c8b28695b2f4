"""``--hands hand27``: the 27 hand shapes of pose-classification-kit's dataset (MIT).

Digits 0 to 9, Ok, Stop, Phone, Shaka, Horns, Metal, VIP, Dislike, Super and the rest, both
hands, as wigwag's default trains a hand model: the shape features, the shipped negatives
library (whose openpose_hand27 rows ``train`` leaves out as the model's own file), the
novelty check. The shipped file trains on every row; the in-distribution figures come from
the same recipe trained on each class's first three quarters.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wigwag.learn.datasets import read_landmark_dataset
from wigwag.learn.negatives import read_photo_folder
from wigwag.learn.shipped.negatives_library import shipped_library
from wigwag.learn.shipped.recipe import HAND27, Figure, Recipe
from wigwag.learn.training import DEFAULT_NOVELTY, train_model
from wigwag.recognizers.static_hand import StaticHandClassifier

__all__ = ["RECIPE"]

#: The classes whose finger code no other class has (docs/hands.md): left out together,
#: they measure what the model says of shapes it was never taught.
DISTINCT = ("6", "7", "8", "Middle_Finger")
#: What each HaGRID photo class is among the 27 (call: thumb and little finger out).
HAGRID = {"call": ("Phone", "Shaka"), "four": ("4",), "rock": ("Horns", "Metal"), "none": ()}


def train(root: Path, out: Path) -> Path:
    """The shipped model: every row of the dataset, wigwag train's defaults."""
    data = read_landmark_dataset(root / HAND27.path)
    result = train_model(data, split="all", negatives=shipped_library(), novelty=DEFAULT_NOVELTY)
    return result.model.save(out, trained_on=result.summary(data, "all"))


def evaluate(root: Path, model: Path) -> list[Figure]:
    """In distribution (blocked split), classes left out, and HaGRID's photos (unseen people)."""
    data = read_landmark_dataset(root / HAND27.path)
    library = shipped_library()
    split = train_model(data, negatives=library, novelty=DEFAULT_NOVELTY)
    assert split.evaluation is not None and split.top1 is not None
    figures = [
        Figure(
            "named right, open set on", round(split.evaluation.accuracy, 3), "in distribution",
            "openpose_hand27: each class's last quarter (blocked split)",
        ),
        Figure(
            "top-1, no open set", round(split.top1.accuracy, 3), "in distribution",
            "openpose_hand27: each class's last quarter (blocked split)",
        ),
    ]  # fmt: skip
    left = train_model(
        data.subset(~np.isin(data.labels, DISTINCT)), split="all", negatives=library, novelty=DEFAULT_NOVELTY
    )
    offered = np.isin(data.labels, DISTINCT)
    sides = None if data.handedness is None else list(data.handedness[offered])
    accepted = float(np.mean(left.model.predict(data.points[offered], sides) != "nothing"))
    figures.append(
        Figure(
            f"classes never taught ({', '.join(DISTINCT)}, left out together): accepted",
            round(accepted, 3),
            "unseen",
            f"openpose_hand27: {int(offered.sum())} rows of the 4 classes of a finger code no other has",
        )
    )
    shipped = StaticHandClassifier.load(model)
    photos = read_photo_folder(root / "media" / "hagrid_photos")
    said = shipped.predict(photos.points, None if photos.handedness is None else list(photos.handedness))
    gesture = photos.labels != "none"
    right = [
        name in HAGRID[str(kind)] for kind, name in zip(photos.labels[gesture], said[gesture], strict=True)
    ]
    on = "media/hagrid_photos through MediaPipe Hands, a hand found"
    figures += [
        Figure(
            "HaGRID gesture photos named as their shape (call as Phone or Shaka, four as 4, rock as "
            "Horns or Metal)",
            round(float(np.mean(right)), 3),
            "unseen",
            f"{on}: {int(gesture.sum())} hands in the call, four and rock photos",
        ),
        Figure(
            "HaGRID none photos (a thumb down or an index up, the other hand idle) named one of the 27",
            round(float(np.mean(said[~gesture] != "nothing")), 3),
            "unseen",
            f"{on}: {int((~gesture).sum())} hands in the none photos",
        ),
    ]
    return figures


def sample(root: Path, model: Path) -> list[str]:
    """The shipped model's answers on every 40th row of the dataset."""
    data = read_landmark_dataset(root / HAND27.path)
    rows = np.arange(0, len(data.labels), 40)
    sides = None if data.handedness is None else list(data.handedness[rows])
    return [str(name) for name in StaticHandClassifier.load(model).predict(data.points[rows], sides)]


RECIPE = Recipe(
    name="hand27",
    flag="--hands",
    summary="27 hand shapes of pose-classification-kit (digits 0-9, Ok, Stop, Phone, Horns, ...).",
    inputs=(HAND27,),
    train=train,
    evaluate=evaluate,
    sample=sample,
    notes=(
        "Learnt from OpenPose hands, seen mostly from the side and the back: on MediaPipe's sample "
        "videos it names neither the front-view thumbs-up nor the open hand held out "
        "(benchmarks/eval_shipped_models.py); use canned for those.",
        "Near twins (Ok and 9, Stop and Help, 5 and Vulcan_Salute) are told apart in distribution, "
        "but a hand of a twin it never saw is taken for the other (docs/hands.md).",
        "The shipped teleop profile hand27 maps Stop to stop, Super (thumb up) to forward and Dislike "
        "(thumb down) to backward.",
    ),
)
