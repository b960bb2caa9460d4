"""``moving_sum``: the centred moving sum of ``converged_flags``, O(n) and without index arrays."""

from __future__ import annotations

import numpy as np
import pytest

from kitewind.estimation.converged import moving_sum


def _by_index(values: np.ndarray, window: int) -> np.ndarray:
    """The same cumulative-sum formula with explicit index arrays (the reference)."""
    n = values.size
    w = min(max(window, 1), n)
    c = np.concatenate([[0.0], np.cumsum(values)])
    i = np.arange(n)
    return c[np.minimum(i + (w - 1) // 2 + 1, n)] - c[np.maximum(i - w // 2, 0)]


@pytest.mark.parametrize("n", [1, 2, 7, 100, 1001])
@pytest.mark.parametrize("window", [1, 2, 3, 10, 99, 100, 101, 5000])
def test_moving_sum_is_the_centred_window_sum(n, window):
    values = np.random.default_rng(n * 7919 + window).normal(size=n)
    got = moving_sum(values, window)
    assert got.shape == (n,)
    # the same arithmetic as the index formula, to the bit
    np.testing.assert_array_equal(got, _by_index(values, window))
    # and the sum np.convolve "same" takes (clipped to n samples when the window is longer)
    ref = np.convolve(values, np.ones(min(window, n)), "same")
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * max(1.0, np.abs(values).sum()))


def test_moving_sum_of_integers_counts_exactly():
    dof = np.array([0, 3, 3, 0, 2, 2, 2, 0], dtype=np.int64)
    np.testing.assert_array_equal(moving_sum(dof, 3), [3.0, 6.0, 6.0, 5.0, 4.0, 6.0, 4.0, 2.0])
