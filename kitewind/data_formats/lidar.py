"""Ground-lidar wind profiles: the common :class:`LidarProfile`, format detection, tidy CSV.

Every lidar reader (WINDCUBE ``.sta``/``.rtd``, ZephIR 300 CSV, WINDCUBE columns merged into a
flight-log CSV, the tidy CSV of this module) returns one :class:`LidarProfile`:

- times are tz-aware UTC; every interval has an explicit start and end (``data.index`` holds
  the starts, :attr:`LidarProfile.interval_end` the ends) and :attr:`LidarProfile.labelling`
  says which of the two the source file stamped;
- heights are above ground level with the installation offset applied [m];
- ``data`` has ``(variable, height)`` MultiIndex columns with the canonical names of
  :data:`VARIABLES`; directions are stored in radians (FROM, clockwise from true north) and
  converted to degrees only at file and display boundaries.

:func:`read_lidar` detects the format (header sniffing) and dispatches; an unrecognised file
raises :class:`~kitewind.exceptions.UnknownFormatError` naming the formats that were tried.
"""

from __future__ import annotations

import io
import math
import os
import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import IO, Any

import numpy as np
import pandas as pd

from ..exceptions import FormatError, KitewindWarning, MissingColumnError, UnknownFormatError

#: Canonical per-height variables and their units inside a :class:`LidarProfile`.
VARIABLES: dict[str, str] = {
    "wind_speed": "m/s",
    "wind_speed_dispersion": "m/s",
    "wind_speed_min": "m/s",
    "wind_speed_max": "m/s",
    "wind_direction": "rad",
    "vertical_wind": "m/s",
    "vertical_wind_dispersion": "m/s",
    "cnr": "dB",
    "cnr_min": "dB",
    "doppler_spectral_broadening": "m/s",
    "radial_wind_speed": "m/s",
    "radial_wind_speed_dispersion": "m/s",
    "x_wind": "m/s",
    "y_wind": "m/s",
    "turbulence_intensity": "-",
    "availability": "%",
}

#: Variables that are angles: stored in radians, degrees in files.
ANGLE_VARIABLES: frozenset[str] = frozenset({"wind_direction"})

#: Interval labellings a source can use.
LABELLINGS: tuple[str, ...] = ("start", "end")

#: Columns of the tidy CSV (long table, one row per interval and height).
TIDY_COLUMNS: tuple[str, ...] = ("interval_start", "interval_end", "height")

PathLike = str | os.PathLike[str]


