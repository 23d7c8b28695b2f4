"""MediaPipe Hands' detection threshold on every real photo and video of ../shared/data:
hands found and frames per second at 0.5 and 0.7 (issue 23).

    .venv/bin/python benchmarks/eval_hand_detection.py [--quick] [--repeats N] [--json out.json]

Every photo and video here was taken by others; none was used to choose the settings
beforehand. Each source goes through wigwag's own estimator
(:class:`~wigwag.estimators.MediaPipeHands`) with the options ``wigwag run --hands ...``
gives it (one hand, :func:`wigwag.app.estimator_stage`), at each setting of
``min_detection_confidence`` and, for videos, ``min_tracking_confidence``:

- photos (``hagrid_photos/{call,four,rock,none}``, ``open_hand.jpg``, ``coco_people``) in
  static image mode, each photo on its own, as ``wigwag run`` reads an image or a folder
  of them; and, for comparison, tracked from one photo to the next, as it read a folder
  before (``tracked``);
- videos (``videos/thumbs_up.mp4``, ``open_hand.mp4``, ``street_multi_person.avi``)
  tracked, as ``wigwag run`` reads a video.

A photo counts as found when MediaPipe gives it at least one hand; a video frame when it
has a hand. Every HaGRID photo holds a hand (``none`` photos: a hand doing no gesture), and
so does ``open_hand.jpg`` (two thumbs up); in the COCO scenes hands are small, hidden or
absent, and nobody in the street video shows one to the camera. Frames per second are of
``estimate`` alone (frames decoded beforehand), the median of ``--repeats`` passes, the
settings interleaved in each pass so that other work on the machine slows all alike; CPU
milliseconds per frame (``time.process_time``, MediaPipe's threads included) beside them.

In full mode exits 1 if wigwag's default threshold (:data:`wigwag.app.HANDS_DETECTION`)
finds fewer hands than the other setting on any source. ``--quick`` runs two photos a
folder and ten frames a video once (does it run?). Exits 0 with "skipped" when the
shared data folder is absent.
"""

from __future__ import annotations

import argparse
import json
import logging
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from wigwag.app import HANDS_DETECTION
from wigwag.estimators import MediaPipeHands
from wigwag.sources import open_source
from wigwag.types import Frame

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
MEDIA = DATA / "media"
PHOTOS = {
    **{f"hagrid {name}": MEDIA / "hagrid_photos" / name for name in ("call", "four", "rock", "none")},
    "open_hand.jpg": MEDIA / "open_hand.jpg",
    "coco_people": MEDIA / "coco_people",
}
#: The photo sources in which every photo holds a hand that should be found.
HAND_PHOTOS = ("hagrid call", "hagrid four", "hagrid rock", "hagrid none", "open_hand.jpg")
VIDEOS = {
    name: MEDIA / "videos" / name for name in ("thumbs_up.mp4", "open_hand.mp4", "street_multi_person.avi")
}
DETECTION = (0.5, 0.7)
#: MediaPipe's default, and wigwag's (``wigwag run`` leaves it alone).
TRACKING = 0.5
REPEATS = 3
QUICK_PHOTOS = 2
QUICK_FRAMES = 10


@dataclass(frozen=True)
class Setting:
    """One way to run MediaPipe Hands over a source."""

    detection: float
    tracking: float = TRACKING
    static: bool = False

    @property
    def label(self) -> str:
        mode = "static" if self.static else "tracked"
        return f"detection {self.detection:g}, tracking {self.tracking:g}, {mode}"


def settings_for(kind: str) -> list[Setting]:
    """Photos: static (as wigwag runs them) and tracked (as it ran a folder before), at each
    detection threshold (static image mode has no tracking); videos: tracked, at each
    detection and tracking threshold."""
    if kind == "photos":
        return [Setting(d, static=static) for static in (True, False) for d in DETECTION]
    return [Setting(d, t) for t in (TRACKING, 0.7) for d in DETECTION]


def read_frames(path: Path, limit: int | None) -> list[Frame]:
    """The source's frames, decoded (up to ``limit``)."""
    with open_source(str(path)) as source:
        frames = []
        for frame in source:
            if limit is not None and len(frames) >= limit:
                break
            frames.append(frame)
    return frames


def run_once(frames: list[Frame], setting: Setting) -> dict[str, Any]:
    """Frames with a hand, and the time ``estimate`` took, for one pass at ``setting``."""
    estimator = MediaPipeHands(
        max_num_hands=1,
        min_detection_confidence=setting.detection,
        min_tracking_confidence=setting.tracking,
        static_image_mode=setting.static,
    )
    try:
        found = []
        started, cpu = time.perf_counter(), time.process_time()
        for frame in frames:
            found.append(bool(estimator.estimate(frame)))
        wall, cpu = time.perf_counter() - started, time.process_time() - cpu
    finally:
        estimator.close()
    return {"found": found, "wall": wall, "cpu": cpu}


