"""Rigid-body simulator: flight at 5-12 m/s, power, reproducibility, energy, sag, symmetry."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from rigid_helpers import hold_at_tension

from kitewind.simulation.rigid import (
    ControllerConfig,
    RigidKiteConfig,
    RigidSimulator,
    default_aero_table,
    simulate_rigid,
)
from kitewind.simulation.rigid import dynamics as d
from kitewind.simulation.truth import RAW_COLUMNS
from kitewind.simulation.wind import WindField

FLIGHT_SECONDS = 360.0
#: A shorter reel-out than the default so that two full cycles fit into the test flight.
CONTROLLER = ControllerConfig(length_min=200.0, length_max=270.0)


def _cycles(raw: pd.DataFrame) -> list[tuple[int, int]]:
    """Index ranges from one reel-out start to the next."""
    phase = raw["phase"].to_numpy()
    ro = phase == "reel-out"
    starts = np.flatnonzero(ro[1:] & ~ro[:-1]) + 1
    return list(zip(starts[:-1], starts[1:], strict=True))


@pytest.fixture(scope="module", params=[5.0, 7.0, 10.0, 12.0], ids=lambda v: f"{v:g}mps")
def flight(request):
    wind = WindField(speed=request.param, direction=math.radians(270.0),
                     x_axis_azimuth=math.pi / 2, turbulence_intensity=0.05, seed=11)
    return request.param, simulate_rigid(wind, duration=FLIGHT_SECONDS, controller=CONTROLLER)


def test_flies_without_ground_contact_or_slack(flight):
    speed, raw = flight
    assert set(RAW_COLUMNS) <= set(raw.columns)
    assert len(raw) == int(FLIGHT_SECONDS * 100) + 1
    assert raw["position_z"].min() > 20.0, speed
    for line in ("tether_force_main", "tether_force_left", "tether_force_right"):
        assert raw[line].min() > 10.0, (speed, line)  # taut, with a margin
    # the kite flies downwind of the station (wind from the west: +x is east)
    assert raw["position_x"].min() > 0.0
    # a pumping cycle: reel-out and reel-in both happen, the length goes up and down
    phases = set(raw["phase"])
    assert {"reel-out", "reel-in", "transition"} <= phases, phases
    length = raw["tether_length"]
    high = np.flatnonzero(length.to_numpy() > 265.0)
    assert high.size, length.max()
    assert length.iloc[high[0]:].min() < 215.0


def test_records_the_coefficients_the_wing_flew(flight, assert_flown_coefficients):
    _, raw = flight
    assert_flown_coefficients(raw, default_aero_table(), every=251)


def test_mean_power_over_full_cycles_is_positive(flight):
    speed, raw = flight
    cycles = _cycles(raw)
    assert cycles, f"no full cycle at {speed} m/s"
    power = raw["mechanical_power"].to_numpy()
    for a, b in cycles:
        assert power[a:b].mean() > 0.0, (speed, a, b)
    # reel-out produces, reel-in consumes less
    ro = raw["phase"] == "reel-out"
    assert power[ro.to_numpy()].mean() > 0 > power[(raw["phase"] == "reel-in").to_numpy()].mean()


def test_ground_angles_show_sag_and_lag(flight):
    speed, raw = flight
    r = np.sqrt(raw["position_x"] ** 2 + raw["position_y"] ** 2 + raw["position_z"] ** 2)
    kite_elevation = np.arcsin(raw["position_z"] / r)
    sag = kite_elevation - raw["tether_elevation"]
    # the line leaves the ground below the kite (sag) ...
    assert sag.median() > 0.0
    # ... and more so at low tension (reel-in) than at high tension (reel-out)
    ro = raw["phase"] == "reel-out"
    ri = raw["phase"] == "reel-in"
    assert sag[ri].median() > sag[ro].median()


def test_same_seed_same_log_and_different_seed_differs():
    from kitewind.simulation.api import simulate

    a = simulate("steady", fidelity="rigid", duration=15.0, seed=3)
    b = simulate("steady", fidelity="rigid", duration=15.0, seed=3)
    c = simulate("steady", fidelity="rigid", duration=15.0, seed=4)
    assert set(a.log.streams) == set(b.log.streams)
    for name in a.log.streams:
        pd.testing.assert_frame_equal(a.log[name], b.log[name])
    pd.testing.assert_frame_equal(a.truth, b.truth)
    assert not np.allclose(a.log["tether"]["tether_force"], c.log["tether"]["tether_force"])


def _conservative(dt: float) -> tuple[float, float]:
    """Kite on three locked lines in vacuum, no damping: relative energy error over 3 s."""
    wind = WindField(speed=0.0, turbulence_intensity=0.0)
    sim = RigidSimulator(wind, start_length=200.0, config=RigidKiteConfig(time_step=dt))
    P = sim.P
    P[d.P_AERO] = 0.0
    P[d.P_TDRAG] = 0.0
    P[d.P_TDAMP] = 0.0
    P[d.P_MODE] = 2
    P[d.P_CMODE] = 2
    n = sim.n
    R = sim.rotation()
    vg = R @ sim.y[3:6]
    v = vg / np.linalg.norm(vg) * 12.0
    sim.y[3:6] = R.T @ v
    sim.y[10:13] = (0.2, -0.1, 0.3)
    for j in range(3):
        for i in range(1, n):
            o = d.node_index(n, j, i)
            sim.y[o + 3:o + 6] = v * i / n
    e0 = sim.energy()
    errors = []
    for _ in range(300):
        sim.advance(1)
        errors.append(abs(sim.energy() - e0) / e0)
    return max(errors), e0


def test_energy_conserved_without_drag_wind_and_motors():
    fine, e0 = _conservative(2.5e-4)
    coarse, _ = _conservative(1e-3)
    assert e0 > 1000.0
    assert fine < 2e-4
    # the error is the integrator's: it shrinks at least 16x for a 4x smaller step
    assert coarse / fine > 16.0


def test_material_damping_dissipates_energy():
    wind = WindField(speed=0.0, turbulence_intensity=0.0)
    sim = RigidSimulator(wind, start_length=200.0)
    P = sim.P
    P[d.P_AERO] = 0.0
    P[d.P_TDRAG] = 0.0
    P[d.P_MODE] = 2
    P[d.P_CMODE] = 2
    e0 = sim.energy()
    sim.advance(300)
    assert sim.energy() < e0 * 0.999


@pytest.mark.parametrize("tension", [300.0, 1000.0, 3000.0])
def test_sag_matches_catenary_and_grows_as_tension_falls(tension):
    """Kite held fixed in still air, main drum at constant tension: the angle between the
    first element and the chord is the parabolic catenary's ``mu g L cos(theta) / 2T``
    (times ``1 - 1/n`` for the chord of the first of ``n`` elements). The simulated ground
    sensor reads the line's tangent at the drum exit: the catenary's angle without that
    factor, which is what the estimator's line model predicts."""
    from kitewind.simulation.rigid.simulator import _ground_tangent

    wind = WindField(speed=0.0, turbulence_intensity=0.0)
    sim = RigidSimulator(wind, start_length=200.0)
    hold_at_tension(sim, tension)
    P = sim.P
    sim.advance(2000)
    angles, sensed = [], []
    for _ in range(200):
        sim.advance(5)
        line = sim.line_positions()[0]
        first = line[1] - line[0]
        chord = line[-1] - line[0]
        tangent = _ground_tangent(sim.y, d.node_index(sim.n, 0, 1), d.node_index(sim.n, 0, 2))
        el = math.atan2(chord[2], math.hypot(chord[0], chord[1]))
        angles.append(el - math.atan2(first[2], math.hypot(first[0], first[1])))
        sensed.append(el - math.atan2(tangent[2], math.hypot(tangent[0], tangent[1])))
    sag = float(np.mean(angles))
    line = sim.line_positions()[0]
    chord = line[-1] - line[0]
    theta = math.atan2(chord[2], math.hypot(chord[0], chord[1]))
    mu = P[d.P_LINE + d.L_MU]
    length = sim.y[d.drum_index(sim.n, 0)]
    expected = mu * 9.81 * length * math.cos(theta) / (2 * tension) * (1 - 1 / sim.n)
    assert sim.diag[d.D_T0] == pytest.approx(tension, rel=0.02)
    assert sag == pytest.approx(expected, rel=0.05)
    # and the sag is larger at lower tension (monotone in 1/T)
    assert sag * tension == pytest.approx(expected * tension, rel=0.05)
    # the ground sensor: the tangent, n / (n - 1) of the first element's angle
    assert float(np.mean(sensed)) == pytest.approx(expected / (1 - 1 / sim.n), rel=0.05)


