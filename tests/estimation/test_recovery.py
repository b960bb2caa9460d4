"""A filter that loses the kite is restarted (kitewind.estimation.recovery)."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest

import kitewind.estimation.estimator as est
from kitewind.estimation import estimate, recovery
from kitewind.model import spec

RATE = 20.0
NX = spec.Layout().n


def test_first_lost_finds_the_first_runaway_row():
    std = np.ones((50, NX), dtype=np.float32)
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
        return estimate(log, rate=RATE, setup="ground", **kw)


def _lose_at(monkeypatch, *seconds: float) -> None:
    """Make the filter report a lost kite at ``seconds`` of the flying part, in turn: each
    on the run that reaches it (a run of the rest of the flight, not a kept part run
    again alone)."""
    real = est._run
    real_part = recovery.part
    todo = [int(round(t * RATE)) for t in seconds]
    state = {"offset": 0, "rerun": False}

    def part(problem, start, stop=None):
        if stop is None:  # a restart: the rest of the flight from ``start``
            state["offset"] = start
        return real_part(problem, start, stop)

    def run(x0, S0, problem, **kw):
        out = real(x0, S0, problem, **kw)
        if state["rerun"]:  # the kept part, run again alone
            state["rerun"] = False
            return out
        if todo and 0 <= todo[0] - state["offset"] < problem.n_steps:
            out["lost"] = todo.pop(0) - state["offset"]
            state["rerun"] = out["lost"] - int(round(recovery.LOST_BEFORE_S * RATE)) \
                > kw["n_burn"] + 1
        return out

    monkeypatch.setattr(est, "_run", run)
    monkeypatch.setattr(recovery, "part", part)


def _seconds(res, key: str) -> list[float]:
    t0 = pd.Timestamp(res.summary["flying"]["start"])
    return [(pd.Timestamp(r[key]) - t0).total_seconds() if r[key] else None
            for r in res.summary["restarts"]]


def _times(frame: pd.DataFrame, res) -> np.ndarray:
    t0 = pd.Timestamp(res.summary["flying"]["start"])
    return (pd.DatetimeIndex(frame["time"]) - t0).total_seconds().to_numpy()


@pytest.fixture(scope="module")
def healthy(pointmass_flight):
    return _estimate(pointmass_flight.log, smooth=True)


def test_a_healthy_run_is_not_restarted(healthy):
    assert healthy.summary["restarts"] == []


def test_a_lost_filter_is_restarted_after_a_gap(pointmass_flight, healthy, monkeypatch):
    """A loss reported at 200 s of the flying part: the rows before the gap are a run of
    their own, the gap has no estimate, and the restarted run converges again on the same
    wind."""
    _lose_at(monkeypatch, 200.0)
    res = _estimate(pointmass_flight.log, smooth=True)
    assert _seconds(res, "lost") == [pytest.approx(200.0)]
    assert _seconds(res, "dropped_from") == [pytest.approx(200.0 - recovery.LOST_BEFORE_S)]
    restarted = 200.0 + recovery.RESTART_AFTER_S
    assert _seconds(res, "restarted") == [pytest.approx(restarted)]
    frame = res.to_frame()
    t = _times(frame, res)
    gap = (t >= 200.0 - recovery.LOST_BEFORE_S) & (t < restarted)
    assert np.isnan(frame.loc[gap, "wind_x"]).all()
    assert not frame.loc[gap, "converged"].any()
    burn = (t >= restarted) & (t < restarted + recovery.RESTART_BURN_IN_S)
    assert not frame.loc[burn, "converged"].any()
    # the restarted part converges again, on the wind of the run that was not restarted
    late = t > restarted + recovery.RESTART_BURN_IN_S
    ok = frame["converged"].to_numpy() & late
    assert ok.sum() > 0.5 * late.sum()
    ref = healthy.to_frame()
    ref_ok = ref["converged"].to_numpy() & late
    assert abs(frame["wind_speed"][ok].mean() - ref["wind_speed"][ref_ok].mean()) < 0.2
    # the part before the gap was smoothed alone: at its last row the smoothed estimate is
    # the filter's (a smoother that had run on into the lost part would differ there)
    before = np.flatnonzero(t < 200.0 - recovery.LOST_BEFORE_S)
    last = before[-1]
    filt = res.to_frame(which="filter")
    np.testing.assert_allclose(frame["wind_x"].iloc[last], filt["wind_x"].iloc[last],
                               rtol=0, atol=1e-12)
    assert frame["wind_x"].iloc[last - 200] != filt["wind_x"].iloc[last - 200]
    # and its forward filter is the healthy run's
    np.testing.assert_array_equal(filt["wind_x"].to_numpy()[before],
                                  healthy.to_frame(which="filter")["wind_x"].to_numpy()[before])
    # the counts: one accepted or rejected sample per degree of freedom used, none twice
    used = int(np.nansum(res.dof))
    assert sum(res.summary["accepted"].values()) + sum(res.summary["rejected"].values()) \
        == used
    assert res.summary["burn_in_s"] == healthy.summary["burn_in_s"]


@pytest.mark.parametrize("smooth,keep_filter", [(False, True), (True, False)])
def test_restarts_without_the_smoother_or_the_filter_rows(pointmass_flight, monkeypatch,
                                                          smooth, keep_filter):
    _lose_at(monkeypatch, 200.0)
    res = _estimate(pointmass_flight.log, smooth=smooth, keep_filter=keep_filter)
    assert _seconds(res, "restarted") == [pytest.approx(200.0 + recovery.RESTART_AFTER_S)]
    used = int(np.nansum(res.dof))
    assert sum(res.summary["accepted"].values()) + sum(res.summary["rejected"].values()) \
        == used
    frame = res.to_frame()
    t = _times(frame, res)
    assert np.isnan(frame.loc[(t >= 190.0) & (t < 210.0), "wind_x"]).all()
    assert frame["converged"].to_numpy()[t > 260.0].mean() > 0.5


def test_two_losses_and_one_within_the_burn_in(pointmass_flight, monkeypatch):
    """A loss at 60 s, within the first burn-in (120 s): nothing before it is kept, and the
    restart gets the full burn-in again; a second loss at 300 s gets the short one."""
    _lose_at(monkeypatch, 60.0, 300.0)
    res = _estimate(pointmass_flight.log, smooth=True)
    assert _seconds(res, "lost") == [pytest.approx(60.0), pytest.approx(300.0)]
    assert _seconds(res, "dropped_from") == [pytest.approx(0.0), pytest.approx(290.0)]
    frame = res.to_frame()
    t = _times(frame, res)
    assert np.isnan(frame.loc[t < 70.0, "wind_x"]).all()
    conv = frame["converged"].to_numpy()
    # the first restart (70 s) ran the flight's full burn-in, flagged
    assert not conv[(t >= 70.0) & (t < 70.0 + res.summary["burn_in_s"])].any()
    assert np.isnan(frame.loc[(t >= 290.0) & (t < 310.0), "wind_x"]).all()
    assert not conv[(t >= 310.0) & (t < 310.0 + recovery.RESTART_BURN_IN_S)].any()
    assert conv[t > 350.0].mean() > 0.5


def test_a_filter_lost_near_the_end_is_not_restarted(pointmass_flight, healthy,
                                                     monkeypatch):
    end_s = healthy.summary["steps"] / RATE  # of the flying part
    _lose_at(monkeypatch, end_s - 15.0)
    res = _estimate(pointmass_flight.log, smooth=True)
    (r,) = res.summary["restarts"]
    assert r["restarted"] is None
    frame = res.to_frame()
    after = pd.DatetimeIndex(frame["time"]) >= pd.Timestamp(r["dropped_from"])
    assert after.sum() > 0 and np.isnan(frame.loc[after, "wind_x"]).all()
    assert res.summary["converged_share"] > 0.5


def test_restart_state_keeps_the_slow_states_and_refits_the_kinematics(pointmass_flight,
                                                                       monkeypatch):
    seen = {}
    real = est._run

    def grab(x0, S0, problem, **kw):
        seen.setdefault("problem", problem)
        seen.setdefault("x0", x0)
        return real(x0, S0, problem, **kw)

    monkeypatch.setattr(est, "_run", grab)
    _estimate(pointmass_flight.log, smooth=False)
    problem, x0 = seen["problem"], seen["x0"]
    layout = problem.layout
    slow = np.full(layout.n, np.nan)
    slow[spec.I_WIND] = [3.0, -2.0]
    slow[spec.I_CL] = 0.55
    slow[spec.I_POSITION] = 1e6  # never taken: the kinematics are fitted afresh
    q = recovery.restart_state(recovery.part(problem, 2000), slow,
                               system=pointmass_flight.log.system, fallback=x0)
    np.testing.assert_array_equal(q[spec.I_WIND], [3.0, -2.0])
    assert q[spec.I_CL] == 0.55
    assert q[spec.I_CD] == x0[spec.I_CD]  # not finite in slow: from the fallback
    r = np.linalg.norm(q[spec.I_POSITION])
    assert 50.0 < r < 1000.0