@dataclass(frozen=True)
class LidarProfile:
    """Wind profile measured by a ground lidar.

    Parameters
    ----------
    data : DataFrame
        Index: interval starts (tz-aware UTC ``DatetimeIndex`` named ``interval_start``).
        Columns: ``(variable, height)`` MultiIndex, variables from :data:`VARIABLES`, heights
        above ground [m]; directions in radians (FROM, clockwise from true north).
    interval_end : DatetimeIndex
        End of each interval, same length as ``data`` (UTC).
    averaging_period : Timedelta
        Length of each interval (10 min or 1 min for ``.sta``, the sample spacing for
        ``.rtd``).
    labelling : str
        Which end of the interval the source file's time stamps mark: ``"end"`` (WINDCUBE),
        ``"start"`` (ZephIR) or ``"instant"`` (real-time samples).
    format : str
        Reader that produced the profile (``"windcube_sta"``, ``"zephir_csv"``, ...).
    source : str or None
        Path of the file read.
    met : DataFrame
        Per-interval variables without a height (temperature [K], pressure [Pa], relative
        humidity [%], wiper count, scan position), same index as ``data``.
    metadata : dict
        Header key/values plus ``serial``, ``site``, ``latitude``, ``longitude`` [deg],
        ``installation_offset`` [m], ``utc_offset`` [h] where the file gives them.
    """

    data: pd.DataFrame
    interval_end: pd.DatetimeIndex
    averaging_period: pd.Timedelta
    labelling: str = "end"
    format: str = "memory"
    source: str | None = None
    met: pd.DataFrame = field(default_factory=pd.DataFrame)
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if len(self.interval_end) != len(self.data):
            raise ValueError("interval_end must have one entry per row of data")
        if not isinstance(self.data.columns, pd.MultiIndex) and len(self.data.columns):
            raise ValueError("data must have (variable, height) MultiIndex columns")
        if len(self.data) and getattr(self.data.index, "tz", None) is None:
            raise ValueError("data must be indexed by tz-aware UTC interval starts")

    @property
    def interval_start(self) -> pd.DatetimeIndex:
        """Start of each interval (UTC)."""
        return pd.DatetimeIndex(self.data.index)

    @property
    def heights(self) -> tuple[float, ...]:
        """Measurement heights above ground, ascending. [m]"""
        if not len(self.data.columns):
            return ()
        return tuple(sorted({float(h) for h in self.data.columns.get_level_values(1)}))

    @property
    def variables(self) -> tuple[str, ...]:
        """Variables present, in file order."""
        if not len(self.data.columns):
            return ()
        return tuple(dict.fromkeys(self.data.columns.get_level_values(0)))

    @property
    def serial(self) -> str | None:
        """Instrument serial number if the header gives one."""
        return self.metadata.get("serial")

    @property
    def site(self) -> str | None:
        """Site or location name if the header gives one."""
        return self.metadata.get("site")

    def variable(self, name: str) -> pd.DataFrame:
        """One variable as a frame with one column per height [unit of :data:`VARIABLES`].

        Raises
        ------
        MissingColumnError
            If the profile has no such variable.
        """
        if name not in self.variables:
            raise MissingColumnError(
                f"lidar profile from {self.source or '<memory>'} has no {name!r}; "
                f"it has {', '.join(self.variables) or 'no variables'}"
            )
        frame = self.data[name].copy()
        frame.columns = [float(h) for h in frame.columns]
        return frame.reindex(columns=sorted(frame.columns))

    def __len__(self) -> int:
        return len(self.data)


# ----------------------------------------------------------------------------------------
# construction helpers shared by the readers


def build_profile(
    values: dict[tuple[str, float], np.ndarray | pd.Series],
    *,
    stamps: pd.DatetimeIndex,
    labelling: str,
    averaging_period: pd.Timedelta | None = None,
    format: str,
    source: str | None,
    met: pd.DataFrame | None = None,
    metadata: dict[str, Any] | None = None,
    height_offset: float = 0.0,
) -> LidarProfile:
    """Assemble a :class:`LidarProfile` from per-(variable, height) arrays in file units.

    Parameters
    ----------
    values : dict
        ``(variable, height) -> values`` with directions in degrees. [file units]
    stamps : DatetimeIndex
        The file's time stamps converted to UTC.
    labelling : {"start", "end", "instant"}
        What the stamps mark.
    averaging_period : Timedelta, optional
        Interval length; inferred from the stamp spacing when omitted.
    height_offset : float
        Added to every height. [m]

    Returns
    -------
    LidarProfile
    """
    stamps = pd.DatetimeIndex(stamps)
    if stamps.tz is None:
        raise ValueError("stamps must be tz-aware")
    stamps = stamps.tz_convert("UTC").as_unit("ns")
    period = averaging_period if averaging_period is not None else infer_period(stamps)
    order = np.argsort(stamps.asi8, kind="stable")
    stamps = stamps[order]
    if labelling == "end":
        ends, starts = stamps, stamps - period
    elif labelling == "start":
        starts, ends = stamps, stamps + period
    elif labelling == "instant":
        starts, ends = stamps - period, stamps
    else:
        raise ValueError(f"labelling must be 'start', 'end' or 'instant', not {labelling!r}")
    columns = []
    arrays = []
    for (variable, height), col in values.items():
        arr = np.asarray(col, dtype=float)[order]
        if variable in ANGLE_VARIABLES:
            arr = np.deg2rad(np.mod(arr, 360.0))
        columns.append((variable, float(height) + float(height_offset)))
        arrays.append(arr)
    index = pd.DatetimeIndex(starts, name="interval_start")
    if columns:
        data = pd.DataFrame(
            np.column_stack(arrays) if arrays else np.empty((len(index), 0)),
            index=index,
            columns=pd.MultiIndex.from_tuples(columns, names=["variable", "height"]),
        )
    else:
        data = pd.DataFrame(
            index=index, columns=pd.MultiIndex.from_tuples([], names=["variable", "height"])
        )
    if met is None:
        met = pd.DataFrame(index=index)
    else:
        met = met.iloc[order].copy()
        met.index = index
    dup = index.duplicated(keep="first")
    if dup.any():
        warnings.warn(
            f"{source or 'lidar data'}: {int(dup.sum())} duplicated interval(s) dropped",
            KitewindWarning,
            stacklevel=3,
        )
        data, met, ends = data[~dup], met[~dup], ends[~dup]
    meta = dict(metadata or {})
    meta.setdefault("height_offset", float(height_offset))
    return LidarProfile(
        data=data,
        interval_end=pd.DatetimeIndex(ends, name="interval_end"),
        averaging_period=pd.Timedelta(period),
        labelling=labelling,
        format=format,
        source=source,
        met=met,
        metadata=meta,
    )


