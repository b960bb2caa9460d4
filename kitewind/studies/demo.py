"""The end-to-end demo: simulate a flight with a lidar, estimate, report.

Everything a new user needs to see the product work, with nothing to download: a simulated
pumping flight with a WINDCUBE-format lidar beside it, the estimator on the flight log
(default setup, smoothed), and the HTML and PDF site-assessment reports against the lidar.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .common import ProgressCallback, write_json


@dataclass
class DemoResult:
    """Where the demo wrote its files and the headline figures.

    Attributes
    ----------
    files : dict of str to Path
        ``log``, ``truth``, ``lidar``, ``estimate``, ``html``, ``pdf``, ``json``, ``csv``.
    headline : dict
        Ten-minute wind speed and direction error against the lidar at the mean kite height
        (bias and RMSE, [m/s] and [deg]), the RP18 grade, and the same against the
        simulation's truth.
    timings : dict
        Wall time of each stage. [s]
    """

    files: dict[str, Path]
    headline: dict[str, Any]
    timings: dict[str, float] = field(default_factory=dict)


def run_demo(out_dir: str | Path = "kitewind-demo", *, duration: float = 1800.0, seed: int = 0,
             fidelity: str = "rigid", setup: str = "ground", scenario: str = "shear",
             wind_profile: str = "power",
             progress: ProgressCallback | None = None,
             stage: Callable[[str], None] | None = None,
             command_line: str | None = None) -> DemoResult:
    """Simulate, estimate and report; write everything into ``out_dir``.

    Parameters
    ----------
    out_dir : path
        Output folder (created).
    duration : float
        Simulated flight time (at least 10 minutes for one lidar interval). [s]
    seed : int
        Seed of turbulence, sensor and lidar noise.
    fidelity : {"rigid", "point"}
        Simulator fidelity.
    setup : {"ground", "airborne", "gps"}
        Sensor setup of the estimate.
    scenario : str
        Simulation scenario (``steady``, ``step``, ``shear``, ``day`` or a YAML file).
    wind_profile : {"power", "log", "none"}
        The estimate's wind: a profile with shear and veer states (default, as the shear
        scenario flies a sheared, veering wind and the report's first figure is the
        profile), or ``"none"``, one wind for the tether sphere (the estimator's default;
        docs/validation.md gives both on this flight).
    progress : callable, optional
        ``progress(done, total)`` over the four stages.
    stage : callable, optional
        ``stage(line)`` after each stage with one line saying what it did and how long it took.
    command_line : str, optional
        The command that ran the demo (in the report's provenance block).
    """
    from ..data_formats import write_mcap
    from ..data_formats.results import write_truth
    from ..estimation import estimate
    from ..estimation._compile import (
        background_running,
        compile_in_background,
        wait_for_background,
    )
    from ..estimation.evaluation import evaluate
    from ..reports import build_report
    from ..simulation.api import simulate
    from ..simulation.lidar import write_sta

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = {name: out / fname for name, fname in (
        ("log", "flight.mcap"), ("truth", "truth.parquet"), ("lidar", "lidar.sta"),
        ("estimate", "estimate.parquet"), ("html", "report.html"), ("pdf", "report.pdf"),
        ("json", "kpis.json"), ("csv", "windows.csv"))}
    timings: dict[str, float] = {}

    def tick(step: int, line: str | None = None) -> None:
        if progress:
            progress(step, 4)
        if stage and line:
            stage(line)

    # first run after an install: the estimator compiles in a second process while this one
    # simulates (docs/performance.md)
    compiling = compile_in_background(model=True, setup=setup)
    t = time.perf_counter()
    sim = simulate(scenario, fidelity=fidelity, duration=duration, seed=seed, lidar=True)
    write_mcap(sim.log, files["log"])
    write_truth(sim.truth, files["truth"])
    write_sta(sim.lidar_text, files["lidar"])
    timings["simulate"] = time.perf_counter() - t
    tick(1, f"simulate: {duration / 60:.0f} min {scenario} flight ({fidelity} fidelity) with a "
            f"WINDCUBE lidar -> {files['log'].name}, {files['lidar'].name} "
            f"({timings['simulate']:.0f} s)")

    t = time.perf_counter()
    if compiling:
        if stage and background_running():
            stage("estimate: the filter kernels are still compiling (first run only; begun "
                  "with the simulation)")
        wait_for_background()
    result = estimate(sim.log, setup=setup, smooth=True, keep_filter=False,
                      wind_profile=wind_profile)
    result.write(files["estimate"])
    timings["estimate"] = time.perf_counter() - t
    wind = ("one wind" if wind_profile == "none" else f"wind profile ({wind_profile} law)")
    tick(2, f"estimate: {setup} setup, {wind}, filter + smoother -> {files['estimate'].name} "
            f"({timings['estimate']:.0f} s)")

    t = time.perf_counter()
    report = build_report(files["estimate"], [files["lidar"]], html=files["html"],
                          pdf=files["pdf"], json=files["json"], csv=files["csv"],
                          log=files["log"], command_line=command_line,
                          title=f"kitewind demo: simulated {scenario} flight, {setup} setup")
    timings["report"] = time.perf_counter() - t
    grade, reason = report.comparison.grade
    tick(3, f"report: ten-minute comparison with the lidar -> {files['html'].name}, "
            f"{files['pdf'].name}, {files['json'].name}, {files['csv'].name} "
            f"({timings['report']:.0f} s)")

    kpis = report.comparison.kpis
    row = kpis[(kpis["height"] == "all") & (kpis["match"] == "at_kite_height")].iloc[0]
    truth_eval = evaluate(result.to_frame(), sim.truth)
    headline = {
        "lidar_windows": int(row["speed_n"]) if row["speed_n"] == row["speed_n"] else 0,
        "speed_bias_vs_lidar": float(row["speed_bias"]),
        "speed_rmse_vs_lidar": float(row["speed_rmse"]),
        "direction_bias_vs_lidar": float(row["direction_bias"]),
        "direction_rmse_vs_lidar": float(row["direction_rmse"]),
        "grade": grade,
        "grade_reason": reason,
        "valid_windows": report.comparison.n_valid,
        "min_windows": report.comparison.settings.min_windows,
        "speed_rmse_vs_truth": truth_eval["wind_speed_mean"]["rmse"],
        "direction_rmse_vs_truth": truth_eval["wind_direction_mean"]["rmse"],
        "ten_minute_max_speed_error_vs_truth": truth_eval["ten_minute"]["max_abs_speed_error"],
        "ten_minute_max_direction_error_vs_truth":
            truth_eval["ten_minute"]["max_abs_direction_error"],
    }
    mx, md = headline["ten_minute_max_speed_error_vs_truth"], \
        headline["ten_minute_max_direction_error_vs_truth"]
    tick(4, "evaluate: against the simulation's truth, largest ten-minute error "
            + (f"{mx:.2f} m/s, {md:.1f} deg" if mx is not None else "not available"))
    write_json(out / "demo.json", {"headline": headline, "timings": timings,
                                   "files": {k: str(v) for k, v in files.items()},
                                   "scenario": scenario, "fidelity": fidelity,
                                   "duration_s": duration, "seed": seed, "setup": setup})
    return DemoResult(files=files, headline=headline, timings=timings)
