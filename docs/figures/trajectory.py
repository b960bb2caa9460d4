"""Make docs/figures/trajectory.png: one pumping cycle of the rigid-body simulator.

Like the paper's Fig. 1: the kite's trajectory over one periodic cycle at 7 m/s (5 %
turbulence, wind along +x), the main line (red) and the two control lines (black) at one
instant of the figure-eight, the kite as a blue triangle (drawn 5x enlarged).

Usage: ``python docs/figures/trajectory.py [OUT.png]``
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


def main() -> None:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).with_name("trajectory.png")
    fig = trajectory_figure(*fly())
    fig.savefig(out, dpi=120, bbox_inches="tight")
    print(out)


if __name__ == "__main__":
    main()