def infer_period(stamps: pd.DatetimeIndex, *, default: pd.Timedelta | None = None) -> pd.Timedelta:
    """Averaging period from the spacing of time stamps.

    The median spacing, rounded to whole minutes when it is at least one minute (10 min and
    1 min files) and to 10 ms otherwise (real-time files).

    Parameters
    ----------
    stamps : DatetimeIndex
        Time stamps of consecutive intervals.
    default : Timedelta, optional
        Returned (with a warning) when fewer than two stamps exist; 10 min if omitted.

    Returns
    -------
    Timedelta
    """
    if len(stamps) < 2:
        fallback = default if default is not None else pd.Timedelta(minutes=10)
        warnings.warn(
            f"only {len(stamps)} time stamp(s): averaging period assumed "
            f"{fallback.total_seconds() / 60:g} min",
            KitewindWarning,
            stacklevel=3,
        )
        return pd.Timedelta(fallback)
    diffs = np.diff(np.sort(pd.DatetimeIndex(stamps).as_unit("ns").asi8)) / 1e9
    diffs = diffs[diffs > 0]
    if not len(diffs):
        raise FormatError("all time stamps are equal: cannot infer the averaging period")
    spacing = float(np.median(diffs))
    if spacing >= 59.0:
        return pd.Timedelta(minutes=max(1, round(spacing / 60.0)))
    return pd.Timedelta(seconds=round(spacing, 2))


def parse_utc_offset(text: str | None) -> float:
    """Hours east of UTC from ``"UTC+1"``, ``"UTC-05:30"``, ``"+01:00"``, ``"GMT+2"``, ``"0"``.

    Raises
    ------
    FormatError
        If the text is not a recognisable offset.
    """
    if text is None:
        return 0.0
    s = str(text).strip().upper().replace("GMT", "UTC").replace(" ", "")
    if s in ("", "UTC", "Z"):
        return 0.0
    s = s.removeprefix("UTC")
    sign = -1.0 if s.startswith("-") else 1.0
    s = s.lstrip("+-")
    try:
        if ":" in s:
            hours, minutes = s.split(":", 1)
            return sign * (float(hours) + float(minutes) / 60.0)
        return sign * float(s.replace(",", "."))
    except ValueError:
        raise FormatError(f"cannot read the UTC offset {text!r} (expected e.g. 'UTC+1')") from None


def localize(naive: pd.DatetimeIndex, utc_offset_hours: float) -> pd.DatetimeIndex:
    """Turn naive local stamps with a fixed UTC offset into UTC stamps."""
    naive = pd.DatetimeIndex(naive)
    shifted = naive - pd.to_timedelta(utc_offset_hours, unit="h")
    return shifted.tz_localize("UTC").as_unit("ns")


def mask_sentinels(column: pd.Series, sentinels: Iterable[float]) -> pd.Series:
    """Replace exact sentinel values of one numeric column by NaN (never a text replace)."""
    values = pd.to_numeric(column, errors="coerce").astype(float)
    for sentinel in sentinels:
        values = values.mask(np.isclose(values, sentinel, rtol=0.0, atol=1e-9))
    return values


