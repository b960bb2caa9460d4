"""Simulated WINDCUBE v2 ground lidar: ten-minute ``.sta`` statistics from a wind field.

Measurement model
-----------------
A WINDCUBE v2 profiles with four beams 28 deg from the vertical toward north, east, south
and west, one beam per second (Doppler-beam swinging). At every height the simulated lidar
samples the :class:`~kitewind.simulation.wind.WindField` at the four beam points
``p = (h tan 28 deg) e_beam + h e_z`` at successive seconds, adds the lidar's radial-velocity
noise (default 0.1 m/s) to the radial speeds, and reconstructs one horizontal and vertical
wind vector per four-second scan (so the spatial averaging over a cone of radius
``0.53 h`` and the time offset between beams are in the data, as in a real DBS lidar). A
scan is *available* with a probability that falls with height (clear-air carrier-to-noise
ratio), default 100 % up to 150 m, then linearly to 80 % at 300 m; ten-minute rows with
less than ``minimum_availability`` (default 50 %) are written as ``NaN``, as the instrument
does. CNR is modelled as ``-8 dB - 0.035 dB/m * h`` plus noise.

Ten-minute statistics per height: scalar mean, standard deviation ("dispersion"), minimum
and maximum of the horizontal speed; vector-mean direction (FROM, deg clockwise from north);
mean and standard deviation of the vertical wind; mean and minimum CNR; Doppler spectral
broadening; data availability in percent. Stamps are interval ENDS ``YYYY/MM/DD HH:MM``.

File layout
-----------
As the real v2 files in ``shared/data/windcube`` (``WLS7-164``): ISO-8859-1 (latin-1),
``HeaderSize=N`` then ``N`` header lines (identification, ``timezone=UTC+0``, the
``Windcube Parameters`` block with ``ScanAngle (deg)=28.000`` and ``Altitudes (m)=`` with
tab-separated heights), one tab-separated column-name line, then one line per interval; each
height block ends with an empty column and every line with a tab.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..data_formats.flightlog import Site
from ..exceptions import ConfigurationError
from .wind import WindField

__all__ = ["LIDAR_COLUMNS", "lidar_statistics", "sta_text", "write_sta"]

ENCODING = "latin-1"
SCAN_ANGLE = math.radians(28.0)
INTERVAL = 600.0
BEAM_AZIMUTHS = (0.0, math.pi / 2, math.pi, 3 * math.pi / 2)  # N, E, S, W (true)

#: Per-height column names, as in the real v2 files (``°`` is latin-1 0xB0).
LIDAR_COLUMNS: tuple[tuple[str, str], ...] = (
    ("speed", "Wind Speed (m/s)"),
    ("speed_std", "Wind Speed Dispersion (m/s)"),
    ("speed_min", "Wind Speed min (m/s)"),
    ("speed_max", "Wind Speed max (m/s)"),
    ("direction", "Wind Direction (\u00b0)"),
    ("z_wind", "Z-wind (m/s)"),
    ("z_wind_std", "Z-wind Dispersion (m/s)"),
    ("cnr", "CNR (dB)"),
    ("cnr_min", "CNR min (dB)"),
    ("doppler_broadening", "Dopp Spect Broad (m/s)"),
    ("availability", "Data Availability (%)"),
)

_FORMATS = {"speed": "{:.2f}", "speed_std": "{:.2f}", "speed_min": "{:.2f}",
            "speed_max": "{:.2f}", "direction": "{:.1f}", "z_wind": "{:.2f}",
            "z_wind_std": "{:.2f}", "cnr": "{:.1f}", "cnr_min": "{:.1f}",
            "doppler_broadening": "{:.2f}", "availability": "{:.0f}"}


def _availability(heights: np.ndarray, full_to: float, at_300: float) -> np.ndarray:
    frac = np.clip((heights - full_to) / max(300.0 - full_to, 1e-9), 0.0, None)
    return np.clip(1.0 - frac * (1.0 - at_300), 0.0, 1.0)


def lidar_statistics(wind: WindField, *, duration: float, heights: tuple[float, ...] |
                     np.ndarray, start: str | pd.Timestamp, seed: int = 0,
                     position: tuple[float, float] = (0.0, 0.0),
                     radial_noise: float = 0.1,
                     availability: tuple[float, float] = (150.0, 0.8),
                     minimum_availability: float = 0.5) -> pd.DataFrame:
    """Ten-minute statistics a WINDCUBE v2 would record in ``wind``.

    Parameters
    ----------
    wind : WindField
        Wind field; its ``x_axis_azimuth`` orients the ground frame. Time 0 of the field is
        ``start``.
    duration : float
        Length of the record; only complete ten-minute intervals are returned. [s]
    heights : sequence of float
        Measurement heights above the lidar. [m]
    start : str or Timestamp
        UTC time of ``t = 0``.
    seed : int
        Seed of the lidar's noise and availability.
    position : tuple of 2 floats
        Lidar position in the ground frame (``x``, ``y``). [m]
    radial_noise : float
        Standard deviation of the radial-velocity noise. [m/s]
    availability : tuple of 2 floats
        Height up to which every scan is available [m], and the availability at 300 m [-].
    minimum_availability : float
        Rows with a lower fraction of available scans are NaN (availability still given). [-]

    Returns
    -------
    DataFrame
        Index: interval END (UTC, named ``interval_end``); columns a ``(variable, height)``
        MultiIndex with the variables of :data:`LIDAR_COLUMNS` (direction in degrees FROM,
        clockwise from north; availability in percent).

    Raises
    ------
    ConfigurationError
        If ``duration`` is shorter than ten minutes or a height is not positive.
    """
    h = np.asarray(heights, dtype=float)
    if h.size == 0 or np.any(h <= 0):
        raise ConfigurationError("lidar heights must be positive")
    n_int = int(duration // INTERVAL)
    if n_int < 1:
        raise ConfigurationError(f"a lidar file needs at least ten minutes, got {duration} s")
    rng = np.random.default_rng([seed, 7411])
    beta = wind.x_axis_azimuth
    n_scan = int(INTERVAL // 4)
    t_scan = np.arange(n_int * n_scan) * 4.0
    nb = len(BEAM_AZIMUTHS)
    # beam unit vectors in the ground frame (horizontal part) and radial directions
    e_h = np.array([[math.cos(a - beta), -math.sin(a - beta)] for a in BEAM_AZIMUTHS])
    s, c = math.sin(SCAN_ANGLE), math.cos(SCAN_ANGLE)
    times = (t_scan[:, None, None] + np.arange(nb)[None, None, :]).repeat(h.size, axis=1)
    pos = np.empty(times.shape + (3,))
    radius = h * math.tan(SCAN_ANGLE)
    for b in range(nb):
        pos[:, :, b, 0] = position[0] + radius[None, :] * e_h[b, 0]
        pos[:, :, b, 1] = position[1] + radius[None, :] * e_h[b, 1]
        pos[:, :, b, 2] = h[None, :]
    w = wind.velocity(times.ravel(), pos.reshape(-1, 3)).reshape(pos.shape)
    n_vec = np.empty((nb, 3))
    n_vec[:, 0] = s * e_h[:, 0]
    n_vec[:, 1] = s * e_h[:, 1]
    n_vec[:, 2] = c
    vr = np.einsum("shbk,bk->shb", w, n_vec) + rng.normal(0.0, radial_noise, w.shape[:3])
    # DBS reconstruction in true (north, east) components
    north = (vr[..., 0] - vr[..., 2]) / (2 * s)
    east = (vr[..., 1] - vr[..., 3]) / (2 * s)
    up = vr.sum(axis=-1) / (nb * c)
    speed = np.hypot(north, east)
    avail_p = _availability(h, *availability)
    ok = rng.random(speed.shape) < avail_p[None, :]
    cnr = -8.0 - 0.035 * h[None, :] + rng.normal(0.0, 1.0, speed.shape)
    broad = 1.2 + 0.1 * rng.standard_normal(speed.shape)
    shape = (n_int, n_scan, h.size)
    speed, north, east, up, ok, cnr, broad = (a.reshape(shape) for a in
                                              (speed, north, east, up, ok, cnr, broad))
    out: dict[tuple[str, float], np.ndarray] = {}
    with np.errstate(invalid="ignore", divide="ignore"):
        count = ok.sum(axis=1)
        frac = count / n_scan

        def masked(a: np.ndarray) -> np.ma.MaskedArray:
            return np.ma.masked_array(a, mask=~ok)

        ms = masked(speed)
        stats = {
            "speed": ms.mean(axis=1), "speed_std": ms.std(axis=1),
            "speed_min": ms.min(axis=1), "speed_max": ms.max(axis=1),
            "direction": np.degrees(np.arctan2(-masked(east).mean(axis=1),
                                               -masked(north).mean(axis=1))) % 360.0,
            "z_wind": masked(up).mean(axis=1), "z_wind_std": masked(up).std(axis=1),
            "cnr": masked(cnr).mean(axis=1), "cnr_min": masked(cnr).min(axis=1),
            "doppler_broadening": masked(broad).mean(axis=1),
        }
    bad = frac < minimum_availability
    for j, height in enumerate(h):
        for name, _ in LIDAR_COLUMNS:
            if name == "availability":
                out[(name, float(height))] = 100.0 * frac[:, j]
                continue
            values = np.ma.filled(stats[name][:, j].astype(float), np.nan)
            values = np.where(bad[:, j], np.nan, values)
            out[(name, float(height))] = values
    start_ts = pd.Timestamp(start)
    start_ts = start_ts.tz_localize("UTC") if start_ts.tz is None else start_ts.tz_convert("UTC")
    ends = pd.DatetimeIndex([start_ts + pd.Timedelta(seconds=INTERVAL * (i + 1))
                             for i in range(n_int)], name="interval_end")
    frame = pd.DataFrame(out, index=ends)
    frame.columns = pd.MultiIndex.from_tuples(frame.columns, names=["variable", "height"])
    return frame


def _fmt(name: str, value: float) -> str:
    if not np.isfinite(value):
        return "NaN"
    return _FORMATS[name].format(value)


def sta_text(stats: pd.DataFrame, *, site: Site | None = None,
             serial: str = "WLS7-SIM", client: str = "kitewind",
             temperature: float = 15.0) -> str:
    """Render ten-minute statistics as the text of a WINDCUBE v2 ``.sta`` file.

    Parameters
    ----------
    stats : DataFrame
        Output of :func:`lidar_statistics`.
    site : Site, optional
        Written as ``Location`` and ``GPS Location``.
    serial, client : str
        ``ID System`` and ``ID Client`` header values.
    temperature : float
        Internal temperature written in every row. [deg C]

    Returns
    -------
    str
        The file's text (encode with latin-1).
    """
    heights = sorted({h for _, h in stats.columns})
    site = site or Site()
    if np.isfinite(site.latitude) and np.isfinite(site.longitude):
        gps = (f"Lat:{abs(site.latitude):.6f}{'N' if site.latitude >= 0 else 'S'}, "
               f"Long:{abs(site.longitude):.6f}{'E' if site.longitude >= 0 else 'W'}")
    else:
        gps = ""
    deg = "\u00b0"
    header = [
        "Version=1.1.13",
        f"ID System={serial}",
        f"ID Client={client}",
        f"Location={site.name}",
        f"GPS Location={gps}",
        "Comments=simulated by kitewind",
        "FCR Option=OFF",
        "timezone=UTC+0",
        "********************",
        "Windcube Parameters (internal use only)",
        "********************",
        "Sampling Frequency (Hz)=250000000.000",
        "Ref Frequency (Hz)=68000000.000",
        "Pulses / Line of Sight=20000",
        "Samples / Pulse=1024",
        "Reflected Pulse Start=62",
        "Reflected Pulse End=136",
        "Ref pulse samples nb=1",
        "Nb High Pass Filter Points=5",
        "FFT Window Width=50",
        "Laser Diode  Current (mA)=1900",
        "LOS=",
        f"Init Drive Position ({deg})=90",
        "Pulse Repetition Rate (Hz)=30000.000",
        "Pulse Duration (s)=0.000000175",
        "Trigger Delay Time=0.000000400",
        "Wavelength (nm)=1543.000",
        f"ScanAngle ({deg})={math.degrees(SCAN_ANGLE):.3f}",
        f"DirectionOffset ({deg})=0.000",
        f"Declination ({deg})=0.000",
        f"PitchAngle ({deg})=0.000",
        f"RollAngle ({deg})=0.000",
        "CNRThreshold=-23.000",
        "VrThreshold (m/s)=1.700",
        "SigmaFreqThreshold (m/s)=0.750",
        "WiperCNRThreshold=-19.000",
        f"WiperAltitude (m)={heights[0]:g}",
        "WiperDuration (ms)=100.000",
        "Altitudes (m)=\t" + "\t".join(f"{h:g}" for h in heights),
        "********************",
    ]
    cols = ["Timestamp (end of interval)", f"Int Temp ({deg}C)", f"Ext Temp ({deg}C)",
            "Pressure (hPa)", "Rel Humidity (%)", "Wiper count", "Vbatt (V)"]
    for h in heights:
        cols += [f"{h:g}m {label}" for _, label in LIDAR_COLUMNS] + [""]
    lines = [f"HeaderSize={len(header)}", *header, "\t".join(cols)]
    for end, row in stats.iterrows():
        fields = [end.strftime("%Y/%m/%d %H:%M"), f"{temperature:.2f}", "NaN", "NaN", "NaN",
                  "0", "NaN"]
        for h in heights:
            fields += [_fmt(name, float(row[(name, h)])) for name, _ in LIDAR_COLUMNS] + [""]
        lines.append("\t".join(fields))
    return "\n".join(lines) + "\n"


def write_sta(text: str, path: str | Path) -> Path:
    """Write ``.sta`` text (from :func:`sta_text`) latin-1 encoded; returns the path."""
    path = Path(path)
    path.write_bytes(text.encode(ENCODING))
    return path
