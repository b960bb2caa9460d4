"""Build a site-assessment report: estimate [+ lidar files] -> HTML, PDF, JSON KPIs, CSV windows."""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import __version__
from ..data_formats.lidar import LidarProfile, concat_profiles, read_lidar
from ..data_formats.results import read_results
from ..exceptions import ConfigurationError, KitewindError, KitewindWarning
from .comparison import (
    CRITERIA,
    Assessment,
    Comparison,
    ComparisonSettings,
    assess,
)
from .comparison import has_profile_columns as has_wind_profile_columns
from .content import InputFile, ReportContent, Section, build_content

PathLike = str | os.PathLike[str]


def load_estimate(path: PathLike) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read an estimator results table (Parquet or CSV) and its JSON summary if present.

    The summary is ``<name>.json`` beside the table (``run.parquet`` -> ``run.json``); a
    missing summary gives an empty dict.

    Parameters
    ----------
    path : path
        ``.parquet`` / ``.pq`` or ``.csv`` results table with a UTC ``time`` column.

    Returns
    -------
    (DataFrame, dict)
        The table with ``time`` as tz-aware UTC, and the summary.

    Raises
    ------
    FormatError
        If the file is neither Parquet nor CSV, not a results table, or the summary is not
        valid JSON (the one reader: :func:`kitewind.data_formats.results.read_results`).
    FileNotFoundError
        If the table does not exist.
    """
    return read_results(path)


@dataclass(frozen=True)
class ReportResult:
    """What :func:`build_report` produced.

    Attributes
    ----------
    comparison : Comparison
        Windows, per-height matches, KPIs, shear and power density.
    content : ReportContent
        Display content shared by HTML and PDF.
    kpis : dict
        The JSON document written with ``json=`` (also when not written).
    html, pdf, json, csv : Path or None
        Files written.
    warnings : list of str
        Data problems met on the way.
    """

    comparison: Comparison
    content: ReportContent
    kpis: dict[str, Any]
    html: Path | None = None
    pdf: Path | None = None
    json: Path | None = None
    csv: Path | None = None
    warnings: list[str] = field(default_factory=list)

    @property
    def grade(self) -> str:
        """Overall grade: ``best``, ``minimum``, ``fail``, ``insufficient data`` or ``n/a``."""
        return self.content.verdict["grade"]


class NoOverlapError(KitewindError, ValueError):
    """The estimate and the lidar files do not overlap in time (the message gives both)."""


#: Suffixes each report output must have.
OUTPUT_SUFFIXES: dict[str, tuple[str, ...]] = {
    "html": (".html", ".htm"),
    "pdf": (".pdf",),
    "json": (".json",),
    "csv": (".csv",),
}


def check_outputs(**paths: PathLike | None) -> dict[str, Path]:
    """Check every output path before any work: suffix, existing folder, not a folder.

    Parameters
    ----------
    **paths : path or None
        ``html=``, ``pdf=``, ``json=``, ``csv=`` (``None`` entries are skipped).

    Returns
    -------
    dict of str to Path

    Raises
    ------
    ConfigurationError
        Naming the first bad path and what is wrong with it.
    """
    out: dict[str, Path] = {}
    for kind, value in paths.items():
        if value is None:
            continue
        path = Path(value)
        if path.is_dir():
            raise ConfigurationError(f"{path}: is a folder; give a file name for the {kind}")
        suffixes = OUTPUT_SUFFIXES.get(kind, ())
        if suffixes and path.suffix.lower() not in suffixes:
            raise ConfigurationError(
                f"{path}: the {kind.upper()} output needs a {' or '.join(suffixes)} name"
            )
        parent = path.parent if str(path.parent) else Path(".")
        if not parent.is_dir():
            raise ConfigurationError(f"{parent}: output folder does not exist")
        if not os.access(parent, os.W_OK):
            raise ConfigurationError(f"{parent}: output folder is not writable")
        out[kind] = path
    resolved = [p.resolve() for p in out.values()]
    if len(set(resolved)) != len(resolved):
        raise ConfigurationError("two outputs have the same path")
    return out


def _time_range(start: Any, end: Any) -> str:
    fmt = "%Y-%m-%d %H:%M:%S UTC"
    return f"{pd.Timestamp(start).strftime(fmt)} – {pd.Timestamp(end).strftime(fmt)}"


def check_overlap(frame: pd.DataFrame, profile: LidarProfile) -> None:
    """Raise :class:`NoOverlapError` when no lidar interval overlaps the estimate.

    Raises
    ------
    NoOverlapError
        With both time ranges in the message.
    """
    t = pd.to_datetime(frame["time"], utc=True) if len(frame) else pd.Series([], dtype=object)
    if not len(t):
        raise NoOverlapError("the estimate has no samples")
    t0, t1 = t.min(), t.max()
    if not len(profile):
        raise NoOverlapError(f"the lidar files hold no intervals (estimate {_time_range(t0, t1)})")
    starts, ends = profile.interval_start, profile.interval_end
    overlap = (starts <= t1) & (ends > t0)
    if not overlap.any():
        raise NoOverlapError(
            "the estimate and the lidar files do not overlap in time: estimate "
            f"{_time_range(t0, t1)}, lidar {_time_range(starts.min(), ends.max())}; "
            "nothing written (is it the right lidar file, or its time zone?)"
        )


def log_input(summary: dict[str, Any], log: PathLike | None) -> InputFile | None:
    """The flight log as an input of the report: the path given, else the summary's."""
    if log is not None:
        return InputFile.from_path("flight log", log)
    recorded = summary.get("source") or summary.get("source_file")
    if not recorded or not isinstance(recorded, str):
        return None
    path = Path(recorded)
    if path.exists():
        return InputFile.from_path("flight log", path)
    return InputFile.missing("flight log", recorded)



