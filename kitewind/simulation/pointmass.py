"""Point-mass simulator: the estimator's own model flown by a figure-eight and pumping law.

:func:`simulate_pointmass` integrates the model of :mod:`kitewind.model.pointmass` in
reel-speed mode (the winch law prescribes the reel-out speed; the tension follows from the
radial equation) through a :class:`~kitewind.simulation.wind.WindField`, sampled at the kite at
every integration stage, and returns the raw table, a noisy flight log and the truth table.
The whole loop is compiled with numba and runs in chunks so a progress callback can be
called.

Integration
-----------
``integrator="rk4"`` (default): classical RK4 on ``(x, v)`` with the steering, the
aerodynamic coefficients and the reel acceleration held over the step, the 3-D wind (including
its vertical turbulence) evaluated at each stage; afterwards ``x`` and the radial part of
``v`` are projected onto the winch's length and speed (so ``|x| = L`` holds to rounding).
``integrator="fx"``: the filter's own discrete map :func:`kitewind.model.pointmass.fx` with
the horizontal wind at the kite written into the state each step (vertical wind ignored), for
tests that need the simulator and the filter model to be the same map.

Steering law (figure-eight with up-loops)
-----------------------------------------
On the tether sphere, with azimuth relative to the downwind direction ``phi_rel`` (of the
mean wind at the kite's height) and course angle ``chi = atan2(v . e_azimuth, v . e_elevation)``
(0: flying up, positive toward increasing azimuth; positive steering increases ``chi``), the
kite flies toward a target point at ``(phi_c + s * half_width, elevation)`` with side
``s = +-1``. When ``s * phi_rel`` exceeds ``switch_fraction * half_width`` the side flips and
the kite makes an up-turn at full roll (``chi`` turns through 0; a down-turn through
``pi`` with ``down_loops=True``) until the course error is
below 60 deg; otherwise the roll is ``psi = psi_max * clip(course_gain * (chi_des - chi), -1,
1)``. ``psi_max`` gives the turn radius ``turn_radius`` (for a point mass
``R = m / (1/2 rho A c_L sin psi)``, independent of speed) plus the roll that carries the
kite's weight, ``sin psi_max = m / (1/2 rho A c_L) (1/R + g cos(elevation) / |v_a|^2)``,
at most 30 deg. The steering input is
``psi / c_u`` clipped to [-1, 1]. Below ``minimum_elevation`` the kite is steered straight up.

Winch law and pumping cycle
---------------------------
The reel acceleration is ``clip((Ldot_target - Ldot) / reel_time_constant,
-max_reel_acceleration, max_reel_acceleration)``. Phases (``phase`` column):

* ``"reel-out"``: figure-eights, ``Ldot_target = reelout_factor * max(w_mean . r, 0)`` (a
  third of the radial wind is the textbook optimum); ends at ``max_length``.
* ``"transition"``: the winch starts reeling in at half the reel-in speed, the kite is
  steered to the reel-in point ``(phi_c, reelin_elevation)`` and depowered over
  ``depower_time`` (``c_L`` and ``c_D`` ramp to ``depower_lift_factor`` and
  ``depower_drag_factor`` times their powered values); ends when the kite is within 10 deg
  of the reel-in elevation or after ``transition_timeout``.
* ``"reel-in"``: ``Ldot_target = -reelin_speed`` toward the reel-in point; ends at
  ``min_length``.
* ``"transition"`` back: reel stops, power ramps back, figure-eights resume; ends when the
  kite is below ``elevation + 10 deg`` or after ``transition_timeout``.

With ``pumping=False`` the kite flies figure-eights on a constant ``min_length`` tether
(``phase = "figure-eight"``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass
from typing import Any, NamedTuple

import numba
import numpy as np
import pandas as pd

from ..data_formats.flightlog import FlightLog, Site
from ..data_formats.systems import System
from ..exceptions import ConfigurationError, SimulationDiverged
from ..model.pointmass import (
    NU,
    NX,
    P_ANGLE_DIAMETER,
    P_ANGLE_MU,
    P_AREA,
    P_DRUM_INERTIA,
    P_DRUM_RADIUS,
    P_GRAVITY,
    P_KCU_DISTANCE,
    P_KITE_MASS,
    P_KITE_VOLUME,
    P_LINE_VEER,
    P_PITOT_BELOW,
    P_RHO,
    P_SHEAR_FIXED,
    P_TETHER_DIAMETER,
    P_TETHER_MU,
    P_ZREF,
    _acceleration,
    _line_ground_load,
    fx_into,
    pack_parameters,
    set_line_shear,
)
from .sensors import sample_sensors
from .truth import make_raw_table, truth_table
from .wind import WindField, speed_direction, velocity_kernel

__all__ = ["PHASES", "PointMassController", "SimulationOutput", "simulate_pointmass"]

#: Phase codes of the compiled loop -> labels of the ``phase`` column.
PHASES: tuple[str, ...] = ("reel-out", "transition", "reel-in", "transition", "figure-eight")


@dataclass(frozen=True)
class PointMassController:
    """Steering and winch law of the point-mass simulator (see the module docstring).

    Parameters
    ----------
    pumping : bool
        Fly pumping cycles (reel-out, transition, reel-in, transition); otherwise fly
        figure-eights on a constant ``min_length`` tether.
    min_length, max_length : float
        Tether length at the start of reel-out and at its end. [m]
    elevation : float
        Elevation of the figure-eight target points. [rad]
    half_width : float
        Azimuth of the target points either side of the downwind direction. [rad]
    switch_fraction : float
        The side flips when the kite's relative azimuth passes this fraction of
        ``half_width``. [-]
    turn_radius : float
        Radius of the turns at full roll. [m]
    course_gain : float
        Roll (as a fraction of the maximum) per radian of course error. [1/rad]
    minimum_elevation : float
        Below this the kite is steered straight up. [rad]
    reelout_factor : float
        Reel-out speed over the radial component of the mean wind. [-]
    reelin_speed : float
        Reel-in speed. [m/s]
    reelin_elevation : float
        Elevation of the reel-in point (downwind azimuth). [rad]
    depower_lift_factor, depower_drag_factor : float
        ``c_L`` and ``c_D`` during reel-in relative to the powered values. [-]
    depower_time : float
        Duration of the power ramps in the transitions. [s]
    transition_timeout : float
        Longest transition. [s]
    reel_time_constant : float
        Time constant of the reel-speed tracking. [s]
    max_reel_acceleration : float
        Limit of the reel acceleration. [m/s^2]
    down_loops : bool
        Turn downward at the sides (heavy kites keep their speed through the turn) instead of
        upward.
    """

    pumping: bool = True
    min_length: float = 200.0
    max_length: float = 300.0
    elevation: float = math.radians(25.0)
    half_width: float = math.radians(22.0)
    switch_fraction: float = 0.8
    turn_radius: float = 12.0
    course_gain: float = 2.0
    minimum_elevation: float = math.radians(12.0)
    reelout_factor: float = 0.3
    reelin_speed: float = 4.0
    reelin_elevation: float = math.radians(55.0)
    depower_lift_factor: float = 0.4
    depower_drag_factor: float = 0.7
    depower_time: float = 4.0
    transition_timeout: float = 12.0
    reel_time_constant: float = 1.0
    max_reel_acceleration: float = 2.0
    down_loops: bool = False

    def __post_init__(self) -> None:
        if not 0 < self.min_length <= self.max_length:
            raise ConfigurationError("need 0 < min_length <= max_length")
        if self.pumping and self.max_length <= self.min_length:
            raise ConfigurationError("pumping needs max_length > min_length")
        if self.turn_radius <= 0 or self.reel_time_constant <= 0:
            raise ConfigurationError("turn_radius and reel_time_constant must be > 0")

    @classmethod
    def for_system(cls, system: System, **overrides: Any) -> PointMassController:
        """Defaults suited to a system: heavy kites (over 1 kg/m^2) fly down-loops.

        A kite with a wing loading ``(kite_mass + kcu_mass) / kite_area`` above 1 kg/m^2 (the
        Kitepower
        V3 preset: 1.8 kg/m^2) loses too much speed in up-turns and too much lift when
        depowered, so it gets ``down_loops=True``, ``depower_lift_factor=0.6`` and a 30 deg
        figure-eight elevation. ``overrides`` are applied last.
        """
        settings: dict[str, Any] = {}
        if (system.kite_mass + getattr(system, "kcu_mass", 0.0)) / system.kite_area > 1.0:
            settings.update(down_loops=True, depower_lift_factor=0.6,
                            elevation=math.radians(30.0))
        settings.update(overrides)
        return cls(**settings)

    def _vector(self) -> np.ndarray:
        return np.array([
            float(self.pumping), self.min_length, self.max_length, self.elevation,
            self.half_width, self.switch_fraction, self.turn_radius, self.course_gain,
            self.minimum_elevation, self.reelout_factor, self.reelin_speed,
            self.reelin_elevation, self.depower_lift_factor, self.depower_drag_factor,
            self.depower_time, self.transition_timeout, self.reel_time_constant,
            self.max_reel_acceleration, float(self.down_loops),
        ])


# controller parameter indices
_C_PUMP, _C_LMIN, _C_LMAX, _C_EL, _C_HW, _C_SW, _C_RTURN, _C_GAIN, _C_ELMIN, _C_FRO, \
    _C_VRI, _C_ELRI, _C_DPL, _C_DPD, _C_TDP, _C_TTO, _C_TAU, _C_AMAX, _C_DOWN = range(19)
# loop state indices: x(3) v(3) L Ldot side turning phase phase_time power(0..1) t
_S_L, _S_LD, _S_SIDE, _S_TURN, _S_PHASE, _S_PT, _S_POW, _S_T = range(6, 14)
_NS = 14
# output columns
_O_COLS = (
    "position_x", "position_y", "position_z", "velocity_x", "velocity_y", "velocity_z",
    "acceleration_x", "acceleration_y", "acceleration_z", "tether_length",
    "tether_reelout_speed", "tether_force", "airspeed", "winch_torque", "steering_input",
    "wind_x", "wind_y", "wind_z", "wind_mean_x", "wind_mean_y", "c_L", "c_D", "c_u", "phase",
    "reel_acceleration", "depower_input",
)
_NO = len(_O_COLS)


class SimulationOutput(NamedTuple):
    """What a simulator returns.

    Attributes
    ----------
    raw : DataFrame
        Raw simulation table (:mod:`kitewind.simulation.truth`).
    log : FlightLog
        Noisy sensor streams (:func:`kitewind.simulation.sensors.sample_sensors`).
    truth : DataFrame
        Truth table (:func:`kitewind.simulation.truth.truth_table`).
    """

    raw: pd.DataFrame
    log: FlightLog
    truth: pd.DataFrame


@numba.njit(cache=True)
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@numba.njit(cache=True)
def _accel3(t, x0, x1, x2, v0, v1, v2, cl, cd, cu, steer, lddot, p, wargs):
    w0, w1, w2 = velocity_kernel(t, x0, x1, x2, *wargs)
    a0, a1, a2, lam, va2 = _acceleration(x0, x1, x2, v0, v1, v2, w0, w1, w2, cl, cd, cu, steer,
                                         lddot, 0.0, 0.0, p[P_SHEAR_FIXED], p)
    return a0, a1, a2, lam, va2, w0, w1, w2


@numba.njit(cache=True)
def _control(s, cp, p, cl0, cd0, cu, dt, wmx, wmy):
    """Controller at the current loop state; updates side/turn/phase in ``s``.

    Returns ``(steer, lddot, c_L, c_D)``.
    """
    x0, x1, x2 = s[0], s[1], s[2]
    v0, v1, v2 = s[3], s[4], s[5]
    r = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    el = math.asin(min(1.0, max(-1.0, x2 / r)))
    az = math.atan2(x1, x0)
    centre = math.atan2(wmy, wmx)
    az_rel = _wrap(az - centre)
    length = s[_S_L]
    phase = int(s[_S_PHASE])
    s[_S_PT] += dt
    # ----- phase logic
    if cp[_C_PUMP] > 0.5:
        if phase == 0 and length >= cp[_C_LMAX]:
            phase = 1
            s[_S_PT] = 0.0
        elif phase == 1 and (el > cp[_C_ELRI] - math.radians(10.0) or s[_S_PT] > cp[_C_TTO]):
            phase = 2
            s[_S_PT] = 0.0
        elif phase == 2 and length <= cp[_C_LMIN]:
            phase = 3
            s[_S_PT] = 0.0
        elif phase == 3 and ((el < cp[_C_EL] + math.radians(10.0) and s[_S_PT] > cp[_C_TDP])
                             or s[_S_PT] > cp[_C_TTO]):
            phase = 0
            s[_S_PT] = 0.0
            s[_S_TURN] = 0.0
    else:
        phase = 4
    s[_S_PHASE] = phase
    # ----- power (1 powered .. 0 depowered)
    ramp = dt / cp[_C_TDP] if cp[_C_TDP] > 0 else 1.0
    if phase == 1 or phase == 2:
        s[_S_POW] = max(0.0, s[_S_POW] - ramp)
    else:
        s[_S_POW] = min(1.0, s[_S_POW] + ramp)
    pw = s[_S_POW]
    cl = cl0 * (cp[_C_DPL] + (1.0 - cp[_C_DPL]) * pw)
    cd = cd0 * (cp[_C_DPD] + (1.0 - cp[_C_DPD]) * pw)
    # ----- reel
    if phase == 0:
        wr = (wmx * x0 + wmy * x1) / r
        target = cp[_C_FRO] * max(wr, 0.0)
    elif phase == 2:
        target = -cp[_C_VRI]
    elif phase == 1:
        target = -0.5 * cp[_C_VRI]
    else:
        target = 0.0
    lddot = (target - s[_S_LD]) / cp[_C_TAU]
    lddot = min(cp[_C_AMAX], max(-cp[_C_AMAX], lddot))
    # ----- steering
    ca, sa = math.cos(az), math.sin(az)
    ce, se = math.cos(el), math.sin(el)
    v_az = -sa * v0 + ca * v1
    v_el = -se * ca * v0 - se * sa * v1 + ce * v2
    chi = math.atan2(v_az, v_el)
    m = p[P_KITE_MASS] + p[P_RHO] * p[P_KITE_VOLUME] + p[P_TETHER_MU] * r / 3.0
    qa = 0.5 * p[P_RHO] * p[P_AREA]
    va2 = (wmx - v0) ** 2 + (wmy - v1) ** 2 + v2 * v2
    # roll for the turn radius plus the roll that carries the kite's weight in a turn
    sinpsi = m / (qa * max(cl, 1e-3)) * (1.0 / cp[_C_RTURN] + p[P_GRAVITY] * ce / max(va2, 1.0))
    psi_max = math.asin(min(0.5, sinpsi))
    if phase == 1 or phase == 2:
        t_az = 0.0
        t_el = cp[_C_ELRI]
        s[_S_TURN] = 0.0
    else:
        side = s[_S_SIDE]
        if side > 0 and az_rel > cp[_C_SW] * cp[_C_HW]:
            side = -1.0
            s[_S_TURN] = 1.0
        elif side < 0 and az_rel < -cp[_C_SW] * cp[_C_HW]:
            side = 1.0
            s[_S_TURN] = 1.0
        s[_S_SIDE] = side
        t_az = side * cp[_C_HW]
        t_el = cp[_C_EL]
    chi_des = math.atan2(_wrap(t_az - az_rel) * ce, t_el - el)
    err = _wrap(chi_des - chi)
    if el < cp[_C_ELMIN]:
        err = _wrap(0.0 - chi)
        s[_S_TURN] = 0.0
    if s[_S_TURN] > 0.5:
        if abs(err) < math.radians(60.0):
            s[_S_TURN] = 0.0
            psi = psi_max * min(1.0, max(-1.0, cp[_C_GAIN] * err))
        else:
            psi = s[_S_SIDE] * psi_max if cp[_C_DOWN] < 0.5 else -s[_S_SIDE] * psi_max
    else:
        psi = psi_max * min(1.0, max(-1.0, cp[_C_GAIN] * err))
    steer = psi / cu if cu != 0.0 else 0.0
    steer = min(1.0, max(-1.0, steer))
    return steer, lddot, cl, cd


@numba.njit(cache=True)
def _run_chunk(s, k0, k1, n_sub, dt, t0, cp, p, cl0, cd0, cu, wargs, wargs_mean, every,
               use_fx, out, j_out):
    """Advance the loop state ``s`` from step ``k0`` to ``k1``, recording every ``every``."""
    q = np.zeros(NX)
    qn = np.zeros(NX)
    u = np.zeros(NU)
    j = j_out
    for k in range(k0, k1):
        t = t0 + k * dt
        s[_S_T] = t
        wm0, wm1, wm2 = velocity_kernel(t, s[0], s[1], s[2], *wargs_mean)
        steer, lddot, cl, cd = _control(s, cp, p, cl0, cd0, cu, dt, wm0, wm1)
        if k % every == 0 and j < out.shape[0]:
            a0, a1, a2, lam, va2, w0, w1, w2 = _accel3(t, s[0], s[1], s[2], s[3], s[4], s[5],
                                                       cl, cd, cu, steer, lddot, p, wargs)
            if use_fx:
                w2 = 0.0
                a0, a1, a2, lam, va2 = _acceleration(s[0], s[1], s[2], s[3], s[4], s[5], w0,
                                                     w1, 0.0, cl, cd, cu, steer, lddot, 0.0,
                                                     0.0, p[P_SHEAR_FIXED], p)
            out[j, 0] = s[0]
            out[j, 1] = s[1]
            out[j, 2] = s[2]
            out[j, 3] = s[3]
            out[j, 4] = s[4]
            out[j, 5] = s[5]
            out[j, 6] = a0
            out[j, 7] = a1
            out[j, 8] = a2
            out[j, 9] = s[_S_L]
            out[j, 10] = s[_S_LD]
            out[j, 11] = lam
            out[j, 12] = math.sqrt(va2)
            rad = p[P_DRUM_RADIUS]
            out[j, 13] = rad * lam - p[P_DRUM_INERTIA] * lddot / rad
            out[j, 14] = steer
            out[j, 15] = w0
            out[j, 16] = w1
            out[j, 17] = w2
            out[j, 18] = wm0
            out[j, 19] = wm1
            out[j, 20] = cl
            out[j, 21] = cd
            out[j, 22] = cu
            out[j, 23] = s[_S_PHASE]
            out[j, 24] = lddot
            out[j, 25] = 1.0 - s[_S_POW]
            j += 1
        h = dt / n_sub
        for _ in range(n_sub):
            length = s[_S_L]
            ld = s[_S_LD]
            if use_fx:
                w0, w1, w2 = velocity_kernel(t, s[0], s[1], s[2], *wargs)
                a0, a1, a2, lam, va2 = _acceleration(s[0], s[1], s[2], s[3], s[4], s[5], w0,
                                                     w1, 0.0, cl, cd, cu, steer, lddot, 0.0,
                                                     0.0, p[P_SHEAR_FIXED], p)
                for i in range(6):
                    q[i] = s[i]
                q[6] = a0
                q[7] = a1
                q[8] = a2
                q[9] = w0
                q[10] = w1
                q[11] = cl
                q[12] = cd
                q[13] = cu
                s[_S_L] = length + h * ld + 0.5 * h * h * lddot
                s[_S_LD] = ld + h * lddot
                u[0] = steer
                u[1] = s[_S_L] - p[P_KCU_DISTANCE]
                u[2] = s[_S_LD]
                u[3] = lddot
                u[4] = 0.0
                u[5] = 0.0
                u[6] = math.nan
                u[7] = math.nan
                u[8] = math.nan
                u[9] = math.nan
                u[10] = math.nan
                # q holds the wind AT the kite: reference height = kite height, so the
                # profile factor is one and only the line below sees the shear
                p[P_ZREF] = s[2] if s[2] > 1.0 else 1.0
                fx_into(q, u, p, h, qn)
                for i in range(6):
                    s[i] = qn[i]
            else:
                x0, x1, x2, v0, v1, v2 = s[0], s[1], s[2], s[3], s[4], s[5]
                k1a = _accel3(t, x0, x1, x2, v0, v1, v2, cl, cd, cu, steer, lddot, p, wargs)
                hh = 0.5 * h
                k2a = _accel3(t + hh, x0 + hh * v0, x1 + hh * v1, x2 + hh * v2,
                              v0 + hh * k1a[0], v1 + hh * k1a[1], v2 + hh * k1a[2],
                              cl, cd, cu, steer, lddot, p, wargs)
                v20 = v0 + hh * k1a[0]
                v21 = v1 + hh * k1a[1]
                v22 = v2 + hh * k1a[2]
                k3a = _accel3(t + hh, x0 + hh * v20, x1 + hh * v21, x2 + hh * v22,
                              v0 + hh * k2a[0], v1 + hh * k2a[1], v2 + hh * k2a[2],
                              cl, cd, cu, steer, lddot, p, wargs)
                v30 = v0 + hh * k2a[0]
                v31 = v1 + hh * k2a[1]
                v32 = v2 + hh * k2a[2]
                v40 = v0 + h * k3a[0]
                v41 = v1 + h * k3a[1]
                v42 = v2 + h * k3a[2]
                k4a = _accel3(t + h, x0 + h * v30, x1 + h * v31, x2 + h * v32,
                              v40, v41, v42, cl, cd, cu, steer, lddot, p, wargs)
                s[0] = x0 + h / 6.0 * (v0 + 2 * v20 + 2 * v30 + v40)
                s[1] = x1 + h / 6.0 * (v1 + 2 * v21 + 2 * v31 + v41)
                s[2] = x2 + h / 6.0 * (v2 + 2 * v22 + 2 * v32 + v42)
                s[3] = v0 + h / 6.0 * (k1a[0] + 2 * k2a[0] + 2 * k3a[0] + k4a[0])
                s[4] = v1 + h / 6.0 * (k1a[1] + 2 * k2a[1] + 2 * k3a[1] + k4a[1])
                s[5] = v2 + h / 6.0 * (k1a[2] + 2 * k2a[2] + 2 * k3a[2] + k4a[2])
                s[_S_L] = length + h * ld + 0.5 * h * h * lddot
                s[_S_LD] = ld + h * lddot
                # projection onto |x| = L, r.v = Ldot
                r = math.sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2])
                kk = s[_S_L] / r
                s[0] *= kk
                s[1] *= kk
                s[2] *= kk
                ln = s[_S_L]
                vr = (s[0] * s[3] + s[1] * s[4] + s[2] * s[5]) / ln
                dv = s[_S_LD] - vr
                s[3] += dv * s[0] / ln
                s[4] += dv * s[1] / ln
                s[5] += dv * s[2] / ln
            t += h
        if not (s[2] > -1.0):  # crashed: stop early, the caller raises
            return j, k + 1
    return j, k1


@numba.njit(cache=True)
def _ground_measurements(out, line_shear, p):
    """Tension and tether angles at the ground for every recorded row.

    The line is the estimator's: straight, pivoting at the ground, carrying its own drag,
    weight and inertia (:func:`kitewind.model.pointmass._line_ground_load`) in the field's
    shear and veer below the kite; the force at the ground is ``lambda r + Q`` and the line
    leaves the ground along it.
    """
    n = out.shape[0]
    res = np.empty((n, 3))
    for j in range(n):
        x0, x1, x2 = out[j, 0], out[j, 1], out[j, 2]
        r = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
        rx, ry, rz = x0 / r, x1 / r, x2 / r
        length = r - p[P_KCU_DISTANCE]
        if length < 1.0:
            length = 1.0
        k = length / r
        lam = out[j, 11]
        g0, g1, g2 = _line_ground_load(rx, ry, rz, length, k * out[j, 3], k * out[j, 4],
                                       k * out[j, 5], k * out[j, 6], k * out[j, 7],
                                       k * out[j, 8], out[j, 15], out[j, 16], line_shear,
                                       p[P_TETHER_MU], p[P_TETHER_DIAMETER], p,
                                       p[P_LINE_VEER])
        f0 = lam * rx + g0
        f1 = lam * ry + g1
        f2 = lam * rz + g2
        force = math.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
        a0, a1, a2 = _line_ground_load(rx, ry, rz, length, k * out[j, 3], k * out[j, 4],
                                       k * out[j, 5], k * out[j, 6], k * out[j, 7],
                                       k * out[j, 8], out[j, 15], out[j, 16], line_shear,
                                       p[P_ANGLE_MU], p[P_ANGLE_DIAMETER], p,
                                       p[P_LINE_VEER])
        ar = a0 * rx + a1 * ry + a2 * rz
        t0 = force * rx + a0 - ar * rx
        t1 = force * ry + a1 - ar * ry
        t2 = force * rz + a2 - ar * rz
        nt = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
        res[j, 0] = force
        res[j, 1] = math.asin(min(1.0, max(-1.0, t2 / nt)))
        res[j, 2] = math.atan2(t1, t0)
    return res


def simulate_pointmass(*, duration: float, wind: WindField, system: System, site: Site,
                       dt_sim: float = 0.01, seed: int = 0,
                       progress: Callable[[int, int], None] | None = None,
                       controller: PointMassController | None = None,
                       output_rate: float = 100.0,
                       start: pd.Timestamp | str = "2024-06-01T12:00:00Z",
                       spin_up: float = 60.0,
                       integrator: str = "rk4",
                       substeps: int = 1,
                       aerodynamics: Mapping[str, float] | None = None,
                       sensor_options: Mapping[str, Any] | None = None,
                       tether_drag_weighting: str = "virtual-work",
                       line_angles: bool = False) -> SimulationOutput:
    """Fly the point-mass model through a wind field and sample sensors.

    Parameters
    ----------
    duration : float
        Simulated time after the spin-up. [s]
    wind : WindField
        Wind; its ``x_axis_azimuth`` must equal ``site.x_axis_azimuth``.
    system : System
        Kite system (masses, areas, tether, drum; ``lift_coefficient``, ``drag_coefficient``
        and ``roll_gain`` are the true powered ``c_L``, ``c_D``, ``c_u`` unless
        ``aerodynamics`` overrides them).
    site : Site
        Ground-station site (frame orientation; ``anemometer_height`` adds the ground
        anemometer columns and stream).
    dt_sim : float
        Integration and controller step. [s]
    seed : int
        Seed of the sensor noise (the wind has its own seed).
    progress : callable, optional
        ``progress(done, total)`` in steps, called once per simulated minute.
    controller : PointMassController, optional
        Steering and winch law; default ``PointMassController.for_system(system)``.
    output_rate : float
        Rate of the raw table; ``1 / dt_sim`` must be a multiple of it. [Hz]
    start : Timestamp or str
        UTC time of the first raw sample (after the spin-up).
    spin_up : float
        Simulated time before ``start`` that is not recorded, so the log starts flying. [s]
    integrator : {"rk4", "fx"}
        See the module docstring.
    substeps : int
        Integration sub-steps per controller step.
    aerodynamics : dict, optional
        ``{"c_L": ..., "c_D": ..., "c_u": ...}`` true powered coefficients.
    sensor_options : dict, optional
        Keyword arguments for :func:`~kitewind.simulation.sensors.sample_sensors` (``rates``,
        ``noise``, ``bias``, ``scale``, ``dropout``); ``seed`` is this function's.
    tether_drag_weighting : {"virtual-work", "paper"}
        Passed to :func:`~kitewind.model.pointmass.pack_parameters`.
    line_angles : bool
        Log the tether angles of the quasi-static line at the ground (sagging and lagging
        behind the kite, :func:`kitewind.model.pointmass._line_ground_load`) instead of the
        rod's chord, for testing the estimator's line angle model.

    Returns
    -------
    SimulationOutput
        ``(raw, log, truth)``.

    Raises
    ------
    ConfigurationError
        On inconsistent options (frame azimuths differ, bad rates, unknown integrator).
    SimulationDiverged
        If the kite hits the ground (the controller failed; the message says when). A
        ``RuntimeError``, as before.
    """
    if not math.isclose(wind.x_axis_azimuth, site.x_axis_azimuth, abs_tol=1e-12):
        raise ConfigurationError(
            f"wind.x_axis_azimuth ({wind.x_axis_azimuth}) differs from the site's "
            f"({site.x_axis_azimuth}); build the WindField with the site's azimuth")
    if integrator not in ("rk4", "fx"):
        raise ConfigurationError(f"integrator must be 'rk4' or 'fx', got {integrator!r}")
    if duration <= 0 or dt_sim <= 0 or spin_up < 0 or substeps < 1:
        raise ConfigurationError("duration and dt_sim must be > 0, spin_up >= 0, substeps >= 1")
    every = round(1.0 / (dt_sim * output_rate))
    if every < 1 or not math.isclose(every * dt_sim * output_rate, 1.0, rel_tol=1e-9):
        raise ConfigurationError(
            f"output_rate {output_rate} Hz must divide the simulation rate {1 / dt_sim} Hz")
    ctrl = controller or PointMassController.for_system(system)
    aero = {"c_L": system.lift_coefficient, "c_D": system.drag_coefficient,
            "c_u": system.roll_gain, **(aerodynamics or {})}
    unknown = set(aero) - {"c_L", "c_D", "c_u"}
    if unknown:
        raise ConfigurationError(f"unknown aerodynamics key(s) {sorted(unknown)}")
    # every line of the system carries drag and weight (a multi-line kite's control lines)
    p = pack_parameters(system, tether_drag_weighting=tether_drag_weighting, all_lines=True)
    # the wind along the line follows the field's power law below the kite
    line_shear = float(wind.shear_exponent) if wind.shear == "power" else 0.0
    p[P_SHEAR_FIXED] = line_shear
    set_line_shear(p, line_shear)
    p[P_LINE_VEER] = float(wind.veer)  # and its veer (in the line's ground loads)
    cp = ctrl._vector()
    wargs = wind.kernel_args()
    wargs_mean = wind.kernel_args(turbulence=False)

    # initial state: at rest at the figure-eight elevation, downwind, on min_length
    wm = wind.mean_velocity(-spin_up, ctrl.min_length * math.sin(ctrl.elevation))[0]
    centre = math.atan2(wm[1], wm[0])
    el0 = ctrl.elevation + math.radians(5.0)
    length0 = ctrl.min_length
    s = np.zeros(_NS)
    s[0:3] = length0 * np.array([math.cos(el0) * math.cos(centre),
                                 math.cos(el0) * math.sin(centre), math.sin(el0)])
    s[_S_L] = length0
    s[_S_SIDE] = 1.0
    s[_S_PHASE] = 0.0 if ctrl.pumping else 4.0
    s[_S_POW] = 1.0

    n_spin = round(spin_up / dt_sim)
    n_steps = round(duration / dt_sim)
    n_out = n_steps // every + 1
    out = np.zeros((n_out, _NO))
    dummy = np.zeros((0, _NO))
    t0 = -n_spin * dt_sim
    args = (cp, p, float(aero["c_L"]), float(aero["c_D"]), float(aero["c_u"]), wargs,
            wargs_mean)
    use_fx = integrator == "fx"
    if n_spin:
        _, kdone = _run_chunk(s, 0, n_spin, substeps, dt_sim, t0, *args, every, use_fx,
                              dummy, 0)
        if kdone < n_spin:
            raise SimulationDiverged(f"the kite hit the ground during the spin-up at "
                                     f"t = {t0 + kdone * dt_sim:.1f} s")
    chunk = max(1, round(60.0 / dt_sim))
    j = 0
    total = n_steps + 1
    k = 0
    wall = time.perf_counter()
    while k < total:
        k1 = min(total, k + chunk)
        j, kdone = _run_chunk(s, n_spin + k, n_spin + k1, substeps, dt_sim, t0, *args, every,
                              use_fx, out, j)
        if kdone < n_spin + k1:
            raise SimulationDiverged(
                f"the kite hit the ground at t = {(kdone - n_spin) * dt_sim:.1f} s"
                f" (phase {PHASES[int(s[_S_PHASE])]})")
        k = k1
        if progress is not None:
            progress(k, total)
    wall = time.perf_counter() - wall
    out = out[:j]
    times = np.arange(j) * (every * dt_sim)
    cols = {name: out[:, i] for i, name in enumerate(_O_COLS)
            if name not in ("phase", "wind_mean_x", "wind_mean_y", "reel_acceleration")}
    # the ground station measures the tension at the ground (the line's own weight is
    # carried there); its angle sensor sees the rod's chord (the estimator's own model), or
    # with line_angles the tangent of the quasi-static line at the ground
    ground = _ground_measurements(out, line_shear, p)
    cols["kite_tether_force"] = out[:, 11]
    cols["tether_force"] = ground[:, 0]
    if line_angles:
        cols["tether_elevation"] = ground[:, 1]
        cols["tether_azimuth"] = ground[:, 2]
    else:
        r = np.linalg.norm(out[:, 0:3], axis=1)
        cols["tether_elevation"] = np.arcsin(np.clip(out[:, 2] / r, -1, 1))
        cols["tether_azimuth"] = np.arctan2(out[:, 1], out[:, 0])
    # the drum pays out the line up to its end (a control unit or bridle knot below the kite)
    cols["tether_length"] = out[:, 9] - p[P_KCU_DISTANCE]
    d_pitot = float(p[P_PITOT_BELOW])  # the system's pitot_offset, as the estimator sees it
    if d_pitot > 0.0:
        # a pitot on the line d below the kite: the rod turns about the station, so the
        # pitot's crosswind velocity is (r - d) / r of the kite's (the estimator's model)
        x, v = out[:, 0:3], out[:, 3:6]
        rr = np.linalg.norm(x, axis=1)[:, None]
        rhat = x / rr
        radial = np.sum(v * rhat, axis=1)[:, None] * rhat
        v_pitot = v - (d_pitot / rr) * (v - radial)
        cols["pitot_airspeed"] = np.linalg.norm(out[:, 15:18] - v_pitot, axis=1)
    speed, direction = speed_direction(out[:, 15:17], x_axis_azimuth=wind.x_axis_azimuth)
    cols["wind_speed"] = speed
    cols["wind_direction"] = direction
    mspeed, mdir = speed_direction(out[:, 18:20], x_axis_azimuth=wind.x_axis_azimuth)
    cols["wind_speed_mean"] = mspeed
    cols["wind_direction_mean"] = mdir
    cols["phase"] = np.array(PHASES, dtype=object)[out[:, 23].astype(int)]
    if site.anemometer_height is not None:
        ground = np.zeros((j, 3))
        ground[:, 2] = site.anemometer_height
        gw = wind.velocity(times, ground)
        gs, gd = speed_direction(gw, x_axis_azimuth=wind.x_axis_azimuth)
        cols["ground_wind_speed"] = gs
        cols["ground_wind_direction"] = gd
    raw = make_raw_table(times, cols, start=start)
    meta = {"tether_angle_source": "ground" if line_angles else "chord", "simulation": {
        "simulator": "pointmass", "line_angles": bool(line_angles), "integrator": integrator,
        "dt_sim": dt_sim,
        "output_rate": output_rate, "duration": duration, "spin_up": spin_up,
        "controller": asdict(ctrl), "aerodynamics": aero, "winch_mode": "reel-speed",
        "tether_drag_weighting": tether_drag_weighting,
        "line_shear_exponent": line_shear,
        "wind": {"speed": wind.speed, "direction": wind.direction,
                 "reference_height": wind.reference_height, "shear": wind.shear,
                 "turbulence_intensity": wind.turbulence_intensity, "seed": wind.seed,
                 "changes": [asdict(c) for c in wind.changes]},
        "wall_time_s": wall,
    }}
    opts = dict(sensor_options or {})
    opts.pop("seed", None)
    log = sample_sensors(raw, site=site, system=system, seed=seed, metadata=meta, **opts)
    return SimulationOutput(raw=raw, log=log, truth=truth_table(raw))
