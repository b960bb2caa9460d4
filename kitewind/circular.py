"""Circular statistics shared by every part (directions in degrees at the boundaries).

Averages of direction are vector means; differences are wrapped to (-180, 180].
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd


def wrap_degrees(angle: np.ndarray | pd.Series | float) -> np.ndarray:
    """Wrap angles to (−180, 180]. [deg]"""
    a = np.asarray(angle, dtype=float)
    wrapped = np.mod(a + 180.0, 360.0) - 180.0
    return np.where(wrapped == -180.0, 180.0, wrapped)


def wrap_radians(angle: np.ndarray | float) -> np.ndarray:
    """Wrap angles to [−π, π). [rad]"""
    return np.mod(np.asarray(angle, dtype=float) + math.pi, 2.0 * math.pi) - math.pi


def vector_mean_direction(
    direction: np.ndarray | pd.Series, speed: np.ndarray | pd.Series | None = None
) -> float:
    """Direction of the mean wind vector (circular mean), in degrees [0, 360).

    Parameters
    ----------
    direction : array
        Directions, FROM, clockwise from north. [deg]
    speed : array, optional
        Speeds weighting each direction (mean of the wind vectors); unit vectors if omitted.
        [m/s]

    Returns
    -------
    float
        NaN when no finite sample exists or the mean vector vanishes. [deg]
    """
    d = np.deg2rad(np.asarray(direction, dtype=float))
    w = np.ones_like(d) if speed is None else np.asarray(speed, dtype=float)
    ok = np.isfinite(d) & np.isfinite(w)
    if not ok.any():
        return math.nan
    s, c = np.mean(w[ok] * np.sin(d[ok])), np.mean(w[ok] * np.cos(d[ok]))
    if math.hypot(s, c) < 1e-12:
        return math.nan
    return float(np.mod(np.rad2deg(np.arctan2(s, c)), 360.0))
