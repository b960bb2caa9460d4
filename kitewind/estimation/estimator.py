"""The estimation pipeline: from a flight log to an :class:`EstimateResult`.

``estimate(log)`` aligns the log to the filter clock, finds the flying part, builds the
model inputs (steering, tether length and reel-out speed, winch torque) and the measurement
matrix for the chosen sensor setup, initialises state and wind from the first seconds of
data, and runs the square-root UKF forward and the unscented RTS smoother backward.
"""

from __future__ import annotations

import math
import time as _time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from .. import model as kite_model
from ..data_formats.flightlog import FlightLog
from ..data_formats.systems import System
from ..data_formats.timeline import Timeline, build_timeline
from ..exceptions import ConfigurationError, EstimationError, KitewindWarning
from .results import EstimateResult, wind_direction_from, wind_std, wind_vector_from
from .setups import SOURCE_VARIABLE, resolve_setup
from .smoother import run_smoother
from .srukf import run_filter

ProgressCallback = Callable[[int, int], None]

#: Box for the state mean after each update: c_L and c_D stay positive (NaN: unbounded).
STATE_MIN = np.full(kite_model.NX, np.nan)
STATE_MAX = np.full(kite_model.NX, np.nan)
STATE_MIN[kite_model.ICL], STATE_MAX[kite_model.ICL] = 0.02, 3.0
STATE_MIN[kite_model.ICD], STATE_MAX[kite_model.ICD] = 0.005, 1.5

#: Which ``System.sensor_noise`` entry gives each measurement channel's standard deviation.
_NOISE_KEY = {
    "tether_length": "tether_length",
    "tether_elevation": "tether_angle",
    "tether_azimuth": "tether_angle",
    "tether_force": "tether_force",
    "acceleration_x": "acceleration",
    "acceleration_y": "acceleration",
    "acceleration_z": "acceleration",
    "airspeed_squared": "airspeed_squared",
    "gps_position_x": "gps_position",
    "gps_position_y": "gps_position",
    "gps_position_z": "gps_position",
    "gps_velocity_x": "gps_velocity",
    "gps_velocity_y": "gps_velocity",
    "gps_velocity_z": "gps_velocity",
    "tether_reelout_speed": "tether_reelout_speed",
}


@dataclass(frozen=True)
class EstimatorOptions:
    """Options of :func:`estimate` (all keyword-only there).

    Parameters
    ----------
    setup : {"ground", "airborne", "gps"}
        Sensor setup (paper, introduction).
    smooth : bool
        Run the unscented RTS smoother after the forward filter.
    rate : float or None
        Filter rate; default the log's fastest ground stream. [Hz]
    winch_mode : {"auto", "torque", "reel-speed"}
        ``auto`` uses reel-speed mode when the log has the reel-out speed or the tether
        length, else torque mode.
    gate_probability : float or None
        Chi-square gate per measurement component; None disables gating. [-]
    gate_mode : {"soft", "reject"}
        ``soft`` (default) down-weights a component beyond the gate to the gate's
        influence; ``reject`` drops it. Hard rejection is brittle here: a systematic
        mismatch (tether sag biases the ground elevation by a few degrees against 0.5 deg of
        sensor noise) gets every angle sample rejected, the filter runs open loop and
        diverges, which was seen on the rigid-body simulator's logs.
    init_seconds : float
        Length of the start-up window used to initialise the wind. [s]
    burn_in_seconds : float
        The first part of the flying span runs without the innovation gate (see
        :func:`_run`); it is flagged not converged. [s]
    initial_wind : tuple of float or None
        ``(speed [m/s], direction FROM [rad, clockwise from north])`` to start from
        instead of the automatic initialisation (for tests of convergence).
    alpha, beta, kappa : float
        Sigma-point parameters.
    converged_speed_std, converged_direction_std : float
        Wind standard deviations below which a step counts as converged. [m/s], [deg]
    min_tether_force : float
        Tension below which the kite is not considered flying. [N]
    min_height : float
        Kite height below which the kite is not considered flying. [m]
    low_memory_steps : int
        Logs with more steps on the filter clock than this store measurements and results
        in float32
        (half the memory; the filter and smoother compute in float64). [-]
    tether_sag : bool or "weight"
        Model the ground angles as those of the line at the ground, sagged and lagging under
        its weight and drag (True) or its weight only ("weight"), instead of the chord to
        the kite (False, the paper's, default). On the rigid-body simulator's logs the
        full sag model cut the airborne setup's position error from 21 m to 5 m but biased
        its wind speed by +0.8 m/s, and made the ground setup diverge; it stays opt-in
        until the line-drag load is modelled better (docs/validation.md).
    """

    setup: str = "ground"
    smooth: bool = True
    rate: float | None = None
    winch_mode: str = "auto"
    gate_probability: float | None = 0.9999
    gate_mode: str = "soft"
    init_seconds: float = 60.0
    burn_in_seconds: float = 120.0
    initial_wind: tuple[float, float] | None = None
    alpha: float = 0.01
    beta: float = 2.0
    kappa: float = 0.0
    converged_speed_std: float = 0.5
    converged_direction_std: float = 5.0
    min_tether_force: float = 200.0
    min_height: float = 20.0
    tether_sag: bool | str = False
    low_memory_steps: int = 1_000_000


