"""Accuracy of the estimator on simulated flights: the figures of docs/validation.md.

For each fidelity (and system topology), steady winds and the paper's wind step, each sensor
setup: ten-minute mean wind speed and direction errors of the smoothed estimate (after
convergence), RMSE against the turbulence-free wind at the kite, the forward filter's time to
a speed error below 0.5 m/s and a direction error below 5 deg (from the start, and after the
step), and the estimated states that have a truth (pitot scale, shear exponent, veer).

Usage::

    python docs/scripts/accuracy.py [--fidelity point rigid] [--system ek30 kitepower-v3]
        [--speeds 6 8 11] [--duration 1800] [--setups ground airborne gps] [--no-step]
        [--pitot-scale 1.0] [--shear-exponent A] [--veer DEG_PER_100M]
        [--options '{"wind_profile": "power"}'] [--without kite_acceleration]
        [--workers 2] [--json out.json]

``--system ek30`` is the default three-line kite; ``kitepower-v3`` with ``--fidelity rigid``
flies the Kitepower topology (suspended KCU, 10 Hz Kitepower-like logs); with ``point`` it is
the point-mass model with that system's hardware. ``--without STREAM ...`` removes log
streams before estimating: ``--without kite_acceleration`` is a log without an IMU, as the
2025 Kitepower layout is.
"""

from __future__ import annotations

import argparse
import json
import math
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

import numpy as np
import pandas as pd

from kitewind.estimation import estimate, evaluate
from kitewind.simulation.api import simulate


def run_case(fidelity: str, system: str, scenario: str, speed: float | None, duration: float,
             setups: list[str], seed: int, pitot_scale: float, shear_exponent: float | None,
             veer: float | None, options: dict, without: tuple[str, ...] = ()) -> list[dict]:
    warnings.simplefilter("ignore")
    t0 = time.perf_counter()
    sim = simulate(scenario, fidelity=fidelity, duration=duration, seed=seed, wind_speed=speed,
                   system=None if system == "ek30" else system, pitot_scale=pitot_scale,
                   shear_exponent=shear_exponent,
                   veer=None if veer is None else math.radians(veer) / 100.0)
    t_sim = time.perf_counter() - t0
    unknown = sorted(set(without) - set(sim.log.streams))
    if unknown:
        raise ValueError(f"--without {unknown}: no such log stream; the log has "
                         f"{sorted(sim.log.streams)}")
    log = replace(sim.log, streams={k: f for k, f in sim.log.streams.items()
                                    if k not in without})
    changes = None
    if scenario == "step":
        changes = [sim.truth.index[0] + pd.Timedelta(seconds=300)]
    rows = []
    for setup in setups:
        t0 = time.perf_counter()
        res = estimate(log, setup=setup, smooth=True, **options)
        t_est = time.perf_counter() - t0
        row = {"fidelity": fidelity, "system": system, "scenario": scenario,
               "wind_speed": speed, "setup": setup, "pitot_scale": pitot_scale,
               "shear_exponent": shear_exponent, "veer": veer, "options": options,
               "without": list(without),
               "sim_s": round(t_sim, 1), "estimate_s": round(t_est, 1),
               "nis_per_dof": res.summary["mean_nis_per_dof"],
               "converged_share": res.summary["converged_share"]}
        for which, label in (("filter", "filter"), ("best", "smoother")):
            frame = res.to_frame(which=which)
            ev = evaluate(frame, sim.truth, changes=changes)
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
            if label == "smoother":
                conv = frame[frame["converged"]]
                states = {}
                for col in ("airspeed_scale", "shear_exponent", "veer", "steering_offset",
                            "gravity_roll"):
                    if col in conv and len(conv):
                        tail = conv[col].iloc[len(conv) // 2:]  # second half of the flight
                        states[col] = [float(np.mean(tail)), float(np.std(tail))]
                row["states"] = states
        rows.append(row)
        print(json.dumps(row), flush=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fidelity", nargs="+", default=["point", "rigid"])
    parser.add_argument("--system", nargs="+", default=["ek30"])
    parser.add_argument("--speeds", nargs="+", type=float, default=[6.0, 8.0, 11.0])
    parser.add_argument("--duration", type=float, default=1800.0)
    parser.add_argument("--setups", nargs="+", default=["ground", "airborne", "gps"])
    parser.add_argument("--no-step", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--pitot-scale", type=float, default=1.0)
    parser.add_argument("--shear-exponent", type=float, default=None)
    parser.add_argument("--veer", type=float, default=None, help="deg per 100 m")
    parser.add_argument("--options", default="{}", help="estimator options as JSON")
    parser.add_argument("--without", nargs="+", default=[],
                        help="log streams to remove before estimating")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    options = json.loads(args.options)
    jobs = []
    for system in args.system:
        for fid in args.fidelity:
            for speed in args.speeds:
                jobs.append((fid, system, "steady", speed, args.duration))
            if not args.no_step:
                jobs.append((fid, system, "step", None, 1200.0))
    common = (args.setups, args.seed, args.pitot_scale, args.shear_exponent, args.veer,
              options, tuple(args.without))
    with ProcessPoolExecutor(args.workers) as pool:
        futures = [pool.submit(run_case, *job, *common) for job in jobs]
        rows = [row for f in futures for row in f.result()]
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
