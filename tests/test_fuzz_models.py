"""Damaged model files: every kind either loads and then predicts, or is refused with an
error naming the file; never a traceback, never code run from the file.

Each kind of model is trained small in a temporary folder (on real data when
``../shared/data`` is there, else on synthetic hands and sequences), saved, and then
damaged two ways: bytes (bit flips, truncation, junk) and structure (an ``.npz`` rebuilt
with a member dropped, renamed or added, an array reshaped, retyped or given NaN, the
metadata JSON edited). Every copy is loaded and, when it loads, asked for one prediction.
"""

from __future__ import annotations

import importlib.util
import io
import json
import pickle
import random
import time
import warnings
import zipfile
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from tests.fuzzing import FUZZ_CASES, Case, byte_mutations, fuzz_file, fuzz_special_files, yaml_mutations
from tests.recognizers.sequence.test_recognizers import synthetic
from tests.recognizers.test_static_hand import _hands
from wigwag.errors import ConfigError, WigwagError
from wigwag.learn.datasets import read_takahashi_csv
from wigwag.learn.sequences import read_point_history_csv
from wigwag.modelfile import MAX_MEMBER_BYTES, MAX_TOTAL_BYTES, ModelArrays, read_model_file
from wigwag.recognizers.dynamic_hands import DynamicHandRecognizer
from wigwag.recognizers.sequence import (
    HistoryLSTM,
    HMMSequenceClassifier,
    SequenceClassifier,
    create_sequence_recognizer,
    load_sequence_model,
)
from wigwag.recognizers.spotting.detector import GestureSpotter
from wigwag.recognizers.spotting.frames import FrameSpotter
from wigwag.recognizers.static_hand import StaticHandClassifier
from wigwag.skeletons import MP_HAND21
from wigwag.types import NOTHING, Skeleton

HAS_TORCH = importlib.util.find_spec("torch") is not None
KAZUHITO = SHARED_DATA / "hand_landmarks" / "kazuhito"

# -- tiny models of every kind -----------------------------------------------------------


def _hand_data() -> tuple[np.ndarray, np.ndarray]:
    """About 40 hands per class: Kazuhito00's real ones when present, else made-up shapes."""
    path = KAZUHITO / "keypoint.csv"
    if not path.exists():
        return _hands(120, np.random.default_rng(0))
    data = read_takahashi_csv(path)
    rows = np.concatenate([np.flatnonzero(data.labels == name)[:40] for name in np.unique(data.labels)])
    return data.points[rows], data.labels[rows]


def _sequence_data() -> tuple[np.ndarray, list[str], list[int]]:
    """A dozen 2-channel sequences per class: Kazuhito00's real fingertip paths when present."""
    path = KAZUHITO / "point_history.csv"
    if not path.exists():
        return synthetic(6, seed=0)
    data = read_point_history_csv(path)
    starts = np.concatenate([[0], np.cumsum(data.lengths)[:-1]])
    picked = np.concatenate([np.flatnonzero(data.labels == name)[:12] for name in np.unique(data.labels)])
    X = np.vstack([data.X[starts[i] : starts[i] + data.lengths[i]] for i in picked])
    return X, data.labels[picked].tolist(), data.lengths[picked].tolist()


_HMM = {"n_iter": 3, "n_states": 3, "n_symbols": 4, "resample_to": 16}
_SEQUENCE_OPTIONS: dict[str, tuple[str, dict[str, Any]]] = {
    "hmm_discrete": ("hmm", _HMM),
    "hmm_gaussian_diag": ("hmm", {**_HMM, "emission": "gaussian"}),
    "hmm_gaussian_full": ("hmm", {**_HMM, "emission": "gaussian", "covariance_type": "full"}),
    "fused_hmm": ("fused_hmm", {**_HMM, "feature_sets": [[0], [1]]}),
    "dtw": ("dtw", {"normalize": "channels", "window": 4}),
    "dtw_k3": ("dtw", {"k": 3}),
    "history_mlp": ("mlp", {"hidden": [8], "max_iter": 60, "frames": 8, "n_models": 2}),
    "lstm": ("lstm", {"hidden": 4, "epochs": 5, "frames": 8}),
}


