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


def _whole_array_flags(mean, std, *, speed_std, direction_std, nis, dof, window,
                       max_nis_per_dof, downwind_window, max_downwind_angle):
    """The flags computed over the whole series at once (the form before the blocks)."""
    from kitewind.estimation.results import wind_std

    iw, x0 = spec.I_WIND.start, spec.I_POSITION.start
    wx, wy = mean[:, iw], mean[:, iw + 1]
    s_speed, s_dir = wind_std(mean, std)
    ok = (s_speed < speed_std) & (s_dir < direction_std)
    ok &= np.isfinite(wx) & (mean[:, x0 + 2] > 0.0)
    cos_max = np.cos(np.radians(max_downwind_angle))
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = np.hypot(mean[:, x0], mean[:, x0 + 1])
        ex = _by_index(np.nan_to_num(mean[:, x0] / rho).astype(float), downwind_window)
        ey = _by_index(np.nan_to_num(mean[:, x0 + 1] / rho).astype(float), downwind_window)
        ok &= ~(ex * wx + ey * wy < cos_max * np.hypot(ex, ey) * np.hypot(wx, wy))
        num = _by_index(np.nan_to_num(nis), window)
        den = _by_index(dof.astype(float), window)
        ok &= ~(num / den > max_nis_per_dof)
    return ok


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("block_rows", [1, 7, 64, 1 << 16])
def test_the_blocks_give_the_whole_series_flags(monkeypatch, dtype, block_rows):
    # a long log's flags are computed in blocks of rows, with windows that reach across
    # them; every flag is the one of the whole-series computation, near every threshold
    import kitewind.estimation.converged as converged

    monkeypatch.setattr(converged, "BLOCK_ROWS", block_rows)
    rng = np.random.default_rng(3)
    n = 1000
    mean = rng.normal(size=(n, spec.N_CORE))
    x0, w = spec.I_POSITION.start, spec.I_WIND.start
    mean[:, x0:x0 + 2] = 200.0 * rng.normal(size=(n, 2)) + [150.0, 0.0]
    mean[:, x0 + 2] = rng.normal(50.0, 60.0, n)  # some below the ground
    mean[:, w:w + 2] = rng.normal([6.0, 0.0], 4.0, (n, 2))
    mean[rng.random(n) < 0.02, w] = np.nan
    std = np.abs(rng.normal(0.3, 0.2, (n, spec.N_CORE)))
    nis = rng.chisquare(3, n) * rng.uniform(0.5, 2.5, n)
    nis[rng.random(n) < 0.05] = np.nan
    dof = rng.integers(0, 4, n)
    args = dict(speed_std=0.5, direction_std=5.0, nis=nis, dof=dof, window=13,
                max_nis_per_dof=2.0, downwind_window=101, max_downwind_angle=45.0)
    mean, std = mean.astype(dtype), std.astype(dtype)
    got = converged.converged_flags(mean, std, **args)
    ref = _whole_array_flags(mean, std, **args)
    assert 0.05 < ref.mean() < 0.95  # the thresholds cut through the series
    np.testing.assert_array_equal(got, ref)