def read_text(
    path_or_buffer: PathLike | IO[str] | IO[bytes], *, encoding: str = "utf-8"
) -> tuple[str, str | None]:
    """Whole text of a file or buffer, and the path as a string (``None`` for buffers)."""
    if hasattr(path_or_buffer, "read"):
        raw = path_or_buffer.read()  # type: ignore[union-attr]
        if isinstance(raw, bytes):
            raw = raw.decode(encoding, errors="replace")
        return raw, getattr(path_or_buffer, "name", None)
    path = Path(path_or_buffer)
    with open(path, encoding=encoding, errors="replace", newline="") as handle:
        return handle.read(), str(path)


# ----------------------------------------------------------------------------------------
# tidy CSV


def read_lidar_csv(
    path_or_buffer: PathLike | IO[str],
    *,
    labelling: str = "end",
    averaging_period: pd.Timedelta | str | None = None,
    utc_offset: float = 0.0,
    height_offset: float = 0.0,
) -> LidarProfile:
    """Read the tidy lidar CSV: one row per interval and height.

    Columns: ``interval_start, interval_end`` (or a single ``time`` stamp labelled as
    ``labelling`` says), ``height`` [m], and any of :data:`VARIABLES` with directions in
    degrees (FROM, clockwise from true north). Stamps with an offset (ISO 8601) are converted
    to UTC; naive stamps are local time ``utc_offset`` hours east of UTC.

    Parameters
    ----------
    path_or_buffer : path or file
        The CSV file.
    labelling : {"end", "start"}
        What a lone ``time`` column marks.
    averaging_period : Timedelta or str, optional
        Interval length; inferred from the spacing if omitted (ignored with explicit
        ``interval_start``/``interval_end``).
    utc_offset : float
        Hours east of UTC of naive stamps. [h]
    height_offset : float
        Added to every height. [m]

    Returns
    -------
    LidarProfile

    Raises
    ------
    MissingColumnError
        Without a time column, ``height`` or any variable.
    """
    text, source = read_text(path_or_buffer)
    frame = pd.read_csv(io.StringIO(text), comment="#")
    frame.columns = [str(c).strip() for c in frame.columns]
    if "height" not in frame.columns:
        raise MissingColumnError(f"{source or 'lidar CSV'}: no 'height' column")
    variables = [c for c in frame.columns if c in VARIABLES]
    if not variables:
        raise MissingColumnError(
            f"{source or 'lidar CSV'}: no variable column (expected any of {', '.join(VARIABLES)})"
        )

    def stamps(name: str) -> pd.DatetimeIndex:
        parsed = pd.to_datetime(frame[name], utc=False, format="ISO8601")
        idx = pd.DatetimeIndex(parsed)
        if idx.tz is None:
            return localize(idx, utc_offset)
        return idx.tz_convert("UTC")

    if {"interval_start", "interval_end"} <= set(frame.columns):
        start, end = stamps("interval_start"), stamps("interval_end")
        key, lab = start, "start"
        periods = (end - start).unique()
        period = pd.Timedelta(periods[0]) if len(periods) == 1 else None
        if period is None:
            raise FormatError(f"{source or 'lidar CSV'}: intervals of different lengths")
    elif "time" in frame.columns:
        key, lab = stamps("time"), labelling
        period = pd.Timedelta(averaging_period) if averaging_period is not None else None
    else:
        raise MissingColumnError(
            f"{source or 'lidar CSV'}: no 'time' or 'interval_start'/'interval_end' columns"
        )
    frame = frame.assign(_key=key.as_unit("ns").asi8)
    wide = frame.pivot_table(
        index="_key", columns="height", values=variables, aggfunc="first", dropna=False
    )
    unique_stamps = pd.DatetimeIndex(pd.to_datetime(wide.index.to_numpy(), utc=True))
    if period is None:
        period = infer_period(unique_stamps)
    values = {}
    for variable in variables:
        for height in sorted(frame["height"].unique()):
            values[(variable, float(height))] = wide[(variable, height)].to_numpy(dtype=float)
    return build_profile(
        values,
        stamps=unique_stamps,
        labelling=lab,
        averaging_period=period,
        format="tidy_csv",
        source=source,
        metadata={},
        height_offset=height_offset,
    )


