"""Leosphere/Vaisala WINDCUBE v2 and v2.1 lidar files: ten-minute ``.sta`` and real-time ``.rtd``.

Layout (ISO-8859-1 text): line 1 ``HeaderSize=N``; the next ``N`` lines are ``key=value``
pairs and ``****`` separators, ending with ``Altitudes (m)=`` (v2, heights above the lidar)
or ``Altitudes AGL (m)=`` (v2.1, with ``Installation offset AGL (m)=``); then the
tab-separated column header and the data, a trailing tab and an empty column after each height
block. ``.sta`` stamps are ``Timestamp (end of interval)`` as ``YYYY/MM/DD HH:MM``; the
averaging period (10 or 1 min) is not in the header and is inferred from the spacing.
``.rtd`` stamps carry fractional seconds and a ``Position`` column cycling V/0/90/180/270.
``NaN`` marks missing values; ``999.00`` an absent met sensor (masked per column).
"""

from __future__ import annotations

import io
import re
import warnings
from pathlib import Path
from typing import IO, Any

import numpy as np
import pandas as pd

from ..exceptions import FormatError, KitewindWarning
from .lidar import (
    LidarProfile,
    PathLike,
    build_profile,
    localize,
    mask_sentinels,
    parse_utc_offset,
    read_text,
)

ENCODING = "latin-1"
HEADER_KEY = "HeaderSize="
NAN_VALUES = ("NaN", "nan", "NA", "")

#: Per-height column names (after the ``<h>m `` prefix) -> canonical variable.
VARIABLE_MAP: dict[str, str] = {
    "Wind Speed (m/s)": "wind_speed",
    "Wind Speed Dispersion (m/s)": "wind_speed_dispersion",
    "Wind Speed min (m/s)": "wind_speed_min",
    "Wind Speed max (m/s)": "wind_speed_max",
    "Wind Direction (°)": "wind_direction",
    "Wind Direction (deg)": "wind_direction",
    "Z-wind (m/s)": "vertical_wind",
    "Z-wind Dispersion (m/s)": "vertical_wind_dispersion",
    "CNR (dB)": "cnr",
    "CNR min (dB)": "cnr_min",
    "Dopp Spect Broad (m/s)": "doppler_spectral_broadening",
    "Data Availability (%)": "availability",
    "Radial Wind Speed (m/s)": "radial_wind_speed",
    "Radial Wind Speed Dispersion (m/s)": "radial_wind_speed_dispersion",
    "X-wind (m/s)": "x_wind",
    "Y-wind (m/s)": "y_wind",
}

#: Columns without a height -> (name in ``met``, scale, offset) to SI; 999.00 masked.
MET_MAP: dict[str, tuple[str, float, float]] = {
    "Int Temp (°C)": ("internal_temperature", 1.0, 273.15),
    "Ext Temp (°C)": ("temperature", 1.0, 273.15),
    "Temperature": ("temperature", 1.0, 273.15),
    "Pressure (hPa)": ("pressure", 100.0, 0.0),
    "Rel Humidity (%)": ("relative_humidity", 1.0, 0.0),
    "Wiper count": ("wiper_count", 1.0, 0.0),
    "Wiper Count": ("wiper_count", 1.0, 0.0),
    "Vbatt (V)": ("battery_voltage", 1.0, 0.0),
}

#: Sentinels per met column (an absent sensor), masked after parsing.
MET_SENTINELS: tuple[float, ...] = (999.0, 9999.0)

HEIGHT_COLUMN = re.compile(r"^\s*(-?\d+(?:\.\d+)?)\s*m\s+(.+?)\s*$")
POSITION_MAP = {"V": -1.0, "0": 0.0, "90": 90.0, "180": 180.0, "270": 270.0}


def sniff_sta(head: str, path: Path) -> bool:
    """True for a WINDCUBE ten-minute (``.sta``) file."""
    return head.startswith(HEADER_KEY) and (
        "Timestamp (end of interval)" in head or path.suffix.lower() == ".sta"
    )


def sniff_rtd(head: str, path: Path) -> bool:
    """True for a WINDCUBE real-time (``.rtd``) file."""
    return head.startswith(HEADER_KEY) and (
        "Timestamp\tPosition" in head or path.suffix.lower() == ".rtd"
    )


