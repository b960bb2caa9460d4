"""``kitewind demo``: the whole product on a simulated flight, nothing to download."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ._common import check_choice, handle_errors


@handle_errors
def command(
    output: Annotated[Path, typer.Option("-o", "--output", metavar="DIR",
                                         help="Output folder (created).")] = Path("kitewind-demo"),
    duration: Annotated[float, typer.Option(min=600.0, metavar="S",
                                            help="Simulated flight time [s].")] = 1800.0,
    seed: Annotated[int, typer.Option(help="Seed of turbulence and noise.")] = 0,
    fidelity: Annotated[str, typer.Option(
        metavar="rigid|point",
        help="Simulator: rigid (rigid-body kite, three tethers, drums) or point (point-mass "
             "model).")] = "rigid",
    setup: Annotated[str, typer.Option(
        metavar="ground|airborne|gps",
        help="Sensor setup of the estimate.")] = "ground",
    scenario: Annotated[str, typer.Option(
        metavar="steady|step|shear|day",
        help="Simulated wind (see kitewind simulate --help).")] = "shear",
    wind_profile: Annotated[str, typer.Option(
        metavar="power|log|none",
        help="The estimate's wind: a profile with shear and veer states (the demo flies a "
             "sheared, veering wind), or none: one wind for the tether sphere, "
             "kitewind estimate's default.")] = "power",
) -> None:
    """Simulate a pumping flight with a lidar at several heights, estimate the wind
    (smoothed), build the HTML and PDF reports, and print the headline: ten-minute wind
    speed [m/s] and direction [deg] error against the lidar with the grade the window count
    allows (an RP18 grade needs 18 ten-minute windows, three hours)."""
    from ..studies.demo import run_demo

    check_choice("--fidelity", fidelity, ("rigid", "point"))
    check_choice("--setup", setup, ("ground", "airborne", "gps"))
    check_choice("--scenario", scenario, ("steady", "step", "shear", "day"))
    check_choice("--wind-profile", wind_profile, ("power", "log", "none"))

    typer.echo(f"kitewind demo -> {output}/")
    args = ["kitewind", "demo", "-o", str(output), "--duration", f"{duration:g}", "--seed",
            str(seed), "--fidelity", fidelity, "--setup", setup, "--scenario", scenario,
            "--wind-profile", wind_profile]
    res = run_demo(output, duration=duration, seed=seed, fidelity=fidelity, setup=setup,
                   scenario=scenario, wind_profile=wind_profile,
                   stage=lambda line: typer.echo(f"  {line}"),
                   command_line=" ".join(args))
    h = res.headline
    n = h["lidar_windows"]
    accuracy = (f"speed bias {h['speed_bias_vs_lidar']:+.2f} m/s, RMSE "
                f"{h['speed_rmse_vs_lidar']:.2f} m/s; direction bias "
                f"{h['direction_bias_vs_lidar']:+.1f} deg, RMSE "
                f"{h['direction_rmse_vs_lidar']:.1f} deg")
    typer.echo(f"headline: ten-minute means vs lidar at kite height ({n} window"
               f"{'s' if n != 1 else ''}): {accuracy}")
    if h["grade"] == "insufficient data":
        typer.echo(f"grade:    insufficient data for an RP18 grade ({h['valid_windows']} "
                   f"ten-minute windows, {h['min_windows']} needed); a site assessment pools "
                   "many flights: see kitewind campaign --help and docs/campaigns.md")
    else:
        typer.echo(f"grade:    {h['grade_reason']}")
    typer.echo(f"open:     {res.files['html']}  (PDF: {res.files['pdf']})")
    typer.echo("accuracy by setup and simulator fidelity, and what limits it: docs/validation.md")
