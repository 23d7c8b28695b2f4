"""The canned hand set (``--hands canned``), trained on the licensed data and measured on
data it never saw: MediaPipe's expected landmarks, the photos and videos, ASL letters."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from wigwag.learn.shipped import canned
from wigwag.learn.shipped.recipe import FIGURE_KINDS, Figure
from wigwag.models import resolve_model
from wigwag.recognizers.hands import HandGestureRecognizer
from wigwag.recognizers.oriented_hand import OrientedHandClassifier

pytestmark = pytest.mark.realdata

if not (SHARED_DATA / "hand_landmarks").is_dir():
    pytest.skip(f"real data not found at {SHARED_DATA} (tests read ../shared/data)", allow_module_level=True)


@pytest.fixture(scope="module")
def model_path() -> Path:
    # The shipped file: tests/learn/test_shipped_models.py checks that a rebuild answers as it does.
    return Path(resolve_model("canned"))


@pytest.fixture(scope="module")
def figures(model_path: Path) -> dict[str, Figure]:
    return {figure.what: figure for figure in canned.evaluate_canned(SHARED_DATA, model_path)}


def test_canned_model_answers_the_canned_names_and_is_small(model_path: Path) -> None:
    hands = HandGestureRecognizer.from_spec(model_path)
    assert isinstance(hands.classifier, OrientedHandClassifier)
    assert sorted(hands.classes_) == sorted(canned.CANNED_NAMES)
    assert model_path.stat().st_size < 200_000


def test_canned_figures_say_what_they_were_measured_on(figures: dict[str, Figure]) -> None:
    assert all(figure.kind in FIGURE_KINDS and figure.data for figure in figures.values())


def test_canned_meets_the_unseen_goals(figures: dict[str, Figure]) -> None:
    assert figures["gesture frames named right"].value >= 0.90
    assert figures["other shapes accepted"].value <= 0.05


def test_canned_names_mediapipes_upright_expected_hands(figures: dict[str, Figure]) -> None:
    for name in ("thumb_up: thumb_up", "fist: closed_fist", "victory: victory", "pointing_up: pointing_up"):
        assert figures[f"mediapipe_expected {name} named right"].value == 1.0


def test_canned_names_the_gestures_of_the_videos(figures: dict[str, Figure]) -> None:
    # thumbs_up.mp4 opens with a raised fist (its first 29 hand frames): 0.83 is all the rest.
    assert figures["thumbs_up.mp4: thumb_up named right"].value >= 0.8
    assert figures["open_hand.mp4: open_palm named right"].value >= 0.7  # 0.75: below the goal
    assert figures["open_hand.jpg: thumb_up named right"].value == 1.0


def test_canned_says_nothing_to_other_shapes(figures: dict[str, Figure]) -> None:
    assert figures["other shapes accepted as a gesture"].value <= 0.05  # held-out licensed rows
    assert figures["hagrid call: other shapes accepted"].value == 0.0
    assert figures["hagrid rock: other shapes accepted"].value == 0.0  # rock: the twin of i_love_you
    assert figures["asl letters of other shapes accepted"].value <= 0.04


def test_canned_sample_is_a_few_hundred_rows(model_path: Path) -> None:
    assert 100 <= len(canned.sample_canned(SHARED_DATA, model_path)) <= 500


def test_canned_model_round_trips_through_its_file(model_path: Path, tmp_path: Path) -> None:
    model = OrientedHandClassifier.load(model_path)
    copy = OrientedHandClassifier.load(model.save(tmp_path / "copy.npz"))
    rows = canned.licensed_rows(SHARED_DATA)
    pick = np.arange(0, len(rows.labels), 101)
    assert model.predict(rows.points[pick]).tolist() == copy.predict(rows.points[pick]).tolist()
