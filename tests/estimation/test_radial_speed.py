"""The wing's radial-speed offset about the drum (``radial_speed_offset``): when it is a
state, and that the GPS velocity observes it on the Kitepower topology."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

from kitewind.data_formats.systems import load_system
from kitewind.estimation import estimate


def _quiet(log, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return estimate(log, **kw)


def test_state_only_with_gps_velocity_and_a_control_unit(pointmass_flight):
    log = pointmass_flight.log
    short = log.between(log.start, log.start + pd.Timedelta("3min"))
    kcu = load_system("kitepower-v3")
    assert "radial_speed_offset" in _quiet(short, setup="gps", system=kcu, smooth=False,
                                           rate=20.0).summary["state_layout"]
    # no GPS velocity to observe it; no suspended control unit (the EK30) to make it
    for kw in ({"setup": "ground", "system": kcu}, {"setup": "airborne", "system": kcu},
               {"setup": "gps"}):
        layout = _quiet(short, smooth=False, rate=20.0, **kw).summary["state_layout"]
        assert "radial_speed_offset" not in layout, kw
    forced = _quiet(short, setup="gps", smooth=False, rate=20.0, radial_speed_offset=True)
    assert "radial_speed_offset" in forced.summary["state_layout"]


def test_gps_velocity_observes_the_wing_swinging_about_its_control_unit():
    # rigid-body Kitepower topology at 7 m/s: the wing's speed away from the station minus
    # the drum's is 0.43 m/s RMS (the control unit's pendulum below the wing)
    from kitewind.simulation.api import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = simulate("steady", fidelity="rigid", system="kitepower-v3", duration=300.0,
                       seed=1, wind_speed=7.0)
    truth = sim.truth
    res = _quiet(sim.log, setup="gps")
    est = res.to_frame().set_index("time")
    dt = np.median(np.diff(truth.index.asi8)) / 1e9
    true_offset = pd.Series(np.gradient(truth["kite_distance"].to_numpy(), dt)
                            - truth["tether_reelout_speed"].to_numpy(), index=truth.index)
    true_offset = true_offset.reindex(est.index, method="nearest")
    ok = est["converged"].to_numpy(bool)
    assert ok.mean() > 0.4
    assert true_offset[ok].std() > 0.3
    # measured 0.87 (smoother), 0.81 (filter); residual 0.21 m/s RMS
    assert np.corrcoef(est["radial_speed_offset"][ok], true_offset[ok])[0, 1] > 0.7
    assert (est["radial_speed_offset"][ok] - true_offset[ok]).std() < 0.3
