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
from pathlib import Path
from typing import Any

import numpy as np

from .. import model as kite_model
from ..data_formats.flightlog import FlightLog
from ..data_formats.systems import System
from ..data_formats.timeline import Timeline, build_timeline, clock_rate, log_variables
from ..exceptions import ConfigurationError, EstimationError, KitewindWarning
from ..model import spec
from . import recovery
from ._memory import paged_rows, release_freed_memory, release_mapped, scratch_array
from .angle_source import angle_source
from .converged import converged_flags
from .diagnostics import MISFIT_RATIO, sensor_fit
from .flying import FLYING_STREAMS, find_flying, start_under_tension
from .gps_velocity import VelocityBias, velocity_bias
from .problem import ANEMOMETER_WINDOW, FilterProblem, build_problem, problem_streams
from .results import EstimateResult, wind_vector_from
from .setups import resolve_setup
from .smoother import run_smoother
from .srukf import run_filter
from .startup import STARTUP_STREAMS, initial_state, initialise, start_rows
from .tuning import Tuning, default_tuning, load_tuning

ProgressCallback = Callable[[int, int], None]


@dataclass(frozen=True)
class EstimatorOptions:
    """Options of :func:`estimate` (all keyword-only there).

    Parameters
    ----------
    setup : {"auto", "ground", "airborne", "gps"}
        Sensor setup (paper, introduction). ``auto`` (default): the richest setup the log
        has sensors for (gps with a GPS, else airborne with an accelerometer or a pitot,
        else ground; :func:`~kitewind.estimation.setups.choose_setup`). The summary's
        ``setup`` is the one used.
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
        Logs with more steps on the filter clock than this store inputs, measurements and results
        in float32 (half the memory; the filter and smoother compute in float64). [-]
    smoother_cache_mb : float
        Memory the smoother may use to keep the forward pass's per-step factors instead of
        recomputing them (:func:`~kitewind.estimation.smoother.run_smoother`,
        ``cache_bytes``): a log whose factors fit costs one filter pass less, with the same
        numbers. Not used for logs over ``low_memory_steps``, which keep the memory. [MiB]
    keep_filter : bool
        With the smoother, also keep the forward filter's own means and standard deviations
        (:meth:`EstimateResult.to_frame` with ``which="filter"``). Without them the result
        holds half the rows (``kitewind estimate`` writes only the smoothed table, and
        keeps none). [-]
    scratch_folder : str or Path, optional
        A folder where a long log's result states (above ``low_memory_steps``) are kept in a
        file instead of in memory: 0.44 GB less resident on a 10-hour, 100 Hz day. The file
        is unlinked as it is made (on POSIX systems; nothing is left behind) and goes with
        the result; the folder needs room for it (the Parquet table is larger) and should
        be on a disk (on tmpfs nothing is saved). ``kitewind estimate`` uses the output's
        folder. Default: in memory.
    tuning : Tuning, dict, str or Path, optional
        Process and sensor noise (:mod:`kitewind.estimation.tuning`): a :class:`Tuning`, a
        mapping of its keys over the system's default tuning, or a YAML/JSON file. Default:
        the system's preset tuning.
    angle_model : {"auto", "chord", "state", "line", "line-passes"}
        Model of the measured tether angles (:func:`kitewind.model.pack_parameters`):
        ``chord`` for angles derived from the kite's GPS (Kitepower logs); ``state`` for
        angles measured at the ground, which sag and lag behind the kite: the line's turn
        from the chord is two states relaxing to the quasi-static line's turn. ``line``
        (the quasi-static turn per sigma point) and ``line-passes`` (the turn from a
        previous pass) are experimental. ``auto`` (default) reads the log's
        ``tether_angle_source`` metadata (readers set it: ``kite-gps`` or ``chord`` gives
        ``chord``; a ground sensor ``state``). A log that does not say and has the kite's
        GPS position is told by its data: angles within 0.5° of the chord to the GPS
        position in the median over the flight are the chord, others a ground sensor's
        (:func:`~kitewind.estimation.angle_source.angle_source`); without a GPS
        position, ``state``. The summary's ``angle_source`` says which and why.
    force_model : {"kite", "ground"}
        Model of the measured tether force: the model tension at the kite (the paper), or
        the force at the ground with the line's own weight and drag.
    all_lines : bool
        Line mass and drag of all the system's lines (multi-line kites).
    angle_model_error : float
        Relative uncertainty of the line model's turn of the ground angles from the chord,
        added to the angle noise (:func:`kitewind.model.pack_parameters`). [-]
    force_model_error : float, optional
        What the model misses of the ground force, as a share of the weight the line carries
        (kite, control unit and line, ``g (m_kite + m_kcu + mu r)``), added in quadrature to
        the force sensor's noise. Default: 1 in the setups with a pitot (airborne, gps),
        where the pitot measures the airspeed the force would otherwise carry, 0 in the
        ground setup, where the force is the only measure of it (docs/validation.md). [-]
    tether_drag_normal : bool
        Tether drag from the relative wind normal to the line only (cross-flow principle).
    angle_model_frozen : bool
        Apply the line model's turn of the angles at the prior mean (a correction the filter
        does not learn the velocity or wind from), not per sigma point.
    line_passes : int
        With the line angle model: passes after the first (chord-model) one, each with the
        line's turn from the previous pass's smoothed state.
    wind_profile : {"none", "power", "log"}
        ``none``: one horizontal wind for the whole tether sphere (the paper). ``power``:
        the wind state is the wind at ``reference_height`` and the wind at the kite follows
        a power law with an estimated shear exponent (and, with ``veer``, a linear turn of
        the direction with height). ``log``: a neutral log law with the fixed
        ``roughness_length``.
    reference_height : float or None
        Reference height of the profile; default the median kite height of the flying
        part, rounded to 10 m. [m]
    roughness_length : float
        ``z0`` of the log law. [m]
    veer : bool
        Estimate the veer (turn of the direction with height) with a profile.
    airspeed_scale : bool or None
        Estimate a pitot scale factor (reading over true airspeed) when the setup uses the
        pitot; None: whenever it does.
    line_shear : float, "anemometer" or None
        The power-law exponent of the wind along the line below the kite in the one-wind
        model (``wind_profile="none"``; with a profile the line follows its exponent): the
        wind at the fraction ``s`` of the line is ``s**line_shear`` times the wind at the
        kite, and the line's drag follows it. None (default) or ``"anemometer"``: at every
        step (and sigma point) the power law through the ground anemometer's speed (its
        centred mean over :data:`~kitewind.estimation.problem.ANEMOMETER_WINDOW`) at its
        height and the wind at the kite, clipped to 0 .. 0.5; 1/7 where the log has no
        anemometer (or no anemometer height), and the summary says so. A number: that
        exponent at every step (a site's shear from a met mast or lidar). A line seen at a
        ground angle sensor turns with its drag, so there this assumption moves the wind:
        0.2-0.6 m/s per 0.14 of exponent on the rigid-body EK30, more in a stronger wind
        (docs/validation.md, items 15 and 22).
    depower_states : bool or None
        When the log has a depower input, estimate the change of c_L and c_D from powered to
        fully depowered as two more states, so that the coefficients follow the depower
        input through a transition instead of a random walk chasing it. None (default): for
        the airborne and gps setups. The ground setup (angles and force only) could not
        identify them robustly: on simulated 6 m/s logs it diverged with them and not
        without (docs/validation.md).
    steering_offset : bool
        Estimate the kite's trim: the steering input at which it flies straight (the roll
        is ``c_u (u - offset)``). A trim the model does not know is a lateral force it can
        only explain by turning the wind.
    gravity_roll : bool, float or None
        The wing's passive roll in its bridle: the lift tilts until it carries a fraction
        ``gravity_roll`` of the weight's component along the span (a point mass whose lift
        rolls with the steering only cannot hold its weight when it flies across the
        window, and the filter explains the missing side force with the wind). None or
        True (default): the fraction is a state (prior 0.5 +- 0.5, a slow random walk);
        False: no passive roll (the paper); a number: that fixed fraction.
    radial_speed_offset : bool or None
        The wing's speed away from the station minus the drum's reel-out speed (its swing
        about a suspended control unit) as a state, added to the drum's speed in the
        reel-speed constraint. None (default): a state in reel-speed mode when the setup
        uses the GPS velocity and the system has a control unit (``kcu_mass > 0``); True or
        False forces it (torque mode never carries it: the drum's speed is not an input).
    gps_velocity_bias : bool
        Estimate the GPS velocity's constant offset from the GPS track
        (:mod:`kitewind.estimation.gps_velocity`) and subtract it where it is significant,
        in the setups that use both. The summary reports it either way.
    start_under_tension : bool
        Start the filter at the first moment of the flying part where the tether is under
        at least its median tension (a reel-out), and report the seconds skipped before.
        At a reel-in tension a ground-measured line sags several degrees below the kite,
        so the start-up position from the angles is tens of metres off; under tension the
        line is nearly straight.
    """

    setup: str = "auto"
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
    angle_model: str = "auto"
    force_model: str = "ground"
    all_lines: bool = True
    angle_model_error: float = 0.25
    force_model_error: float | None = None
    tether_drag_normal: bool = True
    angle_model_frozen: bool = True
    line_passes: int = 2
    wind_profile: str = "none"
    line_shear: float | str | None = None
    reference_height: float | None = None
    roughness_length: float = 0.03
    veer: bool = True
    airspeed_scale: bool | None = None
    start_under_tension: bool = True
    gps_velocity_bias: bool = True
    depower_states: bool | None = None
    steering_offset: bool = True
    gravity_roll: float | bool | None = None
    radial_speed_offset: bool | None = None
    low_memory_steps: int = 1_000_000
    smoother_cache_mb: float = 512.0
    keep_filter: bool = True
    scratch_folder: str | Path | None = None
    tuning: Tuning | dict | str | Path | None = None