def estimate(log: FlightLog, *, system: System | None = None,
             progress: ProgressCallback | None = None, **options) -> EstimateResult:
    """Estimate kite state, aerodynamic coefficients and wind from a flight log.

    Parameters
    ----------
    log : FlightLog
        The flight log (any reader's output).
    system : System, optional
        Kite system; default ``log.system``.
    progress : callable, optional
        ``progress(done, total)``, called once per chunk of filter steps.
    **options
        Fields of :class:`EstimatorOptions`.

    Returns
    -------
    EstimateResult
        States and standard deviations on the filter clock (NaN outside the flying part),
        NIS, converged flag and a summary of the run.

    Raises
    ------
    ConfigurationError
        On an unknown option or setup, or a log without tether angles.
    EstimationError
        If the log has no flying part, no tether length, or too few angle samples to start.
    """
    try:
        opts = EstimatorOptions(**options)
    except TypeError as exc:
        raise ConfigurationError(str(exc)) from None
    system = system or log.system
    started = _time.perf_counter()
    timeline = build_timeline(log, rate=opts.rate)
    available = {name for name in timeline.values if timeline.available(name)}
    selection = resolve_setup(opts.setup, available)

    flying = find_flying(timeline, min_force=opts.min_tether_force, min_height=opts.min_height)
    if flying is None:
        raise EstimationError("no flying part found (tension and height never both above the "
                              f"thresholds {opts.min_tether_force:g} N, {opts.min_height:g} m)")
    i0, i1 = flying
    n_total = len(timeline.time)
    seg = slice(i0, i1)
    mode = _winch_mode(opts.winch_mode, timeline)
    as_inputs: tuple[str, ...] = ()
    if mode == "reel-speed":
        # the model holds |x| = L and r.v = dL/dt exactly from these inputs: as
        # measurements they would carry no information (and fake NIS degrees of freedom)
        as_inputs = tuple(c for c in ("tether_length", "tether_reelout_speed")
                          if c in selection.used)
        selection = replace(selection, used=tuple(c for c in selection.used
                                                  if c not in as_inputs))
    u = build_inputs(timeline, seg, mode=mode)
    z = build_measurements(timeline, seg, selection.used)
    dt = timeline.dt
    p = kite_model.pack_parameters(system, tether_sag=opts.tether_sag)
    Rs = measurement_std(system)
    Qs = process_noise_sqrt(system, rate=timeline.rate)

    if opts.initial_wind is not None:
        wind0 = wind_vector_from(*opts.initial_wind, log.site.x_axis_azimuth)
        x0 = initial_state(z, u, wind=wind0, system=system, dt=dt)
        init_info = {"method": "given", "speed": opts.initial_wind[0],
                     "direction_deg": math.degrees(opts.initial_wind[1]) % 360.0}
    else:
        x0, init_info = initialise(z, u, timeline, seg, log=log, system=system, p=p, Qs=Qs,
                                   Rs=Rs, dt=dt, mode=mode, opts=opts)
    S0 = np.diag(initial_std())
    # long logs: float32 storage of measurements and results (the filter computes in float64)
    dtype = np.float32 if n_total > opts.low_memory_steps else np.float64
    common = dict(u=u, z=z.astype(dtype, copy=False), Qs=Qs, Rs=Rs, p=p, dt=dt,
                  angle_mask=kite_model.ANGLE_MASK, alpha=opts.alpha, beta=opts.beta,
                  kappa=opts.kappa, x_min=STATE_MIN, x_max=STATE_MAX, dtype=dtype,
                  **MODEL_FUNCTIONS)
    mean_seg, std_seg, fmean_seg, fstd_seg, out = _run(
        x0, S0, common, n_burn=min(int(opts.burn_in_seconds / dt), len(z) - 1),
        gate_probability=opts.gate_probability, gate_mode=opts.gate_mode, smooth=opts.smooth,
        progress=progress)

    n = kite_model.NX
    mean = np.full((n_total, n), np.nan, dtype=dtype)
    std = np.full((n_total, n), np.nan, dtype=dtype)
    mean[seg], std[seg] = mean_seg, std_seg
    nis = np.full(n_total, np.nan)
    dof = np.zeros(n_total, dtype=np.int64)
    nis[seg], dof[seg] = out["nis"], out["dof"]
    fmean = fstd = None
    if fmean_seg is not None:
        fmean = np.full((n_total, n), np.nan, dtype=dtype)
        fstd = np.full((n_total, n), np.nan, dtype=dtype)
        fmean[seg], fstd[seg] = fmean_seg, fstd_seg
    flags = dict(speed_std=opts.converged_speed_std, direction_std=opts.converged_direction_std,
                 nis=nis, dof=dof, window=int(round(30.0 * timeline.rate)),
                 downwind_window=int(round(600.0 * timeline.rate)))
    converged = converged_flags(mean, std, **flags)
    converged[i0:i0 + out["n_burn"]] = False
    fconverged = None
    if fmean is not None:
        fconverged = converged_flags(fmean, fstd, **flags)
        fconverged[i0:i0 + out["n_burn"]] = False

    runtime = _time.perf_counter() - started
    names = kite_model.MEASUREMENT_NAMES
    summary = {
        "setup": selection.name,
        "measurements_used": list(selection.used),
        "measurements_missing": list(selection.missing),
        "used_as_inputs": list(as_inputs),
        "rejected": {nm: int(out["rejected"][j]) for j, nm in enumerate(names)
                     if nm in selection.used},
        "accepted": {nm: int(out["accepted"][j]) for j, nm in enumerate(names)
                     if nm in selection.used},
        "burn_in_s": float(out["n_burn"] * dt),
        "numerics": out["numerics"],
        "smoothed": bool(opts.smooth),
        "winch_mode": mode,
        "rate_hz": timeline.rate,
        "steps": int(i1 - i0),
        "flying": {"start": timeline.time[i0].isoformat(),
                   "end": timeline.time[i1 - 1].isoformat(),
                   "skipped_before_s": float(i0 * dt),
                   "skipped_after_s": float((n_total - i1) * dt)},
        "initialisation": init_info,
        "mean_nis_per_dof": float(np.nansum(out["nis"]) / max(int(np.sum(out["dof"])), 1)),
        "converged_share": float(converged[seg].mean()),
        "runtime_s": runtime,
        "system": system.name,
        "site": log.site.to_dict(),
        "source": log.source,
        "log_format": log.format,
        "options": {k: v for k, v in opts.__dict__.items() if k != "initial_wind"},
    }
    return EstimateResult(time=timeline.time, mean=mean, std=std, nis=nis, dof=dof,
                          converged=converged, x_axis_azimuth=log.site.x_axis_azimuth,
                          summary=summary, filter_mean=fmean, filter_std=fstd,
                          filter_converged=fconverged)


