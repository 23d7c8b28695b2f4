"""History classifiers (seed 001, docs/seeds.md): a network over a short, normalised history
of frames.

Every sequence is resampled to ``frames`` frames, made relative to its first frame and
divided by its largest absolute value (the thesis: "coordinates relative to the zeroth
landmark and normalized"), so position and size of the motion drop out and only its shape
is left. :class:`HistoryMLP` (the thesis' best) flattens that history into one vector for a
feed-forward net; :class:`HistoryLSTM` reads it frame by frame (optional extra
``wigwag[lstm]``, torch).
"""

from __future__ import annotations

import importlib.util
import warnings
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from wigwag import progress
from wigwag.errors import ConfigError
from wigwag.features.sequence import resample
from wigwag.modelfile import ModelArrays, require_bool, require_int, require_number, require_seed
from wigwag.recognizers.mlp import fit_mlp_ensemble, net_weights, standardisation
from wigwag.recognizers.sequence.base import MAX_FEATURES, MAX_FRAMES, SequenceClassifier, softmax

__all__ = ["HistoryLSTM", "HistoryMLP", "history"]

#: Most ensemble members a saved model may hold.
_MAX_MEMBERS = 1_000
_NEEDS_TORCH = (
    "the LSTM needs the optional extra: pip install 'wigwag[lstm]' "
    "(on these machines: pip install torch==2.13.0)"
)


def history(sequences: list[np.ndarray], frames: int, *, rescale: bool = True) -> np.ndarray:
    """(N, frames, D): each sequence resampled and made relative to its first frame; with
    ``rescale``, also scaled to max |value| 1 (size-free, but a still hand's jitter then
    looks as big as a swipe: turn it off when the size of a motion tells gestures apart)."""
    out = np.empty((len(sequences), frames, sequences[0].shape[1]))
    for i, seq in enumerate(sequences):
        h = resample(seq, frames)
        h = h - h[0]
        peak = np.abs(h).max()
        out[i] = h / peak if rescale and peak > 1e-12 else h
    return out


def _check_common(model: HistoryMLP | HistoryLSTM) -> None:
    require_int(model.frames, f"{model.name}: frames", low=2, high=MAX_FRAMES)


