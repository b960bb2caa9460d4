"""The estimate's fit to each sensor (summary ``sensor_fit``, kitewind.estimation.diagnostics)."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

from kitewind.estimation import estimate
from kitewind.estimation.diagnostics import _blocks
from kitewind.exceptions import KitewindWarning

RATE = 20.0  # as the estimator tests: quick; the fit is the same at the log's 100 Hz


def _estimate(log):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = estimate(log, rate=RATE, setup="ground")
    misfit = [str(w.message) for w in caught
              if issubclass(w.category, KitewindWarning) and "does not follow" in str(w.message)]
    return result.summary["sensor_fit"], misfit


def _with_tether(log, **columns):
    tether = log.streams["tether"].copy()
    for name, values in columns.items():
        tether[name] = values
    # replace() keeps the log's metadata (its angle source among them)
    return dataclasses.replace(log, streams={**log.streams, "tether": tether})


@pytest.fixture(scope="module")
def raw_fit(pointmass_flight):
    return _estimate(pointmass_flight.log)


def test_white_sensors_of_the_filters_own_model_fit_at_their_noise(raw_fit):
    fit, misfit = raw_fit
    assert set(fit) == {"tether_elevation", "tether_azimuth", "tether_force"}
    for name, f in fit.items():
        # the simulator's noise is the tuning's: the residual is that noise, a little less
        # where the estimate takes some of it up
        assert 0.85 < f["rms_over_noise"] < 1.1, (name, f)
        assert 0.85 < f["robust_over_noise"] < 1.1, (name, f)  # normal: the same scale
        assert abs(f["autocorrelation_1s"]) < 0.1, (name, f)
        assert abs(f["residual_mean"]) < 0.1 * f["noise"], (name, f)
        assert f["samples"] > 5000
    assert fit["tether_force"]["noise"] == pytest.approx(100.0)
    assert misfit == []


def test_a_noisier_sensor_than_the_tuning_says_is_named(pointmass_flight, raw_fit):
    log = pointmass_flight.log
    force = log.streams["tether"]["tether_force"]
    noisy = force + np.random.default_rng(1).normal(0.0, 400.0, len(force))  # 4x the tuning's
    fit, misfit = _estimate(_with_tether(log, tether_force=noisy))
    assert fit["tether_force"]["rms_over_noise"] > 3.5
    assert fit["tether_force"]["residual_rms"] == pytest.approx(
        math.hypot(400.0, raw_fit[0]["tether_force"]["residual_rms"]), rel=0.1)
    assert len(misfit) == 1 and "tether_force" in misfit[0]
    assert "tether_elevation" not in misfit[0] and "1 of the 3 channels" in misfit[0]


def test_a_time_correlated_angle_error_shows_in_the_autocorrelation(pointmass_flight,
                                                                   raw_fit):
    log = pointmass_flight.log
    elevation = log.streams["tether"]["tether_elevation"].to_numpy()
    # a first-order Gauss-Markov error, 0.5 deg, correlation 0.5 after one second (100 Hz)
    rng = np.random.default_rng(2)
    phi, std = 0.5 ** (1.0 / 100.0), math.radians(0.5)
    kick = rng.normal(0.0, std * math.sqrt(1.0 - phi * phi), elevation.size)
    error = np.empty(elevation.size)
    error[0] = 0.0
    for i in range(1, elevation.size):
        error[i] = phi * error[i - 1] + kick[i]
    fit, _ = _estimate(_with_tether(log, tether_elevation=elevation + error))
    assert fit["tether_elevation"]["autocorrelation_1s"] > 0.3
    assert fit["tether_elevation"]["rms_over_noise"] > 1.5 * raw_fit[0]["tether_elevation"][
        "rms_over_noise"]
    assert abs(fit["tether_azimuth"]["autocorrelation_1s"]) < 0.15


def test_the_blocks_are_spread_through_the_valid_steps():
    valid = np.ones(10_000, dtype=bool)
    valid[:1000] = False  # a burn-in
    blocks = _blocks(valid, 100, 10)
    assert len(blocks) == 10 and all(b.size <= 100 for b in blocks)
    starts = [int(b[0]) for b in blocks]
    assert starts == sorted(starts) and starts[-1] >= 9800  # to the end of the log
    assert all(valid[b].all() for b in blocks)
    assert starts[0] == 1000 and sum(b.size for b in blocks) == 1000
    short = _blocks(np.ones(250, dtype=bool), 100, 10)  # fewer steps than blocks: all of them
    assert np.array_equal(np.concatenate(short), np.arange(250))
    assert _blocks(np.zeros(0, dtype=bool), 100, 10) == []


def test_a_few_spikes_raise_the_rms_but_not_the_warning(pointmass_flight):
    log = pointmass_flight.log
    force = log.streams["tether"]["tether_force"].to_numpy().copy()
    force[::2000] += 8000.0  # 80 sigma every 20 s: one step in 400 of the 20-Hz estimate
    fit, misfit = _estimate(_with_tether(log, tether_force=force))
    f = fit["tether_force"]
    assert f["rms_over_noise"] > 3.5  # the spikes dominate the RMS: it alone would warn
    assert 0.85 < f["robust_over_noise"] < 1.1  # not the spread of the rest
    assert misfit == []

