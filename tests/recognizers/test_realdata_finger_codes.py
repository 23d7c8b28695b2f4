"""The shipped finger-code tables on real hands by others, through MediaPipe Hands (issue 23:
seed 002's literal rule read real thumbs-up photos as scroll, 11000)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from wigwag.config import resolve_config
from wigwag.estimators import MediaPipeHands
from wigwag.recognizers import FingerCodeRecognizer
from wigwag.sources import open_source
from wigwag.types import Frame, Skeleton

pytestmark = pytest.mark.realdata

#: Still images by others → the code the hand shows, what the shipped default table
#: (finger_codes/seed002) answers, and what seed002_literal (the seed's rule) answers.
#: A video's frame is taken on its own, as a photo.
CASES = {
    "thumbs_up_frame_60": ("videos/thumbs_up.mp4#60", "10000", "ok_go", "scroll"),
    "thumbs_up_frame_52": ("videos/thumbs_up.mp4#52", "10000", "ok_go", "scroll"),
    "open_hand_frame_100": ("videos/open_hand.mp4#100", "11111", "stop", "stop"),
    "two_thumbs_up": ("open_hand.jpg", "10000", "ok_go", "ok_go"),
    "call": ("hagrid_photos/call/0413d5c5-f5ba-476f-a921-ea5e967692a9.jpg", "10001", "phone", "stop"),
    "four": ("hagrid_photos/four/06aa70cc-a12a-4b1e-85cf-e54d44c19a3a.jpg", "01111", "nothing", "stop"),
    "rock": ("hagrid_photos/rock/09a619ab-cdf7-4a66-911f-347113f050f1.jpg", "01001", "rock", "rock"),
}


@pytest.fixture(scope="module")
def estimator() -> Iterator[MediaPipeHands]:
    hands = MediaPipeHands(static_image_mode=True, max_num_hands=1)
    yield hands
    hands.close()


def _image(media: Path, spec: str) -> Frame:
    path, _, index = spec.partition("#")
    with open_source(str(media / path)) as source:
        for frame in source:
            if frame.index == int(index or 0):
                return frame
    raise AssertionError(f"{spec}: no such frame")


def _hand(shared_data: Path, spec: str, estimator: MediaPipeHands) -> Skeleton:
    (hand,) = estimator.estimate(_image(shared_data / "media", spec))
    return hand


@pytest.mark.parametrize("case", CASES.values(), ids=CASES.keys())
def test_the_default_table_reads_real_hands_right_and_the_literal_one_gives_the_seeds_answer(
    shared_data: Path, estimator: MediaPipeHands, case: tuple[str, str, str, str]
) -> None:
    spec, code, default_answer, literal_answer = case
    hand = _hand(shared_data, spec, estimator)

    def answer(table: str) -> tuple[str, str | None]:
        (gesture,) = FingerCodeRecognizer.load(resolve_config("finger_codes", table)).recognize(hand, 0.0)
        return gesture.name, gesture.payload["code"]

    assert answer("seed002") == (default_answer, code)
    assert answer("seed002_literal")[0] == literal_answer


def test_a_thumb_held_out_towards_the_camera_is_open_only_with_depth(
    shared_data: Path, estimator: MediaPipeHands
) -> None:
    # In the image the open hand's thumb tip lies over the index knuckle: the plane angle
    # rule calls it closed (01111, nothing), which would lose the stop gesture.
    hand = _hand(shared_data, "videos/open_hand.mp4#100", estimator)
    table = FingerCodeRecognizer.load(resolve_config("finger_codes", "seed002")).table
    codes = {
        rule: FingerCodeRecognizer(table, rule=rule).recognize(hand, 0.0)[0].payload["code"]
        for rule in ("angles", "angles_3d")
    }
    assert codes == {"angles": "01111", "angles_3d": "11111"}


def test_the_overlay_shows_the_code_the_table_answered_from(
    shared_data: Path, estimator: MediaPipeHands
) -> None:
    from wigwag.recognizers.hands import HandGestureRecognizer

    hand = _hand(shared_data, "videos/open_hand.mp4#100", estimator)
    (gesture,) = HandGestureRecognizer.from_spec("seed002", describe=True).recognize([hand], hand, 0.0)
    assert (gesture.name, gesture.payload["code"]) == ("stop", "11111")
    assert "11111" in str(gesture.payload["note"])
