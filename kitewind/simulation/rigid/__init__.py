"""Rigid-body kite simulator: quaternion kite, three point-mass tethers, three drums.

See :mod:`.dynamics` for the equations, :mod:`.aero` for the aerodynamic table,
:mod:`.config` for the parameters and their sources and :mod:`.controller` for the pumping
guidance law.
"""

from .aero import AeroTable, default_aero_table
from .config import RigidKiteConfig
from .controller import ControllerConfig, PumpingController
from .simulator import RigidSimulator, SimulationDiverged, simulate_rigid

__all__ = ["AeroTable", "ControllerConfig", "PumpingController", "RigidKiteConfig",
           "RigidSimulator", "SimulationDiverged", "default_aero_table", "simulate_rigid"]
