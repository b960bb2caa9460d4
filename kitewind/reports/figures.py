"""Figures of the site-assessment report: each function returns a matplotlib ``Figure``.

Figures are built with the object-oriented API (``matplotlib.figure.Figure``, no pyplot
state) inside ``matplotlib.style.context(STYLE)`` (``plt.style.context`` without importing
pyplot); nothing changes the global style at import.
Directions are shown in degrees (FROM, clockwise from true north). Heights are coloured from
a perceptual sequential colour map (viridis, its bright end cut). A figure with nothing to
show raises :class:`NoData` (the report prints the reason instead of empty axes); panels
without data are left out rather than drawn empty.
"""

from __future__ import annotations

import io
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import matplotlib
import matplotlib.dates
import matplotlib.image
import matplotlib.style
import matplotlib.ticker
import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .comparison import Assessment, _lidar_frames, vector_mean_direction, wrap_degrees

#: Report style (applied with ``plt.style.context``).
STYLE: dict[str, object] = {
    "figure.figsize": (9.0, 4.0),
    "figure.dpi": 100,
    "savefig.dpi": 100,
    "font.size": 9.5,
    "axes.titlesize": 10.5,
    "axes.labelsize": 9.5,
    "axes.grid": True,
    "grid.alpha": 0.35,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.fontsize": 8,
    "legend.frameon": False,
    "lines.linewidth": 1.4,
    "axes.prop_cycle": matplotlib.cycler(
        color=["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000"]
    ),
}

ESTIMATE_COLOR = "#000000"
BAND_COLOR = "#7a8793"
LIDAR_COLOR = "#D55E00"
KITE_COLOR = "#0072B2"


class NoData(Exception):
    """A figure has nothing to show; the message says why (printed in its place)."""


def _figure(**kwargs: object) -> Figure:
    return Figure(layout="constrained", **kwargs)


def _time_figure(height: float = 4.0) -> Figure:
    """A one-axes time-series figure with the legend to the right; fixed margins (a
    constrained layout costs as much as drawing the figure)."""
    fig = Figure(figsize=(9.0, height))
    fig.subplots_adjust(left=0.075, right=0.755, bottom=0.13 * 4.0 / height, top=0.92)
    return fig


def height_colours(heights: list[float] | np.ndarray) -> dict[float, tuple]:
    """Colour of each height from viridis (low heights dark, high heights bright)."""
    cmap = matplotlib.colormaps["viridis"]
    hs = sorted(float(h) for h in heights)
    if len(hs) == 1:
        return {hs[0]: cmap(0.35)}
    return {h: cmap(0.05 + 0.8 * i / (len(hs) - 1)) for i, h in enumerate(hs)}


def _naive(index: pd.DatetimeIndex) -> pd.DatetimeIndex:
    index = pd.DatetimeIndex(index)
    return index.tz_convert("UTC").tz_localize(None) if index.tz is not None else index


def _mid(windows: pd.DataFrame) -> pd.DatetimeIndex:
    start = pd.DatetimeIndex(windows["interval_start"])
    end = pd.DatetimeIndex(windows["interval_end"])
    return start + (end - start) / 2


def _regular(frame: pd.DataFrame, mids: pd.DatetimeIndex, period: pd.Timedelta) -> pd.DataFrame:
    """Rows on a regular grid of ``period`` (NaN where no window), so lines break at gaps."""
    frame = frame.set_axis(pd.DatetimeIndex(mids), axis=0)
    frame = frame[~frame.index.duplicated()]
    if len(frame) < 2:
        return frame
    grid = pd.date_range(frame.index[0], frame.index[-1], freq=period)
    if len(grid) > 20 * len(frame):
        return frame
    return frame.reindex(grid.union(frame.index))


def _time_axis(ax, start, end) -> None:  # noqa: ANN001
    ax.set_xlim(_naive(pd.DatetimeIndex([start]))[0], _naive(pd.DatetimeIndex([end]))[0])
    locator = matplotlib.dates.AutoDateLocator(minticks=3, maxticks=8)
    ax.xaxis.set_major_locator(locator)
    ax.xaxis.set_major_formatter(matplotlib.dates.ConciseDateFormatter(locator))
    ax.set_xlabel("time [UTC]")


def _flight_span(a: Assessment) -> tuple[pd.Timestamp, pd.Timestamp]:
    w = a.windows
    if len(w):
        return pd.Timestamp(w["interval_start"].min()), pd.Timestamp(w["interval_end"].max())
    s = a.series
    return pd.Timestamp(s.index.min()), pd.Timestamp(s.index.max())


