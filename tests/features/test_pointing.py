"""Pointing rays, pointing detectors and their projection into the robot frame, on
constructed skeletons whose geometry is known, and on MediaPipe's own pointing hands."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from wigwag.features.pointing import (
    CameraMount,
    PointingRay,
    arm_pointing_angles,
    arm_pointing_ray,
    body_image_x,
    detect_arm_pointing,
    detect_hand_pointing,
    floor_reach,
    hand_pointing_ray,
    operator_position,
    pointing_in_robot_frame,
)
from wigwag.skeletons import BODY25, MP_HAND21, MP_POSE33, convert
from wigwag.sources.datasets import read_body_pose_csv
from wigwag.sources.mediapipe_text import read_landmarks_text
from wigwag.types import Layout, Skeleton

IMAGE_SIZE = (640, 480)
PIXELS_PER_METRE = 300.0

# A person facing the camera, in MediaPipe's world axes (metres, x to the image's right,
# y down, z away from the camera, origin between the hips). Facing the camera, their right
# side is on the image's left.
TORSO = {
    "right_shoulder": (-0.2, -0.5, 0.0),
    "left_shoulder": (0.2, -0.5, 0.0),
    "right_hip": (-0.12, 0.0, 0.0),
    "left_hip": (0.12, 0.0, 0.0),
    "nose": (0.0, -0.7, 0.0),
}
RIGHT_ARM_DOWN = {"right_elbow": (-0.22, -0.22, 0.0), "right_wrist": (-0.23, 0.05, 0.0)}
LEFT_ARM_DOWN = {"left_elbow": (0.22, -0.22, 0.0), "left_wrist": (0.23, 0.05, 0.0)}


def _arm(side: str, direction: tuple[float, float, float], *, bend: float = 0.0) -> dict[str, tuple]:
    """An arm from its shoulder along ``direction`` (world axes), upper arm and forearm
    0.27 m each, the forearm turned ``bend`` degrees towards straight down."""
    shoulder = np.array(TORSO[f"{side}_shoulder"])
    d = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    elbow = shoulder + 0.27 * d
    a = math.radians(bend)
    forearm = d * math.cos(a) + np.array([0.0, 1.0, 0.0]) * math.sin(a)
    wrist = elbow + 0.27 * forearm / np.linalg.norm(forearm)
    return {f"{side}_elbow": tuple(elbow), f"{side}_wrist": tuple(wrist)}


def _body(world: dict[str, tuple], *, layout: Layout = MP_POSE33, with_world: bool = True) -> Skeleton:
    """A body skeleton whose image points are the world points seen by an orthographic
    camera (isotropic pixels), so 2D and 3D rays agree where depth does not matter."""
    points = np.full((len(layout), 3), np.nan)
    world_points = np.full((len(layout), 3), np.nan)
    for name, xyz in world.items():
        i = layout.index(name)
        world_points[i] = xyz
        points[i] = (
            0.5 + xyz[0] * PIXELS_PER_METRE / IMAGE_SIZE[0],
            0.5 + xyz[1] * PIXELS_PER_METRE / IMAGE_SIZE[1],
            xyz[2] * PIXELS_PER_METRE / IMAGE_SIZE[0],
        )
    return Skeleton(
        layout=layout,
        points=points,
        scores=np.where(np.isnan(points[:, 0]), 0.0, 0.9),
        world=world_points if with_world else None,
        image_size=IMAGE_SIZE,
    )


def _pointing_right_arm(direction: tuple[float, float, float]) -> Skeleton:
    return _body(TORSO | LEFT_ARM_DOWN | _arm("right", direction))


def _hand(angle: float, *, open_fingers: tuple[str, ...] = ("index_finger",), world: bool = True) -> Skeleton:
    """A right hand in the image plane whose palm axis (wrist → knuckles) points at
    ``angle`` degrees (image axes: 0 to the image's right, 90 down); listed fingers are
    straight along that axis, the others folded back over the palm."""
    a = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle))])
    b = np.array([-a[1], a[0]])
    joints = {
        "wrist": 0 * a,
        "thumb_cmc": 0.2 * a + 0.4 * b,
        "thumb_mcp": 0.45 * a + 0.6 * b,
        "thumb_ip": 0.7 * a + 0.75 * b,
        "thumb_tip": 0.9 * a + 0.85 * b,
    }
    knuckles = {
        "index_finger": 1.0 * a + 0.3 * b,
        "middle_finger": 1.05 * a + 0.1 * b,
        "ring_finger": 1.0 * a - 0.1 * b,
        "pinky": 0.9 * a - 0.3 * b,
    }
    for finger, mcp in knuckles.items():
        joints[f"{finger}_mcp"] = mcp
        if finger in open_fingers:
            joints |= {f"{finger}_pip": mcp + 0.4 * a, f"{finger}_dip": mcp + 0.65 * a}
            joints[f"{finger}_tip"] = mcp + 0.85 * a
        else:
            joints[f"{finger}_pip"] = mcp + 0.35 * a
            joints[f"{finger}_dip"] = mcp + 0.15 * a + 0.05 * b
            joints[f"{finger}_tip"] = mcp + 0.1 * a - 0.05 * b
    metres = 0.08
    world_points = np.array([[*(joints[name] * metres), 0.0] for name in MP_HAND21.joints])
    points = np.column_stack(
        [
            0.5 + world_points[:, 0] * PIXELS_PER_METRE * 4 / IMAGE_SIZE[0],
            0.5 + world_points[:, 1] * PIXELS_PER_METRE * 4 / IMAGE_SIZE[1],
            np.zeros(len(MP_HAND21)),
        ]
    )
    return Skeleton(
        layout=MP_HAND21,
        points=points,
        scores=np.full(len(MP_HAND21), 0.95),
        world=world_points if world else None,
        handedness="right",
        image_size=IMAGE_SIZE,
    )


def _with_nan(skeleton: Skeleton, name: str) -> Skeleton:
    points = skeleton.points.copy()
    points[skeleton.layout.index(name)] = np.nan
    world = None
    if skeleton.world is not None:
        world = skeleton.world.copy()
        world[skeleton.layout.index(name)] = np.nan
    return Skeleton(
        skeleton.layout, points, skeleton.scores, world, skeleton.handedness, image_size=skeleton.image_size
    )


def _mirrored(skeleton: Skeleton) -> Skeleton:
    """The same skeleton as a horizontally flipped (selfie) image shows it."""
    points = skeleton.points * np.array([-1.0, 1.0, 1.0]) + np.array([1.0, 0.0, 0.0])
    world = None if skeleton.world is None else skeleton.world * np.array([-1.0, 1.0, 1.0])
    return Skeleton(skeleton.layout, points, skeleton.scores, world, image_size=skeleton.image_size)


# --- rays in camera axes -----------------------------------------------------------------


@pytest.mark.parametrize("source", ["world", "image", "image_depth"])
def test_an_arm_pointing_to_the_operators_right_reaches_to_the_image_left(source: str) -> None:
    ray = arm_pointing_ray(_pointing_right_arm((-1.0, 0.0, 0.0)), "right", source=source)  # type: ignore[arg-type]
    assert ray is not None
    assert ray.source == source
    assert ray.joints == ("right_shoulder", "right_wrist")
    np.testing.assert_allclose(ray.direction, [-1.0, 0.0, 0.0], atol=1e-9)


def test_auto_source_uses_world_landmarks_when_present_and_image_points_otherwise() -> None:
    body = TORSO | LEFT_ARM_DOWN | _arm("right", (-1.0, 0.0, -1.0))
    with_world = arm_pointing_ray(_body(body), "right")
    without = arm_pointing_ray(_body(body, with_world=False), "right")
    assert with_world is not None and without is not None
    assert with_world.source == "world" and without.source == "image"
    np.testing.assert_allclose(with_world.direction, [-math.sqrt(0.5), 0.0, -math.sqrt(0.5)], atol=1e-9)
    # The image sees no depth: the same arm is purely sideways there.
    np.testing.assert_allclose(without.direction, [-1.0, 0.0, 0.0], atol=1e-9)


def test_the_elbow_to_wrist_ray_follows_the_forearm() -> None:
    body = _body(TORSO | LEFT_ARM_DOWN | _arm("right", (-1.0, 0.0, 0.0), bend=90.0))
    forearm = arm_pointing_ray(body, "right", start="elbow")
    whole_arm = arm_pointing_ray(body, "right")
    assert forearm is not None and whole_arm is not None
    assert forearm.joints == ("right_elbow", "right_wrist")
    np.testing.assert_allclose(forearm.direction, [0.0, 1.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(whole_arm.direction, [-math.sqrt(0.5), math.sqrt(0.5), 0.0], atol=1e-9)


def test_arm_rays_work_for_any_layout_with_the_joints() -> None:
    body25 = convert(_pointing_right_arm((-1.0, 0.0, 0.0)), BODY25)
    ray = arm_pointing_ray(body25, "right")
    assert ray is not None
    np.testing.assert_allclose(ray.direction, [-1.0, 0.0, 0.0], atol=1e-9)
    assert arm_pointing_ray(_hand(0.0), "right") is None  # a hand has no shoulder


@pytest.mark.parametrize("joint", ["right_shoulder", "right_wrist"])
def test_a_missing_joint_gives_no_arm_ray(joint: str) -> None:
    body = _with_nan(_pointing_right_arm((-1.0, 0.0, 0.0)), joint)
    for source in ("world", "image"):
        assert arm_pointing_ray(body, "right", source=source) is None


def test_low_scoring_joints_give_no_ray_when_a_minimum_is_asked() -> None:
    body = _pointing_right_arm((-1.0, 0.0, 0.0))
    assert arm_pointing_ray(body, "right", min_score=0.5) is not None
    assert arm_pointing_ray(body, "right", min_score=0.95) is None


def test_coincident_joints_give_no_ray() -> None:
    body = _body(TORSO | LEFT_ARM_DOWN | {"right_elbow": (-0.2, -0.5, 0.0), "right_wrist": (-0.2, -0.5, 0.0)})
    assert arm_pointing_ray(body, "right") is None


def test_asking_for_world_landmarks_a_skeleton_lacks_is_an_error() -> None:
    body = _body(TORSO | LEFT_ARM_DOWN | _arm("right", (-1.0, 0.0, 0.0)), with_world=False)
    with pytest.raises(ValueError, match="world landmarks"):
        arm_pointing_ray(body, "right", source="world")


@pytest.mark.parametrize("source", ["world", "image"])
def test_a_hand_ray_runs_from_the_wrist_to_the_hand_centre_or_the_index_tip(source: str) -> None:
    hand = _hand(180.0)  # palm axis to the image's left
    centre = hand_pointing_ray(hand, source=source)  # type: ignore[arg-type]
    tip = hand_pointing_ray(hand, to="index_tip", source=source)  # type: ignore[arg-type]
    assert centre is not None and tip is not None
    assert centre.joints == ("wrist", "hand_centre") and tip.joints == ("wrist", "index_finger_tip")
    # The knuckles' sideways offsets cancel, so the palm's centre lies on its axis.
    np.testing.assert_allclose(centre.direction, [-1.0, 0.0, 0.0], atol=1e-9)
    index_tip = np.array([-1.85, -0.3]) / np.hypot(1.85, 0.3)
    np.testing.assert_allclose(tip.direction[:2], index_tip, atol=1e-9)


def test_a_hand_with_a_missing_palm_joint_gives_no_centre_ray_but_an_index_ray() -> None:
    hand = _with_nan(_hand(0.0), "ring_finger_mcp")
    assert hand_pointing_ray(hand) is None
    assert hand_pointing_ray(hand, to="index_tip") is not None
    assert hand_pointing_ray(_with_nan(_hand(0.0), "wrist"), to="index_tip") is None


def test_hand_rays_need_a_hand_skeleton() -> None:
    with pytest.raises(ValueError, match="MP_HAND21"):
        hand_pointing_ray(_pointing_right_arm((-1.0, 0.0, 0.0)))


# --- detectors -------------------------------------------------------------------------


def test_a_straight_arm_held_out_sideways_is_pointing_with_that_arm() -> None:
    for source in ("world", "image"):
        detection = detect_arm_pointing(_pointing_right_arm((-1.0, 0.0, 0.0)), source=source)
        assert detection.is_pointing and detection.side == "right"
        assert detection.confidence == pytest.approx(1.0)
    left = detect_arm_pointing(_body(TORSO | RIGHT_ARM_DOWN | _arm("left", (1.0, 0.3, -0.5))))
    assert left.is_pointing and left.side == "left"


def test_the_arm_angles_are_180_straight_and_90_held_out_level() -> None:
    elbow, lifted = arm_pointing_angles(_pointing_right_arm((-1.0, 0.0, 0.0)), "right")
    assert elbow == pytest.approx(180.0)
    # The torso line runs from the shoulder (-0.2, -0.5) to the hip (-0.12, 0): not quite vertical.
    assert lifted == pytest.approx(90.0 + math.degrees(math.atan2(0.08, 0.5)))


@pytest.mark.parametrize(
    ("arms", "why"),
    [
        (RIGHT_ARM_DOWN | LEFT_ARM_DOWN, "arms hanging down"),
        (LEFT_ARM_DOWN | _arm("right", (-1.0, 0.0, 0.0), bend=80.0), "elbow bent"),
        (LEFT_ARM_DOWN | _arm("right", (0.0, -1.0, 0.0)), "arm straight up"),
        (_arm("right", (-1.0, 0.0, 0.0)) | _arm("left", (1.0, 0.0, 0.0)), "both arms out (T pose)"),
    ],
)
def test_poses_that_are_not_pointing_are_not(arms: dict[str, tuple], why: str) -> None:
    detection = detect_arm_pointing(_body(TORSO | arms))
    assert not detection.is_pointing, why
    assert detection.side is None
    assert detection.confidence < 0.5


def test_missing_arm_joints_are_never_pointing() -> None:
    body = _with_nan(_with_nan(_pointing_right_arm((-1.0, 0.0, 0.0)), "right_elbow"), "left_wrist")
    detection = detect_arm_pointing(body)
    assert not detection.is_pointing and detection.confidence == 0.0


def test_a_stooped_torso_is_not_pointing() -> None:
    # The whole body turned 90 degrees (a plank): the arm is straight and away from the body.
    upright = TORSO | LEFT_ARM_DOWN | _arm("right", (-1.0, 0.0, 0.0))
    lying = {name: (xyz[1], -xyz[0], xyz[2]) for name, xyz in upright.items()}
    assert detect_arm_pointing(_body(upright)).is_pointing
    detection = detect_arm_pointing(_body(lying))
    assert not detection.is_pointing and detection.scores["upright"] == 0.0
    # Without hips the tilt is unknown and not held against the pose.
    no_hips = {name: xyz for name, xyz in upright.items() if not name.endswith("hip")}
    assert detect_arm_pointing(_body(no_hips)).is_pointing


def test_a_bent_other_arm_does_not_spoil_the_pointing_arm() -> None:
    # A traffic officer's turn signal: one arm out, the other lifted and bent, beckoning.
    beckoning = _arm("left", (1.0, 0.0, 0.0), bend=-100.0)
    detection = detect_arm_pointing(_body(TORSO | beckoning | _arm("right", (-1.0, 0.3, 0.0))))
    assert detection.scores["left_elbow"] < 100.0 and detection.scores["left_lifted"] > 0.4
    assert detection.is_pointing and detection.side == "right"


@pytest.mark.realdata
def test_one_arm_signals_of_a_real_body_pose_dataset_point_and_two_arm_poses_do_not(
    shared_data: Path,
) -> None:
    dataset = read_body_pose_csv(shared_data / "body_poses/body25_poses/BodyPose_Dataset.csv")
    found: dict[str, list[str | None]] = {}
    for label, xy in zip(dataset.labels, dataset.points, strict=True):
        points = np.column_stack([xy, np.zeros(len(xy))])
        detection = detect_arm_pointing(Skeleton(dataset.layout, points, np.ones(len(xy))))
        found.setdefault(str(label), []).append(detection.side)
    for label in ("Traffic_LeftTurn", "Traffic_RightTurn", "Traffic_BackStop"):
        sides = [side for side in found[label] if side is not None]
        assert len(sides) >= 0.8 * len(found[label]), label
        assert max(sides.count("left"), sides.count("right")) >= 0.99 * len(sides), label
    for label in (
        "Stand",
        "T",
        "Yoga_Warrior2_left",
        "Yoga_Warrior2_right",
        "MilitarySalute",
        "Traffic_AllStop",
    ):
        pointing = sum(side is not None for side in found[label])
        assert pointing <= 0.01 * len(found[label]), label


def test_an_index_finger_alone_is_a_pointing_hand_and_others_are_not() -> None:
    pointing = detect_hand_pointing(_hand(-90.0))
    assert pointing.is_pointing and pointing.side == "right" and pointing.confidence == pytest.approx(1.0)
    with_thumb = detect_hand_pointing(_hand(30.0, open_fingers=("thumb", "index_finger")))
    assert with_thumb.is_pointing
    every_finger = ("thumb", "index_finger", "middle_finger", "ring_finger", "pinky")
    assert not detect_hand_pointing(_hand(-90.0, open_fingers=every_finger)).is_pointing
    assert not detect_hand_pointing(_hand(-90.0, open_fingers=())).is_pointing
    assert not detect_hand_pointing(_hand(-90.0, open_fingers=("index_finger", "middle_finger"))).is_pointing
    missing = detect_hand_pointing(_with_nan(_hand(-90.0), "index_finger_tip"))
    assert not missing.is_pointing and missing.confidence == 0.0


@pytest.mark.realdata
def test_mediapipes_pointing_up_hands_point_up_and_sideways(shared_data: Path) -> None:
    folder = shared_data / "hand_landmarks/mediapipe_expected"
    for name, expected in (
        ("pointing_up_landmarks.pbtxt", np.array([0.0, -1.0])),
        ("pointing_up_rotated_landmarks.pbtxt", np.array([1.0, 0.0])),
    ):
        (hand,) = read_landmarks_text(folder / name)
        assert detect_hand_pointing(hand).is_pointing, name
        for source in ("world", "image"):
            ray = hand_pointing_ray(hand, to="index_tip", source=source)
            assert ray is not None
            assert float(ray.direction[:2] @ expected) > 0.9, (name, source, ray.direction)
    for name in ("fist_landmarks.pbtxt", "victory_landmarks.pbtxt", "thumb_up_landmarks.pbtxt"):
        (hand,) = read_landmarks_text(folder / name)
        assert not detect_hand_pointing(hand).is_pointing, name


# --- the robot frame ---------------------------------------------------------------------


def _robot(skeleton: Skeleton, mount: CameraMount | None = None, **kwargs: float) -> np.ndarray:
    ray = arm_pointing_ray(skeleton, "right")
    assert ray is not None
    pointing = pointing_in_robot_frame(ray, mount, **kwargs)
    assert pointing is not None
    return pointing.v


@pytest.mark.parametrize(
    ("world_direction", "robot_v", "meaning"),
    [
        ((-1.0, 0.0, 0.0), (0.0, 1.0), "the operator's right is the robot's left"),
        ((1.0, 0.0, 0.0), (0.0, -1.0), "the operator's left is the robot's right"),
        ((0.0, 0.0, -1.0), (-1.0, 0.0), "towards the camera is behind the robot"),
        ((0.0, 0.0, 1.0), (1.0, 0.0), "away from the camera is ahead of the robot"),
        (
            (-1.0, 0.3, -1.0),
            (-math.sqrt(0.5), math.sqrt(0.5)),
            "towards the camera, to their right: behind the robot, to its left",
        ),
    ],
)
def test_a_default_mount_turns_camera_rays_into_the_robot_frame(
    world_direction: tuple[float, float, float], robot_v: tuple[float, float], meaning: str
) -> None:
    v = _robot(_pointing_right_arm(world_direction))
    np.testing.assert_allclose(v, robot_v, atol=1e-9, err_msg=meaning)


def test_without_depth_pointing_at_the_camera_has_no_floor_direction() -> None:
    body = _body(TORSO | LEFT_ARM_DOWN | _arm("right", (0.0, 0.15, -1.0)), with_world=False)
    ray = arm_pointing_ray(body, "right")
    assert ray is not None and ray.source == "image"
    # In the image the arm only droops a little: a mostly vertical, depth-free ray.
    assert pointing_in_robot_frame(ray) is None
    sideways = _body(TORSO | LEFT_ARM_DOWN | _arm("right", (-1.0, 0.0, -1.0)), with_world=False)
    np.testing.assert_allclose(_robot(sideways), [0.0, 1.0], atol=1e-9)


def test_a_mirrored_image_with_a_mirrored_mount_gives_the_same_direction() -> None:
    body = _pointing_right_arm((-1.0, 0.0, -0.5))
    plain = _robot(body)
    selfie = arm_pointing_ray(_mirrored(body), "right")
    assert selfie is not None
    mirrored = pointing_in_robot_frame(selfie, CameraMount(mirrored=True))
    unmirrored = pointing_in_robot_frame(selfie, CameraMount())
    assert mirrored is not None and unmirrored is not None
    np.testing.assert_allclose(mirrored.v, plain, atol=1e-9)
    np.testing.assert_allclose(unmirrored.v, plain * np.array([1.0, -1.0]), atol=1e-9)
    # The shoulder's bearing flips back too: the operator stays where they are.
    ray = arm_pointing_ray(body, "right")
    assert ray is not None
    original = pointing_in_robot_frame(ray)
    assert original is not None
    np.testing.assert_allclose(mirrored.operator_xy, original.operator_xy, atol=1e-9)


def test_the_mount_rotation_follows_rep_103() -> None:
    ahead = np.array([0.0, 0.0, 1.0])  # the optical axis
    np.testing.assert_allclose(CameraMount().to_robot(ahead), [1.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(CameraMount(yaw=math.pi / 2).to_robot(ahead), [0.0, 1.0, 0.0], atol=1e-12)
    down = CameraMount(pitch=math.radians(30.0)).to_robot(ahead)
    np.testing.assert_allclose(down, [math.cos(math.radians(30)), 0.0, -0.5], atol=1e-12)
    rotation = CameraMount(yaw=0.3, pitch=-0.2, mirrored=True).rotation()
    np.testing.assert_allclose(np.abs(np.linalg.det(rotation)), 1.0)
    np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)


def test_elevation_and_reach_come_from_the_vertical_part_of_the_ray() -> None:
    ray = PointingRay(np.array([0.0, 0.5, math.sqrt(0.75)]), "world", ("a", "b"), np.array([0.5, 0.5]))
    pointing = pointing_in_robot_frame(ray, hand_height=1.2)
    assert pointing is not None
    np.testing.assert_allclose(pointing.v, [1.0, 0.0], atol=1e-12)
    assert pointing.elevation == pytest.approx(math.radians(30.0))
    assert pointing.reach == pytest.approx(1.2 / math.tan(math.radians(30.0)))
    assert floor_reach(-0.1, 1.2) == math.inf
    straight_down = PointingRay(np.array([0.0, 1.0, 0.0]), "world", ("a", "b"))
    assert pointing_in_robot_frame(straight_down) is None


def test_the_operator_stands_at_the_assumed_distance_along_their_bearing() -> None:
    mount = CameraMount(x=0.2, horizontal_fov=math.radians(90.0))
    np.testing.assert_allclose(operator_position(mount, distance=1.5), [1.7, 0.0], atol=1e-12)  # type: ignore[arg-type]
    # At the image's left edge of a 90-degree view the bearing is 45 degrees to the left.
    left = operator_position(mount, distance=2.0, image_x=0.0)
    np.testing.assert_allclose(left, [0.2 + math.sqrt(2.0), math.sqrt(2.0)], atol=1e-12)  # type: ignore[arg-type]
    assert operator_position(mount, distance=math.nan) is None


def test_the_operator_bearing_uses_the_body_centre_when_given() -> None:
    body = _pointing_right_arm((-1.0, 0.0, 0.0))
    assert body_image_x(body) == pytest.approx(0.5)
    ray = arm_pointing_ray(body, "right")
    assert ray is not None
    from_shoulder = pointing_in_robot_frame(ray, operator_distance=2.0)
    from_body = pointing_in_robot_frame(ray, operator_distance=2.0, operator_image_x=body_image_x(body))
    assert from_shoulder is not None and from_body is not None
    # The right shoulder is on the image's left, so a little to the robot's left.
    assert from_shoulder.operator_xy[1] > 0.0
    np.testing.assert_allclose(from_body.operator_xy, [2.0, 0.0], atol=1e-12)


def test_camera_mounts_reject_nonsense() -> None:
    with pytest.raises(ValueError, match="finite"):
        CameraMount(z=math.nan)
    with pytest.raises(ValueError, match="horizontal_fov"):
        CameraMount(horizontal_fov=0.0)
