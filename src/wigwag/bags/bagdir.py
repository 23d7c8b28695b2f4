"""ROS 2 bag directories with MCAP storage: written so that a kill loses about a second,
opened whether or not they were closed, and repaired in place.

A rosbag2 bag is a directory of storage files plus ``metadata.yaml``, which ``ros2 bag``
needs and which is written only when the recording is closed. The ``.mcap`` file holds
everything (schemas, channels, messages), so :func:`open_bag` reads the storage files
themselves, record by record (:mod:`wigwag.bags.mcap_reader`), and uses ``metadata.yaml`` only to
find them: a bag killed before its close (no footer, no ``metadata.yaml``), or damaged,
gives every complete record it still holds, and says what was wrong in
:attr:`Bag.problems`. :func:`reindex` rewrites such a bag as a complete one (MCAP with
summary and footer, and ``metadata.yaml``), like ``ros2 bag reindex``, so that Foxglove,
``ros2 bag`` and rosbags open it. Bags in sqlite3 storage (``.db3``: crash-safe by
itself) are read through rosbags.

:class:`BagWriter` writes a bag: one MCAP file through
:class:`~wigwag.bags.mcap_writer.McapWriter` (a path ending in ``.mcap`` is that file, with
the rosbag2 metadata inside it), or a bag directory holding it and, on
:meth:`BagWriter.close`, ``metadata.yaml`` (rosbag2 version 8, as rosbags writes it).
"""

from __future__ import annotations

import logging
import os
import re
from collections.abc import Collection, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path, PurePath
from typing import TYPE_CHECKING, Any, Literal

import yaml

from wigwag import __version__
from wigwag.bags.durable import fsync_directory
from wigwag.bags.mcap import McapError
from wigwag.bags.mcap_reader import Scan, messages, scan
from wigwag.bags.mcap_writer import ClosesOnExit, McapWriter
from wigwag.errors import SourceError, WigwagError

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

__all__ = ["Bag", "BagWriter", "Repair", "is_bag", "open_bag", "reindex"]

logger = logging.getLogger(__name__)

METADATA = "metadata.yaml"
_ROS2_PROFILE = "ros2"
# libyaml's loader when there is one: ten times faster, and it refuses deep nesting itself.
_SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_IDL_PREFIX = "=" * 80 + "\nIDL: "


# --- Writing ------------------------------------------------------------------------------


@dataclass
class _Topic:
    name: str
    msgtype: str
    channel: int
    type_hash: str = ""
    qos: str = ""
    encoding: str = "cdr"
    count: int = 0
    start: int | None = None
    end: int | None = None


