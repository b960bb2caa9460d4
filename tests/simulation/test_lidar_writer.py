"""Simulated WINDCUBE v2 .sta files: structure like the real files, values from the wind."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from kitewind.data_formats.flightlog import Site
from kitewind.simulation.lidar import LIDAR_COLUMNS, lidar_statistics, sta_text, write_sta
from kitewind.simulation.wind import WindField

SHARED = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "windcube"
HEIGHTS = (40.0, 80.0, 120.0, 200.0, 300.0)


@pytest.fixture(scope="module")
def steady_stats():
    wind = WindField(speed=8.0, direction=math.radians(250.0), x_axis_azimuth=math.pi / 2,
                     shear="power", shear_exponent=0.2, turbulence_intensity=0.0)
    return wind, lidar_statistics(wind, duration=1800.0, heights=HEIGHTS,
                                  start="2024-06-01T12:00:00Z", seed=1)


def _parse_like_real(raw: bytes) -> dict:
    """Minimal parser of the layout of the real files in shared/data/windcube."""
    text = raw.decode("latin-1")
    lines = text.split("\n")
    assert lines[-1] == ""  # file ends with a newline
    lines = lines[:-1]
    assert lines[0].startswith("HeaderSize=")
    n = int(lines[0].split("=", 1)[1])
    header = lines[1:n + 1]
    assert header[-1].startswith("*****")
    keys = dict(line.split("=", 1) for line in header if "=" in line)
    alt_key = next(k for k in keys if k.startswith("Altitudes"))
    heights = [float(v) for v in keys[alt_key].split("\t") if v.strip()]
    columns = lines[n + 1].split("\t")
    assert columns[0] == "Timestamp (end of interval)"
    rows = [line.split("\t") for line in lines[n + 2:]]
    for line in lines[n + 2:]:
        assert line.endswith("\t")
    return {"keys": keys, "heights": heights, "columns": columns, "rows": rows}


def test_structure_matches_real_files(steady_stats, tmp_path):
    _, stats = steady_stats
    path = write_sta(sta_text(stats, site=Site(name="sim", latitude=52.0, longitude=4.4)),
                     tmp_path / "sim.sta")
    parsed = _parse_like_real(path.read_bytes())
    assert parsed["heights"] == list(HEIGHTS)
    assert parsed["keys"]["timezone"] == "UTC+0"
    assert "ScanAngle (\u00b0)" in parsed["keys"]
    assert b"\xb0" in path.read_bytes()  # latin-1 degree sign, not UTF-8
    cols = parsed["columns"]
    per_height = len(LIDAR_COLUMNS) + 1  # each block ends with an empty column
    assert len(cols) == 7 + per_height * len(HEIGHTS)
    assert cols[7] == "40m Wind Speed (m/s)" and cols[7 + per_height - 1] == ""
    # three ten-minute rows, END-labelled
    stamps = [r[0] for r in parsed["rows"]]
    assert stamps == ["2024/06/01 12:10", "2024/06/01 12:20", "2024/06/01 12:30"]
    assert all(len(r) == len(cols) for r in parsed["rows"])
    if SHARED.exists():
        real = _parse_like_real((SHARED / "WLS7-164_2016_11_24__00_00_00.sta").read_bytes())
        assert len(real["columns"]) == 7 + per_height * len(real["heights"])
        block = [c.split("m ", 1)[1] for c in real["columns"][7:7 + per_height - 1]]
        assert block == [label for _, label in LIDAR_COLUMNS]
        assert real["columns"][:7] == cols[:7]
        assert set(real["keys"]) >= set(parsed["keys"]) - {"Comments"}


def test_reads_back_with_the_lidar_reader(steady_stats, tmp_path):
    from kitewind.data_formats import read_lidar

    wind, stats = steady_stats
    path = write_sta(sta_text(stats), tmp_path / "WLS7-SIM_2024_06_01__12_00_00.sta")
    prof = read_lidar(path)
    assert prof.labelling == "end"
    assert list(prof.interval_end.strftime("%H:%M")) == ["12:10", "12:20", "12:30"]
    speed = prof.data["wind_speed"]
    mean = wind.mean_velocity(0.0, np.array(HEIGHTS))
    expected = np.hypot(mean[:, 0], mean[:, 1])
    for j, h in enumerate(HEIGHTS):
        # turbulence off: the DBS reconstruction sees the mean wind plus 0.1 m/s noise
        assert speed[h].mean() == pytest.approx(expected[j], abs=0.05)
        direction = np.degrees(prof.data["wind_direction"][h].to_numpy())
        assert np.allclose(direction, 250.0, atol=0.5)
    # the sheared profile is visible
    assert speed[300.0].mean() > speed[40.0].mean() * 1.3


def test_availability_falls_with_height_and_low_rows_are_nan():
    wind = WindField(speed=6.0, turbulence_intensity=0.05)
    stats = lidar_statistics(wind, duration=1200.0, heights=(100.0, 300.0),
                             start="2024-06-01T00:00:00Z", availability=(150.0, 0.4),
                             minimum_availability=0.5, seed=3)
    assert (stats[("availability", 100.0)] == 100.0).all()
    low = stats[("availability", 300.0)]
    assert low.between(30.0, 50.0).all()
    assert stats[("speed", 300.0)].isna().all()
    assert stats[("speed", 100.0)].notna().all()


def test_turbulent_statistics_are_plausible():
    wind = WindField(speed=8.0, turbulence_intensity=0.1, seed=5)
    stats = lidar_statistics(wind, duration=1800.0, heights=(100.0,),
                             start="2024-06-01T00:00:00Z")
    ti = stats[("speed_std", 100.0)] / stats[("speed", 100.0)]
    # the cone average and the four-second scan damp small eddies: TI a bit below 10 %
    assert ti.between(0.04, 0.12).all()
    assert (stats[("speed_min", 100.0)] < stats[("speed", 100.0)]).all()
    assert (stats[("speed", 100.0)] < stats[("speed_max", 100.0)]).all()


def test_needs_ten_minutes():
    from kitewind.exceptions import ConfigurationError

    with pytest.raises(ConfigurationError, match="ten minutes"):
        lidar_statistics(WindField(), duration=300.0, heights=(100.0,), start="2024-01-01")
