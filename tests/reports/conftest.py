"""Fixtures of the report tests: a synthetic lidar profile and a matching estimate."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
from lidar_synthetic import synthetic_estimate, synthetic_profile

from kitewind.data_formats.lidar import LidarProfile


@pytest.fixture
def profile() -> LidarProfile:
    return synthetic_profile()


@pytest.fixture
def estimate(profile: LidarProfile) -> pd.DataFrame:
    return synthetic_estimate(profile)


@pytest.fixture
def estimate_file(tmp_path: Path, estimate: pd.DataFrame) -> Path:
    path = tmp_path / "run.parquet"
    estimate.to_parquet(path)
    summary = {
        "setup": "gps",
        "system": {"name": "ek30"},
        "site": {"name": "Test <site>", "latitude": 52.0, "longitude": 4.4, "elevation": 0.0},
        "source_file": "flight.mcap",
    }
    (tmp_path / "run.json").write_text(json.dumps(summary))
    return path
