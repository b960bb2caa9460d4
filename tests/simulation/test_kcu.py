"""Rigid-body simulator, Kitepower topology: one tether, a suspended KCU, a bridle to the wing.

Flight (10 min pumping at 8 m/s), geometry (the KCU hangs ``kcu_distance`` below the wing),
line physics (the ground tension is the KCU's less the line's weight; energy conservation),
steering sign, the Kitepower-like sensors (pitot at the KCU times K, angles and distance
from the wing GPS) and the EK30 path's numbers pinned from before the topology existed.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from rigid_helpers import hold_at_tension

from kitewind.data_formats.systems import System, load_system
from kitewind.exceptions import ConfigurationError
from kitewind.simulation.rigid import (
    ControllerConfig,
    RigidKiteConfig,
    RigidSimulator,
    simulate_rigid,
)
from kitewind.simulation.rigid import dynamics as d
from kitewind.simulation.rigid import kcu as k
from kitewind.simulation.truth import RAW_COLUMNS
from kitewind.simulation.wind import WindField

V3 = load_system("kitepower-v3")
RATE = 20.0  # output (and controller) rate of the test flights [Hz]


def _cycles(raw: pd.DataFrame) -> list[tuple[int, int]]:
    phase = raw["phase"].to_numpy()
    ro = phase == "reel-out"
    starts = np.flatnonzero(ro[1:] & ~ro[:-1]) + 1
    return list(zip(starts[:-1], starts[1:], strict=True))


@pytest.fixture(scope="module")
def flight():
    """Ten simulated minutes of pumping at 8 m/s (5 % turbulence)."""
    wind = WindField(speed=8.0, direction=math.radians(270.0), x_axis_azimuth=math.pi / 2,
                     turbulence_intensity=0.05, seed=11)
    return simulate_rigid(wind, duration=600.0, config=RigidKiteConfig.for_system(V3),
                          output_rate=RATE)


def test_topology_from_the_system():
    assert RigidKiteConfig.for_system(V3).topology == "kcu"
    assert RigidKiteConfig.for_system(load_system("ek30")).topology == "three-line"
    assert RigidKiteConfig.for_system(V3, topology="three-line").span == RigidKiteConfig().span
    with pytest.raises(ConfigurationError, match="kcu_mass"):
        RigidKiteConfig(system=System(), topology="kcu")
    with pytest.raises(ConfigurationError, match="unknown rigid option"):
        RigidKiteConfig.for_system(V3, wingspan=3.0)
    cfg = RigidKiteConfig.for_system(V3)
    # the V3's geometry: span, chord, and the bridle rest lengths put the KCU 11.5 m below
    assert cfg.span == pytest.approx(8.3) and cfg.chord == pytest.approx(2.5)
    attach = cfg.attachments()
    assert np.allclose(np.linalg.norm(attach - cfg.kcu_point(), axis=1), cfg.bridle_lengths())
    assert np.linalg.norm(cfg.kcu_point()) == pytest.approx(V3.kcu_distance)


def test_flies_ten_minutes_pumping(flight):
    raw = flight
    assert set(RAW_COLUMNS) <= set(raw.columns)
    assert len(raw) == int(600 * RATE) + 1
    assert raw["position_z"].min() > 40.0
    assert raw["kcu_position_z"].min() > 30.0
    for line in ("tether_force", "kite_tether_force", "bridle_force_front",
                 "bridle_force_left", "bridle_force_right"):
        assert raw[line].min() > 20.0, line  # every line taut, with a margin
    assert {"reel-out", "transition", "reel-in"} <= set(raw["phase"])
    # Kitepower-like figures: 200-350 m of line, 25-45 deg on reel-out, kN of tension
    assert 180.0 < raw["tether_length"].min() and raw["tether_length"].max() < 350.0
    ro = (raw["phase"] == "reel-out").to_numpy()
    ri = (raw["phase"] == "reel-in").to_numpy()
    elevation = np.degrees(raw["tether_elevation"].to_numpy()[ro])
    assert 25.0 < elevation.mean() < 45.0
    assert 1000.0 < raw["tether_force"].to_numpy()[ro].mean() < 5000.0
    # depowered on reel-in: lower angle of attack, lower tension
    aoa = raw["angle_of_attack"].to_numpy()
    assert aoa[ri].mean() < aoa[ro].mean() - math.radians(4.0)
    assert raw["tether_force"].to_numpy()[ri].mean() < 0.6 * raw["tether_force"].to_numpy()[
        ro].mean()
    cycles = _cycles(raw)
    assert len(cycles) >= 3
    power = raw["mechanical_power"].to_numpy()
    for a, b in cycles:
        assert power[a:b].mean() > 0.0, (a, b)


def test_records_the_coefficients_the_wing_flew(flight, assert_flown_coefficients):
    assert_flown_coefficients(flight, RigidKiteConfig.for_system(V3).aero, every=499)


def test_kcu_hangs_kcu_distance_below_the_wing(flight):
    raw = flight
    wing = raw[["position_x", "position_y", "position_z"]].to_numpy()
    kcu = raw[["kcu_position_x", "kcu_position_y", "kcu_position_z"]].to_numpy()
    gap = np.linalg.norm(wing - kcu, axis=1)
    # the bridle lines stretch a few cm under load
    assert np.all(np.abs(gap - V3.kcu_distance) < 0.35)
    assert np.median(gap) == pytest.approx(V3.kcu_distance, abs=0.1)
    # below the wing, toward the ground station: the bridle axis follows the tether's top,
    # which leans off the wing-to-station chord by the line's sag and drag (and swings in
    # the turns)
    toward = -wing / np.linalg.norm(wing, axis=1)[:, None]
    along = np.einsum("ij,ij->i", kcu - wing, toward) / gap
    assert np.all(along > np.cos(np.radians(40.0)))
    assert np.median(along) > np.cos(np.radians(15.0))
    assert np.all(kcu[:, 2] < wing[:, 2] - 5.0)
    # the wing's distance exceeds the drum's length by about the KCU distance (less sag)
    excess = raw["kite_distance"] - raw["tether_length"]
    assert 8.0 < excess.median() < V3.kcu_distance + 0.5


def test_ground_tension_is_the_kcu_tension_less_the_line_weight(flight):
    """In flight the line's weight share separates the tensions at its two ends (plus drag
    and inertia, which move it by tens of per cent): the median over reel-out is within
    25 % of the static chain's ``mu g z_kcu (1 - 1/n)`` (see the static test)."""
    raw = flight
    mu = V3.tether_mass_per_length
    n = RigidKiteConfig.for_system(V3).segments
    ro = (raw["phase"] == "reel-out").to_numpy()
    diff = (raw["kite_tether_force"] - raw["tether_force"]).to_numpy()[ro]
    weight = mu * 9.81 * raw["kcu_position_z"].to_numpy()[ro] * (1.0 - 1.0 / n)
    assert np.all(diff > 0.0)
    assert np.median(diff / weight) == pytest.approx(1.0, abs=0.25)