class HistoryMLP(SequenceClassifier):
    """A feed-forward net over the flattened ``frames`` × D history.

    Trained with scikit-learn's MLPClassifier (inputs standardised over the training set);
    prediction is a numpy forward pass over the saved weights, so a loaded model needs no
    scikit-learn object. ``n_models`` nets from different seeds are averaged. The defaults
    (strong L2, no early stopping) suit gesture sets of a few hundred sequences, where an
    early-stopping hold-out is too small to judge by: NATOPS' 5-fold CV gives 0.91 with
    them and 0.71 with ``early_stopping=True, alpha=1e-3``.
    ``predict_proba`` is the nets' softmax output.
    """

    name: ClassVar[str] = "mlp"
    format: ClassVar[str] = "wigwag.sequence.mlp/1"

    # Learned by fit (or read by load).
    mean_: np.ndarray
    scale_: np.ndarray
    coefs_: list[list[np.ndarray]]  # per ensemble member, per layer
    intercepts_: list[list[np.ndarray]]

    def __init__(
        self,
        *,
        frames: int = 16,
        rescale: bool = True,
        hidden: Sequence[int] = (64, 32),
        alpha: float = 1.0,
        early_stopping: bool = False,
        max_iter: int = 500,
        n_models: int = 1,
        threshold: float = 0.0,
        none_labels: Sequence[str] = ("none", "static"),
        random_state: int = 0,
    ) -> None:
        self.frames = frames
        self.rescale = rescale
        self.hidden = tuple(hidden)
        self.alpha = alpha
        self.early_stopping = early_stopping
        self.max_iter = max_iter
        self.n_models = n_models
        self.threshold = threshold
        self.none_labels = tuple(none_labels)
        self.random_state = random_state

    def validate(self) -> None:
        super().validate()
        _check_common(self)
        for size in self.hidden:
            require_int(size, "mlp: a hidden layer size", low=1, high=MAX_FEATURES)
        require_int(self.n_models, "mlp: n_models", low=1, high=_MAX_MEMBERS)
        require_int(self.max_iter, "mlp: max_iter", low=1, high=10**9)
        require_bool(self.rescale, "mlp: rescale")
        require_number(self.alpha, "mlp: alpha", low=0.0)
        require_bool(self.early_stopping, "mlp: early_stopping")
        require_seed(self.random_state, "mlp: random_state")

    def _fit(self, sequences: list[np.ndarray], labels: np.ndarray) -> None:
        from sklearn.exceptions import ConvergenceWarning

        x = history(sequences, self.frames, rescale=self.rescale).reshape(len(sequences), -1)
        self.mean_, self.scale_ = standardisation(x)
        z = (x - self.mean_) / self.scale_
        with warnings.catch_warnings():
            # Without early stopping max_iter is the stopping rule; not converging is expected.
            warnings.simplefilter("ignore", ConvergenceWarning)
            nets = fit_mlp_ensemble(
                z,
                labels,
                members=self.n_models,
                seed=self.random_state,
                hidden_layer_sizes=self.hidden,
                alpha=self.alpha,
                early_stopping=self.early_stopping,
                max_iter=self.max_iter,
            )
        self.coefs_, self.intercepts_ = net_weights(nets, self.classes_)

    def _proba(self, sequences: list[np.ndarray]) -> np.ndarray:
        z = (
            history(sequences, self.frames, rescale=self.rescale).reshape(len(sequences), -1) - self.mean_
        ) / self.scale_
        total = np.zeros((len(z), len(self.classes_)))
        for coefs, intercepts in zip(self.coefs_, self.intercepts_, strict=True):
            h = z
            for w, b in zip(coefs[:-1], intercepts[:-1], strict=True):
                h = np.maximum(h @ w + b, 0.0)
            out = h @ coefs[-1] + intercepts[-1]
            if out.shape[1] == 1:  # scikit-learn's binary MLP has one logistic output
                p = 1.0 / (1.0 + np.exp(-out[:, 0]))
                total += np.stack([1.0 - p, p], axis=1)
            else:
                total += softmax(out)
        result: np.ndarray = total / len(self.coefs_)
        return result

    def _arrays(self) -> dict[str, np.ndarray]:
        arrays: dict[str, np.ndarray] = {"mean": self.mean_, "scale": self.scale_}
        for m, (coefs, intercepts) in enumerate(zip(self.coefs_, self.intercepts_, strict=True)):
            arrays |= {f"coef_{m}_{i}": c for i, c in enumerate(coefs)}
            arrays |= {f"intercept_{m}_{i}": b for i, b in enumerate(intercepts)}
        return arrays

    def _restore(self, arrays: ModelArrays) -> None:
        inputs = self.frames * self.n_features_in_  # the flattened history
        self.mean_ = arrays.floats("mean", (inputs,))
        self.scale_ = arrays.floats("scale", (inputs,), positive=True)
        # scikit-learn's binary MLP has a single logistic output.
        outputs = 1 if len(self.classes_) == 2 else len(self.classes_)
        self.coefs_, self.intercepts_ = arrays.mlp(
            inputs=inputs, hidden=self.hidden, outputs=outputs, members=self.n_models
        )


