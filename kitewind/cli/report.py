"""``kitewind report RESULT [--lidar FILE ...] -o OUT.html``: the wind-assessment report."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ._common import check_choice, command_line, handle_errors, parse_heights, progress_bar

#: Lidar formats --lidar-format accepts (kitewind.data_formats.lidar readers).
#: Kept literal so that ``kitewind --help`` imports no reader; a test checks it against the
#: readers' registry.
LIDAR_FORMATS: tuple[str, ...] = (
    "windcube_sta", "windcube_rtd", "windcube_v1_sta", "zephir_csv", "lidar_in_log",
    "tidy_csv",
)


@handle_errors
def command(
    ctx: typer.Context,
    result: Annotated[
        Path,
        typer.Argument(
            metavar="RESULT",
            help="Estimator results table (.parquet or .csv) written by kitewind estimate; "
            "its <name>.json summary beside it is read if present.",
            show_default=False,
        ),
    ],
    output: Annotated[
        Path,
        typer.Option("-o", "--output", metavar="OUT.html",
                     help="HTML report to write (one self-contained file)."),
    ],
    lidar: Annotated[
        list[Path] | None,
        typer.Option(
            "--lidar",
            metavar="FILE",
            help="Lidar file to compare with (WINDCUBE .sta/.rtd, ZephIR CSV, tidy CSV, "
            "flight-log CSV with WINDCUBE columns); repeat for consecutive files. Without "
            "it the report is the wind at altitude from the estimate alone, not graded.",
        ),
    ] = None,
    pdf: Annotated[Path | None, typer.Option("--pdf", metavar="PDF",
                                             help="Also write the report as PDF (A4).")] = None,
    json: Annotated[Path | None, typer.Option("--json", metavar="JSON",
                                              help="Also write the KPIs as JSON.")] = None,
    csv: Annotated[
        Path | None,
        typer.Option("--csv", metavar="CSV",
                     help="Also write the ten-minute windows as CSV (per-height values in "
                     "<stem>_per_height.csv beside it)."),
    ] = None,
    log: Annotated[
        Path | None,
        typer.Option("--log", metavar="LOG",
                     help="The flight log the estimate came from, hashed in the provenance "
                     "block; default: the log recorded in the summary, if it still exists."),
    ] = None,
    title: Annotated[str | None, typer.Option("--title", metavar="TEXT",
                                              help="Report title; default from the site.")] = None,
    min_windows: Annotated[
        int,
        typer.Option("--min-windows", min=1, metavar="N",
                     help="Ten-minute windows needed for an RP18 grade; fewer give "
                     "'insufficient data' and the KPIs are marked indicative."),
    ] = 18,
    heights: Annotated[
        str | None,
        typer.Option("--heights", metavar="M,M,...",
                     help="Heights to report without a lidar, in metres (default: a round "
                     "grid over the kite's 5-95 % height range)."),
    ] = None,
    height_offset: Annotated[
        float,
        typer.Option("--height-offset", metavar="M",
                     help="Add to the lidar heights, in metres (installation offset not in "
                     "the file)."),
    ] = 0.0,
    lidar_format: Annotated[
        str | None,
        typer.Option("--lidar-format", metavar="|".join(LIDAR_FORMATS),
                     help="Force the lidar format instead of detecting it."),
    ] = None,
    coverage: Annotated[
        float,
        typer.Option("--coverage", min=0.0, max=1.0, metavar="SHARE",
                     help="Minimum share of a ten-minute window with converged estimates."),
    ] = 0.8,
    band: Annotated[
        float,
        typer.Option("--band", min=0.0, metavar="M",
                     help="Half-width of the height band around each height, metres."),
    ] = 10.0,
    air_density: Annotated[
        float | None,
        typer.Option("--air-density", min=0.5, max=1.6, metavar="KG_M3",
                     help="Air density for the power density [kg/m^3]; default: from the "
                     "lidar's temperature and pressure, else 1.225."),
    ] = None,
) -> None:
    """Ten-minute wind at altitude from an estimate, compared with a lidar when given.

    Writes a self-contained HTML report (and optionally PDF, KPI JSON and window CSV):
    ten-minute wind profiles, wind by height with uncertainty, shear, power density, data
    availability, time series, wind rose, provenance and limitations. With --lidar also the
    RP18 KPIs per height, graded only from --min-windows valid windows. Every output path is
    checked before the work; a lidar that does not overlap the estimate in time is an error.
    """
    from ..reports.build import build_report
    from ..reports.comparison import ComparisonSettings

    check_choice("--lidar-format", lidar_format, LIDAR_FORMATS)
    settings = ComparisonSettings(
        coverage_threshold=coverage,
        height_band=band,
        min_windows=min_windows,
        heights=parse_heights(heights),
        air_density=air_density,
    )
    with progress_bar("report") as progress:
        result_ = build_report(
            result,
            lidar or None,
            html=output,
            pdf=pdf,
            json=json,
            csv=csv,
            title=title,
            height_offset=height_offset,
            settings=settings,
            lidar_format=lidar_format,
            log=log,
            command_line=command_line(ctx, "report"),
            progress=progress,
        )
    comp = result_.comparison
    grade, reason = comp.grade
    written = ", ".join(str(p) for p in (result_.html, result_.pdf, result_.json, result_.csv) if p)
    typer.echo(
        f"{comp.n_valid} of {len(comp.windows)} ten-minute windows valid; {reason}; "
        f"wrote {written}"
    )
