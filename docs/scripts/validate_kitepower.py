"""Run the estimator on the real 2019 Kitepower V3 flight and compare with what the log has.

The log has no lidar. References: the logging system's own running-average upwind
direction (``est_upwind_direction``), the 6 m ground vane and anemometer (speed extrapolated
to the kite height with a power law, exponent stated), and a **pitot-GPS circle fit** per
ten-minute window: the wind ``w`` and pitot scale ``k`` that best explain
``|v_gps - w| = pitot / k`` over the window's figure-eights (linear least squares in
``|v|^2 = pitot^2 / k^2 + 2 w.v + c``, horizontal wind; it uses no kite model, so it is
independent of the estimator's physics, but it assumes one wind over the swept heights;
the GPS velocity's offset from the GPS track is subtracted first, as the estimator does).
Writes numbers to stdout (JSON) and a figure to docs/figures/kitepower_validation.png.

Usage::

    python docs/scripts/validate_kitepower.py [--data ../shared/data/kitepower-2019-10-08]
        [--setups ground gps] [--alpha 0.14] [--options '{"wind_profile": "power"}']
        [--figure PATH] [--raw-circle-fit]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from kitewind.data_formats import read_log
from kitewind.data_formats.timeline import build_timeline
from kitewind.estimation import estimate
from kitewind.estimation.evaluation import vector_mean_direction, wrap_degrees
from kitewind.estimation.gps_velocity import velocity_bias
from kitewind.estimation.results import wind_direction_from

ROOT = Path(__file__).resolve().parents[2]


def circle_fit(log, start, end, velocity_offset=(0.0, 0.0, 0.0)) -> dict:
    """Pitot-GPS circle fit over [start, end): wind speed, direction (FROM) and pitot scale.

    ``velocity_offset`` [m/s] is subtracted from the GPS velocity first (what it reads more
    than the GPS track, :func:`kitewind.estimation.gps_velocity.velocity_bias`).
    """
    g = log.streams["gps"]
    g = g[(g.index >= start) & (g.index < end)]
    pitot = log.streams["airspeed"]["airspeed"]
    m = pitot.reindex(g.index, method="nearest", tolerance=pd.Timedelta("60ms")).to_numpy()
    v = (g[["gps_velocity_x", "gps_velocity_y", "gps_velocity_z"]].to_numpy()
         - np.asarray(velocity_offset))
    ok = np.isfinite(m) & np.isfinite(v).all(axis=1) & (m > 8.0)
    if ok.sum() < 300:
        return {"fit_speed": np.nan, "fit_direction": np.nan, "fit_scale": np.nan}
    m, v = m[ok], v[ok]
    design = np.column_stack([m**2, 2 * v[:, 0], 2 * v[:, 1], np.ones(len(m))])
    theta, *_ = np.linalg.lstsq(design, (v**2).sum(axis=1), rcond=None)
    wx, wy = theta[1], theta[2]
    return {"fit_speed": float(np.hypot(wx, wy)),
            "fit_direction": float(np.degrees(wind_direction_from(
                np.array([wx]), np.array([wy]), log.site.x_axis_azimuth))[0]),
            "fit_scale": float(1.0 / np.sqrt(theta[0])) if theta[0] > 0 else np.nan}


def ten_minute(frame: pd.DataFrame, log, alpha: float,
               velocity_offset=(0.0, 0.0, 0.0)) -> pd.DataFrame:
    """Ten-minute means of the estimate and the references (converged, flying samples)."""
    est = frame.set_index("time")
    est = est[est["converged"]]
    anem = log.streams["anemometer"]
    ref = log.streams["reference"]["reference_wind_direction"]
    dt = float(np.median(np.diff(frame["time"].to_numpy()).astype("timedelta64[ns]")
                         .astype(float))) / 1e9
    rows = []
    for start, g in est.groupby(est.index.floor("10min")):
        if len(g) < 0.8 * 600.0 / dt:  # 80 % converged, as the report and evaluate
            continue
        end = start + pd.Timedelta("10min")
        a = anem[(anem.index >= start) & (anem.index < end)]
        r = ref[(ref.index >= start) & (ref.index < end)]
        h = float(g["height"].mean())
        ground_speed = float(a["ground_wind_speed"].mean())
        rows.append({
            "start": start, "n": len(g), "height_mean": h,
            "speed": float(g["wind_speed"].mean()),
            "direction": vector_mean_direction(g["wind_direction"].to_numpy()),
            "ground_speed": ground_speed,
            "ground_speed_at_height": ground_speed * (h / 6.0) ** alpha,
            "ground_direction": vector_mean_direction(np.degrees(a["ground_wind_direction"])),
            "log_direction": vector_mean_direction(np.degrees(r.to_numpy())),
            **circle_fit(log, start, end, velocity_offset),
            **{c: float(g[c].mean()) for c in ("airspeed_scale", "shear_exponent", "veer")
               if c in g},
        })
    return pd.DataFrame(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=ROOT / "../shared/data/kitepower-2019-10-08")
    parser.add_argument("--setups", nargs="+", default=["ground", "gps"])
    parser.add_argument("--alpha", type=float, default=0.14,
                        help="power-law shear exponent for the anemometer extrapolation")
    parser.add_argument("--options", default="{}", help="estimator options as JSON")
    parser.add_argument("--raw-circle-fit", action="store_true",
                        help="circle fit on the GPS velocity as logged (its offset from the "
                             "GPS track kept)")
    parser.add_argument("--figure", type=Path,
                        default=ROOT / "docs/figures/kitepower_validation.png")
    args = parser.parse_args()

    log = read_log(args.data)
    print(f"log: {log.duration / 3600:.2f} h, streams {sorted(log.streams)}")
    # the circle fit takes the GPS velocity with its offset from the GPS track removed, as
    # the estimator does (--raw-circle-fit: as logged)
    tl = build_timeline(log)
    offset = velocity_bias(np.column_stack([tl.values[f"gps_position_{a}"] for a in "xyz"]),
                           np.column_stack([tl.values[f"gps_velocity_{a}"] for a in "xyz"]),
                           1.0 / tl.rate).applied
    if args.raw_circle_fit:
        offset = np.zeros(3)
    print(f"circle fit: GPS velocity offset {np.round(offset, 3).tolist()} m/s subtracted")
    del tl
    results = {}
    tables = {}
    for setup in args.setups:
        t0 = time.perf_counter()
        res = estimate(log, setup=setup, smooth=True, **json.loads(args.options))
        wall = time.perf_counter() - t0
        for which in ("filter", "best"):
            frame = res.to_frame(which=which)
            tm = ten_minute(frame, log, args.alpha, offset)
            label = f"{setup}/{'smoother' if which == 'best' else 'filter'}"
            tables[label] = tm
            d_log = wrap_degrees(tm["direction"] - tm["log_direction"])
            d_vane = wrap_degrees(tm["direction"] - tm["ground_direction"])
            ds = tm["speed"] - tm["ground_speed_at_height"]
            d_fit = wrap_degrees(tm["direction"] - tm["fit_direction"])
            s_fit = tm["speed"] - tm["fit_speed"]
            results[label] = {
                "windows": len(tm), "runtime_s": round(wall, 1),
                "converged_share": res.summary["converged_share"],
                "mean_nis_per_dof": res.summary["mean_nis_per_dof"],
                "direction_vs_log_mean": float(d_log.mean()),
                "direction_vs_log_rmse": float(np.sqrt(np.mean(d_log**2))),
                "direction_vs_vane_mean": float(d_vane.mean()),
                "direction_vs_vane_rmse": float(np.sqrt(np.mean(d_vane**2))),
                "speed_vs_anemometer_mean": float(ds.mean()),
                "speed_vs_anemometer_rmse": float(np.sqrt(np.mean(ds**2))),
                "speed_ratio_to_anemometer_at_height": float(
                    (tm["speed"] / tm["ground_speed_at_height"]).mean()),
                "direction_vs_circle_fit_mean": float(np.nanmean(d_fit)),
                "direction_vs_circle_fit_rmse": float(np.sqrt(np.nanmean(d_fit**2))),
                "speed_vs_circle_fit_mean": float(np.nanmean(s_fit)),
                "speed_vs_circle_fit_rmse": float(np.sqrt(np.nanmean(s_fit**2))),
                "circle_fit_scale_mean_std": [float(tm["fit_scale"].mean()),
                                              float(tm["fit_scale"].std())],
                "speed_mean": float(tm["speed"].mean()),
                **{f"{c}_mean_std": [float(tm[c].mean()), float(tm[c].std())]
                   for c in ("airspeed_scale", "shear_exponent", "veer") if c in tm},
                "c_L_median": float(np.nanmedian(frame["c_L"])),
                "c_D_median": float(np.nanmedian(frame["c_D"])),
                "rejected": res.summary["rejected"],
                "gps_velocity_bias": res.summary.get("gps_velocity_bias"),
            }
    print(json.dumps(results, indent=2))
    _figure(tables, args.figure)
    print(f"figure: {args.figure}")


def _figure(tables: dict[str, pd.DataFrame], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with plt.style.context("default"):
        fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True, layout="constrained")
        first = next(iter(tables.values()))
        t = first["start"]
        axes[0].plot(t, first["ground_speed"], "k:", label="anemometer 6 m")
        axes[0].plot(t, first["ground_speed_at_height"], "k--",
                     label="anemometer extrapolated to kite height")
        axes[1].plot(t, first["log_direction"], "k--", label="log est_upwind_direction")
        axes[1].plot(t, first["ground_direction"], "k:", label="ground vane 6 m")
        axes[0].plot(t, first["fit_speed"], "s", color="0.4", ms=4,
                     label="pitot-GPS circle fit (one wind per window)")
        axes[1].plot(t, first["fit_direction"], "s", color="0.4", ms=4,
                     label="pitot-GPS circle fit")
        axes[2].plot(t, first["height_mean"], "k-", label="mean kite height")
        for label, tm in tables.items():
            if label.endswith("smoother"):
                axes[0].plot(tm["start"], tm["speed"], "o-", ms=3, label=f"kitewind {label}")
                axes[1].plot(tm["start"], tm["direction"], "o-", ms=3, label=f"kitewind {label}")
        axes[0].set_ylabel("10-min wind speed [m/s]")
        axes[1].set_ylabel("10-min direction [deg from N]")
        axes[2].set_ylabel("height [m]")
        for ax in axes:
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        fig.suptitle("Kitepower V3, 2019-10-08: kitewind estimate vs the log's references")
        fig.savefig(path, dpi=110)
        plt.close(fig)


if __name__ == "__main__":
    main()
