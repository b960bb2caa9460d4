"""Where the tether angles come from, when the log does not say (angle_source.py)."""

from __future__ import annotations

import dataclasses
import math
import warnings

import pytest

from kitewind.estimation import estimate
from kitewind.estimation.angle_source import detect_angle_source


def _without_source(log, **tether_columns):
    tether = log.streams["tether"].copy()
    for name, values in tether_columns.items():
        tether[name] = values
    metadata = {k: v for k, v in log.metadata.items() if k != "tether_angle_source"}
    return dataclasses.replace(log, streams={**log.streams, "tether": tether},
                               metadata=metadata)


def test_angles_from_the_gps_position_are_found_to_be_the_chord(pointmass_flight):
    log = pointmass_flight.log
    assert log.metadata["tether_angle_source"] == "chord"  # what the simulator wrote
    found = detect_angle_source(_without_source(log))
    assert found["source"] == "chord" and found["samples"] > 1000
    assert abs(found["elevation_minus_chord_deg"]) < 0.05
    assert abs(found["azimuth_minus_chord_deg"]) < 0.05


def test_angles_below_the_chord_are_a_ground_sensors(pointmass_flight):
    log = pointmass_flight.log
    sagged = log.streams["tether"]["tether_elevation"] - math.radians(1.0)  # a 1-degree sag
    found = detect_angle_source(_without_source(log, tether_elevation=sagged))
    assert found["source"] == "ground"
    assert found["elevation_minus_chord_deg"] == pytest.approx(-1.0, abs=0.05)


def test_without_a_gps_position_nothing_is_found(pointmass_flight):
    log = pointmass_flight.log
    no_gps = dataclasses.replace(log, streams={k: v for k, v in log.streams.items()
                                               if k != "gps"})
    assert detect_angle_source(no_gps) is None


def test_the_estimate_takes_the_metadata_first_then_the_data(pointmass_flight):
    log = pointmass_flight.log
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        # a log that says: the metadata, whatever the data
        said = estimate(log, rate=20.0, setup="ground").summary
        # a log that does not: the data (the point-mass simulator's angles are the chord)
        found = estimate(_without_source(log), rate=20.0, setup="ground").summary
    assert said["angle_source"] == {"from": "log metadata", "source": "chord"}
    assert said["angle_model"] == "chord"
    assert found["angle_model"] == "chord"
    assert found["angle_source"]["from"].startswith("the data")
    assert found["angle_source"]["source"] == "chord"
    # and the same estimate: the angle model is what decides it
    assert found["converged_share"] == said["converged_share"]
    assert found["mean_nis_per_dof"] == said["mean_nis_per_dof"]


def test_a_log_that_does_not_say_and_cannot_tell_is_a_ground_sensors(pointmass_flight):
    from kitewind.estimation.estimator import _angle_model

    log = _without_source(pointmass_flight.log)
    no_gps = dataclasses.replace(log, streams={k: v for k, v in log.streams.items()
                                               if k != "gps"})
    model, info = _angle_model("auto", no_gps)
    assert model == "state" and info["source"] == "ground"
    assert info["from"].startswith("assumed")
    # an explicit option is taken as given
    assert _angle_model("chord", no_gps)[0] == "chord"


def test_wrap_radians_takes_differences_to_the_half_open_circle():
    from kitewind.circular import wrap_radians

    out = wrap_radians([0.1, math.pi + 0.1, -math.pi - 0.1, 3 * math.pi])
    assert out == pytest.approx([0.1, -math.pi + 0.1, math.pi - 0.1, -math.pi])
