"""The filter problem assembled from a log, and the state-space spec it is generated from."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from kitewind import model as km
from kitewind.data_formats.timeline import Timeline
from kitewind.estimation.problem import build_inputs, build_measurements
from kitewind.estimation.setups import SETUPS
from kitewind.model import spec


def _timeline(values: dict[str, np.ndarray], dt: float) -> Timeline:
    n = len(next(iter(values.values())))
    time = pd.date_range("2024-01-01", periods=n, freq=pd.Timedelta(seconds=dt), tz="UTC")
    return Timeline(time=time, rate=1.0 / dt, dt=dt, values=values)


def test_inputs_layout_and_derived_reel_acceleration():
    dt = 0.01
    t = np.arange(0, 20, dt)
    speed = 2.0 * np.sin(0.5 * t)
    length = 200 - 4.0 * np.cos(0.5 * t)
    steer = np.where(t < 1, np.nan, 0.2)
    tl = _timeline({"tether_length": length, "tether_reelout_speed": speed,
                    "steering_input": steer}, dt)
    u = build_inputs(tl, slice(0, t.size), mode="reel-speed")
    assert u.shape == (t.size, km.NU)
    assert np.all(u[:, km.U_MODE] == km.MODE_REEL_SPEED)
    np.testing.assert_array_equal(u[:, km.U_LENGTH], length)
    np.testing.assert_array_equal(u[:, km.U_REELOUT_SPEED], speed)
    # steering is an input: filled over the missing first second
    assert u[0, km.U_STEERING] == pytest.approx(0.2) and u[-1, km.U_STEERING] == 0.2
    inner = slice(100, -100)
    np.testing.assert_allclose(u[inner, km.U_REELOUT_ACCELERATION], np.cos(0.5 * t[inner]),
                               atol=0.01)
    # torque mode writes its mode; the winch torque passes through
    tl = _timeline({"tether_length": length, "winch_torque": np.full(t.size, 500.0)}, dt)
    ut = build_inputs(tl, slice(0, t.size), mode="torque")
    assert np.all(ut[:, km.U_MODE] == km.MODE_TORQUE) and np.all(ut[:, km.U_TORQUE] == 500.0)


def test_measurements_follow_the_spec_channel_order():
    n = 50
    tl = _timeline({"tether_elevation": np.full(n, 0.5), "airspeed": np.full(n, 20.0),
                    "tether_force": np.full(n, 900.0)}, 0.1)
    z = build_measurements(tl, slice(0, n), ("tether_elevation", "airspeed_squared"))
    assert z.shape == (n, spec.NZ)
    assert np.all(z[:, spec.Z_ELEVATION] == 0.5)
    assert np.all(z[:, spec.Z_AIRSPEED_SQUARED] == 400.0)  # the spec's "square" transform
    assert np.isnan(z[:, spec.Z_FORCE]).all()  # not in the used channels


def test_spec_generates_layout_setups_and_indices():
    assert spec.N_CORE == km.NX == 14
    assert km.STATE_NAMES[km.ICL] == "c_L" and km.STATE_NAMES[km.IW][0] == "wind_x"
    assert km.MEASUREMENT_NAMES[km.Z_FORCE] == "tether_force"
    assert km.ANGLE_MASK.sum() == 2
    assert set(SETUPS["ground"]) < set(SETUPS["airborne"]) < set(SETUPS["gps"])
    layout = spec.Layout(("airspeed_scale", "shear_exponent"))
    # optional states are appended in the spec's order, whatever the order asked for
    assert layout.names[spec.N_CORE:] == ("shear_exponent", "airspeed_scale")
    assert layout.index("veer") == -1 and layout.index("airspeed_scale") == spec.N_CORE + 1
    lo, hi = layout.bounds()
    assert lo[km.ICL] == pytest.approx(0.02) and np.isnan(lo[0])
    with pytest.raises(ValueError, match="unknown optional"):
        spec.Layout(("no_such_state",))


def test_every_state_of_the_spec_has_a_results_unit():
    """A results table read back and written again keeps every state column's unit (the
    data-format layer knows the spec's states without importing the estimator)."""
    from kitewind.data_formats.results import RESULT_UNITS
    from kitewind.estimation.results import RESULT_STATE_UNITS
    from kitewind.model import spec

    for state in spec.STATES:
        assert state.name in RESULT_UNITS, state.name
        assert RESULT_UNITS[state.name] == RESULT_STATE_UNITS[state.name]


