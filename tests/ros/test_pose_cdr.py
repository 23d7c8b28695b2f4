"""The fast PoseArray CDR gives the generic serialiser's bytes and rosbags' (ROS 2 Humble's)."""

from __future__ import annotations

import math
import random
import struct

import numpy as np
import pytest

pytest.importorskip("cyclonedds", reason="cyclonedds (Cyclone DDS for Python) is not installed")
pytest.importorskip("rosbags", reason="rosbags (the reference ROS 2 type store) is not installed")

from cyclonedds.idl._support import Endianness
from rosbags.typesys import Stores, get_typestore

from wigwag.ros.codec import points_from_pose_array, pose_array_from_skeleton
from wigwag.ros.messages import Header, Point, Pose, PoseArray, Quaternion, Time
from wigwag.ros.pose_cdr import pack_pose_array, unpack_pose_array
from wigwag.skeletons import MP_HAND21, MP_POSE33
from wigwag.types import Skeleton

TYPESTORE = get_typestore(Stores.ROS2_HUMBLE)
POSE_ARRAY = "geometry_msgs/msg/PoseArray"
#: NaN with other bit patterns (sign, payload) than float("nan"), and the infinities.
ODD_FLOATS = [
    struct.unpack("<d", struct.pack("<Q", 0xFFF8000000000001))[0],
    struct.unpack("<d", struct.pack("<Q", 0x7FF4000000000000))[0],
    math.inf,
    -math.inf,
    -0.0,
    5e-324,
]
#: Frame ids of every length mod 4 (the sequence length after them moves), and 1- to 4-byte
#: UTF-8 characters.
FRAME_IDS = ["", "a", "ab", "abc", "abcd", "camera", "camera_1", "ñ", "手", "🤖", "wigwag ñandú 手 🤖/x"]


def _value(rng: random.Random) -> float:
    roll = rng.random()
    if roll < 0.1:
        return math.nan
    if roll < 0.2:
        return rng.choice(ODD_FLOATS)
    return rng.uniform(-10, 10)


def _message(rng: random.Random, n: int, frame_id: str) -> PoseArray:
    poses = [
        Pose(Point(*(_value(rng) for _ in range(3))), Quaternion(*(_value(rng) for _ in range(4))))
        for _ in range(n)
    ]
    stamp = Time(sec=rng.randint(-(2**31), 2**31 - 1), nanosec=rng.randint(0, 2**32 - 1))
    return PoseArray(header=Header(stamp=stamp, frame_id=frame_id), poses=poses)


def _rosbags(message: PoseArray) -> bytes:
    types = TYPESTORE.types
    ref = types[POSE_ARRAY](
        header=types["std_msgs/msg/Header"](
            stamp=types["builtin_interfaces/msg/Time"](
                sec=message.header.stamp.sec, nanosec=message.header.stamp.nanosec
            ),
            frame_id=message.header.frame_id,
        ),
        poses=[
            types["geometry_msgs/msg/Pose"](
                position=types["geometry_msgs/msg/Point"](x=p.position.x, y=p.position.y, z=p.position.z),
                orientation=types["geometry_msgs/msg/Quaternion"](
                    x=p.orientation.x, y=p.orientation.y, z=p.orientation.z, w=p.orientation.w
                ),
            )
            for p in message.poses
        ],
    )
    return bytes(TYPESTORE.serialize_cdr(ref, POSE_ARRAY))


def _bits(message: PoseArray) -> list[bytes]:
    """The float64 bit patterns of every pose value: NaN != NaN, so compare these."""
    return [
        struct.pack(
            "<7d", p.position.x, p.position.y, p.position.z, *(getattr(p.orientation, a) for a in "xyzw")
        )
        for p in message.poses
    ]


def _cases() -> list[tuple[int, str]]:
    return [(n, frame_id) for frame_id in FRAME_IDS for n in (0, 1, 21, 33)] + [
        (random.Random(i).randint(0, 80), FRAME_IDS[i % len(FRAME_IDS)]) for i in range(40)
    ]


@pytest.mark.parametrize(("n", "frame_id"), _cases())
def test_fast_bytes_equal_the_generic_serialiser_and_rosbags(n: int, frame_id: str) -> None:
    message = _message(random.Random(f"{n}/{frame_id}"), n, frame_id)

    fast = message.serialize()

    assert fast == message.__idl__.serialize(message)
    assert fast == _rosbags(message)


@pytest.mark.parametrize(("n", "frame_id"), _cases())
def test_fast_reading_gives_the_generic_deserialiser_message(n: int, frame_id: str) -> None:
    message = _message(random.Random(f"read/{n}/{frame_id}"), n, frame_id)
    wire = message.__idl__.serialize(message)

    fast = PoseArray.deserialize(wire)
    generic = PoseArray.__idl__.deserialize(wire)

    assert fast.header == generic.header == message.header
    assert _bits(fast) == _bits(generic) == _bits(message)
    assert fast.serialize() == wire


def test_a_skeleton_of_33_or_21_points_with_missing_joints_keeps_its_bytes() -> None:
    rng = np.random.default_rng(0)
    for layout in (MP_POSE33, MP_HAND21):
        points = rng.random((len(layout.joints), 3))
        points[::5] = np.nan  # missing joints stay NaN on the wire
        skeleton = Skeleton(layout=layout, points=points, scores=np.ones(len(points)))
        message = pose_array_from_skeleton(skeleton, 12.345, frame_id="camera")

        wire = message.serialize()

        assert wire == message.__idl__.serialize(message) == _rosbags(message)
        np.testing.assert_array_equal(points_from_pose_array(PoseArray.deserialize(wire)), points)


def test_other_encodings_go_through_the_generic_serialiser() -> None:
    message = _message(random.Random(1), 33, "camera")

    for options in ({"endianness": Endianness.Big}, {"use_version_2": True}):
        wire = message.serialize(**options)  # type: ignore[arg-type]
        assert wire == message.__idl__.serialize(message, **options)
        assert _bits(PoseArray.deserialize(wire)) == _bits(message)
    assert unpack_pose_array(message.serialize(endianness=Endianness.Big)) is None


def test_truncated_bytes_raise_as_the_generic_deserialiser_does() -> None:
    wire = _message(random.Random(2), 33, "camera").serialize()

    for cut in (3, 10, 20, len(wire) - 1):
        assert unpack_pose_array(wire[:cut]) is None
        with pytest.raises(Exception) as generic:
            PoseArray.__idl__.deserialize(wire[:cut])
        with pytest.raises(generic.type):
            PoseArray.deserialize(wire[:cut])


def test_values_the_generic_serialiser_refuses_are_refused_the_same_way() -> None:
    bad_float = PoseArray(poses=[Pose(Point(x="1.0"))])  # type: ignore[arg-type]
    bad_stamp = PoseArray(header=Header(stamp=Time(sec=2**31)))

    for message in (bad_float, bad_stamp):
        with pytest.raises(Exception) as generic:
            message.__idl__.serialize(message)
        with pytest.raises(generic.type):
            message.serialize()


def test_pack_rejects_a_pose_of_the_wrong_length() -> None:
    with pytest.raises(ValueError, match="7 numbers"):
        pack_pose_array(0, 0, "camera", [(1.0, 2.0, 3.0)])