@dataclass(frozen=True)
class Kind:
    """A saved model and how to use it: ``use(path)`` loads it and predicts once."""

    path: Path
    use: Callable[[Path], object]


def _check_answers(names: np.ndarray, scores: np.ndarray, classes: np.ndarray) -> None:
    assert set(names.tolist()) <= {*classes.tolist(), NOTHING}, names
    assert np.isfinite(scores).all() and (scores >= 0).all(), scores


@pytest.fixture(scope="module")
def kinds(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Kind]:
    folder = tmp_path_factory.mktemp("models")
    points, labels = _hand_data()
    X, y, lengths = _sequence_data()
    query = (X[: sum(lengths[:2])], lengths[:2])

    def use_static(path: Path) -> None:
        model = StaticHandClassifier.load(path)
        _check_answers(*model.decision(points[:4]), model.classes_)

    def use_sequence(path: Path) -> None:
        model = load_sequence_model(path)
        _check_answers(*model.decision(*query), model.classes_)

    found: dict[str, Kind] = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scikit-learn's convergence warnings, at 60 iterations
        mlp = StaticHandClassifier(hidden=(16,), n_models=2, max_iter=60, early_stopping=False)
        found["static_mlp"] = Kind(mlp.fit(points, labels).save(folder / "static_mlp"), use_static)
        knn = StaticHandClassifier(recognizer="knn")
        found["static_knn"] = Kind(knn.fit(points, labels).save(folder / "static_knn"), use_static)
        for kind, (name, options) in _SEQUENCE_OPTIONS.items():
            if name == "lstm" and not HAS_TORCH:
                continue
            model = create_sequence_recognizer(name, **options).fit(X, y, lengths)
            found[kind] = Kind(model.save(folder / kind), use_sequence)
    static, labeller = found["static_mlp"].path, found["dtw"].path
    tips = [_hand_at(0.3 + 0.02 * i, 0.5) for i in range(24)]

    def use_dynamic(detector: Path) -> None:
        # The detector is the damaged file; the static model and the labeller are whole.
        recognizer = DynamicHandRecognizer.from_specs(static, detector, labeller, describe=False)
        for i, hand in enumerate(tips):
            recognizer.recognize([hand], hand, i / 30.0)

    found["dynamic_hands"] = Kind(found["history_mlp"].path, use_dynamic)

    path = np.cumsum(np.random.default_rng(0).normal(0.0, 0.01, (60, 2)), axis=0)
    path_labels = ["none"] * 30 + ["circle"] * 30

    def use_frame_spotter(file: Path) -> None:
        spotter = FrameSpotter.load(file)
        for detection in spotter.spot(path[:, : spotter.n_features_in_]):
            assert detection.name in spotter.classes_

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        spotter = FrameSpotter(features="path", half_width=4, hidden=(8,), max_iter=20).fit(
            [path], [path_labels]
        )
    found["frame_spotter"] = Kind(spotter.save(folder / "frame_spotter"), use_frame_spotter)
    return found


def _hand_at(x: float, y: float) -> Skeleton:
    points = np.zeros((21, 3))
    points[:, 0], points[:, 1] = x, y + np.linspace(0.2, 0.0, 21)
    return Skeleton(MP_HAND21, points, np.ones(21), handedness="right", image_size=(640, 480))


KINDS = ["static_mlp", "static_knn", *_SEQUENCE_OPTIONS, "dynamic_hands", "frame_spotter"]

# -- structural damage: an .npz rebuilt with one thing changed ---------------------------


def _unpack(data: bytes) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    with np.load(io.BytesIO(data), allow_pickle=False) as npz:
        arrays = {name: npz[name] for name in npz.files}
    return arrays, json.loads(arrays.pop("meta").tobytes())


def _pack(arrays: dict[str, np.ndarray], meta: dict[str, Any] | bytes | np.ndarray) -> bytes:
    if isinstance(meta, dict):
        meta = json.dumps(meta).encode()
    if isinstance(meta, bytes):
        meta = np.frombuffer(meta, dtype=np.uint8)
    out = io.BytesIO()
    np.savez_compressed(out, **arrays, meta=meta)  # object arrays are pickled, as an attacker's would be
    return out.getvalue()


