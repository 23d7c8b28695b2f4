from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from wigwag import jit
from wigwag.errors import ConfigError
from wigwag.features.rocket import (
    MINIROCKET_KERNELS,
    MiniRocketParameters,
    fit_minirocket,
    minirocket_features,
)
from wigwag.recognizers.sequence import (
    SEQUENCE_RECOGNIZERS,
    DTWNearestNeighbor,
    FusedHMMClassifier,
    HistoryMLP,
    HMMSequenceClassifier,
    MiniRocketClassifier,
    SequenceClassifier,
    create_sequence_recognizer,
    dtw_distance_matrix,
    load_sequence_model,
)
from wigwag.recognizers.sequence.base import softmax, split_sequences
from wigwag.recognizers.sequence.rocket import ridge_loo
from wigwag.types import NOTHING

HAS_TORCH = importlib.util.find_spec("torch") is not None
SHAPES = ("sine", "ramp", "step")
# 36 training sequences: early stopping would hold out 4 to judge by (see HistoryMLP).
SMALL_SET_MLP = {"early_stopping": False, "alpha": 1.0}


def _shape(name: str, u: np.ndarray) -> np.ndarray:
    if name == "sine":
        return np.stack([np.sin(2 * np.pi * u), np.cos(2 * np.pi * u)], axis=1)
    if name == "ramp":
        return np.stack([2 * u - 1, 1 - 2 * u], axis=1)
    return np.stack([np.where(u < 0.5, -1.0, 1.0), np.where(u < 0.5, 0.5, -0.5)], axis=1)


def synthetic(n_per_class: int, seed: int) -> tuple[np.ndarray, list[str], list[int]]:
    """Three 2-channel shapes, 30-80 frames, a random monotone time warp and noise each."""
    rng = np.random.default_rng(seed)
    seqs, labels = [], []
    for name in SHAPES:
        for _ in range(n_per_class):
            t = np.linspace(0.0, 1.0, int(rng.integers(30, 81)))
            u = t ** rng.uniform(0.7, 1.4)  # time warp
            seqs.append(_shape(name, u) + rng.normal(0.0, 0.1, (len(t), 2)))
            labels.append(name)
    return np.vstack(seqs), labels, [len(s) for s in seqs]


def _fast(name: str) -> SequenceClassifier:
    if name == "hmm-gaussian":
        return create_sequence_recognizer("hmm", emission="gaussian", n_iter=5)
    options = {
        "hmm": {"n_iter": 5},
        "fused_hmm": {"feature_sets": [[0], [1]], "n_iter": 5},
        "mlp": SMALL_SET_MLP,
        "minirocket": {"n_features": 840},
    }
    return create_sequence_recognizer(name, **options.get(name, {}))


Data = tuple[tuple[np.ndarray, list[str], list[int]], tuple[np.ndarray, list[str], list[int]]]


@pytest.fixture(scope="module")
def data() -> Data:
    return synthetic(12, seed=0), synthetic(10, seed=1)


def _learns_three_shapes_and_round_trips(name: str, data: Data, tmp_path: Path) -> None:
    (X, y, lengths), (Xt, yt, lt) = data
    model = _fast(name).fit(X, y, lengths)
    assert model.score(Xt, yt, lt) > 0.9
    proba = model.predict_proba(Xt, lt)
    assert proba.shape == (len(lt), 3)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    loaded = load_sequence_model(model.save(tmp_path / "model"))
    assert type(loaded) is type(model)
    np.testing.assert_array_equal(loaded.predict(Xt, lt), model.predict(Xt, lt))
    np.testing.assert_allclose(loaded.predict_proba(Xt, lt), proba)
    assert type(model).load(tmp_path / "model.npz").classes_.tolist() == sorted(SHAPES)


