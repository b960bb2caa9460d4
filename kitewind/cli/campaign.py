"""``kitewind campaign FOLDER_OR_CAMPAIGN.yaml -o OUT``: many flights, one pooled report."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from ._common import check_choice, command_line, fail, handle_errors, progress_bar

SETUPS: tuple[str, ...] = ("auto", "ground", "airborne", "gps")


@handle_errors
def command(
    ctx: typer.Context,
    source: Annotated[str, typer.Argument(
        metavar="FOLDER_OR_CAMPAIGN.yaml",
        help="Folder with flight logs and lidar files (searched recursively), or a campaign "
             "YAML file listing them with per-flight overrides (docs/campaigns.md). A path "
             "or an fsspec URL (file://, s3://, gs://).", show_default=False)],
    output: Annotated[str, typer.Option(
        "-o", "--output", metavar="OUT",
        help="Output folder (path or fsspec URL): results/flight=NAME/ Parquet dataset, "
             "campaign.json, report.html/.pdf, kpis.json, windows.csv. A re-run reuses "
             "every flight whose inputs and settings are unchanged.")],
    workers: Annotated[int, typer.Option(
        min=1, metavar="N", help="Worker processes of the local Dask cluster (one flight each at a "
                    "time).")] = 2,
    scheduler: Annotated[str | None, typer.Option(
        metavar="ADDRESS",
        help="Use a running Dask scheduler, e.g. tcp://10.0.0.5:8786, instead of a local "
             "cluster; its workers must reach FOLDER and OUT.")] = None,
    setup: Annotated[str | None, typer.Option(
        metavar="auto|ground|airborne|gps",
        help="Sensor setup for every flight without its own; default auto: the richest "
             "each log has sensors for.")] = None,
    system: Annotated[str | None, typer.Option(
        metavar="PRESET_OR_FILE",
        help="System preset (ek30, kitepower-v3) or file for every flight without its own; "
             "default: each log's.")] = None,
    rate: Annotated[float | None, typer.Option(
        min=0.1, metavar="HZ",
        help="Filter rate [Hz] for every flight without its own; default: each log's "
             "fastest ground stream.")] = None,
    min_windows: Annotated[int | None, typer.Option(
        min=1, metavar="N",
        help="Valid ten-minute windows of all flights an RP18 grade needs; fewer are graded "
             "'insufficient data' (default 18, or the campaign file's report.min_windows)."
    )] = None,
    dashboard: Annotated[bool, typer.Option(
        "--dashboard", help="Start the Dask dashboard and print its address.")] = False,
    retry_failed: Annotated[bool, typer.Option(
        "--retry-failed", help="Also re-run flights that failed before on unchanged "
                               "input.")] = False,
    report: Annotated[bool, typer.Option(
        "--report/--no-report", help="Write the pooled campaign report (--no-report: only "
                                     "the per-flight results).")] = True,
) -> None:
    """Estimate every flight of a campaign on Dask and write one pooled site-assessment report.

    Pairs lidar files with flights by time overlap, runs one task per flight,
    assesses each flight as `kitewind report` does and pools them into one report:
    RP18 KPIs per height graded from --min-windows windows of all flights, wind
    by height, shear, power density, availability, a table of flights, KPIs per
    wind-speed bin, availability per flight and height. Writes OUT/campaign.json
    with every input's SHA-256, status and timings. Exit code 1 when any flight
    failed.
    """
    check_choice("--setup", setup, SETUPS)
    try:
        import distributed  # noqa: F401 - checked here for a clear message
        import fsspec  # noqa: F401
    except ImportError as exc:
        raise fail(f"kitewind campaign needs {exc.name}: "
                   "python3 -m pip install 'kitewind[campaign]'") from None
    from ..campaigns import load_campaign, run_campaign
    from ..campaigns.storage import canonical

    out = canonical(output)
    campaign = load_campaign(source, setup=setup, system=system, rate=rate,
                             min_windows=min_windows, exclude=(out,))
    typer.echo(f"campaign {campaign.name!r}: {len(campaign.flights)} flight(s), "
               f"{len(campaign.lidar)} lidar file(s)", err=True)

    def on_cluster(info: dict) -> None:
        where = ("local cluster" if info["cluster"] == "local" else "scheduler")
        typer.echo(f"dask: {where} {info['scheduler']}, {info['workers']} worker(s)", err=True)
        if dashboard:
            link = info["dashboard"] or "not available (pip install bokeh)"
            typer.echo(f"dask dashboard: {link}", err=True)

    with progress_bar("flights") as progress:
        result = run_campaign(campaign, out, workers=workers, scheduler=scheduler,
                              dashboard=dashboard, progress=progress, on_cluster=on_cluster,
                              retry_failed=retry_failed, report=report,
                              command_line=command_line(ctx, "campaign"))
    for f in result.flights:
        line = f"{f['status']:8s} {f['name']}"
        if f.get("reason"):
            line += f": {f['reason']}"
        typer.echo(line, err=True)
    rep = result.report
    for w in rep.get("warnings", []):
        typer.echo(f"kitewind: warning: {w}", err=True)
    summary = result.document["summary"]
    at = rep.get("at_kite_height") or {}
    if rep.get("grade"):
        typer.echo(f"campaign report: {rep['grade']} ({rep.get('grade_reason')})", err=True)
    typer.echo(json.dumps({
        "output": result.out, "flights": summary["flights"], "ok": summary["ok"],
        "failed": summary["failed"], "skipped": summary["skipped"],
        "failed_flights": [f["name"] for f in result.failed],
        "windows": rep.get("windows"), "pooled_kpis_at_kite_height": at or None,
        "report": sorted(rep.get("files", {}).values()),
        "wall_s": round(result.document["run"]["wall_s"], 2),
    }, indent=2))
    if result.exit_code:
        raise typer.Exit(code=1)
