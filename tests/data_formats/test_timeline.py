"""The common timeline: nearest tick, no holding, gaps stay gaps."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from kw_logs import T0

from kitewind.data_formats import FlightLog, Timeline, build_timeline
from kitewind.data_formats._streams import make_frame
from kitewind.exceptions import ConfigurationError

MS = 1_000_000  # [ns]


def _log() -> FlightLog:
    t_tether = T0 + np.arange(20) * 50 * MS  # 20 Hz, 1 s
    t_gps = T0 + np.array([0, 240, 260, 510, 990]) * MS  # slow and irregular
    t_phase = T0 + np.array([0, 500]) * MS
    return FlightLog(streams={
        "tether": make_frame(t_tether, {
            "tether_length": np.arange(20.0),
            "tether_force": np.r_[np.arange(10.0), np.full(10, np.nan)]}),
        "airspeed": make_frame(T0 + np.arange(40) * 25 * MS, {"airspeed": np.arange(40.0)}),
        "gps": make_frame(t_gps, {"gps_position_x": np.array([1.0, 2.0, 3.0, 4.0, 5.0])}),
        "flight_phase": make_frame(t_phase, {
            "flight_phase": np.array(["pp-ro", "pp-ri"], dtype=object),
            "cycle": np.array([1, 1])}),
        "truth": make_frame(t_tether, {"tether_force": np.full(20, 7.0)}),
    })


def test_default_rate_is_fastest_ground_stream_not_fastest_stream():
    tl = build_timeline(_log())
    assert isinstance(tl, Timeline)
    assert tl.rate == 20.0 and tl.dt == 0.05  # airspeed at 40 Hz is not a ground stream
    # last sample (gps) at 990 ms: its nearest tick, 1000 ms, ends the clock
    assert len(tl) == 21 and str(tl.time.tz) == "UTC"
    assert tl.time[0].value == T0
    assert np.allclose(np.diff(tl.time.asi8), 50 * MS)
    assert np.allclose(tl.seconds, np.arange(21) * 0.05)


def test_slow_sensor_is_not_held_and_nearest_sample_wins():
    tl = build_timeline(_log())
    gps = tl.values["gps_position_x"]
    # samples at 0, 240, 260, 510, 990 ms -> ticks 0, 5 (240 and 260 are both 10 ms from
    # 250: one sample per tick, the first of equals wins), 10, 20
    assert gps[0] == 1.0
    assert gps[5] == 2.0
    assert gps[10] == 4.0
    assert gps[20] == 5.0
    assert np.isnan(gps[[1, 2, 3, 4, 6, 7, 8, 9, 11, 12]]).all()  # not forward-filled
    assert tl.mask("gps_position_x").sum() == 4
    assert tl.available("gps_position_x") and not tl.available("winch_torque")


def test_a_slow_stream_is_held_as_its_samples_and_reads_as_the_dense_one():
    # 1 Hz beside a 100 Hz clock: a share of 0.01 of the ticks; 2 of 20 samples NaN
    n = 2000
    t = T0 + np.arange(n) * 10 * MS
    slow = np.arange(20.0)
    slow[[3, 7]] = np.nan
    slow[5] = np.inf  # kept as the dense path keeps it; not a sample for mask()
    log = FlightLog(streams={
        "tether": make_frame(t, {"tether_length": np.arange(float(n))}),
        "anemometer": make_frame(T0 + np.arange(20) * 1000 * MS + 3 * MS,
                                 {"ground_wind_speed": slow}),
        "gps": make_frame(T0 + np.array([0, 4, 996, 1001]) * MS,  # two on tick 0, two on 100
                          {"gps_position_x": np.array([1.0, 2.0, 3.0, 4.0])}),
    })
    tl = build_timeline(log)
    assert tl.values.sparse("ground_wind_speed") and tl.values.sparse("gps_position_x")
    assert not tl.values.sparse("tether_length")
    wind = tl.values["ground_wind_speed"]
    assert wind.shape == (n,) and wind.dtype == np.float64
    expected = np.full(n, np.nan)
    expected[np.arange(20) * 100] = slow
    np.testing.assert_array_equal(wind, expected)
    np.testing.assert_array_equal(tl.mask("ground_wind_speed"), np.isfinite(expected))
    gps = tl.values["gps_position_x"]
    assert gps[0] == 1.0 and gps[100] == 4.0 and np.isfinite(gps).sum() == 2  # nearest wins
    assert wind[500] == np.inf and not tl.mask("ground_wind_speed")[500]
    with pytest.raises(ValueError):
        wind[0] = 1.0
    with pytest.raises(TypeError):
        tl.values.select("ground_wind_speed")  # one name, not a collection
    # select keeps the samples; discard lets a stream go
    sub = tl.select(["ground_wind_speed", "nope"])
    assert set(sub.values) == {"ground_wind_speed"} and sub.values.sparse("ground_wind_speed")
    assert sub.available("ground_wind_speed")
    sub.values.discard(["ground_wind_speed"])
    assert not sub.available("ground_wind_speed") and "ground_wind_speed" in tl.values


def test_at_most_one_sample_per_tick():
    tl = build_timeline(_log())
    # 40 Hz airspeed on a 20 Hz clock: sample 2k sits on tick k, sample 2k+1 is 25 ms off
    # (the last sample, at 975 ms, is exactly between ticks 19 and 20: ties go to the even
    # tick, and tick 20 had no other sample)
    assert np.array_equal(tl.values["airspeed"], np.r_[np.arange(0.0, 40.0, 2.0), 39.0])


def test_gaps_stay_gaps_and_labels_are_forward_filled():
    tl = build_timeline(_log())
    force = tl.values["tether_force"]
    assert np.array_equal(tl.mask("tether_force"), np.r_[np.ones(10, bool), np.zeros(11, bool)])
    assert np.isnan(force[10:]).all()
    assert "flight_phase" not in tl.values
    labels = tl.labels["flight_phase"]
    assert list(labels[:10]) == ["pp-ro"] * 10 and list(labels[10:]) == ["pp-ri"] * 11
    assert tl.values["cycle"][0] == 1.0 and np.isnan(tl.values["cycle"][1])


def test_shared_variable_names_are_keyed_by_stream():
    tl = build_timeline(_log())
    assert tl.streams["tether_force"] == "tether"
    assert tl.streams["truth.tether_force"] == "truth"
    assert np.all(tl.values["truth.tether_force"][:20] == 7.0)


def test_rate_start_end_and_variables():
    tl = build_timeline(_log(), rate=10.0, start=pd.Timestamp(T0 + 200 * MS, tz="UTC"),
                        end=pd.Timestamp(T0 + 600 * MS, unit="ns").tz_localize(None),
                        variables=["tether_length", "gps_position_x"])
    assert set(tl.values) == {"tether_length", "gps_position_x"}
    assert len(tl) == 5 and tl.time[0].value == T0 + 200 * MS
    assert np.array_equal(tl.values["tether_length"], [4.0, 6.0, 8.0, 10.0, 12.0])
    gps = tl.values["gps_position_x"]
    # ticks 200..600 ms: 240 -> 200, 260 -> 300 (each to its own nearest tick), 510 -> 500
    assert np.array_equal(gps, [2.0, 3.0, np.nan, 4.0, np.nan], equal_nan=True)


@pytest.mark.parametrize("kwargs", [{"rate": 0}, {"rate": -1.0}, {"rate": float("nan")},
                                    {"variables": ["nope"]},
                                    {"start": "2030-01-01", "end": "2020-01-01"},
                                    {"start": "not a time"}])
def test_bad_options(kwargs):
    with pytest.raises(ConfigurationError):
        build_timeline(_log(), **kwargs)


def test_empty_log_is_an_error():
    log = FlightLog(streams={"tether": make_frame(np.empty(0, np.int64),
                                                  {"tether_force": np.empty(0)})})
    with pytest.raises(ConfigurationError, match="no samples"):
        build_timeline(log)


def test_values_are_read_only_and_on_clock_streams_are_not_copied():
    log = _log()
    tl = build_timeline(log, end=pd.Timestamp(T0 + 950 * MS, tz="UTC"))
    length = tl.values["tether_length"]
    assert np.shares_memory(length, log["tether"]["tether_length"].to_numpy())
    assert np.array_equal(length, np.arange(20.0))
    for array in tl.values.values():
        with pytest.raises(ValueError):
            array[0] = 1.0
