"""Synthetic-log regression suite: short simulated logs whose accuracy table is stored.

A fixed set of short logs (point-mass and rigid-body fidelity, the EK30 three-line and the
Kitepower suspended-KCU topology, every sensor setup, a miscalibrated pitot, a uniform
wind) is estimated
and scored against the simulator's truth. :data:`CASES` lists them; ``accuracy.json`` beside
this file stores the figures of every case for several seeds. ``test_regression.py`` runs
seed 0 in CI and fails when a figure worsens beyond its measured seed-to-seed spread.

Regenerate the stored table (all seeds; about 15 minutes on two cores) after a change that
is meant to move the figures, and say why in the commit::

    python3 tests/regression/harness.py --update [--workers 2]

Figures per case (smoothed estimate, ten-minute clock windows of converged samples, as
``kitewind evaluate``): ``speed_error`` the largest |10-min mean wind speed error| [m/s],
``direction_error`` the largest |10-min vector-mean direction error| [deg], ``speed_rmse``
the instantaneous RMSE against the turbulence-free wind at the kite [m/s],
``convergence_s`` the filter's time to converge (:func:`kitewind.estimation.evaluate`) [s],
``scale_error`` |estimated - true pitot scale| at the end [-] where the scale is estimated.

A figure fails when it is worse than seed 0's by more than the spread over the stored seeds
(at least :data:`FLOORS`); a figure (or a converged window) that some stored seed never
produced may be missing.
"""

from __future__ import annotations

import argparse
import json
import math
import warnings
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

TABLE = Path(__file__).with_name("accuracy.json")
SEEDS = (0, 1, 2)
#: figures compared by the suite, all "smaller is better"
FIGURES = ("speed_error", "direction_error", "speed_rmse", "convergence_s", "scale_error")
#: allowance under which a change counts as numerical noise (platform BLAS, float order)
FLOORS = {"speed_error": 0.02, "direction_error": 0.2, "speed_rmse": 0.02,
          "convergence_s": 5.0, "scale_error": 0.005}


@dataclass(frozen=True)
class Flight:
    """A simulated log: fidelity, system and the pitot's true scale."""

    fidelity: str
    system: str | None = None
    pitot_scale: float = 1.0
    wind_speed: float = 8.0
    duration: float = 780.0
    #: the wind's power-law shear; None: the simulator's default (0.14, which the one-wind
    #: model's line assumes); 0: a uniform wind (docs/validation.md, item 15)
    shear_exponent: float | None = None
    #: three minutes before a clock ten-minute window: the start-up and burn-in fall before
    #: it, so the window 12:00-12:10 is the one scored
    start: str = "2024-06-01T11:57:00Z"


@dataclass(frozen=True)
class Case:
    """One estimate of a :class:`Flight` with a sensor setup."""

    name: str
    flight: Flight
    setup: str
    options: dict[str, Any] = field(default_factory=dict, hash=False, compare=False)


_PM = Flight("point")
_PM_PITOT = Flight("point", pitot_scale=0.8)
_EK30 = Flight("rigid")
_EK30_PITOT = Flight("rigid", pitot_scale=0.85)
_EK30_UNIFORM = Flight("rigid", shear_exponent=0.0)
_KP = Flight("rigid", system="kitepower-v3", wind_speed=9.0)
_KP_PITOT = Flight("rigid", system="kitepower-v3", wind_speed=9.0, pitot_scale=0.85)

CASES: tuple[Case, ...] = (
    Case("point-ground", _PM, "ground"),
    Case("point-airborne", _PM, "airborne"),
    Case("point-gps", _PM, "gps"),
    Case("point-gps-pitot0.8", _PM_PITOT, "gps"),
    Case("ek30-ground", _EK30, "ground"),
    Case("ek30-airborne", _EK30, "airborne"),
    Case("ek30-gps", _EK30, "gps"),
    Case("ek30-airborne-pitot0.85", _EK30_PITOT, "airborne"),
    Case("ek30-ground-uniform", _EK30_UNIFORM, "ground"),
    Case("ek30-gps-uniform-anemometer", _EK30_UNIFORM, "gps",
         {"line_shear": "anemometer"}),
    Case("kitepower-ground", _KP, "ground"),
    Case("kitepower-gps", _KP, "gps"),
    Case("kitepower-gps-pitot0.85", _KP_PITOT, "gps"),
)


