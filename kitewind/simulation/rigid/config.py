"""Parameters of the rigid-body simulator: kite body, bridle geometry, lines and drums.

Defaults describe an EK30-like three-line, ground-steered LEI kite. The paper gives mass
(6 kg), area (12.8 m^2), main-tether mass and diameter (1.3 kg/100 m, 9 mm), tether drag
coefficient (1.2) and drum inertia (27 kg m^2); they come from the :class:`System`. The rest
is assumed and stated here:

* inertia ``(18, 4, 20) kg m^2`` (6 kg spread over a 6 m span and 2.2 m chord, plus textile);
* lines attach to bridle points 3 m below the centre of mass: the main line at
  ``(0.2, 0, 3.0) m`` (body axes), the control lines at the tips ``(-0.8, -+2.4, 2.965) m``,
  so that with equal line lengths the tether leans 2 deg behind the body ``z`` axis (trim
  pitch); lengthening both control lines by ``Delta`` pitches the nose down by about
  ``Delta / 1 m`` rad (depower), a length difference ``Delta_s`` rolls the kite by about
  ``Delta_s / 4.8 m`` rad relative to the lines (steering);
* control lines 5 mm, same material density as the main line; axial stiffness ``EA``
  3.0e6 N (main) and 1.0e6 N (control), i.e. an effective Dyneema modulus of about 50 GPa;
  material damping ``c = 1500 N s`` (per-segment ``c / l``, damping ratio about 0.2);
* main drum radius from the system (0.2 m), Coulomb 5 N m and viscous 2 N m s friction;
  control drums 0.1 m radius, 0.5 kg m^2, 1 N m and 0.5 N m s.

Default discretisation: 8 segments per line and a 1 ms Runge-Kutta step. The axial modes of
the shortest segments (about 25 m at 200 m of line) are near 1200 rad/s, inside the RK4
stability limit (2.8 / dt); 8 segments resolve the first few transverse modes of the sag.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...data_formats.systems import System
from .aero import AeroTable, default_aero_table
from .dynamics import (
    L_C,
    L_CD,
    L_CV,
    L_D,
    L_EA,
    L_J,
    L_MU,
    L_R,
    L_TC,
    P_AERO,
    P_AREA,
    P_CHORD,
    P_CTAUMAX,
    P_CW,
    P_CZ,
    P_G,
    P_JX,
    P_JXZ,
    P_JY,
    P_JZ,
    P_LINE,
    P_LSTRIDE,
    P_MK,
    P_N,
    P_RHO,
    P_SIZE,
    P_SPAN,
    P_TAUMAX,
    P_TAUV,
    P_TDAMP,
    P_TDRAG,
)

__all__ = ["RigidKiteConfig"]


@dataclass(frozen=True)
class RigidKiteConfig:
    """Everything physical about the rigid-body simulator except the controller.

    Parameters
    ----------
    system : System
        Kite system (mass, area, main tether, drum, air density).
    segments : int
        Segments per line (``n - 1`` point masses each). [-]
    time_step : float
        Runge-Kutta step. [s]
    inertia : tuple of 4 floats
        ``J_xx, J_yy, J_zz, J_xz`` in body axes. [kg m^2]
    span, chord : float
        Aerodynamic reference lengths. [m]
    attach_main, attach_control : tuple of 3 floats
        Body-axis attachment points of the main line and of the RIGHT control line (the
        left one mirrors ``y``). [m]
    control_diameter : float
        Control-line diameter. [m]
    main_stiffness, control_stiffness : float
        Axial stiffness ``EA``. [N]
    damping : float
        Material damping ``c``; a segment of rest length ``l`` has ``c / l``. [N s]
    drum_friction : tuple of 2 floats
        Main drum Coulomb [N m] and viscous [N m s] friction.
    control_drum : tuple of 4 floats
        Control drums' radius [m], inertia [kg m^2], Coulomb [N m] and viscous [N m s]
        friction.
    control_servo : tuple of 2 floats
        Control-drum position servo natural frequency [rad/s] and damping ratio [-].
    motor_torque_limit : tuple of 2 floats
        Main and control motor torque limits. [N m]
    speed_loop_time : float
        Time constant of the main drum's speed loop in reel-in. [s]
    gravity : float
        [m/s^2]
    aero : AeroTable
        Kite aerodynamics.
    """

    system: System = field(default_factory=lambda: System(name="ek30", line_count=3))
    segments: int = 8
    time_step: float = 1e-3
    inertia: tuple[float, float, float, float] = (18.0, 4.0, 20.0, 0.0)
    span: float = 6.0
    chord: float = 2.2
    attach_main: tuple[float, float, float] = (0.2, 0.0, 3.0)
    attach_control: tuple[float, float, float] = (-0.8, 2.4, 3.0 - math.tan(math.radians(2.0)))
    control_diameter: float = 0.004
    main_stiffness: float = 3.0e6
    control_stiffness: float = 1.0e6
    damping: float = 1500.0
    drum_friction: tuple[float, float] = (5.0, 2.0)
    control_drum: tuple[float, float, float, float] = (0.1, 0.5, 1.0, 0.5)
    control_servo: tuple[float, float] = (20.0, 0.9)
    motor_torque_limit: tuple[float, float] = (3000.0, 600.0)
    speed_loop_time: float = 0.5
    gravity: float = 9.81
    aero: AeroTable = field(default_factory=default_aero_table)

    @property
    def trim_pitch(self) -> float:
        """Angle by which the lines lean behind body ``z`` at equal line lengths. [rad]"""
        dx = self.attach_main[0] - self.attach_control[0]
        dz = self.attach_main[2] - self.attach_control[2]
        return math.atan2(dz, dx)

    def attachments(self) -> np.ndarray:
        """Body-axis attachment points, rows main, left, right. [m]"""
        cx, cy, cz = self.attach_control
        return np.array([self.attach_main, (cx, -cy, cz), (cx, cy, cz)], dtype=float)

    def parameter_vector(self) -> np.ndarray:
        """The compiled kernel's parameter vector (without controller entries)."""
        s = self.system
        P = np.zeros(P_SIZE)
        P[P_N] = self.segments
        P[P_MK] = s.kite_mass + s.air_density * s.kite_volume
        P[P_JX], P[P_JY], P[P_JZ], P[P_JXZ] = self.inertia
        P[P_RHO] = s.air_density
        P[P_AREA] = s.kite_area
        P[P_SPAN] = self.span
        P[P_CHORD] = self.chord
        P[P_G] = self.gravity
        P[P_AERO] = 1.0
        P[P_TDRAG] = 1.0
        P[P_TDAMP] = 1.0
        mu_c = s.tether_density * math.pi * self.control_diameter**2 / 4.0
        lines = (
            (s.tether_mass_per_length, self.main_stiffness, s.tether_diameter,
             s.drum_radius, s.drum_inertia, *self.drum_friction),
            (mu_c, self.control_stiffness, self.control_diameter, *self.control_drum),
            (mu_c, self.control_stiffness, self.control_diameter, *self.control_drum),
        )
        for j, (mu, ea, dia, rd, jd, tc, cv) in enumerate(lines):
            b = P_LINE + j * P_LSTRIDE
            P[b + L_MU] = mu
            P[b + L_EA] = ea
            P[b + L_C] = self.damping * (ea / self.main_stiffness) ** 0.5
            P[b + L_D] = dia
            P[b + L_CD] = s.tether_drag_coefficient
            P[b + L_R] = rd
            P[b + L_J] = jd
            P[b + L_TC] = tc
            P[b + L_CV] = cv
        P[P_TAUV] = self.speed_loop_time
        P[P_TAUMAX], P[P_CTAUMAX] = self.motor_torque_limit
        P[P_CW], P[P_CZ] = self.control_servo
        return P