class BagWriter(ClosesOnExit):
    """Write a bag at ``path``, which must not exist: a path ending in ``.mcap`` gets that
    one MCAP file (its rosbag2 metadata inside, as a metadata record), any other a bag
    directory holding ``<name>.mcap`` and, on :meth:`close`, ``metadata.yaml``.

    ``chunk_seconds`` is how stale the unwritten tail may get (see
    :class:`~wigwag.bags.mcap_writer.McapWriter`). Raises OSError when the bag cannot be
    created or written. A context manager. ``files``: what it has written so far.
    """

    def __init__(self, path: Path, *, version: Literal[8] = 8, chunk_seconds: float = 0.5) -> None:
        self.path = path
        self.version = version
        self.directory = path.suffix.lower() != ".mcap"
        if self.directory:
            path.mkdir(parents=True)
            self.storage = path / f"{path.name}.mcap"
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            self.storage = path
        self._mcap = McapWriter(self.storage, library=f"wigwag-{__version__}", chunk_seconds=chunk_seconds)
        self._schemas: dict[str, int] = {}
        self._topics: dict[int, _Topic] = {}
        self._closed = False

    def add_connection(
        self, topic: str, msgtype: str, *, msgdef: str, type_hash: str = "", qos: str = ""
    ) -> int:
        """A topic of ``msgtype`` described by ``msgdef`` (ROS 2 .msg or IDL text); returns
        the id to :meth:`write` with."""
        schema = self._schemas.get(msgtype)
        if schema is None:
            encoding = "ros2idl" if msgdef.startswith(_IDL_PREFIX) else "ros2msg"
            schema = self._schemas[msgtype] = self._mcap.add_schema(msgtype, encoding, msgdef.encode())
        metadata = {"offered_qos_profiles": qos}
        if type_hash:
            metadata["topic_type_hash"] = type_hash
        channel = self._mcap.add_channel(topic, schema_id=schema, message_encoding="cdr", metadata=metadata)
        self._topics[channel] = _Topic(topic, msgtype, channel, type_hash, qos)
        return channel

    def add_typed_connection(self, topic: str, msgtype: str, store: Typestore) -> int:
        """:meth:`add_connection` with the definition and type hash from ``store``."""
        msgdef, _ = store.generate_msgdef(msgtype, ros_version=2)
        return self.add_connection(topic, msgtype, msgdef=msgdef, type_hash=store.hash_rihs01(msgtype))

    def write(self, connection: int, stamp_ns: int, data: bytes) -> None:
        topic = self._topics[connection]
        self._mcap.write(connection, stamp_ns, data)
        topic.count += 1
        if topic.start is None or stamp_ns < topic.start:
            topic.start = stamp_ns
        if topic.end is None or stamp_ns > topic.end:
            topic.end = stamp_ns

    @property
    def message_count(self) -> int:
        return sum(topic.count for topic in self._topics.values())

    @property
    def files(self) -> tuple[Path, ...]:
        """The storage file, and ``metadata.yaml`` once a directory's bag is closed."""
        metadata = self.path / METADATA
        return (self.storage,) + ((metadata,) if self.directory and metadata.is_file() else ())

    def close(self) -> None:
        """Finish the MCAP file (summary, footer) and, for a directory, write
        ``metadata.yaml``. Idempotent."""
        if self._closed:
            return
        self._closed = True
        topics = list(self._topics.values())
        information = _information(self.version, [(self.storage.name, topics)])
        self._mcap.close(metadata={"rosbag2": {"serialized_metadata": _dump(information)}})
        if self.directory:
            _write_metadata(self.path, information)

    def abort(self) -> None:
        """Stop writing; the bag is left as a killed one would be (readers recover it)."""
        self._closed = True
        self._mcap.abort()


