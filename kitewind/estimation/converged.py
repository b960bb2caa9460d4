"""Which steps of an estimate count as converged (O(n) moving windows)."""

from __future__ import annotations

import numpy as np

from ..model import spec
from .results import wind_std

__all__ = ["MAX_DOWNWIND_ANGLE", "converged_flags", "moving_sum"]

_IW = spec.I_WIND.start

#: A pumping kite's mean course over ten minutes lies near the wind's direction (within
#: 16 deg on the real 2019 flight, 9 deg on the simulated logs checked; the traction falls
#: as the cube of the cosine of that angle), so a wind further from it than this is a wrong
#: solution.
#: [deg]
MAX_DOWNWIND_ANGLE = 45.0


def moving_sum(values: np.ndarray, window: int) -> np.ndarray:
    """Centred moving sum, equal to ``np.convolve(values, np.ones(window), "same")``.

    O(n) by cumulative sums instead of O(n window). The window covers
    ``values[i - window // 2 : i + (window - 1) // 2 + 1]``, clipped at the ends.
    """
    v = np.asarray(values, dtype=float)
    n = v.size
    w = max(int(window), 1)
    if w > n:  # np.convolve "same" returns max(n, w) samples: keep n, as the callers do
        w = n
    c = np.empty(n + 1)
    c[0] = 0.0
    np.cumsum(v, out=c[1:])
    # out[i] = c[min(i + h, n)] - c[max(i - lo, 0)], by slices: no index arrays (three int64
    # arrays and two gathered copies per call, 0.14 GB on a 10-hour, 100 Hz day)
    h, lo = (w - 1) // 2 + 1, w // 2
    k = max(n - h + 1, 0)  # the ticks whose window ends inside the series
    out = np.empty(n)
    out[:k] = c[h:h + k]
    out[k:] = c[n]
    out[lo:] -= c[:n - lo]  # the first lo ticks' windows start at c[0] = 0
    return out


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
    """
    wx, wy = mean[:, _IW], mean[:, _IW + 1]
    s_speed, s_dir = wind_std(mean, std)
    ok = (s_speed < speed_std) & (s_dir < direction_std)
    ok &= np.isfinite(wx) & (mean[:, spec.I_POSITION.start + 2] > 0.0)
    # the kite flies downwind of the station: a wind more than max_downwind_angle from the
    # kite's mean horizontal direction over the window is a wrong solution, however
    # confident (seen on rigid-body logs at 6 m/s: reversed once; 65-80 deg off for a
    # minute after a start-up transient, which a 90 deg bound let through)
    x0 = spec.I_POSITION.start
    cos_max = np.cos(np.radians(max_downwind_angle))
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = np.hypot(mean[:, x0], mean[:, x0 + 1])
        ex = moving_sum(np.nan_to_num(mean[:, x0] / rho), downwind_window)
        ey = moving_sum(np.nan_to_num(mean[:, x0 + 1] / rho), downwind_window)
        ok &= ~(ex * wx + ey * wy < cos_max * np.hypot(ex, ey) * np.hypot(wx, wy))
    if nis is not None and dof is not None:
        num = moving_sum(np.nan_to_num(nis), window)
        den = moving_sum(dof.astype(float), window)
        with np.errstate(invalid="ignore", divide="ignore"):
            ok &= ~(num / den > max_nis_per_dof)
    return ok
