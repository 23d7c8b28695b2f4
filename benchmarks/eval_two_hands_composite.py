"""Per-hand and two-hand answers of ``--hands canned --two-hands canned --max-hands 2`` on
clips composited from real hand footage (issue 27, item 4): frames answered per clip and per
gesture, with each event's onset in milliseconds.

    .venv/bin/python benchmarks/eval_two_hands_composite.py [--json out.json] [--keep DIR]

No shared photo or video shows MediaPipe both of one person's hands (docs/two_hands.md), so
the clips are made from real pixels put side by side: the left 640 pixels of each frame of
``thumbs_up.mp4`` (a real right hand giving a thumbs-up, and half the face) beside their own
horizontal mirror, which shows a real-looking left hand and the other half of the face. The
figures are **composited real**: real hand pixels, arranged by this script; the second hand
is the first one's mirror image, not a second real hand. The clips (each 1280x720, 25 fps):

- ``both_then_one``: frames 20-119 with both halves moving (two fists rise, and their thumbs
  go up at frame 53), then frames 120-194 with the mirror half held on frame 0, in which no
  hand is in view (one thumb up).
- ``one_thumb``: frames 20-194 with the mirror half held on frame 0 throughout.
- ``mirror_only``: frames 20-194 with the real half held on frame 0: the mirrored (left)
  hand alone.
- ``palm_and_thumb``: the real thumbs-up half beside the mirror of ``open_hand.mp4``'s left
  640x720 (scaled from 640x360 to 1280x720): a real open palm in the left hand's place,
  frames 20-194 of each. An open palm stops the robot whatever the other hand does.

Each clip runs through ``wigwag run``'s own pipeline (:func:`wigwag.app.build_pipeline`,
``--robot log``) with and without ``--mirrored``. For each run: frames with 0, 1 and 2 hands;
per gesture the frames answered (each answer with the side the log gives it: ``right
thumb_up``, ``both both_thumbs_up``); each run of events with its onset (ms from the clip's
first frame) and its delay (ms from the first frame of the unbroken streak of frames
answering that gesture); the velocities and stops sent. None of this footage was used to
write the pairs file or to train canned. Built into a temporary folder (``--keep`` writes the
clips and logs to a folder of yours, outside the repository); nothing from the shared data
folder is kept. Exits 0 with "skipped" when the shared data folder is absent.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import tempfile
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np

VIDEOS = Path(__file__).resolve().parent.parent.parent / "shared" / "data" / "media" / "videos"
FPS = 25.0
#: The composite's size: two 640-pixel halves of a 1280x720 frame.
WIDTH, HEIGHT, HALF = 1280, 720, 640
#: thumbs_up.mp4's frame 0 shows the face with no hand in view. The hand comes into view at
#: frame 23 as a fist and its thumb is up from frame 53. The clips start before the hand
#: comes in: MediaPipe tracks a hand from the landmarks it found first, and a hand first
#: found with its thumb already up (from frame 60) reads as canned's pointing_up in 108 of
#: 120 frames, where the same frames read from frame 20 on are thumb_up.
EMPTY_FRAME = 0
FIRST, SPLIT, LAST = 20, 120, 195
#: A half of a clip's frames: (source, first, stop), where source "thumbs" is thumbs_up.mp4
#: and "palm" open_hand.mp4; a range of one frame is held (repeated) for the segment.
Half = tuple[str, int, int]
CLIP_NAMES = ("both_then_one", "one_thumb", "mirror_only", "palm_and_thumb")


def clip_plan(clip: str, *, split: int = SPLIT, last: int = LAST) -> list[tuple[Half, Half]]:
    """What ``clip`` shows in its real half and its mirrored half, segment by segment
    (frames ``FIRST`` to ``last`` of thumbs_up.mp4, changing at ``split``). Raises KeyError
    for a name not in :data:`CLIP_NAMES`."""
    empty: Half = ("thumbs", EMPTY_FRAME, EMPTY_FRAME + 1)
    plans: dict[str, list[tuple[Half, Half]]] = {
        "both_then_one": [(("thumbs", FIRST, split), ("thumbs", FIRST, split))]
        + ([(("thumbs", split, last), empty)] if split < last else []),
        "one_thumb": [(("thumbs", FIRST, last), empty)],
        "mirror_only": [(empty, ("thumbs", FIRST, last))],
        "palm_and_thumb": [(("thumbs", FIRST, last), ("palm", FIRST, last))],
    }
    return plans[clip]


_FILES = {"thumbs": "thumbs_up.mp4", "palm": "open_hand.mp4"}


def read_frames(video: Path, stop: int | None = None) -> list[np.ndarray]:
    """The images of ``video`` (the first ``stop`` of them, or all), scaled to 1280x720
    (open_hand.mp4 is 640x360)."""
    capture = cv2.VideoCapture(str(video))
    images: list[np.ndarray] = []
    try:
        while stop is None or len(images) < stop:
            ok, image = capture.read()
            if not ok:
                break
            if image.shape[:2] != (HEIGHT, WIDTH):
                image = cv2.resize(image, (WIDTH, HEIGHT), interpolation=cv2.INTER_LINEAR)
            images.append(image)
    finally:
        capture.release()
    return images


def _half(images: list[np.ndarray], index: int) -> np.ndarray:
    half: np.ndarray = images[index][:, :HALF]
    return half


def composite_frames(
    plan: list[tuple[Half, Half]], videos: dict[str, list[np.ndarray]]
) -> Iterator[np.ndarray]:
    """The frames of a :func:`clip_plan`: each the real left half of one frame beside the
    horizontal mirror of another's."""
    for (real, real_start, real_stop), (mirror, mirror_start, mirror_stop) in plan:
        length = max(real_stop - real_start, mirror_stop - mirror_start)
        for step in range(length):
            left = _half(videos[real], min(real_start + step, real_stop - 1))
            right = cv2.flip(_half(videos[mirror], min(mirror_start + step, mirror_stop - 1)), 1)
            yield np.hstack([left, right])


