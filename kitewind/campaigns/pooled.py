"""The campaign report: every flight's assessment pooled into one site-assessment report.

Each flight was assessed on its worker against the lidar files paired with it
(:func:`kitewind.reports.assess`, the same code as ``kitewind report``) and its tables were
stored. Here they are pooled (:func:`kitewind.reports.pool_assessments`), so the KPIs,
grades (``min_windows`` counts the windows of all flights; fewer give "insufficient
data"), shear, power density and availability are those of all valid windows of the
campaign, and written with :func:`kitewind.reports.write_report`: the report v2 of one
flight, plus these campaign sections:

- a table of flights (status, time, setup, system, windows, hashes) and the flights left
  out with the reason;
- KPIs per lidar wind-speed bin (:func:`kitewind.reports.speed_bin_kpis`);
- data availability per flight and height.

Without any lidar file paired with a flight, the flights are pooled into the
wind-at-altitude report (not graded).
"""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path
from typing import Any

import pandas as pd

from .. import __version__
from . import _tasks, store
from .pairing import LidarFile
from .spec import Campaign
from .storage import Location

__all__ = ["availability_table", "build_campaign_report", "report_key"]

#: At most this many input files are listed in the provenance block (all are in
#: campaign.json with their SHA-256).
MAX_LISTED_INPUTS = 60


def report_key(campaign: Campaign, entries: list[dict[str, Any]], lidar: list[LidarFile]
               ) -> str:
    """Content key of the campaign report: every flight's status and key, lidar, settings."""
    def content(e: dict[str, Any]) -> tuple[Any, ...]:
        # a flight reused from an earlier run has the same content as when it was computed
        if _has_results(e):
            return (e["name"], "results", e.get("key"), e.get("run_id"))
        return (e["name"], e["status"], e.get("reason"), (e.get("log") or {}).get("sha256"))

    return store.digest({
        "flights": [content(e) for e in entries],
        "lidar": [(f.url, f.sha256) for f in lidar],
        "report": campaign.report.to_dict(), "name": campaign.name,
        "kitewind": __version__, "code": store.code_digest(store.REPORT_CODE),
    })


def _has_results(entry: dict[str, Any]) -> bool:
    return entry["status"] in ("ok", "skipped") and bool(entry.get("key"))


def availability_table(assessments: dict[str, Any], heights: list[float]) -> pd.DataFrame:
    """Per flight and analysis height: windows, valid per-height windows, kite time.

    Parameters
    ----------
    assessments : dict of str to Assessment
        The pooled flights' own assessments, by name.
    heights : list of float
        [m]

    Returns
    -------
    DataFrame
        ``flight``, ``height`` [m], ``windows`` (ten-minute windows of the flight),
        ``valid_windows`` (coverage reached), ``valid_pairs`` (valid windows with kite
        samples in the height band: the per-height KPIs' pairs), ``kite_minutes``
        (converged kite time within the band) [min], ``lidar_availability`` (mean over the
        flight's windows; NaN without a lidar) [%].
    """
    rows = []
    for name, a in assessments.items():
        av = a.availability.set_index("height") if len(a.availability) else None
        for h in heights:
            have = av is not None and h in av.index
            rows.append({
                "flight": name, "height": float(h), "windows": int(len(a.windows)),
                "valid_windows": a.n_valid,
                "valid_pairs": int(av.loc[h, "windows_kite"]) if have else 0,
                "kite_minutes": float(av.loc[h, "kite_time"]) / 60.0 if have else 0.0,
                "lidar_availability": float(av.loc[h, "lidar_availability"])
                if have and "lidar_availability" in av else math.nan,
            })
    return pd.DataFrame(rows, columns=["flight", "height", "windows", "valid_windows",
                                       "valid_pairs", "kite_minutes", "lidar_availability"])


def _time(text: Any) -> str:
    from ..reports.content import fmt_time

    return fmt_time(text) if text else "–"


