"""Where in the pumping cycle a simulated flight's wind error sits (docs/validation.md).

Runs the estimator on a simulated log and prints, against the truth at the kite (converged
samples only):

- the mean wind-speed error per flight phase (reel-out, transition, reel-in);
- over each reel-out, cut into fifths: the error, the estimated ``c_L`` and ``c_D``;
- with ``--fixed CL CD``: the model's misses at the true state and wind when ``c_L`` and
  ``c_D`` are held at those values and only the roll per unit steering is solved per
  sample (``docs/scripts/implied_roll.py`` solves all three), along the tether, the flight
  path and across it, and in the ground force.

``--quiet-sensors`` first simulates the same flight again (same scenario, seed and truth)
with every sensor noise at zero and uses that log instead.

Usage::

    kitewind simulate kp7.mcap --fidelity rigid --system kitepower-v3 --wind-speed 7 \\
        --duration 1200 --truth kp7_truth.parquet
    python docs/scripts/reelout_bias.py kp7.mcap kp7_truth.parquet --setup ground \\
        [--options '{"tether_drag_normal": false}'] [--fixed 0.76 0.175]
"""

from __future__ import annotations

import argparse
import json
import warnings

import numpy as np
import pandas as pd
from implied_roll import model_misses, true_reelout_states  # docs/scripts, beside this file
from scipy.optimize import least_squares

from kitewind.data_formats import read_log
from kitewind.estimation import estimate
from kitewind.model import pointmass as pm


def reelout_fraction(phase: np.ndarray) -> np.ndarray:
    """0 .. 1 through each reel-out, NaN elsewhere."""
    ro = phase == "reel-out"
    frac = np.full(len(phase), np.nan)
    starts = np.flatnonzero(ro & ~np.r_[False, ro[:-1]])
    for s in starts:
        e = s
        while e < len(ro) and ro[e]:
            e += 1
        frac[s:e] = np.arange(e - s) / (e - s)
    return frac


def fixed_coefficient_misses(log, truth: pd.DataFrame, c_l: float, c_d: float, *,  # noqa: ANN001
                             every: int = 20) -> pd.DataFrame:
    """Per reel-out sample: the model's misses at the true state with c_L, c_D fixed."""
    p = pm.pack_parameters(log.system, force_model="ground", all_lines=True, gravity_roll=0.88)
    out = []
    c_u = np.array([0.3])
    for _t, r, q, u, force in true_reelout_states(log, truth, every=every):
        q[pm.ICL], q[pm.ICD] = c_l, c_d

        def miss(th, q=q, u=u, force=force):
            qq = q.copy()
            qq[pm.ICU] = th[0]
            return model_misses(qq, u, p, force)

        c_u = least_squares(miss, c_u, bounds=([-2.0], [2.0])).x
        m = miss(c_u)
        radial = q[pm.IX] / np.linalg.norm(q[pm.IX])
        path = q[pm.IV] - radial * (q[pm.IV] @ radial)
        path /= np.linalg.norm(path)
        across = np.cross(radial, path)
        out.append({"fraction": r.fraction, "radial": m[:3] @ radial, "path": m[:3] @ path,
                    "across": m[:3] @ across, "force": m[3] * 50.0})
    return pd.DataFrame(out)


def quiet_sensor_log(log_path: str) -> str:
    """The same flight with every sensor noise at zero (``<log>.quiet.mcap``)."""
    from kitewind.data_formats import write_mcap
    from kitewind.simulation import sensors
    from kitewind.simulation.api import simulate

    log = read_log(log_path)
    meta = log.metadata.get("simulation")
    if not isinstance(meta, dict) or "scenario" not in meta or "wind" not in meta:
        raise SystemExit(f"{log_path}: not a kitewind simulation (no simulation metadata)")
    keys = set(sensors.SENSOR_NOISE) | set(sensors.EXTRA_SENSOR_NOISE)
    sim = simulate(meta["scenario"], fidelity=meta["fidelity"], system=log.system.name,
                   duration=meta["duration"], wind_speed=meta["wind"]["speed"],
                   seed=meta["seed"], sensor_options={"noise": dict.fromkeys(keys, 0.0)})
    out = log_path + ".quiet.mcap"
    write_mcap(sim.log, out)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("log")
    parser.add_argument("truth")
    parser.add_argument("--setup", default="ground")
    parser.add_argument("--options", default="{}", help="estimator options as JSON")
    parser.add_argument("--fixed", nargs=2, type=float, metavar=("CL", "CD"))
    parser.add_argument("--quiet-sensors", action="store_true")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    log_path = quiet_sensor_log(args.log) if args.quiet_sensors else args.log
    log = read_log(log_path)
    truth = pd.read_parquet(args.truth).set_index("time")
    truth["fraction"] = reelout_fraction(truth["phase"].to_numpy())
    res = estimate(log, setup=args.setup, **json.loads(args.options))
    est = res.to_frame().set_index("time")
    t = truth.reindex(est.index, method="nearest")
    ok = est["converged"].to_numpy(bool)
    frame = pd.DataFrame({"error": est["wind_speed"] - t["wind_speed"], "phase": t["phase"],
                          "fraction": t["fraction"], "c_L": est["c_L"], "c_D": est["c_D"],
                          "tether_length": t["tether_length"]})[ok]
    print(f"{args.setup}: mean error {frame['error'].mean():+.3f} m/s over {ok.sum()} "
          "converged samples")
    print(frame.groupby("phase")["error"].agg(["mean", "size"]).round(3))
    fifth = np.floor(frame["fraction"] * 5).clip(0, 4)
    print(frame.groupby(fifth)[["error", "c_L", "c_D", "tether_length"]].mean().round(3))
    if args.fixed:
        misses = fixed_coefficient_misses(log, truth, *args.fixed)
        print(f"misses at the true state with c_L {args.fixed[0]}, c_D {args.fixed[1]} "
              "(m/s^2, N), RMS:")
        print(np.sqrt((misses[["radial", "path", "across", "force"]] ** 2).mean()).round(3))
        print(misses.groupby(np.floor(misses["fraction"] * 5).clip(0, 4))[
            ["path", "across", "force"]].mean().round(3))


if __name__ == "__main__":
    main()