@pytest.mark.parametrize(("elevation", "tension"), [(70.0, 600.0), (50.0, 1500.0)])
def test_drag_sag_in_a_sheared_wind_matches_the_line_model(elevation, tension):
    """Kite held fixed in a steady power-law wind (alpha = 1/7), main drum at constant
    tension: the ground sensor's turn from the chord, almost all of it the line's drag
    (9.6 deg at 70 deg elevation and 600 N), is the estimator's quasi-static line turn to
    3 %. The first segment's drag must see the wind at its middle: with the mean of its
    nodes' winds (none at the drum exit) the simulated turn was 7-9 % smaller."""
    from kitewind.model import pointmass as pm
    from kitewind.model import spec
    from kitewind.simulation.rigid.simulator import _ground_tangent

    wind = WindField(speed=11.0, direction=math.radians(270.0), x_axis_azimuth=math.pi / 2,
                     turbulence_intensity=0.0, shear="power", shear_exponent=1 / 7)
    sim = RigidSimulator(wind, start_length=300.0, controller=ControllerConfig(
        elevation=math.radians(elevation - 4.0)))  # the start is 4 deg above it
    hold_at_tension(sim, tension)
    P = sim.P
    sim.y[3:6] = 0.0  # the fixed kite at rest (the start is flying crosswind)
    sim.y[10:13] = 0.0
    sim.advance(3000)
    turns, tensions = [], []
    for _ in range(50):
        sim.advance(5)
        end = sim.line_positions()[0][-1]
        tangent = _ground_tangent(sim.y, d.node_index(sim.n, 0, 1), d.node_index(sim.n, 0, 2))
        turns.append(math.atan2(tangent[2], math.hypot(tangent[0], tangent[1]))
                     - math.atan2(end[2], math.hypot(end[0], end[1])))
        tensions.append(sim.diag[d.D_T0])
    assert math.degrees(math.asin(end[2] / np.linalg.norm(end))) == pytest.approx(
        elevation, abs=1.0)
    layout = spec.Layout(())
    p = pm.pack_parameters(sim.config.system, layout=layout, angle_model="line")
    pm.set_line_shear(p, 1 / 7)
    q = np.zeros(spec.N_CORE)
    q[pm.IX] = end
    q[pm.IW] = wind.mean_velocity(0.0, end[2])[0][:2]
    q[pm.ICL], q[pm.ICD] = 0.8, 0.2
    u = pm.input_vector(length=float(np.linalg.norm(end)))
    u[pm.U_ANGLE_TENSION] = float(np.mean(tensions))
    model = pm._line_turn_full(q, u, u[pm.U_ANGLE_TENSION], p)[0]
    weight_only = P[d.P_LINE + d.L_MU] * 9.81 * np.linalg.norm(end) / (2 * tension)
    assert abs(float(np.mean(turns))) > 3 * weight_only  # the drag's sag, not the weight's
    assert float(np.mean(turns)) == pytest.approx(model, rel=0.03)


