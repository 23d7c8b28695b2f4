from __future__ import annotations

from pathlib import Path

import pytest

#: Real data shared between projects, outside the repository (see its SOURCES.md).
SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"


@pytest.fixture
def shared_data() -> Path:
    """``../shared/data`` relative to the repository root; skips the test when it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real data not found at {SHARED_DATA} (tests read ../shared/data beside the repository)")
    return SHARED_DATA
