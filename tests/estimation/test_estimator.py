"""The estimation pipeline on simulated and real logs."""

from __future__ import annotations

import math
import os
import warnings

import numpy as np
import pandas as pd
import pytest

from kitewind.data_formats import FlightLog
from kitewind.estimation import estimate, evaluate
from kitewind.estimation.tuning import default_tuning
from kitewind.exceptions import ConfigurationError, EstimationError
from kitewind.model.spec import Layout

RATE = 20.0  # a lower filter rate keeps these tests quick; accuracy runs use the log's 100 Hz


def _quiet_estimate(log, **kw):
    if "options" not in kw:
        kw.setdefault("setup", "ground")  # the tests below were written for it
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return estimate(log, rate=RATE, **kw)


@pytest.fixture(scope="module")
def ground_result(pointmass_flight):
    return _quiet_estimate(pointmass_flight.log, setup="ground", smooth=True)


def test_ground_setup_converges_and_is_consistent(ground_result, pointmass_flight):
    s = ground_result.summary
    assert s["setup"] == "ground"
    assert {"tether_elevation", "tether_azimuth", "tether_force"} <= set(s["measurements_used"])
    # a consistent filter has NIS per degree of freedom near 1; the bounds allow for the
    # sensor noise the simulator adds on top of the model mismatch of the rate change
    assert 0.3 < s["mean_nis_per_dof"] < 2.0
    assert s["converged_share"] > 0.5
    frame = ground_result.to_frame()
    flying = frame["converged"]
    assert np.isfinite(frame.loc[flying, ["position_x", "wind_x", "c_L"]].to_numpy()).all()
    ev = evaluate(frame, pointmass_flight.truth)
    # smoothed, 20 Hz, 8 min at 7 m/s (measured 0.33 m/s and 1.5 deg when written; the
    # instantaneous error includes the shear the single wind state does not follow)
    assert ev["wind_speed_mean"]["rmse"] < 0.5
    assert ev["wind_direction_mean"]["rmse"] < 2.5
    # the product's figure is a ten-minute mean (docs/validation.md states the full-rate
    # runs); this flight is shorter than a window at 80 % coverage, so take the mean over
    # its converged part
    from kitewind.estimation.evaluation import align_truth, vector_mean_direction, wrap_degrees

    truth = align_truth(frame, pointmass_flight.truth)
    ok = frame["converged"].to_numpy()
    speed_error = (frame["wind_speed"].to_numpy()[ok].mean()
                   - truth["wind_speed_mean"].to_numpy()[ok].mean())
    direction_error = wrap_degrees(
        vector_mean_direction(frame["wind_direction"].to_numpy()[ok])
        - vector_mean_direction(truth["wind_direction_mean"].to_numpy()[ok]))
    assert abs(speed_error) < 0.3
    assert abs(direction_error) < 2.0


def test_smoother_beats_filter(ground_result, pointmass_flight):
    truth = pointmass_flight.truth
    filt = evaluate(ground_result.to_frame(which="filter"), truth)
    smooth = evaluate(ground_result.to_frame(), truth)
    assert smooth["position"]["mean_norm"] < filt["position"]["mean_norm"]
    assert smooth["velocity"]["mean_norm"] < filt["velocity"]["mean_norm"]
    assert smooth["wind_direction_mean"]["rmse"] <= filt["wind_direction_mean"]["rmse"]
    assert smooth["wind_speed_mean"]["rmse"] < filt["wind_speed_mean"]["rmse"]


def test_without_the_filter_rows_the_smoothed_result_is_the_same(ground_result,
                                                                  pointmass_flight):
    # keep_filter=False (the CLI, the demo, campaigns) drops the forward filter's rows,
    # half of a long log's result arrays; the smoothed estimate is the same to the bit
    res = _quiet_estimate(pointmass_flight.log, setup="ground", smooth=True,
                          keep_filter=False)
    assert ground_result.filter_mean is not None
    assert res.filter_mean is None and res.filter_std is None and res.filter_converged is None
    pd.testing.assert_frame_equal(res.to_frame(), ground_result.to_frame(), check_exact=True)
    # and asking for the filter's table says why there is none
    with pytest.raises(ConfigurationError, match="keep_filter"):
        res.to_frame(which="filter")


