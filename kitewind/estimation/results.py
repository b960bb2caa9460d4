"""The estimate: a results object, its table and its files.

The table format (Parquet or CSV plus a JSON summary) is documented in
``docs/results-format.md``; its one reader/writer is :mod:`kitewind.data_formats.results`
(``read_results`` is re-exported here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..data_formats.results import jsonable as _jsonable  # noqa: F401 - re-exported
from ..data_formats.results import (  # noqa: F401 - read_results, write_results re-exported
    read_results,
    write_results,
    write_results_chunked,
)
from ..exceptions import ConfigurationError
from ..model import spec
from ._memory import release_mapped

#: Core state layout q = (x, v, a, w, c_L, c_D, c_u) (paper, section 2), from the spec.
STATE_COLUMNS: tuple[str, ...] = tuple(s.name for s in spec.STATES[:spec.N_CORE])
_IW = spec.I_WIND
#: Units of the state columns in the results table (from the spec; the veer is written in
#: degrees per 100 m, see :func:`results_frame`).
RESULT_STATE_UNITS: dict[str, str] = {**{s.name: s.unit for s in spec.STATES},
                                      "veer": "deg/100 m", "wind_speed_ref_std": "m/s",
                                      "wind_direction_ref_std": "deg"}


def wind_direction_from(
    wind_x: np.ndarray, wind_y: np.ndarray, x_axis_azimuth: float
) -> np.ndarray:
    """Meteorological direction (FROM, clockwise from true north) of a ground-frame wind.

    Parameters
    ----------
    wind_x, wind_y : array
        Horizontal wind in the ground frame (x, y, z up, right-handed). [m/s]
    x_axis_azimuth : float
        True-north azimuth of the ground frame's +x axis. [rad]

    Returns
    -------
    array
        Direction the wind comes from, in [0, 2 pi). [rad]

    Notes
    -----
    A vector at angle ``gamma = atan2(w_y, w_x)`` counter-clockwise from +x points to the
    compass bearing ``beta - gamma`` (``beta`` the +x azimuth); the wind comes from the
    opposite bearing, ``beta - gamma + pi``.
    """
    gamma = np.arctan2(wind_y, wind_x)
    return np.mod(x_axis_azimuth - gamma + math.pi, 2 * math.pi)


def wind_vector_from(speed: np.ndarray | float, direction_from: np.ndarray | float,
                     x_axis_azimuth: float) -> np.ndarray:
    """Inverse of :func:`wind_direction_from`: ground-frame ``(w_x, w_y)``. [m/s]"""
    gamma = x_axis_azimuth - np.asarray(direction_from) + math.pi
    return np.stack([speed * np.cos(gamma), speed * np.sin(gamma)], axis=-1)


@dataclass
class EstimateResult:
    """Estimated states of one log.

    Parameters
    ----------
    time : DatetimeIndex
        Filter clock, UTC, length N.
    mean : ndarray, shape (N, 14)
        State means (smoothed when the smoother ran), columns :data:`STATE_COLUMNS`. [SI]
    std : ndarray, shape (N, 14)
        State standard deviations. [SI]
    nis : ndarray, shape (N,)
        Normalised innovation squared of the forward filter per step. [-]
    dof : ndarray, shape (N,)
        Number of measurement components used per step (NIS degrees of freedom). [-]
    converged : ndarray of bool, shape (N,)
        Whether the wind estimate counts as converged at that step.
    x_axis_azimuth : float
        True-north azimuth of the ground frame's +x axis. [rad]
    summary : dict
        Setup, measurements used, rejections, runtime and other facts of the run.
    filter_mean, filter_std : ndarray, optional
        Forward-filter means and standard deviations when the smoother ran.
    filter_converged : ndarray of bool, optional
        The converged flag of the forward filter's own estimate (it cannot see the future,
        so it converges later than the smoother).
    state_names : tuple of str
        Names of the columns of ``mean``/``std`` (the run's state layout).
    profile : dict or None
        ``{"law", "reference_height", "roughness_length"}`` when the wind state is a
        profile (the wind state is then the wind at the reference height); None for one
        wind for the whole tether sphere.
    """

    time: pd.DatetimeIndex
    mean: np.ndarray
    std: np.ndarray
    nis: np.ndarray
    dof: np.ndarray
    converged: np.ndarray
    x_axis_azimuth: float
    summary: dict[str, Any] = field(default_factory=dict)
    filter_mean: np.ndarray | None = None
    filter_std: np.ndarray | None = None
    filter_converged: np.ndarray | None = None
    state_names: tuple[str, ...] = STATE_COLUMNS
    profile: dict[str, Any] | None = None

    def to_frame(self, *, which: str = "best") -> pd.DataFrame:
        """The results table (``docs/results-format.md``).

        Parameters
        ----------
        which : {"best", "filter"}
            ``best`` is the smoothed estimate when it exists, else the filter's.

        Raises
        ------
        ConfigurationError
            If ``which`` is neither, or is ``filter`` for a smoothed run that did not keep
            the filter's rows (``keep_filter=False``).
        """
        if which not in ("best", "filter"):
            raise ConfigurationError(f"which must be best or filter, not {which!r}")
        if (which == "filter" and self.filter_mean is None
                and self.summary.get("smoothed", False)):
            raise ConfigurationError("this smoothed estimate did not keep the forward "
                                     "filter's rows (estimate with keep_filter=True)")
        mean, std, converged = self.mean, self.std, self.converged
        if which == "filter" and self.filter_mean is not None:
            mean, std = self.filter_mean, self.filter_std
            if self.filter_converged is not None:
                converged = self.filter_converged
        return results_frame(self.time, mean, std, nis=self.nis, converged=converged,
                             x_axis_azimuth=self.x_axis_azimuth, names=self.state_names,
                             profile=self.profile)

    def write(self, path: str | Path, *, rows_per_block: int = 250_000) -> list[Path]:
        """Write the table (``.parquet`` or ``.csv``) and a JSON summary beside it.

        Returns the written paths. The JSON summary is ``<path without suffix>.json``. The
        table is built and written ``rows_per_block`` rows at a time (a Parquet row group
        each), so a day-long log's table is never whole in memory.

        Raises
        ------
        FormatError
            If the suffix is neither ``.parquet`` nor ``.csv``.
        EstimationError
            If the table holds impossible numbers (wind above 80 m/s); nothing is written.
        """
        n = len(self.time)
        step = max(int(rows_per_block), 1)
        if n <= step:
            return write_results(self.to_frame(), self.summary, path,
                                 units=RESULT_STATE_UNITS)
        return write_results_chunked((self._block(k, min(k + step, n))
                                      for k in range(0, n, step)),
                                     self.summary, path, units=RESULT_STATE_UNITS)

    def _block(self, a: int, b: int) -> pd.DataFrame:
        """Rows ``a ≤ k < b`` of :meth:`to_frame` (every column is computed row by row)."""
        frame = results_frame(self.time[a:b], self.mean[a:b], self.std[a:b],
                              nis=self.nis[a:b], converged=self.converged[a:b],
                              x_axis_azimuth=self.x_axis_azimuth, names=self.state_names,
                              profile=self.profile)
        # states kept in a file (a long log's, ``scratch_folder``): the block's pages leave
        # memory once it is built
        release_mapped(self.mean, self.std)
        return frame


def wind_std(mean: np.ndarray, std: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Standard deviations of wind speed [m/s] and direction [deg] from the state's.

    First-order propagation of the ``wind_x``/``wind_y`` deviations, their correlation
    neglected: ``s_U = sqrt((w_x s_x)^2 + (w_y s_y)^2) / U`` and
    ``s_dir = sqrt((w_y s_x)^2 + (w_x s_y)^2) / U^2``.
    """
    wx, wy = mean[:, _IW.start], mean[:, _IW.start + 1]
    sx, sy = std[:, _IW.start], std[:, _IW.start + 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        speed = np.hypot(wx, wy)
        s_speed = np.sqrt((wx * sx) ** 2 + (wy * sy) ** 2) / speed
        s_dir = np.degrees(np.sqrt((wy * sx) ** 2 + (wx * sy) ** 2) / speed**2)
    return s_speed, s_dir


def results_frame(time: pd.DatetimeIndex, mean: np.ndarray, std: np.ndarray, *,
                  nis: np.ndarray, converged: np.ndarray, x_axis_azimuth: float,
                  names: tuple[str, ...] = STATE_COLUMNS,
                  profile: dict[str, Any] | None = None) -> pd.DataFrame:
    """Build the results table from state means and standard deviations.

    Parameters
    ----------
    names : tuple of str
        State names of the columns of ``mean``/``std`` (core layout first).
    profile : dict, optional
        The wind profile (see :class:`EstimateResult`): the wind state is then the wind at
        the reference height, and ``wind_x``, ``wind_y``, ``wind_speed``,
        ``wind_direction`` are the profile evaluated at the kite's height; the reference
        wind and the profile parameters get their own columns.

    Notes
    -----
    Wind speed and direction standard deviations: :func:`wind_std`; at the kite's height,
    first-order through the profile (:mod:`kitewind.wind_profile`), the correlation of the
    reference speed and the shear exponent neglected.
    """
    from ..wind_profile import profile_direction, profile_speed, profile_speed_std

    cols: dict[str, Any] = {"time": pd.DatetimeIndex(time)}
    height = mean[:, spec.I_POSITION.start + 2]
    wx, wy = mean[:, _IW.start], mean[:, _IW.start + 1]
    speed_ref = np.hypot(wx, wy)
    dir_ref = np.degrees(wind_direction_from(wx, wy, x_axis_azimuth))
    s_speed, s_dir = wind_std(mean, std)
    index = {n: j for j, n in enumerate(names)}
    for j, name in enumerate(names):
        if name == "veer":  # rad/m inside, deg per 100 m at the boundary
            cols[name] = np.degrees(mean[:, j]) * 100.0
        else:
            cols[name] = mean[:, j]
    cols["height"] = height
    if profile is None:
        speed, direction, sp_std, dr_std = speed_ref, dir_ref, s_speed, s_dir
        kx, ky = wx, wy
    else:
        z_ref = float(profile["reference_height"])
        law = profile["law"]
        j = index.get("shear_exponent")
        if law == "log":
            shape = np.full(len(height), float(profile["roughness_length"]))
            shape_std = np.zeros(len(height))
        else:
            shape = mean[:, j] if j is not None else np.zeros(len(height))
            shape_std = std[:, j] if j is not None else np.zeros(len(height))
        jv = index.get("veer")
        veer = np.degrees(mean[:, jv]) * 100.0 if jv is not None else np.zeros(len(height))
        veer_std = np.degrees(std[:, jv]) * 100.0 if jv is not None else np.zeros(len(height))
        with np.errstate(invalid="ignore"):
            speed = profile_speed(height, speed_ref, shape, z_ref=z_ref, law=law)
            sp_std = profile_speed_std(height, speed_ref, shape, speed_ref_std=s_speed,
                                       shape_std=shape_std, z_ref=z_ref, law=law)
            direction = profile_direction(height, dir_ref, veer, z_ref=z_ref)
            dr_std = np.hypot(s_dir, veer_std * (height - z_ref) / 100.0)
            factor = np.where(speed_ref > 0, speed / np.where(speed_ref > 0, speed_ref, 1.0),
                              1.0)
            turn = -np.radians(veer) * (height - z_ref) / 100.0
        kx = factor * (np.cos(turn) * wx - np.sin(turn) * wy)
        ky = factor * (np.sin(turn) * wx + np.cos(turn) * wy)
        cols["wind_speed_ref"] = speed_ref
        cols["wind_direction_ref"] = dir_ref
    cols["wind_x"] = kx
    cols["wind_y"] = ky
    cols["wind_speed"] = speed
    cols["wind_direction"] = direction
    for j, name in enumerate(names):
        if name == "veer":
            cols[f"{name}_std"] = np.degrees(std[:, j]) * 100.0
        else:
            cols[f"{name}_std"] = std[:, j]
    cols["wind_speed_std"], cols["wind_direction_std"] = sp_std, dr_std
    if profile is not None:
        cols["wind_speed_ref_std"], cols["wind_direction_ref_std"] = s_speed, s_dir
    cols["nis"] = nis
    cols["converged"] = np.asarray(converged, dtype=bool)
    return pd.DataFrame(cols)