def _signed(value: float, digits: int = 2) -> str:
    """``+0.12`` / ``-0.12`` / ``0.00`` (no ``-0.00``)."""
    v = round(float(value), digits)
    return f"{0.0:.{digits}f}" if v == 0 else f"{v:+.{digits}f}"


def _direction_axis(ax, values: np.ndarray, *, min_range: float = 20.0, axis: str = "y",  # noqa: ANN001
                    nbins: int = 8) -> None:
    """Integer-degree ticks (mod 360) over at least ``min_range`` degrees on the ``axis``
    (``"y"`` or ``"x"``) axis: no repeated labels."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if len(v):
        lo, hi = float(v.min()), float(v.max())
        if hi - lo < min_range:
            c = (hi + lo) / 2
            lo, hi = c - min_range / 2, c + min_range / 2
        pad = 0.08 * (hi - lo)
        (ax.set_xlim if axis == "x" else ax.set_ylim)(lo - pad, hi + pad)
    target = ax.xaxis if axis == "x" else ax.yaxis
    target.set_major_locator(
        matplotlib.ticker.MaxNLocator(nbins=nbins, integer=True, steps=[1, 2, 2.5, 5, 10])
    )
    target.set_major_formatter(
        matplotlib.ticker.FuncFormatter(lambda t, _: f"{np.mod(round(t), 360):.0f}")
    )


def _unwrap_around(values: np.ndarray, centre: float | None = None) -> tuple[np.ndarray, float]:
    v = np.asarray(values, float)
    if centre is None or not np.isfinite(centre):
        centre = vector_mean_direction(v)
        centre = 180.0 if not np.isfinite(centre) else centre
    return centre + wrap_degrees(v - centre), centre


def _lidar_heights_shown(a: Assessment) -> list[float]:
    """Lidar heights used (availability) and inside the kite's overall swept range."""
    if not a.has_lidar or not len(a.availability):
        return []
    w = a.windows[a.windows["valid"]] if len(a.windows) else a.windows
    if not len(w):
        return []
    lo, hi = float(w["height_p05"].min()), float(w["height_p95"].max())
    av = a.availability
    used = av.loc[av["lidar_used"].astype(bool), "height"].to_numpy(float)
    inside = [h for h in used if lo - a.settings.height_band <= h <= hi + a.settings.height_band]
    return inside


# ----------------------------------------------------------------------------------------
# profile (hero)


def _window_colours(n: int) -> list[tuple]:
    cmap = matplotlib.colormaps["cividis"]
    if n == 1:
        return [cmap(0.5)]
    return [cmap(0.1 + 0.8 * i / (n - 1)) for i in range(n)]


