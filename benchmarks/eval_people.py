"""People found on the COCO photos and the street video against a count made by eye
(issue 27): recall of people whose upper body is visible, and false people per frame.

    .venv/bin/python benchmarks/eval_people.py [--quick] [--json out.json]
        [--estimator pose|people] [--max-people N] [--check] [--overlays DIR]

The labels are ``benchmarks/labels/people.yaml``: for each of the 20 photos of
``../shared/data/media/coco_people`` and every 20th frame of
``videos/street_multi_person.avi``, each person whose head, shoulders and an upper arm show,
with a rough box, flagged ``partial`` (cut by the frame or mostly hidden) and, from the
box, tiny (under a tenth of the image high); its header says how they were made. All of
it is real footage taken by others, none of it used to build or tune an estimator: unseen.

The estimator is built as ``wigwag run`` builds it (:func:`wigwag.app.estimator_stage`
from a :class:`~wigwag.spec.PipelineSpec`): ``--estimator pose`` is today's MediaPipe Pose
(one person a frame); ``--estimator people`` asks the spec for ``--max-people`` people
(``estimator.max_people``), which needs a wigwag that has that field. The photos are read
as ``wigwag run`` reads a folder (each on its own, no tracking); the video is run through
every frame in order (tracked, as a video is) and scored on the labelled frames.

A found person is the box of its keypoints that MediaPipe deems visible
(:func:`keypoint_box`). It matches a labelled person when that box's centre lies inside
the label's box or the two boxes overlap with IoU >= 0.3; matching is one to one, greedy
by IoU (:func:`match_people`). A found person matching no label is a false person, unless
its centre lies in a ``crowd`` region of the labels (a distant crowd not counted one by
one), where it is not counted. Reported, for the photos and the street sample apart and
together, and per image: recall of the main people (neither partial nor tiny), recall
with partial and tiny people too, each kind's, and false people per frame, beside
issue 27's goal (recall >= 0.90, <= 0.05 false people per frame); and the median
milliseconds ``estimate`` took per frame, with the load average.

``--overlays DIR`` draws each scored image there: the labels thin (green main, red
partial, magenta tiny, grey crowd), the found people thick and blue.
``--quick`` scores the first four photos and the video up to frame 40 (does it run?).
``--check`` exits 1 when a goal is missed (today's one-person Pose misses it by design).
Exits 0 with "skipped" when the shared data folder is absent.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import statistics
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Annotated, Any

import cv2
import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from wigwag.app import estimator_stage
from wigwag.bodies import box_centre, box_iou
from wigwag.config import load_model
from wigwag.errors import ConfigError, WigwagError
from wigwag.estimators import Estimator
from wigwag.sources import ImageFolderSource, Source, open_source
from wigwag.spec import PipelineSpec
from wigwag.spec_sections import EstimatorSpec
from wigwag.types import Frame, Skeleton

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
MEDIA = DATA / "media"
LABELS = Path(__file__).resolve().parent / "labels" / "people.yaml"

#: A labelled person under this fraction of the image high is tiny (reported apart).
TINY_HEIGHT = 0.10
#: Boxes overlapping at least this much match (besides a found centre inside a label).
MATCH_IOU = 0.3
#: MediaPipe's visibility above which a keypoint is drawn (its own drawing utilities' 0.5).
VISIBLE = 0.5
#: Issue 27's goals.
GOAL_RECALL = 0.90
GOAL_FALSE_PER_FRAME = 0.05
#: ``--estimator people`` without ``--max-people``.
DEFAULT_PEOPLE = 6
QUICK_PHOTOS = 4
QUICK_LAST_FRAME = 40

Box = tuple[float, float, float, float]
Fraction = Annotated[float, Field(ge=0.0, le=1.0)]
BoxField = tuple[Fraction, Fraction, Fraction, Fraction]


def _check_box(box: BoxField) -> BoxField:
    x0, y0, x1, y1 = box
    if not (x0 < x1 and y0 < y1):
        raise ValueError(f"a box is [x0, y0, x1, y1] with x0 < x1 and y0 < y1, got {list(box)}")
    return box


class LabelledPerson(BaseModel):
    """One person counted by eye: a rough box as fractions of the image, y down."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    box: BoxField
    partial: bool = False
    what: str = ""
    doubt: str | None = None

    @model_validator(mode="after")
    def _box_ordered(self) -> LabelledPerson:
        _check_box(self.box)
        return self

    @property
    def tiny(self) -> bool:
        return self.box[3] - self.box[1] < TINY_HEIGHT

    @property
    def kind(self) -> str:
        """``partial``, ``tiny`` (a partial tiny person is partial) or ``main``."""
        return "partial" if self.partial else "tiny" if self.tiny else "main"


