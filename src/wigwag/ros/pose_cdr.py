"""Fast plain-CDR bytes of ``geometry_msgs/PoseArray``, the message of every skeleton a frame.

Cyclone DDS's Python serialiser walks a message field by field, which for a 33-point
skeleton costs about 0.4 ms each way, more than the DDS hop itself. A PoseArray's layout is
fixed, so this module writes and reads it in a few calls: the header (stamp, frame_id),
the sequence length, then the poses as one block of float64 (position x, y, z and
orientation x, y, z, w per pose) with one ``struct`` pack (which checks every value as
the reference does) and one ``np.frombuffer``.

The bytes are those of the reference serialiser (``PoseArray.__idl__``, which
:class:`wigwag.ros.messages.PoseArray` falls back to for anything else): little-endian
XCDR1 (encapsulation ``00 01 00 00``), every field aligned to its size counted from the end
of the 4-byte encapsulation header, the string as a uint32 length that includes its NUL,
no padding after the last field. NaN positions keep their bit patterns. Tests compare both
serialisers and rosbags' on many messages.

Nothing here imports cyclonedds: the functions take and give plain values.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from functools import lru_cache
from itertools import chain

import numpy as np

__all__ = ["FLOATS_PER_POSE", "pack_pose_array", "unpack_pose_array"]

#: Position x, y, z then orientation x, y, z, w.
FLOATS_PER_POSE = 7
#: Plain CDR, little endian, XCDR1: what ROS 2 nodes exchange.
_CDR_LE = b"\x00\x01\x00\x00"
_ENCAPSULATION = 4
_STAMP_AND_LENGTH = struct.Struct("<iII")  # sec, nanosec, frame_id length with its NUL
_UINT32 = struct.Struct("<I")
_FLOAT64 = np.dtype("<f8")


def _pad(offset: int, alignment: int) -> int:
    return -offset % alignment


@lru_cache(maxsize=64)
def _frame_part(frame_id: str) -> tuple[bytes, bytes, bytes]:
    """For one frame_id (a stream repeats the same one): its bytes with the NUL and the
    padding up to the sequence length; the padding between the length and a first pose."""
    encoded = frame_id.encode("utf-8")
    end = 12 + len(encoded) + 1  # payload offset after sec, nanosec, length, bytes, NUL
    text = encoded + b"\x00" + b"\x00" * _pad(end, 4)
    poses_at = end + _pad(end, 4) + 4
    return encoded, text, b"\x00" * _pad(poses_at, 8)


def pack_pose_array(sec: int, nanosec: int, frame_id: str, poses: Sequence[Sequence[float]]) -> bytes:
    """The CDR bytes (with the encapsulation header) of a PoseArray stamped ``sec``,
    ``nanosec`` in ``frame_id`` with ``poses`` as rows of 7 numbers (position xyz,
    orientation xyzw). Values are packed by ``struct`` as the reference serialiser packs
    them, so what it refuses (a string for a float, a stamp out of int32 / uint32 range)
    raises ``struct.error`` here too; a row of another length raises ValueError."""
    encoded, text, pose_pad = _frame_part(frame_id)
    n = len(poses)
    head = _CDR_LE + _STAMP_AND_LENGTH.pack(sec, nanosec, len(encoded) + 1) + text + _UINT32.pack(n)
    if n == 0:
        return head  # an empty sequence has no element to align
    if any(len(row) != FLOATS_PER_POSE for row in poses):
        raise ValueError(f"every pose must be {FLOATS_PER_POSE} numbers")
    return head + pose_pad + _floats(n).pack(*chain.from_iterable(poses))


@lru_cache(maxsize=8)
def _floats(n: int) -> struct.Struct:
    return struct.Struct(f"<{n * FLOATS_PER_POSE}d")


def unpack_pose_array(data: bytes | bytearray | memoryview) -> tuple[int, int, str, np.ndarray] | None:
    """``(sec, nanosec, frame_id, poses (N, 7))`` of PoseArray CDR bytes with their
    encapsulation header, or None for anything but well-formed little-endian XCDR1 (big
    endian, XCDR2, truncated data, a string without its NUL), which the caller hands to the
    reference deserialiser. ``poses`` is a new array (it does not hold ``data``)."""
    view = memoryview(data)
    if len(view) < _ENCAPSULATION + 16 or bytes(view[:2]) != _CDR_LE[:2]:
        return None
    sec, nanosec, length = _STAMP_AND_LENGTH.unpack_from(view, _ENCAPSULATION)
    text_at = _ENCAPSULATION + 12
    end = text_at + length  # past the NUL
    if length == 0 or end + _pad(end - _ENCAPSULATION, 4) + 4 > len(view) or view[end - 1] != 0:
        return None
    try:
        frame_id = bytes(view[text_at : end - 1]).decode("utf-8")
    except UnicodeDecodeError:
        return None
    count_at = end + _pad(end - _ENCAPSULATION, 4)
    (n,) = _UINT32.unpack_from(view, count_at)
    poses_at = count_at + 4
    poses_at += _pad(poses_at - _ENCAPSULATION, 8) if n else 0
    if poses_at + n * FLOATS_PER_POSE * 8 > len(view):
        return None
    block = np.frombuffer(view, dtype=_FLOAT64, count=n * FLOATS_PER_POSE, offset=poses_at)
    return sec, nanosec, frame_id, block.reshape(n, FLOATS_PER_POSE).astype(np.float64)
