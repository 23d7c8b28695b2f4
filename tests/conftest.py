from __future__ import annotations

import copy
import os
import sys
import zlib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from threadpoolctl import threadpool_limits

from wigwag import jit
from wigwag.ros.network import loopback_config

# Under pytest-xdist (`make test`: two workers on two cores) each worker's BLAS gets one
# thread: with OpenBLAS' default of one per core, four threads spin-wait for two cores, and
# a NATOPS fold of the tied HMM took 12.5 s of CPU instead of 2 s, with the same answer.
# The BLAS libraries loaded already are told so; those loaded later (scipy's) and the
# tests' child processes read the variable. A value of the caller's own is kept.
if "PYTEST_XDIST_WORKER" in os.environ and "OPENBLAS_NUM_THREADS" not in os.environ:
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    threadpool_limits(1, user_api="blas")

# Every DDS participant a test creates, in this process or its children, stays on the
# loopback interface with multicast off (tests may set a stricter value of their own).
os.environ["CYCLONEDDS_URI"] = loopback_config()
# A developer's own ROS 2 discovery settings must not change what the tests see (the
# tests that are about them set them themselves).
for _variable in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS", "ROS_LOCALHOST_ONLY"):
    os.environ.pop(_variable, None)

# wigwag train uses the negatives library at its default location when one was built
# there; tests that want negatives give --negatives, so a developer's library changes nothing.
os.environ["WIGWAG_NEGATIVES"] = os.devnull + ".no-wigwag-negatives.npz"

#: Real data shared between projects, outside the repository (see its SOURCES.md).
SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"


@pytest.fixture
def shared_data() -> Path:
    """``../shared/data`` relative to the repository root; skips the test when it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real data not found at {SHARED_DATA} (tests read ../shared/data beside the repository)")
    return SHARED_DATA


def png_declaring(width: int, height: int) -> bytes:
    """A PNG header declaring width x height grey pixels, with almost no data: what a
    reader that trusts headers would allocate for."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return len(data).to_bytes(4, "big") + kind + data + zlib.crc32(kind + data).to_bytes(4, "big")

    header = width.to_bytes(4, "big") + height.to_bytes(4, "big") + bytes([8, 0, 0, 0, 0])
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(b""))
        + chunk(b"IEND", b"")
    )


#: Test files that use DDS, signals, ports or wall-clock deadlines. Under pytest-xdist
#: (``make test`` runs two workers) they all run on one worker, one after another, so
#: that two of them never share a DDS domain or a port, and the rest share out the other.
_ONE_WORKER = (
    "ros/",
    "robots/test_ros2",
    "test_shutdown.py",
    "test_stages.py",
    "test_robot_options.py",
    "test_run_safety.py",
)
_TESTS = Path(__file__).resolve().parent


#: Fixtures that take seconds to build (a model trained on real data, a file's figures).
#: Under pytest-xdist each worker that runs a test using one builds its own copy, so their
#: users share a worker: a session fixture's users one group for all, a module fixture's
#: users a group per file. (A --durations run saw test_dynamic_hands' 55 s set-up twice;
#: one of 2026-12-25 saw test_crossing's 7 s MediaPipe streams built twice and test_bag's
#: 2.5 s recording four times, its users' tests interleaved with other files' on a worker.)
_SESSION_BUILDS = ("kazuhito_blocked", "pose_streams")
_MODULE_BUILDS = {
    "bags/test_bag.py": ("recorded", "chunked"),
    "learn/test_realdata_canned.py": ("figures",),
    "learn/test_realdata_open_close_pointer.py": ("figures",),
    "learn/test_realdata_open_set.py": ("library",),
    "learn/test_realdata_sequences.py": ("sfinge3d",),
    "recognizers/test_arm_classifier.py": ("bodypose",),
    "test_foxglove.py": ("received",),
    "test_fuzz_models.py": ("kinds",),
    "test_two_hands_clip.py": ("videos",),
    "test_user_files.py": ("refusals",),
    "test_warehouse.py": ("asl_recording",),
}


def _build_group(item: pytest.Item, path: str) -> str | None:
    """The xdist group of a test that uses a costly fixture, or None."""
    fixtures = getattr(item, "fixturenames", ())
    for fixture in _SESSION_BUILDS:
        if fixture in fixtures:
            return fixture
    return path if any(name in fixtures for name in _MODULE_BUILDS.get(path, ())) else None


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        path = item.path.relative_to(_TESTS).as_posix()
        group = "one_worker" if path.startswith(_ONE_WORKER) else _build_group(item, path)
        if group is not None:
            item.add_marker(pytest.mark.xdist_group(group))
        _add_tier_markers(item)


# --- Test tiers -------------------------------------------------------------------------
# pyproject declares the markers (with --strict-markers, so a misspelt one fails) and says
# what each means; `make test-fast` deselects realdata, slow, jit, dds and subprocess, and
# `make test` runs everything. Two markers are added here, and three are checked while the
# tests run, so that a test cannot slip into the fast tier by forgetting its marker.

#: Tests about the compiled kernels; they have nothing to check when WIGWAG_NO_JIT is set.
_NO_JIT = pytest.mark.skip(reason="WIGWAG_NO_JIT is set: nothing is compiled")


#: The fixtures that read ../shared/data (defined below).
_REAL_DATA_FIXTURES = ("shared_data", "kazuhito_blocked")


