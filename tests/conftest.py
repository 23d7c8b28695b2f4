from __future__ import annotations

import os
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

#: Real data shared between projects, outside the repository (see its SOURCES.md).
SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"


@pytest.fixture
def shared_data() -> Path:
    """``../shared/data`` relative to the repository root; skips the test when it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real data not found at {SHARED_DATA} (tests read ../shared/data beside the repository)")
    return SHARED_DATA
