"""Report content shared by the HTML and the PDF: display strings, tables and figures.

Everything a reader sees is assembled here once, so the HTML and PDF carry the same content.
Strings that came from files (site names, serials, file names) are passed through unchanged:
the HTML template escapes them (jinja2 autoescape) and the PDF draws them as plain text.
Tables are generic (:class:`Table`: header, rows of strings, a CSS-like class per cell), so
both writers lay out every table the same way.
"""

from __future__ import annotations

import base64
import datetime as _dt
import hashlib
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import __version__
from .comparison import CRITERIA, PLAUSIBLE, Assessment


def _sha256_file(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for chunk in iter(lambda: handle.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


@dataclass(frozen=True)
class InputFile:
    """One input of the report, identified by content hash.

    A folder (a Kitepower flight is one) is hashed as the SHA-256 of the sorted lines
    ``<sha256 of file>  <path relative to the folder>`` of its files (``sha256sum`` output),
    so ``find . -type f | sort | xargs sha256sum | sha256sum`` reproduces it.
    """

    role: str
    name: str
    path: str
    size: int
    sha256: str
    files: int = 1
    note: str = ""

    @classmethod
    def from_path(cls, role: str, path: str | Path) -> InputFile:
        path = Path(path)
        if path.is_dir():
            lines, size = [], 0
            members = sorted(p for p in path.rglob("*") if p.is_file())
            for member in members:
                rel = member.relative_to(path).as_posix()
                lines.append(f"{_sha256_file(member)}  ./{rel}\n")
                size += member.stat().st_size
            digest = hashlib.sha256("".join(lines).encode("utf-8")).hexdigest()
            return cls(role=role, name=path.name + "/", path=str(path), size=size,
                       sha256=digest, files=len(members),
                       note=f"folder of {len(members)} files; hash of their sha256sum list")
        return cls(
            role=role,
            name=path.name,
            path=str(path),
            size=path.stat().st_size,
            sha256=_sha256_file(path),
        )

    @classmethod
    def missing(cls, role: str, path: str) -> InputFile:
        """An input recorded by the estimate but not found when the report was made."""
        return cls(role=role, name=Path(path).name, path=path, size=0, sha256="", files=0,
                   note="recorded in the estimate's summary, not found now: not hashed")

    def to_dict(self) -> dict[str, Any]:
        return {
            "role": self.role,
            "name": self.name,
            "path": self.path,
            "size": self.size,
            "sha256": self.sha256 or None,
            "files": self.files,
            "note": self.note,
        }


def fmt(value: Any, digits: int = 2) -> str:
    """Number for display; ``–`` for NaN/None."""
    if value is None:
        return "–"
    if isinstance(value, str):
        return value
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(v):
        return "–"
    return f"{v:.{digits}f}"


def fmt_pm(value: Any, std: Any, digits: int = 2) -> str:
    """``7.12 ± 0.31`` (or the value alone when the std is missing)."""
    if fmt(value, digits) == "–":
        return "–"
    if fmt(std, digits) == "–":
        return fmt(value, digits)
    return f"{fmt(value, digits)} ± {fmt(std, digits)}"


def fmt_time(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    t = pd.Timestamp(value)
    if t.tzinfo is None:
        t = t.tz_localize("UTC")
    return t.tz_convert("UTC").strftime("%Y-%m-%d %H:%M")


def fmt_period(period: Any) -> str:
    """``10 min``, ``1 min``, ``0.8 s`` for a Timedelta."""
    seconds = pd.Timedelta(period).total_seconds()
    if seconds >= 60 and seconds % 60 == 0:
        return f"{seconds / 60:g} min"
    return f"{seconds:g} s"


def fmt_duration(seconds: float) -> str:
    """``3 h 10 min``, ``25 min``, ``40 s``."""
    if not np.isfinite(seconds):
        return "–"
    minutes = int(round(seconds / 60.0))
    if minutes >= 60:
        return f"{minutes // 60} h {minutes % 60:02d} min"
    if minutes >= 1:
        return f"{minutes} min"
    return f"{seconds:.0f} s"


def _criterion(key: str) -> str:
    best = CRITERIA[key]["best"]
    minimum = CRITERIA[key]["minimum"]
    if isinstance(best, tuple):
        return f"{best[0]:g}–{best[1]:g} (minimum {minimum[0]:g}–{minimum[1]:g})"
    if key == "direction_offset":
        return f"< {best:g}° (minimum < {minimum:g}°)"
    return f"> {best:g} (minimum > {minimum:g})"


GRADE_CLASS = {
    "best": "best",
    "minimum": "minimum",
    "fail": "fail",
    "insufficient data": "insufficient",
    "n/a": "na",
}


@dataclass
class Table:
    """A table for both writers: header, rows of display strings and a class per cell.

    Cell classes: ``grade-best``, ``grade-minimum``, ``grade-fail``, ``grade-insufficient``,
    ``grade-na`` (grade cells), ``muted`` (a row left out), ``flag`` (a flagged value),
    ``l`` (left-aligned text), ``mono`` (hashes).
    """

    key: str
    title: str
    header: list[str]
    rows: list[list[str]]
    classes: list[list[str]] = field(default_factory=list)
    note: str = ""
    widths: list[float] | None = None

    def __post_init__(self) -> None:
        if not self.classes:
            self.classes = [[""] * len(self.header) for _ in self.rows]

    @property
    def header_classes(self) -> list[str]:
        """``"l"`` for a column whose cells are left-aligned text, else ``""``."""
        return [
            "l" if any("l" in c[j].split() for c in self.classes) else ""
            for j in range(len(self.header))
        ]

    @property
    def cells(self) -> list[list[tuple[str, str]]]:
        """Rows of ``(text, class)`` (what the HTML template iterates)."""
        return [list(zip(r, c, strict=True)) for r, c in zip(self.rows, self.classes, strict=True)]


#: Where a :class:`Section` goes: after the title block, or after the analysis (before
#: "Limitations").
SECTION_PLACES: tuple[str, ...] = ("start", "end")


@dataclass
class Section:
    """A section a caller adds to the standard report (a campaign's flights, for example).

    Both writers draw it the same way: the heading, the paragraphs, the tables, then the
    figures whose ``section`` is ``key`` (see
    :func:`~kitewind.reports.figures.render_figures`).

    Attributes
    ----------
    key : str
        Identifier; also the ``section`` of the figures shown in it.
    title : str
        Heading.
    paragraphs : list of str
        Text before the tables.
    tables : list of Table
    place : str
        ``"start"``: after the title block and facts, before "Wind at altitude";
        ``"end"``: after the analysis (and the lidar comparison), before "Limitations".
    """

    key: str
    title: str
    paragraphs: list[str] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)
    place: str = "end"

    def __post_init__(self) -> None:
        if self.place not in SECTION_PLACES:
            raise ValueError(f"section place must be one of {SECTION_PLACES}, not {self.place!r}")


@dataclass
class ReportContent:
    """Display strings, tables and figures of one report (used by the HTML and PDF writers).

    ``sections`` are the caller's additions (:class:`Section`), drawn at their ``place``.
    """

    title: str
    subtitle: str
    generated: str
    version: str
    verdict: dict[str, Any]
    facts: list[tuple[str, str]]
    has_lidar: bool
    has_profile: bool
    tables: dict[str, Table]
    inputs: list[InputFile]
    provenance_rows: list[tuple[str, str]]
    criteria: dict[str, str]
    settings: dict[str, Any]
    limitations: list[str]
    window_note: str
    figures: list[dict[str, Any]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    lidar_rows: list[tuple[str, str]] = field(default_factory=list)
    sections: list[Section] = field(default_factory=list)

    def sections_at(self, place: str) -> list[Section]:
        return [s for s in self.sections if s.place == place]

    def figure(self, key: str) -> dict[str, Any] | None:
        for f in self.figures:
            if f["key"] == key:
                return f
        return None

    def figures_in(self, section: str) -> list[dict[str, Any]]:
        return [f for f in self.figures if f.get("section") == section]

    def template_context(self) -> dict[str, Any]:
        ctx = {k: getattr(self, k) for k in self.__dataclass_fields__}
        ctx["figures_in"] = self.figures_in
        ctx["sections_at"] = self.sections_at
        ctx["zip"] = zip
        return ctx


# ----------------------------------------------------------------------------------------
# tables


def _grade_cell(grade: str, indicative: str | None = None) -> tuple[str, str]:
    text = grade
    if grade == "insufficient data" and indicative and indicative != "n/a":
        text = f"insufficient data ({indicative}, indicative)"
    return text, f"grade-{GRADE_CLASS.get(grade, 'na')}"


def _regression_text(value: Any, reason: str, digits: int = 3) -> str:
    return "n.m." if reason else fmt(value, digits)


def kpi_tables(assessment: Assessment) -> list[Table]:
    """KPI tables, one per match (at kite height, kite samples per height, profile per height)."""
    k = assessment.kpis
    s = assessment.settings
    titles = {
        "at_kite_height": "Lidar interpolated to the window's mean kite height",
        "per_height": f"Per lidar height: kite samples within ±{s.height_band:g} m "
        f"(at least {s.band_min_duration:g} s in the band per window)",
        "per_height_profile": "Per lidar height: the estimated profile (profile states) "
        "inside each window's swept range",
    }
    header = [
        "height [m]", "windows", "speed bias [m/s]", "σ diff. [m/s]", "RMSE [m/s]", "slope",
        "R²", "speed grade", "dir. bias [°]", "σ diff. [°]", "slope", "offset [°]", "R²",
        "direction grade",
    ]
    tables = []
    for match in ("at_kite_height", "per_height", "per_height_profile"):
        sub = k[k["match"] == match] if len(k) else k
        if not len(sub):
            continue
        rows, classes = [], []
        for r in sub.to_dict("records"):
            sg = _grade_cell(r["speed_grade"], r["speed_indicative_grade"])
            dg = _grade_cell(r["direction_grade"], r["direction_indicative_grade"])
            sreg, dreg = r["speed_regression"], r["direction_regression"]
            rows.append(
                [
                    "all heights" if r["height"] == "all" else fmt(r["height"], 0),
                    fmt(r["n_windows"]),
                    fmt(r["speed_bias"], 2),
                    fmt(r["speed_error_std"], 2),
                    fmt(r["speed_rmse"], 2),
                    _regression_text(r["speed_slope"], sreg),
                    _regression_text(r["speed_r2"], sreg),
                    sg[0],
                    fmt(r["direction_bias"], 1),
                    fmt(r["direction_error_std"], 1),
                    _regression_text(r["direction_slope"], dreg),
                    _regression_text(r["direction_offset"], dreg, 1),
                    _regression_text(r["direction_r2"], dreg),
                    dg[0],
                ]
            )
            cls = ["l"] + [""] * 13
            cls[7], cls[13] = sg[1], dg[1]
            classes.append(cls)
        any_nm = any(sub["speed_regression"]) or any(sub["direction_regression"])
        note = "σ diff.: standard deviation of the differences (estimate − lidar)."
        if any_nm:
            note += (
                f" n.m.: regression not meaningful — fewer than {s.min_pairs} distinct lidar "
                f"values, or lidar values spread less than {s.min_speed_spread:g} m/s (speed) "
                f"/ {s.min_direction_spread:g}° (direction) in standard deviation; slope, "
                "offset and R² are then not printed as numbers."
            )
        if (sub["n_windows"] < s.min_windows).any():
            note += (
                f" Rows with fewer than {s.min_windows} windows are graded 'insufficient "
                "data': their numbers are indicative."
            )
        tables.append(Table(key=f"kpi_{match}", title=titles[match], header=header, rows=rows,
                            classes=classes, note=note))
    return tables


def height_table(assessment: Assessment) -> Table:
    """Per-height means with uncertainty, direction and power density."""
    a = assessment
    pdt = a.power_density
    lidar = a.has_lidar
    prof = a.has_profile_states
    header = ["height [m]"]
    if prof:
        header += ["windows (profile)", "U profile [m/s]", "dir. profile [°]",
                   "P profile [W/m²]"]
    header += ["windows (kite)", "U kite samples [m/s]", "spread [m/s]", "P kite [W/m²]"]
    if lidar:
        header += ["U lidar, same windows [m/s]", "P lidar, same [W/m²]",
                   "U lidar, all flight [m/s]"]
    rows = []
    for r in pdt.to_dict("records"):
        if not (r["n_windows"] or r["n_windows_profile"]):
            continue
        row = [fmt(r["height"], 0)]
        if prof:
            row += [fmt(r["n_windows_profile"]), fmt_pm(r["profile_mean_speed"],
                                                       r["profile_speed_std"]),
                    fmt(r["profile_mean_direction"], 0), fmt(r["estimate_profile"], 0)]
        row += [fmt(r["n_windows"]), fmt_pm(r["estimate_mean_speed"], r["estimate_speed_std"]),
                fmt(r["estimate_speed_spread"]), fmt(r["estimate"], 0)]
        if lidar:
            row += [fmt(r["lidar_same_windows_mean_speed"]), fmt(r["lidar_same_windows"], 0),
                    fmt(r["lidar_mean_speed"])]
        rows.append(row)
    rho = a.settings.air_density
    note = (
        "U: mean of the valid ten-minute means (scalar mean speed) ± the estimator's standard "
        "deviation of a ten-minute mean (from the state covariance, not the scatter); spread: "
        f"standard deviation of the ten-minute means across windows. P: wind power density "
        f"½ρ mean(U³) of the ten-minute means, ρ = {rho:.3f} kg/m³. "
    )
    if prof:
        note += (
            "Profile: the estimated wind profile evaluated at the height, only in windows whose "
            "swept range (5–95 % of kite height) holds it. "
        )
    note += (
        f"Kite samples: converged samples within ±{a.settings.height_band:g} m of the height, "
        f"at least {a.settings.band_min_duration:g} s per window. Heights without an estimate "
        "are left out (the lidar at every height is in the CSV)."
    )
    return Table(key="heights", title="Wind by height", header=header, rows=rows, note=note)


SHEAR_NAMES = {
    "estimate_profile_states": "estimate, profile states (mean over windows)",
    "estimate": "estimate, fit of kite-sample means per height",
    "lidar_same_windows": "lidar, same windows and heights",
    "lidar_all_heights": "lidar, all heights, flight windows",
}


def shear_table_content(assessment: Assessment) -> Table:
    header = ["profile", "heights [m]", "windows", "α", "U(100 m) [m/s]", "R² (log–log)",
              "z0 [m]", "u* [m/s]", "flag"]
    rows, classes = [], []
    for r in assessment.shear.to_dict("records"):
        alpha = fmt(r["alpha"], 3)
        if np.isfinite(r.get("alpha_std", np.nan)):
            alpha = fmt_pm(r["alpha"], r["alpha_std"], 3)
        if np.isfinite(r.get("alpha_spread", np.nan)):
            alpha += f" (spread {fmt(r['alpha_spread'], 3)})"
        rows.append(
            [
                SHEAR_NAMES.get(r["profile"], r["profile"]),
                f"{fmt(r['height_min'], 0)}–{fmt(r['height_max'], 0)}"
                if np.isfinite(r["height_min"])
                else "–",
                fmt(r["n_windows"]),
                alpha,
                fmt(r["reference_speed"]),
                fmt(r["power_r2"], 3),
                fmt(r["z0"], 4),
                fmt(r["friction_velocity"], 3),
                r["flag"] or "",
            ]
        )
        cls = ["l"] + [""] * 7 + ["flag l" if r["flag"] else "l"]
        if r["flag"] and "implausible" in r["flag"]:
            if "α" in r["flag"]:
                cls[3] = "flag"
            if "z0" in r["flag"]:
                cls[6] = "flag"
        classes.append(cls)
    a_lo, a_hi = PLAUSIBLE["alpha"]
    z_lo, z_hi = PLAUSIBLE["z0"]
    note = (
        "Power law U(z) = U(100 m)(z/100 m)^α; log law U(z) = (u*/κ) ln(z/z0), κ = 0.4. "
        f"Flagged as implausible: α outside {a_lo:g}–{a_hi:g}, z0 outside {z_lo:.5f}–{z_hi:g} m. "
        "Fits of mean profiles built from different windows at different heights are site "
        "averages, not instantaneous profiles."
    )
    if assessment.has_profile_states:
        note += (
            " Profile states: α ± the mean state standard deviation; spread: standard "
            "deviation of the window means."
        )
    return Table(key="shear", title="Wind shear", header=header, rows=rows, classes=classes,
                 note=note)


def availability_content(assessment: Assessment) -> Table:
    a = assessment
    av = a.availability
    header = ["height [m]", "kite time in band", "share of flight", "windows (kite)"]
    if a.has_profile_states:
        header.append("windows (profile)")
    if a.has_lidar:
        header += ["lidar availability [%]", "lidar windows ≥ threshold", "used"]
    rows, classes = [], []
    for r in av.to_dict("records"):
        row = [fmt(r["height"], 0), fmt_duration(r["kite_time"]), f"{r['kite_share']:.0%}",
               fmt(r["windows_kite"])]
        if a.has_profile_states:
            row.append(fmt(r["windows_profile"]))
        cls = [""] * len(row)
        if a.has_lidar:
            row += [fmt(r["lidar_availability"], 0), fmt(r["windows_lidar"]),
                    "yes" if r["lidar_used"] else "no"]
            cls += ["", "", "" if r["lidar_used"] else "muted"]
        rows.append(row)
        classes.append(cls)
    s = a.settings
    note = (
        f"Kite time: converged estimate within ±{s.height_band:g} m of the height over the "
        f"whole flight. Windows: valid ten-minute windows (coverage ≥ "
        f"{s.coverage_threshold:.0%}) with at least {s.band_min_duration:g} s of kite samples "
        "in the band"
        + (" / with the height inside the swept range (5–95 % of kite height)"
           if a.has_profile_states else "")
        + "."
    )
    if a.has_lidar:
        note += (
            f" Lidar: mean data availability over the flight's windows; values below "
            f"{s.lidar_min_availability:g} % are not used ('used: no' — such heights are also "
            "left out of the figures)."
        )
    return Table(key="availability", title="", header=header, rows=rows,
                 classes=classes, note=note)


def window_table(assessment: Assessment) -> Table:
    """The appendix: one row per window (with a ``flight`` column when windows are pooled)."""
    w = assessment.windows
    lidar = assessment.has_lidar
    pooled = "flight" in w.columns
    header = ["start [UTC]", "end [UTC]", "coverage", "valid", "h 5 % [m]", "h mean [m]",
              "h 95 % [m]", "U est [m/s]", "σ [m/s]", "dir est [°]"]
    if assessment.has_profile_states:
        header.append("α")
    if lidar:
        header += ["U lidar [m/s]", "dir lidar [°]"]
    rows, classes = [], []
    for r in w.to_dict("records"):
        row = [
            fmt_time(r["interval_start"]),
            fmt_time(r["interval_end"]),
            f"{r['coverage']:.0%}" if np.isfinite(r["coverage"]) else "–",
            "yes" if r["valid"] else "no",
            fmt(r["height_p05"], 0),
            fmt(r["height_mean"], 0),
            fmt(r["height_p95"], 0),
            fmt(r["wind_speed"]),
            fmt(r["wind_speed_std"]),
            fmt(r["wind_direction"], 0),
        ]
        if assessment.has_profile_states:
            row.append(fmt(r.get("shear_exponent"), 3))
        if lidar:
            row += [fmt(r["lidar_wind_speed"]), fmt(r["lidar_wind_direction"], 0)]
        if pooled:
            row.insert(0, str(r["flight"]))
        rows.append(row)
        left = 3 if pooled else 2
        classes.append(["l"] * left + [""] * (len(row) - left) if r["valid"]
                       else ["muted l"] * left + ["muted"] * (len(row) - left))
    if pooled:
        header.insert(0, "flight")
    return Table(key="windows", title="", header=header, rows=rows,
                 classes=classes)


# ----------------------------------------------------------------------------------------
# text


def _site_value(summary: dict[str, Any], key: str) -> Any:
    site = summary.get("site")
    if isinstance(site, dict):
        return site.get(key)
    if key == "name" and isinstance(site, str):
        return site
    return None


def _headline(assessment: Assessment) -> str:
    """Verdict detail: the accuracy (with a lidar) or the wind at altitude (without)."""
    a = assessment
    s = a.settings
    w = a.windows
    n_valid = a.n_valid
    text = (
        f"{n_valid} of {len(w)} ten-minute windows valid (coverage ≥ "
        f"{s.coverage_threshold:.0%})"
        + (f"; {s.min_windows} are needed for a grade." if a.has_lidar else ".")
    )
    if n_valid:
        hv = w.loc[w["valid"]]
        text += (
            f" Kite between {fmt(hv['height_p05'].min(), 0)} and "
            f"{fmt(hv['height_p95'].max(), 0)} m (5–95 %), mean "
            f"{fmt(hv['height_mean'].mean(), 0)} m."
        )
    if a.has_lidar:
        k = a.kpis
        at = k[(k["match"] == "at_kite_height") & (k["height"] == "all")].iloc[0]
        if at["speed_n"]:
            text += (
                f" Against the lidar at kite height (n = {int(at['speed_n'])}): speed bias "
                f"{fmt(at['speed_bias'])} m/s, RMSE {fmt(at['speed_rmse'])} m/s; direction bias "
                f"{fmt(at['direction_bias'], 1)}°, RMSE {fmt(at['direction_rmse'], 1)}°."
            )
    elif n_valid:
        hv = w.loc[w["valid"]]
        text += (
            f" Mean estimated wind at the kite {fmt(hv['wind_speed'].mean())} m/s "
            f"(± {fmt(hv['wind_speed_std'].mean())} m/s estimator σ of a ten-minute mean)."
        )
    return text


def limitations(assessment: Assessment, summary: dict[str, Any]) -> list[str]:
    """What the numbers of this report can and cannot say, in words."""
    a = assessment
    s = a.settings
    out = []
    n = a.n_valid
    if not a.has_lidar:
        out.append(
            "No lidar or other reference was compared: every number here is the estimator's "
            "own, and its ± values are the estimator's standard deviations, which have not "
            "been checked against an independent measurement for this flight. On simulated "
            "flights the estimator's accuracy is documented in docs/validation.md."
        )
    if n < s.min_windows:
        out.append(
            f"Only {n} valid ten-minute window{'s' if n != 1 else ''} (fewer than the "
            f"{s.min_windows} a grade needs, about {s.min_windows * 10 / 60:g} h): statistics "
            "over windows (means, power density, shear, any KPI) are indicative. "
            + ("This campaign needs more (or longer) flights before it is graded."
               if a.flight.get("flights", 1) > 1 else
               "A site assessment pools many flights (a campaign) before it is graded.")
        )
    if a.has_lidar:
        k = a.kpis
        pooled = k[k["height"] == "all"]
        if any(pooled["speed_regression"]) or any(pooled["direction_regression"]):
            out.append(
                "The lidar values of the windows compared are too few or too close together for "
                "a regression (RP18 asks for a range of wind speeds and directions): slope, "
                "offset and R² are not shown; the bias and the standard deviation of the "
                "differences are."
            )
        av = a.availability
        unused = [f"{h:g}" for h, u in zip(av["height"], av["lidar_used"], strict=True) if not u]
        if unused:
            out.append(
                f"Lidar height{'s' if len(unused) > 1 else ''} {', '.join(unused)} m "
                f"{'have' if len(unused) > 1 else 'has'} availability below "
                f"{s.lidar_min_availability:g} % in every valid window (or no data) and are "
                "not used."
            )
    if n:
        hv = a.windows.loc[a.windows["valid"]]
        lo, hi = hv["height_p05"].min(), hv["height_p95"].max()
        out.append(
            f"The wind is estimated only where the kite flew: {lo:.0f}–{hi:.0f} m (5–95 % of "
            "its height). Nothing in this report is extrapolated below or above that range."
        )
    if not a.has_profile_states:
        out.append(
            "This estimate carries one wind for the whole tether sphere (no profile states): "
            "the wind at each height is the mean of the kite samples that passed within "
            f"±{s.height_band:g} m of it, so heights the kite visits briefly rest on few "
            "samples, and the shear is a fit of those means, not a measured profile."
        )
    setup = summary.get("setup")
    if setup == "ground":
        out.append(
            "Ground sensor setup: the wind is inferred from tether force, angles and length "
            "through the kite model, with no airspeed measurement; model errors (aerodynamic "
            "coefficients, tether sag) bias the speed."
        )
    out.append(
        "The estimator responds to wind changes in about 0.5–2 minutes: turbulence is not "
        "resolved, and ten-minute means are the finest statistic to trust."
    )
    if a.air_density_source == "standard":
        out.append(
            "Air density is the standard 1.225 kg/m³ (no measured temperature and pressure): "
            "power density scales with it, about 1 % per 3 K."
        )
    return out



def _velocity_offset_text(vb: dict) -> str:
    """The estimate's ``gps_velocity_bias`` summary as one line (ground axes x, y, z)."""
    def vec(values):
        return ", ".join("–" if v is None else (f"{v:+.3f}" if v else "0") for v in values)
    est = vb.get("bias_m_s") or [None] * 3
    se = vb.get("standard_error_m_s") or [None] * 3
    parts = [f"{'–' if b is None else f'{b:+.3f}'} ± {'–' if e is None else f'{e:.3f}'}"
             for b, e in zip(est, se, strict=True)]
    applied = vb.get("applied_m_s") or [0.0] * 3
    done = vb.get("subtracted", True) and any(applied)
    return (f"estimated ({'; '.join(parts)}) m/s along x, y, z over {vb['windows']} "
            f"windows; " + (f"subtracted ({vec(applied)}) m/s" if done
                            else "nothing subtracted"))


def _sensor_fit_text(fit: dict[str, Any]) -> str:
    """The estimate's summary ``sensor_fit`` as one line: per channel its residual's RMS over
    the noise the filter assumed, and the residual's autocorrelation at one second."""
    parts = []
    for name, f in fit.items():
        if not isinstance(f, dict) or not isinstance(f.get("rms_over_noise"), int | float):
            continue
        ac = f.get("autocorrelation_1s")
        parts.append(f"{name} {float(f['rms_over_noise']):.2f}"
                     + (f" ({float(ac):+.2f})" if isinstance(ac, int | float) else ""))
    return ", ".join(parts) if parts else "—"


def provenance(
    assessment: Assessment,
    summary: dict[str, Any],
    *,
    command_line: str | None,
    generated: str,
) -> list[tuple[str, str]]:
    """Software, command, estimator settings and sensor setup, as key–value rows."""
    rows: list[tuple[str, str]] = [
        ("report made with", f"kitewind {__version__}, {generated}"),
        ("command line", command_line or "Python API (kitewind.reports.build_report)"),
    ]
    if summary.get("kitewind_version"):
        rows.append(("estimate made with", f"kitewind {summary['kitewind_version']}"))
    setup = summary.get("setup")
    used = summary.get("measurements_used")
    rows.append(("sensor setup", str(setup or "unknown")
                 + (f": {', '.join(used)}" if isinstance(used, list) and used else "")))
    source = summary.get("angle_source")
    if isinstance(source, dict) and summary.get("angle_model"):
        rows.append(("tether angles", f"{summary['angle_model']} model; source "
                     f"{source.get('source') or 'not given'} (from {source.get('from')})"))
    inputs = summary.get("used_as_inputs")
    if isinstance(inputs, list) and inputs:
        rows.append(("used as model inputs", ", ".join(inputs)))
    system = summary.get("system")
    system_name = system.get("name") if isinstance(system, dict) else system
    if system_name:
        rows.append(("system", str(system_name)))
    opts = summary.get("options")
    if isinstance(opts, dict) and opts:
        rows.append(("estimator options", ", ".join(f"{k}={v}" for k, v in opts.items())))
    for key, label in (("smoothed", "RTS smoother"), ("winch_mode", "winch mode"),
                       ("rate_hz", "filter rate [Hz]"), ("burn_in_s", "burn-in [s]")):
        if key in summary:
            value = summary[key]
            rows.append((label, f"{value:g}" if isinstance(value, float) else fmt(value)))
    if "converged_share" in summary:
        rows.append(("converged share", f"{float(summary['converged_share']):.1%}"))
    fit = summary.get("sensor_fit")
    if isinstance(fit, dict) and fit:
        rows.append(("sensor fit", "residual RMS / the noise the filter assumed "
                     f"(1-s autocorrelation): {_sensor_fit_text(fit)}"))
    vb = summary.get("gps_velocity_bias")
    if isinstance(vb, dict) and vb.get("windows"):
        rows.append(("GPS velocity's offset from its track", _velocity_offset_text(vb)))
    flying = summary.get("flying")
    if isinstance(flying, dict) and flying.get("start"):
        rows.append(("flying part used", f"{fmt_time(flying['start'])} – "
                     f"{fmt_time(flying.get('end'))} UTC"))
    if assessment.wind_profile is not None:
        wpi = assessment.wind_profile
        rows.append(("wind profile states", f"{wpi['law']} law, reference height "
                     f"{wpi['reference_height_m']:g} m"))
    else:
        rows.append(("wind profile states", "none in this estimate (per-height values from "
                     "kite samples)"))
        line = summary.get("line_shear")
        if isinstance(line, dict) and isinstance(line.get("exponent"), int | float):
            rows.append(("line shear (one wind)",
                         f"α = {float(line['exponent']):.3f}, {line.get('from', 'unknown')}"))
    restarts = summary.get("restarts")
    if isinstance(restarts, list) and restarts:
        def hms(value: Any) -> str:
            return pd.Timestamp(value).strftime("%H:%M:%S") if value else "the end"

        gaps = ", ".join(f"{hms(r.get('dropped_from'))} – {hms(r.get('restarted'))}"
                         for r in restarts if isinstance(r, dict))
        rows.append(("filter restarts", f"{len(restarts)}: lost the kite, no estimate "
                                        f"{gaps} UTC"))
    s = assessment.settings
    text = (
        f"windows {s.period}, coverage ≥ {s.coverage_threshold:.0%}, height band "
        f"±{s.height_band:g} m for ≥ {s.band_min_duration:g} s, heights "
        + ", ".join(f"{h:g}" for h in assessment.heights)
        + f" m, estimate used at ≤ {s.max_rate:g} Hz, air density {s.air_density:.3f} kg/m³ "
        f"({assessment.air_density_source})"
    )
    if assessment.has_lidar:
        text += (
            f"; grade from {s.min_windows} windows, lidar availability ≥ "
            f"{s.lidar_min_availability:g} %, lidar speed > {s.min_speed:g} m/s, regression "
            f"needs spread ≥ {s.min_speed_spread:g} m/s / {s.min_direction_spread:g}°"
        )
    rows.append(("report settings", text))
    return rows


def build_content(
    assessment: Assessment,
    *,
    title: str,
    summary: dict[str, Any],
    inputs: Iterable[InputFile],
    figures: list[dict[str, Any]] | None = None,
    warnings: Iterable[str] = (),
    height_offset: float = 0.0,
    original_period: pd.Timedelta | None = None,
    command_line: str | None = None,
    sections: Iterable[Section] = (),
    extra_notes: Iterable[str] = (),
) -> ReportContent:
    """Assemble the display content of a report.

    Parameters
    ----------
    assessment : Assessment
        Result of :func:`~kitewind.reports.comparison.assess`.
    title : str
        Report title (from the user; escaped in HTML).
    summary : dict
        The estimate's JSON summary (setup, system, site, source file, options, ...).
    inputs : iterable of InputFile
        Files read, with their hashes.
    figures : list of dict, optional
        ``{"key", "caption", "section", "png" (bytes)}`` or ``{"key", "caption", "section",
        "note"}`` for a figure left out, in display order.
    height_offset : float
        Offset added to the lidar heights by the user. [m]
    original_period : Timedelta, optional
        Averaging period of the lidar files before aggregation to ten minutes.
    command_line : str, optional
        The command that made the report.
    sections : iterable of Section
        The caller's extra sections (a campaign's flights and per-flight tables).
    extra_notes : iterable of str
        Added to the method notes.
    """
    a = assessment
    profile = a.profile
    settings = a.settings
    generated = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    system = summary.get("system")
    system_name = system.get("name") if isinstance(system, dict) else system
    site_name = _site_value(summary, "name") or (profile.site if profile is not None else None)
    lat, lon = _site_value(summary, "latitude"), _site_value(summary, "longitude")
    if lat is None and profile is not None and "latitude" in profile.metadata:
        lat, lon = profile.metadata["latitude"], profile.metadata.get("longitude")
    flight = a.flight
    facts = [
        ("site", str(site_name or "unknown")),
        ("latitude, longitude [deg]", f"{fmt(lat, 4)}, {fmt(lon, 4)}" if lat is not None else "–"),
        ("system", str(system_name or "unknown")),
        ("sensor setup", str(summary.get("setup", "unknown"))),
        ("flight [UTC]", f"{fmt_time(flight.get('start'))} – {fmt_time(flight.get('end'))}"),
        ("duration", f"{fmt_duration(flight.get('duration_s', math.nan))}, converged "
         f"{flight.get('converged_share', 0.0):.0%}"),
        ("reference", "lidar " + (profile.format + (f" {profile.serial}" if profile.serial else ""))
         if profile is not None else "none (wind at altitude from the estimate alone)"),
    ]
    if flight.get("flights", 1) > 1:  # pooled flights (pool_assessments)
        facts[4:6] = [
            ("flights [UTC]", f"{flight['flights']}, {fmt_time(flight.get('start'))} – "
             f"{fmt_time(flight.get('end'))}"),
            ("flying time", f"{fmt_duration(flight.get('duration_s', math.nan))} in all, "
             f"converged {flight.get('converged_share', 0.0):.0%}"),
        ]
    facts = [f for f in facts if f[1] != "–"]
    lidar_rows: list[tuple[str, str]] = []
    if profile is not None:
        lidar_rows = [
            ("format", profile.format),
            ("serial", str(profile.serial or "–")),
            ("location (header)", str(profile.site or "–")),
            ("heights above ground [m]", ", ".join(f"{h:g}" for h in profile.heights)),
            ("height offset added [m]", fmt(height_offset, 1)),
            (
                "averaging period",
                f"{fmt_period(original_period or profile.averaging_period)} (file)"
                + (
                    f", aggregated to {fmt_period(profile.averaging_period)}"
                    if original_period and original_period != profile.averaging_period
                    else ""
                ),
            ),
            (
                "file time stamps",
                {"end": "end of interval", "start": "start of interval",
                 "instant": "each sample (real-time)"}.get(
                    profile.metadata.get("file_labelling", profile.labelling),
                    str(profile.metadata.get("file_labelling", profile.labelling)),
                ),
            ),
            (
                "intervals",
                f"{len(profile)} ({fmt_time(profile.interval_start[0]) if len(profile) else '–'}"
                f" – {fmt_time(profile.interval_end[-1]) if len(profile) else '–'})",
            ),
        ]
    grade, reason = a.grade
    detail = _headline(a)
    if not a.has_lidar:
        verdict_text = "Wind at altitude, not validated: no lidar to compare with"
    else:
        verdict_text = reason[0].upper() + reason[1:]
    tables = {t.key: t for t in kpi_tables(a)}
    tables["heights"] = height_table(a)
    tables["shear"] = shear_table_content(a)
    tables["availability"] = availability_content(a)
    tables["windows"] = window_table(a)
    window_note = (
        f"Windows are {'the lidar' + chr(39) + 's' if profile is not None else 'clock'} "
        f"{fmt_period(pd.Timedelta(settings.period))} intervals [start, end) in UTC. Grey "
        f"rows have less than {settings.coverage_threshold:.0%} coverage (share of the window "
        "with converged estimates) and are left out. h 5 %/95 %: the swept range. U est: "
        "scalar mean; σ: mean estimator standard deviation; direction: vector mean."
    )
    notes = [
        "Wind speed in the windows is the scalar mean of the estimated speed, as lidars "
        "report it; the speed of the mean vector is in the CSV (wind_speed_vector). "
        "Directions are vector means, in degrees FROM which the wind blows, clockwise from "
        "true north.",
        "± values are one standard deviation from the estimator's state covariance (the "
        "mean of the per-sample σ over a window), not the scatter of the samples.",
    ]
    if profile is not None:
        notes += [
            "At kite height: the lidar profile of each window is interpolated linearly to the "
            "window's mean kite height (speed linearly, direction along the shorter arc); "
            "windows whose mean height lies outside the lidar's valid heights are not "
            "extrapolated and are not used.",
            f"Lidar values with data availability below {settings.lidar_min_availability:g} % "
            f"are ignored. KPIs use pairs with lidar speed above {settings.min_speed:g} m/s.",
            "Speed slope: least squares through the origin, estimate = slope × lidar; R² = 1 − "
            "SS_res/SS_tot of that line. Direction: estimate = slope × lidar + offset after "
            "unwrapping around the circular mean; bias is the mean wrapped difference in "
            "(−180°, 180°]. A regression is computed only with at least "
            f"{settings.min_pairs} distinct lidar values spread over "
            f"{settings.min_speed_spread:g} m/s (speed) or {settings.min_direction_spread:g}° "
            "(direction, standard deviation).",
            f"Grades (IEA Wind RP18 / Carbon Trust OWA roadmap best-practice and minimum "
            f"criteria) need at least {settings.min_windows} valid ten-minute windows "
            "(--min-windows); below that the grade is 'insufficient data' and the criteria "
            "met by the numbers are given as indicative.",
        ]
    notes.append(
        "Wind power density is ½ρ mean(U³) over ten-minute mean speeds (not ½ρ mean(U)³)."
    )
    notes += list(extra_notes)
    figs = []
    for f in figures or []:
        item = dict(f)
        if f.get("png") is not None:
            item["png_bytes"] = f["png"]
            item["png"] = base64.b64encode(f["png"]).decode("ascii")
        figs.append(item)
    number = 0
    for item in figs:
        if item.get("png"):
            number += 1
            item["number"] = number
    subtitle = (
        "Wind estimated at the kite, compared with a ground lidar: ten-minute means, height "
        "by height"
        if profile is not None
        else "Wind at the kite's altitude estimated from the flight log: ten-minute means, "
        "height by height (no reference instrument)"
    )
    return ReportContent(
        title=title,
        subtitle=subtitle,
        generated=generated,
        version=__version__,
        verdict={
            "text": verdict_text,
            "detail": detail,
            "grade": grade,
            "reason": reason,
            "grade_class": GRADE_CLASS.get(grade, "na"),
        },
        facts=facts,
        has_lidar=profile is not None,
        has_profile=a.has_profile_states,
        tables=tables,
        inputs=list(inputs),
        provenance_rows=provenance(a, summary, command_line=command_line, generated=generated),
        criteria={k: _criterion(k) for k in CRITERIA},
        settings={
            **settings.to_dict(),
            "air_density": f"{settings.air_density:.3f}",
            "air_density_source": {
                "given": "given",
                "lidar": "from the lidar's temperature and pressure",
                "standard": "standard atmosphere, no measured temperature and pressure",
            }[a.air_density_source],
        },
        limitations=limitations(a, summary),
        window_note=window_note,
        figures=figs,
        notes=notes,
        warnings=list(warnings),
        lidar_rows=lidar_rows,
        sections=list(sections),
    )
