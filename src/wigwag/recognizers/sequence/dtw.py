"""k-nearest-neighbour classification under dynamic time warping (dtaidistance's C code).

The standard baseline of time-series classification (1-NN DTW is the UCR archive's
reference). Distances are dtaidistance's: the square root of the summed squared frame
differences along the best warping path; multivariate sequences use dependent DTW (one
path for all channels, ``dtw_ndim``) or, with ``dependent=False``, independent DTW (one
path per channel; the per-channel squared distances are summed before the root).

dtaidistance computes a distance matrix either on one thread or on all cores (OpenMP).
Threads only pay off when the work is large and cores are idle: on a loaded machine the
parallel call of one live query is twice as slow as the serial one. ``parallel="auto"``
(:func:`choose_parallel`) therefore decides per call from the work (cells of the DTW
tables) and the cores this process may use minus the load average; either answer gives the
same distances.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from wigwag import progress
from wigwag.errors import ConfigError
from wigwag.modelfile import ModelArrays, require_bool, require_int
from wigwag.recognizers.sequence.base import MAX_FRAMES, SequenceClassifier, softmax

__all__ = [
    "NORMALIZATIONS",
    "PARALLEL_CHOICES",
    "DTWNearestNeighbor",
    "NearestTemplates",
    "choose_parallel",
    "dtw_distance_matrix",
]

log = logging.getLogger(__name__)

#: Normalisations ``DTWNearestNeighbor`` offers: per sequence (``zscore``) or per channel
#: over the whole training set (``channels``).
NORMALIZATIONS = ("none", "zscore", "channels")
#: Most templates (training sequences) a saved model may hold: each costs a DTW per query.
MAX_TEMPLATES = 100_000
#: How a distance matrix is computed: decided per call, one thread, or all cores.
PARALLEL_CHOICES = ("auto", "serial", "parallel")
#: Fewest DTW table cells (pairs x length_a x length_b x channels) worth starting threads
#: for: about 1 ms of serial work (one cell costs ~0.6 ns here), well above what starting
#: and joining OpenMP threads costs on an idle machine. One live NATOPS query (180
#: templates of 51x24) is 11 million cells.
PARALLEL_MIN_CELLS = 2_000_000
#: Idle cores (usable cores minus the 1-minute load average, which counts this process
#: too) needed before threads are used: below that the threads only queue behind other
#: processes, and OpenMP's spinning threads take CPU from them.
PARALLEL_MIN_IDLE_CORES = 0.75


def _usable_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _load() -> float:
    try:
        return os.getloadavg()[0]
    except (AttributeError, OSError):  # not available on this system: assume busy
        return float(_usable_cores())


def choose_parallel(cells: float, *, cores: int | None = None, load: float | None = None) -> bool:
    """True when a distance matrix of ``cells`` DTW table cells should use all cores.

    Parallel needs at least two usable cores (``os.sched_getaffinity``), at least
    ``PARALLEL_MIN_CELLS`` of work, and ``PARALLEL_MIN_IDLE_CORES`` idle cores by the
    1-minute load average. ``cores`` and ``load`` override what the system reports (tests).
    """
    cores = _usable_cores() if cores is None else cores
    if cores < 2 or cells < PARALLEL_MIN_CELLS:
        return False
    load = _load() if load is None else load
    return cores - load >= PARALLEL_MIN_IDLE_CORES


#: The last automatic choice, so that a change is logged once rather than every frame.
_last_auto: bool | None = None


def _resolve_parallel(parallel: str, a: Sequence[np.ndarray], b: Sequence[np.ndarray]) -> bool:
    global _last_auto
    if parallel != "auto":
        return parallel == "parallel"
    la = sum(len(s) for s in a)
    lb = sum(len(s) for s in b)
    width = 1 if not a or np.ndim(a[0]) == 1 else np.shape(a[0])[1]
    cells = float(la) * float(lb) * width
    chosen = choose_parallel(cells)
    if chosen != _last_auto:
        _last_auto = chosen
        log.debug(
            "DTW distances on %s: %.3g cells, %d usable cores, load %.2f",
            "all cores" if chosen else "one thread",
            cells,
            _usable_cores(),
            _load(),
        )
    return chosen


def dtw_distance_matrix(
    a: Sequence[np.ndarray],
    b: Sequence[np.ndarray],
    *,
    window: int | None = None,
    dependent: bool = True,
    parallel: str = "auto",
) -> np.ndarray:
    """DTW distances (len(a), len(b)) between two lists of (length, D) or (length,) sequences.

    ``window`` is the Sakoe-Chiba band half-width in frames (a frame i may match frames
    j with |i − j| <= window; dtaidistance widens it by the length difference of the pair);
    ``None`` allows any warping. Computed by dtaidistance's C library on one thread
    (``parallel="serial"``), on all cores (``"parallel"``) or as :func:`choose_parallel`
    decides for this work and the current load (``"auto"``); the distances are the same.
    """
    if parallel not in PARALLEL_CHOICES:
        raise ValueError(f"parallel must be one of {', '.join(PARALLEL_CHOICES)}, got {parallel!r}")
    threads = _resolve_parallel(parallel, a, b)
    if progress.is_reporting() and len(a) > _ROWS_PER_REPORT:
        # In blocks of rows, to report progress; each distance is the same either way.
        parts = []
        with progress.task("DTW distances", total=len(a)) as bar:
            for start in range(0, len(a), _ROWS_PER_REPORT):
                block = a[start : start + _ROWS_PER_REPORT]
                parts.append(_distance_matrix(block, b, window=window, dependent=dependent, threads=threads))
                bar.advance(len(block))
        return np.vstack(parts)
    return _distance_matrix(a, b, window=window, dependent=dependent, threads=threads)


#: Rows of the distance matrix computed between two progress reports.
_ROWS_PER_REPORT = 64


def _distance_matrix(
    a: Sequence[np.ndarray], b: Sequence[np.ndarray], *, window: int | None, dependent: bool, threads: bool
) -> np.ndarray:
    from dtaidistance import dtw, dtw_ndim

    seqs = [np.ascontiguousarray(s, dtype=np.float64) for s in [*a, *b]]
    seqs = [s[:, None] if s.ndim == 1 else s for s in seqs]
    n_a = len(a)
    if n_a == 0 or len(b) == 0:
        return np.zeros((n_a, len(b)))
    # dtaidistance's window w allows |i - j| < w, so a half-width r is w = r + 1.
    options: dict[str, Any] = {"block": ((0, n_a), (n_a, len(seqs))), "parallel": threads}
    if window is not None:
        options["window"] = window + 1
    width = seqs[0].shape[1]
    if dependent and width > 1:
        full = dtw_ndim.distance_matrix_fast(seqs, ndim=width, **options)
    else:
        # One path per channel (for D == 1 the same thing as dependent DTW).
        full = sum(
            dtw.distance_matrix_fast([np.ascontiguousarray(s[:, j]) for s in seqs], **options) ** 2
            for j in range(width)
        )
        full = np.sqrt(full)
    result: np.ndarray = np.asarray(full)[:n_a, n_a:]
    return result


#: Relative margin of the live search's pruning: a template is skipped only when its lower
#: bound is above the best distance by more than rounding could explain, and a DTW is
#: abandoned only past the best distance times (1 + margin), so every distance kept is
#: computed in full, the same bits as in the distance matrix.
_PRUNE_MARGIN = 1e-9


class NearestTemplates:
    """The exact DTW distance from one query to each class's nearest template, with less
    work than the full row of the distance matrix: what one live window of a 1-NN model needs.

    Per class, templates are visited in the order of LB_Kim (every warping path starts at
    the first frames and ends at the last ones, so their squared distances bound the DTW
    from below). A template whose bound is above the class's best distance so far cannot be
    nearer, nor can any after it. The others run through dtaidistance's C DTW on this
    thread, abandoned (``max_dist``) once every path is past the best so far; one that is
    not abandoned is computed in full, the same bits as in the matrix. Only templates that
    cannot be a class's nearest are skipped or abandoned, so each class's minimum (and the
    softmax over them) is the one the full distance matrix gives.

    On NATOPS LB_Kim skips almost no template: the saving is the abandoning. LB_Keogh
    against each template's per-channel range was tried too (unbounded warping, so the
    envelope is a template's whole range): it skipped 19 of 132 templates a query, on 48
    held-out NATOPS queries, and cost more than their DTWs did, so it is not used.
    """

    def __init__(self, templates: Sequence[np.ndarray], labels: np.ndarray, n_classes: int) -> None:
        self.templates = [
            np.ascontiguousarray(np.reshape(t, (len(t), -1)), dtype=np.float64) for t in templates
        ]
        self.first = np.stack([t[0] for t in self.templates])
        self.last = np.stack([t[-1] for t in self.templates])
        self.lengths = np.array([len(t) for t in self.templates])
        self.by_class = [np.flatnonzero(labels == c) for c in range(n_classes)]

    def squared_lower_bounds(self, query: np.ndarray) -> np.ndarray:
        """(n_templates,) LB_Kim: lower bounds on each template's squared DTW distance."""
        first = ((query[0] - self.first) ** 2).sum(axis=1)
        # A one-frame sequence's first frame is its last: its only cell is counted once.
        ends = (len(query) > 1) & (self.lengths > 1)
        bounds: np.ndarray = first + np.where(ends, ((query[-1] - self.last) ** 2).sum(axis=1), 0.0)
        return bounds

    def nearest(self, query: np.ndarray, *, window: int | None) -> np.ndarray:
        """(n_classes,): the DTW distance from ``query`` (length, D) to each class's nearest template."""
        query = np.ascontiguousarray(query, dtype=np.float64)
        bounds = self.squared_lower_bounds(query)
        distance = _one_pair_dtw(query.shape[1] == 1, window)
        best = np.full(len(self.by_class), np.inf)
        for c, members in enumerate(self.by_class):
            for t in members[np.argsort(bounds[members], kind="stable")]:
                if bounds[t] * (1.0 - _PRUNE_MARGIN) > best[c] ** 2:
                    break  # this bound and every later one exceed the best distance
                # dtaidistance reads max_dist 0 as no limit.
                limit = best[c] * (1.0 + _PRUNE_MARGIN) if 0.0 < best[c] < np.inf else 0.0
                best[c] = min(best[c], distance(query, self.templates[t], float(limit)))
        return best