# --------------------------------------------------------------------------- pieces

#: The model functions handed to the filter: the allocation-free variants, and ``fx`` takes
#: the inputs at the time of the state it returns (:mod:`kitewind.model`).
MODEL_FUNCTIONS = dict(fx=kite_model.fx, hx=kite_model.hx, fx_into=kite_model.fx_into,
                       hx_into=kite_model.hx_into, fx_next_input=True)


def _run(x0: np.ndarray, S0: np.ndarray, common: dict, *, n_burn: int,
         gate_probability: float | None, gate_mode: str, smooth: bool,
         progress: ProgressCallback | None) -> tuple:
    """Burn-in without the innovation gate, then the gated filter (and smoother).

    The start-up state can be far off (the wind is a guess); a gate would then reject the
    very measurements that pull it in, and the filter would run open loop. So the first
    ``n_burn`` steps run ungated, and the gated pass starts from their posterior. The
    burn-in rows keep their forward-filter estimate (they are flagged not converged).
    """
    fx, hx = common["fx"], common["hx"]
    rest = {k: v for k, v in common.items() if k not in ("fx", "hx", "u", "z")}
    u, z = common["u"], common["z"]
    N = z.shape[0]
    parts_mean, parts_std, parts_fmean, parts_fstd = [], [], [], []
    nis = np.zeros(N)
    dof = np.zeros(N, dtype=np.int64)
    rejected = accepted = None
    numerics = {"skipped_updates": 0, "skipped_predictions": 0, "nonfinite_predictions": 0}
    start = 0
    if n_burn > 0:
        burn = run_filter(fx, hx, x0=x0, S0=S0, u=u[:n_burn + 1], z=_with_empty_last(z, n_burn),
                          gate_probability=None, **rest)
        parts_mean.append(burn.x[:n_burn])
        parts_std.append(burn.std[:n_burn])
        parts_fmean.append(burn.x[:n_burn])
        parts_fstd.append(burn.std[:n_burn])
        nis[:n_burn], dof[:n_burn] = burn.nis[:n_burn], burn.dof[:n_burn]
        rejected, accepted = burn.rejected.copy(), burn.accepted.copy()
        # the last row of the burn-in run has no measurement: its mean and factor are the
        # prediction to step n_burn, the prior of the gated pass
        x0, S0 = burn.x_final, burn.S_final
        _add_numerics(numerics, burn)
        start = n_burn
    runner = run_smoother if smooth else run_filter
    main = runner(fx, hx, x0=x0, S0=S0, u=u[start:], z=z[start:],
                  gate_probability=gate_probability, gate_mode=gate_mode, progress=progress,
                  **rest)
    parts_mean.append(main.x)
    parts_std.append(main.std)
    if smooth:
        parts_fmean.append(main.x_filter)
        parts_fstd.append(main.std_filter)
    nis[start:], dof[start:] = main.nis, main.dof
    rejected = main.rejected if rejected is None else rejected + main.rejected
    accepted = main.accepted if accepted is None else accepted + main.accepted
    _add_numerics(numerics, main)
    mean = np.concatenate(parts_mean)
    std = np.concatenate(parts_std)
    fmean = np.concatenate(parts_fmean) if smooth else None
    fstd = np.concatenate(parts_fstd) if smooth else None
    info = {"nis": nis, "dof": dof, "rejected": rejected, "accepted": accepted,
            "n_burn": start, "numerics": numerics}
    return mean, std, fmean, fstd, info