@pytest.mark.slow
@pytest.mark.parametrize("name", [*(name for name in SEQUENCE_RECOGNIZERS if name != "lstm"), "hmm-gaussian"])
def test_recognizer_learns_three_shapes_and_round_trips(name: str, data: Data, tmp_path: Path) -> None:
    _learns_three_shapes_and_round_trips(name, data, tmp_path)


@pytest.mark.parametrize("emission", ["discrete", "gaussian"])
def test_hmm_keeps_left_right_band_through_training(emission: str, data: Data) -> None:
    X, y, lengths = data[0]
    model = HMMSequenceClassifier(emission=emission, n_iter=10).fit(X, y, lengths)
    band = np.eye(9) + np.eye(9, k=1)
    for hmm in model.models_:
        assert np.all(hmm.transmat_[band == 0] == 0.0)
        np.testing.assert_array_equal(hmm.startprob_, np.eye(9)[0])
        np.testing.assert_allclose(hmm.transmat_.sum(axis=1), 1.0)


@pytest.mark.slow
@pytest.mark.parametrize("emission", ["discrete", "gaussian"])
def test_hmm_log_likelihood_is_finite_on_odd_sequences(emission: str, data: Data) -> None:
    X, y, lengths = data[0]
    model = HMMSequenceClassifier(emission=emission, n_iter=5).fit(X, y, lengths)
    rng = np.random.default_rng(2)
    odd = [
        rng.normal(size=(4, 2)),  # shorter than n_states
        np.full((1, 2), 0.3),  # one frame
        np.full((50, 2), 7.0),  # constant, far from the training data
        rng.normal(size=(5000, 2)),  # very long
    ]
    ll = model.log_likelihood(np.vstack(odd), [len(s) for s in odd])
    assert np.isfinite(ll).all()
    assert np.isfinite(model.predict_proba(np.vstack(odd), [len(s) for s in odd])).all()


@pytest.mark.slow
def test_fused_hmm_takes_the_more_confident_feature_set(
    data: Data,
) -> None:
    (X, y, lengths), (Xt, _, lt) = data
    fused = FusedHMMClassifier(feature_sets=[slice(0, 1), [1]], n_iter=5).fit(X, y, lengths)
    assert fused.feature_sets == [[0], [1]]
    per_set = [
        m.log_likelihood(Xt[:, cols], lt) for m, cols in zip(fused.members_, fused.feature_sets, strict=True)
    ]
    fused_proba = fused.predict_proba(Xt, lt)
    np.testing.assert_allclose(fused_proba, softmax(np.maximum(per_set[0], per_set[1])))


def test_dtw_window_matches_dtaidistance_semantics() -> None:
    a = np.array([0.0, 0, 1, 2, 1, 0, 0, 0])
    b = np.array([0.0, 0, 0, 1, 2, 1, 0, 0])
    assert dtw_distance_matrix([a], [b], window=0)[0, 0] == pytest.approx(np.linalg.norm(a - b))
    assert dtw_distance_matrix([a], [b], window=1)[0, 0] == pytest.approx(0.0)
    assert dtw_distance_matrix([a], [b])[0, 0] == pytest.approx(0.0)


def test_dtw_matrix_is_rectangular_and_independent_dtw_sums_channels() -> None:
    rng = np.random.default_rng(3)
    a = [rng.normal(size=(n, 2)) for n in (10, 12, 7)]
    b = [rng.normal(size=(n, 2)) for n in (9, 11)]
    dependent = dtw_distance_matrix(a, b)
    independent = dtw_distance_matrix(a, b, dependent=False)
    assert dependent.shape == independent.shape == (3, 2)
    per_channel = [dtw_distance_matrix([s[:, j] for s in a], [s[:, j] for s in b]) for j in range(2)]
    np.testing.assert_allclose(independent, np.sqrt(per_channel[0] ** 2 + per_channel[1] ** 2))
    assert np.all(independent <= dependent + 1e-9)  # one path per channel can only fit better


