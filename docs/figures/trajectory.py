"""Make docs/figures/trajectory.png: one pumping cycle of the rigid-body simulator.

Like the paper's Fig. 1: the kite's trajectory over one periodic cycle at 7 m/s (5 %
turbulence, wind along +x), the main line (red) and the two control lines (black) at one
instant of the figure-eight, the kite as a blue triangle (drawn 5x enlarged).

With ``--kitepower`` it makes ``docs/figures/trajectory_kitepower.png`` instead: one cycle of
the Kitepower topology at 8 m/s (one tether to a suspended KCU, a three-line bridle to the
wing), with a true-scale close-up of the wing, the bridle and the KCU.

Usage: ``python docs/figures/trajectory.py [--kitepower] [OUT.png]``
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402


def fly(wind_speed: float = 7.0, duration: float = 480.0, seed: int = 2):
    """Positions, phases, and line snapshots of a rigid-body flight."""
    from kitewind.simulation.rigid import RigidSimulator
    from kitewind.simulation.wind import WindField

    wind = WindField(speed=wind_speed, direction=math.radians(270.0),
                     x_axis_azimuth=math.pi / 2, turbulence_intensity=0.05, seed=seed)
    sim = RigidSimulator(wind)
    steps = int(duration * sim.output_rate)
    pos = np.empty((steps, 3))
    phase = []
    snaps = {}
    for k in range(steps):
        sim.step()
        pos[k] = sim.y[0:3]
        phase.append(sim.controller.out.phase)
        if k % 50 == 0:
            snaps[k] = (sim.line_positions(), sim.y[0:3].copy(), sim.rotation())
    return pos, np.array(phase), snaps


def trajectory_figure(pos: np.ndarray, phase: np.ndarray, snaps: dict) -> Figure:
    """3-D figure of one cycle (between the first two reel-out starts) and the lines."""
    ro = phase == "reel-out"
    starts = np.flatnonzero(ro[1:] & ~ro[:-1]) + 1
    a, b = int(starts[0]), int(starts[1])
    # an instant in the middle of the figure-eight part of that cycle
    ro_idx = np.flatnonzero(ro[a:b]) + a
    mid = ro_idx[len(ro_idx) // 3: 2 * len(ro_idx) // 3]
    k = min(snaps, key=lambda s: abs(s - mid[np.argmax(pos[mid, 2])]))
    lines, kite, R = snaps[k]
    fig = plt.figure(figsize=(9, 6.5))
    ax = fig.add_subplot(111, projection="3d")
    p = pos[a:b]
    ax.plot(p[:, 0], p[:, 1], p[:, 2], color="tab:blue", lw=1.0, label="trajectory (one cycle)")
    ax.plot(lines[0, :, 0], lines[0, :, 1], lines[0, :, 2], color="red", lw=1.5,
            marker=".", ms=3, label="main line")
    for j in (1, 2):
        ax.plot(lines[j, :, 0], lines[j, :, 1], lines[j, :, 2], color="black", lw=0.8,
                label="control lines" if j == 1 else None)
    tri = np.array([[1.5, 0.0, 0.0], [-1.0, -3.0, 1.5], [-1.0, 3.0, 1.5], [1.5, 0.0, 0.0]])
    tri = kite + 5.0 * (R @ tri.T).T
    ax.plot(tri[:, 0], tri[:, 1], tri[:, 2], color="tab:blue", lw=2)
    ax.add_collection3d(_poly(tri[:3]))
    ax.set_xlabel("x (downwind) [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ymax = 1.15 * np.abs(p[:, 1]).max()
    ax.set_xlim(0, p[:, 0].max() * 1.05)
    ax.set_ylim(-ymax, ymax)
    ax.set_zlim(0, p[:, 2].max() * 1.05)
    ax.set_box_aspect((p[:, 0].max(), 2 * ymax, p[:, 2].max()))
    ax.view_init(elev=15, azim=-62)
    from matplotlib.ticker import MaxNLocator

    ax.yaxis.set_major_locator(MaxNLocator(4))
    ax.legend(loc="upper left")
    dur = (b - a) / 100.0
    ax.set_title(f"Rigid-body simulator: one pumping cycle ({dur:.0f} s) at 7 m/s, 5 % "
                 "turbulence;\nfigure-eights on reel-out, windward backtracking on reel-in "
                 "(kite drawn 5x)", fontsize=10)
    return fig


def _poly(vertices: np.ndarray):
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    return Poly3DCollection([vertices], facecolor="tab:blue", alpha=0.6)


def fly_kitepower(wind_speed: float = 8.0, duration: float = 300.0, seed: int = 2):
    """Positions, phases and snapshots (main line, bridle, attitude) of a KCU-topology flight."""
    from kitewind.data_formats.systems import load_system
    from kitewind.simulation.rigid import RigidKiteConfig, RigidSimulator
    from kitewind.simulation.wind import WindField

    wind = WindField(speed=wind_speed, direction=math.radians(270.0),
                     x_axis_azimuth=math.pi / 2, turbulence_intensity=0.05, seed=seed)
    sim = RigidSimulator(wind, config=RigidKiteConfig.for_system(load_system("kitepower-v3")),
                         output_rate=20.0)
    steps = int(duration * sim.output_rate)
    pos = np.empty((steps, 3))
    kcu = np.empty((steps, 3))
    phase = []
    snaps = {}
    for k in range(steps):
        sim.step()
        pos[k] = sim.y[0:3]
        kcu[k] = sim.kcu_position()
        phase.append(sim.controller.out.phase)
        if k % 10 == 0:
            snaps[k] = (sim.line_positions()[0], sim.bridle_positions(), sim.y[0:3].copy(),
                        sim.rotation())
    return pos, kcu, np.array(phase), snaps, sim.config


def kitepower_figure(pos, kcu, phase, snaps, config) -> Figure:
    """One cycle of the KCU topology: 3-D path and line, the path seen from the ground
    station, and front and side views of the wing, bridle and KCU at one instant (true
    scale, body axes)."""
    ro = phase == "reel-out"
    starts = np.flatnonzero(ro[1:] & ~ro[:-1]) + 1
    a, b = int(starts[0]), int(starts[1])
    ro_idx = np.flatnonzero(ro[a:b]) + a
    mid = ro_idx[len(ro_idx) // 3: 2 * len(ro_idx) // 3]
    k = min(snaps, key=lambda s: abs(s - mid[np.argmax(pos[mid, 2])]))
    line, bridle, wing, R = snaps[k]
    fig = plt.figure(figsize=(13, 10))
    ax = fig.add_subplot(221, projection="3d")
    p = pos[a:b]
    q = kcu[a:b]
    ax.plot(p[:, 0], p[:, 1], p[:, 2], color="tab:blue", lw=1.0, label="wing (one cycle)")
    ax.plot(q[:, 0], q[:, 1], q[:, 2], color="tab:orange", lw=0.6, alpha=0.8,
            label="KCU (one cycle)")
    ax.plot(line[:, 0], line[:, 1], line[:, 2], color="red", lw=1.5, marker=".", ms=3,
            label="main tether (nodes) to the KCU")
    ax.set_xlabel("x (downwind) [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ymax = 1.15 * np.abs(p[:, 1]).max()
    ax.set_xlim(0, p[:, 0].max() * 1.05)
    ax.set_ylim(-ymax, ymax)
    ax.set_zlim(0, p[:, 2].max() * 1.05)
    ax.set_box_aspect((p[:, 0].max(), 2 * ymax, p[:, 2].max()))
    ax.view_init(elev=15, azim=-62)
    ax.legend(loc="upper left", fontsize=8)
    dur = (b - a) / 20.0
    ax.set_title(f"Kitepower topology: one pumping cycle ({dur:.0f} s) at 8 m/s", fontsize=10)
    # the wind window seen from the ground station
    ax1 = fig.add_subplot(222)
    r = np.linalg.norm(p, axis=1)
    az = np.degrees(np.arctan2(p[:, 1], p[:, 0]))
    el = np.degrees(np.arcsin(p[:, 2] / r))
    ph = phase[a:b]
    for name, colour in (("reel-out", "tab:blue"), ("transition", "tab:gray"),
                         ("reel-in", "tab:red")):
        m = np.where(ph == name, 1.0, np.nan)
        ax1.plot(az * m, el * m, color=colour, lw=1.0, label=name)
    ax1.set_xlabel("azimuth [deg]")
    ax1.set_ylabel("elevation [deg]")
    ax1.set_aspect("equal")
    ax1.grid(alpha=0.3)
    ax1.legend(fontsize=8)
    ax1.set_title("wing as seen from the ground station: up-loop figure-eights on reel-out,"
                  "\ndepowered reel-in toward the zenith", fontsize=10)
    # front and side views in body axes (x forward, y right, z down), true scale
    body = lambda pts: (R.T @ (np.atleast_2d(pts) - wing).T).T  # noqa: E731
    s, c = config.span, config.chord
    half = 0.5 * s
    outline = np.array([[0.9, 0.0, 0.0], [0.6, -0.6 * half, 0.6], [-0.3, -half, 1.6],
                        [-1.3, -half, 1.6], [-1.6, 0.0, 0.0], [-1.3, half, 1.6],
                        [-0.3, half, 1.6], [0.6, 0.6 * half, 0.6], [0.9, 0.0, 0.0]])
    outline[:, 0] *= c / 2.5
    kb = body(line[-1])[0]
    top = body(line[-3:])
    for index, (i, label) in enumerate(((1, "y (right) [m]"), (0, "x (forward) [m]"))):
        axb = fig.add_subplot(2, 2, 3 + index)
        axb.fill(outline[:, i], -outline[:, 2], color="tab:blue", alpha=0.5, label="wing")
        for j, (colour, name) in enumerate((("tab:green", "front (power) line"),
                                            ("black", "steering lines"), ("black", None))):
            seg = body(bridle[j])
            axb.plot(seg[:, i], -seg[:, 2], color=colour, lw=1.2, label=name)
        axb.plot(top[:, i], -top[:, 2], color="red", lw=1.5, marker=".",
                 label="main tether (top segments)")
        axb.scatter(kb[i], -kb[2], color="black", s=50, zorder=5,
                    label=f"KCU ({config.system.kcu_mass:g} kg)")
        axb.set_ylim(-kb[2] - 14.0, 3.0)
        axb.set_aspect("equal", adjustable="datalim")
        axb.set_xlabel(label)
        axb.set_ylabel("up (-z, body) [m]")
        axb.grid(alpha=0.3)
        axb.legend(fontsize=8, loc="lower left")
        view = "front" if i == 1 else "side"
        axb.set_title(f"{view} view at one instant (true scale, body axes): the KCU hangs "
                      f"{np.linalg.norm(kb):.1f} m below the wing", fontsize=10)
    fig.tight_layout()
    return fig


def main() -> None:
    args = [a for a in sys.argv[1:] if a != "--kitepower"]
    kitepower = "--kitepower" in sys.argv[1:]
    name = "trajectory_kitepower.png" if kitepower else "trajectory.png"
    out = Path(args[0]) if args else Path(__file__).with_name(name)
    fig = kitepower_figure(*fly_kitepower()) if kitepower else trajectory_figure(*fly())
    fig.savefig(out, dpi=120, bbox_inches="tight")
    print(out)


if __name__ == "__main__":
    main()
