"""Readers and writers of flight logs and lidar files, and the common timeline."""

from .flightlog import FlightLog, Site
from .systems import System, list_presets, load_system

__all__ = ["FlightLog", "Site", "System", "list_presets", "load_system"]
