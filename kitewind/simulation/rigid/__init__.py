"""Rigid-body kite simulator: quaternion kite on point-mass tethers and drums, in two line
topologies: the EK30's three lines to three ground drums, or Kitepower's one tether to a
suspended control unit (KCU) with a bridle to the wing.

See :mod:`.dynamics` (three-line) and :mod:`.kcu` (KCU) for the equations, :mod:`.aero` for
the aerodynamic table, :mod:`.config` for the parameters and their sources and
:mod:`.controller` for the pumping guidance law.
"""

from .aero import AeroTable, default_aero_table
from .config import TOPOLOGIES, RigidKiteConfig
from .controller import KCU_CONTROLLER, ControllerConfig, PumpingController
from .simulator import RigidSimulator, SimulationDiverged, simulate_rigid

__all__ = ["KCU_CONTROLLER", "TOPOLOGIES", "AeroTable", "ControllerConfig",
           "PumpingController", "RigidKiteConfig", "RigidSimulator", "SimulationDiverged",
           "default_aero_table", "simulate_rigid"]
