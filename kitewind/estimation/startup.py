"""Start-up: the initial state of the filter, with no hand-set wind.

Direction: the kite flies downwind of the ground station, so the wind blows along the mean
horizontal direction of the kite over the start-up window. Speed: the ground anemometer
(with a 1/7 power-law extrapolation to the kite height) when present, else a coarse search:
the forward filter runs the first minute from each candidate speed (3 to 15 m/s) and the
start is the median of where the healthy runs end.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from .. import model as kite_model
from ..data_formats.systems import System
from ..data_formats.timeline import Timeline
from ..exceptions import EstimationError, KitewindWarning
from ..model import spec
from .problem import FilterProblem
from .results import wind_direction_from
from .srukf import run_filter

__all__ = ["STARTUP_STREAMS", "initial_state", "initialise"]

#: The timeline streams :func:`initialise` reads besides the filter problem.
STARTUP_STREAMS: tuple[str, ...] = ("ground_wind_speed",)

_JE = spec.Z_ELEVATION
_JA = spec.Z_AZIMUTH
_JL = spec.Z_LENGTH
_JV = [spec.channel_index(f"gps_velocity_{a}") for a in "xyz"]


def _first_position(z: np.ndarray, u: np.ndarray, k: int) -> np.ndarray:
    length = z[k, _JL] if np.isfinite(z[k, _JL]) else u[k, kite_model.U_LENGTH]
    el, az = z[k, _JE], z[k, _JA]
    return length * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az),
                              math.sin(el)])


def start_rows(problem: FilterProblem, fit_seconds: float = 1.0) -> int:
    """How many of the problem's first steps :func:`initial_state` reads (up to the end of
    its fit window after the first angle sample), so that it can be given
    ``problem.full_z(start_rows(problem))`` instead of the whole log in the spec's layout."""
    valid = np.flatnonzero(np.isfinite(problem.channel(_JE))
                           & np.isfinite(problem.channel(_JA)))
    if valid.size < 5:  # initial_state then refuses, whatever it is given
        return problem.n_steps
    # the fit window after the first sample, and at least the first 5 samples
    rows = max(int(valid[0]) + max(int(round(fit_seconds / problem.dt)), 40), int(valid[4]))
    return min(rows + 1, problem.n_steps)


def initial_state(z: np.ndarray, u: np.ndarray, *, wind: np.ndarray, system: System,
                  dt: float, layout: spec.Layout, fit_seconds: float = 1.0,
                  optional: dict[str, float] | None = None,
                  p: np.ndarray | None = None) -> np.ndarray:
    """Initial state from the first second of angle samples and a wind vector.

    Position, velocity and acceleration come from a least-squares quadratic in time through
    the positions (length and angles) of the first ``fit_seconds`` (at least 5 samples):
    differencing two noisy angle samples would give velocity errors of tens of m/s at
    100 Hz. The GPS velocity wins when present. Optional states start at ``optional[name]``
    (default: the midpoint prior of each, see :data:`OPTIONAL_PRIOR`). With the model's
    parameters ``p`` the position is then turned so that the model's angles (a sagging line
    at low tension leaves the ground several degrees below the kite) match the measured
    ones (:func:`_undo_line_sag`).

    Raises
    ------
    EstimationError
        If fewer than 5 angle samples exist.
    """
    valid = np.flatnonzero(np.isfinite(z[:, _JE]) & np.isfinite(z[:, _JA]))
    if valid.size < 5:
        raise EstimationError("too few tether angle samples to initialise")
    k0 = valid[0]
    # at least 40 samples: at 20 Hz one second of 0.5 deg angles on 250 m leaves the
    # quadratic fit's velocity tens of m/s off
    window = valid[valid <= k0 + max(int(round(fit_seconds / dt)), 40)]
    if window.size < 5:
        window = valid[:5]
    t = (window - k0) * dt
    pos = np.array([_first_position(z, u, k) for k in window])
    design = np.stack([np.ones_like(t), t, 0.5 * t**2], axis=1)
    coef, *_ = np.linalg.lstsq(design, pos, rcond=None)
    q = np.zeros(layout.n)
    q[spec.I_POSITION] = coef[0]
    q[spec.I_VELOCITY] = coef[1]
    q[spec.I_ACCELERATION] = coef[2]
    if np.all(np.isfinite(z[k0, _JV])):
        q[spec.I_VELOCITY] = z[k0, _JV]
    q[spec.I_WIND] = wind
    q[spec.I_CL] = system.lift_coefficient
    q[spec.I_CD] = system.drag_coefficient
    q[spec.I_CU] = system.roll_gain
    values = {**OPTIONAL_PRIOR, **(optional or {})}
    for name in layout.optional:
        q[layout.index(name)] = values[name]
    if p is not None:
        u0 = np.asarray(u[k0:k0 + 1], dtype=np.float64)  # a long log's inputs are float32
        q = _undo_line_sag(q, z[k0], u0[0], p)
        i = layout.index("elevation_turn")
        if i >= 0:  # start the turn states at the quasi-static line's
            turn = kite_model.line_turn(q[None, :].copy(), u0, _line_params(p))
            if np.all(np.isfinite(turn[0, :2])):
                q[i], q[i + 1] = turn[0, 0], turn[0, 1]
    if valid[0] > 0:
        warnings.warn(f"first {valid[0]} steps have no tether angles", KitewindWarning,
                      stacklevel=2)
    return q


