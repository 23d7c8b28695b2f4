"""MiniRocket features and a ridge classifier: a strong, cheap whole-sequence classifier.

Every sequence is resampled to one length, turned into MiniRocket's PPV features
(:mod:`wigwag.features.rocket`), standardised, and scored by a ridge regression onto ±1
class indicators, whose penalty is chosen by leave-one-out error (as scikit-learn's
``RidgeClassifierCV``, in closed form). The leave-one-out scores also set the softmax
temperature of ``predict_proba``, so a probability says how often such a score was right
on a training sequence the ridge had not seen.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import ClassVar

import numpy as np

from wigwag import progress
from wigwag.errors import ConfigError
from wigwag.features.rocket import (
    KERNEL_LENGTH,
    MiniRocketParameters,
    OneSeriesFeatures,
    fit_minirocket,
    minirocket_features,
)
from wigwag.features.sequence import resample
from wigwag.modelfile import ModelArrays, require_int, require_number, require_seed
from wigwag.recognizers.sequence.base import MAX_FRAMES, SequenceClassifier, softmax, split_sequences

__all__ = ["MiniRocketClassifier", "ridge_loo"]

logger = logging.getLogger(__name__)

#: scikit-learn's and the MiniRocket paper's penalty grid for RidgeClassifierCV.
DEFAULT_ALPHAS = tuple(float(a) for a in np.logspace(-3, 3, 10))
_MAX_ROCKET_FEATURES = 100_000
_TEMPERATURES = np.logspace(-2, 3, 101)


def ridge_loo(
    features: np.ndarray, targets: np.ndarray, alphas: Sequence[float]
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """Ridge regression with an intercept, its penalty chosen by leave-one-out error.

    ``features`` (N, F), ``targets`` (N, C). Works in the N × N Gram matrix, so it is cheap
    for F much larger than N. Returns the chosen alpha, the coefficients (F, C), the
    intercept (C,) and the leave-one-out predictions (N, C) at that alpha, each row the
    prediction of the ridge fitted without that row.
    """
    mean_x, mean_y = features.mean(axis=0), targets.mean(axis=0)
    xc, yc = features - mean_x, targets - mean_y
    eigenvalues, vectors = np.linalg.eigh(xc @ xc.T)
    eigenvalues = np.clip(eigenvalues, 0.0, None)
    projected = vectors.T @ yc
    best: tuple[float, float, np.ndarray] | None = None
    for alpha in alphas:
        shrink = eigenvalues / (eigenvalues + alpha)
        fitted = vectors @ (shrink[:, None] * projected)  # centred in-sample predictions
        # The centred hat matrix plus 1/N for the intercept; 1 lies in the Gram's null space.
        leverage = np.einsum("ij,j,ij->i", vectors, shrink, vectors) + 1.0 / len(features)
        loo = mean_y + (fitted - leverage[:, None] * yc) / (1.0 - leverage[:, None])
        error = float(np.mean((targets - loo) ** 2))
        if best is None or error < best[0]:
            best = (error, float(alpha), loo)
    assert best is not None
    _, alpha, loo = best
    dual = vectors @ (projected / (eigenvalues + alpha)[:, None])
    coef = xc.T @ dual
    intercept = mean_y - mean_x @ coef
    return alpha, coef, intercept, loo


def _temperature(scores: np.ndarray, truth: np.ndarray) -> float:
    """The softmax temperature that maximises the likelihood of the true classes."""
    rows = np.arange(len(truth))
    losses = [-np.log(softmax(t * scores)[rows, truth] + 1e-300).mean() for t in _TEMPERATURES]
    return float(_TEMPERATURES[int(np.argmin(losses))])


class MiniRocketClassifier(SequenceClassifier):
    """MiniRocket features + a ridge classifier (RidgeClassifierCV's alphas by default).

    ``frames``: the length every sequence is resampled to (at least 9; ``None`` takes the
    longest training sequence). ``n_features`` MiniRocket features (rounded down to a
    multiple of 84) at up to ``max_dilations_per_kernel`` dilations, drawn with
    ``random_state``. ``n_models`` > 1 averages that many models from consecutive seeds,
    which steadies the answer on small training sets. ``predict_proba`` is the softmax of
    the ridge scores times a temperature fitted on the leave-one-out scores of the
    training sequences.
    """

    name: ClassVar[str] = "minirocket"
    format: ClassVar[str] = "wigwag.sequence.minirocket/1"

    # Learned by fit (or read by load).
    length_: int
    params_: list[MiniRocketParameters]
    coef_: list[np.ndarray]  # per model, (n_features, n_classes), standardisation folded in
    intercept_: list[np.ndarray]  # per model, (n_classes,)
    alpha_: list[float]
    temperature_: float
    _transforms: list[OneSeriesFeatures] | None = None  # per model, for one window (_one_series)
    #: One window (a live query) takes the one-query path, which gives the batch path's
    #: answer; a test or benchmark sets it False on a model to check or time the batch path.
    single_window_path: bool = True

    def __init__(
        self,
        *,
        frames: int | None = None,
        n_features: int = 10_000,
        max_dilations_per_kernel: int = 32,
        alphas: Sequence[float] = DEFAULT_ALPHAS,
        n_models: int = 1,
        threshold: float = 0.0,
        none_labels: Sequence[str] = ("none", "static"),
        random_state: int = 0,
    ) -> None:
        self.frames = frames
        self.n_features = n_features
        self.max_dilations_per_kernel = max_dilations_per_kernel
        self.alphas = [float(a) for a in alphas] if isinstance(alphas, list | tuple) else alphas
        self.n_models = n_models
        self.threshold = threshold
        self.none_labels = tuple(none_labels)
        self.random_state = random_state

    def validate(self) -> None:
        super().validate()
        if self.frames is not None:
            require_int(self.frames, "minirocket: frames", low=KERNEL_LENGTH, high=MAX_FRAMES)
        require_int(self.n_features, "minirocket: n_features", low=84, high=_MAX_ROCKET_FEATURES)
        require_int(self.max_dilations_per_kernel, "minirocket: max_dilations_per_kernel", low=1, high=1000)
        require_int(self.n_models, "minirocket: n_models", low=1, high=100)
        if not isinstance(self.alphas, list) or not self.alphas:
            raise ConfigError(f"minirocket: alphas must be a non-empty list of numbers, got {self.alphas!r}")
        for alpha in self.alphas:
            require_number(alpha, "minirocket: an alpha", low=1e-12, high=1e12)
        require_seed(self.random_state, "minirocket: random_state")
        if self.random_state is None:
            raise ConfigError("minirocket: random_state must be a whole number, so a model can be rebuilt")

    def _series(self, sequences: list[np.ndarray]) -> np.ndarray:
        """(N, D, length): every sequence resampled, channels first."""
        return np.stack([resample(s, self.length_).T for s in sequences])

    def _fit(self, sequences: list[np.ndarray], labels: np.ndarray) -> None:
        longest = max(len(s) for s in sequences)
        self.length_ = self.frames if self.frames is not None else max(longest, KERNEL_LENGTH)
        series = self._series(sequences)
        truth = np.searchsorted(self.classes_, labels)
        targets = np.where(np.arange(len(self.classes_))[None, :] == truth[:, None], 1.0, -1.0)
        self.params_, self.coef_, self.intercept_, self.alpha_ = [], [], [], []
        loo_sum = np.zeros(targets.shape)
        assert self.random_state is not None  # validate refuses None
        for m in progress.track(range(self.n_models), "minirocket models"):
            rng = np.random.default_rng(self.random_state + m)
            params = fit_minirocket(
                series,
                n_features=self.n_features,
                max_dilations_per_kernel=self.max_dilations_per_kernel,
                rng=rng,
            )
            features = minirocket_features(series, params)
            mean, std = features.mean(axis=0), features.std(axis=0)
            scale = np.where(std > 1e-12, std, 1.0)
            alpha, coef, intercept, loo = ridge_loo((features - mean) / scale, targets, self.alphas)
            # Fold the standardisation into the ridge: scores are features @ coef + intercept.
            self.params_.append(params)
            self.coef_.append(coef / scale[:, None])
            self.intercept_.append(intercept - (mean / scale) @ coef)
            self.alpha_.append(alpha)
            loo_sum += loo
            logger.debug("minirocket model %d: %d features, alpha %.3g", m, params.n_features, alpha)
        self.temperature_ = _temperature(loo_sum / self.n_models, truth)

    def decision_function(self, X: np.ndarray, lengths: Sequence[int]) -> np.ndarray:
        """The ridge scores (N, len(classes_)), averaged over the models; the top one wins."""
        return self._scores(split_sequences(X, lengths))

    def _scores(self, sequences: list[np.ndarray]) -> np.ndarray:
        series = self._series(sequences)
        total = np.zeros((len(sequences), len(self.classes_)))
        one = self.single_window_path and len(sequences) == 1  # a live window: the same features
        for m, (params, coef, intercept) in enumerate(
            zip(self.params_, self.coef_, self.intercept_, strict=True)
        ):
            if one:
                # A vector times a matrix: OpenBLAS runs it on this thread, whereas a
                # (1, F) matrix product may wait for its second thread on a busy machine.
                total[0] += self._one_series(m)(series[0])[0] @ coef + intercept
            else:
                total += minirocket_features(series, params) @ coef + intercept
        result: np.ndarray = total / len(self.params_)
        return result

    def _one_series(self, m: int) -> OneSeriesFeatures:
        """Model m's one-series transform, built on first use from its parameters."""
        cached = self._transforms
        # Rebuilt after a fit or a load replaced the parameters.
        if cached is None or [id(t.params) for t in cached] != [id(p) for p in self.params_]:
            cached = self._transforms = [OneSeriesFeatures(params) for params in self.params_]
        return cached[m]

    def _proba(self, sequences: list[np.ndarray]) -> np.ndarray:
        return softmax(self.temperature_ * self._scores(sequences))

    # -- persistence --------------------------------------------------------------------------

    def _arrays(self) -> dict[str, np.ndarray]:
        arrays: dict[str, np.ndarray] = {
            "length": np.array(self.length_),
            "temperature": np.array(self.temperature_),
        }
        for m, params in enumerate(self.params_):
            arrays |= {
                f"m{m}.dilations": params.dilations,
                f"m{m}.features_per_dilation": params.features_per_dilation,
                f"m{m}.channel_masks": params.channel_masks.astype(np.uint8),
                f"m{m}.biases": params.biases,
                f"m{m}.coef": self.coef_[m],
                f"m{m}.intercept": self.intercept_[m],
                f"m{m}.alpha": np.array(self.alpha_[m]),
            }
        return arrays

    def _restore(self, arrays: ModelArrays) -> None:
        width, n_classes = self.n_features_in_, len(self.classes_)
        self.length_ = int(arrays.ints("length", (), low=KERNEL_LENGTH, high=MAX_FRAMES))
        if self.frames is not None and self.length_ != self.frames:
            raise arrays.error(f"resample length {self.length_} differs from the option frames={self.frames}")
        self.temperature_ = float(arrays.floats("temperature", (), positive=True))
        self.params_, self.coef_, self.intercept_, self.alpha_ = [], [], [], []
        # The largest dilation that fits a kernel in the series (the reference's bound).
        widest = (self.length_ - 1) // (KERNEL_LENGTH - 1)
        for m in range(self.n_models):
            dilations = arrays.ints(f"m{m}.dilations", (None,), low=1, high=widest)
            if len(dilations) < 1 or (np.diff(dilations) <= 0).any():
                raise arrays.error(f"array 'm{m}.dilations' must be increasing, got {dilations.tolist()}")
            per_dilation = arrays.ints(
                f"m{m}.features_per_dilation", (len(dilations),), low=1, high=_MAX_ROCKET_FEATURES
            )
            n_features = 84 * int(per_dilation.sum())
            if n_features > _MAX_ROCKET_FEATURES:
                raise arrays.error(f"{n_features} MiniRocket features is more than {_MAX_ROCKET_FEATURES}")
            masks = arrays.ints(f"m{m}.channel_masks", (84 * len(dilations), width), low=0, high=1)
            if not masks.any(axis=1).all():
                raise arrays.error(f"array 'm{m}.channel_masks' has a kernel with no channel")
            params = MiniRocketParameters(
                length=self.length_,
                dilations=dilations,
                features_per_dilation=per_dilation,
                channel_masks=masks.astype(bool),
                biases=arrays.floats(f"m{m}.biases", (n_features,)),
            )
            self.params_.append(params)
            self.coef_.append(arrays.floats(f"m{m}.coef", (n_features, n_classes)))
            self.intercept_.append(arrays.floats(f"m{m}.intercept", (n_classes,)))
            self.alpha_.append(float(arrays.floats(f"m{m}.alpha", (), positive=True)))