def test_dtw_knn_votes_and_open_set_answers_nothing(
    data: Data,
) -> None:
    (X, y, lengths), (Xt, yt, lt) = data
    assert DTWNearestNeighbor(k=3, window=10).fit(X, y, lengths).score(Xt, yt, lt) > 0.9
    unsure = DTWNearestNeighbor(threshold=0.99).fit(X, y, lengths)
    far = np.full((40, 2), 50.0)
    assert unsure.predict(far, [40]).tolist() == [NOTHING]


def test_a_none_label_is_answered_as_nothing(data: Data) -> None:
    (X, y, lengths), (Xt, yt, lt) = data
    renamed = ["static" if label == "step" else label for label in y]
    model = HistoryMLP(**SMALL_SET_MLP).fit(X, renamed, lengths)
    truth = ["static" if label == "step" else label for label in yt]
    predicted = model.predict(Xt, lt)
    assert NOTHING in predicted.tolist() and "static" not in predicted.tolist()
    assert model.score(Xt, truth, lt) > 0.9


def test_registry_errors_are_config_errors(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="known: hmm"):
        create_sequence_recognizer("hmmm")
    with pytest.raises(ConfigError, match="n_states"):
        create_sequence_recognizer("hmm", n_state=9)
    with pytest.raises(ConfigError, match="emission"):
        create_sequence_recognizer("hmm", emission="poisson")
    with pytest.raises(ConfigError, match="n_states"):
        create_sequence_recognizer("hmm", n_states=90, resample_to=60)
    with pytest.raises(ConfigError, match="normalize"):
        create_sequence_recognizer("dtw", normalize="minmax")
    bogus = tmp_path / "bogus.npz"
    bogus.write_bytes(b"not a zip")
    with pytest.raises(ConfigError, match="bogus"):
        load_sequence_model(bogus)


def test_load_refuses_another_recognizers_file(data: Data, tmp_path: Path) -> None:
    X, y, lengths = data[0]
    path = DTWNearestNeighbor().fit(X, y, lengths).save(tmp_path / "dtw.npz")
    with pytest.raises(ConfigError, match="not a HistoryMLP model"):
        HistoryMLP.load(path)


@pytest.mark.skipif(HAS_TORCH, reason="torch is installed")
def test_lstm_without_torch_names_the_extra() -> None:
    with pytest.raises(ConfigError, match=r"wigwag\[lstm\]"):
        create_sequence_recognizer("lstm")


def test_lstm_learns_three_shapes_and_round_trips(data: Data, tmp_path: Path) -> None:
    pytest.importorskip("torch")
    _learns_three_shapes_and_round_trips("lstm", data, tmp_path)


@pytest.mark.slow
def test_the_stacked_discrete_forward_pass_equals_hmmlearns_score(data: Data) -> None:
    X, y, lengths = data[0]
    model = create_sequence_recognizer("hmm", emission="discrete", n_iter=5).fit(X, y, lengths)
    observations = model._observations(split_sequences(X, lengths)[:8])
    ours = np.array([model._discrete_forward(obs.ravel()) for obs in observations])
    theirs = np.array([[hmm.score(obs) for hmm in model.models_] for obs in observations])
    np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-9)


@pytest.mark.jit
@pytest.mark.parametrize(
    "options",
    [
        {"emission": "discrete"},
        {"emission": "discrete", "emission_floor": 0.0},
        {"emission": "gaussian"},
        {"emission": "gaussian", "covariance_type": "tied", "center": True},
        {"emission": "gaussian", "covariance_type": "spherical"},
        {"emission": "gaussian", "covariance_type": "full"},
    ],
)
def test_the_compiled_forward_pass_equals_the_reference(
    options: dict[str, object], data: Data, tmp_path: Path
) -> None:
    (X, y, lengths), (Xt, _, lt) = data
    model = create_sequence_recognizer("hmm", n_iter=5, **options).fit(X, y, lengths)
    model.warm_up()
    compiled = model.log_likelihood(Xt, lt)
    with jit.disabled():
        reference = model.log_likelihood(Xt, lt)  # numpy (discrete) or hmmlearn's score (gaussian)
    np.testing.assert_allclose(compiled, reference, rtol=1e-10, atol=1e-8)
    assert (compiled.argmax(axis=1) == reference.argmax(axis=1)).all()
    loaded = load_sequence_model(model.save(tmp_path / "model"))
    np.testing.assert_allclose(loaded.log_likelihood(Xt, lt), reference, rtol=1e-10, atol=1e-8)


