"""``converged_flags`` and its centred moving sum (O(n), without index arrays)."""

from __future__ import annotations

import numpy as np
import pytest

from kitewind.estimation.converged import MAX_DOWNWIND_ANGLE, converged_flags, moving_sum
from kitewind.model import spec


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


@pytest.mark.parametrize("angle, expected", [(0.0, True), (40.0, True), (-40.0, True),
                                             (50.0, False), (-50.0, False), (100.0, False),
                                             (180.0, False)])
def test_a_wind_far_from_the_kites_mean_course_is_not_converged(angle, expected):
    # the kite flies figure eights (+-25 deg) about the x axis; a confident wind that blows
    # more than MAX_DOWNWIND_ANGLE from there is a wrong solution (a 90 deg bound let a wind
    # 65-80 deg off through after a start-up transient on a 6 m/s rigid-body log)
    assert MAX_DOWNWIND_ANGLE == 45.0
    n = 200
    mean = np.zeros((n, spec.N_CORE))
    std = np.full((n, spec.N_CORE), 0.01)
    az = np.radians(25.0) * np.sin(np.linspace(0.0, 8.0 * np.pi, n))
    x = spec.I_POSITION.start
    mean[:, x] = 200.0 * np.cos(az)
    mean[:, x + 1] = 200.0 * np.sin(az)
    mean[:, x + 2] = 100.0
    w = spec.I_WIND.start
    mean[:, w] = 8.0 * np.cos(np.radians(angle))
    mean[:, w + 1] = 8.0 * np.sin(np.radians(angle))
    ok = converged_flags(mean, std, speed_std=1.0, direction_std=10.0, downwind_window=n)
    assert bool(np.all(ok)) is expected and bool(np.any(ok)) is expected