class LabelledImage(BaseModel):
    """The people of one photo or video frame, and the crowd regions not counted."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    people: list[LabelledPerson] = []
    crowd: list[BoxField] = []
    doubt: str | None = None

    @model_validator(mode="after")
    def _crowd_ordered(self) -> LabelledImage:
        for box in self.crowd:
            _check_box(box)
        return self


class LabelledVideo(BaseModel):
    """A video's labelled frames, every ``every``-th from 0."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    every: Annotated[int, Field(ge=1)]
    frames: dict[Annotated[int, Field(ge=0)], LabelledImage]

    @model_validator(mode="after")
    def _frames_on_the_step(self) -> LabelledVideo:
        off = [index for index in self.frames if index % self.every]
        if off:
            raise ValueError(f"frames {off} are not multiples of every ({self.every})")
        return self


class PeopleLabels(BaseModel):
    """``benchmarks/labels/people.yaml``: photos and videos by path under ``../shared/data/media``."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    photos: dict[str, LabelledImage]
    videos: dict[str, LabelledVideo]


def load_labels(path: Path = LABELS) -> PeopleLabels:
    """The labels file, validated; :class:`~wigwag.errors.ConfigError` names file:line: field."""
    return load_model(PeopleLabels, path)


def contains(box: Box, point: tuple[float, float]) -> bool:
    return box[0] <= point[0] <= box[2] and box[1] <= point[1] <= box[3]


def keypoint_box(skeleton: Skeleton, *, visible: float = VISIBLE) -> Box | None:
    """The box of a skeleton's keypoints scored at least ``visible`` (all finite ones when
    fewer than two are), clipped to the image; None when no keypoint is finite.

    MediaPipe places every one of its 33 points, also those outside the picture (the legs
    of a person cut at the waist), with a low visibility: those would stretch the box
    beyond the person that shows."""
    xy = np.asarray(skeleton.points, dtype=float)[:, :2]
    finite = np.isfinite(xy).all(axis=1)
    if not finite.any():
        return None
    scores = np.asarray(skeleton.scores, dtype=float)
    seen = finite & (np.nan_to_num(scores, nan=0.0) >= visible)
    chosen = xy[seen] if seen.sum() >= 2 else xy[finite]
    low = np.clip(chosen.min(axis=0), 0.0, 1.0)
    high = np.clip(chosen.max(axis=0), 0.0, 1.0)
    return float(low[0]), float(low[1]), float(high[0]), float(high[1])


@dataclass(frozen=True)
class Match:
    """How found people and labels paired up in one image (indices into each list)."""

    pairs: tuple[tuple[int, int], ...]  # (found, label)
    missed: tuple[int, ...]  # labels no found person matched
    false: tuple[int, ...]  # found people matching no label, outside every crowd region
    in_crowd: tuple[int, ...]  # found people matching no label, centred in a crowd region


def match_people(found: Sequence[Box | None], labels: Sequence[Box], crowd: Sequence[Box] = ()) -> Match:
    """Pair found people with labelled ones, one to one, greedily by IoU (ties: the nearer
    centres first). A pair may form when the found box's centre lies inside the label's box
    or their IoU is at least :data:`MATCH_IOU`. A found person without a box (no finite
    keypoint) matches nothing and is false."""
    candidates = []
    for f, found_box in enumerate(found):
        if found_box is None:
            continue
        centre = box_centre(found_box)
        for lab, label_box in enumerate(labels):
            overlap = box_iou(found_box, label_box)
            if overlap >= MATCH_IOU or contains(label_box, centre):
                distance = float(np.hypot(*np.subtract(centre, box_centre(label_box))))
                candidates.append((-overlap, distance, f, lab))
    pairs: list[tuple[int, int]] = []
    used_found: set[int] = set()
    used_labels: set[int] = set()
    for _, _, f, lab in sorted(candidates):
        if f not in used_found and lab not in used_labels:
            pairs.append((f, lab))
            used_found.add(f)
            used_labels.add(lab)
    unmatched = [f for f in range(len(found)) if f not in used_found]
    crowded = [
        f
        for f in unmatched
        if (box := found[f]) is not None and any(contains(region, box_centre(box)) for region in crowd)
    ]
    return Match(
        pairs=tuple(sorted(pairs)),
        missed=tuple(lab for lab in range(len(labels)) if lab not in used_labels),
        false=tuple(f for f in unmatched if f not in crowded),
        in_crowd=tuple(crowded),
    )


KINDS = ("main", "partial", "tiny")
#: Main people by box height (a fraction of the image's): far, middle, near.
HEIGHT_BANDS = ((0.10, 0.20), (0.20, 0.40), (0.40, 1.00))


def height_band(box: Box) -> str:
    """The name of the :data:`HEIGHT_BANDS` band ``box``'s height falls in."""
    height = box[3] - box[1]
    low, high = next(((lo, hi) for lo, hi in HEIGHT_BANDS if height < hi), HEIGHT_BANDS[-1])
    return f"{low:.2f}-{high:.2f}"


