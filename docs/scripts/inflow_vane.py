"""The inflow angle over a loop: the real kite's flow vane against the simulated wing.

docs/validation.md, item 21.

The inflow angle ``theta`` is the apparent wind's angle out of the plane normal to the line
from the station to the kite, ``asin(e . r)``, with ``e`` the apparent wind's direction
(wind minus kite velocity) and ``r`` the kite's radial unit vector: the angle the point
mass's coefficients would follow if the wing's pitch were held by the line.

- ``--estimate RESULT.parquet --kitepower DIR``: ``theta`` from an estimate of a Kitepower
  2019 flight (its smoothed position, velocity and wind), against the log's flow vane
  (``airspeed_angle_of_attack``, the flow angle in the front bridle's frame, which
  kitewind's reader does not import), per flight phase, converged samples.
- ``--raw RAW.parquet``: a rigid-body simulation's raw table (``simulate(...).raw``):
  ``theta`` from the simulator's state and true wind, against the wing's angle of attack
  and its flown ``c_L`` and ``c_D``, per phase.
- ``--estimate RESULT.parquet --truth TRUTH.parquet``: ``theta`` from an estimate of a
  simulated log, per phase (to compare with the real flight's estimate on equal terms).

Usage::

    python docs/scripts/inflow_vane.py --estimate kp2019_gps.parquet \\
        --kitepower ../shared/data/kitepower-2019-10-08
    python docs/scripts/inflow_vane.py --raw kp9s0_raw.parquet
    python docs/scripts/inflow_vane.py --estimate kp9s0_gps.parquet --truth kp9s0_truth.parquet
"""

from __future__ import annotations

import argparse
import glob
import os

import numpy as np
import pandas as pd

_KITEPOWER_PHASES = {"pp-ro": "reel-out", "pp-ri": "reel-in", "pp-rori": "transition",
                     "pp-riro": "transition"}


def inflow_angle(position: np.ndarray, velocity: np.ndarray, wind: np.ndarray) -> np.ndarray:
    """``asin(e . r)`` [deg] for rows of position, velocity and wind (ENU)."""
    va = wind - velocity
    e = va / np.linalg.norm(va, axis=1)[:, None]
    r = position / np.linalg.norm(position, axis=1)[:, None]
    return np.degrees(np.arcsin(np.clip(np.sum(e * r, axis=1), -1.0, 1.0)))


def _fit(x: np.ndarray, y: np.ndarray) -> str:
    slope, intercept = np.polyfit(x, y, 1)
    res = y - (slope * x + intercept)
    return f"slope {slope:+.3f} (R^2 {1.0 - res.var() / y.var():.2f})"


def _estimate_theta(path: str) -> tuple[pd.DataFrame, np.ndarray]:
    est = pd.read_parquet(path)
    est.index = pd.DatetimeIndex(pd.to_datetime(est["time"], utc=True))
    theta = inflow_angle(est[["position_x", "position_y", "position_z"]].to_numpy(),
                         est[["velocity_x", "velocity_y", "velocity_z"]].to_numpy(),
                         np.c_[est["wind_x"], est["wind_y"], np.zeros(len(est))])
    return est, theta


def real_flight(estimate: str, folder: str) -> None:
    est, theta = _estimate_theta(estimate)
    cols = ["time", "airspeed_angle_of_attack", "flight_phase"]
    files = sorted(glob.glob(os.path.join(folder, "2019*_0*.csv")))
    if not files:
        raise SystemExit(f"no Kitepower 2019 CSV files in {folder}")
    csv = pd.concat([pd.read_csv(f, usecols=cols) for f in files])
    csv.index = pd.DatetimeIndex(pd.to_datetime(csv["time"], unit="s", utc=True))
    csv = csv.sort_index()
    csv = csv[~csv.index.duplicated()]
    log = csv.reindex(est.index, method="nearest", tolerance=pd.Timedelta("60ms"))
    vane = log["airspeed_angle_of_attack"].to_numpy(float)
    phase = log["flight_phase"].map(_KITEPOWER_PHASES).to_numpy()
    ok = est["converged"].to_numpy(bool) & np.isfinite(vane)
    print(f"{estimate}: theta from the estimate, the flow vane from {folder}")
    for name in ("reel-out", "transition", "reel-in"):
        m = ok & (phase == name)
        if m.sum() < 100:
            continue
        print(f"  {name:10s} n {m.sum():6d}  theta {theta[m].mean():5.1f} ± {theta[m].std():4.1f}"
              f" deg  vane {vane[m].mean():5.1f} ± {vane[m].std():4.1f} deg  vane on theta: "
              f"{_fit(theta[m], vane[m])}")


def simulated_estimate(estimate: str, truth_path: str) -> None:
    est, theta = _estimate_theta(estimate)
    truth = pd.read_parquet(truth_path)
    if "time" in truth.columns:
        truth = truth.set_index("time")
    truth.index = pd.DatetimeIndex(truth.index).tz_convert("UTC") \
        if pd.DatetimeIndex(truth.index).tz is not None \
        else pd.DatetimeIndex(truth.index).tz_localize("UTC")
    phase = truth["phase"].reindex(est.index, method="nearest").to_numpy()
    ok = est["converged"].to_numpy(bool)
    print(f"{estimate}: theta from the estimate")
    for name in ("reel-out", "transition", "reel-in"):
        m = ok & (phase == name)
        if m.sum() >= 100:
            print(f"  {name:10s} n {m.sum():6d}  theta {theta[m].mean():5.1f} ± "
                  f"{theta[m].std():4.1f} deg")


def simulated_raw(path: str) -> None:
    raw = pd.read_parquet(path)
    print(f"{path}: theta from the simulator's state and true wind")
    for name in ("reel-out", "transition", "reel-in"):
        r = raw[(raw["phase"] == name).to_numpy()]
        if len(r) < 100:
            continue
        theta = inflow_angle(r[["position_x", "position_y", "position_z"]].to_numpy(),
                             r[["velocity_x", "velocity_y", "velocity_z"]].to_numpy(),
                             r[["wind_x", "wind_y", "wind_z"]].to_numpy())
        aoa = np.degrees(r["angle_of_attack"].to_numpy())
        c_l = r["lift_coefficient"].to_numpy()
        c_d = r["drag_coefficient"].to_numpy()
        th = np.radians(theta)
        print(f"  {name:10s} theta {theta.mean():5.1f} ± {theta.std():4.1f} deg  "
              f"angle of attack {aoa.mean():5.1f} ± {aoa.std():4.1f} deg, on theta "
              f"{_fit(theta, aoa)}; c_L {c_l.mean():.3f}, per rad {_fit(th, c_l)}; "
              f"c_D {c_d.mean():.3f}, per rad {_fit(th, c_d)}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--estimate", help="results Parquet of an estimate (smoothed)")
    ap.add_argument("--kitepower", help="folder of the Kitepower 2019 CSV files")
    ap.add_argument("--truth", help="truth Parquet of a simulated log")
    ap.add_argument("--raw", nargs="*", default=[], help="raw tables of rigid simulations")
    args = ap.parse_args()
    if args.estimate and args.kitepower:
        real_flight(args.estimate, args.kitepower)
    elif args.estimate and args.truth:
        simulated_estimate(args.estimate, args.truth)
    elif args.estimate:
        raise SystemExit("--estimate needs --kitepower or --truth")
    for path in args.raw:
        simulated_raw(path)


if __name__ == "__main__":
    main()