def test_aero_table_symmetric_in_sideslip_and_steering():
    tab = default_aero_table()
    rng = np.random.default_rng(0)
    odd = (2, 3, 5)  # C_Y, C_l, C_n
    for _ in range(200):
        alpha = rng.uniform(-0.5, 1.0)
        beta = rng.uniform(-0.6, 0.6)
        u = rng.uniform(-1, 1)
        p = rng.uniform(0, 1)
        c = tab.coefficients(alpha, beta, steering=u, depower=p)
        m = tab.coefficients(alpha, -beta, steering=-u, depower=p)
        for k in range(6):
            if k in odd:
                assert c[k] == pytest.approx(-m[k], abs=1e-12)
            else:
                assert c[k] == pytest.approx(m[k], abs=1e-12)
    # the grid itself is symmetric, and the table is not trivially zero
    assert np.allclose(tab.beta, -tab.beta[::-1])
    assert tab.coefficients(0.2, 0.0)[0] > 0.5
    assert tab.coefficients(0.2, 0.2)[5] > 0.0  # weathercock stability


def test_positive_steering_turns_right():
    """``u > 0`` lengthens the left line and turns the kite to its right (heading ``psi``
    grows, the controller's convention)."""
    wind = WindField(speed=8.0, turbulence_intensity=0.0)
    rates = []
    for u in (0.5, -0.5):
        sim = RigidSimulator(wind)
        c = sim.controller
        psis = []
        for k in range(200):
            c.out.steering = u if k > 50 else 0.0
            sim._set_controls()
            sim.advance(1)
            phi, theta, psi = c.sphere(sim.y[0:3], sim.rotation()[:, 0])
            psis.append(psi)
        rates.append(np.mean(np.diff(np.unwrap(psis[100:]))) * 100)
    assert rates[0] > 0.1 > -0.1 > rates[1]


def test_controller_config_is_used():
    wind = WindField(speed=8.0, turbulence_intensity=0.0)
    raw = simulate_rigid(wind, duration=5.0, spin_up=0.0,
                         controller=ControllerConfig(length_min=150.0, length_max=250.0))
    assert raw["tether_length"].iloc[0] == pytest.approx(160.0, abs=2.0)