@dataclass
class ImageScore:
    """One scored photo or frame: labels and matches per kind, false and crowd people."""

    name: str
    frame: int | None
    found: int
    labels: dict[str, int]
    matched: dict[str, int]
    false: int
    in_crowd: int
    #: Main people per :func:`height_band`: [found, labelled].
    main_by_height: dict[str, list[int]] = field(default_factory=dict)
    #: The ``what`` of each labelled person found, and the boxes of the false people.
    found_people: list[str] = field(default_factory=list)
    false_boxes: list[list[float]] = field(default_factory=list)


def score_image(
    name: str, frame: int | None, skeletons: Sequence[Skeleton], labelled: LabelledImage
) -> ImageScore:
    """Match ``skeletons`` against ``labelled`` and count per kind."""
    found = [keypoint_box(skeleton) for skeleton in skeletons]
    people = labelled.people
    match = match_people(found, [person.box for person in people], labelled.crowd)
    labels = {kind: sum(person.kind == kind for person in people) for kind in KINDS}
    matched = {kind: sum(people[lab].kind == kind for _, lab in match.pairs) for kind in KINDS}
    found_labels = {lab for _, lab in match.pairs}
    bands: dict[str, list[int]] = {}
    for lab, person in enumerate(people):
        if person.kind == "main":
            band = bands.setdefault(height_band(person.box), [0, 0])
            band[0] += lab in found_labels
            band[1] += 1
    return ImageScore(
        name,
        frame,
        len(found),
        labels,
        matched,
        len(match.false),
        len(match.in_crowd),
        main_by_height=bands,
        found_people=[people[lab].what or f"person {lab}" for _, lab in match.pairs],
        false_boxes=[[round(v, 3) for v in box] for f in match.false if (box := found[f]) is not None],
    )


def _ratio(numerator: int, denominator: int) -> float | None:
    return numerator / denominator if denominator else None


