"""Accuracy of the wind-profile states against the simulated lidar, height by height.

Simulates a sheared, veering flight with a WINDCUBE file of the same wind field, estimates it
with ``wind_profile="power"`` and compares the ten-minute profile (``kitewind profile``, from
the state covariance) with the lidar at every lidar height inside the kite's swept range
(5-95 % of its heights in that window). Also the coverage of the profile's ±1σ band (share
of (window, height) pairs whose lidar value lies inside it; 68 % if calibrated), and the
estimated shear exponent and veer against the truth.

A 30-min flight has two or three ten-minute windows and a handful of heights, whose errors
are correlated: its coverage is a noisy figure. ``--seeds N`` flies N flights (seeds 0 ... N-1)
and also prints the coverage pooled over all of them, against the lidar and against the
simulated wind's turbulence-free profile (the filter's own target; the lidar adds its
sampling of the turbulence), with the mean bias and the RMS of the errors over the band.

Usage::

    python docs/scripts/profile_accuracy.py [--fidelity point rigid] [--setups ground gps]
        [--alpha 0.25] [--veer 10] [--duration 1800] [--seeds N] [--json out.json]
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


def _mean_profile(truth, alpha: float, veer: float, z_ref: float = 100.0):
    """The simulated wind's turbulence-free profile, from the truth at the kite.

    ``(speed(z), direction(z))`` [m/s], [deg FROM]: the power law with the simulated
    ``alpha`` and the veer [deg/100 m] through the truth's ``*_mean`` columns.
    """
    z = truth["height"].to_numpy()
    ok = z > 20.0
    u = truth["wind_speed_mean"].to_numpy()[ok]
    d = np.degrees(truth["wind_direction_mean"].to_numpy()[ok])
    u_ref = float(np.median(u / (z[ok] / z_ref) ** alpha))
    turn = np.radians(d - veer * (z[ok] - z_ref) / 100.0)
    d_ref = math.degrees(math.atan2(np.mean(np.sin(turn)), np.mean(np.cos(turn))))
    return (lambda h: u_ref * (h / z_ref) ** alpha,
            lambda h: (d_ref + veer * (h - z_ref) / 100.0) % 360.0)


def run(fidelity: str, setups: list[str], alpha: float, veer: float, duration: float,
        seed: int, options: dict | None = None) -> list[dict]:
    sim = simulate("steady", fidelity=fidelity, duration=duration, seed=seed, wind_speed=8.0,
                   shear_exponent=alpha, veer=math.radians(veer) / 100.0, lidar=True)
    with tempfile.TemporaryDirectory() as tmp:
        sta = Path(tmp) / "lidar.sta"
        sta.write_text(sim.lidar_text, encoding="latin-1")
        lidar = read_lidar(sta)
    speed_at, direction_at = _mean_profile(sim.truth, alpha, veer)
    rows = []
    for setup in setups:
        res = estimate(sim.log, setup=setup, **{"wind_profile": "power", **(options or {})})
        frame = res.to_frame()
        prof = profile_windows(frame, res.summary, heights=list(lidar.heights))
        speed_err, dir_err, inside_s, inside_d, per_height = [], [], [], [], {}
        pairs = []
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
            pairs.append({"speed_error_lidar": es, "direction_error_lidar": ed,
                          "speed_error_truth": r["wind_speed"] - speed_at(z),
                          "direction_error_truth": (r["wind_direction"] - direction_at(z)
                                                    + 180.0) % 360.0 - 180.0,
                          "speed_std": r["wind_speed_std"],
                          "direction_std": r["wind_direction_std"]})
        conv = frame[frame["converged"]]
        tail = conv.iloc[len(conv) // 2:]
        row = {
            "fidelity": fidelity, "setup": setup, "seed": seed, "alpha_true": alpha,
            "veer_true": veer,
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
        print(json.dumps(row), flush=True)
        row["pairs_table"] = pairs
        rows.append(row)
    return rows


def pooled(rows: list[dict]) -> list[dict]:
    """Coverage of the ±1σ band pooled over seeds, per fidelity and setup."""
    out = []
    for key in sorted({(r["fidelity"], r["setup"]) for r in rows}):
        pairs = [p for r in rows if (r["fidelity"], r["setup"]) == key
                 for p in r["pairs_table"]]
        if not pairs:
            continue
        row = {"fidelity": key[0], "setup": key[1], "pairs": len(pairs),
               "flights": sum((r["fidelity"], r["setup"]) == key for r in rows)}
        for q, std in (("speed", "speed_std"), ("direction", "direction_std")):
            sd = np.array([p[std] for p in pairs])
            row[f"mean_{q}_std"] = round(float(np.mean(sd)), 3)
            for ref in ("truth", "lidar"):
                e = np.array([p[f"{q}_error_{ref}"] for p in pairs])
                row[f"{q}_{ref}"] = {"bias": round(float(np.mean(e)), 3),
                                     "rmse": round(float(np.sqrt(np.mean(e**2))), 3),
                                     "coverage": round(float(np.mean(np.abs(e) <= sd)), 2)}
        out.append(row)
        print("pooled", json.dumps(row), flush=True)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fidelity", nargs="+", default=["point", "rigid"])
    parser.add_argument("--setups", nargs="+", default=["ground", "gps"])
    parser.add_argument("--alpha", type=float, default=0.25)
    parser.add_argument("--veer", type=float, default=10.0, help="deg per 100 m")
    parser.add_argument("--duration", type=float, default=1800.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--seeds", type=int, default=None,
                        help="fly seeds 0 ... N-1 and pool the coverage (overrides --seed)")
    parser.add_argument("--options", default="{}", help="estimator options as JSON")
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    seeds = range(args.seeds) if args.seeds else [args.seed]
    rows = []
    for fid in args.fidelity:
        for seed in seeds:
            rows += run(fid, args.setups, args.alpha, args.veer, args.duration, seed,
                        json.loads(args.options))
    summary = pooled(rows)
    if args.json:
        Path(args.json).write_text(json.dumps({"flights": rows, "pooled": summary}, indent=1))


if __name__ == "__main__":
    main()
