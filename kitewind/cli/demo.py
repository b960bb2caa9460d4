"""``kitewind demo``: the whole product on a simulated flight, nothing to download."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ._common import handle_errors, progress_bar


@handle_errors
def command(
    output: Annotated[Path, typer.Option("-o", "--output", help="Output folder.")] =
        Path("kitewind-demo"),
    duration: Annotated[float, typer.Option(min=600.0, help="Simulated flight time [s].")] =
        1800.0,
    seed: Annotated[int, typer.Option(help="Seed of turbulence and noise.")] = 0,
    fidelity: Annotated[str, typer.Option(help="Simulator: rigid or point.")] = "rigid",
    setup: Annotated[str, typer.Option(help="Sensor setup: ground, airborne or gps.")] =
        "ground",
) -> None:
    """Simulate a pumping flight with a lidar at several heights, estimate the wind
    (smoothed), build the HTML and PDF reports, and print the headline figures: ten-minute
    wind speed [m/s] and direction [deg] error against the lidar."""
    from ..studies.demo import run_demo

    typer.echo(f"kitewind demo: simulating {duration / 60:.0f} min ({fidelity} fidelity), "
               f"estimating ({setup} setup, smoothed), reporting ...", err=True)
    with progress_bar("demo") as progress:
        res = run_demo(output, duration=duration, seed=seed, fidelity=fidelity, setup=setup,
                       progress=progress)
    h = res.headline
    typer.echo(f"report:   {res.files['html']}")
    typer.echo(f"pdf:      {res.files['pdf']}")
    typer.echo(f"kpis:     {res.files['json']}")
    typer.echo(f"estimate: {res.files['estimate']}   log: {res.files['log']}   "
               f"lidar: {res.files['lidar']}")
    typer.echo(f"ten-minute means vs lidar at kite height ({h['lidar_windows']} windows): "
               f"speed bias {h['speed_bias_vs_lidar']:+.2f} m/s, RMSE "
               f"{h['speed_rmse_vs_lidar']:.2f} m/s; direction bias "
               f"{h['direction_bias_vs_lidar']:+.1f} deg, RMSE "
               f"{h['direction_rmse_vs_lidar']:.1f} deg; RP18 grade: {h['grade']}")
    mx = h["ten_minute_max_speed_error_vs_truth"]
    md = h["ten_minute_max_direction_error_vs_truth"]
    if mx is not None:
        typer.echo(f"vs simulation truth: largest ten-minute error {mx:.2f} m/s, {md:.1f} deg")
    typer.echo("accuracy by setup and simulator fidelity, and what limits it: docs/validation.md")
    t = res.timings
    typer.echo(f"time: simulate {t['simulate']:.0f} s, estimate {t['estimate']:.0f} s, "
               f"report {t['report']:.0f} s")