def figure_profile(a: Assessment) -> Figure:
    """Ten-minute profiles: speed and direction against height, ±1σ, kite height distribution.

    With profile states: each valid window's profile over its swept range (colour: time),
    the mean over the windows with its ±1σ band; without: the height-binned kite-sample
    means with their ±1σ (labelled so). Lidar points at every used height beside them.
    """
    ph = a.per_height
    if not a.n_valid or not len(ph):
        raise NoData("no valid ten-minute window: no profile to show")
    use_profile = a.has_profile_states and ph["profile_valid"].any()
    if use_profile:
        sel = ph[ph["profile_valid"].astype(bool)]
        ucol, scol, dcol, dscol = ("profile_wind_speed", "profile_wind_speed_std",
                                   "profile_wind_direction", "profile_wind_direction_std")
        label = "estimated profile (profile states)"
    else:
        sel = ph[ph["valid"].astype(bool)]
        ucol, scol, dcol, dscol = ("wind_speed", "wind_speed_std", "wind_direction",
                                   "wind_direction_std")
        label = f"kite samples within ±{a.settings.height_band:g} m (height-binned means)"
    if not len(sel):
        raise NoData("no valid (window, height) pair: no profile to show")
    with matplotlib.style.context(STYLE):
        fig = _figure(figsize=(9.0, 4.6))
        gs = fig.add_gridspec(1, 3, width_ratios=[1.0, 1.0, 0.45])
        ax_u = fig.add_subplot(gs[0])
        ax_d = fig.add_subplot(gs[1], sharey=ax_u)
        ax_h = fig.add_subplot(gs[2], sharey=ax_u)
        starts = sorted(sel["interval_start"].unique())
        colours = _window_colours(len(starts))
        centre = vector_mean_direction(sel[dcol])
        thin = len(starts) > 1
        for colour, start in zip(colours, starts, strict=True):
            g = sel[sel["interval_start"] == start].sort_values("height")
            if thin and use_profile:
                ax_u.plot(g[ucol], g["height"], color=colour, lw=0.8, alpha=0.7)
                dd, _ = _unwrap_around(g[dcol].to_numpy(float), centre)
                ax_d.plot(dd, g["height"], color=colour, lw=0.8, alpha=0.7)
        mean = sel.groupby("height").agg(u=(ucol, "mean"), s=(scol, "mean"), ds=(dscol, "mean"),
                                         n=(ucol, "size"))
        mean["d"] = [vector_mean_direction(g[dcol]) for _, g in sel.groupby("height")]
        z = mean.index.to_numpy(float)
        dmean, _ = _unwrap_around(mean["d"].to_numpy(float), centre)
        mean_label = f"mean of {len(starts)} window{'s' if len(starts) != 1 else ''}"
        if use_profile:
            ax_u.fill_betweenx(z, mean["u"] - mean["s"], mean["u"] + mean["s"],
                               color=BAND_COLOR, alpha=0.3, lw=0, label="±1σ (estimator)")
            ax_u.plot(mean["u"], z, color=ESTIMATE_COLOR, lw=2.0, marker="o", ms=3.5,
                      label=mean_label)
            ax_d.fill_betweenx(z, dmean - mean["ds"], dmean + mean["ds"], color=BAND_COLOR,
                               alpha=0.3, lw=0)
            ax_d.plot(dmean, z, color=ESTIMATE_COLOR, lw=2.0, marker="o", ms=3.5)
        else:  # bins are not a continuous profile: points with their ±1σ, no lines
            ax_u.errorbar(mean["u"], z, xerr=mean["s"], fmt="s", color=ESTIMATE_COLOR, ms=5,
                          capsize=3, label=mean_label + " ±1σ (estimator)")
            ax_d.errorbar(dmean, z, xerr=mean["ds"], fmt="s", color=ESTIMATE_COLOR, ms=5,
                          capsize=3)
        if thin and use_profile:
            ax_u.plot([], [], color=colours[-1], lw=0.8, label="each window (dark: early)")
        lidar_z = lidar_d = np.array([])
        if a.has_lidar:  # the lidar at every used height, over the same windows
            speed, direction, _ = _lidar_frames(a.profile, a.settings.lidar_min_availability)
            used = a.availability.loc[a.availability["lidar_used"].astype(bool), "height"]
            speed = speed.loc[speed.index.isin(pd.DatetimeIndex(starts)), list(used)]
            direction = direction.loc[speed.index, list(used)]
            lu = speed.mean()
            lu = lu[lu.notna()]
            if len(lu):
                ld = [vector_mean_direction(direction[h]) for h in lu.index]
                ldu, _ = _unwrap_around(np.asarray(ld), centre)
                lidar_z, lidar_d = lu.index.to_numpy(float), ldu
                ax_u.plot(lu.to_numpy(), lidar_z, "D", color=LIDAR_COLOR, ms=5,
                          label="lidar, mean of the same windows")
                ax_d.plot(ldu, lidar_z, "D", color=LIDAR_COLOR, ms=5)
        ax_u.set_xlabel("wind speed [m/s]")
        ax_u.set_ylabel("height above ground [m]")
        ax_u.set_title("Speed")
        ax_d.set_xlabel("wind direction, from [deg]")
        ax_d.set_title("Direction")
        every, _ = _unwrap_around(sel[dcol].to_numpy(float), centre)
        _direction_axis(ax_d, np.concatenate([dmean - mean["ds"], dmean + mean["ds"], lidar_d,
                                              every if use_profile else dmean]),
                        axis="x", nbins=7)
        ax_d.tick_params(labelleft=False)
        hd = a.height_distribution
        if len(hd):
            total = hd["time"].sum()
            ax_h.barh(hd["height"], hd["time"] / total * 100, height=9.0, color=KITE_COLOR,
                      alpha=0.6)
        ax_h.set_xlabel("kite time [%]")
        ax_h.set_title("Kite height")
        ax_h.tick_params(labelleft=False)
        zs = np.concatenate([z, lidar_z, hd["height"].to_numpy(float) if len(hd) else z])
        lo, hi = float(zs.min()) - 10, float(zs.max()) + 10
        ax_u.set_ylim(max(lo, 0), hi)
        ax_u.legend(loc="upper left", fontsize=7.5)
        fig.suptitle(f"Ten-minute wind profiles: {label}", fontsize=10.5)
    return fig