def test_a_log_the_caller_does_not_keep_is_let_go_of_before_the_filter(pointmass_flight):
    # kitewind estimate hands the log over without keeping it; estimate() drops it once
    # the timeline is built, so that a long log's memory is free for the filter
    # (docs/performance.md). Called as the CLI calls it, through the package.
    import dataclasses
    import weakref

    import kitewind.estimation

    log = dataclasses.replace(pointmass_flight.log)
    alive = weakref.ref(log)
    seen = []
    logs = [log]
    del log
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        kitewind.estimation.estimate(logs.pop(), setup="ground", rate=RATE, smooth=False,
                                     progress=lambda done, total: seen.append(alive()))
    assert seen and all(x is None for x in seen)


def test_options_as_one_object_and_as_keywords(pointmass_flight):
    from kitewind.estimation.estimator import EstimatorOptions

    log = pointmass_flight.log.between(pointmass_flight.log.start,
                                       pointmass_flight.log.start + pd.Timedelta("2min"))
    opts = EstimatorOptions(setup="ground", rate=RATE, smooth=False, low_memory_steps=10)
    a = _quiet_estimate(log, options=opts)
    b = _quiet_estimate(log, setup="ground", smooth=False, low_memory_steps=10)
    pd.testing.assert_frame_equal(a.to_frame(), b.to_frame(), check_exact=True)
    assert a.summary["options"]["low_memory_steps"] == 10
    # keywords go over the object
    c = _quiet_estimate(log, options=opts, low_memory_steps=1_000_000)
    assert c.summary["options"]["low_memory_steps"] == 1_000_000
    with pytest.raises(ConfigurationError, match="no_such_option"):
        _quiet_estimate(log, options=opts, no_such_option=1)
    with pytest.raises(ConfigurationError):
        _quiet_estimate(log, options={"setup": "ground"})


@pytest.mark.parametrize("setup", ["ground", "airborne", "gps"])
def test_converges_from_a_90_degree_wrong_direction(pointmass_flight, setup):
    truth = pointmass_flight.truth
    true_dir = float(np.degrees(truth["wind_direction_mean"].iloc[:3000].mean()))
    wrong = math.radians(true_dir + 90.0)
    res = _quiet_estimate(pointmass_flight.log, setup=setup, smooth=False,
                          initial_wind=(7.0, wrong))
    frame = res.to_frame()
    last = frame.iloc[-int(120 * RATE):]
    err = (last["wind_direction"] - true_dir + 180.0) % 360.0 - 180.0
    assert abs(err.mean()) < 5.0, f"{setup}: direction error {err.mean():.1f} deg at the end"


def test_setup_uses_only_what_the_log_has(pointmass_flight):
    log = pointmass_flight.log
    no_gps = FlightLog(streams={k: v for k, v in log.streams.items() if k != "gps"},
                       site=log.site, system=log.system)
    res = _quiet_estimate(no_gps.between(no_gps.start, no_gps.start + pd.Timedelta("4min")),
                          setup="gps", smooth=False)
    assert "gps_position_x" in res.summary["measurements_missing"]
    assert "acceleration_x" in res.summary["measurements_used"]
    # with the pitot, the ground force carries its model error (one weight of the line's
    # load, docs/validation.md)
    assert res.summary["force_model_error"] == 1.0


def test_auto_setup_is_the_richest_the_log_has_sensors_for(pointmass_flight):
    from kitewind.estimation.setups import choose_setup, resolve_setup

    ground = {"tether_length", "tether_elevation", "tether_azimuth", "tether_force"}
    assert choose_setup(ground) == "ground"
    assert choose_setup(ground | {"airspeed"}) == "airborne"
    assert choose_setup(ground | {"acceleration_z"}) == "airborne"
    # a GPS without an accelerometer or a pitot (the 2025 Kitepower layout has no IMU)
    assert choose_setup(ground | {"gps_velocity_x"}) == "gps"
    assert choose_setup(ground | {"gps_position_x", "airspeed"}) == "gps"
    assert resolve_setup("auto", ground | {"airspeed"}).name == "airborne"
    with pytest.raises(ConfigurationError, match="auto, ground, airborne, gps"):
        resolve_setup("lidar", ground)
    # the default of estimate() and what its summary says
    log = pointmass_flight.log
    short = log.between(log.start, log.start + pd.Timedelta("2min"))
    res = estimate(short, rate=RATE, smooth=False)
    assert (res.summary["setup"], res.summary["setup_requested"]) == ("gps", "auto")
    assert "gps_velocity_x" in res.summary["measurements_used"]
    no_gps = FlightLog(streams={k: v for k, v in short.streams.items() if k != "gps"},
                       site=short.site, system=short.system)
    res = _quiet_estimate(no_gps, setup="auto", smooth=False)
    assert (res.summary["setup"], res.summary["setup_requested"]) == ("airborne", "auto")
    assert res.summary["measurements_missing"] == []


