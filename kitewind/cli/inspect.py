"""``kitewind inspect LOG``: what is in a flight log."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Any

import typer

from ._common import handle_errors

#: A gap is a step longer than this many nominal sample periods.
GAP_FACTOR: float = 2.0


def summarize(log: Any) -> dict[str, Any]:
    """Plain-data summary of a :class:`~kitewind.data_formats.FlightLog` (for text and JSON).

    Per stream: nominal rate [Hz], sample count, first/last sample [UTC], gaps (steps longer
    than :data:`GAP_FACTOR` nominal periods: count and longest [s]) and the NaN share of each
    variable [-]; ``tether_angles``: where the tether angles come from
    (:func:`kitewind.estimation.angle_source.angle_source`).
    """
    import numpy as np

    from ..data_formats._streams import median_period, time_ns
    from ..estimation.angle_source import angle_source

    streams = {}
    for name, frame in log.streams.items():
        period = median_period(frame.index)
        entry: dict[str, Any] = {
            "samples": len(frame),
            "rate_hz": round(1.0 / period, 6) if math.isfinite(period) and period > 0 else None,
            "start": frame.index[0].isoformat() if len(frame) else None,
            "end": frame.index[-1].isoformat() if len(frame) else None,
        }
        if len(frame) > 1 and math.isfinite(period) and period > 0:
            d = np.diff(time_ns(frame.index)) / 1e9
            gaps = d[d > GAP_FACTOR * period]
            entry["gaps"] = {"count": int(len(gaps)),
                             "longest_s": float(gaps.max()) if len(gaps) else 0.0}
        else:
            entry["gaps"] = {"count": 0, "longest_s": 0.0}
        entry["nan_share"] = {
            c: round(float(frame[c].isna().mean()), 6) if len(frame) else 0.0
            for c in frame.columns
        }
        streams[name] = entry
    nonempty = any(len(f) for f in log.streams.values())
    summary: dict[str, Any] = {
        "source": log.source,
        "format": log.format,
        "start": log.start.isoformat() if nonempty else None,
        "end": log.end.isoformat() if nonempty else None,
        "duration_s": log.duration if nonempty else 0.0,
        "streams": streams,
        "site": log.site.to_dict(),
        "system": log.system.to_dict(),
    }
    if log.format == "kitepower-csv":
        summary["cycles"] = log.metadata.get("cycles")
        summary["cycle_boundary_rows"] = log.metadata.get("cycle_boundary_rows")
    if "truncated" in log.metadata:
        summary["truncated"] = log.metadata["truncated"]
    if "derived" in log.metadata:
        summary["derived"] = log.metadata["derived"]
    if "layout" in log.metadata:
        summary["layout"] = log.metadata["layout"]
    summary["tether_angles"] = angle_source(log)  # as kitewind estimate decides it
    return summary


def _duration(seconds: float) -> str:
    if seconds >= 3600:
        h, rest = divmod(int(round(seconds)), 3600)
        return f"{seconds / 3600:.1f} h ({h}:{rest // 60:02d}:{rest % 60:02d}, {seconds:.1f} s)"
    if seconds >= 60:
        return f"{seconds / 60:.2f} min ({seconds:.1f} s)"
    return f"{seconds:.3f} s"


def _text(summary: dict[str, Any]) -> str:
    site = summary["site"]
    system = summary["system"]
    lines = [
        f"log:       {summary['source']}",
        f"format:    {summary['format']}",
        f"duration:  {_duration(summary['duration_s'])}",
        f"start:     {summary['start']} (UTC)",
        f"end:       {summary['end']} (UTC)",
    ]
    if "layout" in summary:
        lines.append(f"layout:    Kitepower {summary['layout']}")
    if "cycles" in summary:
        lines.append(f"cycles:    {summary['cycles']} (one per file; "
                     f"{summary['cycle_boundary_rows']} boundary sample(s) shared by "
                     "consecutive files kept once)")
    azimuth = site["x_axis_azimuth"]
    lines.append(
        f"site:      {site['name']!r}  lat {site['latitude']:.4f} deg  "
        f"lon {site['longitude']:.4f} deg  elevation {site['elevation']:g} m  "
        f"+x axis {math.degrees(azimuth):.1f} deg from north"
        + (f"  anemometer {site['anemometer_height']:g} m"
           if site.get("anemometer_height") is not None else "")
    )
    lines.append(
        f"system:    {system['name']}  kite {system['kite_mass']:g} kg, "
        f"{system['kite_area']:g} m^2  tether {system['tether_diameter'] * 1000:g} mm"
    )
    lines.append("streams:                rate      samples  gaps; per variable: share of NaN")
    for name, s in summary["streams"].items():
        rate = f"{s['rate_hz']:g} Hz" if s["rate_hz"] else "-"
        gaps = s["gaps"]
        gap_text = (f"{gaps['count']} gap(s), longest {gaps['longest_s']:.3g} s"
                    if gaps["count"] else "no gaps")
        lines.append(f"  {name:<18} {rate:>10}  {s['samples']:>9} samples  {gap_text}")
        for column, share in s["nan_share"].items():
            lines.append(f"      {column:<28} NaN share {100 * share:6.2f} %")
    angles = summary.get("tether_angles")
    if angles:
        text = f"tether angles: {angles['source']}, from {angles['from']}"
        if "elevation_minus_chord_deg" in angles:
            text += (f": elevation {angles['elevation_minus_chord_deg']:+.2f} deg, azimuth "
                     f"{angles['azimuth_minus_chord_deg']:+.2f} deg from the chord, median "
                     f"of {angles['samples']} samples")
        lines.append(text)
    if "truncated" in summary:
        t = summary["truncated"]
        lines.append(f"truncated: lost {t['bytes_lost']} of {t['bytes_total']} bytes after "
                     f"{t['last_sample']}")
    if "derived" in summary:
        lines.append("derived:")
        lines += [f"  {k}: {v}" for k, v in summary["derived"].items()]
    return "\n".join(lines)


@handle_errors
def command(
    log: Annotated[Path, typer.Argument(metavar="LOG",
                                        help="Flight log (.mcap, .csv, or a folder of "
                                             "Kitepower cycle CSVs) or lidar file (.sta, "
                                             ".rtd, ZephIR or tidy CSV).")],
    json_output: Annotated[bool, typer.Option("--json", help="Print one JSON object "
                                                            "(SI units: s, Hz, rad, m).")] = False,
    format: Annotated[  # noqa: A002
        str | None,
        typer.Option("--format", metavar="FORMAT",
                     help="Force the format: kitewind-mcap, kitewind-csv or "
                                      "kitepower-csv (default: detect)."),
    ] = None,
    lidar_format: Annotated[
        str | None,
        typer.Option("--lidar-format", help="Read the file as a lidar of this format "
                                            "(windcube_sta, zephir_csv, ...)."),
    ] = None,
) -> None:
    """Summarise a flight log: format, duration, start/end (UTC), each stream's rate [Hz],
    sample count, gaps [s], NaN share per variable, site and system, and where the tether
    angles come from (the log's metadata, else its data, as `estimate` decides). Lidar
    files (WINDCUBE .sta/.rtd, ZephIR, tidy CSV) get their format, heights [m], averaging
    period, interval labelling, time range and availability per height [%]. A flight log
    that carries a lidar (Kitepower 2025 layout) gets both."""
    from ..data_formats import (
        describe_lidar,
        detect_kinds,
        read_lidar,
        read_log,
        unknown_file_error,
    )

    if lidar_format is not None:
        log_format = None
    else:
        log_format, lidar_format = (format, None) if format or not log.exists() else (
            detect_kinds(log))
    if format is None and log.exists() and log_format is None:
        if lidar_format is None:
            raise unknown_file_error(log)
        desc = describe_lidar(read_lidar(log, format=lidar_format))
        if json_output:
            typer.echo(json.dumps(_nan_to_none(desc), indent=2, default=str, allow_nan=False))
        else:
            typer.echo(_lidar_text(desc))
        return
    summary = summarize(read_log(log, format=format))
    if lidar_format is not None:
        summary["lidar"] = describe_lidar(read_lidar(log, format=lidar_format))
    if json_output:
        typer.echo(json.dumps(_nan_to_none(summary), indent=2, default=str, allow_nan=False))
    else:
        text = _text(summary)
        if "lidar" in summary:
            text += ("\nlidar in the same file (kitewind report RESULT --lidar FILE reads it):\n"
                     + "\n".join("  " + line for line in _lidar_text(summary["lidar"]).split("\n")))
        typer.echo(text)


def _lidar_text(desc: dict[str, Any]) -> str:
    """Human-readable lidar summary (``describe_lidar``'s dict)."""
    lines = []
    for key in ("source", "format", "serial", "site", "averaging_period_s", "labelling",
                "intervals", "start", "end", "utc_offset_h", "timezone"):
        if key in desc and desc[key] is not None:
            lines.append(f"{key + ':':<20}{desc[key]}")
    heights = desc.get("heights") or []
    lines.append(f"{'heights [m]:':<20}{', '.join(f'{h:g}' for h in heights)}")
    avail = desc.get("availability") or {}
    valid = desc.get("valid_wind_speed") or {}
    if avail:
        lines.append("height [m]   mean availability [%]   intervals with a valid speed")
        for h in avail:
            a = avail[h]
            a_txt = "n/a" if a is None or a != a else f"{a:.1f}"
            lines.append(f"  {h:>8}   {a_txt:>21}   {valid.get(h, 'n/a'):>28}")
    for reason, label in (("sentinel", "sentinels masked"),
                          ("out_of_range", "impossible values masked"),
                          ("infinite", "infinities masked")):
        counts = (desc.get("removed") or {}).get(reason)
        if counts:
            lines.append(f"{label + ':':<20}"
                         + ", ".join(f"{v} {n}" for v, n in counts.items()))
    return "\n".join(lines)


def _nan_to_none(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _nan_to_none(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_nan_to_none(v) for v in obj]
    return obj
