"""benchmarks/eval_people.py's scorer: matching found people to people counted by eye (one
to one, greedy by IoU), what counts as false, what is reported apart, and the labels file
(benchmarks/labels/people.yaml) against the shared photos and video it describes."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from benchmarks.eval_people import (
    LABELS,
    ImageScore,
    LabelledImage,
    LabelledPerson,
    box_iou,
    keypoint_box,
    load_labels,
    main,
    match_people,
    pipeline_spec,
    score_image,
    summarize,
)
from wigwag.errors import ConfigError
from wigwag.skeletons import MP_POSE33
from wigwag.types import Skeleton


def _skeleton(box: tuple[float, float, float, float], *, hidden_legs_at: float | None = None) -> Skeleton:
    """A 33-point pose spread over ``box``; with ``hidden_legs_at``, the leg points (23-32)
    placed there with a visibility of 0.1, as MediaPipe places joints outside the picture."""
    rng = np.random.default_rng(0)
    x0, y0, x1, y1 = box
    points = np.column_stack(
        [rng.uniform(x0, x1, len(MP_POSE33)), rng.uniform(y0, y1, len(MP_POSE33)), np.zeros(len(MP_POSE33))]
    )
    points[0, :2], points[1, :2] = (x0, y0), (x1, y1)  # the box's corners, exactly
    scores = np.full(len(MP_POSE33), 0.9)
    if hidden_legs_at is not None:
        points[23:, 1] = hidden_legs_at
        scores[23:] = 0.1
    return Skeleton(layout=MP_POSE33, points=points, scores=scores)


def test_box_iou_of_equal_disjoint_and_half_overlapping_boxes() -> None:
    assert box_iou((0, 0, 1, 1), (0, 0, 1, 1)) == pytest.approx(1.0)
    assert box_iou((0, 0, 0.2, 0.2), (0.5, 0.5, 1, 1)) == 0.0
    assert box_iou((0, 0, 0.2, 0.2), (0.1, 0, 0.3, 0.2)) == pytest.approx(1 / 3)


def test_each_label_takes_one_found_person_and_the_closer_overlap_wins() -> None:
    label = (0.4, 0.2, 0.6, 0.8)
    close, loose = (0.41, 0.22, 0.59, 0.78), (0.45, 0.4, 0.55, 0.6)  # both centred inside the label
    match = match_people([loose, close], [label])
    assert match.pairs == ((1, 0),)
    assert match.false == (0,)
    assert match.missed == ()


def test_one_found_person_over_two_labelled_people_matches_one_of_them() -> None:
    hugging, hugged = (0.40, 0.1, 0.56, 0.9), (0.44, 0.15, 0.50, 0.85)
    match = match_people([(0.41, 0.1, 0.55, 0.9)], [hugging, hugged])
    assert match.pairs == ((0, 0),)
    assert match.missed == (1,)


def test_two_labels_two_found_people_pair_by_overlap_not_by_order() -> None:
    left, right = (0.1, 0.1, 0.3, 0.9), (0.6, 0.1, 0.8, 0.9)
    match = match_people([(0.6, 0.12, 0.79, 0.88), (0.1, 0.1, 0.31, 0.9)], [left, right])
    assert match.pairs == ((0, 1), (1, 0))
    assert match.false == match.missed == ()


def test_a_found_person_far_from_every_label_is_false_and_the_label_missed() -> None:
    match = match_people([(0.7, 0.1, 0.9, 0.5)], [(0.1, 0.1, 0.3, 0.5)])
    assert match.pairs == ()
    assert match.false == (0,)
    assert match.missed == (0,)


def test_a_centre_outside_the_label_matches_only_with_enough_overlap() -> None:
    label = (0.0, 0.0, 0.4, 0.4)
    # Centre (0.45, 0.2) outside the label, IoU 0.04 / 0.24 = 0.17: no match.
    assert match_people([(0.3, 0.0, 0.6, 0.4)], [label]).pairs == ()
    # Centre (0.47, 0.2) outside too, but IoU 0.12 / 0.336 = 0.36 >= 0.3: a match.
    assert match_people([(0.1, 0.0, 0.84, 0.4)], [label]).pairs == ((0, 0),)


def test_an_unmatched_person_centred_in_a_crowd_region_is_neither_matched_nor_false() -> None:
    crowd = [(0.0, 0.0, 1.0, 0.3)]
    match = match_people([(0.5, 0.05, 0.55, 0.2), (0.5, 0.5, 0.6, 0.9)], [], crowd)
    assert match.in_crowd == (0,)
    assert match.false == (1,)


def test_a_skeleton_without_a_finite_point_is_a_false_person() -> None:
    match = match_people([None], [(0.1, 0.1, 0.3, 0.5)], [(0.0, 0.0, 1.0, 1.0)])
    assert match.false == (0,)
    assert match.missed == (0,)


def test_keypoint_box_leaves_out_joints_mediapipe_places_outside_the_picture() -> None:
    skeleton = _skeleton((0.3, 0.1, 0.5, 0.6), hidden_legs_at=1.7)
    assert keypoint_box(skeleton) == pytest.approx((0.3, 0.1, 0.5, 0.6))


def test_keypoint_box_of_nan_points_is_none_and_nan_scores_do_not_count_as_visible() -> None:
    nan = Skeleton(MP_POSE33, np.full((33, 3), np.nan), np.full(33, 0.9))
    assert keypoint_box(nan) is None
    scoreless = _skeleton((0.2, 0.2, 0.4, 0.9))
    scoreless = Skeleton(MP_POSE33, scoreless.points, np.full(33, np.nan))
    assert keypoint_box(scoreless) == pytest.approx((0.2, 0.2, 0.4, 0.9))  # all finite points


def test_partial_and_tiny_people_are_counted_apart_from_the_main_recall() -> None:
    labelled = LabelledImage(
        people=[
            LabelledPerson(box=(0.1, 0.1, 0.3, 0.9), what="in front"),
            LabelledPerson(box=(0.5, 0.1, 0.7, 0.9), partial=True, what="behind a post"),
            LabelledPerson(box=(0.8, 0.1, 0.82, 0.15), what="far away"),
        ]
    )
    found_behind = score_image("x.jpg", None, [_skeleton((0.5, 0.1, 0.7, 0.9))], labelled)
    assert found_behind.labels == {"main": 1, "partial": 1, "tiny": 1}
    assert found_behind.matched == {"main": 0, "partial": 1, "tiny": 0}
    assert found_behind.false == 0  # a partial person found is not a false person
    summary = summarize([found_behind])
    assert summary["recall_main"] == 0.0
    assert summary["recall_all"] == pytest.approx(1 / 3)
    assert summary["recall_partial"] == 1.0


def test_missing_only_a_partial_person_keeps_the_main_recall_whole() -> None:
    labelled = LabelledImage(
        people=[
            LabelledPerson(box=(0.1, 0.1, 0.3, 0.9)),
            LabelledPerson(box=(0.5, 0.1, 0.7, 0.9), partial=True),
        ]
    )
    score = score_image("x.jpg", None, [_skeleton((0.1, 0.1, 0.3, 0.9))], labelled)
    assert summarize([score])["recall_main"] == 1.0
    assert summarize([score])["recall_all"] == 0.5


def test_false_people_per_frame_and_the_goal() -> None:
    def image(false: int) -> ImageScore:
        return ImageScore(
            "x",
            None,
            10,
            {"main": 10, "partial": 0, "tiny": 0},
            {"main": 10, "partial": 0, "tiny": 0},
            false,
            0,
        )

    clean = summarize([image(0)] * 19 + [image(1)])
    assert clean["false_per_frame"] == 0.05
    assert clean["goal_met"]
    noisy = summarize([image(0)] * 18 + [image(1)] * 2)
    assert noisy["false_per_frame"] == pytest.approx(0.1)
    assert not noisy["goal_met"]


def test_a_box_the_wrong_way_round_is_an_error_naming_file_and_line(tmp_path: Path) -> None:
    path = tmp_path / "people.yaml"
    path.write_text(
        "photos:\n  a.jpg:\n    people:\n      - {box: [0.5, 0.1, 0.2, 0.9]}\nvideos: {}\n", encoding="utf-8"
    )
    with pytest.raises(ConfigError, match=r"people\.yaml:4: .*x0 < x1"):
        load_labels(path)


def test_a_mistyped_key_is_an_error_naming_it(tmp_path: Path) -> None:
    path = tmp_path / "people.yaml"
    path.write_text(
        "photos:\n  a.jpg:\n    people:\n      - {box: [0.1, 0.1, 0.2, 0.9], partal: true}\nvideos: {}\n",
        encoding="utf-8",
    )
    with pytest.raises(ConfigError, match=r"people\.yaml:4: .*unknown key 'partal'"):
        load_labels(path)


def test_video_frames_off_the_labelling_step_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "people.yaml"
    path.write_text(
        "photos: {}\nvideos:\n  v.avi:\n    every: 20\n    frames: {0: {}, 30: {}}\n", encoding="utf-8"
    )
    with pytest.raises(ConfigError, match=r"frames \[30\]"):
        load_labels(path)


def test_more_than_one_person_needs_a_wigwag_with_max_people() -> None:
    assert pipeline_spec("pose", 6).estimator.estimator == "pose"  # --max-people is for people only
    with pytest.raises(ConfigError, match="pose or people"):
        pipeline_spec("hands", 1)
    from wigwag.spec_sections import EstimatorSpec

    if "max_people" in EstimatorSpec.model_fields:
        assert pipeline_spec("people", 3).estimator.model_dump()["max_people"] == 3
    else:
        with pytest.raises(ConfigError, match=r"no estimator\.max_people"):
            pipeline_spec("people", 3)


def test_the_evaluation_skips_without_the_shared_data(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr("benchmarks.eval_people.MEDIA", tmp_path / "absent")
    assert main([]) == 0
    assert capsys.readouterr().out.startswith("skipped:")


@pytest.mark.realdata
def test_the_labels_name_every_coco_photo_and_every_sampled_street_frame(shared_data: Path) -> None:
    labels = load_labels(LABELS)
    media = shared_data / "media"
    photos = sorted(p.relative_to(media).as_posix() for p in (media / "coco_people").glob("*.jpg"))
    assert len(photos) == 20
    assert sorted(labels.photos) == photos
    assert all(labelled.people for labelled in labels.photos.values())
    assert list(labels.videos) == ["videos/street_multi_person.avi"]
    video = labels.videos["videos/street_multi_person.avi"]
    capture = cv2.VideoCapture(str(media / "videos" / "street_multi_person.avi"))
    try:
        frame_count = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
    finally:
        capture.release()
    assert frame_count == 205
    assert sorted(video.frames) == list(range(0, frame_count, video.every))
    assert all(labelled.people for labelled in video.frames.values())


def test_main_recall_by_height_and_the_bound_a_people_limit_sets() -> None:
    labelled = LabelledImage(
        people=[
            LabelledPerson(box=(0.1, 0.1, 0.3, 0.9)),  # near: 0.8 high
            LabelledPerson(box=(0.5, 0.1, 0.55, 0.25)),  # far: 0.15 high
            LabelledPerson(box=(0.7, 0.1, 0.75, 0.25)),
        ]
    )
    crowded = score_image("a.jpg", None, [_skeleton((0.1, 0.1, 0.3, 0.9))], labelled)
    alone = score_image("b.jpg", None, [], LabelledImage(people=[LabelledPerson(box=(0.2, 0.2, 0.4, 0.5))]))
    summary = summarize([crowded, alone], max_people=2)
    assert summary["recall_main_by_height"] == {"0.10-0.20": 0.0, "0.20-0.40": 0.0, "0.40-1.00": 1.0}
    assert summary["recall_main_bound"] == pytest.approx(3 / 4)  # 2 of 3 in a.jpg, 1 of 1 in b.jpg
    assert "recall_main_bound" not in summarize([crowded])


@pytest.mark.realdata
@pytest.mark.slow
def test_todays_pose_finds_one_labelled_person_at_most_and_no_false_one(shared_data: Path) -> None:
    # Real skeletons through the whole scorer: the boxes from MediaPipe's normalised points
    # land on the people counted by eye (a box in pixels, or labels off by a frame, would not).
    from benchmarks.eval_people import evaluate

    report = evaluate("pose", 1, quick=True)
    assert all(image["found"] <= 1 for image in report["images"])
    for part in ("coco", "street"):
        summary = report["summary"][part]
        assert summary["false"] == 0
        assert summary["matched"]["main"] == summary["found"] > 0


def test_a_labelled_photo_that_is_not_there_is_an_error_naming_it(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    labels = tmp_path / "people.yaml"
    labels.write_text("photos:\n  gone.jpg: {people: []}\nvideos: {}\n", encoding="utf-8")
    (tmp_path / "media").mkdir()
    monkeypatch.setattr("benchmarks.eval_people.MEDIA", tmp_path / "media")
    monkeypatch.setattr("benchmarks.eval_people.LABELS", labels)
    monkeypatch.setattr("benchmarks.eval_people.load_labels", lambda: load_labels(labels))
    assert main([]) == 2
    assert "gone.jpg" in capsys.readouterr().err