def _static_kcu(tension: float) -> RigidSimulator:
    """Wing held fixed in still air, main drum at constant tension, line settled."""
    wind = WindField(speed=0.0, turbulence_intensity=0.0)
    sim = RigidSimulator(wind, start_length=250.0, config=RigidKiteConfig.for_system(V3))
    hold_at_tension(sim, tension)
    sim.advance(3000)
    return sim


@pytest.mark.parametrize("tension", [1000.0, 3000.0])
def test_static_line_tension_difference_is_its_weight(tension):
    """A hanging chain: ``T_top - T_ground = mu g (z_top - z_ground)`` (no drag, at rest);
    with ``n`` equal segments the two end segments' tensions are those at their midpoints,
    ``1/n`` of the rise apart less: ``mu g z (1 - 1/n)``."""
    sim = _static_kcu(tension)
    diffs = []
    for _ in range(50):
        sim.advance(4)
        diffs.append(sim.diag[d.D_TK] - sim.diag[d.D_T0])
    z = sim.kcu_position()[2]
    mu = V3.tether_mass_per_length
    assert sim.diag[d.D_T0] == pytest.approx(tension, rel=0.02)
    expected = mu * 9.81 * z * (1.0 - 1.0 / sim.n)
    assert float(np.mean(diffs)) == pytest.approx(expected, rel=0.01)


def _conservative_kcu(dt: float) -> tuple[float, float]:
    """Wing, KCU and line in vacuum, no damping, drum locked, actuators held: relative
    energy error over 3 s."""
    wind = WindField(speed=0.0, turbulence_intensity=0.0)
    sim = RigidSimulator(wind, start_length=200.0,
                         config=RigidKiteConfig.for_system(V3, time_step=dt))
    P = sim.P
    P[d.P_AERO] = 0.0
    P[d.P_TDRAG] = 0.0
    P[d.P_TDAMP] = 0.0
    P[d.P_MODE] = 2
    P[k.P_ACT_TAU] = 0.0
    n = sim.n
    R = sim.rotation()
    vg = R @ sim.y[3:6]
    v = vg / np.linalg.norm(vg) * 12.0
    sim.y[3:6] = R.T @ v
    sim.y[10:13] = (0.1, -0.05, 0.15)
    for i in range(1, n):
        o = k.kcu_node_index(n, i)
        sim.y[o + 3:o + 6] = v * i / n
    ok = k.kcu_index(n)
    sim.y[ok + 3:ok + 6] = v
    e0 = sim.energy()
    errors = []
    for _ in range(300):
        sim.advance(1)
        errors.append(abs(sim.energy() - e0) / e0)
    return max(errors), e0