#: ``force_model_error`` of a setup with a pitot (docs/validation.md, "The ground force's
#: model error"): the model's miss of the ground force, as a share of the weight the line
#: carries (kite, control unit, line).
FORCE_MODEL_ERROR_WITH_PITOT = 1.0

#: The one-wind model's shear of the wind along the line below the kite (``line_shear``).
DEFAULT_LINE_SHEAR = 1.0 / 7.0
#: The range an exponent fitted from the ground anemometer is clipped to: the model's range
#: for its per-step exponent.
LINE_SHEAR_RANGE = (0.0, kite_model.LINE_SHEAR_MAX)


def _line_shear(opts: EstimatorOptions) -> tuple[float | str, str]:
    """The line's shear exponent (or ``"anemometer"``) and where it comes from."""
    value = opts.line_shear
    if value is None:
        return "anemometer", "default"
    if opts.wind_profile != "none":
        raise ConfigurationError(
            "line_shear is the one-wind model's: with a wind profile the line follows the "
            "profile's exponent (leave line_shear unset)")
    if isinstance(value, bool):
        raise ConfigurationError(
            f"line_shear must be an exponent or 'anemometer', got {value!r}")
    if isinstance(value, str):
        if value != "anemometer":
            raise ConfigurationError(
                f"line_shear must be an exponent or 'anemometer', got {value!r}")
        return value, "asked"
    try:
        exponent = float(value)
    except (TypeError, ValueError):
        raise ConfigurationError(
            f"line_shear must be an exponent or 'anemometer', got {value!r}") from None
    if not (math.isfinite(exponent) and 0.0 <= exponent <= 1.0):
        raise ConfigurationError(f"line_shear must lie in [0, 1], got {value!r}")
    return exponent, "given"