def _band_sums(scores: Sequence[ImageScore], band: str) -> tuple[int, int]:
    found = sum(score.main_by_height.get(band, [0, 0])[0] for score in scores)
    return found, sum(score.main_by_height.get(band, [0, 0])[1] for score in scores)


def summarize(scores: Sequence[ImageScore], max_people: int | None = None) -> dict[str, Any]:
    """Recall per kind and overall, false people per frame, for a set of scored images; the
    main recall per height band; with ``max_people``, the most main recall an estimator
    giving that many people a frame could reach."""
    labels = {kind: sum(score.labels[kind] for score in scores) for kind in KINDS}
    matched = {kind: sum(score.matched[kind] for score in scores) for kind in KINDS}
    false = sum(score.false for score in scores)
    summary: dict[str, Any] = {
        "frames": len(scores),
        "labels": labels,
        "matched": matched,
        "recall_main": _ratio(matched["main"], labels["main"]),
        "recall_all": _ratio(sum(matched.values()), sum(labels.values())),
        **{f"recall_{kind}": _ratio(matched[kind], labels[kind]) for kind in ("partial", "tiny")},
        "found": sum(score.found for score in scores),
        "false": false,
        "in_crowd": sum(score.in_crowd for score in scores),
        "false_per_frame": _ratio(false, len(scores)),
        "recall_main_by_height": {
            f"{low:.2f}-{high:.2f}": _ratio(*_band_sums(scores, f"{low:.2f}-{high:.2f}"))
            for low, high in HEIGHT_BANDS
        },
    }
    if max_people is not None:
        reachable = sum(min(max_people, score.labels["main"]) for score in scores)
        summary["recall_main_bound"] = _ratio(reachable, labels["main"])
    recall, per_frame = summary["recall_main"], summary["false_per_frame"]
    summary["goal_met"] = (
        recall is not None
        and recall >= GOAL_RECALL
        and per_frame is not None
        and per_frame <= GOAL_FALSE_PER_FRAME
    )
    return summary


def pipeline_spec(estimator: str, max_people: int) -> PipelineSpec:
    """The spec ``wigwag run`` would hold: MediaPipe Pose, for ``max_people`` people when
    above 1 (the spec's ``estimator.max_people``; ConfigError when this wigwag lacks it)."""
    if estimator not in ("pose", "people"):
        raise ConfigError(f"--estimator must be pose or people, got {estimator!r}")
    people = max_people if estimator == "people" else 1
    if people > 1 and "max_people" not in EstimatorSpec.model_fields:
        raise ConfigError(
            "this wigwag has no estimator.max_people (issue 27's multi-person estimator): "
            "only --estimator pose (one person a frame) can run here"
        )
    section: dict[str, Any] = {"estimator": "pose"}
    if people > 1:
        section["max_people"] = people
    return PipelineSpec.model_validate({"estimator": section})


@dataclass
class Timing:
    """Milliseconds ``estimate`` took, per frame."""

    ms: list[float] = field(default_factory=list)

    def median(self) -> float | None:
        return statistics.median(self.ms) if self.ms else None


def _estimate(estimator: Estimator, frame: Frame, timing: Timing) -> list[Skeleton]:
    started = time.perf_counter()
    skeletons = estimator.estimate(frame)
    timing.ms.append((time.perf_counter() - started) * 1e3)
    return skeletons


def _run(spec: PipelineSpec, source: Source, timing: Timing) -> Iterator[tuple[Frame, list[Skeleton]]]:
    estimator = estimator_stage(spec, source)
    try:
        for frame in source:
            yield frame, _estimate(estimator, frame, timing)
    finally:
        estimator.close()


#: Overlay colours (BGR): main, partial and tiny labels, crowd regions, found people.
_COLOURS = {
    "main": (0, 200, 0),
    "partial": (0, 0, 255),
    "tiny": (255, 0, 255),
    "crowd": (160, 160, 160),
    "found": (255, 128, 0),
}


