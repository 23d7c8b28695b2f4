"""How many hands ``wigwag run`` asks MediaPipe Hands for (app.estimator_stage, issue 15)."""

from __future__ import annotations

import logging
from collections.abc import Iterator
from pathlib import Path
from typing import cast

import cv2
import numpy as np
import pytest

from wigwag.app import estimator_stage
from wigwag.errors import ConfigError
from wigwag.estimators import MediaPipeHands
from wigwag.sources import Source
from wigwag.spec import PipelineSpec
from wigwag.types import Frame


class _Images:
    """Stands for a source of images (not keypoints): all estimator_stage looks at."""

    keypoints = False


IMAGES = cast(Source, _Images())


@pytest.fixture
def built() -> Iterator[list[MediaPipeHands]]:
    estimators: list[MediaPipeHands] = []
    yield estimators
    for estimator in estimators:
        estimator.close()


def _hands(spec: PipelineSpec, built: list[MediaPipeHands]) -> MediaPipeHands:
    estimator = estimator_stage(spec, IMAGES)
    assert isinstance(estimator, MediaPipeHands)
    built.append(estimator)
    return estimator


def test_a_one_hand_gesture_set_looks_for_one_hand_and_says_so(
    built: list[MediaPipeHands], caplog: pytest.LogCaptureFixture
) -> None:
    with caplog.at_level(logging.INFO, logger="wigwag.app"):
        hands = _hands(PipelineSpec().replace(hands="seed002"), built)
    assert hands.max_num_hands == 1
    assert "looks for 1 hand (default" in caplog.text


def test_max_hands_in_the_spec_asks_for_two_hands(built: list[MediaPipeHands]) -> None:
    assert _hands(PipelineSpec().replace(hands="seed002", max_hands=2), built).max_num_hands == 2


def test_an_explicit_hands_estimator_takes_max_hands_and_mirrored_too(built: list[MediaPipeHands]) -> None:
    plain = _hands(PipelineSpec().replace(estimator="hands"), built)
    assert plain.max_num_hands == 1
    mirrored = _hands(PipelineSpec().replace(estimator="hands", mirrored=True, max_hands=2), built)
    assert mirrored.max_num_hands == 2 and mirrored.mirrored


def test_max_hands_below_one_is_refused() -> None:
    with pytest.raises(ConfigError, match="max_hands"):
        PipelineSpec().replace(max_hands=0)
    with pytest.raises(ConfigError, match="at least 1"):
        MediaPipeHands(max_num_hands=0)


@pytest.mark.realdata
def test_one_hand_is_listed_when_two_are_in_view_unless_two_are_asked_for(
    shared_data: Path, built: list[MediaPipeHands]
) -> None:
    photo = cv2.imread(str(shared_data / "media" / "open_hand.jpg"))
    assert photo is not None
    # The photo beside its mirror image: a left and a right open hand.
    frame = Frame(t=0.0, index=0, image=np.hstack([photo, cv2.flip(photo, 1)]))
    found = {}
    for most in (1, 2):
        hands = MediaPipeHands(static_image_mode=True, max_num_hands=most)
        built.append(hands)
        found[most] = len(hands.estimate(frame))
    assert found == {1: 1, 2: 2}


def _options_given(monkeypatch: pytest.MonkeyPatch, solution: str) -> dict[str, object]:
    """The options each later ``mp.solutions.<solution>`` graph is built with (``hands``:
    ``Hands``, ``pose``: ``Pose``), the latest build's winning."""
    import mediapipe as mp

    module = getattr(mp.solutions, solution)
    name = solution.capitalize()
    seen: dict[str, object] = {}
    real = getattr(module, name)

    def spy(**options: object) -> object:
        seen.update(options)
        return real(**options)

    monkeypatch.setattr(module, name, spy)
    return seen


def test_the_detection_threshold_in_the_spec_reaches_mediapipe_hands(
    built: list[MediaPipeHands], monkeypatch: pytest.MonkeyPatch
) -> None:
    seen = _options_given(monkeypatch, "hands")
    _hands(PipelineSpec().replace(hands="seed002", min_detection_confidence=0.4), built)
    assert seen["min_detection_confidence"] == 0.4 and seen["max_num_hands"] == 1
    _hands(PipelineSpec().replace(hands="seed002"), built)
    # MediaPipe's default: 0.7 (the peer's) missed hands in real photos (issue 23).
    assert seen["min_detection_confidence"] == 0.5 and seen["static_image_mode"] is False


def test_the_hands_model_in_the_spec_reaches_mediapipe_hands(
    built: list[MediaPipeHands], monkeypatch: pytest.MonkeyPatch
) -> None:
    seen = _options_given(monkeypatch, "hands")
    _hands(PipelineSpec().replace(hands="seed002"), built)
    assert seen["model_complexity"] == 1
    _hands(PipelineSpec().replace(hands="seed002", hands_model="lite"), built)
    assert seen["model_complexity"] == 0


@pytest.mark.realdata
def test_the_lite_model_fits_the_same_hand_a_little_differently(shared_data: Path) -> None:
    # Through estimator_stage, as `run --hands-model` builds it: the same hand, other landmarks.
    video = cv2.VideoCapture(str(shared_data / "media" / "videos" / "open_hand.mp4"))
    video.set(cv2.CAP_PROP_POS_FRAMES, 120)  # the open hand held still
    ok, photo = video.read()
    video.release()
    assert ok
    points = {}
    for model in ("full", "lite"):
        spec = PipelineSpec().replace(hands="seed002", hands_model=model)
        hands = estimator_stage(spec, IMAGES)
        found = hands.estimate(Frame(t=0.0, index=0, image=photo))
        hands.close()
        assert len(found) == 1
        points[model] = found[0].points[:, :2] * found[0].image_size
    shift = np.linalg.norm(points["full"] - points["lite"], axis=1)
    assert 0.5 < float(np.median(shift)) < 15  # pixels, on a 640x360 frame


def test_the_pose_detection_threshold_defaults_to_mediapipes(monkeypatch: pytest.MonkeyPatch) -> None:
    seen = _options_given(monkeypatch, "pose")
    for given, expected in ((None, 0.5), (0.8, 0.8)):
        spec = PipelineSpec().replace(estimator="pose", min_detection_confidence=given)
        estimator = estimator_stage(spec, IMAGES)
        estimator.close()
        assert seen["min_detection_confidence"] == expected


class _Photos(_Images):
    """Stands for a source of unrelated still photos (an image folder)."""

    stills = True


@pytest.mark.parametrize("solution", ["hands", "pose"])
def test_still_photos_are_read_one_by_one_and_video_frames_tracked(
    monkeypatch: pytest.MonkeyPatch, solution: str
) -> None:
    seen = _options_given(monkeypatch, solution)
    spec = PipelineSpec().replace(estimator=solution)
    for source, static in ((cast(Source, _Photos()), True), (IMAGES, False)):
        estimator_stage(spec, source).close()
        assert seen["static_image_mode"] is static
