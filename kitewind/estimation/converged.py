"""Which steps of an estimate count as converged (O(n) moving windows)."""

from __future__ import annotations

import numpy as np

from ..model import spec
from .results import wind_std

__all__ = ["BLOCK_ROWS", "MAX_DOWNWIND_ANGLE", "converged_flags", "moving_sum"]

_IW = spec.I_WIND.start

#: A pumping kite's mean course over ten minutes lies near the wind's direction (within
#: 16 deg on the real 2019 flight, 9 deg on the simulated logs checked; the traction falls
#: as the cube of the cosine of that angle), so a wind further from it than this is a wrong
#: solution.
#: [deg]
MAX_DOWNWIND_ANGLE = 45.0


#: Rows per block of :func:`converged_flags` (its temporaries are a block's, not the log's:
#: about a dozen float arrays of the log's length before, 0.3 GB on a 10-hour, 100 Hz day).
BLOCK_ROWS = 1 << 16


def moving_sum(values: np.ndarray, window: int) -> np.ndarray:
    """Centred moving sum, equal to ``np.convolve(values, np.ones(window), "same")``.

    O(n) by cumulative sums instead of O(n window). The window covers
    ``values[i - window // 2 : i + (window - 1) // 2 + 1]``, clipped at the ends.
    """
    v = np.asarray(values, dtype=float)
    c = _prefix_sums([v[:, None]], v.size, 1)
    return _window_sums(c, window, 0, v.size)[:, 0]


def _prefix_sums(blocks, n: int, k: int) -> np.ndarray:
    """Prefix sums of ``k`` series given as consecutive row blocks of shape ``(m, k)``.

    ``c[0] = 0`` and ``c[j] = values[0] + ... + values[j - 1]``, shape ``(n + 1, k)``.
    Summed in order, each block continuing from the last total: the same bits as one
    ``np.cumsum`` over each whole series.
    """
    c = np.zeros((n + 1, k))
    pos = 0
    for part in blocks:
        m = len(part)
        c[pos + 1:pos + 1 + m] = part
        np.cumsum(c[pos:pos + 1 + m], axis=0, out=c[pos:pos + 1 + m])
        pos += m
    if pos != n:
        raise ValueError(f"the blocks hold {pos} rows, not {n}")
    return c


def _window_sums(c: np.ndarray, window: int, a: int, b: int) -> np.ndarray:
    """Rows ``a:b`` of the centred moving sums whose prefix sums are ``c``."""
    n = c.shape[0] - 1
    w = min(max(int(window), 1), max(n, 1))
    h, lo = (w - 1) // 2 + 1, w // 2  # the window's reach ahead and behind
    i = np.arange(a, b)
    # out[i] = c[min(i + h, n)] - c[max(i - lo, 0)]; c[0] = 0, so the first lo rows subtract
    # nothing (the same arithmetic as the one-array form, to the bit)
    return c[np.minimum(i + h, n)] - c[np.maximum(i - lo, 0)]


def _blocks(n: int):
    rows = max(int(BLOCK_ROWS), 1)
    return ((a, min(a + rows, n)) for a in range(0, n, rows))


def converged_flags(mean: np.ndarray, std: np.ndarray, *, speed_std: float,
                    direction_std: float, nis: np.ndarray | None = None,
                    dof: np.ndarray | None = None, window: int = 1,
                    max_nis_per_dof: float = 5.0, downwind_window: int = 1,
                    max_downwind_angle: float = MAX_DOWNWIND_ANGLE) -> np.ndarray:
    """Steps that count as converged.

    The wind standard deviations are below the thresholds ([m/s], [deg]), the kite is above
    the ground and downwind of the station (its mean horizontal direction over
    ``downwind_window`` steps within ``max_downwind_angle`` [deg] of the wind's), and
    (when ``nis``/``dof`` are given) the filter is healthy: its NIS per degree of freedom
    summed over ``window`` steps is below ``max_nis_per_dof``. A diverged filter can be
    confident; only the innovations and the physics tell.

    Parameters
    ----------
    mean, std : ndarray, shape (N, n)
        State means and standard deviations (core layout first). [SI]

    Notes
    -----
    Computed in blocks of :data:`BLOCK_ROWS` rows: besides the result, only the moving
    sums' prefix sums (one float per row and series) are as long as the log.
    """
    n = mean.shape[0]
    x0 = spec.I_POSITION.start
    cos_max = np.cos(np.radians(max_downwind_angle))

    def course(a: int, b: int) -> np.ndarray:
        with np.errstate(invalid="ignore", divide="ignore"):
            xy = mean[a:b, x0:x0 + 2]
            return np.nan_to_num(xy / np.hypot(xy[:, :1], xy[:, 1:]))

    # the kite's horizontal direction summed over the downwind window; the NIS and its
    # degrees of freedom over the health window
    c_course = _prefix_sums((course(a, b) for a, b in _blocks(n)), n, 2)
    c_nis = None
    if nis is not None and dof is not None:
        c_nis = _prefix_sums((np.column_stack([np.nan_to_num(np.asarray(nis[a:b], dtype=float)),
                                               np.asarray(dof[a:b], dtype=float)])
                              for a, b in _blocks(n)), n, 2)

    ok = np.empty(n, dtype=bool)
    for a, b in _blocks(n):
        m = mean[a:b]
        wx, wy = m[:, _IW], m[:, _IW + 1]
        s_speed, s_dir = wind_std(m, std[a:b])
        blk = (s_speed < speed_std) & (s_dir < direction_std)
        blk &= np.isfinite(wx) & (m[:, x0 + 2] > 0.0)
        # the kite flies downwind of the station: a wind more than max_downwind_angle from
        # the kite's mean horizontal direction over the window is a wrong solution, however
        # confident (seen on rigid-body logs at 6 m/s: reversed once; 65-80 deg off for a
        # minute after a start-up transient, which a 90 deg bound let through)
        ex, ey = _window_sums(c_course, downwind_window, a, b).T
        with np.errstate(invalid="ignore", divide="ignore"):
            blk &= ~(ex * wx + ey * wy < cos_max * np.hypot(ex, ey) * np.hypot(wx, wy))
            if c_nis is not None:
                num, den = _window_sums(c_nis, window, a, b).T
                blk &= ~(num / den > max_nis_per_dof)
        ok[a:b] = blk
    return ok
