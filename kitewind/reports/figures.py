"""Figures of the site-assessment report: each function returns a matplotlib ``Figure``.

Figures are built with the object-oriented API (``matplotlib.figure.Figure``, no pyplot
state) inside ``plt.style.context(STYLE)``; nothing changes the global style at import.
Directions are shown in degrees (FROM, clockwise from true north).
"""

from __future__ import annotations

import io
from collections.abc import Callable

import matplotlib
import matplotlib.pyplot as plt  # style.context only; figures are not pyplot's
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .comparison import Comparison, vector_mean_direction, wrap_degrees

#: Report style (applied with ``plt.style.context``).
STYLE: dict[str, object] = {
    "figure.figsize": (9.0, 4.2),
    "figure.dpi": 100,
    "savefig.dpi": 110,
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
        color=[
            "#0072B2",
            "#D55E00",
            "#009E73",
            "#CC79A7",
            "#E69F00",
            "#56B4E9",
            "#F0E442",
            "#000000",
        ]
    ),
}

ESTIMATE_COLOR = "#000000"
LIDAR_AT_KITE_COLOR = "#D55E00"


def _figure(**kwargs: object) -> Figure:
    fig = Figure(layout="constrained", **kwargs)
    return fig


def _heights_cmap(n: int) -> list[tuple[float, float, float, float]]:
    cmap = matplotlib.colormaps["viridis"]
    return [cmap(x) for x in np.linspace(0.0, 0.9, max(n, 1))]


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
    if len(grid) > 20 * len(frame):  # very sparse: keep as is rather than a huge grid
        return frame
    return frame.reindex(grid.union(frame.index))


def _no_data(ax, text: str = "no valid ten-minute windows") -> None:  # noqa: ANN001
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="0.4")


def _time_axis(ax, windows: pd.DataFrame | None = None) -> None:  # noqa: ANN001
    if windows is not None and len(windows):
        start = pd.DatetimeIndex(windows["interval_start"]).min()
        end = pd.DatetimeIndex(windows["interval_end"]).max()
        ax.set_xlim(
            start.tz_convert("UTC").tz_localize(None), end.tz_convert("UTC").tz_localize(None)
        )
    locator = matplotlib.dates.AutoDateLocator(minticks=3, maxticks=8)
    ax.xaxis.set_major_locator(locator)
    ax.xaxis.set_major_formatter(matplotlib.dates.ConciseDateFormatter(locator, tz="UTC"))
    ax.set_xlabel("time [UTC]")


