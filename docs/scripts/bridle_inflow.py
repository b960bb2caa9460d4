"""What sets the wing's lift coefficient over a cycle on the Kitepower topology.

docs/validation.md, item 19.

Simulates a rigid-body Kitepower-topology flight (or reads its raw table) and prints, per
flight phase, from the simulator's own state (not the estimator's):

- how far the bridle (the line from the control unit to the wing) leans from the chord
  (the straight line from the station to the wing, which the estimator's point mass has),
  and how much of that lean lies along the airflow;
- the wing's angle of attack regressed on the inflow angle against the bridle and against
  the chord (the inflow angle is the airspeed's angle out of the plane normal to the line);
- the wing's flown ``c_L`` and ``c_D`` regressed on candidate predictors: the two inflow
  angles, and the tilt of the lines' pull on the wing by the wing's own weight (and
  inertia) along the airflow, ``-m_w g.e / |F|`` (``-m_w (a + g).e / |F|``), with ``e`` the
  airspeed's direction and ``|F|`` the wing's aerodynamic force at the phase's mean
  coefficients.

``--kcu-mass`` flies the same system with another control-unit mass (0.5 kg: the "light"
world of docs/scripts/mismatch_sources.py, with its drag kept).

Usage::

    python docs/scripts/bridle_inflow.py [--speed 7] [--duration 600] [--seed 0] \\
        [--kcu-mass 0.5] [--raw RAW.parquet]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from kitewind.data_formats.systems import load_system
from kitewind.simulation.api import simulate


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=1)[:, None]


def _fit(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Slope, intercept and R^2 of ``y`` on ``x``."""
    slope, intercept = np.polyfit(x, y, 1)
    res = y - (slope * x + intercept)
    return float(slope), float(intercept), float(1.0 - res.var() / y.var())


def analyse(raw: pd.DataFrame, *, wing_mass: float, area: float, rho: float) -> dict:
    out: dict = {}
    g = np.array([0.0, 0.0, 9.81])
    for phase in ("reel-out", "reel-in"):
        r = raw[(raw["phase"] == phase).to_numpy()]
        x = r[["position_x", "position_y", "position_z"]].to_numpy()
        v = r[["velocity_x", "velocity_y", "velocity_z"]].to_numpy()
        a = r[["acceleration_x", "acceleration_y", "acceleration_z"]].to_numpy()
        kcu = r[["kcu_position_x", "kcu_position_y", "kcu_position_z"]].to_numpy()
        va = r[["wind_x", "wind_y", "wind_z"]].to_numpy() - v
        speed = np.linalg.norm(va, axis=1)
        e = va / speed[:, None]
        chord = _unit(x)
        bridle = _unit(x - kcu)
        cl = r["lift_coefficient"].to_numpy()
        cd = r["drag_coefficient"].to_numpy()
        aoa = np.degrees(r["angle_of_attack"].to_numpy())
        inflow_b = np.arcsin(np.sum(e * bridle, axis=1))
        inflow_c = np.arcsin(np.sum(e * chord, axis=1))
        force = 0.5 * rho * area * speed**2 * np.hypot(cl.mean(), cd.mean())
        predictors = {
            "inflow against the bridle [rad]": inflow_b,
            "inflow against the chord [rad]": inflow_c,
            "weight tilt -m_w g.e/|F| [rad]": -wing_mass * (e @ g) / force,
            "weight and inertia tilt -m_w (a+g).e/|F| [rad]":
                -wing_mass * np.sum((a + g) * e, axis=1) / force,
        }
        lean = np.degrees(np.arccos(np.clip(np.sum(bridle * chord, axis=1), -1.0, 1.0)))
        row = {
            "samples": len(r),
            "bridle lean from the chord [deg], mean": round(float(lean.mean()), 2),
            "its part along the airflow [deg], mean / std": [
                round(float(np.degrees(np.mean(np.sum((bridle - chord) * e, axis=1)))), 2),
                round(float(np.degrees(np.std(np.sum((bridle - chord) * e, axis=1)))), 2)],
            "angle of attack [deg], mean / std": [round(float(aoa.mean()), 2),
                                                  round(float(aoa.std()), 2)],
            "c_L mean / std": [round(float(cl.mean()), 3), round(float(cl.std()), 3)],
            "c_D mean / std": [round(float(cd.mean()), 4), round(float(cd.std()), 4)],
        }
        for name in ("inflow against the bridle [rad]", "inflow against the chord [rad]"):
            s, i, r2 = _fit(np.degrees(predictors[name]), aoa)
            row[f"angle of attack on the {name.split(' [')[0]}: deg per deg, R^2"] = [
                round(s, 3), round(r2, 2)]
        for name, z in predictors.items():
            row[f"c_L, c_D on the {name}: slope per unit, R^2"] = [
                [round(_fit(z, cl)[0], 3), round(_fit(z, cl)[2], 2)],
                [round(_fit(z, cd)[0], 3), round(_fit(z, cd)[2], 2)]]
        out[phase] = row
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speed", type=float, default=7.0)
    parser.add_argument("--duration", type=float, default=600.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--kcu-mass", type=float, default=None)
    parser.add_argument("--raw", default=None, help="a rigid Kitepower-topology raw table")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    system = load_system("kitepower-v3")
    if args.kcu_mass is not None:
        system = system.replace(name="kitepower-v3-kcu", kcu_mass=args.kcu_mass)
    if args.raw:
        raw = pd.read_parquet(args.raw)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "system.yaml"
            path.write_text(json.dumps(system.to_dict()))  # JSON is YAML
            raw = simulate("steady", fidelity="rigid", system=str(path),
                           wind_speed=args.speed, duration=args.duration,
                           seed=args.seed).raw
    result = analyse(raw, wing_mass=system.kite_mass, area=system.kite_area,
                     rho=system.air_density)
    for phase, row in result.items():
        print(phase)
        for key, value in row.items():
            print(f"  {key}: {json.dumps(value)}")


if __name__ == "__main__":
    main()