def _one_pair_dtw(flat: bool, window: int | None) -> Callable[[np.ndarray, np.ndarray, float], float]:
    """dtaidistance's C DTW of one pair (1-D for one channel, as the matrix uses), called
    straight: its ``distance_fast`` wrappers re-check their arguments on every call, which
    costs a third of a 51 x 51 x 24 DTW."""
    from dtaidistance import dtw_cc

    options: dict[str, Any] = {} if window is None else {"window": window + 1}
    if flat:
        return lambda a, b, most: float(dtw_cc.distance(a[:, 0], b[:, 0], max_dist=most, **options))
    return lambda a, b, most: float(dtw_cc.distance_ndim(a, b, max_dist=most, **options))


def _zscore(seq: np.ndarray) -> np.ndarray:
    std = seq.std(axis=0)
    result: np.ndarray = (seq - seq.mean(axis=0)) / np.where(std > 1e-12, std, 1.0)
    return result


@dataclass(frozen=True)
class _CachedIndex:
    search: NearestTemplates
    templates: list[np.ndarray]  # the templates_ list it was built from


class DTWNearestNeighbor(SequenceClassifier):
    """k-NN vote over DTW distances to the stored training sequences.

    ``fit`` stores the (normalised) training sequences; prediction costs one DTW per
    training sequence, so keep the training set small (tens to a few hundred).
    ``normalize="zscore"`` standardises every sequence per channel (UCR practice);
    ``"channels"`` scales every channel by its mean and spread over all training frames, so
    that channels in different units (metres, quaternions) weigh alike and positions are
    kept; ``"none"`` keeps the raw values. ``predict_proba``: with ``k=1``, the softmax over classes of
    −(distance to the class's nearest training sequence) / ``scale_``, where ``scale_`` is
    the median nearest-neighbour distance within the training set — so a query as far from
    everything as a typical neighbour is unsure, and the top class is the 1-NN answer. With
    ``k > 1``, the vote fractions among the k nearest, ties going to the class whose nearest
    sequence is closer. ``parallel`` (``"auto"``, ``"serial"``, ``"parallel"``) only says
    how the distances are computed (:func:`dtw_distance_matrix`); answers are the same.
    """

    name: ClassVar[str] = "dtw"
    format: ClassVar[str] = "wigwag.sequence.dtw/1"

    # Learned by fit (or read by load).
    templates_: list[np.ndarray]
    channel_mean_: np.ndarray  # per channel, over the training frames
    channel_scale_: np.ndarray
    template_labels_: np.ndarray  # index into classes_
    scale_: float
    _index: _CachedIndex | None = None  # the live search's, for these templates_
    #: One window (a live query) takes the one-query path, which gives the batch path's
    #: answer; a test or benchmark sets it False on a model to check or time the batch path.
    single_window_path: bool = True

    def __init__(
        self,
        *,
        k: int = 1,
        window: int | None = None,
        dependent: bool = True,
        normalize: str = "none",
        threshold: float = 0.0,
        none_labels: Sequence[str] = ("none", "static"),
        parallel: str = "auto",
    ) -> None:
        self.k = k
        self.window = window
        self.dependent = dependent
        self.normalize = normalize
        self.threshold = threshold
        self.none_labels = tuple(none_labels)
        self.parallel = parallel

    def validate(self) -> None:
        super().validate()
        require_int(self.k, "dtw: k", low=1, high=MAX_TEMPLATES)
        if self.window is not None:
            require_int(self.window, "dtw: window", low=0, high=MAX_FRAMES)
        require_bool(self.dependent, "dtw: dependent")
        if self.normalize not in NORMALIZATIONS:
            raise ConfigError(
                f"dtw: normalize must be one of {', '.join(NORMALIZATIONS)}, got {self.normalize!r}"
            )
        if self.parallel not in PARALLEL_CHOICES:
            raise ConfigError(
                f"dtw: parallel must be one of {', '.join(PARALLEL_CHOICES)}, got {self.parallel!r}"
            )

    def _prepared(self, sequences: list[np.ndarray]) -> list[np.ndarray]:
        if self.normalize == "zscore":
            return [_zscore(s) for s in sequences]
        if self.normalize == "channels":
            return [(s - self.channel_mean_) / self.channel_scale_ for s in sequences]
        return sequences

    def _distances(self, sequences: list[np.ndarray]) -> np.ndarray:
        """DTW distances (N, n_templates) from (length, D) sequences to the training sequences."""
        return dtw_distance_matrix(
            self._prepared(sequences),
            self.templates_,
            window=self.window,
            dependent=self.dependent,
            parallel=self.parallel,
        )

    def _fit(self, sequences: list[np.ndarray], labels: np.ndarray) -> None:
        frames = np.concatenate([np.reshape(s, (len(s), -1)) for s in sequences])
        spread = frames.std(axis=0)
        self.channel_mean_ = frames.mean(axis=0)
        self.channel_scale_ = np.where(spread > 1e-12, spread, 1.0)
        self.templates_ = self._prepared(sequences)
        self.template_labels_ = np.searchsorted(self.classes_, labels)
        self._set_scale()

    def _set_scale(self) -> None:
        within = dtw_distance_matrix(
            self.templates_,
            self.templates_,
            window=self.window,
            dependent=self.dependent,
            parallel=self.parallel,
        )
        np.fill_diagonal(within, np.inf)
        scale = float(np.median(within.min(axis=1)))
        self.scale_ = scale if scale > 1e-12 else 1.0

    def _nearest_templates(self) -> NearestTemplates:
        """The search index of the templates, built on first use (again after a fit or load)."""
        index = self._index
        if index is None or index.templates is not self.templates_:
            index = _CachedIndex(
                NearestTemplates(self.templates_, self.template_labels_, len(self.classes_)),
                self.templates_,
            )
            self._index = index
        return index.search

    def _proba(self, sequences: list[np.ndarray]) -> np.ndarray:
        if (
            self.single_window_path
            and len(sequences) == 1
            and self.k == 1
            and (self.dependent or self.n_features_in_ == 1)
        ):
            # One live window: each class's nearest distance by the pruned search, exactly.
            query = self._prepared(sequences)[0]
            nearest = self._nearest_templates().nearest(query, window=self.window)
            one: np.ndarray = softmax(-nearest[None, :] / self.scale_)
            return one
        d = self._distances(sequences)
        n_classes = len(self.classes_)
        # Every class has at least one template: classes_ come from the training labels.
        per_class = np.stack([d[:, self.template_labels_ == c].min(axis=1) for c in range(n_classes)], axis=1)
        soft = softmax(-per_class / self.scale_)
        if self.k == 1:
            return soft
        nearest = np.argsort(d, axis=1, kind="stable")[:, : self.k]
        votes = np.zeros((len(d), n_classes))
        np.add.at(votes, (np.arange(len(d))[:, None], self.template_labels_[nearest]), 1.0)
        votes = votes / votes.sum(axis=1, keepdims=True) + 1e-6 * soft  # the soft term only breaks ties
        result: np.ndarray = votes / votes.sum(axis=1, keepdims=True)
        return result

    def _arrays(self) -> dict[str, np.ndarray]:
        return {
            "X": np.vstack(self.templates_),
            "lengths": np.array([len(t) for t in self.templates_]),
            "labels": self.template_labels_,
            "scale": np.array(self.scale_),
            "channel_mean": self.channel_mean_,
            "channel_scale": self.channel_scale_,
        }

    def _restore(self, arrays: ModelArrays) -> None:
        width, n_classes = self.n_features_in_, len(self.classes_)
        frames = arrays.floats("X", (None, width))
        lengths = arrays.ints("lengths", (None,), low=1, high=len(frames))
        if not 1 <= len(lengths) <= MAX_TEMPLATES or lengths.sum() != len(frames):
            raise arrays.error(
                f"{len(lengths)} template lengths summing to {lengths.sum()} "
                f"do not split {len(frames)} frames"
            )
        self.templates_ = np.split(frames, np.cumsum(lengths)[:-1])
        self.template_labels_ = arrays.ints("labels", (len(lengths),), low=0, high=n_classes - 1)
        # Every class needs a template: its score is the distance to its nearest one.
        if len(np.unique(self.template_labels_)) != n_classes:
            raise arrays.error(f"some of the {n_classes} classes have no template")
        self.scale_ = float(arrays.floats("scale", (), positive=True))
        # Models saved before channel scaling existed hold raw templates and neither array.
        if "channel_mean" in arrays or "channel_scale" in arrays or self.normalize == "channels":
            self.channel_mean_ = arrays.floats("channel_mean", (width,))
            self.channel_scale_ = arrays.floats("channel_scale", (width,), positive=True)
        else:
            self.channel_mean_, self.channel_scale_ = np.zeros(width), np.ones(width)