# ----------------------------------------------------------------------------------------
# time series


def figure_wind_speed_time(a: Assessment) -> Figure:
    """Estimated wind speed over time: one-minute means with ±1σ, ten-minute means, lidar."""
    s = a.series
    if not len(s) or not s["wind_speed"].notna().any():
        raise NoData("no converged estimate: no wind speed to show")
    with matplotlib.style.context(STYLE):
        fig = _time_figure()
        ax = fig.add_subplot()
        t = _naive(s.index + pd.Timedelta("30s"))
        ax.fill_between(t, s["wind_speed"] - s["wind_speed_std"],
                        s["wind_speed"] + s["wind_speed_std"], color=BAND_COLOR, alpha=0.3,
                        lw=0, label="±1σ (estimator)")
        ax.plot(t, s["wind_speed"], color=BAND_COLOR, lw=0.9, label="estimate, 1-min mean")
        w = a.windows
        period = pd.Timedelta(a.settings.period)
        if len(w):
            valid = w["valid"].to_numpy(bool)
            g = _regular(pd.DataFrame({"est": w["wind_speed"].where(valid).to_numpy()}),
                         _mid(w), period)
            ax.plot(_naive(g.index), g["est"], color=ESTIMATE_COLOR, lw=2.0, marker="o", ms=3.5,
                    label="estimate, 10-min mean (valid)")
            if a.has_lidar:
                gl = _regular(pd.DataFrame({"l": w["lidar_wind_speed"].to_numpy()}), _mid(w),
                              period)
                ax.plot(_naive(gl.index), gl["l"], color=LIDAR_COLOR, lw=1.8, ls="--",
                        label="lidar at kite height")
        _time_axis(ax, *_flight_span(a))
        ax.set_ylabel("wind speed [m/s]")
        ax.set_title("Wind speed at the kite")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


def figure_direction_time(a: Assessment) -> Figure:
    """Estimated wind direction over time with ±1σ, ten-minute means and the lidar."""
    s = a.series
    if not len(s) or not s["wind_direction"].notna().any():
        raise NoData("no converged estimate: no wind direction to show")
    with matplotlib.style.context(STYLE):
        fig = _time_figure()
        ax = fig.add_subplot()
        t = _naive(s.index + pd.Timedelta("30s"))
        d, centre = _unwrap_around(s["wind_direction"].to_numpy(float))
        ax.fill_between(t, d - s["wind_direction_std"], d + s["wind_direction_std"],
                        color=BAND_COLOR, alpha=0.3, lw=0, label="±1σ (estimator)")
        ax.plot(t, d, color=BAND_COLOR, lw=0.9, label="estimate, 1-min vector mean")
        allv = [d]
        w = a.windows
        period = pd.Timedelta(a.settings.period)
        if len(w):
            valid = w["valid"].to_numpy(bool)
            est, _ = _unwrap_around(w["wind_direction"].to_numpy(float), centre)
            g = _regular(pd.DataFrame({"est": np.where(valid, est, np.nan)}), _mid(w), period)
            ax.plot(_naive(g.index), g["est"], color=ESTIMATE_COLOR, lw=2.0, marker="o",
                    ms=3.5, label="estimate, 10-min mean (valid)")
            if a.has_lidar:
                lid, _ = _unwrap_around(w["lidar_wind_direction"].to_numpy(float), centre)
                gl = _regular(pd.DataFrame({"l": lid}), _mid(w), period)
                ax.plot(_naive(gl.index), gl["l"], color=LIDAR_COLOR, lw=1.8, ls="--",
                        label="lidar at kite height")
                allv.append(lid)
        _time_axis(ax, *_flight_span(a))
        _direction_axis(ax, np.concatenate(allv))
        ax.set_ylabel("wind direction, from [deg]")
        ax.set_title("Wind direction at the kite")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


