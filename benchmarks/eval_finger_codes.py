"""Seed 002's finger-code rules on real hands whose finger states are known (issue 23).

    .venv/bin/python benchmarks/eval_finger_codes.py [--quick] [--json out.json]

Every hand here was photographed or filmed by others, and none of it was used to make the
rules or their thresholds. Each hand's five finger states are read by each rule of
:func:`wigwag.features.hand.finger_margins` (``seed002``, the seed's own distances as
written; ``angles``, bend angles in the image plane; ``angles_3d``, bend angles with
MediaPipe's depth) and compared with the code the hand shows:

- ``mediapipe_expected``: MediaPipe's own expected landmarks on its test photos: thumb_up
  and thumb_up_rotated 10000, fist 00000, victory 01100, pointing_up and
  pointing_up_rotated 01000, and six open hands (expected_*_hand*) 11111;
- ``thumbs_up.mp4``, through MediaPipe Hands as ``wigwag run`` reads a video: frames 51-194,
  where the thumb is up, 10000; frames 24-42, the fist on its way up with the thumb laid
  over the fingers, 00000 (frames 43-50, the hand past the top of the picture, and the
  frames before, no hand, are not scored);
- ``open_hand.mp4``: every frame with a hand, 11111 (the hand hangs relaxed for the first
  second, then is held out open);
- ``open_hand.jpg`` (two thumbs-up hands, both looked for): 10000 each;
- HaGRID photos, each photo's hand as ``wigwag run`` finds it (one hand, static image
  mode): ``four`` 01111, ``rock`` 01001, ``call`` 10001 (``none`` photos show hands doing
  no gesture: no code to score).

Reports per source and rule how many hands are read right, and which codes a rule gave
instead. ``--quick`` takes the first frames of each video and two photos a folder (does it
run?). Exits 0 with "skipped" when the shared data folder is absent.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, get_args

from wigwag.app import HANDS_DETECTION
from wigwag.estimators import MediaPipeHands
from wigwag.features.hand import FingerRule, finger_code, finger_margins, hand_points, states_from_margins
from wigwag.sources import open_source
from wigwag.sources.mediapipe_text import read_landmarks_text
from wigwag.types import Skeleton

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
EXPECTED = DATA / "hand_landmarks" / "mediapipe_expected"
MEDIA = DATA / "media"
RULES: tuple[FingerRule, ...] = get_args(FingerRule)
#: MediaPipe's expected landmark files with a gesture of known finger states.
EXPECTED_CODES = {
    "thumb_up_landmarks.pbtxt": "10000",
    "thumb_up_rotated_landmarks.pbtxt": "10000",
    "fist_landmarks.pbtxt": "00000",
    "victory_landmarks.pbtxt": "01100",
    "pointing_up_landmarks.pbtxt": "01000",
    "pointing_up_rotated_landmarks.pbtxt": "01000",
    **{
        f"expected_{side}_{way}_hand{turned}_landmarks.prototxt": "11111"
        for side in ("left", "right")
        for way in ("up", "down")
        for turned in ("", "_rotated")
        if not (side == "left" and turned)
    },
}
#: thumbs_up.mp4: the code each scored frame shows, by frame index (None: not scored).
THUMBS_UP_FRAMES: Callable[[int], str | None] = lambda i: (  # noqa: E731
    "10000" if i >= 51 else "00000" if 24 <= i <= 42 else None
)
PHOTO_CODES = {"four": "01111", "rock": "01001", "call": "10001"}
QUICK_FRAMES = 60
QUICK_PHOTOS = 2


def codes_of(points: Any) -> dict[str, str | None]:
    """Each rule's finger code of one hand's landmarks (21, 3)."""
    return {rule: finger_code(states_from_margins(finger_margins(points, rule=rule))) for rule in RULES}


def expected_hands() -> Iterator[tuple[str, str, Skeleton]]:
    """(item, truth, hand) of MediaPipe's expected landmarks: points as MediaPipe wrote them."""
    for name, code in EXPECTED_CODES.items():
        (hand,) = read_landmarks_text(EXPECTED / name)
        yield name, code, hand


def video_hands(
    name: str, truth: Callable[[int], str | None], frames: int | None
) -> Iterator[tuple[str, str, Skeleton]]:
    """(item, truth, hand) of each scored frame of a video with a hand, read as ``wigwag run``
    reads a video: tracked, one hand, wigwag's detection threshold."""
    estimator = MediaPipeHands(max_num_hands=1, min_detection_confidence=HANDS_DETECTION)
    try:
        with open_source(str(MEDIA / "videos" / name)) as source:
            for frame in source:
                if frames is not None and frame.index >= frames:
                    break
                hands = estimator.estimate(frame)
                code = truth(frame.index)
                if hands and code is not None:
                    yield f"frame {frame.index}", code, hands[0]
    finally:
        estimator.close()


