"""The canned hand set (``--hands canned``): MediaPipe's canned gesture names, and a digit.

MediaPipe's canned Gesture Recognizer answers ``closed_fist``, ``open_palm``,
``pointing_up``, ``thumb_down``, ``thumb_up``, ``victory`` and ``i_love_you``; this model
answers the same names, plus ``three`` (thumb, index and middle finger), and ``nothing``
for every other hand. It is trained only on licensed data: pose-classification-kit's
OpenPose hands (MIT) and Kazuhito Takahashi's MediaPipe keypoints (Apache-2.0).

A shape model (:class:`~wigwag.recognizers.static_hand.StaticHandClassifier`, rotation-
and mirror-free features) learns seven shapes and ``none``;
:class:`~wigwag.recognizers.oriented_hand.OrientedHandClassifier` around it splits its
``thumb`` and ``pointing`` shapes by where the finger points in the image (a thumb up or
down, a straight index up with the thumb tucked), names the thumbs-up seen from the front
by a finger-state rule (:data:`RULES`: no licensed row shows that view), and answers a
shape only with a finger code its own training rows show. Every other class of the data
trains as the explicit class ``none``.

Which source class is which name was decided from the shapes (finger codes by the angle
rule, and the finger directions) of each class, in :data:`OPENPOSE_CLASSES` and
:data:`KAZUHITO_CLASSES`. The digits of the data that are one of the named shapes (1 is
pointing up, 2 victory, 5 an open palm) train as that name, and so does 4 (four fingers,
thumb folded) as an open palm: as a class of its own it took a relaxed open hand with its
thumb bent in (open_hand.mp4) for a four, and the open palm is the stop gesture. 3 is the
one digit shipped as a name of its own; 0 and 6-9 (the thumb touching a fingertip) train
as ``none`` (not tried as digits).
"""

from __future__ import annotations

import functools
import logging
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wigwag.features.hand import SHAPE_FEATURE_NAMES, hand_shape_features
from wigwag.learn.datasets import read_landmark_dataset
from wigwag.learn.negatives import common_codes, finger_code_strings
from wigwag.learn.shipped.recipe import HAND27, KAZUHITO_KEYPOINTS, Figure, Recipe
from wigwag.learn.splits import blocked_split
from wigwag.recognizers.oriented_hand import DirectionSplit, ExtremeRule, OrientedHandClassifier
from wigwag.recognizers.static_hand import StaticHandClassifier
from wigwag.types import NOTHING

__all__ = [
    "ASL_LETTERS",
    "CANNED_NAMES",
    "KAZUHITO_CLASSES",
    "OPENPOSE_CLASSES",
    "RECIPE",
    "SPLITS",
    "evaluate_canned",
    "sample_canned",
    "train_canned",
]

logger = logging.getLogger(__name__)

#: The names the model answers besides ``nothing``: MediaPipe's canned set, then the digits.
CANNED_NAMES = (
    "closed_fist",
    "open_palm",
    "pointing_up",
    "thumb_down",
    "thumb_up",
    "victory",
    "i_love_you",
    "three",
)
NONE = "none"

OPENPOSE = HAND27.path
KAZUHITO = KAZUHITO_KEYPOINTS.path
EXPECTED = "hand_landmarks/mediapipe_expected"
ASL = "hand_landmarks/asl_jjocram/static/keypoint.csv"
MEDIA = "media"

#: Shape class of the model for each class of pose-classification-kit's hands; a class
#: not listed is ``none``. Fight_Fist and Power_Fist are fists (00000); 5, Stop, Help (a
#: flat hand held sideways) and Vulcan_Salute have all five fingers out; 1 is the index
#: alone, pointing up; Super (thumb up) and Dislike (thumb down) are one thumb shape; 2 is
#: index and middle spread; Metal is thumb, index and pinky (11001), where Horns (index
#: and pinky, thumb folded: rock) is none; 3 is thumb, index, middle; 4 four fingers with
#: the thumb folded, which trains as open_palm (see the module's docstring).
OPENPOSE_CLASSES: dict[str, str] = {
    "Fight_Fist": "closed_fist",
    "Power_Fist": "closed_fist",
    "5": "open_palm",
    "Stop": "open_palm",
    "Help": "open_palm",
    "Vulcan_Salute": "open_palm",
    "1": "pointing",
    "Super": "thumb",
    "Dislike": "thumb",
    "2": "victory",
    "Metal": "i_love_you",
    "3": "three",
    "4": "open_palm",
}
#: Kazuhito's classes: Open (five fingers), Close (a fist) and Pointer (the index alone,
#: pointing anywhere: the direction split names only the frames pointing up).
KAZUHITO_CLASSES: dict[str, str] = {"Open": "open_palm", "Close": "closed_fist", "Pointer": "pointing"}

