"""Tests of the synthetic wind field."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kitewind.exceptions import ConfigurationError
from kitewind.simulation.wind import WindChange, WindField, speed_direction, wind_vector

SMALL_GRID = {"grid_shape": (256, 32, 32), "grid_spacing": (10.0, 15.0, 15.0)}


@pytest.mark.parametrize(
    ("direction_deg", "x_axis_deg", "expected"),
    [
        (0.0, 90.0, (0.0, -1.0)),  # FROM north, x east / y north: toward south = -y
        (270.0, 90.0, (1.0, 0.0)),  # FROM west: toward east = +x
        (90.0, 90.0, (-1.0, 0.0)),  # FROM east: toward west
        (0.0, 0.0, (-1.0, 0.0)),  # x north: FROM north blows toward -x
        (180.0, 0.0, (1.0, 0.0)),
        (90.0, 0.0, (0.0, 1.0)),  # x north, y west: FROM east blows toward west = +y
    ],
)
def test_meteorological_direction_convention(direction_deg, x_axis_deg, expected):
    wind = WindField(speed=7.0, direction=math.radians(direction_deg),
                     x_axis_azimuth=math.radians(x_axis_deg), turbulence_intensity=0.0,
                     shear="none")
    w = wind.mean_velocity(0.0, 150.0)[0]
    np.testing.assert_allclose(w, [7.0 * expected[0], 7.0 * expected[1], 0.0], atol=1e-12)
    speed, direction = wind.speed_direction(w)
    assert speed == pytest.approx(7.0)
    assert math.cos(direction - math.radians(direction_deg)) == pytest.approx(1.0)


def test_speed_direction_round_trip():
    rng = np.random.default_rng(3)
    speed = rng.uniform(0.5, 20, 100)
    direction = rng.uniform(0, 2 * math.pi, 100)
    beta = 1.234
    vec = wind_vector(speed, direction, x_axis_azimuth=beta)
    s, d = speed_direction(vec, x_axis_azimuth=beta)
    np.testing.assert_allclose(s, speed)
    np.testing.assert_allclose(np.angle(np.exp(1j * (d - direction))), 0.0, atol=1e-12)
    assert np.all((d >= 0) & (d < 2 * math.pi))


def test_power_and_log_shear_and_veer():
    heights = np.array([10.0, 50.0, 100.0, 200.0, 400.0])
    power = WindField(speed=8.0, reference_height=100.0, shear_exponent=0.2,
                      turbulence_intensity=0.0, veer=math.radians(0.1))
    speed, direction = power.speed_direction(power.mean_velocity(0.0, heights))
    np.testing.assert_allclose(speed, 8.0 * (heights / 100.0) ** 0.2)
    expected_dir = np.mod(math.radians(0.1) * (heights - 100.0), 2 * math.pi)
    np.testing.assert_allclose(np.angle(np.exp(1j * (direction - expected_dir))), 0, atol=1e-12)
    log = WindField(speed=8.0, reference_height=100.0, shear="log", roughness_length=0.1,
                    turbulence_intensity=0.0)
    speed, _ = log.speed_direction(log.mean_velocity(0.0, heights))
    np.testing.assert_allclose(speed, 8.0 * np.log(heights / 0.1) / math.log(1000.0))
    # clamped below minimum_height, never NaN at or below ground
    speed0, _ = power.speed_direction(power.mean_velocity(0.0, np.array([0.0, -5.0])))
    assert np.all(np.isfinite(speed0)) and np.all(speed0 > 0)


def test_step_and_ramp_schedule():
    wind = WindField(speed=7.0, direction=math.radians(350.0), turbulence_intensity=0.0,
                     changes=(WindChange(time=300.0, speed=10.0, direction=math.radians(10.0)),
                              WindChange(time=600.0, speed=6.0, ramp=10.0)))
    s, d = wind.reference(np.array([0.0, 299.99, 300.0, 400.0, 600.0, 605.0, 610.0, 700.0]))
    np.testing.assert_allclose(s, [7, 7, 10, 10, 10, 8, 6, 6])
    deg = np.degrees(d)
    np.testing.assert_allclose(deg[:2], 350.0)
    np.testing.assert_allclose(deg[2:], 10.0, atol=1e-9)


def test_ramp_takes_short_way_round():
    wind = WindField(speed=7.0, direction=math.radians(350.0), turbulence_intensity=0.0,
                     changes=(WindChange(time=10.0, direction=math.radians(10.0), ramp=4.0),))
    _, d = wind.reference(12.0)
    assert math.degrees(float(d)) == pytest.approx(0.0, abs=1e-9) or math.degrees(
        float(d)) == pytest.approx(360.0, abs=1e-9)


def test_seed_reproducibility():
    a = WindField(speed=9.0, seed=5, **SMALL_GRID)
    b = WindField(speed=9.0, seed=5, **SMALL_GRID)
    c = WindField(speed=9.0, seed=6, **SMALL_GRID)
    pos = np.random.default_rng(0).uniform(0, 300, (50, 3))
    np.testing.assert_array_equal(a.velocity(12.3, pos), b.velocity(12.3, pos))
    assert not np.allclose(a.velocity(12.3, pos), c.velocity(12.3, pos))


def test_turbulence_intensity_matches_request():
    # uniform mean wind: the fluctuation at random points has the requested deviations;
    # the realised deviations of the default box vary by about 1.5 % between seeds
    intensity = 0.08
    wind = WindField(speed=10.0, shear="none", turbulence_intensity=intensity, seed=11)
    pos = np.random.default_rng(1).uniform([0, -300, 0], [20000, 300, 470], (200000, 3))
    fluct = wind.velocity(0.0, pos) - wind.mean_velocity(0.0, pos[:, 2])
    # direction 0, x_axis 0: along-wind is -x, lateral (left of the flow) is -y
    std = fluct.std(axis=0) / (10.0 * intensity)
    np.testing.assert_allclose(std, [1.0, 0.8, 0.5], rtol=0.06)
    assert np.abs(fluct.mean(axis=0)).max() < 0.1 * 10 * intensity


def test_point_time_series_intensity():
    # a fixed point sees the frozen field advected past it: the requested intensity within
    # sampling error. 18 km of field pass in 30 min; with an integral scale of ~75 m the
    # relative standard error of a standard deviation is about sqrt(75 / 18000) = 6.5 %, so
    # +-20 % is a 3-sigma bound.
    wind = WindField(speed=10.0, shear="none", turbulence_intensity=0.05, seed=2)
    t = np.arange(0.0, 1800.0, 0.1)
    w = wind.velocity(t, np.tile([0.0, 0.0, 105.0], (t.size, 1)))
    ti = w[:, 0].std() / 10.0
    assert 0.04 < ti < 0.06


def test_spectrum_inertial_range_slope():
    # shell-averaged 3-D spectral density ~ k^(-11/3) in the inertial range (E ~ k^(-5/3))
    wind = WindField(speed=10.0, length_scale=100.0, grid_shape=(256, 64, 64),
                     grid_spacing=(5.0, 5.0, 5.0), seed=4)
    box = wind.turbulence_box.astype(float)
    power = sum(np.abs(np.fft.fftn(box[i])) ** 2 for i in range(3))
    k = [2 * np.pi * np.fft.fftfreq(n, 5.0) for n in box.shape[1:]]
    kk = np.sqrt(k[0][:, None, None] ** 2 + k[1][None, :, None] ** 2 + k[2][None, None, :] ** 2)
    edges = np.geomspace(0.05, 0.25, 9)  # kL from 5 to 25, below the grid Nyquist of 0.63
    centres, density = [], []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = (kk >= lo) & (kk < hi)
        centres.append(np.sqrt(lo * hi))
        density.append(power[sel].mean())
    slope = np.polyfit(np.log(centres), np.log(density), 1)[0]
    assert slope == pytest.approx(-11.0 / 3.0, abs=0.25)


def test_frozen_turbulence_is_advected_with_the_mean_wind():
    wind = WindField(speed=8.0, direction=0.7, x_axis_azimuth=0.3, shear="none", seed=1,
                     **SMALL_GRID)
    p = np.array([[30.0, -40.0, 120.0]])
    shift = wind.mean_velocity(0.0, 120.0)[0] * 17.0
    np.testing.assert_allclose(wind.velocity(0.0, p), wind.velocity(17.0, p + shift), atol=1e-9)


def test_vectorised_equals_single_and_time_array():
    wind = WindField(speed=8.0, seed=1, **SMALL_GRID)
    pos = np.random.default_rng(2).uniform(0, 200, (20, 3))
    times = np.linspace(0, 30, 20)
    many = wind.velocity(times, pos)
    one = np.array([wind.velocity(t, p) for t, p in zip(times, pos, strict=True)])
    np.testing.assert_allclose(many, one)
    assert many.shape == (20, 3)


def test_bad_configuration_raises():
    with pytest.raises(ConfigurationError):
        WindField(speed=-1.0)
    with pytest.raises(ConfigurationError):
        WindField(shear="cubic")
    with pytest.raises(ConfigurationError):
        WindField(changes=(WindChange(time=5.0, ramp=-1.0),))
