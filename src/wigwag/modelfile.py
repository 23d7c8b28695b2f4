"""Trained models on disk: one ``.npz`` of numpy arrays plus a JSON metadata string.

A model file comes from elsewhere (shared, downloaded, half copied), so reading one checks
everything before a model is built from it, and every problem is a :class:`ConfigError`
that names the file and says what is wrong:

- the file: a regular file of at most :data:`MAX_TOTAL_BYTES`; a pipe, a device or a
  larger file is refused unread, with a :class:`~wigwag.errors.MalformedConfigError`;
- the container: a zip archive of at most :data:`MAX_MEMBERS` ``.npy`` members, stored or
  deflated, not encrypted, whose declared uncompressed sizes are at most
  :data:`MAX_MEMBER_BYTES` each and :data:`MAX_TOTAL_BYTES` together. A zip bomb is refused
  before anything is inflated, and inflating never runs past a member's declared size;
- each member: an ``.npy`` header (version 1 or 2) whose dtype is a plain number (boolean,
  integer or float) and whose shape accounts for exactly the bytes present. Object arrays
  are refused: they would need pickle, and a model file must never run code;
- the metadata (member ``meta``): a UTF-8 JSON object of at most :data:`MAX_META_BYTES`
  with a string ``format`` tag saying which model class the arrays belong to.

Each model class then takes its arrays through :class:`ModelArrays`, which checks every
array's shape and dtype against the metadata (layer sizes chain, class counts match the
outputs, values are finite) and refuses arrays left over, so a model that loads can predict.

:data:`MODEL_FORMATS` maps every recognizer's format tag to what it is and its loader, and
:func:`model_format` reads a file's tag: the one way to tell model files apart.
"""

from __future__ import annotations

import enum
import io
import json
import math
import re
import struct
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from wigwag.errors import ConfigError, MalformedConfigError
from wigwag.registry import Registry, load_target
from wigwag.user_files import check_user_file, open_user_file

__all__ = [
    "FALLBACK_FORMAT",
    "MAX_MAGNITUDE",
    "MAX_MEMBERS",
    "MAX_MEMBER_BYTES",
    "MAX_META_BYTES",
    "MAX_TOTAL_BYTES",
    "MIN_POSITIVE",
    "MODEL_FORMATS",
    "ModelArrays",
    "ModelFormat",
    "ModelKind",
    "model_format",
    "open_model_file",
    "read_model_file",
    "require_bool",
    "require_int",
    "require_names",
    "require_number",
    "require_seed",
    "write_model_file",
]

#: Most members (arrays) a model file may hold.
MAX_MEMBERS = 10_000
#: Largest declared uncompressed size of one member, and of all of them together.
MAX_MEMBER_BYTES = 256 * 2**20
MAX_TOTAL_BYTES = 256 * 2**20
#: Largest metadata JSON.
MAX_META_BYTES = 2**20
#: Bounds on stored values: beyond them a prediction overflows. Trained models floor their
#: scales at 1e-12 or above, and no weight or template of one comes near 1e12.
MAX_MAGNITUDE = 1e12
MIN_POSITIVE = 1e-12

#: What reading a damaged zip or npy member can raise besides BadZipFile: zlib and struct
#: errors from mangled headers, EOFError from a cut-off member, NotImplementedError for an
#: unknown compression method, RuntimeError for an encrypted member, OverflowError for
#: absurd offsets.
_DAMAGED = (
    OSError,
    EOFError,
    ValueError,
    zipfile.BadZipFile,
    zipfile.LargeZipFile,
    zlib.error,
    struct.error,
    NotImplementedError,
    RuntimeError,
    OverflowError,
)
_NUMBER_KINDS = "biuf"
_MEMBER_NAME = re.compile(r"[A-Za-z0-9_.\-]{1,200}\.npy")


