"""MiniRocket's random-convolution features of fixed-length multivariate series, in numpy.

MiniRocket (Dempster, Schmidt and Webb, KDD 2021) convolves every series with the 84
kernels of length 9 whose weights are −1 six times and 2 three times, at a few dilations,
and reports for each (kernel, dilation, bias) the proportion of positive values (PPV) of
the convolution minus the bias. In the multivariate form, each (kernel, dilation) pair
sums its convolution over a random subset of one to nine channels. Biases are quantiles
of the convolution of one random training series, and half the pairs, alternating, drop
the zero-padded ends before counting.

This follows the reference ``minirocket_multivariate.py`` step by step (the dilations,
the quantiles by the golden ratio, the channel counts and the padding rule), vectorised
over series and kernels instead of compiled with numba. Its random draws come from
numpy's ``default_rng``, so the features are MiniRocket's kind, not the reference's bits.

:func:`fit_minirocket` draws the parameters from training series (N, C, L);
:func:`minirocket_features` turns series of the same C and L into (N, n_features).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

__all__ = [
    "KERNEL_LENGTH",
    "MINIROCKET_KERNELS",
    "MiniRocketParameters",
    "OneSeriesFeatures",
    "fit_minirocket",
    "minirocket_features",
]

KERNEL_LENGTH = 9
#: The 84 kernels, as the positions (of 9) of their three weights of 2.
MINIROCKET_KERNELS = np.array(list(combinations(range(KERNEL_LENGTH), 3)), dtype=np.int64)
_N_KERNELS = len(MINIROCKET_KERNELS)
_GOLDEN = (np.sqrt(5.0) + 1.0) / 2.0
# Series per block when transforming: bounds the (block, 84, features, length) comparison.
_BLOCK = 64


@dataclass(frozen=True)
class MiniRocketParameters:
    """What :func:`fit_minirocket` draws; everything :func:`minirocket_features` needs.

    Pairs (dilation, kernel) are numbered dilation-major: pair ``p = d * 84 + k``.
    ``channel_masks[p]`` marks the channels pair p sums over; pair p has
    ``features_per_dilation[d]`` biases, stored consecutively in ``biases``.
    """

    length: int
    dilations: np.ndarray  # (n_dilations,) int
    features_per_dilation: np.ndarray  # (n_dilations,) int
    channel_masks: np.ndarray  # (n_dilations * 84, C) bool
    biases: np.ndarray  # (84 * features_per_dilation.sum(),) float

    @property
    def n_channels(self) -> int:
        return int(self.channel_masks.shape[1])

    @property
    def n_features(self) -> int:
        return int(self.biases.size)


def _dilations(length: int, n_features: int, max_dilations_per_kernel: int) -> tuple[np.ndarray, np.ndarray]:
    """The reference's ``_fit_dilations``: dilations spread exponentially up to the
    largest that fits a kernel in ``length``, and how many features each gets."""
    per_kernel = n_features // _N_KERNELS
    true_max = min(per_kernel, max_dilations_per_kernel)
    multiplier = per_kernel / true_max
    max_exponent = np.log2((length - 1) / (KERNEL_LENGTH - 1))
    dilations, counts = np.unique(
        np.logspace(0, max_exponent, true_max, base=2).astype(np.int64), return_counts=True
    )
    per_dilation = (counts * multiplier).astype(np.int64)
    remainder = per_kernel - int(per_dilation.sum())
    i = 0
    while remainder > 0:
        per_dilation[i] += 1
        remainder -= 1
        i = (i + 1) % len(per_dilation)
    return dilations, per_dilation


def _shifted(series: np.ndarray, dilation: int) -> np.ndarray:
    """(N, C, 9, L): the series under each of a dilated kernel's 9 taps, zero-padded ends."""
    n, c, length = series.shape
    padding = (KERNEL_LENGTH - 1) * dilation // 2
    out = np.zeros((n, c, KERNEL_LENGTH, length))
    for tap in range(KERNEL_LENGTH):
        offset = tap * dilation - padding  # output t reads input t + offset
        if offset >= 0:
            out[:, :, tap, : length - offset] = series[:, :, offset:]
        else:
            out[:, :, tap, -offset:] = series[:, :, : length + offset]
    return out


def _convolutions(
    series: np.ndarray, dilation: int, masks: np.ndarray, kernels: np.ndarray = MINIROCKET_KERNELS
) -> np.ndarray:
    """(N, K, L): ``kernels[k]`` at ``dilation`` summed over the channels ``masks[k]`` marks."""
    per_tap = np.einsum("kc,nctl->nktl", masks.astype(np.float64), _shifted(series, dilation))
    return _weighted_taps(per_tap, kernels)


def _weighted_taps(per_tap: np.ndarray, kernels: np.ndarray) -> np.ndarray:
    """(N, K, L) convolutions from (N, K, 9, L) channel sums under each tap."""
    # Weights are −1 everywhere plus 3 at the kernel's three positions.
    picked = per_tap[:, np.arange(len(kernels))[:, None], kernels]  # (N, K, 3, L)
    result: np.ndarray = 3.0 * picked.sum(axis=2) - per_tap.sum(axis=2)
    return result