class HistoryLSTM(SequenceClassifier):
    """One LSTM layer over the ``frames`` × D history, its last output into a linear layer.

    Needs torch (the optional extra ``wigwag[lstm]``): constructing the model without it
    raises ConfigError. Trained full-batch with Adam for a fixed ``epochs``, seeded with
    ``random_state`` so a run repeats; inputs standardised per channel over the training
    set. ``predict_proba`` is the softmax output. The saved file holds the state_dict
    tensors as numpy arrays.
    """

    name: ClassVar[str] = "lstm"
    format: ClassVar[str] = "wigwag.sequence.lstm/1"

    # Learned by fit (or read by load).
    mean_: np.ndarray
    scale_: np.ndarray
    state_: dict[str, np.ndarray]

    def __init__(
        self,
        *,
        frames: int = 16,
        hidden: int = 64,
        epochs: int = 200,
        lr: float = 1e-2,
        threshold: float = 0.0,
        none_labels: Sequence[str] = ("none", "static"),
        random_state: int = 0,
    ) -> None:
        if importlib.util.find_spec("torch") is None:
            raise ConfigError(_NEEDS_TORCH)
        self.frames = frames
        self.hidden = hidden
        self.epochs = epochs
        self.lr = lr
        self.threshold = threshold
        self.none_labels = tuple(none_labels)
        self.random_state = random_state

    def validate(self) -> None:
        super().validate()
        _check_common(self)
        require_int(self.hidden, "lstm: hidden", low=1, high=MAX_FEATURES)
        require_int(self.epochs, "lstm: epochs", low=1, high=10**9)
        if require_number(self.lr, "lstm: lr") <= 0:
            raise ConfigError("lstm: need lr > 0")
        require_seed(self.random_state, "lstm: random_state")

    def _network(self) -> Any:
        import torch

        return torch.nn.ModuleDict(
            {
                "lstm": torch.nn.LSTM(self.n_features_in_, self.hidden, batch_first=True),
                "head": torch.nn.Linear(self.hidden, len(self.classes_)),
            }
        )

    def _inputs(self, sequences: list[np.ndarray]) -> Any:
        import torch

        x = (history(sequences, self.frames) - self.mean_) / self.scale_
        return torch.as_tensor(x, dtype=torch.float32)

    @staticmethod
    def _logits(net: Any, x: Any) -> Any:
        out, _ = net["lstm"](x)
        return net["head"](out[:, -1])

    def _fit(self, sequences: list[np.ndarray], labels: np.ndarray) -> None:
        import torch

        frames = history(sequences, self.frames).reshape(-1, self.n_features_in_)
        self.mean_ = frames.mean(axis=0)
        std = frames.std(axis=0)
        self.scale_ = np.where(std > 1e-9, std, 1.0)
        torch.manual_seed(self.random_state)
        net = self._network()
        x = self._inputs(sequences)
        y = torch.as_tensor(np.searchsorted(self.classes_, labels), dtype=torch.long)
        optimiser = torch.optim.Adam(net.parameters(), lr=self.lr)
        loss_fn = torch.nn.CrossEntropyLoss()
        net.train()
        with progress.task("epochs", total=self.epochs) as bar:
            for _ in range(self.epochs):
                optimiser.zero_grad()
                loss = loss_fn(self._logits(net, x), y)
                loss.backward()
                optimiser.step()
                bar.advance()
        self.state_ = {k: v.detach().cpu().numpy() for k, v in net.state_dict().items()}

    def _proba(self, sequences: list[np.ndarray]) -> np.ndarray:
        import torch

        net = self._network()
        net.load_state_dict({k: torch.as_tensor(v) for k, v in self.state_.items()})
        net.eval()
        with torch.no_grad():
            logits = self._logits(net, self._inputs(sequences)).double().numpy()
        return softmax(logits)

    def _arrays(self) -> dict[str, np.ndarray]:
        return {"mean": self.mean_, "scale": self.scale_} | {f"state.{k}": v for k, v in self.state_.items()}

    def _restore(self, arrays: ModelArrays) -> None:
        d, h, c = self.n_features_in_, self.hidden, len(self.classes_)
        self.mean_ = arrays.floats("mean", (d,))
        self.scale_ = arrays.floats("scale", (d,), positive=True)
        # The state_dict of _network(): torch refuses any other key or shape when loading it.
        shapes = {
            "lstm.weight_ih_l0": (4 * h, d),
            "lstm.weight_hh_l0": (4 * h, h),
            "lstm.bias_ih_l0": (4 * h,),
            "lstm.bias_hh_l0": (4 * h,),
            "head.weight": (c, h),
            "head.bias": (c,),
        }
        state = arrays.under("state.")
        self.state_ = {key: state.floats(key, shape).astype(np.float32) for key, shape in shapes.items()}
