"""A library of hand shapes that are *not* a model's gestures, for an explicit ``none`` class.

A classifier trained on three gestures has never seen a fourth and names it anyway. The
library gathers labelled hands from other datasets (landmark CSVs, and photo folders run
through MediaPipe Hands); ``wigwag train`` adds the rows that are neither from the training
file itself nor of one of the model's own hand shapes as the class ``none``.

The file is one ``.npz`` of number arrays plus JSON metadata (see :mod:`wigwag.modelfile`),
read with ``allow_pickle=False``: landmarks (N, 21, 2), a handedness code, and per row an
index into the metadata's list of sources and of class names.

Which negative classes are "the model's own shape" is decided by finger codes (which
fingers are straight, :func:`wigwag.features.hand.finger_states_from_angles`): a negative
class is dropped when most of its rows show a code that is common among one model class's
own rows. Euclidean distance in the 25-dimensional shape space was tried first and does
not work across sources: with consecutive-frame data a class's held-out rows lie as far
from its training rows as other people's open hands lie from a fist.
"""

from __future__ import annotations

import hashlib
import logging
import os
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wigwag import progress
from wigwag.errors import ConfigError, SourceError, WigwagError
from wigwag.features.hand import finger_states_from_angles
from wigwag.learn.datasets import LandmarkDataset, read_landmark_dataset
from wigwag.modelfile import open_model_file, require_names, write_model_file
from wigwag.models import shipped_negatives

__all__ = [
    "DEFAULT_CAP",
    "LIBRARY_FORMAT",
    "NegativeLibrary",
    "NegativeSelection",
    "NegativeSource",
    "build_negatives",
    "common_codes",
    "compact_library",
    "default_library",
    "default_library_path",
    "default_negative_sources",
    "file_digest",
    "finger_code_strings",
    "load_default_library",
    "select_negatives",
    "shared_data_root",
]

logger = logging.getLogger(__name__)

_FORMAT = "wigwag.hand_negatives/1"
#: The format tag of a negatives library file (not a recognizer: ``check`` tells them apart).
LIBRARY_FORMAT = _FORMAT
_SIDES = (None, "left", "right")  # stored as 0, 1, 2
_JOINTS = 21
#: Rows taken from each negative class, spread evenly over the class's file order: enough
#: to cover the shape, few enough that no class or source outweighs the others.
DEFAULT_CAP = 50
#: A code held by at least this share of a model class's rows is one of its shapes.
COMMON_CODE_SHARE = 0.10
#: A negative class whose rows show one of a model class's shapes at least this often is
#: that model class's shape (0.3, not a majority: classes such as openpose_hand27's Chef
#: mix shapes, and an open-hand third of them swallows a user's open hands).
OWN_SHAPE_SHARE = 0.3
#: Where the hand datasets sit inside the shared data folder (SOURCES.md).
_SHARED_SOURCES = (
    "hand_landmarks/kazuhito/keypoint.csv",
    "hand_landmarks/asl_jjocram/static/keypoint.csv",
    "hand_landmarks/openpose_hand27/HandPose_Dataset.csv",
    "media/hagrid_photos",
)
_IMAGE_SUFFIXES = {".jpg", ".jpeg", ".png", ".bmp"}


@dataclass(frozen=True)
class NegativeSource:
    """One input of a library: a display name, the path it was read from, and the SHA-256 of
    its bytes (for a photo folder, of every photo's name and bytes), which is what decides
    "same file as the training data" even when the file was copied elsewhere."""

    name: str
    path: str
    digest: str
    rows: int
    kind: str  # "landmarks" or "photos"

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "path": self.path,
            "digest": self.digest,
            "rows": self.rows,
            "kind": self.kind,
        }


