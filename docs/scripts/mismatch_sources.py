"""Which part of the rigid-body simulator the 7 m/s Kitepower wind bias comes from.

Flies the same 20-min, 7 m/s Kitepower-topology flight (seed 0) with one part of the
simulated physics removed at a time (or several), estimates each log with the defaults, and
prints, per variant and setup, the wind error against the truth at the kite in reel-out and
over all converged samples, the filter's reel-out c_L and c_D, and the wing's own reel-out
mean c_L and c_D as flown (the raw table's ``lift_coefficient``, ``drag_coefficient``).
docs/validation.md ("Still missed", item 1) holds the table this printed.

Variants (each a change of the simulated world only; the estimator is the same):

* ``default``: the shipped simulator;
* ``calm``: no turbulence;
* ``flat-polar``: C_L and C_D independent of the angle of attack from -5 to 45 deg (the
  table's values at 15 deg), so the wing's pitch cannot change its coefficients;
* ``no-sideslip-loss``: C_L and C_D independent of the sideslip (the cos^2 and sin^2 terms);
* ``no-side-force``: C_Y = 0 (no side force in sideslip);
* ``light``: a 5 mm line and a 0.5 kg control unit of 0.001 m^2 drag area;
* ``light-ideal``: ``light`` with the flat polar, no sideslip loss and no steering terms;
* ``light-ideal-no-side-force``: and C_Y = 0.

Usage::

    python docs/scripts/mismatch_sources.py [--speed 7] [--duration 1200] \\
        [--setups ground gps] [--variants default calm ...]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from kitewind.data_formats.systems import load_system
from kitewind.estimation import estimate
from kitewind.simulation.api import simulate
from kitewind.simulation.rigid import AeroTable, default_aero_table

VARIANTS = ("default", "calm", "flat-polar", "no-sideslip-loss", "no-side-force", "light",
            "light-ideal", "light-ideal-no-side-force")


def variant_table(name: str) -> AeroTable:
    """The shipped aero table with the parts ``name`` removes taken out."""
    base = default_aero_table()
    tab = base.table.copy()
    control = base.control.copy()
    parts = set(name.split("-"))
    ideal = "ideal" in parts
    if "flat" in parts or ideal:
        a = np.degrees(base.alpha)
        ref = int(np.argmin(np.abs(a - 15.0)))
        inside = (a > -5.0) & (a < 45.0)
        for c in (0, 1):
            tab[c][inside] = tab[c][ref]
    if name == "no-sideslip-loss" or ideal:
        centre = int(np.argmin(np.abs(base.beta)))
        for c in (0, 1):
            tab[c][:] = tab[c][:, centre:centre + 1]
    if ideal:
        control[0, 1] = 0.0  # lift lost with steering^2
        control[1, 1] = 0.0  # drag added with steering^2
    if name.endswith("no-side-force"):
        tab[2][:] = 0.0
    return dataclasses.replace(base, table=tab, control=control,
                               source=f"{base.source}; variant {name}")


def variant_system(name: str, folder: Path) -> str:
    """``kitepower-v3``, or a light-line copy of it written to ``folder``."""
    if not name.startswith("light"):
        return "kitepower-v3"
    light = load_system("kitepower-v3").replace(
        name="kitepower-v3-light", tether_diameter=0.005, kcu_mass=0.5, kcu_drag_area=0.001)
    path = folder / "kitepower-v3-light.yaml"
    path.write_text(json.dumps(light.to_dict()))  # JSON is YAML
    return str(path)


def study(name: str, *, speed: float, duration: float, setups: list[str],
          folder: Path) -> list[dict]:
    sim = simulate("steady", fidelity="rigid", system=variant_system(name, folder),
                   wind_speed=speed, duration=duration,
                   turbulence=0.0 if name == "calm" else None,
                   rigid_options={"aero": variant_table(name)})
    raw = sim.raw
    ro_raw = (raw["phase"] == "reel-out").to_numpy()
    truth = sim.truth  # indexed by time
    rows = []
    for setup in setups:
        est = estimate(sim.log, setup=setup).to_frame().set_index("time")
        t = truth.reindex(est.index, method="nearest")
        ok = est["converged"].to_numpy(bool)
        err = (est["wind_speed"] - t["wind_speed"]).to_numpy()
        ro = ok & (t["phase"] == "reel-out").to_numpy()
        rows.append({
            "variant": name, "setup": setup, "converged": round(float(ok.mean()), 2),
            "reel-out error": round(float(np.mean(err[ro])), 2) if ro.any() else math.nan,
            "all error": round(float(np.mean(err[ok])), 2) if ok.any() else math.nan,
            "filter c_L": round(float(est["c_L"].to_numpy()[ro].mean()), 3),
            "filter c_D": round(float(est["c_D"].to_numpy()[ro].mean()), 3),
            "wing c_L": round(float(raw["lift_coefficient"].to_numpy()[ro_raw].mean()), 3),
            "wing c_D": round(float(raw["drag_coefficient"].to_numpy()[ro_raw].mean()), 3),
            "sideslip rms [deg]": round(float(np.degrees(np.sqrt(np.mean(
                raw["sideslip_angle"].to_numpy()[ro_raw] ** 2)))), 1),
        })
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speed", type=float, default=7.0)
    parser.add_argument("--duration", type=float, default=1200.0)
    parser.add_argument("--setups", nargs="+", default=["ground", "gps"])
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.variants:
            rows += study(name, speed=args.speed, duration=args.duration, setups=args.setups,
                          folder=Path(tmp))
            print(pd.DataFrame(rows[-len(args.setups):]).to_string(index=False, header=False),
                  flush=True)
    frame = pd.DataFrame(rows).astype(str)
    print("| " + " | ".join(frame.columns) + " |")
    print("|" + "---|" * len(frame.columns))
    for values in frame.itertuples(index=False):
        print("| " + " | ".join(values) + " |")


if __name__ == "__main__":
    main()