def test_the_problem_reads_only_the_streams_it_declares(pointmass_flight):
    # estimate() lets go of every other timeline stream before it builds the problem
    # (a long log's memory), so building it from a timeline that holds only those must
    # give the same problem as from the whole timeline
    from kitewind.data_formats.timeline import build_timeline
    from kitewind.estimation.problem import build_problem, problem_streams
    from kitewind.estimation.setups import resolve_setup
    from kitewind.estimation.tuning import default_tuning
    from kitewind.model.spec import Layout

    log = pointmass_flight.log
    timeline = build_timeline(log, rate=20.0)
    available = {name for name in timeline.values if timeline.available(name)}
    for setup in ("ground", "airborne", "gps"):
        used = resolve_setup(setup, available).used
        keep = problem_streams(used)
        dropped = set(timeline.values) - keep
        assert dropped or setup == "gps"  # the ground setup's GPS, pitot, accelerometer
        pruned = timeline.select(keep)
        seg = slice(0, len(timeline.time))
        args = dict(used=used, mode="reel-speed", system=log.system,
                    tuning=default_tuning(log.system), layout=Layout())
        a, b = build_problem(timeline, seg, **args), build_problem(pruned, seg, **args)
        np.testing.assert_array_equal(a.u, b.u)
        np.testing.assert_array_equal(a.z, b.z)
        # handed over (``keep``), the timeline loses every other stream as it is read, and
        # the problem is the same
        handed = pruned.select(pruned.values)
        c = build_problem(handed, seg, keep=("tether_force",), **args)
        np.testing.assert_array_equal(a.u, c.u)
        np.testing.assert_array_equal(a.z, c.z)
        assert set(handed.values) == {"tether_force"}
        assert set(pruned.values) == keep & set(timeline.values)  # not the one handed over


def _kite_problem(flight, setup: str, seg: slice, **kwargs):
    """The simulated flight's timeline at 20 Hz and the filter problem of ``setup``."""
    from kitewind.data_formats.timeline import build_timeline
    from kitewind.estimation.problem import build_problem
    from kitewind.estimation.setups import resolve_setup
    from kitewind.estimation.tuning import default_tuning
    from kitewind.model.spec import Layout

    log = flight.log
    timeline = build_timeline(log, rate=20.0)
    available = {name for name in timeline.values if timeline.available(name)}
    used = resolve_setup(setup, available).used
    return timeline, build_problem(timeline, seg, used=used, mode="reel-speed",
                                   system=log.system, tuning=default_tuning(log.system),
                                   layout=Layout(), **kwargs)


def test_a_long_logs_inputs_are_float32_and_the_filter_widens_each_row(pointmass_flight):
    # a long log stores u in float32 (half the memory of 11 float64 columns); each column
    # is the float64 one rounded once, and the filter widens every row to float64 before
    # the model sees it, so it gives the bits it gives on those rounded values in float64
    from kitewind.estimation.srukf import run_filter
    from kitewind.model.spec import Layout

    log = pointmass_flight.log
    seg = slice(200, 1400)
    _, wide = _kite_problem(pointmass_flight, "ground", seg)
    _, narrow = _kite_problem(pointmass_flight, "ground", seg, dtype=np.float32)
    assert narrow.u.dtype == np.float32 and narrow.z.dtype == np.float32
    assert wide.u.dtype == np.float64
    np.testing.assert_array_equal(narrow.u, wide.u.astype(np.float32))
    assert narrow.head(50).u.dtype == np.float64  # the start-up's window

    from kitewind.estimation.startup import initial_state

    kw = narrow.filter_kwargs(alpha=1e-3, beta=2.0, kappa=0.0)
    x0 = initial_state(wide.full_z(), wide.u, wind=np.array([8.0, 0.0]), system=log.system,
                       dt=wide.dt, layout=Layout())
    S0 = np.diag(Layout().initial_std())
    a = run_filter(x0=x0, S0=S0, **kw, gate_probability=None)
    b = run_filter(x0=x0, S0=S0, **{**kw, "u": narrow.u.astype(np.float64)},
                   gate_probability=None)
    assert np.isfinite(a.x).all()
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.std, b.std)


