"""Open set on real data: hand shapes no class of the model has must answer nothing.

The default path of ``wigwag train`` (negatives library from the shared data, novelty check
on) against the issue's goals: false accepts at most 0.10 on left-out classes whose shape no
kept class has, and kazuhito's known-class accuracy (blocked split, threshold on) at least
0.95. Goals not met today are strict xfails that carry the measured figure, so they turn
into failures the day they pass (and the figure is then moved into a plain assert);
regression guards hold today's figures. benchmarks/eval_open_set.py prints the full tables.
"""

from __future__ import annotations

from typing import Any

import pytest

from tests.conftest import SHARED_DATA
from wigwag.learn.datasets import LandmarkDataset, read_landmark_dataset
from wigwag.learn.negatives import NegativeLibrary, build_negatives, default_negative_sources
from wigwag.learn.open_set import open_set_protocol
from wigwag.learn.training import DEFAULT_NOVELTY, train_model

pytestmark = pytest.mark.realdata

HANDS = SHARED_DATA / "hand_landmarks"
if not HANDS.is_dir():
    pytest.skip(f"real data not found at {SHARED_DATA} (tests read ../shared/data)", allow_module_level=True)

GOAL_FALSE_ACCEPTS = 0.10
GOAL_KNOWN_ACCURACY = 0.95
#: openpose_hand27 classes whose finger code no other class of the set has (the
#: shape-duplicate rule of wigwag.learn.open_set), left out together: one model.
HAND27_DISTINCT = ["6", "7", "8", "Middle_Finger"]


@pytest.fixture(scope="module")
def library() -> NegativeLibrary:
    return build_negatives(default_negative_sources(SHARED_DATA))


@pytest.fixture(scope="module")
def kazuhito() -> LandmarkDataset:
    return read_landmark_dataset(HANDS / "kazuhito" / "keypoint.csv")


@pytest.fixture(scope="module")
def kazuhito_left_out(kazuhito: LandmarkDataset, library: NegativeLibrary) -> dict[str, Any]:
    return open_set_protocol(kazuhito, library, duplicates=False)


@pytest.fixture(scope="module")
def kazuhito_known(kazuhito: LandmarkDataset, library: NegativeLibrary) -> float:
    result = train_model(kazuhito, negatives=library, novelty=DEFAULT_NOVELTY)
    assert result.evaluation is not None and result.negatives is not None
    assert result.negatives.dropped_sources == ["kazuhito/keypoint.csv"]  # never its own rows
    return result.evaluation.accuracy


def test_the_library_holds_every_hand_dataset_of_the_shared_data(library: NegativeLibrary) -> None:
    names = [s.name for s in library.sources]
    assert names == [
        "kazuhito/keypoint.csv",
        "asl_jjocram/static/keypoint.csv",
        "openpose_hand27/HandPose_Dataset.csv",
        "hagrid_photos",
    ]
    assert len(library) > 19_000


def test_hand27_shapes_no_kept_class_has_are_rejected(library: NegativeLibrary) -> None:
    data = read_landmark_dataset(HANDS / "openpose_hand27" / "HandPose_Dataset.csv")
    report = open_set_protocol(data, library, groups=[HAND27_DISTINCT], duplicates=False)
    print({name: round(row["false_accept_rate"], 3) for name, row in report["per_class"].items()})
    for name in HAND27_DISTINCT:
        assert report["per_class"][name]["false_accept_rate"] <= GOAL_FALSE_ACCEPTS, name
    assert report["groups"][0]["known_accuracy"] >= GOAL_KNOWN_ACCURACY


def test_kazuhito_left_out_classes_are_rejected(kazuhito_left_out: dict[str, Any]) -> None:
    # Measured 0.038 (Open), 0.080 (Close), 0.040 (Pointer); without negatives and novelty
    # check (the old default) every one is 1.0, and 0.13 / 0.17 with the check at 0.99.
    for name in ("Open", "Close", "Pointer"):
        assert kazuhito_left_out["per_class"][name]["false_accept_rate"] <= GOAL_FALSE_ACCEPTS, name


def test_kazuhito_known_accuracy_with_negatives_stays_near_todays(kazuhito_known: float) -> None:
    assert kazuhito_known >= 0.88  # measured 0.897; 0.946 without negatives and novelty check


@pytest.mark.xfail(
    strict=True, reason="goal not met: measured 0.897 with negatives and novelty check, see README"
)
def test_kazuhito_known_accuracy_with_negatives_meets_the_goal(kazuhito_known: float) -> None:
    assert kazuhito_known >= GOAL_KNOWN_ACCURACY
