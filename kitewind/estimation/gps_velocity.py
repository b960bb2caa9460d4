"""The GPS velocity's constant offset from its own track.

A kite's GPS log holds a position and a velocity, often both outputs of the receiver's or
the autopilot's own filter. Whatever they come from, the positions integrate the true
velocity: over a window, ``p(t) - p(t0) = int (v - b) dt`` for a velocity that reads ``b``
too much. On the 2019 Kitepower flight ``kite_0``'s velocity reads (+0.29, +0.02, -0.03)
m/s (east, north, up) more than its track, the same within 0.03 m/s in each of the 87
pumping cycles and in every flight phase, while the track's radial speed matches the drum's
reel-out speed to 0.001 m/s. Fed to the filter as it is, the offset leaves the velocity
states between the two and the wing's radial-speed state absorbs its radial part
(docs/validation.md).

:func:`velocity_bias` estimates the offset per window from the track and the velocity, and
the estimator subtracts it from the velocity channel where it is significant. On a log
whose velocity agrees with its track (every simulated log) nothing is subtracted.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.stats import t as student_t

__all__ = ["VelocityBias", "velocity_bias"]

#: Length of one window of the estimate. [s]
WINDOW_SECONDS = 60.0
#: Longest gap between GPS samples a window may hold. [s]
MAX_GAP_SECONDS = 1.0
#: Fewest usable windows for an estimate. [-]
MIN_WINDOWS = 3
#: A component is subtracted when the median over the windows differs from zero at this
#: two-sided significance (Student's t on the windows' spread: three standard errors of a
#: normal distribution, more with few windows). [-]
SIGNIFICANCE = 0.0027


@dataclass(frozen=True)
class VelocityBias:
    """The velocity's offset from the track, per ground-frame axis (x, y, z).

    Attributes
    ----------
    bias : ndarray, shape (3,)
        Median over the windows of what the velocity reads more than the track. [m/s]
    standard_error : ndarray, shape (3,)
        Standard error of that median (from the windows' spread). [m/s]
    applied : ndarray, shape (3,)
        What is subtracted from the velocity: ``bias`` where it is significant, else 0. [m/s]
    windows : int
        Windows used (GPS samples with no gap over ``MAX_GAP_SECONDS``).
    window_s : float
        Window length. [s]
    """

    bias: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    standard_error: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    applied: np.ndarray = field(default_factory=lambda: np.zeros(3))
    windows: int = 0
    window_s: float = WINDOW_SECONDS

    def to_dict(self) -> dict:
        """JSON-ready summary (NaN as None)."""
        def clean(a):
            return [round(float(v), 4) if np.isfinite(v) else None for v in a]
        return {"bias_m_s": clean(self.bias), "standard_error_m_s": clean(self.standard_error),
                "applied_m_s": clean(self.applied), "windows": int(self.windows),
                "window_s": float(self.window_s)}


def velocity_bias(position: np.ndarray, velocity: np.ndarray, dt: float, *,
                  window_s: float = WINDOW_SECONDS, min_windows: int = MIN_WINDOWS,
                  significance: float = SIGNIFICANCE) -> VelocityBias:
    """Estimate the velocity's constant offset from the track.

    In each window whose GPS samples leave no gap over :data:`MAX_GAP_SECONDS`, the track
    minus the velocity's running integral, ``p(t) - int_t0^t v dt = p(t0) - b (t - t0)``
    plus noise, is fitted with a straight line: ``b`` is minus its slope. Every sample
    enters, so white position noise averages out (a 3 m position noise at 10 Hz costs about
    0.007 m/s per 60-s window); white velocity noise costs its own standard error of the
    mean. The windows' median and its standard error (``1.2533 * std / sqrt(n)``) give the
    estimate. The arrays are read a window at a time (no copy of a long log's columns).

    Parameters
    ----------
    position, velocity : ndarray, shape (N, 3)
        GPS position [m] and velocity [m/s] on a uniform clock, NaN where missing.
    dt : float
        Clock step. [s]
    window_s : float
        Window length. [s]
    min_windows : int
        Fewest usable windows for an estimate (else ``bias`` is NaN, nothing applied).
    significance : float
        Two-sided significance at which a component is applied (Student's t with one
        degree of freedom less than the windows).

    Returns
    -------
    VelocityBias
    """
    position = np.asanyarray(position)
    velocity = np.asanyarray(velocity)
    if position.shape != velocity.shape or position.ndim != 2 or position.shape[1] != 3:
        raise ValueError("position and velocity must both have shape (N, 3)")
    if not dt > 0.0:
        raise ValueError(f"dt must be positive, got {dt!r}")
    w = int(round(window_s / dt))
    if w < 10:
        raise ValueError(f"a {window_s:g}-s window holds fewer than 10 samples at dt={dt:g} s")
    out = VelocityBias(window_s=float(window_s))
    n = position.shape[0] // w
    if n < min_windows:
        return out
    max_gap = max(int(round(MAX_GAP_SECONDS / dt)), 1)
    estimates = []
    for k in range(n):
        sl = slice(k * w, (k + 1) * w)
        p_w = np.asarray(position[sl], dtype=np.float64)
        v_w = np.asarray(velocity[sl], dtype=np.float64)
        idx = np.flatnonzero(np.isfinite(p_w).all(axis=1) & np.isfinite(v_w).all(axis=1))
        # a GPS slower than the clock leaves NaN between its samples: integrate over the
        # samples, but only across short gaps
        if (idx.size < 10 or idx[0] > max_gap or idx[-1] < w - 1 - max_gap
                or np.max(np.diff(idx)) > max_gap):
            continue
        t = idx * dt
        v = v_w[idx]
        integral = np.zeros_like(v)
        integral[1:] = np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t)[:, None], axis=0)
        y = p_w[idx] - integral
        tc = t - t.mean()
        slope = (tc @ (y - y.mean(axis=0))) / float(tc @ tc)
        estimates.append(-slope)
    if len(estimates) < min_windows:
        return replace(out, windows=len(estimates))
    e = np.asarray(estimates)
    bias = np.median(e, axis=0)
    se = 1.2533 * np.std(e, axis=0, ddof=1) / np.sqrt(len(e))
    critical = float(student_t.ppf(1.0 - 0.5 * significance, len(e) - 1))
    applied = np.where(np.abs(bias) > critical * se, bias, 0.0)
    return VelocityBias(bias=bias, standard_error=se, applied=applied, windows=len(e),
                        window_s=float(window_s))

