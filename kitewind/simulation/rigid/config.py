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

Kitepower topology (``topology="kcu"``, :mod:`.kcu`)
---------------------------------------------------
Chosen by :meth:`RigidKiteConfig.for_system` when the system has a suspended control unit
(``kcu_mass > 0``). The system gives the wing mass (V3: 14.2 kg), projected area (19.75 m^2),
main tether (10 mm, 0.057 kg/m), drum, KCU mass (22 kg), drag area (0.25 m^2) and its
distance below the wing (11.5 m). Assumed and stated here (V3 values, scaled by
``sqrt(area / 19.75 m^2)`` in length and by the mass for another KCU system):

* span 8.3 m and chord 2.5 m (projected); inertia ``(80, 12, 90) kg m^2``: the EK30's
  ratios ``J_xx = m b^2/12``, ``J_yy = 0.14 m c^2``, ``J_zz = 1.1 J_xx`` on the V3's mass,
  span and chord (the wing's arc and the bridle's mass are inside these round numbers);
* the KCU hangs ``kcu_distance`` straight below the centre of mass in body axes (``kcu_lean``
  0: the bridle axis is the body ``z`` axis at the unloaded geometry; the lines' stretch under
  load adds 1-3 cm);
* bridle: a front (power) line to ``(0.9, 0, 0.5) m`` (at the leading edge of the centre
  strut, below the centre of mass because of the wing's arc) and two rear (steering) lines to
  the trailing-edge tips ``(-1.3, -+3.6, 1.6) m``; massless spring-dampers of ``EA = 1e6 N``
  (a 4 mm Dyneema line) and ``c = 5000 N s`` (per line ``c / l``); the front line carries
  about 60 % of the load, each steering line 20 % (14 % when fully depowered). The 2.2 m
  between the front and rear points sets the pitch per metre of depower (about 24 deg/m)
  and how far the wing can depower before the steering lines unload;
* KCU actuators: first-order lag, ``tau = 0.25 s``, on the lengthening of each steering line;
* main tether ``EA = 6e6 N`` (10 mm Dyneema at an effective 75 GPa), 10 segments (9 point
  masses and the KCU; the shortest, 20 m at 200 m of line, has its axial mode near
  1000 rad/s, inside the RK4 limit at 1 ms);
* drum friction 10 N m Coulomb, 5 N m s viscous; main motor limit 8000 N m (20 kN at the
  system's 0.4 m drum radius, a placeholder like the radius itself).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from ...data_formats.systems import System
from ...exceptions import ConfigurationError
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
from .kcu import P_ACT_TAU, P_BR_C, P_BR_EA, P_BR_L0, P_KCU_CDA, P_KCU_MASS, P_KCU_SIZE

__all__ = ["TOPOLOGIES", "RigidKiteConfig"]

#: Line topologies of the rigid-body simulator: the EK30's three lines to three ground drums,
#: and Kitepower's one tether to a suspended control unit with a bridle to the wing.
TOPOLOGIES: tuple[str, ...] = ("three-line", "kcu")

#: Kitepower V3 wing and bridle geometry (see the module docstring); lengths scale with
#: ``sqrt(area / _V3_AREA)``, inertias with the mass and the square of that scale.
_V3_AREA = 19.75
_V3_MASS = 14.2
_V3_GEOMETRY: dict[str, object] = {
    "span": 8.3, "chord": 2.5, "inertia": (80.0, 12.0, 90.0, 0.0),
    "bridle_front": (0.9, 0.0, 0.5), "bridle_rear": (-1.3, 3.6, 1.6),
}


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
    topology : {"three-line", "kcu"}
        ``three-line``: the EK30's main and two control lines to three ground drums
        (:mod:`.dynamics`); ``kcu``: one main line to a suspended control unit of the
        system's ``kcu_mass`` and ``kcu_drag_area``, ``kcu_distance`` below the wing, with
        a three-line bridle (:mod:`.kcu`). :meth:`for_system` picks it from the system.
    bridle_front, bridle_rear : tuple of 3 floats
        KCU topology: body-axis attachment points of the front (power) line and of the RIGHT
        rear (steering) line (the left mirrors ``y``). [m]
    kcu_lean : float
        KCU topology: angle by which the KCU sits ahead of the body ``z`` axis, seen from
        the centre of mass, at the unloaded geometry (positive: nose-down trim). [rad]
    bridle_stiffness, bridle_damping : float
        KCU topology: bridle-line ``EA`` [N] and material damping ``c`` [N s] (per line
        ``c / l``).
    actuator_time : float
        KCU topology: time constant of the steering and depower actuators. [s]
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
    topology: str = "three-line"
    bridle_front: tuple[float, float, float] = (0.9, 0.0, 0.5)
    bridle_rear: tuple[float, float, float] = (-1.3, 3.6, 1.6)
    kcu_lean: float = 0.0
    bridle_stiffness: float = 1.0e6
    bridle_damping: float = 5000.0
    actuator_time: float = 0.25

    def __post_init__(self) -> None:
        if self.topology not in TOPOLOGIES:
            raise ConfigurationError(f"unknown rigid topology {self.topology!r}; choose one "
                                     f"of {', '.join(TOPOLOGIES)}")
        if self.topology == "kcu" and not (self.system.kcu_mass > 0
                                            and self.system.kcu_distance > 0):
            raise ConfigurationError(
                f"system {self.system.name!r}: the kcu topology needs kcu_mass > 0 and "
                "kcu_distance > 0 (a suspended control unit)")

    @classmethod
    def for_system(cls, system: System, **overrides: object) -> RigidKiteConfig:
        """The configuration for a system: the KCU topology with V3-like wing and bridle
        geometry when ``system.kcu_mass > 0``, else the EK30-like three-line defaults.

        Parameters
        ----------
        system : System
            Kite system.
        **overrides
            Fields of :class:`RigidKiteConfig` (``topology`` among them), applied last.

        Raises
        ------
        ConfigurationError
            On an unknown field or topology.
        """
        known = {f.name for f in fields(cls)} - {"system"}
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise ConfigurationError(f"unknown rigid option(s) {unknown}; known: "
                                     f"{sorted(known)}")
        topology = overrides.get("topology", "kcu" if system.kcu_mass > 0 else "three-line")
        base: dict[str, object] = {}
        if topology == "kcu":
            s = math.sqrt(system.kite_area / _V3_AREA)
            m = system.kite_mass / _V3_MASS
            g = _V3_GEOMETRY
            base = {
                "topology": "kcu", "segments": 10,
                "span": g["span"] * s, "chord": g["chord"] * s,
                "inertia": tuple(j * m * s * s for j in g["inertia"]),
                "bridle_front": tuple(c * s for c in g["bridle_front"]),
                "bridle_rear": tuple(c * s for c in g["bridle_rear"]),
                "main_stiffness": 6.0e6, "drum_friction": (10.0, 5.0),
                "motor_torque_limit": (8000.0, 600.0),
            }
        base.update(overrides)
        return cls(system=system, **base)

    @property
    def trim_pitch(self) -> float:
        """Angle by which the lines lean behind body ``z`` at equal line lengths. [rad]"""
        dx = self.attach_main[0] - self.attach_control[0]
        dz = self.attach_main[2] - self.attach_control[2]
        return math.atan2(dz, dx)

    def attachments(self) -> np.ndarray:
        """Body-axis attachment points, rows main, left, right (KCU topology: the bridle's
        front, left and right lines). [m]"""
        if self.topology == "kcu":
            cx, cy, cz = self.bridle_rear
            return np.array([self.bridle_front, (cx, -cy, cz), (cx, cy, cz)], dtype=float)
        cx, cy, cz = self.attach_control
        return np.array([self.attach_main, (cx, -cy, cz), (cx, cy, cz)], dtype=float)

    def kcu_point(self) -> np.ndarray:
        """Body-axis position of the KCU at the unloaded bridle geometry. [m]"""
        d = self.system.kcu_distance
        return np.array([d * math.sin(self.kcu_lean), 0.0, d * math.cos(self.kcu_lean)])

    def bridle_lengths(self) -> np.ndarray:
        """Rest lengths of the front, left and right bridle lines (KCU topology). [m]"""
        return np.linalg.norm(self.attachments() - self.kcu_point(), axis=1)

    def parameter_vector(self) -> np.ndarray:
        """The compiled kernel's parameter vector (without controller entries)."""
        s = self.system
        P = np.zeros(P_KCU_SIZE if self.topology == "kcu" else P_SIZE)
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
        if self.topology == "kcu":
            P[P_KCU_MASS] = s.kcu_mass
            P[P_KCU_CDA] = s.kcu_drag_area
            P[P_BR_EA] = self.bridle_stiffness
            P[P_BR_C] = self.bridle_damping
            P[P_BR_L0:P_BR_L0 + 3] = self.bridle_lengths()
            P[P_ACT_TAU] = self.actuator_time
        return P
