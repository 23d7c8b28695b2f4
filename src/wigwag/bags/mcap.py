"""MCAP records (https://mcap.dev/spec) as wigwag writes and reads them: the opcodes,
the schema, channel and message values, and the encoding of records and their fields.

:mod:`wigwag.bags.mcap_writer` writes files that a kill leaves readable;
:mod:`wigwag.bags.mcap_reader` reads any file record by record, however it was cut.

Why wigwag writes MCAP itself rather than through the `mcap` library or rosbags:
see :mod:`wigwag.bags.mcap_writer`.
"""

from __future__ import annotations

import struct
from collections.abc import Mapping
from dataclasses import dataclass
from enum import IntEnum

__all__ = [
    "CHUNK_HEAD",
    "MAGIC",
    "MAX_TIME",
    "MESSAGE_HEAD",
    "RECORD_HEAD",
    "STATISTICS_HEAD",
    "U16",
    "U32",
    "U64",
    "Channel",
    "McapError",
    "Message",
    "Op",
    "Schema",
    "channel_record",
    "encode_bytes",
    "encode_record",
    "encode_string",
    "encode_string_map",
    "schema_record",
]


MAGIC = b"\x89MCAP0\r\n"


class Op(IntEnum):
    """Record opcodes of the MCAP spec."""

    HEADER = 0x01
    FOOTER = 0x02
    SCHEMA = 0x03
    CHANNEL = 0x04
    MESSAGE = 0x05
    CHUNK = 0x06
    MESSAGE_INDEX = 0x07
    CHUNK_INDEX = 0x08
    ATTACHMENT = 0x09
    ATTACHMENT_INDEX = 0x0A
    STATISTICS = 0x0B
    METADATA = 0x0C
    METADATA_INDEX = 0x0D
    SUMMARY_OFFSET = 0x0E
    DATA_END = 0x0F


class McapError(Exception):
    """A file that is not MCAP at all, or cannot be opened (the message names the file)."""


@dataclass(frozen=True)
class Schema:
    id: int
    name: str
    encoding: str
    data: bytes


@dataclass(frozen=True)
class Channel:
    id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: dict[str, str]


@dataclass(frozen=True)
class Message:
    channel_id: int
    log_time: int
    publish_time: int
    sequence: int
    data: bytes


# --- Encoding -----------------------------------------------------------------------------

U16 = struct.Struct("<H")
U32 = struct.Struct("<I")
U64 = struct.Struct("<Q")
RECORD_HEAD = struct.Struct("<BQ")
MESSAGE_HEAD = struct.Struct("<BQHIQQ")  # opcode, length, channel, sequence, log and publish time
CHUNK_HEAD = struct.Struct("<QQQI")  # start and end time, uncompressed size, CRC
STATISTICS_HEAD = struct.Struct("<QHIIIIQQ")
MAX_TIME = 2**64 - 1


def encode_record(op: Op, body: bytes) -> bytes:
    return RECORD_HEAD.pack(op, len(body)) + body


def encode_string(text: str) -> bytes:
    data = text.encode()
    return U32.pack(len(data)) + data


def encode_bytes(data: bytes) -> bytes:
    return U32.pack(len(data)) + data


def encode_string_map(values: Mapping[str, str]) -> bytes:
    body = b"".join(encode_string(k) + encode_string(v) for k, v in sorted(values.items()))
    return U32.pack(len(body)) + body


def schema_record(schema: Schema) -> bytes:
    body = (
        U16.pack(schema.id)
        + encode_string(schema.name)
        + encode_string(schema.encoding)
        + encode_bytes(schema.data)
    )
    return encode_record(Op.SCHEMA, body)


def channel_record(channel: Channel) -> bytes:
    body = (
        U16.pack(channel.id)
        + U16.pack(channel.schema_id)
        + encode_string(channel.topic)
        + encode_string(channel.message_encoding)
        + encode_string_map(channel.metadata)
    )
    return encode_record(Op.CHANNEL, body)
