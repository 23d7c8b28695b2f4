"""The shipped ``--hands open_close_pointer`` model, rebuilt from the real data, against the
issue's open-set goals (Kazuhito's blocked split; classes left out in turn).

Goals not met are strict xfails carrying the measured figure, beside a guard on it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from wigwag.learn.datasets import read_landmark_dataset
from wigwag.learn.shipped import open_close_pointer as recipe
from wigwag.learn.shipped.negatives_library import shipped_library
from wigwag.learn.shipped.recipe import Figure
from wigwag.models import resolve_model
from wigwag.recognizers.static_hand import StaticHandClassifier

pytestmark = pytest.mark.realdata

if not (SHARED_DATA / recipe.KAZUHITO).is_file() or not (SHARED_DATA / recipe.HAND27).is_file():
    pytest.skip(
        f"real data not found at {SHARED_DATA} (tests read ../shared/data beside the repository)",
        allow_module_level=True,
    )

GOAL_FALSE_ACCEPTS = 0.10


@pytest.fixture(scope="module")
def model_file() -> Path:
    # The shipped file: tests/learn/test_shipped_models.py checks that a rebuild answers as it does.
    return Path(resolve_model("open_close_pointer"))


@pytest.fixture(scope="module")
def figures(model_file: Path) -> dict[str, Figure]:
    model = StaticHandClassifier.load(model_file)
    library = shipped_library()
    training = recipe.training_library(SHARED_DATA)
    found = [
        *recipe.in_distribution(SHARED_DATA, model),
        *recipe.left_out(SHARED_DATA, training),
        *recipe.user_left_out(SHARED_DATA, library),
    ]
    return {f.what: f for f in found}


def test_the_model_knows_open_close_pointer_and_none(model_file: Path) -> None:
    model = StaticHandClassifier.load(model_file)
    assert model.classes_.tolist() == ["Close", "Open", "Pointer", "none"]
    assert model.novelty_ is not None


def test_known_gestures_are_named_right_with_the_open_set_on(figures: dict[str, Figure]) -> None:
    assert figures["top-1 accuracy without the open set"].value >= 0.95  # measured 0.961
    # measured 0.952: some test rows have none on top, which counts as a miss here
    assert figures["top-1 accuracy with none one of the choices (wigwag eval's top-1)"].value >= 0.94
    assert figures["known gesture answered nothing, open set on"].value <= 0.05  # measured 0.047
    assert figures["known gesture named as another, open set on"].value <= 0.03  # measured 0.023


@pytest.mark.xfail(strict=True, reason="goal not met: 0.023 of test rows named as another gesture")
def test_a_known_gesture_is_named_as_another_at_most_once_in_a_hundred(figures: dict[str, Figure]) -> None:
    assert figures["known gesture named as another, open set on"].value <= 0.01


def test_left_out_classes_are_rejected(figures: dict[str, Figure]) -> None:
    left_out = {
        what: f.value for what, f in figures.items() if what.startswith("false accepts on a left-out")
    }
    assert len(left_out) == 6  # this recipe's and wigwag train's default, for each class
    for what, value in left_out.items():
        assert value <= GOAL_FALSE_ACCEPTS, what


def test_the_sample_is_the_models_answers_on_kazuhito_rows(model_file: Path) -> None:
    answers = recipe.sample(SHARED_DATA, model_file)
    assert len(answers) == recipe.SAMPLE_ROWS
    kazuhito = read_landmark_dataset(SHARED_DATA / recipe.KAZUHITO)
    truth = kazuhito.labels[recipe.sample_rows(kazuhito.labels)]
    assert np.mean(np.array(answers, dtype=object) == truth) >= 0.9