def measure(frames: list[Frame], settings: list[Setting], repeats: int) -> dict[str, dict[str, Any]]:
    """Per setting: frames found (the same on every pass: MediaPipe is deterministic here),
    which were missed, and frames/s and CPU ms per frame, medians over the passes."""
    passes: dict[Setting, list[dict[str, Any]]] = {setting: [] for setting in settings}
    for _ in range(repeats):
        for setting in settings:
            passes[setting].append(run_once(frames, setting))
    result = {}
    for setting, runs in passes.items():
        found = runs[0]["found"]
        result[setting.label] = {
            "detection": setting.detection,
            "tracking": setting.tracking,
            "static": setting.static,
            "found": sum(found),
            "missed": [frames[i].index for i, hit in enumerate(found) if not hit],
            "same_on_every_pass": all(run["found"] == found for run in runs),
            "fps": statistics.median(len(frames) / run["wall"] for run in runs),
            "cpu_ms_per_frame": statistics.median(run["cpu"] / len(frames) * 1e3 for run in runs),
        }
    return result


def evaluate(quick: bool, repeats: int) -> dict[str, Any]:
    sources: dict[str, dict[str, Any]] = {}
    for kind, paths, limit in (
        ("photos", PHOTOS, QUICK_PHOTOS if quick else None),
        ("video", VIDEOS, QUICK_FRAMES if quick else None),
    ):
        for name, path in paths.items():
            frames = read_frames(path, limit)
            sources[name] = {
                "kind": kind,
                "frames": len(frames),
                "settings": measure(frames, settings_for(kind), 1 if quick else repeats),
            }
            print(f"  {name}: {len(frames)} frames", flush=True)
    return {
        "quick": quick,
        "repeats": 1 if quick else repeats,
        "default_detection": HANDS_DETECTION,
        "default_tracking": TRACKING,
        "sources": sources,
        "hand_photos": [
            {
                "setting": setting.label,
                "detection": setting.detection,
                "static": setting.static,
                "found": sum(sources[name]["settings"][setting.label]["found"] for name in HAND_PHOTOS),
            }
            for setting in settings_for("photos")
        ],
        "hand_photo_count": sum(sources[name]["frames"] for name in HAND_PHOTOS),
    }


def wigwag_setting(kind: str, detection: float) -> str:
    """The label of the setting ``wigwag run`` uses for a kind of source at ``detection``."""
    return Setting(detection, static=kind == "photos").label


def default_finds_most(report: dict[str, Any]) -> bool:
    """Whether wigwag's default threshold finds at least as many hands as the other on
    every source, each read as wigwag reads it."""
    other = next(d for d in DETECTION if d != report["default_detection"])
    for source in report["sources"].values():
        settings = source["settings"]
        ours = settings[wigwag_setting(source["kind"], report["default_detection"])]["found"]
        if ours < settings[wigwag_setting(source["kind"], other)]["found"]:
            return False
    return True


def print_report(report: dict[str, Any]) -> None:
    print(
        f"\nhands found (photos with a hand, video frames with a hand) and estimate() frames/s; "
        f"median of {report['repeats']} pass(es); wigwag's default: detection "
        f"{report['default_detection']:g}, tracking {report['default_tracking']:g}, photos static"
    )
    for name, source in report["sources"].items():
        print(f"{name} ({source['frames']} {'photos' if source['kind'] == 'photos' else 'frames'})")
        for label, figures in source["settings"].items():
            missed = figures["missed"]
            shown = " ".join(map(str, missed)) if len(missed) <= 12 else f"{len(missed)} frames"
            print(
                f"  {label:<38} found {figures['found']:>4}/{source['frames']:<4} "
                f"{figures['fps']:7.1f} frames/s {figures['cpu_ms_per_frame']:6.2f} CPU ms/frame"
                f"   missed: {shown or '-'}"
            )
    print(f"\nphotos holding a hand ({report['hand_photo_count']}): found")
    for row in report["hand_photos"]:
        print(f"  {row['setting']:<38} {row['found']}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a few photos and frames, once: does it run?")
    parser.add_argument("--repeats", type=int, default=REPEATS, help="interleaved passes per source")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    args = parser.parse_args()
    missing = [str(path) for path in (*PHOTOS.values(), *VIDEOS.values()) if not path.exists()]
    if missing:
        print(f"skipped: {', '.join(missing)} absent (the shared data folder sits beside the repository)")
        return 0
    logging.basicConfig(level=logging.WARNING)
    started = time.perf_counter()
    report = evaluate(args.quick, args.repeats)
    report["seconds"] = time.perf_counter() - started
    report["default_finds_most"] = default_finds_most(report)
    print_report(report)
    if args.json:
        args.json.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    if args.quick:
        print("quick run: nothing checked")
        return 0
    verdict = "PASS" if report["default_finds_most"] else "FAIL"
    print(f"the default threshold finds at least as many hands as the other on every source: {verdict}")
    return 0 if report["default_finds_most"] else 1


if __name__ == "__main__":
    sys.exit(main())
