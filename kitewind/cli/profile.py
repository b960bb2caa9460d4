"""``kitewind profile``: ten-minute wind profiles from an estimate's profile states."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from ._common import handle_errors, parse_heights


@handle_errors
def command(
    result: Annotated[Path, typer.Argument(metavar="RESULT", show_default=False,
                                           help="Results file of kitewind estimate "
                                                "--wind-profile power|log.")],
    heights: Annotated[str | None, typer.Option(
        "--heights", metavar="H1,H2,...",
        help="Heights above the ground station [m]; default every 20 m across the kite's "
             "swept range.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    csv: Annotated[Path | None, typer.Option(
        "--csv", metavar="OUT.csv", help="Also write the table as CSV.")] = None,
) -> None:
    """Ten-minute wind profiles (speed [m/s], direction FROM [deg]) at chosen heights, with
    the uncertainty propagated from the estimator's state covariance. Heights outside the
    kite's swept range in a window (5-95 % of its heights) are extrapolations and marked."""
    from ..data_formats.results import jsonable, read_results
    from ..reports.profile import profile_windows

    hs = parse_heights(heights)
    if csv is not None and not csv.parent.exists():
        from ..exceptions import ConfigurationError

        raise ConfigurationError(f"{csv}: output folder {csv.parent} does not exist")
    frame, summary = read_results(result)
    table = profile_windows(frame, summary, heights=hs)
    info = summary.get("wind_profile", {})
    if csv is not None:
        out = table.copy()
        for c in ("interval_start", "interval_end"):
            out[c] = out[c].dt.strftime("%Y-%m-%dT%H:%M:%SZ")
        out.to_csv(csv, index=False, float_format="%.4g")
    if as_json:
        rows = table.assign(interval_start=table["interval_start"].astype(str),
                            interval_end=table["interval_end"].astype(str))
        typer.echo(json.dumps(jsonable({"wind_profile": info,
                                        "rows": rows.to_dict(orient="records")}),
                              indent=2, allow_nan=False))
        return
    if table.empty:
        typer.echo("no ten-minute window with 80 % converged samples")
        return
    typer.echo(f"profile law {info.get('law')}, reference height "
               f"{info.get('reference_height_m')} m; +- one standard deviation; "
               "* = outside the kite's swept range")
    for start, g in table.groupby("interval_start"):
        typer.echo(f"{start:%Y-%m-%d %H:%M}Z  shear exponent {g['shear_exponent'].iloc[0]:.3f}"
                   f", veer {g['veer'].iloc[0]:+.1f} deg/100 m")
        for _, r in g.iterrows():
            mark = " " if r["in_swept_range"] else "*"
            typer.echo(f"  {r['height']:6.0f} m{mark} {r['wind_speed']:6.2f} +- "
                       f"{r['wind_speed_std']:.2f} m/s  {r['wind_direction']:6.1f} +- "
                       f"{r['wind_direction_std']:.1f} deg")