def _parse_header(lines: list[str], source: str) -> tuple[dict[str, str], int]:
    """Header key/values and the index of the column-header line."""
    first = lines[0].lstrip("\ufeff") if lines else ""
    if not first.startswith(HEADER_KEY):
        raise FormatError(f"{source}: line 1 is not '{HEADER_KEY}N' (not a WINDCUBE file)")
    try:
        size = int(first[len(HEADER_KEY) :].strip())
    except ValueError:
        raise FormatError(f"{source}: line 1: cannot read the header size from {first!r}") from None
    header: dict[str, str] = {}
    for line in lines[1 : size + 1]:
        if "=" in line and not line.startswith("*"):
            key, value = line.split("=", 1)
            header[key.strip()] = value.strip()
    col = size + 1
    if col >= len(lines) or not lines[col].startswith("Timestamp"):
        found = [i for i, line in enumerate(lines[: size + 20]) if line.startswith("Timestamp")]
        if not found:
            raise FormatError(f"{source}: no 'Timestamp' column header after the header block")
        col = found[0]
    return header, col


def _heights(header: dict[str, str], source: str) -> tuple[list[float], float, bool]:
    """Heights [m], installation offset [m] and whether the heights are already AGL."""

    def numbers(text: str) -> list[float]:
        return [float(x) for x in re.split(r"[\t ;]+", text.strip()) if x]

    offset_text = header.get("Installation offset AGL (m)")
    try:
        offset = float(offset_text) if offset_text not in (None, "", "NA") else 0.0
    except ValueError:
        raise FormatError(
            f"{source}: cannot read 'Installation offset AGL (m)={offset_text}'"
        ) from None
    if "Altitudes AGL (m)" in header:
        return numbers(header["Altitudes AGL (m)"]), offset, True
    if "Altitudes (m)" in header:
        return numbers(header["Altitudes (m)"]), offset, False
    raise FormatError(f"{source}: the header has no 'Altitudes (m)=' or 'Altitudes AGL (m)=' line")


def _metadata(header: dict[str, str]) -> dict[str, Any]:
    meta: dict[str, Any] = {"header": header, "version": header.get("Version")}
    if header.get("ID System"):
        meta["serial"] = header["ID System"]
    if header.get("Location"):
        meta["site"] = header["Location"]
    gps = header.get("GPS Location", "")
    match = re.search(r"Lat:\s*(-?[\d.]+)\s*°?\s*([NS])?.*Long:\s*(-?[\d.]+)\s*°?\s*([EW])?", gps)
    if match:
        lat, lon = float(match.group(1)), float(match.group(3))
        meta["latitude"] = -lat if match.group(2) == "S" else lat
        meta["longitude"] = -lon if match.group(4) == "W" else lon
    return meta


def _parse_windcube(text: str, source: str) -> tuple[pd.DataFrame, dict[str, str], int]:
    lines = text.splitlines()
    header, col = _parse_header(lines, source)
    n_fields = len(lines[col].split("\t"))
    data_lines = [i for i in range(col + 1, len(lines)) if lines[i].strip()]
    if data_lines:
        last = data_lines[-1]
        got = len(lines[last].rstrip("\r").split("\t"))
        if got < n_fields - 1:  # the trailing tab may be missing
            warnings.warn(
                f"{source}: line {last + 1} is truncated ({got} of {n_fields} fields); "
                "its missing values are NaN",
                KitewindWarning,
                stacklevel=3,
            )
    body = "\n".join(lines[col:])
    frame = pd.read_csv(
        io.StringIO(body),
        sep="\t",
        na_values=list(NAN_VALUES),
        keep_default_na=False,
        dtype=str,
        skip_blank_lines=True,
    )
    frame = frame.loc[:, [c for c in frame.columns if not str(c).startswith("Unnamed")]]
    frame.columns = [str(c).strip() for c in frame.columns]
    return frame, header, col