#: Kazuhito's Pointer mixes the index alone with frames whose thumb sticks out too (an L,
#: as OpenPose's Loser, which is none): its rows with the thumb tip farther than this from
#: the index MCP, in palm sizes (95% of the digit 1's rows are nearer), are none, and a
#: hand pointing up must have its thumb as near.
POINTER_THUMB_REACH = 0.86

#: Thumb MCP to tip names the thumb's direction, index MCP to tip the index finger's. 45
#: degrees: a finger counts as up when nearer straight up than sideways. The index must
#: be straight, its PIP and DIP bends at most 30 degrees together (95% of the digit 1's
#: rows are under 28.5): a hooked index (ASL X) points nowhere.
SPLITS = (
    DirectionSplit("thumb", "thumb_mcp", "thumb_tip", {"up": "thumb_up", "down": "thumb_down"}, 45.0),
    DirectionSplit(
        "pointing",
        "index_finger_mcp",
        "index_finger_tip",
        {"up": "pointing_up"},
        45.0,
        max_bend=30.0,
        limits={"thumb_tip_to_index_finger_mcp": POINTER_THUMB_REACH},
    ),
)

#: The thumbs-up and -down seen from the front: no licensed row shows one (OpenPose's
#: Super and Dislike are side views), so a rule names it: the thumb the only straight
#: finger and 0.4 palm sizes beyond the rest of the hand, up or down. 0.4 lies between
#: the licensed thumbs (5% of Super and Dislike rows under 0.54) and Kazuhito's fists
#: with a straight thumb (95% under 0.27).
RULES = (ExtremeRule("thumb", "10000", "thumb_tip", 0.4),)

#: How asl_jjocram's letters (other people's hands, MediaPipe keypoints) are scored: a
#: letter whose hand is one of the model's shapes must get that name (S a fist, B four
#: fingers with the thumb folded (an open palm here), V index and middle spread, D the index up with the other
#: fingers curled on the thumb); the near twins of a shape, where either answer is fair,
#: are left out (A, E, M, N, T: fists with the thumb beside, under or between the
#: fingers; U, R, H: index and middle together or crossed, up or sideways; K, P: index,
#: middle and thumb, the thumb between them); every other letter must be ``nothing``.
ASL_LETTERS: dict[str, str | None] = {
    "S": "closed_fist",
    "B": "open_palm",
    "V": "victory",
    "D": "pointing_up",
    **{letter: None for letter in "AEMNTURHKP"},
}

#: MediaPipe's own labels of its expected-landmark files (its gesture recognizer's tests).
#: The rotated photos are labelled so with a rotation given to the recognizer; in the
#: image their finger points sideways.
EXPECTED_LABELS = {
    "thumb_up_landmarks.pbtxt": "thumb_up",
    "thumb_up_rotated_landmarks.pbtxt": "thumb_up",
    "fist_landmarks.pbtxt": "closed_fist",
    "victory_landmarks.pbtxt": "victory",
    "pointing_up_landmarks.pbtxt": "pointing_up",
    "pointing_up_rotated_landmarks.pbtxt": "pointing_up",
}

#: The shape model's options: the library's defaults with an ensemble of three nets.
MODEL_OPTIONS = {
    "features": ("shape",),
    "hidden": (64,),
    "n_models": 3,
    "noise": 0.1,
    "copies": 1,
    "threshold": 0.5,
    "novelty": None,
    "random_state": 0,
}


@dataclass(frozen=True)
class Rows:
    """Hands (N, 21, 2), their side, the model's label, and where each came from."""

    points: np.ndarray
    handedness: list[str | None]
    labels: np.ndarray  # the model's shape class, or none
    source_labels: np.ndarray  # "openpose:Super", "kazuhito:Open"


