from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
import pytest
from pydantic import ValidationError

from tests.logcheck import read_log
from wigwag.cli.run import run
from wigwag.codec.log_lines import log_line
from wigwag.errors import ConfigError
from wigwag.estimators import MediaPipePose, MultiPose, create_estimator
from wigwag.estimators.multi_pose import (
    PersonRoi,
    detector_views,
    refine_from_heatmap,
    ssd_anchors,
    weighted_nms,
)
from wigwag.skeletons import MP_HAND21, MP_POSE33
from wigwag.spec_sections import EstimatorSpec
from wigwag.types import Frame, Skeleton


@pytest.fixture(scope="module")
def photos() -> Iterator[MultiPose]:
    estimator = MultiPose(max_people=6, static_image_mode=True)
    yield estimator
    estimator.close()


def _video_frame(shared_data: Path, name: str, index: int) -> Frame:
    capture = cv2.VideoCapture(str(shared_data / "media" / "videos" / name))
    capture.set(cv2.CAP_PROP_POS_FRAMES, index)
    ok, image = capture.read()
    capture.release()
    assert ok, (name, index)
    return Frame(t=index / 30, index=index, image=image, source=name)


def test_the_anchors_are_the_detectors_2254_in_its_order() -> None:
    anchors = ssd_anchors()
    assert anchors.shape == (2254, 2)
    # Stride 8 first: a 28x28 grid, two anchors a cell, row by row.
    assert np.allclose(anchors[0], [0.5 / 28, 0.5 / 28]) and np.allclose(anchors[1], anchors[0])
    assert np.allclose(anchors[2], [1.5 / 28, 0.5 / 28])
    # The last three layers share stride 32: a 7x7 grid, six anchors a cell.
    assert np.allclose(anchors[-6:], [6.5 / 7, 6.5 / 7])


def test_an_upright_body_gives_an_unrotated_square_twice_the_hip_to_scale_distance() -> None:
    roi = PersonRoi.from_alignment(np.array([100.0, 200.0]), np.array([100.0, 150.0]), 1.25)
    assert (roi.x, roi.y) == (100.0, 200.0)
    assert roi.size == pytest.approx(2 * 50 * 1.25) and roi.rotation == pytest.approx(0.0)
    lying = PersonRoi.from_alignment(np.array([100.0, 200.0]), np.array([150.0, 200.0]), 1.0)
    assert lying.rotation == pytest.approx(math.pi / 2)
    # The crop's top edge runs along the body's "across": for a body lying head right,
    # top-left is where the feet-side meets the top of the image region.
    assert np.allclose(lying.corners()[1] - lying.corners()[0], [0.0, 100.0])


def test_weighted_nms_merges_overlapping_candidates_and_keeps_people_apart() -> None:
    boxes = np.array([[0.1, 0.1, 0.3, 0.3], [0.11, 0.1, 0.31, 0.3], [0.6, 0.6, 0.8, 0.8]])
    keypoints = np.stack([np.full((4, 2), 0.2), np.full((4, 2), 0.22), np.full((4, 2), 0.7)])
    people = weighted_nms(boxes, keypoints, np.array([0.9, 0.6, 0.8]))
    assert len(people) == 2
    # The best first, its keypoints the score-weighted mean of the two that overlap.
    assert np.allclose(people[0], (0.9 * 0.2 + 0.6 * 0.22) / 1.5) and np.allclose(people[1], 0.7)


def test_heatmap_refinement_moves_a_point_only_where_the_heatmap_is_sure() -> None:
    heatmap = np.full((64, 64, 2), -10.0, np.float32)
    heatmap[32, 34, 0] = 10.0  # landmark 0 is sure it is at column 34, row 32
    points = np.array([[33 / 64, 32 / 64], [10 / 64, 10 / 64]])
    refined = refine_from_heatmap(points, heatmap)
    assert refined[0] == pytest.approx([34 / 64, 32 / 64], abs=1e-3)
    assert np.array_equal(refined[1], points[1])


def test_a_wide_frame_is_searched_whole_and_in_squares_across_it() -> None:
    assert detector_views(1280, 720) == [(0, 0, 0), (0, 0, 720), (560, 0, 720)]
    assert detector_views(640, 640) == [(0, 0, 0)]
    assert detector_views(480, 1000)[1:] == [(0, 0, 480), (0, 260, 480), (0, 520, 480)]


def test_max_people_1_keeps_mediapipe_pose_and_more_builds_multipose() -> None:
    one = create_estimator("pose")
    several = create_estimator("pose", max_people=3, static_image_mode=True)
    try:
        assert isinstance(one, MediaPipePose) and isinstance(several, MultiPose)
        assert several.max_people == 3
    finally:
        one.close()
        several.close()


def test_max_people_out_of_range_or_on_another_estimator_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match=r"max_people must be 1\.\.16"):
        MultiPose(max_people=17)
    with pytest.raises(ValidationError, match="less than or equal to 16"):
        EstimatorSpec(max_people=17)
    assert EstimatorSpec(max_people=16).max_people == 16
    with pytest.raises(ValidationError, match="max_people applies to the pose estimator only"):
        EstimatorSpec(estimator="hands", max_people=2)
    assert EstimatorSpec().max_people == 1