def save_overlay(path: Path, frame: Frame, skeletons: Sequence[Skeleton], labelled: LabelledImage) -> None:
    """The image with the labelled boxes (thin) and the found people's boxes (thick) over it,
    to see by eye what was matched and missed."""
    if frame.image is None:
        return
    image = frame.image.copy()
    height, width = image.shape[:2]

    def rectangle(box: Box, colour: tuple[int, int, int], thickness: int) -> None:
        corners = (int(box[0] * width), int(box[1] * height)), (int(box[2] * width), int(box[3] * height))
        cv2.rectangle(image, *corners, colour, thickness)

    for region in labelled.crowd:
        rectangle(region, _COLOURS["crowd"], 1)
    for person in labelled.people:
        rectangle(person.box, _COLOURS[person.kind], 1)
    for box in filter(None, (keypoint_box(skeleton) for skeleton in skeletons)):
        rectangle(box, _COLOURS["found"], 3)
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), image)


def score_photos(
    spec: PipelineSpec, labels: PeopleLabels, quick: bool, timing: Timing, overlays: Path | None = None
) -> list[ImageScore]:
    """Each labelled photo, read as ``wigwag run`` reads a folder of them (stills)."""
    names = list(labels.photos)[:QUICK_PHOTOS] if quick else list(labels.photos)
    absent = [name for name in names if not (MEDIA / name).is_file()]
    if absent:
        raise ConfigError(f"{LABELS}: labelled photos not in {MEDIA}: {', '.join(absent)}")
    scores = []
    with ImageFolderSource([MEDIA / name for name in names], name="coco_people") as source:
        for frame, skeletons in _run(spec, source, timing):
            name = names[frame.index]
            scores.append(score_image(name, None, skeletons, labels.photos[name]))
            if overlays is not None:
                save_overlay(overlays / f"{Path(name).stem}.png", frame, skeletons, labels.photos[name])
    unread = sorted(set(names) - {score.name for score in scores})
    if unread:
        raise ConfigError(f"labelled photos that could not be read: {', '.join(unread)}")
    return scores


def score_video(
    spec: PipelineSpec,
    name: str,
    video: LabelledVideo,
    quick: bool,
    timing: Timing,
    overlays: Path | None = None,
) -> list[ImageScore]:
    """Every frame of the video in order (tracked, as ``wigwag run`` reads a video), scored
    on the labelled ones."""
    last = min(max(video.frames), QUICK_LAST_FRAME) if quick else max(video.frames)
    scores = []
    with open_source(str(MEDIA / name)) as source:
        for frame, skeletons in _run(spec, source, timing):
            if frame.index in video.frames:
                labelled = video.frames[frame.index]
                scores.append(score_image(name, frame.index, skeletons, labelled))
                if overlays is not None:
                    save_overlay(
                        overlays / f"{Path(name).stem}_{frame.index:04d}.png", frame, skeletons, labelled
                    )
            if frame.index >= last:
                break
    missing = sorted(set(index for index in video.frames if index <= last) - {s.frame for s in scores})
    if missing:
        raise ConfigError(f"{name}: labelled frames {missing} were not read (the video ends sooner)")
    return scores