def _with_empty_last(z: np.ndarray, n: int) -> np.ndarray:
    """``z[:n]`` plus one all-NaN row (the filter then only predicts into step ``n``)."""
    out = np.full((n + 1, z.shape[1]), np.nan)
    out[:n] = z[:n]
    return out


def _add_numerics(acc: dict, result) -> None:
    for key in acc:
        acc[key] += int(getattr(result, key, 0))


def _winch_mode(requested: str, timeline: Timeline) -> str:
    if requested not in ("auto", "torque", "reel-speed"):
        raise ConfigurationError(
            f"winch_mode must be auto, torque or reel-speed, not {requested!r}")
    has_torque = timeline.available("winch_torque")
    if requested == "torque" and not has_torque:
        raise ConfigurationError("torque mode needs winch_torque in the log")
    if requested == "auto":
        # the measured reel-out speed needs no drum model (friction, coupled control drums);
        # on the rigid-body simulator's logs torque mode was far worse (docs/validation.md)
        has_speed = timeline.available("tether_reelout_speed") or timeline.available(
            "tether_length")
        return "reel-speed" if has_speed or not has_torque else "torque"
    return requested


def find_flying(timeline: Timeline, *, min_force: float, min_height: float,
                max_gap: float = 5.0) -> tuple[int, int] | None:
    """Longest span where the kite flies (tension and height above thresholds).

    Short dips (below ``max_gap`` seconds) do not split a span. Returns ``(start, stop)``
    step indices or None.
    """
    n = len(timeline.time)
    ok = np.ones(n, dtype=bool)
    if timeline.available("tether_force"):
        force = _fill(timeline.values["tether_force"])
        ok &= force > min_force
    height = None
    if timeline.available("gps_position_z"):
        height = _fill(timeline.values["gps_position_z"])
    elif timeline.available("tether_length") and timeline.available("tether_elevation"):
        height = _fill(timeline.values["tether_length"]) * np.sin(
            _fill(timeline.values["tether_elevation"]))
    if height is not None:
        ok &= height > min_height
    ok &= np.isfinite(_fill(timeline.values.get("tether_elevation", np.zeros(n))))
    gap = int(max_gap * timeline.rate)
    # close short gaps
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return None
    spans = []
    start = prev = idx[0]
    for i in idx[1:]:
        if i - prev > gap:
            spans.append((start, prev + 1))
            start = i
        prev = i
    spans.append((start, prev + 1))
    best = max(spans, key=lambda s: s[1] - s[0])
    if best[1] - best[0] < 10 * timeline.rate:
        return None
    return best


