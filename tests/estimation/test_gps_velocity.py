"""The GPS velocity's constant offset from its own track (``estimation.gps_velocity``)."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest

from kitewind.estimation import estimate
from kitewind.estimation.gps_velocity import velocity_bias


def _track(seconds=1800.0, rate=10.0, bias=(0.0, 0.0, 0.0), seed=0, pos_noise=3.0,
           vel_noise=1.0):
    """A figure-eight on a drifting sphere: position and velocity with white noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * rate)) / rate
    w = 2 * np.pi / 20.0
    p = np.column_stack([250 + 30 * np.sin(w * t / 4) + 5 * np.sin(w * t),
                         60 * np.sin(w * t), 180 + 20 * np.sin(w * t * 2)])
    v = np.column_stack([30 * w / 4 * np.cos(w * t / 4) + 5 * w * np.cos(w * t),
                         60 * w * np.cos(w * t), 40 * w * np.cos(w * t * 2)])
    p = p + pos_noise * rng.standard_normal(p.shape)
    v = v + np.asarray(bias) + vel_noise * rng.standard_normal(v.shape)
    return p, v, 1.0 / rate


def test_recovers_an_offset_and_leaves_a_consistent_velocity_alone():
    p, v, dt = _track(bias=(0.3, -0.1, 0.0))
    vb = velocity_bias(p, v, dt)
    assert vb.windows == 30
    # white 1 m/s velocity noise at 10 Hz: 0.011 m/s standard error over 30 windows
    assert np.all(vb.standard_error < 0.02)
    assert np.allclose(vb.bias, [0.3, -0.1, 0.0], atol=4 * vb.standard_error)
    assert vb.applied[0] == vb.bias[0] and vb.applied[1] == vb.bias[1]
    assert vb.applied[2] == 0.0  # not significant
    clean = velocity_bias(*_track())
    assert np.all(clean.applied == 0.0)
    assert np.all(np.abs(clean.bias) < 4 * clean.standard_error)


def test_a_slower_gps_on_the_filter_clock_and_gaps():
    p, v, dt = _track(bias=(0.3, 0.0, 0.0), rate=100.0, seconds=900.0)
    slow = np.full(p.shape, np.nan)
    slow_v = np.full(v.shape, np.nan)
    slow[::10], slow_v[::10] = p[::10], v[::10]  # a 10 Hz GPS on a 100 Hz clock
    vb = velocity_bias(slow, slow_v, dt)
    assert vb.windows == 15
    assert vb.bias[0] == pytest.approx(0.3, abs=4 * vb.standard_error[0])
    # a gap over one second drops its window
    slow[int(130 / dt):int(132 / dt)] = np.nan
    assert velocity_bias(slow, slow_v, dt).windows == 14
    # too short a log: no estimate, nothing applied
    short = velocity_bias(slow[:int(150 / dt)], slow_v[:int(150 / dt)], dt)
    assert np.isnan(short.bias).all() and np.all(short.applied == 0.0)
    with pytest.raises(ValueError, match="shape"):
        velocity_bias(p[:, :2], v[:, :2], dt)
    with pytest.raises(ValueError, match="dt"):
        velocity_bias(p, v, 0.0)


def _quiet(log, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return estimate(log, **kw)


def test_the_estimator_subtracts_an_offset_the_log_has(pointmass_flight):
    from dataclasses import replace

    log = pointmass_flight.log
    clean = _quiet(log, setup="gps", smooth=False)
    gps = log.streams["gps"].copy()
    gps["gps_velocity_x"] = gps["gps_velocity_x"] + 0.4
    biased_log = replace(log, streams={**log.streams, "gps": gps})
    fixed = _quiet(biased_log, setup="gps", smooth=False)
    kept = _quiet(biased_log, setup="gps", smooth=False, gps_velocity_bias=False)
    info = fixed.summary["gps_velocity_bias"]
    assert clean.summary["gps_velocity_bias"]["applied_m_s"] == [0.0, 0.0, 0.0]
    assert info["applied_m_s"][0] == pytest.approx(0.4, abs=0.05)
    assert info["subtracted"] and not kept.summary["gps_velocity_bias"]["subtracted"]
    assert kept.summary["gps_velocity_bias"]["bias_m_s"] == info["bias_m_s"]

    def wind(res):
        f = res.to_frame()
        f = f[f["converged"]]
        return f[["wind_x", "wind_y"]].mean().to_numpy()

    # the offset moves the wind; subtracted, the wind is the clean log's
    moved = np.linalg.norm(wind(kept) - wind(clean))
    left = np.linalg.norm(wind(fixed) - wind(clean))
    assert left < 0.3 * moved
    assert _quiet(log, setup="ground", smooth=False).summary["gps_velocity_bias"] is None


def test_the_real_flight_velocity_reads_more_than_its_track(kitepower_folder):
    from kitewind.data_formats import read_log
    from kitewind.data_formats.timeline import build_timeline

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        log = read_log(kitepower_folder)
    tl = build_timeline(log)
    p = np.column_stack([tl.values[f"gps_position_{a}"] for a in "xyz"])
    v = np.column_stack([tl.values[f"gps_velocity_{a}"] for a in "xyz"])
    vb = velocity_bias(p, v, 1.0 / tl.rate)
    # measured: (+0.293, +0.015, -0.038) +- 0.005-0.006 m/s over 189 one-minute windows
    assert vb.windows > 160
    assert vb.bias[0] == pytest.approx(0.29, abs=0.03)
    assert abs(vb.bias[1]) < 0.05 and abs(vb.bias[2]) < 0.05
    assert vb.applied[0] == vb.bias[0]
    assert pd.notna(vb.standard_error).all()
