"""Benchmark of the point-mass model kernels, the wind field and the point-mass simulator.

Run: ``python benchmarks/bench_model.py [minutes]`` (default 30 simulated minutes).
Prints the cost of one ``fx`` and one ``hx`` call from compiled code (as the filter calls
them, 29 sigma points per step), of a vectorised wind evaluation, and the simulator's speed
relative to real time. Results go in docs/performance.md ("Model and point-mass simulator").
"""

from __future__ import annotations

import math
import sys
import time

import numba
import numpy as np

from kitewind.data_formats.flightlog import Site
from kitewind.data_formats.systems import load_system
from kitewind.model import (
    NX,
    NZ,
    fx,
    fx_hx_into,
    fx_into,
    hx,
    hx_into,
    input_vector,
    pack_parameters,
    state_vector,
)
from kitewind.simulation.pointmass import simulate_pointmass
from kitewind.simulation.wind import WindField


@numba.njit(cache=True)
def _loop_fx(q, u, p, n):
    out = np.empty(NX)
    acc = 0.0
    for k in range(n):
        q[0] += 1e-9 * k  # defeat hoisting
        fx_into(q, u, p, 0.01, out)
        acc += out[6]
    return acc


@numba.njit(cache=True)
def _loop_hx(q, u, p, n):
    out = np.empty(NZ)
    acc = 0.0
    for k in range(n):
        q[0] += 1e-9 * k
        hx_into(q, u, p, out)
        acc += out[3]
    return acc


@numba.njit(cache=True)
def _loop_fused(q, u, p, n):
    out = np.empty(NX)
    z = np.empty(NZ)
    acc = 0.0
    for k in range(n):
        q[0] += 1e-9 * k
        fx_hx_into(q, u, p, 0.01, out, z)
        acc += z[3]
    return acc


@numba.njit(cache=True)
def _loop_alloc(q, u, p, n):
    acc = 0.0
    for k in range(n):
        q[0] += 1e-9 * k
        acc += fx(q, u, p, 0.01)[6] + hx(q, u, p)[3]
    return acc


def _best(loop, q, u, p, n, repeat=5):
    loop(q.copy(), u, p, 10)
    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        loop(q.copy(), u, p, n)
        best = min(best, time.perf_counter() - t)
    return best / n


def main(minutes: float = 30.0) -> None:
    p = pack_parameters(load_system("ek30"))
    q = state_vector([120.0, 40.0, 160.0], [-5.0, 28.0, 6.0], [8.0, 1.0], c_L=0.8, c_D=0.15,
                     c_u=0.3)
    u = input_vector(steering=0.1, length=205.0, reelout_speed=2.0)
    n = 500_000
    for name, loop in (("fx_into", _loop_fx), ("hx_into", _loop_hx),
                       ("fx_hx_into (fused)", _loop_fused),
                       ("fx + hx (allocating)", _loop_alloc)):
        print(f"{name}: {_best(loop, q, u, p, n) * 1e9:.0f} ns per call "
              f"(compiled loop, best of 5 x {n})")

    wind = WindField(speed=8.0, x_axis_azimuth=math.pi / 2)
    t = time.perf_counter()
    _ = wind.turbulence_box
    print(f"turbulence box {wind.grid_shape}: {time.perf_counter() - t:.2f} s to build")
    pos = np.random.default_rng(0).uniform(0, 300, (1_000_000, 3))
    wind.velocity(0.0, pos[:10])
    t = time.perf_counter()
    wind.velocity(1.0, pos)
    print(f"WindField.velocity: {(time.perf_counter() - t) / len(pos) * 1e9:.0f} ns per point")

    site = Site(x_axis_azimuth=math.pi / 2)
    simulate_pointmass(duration=10.0, wind=wind, system=load_system("ek30"), site=site)
    duration = minutes * 60.0
    t = time.perf_counter()
    out = simulate_pointmass(duration=duration, wind=wind, system=load_system("ek30"), site=site)
    total = time.perf_counter() - t
    kernel = out.log.metadata["simulation"]["wall_time_s"]
    spin = out.log.metadata["simulation"]["spin_up"]
    print(f"simulate_pointmass {minutes:g} min at 100 Hz (RK4, 3-D turbulence): "
          f"compiled loop {kernel:.2f} s = {(duration + spin) / kernel:.0f}x real time; "
          f"with raw table, sensors and truth {total:.2f} s = {duration / total:.0f}x")


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 30.0)