def test_dtw_channel_scaling_lets_a_small_unit_channel_count_and_survives_saving(tmp_path: Path) -> None:
    # Channel 0 (metres) tells the classes apart by 0.01; channel 1 (a big-unit nuisance)
    # varies by 10 at random. Raw DTW follows the nuisance; per-channel scaling does not.
    rng = np.random.default_rng(0)
    sequences, labels = [], []
    for label, level in (("low", 0.0), ("high", 0.01)):
        for _ in range(20):
            t = np.linspace(0, 1, 30)
            signal = level + 0.001 * rng.normal(size=30)
            nuisance = 10 * rng.normal() * np.sin(2 * np.pi * t)
            sequences.append(np.column_stack([signal, nuisance]))
            labels.append(label)
    train = [i for i in range(40) if i % 4]
    test = [i for i in range(40) if not i % 4]

    def accuracy(normalize: str, path: Path | None = None) -> float:
        model = create_sequence_recognizer("dtw", normalize=normalize)
        X = np.concatenate([sequences[i] for i in train])
        model.fit(X, [labels[i] for i in train], [30] * len(train))
        if path is not None:
            model = load_sequence_model(model.save(path))
        return model.score(np.concatenate([sequences[i] for i in test]), [labels[i] for i in test],
                           [30] * len(test))  # fmt: skip

    assert accuracy("channels") == 1.0
    assert accuracy("none") < 0.8
    assert accuracy("channels", tmp_path / "dtw.npz") == 1.0


def _minirocket_by_definition(series: np.ndarray, params: MiniRocketParameters) -> np.ndarray:
    """MiniRocket's PPV features computed straight from the definition, one sum at a time."""
    length = series.shape[2]
    rows = []
    for x in series:
        row = []
        bias = 0
        for d, dilation in enumerate(params.dilations):
            padding = 4 * dilation
            for k, twos in enumerate(MINIROCKET_KERNELS):
                weights = np.full(9, -1.0)
                weights[twos] = 2.0
                chosen = np.flatnonzero(params.channel_masks[d * 84 + k])
                conv = np.zeros(length)
                for t in range(length):
                    for j in range(9):
                        i = t + (j - 4) * dilation
                        if 0 <= i < length:
                            conv[t] += weights[j] * x[chosen, i].sum()
                counted = conv if (d + k) % 2 == 0 else conv[padding : length - padding]
                for _ in range(params.features_per_dilation[d]):
                    row.append(np.mean(counted > params.biases[bias]))
                    bias += 1
        rows.append(row)
    return np.array(rows)


@pytest.mark.slow
def test_minirocket_features_equal_the_definition() -> None:
    rng = np.random.default_rng(4)
    series = rng.normal(size=(5, 3, 40)).cumsum(axis=2)
    params = fit_minirocket(series, n_features=84 * 6, rng=np.random.default_rng(0))
    assert params.dilations.tolist() == [1, 2, 3, 4]  # up to (40 - 1) / 8
    assert params.n_features == 84 * 6 and params.features_per_dilation.sum() == 6
    assert params.channel_masks.any(axis=1).all() and params.channel_masks.sum(axis=1).max() <= 3
    np.testing.assert_allclose(minirocket_features(series, params), _minirocket_by_definition(series, params))