def build_clip(
    clip: str,
    out: Path,
    *,
    videos: dict[str, list[np.ndarray]] | None = None,
    split: int = SPLIT,
    last: int = LAST,
) -> Path:
    """Write ``clip`` (see :func:`clip_plan`) to ``out`` (an .mp4, 1280x720 at 25 fps) and
    return ``out``.

    ``videos`` are the decoded sources by :func:`clip_plan`'s names (read from the shared
    data folder when not given). Raises FileNotFoundError when a source video is missing."""
    if videos is None:
        videos = load_videos()
    writer = cv2.VideoWriter(str(out), cv2.VideoWriter.fourcc(*"mp4v"), FPS, (WIDTH, HEIGHT))
    if not writer.isOpened():
        raise OSError(f"OpenCV cannot write {out} (mp4v)")
    try:
        for image in composite_frames(clip_plan(clip, split=split, last=last), videos):
            writer.write(image)
    finally:
        writer.release()
    return out


def load_videos(
    names: tuple[str, ...] = ("thumbs", "palm"), stop: int | None = None
) -> dict[str, list[np.ndarray]]:
    """The decoded source videos by :func:`clip_plan`'s names (their first ``stop`` frames,
    or all). Raises FileNotFoundError when one is missing."""
    videos = {}
    for name in names:
        path = VIDEOS / _FILES[name]
        if not path.is_file():
            raise FileNotFoundError(f"{path} not found (see ../shared/data/SOURCES.md)")
        videos[name] = read_frames(path, stop)
    return videos