def _flights_table(entries: list[dict[str, Any]], pooled: set[str]):  # noqa: ANN202 - Table
    from ..reports import Table
    from ..reports.content import fmt

    setups = {str(e.get("setup") or (e.get("settings") or {}).get("setup")) for e in entries
              if _has_results(e)}
    systems = {str(e.get("system")) for e in entries if _has_results(e)}
    mixed = len(setups) > 1 or len(systems) > 1  # else both are in the facts above
    header = ["flight", "status", "start [UTC]", "duration [min]"]
    if mixed:
        header += ["setup", "system"]
    header += ["lidar files", "ten-min. windows (valid/all)", "mean kite height [m]",
               "converged [%]", "log SHA-256 (first 12)", "computed [UTC]"]
    rows, classes = [], []
    for e in entries:
        span = e.get("span") or {}
        minutes = ((pd.Timestamp(span["end"]) - pd.Timestamp(span["start"])).total_seconds()
                   / 60.0 if span else math.nan)
        win = e.get("windows") or {}
        ok = _has_results(e)
        status = ("ok" if e["name"] in pooled else "ok, not pooled") if ok else e["status"]
        settings = e.get("settings") or {}
        conv = e.get("converged_share")
        row = [e["name"], status, _time(span.get("start")), fmt(minutes, 0)]
        if mixed:
            row += [str(e.get("setup") or settings.get("setup") or "–"),
                    str(e.get("system") or settings.get("system") or "–")]
        row += [
            str(len(e.get("lidar") or [])) if e.get("key") else "–",
            f"{win.get('valid', 0)}/{win.get('total', 0)}" if win else "–",
            fmt(e.get("kite_height_mean"), 0),
            fmt(100 * conv, 0) if conv is not None else "–",
            ((e.get("log") or {}).get("sha256") or "–")[:12],
            _time(e.get("finished")) if ok else "–",
        ]
        cls = ["l", "l" if e["name"] in pooled else "flag l", "l"] + [""] * (len(row) - 3)
        cls[-2], cls[-1] = "mono", "l"
        rows.append(row)
        classes.append(cls)
    note = ("ok: estimated ('computed' says when: results are reused while a flight's "
            "inputs and settings are unchanged); failed or skipped flights and ok flights "
            "not pooled are in the next table. Ten-minute windows: valid / all windows "
            "during the flight. Mean height of the converged estimate. The full SHA-256 of "
            "every input and the run that computed each flight are in campaign.json.")
    if not mixed:
        note += " Setup and system are the same for every flight (see above)."
    return Table(key="flights", title="", header=header, rows=rows, classes=classes,
                 note=note)


def _left_out_table(entries: list[dict[str, Any]], pooled: set[str], has_lidar: bool):  # noqa: ANN202
    from ..reports import Table

    rows = []
    for e in entries:
        if e["status"] == "failed" or (e["status"] == "skipped" and not _has_results(e)):
            rows.append([e["name"], e["status"], str(e.get("reason") or "–")])
        elif _has_results(e) and e["name"] not in pooled:
            why = ("no lidar file overlaps it in time" if has_lidar and not e.get("lidar")
                   else "no stored assessment (re-run the campaign)")
            rows.append([e["name"], "not pooled", why])
    if not rows:
        return None
    return Table(key="flights_left_out", title="Flights not in the comparison",
                 header=["flight", "status", "reason"], rows=rows,
                 classes=[["l", "flag l", "l"] for _ in rows],
                 note="Their windows are not pooled; failure reasons in full in "
                      "campaign.json.")


def _bins_table(bins: pd.DataFrame, width: float):  # noqa: ANN202 - Table
    from ..reports import Table
    from ..reports.content import fmt

    names = {"at_kite_height": "at kite height", "per_height": "per lidar height",
             "per_height_profile": "profile per lidar height"}
    rows = []
    for r in bins.to_dict("records"):
        # the spread of one difference is no spread: "–" below two pairs
        rows.append([names.get(r["match"], r["match"]), r["bin"], fmt(r["n_windows"]),
                     fmt(r["speed_n"]), fmt(r["speed_bias"]),
                     fmt(r["speed_error_std"]) if r["speed_n"] > 1 else "–",
                     fmt(r["speed_rmse"]), fmt(r["direction_n"]),
                     fmt(r["direction_bias"], 1),
                     fmt(r["direction_error_std"], 1) if r["direction_n"] > 1 else "–"])
    return Table(
        key="speed_bins", title="",
        header=["match", "lidar speed [m/s]", "windows", "pairs", "speed bias [m/s]",
                "σ diff. [m/s]", "RMSE [m/s]", "dir. pairs", "dir. bias [°]", "σ diff. [°]"],
        rows=rows, classes=[["l", "l"] + [""] * 8 for _ in rows],
        note=f"The valid pairs of the KPIs above grouped by the lidar's ten-minute mean "
             f"speed in {width:g} m/s bins (pairs at or below the KPI threshold are not "
             "used). Within a bin the speed range is narrow and the windows few: slope, R² "
             "and grades are not given per bin; σ diff.: standard deviation of the "
             "differences (estimate − lidar).",
    )


