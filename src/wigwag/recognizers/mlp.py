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

from typing import Any

from wigwag import progress

__all__ = ["fit_mlp"]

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