def evaluate(estimator: str, max_people: int, quick: bool, overlays: Path | None = None) -> dict[str, Any]:
    """Run the estimator over the labelled photos and frames and score them (and draw each
    into ``overlays``, when given)."""
    spec = pipeline_spec(estimator, max_people)
    labels = load_labels()
    people = int(spec.estimator.model_dump().get("max_people", 1))
    photo_time, video_time = Timing(), Timing()
    load_before = os.getloadavg()
    photos = score_photos(spec, labels, quick, photo_time, overlays)
    street = [
        score
        for name, video in labels.videos.items()
        for score in score_video(spec, name, video, quick, video_time, overlays)
    ]
    return {
        "estimator": estimator,
        "max_people": people,
        "quick": quick,
        "summary": {
            "coco": summarize(photos, people),
            "street": summarize(street, people),
            "all": summarize(photos + street, people),
        },
        "ms_per_frame": {"coco": photo_time.median(), "street": video_time.median()},
        "load_average": {"before": load_before[0], "after": os.getloadavg()[0]},
        "images": [asdict(score) for score in photos + street],
        "goal": {"recall_main": GOAL_RECALL, "false_per_frame": GOAL_FALSE_PER_FRAME},
    }


def _fmt(value: float | None) -> str:
    return "  -  " if value is None else f"{value:5.3f}"


def print_report(report: dict[str, Any]) -> None:
    print(
        f"\npeople found by estimator {report['estimator']!r} (max_people {report['max_people']}) "
        "against benchmarks/labels/people.yaml (real, unseen)"
    )
    print(f"{'image':<44} found   main partial   tiny  false  crowd")
    for image in report["images"]:
        name = image["name"] if image["frame"] is None else f"{Path(image['name']).name} #{image['frame']}"
        cells = " ".join(f"{image['matched'][kind]:>3}/{image['labels'][kind]:<3}" for kind in KINDS)
        print(f"{name:<44} {image['found']:>5}  {cells}  {image['false']:>5}  {image['in_crowd']:>5}")
    print(f"\n{'':<8} frames  recall main      with partial+tiny  partial  tiny   false/frame  goal met")
    for part, s in report["summary"].items():
        main = f"({s['matched']['main']}/{s['labels']['main']})"
        every = f"({sum(s['matched'].values())}/{sum(s['labels'].values())})"
        recalls = f"{_fmt(s['recall_main'])} {main:<10} {_fmt(s['recall_all'])} {every:<11}"
        kinds = f"{_fmt(s['recall_partial'])}    {_fmt(s['recall_tiny'])}"
        false = f"{_fmt(s['false_per_frame'])} ({s['false']:>2})"
        print(f"{part:<8} {s['frames']:>6}  {recalls} {kinds}  {false}   {'yes' if s['goal_met'] else 'no'}")
    print(f"\nmain recall by box height (far to near); the most {report['max_people']} a frame could reach")
    for part, s in report["summary"].items():
        bands = "  ".join(f"{band} {_fmt(recall)}" for band, recall in s["recall_main_by_height"].items())
        print(f"{part:<8} {bands}   bound {_fmt(s.get('recall_main_bound'))}")
    times, load = report["ms_per_frame"], report["load_average"]
    print(
        f"\nestimate() median ms/frame: photos {_fmt(times['coco'])}, street {_fmt(times['street'])} "
        f"(load average {load['before']:.2f} before, {load['after']:.2f} after); goal: recall >= "
        f"{GOAL_RECALL}, false people per frame <= {GOAL_FALSE_PER_FRAME}"
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="four photos and frames 0-40: does it run?")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    parser.add_argument("--estimator", default="pose", help="pose (one person, today's) or people")
    parser.add_argument(
        "--max-people", type=int, default=DEFAULT_PEOPLE, help="people for --estimator people"
    )
    parser.add_argument("--check", action="store_true", help="exit 1 when a goal is missed")
    parser.add_argument("--overlays", type=Path, help="draw labels and found people on each image here")
    args = parser.parse_args(argv)
    if not MEDIA.is_dir():
        print(f"skipped: {MEDIA} absent (the shared data folder sits beside the repository)")
        return 0
    logging.basicConfig(level=logging.WARNING)
    try:
        report = evaluate(args.estimator, args.max_people, args.quick, args.overlays)
    except WigwagError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print_report(report)
    if args.json:
        args.json.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    if args.quick or not args.check:
        return 0
    return 0 if all(part["goal_met"] for part in report["summary"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
