"""A filter that loses the kite is restarted (kitewind.estimation.recovery)."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest

from kitewind.estimation import estimate, recovery
from kitewind.model import spec

NX = spec.Layout().n

RATE = 20.0


def test_first_lost_finds_the_first_runaway_row():
    std = np.ones((50, NX))
    assert recovery.first_lost(std) is None
    std[30, spec.I_POSITION.start + 2] = 2e3
    std[40, spec.I_VELOCITY.start] = 1e9
    assert recovery.first_lost(std) == 30
    std[30] = 1.0
    assert recovery.first_lost(std) == 40
    std[12, spec.I_VELOCITY.start + 1] = np.nan
    assert recovery.first_lost(std) == 12
    # a large wind or coefficient std is not a lost kite
    ok = np.ones((5, NX))
    ok[:, spec.I_WIND] = 1e3
    assert recovery.first_lost(ok) is None
    assert recovery.first_lost(np.ones((0, NX))) is None


def _estimate(log, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return estimate(log, rate=RATE, setup="ground", smooth=True, **kw)


@pytest.fixture(scope="module")
def healthy(pointmass_flight):
    return _estimate(pointmass_flight.log)


def test_a_healthy_run_is_not_restarted(healthy):
    assert healthy.summary["restarts"] == []


def test_a_lost_filter_is_restarted_after_a_gap(pointmass_flight, healthy, monkeypatch):
    """The loss is declared at 200 s of the flying part (the first time only): the rows
    before the gap are a run of their own, the gap has no estimate, and the restarted
    run converges again on the same wind."""
    calls = []
    real = recovery.first_lost

    def lost_once(std):
        calls.append(len(std))
        if len(calls) == 1:
            return int(200.0 * RATE)
        return real(std)

    monkeypatch.setattr(recovery, "first_lost", lost_once)
    res = _estimate(pointmass_flight.log)
    (r,) = res.summary["restarts"]
    t0 = pd.Timestamp(res.summary["flying"]["start"])
    seconds = {k: (pd.Timestamp(v) - t0).total_seconds() for k, v in r.items()}
    assert seconds["lost"] == pytest.approx(200.0)
    assert seconds["dropped_from"] == pytest.approx(200.0 - recovery.LOST_BEFORE_S)
    assert seconds["restarted"] == pytest.approx(200.0 + recovery.RESTART_AFTER_S)
    frame = res.to_frame()
    t = (pd.DatetimeIndex(frame["time"]) - t0).total_seconds().to_numpy()
    gap = (t >= seconds["dropped_from"]) & (t < seconds["restarted"])
    assert np.isnan(frame.loc[gap, "wind_x"]).all()
    assert not frame.loc[gap, "converged"].any()
    burn = (t >= seconds["restarted"]) & (t < seconds["restarted"]
                                           + recovery.RESTART_BURN_IN_S)
    assert not frame.loc[burn, "converged"].any()
    # the restarted part converges again, on the wind of the run that was not restarted
    late = t > seconds["restarted"] + recovery.RESTART_BURN_IN_S
    ok = frame["converged"].to_numpy() & late
    assert ok.sum() > 0.5 * late.sum()
    ref = healthy.to_frame()
    ref_ok = ref["converged"].to_numpy() & late
    assert abs(frame["wind_speed"][ok].mean() - ref["wind_speed"][ref_ok].mean()) < 0.2
    # before the gap the forward filter is the healthy run's, to the bit
    before = t < seconds["dropped_from"]
    f_new = res.to_frame(which="filter")["wind_x"].to_numpy()[before]
    f_ref = healthy.to_frame(which="filter")["wind_x"].to_numpy()[before]
    np.testing.assert_array_equal(f_new, f_ref)


def test_a_filter_lost_near_the_end_is_not_restarted(pointmass_flight, monkeypatch):
    n_end = {}
    real = recovery.first_lost

    def lost_late(std):
        if not n_end:
            n_end["n"] = len(std)
            return len(std) - int(5.0 * RATE)
        return real(std)

    monkeypatch.setattr(recovery, "first_lost", lost_late)
    res = _estimate(pointmass_flight.log)
    (r,) = res.summary["restarts"]
    assert r["restarted"] is None
    frame = res.to_frame()
    t0 = pd.Timestamp(r["dropped_from"])
    after = pd.DatetimeIndex(frame["time"]) >= t0
    assert after.sum() > 0 and np.isnan(frame.loc[after, "wind_x"]).all()
    assert res.summary["converged_share"] > 0.5