def _fill(values: np.ndarray) -> np.ndarray:
    """Linear interpolation over NaN (inputs may be interpolated; measurements are not)."""
    v = np.asarray(values, dtype=float)
    ok = np.isfinite(v)
    if ok.all() or not ok.any():
        return v.copy()
    idx = np.arange(v.size)
    return np.interp(idx, idx[ok], v[ok])


def _smooth(values: np.ndarray, window: int) -> np.ndarray:
    if window <= 1:
        return values
    kernel = np.ones(window) / window
    pad = window // 2
    padded = np.pad(values, (pad, window - 1 - pad), mode="edge")
    return np.convolve(padded, kernel, mode="valid")


def build_inputs(timeline: Timeline, seg: slice, *, mode: str) -> np.ndarray:
    """Model inputs ``u`` (N, nu) in the layout of :mod:`kitewind.model` (``U_*``).

    Inputs are interpolated over gaps (they drive the model, they are not measurements):
    steering, tether length and reel-out speed (and its derivative), winch torque.
    """
    v = timeline.values
    n = seg.stop - seg.start
    dt = timeline.dt
    zeros = np.zeros(n)

    def get(name: str) -> np.ndarray | None:
        if timeline.available(name):
            return _fill(v[name][seg])
        return None

    steering = get("steering_input")
    length = get("tether_length")
    speed = get("tether_reelout_speed")
    if length is None and speed is None:
        raise EstimationError("the log has neither tether_length nor tether_reelout_speed")
    if speed is None:
        speed = np.gradient(_smooth(length, max(int(1.0 / dt), 1)), dt)
    if length is None:
        # integrating the speed gives the length only up to an unknown constant, and a wrong
        # radius puts the kite on the wrong sphere: say so instead
        raise EstimationError("the log has no tether_length: the estimator needs it to place "
                              "the kite (reel-out speed alone fixes it only up to a constant)")
    accel = np.gradient(_smooth(speed, max(int(0.5 / dt), 1)), dt)
    torque = get("winch_torque")
    u = np.empty((n, kite_model.NU))
    u[:, kite_model.U_STEERING] = zeros if steering is None else steering
    u[:, kite_model.U_LENGTH] = length
    u[:, kite_model.U_REELOUT_SPEED] = speed
    u[:, kite_model.U_REELOUT_ACCELERATION] = accel
    u[:, kite_model.U_TORQUE] = zeros if torque is None else torque
    u[:, kite_model.U_MODE] = (kite_model.MODE_TORQUE if mode == "torque"
                               else kite_model.MODE_REEL_SPEED)
    return u


