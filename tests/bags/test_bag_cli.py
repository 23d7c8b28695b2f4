"""The commands on a recording left by a killed run: replay and eval read what it holds,
with one warning each, and ``wigwag bag reindex`` repairs it for other tools."""

from __future__ import annotations

import json
import logging
import shutil
from pathlib import Path

import pytest

pytest.importorskip("rosbags", reason="rosbags (the ROS 2 bag library) is not installed")

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from wigwag.app import build_pipeline
from wigwag.bags import BagRecorder, read_session
from wigwag.cli.bag import reindex
from wigwag.cli.evaluate import eval_
from wigwag.cli.run import replay
from wigwag.sources.synthetic import SyntheticOperator


@pytest.fixture(scope="module")
def killed_once(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The synthetic demo recorded, then left as a kill mid-write leaves it: no
    metadata.yaml, and the .mcap cut inside a record (its chunks written out every
    millisecond, so that the cut leaves most of them, however fast the run)."""
    bag = tmp_path_factory.mktemp("killed") / "session"
    recorder = BagRecorder(bag, flush_seconds=0.001)
    build_pipeline(SyntheticOperator(), gestures="marshalling", robot="sim", taps=[recorder]).run()
    (bag / "metadata.yaml").unlink()
    storage = bag / "session.mcap"
    data = storage.read_bytes()
    storage.write_bytes(data[: int(len(data) * 0.6)])
    return bag


@pytest.fixture
def killed(killed_once: Path, tmp_path: Path) -> Path:
    bag = tmp_path / killed_once.name
    shutil.copytree(killed_once, bag)
    return bag


def _warnings(caplog: pytest.LogCaptureFixture) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]


@pytest.mark.slow
def test_replay_and_eval_read_a_killed_recording_with_one_warning_each(
    killed: Path, caplog: pytest.LogCaptureFixture, capsys: pytest.CaptureFixture[str]
) -> None:
    with caplog.at_level(logging.WARNING):
        assert replay(killed, json_summary=True) == 0
    (warning,) = _warnings(caplog)
    assert warning.startswith(f"{killed} was not closed") and "Recovered " in warning
    capsys.readouterr()
    caplog.clear()
    with caplog.at_level(logging.WARNING):
        assert eval_(killed, model=Path("seed002"), json_output=True) == 0
    recovered, names = _warnings(caplog)  # the recovery, and the model's other gestures
    assert recovered.startswith(f"{killed} was not closed")
    assert "are not classes of the model" in names and "forward" in names
    out = capsys.readouterr()
    assert "error" not in out.err and json.loads(out.out)["split"].startswith("all ")


def test_eval_on_a_recording_says_every_frame_is_scored_and_refuses_a_random_split(
    killed: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    frames = len(read_session(killed).frames)
    assert eval_(killed, model=Path("seed002")) == 0
    assert f"(all {frames} recorded frames)" in " ".join(capsys.readouterr().out.split())
    assert eval_(killed, model=Path("seed002"), split="random") == 2
    assert "--split random does not apply to a recording" in " ".join(capsys.readouterr().err.split())


def test_bag_reindex_repairs_a_killed_recording_in_place(
    killed: Path, caplog: pytest.LogCaptureFixture, capsys: pytest.CaptureFixture[str]
) -> None:
    with caplog.at_level(logging.WARNING):
        frames = len(read_session(killed).frames)
    assert reindex(killed) == 0
    out = " ".join(capsys.readouterr().out.split())  # rich wraps long lines
    assert "repaired: no metadata.yaml" in out and f"reindexed {killed}" in out
    with AnyReader([killed], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        assert "/wigwag/skeletons" in reader.topics and reader.message_count > frames
    caplog.clear()
    with caplog.at_level(logging.WARNING):
        assert len(read_session(killed).frames) == frames
    assert _warnings(caplog) == []
    assert reindex(killed) == 0
    assert "nothing to repair" in capsys.readouterr().out


def test_bag_reindex_of_something_that_is_no_bag_is_an_error_naming_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "photos"
    folder.mkdir()
    assert reindex(folder) == 2
    assert f"{folder}: not a ROS 2 bag" in " ".join(capsys.readouterr().err.split())
