"""Set-ups shared by the rigid-body simulator's tests (both topologies)."""

from __future__ import annotations

from kitewind.simulation.rigid import RigidSimulator
from kitewind.simulation.rigid import dynamics as d


def hold_at_tension(sim: RigidSimulator, tension: float) -> None:
    """Kite fixed, its aerodynamics off, the main drum at a constant tension, the control
    drums held (a one-line topology has none)."""
    P = sim.P
    P[d.P_FIXKITE] = 1.0
    P[d.P_AERO] = 0.0
    P[d.P_MODE] = 0
    P[d.P_TMIN] = tension
    P[d.P_TMAX] = tension
    P[d.P_CMODE] = 2