def write_lidar_csv(profile: LidarProfile, path_or_buffer: PathLike | IO[str]) -> None:
    """Write a profile as the tidy CSV read by :func:`read_lidar_csv`.

    Stamps are ISO 8601 UTC; directions in degrees (FROM, clockwise from true north).
    """
    long = to_long(profile, degrees=True)
    long["interval_start"] = long["interval_start"].map(lambda t: t.isoformat())
    long["interval_end"] = long["interval_end"].map(lambda t: t.isoformat())
    long.to_csv(path_or_buffer, index=False, float_format="%.6g")


def to_long(profile: LidarProfile, *, degrees: bool = False) -> pd.DataFrame:
    """Long table ``interval_start, interval_end, height, <variables>``.

    Parameters
    ----------
    degrees : bool
        Convert directions to degrees (for files and display).
    """
    data = profile.data
    if not len(data.columns):
        return pd.DataFrame(columns=list(TIDY_COLUMNS))
    stacked = data.stack(level="height", future_stack=True)
    stacked = stacked.reset_index()
    ends = pd.Series(profile.interval_end, index=profile.interval_start)
    stacked.insert(1, "interval_end", ends.reindex(stacked["interval_start"]).to_numpy())
    if degrees:
        for variable in ANGLE_VARIABLES & set(stacked.columns):
            stacked[variable] = np.rad2deg(stacked[variable])
    stacked.columns.name = None
    cols = list(TIDY_COLUMNS) + [v for v in profile.variables]
    return stacked[cols]


# ----------------------------------------------------------------------------------------
# combining and resampling


def concat_profiles(profiles: Iterable[LidarProfile]) -> LidarProfile:
    """Join profiles of one instrument (consecutive files) into one, sorted by time.

    Heights are the union; intervals present in several files are kept once (first file).

    Raises
    ------
    FormatError
        If the averaging periods differ.
    """
    profiles = list(profiles)
    if not profiles:
        raise ValueError("no lidar profiles to join")
    if len(profiles) == 1:
        return profiles[0]
    periods = {p.averaging_period for p in profiles}
    if len(periods) > 1:
        raise FormatError(
            "lidar files have different averaging periods: "
            + ", ".join(f"{p.source}: {p.averaging_period}" for p in profiles)
        )
    data = pd.concat([p.data for p in profiles], axis=0)
    met = pd.concat([p.met for p in profiles], axis=0)
    end_ns = np.concatenate([p.interval_end.as_unit("ns").asi8 for p in profiles])
    ends = pd.DatetimeIndex(end_ns).tz_localize("UTC")
    order = np.argsort(pd.DatetimeIndex(data.index).as_unit("ns").asi8, kind="stable")
    data, met, ends = data.iloc[order], met.iloc[order], ends[order]
    keep = ~data.index.duplicated(keep="first")
    data = data[keep].sort_index(axis=1, level=[0, 1])
    first = profiles[0]
    metadata = dict(first.metadata)
    metadata["sources"] = [p.source for p in profiles]
    return LidarProfile(
        data=data,
        interval_end=pd.DatetimeIndex(ends[keep], name="interval_end"),
        averaging_period=first.averaging_period,
        labelling=first.labelling,
        format=first.format,
        source="; ".join(str(p.source) for p in profiles),
        met=met[keep],
        metadata=metadata,
    )