@lru_cache(maxsize=4)
def simulated(flight: Flight, seed: int):
    """The simulation of ``flight`` with ``seed`` (cached: setups share a log)."""
    from kitewind.simulation.api import simulate

    return simulate("steady", fidelity=flight.fidelity, duration=flight.duration, seed=seed,
                    wind_speed=flight.wind_speed, system=flight.system,
                    pitot_scale=flight.pitot_scale, start=flight.start,
                    shear_exponent=flight.shear_exponent)


def run_case(case: Case, seed: int = 0) -> dict[str, float | None]:
    """Estimate ``case`` on its flight simulated with ``seed``; its figures (see module)."""
    from kitewind.estimation import estimate, evaluate

    sim = simulated(case.flight, seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = estimate(sim.log, setup=case.setup, **case.options)
    frame = result.to_frame(which="best")
    ev = evaluate(frame, sim.truth)
    windows = ev["ten_minute"]["windows"]
    conv = ev["convergence"][0]["wind_speed_seconds"] if ev["convergence"] else None
    scale = None
    if "airspeed_scale" in frame.columns:
        last = frame["airspeed_scale"][frame["converged"]].dropna()
        if len(last):
            scale = abs(float(last.iloc[-1]) - case.flight.pitot_scale)
    return {
        "speed_error": max((abs(w["speed_error"]) for w in windows), default=None),
        "direction_error": max((abs(w["direction_error"]) for w in windows), default=None),
        "speed_rmse": ev["wind_speed_mean"]["rmse"],
        "convergence_s": None if conv is None or not math.isfinite(conv) else float(conv),
        "scale_error": scale,
        "windows": len(windows),
    }


def allowed(figure: str, stored: dict[str, list[float | None]]) -> float | None:
    """Largest acceptable value of ``figure``: the seed-0 figure plus the seed spread.

    ``None`` when the stored seeds never produced the figure (nothing to guard).
    """
    values = stored.get(figure)
    if not values or values[0] is None:
        return None
    finite = [v for v in values if v is not None]
    spread = max(finite) - min(finite)
    return values[0] + max(spread, FLOORS[figure])


def _one(job: tuple[str, int]) -> tuple[str, int, dict]:
    name, seed = job
    case = next(c for c in CASES if c.name == name)
    return name, seed, run_case(case, seed)


def update(workers: int = 2) -> dict:
    """Run every case for every seed and write :data:`TABLE`."""
    from concurrent.futures import ProcessPoolExecutor

    # jobs of one flight and seed next to each other, so a worker's cache is reused
    jobs = [(c.name, s) for s in SEEDS for c in CASES]
    rows: dict[str, dict[int, dict]] = {}
    with ProcessPoolExecutor(workers) as pool:
        for name, seed, figures in pool.map(_one, jobs, chunksize=4):
            rows.setdefault(name, {})[seed] = figures
            print(name, seed, json.dumps(figures), flush=True)
    table = {"seeds": list(SEEDS), "cases": {}}
    for case in CASES:
        per_seed = rows[case.name]
        table["cases"][case.name] = {
            "fidelity": case.flight.fidelity, "system": case.flight.system or "ek30",
            "setup": case.setup, "pitot_scale": case.flight.pitot_scale,
            "duration_s": case.flight.duration,
            **({"shear_exponent": case.flight.shear_exponent}
               if case.flight.shear_exponent is not None else {}),
            **({"options": case.options} if case.options else {}),
            **{fig: [per_seed[s][fig] for s in SEEDS] for fig in FIGURES + ("windows",)},
        }
    TABLE.write_text(json.dumps(table, indent=1) + "\n")
    return table


def markdown(table: dict) -> str:
    """The stored table as Markdown (docs/validation.md): seed 0 and the seed range."""
    def cell(values, fmt):
        finite = [v for v in values if v is not None]
        if values[0] is None:
            return "-"
        return f"{fmt.format(values[0])} ({fmt.format(min(finite))}-{fmt.format(max(finite))})"

    lines = ["| case | 10-min speed [m/s] | 10-min direction [deg] | RMSE [m/s] | "
             "convergence [s] | pitot scale |", "|---|---|---|---|---|---|"]
    for name, row in table["cases"].items():
        lines.append(f"| {name} | {cell(row['speed_error'], '{:.2f}')} | "
                     f"{cell(row['direction_error'], '{:.1f}')} | "
                     f"{cell(row['speed_rmse'], '{:.2f}')} | "
                     f"{cell(row['convergence_s'], '{:.0f}')} | "
                     f"{cell(row['scale_error'], '{:.3f}')} |")
    return "\n".join(lines)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--update", action="store_true", help="rerun all seeds, rewrite the table")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    if args.update:
        update(args.workers)
    print(markdown(json.loads(TABLE.read_text())))