def test_force_model_error_default_per_setup_and_override(pointmass_flight):
    log = pointmass_flight.log
    short = log.between(log.start, log.start + pd.Timedelta("3min"))
    ground = _quiet_estimate(short, setup="ground", smooth=False)
    assert ground.summary["force_model_error"] == 0.0
    loose = _quiet_estimate(short, setup="ground", smooth=False, force_model_error=3.0)
    assert loose.summary["force_model_error"] == 3.0
    # a looser force moves the estimate (the channel is used), and only through the noise
    assert not np.array_equal(loose.mean, ground.mean)
    with pytest.raises(ConfigurationError, match="force_model_error"):
        _quiet_estimate(short, setup="ground", force_model_error=-1.0)


def test_unknown_setup_and_option(pointmass_flight):
    with pytest.raises(ConfigurationError, match="unknown setup"):
        _quiet_estimate(pointmass_flight.log, setup="lidar")
    with pytest.raises(ConfigurationError):
        _quiet_estimate(pointmass_flight.log, no_such_option=1)


def test_no_flying_part_is_an_error(pointmass_flight):
    log = pointmass_flight.log
    tether = log.streams["tether"].copy()
    tether["tether_force"] = 10.0  # slack all along
    grounded = FlightLog(streams={"tether": tether}, site=log.site, system=log.system)
    with pytest.raises(EstimationError, match="no flying part"):
        _quiet_estimate(grounded)


def test_process_noise_scales_with_rate(pointmass_flight):
    tuning = default_tuning(pointmass_flight.log.system.name)
    q100 = np.diag(tuning.process_noise_sqrt(Layout(), rate=100.0))
    q10 = np.diag(tuning.process_noise_sqrt(Layout(), rate=10.0))
    # random walks keep their variance per second, the white acceleration its diffusion
    assert q10[9] == pytest.approx(q100[9] * math.sqrt(10.0))
    assert q10[6] == pytest.approx(q100[6] / math.sqrt(10.0))


def test_real_kitepower_flight_direction(kitepower_folder):
    from kitewind.data_formats import read_log

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        log = read_log(kitepower_folder)
        part = log.between(log.start, log.start + pd.Timedelta("25min"))
        res = estimate(part, setup="ground", smooth=True)
    frame = res.to_frame().set_index("time")
    ok = frame["converged"]
    assert ok.mean() > 0.8
    ref = np.degrees(part.streams["reference"]["reference_wind_direction"])
    est = frame.loc[ok, "wind_direction"]
    # the log's own running-average upwind direction: agree within 10 degrees on average
    diff = (est.mean() - ref.mean() + 180.0) % 360.0 - 180.0
    assert abs(diff) < 10.0
    # speed at 150-250 m between the 6 m anemometer and a strong-shear extrapolation of it
    ground = part.streams["anemometer"]["ground_wind_speed"].mean()
    speed = frame.loc[ok, "wind_speed"].mean()
    assert ground < speed < ground * (200.0 / 6.0) ** 0.3


def test_diverged_steps_are_not_converged():
    from kitewind.estimation.converged import converged_flags

    n = 100
    mean = np.zeros((n, 14))
    mean[:, 2] = 150.0
    mean[:, 9] = 8.0
    std = np.full((n, 14), 0.05)
    nis = np.full(n, 4.0)
    dof = np.full(n, 4)
    ok = converged_flags(mean, std, speed_std=0.5, direction_std=5.0, nis=nis, dof=dof,
                         window=5)
    assert ok.all()
    mean[10:20, 2] = -30.0  # below the ground
    nis[50:70] = 400.0  # innovations a hundred times their variance
    ok = converged_flags(mean, std, speed_std=0.5, direction_std=5.0, nis=nis, dof=dof,
                         window=5)
    assert not ok[10:20].any() and not ok[52:68].any()
    assert ok[30:45].all()
    # a wind blowing from the kite towards the station is a wrong solution
    mean[:, 0] = 200.0  # kite at +x
    mean[:, 9] = -8.0  # wind towards -x
    ok = converged_flags(mean, std, speed_std=0.5, direction_std=5.0, downwind_window=20)
    assert not ok.any()


