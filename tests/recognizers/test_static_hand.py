"""The trainable static hand classifier: scikit-learn contract, open set, safe model files."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

from wigwag.errors import ConfigError
from wigwag.recognizers.static_hand import StaticHandClassifier
from wigwag.types import NOTHING


def _hands(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Three made-up hand shapes: open (fingers out), fist (tips near the palm), pointer."""
    base = np.zeros((21, 2))
    for finger in range(5):
        angle = np.radians(-60 + 30 * finger)
        for joint in range(4):
            reach = 0.4 + 0.25 * joint
            base[1 + 4 * finger + joint] = (reach * np.sin(angle), -reach * np.cos(angle) - 0.2)
    shapes = {"open": base.copy(), "fist": base.copy(), "pointer": base.copy()}
    for finger in range(5):
        tips = slice(2 + 4 * finger, 5 + 4 * finger)
        shapes["fist"][tips] *= 0.35
        if finger != 1:
            shapes["pointer"][tips] *= 0.35
    names = np.array(list(shapes), dtype=object)
    labels = names[rng.integers(0, 3, n)]
    points = np.stack([shapes[label] for label in labels]) + rng.normal(0, 0.01, (n, 21, 2))
    return points, labels


@pytest.fixture(scope="module")
def data() -> tuple[np.ndarray, np.ndarray]:
    return _hands(600, np.random.default_rng(0))


@pytest.fixture(scope="module")
def model(data: tuple[np.ndarray, np.ndarray]) -> StaticHandClassifier:
    return StaticHandClassifier(n_models=2).fit(*data)


def test_init_only_stores_parameters_and_fit_returns_self(data: tuple[np.ndarray, np.ndarray]) -> None:
    classifier = StaticHandClassifier(hidden=(8,), n_models=1)
    assert not hasattr(classifier, "classes_")
    assert classifier.fit(*data) is classifier
    assert classifier.classes_.tolist() == ["fist", "open", "pointer"]


def test_it_learns_the_shapes_and_scores_them(model: StaticHandClassifier) -> None:
    points, labels = _hands(200, np.random.default_rng(1))
    assert model.score(points, labels) > 0.97
    proba = model.predict_proba(points)
    assert proba.shape == (200, 3)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)


def test_the_forward_pass_matches_scikit_learn(data: tuple[np.ndarray, np.ndarray]) -> None:
    from sklearn.neural_network import MLPClassifier

    points, labels = data
    ours = StaticHandClassifier(n_models=1, noise=0.0).fit(points, labels)
    z = (ours.transform(points) - ours.mean_) / ours.scale_
    theirs = MLPClassifier(hidden_layer_sizes=ours.hidden, alpha=ours.alpha, early_stopping=True,
                           max_iter=ours.max_iter, random_state=0).fit(z, labels)  # fmt: skip
    np.testing.assert_allclose(ours.predict_proba(points), theirs.predict_proba(z), atol=1e-9)


def test_an_unsure_answer_or_a_none_class_is_nothing(data: tuple[np.ndarray, np.ndarray]) -> None:
    points, labels = data
    unsure = StaticHandClassifier(n_models=1, threshold=1.01).fit(points, labels)
    assert set(unsure.predict(points[:20])) == {NOTHING}
    relabelled = np.where(labels == "fist", "none", labels)
    with_none = StaticHandClassifier(n_models=1).fit(points, relabelled)
    fists = points[labels == "fist"]
    assert np.mean(with_none.predict(fists) == NOTHING) > 0.97
    assert with_none.score(fists, ["none"] * len(fists)) > 0.97


def test_missing_landmarks_give_nothing_not_a_guess(model: StaticHandClassifier) -> None:
    points, _ = _hands(3, np.random.default_rng(2))
    points[1, 8] = np.nan
    names, scores = model.decision(points)
    assert names[1] == NOTHING and scores[1] == 0.0
    assert names[0] != NOTHING