def figure_altitude(a: Assessment) -> Figure:
    """Kite height over time (one-minute range and mean) with the heights analysed."""
    s = a.series
    if not len(s):
        raise NoData("empty estimate")
    with matplotlib.style.context(STYLE):
        fig = _time_figure(3.4)
        ax = fig.add_subplot()
        t = _naive(s.index + pd.Timedelta("30s"))
        ax.fill_between(t, s["height_min"], s["height_max"], color="#56B4E9", alpha=0.35, lw=0,
                        label="kite height, 1-min range")
        ax.plot(t, s["height_mean"], color=KITE_COLOR, lw=1.0, label="1-min mean")
        w = a.windows
        if len(w):
            valid = w["valid"].to_numpy(bool)
            ok = valid & np.isfinite(w["height_p05"].to_numpy(float))
            x0 = matplotlib.dates.date2num(_naive(pd.DatetimeIndex(w["interval_start"][ok])))
            x1 = matplotlib.dates.date2num(_naive(pd.DatetimeIndex(w["interval_end"][ok])))
            for col in ("height_p05", "height_p95"):
                ax.hlines(w[col][ok], x0, x1, color="0.25", lw=0.8)
            ax.plot([], [], color="0.25", lw=0.8, label="swept range 5–95 %")
        shown = _lidar_heights_shown(a) if a.has_lidar else list(a.heights)
        for h in shown:
            ax.axhline(h, color="0.6", lw=0.6, ls=":")
        if shown:
            ax.plot([], [], color="0.6", lw=0.6, ls=":",
                    label="lidar heights used" if a.has_lidar else "heights analysed")
        _time_axis(ax, *_flight_span(a))
        ax.set_ylabel("height above ground [m]")
        ax.set_title("Kite altitude")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


def figure_wind_rose(a: Assessment) -> Figure:
    """Wind rose of the estimate at the kite: share of converged time per sector and speed."""
    rose = a.wind_rose
    if not len(rose) or rose.to_numpy().sum() <= 0:
        raise NoData("no converged estimate: no wind rose")
    with matplotlib.style.context(STYLE):
        fig = _figure(figsize=(6.2, 4.4))
        ax = fig.add_subplot(projection="polar")
        ax.set_theta_zero_location("N")
        ax.set_theta_direction(-1)
        width = np.deg2rad(360.0 / len(rose))
        theta = np.deg2rad(rose.index.to_numpy(float))
        bottom = np.zeros(len(rose))
        cmap = matplotlib.colormaps["viridis"]
        cols = rose.columns
        for i, c in enumerate(cols):
            vals = rose[c].to_numpy(float) * 100
            if vals.sum() <= 0:
                continue
            ax.bar(theta, vals, width=width * 0.92, bottom=bottom,
                   color=cmap(0.1 + 0.8 * i / max(len(cols) - 1, 1)), edgecolor="white",
                   lw=0.4, label=f"{c} m/s")
            bottom += vals
        ax.set_xticks(np.deg2rad(np.arange(0, 360, 45)))
        ax.set_xticklabels(["N", "NE", "E", "SE", "S", "SW", "W", "NW"])
        ax.yaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:.0f} %"))
        ax.set_rlabel_position(22.5)
        ax.tick_params(axis="y", labelsize=7)
        ax.set_title("Wind rose at the kite (direction FROM, share of converged time)")
        ax.legend(loc="upper left", bbox_to_anchor=(1.08, 1.0), title="speed")
    return fig