def _availability_tables(avail: pd.DataFrame, heights: list[float],
                         pooled_availability: pd.DataFrame) -> list:
    from ..reports import Table
    from ..reports.content import fmt

    rows = []
    if len(avail):
        for name, grp in avail.groupby("flight", sort=False):
            g = grp.set_index("height")
            first = grp.iloc[0]
            rows.append([name, f"{int(first['valid_windows'])}/{int(first['windows'])}",
                         *[f"{int(g.loc[h, 'valid_pairs'])} ({g.loc[h, 'kite_minutes']:.0f})"
                           for h in heights]])
        tot = avail.groupby("height")[["valid_pairs", "kite_minutes"]].sum()
        per_flight = avail.drop_duplicates("flight")
        rows.append(["all flights",
                     f"{int(per_flight['valid_windows'].sum())}/"
                     f"{int(per_flight['windows'].sum())}",
                     *[f"{int(tot.loc[h, 'valid_pairs'])} ({tot.loc[h, 'kite_minutes']:.0f})"
                       for h in heights]])
        pa = pooled_availability
        if len(pa) and "lidar_availability" in pa:
            lid = pa.set_index("height")["lidar_availability"]
            rows.append(["lidar availability [%]", "",
                         *[fmt(lid.get(h), 0) for h in heights]])
    classes = [["l"] + [""] * (len(r) - 1) for r in rows]
    if rows:
        classes[-1] = ["l muted"] + ["muted"] * (len(rows[-1]) - 1) if rows[-1][1] == "" \
            else classes[-1]
    return [Table(
        key="availability_by_flight", title="",
        header=["flight", "windows (valid/all)", *[f"{h:g} m" for h in heights]],
        rows=rows, classes=classes,
        note="Per analysis height: valid ten-minute windows with kite samples in the height "
             "band (the pairs of the per-height KPIs), and in brackets the minutes of "
             "converged kite samples within the band. Windows: valid / all ten-minute "
             "windows of the flight. Last row (with a lidar): the lidar's mean data "
             "availability over all windows of the campaign.",
    )]


def _common(values: list[Any]) -> Any:
    distinct = sorted({json.dumps(v, sort_keys=True, default=str) for v in values
                       if v not in (None, "")})
    if not distinct:
        return None
    if len(distinct) == 1:
        return json.loads(distinct[0])
    shown = [json.loads(d) for d in distinct]
    return "mixed: " + ", ".join(str(v) for v in shown[:6]) + (" …" if len(shown) > 6 else "")


#: Estimator summary keys shown in the provenance block when every pooled flight agrees.
SUMMARY_KEYS: tuple[str, ...] = ("kitewind_version", "measurements_used", "used_as_inputs",
                                 "options", "smoothed", "winch_mode", "rate_hz", "burn_in_s",
                                 "wind_profile")


def _flight_summaries(out: Location, names: list[str]) -> list[dict[str, Any]]:
    summaries = []
    for name in names:
        rel = f"{store.flight_dir(name)}/summary.json"
        try:
            summaries.append(json.loads(out.read_text(rel)))
        except (OSError, ValueError):
            summaries.append({})
    return summaries


def _figures(bins: pd.DataFrame):  # noqa: ANN202 - list of FigureSpec
    from ..reports.figures import REPORT_FIGURES, FigureSpec
    from .figures import figure_speed_bins, figure_windows

    standard = {spec.key: spec for spec in REPORT_FIGURES}
    return [
        standard["profile"],
        standard["height_means"],
        FigureSpec("windows", "time",
                   "Every ten-minute window of the campaign in time order, grouped by flight "
                   "(grey lines separate flights): estimated wind speed and direction, with a "
                   "lidar the lidar interpolated to the mean kite height, and the kite's "
                   "height range in the window with the analysis heights (grey).",
                   figure_windows),
        standard["wind_rose"],
        standard["scatter"],
        standard["error_by_height"],
        FigureSpec("speed_bins", "speed_bins",
                   "Valid ten-minute pairs per lidar wind-speed bin, and the wind-speed bias ± "
                   "standard deviation of the differences per bin.",
                   lambda a: figure_speed_bins(a, bins)),
    ]


