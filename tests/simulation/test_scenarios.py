"""Scenarios: built-ins (the paper's step), YAML files, overrides and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kitewind.exceptions import ConfigurationError
from kitewind.simulation.scenarios import BUILTIN_SCENARIOS, load_scenario


def test_builtins_exist_and_build_wind_fields():
    assert set(BUILTIN_SCENARIOS) == {"steady", "step", "shear", "day"}
    for name in BUILTIN_SCENARIOS:
        sc = load_scenario(name)
        wind = sc.wind_field(seed=1)
        assert wind.x_axis_azimuth == sc.site.x_axis_azimuth
        assert wind.turbulence_intensity > 0
    assert load_scenario("day").duration >= 3 * 3600


def test_step_is_the_papers():
    wind = load_scenario("step").wind_field()
    speed, direction = wind.reference(np.array([299.0, 301.0]))
    assert speed[0] == pytest.approx(7.0) and speed[1] == pytest.approx(10.0)
    turn = (math.degrees(direction[1] - direction[0]) + 180) % 360 - 180
    assert turn == pytest.approx(20.0)


def test_wind_blows_along_plus_x_in_the_default_frame():
    wind = load_scenario("steady").wind_field()
    w = wind.mean_velocity(0.0, 100.0)[0]
    assert w[0] > 6.9 and abs(w[1]) < 1e-9


def test_overrides():
    sc = load_scenario("step").with_overrides(wind_speed=14.0,
                                              wind_direction=math.radians(180.0),
                                              turbulence=0.1, shear_exponent=0.25,
                                              site_heading=0.0)
    wind = sc.wind_field()
    speed, direction = wind.reference(np.array([0.0, 400.0]))
    assert speed[0] == pytest.approx(14.0) and speed[1] == pytest.approx(20.0)
    assert math.degrees(direction[0]) == pytest.approx(180.0)
    assert math.degrees(direction[1]) == pytest.approx(200.0)
    assert wind.turbulence_intensity == 0.1 and wind.shear_exponent == 0.25
    assert wind.x_axis_azimuth == 0.0
    with pytest.raises(ConfigurationError):
        load_scenario("steady").with_overrides(turbulence=1.5)


def test_yaml_file(tmp_path):
    path = tmp_path / "flight.yaml"
    path.write_text("""
name: my-flight
duration: 1200
start: "2024-06-01T12:00:00Z"
site: {name: test, latitude: 50.0, longitude: 8.0, x_axis_azimuth_deg: 0,
       anemometer_height: 6}
wind: {speed: 9, direction_deg: 200, shear: log, roughness_length: 0.1,
       turbulence_intensity: 0.03,
       changes: [{time: 600, speed: 11, direction_deg: 210, ramp: 60}]}
lidar: {heights: [50, 100, 150]}
controller: {length_max: 300}
sensors: {dropout: {gps: 0.01}}
""", encoding="utf-8")
    sc = load_scenario(path)
    assert sc.name == "my-flight" and sc.duration == 1200
    assert sc.site.anemometer_height == 6 and sc.site.x_axis_azimuth == 0.0
    assert sc.lidar_heights == (50.0, 100.0, 150.0)
    assert sc.controller == {"length_max": 300}
    wind = sc.wind_field()
    assert wind.shear == "log" and wind.roughness_length == 0.1
    speed, direction = wind.reference(np.array([0.0, 700.0]))
    assert speed.tolist() == pytest.approx([9.0, 11.0])
    assert np.degrees(direction).tolist() == pytest.approx([200.0, 210.0])


@pytest.mark.parametrize("text, message", [
    ("name: x\nwindd: {}\n", "unknown key"),
    ("wind: {speed: fast}\n", "expected a number"),
    ("wind: {shear: cubic}\n", "shear"),
    ("wind: {changes: [{speed: 3}]}\n", "time"),
    ("duration: -5\n", "duration"),
    ("- a\n- b\n", "mapping"),
])
def test_bad_yaml(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigurationError, match=message):
        load_scenario(path)


def test_unknown_name():
    with pytest.raises(ConfigurationError, match="built-in scenarios"):
        load_scenario("hurricane")
