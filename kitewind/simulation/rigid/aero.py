"""Aerodynamic tables of an EK30-like leading-edge-inflatable (LEI) soft kite.

Body axes: ``x`` forward (toward the leading edge), ``y`` right, ``z`` down. Angle of attack
``alpha = atan2(w, u)`` and sideslip ``beta = asin(v / |v|)`` of the kite's velocity relative
to the air ``(u, v, w)`` in body axes. Six coefficients are tabulated on a regular
``(alpha, beta)`` grid and interpolated bilinearly:

``C_L`` (lift, perpendicular to the airflow and to body ``y``), ``C_D`` (drag, along the
airflow), ``C_Y`` (side force, along body ``y``), ``C_l``, ``C_m``, ``C_n`` (roll, pitch and
yaw moment about the centre of mass; reference lengths span, chord, span).

Each coefficient is the table value plus terms linear and quadratic in the two control
inputs, steering ``u`` in [-1, 1] and depower ``p`` in [0, 1]:
``C = C_tab(alpha, beta) + C_u u + C_uu u^2 + C_p p + C_pp p^2``; rate damping is linear in
the body rates (``C_l_p``, ``C_m_q``, ``C_n_r`` with the usual ``p b / 2V`` scaling).

Where the numbers come from
---------------------------
* Lift and drag against angle of attack: the LEI kite polar of Fechner et al. (2015),
  Table/"KPS3" look-up (``C_L`` 0.2 at 0 deg rising to 1.0 at 20 deg, ``C_D`` 0.1 at 0 deg,
  0.2 at +-20 deg, 1.0 at 90 deg), rounded; this is in line with the wind-tunnel polar of
  the TU Delft V3 LEI kite (Poland et al. 2025: ``C_L`` about 0.5-1.0, ``C_D`` 0.1-0.2 over
  the operating range -1..10 deg of geometric incidence) and with glide ratios of 4-5
  quoted for reel-out of LEI kites (Schmehl et al. 2013). No precision beyond the first
  decimal is claimed.
* Sideslip dependence (``cos^2 beta`` on lift, ``0.3 sin^2 beta`` extra drag, side force
  ``-0.5 sin beta``, weathercock yaw ``C_n = 0.15 sin beta``, small stable roll
  ``-0.05 sin beta``) and the rate-damping derivatives are textbook low-aspect-ratio wing
  values (order of magnitude), chosen so the kite is statically stable in yaw; they are
  assumptions, not measurements.
* Control terms: steering deforms (twists) the wing, adding a small yawing moment into the
  turn and drag quadratic in the input; depowering de-cambers the wing (less lift, more
  relative drag). The kite's attitude itself is set by the three lines (see
  :mod:`.dynamics`), so these are second-order effects.

The paper's own tables (EnerKite, derived from CFD and adjusted to flight data) are not
public.

References
----------
Fechner, U., van der Vlugt, R., Schreuder, E., Schmehl, R. (2015). Dynamic model of a
pumping kite power system. Renewable Energy 83, 705-716.
https://doi.org/10.1016/j.renene.2015.04.028

Poland, J. A. W., van Spronsen, J. M., Gaunaa, M., Schmehl, R. (2025). Wind tunnel load
measurements of a leading-edge inflatable kite rigid scale model. Wind Energy Science
Discussions. https://doi.org/10.5194/wes-2025-77

Schmehl, R., Noom, M., van der Vlugt, R. (2013). Traction power generation with tethered
wings. In: Airborne Wind Energy, Springer, 23-45.
https://doi.org/10.1007/978-3-642-39965-7_2
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

__all__ = ["AeroTable", "COEFFICIENTS", "default_aero_table", "lookup"]

#: Order of the coefficients in the table's first axis.
COEFFICIENTS: tuple[str, ...] = ("C_L", "C_D", "C_Y", "C_l", "C_m", "C_n")

# LEI polar after Fechner et al. (2015), degrees -> value (rounded).
_ALPHA_CL_DEG = np.array([-180.0, -160.0, -90.0, -20.0, -10.0, -5.0, 0.0, 20.0, 40.0, 90.0,
                          160.0, 180.0])
_CL = np.array([0.0, 0.5, 0.0, 0.08, 0.125, 0.15, 0.2, 1.0, 1.0, 0.0, -0.5, 0.0])
_ALPHA_CD_DEG = np.array([-180.0, -170.0, -140.0, -90.0, -20.0, 0.0, 20.0, 90.0, 140.0, 170.0,
                          180.0])
_CD = np.array([0.5, 0.5, 0.5, 1.0, 0.2, 0.1, 0.2, 1.0, 0.5, 0.5, 0.5])


@dataclass(frozen=True)
class AeroTable:
    """Tabulated body-axis aerodynamics of a kite.

    Parameters
    ----------
    alpha : ndarray, shape (na,)
        Regular angle-of-attack grid. [rad]
    beta : ndarray, shape (nb,)
        Regular sideslip grid, symmetric about zero. [rad]
    table : ndarray, shape (6, na, nb)
        ``C_L, C_D, C_Y, C_l, C_m, C_n`` on the grid. [-]
    control : ndarray, shape (6, 4)
        Per coefficient ``(C_u, C_uu, C_p, C_pp)``: linear and quadratic terms in steering
        ``u`` and depower ``p``. [-]
    damping : ndarray, shape (3,)
        ``(C_l_p, C_m_q, C_n_r)`` per unit of ``p b/2V``, ``q c/2V``, ``r b/2V``. [-]
    source : str
        Where the numbers come from.
    """

    alpha: np.ndarray
    beta: np.ndarray
    table: np.ndarray
    control: np.ndarray
    damping: np.ndarray
    source: str = ""

    def coefficients(self, alpha: float, beta: float, *, steering: float = 0.0,
                     depower: float = 0.0) -> np.ndarray:
        """All six coefficients at one point (Python convenience for tests and plots).

        Parameters
        ----------
        alpha, beta : float
            Angle of attack and sideslip. [rad]
        steering : float
            Steering input, -1 .. 1. [-]
        depower : float
            Depower input, 0 .. 1. [-]

        Returns
        -------
        ndarray, shape (6,)
            ``C_L, C_D, C_Y, C_l, C_m, C_n``. [-]
        """
        out = np.empty(6)
        lookup(self.alpha[0], self.alpha[1] - self.alpha[0], self.beta[0],
               self.beta[1] - self.beta[0], self.table, self.control, alpha, beta,
               steering, depower, out)
        return out


def default_aero_table() -> AeroTable:
    """The shipped EK30-like LEI table (see the module docstring for the sources)."""
    alpha = np.radians(np.arange(-30.0, 60.0 + 1e-9, 2.5))
    beta = np.radians(np.arange(-40.0, 40.0 + 1e-9, 5.0))
    a_deg = np.degrees(alpha)
    cl = np.interp(a_deg, _ALPHA_CL_DEG, _CL)
    cd = np.interp(a_deg, _ALPHA_CD_DEG, _CD)
    A, B = np.meshgrid(alpha, beta, indexing="ij")
    sb = np.sin(B)
    table = np.empty((6, alpha.size, beta.size))
    table[0] = cl[:, None] * np.cos(B) ** 2
    table[1] = cd[:, None] + 0.3 * sb**2
    table[2] = -0.5 * sb
    table[3] = -0.05 * sb
    table[4] = -0.1 * (A - math.radians(10.0)) * np.cos(B)
    table[5] = 0.15 * sb
    control = np.zeros((6, 4))
    control[0] = (0.0, -0.03, -0.10, 0.0)   # C_L: loses lift when steered / depowered
    control[1] = (0.0, 0.02, 0.03, 0.0)     # C_D: more drag when steered / depowered
    control[5] = (0.02, 0.0, 0.0, 0.0)      # C_n: wing twist yaws into the turn
    damping = np.array([-0.4, -3.0, -0.2])
    return AeroTable(alpha=alpha, beta=beta, table=table, control=control, damping=damping,
                     source="LEI polar after Fechner et al. 2015 (doi:10.1016/j.renene.2015."
                            "04.028); sideslip, control and damping terms assumed")


@numba.njit(cache=True, inline="always")
def _interp2(tab, c, a0, da, na, b0, db, nb, alpha, beta):
    fa = (alpha - a0) / da
    if fa < 0.0:
        fa = 0.0
    if fa > na - 1.000001:
        fa = na - 1.000001
    fb = (beta - b0) / db
    if fb < 0.0:
        fb = 0.0
    if fb > nb - 1.000001:
        fb = nb - 1.000001
    i = int(fa)
    j = int(fb)
    ta = fa - i
    tb = fb - j
    v00 = tab[c, i, j]
    v10 = tab[c, i + 1, j]
    v01 = tab[c, i, j + 1]
    v11 = tab[c, i + 1, j + 1]
    return (v00 * (1 - ta) + v10 * ta) * (1 - tb) + (v01 * (1 - ta) + v11 * ta) * tb


@numba.njit(cache=True)
def lookup(a0, da, b0, db, tab, ctrl, alpha, beta, u, p, out):
    """Coefficients at ``(alpha, beta)`` with controls ``u``, ``p`` into ``out`` (6,) (compiled)."""
    na = tab.shape[1]
    nb = tab.shape[2]
    for c in range(6):
        out[c] = (_interp2(tab, c, a0, da, na, b0, db, nb, alpha, beta)
                  + ctrl[c, 0] * u + ctrl[c, 1] * u * u + ctrl[c, 2] * p + ctrl[c, 3] * p * p)