def build_measurements(timeline: Timeline, seg: slice, used: tuple[str, ...]) -> np.ndarray:
    """Measurement matrix (N, m) in the model's channel order; NaN where not available."""
    names = kite_model.MEASUREMENT_NAMES
    n = seg.stop - seg.start
    z = np.full((n, len(names)), np.nan)
    for j, name in enumerate(names):
        if name not in used:
            continue
        src = timeline.values[SOURCE_VARIABLE[name]][seg]
        z[:, j] = src**2 if name == "airspeed_squared" else src
    return z


def measurement_std(system: System) -> np.ndarray:
    """Measurement standard deviations (m,) in the model's channel order. [SI]"""
    return np.array([system.sensor_noise[_NOISE_KEY[nm]] for nm in kite_model.MEASUREMENT_NAMES])


def process_noise_sqrt(system: System, *, rate: float) -> np.ndarray:
    """Diagonal square root of the per-step process noise at ``rate``.

    The system gives square roots per step at ``system.process_noise_rate``. A random walk
    (position, velocity, wind, coefficients) keeps its variance per second, so its per-step
    root scales with ``sqrt(process_noise_rate / rate)``; the acceleration noise is white
    (the model re-evaluates the acceleration every step) and scales with the inverse.
    """
    pn = system.process_noise
    walk = math.sqrt(system.process_noise_rate / rate)
    # the acceleration is re-evaluated from the model every step: its noise is white, and a
    # white acceleration keeps the velocity diffusion sigma_a^2 dt when sigma_a ~ sqrt(rate)
    white = 1.0 / walk
    diag = np.array([pn["position"] * walk] * 3 + [pn["velocity"] * walk] * 3
                    + [pn["acceleration"] * white] * 3 + [pn["wind"] * walk] * 2
                    + [pn["c_L"] * walk, pn["c_D"] * walk, pn["c_u"] * walk])
    return np.diag(diag)


def initial_std() -> np.ndarray:
    """Initial standard deviations of the state (wide for wind and coefficients). [SI]"""
    return np.array([2.0] * 3 + [3.0] * 3 + [5.0] * 3 + [3.0] * 2 + [0.3, 0.05, 0.2])


def _first_position(z: np.ndarray, u: np.ndarray, k: int) -> np.ndarray:
    names = kite_model.MEASUREMENT_NAMES
    jl, je, ja = (names.index(n) for n in ("tether_length", "tether_elevation", "tether_azimuth"))
    length = z[k, jl] if np.isfinite(z[k, jl]) else u[k, kite_model.U_LENGTH]
    el, az = z[k, je], z[k, ja]
    return length * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az),
                              math.sin(el)])


