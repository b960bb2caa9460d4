"""The one-wind model's shear along the line: the option, its summary, the anemometer's law."""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest

from kitewind.estimation import estimate
from kitewind.estimation.estimator import DEFAULT_LINE_SHEAR, anemometer_line_shear
from kitewind.exceptions import ConfigurationError


@pytest.mark.parametrize("value, message", [
    ("ground", "exponent or 'anemometer'"),
    (1.5, r"\[0, 1\]"),
    (-0.1, r"\[0, 1\]"),
    (float("nan"), r"\[0, 1\]"),
    (True, "exponent or 'anemometer'"),
])
def test_bad_line_shear_is_a_clear_error(pointmass_flight, value, message):
    with pytest.raises(ConfigurationError, match=message):
        estimate(pointmass_flight.log, line_shear=value)


def test_line_shear_with_a_wind_profile_is_a_clear_error(pointmass_flight):
    with pytest.raises(ConfigurationError, match="profile's exponent"):
        estimate(pointmass_flight.log, line_shear=0.2, wind_profile="power")


@pytest.fixture(scope="module")
def uniform_and_sheared():
    """Six simulated minutes in a uniform wind and in a wind sheared with alpha 0.3."""
    from kitewind.simulation.api import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return {alpha: simulate("steady", fidelity="point", duration=360.0, seed=3,
                                wind_speed=8.0, shear_exponent=alpha)
                for alpha in (0.0, 0.3)}


@pytest.mark.parametrize("alpha", [0.0, 0.3])
def test_the_line_follows_the_anemometer_by_default(uniform_and_sheared, alpha):
    sim = uniform_and_sheared[alpha]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = estimate(sim.log, setup="ground", smooth=False)
    line = res.summary["line_shear"]
    assert line["from"].startswith("ground anemometer (default)")
    assert line["per_step"] is True
    assert res.summary["options"]["line_shear"] is None
    # the simulated anemometer (10 m) and the kite see the same power law: the flight
    # means' law, which the summary records, finds it
    assert line["exponent"] == pytest.approx(alpha, abs=0.04)
    assert line["anemometer_height_m"] == 10.0
    whole = np.nanmean(sim.log["anemometer"]["ground_wind_speed"].to_numpy())
    assert line["anemometer_speed"] == pytest.approx(whole, rel=0.01)
    assert anemometer_line_shear(res)["exponent"] == line["exponent"]
    # asked for by name, the same estimate
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        asked = estimate(sim.log, setup="ground", smooth=False, line_shear="anemometer")
    assert asked.summary["line_shear"]["from"].startswith("ground anemometer (asked)")
    np.testing.assert_array_equal(asked.mean, res.mean)


def test_a_given_exponent_is_used_and_said(uniform_and_sheared):
    sim = uniform_and_sheared[0.0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        given = estimate(sim.log, setup="ground", smooth=False, line_shear=0.3)
        default = estimate(sim.log, setup="ground", smooth=False)
    assert given.summary["line_shear"] == {"exponent": 0.3, "from": "given"}
    # in a uniform wind the anemometer's law is near 0, not 0.3: the estimates differ
    assert not np.allclose(given.mean, default.mean)
    anemometer = default.summary["anemometer"]
    assert anemometer["height_m"] == 10.0
    truth = np.nanmean(sim.log["anemometer"]["ground_wind_speed"].to_numpy())
    assert anemometer["mean_speed"] == pytest.approx(truth, rel=0.05)


def test_without_an_anemometer_the_default_is_one_seventh_and_said(uniform_and_sheared):
    sim = uniform_and_sheared[0.0]
    log = replace(sim.log, streams={k: v for k, v in sim.log.streams.items()
                                    if k != "anemometer"})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = estimate(log, setup="ground", smooth=False)
    assert res.summary["anemometer"] is None
    assert res.summary["line_shear"]["exponent"] == DEFAULT_LINE_SHEAR
    assert "no ground anemometer" in res.summary["line_shear"]["from"]
