"""The one-wind model's shear along the line: the option, its summary, the anemometer fit."""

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
def test_anemometer_fit_recovers_the_shear_of_the_simulated_wind(uniform_and_sheared, alpha):
    sim = uniform_and_sheared[alpha]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = estimate(sim.log, setup="ground", smooth=False, line_shear="anemometer")
    line = res.summary["line_shear"]
    assert line["from"].startswith("ground anemometer")
    assert res.summary["options"]["line_shear"] == "anemometer"
    # the simulated anemometer (10 m) and the kite see the same power law
    assert line["exponent"] == pytest.approx(alpha, abs=0.04)
    assert line["anemometer_height_m"] == 10.0
    # the anemometer's mean over the flying part, close to the whole log's
    whole = np.nanmean(sim.log["anemometer"]["ground_wind_speed"].to_numpy())
    assert line["anemometer_speed"] == pytest.approx(whole, rel=0.01)
    # estimated first with 1/7, then each time with the previous fit, until it settles
    estimates = line["estimates"]
    assert estimates[0]["exponent"] == DEFAULT_LINE_SHEAR
    assert 2 <= len(estimates) <= 3
    for before, after in zip(estimates, estimates[1:], strict=False):
        assert after["exponent"] == before["fitted"]
        assert abs(before["fitted"] - before["exponent"]) >= 0.01  # it moved: estimated again
    assert line["exponent"] == estimates[-1]["exponent"]
    settled = abs(estimates[-1]["fitted"] - estimates[-1]["exponent"]) < 0.01
    assert settled or len(estimates) == 3
    # the result's own fit is the last entry's
    assert anemometer_line_shear(res)["exponent"] == pytest.approx(estimates[-1]["fitted"])


def test_default_line_shear_and_the_anemometer_are_in_the_summary(uniform_and_sheared):
    sim = uniform_and_sheared[0.3]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = estimate(sim.log, setup="ground", smooth=False)
    assert res.summary["line_shear"] == {"exponent": DEFAULT_LINE_SHEAR,
                                         "from": "default (1/7)"}
    anemometer = res.summary["anemometer"]
    assert anemometer["height_m"] == 10.0
    truth = np.nanmean(sim.log["anemometer"]["ground_wind_speed"].to_numpy())
    assert anemometer["mean_speed"] == pytest.approx(truth, rel=0.05)


def test_without_an_anemometer_the_default_stays_and_is_said(uniform_and_sheared):
    sim = uniform_and_sheared[0.0]
    log = replace(sim.log, streams={k: v for k, v in sim.log.streams.items()
                                    if k != "anemometer"})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = estimate(log, setup="ground", smooth=False, line_shear="anemometer")
    assert res.summary["anemometer"] is None
    assert res.summary["line_shear"]["exponent"] == DEFAULT_LINE_SHEAR
    assert "no ground anemometer" in res.summary["line_shear"]["from"]
