"""A recording killed at seeded random moments keeps every frame written a second before,
and opens as it is in the independent `mcap` library.

Each case runs :mod:`tests.bags.killed_recorder` (the real BagRecorder on a real-time source) in
a child process, kills it, then reads the bag back. The cases run side by side, so the
whole test takes about one child's start-up plus the longest delay.
"""

from __future__ import annotations

import logging
import os
import random
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

pytest.importorskip("rosbags", reason="rosbags (the ROS 2 bag library) is not installed")

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from wigwag.bags import read_session
from wigwag.errors import SourceError

pytestmark = pytest.mark.subprocess
ROOT = Path(__file__).resolve().parents[2]
#: How long before a kill a frame must have been written to be guaranteed on disk.
GUARANTEE_SECONDS = 1.0
SEED = 10


@dataclass
class Killed:
    """One child: how it was stopped, and which frames it reported written when."""

    bag: Path
    signal: int
    term_closes: bool
    images: bool
    delay: float
    process: subprocess.Popen[str] | None = None
    killed_at: float = 0.0
    written: dict[int, float] | None = None
    closed: bool = False


def _start(case: Killed) -> None:
    argv = [sys.executable, "-m", "tests.bags.killed_recorder", str(case.bag)]
    argv += ["--images"] * case.images + ["--term-closes"] * case.term_closes
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), str(ROOT)])}
    with case.bag.with_suffix(".stderr").open("w") as stderr:
        case.process = subprocess.Popen(
            argv, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=stderr, text=True
        )


def _stderr(case: Killed) -> str:
    return case.bag.with_suffix(".stderr").read_text()[-2000:]


def _kill_all(cases: list[Killed]) -> None:
    """Wait for each child's first frame, then signal it ``delay`` seconds later."""
    first: dict[int, float] = {}
    head: dict[int, str] = {}
    for i, case in enumerate(cases):
        assert case.process is not None and case.process.stdout is not None
        head[i] = case.process.stdout.readline()
        assert head[i], f"the child recording {case.bag} died: {_stderr(case)}"
        first[i] = time.monotonic()
    pending = sorted(range(len(cases)), key=lambda i: first[i] + cases[i].delay)
    for i in pending:
        case = cases[i]
        time.sleep(max(0.0, first[i] + case.delay - time.monotonic()))
        assert case.process is not None
        case.killed_at = time.monotonic()
        case.process.send_signal(case.signal)
    for i, case in enumerate(cases):
        assert case.process is not None and case.process.stdout is not None
        # Read through the same buffer readline() used (communicate() would bypass it).
        out = case.process.stdout.read()
        case.process.wait(timeout=60)
        lines = (head[i] + out).split("\n")
        case.closed = "closed" in lines
        case.written = {}
        for line in lines:
            parts = line.split()
            if len(parts) == 2:
                case.written[int(parts[0])] = float(parts[1])
        assert case.written, f"{case.bag}: no frame reported; stderr: {_stderr(case)}"


def _indices(bag: Path) -> list[int]:
    return [frame.index for frame in read_session(bag).frames]