def anemometer_line_shear(result: EstimateResult) -> dict | None:
    """The power law through the ground anemometer and an estimate's wind at the kite.

    ``alpha = ln(W / w_a) / ln(z / z_a)``, with ``W`` the mean wind speed of the converged
    samples, ``z`` their geometric-mean height, ``w_a`` the anemometer's mean over the flying
    part (``result.summary["anemometer"]``) and ``z_a`` its height; clipped to
    :data:`LINE_SHEAR_RANGE`. None when the log has no anemometer or nothing converged above
    it. The two means are over different samples (the anemometer's over the whole flying
    part, the kite's over the converged ones): a log whose wind changes while the filter has
    not converged gives them different winds.
    """
    anemometer = result.summary.get("anemometer")
    if not anemometer or not anemometer.get("mean_speed", 0.0) > 0.0:
        return None
    names = list(result.state_names)
    iw, iz = names.index("wind_x"), names.index("position_z")
    ok = np.flatnonzero(np.asarray(result.converged, bool))
    if ok.size == 0:
        return None
    # the three columns first: a long log's states may be a float32 file of many rows
    rows = np.asarray(result.mean[:, [iw, iw + 1, iz]], dtype=float)[ok]
    z_a = float(anemometer["height_m"])
    good = np.isfinite(rows).all(axis=1) & (rows[:, 2] > 2.0 * z_a)
    if not good.any():
        return None
    speed = float(np.mean(np.hypot(rows[good, 0], rows[good, 1])))
    height = float(np.exp(np.mean(np.log(rows[good, 2]))))
    raw = math.log(speed / anemometer["mean_speed"]) / math.log(height / z_a)
    lo, hi = LINE_SHEAR_RANGE
    return {"exponent": float(min(max(raw, lo), hi)), "fitted_exponent": raw,
            "kite_wind_speed": speed, "kite_height_m": height,
            "anemometer_speed": float(anemometer["mean_speed"]), "anemometer_height_m": z_a}


def _radial_speed_offset(opts: EstimatorOptions, used: tuple[str, ...], mode: str,
                         system: System) -> bool:
    """Whether the run carries the ``radial_speed_offset`` state.

    The option, else: in reel-speed mode (where the drum's speed drives the model), with
    the GPS velocity (which observes the state) and a suspended control unit (whose
    pendulum makes the offset: 0.22-0.43 m/s RMS on the rigid-body Kitepower topology,
    0.06 m/s on the EK30 without one; docs/validation.md).
    """
    if mode != "reel-speed":
        return False
    if opts.radial_speed_offset is not None:
        return bool(opts.radial_speed_offset)
    return "gps_velocity_x" in used and float(getattr(system, "kcu_mass", 0.0)) > 0.0


def _force_model_error(opts: EstimatorOptions, used: tuple[str, ...]) -> float:
    """The ground force's model error: the option, else 1 with a pitot and 0 without."""
    if opts.force_model_error is not None:
        value = float(opts.force_model_error)
        if not (math.isfinite(value) and value >= 0):
            raise ConfigurationError(
                f"force_model_error must be finite and >= 0, got {opts.force_model_error!r}")
        return value
    return FORCE_MODEL_ERROR_WITH_PITOT if "airspeed_squared" in used else 0.0


