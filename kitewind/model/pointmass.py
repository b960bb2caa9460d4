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

Input ``u`` (``NU``), sampled at the time of the state ``fx`` returns / ``hx`` measures
-------------------------------------------------------------------------------------
``U_STEERING`` steering input (-1 full left .. 1 full right) [-];
``U_LENGTH`` tether length ``L`` [m]; ``U_REELOUT_SPEED`` ``dL/dt`` [m/s];
``U_REELOUT_ACCELERATION`` ``d2L/dt2`` [m/s^2]; ``U_TORQUE`` braking torque at the drum
``T`` [N m] (positive opposes reel-out, as ``winch_torque`` in the nomenclature);
``U_MODE`` ``MODE_REEL_SPEED`` (0) or ``MODE_TORQUE`` (1); ``U_ANGLE_TENSION``,
``U_DEPOWER``, ``U_SAG_ELEVATION``, ``U_SAG_AZIMUTH``, ``U_ANGLE_STD`` (their builders'
docstrings); ``U_ANEMOMETER`` the ground anemometer's speed, smoothed [m/s] (with
``P_ANEMOMETER_HEIGHT > 0`` the one-wind model's line takes the power law through it and
the wind at the kite; NaN: the fixed ``P_LINE_SHEAR``).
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

**Passive roll** (``gravity_roll`` state ``k``, or the fixed ``P_GRAVITY_ROLL``; 0 is the
paper). A real wing hangs in its bridle: when it flies across the wind window its weight has
a component along the span ``s = f x Z0``, and the wing rolls into it until its lift carries
it. The model adds the side force ``k (m_k + mu L / 2) g (s . e_z) s``, i.e. ``k`` times the
weight's span component, reversed. With ``k = 0`` a point mass whose lift rolls only with
the steering must be pulled down the span by its weight, and a filter explains the missing
side force with the wind: on the rigid-body simulator the implied roll of the paper's model
had a term ``-30 sin(chi) cos(elevation) / |v_a|^2`` [rad] besides ``c_u u`` (R^2 0.59 -> 0.95
with it; docs/scripts/implied_roll.py), and the estimated ``k`` settles at 0.84-0.92
(Kitepower topology), 0.9-1.2 (EK30), 0.74-0.79 on the real 2019 Kitepower flight and
0.00-0.01 on the point-mass simulator, whose kite has no bridle (docs/validation.md).