def build_campaign_report(campaign: Campaign, out: Location, entries: list[dict[str, Any]],
                          lidar: list[LidarFile], *, command_line: str | None = None
                          ) -> dict[str, Any]:
    """Pool the assessments of every flight with results and write the campaign report.

    Returns
    -------
    dict
        ``files`` (kind to URL), ``windows`` (total/valid), ``grade`` and ``grade_reason``,
        ``at_kite_height`` and ``per_height`` pooled KPI summaries (with a lidar),
        ``flights_pooled``, ``warnings``; without any stored assessment the report is not
        written and ``warnings`` says why.
    """
    from ..reports import Section, pool_assessments, speed_bin_kpis, write_report
    from ..reports.figures import render_figures

    with_results = [e for e in entries if _has_results(e)]
    paired_urls = {item["path"] for e in with_results for item in (e.get("lidar") or [])}
    used = [f for f in lidar if f.url in paired_urls and f.span is not None]
    warnings_: list[str] = [f"lidar file {f.url} not used: {f.error}" for f in lidar
                            if f.error]
    unpaired = [f.url for f in lidar if f.span is not None and f.url not in paired_urls]
    if unpaired:
        warnings_.append(f"{len(unpaired)} lidar file(s) overlap no flight: "
                         + ", ".join(u.rsplit("/", 1)[-1] for u in unpaired[:5])
                         + (" …" if len(unpaired) > 5 else ""))
    profile = _tasks.read_profile(used, campaign.report) if used else None
    stored = {e["name"]: _tasks.read_assessment(out, e["name"], campaign.report, profile)
              for e in with_results}
    stored = {k: v for k, v in stored.items() if v is not None}
    against = {k: v for k, v in stored.items() if v.has_lidar}
    chosen = against or stored
    if profile is not None and len(against) < len(stored):
        no_lidar = [k for k in stored if k not in against]
        warnings_.append(f"{len(no_lidar)} flight(s) without an overlapping lidar file, not "
                         "pooled: " + ", ".join(no_lidar[:8])
                         + (" …" if len(no_lidar) > 8 else ""))
    failed = [e["name"] for e in entries if e["status"] == "failed"]
    if failed:
        warnings_.append(f"{len(failed)} flight(s) failed and are not pooled: "
                         + ", ".join(failed))
    if not chosen:
        for kind in store.REPORT_FILES.values():
            out.remove(kind)
        return {"files": {}, "windows": {"total": 0, "valid": 0}, "flights_pooled": 0,
                "warnings": warnings_ + ["no flight has a stored assessment: no campaign "
                                         "report written"]}
    names = list(chosen)
    a = pool_assessments([chosen[n] for n in names], labels=names, lidar=profile,
                         settings=campaign.report.comparison_settings())
    pooled = set(names)
    heights = [float(h) for h in a.heights]
    width = campaign.report.speed_bin_width
    bins = speed_bin_kpis(a, bin_width=width)
    avail = availability_table(chosen, heights)

    sections = [Section(
        key="flights", title="Flights", place="start",
        paragraphs=[f"{len(names)} of {len(entries)} flights pooled"
                    + (" against the lidar files that overlap them in time (or those listed "
                       "for them)" if a.has_lidar else " (no lidar: wind at altitude only)")
                    + ": every figure and table below is over the ten-minute windows of all "
                    "of them."],
        tables=[t for t in (_flights_table(entries, pooled),
                            _left_out_table(entries, pooled, a.has_lidar)) if t is not None],
    )]
    if a.has_lidar:
        sections.append(Section(key="speed_bins", title="KPIs per lidar wind-speed bin",
                                tables=[_bins_table(bins, width)] if len(bins) else [],
                                paragraphs=[] if len(bins) else ["No valid pairs."]))
    sections.append(Section(key="availability_by_flight",
                            title="Data availability per flight and height",
                            tables=_availability_tables(avail, heights, a.availability)))

    summaries = _flight_summaries(out, names)
    with_results_chosen = [e for e in with_results if e["name"] in pooled]
    spans = [e["span"] for e in with_results_chosen if e.get("span")]
    sites = [e.get("site") or {} for e in with_results_chosen]
    site = dict(sites[0]) if sites else {}
    site_names = _common([s.get("name") for s in sites])
    if site_names:
        site["name"] = site_names
    summary = {key: _common([s.get(key) for s in summaries]) for key in SUMMARY_KEYS}
    summary = {k: v for k, v in summary.items() if v is not None}
    summary.pop("wind_profile", None)  # the pooled assessment carries the common one
    summary.update({
        "system": _common([e.get("system") for e in with_results_chosen]),
        "setup": _common([e.get("setup") for e in with_results_chosen]),
        "site": site,
        "source": f"{len(names)} of {len(entries)} flights pooled (Flights; campaign.json)",
        "start": min(s["start"] for s in spans) if spans else None,
        "end": max(s["end"] for s in spans) if spans else None,
    })

    inputs = []
    if "://" not in campaign.source and campaign.source.lower().endswith((".yaml", ".yml")):
        from .storage import sha256

        sha, size = sha256(campaign.source)
        inputs.append(_tasks.input_file("campaign file", campaign.source, sha, size))
    for e in entries:
        log = e.get("log") or {}
        if e["name"] in pooled and log.get("sha256"):
            inputs.append(_tasks.input_file(f"flight log ({e['name']})", log["path"],
                                            log["sha256"], int(log.get("size") or 0)))
    inputs += [_tasks.input_file("lidar", f.url, f.sha256, f.size) for f in used]
    if len(inputs) > MAX_LISTED_INPUTS:
        more = len(inputs) - (MAX_LISTED_INPUTS - 1)
        inputs = inputs[: MAX_LISTED_INPUTS - 1]
        inputs.append(_tasks.input_file(f"and {more} more", "campaign.json", "", 0,
                                        note="every input with its SHA-256"))
    title = campaign.report.title or f"Wind assessment campaign: {campaign.name}"
    extra = {
        "campaign": {"name": campaign.name, "source": campaign.source,
                     "flights": len(entries), "pooled": names, "failed": failed},
        "flights": [{k: e.get(k) for k in ("name", "status", "reason", "span", "windows",
                                           "setup", "system", "kite_height_mean")}
                    | {"log": e.get("log"), "lidar": e.get("lidar")} for e in entries],
        "kpis_by_speed_bin": bins.to_dict("records") if len(bins) else [],
        "availability_by_flight": avail.to_dict("records"),
    }
    notes = [
        "Campaign: each flight is assessed on its own (against the lidar files that overlap "
        "it in time, or those listed for it); the ten-minute windows and per-height matches "
        "of all flights are pooled, and the KPIs, grades, shear, power density and "
        "availability computed over all of them. windows.csv and windows_per_height.csv "
        "carry a flight column.",
    ]
    figures = render_figures(a, _figures(bins))
    files: dict[str, str] = {}
    with tempfile.TemporaryDirectory(prefix="kitewind-report-") as tmp:
        local = {k: Path(tmp) / v for k, v in store.REPORT_FILES.items()}
        result = write_report(
            a, title=title, summary=summary, inputs=inputs, figures=figures,
            warnings_=warnings_, sections=sections, notes=notes, extra=extra,
            command_line=command_line or "Python API (kitewind.campaigns.run_campaign)",
            html=local["html"], pdf=local["pdf"], json=local["json"], csv=local["csv"])
        for kind, path in local.items():
            if path.exists():
                files[kind] = out.put_file(path, store.REPORT_FILES[kind])
    grade, reason = a.grade
    w = a.windows
    doc: dict[str, Any] = {
        "files": {k: store.REPORT_FILES[k] for k in files},
        "windows": {"total": int(len(w)), "valid": a.n_valid},
        "grade": grade, "grade_reason": reason,
        "flights_pooled": len(names),
        "warnings": warnings_,
    }
    if a.has_lidar:
        overall = a.kpis[a.kpis["height"] == "all"].set_index("match")

        def brief(match: str) -> dict[str, Any]:
            r = overall.loc[match]
            return store.jsonable({
                "n": r["speed_n"], "n_windows": r["n_windows"], "bias": r["speed_bias"],
                "rmse": r["speed_rmse"], "slope": r["speed_slope"], "r2": r["speed_r2"],
                "direction_bias": r["direction_bias"],
                "direction_rmse": r["direction_rmse"], "grade": r["grade"],
                "indicative_grade": r["indicative_grade"]})

        doc["at_kite_height"] = brief("at_kite_height")
        doc["per_height"] = brief("per_height")
    del result
    return doc