def photo_hands(
    path: Path, code: str, *, most: int, photos: int | None
) -> Iterator[tuple[str, str, Skeleton]]:
    """(item, truth, hand) of each hand found in a photo or a folder of them, each photo on its
    own (static image mode) as ``wigwag run`` reads photos; up to ``most`` hands a photo."""
    estimator = MediaPipeHands(
        static_image_mode=True, max_num_hands=most, min_detection_confidence=HANDS_DETECTION
    )
    try:
        with open_source(str(path)) as source:
            for frame in source:
                if photos is not None and frame.index >= photos:
                    break
                for hand in estimator.estimate(frame):
                    yield f"{path.name} #{frame.index}", code, hand
    finally:
        estimator.close()


def score(hands: Iterator[tuple[str, str, Skeleton]], *, measured: bool) -> dict[str, Any]:
    """Per rule: hands read right, and the codes given instead. ``measured``: the points are
    a MediaPipe run's (pixel-proportional by :func:`hand_points`); else as the file holds them."""
    right = Counter[str]()
    wrong: dict[str, Counter[str]] = {rule: Counter() for rule in RULES}
    total = 0
    for _, truth, hand in hands:
        total += 1
        for rule, code in codes_of(hand_points(hand) if measured else hand.points).items():
            if code == truth:
                right[rule] += 1
            else:
                wrong[rule][code or "unknown"] += 1
    return {
        "hands": total,
        "right": {rule: right[rule] for rule in RULES},
        "wrong_codes": {rule: dict(wrong[rule].most_common()) for rule in RULES},
    }


def evaluate(quick: bool) -> dict[str, Any]:
    frames = QUICK_FRAMES if quick else None
    photos = QUICK_PHOTOS if quick else None
    thumbs_up = list(video_hands("thumbs_up.mp4", THUMBS_UP_FRAMES, frames))
    sources: dict[str, dict[str, Any]] = {
        "mediapipe_expected": score(expected_hands(), measured=False),
        "thumbs_up.mp4, thumb up (51-194)": score((h for h in thumbs_up if h[1] == "10000"), measured=True),
        "thumbs_up.mp4, fist rising (24-42)": score((h for h in thumbs_up if h[1] == "00000"), measured=True),
        "open_hand.mp4": score(video_hands("open_hand.mp4", lambda i: "11111", frames), measured=True),
        "open_hand.jpg (two thumbs up)": score(
            photo_hands(MEDIA / "open_hand.jpg", "10000", most=2, photos=photos), measured=True
        ),
    }
    for folder, code in PHOTO_CODES.items():
        sources[f"hagrid {folder} ({code})"] = score(
            photo_hands(MEDIA / "hagrid_photos" / folder, code, most=1, photos=photos), measured=True
        )
    total = {rule: sum(s["right"][rule] for s in sources.values()) for rule in RULES}
    hands = sum(s["hands"] for s in sources.values())
    return {
        "quick": quick,
        "detection": HANDS_DETECTION,
        "sources": sources,
        "total": {"hands": hands, "right": total},
    }


def print_report(report: dict[str, Any]) -> None:
    width = max(len(name) for name in report["sources"]) + 2
    print(f"{'source':<{width}}{'hands':>6}" + "".join(f"{rule:>11}" for rule in RULES))
    rows = [*report["sources"].items(), ("total", report["total"])]
    for name, figures in rows:
        cells = "".join(f"{figures['right'][rule]:>11}" for rule in RULES)
        print(f"{name:<{width}}{figures['hands']:>6}{cells}")
    print("\ncodes given instead (rule: code count ...):")
    for name, figures in report["sources"].items():
        for rule in RULES:
            wrong = figures["wrong_codes"][rule]
            if wrong:
                print(f"  {name}, {rule}: " + " ".join(f"{code} {n}" for code, n in wrong.items()))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a few frames and photos: does it run?")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    args = parser.parse_args()
    if not (EXPECTED.is_dir() and MEDIA.is_dir()):
        print(f"skipped: {EXPECTED} or {MEDIA} absent (the shared data folder sits beside the repository)")
        return 0
    logging.basicConfig(level=logging.WARNING)
    started = time.perf_counter()
    report = evaluate(args.quick)
    report["seconds"] = time.perf_counter() - started
    print_report(report)
    if args.json:
        args.json.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