**Pitot on the line** (``P_PITOT_BELOW = pitot_distance`` of the system). A pitot ``d``
below the wing on the line (Kitepower's hangs in the bridle near the control unit) moves
with the line, which turns about the station: its velocity is ``v - (d / r) v_t`` with
``v_t`` the kite's velocity across the line, and it reads ``scale |w - v + (d / r) v_t|``.
Read as the wing's airspeed, the 4-5 % slower crosswind speed of a pitot 11.5 m below the
wing biased the pitot-scale state by 4 % and the wind by +0.4 m/s on the simulator.

**Veer along the line** (with the ``veer`` state). The line's own loads carried by the
ground (:func:`_line_ground_load`: the ground force, and the ``state``/``line`` angle
models' turn of the line at the ground) see the profile's wind at each height: in a wind
that veers going up, the wind below the line's end is backed by ``veer (1 - s) z_end``
(from the wind at the kite, as the shear's ``s^alpha``: the KCU's few metres are left out),
its drag pushes the line sideways, and the line leaves the ground turned by it. Without it
the ``state`` angle model read that turn as the kite's position and the veer came out at
half the truth (rigid EK30, 10 deg/100 m, with GPS: 5.4 -> 9.6; docs/validation.md). The
tether's drag on the kite keeps one direction along the line: the veer changes it by about
0.5 % of the kite's force (20 N of 5 kN on the EK30), inside the error of the lateral model
(roll, side force), and letting the veer state follow it as well pulled the estimate to
1.3 deg/100 m. Without a veer state the ground loads use the fixed ``P_LINE_VEER`` (0 in
the estimator); the point-mass simulator, which flies this model, sets it to its field's
veer, so its ground force and angles see the veer where the estimator's do.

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

``hx`` gives ``NZ`` outputs, order fixed (``MEASUREMENT_NAMES``, from
:mod:`kitewind.model.spec`): tether length, elevation and azimuth at the ground, tether force
at the ground, acceleration (``a`` from the state, kinematic, ground frame), the pitot's
reading squared ``(scale |w - v|)^2`` at its place, GPS position ``x``, GPS velocity ``v``,
the reel-out speed ``r . v``, then auxiliary outputs that are never measured: the line
model's standard deviations and turns of the ground angles, the ground force's model
standard deviation, and the factor on the pitot's noise (``scale^2``: the filter multiplies
the pitot's sensor noise by it, ``spec.NOISE_SCALE_FROM``). ``ANGLE_MASK`` marks the
elevation and azimuth, whose residuals must be wrapped.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numba
import numpy as np

from . import spec as _spec

__all__ = [
    "ANGLE_MASK", "IA", "ICD", "ICL", "ICU", "INPUT_NAMES", "IV", "IW", "IX",
    "MEASUREMENT_NAMES", "MODE_REEL_SPEED", "MODE_TORQUE", "NP", "NU", "NX", "NZ",
    "LINE_RELAXATION", "LINE_SHEAR_MAX", "PARAMETER_NAMES", "RADIAL_SPEED_TIME", "STATE_NAMES",
    "P_AREA", "P_DRUM_INERTIA", "P_DRUM_RADIUS", "P_GRAVITY", "P_KITE_MASS", "P_KITE_VOLUME",
    "P_RHO", "P_TETHER_CD", "P_TETHER_DIAMETER", "P_TETHER_DRAG_NORMAL",
    "P_TETHER_DRAG_WEIGHTING", "P_TETHER_MU", "P_TETHER_SAG", "P_ANGLE_MODEL", "P_FORCE_MODEL",
    "P_ANEMOMETER_HEIGHT", "P_KCU_DRAG_AREA", "P_KCU_DISTANCE", "P_I_SHEAR", "P_I_VEER",
    "P_I_SCALE", "P_ZREF",
    "U_ANEMOMETER", "U_ANGLE_STD", "U_ANGLE_TENSION", "U_DEPOWER", "U_LENGTH", "U_SAG_AZIMUTH",
    "U_SAG_ELEVATION", "U_MODE", "U_REELOUT_ACCELERATION", "U_REELOUT_SPEED",
    "U_STEERING", "U_TORQUE",
    "Z_ACCELERATION", "Z_AIRSPEED_SQUARED", "Z_AZIMUTH", "Z_ELEVATION", "Z_FORCE",
    "Z_GPS_POSITION", "Z_GPS_VELOCITY", "Z_LENGTH", "Z_REELOUT_SPEED", "Z_ELEVATION_MODEL_STD",
    "Z_AZIMUTH_MODEL_STD", "Z_ELEVATION_SAG", "Z_AZIMUTH_SAG", "Z_FORCE_MODEL_STD",
    "Z_AIRSPEED_NOISE_SCALE",
    "AerodynamicForces", "aerodynamic_force", "fx", "fx_hx_into", "fx_into", "hx",
    "hx_into",
    "input_vector", "line_turn", "kite_acceleration", "model_acceleration", "pack_parameters",
    "state_vector", "tether_tension",
]

# ----------------------------------------------------------------------------- layout
# State and measurement layout: generated from the spec (kitewind.model.spec).
IX = _spec.I_POSITION
IV = _spec.I_VELOCITY
IA = _spec.I_ACCELERATION
IW = _spec.I_WIND
ICL = _spec.I_CL
ICD = _spec.I_CD
ICU = _spec.I_CU
#: Size of the core state (the layout without optional states).
NX = _spec.N_CORE
STATE_NAMES: tuple[str, ...] = tuple(s.name for s in _spec.STATES[:_spec.N_CORE])
# kernel-level names of the core indices (compile-time constants)
_IX0 = IX.start
_IV0 = IV.start
_IA0 = IA.start
_IW0 = IW.start

U_STEERING = 0
U_LENGTH = 1
U_REELOUT_SPEED = 2
U_REELOUT_ACCELERATION = 3
U_TORQUE = 4
U_MODE = 5
U_ANGLE_TENSION = 6
U_DEPOWER = 7
U_SAG_ELEVATION = 8
U_SAG_AZIMUTH = 9
U_ANGLE_STD = 10
U_ANEMOMETER = 11
NU = 12
INPUT_NAMES: tuple[str, ...] = (
    "steering_input", "tether_length", "tether_reelout_speed", "tether_reelout_acceleration",
    "winch_torque", "winch_mode", "angle_line_tension", "depower", "sag_elevation",
    "sag_azimuth", "angle_model_std", "ground_wind_speed",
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
P_ANGLE_MODEL = 12
P_FORCE_MODEL = 13
P_KCU_DRAG_AREA = 14
P_KCU_DISTANCE = 15
P_ANGLE_MU = 16
P_ANGLE_DIAMETER = 17
P_I_SHEAR = 18
P_I_VEER = 19
P_I_SCALE = 20
P_ZREF = 21
P_PROFILE_LAW = 22
P_Z0 = 23
P_SHEAR_FIXED = 24
P_I_DCL = 25
P_I_DCD = 26
P_ANGLE_MODEL_ERROR = 27
P_ANGLE_FROZEN = 28
P_I_TURN = 29
P_I_STEER0 = 30
P_LINE_SHEAR = 31
P_I_GROLL = 32
P_GRAVITY_ROLL = 33
P_PITOT_BELOW = 34
P_LINE_VEER = 35
P_POW_EXPONENT = 36
P_POW0 = 37
P_FORCE_MODEL_ERROR = 42
P_I_RADIAL = 43
P_ANEMOMETER_HEIGHT = 44
NP = 45
PARAMETER_NAMES: tuple[str, ...] = (
    "air_density", "kite_area", "kite_mass", "kite_volume", "tether_mass_per_length",
    "tether_diameter", "tether_drag_coefficient", "drum_inertia", "drum_radius", "gravity",
    "tether_drag_weighting", "tether_drag_normal", "angle_model", "force_model",
    "kcu_drag_area", "kcu_distance", "angle_line_mass_per_length", "angle_line_diameter",
    "index_shear_exponent", "index_veer", "index_airspeed_scale", "reference_height",
    "profile_law", "roughness_length", "shear_exponent_fixed", "index_c_L_depower",
    "index_c_D_depower", "angle_model_error", "angle_model_frozen", "index_elevation_turn",
    "index_steering_offset", "line_shear_exponent", "index_gravity_roll",
    "gravity_roll_fixed", "pitot_distance", "line_veer", "line_power_exponent",
    "line_power_0", "line_power_1", "line_power_2", "line_power_3", "line_power_4",
    "force_model_error", "index_radial_speed_offset", "line_anemometer_height",
)
assert len(PARAMETER_NAMES) == NP
#: Backwards-compatible name of the ground-angle model switch.
P_TETHER_SAG = P_ANGLE_MODEL

Z_LENGTH = _spec.Z_LENGTH
Z_ELEVATION = _spec.Z_ELEVATION
Z_AZIMUTH = _spec.Z_AZIMUTH
Z_FORCE = _spec.Z_FORCE
Z_ACCELERATION = _spec.Z_ACCELERATION
Z_AIRSPEED_SQUARED = _spec.Z_AIRSPEED_SQUARED
Z_GPS_POSITION = _spec.Z_GPS_POSITION
Z_GPS_VELOCITY = _spec.Z_GPS_VELOCITY
Z_REELOUT_SPEED = _spec.Z_REELOUT_SPEED
Z_ELEVATION_MODEL_STD = _spec.Z_ELEVATION_MODEL_STD
Z_AZIMUTH_MODEL_STD = _spec.Z_AZIMUTH_MODEL_STD
Z_FORCE_MODEL_STD = _spec.Z_FORCE_MODEL_STD
Z_AIRSPEED_NOISE_SCALE = _spec.Z_AIRSPEED_NOISE_SCALE
Z_ELEVATION_SAG = _spec.Z_ELEVATION_SAG
Z_AZIMUTH_SAG = _spec.Z_AZIMUTH_SAG
NZ = _spec.NZ
MEASUREMENT_NAMES: tuple[str, ...] = _spec.CHANNEL_NAMES
ANGLE_MASK = _spec.ANGLE_MASK.copy()
# kernel-level channel indices
_ZA0 = Z_ACCELERATION.start
_ZP0 = Z_GPS_POSITION.start
_ZV0 = Z_GPS_VELOCITY.start

# 5-point Gauss-Legendre on [0, 1]
_GL_X = np.array([-0.9061798459386640, -0.5384693101056831, 0.0,
                  0.5384693101056831, 0.9061798459386640])
_GL_W = np.array([0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                  0.4786286704993665, 0.2369268850561891])
_QUAD_S = 0.5 * (_GL_X + 1.0)
_QUAD_W = 0.5 * _GL_W
#: ``ln s`` at the nodes: an exponent other than the tabled one costs an ``exp`` per node
_QUAD_LNS = np.log(_QUAD_S)
#: The largest exponent of the line's power law through the ground anemometer (``_profile``)
LINE_SHEAR_MAX = 0.5
# the line-shear table P_POW0.. holds one factor per quadrature node, and _shear_factors
# returns one per node as a tuple of five
assert P_POW0 + _QUAD_S.shape[0] == P_FORCE_MODEL_ERROR
assert _QUAD_S.shape[0] == 5

_EPS = 1e-9
#: Correlation time of the ``radial_speed_offset`` state (a Gauss-Markov process): the
#: swing of a wing about a control unit 11.5 m below it (pendulum period about 7 s) has
#: its autocorrelation at 0.74 after 1 s and 0.23 after 2 s on the rigid-body simulator. [s]
RADIAL_SPEED_TIME = 2.0
#: The ``state`` angle model's turn relaxes within this share of the line's drag time
#: (:func:`_step`: the second-order term of a drag-damped line, 7/10), for each principal
#: direction of the line's drag damping its own drag time.
LINE_RELAXATION = 0.7


# ----------------------------------------------------------------------------- kernels
@numba.njit(cache=True)
def _line_length(r, p):
    """Length of the line from the ground to its end (the KCU or bridle knot). [m]"""
    length = r - p[P_KCU_DISTANCE]
    return length if length > 1.0 else 1.0


@numba.njit(cache=True)
def _shear_factors(line_shear, p):
    """The line's wind ``s^line_shear`` at the quadrature nodes ``_QUAD_S``, as a tuple.

    The tabled exponent (``P_POW_EXPONENT``) reads its factors from ``p``, a uniform line
    is 1 everywhere, any other exponent costs an ``exp`` per node: computed once per model
    call and shared by the kite's line drag and the line's ground loads.
    """
    if line_shear == p[P_POW_EXPONENT]:
        return (p[P_POW0], p[P_POW0 + 1], p[P_POW0 + 2], p[P_POW0 + 3], p[P_POW0 + 4])
    if line_shear == 0.0:
        return (1.0, 1.0, 1.0, 1.0, 1.0)
    return (math.exp(line_shear * _QUAD_LNS[0]), math.exp(line_shear * _QUAD_LNS[1]),
            math.exp(line_shear * _QUAD_LNS[2]), math.exp(line_shear * _QUAD_LNS[3]),
            math.exp(line_shear * _QUAD_LNS[4]))


@numba.njit(cache=True)
def _external_force(x0, x1, x2, v0, v1, v2, w0, w1, w2, c_l, c_d, c_u, steer, line_shear,
                    p, k_roll=0.0):
    """Total external force on the kite (lift, drag, KCU drag, tether drag, gravity).

    ``line_shear`` is the power-law exponent of the wind along the line: at the fraction
    ``s`` of the line the wind is ``s^line_shear`` times the wind at the kite (0: uniform).

    Returns ``(F0, F1, F2, |v_a|^2, r)`` with ``r = |x|``. [N], [m^2/s^2], [m]
    """
    return _external_force_fw(x0, x1, x2, v0, v1, v2, w0, w1, w2, c_l, c_d, c_u, steer,
                              _shear_factors(line_shear, p), p, k_roll)


@numba.njit(cache=True)
def _external_force_fw(x0, x1, x2, v0, v1, v2, w0, w1, w2, c_l, c_d, c_u, steer, fws, p,
                       k_roll=0.0):
    """:func:`_external_force` with the line's shear factors ``fws`` (:func:`_shear_factors`)."""
    r = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    if r < _EPS:
        r = _EPS
    inv_r = 1.0 / r
    rx = x0 * inv_r
    ry = x1 * inv_r
    rz = x2 * inv_r
    rho = p[P_RHO]
    length = _line_length(r, p)
    hung = p[P_KITE_MASS] + 0.5 * p[P_TETHER_MU] * length  # the mass whose weight acts here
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
        # the wing's drag and a suspended control unit's (its airspeed is the kite's)
        drag = (q * c_d + 0.5 * rho * p[P_KCU_DRAG_AREA]) * va
        f0 = lift * (cp * z0 + sp * s0) + drag * a0
        f1 = lift * (cp * z1 + sp * s1) + drag * a1
        f2 = lift * (cp * z2 + sp * s2) + drag * a2
        if k_roll != 0.0:
            # the wing hangs in its bridle: it rolls passively until its lift carries the
            # fraction k_roll of the weight's component along the span (s2 is the span's
            # vertical component; the weight along the span is -m g s2)
            side = k_roll * hung * p[P_GRAVITY] * s2
            f0 += side * s0
            f1 += side * s1
            f2 += side * s2
    # tether drag: 1/2 rho d c_Ds L int g(s) |w(s) - s v| (w(s) - s v) ds
    kd = 0.5 * rho * p[P_TETHER_DIAMETER] * p[P_TETHER_CD] * length
    if kd > 0.0:
        weighted = p[P_TETHER_DRAG_WEIGHTING] > 0.5
        normal = p[P_TETHER_DRAG_NORMAL] > 0.5
        t0 = 0.0
        t1 = 0.0
        t2 = 0.0
        for i in range(_QUAD_S.shape[0]):
            s = _QUAD_S[i]
            fw = fws[i]
            u0 = fw * w0 - s * v0
            u1 = fw * w1 - s * v1
            u2 = fw * w2 - s * v2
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
    f2 -= hung * p[P_GRAVITY]
    return f0, f1, f2, va2, r


@numba.njit(cache=True)
def _acceleration(x0, x1, x2, v0, v1, v2, w0, w1, w2, c_l, c_d, c_u, steer, lddot, torque,
                  mode, line_shear, p, k_roll=0.0):
    """Model acceleration and tension. Returns ``(a0, a1, a2, lambda, |v_a|^2)``."""
    return _acceleration_fw(x0, x1, x2, v0, v1, v2, w0, w1, w2, c_l, c_d, c_u, steer, lddot,
                            torque, mode, _shear_factors(line_shear, p), p, k_roll)


@numba.njit(cache=True)
def _acceleration_fw(x0, x1, x2, v0, v1, v2, w0, w1, w2, c_l, c_d, c_u, steer, lddot, torque,
                     mode, fws, p, k_roll=0.0):
    """:func:`_acceleration` with the line's shear factors ``fws`` (:func:`_shear_factors`)."""
    f0, f1, f2, va2, r = _external_force_fw(x0, x1, x2, v0, v1, v2, w0, w1, w2, c_l, c_d,
                                            c_u, steer, fws, p, k_roll)
    inv_r = 1.0 / r
    rx = x0 * inv_r
    ry = x1 * inv_r
    rz = x2 * inv_r
    m = (p[P_KITE_MASS] + p[P_RHO] * p[P_KITE_VOLUME]
         + p[P_TETHER_MU] * _line_length(r, p) * (1.0 / 3.0))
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
def _steering(q, u, p):
    """Steering input relative to the kite's trim (``steering_offset`` state, when present)."""
    i = int(p[P_I_STEER0])
    return u[U_STEERING] - q[i] if i >= 0 else u[U_STEERING]


@numba.njit(cache=True)
def _gravity_roll(q, p):
    """Fraction of the weight's span component the wing's passive roll carries: the
    ``gravity_roll`` state when present, else the fixed ``P_GRAVITY_ROLL``."""
    i = int(p[P_I_GROLL])
    return q[i] if i >= 0 else p[P_GRAVITY_ROLL]


@numba.njit(cache=True)
def _veer(q, p):
    """Veer of the wind along the line for its ground loads: the ``veer`` state when
    present, else the fixed ``P_LINE_VEER`` (0 in the estimator). [rad/m]"""
    i = int(p[P_I_VEER])
    return q[i] if i >= 0 else p[P_LINE_VEER]


@numba.njit(cache=True)
def _coefficients(q, u, p):
    """Effective ``(c_L, c_D)``: the powered values plus the depower input times their
    change to fully depowered (when the layout carries the depower states)."""
    c_l = q[ICL]
    c_d = q[ICD]
    dep = u[U_DEPOWER]
    if dep == dep:  # not NaN
        i = int(p[P_I_DCL])
        if i >= 0:
            c_l += dep * q[i]
            if c_l < 0.01:  # the sum of two estimates: keep it physical
                c_l = 0.01
        i = int(p[P_I_DCD])
        if i >= 0:
            c_d += dep * q[i]
            if c_d < 0.002:
                c_d = 0.002
    return c_l, c_d


@numba.njit(cache=True)
def _profile(q, z, p, u_a=math.nan):
    """Wind at height ``z`` from the state's wind (at the reference height) and profile.

    Returns ``(w0, w1, line_shear)``: the horizontal wind at ``z`` and the power-law exponent
    of the wind along the line below it (the log law's local exponent ``1 / ln(z / z0)``).
    Without profile states and with ``P_SHEAR_FIXED = 0`` the wind at the kite is the state's
    (one wind for the whole sphere, as in the paper), while the line below it still sees
    a sheared wind (the wind near the ground is weaker: its drag on the line is): the power
    law through the ground anemometer's speed ``u_a`` at ``P_ANEMOMETER_HEIGHT`` and the
    wind at the kite when both are given (clipped to 0 .. 0.5; the kite at least twice the
    anemometer's height), else the fixed ``P_LINE_SHEAR``.
    """
    w0, w1, local = _wind_at(q, z, p)
    if local == local:  # the log law: the line follows its local exponent
        return w0, w1, local
    i = int(p[P_I_SHEAR])
    alpha = q[i] if i >= 0 else p[P_SHEAR_FIXED]
    line = alpha if i >= 0 or alpha != 0.0 else p[P_LINE_SHEAR]
    za = p[P_ANEMOMETER_HEIGHT]
    if i < 0 and alpha == 0.0 and za > 0.0 and u_a > 0.5 and z > 2.0 * za:
        # the line's wind: the power law through the anemometer and the wind at the kite
        wx = q[_IW0]
        wy = q[_IW0 + 1]
        wk = math.sqrt(wx * wx + wy * wy)
        if wk > 0.5:
            line = math.log(wk / u_a) / math.log(z / za)
            if line < 0.0:
                line = 0.0
            elif line > LINE_SHEAR_MAX:
                line = LINE_SHEAR_MAX
    return w0, w1, line


@numba.njit(cache=True)
def _wind_at(q, z, p):
    """The horizontal wind at height ``z`` (:func:`_profile`'s, without the line's shear).

    Returns ``(w0, w1, local)``: ``local`` is the log law's local exponent
    ``1 / ln(z / z0)`` with the log law, NaN with the power law or one wind.
    """
    wx = q[_IW0]
    wy = q[_IW0 + 1]
    i = int(p[P_I_SHEAR])
    alpha = q[i] if i >= 0 else p[P_SHEAR_FIXED]
    i = int(p[P_I_VEER])
    veer = q[i] if i >= 0 else 0.0
    zz = z if z > 1.0 else 1.0
    local = math.nan
    if p[P_PROFILE_LAW] > 0.5:  # log law, fixed roughness length
        z0 = p[P_Z0]
        lz = math.log(zz / z0)
        f = lz / math.log(p[P_ZREF] / z0)
        local = 1.0 / lz if lz > 0.1 else 10.0
    elif alpha != 0.0:
        f = (zz / p[P_ZREF]) ** alpha
    else:
        f = 1.0
    if veer != 0.0:
        # the FROM direction turns clockwise with height: the vector turns clockwise too,
        # i.e. by -veer (z - z_ref) counter-clockwise in the ground frame (z up)
        d = -veer * (z - p[P_ZREF])
        c = math.cos(d)
        s = math.sin(d)
        return f * (c * wx - s * wy), f * (s * wx + c * wy), local
    return f * wx, f * wy, local


@numba.njit(cache=True)
def _line_ground_load(rx, ry, rz, length, v0, v1, v2, a0, a1, a2, w0, w1, line_shear, mu,
                      dia, p, veer=0.0):
    """The line's own loads carried by the ground: ``int_0^L (1 - s/L) q(s) ds``.

    ``q`` per length: the normal aerodynamic drag of the line element (relative wind
    ``w s^line_shear - s v``, the wind backed by ``veer (1 - s) z_end`` in a veering profile,
    ``veer`` [rad/m]), its weight ``-mu g e_z`` and its inertia ``-mu s a``, for a
    straight line pivoting at the ground with velocity and acceleration growing linearly
    from the ground to the kite (``s = fraction of the line``). With ``lambda`` the tension
    the line takes from the kite, the force at the ground is ``lambda r + Q``: its magnitude
    is the measured tension, its direction the line's tangent at the ground (a taut line
    carries force only along itself). [N]
    """
    q0, q1, q2, _, _, _ = _line_loads(rx, ry, rz, length, v0, v1, v2, a0, a1, a2, w0, w1,
                                      line_shear, mu, dia, p, veer)
    return q0, q1, q2


@numba.njit(cache=True)
def _line_loads(rx, ry, rz, length, v0, v1, v2, a0, a1, a2, w0, w1, line_shear, mu, dia, p,
                veer=0.0):
    """:func:`_line_ground_load` and the line's drag damping ``int_0^1 C(s) s (1 - s) ds``.

    ``C(s)`` [kg/(m s)] is the drag's change with the element's velocity in the plane
    normal to the line, the derivative of the quadratic drag ``k |u| u`` for the normal
    relative wind ``u``: ``k (|u| I + u u^T / |u|)``. A deviation along ``u`` is damped by
    ``2 k |u|``, one across it by ``k |u|``. Returned in the basis of the elevation and
    azimuth unit vectors at the line's end (any normal pair at the zenith).
    Returns ``(Q0, Q1, Q2, D_ee, D_aa, D_ea)``. [N], [kg/(m s)]
    """
    return _line_loads_fw(rx, ry, rz, length, v0, v1, v2, a0, a1, a2, w0, w1,
                          _shear_factors(line_shear, p), mu, dia, p, veer)


@numba.njit(cache=True)
def _line_loads_fw(rx, ry, rz, length, v0, v1, v2, a0, a1, a2, w0, w1, fws, mu, dia, p,
                   veer=0.0, damping=True):
    """:func:`_line_loads` with the line's shear factors ``fws`` (:func:`_shear_factors`);
    with ``damping=False`` the drag damping is not computed (returned as zeros)."""
    k = 0.5 * p[P_RHO] * dia * p[P_TETHER_CD]
    rho = math.sqrt(rx * rx + ry * ry)
    if rho > 1e-9:
        el0 = -rz * rx / rho
        el1 = -rz * ry / rho
        el2 = rho
        az0 = -ry / rho
        az1 = rx / rho
    else:  # the zenith: any pair normal to the line
        el0 = -1.0
        el1 = 0.0
        el2 = 0.0
        az0 = 0.0
        az1 = 1.0
    d_ee = 0.0
    d_aa = 0.0
    d_ea = 0.0
    g = p[P_GRAVITY]
    turn = veer * rz * length  # the wind at the line's end against the wind at the ground
    q0 = 0.0
    q1 = 0.0
    q2 = 0.0
    for i in range(_QUAD_S.shape[0]):
        s = _QUAD_S[i]
        fw = fws[i]
        if turn != 0.0:
            # below the end the wind has turned less: back by turn (1 - s), counter-clockwise
            d = turn * (1.0 - s)
            cs = math.cos(d)
            sn = math.sin(d)
            u0 = fw * (cs * w0 - sn * w1) - s * v0
            u1 = fw * (sn * w0 + cs * w1) - s * v1
        else:
            u0 = fw * w0 - s * v0
            u1 = fw * w1 - s * v1
        u2 = -s * v2
        ur = u0 * rx + u1 * ry + u2 * rz
        u0 -= ur * rx
        u1 -= ur * ry
        u2 -= ur * rz
        nu = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
        dn = k * nu
        if damping and nu > 1e-9:
            ue = u0 * el0 + u1 * el1 + u2 * el2
            ua = u0 * az0 + u1 * az1
            wk = _QUAD_W[i] * s * (1.0 - s) * k
            d_ee += wk * (nu + ue * ue / nu)
            d_aa += wk * (nu + ua * ua / nu)
            d_ea += wk * ue * ua / nu
        c = _QUAD_W[i] * (1.0 - s)
        q0 += c * (dn * u0 - mu * s * a0)
        q1 += c * (dn * u1 - mu * s * a1)
        q2 += c * (dn * u2 - mu * s * a2 - mu * g)
    return q0 * length, q1 * length, q2 * length, d_ee, d_aa, d_ea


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
    # the new state's wind and line are the step's: the same wind states, the same height
    lam, va2, w0, w1, fws = _step(q, u, p, dt, out)
    _write_measurements_w(out, u, lam, va2, p, z, w0, w1, fws)
    return out


@numba.njit(cache=True)
def _step(q, u, p, dt, out):
    for i in range(q.shape[0]):
        out[i] = q[i]
    h2 = 0.5 * dt * dt
    x0 = q[_IX0] + dt * q[_IV0] + h2 * q[_IA0]
    x1 = q[_IX0 + 1] + dt * q[_IV0 + 1] + h2 * q[_IA0 + 1]
    x2 = q[_IX0 + 2] + dt * q[_IV0 + 2] + h2 * q[_IA0 + 2]
    v0 = q[_IV0] + dt * q[_IA0]
    v1 = q[_IV0 + 1] + dt * q[_IA0 + 1]
    v2 = q[_IV0 + 2] + dt * q[_IA0 + 2]
    mode = u[U_MODE]
    i_radial = int(p[P_I_RADIAL])
    if mode <= 0.5:
        length = u[U_LENGTH] + p[P_KCU_DISTANCE]
        speed = u[U_REELOUT_SPEED]
        if i_radial >= 0:
            # the wing's radial speed is the drum's plus its own swing and the line's stretch
            speed += q[i_radial]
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
    w0, w1, shear = _profile(q, x2, p, u[U_ANEMOMETER])
    fws = _shear_factors(shear, p)
    c_l, c_d = _coefficients(q, u, p)
    a0, a1, a2, lam, va2 = _acceleration_fw(x0, x1, x2, v0, v1, v2, w0, w1, 0.0, c_l, c_d,
                                            q[ICU], _steering(q, u, p),
                                            u[U_REELOUT_ACCELERATION], u[U_TORQUE], mode, fws,
                                            p, _gravity_roll(q, p))
    out[_IX0] = x0
    out[_IX0 + 1] = x1
    out[_IX0 + 2] = x2
    out[_IV0] = v0
    out[_IV0 + 1] = v1
    out[_IV0 + 2] = v2
    out[_IA0] = a0
    out[_IA0 + 1] = a1
    out[_IA0 + 2] = a2
    if i_radial >= 0:
        out[i_radial] = q[i_radial] * math.exp(-dt / RADIAL_SPEED_TIME)
    i = int(p[P_I_TURN])
    if i >= 0:
        # the line's turn relaxes to the quasi-static one. The quasi-static turn already
        # holds the line's first-order response to the kite's crosswind motion (its drag: a
        # lag of tau_d; its inertia), so the relaxation carries only the second order: the
        # ground slope of a drag-damped line whose end moves, kL / sinh(kL) with
        # (kL)^2 = 6 i omega tau_d, is 1 - i omega tau_d - 0.7 omega^2 tau_d^2, and a
        # relaxed turn -i omega tau_d / (1 + i omega tau) gives that for tau = 0.7 tau_d.
        # tau_d comes from the line's linearised drag damping, the drag's change with the
        # velocity of the line's deviation from the quasi-static shape: a 2 x 2 tensor in
        # the plane normal to the line, which damps a deviation along the element's
        # relative wind (on the outer line of a fast kite: along its crosswind motion,
        # where the bow grows or shrinks) twice as much as one across it (where the bow
        # turns as the kite turns). So the deviation is split along the tensor's two
        # principal directions, and each part relaxes with its own drag time.
        # out's wind states are q's and its height x2: the same wind and line shear
        d_el, d_az, tension, tau_d, tau_x, b_el, b_az = _line_turn_full_w(out, u, lam, p, w0,
                                                                          w1, fws)
        tau = LINE_RELAXATION * tau_d
        tau_c = LINE_RELAXATION * tau_x
        g = 1.0 - math.exp(-dt / tau) if tau > 1e-9 else 1.0
        gc = 1.0 - math.exp(-dt / tau_c) if tau_c > 1e-9 else 1.0
        ce = math.sqrt(out[_IX0] * out[_IX0] + out[_IX0 + 1] * out[_IX0 + 1])
        rr = math.sqrt(ce * ce + out[_IX0 + 2] * out[_IX0 + 2])
        ce = ce / rr if rr > _EPS else 1.0
        if ce < 1e-3:
            ce = 1e-3
        de = d_el - q[i]
        da = (d_az - q[i + 1]) * ce
        along = de * b_el + da * b_az
        xe = de - along * b_el
        xa = da - along * b_az
        out[i] = q[i] + g * along * b_el + gc * xe
        out[i + 1] = q[i + 1] + (g * along * b_az + gc * xa) / ce
    return lam, va2, w0, w1, fws


@numba.njit(cache=True)
def fx(q, u, p, dt):
    """State at ``t_{k+1}`` from ``q_k`` and the inputs at ``t_{k+1}`` (new array).

    Parameters
    ----------
    q : ndarray, shape (n,)
        State at ``t_k`` (core layout first, optional states as ``p`` indexes them).
    u : ndarray, shape (NU,)
        Inputs at ``t_{k+1}`` (layout ``U_*``).
    p : ndarray, shape (NP,)
        Parameters from :func:`pack_parameters`.
    dt : float
        Step. [s]
    """
    out = np.empty(q.shape[0])
    return fx_into(q, u, p, dt, out)


@numba.njit(cache=True)
def hx_into(q, u, p, out):
    """All ``NZ`` measurements of state ``q`` with inputs ``u``, written into ``out``."""
    w0, w1, shear = _profile(q, q[_IX0 + 2], p, u[U_ANEMOMETER])
    fws = _shear_factors(shear, p)
    c_l, c_d = _coefficients(q, u, p)
    a0, a1, a2, lam, va2 = _acceleration_fw(q[_IX0], q[_IX0 + 1], q[_IX0 + 2], q[_IV0],
                                            q[_IV0 + 1], q[_IV0 + 2], w0, w1, 0.0,
                                            c_l, c_d, q[ICU], _steering(q, u, p),
                                            u[U_REELOUT_ACCELERATION], u[U_TORQUE],
                                            u[U_MODE], fws, p, _gravity_roll(q, p))
    return _write_measurements_w(q, u, lam, va2, p, out, w0, w1, fws)


@numba.njit(cache=True)
def _line_turn(q, u, lam, p):
    """:func:`_line_turn_full`'s turn, tension and slower drag time."""
    d_el, d_az, tension, tau, _, _, _ = _line_turn_full(q, u, lam, p)
    return d_el, d_az, tension, tau


@numba.njit(cache=True)
def _line_turn_full(q, u, lam, p):
    """Turn of the angle-sensing line's tangent at the ground from the chord.

    Returns ``(elevation turn, azimuth turn, tension, slow drag time, fast drag time,
    b_el, b_az)``: the line's own loads (:func:`_line_ground_load`, with its own mass and
    diameter) against its measured tension (``U_ANGLE_TENSION``; the model's ``lambda``
    when missing); the times its drag needs to carry a crosswind motion of the kite down
    to the ground, ``L^2 int C s (1 - s) ds / T`` (:func:`_line_loads`), for the two
    principal directions of the damping, the slower first; and that slower direction
    ``(b_el, b_az)`` in (elevation, azimuth x cos elevation). [rad], [rad], [N], [s], [s],
    [-], [-]
    """
    w0, w1, shear = _profile(q, q[_IX0 + 2], p, u[U_ANEMOMETER])
    return _line_turn_full_w(q, u, lam, p, w0, w1, _shear_factors(shear, p))


@numba.njit(cache=True)
def _line_turn_full_w(q, u, lam, p, w0, w1, fws):
    """:func:`_line_turn_full` with the wind at the kite ``(w0, w1)`` and the line's shear
    factors ``fws`` given (a model call that has them already)."""
    x0 = q[_IX0]
    x1 = q[_IX0 + 1]
    x2 = q[_IX0 + 2]
    r = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    if r < _EPS:
        r = _EPS
    rx = x0 / r
    ry = x1 / r
    rz = x2 / r
    length = _line_length(r, p)
    k = length / r  # the kite's velocity and acceleration scaled to the line's end
    g0, g1, g2, d_ee, d_aa, d_ea = _line_loads_fw(
        rx, ry, rz, length, k * q[_IV0], k * q[_IV0 + 1], k * q[_IV0 + 2], k * q[_IA0],
        k * q[_IA0 + 1], k * q[_IA0 + 2], w0, w1, fws, p[P_ANGLE_MU], p[P_ANGLE_DIAMETER],
        p, _veer(q, p))
    tension = u[U_ANGLE_TENSION]
    if not (tension > 1.0):
        tension = lam if lam > 1.0 else 1.0
    gr = g0 * rx + g1 * ry + g2 * rz
    t0 = tension * rx + g0 - gr * rx
    t1 = tension * ry + g1 - gr * ry
    t2 = tension * rz + g2 - gr * rz
    nt = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    s = t2 / nt
    if s > 1.0:
        s = 1.0
    elif s < -1.0:
        s = -1.0
    d_el = math.asin(s) - math.asin(rz if rz < 1.0 else 1.0)
    d_az = math.atan2(t1, t0) - math.atan2(ry, rx)
    if d_az > math.pi:
        d_az -= 2.0 * math.pi
    elif d_az < -math.pi:
        d_az += 2.0 * math.pi
    # the damping's principal directions (a symmetric 2 x 2): the slower along
    # (cos phi, sin phi)
    half = 0.5 * (d_ee + d_aa)
    rad = math.sqrt(0.25 * (d_ee - d_aa) * (d_ee - d_aa) + d_ea * d_ea)
    phi = 0.5 * math.atan2(2.0 * d_ea, d_ee - d_aa)
    scale = length * length / tension
    return (d_el, d_az, tension, scale * (half + rad), scale * (half - rad), math.cos(phi),
            math.sin(phi))


@numba.njit(cache=True)
def _write_measurements_w(q, u, lam, va2, p, out, w0, w1, fws):
    """The measurements of state ``q``, its model tension ``lam`` and squared airspeed
    ``va2`` at the wing, with the wind at the kite ``(w0, w1)`` and the line's shear
    factors ``fws`` (as the model call that computed ``lam`` had them)."""
    x0 = q[_IX0]
    x1 = q[_IX0 + 1]
    x2 = q[_IX0 + 2]
    v0 = q[_IV0]
    v1 = q[_IV0 + 1]
    v2 = q[_IV0 + 2]
    r = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    if r < _EPS:
        r = _EPS
    rx = x0 / r
    ry = x1 / r
    rz = x2 / r
    force = lam
    if p[P_FORCE_MODEL] > 0.5:
        length = _line_length(r, p)
        k = length / r  # the kite's velocity and acceleration scaled to the line's end
        g0, g1, g2, _, _, _ = _line_loads_fw(rx, ry, rz, length, k * v0, k * v1, k * v2,
                                             k * q[_IA0], k * q[_IA0 + 1], k * q[_IA0 + 2],
                                             w0, w1, fws, p[P_TETHER_MU],
                                             p[P_TETHER_DIAMETER], p, _veer(q, p), False)
        f0 = lam * rx + g0
        f1 = lam * ry + g1
        f2 = lam * rz + g2
        force = math.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
    chord_el = math.asin(rz if rz < 1.0 else (1.0 if rz >= 1.0 else rz))
    chord_az = math.atan2(ry, rx)
    angle_model = p[P_ANGLE_MODEL]
    sag_el = 0.0
    sag_az = 0.0
    model_std = 0.0
    elevation = chord_el
    azimuth = chord_az
    if angle_model > 0.5 and angle_model < 1.5:  # quasi-static line, this sigma point
        sag_el, sag_az, tension, _, _, _, _ = _line_turn_full_w(q, u, lam, p, w0, w1, fws)
        # as good as its drag coefficient and quasi-static shape: the uncertainty is a
        # fraction of the turn
        model_std = p[P_ANGLE_MODEL_ERROR] * math.sqrt(sag_el * sag_el + sag_az * sag_az)
        if p[P_ANGLE_FROZEN] < 0.5:
            elevation += sag_el
            azimuth += sag_az
        # frozen: the filter adds the turn at the prior mean to every sigma point's chord
    elif angle_model > 1.5 and angle_model < 2.5:  # the turn given as inputs
        if u[U_SAG_ELEVATION] == u[U_SAG_ELEVATION]:
            sag_el = u[U_SAG_ELEVATION]
        if u[U_SAG_AZIMUTH] == u[U_SAG_AZIMUTH]:
            sag_az = u[U_SAG_AZIMUTH]
        elevation += sag_el
        azimuth += sag_az
        model_std = u[U_ANGLE_STD] if u[U_ANGLE_STD] == u[U_ANGLE_STD] else 0.0
    elif angle_model > 2.5:  # the turn carried as states (relaxing to the line's)
        i = int(p[P_I_TURN])
        if i >= 0:
            sag_el = q[i]
            sag_az = q[i + 1]
            elevation += sag_el
            azimuth += sag_az
    if azimuth > math.pi:
        azimuth -= 2.0 * math.pi
    elif azimuth < -math.pi:
        azimuth += 2.0 * math.pi
    i = int(p[P_I_SCALE])
    scale = q[i] if i >= 0 else 1.0
    out[Z_LENGTH] = r - p[P_KCU_DISTANCE]
    out[Z_ELEVATION] = elevation
    out[Z_AZIMUTH] = azimuth
    out[Z_FORCE] = force
    out[_ZA0] = q[_IA0]
    out[_ZA0 + 1] = q[_IA0 + 1]
    out[_ZA0 + 2] = q[_IA0 + 2]
    dp = p[P_PITOT_BELOW]
    if dp > 0.0:
        # the pitot hangs on the line dp below the wing: the line turns about the ground
        # station, so its crosswind speed there is (r - dp) / r of the wing's
        w0, w1, _ = _wind_at(q, x2 - dp * rz, p)
        vr = rx * v0 + ry * v1 + rz * v2
        k = dp / r
        b0 = w0 - (v0 - k * (v0 - vr * rx))
        b1 = w1 - (v1 - k * (v1 - vr * ry))
        b2 = -(v2 - k * (v2 - vr * rz))
        va2 = b0 * b0 + b1 * b1 + b2 * b2
    out[Z_AIRSPEED_SQUARED] = scale * scale * va2
    out[_ZP0] = x0
    out[_ZP0 + 1] = x1
    out[_ZP0 + 2] = x2
    out[_ZV0] = v0
    out[_ZV0 + 1] = v1
    out[_ZV0 + 2] = v2
    out[Z_REELOUT_SPEED] = rx * v0 + ry * v1 + rz * v2
    out[Z_ELEVATION_MODEL_STD] = model_std
    out[Z_AZIMUTH_MODEL_STD] = model_std
    # the line's turn: for the frozen line model the filter adds it (at the prior mean) to
    # every sigma point; otherwise it is informational and the filter must not apply it
    # (the estimator passes offset_from only for the frozen line model)
    out[Z_ELEVATION_SAG] = sag_el
    out[Z_AZIMUTH_SAG] = sag_az
    # a fraction of the weight the line carries: the kite, its control unit and the line
    out[Z_FORCE_MODEL_STD] = p[P_FORCE_MODEL_ERROR] * p[P_GRAVITY] * (
        p[P_KITE_MASS] + p[P_TETHER_MU] * r)
    # the pitot's noise follows its scale: its reading's fluctuations are the flow's at the
    # probe (turbulence, the wing's motion, the model's own error there), so in the units of
    # the squared reading they scale with scale^2, like the reading itself. With the noise
    # fixed in reading units a pitot that reads low would count for less than one reading
    # high, and the wind would follow the pitot's calibration.
    out[Z_AIRSPEED_NOISE_SCALE] = scale * scale
    return out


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
    w0, w1, shear = _profile(q, q[_IX0 + 2], p, u[U_ANEMOMETER])
    c_l, c_d = _coefficients(q, u, p)
    a0, a1, a2, lam, va2 = _acceleration(q[_IX0], q[_IX0 + 1], q[_IX0 + 2], q[_IV0],
                                         q[_IV0 + 1], q[_IV0 + 2], w0, w1, 0.0,
                                         c_l, c_d, q[ICU], _steering(q, u, p),
                                         u[U_REELOUT_ACCELERATION], u[U_TORQUE], u[U_MODE],
                                         shear, p, _gravity_roll(q, p))
    a = np.empty(3)
    a[0] = a0
    a[1] = a1
    a[2] = a2
    return a, lam


@numba.njit(cache=True)
def line_turn(x, u, p):
    """The line model's turn of the ground angles from the chord, for every row of ``x``.

    Parameters
    ----------
    x : ndarray, shape (N, n)
        States (for example a smoothed estimate).
    u : ndarray, shape (N, NU)
        Inputs (the measured angle-line tension among them).
    p : ndarray, shape (NP,)
        Parameters with ``P_ANGLE_MODEL = 1`` (the line model).

    Returns
    -------
    ndarray, shape (N, 3)
        Elevation turn, azimuth turn and the model's standard deviation of both; NaN rows
        where the state is not finite. [rad]
    """
    n = x.shape[0]
    out = np.full((n, 3), np.nan)
    z = np.empty(NZ)
    for k in range(n):
        q = x[k]
        ok = True
        for i in range(q.shape[0]):
            if not np.isfinite(q[i]):
                ok = False
                break
        if not ok:
            continue
        hx_into(np.ascontiguousarray(q), u[k], p, z)
        out[k, 0] = z[Z_ELEVATION_SAG]
        out[k, 1] = z[Z_AZIMUTH_SAG]
        out[k, 2] = z[Z_ELEVATION_MODEL_STD]
    return out


# ----------------------------------------------------------------------------- Python API
def pack_parameters(system: Any, *, gravity: float = 9.81,
                    tether_drag_weighting: str = "virtual-work",
                    tether_drag_normal: bool = True,
                    angle_model: str = "chord", force_model: str = "kite",
                    layout: _spec.Layout | None = None, reference_height: float = 100.0,
                    profile_law: str = "power", roughness_length: float = 0.03,
                    shear_exponent: float = 0.0, all_lines: bool = False,
                    angle_model_error: float = 0.25,
                    force_model_error: float = 0.0,
                    angle_model_frozen: bool = True,
                    line_shear_exponent: float = 1.0 / 7.0,
                    gravity_roll: float = 0.0, line_veer: float = 0.0,
                    line_anemometer_height: float = 0.0) -> np.ndarray:
    """Parameter vector ``p`` of the model from a system description.

    Parameters
    ----------
    system : System
        :class:`kitewind.data_formats.systems.System`, or any object with the attributes
        ``air_density``, ``kite_area``, ``kite_mass``, ``kite_volume``,
        ``tether_mass_per_length``, ``tether_diameter``, ``tether_drag_coefficient``,
        ``drum_inertia``, ``drum_radius`` (and optionally ``kcu_mass``, ``kcu_drag_area``,
        ``kcu_distance``, ``pitot_offset`` or ``pitot_distance``, ``line_count``,
        ``control_line_diameter``, ``tether_density``).
    gravity : float
        Gravitational acceleration. [m/s^2]
    tether_drag_weighting : {"virtual-work", "paper"}
        ``"virtual-work"`` weights the tether drag integrand by ``s/L`` (default);
        ``"paper"`` applies the unweighted integral at the kite.
    tether_drag_normal : bool
        Use only the relative-wind component normal to the tether (cross-flow principle,
        default; the paper applies the full relative wind, whose component along a line at
        30 deg elevation is most of the wind and would act as tension).
    angle_model : {"chord", "line", "given"}
        ``chord``: the tether angles are those of the straight line to the kite (the paper;
        right for angles derived from the kite's GPS). ``line``: those of the line's tangent
        at the ground, turned from the chord by the line's own drag, weight and inertia
        against its tension (:func:`_line_ground_load`; right for a sensor at the ground).
        ``given``: the chord turned by the inputs ``U_SAG_ELEVATION``, ``U_SAG_AZIMUTH`` (a
        line turn computed beforehand, see :func:`line_turn`), with ``U_ANGLE_STD`` as the
        model's own uncertainty. ``state``: the chord turned by the states
        ``elevation_turn``, ``azimuth_turn``, which relax to the quasi-static line's turn
        within ``LINE_RELAXATION`` of the line's drag time ``L^2 int c s (1 - s) ds / T``
        (the second-order response of a drag-damped line, see :func:`_step`) and carry
        process noise for what the quasi-static model misses.
    force_model : {"kite", "ground"}
        ``kite``: the measured force is the model tension ``lambda`` (the paper). ``ground``:
        the magnitude of the force at the ground, ``lambda r + Q`` with the line's own loads
        ``Q`` (its weight makes the ground tension smaller than the kite's by about
        ``mu g h / 2`` against the lumped model).
    layout : spec.Layout, optional
        The run's state layout (indices of the optional states); default the core layout.
    reference_height : float
        Height of the profile's reference wind (the state's ``wind_x, wind_y``). [m]
    profile_law : {"power", "log"}
        Wind profile law: power law with the ``shear_exponent`` state (or the fixed
        ``shear_exponent``), or a neutral log law with a fixed ``roughness_length``.
    roughness_length : float
        ``z0`` of the log law. [m]
    shear_exponent : float
        Shear exponent used when the layout has no ``shear_exponent`` state (0: the wind is
        the same at every height, as in the paper). [-]
    all_lines : bool
        Line mass and drag of all the system's lines (``line_count``, main plus control
        lines of ``control_line_diameter``), instead of the main tether only.
    angle_model_error : float
        Relative uncertainty of the line model's turn of the ground angles from the chord
        (its drag coefficient and quasi-static shape); the filter adds this fraction of the
        predicted turn in quadrature to the angle sensors' noise. [-]
    force_model_error : float
        Uncertainty of the modelled ground force as a share of the weight the line carries,
        ``g (m_kite + m_kcu + mu r)`` (what the point mass on a quasi-static line misses of
        a kite, its control unit and the line); the filter adds it in quadrature to the
        force sensor's noise. Default 0 (the sensor's noise alone). [-]
    line_shear_exponent : float
        Power-law exponent of the wind along the line below the kite when the layout has no
        shear state and ``shear_exponent`` is 0 (default 1/7), and the step's input has no
        anemometer reading (``line_anemometer_height``). [-]
    line_anemometer_height : float
        Height of the ground anemometer whose speed (input ``U_ANEMOMETER``) the one-wind
        model's line takes its power law through, with the wind at the kite (0: off, the
        fixed ``line_shear_exponent``). [m]
    gravity_roll : float
        Fixed fraction of the weight's span component carried by the wing's passive roll
        (module docstring), used when the layout has no ``gravity_roll`` state (0: the
        paper). [-]
    angle_model_frozen : bool
        With the line model, let the filter apply the line's turn from the chord as
        computed at the prior mean to every sigma point (the turn is then a correction, not
        a source of information about the kite's velocity or the wind), instead of each
        sigma point's own.
    line_veer : float
        Veer of the wind along the line below the kite in its ground loads when the layout
        has no ``veer`` state (the wind below the line's end is backed by ``line_veer`` per
        metre; 0: one direction along the line; module docstring). The point-mass simulator
        sets its field's veer. [rad/m]

    Returns
    -------
    ndarray, shape (NP,)
        Layout ``P_*``.

    Raises
    ------
    ValueError
        On an unknown option value.
    """
    if tether_drag_weighting not in ("virtual-work", "paper"):
        raise ValueError(f"tether_drag_weighting must be 'virtual-work' or 'paper', "
                         f"got {tether_drag_weighting!r}")
    for name, value, allowed in (("angle_model", angle_model,
                                  ("chord", "line", "given", "state")),
                                 ("force_model", force_model, ("kite", "ground")),
                                 ("profile_law", profile_law, ("power", "log"))):
        if value not in allowed:
            raise ValueError(f"{name} must be one of {allowed}, got {value!r}")
    layout = layout or _spec.Layout()
    p = np.zeros(NP)
    p[P_RHO] = system.air_density
    p[P_AREA] = system.kite_area
    # the wing and a suspended control unit move as one point mass
    p[P_KITE_MASS] = system.kite_mass + getattr(system, "kcu_mass", 0.0)
    p[P_KITE_VOLUME] = system.kite_volume
    mu_main = system.tether_mass_per_length
    mu, dia = mu_main, system.tether_diameter
    extra = max(int(getattr(system, "line_count", 1)) - 1, 0)
    d_control = float(getattr(system, "control_line_diameter", 0.0))
    if all_lines and extra and d_control > 0:
        mu += extra * getattr(system, "tether_density", 0.0) * math.pi * d_control**2 / 4.0
        dia += extra * d_control
    p[P_TETHER_MU] = mu
    p[P_TETHER_DIAMETER] = dia
    p[P_TETHER_CD] = system.tether_drag_coefficient
    p[P_DRUM_INERTIA] = system.drum_inertia
    p[P_DRUM_RADIUS] = system.drum_radius
    p[P_GRAVITY] = gravity
    p[P_TETHER_DRAG_WEIGHTING] = 1.0 if tether_drag_weighting == "virtual-work" else 0.0
    p[P_TETHER_DRAG_NORMAL] = 1.0 if tether_drag_normal else 0.0
    p[P_ANGLE_MODEL] = {"chord": 0.0, "line": 1.0, "given": 2.0, "state": 3.0}[angle_model]
    p[P_FORCE_MODEL] = 1.0 if force_model == "ground" else 0.0
    p[P_KCU_DRAG_AREA] = getattr(system, "kcu_drag_area", 0.0)
    p[P_KCU_DISTANCE] = getattr(system, "kcu_distance", 0.0)
    p[P_ANGLE_MU] = mu_main
    p[P_ANGLE_DIAMETER] = system.tether_diameter
    p[P_I_SHEAR] = layout.index("shear_exponent")
    p[P_I_VEER] = layout.index("veer")
    p[P_I_SCALE] = layout.index("airspeed_scale")
    p[P_I_DCL] = layout.index("c_L_depower")
    p[P_I_DCD] = layout.index("c_D_depower")
    p[P_I_TURN] = layout.index("elevation_turn")
    p[P_I_STEER0] = layout.index("steering_offset")
    if angle_model == "state" and (p[P_I_TURN] < 0
                                   or layout.index("azimuth_turn") != p[P_I_TURN] + 1):
        raise ValueError("angle_model 'state' needs the elevation_turn and azimuth_turn "
                         "states in the layout")
    if not reference_height > 0:
        raise ValueError(f"reference_height must be positive, got {reference_height!r}")
    p[P_ZREF] = reference_height
    p[P_PROFILE_LAW] = 1.0 if profile_law == "log" else 0.0
    if profile_law == "log" and not 0 < roughness_length < reference_height:
        raise ValueError("roughness_length must be positive and below the reference height")
    p[P_Z0] = roughness_length
    p[P_SHEAR_FIXED] = shear_exponent
    p[P_ANGLE_MODEL_ERROR] = angle_model_error
    if not (math.isfinite(force_model_error) and force_model_error >= 0):
        raise ValueError(f"force_model_error must be finite and >= 0, got {force_model_error!r}")
    p[P_FORCE_MODEL_ERROR] = force_model_error
    p[P_ANGLE_FROZEN] = 1.0 if angle_model_frozen else 0.0
    set_line_shear(p, line_shear_exponent)
    p[P_I_GROLL] = layout.index("gravity_roll")
    p[P_I_RADIAL] = layout.index("radial_speed_offset")
    p[P_GRAVITY_ROLL] = gravity_roll
    p[P_PITOT_BELOW] = _pitot_offset(system)
    p[P_LINE_VEER] = line_veer
    if not (math.isfinite(line_anemometer_height) and line_anemometer_height >= 0.0):
        raise ValueError(f"line_anemometer_height must be finite and >= 0, "
                         f"got {line_anemometer_height!r}")
    p[P_ANEMOMETER_HEIGHT] = line_anemometer_height
    return p


def set_line_shear(p: np.ndarray, exponent: float) -> None:
    """Set the power-law exponent of the wind along the line below the kite (``P_LINE_SHEAR``)
    and the table of its quadrature factors ``s_i**exponent``, in place.

    The kernels take the factors from the table when the exponent they are given equals the
    table's (one wind, or a fixed shear) and compute them otherwise (a shear state): the
    same numbers either way, without five ``pow`` calls per line integral.
    """
    p[P_LINE_SHEAR] = exponent
    p[P_POW_EXPONENT] = exponent
    for i, s in enumerate(_QUAD_S):
        p[P_POW0 + i] = float(s) ** float(exponent) if exponent != 0.0 else 1.0


def _pitot_offset(system: Any) -> float:
    """The pitot's distance below the wing (``System.pitot_offset``, or a duck type's
    ``pitot_distance``; 0 when it has neither). [m]"""
    offset = getattr(system, "pitot_offset", None)
    if offset is None:
        offset = getattr(system, "pitot_distance", None) or 0.0
    return float(offset)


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
                 torque: float = math.nan, mode: str = "reel-speed",
                 angle_line_tension: float = math.nan,
                 depower: float = math.nan, anemometer: float = math.nan) -> np.ndarray:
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
    angle_line_tension : float
        Measured tension of the line whose ground angles are measured (NaN: the model's
        tension is used). [N]
    depower : float
        Depower input, 0 (powered) .. 1 (fully depowered); NaN: not used. [-]
    anemometer : float
        The ground anemometer's (smoothed) speed for the line's power law (NaN: not used;
        :func:`pack_parameters`' ``line_anemometer_height``). [m/s]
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
    u[U_ANGLE_TENSION] = angle_line_tension
    u[U_DEPOWER] = depower
    u[U_SAG_ELEVATION] = math.nan
    u[U_SAG_AZIMUTH] = math.nan
    u[U_ANGLE_STD] = math.nan
    u[U_ANEMOMETER] = anemometer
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
                            c_u, steering, 0.0, pp)
        return np.array(f[:3])

    no_tether = p.copy()
    no_tether[P_TETHER_CD] = 0.0
    bare = no_tether.copy()
    bare[P_KCU_DRAG_AREA] = 0.0
    base = total(bare, 0.0, 0.0)  # gravity only
    lift = total(bare, c_L, 0.0) - base
    drag = total(no_tether, 0.0, c_D) - base  # the wing's and a control unit's
    full = total(p, c_L, c_D)
    tether = full - lift - drag - base
    return AerodynamicForces(lift=lift, drag=drag, tether_drag=tether, gravity=base, total=full)


def _accel_py(position, velocity, wind, c_L, c_D, c_u, steering, params, reelout_acceleration,
              torque, mode, line_shear=0.0):
    x = np.asarray(position, dtype=float)
    v = np.asarray(velocity, dtype=float)
    w = _wind3(wind)
    if mode not in ("reel-speed", "torque"):
        raise ValueError(f"mode must be 'reel-speed' or 'torque', got {mode!r}")
    m = MODE_TORQUE if mode == "torque" else MODE_REEL_SPEED
    return _acceleration(x[0], x[1], x[2], v[0], v[1], v[2], w[0], w[1], w[2], c_L, c_D, c_u,
                         steering, reelout_acceleration, torque, m, float(line_shear),
                         np.asarray(params, dtype=float))


def tether_tension(position: np.ndarray, velocity: np.ndarray, wind: np.ndarray, *,
                   c_L: float, c_D: float, c_u: float, steering: float, params: np.ndarray,
                   reelout_acceleration: float = 0.0, torque: float = 0.0,
                   mode: str = "reel-speed", line_shear: float = 0.0) -> float:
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
    line_shear : float
        Power-law exponent of the wind along the line below the kite (0: uniform). [-]

    Returns
    -------
    float
        Tension, positive when the tether pulls the kite toward the station. [N]
    """
    return float(_accel_py(position, velocity, wind, c_L, c_D, c_u, steering, params,
                           reelout_acceleration, torque, mode, line_shear)[3])


def kite_acceleration(position: np.ndarray, velocity: np.ndarray, wind: np.ndarray, *,
                      c_L: float, c_D: float, c_u: float, steering: float, params: np.ndarray,
                      reelout_acceleration: float = 0.0, torque: float = 0.0,
                      mode: str = "reel-speed", line_shear: float = 0.0) -> np.ndarray:
    """Model kite acceleration ``(F - lambda r)/m`` (plain-Python wrapper). [m/s^2]

    Parameters as :func:`tether_tension`.
    """
    a = _accel_py(position, velocity, wind, c_L, c_D, c_u, steering, params,
                  reelout_acceleration, torque, mode, line_shear)
    return np.array(a[:3])