def write_model_file(path: str | Path, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> Path:
    """Write ``arrays`` and ``meta`` (which must hold a ``format`` tag) to ``path`` (.npz added)."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_suffix(".npz")
    path.parent.mkdir(parents=True, exist_ok=True)
    packed = {**arrays, "meta": np.frombuffer(json.dumps(meta).encode("utf-8"), dtype=np.uint8)}
    np.savez_compressed(path, **packed)
    return path


def read_model_file(path: str | Path, *, what: str = "model") -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The metadata and arrays of a model file; never unpickles anything.

    Raises ConfigError naming the file when it is unreadable, damaged, too big, holds
    anything but plain number arrays, or has no JSON metadata with a format tag.
    """
    path = Path(path)
    # A regular file of at most the size its members may have together: a pipe, a device or
    # a file of gigabytes is refused before the zip reader seeks or reads in it.
    with open_user_file(path, what=what, max_bytes=MAX_TOTAL_BYTES, error=MalformedConfigError) as handle:
        if path.suffix.lower() in (".yaml", ".yml", ".json") and not zipfile.is_zipfile(handle):
            # A configuration where a trained model was asked for: say so, not "damaged".
            raise ConfigError(
                f"{path}: a configuration file, not a {what}; a {what} is the .npz that wigwag train writes"
            )
        try:
            arrays = _read_members(handle)
        except ConfigError as err:
            raise ConfigError(f"{path}: not a usable {what}: {err}") from err
        except _DAMAGED as err:
            raise ConfigError(
                f"{path}: not a usable {what} (a damaged .npz file): {type(err).__name__}: {err}"
            ) from err
    meta = _read_meta(path, arrays.pop("meta", None), what)
    return meta, arrays


def _read_members(file: BinaryIO) -> dict[str, np.ndarray]:
    arrays: dict[str, np.ndarray] = {}
    with zipfile.ZipFile(file) as archive:
        infos = archive.infolist()
        if len(infos) > MAX_MEMBERS:
            raise ConfigError(f"{len(infos)} members, more than {MAX_MEMBERS}")
        # Declared sizes bound what inflating may produce (see the bounded read below), so
        # checking them refuses a zip bomb before a byte of it is inflated.
        total = sum(info.file_size for info in infos)
        if total > MAX_TOTAL_BYTES:
            raise ConfigError(
                f"its members declare {total} bytes unpacked; a model may have at most "
                f"{MAX_TOTAL_BYTES} (a zip bomb?)"
            )
        for info in infos:
            if info.file_size > MAX_MEMBER_BYTES:
                raise ConfigError(
                    f"member {info.filename!r} declares {info.file_size} bytes unpacked; "
                    f"an array may have at most {MAX_MEMBER_BYTES} (a zip bomb?)"
                )
            if not _MEMBER_NAME.fullmatch(info.filename):
                raise ConfigError(f"member {info.filename!r} is not a numpy array (.npy)")
            if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
                raise ConfigError(f"member {info.filename!r} uses compression method {info.compress_type}")
            if info.flag_bits & 0x1:
                raise ConfigError(f"member {info.filename!r} is encrypted")
            name = info.filename.removesuffix(".npy")
            if name in arrays:
                raise ConfigError(f"member {info.filename!r} appears twice")
            with archive.open(info) as member:
                # A bounded read: inflating stops at the declared size even if the data goes on.
                data = member.read(info.file_size)
            if len(data) != info.file_size:
                raise ConfigError(f"member {info.filename!r} is cut short")
            arrays[name] = _parse_npy(info.filename, data)
    return arrays


def _parse_npy(name: str, data: bytes) -> np.ndarray:
    """One ``.npy`` member, its header checked before numpy allocates anything for it."""
    # numpy.lib.format has no annotations, hence the ignores.
    stream = io.BytesIO(data)
    version = np.lib.format.read_magic(stream)  # type: ignore[no-untyped-call]
    if version == (1, 0):
        shape, _, dtype = np.lib.format.read_array_header_1_0(stream)  # type: ignore[no-untyped-call]
    elif version == (2, 0):
        shape, _, dtype = np.lib.format.read_array_header_2_0(stream)  # type: ignore[no-untyped-call]
    else:
        raise ConfigError(f"member {name!r} has npy format version {version}")
    if dtype.hasobject or dtype.kind not in _NUMBER_KINDS or dtype.fields is not None or dtype.shape:
        raise ConfigError(
            f"member {name!r} holds {dtype} values; a model holds plain numbers only "
            "(object arrays would need pickle, which could run code)"
        )
    if any(n < 0 for n in shape):
        raise ConfigError(f"member {name!r} has shape {shape}")
    expected = math.prod(shape) * dtype.itemsize
    if expected != len(data) - stream.tell():
        raise ConfigError(
            f"member {name!r} has shape {shape} ({expected} bytes of data) "
            f"but {len(data) - stream.tell()} bytes follow its header"
        )
    stream.seek(0)
    return np.asarray(np.lib.format.read_array(stream, allow_pickle=False))  # type: ignore[no-untyped-call]


def _read_meta(path: Path, raw: np.ndarray | None, what: str) -> dict[str, Any]:
    if raw is None:
        raise ConfigError(f"{path}: not a wigwag {what}: no metadata (member 'meta')")
    if raw.dtype != np.uint8 or raw.ndim != 1:
        raise ConfigError(f"{path}: the metadata is a {raw.dtype} array of shape {raw.shape}, not JSON bytes")
    if raw.size > MAX_META_BYTES:
        raise ConfigError(f"{path}: {raw.size} bytes of metadata, more than {MAX_META_BYTES}")
    try:
        meta = json.loads(raw.tobytes().decode("utf-8"))
    except (ValueError, RecursionError) as err:  # UnicodeDecodeError is a ValueError
        raise ConfigError(f"{path}: the metadata is not UTF-8 JSON: {type(err).__name__}: {err}") from err
    if not isinstance(meta, dict):
        raise ConfigError(f"{path}: the metadata is a JSON {type(meta).__name__}, not an object")
    if not isinstance(meta.get("format"), str):
        raise ConfigError(f"{path}: no format tag in the model metadata")
    return meta


def open_model_file(path: str | Path, *, format: str, what: str) -> tuple[dict[str, Any], ModelArrays]:
    """The metadata and checked arrays of a file that must be of ``format`` (a ``what``,
    as errors name it); ConfigError naming the file for any other file."""
    meta, raw = read_model_file(path, what=what)
    if meta["format"] != format:
        raise ConfigError(f"{path}: not a wigwag {what} (format {meta['format']!r})")
    return meta, ModelArrays(path, raw)


class ModelKind(str, enum.Enum):
    """What a recognizer model file is, as a short identifier (its display text is the
    format's :attr:`ModelFormat.display`). Dispatch on this, never on the display text."""

    STATIC_HAND = "static_hand"
    ARM_POSE = "arm_pose"
    FRAME_SPOTTER = "frame_spotter"
    SEQUENCE = "sequence"


@dataclass(frozen=True)
class ModelFormat:
    """What a recognizer model file of one format tag is, and how to load it.

    ``kind`` is what it is (:class:`ModelKind`), ``display`` what ``wigwag check`` calls it
    ("arm pose model", "sequence model", ...); ``flag`` is the recognizer field of the
    pipeline spec that runs it (``hands`` for ``--hands``; a sequence model is also a
    ``--labeller``); ``runs_alone`` says whether a run takes it with nothing else
    (``--hands`` and ``--gestures`` do; ``--dynamic`` needs ``--hands``), so that ``check``
    builds that run; ``spots_frames`` that it names frames itself (a frame spotter), so it
    takes no labeller.
    ``loader`` is a lazy ``"module:callable"`` taking the path (imported by :meth:`load`,
    so listing formats imports no recognizer).
    """

    kind: ModelKind
    loader: str
    display: str
    flag: str
    runs_alone: bool = False
    spots_frames: bool = False

    def load(self, path: str | Path) -> Any:
        """The model in ``path``; ConfigError naming the file when it is damaged."""
        return load_target(self.loader)(path)


_SEQUENCE = ModelFormat(
    ModelKind.SEQUENCE, "wigwag.recognizers.sequence:load_sequence_model", "sequence model", "dynamic"
)

#: Recognizer model files by the format tag in their metadata (each class's ``FORMAT`` or
#: ``format``; tests check the two agree). A new kind of model file is one entry here.
MODEL_FORMATS: Registry[ModelFormat] = Registry("model format")
MODEL_FORMATS.register(
    "wigwag.static_hand/1",
    ModelFormat(
        ModelKind.STATIC_HAND,
        "wigwag.recognizers.static_hand:StaticHandClassifier.load",
        "static hand model",
        "hands",
        runs_alone=True,
    ),
)
MODEL_FORMATS.register(
    "wigwag.oriented_hand/1",
    # A static hand model to everything that runs one (``--hands``, check, list).
    ModelFormat(
        ModelKind.STATIC_HAND,
        "wigwag.recognizers.oriented_hand:OrientedHandClassifier.load",
        "static hand model",
        "hands",
        runs_alone=True,
    ),
)
MODEL_FORMATS.register(
    "wigwag.arm_pose/1",
    ModelFormat(
        ModelKind.ARM_POSE,
        "wigwag.recognizers.arm_classifier:ArmPoseClassifier.load",
        "arm pose model",
        "gestures",
        runs_alone=True,
    ),
)
MODEL_FORMATS.register(
    "wigwag.frame_spotter/1",
    ModelFormat(
        ModelKind.FRAME_SPOTTER,
        "wigwag.recognizers.spotting.frames:FrameSpotter.load",
        "frame spotter",
        "dynamic",
        spots_frames=True,
    ),
)
for _tag in ("hmm", "fused_hmm", "dtw", "mlp", "lstm", "minirocket", "ensemble"):
    MODEL_FORMATS.register(f"wigwag.sequence.{_tag}/1", _SEQUENCE)

#: The format a model file of no known format is taken for: it fails as ``--hands`` would load it.
FALLBACK_FORMAT = MODEL_FORMATS.get("wigwag.static_hand/1")


def model_format(path: str | Path) -> str | None:
    """The format tag of the model file ``path``; None when it is no readable model file.

    A path that exists but is no regular file, or is larger than any model, is a
    ConfigError naming it: no reader could take it for anything else either."""
    if Path(path).exists():
        check_user_file(path, what="model", max_bytes=MAX_TOTAL_BYTES, error=MalformedConfigError)
    try:
        meta, _ = read_model_file(path)
    except ConfigError:
        return None
    tag: str = meta["format"]
    return tag


# -- checks on what a model file holds ------------------------------------------------------


def require_bool(value: object, what: str) -> bool:
    """``value`` if it is a bool, else ConfigError naming ``what``."""
    if not isinstance(value, bool):
        raise ConfigError(f"{what} must be true or false, got {value!r}")
    return value


def require_int(value: object, what: str, *, low: int, high: int) -> int:
    """``value`` if it is an int (not a bool) in [low, high], else ConfigError naming ``what``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or not low <= value <= high:
        raise ConfigError(f"{what} must be a whole number in [{low}, {high}], got {_short(value)}")
    return int(value)


def require_number(value: object, what: str, *, low: float = -math.inf, high: float = math.inf) -> float:
    """``value`` as a float if it is a finite number in [low, high], else ConfigError."""
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float | np.integer | np.floating)
        or not math.isfinite(value)
        or not low <= value <= high
    ):
        raise ConfigError(f"{what} must be a finite number in [{low}, {high}], got {_short(value)}")
    return float(value)


def require_names(value: object, what: str, *, min_count: int = 0, unique: bool = False) -> list[str]:
    """``value`` if it is a list or tuple of strings (at least ``min_count``, distinct when
    ``unique``), else ConfigError naming ``what``."""
    if not isinstance(value, list | tuple) or not all(isinstance(v, str) for v in value):
        raise ConfigError(f"{what} must be a list of names, got {_short(value)}")
    if len(value) < min_count:
        raise ConfigError(f"{what} must hold at least {min_count} names, got {len(value)}")
    if unique and len(set(value)) != len(value):
        raise ConfigError(f"{what} must not repeat a name")
    return list(value)


def require_seed(value: object, what: str) -> int | None:
    """A random seed as scikit-learn takes one: None or a whole number in [0, 2**32 - 1]."""
    return None if value is None else require_int(value, what, low=0, high=2**32 - 1)


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


class ModelArrays:
    """The arrays of one model file, each taken by name with its shape and dtype checked.

    Errors are ConfigErrors naming the file. :meth:`under` gives a view of the arrays whose
    names start with a prefix (one ensemble member's, one feature group's); :meth:`finish`
    refuses arrays nobody took, since a file with arrays its format does not have is not
    the model it claims to be.
    """

    def __init__(self, source: str | Path, arrays: dict[str, np.ndarray], *, prefix: str = "") -> None:
        self.source = str(source)
        self._arrays = arrays
        self._prefix = prefix
        self._taken: set[str] = set()

    def under(self, prefix: str) -> ModelArrays:
        """The arrays named ``prefix + name``, by ``name``; what it takes counts here too."""
        view = ModelArrays(self.source, self._arrays, prefix=self._prefix + prefix)
        view._taken = self._taken
        return view

    def error(self, message: str) -> ConfigError:
        """A ConfigError naming the file."""
        return ConfigError(f"{self.source}: {message}")

    def __contains__(self, name: str) -> bool:
        return self._prefix + name in self._arrays

    def names(self) -> list[str]:
        """The names under this view's prefix, without it."""
        return [n.removeprefix(self._prefix) for n in self._arrays if n.startswith(self._prefix)]

    def _take(self, name: str, shape: tuple[int | None, ...], kinds: str, kind_name: str) -> np.ndarray:
        full = self._prefix + name
        if full not in self._arrays:
            raise self.error(f"array {full!r} is missing")
        array = self._arrays[full]
        self._taken.add(full)
        if array.dtype.kind not in kinds:
            raise self.error(f"array {full!r} holds {array.dtype} values; expected {kind_name}")
        fits = array.ndim == len(shape) and all(
            want is None or want == got for want, got in zip(shape, array.shape, strict=False)
        )
        if not fits:
            wanted = (
                "("
                + ", ".join("any" if s is None else str(s) for s in shape)
                + ("," if len(shape) == 1 else "")
                + ")"
            )
            raise self.error(f"array {full!r} has shape {array.shape}; expected {wanted}")
        return array

    def floats(self, name: str, shape: tuple[int | None, ...], *, positive: bool = False) -> np.ndarray:
        """Array ``name`` as float64: a float array of ``shape`` (None: any size) whose values
        are finite and at most :data:`MAX_MAGNITUDE` in size (and, with ``positive``, at
        least :data:`MIN_POSITIVE`: scales and variances that are divided by)."""
        array = self._take(name, shape, "f", "floats").astype(np.float64)
        if not np.isfinite(array).all():
            raise self.error(f"array {self._prefix + name!r} holds NaN or infinite values")
        if array.size and np.abs(array).max() > MAX_MAGNITUDE:
            raise self.error(
                f"array {self._prefix + name!r} holds {np.abs(array).max():.3g}; no weight, scale or "
                f"template of a trained model is beyond {MAX_MAGNITUDE:.0g}"
            )
        if positive and not (array >= MIN_POSITIVE).all():
            raise self.error(
                f"array {self._prefix + name!r} holds values under {MIN_POSITIVE:.0g} "
                "where only positive ones make sense"
            )
        return array

    def ints(self, name: str, shape: tuple[int | None, ...], *, low: int, high: int) -> np.ndarray:
        """Array ``name`` as int64: an integer array of ``shape`` with values in [low, high]."""
        array = self._take(name, shape, "iu", "integers")
        if array.size and (array.min() < low or array.max() > high):
            raise self.error(
                f"array {self._prefix + name!r} holds values in [{array.min()}, {array.max()}]; "
                f"expected [{low}, {high}]"
            )
        return array.astype(np.int64)

    def stochastic(self, name: str, shape: tuple[int | None, ...]) -> np.ndarray:
        """A float array of probabilities whose last axis sums to 1 (as hmmlearn requires)."""
        array = self.floats(name, shape)
        if (array < 0).any() or not np.allclose(array.sum(axis=-1), 1.0):
            raise self.error(
                f"array {self._prefix + name!r} is not a probability distribution (rows must sum to 1)"
            )
        return array

    def mlp(
        self, *, inputs: int, hidden: tuple[int, ...], outputs: int, members: int
    ) -> tuple[list[list[np.ndarray]], list[list[np.ndarray]]]:
        """The weights of ``members`` scikit-learn MLPs saved as ``coef_{m}_{i}`` and
        ``intercept_{m}_{i}``: layer i maps sizes[i] to sizes[i + 1], sizes being
        ``inputs``, ``hidden`` and ``outputs``, and no other layer or member is present."""
        sizes = (inputs, *hidden, outputs)
        layers = len(sizes) - 1
        expected = {
            f"{kind}_{m}_{i}" for kind in ("coef", "intercept") for m in range(members) for i in range(layers)
        }
        present = {n for n in self.names() if re.fullmatch(r"(coef|intercept)_\d+_\d+", n)}
        extra = sorted(present - expected)
        if extra:
            raise self.error(
                f"arrays {', '.join(extra[:4])} do not belong to {members} network(s) of {layers} layers"
            )
        coefs = [
            [self.floats(f"coef_{m}_{i}", (sizes[i], sizes[i + 1])) for i in range(layers)]
            for m in range(members)
        ]
        intercepts = [
            [self.floats(f"intercept_{m}_{i}", (sizes[i + 1],)) for i in range(layers)]
            for m in range(members)
        ]
        return coefs, intercepts

    def finish(self) -> None:
        """Refuse arrays no check took."""
        left = sorted(set(self._arrays) - self._taken)
        if left:
            shown = ", ".join(repr(n) for n in left[:4]) + (" ..." if len(left) > 4 else "")
            raise self.error(f"unexpected arrays {shown}: not part of this kind of model")
