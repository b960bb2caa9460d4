"""The paper's wind-step study: at 5 min the direction turns by 20 deg and the speed rises
from 7 to 10 m/s (5 % turbulence), estimated with each sensor setup, filter and smoother.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..estimation.evaluation import times_of
from .common import SETUPS, ProgressCallback, error_series, markdown_table, run_cases, write_json

#: The paper's times to reach a speed error < 0.5 m/s and a direction error < 5 deg after
#: the step (section "Wind Step Response"). [s]; None: not stated.
PAPER_STEP_SECONDS: dict[str, dict[str, float | None]] = {
    "ground": {"wind_speed": 300.0, "wind_direction": 180.0},
    "airborne": {"wind_speed": 120.0, "wind_direction": 120.0},
    "gps": {"wind_speed": None, "wind_direction": 90.0},
}


def _step_case(*, log: Any, truth: pd.DataFrame, setup: str, change: pd.Timestamp,
               rate: float | None) -> dict:
    from ..estimation import estimate
    from ..estimation.evaluation import evaluate

    result = estimate(log, setup=setup, smooth=True, rate=rate)
    out: dict[str, Any] = {"setup": setup, "summary": result.summary}
    for which, label in (("filter", "filter"), ("best", "smoother")):
        frame = result.to_frame(which=which)
        ev = evaluate(frame, truth, changes=[change])
        series = error_series(frame, truth)
        step = max(int(round(1.0 / float(np.median(np.diff(series["seconds"]))))), 1)
        out[label] = {"evaluation": ev, "series": series.iloc[::step].reset_index(drop=True)}
    return out


def run_step_study(out_dir: str | Path, *, quick: bool = False, workers: int = 1, seed: int = 0,
                   fidelity: str | None = None, duration: float | None = None,
                   setups: tuple[str, ...] = SETUPS,
                   progress: ProgressCallback | None = None) -> dict:
    """Run the wind-step study and write figures, tables and ``results.json`` to ``out_dir``.

    Parameters
    ----------
    out_dir : path
        Output folder (created).
    quick : bool
        Reduced case for tests: point-mass fidelity, 8 simulated minutes, 20 Hz filter.
    workers : int
        Parallel processes (one per setup).
    seed : int
        Simulation seed.
    fidelity : {"rigid", "point"}, optional
        Simulator fidelity; default rigid (point when ``quick``).
    duration : float, optional
        Simulated time; default 15 min (8 min when ``quick``). [s]
    setups : tuple of str
        Sensor setups to run.
    progress : callable, optional
        ``progress(done, total)`` over simulation + one case per setup.

    Returns
    -------
    dict
        What ``results.json`` holds: per setup and filter/smoother, the convergence times
        after the step and the accuracy figures, next to the paper's.
    """
    from ..simulation.api import simulate

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fidelity = fidelity or ("point" if quick else "rigid")
    duration = duration or (480.0 if quick else 900.0)
    rate = 20.0 if quick else None
    total = len(setups) + 1
    sim = simulate("step", fidelity=fidelity, duration=duration, seed=seed)
    if progress:
        progress(1, total)
    t0 = times_of(sim.truth)[0]
    change = t0 + pd.Timedelta(seconds=300)
    cases = [dict(log=sim.log, truth=sim.truth, setup=s, change=change, rate=rate)
             for s in setups]
    outs = run_cases(_step_case, cases, workers=workers,
                     progress=(lambda d, t: progress(d + 1, total)) if progress else None)

    rows = []
    results: dict[str, Any] = {"study": "step", "fidelity": fidelity, "duration_s": duration,
                               "seed": seed, "quick": quick, "change_s": 300.0, "setups": {}}
    for o in outs:
        entry = {}
        for label in ("filter", "smoother"):
            ev = o[label]["evaluation"]
            after = ev["convergence"][1] if len(ev["convergence"]) > 1 else ev["convergence"][0]
            entry[label] = {
                "speed_seconds_after_step": after["wind_speed_seconds"],
                "direction_seconds_after_step": after["wind_direction_seconds"],
                "wind_speed_rmse": ev["wind_speed_mean"]["rmse"],
                "wind_direction_rmse": ev["wind_direction_mean"]["rmse"],
                "velocity_mean_error": ev.get("velocity", {}).get("mean_norm"),
                "position_mean_error": ev.get("position", {}).get("mean_norm"),
                "ten_minute": ev["ten_minute"],
            }
            paper = PAPER_STEP_SECONDS[o["setup"]]
            rows.append([o["setup"], label,
                         _nan(after["wind_speed_seconds"]), _nan(paper["wind_speed"]),
                         _nan(after["wind_direction_seconds"]), _nan(paper["wind_direction"]),
                         _nan(ev["wind_speed_mean"]["rmse"]),
                         _nan(ev["wind_direction_mean"]["rmse"])])
        entry["paper"] = PAPER_STEP_SECONDS[o["setup"]]
        entry["measurements_used"] = o["summary"]["measurements_used"]
        results["setups"][o["setup"]] = entry
    table = markdown_table(
        ["setup", "estimate", "speed < 0.5 m/s after step [s]", "paper [s]",
         "direction < 5° after step [s]", "paper [s]", "speed RMSE [m/s]",
         "direction RMSE [deg]"], rows)
    (out_dir / "table.md").write_text(table + "\n")
    results["table_markdown"] = table
    fig = step_figure(outs, change_s=300.0)
    fig.savefig(out_dir / "step_errors.png", dpi=120)
    import matplotlib.pyplot as plt

    plt.close(fig)
    results["figures"] = ["step_errors.png"]
    write_json(out_dir / "results.json", results)
    return results


def _nan(v: float | None) -> float:
    return float("nan") if v is None else float(v)


def step_figure(outs: list[dict], *, change_s: float):
    """Wind speed, direction and velocity errors against time, per setup (paper's figures).

    Solid lines: forward filter; dashed: smoother.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    with plt.style.context("default"):
        fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True, layout="constrained")
        colors = {"ground": "tab:blue", "airborne": "tab:orange", "gps": "tab:green"}
        for o in outs:
            for label, ls in (("filter", "-"), ("smoother", "--")):
                s = o[label]["series"]
                m = s["seconds"] / 60.0
                c = colors.get(o["setup"], "k")
                axes[0].plot(m, s["speed_error"], ls, color=c, lw=1,
                             label=f"{o['setup']} {label}")
                axes[1].plot(m, s["direction_error"], ls, color=c, lw=1)
                if "velocity_error" in s:
                    axes[2].plot(m, s["velocity_error"], ls, color=c, lw=1)
        axes[0].set_ylabel("wind speed error [m/s]")
        axes[1].set_ylabel("wind direction error [deg]")
        axes[2].set_ylabel("velocity error |v̂ − v| [m/s]")
        axes[2].set_xlabel("time [min]")
        for ax, lim in zip(axes, (0.5, 5.0, None), strict=True):
            ax.axvline(change_s / 60.0, color="0.5", lw=0.8)
            if lim:
                ax.axhspan(-lim, lim, color="0.9", zorder=0)
            ax.grid(alpha=0.3)
        axes[0].set_ylim(-3, 3)
        axes[1].set_ylim(-30, 30)
        axes[0].legend(ncol=3, fontsize=8)
        fig.suptitle("Wind step at 5 min: +20° direction, 7 → 10 m/s, 5 % turbulence")
    return fig
