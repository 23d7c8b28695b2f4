"""Comparing a compiled or scalar feature path with its numpy reference.

numpy picks its transcendental kernels by CPU at import: on a CPU with AVX-512,
``np.arctan2`` runs a SIMD kernel that differs from the C library's ``atan2`` (what
``math.atan2`` and numba call) by one unit in the last place in about a third of calls.
The forms do the same operations in the same order, so on a CPU without AVX-512 they agree
to the bit; on one with it, the one-unit difference goes on through what follows (a sum
with 180 degrees, a difference of two angles), so they agree to a few units in the last
place of the values' own scale, and no further.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["assert_equal_to_rounding"]


def _numpy_atan2_is_the_c_librarys() -> bool:
    y, x = np.random.default_rng(0).normal(size=(2, 2000))
    return bool((np.arctan2(y, x) == np.array([math.atan2(a, b) for a, b in zip(y, x, strict=True)])).all())


#: Whether the forms must agree to the bit here (a CPU on which numpy's arctan2 is libm's).
BIT_FOR_BIT: bool = _numpy_atan2_is_the_c_librarys()

#: Units in the last place of the largest value that two forms may differ by.
ROUNDING_ULPS = 8


def assert_equal_to_rounding(actual: np.ndarray, expected: np.ndarray) -> None:
    """``actual`` is ``expected`` but for rounding: the same shape, NaN in the same places,
    and every other value within :data:`ROUNDING_ULPS` units in the last place of the
    largest magnitude in ``expected`` (any real disagreement is many orders larger); to the
    bit where numpy's arctan2 is the C library's (:data:`BIT_FOR_BIT`)."""
    actual = np.asarray(actual, dtype=float)
    expected = np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, (actual.shape, expected.shape)
    np.testing.assert_array_equal(np.isnan(actual), np.isnan(expected))
    finite = ~np.isnan(expected)
    if not finite.any():
        return
    if BIT_FOR_BIT:
        np.testing.assert_array_equal(actual, expected)
        return
    tolerance = ROUNDING_ULPS * float(np.spacing(np.abs(expected[finite]).max()))
    np.testing.assert_allclose(actual[finite], expected[finite], rtol=0, atol=tolerance)
