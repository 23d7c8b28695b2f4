"""A frame the estimator cannot take never ends a run (issue 29, item 4): it is skipped with
a warning, the run goes on, and a ROS 2 robot's last Twist is a zero."""

from __future__ import annotations

import json
import os
import random
import shutil
import subprocess
import sys
import time
import uuid
from collections.abc import Iterator
from fractions import Fraction
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

pytest.importorskip("cyclonedds", reason="cyclonedds (Cyclone DDS for Python) is not installed")

from tests.conftest import SHARED_DATA
from tests.processes import die_with_parent
from wigwag.image_files import MAX_IMAGE_SIDE
from wigwag.ros import QosProfile, loopback_config
from wigwag.ros.messages import Twist
from wigwag.ros.transport import DdsTransport

PHOTOS = SHARED_DATA / "media" / "coco_people"
DOMAIN_ID = random.SystemRandom().randint(1, 200)
#: OpenCV's remap inside MediaPipe aborts the process on a side of 32767 pixels or more.
WIDE = 33_000


@pytest.fixture(scope="module", autouse=True)
def loopback_dds() -> Iterator[None]:
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CYCLONEDDS_URI", loopback_config())
        mp.setenv("ROS_DOMAIN_ID", str(DOMAIN_ID))
        yield


def _photo_folder(tmp_path: Path) -> Path:
    """Twenty real photos with a PNG 33,000 pixels wide between the tenth and the eleventh."""
    folder = tmp_path / "photos"
    folder.mkdir()
    photos = sorted(PHOTOS.glob("*.jpg"))[:20]
    assert len(photos) == 20, f"20 photos expected in {PHOTOS}"
    for index, photo in enumerate(photos):
        shutil.copy(photo, folder / f"{index:02d}_{photo.name}")
    cv2.imwrite(str(folder / "09_wide.png"), np.full((2, WIDE, 3), 128, np.uint8))
    return folder


def _wide_video(tmp_path: Path) -> Path:
    """A real MJPEG AVI whose frames are 33,000 pixels wide: every frame reaches the
    estimator (a video's frames are not checked from a header), which must skip it."""
    import av

    path = tmp_path / "wide.avi"
    jpeg = cv2.imencode(".jpg", np.full((8, WIDE, 3), 128, np.uint8))[1].tobytes()
    with av.open(str(path), "w") as out:
        stream = out.add_stream("mjpeg", rate=10)
        stream.width, stream.height, stream.pix_fmt = WIDE, 8, "yuvj420p"
        for index in range(5):
            packet = av.Packet(jpeg)
            packet.stream, packet.pts, packet.dts, packet.time_base = stream, index, index, Fraction(1, 10)
            out.mux(packet)
    return path


def _run_on_ros2(tmp_path: Path, source: Path) -> tuple[int, list[Twist], str, list[dict[str, Any]]]:
    namespace = f"/robot_{uuid.uuid4().hex[:8]}"
    options = tmp_path / "robot.yaml"
    options.write_text(f"namespace: {namespace}\nbackend: dds\n", encoding="utf-8")
    log, stderr = tmp_path / "run.jsonl", tmp_path / "run.stderr"
    with DdsTransport(namespace=namespace) as robot_side, stderr.open("wb") as err:
        cmd_vel = robot_side.subscription("cmd_vel", Twist, qos=QosProfile(depth=5000))
        proc = subprocess.Popen(
            [sys.executable, "-m", "wigwag", "run", "--source", str(source), "--robot", "ros2",
             "--robot-options", str(options), "--log", str(log)],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err, env=dict(os.environ),
            preexec_fn=die_with_parent,
        )  # fmt: skip
        twists: list[Twist] = []
        try:
            while proc.poll() is None:
                twists += cmd_vel.receive(timeout=0.1)
            deadline = time.monotonic() + 1.0
            while time.monotonic() < deadline:
                twists += cmd_vel.receive(timeout=0.1)
        finally:
            if proc.poll() is None:
                proc.kill()
    lines = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
    return proc.returncode, twists, " ".join(stderr.read_text().split()), lines


@pytest.mark.dds
@pytest.mark.subprocess
@pytest.mark.realdata
@pytest.mark.slow
@pytest.mark.skipif(not PHOTOS.is_dir(), reason=f"photos not found at {PHOTOS}")
def test_a_photo_too_wide_in_a_folder_is_skipped_and_the_ros2_run_ends_with_a_zero_twist(
    tmp_path: Path,
) -> None:
    code, twists, said, lines = _run_on_ros2(tmp_path, _photo_folder(tmp_path))

    assert code == 0, said
    assert "09_wide.png" in said and f"longer than the limit of {MAX_IMAGE_SIDE} pixels" in said, said
    assert twists and twists[-1] == Twist(), twists[-3:]
    frames = [line["frame"] for line in lines[:-1]]
    assert frames == [index for index in range(21) if index != 10]  # the run went on past it
    assert lines[-1]["reason"] == "exit" and lines[-1]["commands"] == [{"type": "stop"}]


@pytest.mark.dds
@pytest.mark.subprocess
@pytest.mark.slow
def test_video_frames_the_estimator_cannot_take_are_skipped_and_the_ros2_run_ends_with_a_zero_twist(
    tmp_path: Path,
) -> None:
    code, twists, said, lines = _run_on_ros2(tmp_path, _wide_video(tmp_path))

    assert code == 0, said  # was 2: the first such frame ended the run
    assert f"frame 4: image of {WIDE} x 8 pixels" in said and "skipping it" in said, said
    assert twists and twists[-1] == Twist(), twists[-3:]
    assert [line["frame"] for line in lines[:-1]] == list(range(5))
    assert lines[-1]["reason"] == "exit" and lines[-1]["commands"] == [{"type": "stop"}]