def licensed_rows(root: Path) -> Rows:
    """Every row of the two licensed files, labelled with the model's shape classes
    (Kazuhito's Pointer rows that show an L as none, see :data:`POINTER_THUMB_REACH`)."""
    parts = [
        ("openpose", read_landmark_dataset(root / OPENPOSE), OPENPOSE_CLASSES),
        ("kazuhito", read_landmark_dataset(root / KAZUHITO), KAZUHITO_CLASSES),
    ]
    points: list[np.ndarray] = []
    sides: list[str | None] = []
    labels: list[str] = []
    sources: list[str] = []
    for name, data, mapping in parts:
        points.append(np.asarray(data.points, dtype=float)[..., :2])
        sides += [None] * len(data.labels) if data.handedness is None else data.handedness.tolist()
        labels += [mapping.get(str(label), NONE) for label in data.labels.tolist()]
        sources += [f"{name}:{label}" for label in data.labels.tolist()]
    rows = Rows(
        np.concatenate(points), sides, np.array(labels, dtype=object), np.array(sources, dtype=object)
    )
    reach = hand_shape_features(rows.points)[:, SHAPE_FEATURE_NAMES.index("thumb_tip_to_index_finger_mcp")]
    rows.labels[(rows.source_labels == "kazuhito:Pointer") & ~(reach <= POINTER_THUMB_REACH)] = NONE
    return rows


def train_test_rows(rows: Rows) -> tuple[np.ndarray, np.ndarray]:
    """The blocked split of every source class: its first 75% of rows train, the rest test."""
    return blocked_split(rows.source_labels)


def _weights(labels: np.ndarray) -> np.ndarray:
    """Every class weighs the same in the loss, whatever its count (``none`` gathers 15
    source classes and would otherwise outweigh each gesture several times)."""
    names, index, counts = np.unique(labels, return_inverse=True, return_counts=True)
    weights: np.ndarray = (len(labels) / len(names)) / counts[index]
    return weights


def fit_canned(rows: Rows, train: np.ndarray) -> OrientedHandClassifier:
    """The model fitted on ``train`` rows."""
    base = StaticHandClassifier(**MODEL_OPTIONS)  # type: ignore[arg-type]
    base.fit(
        rows.points[train],
        rows.labels[train].tolist(),
        [rows.handedness[i] for i in train],
        sample_weight=_weights(rows.labels[train]),
    )
    codes = finger_code_strings(rows.points[train])
    labels = rows.labels[train]
    shapes = {
        name: sorted(common_codes(codes[labels == name]))
        for name in sorted(set(labels.tolist()))
        if name != NONE
    }
    return OrientedHandClassifier(base, SPLITS, RULES, shapes)


def train_canned(root: Path, out: Path) -> Path:
    """Train on each licensed source class's first 75% of rows (the rest are the card's
    in-distribution test) and write the model to ``out``."""
    rows = licensed_rows(root)
    train, _ = train_test_rows(rows)
    started = time.perf_counter()
    model = fit_canned(rows, train)
    logger.info("canned hand model fitted on %d rows in %.1f s", len(train), time.perf_counter() - started)
    return model.save(out)


# -- evaluation -----------------------------------------------------------------------------


def _share(hits: int, total: int) -> float:
    return hits / total if total else float("nan")


def _in_distribution(model: OrientedHandClassifier, rows: Rows) -> list[Figure]:
    """Held-out rows (last 25% of each source class) of the licensed data."""
    _, test = train_test_rows(rows)
    names = model.predict(rows.points[test], [rows.handedness[i] for i in test])
    truth = rows.labels[test]
    figures = []
    data = "held-out last 25% of each class of openpose_hand27 and kazuhito (blocked split)"
    for shape in sorted(set(truth.tolist())):
        mine = truth == shape
        if shape == NONE:
            value = _share(int((names[mine] != NOTHING).sum()), int(mine.sum()))
            figures.append(Figure("other shapes accepted as a gesture", value, "in distribution", data))
            continue
        split = next((s for s in SPLITS if s.shape == shape), None)
        if split is None:
            right = names[mine] == shape
        else:
            # The right name is the one of the finger's direction; nothing where it points
            # no named way or is bent (Kazuhito's Pointer points anywhere).
            want = split.direction_names(split.columns(rows.points[test][mine]))
            right = names[mine] == np.where(want == "", NOTHING, want)
        figures.append(
            Figure(f"{shape} named right", _share(int(right.sum()), int(mine.sum())), "in distribution", data)
        )
    return figures


