"""Ten-minute comparison of estimated wind with a ground lidar, altitude by altitude.

Follows IEA Wind RP18 / Carbon Trust OWA practice (``../shared/DESIGN.md``,
"Wind-assessment conventions"):

- windows are the lidar's own intervals (10 min; shorter lidar intervals are aggregated to
  10 min on the clock grid first), so the lidar's END labelling is respected;
- per window the estimate gives the kite height min/mean/max, the SCALAR mean wind speed (as
  lidars report it; the speed of the mean vector is given beside it), the VECTOR-mean
  direction and the coverage, the share of the window with converged estimates;
- two matches, both reported: ``at_kite_height`` (the lidar profile interpolated linearly to
  the window's mean kite height, never extrapolated) and ``per_height`` (for each lidar
  height, only kite samples within ``±height_band`` of it);
- KPIs: n, bias, RMSE, MAE, slope of the regression through the origin and its R² for lidar
  speeds above 2 m/s; direction bias (mean wrapped difference), RMSE, regression slope,
  offset and R², differences wrapped to (−180°, 180°]; each graded against the RP18 best-
  practice and minimum criteria.

Tables produced here are report outputs: directions in them are degrees (FROM, clockwise
from true north), like the estimator's results table.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ..circular import vector_mean_direction, wrap_degrees
from ..data_formats.lidar import LidarProfile, resample_profile
from ..exceptions import FormatError, MissingColumnError

KAPPA = 0.4  # von Kármán constant used by the log law
STANDARD_AIR_DENSITY = 1.225  # [kg/m^3], ISA sea level
GAS_CONSTANT_DRY_AIR = 287.05  # [J/(kg K)]

#: RP18 / OWA acceptance criteria. Ranges are (low, high) inclusive, scalars are bounds.
CRITERIA: dict[str, dict[str, Any]] = {
    "speed_slope": {"best": (0.98, 1.02), "minimum": (0.97, 1.03)},
    "speed_r2": {"best": 0.98, "minimum": 0.97},
    "direction_slope": {"best": (0.97, 1.03), "minimum": (0.95, 1.05)},
    "direction_offset": {"best": 5.0, "minimum": 10.0},
    "direction_r2": {"best": 0.97, "minimum": 0.95},
}

GRADES: tuple[str, ...] = ("best", "minimum", "fail", "n/a")


@dataclass(frozen=True)
class ComparisonSettings:
    """Options of the ten-minute comparison.

    Parameters
    ----------
    period : str
        Window length; lidar files with shorter intervals are aggregated to it.
    coverage_threshold : float
        Minimum share of a window with converged estimates for the window to count. [-]
    height_band : float
        Half-width of the height band around each lidar height (per-height match). [m]
    band_min_duration : float
        Minimum time the kite must spend in a band during a window. [s]
    min_speed : float
        Pairs with a lidar speed at or below this are left out of the KPIs. [m/s]
    lidar_min_availability : float
        Lidar values with a lower data availability are ignored. [%]
    air_density : float or None
        Used for the wind power density; ``None``: from the lidar's temperature and pressure
        over the valid windows (``ρ = p / (R T)``, dry air), else 1.225. [kg/m^3]
    min_pairs : int
        Fewer pairs than this give grade ``"n/a"``.
    """

    period: str = "10min"
    coverage_threshold: float = 0.8
    height_band: float = 10.0
    band_min_duration: float = 60.0
    min_speed: float = 2.0
    lidar_min_availability: float = 80.0
    air_density: float | None = None
    min_pairs: int = 3

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class Comparison:
    """Result of :func:`compare`.

    Attributes
    ----------
    windows : DataFrame
        One row per lidar interval overlapping the estimate (see :func:`ten_minute_windows`).
    per_height : DataFrame
        One row per window and lidar height (see :func:`match_per_height`).
    kpis : DataFrame
        One row per match and height (``"all"`` for the pooled row), see :func:`kpi_table`.
    shear : DataFrame
        Power-law and log-law fits (see :func:`shear_table`).
    power_density : DataFrame
        Wind power density by height (see :func:`power_density_table`).
    profile : LidarProfile
        The (aggregated) lidar profile compared with.
    settings : ComparisonSettings
        With ``air_density`` resolved to the value used.
    air_density_source : str
        ``"given"``, ``"lidar"`` (temperature and pressure) or ``"standard"`` (1.225).
    """

    windows: pd.DataFrame
    per_height: pd.DataFrame
    kpis: pd.DataFrame
    shear: pd.DataFrame
    power_density: pd.DataFrame
    profile: LidarProfile
    settings: ComparisonSettings = field(default_factory=ComparisonSettings)
    air_density_source: str = "standard"


# ----------------------------------------------------------------------------------------
# angles


# ----------------------------------------------------------------------------------------
# estimate table


REQUIRED_ESTIMATE_COLUMNS: tuple[str, ...] = ("time", "height", "wind_speed", "wind_direction")


def prepare_estimate(estimate: pd.DataFrame) -> pd.DataFrame:
    """Check and normalise an estimator results table (UTC ``time``, sorted, ``converged``).

    Raises
    ------
    MissingColumnError
        If a required column is absent.
    """
    missing = [c for c in REQUIRED_ESTIMATE_COLUMNS if c not in estimate.columns]
    if missing and "time" in missing and isinstance(estimate.index, pd.DatetimeIndex):
        estimate = estimate.rename_axis("time").reset_index()
        missing.remove("time")
    if missing:
        raise MissingColumnError(f"estimate table lacks column(s) {', '.join(missing)}")
    frame = estimate.copy()
    time = pd.to_datetime(frame["time"], utc=True)
    frame["time"] = time
    if "converged" not in frame.columns:
        frame["converged"] = True
    frame["converged"] = frame["converged"].fillna(False).astype(bool)
    frame = frame.sort_values("time", kind="stable").reset_index(drop=True)
    return frame


def sample_interval(time: pd.Series) -> float:
    """Median spacing of the estimate's time stamps. [s]"""
    t = pd.DatetimeIndex(time).as_unit("ns").asi8
    if len(t) < 2:
        return 0.0
    d = np.diff(t) / 1e9
    d = d[d > 0]
    return float(np.median(d)) if len(d) else 0.0


