"""The HMM forward pass as compiled kernels (numba, :mod:`wigwag.jit`): the recursions of
hmmlearn's ``score`` over every class's model at once, for
:class:`~wigwag.recognizers.sequence.hmm.HMMSequenceClassifier`."""

from __future__ import annotations

import numpy as np

from wigwag import jit

__all__ = ["LOG_FORWARD", "SCALED_FORWARD", "log_forward", "scaled_forward"]


def scaled_forward(
    start: np.ndarray, transmat: np.ndarray, emission: np.ndarray, symbols: np.ndarray
) -> np.ndarray:
    """``_discrete_forward``'s recursion as loops, for numba: start (C, N), transmat
    (C, N, N), emission (K, C, N), symbols (T,) → log-likelihoods (C,)."""
    n_classes, n_states = start.shape
    total = np.zeros(n_classes)
    alpha = np.empty(n_states)
    nxt = np.empty(n_states)
    for c in range(n_classes):
        scale = 0.0
        for j in range(n_states):
            alpha[j] = start[c, j] * emission[symbols[0], c, j]
            scale += alpha[j]
        total[c] = np.log(scale)
        if scale > 0:
            for j in range(n_states):
                alpha[j] /= scale
        for t in range(1, symbols.shape[0]):
            s = symbols[t]
            scale = 0.0
            for m in range(n_states):
                acc = 0.0
                for j in range(n_states):
                    acc += alpha[j] * transmat[c, j, m]
                nxt[m] = acc * emission[s, c, m]
                scale += nxt[m]
            total[c] += np.log(scale)
            divisor = scale if scale > 0 else 1.0
            for m in range(n_states):
                alpha[m] = nxt[m] / divisor
    return total


def log_forward(framelogprob: np.ndarray, log_start: np.ndarray, log_transmat: np.ndarray) -> np.ndarray:
    """hmmlearn's log-space forward pass as loops, for numba: frame log-densities (C, T, N),
    log start (C, N), log transitions (C, N, N) → log-likelihoods (C,)."""
    n_classes, n_frames, n_states = framelogprob.shape
    total = np.empty(n_classes)
    alpha = np.empty(n_states)
    nxt = np.empty(n_states)
    for c in range(n_classes):
        for j in range(n_states):
            alpha[j] = log_start[c, j] + framelogprob[c, 0, j]
        for t in range(1, n_frames):
            for m in range(n_states):
                peak = -np.inf
                for j in range(n_states):
                    peak = max(peak, alpha[j] + log_transmat[c, j, m])
                if peak == -np.inf:
                    nxt[m] = -np.inf
                else:
                    acc = 0.0
                    for j in range(n_states):
                        acc += np.exp(alpha[j] + log_transmat[c, j, m] - peak)
                    nxt[m] = peak + np.log(acc) + framelogprob[c, t, m]
            alpha[:] = nxt
        peak = -np.inf
        for j in range(n_states):
            peak = max(peak, alpha[j])
        if peak == -np.inf:
            total[c] = -np.inf
        else:
            acc = 0.0
            for j in range(n_states):
                acc += np.exp(alpha[j] - peak)
            total[c] = peak + np.log(acc)
    return total


SCALED_FORWARD = jit.Kernel(scaled_forward)
LOG_FORWARD = jit.Kernel(log_forward)