def test_low_memory_storage_matches(pointmass_flight):
    log = pointmass_flight.log.between(pointmass_flight.log.start,
                                       pointmass_flight.log.start + pd.Timedelta("4min"))
    full = _quiet_estimate(log, smooth=True)
    low = _quiet_estimate(log, smooth=True, low_memory_steps=0)
    assert low.mean.dtype == np.float32 and full.mean.dtype == np.float64
    a, b = full.to_frame(), low.to_frame()
    # float32 storage of measurements and results: wind within a few mm/s
    assert np.nanmax(np.abs(a["wind_speed"] - b["wind_speed"])) < 0.02


def test_a_long_logs_states_can_wait_in_a_scratch_file(pointmass_flight, tmp_path):
    # above low_memory_steps, scratch_folder keeps the result's states in a file of that
    # folder (unlinked at once) instead of in memory: the same table to the bit
    from kitewind.estimation._memory import _mapping

    log = pointmass_flight.log.between(pointmass_flight.log.start,
                                       pointmass_flight.log.start + pd.Timedelta("3min"))
    held = _quiet_estimate(log, smooth=True, low_memory_steps=0, keep_filter=True)
    filed = _quiet_estimate(log, smooth=True, low_memory_steps=0, keep_filter=True,
                            scratch_folder=tmp_path)
    assert _mapping(filed.mean) is not None and _mapping(filed.filter_std) is not None
    assert _mapping(held.mean) is None
    if os.name == "posix":
        assert list(tmp_path.iterdir()) == []  # unlinked at once
    pd.testing.assert_frame_equal(held.to_frame(), filed.to_frame(), check_exact=True)
    pd.testing.assert_frame_equal(held.to_frame(which="filter"),
                                  filed.to_frame(which="filter"), check_exact=True)
    np.testing.assert_array_equal(held.converged, filed.converged)
    np.testing.assert_array_equal(held.filter_converged, filed.filter_converged)
    filed.write(tmp_path / "filed.parquet", rows_per_block=1000)  # row groups, released
    held.write(tmp_path / "held.parquet", rows_per_block=1000)
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "filed.parquet"),
                                  pd.read_parquet(tmp_path / "held.parquet"), check_exact=True)
    # a short log (float64 storage) keeps its states in memory whatever the option says
    short = _quiet_estimate(log, smooth=False, scratch_folder=tmp_path)
    assert _mapping(short.mean) is None
    with pytest.raises(ConfigurationError, match="scratch_folder"):
        _quiet_estimate(log, smooth=False, low_memory_steps=0,
                        scratch_folder=tmp_path / "nowhere")


@pytest.mark.parametrize("setup", ["ground", "gps"])
def test_the_clock_gets_only_the_streams_the_run_reads(pointmass_flight, monkeypatch, setup):
    # estimate() builds the timeline with the streams it declares it reads (a long log's
    # memory); with the whole timeline it must give the same result to the bit: a stream
    # read but not declared would look missing and change the run
    import kitewind.estimation.estimator as est
    from kitewind.data_formats import timeline as tl

    log = pointmass_flight.log.between(pointmass_flight.log.start,
                                       pointmass_flight.log.start + pd.Timedelta("3min"))
    asked = []

    def whole(lean_log, *, rate=None, start=None, end=None, variables=None):
        # the run hands over a log of the streams it reads: build from the whole one
        asked.append((set(variables), set(lean_log.streams)))
        assert (start, end) == (log.start, log.end)
        return tl.build_timeline(log, rate=rate)

    lean = _quiet_estimate(log, setup=setup, smooth=False)
    monkeypatch.setattr(est, "build_timeline", whole)
    full = _quiet_estimate(log, setup=setup, smooth=False)
    variables, streams = asked[0]
    assert "flight_phase" not in variables and "flight_phase" not in streams
    if setup == "ground":
        assert not variables & {"airspeed", "gps_velocity_x", "acceleration_x"}
        assert not streams & {"airspeed", "kite_acceleration"}
    pd.testing.assert_frame_equal(lean.to_frame(), full.to_frame(), check_exact=True)
    assert lean.summary["measurements_used"] == full.summary["measurements_used"]