def initial_state(z: np.ndarray, u: np.ndarray, *, wind: np.ndarray, system: System,
                  dt: float, fit_seconds: float = 1.0) -> np.ndarray:
    """Initial state from the first second of angle samples and a wind vector.

    Position, velocity and acceleration come from a least-squares quadratic in time through
    the positions (length and angles) of the first ``fit_seconds`` (at least 5 samples):
    differencing two noisy angle samples would give velocity errors of tens of m/s at
    100 Hz. The GPS velocity wins when present.
    """
    names = kite_model.MEASUREMENT_NAMES
    je = names.index("tether_elevation")
    ja = names.index("tether_azimuth")
    valid = np.flatnonzero(np.isfinite(z[:, je]) & np.isfinite(z[:, ja]))
    if valid.size < 5:
        raise EstimationError("too few tether angle samples to initialise")
    k0 = valid[0]
    window = valid[valid <= k0 + max(int(round(fit_seconds / dt)), 4)]
    if window.size < 5:
        window = valid[:5]
    t = (window - k0) * dt
    pos = np.array([_first_position(z, u, k) for k in window])
    design = np.stack([np.ones_like(t), t, 0.5 * t**2], axis=1)
    coef, *_ = np.linalg.lstsq(design, pos, rcond=None)
    q = np.zeros(kite_model.NX)
    q[0:3] = coef[0]
    q[3:6] = coef[1]
    q[6:9] = coef[2]
    jv = [names.index(f"gps_velocity_{a}") for a in "xyz"]
    if np.all(np.isfinite(z[k0, jv])):
        q[3:6] = z[k0, jv]
    q[9:11] = wind
    q[11] = system.lift_coefficient
    q[12] = system.drag_coefficient
    q[13] = system.roll_gain
    if valid[0] > 0:
        warnings.warn(f"first {valid[0]} steps have no tether angles", KitewindWarning,
                      stacklevel=2)
    return q


