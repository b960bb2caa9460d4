"""Tests of the point-mass tethered-kite model (hand-derived limits and invariants)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numba
import numpy as np
import pytest

from kitewind.data_formats.systems import load_system
from kitewind.model import (
    ANGLE_MASK,
    IA,
    ICD,
    ICL,
    ICU,
    INPUT_NAMES,
    IV,
    IW,
    IX,
    MEASUREMENT_NAMES,
    NU,
    NX,
    NZ,
    P_DRUM_INERTIA,
    P_DRUM_RADIUS,
    P_GRAVITY,
    P_KITE_MASS,
    P_RHO,
    P_TETHER_CD,
    P_TETHER_DIAMETER,
    P_TETHER_DRAG_WEIGHTING,
    P_TETHER_MU,
    STATE_NAMES,
    Z_ACCELERATION,
    Z_AIRSPEED_SQUARED,
    Z_AZIMUTH,
    Z_ELEVATION,
    Z_FORCE,
    Z_FORCE_MODEL_STD,
    Z_GPS_POSITION,
    Z_GPS_VELOCITY,
    Z_LENGTH,
    Z_REELOUT_SPEED,
    aerodynamic_force,
    fx,
    fx_into,
    hx,
    input_vector,
    kite_acceleration,
    model_acceleration,
    pack_parameters,
    state_vector,
    tether_tension,
)

# the analytic checks below take the line to end at the kite (no bridle offset)
SYSTEM = load_system("ek30").replace(kcu_distance=0.0)
P = pack_parameters(SYSTEM)


def _mass(p: np.ndarray, length: float) -> float:
    return p[P_KITE_MASS] + p[P_TETHER_MU] * length / 3.0  # kite_volume is 0 for ek30


def _flying_state():
    x = np.array([120.0, 40.0, 160.0])
    v = np.array([-5.0, 28.0, 6.0])
    return x, v, np.array([8.0, 1.0])


def test_layout_constants():
    # 15 measurement channels, 4 auxiliary outputs of the line model, the ground force's
    # model standard deviation and the factor on the pitot's noise
    assert NX == 14 and len(STATE_NAMES) == NX and NZ == len(MEASUREMENT_NAMES) == 21
    assert NU == 12 and len(INPUT_NAMES) == NU
    assert [STATE_NAMES[i] for i in range(NX)][IW] == ["wind_x", "wind_y"]
    assert STATE_NAMES[ICL] == "c_L" and STATE_NAMES[ICD] == "c_D" and STATE_NAMES[ICU] == "c_u"
    assert list(np.flatnonzero(ANGLE_MASK)) == [Z_ELEVATION, Z_AZIMUTH]
    assert MEASUREMENT_NAMES[:4] == ("tether_length", "tether_elevation", "tether_azimuth",
                                     "tether_force")


def test_rigid_rod_limit_of_torque_mode():
    x, v, w = _flying_state()
    length = float(np.linalg.norm(x))
    r = x / length
    f = aerodynamic_force(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3, steering=0.2, params=P).total
    vt2 = v @ v - (r @ v) ** 2
    rod = r @ f + _mass(P, length) * vt2 / length  # hand formula with the centripetal term
    stiff = P.copy()
    stiff[P_DRUM_INERTIA] = 1e12
    lam = tether_tension(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3, steering=0.2, params=stiff,
                         torque=700.0, mode="torque")
    assert lam == pytest.approx(rod, rel=1e-9)
    # reel-speed mode at zero reel acceleration is the same rigid rod
    lam_rs = tether_tension(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3, steering=0.2, params=P,
                            reelout_acceleration=0.0, mode="reel-speed")
    assert lam_rs == pytest.approx(rod, rel=1e-12)
    # the centripetal term is there and of the expected size (m v_t^2 / L)
    assert _mass(P, length) * vt2 / length == pytest.approx(
        lam_rs - r @ f, rel=1e-12)


def test_free_winch_limit_of_torque_mode():
    x, v, w = _flying_state()
    free = P.copy()
    free[P_DRUM_INERTIA] = 1e-12
    for torque in (-300.0, 0.0, 850.0):
        lam = tether_tension(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3, steering=0.0, params=free,
                             torque=torque, mode="torque")
        assert lam == pytest.approx(torque / free[P_DRUM_RADIUS], abs=1e-6)


def test_torque_mode_satisfies_drum_and_constraint_equations():
    x, v, w = _flying_state()
    length = float(np.linalg.norm(x))
    r = x / length
    torque = 900.0
    kw = dict(c_L=0.8, c_D=0.15, c_u=0.3, steering=-0.1, params=P, torque=torque, mode="torque")
    lam = tether_tension(x, v, w, **kw)
    a = kite_acceleration(x, v, w, **kw)
    j, rad = P[P_DRUM_INERTIA], P[P_DRUM_RADIUS]
    lddot = (rad * lam - torque) / j * rad  # J L''/R = R lambda - T
    vt2 = v @ v - (r @ v) ** 2
    assert r @ a == pytest.approx(lddot - vt2 / length, rel=1e-9, abs=1e-9)
    # Newton: m a = F - lambda r
    f = aerodynamic_force(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3, steering=-0.1, params=P).total
    np.testing.assert_allclose(_mass(P, length) * a, f - lam * r, rtol=1e-10, atol=1e-8)
    # positive braking torque lowers the reel-out acceleration: T/R enters the tension
    lam2 = tether_tension(x, v, w, **{**kw, "torque": torque + 100.0})
    assert lam2 > lam


def test_static_equilibrium_matches_hand_calculation():
    # kite at rest on a fixed 200 m tether in a steady 9 m/s wind along +x: the airspeed is
    # the wind, lift is vertical, drag and (s/L-weighted) tether drag horizontal; the kite
    # hangs at the elevation where the resultant is along the tether.
    rho, area = P[P_RHO], SYSTEM.kite_area
    c_l, c_d, wind, length = 0.8, 0.15, 9.0, 200.0
    q_dyn = 0.5 * rho * wind**2
    lift = q_dyn * area * c_l
    drag = q_dyn * area * c_d
    tether_drag = q_dyn * P[P_TETHER_DIAMETER] * P[P_TETHER_CD] * length * 0.5  # int s ds
    weight = (SYSTEM.kite_mass + 0.5 * P[P_TETHER_MU] * length) * P[P_GRAVITY]
    fx_, fz_ = drag + tether_drag, lift - weight
    elevation = math.atan2(fz_, fx_)
    x = length * np.array([math.cos(elevation), 0.0, math.sin(elevation)])
    v = np.zeros(3)
    # the paper's full relative wind on the tether (the cross-flow default would take only
    # the part normal to the line)
    full = pack_parameters(SYSTEM, tether_drag_normal=False)
    lam = tether_tension(x, v, [wind, 0.0], c_L=c_l, c_D=c_d, c_u=0.3, steering=0.0,
                         params=full)
    a = kite_acceleration(x, v, [wind, 0.0], c_L=c_l, c_D=c_d, c_u=0.3, steering=0.0,
                          params=full)
    assert lam == pytest.approx(math.hypot(fx_, fz_), rel=1e-9)
    assert np.abs(a).max() < 1e-9
    # the same kite with the paper's unweighted tether drag feels twice the tether drag
    paper = full.copy()
    paper[P_TETHER_DRAG_WEIGHTING] = 0.0
    parts = aerodynamic_force(x, v, [wind, 0.0], c_L=c_l, c_D=c_d, c_u=0.3, steering=0.0,
                              params=paper)
    assert parts.tether_drag[0] == pytest.approx(2 * tether_drag, rel=1e-9)


def test_crosswind_steady_flight_hand_calculation():
    # straight crosswind flight, kite at the wind-window centre at elevation 0 on a rigid
    # rod: v along +y, wind along +x. The tension is the radial force plus m v^2 / L.
    length, speed, wind = 200.0, 30.0, 8.0
    x = np.array([length, 0.0, 0.0])
    v = np.array([0.0, speed, 0.0])
    p = P.copy()
    p[P_TETHER_CD] = 0.0
    c_l, c_d = 0.8, 0.15
    va = np.array([wind, -speed, 0.0])
    q = 0.5 * p[P_RHO] * SYSTEM.kite_area * float(va @ va)
    # Z0 is r minus its component along v_a, normalised
    e = va / np.linalg.norm(va)
    z0 = np.array([1.0, 0.0, 0.0]) - e[0] * e
    z0 /= np.linalg.norm(z0)
    force_x = q * c_l * z0[0] + q * c_d * e[0]
    m = _mass(p, length)
    expected = force_x + m * speed**2 / length
    lam = tether_tension(x, v, [wind, 0.0], c_L=c_l, c_D=c_d, c_u=0.3, steering=0.0, params=p)
    assert lam == pytest.approx(expected, rel=1e-12)
    # with L/D = c_L/c_D the kite is in tangential balance when v/w = c_L/c_D (no gravity)
    p[P_GRAVITY] = 0.0
    v_eq = np.array([0.0, wind * c_l / c_d, 0.0])
    a = kite_acceleration(x, v_eq, [wind, 0.0], c_L=c_l, c_D=c_d, c_u=0.3, steering=0.0,
                          params=p)
    assert abs(a[1]) < 1e-9 and abs(a[2]) < 1e-9


@pytest.mark.parametrize("seed", range(5))
def test_lift_is_perpendicular_to_airspeed_and_points_away(seed):
    rng = np.random.default_rng(seed)
    for _ in range(50):
        x = rng.normal(size=3) * 100 + np.array([100, 0, 150])
        v = rng.normal(size=3) * 20
        w = rng.normal(size=2) * 8
        steer = rng.uniform(-1, 1)
        parts = aerodynamic_force(x, v, w, c_L=0.9, c_D=0.1, c_u=0.4, steering=steer, params=P)
        va = np.array([w[0], w[1], 0.0]) - v
        lift = parts.lift
        assert abs(lift @ va) < 1e-9 * np.linalg.norm(lift) * np.linalg.norm(va)
        expected = 0.5 * P[P_RHO] * SYSTEM.kite_area * 0.9 * (va @ va)
        assert np.linalg.norm(lift) == pytest.approx(expected, rel=1e-12)
        np.testing.assert_allclose(np.cross(parts.drag, va), 0.0, atol=1e-9 * (va @ va))
        unrolled = aerodynamic_force(x, v, w, c_L=0.9, c_D=0.1, c_u=0.4, steering=0.0, params=P)
        assert unrolled.lift @ x > 0  # away from the ground station


def test_roll_sign_positive_steering_turns_right():
    # kite at azimuth 0, elevation 30 deg, flying straight up the window (course chi = 0).
    # Its right wing (pilot facing the flight direction, head away from the station) is
    # +e_azimuth = +y: positive steering must push the kite toward +y and increase chi.
    el = math.radians(30.0)
    length = 200.0
    r = np.array([math.cos(el), 0.0, math.sin(el)])
    e_el = np.array([-math.sin(el), 0.0, math.cos(el)])
    x = length * r
    v = 25.0 * e_el
    w = np.array([9.0, 0.0])
    right = aerodynamic_force(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3, steering=0.5, params=P).lift
    left = aerodynamic_force(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3, steering=-0.5, params=P).lift
    assert right[1] > 0 > left[1]
    roll = math.atan2(right[1], np.linalg.norm(right[[0, 2]]))
    assert roll == pytest.approx(0.15, rel=1e-9)  # psi = c_u u, here v_a lies in the x-z plane
    # integrate 0.5 s with the filter step: the course angle turns positive
    u = input_vector(steering=0.5, length=length, reelout_speed=0.0)
    q = state_vector(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3)
    q[IA], _ = model_acceleration(q, u, P)
    for _ in range(50):
        q = fx(q, u, P, 0.01)
    rr = q[IX] / np.linalg.norm(q[IX])
    e_az = np.array([-rr[1], rr[0], 0.0]) / math.hypot(rr[0], rr[1])
    e_up = np.cross(rr, e_az)
    chi = math.atan2(q[IV] @ e_az, q[IV] @ e_up)
    assert chi > 0.05


def test_hx_measurements():
    x, v, w = _flying_state()
    q = state_vector(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3, acceleration=[1.0, 2.0, 3.0])
    u = input_vector(steering=0.1, length=float(np.linalg.norm(x)), reelout_speed=2.0)
    z = hx(q, u, P)
    r = float(np.linalg.norm(x))
    assert z[Z_LENGTH] == pytest.approx(r)
    assert z[Z_ELEVATION] == pytest.approx(math.asin(x[2] / r))
    assert z[Z_AZIMUTH] == pytest.approx(math.atan2(x[1], x[0]))
    np.testing.assert_array_equal(z[Z_ACCELERATION], [1.0, 2.0, 3.0])
    assert z[Z_AIRSPEED_SQUARED] == pytest.approx(np.sum((np.r_[w, 0.0] - v) ** 2))
    np.testing.assert_array_equal(z[Z_GPS_POSITION], x)
    np.testing.assert_array_equal(z[Z_GPS_VELOCITY], v)
    assert z[Z_REELOUT_SPEED] == pytest.approx(x @ v / r)
    assert z[Z_FORCE] == pytest.approx(tether_tension(
        x, v, w, c_L=0.8, c_D=0.15, c_u=0.3, steering=0.1, params=P))


def test_fx_projects_onto_measured_length_and_speed():
    x, v, w = _flying_state()
    q = state_vector(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3)
    u = input_vector(steering=0.0, length=250.0, reelout_speed=3.5, reelout_acceleration=0.2)
    q1 = fx(q, u, P, 0.01)
    assert np.linalg.norm(q1[IX]) == pytest.approx(250.0, rel=1e-14)
    assert q1[IX] @ q1[IV] / 250.0 == pytest.approx(3.5, rel=1e-12)
    # the new acceleration is the model's at the new state
    a, _ = model_acceleration(q1, u, P)
    np.testing.assert_allclose(q1[IA], a)
    # parameters are random walks: fx leaves them alone
    np.testing.assert_array_equal(q1[9:], q[9:])
    # in place gives the same
    q2 = q.copy()
    fx_into(q2, u, P, 0.01, q2)
    np.testing.assert_array_equal(q1, q2)


@numba.njit(cache=True)
def _run(q, p, steps, dt, steer):
    """Fly ``steps`` filter steps on a slow reel schedule; return the max constraint errors."""
    u = np.zeros(6)
    max_len = 0.0
    max_speed = 0.0
    omega = 2 * math.pi / 600.0
    for k in range(1, steps + 1):
        t = k * dt
        length = 200.0 + 50.0 * math.sin(omega * t)
        speed = 50.0 * omega * math.cos(omega * t)
        u[0] = steer
        u[1] = length
        u[2] = speed
        u[3] = -50.0 * omega * omega * math.sin(omega * t)
        u[4] = np.nan
        u[5] = 0.0
        q = fx(q, u, p, dt)
        r = math.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2)
        max_len = max(max_len, abs(r - length))
        max_speed = max(max_speed, abs((q[0] * q[3] + q[1] * q[4] + q[2] * q[5]) / r - speed))
        if not (q[2] > 0.0):
            return q, max_len, max_speed, k
    return q, max_len, max_speed, steps


def test_constraint_holds_over_one_hour_at_100_hz():
    # reel-speed mode, pumping-like reel schedule; the figure-eight flight over an hour is
    # tested with the simulator (tests/simulation/test_pointmass.py)
    el = math.radians(40.0)
    x = 200.0 * np.array([math.cos(el), 0.0, math.sin(el)])
    q = state_vector(x, np.zeros(3), [8.0, 0.0], c_L=0.8, c_D=0.15, c_u=0.3)
    u = input_vector(length=200.0, reelout_speed=50.0 * 2 * math.pi / 600.0)
    q[IA], _ = model_acceleration(q, u, P)
    q, max_len, max_speed, steps = _run(q, P, 360_000, 0.01, 0.0)
    assert steps == 360_000 and np.all(np.isfinite(q))
    assert max_len < 1e-9 and max_speed < 1e-9


def test_centripetal_term_keeps_the_kite_on_the_sphere_without_projection():
    # no aerodynamics, no gravity: the kite circles on a rigid 200 m rod at 30 m/s. The model
    # tension must supply m v_t^2 / L; with the paper's x.x'' = L L'' the radial acceleration
    # would be off by v_t^2 / L = 4.5 m/s^2 and |x| would grow by ~2 m within one second.
    p = P.copy()
    p[P_GRAVITY] = 0.0
    p[P_TETHER_CD] = 0.0
    q = state_vector([200.0, 0.0, 0.0], [0.0, 30.0, 0.0], [0.0, 0.0], c_L=0.0, c_D=0.0, c_u=0.0)
    u = input_vector(length=np.nan, reelout_speed=np.nan, reelout_acceleration=0.0)
    q[IA], lam = model_acceleration(q, u, p)
    assert lam == pytest.approx(_mass(p, 200.0) * 30.0**2 / 200.0, rel=1e-12)
    worst = 0.0
    for _ in range(1000):  # 10 s, about a quarter turn
        q = fx(q, u, p, 0.01)
        worst = max(worst, abs(np.linalg.norm(q[IX]) - 200.0))
    assert worst < 0.05
    # the explicit step gains kinetic energy by a factor 1 + (omega dt)^2 per step, a known
    # property of the scheme (0.11 % in speed over these 10 s at omega = 0.15 rad/s)
    growth = math.sqrt(1.0 + (30.0 / 200.0 * 0.01) ** 2) ** 1000
    assert np.linalg.norm(q[IV]) == pytest.approx(30.0 * growth, rel=1e-4)


@pytest.mark.parametrize("mode", ["reel-speed", "torque"])
def test_fx_hx_finite_for_random_and_degenerate_states(mode):
    rng = np.random.default_rng(42)
    cases = []
    for _ in range(300):
        q = np.empty(NX)
        q[IX] = rng.normal(size=3) * 200
        q[IV] = rng.normal(size=3) * 40
        q[IA] = rng.normal(size=3) * 50
        q[IW] = rng.normal(size=2) * 10
        q[ICL], q[ICD], q[ICU] = rng.uniform(-0.5, 2), rng.uniform(-0.1, 0.5), rng.normal()
        cases.append(q)
    zero = np.zeros(NX)
    cases.append(zero)  # kite at the station, at rest, no wind
    along = state_vector([100.0, 0, 100], [0, 0, 0], [0, 0], c_L=1, c_D=0.1, c_u=0.3)
    cases.append(along)  # no airspeed at all
    radial = state_vector([100.0, 0, 0], [-8, 0, 0], [0, 0], c_L=1, c_D=0.1, c_u=0.3)
    cases.append(radial)  # airspeed along the tether
    for q in cases:
        u = input_vector(steering=rng.uniform(-1, 1), length=abs(rng.normal()) * 200,
                         reelout_speed=rng.normal() * 3, reelout_acceleration=rng.normal(),
                         torque=rng.normal() * 500, mode=mode)
        assert np.all(np.isfinite(fx(q, u, P, 0.01)))
        assert np.all(np.isfinite(hx(q, u, P)))


def test_pack_parameters_accepts_system_and_duck_type():
    p = pack_parameters(SYSTEM)
    assert p[P_TETHER_MU] == pytest.approx(0.013, rel=1e-3)  # 1.3 kg/100 m
    duck = SimpleNamespace(**{k: getattr(SYSTEM, k) for k in (
        "air_density", "kite_area", "kite_mass", "kite_volume", "tether_mass_per_length",
        "tether_diameter", "tether_drag_coefficient", "drum_inertia", "drum_radius")})
    np.testing.assert_array_equal(pack_parameters(duck), p)
    assert pack_parameters(SYSTEM, tether_drag_weighting="paper")[P_TETHER_DRAG_WEIGHTING] == 0
    with pytest.raises(ValueError):
        pack_parameters(SYSTEM, tether_drag_weighting="half")


@pytest.mark.parametrize("mode", ["reel-speed", "torque"])
def test_fused_step_and_measurement_equal_separate_calls(mode):
    from kitewind.model import fx_hx_into

    x, v, w = _flying_state()
    q = state_vector(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3, acceleration=[3.0, -2.0, 1.0])
    u = input_vector(steering=0.3, length=170.0, reelout_speed=1.5, reelout_acceleration=0.3,
                     torque=600.0, mode=mode)
    out, z = np.empty(NX), np.empty(NZ)
    fx_hx_into(q, u, P, 0.01, out, z)
    np.testing.assert_array_equal(out, fx(q, u, P, 0.01))
    np.testing.assert_allclose(z, hx(fx(q, u, P, 0.01), u, P), rtol=1e-14, atol=1e-12)


def test_tether_drag_cross_flow_option_has_no_radial_part():
    x, v, w = _flying_state()
    normal = pack_parameters(SYSTEM, tether_drag_normal=True)
    parts = aerodynamic_force(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3, steering=0.0,
                              params=normal)
    r = x / np.linalg.norm(x)
    assert abs(parts.tether_drag @ r) < 1e-9 * np.linalg.norm(parts.tether_drag)
    paper = pack_parameters(SYSTEM, tether_drag_normal=False)
    full = aerodynamic_force(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3, steering=0.0, params=paper)
    assert abs(full.tether_drag @ r) > 1.0  # the paper's full-vector form has one [N]
    # hand quadrature of the virtual-work weighted integral (fine midpoint rule)
    s = (np.arange(20000) + 0.5) / 20000
    rel = np.r_[w, 0.0][None, :] - s[:, None] * v[None, :]
    integrand = s[:, None] * np.linalg.norm(rel, axis=1)[:, None] * rel
    length = np.linalg.norm(x)
    expected = 0.5 * P[P_RHO] * P[P_TETHER_DIAMETER] * P[P_TETHER_CD] * length * integrand.mean(0)
    # smooth integrand here: 5-point Gauss is good to ~1e-5 (worst case with a kink where
    # w = s v inside the tether: 0.4 %)
    np.testing.assert_allclose(full.tether_drag, expected, rtol=1e-4)


def test_line_angle_model_sags_below_the_chord_and_lags_crosswind_motion():
    """With the line model the tether leaves the ground below the chord by about
    mu g L cos(theta) / (2 T) under its weight, and its drag turns it away from the kite's
    motion (a kite moving +y leaves the line behind, at -y)."""
    import math

    import numpy as np
    import pytest

    from kitewind import model as km
    from kitewind.data_formats import load_system
    from kitewind.model import pack_parameters

    system = load_system("ek30").replace(kcu_distance=0.0)
    length, tension, theta = 300.0, 800.0, math.radians(35.0)
    r = np.array([math.cos(theta), 0.0, math.sin(theta)])
    still = km.state_vector(length * r, np.zeros(3), np.zeros(2), c_L=0.8, c_D=0.15, c_u=0.3)
    u = km.input_vector(length=length, reelout_speed=0.0, angle_line_tension=tension)
    chord = pack_parameters(system)
    line = pack_parameters(system, angle_model="line", angle_model_frozen=False)
    frozen = pack_parameters(system, angle_model="line")
    assert km.hx(still, u, chord)[km.Z_ELEVATION] == pytest.approx(theta)
    z = km.hx(still, u, line)
    expected = system.tether_mass_per_length * 9.81 * length * math.cos(theta) / (2 * tension)
    assert theta - z[km.Z_ELEVATION] == pytest.approx(expected, rel=1e-3)
    assert z[km.Z_AZIMUTH] == pytest.approx(0.0, abs=1e-12)
    # the frozen form measures the chord and reports the turn for the filter to add
    zf = km.hx(still, u, frozen)
    assert zf[km.Z_ELEVATION] == pytest.approx(theta)
    assert zf[km.Z_ELEVATION_SAG] == pytest.approx(z[km.Z_ELEVATION] - theta, rel=1e-9)
    # its uncertainty is a fraction of the turn
    assert zf[km.Z_ELEVATION_MODEL_STD] == pytest.approx(0.25 * expected, rel=1e-3)
    moving = still.copy()
    moving[km.IV] = [0.0, 25.0, 0.0]
    z = km.hx(moving, u, line)
    assert z[km.Z_AZIMUTH] < -math.radians(0.5)
    # without a measured tension the model's own tension is used (finite, same sign)
    u_none = km.input_vector(length=length, reelout_speed=0.0)
    assert np.isfinite(km.hx(moving, u_none, line)).all()


def test_passive_roll_carries_the_weight_along_the_span():
    # A kite flying across the window (course 90 deg): the weight has a component along the
    # span. With gravity_roll = 1 the lift rolls to carry it, so the acceleration along the
    # span is the one without gravity; with 0 (the paper) the weight pulls the kite down the
    # span, and a fraction k carries k of it.
    el = math.radians(35.0)
    r = np.array([math.cos(el), 0.0, math.sin(el)])
    x = 220.0 * r
    v = np.array([0.0, 24.0, 0.0])  # along +e_azimuth
    w = np.array([9.0, 0.0])
    u = input_vector(steering=0.0, length=220.0, reelout_speed=0.0)

    def span_acceleration(**options):
        p = pack_parameters(SYSTEM, **options)
        q = state_vector(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3)
        a, _ = model_acceleration(q, u, p)
        va = np.array([w[0], w[1], 0.0]) - v
        e = va / np.linalg.norm(va)
        z0 = r - (r @ e) * e
        z0 /= np.linalg.norm(z0)
        span = -np.cross(e, z0)
        return a @ span, span

    without_gravity = pack_parameters(SYSTEM)
    without_gravity[P_GRAVITY] = 0.0
    q = state_vector(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3)
    a0 = model_acceleration(q, u, without_gravity)[0]
    none, span = span_acceleration()
    full, _ = span_acceleration(gravity_roll=1.0)
    half, _ = span_acceleration(gravity_roll=0.5)
    assert abs(span[2]) > 0.3  # the case tests something: the span is far from horizontal
    assert full == pytest.approx(a0 @ span, abs=1e-9)
    mass = _mass(P, 220.0)
    weight_share = (P[P_KITE_MASS] + 0.5 * P[P_TETHER_MU] * 220.0) / mass
    assert none - full == pytest.approx(-P[P_GRAVITY] * span[2] * weight_share, rel=1e-9)
    assert half == pytest.approx(0.5 * (none + full), rel=1e-9)


def test_pitot_on_the_line_reads_the_airspeed_of_its_own_place():
    # the line turns about the station: a pitot d below the kite moves crosswind at
    # (r - d) / r of the kite's speed and with the kite's reel-out speed along the line
    system = load_system("kitepower-v3")
    assert system.pitot_offset == system.kcu_distance == 11.5
    assert system.replace(pitot_distance=None).pitot_offset == 11.5  # default: at the KCU
    assert load_system("ek30").pitot_offset == 0.0  # no KCU: on the wing
    x = np.array([150.0, 20.0, 180.0])
    r = np.linalg.norm(x)
    rhat = x / r
    crosswind = np.cross(rhat, [0.0, 0.0, 1.0]) * 25.0
    v = crosswind + 3.0 * rhat
    w = np.array([9.0, -1.0])
    q = state_vector(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3)
    u = input_vector(steering=0.0, length=r - system.kcu_distance, reelout_speed=3.0)
    at_wing = hx(q, u, pack_parameters(system.replace(pitot_distance=0.0)))
    at_kcu = hx(q, u, pack_parameters(system))
    w3 = np.array([w[0], w[1], 0.0])
    assert at_wing[Z_AIRSPEED_SQUARED] == pytest.approx(np.sum((w3 - v) ** 2), rel=1e-12)
    v_pitot = crosswind * (r - 11.5) / r + 3.0 * rhat
    assert at_kcu[Z_AIRSPEED_SQUARED] == pytest.approx(np.sum((w3 - v_pitot) ** 2), rel=1e-12)


def test_line_below_the_kite_sees_the_veered_wind():
    # With a veer state, the wind along the line is the profile's at each height: in a wind
    # that veers (turns clockwise going up) the wind below the kite is backed, so its drag
    # pushes the line to the left of the downwind kite and the line leaves the ground turned
    # that way. Checked against a brute-force integral that calls the model's own profile at
    # the height of each line element (one source for the sign convention).
    from kitewind.model import pointmass as pm
    from kitewind.model import spec

    layout = spec.Layout(("shear_exponent", "veer"))
    length, tension, el = 300.0, 800.0, math.radians(35.0)
    r = np.array([math.cos(el), 0.0, math.sin(el)])
    u = input_vector(length=length, reelout_speed=0.0, angle_line_tension=tension)

    def case(veer):
        p = pack_parameters(SYSTEM, layout=layout, reference_height=length * r[2],
                            angle_model="line", angle_model_frozen=False)
        q = np.zeros(layout.n)
        q[: NX] = state_vector(length * r, np.zeros(3), np.array([9.0, 0.0]), c_L=0.8,
                               c_D=0.15, c_u=0.3)
        q[layout.index("shear_exponent")] = 0.0
        q[layout.index("veer")] = veer
        return p, q

    veer = math.radians(10.0) / 100.0
    p, q = case(veer)
    w0, w1, line_shear = pm._profile(q, length * r[2], p)
    load = np.array(pm._line_ground_load(r[0], r[1], r[2], length, 0.0, 0.0, 0.0, 0.0, 0.0,
                                         0.0, w0, w1, line_shear, p[P_TETHER_MU],
                                         p[P_TETHER_DIAMETER], p, veer))
    s = np.linspace(0.0, 1.0, 20001)
    k = 0.5 * p[P_RHO] * p[P_TETHER_DIAMETER] * p[P_TETHER_CD]
    q_s = np.zeros((s.size, 3))
    for i, si in enumerate(s):
        a, b, _ = pm._profile(q, si * length * r[2], p)
        un = np.array([a, b, 0.0])
        un -= (un @ r) * r
        q_s[i] = k * np.linalg.norm(un) * un - np.array([0, 0, p[P_TETHER_MU] * 9.81])
    expected = np.trapezoid(q_s * (1.0 - s)[:, None], s, axis=0) * length
    assert expected[1] > 0.0  # the backed wind below pushes the line to +y (left, downwind)
    # 5-point Gauss-Legendre on a smooth integrand
    np.testing.assert_allclose(load, expected, rtol=1e-4, atol=1e-3)
    # the line model's angle at the ground turns with it; without veer it stays on the chord
    p0, q0 = case(0.0)
    assert hx(q0, u, p0)[Z_AZIMUTH] == pytest.approx(0.0, abs=1e-12)
    assert hx(q, u, p)[Z_AZIMUTH] > math.radians(0.05)


def test_line_shear_table_gives_the_same_numbers_as_pow():
    # the kernels take s_i**alpha of the line's wind from a table in p when alpha is the
    # packed one; a p whose table is for another exponent takes the pow path: same bits
    from kitewind.model import pointmass as pm

    p = pack_parameters(SYSTEM, force_model="ground", all_lines=True,
                        line_shear_exponent=0.19)
    slow = p.copy()
    slow[pm.P_POW_EXPONENT] = math.nan  # never equal: the kernels compute the powers
    x, v, w = _flying_state()
    q = state_vector(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3)
    u = input_vector(steering=0.2, length=float(np.linalg.norm(x)), reelout_speed=2.0)
    for pp in (p, slow):
        assert pp[pm.P_LINE_SHEAR] == 0.19
    assert np.array_equal(hx(q, u, p), hx(q, u, slow))
    assert np.array_equal(fx(q, u, p, 0.01), fx(q, u, slow, 0.01))
    # and the shear matters here, so the comparison tests something
    flat = pack_parameters(SYSTEM, force_model="ground", all_lines=True,
                           line_shear_exponent=0.0)
    assert not np.array_equal(hx(q, u, p), hx(q, u, flat))


def test_the_line_shear_factors_are_the_power_law_at_the_quadrature_nodes():
    # one model call computes s_i**alpha once and shares it between the kite's line drag and
    # the line's ground loads: the table for the packed exponent, ones for a uniform line,
    # the power law at the nodes for any other exponent
    from kitewind.model import pointmass as pm

    p = pack_parameters(SYSTEM, line_shear_exponent=0.19)
    assert pm._shear_factors(0.19, p) == tuple(p[pm.P_POW0:pm.P_POW0 + 5])
    assert pm._shear_factors(0.0, p) == (1.0,) * 5
    np.testing.assert_allclose(pm._shear_factors(0.31, p), pm._QUAD_S ** 0.31, rtol=1e-14)
    np.testing.assert_allclose(pm._shear_factors(0.19, p), pm._QUAD_S ** 0.19, rtol=1e-14)


def test_force_model_std_is_a_share_of_the_weight_the_line_carries():
    # g (kite + KCU + line of the kite's distance) times the share; 0 by default
    system = load_system("kitepower-v3")
    x = np.array([150.0, 20.0, 180.0])
    r = np.linalg.norm(x)
    q = state_vector(x, np.array([0.0, 20.0, 0.0]), np.array([8.0, 0.0]), c_L=0.8,
                     c_D=0.15, c_u=0.3)
    u = input_vector(steering=0.0, length=r - system.kcu_distance, reelout_speed=2.0)
    assert hx(q, u, pack_parameters(system))[Z_FORCE_MODEL_STD] == 0.0
    p = pack_parameters(system, force_model_error=0.5)
    weight = 9.81 * (system.kite_mass + system.kcu_mass + system.tether_mass_per_length * r)
    z = hx(q, u, p)
    assert z[Z_FORCE_MODEL_STD] == pytest.approx(0.5 * weight, rel=1e-12)
    # the other outputs do not depend on it
    z0 = hx(q, u, pack_parameters(system))
    keep = np.arange(NZ) != Z_FORCE_MODEL_STD
    assert np.array_equal(z[keep], z0[keep], equal_nan=True)
    with pytest.raises(ValueError, match="force_model_error"):
        pack_parameters(system, force_model_error=-0.1)


def test_pitot_noise_follows_its_scale():
    # the auxiliary output named by the filter's noise_scale_from for the pitot is the
    # scale squared (1 without the state), and the squared reading scales with it
    from kitewind.model import pointmass as pm
    from kitewind.model import spec

    assert spec.NOISE_SCALE_FROM[spec.Z_AIRSPEED_SQUARED] == pm.Z_AIRSPEED_NOISE_SCALE
    assert (np.delete(spec.NOISE_SCALE_FROM, spec.Z_AIRSPEED_SQUARED) == -1).all()
    x, v, w = _flying_state()
    core = state_vector(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3)
    u = input_vector(steering=0.1, length=float(np.linalg.norm(x)), reelout_speed=2.0)
    assert hx(core, u, pack_parameters(SYSTEM))[pm.Z_AIRSPEED_NOISE_SCALE] == 1.0
    layout = spec.Layout(("airspeed_scale",))
    p = pack_parameters(SYSTEM, layout=layout)
    one = hx(np.concatenate([core, [1.0]]), u, p)
    low = hx(np.concatenate([core, [0.75]]), u, p)
    assert low[pm.Z_AIRSPEED_NOISE_SCALE] == pytest.approx(0.5625, rel=1e-15)
    assert low[Z_AIRSPEED_SQUARED] == pytest.approx(0.5625 * one[Z_AIRSPEED_SQUARED],
                                                    rel=1e-12)


def test_radial_speed_offset_adds_to_the_drum_speed_and_relaxes():
    from kitewind.model import RADIAL_SPEED_TIME, spec  # noqa: PLC0415

    layout = spec.Layout(("radial_speed_offset",))
    p = pack_parameters(SYSTEM, layout=layout)
    i = layout.index("radial_speed_offset")
    x = np.array([150.0, 20.0, 180.0])
    r = np.linalg.norm(x)
    core = state_vector(x, np.array([0.0, 20.0, 0.0]), np.array([8.0, 0.0]), c_L=0.8,
                        c_D=0.15, c_u=0.3)
    q = np.concatenate([core, [0.4]])
    u = input_vector(steering=0.0, length=r, reelout_speed=2.0)
    dt = 0.01
    out = fx(q, u, p, dt)
    rhat = out[IX] / np.linalg.norm(out[IX])
    assert rhat @ out[IV] == pytest.approx(2.0 + 0.4, abs=1e-12)
    assert out[i] == pytest.approx(0.4 * math.exp(-dt / RADIAL_SPEED_TIME), rel=1e-14)
    # without the state the drum's speed alone
    plain = fx(core, u, pack_parameters(SYSTEM), dt)
    assert (plain[IX] / np.linalg.norm(plain[IX])) @ plain[IV] == pytest.approx(2.0, abs=1e-12)


def test_line_turn_state_relaxes_within_the_line_drag_time():
    # The `state` angle model's turn relaxes to the quasi-static one within 0.7 tau_d, tau_d
    # = L^2 int c(s) s (1 - s) ds / T the time the line's drag needs to carry a crosswind
    # motion of the kite to the ground, c(s) the drag's change with the element's velocity
    # (a tensor in the plane normal to the line), for each of its principal directions. In
    # still air, with the kite moving crosswind at v (here in azimuth), the element at s
    # meets -s v: along the motion c(s) = k (s v + s v) = 2 k s v, so the integral is
    # k v / 6 (Gauss-Legendre of 5 points is exact for that cubic); across the motion (in
    # elevation) c(s) = k s v, half of it; no cross term.
    from kitewind.model import pointmass as pm
    from kitewind.model import spec

    layout = spec.Layout(("elevation_turn", "azimuth_turn"))
    p = pack_parameters(SYSTEM, layout=layout, angle_model="state")
    length, el, v, tension = 300.0, math.radians(30.0), 20.0, 1500.0
    r = (math.cos(el), 0.0, math.sin(el))
    args = (r[0], r[1], r[2], length, 0.0, v, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            p[pm.P_ANGLE_MU], p[pm.P_ANGLE_DIAMETER], p)
    *load, d_ee, d_aa, d_ea = pm._line_loads(*args)
    k = 0.5 * p[P_RHO] * p[pm.P_ANGLE_DIAMETER] * p[P_TETHER_CD]
    assert d_aa == pytest.approx(k * v / 6.0, rel=1e-12)
    assert d_ee == pytest.approx(k * v / 12.0, rel=1e-12)
    assert d_ea == pytest.approx(0.0, abs=1e-15)
    assert tuple(load) == pm._line_ground_load(*args)  # the same loads, to the bit
    # one step of fx moves the turn states towards the line's quasi-static turn by
    # 1 - exp(-dt / (0.7 tau)), tau from the propagated state and the measured tension: the
    # azimuth's part (along the motion, here the azimuth) with the slower drag time, the
    # elevation's (across it) with the faster
    q = np.zeros(layout.n)
    q[:NX] = state_vector(length * np.array(r), np.array([0.0, v, 0.0]), np.array([0.0, 0.0]),
                          c_L=0.8, c_D=0.15, c_u=0.0)
    u = input_vector(length=length, reelout_speed=0.0, angle_line_tension=tension)
    dt = 0.01
    out = fx(q, u, p, dt)
    d_el, d_az, t_used, tau_d = pm._line_turn(out, u, 0.0, p)
    *_, tau_x, b_el, b_az = pm._line_turn_full(out, u, 0.0, p)
    assert t_used == tension
    assert abs(b_el) < 1e-3 and abs(b_az) == pytest.approx(1.0, abs=1e-6)  # the motion
    r_new = float(np.linalg.norm(out[IX]))
    line = pm._line_length(r_new, p)
    scale = line / r_new  # the kite's velocity and acceleration at the line's end
    d_ee, d_aa, d_ea = pm._line_loads(*(out[IX] / r_new), line, *(out[IV] * scale),
                                      *(out[IA] * scale), 0.0, 0.0, 0.0, p[pm.P_ANGLE_MU],
                                      p[pm.P_ANGLE_DIAMETER], p)[3:]
    slow = np.linalg.eigvalsh(np.array([[d_ee, d_ea], [d_ea, d_aa]]))[1]
    assert tau_d == pytest.approx(line**2 * slow / tension, rel=1e-12)
    assert 0.05 < tau_d < 5.0
    assert tau_x == pytest.approx(0.5 * tau_d, rel=1e-9)  # still air: across is half
    g = 1.0 - math.exp(-dt / (pm.LINE_RELAXATION * tau_d))
    gx = 1.0 - math.exp(-dt / (pm.LINE_RELAXATION * tau_x))
    i = layout.index("elevation_turn")
    assert abs(d_el) > 1e-4 and abs(d_az) > 1e-4  # weight and drag turn the line
    # the deviation (from zero turn) split along the slow direction b and across it, in
    # (elevation, azimuth x cos elevation); the step's gravity tilts b by 4e-4 rad
    ce = math.hypot(out[IX][0], out[IX][1]) / float(np.linalg.norm(out[IX]))
    dev = np.array([d_el, d_az * ce])
    b = np.array([b_el, b_az])
    along = (dev @ b) * b
    moved = g * along + gx * (dev - along)
    assert out[i] == pytest.approx(moved[0], rel=1e-12)
    assert out[i + 1] == pytest.approx(moved[1] / ce, rel=1e-12)
    assert out[i] == pytest.approx(gx * d_el, rel=2e-3)  # mostly across: the faster one
    assert out[i + 1] == pytest.approx(g * d_az, rel=2e-3)


def test_line_relaxation_matches_a_drag_damped_line():
    # the quasi-static turn's lag and a relaxation of 0.7 tau_d give the ground slope of a
    # drag-damped line whose end moves, kL / sinh(kL) with (kL)^2 = 6 i omega tau_d, to
    # within 0.2 % in magnitude and 0.4 deg in phase up to omega tau_d = 0.5 (a relaxation of
    # tau_d, or none, is 6-17 % off there)
    from kitewind.model import pointmass as pm

    for wt in (0.1, 0.25, 0.5):
        kl = np.sqrt(6j * wt)
        exact = kl / np.sinh(kl)
        model = 1.0 + (-1j * wt) / (1.0 + 1j * wt * pm.LINE_RELAXATION)
        assert abs(model) == pytest.approx(abs(exact), rel=2e-3)
        assert np.degrees(abs(np.angle(model / exact))) < 0.4
    for f in (0.0, 1.0):
        assert abs(abs(1.0 + (-0.5j) / (1.0 + 0.5j * f)) / abs(np.sqrt(3j) / np.sinh(
            np.sqrt(3j))) - 1.0) > 0.05


def test_the_line_takes_its_power_law_through_the_anemometer():
    # the one-wind model's line: the power law through the ground anemometer's speed (input)
    # at its height and the wind at the kite, per state, instead of the fixed exponent
    x, v, w = _flying_state()
    q = state_vector(x, v, w, c_L=0.8, c_D=0.15, c_u=0.3)
    length = float(np.linalg.norm(x))
    z_a = 10.0
    speed = float(np.hypot(*w))

    def step(exponent, anemometer):
        p = pack_parameters(SYSTEM, line_shear_exponent=exponent,
                            line_anemometer_height=z_a if anemometer is not None else 0.0)
        u = input_vector(steering=0.1, length=length, reelout_speed=1.0,
                         anemometer=np.nan if anemometer is None else anemometer)
        return fx(q, u, p, 0.01), hx(q, u, p)

    for alpha in (0.0, 0.1, 0.3):
        # an anemometer that reads that law's wind at its height gives that exponent
        reading = speed * (z_a / x[2]) ** alpha
        fixed, with_anemometer = step(alpha, None), step(1.0 / 7.0, reading)
        # hx at the state's height exactly; fx evaluates the wind after its kinematic step,
        # a few centimetres higher, where the law through the reading differs by ~1e-8
        np.testing.assert_allclose(with_anemometer[1], fixed[1], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(with_anemometer[0], fixed[0], rtol=1e-6, atol=1e-9)
    # the line's wind moves the kite's dynamics: 1/7 and 0.3 give different steps
    assert not np.allclose(step(1.0 / 7.0, None)[0], step(0.3, None)[0], rtol=1e-9)
    # a reading above the kite's wind clips at a uniform line; no reading: the fixed exponent
    np.testing.assert_allclose(step(1.0 / 7.0, 2.0 * speed)[0], step(0.0, None)[0],
                               rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(step(1.0 / 7.0, np.nan)[0], step(1.0 / 7.0, None)[0],
                               rtol=0, atol=0)
    with pytest.raises(ValueError, match="line_anemometer_height"):
        pack_parameters(SYSTEM, line_anemometer_height=-1.0)