def test_undersampling_trims_every_class_to_the_smallest() -> None:
    points, labels = _hands(300, np.random.default_rng(3))
    keep = (labels != "open") | (np.arange(300) % 5 == 0)
    classifier = StaticHandClassifier(recognizer="knn", undersample=True).fit(points[keep], labels[keep])
    counts = np.unique(classifier.template_labels_, return_counts=True)[1]
    assert len(set(counts.tolist())) == 1


@pytest.mark.parametrize("recognizer", ["mlp", "knn"])
def test_a_saved_model_loads_without_pickle_and_predicts_the_same(
    recognizer: str, data: tuple[np.ndarray, np.ndarray], tmp_path: Path
) -> None:
    points, labels = data
    original = StaticHandClassifier(recognizer=recognizer, n_models=2).fit(points, labels)
    path = original.save(tmp_path / "model", trained_on={"rows": len(labels)})
    assert path.suffix == ".npz"
    with zipfile.ZipFile(path) as archive:
        assert all(name.endswith(".npy") for name in archive.namelist())
    with np.load(path, allow_pickle=False) as arrays:  # every array loads without pickle
        assert all(arrays[name].dtype != object for name in arrays.files)
    loaded = StaticHandClassifier.load(path)
    np.testing.assert_array_equal(loaded.predict(points), original.predict(points))
    np.testing.assert_allclose(loaded.predict_proba(points), original.predict_proba(points))
    assert loaded.meta_["trained_on"] == {"rows": len(labels)}


def test_a_file_that_is_not_a_model_is_a_config_error(tmp_path: Path) -> None:
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip file at all")
    with pytest.raises(ConfigError, match=r"junk\.npz"):
        StaticHandClassifier.load(junk)
    other = tmp_path / "other.npz"
    np.savez(other, meta=np.frombuffer(b'{"format": "something else"}', dtype=np.uint8))
    with pytest.raises(ConfigError, match="not a wigwag static hand model"):
        StaticHandClassifier.load(other)


def test_unknown_recognizers_and_single_class_data_are_refused(data: tuple[np.ndarray, np.ndarray]) -> None:
    points, labels = data
    with pytest.raises(ConfigError, match="unknown recognizer"):
        StaticHandClassifier(recognizer="forest").fit(points, labels)
    with pytest.raises(ValueError, match="two classes"):
        StaticHandClassifier().fit(points[:5], ["open"] * 5)


def test_the_novelty_check_answers_nothing_far_from_every_class_and_survives_a_round_trip(
    data: tuple[np.ndarray, np.ndarray], tmp_path: Path
) -> None:
    points, labels = data
    model = StaticHandClassifier(n_models=1, novelty=0.99).fit(points, labels)
    assert model.novelty_ is not None and np.isfinite(model.novelty_.radius).all()
    # Fingers folded back past the wrist: no class is anywhere near.
    strange = points[:5].copy()
    strange[:, 5:] *= -1.5
    assert model.predict(strange).tolist() == [NOTHING] * 5
    plain = StaticHandClassifier(n_models=1).fit(points, labels)
    assert np.array_equal(model.predict(points[:200]), plain.predict(points[:200]))  # its own hands pass
    loaded = StaticHandClassifier.load(model.save(tmp_path / "m.npz"))
    assert loaded.predict(strange).tolist() == [NOTHING] * 5
    assert np.array_equal(loaded.predict(points[:200]), model.predict(points[:200]))


def test_a_model_file_from_before_the_novelty_check_still_loads(
    model: StaticHandClassifier, data: tuple[np.ndarray, np.ndarray], tmp_path: Path
) -> None:
    import json

    path = model.save(tmp_path / "old.npz")
    with np.load(path, allow_pickle=False) as archive:
        arrays = dict(archive)
    meta = json.loads(arrays["meta"].tobytes())
    del meta["options"]["novelty"]  # the options an older wigwag wrote
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez_compressed(path, **arrays)
    old = StaticHandClassifier.load(path)
    assert old.novelty is None and old.novelty_ is None
    assert np.array_equal(old.predict(data[0][:50]), model.predict(data[0][:50]))
