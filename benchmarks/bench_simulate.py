"""Simulator speed (and the 30-minute flights at 5-12 m/s the tests shorten).

Usage::

    python benchmarks/bench_simulate.py            # 30-min step scenario, rigid and point
    python benchmarks/bench_simulate.py --flights  # also 30 min at 5, 7, 10, 12 m/s
    python benchmarks/bench_simulate.py --segments 4 8 12 --duration 300
    python benchmarks/bench_simulate.py --kitepower      # + 30 min of the Kitepower topology
    python benchmarks/bench_simulate.py --kitepower --flights --only-kitepower

Reports wall and CPU (process) time and the ratio of simulated to CPU time. The targets
(issue 4): rigid fidelity >= 20x real time on one core (30 min in <= 90 s), point >= 200x.
The machine is shared, so the CPU time is the number to compare; wall time is printed too.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np


def _timed(fn):
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - c0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=1800.0)
    parser.add_argument("--flights", action="store_true")
    parser.add_argument("--segments", type=int, nargs="*", default=[])
    parser.add_argument("--kitepower", action="store_true",
                        help="also time the rigid Kitepower topology (--system kitepower-v3)")
    parser.add_argument("--only-kitepower", action="store_true",
                        help="skip the EK30 and point-mass cases")
    args = parser.parse_args()
    if args.only_kitepower:
        args.kitepower = True

    from kitewind.simulation.api import simulate
    from kitewind.simulation.rigid import (
        ControllerConfig,
        RigidKiteConfig,
        SimulationDiverged,
        simulate_rigid,
    )
    from kitewind.simulation.wind import WindField

    simulate("steady", fidelity="rigid", duration=2.0)   # compile / load numba caches
    simulate("steady", fidelity="point", duration=2.0)
    if args.kitepower:
        simulate("steady", fidelity="rigid", duration=2.0, system="kitepower-v3")
    d = args.duration
    print(f"{'case':44s} {'sim [s]':>8s} {'wall [s]':>9s} {'cpu [s]':>8s} {'x real':>7s}")
    if args.kitepower:
        _, wall, cpu = _timed(lambda: simulate("steady", fidelity="rigid", duration=d,
                                               system="kitepower-v3", wind_speed=8.0))
        print(f"{'kitepower-v3 rigid (KCU), steady 8 m/s':44s} {d:8.0f} {wall:9.1f} "
              f"{cpu:8.1f} {d / cpu:7.0f}")
    for fidelity in () if args.only_kitepower else ("rigid", "point"):
        _, wall, cpu = _timed(lambda f=fidelity: simulate("step", fidelity=f, duration=d))
        print(f"{'step scenario, ' + fidelity + ' (incl. sensors)':44s} {d:8.0f} {wall:9.1f} "
              f"{cpu:8.1f} {d / cpu:7.0f}")
    for n in args.segments:
        wind = WindField(speed=8.0, direction=math.radians(270), x_axis_azimuth=math.pi / 2)
        _, wall, cpu = _timed(lambda n=n, wind=wind: simulate_rigid(
            wind, duration=d, config=RigidKiteConfig(segments=n)))
        print(f"{f'rigid physics only, {n} segments per line':44s} {d:8.0f} {wall:9.1f} "
              f"{cpu:8.1f} {d / cpu:7.0f}")
    if args.flights and args.kitepower:
        _kitepower_flights(d)
    if args.flights and not args.only_kitepower:
        for speed in (5.0, 7.0, 10.0, 12.0):
            wind = WindField(speed=speed, direction=math.radians(270.0),
                             x_axis_azimuth=math.pi / 2, turbulence_intensity=0.05, seed=21)
            try:
                raw, wall, cpu = _timed(lambda w=wind: simulate_rigid(
                    w, duration=d, controller=ControllerConfig()))
            except SimulationDiverged as exc:
                print(f"{speed:4.0f} m/s: FAILED: {exc}")
                continue
            phase = raw["phase"].to_numpy()
            ro = phase == "reel-out"
            starts = np.flatnonzero(ro[1:] & ~ro[:-1]) + 1
            p = raw["mechanical_power"].to_numpy()
            cyc = [p[a:b].mean() for a, b in zip(starts[:-1], starts[1:], strict=True)]
            lines = raw[["tether_force_main", "tether_force_left", "tether_force_right"]]
            print(f"{speed:4.0f} m/s: {d:.0f} s flown in {cpu:.1f} s cpu; min height "
                  f"{raw['position_z'].min():.0f} m; min line tension {lines.min().min():.0f} N;"
                  f" {len(cyc)} full cycles, mean power per cycle "
                  f"{min(cyc, default=math.nan):.0f}..{max(cyc, default=math.nan):.0f} W")


def _kitepower_flights(d: float) -> None:
    """The Kitepower topology at 6-11 m/s: failures, tensions, elevation, power per cycle."""
    from kitewind.data_formats.systems import load_system
    from kitewind.simulation.rigid import RigidKiteConfig, SimulationDiverged, simulate_rigid
    from kitewind.simulation.wind import WindField

    config = RigidKiteConfig.for_system(load_system("kitepower-v3"))
    lines = ["tether_force", "kite_tether_force", "bridle_force_front", "bridle_force_left",
             "bridle_force_right"]
    for speed in (6.0, 7.0, 8.0, 9.0, 10.0, 11.0):
        wind = WindField(speed=speed, direction=math.radians(270.0),
                         x_axis_azimuth=math.pi / 2, turbulence_intensity=0.05, seed=21)
        try:
            raw, wall, cpu = _timed(lambda w=wind: simulate_rigid(w, duration=d,
                                                                  config=config))
        except SimulationDiverged as exc:
            print(f"kitepower {speed:4.0f} m/s: FAILED: {exc}")
            continue
        phase = raw["phase"].to_numpy()
        ro = phase == "reel-out"
        starts = np.flatnonzero(ro[1:] & ~ro[:-1]) + 1
        p = raw["mechanical_power"].to_numpy()
        cyc = [p[a:b].mean() for a, b in zip(starts[:-1], starts[1:], strict=True)]
        el = np.degrees(raw["tether_elevation"].to_numpy()[ro])
        force = raw["tether_force"].to_numpy()
        print(f"kitepower {speed:4.0f} m/s: {d:.0f} s in {cpu:.1f} s cpu; min height "
              f"{raw['position_z'].min():.0f} m; min tension ground/KCU/bridle "
              f"{raw[lines[0]].min():.0f}/{raw[lines[1]].min():.0f}/"
              f"{raw[lines[2:]].min().min():.0f} N; reel-out elevation {el.mean():.0f} deg "
              f"({el.min():.0f}-{el.max():.0f}), tension {force[ro].mean():.0f} N (max "
              f"{force.max():.0f}); line {raw['tether_length'].min():.0f}-"
              f"{raw['tether_length'].max():.0f} m; {len(cyc)} cycles, mean power per cycle "
              f"{min(cyc, default=math.nan):.0f}..{max(cyc, default=math.nan):.0f} W")


if __name__ == "__main__":
    main()