@dataclass(frozen=True, eq=False)
class NegativeLibrary:
    """Labelled hands from several sources: ``points`` (N, 21, 2), ``handedness`` (N,) of
    None / "left" / "right", ``labels`` (N,) class names and ``source_index`` (N,) into
    ``sources``. A negative class is a (source, label) pair."""

    points: np.ndarray
    handedness: np.ndarray
    labels: np.ndarray
    source_index: np.ndarray
    sources: list[NegativeSource]

    def __len__(self) -> int:
        return len(self.labels)

    def class_name(self, row: int) -> str:
        return f"{self.sources[int(self.source_index[row])].name}:{self.labels[row]}"

    def class_names(self) -> np.ndarray:
        """(N,) ``source:label`` per row."""
        names = [f"{s.name}:" for s in self.sources]
        return np.array(
            [names[i] + str(lab) for i, lab in zip(self.source_index, self.labels, strict=True)], dtype=object
        )

    def subset(self, rows: np.ndarray) -> NegativeLibrary:
        return NegativeLibrary(
            self.points[rows], self.handedness[rows], self.labels[rows], self.source_index[rows], self.sources
        )

    def save(self, path: str | Path) -> Path:
        """Write the library to one ``.npz`` (number arrays + JSON metadata; no pickle)."""
        names = sorted(set(self.labels.tolist()))
        meta = {"format": _FORMAT, "sources": [s.as_dict() for s in self.sources], "labels": names}
        lookup = {name: i for i, name in enumerate(names)}
        arrays: dict[str, np.ndarray] = {
            "points": np.asarray(self.points, dtype=np.float32),
            "hand": np.array([_SIDES.index(side) for side in self.handedness.tolist()], dtype=np.int8),
            "label": np.array([lookup[name] for name in self.labels.tolist()], dtype=np.int32),
            "source": np.asarray(self.source_index, dtype=np.int32),
        }
        return write_model_file(path, meta, arrays)

    @classmethod
    def load(cls, path: str | Path) -> NegativeLibrary:
        """Read a library written by :meth:`save`; a ConfigError naming the file otherwise."""
        meta, arrays = open_model_file(path, format=_FORMAT, what="negatives library")
        try:
            names = require_names(meta.get("labels"), "labels", min_count=1, unique=True)
            sources = [_source_from_meta(item) for item in _require_list(meta.get("sources"), "sources")]
        except ConfigError as err:
            raise arrays.error(f"bad metadata in the negatives library: {err}") from err
        if not sources:
            raise arrays.error("a negatives library without sources")
        points = arrays.floats("points", (None, _JOINTS, 2))
        n = len(points)
        hand = arrays.ints("hand", (n,), low=0, high=len(_SIDES) - 1)
        label = arrays.ints("label", (n,), low=0, high=len(names) - 1)
        source = arrays.ints("source", (n,), low=0, high=len(sources) - 1)
        arrays.finish()
        counts = np.bincount(source, minlength=len(sources))
        for info, count in zip(sources, counts, strict=True):
            if info.rows != int(count):
                raise arrays.error(f"source {info.name!r} declares {info.rows} rows but holds {count}")
        return cls(
            points=points,
            handedness=np.array([_SIDES[i] for i in hand], dtype=object),
            labels=np.array([names[i] for i in label], dtype=object),
            source_index=source,
            sources=sources,
        )


def _require_list(value: object, what: str) -> list[Any]:
    if not isinstance(value, list):
        raise ConfigError(f"{what} must be a list")
    return value


def _source_from_meta(item: object) -> NegativeSource:
    if not isinstance(item, dict):
        raise ConfigError("each source must be an object")
    try:
        source = NegativeSource(**item)
    except TypeError as err:
        raise ConfigError(f"a source has fields {sorted(item)}: {err}") from err
    texts = (source.name, source.path, source.digest, source.kind)
    if not all(isinstance(t, str) and t for t in texts):
        raise ConfigError(f"source {item!r}: name, path, digest and kind must be non-empty strings")
    if not isinstance(source.rows, int) or isinstance(source.rows, bool) or source.rows < 0:
        raise ConfigError(f"source {source.name!r}: rows must be a count")
    return source


# -- where things are -------------------------------------------------------------------------


def shared_data_root() -> Path | None:
    """The shared data folder: ``$WIGWAG_DATA``, else ``../shared/data`` beside the current
    folder or beside this source checkout; None when there is none."""
    env = os.environ.get("WIGWAG_DATA")
    candidates = [Path(env)] if env else []
    candidates += [
        Path.cwd().parent / "shared" / "data",
        Path(__file__).resolve().parents[4] / "shared" / "data",
    ]
    return next((path for path in candidates if path.is_dir()), None)


def default_negative_sources(root: Path | None = None) -> list[Path]:
    """The hand datasets of the shared data folder that exist (empty when there is none)."""
    root = shared_data_root() if root is None else root
    if root is None:
        return []
    return [root / rel for rel in _SHARED_SOURCES if (root / rel).exists()]


def default_library_path() -> Path:
    """Where ``wigwag negatives build`` writes and ``wigwag train`` looks by default:
    ``$WIGWAG_NEGATIVES``, else ``$XDG_DATA_HOME/wigwag/hand_negatives.npz`` (XDG_DATA_HOME
    defaulting to ``~/.local/share``)."""
    env = os.environ.get("WIGWAG_NEGATIVES")
    if env:
        return Path(env)
    base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(base) / "wigwag" / "hand_negatives.npz"