def _reshaped(a: np.ndarray, rng: random.Random) -> tuple[str, np.ndarray]:
    options: list[tuple[str, Callable[[], np.ndarray]]] = [
        ("with a new axis", lambda: a[None]),
        ("flattened", lambda: a.ravel()),
        ("emptied", lambda: a[:0] if a.ndim else a.reshape(1)[:0]),
        ("a row longer", lambda: np.concatenate([a, a[:1]]) if a.ndim and len(a) else a.reshape(1, -1)),
    ]
    if a.ndim and len(a) > 1:
        options.append(("a row shorter", lambda: a[:-1]))
    if a.ndim >= 2:
        options += [("transposed", lambda: np.swapaxes(a, 0, 1)), ("a column shorter", lambda: a[..., :-1])]
    if a.size:
        options.append(("made a scalar", lambda: np.asarray(a.flat[0])))
    name, make = rng.choice(options)
    return name, make()


_DTYPES = ("float32", "float16", "int64", "int8", "uint8", "bool", "complex128", "<U8", "object")
_VALUES = (np.nan, np.inf, -np.inf, 1e300, -1e300, 0.0, -1.0, 1e-320, 2.0**62, -(2.0**62))
_INTS = (-1, 0, 1, 10**6, 2**62, -(2**62))
_JSON_VALUES: tuple[Any, ...] = (
    None,
    True,
    False,
    -1,
    0,
    1,
    10**9,
    10**30,
    1.5,
    -1e308,
    "x",
    "",
    [],
    {},
    [[1]],
    ["a", "a"],
)


def _meta_paths(value: Any, path: tuple[Any, ...] = ()) -> Iterator[tuple[Any, ...]]:
    """Every place in the metadata a value sits, nested ones included."""
    if path:
        yield path
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _meta_paths(item, (*path, key))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from _meta_paths(item, (*path, i))


def _edit_meta(meta: dict[str, Any], path: tuple[Any, ...], value: Any, *, delete: bool) -> dict[str, Any]:
    edited = json.loads(json.dumps(meta))
    holder = edited
    for key in path[:-1]:
        holder = holder[key]
    if delete:
        del holder[path[-1]]
    else:
        holder[path[-1]] = value
    return edited


def npz_mutations(data: bytes, *, seed: int, count: int = FUZZ_CASES) -> Iterator[Case]:
    """``count`` copies of a valid model file, each rebuilt with one structural change."""
    arrays, meta = _unpack(data)
    names = sorted(arrays)
    meta_bytes = json.dumps(meta, indent=1).encode()
    json_cases = iter(list(yaml_mutations(meta_bytes, seed=seed, count=count, json=True)))
    rng = random.Random(seed)
    for index in range(count):
        what = rng.randrange(8)
        name = rng.choice(names)
        a = arrays[name]
        changed = dict(arrays)
        if what == 0:
            del changed[name]
            yield Case(f"#{index}: {name} dropped", _pack(changed, meta))
        elif what == 1:
            changed[
                rng.choice([f"{name}x", "coef_9_0", "c99.startprob", "state.extra", "m7.vq.codebook"])
            ] = a
            yield Case(f"#{index}: {name} copied under another name", _pack(changed, meta))
        elif what == 2:
            how, changed[name] = _reshaped(a, rng)
            yield Case(f"#{index}: {name} {how}", _pack(changed, meta))
        elif what == 3:
            dtype = rng.choice(_DTYPES)
            changed[name] = a.astype(dtype)
            yield Case(f"#{index}: {name} as {dtype}", _pack(changed, meta))
        elif what == 4 and a.size:
            floats = a.dtype.kind == "f"
            value = rng.choice(_VALUES if floats else _INTS)
            edited = a.astype(np.float64 if floats else np.int64)
            edited.flat[rng.randrange(a.size)] = value
            with np.errstate(over="ignore"):  # 1e300 in a float32 array is inf
                changed[name] = edited.astype(a.dtype) if floats else edited
            yield Case(f"#{index}: one value of {name} set to {value}", _pack(changed, meta))
        elif what == 5:
            path = rng.choice(list(_meta_paths(meta)))
            delete = rng.random() < 0.2
            value = rng.choice(_JSON_VALUES)
            shown = "deleted" if delete else f"→ {value!r}"
            yield Case(
                f"#{index}: meta {'.'.join(map(str, path))} {shown}",
                _pack(arrays, _edit_meta(meta, path, value, delete=delete)),
            )
        elif what == 6:
            case = next(json_cases)
            yield Case(f"#{index}: meta JSON {case.name}", _pack(arrays, case.data))
        else:
            wrong = rng.choice(
                [
                    np.frombuffer(meta_bytes, np.uint8).astype(np.int32),
                    np.frombuffer(meta_bytes, np.uint8)[None],
                    np.array([], np.uint8),
                ]
            )
            yield Case(
                f"#{index}: meta as a {wrong.dtype} array of shape {wrong.shape}", _pack(arrays, wrong)
            )


