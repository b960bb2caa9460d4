"""Point-mass tethered-kite model of the estimator (Ranneberg, section 2), compiled.

Pure numerics: arrays in, arrays out, no file formats. The filter calls :func:`fx` and
:func:`hx` (numba ``@njit(cache=True)``; ``fx_into`` / ``hx_into`` write into a given array
and allocate nothing; ``fx_hx_into`` fuses a step and the measurement of its result);
tests and users call the plain-Python wrappers :func:`aerodynamic_force`,
:func:`tether_tension`, :func:`kite_acceleration`.

State ``q`` (``NX = 14``)
-------------------------
=========  =====================================  ======================================
index      names                                   meaning
=========  =====================================  ======================================
``IX``     ``position_x, position_y, position_z``  kite position, ground frame [m]
``IV``     ``velocity_x, velocity_y, velocity_z``  kite velocity [m/s]
``IA``     ``acceleration_x/y/z``                  kinematic acceleration [m/s^2]
``IW``     ``wind_x, wind_y``                      horizontal wind at the kite [m/s]
``ICL``    ``c_L``                                 lift coefficient [-]
``ICD``    ``c_D``                                 drag coefficient [-]
``ICU``    ``c_u``                                 roll angle per unit steering [rad]
=========  =====================================  ======================================

Input ``u`` (``NU = 6``), sampled at the time of the state ``fx`` returns / ``hx`` measures
-------------------------------------------------------------------------------------------
``U_STEERING`` steering input (-1 full left .. 1 full right) [-];
``U_LENGTH`` tether length ``L`` [m]; ``U_REELOUT_SPEED`` ``dL/dt`` [m/s];
``U_REELOUT_ACCELERATION`` ``d2L/dt2`` [m/s^2]; ``U_TORQUE`` braking torque at the drum
``T`` [N m] (positive opposes reel-out, as ``winch_torque`` in the nomenclature);
``U_MODE`` ``MODE_REEL_SPEED`` (0) or ``MODE_TORQUE`` (1).
Inputs a mode does not use may be NaN. In reel-speed mode a NaN length or speed skips the
projection for that step (a missing sample).

Parameters ``p`` (``NP``), from :func:`pack_parameters`
--------------------------------------------------------
``P_RHO`` air density [kg/m^3], ``P_AREA`` kite area ``A`` [m^2], ``P_KITE_MASS`` ``m_k`` [kg],
``P_KITE_VOLUME`` ``V`` [m^3], ``P_TETHER_MU`` mass per length ``mu`` [kg/m],
``P_TETHER_DIAMETER`` ``d`` [m], ``P_TETHER_CD`` ``c_Ds`` [-], ``P_DRUM_INERTIA`` ``J``
[kg m^2], ``P_DRUM_RADIUS`` ``R`` [m], ``P_GRAVITY`` ``g`` [m/s^2],
``P_TETHER_DRAG_WEIGHTING`` (1: virtual-work weighting, 0: the paper's unweighted integral),
``P_TETHER_DRAG_NORMAL`` (1: only the component of the relative wind normal to the tether,
0: the full vector as in the paper).

Physics
-------
Airspeed ``v_a = w - v`` with ``w = (w_x, w_y, 0)`` in the filter (a simulator may pass a 3-D
wind to the kernels). Drag ``F_D = 1/2 rho A c_D |v_a| v_a``; lift
``F_L = 1/2 rho A c_L |v_a|^2 Z`` (the paper prints ``c_L`` twice: a typo). ``Z0`` is the unit
vector perpendicular to ``v_a`` in the plane of ``v_a`` and ``r = x/|x|``, with ``Z0 . r > 0``
(away from the ground station). ``Z`` is ``Z0`` rolled about the kite's forward axis
``f = -v_a/|v_a|`` by ``psi = c_u u``::

    Z = Z0 cos(psi) + (f x Z0) sin(psi)

**Roll sign**: ``f x Z0`` is the kite's right wing (a pilot in the kite faces ``f``, head
along ``Z0``, away from the ground station), so positive ``u`` tilts the lift to the kite's
right and the kite turns right. On the tether sphere with course angle
``chi = atan2(v . e_azimuth, v . e_elevation)``, positive ``u`` increases ``chi``.

Tether drag, with ``sigma = s/L`` and the wind at the kite along the whole tether::

    F_Ds = 1/2 rho d c_Ds L int_0^1 g(sigma) |w - sigma v| (w - sigma v) dsigma

by 5-point Gauss-Legendre quadrature (relative error about 1e-5 for a smooth integrand, at
worst 0.4 % when ``w = sigma v`` somewhere along the tether puts a kink in it). The paper
applies the plain integral (``g = 1``) at the kite. By default kitewind uses
``g(sigma) = sigma``, the generalised force of a straight tether pivoting at the ground
(virtual work ``delta x_s = sigma delta x``): the same weighting that puts ``mu L / 2`` of
the tether weight and ``mu L / 3`` of its kinetic mass at the kite, so drag, weight and
inertia are lumped consistently. ``P_TETHER_DRAG_WEIGHTING = 0`` restores the paper's form.

Masses: kinetic ``m = m_k + rho V + mu L / 3``, gravity on ``m_k + mu L / 2``; the model's
tether length is ``L = |x|`` (after the projection in reel-speed mode it equals the input).

Constraint and winch. ``|x| = L`` differentiated twice gives
``r . x'' = L'' - (|v|^2 - (r . v)^2) / L`` (the paper's ``x^T x'' = L L''`` drops this
centripetal term, about 4.5 m/s^2 at 30 m/s on 200 m). The kite obeys
``m x'' = F - lambda r`` with ``F = F_L + F_D + F_Ds - (m_k + mu L/2) g e_z`` and ``lambda``
the tension (positive pulls the kite toward the station). With ``v_t^2 = |v|^2 - (r . v)^2``:

* torque mode, drum ``J L'' / R = R lambda - T``::

      lambda = (J (r . F + m v_t^2 / L) + m R T) / (J + m R^2)

  ``J -> inf`` is the rigid rod ``lambda = r . F + m v_t^2 / L``; ``J -> 0`` gives
  ``lambda = T / R``. Our ``T`` is the braking torque; the paper's ``T`` drives reel-out
  (``T_paper = -T``): its equation ``J/R L'' - R lambda = T_paper`` and its limit
  ``F_S = -T_paper/R`` agree with this, while its matrix prints ``+R`` in the second row (a
  sign slip, as is the missing centripetal term).
* reel-speed mode, ``L''`` an input::

      lambda = r . F + m v_t^2 / L - m L''

The acceleration is ``a = (F - lambda r) / m`` in both modes.

Discrete step (``fx``), from ``q_k`` and the inputs at ``t_{k+1}``::

    x' = x + dt v + dt^2/2 a,   v' = v + dt a          (a = state acceleration a_k)
    reel-speed mode: x' <- L x'/|x'|,  v' <- v' + (Ldot - r.v') r   (projection)
    a' = model acceleration at (x', v', w, c_L, c_D, c_u; u_{k+1})

so the acceleration carried in the state (with the filter's process noise on it) drives the
kinematics, the acceleration measurement acts on it directly, and one model evaluation per
sigma point is needed. The projection makes ``|x| = L`` and ``r . v = Ldot`` exact after every
reel-speed step, so the constraint cannot drift. In torque mode the length is the kite's
``|x|``, integrated from the drum dynamics; nothing is projected. The truncation error of the
step is ``O(dt^2)`` per step in ``v`` (a ``dt/2`` lag of the acceleration), small against the
process noise at 100 Hz; on a circle of angular rate ``omega`` the step gains kinetic energy by
a factor ``1 + (omega dt)^2`` per step (2e-6 at 30 m/s on 200 m). The point-mass simulator
integrates the same ODE with RK4.

Local instability (a property of this lift model, also the paper's). With ``theta`` the angle
between ``v_a`` and ``r``, a velocity change perpendicular to the plane of ``v_a`` and ``r``
turns ``Z0`` by ``cot(theta)`` times the turn of ``v_a``, in the direction that pushes the kite
further the same way: the continuous dynamics has a real positive eigenvalue of about
``|F_L| cos(theta) / (m |v_a| sin(theta))``. In crosswind flight (``theta`` near 80-90 deg)
it is negligible; with the airflow within about 30 deg of the tether (a slow kite low in the
power zone, or an estimate whose velocity is badly off) it reaches 10-80 1/s on the EK30
(per-step growth 1.1-1.8 at 100 Hz). A filter whose velocity uncertainty is allowed to grow
to several m/s can be carried off by it. The point-mass simulator's flights stay out of it
(theta >= 45 deg 99 % of the time at 6 m/s, never below 30 deg).

``hx`` gives ``NZ = 15`` measurements, order fixed (``MEASUREMENT_NAMES``): tether length
``|x|``, elevation ``asin(z/|x|)``, azimuth ``atan2(y, x)``, tether force ``lambda`` (the
model tension at the drum; tether weight and drag enter only through their lumped share at the
kite, there is no separate along-line correction), acceleration (``a`` from the state,
kinematic, ground frame), airspeed squared ``|w - v|^2``, GPS position ``x``, GPS velocity
``v``, and, appended as the 15th, the reel-out speed ``r . v``. ``ANGLE_MASK`` marks the
elevation and azimuth, whose residuals must be wrapped.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numba
import numpy as np

__all__ = [
    "ANGLE_MASK", "IA", "ICD", "ICL", "ICU", "INPUT_NAMES", "IV", "IW", "IX",
    "MEASUREMENT_NAMES", "MODE_REEL_SPEED", "MODE_TORQUE", "NP", "NU", "NX", "NZ",
    "PARAMETER_NAMES", "STATE_NAMES",
    "P_AREA", "P_DRUM_INERTIA", "P_DRUM_RADIUS", "P_GRAVITY", "P_KITE_MASS", "P_KITE_VOLUME",
    "P_RHO", "P_TETHER_CD", "P_TETHER_DIAMETER", "P_TETHER_DRAG_NORMAL",
    "P_TETHER_DRAG_WEIGHTING", "P_TETHER_MU", "P_TETHER_SAG",
    "U_LENGTH", "U_MODE", "U_REELOUT_ACCELERATION", "U_REELOUT_SPEED", "U_STEERING",
    "U_TORQUE",
    "Z_ACCELERATION", "Z_AIRSPEED_SQUARED", "Z_AZIMUTH", "Z_ELEVATION", "Z_FORCE",
    "Z_GPS_POSITION", "Z_GPS_VELOCITY", "Z_LENGTH", "Z_REELOUT_SPEED",
    "AerodynamicForces", "aerodynamic_force", "constrain", "fx", "fx_hx_into", "fx_into", "hx",
    "hx_into",
    "input_matrix", "input_vector", "kite_acceleration", "model_acceleration", "pack_parameters",
    "state_vector", "tether_tension",
]

# ----------------------------------------------------------------------------- layout
IX = slice(0, 3)
IV = slice(3, 6)
IA = slice(6, 9)
IW = slice(9, 11)
ICL = 11
ICD = 12
ICU = 13
NX = 14
STATE_NAMES: tuple[str, ...] = (
    "position_x", "position_y", "position_z",
    "velocity_x", "velocity_y", "velocity_z",
    "acceleration_x", "acceleration_y", "acceleration_z",
    "wind_x", "wind_y", "c_L", "c_D", "c_u",
)

U_STEERING = 0
U_LENGTH = 1
U_REELOUT_SPEED = 2
U_REELOUT_ACCELERATION = 3
U_TORQUE = 4
U_MODE = 5
NU = 6
INPUT_NAMES: tuple[str, ...] = (
    "steering_input", "tether_length", "tether_reelout_speed", "tether_reelout_acceleration",
    "winch_torque", "winch_mode",
)
MODE_REEL_SPEED = 0.0
MODE_TORQUE = 1.0

P_RHO = 0
P_AREA = 1
P_KITE_MASS = 2
P_KITE_VOLUME = 3
P_TETHER_MU = 4
P_TETHER_DIAMETER = 5
P_TETHER_CD = 6
P_DRUM_INERTIA = 7
P_DRUM_RADIUS = 8
P_GRAVITY = 9
P_TETHER_DRAG_WEIGHTING = 10
P_TETHER_DRAG_NORMAL = 11
P_TETHER_SAG = 12
NP = 13
PARAMETER_NAMES: tuple[str, ...] = (
    "air_density", "kite_area", "kite_mass", "kite_volume", "tether_mass_per_length",
    "tether_diameter", "tether_drag_coefficient", "drum_inertia", "drum_radius", "gravity",
    "tether_drag_weighting", "tether_drag_normal", "tether_sag",
)

Z_LENGTH = 0
Z_ELEVATION = 1
Z_AZIMUTH = 2
Z_FORCE = 3
Z_ACCELERATION = slice(4, 7)
Z_AIRSPEED_SQUARED = 7
Z_GPS_POSITION = slice(8, 11)
Z_GPS_VELOCITY = slice(11, 14)
Z_REELOUT_SPEED = 14
NZ = 15
MEASUREMENT_NAMES: tuple[str, ...] = (
    "tether_length", "tether_elevation", "tether_azimuth", "tether_force",
    "acceleration_x", "acceleration_y", "acceleration_z", "airspeed_squared",
    "gps_position_x", "gps_position_y", "gps_position_z",
    "gps_velocity_x", "gps_velocity_y", "gps_velocity_z",
    "tether_reelout_speed",
)
ANGLE_MASK = np.zeros(NZ, dtype=np.bool_)
ANGLE_MASK[Z_ELEVATION] = True
ANGLE_MASK[Z_AZIMUTH] = True

# 5-point Gauss-Legendre on [0, 1]
_GL_X = np.array([-0.9061798459386640, -0.5384693101056831, 0.0,
                  0.5384693101056831, 0.9061798459386640])
_GL_W = np.array([0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                  0.4786286704993665, 0.2369268850561891])
_QUAD_S = 0.5 * (_GL_X + 1.0)
_QUAD_W = 0.5 * _GL_W

_EPS = 1e-9


# ----------------------------------------------------------------------------- kernels
@numba.njit(cache=True)
def _external_force(x0, x1, x2, v0, v1, v2, w0, w1, w2, c_l, c_d, c_u, steer, p):
    """Total external force on the kite (lift, drag, tether drag, gravity).

    Returns ``(F0, F1, F2, |v_a|^2, r)`` with ``r = |x|``. [N], [m^2/s^2], [m]
    """
    r = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    if r < _EPS:
        r = _EPS
    inv_r = 1.0 / r
    rx = x0 * inv_r
    ry = x1 * inv_r
    rz = x2 * inv_r
    rho = p[P_RHO]
    # airspeed v_a = w - v
    a0 = w0 - v0
    a1 = w1 - v1
    a2 = w2 - v2
    va2 = a0 * a0 + a1 * a1 + a2 * a2
    va = math.sqrt(va2)
    f0 = 0.0
    f1 = 0.0
    f2 = 0.0
    if va > _EPS:
        inv_va = 1.0 / va
        e0 = a0 * inv_va
        e1 = a1 * inv_va
        e2 = a2 * inv_va
        # Z0: r minus its component along e, normalised (away from the station)
        re = rx * e0 + ry * e1 + rz * e2
        z0 = rx - re * e0
        z1 = ry - re * e1
        z2 = rz - re * e2
        nz = math.sqrt(z0 * z0 + z1 * z1 + z2 * z2)
        if nz < 1e-12:  # airspeed along the tether: use the vertical instead
            z0 = -e2 * e0
            z1 = -e2 * e1
            z2 = 1.0 - e2 * e2
            nz = math.sqrt(z0 * z0 + z1 * z1 + z2 * z2) + 1e-300
        inv_nz = 1.0 / nz
        z0 *= inv_nz
        z1 *= inv_nz
        z2 *= inv_nz
        # right wing = f x Z0 with f = -e
        s0 = -(e1 * z2 - e2 * z1)
        s1 = -(e2 * z0 - e0 * z2)
        s2 = -(e0 * z1 - e1 * z0)
        psi = c_u * steer
        cp = math.cos(psi)
        sp = math.sin(psi)
        q = 0.5 * rho * p[P_AREA]
        lift = q * c_l * va2
        drag = q * c_d * va
        f0 = lift * (cp * z0 + sp * s0) + drag * a0
        f1 = lift * (cp * z1 + sp * s1) + drag * a1
        f2 = lift * (cp * z2 + sp * s2) + drag * a2
    # tether drag: 1/2 rho d c_Ds L int g(s) |w - s v| (w - s v) ds
    kd = 0.5 * rho * p[P_TETHER_DIAMETER] * p[P_TETHER_CD] * r
    if kd > 0.0:
        weighted = p[P_TETHER_DRAG_WEIGHTING] > 0.5
        normal = p[P_TETHER_DRAG_NORMAL] > 0.5
        t0 = 0.0
        t1 = 0.0
        t2 = 0.0
        for i in range(_QUAD_S.shape[0]):
            s = _QUAD_S[i]
            u0 = w0 - s * v0
            u1 = w1 - s * v1
            u2 = w2 - s * v2
            if normal:
                ur = u0 * rx + u1 * ry + u2 * rz
                u0 -= ur * rx
                u1 -= ur * ry
                u2 -= ur * rz
            g = _QUAD_W[i] * math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
            if weighted:
                g *= s
            t0 += g * u0
            t1 += g * u1
            t2 += g * u2
        f0 += kd * t0
        f1 += kd * t1
        f2 += kd * t2
    # gravity on the kite and half the tether
    f2 -= (p[P_KITE_MASS] + 0.5 * p[P_TETHER_MU] * r) * p[P_GRAVITY]
    return f0, f1, f2, va2, r


@numba.njit(cache=True)
def _acceleration(x0, x1, x2, v0, v1, v2, w0, w1, w2, c_l, c_d, c_u, steer, lddot, torque,
                  mode, p):
    """Model acceleration and tension. Returns ``(a0, a1, a2, lambda, |v_a|^2)``."""
    f0, f1, f2, va2, r = _external_force(x0, x1, x2, v0, v1, v2, w0, w1, w2, c_l, c_d, c_u,
                                         steer, p)
    inv_r = 1.0 / r
    rx = x0 * inv_r
    ry = x1 * inv_r
    rz = x2 * inv_r
    m = p[P_KITE_MASS] + p[P_RHO] * p[P_KITE_VOLUME] + p[P_TETHER_MU] * r * (1.0 / 3.0)
    rf = rx * f0 + ry * f1 + rz * f2
    vr = rx * v0 + ry * v1 + rz * v2
    vt2 = v0 * v0 + v1 * v1 + v2 * v2 - vr * vr
    if vt2 < 0.0:
        vt2 = 0.0
    rod = rf + m * vt2 * inv_r
    if mode > 0.5:
        j = p[P_DRUM_INERTIA]
        rad = p[P_DRUM_RADIUS]
        lam = (j * rod + m * rad * torque) / (j + m * rad * rad)
    else:
        lam = rod - m * lddot
    inv_m = 1.0 / m
    a0 = (f0 - lam * rx) * inv_m
    a1 = (f1 - lam * ry) * inv_m
    a2 = (f2 - lam * rz) * inv_m
    return a0, a1, a2, lam, va2


@numba.njit(cache=True)
def fx_into(q, u, p, dt, out):
    """One filter step, written into ``out`` (see the module docstring). Returns ``out``."""
    _step(q, u, p, dt, out)
    return out


@numba.njit(cache=True)
def fx_hx_into(q, u, p, dt, out, z):
    """``fx_into`` and the measurements of the new state with the same inputs, fused.

    Equal to ``fx_into(q, u, p, dt, out)`` followed by ``hx_into(out, u, p, z)`` but with one
    model evaluation instead of two (about 40 % cheaper), for filters that measure the
    propagated sigma points without redrawing them.
    """
    lam, va2 = _step(q, u, p, dt, out)
    _write_measurements(out, lam, va2, p, z)
    return out


@numba.njit(cache=True)
def _step(q, u, p, dt, out):
    for i in range(NX):
        out[i] = q[i]
    h2 = 0.5 * dt * dt
    x0 = q[0] + dt * q[3] + h2 * q[6]
    x1 = q[1] + dt * q[4] + h2 * q[7]
    x2 = q[2] + dt * q[5] + h2 * q[8]
    v0 = q[3] + dt * q[6]
    v1 = q[4] + dt * q[7]
    v2 = q[5] + dt * q[8]
    mode = u[U_MODE]
    if mode <= 0.5:
        length = u[U_LENGTH]
        speed = u[U_REELOUT_SPEED]
        r = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
        if length > 0.0 and r > _EPS:
            k = length / r
            x0 *= k
            x1 *= k
            x2 *= k
            if speed == speed:  # not NaN
                inv_l = 1.0 / length
                rx = x0 * inv_l
                ry = x1 * inv_l
                rz = x2 * inv_l
                dv = speed - (rx * v0 + ry * v1 + rz * v2)
                v0 += dv * rx
                v1 += dv * ry
                v2 += dv * rz
    a0, a1, a2, lam, va2 = _acceleration(x0, x1, x2, v0, v1, v2, q[9], q[10], 0.0, q[ICL],
                                         q[ICD], q[ICU], u[U_STEERING],
                                         u[U_REELOUT_ACCELERATION], u[U_TORQUE], mode, p)
    out[0] = x0
    out[1] = x1
    out[2] = x2
    out[3] = v0
    out[4] = v1
    out[5] = v2
    out[6] = a0
    out[7] = a1
    out[8] = a2
    return lam, va2


@numba.njit(cache=True)
def fx(q, u, p, dt):
    """State at ``t_{k+1}`` from ``q_k`` and the inputs at ``t_{k+1}`` (new array).

    Parameters
    ----------
    q : ndarray, shape (NX,)
        State at ``t_k``.
    u : ndarray, shape (NU,)
        Inputs at ``t_{k+1}`` (layout ``U_*``).
    p : ndarray, shape (NP,)
        Parameters from :func:`pack_parameters`.
    dt : float
        Step. [s]
    """
    out = np.empty(NX)
    return fx_into(q, u, p, dt, out)


@numba.njit(cache=True)
def hx_into(q, u, p, out):
    """All ``NZ`` measurements of state ``q`` with inputs ``u``, written into ``out``."""
    a0, a1, a2, lam, va2 = _acceleration(q[0], q[1], q[2], q[3], q[4], q[5], q[9], q[10], 0.0,
                                         q[ICL], q[ICD], q[ICU], u[U_STEERING],
                                         u[U_REELOUT_ACCELERATION], u[U_TORQUE], u[U_MODE], p)
    return _write_measurements(q, lam, va2, p, out)


@numba.njit(cache=True)
def _write_measurements(q, lam, va2, p, out):
    x0 = q[0]
    x1 = q[1]
    x2 = q[2]
    r = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    if r < _EPS:
        r = _EPS
    # direction of the line at the ground: the chord, or (P_TETHER_SAG) the chord turned by
    # the sag of a taut line under its distributed load (see _ground_tangent)
    t0 = x0 / r
    t1 = x1 / r
    t2 = x2 / r
    if p[P_TETHER_SAG] > 0.0:
        t0, t1, t2 = _ground_tangent(t0, t1, t2, r, q[3], q[4], q[5], q[9], q[10], lam, p)
    s = t2
    if s > 1.0:
        s = 1.0
    elif s < -1.0:
        s = -1.0
    out[0] = r
    out[1] = math.asin(s)
    out[2] = math.atan2(t1, t0)
    out[3] = lam
    out[4] = q[6]
    out[5] = q[7]
    out[6] = q[8]
    out[7] = va2
    out[8] = x0
    out[9] = x1
    out[10] = x2
    out[11] = q[3]
    out[12] = q[4]
    out[13] = q[5]
    out[14] = (x0 * q[3] + x1 * q[4] + x2 * q[5]) / r
    return out


@numba.njit(cache=True)
def _ground_tangent(r0, r1, r2, length, v0, v1, v2, w0, w1, lam, p):
    """Unit tangent of the tether at the ground for a taut line with distributed load.

    A string of length ``L`` under tension ``T`` with a uniform load ``q`` per length
    perpendicular to its chord leaves its ends at ``q L / (2 T)`` from the chord, towards
    the load (the parabola of small sag). The load is the line's weight ``mu g`` and its
    aerodynamic drag, taken at the middle of the line, ``1/2 rho d c_Ds |w - v/2| (w - v/2)``
    (the relative wind of a straight line pivoting at the ground). So the measured angles
    sag below the chord and lag behind the kite, as on a real line; with ``P_TETHER_SAG = 0``
    the model measures the chord, as the paper does.
    """
    mu = p[P_TETHER_MU]
    g = p[P_GRAVITY]
    # P_TETHER_SAG: 1 weight and drag, 2 weight only
    k = 0.5 * p[P_RHO] * p[P_TETHER_DIAMETER] * p[P_TETHER_CD] if p[P_TETHER_SAG] < 1.5 else 0.0
    a0 = w0 - 0.5 * v0
    a1 = w1 - 0.5 * v1
    a2 = -0.5 * v2
    sp = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    q0 = k * sp * a0
    q1 = k * sp * a1
    q2 = k * sp * a2 - mu * g
    dot = q0 * r0 + q1 * r1 + q2 * r2
    q0 -= dot * r0
    q1 -= dot * r1
    q2 -= dot * r2
    tension = lam if lam > 1.0 else 1.0
    c = length / (2.0 * tension)
    t0 = r0 + c * q0
    t1 = r1 + c * q1
    t2 = r2 + c * q2
    nt = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    return t0 / nt, t1 / nt, t2 / nt


@numba.njit(cache=True)
def hx(q, u, p):
    """Measurement vector ``(NZ,)`` of state ``q`` with inputs ``u`` (new array)."""
    out = np.empty(NZ)
    return hx_into(q, u, p, out)


@numba.njit(cache=True)
def model_acceleration(q, u, p):
    """Model acceleration ``(3,)`` and tension at state ``q`` (no projection).

    Returns ``(a, lambda)``; use it to make a state's acceleration consistent.
    """
    a0, a1, a2, lam, va2 = _acceleration(q[0], q[1], q[2], q[3], q[4], q[5], q[9], q[10], 0.0,
                                         q[ICL], q[ICD], q[ICU], u[U_STEERING],
                                         u[U_REELOUT_ACCELERATION], u[U_TORQUE], u[U_MODE], p)
    a = np.empty(3)
    a[0] = a0
    a[1] = a1
    a[2] = a2
    return a, lam


@numba.njit(cache=True)
def constrain(q, length, speed):
    """Project position onto ``|x| = length`` and the radial velocity onto ``speed`` (in place).

    NaN ``length`` leaves the state unchanged; NaN ``speed`` projects only the position.
    """
    r = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2])
    if not (length > 0.0) or r < _EPS:
        return q
    for i in range(3):
        q[i] *= length / r
    if speed == speed:
        vr = (q[0] * q[3] + q[1] * q[4] + q[2] * q[5]) / length
        for i in range(3):
            q[3 + i] += (speed - vr) * q[i] / length
    return q


# ----------------------------------------------------------------------------- Python API
def pack_parameters(system: Any, *, gravity: float = 9.81,
                    tether_drag_weighting: str = "virtual-work",
                    tether_drag_normal: bool = False,
                    tether_sag: bool | str = False) -> np.ndarray:
    """Parameter vector ``p`` of the model from a system description.

    Parameters
    ----------
    system : System
        :class:`kitewind.data_formats.systems.System`, or any object with the attributes
        ``air_density``, ``kite_area``, ``kite_mass``, ``kite_volume``,
        ``tether_mass_per_length``, ``tether_diameter``, ``tether_drag_coefficient``,
        ``drum_inertia``, ``drum_radius``.
    gravity : float
        Gravitational acceleration. [m/s^2]
    tether_drag_weighting : {"virtual-work", "paper"}
        ``"virtual-work"`` weights the tether drag integrand by ``s/L`` (default);
        ``"paper"`` applies the unweighted integral at the kite.
    tether_drag_normal : bool
        Use only the relative-wind component normal to the tether (cross-flow principle).
    tether_sag : bool or "weight"
        Measure the tether angles of the line at the ground, sagged and lagging under its
        weight and drag (True) or its weight only (``"weight"``) (:func:`_ground_tangent`),
        instead of the chord to the kite (False).

    Returns
    -------
    ndarray, shape (NP,)
        Layout ``P_*``.

    Raises
    ------
    ValueError
        On an unknown ``tether_drag_weighting``.
    """
    if tether_drag_weighting not in ("virtual-work", "paper"):
        raise ValueError(f"tether_drag_weighting must be 'virtual-work' or 'paper', "
                         f"got {tether_drag_weighting!r}")
    p = np.zeros(NP)
    p[P_RHO] = system.air_density
    p[P_AREA] = system.kite_area
    p[P_KITE_MASS] = system.kite_mass
    p[P_KITE_VOLUME] = system.kite_volume
    p[P_TETHER_MU] = system.tether_mass_per_length
    p[P_TETHER_DIAMETER] = system.tether_diameter
    p[P_TETHER_CD] = system.tether_drag_coefficient
    p[P_DRUM_INERTIA] = system.drum_inertia
    p[P_DRUM_RADIUS] = system.drum_radius
    p[P_GRAVITY] = gravity
    p[P_TETHER_DRAG_WEIGHTING] = 1.0 if tether_drag_weighting == "virtual-work" else 0.0
    p[P_TETHER_DRAG_NORMAL] = 1.0 if tether_drag_normal else 0.0
    p[P_TETHER_SAG] = {False: 0.0, True: 1.0, "weight": 2.0}[tether_sag]
    return p


def state_vector(position: np.ndarray, velocity: np.ndarray, wind: np.ndarray, *,
                 c_L: float, c_D: float, c_u: float,
                 acceleration: np.ndarray | None = None) -> np.ndarray:
    """Assemble a state ``q`` (``NX``) from its parts.

    Parameters
    ----------
    position, velocity : array (3,)
        Ground frame. [m], [m/s]
    wind : array (2,)
        Horizontal wind. [m/s]
    c_L, c_D : float
        Aerodynamic coefficients. [-]
    c_u : float
        Roll per unit steering. [rad]
    acceleration : array (3,), optional
        Defaults to zeros; see :func:`model_acceleration` to make it consistent. [m/s^2]
    """
    q = np.zeros(NX)
    q[IX] = position
    q[IV] = velocity
    if acceleration is not None:
        q[IA] = acceleration
    q[IW] = wind
    q[ICL], q[ICD], q[ICU] = c_L, c_D, c_u
    return q


def input_vector(*, steering: float = 0.0, length: float = math.nan,
                 reelout_speed: float = math.nan, reelout_acceleration: float = 0.0,
                 torque: float = math.nan, mode: str = "reel-speed") -> np.ndarray:
    """Assemble an input vector ``u`` (``NU``).

    Parameters
    ----------
    steering : float
        Steering input. [-]
    length, reelout_speed, reelout_acceleration : float
        Tether length, ``dL/dt``, ``d2L/dt2``. [m], [m/s], [m/s^2]
    torque : float
        Braking torque at the drum (positive opposes reel-out). [N m]
    mode : {"reel-speed", "torque"}
        Winch mode.
    """
    if mode not in ("reel-speed", "torque"):
        raise ValueError(f"mode must be 'reel-speed' or 'torque', got {mode!r}")
    u = np.empty(NU)
    u[U_STEERING] = steering
    u[U_LENGTH] = length
    u[U_REELOUT_SPEED] = reelout_speed
    u[U_REELOUT_ACCELERATION] = reelout_acceleration
    u[U_TORQUE] = torque
    u[U_MODE] = MODE_TORQUE if mode == "torque" else MODE_REEL_SPEED
    return u


def input_matrix(*, steering: np.ndarray, length: np.ndarray | None = None,
                 reelout_speed: np.ndarray | None = None,
                 reelout_acceleration: np.ndarray | None = None,
                 torque: np.ndarray | None = None, mode: str = "reel-speed",
                 dt: float | None = None, smoothing: float = 0.5) -> np.ndarray:
    """Input rows ``u[k]`` (``(k, NU)``) for a whole log on the filter clock.

    Parameters
    ----------
    steering : array (k,)
        Steering input; NaN (missing) becomes 0. [-]
    length, reelout_speed : array (k,), optional
        Tether length and reel-out speed; NaN marks a missing sample (the step then skips
        the projection). Required in reel-speed mode. [m], [m/s]
    reelout_acceleration : array (k,), optional
        ``d2L/dt2``; by default the derivative of ``reelout_speed`` (central differences over
        a centred moving average of ``smoothing`` seconds; NaN becomes 0: the term only moves
        the tension by ``m L''``, tens of newtons). [m/s^2]
    torque : array (k,), optional
        Braking torque at the drum; required in torque mode. [N m]
    mode : {"reel-speed", "torque"}
        Winch mode written into every row.
    dt : float, optional
        Clock step; needed when the reel acceleration is derived. [s]
    smoothing : float
        Width of the moving average before differentiating the speed. [s]

    Returns
    -------
    ndarray, shape (k, NU)

    Raises
    ------
    ValueError
        On an unknown mode, a missing input the mode needs, or mismatched lengths.
    """
    if mode not in ("reel-speed", "torque"):
        raise ValueError(f"mode must be 'reel-speed' or 'torque', got {mode!r}")
    steer = np.asarray(steering, dtype=float)
    k = steer.shape[0]

    def col(a: np.ndarray | None, name: str) -> np.ndarray:
        if a is None:
            return np.full(k, np.nan)
        a = np.asarray(a, dtype=float)
        if a.shape != (k,):
            raise ValueError(f"{name} has shape {a.shape}, expected ({k},)")
        return a

    u = np.empty((k, NU))
    u[:, U_STEERING] = np.nan_to_num(steer, nan=0.0)
    u[:, U_LENGTH] = col(length, "length")
    u[:, U_REELOUT_SPEED] = col(reelout_speed, "reelout_speed")
    u[:, U_TORQUE] = col(torque, "torque")
    if mode == "reel-speed" and (length is None or reelout_speed is None):
        raise ValueError("reel-speed mode needs length and reelout_speed")
    if mode == "torque" and torque is None:
        raise ValueError("torque mode needs torque")
    if reelout_acceleration is not None:
        acc = col(reelout_acceleration, "reelout_acceleration")
    elif reelout_speed is not None and k > 1:
        if dt is None or not dt > 0:
            raise ValueError("dt is needed to derive the reel-out acceleration")
        speed = u[:, U_REELOUT_SPEED].copy()
        n = max(1, int(round(smoothing / dt)))
        if n > 1:
            good = np.isfinite(speed)
            kernel = np.ones(n)
            num = np.convolve(np.where(good, speed, 0.0), kernel, mode="same")
            den = np.convolve(good.astype(float), kernel, mode="same")
            with np.errstate(invalid="ignore", divide="ignore"):
                speed = np.where(den > 0, num / den, np.nan)
        acc = np.gradient(speed, dt)
    else:
        acc = np.zeros(k)
    u[:, U_REELOUT_ACCELERATION] = np.nan_to_num(acc, nan=0.0, posinf=0.0, neginf=0.0)
    u[:, U_MODE] = MODE_TORQUE if mode == "torque" else MODE_REEL_SPEED
    return u


class AerodynamicForces(NamedTuple):
    """Force parts on the kite, ground frame. [N]

    Attributes
    ----------
    lift, drag, tether_drag, gravity, total : ndarray (3,)
    """

    lift: np.ndarray
    drag: np.ndarray
    tether_drag: np.ndarray
    gravity: np.ndarray
    total: np.ndarray


def _wind3(wind: np.ndarray) -> np.ndarray:
    w = np.zeros(3)
    wind = np.asarray(wind, dtype=float)
    w[: wind.size] = wind
    return w


def aerodynamic_force(position: np.ndarray, velocity: np.ndarray, wind: np.ndarray, *,
                      c_L: float, c_D: float, c_u: float, steering: float,
                      params: np.ndarray) -> AerodynamicForces:
    """Lift, drag, tether drag and gravity on the kite (plain-Python wrapper).

    Parameters
    ----------
    position, velocity : array (3,)
        Kite position and velocity, ground frame. [m], [m/s]
    wind : array (2,) or (3,)
        Wind at the kite (horizontal, or 3-D). [m/s]
    c_L, c_D : float
        Lift and drag coefficients. [-]
    c_u : float
        Roll angle per unit steering. [rad]
    steering : float
        Steering input. [-]
    params : ndarray (NP,)
        From :func:`pack_parameters`.

    Returns
    -------
    AerodynamicForces
        Parts and total (the total includes gravity). [N]
    """
    x = np.asarray(position, dtype=float)
    v = np.asarray(velocity, dtype=float)
    w = _wind3(wind)
    p = np.asarray(params, dtype=float)

    def total(pp: np.ndarray, cl: float, cd: float) -> np.ndarray:
        f = _external_force(x[0], x[1], x[2], v[0], v[1], v[2], w[0], w[1], w[2], cl, cd,
                            c_u, steering, pp)
        return np.array(f[:3])

    no_tether = p.copy()
    no_tether[P_TETHER_CD] = 0.0
    base = total(no_tether, 0.0, 0.0)  # gravity only
    lift = total(no_tether, c_L, 0.0) - base
    drag = total(no_tether, 0.0, c_D) - base
    full = total(p, c_L, c_D)
    tether = full - lift - drag - base
    return AerodynamicForces(lift=lift, drag=drag, tether_drag=tether, gravity=base, total=full)


def _accel_py(position, velocity, wind, c_L, c_D, c_u, steering, params, reelout_acceleration,
              torque, mode):
    x = np.asarray(position, dtype=float)
    v = np.asarray(velocity, dtype=float)
    w = _wind3(wind)
    if mode not in ("reel-speed", "torque"):
        raise ValueError(f"mode must be 'reel-speed' or 'torque', got {mode!r}")
    m = MODE_TORQUE if mode == "torque" else MODE_REEL_SPEED
    return _acceleration(x[0], x[1], x[2], v[0], v[1], v[2], w[0], w[1], w[2], c_L, c_D, c_u,
                         steering, reelout_acceleration, torque, m,
                         np.asarray(params, dtype=float))


def tether_tension(position: np.ndarray, velocity: np.ndarray, wind: np.ndarray, *,
                   c_L: float, c_D: float, c_u: float, steering: float, params: np.ndarray,
                   reelout_acceleration: float = 0.0, torque: float = 0.0,
                   mode: str = "reel-speed") -> float:
    """Model tether tension ``lambda`` (plain-Python wrapper; see the module docstring).

    Parameters
    ----------
    position, velocity, wind, c_L, c_D, c_u, steering, params
        As :func:`aerodynamic_force`.
    reelout_acceleration : float
        ``d2L/dt2`` (reel-speed mode). [m/s^2]
    torque : float
        Braking torque at the drum (torque mode). [N m]
    mode : {"reel-speed", "torque"}
        Winch mode.

    Returns
    -------
    float
        Tension, positive when the tether pulls the kite toward the station. [N]
    """
    return float(_accel_py(position, velocity, wind, c_L, c_D, c_u, steering, params,
                           reelout_acceleration, torque, mode)[3])


def kite_acceleration(position: np.ndarray, velocity: np.ndarray, wind: np.ndarray, *,
                      c_L: float, c_D: float, c_u: float, steering: float, params: np.ndarray,
                      reelout_acceleration: float = 0.0, torque: float = 0.0,
                      mode: str = "reel-speed") -> np.ndarray:
    """Model kite acceleration ``(F - lambda r)/m`` (plain-Python wrapper). [m/s^2]

    Parameters as :func:`tether_tension`.
    """
    a = _accel_py(position, velocity, wind, c_L, c_D, c_u, steering, params,
                  reelout_acceleration, torque, mode)
    return np.array(a[:3])