def _check_series(series: np.ndarray) -> np.ndarray:
    x = np.asarray(series, dtype=np.float64)
    if x.ndim != 3:
        raise ValueError(f"series must be (N, channels, length), got shape {x.shape}")
    if x.shape[2] < KERNEL_LENGTH:
        raise ValueError(f"series must be at least {KERNEL_LENGTH} frames long, got {x.shape[2]}")
    if not np.isfinite(x).all():
        raise ValueError("series hold NaN or infinite values")
    return x


def fit_minirocket(
    series: np.ndarray,
    *,
    n_features: int = 10_000,
    max_dilations_per_kernel: int = 32,
    rng: np.random.Generator,
) -> MiniRocketParameters:
    """Draw MiniRocket's parameters from training ``series`` (N, C, L), L >= 9.

    ``n_features`` is rounded down to a multiple of 84 (10 000 gives 9 996).
    """
    x = _check_series(series)
    n, channels, length = x.shape
    if n_features < _N_KERNELS:
        raise ValueError(f"n_features must be at least {_N_KERNELS}, got {n_features}")
    dilations, per_dilation = _dilations(length, n_features, max_dilations_per_kernel)
    n_pairs = len(dilations) * _N_KERNELS
    # As the reference: 2^U(0, log2(min(C, 9) + 1)) channels, rounded down, per pair.
    counts = (2 ** rng.uniform(0, np.log2(min(channels, KERNEL_LENGTH) + 1), n_pairs)).astype(np.int64)
    masks = np.zeros((n_pairs, channels), dtype=bool)
    for pair, count in enumerate(counts):
        masks[pair, rng.choice(channels, count, replace=False)] = True
    quantiles = (np.arange(1, _N_KERNELS * int(per_dilation.sum()) + 1) * _GOLDEN) % 1.0
    biases = np.empty_like(quantiles)
    start = 0
    for d, (dilation, count) in enumerate(zip(dilations, per_dilation, strict=True)):
        pairs = slice(d * _N_KERNELS, (d + 1) * _N_KERNELS)
        examples = rng.integers(n, size=_N_KERNELS)
        # Each kernel's biases come from one random training series, as in the reference.
        for k, example in enumerate(examples):
            one = slice(k, k + 1)
            conv = _convolutions(
                x[example : example + 1], int(dilation), masks[pairs][one], MINIROCKET_KERNELS[one]
            )[0, 0]
            biases[start : start + count] = np.quantile(conv, quantiles[start : start + count])
            start += count
    return MiniRocketParameters(length, dilations, per_dilation, masks, biases)


def minirocket_features(series: np.ndarray, params: MiniRocketParameters) -> np.ndarray:
    """The PPV features (N, params.n_features) of ``series`` (N, C, L) with the fitted C and L."""
    x = _check_series(series)
    if x.shape[1:] != (params.n_channels, params.length):
        raise ValueError(
            f"series are {x.shape[1]} channels x {x.shape[2]} frames; "
            f"the features were fitted for {params.n_channels} x {params.length}"
        )
    out = np.empty((len(x), params.n_features))
    for lo in range(0, len(x), _BLOCK):
        out[lo : lo + _BLOCK] = _block_features(x[lo : lo + _BLOCK], params)
    return out


def _block_features(x: np.ndarray, params: MiniRocketParameters) -> np.ndarray:
    columns = []
    start = 0
    for d, (dilation, count) in enumerate(zip(params.dilations, params.features_per_dilation, strict=True)):
        pairs = slice(d * _N_KERNELS, (d + 1) * _N_KERNELS)
        conv = _convolutions(x, int(dilation), params.channel_masks[pairs])  # (N, 84, L)
        biases = params.biases[start : start + _N_KERNELS * count].reshape(_N_KERNELS, count)
        start += _N_KERNELS * count
        columns.append(_proportions(conv, biases, d, int(dilation)))
    return np.concatenate(columns, axis=1)


def _proportions(conv: np.ndarray, biases: np.ndarray, d: int, dilation: int) -> np.ndarray:
    """(N, 84 * count): the PPV features of one dilation's convolutions (N, 84, L) for
    ``biases`` (84, count), the ``d``-th dilation of the fitted ones."""
    length = conv.shape[2]
    positive = conv[:, :, None, :] > biases[None, :, :, None]  # (N, 84, count, L)
    full = positive.mean(axis=3)
    padding = (KERNEL_LENGTH - 1) * dilation // 2
    inner = positive[..., padding : length - padding].mean(axis=3)
    # The reference alternates: pair (d, k) counts over the whole output when d + k is
    # even, and without the zero-padded ends when it is odd.
    odd = (d + np.arange(_N_KERNELS)) % 2 == 1
    result: np.ndarray = np.where(odd[None, :, None], inner, full).reshape(len(conv), -1)
    return result