def estimate(log: FlightLog, *, system: System | None = None,
             progress: ProgressCallback | None = None,
             options: EstimatorOptions | None = None, **fields) -> EstimateResult:
    """Estimate kite state, aerodynamic coefficients and wind from a flight log.

    Parameters
    ----------
    log : FlightLog
        The flight log (any reader's output). Not kept: once the filter clock's streams
        are built, a log the caller holds no reference to is let go of.
    system : System, optional
        Kite system; default ``log.system``.
    progress : callable, optional
        ``progress(done, total)``, called once per chunk of filter steps.
    options : EstimatorOptions, optional
        All options at once (default :class:`EstimatorOptions`'s defaults).
    **fields
        Fields of :class:`EstimatorOptions` (over ``options`` when both are given).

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
        opts = replace(options, **fields) if options is not None else EstimatorOptions(**fields)
    except TypeError as exc:
        raise ConfigurationError(str(exc)) from None
    if opts.scratch_folder is not None and not Path(opts.scratch_folder).is_dir():
        raise ConfigurationError(f"scratch_folder {opts.scratch_folder}: no such folder")
    line_shear, line_shear_from = _line_shear(opts)
    system = system or log.system
    site, source, log_format = log.site, log.source, log.format
    tuning = _resolve_tuning(opts.tuning, system)
    started = _time.perf_counter()
    angle_model, angle_source = _angle_model(opts.angle_model, log)
    variables = log_variables(log)
    available = {name for name, has in variables.items() if has}
    selection = resolve_setup(opts.setup, available)
    # the filter clock gets only the streams the run reads (not a ground setup's GPS
    # velocity, pitot or accelerometer, nor the labels)
    wanted = (problem_streams(selection.used) | set(STARTUP_STREAMS) | set(SPAN_STREAMS))
    # the clock of the whole log; then the streams with nothing wanted are let go of (when
    # the caller handed the log over: 165 MiB of a 10-hour day's pitot and accelerometer)
    rate, start, end = clock_rate(log, opts.rate), log.start, log.end
    log = replace(log, streams={k: f for k, f in log.streams.items()
                                if any(c in wanted for c in f.columns)})
    release_freed_memory()  # those, and what reading the log left in the heaps
    timeline = build_timeline(log, rate=rate, start=start, end=end,
                              variables=sorted(wanted & set(variables)))
    # nothing reads the log from here on: let go of it, so that a caller that passed it
    # without keeping it (the CLI) gets its memory back before the filter problem is built
    # (a 10-hour, 100 Hz day: the start-up's peak, docs/performance.md)
    del log
    release_freed_memory()  # and what building the clock left in the heap

    flying = find_flying(timeline, min_force=opts.min_tether_force, min_height=opts.min_height)
    if flying is None:
        raise EstimationError("no flying part found (tension and height never both above the "
                              f"thresholds {opts.min_tether_force:g} N, {opts.min_height:g} m)")
    i0, i1 = flying
    if opts.start_under_tension:
        i0 = start_under_tension(timeline, i0, i1)
    n_total = len(timeline.time)
    seg = slice(i0, i1)
    mode = _winch_mode(opts.winch_mode, timeline)
    want_depower = (opts.depower_states if opts.depower_states is not None
                    else selection.name != "ground")
    depower = timeline.available("depower_input") and bool(want_depower)
    layout = _layout(opts, selection.used, depower=depower,
                     line_states=angle_model == "state",
                     radial=_radial_speed_offset(opts, selection.used, mode, system))
    profile = _profile_settings(opts, timeline, seg)
    anemometer = _anemometer_mean(timeline, seg, site.anemometer_height)
    line_anemometer = (line_shear == "anemometer" and opts.wind_profile == "none"
                       and anemometer is not None)
    # from here on only the filter problem and the start-up read the timeline: let go of
    # the streams they do not (a ground setup's GPS, pitot and accelerometer; 275 MiB on a
    # 10-hour, 100 Hz day, docs/performance.md)
    keep = problem_streams(selection.used) | set(STARTUP_STREAMS)
    timeline = timeline.select(keep)
    release_freed_memory()
    model_options = dict(force_model=opts.force_model, all_lines=opts.all_lines,
                         angle_model_error=opts.angle_model_error,
                         force_model_error=_force_model_error(opts, selection.used),
                         tether_drag_normal=opts.tether_drag_normal,
                         angle_model_frozen=opts.angle_model_frozen,
                         reference_height=profile["reference_height_m"],
                         profile_law=profile["model_law"],
                         roughness_length=opts.roughness_length,
                         line_shear_exponent=(DEFAULT_LINE_SHEAR if line_shear == "anemometer"
                                              else line_shear),
                         line_anemometer_height=(float(site.anemometer_height)
                                                 if line_anemometer else 0.0),
                         gravity_roll=(float(opts.gravity_roll)
                                       if _fixed_gravity_roll(opts) else 0.0))
    # A ground-measured line sags and lags behind the kite. Fed straight into the filter
    # (per sigma point), the line model makes the angles depend on the kite's velocity and
    # the wind; at a reel-in tension that coupling lost the kite on the estimator's own
    # simulated logs. So the line is solved by passes: a chord-model pass, then passes whose
    # angle model is the chord turned by the line's turn computed from the previous pass's
    # smoothed state (an input, with its own uncertainty).
    passes = 1 + (max(int(opts.line_passes), 1) if angle_model == "line-passes" else 0)
    dtype = np.float32 if n_total > opts.low_memory_steps else np.float64
    n = layout.n
    mean = std = fmean = fstd = None
    turn = None
    pass_info = []
    vbias = None
    for k_pass in range(passes):
        model = (angle_model if angle_model != "line-passes"
                 else ("chord" if k_pass == 0 else "given"))
        problem = build_problem(timeline, seg, used=selection.used, mode=mode, system=system,
                                tuning=tuning, layout=layout,
                                model_options={**model_options, "angle_model": model},
                                dtype=dtype,
                                keep=STARTUP_STREAMS if k_pass == passes - 1 else None)
        last = k_pass == passes - 1
        if last:
            # only the start-up reads the timeline from here on: the problem let go of the
            # streams it does not as it was built (they may share memory with the log's;
            # 0.4 GB on a 10-hour, 100 Hz day); and of what building it left in the heap
            timeline = timeline.select(STARTUP_STREAMS)
            release_freed_memory()
        if vbias is None:
            vbias = _gps_velocity_bias(problem)
        if opts.gps_velocity_bias and vbias is not None:
            # the velocity's axes that are measured (a log may lack one)
            cols, axes = problem.positions(spec.Z_GPS_VELOCITY)
            problem.z[:, cols] -= np.asarray(vbias.applied)[axes]
        if turn is not None:
            problem.u[:, kite_model.U_SAG_ELEVATION] = turn[:, 0]
            problem.u[:, kite_model.U_SAG_AZIMUTH] = turn[:, 1]
            problem.u[:, kite_model.U_ANGLE_STD] = turn[:, 2]
        dt = problem.dt
        S0 = np.diag(layout.initial_std())
        if opts.initial_wind is not None:
            wind0 = wind_vector_from(*opts.initial_wind, site.x_axis_azimuth)
            x0 = initial_state(problem.full_z(start_rows(problem)), problem.u, wind=wind0,
                               system=system, dt=dt,
                               layout=layout, p=problem.p)
            init_info = {"method": "given", "speed": opts.initial_wind[0],
                         "direction_deg": math.degrees(opts.initial_wind[1]) % 360.0}
        else:
            x0, init_info = initialise(problem, timeline, seg, system=system,
                                       x_axis_azimuth=site.x_axis_azimuth,
                                       anemometer_height=site.anemometer_height,
                                       init_seconds=opts.init_seconds, S0=S0,
                                       alpha=opts.alpha, beta=opts.beta, kappa=opts.kappa)
        run_opts = opts if last else replace(opts, smooth=True)
        if last:
            # nothing reads the timeline's streams from here on
            timeline = timeline.select(())
            release_freed_memory()
        if mean is None:
            # the passes write their rows straight into the result's arrays (views of the
            # flying part): no second copy of a long log's states. Allocated only now, after
            # the start-up and once the log is let go of (a lower peak).
            # A long log's may live in a file instead (scratch_folder).
            store = _state_store(opts, dtype)
            mean, std = store((n_total, n)), store((n_total, n))
            if opts.smooth and opts.keep_filter:
                fmean, fstd = store((n_total, n)), store((n_total, n))
        out = _run_recovering(x0, S0, problem, opts=run_opts,
                              n_burn=min(int(opts.burn_in_seconds / dt), problem.n_steps - 1),
                              progress=progress if last else None,
                              rows=(mean[seg], std[seg],
                                    fmean[seg] if fmean is not None else None,
                                    fstd[seg] if fstd is not None else None),
                              system=system)
        pass_info.append({"angle_model": model,
                          "mean_nis_per_dof": float(np.nansum(out["nis"])
                                                    / max(int(np.sum(out["dof"])), 1))})
        if not last:
            p_line = kite_model.pack_parameters(system, layout=layout,
                                                **{**model_options, "angle_model": "line"})
            turn = _line_turn(mean[seg], problem.u, p_line)
            bad = ~np.isfinite(turn[:, 0])
            turn[bad] = 0.0
            pass_info[-1]["mean_turn_deg"] = float(np.degrees(np.nanmean(
                np.hypot(turn[:, 0], turn[:, 1]))))

    # the problem's inputs and measurements are not needed past the passes (0.6 GB on a
    # 10-hour, 100 Hz day, alive through the converged flags before)
    used, as_inputs = problem.used, problem.as_inputs
    # the residuals against the noise the filter assumed (a report: it moves nothing)
    fit = sensor_fit(problem, mean[seg], exclude=out["unconverged"])
    del problem, turn
    missed = [f"{name} {f['robust_over_noise']:.1f}" for name, f in fit.items()
              if f["robust_over_noise"] > MISFIT_RATIO]
    if missed:
        warnings.warn(f"the estimate does not follow {len(missed)} of the {len(fit)} channels "
                      "(the residual's spread over the noise the filter assumed, summary "
                      f"'sensor_fit'): {', '.join(missed)}. Check their units and signs, "
                      "the system file and the tuning", KitewindWarning, stacklevel=2)
    nis = np.full(n_total, np.nan)
    dof = np.zeros(n_total, dtype=np.int64)
    nis[seg], dof[seg] = out["nis"], out["dof"]
    flags = dict(speed_std=opts.converged_speed_std, direction_std=opts.converged_direction_std,
                 nis=nis, dof=dof, window=int(round(30.0 * timeline.rate)),
                 downwind_window=int(round(600.0 * timeline.rate)))
    converged = converged_flags(*paged_rows(mean, std), **flags)
    fconverged = None
    if fmean is not None:
        fconverged = converged_flags(*paged_rows(fmean, fstd), **flags)
    for a, b in out["unconverged"]:  # burn-ins, and where a lost filter was restarted
        converged[i0 + a:i0 + b] = False
        if fconverged is not None:
            fconverged[i0 + a:i0 + b] = False

    runtime = _time.perf_counter() - started
    names = spec.CHANNEL_NAMES
    summary = {
        "setup": selection.name,
        "setup_requested": opts.setup,
        "measurements_used": [c for c in selection.used if c in used],
        "measurements_missing": list(selection.missing),
        "used_as_inputs": list(as_inputs),
        "rejected": {nm: int(out["rejected"][j]) for j, nm in enumerate(names) if nm in used},
        "accepted": {nm: int(out["accepted"][j]) for j, nm in enumerate(names) if nm in used},
        "burn_in_s": float(out["n_burn"] * dt),
        "numerics": out["numerics"],
        "restarts": [{"lost": timeline.time[i0 + r["lost"]].isoformat(),
                      "dropped_from": timeline.time[i0 + r["dropped_from"]].isoformat(),
                      "restarted": (timeline.time[i0 + r["restarted"]].isoformat()
                                    if r["restarted"] is not None else None)}
                     for r in out["restarts"]],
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
        "sensor_fit": fit,
        "converged_share": float(converged[seg].mean()),
        "runtime_s": runtime,
        "system": system.name,
        "state_layout": list(layout.names),
        "angle_model": angle_model,
        "angle_source": angle_source,
        "passes": pass_info,
        "force_model": opts.force_model,
        "force_model_error": model_options["force_model_error"],
        "gps_velocity_bias": (None if vbias is None else {
            **vbias.to_dict(), "subtracted": bool(opts.gps_velocity_bias)}),
        "wind_profile": {k: v for k, v in profile.items() if k != "model_law"},
        "line_shear": _line_shear_summary(opts, line_shear, line_shear_from,
                                          line_anemometer),
        "anemometer": anemometer,
        "tuning": tuning.to_dict(),
        "site": site.to_dict(),
        "source": source,
        "log_format": log_format,
        "options": {k: v for k, v in opts.__dict__.items()
                    if k not in ("initial_wind", "tuning", "scratch_folder")},
    }
    result = EstimateResult(time=timeline.time, mean=mean, std=std, nis=nis, dof=dof,
                            converged=converged, x_axis_azimuth=site.x_axis_azimuth,
                            summary=summary, filter_mean=fmean, filter_std=fstd,
                            filter_converged=fconverged, state_names=layout.names,
                            profile=_result_profile(profile))
    if line_anemometer:
        # the per-step law's flight-mean counterpart, for the record
        fit = anemometer_line_shear(result)
        if fit is None:
            summary["line_shear"]["from"] += (" (none here: no converged sample above twice "
                                              "the anemometer's height)")
        else:
            summary["line_shear"].update(fit)
    return result


# --------------------------------------------------------------------------- pieces

#: The timeline streams :func:`estimate` reads itself before the problem is built: the
#: flying part (:data:`~kitewind.estimation.flying.FLYING_STREAMS`), the winch mode, the
#: depower states and the profile's reference height.
SPAN_STREAMS: tuple[str, ...] = (*FLYING_STREAMS, "winch_torque", "tether_reelout_speed",
                                 "tether_length", "depower_input", "gps_position_z",
                                 "tether_elevation")

#: Log metadata values of ``tether_angle_source`` whose angles are chords to the kite.
_CHORD_SOURCES = ("kite-gps", "chord")


ANGLE_MODELS: tuple[str, ...] = ("auto", "chord", "line", "line-passes", "state")


def _angle_model(requested: str, log: FlightLog) -> tuple[str, dict[str, Any]]:
    """The angle model, and where the angles' source came from (the summary's
    ``angle_source``)."""
    if requested not in ANGLE_MODELS:
        raise ConfigurationError(f"angle_model must be one of {', '.join(ANGLE_MODELS)}, "
                                 f"not {requested!r}")
    if requested != "auto":
        return requested, {"from": "angle_model option",
                           "source": log.metadata.get("tether_angle_source")}
    info = angle_source(log)
    return ("chord" if info["source"] in _CHORD_SOURCES else "state"), info


def _layout(opts: EstimatorOptions, used: tuple[str, ...], *, depower: bool,
            line_states: bool = False, radial: bool = False) -> spec.Layout:
    if opts.wind_profile not in ("none", "power", "log"):
        raise ConfigurationError(
            f"wind_profile must be none, power or log, not {opts.wind_profile!r}")
    optional = []
    if opts.wind_profile == "power":
        optional.append("shear_exponent")
    if opts.wind_profile != "none" and opts.veer:
        optional.append("veer")
    pitot = "airspeed_squared" in used
    if pitot and opts.airspeed_scale in (None, True):
        optional.append("airspeed_scale")
    if depower:
        optional += ["c_L_depower", "c_D_depower"]
    if opts.steering_offset:
        optional.append("steering_offset")
    if not _fixed_gravity_roll(opts) and opts.gravity_roll is not False:
        optional.append("gravity_roll")
    if radial:
        optional.append("radial_speed_offset")
    if line_states:
        optional += ["elevation_turn", "azimuth_turn"]
    return spec.Layout(tuple(optional))


def _fixed_gravity_roll(opts: EstimatorOptions) -> bool:
    """Whether ``gravity_roll`` is a fixed fraction (a number) rather than a state."""
    value = opts.gravity_roll
    return value is not None and not isinstance(value, bool)


def _profile_settings(opts: EstimatorOptions, timeline: Timeline, seg: slice) -> dict:
    """Law and reference height of the wind profile (stated in the results)."""
    height = None
    if opts.reference_height is not None:
        if not opts.reference_height > 0:
            raise ConfigurationError("reference_height must be positive")
        height = float(opts.reference_height)
        how = "given"
    else:
        z = None
        if timeline.available("gps_position_z"):
            z = timeline.values["gps_position_z"][seg]
        elif timeline.available("tether_length") and timeline.available("tether_elevation"):
            z = (timeline.values["tether_length"][seg]
                 * np.sin(timeline.values["tether_elevation"][seg]))
        med = float(np.nanmedian(z)) if z is not None and np.isfinite(z).any() else 100.0
        height = max(10.0, 10.0 * round(med / 10.0))
        how = "median kite height of the flying part, rounded to 10 m"
    law = opts.wind_profile
    return {"law": law, "reference_height_m": height, "reference_height_from": how,
            "roughness_length_m": opts.roughness_length if law == "log" else None,
            "veer": bool(opts.veer and law != "none"),
            "model_law": "log" if law == "log" else "power"}


def _anemometer_mean(timeline: Timeline, seg: slice, height: float | None) -> dict | None:
    """The ground anemometer's mean over the flying part, and its height (None without)."""
    name = STARTUP_STREAMS[0]
    if not (height and height > 0.0) or not timeline.available(name):
        return None
    values = np.asarray(timeline.values[name][seg], dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return None
    return {"height_m": float(height), "mean_speed": float(values.mean())}


def _line_shear_summary(opts: EstimatorOptions, line_shear: float | str, how: str,
                        line_anemometer: bool) -> dict:
    """The summary's ``line_shear``: the line's exponent and where it came from."""
    if opts.wind_profile != "none":
        return {"exponent": None, "from": "the wind profile's exponent"}
    if line_anemometer:
        return {"exponent": None, "per_step": True,
                "from": (f"ground anemometer ({how}): at every step the power law through its "
                         f"{ANEMOMETER_WINDOW:g}-s mean and the wind at the kite; the exponent "
                         f"is that law through the flight's means")}
    if line_shear == "anemometer":
        return {"exponent": DEFAULT_LINE_SHEAR,
                "from": "default (1/7): the log has no ground anemometer reading or height"}
    return {"exponent": line_shear, "from": how}


def _result_profile(profile: dict) -> dict | None:
    if profile["law"] == "none":
        return None
    return {"law": profile["law"], "reference_height": profile["reference_height_m"],
            "roughness_length": profile["roughness_length_m"]}


def _resolve_tuning(given: Tuning | dict | str | Path | None, system: System) -> Tuning:
    base = default_tuning(system)
    if given is None:
        return base
    if isinstance(given, Tuning):
        return given
    if isinstance(given, dict):
        return Tuning.from_dict(given, source="tuning option", base=base)
    if isinstance(given, str | Path):
        return load_tuning(given, base=base)
    raise ConfigurationError(f"tuning must be a Tuning, a mapping or a file path, not "
                             f"{type(given).__name__}")


def _run(x0: np.ndarray, S0: np.ndarray, problem: FilterProblem, *, opts: EstimatorOptions,
         n_burn: int, progress: ProgressCallback | None, rows: tuple) -> dict:
    """Burn-in without the innovation gate, then the gated filter (and smoother).

    The start-up state can be far off (the wind is a guess); a gate would then reject the
    very measurements that pull it in, and the filter would run open loop. So the first
    ``n_burn`` steps run ungated, and the gated pass starts from their posterior. The
    burn-in rows keep their forward-filter estimate (they are flagged not converged).

    ``rows`` are ``(mean, std, filter_mean, filter_std)``, arrays of the problem's steps
    (the filtered pair None without smoothing) that the passes write into, in their dtype.
    """
    mean, std, fmean, fstd = rows
    dtype = mean.dtype
    common = problem.filter_kwargs(alpha=opts.alpha, beta=opts.beta, kappa=opts.kappa)
    fx, hx = common.pop("fx"), common.pop("hx")
    u, z = common.pop("u"), common.pop("z").astype(dtype, copy=False)
    rest = {**common, "dtype": dtype}
    smooth = opts.smooth
    N = z.shape[0]
    nis = np.zeros(N)
    dof = np.zeros(N, dtype=np.int64)
    rejected = accepted = None
    numerics = {"skipped_updates": 0, "skipped_predictions": 0, "nonfinite_predictions": 0}
    lost: list[int] = []  # rows where the forward filter's std says it lost the kite
    start = 0
    if n_burn > 0:
        burn = run_filter(fx, hx, x0=x0, S0=S0, u=u[:n_burn + 1], z=_with_empty_last(z, n_burn),
                          gate_probability=None, **rest)
        mean[:n_burn], std[:n_burn] = burn.x[:n_burn], burn.std[:n_burn]
        if fmean is not None:
            fmean[:n_burn], fstd[:n_burn] = burn.x[:n_burn], burn.std[:n_burn]
        nis[:n_burn], dof[:n_burn] = burn.nis[:n_burn], burn.dof[:n_burn]
        rejected, accepted = burn.rejected.copy(), burn.accepted.copy()
        # the last row of the burn-in run has no measurement: its mean and factor are the
        # prediction to step n_burn, the prior of the gated pass
        x0, S0 = burn.x_final, burn.S_final
        _add_numerics(numerics, burn)
        k = recovery.first_lost(burn.std[:n_burn])
        if k is not None:
            lost.append(k)
        start = n_burn

    def into(x_rows: np.ndarray, std_rows: np.ndarray) -> Any:
        def sink(a: int, b: int, x_block: np.ndarray, std_block: np.ndarray) -> None:
            x_rows[start + a:start + b] = x_block
            std_rows[start + a:start + b] = std_block
            release_mapped(x_rows, std_rows)  # rows kept in a file leave memory
        return sink

    def watch(inner: Any) -> Any:
        """A sink of the forward filter's rows that notes where it lost the kite (the
        blocks may come in any order), then hands them on to ``inner``."""
        def sink(a: int, b: int, x_block: np.ndarray, std_block: np.ndarray) -> None:
            k = recovery.first_lost(std_block)
            if k is not None:
                lost.append(start + a + k)
            if inner is not None:
                inner(a, b, x_block, std_block)
        return sink

    if smooth:
        keep = fmean is not None
        cache = (int(max(opts.smoother_cache_mb, 0.0) * 2**20) if dtype == np.float64
                 else 0)  # a long log keeps the memory instead
        # the filtered rows are streamed either way (to be watched), kept only with keep
        main = run_smoother(fx, hx, x0=x0, S0=S0, u=u[start:], z=z[start:],
                            gate_probability=opts.gate_probability, gate_mode=opts.gate_mode,
                            progress=progress, sink=into(mean, std),
                            filter_sink=watch(into(fmean, fstd) if keep else None),
                            return_filter=True, cache_bytes=cache, **rest)
    else:
        main = run_filter(fx, hx, x0=x0, S0=S0, u=u[start:], z=z[start:],
                          gate_probability=opts.gate_probability, gate_mode=opts.gate_mode,
                          progress=progress, sink=watch(into(mean, std)), **rest)
    nis[start:], dof[start:] = main.nis, main.dof
    rejected = main.rejected if rejected is None else rejected + main.rejected
    accepted = main.accepted if accepted is None else accepted + main.accepted
    _add_numerics(numerics, main)
    return {"nis": nis, "dof": dof, "rejected": rejected, "accepted": accepted,
            "n_burn": start, "numerics": numerics, "lost": min(lost) if lost else None}


def _run_recovering(x0: np.ndarray, S0: np.ndarray, problem: FilterProblem, *,
                    opts: EstimatorOptions, n_burn: int, progress: ProgressCallback | None,
                    rows: tuple, system: System) -> dict:
    """:func:`_run`, restarted where the filter lost the kite (:mod:`.recovery`).

    A run that never loses the kite is :func:`_run`'s, to the bit. Where one does (the
    forward filter's position or velocity std runs away), the rows from ``LOST_BEFORE_S``
    before the loss to ``RESTART_AFTER_S`` after it are left without an estimate (NaN, not
    converged), the part before is run again alone (so that the smoother does not carry the
    lost state back into it, and the counts are its own), and a new run starts after the
    gap: kinematics fitted afresh, the slow states from before the loss, the initial
    covariance, a burn-in of ``RESTART_BURN_IN_S`` (the full ``n_burn`` when nothing past
    the part's own burn-in was kept; flagged not converged either way). Up to
    ``MAX_RESTARTS`` times; a part too short to restart in is left without an estimate.

    Returns :func:`_run`'s dict over the whole problem, with ``unconverged`` (the row
    spans to flag: burn-ins and gaps) and ``restarts`` (per restart the rows ``lost``,
    ``dropped_from`` and ``restarted``, None when it did not start again).
    """
    mean, std, fmean, fstd = rows
    N = problem.n_steps
    dt = problem.dt
    back = max(int(round(recovery.LOST_BEFORE_S / dt)), 1)
    after = max(int(round(recovery.RESTART_AFTER_S / dt)), 1)
    short_burn = max(int(round(recovery.RESTART_BURN_IN_S / dt)), 1)
    nis = np.zeros(N)
    dof = np.zeros(N, dtype=np.int64)
    rejected = accepted = None
    numerics = {"skipped_updates": 0, "skipped_predictions": 0, "nonfinite_predictions": 0}
    unconverged: list[tuple[int, int]] = []
    restarts: list[dict] = []
    first_burn = None
    a, piece_x0, piece_S0, burn = 0, x0, S0, n_burn

    def view(r: np.ndarray | None, lo: int, hi: int) -> np.ndarray | None:
        return None if r is None else r[lo:hi]

    while True:
        part = recovery.part(problem, a) if a else problem
        burn = min(burn, part.n_steps - 1)
        out = _run(piece_x0, piece_S0, part, opts=opts, n_burn=burn, progress=progress,
                   rows=tuple(view(r, a, N) for r in rows))
        if first_burn is None:
            first_burn = out["n_burn"]
        lost = out["lost"]
        if lost is None:
            end = N
        else:
            # keep what came before the loss, less the seconds before it; nothing when
            # that is not past the part's own burn-in. What is kept is run again alone:
            # its smoothed rows and its counts are then its own.
            end = a + lost - back if lost - back > burn + 1 else a
            out = None
            if end > a:
                out = _run(piece_x0, piece_S0, recovery.part(part, 0, end - a), opts=opts,
                           n_burn=burn, progress=progress,
                           rows=tuple(view(r, a, end) for r in rows))
        if out is not None:
            k = end - a
            nis[a:end], dof[a:end] = out["nis"][:k], out["dof"][:k]
            rejected = out["rejected"] if rejected is None else rejected + out["rejected"]
            accepted = out["accepted"] if accepted is None else accepted + out["accepted"]
            for key in numerics:
                numerics[key] += out["numerics"][key]
            unconverged.append((a, a + out["n_burn"]))
        if lost is None:
            break
        restart = a + lost + after
        # the slow states from the last row kept (or this part's start when none was)
        slow = (np.asarray((fmean if fmean is not None else mean)[end - 1], dtype=np.float64)
                if end > a else np.asarray(piece_x0, dtype=np.float64))
        next_x0 = None
        if len(restarts) < recovery.MAX_RESTARTS and N - restart > 2 * after:
            try:
                next_x0 = recovery.restart_state(recovery.part(problem, restart), slow,
                                                 system=system, fallback=piece_x0)
            except EstimationError:  # no angles to start from after the loss
                next_x0 = None
        # no estimate in the gap, or to the end without a restart (a restarted run writes
        # over the rest)
        gap_end = restart if next_x0 is not None else N
        for r in rows:
            if r is not None:
                r[end:gap_end] = np.nan
                release_mapped(r)
        nis[end:N], dof[end:N] = np.nan, 0
        unconverged.append((end, gap_end))
        restarts.append({"lost": a + lost, "dropped_from": end,
                         "restarted": restart if next_x0 is not None else None})
        if next_x0 is None:
            break
        # a short burn-in when the slow states come from a run that had settled; the
        # part's own when nothing past its burn-in was kept (a loss within it)
        burn = short_burn if end > a else burn
        a, piece_x0, piece_S0 = restart, next_x0, S0
    return {"nis": nis, "dof": dof,
            "rejected": rejected if rejected is not None else np.zeros(len(problem.Rs),
                                                                       dtype=np.int64),
            "accepted": accepted if accepted is not None else np.zeros(len(problem.Rs),
                                                                       dtype=np.int64),
            "n_burn": first_burn, "numerics": numerics, "unconverged": unconverged,
            "restarts": restarts}


def _line_turn(x: np.ndarray, u: np.ndarray, p: np.ndarray, *,
               block: int = 65536) -> np.ndarray:
    """:func:`kitewind.model.line_turn` of every row, block by block in float64 (a long
    log's states and inputs are float32; a whole float64 copy of them would be 0.7 GB on a
    10-hour, 100 Hz day). The turn is row by row, so the blocks give the same rows."""
    out = np.empty((x.shape[0], 3))
    for a in range(0, x.shape[0], block):
        b = min(a + block, x.shape[0])
        out[a:b] = kite_model.line_turn(np.ascontiguousarray(x[a:b], dtype=np.float64),
                                        np.ascontiguousarray(u[a:b], dtype=np.float64), p)
    return out


def _state_store(opts: EstimatorOptions, dtype: Any) -> Callable[[tuple[int, int]], np.ndarray]:
    """How the result's state arrays are made: NaN-filled, in memory or (a long log's, with a
    ``scratch_folder``) in a file."""
    folder = opts.scratch_folder
    if folder is None or np.dtype(dtype) != np.float32:
        return lambda shape: np.full(shape, np.nan, dtype=dtype)
    return lambda shape: scratch_array(shape, dtype, folder)


def _gps_velocity_bias(problem: FilterProblem) -> VelocityBias | None:
    """The GPS velocity's offset from the track on the filter clock (None when the setup
    does not use both)."""
    if not {"gps_position_x", "gps_velocity_x"} <= set(problem.used):
        return None
    return velocity_bias(problem.channel(spec.Z_GPS_POSITION),
                         problem.channel(spec.Z_GPS_VELOCITY),
                         problem.dt)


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