# -- the fuzz tests ----------------------------------------------------------------------


def _fuzz(kind: Kind, cases: Iterator[Case], folder: Path) -> Counter[str]:
    return fuzz_file(cases, kind.use, folder=folder, name=kind.path.name)


@pytest.mark.realdata
@pytest.mark.parametrize("name", KINDS)
def test_byte_damaged_model_files_load_and_predict_or_are_refused_naming_the_file(
    name: str, kinds: dict[str, Kind], tmp_path: Path
) -> None:
    if name not in kinds:
        pytest.skip("the LSTM needs torch")
    kind = kinds[name]
    kind.use(kind.path)  # the undamaged file works
    outcomes = _fuzz(kind, byte_mutations(kind.path.read_bytes(), seed=len(name)), tmp_path)
    assert sum(outcomes.values()) == FUZZ_CASES
    assert outcomes["refused"] > FUZZ_CASES // 2, outcomes


@pytest.mark.realdata
@pytest.mark.parametrize("name", KINDS)
def test_structurally_damaged_model_files_load_and_predict_or_are_refused_naming_the_file(
    name: str, kinds: dict[str, Kind], tmp_path: Path
) -> None:
    if name not in kinds:
        pytest.skip("the LSTM needs torch")
    kind = kinds[name]
    outcomes = _fuzz(kind, npz_mutations(kind.path.read_bytes(), seed=len(name)), tmp_path)
    assert sum(outcomes.values()) == FUZZ_CASES
    assert outcomes["refused"] > FUZZ_CASES // 2, outcomes


@pytest.mark.realdata
@pytest.mark.parametrize("name", KINDS)
def test_a_fifo_a_device_or_an_oversized_file_as_a_model_is_refused_unread(
    name: str, kinds: dict[str, Kind], tmp_path: Path
) -> None:
    if name not in kinds:
        pytest.skip("the LSTM needs torch")
    kind = kinds[name]
    outcomes = fuzz_special_files(kind.use, folder=tmp_path, name=kind.path.name, limit=MAX_TOTAL_BYTES)
    assert outcomes["refused"] == 3


# -- one sentence per defect the fuzzing found --------------------------------------------


def _damaged(
    kinds: dict[str, Kind],
    name: str,
    tmp_path: Path,
    edit: Callable[[dict[str, np.ndarray], dict[str, Any]], None],
) -> Path:
    arrays, meta = _unpack(kinds[name].path.read_bytes())
    edit(arrays, meta)
    path = tmp_path / f"damaged_{name}.npz"
    path.write_bytes(_pack(arrays, meta))
    return path


@pytest.mark.realdata
def test_a_truncated_model_file_is_a_config_error_naming_the_file(
    kinds: dict[str, Kind], tmp_path: Path
) -> None:
    path = tmp_path / "cut.npz"
    path.write_bytes(kinds["static_mlp"].path.read_bytes()[:-100])
    with pytest.raises(ConfigError, match=r"cut\.npz"):
        StaticHandClassifier.load(path)
    with pytest.raises(ConfigError, match=r"cut\.npz"):
        load_sequence_model(path)