def figure_height_means(a: Assessment) -> Figure:
    """Mean wind speed by height with its uncertainty and shear fits; power density."""
    pdt = a.power_density
    if not len(pdt) or not (pdt["n_windows"].sum() or pdt["n_windows_profile"].sum()):
        raise NoData("no valid (window, height) pair: no per-height means")
    with matplotlib.style.context(STYLE):
        fig = Figure(figsize=(9.0, 4.2))
        fig.subplots_adjust(left=0.075, right=0.985, bottom=0.12, top=0.93, wspace=0.06)
        ax1, ax2 = fig.subplots(1, 2, sharey=True)
        h = pdt["height"].to_numpy(float)
        if a.has_profile_states and pdt["n_windows_profile"].sum():
            ax1.errorbar(pdt["profile_mean_speed"], h, xerr=pdt["profile_speed_std"], fmt="o-",
                         color=ESTIMATE_COLOR, capsize=3, label="estimate, profile states (±1σ)")
            ax2.plot(pdt["estimate_profile"], h, "o-", color=ESTIMATE_COLOR,
                     label="estimate, profile states")
        ax1.errorbar(pdt["estimate_mean_speed"], h, xerr=pdt["estimate_speed_std"], fmt="s",
                     color=KITE_COLOR, capsize=3, label="estimate, kite samples (±1σ)")
        ax2.plot(pdt["estimate"], h, "s", color=KITE_COLOR, label="estimate, kite samples")
        if a.has_lidar:
            shown = set(_lidar_heights_shown(a))
            m = np.array([x in shown for x in h])
            if m.any():
                ax1.plot(pdt["lidar_same_windows_mean_speed"][m], h[m], "D", color=LIDAR_COLOR,
                         label="lidar, same windows")
                ax2.plot(pdt["lidar_same_windows"][m], h[m], "D", color=LIDAR_COLOR,
                         label="lidar, same windows")
        shear = a.shear.set_index("profile")
        for name, colour, label in (
            ("estimate_profile_states", ESTIMATE_COLOR, "profile states"),
            ("estimate", KITE_COLOR, "fit of kite-sample means"),
            ("lidar_same_windows", LIDAR_COLOR, "fit of lidar means"),
        ):
            if name in shear.index and np.isfinite(shear.loc[name, "alpha"]):
                r = shear.loc[name]
                zz = np.linspace(r["height_min"], r["height_max"], 40)
                flag = " (flagged)" if r["flag"] else ""
                ax1.plot(r["reference_speed"] * (zz / 100.0) ** r["alpha"], zz, color=colour,
                         ls=":", lw=1.2, label=f"power law α = {r['alpha']:.3f}{flag}, {label}")
        ax1.set_xlabel("mean wind speed [m/s]")
        ax1.set_ylabel("height above ground [m]")
        ax1.set_title("Mean wind speed by height")
        ax1.legend(loc="upper left", fontsize=7)
        ax2.set_xlabel("wind power density ½ρ⟨U³⟩ [W/m²]")
        ax2.set_title("Wind power density")
        ax2.legend(loc="upper left", fontsize=7)
        heights_with = h[(pdt["n_windows"] > 0) | (pdt["n_windows_profile"] > 0)]
        if len(heights_with):
            ax1.set_ylim(max(heights_with.min() - 20, 0), heights_with.max() + 20)
    return fig


# ----------------------------------------------------------------------------------------
# lidar comparison


def figure_scatter(a: Assessment) -> Figure:
    """Estimate against lidar ten-minute speed: one panel per height, plus at kite height.

    The regression line through the origin is drawn only where the regression is meaningful;
    elsewhere the panel says why.
    """
    if not a.has_lidar:
        raise NoData("no lidar")
    k = a.kpis
    panels = []
    w = a.windows[a.windows["valid"] & a.windows["lidar_in_range"]] if len(a.windows) else a.windows
    if len(w):
        row = k[(k["match"] == "at_kite_height") & (k["height"] == "all")].iloc[0]
        panels.append(("at mean kite height", w["lidar_wind_speed"], w["wind_speed"], row,
                       LIDAR_COLOR))
    use_profile = a.has_profile_states and (k["match"] == "per_height_profile").any()
    match = "per_height_profile" if use_profile else "per_height"
    ucol = "profile_wind_speed" if use_profile else "wind_speed"
    vcol = "profile_valid" if use_profile else "valid"
    ph = a.per_height
    shown = [
        h for h in _lidar_heights_shown(a)
        if (ph["height"].eq(h) & ph[vcol].astype(bool) & ph["lidar_wind_speed"].notna()).any()
    ]
    cols = height_colours(shown)
    if len(shown) > 3:  # at most four panels: the lowest, the highest and evenly between
        pick = np.unique(np.linspace(0, len(shown) - 1, 3).round().astype(int))
        shown = [shown[i] for i in pick]
    for h in shown:
        g = ph[(ph["height"] == h) & ph[vcol].astype(bool) & ph["lidar_wind_speed"].notna()]
        rows = k[(k["match"] == match) & (k["height"] == h)]
        if len(g) and len(rows):
            panels.append((f"{h:g} m", g["lidar_wind_speed"], g[ucol], rows.iloc[0], cols[h]))
    if not panels:
        raise NoData("no valid ten-minute window has both an estimate and a lidar value")
    n = len(panels)
    ncol = min(n, 2) if n == 4 else min(n, 3)
    nrow = math.ceil(n / ncol)
    vals = np.concatenate([np.r_[np.asarray(x, float), np.asarray(y, float)]
                           for _, x, y, _, _ in panels])
    vals = vals[np.isfinite(vals)]
    lo, hi = max(float(vals.min()) - 1.0, 0.0), float(vals.max()) + 1.0
    with matplotlib.style.context(STYLE):
        fig = _figure(figsize=(9.0 if ncol > 2 else 7.0, 3.0 * nrow + 0.3))
        axes = fig.subplots(nrow, ncol, squeeze=False).ravel()
        for ax, (title, x, y, row, colour) in zip(axes, panels, strict=False):
            x, y = np.asarray(x, float), np.asarray(y, float)
            ax.scatter(x, y, s=16, color=colour, edgecolor="none", alpha=0.85)
            ax.plot([lo, hi], [lo, hi], color="0.5", ls=":", lw=1.0)
            reason = row["speed_regression"]
            if not reason and np.isfinite(row["speed_slope"]):
                ax.plot([lo, hi], [row["speed_slope"] * lo, row["speed_slope"] * hi],
                        color="#333333", lw=1.2)
                text = (f"y = {row['speed_slope']:.3f} x, R² = {row['speed_r2']:.3f}\n"
                        f"n = {int(row['speed_n'])}, bias {_signed(row['speed_bias'])} m/s")
            else:
                text = (f"n = {int(row['speed_n'])}, bias {_signed(row['speed_bias'])} m/s\n"
                        f"no regression: {reason}")
            ax.text(0.04, 0.96, text, transform=ax.transAxes, va="top", fontsize=7.5,
                    bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8, "pad": 1.5})
            ax.set_xlim(lo, hi)
            ax.set_ylim(lo, hi)
            ax.set_aspect("equal", adjustable="box")
            ax.set_title(title, fontsize=9.5)
            ax.set_xlabel("lidar [m/s]")
            ax.set_ylabel("estimate [m/s]")
        for ax in axes[len(panels):]:
            ax.set_visible(False)
        band = a.settings.height_band
        way = "profile states" if use_profile else f"kite samples within ±{band:g} m"
        fig.suptitle(f"Ten-minute wind speed, estimate against lidar (per height: {way})",
                     fontsize=10.5)
    return fig