class OneSeriesFeatures:
    """:func:`minirocket_features` of one series at a time, for a live window: the same
    features, bit for bit (``tests/recognizers/sequence/test_fast_paths.py`` checks it on
    NATOPS), at a fraction of the cost.

    The batch path sums each kernel's channels under each of its 9 taps (an einsum over
    (N, C, 9, L) shifted copies), one dilation at a time. Here every (dilation, kernel)
    pair's channel sum is formed once on the zero-padded series, adding its channels one at
    a time in increasing order as the einsum does, and the taps are read from those sums
    through index arrays built once from the parameters, for all pairs at once; the
    weighted taps are the batch path's own code. The positive values are counted in
    integers (exact, as the batch path's float sums of 0 and 1 are), a dilation at a time.
    """

    def __init__(self, params: MiniRocketParameters) -> None:
        self.params = params
        length, n_pairs = params.length, len(params.channel_masks)
        dilations = np.repeat(params.dilations.astype(np.int64), _N_KERNELS)  # per pair
        self._margin = (KERNEL_LENGTH - 1) * int(params.dilations.max()) // 2
        padded_length = length + 2 * self._margin
        # Each pair's channels in increasing order, then the zero row to fill the width.
        width = int(params.channel_masks.sum(axis=1).max())
        self._channels = np.full((n_pairs, width), params.n_channels, dtype=np.int64)
        for pair, row in enumerate(params.channel_masks):
            chosen = np.flatnonzero(row)
            self._channels[pair, : len(chosen)] = chosen
        offsets = (np.arange(KERNEL_LENGTH) - KERNEL_LENGTH // 2)[None, :, None] * dilations[:, None, None]
        taps = self._margin + offsets + np.arange(length)[None, None, :]  # (pairs, 9, L)
        self._taps = taps + (np.arange(n_pairs) * padded_length)[:, None, None]  # into the flat sums
        self._kernels = np.tile(MINIROCKET_KERNELS, (len(params.dilations), 1))
        ends = np.cumsum(_N_KERNELS * params.features_per_dilation)
        biases = np.split(params.biases, ends[:-1])
        self._biases = [b.reshape(_N_KERNELS, -1) for b in biases]  # per dilation, (84, count)

    def __call__(self, series: np.ndarray) -> np.ndarray:
        """The features (1, n_features) of ``series`` (C, L) with the fitted C and L."""
        x = _check_series(np.asarray(series)[None])[0]
        params = self.params
        if x.shape != (params.n_channels, params.length):
            raise ValueError(
                f"the series is {x.shape[0]} channels x {x.shape[1]} frames; "
                f"the features were fitted for {params.n_channels} x {params.length}"
            )
        padded = np.zeros((params.n_channels + 1, params.length + 2 * self._margin))
        padded[:-1, self._margin : self._margin + params.length] = x
        sums = padded[self._channels[:, 0]]
        for j in range(1, self._channels.shape[1]):
            sums += padded[self._channels[:, j]]
        per_tap = sums.ravel()[self._taps][None]  # (1, pairs, 9, L)
        conv = _weighted_taps(per_tap, self._kernels)[0]  # (pairs, L)
        columns = [
            self._proportions(conv[d * _N_KERNELS : (d + 1) * _N_KERNELS], biases, d, int(dilation))
            for d, (dilation, biases) in enumerate(zip(params.dilations, self._biases, strict=True))
        ]
        features: np.ndarray = np.concatenate(columns)[None]
        return features

    @staticmethod
    def _proportions(conv: np.ndarray, biases: np.ndarray, d: int, dilation: int) -> np.ndarray:
        """:func:`_proportions` of one dilation's (84, L) convolutions, flattened: each
        kernel's positive values counted in integers (exact, as the batch path's float sums
        of 0 and 1 are) and only over the span the kernel's parity asks for."""
        length = conv.shape[1]
        padding = (KERNEL_LENGTH - 1) * dilation // 2
        out = np.empty(biases.shape)
        # Kernel k counts over the whole output when d + k is even, else without the ends.
        for first, (lo, hi) in ((d % 2, (0, length)), (1 - d % 2, (padding, length - padding))):
            rows = slice(first, None, 2)
            positive = conv[rows, None, lo:hi] > biases[rows, :, None]
            out[rows] = _count_true(positive) / (hi - lo)
        return out.reshape(-1)


def _count_true(flags: np.ndarray) -> np.ndarray:
    """The True values along the last axis of a bool array, as integers."""
    if flags.shape[-1] <= np.iinfo(np.int8).max:
        # A bool is one byte of 0 or 1: summed as int8 in place, without a cast (a third faster).
        counted: np.ndarray = flags.view(np.int8).sum(axis=-1, dtype=np.int8)
    else:
        counted = np.asarray(np.count_nonzero(flags, axis=-1))
    return counted