def _build(
    frame: pd.DataFrame,
    header: dict[str, str],
    stamps: pd.DatetimeIndex,
    *,
    source: str,
    fmt: str,
    labelling: str,
    height_offset: float,
    averaging_period: pd.Timedelta | None,
) -> LidarProfile:
    heights, install_offset, agl = _heights(header, source)
    labels: list[float] = []
    values: dict[tuple[str, float], np.ndarray] = {}
    met = pd.DataFrame(index=range(len(frame)))
    for name in frame.columns:
        match = HEIGHT_COLUMN.match(name)
        if match:
            label = float(match.group(1))
            if label not in labels:
                labels.append(label)
            quantity = match.group(2)
            variable = VARIABLE_MAP.get(quantity)
            if variable is None:
                variable = re.sub(
                    r"[^a-z0-9]+", "_", re.sub(r"\(.*?\)", "", quantity).lower()
                ).strip("_")
            values[(variable, label)] = pd.to_numeric(frame[name], errors="coerce").to_numpy(float)
        elif name in MET_MAP:
            target, scale, offset = MET_MAP[name]
            met[target] = mask_sentinels(frame[name], MET_SENTINELS).to_numpy() * scale + offset
        elif name == "Position":
            met["position"] = frame[name].astype(str).str.strip().map(POSITION_MAP).to_numpy(float)
    if not values:
        raise FormatError(f"{source}: no per-height columns such as '100m Wind Speed (m/s)'")
    # height blocks -> header heights, by position (labels may be relative to the lidar)
    if len(labels) == len(heights):
        to_height = dict(zip(labels, heights, strict=True))
    else:
        warnings.warn(
            f"{source}: {len(labels)} height blocks in the columns but {len(heights)} heights in "
            "the header; using the column labels",
            KitewindWarning,
            stacklevel=3,
        )
        to_height = {label: label for label in labels}
    extra = height_offset + (0.0 if agl else install_offset)
    mapped = {(var, to_height[label]): arr for (var, label), arr in values.items()}
    metadata = _metadata(header)
    metadata.update(
        installation_offset=install_offset,
        heights_in_header="AGL" if agl else "above lidar",
        utc_offset=parse_utc_offset(header.get("timezone")),
    )
    return build_profile(
        mapped,
        stamps=stamps,
        labelling=labelling,
        averaging_period=averaging_period,
        format=fmt,
        source=source,
        met=met,
        metadata=metadata,
        height_offset=extra,
    )


def _stamps(
    frame: pd.DataFrame, header: dict[str, str], column: str, fmt: str, source: str
) -> pd.DatetimeIndex:
    if column not in frame.columns:
        raise FormatError(f"{source}: no {column!r} column")
    raw = frame[column].astype(str).str.strip()
    try:
        naive = pd.DatetimeIndex(pd.to_datetime(raw, format=fmt))
    except (ValueError, TypeError) as exc:
        raise FormatError(
            f"{source}: column {column!r}: time stamps not like {fmt!r} ({exc})"
        ) from None
    return localize(naive, parse_utc_offset(header.get("timezone")))


def read_windcube_sta(
    path_or_buffer: PathLike | IO[str] | IO[bytes],
    *,
    height_offset: float = 0.0,
    averaging_period: pd.Timedelta | str | None = None,
) -> LidarProfile:
    """Read a WINDCUBE v2/v2.1 ten-minute (or one-minute) statistics file (``.sta``).

    Parameters
    ----------
    path_or_buffer : path or file
        The ``.sta`` file (ISO-8859-1).
    height_offset : float
        Added to every height, for an offset the header does not state. [m]
    averaging_period : Timedelta or str, optional
        Interval length; inferred from the stamp spacing if omitted.

    Returns
    -------
    LidarProfile
        Labelled at the interval END (as the file); directions in radians.

    Raises
    ------
    FormatError
        If the header or the time stamps cannot be read.

    Notes
    -----
    v2.1 ``Altitudes AGL (m)`` already include the installation offset and are used as they
    are; v2 ``Altitudes (m)`` are above the lidar and get ``Installation offset AGL (m)`` (if
    present) added. ``999.00`` in met columns (absent sensor) becomes NaN; ``NaN`` is missing.
    """
    text, source = read_text(path_or_buffer, encoding=ENCODING)
    source = source or "<windcube .sta>"
    frame, header, _ = _parse_windcube(text, source)
    stamp_col = next(
        (c for c in frame.columns if c.startswith("Timestamp")), "Timestamp (end of interval)"
    )
    stamps = _stamps(frame, header, stamp_col, "%Y/%m/%d %H:%M", source)
    labelling = "start" if "start" in stamp_col.lower() else "end"
    return _build(
        frame,
        header,
        stamps,
        source=source,
        fmt="windcube_sta",
        labelling=labelling,
        height_offset=height_offset,
        averaging_period=pd.Timedelta(averaging_period) if averaging_period is not None else None,
    )


