"""Accuracy of the estimator on simulated flights: the figures of docs/validation.md.

For each fidelity, steady winds and the paper's wind step, each sensor setup: ten-minute mean
wind speed and direction errors of the smoothed estimate (after convergence), RMSE against
the turbulence-free wind at the kite, and the forward filter's time to a speed error below
0.5 m/s and a direction error below 5 deg (from the start, and after the step).

Usage::

    python docs/scripts/accuracy.py [--fidelity point rigid] [--speeds 6 8 11]
        [--duration 1200] [--setups ground airborne gps] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import time
import warnings

import pandas as pd

from kitewind.estimation import estimate, evaluate
from kitewind.simulation.api import simulate


def run_case(fidelity: str, scenario: str, speed: float | None, duration: float,
             setups: list[str], seed: int) -> list[dict]:
    t0 = time.perf_counter()
    sim = simulate(scenario, fidelity=fidelity, duration=duration, seed=seed, wind_speed=speed)
    t_sim = time.perf_counter() - t0
    changes = None
    if scenario == "step":
        changes = [sim.truth.index[0] + pd.Timedelta(seconds=300)]
    rows = []
    for setup in setups:
        t0 = time.perf_counter()
        res = estimate(sim.log, setup=setup, smooth=True)
        t_est = time.perf_counter() - t0
        row = {"fidelity": fidelity, "scenario": scenario, "wind_speed": speed, "setup": setup,
               "sim_s": round(t_sim, 1), "estimate_s": round(t_est, 1),
               "nis_per_dof": res.summary["mean_nis_per_dof"]}
        for which, label in (("filter", "filter"), ("best", "smoother")):
            ev = evaluate(res.to_frame(which=which), sim.truth, changes=changes)
            wins = ev["ten_minute"]["windows"]
            # skip the first window (convergence) when there is more than one
            late = wins[1:] if len(wins) > 1 else wins
            row[label] = {
                "speed_rmse": ev["wind_speed_mean"]["rmse"],
                "speed_bias": ev["wind_speed_mean"]["bias"],
                "direction_rmse": ev["wind_direction_mean"]["rmse"],
                "ten_min_speed": [round(w["speed_error"], 3) for w in wins],
                "ten_min_direction": [round(w["direction_error"], 2) for w in wins],
                "max_ten_min_speed_after_first": max((abs(w["speed_error"]) for w in late),
                                                     default=None),
                "max_ten_min_direction_after_first": max(
                    (abs(w["direction_error"]) for w in late), default=None),
                "position_mean": ev.get("position", {}).get("mean_norm"),
                "velocity_mean": ev.get("velocity", {}).get("mean_norm"),
                "convergence": ev["convergence"],
            }
        rows.append(row)
        print(json.dumps(row), flush=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fidelity", nargs="+", default=["point", "rigid"])
    parser.add_argument("--speeds", nargs="+", type=float, default=[6.0, 8.0, 11.0])
    parser.add_argument("--duration", type=float, default=1800.0)
    parser.add_argument("--setups", nargs="+", default=["ground", "airborne", "gps"])
    parser.add_argument("--no-step", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    rows = []
    for fid in args.fidelity:
        for speed in args.speeds:
            rows += run_case(fid, "steady", speed, args.duration, args.setups, args.seed)
        if not args.no_step:
            rows += run_case(fid, "step", None, 1200.0, args.setups, args.seed)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