def default_library() -> tuple[NegativeLibrary, Path] | None:
    """The library ``train`` uses by default, with its path: the user's own at
    :func:`default_library_path` when it has been built, else the one wigwag ships
    (``wigwag/models/hand_negatives.npz``); None in a checkout that has neither."""
    path = default_library_path()
    if not path.is_file():
        path = shipped_negatives() or path
    return (NegativeLibrary.load(path), path) if path.is_file() else None


def load_default_library() -> NegativeLibrary | None:
    """The library of :func:`default_library`, or None when there is none."""
    found = default_library()
    return None if found is None else found[0]


def compact_library(library: NegativeLibrary, per_class: int) -> NegativeLibrary:
    """At most ``per_class`` rows of each negative class (source and label), spread evenly
    over the class's rows in file order, so consecutive frames do not all survive together.

    ``train`` takes at most :data:`DEFAULT_CAP` rows a class, spread the same way, so a
    library compacted to a few times that teaches a model what the whole one does."""
    classes = library.class_names()
    keep: list[np.ndarray] = []
    for name in dict.fromkeys(classes.tolist()):
        rows = np.flatnonzero(classes == name)
        if len(rows) > per_class:
            rows = rows[np.linspace(0, len(rows) - 1, per_class).round().astype(int)]
        keep.append(rows)
    rows = np.sort(np.concatenate(keep))
    counts = np.bincount(library.source_index[rows], minlength=len(library.sources))
    sources = [
        NegativeSource(s.name, s.path, s.digest, int(count), s.kind)
        for s, count in zip(library.sources, counts, strict=True)
    ]
    kept = library.subset(rows)
    return NegativeLibrary(kept.points, kept.handedness, kept.labels, kept.source_index, sources)


def file_digest(path: Path) -> str:
    """SHA-256 of a file's bytes, or of a folder's image files (relative names and bytes)."""
    digest = hashlib.sha256()
    try:
        if path.is_dir():
            for image in _images(path):
                digest.update(str(image.relative_to(path)).encode("utf-8") + b"\0")
                digest.update(image.read_bytes())
        else:
            with path.open("rb") as handle:
                for block in iter(lambda: handle.read(1 << 20), b""):
                    digest.update(block)
    except OSError as err:
        raise SourceError(f"Could not read {path}: {err}") from err
    return digest.hexdigest()


def _images(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.is_file() and p.suffix.lower() in _IMAGE_SUFFIXES)


# -- building -----------------------------------------------------------------------------------


def _source_name(path: Path, taken: set[str]) -> str:
    parts = path.resolve().parts
    # Inside the shared data folder the dataset's folder names it (asl_jjocram/static/...).
    for top in ("hand_landmarks", "media"):
        if top in parts[:-1]:
            name = "/".join(parts[len(parts) - parts[::-1].index(top) :])
            break
    else:
        name = path.name if path.is_dir() else f"{path.parent.name}/{path.name}"
    unique, n = name, 2
    while unique in taken:
        unique, n = f"{name}#{n}", n + 1
    return unique


PhotoReader = Callable[[Path], LandmarkDataset]


def read_photo_folder(folder: Path) -> LandmarkDataset:
    """Hands in a folder of class sub-folders of photos, through MediaPipe Hands (every hand
    found; a sub-folder's name is its class)."""
    from wigwag.estimators import MediaPipeHands
    from wigwag.recognizers.hands import canonical_hand_points
    from wigwag.sources import open_source

    classes = sorted(p for p in folder.iterdir() if p.is_dir() and _images(p))
    if not classes:
        raise SourceError(f"{folder}: no sub-folders of photos (one per class) in it")
    points: list[np.ndarray] = []
    labels: list[str] = []
    sides: list[str | None] = []
    estimator = MediaPipeHands(static_image_mode=True)
    try:
        for sub in classes:
            with open_source(str(sub)) as frames:
                for frame in frames:
                    for hand in estimator.estimate(frame):
                        points.append(canonical_hand_points(hand, mirror_left=False))
                        labels.append(sub.name)
                        sides.append(hand.handedness)
    finally:
        estimator.close()
    return LandmarkDataset(
        points=np.array(points).reshape(-1, _JOINTS, 2),
        labels=np.array(labels, dtype=object),
        handedness=np.array(sides, dtype=object),
        label_names=[p.name for p in classes],
        source=str(folder),
    )


