"""Hand landmarks from folders of photos, one sub-folder per gesture: what
``wigwag train photos/`` learns from (as MediaPipe Model Maker's gesture recognizer does).

``photos/<label>/*.jpg`` (also .jpeg, .png, .bmp, .webp, any case) is run through
MediaPipe Hands in static-image mode, one photo at a time; the largest hand of each photo
becomes one row of the same Takahashi keypoints that ``wigwag record --kind static``
writes (42 wrist-relative values, left hands mirrored onto right ones). So a model trained
from the photos equals one trained from the rows saved with :meth:`PhotoDataset.save_keypoints`,
which re-trains without MediaPipe.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from wigwag.errors import SourceError
from wigwag.estimators.base import Estimator
from wigwag.estimators.mediapipe_solutions import MediaPipeHands
from wigwag.features.hand import takahashi_features
from wigwag.image_files import read_image
from wigwag.learn.datasets import LandmarkDataset, append_labelled_rows, default_label_path
from wigwag.progress import task
from wigwag.types import Frame, Skeleton

__all__ = [
    "PHOTO_SUFFIXES",
    "LabelPhotos",
    "PhotoDataset",
    "check_new_keypoint_files",
    "find_label_photos",
    "is_photo_folder",
    "read_photo_dataset",
]

logger = logging.getLogger(__name__)

#: The photo files read, by suffix (compared in lower case).
PHOTO_SUFFIXES = frozenset({".jpg", ".jpeg", ".png", ".bmp", ".webp"})
_JOINTS = 21
#: What the layout errors tell the user to make.
LAYOUT = (
    "expected one sub-folder per gesture, named after it, holding its photos: "
    f"FOLDER/<label>/*.jpg ({', '.join(sorted(PHOTO_SUFFIXES))}), e.g. photos/open/1.jpg, "
    "photos/fist/1.jpg"
)


@dataclass(frozen=True)
class LabelPhotos:
    """One gesture's folder: its label (the folder's name) and its photos, sorted by name."""

    label: str
    folder: Path
    photos: list[Path]


def _visible(path: Path) -> bool:
    return not path.name.startswith(".")


def _photos_in(folder: Path) -> list[Path]:
    return sorted(
        p for p in folder.iterdir() if _visible(p) and p.is_file() and p.suffix.lower() in PHOTO_SUFFIXES
    )


def is_photo_folder(path: Path) -> bool:
    """Whether ``path`` is a folder with at least one visible sub-folder holding a photo."""
    if not path.is_dir():
        return False
    try:
        return any(_visible(sub) and sub.is_dir() and _photos_in(sub) for sub in path.iterdir())
    except OSError:
        return False


def find_label_photos(folder: Path) -> list[LabelPhotos]:
    """The label folders of ``folder`` that hold photos, sorted by label.

    Hidden files and folders (a leading dot) are skipped; a label folder without photos is
    left out with a warning. Raises :class:`SourceError` saying which layout is expected
    when ``folder`` is missing, empty, holds photos but no label folders, or has no label
    folder with a photo.
    """
    if not folder.is_dir():
        raise SourceError(f"{folder}: no such folder; {LAYOUT}")
    try:
        entries = sorted(p for p in folder.iterdir() if _visible(p))
    except OSError as err:
        raise SourceError(f"Could not read the folder {folder}: {err}") from err
    subs = [p for p in entries if p.is_dir()]
    if not subs:
        loose = [p for p in entries if p.is_file() and p.suffix.lower() in PHOTO_SUFFIXES]
        what = f"{len(loose)} photos but no label folders" if loose else "no label folders"
        raise SourceError(f"{folder}: {what}; {LAYOUT}")
    found: list[LabelPhotos] = []
    for sub in subs:
        photos = _photos_in(sub)
        if photos:
            found.append(LabelPhotos(sub.name, sub, photos))
        else:
            logger.warning(
                "%s: no photos (%s) in this label folder; skipping it", sub, ", ".join(sorted(PHOTO_SUFFIXES))
            )
    if not found:
        names = ", ".join(p.name for p in subs[:5]) + (", …" if len(subs) > 5 else "")
        raise SourceError(f"{folder}: none of its folders ({names}) holds a photo; {LAYOUT}")
    return found


@dataclass(frozen=True, eq=False)
class PhotoDataset:
    """The hands found in a photo folder, and what could not be used.

    ``dataset`` holds one row per photo with a hand (Takahashi keypoints as (21, 2),
    handedness None, as a keypoint CSV reads back), in label then file-name order;
    ``photos`` and ``hands`` count per label the photos read and the hands found;
    ``no_hand`` lists the photos MediaPipe found no hand in, ``unreadable`` the files that
    could not be decoded, with why. Label folders without photos are not in it (they
    are skipped with a warning).
    """

    dataset: LandmarkDataset
    photos: dict[str, int]
    hands: dict[str, int]
    no_hand: list[Path] = field(default_factory=list)
    unreadable: list[tuple[Path, str]] = field(default_factory=list)

    @property
    def total_photos(self) -> int:
        return sum(self.photos.values())

    def summary(self, *, first: int = 5) -> dict[str, Any]:
        """JSON-ready counts: per label photos and hands, and the first ``first`` paths of
        photos without a hand and of unreadable files."""
        return {
            "folder": self.dataset.source,
            "photos": dict(self.photos),
            "hands": dict(self.hands),
            "no_hand": len(self.no_hand),
            "no_hand_first": [str(p) for p in self.no_hand[:first]],
            "unreadable": len(self.unreadable),
            "unreadable_first": [f"{p}: {why}" for p, why in self.unreadable[:first]],
        }

    def save_keypoints(self, path: Path) -> Path:
        """Write the rows as a new Takahashi keypoint CSV (label ids in sorted-label order,
        names in :func:`~wigwag.learn.datasets.default_label_path`), which ``wigwag train``
        reads back to the same dataset. Raises :class:`SourceError` when either file exists
        (this writes a dataset, it does not extend one) or cannot be written."""
        check_new_keypoint_files(path)
        data = self.dataset
        # Every label is written to the label file, in order, even one without hands, so ids
        # follow the sorted labels whatever the photos held.
        for label in data.label_names:
            rows = data.points[data.labels == label].reshape(-1, 2 * _JOINTS)
            append_labelled_rows(path, label, rows)
        return path


def check_new_keypoint_files(path: Path) -> None:
    """Raise :class:`SourceError` when the keypoint CSV ``path`` or its label file exists:
    :meth:`PhotoDataset.save_keypoints` writes a new dataset, it never extends one."""
    for existing in (path, default_label_path(path)):
        if existing.exists():
            raise SourceError(f"{existing} exists; --save-keypoints writes a new file, choose another name")


def _largest(hands: list[Skeleton]) -> Skeleton | None:
    def area(hand: Skeleton) -> float:
        box = hand.bbox()
        return 0.0 if box is None else (box[2] - box[0]) * (box[3] - box[1])

    return max(hands, key=area, default=None)


def _photo_hand(
    path: Path,
    estimator: Estimator,
    index: int,
    *,
    no_hand: list[Path],
    unreadable: list[tuple[Path, str]],
) -> Skeleton | None:
    """The largest hand of the photo at ``path`` (the ``index``-th read), or None: then the
    photo is added to ``unreadable`` with the reason, or to ``no_hand``, and logged."""
    try:
        image = read_image(path, cv2.IMREAD_COLOR)
    except (ValueError, OSError) as err:
        logger.warning("%s: %s; skipping it", path, err)
        unreadable.append((path, str(err)))
        return None
    frame = Frame(t=float(index), index=index, image=image, source=str(path))
    hand = _largest(list(estimator.estimate(frame)))
    if hand is None:
        logger.info("%s: no hand found", path)
        no_hand.append(path)
    return hand


def _warn_handless_labels(photos: dict[str, int], hands: dict[str, int]) -> None:
    """Warn of each label none of whose photos gave a hand: it is not learnt."""
    for label, count in hands.items():
        if not count:
            logger.warning(
                "%s: no hand found in any of its %d photos; it is not learnt", label, photos[label]
            )


def read_photo_dataset(
    folder: Path,
    *,
    estimator: Estimator | None = None,
    mirrored: bool = False,
) -> PhotoDataset:
    """Run MediaPipe Hands (static-image mode) on every photo of ``folder``'s label folders.

    The largest hand of a photo is its row (one hand per photo is what the user should
    give). ``mirrored`` says the photos are selfie views (flipped), which decides which
    hands are left ones. ``estimator`` replaces MediaPipe (anything with ``estimate(frame)``
    and ``close()``; it is not closed). Progress goes to the installed reporter
    (:mod:`wigwag.progress`), a step a photo. A photo that cannot be decoded is
    counted, logged as a warning and skipped; so is a photo without a hand (logged at info).
    Raises :class:`SourceError` for a folder of the wrong layout (see :func:`find_label_photos`).
    """
    from wigwag.recognizers.hands import canonical_hand_points  # recognizers sit above learn

    labels = find_label_photos(folder)
    total = sum(len(entry.photos) for entry in labels)
    own = estimator is None
    if estimator is None:
        estimator = MediaPipeHands(static_image_mode=True, max_num_hands=2, mirrored=mirrored)
    rows: list[np.ndarray] = []
    row_labels: list[str] = []
    photos: dict[str, int] = {}
    hands: dict[str, int] = {}
    no_hand: list[Path] = []
    unreadable: list[tuple[Path, str]] = []
    done = 0
    try:
        with task("photos", total=total) as bar:
            for entry in labels:
                photos[entry.label] = len(entry.photos)
                hands[entry.label] = 0
                for path in entry.photos:
                    hand = _photo_hand(path, estimator, done, no_hand=no_hand, unreadable=unreadable)
                    if hand is not None:
                        rows.append(takahashi_features(canonical_hand_points(hand)).reshape(_JOINTS, 2))
                        row_labels.append(entry.label)
                        hands[entry.label] += 1
                    done += 1
                    bar.advance()
    finally:
        if own:
            estimator.close()
    _warn_handless_labels(photos, hands)
    dataset = LandmarkDataset(
        points=np.array(rows, dtype=float).reshape(-1, _JOINTS, 2),
        labels=np.array(row_labels, dtype=object),
        handedness=None,
        label_names=[entry.label for entry in labels],
        source=str(folder),
    )
    return PhotoDataset(dataset, photos, hands, no_hand, unreadable)