def figure_error_by_height(a: Assessment) -> Figure:
    """Speed and direction differences by height: bias ± standard deviation, with n."""
    if not a.has_lidar:
        raise NoData("no lidar")
    k = a.kpis
    shown = set(_lidar_heights_shown(a))
    series = []
    for match, colour, marker, label, dy in (
        ("per_height", KITE_COLOR, "s", "kite samples in the band", -2.5),
        ("per_height_profile", ESTIMATE_COLOR, "o", "profile states", 2.5),
    ):
        sub = k[(k["match"] == match) & (k["height"] != "all")] if len(k) else k
        sub = sub[sub["height"].astype(float).isin(shown) & (sub["speed_n"] > 0)]
        if len(sub):
            series.append((sub, colour, marker, label, dy))
    if not series:
        raise NoData("no lidar height with valid pairs")
    with matplotlib.style.context(STYLE):
        fig = Figure(figsize=(9.0, 3.8))
        fig.subplots_adjust(left=0.075, right=0.985, bottom=0.13, top=0.92, wspace=0.06)
        ax1, ax2 = fig.subplots(1, 2, sharey=True)
        for sub, colour, marker, label, dy in series:
            h = sub["height"].astype(float).to_numpy() + dy
            ax1.errorbar(sub["speed_bias"], h, xerr=sub["speed_error_std"], fmt=marker,
                         color=colour, capsize=3, label=label)
            ax2.errorbar(sub["direction_bias"], h, xerr=sub["direction_error_std"], fmt=marker,
                         color=colour, capsize=3, label=label)
            for x, y, n in zip(sub["speed_bias"], h, sub["n_windows"], strict=True):
                ax1.annotate(f"n={n}", (x, y), xytext=(6, 3), textcoords="offset points",
                             fontsize=6.5, color=colour)
        for ax, (bias, std, least) in zip(
            (ax1, ax2),
            (("speed_bias", "speed_error_std", 0.5),
             ("direction_bias", "direction_error_std", 5.0)),
            strict=True,
        ):
            ax.axvline(0, color="0.5", lw=0.8)
            reach = max(
                [least]
                + [float(np.nanmax(np.abs(sub[bias]) + sub[std].fillna(0))) * 1.15
                   for sub, *_ in series]
            )
            ax.set_xlim(-reach, reach)  # symmetric, never zoomed into rounding noise
        ax1.set_xlabel("speed difference, estimate − lidar [m/s]")
        ax2.set_xlabel("direction difference, wrapped [deg]")
        ax1.set_ylabel("height above ground [m]")
        ax1.set_title("Speed: bias ± std of the differences")
        ax2.set_title("Direction: bias ± std of the differences")
        ax1.legend(loc="best", fontsize=7)
    return fig


