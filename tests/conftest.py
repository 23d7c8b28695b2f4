from __future__ import annotations

import os
import zlib
from pathlib import Path

import pytest

from wigwag.ros.network import loopback_config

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


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if item.path.relative_to(_TESTS).as_posix().startswith(_ONE_WORKER):
            item.add_marker(pytest.mark.xdist_group("one_worker"))