def test_a_recording_killed_at_any_moment_keeps_every_frame_written_a_second_before(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    rng = random.Random(SEED)
    plans = [
        (signal.SIGKILL, False, False),
        (signal.SIGKILL, False, False),
        (signal.SIGKILL, False, True),
        (signal.SIGTERM, False, False),
        (signal.SIGTERM, True, False),
    ]
    cases = [
        Killed(tmp_path / f"kill{i}", sig, closes, images, rng.uniform(0.05, 3.0))
        for i, (sig, closes, images) in enumerate(plans)
    ]
    for case in cases:
        _start(case)
    _kill_all(cases)

    store = get_typestore(Stores.ROS2_HUMBLE)
    for case in cases:
        assert case.written is not None
        name = f"{case.bag.name} ({signal.Signals(case.signal).name} after {case.delay:.2f} s)"
        due = sorted(i for i, t in case.written.items() if t < case.killed_at - GUARANTEE_SECONDS)
        caplog.clear()
        with caplog.at_level(logging.WARNING, logger="wigwag"):
            try:
                recovered = _indices(case.bag)
            except SourceError as err:
                # Killed before a first chunk reached the disk: nothing was due yet.
                assert not due, f"{name}: {len(due)} frames were due, but: {err}"
                continue
        assert recovered == list(range(len(recovered))), f"{name}: frames out of order or missing"
        assert set(due) <= set(recovered), f"{name}: lost frames {sorted(set(due) - set(recovered))[:5]}…"
        # Nothing invented: at most the frame being written when the signal came.
        assert len(recovered) <= max(case.written) + 2, name
        if case.term_closes:
            assert case.closed, f"{name}: SIGTERM did not close the recorder"
            assert recovered == sorted(case.written), f"{name}: a closed bag holds every frame"
            assert not caplog.records, f"{name}: a closed bag needs no recovery"
            continue
        warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
        assert any("not closed" in w and f"{len(recovered)} frames" in w for w in warnings), (name, warnings)

        from wigwag.bags.bagdir import reindex  # here, so that old code fails on reading first

        reindex(case.bag)
        assert {p.name for p in case.bag.iterdir()} == {"metadata.yaml", f"{case.bag.name}.mcap"}
        with AnyReader([case.bag], default_typestore=store) as reader:
            topics = {c.topic for c in reader.connections}
            messages = sum(1 for _ in reader.messages())
        assert "/wigwag/skeletons" in topics and messages > len(recovered), name
        caplog.clear()
        with caplog.at_level(logging.WARNING, logger="wigwag"):
            assert _indices(case.bag) == recovered, f"{name}: reindexing changed the frames"
        assert not caplog.records, f"{name}: a reindexed bag needs no recovery"


Read = list[tuple[str, int, bytes]]


def _storage(bag: Path) -> Path:
    return bag if bag.is_file() else next(bag.glob("*.mcap"))


def _read_with_mcap(path: Path) -> Read:
    """Every message of ``path`` through the `mcap` package's seeking reader (``make_reader``
    on a file: summary, then messages), its non-seeking reader and its raw stream with the
    CRCs checked; each must read it without an error, and they must agree."""
    from mcap.reader import NonSeekingReader, make_reader
    from mcap.records import Message
    from mcap.stream_reader import StreamReader

    with path.open("rb") as file:
        make_reader(file).get_summary()
    with path.open("rb") as file:
        seeking = sorted((c.topic, m.log_time, m.data) for _, c, m in make_reader(file).iter_messages())
    with path.open("rb") as file:
        streamed = sorted((c.topic, m.log_time, m.data) for _, c, m in NonSeekingReader(file).iter_messages())
    with path.open("rb") as file:
        raw = [r for r in StreamReader(file, validate_crcs=True).records if isinstance(r, Message)]
    assert streamed == seeking and len(raw) == len(seeking), path
    return seeking


def test_a_recording_killed_at_random_moments_opens_in_the_mcap_library_with_every_message(
    tmp_path: Path,
) -> None:
    pytest.importorskip("mcap", reason="the mcap package (the dev extra) is not installed")
    from mcap.reader import make_reader

    from wigwag.bags.bagdir import open_bag, reindex

    rng = random.Random(SEED + 1)
    cases = [
        Killed(tmp_path / f"kill{i}{'.mcap' if i % 2 else ''}", signal.SIGKILL, False, i == 2, delay)
        for i, delay in enumerate(sorted(rng.uniform(0.05, 3.0) for _ in range(6)))
    ]
    for case in cases:
        _start(case)
    _kill_all(cases)

    for case in cases:
        assert case.written is not None
        name = f"{case.bag.name} (SIGKILL after {case.delay:.2f} s)"
        if not case.bag.exists():
            continue  # killed before its first frame reached the recorder
        storage = _storage(case.bag)
        bag = open_bag(case.bag)
        ours = sorted((topic, stamp, data) for _, topic, stamp, data in bag.messages(set(bag.topics)))
        assert _read_with_mcap(storage) == ours, name
        due = {i for i, t in case.written.items() if t < case.killed_at - GUARANTEE_SECONDS}
        assert due <= set(_indices(case.bag)), name
        assert sum(topic == "/wigwag/skeletons" for topic, _, _ in ours) >= len(due), name

        reindex(case.bag)
        if case.bag.suffix == ".mcap":  # one file, its metadata inside: nothing beside it
            assert sorted(p.name for p in tmp_path.glob(f"{case.bag.name}*")) == [case.bag.name], name
        with _storage(case.bag).open("rb") as file:
            summary = make_reader(file).get_summary()
        assert summary is not None and summary.statistics is not None, name
        assert summary.statistics.message_count == len(ours) and summary.chunk_indexes, name
        assert _read_with_mcap(_storage(case.bag)) == ours, name
