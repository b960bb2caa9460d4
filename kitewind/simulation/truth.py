"""The raw simulation table every simulator writes, and the truth table derived from it.

A simulator (point-mass :mod:`kitewind.simulation.pointmass`, the rigid-body one) produces one
*raw* table: a :class:`pandas.DataFrame` with a tz-aware UTC :class:`~pandas.DatetimeIndex`
named ``time`` at the simulation output rate and the columns of :data:`RAW_COLUMNS`
(required) and :data:`OPTIONAL_RAW_COLUMNS` (if the simulator knows them). All SI, radians,
ground frame. From it :func:`kitewind.simulation.sensors.sample_sensors` makes a noisy
:class:`~kitewind.data_formats.FlightLog` and :func:`truth_table` the reference an estimate is
scored against.

Raw columns (required)
----------------------
``position_{x,y,z}`` [m], ``velocity_{x,y,z}`` [m/s], ``acceleration_{x,y,z}`` [m/s^2]
    Kite state, ground frame; acceleration is kinematic (gravity not included).
``tether_length`` [m], ``tether_reelout_speed`` [m/s]
    Paid-out length and its rate (negative when reeling in).
``tether_force`` [N]
    True tension at the ground station.
``tether_elevation``, ``tether_azimuth`` [rad]
    True angles of the tether at the ground, ``asin(z/r)`` and ``atan2(y, x)`` of the first
    tether element (point-mass simulator: of the kite).
``airspeed`` [m/s]
    ``|w - v|`` at the kite.
``winch_torque`` [N m]
    Braking torque at the main drum, positive when it opposes reel-out.
``steering_input`` [-]
    -1 (full left) .. 1 (full right).
``wind_x``, ``wind_y`` [m/s], ``wind_speed`` [m/s], ``wind_direction`` [rad]
    Actual (turbulent) horizontal wind at the kite; direction FROM, clockwise from north.
``wind_speed_mean`` [m/s], ``wind_direction_mean`` [rad]
    Turbulence-free wind at the kite's height.
``phase`` [str]
    Controller phase (``"reel-out"``, ``"transition"``, ``"reel-in"``, ``"figure-eight"``).

Optional raw columns
--------------------
``wind_z`` [m/s]; ``c_L``, ``c_D`` [-], ``c_u`` [rad] (the true point-mass coefficients);
``depower_input`` [-]; ``ground_wind_speed`` [m/s], ``ground_wind_direction`` [rad] (wind at
the ground anemometer, needed for the ``anemometer`` stream); a kite with a suspended
control unit (the rigid simulator's KCU topology) adds ``pitot_airspeed`` (``|w - v|`` at
the KCU, where the pitot is; the ``airspeed`` sensor reads it) [m/s], ``kite_distance``
(``|x|`` of the wing) [m] and ``kcu_position_{x,y,z}`` [m].
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..exceptions import MissingColumnError

__all__ = ["OPTIONAL_RAW_COLUMNS", "RAW_COLUMNS", "TRUTH_COLUMNS", "make_raw_table",
           "truth_table", "validate_raw"]

RAW_COLUMNS: tuple[str, ...] = (
    "position_x", "position_y", "position_z",
    "velocity_x", "velocity_y", "velocity_z",
    "acceleration_x", "acceleration_y", "acceleration_z",
    "tether_length", "tether_reelout_speed", "tether_force",
    "tether_elevation", "tether_azimuth",
    "airspeed", "winch_torque", "steering_input",
    "wind_x", "wind_y", "wind_speed", "wind_direction",
    "wind_speed_mean", "wind_direction_mean",
    "phase",
)

OPTIONAL_RAW_COLUMNS: tuple[str, ...] = (
    "wind_z", "c_L", "c_D", "c_u", "depower_input",
    "ground_wind_speed", "ground_wind_direction",
    "pitot_airspeed", "kite_distance", "kcu_position_x", "kcu_position_y", "kcu_position_z",
)

#: Columns of :func:`truth_table`, in order (optional ones only when the raw table has them).
TRUTH_COLUMNS: tuple[str, ...] = (
    "position_x", "position_y", "position_z",
    "velocity_x", "velocity_y", "velocity_z",
    "acceleration_x", "acceleration_y", "acceleration_z",
    "height",
    "wind_x", "wind_y", "wind_z", "wind_speed", "wind_direction",
    "wind_speed_mean", "wind_direction_mean",
    "tether_force", "tether_length", "tether_reelout_speed", "airspeed",
    "c_L", "c_D", "c_u",
    "kite_distance", "kcu_position_x", "kcu_position_y", "kcu_position_z",
    "phase",
)


def make_raw_table(times: np.ndarray, columns: dict[str, np.ndarray], *,
                   start: pd.Timestamp | str) -> pd.DataFrame:
    """Assemble a raw simulation table.

    Parameters
    ----------
    times : array, shape (k,)
        Sample times since the simulation start. [s]
    columns : dict of str to array
        Column name to values (shape (k,)); must contain :data:`RAW_COLUMNS`.
    start : Timestamp or str
        UTC time of ``t = 0`` (naive values are taken as UTC).

    Returns
    -------
    DataFrame
        Indexed by a tz-aware UTC ``DatetimeIndex`` named ``time`` (ns).

    Raises
    ------
    MissingColumnError
        If a required column is absent.
    """
    start_ts = pd.Timestamp(start)
    start_ts = start_ts.tz_localize("UTC") if start_ts.tz is None else start_ts.tz_convert("UTC")
    offsets = pd.to_timedelta(np.round(np.asarray(times, dtype=float) * 1e9).astype(np.int64),
                              unit="ns")
    index = pd.DatetimeIndex(start_ts + offsets, name="time").as_unit("ns")
    order = [c for c in RAW_COLUMNS if c in columns] + [
        c for c in columns if c not in RAW_COLUMNS]
    frame = pd.DataFrame({c: columns[c] for c in order}, index=index)
    validate_raw(frame)
    return frame


def validate_raw(raw: pd.DataFrame) -> None:
    """Check that a raw table has the required columns and a UTC index.

    Raises
    ------
    MissingColumnError
        If a column of :data:`RAW_COLUMNS` is absent.
    ValueError
        If the index is not a tz-aware DatetimeIndex.
    """
    missing = [c for c in RAW_COLUMNS if c not in raw.columns]
    if missing:
        raise MissingColumnError(f"raw simulation table lacks column(s) {missing}")
    if not isinstance(raw.index, pd.DatetimeIndex) or raw.index.tz is None:
        raise ValueError("raw simulation table needs a tz-aware UTC DatetimeIndex")


def truth_table(raw: pd.DataFrame) -> pd.DataFrame:
    """The reference an estimate is scored against, from a raw simulation table.

    Parameters
    ----------
    raw : DataFrame
        Raw simulation table (see the module docstring).

    Returns
    -------
    DataFrame
        Same UTC index; columns :data:`TRUTH_COLUMNS` that the raw table provides: the true
        kite position, velocity, acceleration [SI, ground frame], ``height`` (= ``position_z``)
        [m], the actual wind at the kite ``wind_x``, ``wind_y`` (``wind_z``) [m/s],
        ``wind_speed`` [m/s] and ``wind_direction`` [rad, FROM, clockwise from north], the
        turbulence-free ``wind_speed_mean`` and ``wind_direction_mean``, the tether tension at
        the ground, tether length, reel-out speed, airspeed, the true point-mass coefficients
        ``c_L``, ``c_D``, ``c_u`` (point-mass simulator only), the KCU topology's
        ``kite_distance`` and ``kcu_position_{x,y,z}`` [m] and the controller ``phase``.
        Angles stay in radians (the results file shows degrees; convert when comparing).

    Raises
    ------
    MissingColumnError
        If a required raw column is absent.
    """
    validate_raw(raw)
    out = {}
    for name in TRUTH_COLUMNS:
        if name == "height":
            out[name] = raw["position_z"].to_numpy()
        elif name in raw.columns:
            out[name] = raw[name].to_numpy()
    frame = pd.DataFrame(out, index=raw.index.copy())
    frame.index.name = "time"
    return frame