def figure_wind_speed_time(comparison: Comparison) -> Figure:
    """Ten-minute wind speed: the estimate against every lidar height and at kite height."""
    with plt.style.context(STYLE):
        fig = _figure()
        ax = fig.add_subplot()
        w = comparison.windows
        speed = comparison.profile.variable("wind_speed")
        if len(w):
            period = comparison.profile.averaging_period
            sel = speed.loc[speed.index.isin(pd.DatetimeIndex(w["interval_start"]))]
            sel = _regular(sel, sel.index + period / 2, period)
            colors = _heights_cmap(len(sel.columns))
            for color, h in zip(colors, sel.columns, strict=True):
                ax.plot(sel.index, sel[h], color=color, lw=0.9, alpha=0.8, label=f"lidar {h:g} m")
            mid = _mid(w)
            valid = w["valid"].to_numpy(bool)
            g = _regular(
                pd.DataFrame(
                    {
                        "lidar": w["lidar_wind_speed"].to_numpy(),
                        "est": w["wind_speed"].where(valid).to_numpy(),
                    }
                ),
                mid,
                period,
            )
            ax.plot(
                g.index,
                g["lidar"],
                color=LIDAR_AT_KITE_COLOR,
                lw=1.8,
                ls="--",
                label="lidar at kite height",
            )
            ax.plot(
                g.index,
                g["est"],
                color=ESTIMATE_COLOR,
                lw=2.0,
                marker="o",
                ms=3,
                label="estimate (scalar mean)",
            )
            if (~valid).any():
                ax.plot(
                    mid[~valid],
                    w["wind_speed"][~valid],
                    ls="none",
                    marker="x",
                    color="0.5",
                    ms=5,
                    label="estimate, low coverage",
                )
            _time_axis(ax, w)
            ax.legend(ncol=2, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        else:
            _no_data(ax)
        ax.set_ylabel("wind speed [m/s]")
        ax.set_title("Ten-minute mean wind speed")
    return fig


def figure_altitude(comparison: Comparison) -> Figure:
    """Operational altitude per window (min, mean, max) with the lidar heights."""
    with plt.style.context(STYLE):
        fig = _figure()
        ax = fig.add_subplot()
        w = comparison.windows
        if len(w):
            g = _regular(
                w[["height_min", "height_mean", "height_max"]].reset_index(drop=True),
                _mid(w),
                comparison.profile.averaging_period,
            )
            ax.fill_between(
                g.index,
                g["height_min"],
                g["height_max"],
                color="#56B4E9",
                alpha=0.35,
                label="kite height min–max",
                step=None,
            )
            ax.plot(
                g.index,
                g["height_mean"],
                color="#0072B2",
                marker="o",
                ms=3,
                label="kite height mean",
            )
            for h in comparison.profile.heights:
                ax.axhline(h, color="0.6", lw=0.6, ls=":")
            ax.plot([], [], color="0.6", lw=0.6, ls=":", label="lidar heights")
            _time_axis(ax, w)
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
        else:
            _no_data(ax)
        ax.set_ylabel("height above ground [m]")
        ax.set_title("Operational altitude per ten-minute window")
    return fig


def figure_direction_time(comparison: Comparison) -> Figure:
    """Ten-minute vector-mean wind direction: estimate and lidar at kite height."""
    with plt.style.context(STYLE):
        fig = _figure()
        ax = fig.add_subplot()
        w = comparison.windows
        if len(w):
            mid = _mid(w)
            lid = w["lidar_wind_direction"].to_numpy(float)
            est = w["wind_direction"].to_numpy(float)
            # draw around the lidar's circular mean so that 359°/1° do not jump across the plot
            centre = vector_mean_direction(lid)
            centre = centre if np.isfinite(centre) else 180.0
            lid_u = centre + wrap_degrees(lid - centre)
            est_u = lid_u + wrap_degrees(est - lid)
            est_u = np.where(np.isfinite(lid_u), est_u, centre + wrap_degrees(est - centre))
            valid = w["valid"].to_numpy(bool)
            g = _regular(
                pd.DataFrame({"lidar": lid_u, "est": np.where(valid, est_u, np.nan)}),
                mid,
                comparison.profile.averaging_period,
            )
            ax.plot(
                g.index,
                g["lidar"],
                color=LIDAR_AT_KITE_COLOR,
                ls="--",
                lw=1.8,
                label="lidar at kite height",
            )
            ax.plot(
                g.index,
                g["est"],
                color=ESTIMATE_COLOR,
                marker="o",
                ms=3,
                label="estimate (vector mean)",
            )
            _time_axis(ax, w)
            ticks = ax.get_yticks()
            ax.set_yticks(ticks)
            ax.set_yticklabels([f"{np.mod(t, 360):.0f}" for t in ticks])
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
        else:
            _no_data(ax)
        ax.set_ylabel("wind direction, from [deg]")
        ax.set_title("Ten-minute mean wind direction")
    return fig


def _scatter_panel(ax, x, y, *, color, label, min_speed: float) -> None:  # noqa: ANN001
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    ax.scatter(x[ok], y[ok], s=14, color=color, alpha=0.8, label=label, edgecolor="none")


def figure_scatter(comparison: Comparison) -> Figure:
    """Estimate against lidar speed (both matches), fitted line through the origin and 1:1."""
    s = comparison.settings
    with plt.style.context(STYLE):
        fig = _figure(figsize=(9.0, 4.4))
        ax1, ax2 = fig.subplots(1, 2)
        w = comparison.windows
        w = w[w["valid"]] if len(w) else w
        p = comparison.per_height
        p = p[p["valid"].astype(bool)] if len(p) else p
        vmax = 1.0
        fits = []
        for ax, frame, title, match in (
            (ax1, w, "Lidar interpolated to kite height", "at_kite_height"),
            (ax2, p, f"Per lidar height (kite within ±{s.height_band:g} m)", "per_height"),
        ):
            if match == "per_height" and len(frame):
                heights = sorted(frame["height"].unique())
                for color, h in zip(_heights_cmap(len(heights)), heights, strict=True):
                    g = frame[frame["height"] == h]
                    _scatter_panel(
                        ax,
                        g["lidar_wind_speed"],
                        g["wind_speed"],
                        color=color,
                        label=f"{h:g} m",
                        min_speed=s.min_speed,
                    )
            elif len(frame):
                _scatter_panel(
                    ax,
                    frame["lidar_wind_speed"],
                    frame["wind_speed"],
                    color="#0072B2",
                    label="windows",
                    min_speed=s.min_speed,
                )
            if len(frame):
                vmax = max(
                    vmax, np.nanmax(frame[["lidar_wind_speed", "wind_speed"]].to_numpy(float))
                )
            row = comparison.kpis[
                (comparison.kpis["match"] == match) & (comparison.kpis["height"] == "all")
            ]
            slope = float(row["speed_slope"].iloc[0]) if len(row) else np.nan
            r2 = float(row["speed_r2"].iloc[0]) if len(row) else np.nan
            n = int(row["speed_n"].iloc[0]) if len(row) else 0
            ax.set_title(title)
            ax.set_xlabel("lidar wind speed [m/s]")
            ax.set_ylabel("estimated wind speed [m/s]")
            ax.set_aspect("equal", adjustable="box")
            fits.append((ax, slope, r2, n))  # drawn once the common limits are known
        lim = (0.0, 1.05 * vmax)
        for ax, slope, r2, n in fits:
            xs = np.array(lim)
            ax.plot(xs, xs, color="0.5", ls=":", lw=1.0, label="1:1")
            if np.isfinite(slope):
                ax.plot(
                    xs,
                    slope * xs,
                    color="#D55E00",
                    lw=1.4,
                    label=f"fit y = {slope:.3f} x, R² = {r2:.3f}, n = {n}",
                )
            ax.axvspan(0, s.min_speed, color="0.9", zorder=0)
            ax.set_xlim(lim)
            ax.set_ylim(lim)
            ax.legend(loc="upper left", fontsize=7)
            if n == 0:
                _no_data(ax, "no valid pairs")
    return fig


def figure_error_by_height(comparison: Comparison) -> Figure:
    """Wind-speed and direction error against height (per-height match): bias ± RMSE."""
    with plt.style.context(STYLE):
        fig = _figure(figsize=(9.0, 4.0))
        ax1, ax2 = fig.subplots(1, 2, sharey=True)
        k = comparison.kpis
        k = k[(k["match"] == "per_height") & (k["height"] != "all")]
        if len(k):
            h = k["height"].astype(float).to_numpy()
            ax1.errorbar(
                k["speed_bias"],
                h,
                xerr=k["speed_rmse"],
                fmt="o",
                color="#0072B2",
                capsize=3,
                label="bias ± RMSE",
            )
            ax2.errorbar(
                k["direction_bias"],
                h,
                xerr=k["direction_rmse"],
                fmt="o",
                color="#009E73",
                capsize=3,
                label="bias ± RMSE",
            )
            for ax in (ax1, ax2):
                ax.axvline(0, color="0.5", lw=0.8)
        else:
            _no_data(ax1, "no per-height matches")
        ak = comparison.kpis[comparison.kpis["match"] == "at_kite_height"]
        w = comparison.windows
        if len(ak) and len(w) and w["valid"].any():
            zmean = float(w.loc[w["valid"], "height_mean"].mean())
            ax1.errorbar(
                ak["speed_bias"],
                [zmean],
                xerr=ak["speed_rmse"],
                fmt="s",
                color="#D55E00",
                capsize=3,
                label="at kite height (mean)",
            )
            ax2.errorbar(
                ak["direction_bias"],
                [zmean],
                xerr=ak["direction_rmse"],
                fmt="s",
                color="#D55E00",
                capsize=3,
                label="at kite height (mean)",
            )
        for ax in (ax1, ax2):
            if ax.get_legend_handles_labels()[0]:
                ax.legend(loc="best")
        ax1.set_xlabel("wind-speed error, estimate − lidar [m/s]")
        ax2.set_xlabel("direction error, wrapped [deg]")
        ax1.set_ylabel("height above ground [m]")
        ax1.set_title("Wind-speed error by height")
        ax2.set_title("Direction error by height")
    return fig


def figure_profiles(comparison: Comparison) -> Figure:
    """Mean wind profiles: estimate and lidar with their power-law fits; power density."""
    with plt.style.context(STYLE):
        fig = _figure(figsize=(9.0, 4.4))
        ax1, ax2 = fig.subplots(1, 2, sharey=True)
        pdt = comparison.power_density
        shear = comparison.shear.set_index("profile")
        h = pdt["height"].to_numpy(float)
        ax1.plot(
            pdt["lidar_mean_speed"],
            h,
            "o-",
            color=LIDAR_AT_KITE_COLOR,
            label="lidar (flight windows)",
        )
        ax1.plot(
            pdt["estimate_mean_speed"], h, "s", color=ESTIMATE_COLOR, label="estimate (per height)"
        )
        ax1.plot(
            pdt["lidar_same_windows_mean_speed"],
            h,
            "x",
            color="#E69F00",
            label="lidar (same windows)",
        )
        for name, color, label in (
            ("lidar_all_heights", LIDAR_AT_KITE_COLOR, "lidar power law"),
            ("estimate", ESTIMATE_COLOR, "estimate power law"),
        ):
            if name in shear.index and np.isfinite(shear.loc[name, "alpha"]):
                a, ur, zr = shear.loc[name, "alpha"], shear.loc[name, "reference_speed"], 100.0
                zz = np.linspace(shear.loc[name, "height_min"], shear.loc[name, "height_max"], 50)
                ax1.plot(
                    ur * (zz / zr) ** a,
                    zz,
                    color=color,
                    ls=":",
                    lw=1.2,
                    label=f"{label}, α = {a:.3f}",
                )
        ax1.set_xlabel("mean wind speed [m/s]")
        ax1.set_ylabel("height above ground [m]")
        ax1.set_title("Mean profiles")
        ax1.legend(loc="upper left", fontsize=7)
        ax2.plot(
            pdt["lidar_flight"], h, "o-", color=LIDAR_AT_KITE_COLOR, label="lidar (flight windows)"
        )
        ax2.plot(pdt["estimate"], h, "s", color=ESTIMATE_COLOR, label="estimate (per height)")
        ax2.plot(pdt["lidar_same_windows"], h, "x", color="#E69F00", label="lidar (same windows)")
        ax2.set_xlabel("wind power density ½ρ⟨U³⟩ [W/m²]")
        ax2.set_title("Wind power density")
        ax2.legend(loc="upper left", fontsize=7)
    return fig


#: Report figures in order: (key, caption, function).
REPORT_FIGURES: tuple[tuple[str, str, Callable[[Comparison], Figure]], ...] = (
    (
        "wind_speed_time",
        "Ten-minute mean wind speed: estimate (scalar mean over the window) against "
        "every lidar height and the lidar interpolated to the mean kite height.",
        figure_wind_speed_time,
    ),
    (
        "altitude",
        "Operational altitude of the kite per window (min, mean, max) and the lidar "
        "measurement heights.",
        figure_altitude,
    ),
    (
        "direction_time",
        "Ten-minute wind direction (vector means, FROM, clockwise from north): "
        "estimate against the lidar at kite height.",
        figure_direction_time,
    ),
    (
        "scatter",
        "Estimated against lidar ten-minute wind speed with the regression through the "
        "origin (speeds above the shaded limit) and the 1:1 line.",
        figure_scatter,
    ),
    (
        "error_by_height",
        "Error against height: bias ± RMSE per lidar height (kite samples within the "
        "height band) and at the mean kite height.",
        figure_error_by_height,
    ),
    (
        "profiles",
        "Mean wind profiles with power-law fits, and wind power density ½ρ mean(U³) of "
        "ten-minute means by height.",
        figure_profiles,
    ),
)


def render_png(fig: Figure) -> bytes:
    """PNG bytes of a figure (rendered inside the report style)."""
    with plt.style.context(STYLE):
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png")
    return buffer.getvalue()