def run_clip(clip: Path, log: Path, *, mirrored: bool = False, two_hands: str | None = "canned") -> None:
    """``wigwag run --source clip --hands canned --two-hands canned --max-hands 2 --robot log
    --log log`` (with ``--mirrored`` when asked), in process."""
    from wigwag.app import build_pipeline
    from wigwag.robots import LogRobot
    from wigwag.sources import open_source

    with open_source(str(clip)) as frames:
        pipeline = build_pipeline(
            frames,
            hands="canned",
            two_hands=two_hands,
            max_hands=2,
            mirrored=mirrored,
            robot=LogRobot(),
            log=log,
        )
        pipeline.run()


def summarise(log: Path) -> dict[str, object]:
    """Frames with 0/1/2 hands, frames per answer, events with onsets (ms) and velocities of a run's log."""
    lines = [json.loads(line) for line in log.read_text().splitlines()]
    frames = [line for line in lines if "frame" in line]
    answered: Counter[str] = Counter()
    for line in frames:
        for gesture in line["gestures"]:
            answered[f"{gesture.get('hand', '?')} {gesture['name']}"] += 1
    runs = _event_runs(frames)
    velocities = Counter(
        (command["linear"], command["angular"])
        for line in frames
        for command in line["commands"]
        if command["type"] == "velocity"
    )
    stops = sum(command["type"] == "stop" for line in frames for command in line["commands"])
    return {
        "frames": len(frames),
        "hands_per_frame": dict(sorted(Counter(_hands(line) for line in frames).items())),
        "answered": dict(answered.most_common()),
        "events": runs,
        "velocities": {
            f"{linear:+.2f} m/s {angular:+.2f} rad/s": n for (linear, angular), n in velocities.items()
        },
        "stops": stops,
    }


def _hands(line: dict[str, Any]) -> int:
    """How many hands a log line answered: a two-hand answer stands for two."""
    return sum(2 if gesture.get("hand") == "both" else 1 for gesture in line["gestures"])


def _event_runs(frames: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The log's events as runs of consecutive frames with one event: its name, onset (ms
    from the first frame), length in frames, and delay: ms from the first frame of the
    unbroken streak of frames answering that gesture up to the onset."""
    runs: list[dict[str, Any]] = []
    streaks: dict[str, float] = {}  # gesture -> when its current streak of answers began
    previous = None
    for line in frames:
        shown = {gesture["name"] for gesture in line["gestures"]}
        streaks = {name: streaks.get(name, line["t"]) for name in shown}
        name = line["event"]["name"] if line.get("event") else None
        if name is not None and name == previous:
            runs[-1]["frames"] += 1
        elif name is not None:
            onset = line["t"]
            delay = onset - streaks.get(name, onset)
            runs.append(
                {"name": name, "onset_ms": round(onset * 1000), "delay_ms": round(delay * 1000), "frames": 1}
            )
        previous = name
    return runs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="write the results here too")
    parser.add_argument("--keep", type=Path, help="write the clips and logs to this folder")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    try:
        videos = load_videos()
    except FileNotFoundError as missing:
        print(f"skipped: {missing}")
        return 0
    results: dict[str, object] = {
        "data": "composited real: real hand pixels, the second hand a mirror image",
        "load_average": [round(x, 2) for x in os.getloadavg()],
    }
    print(results["data"])
    with tempfile.TemporaryDirectory() as scratch:
        folder = args.keep or Path(scratch)
        folder.mkdir(parents=True, exist_ok=True)
        for clip in CLIP_NAMES:
            path = build_clip(clip, folder / f"{clip}.mp4", videos=videos)
            for mirrored in (False, True):
                name = f"{clip}{' --mirrored' if mirrored else ''}"
                log = folder / f"{clip}{'_mirrored' if mirrored else ''}.jsonl"
                run_clip(path, log, mirrored=mirrored)
                results[name] = summarise(log)
                print(name, json.dumps(results[name]))
    results["load_average_after"] = [round(x, 2) for x in os.getloadavg()]
    print("load average before", results["load_average"], "after", results["load_average_after"])
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