def _undo_line_sag(q: np.ndarray, zk: np.ndarray, uk: np.ndarray, p: np.ndarray,
                   iterations: int = 4) -> np.ndarray:
    """Turn the kite's position (and velocity) until the model's ground angles match ``zk``.

    The first position comes from the measured angles as if they were the chord to the
    kite; with the line model they are the line's tangent at the ground instead, which at a
    reel-in tension sags 5-7 deg below the kite on a 250 m line (rigid-body simulator). A
    few fixed-point steps ``angle += measured - predicted`` put the start within a fraction
    of a degree, where the filter takes over.
    """
    if not (np.isfinite(zk[_JE]) and np.isfinite(zk[_JA])):
        return q
    q = q.copy()
    x = q[spec.I_POSITION]
    r = float(np.linalg.norm(x))
    el = math.asin(x[2] / r)
    az = math.atan2(x[1], x[0])
    pl = _line_params(p) if p[kite_model.P_ANGLE_MODEL] > 2.5 else p
    for _ in range(iterations):
        pred = kite_model.hx(q, uk, pl)
        # the line's angles: the chord plus the model's turn (frozen or not)
        sag = pred[[spec.Z_ELEVATION_SAG, spec.Z_AZIMUTH_SAG]]
        if not np.all(np.isfinite(sag)):
            break
        d_el = zk[_JE] - (el + sag[0])
        d_az = math.atan2(math.sin(zk[_JA] - az - sag[1]), math.cos(zk[_JA] - az - sag[1]))
        if abs(d_el) < 1e-5 and abs(d_az) < 1e-5:
            break
        el_new, az_new = el + d_el, az + d_az
        new = r * np.array([math.cos(el_new) * math.cos(az_new),
                            math.cos(el_new) * math.sin(az_new), math.sin(el_new)])
        # turn the velocity with the position (same rotation, small angles)
        q[spec.I_VELOCITY] = _rotate_like(q[spec.I_VELOCITY], x, new)
        q[spec.I_POSITION] = new
        x, el, az = new, el_new, az_new
    return q


def _line_params(p: np.ndarray) -> np.ndarray:
    """The same parameters with the per-sigma-point line model (for its turn outputs)."""
    q = p.copy()
    q[kite_model.P_ANGLE_MODEL] = 1.0
    return q