@functools.lru_cache(maxsize=4)
def media_hands(root: Path) -> dict[str, np.ndarray]:
    """The hand MediaPipe Hands finds in each frame of the photos and videos, as ``wigwag
    run`` reads them (one hand; photos in static image mode, videos tracked), as canonical
    points (21, 2); NaN where no hand was found. Keyed by source name."""
    from wigwag.app import HANDS_DETECTION
    from wigwag.estimators import MediaPipeHands
    from wigwag.recognizers.hands import canonical_hand_points
    from wigwag.skeletons import MP_HAND21
    from wigwag.sources import open_source

    media = root / MEDIA
    sources = {
        **{
            f"hagrid {name}": (media / "hagrid_photos" / name, True)
            for name in ("call", "four", "rock", "none")
        },
        "open_hand.jpg": (media / "open_hand.jpg", True),
        "thumbs_up.mp4": (media / "videos" / "thumbs_up.mp4", False),
        "open_hand.mp4": (media / "videos" / "open_hand.mp4", False),
    }
    found: dict[str, np.ndarray] = {}
    for name, (path, still) in sources.items():
        estimator = MediaPipeHands(
            max_num_hands=1, min_detection_confidence=HANDS_DETECTION, static_image_mode=still
        )
        hands = []
        try:
            with open_source(str(path)) as source:
                for frame in source:
                    skeletons = [s for s in estimator.estimate(frame) if s.layout == MP_HAND21]
                    hands.append(
                        canonical_hand_points(skeletons[0]) if skeletons else np.full((21, 2), np.nan)
                    )
        finally:
            estimator.close()
        found[name] = np.array(hands).reshape(-1, 21, 2)
    return found


#: What each photo or video source should be named (None: every hand must be nothing).
#: open_hand.jpg shows two thumbs up (MediaPipe's one hand is scored), not an open hand;
#: hagrid four has no name here (four fingers are an open palm to this model, so it is
#: reported as accepted). hagrid none is left out: HaGRID's none box is a person's other,
#: idle hand, and in all ten photos the hand MediaPipe finds is the one making a gesture
#: (six thumbs down, four index fingers up, by eye).
MEDIA_LABELS: dict[str, str | None] = {
    "thumbs_up.mp4": "thumb_up",
    "open_hand.mp4": "open_palm",
    "open_hand.jpg": "thumb_up",
    "hagrid four": None,
    "hagrid call": None,
    "hagrid rock": None,
}


@dataclass
class _Tally:
    """Gesture frames named right, and other shapes accepted, pooled over the sources."""

    right: int = 0
    gestures: int = 0
    accepted: int = 0
    others: int = 0


def _expected(model: OrientedHandClassifier, root: Path, tally: _Tally) -> list[Figure]:
    from wigwag.recognizers.hands import canonical_hand_points
    from wigwag.sources.mediapipe_text import read_landmarks_text

    figures = []
    for file, label in EXPECTED_LABELS.items():
        (hand,) = read_landmarks_text(root / EXPECTED / file)
        (name,) = model.predict(canonical_hand_points(hand)[None]).tolist()
        tally.right, tally.gestures = tally.right + (name == label), tally.gestures + 1
        what = f"mediapipe_expected {file.removesuffix('_landmarks.pbtxt')}: {label} named right"
        figures.append(Figure(what, float(name == label), "unseen", f"{EXPECTED}/{file}: answered {name}"))
    return figures


def _media(model: OrientedHandClassifier, root: Path, tally: _Tally) -> list[Figure]:
    figures = []
    found = media_hands(root)
    for source, want in MEDIA_LABELS.items():
        points = found[source][np.isfinite(found[source]).all(axis=(1, 2))]
        names = model.predict(points) if len(points) else np.zeros(0, dtype=object)
        answers = ", ".join(f"{n} {c}" for n, c in Counter(names.tolist()).most_common())
        data = f"media/{source} through MediaPipe Hands, {len(points)} frames with a hand: {answers}"
        if want is None:
            accepted = int((names != NOTHING).sum())
            tally.accepted, tally.others = tally.accepted + accepted, tally.others + len(names)
            figures.append(
                Figure(f"{source}: other shapes accepted", _share(accepted, len(names)), "unseen", data)
            )
        else:
            right = int((names == want).sum())
            tally.right, tally.gestures = tally.right + right, tally.gestures + len(names)
            figures.append(Figure(f"{source}: {want} named right", _share(right, len(names)), "unseen", data))
    return figures


