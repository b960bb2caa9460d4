"""The example log shipped in the package."""

from __future__ import annotations

import numpy as np

from kitewind.data_formats import build_timeline, example_log_path, read_log
from kitewind.data_formats.example import make_example_log, write_example
from kitewind.data_formats.mcap_log import read_mcap


def test_shipped_example_is_small_and_readable():
    path = example_log_path()
    assert path.is_file() and path.stat().st_size < 1_000_000
    log = read_log(path)
    assert log.format == "kitewind-mcap"
    assert 120 <= log.duration <= 600
    assert {"tether", "gps", "kite_acceleration", "airspeed", "truth"} <= set(log.streams)
    timeline = build_timeline(log)
    assert timeline.rate == 10.0
    assert 0.4 < timeline.mask("gps_position_x").mean() < 0.6  # 5 Hz GPS on a 10 Hz clock


def test_shipped_example_is_what_the_generator_writes(tmp_path):
    fresh = read_mcap(write_example(tmp_path / "e.mcap"))
    shipped = read_log(example_log_path())
    for name, frame in fresh.streams.items():
        assert frame.equals(shipped[name]), name


def test_kinematics_are_consistent():
    log = make_example_log(duration=60.0)
    truth, tether = log["truth"], log["tether"]
    r = np.sqrt(truth.position_x**2 + truth.position_y**2 + truth.position_z**2)
    assert np.allclose(r, tether.tether_length, atol=0.5)  # on the sphere (noise 0.1 m)
    # velocity is the derivative of position
    dt = 0.1
    vx = np.gradient(truth.position_x.to_numpy(), dt)
    assert np.allclose(vx[2:-2], truth.velocity_x.to_numpy()[2:-2], atol=0.5)
    # kite flies downwind (wind from the west -> kite east of the station, +x)
    assert (truth.position_x > 0).all()
