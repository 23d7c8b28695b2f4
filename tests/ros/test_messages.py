"""Our Cyclone DDS message types put exactly ROS 2 Humble's CDR bytes on the wire.

The reference is the ROS 2 Humble type store of ``rosbags``, an independent pure-Python
implementation of ROS 2 serialisation. Every message type is filled with non-trivial values
generated from rosbags' own field definitions (so a field we named, typed or ordered
differently cannot be built or fails the byte comparison), serialised by cyclonedds and by
rosbags, and compared byte for byte, encapsulation header included.
"""

from __future__ import annotations

import dataclasses
import random
from typing import Any

import numpy as np
import pytest

pytest.importorskip("cyclonedds", reason="cyclonedds (Cyclone DDS for Python) is not installed")
pytest.importorskip("rosbags", reason="rosbags (the reference ROS 2 type store) is not installed")

from cyclonedds.idl import IdlStruct
from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_typestore

from wigwag.errors import ConfigError
from wigwag.ros import messages
from wigwag.ros.messages import MESSAGE_TYPES, Marker, Twist, Vector3, message_type
from wigwag.ros.names import dds_type_name

TYPESTORE = get_typestore(Stores.ROS2_HUMBLE)

#: Little-endian plain CDR (CDR_LE), as ROS 2 writes it.
CDR_LE_HEADER = b"\x00\x01\x00\x00"

REQUIRED = [
    "builtin_interfaces/msg/Time",
    "std_msgs/msg/Header",
    "std_msgs/msg/String",
    "geometry_msgs/msg/Vector3",
    "geometry_msgs/msg/Point",
    "geometry_msgs/msg/Quaternion",
    "geometry_msgs/msg/Pose",
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/PoseArray",
    "geometry_msgs/msg/Twist",
    "geometry_msgs/msg/TwistStamped",
    "geometry_msgs/msg/PoseWithCovariance",
    "geometry_msgs/msg/TwistWithCovariance",
    "visualization_msgs/msg/Marker",
    "visualization_msgs/msg/MarkerArray",
    "sensor_msgs/msg/CompressedImage",
    "nav_msgs/msg/MapMetaData",
    "nav_msgs/msg/OccupancyGrid",
    "nav_msgs/msg/Odometry",
]

_INT_RANGES = {
    "int8": (-128, 127),
    "uint8": (0, 255),
    "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1),
    "uint64": (0, 2**64 - 1),
}
_NUMPY = {
    "bool": np.bool_,
    "float32": np.float32,
    "float64": np.float64,
    **{k: getattr(np, k) for k in _INT_RANGES},
}


def _base_value(kind: str, rng: random.Random) -> Any:
    if kind == "bool":
        return rng.random() < 0.5
    if kind in _INT_RANGES:
        return rng.randint(*_INT_RANGES[kind])
    if kind == "float32":
        return rng.randint(-(2**15), 2**15) / 64  # exactly representable in single precision
    if kind == "float64":
        return rng.uniform(-1e4, 1e4)
    if kind == "string":
        # 1- to 4-byte UTF-8 characters, and varying lengths that shift the alignment after it.
        return "wigwag ñandú 手 🤖"[rng.randint(0, 16) :]
    raise AssertionError(f"no generator for ROS base type {kind}")


def _sample(typename: str, rng: random.Random) -> tuple[Any, Any]:
    """A populated (ours, rosbags') pair of the same message, built field by field from
    rosbags' definition of ``typename``."""
    ours_fields: dict[str, Any] = {}
    ref_fields: dict[str, Any] = {}
    for name, (node, detail) in TYPESTORE.fielddefs[typename][1]:
        ours_fields[name], ref_fields[name] = _field(node, detail, rng)
    return MESSAGE_TYPES[typename](**ours_fields), TYPESTORE.types[typename](**ref_fields)


def _field(node: Nodetype, detail: Any, rng: random.Random) -> tuple[Any, Any]:
    if node == Nodetype.BASE:
        value = _base_value(detail[0], rng)
        return value, value
    if node == Nodetype.NAME:
        return _sample(detail, rng)
    (sub_node, sub_detail), length = detail
    count = length if node == Nodetype.ARRAY else rng.randint(2, 5)
    pairs = [_field(sub_node, sub_detail, rng) for _ in range(count)]
    ours = [o for o, _ in pairs]
    if sub_node == Nodetype.BASE and sub_detail[0] != "string":
        # rosbags holds sequences and arrays of numbers as numpy arrays.
        return ours, np.array(ours, dtype=_NUMPY[sub_detail[0]])
    return ours, [r for _, r in pairs]


