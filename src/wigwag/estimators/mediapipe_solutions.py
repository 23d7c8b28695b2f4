"""MediaPipe Pose (33 points) and Hands (21 points) through the Solutions API.

The models come from inside the ``mediapipe==0.10.21`` wheel; nothing is downloaded.
``mediapipe`` is imported when an estimator is built, so importing wigwag stays light.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
import sys
import threading
from collections import deque
from pathlib import Path
from types import ModuleType
from typing import Any

import cv2
import numpy as np

from wigwag.errors import ConfigError
from wigwag.image_files import check_image_shape
from wigwag.skeletons import MP_HAND21, MP_POSE33
from wigwag.types import Frame, Skeleton

__all__ = ["MediaPipeHands", "MediaPipePose"]

logger = logging.getLogger(__name__)

_POSE_MODELS = {0: "lite", 1: "full", 2: "heavy"}

#: The packages whose ``__init__`` imports all of mediapipe: every solution, the Tasks API
#: and, through ``drawing_utils``, matplotlib.pyplot; the outer one first, as a package
#: is registered before its subpackages.
_HEAVY_INITS = ("mediapipe", "mediapipe.python.solutions")
_import_lock = threading.RLock()
_importing_one_solution = threading.Event()


def _finish_import(module: ModuleType | None) -> None:
    """Run the ``__init__`` of a package registered un-run, once; None or a package
    imported whole is left as it is."""
    if module is None or "__getattr__" not in vars(module):
        return
    del module.__getattr__
    if module.__name__ == "mediapipe":
        # Its __init__ takes the solutions package as it finds it; it must be whole first.
        _finish_import(sys.modules.get("mediapipe.python.solutions"))
    spec = module.__spec__
    assert spec is not None and spec.loader is not None
    logger.debug("%s: now importing it whole", module.__name__)
    spec.loader.exec_module(module)


def _unrun_package(name: str) -> ModuleType:
    """``name``'s package registered in ``sys.modules`` without running its ``__init__``.

    The first attribute it lacks (PEP 562) runs the ``__init__``, so code elsewhere that
    imports the package whole gets all of it. While :func:`solution_module` imports its
    one solution, a lacking attribute is just lacking: the import system is asking whether
    a submodule is imported yet, and then imports it.
    """
    spec = importlib.util.find_spec(name)
    assert spec is not None, name
    module = importlib.util.module_from_spec(spec)

    def finish(attribute: str) -> Any:
        if _importing_one_solution.is_set():
            raise AttributeError(f"module {name!r} has no attribute {attribute!r}")
        with _import_lock:
            _finish_import(module)
        return object.__getattribute__(module, attribute)

    module.__getattr__ = finish  # type: ignore[method-assign]
    sys.modules[name] = module
    return module


def solution_module(name: str) -> ModuleType:
    """``mediapipe.python.solutions.<name>`` (``hands``, ``pose``), imported without what
    ``import mediapipe`` imports besides.

    ``import mediapipe`` runs every solution's module, the Tasks API and matplotlib.pyplot
    (for ``drawing_utils``): 0.85–0.95 s of CPU and 35 MB, against 0.28 s for the one
    solution a run uses. So the two package ``__init__`` files that do it are registered
    un-run, and run the first time anything asks them for what they lack: ``import
    mediapipe as mp; mp.solutions.drawing_utils`` elsewhere in the process still works,
    and ``mp.solutions.hands`` is this same module. When mediapipe is imported already,
    this is a plain import.
    """
    with _import_lock:
        for package in _HEAVY_INITS:
            if package not in sys.modules:
                _unrun_package(package)
        _importing_one_solution.set()
        try:
            return importlib.import_module(f"mediapipe.python.solutions.{name}")
        finally:
            _importing_one_solution.clear()


def image_problem(image: np.ndarray) -> str | None:
    """Why MediaPipe cannot take ``image`` (empty, not 8-bit, neither grey nor of 3 or 4
    channels, or past the image limits, on which MediaPipe's OpenCV aborts the process),
    or None when it can."""
    channels_ok = image.ndim == 2 or (image.ndim == 3 and image.shape[2] in (3, 4))
    if image.size == 0 or image.dtype != np.uint8 or not channels_ok:
        return f"MediaPipe takes a non-empty 8-bit grey, BGR or BGRA image, not {image.dtype} {image.shape}"
    height, width = image.shape[:2]
    try:
        # MediaPipe's OpenCV aborts the process on a side of 32767 pixels or more.
        check_image_shape(width, height)
    except ValueError as err:
        return f"{err}; MediaPipe cannot take it"
    return None


def checked_image(frame: Frame, *, quiet: bool = False) -> np.ndarray | None:
    """``frame``'s BGR image as MediaPipe can take it, or None (no skeletons) when it has
    none or one MediaPipe cannot take (:func:`image_problem`): such a frame is skipped
    with a warning (none when ``quiet``: a read-ahead looks first) and the run goes on."""
    image = frame.image
    if image is None:
        logger.debug("%s frame %d has no image; no skeletons", frame.source, frame.index)
        return None
    problem = image_problem(image)
    if problem is not None:
        if not quiet:
            logger.warning("%s frame %d: %s; skipping it (no skeletons)", frame.source, frame.index, problem)
        return None
    return image


def _rgb(frame: Frame, *, quiet: bool = False) -> np.ndarray | None:
    image = checked_image(frame, quiet=quiet)
    if image is None:
        return None
    rgb = np.asarray(cv2.cvtColor(image, cv2.COLOR_BGR2RGB))
    # A read-only array is handed to MediaPipe by reference; a writeable one is copied
    # into its packet first (0.5 ms a frame at 1280x720). Nothing writes to it afterwards.
    rgb.flags.writeable = False
    return rgb


class _RgbAhead:
    """Frames' RGB images converted on a read-ahead's thread (``put``, the estimator's
    ``prepare``) while the previous frame is estimated, taken by ``estimate`` (``take``).

    The frames come in the order they were put, some skipped (a camera's dropped ones), so
    ``take`` drops what was put before the frame it is given. Bounded: a few images.
    """

    def __init__(self) -> None:
        self._ready: deque[tuple[np.ndarray, np.ndarray]] = deque(maxlen=4)

    def put(self, frame: Frame) -> None:
        rgb = _rgb(frame, quiet=True)  # estimate warns of a frame skipped, where a serial run does
        if frame.image is not None and rgb is not None:
            self._ready.append((frame.image, rgb))

    def take(self, frame: Frame) -> np.ndarray | None:
        """The frame's RGB image converted ahead, or None (never put: convert it now)."""
        ready = self._ready
        while ready and any(image is frame.image for image, _ in ready):
            image, rgb = ready.popleft()
            if image is frame.image:
                return rgb
        return None


class _Graph:
    """One image in, the named outputs out: what ``SolutionBase.process`` does for a
    one-image graph, without building a new ``collections.namedtuple`` class on every call
    (that class is compiled with ``eval``: about 0.2 ms a frame, 1–2 % of the estimator).

    The same packet (an SRGB image frame, by reference when the array is read-only), the
    same simulated 30 fps timestamps and the same outputs, read from the solution's own
    output callbacks; only the ``outputs`` asked for are converted. ``mediapipe`` is pinned
    to 0.10.21, the last release with the Solutions API, so these members of
    ``SolutionBase`` stay where they are; ``tests/estimators`` checks both give the same.
    """

    def __init__(self, solution: Any, outputs: tuple[str, ...]) -> None:
        from mediapipe.python import packet_creator
        from mediapipe.python._framework_bindings import image_frame

        (self._input,) = solution._input_stream_type_info
        types = solution._output_stream_type_info
        self._outputs = tuple((name, types[name]) for name in outputs)
        self._image_frame = packet_creator.create_image_frame
        self._srgb = image_frame.ImageFormat.SRGB
        self.solution = solution

    def process(self, rgb: np.ndarray) -> dict[str, Any]:
        """Each of the outputs asked for, None where the graph gave none this frame."""
        solution = self.solution
        if solution._graph is None:
            raise ValueError("MediaPipe: process() after close()")
        if rgb.ndim != 3 or rgb.shape[2] != 3:
            raise ValueError("MediaPipe: the image must be three-channel RGB")
        got = solution._graph_outputs
        got.clear()
        solution._simulated_timestamp += 33333
        packet = self._image_frame(rgb, image_format=self._srgb).at(solution._simulated_timestamp)
        solution._graph.add_packet_to_input_stream(stream=self._input, packet=packet)
        solution._graph.wait_until_idle()
        return {
            name: solution._get_packet_content(kind, got[name]) if name in got else None
            for name, kind in self._outputs
        }


def _mediapipe_folder() -> Path:
    spec = importlib.util.find_spec("mediapipe")
    assert spec is not None and spec.origin is not None
    return Path(spec.origin).parent


def _xyz(landmarks: Any) -> np.ndarray:
    return np.array([(p.x, p.y, p.z) for p in landmarks.landmark], dtype=float)


class MediaPipePose:
    """One person's 33-point pose per frame (MediaPipe detects a single person).

    ``estimate`` returns [] or one :class:`Skeleton` in ``MP_POSE33``: points are
    normalised (x, y, z), scores are MediaPipe's visibility, world is metric (metres,
    origin between the hips), image_size is the frame's (width, height). Use
    ``static_image_mode=True`` for unrelated photos; the default tracks across video frames.
    Only ``model_complexity=1`` ships in the wheel; 0 and 2 raise :class:`ConfigError`
    rather than download their models.
    """

    def __init__(
        self,
        *,
        model_complexity: int = 1,
        min_detection_confidence: float = 0.5,
        min_tracking_confidence: float = 0.5,
        static_image_mode: bool = False,
    ) -> None:
        pose = solution_module("pose")
        if model_complexity not in _POSE_MODELS:
            raise ConfigError(f"pose model_complexity must be 0, 1 or 2, got {model_complexity!r}")
        model = f"pose_landmark_{_POSE_MODELS[model_complexity]}.tflite"
        # mediapipe would fetch a missing model from the network; refuse instead.
        if not (_mediapipe_folder() / "modules" / "pose_landmark" / model).exists():
            raise ConfigError(
                f"pose model_complexity={model_complexity} needs {model}, which the installed "
                "mediapipe wheel does not ship (only model_complexity=1 does); wigwag never downloads models"
            )
        self._pose: Any = pose.Pose(
            static_image_mode=static_image_mode,
            model_complexity=model_complexity,
            min_detection_confidence=min_detection_confidence,
            min_tracking_confidence=min_tracking_confidence,
        )
        self._graph = _Graph(self._pose, ("pose_landmarks", "pose_world_landmarks"))
        self._ahead = _RgbAhead()

    def prepare(self, frame: Frame) -> None:
        """Convert ``frame``'s image for MediaPipe now, on a read-ahead's thread."""
        self._ahead.put(frame)

    def estimate(self, frame: Frame) -> list[Skeleton]:
        rgb = self._ahead.take(frame)
        rgb = _rgb(frame) if rgb is None else rgb
        if rgb is None:
            return []
        if self._pose is None:
            raise ValueError("MediaPipe Pose: estimate() after close()")
        result = self._graph.process(rgb)
        landmarks, world = result["pose_landmarks"], result["pose_world_landmarks"]
        if landmarks is None:
            return []
        return [
            Skeleton(
                layout=MP_POSE33,
                points=_xyz(landmarks),
                scores=np.array([p.visibility for p in landmarks.landmark], dtype=float),
                world=None if world is None else _xyz(world),
                image_size=frame.size,
            )
        ]

    def close(self) -> None:
        """Release the graph; later calls do nothing (MediaPipe raises on a second close)."""
        if self._pose is not None:
            pose, self._pose = self._pose, None
            pose.close()


class MediaPipeHands:
    """Up to ``max_num_hands`` 21-point hands per frame, in ``MP_HAND21``.

    ``handedness`` is "left" or "right" for the person's own hand. MediaPipe labels hands
    as if the image were a mirrored selfie view; so with ``mirrored=False`` (a plain,
    unflipped camera image, the default) its labels are swapped, and with
    ``mirrored=True`` (the image was flipped horizontally, as selfie previews do) they
    are kept. Hand landmarks have no per-point confidence, so every joint's score is the
    handedness score. world is metric (metres, origin at the hand's centre).

    ``max_num_hands`` costs time beyond the hands in view: MediaPipe skips palm detection
    only while it tracks that many hands, so 2 with one hand in view runs palm detection
    on every frame (about twice the time of 1). ``wigwag run`` asks for 1 unless told
    otherwise (:func:`wigwag.app.max_hands`).
    """

    def __init__(
        self,
        *,
        max_num_hands: int = 2,
        model_complexity: int = 1,
        min_detection_confidence: float = 0.5,
        min_tracking_confidence: float = 0.5,
        static_image_mode: bool = False,
        mirrored: bool = False,
    ) -> None:
        hands = solution_module("hands")
        if model_complexity not in (0, 1):
            raise ConfigError(f"hands model_complexity must be 0 or 1, got {model_complexity!r}")
        if max_num_hands < 1:
            raise ConfigError(f"hands max_num_hands must be at least 1, got {max_num_hands!r}")
        self.mirrored = mirrored
        #: How many hands each frame is searched for (MediaPipe lists at most this many).
        self.max_num_hands = max_num_hands
        self._hands: Any = hands.Hands(
            static_image_mode=static_image_mode,
            max_num_hands=max_num_hands,
            model_complexity=model_complexity,
            min_detection_confidence=min_detection_confidence,
            min_tracking_confidence=min_tracking_confidence,
        )
        self._graph = _Graph(
            self._hands, ("multi_hand_landmarks", "multi_hand_world_landmarks", "multi_handedness")
        )
        self._ahead = _RgbAhead()

    def prepare(self, frame: Frame) -> None:
        """Convert ``frame``'s image for MediaPipe now, on a read-ahead's thread."""
        self._ahead.put(frame)

    def _handedness(self, label: str) -> str:
        side = label.lower()
        if self.mirrored:
            return side
        return "left" if side == "right" else "right"

    def estimate(self, frame: Frame) -> list[Skeleton]:
        rgb = self._ahead.take(frame)
        rgb = _rgb(frame) if rgb is None else rgb
        if rgb is None:
            return []
        if self._hands is None:
            raise ValueError("MediaPipe Hands: estimate() after close()")
        result = self._graph.process(rgb)
        hands = result["multi_hand_landmarks"]
        if not hands:
            return []
        worlds = result["multi_hand_world_landmarks"] or [None] * len(hands)
        skeletons = []
        for landmarks, world, handedness in zip(hands, worlds, result["multi_handedness"], strict=True):
            best = handedness.classification[0]
            skeletons.append(
                Skeleton(
                    layout=MP_HAND21,
                    points=_xyz(landmarks),
                    scores=np.full(len(MP_HAND21), float(best.score)),
                    world=None if world is None else _xyz(world),
                    handedness=self._handedness(best.label),
                    image_size=frame.size,
                )
            )
        return skeletons

    def close(self) -> None:
        """Release the graph; later calls do nothing (MediaPipe raises on a second close)."""
        if self._hands is not None:
            hands, self._hands = self._hands, None
            hands.close()