def resample_profile(
    profile: LidarProfile, period: str | pd.Timedelta = "10min", *, min_coverage: float = 0.0
) -> LidarProfile:
    """Aggregate a profile to longer intervals on the clock grid (10-min from 1-min or ``.rtd``).

    Wind speed: scalar mean of the sub-interval means (as lidars report it). Direction: the
    direction of the mean wind vector (vector mean). ``wind_speed_min``/``max``: extremes.
    Dispersion: pooled, ``sqrt(mean(s_i^2) + var(m_i))``. Availability: mean availability
    times the share of sub-intervals present (or the share of valid speeds without an
    availability column). Intervals end on multiples of ``period`` and keep the labelling of
    the source.

    Parameters
    ----------
    period : str or Timedelta
        New interval length; a multiple of the current one.
    min_coverage : float
        Intervals with a smaller share of valid sub-interval speeds are NaN. [-]

    Returns
    -------
    LidarProfile
    """
    period = pd.Timedelta(period)
    if period <= profile.averaging_period:
        return profile
    ratio = period / profile.averaging_period
    expected = float(ratio)
    data = profile.data
    start_bin = data.index.floor(period)
    grouped = data.groupby(start_bin)
    out: dict[tuple[str, float], pd.Series] = {}
    heights = profile.heights
    speed = profile.variable("wind_speed") if "wind_speed" in profile.variables else None
    count = speed.notna().groupby(start_bin).sum() if speed is not None else None
    for variable in profile.variables:
        frame = profile.variable(variable)
        g = frame.groupby(start_bin)
        if variable == "wind_direction":
            spd = speed if speed is not None else frame * 0 + 1.0
            u = (spd * np.sin(frame)).groupby(start_bin).mean()
            v = (spd * np.cos(frame)).groupby(start_bin).mean()
            agg = np.mod(np.arctan2(u, v), 2 * np.pi)
        elif variable == "wind_speed_min":
            agg = g.min()
        elif variable == "wind_speed_max":
            agg = g.max()
        elif variable.endswith("_dispersion"):
            base = frame  # pooled with the matching mean when present
            mean_name = variable.removesuffix("_dispersion")
            means = profile.variable(mean_name) if mean_name in profile.variables else None
            agg = (base**2).groupby(start_bin).mean()
            if means is not None:
                agg = agg + means.groupby(start_bin).var(ddof=0)
            agg = np.sqrt(agg)
        elif variable == "availability":
            agg = g.mean() * (g.count() / expected)
        else:
            agg = g.mean()
        for h in heights:
            if h in agg.columns:
                out[(variable, h)] = agg[h]
    index = pd.DatetimeIndex(sorted(grouped.groups.keys()))
    if "availability" not in profile.variables and count is not None:
        for h in heights:
            out[("availability", h)] = 100.0 * count[h] / expected
    frame = pd.DataFrame(out).reindex(index)
    if min_coverage > 0 and count is not None:
        share = (count / expected).reindex(index)
        for h in heights:
            bad = share[h] < min_coverage
            for variable in profile.variables:
                if (variable, h) in frame.columns and variable != "availability":
                    frame.loc[bad, (variable, h)] = np.nan
    frame.columns = pd.MultiIndex.from_tuples(frame.columns, names=["variable", "height"])
    frame.index = pd.DatetimeIndex(index, name="interval_start")
    met = (
        profile.met.groupby(start_bin).mean(numeric_only=True).reindex(index)
        if len(profile.met.columns)
        else pd.DataFrame(index=frame.index)
    )
    met.index = frame.index
    metadata = dict(profile.metadata)
    metadata["resampled_from"] = str(profile.averaging_period)
    metadata.setdefault("file_labelling", profile.labelling)
    return replace(
        profile,
        data=frame,
        interval_end=pd.DatetimeIndex(frame.index + period, name="interval_end"),
        averaging_period=period,
        labelling=profile.labelling if profile.labelling in LABELLINGS else "end",
        met=met,
        metadata=metadata,
    )


# ----------------------------------------------------------------------------------------
# description (for ``kitewind inspect``)