def test_minirocket_biases_are_quantiles_so_features_are_proportions_that_vary() -> None:
    rng = np.random.default_rng(5)
    series = rng.normal(size=(20, 2, 30)).cumsum(axis=2)
    params = fit_minirocket(series, rng=np.random.default_rng(1))
    assert params.n_features == 9996  # 10 000 rounded down to a multiple of 84
    features = minirocket_features(series, params)
    assert features.min() >= 0.0 and features.max() <= 1.0
    assert (features.std(axis=0) > 0).mean() > 0.8
    with pytest.raises(ValueError, match="fitted for 2 x 30"):
        minirocket_features(series[:, :, :20], params)


def test_ridge_leave_one_out_predictions_are_refits_without_the_row() -> None:
    from sklearn.linear_model import RidgeCV

    rng = np.random.default_rng(6)
    features = rng.normal(size=(30, 200))
    targets = np.where(rng.normal(size=(30, 3)) + features[:, :3] > 0, 1.0, -1.0)
    alphas = [0.1, 10.0, 1000.0]
    alpha, coef, intercept, loo = ridge_loo(features, targets, alphas)
    assert alpha == RidgeCV(alphas=alphas).fit(features, targets).alpha_
    for i in (0, 17):
        keep = np.arange(30) != i
        _, coef_i, intercept_i, _ = ridge_loo(features[keep], targets[keep], [alpha])
        np.testing.assert_allclose(loo[i], features[i] @ coef_i + intercept_i, atol=1e-8)
    full = RidgeCV(alphas=[alpha]).fit(features, targets)
    np.testing.assert_allclose(features @ coef + intercept, full.predict(features), atol=1e-8)


def test_minirocket_saves_plain_arrays_and_refuses_bad_options(data: Data, tmp_path: Path) -> None:
    (X, y, lengths), (Xt, _, lt) = data
    model = create_sequence_recognizer("minirocket", n_features=840, n_models=2).fit(X, y, lengths)
    path = model.save(tmp_path / "rocket")
    with np.load(path, allow_pickle=False) as stored:  # no member needs pickle
        assert {stored[name].dtype.kind for name in stored.files} <= {"b", "i", "u", "f"}
    np.testing.assert_allclose(load_sequence_model(path).predict_proba(Xt, lt), model.predict_proba(Xt, lt))
    for bad, match in (
        ({"frames": 5}, "frames"),
        ({"n_features": 10}, "n_features"),
        ({"alphas": []}, "alphas"),
        ({"alphas": [-1.0]}, "alpha"),
        ({"n_models": 0}, "n_models"),
        ({"random_state": None}, "random_state"),
        ({"n_kernels": 84}, "n_features"),  # an unknown option lists the known ones
    ):
        with pytest.raises(ConfigError, match=match):
            create_sequence_recognizer("minirocket", **bad)


def test_minirocket_probabilities_rank_as_its_scores_and_are_sure_when_right(data: Data) -> None:
    (X, y, lengths), (Xt, yt, lt) = data
    model = MiniRocketClassifier(n_features=840).fit(X, y, lengths)
    proba = model.predict_proba(Xt, lt)
    best = model.classes_[proba.argmax(axis=1)]
    np.testing.assert_array_equal(best, model.classes_[model.decision_function(Xt, lt).argmax(axis=1)])
    right = best == np.array(yt, dtype=object)
    assert right.mean() > 0.9
    # The temperature comes from leave-one-out scores, which were right as often: sure answers.
    assert proba.max(axis=1)[right].mean() > 0.8


def test_centred_hmm_ignores_where_the_motion_happens(data: Data) -> None:
    (X, y, lengths), (Xt, yt, lt) = data
    model = HMMSequenceClassifier(emission="gaussian", center=True, n_iter=5).fit(X, y, lengths)
    offsets = np.repeat(np.random.default_rng(7).normal(0.0, 5.0, (len(lt), 2)), lt, axis=0)
    np.testing.assert_array_equal(model.predict(Xt + offsets, lt), model.predict(Xt, lt))
    assert model.score(Xt + offsets, yt, lt) > 0.9
    plain = HMMSequenceClassifier(emission="gaussian", n_iter=5).fit(X, y, lengths)
    assert plain.score(Xt + offsets, yt, lt) < 0.9
    with pytest.raises(ConfigError, match="center"):
        create_sequence_recognizer("hmm", center="yes")


