"""What the estimator's point-mass model needs to reproduce a simulated flight, per sample.

For each sample of a rigid-body log (every ``--every``-th truth row in reel-out), solve for
the ``c_L``, ``c_D`` and ``c_u`` with which the model (the paper's: no passive roll, or a
fixed ``--gravity-roll``) reproduces the true kite acceleration and the logged ground force,
given the true wind at the kite. Then regress the implied roll angle ``psi = c_u u`` on the
steering alone and on the steering plus the weight's span term
``sin(course) cos(elevation) / |v_a|^2``, and print both R^2; and on the steering, that
term and the same span term without ``1 / |v_a|^2`` (a lateral force that scales with the
lift instead of the weight). This is how the missing
passive roll was found (docs/validation.md: 0.58 -> 0.94 on the Kitepower 9 m/s log). Also
the implied c_L and c_D regressed on the inflow angle (the apparent wind's angle out of the
plane across the line; docs/validation.md, the 7 m/s Kitepower item).

Usage::

    kitewind simulate kp9.mcap --fidelity rigid --system kitepower-v3 --wind-speed 9 \\
        --duration 1200 --truth kp9_truth.parquet
    python docs/scripts/implied_roll.py kp9.mcap kp9_truth.parquet [--gravity-roll 0]
"""

from __future__ import annotations

import argparse
import json
import warnings

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

from kitewind.data_formats import read_log
from kitewind.model import pointmass as pm


def true_reelout_states(log, truth: pd.DataFrame, *, every: int):  # noqa: ANN001, ANN201
    """The model's view of the truth at every ``every``-th reel-out row.

    ``truth`` is the simulator's table indexed by time. Yields ``(time, row, q, u, force)``:
    the state with the true position, velocity, acceleration and wind (coefficients 0), the
    model input (logged steering, true length, reel-out speed and its smoothed derivative)
    and the logged ground force. [SI]
    """
    dt = (truth.index[1] - truth.index[0]).total_seconds()
    lddot = pd.Series(np.gradient(truth["tether_reelout_speed"].to_numpy(), dt),
                      index=truth.index).rolling(21, center=True, min_periods=1).mean()
    rows = truth.iloc[::every]
    rows = rows[rows["phase"] == "reel-out"]
    steer = log["steering"]["steering_input"].reindex(rows.index, method="nearest")
    force = log["tether"]["tether_force"].reindex(rows.index, method="nearest")
    for t, r in rows.iterrows():
        q = np.zeros(pm.NX)
        q[pm.IX] = [r.position_x, r.position_y, r.position_z]
        q[pm.IV] = [r.velocity_x, r.velocity_y, r.velocity_z]
        q[pm.IA] = [r.acceleration_x, r.acceleration_y, r.acceleration_z]
        q[pm.IW] = [r.wind_x, r.wind_y]
        u = pm.input_vector(steering=float(steer.loc[t]), length=float(r.tether_length),
                            reelout_speed=float(r.tether_reelout_speed))
        u[pm.U_REELOUT_ACCELERATION] = lddot.loc[t]
        yield t, r, q, u, float(force.loc[t])


def model_misses(q: np.ndarray, u: np.ndarray, p: np.ndarray, force: float) -> np.ndarray:
    """The model's acceleration minus the state's [m/s^2], and its ground force minus the
    logged one over 50 N (the least-squares weighting of both scripts)."""
    a, _ = pm.model_acceleration(q, u, p)
    return np.r_[a - q[pm.IA], (pm.hx(q, u, p)[pm.Z_FORCE] - force) / 50.0]