def _add_tier_markers(item: pytest.Item) -> None:
    # A fixture that reads ../shared/data makes its test a realdata one, however indirectly
    # it is requested (fixturenames holds the whole closure).
    fixtures = getattr(item, "fixturenames", ())
    if any(name in fixtures for name in _REAL_DATA_FIXTURES) and item.get_closest_marker("realdata") is None:
        item.add_marker(pytest.mark.realdata)
    if item.get_closest_marker("jit") is not None and not jit.ENABLED:
        item.add_marker(_NO_JIT)


#: The real data's folder as given and as the file system names it (it may be a symbolic link).
_SHARED_PREFIXES = tuple({str(SHARED_DATA) + os.sep, os.path.realpath(SHARED_DATA) + os.sep})
#: Commands libraries run once per process to learn about the machine (loky counts cores
#: with lscpu, ctypes.util finds libraries with ldconfig): whichever test comes first would
#: get the blame, and none of them is what the subprocess marker is about.
_MACHINE_PROBES = frozenset(
    {"lscpu", "ldconfig", "ldconfig.real", "gcc", "cc", "ld", "objdump", "uname", "nproc"}
)
#: Audit events whose first argument is a path that is read or listed.
_PATH_EVENTS = frozenset(
    {"open", "os.listdir", "os.scandir", "glob.glob", "shutil.copyfile", "shutil.copytree"}
)


class _TierWatch:
    """What the running test did that needs a marker: filled by an audit hook (which cannot be
    removed, so it does nothing between tests) and by a wrapper on cyclonedds."""

    def __init__(self) -> None:
        self.running = False
        self.found: dict[str, str] = {}

    def saw(self, marker: str, what: str) -> None:
        if self.running:
            self.found.setdefault(marker, what)


_WATCH = _TierWatch()


def _shared_path(value: object) -> str | None:
    if isinstance(value, bytes):
        value = os.fsdecode(value)
    if not isinstance(value, str | os.PathLike):
        return None
    path = os.path.abspath(os.fspath(value))
    return path if (path + os.sep).startswith(_SHARED_PREFIXES) else None


def _audit(event: str, args: tuple[Any, ...]) -> None:
    if not _WATCH.running:
        return
    if event in _PATH_EVENTS:
        path = _shared_path(args[0]) if args else None
        if path is not None:
            _WATCH.saw("realdata", f"read {path}")
    elif event == "subprocess.Popen":
        command = args[1] if isinstance(args[1], list | tuple) else [args[1]]
        if os.path.basename(os.fsdecode(command[0])) in _MACHINE_PROBES:
            return
        _WATCH.saw("subprocess", f"started {' '.join(map(str, command))[:200]}")
        for argument in command:
            path = _shared_path(argument)
            if path is not None:
                _WATCH.saw("realdata", f"gave {path} to a child process")


sys.addaudithook(_audit)


def _recording(kind: type, original: Callable[..., None]) -> Callable[..., None]:
    def recorded(self: object, *args: Any, **kwargs: Any) -> None:
        _WATCH.saw("dds", f"made a cyclonedds {kind.__name__}")
        original(self, *args, **kwargs)

    return recorded


def _watch_dds() -> None:
    """Record every cyclonedds Domain or DomainParticipant made (once cyclonedds is imported,
    which collection does for the tests that use it)."""
    domain = sys.modules.get("cyclonedds.domain")
    if domain is None or getattr(domain, "_wigwag_tier_watch", False):
        return
    for kind in (domain.Domain, domain.DomainParticipant):
        kind.__init__ = _recording(kind, kind.__init__)
    domain._wigwag_tier_watch = True


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item: pytest.Item) -> Iterator[object]:
    _watch_dds()
    _WATCH.found = {}
    _WATCH.running = True
    try:
        return (yield)
    finally:
        _WATCH.running = False


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Iterator[pytest.TestReport]:
    report: pytest.TestReport = yield
    if call.when == "teardown":
        return report
    missing = {
        marker: what for marker, what in _WATCH.found.items() if item.get_closest_marker(marker) is None
    }
    if missing and report.passed:
        report.outcome = "failed"
        report.longrepr = "\n".join(
            f"the test {what} but is not marked {marker}: add @pytest.mark.{marker} "
            "(or to the module's pytestmark); tests/conftest.py says why"
            for marker, what in sorted(missing.items())
        )
    return report


# --- Models trained once per session ----------------------------------------------------
# Several test files train the same model on the same rows; each pytest worker trains it
# once here. Tests get a deep copy per module, so one that changes its model changes no other.


@pytest.fixture(scope="session")
def _kazuhito_blocked_once() -> Any:
    from wigwag.learn.datasets import read_takahashi_csv
    from wigwag.learn.training import train_model

    path = SHARED_DATA / "hand_landmarks" / "kazuhito" / "keypoint.csv"
    if not path.is_file():
        pytest.skip(f"real data not found at {path}")
    return train_model(read_takahashi_csv(path), split="blocked")


@pytest.fixture(scope="module")
def kazuhito_blocked(_kazuhito_blocked_once: Any) -> Any:
    """``train_model(read_takahashi_csv(kazuhito/keypoint.csv), split="blocked")``: the hand
    model of Kazuhito00's keypoints, its ``test_rows`` those of that file; trained once per
    worker, a copy per test module."""
    return copy.deepcopy(_kazuhito_blocked_once)