def _clean(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return None if not math.isfinite(float(value)) else float(value)
    if isinstance(value, pd.Timestamp):
        return value.isoformat()
    if isinstance(value, pd.Timedelta):
        return value.total_seconds()
    return value


def _records(frame: pd.DataFrame) -> list[dict[str, Any]]:
    return [_clean(r) for r in frame.to_dict("records")]


def kpi_document(
    assessment: Assessment,
    *,
    title: str,
    inputs: Sequence[InputFile],
    summary: dict[str, Any],
    content: ReportContent | None = None,
    warnings_: Sequence[str] = (),
) -> dict[str, Any]:
    """The JSON KPI document (NaN as ``null``, times ISO 8601 UTC, directions in degrees)."""
    w = assessment.windows
    grade, reason = assessment.grade
    lidar = assessment.profile
    doc: dict[str, Any] = {
        "title": title,
        "kitewind_version": __version__,
        "grade": grade,
        "grade_reason": reason,
        "inputs": [f.to_dict() for f in inputs],
        "system": summary.get("system"),
        "site": summary.get("site"),
        "setup": summary.get("setup"),
        "estimator": {k: summary.get(k) for k in ("options", "measurements_used",
                                                   "used_as_inputs", "smoothed", "winch_mode",
                                                   "rate_hz", "converged_share", "flying",
                                                   "line_shear", "anemometer",
                                                   "sensor_fit")},
        "wind_profile": assessment.wind_profile,
        "lidar": None
        if lidar is None
        else {
            "format": lidar.format,
            "serial": lidar.serial,
            "heights": list(lidar.heights),
            "averaging_period_s": lidar.averaging_period.total_seconds(),
        },
        "heights": list(assessment.heights),
        "settings": assessment.settings.to_dict(),
        "air_density_source": assessment.air_density_source,
        "criteria": CRITERIA,
        "windows": {"total": len(w), "valid": assessment.n_valid,
                    "min_windows_for_grade": assessment.settings.min_windows},
        "flight": assessment.flight,
        "availability": _records(assessment.availability),
        "kpis": _records(assessment.kpis),
        "shear": _records(assessment.shear),
        "power_density": _records(assessment.power_density),
        "limitations": list(content.limitations) if content is not None else [],
        "provenance": dict(content.provenance_rows) if content is not None else {},
        "warnings": list(warnings_),
    }
    return _clean(doc)


def _iso(frame: pd.DataFrame) -> pd.DataFrame:
    out = frame.copy()
    for c in ("interval_start", "interval_end"):
        if c in out.columns:
            out[c] = pd.DatetimeIndex(out[c]).tz_convert("UTC").map(lambda t: t.isoformat())
    return out


def _read_lidar(
    lidar_paths: Any, lidar_format: str | None, height_offset: float, inputs: list[InputFile]
) -> LidarProfile | None:
    if lidar_paths is None:
        return None
    items = (
        [lidar_paths]
        if isinstance(lidar_paths, (str, os.PathLike, LidarProfile))
        else list(lidar_paths)
    )
    if not items:
        return None
    profiles = []
    for item in items:
        if isinstance(item, LidarProfile):
            profiles.append(item)
        else:
            profiles.append(read_lidar(item, format=lidar_format, height_offset=height_offset))
            inputs.append(InputFile.from_path("lidar", item))
    serials = {p.serial for p in profiles if p.serial}
    if len(serials) > 1:
        warnings.warn(
            f"lidar files from different instruments joined: {', '.join(sorted(serials))}",
            KitewindWarning,
            stacklevel=3,
        )
    return concat_profiles(profiles)


def build_report(
    estimate: PathLike | pd.DataFrame,
    lidar_paths: PathLike | LidarProfile | Sequence[PathLike | LidarProfile] | None = None,
    *,
    html: PathLike | None = None,
    pdf: PathLike | None = None,
    json: PathLike | None = None,
    csv: PathLike | None = None,
    title: str | None = None,
    height_offset: float = 0.0,
    summary: dict[str, Any] | None = None,
    settings: ComparisonSettings | None = None,
    lidar_format: str | None = None,
    log: PathLike | None = None,
    command_line: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> ReportResult:
    """Assess the estimated wind at altitude, compare it with lidar files if given, write files.

    Parameters
    ----------
    estimate : path or DataFrame
        Estimator results table (Parquet/CSV with ``<name>.json`` summary beside it), or the
        table itself.
    lidar_paths : path, LidarProfile or sequence of them, optional
        Lidar files of one instrument (consecutive files are joined). Without them the
        report is the wind-at-altitude assessment of the estimate alone (not graded).
    html, pdf, json, csv : path, optional
        Outputs: self-contained HTML report, PDF report, KPI JSON, ten-minute window CSV (the
        per-height values go beside it as ``<stem>_per_height.csv``). Every path is checked
        before any work.
    title : str, optional
        Report title; default from the site name.
    height_offset : float
        Added to the lidar heights (installation offset not in the file). [m]
    summary : dict, optional
        Overrides/extends the estimate's JSON summary (system, site, setup, source file).
    settings : ComparisonSettings, optional
        Window, band, grading and threshold options.
    lidar_format : str, optional
        Lidar format name when detection should be skipped.
    log : path, optional
        The flight log the estimate came from (file or folder), hashed for the provenance
        block; default: the ``source`` recorded in the summary, when it still exists.
    command_line : str, optional
        The command that made the report (shown in the provenance block).
    progress : callable, optional
        ``progress(done, total)`` callback.

    Returns
    -------
    ReportResult

    Raises
    ------
    ConfigurationError
        For a bad output path (before any work).
    NoOverlapError
        When lidar files are given and none of their intervals overlaps the estimate.
    FormatError, MissingColumnError, UnknownFormatError
        For unreadable inputs.
    """
    outputs = check_outputs(html=html, pdf=pdf, json=json, csv=csv)
    report = progress or (lambda done, total: None)
    total = 5
    messages: list[str] = []
    inputs: list[InputFile] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", KitewindWarning)
        if isinstance(estimate, pd.DataFrame):
            frame, file_summary = estimate, {}
        else:
            frame, file_summary = load_estimate(estimate)
        info = {**file_summary, **(summary or {})}
        log_file = log_input(info, log)
        if log_file is not None:
            inputs.append(log_file)
        if not isinstance(estimate, pd.DataFrame):
            inputs.append(InputFile.from_path("estimate", estimate))
            summary_path = Path(estimate).with_suffix(".json")
            if summary_path.exists():
                inputs.append(InputFile.from_path("estimate summary", summary_path))
        report(1, total)
        profile = _read_lidar(lidar_paths, lidar_format, height_offset, inputs)
        original_period = profile.averaging_period if profile is not None else None
        if profile is not None:
            check_overlap(frame, profile)
        report(2, total)
        assessment = assess(frame, profile, settings=settings,
                            wind_profile=info.get("wind_profile"))
        if profile is not None:
            w = assessment.windows
            if not w["valid"].any():
                warnings.warn(
                    "no ten-minute window reaches the coverage threshold "
                    f"{assessment.settings.coverage_threshold:.0%}",
                    KitewindWarning,
                    stacklevel=2,
                )
            elif not w.loc[w["valid"], "lidar_in_range"].any():
                warnings.warn(
                    "no valid ten-minute window has lidar data at the kite height (lidar "
                    f"availability below {assessment.settings.lidar_min_availability:g} % or "
                    "kite outside the lidar's heights)",
                    KitewindWarning,
                    stacklevel=2,
                )
        elif not assessment.n_valid:
            warnings.warn(
                "no ten-minute window reaches the coverage threshold "
                f"{assessment.settings.coverage_threshold:.0%}",
                KitewindWarning,
                stacklevel=2,
            )
        if has_wind_profile_columns(frame) and assessment.wind_profile is None:
            warnings.warn(
                "the results carry profile states but the summary states no reference "
                "height (wind_profile.reference_height_m): profile states not used",
                KitewindWarning,
                stacklevel=2,
            )
        if "time" in frame.columns and len(frame):
            info.setdefault("start", pd.Timestamp(frame["time"].min()).isoformat())
            info.setdefault("end", pd.Timestamp(frame["time"].max()).isoformat())
        report(3, total)
        site = info.get("site")
        site_name = site.get("name") if isinstance(site, dict) else site
        if title is None:
            place = site_name or (profile.site if profile is not None else None)
            default = "kite versus lidar" if profile is not None else "wind at the kite"
            title = f"Wind assessment: {place or default}"
        figures: list[dict[str, Any]] = []
        if "html" in outputs or "pdf" in outputs:
            from .figures import render_figures

            figures = render_figures(assessment)
        report(4, total)
    for w in caught:
        if issubclass(w.category, KitewindWarning):
            messages.append(str(w.message))
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    result = write_report(
        assessment,
        title=title,
        summary=info,
        inputs=inputs,
        figures=figures,
        warnings_=messages,
        height_offset=height_offset,
        original_period=original_period,
        command_line=command_line,
        **outputs,
    )
    report(5, total)
    return result


def write_report(
    assessment: Assessment,
    *,
    title: str,
    summary: dict[str, Any] | None = None,
    inputs: Sequence[InputFile] = (),
    figures: list[dict[str, Any]] | None = None,
    warnings_: Sequence[str] = (),
    height_offset: float = 0.0,
    original_period: pd.Timedelta | None = None,
    command_line: str | None = None,
    sections: Sequence[Section] = (),
    notes: Sequence[str] = (),
    extra: dict[str, Any] | None = None,
    html: PathLike | None = None,
    pdf: PathLike | None = None,
    json: PathLike | None = None,
    csv: PathLike | None = None,
) -> ReportResult:
    """Write the report files of a ready assessment (one flight's, or pooled flights').

    :func:`build_report` reads, assesses and calls this; a campaign calls it with the
    assessment of its pooled flights (:func:`~kitewind.reports.pooled.pool_assessments`),
    its own sections and figures.

    Parameters
    ----------
    assessment : Assessment
    title : str
    summary : dict, optional
        As the estimate's JSON summary (system, site, setup, estimator settings).
    inputs : sequence of InputFile
        Files read, listed with their SHA-256 in the provenance block and the JSON.
    figures : list of dict, optional
        Rendered figures (:func:`~kitewind.reports.figures.render_figures`); default: the
        standard figures, rendered when an HTML or PDF is written.
    warnings_ : sequence of str
        Data problems to show.
    height_offset, original_period, command_line
        As :func:`~kitewind.reports.content.build_content`.
    sections : sequence of Section
        The caller's extra sections.
    notes : sequence of str
        Added to the method notes.
    extra : dict, optional
        Added to the KPI JSON document (its keys must not replace the standard ones).
    html, pdf, json, csv : path, optional
        Outputs, as for :func:`build_report` (checked first).

    Returns
    -------
    ReportResult

    Raises
    ------
    ConfigurationError
        For a bad output path, or ``extra`` naming a standard key of the JSON document.
    """
    outputs = check_outputs(html=html, pdf=pdf, json=json, csv=csv)
    info = dict(summary or {})
    messages = list(warnings_)
    if figures is None and ("html" in outputs or "pdf" in outputs):
        from .figures import render_figures

        figures = render_figures(assessment)
    content = build_content(
        assessment,
        title=title,
        summary=info,
        inputs=inputs,
        figures=figures or [],
        warnings=messages,
        height_offset=height_offset,
        original_period=original_period,
        command_line=command_line,
        sections=sections,
        extra_notes=notes,
    )
    document = kpi_document(
        assessment, title=title, inputs=inputs, summary=info, content=content,
        warnings_=messages,
    )
    if extra:
        clash = sorted(set(extra) & set(document))
        if clash:
            raise ConfigurationError(f"extra JSON keys replace standard ones: {', '.join(clash)}")
        document.update(_clean(extra))
    out: dict[str, Path | None] = {"html": None, "pdf": None, "json": None, "csv": None}
    if "html" in outputs:
        from .html import write_html

        out["html"] = write_html(content, outputs["html"])
    if "pdf" in outputs:
        from .pdf import write_pdf

        out["pdf"] = write_pdf(content, outputs["pdf"])
    if "json" in outputs:
        import json as _json

        path = outputs["json"]
        path.write_text(_json.dumps(document, indent=2, ensure_ascii=False), encoding="utf-8")
        out["json"] = path
    if "csv" in outputs:
        path = outputs["csv"]
        _iso(assessment.windows).to_csv(path, index=False, float_format="%.6g")
        _iso(assessment.per_height).to_csv(
            path.with_name(path.stem + "_per_height.csv"), index=False, float_format="%.6g"
        )
        out["csv"] = path
    return ReportResult(
        comparison=assessment, content=content, kpis=document, warnings=messages, **out
    )
