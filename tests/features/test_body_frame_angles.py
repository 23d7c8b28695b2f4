"""Arm angles in the person's own frontal plane: the same whichever way the camera looks."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from wigwag.app import arm_recognizer, load_gestures
from wigwag.cli.train import train
from wigwag.features.arm_angles import (
    ARM_JOINT_NAMES,
    BODY_FRAME_JOINT_NAMES,
    arm_angles,
    arm_angles_from_joints,
    arm_joints_for_angles,
    body_arm_angle_row,
    body_frame_arm_angles,
    pose_arm_angles,
    skeleton_arm_angles,
    skeleton_arm_points,
)
from wigwag.learn.templates import circular_deviation
from wigwag.recognizers.arm_pose import ArmPoseRecognizer
from wigwag.skeletons import BODY25, COCO18, MP_POSE33
from wigwag.sources import open_source
from wigwag.sources.datasets import append_body_pose_rows, read_body_poses
from wigwag.types import NOTHING, Layout, Skeleton

FORWARD = np.array([90.0, 0.0, 90.0, 180.0])
CROSSED_HIGH = np.array([55.0, 345.0, 125.0, 195.0])


def _body_3d(angles: np.ndarray) -> np.ndarray:
    """Joints (9, 3) of BODY_FRAME_JOINT_NAMES for a person facing the camera (z = 0), y down."""
    arms = arm_joints_for_angles(angles)
    hips = np.array([[-0.6, 3.0], [0.6, 3.0]])  # right hip on the image's left, as the shoulders
    return np.column_stack([np.vstack([arms, hips]), np.zeros(9)])


def _turned(points: np.ndarray, yaw: float, pitch: float, roll: float) -> np.ndarray:
    """The same person turned ``yaw`` about the vertical, the camera pitched and rolled."""
    y, p, r = np.radians([yaw, pitch, roll])
    about_y = np.array([[np.cos(y), 0, np.sin(y)], [0, 1, 0], [-np.sin(y), 0, np.cos(y)]])
    about_x = np.array([[1, 0, 0], [0, np.cos(p), -np.sin(p)], [0, np.sin(p), np.cos(p)]])
    about_z = np.array([[np.cos(r), -np.sin(r), 0], [np.sin(r), np.cos(r), 0], [0, 0, 1]])
    result: np.ndarray = points @ (about_z @ about_x @ about_y).T + np.array([4.0, -2.0, 10.0])
    return result


def test_for_a_person_facing_the_camera_body_angles_are_seed_000s() -> None:
    for angles in (FORWARD, CROSSED_HIGH, np.array([172.0, 95.0, 8.0, 85.0])):
        body = _body_3d(angles)
        assert body_frame_arm_angles(body) == pytest.approx(angles, abs=1e-6)
        assert arm_angles_from_joints(body[:7, :2]) == pytest.approx(angles, abs=1e-6)


def test_body_angles_do_not_change_when_the_person_turns_or_the_camera_tilts() -> None:
    body = _body_3d(CROSSED_HIGH)
    for yaw, pitch, roll in ((50.0, 0.0, 0.0), (-70.0, 25.0, 0.0), (30.0, -20.0, 15.0), (180.0, 0.0, 0.0)):
        seen = _turned(body, yaw, pitch, roll)
        assert circular_deviation(body_frame_arm_angles(seen), CROSSED_HIGH).max() < 1e-6
        if abs(yaw) >= 50:  # the image's angles, from the projection, move
            image = arm_angles_from_joints(seen[:7, :2] / seen[:7, 2:])
            assert circular_deviation(image, CROSSED_HIGH).max() > 4.0


def test_without_hips_down_is_the_coordinates_y_and_a_missing_arm_joint_gives_nan() -> None:
    body = _body_3d(FORWARD)
    body[7:] = np.nan
    assert body_frame_arm_angles(body) == pytest.approx(FORWARD, abs=1e-6)
    body[ARM_JOINT_NAMES.index("left_wrist")] = np.nan
    angles = body_frame_arm_angles(body)
    assert np.isnan(angles[3]) and np.isfinite(angles[:3]).all()
    with pytest.raises(ValueError, match="body-frame joints"):
        body_frame_arm_angles(np.zeros((7, 3)))


def _mediapipe_skeleton(world: np.ndarray | None, image: np.ndarray) -> Skeleton:
    """A MediaPipe Pose skeleton with the nine joints placed (the neck is synthesised)."""
    points = np.full((len(MP_POSE33), 3), np.nan)
    world33 = None if world is None else np.full((len(MP_POSE33), 3), np.nan)
    for row, name in enumerate(BODY_FRAME_JOINT_NAMES):
        if name == "neck":
            continue
        points[MP_POSE33.index(name)] = image[row]
        if world33 is not None and world is not None:
            world33[MP_POSE33.index(name)] = world[row]
    return Skeleton(layout=MP_POSE33, points=points, scores=np.ones(len(MP_POSE33)), world=world33)


def test_a_body_angle_gesture_set_recognises_a_person_turned_side_on_to_the_camera(tmp_path: Path) -> None:
    text = (
        "angles: body\n"
        "gestures:\n"
        "  - gesture_name: stop\n"
        "    right_shoulder: {angle: 55, error: 20}\n    right_elbow: {angle: 345, error: 25}\n"
        "    left_shoulder: {angle: 125, error: 20}\n    left_elbow: {angle: 195, error: 25}\n"
    )
    (tmp_path / "body.yaml").write_text(text)
    (tmp_path / "image.yaml").write_text(text.replace("angles: body\n", ""))
    body_set, image_set = load_gestures(tmp_path / "body.yaml"), load_gestures(tmp_path / "image.yaml")
    assert (body_set.convention, image_set.convention) == ("body", "image")
    world = _turned(_body_3d(CROSSED_HIGH), 75.0, 10.0, 0.0)  # nearly side-on
    image = np.column_stack([world[:, :2] / world[:, 2:] * 0.3 + 0.5, world[:, 2]])
    operator = _mediapipe_skeleton(world, image)
    said = [ArmPoseRecognizer(s).recognize([operator], operator, 0.0)[0].name for s in (body_set, image_set)]
    assert said == ["stop", NOTHING]
    # Without world landmarks, "body" falls back to the image (z = 0): the turn is not undone.
    flat = _mediapipe_skeleton(None, image)
    assert circular_deviation(skeleton_arm_angles(flat, "body"), arm_angles(flat)).max() < 1e-6


def test_templates_can_be_learnt_in_the_body_convention(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    poses = tmp_path / "poses.csv"
    for label, centre in (("stop", CROSSED_HIGH), ("rest", np.array([172.0, 95.0, 8.0, 85.0]))):
        body = np.full((60, len(BODY25), 2), np.nan)
        for i in range(60):
            joints9 = _body_3d(centre + rng.normal(0.0, 4.0, 4))
            body[i, [BODY25.index(n) for n in BODY_FRAME_JOINT_NAMES if n in BODY25.joints]] = joints9[:, :2]
        append_body_pose_rows(poses, label, body * 100.0)
    (tmp_path / "opts.yaml").write_text("angles: body\n")
    out = tmp_path / "set.yaml"
    assert train(poses, out=out, none="rest", options=tmp_path / "opts.yaml") == 0
    assert "\nangles: body\n" in out.read_text()
    learnt = load_gestures(out)
    assert learnt.convention == "body"
    assert circular_deviation(learnt.angles[0], CROSSED_HIGH).max() < 3.0
    assert pose_arm_angles(BODY25, body, "body").shape == (60, 4)


def test_an_arm_classifier_in_the_body_frame_names_a_person_turned_side_on(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rng = np.random.default_rng(1)
    rest = np.array([172.0, 95.0, 8.0, 85.0])
    poses = tmp_path / "poses.csv"
    for label, centre in (("stop", CROSSED_HIGH), ("rest", rest)):
        body = np.full((80, len(BODY25), 2), np.nan)
        for i in range(80):
            joints9 = _body_3d(centre + rng.normal(0.0, 4.0, 4))
            body[i, [BODY25.index(n) for n in BODY_FRAME_JOINT_NAMES]] = joints9[:, :2]
        append_body_pose_rows(poses, label, body * 100.0)
    models = {}
    for angles in ("body", "image"):
        (tmp_path / f"{angles}.yaml").write_text(f"angles: {angles}\nnovelty: 0.9\n")
        models[angles] = tmp_path / f"{angles}.npz"
        assert train(poses, out=models[angles], none="rest", options=tmp_path / f"{angles}.yaml") == 0
    world = _turned(_body_3d(CROSSED_HIGH), 75.0, 10.0, 0.0)
    image = np.column_stack([world[:, :2] / world[:, 2:] * 0.3 + 0.5, world[:, 2]])
    operator = _mediapipe_skeleton(world, image)
    said = {a: arm_recognizer(m).recognize([operator], operator, 0.0)[0].name for a, m in models.items()}
    assert said == {"body": "stop", "image": NOTHING}
    (tmp_path / "bad.yaml").write_text("angles: sideways\n")
    capsys.readouterr()
    assert train(poses, out=tmp_path / "bad.npz", none="rest", options=tmp_path / "bad.yaml") == 2
    assert "angles must be one of image, body" in " ".join(capsys.readouterr().err.split())


def _openpose_person(world: np.ndarray, *, with_3d: bool = True) -> dict[str, list[float]]:
    """One BODY_25 person: the 2D list a camera at the origin would see, and the 3D list."""
    pixels = np.full((len(BODY25), 3), 0.0)
    xyz = np.full((len(BODY25), 4), 0.0)
    for row, name in enumerate(BODY_FRAME_JOINT_NAMES):
        j = BODY25.index(name)
        pixels[j] = (*(world[row, :2] / world[row, 2] * 500.0 + 640.0), 0.9)
        xyz[j] = (*world[row], 0.9)
    person = {"pose_keypoints_2d": pixels.ravel().tolist()}
    if with_3d:
        person["pose_keypoints_3d"] = xyz.ravel().tolist()
    return person


def test_openpose_3d_keypoints_are_world_landmarks_that_body_angles_use(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    side_on = _turned(_body_3d(CROSSED_HIGH), 75.0, 10.0, 0.0)
    folder = tmp_path / "frames"
    folder.mkdir()
    bad = _openpose_person(side_on)
    bad["pose_keypoints_3d"] = bad["pose_keypoints_3d"][:-4]  # one keypoint short
    for i, person in enumerate((_openpose_person(side_on), bad, _openpose_person(side_on, with_3d=False))):
        (folder / f"{i:03d}_keypoints.json").write_text(json.dumps({"people": [person]}))
    with open_source(str(folder), image_size=(1280, 720)) as frames:
        skeletons = [frame.skeletons[0] for frame in frames]
    assert skeletons[0].world is not None and skeletons[1].world is None and skeletons[2].world is None
    assert "pose_keypoints_3d has 96 values, not 100" in caplog.text
    assert circular_deviation(skeleton_arm_angles(skeletons[0], "body"), CROSSED_HIGH).max() < 1e-6
    assert circular_deviation(skeleton_arm_angles(skeletons[0], "image"), CROSSED_HIGH).max() > 30.0
    # A folder of class sub-folders with 3D in every frame is a dataset with world keypoints.
    dataset = tmp_path / "dataset" / "stop"
    dataset.mkdir(parents=True)
    for i in range(3):
        (dataset / f"{i:03d}_keypoints.json").write_text(json.dumps({"people": [_openpose_person(side_on)]}))
    poses = read_body_poses(tmp_path / "dataset")
    assert poses.world is not None and poses.world.shape == (3, len(BODY25), 3)
    angles = pose_arm_angles(poses.layout, poses.points, "body", poses.world)
    assert circular_deviation(angles, CROSSED_HIGH).max() < 1e-6


@pytest.mark.parametrize("layout", [MP_POSE33, BODY25, COCO18], ids=lambda layout: layout.name)
def test_a_live_frames_body_angles_are_the_numpy_forms_to_the_bit(layout: Layout) -> None:
    # The per-frame scalar path (body_arm_angle_row) against the numpy reference, on world
    # points, on image points alone (with and without an image size), and with joints lost.
    rng = np.random.default_rng(7)
    compared = 0
    for trial in range(150):
        points = rng.uniform(0.2, 0.8, (len(layout), 3))
        world = rng.normal(0.0, 0.3, (len(layout), 3)) if trial % 3 else None
        if trial % 5 == 0:
            points[rng.integers(0, len(layout), 2)] = np.nan
            if world is not None:
                world[rng.integers(0, len(layout), 2)] = np.nan
        size = None if trial % 7 == 0 else (640, 480)
        skeleton = Skeleton(layout, points, np.ones(len(layout)), image_size=size, world=world)
        reference = arm_angles_from_joints(skeleton_arm_points(skeleton, "body"))
        assert np.array_equal(np.array(body_arm_angle_row(skeleton)), reference, equal_nan=True)
        assert np.array_equal(skeleton_arm_angles(skeleton, "body"), reference, equal_nan=True)
        compared += int(np.isfinite(reference).any())
    assert compared > 50  # most draws give real angles, not only NaN
