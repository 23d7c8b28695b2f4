"""Damaged bags are read back (perhaps with fewer frames, and a warning) or refused with a
WigwagError naming the file: never a traceback, never a hang.

The inputs are a small recording (a few seconds of the synthetic operator, with tiny
JPEG images so that the image path is read too) as wigwag writes it, the same session
as rosbags' writer wrote it before (no chunk CRCs, so damage reaches the messages), and
the bag's ``metadata.yaml``. Every damaged copy is read through :func:`read_session` and
through :class:`BagSource` with images, every frame.
"""

from __future__ import annotations

import logging
import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest

pytest.importorskip("rosbags", reason="rosbags (the ROS 2 bag library) is not installed")

from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from tests.fuzzing import (
    FUZZ_CASES,
    Case,
    byte_mutations,
    check_case,
    fuzz_file,
    fuzz_special_files,
    yaml_mutations,
)
from wigwag.app import build_pipeline
from wigwag.bags import BagRecorder, read_session
from wigwag.sources.bag import BagSource
from wigwag.sources.synthetic import ScriptStep, SyntheticOperator

#: Rest, then forward (velocity commands), then absent (a stop): every topic gets messages.
SCRIPT = (ScriptStep("rest", 0.8), ScriptStep("forward", 1.5), ScriptStep("absent", 0.5))


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    bag = tmp_path_factory.mktemp("fuzz") / "small"
    source = SyntheticOperator(SCRIPT, fps=10, width=48, height=36)
    build_pipeline(source, gestures="marshalling", robot="sim", taps=[BagRecorder(bag, images=True)]).run()
    return bag


@pytest.fixture(scope="module")
def legacy(recorded: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The same messages written by rosbags' MCAP writer, as wigwag did before."""
    bag = tmp_path_factory.mktemp("legacy") / "small"
    store = get_typestore(Stores.ROS2_HUMBLE)
    with Reader(recorded) as reader, Writer(bag, version=8, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = {
            c.id: writer.add_connection(c.topic, c.msgtype, typestore=store) for c in reader.connections
        }
        for connection, stamp, raw in reader.messages():
            writer.write(connections[connection.id], stamp, raw)
    return bag


def _read_everything(bag: Path) -> None:
    session = read_session(bag)
    with BagSource(bag, images=True) as source:
        frames = list(source)
    assert [f.index for f in frames] == [f.index for f in session.frames]


@pytest.fixture
def quiet() -> Iterator[None]:
    # Each recovered case logs a warning; thousands of them would only slow the run.
    logger = logging.getLogger("wigwag")
    level = logger.level
    logger.setLevel(logging.ERROR)
    yield
    logger.setLevel(level)


def _copy(bag: Path, folder: Path) -> Path:
    target = folder / bag.name
    shutil.copytree(bag, target)
    return target


@pytest.mark.slow
@pytest.mark.parametrize("writer", ["wigwag", "rosbags"])
def test_a_damaged_mcap_is_recovered_or_refused_naming_it(
    request: pytest.FixtureRequest, tmp_path: Path, quiet: None, writer: str
) -> None:
    bag = _copy(request.getfixturevalue("recorded" if writer == "wigwag" else "legacy"), tmp_path)
    storage = bag / f"{bag.name}.mcap"
    data = storage.read_bytes()
    cases = byte_mutations(data, seed=30 if writer == "wigwag" else 31)
    outcomes = fuzz_file(cases, lambda path: _read_everything(path.parent), folder=bag, name=storage.name)
    assert sum(outcomes.values()) == FUZZ_CASES
    assert outcomes["accepted"] > 0, outcomes
    # The lone file too, as Foxglove users pass it.
    case = Case("two thirds of the file, alone", data[: len(data) * 2 // 3])
    storage.write_bytes(case.data)
    check_case(lambda: _read_everything(storage), path=storage, case=case)


def test_a_fifo_or_a_device_as_a_recording_is_refused_unread(tmp_path: Path) -> None:
    # No size limit: a session with images runs to gigabytes, and is mapped, not read.
    outcomes = fuzz_special_files(_read_everything, folder=tmp_path, name="session.mcap", limit=None)
    assert outcomes["refused"] == 2


@pytest.mark.slow
def test_a_damaged_metadata_yaml_never_hides_the_recording(
    recorded: Path, tmp_path: Path, quiet: None
) -> None:
    bag = _copy(recorded, tmp_path)
    metadata = (bag / "metadata.yaml").read_bytes()
    outcomes = fuzz_file(
        yaml_mutations(metadata, seed=32),
        lambda path: _read_everything(path.parent),
        folder=bag,
        name="metadata.yaml",
    )
    # The .mcap holds everything, so a bad metadata.yaml never costs the session.
    assert outcomes == {"accepted": FUZZ_CASES}
