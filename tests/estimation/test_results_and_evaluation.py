"""Results table conventions and the evaluation against truth."""

import math

import numpy as np
import pandas as pd
import pytest

from kitewind.estimation.evaluation import (
    Thresholds,
    detect_changes,
    evaluate,
    time_to_threshold,
    vector_mean_direction,
    wrap_degrees,
)
from kitewind.estimation.results import (
    STATE_COLUMNS,
    EstimateResult,
    read_results,
    wind_direction_from,
    wind_vector_from,
)


def test_wind_direction_convention_enu():
    # ENU ground frame: +x is east (azimuth 90 deg). Wind blowing towards east comes FROM west.
    d = wind_direction_from(np.array([5.0]), np.array([0.0]), math.pi / 2)
    assert np.degrees(d[0]) == pytest.approx(270.0)
    # blowing towards north (+y) comes from south
    d = wind_direction_from(np.array([0.0]), np.array([3.0]), math.pi / 2)
    assert np.degrees(d[0]) == pytest.approx(180.0)


def test_wind_direction_convention_x_north():
    # +x north: wind along -x blows towards south, comes from north (0 deg)
    d = wind_direction_from(np.array([-4.0]), np.array([0.0]), 0.0)
    assert np.degrees(d[0]) % 360 == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("azimuth", [0.0, 0.3, math.pi / 2, 4.0])
def test_wind_vector_inverse(azimuth):
    speeds = np.array([3.0, 7.0, 11.0])
    dirs = np.radians([10.0, 200.0, 359.0])
    w = wind_vector_from(speeds, dirs, azimuth)
    back = wind_direction_from(w[:, 0], w[:, 1], azimuth)
    assert np.allclose(np.hypot(w[:, 0], w[:, 1]), speeds)
    assert np.allclose(wrap_degrees(np.degrees(back - dirs)), 0.0, atol=1e-9)


def test_vector_mean_across_north():
    mean = vector_mean_direction(np.array([359.0, 1.0]))
    assert wrap_degrees(mean) == pytest.approx(0.0, abs=1e-9)
    assert wrap_degrees(np.array([190.0, -190.0, 180.0])).tolist() == [-170.0, 170.0, 180.0]


def _synthetic(n=6000, rate=10.0, speed=8.0, direction=250.0, bias=0.0, dir_bias=0.0):
    t = pd.date_range("2024-01-01", periods=n, freq=pd.Timedelta(seconds=1 / rate), tz="UTC")
    w = wind_vector_from(np.full(n, speed + bias), np.full(n, np.radians(direction + dir_bias)),
                         math.pi / 2)
    mean = np.zeros((n, len(STATE_COLUMNS)))
    mean[:, 9:11] = w
    mean[:, 2] = 150.0
    std = np.full_like(mean, 0.1)
    res = EstimateResult(time=t, mean=mean, std=std, nis=np.ones(n), dof=np.full(n, 4),
                         converged=np.ones(n, dtype=bool), x_axis_azimuth=math.pi / 2,
                         summary={"setup": "ground"})
    truth = pd.DataFrame({"time": t, "wind_speed": speed, "wind_direction": np.radians(direction),
                          "wind_speed_mean": speed, "wind_direction_mean": np.radians(direction),
                          "position_x": 0.0, "position_y": 0.0, "position_z": 150.0,
                          "velocity_x": 0.0, "velocity_y": 0.0, "velocity_z": 0.0})
    return res, truth


def test_evaluate_perfect_and_biased():
    res, truth = _synthetic()
    out = evaluate(res.to_frame(), truth)
    assert out["wind_speed_mean"]["rmse"] == pytest.approx(0.0, abs=1e-9)
    assert out["wind_direction_mean"]["rmse"] == pytest.approx(0.0, abs=1e-6)
    assert out["convergence"][0]["wind_speed_seconds"] == pytest.approx(0.0)
    res, truth = _synthetic(bias=0.3, dir_bias=-4.0)
    out = evaluate(res.to_frame(), truth)
    assert out["wind_speed_mean"]["bias"] == pytest.approx(0.3, abs=1e-9)
    assert out["wind_direction_mean"]["bias"] == pytest.approx(-4.0, abs=1e-6)
    assert out["ten_minute"]["max_abs_speed_error"] == pytest.approx(0.3, abs=1e-9)