def _plain(value: Any) -> Any:
    """Nested dicts and lists of a message, ours or rosbags', for comparison."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        # rosbags' classes also hold their type name and constants as dataclass fields.
        msgtype = getattr(value, "__msgtype__", None)
        if msgtype is None:
            names = [f.name for f in dataclasses.fields(value)]
        else:
            names = [name for name, _ in TYPESTORE.fielddefs[msgtype][1]]
        return {name: _plain(getattr(value, name)) for name in names}
    if isinstance(value, np.generic):
        return value.item()
    return value


def _field_layout(cls: type[IdlStruct]) -> list[str]:
    return [f.name for f in dataclasses.fields(cls)]


def test_every_required_humble_type_is_defined() -> None:
    assert set(REQUIRED) <= set(MESSAGE_TYPES)


@pytest.mark.parametrize("typename", sorted(MESSAGE_TYPES))
def test_dds_type_name_is_the_one_ros2_uses(typename: str) -> None:
    assert MESSAGE_TYPES[typename].__idl_typename__ == dds_type_name(typename)


@pytest.mark.parametrize("typename", sorted(MESSAGE_TYPES))
def test_fields_match_humble_in_name_and_order(typename: str) -> None:
    expected = [name for name, _ in TYPESTORE.fielddefs[typename][1]]
    assert _field_layout(MESSAGE_TYPES[typename]) == expected


@pytest.mark.parametrize("typename", sorted(MESSAGE_TYPES))
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_cdr_bytes_equal_rosbags_humble(typename: str, seed: int) -> None:
    ours, reference = _sample(typename, random.Random(f"{typename}/{seed}"))

    wire = ours.serialize()
    expected = bytes(TYPESTORE.serialize_cdr(reference, typename))

    assert wire[:4] == CDR_LE_HEADER
    assert wire == expected


@pytest.mark.parametrize("typename", sorted(MESSAGE_TYPES))
def test_rosbags_reads_our_bytes_back_to_the_same_values(typename: str) -> None:
    ours, _ = _sample(typename, random.Random(typename))

    decoded = TYPESTORE.deserialize_cdr(ours.serialize(), typename)

    assert _plain(decoded) == _plain(ours)


@pytest.mark.parametrize("typename", sorted(MESSAGE_TYPES))
def test_our_bytes_round_trip_through_our_deserialiser(typename: str) -> None:
    ours, reference = _sample(typename, random.Random(typename))
    cls = MESSAGE_TYPES[typename]

    assert cls.deserialize(ours.serialize()) == ours
    assert cls.deserialize(bytes(TYPESTORE.serialize_cdr(reference, typename))) == ours


@pytest.mark.parametrize("typename", sorted(MESSAGE_TYPES))
def test_default_message_with_empty_strings_and_sequences_is_read_by_rosbags(typename: str) -> None:
    ours = MESSAGE_TYPES[typename]()

    decoded = TYPESTORE.deserialize_cdr(ours.serialize(), typename)

    assert _plain(decoded) == _plain(ours)
    assert MESSAGE_TYPES[typename].deserialize(ours.serialize()) == ours


def test_defaults_are_ros2_defaults() -> None:
    assert messages.Quaternion() == messages.Quaternion(0.0, 0.0, 0.0, 1.0)
    assert messages.PoseWithCovariance().covariance == [0.0] * 36
    assert messages.Twist().linear == Vector3(0.0, 0.0, 0.0)


def test_twist_bytes_are_the_documented_cdr_layout() -> None:
    wire = Twist(linear=Vector3(1.0, 2.0, 3.0), angular=Vector3(4.0, 5.0, 6.0)).serialize()

    assert wire == CDR_LE_HEADER + np.array([1, 2, 3, 4, 5, 6], dtype="<f8").tobytes()


def test_marker_carries_humble_constants() -> None:
    marker_def = dict(
        (name, value) for name, _, value in TYPESTORE.fielddefs["visualization_msgs/msg/Marker"][0]
    )

    ours = {name: getattr(Marker, name) for name in marker_def}

    assert ours == marker_def


def test_message_type_finds_long_and_short_names() -> None:
    assert message_type("geometry_msgs/msg/Twist") is Twist
    assert message_type("geometry_msgs/Twist") is Twist


def test_message_type_rejects_unknown_names_with_a_hint() -> None:
    with pytest.raises(ConfigError, match="did you mean geometry_msgs/msg/Twist"):
        message_type("geometry_msgs/msg/Twits")


def test_every_exported_name_exists() -> None:
    assert all(hasattr(messages, name) for name in messages.__all__)
