"""Run the estimator on the real 2019 Kitepower V3 flight and compare with what the log has.

The log has no lidar. References: the logging system's own running-average upwind
direction (``est_upwind_direction``), the 6 m ground vane and anemometer (speed extrapolated
to the kite height with a power law, exponent stated). Writes numbers to stdout (markdown)
and a figure to docs/figures/kitepower_validation.png.

Usage::

    python docs/scripts/validate_kitepower.py [--data ../shared/data/kitepower-2019-10-08]
        [--setups ground gps] [--alpha 0.14] [--hours H]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from kitewind.data_formats import read_log
from kitewind.estimation import estimate
from kitewind.estimation.evaluation import vector_mean_direction, wrap_degrees

ROOT = Path(__file__).resolve().parents[2]


def ten_minute(frame: pd.DataFrame, log, alpha: float) -> pd.DataFrame:
    """Ten-minute means of the estimate and the references (converged, flying samples)."""
    est = frame.set_index("time")
    est = est[est["converged"]]
    anem = log.streams["anemometer"]
    ref = log.streams["reference"]["reference_wind_direction"]
    rows = []
    for start, g in est.groupby(est.index.floor("10min")):
        if len(g) < 300:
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
        })
    return pd.DataFrame(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=ROOT / "../shared/data/kitepower-2019-10-08")
    parser.add_argument("--setups", nargs="+", default=["ground", "gps"])
    parser.add_argument("--alpha", type=float, default=0.14,
                        help="power-law shear exponent for the anemometer extrapolation")
    parser.add_argument("--figure", type=Path,
                        default=ROOT / "docs/figures/kitepower_validation.png")
    args = parser.parse_args()

    log = read_log(args.data)
    print(f"log: {log.duration / 3600:.2f} h, streams {sorted(log.streams)}")
    results = {}
    tables = {}
    for setup in args.setups:
        t0 = time.perf_counter()
        res = estimate(log, setup=setup, smooth=True)
        wall = time.perf_counter() - t0
        for which in ("filter", "best"):
            frame = res.to_frame(which=which)
            tm = ten_minute(frame, log, args.alpha)
            label = f"{setup}/{'smoother' if which == 'best' else 'filter'}"
            tables[label] = tm
            d_log = wrap_degrees(tm["direction"] - tm["log_direction"])
            d_vane = wrap_degrees(tm["direction"] - tm["ground_direction"])
            ds = tm["speed"] - tm["ground_speed_at_height"]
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
                "c_L_median": float(np.nanmedian(frame["c_L"])),
                "c_D_median": float(np.nanmedian(frame["c_D"])),
                "rejected": res.summary["rejected"],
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