def build_negatives(paths: Sequence[Path], *, photo_reader: PhotoReader | None = None) -> NegativeLibrary:
    """A library from landmark CSVs (Takahashi or pose-kit) and photo folders.

    Rows with a missing joint are left out (they give no shape). Raises SourceError naming
    the input that cannot be read, and WigwagError when nothing usable is left.
    """
    if not paths:
        raise WigwagError("no sources to build negatives from (give --from PATH)")
    reader = read_photo_folder if photo_reader is None else photo_reader
    blocks: list[tuple[LandmarkDataset, np.ndarray]] = []
    sources: list[NegativeSource] = []
    for path in progress.track(paths, "negative sources"):
        if not path.exists():
            raise SourceError(f"{path}: no such file or folder")
        kind = "photos" if path.is_dir() else "landmarks"
        data = reader(path) if kind == "photos" else read_landmark_dataset(path)
        whole = np.isfinite(data.points).all(axis=(1, 2))
        if not whole.all():
            logger.info("%s: %d of %d hands miss a joint and are left out", path, (~whole).sum(), len(whole))
        rows = np.flatnonzero(whole)
        name = _source_name(path, {s.name for s in sources})
        sources.append(NegativeSource(name, str(path), file_digest(path), len(rows), kind))
        blocks.append((data, rows))
        logger.info("%s: %d hands of %d classes", name, len(rows), len(set(data.labels[rows].tolist())))
    if not sum(len(rows) for _, rows in blocks):
        raise WigwagError(f"no usable hands in {', '.join(map(str, paths))}")
    return NegativeLibrary(
        points=np.concatenate([d.points[r, :, :2] for d, r in blocks]),
        handedness=np.concatenate(
            [
                np.full(len(r), None, dtype=object) if d.handedness is None else d.handedness[r]
                for d, r in blocks
            ]
        ),
        labels=np.concatenate([d.labels[r] for d, r in blocks]).astype(object),
        source_index=np.concatenate([np.full(len(r), i, dtype=np.int64) for i, (_, r) in enumerate(blocks)]),
        sources=sources,
    )


# -- choosing the negatives of one model ----------------------------------------------------


def finger_code_strings(points: np.ndarray) -> np.ndarray:
    """Per hand (N, 21, 2) its five-finger code ("10000": thumb straight only), angle rule;
    "?" for a hand with a finger of unknown state."""
    states = finger_states_from_angles(np.asarray(points, dtype=float))
    codes = np.full(len(states), "?", dtype=object)
    known = np.isfinite(states).all(axis=1)
    codes[known] = ["".join("1" if v > 0.5 else "0" for v in row) for row in states[known]]
    return codes


def common_codes(codes: np.ndarray) -> set[str]:
    """The finger codes held by at least ``COMMON_CODE_SHARE`` of ``codes`` (a class's shapes)."""
    counts = Counter(codes.tolist())
    counts.pop("?", None)
    total = sum(counts.values())
    return {code for code, n in counts.items() if total and n / total >= COMMON_CODE_SHARE}


@dataclass(frozen=True)
class NegativeSelection:
    """The negatives one model trains on, and why the others were left out.

    ``dropped_own`` maps a negative class (``source:label``) to the model classes whose
    shape it has; ``dropped_sources`` names the sources left out as the training data's own
    file (or by request); ``kept_out`` the classes left out by name.
    """

    points: np.ndarray
    handedness: list[str | None]
    row_classes: np.ndarray
    classes: list[str]
    dropped_own: dict[str, list[str]]
    dropped_sources: list[str]
    kept_out: list[str]
    library_rows: int
    cap: int
    library: str | None = None
    shapes: dict[str, list[str]] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        return {
            "library": self.library,
            "library_rows": self.library_rows,
            "rows": len(self.points),
            "classes": len(self.classes),
            "cap_per_class": self.cap,
            "dropped_sources": self.dropped_sources,
            "dropped_as_own_shape": self.dropped_own,
            "kept_out_by_name": self.kept_out,
            "model_shapes": self.shapes,
        }