def test_a_handed_over_logs_unread_streams_are_let_go_of_before_the_clock(pointmass_flight,
                                                                           monkeypatch):
    import gc
    import weakref

    import kitewind.estimation.estimator as est

    log = pointmass_flight.log.between(pointmass_flight.log.start,
                                       pointmass_flight.log.start + pd.Timedelta("2min"))
    unread = weakref.ref(log.streams["kite_acceleration"])
    read = weakref.ref(log.streams["tether"])
    seen = []
    real = est.build_timeline

    def check(*args, **kwargs):
        gc.collect()
        seen.append((unread() is None, read() is not None))
        return real(*args, **kwargs)

    monkeypatch.setattr(est, "build_timeline", check)
    logs = [log]
    del log
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        estimate(logs.pop(), rate=RATE, setup="ground", smooth=False)  # nothing else holds it
    assert seen == [(True, True)]


def test_a_gps_velocity_without_one_axis_still_gets_its_offset_removed(pointmass_flight):
    # the problem stores the measured channels only: the offset is subtracted from the
    # axes the log has (a log without the vertical velocity once raised a KeyError)
    log = pointmass_flight.log.between(pointmass_flight.log.start,
                                       pointmass_flight.log.start + pd.Timedelta("3min"))
    streams = dict(log.streams)
    streams["gps"] = streams["gps"].drop(columns=["gps_velocity_z"])
    partial = FlightLog(streams=streams, site=log.site, system=log.system)
    res = _quiet_estimate(partial, setup="gps", smooth=False)
    used = res.summary["measurements_used"]
    assert "gps_velocity_x" in used and "gps_velocity_z" not in used
    assert res.summary["gps_velocity_bias"] is not None
    assert np.isfinite(res.to_frame()["wind_speed"].iloc[-100:]).all()


def test_log_variables_say_what_the_timeline_would_hold(pointmass_flight):
    from kitewind.data_formats.timeline import build_timeline, log_variables

    log = pointmass_flight.log
    streams = dict(log.streams)
    # a variable in two streams, an empty column and a label
    streams["truth2"] = pd.DataFrame({"tether_force": 1.0, "blank": np.nan,
                                      "note": "x"}, index=log.streams["tether"].index[:50])
    log = FlightLog(streams=streams, site=log.site, system=log.system)
    got = log_variables(log)
    timeline = build_timeline(log)
    assert set(got) == set(timeline.values) | set(timeline.labels)
    assert got == {k: (k in timeline.values and timeline.available(k)) for k in got}
    assert got["truth2.tether_force"] and not got["blank"] and not got["note"]
    # asked for by its stream's key alone, the second stream's variable keeps that key
    only = build_timeline(log, variables=["truth2.tether_force"])
    assert set(only.values) == {"truth2.tether_force"}


def test_coarse_speed_search_without_anemometer(pointmass_flight):
    log = pointmass_flight.log
    no_anemometer = FlightLog(streams={k: v for k, v in log.streams.items()
                                       if k != "anemometer"}, site=log.site, system=log.system)
    res = _quiet_estimate(no_anemometer, smooth=False)
    init = res.summary["initialisation"]
    assert init["method"].startswith("coarse search")
    true_speed = float(pointmass_flight.truth["wind_speed_mean"].iloc[:3000].mean())
    # the chosen candidate is the grid point (1.5 m/s spacing) nearest the truth, or its
    # neighbour
    assert abs(init["speed"] - true_speed) <= 1.5 + 0.75


def test_passive_roll_is_observable_and_absent_from_a_point_mass(ground_result):
    # the point-mass simulator's kite has no bridle to roll in: the gravity_roll state
    # (prior 0.5 +- 0.5) must find that, with an uncertainty well below its prior's
    # (measured 0.002, std 0.007 here; 0.003-0.008 on the 20-min, 100 Hz logs of
    # docs/validation.md)
    frame = ground_result.to_frame()
    late = frame[frame["converged"]].iloc[-2000:]
    assert abs(late["gravity_roll"].mean()) < 0.1
    assert late["gravity_roll_std"].median() < 0.05
