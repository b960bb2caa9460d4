"""Pumping-cycle controller: figure-eights on reel-out, windward backtracking on reel-in.

Guidance law
------------
Everything is expressed on the sphere of the kite's position in the *wind frame* (``x``
downwind along a one-minute low-pass of the wind at the kite, ``z`` up): azimuth ``phi``,
elevation ``theta``, and the kite's heading ``psi`` = direction of the body ``x`` axis in the
tangent plane, measured from "up" (increasing elevation) toward increasing ``phi``.

* Reel-out, figure-eight with down-loops (two-attractor guidance, cf. Jehle & Schmehl 2014,
  doi:10.2514/1.62380, and Erhard & Strauch 2013, doi:10.1109/TCST.2012.2221093): on a
  straight leg the heading set point is the great-circle bearing to the target point
  ``(+-phi_0, theta_0 + dtheta)``; when the kite passes ``|phi| > phi_0 - lead`` it turns
  *downward* (or upward, option ``loops``) with a constant steering input until its heading
  points at the opposite target, then flies the next leg. The heading loop is
  ``u = k_psi wrap(psi_set - psi) - k_r
  dpsi/dt`` (the turn-rate law of a ground-steered kite: ``dpsi/dt`` is roughly
  proportional to airspeed times steering).
* Transition to reel-in when ``L >= L_max``: depower ramps to 1 and the kite is steered
  "up" toward the centre, ``psi_set = clip(-k_phi phi, +-70 deg)``.
* Reel-in (backtracking windward): same heading law, the kite parks near the zenith side of
  the wind window while the winch reels in under a speed law that slows down as the kite
  climbs, ``v_set = -v_ri clip((theta_stop - theta) / band, 0, 1)``, and speeds up again if
  the tension falls below ``T_floor`` (which keeps the lines taut).
* Transition to reel-out when ``L <= L_min``: power up, steer toward the nearer target point
  and switch the winch to the reel-out torque law ``T = clip(k v|v|, T_min, T_max)``.

Steering ``u`` in [-1, 1] becomes the control-line length difference
``L_left - L_right = u * line_difference`` (``u > 0`` turns the kite to its right) and
depower ``p`` lengthens both control lines by ``p * depower_offset``; both are rate limited.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["KCU_CONTROLLER", "ControllerConfig", "ControllerOutput", "PumpingController"]


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class ControllerConfig:
    """Pumping-cycle controller settings (SI units, radians).

    Parameters
    ----------
    length_min, length_max : float
        Tether length at which reel-out starts and ends. [m]
    elevation : float
        Elevation of the figure-eight's centre. [rad]
    azimuth_half_width : float
        Azimuth of the figure-eight's target points. [rad]
    leg_drop : float
        Target points lie this far below ``elevation``. [rad]
    turn_lead : float
        Start the turn this far before the target azimuth. [rad]
    heading_gain : float
        Steering per radian of heading error. [1/rad]
    heading_rate_gain : float
        Steering per rad/s of heading rate (damping). [s/rad]
    turn_input : float
        Steering input during the turns. [-]
    transition_steering : float
        Steering limit while powering up for reel-out. [-]
    depowered_steering : float
        Steering limit at full depower; the limit falls linearly from 1 at depower 0 (a KCU
        that lengthens both steering lines to depower must not slacken one of them by
        steering hard as well). [-]
    loops : {"down", "up"}
        Direction of the turns at the sides of the figure-eight: ``"down"`` (the kite
        climbs on the legs and turns toward the ground, gaining speed from gravity; the
        default, it turns reliably at 5 m/s) or ``"up"``.
    centre_gain : float
        Reel-in heading set point per radian of azimuth. [-]
    minimum_elevation : float
        Below this the controller steers up whatever the phase. [rad]
    line_difference : float
        Control-line length difference at full steering. [m]
    depower_offset : float
        Control-line lengthening at full depower. [m]
    steering_rate, depower_rate : float
        Rate limits of the steering and depower inputs. [1/s]
    reel_out_gain : float
        ``k`` of the reel-out law ``T = k v |v|``. [N s^2/m^2]
    reel_out_force : tuple of 2 floats
        ``(T_min, T_max)`` of the reel-out law. [N]
    reel_in_speed : float
        Maximum reel-in speed. [m/s]
    reel_in_stop_elevation, reel_in_band : float
        Reel-in slows linearly to zero over ``band`` below ``stop_elevation``. [rad]
    tension_floor : float
        Below this ground tension the reel-in speeds up to restore tension. [N]
    reel_in_force : tuple of 2 floats
        Reel-in runs at full speed below the first and stops above the second ground
        tension. [N]
    reference_wind : float
        The reel-in tensions scale with the square of the filtered wind speed above this. [m/s]
    winch_acceleration : float
        Rate limit of the reel-in speed set point. [m/s^2]
    wind_filter_time : float
        Time constant of the wind-direction low-pass used for the wind frame. [s]
    """

    length_min: float = 200.0
    length_max: float = 320.0
    elevation: float = math.radians(30.0)
    azimuth_half_width: float = math.radians(16.0)
    leg_drop: float = math.radians(6.0)
    turn_lead: float = math.radians(2.0)
    heading_gain: float = 1.0
    heading_rate_gain: float = 0.25
    turn_input: float = 0.8
    transition_steering: float = 0.6
    depowered_steering: float = 1.0
    loops: str = "down"
    centre_gain: float = 2.0
    minimum_elevation: float = math.radians(18.0)
    line_difference: float = 1.0
    depower_offset: float = 0.4
    steering_rate: float = 1.5
    depower_rate: float = 0.3
    reel_out_gain: float = 400.0
    reel_out_force: tuple[float, float] = (150.0, 8000.0)
    reel_in_speed: float = 5.0
    reel_in_stop_elevation: float = math.radians(82.0)
    reel_in_band: float = math.radians(30.0)
    tension_floor: float = 400.0
    reel_in_force: tuple[float, float] = (500.0, 1200.0)
    reference_wind: float = 7.0
    winch_acceleration: float = 2.0
    wind_filter_time: float = 60.0

    @classmethod
    def for_topology(cls, topology: str = "three-line", **overrides: object) -> ControllerConfig:
        """Defaults for a rigid-body topology (:data:`KCU_CONTROLLER` for ``"kcu"``), then
        ``overrides`` (a scenario's ``controller`` mapping).

        Raises
        ------
        TypeError
            On an unknown field.
        """
        base = dict(KCU_CONTROLLER) if topology == "kcu" else {}
        base.update(overrides)
        return cls(**base)


#: Controller defaults for the Kitepower topology (a 20 m^2, 36 kg wing-and-KCU on one line):
#: a longer stroke (200-330 m), a higher pattern (centre 40 deg, targets 5 deg below it) flown
#: with up-loops (a heavy kite at low wind climbs too slowly on the legs of down-loops), a
#: stiffer reel-out law for its larger pull, and the KCU's steering-line travel
#: (``line_difference``: 1.5 m rolls the wing about 11 deg against the bridle;
#: ``depower_offset``: lengthening both steering lines by 0.8 m pitches it about 19 deg
#: nose-down, from 14-15 deg angle of attack to 7). Depowered, the steering lines carry only
#: about 13 % of the load each, so the steering is limited to 0.4 at full depower
#: (``depowered_steering``) lest one of them go slack.
KCU_CONTROLLER: dict[str, object] = {
    "length_min": 200.0,
    "length_max": 330.0,
    "elevation": math.radians(40.0),
    "leg_drop": math.radians(5.0),
    "loops": "up",
    "line_difference": 1.5,
    "depower_offset": 0.8,
    "depowered_steering": 0.4,
    "reel_out_gain": 500.0,
    "reel_out_force": (300.0, 10000.0),
    "reel_in_speed": 6.0,
    "tension_floor": 500.0,
    "reel_in_force": (700.0, 2000.0),
}


@dataclass
class ControllerOutput:
    """What the controller commands for the next interval.

    Attributes
    ----------
    steering : float
        -1 .. 1 (positive: turn right). [-]
    depower : float
        0 .. 1. [-]
    winch_mode : int
        0 reel-out torque law, 1 speed law.
    speed_set : float
        Speed-law set point (mode 1). [m/s]
    phase : str
        ``"reel-out"``, ``"transition"`` or ``"reel-in"``.
    """

    steering: float = 0.0
    depower: float = 0.0
    winch_mode: int = 0
    speed_set: float = 0.0
    phase: str = "reel-out"


class PumpingController:
    """State machine of the pumping cycle (see the module docstring for the law).

    Parameters
    ----------
    config : ControllerConfig
    wind_xy : array, shape (2,)
        Initial horizontal wind at the kite (starts the wind-direction filter). [m/s]
    """

    def __init__(self, config: ControllerConfig, wind_xy: np.ndarray) -> None:
        self.config = config
        self.wind_f = np.asarray(wind_xy, dtype=float)[:2].copy()
        self.mode = "leg+"        # leg+, turn+, leg-, turn-, to-ri, ri, to-ro
        self.out = ControllerOutput()
        self.psi_prev: float | None = None
        self.psi_rate = 0.0
        self.phase_time = 0.0
        self.cycle = 0

    # --------------------------------------------------------------------- geometry
    def sphere(self, position: np.ndarray, heading: np.ndarray) -> tuple[float, float, float]:
        """Azimuth, elevation (wind frame) and heading ``psi`` of the kite. [rad]"""
        e = self.wind_f / max(float(np.hypot(*self.wind_f)), 1e-6)
        xw = position[0] * e[0] + position[1] * e[1]
        yw = -position[0] * e[1] + position[1] * e[0]
        zw = position[2]
        r = math.sqrt(xw * xw + yw * yw + zw * zw)
        phi = math.atan2(yw, xw)
        theta = math.asin(max(-1.0, min(1.0, zw / r)))
        hx = heading[0] * e[0] + heading[1] * e[1]
        hy = -heading[0] * e[1] + heading[1] * e[0]
        hz = heading[2]
        st, ct = math.sin(theta), math.cos(theta)
        sp, cp = math.sin(phi), math.cos(phi)
        up = -st * cp * hx - st * sp * hy + ct * hz
        side = -sp * hx + cp * hy
        return phi, theta, math.atan2(side, up)

    @staticmethod
    def bearing(phi: float, theta: float, phi_t: float, theta_t: float) -> float:
        """Heading from ``(phi, theta)`` toward a target point (local flat approximation)."""
        return math.atan2((phi_t - phi) * math.cos(theta), theta_t - theta)

    # --------------------------------------------------------------------- update
    def update(self, dt: float, *, position: np.ndarray, heading: np.ndarray,
               wind: np.ndarray, length: float, reel_speed: float,
               tension: float) -> ControllerOutput:
        """Advance the controller by ``dt`` and return its commands.

        Parameters
        ----------
        dt : float
            Controller interval. [s]
        position : array (3,)
            Kite position, ground frame. [m]
        heading : array (3,)
            Body ``x`` axis in the ground frame. [-]
        wind : array (2,) or (3,)
            Wind at the kite (what an on-board or ground estimate would give). [m/s]
        length : float
            Main-line length. [m]
        reel_speed : float
            Main-line reel-out speed. [m/s]
        tension : float
            Ground tension (sum of lines). [N]
        """
        c = self.config
        a = min(1.0, dt / c.wind_filter_time)
        self.wind_f += a * (np.asarray(wind[:2], dtype=float) - self.wind_f)
        phi, theta, psi = self.sphere(position, heading)
        if self.psi_prev is not None:
            rate = _wrap(psi - self.psi_prev) / dt
            self.psi_rate += min(1.0, dt / 0.1) * (rate - self.psi_rate)
        self.psi_prev = psi
        self.phase_time += dt
        out = self.out
        loop = 1.0 if c.loops == "up" else -1.0
        theta_t = c.elevation - loop * c.leg_drop
        u_cmd = 0.0
        p_cmd = out.depower
        mode = self.mode

        def heading_law(psi_set: float) -> float:
            return c.heading_gain * _wrap(psi_set - psi) - c.heading_rate_gain * self.psi_rate

        if mode in ("leg+", "turn+", "leg-", "turn-"):
            if length >= c.length_max and mode in ("leg+", "leg-"):
                mode = "to-ri"
                self.phase_time = 0.0
        if mode == "leg+":
            u_cmd = heading_law(self.bearing(phi, theta, c.azimuth_half_width, theta_t))
            if phi > c.azimuth_half_width - c.turn_lead:
                mode = "turn+"
        elif mode == "leg-":
            u_cmd = heading_law(self.bearing(phi, theta, -c.azimuth_half_width, theta_t))
            if phi < -c.azimuth_half_width + c.turn_lead:
                mode = "turn-"
        elif mode == "turn+":
            # at +phi the up-loop turns psi downward through 0 (left turn)
            u_cmd = -loop * c.turn_input
            target = self.bearing(phi, theta, -c.azimuth_half_width, theta_t)
            if abs(_wrap(target - psi)) < math.radians(25.0):
                mode = "leg-"
        elif mode == "turn-":
            u_cmd = loop * c.turn_input
            target = self.bearing(phi, theta, c.azimuth_half_width, theta_t)
            if abs(_wrap(target - psi)) < math.radians(25.0):
                mode = "leg+"
        if mode in ("to-ri", "ri"):
            p_cmd = 1.0
            psi_set = max(-math.radians(70.0), min(math.radians(70.0), -c.centre_gain * phi))
            u_cmd = heading_law(psi_set)
            if mode == "to-ri" and (theta > c.elevation + math.radians(15.0)
                                    or self.phase_time > 15.0):
                mode = "ri"
            if length <= c.length_min:
                mode = "to-ro"
                self.phase_time = 0.0
        if mode == "to-ro":
            p_cmd = 0.0
            side = 1.0 if phi >= 0.0 else -1.0
            u_cmd = heading_law(self.bearing(phi, theta, side * c.azimuth_half_width, theta_t))
            if theta < c.elevation + math.radians(6.0) or self.phase_time > 20.0:
                mode = "leg+" if side > 0 else "leg-"
                self.cycle += 1
        if mode == "to-ro":
            # powering up at low airspeed: a full line difference would slacken one line
            u_cmd = max(-c.transition_steering, min(c.transition_steering, u_cmd))
        if theta < c.minimum_elevation and mode not in ("to-ri", "ri"):
            u_cmd = heading_law(0.0)
        self.mode = mode
        # actuator rate limits
        u_max = 1.0 - (1.0 - c.depowered_steering) * out.depower
        u_cmd = max(-u_max, min(u_max, u_cmd))
        du = c.steering_rate * dt
        out.steering += max(-du, min(du, u_cmd - out.steering))
        dp = c.depower_rate * dt
        out.depower += max(-dp, min(dp, p_cmd - out.depower))
        # winch
        scale = max(1.0, float(self.wind_f @ self.wind_f) / c.reference_wind**2)
        if mode == "ri" or (mode == "to-ri" and out.depower > 0.9):
            if out.winch_mode != 1:
                out.speed_set = reel_speed
            out.winch_mode = 1
            climb = (c.reel_in_stop_elevation - theta) / c.reel_in_band
            slack = 1.0 - tension / (c.tension_floor * scale)
            lo, hi = c.reel_in_force[0] * scale, c.reel_in_force[1] * scale
            pull = (hi - tension) / (hi - lo)
            v_set = -c.reel_in_speed * max(0.0, min(1.0, max(min(climb, pull), slack)))
            dv = c.winch_acceleration * dt
            out.speed_set += max(-dv, min(dv, v_set - out.speed_set))
            out.phase = "transition" if mode == "to-ri" else "reel-in"
        elif mode == "to-ri":
            out.winch_mode = 0
            out.speed_set = 0.0
            out.phase = "transition"
        else:
            out.winch_mode = 0
            out.speed_set = 0.0
            out.phase = "transition" if mode == "to-ro" else "reel-out"
        return out