def test_time_to_threshold_needs_hold():
    t = np.arange(0, 300.0, 1.0)
    err = np.where(t < 100, 2.0, 0.1)
    err[150] = 2.0  # a single excursion restarts the hold
    assert time_to_threshold(t, err, start=0, end=300, threshold=0.5, hold=60) == 151.0
    assert time_to_threshold(t, err, start=0, end=300, threshold=0.5, hold=30) == 100.0
    assert np.isnan(time_to_threshold(t, np.full_like(t, 3.0), start=0, end=300,
                                      threshold=0.5, hold=30))


def test_detect_step_change():
    t = pd.date_range("2024-01-01", periods=6000, freq="100ms", tz="UTC")
    speed = np.where(np.arange(6000) < 3000, 7.0, 10.0)
    truth = pd.DataFrame({"time": t, "wind_speed_mean": speed,
                          "wind_direction_mean": np.zeros(6000)})
    changes = detect_changes(truth)
    assert len(changes) == 1
    assert abs((changes[0] - t[3000]).total_seconds()) <= 10.0


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_results_round_trip(tmp_path, suffix):
    res, _ = _synthetic(n=100)
    paths = res.write(tmp_path / f"r{suffix}")
    frame, summary = read_results(paths[0])
    assert summary["setup"] == "ground"
    assert frame["time"].dt.tz is not None
    assert np.allclose(frame["wind_speed"], 8.0)
    assert np.allclose(frame["wind_direction"], 250.0)
    expected = {"position_x", "velocity_z", "acceleration_y", "height", "wind_x", "wind_y",
                "wind_speed", "wind_direction", "c_L", "c_D", "c_u", "c_L_std", "nis",
                "converged", "wind_speed_std", "wind_direction_std"}
    assert expected <= set(frame.columns)


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_results_written_in_blocks_are_the_same_table(tmp_path, suffix):
    import pyarrow.parquet as pq

    res, _ = _synthetic(n=1000)
    rng = np.random.default_rng(3)
    res.mean[:, 9:11] += rng.normal(0.0, 0.5, (1000, 2))  # rows that differ
    res.converged[::7] = False
    whole = res.write(tmp_path / f"whole{suffix}")[0]
    blocks = res.write(tmp_path / f"blocks{suffix}", rows_per_block=300)[0]
    a, summary_a = read_results(whole)
    b, summary_b = read_results(blocks)
    pd.testing.assert_frame_equal(a, b)
    assert summary_a == summary_b
    if suffix == ".parquet":
        assert pq.ParquetFile(blocks).num_row_groups == 4  # 300 + 300 + 300 + 100
        assert pq.read_schema(blocks).equals(pq.read_schema(whole), check_metadata=True)
    else:
        assert blocks.read_bytes() == whole.read_bytes()


def test_results_blocks_write_nothing_when_a_late_block_is_impossible(tmp_path):
    from kitewind.exceptions import EstimationError

    res, _ = _synthetic(n=1000)
    res.mean[950, 9] = 500.0  # a 500 m/s wind in the last block
    with pytest.raises(EstimationError, match="wind_speed"):
        res.write(tmp_path / "r.parquet", rows_per_block=300)
    assert list(tmp_path.iterdir()) == []


def test_results_blocks_refuse_an_empty_table(tmp_path):
    from kitewind.data_formats.results import write_results_chunked
    from kitewind.exceptions import FormatError

    with pytest.raises(FormatError, match="no rows"):
        write_results_chunked(iter(()), {"setup": "ground"}, tmp_path / "r.parquet")
    assert list(tmp_path.iterdir()) == []


def test_thresholds_defaults():
    th = Thresholds()
    assert (th.wind_speed, th.wind_direction) == (0.5, 5.0)


def test_detect_direction_only_change_once():
    t = pd.date_range("2024-01-01", periods=6000, freq="100ms", tz="UTC")
    n = np.arange(6000)
    truth = pd.DataFrame({"wind_speed_mean": 8.0,
                          "wind_direction_mean": np.radians(np.where(n < 3300, 270.0, 290.0))},
                         index=t)
    changes = detect_changes(truth)
    assert len(changes) == 1
    assert abs((changes[0] - t[3300]).total_seconds()) <= 1.0


def test_short_results_and_hold_at_the_end():
    # fewer samples than the smoothing window must not break the convergence time
    res, truth = _synthetic(n=50, rate=1.0)
    out = evaluate(res.to_frame(), truth)
    # 50 s of perfect estimate is shorter than the 60 s hold: not "converged"
    assert np.isnan(out["convergence"][0]["wind_speed_seconds"])