def _asl(model: OrientedHandClassifier, root: Path, tally: _Tally) -> list[Figure]:
    data = read_landmark_dataset(root / ASL)
    names = model.predict(np.asarray(data.points, dtype=float)[..., :2])
    letters = data.labels.astype(str)
    figures = []
    for letter, want in ASL_LETTERS.items():
        if want is None:
            continue
        mine = letters == letter
        right = int((names[mine] == want).sum())
        tally.right, tally.gestures = tally.right + right, tally.gestures + int(mine.sum())
        figures.append(
            Figure(
                f"asl {letter}: {want} named right",
                _share(right, int(mine.sum())),
                "unseen",
                f"{ASL} letter {letter} ({int(mine.sum())} rows)",
            )
        )
    others = ~np.isin(letters, list(ASL_LETTERS))
    accepted = names[others] != NOTHING
    tally.accepted, tally.others = tally.accepted + int(accepted.sum()), tally.others + int(others.sum())
    worst = Counter(letters[others][accepted].tolist()).most_common(4)
    kept = "".join(sorted(set(letters[others].tolist())))
    figures.append(
        Figure(
            "asl letters of other shapes accepted",
            _share(int(accepted.sum()), int(others.sum())),
            "unseen",
            f"{ASL} letters {kept} ({int(others.sum())} rows); most accepted: "
            + ", ".join(f"{letter} {count}" for letter, count in worst),
        )
    )
    return figures


def _unseen(model: OrientedHandClassifier, root: Path) -> list[Figure]:
    """MediaPipe's expected landmarks, the photos and videos, asl_jjocram's letters, and
    the goals' two figures pooled over them."""
    tally = _Tally()
    figures = [*_expected(model, root, tally), *_media(model, root, tally), *_asl(model, root, tally)]
    sources = f"mediapipe_expected, media photos and videos, {ASL}"
    return [
        Figure(
            "gesture frames named right",
            _share(tally.right, tally.gestures),
            "unseen",
            f"{sources}: {tally.gestures} hands of the canned shapes",
        ),
        Figure(
            "other shapes accepted",
            _share(tally.accepted, tally.others),
            "unseen",
            f"hagrid call, rock and four, {ASL} letters of other shapes: {tally.others} hands",
        ),
        *figures,
    ]


def evaluate_canned(root: Path, model_path: Path) -> list[Figure]:
    """The card's figures: held-out licensed rows (in distribution), then MediaPipe's
    expected landmarks, the photos and videos, and asl_jjocram's letters (unseen)."""
    model = OrientedHandClassifier.load(model_path)
    return [*_in_distribution(model, licensed_rows(root)), *_unseen(model, root)]


#: Rows of the licensed data the reproduction test compares answers on: every 37th.
SAMPLE_STEP = 37


def sample_canned(root: Path, model_path: Path) -> list[str]:
    """The model's answers on every 37th licensed row (about 420 rows)."""
    model = OrientedHandClassifier.load(model_path)
    rows = licensed_rows(root)
    pick = np.arange(0, len(rows.labels), SAMPLE_STEP)
    return [str(n) for n in model.predict(rows.points[pick], [rows.handedness[i] for i in pick]).tolist()]


RECIPE = Recipe(
    name="canned",
    flag="--hands",
    summary=(
        "MediaPipe's canned hand gestures by name (closed_fist, open_palm, pointing_up, thumb_down, "
        "thumb_up, victory, i_love_you) plus the digit three; nothing for any other hand"
    ),
    inputs=(HAND27, KAZUHITO_KEYPOINTS),
    train=train_canned,
    evaluate=evaluate_canned,
    sample=sample_canned,
    notes=(
        "thumb_up, thumb_down and pointing_up need the finger within 45 degrees of straight up "
        "(down) in the image: a sideways thumb or index is nothing (MediaPipe's rotated test photos "
        "are labelled with a rotation given to its recognizer; here they are nothing).",
        "pointing_up needs a straight index (PIP and DIP bends at most 30 degrees) and the thumb "
        "tucked (its tip within 0.86 palm sizes of the index MCP): an L or a hooked index is nothing.",
        "The thumbs-up seen from the front (knuckles to the camera) is in no licensed data; a "
        "finger-state rule names it (thumb the only straight finger, 0.4 palm sizes beyond the rest).",
        "Each shape is answered only with a finger code (angle rule) that at least 10% of its own "
        "training rows show; any other code is nothing.",
        "Four fingers with the thumb folded (a digit four, ASL B, HaGRID's four) answer open_palm.",
        "thumbs_up.mp4 opens with a fist being raised (its first 29 frames with a hand, answered "
        "closed_fist) and open_hand.mp4 with a relaxed hand hanging down (its first 51, answered "
        "nothing): the figures count them as misses.",
    ),
)