def test_the_problem_stores_the_measured_channels_only(pointmass_flight):
    # a ground setup measures a few of the spec's channels: z holds those, and the spec's
    # layout is given back exactly where it is read (start-up, GPS velocity offset)
    from kitewind.estimation.startup import initial_state, start_rows
    from kitewind.model.spec import Layout

    log = pointmass_flight.log
    seg = slice(100, 2100)
    for setup in ("ground", "gps"):
        timeline, pr = _kite_problem(pointmass_flight, setup, seg)
        measured = [j for j, ch in enumerate(spec.CHANNELS) if ch.name in pr.used]
        assert pr.z_columns.tolist() == measured and pr.z.shape == (2000, len(measured))
        full = build_measurements(timeline, seg, pr.used)
        np.testing.assert_array_equal(pr.full_z(), full)
        np.testing.assert_array_equal(pr.full_z(7), full[:7])
        absent = next(j for j in range(spec.NZ) if j not in measured)
        assert np.isnan(pr.channel(absent)).all()
        np.testing.assert_array_equal(pr.channel(spec.Z_ELEVATION), full[:, spec.Z_ELEVATION])
        np.testing.assert_array_equal(pr.channel(spec.Z_GPS_VELOCITY),
                                      full[:, spec.Z_GPS_VELOCITY])
        cols, which = pr.positions(absent)
        assert cols.size == which.size == 0
        cols, which = pr.positions(spec.Z_GPS_VELOCITY)
        if setup == "gps":
            assert which.tolist() == [0, 1, 2]
            np.testing.assert_array_equal(pr.z[:, cols], full[:, spec.Z_GPS_VELOCITY])
        else:
            assert which.size == 0
        # the start-up's rows give the state the whole matrix gives
        args = dict(wind=np.array([8.0, 0.0]), system=log.system, dt=pr.dt, layout=Layout(),
                    p=pr.p)
        rows = start_rows(pr)
        assert rows < pr.n_steps
        np.testing.assert_array_equal(initial_state(pr.full_z(rows), pr.u, **args),
                                      initial_state(full, pr.u, **args))
        # angles that start sparse (one sample in 30): the first 5 reach past the window
        import dataclasses

        z = pr.z.copy()
        for j in (spec.Z_ELEVATION, spec.Z_AZIMUTH):
            col = z[:, pr.positions(j)[0][0]]
            col[:300][np.arange(300) % 30 != 0] = np.nan
        sparse = dataclasses.replace(pr, z=z)
        rows = start_rows(sparse)
        assert rows > 4 * 30
        np.testing.assert_array_equal(initial_state(sparse.full_z(rows), pr.u, **args),
                                      initial_state(sparse.full_z(), pr.u, **args))


def test_the_anemometer_input_is_a_centred_moving_mean():
    # O(n) cumulative sums, the same centred, edge-padded mean as the short input windows
    from kitewind.estimation.problem import _moving_mean, _smooth

    x = np.random.default_rng(0).normal(8.0, 1.0, 5001)
    for window in (1, 2, 7, 1200):
        np.testing.assert_allclose(_moving_mean(x, window), _smooth(x, window), atol=1e-9)
    step = np.r_[np.full(100, 6.0), np.full(100, 10.0)]
    mean = _moving_mean(step, 20)
    assert mean[0] == pytest.approx(6.0) and mean[-1] == pytest.approx(10.0)
    assert mean[100] == pytest.approx(8.0)  # centred: half of each side