def _information(version: int, files: list[tuple[str, list[_Topic]]]) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` of ``metadata.yaml``, as rosbags writes it."""

    def span(topics: list[_Topic]) -> tuple[int, int, int]:
        starts = [t.start for t in topics if t.start is not None]
        ends = [t.end for t in topics if t.end is not None]
        start = min(starts) if starts else 0
        return start, (max(ends) - start) if ends else 0, sum(t.count for t in topics)

    everything = [t for _, topics in files for t in topics]
    start, duration, count = span(everything)
    merged: dict[tuple[str, str], _Topic] = {}
    for topic in everything:
        key = (topic.name, topic.msgtype)
        if key in merged:
            merged[key].count += topic.count
        else:
            merged[key] = replace(topic)
    return {
        "version": version,
        "storage_identifier": "mcap",
        "relative_file_paths": [name for name, _ in files],
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.msgtype,
                    "serialization_format": t.encoding,
                    "offered_qos_profiles": t.qos,
                    "type_description_hash": t.type_hash,
                },
                "message_count": t.count,
            }
            for t in merged.values()
        ],
        "compression_format": "",
        "compression_mode": "",
        "files": [
            {
                "path": name,
                "starting_time": {"nanoseconds_since_epoch": span(topics)[0]},
                "duration": {"nanoseconds": span(topics)[1]},
                "message_count": span(topics)[2],
            }
            for name, topics in files
        ],
        "custom_data": None,
        "ros_distro": "wigwag",
    }


def _dump(value: Any) -> str:
    return yaml.safe_dump(value, sort_keys=False, default_flow_style=False)


def _write_metadata(path: Path, information: dict[str, Any]) -> None:
    """``metadata.yaml`` replaced in one step, so no reader ever sees half of one."""
    target = path / METADATA
    partial = path / f".{METADATA}.partial"
    with partial.open("w", encoding="utf-8") as file:
        file.write(_dump({"rosbag2_bagfile_information": information}))
        file.flush()
        os.fsync(file.fileno())
    partial.replace(target)
    fsync_directory(path)


# --- Reading ------------------------------------------------------------------------------


def is_bag(path: str | Path) -> bool:
    """Whether ``path`` looks like a bag to read: a directory holding ``metadata.yaml`` or
    an ``.mcap`` file (an interrupted recording has no metadata yet), or an ``.mcap`` file
    itself. For sources and commands choosing what to open; the content is not checked."""
    path = Path(path).expanduser()
    if path.is_dir():
        return (path / METADATA).is_file() or any(p.is_file() for p in path.glob("*.mcap"))
    # Any .mcap that exists, so that a pipe or a device of that name is refused by the bag
    # reader, naming it, rather than tried as a video (which would wait on a pipe).
    return path.suffix.lower() == ".mcap" and path.exists()


@dataclass
class _Storage:
    path: Path
    scan: Scan


@dataclass
class Bag:
    """An opened bag: its ``topics`` (name → (type, message count)) and :meth:`messages`.

    ``closed``: the recorder finished it (every storage file has its footer, and a
    directory its ``metadata.yaml``). ``problems``: what was wrong, each naming its file
    ("no metadata.yaml", "x.mcap: no footer ..."; empty for a sound bag). ``files``: the
    storage files read; ``size`` and ``read``: their bytes, and how many made sense.
    """

    path: Path
    files: tuple[Path, ...]
    topics: dict[str, tuple[str, int]]
    closed: bool
    problems: tuple[str, ...]
    size: int = 0
    read: int = 0
    _storages: list[_Storage] = field(default_factory=list, repr=False)
    _rosbags: bool = field(default=False, repr=False)

    @property
    def message_count(self) -> int:
        return sum(count for _, count in self.topics.values())

    def messages(self, topics: Collection[str]) -> Iterator[tuple[Path, str, int, bytes]]:
        """``(storage file, topic, stamp ns, CDR bytes)`` of ``topics``, file by file in the
        order written (each chunk in time order)."""
        if self._rosbags:
            yield from _rosbags_messages(self.path, topics)
            return
        for storage in self._storages:
            channels = [c.id for c in storage.scan.channels.values() if c.topic in topics]
            if not channels:
                continue
            try:
                for channel, message in messages(storage.path, channels):
                    yield storage.path, channel.topic, message.log_time, message.data
            except McapError as err:
                raise SourceError(str(err)) from err


def open_bag(path: str | Path) -> Bag:
    """Open a bag directory or a lone ``.mcap`` (or ``.db3``) file for reading.

    Raises :class:`~wigwag.errors.SourceError`, naming the file, for a path that does not
    exist, is no bag, or holds no MCAP data at all; anything less is in :attr:`Bag.problems`.
    """
    path = Path(path).expanduser()
    if not path.exists():
        raise SourceError(f"{path}: no such file or directory")
    problems: list[str] = []
    if path.is_dir():
        files, storage = _storage_files(path, problems)
        if storage == "sqlite3":
            return _rosbags_bag(path)
        has_metadata = (path / METADATA).is_file()
    else:
        if path.suffix.lower() == ".db3":
            return _rosbags_bag(path)
        if path.suffix.lower() != ".mcap":
            raise SourceError(f"{path}: not a ROS 2 bag (a bag directory, or an .mcap file)")
        files, has_metadata = [path], True
    storages = []
    for file in files:
        try:
            found = scan(file)
        except McapError as err:
            raise SourceError(f"{err}; not a readable ROS 2 bag") from err
        if found.profile and found.profile != _ROS2_PROFILE:
            problems.append(f"{file.name}: MCAP profile {found.profile!r}, not {_ROS2_PROFILE!r}")
        problems += [f"{file.name}: {p}" for p in found.problems]
        if found.orphans:
            problems.append(f"{file.name}: {found.orphans} messages of undefined channels skipped")
        storages.append(_Storage(file, found))
    return Bag(
        path=path,
        files=tuple(files),
        topics=_topics(storages),
        closed=has_metadata and all(s.scan.complete for s in storages),
        problems=tuple(problems),
        size=sum(s.scan.size for s in storages),
        read=sum(s.scan.end for s in storages),
        _storages=storages,
    )


def _topics(storages: list[_Storage]) -> dict[str, tuple[str, int]]:
    topics: dict[str, tuple[str, int]] = {}
    for storage in storages:
        found = storage.scan
        for channel in found.channels.values():
            schema = found.schemas.get(channel.schema_id)
            msgtype = schema.name if schema is not None else ""
            known, count = topics.get(channel.topic, (msgtype, 0))
            topics[channel.topic] = (
                known if known == msgtype else "",
                count + found.counts.get(channel.id, 0),
            )
    return topics


def _natural(path: Path) -> list[str | int]:
    # bag_2.mcap before bag_10.mcap, as ros2 bag numbers its split files.
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", path.name)]


def _storage_files(path: Path, problems: list[str]) -> tuple[list[Path], str]:
    """The storage files of bag directory ``path`` and its storage identifier: from
    ``metadata.yaml`` when it is sound, else every ``.mcap`` file in the directory."""
    found = sorted((p for p in path.glob("*.mcap") if p.is_file()), key=_natural)
    metadata = path / METADATA
    if not metadata.is_file():
        problems.append(f"no {METADATA}")
        listed = None
    else:
        try:
            listed, storage = _read_metadata(metadata)
        except ValueError as err:
            problems.append(f"{METADATA}: {err}; read the .mcap files instead")
            listed = None
        else:
            if storage == "sqlite3":
                return [], storage
            missing = [p.name for p in listed if not p.is_file()]
            if missing:
                problems.append(
                    f"{METADATA}: lists missing files ({', '.join(missing)}); read the .mcap files"
                )
                listed = None
    files = list(dict.fromkeys(listed)) if listed is not None else found
    if not files:
        reason = (
            problems[-1] if problems and metadata.is_file() else "no metadata.yaml and no .mcap file inside"
        )
        raise SourceError(f"{path}: not a ROS 2 bag wigwag can read: {reason}")
    return files, "mcap"


def _read_metadata(path: Path) -> tuple[list[Path], str]:
    """The storage files and identifier ``metadata.yaml`` names; ValueError, saying why,
    for one that cannot be read or does not describe an uncompressed MCAP or sqlite3 bag."""
    try:
        document = yaml.load(path.read_bytes(), Loader=_SAFE_LOADER)
    except OSError as err:
        raise ValueError(f"cannot be read ({err})") from err
    except (yaml.YAMLError, ValueError, RecursionError, TypeError, OverflowError) as err:
        # A hostile document fails inside PyYAML in many ways; only the first line is useful.
        reason = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ValueError(f"not valid YAML ({reason[:200]})") from err
    information = document.get("rosbag2_bagfile_information") if isinstance(document, dict) else None
    if not isinstance(information, dict):
        raise ValueError("no rosbag2_bagfile_information mapping")
    storage = information.get("storage_identifier")
    if storage not in ("mcap", "sqlite3"):
        raise ValueError(f"unknown storage_identifier {_short(storage)}")
    mode = information.get("compression_mode") or ""
    if not isinstance(mode, str) or mode.lower() not in ("", "none"):
        raise ValueError(f"compression_mode {_short(mode)} is not supported here")
    names = information.get("relative_file_paths")
    if not isinstance(names, list) or not names or not all(isinstance(n, str) and n for n in names):
        raise ValueError("relative_file_paths is not a list of file names")
    return [path.parent / PurePath(name).name for name in names], storage


def _short(value: object) -> str:
    text = repr(value) if isinstance(value, str | int | float | bool | type(None)) else type(value).__name__
    return text[:60]


def _rosbags_bag(path: Path) -> Bag:
    """A sqlite3 bag, through rosbags (no recovery needed: sqlite keeps itself consistent)."""
    from rosbags.rosbag2 import Reader

    try:
        with Reader(path) as reader:
            topics = {name: (info.msgtype or "", info.msgcount) for name, info in reader.topics.items()}
    except Exception as err:  # rosbags raises many kinds of errors on damaged input
        raise SourceError(f"{path}: not a readable ROS 2 bag: {type(err).__name__}: {err}") from err
    return Bag(path=path, files=(path,), topics=topics, closed=True, problems=(), _rosbags=True)


def _rosbags_messages(path: Path, topics: Collection[str]) -> Iterator[tuple[Path, str, int, bytes]]:
    from rosbags.rosbag2 import Reader

    try:
        with Reader(path) as reader:
            connections = [c for c in reader.connections if c.topic in topics]
            for connection, stamp, raw in reader.messages(connections=connections):
                yield path, connection.topic, stamp, bytes(raw)
    except Exception as err:  # as above
        raise SourceError(f"{path}: cannot read the bag: {type(err).__name__}: {err}") from err


# --- Repairing ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Repair:
    """What :func:`reindex` did: ``rewritten`` is False for a bag that needed nothing;
    ``problems`` are those found (now repaired); ``messages`` how many the bag holds."""

    path: Path
    rewritten: bool
    problems: tuple[str, ...]
    messages: int
    lost_bytes: int


def reindex(path: str | Path) -> Repair:
    """Rewrite the bag at ``path`` as a complete one, in place: every storage file with its
    summary and footer, and (for a directory) a fresh ``metadata.yaml``; every complete
    record is kept, what could not be read is dropped. A sound bag is left as it is.

    Each file is written beside the old one and then swapped in, so an interrupted
    reindex leaves the bag as it was. Raises SourceError for what :func:`open_bag` refuses,
    WigwagError when the repaired bag cannot be written.
    """
    path = Path(path).expanduser()
    bag = open_bag(path)
    lost = bag.size - bag.read
    if bag._rosbags or (bag.closed and not bag.problems):
        return Repair(path, False, bag.problems, bag.message_count, 0)
    files: list[tuple[str, list[_Topic]]] = []
    try:
        for storage in bag._storages:
            files.append((storage.path.name, _rewrite(storage)))
        if path.is_dir():
            _write_metadata(path, _information(8, files))
    except OSError as err:
        raise WigwagError(f"{path}: cannot write the repaired bag: {err}") from err
    logger.info("%s: reindexed, %d messages kept", path, bag.message_count)
    return Repair(path, True, bag.problems, bag.message_count, lost)


def _rewrite(storage: _Storage) -> list[_Topic]:
    """``storage``'s readable records as a complete MCAP file, swapped in for it."""
    partial = storage.path.with_name(f".{storage.path.name}.partial")
    partial.unlink(missing_ok=True)
    try:
        topics = _copy(storage, partial)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    partial.replace(storage.path)
    fsync_directory(storage.path.parent)
    return topics


def _copy(storage: _Storage, partial: Path) -> list[_Topic]:
    found = storage.scan
    topics: dict[int, _Topic] = {}
    with McapWriter(partial, library=f"wigwag-{__version__} reindex", background=False) as writer:
        schema_ids = {
            schema.id: writer.add_schema(schema.name, schema.encoding, schema.data)
            for schema in found.schemas.values()
        }
        for channel in found.channels.values():
            schema = found.schemas.get(channel.schema_id)
            new = writer.add_channel(
                channel.topic,
                schema_id=schema_ids.get(channel.schema_id, 0),
                message_encoding=channel.message_encoding,
                metadata=channel.metadata,
            )
            topics[channel.id] = _Topic(
                channel.topic,
                schema.name if schema is not None else "",
                new,
                type_hash=channel.metadata.get("topic_type_hash", ""),
                qos=channel.metadata.get("offered_qos_profiles", ""),
                encoding=channel.message_encoding,
            )
        for channel, message in messages(storage.path, list(topics)):
            topic = topics[channel.id]
            writer.write(
                topic.channel, message.log_time, message.data,
                publish_time=message.publish_time, sequence=message.sequence,
            )  # fmt: skip
            topic.count += 1
            topic.start = message.log_time if topic.start is None else min(topic.start, message.log_time)
            topic.end = message.log_time if topic.end is None else max(topic.end, message.log_time)
        information = _information(8, [(storage.path.name, list(topics.values()))])
        writer.close(metadata={"rosbag2": {"serialized_metadata": _dump(information)}})
    return list(topics.values())
