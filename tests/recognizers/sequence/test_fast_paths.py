"""A live window (one sequence) takes a cheaper path through DTW and MiniRocket than a
batch does; it must give the batch path's answer: the same distances and features, bit
for bit, on real NATOPS windows and on awkward synthetic ones."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wigwag.features.rocket import OneSeriesFeatures, fit_minirocket, minirocket_features
from wigwag.features.sequence import resample
from wigwag.learn.sequences import read_sequence_dataset
from wigwag.learn.splits import blocked_split
from wigwag.recognizers.sequence import SequenceClassifier, create_sequence_recognizer


def _natops(shared_data: Path, train_per_class: int, test_per_class: int) -> tuple[list, list, list]:
    """Some NATOPS training sequences (each class's first ones) and held-out ones (real)."""
    path = shared_data / "sequences" / "natops" / "NATOPS_TRAIN.ts"
    if not path.exists():
        pytest.skip(f"{path} not found")
    dataset = read_sequence_dataset(path)
    train, test = blocked_split(dataset.labels)
    sequences, labels = dataset.sequences(), dataset.labels
    chosen_train, chosen_test = [], []
    for name in dict.fromkeys(labels.tolist()):
        chosen_train += [i for i in train if labels[i] == name][:train_per_class]
        chosen_test += [i for i in test if labels[i] == name][:test_per_class]
    return (
        [sequences[i] for i in chosen_train],
        [str(labels[i]) for i in chosen_train],
        [sequences[i] for i in chosen_test],
    )


def _fit(name: str, sequences: list[np.ndarray], labels: list[str], **options: object) -> SequenceClassifier:
    return create_sequence_recognizer(name, **options).fit(
        np.vstack(sequences), labels, [len(s) for s in sequences]
    )


def _one_by_one_and_batch(
    model: SequenceClassifier, queries: list[np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    alone = np.vstack([model.predict_proba(q, [len(q)]) for q in queries])
    return alone, model.predict_proba(np.vstack(queries), [len(q) for q in queries])


def _per_class_nearest(model: SequenceClassifier, queries: list[np.ndarray]) -> np.ndarray:
    """The reference: each class's smallest entry in the full DTW distance matrix."""
    d = model._distances(queries)  # type: ignore[attr-defined]
    labels = model.template_labels_  # type: ignore[attr-defined]
    return np.stack([d[:, labels == c].min(axis=1) for c in range(len(model.classes_))], axis=1)


@pytest.mark.realdata
def test_dtw_finds_each_classs_nearest_natops_template_exactly(shared_data: Path) -> None:
    train, labels, test = _natops(shared_data, 8, 3)
    model = _fit("dtw", train, labels, parallel="serial")
    search = model._nearest_templates()  # type: ignore[attr-defined]
    found = np.stack([search.nearest(q, window=None) for q in test])
    np.testing.assert_array_equal(found, _per_class_nearest(model, test))
    alone, batch = _one_by_one_and_batch(model, test)
    np.testing.assert_array_equal(alone, batch)


@pytest.mark.realdata
def test_minirocket_one_series_features_are_the_batch_features_on_natops(shared_data: Path) -> None:
    train, _, test = _natops(shared_data, 6, 2)
    series = np.stack([resample(s, 51).T for s in train + test])
    params = fit_minirocket(series[: len(train)], n_features=84 * 40, rng=np.random.default_rng(3))
    one = OneSeriesFeatures(params)
    np.testing.assert_array_equal(np.vstack([one(x) for x in series]), minirocket_features(series, params))


@pytest.mark.realdata
def test_minirocket_and_the_ensemble_give_one_window_the_batch_probabilities(shared_data: Path) -> None:
    train, labels, test = _natops(shared_data, 5, 2)
    rocket = _fit("minirocket", train, labels, n_features=84 * 20, n_models=2)
    members = [{"name": "minirocket", "n_features": 84 * 20}, {"name": "dtw"}]
    ensemble = _fit("ensemble", train, labels, members=members)
    for model in (rocket, ensemble):
        alone, batch = _one_by_one_and_batch(model, test)
        # The ridge is one vector-matrix product alone and a matrix product in a batch.
        np.testing.assert_allclose(alone, batch, rtol=0, atol=1e-12)
        assert (alone.argmax(axis=1) == batch.argmax(axis=1)).all()


def _random_walks(n: int, seed: int, width: int, lengths: tuple[int, int] = (20, 40)) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rng.normal(size=(int(rng.integers(*lengths)), width)).cumsum(axis=0) for _ in range(n)]


@pytest.mark.parametrize(
    "options",
    [{}, {"window": 3}, {"normalize": "zscore"}, {"normalize": "channels"}],
    ids=["unbounded", "window", "zscore", "channels"],
)
@pytest.mark.parametrize("width", [1, 3])
def test_dtw_one_window_equals_the_matrix_for_every_option(options: dict[str, object], width: int) -> None:
    train, queries = _random_walks(40, 1, width), _random_walks(10, 2, width)
    queries.append(train[5].copy())  # a query equal to a template: distance 0
    labels = [f"g{i % 4}" for i in range(len(train))]
    model = _fit("dtw", train, labels, parallel="serial", **options)
    alone, batch = _one_by_one_and_batch(model, queries)
    np.testing.assert_array_equal(alone, batch)
    assert alone[-1].argmax() == model.template_labels_[5]  # type: ignore[attr-defined]


def test_dtw_one_window_of_one_frame_equals_the_matrix() -> None:
    train = _random_walks(12, 3, 2, lengths=(1, 6))
    labels = [f"g{i % 3}" for i in range(len(train))]
    model = _fit("dtw", train, labels, parallel="serial")
    queries = [np.array([[0.5, -0.5]]), *_random_walks(4, 4, 2, lengths=(1, 4))]
    alone, batch = _one_by_one_and_batch(model, queries)
    np.testing.assert_array_equal(alone, batch)


def test_a_refitted_dtw_model_searches_its_new_templates() -> None:
    first, second = _random_walks(20, 5, 2), _random_walks(20, 6, 2)
    labels = [f"g{i % 2}" for i in range(20)]
    model = _fit("dtw", first, labels, parallel="serial")
    query = _random_walks(1, 7, 2)[0]
    model.predict_proba(query, [len(query)])  # builds the search over the first templates
    model.fit(np.vstack(second), labels, [len(s) for s in second])
    alone, batch = _one_by_one_and_batch(model, [query, query])
    np.testing.assert_array_equal(alone, batch)


def test_dtw_with_k_above_one_keeps_the_matrix_and_its_votes() -> None:
    train, queries = _random_walks(30, 8, 2), _random_walks(5, 9, 2)
    labels = [f"g{i % 3}" for i in range(len(train))]
    model = _fit("dtw", train, labels, k=3, parallel="serial")
    alone, batch = _one_by_one_and_batch(model, queries)
    np.testing.assert_array_equal(alone, batch)


@pytest.mark.parametrize("length", [9, 40, 140], ids=["shortest", "short", "long"])
def test_minirocket_one_series_features_equal_the_batch_for_any_length(length: int) -> None:
    rng = np.random.default_rng(length)
    series = rng.normal(size=(6, 4, length)).cumsum(axis=2)
    params = fit_minirocket(series[:4], n_features=84 * 12, rng=np.random.default_rng(1))
    one = OneSeriesFeatures(params)
    np.testing.assert_array_equal(np.vstack([one(x) for x in series]), minirocket_features(series, params))
    with pytest.raises(ValueError, match="fitted for 4 x"):
        one(series[0, :3])