def _rotate_like(v: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Apply to ``v`` the rotation that takes direction ``a`` to direction ``b``."""
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    axis = np.cross(a, b)
    s = float(np.linalg.norm(axis))
    c = float(np.dot(a, b))
    if s < 1e-12:
        return v
    k = axis / s
    return v * c + np.cross(k, v) * s + k * np.dot(k, v) * (1.0 - c)


#: Prior means of the optional states (from the spec).
OPTIONAL_PRIOR: dict[str, float] = {s.name: s.prior for s in spec.STATES if s.optional}


def initialise(problem: FilterProblem, timeline: Timeline, seg: slice, *, system: System,
               x_axis_azimuth: float, anemometer_height: float | None, init_seconds: float,
               S0: np.ndarray, alpha: float, beta: float,
               kappa: float) -> tuple[np.ndarray, dict[str, Any]]:
    """Initial state with no hand-set wind (see the module docstring).

    Returns
    -------
    x0 : ndarray
        Initial state.
    info : dict
        How the wind was found (method, speed, direction; search candidates and scores).

    Raises
    ------
    EstimationError
        If the start-up window holds too few angle samples, or no candidate run is healthy.
    """
    u, dt, layout = problem.u, problem.dt, problem.layout
    n_init = min(int(init_seconds / dt), problem.n_steps)
    az = problem.channel(_JA)[:n_init]
    el = problem.channel(_JE)[:n_init]
    z = problem.full_z(start_rows(problem))  # what initial_state reads, in the spec's layout
    ok = np.isfinite(az) & np.isfinite(el)
    if ok.sum() < 2:
        raise EstimationError("too few tether angle samples in the start-up window")
    # mean downwind direction in the ground frame (horizontal unit vectors averaged)
    cx = np.mean(np.cos(el[ok]) * np.cos(az[ok]))
    cy = np.mean(np.cos(el[ok]) * np.sin(az[ok]))
    gamma = math.atan2(cy, cx)
    direction = np.array([math.cos(gamma), math.sin(gamma)])
    info: dict[str, Any] = {"direction_deg": float(math.degrees(wind_direction_from(
        direction[0], direction[1], x_axis_azimuth))),
        "direction_method": "mean downwind azimuth of the kite"}

    height = float(np.nanmedian(np.sin(el[ok])) * np.nanmedian(
        u[:n_init, kite_model.U_LENGTH]))
    n_search = min(n_init, int(60.0 / dt))
    head = problem.head(n_search)
    kwargs = head.filter_kwargs(alpha=alpha, beta=beta, kappa=kappa)
    anemometer = STARTUP_STREAMS[0]
    if timeline.available(anemometer) and anemometer_height:
        ground = np.nanmean(timeline.values[anemometer][seg][:n_init])
        if np.isfinite(ground) and ground > 0.5:
            speed = float(ground * (max(height, 10.0) / anemometer_height) ** (1 / 7))
            info.update({"method": "ground anemometer, power law alpha = 1/7",
                         "speed": speed})
            direction = _check_direction(direction, speed, head, kwargs, S0, system, dt,
                                         layout, problem.p, x_axis_azimuth, info)
            return initial_state(z, u, wind=speed * direction, system=system, dt=dt,
                                 layout=layout, p=problem.p), info

    candidates = np.arange(3.0, 16.1, 1.5)
    scores, ends = [], []
    for speed in candidates:
        x0 = initial_state(head.full_z(), head.u, wind=speed * direction, system=system, dt=dt,
                           layout=layout, p=problem.p)
        res = run_filter(x0=x0, S0=S0, gate_probability=None, **kwargs)
        tail = slice(n_search // 3, None)
        used = int(np.sum(res.dof[tail]))
        broken = res.skipped_updates + res.nonfinite_predictions + res.skipped_predictions
        # NIS per measurement component; a run that skipped updates or used few
        # measurements would otherwise win by adding nothing
        score = float(np.nansum(res.nis[tail])) / used if used else np.inf
        if (broken or used < 0.9 * int(np.sum(np.isfinite(head.z[tail])))
                or _implausible_end(res)):
            score = np.inf
        scores.append(score if np.isfinite(score) else np.inf)
        ends.append(float(np.hypot(*res.x_final[spec.I_WIND])))
    # The NIS hardly separates the candidates (the filter pulls each towards the same wind
    # within the window), but where they end up does: start from the median end speed of
    # the healthy runs, those within a factor of two of the candidates' median NIS. A run
    # far below it is no better fit: its covariance has collapsed onto a wrong wind (seen
    # at 20 Hz on a point-mass log: NIS 0.17 against 1.05, the wind turned 45 degrees and
    # its std 0.03 m/s), and measured against the best score it had been the only healthy
    # run.
    scores_a = np.asarray(scores)
    finite = np.isfinite(scores_a)
    reference = float(np.median(scores_a[finite])) if finite.any() else np.inf
    healthy = finite & (scores_a <= 2.0 * reference) & (scores_a >= 0.5 * reference)
    if not healthy.any():
        raise EstimationError("no start-up wind speed candidate gave a healthy filter run")
    best = float(np.median(np.asarray(ends)[healthy]))
    info.update({"method": "coarse search over the start-up window (median end speed of "
                           "the healthy candidate runs)", "speed": best,
                 "candidates": candidates.tolist(), "scores": scores, "end_speeds": ends})
    direction = _check_direction(direction, best, head, kwargs, S0, system, dt, layout,
                                 problem.p, x_axis_azimuth, info)
    return initial_state(z, u, wind=best * direction, system=system, dt=dt,
                         layout=layout, p=problem.p), info


#: A start-up run that ends with a wind above this has diverged (no pumping kite flies in
#: it). Such a run can score a deceptively low NIS: its covariance has blown up, so every
#: innovation looks small. [m/s]
MAX_PLAUSIBLE_WIND = 40.0


def _implausible_end(res) -> bool:
    """Whether a start-up filter run ended with a non-finite or implausible wind."""
    wind = res.x_final[spec.I_WIND]
    return not (np.all(np.isfinite(wind)) and float(np.hypot(*wind)) < MAX_PLAUSIBLE_WIND)


def _run_score(x0: np.ndarray, head: FilterProblem, kwargs: dict[str, Any],
               S0: np.ndarray) -> float:
    """NIS per measurement component over the last two thirds of a start-up run (inf when
    the run broke or left measurements unused)."""
    res = run_filter(x0=x0, S0=S0, gate_probability=None, **kwargs)
    n = head.n_steps
    tail = slice(n // 3, None)
    used = int(np.sum(res.dof[tail]))
    broken = res.skipped_updates + res.nonfinite_predictions + res.skipped_predictions
    if (not used or broken or used < 0.9 * int(np.sum(np.isfinite(head.z[tail])))
            or _implausible_end(res)):
        return math.inf
    score = float(np.nansum(res.nis[tail])) / used
    return score if math.isfinite(score) else math.inf


def _check_direction(direction: np.ndarray, speed: float, head: FilterProblem,
                     kwargs: dict[str, Any], S0: np.ndarray, system: System, dt: float,
                     layout: spec.Layout, p: np.ndarray, x_axis_azimuth: float,
                     info: dict[str, Any]) -> np.ndarray:
    """Second start-up hypothesis: the opposite wind direction, kept only if it explains
    the start-up window clearly better (NIS per component at most half).

    A kite flies downwind of its ground station, so the downwind azimuth is the physical
    start; the check catches a start the filter would otherwise leave for the reversed
    solution (seen once on a 6 m/s rigid-body log), and records both scores.
    """
    scores = []
    for d in (direction, -direction):
        x0 = initial_state(head.full_z(), head.u, wind=speed * d, system=system, dt=dt,
                           layout=layout, p=p)
        scores.append(_run_score(x0, head, kwargs, S0))
    info["direction_hypotheses"] = {"downwind": scores[0], "reversed": scores[1]}
    if scores[1] < 0.5 * scores[0]:
        info["direction_deg"] = float(math.degrees(wind_direction_from(
            -direction[0], -direction[1], x_axis_azimuth)))
        info["direction_method"] += " (reversed: it explained the start-up window better)"
        return -direction
    return direction
