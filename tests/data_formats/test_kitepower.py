"""Kitepower / TU Delft CSV: unit and frame conversions, repeated stamps, the real 2019 flight."""

from __future__ import annotations

import math
import shutil
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from kw_logs import TEST_DATA, kitepower_folder

from kitewind.data_formats import build_timeline, read_kitepower, read_log
from kitewind.data_formats.kitepower import STANDARD_GRAVITY
from kitewind.exceptions import FormatError, KitewindWarning, MissingColumnError, UnitWarning

PROBLEM = TEST_DATA / "logs" / "kitepower_repeated_stamps.csv"


def _read(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", KitewindWarning)
        return read_kitepower(path)


def test_repeated_stamps_are_spread_not_dropped():
    with pytest.warns(KitewindWarning, match="repeat the previous time stamp"):
        log = read_kitepower(PROBLEM)
    tether = log["tether"]
    assert len(tether) == 8
    seconds = (tether.index - tether.index[0]).total_seconds().to_numpy()
    # 0.0 0.0 0.2 0.3 0.3 0.3 0.6 0.7 -> run of two spread to 0.2, run of three to 0.6
    assert np.allclose(seconds, [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
    assert np.allclose(tether["tether_force"], (300.0 + np.arange(8)) * STANDARD_GRAVITY)


def test_conversions_to_si_and_enu():
    log = _read(PROBLEM)
    assert log.site.x_axis_azimuth == pytest.approx(math.pi / 2)
    assert log.system.name == "kitepower-v3"
    gps = log["gps"]
    # NED velocity (vx north 1.0 + i, vy east 2.0, vz down -3.0) -> ENU
    assert np.allclose(gps["gps_velocity_x"], 2.0)
    assert np.allclose(gps["gps_velocity_y"], 1.0 + np.arange(8))
    assert np.allclose(gps["gps_velocity_z"], 3.0)
    assert np.allclose(gps["gps_position_x"], 100.0 + np.arange(8))
    acc = log["kite_acceleration"]  # NED (0.5, -0.25, 1.0) -> ENU (-0.25, 0.5, -1.0)
    assert np.allclose(acc[["acceleration_x", "acceleration_y", "acceleration_z"]].to_numpy(),
                       [-0.25, 0.5, -1.0])
    tether = log["tether"]
    assert np.allclose(tether["tether_azimuth"],
                       np.arctan2(gps["gps_position_y"], gps["gps_position_x"]))
    assert np.allclose(np.sin(tether["tether_elevation"]) * tether["tether_length"],
                       gps["gps_position_z"])
    assert np.allclose(tether["tether_reelout_speed"], 1.5)
    wind = log["anemometer"]
    assert np.allclose(wind["ground_wind_direction"], np.radians(270.0 - np.arange(8)))
    assert np.allclose(log["reference"]["reference_wind_direction"], 4.71)  # already rad
    steering = log["steering"]
    assert np.allclose(steering["steering_input"], 0.25)  # log -25 % = 25 % to the right
    assert np.allclose(steering["depower_input"], 0.20)
    phases = log["flight_phase"]
    assert phases["flight_phase"].isna().iloc[0] and phases["flight_phase"].iloc[1] == "pp-ro"
    assert phases["phase"].dtype.kind == "i" and (phases["cycle"] == 1).all()
    assert "kite GPS" in log.metadata["derived"]["tether_length"]
    # not the 2019 date: site from the log's own ground GPS
    assert log.site.latitude == pytest.approx(52.17)


def test_specific_force_is_detected_and_gravity_removed(tmp_path):
    lines = PROBLEM.read_text().splitlines()
    names = lines[0].split(",")
    k = names.index("kite_1_az")
    rows = []
    for ln in lines[1:]:
        cells = ln.split(",")
        cells[k] = str(-9.81 + 0.2)  # NED specific force of a kite at rest: about -g
        rows.append(",".join(cells))
    path = tmp_path / "sf.csv"
    path.write_text("\n".join([lines[0], *rows]) + "\n")
    with pytest.warns(UnitWarning, match="specific force"):
        log = read_kitepower(path)
    assert np.allclose(log["kite_acceleration"]["acceleration_z"], 9.61 - STANDARD_GRAVITY)


def test_missing_required_column_is_named(tmp_path):
    text = PROBLEM.read_text().replace("ground_tether_force", "ground_tether_farce")
    path = tmp_path / "m.csv"
    path.write_text(text)
    with pytest.raises(MissingColumnError, match="ground_tether_force"):
        read_log(path, format="kitepower-csv")


def test_empty_file_and_empty_folder(tmp_path):
    (tmp_path / "e.csv").write_text("")
    with pytest.raises(FormatError, match="empty"):
        read_kitepower(tmp_path / "e.csv")
    folder = tmp_path / "none"
    folder.mkdir()
    with pytest.raises(FormatError, match="no Kitepower cycle CSV"):
        read_kitepower(folder)


def test_folder_of_cycles_shares_boundary_rows(tmp_path):
    lines = PROBLEM.read_text().splitlines()
    (tmp_path / "x_0001.csv").write_text("\n".join(lines[:6]) + "\n")
    (tmp_path / "x_0002.csv").write_text("\n".join([lines[0], *lines[5:]]) + "\n")
    (tmp_path / "summary.csv").write_text("seconds_since_epoch,date\n1,2\n")
    log = _read(tmp_path)
    assert log.metadata["cycles"] == 2 and log.metadata["cycle_boundary_rows"] == 1
    assert len(log["tether"]) == 8  # the repeated boundary sample is kept once
    assert list(log["flight_phase"]["cycle"]) == [1, 1, 1, 1, 2, 2, 2, 2]


@pytest.fixture(scope="module")
def flight():
    return _read(kitepower_folder())


def test_real_flight_summary(flight):
    assert flight.metadata["cycles"] == 87
    assert flight.duration / 3600 == pytest.approx(3.17, abs=0.02)
    assert len(flight["tether"]) == 114067 - 86
    period = np.median(np.diff(flight["tether"].index.asi8)) / 1e9
    assert period == pytest.approx(0.1)
    assert flight.site.latitude == 52.1691 and flight.site.elevation == -5.0


def test_real_flight_physics(flight):
    force = flight["tether"]["tether_force"]
    # flight summary: tether_force_kg_max 673.9
    assert force.max() == pytest.approx(673.9 * STANDARD_GRAVITY, rel=1e-3)
    acc = flight["kite_acceleration"]
    assert abs(acc["acceleration_z"].mean()) < 0.5  # kinematic, not specific force
    direction = flight["anemometer"]["ground_wind_direction"]
    mean = math.degrees(math.atan2(np.sin(direction).mean(), np.cos(direction).mean())) % 360
    assert 240 < mean < 270  # westerly to west-south-westerly (README, summary 260.8 deg)
    gps, tether = flight["gps"], flight["tether"]
    z = np.sin(tether["tether_elevation"]) * tether["tether_length"]
    assert np.nanmax(np.abs(z - gps["gps_position_z"])) < 1.0
    # the kite flies downwind of the station: wind from ~255 deg -> kite towards ~75 deg
    azimuth_from_north = (90 - np.degrees(tether["tether_azimuth"])) % 360
    assert 45 < np.median(azimuth_from_north) < 110
    # steering_input is positive to the right: steering right turns the GPS velocity heading
    # clockwise (seen from above) during the figure-eights (0.93 on this flight)
    v = flight["gps"]
    heading = np.unwrap(np.arctan2(v["gps_velocity_x"], v["gps_velocity_y"]))  # from north
    rate = np.gradient(heading, 0.1)
    ro = (flight["flight_phase"]["flight_phase"] == "pp-ro").to_numpy()
    steer = flight["steering"]["steering_input"].to_numpy()
    assert np.corrcoef(steer[ro], rate[ro])[0, 1] > 0.8
    timeline = build_timeline(flight)
    assert timeline.rate == pytest.approx(10.0)
    assert timeline.mask("tether_force").mean() > 0.999


def test_real_folder_through_read_log(tmp_path):
    folder = kitepower_folder()
    sub = tmp_path / "two"
    sub.mkdir()
    for name in ("20191008_0001.csv", "20191008_0002.csv"):
        shutil.copy(folder / name, sub / name)
    log = read_log(sub)
    assert log.format == "kitepower-csv" and log.metadata["cycles"] == 2


_HEADER = PROBLEM.read_text().splitlines()[0]


@pytest.mark.filterwarnings("ignore::kitewind.exceptions.KitewindWarning")
@settings(max_examples=150, deadline=None)
@given(body=st.lists(st.lists(st.sampled_from(["", "1", "-2.5", "nan", "1e999", "x", "pp-ro",
                                               "1600000000.1", '"a,b"', " "]),
                              min_size=0, max_size=40), max_size=6),
       raw=st.binary(max_size=200))
def test_fuzz_kitepower_reader(body, raw):
    from kitewind.data_formats.kitepower import _parse_kitepower, _to_log
    from kitewind.exceptions import KitewindError

    texts = [(_HEADER + "\n" + "\n".join(",".join(r) for r in body)).encode(), raw,
             _HEADER.encode() + b"\n" + raw]
    for data in texts:
        try:
            table = _parse_kitepower(data, source="fuzz")
            table["cycle"] = 1
            _to_log(table, source="fuzz", files=1, boundary=0, system=None)
        except KitewindError:
            pass
