"""Shared fixtures: the path to ../shared data, and small simulated flights."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = (REPO / ".." / "shared").resolve()
KITEPOWER = SHARED / "data" / "kitepower-2019-10-08"


@pytest.fixture(scope="session")
def kitepower_folder() -> Path:
    """The real 2019 Kitepower flight (skips when ../shared is absent)."""
    if not KITEPOWER.is_dir():
        pytest.skip("../shared/data/kitepower-2019-10-08 is not available")
    return KITEPOWER


@pytest.fixture(scope="session")
def windcube_dir() -> Path:
    """The real WINDCUBE files of ../shared/data/windcube (skips when absent)."""
    path = SHARED / "data" / "windcube"
    if not path.is_dir():
        pytest.skip("shared WINDCUBE data not available")
    return path


@pytest.fixture(scope="session")
def pointmass_flight():
    """Eight simulated minutes of a pumping flight, point-mass fidelity, 7 m/s, 5 % TI."""
    from kitewind.simulation.api import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate("steady", fidelity="point", duration=480.0, seed=3)
