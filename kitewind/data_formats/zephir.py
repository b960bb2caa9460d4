"""ZephIR 300 lidar CSV exports (ten-minute averages).

Layout: optional ``key;value`` header lines (serial number, site, a UTC offset such as
``Time Zone;UTC+01:00``), then a ``;``-separated column header whose first column is the time
stamp (``Time and Date`` / ``Timestamp``) and whose per-height columns read like
``Horizontal Wind Speed (m/s) at 100m``. Numbers use a decimal comma; ``9999`` (and
``9998``, ``9999.0``) mark missing values, masked per column after parsing. Stamps mark the
START of each interval.
"""

from __future__ import annotations

import io
import re
from pathlib import Path
from typing import IO, Any

import numpy as np
import pandas as pd

from ..exceptions import FormatError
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
SEPARATOR = ";"
DECIMAL = ","
NAN_VALUES: tuple[float, ...] = (9999.0, 9998.0)
TIME_COLUMNS: tuple[str, ...] = ("Time and Date", "Timestamp", "Date and Time", "TimeStamp", "Time")
UTC_OFFSET_KEYS: tuple[str, ...] = ("utc offset", "time zone", "timezone", "utc")

#: Quantity (text before `` at <h>m``) -> canonical variable; direction in degrees.
VARIABLE_MAP: dict[str, str] = {
    "horizontal wind speed (m/s)": "wind_speed",
    "wind direction (deg)": "wind_direction",
    "wind direction (°)": "wind_direction",
    "vertical wind speed (m/s)": "vertical_wind",
    "max horizontal wind speed (m/s)": "wind_speed_max",
    "min horizontal wind speed (m/s)": "wind_speed_min",
    "horizontal wind speed std dev (m/s)": "wind_speed_dispersion",
    "horizontal wind speed standard deviation (m/s)": "wind_speed_dispersion",
    "ti": "turbulence_intensity",
    "data availability (%)": "availability",
    "availability (%)": "availability",
}

HEIGHT_COLUMN = re.compile(r"^(.+?)\s+at\s+(\d+(?:\.\d+)?)\s*m\s*$", re.IGNORECASE)


def sniff_zephir(head: str, path: Path) -> bool:
    """True for a ZephIR 300 CSV (``;``-separated, ``... at 100m`` columns)."""
    return SEPARATOR in head and bool(re.search(r"Horizontal Wind Speed \(m/s\) at \d", head))


def read_zephir_csv(
    path_or_buffer: PathLike | IO[str] | IO[bytes],
    *,
    height_offset: float = 0.0,
    utc_offset: float | None = None,
    averaging_period: pd.Timedelta | str | None = None,
) -> LidarProfile:
    """Read a ZephIR 300 ten-minute CSV export.

    Parameters
    ----------
    path_or_buffer : path or file
        The CSV file.
    height_offset : float
        Added to every height (the export gives heights above the lidar). [m]
    utc_offset : float, optional
        Hours east of UTC of the stamps; read from the header if omitted (0 if absent). [h]
    averaging_period : Timedelta or str, optional
        Inferred from the stamp spacing if omitted.

    Returns
    -------
    LidarProfile
        Labelled at the interval START (as the file).

    Raises
    ------
    FormatError
        Without a time column or per-height columns, or with unreadable stamps.
    """
    text, source = read_text(path_or_buffer, encoding=ENCODING)
    source = source or "<ZephIR CSV>"
    lines = text.splitlines()
    col = next(
        (i for i, line in enumerate(lines) if "Horizontal Wind Speed (m/s) at" in line), None
    )
    if col is None:
        raise FormatError(f"{source}: no column like 'Horizontal Wind Speed (m/s) at 100m'")
    header: dict[str, str] = {}
    for line in lines[:col]:
        parts = [p.strip() for p in line.split(SEPARATOR)]
        if len(parts) >= 2 and parts[0]:
            header[parts[0].rstrip(":")] = parts[1]
    if utc_offset is None:
        key = next((k for k in header if k.lower() in UTC_OFFSET_KEYS), None)
        utc_offset = parse_utc_offset(header[key]) if key else 0.0
    frame = pd.read_csv(
        io.StringIO("\n".join(lines[col:])), sep=SEPARATOR, dtype=str, keep_default_na=False
    )
    frame.columns = [str(c).strip() for c in frame.columns]
    time_col = next((c for c in frame.columns if c in TIME_COLUMNS), frame.columns[0])
    raw = frame[time_col].str.strip()
    try:
        if raw.str.match(r"^\d{4}-\d{2}-\d{2}").all():  # ISO: never day-first
            naive = pd.DatetimeIndex(pd.to_datetime(raw, format="ISO8601"))
        else:
            naive = pd.DatetimeIndex(pd.to_datetime(raw, dayfirst=True, format="mixed"))
    except (ValueError, TypeError) as exc:
        raise FormatError(
            f"{source}: column {time_col!r}: unreadable time stamps ({exc})"
        ) from None
    stamps = localize(naive, float(utc_offset))
    values: dict[tuple[str, float], np.ndarray] = {}
    for name in frame.columns:
        match = HEIGHT_COLUMN.match(name)
        if not match:
            continue
        quantity, height = match.group(1).strip().lower(), float(match.group(2))
        variable = VARIABLE_MAP.get(quantity)
        if variable is None:
            continue
        numeric = frame[name].str.strip().str.replace(DECIMAL, ".", regex=False)
        values[(variable, height)] = mask_sentinels(numeric, NAN_VALUES).to_numpy(float)
    if not values:
        raise FormatError(f"{source}: no recognised per-height columns")
    for (variable, height), arr in list(values.items()):
        if variable == "turbulence_intensity" and ("wind_speed", height) in values:
            disp = ("wind_speed_dispersion", height)
            values.setdefault(disp, arr * values[("wind_speed", height)])
    metadata: dict[str, Any] = {"header": header, "utc_offset": float(utc_offset)}
    for key in header:
        low = key.lower()
        if "serial" in low or low in ("unit", "zephir"):
            metadata["serial"] = header[key]
        if low in ("site", "location", "site name"):
            metadata["site"] = header[key]
    return build_profile(
        values,
        stamps=stamps,
        labelling="start",
        averaging_period=pd.Timedelta(averaging_period) if averaging_period is not None else None,
        format="zephir_csv",
        source=source,
        metadata=metadata,
        height_offset=height_offset,
    )