@pytest.mark.parametrize(
    "image",
    [
        None,
        np.zeros((0, 0, 3), np.uint8),
        np.full((120, 160, 3), np.nan, np.float32),
        np.zeros((120, 160, 2), np.uint8),
        np.zeros((240, 320, 3), np.uint8),
        np.zeros((240, 320), np.uint8),
        np.zeros((240, 320, 4), np.uint8),
    ],
    ids=["no image", "empty", "NaN float", "two channels", "black", "grey", "BGRA"],
)
def test_bad_or_empty_frames_give_no_people(photos: MultiPose, image: np.ndarray | None) -> None:
    assert photos.estimate(Frame(t=0.0, index=0, image=image, source="bad")) == []


def test_estimating_after_close_is_an_error_and_closing_twice_is_harmless() -> None:
    estimator = MultiPose(max_people=2)
    estimator.close()
    estimator.close()
    with pytest.raises(ValueError, match="after close"):
        estimator.estimate(Frame(t=0.0, index=0, image=np.zeros((64, 64, 3), np.uint8)))


def test_a_log_line_counts_the_bodies_among_the_skeletons_as_people() -> None:
    body = Skeleton(layout=MP_POSE33, points=np.zeros((33, 3)), scores=np.ones(33))
    hand = Skeleton(layout=MP_HAND21, points=np.zeros((21, 3)), scores=np.ones(21))
    line = log_line(0.0, 0, operator=True, gestures=(), event=None, commands=(), skeletons=[body, hand, body])
    assert line["people"] == 2
    assert log_line(0.0, 0, operator=False, gestures=(), event=None, commands=(), skeletons=[])["people"] == 0
    # The split pipeline's controller has no skeletons: its lines carry no count.
    assert "people" not in log_line(0.0, 0, operator=False, gestures=(), event=None, commands=())


@pytest.mark.realdata
def test_a_one_person_frame_agrees_with_mediapipe_pose(shared_data: Path, photos: MultiPose) -> None:
    frame = _video_frame(shared_data, "thumbs_up.mp4", 30)
    reference = MediaPipePose(static_image_mode=True)
    try:
        (expected,) = reference.estimate(frame)
    finally:
        reference.close()
    (found,) = photos.estimate(frame)
    assert found.layout is MP_POSE33 and found.image_size == frame.size == expected.image_size
    pixels = np.linalg.norm((found.points[:, :2] - expected.points[:, :2]) * frame.size, axis=1)
    # Measured: median 0.17 px, the worst point 12 px (a hidden hand), on a 1280x720 frame.
    assert np.median(pixels) < 1.0 and np.percentile(pixels, 90) < 4.0
    assert np.abs(found.scores - expected.scores).max() < 0.02
    assert found.world is not None and expected.world is not None
    assert np.abs(found.world - expected.world).max() < 0.02
    assert np.abs(found.points[:, 2] - expected.points[:, 2]).max() < 0.02


@pytest.mark.realdata
def test_a_street_video_frame_has_at_least_three_people(shared_data: Path, photos: MultiPose) -> None:
    frame = _video_frame(shared_data, "street_multi_person.avi", 200)
    people = photos.estimate(frame)
    # Measured 3 (the detector misses the street's smaller, farther people).
    assert len(people) >= 3
    hips = [p.joint("left_hip")[:2] for p in people]
    assert min(np.linalg.norm(a - b) for i, a in enumerate(hips) for b in hips[i + 1 :]) > 0.05


def test_the_others_share_a_third_of_a_landmark_run_a_frame_and_wait_at_least_two_frames() -> None:
    estimator = MultiPose(max_people=6)
    try:
        assert [estimator.others_interval(n) for n in (0, 1, 2, 3, 5)] == [2, 3, 6, 9, 15]
        estimator.others_budget = 1.0
        assert [estimator.others_interval(n) for n in (1, 2, 3)] == [2, 2, 3]
    finally:
        estimator.close()


@pytest.mark.realdata
def test_in_a_video_the_first_is_updated_every_frame_and_the_others_in_turn(
    shared_data: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Synthetic: one real frame of one person, tiled three times across.
    person = _video_frame(shared_data, "thumbs_up.mp4", 30).image
    assert person is not None
    tiled = np.ascontiguousarray(np.hstack([person[:, 280:1000]] * 3))
    estimator = MultiPose(max_people=4, detect_every=10)
    runs: list[int] = []
    landmarks = estimator.landmarks
    monkeypatch.setattr(estimator, "landmarks", lambda *a: runs.append(1) or landmarks(*a))
    found = []
    try:
        for index in range(9):
            found.append(len(estimator.estimate(Frame(t=index / 30, index=index, image=tiled))))
            if index == 0:
                runs.clear()  # the first frame also finds them
    finally:
        estimator.close()
    assert found == [3] * 9, found
    # Eight frames after the first: the largest on each, the two others every sixth frame.
    assert len(runs) == 8 + 2 * 1


@pytest.mark.realdata
@pytest.mark.slow
def test_the_street_video_with_four_people_logs_them_and_sends_no_motion(
    shared_data: Path, tmp_path: Path
) -> None:
    video = shared_data / "media" / "videos" / "street_multi_person.avi"
    log = tmp_path / "street.jsonl"
    assert run(source=str(video), gestures="traffic", max_people=4, robot="log", log=log) == 0
    lines = read_log(log)
    frames, last = lines[:-1], lines[-1]
    assert len(frames) == 205 and all(0 <= line["people"] <= 4 for line in frames)
    # Measured: 1 person from frame 0, 2 from 2, 3 from 20, 4 from 150; nobody there signals.
    assert max(line["people"] for line in frames) >= 3
    assert all(command["type"] == "stop" for line in lines for command in line["commands"])
    assert last["commands"] == [{"type": "stop"}]