def implied(log_path: str, truth_path: str, *, every: int, gravity_roll: float) -> pd.DataFrame:
    log = read_log(log_path)
    truth = pd.read_parquet(truth_path)
    if "time" in truth.columns:  # `kitewind simulate --truth`; a frame's own index otherwise
        truth = truth.set_index("time")
    p = pm.pack_parameters(log.system, force_model="ground", all_lines=True,
                           gravity_roll=gravity_roll)
    theta = np.array([0.8, 0.15, 0.3])
    rows = []
    for t, _r, q, u, force in true_reelout_states(log, truth, every=every):

        def residual(th, q=q, u=u, force=force):
            qq = q.copy()
            qq[pm.ICL], qq[pm.ICD], qq[pm.ICU] = th
            return model_misses(qq, u, p, force)

        sol = least_squares(residual, theta, bounds=([0.05, 0.005, -2.0], [3.0, 1.5, 2.0]))
        theta = sol.x
        rows.append({"time": t, "c_L": sol.x[0], "c_D": sol.x[1], "c_u": sol.x[2],
                     "steering": u[pm.U_STEERING], "x": q[pm.IX], "v": q[pm.IV],
                     "w": q[pm.IW]})
    return pd.DataFrame(rows).set_index("time")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("log")
    parser.add_argument("truth")
    parser.add_argument("--every", type=int, default=5, help="every n-th truth row")
    parser.add_argument("--gravity-roll", type=float, default=0.0)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    d = implied(args.log, args.truth, every=args.every, gravity_roll=args.gravity_roll)
    x = np.stack(d["x"].to_numpy())
    v = np.stack(d["v"].to_numpy())
    w = np.c_[np.stack(d["w"].to_numpy()), np.zeros(len(d))]
    rhat = x / np.linalg.norm(x, axis=1)[:, None]
    e_az = np.cross([0.0, 0.0, 1.0], rhat)
    e_az /= np.linalg.norm(e_az, axis=1)[:, None]
    e_el = np.cross(rhat, e_az)
    course = np.arctan2(np.sum(v * e_az, axis=1), np.sum(v * e_el, axis=1))
    elevation = np.arcsin(rhat[:, 2])
    va2 = np.sum((w - v) ** 2, axis=1)
    psi = (d["c_u"] * d["steering"]).to_numpy()
    steering = d["steering"].to_numpy()

    def r2(columns):
        design = np.c_[tuple(columns) + (np.ones(len(psi)),)]
        coef, *_ = np.linalg.lstsq(design, psi, rcond=None)
        return 1.0 - np.var(psi - design @ coef) / np.var(psi), coef

    r2_steer, _ = r2((steering,))
    span = np.sin(course) * np.cos(elevation)
    r2_weight, coef = r2((steering, span / va2))
    # a lateral force proportional to the lift (the dynamic pressure) instead of the weight
    # turns the lift by an angle independent of |v_a|: the span term without 1/|v_a|^2
    r2_both, coef_both = r2((steering, span / va2, span))
    out = {"samples": len(d), "gravity_roll": args.gravity_roll,
           "median_c_L": round(float(d["c_L"].median()), 3),
           "median_c_D": round(float(d["c_D"].median()), 3),
           "r2_steering": round(float(r2_steer), 3),
           "r2_steering_and_weight_span_term": round(float(r2_weight), 3),
           "coefficients": [round(float(c), 4) for c in coef],
           "r2_steering_weight_and_lift_span_terms": round(float(r2_both), 4),
           "coefficients_with_lift_span_term": [round(float(c), 4) for c in coef_both],
           "mean_va2": round(float(va2.mean()), 1)}
    # the inflow angle: the apparent wind's angle out of the plane across the line, which a
    # wing pitched by its bridle against the line sees as a change of its angle of attack
    va = w - v
    inflow = np.degrees(np.arcsin(np.sum(va * rhat, axis=1) / np.linalg.norm(va, axis=1)))
    out["inflow_angle_deg_mean_std"] = [round(float(inflow.mean()), 1),
                                        round(float(inflow.std()), 1)]
    for name in ("c_L", "c_D"):
        y = d[name].to_numpy()
        design = np.c_[inflow, np.ones(len(y))]
        c, *_ = np.linalg.lstsq(design, y, rcond=None)
        out[f"{name}_per_deg_inflow"] = round(float(c[0]), 4)
        out[f"{name}_inflow_r2"] = round(float(1.0 - np.var(y - design @ c) / np.var(y)), 2)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