def _window_index(time: pd.Series, profile: LidarProfile) -> np.ndarray:
    """Index of the lidar interval [start, end) holding each sample, -1 if none."""
    t = pd.DatetimeIndex(time).as_unit("ns").asi8
    starts = profile.interval_start.as_unit("ns").asi8
    ends = profile.interval_end.as_unit("ns").asi8
    idx = np.searchsorted(starts, t, side="right") - 1
    ok = (idx >= 0) & (t < ends[np.clip(idx, 0, None)])
    return np.where(ok, idx, -1)


def _lidar_frames(
    profile: LidarProfile, min_availability: float
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """Lidar speed [m/s], direction [deg] and availability [%], low-availability masked."""
    speed = profile.variable("wind_speed")
    if "wind_direction" in profile.variables:
        direction = np.rad2deg(profile.variable("wind_direction"))
    else:
        direction = speed * np.nan
    if "availability" in profile.variables:
        avail = profile.variable("availability").reindex(columns=speed.columns)
        low = avail < min_availability
        speed, direction = speed.mask(low), direction.mask(low)
    else:
        avail = speed.notna() * 100.0
    direction = direction.mask(speed.isna())
    return speed, direction, avail


def interpolate_profile(
    heights: np.ndarray, speed: np.ndarray, direction: np.ndarray, z: float
) -> tuple[float, float]:
    """Lidar speed and direction at height ``z``, linear between the nearest valid heights.

    Direction is interpolated along the shorter arc, so halfway between 350° and 10° is 0°;
    outside the range of valid heights the result is NaN (no extrapolation).

    Parameters
    ----------
    heights : array
        Lidar heights, ascending. [m]
    speed, direction : array
        Values at those heights. [m/s], [deg]
    z : float
        Target height. [m]

    Returns
    -------
    (float, float)
        Speed [m/s] and direction [deg].
    """
    ok = np.isfinite(speed)
    if not np.isfinite(z) or ok.sum() == 0:
        return math.nan, math.nan
    h, u = heights[ok], speed[ok]
    if z < h[0] - 1e-9 or z > h[-1] + 1e-9:
        return math.nan, math.nan
    s_interp = float(np.interp(z, h, u))
    okd = ok & np.isfinite(direction)
    if okd.sum() == 0:
        return s_interp, math.nan
    hd = heights[okd]
    if z < hd[0] - 1e-9 or z > hd[-1] + 1e-9:
        return s_interp, math.nan
    # linear along the shorter arc between the neighbouring heights
    unwrapped = np.rad2deg(np.unwrap(np.deg2rad(direction[okd])))
    d = float(np.mod(np.interp(z, hd, unwrapped), 360.0))
    return s_interp, d


def ten_minute_windows(
    estimate: pd.DataFrame, profile: LidarProfile, *, settings: ComparisonSettings | None = None
) -> pd.DataFrame:
    """Ten-minute statistics of the estimate in the lidar intervals, with the lidar at kite height.

    Parameters
    ----------
    estimate : DataFrame
        Results table (``time``, ``height`` [m], ``wind_speed`` [m/s], ``wind_direction``
        [deg], ``converged``).
    profile : LidarProfile
        Lidar profile with intervals of ``settings.period``.
    settings : ComparisonSettings, optional

    Returns
    -------
    DataFrame
        ``interval_start``, ``interval_end`` (UTC), ``n_samples``, ``n_converged``,
        ``coverage`` [-], ``valid`` (coverage ≥ threshold), ``height_min``, ``height_mean``,
        ``height_max`` [m], ``wind_speed`` (scalar mean) and ``wind_speed_vector`` (speed of
        the mean vector) [m/s], ``wind_speed_sample_std`` (spread of the estimate in the
        window) and ``wind_speed_uncertainty`` (mean of the estimator's ``wind_speed_std``)
        [m/s], ``wind_direction`` (vector mean)
        [deg], ``lidar_wind_speed``, ``lidar_wind_direction`` at the mean kite height, and
        ``lidar_in_range`` (the mean height lies within the lidar's valid heights).
    """
    settings = settings or ComparisonSettings()
    est = prepare_estimate(estimate)
    dt = sample_interval(est["time"])
    period_s = profile.averaging_period.total_seconds()
    widx = _window_index(est["time"], profile)
    use = (widx >= 0) & est["converged"].to_numpy() & np.isfinite(est["wind_speed"].to_numpy(float))
    total = pd.Series(widx[widx >= 0]).value_counts()
    sub = est.loc[use, ["height", "wind_speed", "wind_direction"]].astype(float).copy()
    sub["unc"] = est.loc[use, "wind_speed_std"].astype(float) if "wind_speed_std" in est else np.nan
    sub["w"] = widx[use]
    rad = np.deg2rad(sub["wind_direction"].to_numpy())
    sub["_s"] = sub["wind_speed"] * np.sin(rad)
    sub["_c"] = sub["wind_speed"] * np.cos(rad)
    g = sub.groupby("w")
    stats = pd.DataFrame(
        {
            "n_converged": g.size(),
            "height_min": g["height"].min(),
            "height_mean": g["height"].mean(),
            "height_max": g["height"].max(),
            "wind_speed": g["wind_speed"].mean(),
            "wind_speed_sample_std": g["wind_speed"].std(ddof=0),
            "wind_speed_uncertainty": g["unc"].mean(),
            "_s": g["_s"].mean(),
            "_c": g["_c"].mean(),
        }
    )
    windows_used = np.unique(widx[widx >= 0])
    out = pd.DataFrame(index=windows_used)
    out["interval_start"] = profile.interval_start[windows_used]
    out["interval_end"] = profile.interval_end[windows_used]
    out["n_samples"] = total.reindex(windows_used).fillna(0).astype(int).to_numpy()
    out = out.join(stats)
    out["n_converged"] = out["n_converged"].fillna(0).astype(int)
    out["coverage"] = np.clip(out["n_converged"] * dt / period_s, 0.0, 1.0) if dt > 0 else 0.0
    out["valid"] = out["coverage"] >= settings.coverage_threshold
    out["wind_speed_vector"] = np.hypot(out["_s"], out["_c"])
    out["wind_direction"] = np.mod(np.rad2deg(np.arctan2(out["_s"], out["_c"])), 360.0)
    out = out.drop(columns=["_s", "_c"])
    speed, direction, _ = _lidar_frames(profile, settings.lidar_min_availability)
    heights = np.asarray(speed.columns, dtype=float)
    ls, ld, inr = [], [], []
    for w, z in zip(out.index, out["height_mean"], strict=True):
        s, d = interpolate_profile(
            heights, speed.iloc[w].to_numpy(float), direction.iloc[w].to_numpy(float), z
        )
        ls.append(s)
        ld.append(d)
        inr.append(bool(np.isfinite(s)))
    out["lidar_wind_speed"] = ls
    out["lidar_wind_direction"] = ld
    out["lidar_in_range"] = inr
    return out.reset_index(drop=True)


def match_per_height(
    estimate: pd.DataFrame, profile: LidarProfile, *, settings: ComparisonSettings | None = None
) -> pd.DataFrame:
    """Pair each lidar height with the kite samples within ``±height_band`` of it, per window.

    Returns
    -------
    DataFrame
        ``interval_start``, ``interval_end``, ``height`` (lidar) [m], ``n_samples``,
        ``duration`` [s], ``kite_height_mean`` [m], ``wind_speed`` (scalar mean) [m/s],
        ``wind_direction`` (vector mean) [deg], ``lidar_wind_speed`` [m/s],
        ``lidar_wind_direction`` [deg], ``lidar_availability`` [%], ``window_coverage`` (share
        of the whole window with converged estimates) [-], ``valid`` (duration ≥
        ``band_min_duration``, window coverage ≥ ``coverage_threshold`` and a lidar value).
    """
    settings = settings or ComparisonSettings()
    est = prepare_estimate(estimate)
    dt = sample_interval(est["time"])
    widx = _window_index(est["time"], profile)
    base = (
        (widx >= 0) & est["converged"].to_numpy() & np.isfinite(est["wind_speed"].to_numpy(float))
    )
    z = est["height"].to_numpy(float)
    u = est["wind_speed"].to_numpy(float)
    rad = np.deg2rad(est["wind_direction"].to_numpy(float))
    speed, direction, avail = _lidar_frames(profile, settings.lidar_min_availability)
    period_s = profile.averaging_period.total_seconds()
    converged_per_window = pd.Series(widx[base]).value_counts()
    rows = []
    for h in speed.columns:
        m = base & (np.abs(z - h) <= settings.height_band)
        if not m.any():
            continue
        frame = pd.DataFrame(
            {
                "w": widx[m],
                "z": z[m],
                "u": u[m],
                "s": u[m] * np.sin(rad[m]),
                "c": u[m] * np.cos(rad[m]),
            }
        )
        g = frame.groupby("w")
        part = pd.DataFrame(
            {
                "n_samples": g.size(),
                "kite_height_mean": g["z"].mean(),
                "wind_speed": g["u"].mean(),
                "_s": g["s"].mean(),
                "_c": g["c"].mean(),
            }
        )
        w = part.index.to_numpy()
        part["height"] = float(h)
        part["interval_start"] = profile.interval_start[w]
        part["interval_end"] = profile.interval_end[w]
        part["duration"] = part["n_samples"] * dt
        part["wind_direction"] = np.mod(np.rad2deg(np.arctan2(part["_s"], part["_c"])), 360.0)
        part["lidar_wind_speed"] = speed[h].to_numpy(float)[w]
        part["lidar_wind_direction"] = direction[h].to_numpy(float)[w]
        part["lidar_availability"] = avail[h].to_numpy(float)[w] if h in avail.columns else np.nan
        n_conv = converged_per_window.reindex(w).fillna(0).to_numpy(float)
        part["window_coverage"] = np.clip(n_conv * dt / period_s, 0.0, 1.0) if dt > 0 else 0.0
        rows.append(part.drop(columns=["_s", "_c"]))
    columns = [
        "interval_start",
        "interval_end",
        "height",
        "n_samples",
        "duration",
        "kite_height_mean",
        "wind_speed",
        "wind_direction",
        "lidar_wind_speed",
        "lidar_wind_direction",
        "lidar_availability",
        "window_coverage",
        "valid",
    ]
    if not rows:
        return pd.DataFrame(columns=columns)
    out = pd.concat(rows, ignore_index=True)
    out["valid"] = (
        (out["duration"] >= settings.band_min_duration)
        & (out["window_coverage"] >= settings.coverage_threshold)
        & out["lidar_wind_speed"].notna()
    )
    return out.sort_values(["interval_start", "height"], kind="stable").reset_index(drop=True)[
        columns
    ]


# ----------------------------------------------------------------------------------------
# KPIs


def _grade_range(value: float, key: str) -> str:
    if not np.isfinite(value):
        return "n/a"
    best, minimum = CRITERIA[key]["best"], CRITERIA[key]["minimum"]
    if best[0] <= value <= best[1]:
        return "best"
    if minimum[0] <= value <= minimum[1]:
        return "minimum"
    return "fail"


def _grade_above(value: float, key: str) -> str:
    if not np.isfinite(value):
        return "n/a"
    if value > CRITERIA[key]["best"]:
        return "best"
    if value > CRITERIA[key]["minimum"]:
        return "minimum"
    return "fail"


def _grade_below(value: float, key: str) -> str:
    if not np.isfinite(value):
        return "n/a"
    if abs(value) < CRITERIA[key]["best"]:
        return "best"
    if abs(value) < CRITERIA[key]["minimum"]:
        return "minimum"
    return "fail"


def worst_grade(grades: list[str]) -> str:
    """The worst of several grades (``fail`` > ``n/a`` > ``minimum`` > ``best``)."""
    for g in ("fail", "n/a", "minimum", "best"):
        if g in grades:
            return g
    return "n/a"


def speed_kpis(
    estimate: np.ndarray, reference: np.ndarray, *, min_speed: float = 2.0, min_pairs: int = 3
) -> dict[str, Any]:
    """Wind-speed KPIs of estimate against reference (lidar) ten-minute means.

    Pairs with both values finite and ``reference > min_speed`` are used.

    Returns
    -------
    dict
        ``n``, ``bias`` (mean estimate − reference), ``rmse``, ``mae`` [m/s], ``slope`` of
        the least-squares line through the origin ``estimate = slope · reference``,
        ``r2`` of that line (``1 − SS_res / SS_tot`` with SS_tot about the mean), and the
        grades ``slope_grade``, ``r2_grade``, ``grade`` (the worse of the two).
    """
    y, x = np.asarray(estimate, float), np.asarray(reference, float)
    ok = np.isfinite(x) & np.isfinite(y) & (x > min_speed)
    x, y = x[ok], y[ok]
    n = int(ok.sum())
    out: dict[str, Any] = {"n": n}
    if n == 0:
        out.update(bias=math.nan, rmse=math.nan, mae=math.nan, slope=math.nan, r2=math.nan)
    else:
        e = y - x
        slope = float(np.dot(x, y) / np.dot(x, x))
        ss_res = float(np.sum((y - slope * x) ** 2))
        ss_tot = float(np.sum((y - y.mean()) ** 2))
        r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else (1.0 if ss_res < 1e-12 else math.nan)
        out.update(
            bias=float(e.mean()),
            rmse=float(np.sqrt(np.mean(e**2))),
            mae=float(np.mean(np.abs(e))),
            slope=slope,
            r2=float(r2),
        )
    if n < min_pairs:
        out.update(slope_grade="n/a", r2_grade="n/a", grade="n/a")
    else:
        out["slope_grade"] = _grade_range(out["slope"], "speed_slope")
        out["r2_grade"] = _grade_above(out["r2"], "speed_r2")
        out["grade"] = worst_grade([out["slope_grade"], out["r2_grade"]])
    return out


def direction_kpis(
    estimate: np.ndarray,
    reference: np.ndarray,
    *,
    reference_speed: np.ndarray | None = None,
    min_speed: float = 2.0,
    min_pairs: int = 3,
) -> dict[str, Any]:
    """Wind-direction KPIs of estimate against reference, differences wrapped to (−180, 180].

    The reference directions are unwrapped around their circular mean and the estimate is
    placed within ±180° of its reference; then ``estimate = slope · reference + offset`` is
    fitted by least squares.

    Parameters
    ----------
    estimate, reference : array
        Directions, FROM, clockwise from north. [deg]
    reference_speed : array, optional
        Pairs with ``reference_speed <= min_speed`` are left out. [m/s]

    Returns
    -------
    dict
        ``n``, ``bias`` (circular mean of wrapped differences), ``rmse``, ``mae`` [deg],
        ``slope`` [-], ``offset`` [deg], ``r2`` [-], and grades ``slope_grade``,
        ``offset_grade``, ``r2_grade``, ``grade``.
    """
    y, x = np.asarray(estimate, float), np.asarray(reference, float)
    ok = np.isfinite(x) & np.isfinite(y)
    if reference_speed is not None:
        rs = np.asarray(reference_speed, float)
        ok &= np.isfinite(rs) & (rs > min_speed)
    x, y = x[ok], y[ok]
    n = int(ok.sum())
    out: dict[str, Any] = {"n": n}
    if n == 0:
        out.update(
            bias=math.nan, rmse=math.nan, mae=math.nan, slope=math.nan, offset=math.nan, r2=math.nan
        )
    else:
        e = wrap_degrees(y - x)
        centre = vector_mean_direction(x)
        centre = 180.0 if not np.isfinite(centre) else centre
        xu = centre + wrap_degrees(x - centre)
        yu = xu + e
        bias = float(
            wrap_degrees(
                vector_mean_direction(e) if np.isfinite(vector_mean_direction(e)) else e.mean()
            )
        )
        if n >= 2 and np.ptp(xu) > 0:
            slope, offset = np.polyfit(xu, yu, 1)
            pred = slope * xu + offset
            ss_res = float(np.sum((yu - pred) ** 2))
            ss_tot = float(np.sum((yu - yu.mean()) ** 2))
            r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else math.nan
        else:
            slope, offset, r2 = math.nan, math.nan, math.nan
        out.update(
            bias=bias,
            rmse=float(np.sqrt(np.mean(e**2))),
            mae=float(np.mean(np.abs(e))),
            slope=float(slope),
            offset=float(offset),
            r2=float(r2),
        )
    if n < min_pairs:
        out.update(slope_grade="n/a", offset_grade="n/a", r2_grade="n/a", grade="n/a")
    else:
        out["slope_grade"] = _grade_range(out["slope"], "direction_slope")
        out["offset_grade"] = _grade_below(out["offset"], "direction_offset")
        out["r2_grade"] = _grade_above(out["r2"], "direction_r2")
        out["grade"] = worst_grade([out["slope_grade"], out["offset_grade"], out["r2_grade"]])
    return out


def _kpi_row(
    match: str, height: Any, est_u, lid_u, est_d, lid_d, settings: ComparisonSettings
) -> dict[str, Any]:
    s = speed_kpis(est_u, lid_u, min_speed=settings.min_speed, min_pairs=settings.min_pairs)
    d = direction_kpis(
        est_d,
        lid_d,
        reference_speed=lid_u,
        min_speed=settings.min_speed,
        min_pairs=settings.min_pairs,
    )
    row: dict[str, Any] = {"match": match, "height": height}
    row.update({f"speed_{k}": v for k, v in s.items()})
    row.update({f"direction_{k}": v for k, v in d.items()})
    row["grade"] = worst_grade([s["grade"], d["grade"]])
    return row


def kpi_table(
    windows: pd.DataFrame, per_height: pd.DataFrame, *, settings: ComparisonSettings | None = None
) -> pd.DataFrame:
    """KPIs per match and height, plus a pooled ``"all"`` row per match.

    ``at_kite_height`` uses the valid windows with the lidar interpolated to the mean kite
    height (rows per nearest lidar height are not formed: the kite moves between them);
    ``per_height`` uses the valid (window, height) pairs.

    Returns
    -------
    DataFrame
        Columns ``match``, ``height`` (m or ``"all"``), ``speed_n``, ``speed_bias``,
        ``speed_rmse``, ``speed_mae`` [m/s], ``speed_slope``, ``speed_r2``, grades,
        ``direction_n``, ``direction_bias``, ``direction_rmse``, ``direction_mae``,
        ``direction_offset`` [deg], ``direction_slope``, ``direction_r2``, grades, ``grade``.
    """
    settings = settings or ComparisonSettings()
    rows = []
    w = windows[windows["valid"] & windows["lidar_in_range"]] if len(windows) else windows
    rows.append(
        _kpi_row(
            "at_kite_height",
            "all",
            w.get("wind_speed", []),
            w.get("lidar_wind_speed", []),
            w.get("wind_direction", []),
            w.get("lidar_wind_direction", []),
            settings,
        )
    )
    p = per_height[per_height["valid"].astype(bool)] if len(per_height) else per_height
    rows.append(
        _kpi_row(
            "per_height",
            "all",
            p.get("wind_speed", []),
            p.get("lidar_wind_speed", []),
            p.get("wind_direction", []),
            p.get("lidar_wind_direction", []),
            settings,
        )
    )
    if len(p):
        for h, grp in p.groupby("height", sort=True):
            rows.append(
                _kpi_row(
                    "per_height",
                    float(h),
                    grp["wind_speed"],
                    grp["lidar_wind_speed"],
                    grp["wind_direction"],
                    grp["lidar_wind_direction"],
                    settings,
                )
            )
    return pd.DataFrame(rows)


# ----------------------------------------------------------------------------------------
# site assessment


def power_law_fit(
    heights: np.ndarray, speeds: np.ndarray, *, reference_height: float = 100.0
) -> dict[str, float]:
    """Fit ``U(z) = U_r (z / z_r)^α`` by least squares in log–log space.

    Parameters
    ----------
    heights : array
        [m]
    speeds : array
        Mean speeds at those heights. [m/s]
    reference_height : float
        z_r. [m]

    Returns
    -------
    dict
        ``alpha`` [-], ``reference_height`` [m], ``reference_speed`` [m/s], ``r2`` [-]
        (in log space), ``n_heights``; NaN with fewer than two heights.
    """
    z, u = np.asarray(heights, float), np.asarray(speeds, float)
    ok = np.isfinite(z) & np.isfinite(u) & (z > 0) & (u > 0)
    out = {
        "alpha": math.nan,
        "reference_height": float(reference_height),
        "reference_speed": math.nan,
        "r2": math.nan,
        "n_heights": int(ok.sum()),
    }
    if ok.sum() < 2 or np.ptp(z[ok]) == 0:
        return out
    lx, ly = np.log(z[ok] / reference_height), np.log(u[ok])
    alpha, b = np.polyfit(lx, ly, 1)
    pred = alpha * lx + b
    ss_tot = float(np.sum((ly - ly.mean()) ** 2))
    out.update(
        alpha=float(alpha),
        reference_speed=float(np.exp(b)),
        r2=float(1 - np.sum((ly - pred) ** 2) / ss_tot) if ss_tot > 1e-12 else math.nan,
    )
    return out


def log_law_fit(heights: np.ndarray, speeds: np.ndarray) -> dict[str, float]:
    """Fit ``U(z) = (u*/κ) ln(z / z0)`` with κ = 0.4 (linear least squares of U on ln z).

    Returns
    -------
    dict
        ``z0`` [m], ``friction_velocity`` u* [m/s], ``r2`` [-], ``n_heights``; ``z0`` is NaN
        when speed does not increase with height.
    """
    z, u = np.asarray(heights, float), np.asarray(speeds, float)
    ok = np.isfinite(z) & np.isfinite(u) & (z > 0)
    out = {
        "z0": math.nan,
        "friction_velocity": math.nan,
        "r2": math.nan,
        "n_heights": int(ok.sum()),
    }
    if ok.sum() < 2 or np.ptp(z[ok]) == 0:
        return out
    lz = np.log(z[ok])
    a, b = np.polyfit(lz, u[ok], 1)  # U = a ln z + b, a = u*/κ, b = -a ln z0
    pred = a * lz + b
    ss_tot = float(np.sum((u[ok] - u[ok].mean()) ** 2))
    out["r2"] = float(1 - np.sum((u[ok] - pred) ** 2) / ss_tot) if ss_tot > 1e-12 else math.nan
    if a > 1e-9 * max(1.0, float(np.mean(np.abs(u[ok])))):
        out.update(z0=float(np.exp(-b / a)), friction_velocity=float(KAPPA * a))
    return out


def shear_table(
    per_height: pd.DataFrame,
    windows: pd.DataFrame,
    profile: LidarProfile,
    *,
    settings: ComparisonSettings | None = None,
) -> pd.DataFrame:
    """Power-law and log-law fits of mean profiles.

    Rows: ``estimate`` (mean of the per-height matches at each lidar height within the
    operating range), ``lidar_same_windows`` (the lidar at the same windows and heights) and
    ``lidar_all_heights`` (the lidar at every height, over the valid windows). Mean profiles
    built from different windows at different heights mix times: read them as a site
    average, not an instantaneous profile.

    Returns
    -------
    DataFrame
        ``profile``, ``heights`` (min–max) [m], ``n_heights``, ``alpha``,
        ``reference_speed`` (at 100 m) [m/s], ``power_r2``, ``z0`` [m],
        ``friction_velocity`` [m/s], ``log_r2``.
    """
    settings = settings or ComparisonSettings()
    rows = []

    def add(name: str, z: np.ndarray, u: np.ndarray) -> None:
        p, g = power_law_fit(z, u), log_law_fit(z, u)
        ok = np.isfinite(u)
        rows.append(
            {
                "profile": name,
                "height_min": float(np.min(z[ok])) if ok.any() else math.nan,
                "height_max": float(np.max(z[ok])) if ok.any() else math.nan,
                "n_heights": p["n_heights"],
                "alpha": p["alpha"],
                "reference_speed": p["reference_speed"],
                "power_r2": p["r2"],
                "z0": g["z0"],
                "friction_velocity": g["friction_velocity"],
                "log_r2": g["r2"],
            }
        )

    p = per_height[per_height["valid"].astype(bool)] if len(per_height) else per_height
    if len(p):
        mean = p.groupby("height")[["wind_speed", "lidar_wind_speed"]].mean()
        z = mean.index.to_numpy(float)
        add("estimate", z, mean["wind_speed"].to_numpy(float))
        add("lidar_same_windows", z, mean["lidar_wind_speed"].to_numpy(float))
    else:
        add("estimate", np.array([]), np.array([]))
        add("lidar_same_windows", np.array([]), np.array([]))
    speed, _, _ = _lidar_frames(profile, settings.lidar_min_availability)
    valid_starts = windows.loc[windows["valid"], "interval_start"] if len(windows) else []
    sel = (
        speed.loc[speed.index.isin(pd.DatetimeIndex(valid_starts))]
        if len(valid_starts)
        else speed.iloc[:0]
    )
    add(
        "lidar_all_heights",
        np.asarray(speed.columns, float),
        sel.mean().to_numpy(float) if len(sel) else np.full(len(speed.columns), np.nan),
    )
    return pd.DataFrame(rows)


def power_density(
    speeds: np.ndarray | pd.Series, *, air_density: float = STANDARD_AIR_DENSITY
) -> float:
    """Wind power density ``½ ρ mean(U³)`` (NOT ``½ ρ mean(U)³``). [W/m^2]

    Parameters
    ----------
    speeds : array
        Ten-minute mean speeds (NaN ignored). [m/s]
    air_density : float
        [kg/m^3]
    """
    u = np.asarray(speeds, float)
    u = u[np.isfinite(u)]
    if not len(u):
        return math.nan
    return float(0.5 * air_density * np.mean(u**3))


def power_density_table(
    per_height: pd.DataFrame,
    windows: pd.DataFrame,
    profile: LidarProfile,
    *,
    settings: ComparisonSettings | None = None,
) -> pd.DataFrame:
    """Wind power density by lidar height from ten-minute means.

    Returns
    -------
    DataFrame
        ``height`` [m], ``n_windows``, ``estimate`` and ``lidar_same_windows`` (over the
        per-height matches) and ``lidar_flight`` (the lidar over all valid windows) [W/m^2],
        ``estimate_mean_speed``, ``lidar_same_windows_mean_speed``, ``lidar_mean_speed``
        (all valid windows) [m/s].
    """
    settings = settings or ComparisonSettings()
    rho = settings.air_density if settings.air_density is not None else STANDARD_AIR_DENSITY
    speed, _, _ = _lidar_frames(profile, settings.lidar_min_availability)
    valid_starts = (
        pd.DatetimeIndex(windows.loc[windows["valid"], "interval_start"])
        if len(windows)
        else pd.DatetimeIndex([])
    )
    flight = speed.loc[speed.index.isin(valid_starts)]
    p = per_height[per_height["valid"].astype(bool)] if len(per_height) else per_height
    rows = []
    for h in speed.columns:
        grp = p[p["height"] == h] if len(p) else p
        rows.append(
            {
                "height": float(h),
                "n_windows": int(len(grp)),
                "estimate": power_density(grp["wind_speed"], air_density=rho)
                if len(grp)
                else math.nan,
                "lidar_same_windows": power_density(grp["lidar_wind_speed"], air_density=rho)
                if len(grp)
                else math.nan,
                "lidar_flight": power_density(flight[h], air_density=rho)
                if len(flight)
                else math.nan,
                "estimate_mean_speed": float(grp["wind_speed"].mean()) if len(grp) else math.nan,
                "lidar_same_windows_mean_speed": float(grp["lidar_wind_speed"].mean())
                if len(grp)
                else math.nan,
                "lidar_mean_speed": float(flight[h].mean()) if len(flight) else math.nan,
            }
        )
    return pd.DataFrame(rows)


# ----------------------------------------------------------------------------------------


def _air_density(
    profile: LidarProfile, windows: pd.DataFrame, given: float | None
) -> tuple[float, str]:
    """Air density to use and where it came from."""
    if given is not None:
        return float(given), "given"
    met = profile.met
    if {"temperature", "pressure"} <= set(met.columns) and len(windows):
        starts = pd.DatetimeIndex(windows.loc[windows["valid"], "interval_start"])
        sel = met.loc[met.index.isin(starts)]
        rho = (sel["pressure"] / (GAS_CONSTANT_DRY_AIR * sel["temperature"])).dropna()
        rho = rho[(rho > 0.5) & (rho < 1.6)]  # plausible near the ground
        if len(rho):
            return float(rho.mean()), "lidar"
    return STANDARD_AIR_DENSITY, "standard"


def compare(
    estimate: pd.DataFrame, profile: LidarProfile, *, settings: ComparisonSettings | None = None
) -> Comparison:
    """Run the whole ten-minute comparison of an estimate against a lidar profile.

    Parameters
    ----------
    estimate : DataFrame
        Estimator results table (see :func:`ten_minute_windows`).
    profile : LidarProfile
        Lidar profile; intervals shorter than ``settings.period`` are aggregated first.
    settings : ComparisonSettings, optional

    Returns
    -------
    Comparison

    Raises
    ------
    FormatError
        If the lidar has no wind speed or its intervals are longer than the window.
    MissingColumnError
        If the estimate lacks a required column.
    """
    settings = settings or ComparisonSettings()
    if "wind_speed" not in profile.variables:
        raise FormatError(f"lidar profile from {profile.source} has no wind speed")
    period = pd.Timedelta(settings.period)
    if profile.averaging_period < period:
        profile = resample_profile(profile, period)
    elif profile.averaging_period > period:
        raise FormatError(
            f"lidar intervals of {profile.averaging_period} are longer than the {period} windows"
        )
    windows = ten_minute_windows(estimate, profile, settings=settings)
    rho, rho_source = _air_density(profile, windows, settings.air_density)
    settings = dataclasses.replace(settings, air_density=rho)
    per_height = match_per_height(estimate, profile, settings=settings)
    kpis = kpi_table(windows, per_height, settings=settings)
    shear = shear_table(per_height, windows, profile, settings=settings)
    pd_table = power_density_table(per_height, windows, profile, settings=settings)
    return Comparison(
        windows=windows,
        per_height=per_height,
        kpis=kpis,
        shear=shear,
        power_density=pd_table,
        profile=profile,
        settings=settings,
        air_density_source=rho_source,
    )
