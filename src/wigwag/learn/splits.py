"""Train/test splits for labelled gesture rows.

Published landmark datasets are recorded as runs of consecutive video frames, so a row and
its neighbours are near-copies. Any split that scatters rows at random puts those copies on
both sides and measures memory, not recognition. :func:`blocked_split` (or
:func:`grouped_kfold` with recording ids) is the honest estimate; the random ones are here
to show how much they flatter.

Every function returns sorted ``int`` index arrays into ``labels``.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np

__all__ = ["blocked_split", "grouped_kfold", "random_split", "stratified_kfold"]

Split = tuple[np.ndarray, np.ndarray]


def _check_fraction(train_fraction: float) -> None:
    if not 0.0 < train_fraction < 1.0:
        raise ValueError(f"train_fraction must be between 0 and 1, got {train_fraction}")


def blocked_split(labels: Sequence[str] | np.ndarray, train_fraction: float = 0.75) -> Split:
    """Per class, its first ``floor(n * train_fraction)`` rows in file order train, the rest test.

    Rows are consecutive frames of a few recordings, so holding out each class's last rows
    holds out whole stretches of recording: test frames are not neighbours of training
    frames. (Flooring matches SOURCES.md's 1-NN figure of 0.905 on kazuhito's keypoint.csv;
    a class with a single row therefore only tests.) A class's rows need not be contiguous.
    """
    _check_fraction(train_fraction)
    y = np.asarray(labels, dtype=object)
    train = np.zeros(len(y), dtype=bool)
    for name in dict.fromkeys(y):
        rows = np.flatnonzero(y == name)
        train[rows[: int(len(rows) * train_fraction)]] = True
    return np.flatnonzero(train), np.flatnonzero(~train)


def random_split(labels: Sequence[str] | np.ndarray, train_fraction: float = 0.75, seed: int = 0) -> Split:
    """A stratified random split, for comparison only: on frame data it is optimistic,
    because near-identical neighbouring frames land in both train and test."""
    _check_fraction(train_fraction)
    y = np.asarray(labels, dtype=object)
    # scikit-learn (and SciPy under it) takes a second to import: only the random splits need it.
    from sklearn.model_selection import train_test_split

    train, test = train_test_split(
        np.arange(len(y)), train_size=train_fraction, random_state=seed, stratify=y
    )
    return np.sort(train), np.sort(test)


def stratified_kfold(labels: Sequence[str] | np.ndarray, k: int = 5, seed: int = 0) -> Iterator[Split]:
    """``k`` shuffled stratified folds as (train, test); as optimistic as :func:`random_split`
    on frame data, so use it only for data whose rows are independent."""
    y = np.asarray(labels, dtype=object)
    from sklearn.model_selection import StratifiedKFold

    folds = StratifiedKFold(n_splits=k, shuffle=True, random_state=seed)
    for train, test in folds.split(np.zeros(len(y)), y):
        yield np.sort(train), np.sort(test)


def grouped_kfold(
    groups: Sequence[object] | np.ndarray, labels: Sequence[str] | np.ndarray, k: int = 5
) -> Iterator[Split]:
    """``k`` folds as (train, test) that never split a group, balancing classes as far as
    groups allow. Give one group per recording (session, person, video) to estimate how a
    recognizer does on recordings it has not seen."""
    y = np.asarray(labels, dtype=object)
    from sklearn.model_selection import StratifiedGroupKFold

    folds = StratifiedGroupKFold(n_splits=k)
    for train, test in folds.split(np.zeros(len(y)), y, groups=np.asarray(groups, dtype=object)):
        yield np.sort(train), np.sort(test)