@pytest.mark.realdata
def test_a_bit_flip_inside_a_compressed_array_is_a_config_error_naming_the_file(
    kinds: dict[str, Kind], tmp_path: Path
) -> None:
    data = bytearray(kinds["hmm_discrete"].path.read_bytes())
    data[len(data) // 3] ^= 0x10  # inside a deflated member: a zlib error or a CRC mismatch
    path = tmp_path / "flipped.npz"
    path.write_bytes(bytes(data))
    with pytest.raises(ConfigError, match=r"flipped\.npz"):
        load_sequence_model(path)


@pytest.mark.realdata
def test_missing_metadata_fields_are_a_config_error_not_a_key_error(
    kinds: dict[str, Kind], tmp_path: Path
) -> None:
    for name, key in (("static_knn", "classes"), ("static_mlp", "options"), ("dtw", "n_features_in")):
        path = _damaged(kinds, name, tmp_path, lambda arrays, meta, key=key: meta.pop(key))
        with pytest.raises(ConfigError, match=path.name):
            kinds[name].use(path)


@pytest.mark.realdata
def test_weights_that_do_not_chain_are_refused_at_load_not_at_the_first_prediction(
    kinds: dict[str, Kind], tmp_path: Path
) -> None:
    def shorter_layer(arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        arrays["coef_0_1"] = arrays["coef_0_1"][:-1]

    for name, load in (("static_mlp", StaticHandClassifier.load), ("history_mlp", load_sequence_model)):
        path = _damaged(kinds, name, tmp_path, shorter_layer)
        with pytest.raises(ConfigError, match=rf"{path.name}.*coef_0_1.*shape"):
            load(path)


@pytest.mark.realdata
def test_a_class_list_that_does_not_match_the_outputs_is_refused_at_load(
    kinds: dict[str, Kind], tmp_path: Path
) -> None:
    def one_class_more(arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        meta["classes"] = [*meta["classes"], "extra"]

    for name in ("static_mlp", "history_mlp", "hmm_discrete", "dtw"):
        path = _damaged(kinds, name, tmp_path, one_class_more)
        with pytest.raises(ConfigError, match=path.name):
            kinds[name].use(path)


@pytest.mark.realdata
def test_scaler_and_template_sizes_must_match_the_features(kinds: dict[str, Kind], tmp_path: Path) -> None:
    widened = {
        "static_knn": "mean",
        "history_mlp": "scale",
        "dtw": "X",
        "hmm_discrete": "vq.codebook",
        "hmm_gaussian_diag": "c0.means",
    }
    for name, key in widened.items():

        def wider(arrays: dict[str, np.ndarray], meta: dict[str, Any], key: str = key) -> None:
            arrays[key] = np.concatenate([arrays[key], arrays[key][..., :1]], axis=-1)

        path = _damaged(kinds, name, tmp_path, wider)
        with pytest.raises(ConfigError, match=rf"{path.name}.*{key}.*shape"):
            kinds[name].use(path)


@pytest.mark.realdata
def test_hmm_matrices_must_be_square_and_stochastic(kinds: dict[str, Kind], tmp_path: Path) -> None:
    edits: dict[str, Callable[[dict[str, np.ndarray], dict[str, Any]], None]] = {  # by what breaks
        "square": lambda arrays, meta: arrays.update({"c0.transmat": arrays["c0.transmat"][:, :-1]}),
        "stochastic": lambda arrays, meta: arrays.update({"c1.transmat": arrays["c1.transmat"] * 2}),
        "positive": lambda arrays, meta: arrays.update({"c0.startprob": -arrays["c0.startprob"]}),
    }
    for edit in edits.values():
        path = _damaged(kinds, "hmm_discrete", tmp_path, edit)
        with pytest.raises(ConfigError, match=path.name):
            kinds["hmm_discrete"].use(path)
    full = _damaged(
        kinds,
        "hmm_gaussian_full",
        tmp_path,
        lambda arrays, meta: arrays.update({"c0.covars": -arrays["c0.covars"]}),
    )
    with pytest.raises(ConfigError, match=rf"{full.name}.*positive-definite"):
        load_sequence_model(full)


@pytest.mark.realdata
def test_dtw_templates_must_be_consistent(kinds: dict[str, Kind], tmp_path: Path) -> None:
    edits: list[Callable[[dict[str, np.ndarray], dict[str, Any]], None]] = [
        lambda arrays, meta: arrays.update({"lengths": arrays["lengths"] + 1}),  # they no longer sum to X
        lambda arrays, meta: arrays.update(
            {"labels": np.zeros_like(arrays["labels"])}
        ),  # classes without templates
        lambda arrays, meta: arrays.update({"labels": arrays["labels"] + 10}),  # labels beyond the classes
        lambda arrays, meta: arrays.update({"scale": np.array(0.0)}),
    ]
    for edit in edits:
        path = _damaged(kinds, "dtw", tmp_path, edit)
        with pytest.raises(ConfigError, match=path.name):
            kinds["dtw"].use(path)


@pytest.mark.realdata
def test_nan_weights_and_absurd_option_values_are_refused(kinds: dict[str, Kind], tmp_path: Path) -> None:
    def nan_weight(arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        arrays["coef_1_0"] = np.full_like(arrays["coef_1_0"], np.nan)

    path = _damaged(kinds, "static_mlp", tmp_path, nan_weight)
    with pytest.raises(ConfigError, match=rf"{path.name}.*NaN"):
        StaticHandClassifier.load(path)
    # Without the bound, one prediction would resample every sequence to 10^9 frames.
    huge = _damaged(
        kinds, "hmm_discrete", tmp_path, lambda arrays, meta: meta["options"].update(resample_to=10**9)
    )
    with pytest.raises(ConfigError, match=rf"{huge.name}.*resample_to"):
        load_sequence_model(huge)
    many = _damaged(kinds, "history_mlp", tmp_path, lambda arrays, meta: meta.update(n_features_in=10**12))
    with pytest.raises(ConfigError, match=rf"{many.name}.*n_features_in"):
        load_sequence_model(many)


class _RunsCode:
    """Unpickling this touches a file: proof that a loader unpickled it."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[Callable[..., object], tuple[Any, ...]]:
        return (Path.touch, (self.marker,))


@pytest.mark.realdata
def test_a_model_file_holding_pickled_objects_is_refused_and_runs_no_code(
    kinds: dict[str, Kind], tmp_path: Path
) -> None:
    marker = tmp_path / "code_ran"
    payload = np.array([_RunsCode(marker)], dtype=object)
    assert pickle.loads(pickle.dumps(payload)) is not None and marker.exists()  # the payload works
    marker.unlink()
    for where in ("mean", "meta"):
        arrays, meta = _unpack(kinds["static_knn"].path.read_bytes())
        path = tmp_path / f"evil_{where}.npz"
        if where == "meta":
            path.write_bytes(_pack(arrays, payload))
        else:
            path.write_bytes(_pack({**arrays, where: payload}, meta))
        with pytest.raises(ConfigError, match=path.name):
            StaticHandClassifier.load(path)
        assert not marker.exists()


@pytest.mark.slow
def test_a_zip_bomb_member_is_refused_before_it_is_inflated(tmp_path: Path) -> None:
    path = tmp_path / "bomb.npz"
    size = MAX_MEMBER_BYTES + 2**20
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "|u1", "fortran_order": False, "shape": (size,)})
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as archive:
        archive.writestr("meta.npy", _pack_meta({"format": "wigwag.static_hand/1"}))
        with archive.open("weights.npy", "w", force_zip64=True) as member:
            member.write(header.getvalue())
            zeros = bytes(2**22)
            for _ in range(size // len(zeros) + 1):
                member.write(zeros)
    assert path.stat().st_size < 2**21  # a megabyte on disk, a quarter gigabyte inflated
    started = time.perf_counter()
    with pytest.raises(ConfigError, match=r"bomb\.npz.*zip bomb"):
        read_model_file(path)
    assert time.perf_counter() - started < 0.5


def _pack_meta(meta: dict[str, Any]) -> bytes:
    out = io.BytesIO()
    np.save(out, np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8))
    return out.getvalue()


@pytest.mark.realdata
def test_a_float32_copy_of_a_model_still_loads_and_predicts_the_same(
    kinds: dict[str, Kind], tmp_path: Path
) -> None:
    # Not every change is damage: narrower floats are still a model.
    def narrower(arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        for key, value in arrays.items():
            if value.dtype == np.float64:
                arrays[key] = value.astype(np.float32)

    path = _damaged(kinds, "static_mlp", tmp_path, narrower)
    points, _ = _hand_data()
    original, copy = StaticHandClassifier.load(kinds["static_mlp"].path), StaticHandClassifier.load(path)
    np.testing.assert_allclose(copy.predict_proba(points), original.predict_proba(points), atol=1e-4)


@pytest.mark.realdata
def test_a_labeller_with_only_still_classes_is_refused_naming_its_file(
    kinds: dict[str, Kind], tmp_path: Path
) -> None:
    X, y, lengths = _sequence_data()
    still = HMMSequenceClassifier(**_HMM).fit(
        X, ["static" if i % 2 else "none" for i in range(len(y))], lengths
    )
    labeller = still.save(tmp_path / "still_labeller")
    with pytest.raises(ConfigError, match=r"still_labeller\.npz.*no dynamic gesture"):
        DynamicHandRecognizer.from_specs(kinds["static_mlp"].path, kinds["history_mlp"].path, labeller)


@pytest.mark.realdata
def test_a_detector_trained_on_other_fingertips_is_refused_naming_its_file(kinds: dict[str, Kind]) -> None:
    with pytest.raises(ConfigError, match=r"history_mlp\.npz.*2 features per frame, but 2 fingertips give 4"):
        DynamicHandRecognizer.from_specs(
            kinds["static_mlp"].path, kinds["history_mlp"].path, fingertips=("index_finger_tip", "thumb_tip")
        )


@pytest.mark.realdata
def test_a_loaded_sequence_model_knows_its_file_for_later_error_messages(kinds: dict[str, Kind]) -> None:
    model: SequenceClassifier = load_sequence_model(kinds["dtw"].path)
    assert model.source_ == str(kinds["dtw"].path)
    assert issubclass(ConfigError, WigwagError)  # what the CLI catches


@pytest.mark.realdata
def test_a_spotter_refuses_a_labeller_that_names_no_dynamic_gesture(
    kinds: dict[str, Kind], tmp_path: Path
) -> None:
    X, y, lengths = _sequence_data()
    still = HMMSequenceClassifier(**_HMM).fit(
        X, ["static" if i % 2 else "none" for i in range(len(y))], lengths
    )
    loaded = load_sequence_model(still.save(tmp_path / "still_detector"))
    with pytest.raises(ConfigError, match=r"still_detector\.npz.*no dynamic gesture"):
        GestureSpotter(loaded)


def _lstm_arrays(d: int, h: int, c: int) -> dict[str, np.ndarray]:
    shapes = {
        "state.lstm.weight_ih_l0": (4 * h, d),
        "state.lstm.weight_hh_l0": (4 * h, h),
        "state.lstm.bias_ih_l0": (4 * h,),
        "state.lstm.bias_hh_l0": (4 * h,),
        "state.head.weight": (c, h),
        "state.head.bias": (c,),
    }
    return {"mean": np.zeros(d), "scale": np.ones(d)} | {
        k: np.zeros(s, np.float32) for k, s in shapes.items()
    }


def test_lstm_state_tensors_are_checked_against_the_network_shape_even_without_torch() -> None:
    def restored(arrays: dict[str, np.ndarray]) -> HistoryLSTM:
        model = object.__new__(HistoryLSTM)  # the constructor needs torch; _restore does not
        model.frames, model.hidden, model.n_features_in_ = 8, 4, 2
        model.classes_ = np.array(["a", "b", "c"], dtype=object)
        store = ModelArrays("lstm.npz", arrays)
        model._restore(store)
        store.finish()
        return model

    whole = _lstm_arrays(2, 4, 3)
    assert set(restored(whole).state_) == {k.removeprefix("state.") for k in whole if k.startswith("state.")}
    for wrong in (_lstm_arrays(3, 4, 3), _lstm_arrays(2, 5, 3), _lstm_arrays(2, 4, 2)):
        with pytest.raises(ConfigError, match=r"lstm\.npz.*shape"):
            restored(wrong)
    with pytest.raises(ConfigError, match=r"lstm\.npz.*unexpected arrays 'state\.extra'"):
        restored(_lstm_arrays(2, 4, 3) | {"state.extra": np.zeros(1)})
