"""WINDCUBE columns merged into a flight-log CSV, as public kite datasets ship them.

A flight-log CSV (one row per log sample, comma-, space- or tab-separated) carries, besides
the kite data, the lidar's per-height columns with WINDCUBE names (``100m Wind Speed (m/s)``,
``100m Wind Direction (°)``, ...), each value repeated on every row of its interval. This
reader takes the time column (``time`` epoch seconds, or ``timestamp``/``datetime``/``date``
+ ``time_of_day`` stamps in UTC), finds the runs of rows with the same lidar values and turns
each run into one interval on the clock grid of the averaging period (inferred from the run
lengths, or given).
"""

from __future__ import annotations

import csv
import io
import re
from pathlib import Path
from typing import IO

import numpy as np
import pandas as pd

from ..exceptions import FormatError, MissingColumnError
from .lidar import LidarProfile, PathLike, build_profile, read_text
from .windcube import HEIGHT_COLUMN, VARIABLE_MAP

LIDAR_COLUMN = re.compile(r"(^|[,\s;\"'])\d+(\.\d+)?m Wind Speed \(m/s\)")
TIME_COLUMNS: tuple[str, ...] = ("time", "timestamp", "datetime", "utc", "Timestamp", "Time")


def sniff_lidar_in_log(head: str, path: Path) -> bool:
    """True for a CSV with WINDCUBE per-height columns but no WINDCUBE header."""
    if head.startswith("HeaderSize="):
        return False
    first = head.lstrip("\ufeff").split("\n", 1)[0]
    return bool(LIDAR_COLUMN.search(first))


def _separator(first_line: str) -> str:
    counts = {sep: first_line.count(sep) for sep in (",", "\t", ";")}
    sep = max(counts, key=counts.get)
    return sep if counts[sep] else " "


def _times(frame: pd.DataFrame, source: str) -> pd.DatetimeIndex:
    if "date" in frame.columns and "time_of_day" in frame.columns:
        return pd.DatetimeIndex(
            pd.to_datetime(
                frame["date"].astype(str) + " " + frame["time_of_day"].astype(str), utc=True
            )
        )
    name = next((c for c in TIME_COLUMNS if c in frame.columns), None)
    if name is None:
        raise MissingColumnError(f"{source}: no time column (tried {', '.join(TIME_COLUMNS)})")
    column = frame[name]
    numeric = pd.to_numeric(column, errors="coerce")
    if numeric.notna().all():
        return pd.DatetimeIndex(pd.to_datetime(numeric.to_numpy(float), unit="s", utc=True))
    return pd.DatetimeIndex(pd.to_datetime(column, utc=True, format="mixed"))


def read_lidar_in_log(
    path_or_buffer: PathLike | IO[str],
    *,
    height_offset: float = 0.0,
    averaging_period: pd.Timedelta | str | None = None,
) -> LidarProfile:
    """Read WINDCUBE columns merged into a flight-log CSV.

    Parameters
    ----------
    path_or_buffer : path or file
        The flight-log CSV.
    height_offset : float
        Added to every height. [m]
    averaging_period : Timedelta or str, optional
        Lidar interval length; if omitted, the median duration of the runs of equal values
        rounded to whole minutes (at least one minute).

    Returns
    -------
    LidarProfile
        One interval per run of equal lidar values; the interval is the clock-grid period
        holding the run's first sample (``labelling="start"``: the log carries no stamp).

    Raises
    ------
    MissingColumnError
        Without a time column or lidar columns.
    """
    text, source = read_text(path_or_buffer, encoding="utf-8")
    source = source or "<flight-log CSV>"
    first = text.lstrip("\ufeff").split("\n", 1)[0]
    sep = _separator(first)
    names = [n.strip() for n in next(csv.reader([first.strip()], delimiter=sep))]
    wanted = {
        n
        for n in names
        if n in TIME_COLUMNS or n in ("date", "time_of_day") or HEIGHT_COLUMN.match(n)
    }
    frame = pd.read_csv(
        io.StringIO(text),
        sep=sep,
        skipinitialspace=sep == " ",
        usecols=lambda name: str(name).strip() in wanted,
    )
    frame.columns = [str(c).strip() for c in frame.columns]
    lidar_cols = [
        c
        for c in frame.columns
        if HEIGHT_COLUMN.match(c) and HEIGHT_COLUMN.match(c).group(2) in VARIABLE_MAP
    ]
    if not lidar_cols:
        raise MissingColumnError(f"{source}: no WINDCUBE columns such as '100m Wind Speed (m/s)'")
    times = _times(frame, source)
    values = frame[lidar_cols].apply(pd.to_numeric, errors="coerce").to_numpy(float)
    # a new run starts where any lidar value changes (NaN == NaN for this purpose)
    same = (values[1:] == values[:-1]) | (np.isnan(values[1:]) & np.isnan(values[:-1]))
    starts = np.concatenate([[0], np.nonzero(~same.all(axis=1))[0] + 1])
    all_nan = np.isnan(values[starts]).all(axis=1)
    run_times = times[starts]
    if averaging_period is None:
        ends = np.concatenate([starts[1:], [len(frame)]])
        ns = times.as_unit("ns").asi8
        durations = (ns[ends - 1] - ns[starts]) / 1e9
        inner = durations[1:-1] if len(durations) > 2 else durations
        minutes = max(1, round(float(np.median(inner)) / 60.0)) if len(inner) else 10
        period = pd.Timedelta(minutes=minutes)
    else:
        period = pd.Timedelta(averaging_period)
    grid = run_times.floor(period)
    keep = ~all_nan & ~pd.Index(grid).duplicated(keep="first")
    out: dict[tuple[str, float], np.ndarray] = {}
    for j, name in enumerate(lidar_cols):
        match = HEIGHT_COLUMN.match(name)
        out[(VARIABLE_MAP[match.group(2)], float(match.group(1)))] = values[starts, j][keep]
    if not keep.any():
        raise FormatError(f"{source}: the lidar columns hold no values")
    return build_profile(
        out,
        stamps=pd.DatetimeIndex(grid[keep]),
        labelling="start",
        averaging_period=period,
        format="lidar_in_log",
        source=source,
        metadata={"merged_into_log": True},
        height_offset=height_offset,
    )
