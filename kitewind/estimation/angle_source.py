"""Where a log's tether angles come from, when the log does not say.

The estimator models a ground angle sensor's angles (the line's tangent at the ground,
which sags below the kite and lags behind it) differently from angles computed from the
kite's own GPS position (the chord to the kite; :func:`kitewind.model.pack_parameters`).
Readers record which in ``log.metadata["tether_angle_source"]`` (the Kitepower reader and
the simulator do). A log that does not say, and that has both the angles and the kite's
GPS position, tells by itself: angles from the GPS position are the chord to within its
noise, in the median over the flight; a ground sensor's sit below it by the line's sag
(degrees on a pumping kite: 3.4° ± 2.5° on the rigid simulator, docs/validation.md).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from ..circular import wrap_radians
from ..data_formats.flightlog import FlightLog

__all__ = ["CHORD_TOLERANCE", "angle_source", "detect_angle_source"]

#: Largest median difference between the tether angles and the chord to the GPS position
#: (elevation and azimuth each) taken as angles computed from that position. [rad]
CHORD_TOLERANCE = math.radians(0.5)

#: Fewest matched samples for a verdict. [-]
_MIN_SAMPLES = 100


def _series(log: FlightLog, name: str) -> pd.Series | None:
    try:
        s = log.column(name)
    except KeyError:
        return None
    s = s[~s.index.duplicated()].dropna()
    return s if len(s) else None


def detect_angle_source(log: FlightLog, *, min_height: float = 20.0,
                        tolerance: float = CHORD_TOLERANCE) -> dict[str, Any] | None:
    """Whether the log's tether angles are the chord to its GPS position, from the data.

    Pairs each GPS position (above ``min_height``) with the tether angles logged within
    50 ms of it and takes the medians of the differences.

    Returns
    -------
    dict or None
        ``source`` (``"chord"`` when both medians are within ``tolerance``, else
        ``"ground"``), ``elevation_minus_chord_deg`` and ``azimuth_minus_chord_deg`` (the
        medians) and ``samples``; ``None`` when the log lacks the angles or the GPS
        position, or has fewer than 100 pairs.
    """
    names = ("tether_elevation", "tether_azimuth", "gps_position_x", "gps_position_y",
             "gps_position_z")
    series = {n: _series(log, n) for n in names}
    if any(s is None for s in series.values()):
        return None
    gps = pd.concat({n: series[n] for n in names[2:]}, axis=1).dropna()
    gps = gps[gps["gps_position_z"] > min_height]
    if len(gps) < _MIN_SAMPLES:
        return None
    tol = pd.Timedelta("50ms")
    el = series["tether_elevation"].sort_index().reindex(gps.index, method="nearest",
                                                         tolerance=tol)
    az = series["tether_azimuth"].sort_index().reindex(gps.index, method="nearest",
                                                       tolerance=tol)
    x, y, z = (gps[c].to_numpy(float) for c in names[2:])
    r = np.sqrt(x * x + y * y + z * z)
    d_el = el.to_numpy(float) - np.arcsin(np.clip(z / r, -1.0, 1.0))
    d_az = wrap_radians(az.to_numpy(float) - np.arctan2(y, x))
    ok = np.isfinite(d_el) & np.isfinite(d_az)
    if ok.sum() < _MIN_SAMPLES:
        return None
    m_el, m_az = float(np.median(d_el[ok])), float(np.median(d_az[ok]))
    chord = abs(m_el) <= tolerance and abs(m_az) <= tolerance
    return {"source": "chord" if chord else "ground",
            "elevation_minus_chord_deg": math.degrees(m_el),
            "azimuth_minus_chord_deg": math.degrees(m_az),
            "samples": int(ok.sum())}


def angle_source(log: FlightLog) -> dict[str, Any]:
    """Where the log's tether angles come from, as the estimator decides it.

    The log's ``tether_angle_source`` metadata when it has it; else its data
    (:func:`detect_angle_source`); else, with no GPS position to tell, a ground sensor.

    Returns
    -------
    dict
        ``from`` (which of the three) and ``source`` (the metadata's value, or ``"chord"``
        or ``"ground"``), with :func:`detect_angle_source`'s medians when the data told.
    """
    given = log.metadata.get("tether_angle_source")
    if given is not None:
        return {"from": "log metadata", "source": str(given)}
    found = detect_angle_source(log)
    if found is not None:
        return {"from": "the data (the angles against the chord to the GPS position)",
                **found}
    return {"from": "assumed (the log does not say, and has no GPS position to tell)",
            "source": "ground"}