def test_energy_conserved_without_drag_wind_and_motors():
    fine, e0 = _conservative_kcu(2.5e-4)
    coarse, _ = _conservative_kcu(1e-3)
    assert e0 > 1000.0
    assert fine < 2e-4
    assert coarse / fine > 8.0  # the integrator's error, shrinking with the step


def test_positive_steering_turns_right():
    """``u > 0`` lengthens the left steering line and turns the wing to its right."""
    wind = WindField(speed=8.0, turbulence_intensity=0.0)
    rates = []
    for u in (0.5, -0.5):
        sim = RigidSimulator(wind, config=RigidKiteConfig.for_system(V3))
        c = sim.controller
        psis = []
        for step in range(250):
            c.out.steering = u if step > 50 else 0.0
            sim._set_controls()
            sim.advance(1)
            psis.append(c.sphere(sim.y[0:3], sim.rotation()[:, 0])[2])
        rates.append(np.mean(np.diff(np.unwrap(psis[120:]))) * sim.output_rate)
    assert rates[0] > 0.05 > -0.05 > rates[1]


def test_actuators_lag_the_commands():
    """The steering lines follow the command with the first-order lag ``tau``."""
    wind = WindField(speed=8.0, turbulence_intensity=0.0)
    cfg = RigidKiteConfig.for_system(V3)
    sim = RigidSimulator(wind, config=cfg, output_rate=100.0)
    c = sim.controller
    c.out.steering = 1.0
    sim._set_controls()
    target = 0.5 * sim.ccfg.line_difference
    sim.advance(int(cfg.actuator_time * 100))
    left, right = sim.actuators()
    assert left == pytest.approx(target * (1 - math.exp(-1.0)), rel=1e-3)
    assert right == pytest.approx(-left, rel=1e-9)


def test_controller_defaults_follow_the_topology():
    kcu = ControllerConfig.for_topology("kcu")
    assert kcu.loops == "up" and kcu.length_max <= 350.0
    assert ControllerConfig.for_topology("three-line") == ControllerConfig()
    assert ControllerConfig.for_topology("kcu", length_max=300.0).length_max == 300.0


# --- sensors ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def logged():
    from kitewind.simulation.api import simulate

    return simulate("steady", fidelity="rigid", system="kitepower-v3", duration=20.0,
                    seed=4, pitot_scale=0.8,
                    sensor_options={"noise": {"airspeed_squared": 0.0}})


def test_pitot_reads_k_times_the_airspeed_at_the_kcu(logged):
    raw, log = logged.raw, logged.log
    assert log.metadata["sensors"]["scale"]["airspeed"] == 0.8
    pitot = log["airspeed"]["airspeed"]
    truth = raw["pitot_airspeed"].reindex(pitot.index)
    np.testing.assert_allclose(pitot.to_numpy(), 0.8 * truth.to_numpy(), rtol=1e-12)
    # at the KCU, not at the wing: the two differ (the wing flies faster through turns)
    assert (raw["pitot_airspeed"] - raw["airspeed"]).abs().max() > 0.2


def test_angles_and_distance_are_the_gps_chord(logged):
    log = logged.log
    assert log.metadata["tether_angle_source"] == "kite-gps"
    assert log.metadata["simulation"]["topology"] == "kcu"
    gps = log["gps"]
    x, y, z = (gps[f"gps_position_{a}"].to_numpy() for a in "xyz")
    r = np.sqrt(x * x + y * y + z * z)
    np.testing.assert_allclose(gps["kite_distance"].to_numpy(), r, rtol=1e-14)
    tether = log["tether"]
    on_gps = tether.reindex(gps.index)
    np.testing.assert_allclose(on_gps["tether_elevation"].to_numpy(), np.arcsin(z / r),
                               rtol=1e-14)
    np.testing.assert_allclose(on_gps["tether_azimuth"].to_numpy(), np.arctan2(y, x),
                               rtol=1e-14)
    # a Kitepower log: every stream at 10 Hz, no winch torque
    assert len(tether) == len(gps) == len(log["airspeed"]) == 201
    assert "winch" not in log.streams
    assert tether["tether_elevation"].notna().all() and "tether_force_main" not in tether
    # the GPS is the wing's: its distance is the drum length plus about the KCU distance
    excess = np.median(gps["kite_distance"].to_numpy()
                       - logged.raw["tether_length"].reindex(gps.index).to_numpy())
    assert 8.0 < excess < 13.0
    assert {"kcu_position_x", "kcu_position_z", "kite_distance"} <= set(logged.truth.columns)


