"""Accuracy of the wind-profile states against the simulated lidar, height by height.

Simulates a sheared, veering flight with a WINDCUBE file of the same wind field, estimates it
with ``wind_profile="power"`` and compares the ten-minute profile (``kitewind profile``, from
the state covariance) with the lidar at every lidar height inside the kite's swept range
(5-95 % of its heights in that window). Also the coverage of the profile's ±1σ band (share
of (window, height) pairs whose lidar value lies inside it; 68 % if calibrated), and the
estimated shear exponent and veer against the truth.

Usage::

    python docs/scripts/profile_accuracy.py [--fidelity point rigid] [--setups ground gps]
        [--alpha 0.25] [--veer 10] [--duration 1800] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import warnings
from pathlib import Path

import numpy as np

from kitewind.data_formats import read_lidar
from kitewind.estimation import estimate
from kitewind.reports.profile import profile_windows
from kitewind.simulation.api import simulate


def run(fidelity: str, setups: list[str], alpha: float, veer: float, duration: float,
        seed: int) -> list[dict]:
    sim = simulate("steady", fidelity=fidelity, duration=duration, seed=seed, wind_speed=8.0,
                   shear_exponent=alpha, veer=math.radians(veer) / 100.0, lidar=True)
    with tempfile.TemporaryDirectory() as tmp:
        sta = Path(tmp) / "lidar.sta"
        sta.write_text(sim.lidar_text, encoding="latin-1")
        lidar = read_lidar(sta)
    rows = []
    for setup in setups:
        res = estimate(sim.log, setup=setup, wind_profile="power")
        frame = res.to_frame()
        prof = profile_windows(frame, res.summary, heights=list(lidar.heights))
        speed_err, dir_err, inside_s, inside_d, per_height = [], [], [], [], {}
        for _, r in prof[prof["in_swept_range"]].iterrows():
            t, z = r["interval_start"], r["height"]
            if t not in lidar.data.index:
                continue
            ls = float(lidar.data.loc[t, ("wind_speed", z)])
            ld = math.degrees(float(lidar.data.loc[t, ("wind_direction", z)]))  # rad in memory
            if not (np.isfinite(ls) and np.isfinite(ld)):
                continue
            es = r["wind_speed"] - ls
            ed = (r["wind_direction"] - ld + 180.0) % 360.0 - 180.0
            speed_err.append(es)
            dir_err.append(ed)
            inside_s.append(abs(es) <= r["wind_speed_std"])
            inside_d.append(abs(ed) <= r["wind_direction_std"])
            per_height.setdefault(z, []).append((es, ed))
        conv = frame[frame["converged"]]
        tail = conv.iloc[len(conv) // 2:]
        row = {
            "fidelity": fidelity, "setup": setup, "alpha_true": alpha, "veer_true": veer,
            "alpha": float(tail["shear_exponent"].mean()), "veer": float(tail["veer"].mean()),
            "pairs": len(speed_err),
            "max_abs_speed_error": float(np.max(np.abs(speed_err))) if speed_err else None,
            "max_abs_direction_error": float(np.max(np.abs(dir_err))) if dir_err else None,
            "coverage_speed": float(np.mean(inside_s)) if inside_s else None,
            "coverage_direction": float(np.mean(inside_d)) if inside_d else None,
            "per_height": {f"{z:g}": [round(float(np.mean([e[0] for e in v])), 2),
                                      round(float(np.mean([e[1] for e in v])), 1)]
                           for z, v in sorted(per_height.items())},
        }
        rows.append(row)
        print(json.dumps(row), flush=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fidelity", nargs="+", default=["point", "rigid"])
    parser.add_argument("--setups", nargs="+", default=["ground", "gps"])
    parser.add_argument("--alpha", type=float, default=0.25)
    parser.add_argument("--veer", type=float, default=10.0, help="deg per 100 m")
    parser.add_argument("--duration", type=float, default=1800.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    rows = []
    for fid in args.fidelity:
        rows += run(fid, args.setups, args.alpha, args.veer, args.duration, args.seed)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