def describe_lidar(profile: LidarProfile) -> dict[str, Any]:
    """Summary of a profile for ``kitewind inspect``: JSON-serialisable.

    Returns
    -------
    dict
        ``format``, ``source``, ``serial``, ``site``, ``heights`` [m], ``averaging_period_s``
        [s], ``labelling``, ``intervals``, ``start``/``end`` (ISO UTC, first interval start and
        last interval end), ``variables``, ``availability`` per height [%] (mean of the
        availability column, or the share of intervals with a wind speed) and
        ``valid_wind_speed`` per height (count).
    """
    availability: dict[str, float | None] = {}
    valid: dict[str, int] = {}
    speed = profile.variable("wind_speed") if "wind_speed" in profile.variables else None
    avail = profile.variable("availability") if "availability" in profile.variables else None
    for h in profile.heights:
        key = f"{h:g}"
        if avail is not None and h in avail.columns:
            value = avail[h].mean()
        elif speed is not None and len(speed):
            value = 100.0 * speed[h].notna().mean()
        else:
            value = math.nan
        availability[key] = None if not np.isfinite(value) else round(float(value), 2)
        valid[key] = int(speed[h].notna().sum()) if speed is not None and h in speed.columns else 0
    return {
        "kind": "lidar",
        "format": profile.format,
        "source": profile.source,
        "serial": profile.serial,
        "site": profile.site,
        "heights": [float(h) for h in profile.heights],
        "averaging_period_s": profile.averaging_period.total_seconds(),
        "labelling": profile.labelling,
        "intervals": len(profile),
        "start": profile.interval_start[0].isoformat() if len(profile) else None,
        "end": profile.interval_end[-1].isoformat() if len(profile) else None,
        "variables": list(profile.variables),
        "availability": availability,
        "valid_wind_speed": valid,
    }


# ----------------------------------------------------------------------------------------
# detection and dispatch


def _sniff(path: Path, n: int = 65536) -> str:
    with open(path, "rb") as handle:
        return handle.read(n).decode("latin-1")


def _is_tidy(head: str, path: Path) -> bool:
    first = head.lstrip("\ufeff").splitlines()[0] if head.strip() else ""
    names = {c.strip() for c in first.split(",")}
    return (
        "height" in names
        and bool(names & set(VARIABLES))
        and bool(names & {"time", "interval_start"})
    )


def _formats() -> dict[str, tuple[Callable[[str, Path], bool], Callable[..., LidarProfile]]]:
    from . import lidar_in_log, windcube, zephir

    return {
        "windcube_sta": (windcube.sniff_sta, windcube.read_windcube_sta),
        "windcube_rtd": (windcube.sniff_rtd, windcube.read_windcube_rtd),
        "zephir_csv": (zephir.sniff_zephir, zephir.read_zephir_csv),
        "lidar_in_log": (lidar_in_log.sniff_lidar_in_log, lidar_in_log.read_lidar_in_log),
        "tidy_csv": (_is_tidy, read_lidar_csv),
    }


#: Lidar formats :func:`read_lidar` can read, in detection order.
LIDAR_FORMATS: tuple[str, ...] = (
    "windcube_sta",
    "windcube_rtd",
    "zephir_csv",
    "lidar_in_log",
    "tidy_csv",
)


def detect_lidar_format(path: PathLike) -> str | None:
    """Name of the lidar format of a file, or ``None`` if no reader recognises it."""
    path = Path(path)
    if not path.is_file():
        return None
    head = _sniff(path)
    for name, (sniff, _) in _formats().items():
        if sniff(head, path):
            return name
    return None


def read_lidar(
    path: PathLike, *, format: str | None = None, height_offset: float = 0.0
) -> LidarProfile:
    """Read any supported lidar file into a :class:`LidarProfile`.

    Parameters
    ----------
    path : path
        The file.
    format : str, optional
        One of :data:`LIDAR_FORMATS`; detected from the content if omitted.
    height_offset : float
        Added to the file's heights, for an installation offset the header does not give. [m]

    Returns
    -------
    LidarProfile

    Raises
    ------
    UnknownFormatError
        If no reader recognises the file (the message lists the formats tried).
    FormatError
        If the file is recognised but malformed.
    FileNotFoundError
        If the file does not exist.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(2, "No such file or directory", str(path))
    formats = _formats()
    if format is None:
        format = detect_lidar_format(path)
        if format is None:
            raise UnknownFormatError(
                f"{path}: not a recognised lidar file (tried {', '.join(LIDAR_FORMATS)}); "
                "pass format=... (CLI: --lidar-format) or convert to the tidy CSV "
                "'interval_start,interval_end,"
                "height,wind_speed,wind_direction')"
            )
    if format not in formats:
        raise UnknownFormatError(
            f"unknown lidar format {format!r}; choose one of {', '.join(LIDAR_FORMATS)}"
        )
    return formats[format][1](path, height_offset=height_offset)
