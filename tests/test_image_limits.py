"""OpenCV's own decoders are held to wigwag's image limits once wigwag is imported (issue
29, item 4): an image past them is refused by ``imread`` and ``imdecode`` themselves, with
an exception, even one whose header Pillow reads as smaller."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from wigwag.image_limits import MAX_IMAGE_PIXELS, MAX_IMAGE_SIDE, OPENCV_LIMITS

_DECODE = """
import json, sys
import numpy as np
import wigwag  # before cv2: it sets OpenCV's limits
import cv2
from wigwag.image_files import read_image

path = sys.argv[1]
found = {}
for name, decode in (("imread", lambda: cv2.imread(path)),
                     ("imdecode", lambda: cv2.imdecode(np.fromfile(path, np.uint8), cv2.IMREAD_COLOR))):
    try:
        image = decode()
        found[name] = None if image is None else list(image.shape)
    except cv2.error:
        found[name] = "refused"
try:
    found["read_image"] = list(read_image(__import__("pathlib").Path(path)).shape)
except ValueError as err:
    found["read_image"] = str(err)
print(json.dumps(found))
"""


def _decode(path: Path, **env: str) -> dict[str, object]:
    clean = {k: v for k, v in os.environ.items() if k not in OPENCV_LIMITS}
    done = subprocess.run(
        [sys.executable, "-c", _DECODE, str(path)],
        env={**clean, **env},
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    result: dict[str, object] = json.loads(done.stdout.splitlines()[-1])
    return result


def test_the_limits_are_wigwags_own() -> None:
    assert OPENCV_LIMITS == {
        "OPENCV_IO_MAX_IMAGE_WIDTH": MAX_IMAGE_SIDE,
        "OPENCV_IO_MAX_IMAGE_HEIGHT": MAX_IMAGE_SIDE,
        "OPENCV_IO_MAX_IMAGE_PIXELS": MAX_IMAGE_PIXELS,
    }


@pytest.mark.subprocess
def test_opencv_refuses_to_decode_an_image_wider_than_the_limit_once_wigwag_is_imported(
    tmp_path: Path,
) -> None:
    wide = tmp_path / "wide.png"
    assert cv2.imwrite(str(wide), np.zeros((2, 33_000, 3), np.uint8))

    found = _decode(wide)

    # Before, both decoded it: (2, 33000, 3), a frame MediaPipe's OpenCV aborts on.
    assert found["imread"] == "refused" and found["imdecode"] == "refused", found


@pytest.mark.subprocess
def test_an_image_opencv_finds_past_its_limits_is_refused_by_read_image_with_a_reason(tmp_path: Path) -> None:
    # A smaller limit already set is kept: here OpenCV refuses what Pillow's header allows,
    # as it would for a header the two read differently.
    image = tmp_path / "photo.png"
    assert cv2.imwrite(str(image), np.zeros((20, 200, 3), np.uint8))

    found = _decode(image, OPENCV_IO_MAX_IMAGE_WIDTH="100")

    assert found["imread"] == "refused", found
    assert found["read_image"] == "OpenCV's decoder finds it larger than the image limits", found
    assert _decode(image)["read_image"] == [20, 200, 3]


@pytest.mark.subprocess
def test_a_larger_limit_already_set_is_lowered_to_wigwags(tmp_path: Path) -> None:
    wide = tmp_path / "wide.png"
    assert cv2.imwrite(str(wide), np.zeros((2, 33_000, 3), np.uint8))
    assert _decode(wide, OPENCV_IO_MAX_IMAGE_WIDTH=str(1 << 20))["imread"] == "refused"
