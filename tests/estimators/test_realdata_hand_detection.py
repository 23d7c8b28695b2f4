"""MediaPipe Hands as ``wigwag run`` builds it finds the hands in real photos by others
(issue 23: the 0.7 detection threshold lost some; tracking across a folder lost more)."""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest

from wigwag.app import estimator_stage
from wigwag.estimators import Estimator
from wigwag.sources import PacedSource, open_source
from wigwag.spec import PipelineSpec

pytestmark = pytest.mark.realdata

HAGRID = "media/hagrid_photos"
#: Real photos holding a hand (under ../shared/data/media), the first three of which
#: MediaPipe Hands finds at 0.5 and misses at 0.7 (benchmarks/eval_hand_detection.py).
PHOTOS_WITH_A_HAND = {
    "call_a": "hagrid_photos/call/1d65a858-623a-4984-9420-958c7e870c3e.jpg",
    "call_b": "hagrid_photos/call/21de0cfe-af9f-42c2-95d4-aa3d852e7dad.jpg",
    "no_gesture": "hagrid_photos/none/00b85ea4-8c5d-4302-b847-0a5de1d7dab2.jpg",
    "two_thumbs_up": "open_hand.jpg",
    "rock": "hagrid_photos/rock/026fd791-8f64-4fae-8cb0-0e01dc4362ce.jpg",
}


@pytest.fixture
def estimators() -> Iterator[list[Estimator]]:
    built: list[Estimator] = []
    yield built
    for estimator in built:
        estimator.close()


def _hands_found(path: Path, estimators: list[Estimator]) -> list[int]:
    """How many hands ``wigwag run --source PATH --hands seed002`` finds in each frame."""
    with open_source(str(path)) as source:
        estimator = estimator_stage(PipelineSpec().replace(hands="seed002"), source)
        estimators.append(estimator)
        return [len(estimator.estimate(frame)) for frame in source]


@pytest.mark.parametrize("photo", PHOTOS_WITH_A_HAND.values(), ids=PHOTOS_WITH_A_HAND.keys())
def test_the_default_detection_setting_finds_the_hand_in_a_real_photo(
    shared_data: Path, estimators: list[Estimator], photo: str
) -> None:
    assert _hands_found(shared_data / "media" / photo, estimators) == [1]


def test_a_folder_of_photos_is_read_photo_by_photo_and_every_hand_is_found(
    shared_data: Path, tmp_path: Path, estimators: list[Estimator]
) -> None:
    # Tracked from one photo to the next, MediaPipe looked for the last photo's hand where
    # it had been, found none, and detected afresh only on the photo after: every other
    # photo of this folder came back empty.
    for photo in sorted((shared_data / HAGRID / "rock").iterdir())[:4]:
        shutil.copy(photo, tmp_path / photo.name)
    assert _hands_found(tmp_path, estimators) == [1, 1, 1, 1]


def test_photos_are_stills_and_videos_are_not_even_when_paced(shared_data: Path) -> None:
    media = shared_data / "media"
    cases = {
        media / "open_hand.jpg": True,
        media / "hagrid_photos/four": True,
        media / "videos/open_hand.mp4": False,
    }
    for spec, stills in cases.items():
        with open_source(str(spec)) as source:
            assert getattr(source, "stills", False) is stills, spec
            assert PacedSource(source).stills is stills, spec