def test_no_angles_without_a_gps_fix(logged):
    """At 100 Hz on the ground and with GPS dropouts, the angles appear only on the tether
    rows of a GPS sample."""
    from kitewind.simulation.sensors import sample_sensors

    log = sample_sensors(logged.raw, site=logged.log.site, system=logged.log.system,
                         angle_source="kite-gps", rates={"tether": 100.0},
                         dropout={"gps": [(5.0, 8.0)]})
    tether, gps = log["tether"], log["gps"]
    have = tether["tether_elevation"].notna()
    assert have.sum() == len(gps) == 201 - 30
    assert tether.index[have].equals(gps.index)
    with pytest.raises(ConfigurationError, match="gps"):
        sample_sensors(logged.raw, site=logged.log.site, system=logged.log.system,
                       angle_source="kite-gps", rates={"gps": None})


def test_ek30_logs_unchanged():
    """The EK30 three-line path gives the numbers it gave before the KCU topology existed
    (same seed, same log; values recorded from commit caa7305). The ground angles are the
    line's tangent at the drum exit since commit 2119e83 (before, the first element's
    direction, 1 - 1/n of the sag), and every value is from the commit in which each line's
    first segment took the wind at its middle (2026-12-21; it had taken the mean of its
    nodes' winds, none at the drum exit: 10 % too little drag moment on the line)."""
    from kitewind.simulation.api import simulate

    s = simulate("steady", fidelity="rigid", duration=15.0, seed=3)
    raw = s.raw
    assert s.log.metadata["tether_angle_source"] == "ground"
    expected = {
        "position_x": [231.3913783310126, 219.06169643808516, 226.24860580593747,
                       253.7126254077777],
        "position_z": [99.7318475635719, 123.79588931599872, 98.0958960548256,
                       85.90404154658013],
        "tether_force": [1501.8804768013947, 1132.045132411229, 1609.5351338999135,
                         1565.3888011481254],
        "tether_elevation": [0.36113103494178284, 0.43305105913706615, 0.39757977955976437,
                             0.26952456412678066],
        "airspeed": [14.48490342793509, 12.576413882807593, 15.348829934026242,
                     14.613524746192507],
    }
    # 1e-6: a code change to the EK30 path moves these by far more; the last bits are not
    # this test's subject and drift with the installed numerical libraries (numpy 2.4.6,
    # scipy 1.17.1, numba 0.68.1 moved position_x at 10 s by 1.3e-9 relative)
    for column, values in expected.items():
        np.testing.assert_allclose(raw[column].to_numpy()[[0, 500, 1000, 1500]], values,
                                   rtol=1e-6, err_msg=column)
    tether = s.log["tether"]
    assert list(tether.columns) == ["tether_length", "tether_reelout_speed", "tether_force",
                                    "tether_elevation", "tether_azimuth", "tether_force_main"]
    assert "kite_distance" not in s.log["gps"]
    assert float(tether["tether_force"].sum()) == pytest.approx(2085625.6517702504, rel=1e-6)
    assert float(tether["tether_elevation"].sum()) == pytest.approx(565.6866194484107,
                                                                    rel=1e-6)
    assert float(s.log["gps"]["gps_position_x"].sum()) == pytest.approx(34622.490928192296,
                                                                        rel=1e-6)
    assert float(s.log["airspeed"]["airspeed"].sum()) == pytest.approx(20819.035229728666,
                                                                       rel=1e-6)


def test_pitot_scale_on_the_point_mass_simulator():
    from kitewind.simulation.api import simulate

    kw = dict(fidelity="point", duration=30.0, seed=2,
              sensor_options={"noise": {"airspeed_squared": 0.0}})
    one = simulate("steady", **kw)
    low = simulate("steady", pitot_scale=0.75, **kw)
    np.testing.assert_allclose(low.log["airspeed"]["airspeed"].to_numpy(),
                               0.75 * one.log["airspeed"]["airspeed"].to_numpy(), rtol=1e-12)
    with pytest.raises(ConfigurationError, match="pitot scale"):
        simulate("steady", pitot_scale=-1.0, **kw)