def initialise(z, u, timeline: Timeline, seg: slice, *, log: FlightLog, system: System,
               p, Qs, Rs, dt, mode, opts: EstimatorOptions):
    """Initial state with no hand-set wind.

    Direction: the kite flies downwind of the ground station, so the wind blows along the
    mean horizontal direction of the kite over the start-up window. Speed: the ground
    anemometer (with a 1/7 power-law extrapolation to the kite height) when present, else
    a coarse search: the forward filter runs the first minute from each candidate speed
    (3 to 15 m/s) and the start is the median of where the healthy runs end.
    """
    names = kite_model.MEASUREMENT_NAMES
    ja = names.index("tether_azimuth")
    je = names.index("tether_elevation")
    n_init = min(int(opts.init_seconds / dt), z.shape[0])
    az = z[:n_init, ja]
    el = z[:n_init, je]
    ok = np.isfinite(az) & np.isfinite(el)
    if ok.sum() < 2:
        raise EstimationError("too few tether angle samples in the start-up window")
    # mean downwind direction in the ground frame (horizontal unit vectors averaged)
    cx = np.mean(np.cos(el[ok]) * np.cos(az[ok]))
    cy = np.mean(np.cos(el[ok]) * np.sin(az[ok]))
    gamma = math.atan2(cy, cx)
    direction = np.array([math.cos(gamma), math.sin(gamma)])
    info: dict = {"direction_deg": float(math.degrees(wind_direction_from(
        direction[0], direction[1], log.site.x_axis_azimuth))),
        "direction_method": "mean downwind azimuth of the kite"}

    height = float(np.nanmedian(np.sin(el[ok])) * np.nanmedian(
        u[:n_init, kite_model.U_LENGTH]))
    if timeline.available("ground_wind_speed") and log.site.anemometer_height:
        ground = np.nanmean(timeline.values["ground_wind_speed"][seg][:n_init])
        if np.isfinite(ground) and ground > 0.5:
            speed = float(ground * (max(height, 10.0) / log.site.anemometer_height) ** (1 / 7))
            info.update({"method": "ground anemometer, power law alpha = 1/7",
                         "speed": speed})
            return initial_state(z, u, wind=speed * direction, system=system, dt=dt), info

    candidates = np.arange(3.0, 16.1, 1.5)
    scores, ends = [], []
    n_search = min(n_init, int(60.0 / dt))
    for speed in candidates:
        x0 = initial_state(z[:n_search], u[:n_search], wind=speed * direction, system=system,
                           dt=dt)
        res = run_filter(x0=x0, S0=np.diag(initial_std()), u=u[:n_search], z=z[:n_search],
                         Qs=Qs, Rs=Rs, p=p, dt=dt, angle_mask=kite_model.ANGLE_MASK,
                         alpha=opts.alpha, beta=opts.beta, kappa=opts.kappa,
                         gate_probability=None, x_min=STATE_MIN, x_max=STATE_MAX,
                         **MODEL_FUNCTIONS)
        tail = slice(n_search // 3, None)
        used = int(np.sum(res.dof[tail]))
        broken = res.skipped_updates + res.nonfinite_predictions + res.skipped_predictions
        # NIS per measurement component; a run that skipped updates or used few
        # measurements would otherwise win by adding nothing
        score = float(np.nansum(res.nis[tail])) / used if used else np.inf
        if broken or used < 0.9 * int(np.sum(np.isfinite(z[:n_search][tail]))):
            score = np.inf
        scores.append(score if np.isfinite(score) else np.inf)
        ends.append(float(np.hypot(*res.x_final[9:11])))
    # The NIS hardly separates the candidates (the filter pulls each towards the same wind
    # within the window), but where they end up does: start from the median end speed of
    # the healthy runs (those within twice the best NIS).
    scores_a = np.asarray(scores)
    healthy = np.isfinite(scores_a) & (scores_a <= 2.0 * np.min(scores_a))
    if not healthy.any():
        raise EstimationError("no start-up wind speed candidate gave a healthy filter run")
    best = float(np.median(np.asarray(ends)[healthy]))
    info.update({"method": "coarse search over the start-up window (median end speed of "
                           "the healthy candidate runs)", "speed": best,
                 "candidates": candidates.tolist(), "scores": scores, "end_speeds": ends})
    return initial_state(z, u, wind=best * direction, system=system, dt=dt), info


def converged_flags(mean: np.ndarray, std: np.ndarray, *, speed_std: float,
                    direction_std: float, nis: np.ndarray | None = None,
                    dof: np.ndarray | None = None, window: int = 1,
                    max_nis_per_dof: float = 5.0, downwind_window: int = 1) -> np.ndarray:
    """Steps that count as converged.

    The wind standard deviations are below the thresholds ([m/s], [deg]), the kite is above
    the ground and downwind of the station (its mean horizontal direction over
    ``downwind_window`` steps within 90 deg of the wind's), and (when ``nis``/``dof`` are
    given) the filter is healthy: its NIS per degree of freedom averaged over ``window``
    steps is below ``max_nis_per_dof``. A diverged filter can be confident; only the
    innovations and the physics tell.
    """
    wx, wy = mean[:, 9], mean[:, 10]
    s_speed, s_dir = wind_std(mean, std)
    ok = (s_speed < speed_std) & (s_dir < direction_std)
    ok &= np.isfinite(mean[:, 9]) & (mean[:, 2] > 0.0)
    # the kite flies downwind of the station: a wind that blows towards the station
    # (more than 90 deg from the kite's mean horizontal direction over the window) is a
    # wrong solution, however confident (seen once on a rigid-body log at 6 m/s)
    k = np.ones(min(max(int(downwind_window), 1), len(mean)))
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = np.hypot(mean[:, 0], mean[:, 1])
        ex = np.convolve(np.nan_to_num(mean[:, 0] / rho), k, mode="same")
        ey = np.convolve(np.nan_to_num(mean[:, 1] / rho), k, mode="same")
        ok &= ~(ex * wx + ey * wy < 0.0)
    if nis is not None and dof is not None:
        k = np.ones(min(max(int(window), 1), len(mean)))
        num = np.convolve(np.nan_to_num(nis), k, mode="same")
        den = np.convolve(dof.astype(float), k, mode="same")
        with np.errstate(invalid="ignore", divide="ignore"):
            ok &= ~(num / den > max_nis_per_dof)
    return ok
