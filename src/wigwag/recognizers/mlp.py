"""Fitting scikit-learn's MLPs with their epochs reported to :mod:`wigwag.progress`, on
one BLAS thread.

``MLPClassifier.fit`` has no callback; its Adam and SGD loops call the private
``_update_no_improvement_count`` once per epoch, so a wrapper of that method on the one
instance counts epochs without changing what is learnt. A scikit-learn that stops calling it
shows no epochs; nothing else changes.

The fit runs on one BLAS thread: its mini-batches (200 rows by default) are too small for a
second thread to pay for waking it. The default hand classifier on 5,000 rows trains in
9.0-10.0 s on one thread against 11.5-12.3 s on this machine's two
(``benchmarks/bench_hands.py``); the weights agreed to 1e-16 in a test fit.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from wigwag import progress

__all__ = ["fit_mlp", "fit_mlp_ensemble", "net_weights", "standardisation"]

_PER_EPOCH = "_update_no_improvement_count"


def fit_mlp(mlp: Any, *args: Any, **kwargs: Any) -> Any:
    """``mlp.fit(*args, **kwargs)`` on one BLAS thread, reporting an ``epochs`` task (of
    ``mlp.max_iter`` at most: early stopping ends it sooner). Returns the fitted ``mlp``."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1, user_api="blas"):
        return _fit_reporting_epochs(mlp, *args, **kwargs)


def _fit_reporting_epochs(mlp: Any, *args: Any, **kwargs: Any) -> Any:
    if not progress.is_reporting() or not hasattr(mlp, _PER_EPOCH):
        return mlp.fit(*args, **kwargs)
    per_epoch = getattr(mlp, _PER_EPOCH)
    with progress.task("epochs", total=int(mlp.max_iter)) as bar:

        def counted(*inner: Any, **named: Any) -> Any:
            bar.advance()
            return per_epoch(*inner, **named)

        setattr(mlp, _PER_EPOCH, counted)
        try:
            return mlp.fit(*args, **kwargs)
        finally:
            delattr(mlp, _PER_EPOCH)  # the class's method again: nothing of ours is saved


def standardisation(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mean and scale of each column of training rows ``x``, by which a net's inputs
    are standardised: ``(x - mean) / scale``. A constant column keeps scale 1."""
    spread = x.std(axis=0)
    return x.mean(axis=0), np.where(spread > 1e-9, spread, 1.0)


def fit_mlp_ensemble(
    z: np.ndarray,
    y: np.ndarray,
    *,
    members: int,
    seed: int,
    sample_weight: np.ndarray | None = None,
    **options: Any,
) -> list[Any]:
    """``members`` scikit-learn MLPClassifiers with ``options`` (``hidden_layer_sizes``,
    ``alpha``, ...), fitted by :func:`fit_mlp` on rows ``z`` and labels ``y``, each seeded
    ``seed + its index``; reports a ``nets`` task."""
    from sklearn.neural_network import MLPClassifier

    nets = []
    for member in progress.track(range(members), "nets"):
        mlp = MLPClassifier(**options, random_state=seed + member)
        fit_mlp(mlp, z, y, sample_weight=sample_weight)
        nets.append(mlp)
    return nets


def net_weights(
    nets: Sequence[Any], classes: np.ndarray
) -> tuple[list[list[np.ndarray]], list[list[np.ndarray]]]:
    """The weights and biases (per net, per layer) of fitted MLPClassifiers whose classes
    are ``classes`` in that order (AssertionError otherwise: the weights' layout relies on
    it)."""
    coefs, intercepts = [], []
    for mlp in nets:
        if list(mlp.classes_) != list(classes):
            raise AssertionError("class order mismatch")
        coefs.append([np.asarray(c) for c in mlp.coefs_])
        intercepts.append([np.asarray(b) for b in mlp.intercepts_])
    return coefs, intercepts
