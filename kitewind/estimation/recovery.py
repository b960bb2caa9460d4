"""A filter that has lost the kite, found and restarted.

A square-root UKF can lose the kite: near a stall at low tension (a 7 m/s Kitepower-
topology log at 10 Hz, docs/validation.md) the sigma points' accelerations part, the
state runs to its box and its covariance to 1e6 m, and the filter never comes back. No
numerical check fires (every number stays finite), and without a restart the rest of the
flight is lost: the converged flags then hide it from the report, but nothing is left to
report.

:func:`first_lost` finds the first step of such a run from its standard deviations;
:func:`restart_state` builds the state to start again from: the kinematics fitted afresh
to the measurements after the loss, the wind, coefficients and the other slow states
taken from the filter some seconds before it.
"""

from __future__ import annotations

import numpy as np

from ..data_formats.systems import System
from ..model import spec
from .problem import FilterProblem, _replace
from .startup import initial_state, start_rows

#: A position standard deviation above this means the filter has lost the kite: the
#: angles and the line length fix the kite to metres (a healthy run's largest is a few
#: metres at the start-up). [m]
LOST_POSITION_STD = 100.0
#: A velocity standard deviation above this too. [m/s]
LOST_VELOCITY_STD = 50.0
#: The rows this long before the loss are dropped as well (the filter was already on its
#: way out) and the slow states are taken from there. [s]
LOST_BEFORE_S = 10.0
#: The filter starts again this long after the loss (past the flight condition that
#: lost it). [s]
RESTART_AFTER_S = 10.0
#: A restarted run's burn-in without the innovation gate (the slow states come from
#: before the loss, so only the kinematics, fixed by the angles within seconds, are new;
#: the flight's first burn-in is longer, ``burn_in_seconds``, for the wind). [s]
RESTART_BURN_IN_S = 30.0
#: At most this many restarts in one run (then the rest is left lost). [-]
MAX_RESTARTS = 10


def first_lost(std: np.ndarray) -> int | None:
    """The first row whose position or velocity standard deviation says the filter lost
    the kite (or is not finite), else None.

    Parameters
    ----------
    std : ndarray, shape (N, n)
        Standard deviations of a run (or a block of its rows), in the spec's layout
        (position and velocity first).
    """
    if std.shape[0] == 0:
        return None
    pos = std[:, spec.I_POSITION]
    vel = std[:, spec.I_VELOCITY]
    bad = ~((pos <= LOST_POSITION_STD).all(axis=1) & (vel <= LOST_VELOCITY_STD).all(axis=1))
    hits = np.flatnonzero(bad)  # NaN fails both comparisons: counted as lost
    return int(hits[0]) if hits.size else None


def part(problem: FilterProblem, start: int, stop: int | None = None) -> FilterProblem:
    """Steps ``start <= k < stop`` of the problem (views of its inputs and measurements)."""
    return _replace(problem, u=problem.u[start:stop], z=problem.z[start:stop])


def restart_state(problem: FilterProblem, slow: np.ndarray, *, system: System,
                  fallback: np.ndarray) -> np.ndarray:
    """Initial state of a restarted run over ``problem`` (the part after the loss).

    The kinematics come from the measurements of its first second (as at the start of a
    flight, :func:`~kitewind.estimation.startup.initial_state`), and so do the states that
    follow them within seconds (the line's turn, the wing's radial speed about the drum's:
    their priors); every other state (wind, coefficients, the slow optional states) from
    ``slow``, the filter's state before the loss, where it is finite, else from
    ``fallback`` (the state the lost run started from).
    """
    layout = problem.layout
    slow = np.where(np.isfinite(slow), slow, np.asarray(fallback, dtype=np.float64))
    q = initial_state(problem.full_z(start_rows(problem)), problem.u,
                      wind=np.asarray(slow[spec.I_WIND], dtype=np.float64), system=system,
                      dt=problem.dt, layout=layout, p=problem.p)
    fast = np.zeros(layout.n, dtype=bool)
    for span in (spec.I_POSITION, spec.I_VELOCITY, spec.I_ACCELERATION):
        fast[span] = True
    for name in ("elevation_turn", "azimuth_turn", "radial_speed_offset"):
        i = layout.index(name)
        if i >= 0:
            fast[i] = True
    take = ~fast & np.isfinite(slow)
    q[take] = slow[take]
    return q
