"""Wind-profile states: a known shear exponent and veer recovered on a simulated log, the
profile evaluated at heights by ``kitewind profile``, and its results columns and summary."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest
from typer.testing import CliRunner

from kitewind.cli.main import app

ALPHA = 0.25
VEER_DEG_PER_100M = 10.0


@pytest.fixture(scope="module")
def sheared(tmp_path_factory):
    """A 30-minute point-mass flight in a sheared, veering wind, estimated at the log's
    100 Hz with the power-law profile (gps setup), written as a results file. (The shear
    exponent starts from its 0.14 prior and needs about ten minutes of pumping: at 15
    minutes the last half still averages 0.22.)"""
    from kitewind.estimation import estimate
    from kitewind.simulation.api import simulate

    sim = simulate("steady", fidelity="point", duration=1800.0, seed=1, wind_speed=8.0,
                   shear_exponent=ALPHA, veer=math.radians(VEER_DEG_PER_100M) / 100.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = estimate(sim.log, setup="gps", wind_profile="power")
    path = tmp_path_factory.mktemp("profile") / "sheared.parquet"
    result.write(path)
    return sim, result, path


def test_shear_exponent_and_veer_are_recovered(sheared):
    _, result, _ = sheared
    frame = result.to_frame()
    late = frame[frame["converged"]].iloc[-len(frame) // 2:]  # the last half of the flight
    assert abs(late["shear_exponent"].mean() - ALPHA) < 0.03
    assert abs(late["veer"].mean() - VEER_DEG_PER_100M) < 2.0
    assert (late["shear_exponent_std"] > 0).all() and (late["veer_std"] > 0).all()
    info = result.summary["wind_profile"]
    assert info["law"] == "power" and info["veer"] is True
    assert 50.0 < info["reference_height_m"] < 400.0


def test_profile_at_heights_matches_the_true_profile(sheared):
    """Profile speeds at two heights against the simulator's mean wind at those heights."""
    sim, _, path = sheared
    runner = CliRunner()
    out = runner.invoke(app, ["profile", str(path), "--heights", "100,200", "--json"])
    assert out.exit_code == 0, out.output
    doc = json.loads(out.stdout)
    rows = [r for r in doc["rows"] if r["in_swept_range"]]
    assert rows, "no height inside the swept range"
    truth = sim.truth
    for r in rows:
        near = truth[(truth["height"] - r["height"]).abs() < 10.0]
        assert abs(r["wind_speed"] - near["wind_speed_mean"].mean()) < 0.3
        true_dir = math.degrees(float(np.angle(np.exp(1j * near["wind_direction_mean"]).mean())))
        assert abs((r["wind_direction"] - true_dir + 180.0) % 360.0 - 180.0) < 3.0
        assert r["wind_speed_std"] > 0
    text = runner.invoke(app, ["profile", str(path)]).stdout
    assert "shear exponent" in text and "reference height" in text


def test_profile_of_an_estimate_without_profile_states_is_a_clear_error(tmp_path,
                                                                          sheared):
    from kitewind.data_formats.results import read_results, write_results

    frame, summary = read_results(sheared[2])
    plain = frame.drop(columns=[c for c in frame.columns if c.startswith(("shear_exponent",
                                                                          "veer",
                                                                          "wind_speed_ref",
                                                                          "wind_direction_ref"))])
    summary = {**summary, "wind_profile": {"law": "none"}}
    path = tmp_path / "plain.parquet"
    write_results(plain, summary, path)  # read back, written again: units known
    out = CliRunner().invoke(app, ["profile", str(path)])
    assert out.exit_code != 0
    assert "--wind-profile" in out.output and "Traceback" not in out.output


def test_bad_heights_are_a_clear_error(sheared):
    out = CliRunner().invoke(app, ["profile", str(sheared[2]), "--heights", "100,abc"])
    assert out.exit_code != 0 and "--heights" in out.output


@pytest.fixture(scope="module")
def calibration_pairs(sheared):
    """Ten-minute profile errors against the simulator's turbulence-free profile and the
    profile's standard deviations, pooled over three flights (seeds 1-3, gps setup), at
    every 20 m inside each window's swept range."""
    from kitewind.estimation import estimate
    from kitewind.reports.profile import profile_windows
    from kitewind.simulation.api import simulate

    flights = [(sheared[0], sheared[1])]
    for seed in (2, 3):
        sim = simulate("steady", fidelity="point", duration=1800.0, seed=seed, wind_speed=8.0,
                       shear_exponent=ALPHA, veer=math.radians(VEER_DEG_PER_100M) / 100.0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            flights.append((sim, estimate(sim.log, setup="gps", wind_profile="power")))
    errors, stds = [], []
    for sim, result in flights:
        truth = sim.truth[sim.truth["height"] > 20.0]
        z = truth["height"].to_numpy()
        # the simulated mean wind is the power law through 8 m/s at 100 m (checked here)
        implied = truth["wind_speed_mean"].to_numpy() / (z / 100.0) ** ALPHA
        np.testing.assert_allclose(implied, 8.0, rtol=1e-3)
        prof = profile_windows(result.to_frame(), result.summary)
        prof = prof[prof["in_swept_range"]]
        errors += list(prof["wind_speed"] - 8.0 * (prof["height"] / 100.0) ** ALPHA)
        stds += list(prof["wind_speed_std"])
    return np.array(errors), np.array(stds)


def test_profile_band_is_calibrated(calibration_pairs):
    """The ±1σ band of the ten-minute profile holds about 68 % of the errors against the
    filter's own target (the turbulence-free profile) on the estimator's own model: neither
    overconfident (the errors' RMS in σ well above 1) nor empty (far below). The lidar adds
    its own sampling of the turbulence (docs/validation.md, the pooled coverage)."""
    errors, stds = calibration_pairs
    assert len(errors) >= 20
    assert (stds > 0).all()
    score = np.sqrt(np.mean((errors / stds) ** 2))
    coverage = np.mean(np.abs(errors) <= stds)
    assert 0.5 < score < 1.5, (score, coverage)
    assert 0.5 < coverage < 0.95, (score, coverage)