def read_windcube_rtd(
    path_or_buffer: PathLike | IO[str] | IO[bytes], *, height_offset: float = 0.0
) -> LidarProfile:
    """Read a WINDCUBE v2/v2.1 real-time file (``.rtd``): one row per line of sight.

    Each row becomes an interval ending at its stamp, as long as the median sample spacing
    (``labelling="instant"``); the reconstructed wind speed and direction per height are the
    lidar's own (updated each line of sight from the last four). The scan position
    (``V`` -> -1, else the azimuth [deg]) is in ``met["position"]``. Use
    :func:`~kitewind.data_formats.lidar.resample_profile` for ten-minute means.

    Parameters
    ----------
    path_or_buffer : path or file
        The ``.rtd`` file (ISO-8859-1).
    height_offset : float
        Added to every height. [m]

    Returns
    -------
    LidarProfile

    Raises
    ------
    FormatError
        If the header or the time stamps cannot be read.
    """
    text, source = read_text(path_or_buffer, encoding=ENCODING)
    source = source or "<windcube .rtd>"
    frame, header, _ = _parse_windcube(text, source)
    stamps = _stamps(frame, header, "Timestamp", "%Y/%m/%d %H:%M:%S.%f", source)
    return _build(
        frame,
        header,
        stamps,
        source=source,
        fmt="windcube_rtd",
        labelling="instant",
        height_offset=height_offset,
        averaging_period=None,
    )


#: Columns written per height by :func:`write_windcube_sta` (canonical variable, file name).
WRITE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("wind_speed", "Wind Speed (m/s)"),
    ("wind_speed_dispersion", "Wind Speed Dispersion (m/s)"),
    ("wind_speed_min", "Wind Speed min (m/s)"),
    ("wind_speed_max", "Wind Speed max (m/s)"),
    ("wind_direction", "Wind Direction (°)"),
    ("vertical_wind", "Z-wind (m/s)"),
    ("vertical_wind_dispersion", "Z-wind Dispersion (m/s)"),
    ("cnr", "CNR (dB)"),
    ("availability", "Data Availability (%)"),
)


def write_windcube_sta(
    profile: LidarProfile,
    path_or_buffer: PathLike | IO[bytes],
    *,
    serial: str | None = None,
    location: str | None = None,
) -> None:
    """Write a profile as a WINDCUBE v2.1-style ``.sta`` file (for simulated campaigns).

    The header gives ``Altitudes AGL (m)``, ``Installation offset AGL (m)=0`` and
    ``timezone=UTC+0``; stamps are interval ENDS as ``YYYY/MM/DD HH:MM``; directions in degrees;
    missing values ``NaN``; each height block ends with an empty column, as in real files.
    Variables the profile lacks are written as ``NaN``.

    Parameters
    ----------
    profile : LidarProfile
        Profile to write (intervals of whole minutes).
    path_or_buffer : path or binary file
        Destination; ISO-8859-1 encoded.
    serial, location : str, optional
        ``ID System`` and ``Location`` header values (default from the profile's metadata).
    """
    heights = profile.heights
    header_lines = [
        "Version=kitewind",
        f"ID System={serial or profile.serial or 'KITEWIND-SIM'}",
        "ID Client=",
        f"Location={location or profile.site or ''}",
        "GPS Location=",
        "Comments=written by kitewind",
        "timezone=UTC+0",
        "********************",
        "Windcube Parameters (internal use only)",
        "********************",
        "Installation offset AGL (m)=0",
        "Altitudes AGL (m)=\t" + "\t".join(f"{h:g}" for h in heights),
        "********************",
    ]
    columns = ["Timestamp (end of interval)", "Int Temp (°C)", "Ext Temp (°C)", "Pressure (hPa)"]
    for h in heights:
        columns += [f"{h:g}m {name}" for _, name in WRITE_COLUMNS] + [""]
    lines = [f"{HEADER_KEY}{len(header_lines)}", *header_lines, "\t".join(columns)]
    ends = profile.interval_end.tz_convert("UTC")
    met = profile.met

    def met_value(name: str, i: int, scale: float, offset: float) -> str:
        if name in met.columns and np.isfinite(met[name].iloc[i]):
            return f"{(met[name].iloc[i] - offset) / scale:.2f}"
        return "999.00"

    for i, end in enumerate(ends):
        fields = [
            end.strftime("%Y/%m/%d %H:%M"),
            met_value("internal_temperature", i, 1.0, 273.15),
            met_value("temperature", i, 1.0, 273.15),
            met_value("pressure", i, 100.0, 0.0),
        ]
        for h in heights:
            for variable, _ in WRITE_COLUMNS:
                value = (
                    profile.data[(variable, h)].iloc[i] if (variable, h) in profile.data else np.nan
                )
                if variable == "wind_direction" and np.isfinite(value):
                    value = np.mod(np.rad2deg(value), 360.0)
                fields.append("NaN" if not np.isfinite(value) else f"{value:.2f}")
            fields.append("")
        lines.append("\t".join(fields))
    data = ("\n".join(lines) + "\n").encode(ENCODING, errors="replace")
    if hasattr(path_or_buffer, "write"):
        path_or_buffer.write(data)  # type: ignore[union-attr]
    else:
        Path(path_or_buffer).write_bytes(data)
