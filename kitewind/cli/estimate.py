"""``kitewind estimate``: run the estimator on a flight log."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from ._common import check_choice, handle_errors, progress_bar


@handle_errors
def command(
    log: Annotated[Path, typer.Argument(metavar="LOG",
                                        help="Flight log (MCAP, kitewind CSV, Kitepower CSV "
                                             "file or folder).", show_default=False)],
    output: Annotated[Path, typer.Option("-o", "--output", metavar="OUT",
                                         help="Results file, .parquet or .csv; a JSON summary "
                                              "is written beside it.")],
    setup: Annotated[str, typer.Option(
        metavar="auto|ground|airborne|gps",
        help="Sensor setup: ground (tether length, angles, force), airborne (+ acceleration, "
             "airspeed), gps (+ GPS position, velocity); auto: the richest the log has "
             "sensors for (printed).")] = "auto",
    smooth: Annotated[bool, typer.Option("--smooth/--no-smooth",
                                         help="Run the RTS smoother after the filter.")] = True,
    system: Annotated[str | None, typer.Option(metavar="PRESET_OR_FILE",
                                               help="System preset (ek30, kitepower-v3) or "
                                                    "YAML/JSON file; default: the log's.")] = None,
    rate: Annotated[float | None, typer.Option(metavar="HZ",
                                               help="Filter rate [Hz]; default: the fastest "
                                                    "ground stream.")] = None,
    winch_mode: Annotated[str, typer.Option(
        metavar="auto|torque|reel-speed",
        help="Winch model: torque (the log has the drum's braking torque), reel-speed (the "
             "measured reel-out speed is an input) or auto (torque when logged).")] = "auto",
    log_format: Annotated[str | None, typer.Option(
        "--format", metavar="FORMAT",
        help="Force the log format: kitewind-mcap, kitewind-csv or kitepower-csv (default: "
             "detect).")] = None,
    wind_profile: Annotated[str, typer.Option(
        "--wind-profile", metavar="none|power|log",
        help="Wind model: one wind for the whole tether sphere (none), or a profile with "
             "the speed and direction at a reference height, an estimated shear exponent "
             "(power) and veer; log: a log law with --roughness-length.")] = "none",
    reference_height: Annotated[float | None, typer.Option(
        "--reference-height", metavar="M", min=1.0,
        help="Reference height of the profile [m]; default the median kite height.")] = None,
    roughness_length: Annotated[float, typer.Option(
        "--roughness-length", metavar="M", min=1e-5,
        help="Roughness length z0 of the log-law profile [m].")] = 0.03,
    tuning: Annotated[Path | None, typer.Option(
        "--tuning", metavar="FILE",
        help="Filter tuning (process and sensor noise) YAML/JSON file; default the system "
             "preset's, or for another system its topology's (with a suspended control unit "
             "the Kitepower preset's; keys: kitewind.estimation.tuning).")] = None,
    angle_model: Annotated[str, typer.Option(
        "--angle-model", metavar="auto|chord|state|line",
        help="Model of the tether angles: auto (default) picks by the log's angle source: "
             "chord (the straight line to the kite; right for angles from the kite GPS) or "
             "state (the sagging, lagging line at a ground sensor, its turn from the chord "
             "as two states); line: the quasi-static line per sigma point, experimental "
             "(docs/validation.md).")] = "auto",
    airspeed_scale: Annotated[bool, typer.Option(
        "--airspeed-scale/--no-airspeed-scale",
        help="Estimate the pitot's scale factor (reading over true airspeed) whenever the "
             "setup uses the pitot.")] = True,
    gravity_roll: Annotated[bool, typer.Option(
        "--gravity-roll/--no-gravity-roll",
        help="Estimate the wing's passive roll in its bridle (the share of its weight "
             "along the span its lift carries; docs/validation.md).")] = True,
    gps_velocity_bias: Annotated[bool, typer.Option(
        "--gps-velocity-bias/--no-gps-velocity-bias",
        help="Subtract the GPS velocity's constant offset from the GPS track where it is "
             "significant (gps setup; the summary reports it either way; "
             "docs/validation.md).")] = True,
    line_shear: Annotated[str | None, typer.Option(
        "--line-shear", metavar="ALPHA|anemometer",
        help="One-wind model: the power-law exponent of the wind along the line below the "
             "kite. Default 'anemometer': at every step the power law through the ground "
             "anemometer (its 2-min mean) and the wind at the kite; 1/7 = 0.143 when the "
             "log has no anemometer. A line seen at a ground angle sensor turns with its "
             "drag, so there it moves the wind (docs/validation.md, items 15 and 22).")] = None,
    force_model_error: Annotated[float | None, typer.Option(
        "--force-model-error", metavar="K", min=0.0,
        help="What the model misses of the ground force, as a share of the weight the line "
             "carries (kite, control unit, line), added to the force sensor's noise; "
             "default 1 with a pitot (airborne, gps), 0 in the ground setup "
             "(docs/validation.md).")] = None,
) -> None:
    """Estimate kite state, aerodynamic coefficients and the wind at the kite.

    Writes positions [m], velocities [m/s], accelerations [m/s^2] in the ground frame,
    wind speed [m/s] and direction [deg, FROM, clockwise from north], c_L, c_D, c_u with
    standard deviations, NIS and a converged flag per step (docs/results-format.md).
    """
    from ..data_formats import load_system, read_log
    from ..estimation import estimate
    from ..estimation.estimator import EstimatorOptions
    from ..exceptions import ConfigurationError

    check_choice("--setup", setup, ("auto", "ground", "airborne", "gps"))
    check_choice("--winch-mode", winch_mode, ("auto", "torque", "reel-speed"))
    check_choice("--wind-profile", wind_profile, ("none", "power", "log"))
    check_choice("--angle-model", angle_model, ("chord", "auto", "state", "line"))
    line_shear_value: float | str | None = line_shear
    if line_shear is not None and line_shear != "anemometer":
        try:
            line_shear_value = float(line_shear)
        except ValueError:
            raise ConfigurationError(f"--line-shear must be an exponent or 'anemometer', "
                                     f"got {line_shear!r}") from None
    if tuning is not None and not tuning.exists():
        raise ConfigurationError(f"{tuning}: no such tuning file")
    if output.suffix.lower() not in (".parquet", ".csv"):
        raise ConfigurationError(f"{output}: results are written as .parquet or .csv")
    if not output.parent.is_dir():
        raise ConfigurationError(f"{output.parent}: output folder does not exist")
    if log_format is None and log.is_file():
        from ..data_formats import detect_kinds, unknown_file_error

        log_kind, lidar_kind = detect_kinds(log)
        if log_kind is None and lidar_kind is not None:
            raise ConfigurationError(f"{log}: this is a lidar file ({lidar_kind}), not a flight "
                                     "log; lidar files go to kitewind report --lidar")
        if log_kind is None:
            raise unknown_file_error(log)
    from ..estimation._compile import compile_in_background, kernels_cached

    # the kernels compile in a second process while the log is read and the model compiles
    # here (docs/performance.md); said once the log has read (a bad log is one error line)
    compiling = not kernels_cached()
    if compiling:
        compile_in_background()
    flight = read_log(log, format=log_format)
    sys_obj = load_system(system) if system else None
    if compiling:
        typer.echo("compiling kernels, first run only (15-30 s)", err=True)
    # hand the log over without keeping a reference here: estimate() lets go of its
    # streams before the filter runs (a 10-hour, 100 Hz day: peak RSS 3.42 -> 2.93 GB,
    # docs/performance.md)
    logs = [flight]
    del flight
    options = EstimatorOptions(setup=setup, smooth=smooth, rate=rate, winch_mode=winch_mode,
                               wind_profile=wind_profile, reference_height=reference_height,
                               roughness_length=roughness_length, tuning=tuning,
                               angle_model=angle_model,
                               airspeed_scale=None if airspeed_scale else False,
                               gravity_roll=None if gravity_roll else False,
                               force_model_error=force_model_error,
                               line_shear=line_shear_value,
                               gps_velocity_bias=gps_velocity_bias,
                               keep_filter=False,  # only the smoothed table is written
                               # a long log's states wait for the writer in a file there
                               scratch_folder=output.parent)
    with progress_bar("estimating") as progress:
        # three keywords: a call with many keywords is compiled with its arguments packed
        # in a tuple that holds the log for the whole run
        result = estimate(logs.pop(), system=sys_obj, progress=progress, options=options)
    paths = result.write(output)
    s = result.summary
    typer.echo(json.dumps({
        "output": str(paths[0]), "summary": str(paths[1]), "setup": s["setup"],
        "setup_requested": s["setup_requested"],
        "measurements_used": s["measurements_used"], "steps": s["steps"],
        "converged_share": round(s["converged_share"], 3),
        "runtime_s": round(s["runtime_s"], 2),
        "state_layout": s["state_layout"][14:],
        "wind_profile": s["wind_profile"],
        "line_shear": {k: s["line_shear"][k] for k in ("exponent", "from")},
        # the residual's RMS over the filter's noise per channel (the summary has more)
        "sensor_fit_rms_over_noise": {k: round(v["rms_over_noise"], 2)
                                      for k, v in s.get("sensor_fit", {}).items()},
        **({"gps_velocity_bias": s["gps_velocity_bias"]}
           if s.get("gps_velocity_bias") is not None else {}),
        **({"restarts": s["restarts"]} if s.get("restarts") else {}),
    }, indent=2))
    for r in s.get("restarts", ()):
        typer.echo(f"warning: the filter lost the kite at {r['lost']}; no estimate from "
                   f"{r['dropped_from']}"
                   + (f", started again at {r['restarted']}" if r["restarted"]
                      else " to the end"), err=True)