@pytest.mark.slow
@pytest.mark.parametrize("covariance_type", ["diag", "full", "spherical", "tied"])
def test_gaussian_hmm_saves_every_covariance_type_as_plain_arrays(
    covariance_type: str, data: Data, tmp_path: Path
) -> None:
    (X, y, lengths), (Xt, yt, lt) = data
    model = HMMSequenceClassifier(emission="gaussian", covariance_type=covariance_type, n_iter=5)
    model.fit(X, y, lengths)
    assert model.score(Xt, yt, lt) > 0.9
    path = model.save(tmp_path / covariance_type)
    with np.load(path, allow_pickle=False) as stored:  # no member needs pickle
        assert {stored[name].dtype.kind for name in stored.files} <= {"b", "i", "u", "f", "U"}
        shape = {"diag": (9, 2), "full": (9, 2, 2), "spherical": (9,), "tied": (2, 2)}[covariance_type]
        assert stored["c0.covars"].shape == shape
    loaded = load_sequence_model(path)
    np.testing.assert_allclose(loaded.log_likelihood(Xt, lt), model.log_likelihood(Xt, lt))


@pytest.mark.slow
def test_hmm_refuses_an_unknown_covariance_type_and_a_broken_tied_matrix(data: Data, tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="covariance_type"):
        create_sequence_recognizer("hmm", emission="gaussian", covariance_type="tide")
    X, y, lengths = data[0]
    model = HMMSequenceClassifier(emission="gaussian", covariance_type="tied", n_iter=2).fit(X, y, lengths)
    path = model.save(tmp_path / "tied")
    with np.load(path, allow_pickle=False) as stored:
        arrays = {name: stored[name] for name in stored.files}
    arrays["c0.covars"] = np.array([[1.0, 2.0], [2.0, 1.0]])  # symmetric, not positive-definite
    np.savez(path, **arrays)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="positive-definite"):
        load_sequence_model(path)


@pytest.mark.slow
def test_an_ensemble_averages_its_members_and_saves_them_all(data: Data, tmp_path: Path) -> None:
    (X, y, lengths), (Xt, yt, lt) = data
    members = [{"name": "dtw"}, {"name": "mlp"}, {"name": "minirocket", "n_features": 840}]
    model = create_sequence_recognizer("ensemble", members=members).fit(X, y, lengths)
    each = [
        create_sequence_recognizer(m["name"], **{k: v for k, v in m.items() if k != "name"}) for m in members
    ]
    expected = np.mean([m.fit(X, y, lengths).predict_proba(Xt, lt) for m in each], axis=0)
    np.testing.assert_allclose(model.predict_proba(Xt, lt), expected, atol=1e-9)
    assert model.score(Xt, yt, lt) >= 0.9
    path = model.save(tmp_path / "ensemble")
    with np.load(path, allow_pickle=False) as stored:
        assert {stored[name].dtype.kind for name in stored.files} <= {"b", "i", "u", "f"}
    np.testing.assert_allclose(load_sequence_model(path).predict_proba(Xt, lt), expected, atol=1e-9)
    for bad, match in (
        ({"members": []}, "members"),
        ({"members": [{"window": 3}]}, "member 1"),
        ({"members": [{"name": "ensemble"}]}, "an ensemble"),
        ({"members": [{"name": "dtw", "window": -2}]}, "member 1"),
        ({"members": [{"name": "nope"}]}, "unknown sequence recognizer"),
    ):
        with pytest.raises(ConfigError, match=match):
            create_sequence_recognizer("ensemble", **bad)