@dataclass(frozen=True)
class FigureSpec:
    """One report figure: key, report section, caption and the function drawing it."""

    key: str
    section: str
    caption: str
    func: Callable[[Assessment], Figure]


#: Report figures in order.
REPORT_FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec(
        "profile",
        "wind",
        "Ten-minute wind profiles over the kite's swept range: speed and direction against "
        "height — with profile states each valid window and their mean with the estimator's "
        "±1σ band, without them the height-binned kite-sample means ±1σ — the lidar at its "
        "used heights, and the share of time the kite spent at each height.",
        figure_profile,
    ),
    FigureSpec(
        "height_means",
        "wind",
        "Mean wind speed by height with the estimator's ±1σ of a ten-minute mean and "
        "power-law shear fits (dotted), and the wind power density ½ρ mean(U³) of the "
        "ten-minute means by height.",
        figure_height_means,
    ),
    FigureSpec(
        "wind_speed_time",
        "time",
        "Estimated wind speed at the kite over time: one-minute means with the estimator's "
        "±1σ band, the valid ten-minute means and, with a lidar, the lidar interpolated to "
        "the window's mean kite height.",
        figure_wind_speed_time,
    ),
    FigureSpec(
        "direction_time",
        "time",
        "Estimated wind direction (FROM, clockwise from north) over time: one-minute vector "
        "means with ±1σ and the valid ten-minute means.",
        figure_direction_time,
    ),
    FigureSpec(
        "altitude",
        "time",
        "Kite altitude: one-minute range and mean, each window's swept range (5–95 %) and "
        "the heights analysed.",
        figure_altitude,
    ),
    FigureSpec(
        "wind_rose",
        "time",
        "Wind rose of the estimated wind at the kite: share of converged flight time per "
        "22.5° sector (direction the wind comes FROM) and speed class.",
        figure_wind_rose,
    ),
    FigureSpec(
        "scatter",
        "lidar",
        "Estimated against lidar ten-minute wind speed, at the mean kite height and at the "
        "used lidar heights in the kite's range (at most three, spread over it), with the 1:1 "
        "line (dotted) and the regression through the origin where it is meaningful.",
        figure_scatter,
    ),
    FigureSpec(
        "error_by_height",
        "lidar",
        "Differences by lidar height: bias ± standard deviation of the ten-minute "
        "differences, n windows beside each point.",
        figure_error_by_height,
    ),
)


def render_png(fig: Figure) -> bytes:
    """PNG bytes of a figure (rendered inside the report style)."""
    return render(fig)[0]


def render(fig: Figure) -> tuple[bytes, np.ndarray]:
    """PNG bytes of a figure and its RGBA pixels (the PDF places those, no PNG decoding)."""
    with matplotlib.style.context(STYLE):
        fig.set_dpi(float(STYLE["savefig.dpi"]))
        canvas = FigureCanvasAgg(fig)
        canvas.draw()  # once: runs the layout engine too
        pixels = np.asarray(canvas.buffer_rgba()).copy()
        buffer = io.BytesIO()
        matplotlib.image.imsave(buffer, pixels, format="png")
    return buffer.getvalue(), pixels


def render_figures(
    a: Assessment, specs: Sequence[FigureSpec] | None = None
) -> list[dict[str, object]]:
    """Every report figure that applies: ``{"key", "section", "caption", "png", "pixels"}``, or
    ``{"key", "section", "caption", "note"}`` when there is nothing to draw.

    ``specs``: the figures to draw, in order (default :data:`REPORT_FIGURES`); a spec whose
    section is ``"lidar"`` is skipped without a lidar. A report's own :class:`FigureSpec`
    may name the key of a :class:`~kitewind.reports.content.Section` as its section.
    """
    out: list[dict[str, object]] = []
    for spec in REPORT_FIGURES if specs is None else specs:
        if spec.section == "lidar" and not a.has_lidar:
            continue
        item: dict[str, object] = {"key": spec.key, "section": spec.section,
                                   "caption": spec.caption}
        try:
            item["png"], item["pixels"] = render(spec.func(a))
        except NoData as exc:
            item["png"] = None
            item["note"] = str(exc)
        out.append(item)
    return out


__all__ = ["REPORT_FIGURES", "STYLE", "FigureSpec", "NoData", "height_colours",
           "render_figures", "render_png"]