def select_negatives(
    library: NegativeLibrary,
    points: np.ndarray,
    labels: Sequence[str] | np.ndarray,
    *,
    exclude_digests: Sequence[str] = (),
    exclude_paths: Sequence[str | Path] = (),
    keep_out: Sequence[str] = (),
    none_labels: Sequence[str] = ("none",),
    cap: int = DEFAULT_CAP,
    library_name: str | None = None,
) -> NegativeSelection:
    """The library's rows a model of these training hands should learn as ``none``.

    Left out: every row of a source whose digest is in ``exclude_digests`` or whose path is
    in ``exclude_paths`` (the training file itself); classes named in ``keep_out`` (as
    ``label`` or ``source:label``); and each negative class of one of the model's own
    shapes. A model class's shapes are the finger codes held by at least 10% of its rows;
    a negative class has that shape when at least 30% of its rows show one of them. Of the
    rest, each class gives at most ``cap`` rows, evenly spread over its file order.
    """
    if cap < 1:
        raise ConfigError(f"the cap on rows per negative class must be at least 1, got {cap}")
    dropped_sources = _own_sources(library, exclude_digests, exclude_paths)
    usable = np.array(
        [library.sources[i].name not in dropped_sources for i in library.source_index], dtype=bool
    )
    names = library.class_names()
    wanted_out = set(keep_out)
    shapes = _model_shapes(points, np.asarray(labels, dtype=object), none_labels)
    rows, classes, dropped_own, kept_out = _sort_negative_classes(
        library, names, usable, wanted_out=wanted_out, shapes=shapes, cap=cap
    )
    unknown = wanted_out - {n for n in names.tolist()} - set(library.labels.tolist())
    if unknown:
        logger.warning("--keep-out names no class of the library: %s", ", ".join(sorted(unknown)))
    return NegativeSelection(
        points=library.points[rows],
        handedness=list(library.handedness[rows]),
        row_classes=names[rows],
        classes=classes,
        dropped_own=dropped_own,
        dropped_sources=dropped_sources,
        kept_out=kept_out,
        library_rows=len(library),
        cap=cap,
        library=library_name,
        shapes=shapes,
    )


def _own_sources(
    library: NegativeLibrary, exclude_digests: Sequence[str], exclude_paths: Sequence[str | Path]
) -> list[str]:
    """The names of the library's sources that are the training data's own file, by digest
    or by resolved path."""
    digests = set(exclude_digests)
    paths = {_resolved(p) for p in exclude_paths}
    return [s.name for s in library.sources if s.digest in digests or _resolved(s.path) in paths]


def _model_shapes(points: np.ndarray, labels: np.ndarray, none_labels: Sequence[str]) -> dict[str, list[str]]:
    """Per model class (``none_labels`` aside) its shapes: the finger codes common among its rows."""
    gesture_codes = finger_code_strings(points)
    return {
        str(c): sorted(common_codes(gesture_codes[labels == c]))
        for c in sorted(set(labels.tolist()))
        if c not in none_labels
    }


def _sort_negative_classes(
    library: NegativeLibrary,
    names: np.ndarray,
    usable: np.ndarray,
    *,
    wanted_out: set[str],
    shapes: dict[str, list[str]],
    cap: int,
) -> tuple[np.ndarray, list[str], dict[str, list[str]], list[str]]:
    """Each negative class of the ``usable`` rows kept out by name, dropped as one of the
    model's ``shapes``, or taken (at most ``cap`` rows): the rows taken, the classes taken,
    the dropped ones with the model classes they resemble, and the ones kept out."""
    library_codes = finger_code_strings(library.points)
    chosen: list[np.ndarray] = []
    classes: list[str] = []
    dropped_own: dict[str, list[str]] = {}
    kept_out: list[str] = []
    for name in dict.fromkeys(names[usable].tolist()):
        rows = np.flatnonzero(usable & (names == name))
        label = str(library.labels[rows[0]])
        if name in wanted_out or label in wanted_out:
            kept_out.append(name)
            continue
        own = _own_shapes_of(library_codes[rows], shapes)
        if own:
            dropped_own[name] = own
            continue
        chosen.append(_spread_rows(rows, cap))
        classes.append(name)
    taken = np.concatenate(chosen) if chosen else np.zeros(0, dtype=int)
    return taken, classes, dropped_own, kept_out


def _own_shapes_of(codes: np.ndarray, shapes: dict[str, list[str]]) -> list[str]:
    """The model classes whose shape a negative class with these finger codes has: one of
    the class's shapes shows in at least :data:`OWN_SHAPE_SHARE` of the codes."""
    return [c for c, common in shapes.items() if np.isin(codes, list(common)).mean() >= OWN_SHAPE_SHARE]


def _spread_rows(rows: np.ndarray, cap: int) -> np.ndarray:
    """At most ``cap`` of ``rows``, evenly spread over their order."""
    taken: np.ndarray = rows[
        np.unique(np.linspace(0, len(rows) - 1, min(cap, len(rows))).round().astype(int))
    ]
    return taken


def _resolved(path: str | Path) -> str:
    try:
        return str(Path(path).resolve())
    except OSError:
        return str(path)
